// SPDX-License-Identifier: MIT
// The DDS shell of robot_bridge: makes one ECB board (the Rocking Stamper's Atmega32, or its firmware in
// ecb_emu) look like a simulated robot. It publishes the robot's description (from the board's DIMENSION),
// one sensor frame per cycle and the drive status, takes attach requests and motor frames like sim_server,
// and paces the cycle in real time (free-running: the newest answer of the driving agent is applied).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "lpz/config.hpp"
#include "lpz/dds/participant.hpp"
#include "lpz/drive.hpp"
#include "lpz/ecb/link.hpp"
#include "lpz/ecb/motor_watchdog.hpp"
#include "lpz/process.hpp"
#include "lpz/status.hpp"
#include "lpz/topics.hpp"

namespace lpz::bridge {

struct BridgeConfig {
  std::string id = "bridge0";          // node id; the description's sim_id
  std::string robot_id = "stamper0";
  std::string kind = "RockingStamper";
  std::string device;                  // serial device (or the emulator's pty link)
  int baud = 38400;
  double cycle = 0.05;                 // [s] cycle period; 0 = as fast as the link answers (benchmarks)
  double motor_timeout = 0.5;          // [s] driver silent this long: zero motors and MOTOR_STOP
  double connect_timeout = 5.0;        // [s] the board must answer RESET within this at start
  double handshake_timeout = 3.0;      // [s] per RESET -> DIMENSION attempt (also after a reconnect)
  double read_timeout = 0;             // [s] SENSORS after MOTORS; 0 = two cycles within 20..80 ms (unpaced 80)
  int retries = 2;                     // MOTORS resent after a read timeout
  double report_interval = 1.0;        // [s] link counters as an event and in the node status
  uint64_t steps = 0;                  // sensor frames to publish; 0 = until stopped

  // Reads the `bridge` section; throws config::ConfigError naming the key.
  static BridgeConfig from_yaml(const config::Node& section);
  // Checks values set from the command line; throws std::invalid_argument.
  void check() const;
  ecb::LinkOptions link_options() const;
};

// The run cannot start or go on (no device, no answer from the board); exit code 3.
using RunError = lpz::RunError;

// A fixed-rate schedule: tick n at origin + n * period. After an overrun (a reconnect blocked the loop)
// it starts again from now instead of bursting to catch up.
class CyclePacer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit CyclePacer(double period_seconds);
  void start(Clock::time_point now);
  void wait();  // until the next tick
  uint64_t overruns() const { return overruns_; }

 private:
  Clock::duration period_;
  Clock::time_point origin_;
  uint64_t ticks_ = 0;
  uint64_t overruns_ = 0;
};

class RobotBridge {
 public:
  RobotBridge(dds::Participant& participant, BridgeConfig config, std::unique_ptr<ecb::ByteStream> device);
  ~RobotBridge();

  // Opens the device and does the handshake, retrying until connect_timeout; throws RunError.
  void connect();
  // Cycles until `stop`, or until `steps` sensor frames are published. Ends with MOTOR_STOP.
  void run(const std::atomic<bool>& stop);

  uint64_t step() const { return step_; }

 private:
  using Clock = std::chrono::steady_clock;

  // Requests and frames from DDS.
  void handle_attach_requests();
  void take_motors(Clock::time_point now);
  void release_gone_driver();
  // Publishes a decision of the arbiter and acts on it (message: describe(decision), or this).
  void apply(const drive::Decision& decision, const std::string& message = "");
  // The board.
  std::vector<double> guard_motors(Clock::time_point now);
  void exchange(const std::vector<double>& motors);
  void follow_dimension();
  void note_link_state(bool up);
  void report_link(Clock::time_point now, bool force);
  // Publishing.
  void publish_description();
  void publish_event(const std::string& kind, const std::string& text);
  double elapsed() const;

  BridgeConfig config_;
  ecb::EcbLink link_;
  ecb::MotorWatchdog watchdog_;
  CyclePacer pacer_;

  std::shared_ptr<dds::Signal> signal_;
  dds::Writer<RobotDescription> descriptions_;
  dds::Writer<DriveStatus> drive_;
  dds::Writer<Event> events_;
  dds::Writer<SensorFrame> sensors_;
  dds::Reader<MotorFrame> motors_;
  dds::Reader<AttachRequest> attach_requests_;
  dds::Reader<NodeStatus> nodes_;
  StatusPublisher status_;

  RobotDescription description_;
  uint64_t described_generation_ = 0;
  SensorFrame frame_;
  std::vector<MotorFrame> inbox_;

  uint64_t incarnation_ = new_incarnation();  // this start of the bridge: its frames, statuses, events carry it
  drive::DriveArbiter arbiter_;         // who drives the robot
  std::string stop_for_;                // a lost driver whose motors the next MOTOR_STOP ends
  bool board_stopped_ = false;          // we sent MOTOR_STOP since the last handshake / MOTOR_START
  Clock::time_point last_motor_start_{};
  uint64_t answer_step_ = 0;            // the sensor step the applied motors answer

  uint64_t step_ = 0;                   // sensor frames published
  Clock::time_point run_start_{};
  bool link_up_ = true;
  Clock::time_point last_report_{};
  uint64_t malformed_frames_ = 0;       // motor frames of the driver with the wrong number of values
  uint64_t stops_ = 0;                  // times the driver went silent and the motors were zeroed
  uint64_t lag_sum_ = 0, lag_count_ = 0;  // age (in steps) of the applied answers
};

}  // namespace lpz::bridge
