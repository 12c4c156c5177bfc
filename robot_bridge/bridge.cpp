// SPDX-License-Identifier: MIT
#include "bridge.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "lpz/ecb/serial_port.hpp"

namespace lpz::bridge {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

std::chrono::milliseconds to_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(std::llround(seconds * 1000.0)));
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : " ") + n;
  return out;
}

// What is wrong with one key's value, or "" when it is fine. Shared by the YAML and the command line.
std::string problem_with(const BridgeConfig& c, const std::string& key) {
  auto bad_id = [](const std::string& id, const std::string& what) -> std::string {
    try {
      validate_id(id, what);
      return "";
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  };
  if (key == "id") return bad_id(c.id, "bridge id");
  if (key == "robot_id") return bad_id(c.robot_id, "robot id");
  if (key == "kind" && c.kind.empty()) return "the robot kind must not be empty";
  if (key == "device" && c.device.empty())
    return "no serial device: give bridge.device in the file or --device (e.g. /dev/ttyUSB0, or ecb_emu's --pty-link)";
  if (key == "baud" && !ecb::SerialPort::isSupportedBaud(c.baud))
    return "unsupported baud rate " + std::to_string(c.baud) +
           " (standard rates 9600..2000000, e.g. 38400, 57600, 115200)";
  if (key == "cycle" && !(c.cycle >= 0 && c.cycle <= 10))
    return "the cycle period must be 0..10 seconds (0 = as fast as the board answers)";
  if (key == "motor_timeout" && !(c.motor_timeout > 0)) return "must be > 0 seconds";
  if (key == "connect_timeout" && !(c.connect_timeout > 0)) return "must be > 0 seconds";
  if (key == "handshake_timeout" && !(c.handshake_timeout > 0)) return "must be > 0 seconds";
  if (key == "read_timeout" && !(c.read_timeout >= 0)) return "must be >= 0 seconds (0 = derived from the cycle)";
  if (key == "retries" && (c.retries < 0 || c.retries > 10)) return "must be 0..10";
  if (key == "report_interval" && !(c.report_interval > 0)) return "must be > 0 seconds";
  return "";
}

const std::vector<std::string> kKeys = {"id",           "robot_id",        "kind",
                                        "device",       "baud",            "cycle",
                                        "motor_timeout", "connect_timeout", "handshake_timeout",
                                        "read_timeout", "retries",         "report_interval"};

NodeStatus initial_status(const BridgeConfig& c) {
  NodeStatus s;
  s.node_id = c.id;
  s.role = NodeRole::bridge;
  s.state = NodeState::starting;
  s.robot_id = c.robot_id;
  return s;
}

}  // namespace

BridgeConfig BridgeConfig::from_yaml(const config::Node& s) {
  s.expect_only(kKeys);
  BridgeConfig c;
  c.id = s.get<std::string>("id", c.id);
  c.robot_id = s.get<std::string>("robot_id", c.robot_id);
  c.kind = s.get<std::string>("kind", c.kind);
  c.device = s.get<std::string>("device", c.device);
  c.baud = s.get<int>("baud", c.baud);
  c.cycle = s.get<double>("cycle", c.cycle);
  c.motor_timeout = s.get<double>("motor_timeout", c.motor_timeout);
  c.connect_timeout = s.get<double>("connect_timeout", c.connect_timeout);
  c.handshake_timeout = s.get<double>("handshake_timeout", c.handshake_timeout);
  c.read_timeout = s.get<double>("read_timeout", c.read_timeout);
  c.retries = s.get<int>("retries", c.retries);
  c.report_interval = s.get<double>("report_interval", c.report_interval);
  for (const auto& key : kKeys) {
    const std::string problem = problem_with(c, key);
    if (!problem.empty() && s.has(key)) s[key].fail(problem);
  }
  return c;
}

void BridgeConfig::check() const {
  for (const auto& key : kKeys) {
    const std::string problem = problem_with(*this, key);
    if (!problem.empty()) throw std::invalid_argument("bridge." + key + ": " + problem);
  }
}

ecb::LinkOptions BridgeConfig::link_options() const {
  ecb::LinkOptions o;
  // A reply takes ~5 ms at 38400 baud, more on a loaded host; one that is late by a cycle is still
  // better than a retry. Unpaced, there is no cycle to keep: the link's own default.
  if (read_timeout > 0)
    o.read_timeout = to_ms(read_timeout);
  else if (cycle > 0)
    o.read_timeout = std::clamp(to_ms(2 * cycle), 20ms, 80ms);
  o.retries = retries;
  o.handshake_timeout = to_ms(handshake_timeout);
  return o;
}

