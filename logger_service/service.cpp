// SPDX-License-Identifier: MIT
#include "service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <sstream>
#include <thread>

namespace lpz::logger {

using namespace std::chrono_literals;

// An agent's motors or internals that stopped coming for this long (an agent frozen, or gone before its server
// noticed) hold a robot's recording progress back no more.
constexpr auto kAgentSilence = 1s;
constexpr auto kTakePeriod = 1ms;  // see record_until_stopped


// One recorded stream of frames (a robot's sensors or motors, an agent's internals).
struct LoggerService::Stream {
  std::string kind, name, robot;
  std::string topic, sim;  // its reader's topic; the server (a world's bodies, which belong to no robot)
  bool opened = false;     // its reader made (once the robot's server keeps its frames for us: Hold)
  int64_t source = 0;
  uint32_t interval = 1;
  dds::Reader<SensorFrame> sensors;
  dds::Reader<MotorFrame> motors;
  dds::Reader<InternalsFrame> internals;
  dds::Reader<RobotPose> pose;
  std::vector<RobotPose> pose_buf;
  dds::Reader<BodyPoses> bodies;  // kind bodies (a robot's) or world_bodies (a world's obstacles)
  std::vector<BodyPoses> bodies_buf;
  std::vector<SensorFrame> sensor_buf;
  std::vector<MotorFrame> motor_buf;
  std::vector<InternalsFrame> internals_buf;
  double control_period = 0.01;  // [s] step_size x control_interval of the robot
  const Stream* sensor_stream = nullptr;  // motors: the same robot's sensors (their times)
  // Motor frames carry no time: they get the time of the sensor frame of the
  // same step (recent ones kept here), so a run recorded twice is identical.
  std::map<uint64_t, double> sensor_times;
  std::optional<uint64_t> last_step;  // newest step taken (sensors and motors) of the newest incarnation, for RecordProgress
  std::vector<uint64_t> incarnations;  // of its server, in the order first seen
  Clock::time_point last_taken{};     // when a frame was last taken
  Clock::time_point opened_at{};      // when its reader was made
  Clock::time_point incarnation_at{};  // when the first frame of the newest incarnation was taken
};

// How far a robot's recording has come: to the servers, which wait when we lag.
struct LoggerService::Progress {
  uint64_t published = 0;
  bool any = false;
  Clock::time_point at{};
  uint64_t incarnation = 0;  // of the server, in which `published` counts
};

LoggerService::LoggerService(dds::Participant& participant, log::Store& store, int64_t run, LoggerConfig config)
    : participant_(participant),
      store_(store),
      run_(run),
      config_(std::move(config)),
      signal_(std::make_shared<dds::Signal>()),
      robots_(participant.create_reader<RobotDescription>(topic::kRobots, qos::description(), signal_)),
      agents_(participant.create_reader<InternalsDescription>(topic::kAgents, qos::description(), signal_)),
      nodes_(participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), signal_)),
      events_(participant.create_reader<Event>(topic::kEvents, qos::events(), signal_)),
      changes_(participant.create_reader<ParameterChange>(topic::kParameterChanges, qos::events(), signal_)),
      parameters_(participant.create_reader<ParameterState>(topic::kParameters, qos::description(), signal_)),
      // Every drive change, not only the newest: a detach and an attach taken in one wake-up are two spans.
      drive_(participant.create_reader<DriveStatus>(topic::kDrive, qos::description().keep_last(64), signal_)),
      robot_scenes_(participant.create_reader<RobotGeometry>(topic::kRobotGeometry, qos::description(), signal_)),
      world_scenes_(participant.create_reader<WorldGeometry>(topic::kWorldGeometry, qos::description(), signal_)),
      progress_writer_(participant.create_writer<RecordProgress>(topic::kRecordProgress, qos::status())),
      status_(participant, config_.id, NodeRole::logger, NodeState::running) {}

LoggerService::~LoggerService() = default;

void LoggerService::add_stream(std::unique_ptr<Stream> s) {
  ++unopened_;
  streams_named_[s->name].push_back(s.get());
  streams_.push_back(std::move(s));
}

// An event's time where the frames carry none (DriveStatus, hold marks): step x the robot's control period.
double LoggerService::control_period_of(const std::string& robot) const {
  for (const Stream* s : streams_named(robot))
    if (s->kind == "sensors") return s->control_period;
  return 0.01;
}

const std::vector<LoggerService::Stream*>& LoggerService::streams_named(const std::string& name) const {
  static const std::vector<Stream*> none;
  const auto it = streams_named_.find(name);
  return it == streams_named_.end() ? none : it->second;
}

