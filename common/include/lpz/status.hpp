// SPDX-License-Identifier: MIT
// Publishes this process's NodeStatus: on every state change, and at most a
// few times a second with the current step and step rate.
#pragma once

#include <chrono>

#include "lpz/dds/participant.hpp"
#include "lpz/topics.hpp"

namespace lpz {

class StatusPublisher {
 public:
  StatusPublisher(dds::Participant& participant, NodeStatus initial);
  StatusPublisher(dds::Participant& participant, const std::string& node_id, NodeRole role, NodeState state)
      : StatusPublisher(participant, initial_status(node_id, role, state)) {}
  void set_state(NodeState state);       // publishes now
  void set_detail(const std::string& detail);  // publishes now
  void set_robot(const std::string& robot_id);  // publishes now
  // Loggers: the robots recorded in full, each with its driver ("" none); publishes now if it changed.
  void set_ready_for(const std::vector<std::string>& robot_ids, const std::vector<std::string>& driver_ids);
  // Servers: the loggers' joinings taken (robot, logger incarnation); publishes now if they changed.
  void set_joined(const std::vector<std::string>& robot_ids, const std::vector<uint64_t>& logger_incarnations);
  void progress(uint64_t step);          // publishes if the last one is older than the period
  // Before the process ends: its last word (stopped) must reach every reader, repaired if a packet was lost.
  bool wait_for_acks(std::chrono::milliseconds timeout) { return writer_.wait_for_acks(timeout); }
  const NodeStatus& status() const { return status_; }

 private:
  static NodeStatus initial_status(const std::string& node_id, NodeRole role, NodeState state) {
    NodeStatus s;
    s.node_id = node_id;
    s.role = role;
    s.state = state;
    return s;
  }
  void publish();
  dds::Writer<NodeStatus> writer_;
  NodeStatus status_;
  std::chrono::steady_clock::time_point last_publish_;
  uint64_t last_step_ = 0;
};

}  // namespace lpz
