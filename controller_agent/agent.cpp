// SPDX-License-Identifier: MIT
#include "agent.hpp"

#include <spdlog/spdlog.h>


#include <cstdio>
#include <map>
#include <optional>
#include <thread>

namespace lpz::agent {

using namespace std::chrono_literals;


Agent::Agent(dds::Participant& participant, AgentConfig config, std::unique_ptr<ctrl::AgentCore> core)
    : participant_(participant),
      config_(std::move(config)),
      core_(std::move(core)),
      signal_(std::make_shared<dds::Signal>()),
      robots_(participant.create_reader<RobotDescription>(topic::kRobots, qos::description(), signal_)),
      drive_(participant.create_reader<DriveStatus>(topic::kDrive, qos::description(), signal_)),
      nodes_signal_(std::make_shared<dds::Signal>()),
      nodes_(participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), nodes_signal_)),
      attach_(participant.create_writer<AttachRequest>(topic::kAttach, qos::description())),
      internals_description_(participant.create_writer<InternalsDescription>(topic::kAgents, qos::description())),
      events_(participant.create_writer<Event>(topic::kEvents, qos::events())),
      status_(participant, config_.id, NodeRole::agent, NodeState::starting),
      log_(spdlog::default_logger()->clone(config_.id)) {
  core_->on_event = [this](const std::string& text) {
    log_->warn("{}", text);
    publish_event("controller", text);
  };
  nodes_signal_->set_handler([this] { on_node_status(); });
  nodes_signal_->notify();  // the statuses that came before the handler
}

Agent::~Agent() { nodes_signal_->set_handler(nullptr); }

// Every node publishes its status four times a second. Waking our thread for
// each (fifty agents in one process: fifty threads woken at every status of
// any node) starved the process's stepping, so this handler (in the writer's
// or the middleware's thread, the only one that takes from nodes_) keeps the
// newest status of each server and wakes our thread only when a server
// appears or changes its state or incarnation; its step counts do not matter here.
void Agent::on_node_status() {
  nodes_inbox_.clear();
  nodes_.take(nodes_inbox_);
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(nodes_mutex_);
    for (auto& n : nodes_inbox_) {
      if (n.role != NodeRole::sim && n.role != NodeRole::bridge) continue;
      auto [it, first] = servers_.try_emplace(n.node_id);
      const NodeStatus& before = it->second.status;
      wake = wake || first || before.state != n.state || before.host != n.host || before.pid != n.pid;
      it->second.status = std::move(n);
      it->second.unread = true;
    }
  }
  if (wake) signal_->notify();
}

void Agent::publish_event(const std::string& kind, const std::string& text) {
  events_.write(Event{config_.id, steps_, 0.0, kind, text, "", 0});
}

RobotDescription Agent::find_robot(const std::atomic<bool>& stop) {
  const auto deadline = Clock::now() + config_.attach_timeout;
  std::vector<RobotDescription> seen;
  std::map<std::string, std::string> driver;  // robot id -> its agent, "" when free
  std::optional<RobotDescription> driven_match;  // a copy: `seen` grows and moves
  auto settle = Clock::now() + 300ms;  // without an id: see the drive states before choosing
  while (!stop && Clock::now() < deadline) {
    robots_.take(seen);
    for (const auto& d : drive_.take()) driver[d.robot_id] = d.agent_id;
    for (const auto& d : seen) {
      if (!config_.robot_id.empty() && d.robot_id != config_.robot_id) continue;
      if (!config_.robot_kind.empty() && d.kind != config_.robot_kind) continue;
      if (refused_robots_.count(d.robot_id)) continue;
      if (!config_.robot_id.empty()) return d;
      // By kind or any: the first free robot (a driven one only to take over, or to be told why not).
      const auto it = driver.find(d.robot_id);
      if (it != driver.end() && (it->second.empty() || it->second == config_.id)) return d;
      if (!driven_match && it != driver.end()) driven_match = d;
    }
    if (driven_match && Clock::now() > settle) return *driven_match;
    signal_->wait(100ms);
  }
  std::string names;
  for (const auto& d : seen) names += " " + d.robot_id + "(" + d.kind + ")";
  const std::string wanted = !config_.robot_id.empty()     ? "robot '" + config_.robot_id + "'"
                             : !config_.robot_kind.empty() ? "a robot of kind '" + config_.robot_kind + "'"
                                                           : "any robot";
  throw AgentError("found no " + wanted + " on DDS domain " + std::to_string(participant_.domain()) + " within " +
                   std::to_string(config_.attach_timeout.count() / 1000) + " s (robots seen:" +
                   (names.empty() ? std::string(" none") : names) +
                   "). Is the sim_server running with the same domain and network profile" +
                   (config_.secured ? std::string(", and does this agent's identity (--security-dir, --identity) "
                                                         "come from the experiment's CA?")
                                           : std::string("?")));
}