// Returns whether anything came that readiness depends on.
bool LoggerService::discover() {
  bool news = false;
  for (const auto& d : drive_.take()) {
    news = true;
    driver_[d.robot_id] = d.agent_id;
    // The status's history tells the changes we were cut off from too (keep last 1 gives only the newest).
    auto& spans = drive_spans_[{d.robot_id, d.incarnation}];
    if (spans.empty()) {
      // A server's start we did not know (we joined, or it restarted): tell it to wait for us from here,
      // before its writers' history reaches us, so that nothing falls out of that history meanwhile.
      progress_writer_.write(RecordProgress{config_.id, d.robot_id, 0, d.incarnation, incarnation_, true});
      progress_.erase(d.robot_id);
      Hold& hold = holds_[d.robot_id];
      hold.incarnation = d.incarnation;
      if (!hold.cleared) hold.joining_since = Clock::now();  // the server's confirmation is due from now
    }
    std::vector<log::DriveSpan> added;
    spans = log::merge_drive_spans(spans, log::spans_of_status(d), &added);
    const double period = control_period_of(d.robot_id);
    for (const auto& a : added) {
      // Also in the database, for `lpz_log check` (DriveStatus carries no sim time: step x period).
      std::string previous_driver;
      for (std::size_t i = 1; i < spans.size(); ++i)
        if (spans[i].from == a.from && spans[i].driver_died == a.driver_died && spans[i].driver == a.driver)
          previous_driver = spans[i - 1].driver;
      store_.add_event(run_, d.robot_id, a.from, static_cast<double>(a.from) * period,
                       a.driver_died ? log::kDriverDiedEvent : log::kDriverEvent,
                       a.driver_died ? previous_driver : a.driver, d.incarnation);
    }
  }
  for (const auto& d : robots_.take()) {
    news = true;
    robot_sim_[d.robot_id] = d.sim_id;
    pose_interval_[d.robot_id] = d.pose_interval;
    lockstep_[d.robot_id] = d.lockstep;
    sims_[d.sim_id] = true;
    bool known = false;
    for (const Stream* s : streams_named(d.robot_id)) known = known || s->kind == "sensors";
    if (known) continue;
    auto sensors = std::make_unique<Stream>();
    sensors->kind = "sensors";
    sensors->name = sensors->robot = d.robot_id;
    sensors->source = store_.add_source(run_, "sensors", d.robot_id, d.sensor_names, {1, d.robot_id});
    sensors->topic = topic::sensors(d.robot_id);
    sensors->control_period = d.step_size * d.control_interval;
    auto motors = std::make_unique<Stream>();
    motors->kind = "motors";
    motors->name = motors->robot = d.robot_id;
    motors->source = store_.add_source(run_, "motors", d.robot_id, d.motor_names, {1, d.robot_id});
    motors->topic = topic::motors(d.robot_id);
    motors->sensor_stream = sensors.get();
    // Poses come only from robots with a body: the source is added with the first pose.
    auto pose = std::make_unique<Stream>();
    pose->kind = "pose";
    pose->name = pose->robot = d.robot_id;
    pose->source = -1;
    pose->topic = topic::pose(d.robot_id);
    add_stream(std::move(pose));
    spdlog::info("recording robot {} ({}, {} sensors, {} motors) of {}", d.robot_id, d.kind, d.sensor_names.size(),
                 d.motor_names.size(), d.sim_id);
    add_stream(std::move(sensors));
    add_stream(std::move(motors));
  }
  for (const auto& d : agents_.take()) {
    news = true;
    bool known = false;
    for (const Stream* s : streams_named(d.agent_id)) known = known || s->kind == "internals";
    if (known) continue;
    auto s = std::make_unique<Stream>();
    s->kind = "internals";
    s->name = d.agent_id;
    s->robot = d.robot_id;
    s->interval = d.interval;
    s->source = store_.add_source(run_, "internals", d.agent_id, d.names, {d.interval, d.robot_id});
    s->topic = topic::internals(d.agent_id);
    spdlog::info("recording {} internals of agent {} ({} on {})", d.names.size(), d.agent_id, d.controller,
                 d.robot_id);
    add_stream(std::move(s));
  }
  for (const auto& n : nodes_.take())
    if (n.role == NodeRole::sim || n.role == NodeRole::bridge) {  // both serve robots
      const auto before = sim_state_.find(n.node_id);
      news = news || before == sim_state_.end() || before->second != n.state;
      note_sim(n);
      note_joinings(n);
    }
  return discover_scene() || news;
}

// The geometry goes to the `scene` table; the bodies that move get a pose source each, named after
// their parts, whose step index lets a replay seek.
bool LoggerService::discover_scene() {
  bool news = false;
  for (auto& g : robot_scenes_.take()) {
    news = true;
    store_.add_robot_geometry(run_, g);
    if (!robot_geometry_.count(g.robot_id) && g.body_count > 0)
      add_bodies_stream(log::kBodiesKind, g.robot_id, g.robot_id, g.sim_id, topic::bodies(g.robot_id), g.shapes,
                        g.body_count);
    g.shapes.clear();
    g.rays.clear();
    robot_geometry_[g.robot_id] = std::move(g);
  }
  for (const auto& g : world_scenes_.take()) {
    news = true;
    store_.add_world_geometry(run_, g);
    const std::string name = log::world_bodies_name(g.sim_id, g.world);
    if (!world_bodies_.count(name) && g.body_count > 0)
      add_bodies_stream(log::kWorldBodiesKind, name, "", g.sim_id, topic::world_bodies(g.sim_id, g.world), g.shapes,
                        g.body_count);
    world_bodies_[name] = g.body_count;
  }
  return news;
}

