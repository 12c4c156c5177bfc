// SPDX-License-Identifier: MIT
// The DDS shell around the simulation core: publishes robot descriptions and
// sensor frames, takes attach requests and motor frames, steps the worlds in
// lockstep with their agents or free-running, paced to a real-time factor.
#pragma once

#include <atomic>
#include <chrono>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lpz/config.hpp"
#include "lpz/dds/participant.hpp"
#include "lpz/drive.hpp"
#include "lpz/parameter_server.hpp"
#include "lpz/process.hpp"
#include "lpz/sim/logger_flow.hpp"
#include "lpz/sim/world.hpp"
#include "lpz/sleep_watch.hpp"
#include "lpz/status.hpp"
#include "lpz/topics.hpp"

namespace lpz::server {

struct ServerConfig {
  std::string id = "sim0";
  bool lockstep = true;
  double realtime_factor = 0;    // 0: as fast as possible
  double motor_timeout = 2.0;    // [s] lockstep: warn and step on without an answer
  double resend_after = 0.1;     // [s] lockstep: resend an unanswered sensor frame
  double start_timeout = 30;     // [s] lockstep: wait this long for the agents and loggers
  bool await_agents = true;      // lockstep: start only when every robot is driven
  int loggers = 0;               // loggers to wait for before step 0
  uint32_t pose_interval = 1;    // publish each robot's body pose every k-th step; 0: never
  bool wait_on_detach = false;   // lockstep: a robot that lost its agent halts the world until one attaches
  uint64_t steps = 0;            // 0: until a quit command
  // Flow control: never run more than this many steps ahead of what a logger
  // has taken (0: off), so frames are lost only if a logger is silent for
  // longer than logger_timeout, however short the writer history.
  uint32_t logger_window = 256;
  double logger_timeout = 5.0;   // [s] then go on without that logger (its recording gets gaps)
  double start_check = 2.0;      // [s] listen this long for a server already serving our robots (0: do not)

  // Reads the server's keys of the `sim` section (the worlds are the core's).
  static ServerConfig from_yaml(const config::Node& sim_section);
};

// A second experiment started by mistake in the same domain (the same file twice, another file with
// the same robot ids) must not disturb the first. Before a server announces anything (its status,
// its robots), it listens for `config.start_check` seconds to the robots and nodes already there;
// if a server that answers (a live one: a killed one's announcements outlive it for a moment)
// serves one of `robot_ids`, it throws RunError naming that server, its host and pid. `may_ask`:
// false with DDS Security, where a sim may not ask (then one whose status says it runs counts).
void refuse_if_served_elsewhere(dds::Participant& participant, const ServerConfig& config,
                                const std::vector<std::string>& robot_ids, bool may_ask);

// Why a run ended badly; the process exits with code 3 and this message.
using RunError = lpz::RunError;

class SimServer {
 public:
  SimServer(dds::Participant& participant, ServerConfig config, std::vector<std::unique_ptr<sim::World>> worlds);
  ~SimServer();
  // Runs until `steps` control steps are done, a quit command arrives or
  // `stop` turns true (SIGINT, SIGTERM); then publishes the run's end (a
  // run_end event, NodeStatus stopped) either way. Throws RunError when the
  // run cannot go on (e.g. no agent attached in time).
  void run(const std::atomic<bool>& stop);

  uint64_t step() const { return step_; }
  uint64_t motor_timeouts() const { return motor_timeouts_; }

 private:
  struct Robot;
  struct WorldScene;

  void announce();
  void handle_attach_requests();
  void handle_commands();
  // Publishes a decision of a robot's DriveArbiter and acts on it.
  void apply(Robot& robot, const drive::Decision& decision);
  bool waiting_for_agents();
  std::vector<Parameter> parameters() const;
  void set_parameter(const std::string& name, double value);
  // `step`: the step the event names, if not the current one.
  void publish_event(const std::string& kind, const std::string& text, const std::string& about = "",
                     std::optional<uint64_t> step = std::nullopt);
  void wait_for_start();
  bool start_condition_met(std::string& missing);
  void publish_sensors();
  void collect_motors();
  void take_motors(bool lockstep);
  void apply_motors();
  void pace();
  void take_record_progress();
  void confirm_joinings();
  void wait_for_loggers();
  void resend_step_zero();
  void woke_up();

  dds::Participant& participant_;
  ServerConfig config_;
  // This start of the server (every frame, DriveStatus and Event carries it): a restarted server's
  // steps begin at 0 again, and a logger tells its frames from ours sent again.
  uint64_t incarnation_ = new_incarnation();
  std::vector<std::unique_ptr<sim::World>> worlds_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::vector<std::unique_ptr<WorldScene>> world_scenes_;
  std::shared_ptr<dds::Signal> signal_;  // rung by every reader below
  dds::Writer<RobotDescription> descriptions_;
  dds::Writer<DriveStatus> drive_;
  dds::Writer<RobotGeometry> robot_geometry_;  // once per robot
  dds::Writer<WorldGeometry> world_geometry_;  // once per world
  dds::Writer<Event> events_;
  dds::Reader<AttachRequest> attach_requests_;
  dds::Reader<SimCommand> commands_;
  dds::Reader<NodeStatus> nodes_;
  StatusPublisher status_;
  std::unique_ptr<ParameterServer> params_;
  std::vector<NodeStatus> known_nodes_;
  // Flow control: what each logger has taken of each of our robots.
  dds::Reader<RecordProgress> record_progress_;
  std::vector<RecordProgress> progress_inbox_;
  sim::LoggerFlow logger_flow_{0};  // the window is set once the frame history is known
  uint64_t logger_waits_ = 0;   // steps that waited for a logger
  double logger_wait_s_ = 0;    // [s] spent waiting for loggers

  uint64_t step_ = 0;  // control steps done; monotonic across resets
  bool paused_ = false;
  bool single_step_ = false;
  bool quit_ = false;
  const std::atomic<bool>* stop_ = nullptr;  // run()'s stop request
  bool stopping() const { return quit_ || (stop_ && *stop_); }
  uint64_t motor_timeouts_ = 0;
  uint64_t resends_ = 0;  // sensor frames sent again because no answer came in time
  std::chrono::steady_clock::time_point pace_origin_;
  uint64_t pace_origin_step_ = 0;
  uint64_t sleeps_seen_ = SleepWatch::process().sleeps().count;  // the sleeps of this process dealt with
  // After a sleep of ours: the agents' liveliness is not judged until their assertions are in again.
  std::chrono::steady_clock::time_point liveliness_judged_from_{};
  std::chrono::steady_clock::time_point woke_at_{};  // the last wake-up from such a sleep
};

}  // namespace lpz::server
