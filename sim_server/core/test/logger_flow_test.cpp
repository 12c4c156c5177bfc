// SPDX-License-Identifier: MIT
// sim::LoggerFlow: how far a server may run ahead of its loggers.
#include "lpz/sim/logger_flow.hpp"

#include <gtest/gtest.h>

namespace lpz::sim {
namespace {

using namespace std::chrono_literals;
const LoggerFlow::Clock::time_point t0{};

// The first step a server may not publish yet.
uint64_t first_held(const LoggerFlow& flow) {
  uint64_t k = 0;
  while (flow.may_publish(k) && k < 1000000) ++k;
  return k;
}

TEST(LoggerFlow, ALoggerThatStoppedIsNotWaitedFor) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  flow.progress("log0", "r0", 99, t0);
  EXPECT_EQ(first_held(flow), 356u);
  EXPECT_FALSE(flow.give_up("log9")) << "not one of ours";
  EXPECT_TRUE(flow.give_up("log0"));
  EXPECT_FALSE(flow.give_up("log0")) << "given up already";
  EXPECT_TRUE(flow.may_publish(1u << 30));
  EXPECT_TRUE(flow.progress("log0", "r0", 100, t0)) << "started again: waited for again";
  EXPECT_EQ(first_held(flow), 357u);
}

TEST(LoggerFlow, WithoutLoggersNothingWaits) {
  LoggerFlow flow(256);
  EXPECT_TRUE(flow.may_publish(0));
  EXPECT_TRUE(flow.may_publish(1u << 30));
}

TEST(LoggerFlow, WindowZeroNeverWaits) {
  LoggerFlow flow(0);
  flow.expect("log0", "r0", t0);
  EXPECT_TRUE(flow.may_publish(1u << 30));
}

// An expected logger that has taken nothing holds back step 1: step 0 is
// confirmed first. Then at most `window` frames are untaken, as many as a
// history of `window` frames keeps.
TEST(LoggerFlow, AnExpectedLoggerConfirmsStepZeroFirst) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  EXPECT_EQ(first_held(flow), 1u);
  flow.progress("log0", "r0", 0, t0);
  EXPECT_EQ(first_held(flow), 257u);
}

// Having taken up to step k, steps k+1..k+window may be out untaken.
TEST(LoggerFlow, ProgressMovesTheWindow) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  flow.progress("log0", "r0", 0, t0 + 1ms);
  EXPECT_EQ(first_held(flow), 257u);
  flow.progress("log0", "r0", 999, t0 + 2ms);
  EXPECT_EQ(first_held(flow), 1256u);
  flow.progress("log0", "r0", 500, t0 + 3ms);  // late, reordered news moves nothing back
  EXPECT_EQ(first_held(flow), 1256u);
}

TEST(LoggerFlow, TheSlowestLoggerAndRobotHoldTheRun) {
  LoggerFlow flow(100);
  flow.expect("log0", "r0", t0);
  flow.expect("log0", "r1", t0);
  flow.expect("log1", "r0", t0);
  flow.progress("log0", "r0", 500, t0);
  flow.progress("log1", "r0", 500, t0);
  EXPECT_EQ(first_held(flow), 1u) << "log0 has taken nothing of r1, not even step 0";
  flow.progress("log0", "r1", 300, t0);
  EXPECT_EQ(first_held(flow), 401u);
  flow.progress("log0", "r1", 700, t0);
  EXPECT_EQ(first_held(flow), 601u) << "now log0 and log1 on r0 (step 500)";
}

TEST(LoggerFlow, ALoggerNotExpectedJoinsWithItsFirstProgress) {
  LoggerFlow flow(50);
  flow.progress("late", "r0", 1000, t0);
  EXPECT_EQ(first_held(flow), 1051u);
}

