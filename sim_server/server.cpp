// SPDX-License-Identifier: MIT
#include "server.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <map>
#include <thread>

namespace lpz::server {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;


ServerConfig ServerConfig::from_yaml(const config::Node& sim) {
  ServerConfig c;
  c.id = sim.get<std::string>("id", c.id);
  try {
    validate_id(c.id, "sim.id");
  } catch (const std::invalid_argument& e) {
    sim["id"].fail(e.what());
  }
  const auto mode = sim.get<std::string>("mode", "lockstep");
  if (mode != "lockstep" && mode != "free") sim["mode"].fail("expected lockstep or free, found '" + mode + "'");
  c.lockstep = mode == "lockstep";
  c.realtime_factor = sim.get<double>("realtime_factor", c.realtime_factor);
  if (c.realtime_factor < 0) sim["realtime_factor"].fail("must be >= 0 (0 = as fast as possible)");
  c.motor_timeout = sim.get<double>("motor_timeout", c.motor_timeout);
  if (c.motor_timeout <= 0) sim["motor_timeout"].fail("must be > 0 seconds");
  c.start_timeout = sim.get<double>("start_timeout", c.start_timeout);
  if (c.start_timeout <= 0) sim["start_timeout"].fail("must be > 0 seconds");
  c.await_agents = sim.get<bool>("await_agents", c.await_agents);
  const int pose_interval = sim.get<int>("pose_interval", 1);
  if (pose_interval < 0) sim["pose_interval"].fail("must be >= 0 (0 = no poses)");
  c.pose_interval = static_cast<uint32_t>(pose_interval);
  const auto on_detach = sim.get<std::string>("on_detach", "zero");
  if (on_detach != "zero" && on_detach != "wait")
    sim["on_detach"].fail("expected zero (run on with zero motors) or wait (halt until an agent attaches)");
  c.wait_on_detach = on_detach == "wait";
  const int window = sim.get<int>("logger_window", static_cast<int>(c.logger_window));
  if (window < 0) sim["logger_window"].fail("must be >= 0 steps (0 = do not wait for loggers)");
  c.logger_window = static_cast<uint32_t>(window);
  c.logger_timeout = sim.get<double>("logger_timeout", c.logger_timeout);
  if (!(c.logger_timeout > 0)) sim["logger_timeout"].fail("must be > 0 seconds");
  c.start_check = sim.get<double>("start_check", c.start_check);
  if (!(c.start_check >= 0 && c.start_check <= 60)) sim["start_check"].fail("must be 0 to 60 seconds (0: no check)");
  return c;
}

// The server of a robot answers a parameter request (every server has a ParameterServer and
// polls it while it runs, waits to start, or waits for motors); a killed one does not, though its
// NodeStatus and RobotDescription reach us until its participant's lease ends. With DDS Security a
// sim may not publish requests (docs/security.md): then a server whose status says it runs counts,
// as a robot_bridge's always does (it answers no parameter requests).
void refuse_if_served_elsewhere(dds::Participant& participant, const ServerConfig& config,
                                const std::vector<std::string>& robot_ids, bool may_ask) {
  if (config.start_check <= 0) return;
  auto signal = std::make_shared<dds::Signal>();
  auto robots = participant.create_reader<RobotDescription>(topic::kRobots, qos::description(), signal);
  auto nodes = participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), signal);
  auto replies = participant.create_reader<ParameterReply>(topic::kParameterReplies, qos::commands(), signal);
  dds::Writer<ParameterRequest> requests;
  if (may_ask) requests = participant.create_writer<ParameterRequest>(topic::kParameterRequests, qos::commands());
  const std::string asker = "startcheck";
  std::map<std::string, std::string> server_of;  // our robot ids -> the server announcing them
  std::map<std::string, NodeStatus> known;
  std::map<std::string, Clock::time_point> asked;  // server -> when we last asked it
  std::pair<std::string, std::string> confirmed;    // a robot of ours and the live server that serves it
  auto refuse = [&] {
    const auto it = known.find(confirmed.second);
    const std::string where = it == known.end() ? std::string("")
                                                : " on host " + it->second.host + " (pid " +
                                                      std::to_string(it->second.pid) + ")";
    throw RunError("robot " + confirmed.first + " is already served by " + confirmed.second + where +
                   " in DDS domain " + std::to_string(participant.domain()) +
                   "; not starting, so as not to disturb that experiment. Stop it first, or run this one "
                   "in another domain (--domain) or with other robot ids");
  };
  uint32_t seq = 0;
  const auto deadline = Clock::now() + std::chrono::duration<double>(config.start_check);
  while (Clock::now() < deadline) {
    for (const auto& d : robots.take())
      if (std::find(robot_ids.begin(), robot_ids.end(), d.robot_id) != robot_ids.end()) server_of[d.robot_id] = d.sim_id;
    for (const auto& n : nodes.take()) {
      known[n.node_id] = n;
      // A bridge answers no parameter requests: its status is taken at its word.
      const bool by_status = n.role == NodeRole::bridge || (!may_ask && n.role == NodeRole::sim);
      if (by_status && n.state != NodeState::stopped)
        for (const auto& [robot, server] : server_of)
          if (server == n.node_id && confirmed.first.empty()) confirmed = {robot, server};
    }
    for (const auto& r : replies.take())
      if (r.requester_id == asker)
        for (const auto& [robot, server] : server_of)
          if (server == r.target_id && confirmed.first.empty()) confirmed = {robot, server};
    // Refused once the server answered; with its host and pid, if its status comes by the deadline.
    if (!confirmed.first.empty() && known.count(confirmed.second)) refuse();
    for (const auto& [robot, server] : server_of) {
      const auto it = known.find(server);
      if (!may_ask || (it != known.end() && it->second.state == NodeState::stopped)) continue;  // it said it ended
      auto& last = asked[server];
      if (Clock::now() - last < 200ms) continue;
      requests.write(ParameterRequest{server, asker, ++seq, ParameterOp::list, "", 0, ""});
      last = Clock::now();
    }
    signal->wait(20ms);
  }
  if (!confirmed.first.empty()) refuse();
}

