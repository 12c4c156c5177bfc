// SPDX-License-Identifier: MIT
// lpz_guided_runner: one experiment file run in a plain loop (no DDS): the simulator's worlds and
// the agents' cores, stepped in lockstep, for the guided self-organisation experiments
// (docs/controllers.md, "Experiments"). Prints one line of measures per run:
//   seed travel_speed late_travel forward_speed coordination first_moving_s reward_mean asymmetry
// travel: how fast the centre of the robot's bodies moves, per 5 s window (wiggling in place is 0);
// forward_speed: the main body's velocity along its x axis (signed), mean over the run;
// coordination: mean over neighbouring joints of the best |correlation| of their angles at a lag of
// 0..max_lag steps (either direction), second half of the run; first_moving_s: end of the first
// window whose travel speed reaches --moving (-1: never); asymmetry: mean |x_0 - x_1| of the first
// two sensors (the TwoWheeled's wheel speeds), second half. Then, also over the second half:
// late_forward (forward speed), yaw_rate (the main body's turning rate about the vertical, signed,
// rad/s), abs_yaw (its mean magnitude), motor_freq (zero crossings of the motor values per second / 2,
// mean over the motors, Hz), motor_amp (mean |y|).
// Variants drop parts of the agents' configuration: --without cross_motor, --without reward; --set
// and --state change the controller entry (a stored state plus parameter overrides, e.g. one of the
// competing experts replayed: --state run.state --set play=2); --store writes the agent state at the end.
// Then: collisions_per_min, contacts of the robot with walls and obstacles that begin after at
// least --gap seconds without one, per minute, from --measure-from on; contact_fraction, the share
// of those steps in contact. --controller '{kind: sox}' replaces the controller section (before
// --set and --state apply), --then name=value sets an agent parameter at --measure-from, --trace
// FILE writes the position, contacts, sensors, motors and scalar internals as CSV.
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/sim/contacts.hpp"
#include "lpz/sim/world.hpp"

namespace {

// Largest |correlation| of a(t) with b(t - lag) over lag = 0..max_lag.
double best_lagged_correlation(const std::vector<double>& a, const std::vector<double>& b, int max_lag) {
  double best = 0;
  const int n = static_cast<int>(a.size());
  for (int lag = 0; lag <= max_lag && lag < n - 2; ++lag) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    const int count = n - lag;
    for (int t = lag; t < n; ++t) {
      const double x = a[static_cast<std::size_t>(t)], y = b[static_cast<std::size_t>(t - lag)];
      sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
    }
    const double va = saa - sa * sa / count, vb = sbb - sb * sb / count;
    if (va <= 1e-12 || vb <= 1e-12) continue;
    best = std::max(best, std::abs((sab - sa * sb / count) / std::sqrt(va * vb)));
  }
  return best;
}

