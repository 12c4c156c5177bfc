// SPDX-License-Identifier: MIT
// QPrimitives: a high-level controller that, every `interval` steps, discretises the sensors into
// a state, chooses one of its primitives (stored controllers of any kind, with parameter overrides)
// by tabular Q-learning, drives with it until the next choice, and learns from a reward computed
// from the sensors (or given from outside, e.g. the agent's pose reward). As SelfOrg's
// ClassicReinforce/MultiReinforce. Equations and choices: docs/controllers.md, "Q-learning over
// primitives". The class knows no files: the primitives come built (make_agent_core reads them).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lpz/config.hpp"
#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/qlearning.hpp"

namespace lpz::ctrl {

// One primitive: a controller, either restored from a stored state (initialised already, its
// stored state is what reset() returns to) or fresh (initialised by QPrimitives::init).
struct Primitive {
  std::unique_ptr<Controller> controller;
  std::string where;  // "file:line: key: " of its configuration, for messages
};

// The discrete state: in each group, each listed sensor's |x_i| falls into one of
// thresholds.size() + 1 bins (bin k: thresholds[k-1] <= |x_i| < thresholds[k]); the state is the
// mixed-radix number of all the bins, the first sensor of the first group the lowest digit.
struct StateBins {
  struct Group {
    std::vector<int> sensors;
    std::vector<double> thresholds;  // ascending
  };
  std::vector<Group> groups;
  int count() const;  // product over the sensors of their bin counts
  int state_of(const Eigen::VectorXd& x) const;
};

// The reward from the robot's own sensors (obstacle avoidance): proximity p = max |x_i| over the
// `proximity` sensors, speed v = mean of the `speed` sensors, turning w = (max - min) / 2 of them,
// stall s = mean |y_k - x_speed[k]| (speed sensor k measures what motor k was told: a blocked
// wheel lags its command).
struct SensorReward {
  std::vector<int> speed, proximity;
};

class QPrimitives final : public Controller {
 public:
  // std::invalid_argument for no primitives or no state sensors. The reward of a step is the
  // one given by set_reward() (the agent's pose reward; 0 without) plus the sensor reward (0 when
  // `reward` lists no sensors).
  QPrimitives(std::vector<Primitive> primitives, StateBins bins, SensorReward reward);
  const char* kind() const override { return "qprimitives"; }

  int primitive_count() const { return static_cast<int>(primitives_.size()); }
  const Controller& primitive(int i) const { return *primitives_[static_cast<std::size_t>(i)].controller; }
  const StateBins& bins() const { return bins_; }
  bool has_sensor_reward() const { return !reward_.speed.empty() || !reward_.proximity.empty(); }
  const Eigen::MatrixXd& Q() const { return learner_.Q(); }
  int chosen() const { return static_cast<int>(action_); }
  int state() const { return static_cast<int>(state_); }
  // The reward of one step from the sensors x and the motors of the step before, y_last (the rule
  // above, with the current parameters).
  double sensor_reward(const Eigen::VectorXd& x, const Eigen::VectorXd& y_last) const;

  bool supports_reward() const override { return true; }
  void set_reward(double r) override { external_reward_ = r; }

 protected:
  void on_init(Drand48& rng) override;
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;
  void on_parameter_set(const std::string& name) override;
  void check_dimensions(int n_sensors, int n_motors) const override;

 private:
  QLearningConfig learner_config() const;

  std::vector<Primitive> primitives_;
  std::vector<bool> fresh_;  // initialised by on_init (no stored state)
  StateBins bins_;
  SensorReward reward_;
  // parameters
  double interval_, eps_, discount_, exploration_, eligibility_, sarsa_, blend_;
  double near_, penalty_, turn_, proximity_, stall_;
  // state
  Drand48 rng_;  // exploration and tie noise (seeded from the agent's generator at init)
  QLearning learner_;
  double state_ = 0, action_ = 0, step_reward_ = 0, interval_reward_ = 0, reward_sum_ = 0;
  std::int64_t previous_action_ = 0, since_choice_ = 0, t_ = 0;
  double external_reward_ = 0;
  Eigen::VectorXd y_previous_;  // the previous primitive's motors while fading
  Eigen::VectorXd y_last_;      // the motors of the last step (for the stall term)
};

// The controller section of an agent entry with kind qprimitives (what make_agent_core calls):
//   primitives: [{state: FILE, kind: K, params: {...}}, ...]   state and/or kind
//   q_state: {sensors: [i, ...], thresholds: [t, ...]}
//   q_reward: {speed: [i, ...], proximity: [i, ...]}          optional
// Reads each stored state (resolved as lpz::config::resolve_file), restores it into a controller of
// the file's kind and applies the overrides. Bad input: lpz::config::ConfigError naming file:line:key.
std::unique_ptr<QPrimitives> read_qprimitives(const lpz::config::Node& controller_section);

}  // namespace lpz::ctrl