// One robot as the server sees it: where it lives, its topics, who drives it.
struct SimServer::Robot {
  sim::World* world = nullptr;
  std::size_t index = 0;
  RobotDescription description;
  dds::Writer<SensorFrame> sensors;
  dds::Writer<RobotPose> pose;
  dds::Writer<BodyPoses> bodies;  // robots with bodies, when poses are published
  dds::Reader<MotorFrame> motors;
  drive::DriveArbiter drive{"", ""};  // who drives it
  std::vector<double> x, y;      // current sensors, motors to apply
  bool answered = false;         // lockstep: motors for the current step arrived
  std::vector<MotorFrame> inbox;  // reused buffer for take()
  SensorFrame frame;             // reused sensor frame
  RobotPose pose_frame;
  BodyPoses bodies_frame;
  RobotGeometry geometry;        // announced once (body_count 0: bodiless)
};

// A world's surroundings as a view draws them, and the poses of its movable obstacles.
struct SimServer::WorldScene {
  sim::World* world = nullptr;
  WorldGeometry geometry;
  dds::Writer<BodyPoses> bodies;  // with movable obstacles, when poses are published
  BodyPoses bodies_frame;
};

SimServer::SimServer(dds::Participant& participant, ServerConfig config,
                     std::vector<std::unique_ptr<sim::World>> worlds)
    : participant_(participant),
      config_(std::move(config)),
      worlds_(std::move(worlds)),
      signal_(std::make_shared<dds::Signal>()),
      descriptions_(participant.create_writer<RobotDescription>(topic::kRobots, qos::description())),
      drive_(participant.create_writer<DriveStatus>(topic::kDrive, qos::description())),
      robot_geometry_(participant.create_writer<RobotGeometry>(topic::kRobotGeometry, qos::description())),
      world_geometry_(participant.create_writer<WorldGeometry>(topic::kWorldGeometry, qos::description())),
      events_(participant.create_writer<Event>(topic::kEvents, qos::events())),
      attach_requests_(participant.create_reader<AttachRequest>(topic::kAttach, qos::description(), signal_)),
      commands_(participant.create_reader<SimCommand>(topic::kSimCommands, qos::commands(), signal_)),
      nodes_(participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), signal_)),
      status_(participant, config_.id, NodeRole::sim, NodeState::starting),
      record_progress_(participant.create_reader<RecordProgress>(topic::kRecordProgress, qos::status(), signal_)) {
  for (auto& world : worlds_) {
    for (std::size_t i = 0; i < world->robot_count(); ++i) {
      const auto& info = world->robot_info(i);
      validate_id(info.id, "robot id");
      for (const auto& other : robots_)
        if (other->description.robot_id == info.id)
          throw std::invalid_argument("robot id '" + info.id + "' is used twice; ids must be unique per domain");
      auto r = std::make_unique<Robot>();
      r->world = world.get();
      r->index = i;
      r->drive = drive::DriveArbiter(info.id, info.kind, incarnation_);
      r->description = RobotDescription{info.id, info.kind, config_.id, world->name(), info.sensor_names,
                                        info.motor_names, world->params().step_size,
                                        static_cast<uint32_t>(world->params().control_interval),
                                        config_.lockstep, config_.pose_interval};
      r->sensors = participant.create_writer<SensorFrame>(topic::sensors(info.id), qos::frames());
      if (config_.pose_interval > 0) r->pose = participant.create_writer<RobotPose>(topic::pose(info.id), qos::frames());
      r->pose_frame.robot_id = info.id;
      r->pose_frame.incarnation = incarnation_;
      r->geometry = world->robot_geometry(i);
      r->geometry.sim_id = config_.id;
      if (config_.pose_interval > 0 && r->geometry.body_count > 0)
        r->bodies = participant.create_writer<BodyPoses>(topic::bodies(info.id), qos::frames());
      r->bodies_frame.owner_id = info.id;
      r->bodies_frame.incarnation = incarnation_;
      r->motors = participant.create_reader<MotorFrame>(topic::motors(info.id), qos::motor_reader(), signal_);
      r->x.assign(info.sensor_names.size(), 0.0);
      r->y.assign(info.motor_names.size(), 0.0);
      r->frame.robot_id = info.id;
      r->frame.incarnation = incarnation_;
      robots_.push_back(std::move(r));
    }
  }
  if (robots_.empty()) throw std::invalid_argument("the simulation has no robots");
  for (auto& world : worlds_) {
    validate_id(world->name(), "world name");
    auto scene = std::make_unique<WorldScene>();
    scene->world = world.get();
    scene->geometry = world->world_geometry();
    scene->geometry.sim_id = config_.id;
    if (config_.pose_interval > 0 && scene->geometry.body_count > 0)
      scene->bodies = participant.create_writer<BodyPoses>(topic::world_bodies(config_.id, world->name()), qos::frames());
    scene->bodies_frame.owner_id = world->name();
    scene->bodies_frame.incarnation = incarnation_;
    world_scenes_.push_back(std::move(scene));
  }
  // A window deeper than our writers' history would let a lagging logger's
  // frames fall out of it before it took them: flow control would not hold.
  const auto history = static_cast<uint32_t>(qos::frames().depth);
  if (config_.logger_window > history) {
    spdlog::warn("sim.logger_window {} is deeper than the frame history ({} frames, LPZ_FRAME_HISTORY): using {}",
                 config_.logger_window, history, history);
    config_.logger_window = history;
  }
  logger_flow_ = sim::LoggerFlow(config_.logger_window);
  ParameterServer::Handlers handlers;
  handlers.list = [this] { return parameters(); };
  handlers.set = [this](const std::string& name, double value) { set_parameter(name, value); };
  handlers.step = [this] { return step_; };
  handlers.sim_time = [this] { return worlds_.front()->time(); };
  params_ = std::make_unique<ParameterServer>(participant, config_.id, std::move(handlers), signal_);
}

