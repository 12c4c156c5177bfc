// SPDX-License-Identifier: MIT
#include "replay.hpp"

#include <algorithm>
#include <iterator>
#include <numeric>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "lpz/log/reader.hpp"
#include "lpz/log/store.hpp"

namespace lpz::viewer {

long RecordedStream::at(uint64_t step) const {
  auto it = std::upper_bound(steps.begin(), steps.end(), step);
  return static_cast<long>(it - steps.begin()) - 1;
}

namespace {

// Frames in step order, each step once (a recording holds them in arrival order).
void sort_by_step(RecordedStream& s) {
  std::vector<std::size_t> order(s.steps.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return s.steps[a] < s.steps[b]; });
  RecordedStream sorted;
  for (std::size_t i : order) {
    if (!sorted.steps.empty() && sorted.steps.back() == s.steps[i]) continue;
    sorted.steps.push_back(s.steps[i]);
    sorted.sim_times.push_back(s.sim_times[i]);
    sorted.values.push_back(std::move(s.values[i]));
  }
  s.steps = std::move(sorted.steps);
  s.sim_times = std::move(sorted.sim_times);
  s.values = std::move(sorted.values);
}

// What the stored configuration says of a robot (kind, sim, world); best effort.
// Robots are listed under sim.robots (one world) or sim.worlds[].robots.
void complete_from_config(const std::string& yaml_text, std::vector<RobotDescription>& robots) {
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    const YAML::Node sim = root["sim"];
    if (!sim) return;
    const std::string sim_id = sim["id"] ? sim["id"].as<std::string>() : "sim0";
    auto take = [&](const YAML::Node& list, const std::string& world) {
      if (!list || !list.IsSequence()) return;
      for (const auto& entry : list)
        for (auto& r : robots) {
          if (!entry["id"] || entry["id"].as<std::string>() != r.robot_id) continue;
          r.sim_id = sim_id;
          if (entry["kind"]) r.kind = entry["kind"].as<std::string>();
          if (!world.empty()) r.world = world;
        }
    };
    take(sim["robots"], "");
    if (sim["worlds"] && sim["worlds"].IsSequence())
      for (const auto& w : sim["worlds"]) take(w["robots"], w["name"] ? w["name"].as<std::string>() : "");
  } catch (const YAML::Exception&) {
    // The configuration is informative here; the streams are what the view needs.
  }
}

}  // namespace

