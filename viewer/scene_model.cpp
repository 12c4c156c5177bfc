// SPDX-License-Identifier: MIT
#include "scene_model.hpp"

#include <algorithm>
#include <stdexcept>

#include "frame_codec.hpp"
#include "lpz/channels.hpp"
#include "lpz/scene_json.hpp"
#include "lpz/text.hpp"

namespace lpz::viewer {

namespace {
constexpr std::size_t kEventsKept = 200;

const char* drive_state_name(DriveState state) {
  switch (state) {
    case DriveState::driven: return "driven";
    case DriveState::lost: return "lost";
    case DriveState::free: break;
  }
  return "free";
}

std::vector<double> main_body(const RobotPose& pose) {
  return {pose.position[0],    pose.position[1],    pose.position[2],   pose.orientation[0],
          pose.orientation[1], pose.orientation[2], pose.orientation[3]};
}
}  // namespace

json SceneModel::to_json(const RobotDescription& d) {
  return {{"robot_id", d.robot_id},       {"kind", d.kind},
          {"sim_id", d.sim_id},           {"world", d.world},
          {"sensor_names", d.sensor_names}, {"motor_names", d.motor_names},
          {"step_size", d.step_size},     {"control_interval", d.control_interval},
          {"lockstep", d.lockstep},       {"pose_interval", d.pose_interval}};
}

void SceneModel::announce(const std::string& key, const json& message) {
  auto& a = announcements_[key];
  a.version = announced_ = bump();
  a.text = message.dump();
}

void SceneModel::announce_robot(const std::string& robot_id) {
  const auto& d = robots_.at(robot_id);
  auto g = robot_geometry_.find(robot_id);
  announce("robot:" + robot_id, {{"type", "robot"},
                                 {"description", to_json(d)},
                                 {"geometry", g == robot_geometry_.end() ? json() : scene::to_json(g->second)}});
}

void SceneModel::announce_source(const std::string& source, const std::vector<std::string>& names,
                                 uint32_t interval) {
  auto& s = sources_[source];
  if (s.names == names && s.interval == interval && announcements_.count("source:" + source)) return;
  s.names = names;
  s.interval = interval;
  announce("source:" + source, {{"type", "source"}, {"source", source}, {"names", names}, {"interval", interval}});
}

void SceneModel::set_robot(const RobotDescription& d) {
  std::lock_guard lock(mutex_);
  robots_[d.robot_id] = d;
  announce_robot(d.robot_id);
  announce_source("sensors:" + d.robot_id, d.sensor_names, 1);
  announce_source("motors:" + d.robot_id, d.motor_names, 1);
  if (d.pose_interval > 0) announce_source("pose:" + d.robot_id, RobotPose::channel_names(), d.pose_interval);
}

void SceneModel::set_robot_geometry(const RobotGeometry& g) {
  std::lock_guard lock(mutex_);
  robot_geometry_[g.robot_id] = g;
  if (robots_.count(g.robot_id)) announce_robot(g.robot_id);
}

void SceneModel::set_world_geometry(const WorldGeometry& g) {
  std::lock_guard lock(mutex_);
  announce("world:" + g.sim_id + "/" + g.world, {{"type", "world"}, {"geometry", scene::to_json(g)}});
}

void SceneModel::set_agent(const InternalsDescription& d) {
  std::lock_guard lock(mutex_);
  announce_source("internals:" + d.agent_id, d.names, d.interval);
}

void SceneModel::set_source(const std::string& source, const std::vector<std::string>& names, uint32_t interval) {
  std::lock_guard lock(mutex_);
  announce_source(source, names, interval);
}

void SceneModel::advance_clock(uint64_t step, double sim_time) {
  // The newest frame sets the clock, also backwards: a sim that restarts counts from 0 again.
  step_ = step;
  sim_time_ = sim_time;
}

void SceneModel::store_sample(const std::string& source, uint64_t step, double sim_time,
                              const std::vector<double>& values) {
  auto& s = samples_[source];
  s.version = bump();
  s.step = step;
  s.sim_time = sim_time;
  s.values = values;
}

void SceneModel::note_owner(const std::string& owner) {
  if (!known_owners_.insert(owner).second) return;
  owners_.push_back(owner);
  announce("owners", {{"type", "owners"}, {"owners", owners_}});
}

void SceneModel::set_body_poses(const BodyPoses& poses) {
  std::lock_guard lock(mutex_);
  note_owner(poses.owner_id);
  body_poses_[poses.owner_id] = poses.poses;
  if (robots_.count(poses.owner_id)) advance_clock(poses.step, poses.sim_time);
  frame_changed();
}

void SceneModel::set_robot_pose(const RobotPose& pose) {
  std::lock_guard lock(mutex_);
  note_owner(pose.robot_id);
  main_poses_[pose.robot_id] = main_body(pose);
  store_sample("pose:" + pose.robot_id, pose.step, pose.sim_time, pose.values());
  advance_clock(pose.step, pose.sim_time);
  frame_changed();
}

void SceneModel::set_sensors(const SensorFrame& f) {
  std::lock_guard lock(mutex_);
  note_owner(f.robot_id);
  store_sample("sensors:" + f.robot_id, f.step, f.sim_time, f.values);
  advance_clock(f.step, f.sim_time);
  frame_changed();
}

void SceneModel::set_motors(const MotorFrame& f) {
  std::lock_guard lock(mutex_);
  store_sample("motors:" + f.robot_id, f.step, sim_time_, f.values);
}

void SceneModel::set_internals(const InternalsFrame& f) {
  std::lock_guard lock(mutex_);
  store_sample("internals:" + f.agent_id, f.step, f.sim_time, f.values);
}

void SceneModel::set_sample(const std::string& source, uint64_t step, double sim_time,
                            const std::vector<double>& values) {
  std::lock_guard lock(mutex_);
  store_sample(source, step, sim_time, values);
  const auto colon = source.find(':');
  const std::string kind = source.substr(0, colon), owner = source.substr(colon + 1);
  if (kind == "pose" && values.size() >= kPoseValuesPerBody) {
    note_owner(owner);
    main_poses_[owner].assign(values.begin(), values.begin() + kPoseValuesPerBody);
  } else if (kind == "bodies") {
    note_owner(owner);
    body_poses_[owner] = values;
  } else if (kind == "world_bodies") {  // recorded as "<sim>.<world>"; on the wire a world's name
    note_owner(owner.substr(owner.find('.') + 1));
    body_poses_[owner.substr(owner.find('.') + 1)] = values;
  } else if (kind == "sensors") {
    note_owner(owner);
  }
  if (kind == "pose" || kind == "bodies" || kind == "world_bodies" || kind == "sensors") frame_changed();
}

void SceneModel::set_clock(uint64_t step, double sim_time) {
  std::lock_guard lock(mutex_);
  advance_clock(step, sim_time);
  frame_changed();
}

void SceneModel::clear_samples() {
  std::lock_guard lock(mutex_);
  samples_.clear();
  body_poses_.clear();
  main_poses_.clear();
  frame_changed();
}

void SceneModel::clear_sample(const std::string& source) {
  std::lock_guard lock(mutex_);
  samples_.erase(source);
  const auto colon = source.find(':');
  const std::string kind = source.substr(0, colon), owner = source.substr(colon + 1);
  if (kind == "pose") main_poses_.erase(owner);
  if (kind == "bodies") body_poses_.erase(owner);
  if (kind == "world_bodies") body_poses_.erase(owner.substr(owner.find('.') + 1));
  frame_changed();
}

void SceneModel::set_replay_state(bool playing, double speed) {
  std::lock_guard lock(mutex_);
  replay_state_ = json{{"playing", playing}, {"speed", speed}};
  status_changed();
}

void SceneModel::set_drive(const DriveStatus& drive) {
  std::lock_guard lock(mutex_);
  drives_[drive.robot_id] = drive;
  status_changed();
}

void SceneModel::set_drives(const std::vector<DriveStatus>& drives) {
  std::lock_guard lock(mutex_);
  drives_.clear();
  for (const auto& d : drives) drives_[d.robot_id] = d;
  status_changed();
}

void SceneModel::set_node(const NodeStatus& node) {
  std::lock_guard lock(mutex_);
  auto& known = nodes_[node.node_id];
  // A node's progress (step, rate) changes often; a change of state, role or robot is news at once.
  const bool news = known.node_id.empty() || known.state != node.state || known.role != node.role ||
                    known.robot_id != node.robot_id;
  known = node;
  if (news) status_changed();
}

void SceneModel::set_parameters(const ParameterState& state) {
  std::lock_guard lock(mutex_);
  json parameters = json::array();
  for (const auto& p : state.parameters)
    parameters.push_back({{"name", p.name},
                          {"value", p.value},
                          {"min_value", p.min_value},
                          {"max_value", p.max_value},
                          {"help", p.help}});
  announce("params:" + state.owner_id, {{"type", "params"}, {"owner", state.owner_id}, {"parameters", parameters}});
}

void SceneModel::add_event(const Event& event) {
  std::lock_guard lock(mutex_);
  events_.emplace_back(bump(), event);
  if (events_.size() > kEventsKept) events_.pop_front();
}

std::vector<std::string> SceneModel::announcements_since(uint64_t& cursor) const {
  std::lock_guard lock(mutex_);
  if (announced_ <= cursor) return {};  // the usual case, each round for each client: nothing new
  std::vector<std::pair<uint64_t, const std::string*>> news;
  for (const auto& [key, a] : announcements_)
    if (a.version > cursor) news.emplace_back(a.version, &a.text);
  std::sort(news.begin(), news.end());  // in the order they happened: a robot before its geometry update
  std::vector<std::string> out;
  for (const auto& [version, text] : news) {
    out.push_back(*text);
    cursor = version;
  }
  return out;
}

// Per owner its body poses (or, while none came, its main body's) and, for a robot, its sensors (the IR rays' colours).
std::string SceneModel::encode_frame() const {
  static const std::vector<double> none;
  FrameEncoder frame(step_, sim_time_, static_cast<uint32_t>(owners_.size()));
  for (uint32_t i = 0; i < owners_.size(); ++i) {
    const std::string& owner = owners_[i];
    const std::vector<double>* poses = &none;
    if (auto b = body_poses_.find(owner); b != body_poses_.end()) poses = &b->second;
    else if (auto m = main_poses_.find(owner); m != main_poses_.end()) poses = &m->second;
    const std::vector<double>* sensors = &none;
    if (robots_.count(owner))
      if (auto s = samples_.find("sensors:" + owner); s != samples_.end()) sensors = &s->second.values;
    if (!poses->empty() || !sensors->empty()) frame.add(i, *poses, *sensors);
  }
  return std::move(frame).take();
}

std::shared_ptr<const std::string> SceneModel::frame_since(uint64_t& cursor) const {
  std::lock_guard lock(mutex_);
  if (frame_version_ <= cursor) return nullptr;
  cursor = frame_version_;
  // Many clients, one frame: made once per version.
  if (cached_frame_version_ != frame_version_) {
    cached_frame_ = std::make_shared<const std::string>(encode_frame());
    cached_frame_version_ = frame_version_;
  }
  return cached_frame_;
}

std::vector<std::string> SceneModel::frame_owners() const {
  std::lock_guard lock(mutex_);
  return owners_;
}

json SceneModel::status_json() const {
  json sims = json::array(), drive = json::array(), nodes = json::array();
  for (const auto& [id, n] : nodes_) {
    nodes.push_back({{"id", id}, {"role", to_string(n.role)}, {"state", to_string(n.state)}, {"robot", n.robot_id}});
    if (n.role != NodeRole::sim) continue;
    double step_size = 0;
    for (const auto& [rid, r] : robots_)
      if (r.sim_id == id) step_size = r.step_size;
    sims.push_back({{"id", id},
                    {"step", n.step},
                    {"sim_time", static_cast<double>(n.step) * step_size},
                    {"rate_hz", n.rate_hz},
                    {"realtime_factor", n.rate_hz * step_size},
                    {"state", to_string(n.state)}});
  }
  for (const auto& [robot, d] : drives_)
    drive.push_back({{"robot", robot}, {"agent", d.agent_id}, {"state", drive_state_name(d.state)}});
  json status = {{"type", "status"}, {"sims", sims}, {"drive", drive}, {"nodes", nodes}};
  if (replay_state_) {
    status["replay"] = *replay_state_;
    status["replay"]["step"] = step_;
  }
  return status;
}

std::optional<std::string> SceneModel::status_since(uint64_t& cursor, bool force) const {
  std::lock_guard lock(mutex_);
  if (!force && status_version_ <= cursor) return std::nullopt;
  cursor = status_version_;
  return status_json().dump();
}

std::vector<std::string> SceneModel::events_since(uint64_t& cursor) const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  if (events_.empty() || events_.back().first <= cursor) return out;
  for (const auto& [version, e] : events_) {
    if (version <= cursor) continue;
    out.push_back(
        json{{"type", "event"}, {"source", e.source_id}, {"step", e.step}, {"kind", e.kind}, {"text", e.text}}.dump());
    cursor = version;
  }
  return out;
}

