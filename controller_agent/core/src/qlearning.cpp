// SPDX-License-Identifier: MIT
#include "lpz/ctrl/qlearning.hpp"

#include <algorithm>
#include <iomanip>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

namespace lpz::ctrl {

QLearning::QLearning(int states, int actions, QLearningConfig config, Drand48& rng)
    : config_(config), rng_(rng) {
  if (states < 1 || actions < 1)
    throw std::invalid_argument("qlearning: needs at least one state and one action, got " + std::to_string(states) +
                                " states and " + std::to_string(actions) + " actions");
  s_.Q = Eigen::MatrixXd::Zero(states, actions);
  noisy_.resize(actions);
  reconfigure(config);
}

void QLearning::reconfigure(QLearningConfig config) {
  if (config.eligibility < 1) throw std::invalid_argument("qlearning: eligibility must be at least 1");
  if (config.reward_window < 1) throw std::invalid_argument("qlearning: reward_window must be at least 1");
  config_ = config;
  start();
}

void QLearning::start() {
  const Eigen::Index states = s_.Q.rows(), actions = s_.Q.cols();
  s_.Q.setZero();
  if (config_.random_init)
    for (Eigen::Index s = 0; s < states; ++s)
      for (Eigen::Index a = 0; a < actions; ++a) s_.Q(s, a) = 0.01 * rng_.uniform();
  const Eigen::Index ring = config_.eligibility + 1;
  s_.states = Eigen::VectorXd::Zero(ring);
  s_.actions = Eigen::VectorXd::Zero(ring);
  s_.rewards = Eigen::VectorXd::Zero(ring);
  s_.window = Eigen::VectorXd::Zero(config_.reward_window);
  s_.window_sum = 0;
  s_.t = 0;
}

void QLearning::set_rates(double eps, double discount, double exploration, bool sarsa) {
  config_.eps = eps;
  config_.discount = discount;
  config_.exploration = exploration;
  config_.sarsa = sarsa;
}

int QLearning::select(int state) {
  const Eigen::MatrixXd& Q = s_.Q;
  if (state < 0 || state >= Q.rows())
    throw std::out_of_range("qlearning: state " + std::to_string(state) + " outside [0, " + std::to_string(Q.rows()) + ")");
  for (Eigen::Index a = 0; a < Q.cols(); ++a) noisy_(a) = Q(state, a) + 0.001 * rng_.uniform();
  Eigen::Index best = 0;
  noisy_.maxCoeff(&best);
  if (rng_.next() < config_.exploration) best = static_cast<Eigen::Index>(rng_.next() * static_cast<double>(Q.cols()));
  return static_cast<int>(std::min<Eigen::Index>(best, Q.cols() - 1));
}

double QLearning::learn(int state, int action, double reward, double rate_factor) {
  Eigen::MatrixXd& Q = s_.Q;
  if (state < 0 || state >= Q.rows() || action < 0 || action >= Q.cols())
    throw std::out_of_range("qlearning: (state " + std::to_string(state) + ", action " + std::to_string(action) +
                            ") outside the table " + std::to_string(Q.rows()) + " x " + std::to_string(Q.cols()));
  const std::int64_t ring = config_.eligibility + 1;
  auto at = [ring](std::int64_t t) { return static_cast<Eigen::Index>(t % ring); };
  auto index = [](double v) { return static_cast<Eigen::Index>(v); };
  const std::int64_t t = s_.t;
  s_.states(at(t)) = state;
  s_.actions(at(t)) = action;
  s_.rewards(at(t)) = reward;
  const Eigen::Index w = static_cast<Eigen::Index>(t % config_.reward_window);
  s_.window_sum += reward - s_.window(w);
  s_.window(w) = reward;
  // the transition that ended i steps ago, with a rate falling linearly over the eligibility
  for (int i = 1; i <= config_.eligibility && t - i >= 0; ++i) {
    const Eigen::Index s = index(s_.states(at(t - i))), a = index(s_.actions(at(t - i)));
    const Eigen::Index s1 = index(s_.states(at(t - i + 1))), a1 = index(s_.actions(at(t - i + 1)));
    const double r = s_.rewards(at(t - i));
    const double next = config_.sarsa ? Q(s1, a1) : Q.row(s1).maxCoeff();
    const double rate = config_.eps * (1.0 - static_cast<double>(i - 1) / config_.eligibility) * rate_factor;
    Q(s, a) += rate * (r + config_.discount * next - Q(s, a));
  }
  s_.t = t + 1;
  return Q(state, action);
}

double QLearning::mean_reward() const {
  const std::int64_t n = std::min<std::int64_t>(s_.t, config_.reward_window);
  return n > 0 ? s_.window_sum / static_cast<double>(n) : 0.0;
}

void QLearning::store(std::ostream& out) const {
  const Eigen::MatrixXd& Q = s_.Q;
  out << std::setprecision(17) << "qlearning " << Q.rows() << " " << Q.cols() << " " << s_.t << "\nQ";
  for (Eigen::Index s = 0; s < Q.rows(); ++s)
    for (Eigen::Index a = 0; a < Q.cols(); ++a) out << " " << Q(s, a);
  out << "\nhistory";
  for (Eigen::Index i = 0; i < s_.states.size(); ++i)
    out << " " << s_.states(i) << " " << s_.actions(i) << " " << s_.rewards(i);
  out << "\nwindow " << s_.window_sum;
  for (Eigen::Index i = 0; i < s_.window.size(); ++i) out << " " << s_.window(i);
  out << "\n";
}

void QLearning::restore(std::istream& in) {
  auto fail = [](const std::string& m) { throw std::runtime_error("qlearning state: " + m); };
  std::string word;
  Eigen::Index rows = 0, cols = 0;
  State n;
  if (!(in >> word >> rows >> cols >> n.t) || word != "qlearning") fail("expected 'qlearning <states> <actions> <steps>'");
  if (rows != s_.Q.rows() || cols != s_.Q.cols())
    fail("the file holds a " + std::to_string(rows) + " x " + std::to_string(cols) + " table, this one is " +
         std::to_string(s_.Q.rows()) + " x " + std::to_string(s_.Q.cols()));
  n.Q.resize(rows, cols);
  if (!(in >> word) || word != "Q") fail("expected 'Q'");
  for (Eigen::Index s = 0; s < rows; ++s)
    for (Eigen::Index a = 0; a < cols; ++a)
      if (!(in >> n.Q(s, a))) fail("Q: unexpected end or a non-number");
  n.states.resize(s_.states.size());
  n.actions.resize(s_.actions.size());
  n.rewards.resize(s_.rewards.size());
  n.window.resize(s_.window.size());
  if (!(in >> word) || word != "history") fail("expected 'history' (the file may have another eligibility)");
  for (Eigen::Index i = 0; i < n.states.size(); ++i)
    if (!(in >> n.states(i) >> n.actions(i) >> n.rewards(i))) fail("history: unexpected end or a non-number");
  if (!(in >> word >> n.window_sum) || word != "window") fail("expected 'window <sum>'");
  for (Eigen::Index i = 0; i < n.window.size(); ++i)
    if (!(in >> n.window(i))) fail("window: unexpected end or a non-number");
  s_ = std::move(n);
}

}  // namespace lpz::ctrl
