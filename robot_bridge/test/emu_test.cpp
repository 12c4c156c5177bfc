// SPDX-License-Identifier: MIT
// EcbLink over a pty to the real firmware running in simavr (ecb_emu), with the Rocking Stamper model
// closing the loop. Every emulator is a child process that is stopped when its test ends, even on failure.
#include <algorithm>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <thread>

#include "emulator_process.hpp"
#include "lpz/ecb/link.hpp"
#include "lpz/ecb/serial_port.hpp"

namespace lpz::ecb {
namespace {

using emu::EmulatorOptions;
using emu::EmulatorProcess;
using emu::TempDir;
using std::chrono::milliseconds;

bool waitFor(const std::function<bool()>& condition, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return condition();
}

class EmulatedBoard : public ::testing::Test {
 protected:
  TempDir dir{"lpz_ecb_emu_test"};

  EmulatorOptions emulatorOptions(std::vector<std::string> extra = {}) const {
    return EmulatorOptions{ECB_EMU_EXE, ECB_FIRMWARE_ELF, dir.file("robot0"), dir.file("status"),
                           dir.file("emu.log"), std::move(extra)};
  }

  std::unique_ptr<EcbLink> makeLink(int baud = 38400, milliseconds read_timeout = milliseconds(150)) const {
    LinkOptions options;
    options.read_timeout = read_timeout;  // generous by default: the emulator shares the CPU with builds
    options.reopen_interval = milliseconds(50);
    return std::make_unique<EcbLink>(std::make_unique<SerialPort>(SerialOptions{dir.file("robot0"), baud}), options);
  }

  // Runs n cycles with constant motors; returns the last sensors (empty if none succeeded).
  static std::vector<double> hold(EcbLink& link, const std::vector<double>& motors, int n, int* ok = nullptr) {
    std::vector<double> last;
    for (int i = 0; i < n; ++i) {
      const auto result = link.cycle(motors);
      if (result.status == CycleStatus::Ok) {
        last = result.sensors;
        if (ok) ++*ok;
      }
    }
    return last;
  }
};

TEST_F(EmulatedBoard, HandshakeReportsTheFirmwaresDimension) {
  EmulatorProcess emulator(emulatorOptions());
  ASSERT_TRUE(emulator.start()) << emulator.error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  const Dimension expected{2, 2, {"servo_x", "servo_y"}, {"ir_left", "ir_right"}};
  EXPECT_EQ(link->dimension(), expected);
  const auto pong = link->ping({0x7E, 0x11, 0x42});  // bytes that need escaping, both ways
  ASSERT_TRUE(pong);
  EXPECT_EQ(*pong, (std::vector<std::uint8_t>{0x7E, 0x11, 0x42}));
}

TEST_F(EmulatedBoard, SensorsRespondToMotorsOverHundredsOfCycles) {
  EmulatorProcess emulator(emulatorOptions());
  ASSERT_TRUE(emulator.start()) << emulator.error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  int ok = 0;
  const auto level = hold(*link, {0.0, 0.0}, 60, &ok);
  const auto forward = hold(*link, {0.8, 0.0}, 120, &ok);   // pole forward: trunk pitches down
  const auto rolled = hold(*link, {0.0, 0.8}, 120, &ok);    // pole sideways: trunk rolls right
  ASSERT_EQ(level.size(), 2u);
  ASSERT_EQ(forward.size(), 2u);
  ASSERT_EQ(rolled.size(), 2u);
  EXPECT_GE(ok, 295) << "of 300 cycles";
  EXPECT_NEAR(level[0], level[1], 0.02) << "level trunk: symmetric sensors";
  EXPECT_GT(forward[0], level[0] + 0.05) << "front down: both IR see the ground closer";
  EXPECT_GT(forward[1], level[1] + 0.05);
  EXPECT_GT(rolled[1], rolled[0] + 0.05) << "rolled right: the right IR sees the ground closer";
  const auto& c = link->counters();
  EXPECT_EQ(c.checksum_errors, 0u);
  EXPECT_EQ(c.bytes_dropped, 0u);
  // The firmware's PWM follows the last motors: 0 -> 1500 us, 0.8 -> byte 230 -> 1898 us.
  ASSERT_TRUE(waitFor([&] { return std::fabs(emulator.statusValue("pulse_us", 1).value_or(0) - 1898) < 3; },
                      milliseconds(2000)));
  EXPECT_NEAR(emulator.statusValue("pulse_us", 0).value_or(0), 1500, 3);
}

TEST_F(EmulatedBoard, GarbageAndBitFlipsAreCountedAndSurvived) {
  EmulatorProcess emulator(emulatorOptions({"--flip-to-host", "97", "--garbage-to-host", "61",
                                            "--flip-to-board", "211", "--garbage-to-board", "173"}));
  ASSERT_TRUE(emulator.start()) << emulator.error();
  auto link = makeLink(38400, milliseconds(40));  // a reply takes ~5 ms; lost ones should cost little
  ASSERT_TRUE(link->start()) << link->lastError();
  int ok = 0;
  hold(*link, {0.3, -0.3}, 300, &ok);
  const auto& c = link->counters();
  std::cout << "noise: ok=" << ok << " dropped=" << c.bytes_dropped << " checksum=" << c.checksum_errors
            << " truncated=" << c.truncated_frames << " oversized=" << c.oversized_frames
            << " timeouts=" << c.timeouts << " retries=" << c.retries << '\n';
  EXPECT_GE(ok, 240) << "most cycles survive the noise";
  EXPECT_GT(c.bytes_dropped, 0u);
  EXPECT_GT(c.checksum_errors + c.truncated_frames + c.oversized_frames, 0u);
  EXPECT_GT(c.timeouts, 0u) << "frames to the board were corrupted, so some replies never came";
  EXPECT_GT(emulator.statusValue("flips_to_host").value_or(0), 0);
  EXPECT_GT(emulator.statusValue("garbage_to_board").value_or(0), 0);
  // After the noise the link still works.
  int tail_ok = 0;
  hold(*link, {0.0, 0.0}, 20, &tail_ok);
  EXPECT_GE(tail_ok, 15);
}

TEST_F(EmulatedBoard, LinkRecoversWhenThePtyDisappearsAndComesBack) {
  auto emulator = std::make_unique<EmulatorProcess>(emulatorOptions());
  ASSERT_TRUE(emulator->start()) << emulator->error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  EXPECT_FALSE(hold(*link, {0.2, 0.2}, 20).empty());

  emulator->stop();  // the device vanishes
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(link->cycle({0.2, 0.2}).status, CycleStatus::Disconnected);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, milliseconds(1000)) << "a hang-up is seen at once";
  EXPECT_EQ(link->counters().disconnects, 1u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(link->cycle({0.2, 0.2}).status, CycleStatus::Disconnected);
    std::this_thread::sleep_for(milliseconds(60));
  }
  EXPECT_GE(link->counters().reopen_failures, 1u);