CyclePacer::CyclePacer(double period_seconds)
    : period_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_seconds))) {}

void CyclePacer::start(Clock::time_point now) {
  origin_ = now;
  ticks_ = 0;
}

void CyclePacer::wait() {
  if (period_.count() == 0) return;
  ++ticks_;
  const auto target = origin_ + period_ * static_cast<Clock::rep>(ticks_);
  const auto now = Clock::now();
  if (now > target + period_) {
    ++overruns_;
    start(now);
    return;
  }
  std::this_thread::sleep_until(target);
}

RobotBridge::RobotBridge(dds::Participant& participant, BridgeConfig config, std::unique_ptr<ecb::ByteStream> device)
    : config_(std::move(config)),
      link_(std::move(device), config_.link_options()),
      watchdog_(to_ms(config_.motor_timeout)),
      pacer_(config_.cycle),
      signal_(std::make_shared<dds::Signal>()),
      descriptions_(participant.create_writer<RobotDescription>(topic::kRobots, qos::description())),
      drive_(participant.create_writer<DriveStatus>(topic::kDrive, qos::description())),
      events_(participant.create_writer<Event>(topic::kEvents, qos::events())),
      sensors_(participant.create_writer<SensorFrame>(topic::sensors(config_.robot_id), qos::frames())),
      motors_(participant.create_reader<MotorFrame>(topic::motors(config_.robot_id), qos::motor_reader(), signal_)),
      attach_requests_(participant.create_reader<AttachRequest>(topic::kAttach, qos::description(), signal_)),
      nodes_(participant.create_reader<NodeStatus>(topic::kNodes, qos::status(), signal_)),
      status_(participant, initial_status(config_)),
      arbiter_(config_.robot_id, config_.kind, incarnation_) {
  frame_.robot_id = config_.robot_id;
  frame_.incarnation = incarnation_;
}

RobotBridge::~RobotBridge() = default;

void RobotBridge::connect() {
  const auto deadline = Clock::now() + std::chrono::duration<double>(config_.connect_timeout);
  while (!link_.start()) {
    if (Clock::now() >= deadline) {
      const std::string why = link_.lastError();
      if (link_.lastFailure() == ecb::LinkFailure::no_dimension)
        throw RunError("the board on " + config_.device + " did not answer RESET with DIMENSION within " +
                       std::to_string(config_.handshake_timeout) + " s. Is the baud rate right (" +
                       std::to_string(config_.baud) + ") and the ECB firmware running?");
      throw RunError("cannot open the board's serial device: " + why +
                     ". Is the board plugged in (or ecb_emu running with --pty-link " + config_.device + ")?");
    }
    std::this_thread::sleep_for(100ms);
  }
  spdlog::info("board on {} ({} baud): {}", config_.device, config_.baud, toString(link_.counters()));
}

void RobotBridge::run(const std::atomic<bool>& stop) {
  publish_description();
  drive_.write(arbiter_.status(config_.id, drive::Decision{}));
  status_.set_state(NodeState::running);
  spdlog::info("running: cycle {} ms, motor timeout {} ms, {}", config_.cycle * 1000, config_.motor_timeout * 1000,
               config_.steps ? std::to_string(config_.steps) + " steps" : "until stopped");
  run_start_ = Clock::now();
  last_report_ = run_start_;
  pacer_.start(run_start_);
  while (!stop && (config_.steps == 0 || step_ < config_.steps)) {
    const auto now = Clock::now();
    handle_attach_requests();
    take_motors(now);
    const std::vector<double> motors = guard_motors(now);  // before a release, so the stop names the agent
    release_gone_driver();
    exchange(motors);
    report_link(Clock::now(), false);
    pacer_.wait();
  }
  link_.stop();  // MOTOR_STOP: the servos go neutral when the bridge ends
  const double wall = elapsed();
  const std::string summary = fmt::format(
      "{} steps in {:.3f} s ({:.1f} steps/s), answers applied {} times, mean age {:.2f} steps, {} motor stops, "
      "{} overruns",
      step_, wall, wall > 0 ? static_cast<double>(step_) / wall : 0.0, lag_count_,
      lag_count_ ? static_cast<double>(lag_sum_) / static_cast<double>(lag_count_) : 0.0, stops_, pacer_.overruns());
  spdlog::info("done: {}", summary);
  spdlog::info("link: {}", toString(link_.counters()));
  report_link(Clock::now(), true);
  publish_event("run_end", summary);
  status_.progress(step_);
  status_.set_state(NodeState::stopped);
  // Let readers (the logger above all) receive everything before we leave.
  sensors_.wait_for_acks(3s);
  events_.wait_for_acks(1s);
  status_.wait_for_acks(1s);
}

