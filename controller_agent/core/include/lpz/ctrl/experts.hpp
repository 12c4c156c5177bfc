// SPDX-License-Identifier: MIT
// Competing experts: behaviour primitives acquired from the homeokinetic controller. The
// controller drives the robot with a Sox and keeps K small networks ("experts"), each mapping
// the recent sensor/motor history to the next sensors and to the motor command Sox gave. They
// compete: the expert with the lowest penalised error wins, the winner learns most and the
// others less with their rank (winner takes most). With `play` = k the controller instead drives
// with expert k alone and learns nothing: a stored primitive replayed.
// Equations, where they come from and our choices: docs/controllers.md, "Competing experts".
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/sox.hpp"

namespace lpz::ctrl {

// The competition rules, pure functions of the error statistics.
// Penalised error: M = E (1 + sqrt(penalty * max(0, E - E_min))): an expert that is worse than it
// used to be (E above its best E_min) is penalised, so it does not win (and is not overwritten) on
// behaviour it does not know.
double penalised_error(double avg_error, double min_error, double penalty);
// rank[k] = position of expert k when sorted by value, ties by index (rank 0: the winner);
// `order` is a workspace of the same size. No allocation when both have the size.
void rank_experts(const Eigen::VectorXd& value, Eigen::VectorXi& order, Eigen::VectorXi& rank);

class Experts final : public Controller {
 public:
  static constexpr int kMaxExperts = 64;
  static constexpr int kHistory = 3;      // x_t, x_{t-1}, x_{t-2} (and the same for y)
  static constexpr int kLearnFrom = 10;   // experts learn from step index 10 on, when Sox starts learning
  Experts();
  const char* kind() const override { return "experts"; }
  // Teaching and reward go to the Sox (the experts learn whatever behaviour it then shows).
  bool supports_teaching() const override { return true; }
  void set_motor_teaching(const Eigen::VectorXd& y_teaching) override { sox_.set_motor_teaching(y_teaching); }
  void set_sensor_teaching(const Eigen::VectorXd& x_teaching) override { sox_.set_sensor_teaching(x_teaching); }
  bool supports_reward() const override { return true; }
  void set_reward(double r) override { sox_.set_reward(r); }

  // Network input (x_t, x_{t-1}, y_{t-1}) and output (x_{t+1}, y_t) sizes.
  int input_size() const { return 2 * n_ + m_; }
  int output_size() const { return n_ + m_; }
  // K and H as sized at init (the parameters `experts`, `hidden` take effect at the next init).
  int expert_count() const { return k_; }
  int hidden_count() const { return h_; }
  // Expert k's weights: rows [k H, (k+1) H) of W1/b1, rows [k O, (k+1) O) of W2/b2 (O = output_size()).
  const Eigen::MatrixXd& W1() const { return W1_; }
  const Eigen::VectorXd& b1() const { return b1_; }
  const Eigen::MatrixXd& W2() const { return W2_; }
  const Eigen::VectorXd& b2() const { return b2_; }
  const Eigen::VectorXd& errors() const { return err_avg_; }       // short average E1
  const Eigen::VectorXd& long_errors() const { return err_long_; }  // long average E2
  const Eigen::VectorXd& min_errors() const { return err_min_; }
  const Eigen::VectorXd& penalised() const { return err_pen_; }
  const Eigen::VectorXd& rate_factors() const { return rate_; }  // maturation: 1 young, -> 0 mature
  const Eigen::VectorXd& wins() const { return wins_; }
  int winner() const { return static_cast<int>(winner_); }
  const Sox& sox() const { return sox_; }
  std::int64_t time() const { return t_; }

  // Expert k's output (x_{t+1}, y_t) for an input u (input_size() values), no state change.
  void predict(int k, const Eigen::VectorXd& u, Eigen::VectorXd& out) const;

 protected:
  void on_init(Drand48& rng) override;
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;
  void on_act(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;
  void on_finish_step() override;
  void on_parameter_set(const std::string& name) override;
  void check_restored_parameter(const std::string& name, double value) const override;

 private:
  int playing() const { return static_cast<int>(play_); }
  void check_play(double value, int experts) const;
  void gather_input(std::int64_t t);  // u = (x_t, x_{t-1}, y_{t-1}) into u_
  void forward(int k);                // expert k on u_: hidden act_.col(k), output out_.col(k)
  void compete_and_learn();

  Sox sox_;
  std::vector<double> sox_params_;  // the Sox's parameters, declared as ours (same names)

  // parameters
  double experts_, hidden_, eps_, lambda_, penalty_, tau_short_, tau_long_, tau_mature_, drift_, play_;

  // state (stored)
  Eigen::MatrixXd W1_, W2_;  // stacked: expert k's rows as above
  Eigen::VectorXd b1_, b2_;
  Eigen::VectorXd err_avg_, err_long_, err_min_, err_pen_, rate_, wins_, err_now_;
  Eigen::MatrixXd x_hist_, y_hist_;  // rings of kHistory columns
  double winner_ = 0, winner_error_ = 0;
  std::int64_t t_ = 0;
  std::int64_t averages_started_ = 0;

  // workspaces
  Eigen::VectorXd u_, target_, delta_out_, delta_hid_;
  Eigen::MatrixXd act_, out_;  // hidden activations (H x K), outputs (O x K) of the last forward passes
  Eigen::VectorXi order_, rank_;
  int k_ = 0, h_ = 0;
  double valid_play_ = -1;  // the last accepted `play` (kept when a value names no expert)
  bool learn_pending_ = false;
};

}  // namespace lpz::ctrl
