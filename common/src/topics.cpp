// SPDX-License-Identifier: MIT
#include "lpz/topics.hpp"

#include <algorithm>
#include <chrono>
#include <random>
#include <cctype>
#include <cstdlib>
#include <stdexcept>

namespace lpz {

uint64_t new_incarnation() {
  // random_device may be deterministic on some platforms: mix in the clock so two starts differ anyway.
  std::random_device device;
  const uint64_t random = (static_cast<uint64_t>(device()) << 32) ^ device();
  const auto now = static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const uint64_t value = random ^ (now * 0x9E3779B97F4A7C15ull);
  return value == 0 ? 1 : value;
}

void validate_id(std::string_view id, std::string_view what) {
  const std::string name(what);
  if (id.empty()) throw std::invalid_argument(name + ": the id is empty");
  if (id.size() > kMaxIdLength)
    throw std::invalid_argument(name + ": id '" + std::string(id) + "' has " + std::to_string(id.size()) +
                                " characters; at most " + std::to_string(kMaxIdLength) +
                                " fit a DDS key that both Fast DDS and Cyclone DDS hash alike");
  for (const char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      throw std::invalid_argument(name + ": id '" + std::string(id) + "' may hold only letters, digits, '_' and '-'");
}

const std::vector<std::string>& RobotPose::channel_names() {
  static const std::vector<std::string> names{"px", "py", "pz", "qx", "qy", "qz", "qw",
                                              "vx", "vy", "vz", "wx", "wy", "wz"};
  return names;
}

std::vector<double> RobotPose::values() const {
  std::vector<double> v;
  v.reserve(13);
  v.insert(v.end(), position.begin(), position.end());
  v.insert(v.end(), orientation.begin(), orientation.end());
  v.insert(v.end(), linear_velocity.begin(), linear_velocity.end());
  v.insert(v.end(), angular_velocity.begin(), angular_velocity.end());
  return v;
}

const char* to_string(NodeRole role) {
  switch (role) {
    case NodeRole::sim: return "sim";
    case NodeRole::agent: return "agent";
    case NodeRole::logger: return "logger";
    case NodeRole::bridge: return "bridge";
    case NodeRole::tool: return "tool";
  }
  return "?";
}

const char* to_string(NodeState state) {
  switch (state) {
    case NodeState::starting: return "starting";
    case NodeState::running: return "running";
    case NodeState::paused: return "paused";
    case NodeState::stopped: return "stopped";
  }
  return "?";
}

namespace topic {
std::string sensors(std::string_view robot_id) { return "lpz/robot/" + std::string(robot_id) + "/sensors"; }
std::string motors(std::string_view robot_id) { return "lpz/robot/" + std::string(robot_id) + "/motors"; }
std::string pose(std::string_view robot_id) { return "lpz/robot/" + std::string(robot_id) + "/pose"; }
std::string bodies(std::string_view robot_id) { return "lpz/robot/" + std::string(robot_id) + "/bodies"; }
std::string world_bodies(std::string_view sim_id, std::string_view world) {
  return "lpz/world/" + std::string(sim_id) + "/" + std::string(world) + "/bodies";
}
std::string internals(std::string_view agent_id) { return "lpz/agent/" + std::string(agent_id) + "/internals"; }
}  // namespace topic

namespace qos {
dds::Qos description() { return dds::Qos{}.reliable().transient_local().keep_last(1); }
// Writers keep a history and are transient local: a reader that matches a
// moment after the writer saw it (discovery is asymmetric) still gets the
// frames it missed. Readers keep everything until taken, so a logger that
// stalls for a moment (a commit, a new table) loses nothing.
// The history also bounds how far a reader may fall behind before a lost
// packet can no longer be repaired. Servers keep loggers within that bound by
// flow control (RecordProgress: a server runs at most sim.logger_window = 256
// steps ahead of what every logger has taken), so the depth need not cover a
// stall: 1024 frames by default (LPZ_FRAME_HISTORY, at least 256; and at most
// about 8 MiB of payload). Depth is not free: Cyclone keeps about 4 KiB per
// retained frame whatever its size and takes a page fault per write until the
// history is full (measured with `lpz_pingpong write`: 16 MB for 4096 frames).
dds::Qos frames(std::size_t values_per_frame) {
  static const std::size_t max_depth = [] {
    const char* env = std::getenv("LPZ_FRAME_HISTORY");
    const long v = env && *env ? std::strtol(env, nullptr, 10) : 1024;
    return static_cast<std::size_t>(std::max(256L, v));
  }();
  const std::size_t bytes = values_per_frame * sizeof(double) + 64;
  const auto depth = static_cast<int32_t>(std::clamp<std::size_t>((8u << 20) / bytes, 256, max_depth));
  return dds::Qos{}.reliable().transient_local().keep_last(depth).written_often();
}
dds::Qos frame_reader() { return dds::Qos{}.reliable().transient_local().keep_all(); }
// Manual by topic, and the reader asks for it and the lease too: a Fast DDS reader tracks its
// writers' liveliness only when it requests a finite lease itself (else a silent writer is noticed
// only when its participant's lease ends, 5 s), and an automatic one stays alive there while any
// other process asserts its own automatic writers (fastdds_participant.cpp). The driver asserts
// it with every answer and between them (controller_agent).
dds::Qos motors() { return frames().manual_lease(kDriverLease); }
dds::Qos motor_reader() { return frame_reader().manual_lease(kDriverLease); }
// Liveliness tells within half a second that a process died (SIGKILL included).
dds::Qos status() { return dds::Qos{}.reliable().transient_local().keep_last(1).lease(std::chrono::milliseconds(500)); }
dds::Qos commands() { return dds::Qos{}.reliable().keep_last(64); }
dds::Qos events() { return dds::Qos{}.reliable().transient_local().keep_last(1000); }
}  // namespace qos

}  // namespace lpz
