// SPDX-License-Identifier: MIT
// Tabular Q-learning over a discrete state and a discrete set of actions (e.g. behaviour
// primitives), with exploration, discount and eligibility over the last steps, as SelfOrg's
// QLearning. Equations and choices: docs/controllers.md, "Q-learning".
#pragma once

#include <cstdint>
#include <iosfwd>
#include <vector>

#include <Eigen/Dense>

#include "lpz/ctrl/drand48.hpp"

namespace lpz::ctrl {

struct QLearningConfig {
  double eps = 0.1;          // learning rate
  double discount = 0.9;     // gamma
  double exploration = 0.1;  // probability of a random action
  int eligibility = 1;       // steps back that each learning step updates (>= 1)
  bool sarsa = false;        // SARSA target instead of max_a Q
  bool random_init = false;  // Q = 0.01 U(-1, 1) instead of 0
  int reward_window = 50;    // steps of the running mean reward (for logging)
};

class QLearning {
 public:
  // std::invalid_argument for states or actions < 1, eligibility < 1 or reward_window < 1.
  QLearning(int states, int actions, QLearningConfig config, Drand48& rng);

  // Greedy action of `state` (ties broken by 0.001 U(-1, 1) noise), a uniformly random one with
  // probability `exploration`. Draws actions + 1 numbers (+1 when exploring).
  int select(int state);
  // Records (state, action, reward) of this step and updates the last `eligibility` steps;
  // returns Q(state, action).
  double learn(int state, int action, double reward, double rate_factor = 1);

  const Eigen::MatrixXd& Q() const { return s_.Q; }
  const QLearningConfig& config() const { return config_; }
  void set_exploration(double e) { config_.exploration = e; }
  // The rates and flags that may change while learning (eps, discount, exploration, sarsa);
  // eligibility, reward_window and random_init stay as constructed (reconfigure changes those).
  void set_rates(double eps, double discount, double exploration, bool sarsa);
  // A new configuration and a fresh start: the table as at construction, no history.
  void reconfigure(QLearningConfig config);
  double mean_reward() const;  // over the last reward_window learning steps
  std::int64_t steps() const { return s_.t; }

  void store(std::ostream& out) const;
  void restore(std::istream& in);  // std::runtime_error naming what does not match

  // Everything that changes while learning, for a controller that keeps the learner's state
  // with its own (Controller::state_matrix etc.): the table, the last eligibility + 1 steps
  // (state, action, reward; ring indexed by step % (eligibility + 1)), the reward window.
  struct State {
    Eigen::MatrixXd Q;
    Eigen::VectorXd states, actions, rewards;  // whole numbers in the first two
    Eigen::VectorXd window;
    double window_sum = 0;
    std::int64_t t = 0;
  };
  State& state() { return s_; }

 private:
  void start();

  QLearningConfig config_;
  Drand48& rng_;
  State s_;
  Eigen::VectorXd noisy_;
};

}  // namespace lpz::ctrl