std::vector<Parameter> SimServer::parameters() const {
  return {Parameter{"realtime_factor", config_.realtime_factor, 0, 1e6,
                    "1 = wall clock, k = k times faster, 0 = as fast as possible"},
          Parameter{"motor_timeout", config_.motor_timeout, 0.01, 3600,
                    "lockstep: seconds to wait for motors before stepping on"},
          Parameter{"control_interval", static_cast<double>(worlds_.front()->params().control_interval), 1, 100,
                    "physics steps per control step (whole numbers)"}};
}

void SimServer::set_parameter(const std::string& name, double value) {
  for (const auto& p : parameters()) {
    if (p.name != name) continue;
    if (!std::isfinite(value) || value < p.min_value || value > p.max_value)
      throw std::out_of_range(name + " = " + std::to_string(value) + " is outside its range [" +
                              std::to_string(p.min_value) + ", " + std::to_string(p.max_value) + "]");
    if (name == "realtime_factor") {
      config_.realtime_factor = value;
      pace_origin_ = Clock::now();
      pace_origin_step_ = step_;
    } else if (name == "control_interval") {
      if (value != std::floor(value)) throw std::out_of_range("control_interval must be a whole number");
      for (auto& w : worlds_) w->set_control_interval(static_cast<int>(value));
      for (auto& r : robots_) {
        r->description.control_interval = static_cast<uint32_t>(value);
        descriptions_.write(r->description);  // readers learn the new control period
      }
      pace_origin_ = Clock::now();
      pace_origin_step_ = step_;
    } else {
      config_.motor_timeout = value;
    }
    return;
  }
  throw std::invalid_argument("unknown parameter '" + name + "' (known: realtime_factor, motor_timeout, control_interval)");
}

