// SPDX-License-Identifier: MIT
// Shaping by a reward: the pose reward by hand, the modulation of Sox's and InvertMotorNStep's
// controller update, the agent holding the reward between poses, state and configuration.
#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/invertmotornstep.hpp"
#include "lpz/ctrl/reward.hpp"
#include "lpz/ctrl/sox.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::agent_entry;
using lpz::ctrl::test::bit_equal;
using lpz::ctrl::test::config_error;

namespace {
PoseSample pose_at(double px, double py, double yaw, double vx, double vy) {
  PoseSample p;
  p.position = {px, py, 0.1};
  p.orientation = {0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
  p.linear_velocity = {vx, vy, 5.0};  // vertical velocity never counts
  return p;
}
}  // namespace

TEST(PoseReward, ForwardSpeedAlongTheHeading) {
  RewardConfig c;
  const double pi = std::acos(-1.0);
  // heading 90 degrees: the body's x axis points along world y
  EXPECT_NEAR(pose_reward(c, pose_at(0, 0, pi / 2, 0.3, 2.0)), 2.0, 1e-12);
  EXPECT_NEAR(pose_reward(c, pose_at(0, 0, pi, 0.3, 2.0)), -0.3, 1e-12);
  c.forward_axis = 1;  // body y at yaw 90 degrees points along world -x
  EXPECT_NEAR(pose_reward(c, pose_at(0, 0, pi / 2, 0.3, 2.0)), -0.3, 1e-12);
  c.scale = 2;
  EXPECT_NEAR(pose_reward(c, pose_at(0, 0, 0, 0.3, 2.0)), 4.0, 1e-12);
}

TEST(PoseReward, SpeedAndGoal) {
  RewardConfig c;
  c.kind = RewardKind::speed;
  EXPECT_NEAR(pose_reward(c, pose_at(0, 0, 1.0, 3, 4)), 5.0, 1e-12);
  c.kind = RewardKind::goal;
  c.goal = {4, 5};
  EXPECT_NEAR(pose_reward(c, pose_at(1, 1, 0, 1, 0)), 0.6, 1e-12);  // towards (3, 4)/5
  EXPECT_EQ(pose_reward(c, pose_at(4, 5, 0, 1, 0)), 0.0) << "at the goal";
  EXPECT_THROW(parse_reward_kind("fast"), std::invalid_argument);
}

namespace {
// One learning step of two copies of a controller, one given reward r before it; returns
// (delta C plain, delta C rewarded, delta A plain, delta A rewarded).
template <class C>
std::array<Eigen::MatrixXd, 4> one_step(C& plain, C& rewarded, int warmup, double r) {
  TanhWorld world;
  Eigen::VectorXd x(2), y(2), y2(2), xn(2);
  x << 0.3, -0.2;
  for (int t = 0; t < warmup; ++t) {
    plain.step(x, y);
    rewarded.step(x, y2);
    world.advance(x, y, xn);
    x = xn;
  }
  const Eigen::MatrixXd C0 = plain.C(), A0 = plain.A();
  rewarded.set_reward(r);
  plain.step(x, y);
  rewarded.step(x, y2);
  return {Eigen::MatrixXd(plain.C() - C0), Eigen::MatrixXd(rewarded.C() - C0), Eigen::MatrixXd(plain.A() - A0),
          Eigen::MatrixXd(rewarded.A() - A0)};
}
}  // namespace

TEST(RewardModulation, SoxScalesTheControllerUpdateByOneMinus099TanhR) {
  Sox plain, rewarded;
  Drand48 r1(1), r2(1);
  for (Sox* s : {&plain, &rewarded}) {
    s->set("damping", 0);  // the damping term is not part of the scaled update
    s->set("epsC", 0.05);
  }
  plain.init(2, 2, r1);
  rewarded.init(2, 2, r2);
  const double r = 0.7, f = 1 - 0.99 * std::tanh(r);
  const auto d = one_step(plain, rewarded, 12, r);
  ASSERT_GT(d[0].cwiseAbs().maxCoeff(), 1e-6);
  ASSERT_LT(d[0].cwiseAbs().maxCoeff(), 0.05) << "no clipping in this step";
  EXPECT_LT((d[1] - d[0] * f).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_TRUE(bit_equal(d[2], d[3])) << "the model is not modulated";
}

TEST(RewardModulation, InvertMotorNStepScalesTheControllerUpdate) {
  InvertMotorNStep plain, rewarded;
  Drand48 r1(1), r2(1);
  for (InvertMotorNStep* c : {&plain, &rewarded}) {
    c->set("buffersize", 12);
    c->set("squashsize", 1);
    c->set("epsC", 1);
  }
  plain.init(2, 2, r1);
  rewarded.init(2, 2, r2);
  const double r = -0.4, f = 1 - 0.99 * std::tanh(r);
  const auto d = one_step(plain, rewarded, 16, r);
  ASSERT_GT(d[0].cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((d[1] - d[0] * f).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_TRUE(bit_equal(d[2], d[3]));
}

namespace {
const char* kRewardEntry = R"(  - id: a
    controller: {kind: sox, params: {epsC: 0.1}}
    wiring: {kind: one_to_one, noise: white, strength: 0.05}
    reward: {kind: forward_speed, axis: x, scale: 2}
)";
}  // namespace

// The agent holds the last reward and gives it to the controller before every step: a shadow Sox
// given the same reward each step follows it bit for bit; the reward is the last internal.
TEST(RewardAgent, HoldsTheRewardAndModulatesEveryStep) {
  auto agent = make_agent_core(agent_entry(kRewardEntry), 3);
  agent->init(2, 2);
  Sox shadow;
  shadow.set("epsC", 0.1);
  Drand48 rng(3);
  shadow.init(2, 2, rng);
  Wiring wiring(agent->wiring().config());
  Drand48 wrng(3);
  // (the agent's generator: init draws nothing for Sox, then white noise per step)
  wiring.init(2, 2, wrng);
  TanhWorld world;
  Eigen::VectorXd x(2), y, ys(2), xc, yr(2), xn(2);
  x << 0.2, -0.1;
  double reward = 0;
  bool seen = false;
  for (int t = 0; t < 300; ++t) {
    if (t % 10 == 5) {  // a pose every 10 steps
      agent->on_pose(PoseSample{static_cast<std::uint64_t>(t), {0, 0, 0}, {0, 0, 0, 1}, {0.01 * t - 1, 0, 0}});
      reward = 2 * (0.01 * t - 1);
      seen = true;
    }
    agent->step(x, y);
    wiring.wire_sensors(x, xc);
    if (seen) shadow.set_reward(reward);
    shadow.step(xc, ys);
    wiring.wire_motors(ys, yr);
    ASSERT_TRUE(bit_equal(y, yr)) << "step " << t;
    world.advance(x, y, xn);
    x = xn;
  }
  Eigen::VectorXd v;
  agent->internals(v);
  EXPECT_EQ(agent->internal_names().back(), "reward");
  EXPECT_DOUBLE_EQ(v(v.size() - 1), reward);
  // the reward changed the learning (else this test could not fail)
  Sox plain;
  plain.set("epsC", 0.1);
  Drand48 r3(3);
  plain.init(2, 2, r3);
  EXPECT_FALSE(bit_equal(plain.C(), shadow.C()));
}

TEST(RewardAgent, StoreRestoreKeepsTheReward) {
  auto a = make_agent_core(agent_entry(kRewardEntry), 3);
  a->init(2, 2);
  a->on_pose(PoseSample{1, {0, 0, 0}, {0, 0, 0, 1}, {0.25, 0, 0}});
  std::stringstream s;
  a->store(s);
  EXPECT_NE(s.str().find("reward 1 0.5"), std::string::npos) << s.str();
  auto b = make_agent_core(agent_entry(kRewardEntry), 3);
  b->init(2, 2);
  b->restore(s);
  EXPECT_EQ(b->last_reward(), 0.5);
}

TEST(RewardConfigErrors, NameFileLineAndKey) {
  auto entry = [](const std::string& kind, const std::string& reward) {
    return "  - id: a\n    controller: {kind: " + kind + "}\n    reward: " + reward + "\n";
  };
  const std::string k = config_error(entry("sox", "{kind: fast}"));
  EXPECT_NE(k.find("test.yaml:4"), std::string::npos) << k;
  EXPECT_NE(k.find("forward_speed"), std::string::npos) << k;
  EXPECT_NE(config_error(entry("sox", "{kind: goal}")).find("needs goal"), std::string::npos);
  EXPECT_NE(config_error(entry("sox", "{kind: speed, axis: x}")).find("only for reward kind"), std::string::npos);
  EXPECT_NE(config_error(entry("sox", "{kind: forward_speed, axis: z}")).find("known: x, y"), std::string::npos);
  EXPECT_NE(config_error(entry("sox", "{kind: speed, scal: 1}")).find("scal"), std::string::npos);
  const std::string dep = config_error(entry("dep", "{kind: speed}"));
  EXPECT_NE(dep.find("reward"), std::string::npos) << dep;
  EXPECT_NE(dep.find("dep"), std::string::npos) << dep;
}