  emulator = std::make_unique<EmulatorProcess>(emulatorOptions());  // and comes back
  ASSERT_TRUE(emulator->start()) << emulator->error();
  ASSERT_TRUE(waitFor([&] { return link->cycle({0.2, 0.2}).status == CycleStatus::Ok; }, milliseconds(5000)))
      << link->lastError();
  EXPECT_EQ(link->counters().reopens, 1u);
  EXPECT_EQ(link->counters().handshakes, 2u);
  EXPECT_EQ(link->counters().dimension_changes, 0u);
  EXPECT_FALSE(hold(*link, {0.2, 0.2}, 20).empty());
}

TEST_F(EmulatedBoard, LinkRecoversWhenTheEmulatorIsKilled) {
  auto emulator = std::make_unique<EmulatorProcess>(emulatorOptions());
  ASSERT_TRUE(emulator->start()) << emulator->error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  EXPECT_FALSE(hold(*link, {-0.4, 0.4}, 10).empty());
  emulator->kill();  // SIGKILL: no cleanup, the link now dangles
  EXPECT_EQ(link->cycle({-0.4, 0.4}).status, CycleStatus::Disconnected);
  emulator = std::make_unique<EmulatorProcess>(emulatorOptions());
  ASSERT_TRUE(emulator->start()) << emulator->error();
  ASSERT_TRUE(waitFor([&] { return link->cycle({-0.4, 0.4}).status == CycleStatus::Ok; }, milliseconds(5000)))
      << link->lastError();
  EXPECT_EQ(link->counters().reopens, 1u);
  EXPECT_EQ(link->counters().disconnects, 1u);
}

TEST_F(EmulatedBoard, MotorStopReachesTheFirmware) {
  EmulatorProcess emulator(emulatorOptions());
  ASSERT_TRUE(emulator.start()) << emulator.error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  auto pulse = [&](int i) { return emulator.statusValue("pulse_us", i).value_or(-1); };
  hold(*link, {0.9, -0.9}, 10);  // bytes 243 / 12 -> 1949 / 1047 us
  ASSERT_TRUE(waitFor([&] { return std::fabs(pulse(0) - 1949) < 3 && std::fabs(pulse(1) - 1047) < 3; },
                      milliseconds(2000)))
      << pulse(0) << " " << pulse(1);

  ASSERT_TRUE(link->stopMotors());
  EXPECT_TRUE(waitFor([&] { return std::fabs(pulse(0) - 1500) < 3 && std::fabs(pulse(1) - 1500) < 3; },
                      milliseconds(2000)))
      << pulse(0) << " " << pulse(1);
  // Stopped motors ignore MOTORS but still answer with sensors.
  EXPECT_FALSE(hold(*link, {0.9, -0.9}, 10).empty());
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_NEAR(pulse(0), 1500, 3);

  ASSERT_TRUE(link->startMotors());
  hold(*link, {0.9, -0.9}, 5);
  EXPECT_TRUE(waitFor([&] { return std::fabs(pulse(0) - 1949) < 3; }, milliseconds(2000)));

  link->stop();  // what the bridge does when its agent is gone
  EXPECT_TRUE(waitFor([&] { return std::fabs(pulse(0) - 1500) < 3 && std::fabs(pulse(1) - 1500) < 3; },
                      milliseconds(2000)));
}

TEST_F(EmulatedBoard, ABoardWithOtherDimensionsIsFollowed) {
  auto emulator = std::make_unique<EmulatorProcess>(emulatorOptions({"--motors", "1", "--sensors", "4"}));
  ASSERT_TRUE(emulator->start()) << emulator->error();
  auto link = makeLink();
  ASSERT_TRUE(link->start()) << link->lastError();
  const Dimension big{1, 4, {"servo_x"}, {"ir_left", "ir_right", "adc2", "adc3"}};
  EXPECT_EQ(link->dimension(), big);
  const auto sensors = hold(*link, {0.5}, 20);
  ASSERT_EQ(sensors.size(), 4u);
  EXPECT_NEAR(sensors[2], 0.0, 0.02);   // adc2 = 2.5 V of 5 V
  EXPECT_NEAR(sensors[3], -0.5, 0.02);  // adc3 = 1.25 V

  emulator->stop();  // swap the board for the standard one on the same port
  link->cycle({0.5});
  emulator = std::make_unique<EmulatorProcess>(emulatorOptions());
  ASSERT_TRUE(emulator->start()) << emulator->error();
  ASSERT_TRUE(waitFor([&] { return link->cycle({0.5}).status == CycleStatus::Ok; }, milliseconds(5000)));
  EXPECT_EQ(link->dimension().sensors, 2);
  EXPECT_EQ(link->dimension().motors, 2);
  EXPECT_EQ(link->counters().dimension_changes, 1u);
  EXPECT_EQ(link->dimensionGeneration(), 2u);
}

TEST_F(EmulatedBoard, FasterLineGivesMoreCyclesPerSecond) {
  auto measure = [&](int baud) {
    EmulatorProcess emulator(emulatorOptions({"--baud", std::to_string(baud)}));
    EXPECT_TRUE(emulator.start()) << emulator.error();
    auto link = makeLink(baud);
    EXPECT_TRUE(link->start()) << link->lastError();
    const auto t0 = std::chrono::steady_clock::now();
    int ok = 0;
    hold(*link, {0.1, 0.1}, 100, &ok);
    EXPECT_EQ(ok, 100);
    return 100.0 / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double slow = measure(38400);
  // The line limits the round trip: 38400 baud, ~17 bytes per cycle -> at most ~225 cycles/s.
  EXPECT_LT(slow, 240.0);
  // The faster line allows 3x, but on a shared CPU the emulator may get too little of it for a while:
  // the best of up to three tries counts.
  double fast = 0;
  for (int attempt = 0; attempt < 3 && fast <= 1.25 * slow; ++attempt) fast = std::max(fast, measure(115200));
  EXPECT_GT(fast, 1.25 * slow) << slow << " vs " << fast;
}

}  // namespace
}  // namespace lpz::ecb