void Agent::request_attach() {
  attach_.write(AttachRequest{config_.id, robot_.robot_id, "", config_.take_over, false});
}

std::vector<Parameter> Agent::parameters() const {
  std::vector<Parameter> out;
  for (const auto& p : core_->parameters())
    out.push_back(Parameter{p.name, core_->get(p.name), p.min_value, p.max_value, p.help});
  return out;
}

void Agent::attach(const RobotDescription& robot, const std::atomic<bool>& stop) {
  request_attach();
  const auto deadline = Clock::now() + config_.attach_timeout;
  auto last_request = Clock::now();
  // The drive topic keeps the server's last word: a refusal may be an old one
  // (an earlier run of this agent id). It counts once no grant followed it.
  std::optional<Clock::time_point> refused_at;
  std::string refusal;
  while (!stop && Clock::now() < deadline) {
    for (const auto& d : drive_.take()) {
      if (d.robot_id != robot.robot_id) continue;
      if (d.agent_id == config_.id) {
        drive_since_ = d.step;
        log_->info("driving {} ({}) served by {} from step {}", robot.robot_id, robot.kind, robot.sim_id, d.step);
        return;
      }
      if (!config_.take_over && d.refused_agent == config_.id && d.refusal != DriveRefusal::none) {
        if (!refused_at) refused_at = Clock::now();
        refusal = d.message;
      }
    }
    if (refused_at && Clock::now() - *refused_at > 1500ms) throw AgentError(refusal);
    // The server may not have seen us yet (discovery is asymmetric): ask again.
    if (Clock::now() - last_request > 1s) {
      request_attach();
      last_request = Clock::now();
    }
    signal_->wait(50ms);
    keep_alive();
  }
  if (!stop) throw AgentError("the server of robot " + robot.robot_id + " did not answer the attach request");
}

// Every frame we write must reach the server and the loggers: wait until they
// see our writers; and we must see the server's sensor writer (discovery is
// asymmetric), else its first frame waits for a resend.
void Agent::wait_for_readers(const std::atomic<bool>& stop) {
  const auto deadline = Clock::now() + config_.attach_timeout;
  while (!stop && (motors_.matched_readers() < 1 + config_.loggers || internals_.matched_readers() < config_.loggers ||
                   sensors_.matched_writers() < 1)) {
    if (Clock::now() > deadline)
      throw AgentError("the motor topic of " + robot_.robot_id + " has " + std::to_string(motors_.matched_readers()) +
                       " readers, expected the server and " + std::to_string(config_.loggers) + " logger(s)");
    std::this_thread::sleep_for(5ms);
    keep_alive();
  }
}

// Follows the robot's drive state: taken over by another agent -> stop;
// freed (its server restarted, or lost us) -> ask again; granted anew (a new
// server counts steps from 0) -> answer from that step on.
bool Agent::still_driving() {
  for (const auto& d : drive_.take()) {
    if (d.robot_id != robot_.robot_id) continue;
    if (d.agent_id == config_.id) {
      drive_since_ = d.step;
      if (reattaching_) log_->info("driving {} again from step {}", robot_.robot_id, d.step);
      reattaching_ = false;
    } else if (d.agent_id.empty()) {
      for (const auto& desc : robots_.take())
        if (desc.robot_id == robot_.robot_id &&
            (desc.sensor_names.size() != robot_.sensor_names.size() ||
             desc.motor_names.size() != robot_.motor_names.size())) {
          stop_reason_ = StopReason::robot_changed;
          stop_text_ = "robot " + robot_.robot_id + " now has " + std::to_string(desc.sensor_names.size()) +
                         " sensors and " + std::to_string(desc.motor_names.size()) +
                         " motors; this controller was made for " + std::to_string(robot_.sensor_names.size()) +
                         " and " + std::to_string(robot_.motor_names.size()) + " (start a new agent)";
          return false;
        }
      ask_again("robot " + robot_.robot_id + " was freed by its server");
    } else {
      stop_reason_ = StopReason::taken_over;
      stop_text_ = "robot " + robot_.robot_id + " was taken over by " + d.agent_id;
      return false;
    }
  }
  return true;
}