void LoggerService::add_bodies_stream(const std::string& kind, const std::string& name, const std::string& robot,
                                      const std::string& sim, const std::string& topic_name,
                                      const std::vector<BodyShape>& shapes, uint32_t body_count) {
  auto s = std::make_unique<Stream>();
  s->kind = kind;
  s->name = name;
  s->robot = robot;
  // Every pose_interval-th step: the robot's, if its description came first; else learnt from the frames.
  const auto interval = pose_interval_.find(robot);
  log::SourceOptions options{interval != pose_interval_.end() ? interval->second : 0, robot};
  options.index_steps = true;
  s->source = store_.add_source(run_, kind, name, log::body_pose_channels(log::body_part_names(shapes, body_count)),
                                options);
  s->topic = topic_name;
  s->sim = sim;
  spdlog::info("recording the poses of {} bodies of {}", body_count, name);
  add_stream(std::move(s));
}

// With poses on, a robot's scene is ready once its and its world's geometry are known and the readers of
// their bodies (if they have any) have matched: the poses of step 0 are then ours as the pose's are.
bool LoggerService::scene_ready(const std::string& robot) {
  if (pose_interval_[robot] == 0) return true;
  const auto g = robot_geometry_.find(robot);
  if (g == robot_geometry_.end()) return false;
  const std::string world = log::world_bodies_name(g->second.sim_id, g->second.world);
  if (!world_bodies_.count(world)) return false;
  for (const auto& name : {robot, world})
    for (const Stream* s : streams_named(name))
      if ((s->kind == log::kBodiesKind || s->kind == log::kWorldBodiesKind) &&
          (!s->bodies || s->bodies.matched_writers() == 0))
        return false;
  return true;
}

void LoggerService::note_sim(const NodeStatus& s) {
  sims_[s.node_id] = true;
  sim_state_[s.node_id] = s.state;
  if (s.state == NodeState::stopped && !stopped_sims_.count(s.node_id)) {
    stopped_sims_[s.node_id] = s.step;
    spdlog::info("simulation {} stopped after {} steps", s.node_id, s.step);
  }
}

// A server's NodeStatus lists the joinings it has taken (and waits for): ours are confirmed.
void LoggerService::note_joinings(const NodeStatus& n) {
  auto& robots = confirmed_[n.node_id];
  robots.clear();
  for (std::size_t i = 0; i < n.joined_robots.size() && i < n.joined_loggers.size(); ++i)
    if (n.joined_loggers[i] == incarnation_) robots.push_back(n.joined_robots[i]);
  for (const auto& robot : robots) {
    Hold& h = holds_[robot];
    if (!h.cleared || !h.unconfirmed) continue;
    h.unconfirmed = false;  // confirmed after all: kept for us from about its current step
    mark_hold(robot, h.incarnation, n.step, true, n.node_id + " confirmed the joining late");
  }
}

// A late joiner's reader receives the writers' history at once, so the server must already wait for us
// then, or the oldest frames fall out of the history before they are sent. So a robot's readers are made
// at once if its server does not wait for loggers (free-running) or has not started (it waits for us from
// step 0 once we say we are ready); else once the server confirmed our joining (RecordProgress `joining`,
// sent when its DriveStatus told us of its start), or after join_timeout without (a server gone, stopped
// or busy): then what we lack of a running one is named as not held. (A stopped server's state may be
// that of a start before the one now running: it is not taken as a reason to make the readers at once.)
void LoggerService::clear_robots() {
  const auto now = Clock::now();
  for (const auto& [robot, sim] : robot_sim_) {
    Hold& h = holds_[robot];
    if (h.cleared) continue;
    if (!h.joining_since) h.joining_since = now;  // since we know the robot
    const auto state = sim_state_.find(sim);
    const bool known = state != sim_state_.end();
    const bool runs = known && (state->second == NodeState::running || state->second == NodeState::paused);
    const auto& confirmed = confirmed_[sim];
    if (!lockstep_[robot] || (known && state->second == NodeState::starting) ||
        std::find(confirmed.begin(), confirmed.end(), robot) != confirmed.end()) {
      h.cleared = true;
    } else if (now - *h.joining_since > config_.join_timeout) {
      h.cleared = h.unconfirmed = true;
      spdlog::warn("{} has not confirmed our joining for robot {} in {} ms; recording it anyway (frames that fall "
                   "out of its writers' history meanwhile are named as not held)",
                   sim, robot, config_.join_timeout.count());
      if (runs && h.incarnation != 0) mark_hold(robot, h.incarnation, 0, false, sim + " did not confirm the joining");
    }
  }
}

bool LoggerService::cleared(const Stream& s) const {
  // An agent's internals go with the robot it drives; one not driving yet has nothing held back.
  if (s.kind == "internals" && s.robot.empty()) return true;
  if (!s.robot.empty()) {
    const auto h = holds_.find(s.robot);
    return h != holds_.end() && h->second.cleared;
  }
  for (const auto& [robot, sim] : robot_sim_) {  // a world's bodies: with any robot of its server
    const auto h = holds_.find(robot);
    if (sim == s.sim && h != holds_.end() && h->second.cleared) return true;
  }
  return false;
}

void LoggerService::open_streams() {
  if (unopened_ == 0) return;
  for (auto& s : streams_)
    if (!s->opened && cleared(*s)) open_reader(*s);
}

