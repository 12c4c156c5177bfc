// SPDX-License-Identifier: MIT
// Plain C++ mirrors of the IDL types in idl/lpzdds.idl, the topic names and
// the QoS of every topic. Code above the DDS adapters sees only these types;
// each adapter converts them to its vendor's generated types once per type.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lpz/dds/qos.hpp"

namespace lpz {

// Keys are limited to 11 characters so that they serialize into 16 bytes
// (see idl/lpzdds.idl for why that matters for Fast DDS <-> Cyclone interop).
inline constexpr std::size_t kMaxIdLength = 11;

// Throws std::invalid_argument naming `what` when `id` is empty, too long or
// holds characters other than [A-Za-z0-9_-].
void validate_id(std::string_view id, std::string_view what);

// A server's incarnation (SensorFrame::incarnation): a random number drawn once per process start,
// never 0, so that a restarted server's frames (whose steps begin at 0 again) are told from frames
// of the one before sent again.
uint64_t new_incarnation();

struct RobotDescription {
  std::string robot_id;
  std::string kind;
  std::string sim_id;
  std::string world;
  std::vector<std::string> sensor_names;
  std::vector<std::string> motor_names;
  double step_size = 0.01;
  uint32_t control_interval = 1;
  bool lockstep = true;
  uint32_t pose_interval = 0;
};

struct SensorFrame {
  std::string robot_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::vector<double> values;
  uint64_t incarnation = 0;  // which start of its server (see the IDL)
};

struct RobotPose {
  std::string robot_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::array<double, 3> position{};
  std::array<double, 4> orientation{0, 0, 0, 1};
  std::array<double, 3> linear_velocity{};
  std::array<double, 3> angular_velocity{};
  uint64_t incarnation = 0;
  // Channel names as recorded by the logger, in this order.
  static const std::vector<std::string>& channel_names();
  std::vector<double> values() const;
};

struct MotorFrame {
  std::string robot_id;
  std::string agent_id;
  uint64_t step = 0;
  std::vector<double> values;
  uint64_t incarnation = 0;  // of the SensorFrame it answers
};

// ---- the scene (see idl/lpzdds.idl) ----
enum class ShapeKind : int32_t { box, sphere, capsule, cylinder, plane };
// BodyShape::body of a shape that never moves: its position is in the world frame.
inline constexpr uint32_t kStaticBody = 0xFFFFFFFFu;
inline constexpr std::size_t kPoseValuesPerBody = 7;  // x, y, z, qx, qy, qz, qw

struct BodyShape {
  std::string name;
  ShapeKind shape = ShapeKind::box;
  std::array<double, 3> size{};
  std::array<double, 4> color{0.7, 0.7, 0.7, 1};
  uint32_t body = kStaticBody;
  std::array<double, 3> position{};
  std::array<double, 4> orientation{0, 0, 0, 1};
};

struct RaySensor {
  uint32_t channel = 0;
  uint32_t body = 0;
  std::array<double, 3> origin{};
  std::array<double, 3> direction{1, 0, 0};
  double range = 0;
};

struct RobotGeometry {
  std::string robot_id;
  std::string sim_id;
  std::string world;
  uint32_t body_count = 0;
  std::vector<BodyShape> shapes;
  std::vector<RaySensor> rays;
};

struct WorldGeometry {
  std::string sim_id;
  std::string world;
  uint32_t body_count = 0;
  std::vector<BodyShape> shapes;
  uint32_t terrain_columns = 0;
  uint32_t terrain_rows = 0;
  std::array<double, 2> terrain_size{};
  std::array<double, 3> terrain_position{};
  std::array<double, 4> terrain_color{0.5, 0.6, 0.4, 1};
  std::vector<double> terrain_heights;
};

struct BodyPoses {
  std::string owner_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::vector<double> poses;  // kPoseValuesPerBody per body
  uint64_t incarnation = 0;
};

struct InternalsDescription {
  std::string agent_id;
  std::string robot_id;
  std::string controller;
  std::vector<std::string> names;
  uint32_t interval = 1;
};

struct InternalsFrame {
  std::string agent_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::vector<double> values;  uint64_t incarnation = 0;  // of the SensorFrame of step `step`
};

struct Parameter {
  std::string name;
  double value = 0;
  double min_value = 0;
  double max_value = 0;
  std::string help;
};

struct ParameterState {
  std::string owner_id;
  uint64_t step = 0;
  std::vector<Parameter> parameters;
};

enum class ParameterOp : int32_t { list, get, set, store_state, load_state };

struct ParameterRequest {
  std::string target_id;
  std::string requester_id;
  uint32_t request_seq = 0;
  ParameterOp op = ParameterOp::list;
  std::string name;
  double value = 0;
  std::string path;
};

struct ParameterReply {
  std::string target_id;
  std::string requester_id;
  uint32_t request_seq = 0;
  bool ok = false;
  std::string message;
  std::vector<Parameter> parameters;
};

struct ParameterChange {
  std::string owner_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::string name;
  double old_value = 0;
  double new_value = 0;
  std::string changed_by;
};

enum class SimCommandKind : int32_t { pause, resume, step, reset, set_speed, quit };

struct SimCommand {
  std::string sim_id;
  std::string sender_id;
  uint32_t seq = 0;
  SimCommandKind kind = SimCommandKind::pause;
  double value = 0;
};

enum class NodeRole : int32_t { sim, agent, logger, bridge, tool };
enum class NodeState : int32_t { starting, running, paused, stopped };

struct NodeStatus {
  std::string node_id;
  NodeRole role = NodeRole::tool;
  NodeState state = NodeState::starting;
  std::string vendor;
  std::string host;
  int32_t pid = 0;
  std::string version;
  std::string robot_id;
  uint64_t step = 0;
  double rate_hz = 0;
  std::string detail;
  std::vector<std::string> ready_for;
  std::vector<std::string> ready_drivers;  // parallel to ready_for
  // Servers: joinings taken (see the IDL), by robot and the logger's incarnation.
  std::vector<std::string> joined_robots;
  std::vector<uint64_t> joined_loggers;  // parallel to joined_robots
};

struct AttachRequest {
  std::string agent_id;
  std::string robot_id;    // empty: any robot (of robot_kind, if given)
  std::string robot_kind;  // empty: any kind
  bool take_over = false;
  bool detach = false;
};

// lost: free because the driver died without detaching (see the IDL).
enum class DriveState : int32_t { free, driven, lost };
// Why an attach request was refused; none: the status refuses nobody.
enum class DriveRefusal : int32_t { none, driven };

// One span of a robot's drive: from `step` on driven by `agent_id`, or free.
struct DriveChange {
  std::string agent_id;
  DriveState state = DriveState::free;
  uint64_t step = 0;
};
inline constexpr std::size_t kDriveHistory = 32;  // DriveStatus::history holds at most this many

struct DriveStatus {
  std::string robot_id;
  std::string agent_id;
  std::string sim_id;
  DriveState state = DriveState::free;
  uint64_t step = 0;  // the step from which this holds
  std::string message;  // for people; decisions read the fields
  std::string refused_agent;  // the agent this status refuses, "" none
  DriveRefusal refusal = DriveRefusal::none;
  uint64_t incarnation = 0;  // of the server; `step` and the history count in it
  std::vector<DriveChange> history;  // the last spans, oldest first, this one last
};

struct RecordProgress {
  std::string logger_id;
  std::string robot_id;
  uint64_t step = 0;  // every frame of the robot's streams (sensors, poses, driver's motors and internals) up to here is taken
  uint64_t incarnation = 0;  // the server's, in which `step` counts (0: any)
  uint64_t logger_incarnation = 0;  // the logger's start: one started again under its id begins anew
  bool joining = false;      // nothing taken yet: wait for me from here (`step` unused)
};

struct Event {
  std::string source_id;
  uint64_t step = 0;
  double sim_time = 0;
  std::string kind;
  std::string text;   // for people
  std::string about;  // the node it concerns, "" none: a command's sender (its confirmation)
  uint64_t incarnation = 0;  // a server's events: its incarnation; 0 other nodes
};

const char* to_string(NodeRole role);
const char* to_string(NodeState state);

// Topic names. Descriptions and status live on one keyed topic each; the
// per-step data of a robot or agent has a topic of its own, so that a reader
// only receives the robot it asked for (matters with 50 robots in a world).
namespace topic {
inline constexpr const char* kRobots = "lpz/robots";
inline constexpr const char* kAgents = "lpz/agents";
inline constexpr const char* kNodes = "lpz/nodes";
inline constexpr const char* kAttach = "lpz/attach";
inline constexpr const char* kDrive = "lpz/drive";
inline constexpr const char* kParameters = "lpz/parameters";
inline constexpr const char* kParameterRequests = "lpz/parameter_requests";
inline constexpr const char* kParameterReplies = "lpz/parameter_replies";
inline constexpr const char* kParameterChanges = "lpz/parameter_changes";
inline constexpr const char* kSimCommands = "lpz/sim_commands";
inline constexpr const char* kEvents = "lpz/events";
inline constexpr const char* kRecordProgress = "lpz/record_progress";
inline constexpr const char* kRobotGeometry = "lpz/robot_geometry";
inline constexpr const char* kWorldGeometry = "lpz/world_geometry";
std::string sensors(std::string_view robot_id);    // "lpz/robot/<id>/sensors"
std::string motors(std::string_view robot_id);     // "lpz/robot/<id>/motors"
std::string pose(std::string_view robot_id);       // "lpz/robot/<id>/pose"
std::string bodies(std::string_view robot_id);     // "lpz/robot/<id>/bodies"
// "lpz/world/<sim>/<world>/bodies": a world's movable obstacles
std::string world_bodies(std::string_view sim_id, std::string_view world);
std::string internals(std::string_view agent_id);  // "lpz/agent/<id>/internals"
}  // namespace topic

// The QoS each topic uses, in one place so every process agrees.
namespace qos {
dds::Qos description();  // reliable, transient local, keep last 1 per instance
dds::Qos frames(std::size_t values_per_frame = 16);  // writers: reliable, transient local, keep last 256..1024 (LPZ_FRAME_HISTORY)
dds::Qos frame_reader();  // readers: reliable, transient local, keep all
// A driver's motor writer asserts its liveliness with this lease (manual by topic: each answer, and
// Writer::assert_liveliness between answers) and the servers' motor readers ask for it, so a server
// notices a dead, stopped or cut-off driver within it (drive::DriveArbiter).
inline constexpr std::chrono::milliseconds kDriverLease{500};
dds::Qos motors();        // the driver's writer: frames() with the driver lease
dds::Qos motor_reader();  // a server's reader: frame_reader() asking for the driver lease
dds::Qos status();       // reliable, transient local, keep last 1, liveliness
dds::Qos commands();     // reliable, volatile, keep all
dds::Qos events();       // reliable, transient local, keep last 1000
}  // namespace qos

}  // namespace lpz