Recording Recording::load(const std::string& path, int64_t run_id) {
  const auto reader = log::Reader::open(path);
  const auto runs = reader.runs();
  if (runs.empty()) throw std::runtime_error(path + ": the database holds no runs");
  const log::RunInfo run = run_id > 0 ? reader.run(run_id) : runs.back();

  Recording rec;
  rec.experiment_ = run.meta.name;
  bool any_step = false;
  std::map<std::string, RobotDescription> robots;
  for (const auto& source : reader.sources(run.id)) {
    RecordedStream s;
    s.source = source.label();
    for (const auto& c : source.channels) s.names.push_back(c.name);
    s.interval = std::max<uint32_t>(source.step_interval, 1);
    reader.for_each_frame(source, [&](const log::Frame& f) {
      s.steps.push_back(f.step);
      s.sim_times.push_back(f.sim_time);
      s.values.push_back(f.values);
    });
    sort_by_step(s);
    const bool poses = source.kind == "pose" || source.kind == log::kBodiesKind || source.kind == log::kWorldBodiesKind;
    if (poses && s.steps.size() >= 2) s.interval = static_cast<uint32_t>(s.steps[1] - s.steps[0]);
    if (!s.steps.empty()) {
      rec.first_step_ = any_step ? std::min(rec.first_step_, s.steps.front()) : s.steps.front();
      rec.last_step_ = any_step ? std::max(rec.last_step_, s.steps.back()) : s.steps.back();
      any_step = true;
    }
    if (source.kind == "sensors") {
      auto& r = robots[source.name];
      r.robot_id = source.name;
      r.sensor_names = s.names;
      for (std::size_t i = s.steps.size(); i-- > 0;)
        if (s.steps[i] > 0) {
          rec.step_size_ = s.sim_times[i] / static_cast<double>(s.steps[i]);
          break;
        }
    } else if (source.kind == "motors") {
      auto& r = robots[source.name];
      r.robot_id = source.name;
      r.motor_names = s.names;
    } else if (source.kind == "pose" || source.kind == log::kBodiesKind) {
      auto& r = robots[source.name];
      r.robot_id = source.name;
      if (r.pose_interval == 0 || source.kind == "pose") r.pose_interval = s.interval;
    }
    rec.streams_.push_back(std::move(s));
  }
  for (auto& [id, r] : robots) {
    r.step_size = rec.step_size_;
    rec.robots_.push_back(r);
  }
  complete_from_config(run.meta.config_yaml, rec.robots_);
  rec.robot_geometries_ = reader.robot_geometries(run.id);
  rec.world_geometries_ = reader.world_geometries(run.id);
  for (auto& r : rec.robots_)  // the geometry knows the robot's sim and world for sure
    for (const auto& g : rec.robot_geometries_)
      if (g.robot_id == r.robot_id) {
        r.sim_id = g.sim_id;
        r.world = g.world;
      }

  for (const auto& row : reader.parameters(run.id)) {
    const auto& p = row.parameter;
    rec.parameters_[row.owner].initial.push_back({p.name, p.value, p.min_value, p.max_value, p.help});
  }
  for (const auto& c : reader.parameter_changes(run.id))
    rec.parameters_[c.owner].changes.push_back({c.step, c.name, c.new_value});
  for (const auto& e : reader.events(run.id)) rec.events_.push_back({e.source, e.step, e.sim_time, e.kind, e.text});
  // The logger records each change of a robot's driver as an event of the robot: kDriverEvent (text: the
  // agent, "" when set free) or kDriverDiedEvent (the driver died; text: that agent).
  for (const auto& e : rec.events_) {
    const bool died = e.kind == log::kDriverDiedEvent;
    if (e.kind != log::kDriverEvent && !died) continue;
    DriveStatus d;
    d.robot_id = e.source_id;
    d.agent_id = died ? "" : e.text;
    d.state = died ? DriveState::lost : e.text.empty() ? DriveState::free : DriveState::driven;
    d.step = e.step;
    for (const auto& r : rec.robots_)
      if (r.robot_id == d.robot_id) d.sim_id = r.sim_id;
    rec.drives_[d.robot_id].push_back(std::move(d));
  }
  for (auto& [robot, changes] : rec.drives_)
    std::stable_sort(changes.begin(), changes.end(), [](const auto& a, const auto& b) { return a.step < b.step; });

  const bool has_poses = std::any_of(rec.streams_.begin(), rec.streams_.end(), [](const auto& s) {
    return (s.source.rfind("pose:", 0) == 0 || s.source.rfind("bodies:", 0) == 0) && !s.steps.empty();
  });
  if (!any_step) rec.warnings_.push_back(path + ": the recording holds no frames: nothing to replay");
  else if (!has_poses)
    rec.warnings_.push_back(path +
                            ": the recording holds no poses (recorded with sim.pose_interval 0, or without a "
                            "sim): the robots cannot be drawn where they were; plots and values replay");
  return rec;
}

std::vector<ParameterState> Recording::parameters_at(uint64_t step) const {
  std::vector<ParameterState> out;
  for (const auto& [owner, history] : parameters_) {
    ParameterState state;
    state.owner_id = owner;
    state.step = step;
    state.parameters = history.initial;
    for (const auto& change : history.changes) {
      if (change.step > step) continue;
      for (auto& p : state.parameters)
        if (p.name == change.name) p.value = change.value;
    }
    out.push_back(std::move(state));
  }
  return out;
}

std::vector<DriveStatus> Recording::drives_at(uint64_t step) const {
  std::vector<DriveStatus> out;
  for (const auto& [robot, changes] : drives_) {
    const auto after = std::upper_bound(changes.begin(), changes.end(), step,
                                        [](uint64_t k, const DriveStatus& d) { return k < d.step; });
    if (after != changes.begin()) out.push_back(*std::prev(after));
  }
  return out;
}