// ---- DDS side ------------------------------------------------------------------------------------------

// The rules of every server of robots (drive::DriveArbiter): a free robot is attached, a repeated request
// confirmed, a driven one refused unless take-over; detach frees it.
void RobotBridge::handle_attach_requests() {
  for (const auto& req : attach_requests_.take())
    if (arbiter_.addressed_by(req)) apply(arbiter_.request(req, step_));
}

void RobotBridge::apply(const drive::Decision& d, const std::string& message) {
  if (!d) return;
  const std::string text = message.empty() ? drive::describe(d, config_.robot_id) : message;
  if (d.driver_changed()) {
    // Zeros until the new driver answers; it has motor_timeout for its first answer before it counts as silent.
    watchdog_ = ecb::MotorWatchdog(to_ms(config_.motor_timeout));
    if (arbiter_.driven())
      watchdog_.update(std::vector<double>(static_cast<std::size_t>(link_.dimension().motors), 0.0), Clock::now());
    answer_step_ = step_;
    stop_for_ = d.change == drive::Change::lost ? d.agent : "";
  }
  drive_.write(arbiter_.status(config_.id, d, text));
  if (const char* kind = drive::event_kind(d.change)) publish_event(kind, text);
  if (d.change == drive::Change::refused)
    spdlog::warn("{}", text);
  else if (!text.empty())
    spdlog::info("{}", text);
}

// Free-running: of the frames that arrived, the newest answer of the driver counts.
void RobotBridge::take_motors(Clock::time_point now) {
  inbox_.clear();
  motors_.take(inbox_);
  const MotorFrame* newest = nullptr;
  for (const auto& m : inbox_) {
    if (!arbiter_.from_driver(m.agent_id)) {
      if (arbiter_.foreign_frames() == 1)
        spdlog::warn("robot {}: ignoring motors from {}, which does not drive it", config_.robot_id, m.agent_id);
      continue;
    }
    if (m.values.size() != description_.motor_names.size()) {
      if (malformed_frames_++ == 0)
        spdlog::warn("robot {}: motor frame of {} has {} values, the board has {} motors; ignored", config_.robot_id,
                     m.agent_id, m.values.size(), description_.motor_names.size());
      continue;
    }
    newest = &m;
  }
  if (!newest) return;
  watchdog_.update(newest->values, now);
  answer_step_ = newest->step;
}

// A killed agent never detaches: its motor writer's liveliness ends (drive::DriveArbiter::motor_writers)
// and the robot is freed as lost, so that any agent may attach again. One that stopped is let go too.
void RobotBridge::release_gone_driver() {
  for (const auto& n : nodes_.take())
    if (n.state == NodeState::stopped) apply(arbiter_.node_stopped(n.node_id, step_));
  apply(arbiter_.motor_writers(motors_.alive_writers(), motors_.matched_writers(), step_));
}

void RobotBridge::publish_description() {
  const ecb::Dimension& d = link_.dimension();
  description_ = RobotDescription{};
  description_.robot_id = config_.robot_id;
  description_.kind = config_.kind;
  description_.sim_id = config_.id;
  description_.world = "real";
  description_.sensor_names = d.sensor_names;
  description_.motor_names = d.motor_names;
  description_.step_size = config_.cycle;
  description_.control_interval = 1;
  description_.lockstep = false;  // real time: the bridge never waits for an answer
  descriptions_.write(description_);
  described_generation_ = link_.dimensionGeneration();
  const std::string text = "robot " + config_.robot_id + " (" + config_.kind + ") on " + config_.device + ": " +
                           std::to_string(d.motors) + " motors (" + join(d.motor_names) + "), " +
                           std::to_string(d.sensors) + " sensors (" + join(d.sensor_names) + ")";
  spdlog::info("serving {}", text);
  publish_event("description", text);
}

void RobotBridge::publish_event(const std::string& kind, const std::string& text) {
  events_.write(Event{config_.id, step_, elapsed(), kind, text, "", incarnation_});
}

double RobotBridge::elapsed() const {
  if (run_start_ == Clock::time_point{}) return 0.0;
  return std::chrono::duration<double>(Clock::now() - run_start_).count();
}

// ---- board side ----------------------------------------------------------------------------------------