void LoggerService::open_reader(Stream& s) {
  if (s.kind == "sensors") s.sensors = participant_.create_reader<SensorFrame>(s.topic, qos::frame_reader(), signal_);
  if (s.kind == "motors") s.motors = participant_.create_reader<MotorFrame>(s.topic, qos::frame_reader(), signal_);
  if (s.kind == "pose") s.pose = participant_.create_reader<RobotPose>(s.topic, qos::frame_reader(), signal_);
  if (s.kind == "internals")
    s.internals = participant_.create_reader<InternalsFrame>(s.topic, qos::frame_reader(), signal_);
  if (s.kind == log::kBodiesKind || s.kind == log::kWorldBodiesKind)
    s.bodies = participant_.create_reader<BodyPoses>(s.topic, qos::frame_reader(), signal_);
  s.opened = true;
  s.opened_at = Clock::now();
  --unopened_;
}

// A server that gave us up (`logger_lost` about us: silent for its logger_timeout) no longer keeps our
// frames from the event's step on, until it waits for us again (`logger_waited_for`). Such an event of a
// start of the server we do not record from yet is of an earlier start of ours (events are kept for late
// joiners): not ours.
void LoggerService::note_hold(const Event& e) {
  const bool lost = e.kind == "logger_lost", again = e.kind == "logger_waited_for";
  if ((!lost && !again) || e.about != config_.id) return;
  std::size_t robots = 0;
  for (const auto& [robot, sim] : robot_sim_) {
    if (sim != e.source_id) continue;
    const auto seen = robot_incarnations_.find(robot);
    const Hold& h = holds_[robot];
    const bool ours = (seen != robot_incarnations_.end() &&
                       std::find(seen->second.begin(), seen->second.end(), e.incarnation) != seen->second.end()) ||
                      (h.cleared && h.incarnation == e.incarnation);
    if (!ours) continue;
    mark_hold(robot, e.incarnation, e.step, again, e.text);
    ++robots;
  }
  if (lost && robots > 0)
    spdlog::warn("{} does not keep the frames of its {} robots for us from step {} on: {}", e.source_id, robots, e.step,
                 e.text);
}

void LoggerService::mark_hold(const std::string& robot, uint64_t incarnation, uint64_t step, bool held,
                              const std::string& why) {
  hold_marks_[{robot, incarnation}].push_back(log::HoldMark{step, held});
  store_.add_event(run_, robot, step, static_cast<double>(step) * control_period_of(robot),
                   held ? log::kHeldAgainEvent : log::kNotHeldEvent, why, incarnation);
}

// A robot is ready when its server has told who drives it (DriveStatus) and
// every reader of its streams has matched its writer: sensors, motors, the
// pose if it has one, and the internals of its driver. The driver goes with
// it: a server that waits for another driver does not count us ready.
bool LoggerService::announce_readiness() {
  std::vector<std::string> ready, drivers;
  for (const auto& [robot, sim] : robot_sim_) {
    bool ok = true, have_internals = false;
    const auto driver = driver_.find(robot);
    if (driver == driver_.end()) continue;  // not knowing the driver, we would not know to wait for its motors
    if (!holds_[robot].cleared) continue;   // its readers are not made yet
    const bool driven = !driver->second.empty();
    for (const Stream* s : streams_named(robot)) {
      if (s->kind == "sensors") ok = ok && s->sensors && s->sensors.matched_writers() > 0;
      if (s->kind == "motors" && driven) ok = ok && s->motors && s->motors.matched_writers() > 0;
      if (s->kind == "pose" && pose_interval_[robot] > 0) ok = ok && s->pose && s->pose.matched_writers() > 0;
    }
    if (driven)
      for (const Stream* s : streams_named(driver->second))
        if (s->kind == "internals") {
          have_internals = true;
          ok = ok && s->internals && s->internals.matched_writers() > 0;
        }
    if (ok && (!driven || have_internals) && scene_ready(robot)) {
      ready.push_back(robot);
      drivers.push_back(driver->second);
      const auto state = sim_state_.find(sim);
      const bool before_start = lockstep_[robot] && state != sim_state_.end() && state->second == NodeState::starting;
      // Ready before the start: due from step 0; the motors too once ready with the driver (a server
      // waits for a logger ready with its driver, so that may come second). Kept for the incarnation
      // whose first frame comes next (took()).
      if (before_start) {
        auto& pending = pending_from_start_[robot];
        pending.sensors = true;
        pending.motors = pending.motors || driven;
      }
    }
  }
  status_.set_ready_for(ready, drivers);
  return ready.size() == robot_sim_.size();
}

bool LoggerService::sims_stopped() const { return !sims_.empty() && stopped_sims_.size() >= sims_.size(); }

void LoggerService::local_nodes_ended() {
  local_nodes_ended_ = true;
  signal_->notify();
}

bool LoggerService::only_local_writers() const {
  if (!local_nodes_ended_) return false;
  for (const auto& [sim, seen] : sims_)
    if (!config_.local_nodes.count(sim)) return false;
  for (const auto& s : streams_)
    if (s->kind == "internals" && !config_.local_nodes.count(s->name)) return false;
  return true;
}

