// SPDX-License-Identifier: MIT
#include "lpz/drive.hpp"

#include <gtest/gtest.h>

namespace lpz::drive {
namespace {

AttachRequest ask(const std::string& agent, const std::string& robot = "sc0", bool take_over = false) {
  return AttachRequest{agent, robot, "", take_over, false};
}
AttachRequest ask_kind(const std::string& agent, const std::string& kind) {
  return AttachRequest{agent, "", kind, false, false};
}
AttachRequest detach(const std::string& agent) { return AttachRequest{agent, "sc0", "", false, true}; }

TEST(DriveArbiter, AFreeRobotIsAttachedAndARepeatedRequestConfirmed) {
  DriveArbiter a("sc0", "ShortCircuit");
  EXPECT_EQ(a.state(), DriveState::free);
  const auto d = a.request(ask("sox0"), 7);
  EXPECT_EQ(d.change, Change::attached);
  EXPECT_TRUE(d.driver_changed());
  EXPECT_EQ(a.driver(), "sox0");
  EXPECT_EQ(a.state(), DriveState::driven);
  EXPECT_EQ(a.since(), 7u);
  EXPECT_EQ(describe(d, "sc0"), "agent sox0 drives sc0 from step 7");
  EXPECT_STREQ(event_kind(d.change), "attach");
  const auto again = a.request(ask("sox0"), 9);
  EXPECT_EQ(again.change, Change::confirmed);
  EXPECT_FALSE(again.driver_changed());
  EXPECT_EQ(event_kind(again.change), nullptr);
  EXPECT_EQ(a.since(), 7u) << "a confirmation changes nothing";
}

TEST(DriveArbiter, AnotherAgentIsRefusedAsAValueUnlessItTakesOver) {
  DriveArbiter a("sc0", "ShortCircuit");
  a.request(ask("first"), 0);
  const auto refused = a.request(ask("intruder"), 5);
  EXPECT_EQ(refused.change, Change::refused);
  EXPECT_EQ(a.driver(), "first");
  const DriveStatus s = a.status("sim0", refused);
  EXPECT_EQ(s.refused_agent, "intruder");
  EXPECT_EQ(s.refusal, DriveRefusal::driven);
  EXPECT_EQ(s.agent_id, "first");
  EXPECT_EQ(s.message, "refused agent intruder: robot sc0 is driven by first (ask with take-over to replace it)");
  EXPECT_STREQ(event_kind(refused.change), "attach_refused");

  const auto took = a.request(ask("second", "sc0", true), 6);
  EXPECT_EQ(took.change, Change::taken_over);
  EXPECT_EQ(took.previous, "first");
  EXPECT_EQ(a.driver(), "second");
  const DriveStatus after = a.status("sim0", took);
  EXPECT_EQ(after.refused_agent, "");
  EXPECT_EQ(after.refusal, DriveRefusal::none);
  EXPECT_EQ(after.message, "agent second took sc0 over from first at step 6");
}

TEST(DriveArbiter, ByKindOrAnyOnlyAFreeRobotIsAddressed) {
  DriveArbiter a("sc0", "ShortCircuit");
  EXPECT_TRUE(a.addressed_by(ask_kind("a", "ShortCircuit")));
  EXPECT_TRUE(a.addressed_by(ask_kind("a", "")));
  EXPECT_FALSE(a.addressed_by(ask_kind("a", "TwoWheeled")));
  EXPECT_FALSE(a.addressed_by(ask("a", "sc1")));
  a.request(ask_kind("a", ""), 0);
  EXPECT_TRUE(a.addressed_by(ask_kind("a", ""))) << "the driver's own request";
  EXPECT_FALSE(a.addressed_by(ask_kind("b", ""))) << "driven: not a free robot";
  EXPECT_TRUE(a.addressed_by(ask("b"))) << "by id whatever its state (to be told why not)";
  EXPECT_FALSE(a.addressed_by(detach("b"))) << "only the driver detaches";
  EXPECT_TRUE(a.addressed_by(detach("a")));
}

TEST(DriveArbiter, ADetachOrAStoppedDriverFreesTheRobot) {
  DriveArbiter a("sc0", "ShortCircuit");
  a.request(ask("sox0"), 0);
  EXPECT_FALSE(a.request(detach("other"), 3)) << "not the driver";
  const auto d = a.request(detach("sox0"), 4);
  EXPECT_EQ(d.change, Change::detached);
  EXPECT_EQ(d.agent, "sox0");
  EXPECT_EQ(a.state(), DriveState::free);
  EXPECT_EQ(a.since(), 4u);
  EXPECT_EQ(describe(d, "sc0"), "agent sox0 detached from sc0");
  EXPECT_TRUE(a.was_driven());

  a.request(ask("sox1"), 5);
  EXPECT_FALSE(a.node_stopped("sim0", 6));
  const auto stopped = a.node_stopped("sox1", 7);
  EXPECT_EQ(stopped.change, Change::stopped);
  EXPECT_STREQ(event_kind(stopped.change), "detach");
  EXPECT_EQ(a.state(), DriveState::free);
}

TEST(DriveArbiter, ADriverWhoseMotorWriterLostLivelinessIsLost) {
  DriveArbiter a("sc0", "ShortCircuit");
  a.request(ask("victim"), 0);
  EXPECT_FALSE(a.motor_writers(0, 0, 1)) << "not seen alive yet: its writer may still be matching";
  EXPECT_FALSE(a.motor_writers(1, 1, 2));
  EXPECT_FALSE(a.motor_writers(1, 1, 3));
  const auto d = a.motor_writers(0, 1, 4);  // matched, but no liveliness: the lease ran out
  EXPECT_EQ(d.change, Change::lost);
  EXPECT_EQ(d.agent, "victim");
  EXPECT_EQ(a.state(), DriveState::lost);
  EXPECT_STREQ(event_kind(d.change), "agent_lost");
  EXPECT_EQ(describe(d, "sc0"),
            "lost agent victim of robot sc0 at step 4 (no liveliness within the lease: its process died, stopped or "
            "is cut off); zero motors until an agent attaches");
  EXPECT_FALSE(a.motor_writers(0, 0, 5)) << "free: nobody to lose";
  a.request(ask("heir"), 6);
  EXPECT_EQ(a.state(), DriveState::driven) << "lost is free: anyone may attach";
}

TEST(DriveArbiter, WithoutLivelinessTheEndOfTheMatchIsTheDeath) {
  // A Fast DDS reader tracks no liveliness of a Cyclone writer: alive stays 0 while matched.
  DriveArbiter a("sc0", "ShortCircuit");
  a.request(ask("victim"), 0);
  EXPECT_FALSE(a.motor_writers(0, 1, 1));
  EXPECT_FALSE(a.motor_writers(0, 1, 2)) << "matched counts as alive when liveliness is not tracked";
  EXPECT_EQ(a.motor_writers(0, 0, 3).change, Change::lost);
}

TEST(DriveArbiter, ANewDriverMustBeSeenAliveAgain) {
  DriveArbiter a("sc0", "ShortCircuit");
  a.request(ask("first"), 0);
  a.motor_writers(1, 1, 1);
  a.request(ask("second", "sc0", true), 2);
  EXPECT_FALSE(a.motor_writers(0, 0, 3)) << "the new driver's writer is not seen yet";
  EXPECT_EQ(a.driver(), "second");
}

TEST(DriveArbiter, OnlyTheDriversFramesCount) {
  DriveArbiter a("sc0", "ShortCircuit");
  EXPECT_FALSE(a.from_driver("sox0")) << "free: nobody's frames count";
  a.request(ask("sox0"), 0);
  EXPECT_TRUE(a.from_driver("sox0"));
  EXPECT_FALSE(a.from_driver("other"));
  EXPECT_FALSE(a.from_driver("other"));
  EXPECT_EQ(a.foreign_frames(), 3u);
}

TEST(DriveArbiter, TheServerMayLetTheDriverGo) {
  DriveArbiter a("st0", "RockingStamper");
  EXPECT_FALSE(a.release(0));
  a.request(ask("sox0", "st0"), 0);
  const auto d = a.release(9);
  EXPECT_EQ(d.change, Change::released);
  EXPECT_EQ(a.status("bridge0", d, "robot st0 now has 3 motors").message, "robot st0 now has 3 motors");
  EXPECT_EQ(a.state(), DriveState::free);
}

// Every status carries the robot's spans so far (keep last 1 gives a reader only the newest status),
// and the server's incarnation.
TEST(DriveArbiter, AStatusCarriesTheSpansSoFar) {
  DriveArbiter a("sc0", "ShortCircuit", 42);
  a.request(ask("sox0"), 0);
  a.motor_writers(1, 1, 10);
  a.motor_writers(0, 0, 300);  // died
  a.request(ask("sox1"), 320);
  a.request(ask("sox0", "sc0", true), 400);  // taken over
  a.request(ask("sox2"), 410);               // refused: no new span
  const auto s = a.status("sim0", Decision{});
  EXPECT_EQ(s.incarnation, 42u);
  ASSERT_EQ(s.history.size(), 5u);
  EXPECT_EQ(s.history[0].state, DriveState::free);
  EXPECT_EQ(s.history[0].step, 0u);
  EXPECT_EQ(s.history[1].agent_id, "sox0");
  EXPECT_EQ(s.history[2].state, DriveState::lost);
  EXPECT_EQ(s.history[2].step, 300u);
  EXPECT_EQ(s.history[3].agent_id, "sox1");
  EXPECT_EQ(s.history[4].agent_id, "sox0");
  EXPECT_EQ(s.history[4].step, 400u);
  for (uint64_t k = 0; k < 2 * kDriveHistory; ++k) a.request(ask(k % 2 ? "sox0" : "sox1", "sc0", true), 500 + k);
  const auto later = a.status("sim0", Decision{});
  ASSERT_EQ(later.history.size(), kDriveHistory) << "bounded";
  EXPECT_EQ(later.history.back().step, 500 + 2 * kDriveHistory - 1);
  EXPECT_EQ(later.history.back().agent_id, later.agent_id);
}

}  // namespace
}  // namespace lpz::drive
