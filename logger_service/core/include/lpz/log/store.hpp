// SPDX-License-Identifier: MIT
// The logger's store: run metadata, frame sources and their samples, events
// and parameter changes in one SQLite database (schema: docs/logging.md).
// Knows nothing of DDS; the logger shell, the tests and the benchmark drive it
// in-process. All methods are thread-safe (one internal mutex), so DDS
// listener threads may append while a timer thread calls flush().
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lpz/topics.hpp"

namespace lpz::log {

struct RunMetadata {
  std::string name;
  std::string config_yaml;  // the configuration files as given
  std::string config_path;
  std::string seed;
  std::string vendor;
  std::string version;
  std::string git_revision;
  std::string host;
  std::string started_at;  // ISO 8601 UTC, e.g. 2026-12-13T16:21:08Z
};

// Optional facts about a source; the defaults fit sensors and motors.
struct SourceOptions {
  // Steps between two frames (internals recorded every k-th step: k).
  // Gaps are counted against this stride.
  uint32_t step_interval = 1;
  // For internals and motors: the robot the agent drives, so the
  // guilogger export can join an agent's x, y and internals.
  std::string robot;
  // An index on the table's step column, so that a reader finds the frame at
  // a step in a few lookups (the scene's pose sources: a replay seeks).
  bool index_steps = false;
};

// The scene's pose sources (BodyPoses, kPoseValuesPerBody channels per body,
// named "<part>.px", "<part>.py", "<part>.pz", "<part>.qx", ... "<part>.qw"):
// a robot's bodies (name and robot: the robot id) and a world's movable
// obstacles (name: world_bodies_name).
inline constexpr const char* kBodiesKind = "bodies";
inline constexpr const char* kWorldBodiesKind = "world_bodies";
std::string world_bodies_name(const std::string& sim, const std::string& world);  // "<sim>.<world>"
// The channel names of the poses of bodies named `parts` (the body index order).
std::vector<std::string> body_pose_channels(const std::vector<std::string>& parts);
// The part name of each body of a geometry: its first shape's name ("body<i>" if it has none).
std::vector<std::string> body_part_names(const std::vector<BodyShape>& shapes, uint32_t body_count);

// Counters of one source since add_source (this process's view).
struct SourceStats {
  uint64_t received = 0;    // frames stored
  uint64_t gaps = 0;        // missing frames (skipped step numbers / interval)
  uint64_t duplicates = 0;  // frames repeating the last step: dropped
  uint64_t restarts = 0;    // step went backwards (e.g. simulation reset): stored
  uint64_t malformed = 0;   // value count differed from the channel count: stored padded/truncated
  uint64_t first_step = 0;
  uint64_t last_step = 0;
  // What the source should have delivered from its first received frame on.
  uint64_t expected() const { return received + gaps; }
  bool lossless() const { return gaps == 0 && malformed == 0; }
};

// What a per-step stream should hold at the end of a run: the frames from its
// first received to its last (stats), those after the last if its server went
// further (`server_steps`: the steps it announced at its stop, 0 unknown), and
// those before the first if the stream was ours from step 0 on (a logger ready
// before its lockstep server started). A stream at an interval (poses: every
// sim.pose_interval-th step) is due at the steps 0, interval, 2 interval, ...
uint64_t expected_frames(const SourceStats& stats, uint64_t server_steps, bool from_step_zero,
                         uint32_t interval = 1);

// A robot's motors come only while an agent drives it, and an agent's
// internals only while it drives: from `from` on, the robot is driven by
// `driver` or free (DriveStatus), until the next span.
struct DriveSpan {
  uint64_t from = 0;
  bool driven = false;
  // A free span that began because the driver died (DriveState::lost): the
  // dead agent's last answers may have reached the server and no logger, and
  // nobody can send them again.
  bool driver_died = false;
  std::string driver;  // the agent driving (empty when free)
};
// The spans a DriveStatus tells (its history, oldest first; a server that sends
// none: the status itself).
std::vector<DriveSpan> spans_of_status(const DriveStatus& status);
// The spans known of a robot's incarnation with those of a status added: from
// the status's oldest span on its history holds; the spans it adds are
// appended to `added` (for the logger's driver events).
std::vector<DriveSpan> merge_drive_spans(const std::vector<DriveSpan>& known, const std::vector<DriveSpan>& told,
                                         std::vector<DriveSpan>* added = nullptr);
// The spans of one agent: driven while it drove, free otherwise (its death
// kept, the other agents' spans free).
std::vector<DriveSpan> spans_of_driver(const std::vector<DriveSpan>& robot_spans, const std::string& agent);
// The logger records each change of a robot's driver as an event of the robot
// (source: the robot id) of this kind, its text the agent ("" when free), so
// that a check of the database afterwards knows the spans too. A driver's
// death is recorded as kDriverDiedEvent instead of a free kDriverEvent, its
// text the dead agent.
inline constexpr const char* kDriverEvent = "driver";
inline constexpr const char* kDriverDiedEvent = "driver_died";
// A logger ready for a lockstep robot before its server started records this
// event of the robot: its streams are due from step 0 on, and up to the step
// of its server's `run_end` event. Text: "<server id>: sensors[ motors]".
inline constexpr const char* kFromStepZeroEvent = "from_step_0";
inline constexpr const char* kRunEndEvent = "run_end";  // a server's last event; its step: the steps it took
std::string from_step_zero_text(const std::string& server, bool sensors, bool motors);
struct FromStepZero {
  std::string server;
  bool sensors = false, motors = false;
};
FromStepZero parse_from_step_zero(const std::string& text);

// A logger whose server stopped keeping its frames for it (gave it up after sim.logger_timeout: event
// `logger_lost` about the logger; or never confirmed its joining) records this event of each robot
// concerned: its step the first step no longer kept for it, its text why. kHeldAgainEvent: the server
// waits for it again from that step (`logger_waited_for`). Frames absent in between fell out of the
// writers' history: lost for that named cause, not MISSING.
inline constexpr const char* kNotHeldEvent = "not_held";
inline constexpr const char* kHeldAgainEvent = "held_again";
struct StepRange {
  uint64_t from = 0;
  uint64_t to = UINT64_MAX;  // exclusive
};
struct HoldMark {
  uint64_t step = 0;
  bool held = false;  // kHeldAgainEvent; else kNotHeldEvent
};
// The ranges not held, from a robot's marks of one incarnation in the order recorded.
std::vector<StepRange> not_held_ranges(const std::vector<HoldMark>& marks);

// Why frames of a stream are absent (for the streams of a driver, by the
// spans: absent_driven_steps; any other stream's are all missing; in the
// ranges not held: not_held):
struct AbsentFrames {
  uint64_t while_free = 0;        // not driven: no frames were due
  uint64_t with_dead_driver = 0;  // a driver's last steps before it died: its answers cannot come any more
  uint64_t not_held = 0;          // the server did not keep them for this logger (kNotHeldEvent)
  uint64_t missing = 0;           // driven: lost by the recording
};
// The frames due at every `interval`-th step (multiples of it) in steps
// [from, to), none of which came, by cause. `spans` in the order announced;
// the state before the first span is taken to be the first span's.
AbsentFrames absent_driven_steps(const std::vector<DriveSpan>& spans, uint64_t from, uint64_t to,
                                 uint32_t interval = 1);

// One run of frames missing inside a stream: none between after_step and next_step.
struct StepGap {
  uint64_t after_step = 0;
  uint64_t next_step = 0;
};
// The steps a stream holds, fed in increasing order without repeats (sorted
// by step: a robot's motors may come from two agents at once during a hot
// swap, so in arrival order a step can come after a later one and fill what
// looked like a gap). A frame is due every `interval` steps.
class StepGapFinder {
 public:
  explicit StepGapFinder(uint32_t interval = 1) : interval_(interval == 0 ? 1 : interval) {}
  void observe(uint64_t step) {
    if (count_ > 0 && step > last_ + interval_) gaps_.push_back(StepGap{last_, step});
    if (count_ == 0) first_ = step;
    last_ = step;
    ++count_;
  }
  const std::vector<StepGap>& gaps() const { return gaps_; }
  // The stream's bounds in `stats` as the steps say (first and last stored step).
  SourceStats bounded(SourceStats stats) const {
    if (count_ > 0) stats.first_step = first_, stats.last_step = last_;
    return stats;
  }

