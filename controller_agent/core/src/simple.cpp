// SPDX-License-Identifier: MIT
#include "lpz/ctrl/simple.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace lpz::ctrl {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

SineController::SineController() {
  declare({"period", 50, 2, 1e6, "period of the sine in steps"}, &period_);
  declare({"amplitude", 1, 0, 1, "amplitude of the sine"}, &amplitude_);
  declare({"phaseshift", 1, -2, 2, "phase difference between neighbouring motors, in units of pi"}, &phaseshift_);
  for (int i = 0; i < kMaxPerMotor; ++i)
    declare({"period[" + std::to_string(i) + "]", 0, 0, 1e6, "period of motor " + std::to_string(i) +
                                                                 " in steps (0: use period)"},
            &period_i_[i]);
  for (int i = 0; i < kMaxPerMotor; ++i)
    declare({"phase[" + std::to_string(i) + "]", 0, -2 * kPi, 2 * kPi,
             "extra phase of motor " + std::to_string(i) + " [rad]"},
            &phase_i_[i]);
  state_counter("t", &t_);
}

void SineController::on_init(Drand48&) { t_ = 0; }

void SineController::on_step(const Eigen::VectorXd&, Eigen::VectorXd& y) {
  for (int i = 0; i < m_; ++i) {
    const bool own = i < kMaxPerMotor;
    const double period = own && period_i_[i] > 0 ? period_i_[i] : period_;
    const double phase = i * phaseshift_ * kPi + (own ? phase_i_[i] : 0.0);
    y(i) = amplitude_ * std::sin(2 * kPi * static_cast<double>(t_) / period + phase);
  }
  ++t_;
}

ConstantController::ConstantController() {
  declare({"value", 0, -1, 1, "value of every motor (0: zero controller)"}, &value_);
  declare({"per_motor", 0, 0, 1, "1: motor i takes value[i] (the first 16 motors)", true}, &per_motor_);
  for (int i = 0; i < kMaxPerMotor; ++i)
    declare({"value[" + std::to_string(i) + "]", 0, -1, 1, "value of motor " + std::to_string(i) + " with per_motor"},
            &value_i_[i]);
}
void ConstantController::on_init(Drand48&) {}
void ConstantController::on_step(const Eigen::VectorXd&, Eigen::VectorXd& y) {
  y.setConstant(value_);
  if (per_motor_ != 0)
    for (int i = 0; i < std::min<int>(m_, kMaxPerMotor); ++i) y(i) = value_i_[i];
}

BabblingController::BabblingController() {
  declare({"amplitude", 1, 0, 1, "motors are uniform in [-amplitude, amplitude]"}, &amplitude_);
}
void BabblingController::on_init(Drand48& rng) { rng_ = &rng; }
void BabblingController::on_step(const Eigen::VectorXd&, Eigen::VectorXd& y) {
  for (int i = 0; i < m_; ++i) y(i) = rng_->uniform() * amplitude_;
}

}  // namespace lpz::ctrl
