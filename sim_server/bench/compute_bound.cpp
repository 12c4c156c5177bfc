// SPDX-License-Identifier: MIT
// The compute bound of a run: physics + controller + recording in a plain
// loop, without DDS, threads or processes; what a lockstep run could reach if
// distribution cost nothing. Per robot kind (one robot, Sox, internals, pose
// and body poses recorded every step, as the processes do), and N TwoWheeled robots in
// one world. Wall and CPU time of this thread; the recording goes to a
// temporary SQLite file through the logger's Store (its batching and commits).
//
//   lpz_compute_bound [--seconds 20]                      the table
//   lpz_compute_bound --kind TwoWheeled --robots 50 --seconds 10   one case, one line key=value
//   lpz_compute_bound --kind TwoWheeled --seconds 30 --runs 4      that case 4 times, one after another: also the
//                     whole-run rate, with building the world and opening and closing the recording per run
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/log/store.hpp"
#include "lpz/sim/world.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The controller of configs/twowheeled_sox.yaml.
constexpr const char* kAgentEntry =
    "controller: {kind: sox}\n"
    "wiring: {kind: one_to_one, noise: colored, strength: 0.05, tau: 0.1}\n"
    "internals_interval: 1\n";

struct Result {
  double sim_seconds = 0;  // per robot
  int robots = 1;
  double wall = 0, cpu = 0;
  double physics = 0, controller = 0, recording = 0;  // [s] wall, per phase
  double whole_wall = 0, whole_cpu = 0;               // [s] the whole run: world built to recording closed
  uint64_t values = 0;                                // recorded values
  double rtf() const { return sim_seconds / wall; }
  double robot_seconds_per_s() const { return sim_seconds * robots / wall; }
};

