// SPDX-License-Identifier: MIT
#include "lpz/ctrl/agent_core.hpp"

#include "lpz/ctrl/qprimitives.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace lpz::ctrl {

AgentCore::AgentCore(std::unique_ptr<Controller> controller, Wiring wiring, std::uint64_t seed)
    : controller_(std::move(controller)), wiring_(std::move(wiring)), seed_(seed), rng_(seed) {
  if (!controller_) throw std::invalid_argument("AgentCore: no controller given");
}

void AgentCore::init(int robot_sensors, int robot_motors) {
  rng_.seed_with(seed_);
  wiring_.init(robot_sensors, robot_motors, rng_);  // draws nothing
  // the controller's init draws first from the generator, then the wiring noise each step
  controller_->init(wiring_.controller_sensors(), wiring_.controller_motors(), rng_);
  x_ctrl_ = Eigen::VectorXd::Zero(wiring_.controller_sensors());
  y_ctrl_ = Eigen::VectorXd::Zero(wiring_.controller_motors());
  if (cross_motor_) cross_motor_->init(wiring_.controller_motors());
  y_teach_ = Eigen::VectorXd::Zero(wiring_.controller_motors());
  steps_ = 0;
  resets_ = 0;
  initialised_ = true;
  if (!initial_state_file.empty()) {
    restore_file(initial_state_file);
    for (const auto& [name, value] : parameter_overrides) controller_->set(name, value);
  }
}

void AgentCore::report(const std::string& message) {
  if (on_event)
    on_event(message);
  else
    std::cerr << message << std::endl;
}

// act() then the learning half; a state that turns non-finite while learning
// zeroes this step's motors here (the shell's finish_step() cannot: its motors are out).
void AgentCore::step(const Eigen::VectorXd& x_robot, Eigen::VectorXd& y_robot) {
  act(x_robot, y_robot);
  if (!finish_pending_) return;
  finish_pending_ = false;
  controller_->finish_step();
  if (controller_->state_finite()) return;
  reset_controller("at step", "motors 0 for this step");
  y_ctrl_.setZero();
  y_robot.setZero();
}

void AgentCore::act(const Eigen::VectorXd& x_robot, Eigen::VectorXd& y_robot) {
  if (!initialised_) throw std::logic_error("agent: act() before init()");
  if (x_robot.size() != wiring_.robot_sensors())
    throw std::invalid_argument("agent: got " + std::to_string(x_robot.size()) + " sensor values, the robot has " +
                                std::to_string(wiring_.robot_sensors()));
  if (y_robot.size() != wiring_.robot_motors()) y_robot.resize(wiring_.robot_motors());
  ++steps_;
  finish_pending_ = false;
  if (!x_robot.allFinite()) {
    y_robot.setZero();
    report("agent: non-finite sensor values at step " + std::to_string(steps_) +
           "; the controller skipped this step, motors 0");
    return;
  }
  wiring_.wire_sensors(x_robot, x_ctrl_);
  if (reward_seen_) controller_->set_reward(reward_);  // held until the next pose
  controller_->act(x_ctrl_, y_ctrl_);
  if (!y_ctrl_.allFinite() || !controller_->state_finite()) {
    reset_controller("at step", "motors 0 for this step");
    y_ctrl_.setZero();
    y_robot.setZero();
    return;
  }
  if (cross_motor_) {
    // this step's output is the one the controller's teaching rule compares with
    cross_motor_->record(y_ctrl_);
    if (cross_motor_->compute(y_teach_)) controller_->set_motor_teaching(y_teach_);
  }
  wiring_.wire_motors(y_ctrl_, y_robot);
  finish_pending_ = true;
}

void AgentCore::set_reward(const RewardConfig& config) {
  if (!controller_->supports_reward())
    throw std::logic_error(std::string("reward-modulated learning needs sox or invertmotornstep; '") +
                           controller_->kind() + "' does not support it");
  if (initialised_) throw std::logic_error("agent: set_reward() after init()");
  reward_config_ = config;
}

void AgentCore::on_pose(const PoseSample& pose) {
  if (!reward_config_) return;
  const double r = pose_reward(*reward_config_, pose);
  if (!std::isfinite(r)) return;  // a broken pose must not reach the learning
  reward_ = r;
  reward_seen_ = true;
}

void AgentCore::set_cross_motor(std::unique_ptr<CrossMotorTeaching> teaching) {
  if (teaching && !controller_->supports_teaching())
    throw std::logic_error(std::string("cross-motor teaching needs a teachable controller (sox, invertmotornstep); '") +
                           controller_->kind() + "' is not");
  if (initialised_) throw std::logic_error("agent: set_cross_motor() after init()");
  cross_motor_ = std::move(teaching);
}