std::pair<std::string, double> assignment(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw std::invalid_argument("expected name=value, got '" + text + "'");
  std::size_t used = 0;
  const std::string value = text.substr(eq + 1);
  const double v = std::stod(value, &used);
  if (used != value.size()) throw std::invalid_argument("'" + value + "' is not a number");
  return {text.substr(0, eq), v};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Runs an experiment file without DDS and prints its behaviour measures"};
  std::string path;
  std::uint64_t seed = 1;
  long steps = 0;
  std::vector<std::string> without, sets;
  std::string state_in, state_out;
  int max_lag = 20;
  double moving = 0.05;
  app.add_option("config", path, "experiment file (sim section with one robot, agents with one agent)")->required();
  app.add_option("--seed", seed, "seed of the world and the agent");
  app.add_option("--steps", steps, "control steps (default: the experiment's)");
  app.add_option("--without", without, "drop these keys of the agent entry: cross_motor, reward")
      ->check(CLI::IsMember({"cross_motor", "reward"}));
  app.add_option("--set", sets, "controller parameter name=value (repeatable; applied after --state)");
  app.add_option("--state", state_in, "start the controller from this stored state file");
  app.add_option("--store", state_out, "write the agent state (controller, generator, wiring) here at the end");
  app.add_option("--max-lag", max_lag, "coordination: largest lag between neighbouring joints (steps)");
  app.add_option("--moving", moving, "speed [m/s] that counts as moving (for first_moving_s, 5 s windows)");
  std::string controller_yaml;
  std::vector<std::string> thens;
  long measure_from = 0;
  double gap = 0.5;
  app.add_option("--controller", controller_yaml, "replace the agent's controller section, e.g. '{kind: sox}'");
  app.add_option("--then", thens, "set an agent parameter at --measure-from: name=value (repeatable)");
  app.add_option("--measure-from", measure_from, "first step of the collision measure (default 0)");
  app.add_option("--gap", gap, "seconds without contact before a contact counts as a new collision");
  std::string trace_path;
  long trace_every = 10;
  app.add_option("--trace", trace_path, "write t, position, contacts, sensors, motors as CSV every --trace-every steps");
  app.add_option("--trace-every", trace_every, "steps between two trace rows")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    YAML::Node root = YAML::LoadFile(path);
    YAML::Node entry = root["agents"][0];
    for (const std::string& key : without) {
      if (key == "cross_motor") entry["controller"].remove("cross_motor");
      if (key == "reward") entry.remove("reward");
    }
    if (!controller_yaml.empty()) entry["controller"] = YAML::Load(controller_yaml);
    for (const std::string& assignment : sets) {
      const auto eq = assignment.find('=');
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--set expects name=value, got '" + assignment + "'");
      entry["controller"]["params"][assignment.substr(0, eq)] = assignment.substr(eq + 1);
    }
    if (!state_in.empty()) entry["controller"]["state"] = state_in;
    const lpz::config::Node doc(root, path, "");
    if (steps <= 0) steps = doc["experiment"].get<long long>("steps");
    auto worlds = lpz::sim::build_worlds(doc["sim"], seed);
    lpz::sim::World& world = *worlds.at(0);
    const lpz::config::Node agent_node = doc["agents"].items().at(0);
    auto agent = lpz::ctrl::make_agent_core(agent_node, seed);
    const std::size_t robot = world.robot_index(agent_node.get<std::string>("robot"));
    const auto& info = world.robot_info(robot);
    const int n = static_cast<int>(info.sensor_names.size()), m = static_cast<int>(info.motor_names.size());
    agent->init(n, m);

    const double dt = world.params().step_size * world.params().control_interval;
    const long window = std::max(1L, static_cast<long>(std::lround(5.0 / dt)));
    Eigen::VectorXd x(n), y(m);
    std::vector<std::vector<double>> joints(static_cast<std::size_t>(n));
    std::vector<double> poses;
    constexpr std::size_t kPoseValues = 7;  // x, y, z, qx, qy, qz, qw per body (World::robot_body_poses)
    auto centre = [&] {
      world.robot_body_poses(robot, poses);
      const std::size_t bodies = std::max<std::size_t>(1, poses.size() / kPoseValues);
      std::array<double, 2> c{0, 0};
      for (std::size_t b = 0; b < poses.size() / kPoseValues; ++b) {
        c[0] += poses[b * kPoseValues] / bodies;
        c[1] += poses[b * kPoseValues + 1] / bodies;
      }
      if (poses.empty()) {
        const auto s = world.robot_state(robot);
        c = {s.position[0], s.position[1]};
      }
      return c;
    };
    std::array<double, 2> window_start = centre();
    double travel_sum = 0, late_travel_sum = 0, forward_sum = 0, reward_sum = 0, first_moving = -1;
    long windows = 0, late_windows = 0;
    long collisions = 0, contact_steps = 0, measured = 0;
    long last_contact = -1000000000L;
    const long gap_steps = std::lround(gap / dt);
    std::FILE* trace = nullptr;
    std::vector<Eigen::Index> trace_internals;
    if (!trace_path.empty()) {
      trace = std::fopen(trace_path.c_str(), "w");
      if (!trace) throw std::runtime_error("cannot write '" + trace_path + "'");
      std::fprintf(trace, "t,px,py,contacts");
      for (const auto& name : info.sensor_names) std::fprintf(trace, ",x_%s", name.c_str());
      for (const auto& name : info.motor_names) std::fprintf(trace, ",y_%s", name.c_str());
      const auto names = agent->internal_names();  // the agent's scalar internals (no [i] in the name)
      for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i].find('[') == std::string::npos) {
          trace_internals.push_back(static_cast<Eigen::Index>(i));
          std::fprintf(trace, ",%s", names[i].c_str());
        }
      std::fprintf(trace, "\n");
    }
    Eigen::VectorXd internals;
    double asymmetry_sum = 0, late_forward_sum = 0, yaw_sum = 0, abs_yaw_sum = 0, amp_sum = 0;
    long crossings = 0;
    Eigen::VectorXd y_last = Eigen::VectorXd::Zero(m);
    for (long t = 0; t < steps; ++t) {
      if (t == measure_from)
        for (const std::string& a : thens) {
          const auto [name, value] = assignment(a);
          agent->set(name, value);
        }
      world.sensors(robot, x.data(), static_cast<std::size_t>(n));
      agent->step(x, y);
      world.set_motors(robot, y.data(), static_cast<std::size_t>(m));
      world.step();
      const std::size_t contacts = lpz::sim::environment_contacts(world, robot);
      if (trace && t % trace_every == 0) {
        const auto b = world.robot_state(robot);
        std::fprintf(trace, "%.2f,%.4f,%.4f,%zu", static_cast<double>(t + 1) * dt, b.position[0], b.position[1], contacts);
        for (int i = 0; i < n; ++i) std::fprintf(trace, ",%.4f", x(i));
        for (int i = 0; i < m; ++i) std::fprintf(trace, ",%.4f", y(i));
        agent->internals(internals);
        for (Eigen::Index i : trace_internals) std::fprintf(trace, ",%.6g", internals(i));
        std::fprintf(trace, "\n");
      }
      if (t >= measure_from) {
        ++measured;
        if (contacts > 0) {
          if (t - last_contact > gap_steps) ++collisions;
          last_contact = t;
          ++contact_steps;
        }
      }
      const lpz::sim::BodyState s = world.robot_state(robot);
      lpz::ctrl::PoseSample pose{static_cast<std::uint64_t>(t), s.position, s.orientation, s.linear_velocity};
      agent->on_pose(pose);
      lpz::ctrl::RewardConfig forward;  // forward speed along the body's x axis, whatever the reward
      forward_sum += lpz::ctrl::pose_reward(forward, pose);
      reward_sum += agent->last_reward();
      if ((t + 1) % window == 0) {
        const std::array<double, 2> c = centre();
        const double travel = std::hypot(c[0] - window_start[0], c[1] - window_start[1]) / (window * dt);
        window_start = c;
        travel_sum += travel;
        ++windows;
        if (t >= steps / 2) late_travel_sum += travel, ++late_windows;
        if (first_moving < 0 && travel >= moving) first_moving = (t + 1) * dt;
      }
      if (t >= steps / 2) {
        for (int i = 0; i < n; ++i) joints[static_cast<std::size_t>(i)].push_back(x(i));
        if (n >= 2) asymmetry_sum += std::abs(x(0) - x(1));
        late_forward_sum += lpz::ctrl::pose_reward(forward, pose);
        yaw_sum += s.angular_velocity[2];
        abs_yaw_sum += std::abs(s.angular_velocity[2]);
        for (int i = 0; i < m; ++i) {
          amp_sum += std::abs(y(i)) / m;
          if (t > steps / 2 && (y(i) > 0) != (y_last(i) > 0)) ++crossings;
        }
      }
      y_last = y;
    }
    // coordination: neighbouring joints related by a lag, in either direction, second half
    double coordination = 0;
    for (int i = 0; i + 1 < n; ++i) {
      const auto& a = joints[static_cast<std::size_t>(i)];
      const auto& b = joints[static_cast<std::size_t>(i + 1)];
      coordination += std::max(best_lagged_correlation(a, b, max_lag), best_lagged_correlation(b, a, max_lag));
    }
    coordination /= std::max(1, n - 1);
    const double late = static_cast<double>(steps - steps / 2);
    const double minutes = static_cast<double>(measured) * dt / 60;
    std::printf("%llu %.6f %.6f %.6f %.6f %.2f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n",
                static_cast<unsigned long long>(seed), travel_sum / std::max(1L, windows),
                late_travel_sum / std::max(1L, late_windows), forward_sum / steps, coordination, first_moving,
                reward_sum / steps, asymmetry_sum / late, late_forward_sum / late, yaw_sum / late, abs_yaw_sum / late,
                crossings / (2.0 * m * late * dt), amp_sum / late,
                minutes > 0 ? static_cast<double>(collisions) / minutes : 0.0,
                static_cast<double>(contact_steps) / static_cast<double>(std::max(1L, measured)));
    if (trace) std::fclose(trace);
    if (!state_out.empty()) agent->store_file(state_out);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "lpz_guided_runner: " << e.what() << "\n";
    return 2;
  }
}
