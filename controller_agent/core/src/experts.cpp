// SPDX-License-Identifier: MIT
#include "lpz/ctrl/experts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lpz/ctrl/linalg.hpp"
#include "lpz/ctrl/ring_buffer.hpp"

namespace lpz::ctrl {

double penalised_error(double avg_error, double min_error, double penalty) {
  return avg_error * (1 + std::sqrt(penalty * std::max(0.0, avg_error - min_error)));
}

void rank_experts(const Eigen::VectorXd& value, Eigen::VectorXi& order, Eigen::VectorXi& rank) {
  const Eigen::Index k = value.size();
  if (order.size() != k) order.resize(k);
  if (rank.size() != k) rank.resize(k);
  for (Eigen::Index i = 0; i < k; ++i) order(i) = static_cast<int>(i);
  std::sort(order.data(), order.data() + k, [&](int a, int b) {
    return value(a) < value(b) || (value(a) == value(b) && a < b);
  });
  for (Eigen::Index r = 0; r < k; ++r) rank(order(r)) = static_cast<int>(r);
}

Experts::Experts() {
  declare({"experts", 8, 2, kMaxExperts, "number of experts K (applied at init)", true}, &experts_);
  declare({"hidden", 4, 1, 64, "hidden units of each expert (applied at init)", true}, &hidden_);
  declare({"epsExpert", 0.005, 0, 1, "learning rate of the experts"}, &eps_);
  declare({"lambda", 2, 0, 50, "competition: the expert of rank r learns with exp(-lambda r)"}, &lambda_);
  declare({"penalty", 5, 0, 100, "penalty for sub-optimal experts (error above their best)"}, &penalty_);
  declare({"tauE1", 20, 1, 1e5, "time scale of the short error average (steps)"}, &tau_short_);
  declare({"tauE2", 200, 1, 1e6, "time scale of the long error average, from which the best error is taken"},
          &tau_long_);
  declare({"tauW", 1000, 1, 1e7, "maturation: each win multiplies the winner's rate by 1 - 1/tauW"}, &tau_mature_);
  declare({"deltaMin", 0.001, 0, 1, "per 1000 steps: rise of every best error and rate factor (forgetting)"},
          &drift_);
  declare({"play", -1, -1, kMaxExperts - 1, "-1: learn; k: drive with expert k alone, learn nothing", true}, &play_);
  // The Sox's parameters under their own names, so an experts agent is tuned like a Sox agent.
  const auto& sox_decls = sox_.parameters();
  sox_params_.reserve(sox_decls.size());  // declare() keeps pointers: no reallocation after this
  for (const ParamDecl& d : sox_decls) {
    sox_params_.push_back(d.default_value);
    declare(d, &sox_params_.back());
  }

  // Logged internals: the competition, then the Sox's (prefixed "sox.").
  state_vector("error", &err_avg_, true);
  state_vector("penalised", &err_pen_, true);
  state_vector("min_error", &err_min_, true);
  state_vector("rate", &rate_, true);
  state_vector("wins", &wins_, true);
  state_scalar("winner", &winner_, true);
  state_scalar("winner_error", &winner_error_, true);
  include_state("sox.", sox_);
  // The rest: the experts themselves and what a restored controller needs to continue identically.
  state_matrix("W1", &W1_, false);
  state_vector("b1", &b1_, false);
  state_matrix("W2", &W2_, false);
  state_vector("b2", &b2_, false);
  state_vector("long_error", &err_long_, false);
  state_vector("last_error", &err_now_, false);
  state_matrix("x_history", &x_hist_, false);
  state_matrix("y_history", &y_hist_, false);
  state_counter("averages_started", &averages_started_);
  state_counter("t", &t_);
}

void Experts::check_play(double value, int experts) const {
  if (value >= experts)
    throw std::out_of_range("experts: parameter 'play' = " + std::to_string(static_cast<int>(value)) +
                            " names no expert; there are " + std::to_string(experts) + " (0.." +
                            std::to_string(experts - 1) + ", or -1 to learn)");
}

void Experts::on_parameter_set(const std::string& name) {
  for (std::size_t i = 0; i < sox_params_.size(); ++i) {
    if (sox_.parameters()[i].name != name) continue;
    sox_.set(name, sox_params_[i]);
    // a Sox parameter may change another's default (causeaware with useExtendedModel)
    for (std::size_t j = 0; j < sox_params_.size(); ++j) sox_params_[j] = sox_.get(sox_.parameters()[j].name);
    return;
  }
  if (name == "play") {
    // K is fixed once running: a value naming no expert is refused and the old one stays.
    if (initialised() && play_ >= k_) {
      const double bad = play_;
      play_ = valid_play_;
      check_play(bad, k_);
    }
    valid_play_ = play_;
  }
}

void Experts::check_restored_parameter(const std::string& name, double value) const {
  if (name == "play") check_play(value, k_);
}

void Experts::on_init(Drand48& rng) {
  check_play(play_, static_cast<int>(experts_));
  sox_.init(n_, m_, rng);  // draws nothing
  k_ = static_cast<int>(experts_);
  h_ = static_cast<int>(hidden_);
  const int k = k_, h = h_, in = input_size(), out = output_size();
  // Small random weights, as the reference's networks start: 0.05 U(-1, 1), expert by expert,
  // W1 then W2, row-major; biases 0.
  W1_.resize(k * h, in);
  W2_.resize(k * out, h);
  for (int e = 0; e < k; ++e) {
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < in; ++j) W1_(e * h + i, j) = 0.05 * rng.uniform();
    for (int i = 0; i < out; ++i)
      for (int j = 0; j < h; ++j) W2_(e * out + i, j) = 0.05 * rng.uniform();
  }
  b1_ = Eigen::VectorXd::Zero(k * h);
  b2_ = Eigen::VectorXd::Zero(k * out);
  for (Eigen::VectorXd* v : {&err_avg_, &err_long_, &err_min_, &err_pen_, &wins_, &err_now_}) *v = Eigen::VectorXd::Zero(k);
  rate_ = Eigen::VectorXd::Ones(k);
  x_hist_ = Eigen::MatrixXd::Zero(n_, kHistory);
  y_hist_ = Eigen::MatrixXd::Zero(m_, kHistory);
  winner_ = 0;
  winner_error_ = 0;
  t_ = 0;
  averages_started_ = 0;
  learn_pending_ = false;
  u_.resize(in);
  target_.resize(out);
  delta_out_.resize(out);
  delta_hid_.resize(h);
  act_.resize(h, k);
  out_.resize(out, k);
  order_.resize(k);
  rank_.resize(k);
}

