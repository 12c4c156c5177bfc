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
  void set_state(NodeState state);       // publishes now
  void set_detail(const std::string& detail);  // publishes now
  void set_robot(const std::string& robot_id);  // publishes now
  void set_ready_for(const std::vector<std::string>& robot_ids);  // publishes now if it changed
  void progress(uint64_t step);          // publishes if the last one is older than the period
  const NodeStatus& status() const { return status_; }

 private:
  void publish();
  dds::Writer<NodeStatus> writer_;
  NodeStatus status_;
  std::chrono::steady_clock::time_point last_publish_;
  uint64_t last_step_ = 0;
};

}  // namespace lpz
