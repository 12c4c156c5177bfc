// SPDX-License-Identifier: MIT
// Who drives a robot: the rules every server of robots applies (sim_server for
// each simulated robot, robot_bridge for its board), in one pure core without
// DDS. The shell feeds it attach requests, what the middleware says about the
// driver's motor writers, stopped nodes and motor frames; it answers with
// decisions the shell publishes (DriveStatus, an Event, a log line) and acts on
// (zero motors when the robot is free).
//
//   free --request--> driven --request of another, take_over--> driven by it
//                       |  \--request of another------------> refused (stays)
//                       |--detach, or the driver stopped----> free
//                       `--the driver's motor writer died---> lost (free)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lpz/topics.hpp"

namespace lpz::drive {

enum class Change {
  none,        // nothing to publish
  confirmed,   // a repeated request of the driver: the status again
  attached,    // a free robot got a driver
  taken_over,  // a driven robot got a new driver (take_over: a hot swap)
  refused,     // the request of another agent; the robot stays with its driver
  detached,    // the driver let the robot go
  stopped,     // the driver's process stopped without detaching
  lost,        // the driver died (no liveliness): free as DriveState::lost
  released,    // the server let the driver go (the robot changed)
};

struct Decision {
  Change change = Change::none;
  std::string agent;     // whom it is about: the new driver, the refused agent, the driver gone
  std::string previous;  // the driver before (taken_over), the driver that stays (refused)
  uint64_t step = 0;     // when
  explicit operator bool() const { return change != Change::none; }
  // The driver changed (the shell resets what it knew of the answers).
  bool driver_changed() const;
};

// The Event kind a decision is recorded as ("attach", "attach_refused", "detach", "agent_lost"), or
// nullptr for none (confirmed).
const char* event_kind(Change change);
// The sentence for people (logs, events, DriveStatus.message), e.g. "agent sox0 drives sc0 from step 0".
std::string describe(const Decision& decision, const std::string& robot_id);

class DriveArbiter {
 public:
  // `incarnation`: the server's (lpz::new_incarnation()), which every status carries.
  DriveArbiter(std::string robot_id, std::string robot_kind, uint64_t incarnation = 0);

  // Whether `request` is meant for this robot: by id whatever its state; by kind or any robot only
  // while free or driven by the requester. A detach: if the requester drives it.
  bool addressed_by(const AttachRequest& request) const;
  // Decides a request addressed to this robot, at `step`.
  Decision request(const AttachRequest& request, uint64_t step);

  // The one way a dead driver is noticed: the middleware's view of the writers on the robot's motor
  // topic, polled. A killed, stopped or cut-off agent's writer stops asserting its liveliness
  // (qos::kDriverLease, which the motor writer offers and the server's reader asks for); once the
  // driver's writer was seen alive, none alive means it died. Where the middleware tracks no
  // liveliness of that writer (a reader asking for no lease) the match itself ends, at the writer's
  // participant lease.
  Decision motor_writers(int alive, int matched, uint64_t step);
  // A node announced NodeStatus stopped: if it is the driver, the robot is free (as a detach).
  Decision node_stopped(const std::string& node_id, uint64_t step);
  // The server lets the driver go (e.g. the robot's dimensions changed).
  Decision release(uint64_t step);

  // A motor frame from `agent_id`: true if the driver sent it; others are counted (foreign_frames).
  bool from_driver(const std::string& agent_id);

  // The status to publish: after a refusal it names the refused agent and why; its history the
  // last kDriveHistory spans (from step 0: free). Its message is describe(decision), or `message`.
  DriveStatus status(const std::string& sim_id, const Decision& decision) const;
  DriveStatus status(const std::string& sim_id, const Decision& decision, std::string message) const;

  const std::string& robot_id() const { return robot_id_; }
  const std::string& driver() const { return driver_; }
  bool driven() const { return !driver_.empty(); }
  DriveState state() const;
  uint64_t since() const { return since_; }  // the step from which the state holds
  bool was_driven() const { return was_driven_; }
  uint64_t foreign_frames() const { return foreign_frames_; }

 private:
  Decision drive_by(const std::string& agent, Change change, uint64_t step);
  Decision free(Change change, uint64_t step);
  void begin_span(uint64_t step);

  std::string robot_id_, robot_kind_;
  uint64_t incarnation_ = 0;
  std::vector<DriveChange> history_;  // the spans so far, the current one last (at most kDriveHistory)
  std::string driver_;              // "" when free
  bool lost_ = false;               // free because the driver died
  uint64_t since_ = 0;
  bool was_driven_ = false;
  bool driver_seen_alive_ = false;  // the driver's motor writer was alive (or matched) once
  bool liveliness_tracked_ = false; // the middleware reports that writer's liveliness
  uint64_t foreign_frames_ = 0;
};

}  // namespace lpz::drive
