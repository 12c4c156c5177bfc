// SPDX-License-Identifier: MIT
#include "lpz/drive.hpp"

namespace lpz::drive {

bool Decision::driver_changed() const {
  return change == Change::attached || change == Change::taken_over || change == Change::detached ||
         change == Change::stopped || change == Change::lost || change == Change::released;
}

const char* event_kind(Change change) {
  switch (change) {
    case Change::attached:
    case Change::taken_over:
      return "attach";
    case Change::refused:
      return "attach_refused";
    case Change::detached:
    case Change::stopped:
    case Change::released:
      return "detach";
    case Change::lost:
      return "agent_lost";
    case Change::none:
    case Change::confirmed:
      break;
  }
  return nullptr;
}

std::string describe(const Decision& d, const std::string& robot) {
  const std::string at = std::to_string(d.step);
  switch (d.change) {
    case Change::attached:
      return "agent " + d.agent + " drives " + robot + " from step " + at;
    case Change::taken_over:
      return "agent " + d.agent + " took " + robot + " over from " + d.previous + " at step " + at;
    case Change::refused:
      return "refused agent " + d.agent + ": robot " + robot + " is driven by " + d.previous +
             " (ask with take-over to replace it)";
    case Change::detached:
      return "agent " + d.agent + " detached from " + robot;
    case Change::stopped:
      return "agent " + d.agent + " stopped: robot " + robot + " is free";
    case Change::lost:
      return "lost agent " + d.agent + " of robot " + robot + " at step " + at +
             " (no liveliness within the lease: its process died, stopped or is cut off); zero motors until an "
             "agent attaches";
    case Change::released:
      return "robot " + robot + " let agent " + d.agent + " go at step " + at;
    case Change::none:
    case Change::confirmed:
      break;
  }
  return "";
}

DriveArbiter::DriveArbiter(std::string robot_id, std::string robot_kind, uint64_t incarnation)
    : robot_id_(std::move(robot_id)), robot_kind_(std::move(robot_kind)), incarnation_(incarnation) {
  begin_span(0);
}

void DriveArbiter::begin_span(uint64_t step) {
  if (history_.size() == kDriveHistory) history_.erase(history_.begin());
  history_.push_back(DriveChange{driver_, state(), step});
}

DriveState DriveArbiter::state() const {
  return driven() ? DriveState::driven : lost_ ? DriveState::lost : DriveState::free;
}

bool DriveArbiter::addressed_by(const AttachRequest& r) const {
  if (r.detach) return driven() && r.agent_id == driver_;
  if (!r.robot_id.empty() && r.robot_id != robot_id_) return false;
  if (!r.robot_kind.empty() && r.robot_kind != robot_kind_) return false;
  // By kind or any robot: a free one (or the one the requester drives already).
  return !r.robot_id.empty() || !driven() || driver_ == r.agent_id;
}

Decision DriveArbiter::request(const AttachRequest& r, uint64_t step) {
  if (r.detach) return r.agent_id == driver_ && driven() ? free(Change::detached, step) : Decision{};
  if (driver_ == r.agent_id) return Decision{Change::confirmed, r.agent_id, "", since_};
  if (!driven()) return drive_by(r.agent_id, Change::attached, step);
  if (r.take_over) return drive_by(r.agent_id, Change::taken_over, step);
  return Decision{Change::refused, r.agent_id, driver_, step};
}

Decision DriveArbiter::motor_writers(int alive, int matched, uint64_t step) {
  if (!driven()) return {};
  if (alive > 0) liveliness_tracked_ = true;
  if (alive > 0 || (!liveliness_tracked_ && matched > 0)) {
    driver_seen_alive_ = true;
    return {};
  }
  return driver_seen_alive_ ? free(Change::lost, step) : Decision{};
}

Decision DriveArbiter::node_stopped(const std::string& node_id, uint64_t step) {
  return driven() && node_id == driver_ ? free(Change::stopped, step) : Decision{};
}

Decision DriveArbiter::release(uint64_t step) { return driven() ? free(Change::released, step) : Decision{}; }

bool DriveArbiter::from_driver(const std::string& agent_id) {
  if (driven() && agent_id == driver_) return true;
  ++foreign_frames_;
  return false;
}

DriveStatus DriveArbiter::status(const std::string& sim_id, const Decision& d) const {
  return status(sim_id, d, describe(d, robot_id_));
}

DriveStatus DriveArbiter::status(const std::string& sim_id, const Decision& d, std::string message) const {
  DriveStatus s{robot_id_, driver_, sim_id, state(), since_, std::move(message), "", DriveRefusal::none,
                incarnation_, history_};
  if (d.change == Change::refused) {
    s.refused_agent = d.agent;
    s.refusal = DriveRefusal::driven;
  }
  return s;
}

Decision DriveArbiter::drive_by(const std::string& agent, Change change, uint64_t step) {
  Decision d{change, agent, driver_, step};
  driver_ = agent;
  lost_ = false;
  since_ = step;
  was_driven_ = true;
  driver_seen_alive_ = false;
  liveliness_tracked_ = false;
  begin_span(step);
  return d;
}

Decision DriveArbiter::free(Change change, uint64_t step) {
  Decision d{change, driver_, "", step};
  driver_.clear();
  lost_ = change == Change::lost;
  since_ = step;
  begin_span(step);
  return d;
}

}  // namespace lpz::drive
