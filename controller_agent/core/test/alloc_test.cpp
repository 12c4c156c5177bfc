// SPDX-License-Identifier: MIT
// No heap allocation per step once running: this binary interposes glibc's malloc family
// (which operator new and Eigen's aligned allocator both end in) and counts the allocations made
// inside AgentCore::step and internals() for every controller kind.
#include <atomic>
#include <cstddef>

#include <gtest/gtest.h>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/worlds.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}

using namespace lpz::ctrl;

class NoAllocation : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(NoAllocation, PerStepOnceRunning) {
  const auto [kind, n] = GetParam();
  WiringConfig wc;
  wc.noise = NoiseKind::colored;
  wc.strength = 0.05;
  AgentCore agent(make_controller(kind), Wiring(wc), 1);
  agent.init(n, n);
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 0.1), y(n), xn(n), internals(agent.internal_count());
  for (int t = 0; t < 60; ++t) {  // past the learning start (InvertMotorNStep: 52nd step)
    agent.step(x, y);
    world.advance(x, y, xn);
    x.swap(xn);
  }
  const long before = g_allocations.load();
  for (int t = 0; t < 200; ++t) {
    agent.step(x, y);
    agent.internals(internals);
    world.advance(x, y, xn);
    x.swap(xn);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << kind << " n = " << n;
}

// Guided self-organisation: cross-motor teaching and a pose reward add no allocation per step.
class NoAllocationGuided : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(NoAllocationGuided, WithCrossMotorTeachingAndReward) {
  const auto [kind, n] = GetParam();
  AgentCore agent(make_controller(kind), Wiring(WiringConfig{}), 1);
  agent.set_cross_motor(std::make_unique<CrossMotorTeaching>(std::vector<MotorLink>{{0, n - 1, 2, 1.0, ""}},
                                                             std::vector<MotorChain>{{1, 3, 0.5, true, ""}}, 0.0));
  agent.set_reward(RewardConfig{});
  agent.init(n, n);
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 0.1), y(n), xn(n), internals(agent.internal_count());
  PoseSample pose;
  pose.linear_velocity = {0.3, 0.1, 0};
  auto run = [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      pose.step = static_cast<std::uint64_t>(t);
      agent.on_pose(pose);
      agent.step(x, y);
      agent.internals(internals);
      world.advance(x, y, xn);
      x.swap(xn);
    }
  };
  run(60);
  const long before = g_allocations.load();
  run(200);
  EXPECT_EQ(g_allocations.load() - before, 0) << kind << " n = " << n;
}

INSTANTIATE_TEST_SUITE_P(Teachable, NoAllocationGuided,
                         ::testing::Combine(::testing::Values("sox", "invertmotornstep", "experts"), ::testing::Values(2, 5, 16)));

// Competing experts replaying one expert alone (`play`): the primitive's step allocates nothing either.
TEST(NoAllocation, ExpertsReplayingOneExpert) {
  AgentCore agent(make_controller("experts"), Wiring(WiringConfig{}), 1);
  agent.init(5, 5);
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(5, 0.1), y(5), xn(5), internals(agent.internal_count());
  auto run = [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      agent.step(x, y);
      agent.internals(internals);
      world.advance(x, y, xn);
      x.swap(xn);
    }
  };
  run(60);
  agent.set("play", 2);
  run(10);
  const long before = g_allocations.load();
  run(200);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

// Q-learning over primitives (a stored-state Sox is restored the same way as these fresh ones):
// choosing, blending, learning and the internals allocate nothing per step.
TEST(NoAllocation, QPrimitivesPerStep) {
  const auto entry = lpz::config::Node::parse(R"(
agents:
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 3, exploration: 0.3, eligibility: 3, blend: 2}
      primitives: [{kind: sox}, {kind: sine}, {kind: babbling}, {kind: constant, params: {value: 0.5}}]
      q_state: {sensors: [0, 1], thresholds: [0.2, 0.5]}
      q_reward: {speed: [0], proximity: [1]}
    wiring: {noise: colored, strength: 0.05}
)", "alloc.yaml")["agents"].items().at(0);
  auto agent = make_agent_core(entry, 1);
  agent->init(4, 4);
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(4, 0.1), y(4), xn(4), internals(agent->internal_count());
  auto run = [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      agent->step(x, y);
      agent->internals(internals);
      world.advance(x, y, xn);
      x.swap(xn);
    }
  };
  run(60);
  const long before = g_allocations.load();
  run(300);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(NoAllocation, TheCounterWorks) {
  const long before = g_allocations.load();
  Eigen::VectorXd v(17);
  v.setZero();
  EXPECT_GT(g_allocations.load(), before);
}

INSTANTIATE_TEST_SUITE_P(Kinds, NoAllocation,
                         ::testing::Combine(::testing::ValuesIn(controller_kinds()), ::testing::Values(2, 3, 5, 16)));