// Every frame taken: its incarnation (a restarted server's steps begin again) and the progress in it.
void LoggerService::took(Stream& s, uint64_t step, uint64_t incarnation) {
  if (std::find(s.incarnations.begin(), s.incarnations.end(), incarnation) == s.incarnations.end()) {
    s.incarnations.push_back(incarnation);
    s.incarnation_at = Clock::now();
    s.last_step.reset();
    s.sensor_times.clear();  // a restarted server's steps begin again
  }
  if (incarnation == s.incarnations.back()) s.last_step = std::max(s.last_step.value_or(0), step);
  if (s.robot.empty()) return;
  auto& seen = robot_incarnations_[s.robot];
  if (std::find(seen.begin(), seen.end(), incarnation) != seen.end()) return;
  seen.push_back(incarnation);
  // The first frame of a server's start we were ready for before it started: its streams are ours from step 0.
  const auto pending = pending_from_start_.find(s.robot);
  if (pending == pending_from_start_.end()) return;
  from_start_[{s.robot, incarnation}] = pending->second;
  // For `lpz_log check`: these streams are due from step 0 (and up to the server's run_end).
  store_.add_event(run_, s.robot, 0, 0.0, log::kFromStepZeroEvent,
                   log::from_step_zero_text(robot_sim_[s.robot], pending->second.sensors, pending->second.motors),
                   incarnation);
  pending_from_start_.erase(pending);
}

LoggerService::FromStart LoggerService::from_start_of(const std::string& robot, uint64_t incarnation) const {
  const auto known = from_start_.find({robot, incarnation});
  if (known != from_start_.end()) return known->second;
  // Nothing of the robot came at all: what we knew before its start.
  const auto pending = pending_from_start_.find(robot);
  return pending != pending_from_start_.end() && !robot_incarnations_.count(robot) ? pending->second : FromStart{};
}

uint64_t LoggerService::server_steps_of(const std::string& sim, uint64_t incarnation) const {
  const auto end = server_end_.find({sim, incarnation});
  if (end != server_end_.end()) return end->second;
  const auto stopped = stopped_sims_.find(sim);  // a server that names no incarnation in its run_end
  const bool tells = std::any_of(server_end_.begin(), server_end_.end(), [&](const auto& e) { return e.first.first == sim; });
  return stopped != stopped_sims_.end() && !tells ? stopped->second : 0;
}

std::size_t LoggerService::record() {
  std::size_t n = 0;
  for (auto& s : streams_) {
    if (s->sensors) {
      s->sensor_buf.clear();
      s->sensors.take(s->sensor_buf);
      for (const auto& f : s->sensor_buf) {
        store_.append(s->source, f.step, f.sim_time, f.values, f.incarnation);
        s->sensor_times[f.step] = f.sim_time;
        took(*s, f.step, f.incarnation);
      }
      if (!s->sensor_buf.empty()) s->last_taken = Clock::now();
      while (s->sensor_times.size() > 4096) s->sensor_times.erase(s->sensor_times.begin());
      n += s->sensor_buf.size();
    } else if (s->motors) {
      s->motor_buf.clear();
      s->motors.take(s->motor_buf);
      const Stream* sensors = s->sensor_stream;
      for (const auto& f : s->motor_buf) {
        // The time of the sensor frame this answers; without it (not seen yet), step x period.
        auto t = sensors ? sensors->sensor_times.find(f.step) : decltype(sensors->sensor_times.end()){};
        const double time = sensors && t != sensors->sensor_times.end()
                                ? t->second
                                : static_cast<double>(f.step) * (sensors ? sensors->control_period : 0.01);
        store_.append(s->source, f.step, time, f.values, f.incarnation);
        took(*s, f.step, f.incarnation);
      }
      if (!s->motor_buf.empty()) s->last_taken = Clock::now();
      n += s->motor_buf.size();
    } else if (s->pose) {
      s->pose_buf.clear();
      s->pose.take(s->pose_buf);
      if (!s->pose_buf.empty() && s->source < 0)
        s->source = store_.add_source(run_, "pose", s->name, RobotPose::channel_names(), {pose_interval_[s->robot], s->robot});
      for (const auto& f : s->pose_buf) {
        store_.append(s->source, f.step, f.sim_time, f.values(), f.incarnation);
        took(*s, f.step, f.incarnation);
      }
      if (!s->pose_buf.empty()) s->last_taken = Clock::now();
      n += s->pose_buf.size();
    } else if (s->bodies) {
      s->bodies_buf.clear();
      s->bodies.take(s->bodies_buf);
      for (const auto& f : s->bodies_buf) {
        store_.append(s->source, f.step, f.sim_time, f.poses, f.incarnation);
        took(*s, f.step, f.incarnation);
      }
      if (!s->bodies_buf.empty()) s->last_taken = Clock::now();
      n += s->bodies_buf.size();
    } else if (s->internals) {
      s->internals_buf.clear();
      s->internals.take(s->internals_buf);
      for (const auto& f : s->internals_buf) {
        store_.append(s->source, f.step, f.sim_time, f.values, f.incarnation);
        took(*s, f.step, f.incarnation);
      }
      if (!s->internals_buf.empty()) s->last_taken = Clock::now();
      n += s->internals_buf.size();
    }
  }
  for (const auto& e : events_.take()) {
    store_.add_event(run_, e.source_id, e.step, e.sim_time, e.kind, e.text, e.incarnation);
    note_hold(e);
    if (e.kind == log::kRunEndEvent) {
      server_end_[{e.source_id, e.incarnation}] = e.step;
      // A server's run_end says it stopped as its final status does: either may come first, and across a
      // lossy link one of them may come alone.
      if (sims_.count(e.source_id) && !stopped_sims_.count(e.source_id)) {
        stopped_sims_[e.source_id] = e.step;
        spdlog::info("simulation {} ended its run after {} steps", e.source_id, e.step);
      }
    }
  }
  for (const auto& c : changes_.take())
    store_.add_parameter_change(run_, c.owner_id, c.step, c.sim_time, c.name, c.old_value, c.new_value,
                                c.changed_by);
  for (const auto& p : parameters_.take()) {
    std::vector<log::Store::Parameter> params;
    for (const auto& q : p.parameters) params.push_back({q.name, q.value, q.min_value, q.max_value, q.help});
    store_.add_parameters(run_, p.owner_id, p.step, params);
  }
  return n;
}

