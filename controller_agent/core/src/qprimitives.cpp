// SPDX-License-Identifier: MIT
#include "lpz/ctrl/qprimitives.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lpz::ctrl {

int StateBins::count() const {
  int c = 1;
  for (const Group& g : groups)
    for (std::size_t i = 0; i < g.sensors.size(); ++i) c *= static_cast<int>(g.thresholds.size()) + 1;
  return c;
}

int StateBins::state_of(const Eigen::VectorXd& x) const {
  int state = 0, digit = 1;
  for (const Group& g : groups) {
    const int bins = static_cast<int>(g.thresholds.size()) + 1;
    for (int sensor : g.sensors) {
      const double v = std::abs(x(sensor));
      int bin = 0;
      while (bin < bins - 1 && v >= g.thresholds[static_cast<std::size_t>(bin)]) ++bin;
      state += bin * digit;
      digit *= bins;
    }
  }
  return state;
}

namespace {
int checked_state_count(const StateBins& bins) {
  double states = 1;
  for (const StateBins::Group& g : bins.groups) {
    if (g.sensors.empty()) throw std::invalid_argument("qprimitives: a state group needs at least one sensor");
    if (!std::is_sorted(g.thresholds.begin(), g.thresholds.end()))
      throw std::invalid_argument("qprimitives: the state's thresholds must be ascending");
    states *= std::pow(static_cast<double>(g.thresholds.size() + 1), static_cast<double>(g.sensors.size()));
  }
  if (bins.groups.empty()) throw std::invalid_argument("qprimitives: the state needs at least one sensor");
  if (states > 100000) throw std::invalid_argument("qprimitives: more than 100000 states (fewer sensors or thresholds)");
  return bins.count();
}
int checked_primitive_count(const std::vector<Primitive>& primitives) {
  if (primitives.empty()) throw std::invalid_argument("qprimitives: needs at least one primitive");
  for (const Primitive& p : primitives)
    if (!p.controller) throw std::invalid_argument("qprimitives: a primitive without a controller");
  return static_cast<int>(primitives.size());
}
}  // namespace

QPrimitives::QPrimitives(std::vector<Primitive> primitives, StateBins bins, SensorReward reward)
    : primitives_(std::move(primitives)),
      bins_(std::move(bins)),
      reward_(std::move(reward)),
      learner_(checked_state_count(bins_), checked_primitive_count(primitives_), QLearningConfig{}, rng_) {
  declare({"interval", 25, 1, 100000, "steps between two choices of a primitive", true}, &interval_);
  declare({"eps", 0.1, 0, 1, "learning rate of the Q-table"}, &eps_);
  declare({"discount", 0.9, 0, 1, "discount of future rewards (per choice)"}, &discount_);
  declare({"exploration", 0.1, 0, 1, "probability of choosing a primitive at random"}, &exploration_);
  declare({"eligibility", 1, 1, 100, "choices back that each learning step updates (applied at init)", true},
          &eligibility_);
  declare({"sarsa", 0, 0, 1, "1: SARSA target (the next choice's value) instead of the best value", true}, &sarsa_);
  declare({"blend", 4, 0, 1000, "steps over which a new primitive's motors fade in (at most interval / 2)", true},
          &blend_);
  declare({"near", 0.6, 0, 1, "proximity above which the step's reward is -penalty"}, &near_);
  declare({"penalty", 1, 0, 100, "reward of a step closer than near"}, &penalty_);
  declare({"turn", 0.5, 0, 10, "weight of turning (half the spread of the speed sensors) in the reward"}, &turn_);
  declare({"proximity", 0, 0, 10, "weight of the proximity in the reward below near"}, &proximity_);
  declare({"stall", 0, 0, 10, "weight of the wheels' lag behind their commands (blocked) in the reward"}, &stall_);

  // Logged internals: the choice and its reward, then the table.
  state_scalar("state", &state_, true);
  state_scalar("action", &action_, true);
  state_scalar("reward", &step_reward_, true);
  state_scalar("interval_reward", &interval_reward_, true);
  QLearning::State& q = learner_.state();
  state_matrix("Q", &q.Q, true);
  // The rest, so that a restored controller continues identically.
  state_vector("q_states", &q.states, false);
  state_vector("q_actions", &q.actions, false);
  state_vector("q_rewards", &q.rewards, false);
  state_vector("q_window", &q.window, false);
  state_scalar("q_window_sum", &q.window_sum, false);
  state_counter("q_t", &q.t);
  state_scalar("reward_sum", &reward_sum_, false);
  state_vector("y_last", &y_last_, false);
  state_counter("previous_action", &previous_action_);
  state_counter("since_choice", &since_choice_);
  state_counter("t", &t_);
  state_generator("rng", &rng_);
  fresh_.resize(primitives_.size());
  for (std::size_t i = 0; i < primitives_.size(); ++i) {
    fresh_[i] = !primitives_[i].controller->initialised();
    state_child("primitive[" + std::to_string(i) + "]", primitives_[i].controller.get());
  }
}

QLearningConfig QPrimitives::learner_config() const {
  QLearningConfig c;
  c.eps = eps_;
  c.discount = discount_;
  c.exploration = exploration_;
  c.eligibility = as_int(eligibility_);
  c.sarsa = sarsa_ != 0;
  return c;
}

