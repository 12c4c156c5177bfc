// SPDX-License-Identifier: MIT
// The DDS shell of a controller agent: finds its robot from the description
// topic, asks its server to drive it, and answers every sensor frame with the
// motor frame of its AgentCore, publishing the controller's internals.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include <spdlog/logger.h>
#include <string>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/dds/participant.hpp"
#include "lpz/parameter_server.hpp"
#include "lpz/process.hpp"
#include "lpz/sleep_watch.hpp"
#include "lpz/status.hpp"
#include "lpz/topics.hpp"

namespace lpz::agent {

struct AgentConfig {
  std::string id = "agent0";
  std::string robot_id;    // empty: the first free robot (of robot_kind, if given)
  std::string robot_kind;
  bool take_over = false;  // hot swap: replace the robot's current driver
  int loggers = 0;         // loggers to wait for before answering the first frame
  bool exit_with_sim = true;
  bool secured = false;     // DDS Security on: a missing robot may mean a refused identity
  std::chrono::milliseconds attach_timeout{30000};
  // Hosted in its sim's process (sim_server --agents): the handler also learns and writes the
  // internals, instead of waking the agent's own thread every step; with fifty robots on two
  // cores those wake-ups cost more CPU than Sox's learning (docs/benchmarks.md).
  bool learn_in_handler = false;
};

// The agent cannot drive (no robot, attach refused): exit code 3.
using AgentError = lpz::RunError;

class Agent {
 public:
  using Clock = std::chrono::steady_clock;
  Agent(dds::Participant& participant, AgentConfig config, std::unique_ptr<ctrl::AgentCore> core);
  ~Agent();
  // Drives the robot until its simulation stops, the robot is taken over,
  // or `stop` turns true. Throws AgentError when it cannot attach.
  void run(const std::atomic<bool>& stop);
  uint64_t steps() const { return steps_; }

 private:
  RobotDescription find_robot(const std::atomic<bool>& stop);
  void attach(const RobotDescription& robot, const std::atomic<bool>& stop);
  void wait_for_readers(const std::atomic<bool>& stop);
  // Answering runs on the middleware's thread as a frame arrives (on_sensors:
  // the controller acts, the motors go out); the agent's own thread then lets
  // the controller learn (learn_pending) and writes the internals (publish).
  // step_mutex_ orders them, so step k's learning always precedes step k+1's
  // action. Only the handler takes from the sensor reader (Fast DDS holds the
  // reader's locks while it calls it; a take from another thread can
  // deadlock). Nothing but the motors is written on the middleware's thread,
  // and nothing is written while step_mutex_ is held by our thread: a write
  // that waits for acknowledgements needs the middleware's thread free.
  void on_sensors();
  void answer(const SensorFrame& frame);
  void learn_pending();
  bool publish();
  bool still_driving();
  void notice_sleep();
  void keep_alive();
  void ask_again(const std::string& why);
  void take_poses();
  void request_attach();
  std::vector<Parameter> parameters() const;
  bool sim_stopped();
  void on_node_status();
  void publish_event(const std::string& kind, const std::string& text);

  dds::Participant& participant_;
  AgentConfig config_;
  std::unique_ptr<ctrl::AgentCore> core_;
  std::shared_ptr<dds::Signal> signal_;
  dds::Reader<RobotDescription> robots_;
  dds::Reader<DriveStatus> drive_;
  std::shared_ptr<dds::Signal> nodes_signal_;  // the node-status reader's: its handler keeps the servers' statuses
  dds::Reader<NodeStatus> nodes_;
  dds::Writer<AttachRequest> attach_;
  dds::Writer<InternalsDescription> internals_description_;
  dds::Writer<Event> events_;
  StatusPublisher status_;

  RobotDescription robot_;
  dds::Reader<SensorFrame> sensors_;
  dds::Writer<MotorFrame> motors_;
  dds::Writer<InternalsFrame> internals_;
  dds::Reader<RobotPose> poses_;  // only with a reward: the robot's pose feeds it
  bool reads_poses_ = false;
  std::vector<RobotPose> pose_inbox_;
  uint64_t drive_since_ = 0;
  bool answered_any_ = false;
  MotorFrame last_answer_;
  InternalsFrame internals_frame_;
  Eigen::VectorXd x_, y_, internals_values_;
  std::vector<SensorFrame> inbox_;
  std::shared_ptr<dds::Signal> sensor_signal_;  // the sensor reader's: its handler answers
  struct ServerStatus {
    NodeStatus status;
    bool unread = false;
  };
  std::mutex nodes_mutex_;  // servers_: the node-status handler vs our thread
  std::map<std::string, ServerStatus> servers_;  // the newest status of each server or bridge
  std::vector<NodeStatus> nodes_inbox_;          // the handler's reused buffer
  std::mutex step_mutex_;        // the controller and the answer state: middleware thread vs ours
  std::atomic<bool> answering_{false};  // ready: the handler answers frames
  // The robot was freed, or we slept longer than our motors' lease (the server has freed it by
  // then): no frame is answered until the server grants the robot again (under step_mutex_).
  bool reattaching_ = false;
  bool ask_pending_ = false;             // our thread sends the request (the handler writes only motors)
  std::string asleep_text_;              // what the handler noticed, for our thread's log and event
  Clock::time_point asked_at_{};
  uint64_t sleeps_seen_ = SleepWatch::process().sleeps().count;  // the sleeps we have dealt with
  Clock::time_point alive_said_at_{};    // the motor writer's liveliness asserted (keep_alive)
  bool finish_pending_ = false;  // a step acted on, not yet learned
  uint64_t pending_step_ = 0;
  double pending_time_ = 0;
  uint64_t pending_incarnation_ = 0;
  std::vector<InternalsFrame> internals_out_, internals_writing_;  // learned, to be written by our thread
  std::size_t internals_count_ = 0;  // used entries of internals_out_ (their buffers are reused)
  uint64_t progress_step_ = 0;
  uint64_t steps_ = 0;
  // Why the agent stopped driving. It lets the robot go (detach) unless the robot is not its own any more.
  enum class StopReason {
    requested,      // SIGINT, SIGTERM
    sim_stopped,    // the robot's server ended its run
    taken_over,     // another agent drives the robot now
    robot_changed,  // the robot's sensors or motors changed: this controller does not fit
  };
  StopReason stop_reason_ = StopReason::requested;
  std::string stop_text_;  // the reason for people
  std::unique_ptr<ParameterServer> params_;
  std::shared_ptr<spdlog::logger> log_;  // named after the agent: several agents may share a process
  double last_sim_time_ = 0;
  std::string sim_incarnation_;  // host:pid of the robot's server
  std::set<std::string> refused_robots_;  // attaching by kind or any: robots that said no
};

}  // namespace lpz::agent
