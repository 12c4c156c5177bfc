// SPDX-License-Identifier: MIT
// The DDS shell of the logger: discovers robots and agents from their
// description topics (late joiners too), records every frame, event and
// parameter change into the store, and ends the run when the simulations it
// follows have stopped.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "lpz/dds/participant.hpp"
#include "lpz/log/store.hpp"
#include "lpz/status.hpp"
#include "lpz/topics.hpp"

namespace lpz::logger {

using Clock = std::chrono::steady_clock;

struct LoggerConfig {
  std::string id = "log0";
  bool exit_when_sims_stop = true;  // false: record until interrupted
  std::chrono::milliseconds drain_quiet{500};  // after the sims stopped: quiet this long, then end
  std::chrono::milliseconds drain_max{5000};
  // After a stop request (SIGINT, SIGTERM): record what is in flight until it
  // is quiet for drain_quiet, at most this long (an experiment stopped as a
  // whole still brings its sims' last frames and their end).
  std::chrono::milliseconds stop_grace{1500};
  // A logger in a sim_server's process: the ids of the components there (the server, its agents).
  // Once the host says they ended (local_nodes_ended()) and every sim and agent this logger has heard
  // of is one of them, their frames are all in its readers (a write within the process delivers
  // before it returns), so the run ends without waiting for drain_quiet.
  std::set<std::string> local_nodes;
  // A logger joining a running lockstep server makes its readers of a robot's frames once the server
  // confirmed the joining (it waits for us then); without a confirmation this long (a server gone, or
  // busy), it makes them anyway and names what it lacks as not held.
  std::chrono::milliseconds join_timeout{3000};
};

struct LoggerSummary {
  uint64_t frames = 0;
  uint64_t missing = 0;  // frames known to be missing (gaps, and steps short of the sims' last step)
  // Frames (motors, internals) an agent took with it when it died (killed,
  // its host lost): from its last recorded frame until its death was noticed;
  // an answer may have reached the server but no logger (lockstep), or none
  // was sent (free-running). Not the recording's loss, so not `missing`;
  // named in `text`.
  uint64_t died_with_driver = 0;
  // Frames a server did not keep for this logger (it gave the logger up after sim.logger_timeout, or never
  // confirmed its joining): fell out of the writers' history; named in `text`, not `missing`.
  uint64_t not_held = 0;
  std::string text;      // one line per source
  // Set when the store failed (disk full, folder read-only, I/O error): recording stopped there;
  // the batches committed before are kept. The run is not ended (end_run would fail too).
  std::string storage_error;
};

// What a logger that cannot record (any more) tells the experiment: an Event of kind
// kRecordingStoppedEvent and its NodeStatus (stopped, detail = the reason).
inline constexpr const char* kRecordingStoppedEvent = "recording_stopped";
void announce_recording_stopped(dds::Participant& participant, StatusPublisher& status, uint64_t step,
                                const std::string& reason);

class LoggerService {
 public:
  LoggerService(dds::Participant& participant, log::Store& store, int64_t run, LoggerConfig config);
  ~LoggerService();
  // Records until the followed simulations stopped, or `stop` turns true
  // (then what is in flight, see stop_grace), or until the store fails.
  LoggerSummary run(const std::atomic<bool>& stop);
  // The components of config.local_nodes have ended (called from another thread).
  void local_nodes_ended();

 private:
  struct Stream;
  struct Progress;
  bool discover();
  void note_joinings(const NodeStatus& sim);
  void clear_robots();
  void open_streams();
  bool cleared(const Stream& s) const;
  void open_reader(Stream& s);
  double control_period_of(const std::string& robot) const;
  void note_hold(const Event& e);
  void mark_hold(const std::string& robot, uint64_t incarnation, uint64_t step, bool held, const std::string& why);
  bool discover_scene();
  void add_bodies_stream(const std::string& kind, const std::string& name, const std::string& robot,
                         const std::string& sim, const std::string& topic_name, const std::vector<BodyShape>& shapes, uint32_t body_count);
  bool scene_ready(const std::string& robot);
  std::size_t record();
  void took(Stream& stream, uint64_t step, uint64_t incarnation);
  struct FromStart;
  FromStart from_start_of(const std::string& robot, uint64_t incarnation) const;
  uint64_t server_steps_of(const std::string& sim, uint64_t incarnation) const;
  void note_sim(const NodeStatus& s);
  bool announce_readiness();
  void publish_progress();
  void hold_for_first_frame(const Stream& s, const std::string& robot, uint64_t incarnation, const Stream& sensors,
                            Clock::time_point now, uint64_t& step, bool& incomplete) const;
  void index_paced_streams();
  bool sims_stopped() const;
  bool only_local_writers() const;
  LoggerSummary record_until_stopped(const std::atomic<bool>& stop);
  LoggerSummary summarize();

