// SPDX-License-Identifier: MIT
#include "lpz/status.hpp"

#include <unistd.h>

#include "lpz/experiment.hpp"
#include "lpz/version.hpp"

namespace lpz {

namespace {
constexpr auto kPeriod = std::chrono::milliseconds(250);
}

StatusPublisher::StatusPublisher(dds::Participant& participant, NodeStatus initial)
    : writer_(participant.create_writer<NodeStatus>(topic::kNodes, qos::status())), status_(std::move(initial)) {
  status_.vendor = dds::to_string(participant.vendor());
  status_.host = host_name();
  status_.pid = static_cast<int32_t>(::getpid());
  status_.version = version();
  publish();
}

void StatusPublisher::set_state(NodeState state) {
  status_.state = state;
  publish();
}

void StatusPublisher::set_detail(const std::string& detail) {
  status_.detail = detail;
  publish();
}

void StatusPublisher::set_robot(const std::string& robot_id) {
  status_.robot_id = robot_id;
  publish();
}

void StatusPublisher::set_ready_for(const std::vector<std::string>& robot_ids,
                                    const std::vector<std::string>& driver_ids) {
  if (robot_ids == status_.ready_for && driver_ids == status_.ready_drivers) return;
  status_.ready_for = robot_ids;
  status_.ready_drivers = driver_ids;
  publish();
}

void StatusPublisher::set_joined(const std::vector<std::string>& robot_ids,
                                 const std::vector<uint64_t>& logger_incarnations) {
  if (robot_ids == status_.joined_robots && logger_incarnations == status_.joined_loggers) return;
  status_.joined_robots = robot_ids;
  status_.joined_loggers = logger_incarnations;
  publish();
}

void StatusPublisher::progress(uint64_t step) {
  status_.step = step;
  if (std::chrono::steady_clock::now() - last_publish_ >= kPeriod) publish();
}

void StatusPublisher::publish() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_publish_).count();
  if (last_publish_.time_since_epoch().count() != 0 && dt > 0 && status_.step >= last_step_)
    status_.rate_hz = static_cast<double>(status_.step - last_step_) / dt;
  last_step_ = status_.step;
  last_publish_ = now;
  writer_.write(status_);
}

}  // namespace lpz