 private:
  uint32_t interval_;
  std::vector<StepGap> gaps_;
  uint64_t first_ = 0, last_ = 0, count_ = 0;
};
// What a driver's stream (a robot's motors, an agent's internals) should
// hold: expected_frames, counting only the steps in which it was driven and in
// which its driver still lived, with the absent frames (before the first, in
// `gaps`, after the last) sorted by cause. `stats` bounded by the stored steps
// and `gaps` between them (StepGapFinder); a frame every `interval` steps.
struct DrivenAccount {
  uint64_t expected = 0;  // received + absent.missing
  AbsentFrames absent;
};
DrivenAccount account_driven_frames(const SourceStats& stats, const std::vector<StepGap>& gaps, uint64_t server_steps,
                                    bool from_step_zero, const std::vector<DriveSpan>& spans, uint32_t interval = 1,
                                    const std::vector<StepRange>& not_held = {});

// A recorded stream as the logger (at the end of its run) or `lpz_log check`
// (from the database) knows it.
struct StreamFacts {
  std::string kind;               // "sensors", "motors", "internals", "pose", ...
  SourceStats stats;              // bounded by the stored steps; gaps: the frames between them absent
  std::vector<StepGap> gaps;      // where they are absent
  bool per_step = false;          // a robot's sensors, motors or poses: a frame every step (every `interval`) of its known server
  std::vector<DriveSpan> spans;   // a driver's stream: the robot's spans (motors), its agent's (internals)
  uint64_t server_steps = 0;      // per-step streams: the steps the server announced at its end; 0 unknown
  bool from_step_zero = false;    // per-step streams: ours from step 0 on; internals: ready with the driver before the start
  uint32_t interval = 1;          // a frame every `interval` steps (internals, poses)
  std::vector<StepRange> not_held;  // where the server did not keep its frames for this logger (not_held_ranges)
};
// What the stream should hold and why the frames it lacks are absent: the
// one rule, per kind of stream, of the logger's summary and of `lpz_log check`.
// A robot's motors and an agent's internals are due only while driven
// (account_driven_frames); a per-step stream from step 0 (if ours from then)
// to its server's last step (expected_frames); any other from its first frame
// to its last.
DrivenAccount account_stream(const StreamFacts& stream);

// A stream's frames belong to incarnations of its server (SensorFrame::incarnation): a restarted
// server's steps begin again. The store records where each begins (table `incarnations`: the
// first row of a run of rows of one incarnation), and a stream is accounted per incarnation.
struct IncarnationSwitch {
  int64_t first_rowid = 0;  // rows from this one on (in rowid order) are of `incarnation`
  uint64_t incarnation = 0;
};
// The steps a stream holds in one incarnation, sorted, each once.
struct HeldSteps {
  uint64_t incarnation = 0;
  std::vector<uint64_t> steps;
};
// The rows of a stream in rowid order, sorted into its incarnations (in the order each first
// appears; with no switches: one, incarnation 0).
class IncarnationSorter {
 public:
  explicit IncarnationSorter(std::vector<IncarnationSwitch> switches);
  void row(int64_t rowid, uint64_t step);
  std::vector<HeldSteps> finish();

