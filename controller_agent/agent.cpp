#include "agent.hpp"

#include <spdlog/spdlog.h>

#include <thread>

namespace lpz::agent {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

Agent::Agent(dds::Participant& participant, AgentConfig config, std::unique_ptr<ctrl::AgentCore> core)
    : participant_(participant),
      config_(std::move(config)),
      core_(std::move(core)),
      signal_(std::make_shared<dds::Signal>()),
      robots_(participant.create_reader<RobotDescription>(topic::kRobots, qos::description(), signal_)),
      drive_(participant.create_reader<DriveStatus>(topic::kDrive, qos::description(), signal_)),
      nodes_(participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), signal_)),
      attach_(participant.create_writer<AttachRequest>(topic::kAttach, qos::description())),
      internals_description_(participant.create_writer<InternalsDescription>(topic::kAgents, qos::description())),
      parameters_(participant.create_writer<ParameterState>(topic::kParameters, qos::description())),
      events_(participant.create_writer<Event>(topic::kEvents, qos::events())),
      status_(participant, NodeStatus{config_.id, NodeRole::agent, NodeState::starting, "", "", 0, "",
                                      config_.robot_id, 0, 0, ""}) {
  core_->on_event = [this](const std::string& text) {
    spdlog::warn("{}", text);
    publish_event("controller", text);
  };
}

Agent::~Agent() = default;

void Agent::publish_event(const std::string& kind, const std::string& text) {
  events_.write(Event{config_.id, steps_, 0.0, kind, text});
}

RobotDescription Agent::find_robot(const std::atomic<bool>& stop) {
  const auto deadline = Clock::now() + config_.attach_timeout;
  std::vector<RobotDescription> seen;
  while (!stop && Clock::now() < deadline) {
    robots_.take(seen);
    for (const auto& d : seen) {
      if (!config_.robot_id.empty() && d.robot_id != config_.robot_id) continue;
      if (!config_.robot_kind.empty() && d.kind != config_.robot_kind) continue;
      return d;
    }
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
                   "). Is the sim_server running with the same domain and network profile?");
}

void Agent::attach(const RobotDescription& robot, const std::atomic<bool>& stop) {
  attach_.write(AttachRequest{config_.id, robot.robot_id, "", config_.take_over, false});
  const auto deadline = Clock::now() + config_.attach_timeout;
  auto last_request = Clock::now();
  while (!stop && Clock::now() < deadline) {
    for (const auto& d : drive_.take()) {
      if (d.robot_id != robot.robot_id) continue;
      if (d.agent_id == config_.id) {
        drive_since_ = d.step;
        spdlog::info("driving {} ({}) served by {} from step {}", robot.robot_id, robot.kind, robot.sim_id, d.step);
        return;
      }
      if (d.message.rfind("refused agent " + config_.id + ":", 0) == 0) throw AgentError(d.message);
    }
    // The server may not have seen us yet (discovery is asymmetric): ask again.
    if (Clock::now() - last_request > 1s) {
      attach_.write(AttachRequest{config_.id, robot.robot_id, "", config_.take_over, false});
      last_request = Clock::now();
    }
    signal_->wait(50ms);
  }
  if (!stop) throw AgentError("the server of robot " + robot.robot_id + " did not answer the attach request");
}

// Every frame we write must reach the server and the loggers: wait until they see our writers.
void Agent::wait_for_readers(const std::atomic<bool>& stop) {
  const auto deadline = Clock::now() + config_.attach_timeout;
  while (!stop && (motors_.matched_readers() < 1 + config_.loggers || internals_.matched_readers() < config_.loggers)) {
    if (Clock::now() > deadline)
      throw AgentError("the motor topic of " + robot_.robot_id + " has " + std::to_string(motors_.matched_readers()) +
                       " readers, expected the server and " + std::to_string(config_.loggers) + " logger(s)");
    std::this_thread::sleep_for(5ms);
  }
}

bool Agent::still_driving() {
  for (const auto& d : drive_.take()) {
    if (d.robot_id != robot_.robot_id || d.agent_id == config_.id) continue;
    stop_reason_ = d.agent_id.empty() ? "robot " + robot_.robot_id + " was freed"
                                      : "robot " + robot_.robot_id + " was taken over by " + d.agent_id;
    return false;
  }
  return true;
}

