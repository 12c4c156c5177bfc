// SPDX-License-Identifier: MIT
// Replay of a logger database: a Recording holds one run's streams in memory,
// a Player moves through it (play, pause, speed, seek) and shows each step in
// a SceneModel, so the page cannot tell a replay from a live run. No DDS.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "lpz/topics.hpp"
#include "scene_model.hpp"

namespace lpz::viewer {

struct RecordedStream {
  std::string source;  // "sensors:r0", "pose:r0", "bodies:r0", "world_bodies:sim0.w0", "internals:sox0", ...
  std::vector<std::string> names;
  uint32_t interval = 1;
  std::vector<uint64_t> steps;  // increasing
  std::vector<double> sim_times;
  std::vector<std::vector<double>> values;
  // Index of the newest frame at or before `step`, or -1.
  long at(uint64_t step) const;
};

class Recording {
 public:
  // Reads the newest run (or `run`). Throws std::runtime_error naming the file
  // when it is not a logger database or holds no runs.
  static Recording load(const std::string& path, int64_t run = 0);

  const std::string& experiment() const { return experiment_; }
  uint64_t first_step() const { return first_step_; }
  uint64_t last_step() const { return last_step_; }
  double step_size() const { return step_size_; }
  uint32_t control_interval() const { return control_interval_; }
  const std::vector<RobotDescription>& robots() const { return robots_; }
  const std::vector<RecordedStream>& streams() const { return streams_; }
  const std::vector<RobotGeometry>& robot_geometries() const { return robot_geometries_; }
  const std::vector<WorldGeometry>& world_geometries() const { return world_geometries_; }
  // Problems the page should be told of ("the recording holds no poses ...").
  const std::vector<std::string>& warnings() const { return warnings_; }
  // The parameters of every owner as they were at `step`.
  std::vector<ParameterState> parameters_at(uint64_t step) const;
  const std::vector<Event>& events() const { return events_; }
  // Who drove each robot at `step` (free, driven by an agent, lost), from the
  // logger's record of every drive change; robots whose first change comes
  // later are left out (not known yet).
  std::vector<DriveStatus> drives_at(uint64_t step) const;

  // Announces robots, streams and parameters to `model` (once, at start).
  void describe(SceneModel& model) const;

 private:
  struct ParameterHistory {
    std::vector<Parameter> initial;
    struct Change {
      uint64_t step;
      std::string name;
      double value;
    };
    std::vector<Change> changes;
  };
  std::string experiment_;
  uint64_t first_step_ = 0, last_step_ = 0;
  double step_size_ = 0.01;
  uint32_t control_interval_ = 1;
  std::vector<RobotDescription> robots_;
  std::vector<RecordedStream> streams_;
  std::vector<RobotGeometry> robot_geometries_;
  std::vector<WorldGeometry> world_geometries_;
  std::map<std::string, ParameterHistory> parameters_;
  std::map<std::string, std::vector<DriveStatus>> drives_;  // robot -> its drive changes, in step order
  std::vector<Event> events_;
  std::vector<std::string> warnings_;
};

class Player {
 public:
  using Clock = std::chrono::steady_clock;
  Player(const Recording& recording, SceneModel& model);

  void play(Clock::time_point now);
  void pause();
  // Recording seconds per wall second; throws std::invalid_argument unless 0 < speed <= 1000.
  void set_speed(double speed, Clock::time_point now);
  // Shows step `step` (clamped to the recording) and pauses nothing.
  // Throws std::invalid_argument for a step outside the recording.
  void seek(uint64_t step, Clock::time_point now);
  // Moves on while playing; stops at the end.
  void tick(Clock::time_point now);

  bool playing() const { return playing_; }
  double speed() const { return speed_; }
  uint64_t step() const { return step_; }

 private:
  void show(uint64_t step);

  const Recording& recording_;
  SceneModel& model_;
  bool playing_ = false;
  double speed_ = 1.0;
  uint64_t step_ = 0;
  // Playing: the step and the time from which the clock runs.
  uint64_t anchor_step_ = 0;
  Clock::time_point anchor_time_;
  std::vector<long> shown_;  // per stream: the frame index in the model
  std::vector<ParameterState> shown_parameters_;
  std::vector<DriveStatus> shown_drives_;
  bool shown_once_ = false;
};

}  // namespace lpz::viewer
