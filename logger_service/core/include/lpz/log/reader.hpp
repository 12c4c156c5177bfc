// SPDX-License-Identifier: MIT
// Read-only access to a logger database: what the export and inspection
// tools (lpz_log) and the tests use. Writes nothing.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lpz/log/store.hpp"

namespace lpz::log {

struct RunInfo {
  int64_t id = 0;
  RunMetadata meta;
  std::string ended_at;  // empty while running or after a crash
  std::string summary_json;
};

struct ChannelInfo {
  std::string name;    // as the source declared it
  std::string table;   // the table holding it (continuation tables for very wide sources)
  std::string column;  // its column there (== name unless it had to be made unique)
};

struct SourceInfo {
  int64_t id = 0;
  int64_t run = 0;
  std::string kind, name, table, robot;
  uint32_t step_interval = 1;
  std::vector<ChannelInfo> channels;
  SourceStats recorded;  // the counters as last committed by the logger
  std::string label() const { return kind + ":" + name; }
};

struct Frame {
  uint64_t step = 0;
  double sim_time = 0;
  std::vector<double> values;  // NaN where the database holds NULL
};

struct EventRow {
  std::string source;
  uint64_t step = 0;
  double sim_time = 0;
  std::string kind, text;
  uint64_t incarnation = 0;  // the server incarnation it belongs to; 0 none (or an older database)
};

struct ParameterChangeRow {
  std::string owner;
  uint64_t step = 0;
  double sim_time = 0;
  std::string name;
  double old_value = 0, new_value = 0;
  std::string changed_by;
};

struct ParameterRow {
  std::string owner;
  uint64_t step = 0;
  Store::Parameter parameter;
};

struct GapRow {
  uint64_t after_step = 0, next_step = 0, missing = 0;
  double sim_time = 0;
};

// Pulls one source's frames in recording order (continuation tables joined
// back in). Obtained from Reader::frames; must not outlive the Reader.
class FrameCursor {
 public:
  FrameCursor(FrameCursor&&) noexcept;
  FrameCursor& operator=(FrameCursor&&) noexcept;
  ~FrameCursor();
  // Fills `frame` and returns true, or returns false at the end.
  bool next(Frame& frame);

 private:
  friend class Reader;
  class Impl;
  explicit FrameCursor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class Reader {
 public:
  // Opens read-only. Throws std::runtime_error naming the file if it is
  // missing, not a database, corrupt, or not a logger database.
  static Reader open(const std::string& path);
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;
  ~Reader();

  const std::string& path() const;
  std::vector<RunInfo> runs() const;
  // Throws std::runtime_error listing the runs if `run` does not exist.
  RunInfo run(int64_t run) const;
  std::vector<SourceInfo> sources(int64_t run) const;
  std::vector<EventRow> events(int64_t run) const;
  std::vector<ParameterChangeRow> parameter_changes(int64_t run) const;
  std::vector<ParameterRow> parameters(int64_t run) const;
  std::vector<GapRow> gaps(int64_t source) const;

  // Rows actually stored for a source.
  int64_t row_count(const SourceInfo& source) const;
  FrameCursor frames(const SourceInfo& source) const;
  // Calls `visit` for each frame in recording order (continuation tables
  // joined back in); returns the number of frames.
  int64_t for_each_frame(const SourceInfo& source,
                         const std::function<void(const Frame&)>& visit) const;
  // Only the step column, in recording order (cheap scan for checks).
  void for_each_step(const SourceInfo& source, const std::function<void(uint64_t)>& visit) const;
  // Each stored step once, in increasing order (what a stream holds, whatever the arrival order).
  void for_each_distinct_step(const SourceInfo& source, const std::function<void(uint64_t)>& visit) const;
  // Each stored step once per incarnation of the stream's server (Store::steps_by_incarnation); a
  // recording without incarnations (an older one) is one, incarnation 0.
  std::vector<HeldSteps> steps_by_incarnation(const SourceInfo& source) const;

  // The scene of a run as a view draws it (the `scene` table, parsed back, by sim and name;
  // empty for a recording without one). Throws std::runtime_error naming the
  // run and the geometry if a stored one does not parse.
  std::vector<RobotGeometry> robot_geometries(int64_t run) const;
  std::vector<WorldGeometry> world_geometries(int64_t run) const;
  // The scene's pose sources of a run (kinds kBodiesKind and kWorldBodiesKind).
  std::vector<SourceInfo> body_sources(int64_t run) const;
  // The last frame recorded at or before `step` (the latest row of the
  // highest such step); false if there is none. A few B-tree lookups for
  // sources with index_steps (the pose sources), else a scan of the table.
  bool frame_at(const SourceInfo& source, uint64_t step, Frame& frame) const;
  // A pose source's frame at or before `step` as BodyPoses (owner_id: the
  // robot id, or the world name as on the wire); nullopt if none.
  std::optional<BodyPoses> body_poses_at(const SourceInfo& source, uint64_t step) const;

  // "ok" or SQLite's list of problems.
  std::string integrity_check() const;

 private:
  class Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lpz::log