// Our thread, without step_mutex_. The motor writer's liveliness is asserted by hand (qos::motors):
// every answer asserts it, and this between answers (the server paused, waiting for a logger, not
// started yet), four times per lease. So it is our thread that keeps us alive for the server: an
// agent that hangs is let go as one that died.
void Agent::keep_alive() {
  if (!motors_ || Clock::now() - alive_said_at_ < qos::kDriverLease / 4) return;
  motors_.assert_liveliness();
  alive_said_at_ = Clock::now();
}

// Caller holds step_mutex_. Asks to drive the robot again and answers nothing until granted.
void Agent::ask_again(const std::string& why) {
  log_->warn("{}; asking to drive it again", why);
  config_.take_over = false;
  reattaching_ = true;
  request_attach();
  asked_at_ = Clock::now();
}

// Caller holds step_mutex_; on either thread. A sleep longer than the lease of our motor writer
// (SIGSTOP and SIGCONT, a suspended machine) has made the server declare us lost and free the
// robot: frames from before we woke are not ours to answer. Our thread asks again (the handler
// writes nothing but motors). If the server slept too (one machine), it confirms at once.
void Agent::notice_sleep() {
  std::chrono::milliseconds slept{0};
  if (!SleepWatch::process().slept_since(sleeps_seen_, qos::kDriverLease, slept)) return;
  reattaching_ = true;
  ask_pending_ = true;
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.1f", static_cast<double>(slept.count()) / 1000.0);
  asleep_text_ = "this process did not run for " + std::string(seconds) +
                 " s (stopped, or its machine suspended), longer than the " +
                 std::to_string(qos::kDriverLease.count()) + " ms lease of its motors: its server has let robot " +
                 robot_.robot_id + " go";
  signal_->notify();
}

// The newest pose of our robot becomes the reward for the following steps.
void Agent::take_poses() {
  if (!reads_poses_) return;
  pose_inbox_.clear();
  poses_.take(pose_inbox_);
  if (pose_inbox_.empty()) return;
  const RobotPose& p = pose_inbox_.back();
  ctrl::PoseSample sample;
  sample.step = p.step;
  for (int i = 0; i < 3; ++i) sample.position[i] = p.position[i];
  for (int i = 0; i < 4; ++i) sample.orientation[i] = p.orientation[i];
  for (int i = 0; i < 3; ++i) sample.linear_velocity[i] = p.linear_velocity[i];
  std::lock_guard<std::mutex> lock(step_mutex_);
  core_->on_pose(sample);
}

// Also notices a new incarnation of the server (another pid or host): it
// counts steps from 0 again, so our memory of answered steps is void.
bool Agent::sim_stopped() {
  std::vector<NodeStatus> news;
  {
    std::lock_guard<std::mutex> lock(nodes_mutex_);
    for (auto& [id, server] : servers_)
      if (server.unread) {
        news.push_back(server.status);
        server.unread = false;
      }
  }
  for (const auto& n : news) {
    if ((n.role != NodeRole::sim && n.role != NodeRole::bridge) || n.node_id != robot_.sim_id) continue;
    const std::string incarnation = n.host + ":" + std::to_string(n.pid);
    if (!sim_incarnation_.empty() && incarnation != sim_incarnation_) {
      log_->info("server {} restarted ({} -> {}); answering its steps from the start", n.node_id,
                   sim_incarnation_, incarnation);
      answered_any_ = false;
    }
    sim_incarnation_ = incarnation;
    if (n.state == NodeState::stopped && config_.exit_with_sim) {
      stop_reason_ = StopReason::sim_stopped;
      stop_text_ = "simulation " + n.node_id + " stopped after " + std::to_string(n.step) + " steps";
      return true;
    }
  }
  return false;
}