void Experts::gather_input(std::int64_t t) {
  u_.head(n_) = x_hist_.col(ring_index(t, kHistory));
  u_.segment(n_, n_) = x_hist_.col(ring_index(t - 1, kHistory));
  u_.tail(m_) = y_hist_.col(ring_index(t - 1, kHistory));
}

void Experts::forward(int k) {
  const int h = hidden_count(), out = output_size(), in = input_size();
  for (int i = 0; i < h; ++i) {
    double z = b1_(k * h + i);
    for (int j = 0; j < in; ++j) z += W1_(k * h + i, j) * u_(j);
    act_(i, k) = std::tanh(z);
  }
  for (int r = 0; r < out; ++r) {
    double o = b2_(k * out + r);
    for (int i = 0; i < h; ++i) o += W2_(k * out + r, i) * act_(i, k);
    out_(r, k) = o;
  }
}

void Experts::predict(int k, const Eigen::VectorXd& u, Eigen::VectorXd& out) const {
  if (k < 0 || k >= expert_count() || u.size() != input_size())
    throw std::invalid_argument("experts: predict() needs an expert 0.." + std::to_string(expert_count() - 1) +
                                " and " + std::to_string(input_size()) + " inputs");
  const int h = hidden_count(), o = output_size();
  Eigen::VectorXd a(h);
  for (int i = 0; i < h; ++i) {
    double z = b1_(k * h + i);
    for (int j = 0; j < u.size(); ++j) z += W1_(k * h + i, j) * u(j);
    a(i) = std::tanh(z);
  }
  out.resize(o);
  for (int r = 0; r < o; ++r) {
    double v = b2_(k * o + r);
    for (int i = 0; i < h; ++i) v += W2_(k * o + r, i) * a(i);
    out(r) = v;
  }
}

void Experts::on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  on_act(x, y);
  on_finish_step();
}