void Recording::describe(SceneModel& model) const {
  for (const auto& r : robots_) model.set_robot(r);
  for (const auto& g : robot_geometries_) model.set_robot_geometry(g);
  for (const auto& g : world_geometries_) model.set_world_geometry(g);
  for (const auto& s : streams_) model.set_source(s.source, s.names, s.interval);
}

Player::Player(const Recording& recording, SceneModel& model)
    : recording_(recording), model_(model), step_(recording.first_step()) {
  shown_.assign(recording_.streams().size(), -1);
  show(step_);
  model_.set_replay_state(playing_, speed_);
}

void Player::play(Clock::time_point now) {
  if (step_ >= recording_.last_step()) show(recording_.first_step());  // play again from the start
  playing_ = true;
  anchor_step_ = step_;
  anchor_time_ = now;
  model_.set_replay_state(playing_, speed_);
}

void Player::pause() {
  playing_ = false;
  model_.set_replay_state(playing_, speed_);
}

void Player::set_speed(double speed, Clock::time_point now) {
  if (!(speed > 0 && speed <= 1000))
    throw std::invalid_argument("speed must be > 0 and <= 1000 (got " + std::to_string(speed) + ")");
  speed_ = speed;
  anchor_step_ = step_;
  anchor_time_ = now;
  model_.set_replay_state(playing_, speed_);
}

void Player::seek(uint64_t step, Clock::time_point now) {
  if (step < recording_.first_step() || step > recording_.last_step())
    throw std::invalid_argument("step " + std::to_string(step) + " is outside the recording (steps " +
                                std::to_string(recording_.first_step()) + ".." +
                                std::to_string(recording_.last_step()) + ")");
  show(step);
  anchor_step_ = step;
  anchor_time_ = now;
}

void Player::tick(Clock::time_point now) {
  if (!playing_) return;
  const double seconds = std::chrono::duration<double>(now - anchor_time_).count() * speed_;
  const double steps = recording_.step_size() > 0 ? seconds / recording_.step_size() : 0;
  uint64_t target = anchor_step_ + static_cast<uint64_t>(steps);
  if (target >= recording_.last_step()) {
    target = recording_.last_step();
    playing_ = false;
    model_.set_replay_state(playing_, speed_);
  }
  if (target != step_) show(target);
}

void Player::show(uint64_t step) {
  const bool backwards = shown_once_ && step < step_;
  const auto& streams = recording_.streams();
  for (std::size_t i = 0; i < streams.size(); ++i) {
    const auto& s = streams[i];
    const long index = s.at(step);
    if (index == shown_[i]) continue;
    if (index < 0) model_.clear_sample(s.source);  // sought back to before the stream's first frame
    else model_.set_sample(s.source, s.steps[index], s.sim_times[index], s.values[index]);
    shown_[i] = index;
  }
  // Events that happened since the last step shown (playing forwards).
  if (shown_once_ && !backwards)
    for (const auto& e : recording_.events())
      if (e.step > step_ && e.step <= step) model_.add_event(e);
  auto parameters = recording_.parameters_at(step);
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const bool same = i < shown_parameters_.size() && shown_parameters_[i].parameters.size() == parameters[i].parameters.size() &&
                      std::equal(parameters[i].parameters.begin(), parameters[i].parameters.end(),
                                 shown_parameters_[i].parameters.begin(),
                                 [](const Parameter& a, const Parameter& b) { return a.value == b.value; });
    if (!same) model_.set_parameters(parameters[i]);
  }
  shown_parameters_ = std::move(parameters);
  auto drives = recording_.drives_at(step);
  const bool same_drives = std::equal(drives.begin(), drives.end(), shown_drives_.begin(), shown_drives_.end(),
                                      [](const DriveStatus& a, const DriveStatus& b) {
                                        return a.robot_id == b.robot_id && a.agent_id == b.agent_id && a.state == b.state;
                                      });
  if (!same_drives || !shown_once_) model_.set_drives(drives);
  shown_drives_ = std::move(drives);
  model_.set_clock(step, static_cast<double>(step) * recording_.step_size());
  step_ = step;
  shown_once_ = true;
}

}  // namespace lpz::viewer