// On the middleware's thread (the sensor reader's Signal handler), the only
// thread that ever takes from the sensor reader: Fast DDS calls it holding
// the reader's locks, and a take from another thread meanwhile can deadlock
// inside Fast DDS (seen). Until the agent is ready it leaves the frames in the
// reader; the next arrival (the server resends an unanswered frame every
// 0.1 s) finds them.
void Agent::on_sensors() {
  if (!answering_) return;
  std::lock_guard<std::mutex> lock(step_mutex_);
  notice_sleep();
  inbox_.clear();
  sensors_.take(inbox_);
  if (reattaching_) return;  // not ours until the server grants the robot again (it resends then)
  if (!robot_.lockstep && inbox_.size() > 1) inbox_.erase(inbox_.begin(), inbox_.end() - 1);  // newest only
  for (const auto& frame : inbox_) answer(frame);
  if (!finish_pending_) return;
  if (!config_.learn_in_handler) {
    signal_->notify();  // our thread learns and publishes the internals
    return;
  }
  learn_pending();  // a small frame, written as the motors are
  for (std::size_t i = 0; i < internals_count_; ++i) internals_.write(internals_out_[i]);
  internals_count_ = 0;
}

// Caller holds step_mutex_.
void Agent::answer(const SensorFrame& frame) {
  if (answered_any_ && frame.step == last_answer_.step) {
    motors_.write(last_answer_);  // the server resent the frame: same answer, no second learning step
    return;
  }
  if (answered_any_ && frame.step < last_answer_.step) return;  // stale
  if (frame.step < drive_since_) return;                        // from before we drove it
  if (frame.values.size() != static_cast<std::size_t>(x_.size())) {
    log_->warn("sensor frame of {} has {} values, the robot announced {}; ignored", frame.robot_id,
               frame.values.size(), x_.size());
    return;
  }
  learn_pending();  // the previous step's learning comes first
  for (Eigen::Index i = 0; i < x_.size(); ++i) x_[i] = frame.values[static_cast<std::size_t>(i)];
  // The motors go out before the controller learns: the server steps its
  // physics while we learn and publish the internals (bit-identical to step()).
  core_->act(x_, y_);
  last_answer_.step = frame.step;
  last_answer_.incarnation = frame.incarnation;  // the server's start it answers (a logger tells a restart by it)
  last_answer_.values.assign(y_.data(), y_.data() + y_.size());
  motors_.write(last_answer_);
  answered_any_ = true;
  ++steps_;
  last_sim_time_ = frame.sim_time;
  finish_pending_ = true;
  pending_step_ = frame.step;
  pending_time_ = frame.sim_time;
  pending_incarnation_ = frame.incarnation;
}

// Caller holds step_mutex_: the learning half of the step acted on last; its
// internals are queued for publish().
void Agent::learn_pending() {
  if (!finish_pending_) return;
  finish_pending_ = false;
  core_->finish_step();
  progress_step_ = pending_step_ + 1;
  if (core_->internals_interval <= 0 || pending_step_ % static_cast<uint64_t>(core_->internals_interval) != 0) return;
  core_->internals(internals_values_);
  if (internals_out_.size() <= internals_count_) internals_out_.push_back(internals_frame_);
  InternalsFrame& f = internals_out_[internals_count_++];
  f.agent_id = config_.id;
  f.step = pending_step_;
  f.sim_time = pending_time_;
  f.incarnation = pending_incarnation_;
  f.values.assign(internals_values_.data(), internals_values_.data() + internals_values_.size());
}

// Our thread: learn what is pending, then write the queued internals without
// the lock. Returns whether a step was learned or published.
bool Agent::publish() {
  std::size_t count = 0;
  uint64_t progress = 0;
  {
    std::unique_lock<std::mutex> lock(step_mutex_);
    if (!finish_pending_ && internals_count_ == 0) {
      if (!config_.learn_in_handler) return false;
      progress = progress_step_;  // learned in the handler: only the step to report
      lock.unlock();
      if (progress > 0) status_.progress(progress);
      return false;
    }
    learn_pending();
    std::swap(internals_out_, internals_writing_);
    count = internals_count_;
    internals_count_ = 0;
    progress = progress_step_;
  }
  for (std::size_t i = 0; i < count; ++i) internals_.write(internals_writing_[i]);
  if (progress > 0) status_.progress(progress);
  return true;
}

