// SPDX-License-Identifier: MIT
// The simple controllers users reach for: sine generator, constant/zero motors, motor babbling.
#pragma once

#include "lpz/ctrl/controller.hpp"

namespace lpz::ctrl {

// y_i = amplitude * sin(2 pi t / period_i + phase_i), t = 0, 1, ... (the step count).
// period_i = period[i] if set (> 0) else period; phase_i = i * phaseshift * pi + phase[i].
// Per-motor overrides exist for the first kMaxPerMotor motors.
class SineController final : public Controller {
 public:
  static constexpr int kMaxPerMotor = 16;
  SineController();
  const char* kind() const override { return "sine"; }

 protected:
  void on_init(Drand48& rng) override;
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;

 private:
  double period_, amplitude_, phaseshift_;
  double period_i_[kMaxPerMotor];
  double phase_i_[kMaxPerMotor];
  std::int64_t t_ = 0;
};

// y_i = value for every motor (value 0: the zero controller); with per_motor = 1, y_i = value[i]
// for the first kMaxPerMotor motors (a fixed manoeuvre, e.g. turning on the spot).
class ConstantController final : public Controller {
 public:
  static constexpr int kMaxPerMotor = 16;
  ConstantController();
  const char* kind() const override { return "constant"; }

 protected:
  void on_init(Drand48& rng) override;
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;

 private:
  double value_, per_motor_;
  double value_i_[kMaxPerMotor];
};

// Motor babbling: y_i = amplitude * U(-1, 1) from the agent's generator (m draws per step, in
// motor order), for model learning.
class BabblingController final : public Controller {
 public:
  BabblingController();
  const char* kind() const override { return "babbling"; }

 protected:
  void on_init(Drand48& rng) override;
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override;

 private:
  double amplitude_;
  Drand48* rng_ = nullptr;
};

}  // namespace lpz::ctrl