TEST(LoggerFlow, ASilentLoggerIsGivenUpAndWaitedForAgainOnceItMoves) {
  LoggerFlow flow(10);
  flow.expect("log0", "r0", t0);
  flow.expect("log1", "r0", t0);
  flow.progress("log1", "r0", 0, t0 + 1s);
  flow.progress("log0", "r0", 100, t0 + 4s);
  EXPECT_TRUE(flow.give_up_silent(t0 + 4s, 5s).empty());
  EXPECT_EQ(first_held(flow), 11u);
  const auto lost = flow.give_up_silent(t0 + 6500ms, 5s);
  ASSERT_EQ(lost, std::vector<std::string>{"log1"});
  EXPECT_TRUE(flow.give_up_silent(t0 + 7s, 5s).empty()) << "given up once";
  EXPECT_EQ(first_held(flow), 111u) << "only log0 is waited for";
  EXPECT_FALSE(flow.progress("log1", "r0", 0, t0 + 7s)) << "the same step again: nothing new taken: still given up";
  EXPECT_EQ(first_held(flow), 111u);
  EXPECT_TRUE(flow.progress("log1", "r0", 50, t0 + 8s)) << "it moves: waited for again";
  EXPECT_EQ(first_held(flow), 61u);
}

}  // namespace
}  // namespace lpz::sim

namespace lpz::sim {
namespace {

// The server confirms step 0 with every logger before it publishes step 1.
TEST(LoggerFlow, StepOneWaitsForEveryLoggerToTakeStepZero) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  flow.expect("log1", "r0", t0);
  EXPECT_TRUE(flow.may_publish(0));
  EXPECT_FALSE(flow.may_publish(1));
  flow.progress("log0", "r0", 0, t0);
  EXPECT_FALSE(flow.may_publish(1)) << "log1 has not taken step 0";
  flow.progress("log1", "r0", 0, t0);
  EXPECT_TRUE(flow.may_publish(1));
  EXPECT_TRUE(LoggerFlow(256).may_publish(1)) << "no loggers: nothing to confirm";
  LoggerFlow off(0);
  off.expect("log0", "r0", t0);
  EXPECT_TRUE(off.may_publish(1000)) << "window 0: flow control is off";
}

TEST(LoggerFlow, AGivenUpLoggerIsNotWaitedForToConfirm) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  EXPECT_FALSE(flow.may_publish(1));
  flow.give_up_silent(t0 + 6s, 5s);
  EXPECT_TRUE(flow.may_publish(1));
}

// A logger killed and started again under its id: what the dead one had taken (step 3100) says nothing
// of the new one, which announces that it joins before the writer's history reaches it. Without that,
// its progress (from the history's oldest frames on, below 3100) moved nothing, it was not waited for,
// and frames fell out of the history while it was still taking it.
TEST(LoggerFlow, ALoggerThatJoinsIsWaitedForFromNothingWhateverItTookBefore) {
  LoggerFlow flow(256);
  flow.progress("log1", "r0", 3100, t0);
  EXPECT_EQ(first_held(flow), 3357u);
  flow.progress("log1", "r0", 2206, t0 + 1ms);  // the new one's progress, before: holds nothing
  EXPECT_EQ(first_held(flow), 3357u);
  EXPECT_FALSE(flow.join("log1", "r0", t0 + 2ms));
  EXPECT_EQ(first_held(flow), 1u) << "nothing taken: held at once";
  flow.progress("log1", "r0", 2206, t0 + 3ms);
  EXPECT_EQ(first_held(flow), 2463u);
  flow.give_up("log1");
  EXPECT_TRUE(flow.join("log1", "r0", t0 + 4ms)) << "given up: waited for again";
  EXPECT_EQ(first_held(flow), 1u);
}