void AgentCore::finish_step() {
  if (!finish_pending_) return;
  finish_pending_ = false;
  controller_->finish_step();
  if (!controller_->state_finite()) reset_controller("while learning at step", "");
}

void AgentCore::reset_controller(const std::string& when, const std::string& consequence) {
  controller_->reset();
  ++resets_;
  report(std::string("agent: controller '") + controller_->kind() + "' became non-finite " + when + " " +
         std::to_string(steps_) + "; controller reset to its initial state" +
         (consequence.empty() ? "" : ", " + consequence));
}

std::vector<ParamDecl> AgentCore::parameters() const {
  std::vector<ParamDecl> all = controller_->parameters();
  for (const ParamDecl& d : wiring_.parameters()) all.push_back(d);
  return all;
}

double AgentCore::get(const std::string& name) const {
  if (controller_->has_parameter(name)) return controller_->get(name);
  if (wiring_.has_parameter(name)) return wiring_.get(name);
  std::string known;
  for (const ParamDecl& d : parameters()) known += (known.empty() ? "" : ", ") + d.name;
  throw std::invalid_argument("agent: unknown parameter '" + name + "'; known parameters: " + known);
}

void AgentCore::set(const std::string& name, double value) {
  if (controller_->has_parameter(name)) return controller_->set(name, value);
  if (wiring_.has_parameter(name)) return wiring_.set(name, value);
  get(name);  // throws the unknown-parameter error
}

std::vector<std::string> AgentCore::internal_names() const {
  std::vector<std::string> names = controller_->internal_names();
  for (auto& n : wiring_.internal_names()) names.push_back(std::move(n));
  if (cross_motor_)
    for (auto& n : cross_motor_->internal_names()) names.push_back(std::move(n));
  if (reward_config_) names.push_back("reward");
  return names;
}

Eigen::Index AgentCore::internal_count() const {
  return controller_->internal_count() + wiring_.internal_count() +
         (cross_motor_ ? cross_motor_->last_teaching().size() : 0) + (reward_config_ ? 1 : 0);
}

void AgentCore::internals(Eigen::VectorXd& out) const {
  const Eigen::Index nc = controller_->internal_count();
  const Eigen::Index total = internal_count();
  if (out.size() != total) out.resize(total);
  controller_->write_internals(out.data());
  wiring_.write_internals(out, nc);
  const Eigen::Index reward_slots = reward_config_ ? 1 : 0;
  if (cross_motor_) {
    const Eigen::VectorXd& teach = cross_motor_->last_teaching();
    out.segment(total - reward_slots - teach.size(), teach.size()) = teach;
  }
  if (reward_config_) out(total - 1) = reward_;
}

void AgentCore::store(std::ostream& out) const {
  if (!initialised_) throw std::logic_error("agent: store() before init()");
  controller_->store(out);
  out << "agent_rng " << rng_.state() << "\n";
  wiring_.store(out);
  if (cross_motor_) cross_motor_->store(out);
  if (reward_config_) out << std::setprecision(17) << "reward " << (reward_seen_ ? 1 : 0) << " " << reward_ << "\n";
}

void AgentCore::restore(std::istream& in) {
  if (!initialised_) throw std::logic_error("agent: restore() before init()");
  controller_->restore(in);
  std::string word;
  std::uint64_t state = 0;
  if (!(in >> word)) return;  // a bare controller file: keep the generator and the wiring as they are
  if (word != "agent_rng" || !(in >> state))
    throw std::runtime_error("agent state file: expected 'agent_rng <state>' after the controller state");
  rng_.set_state(state);
  wiring_.restore(in);
  if (cross_motor_) cross_motor_->restore(in);
  if (reward_config_) {
    int seen = 0;
    double r = 0;
    if (!(in >> word >> seen >> r) || word != "reward") throw std::runtime_error("agent state file: expected 'reward <seen> <value>'");
    reward_seen_ = seen != 0;
    reward_ = r;
  }
}

void AgentCore::store_file(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("agent: cannot write the state file '" + path + "'");
  store(out);
  if (!out) throw std::runtime_error("agent: writing the state file '" + path + "' failed");
}