 private:
  std::vector<IncarnationSwitch> switches_;
  std::size_t next_ = 0;
  std::size_t current_ = 0;  // index into held_
  std::vector<HeldSteps> held_;
};
// What one incarnation of a stream was due, besides its steps (see StreamFacts).
struct IncarnationBounds {
  std::vector<DriveSpan> spans;
  uint64_t server_steps = 0;
  bool from_step_zero = false;
  std::vector<StepRange> not_held;
};
// account_stream over every incarnation of a stream, summed: `bounds_of` gives each one's facts.
DrivenAccount account_incarnations(const std::string& kind, bool per_step, uint32_t interval,
                                   const std::vector<HeldSteps>& held,
                                   const std::function<IncarnationBounds(uint64_t incarnation)>& bounds_of);

// One source's counters with its identity, for the logger's reports.
struct SourceReport {
  int64_t id = 0;
  int64_t run = 0;
  std::string kind, name;
  SourceStats stats;
};

class Store {
 public:
  // Opens or creates the database at `path` (schema created if new, WAL
  // mode). Throws std::runtime_error naming the file if it is locked by
  // another writer, corrupt, or not a database.
  static Store open(const std::string& path);

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();  // flushes

  int64_t begin_run(const RunMetadata& meta);

  // A source is one stream of frames: kind "sensors" | "motors" | "internals",
  // name = robot or agent id, channel names in order. Adding the same
  // (run, kind, name, channels) again returns the existing source.
  int64_t add_source(int64_t run, const std::string& kind, const std::string& name,
                     const std::vector<std::string>& channels, const SourceOptions& options = {});