SimServer::~SimServer() = default;

void SimServer::announce() {
  for (const auto& w : world_scenes_) world_geometry_.write(w->geometry);
  for (const auto& r : robots_) {
    descriptions_.write(r->description);
    robot_geometry_.write(r->geometry);  // a bodiless robot's too: a logger then knows it has no bodies
    drive_.write(r->drive.status(config_.id, drive::Decision{}));
    spdlog::info("serving {} '{}' in world '{}': {} sensors, {} motors", r->description.kind,
                 r->description.robot_id, r->description.world, r->x.size(), r->y.size());
  }
}

void SimServer::publish_event(const std::string& kind, const std::string& text, const std::string& about,
                              std::optional<uint64_t> step) {
  const double t = worlds_.empty() ? 0.0 : worlds_.front()->time();
  events_.write(Event{config_.id, step.value_or(step_), t, kind, text, about, incarnation_});
}

// A new driver's answers are awaited afresh; a robot without a driver gets safe (zero) motors.
void SimServer::apply(Robot& r, const drive::Decision& d) {
  if (!d) return;
  if (d.driver_changed()) r.answered = false;
  if (!r.drive.driven()) std::fill(r.y.begin(), r.y.end(), 0.0);
  drive_.write(r.drive.status(config_.id, d));
  const std::string text = drive::describe(d, r.description.robot_id);
  if (const char* kind = drive::event_kind(d.change)) publish_event(kind, text);
  if (d.change == drive::Change::attached || d.change == drive::Change::taken_over)
    spdlog::info("{}", text);
  else if (!text.empty())
    spdlog::warn("{}", text);
}

bool SimServer::waiting_for_agents() {
  if (!config_.lockstep || !config_.wait_on_detach) return false;
  for (const auto& r : robots_)
    if (r->drive.was_driven() && !r->drive.driven()) return true;
  return false;
}

// An agent that died (SIGKILL, a lost host) or stopped running (SIGSTOP, a
// suspended machine, a cable pulled) is noticed by its motor writer's liveliness
// (drive::DriveArbiter::motor_writers): within qos::kDriverLease the robot is
// freed with zero motors.
void SimServer::handle_attach_requests() {
  woke_up();  // before liveliness is judged
  if (Clock::now() >= liveliness_judged_from_)
    for (auto& r : robots_)
      apply(*r, r->drive.motor_writers(r->motors.alive_writers(), r->motors.matched_writers(), step_));
  for (const auto& req : attach_requests_.take()) {
    for (auto& r : robots_) {
      if (!r->drive.addressed_by(req)) continue;
      apply(*r, r->drive.request(req, step_));
      if (!req.detach) break;  // the first robot that fits (another server may have it); a detach frees all
    }
  }
}

void SimServer::handle_commands() {
  params_->poll();
  for (const auto& cmd : commands_.take()) {
    if (cmd.sim_id != config_.id && cmd.sim_id != "*") continue;
    switch (cmd.kind) {
      case SimCommandKind::pause:
        paused_ = true;
        status_.set_state(NodeState::paused);
        break;
      case SimCommandKind::resume:
        paused_ = false;
        status_.set_state(NodeState::running);
        pace_origin_ = Clock::now();
        pace_origin_step_ = step_;
        break;
      case SimCommandKind::step:
        single_step_ = true;
        break;
      case SimCommandKind::reset:
        for (auto& w : worlds_) w->reset();
        for (auto& r : robots_) std::fill(r->y.begin(), r->y.end(), 0.0);
        break;
      case SimCommandKind::set_speed:
        if (cmd.value < 0 || !std::isfinite(cmd.value)) {
          publish_event("command_refused", "from " + cmd.sender_id + ": real-time factor must be >= 0",
                        cmd.sender_id);
          continue;
        }
        config_.realtime_factor = cmd.value;
        pace_origin_ = Clock::now();
        pace_origin_step_ = step_;
        break;
      case SimCommandKind::quit:
        quit_ = true;
        break;
    }
    spdlog::info("command from {}: {}", cmd.sender_id, static_cast<int>(cmd.kind));
    publish_event("command", "from " + cmd.sender_id + ": kind " + std::to_string(static_cast<int>(cmd.kind)) +
                                 " value " + std::to_string(cmd.value),
                  cmd.sender_id);
  }
}