// Zero motors and one MOTOR_STOP while nobody drives the robot or its driver is silent; MOTOR_START when
// the driver answers again.
std::vector<double> RobotBridge::guard_motors(Clock::time_point now) {
  const std::size_t count = static_cast<std::size_t>(link_.dimension().motors);
  const bool silent = !arbiter_.driven() || watchdog_.expired(now);
  if (!link_.ready()) return std::vector<double>(count, 0.0);
  if (silent && !board_stopped_) {
    if (link_.stopMotors()) {
      board_stopped_ = true;
      // The driver is silent, or it died before it was (its motors end with it).
      const std::string& agent = arbiter_.driven() ? arbiter_.driver() : stop_for_;
      if (!agent.empty()) {
        ++stops_;
        const std::string text =
            "agent " + agent +
            (arbiter_.driven() ? " silent for more than " +
                                     std::to_string(static_cast<int>(config_.motor_timeout * 1000)) + " ms"
                               : " is gone") +
            ": zero motors and MOTOR_STOP for " + config_.robot_id;
        spdlog::warn("{}", text);
        publish_event("motor_stop", text);
      }
      stop_for_.clear();
    }
  } else if (!silent && (board_stopped_ || now - last_motor_start_ > 1s)) {
    // MOTOR_START has no reply, so a noisy line may eat it unnoticed: repeat it once a second (7 bytes).
    if (link_.startMotors()) {
      if (board_stopped_) publish_event("motor_start", "agent " + arbiter_.driver() + " answers: MOTOR_START");
      board_stopped_ = false;
      last_motor_start_ = now;
    }
  }
  if (silent) return std::vector<double>(count, 0.0);
  lag_sum_ += step_ - std::min(step_, answer_step_);
  ++lag_count_;
  return watchdog_.motorsFor(count, now);
}

void RobotBridge::exchange(const std::vector<double>& motors) {
  const ecb::CycleResult result = link_.cycle(motors);
  follow_dimension();
  note_link_state(link_.ready());
  if (result.status != ecb::CycleStatus::Ok) return;
  frame_.step = step_;
  frame_.sim_time = elapsed();
  frame_.values = result.sensors;
  sensors_.write(frame_);
  ++step_;
  status_.progress(step_);
}

// Every handshake (a reconnect, a replaced board) resets the board: MOTOR_STOP is cleared, and the
// dimensions may differ. Then the description is republished, and an agent sized for the old board
// is let go (it stops; started again it fits the new one).
void RobotBridge::follow_dimension() {
  if (link_.dimensionGeneration() == described_generation_) return;
  board_stopped_ = false;
  described_generation_ = link_.dimensionGeneration();
  const ecb::Dimension& d = link_.dimension();
  if (d.motor_names == description_.motor_names && d.sensor_names == description_.sensor_names) return;
  publish_description();
  if (!arbiter_.driven()) return;
  const std::string text = "robot " + config_.robot_id + " now has " + std::to_string(d.motors) + " motors and " +
                           std::to_string(d.sensors) + " sensors: agent " + arbiter_.driver() +
                           " detached, attach again";
  apply(arbiter_.release(step_), text);
}

void RobotBridge::note_link_state(bool up) {
  if (up == link_up_) return;
  link_up_ = up;
  const std::string text = up ? "link to " + config_.device + " up again at step " + std::to_string(step_) + ": " +
                                    toString(link_.counters())
                              : "link to " + config_.device + " lost at step " + std::to_string(step_) + ": " +
                                    link_.lastError();
  if (up)
    spdlog::info("{}", text);
  else
    spdlog::warn("{}", text);
  publish_event(up ? "link_up" : "link_down", text);
  status_.set_detail(text);  // publishes now, with the last step before the loss
}

void RobotBridge::report_link(Clock::time_point now, bool force) {
  if (!force && now - last_report_ < std::chrono::duration<double>(config_.report_interval)) return;
  last_report_ = now;
  const std::string text = std::string(link_up_ ? "up" : "down") + " step=" + std::to_string(step_) + " " +
                           toString(link_.counters()) + " motor_stops=" + std::to_string(stops_) +
                           " foreign_motor_frames=" + std::to_string(arbiter_.foreign_frames()) +
                           " malformed_motor_frames=" + std::to_string(malformed_frames_) +
                           " overruns=" + std::to_string(pacer_.overruns());
  publish_event("link", text);
  status_.set_detail(text);
  spdlog::debug("link {}", text);
}

}  // namespace lpz::bridge
