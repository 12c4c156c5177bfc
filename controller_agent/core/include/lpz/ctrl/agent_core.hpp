// SPDX-License-Identifier: MIT
// AgentCore: what the DDS agent shell drives. One controller, one wiring and one random generator
// per agent; step() is the agent step order of the contract: wiring (adds noise), controller
// step, wiring back. A NaN/Inf guard keeps non-finite values away from the motors.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lpz/config.hpp"
#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/cross_motor.hpp"
#include "lpz/ctrl/drand48.hpp"
#include "lpz/ctrl/reward.hpp"
#include "lpz/ctrl/wiring.hpp"

namespace lpz::ctrl {

class AgentCore {
 public:
  AgentCore(std::unique_ptr<Controller> controller, Wiring wiring, std::uint64_t seed);

  // Sizes wiring and controller for the robot; the controller's init draws first from the
  // generator. If an initial state file was configured, it is loaded here.
  void init(int robot_sensors, int robot_motors);
  bool initialised() const { return initialised_; }

  // One agent step: x_robot (robot sensors) -> y_robot (robot motors, resized if needed).
  // Non-finite sensors, controller output or state: the controller is reset, the motors of
  // this step are 0, and on_event is called (std::cerr if no callback is set).
  void step(const Eigen::VectorXd& x_robot, Eigen::VectorXd& y_robot);
  // step() in two halves, for a shell that sends the motors before the controller learns (less
  // latency per step; bit-identical results): act() gives this step's motors, finish_step() lets
  // the controller learn. A state that turns non-finite while learning resets the controller in
  // finish_step() (this step's motors were already out, computed from a finite state).
  void act(const Eigen::VectorXd& x_robot, Eigen::VectorXd& y_robot);
  void finish_step();
  std::function<void(const std::string&)> on_event;

  // What the controller saw and answered in the last step (after wiring, before wiring back).
  const Eigen::VectorXd& controller_sensors() const { return x_ctrl_; }
  const Eigen::VectorXd& controller_motors() const { return y_ctrl_; }
  std::int64_t steps() const { return steps_; }
  int resets() const { return resets_; }

  // Parameters: the controller's, then the wiring's ("noise", "tau"). set() throws like
  // Controller::set (std::invalid_argument lists all known names).
  std::vector<ParamDecl> parameters() const;
  double get(const std::string& name) const;
  void set(const std::string& name, double value);

  // Internals: the controller's, then the colored noise state "noise[i]" (if colored noise).
  std::vector<std::string> internal_names() const;
  Eigen::Index internal_count() const;
  void internals(Eigen::VectorXd& out) const;  // no allocation if out has the size

  // Full agent state: controller state file, then the generator and the wiring state.
  void store(std::ostream& out) const;
  void restore(std::istream& in);
  void store_file(const std::string& path) const;
  void restore_file(const std::string& path);

  // Cross-motor teaching (before init()): after each act() the controller is given the teaching
  // signal built from its own earlier outputs. std::logic_error if the kind cannot be taught.
  void set_cross_motor(std::unique_ptr<CrossMotorTeaching> teaching);
  const CrossMotorTeaching* cross_motor() const { return cross_motor_.get(); }

  // Shaping by a reward from the robot's pose (before init()): the last reward modulates every
  // controller update from then on (Controller::set_reward). std::logic_error if the kind cannot.
  void set_reward(const RewardConfig& config);
  bool has_reward() const { return reward_config_.has_value(); }
  // A new pose of the robot (from the RobotPose topic, or a plain loop): computes the reward.
  void on_pose(const PoseSample& pose);
  double last_reward() const { return reward_; }

  Controller& controller() { return *controller_; }
  const Controller& controller() const { return *controller_; }
  Wiring& wiring() { return wiring_; }
  const Wiring& wiring() const { return wiring_; }
  Drand48& rng() { return rng_; }
  std::uint64_t seed() const { return seed_; }

  // From the configuration (make_agent_core): publish internals every k-th step, and an
  // optional state file to start from (loaded by init()).
  int internals_interval = 1;
  std::string initial_state_file;
  // The configuration's parameters, set again after the initial state file is loaded (its
  // parameters would otherwise replace them): a stored state plus overrides, e.g. a frozen Sox
  // ({epsC: 0, epsA: 0}) or one expert replayed ({play: 2}).
  std::vector<std::pair<std::string, double>> parameter_overrides;

 private:
  void report(const std::string& message);
  void reset_controller(const std::string& when, const std::string& consequence);

  std::unique_ptr<Controller> controller_;
  Wiring wiring_;
  std::uint64_t seed_;
  Drand48 rng_;
  Eigen::VectorXd x_ctrl_, y_ctrl_, y_teach_;
  std::unique_ptr<CrossMotorTeaching> cross_motor_;
  std::optional<RewardConfig> reward_config_;
  double reward_ = 0;
  bool reward_seen_ = false;  // no modulation before the first pose
  std::int64_t steps_ = 0;
  int resets_ = 0;
  bool initialised_ = false;
  bool finish_pending_ = false;  // act() ran the controller; finish_step() is due
};

// Builds an agent from an entry of the experiment's `agents:` list:
//   controller: {kind: sox, params: {epsC: 0.1}, state: file.txt (optional)}
//   wiring: {kind: one_to_one | derivative, noise: none | white | colored, strength, tau,
//            (derivative:) id, first, second, eps, scale}
//   controller.cross_motor: {threshold: 0.4, links: [{to, from, delay, weight}],
//                            chain: {shift: 1, delay: 1, weight: 1, wrap: false}}
//   reward: {kind: forward_speed | speed | goal, axis: x | y, goal: [x, y], scale: 1}
//   internals_interval: 1
// Unknown kinds or parameter names, out-of-range values: lpz::config::ConfigError naming
// file:line:key and the allowed names/range.
std::unique_ptr<AgentCore> make_agent_core(const lpz::config::Node& agent_entry, std::uint64_t seed);

// The `params:` mapping of a controller section applied to `controller` (returned as set); errors
// as in make_agent_core.
std::vector<std::pair<std::string, double>> apply_controller_params(Controller& controller,
                                                                    const lpz::config::Node& params);

// The `wiring:` of an agent entry alone (absent: one to one, no noise); errors as in make_agent_core.
Wiring read_wiring(const std::optional<lpz::config::Node>& wiring);

// A whole entry of the `agents:` list: who it is and what it drives, and its core.
//   {id, robot, robot_kind, take_over, seed (default: the experiment's), controller, wiring, internals_interval}
// Unknown keys fail as in make_agent_core. What controller_agent runs and what `lpz check` checks.
struct AgentEntry {
  std::string id;
  std::string robot;       // empty: the first free robot (of robot_kind, if given)
  std::string robot_kind;
  bool take_over = false;
  std::uint64_t seed = 0;
  std::unique_ptr<AgentCore> core;
};
AgentEntry read_agent_entry(const lpz::config::Node& entry, std::uint64_t experiment_seed);

}  // namespace lpz::ctrl