// Lockstep starts when every robot is driven by a running agent, every
// sensor topic is read by its agent and the expected loggers, and those
// loggers say their readers of the robot's streams have matched (discovery is
// asymmetric: our writer seeing a reader does not mean the reader sees us).
bool SimServer::start_condition_met(std::string& missing) {
  for (auto& n : nodes_.take()) {
    bool replaced = false;
    for (auto& known : known_nodes_)
      if (known.node_id == n.node_id) {
        known = n;
        replaced = true;
      }
    if (!replaced) known_nodes_.push_back(n);
  }
  auto running = [&](const std::string& id) {
    for (const auto& n : known_nodes_)
      if (n.node_id == id) return n.state == NodeState::running;
    return false;
  };
  // Loggers whose readers match every stream of the robot, its driver's included.
  auto loggers_ready_for = [&](const Robot& r) {
    int ready = 0;
    for (const auto& n : known_nodes_) {
      if (n.role != NodeRole::logger || n.state != NodeState::running) continue;
      for (std::size_t i = 0; i < n.ready_for.size(); ++i)
        if (n.ready_for[i] == r.description.robot_id && i < n.ready_drivers.size() &&
            n.ready_drivers[i] == r.drive.driver())
          ++ready;
    }
    return ready;
  };
  for (const auto& r : robots_) {
    if (config_.await_agents && !r->drive.driven()) {
      missing = "no agent attached to robot " + r->description.robot_id;
      return false;
    }
    if (r->drive.driven() && !running(r->drive.driver())) {
      missing = "agent " + r->drive.driver() + " of robot " + r->description.robot_id + " is not running yet";
      return false;
    }
    const int readers = (r->drive.driven() ? 1 : 0) + config_.loggers;
    if (r->sensors.matched_readers() < readers) {
      missing = "robot " + r->description.robot_id + ": " + std::to_string(r->sensors.matched_readers()) + " of " +
                std::to_string(readers) + " readers (agent + " + std::to_string(config_.loggers) +
                " logger) of its sensors matched";
      return false;
    }
    // Its pose and body poses too: a writer sends nothing to a reader it has not matched yet (discovery is
    // asymmetric), and the loggers hold their progress until they have step 0 of every stream.
    const int pose_readers = std::min(r->pose ? r->pose.matched_readers() : config_.loggers,
                                      r->bodies ? r->bodies.matched_readers() : config_.loggers);
    int world_readers = config_.loggers;
    for (const auto& w : world_scenes_)
      if (w->world == r->world && w->bodies) world_readers = w->bodies.matched_readers();
    if (std::min(pose_readers, world_readers) < config_.loggers) {
      missing = "robot " + r->description.robot_id + ": its poses are not matched by " +
                std::to_string(config_.loggers) + " logger(s) yet";
      return false;
    }
    if (loggers_ready_for(*r) < config_.loggers) {
      missing = "robot " + r->description.robot_id + ": waiting for " + std::to_string(config_.loggers) +
                " logger(s) to see all its streams";
      return false;
    }
  }
  return true;
}

void SimServer::wait_for_start() {
  const auto deadline = Clock::now() + std::chrono::duration<double>(config_.start_timeout);
  std::string missing;
  auto last_report = Clock::now();
  while (!start_condition_met(missing)) {
    if (Clock::now() > deadline)
      throw RunError("not started within " + std::to_string(config_.start_timeout) + " s: " + missing +
                     ". Is every controller_agent and logger_service running with the same DDS domain (" +
                     std::to_string(participant_.domain()) + ") and network profile?");
    if (Clock::now() - last_report > 5s) {
      spdlog::info("waiting to start: {}", missing);
      last_report = Clock::now();
    }
    signal_->wait(50ms);
    handle_attach_requests();
    handle_commands();
    if (stopping()) return;
  }
}

