// SPDX-License-Identifier: MIT
// What the viewer knows of an experiment, and the page's messages made from it
// (docs/viewer.md, section Protocol). A pure core: the live DDS shell and the
// replay of a recording both feed it, the web server reads it. Thread-safe: the
// feeds write from their own threads, the server reads from its own.
//
// Every change gets a version number; a client keeps a cursor per kind of
// message and asks for what is newer, so nothing is queued per client: a slow
// client simply gets the newest state the next time it is served.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lpz/topics.hpp"

namespace lpz::viewer {

using json = nlohmann::json;

// What a client has already been sent.
struct ClientCursor {
  uint64_t announcements = 0;  // robot, world, source, params messages
  uint64_t status = 0;
  uint64_t frame = 0;
  uint64_t events = 0;
};

// A page's plot or matrix panel: channels of one source.
struct Subscription {
  std::string id;
  std::string source;                 // "internals:sox0", "sensors:r0", ...
  std::vector<std::size_t> channels;  // indices into the source's names
  uint64_t seen = 0;                  // the sample version last sent
};

class SceneModel {
 public:
  // ---- fed by the live shell or the replay ----
  void set_robot(const RobotDescription& description);
  void set_robot_geometry(const RobotGeometry& geometry);
  void set_world_geometry(const WorldGeometry& geometry);
  void set_agent(const InternalsDescription& description);
  // Body poses of a robot or a world's movable obstacles (owner_id).
  void set_body_poses(const BodyPoses& poses);
  // The main body's pose: drawn as the robot's first body while no BodyPoses
  // came for it (a sim or a recording with main-body poses only).
  void set_robot_pose(const RobotPose& pose);
  void set_sensors(const SensorFrame& frame);
  void set_motors(const MotorFrame& frame);
  void set_internals(const InternalsFrame& frame);
  void set_drive(const DriveStatus& drive);
  // Every robot's drive state at once; robots not listed have none (replay: as at the step shown).
  void set_drives(const std::vector<DriveStatus>& drives);
  void set_node(const NodeStatus& node);
  void set_parameters(const ParameterState& state);
  void add_event(const Event& event);
  // A stream without a description topic of its own (replay): its channel names.
  void set_source(const std::string& source, const std::vector<std::string>& names, uint32_t interval);
  // The newest sample of any source (replay feeds every kind through this).
  void set_sample(const std::string& source, uint64_t step, double sim_time, const std::vector<double>& values);
  // The step the view shows (replay: the step sought or played to). Live, the
  // newest step of any pose or sensor frame sets it.
  void set_clock(uint64_t step, double sim_time);
  // Forgets every pose and sample, or those of one source (replay: sought back to before it began).
  void clear_samples();
  void clear_sample(const std::string& source);
  // Replay: whether it plays and how fast, sent with the status.
  void set_replay_state(bool playing, double speed);

  // ---- read by the server ----
  // robot, world, source and params messages newer than `cursor`; advances it.
  std::vector<std::string> announcements_since(uint64_t& cursor) const;
  // The newest frame (a binary message, frame_codec.hpp) if it is newer than
  // `cursor`, else null. Encoded once per version and shared by every client.
  std::shared_ptr<const std::string> frame_since(uint64_t& cursor) const;
  // The status message if it changed since `cursor` (or always, with `force`).
  std::optional<std::string> status_since(uint64_t& cursor, bool force) const;
  std::vector<std::string> events_since(uint64_t& cursor) const;

  // Throws std::invalid_argument naming the unknown source (and the known
  // ones) or the bad pattern (and the channels). Empty pattern: every channel.
  Subscription subscribe(const std::string& id, const std::string& source, const std::string& pattern) const;
  // The subscription's newest values if newer than what it was sent.
  std::optional<std::string> values_since(Subscription& subscription) const;

  // What the feeds need to read: sources some client subscribed to, and
  // whether any client is connected (then sensors are read for the IR rays).
  void add_interest(const std::string& source, int delta);
  std::set<std::string> wanted_sources() const;
  void set_client_count(int count);
  int client_count() const;

  // Facts for messages and tests.
  std::vector<std::string> robot_ids() const;
  bool has_source(const std::string& source) const;
  // Whether the robot's geometry announced IR rays (the page colours them by the sensors).
  bool has_rays(const std::string& robot_id) const;
  uint64_t step() const;
  // The owners a frame's entries refer to by index (robot ids, world names), as the "owners" message has them.
  std::vector<std::string> frame_owners() const;

  // Robot description as the page gets it (snake_case fields of topics.hpp).
  static json to_json(const RobotDescription& description);

 private:
  struct Announcement {
    uint64_t version = 0;
    std::string text;
  };
  struct Source {
    std::vector<std::string> names;
    uint32_t interval = 1;
  };
  struct Sample {
    uint64_t version = 0;
    uint64_t step = 0;
    double sim_time = 0;
    std::vector<double> values;
  };
  uint64_t bump() { return ++version_; }
  void announce(const std::string& key, const json& message);
  void announce_robot(const std::string& robot_id);
  void announce_source(const std::string& source, const std::vector<std::string>& names, uint32_t interval);
  void store_sample(const std::string& source, uint64_t step, double sim_time, const std::vector<double>& values);
  void advance_clock(uint64_t step, double sim_time);
  void frame_changed() { frame_version_ = bump(); }
  // Adds a new owner to the frames' owner table, and announces the grown table.
  void note_owner(const std::string& owner);
  void status_changed() { status_version_ = bump(); }
  std::string encode_frame() const;
  json status_json() const;

  mutable std::mutex mutex_;
  uint64_t version_ = 0;
  std::map<std::string, Announcement> announcements_;  // "robot:r0", "world:sim/w", "source:...", "params:..."
  uint64_t announced_ = 0;                              // the newest announcement's version
  std::map<std::string, RobotDescription> robots_;
  std::map<std::string, RobotGeometry> robot_geometry_;
  std::map<std::string, Source> sources_;
  std::map<std::string, Sample> samples_;
  std::map<std::string, std::vector<double>> body_poses_;  // owner -> 7 per body
  std::map<std::string, std::vector<double>> main_poses_;  // robot -> 7 (main body only)
  std::map<std::string, DriveStatus> drives_;
  std::map<std::string, NodeStatus> nodes_;
  std::deque<std::pair<uint64_t, Event>> events_;
  uint64_t frame_version_ = 0, status_version_ = 0;
  uint64_t step_ = 0;
  double sim_time_ = 0;
  mutable uint64_t cached_frame_version_ = 0;
  mutable std::shared_ptr<const std::string> cached_frame_;
  std::vector<std::string> owners_;  // append-only: an index stays valid for every client
  std::set<std::string> known_owners_;
  std::optional<json> replay_state_;
  std::map<std::string, int> interest_;
  int clients_ = 0;
};

}  // namespace lpz::viewer