  dds::Participant& participant_;
  log::Store& store_;
  int64_t run_;
  LoggerConfig config_;
  uint64_t incarnation_ = new_incarnation();  // this start of the logger (RecordProgress: a restart begins anew)
  std::shared_ptr<dds::Signal> signal_;
  dds::Reader<RobotDescription> robots_;
  dds::Reader<InternalsDescription> agents_;
  dds::Reader<NodeStatus> nodes_;
  dds::Reader<Event> events_;
  dds::Reader<ParameterChange> changes_;
  dds::Reader<ParameterState> parameters_;
  dds::Reader<DriveStatus> drive_;
  dds::Reader<RobotGeometry> robot_scenes_;
  dds::Reader<WorldGeometry> world_scenes_;
  dds::Writer<RecordProgress> progress_writer_;
  StatusPublisher status_;
  std::vector<std::unique_ptr<Stream>> streams_;
  // The streams by name (a robot's sensors, motors, pose and bodies; an agent's internals; a world's
  // bodies): readiness and progress look at a robot's few streams, not at every robot's.
  std::map<std::string, std::vector<Stream*>> streams_named_;
  void add_stream(std::unique_ptr<Stream> s);
  const std::vector<Stream*>& streams_named(const std::string& name) const;
  std::map<std::string, Progress> progress_;  // robot id -> what we last published
  std::map<std::string, std::vector<const Stream*>> paced_;  // robot id -> the streams that pace it
  std::size_t paced_count_ = 0;  // streams_.size() + robot_geometry_.size() when paced_ was made
  std::map<std::string, std::string> robot_sim_;  // robot id -> id of the sim serving it
  std::map<std::string, std::string> driver_;     // robot id -> agent driving it
  // (robot id, server incarnation) -> driven or not, from which step
  std::map<std::pair<std::string, uint64_t>, std::vector<log::DriveSpan>> drive_spans_;
  std::map<std::string, std::vector<uint64_t>> robot_incarnations_;  // robot id -> its server's incarnations seen
  std::map<std::pair<std::string, uint64_t>, uint64_t> server_end_;  // (sim id, incarnation) -> its run_end step
  std::map<std::string, uint32_t> pose_interval_;  // robot id -> its pose interval (0: none)
  std::map<std::string, RobotGeometry> robot_geometry_;  // robot id -> its geometry (shapes left out)
  std::map<std::string, uint32_t> world_bodies_;  // world_bodies_name -> its movable obstacles
  std::map<std::string, uint64_t> stopped_sims_;  // sim id -> steps done when it first stopped
  std::map<std::string, bool> sims_;              // sim id -> seen
  std::atomic<bool> local_nodes_ended_{false};
  std::map<std::string, NodeState> sim_state_;    // sim id -> its state as last announced
  std::map<std::string, bool> lockstep_;          // robot id -> served in lockstep
  // We were ready for a robot before its lockstep server started: its sensors
  // (and motors, if it was driven then) are ours from step 0 on, so frames
  // before the first one received are missing. Noted per robot until the first
  // frame of a new incarnation of its server arrives, then kept for that one.
  struct FromStart {
    bool sensors = false, motors = false;
  };
  std::map<std::string, FromStart> pending_from_start_;  // robot id -> ready before the start to come
  // Whether a robot's server keeps its frames for us: the readers of a robot's streams (and its driver's
  // internals) are made only once it does (a reader receives the writers' history at once).
  struct Hold {
    bool cleared = false;  // its readers may be made
    std::optional<Clock::time_point> joining_since;  // our joining of its server's start sent
    uint64_t incarnation = 0;  // of that start
    bool unconfirmed = false;  // made without the server's confirmation (join_timeout)
  };
  std::map<std::string, Hold> holds_;  // robot id ->
  std::map<std::string, std::vector<std::string>> confirmed_;  // sim id -> robots it confirmed our joining of
  std::size_t unopened_ = 0;  // streams without their reader yet
  // (robot id, server incarnation) -> where its server stopped and began again to keep frames for us
  std::map<std::pair<std::string, uint64_t>, std::vector<log::HoldMark>> hold_marks_;
  std::map<std::pair<std::string, uint64_t>, FromStart> from_start_;  // (robot id, incarnation)
};

}  // namespace lpz::logger