void SimServer::publish_sensors() {
  for (auto& r : robots_) {
    r->world->sensors(r->index, r->x.data(), r->x.size());
    r->frame.step = step_;
    r->frame.sim_time = r->world->time();
    r->frame.values = r->x;
    r->sensors.write(r->frame);
    r->answered = false;
    if (config_.pose_interval > 0 && step_ % config_.pose_interval == 0) {
      const sim::BodyState b = r->world->robot_state(r->index);
      r->pose_frame.step = step_;
      r->pose_frame.sim_time = r->frame.sim_time;
      r->pose_frame.position = b.position;
      r->pose_frame.orientation = b.orientation;
      r->pose_frame.linear_velocity = b.linear_velocity;
      r->pose_frame.angular_velocity = b.angular_velocity;
      r->pose.write(r->pose_frame);
      if (r->bodies) {
        r->bodies_frame.step = step_;
        r->bodies_frame.sim_time = r->frame.sim_time;
        r->world->robot_body_poses(r->index, r->bodies_frame.poses);
        r->bodies.write(r->bodies_frame);
      }
    }
  }
  if (config_.pose_interval > 0 && step_ % config_.pose_interval == 0) {
    for (auto& w : world_scenes_) {
      if (!w->bodies) continue;
      w->bodies_frame.step = step_;
      w->bodies_frame.sim_time = w->world->time();
      w->world->obstacle_poses(w->bodies_frame.poses);
      w->bodies.write(w->bodies_frame);
    }
  }
}

// Takes the motor frames that arrived; in lockstep only the answer to the
// current step counts, free-running takes the newest.
void SimServer::take_motors(bool lockstep) {
  for (auto& r : robots_) {
    r->inbox.clear();
    r->motors.take(r->inbox);
    for (const auto& m : r->inbox) {
      if (!r->drive.from_driver(m.agent_id)) {
        if (r->drive.foreign_frames() == 1)
          spdlog::warn("robot {}: ignoring motors from {}, which does not drive it", r->description.robot_id,
                       m.agent_id);
        continue;
      }
      if (lockstep && m.step != step_) continue;  // a stale or repeated answer
      if (m.values.size() != r->y.size()) {
        spdlog::warn("robot {}: motor frame of {} has {} values, the robot has {} motors; ignored",
                     r->description.robot_id, m.agent_id, m.values.size(), r->y.size());
        continue;
      }
      r->y = m.values;
      r->answered = true;
    }
  }
}

// The server itself did not run for longer than its agents' lease (SIGSTOP and SIGCONT, a suspended
// machine): the agents did not fail it. Their liveliness is judged again only a lease after waking
// (the middleware may time their writers out before it reads the assertions that came meanwhile),
// a motor wait starts afresh, and real time is kept from now instead of catching up.
void SimServer::woke_up() {
  std::chrono::milliseconds slept{0};
  if (!SleepWatch::process().slept_since(sleeps_seen_, qos::kDriverLease, slept)) return;
  const std::string text = fmt::format("sim_server did not run for {:.1f} s (stopped, or its machine suspended) "
                                       "before step {}; its agents are not blamed for it",
                                       static_cast<double>(slept.count()) / 1000.0, step_);
  spdlog::warn("{}", text);
  publish_event("sim_slept", text);
  woke_at_ = Clock::now();
  liveliness_judged_from_ = woke_at_ + qos::kDriverLease;
  pace_origin_ = woke_at_;
  pace_origin_step_ = step_;
}

void SimServer::collect_motors() {
  if (!config_.lockstep) {
    take_motors(false);
    return;
  }
  auto start = Clock::now();
  auto last_send = start;
  for (;;) {
    woke_up();
    start = std::max(start, woke_at_);  // the time asleep is not the agents' delay
    take_motors(true);
    bool all = true;
    for (const auto& r : robots_) all = all && (!r->drive.driven() || r->answered);
    if (all) return;
    const auto now = Clock::now();
    if (now - start > std::chrono::duration<double>(config_.motor_timeout)) {
      for (const auto& r : robots_)
        if (r->drive.driven() && !r->answered) {
          ++motor_timeouts_;
          spdlog::warn("robot {}: no motors for step {} from agent {} within {} s; stepping with its last motors",
                       r->description.robot_id, step_, r->drive.driver(), config_.motor_timeout);
          publish_event("motor_timeout", "robot " + r->description.robot_id + " step " + std::to_string(step_));
        }
      return;
    }
    // Discovery is asymmetric: a reader may learn of our writer after the
    // frame went out. Resending is harmless: agents answer a repeat from cache.
    if (now - last_send > std::chrono::duration<double>(config_.resend_after)) {
      for (auto& r : robots_)
        if (r->drive.driven() && !r->answered) {
          r->sensors.write(r->frame);
          ++resends_;
        }
      last_send = now;
    }
    signal_->wait(std::chrono::milliseconds(20));
    if (Clock::now() - start > 5ms) {  // a late answer: look after the rest meanwhile
      handle_attach_requests();
      handle_commands();
      if (stopping()) return;
    }
  }
}