// Per robot: the step up to which every frame of it we record is taken: its sensors, its pose and body
// poses and its world's (every pose_interval-th step), and while an agent drives it the driver's motors
// and internals (every interval-th step); nothing before the first sensor frame. A stream at an interval
// is taken up to the step before its next frame is due. The servers wait for this, so a frame of any
// stream that needs repair (a packet lost) still is in its writer's history when repaired. Motors of a
// robot set free, and an agent's motors or internals that stopped coming for 1 s (an agent frozen or gone
// before its server noticed), hold nothing back. Published every 32 steps or 20 ms.
void LoggerService::publish_progress() {
  const auto now = Clock::now();
  if (paced_count_ != streams_.size() + robot_geometry_.size()) index_paced_streams();
  for (const auto& [robot, sim] : robot_sim_) {
    const Stream* sensors = nullptr;
    for (const Stream* s : streams_named(robot))
      if (s->kind == "sensors") sensors = s;
    if (!sensors || !sensors->last_step) continue;
    // In the newest incarnation of the robot's server (the steps count in it).
    const uint64_t incarnation = sensors->incarnations.back();
    uint64_t step = *sensors->last_step;
    const auto driver = driver_.find(robot);
    const bool driven = driver != driver_.end() && !driver->second.empty();
    const uint32_t pose_interval = std::max<uint32_t>(pose_interval_[robot], 1);
    // Ours from step 0 (ready before the lockstep start): nothing is taken of a sim's stream before its
    // step 0 came (the server resends it while it waits).
    const bool from_zero = from_start_of(robot, incarnation).sensors;
    bool incomplete = false;
    auto hold = [&](const Stream& s) {
      const bool poses = s.kind == "pose" || s.kind == log::kBodiesKind || s.kind == log::kWorldBodiesKind;
      const bool agents = s.kind == "motors" || s.kind == "internals";  // the sim's own streams come with the sensors
      // Nothing of this incarnation taken yet (a frame of an earlier one tells nothing of it).
      if (!s.last_step || s.incarnations.empty() || s.incarnations.back() != incarnation) {
        incomplete = incomplete || (poses && from_zero && pose_interval_[robot] > 0);
        if (agents) hold_for_first_frame(s, robot, incarnation, *sensors, now, step, incomplete);
        return;
      }
      if (agents && now - s.last_taken > kAgentSilence) return;
      const uint32_t interval = poses ? pose_interval : std::max<uint32_t>(s.interval, 1);
      step = std::min(step, *s.last_step + interval - 1);
    };
    for (const Stream* s : paced_[robot]) {
      if (s == sensors) continue;
      if ((s->kind == "motors" || s->kind == "internals") && !driven) continue;
      if (s->kind == "internals" && s->name != driver->second) continue;
      hold(*s);
    }
    if (incomplete) continue;
    auto& p = progress_[robot];
    const bool same = p.any && p.incarnation == incarnation;
    if (same && (step == p.published || (step < p.published + 32 && now - p.at < 20ms))) continue;
    progress_writer_.write(RecordProgress{config_.id, robot, step, incarnation, incarnation_, false});
    p = Progress{step, true, now, incarnation};
  }
}

// The driver's first motors or internals of a span may be lost on the way and wait for a repair: until it
// came the robot's progress stays before it (as long as an agent may be silent), else the server would run
// on and the frame would fall out of the agent's history. It is due at the driver's span's first step (the
// internals at the next multiple of their interval).
void LoggerService::hold_for_first_frame(const Stream& s, const std::string& robot, uint64_t incarnation,
                                         const Stream& sensors, Clock::time_point now, uint64_t& step,
                                         bool& incomplete) const {
  if (s.kind == "internals" && s.interval == 0) return;  // an agent that publishes none
  if (now - std::max(s.opened_at, sensors.incarnation_at) > kAgentSilence) return;
  const auto spans = drive_spans_.find({robot, incarnation});
  if (spans == drive_spans_.end() || spans->second.empty()) return;
  const log::DriveSpan& span = spans->second.back();
  const auto driver = driver_.find(robot);
  if (!span.driven || driver == driver_.end() || span.driver != driver->second) return;
  uint64_t due = span.from;
  if (s.kind == "internals") due = (due + s.interval - 1) / s.interval * s.interval;
  if (due == 0)
    incomplete = true;
  else
    step = std::min(step, due - 1);
}

// The streams that hold a robot's progress back, by the robot (its world's bodies too), so that publishing
// the progress of fifty robots does not look at every stream for each.
void LoggerService::index_paced_streams() {
  paced_.clear();
  for (const auto& s : streams_)
    if (s->kind != log::kWorldBodiesKind) paced_[s->robot].push_back(s.get());
  for (const auto& [robot, g] : robot_geometry_)
    for (const auto& s : streams_)
      if (s->kind == log::kWorldBodiesKind && s->name == log::world_bodies_name(g.sim_id, g.world))
        paced_[robot].push_back(s.get());
  paced_count_ = streams_.size() + robot_geometry_.size();
}