void Agent::run(const std::atomic<bool>& stop) {
  robot_ = find_robot(stop);
  if (stop) return;
  // By kind or any: two agents may choose the same free robot at once; the one
  // refused tries the next free one.
  while (config_.robot_id.empty() && !config_.take_over) {
    try {
      attach(robot_, stop);
      break;
    } catch (const AgentError& e) {
      log_->info("{}; trying another robot", e.what());
      refused_robots_.insert(robot_.robot_id);
      robot_ = find_robot(stop);
      if (stop) return;
    }
  }
  const bool attached_already = config_.robot_id.empty() && !config_.take_over;
  core_->init(static_cast<int>(robot_.sensor_names.size()), static_cast<int>(robot_.motor_names.size()));
  x_.setZero(static_cast<Eigen::Index>(robot_.sensor_names.size()));
  y_.setZero(static_cast<Eigen::Index>(robot_.motor_names.size()));
  internals_values_.setZero(core_->internal_count());

  // The handler is there before the reader, so every arrival runs it (it
  // answers once answering_ is set); it goes before the members it uses.
  sensor_signal_ = std::make_shared<dds::Signal>();
  struct HandlerGuard {
    dds::Signal& signal;
    ~HandlerGuard() { signal.set_handler(nullptr); }
  } guard{*sensor_signal_};
  sensor_signal_->set_handler([this] { on_sensors(); });
  sensors_ =
      participant_.create_reader<SensorFrame>(topic::sensors(robot_.robot_id), qos::frame_reader(), sensor_signal_);
  // The lease lets the server notice within half a second that we died (SIGKILL included) or went silent.
  motors_ = participant_.create_writer<MotorFrame>(topic::motors(robot_.robot_id), qos::motors());
  internals_ = participant_.create_writer<InternalsFrame>(topic::internals(config_.id),
                                                         qos::frames(static_cast<std::size_t>(core_->internal_count())));
  if (core_->has_reward()) {
    // read on our thread (never in the sensor handler), woken by the agent's signal
    poses_ = participant_.create_reader<RobotPose>(topic::pose(robot_.robot_id), qos::frame_reader(), signal_);
    reads_poses_ = true;
    if (robot_.pose_interval == 0)
      log_->warn("robot {} publishes no pose (pose_interval 0): the reward stays 0", robot_.robot_id);
  }
  last_answer_.robot_id = robot_.robot_id;
  last_answer_.agent_id = config_.id;
  internals_frame_.agent_id = config_.id;
  internals_description_.write(InternalsDescription{config_.id, robot_.robot_id, core_->controller().kind(),
                                                    core_->internal_names(),
                                                    static_cast<uint32_t>(core_->internals_interval)});
  ParameterServer::Handlers handlers;
  handlers.list = [this] { return parameters(); };
  handlers.set = [this](const std::string& name, double value) { core_->set(name, value); };
  handlers.store = [this](const std::string& path) { core_->store_file(path); };
  handlers.load = [this](const std::string& path) { core_->restore_file(path); };
  handlers.step = [this] { return last_answer_.step; };
  handlers.sim_time = [this] { return last_sim_time_; };
  params_ = std::make_unique<ParameterServer>(participant_, config_.id, std::move(handlers), signal_);
  status_.set_robot(robot_.robot_id);

  if (!attached_already) attach(robot_, stop);
  wait_for_readers(stop);
  answering_ = true;  // before we say running: the server's first frame follows that
  status_.set_state(NodeState::running);

  // From here frames are answered as they arrive (on_sensors, on the middleware's thread).

  auto last_housekeeping = Clock::now();
  while (!stop) {
    signal_->wait(100ms);
    keep_alive();
    take_poses();
    const bool stepping = publish();
    // Parameters, drive state, the server's status: every 5 ms while frames
    // come, at once otherwise. Under the lock (they touch the controller and
    // the answer state); what they write is small and rare.
    if (!stepping || Clock::now() - last_housekeeping > 5ms) {
      std::lock_guard<std::mutex> lock(step_mutex_);
      notice_sleep();
      if (ask_pending_) {
        ask_pending_ = false;
        publish_event("agent_slept", asleep_text_);
        ask_again(asleep_text_);
      } else if (reattaching_ && Clock::now() - asked_at_ > 1s) {
        request_attach();  // the server may not have heard us yet
        asked_at_ = Clock::now();
      }
      params_->poll();
      if (!still_driving()) break;
      if (sim_stopped()) break;
      last_housekeeping = Clock::now();
    }
  }
  sensor_signal_->set_handler(nullptr);
  publish();  // the last step's learning and internals
  if (!stop_text_.empty()) log_->info("{}; {} steps answered", stop_text_, steps_);
  if (stop_reason_ != StopReason::taken_over && stop_reason_ != StopReason::robot_changed)
    attach_.write(AttachRequest{config_.id, robot_.robot_id, "", false, true});  // let the robot go
  status_.set_state(NodeState::stopped);
  motors_.wait_for_acks(2s);
  internals_.wait_for_acks(2s);
  status_.wait_for_acks(1s);
}

}  // namespace lpz::agent