void Experts::on_act(const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  x_hist_.col(ring_index(t_, kHistory)) = x;
  if (playing() >= 0) {
    // Replay: expert k's motor output for (x_t, x_{t-1}, y_{t-1}), clipped to the motor range.
    gather_input(t_);
    forward(playing());
    for (int i = 0; i < m_; ++i) y(i) = la::clip(1.0, out_(n_ + i, playing()));
    learn_pending_ = false;
  } else {
    sox_.act(x, y);
    learn_pending_ = t_ >= kLearnFrom;
  }
  y_hist_.col(ring_index(t_, kHistory)) = y;
  ++t_;
}

void Experts::on_finish_step() {
  if (playing() >= 0) return;
  sox_.finish_step();
  if (!learn_pending_) return;
  learn_pending_ = false;
  compete_and_learn();
}

// One competition step on the newest known pair: input u_{t-1} = (x_{t-1}, x_{t-2}, y_{t-2}),
// target (x_t, y_{t-1}) (t the step just acted).
void Experts::compete_and_learn() {
  const std::int64_t t = t_ - 1;
  const int k_count = expert_count(), h = hidden_count(), out = output_size(), in = input_size();
  gather_input(t - 1);
  target_.head(n_) = x_hist_.col(ring_index(t, kHistory));
  target_.tail(m_) = y_hist_.col(ring_index(t - 1, kHistory));

  for (int k = 0; k < k_count; ++k) {
    forward(k);
    double e = 0;
    for (int r = 0; r < out; ++r) e += (target_(r) - out_(r, k)) * (target_(r) - out_(r, k));
    err_now_(k) = e;
  }
  if (averages_started_ == 0) {
    // pessimistic start, as the reference: a best error is only taken once the long average came down
    err_avg_ = err_now_ * 20;
    err_long_ = err_now_ * 20;
    err_min_ = err_long_;
    averages_started_ = 1;
  }
  for (int k = 0; k < k_count; ++k) {
    err_avg_(k) = err_avg_(k) * (1 - 1 / tau_short_) + err_now_(k) * (1 / tau_short_);
    err_long_(k) = err_long_(k) * (1 - 1 / tau_long_) + err_now_(k) * (1 / tau_long_);
    // an expert that never won has no best error yet: nothing to be sub-optimal to
    err_pen_(k) = penalised_error(err_avg_(k), err_min_(k), penalty_);
  }
  rank_experts(err_pen_, order_, rank_);
  const int w = order_(0);
  winner_ = w;
  winner_error_ = err_avg_(w);
  err_min_(w) = std::min(err_min_(w), err_long_(w));
  wins_(w) += 1;

  // Winner takes most: gradient step on 1/2 |target - output|^2, rate eps * rate_k * exp(-lambda rank_k).
  for (int k = 0; k < k_count; ++k) {
    const double eps = eps_ * rate_(k) * std::exp(-lambda_ * rank_(k));
    if (eps == 0) continue;
    for (int r = 0; r < out; ++r) delta_out_(r) = target_(r) - out_(r, k);
    for (int i = 0; i < h; ++i) {  // back through W2 before it changes
      double s = 0;
      for (int r = 0; r < out; ++r) s += W2_(k * out + r, i) * delta_out_(r);
      delta_hid_(i) = s * (1 - act_(i, k) * act_(i, k));
    }
    for (int r = 0; r < out; ++r) {
      for (int i = 0; i < h; ++i) W2_(k * out + r, i) += eps * delta_out_(r) * act_(i, k);
      b2_(k * out + r) += eps * delta_out_(r);
    }
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < in; ++j) W1_(k * h + i, j) += eps * delta_hid_(i) * u_(j);
      b1_(k * h + i) += eps * 0.5 * delta_hid_(i);  // the reference's bias factor 0.5 of the hidden layer
    }
  }
  // Maturation of the winner, then the slow forgetting of every expert's best error and maturity.
  rate_(w) *= 1 - 1 / tau_mature_;
  const double drift = drift_ / 1000;
  for (int k = 0; k < k_count; ++k) {
    err_min_(k) += drift;
    rate_(k) = std::min(1.0, rate_(k) + drift);
  }
}

}  // namespace lpz::ctrl