void QPrimitives::check_dimensions(int n, int m) const {
  Controller::check_dimensions(n, m);
  auto check = [n](const std::vector<int>& sensors, const char* what) {
    for (int s : sensors)
      if (s < 0 || s >= n)
        throw std::invalid_argument(std::string("qprimitives: ") + what + " sensor " + std::to_string(s) +
                                    " does not exist; the robot's controller has " + std::to_string(n) + " sensors");
  };
  for (const StateBins::Group& g : bins_.groups) check(g.sensors, "state");
  check(reward_.speed, "reward speed");
  check(reward_.proximity, "reward proximity");
  for (std::size_t i = 0; i < primitives_.size(); ++i) {
    const Controller& c = *primitives_[i].controller;
    if (!fresh_[i] && (c.sensor_count() != n || c.motor_count() != m))
      throw std::invalid_argument(primitives_[i].where + "the stored '" + c.kind() + "' controller is for " +
                                  std::to_string(c.sensor_count()) + " sensors x " + std::to_string(c.motor_count()) +
                                  " motors, the robot's controller has " + std::to_string(n) + " x " +
                                  std::to_string(m));
  }
}

void QPrimitives::on_init(Drand48& rng) {
  // one draw from the agent's generator seeds the learner's own (exploration and tie noise)
  rng_.seed_with(static_cast<std::uint64_t>(rng.next() * 4294967296.0));
  for (std::size_t i = 0; i < primitives_.size(); ++i) {
    Controller& c = *primitives_[i].controller;
    if (fresh_[i])
      c.init(n_, m_, rng);
    else
      c.reset();  // back to the stored state
  }
  learner_.reconfigure(learner_config());
  state_ = action_ = step_reward_ = interval_reward_ = reward_sum_ = 0;
  previous_action_ = since_choice_ = t_ = 0;
  y_previous_ = Eigen::VectorXd::Zero(m_);
  y_last_ = Eigen::VectorXd::Zero(m_);
}

void QPrimitives::on_parameter_set(const std::string& name) {
  if (name == "eps" || name == "discount" || name == "exploration" || name == "sarsa")
    learner_.set_rates(eps_, discount_, exploration_, sarsa_ != 0);
}

double QPrimitives::sensor_reward(const Eigen::VectorXd& x, const Eigen::VectorXd& y_last) const {
  double proximity = 0;
  for (int i : reward_.proximity) proximity = std::max(proximity, std::abs(x(i)));
  if (!reward_.proximity.empty() && proximity > near_) return -penalty_;
  double speed = 0, lo = 0, hi = 0;
  for (std::size_t k = 0; k < reward_.speed.size(); ++k) {
    const double v = x(reward_.speed[k]);
    speed += v;
    lo = k == 0 ? v : std::min(lo, v);
    hi = k == 0 ? v : std::max(hi, v);
  }
  double stall = 0;
  int stall_terms = 0;
  for (std::size_t k = 0; k < reward_.speed.size() && static_cast<Eigen::Index>(k) < y_last.size(); ++k, ++stall_terms)
    stall += std::abs(y_last(static_cast<Eigen::Index>(k)) - x(reward_.speed[k]));
  if (stall_terms > 0) stall /= stall_terms;
  if (!reward_.speed.empty()) speed /= static_cast<double>(reward_.speed.size());
  return speed - turn_ * (hi - lo) / 2 - proximity_ * proximity - stall_ * stall;
}

void QPrimitives::on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  // x shows what the motors of the last step did: its reward belongs to the running choice
  // the agent's reward (0 without one) plus the sensors' (if configured)
  step_reward_ = external_reward_ + (has_sensor_reward() ? sensor_reward(x, y_last_) : 0.0);
  if (t_ > 0) reward_sum_ += step_reward_;
  const std::int64_t interval = as_int(interval_);
  if (t_ == 0 || since_choice_ >= interval) {
    if (t_ > 0) {
      interval_reward_ = reward_sum_ / static_cast<double>(since_choice_);
      learner_.learn(static_cast<int>(state_), static_cast<int>(action_), interval_reward_);
    }
    reward_sum_ = 0;
    since_choice_ = 0;
    state_ = bins_.state_of(x);
    previous_action_ = static_cast<std::int64_t>(action_);
    action_ = learner_.select(static_cast<int>(state_));
    if (t_ == 0) previous_action_ = static_cast<std::int64_t>(action_);  // nothing to fade from
  }
  const auto chosen = static_cast<std::size_t>(action_);
  primitives_[chosen].controller->step(x, y);
  // the first steps after a switch fade from the previous primitive's motors to the new one's
  const double slide = std::min(blend_, static_cast<double>(interval) / 2);
  const double ts = static_cast<double>(since_choice_);
  if (ts < slide && previous_action_ != static_cast<std::int64_t>(chosen)) {
    primitives_[static_cast<std::size_t>(previous_action_)].controller->step(x, y_previous_);
    const double w = ts / slide;
    for (int i = 0; i < m_; ++i) y(i) = y_previous_(i) * (1 - w) + y(i) * w;
  }
  y_last_ = y;
  ++since_choice_;
  ++t_;
}

}  // namespace lpz::ctrl