// Every store call may throw: a full disk, a folder that became read-only, an I/O error. Recording
// stops there; what was committed before stays (the store commits in transactions).
LoggerSummary LoggerService::run(const std::atomic<bool>& stop) {
  try {
    return record_until_stopped(stop);
  } catch (const std::runtime_error& e) {
    LoggerSummary summary;
    summary.frames = status_.status().step;  // frames taken, as last published
    summary.storage_error = e.what();
    uint64_t step = 0;
    for (const auto& s : streams_) step = std::max(step, s->last_step.value_or(0));
    announce_recording_stopped(participant_, status_, step, summary.storage_error);
    return summary;
  }
}

void announce_recording_stopped(dds::Participant& participant, StatusPublisher& status, uint64_t step,
                                const std::string& reason) {
  spdlog::error("recording stopped: {}", reason);
  auto events = participant.create_writer<Event>(topic::kEvents, qos::events());
  events.write(Event{status.status().node_id, step, 0.0, kRecordingStoppedEvent, "recording stopped: " + reason});
  status.set_detail("recording stopped: " + reason);
  status.set_state(NodeState::stopped);
  // Reliable writers: give the readers a moment to take both before the process ends.
  std::this_thread::sleep_for(1s);
}

LoggerSummary LoggerService::record_until_stopped(const std::atomic<bool>& stop) {
  auto last_flush = Clock::now();
  auto last_report = Clock::now();
  std::optional<Clock::time_point> stopped_at, stop_requested_at;
  auto last_data = Clock::now();
  Clock::time_point last_progress{}, last_readiness{};
  uint64_t total = 0, total_at_progress = 0;
  bool readiness_due = true;
  bool took = false;  // the last wake-up took frames
  auto woke = Clock::now();
  for (;;) {
    if (stop) {
      const auto now = Clock::now();
      if (!stop_requested_at) stop_requested_at = now;
      if (now - last_data > config_.drain_quiet || now - *stop_requested_at > config_.stop_grace) break;
    }
    // While frames come, wake at most every kTakePeriod: a fast lockstep run publishes a step every few
    // tens of microseconds, and a wake-up per step cost the stepping thread a futex wake and both threads a
    // context switch per step (a tenth of a short run's CPU time). The frames wait in our readers (keep
    // all) and the server runs on meanwhile, up to its window of steps ahead of our progress.
    if (took && !stop) std::this_thread::sleep_until(woke + kTakePeriod);
    // While a robot is not ready, look again within 5 ms (below) even if nothing rang: what readiness
    // waits for does not always ring (a run in a worker started 50 ms late, every time).
    signal_->wait(stop ? 20ms : readiness_due ? 5ms : 50ms);
    woke = Clock::now();
    if (discover()) readiness_due = true;
    clear_robots();
    open_streams();
    const std::size_t n = record();
    total += n;
    const auto now = Clock::now();
    // Both look at the streams of every robot and readiness asks each reader for its writers: with
    // fifty robots, done at every wake-up they were the logger's largest cost. Progress every 1 ms
    // while frames come (every 20 ms else, for a driver gone quiet) keeps the servers' window
    // (256 steps) moving. Readiness every 5 ms while a robot is not ready or something it depends
    // on came (robots, agents, drivers, scenes, a server's state), every 100 ms else.
    if (now - last_progress > 1ms && (total != total_at_progress || now - last_progress > 20ms)) {
      publish_progress();
      last_progress = now;
      total_at_progress = total;
    }
    if ((readiness_due && now - last_readiness > 5ms) || now - last_readiness > 100ms) {
      readiness_due = !announce_readiness();
      last_readiness = now;
    }
    if (n > 0) last_data = now;
    took = n > 0;
    if (now - last_flush > 250ms) {
      store_.flush();
      last_flush = now;
    }
    status_.progress(total);
    if (now - last_report > 10s) {
      for (const auto& r : store_.report())
        if (r.stats.gaps > 0)
          spdlog::warn("{} {}: {} frames missing so far ({} received)", r.kind, r.name, r.stats.gaps,
                       r.stats.received);
      last_report = now;
    }
    if (config_.exit_when_sims_stop && sims_stopped()) {
      if (!stopped_at) stopped_at = now;
      // Drain: frames still in flight when the sims said they stopped.
      if ((now - last_data > config_.drain_quiet && now - *stopped_at > config_.drain_quiet) ||
          now - *stopped_at > config_.drain_max || only_local_writers())
        break;
    }
  }
  discover();
  record();
  store_.flush();
  status_.set_state(NodeState::stopped);
  status_.wait_for_acks(1s);  // a server waiting for us learns we are gone
  return summarize();
}