void AgentCore::restore_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("agent: cannot open the state file '" + path + "'");
  try {
    restore(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

// ---------------------------------------------------------------------------------------------

namespace {

std::string parameter_list(const Controller& c) {
  std::ostringstream s;
  s << std::setprecision(17);
  bool first = true;
  for (const ParamDecl& d : c.parameters()) {
    s << (first ? "" : ", ") << d.name << " [" << d.min_value << ", " << d.max_value << "]";
    first = false;
  }
  return s.str();
}

double number_in(const lpz::config::Node& node, double lo, double hi) {
  const double v = node.as<double>();
  if (!(v >= lo && v <= hi)) {
    std::ostringstream s;
    s << std::setprecision(17) << "value " << v << " is out of range; allowed [" << lo << ", " << hi << "]";
    node.fail(s.str());
  }
  return v;
}

}  // namespace

Wiring read_wiring(const std::optional<lpz::config::Node>& node) {
  WiringConfig cfg;
  if (!node) return Wiring(cfg);
  node->expect_only({"kind", "noise", "strength", "tau", "id", "first", "second", "eps", "scale"});
  if (auto k = node->find("kind")) {
    try {
      cfg.kind = parse_wiring_kind(k->as<std::string>());
    } catch (const std::invalid_argument& e) {
      k->fail(e.what());
    }
  }
  if (auto k = node->find("noise")) {
    try {
      cfg.noise = parse_noise_kind(k->as<std::string>());
    } catch (const std::invalid_argument& e) {
      k->fail(e.what());
    }
  }
  if (auto k = node->find("strength")) cfg.strength = number_in(*k, 0, 10);
  if (auto k = node->find("tau")) cfg.tau = number_in(*k, 1e-6, 1);
  if (auto k = node->find("eps")) cfg.eps = number_in(*k, 0, 1);
  if (auto k = node->find("scale")) cfg.scale = number_in(*k, -1e6, 1e6);
  if (auto k = node->find("id")) cfg.use_id = k->as<bool>();
  if (auto k = node->find("first")) cfg.use_first = k->as<bool>();
  if (auto k = node->find("second")) cfg.use_second = k->as<bool>();
  if (cfg.kind == WiringKind::one_to_one) {
    for (const char* key : {"id", "first", "second", "eps", "scale"})
      if (auto k = node->find(key)) k->fail("only for wiring kind 'derivative'");
  } else if (!cfg.use_id && !cfg.use_first && !cfg.use_second) {
    node->fail("derivative wiring needs at least one of id, first, second");
  }
  return Wiring(cfg);
}

namespace {

int integer_in(const lpz::config::Node& node, int lo, int hi) {
  const int v = node.as<int>();
  if (v < lo || v > hi)
    node.fail("value " + std::to_string(v) + " is out of range; allowed [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "]");
  return v;
}

RewardConfig make_reward(const lpz::config::Node& node) {
  node.expect_only({"kind", "axis", "goal", "scale"});
  RewardConfig c;
  try {
    c.kind = parse_reward_kind(node["kind"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    node["kind"].fail(e.what());
  }
  if (auto k = node.find("axis")) {
    const std::string axis = k->as<std::string>();
    if (axis != "x" && axis != "y") k->fail("unknown axis '" + axis + "'; known: x, y (the body's forward axis)");
    c.forward_axis = axis == "x" ? 0 : 1;
    if (c.kind != RewardKind::forward_speed) k->fail("only for reward kind 'forward_speed'");
  }
  if (auto k = node.find("goal")) {
    if (c.kind != RewardKind::goal) k->fail("only for reward kind 'goal'");
    const std::vector<double> g = k->as<std::vector<double>>();
    if (g.size() != 2) k->fail("expected [x, y] (metres)");
    c.goal = {g[0], g[1]};
  } else if (c.kind == RewardKind::goal) {
    node.fail("reward kind 'goal' needs goal: [x, y]");
  }
  if (auto k = node.find("scale")) c.scale = number_in(*k, -1000, 1000);
  return c;
}

std::unique_ptr<CrossMotorTeaching> make_cross_motor(const lpz::config::Node& node) {
  node.expect_only({"threshold", "links", "chain"});
  const int max_delay = CrossMotorTeaching::kMaxDelay;
  std::vector<MotorLink> links;
  if (auto k = node.find("links")) {
    if (!k->is_sequence()) k->fail("expected a list of {to, from, delay, weight}");
    for (const lpz::config::Node& item : k->items()) {
      item.expect_only({"to", "from", "delay", "weight"});
      MotorLink l;
      l.to = integer_in(item["to"], 0, 100000);
      l.from = integer_in(item["from"], 0, 100000);
      if (l.to == l.from) item.fail("a motor cannot teach itself (to == from)");
      if (auto d = item.find("delay")) l.delay = integer_in(*d, 0, max_delay);
      if (auto w = item.find("weight")) l.weight = number_in(*w, -10, 10);
      l.where = item.where() + ": ";
      links.push_back(l);
    }
  }
  std::vector<MotorChain> chains;
  if (auto k = node.find("chain")) {
    k->expect_only({"shift", "delay", "weight", "wrap"});
    MotorChain c;
    if (auto v = k->find("shift")) c.shift = integer_in(*v, -100000, 100000);
    if (c.shift == 0) k->fail("shift must not be 0 (a motor cannot teach itself)");
    if (auto v = k->find("delay")) c.delay = integer_in(*v, 0, max_delay);
    if (auto v = k->find("weight")) c.weight = number_in(*v, -10, 10);
    if (auto v = k->find("wrap")) c.wrap = v->as<bool>();
    c.where = k->where() + ": ";
    chains.push_back(c);
  }
  if (links.empty() && chains.empty()) node.fail("needs 'links' or 'chain'");
  const double threshold = node.find("threshold") ? number_in(node["threshold"], 0, 1) : 0.4;
  return std::make_unique<CrossMotorTeaching>(std::move(links), std::move(chains), threshold);
}

}  // namespace

std::vector<std::pair<std::string, double>> apply_controller_params(Controller& controller,
                                                                    const lpz::config::Node& params) {
  std::vector<std::pair<std::string, double>> applied;
  for (const std::string& key : params.keys()) {
    const lpz::config::Node value = params[key];
    if (!controller.has_parameter(key))
      value.fail(std::string("unknown parameter of controller '") + controller.kind() +
                 "'; known: " + parameter_list(controller));
    try {
      controller.set(key, value.as<double>());
      applied.emplace_back(key, value.as<double>());
    } catch (const std::out_of_range&) {
      const ParamDecl* d = nullptr;
      for (const ParamDecl& p : controller.parameters())
        if (p.name == key) d = &p;
      std::ostringstream s;
      s << std::setprecision(17) << "value " << value.as<double>() << " is out of range; allowed [" << d->min_value
        << ", " << d->max_value << "]";
      value.fail(s.str());
    } catch (const std::invalid_argument& e) {
      value.fail(e.what());
    }
  }
  return applied;
}

std::unique_ptr<AgentCore> make_agent_core(const lpz::config::Node& entry, std::uint64_t seed) {
  const lpz::config::Node ctrl = entry["controller"];
  ctrl.expect_only({"kind", "params", "state", "cross_motor", "primitives", "q_state", "q_reward"});
  const lpz::config::Node kind_node = ctrl["kind"];
  const std::string kind = kind_node.as<std::string>();
  std::unique_ptr<Controller> controller;
  if (kind == "qprimitives") {
    controller = read_qprimitives(ctrl);
  } else {
    for (const char* key : {"primitives", "q_state", "q_reward"})
      if (auto k = ctrl.find(key)) k->fail("only for controller kind 'qprimitives'");
    try {
      controller = make_controller(kind);
    } catch (const std::invalid_argument& e) {
      kind_node.fail(e.what());
    }
  }
  std::vector<std::pair<std::string, double>> agent_overrides;
  if (auto params = ctrl.find("params")) agent_overrides = apply_controller_params(*controller, *params);
  std::unique_ptr<CrossMotorTeaching> cross_motor;
  if (auto k = ctrl.find("cross_motor")) {
    if (!controller->supports_teaching())
      k->fail("cross-motor teaching needs a teachable controller (sox, invertmotornstep); '" + kind + "' is not");
    cross_motor = make_cross_motor(*k);
  }
  auto agent = std::make_unique<AgentCore>(std::move(controller), read_wiring(entry.find("wiring")), seed);
  agent->parameter_overrides = std::move(agent_overrides);
  agent->set_cross_motor(std::move(cross_motor));
  if (kind == "qprimitives" && !static_cast<const QPrimitives&>(agent->controller()).has_sensor_reward() &&
      !entry.find("reward"))
    ctrl.fail("qprimitives learns from a reward: give q_reward: {speed: [...], proximity: [...]} (from the sensors) "
              "or the agent's reward: (from the pose)");
  if (auto k = entry.find("reward")) {
    if (!agent->controller().supports_reward())
      k->fail("reward-modulated learning needs sox or invertmotornstep; '" + kind + "' does not support it");
    agent->set_reward(make_reward(*k));
  }
  if (auto k = entry.find("internals_interval")) {
    const int interval = k->as<int>();
    if (interval < 1) k->fail("must be at least 1 (publish every k-th step)");
    agent->internals_interval = interval;
  }
  if (auto k = ctrl.find("state")) agent->initial_state_file = k->as<std::string>();
  return agent;
}

AgentEntry read_agent_entry(const lpz::config::Node& entry, std::uint64_t experiment_seed) {
  entry.expect_only({"id", "robot", "robot_kind", "take_over", "seed", "controller", "wiring", "internals_interval", "reward"});
  AgentEntry e;
  e.id = entry.get<std::string>("id");
  e.robot = entry.get<std::string>("robot", "");
  e.robot_kind = entry.get<std::string>("robot_kind", "");
  e.take_over = entry.get<bool>("take_over", false);
  e.seed = entry.get<unsigned long long>("seed", experiment_seed);
  e.core = make_agent_core(entry, e.seed);
  return e;
}

}  // namespace lpz::ctrl