void SimServer::apply_motors() {
  for (auto& r : robots_) {
    const std::size_t replaced = r->world->set_motors(r->index, r->y.data(), r->y.size());
    if (replaced > 0) {
      spdlog::warn("robot {}: {} non-finite motor value(s) at step {} replaced by 0", r->description.robot_id,
                   replaced, step_);
      publish_event("nan_motor", "robot " + r->description.robot_id + ": " + std::to_string(replaced) +
                                     " non-finite motor value(s) replaced by 0");
    }
  }
}

void SimServer::pace() {
  if (config_.realtime_factor <= 0) return;
  const double dt = worlds_.front()->params().step_size * worlds_.front()->params().control_interval;
  const auto target = pace_origin_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                         static_cast<double>(step_ - pace_origin_step_) * dt / config_.realtime_factor));
  std::this_thread::sleep_until(target);
}

void SimServer::take_record_progress() {
  for (const auto& n : nodes_.take())  // a logger that stopped (SIGINT, SIGTERM) is not waited for
    if (n.role == NodeRole::logger && n.state == NodeState::stopped && logger_flow_.give_up(n.node_id))
      spdlog::info("logger {} stopped; going on without waiting for it", n.node_id);
  progress_inbox_.clear();
  record_progress_.take(progress_inbox_);
  for (const auto& p : progress_inbox_) {
    const bool ours = std::any_of(robots_.begin(), robots_.end(),
                                  [&](const auto& r) { return r->description.robot_id == p.robot_id; });
    // Progress in another start of this server (before a restart) says nothing of this one.
    if (!ours || (p.incarnation != 0 && p.incarnation != incarnation_)) continue;
    const bool again = p.joining ? logger_flow_.join(p.logger_id, p.robot_id, Clock::now(), p.logger_incarnation)
                                 : logger_flow_.progress(p.logger_id, p.robot_id, p.step, Clock::now(),
                                                         p.logger_incarnation);
    if (again) {
      spdlog::info("logger {} records again; waiting for it again", p.logger_id);
      // From here its frames are kept for it again (the logger names what it lacks before as not held).
      publish_event("logger_waited_for", "logger " + p.logger_id + " waited for again from step " + std::to_string(step_),
                    p.logger_id);
    }
  }
  confirm_joinings();
}

// The joinings taken, confirmed in our NodeStatus: a joining logger makes its readers of a robot's frames
// only once it sees itself there, so that we already wait for it when the writers' history reaches it.
void SimServer::confirm_joinings() {
  std::vector<std::string> robots;
  std::vector<uint64_t> loggers;
  for (const auto& j : logger_flow_.joinings()) {
    robots.push_back(j.robot);
    loggers.push_back(j.logger_incarnation);
  }
  status_.set_joined(robots, loggers);
}

// Flow control (sim::LoggerFlow): before publishing step k, every logger must
// have taken the frames of each of our robots up to k - logger_window, and
// step 0 before step 1. A logger that takes nothing for logger_timeout is
// given up (and waited for again once it moves).
// While step 1 waits, step 0 is resent (the first frame after matching is the
// one a reader may miss: discovery is asymmetric; seen as a logger without
// step 0 on a loaded machine). A resent frame is harmless: loggers drop the
// duplicate, agents answer it from their cache (which also brings a logger's
// lost first motor frame again).
// Step 0's frames of every stream a logger records, again (the loggers wait for all of them).
void SimServer::resend_step_zero() {
  for (auto& r : robots_) {
    r->sensors.write(r->frame);
    if (r->pose) r->pose.write(r->pose_frame);
    if (r->bodies) r->bodies.write(r->bodies_frame);
  }
  for (auto& w : world_scenes_)
    if (w->bodies) w->bodies.write(w->bodies_frame);
}