// The same when the restarted logger's first word is a progress (its joining came after it, or not at
// all): another start of the logger (RecordProgress.logger_incarnation) begins anew.
TEST(LoggerFlow, AnotherStartOfALoggerBeginsAnew) {
  LoggerFlow flow(256);
  flow.expect("log1", "r0", t0);
  flow.expect("log1", "r1", t0);
  flow.progress("log1", "r0", 3100, t0, 7);
  EXPECT_EQ(first_held(flow), 1u) << "r1's step 0 still to be confirmed: the start expect() knew is kept";
  flow.progress("log1", "r1", 3100, t0, 7);
  EXPECT_EQ(first_held(flow), 3357u);
  flow.progress("log1", "r0", 2206, t0 + 1ms, 7);
  EXPECT_EQ(first_held(flow), 3357u) << "the same start: late news moves nothing back";
  flow.progress("log1", "r0", 2206, t0 + 2ms, 8);
  EXPECT_EQ(first_held(flow), 2463u) << "started again: what the one before took no longer counts";
}

// The joinings a server confirms (NodeStatus joined_robots / joined_loggers): each robot and start of a
// logger from its joining until its first progress of the robot; none of a logger given up, none of a
// start replaced by another.
std::vector<std::string> joinings(const LoggerFlow& flow) {
  std::vector<std::string> all;
  for (const auto& j : flow.joinings()) all.push_back(j.robot + "@" + std::to_string(j.logger_incarnation));
  return all;
}

TEST(LoggerFlow, JoiningsAreConfirmedUntilTheLoggerMoves) {
  LoggerFlow flow(256);
  EXPECT_TRUE(joinings(flow).empty());
  flow.join("log1", "r0", t0, 7);
  flow.join("log1", "r1", t0, 7);
  flow.join("log2", "r0", t0, 9);
  EXPECT_EQ(joinings(flow), (std::vector<std::string>{"r0@7", "r1@7", "r0@9"}));
  flow.progress("log1", "r0", 4000, t0 + 1ms, 7);
  EXPECT_EQ(joinings(flow), (std::vector<std::string>{"r1@7", "r0@9"})) << "log1 took r0's frames";
  flow.join("log1", "r0", t0 + 2ms, 8);
  EXPECT_EQ(joinings(flow), (std::vector<std::string>{"r0@8", "r0@9"})) << "log1 started again: its old start is gone";
  flow.give_up("log2");
  EXPECT_EQ(joinings(flow), (std::vector<std::string>{"r0@8"})) << "a logger given up is not waited for";
}

// A server that gives a logger up names the first step it no longer keeps for it: the fewest steps the
// logger has taken of any of its robots.
TEST(LoggerFlow, TheFirstStepALoggerHasNotTaken) {
  LoggerFlow flow(256);
  EXPECT_EQ(flow.untaken_by("log1"), 0u) << "unknown: nothing taken";
  flow.expect("log1", "r0", t0);
  flow.expect("log1", "r1", t0);
  flow.progress("log1", "r0", 500, t0);
  flow.progress("log1", "r1", 420, t0);
  EXPECT_EQ(flow.untaken_by("log1"), 421u);
  flow.join("log1", "r1", t0);
  EXPECT_EQ(flow.untaken_by("log1"), 0u) << "joined again: nothing of r1 taken";
}

// While the server waits for a joining logger, a logger that has taken every step published can take
// nothing more: it is not silent, and not given up however long the joiner takes.
TEST(LoggerFlow, ALoggerThatTookEverythingIsNotSilent) {
  LoggerFlow flow(256);
  flow.expect("log0", "r0", t0);
  flow.progress("log0", "r0", 4999, t0);  // steps 0..4999 published, all taken
  flow.join("log1", "r0", t0, 7);         // held at once
  EXPECT_TRUE(flow.give_up_silent(t0 + 1500ms, 1s, 5000) == std::vector<std::string>{"log1"})
      << "the joiner took nothing; log0 took all there was";
  EXPECT_TRUE(flow.give_up_silent(t0 + 3000ms, 1s, 5000).empty()) << "log0 kept for as long as it is caught up";
  EXPECT_EQ(flow.give_up_silent(t0 + 4100ms, 1s, 5200), std::vector<std::string>{"log0"})
      << "behind what is published and silent: given up";
}

}  // namespace
}  // namespace lpz::sim