  // Buffered in the open transaction; committed by flush(), or automatically
  // after kAutoCommitRows rows or kAutoCommitSeconds. `n` should equal the
  // channel count (otherwise padded with NULL / truncated, counted malformed).
  // Each (incarnation, step) of a source is stored once: a repeat is dropped and counted in
  // `duplicates` (a resent frame, a writer's history sent again); a new incarnation restarts the
  // sequence (`restarts`) and is recorded in the table `incarnations`.
  void append(int64_t source, uint64_t step, double sim_time, const double* values, std::size_t n,
              uint64_t incarnation = 0);
  void append(int64_t source, uint64_t step, double sim_time, const std::vector<double>& values,
              uint64_t incarnation = 0) {
    append(source, step, sim_time, values.data(), values.size(), incarnation);
  }

  // `incarnation`: the server incarnation the event belongs to (0: none), column events.incarnation.
  void add_event(int64_t run, const std::string& source, uint64_t step, double sim_time,
                 const std::string& kind, const std::string& text, uint64_t incarnation = 0);
  void add_parameter_change(int64_t run, const std::string& owner, uint64_t step, double sim_time,
                            const std::string& name, double old_value, double new_value,
                            const std::string& changed_by);
  // A snapshot of an owner's parameters (e.g. from ParameterState); the
  // guilogger export dumps the first one of each owner in its header.
  struct Parameter {
    std::string name;
    double value = 0, min_value = 0, max_value = 0;
    std::string help;
  };
  void add_parameters(int64_t run, const std::string& owner, uint64_t step,
                      const std::vector<Parameter>& parameters);
  // The scene as a view draws it (table `scene`, JSON of lpz/scene_json.hpp);
  // a geometry announced again replaces the first.
  void add_robot_geometry(int64_t run, const RobotGeometry& geometry);
  void add_world_geometry(int64_t run, const WorldGeometry& geometry);

  // Commits the current batch (one transaction) and the counters of every
  // source. Cheap when nothing is pending.
  void flush();
  void end_run(int64_t run, const std::string& ended_at, const std::string& summary_json);

  SourceStats stats(int64_t source) const;
  // The gaps recorded for a source so far, in arrival order (the gaps table).
  // While its steps never went back (stats().restarts == 0) these are exactly
  // the steps absent between its first and last frame.
  std::vector<StepGap> gaps(int64_t source) const;
  // The steps a source holds so far, in increasing order, each once (a scan
  // of its table sorted by step: for the end of a run, not per frame).
  void for_each_distinct_step(int64_t source, const std::function<void(uint64_t)>& visit) const;
  // The steps a source holds so far per incarnation (IncarnationSorter), for the end of a run.
  std::vector<HeldSteps> steps_by_incarnation(int64_t source) const;
  // Every source added through this Store, in the order added.
  std::vector<SourceReport> report() const;
  // Frames waiting in the open transaction (lost on kill -9).
  std::size_t pending_rows() const;

  static constexpr std::size_t kAutoCommitRows = 20000;
  static constexpr double kAutoCommitSeconds = 0.5;

 private:
  class Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The schema version stored in PRAGMA user_version.
inline constexpr int kSchemaVersion = 1;
// SQLite allows 2000 columns in a table and in a result set: a source table
// holds step, sim_time and at most this many channels (so that rowid, step,
// sim_time and all channels fit in one SELECT); further channels go to
// continuation tables.
inline constexpr std::size_t kMaxChannelsPerTable = 1997;

}  // namespace lpz::log