void SimServer::wait_for_loggers() {
  if (logger_flow_.may_publish(step_)) return;  // the hot path
  const auto start = Clock::now();
  auto last_send = start;
  do {
    signal_->wait(10ms);
    take_record_progress();
    const auto now = Clock::now();
    if (step_ == 1 && !logger_flow_.may_publish(step_) &&
        now - last_send > std::chrono::duration<double>(config_.resend_after)) {
      resend_step_zero();
      resends_ += robots_.size();
      last_send = now;
    }
    const auto lost = logger_flow_.give_up_silent(now, std::chrono::duration<double>(config_.logger_timeout), step_);
    for (const auto& id : lost) {
      spdlog::warn("logger {} took no frames for {} s; going on without waiting for it (its recording will have "
                   "gaps)", id, config_.logger_timeout);
      // Its step: the first one no longer kept for it (the logger names what it lacks from there as not held).
      const uint64_t untaken = logger_flow_.untaken_by(id);
      publish_event("logger_lost", "logger " + id + " silent for " + std::to_string(config_.logger_timeout) +
                                       " s at step " + std::to_string(step_) + "; not waited for from step " +
                                       std::to_string(untaken),
                    id, untaken);
    }
    if (!lost.empty()) confirm_joinings();
    if (now - start > 5ms) {
      handle_commands();
      if (stopping()) break;
    }
  } while (!logger_flow_.may_publish(step_));
  ++logger_waits_;
  logger_wait_s_ += std::chrono::duration<double>(Clock::now() - start).count();
}

static double cpu_seconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void SimServer::run(const std::atomic<bool>& stop) {
  stop_ = &stop;
  announce();
  try {
    if (config_.lockstep) wait_for_start();
  } catch (const RunError&) {
    status_.set_state(NodeState::stopped);  // a logger waiting for this run need not wait any longer
    throw;
  }
  status_.set_state(NodeState::running);
  spdlog::info("running {} ({}), {}", config_.lockstep ? "in lockstep" : "free",
               config_.steps ? std::to_string(config_.steps) + " steps" : "until stopped",
               config_.realtime_factor > 0 ? "real-time factor " + std::to_string(config_.realtime_factor)
                                           : "as fast as possible");
  pace_origin_ = Clock::now();
  pace_origin_step_ = 0;
  // The loggers that said they are ready for our robots are waited for from
  // step 0 on; others join the flow control with their first progress.
  for (const auto& n : known_nodes_)
    if (n.role == NodeRole::logger && n.state == NodeState::running)
      for (const auto& robot : n.ready_for)
        for (const auto& r : robots_)
          if (r->description.robot_id == robot) logger_flow_.expect(n.node_id, robot, Clock::now());
  const auto t0 = Clock::now();
  const double cpu0 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID), thread_cpu0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
  auto last_housekeeping = Clock::now() - 1s;
  while (!stopping() && (config_.steps == 0 || step_ < config_.steps)) {
    // Attach requests, commands, parameters, liveliness: every 5 ms, not every
    // step, so the lockstep hot path stays a publish, a wait and a physics step.
    if (Clock::now() - last_housekeeping > 5ms || paused_) {
      handle_attach_requests();
      handle_commands();
      take_record_progress();
      last_housekeeping = Clock::now();
    }
    if ((paused_ && !single_step_) || waiting_for_agents()) {
      signal_->wait(50ms);
      continue;
    }
    single_step_ = false;
    woke_up();
    wait_for_loggers();
    if (stopping()) break;
    {
      dds::DeliveryBatch batch;  // the loggers in this process wake once for the step's frames
      publish_sensors();
    }
    collect_motors();
    apply_motors();
    for (auto& w : worlds_) w->step();
    ++step_;
    status_.progress(step_);
    pace();
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  // CPU time, unlike wall time, hardly depends on what else the host runs: the benchmarks compare it.
  spdlog::info("done: {} steps in {:.3f} s ({:.0f} steps/s), {} motor timeouts, {} resent frames, waited {:.2f} s for "
               "loggers ({} steps), CPU {:.3f} s in the process, {:.3f} s in the stepping thread", step_, wall,
               wall > 0 ? static_cast<double>(step_) / wall : 0.0, motor_timeouts_, resends_, logger_wait_s_,
               logger_waits_, cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - cpu0,
               cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - thread_cpu0);
  publish_event("run_end", std::to_string(step_) + " steps");
  status_.progress(step_);
  status_.set_state(NodeState::stopped);
  // Let readers (the logger above all) receive everything before we leave.
  for (auto& r : robots_) r->sensors.wait_for_acks(3s);
  events_.wait_for_acks(1s);
  status_.wait_for_acks(1s);
}

}  // namespace lpz::server