LoggerSummary LoggerService::summarize() {
  LoggerSummary summary;
  std::ostringstream text;
  for (const auto& r : store_.report()) {
    if (r.run != run_) continue;
    const Stream* stream = nullptr;
    for (const auto& s : streams_)
      if (s->source == r.id) stream = s.get();
    // Per-step streams only (internals and poses may come every k-th step):
    // frames after the last one received are missing too, if the sim says it
    // went further; and those before the first, if we were there from step 0.
    const bool every_step = r.kind == "sensors" || r.kind == "motors";
    const auto sim = robot_sim_.find(every_step ? r.name : std::string());
    const bool per_step = sim != robot_sim_.end();
    // Motors come only while the robot is driven: no frames are missing while it ran free, and those a
    // driver took with it when it died are named apart. An agent's internals come only while it drives;
    // a restart under the same id (killed, started again) leaves a gap while the robot ran free.
    const bool internals = r.kind == "internals" && stream;
    const bool driven_kind = (per_step && r.kind == "motors") || internals;
    // Poses come every pose_interval-th step, as the sensors do every step: due from step 0 (if we were
    // ready before the start) to the server's last step. A world's bodies go with any robot of the world.
    std::vector<std::string> pose_robots;
    std::string pose_sim;
    const bool pose_kind = r.kind == "pose" || r.kind == log::kBodiesKind || r.kind == log::kWorldBodiesKind;
    if (stream && pose_kind)
      for (const auto& [robot, g] : robot_geometry_)
        if (r.kind == log::kWorldBodiesKind ? log::world_bodies_name(g.sim_id, g.world) == r.name : robot == r.name) {
          pose_robots.push_back(robot);
          pose_sim = g.sim_id;
        }
    const bool poses = !pose_robots.empty() && pose_interval_[pose_robots.front()] > 0;
    const bool due_every = per_step || poses;  // a frame every step (every `interval`) of its known server
    const std::string robot = internals ? stream->robot : poses ? pose_robots.front() : r.name;
    const uint32_t interval = internals ? stream->interval
                              : poses   ? std::max<uint32_t>(pose_interval_[pose_robots.front()], 1)
                                        : 1;
    // What each incarnation of the robot's server was due (a restarted server's steps begin again).
    const auto bounds_of = [&](uint64_t incarnation) {
      log::IncarnationBounds b;
      if (per_step) {
        const FromStart start = from_start_of(r.name, incarnation);
        b.from_step_zero = r.kind == "sensors" ? start.sensors : start.motors;
        b.server_steps = server_steps_of(sim->second, incarnation);
      } else if (poses) {
        for (const auto& pr : pose_robots) b.from_step_zero = b.from_step_zero || from_start_of(pr, incarnation).sensors;
        b.server_steps = server_steps_of(pose_sim, incarnation);
      } else if (internals) {
        b.from_step_zero = from_start_of(robot, incarnation).motors;  // ready with the driver before the start
      }
      const auto marks = hold_marks_.find({robot, incarnation});
      if (marks != hold_marks_.end()) b.not_held = log::not_held_ranges(marks->second);
      const auto spans = drive_spans_.find({robot, incarnation});
      if (driven_kind && spans != drive_spans_.end())
        b.spans = internals ? log::spans_of_driver(spans->second, r.name) : spans->second;
      return b;
    };
    log::DrivenAccount account;
    if (r.stats.restarts > 0 && (due_every || driven_kind)) {
      // The steps went back: a new incarnation of the server, or (during a hot swap both agents answer a
      // few steps, interleaved) a "gap" of one filled by the other. Counted from the steps held, sorted.
      account = log::account_incarnations(r.kind, due_every, interval, store_.steps_by_incarnation(r.id), bounds_of);
    } else {
      // One incarnation in order (a new one restarts the sequence): the counters and recorded gaps tell it.
      log::StreamFacts facts;  // what we know of the stream, for the one rule of what it should hold
      facts.kind = r.kind;
      facts.stats = r.stats;
      facts.per_step = due_every;
      facts.interval = interval;
      // Its incarnation: of its frames; without any, the robot's (a stream that never came may have been due).
      const auto seen = robot_incarnations_.find(robot);
      const uint64_t incarnation = stream && !stream->incarnations.empty() ? stream->incarnations.front()
                                   : seen != robot_incarnations_.end()   ? seen->second.front()
                                                                         : 0;
      log::IncarnationBounds b = bounds_of(incarnation);
      facts.from_step_zero = b.from_step_zero;
      facts.server_steps = b.server_steps;
      facts.spans = std::move(b.spans);
      facts.not_held = std::move(b.not_held);
      if (!facts.spans.empty() || !facts.not_held.empty()) facts.gaps = store_.gaps(r.id);
      account = log::account_stream(facts);
    }
    const uint64_t expected = account.expected;
    const uint64_t missing = account.absent.missing;
    const uint64_t died_with_driver = account.absent.with_dead_driver;
    summary.frames += r.stats.received;
    summary.missing += missing;
    summary.died_with_driver += died_with_driver;
    summary.not_held += account.absent.not_held;
    text << r.kind << " " << r.name << ": " << r.stats.received << " of " << expected << " frames";
    if (r.stats.received > 0) text << " (steps " << r.stats.first_step << ".." << r.stats.last_step << ")";
    if (missing > 0) text << ", " << missing << " MISSING";
    if (died_with_driver > 0) text << ", " << died_with_driver << " died with the agent that drove it";
    if (account.absent.not_held > 0)
      text << ", " << account.absent.not_held << " not kept for this logger by its server (not_held events)";
    if (r.stats.duplicates > 0) text << ", " << r.stats.duplicates << " duplicates dropped";
    text << "\n";
  }
  summary.text = text.str();
  return summary;
}

}  // namespace lpz::logger