// `robots` robots of one kind in one world, each with its own Sox, recorded like the logger does.
Result run_case(const std::string& robot, int robots, double seconds, const std::string& db_path) {
  const auto whole_start = Clock::now();
  const double whole_cpu_start = cpu_seconds();
  std::string yaml = "robots:\n";
  for (int i = 0; i < robots; ++i)
    yaml += "  - {id: r" + std::to_string(i) + ", " + robot + ", position: [" + std::to_string(3.0 * (i % 8)) + ", " +
            std::to_string(3.0 * (i / 8)) + ", 0]}\n";
  auto worlds = lpz::sim::build_worlds(lpz::config::Node::parse(yaml, "bench"), 1);
  auto& world = *worlds.front();
  std::filesystem::remove(db_path);
  std::optional<lpz::log::Store> open_store;
  open_store.emplace(lpz::log::Store::open(db_path));
  auto& store = *open_store;
  lpz::log::RunMetadata meta;
  meta.name = "compute_bound";
  const int64_t run = store.begin_run(meta);

  struct Agent {
    std::unique_ptr<lpz::ctrl::AgentCore> core;
    Eigen::VectorXd x, y, internals;
    std::vector<double> xv, yv, pose, bodies;
    int64_t sensors = 0, motors = 0, internals_source = 0, pose_source = 0, bodies_source = -1;
  };
  const std::vector<std::string> pose_names{"px", "py", "pz", "qx", "qy", "qz", "qw",
                                            "vx", "vy", "vz", "wx", "wy", "wz"};
  std::vector<Agent> agents(static_cast<std::size_t>(robots));
  for (int i = 0; i < robots; ++i) {
    auto& a = agents[static_cast<std::size_t>(i)];
    const auto& info = world.robot_info(static_cast<std::size_t>(i));
    a.core = lpz::ctrl::make_agent_core(lpz::config::Node::parse(kAgentEntry, "bench"), 1 + static_cast<uint64_t>(i));
    a.core->init(static_cast<int>(info.sensor_names.size()), static_cast<int>(info.motor_names.size()));
    a.x.setZero(static_cast<Eigen::Index>(info.sensor_names.size()));
    a.y.setZero(static_cast<Eigen::Index>(info.motor_names.size()));
    a.internals.setZero(a.core->internal_count());
    a.xv.resize(info.sensor_names.size());
    a.pose.resize(13);
    a.sensors = store.add_source(run, "sensors", info.id, info.sensor_names, {1, info.id});
    a.motors = store.add_source(run, "motors", info.id, info.motor_names, {1, info.id});
    a.internals_source = store.add_source(run, "internals", "a" + std::to_string(i), a.core->internal_names(), {1, info.id});
    a.pose_source = store.add_source(run, "pose", info.id, pose_names, {0, info.id});
    // Its bodies' poses, as the logger records them from the server's BodyPoses (robots with bodies).
    world.robot_body_poses(static_cast<std::size_t>(i), a.bodies);
    if (!a.bodies.empty()) {
      std::vector<std::string> names;
      for (std::size_t j = 0; j < a.bodies.size(); ++j) names.push_back("b" + std::to_string(j));
      a.bodies_source = store.add_source(run, "bodies", info.id, names, {0, info.id});
    }
  }

  Result r;
  r.robots = robots;
  const double dt = world.params().step_size * world.params().control_interval;
  const auto steps = static_cast<uint64_t>(seconds / dt + 0.5);
  r.sim_seconds = static_cast<double>(steps) * dt;
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  auto last_flush = start;
  for (uint64_t k = 0; k < steps; ++k) {
    const double time = world.time();
    auto t = Clock::now();
    for (int i = 0; i < robots; ++i) {
      auto& a = agents[static_cast<std::size_t>(i)];
      world.sensors(static_cast<std::size_t>(i), a.xv.data(), a.xv.size());
      for (std::size_t j = 0; j < a.xv.size(); ++j) a.x[static_cast<Eigen::Index>(j)] = a.xv[j];
    }
    auto t2 = Clock::now();
    r.physics += std::chrono::duration<double>(t2 - t).count();
    for (auto& a : agents) {
      a.core->act(a.x, a.y);
      a.core->finish_step();
      a.core->internals(a.internals);
    }
    t = Clock::now();
    r.controller += std::chrono::duration<double>(t - t2).count();
    for (int i = 0; i < robots; ++i) {
      auto& a = agents[static_cast<std::size_t>(i)];
      const auto b = world.robot_state(static_cast<std::size_t>(i));
      std::copy(b.position.begin(), b.position.end(), a.pose.begin());
      std::copy(b.orientation.begin(), b.orientation.end(), a.pose.begin() + 3);
      std::copy(b.linear_velocity.begin(), b.linear_velocity.end(), a.pose.begin() + 7);
      std::copy(b.angular_velocity.begin(), b.angular_velocity.end(), a.pose.begin() + 10);
      store.append(a.sensors, k, time, a.xv);
      store.append(a.motors, k, time, a.y.data(), static_cast<std::size_t>(a.y.size()));
      store.append(a.internals_source, k, time, a.internals.data(), static_cast<std::size_t>(a.internals.size()));
      store.append(a.pose_source, k, time, a.pose);
      r.values += a.xv.size() + static_cast<uint64_t>(a.y.size() + a.internals.size()) + a.pose.size();
      if (a.bodies_source >= 0) {
        world.robot_body_poses(static_cast<std::size_t>(i), a.bodies);
        store.append(a.bodies_source, k, time, a.bodies);
        r.values += a.bodies.size();
      }
    }
    if (t - last_flush > std::chrono::milliseconds(250)) {  // as the logger does
      store.flush();
      last_flush = t;
    }
    t2 = Clock::now();
    r.recording += std::chrono::duration<double>(t2 - t).count();
    for (int i = 0; i < robots; ++i) {
      auto& a = agents[static_cast<std::size_t>(i)];
      world.set_motors(static_cast<std::size_t>(i), a.y.data(), static_cast<std::size_t>(a.y.size()));
    }
    world.step();
    r.physics += since(t2);
  }
  store.flush();
  r.wall = since(start);
  r.cpu = cpu_seconds() - cpu_start;
  store.end_run(run, "", "{}");
  open_store.reset();  // closed: its last checkpoint, as a logger's end
  r.whole_wall = since(whole_start);
  r.whole_cpu = cpu_seconds() - whole_cpu_start;
  std::filesystem::remove(db_path);
  std::filesystem::remove(db_path + "-wal");
  std::filesystem::remove(db_path + "-shm");
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compute bound: physics + controller + recording in a plain loop, no DDS"};
  double seconds = 20;
  std::string kind;
  int robots = 1;
  std::string db = (std::filesystem::temp_directory_path() / ("lpz_compute_bound_" + std::to_string(::getpid()) +
                                                               ".sqlite")).string();
  app.add_option("--seconds", seconds, "simulated seconds per case (per robot)");
  app.add_option("--kind", kind, "one case: this robot kind (with its options, e.g. 'PlanarSnake, segments: 16')");
  app.add_option("--robots", robots, "with --kind: this many robots in one world")->check(CLI::PositiveNumber);
  app.add_option("--db", db, "the recording's temporary database (removed at the end)");
  int runs = 1;
  app.add_option("--runs", runs, "with --kind: this many runs one after another (sums; whole_* per run included "
                                 "building the world and opening and closing the recording)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  if (!kind.empty()) {
    Result r;
    for (int i = 0; i < runs; ++i) {
      const Result one = run_case("kind: " + kind, robots, seconds, db);
      r.robots = one.robots;
      r.sim_seconds += one.sim_seconds;
      r.wall += one.wall;
      r.cpu += one.cpu;
      r.physics += one.physics;
      r.controller += one.controller;
      r.recording += one.recording;
      r.values += one.values;
      r.whole_wall += one.whole_wall;
      r.whole_cpu += one.whole_cpu;
    }
    std::printf("kind=%s robots=%d runs=%d sim_seconds=%.2f wall=%.4f cpu=%.4f rtf=%.1f robot_seconds_per_s=%.1f "
                "physics_us=%.2f controller_us=%.2f recording_us=%.2f values_per_s=%.0f whole_wall=%.4f "
                "whole_cpu=%.4f whole_robot_seconds_per_s=%.1f\n",
                kind.c_str(), robots, runs, r.sim_seconds, r.wall, r.cpu, r.rtf(), r.robot_seconds_per_s(),
                1e6 * r.physics / (r.sim_seconds * 100), 1e6 * r.controller / (r.sim_seconds * 100),
                1e6 * r.recording / (r.sim_seconds * 100), static_cast<double>(r.values) / r.wall, r.whole_wall,
                r.whole_cpu, r.sim_seconds * r.robots / r.whole_wall);
    return 0;
  }
  std::printf("lpz_compute_bound: physics + Sox + recording (sensors, motors, internals, pose, body poses every step)\n"
              "in one loop, no DDS; step 0.01 s, %.0f simulated s per case; wall-clock RTF (CPU RTF of this thread)\n\n",
              seconds);
  std::printf("%-26s %9s %9s %10s %10s %10s %12s\n", "robot", "RTF", "(cpu)", "physics", "controller", "recording",
              "values/s");
  const std::vector<std::pair<std::string, std::string>> kinds{
      {"ShortCircuit (2 channels)", "kind: ShortCircuit"}, {"TwoWheeled", "kind: TwoWheeled"},
      {"FourWheeled (6 IR)", "kind: FourWheeled"},        {"Barrel", "kind: Barrel"},
      {"Spherical", "kind: Spherical"},                   {"PlanarSnake, 16 segments", "kind: PlanarSnake, segments: 16"},
      {"Armband, 12 segments", "kind: Armband"},          {"RockingStamper", "kind: RockingStamper"},
  };
  auto line = [](const std::string& name, const Result& r) {
    const double per_step = r.sim_seconds * 100 * r.robots;
    // Robot-seconds per second (one robot: the RTF), wall and CPU.
    std::printf("%-26s %9.0f %9.0f %8.1fus %8.1fus %8.1fus %12.0f\n", name.c_str(), r.robot_seconds_per_s(),
                r.sim_seconds * r.robots / r.cpu,
                1e6 * r.physics / per_step, 1e6 * r.controller / per_step, 1e6 * r.recording / per_step,
                static_cast<double>(r.values) / r.wall);
  };
  for (const auto& [name, robot] : kinds) line(name, run_case(robot, 1, seconds, db));
  const Result many = run_case("kind: TwoWheeled", 50, seconds / 10, db);
  std::printf("\n50 TwoWheeled in one world (robot-seconds per second; times per robot and step):\n");
  line("  50 x TwoWheeled", many);
  return 0;
}