Subscription SceneModel::subscribe(const std::string& id, const std::string& source,
                                   const std::string& pattern) const {
  std::lock_guard lock(mutex_);
  auto s = sources_.find(source);
  if (s == sources_.end()) {
    std::vector<std::string> known;
    for (const auto& [name, info] : sources_) known.push_back(name);
    throw std::invalid_argument("unknown source '" + source + "'; known sources: " + cli::join(known));
  }
  Subscription sub;
  sub.id = id;
  sub.source = source;
  try {
    sub.channels = cli::ChannelSelection(pattern).select(s->second.names);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  return sub;
}

std::optional<std::string> SceneModel::values_since(Subscription& sub) const {
  std::lock_guard lock(mutex_);
  auto s = samples_.find(sub.source);
  if (s == samples_.end() || s->second.version <= sub.seen) return std::nullopt;
  sub.seen = s->second.version;
  json values = json::array();
  for (std::size_t i : sub.channels)
    values.push_back(i < s->second.values.size() ? json(s->second.values[i]) : json());
  return json{{"type", "values"},          {"source", sub.source},  {"id", sub.id},
              {"step", s->second.step},    {"sim_time", s->second.sim_time},
              {"channels", sub.channels},  {"values", values}}
      .dump();
}

void SceneModel::add_interest(const std::string& source, int delta) {
  std::lock_guard lock(mutex_);
  if ((interest_[source] += delta) <= 0) interest_.erase(source);
}

std::set<std::string> SceneModel::wanted_sources() const {
  std::lock_guard lock(mutex_);
  std::set<std::string> out;
  for (const auto& [source, count] : interest_) out.insert(source);
  return out;
}

void SceneModel::set_client_count(int count) {
  std::lock_guard lock(mutex_);
  clients_ = count;
}

int SceneModel::client_count() const {
  std::lock_guard lock(mutex_);
  return clients_;
}

std::vector<std::string> SceneModel::robot_ids() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  for (const auto& [id, d] : robots_) out.push_back(id);
  return out;
}

bool SceneModel::has_source(const std::string& source) const {
  std::lock_guard lock(mutex_);
  return sources_.count(source) > 0;
}

bool SceneModel::has_rays(const std::string& robot_id) const {
  std::lock_guard lock(mutex_);
  auto g = robot_geometry_.find(robot_id);
  return g != robot_geometry_.end() && !g->second.rays.empty();
}

uint64_t SceneModel::step() const {
  std::lock_guard lock(mutex_);
  return step_;
}

}  // namespace lpz::viewer