bool Agent::sim_stopped() {
  for (const auto& n : nodes_.take())
    if (n.role == NodeRole::sim && n.node_id == robot_.sim_id && n.state == NodeState::stopped) {
      stop_reason_ = "simulation " + n.node_id + " stopped after " + std::to_string(n.step) + " steps";
      return true;
    }
  return false;
}

void Agent::answer(const SensorFrame& frame) {
  if (answered_any_ && frame.step == last_answer_.step) {
    motors_.write(last_answer_);  // the server resent the frame: same answer, no second learning step
    return;
  }
  if (answered_any_ && frame.step < last_answer_.step) return;  // stale
  if (frame.step < drive_since_) return;                        // from before we drove it
  if (frame.values.size() != static_cast<std::size_t>(x_.size())) {
    spdlog::warn("sensor frame of {} has {} values, the robot announced {}; ignored", frame.robot_id,
                 frame.values.size(), x_.size());
    return;
  }
  for (Eigen::Index i = 0; i < x_.size(); ++i) x_[i] = frame.values[static_cast<std::size_t>(i)];
  core_->step(x_, y_);
  last_answer_.step = frame.step;
  last_answer_.values.assign(y_.data(), y_.data() + y_.size());
  motors_.write(last_answer_);
  answered_any_ = true;
  ++steps_;
  if (core_->internals_interval > 0 && frame.step % static_cast<uint64_t>(core_->internals_interval) == 0) {
    core_->internals(internals_values_);
    internals_frame_.step = frame.step;
    internals_frame_.sim_time = frame.sim_time;
    internals_frame_.values.assign(internals_values_.data(), internals_values_.data() + internals_values_.size());
    internals_.write(internals_frame_);
  }
  status_.progress(frame.step + 1);
}

void Agent::run(const std::atomic<bool>& stop) {
  robot_ = find_robot(stop);
  if (stop) return;
  core_->init(static_cast<int>(robot_.sensor_names.size()), static_cast<int>(robot_.motor_names.size()));
  x_.setZero(static_cast<Eigen::Index>(robot_.sensor_names.size()));
  y_.setZero(static_cast<Eigen::Index>(robot_.motor_names.size()));
  internals_values_.setZero(core_->internal_count());

  sensors_ = participant_.create_reader<SensorFrame>(topic::sensors(robot_.robot_id), qos::frame_reader(), signal_);
  motors_ = participant_.create_writer<MotorFrame>(topic::motors(robot_.robot_id), qos::frames());
  internals_ = participant_.create_writer<InternalsFrame>(topic::internals(config_.id),
                                                         qos::frames(static_cast<std::size_t>(core_->internal_count())));
  last_answer_.robot_id = robot_.robot_id;
  last_answer_.agent_id = config_.id;
  internals_frame_.agent_id = config_.id;
  internals_description_.write(InternalsDescription{config_.id, robot_.robot_id, core_->controller().kind(),
                                                    core_->internal_names(),
                                                    static_cast<uint32_t>(core_->internals_interval)});
  ParameterState params{config_.id, 0, {}};
  for (const auto& p : core_->parameters())
    params.parameters.push_back(Parameter{p.name, core_->get(p.name), p.min_value, p.max_value, p.help});
  parameters_.write(params);
  status_.set_robot(robot_.robot_id);

  attach(robot_, stop);
  wait_for_readers(stop);
  status_.set_state(NodeState::running);

  while (!stop) {
    signal_->wait(100ms);
    inbox_.clear();
    sensors_.take(inbox_);
    if (!robot_.lockstep && inbox_.size() > 1) inbox_.erase(inbox_.begin(), inbox_.end() - 1);  // newest only
    for (const auto& frame : inbox_) answer(frame);
    if (!still_driving()) break;
    if (config_.exit_with_sim && sim_stopped()) break;
  }
  if (!stop_reason_.empty()) spdlog::info("{}; {} steps answered", stop_reason_, steps_);
  if (stop_reason_.rfind("robot", 0) != 0)
    attach_.write(AttachRequest{config_.id, robot_.robot_id, "", false, true});  // let the robot go
  status_.set_state(NodeState::stopped);
  motors_.wait_for_acks(2s);
  internals_.wait_for_acks(2s);
}

}  // namespace lpz::agent
