// SPDX-License-Identifier: MIT
#include "lpz/sim/logger_flow.hpp"

#include <algorithm>

namespace lpz::sim {

void LoggerFlow::expect(const std::string& logger, const std::string& robot, Clock::time_point now) {
  auto& track = loggers_[logger];
  track.taken.emplace(robot, 0);
  track.advanced = now;
  update_floor();
}

LoggerFlow::Track& LoggerFlow::track_of(const std::string& logger, uint64_t logger_incarnation) {
  auto& track = loggers_[logger];
  if (logger_incarnation == 0 || track.incarnation == logger_incarnation) return track;
  if (track.incarnation != 0) {  // another start than the one we knew (expect() knows none: kept)
    const bool given_up = track.given_up;
    track = Track{};
    track.given_up = given_up;  // until it moves (the caller)
  }
  track.incarnation = logger_incarnation;
  return track;
}

bool LoggerFlow::progress(const std::string& logger, const std::string& robot, uint64_t step, Clock::time_point now,
                          uint64_t logger_incarnation) {
  const bool joins = !loggers_.count(logger);
  auto& track = track_of(logger, logger_incarnation);
  auto& taken = track.taken[robot];
  bool again = false;
  track.joining.erase(robot);
  if (step + 1 > taken || joins) {
    taken = std::max(taken, step + 1);
    track.advanced = now;
    again = track.given_up;
    track.given_up = false;
  }
  update_floor();
  return again;
}

bool LoggerFlow::join(const std::string& logger, const std::string& robot, Clock::time_point now,
                      uint64_t logger_incarnation) {
  auto& track = track_of(logger, logger_incarnation);
  track.taken[robot] = 0;
  track.joining[robot] = true;
  track.advanced = now;
  const bool again = track.given_up;
  track.given_up = false;
  update_floor();
  return again;
}

std::vector<LoggerFlow::Joining> LoggerFlow::joinings() const {
  std::vector<Joining> all;
  for (const auto& [id, track] : loggers_)
    if (!track.given_up)
      for (const auto& [robot, joining] : track.joining) all.push_back(Joining{robot, track.incarnation});
  return all;
}

uint64_t LoggerFlow::untaken_by(const std::string& logger) const {
  const auto it = loggers_.find(logger);
  if (it == loggers_.end() || it->second.taken.empty()) return 0;
  uint64_t fewest = std::numeric_limits<uint64_t>::max();
  for (const auto& [robot, taken] : it->second.taken) fewest = std::min(fewest, taken);
  return fewest;
}

std::vector<std::string> LoggerFlow::give_up_silent(Clock::time_point now, std::chrono::duration<double> timeout,
                                                    uint64_t published) {
  std::vector<std::string> lost;
  for (auto& [id, track] : loggers_) {
    const bool caught_up = published > 0 && !track.taken.empty() &&
                           std::all_of(track.taken.begin(), track.taken.end(),
                                       [&](const auto& t) { return t.second >= published; });
    if (caught_up) track.advanced = now;
    if (!track.given_up && now - track.advanced > timeout) {
      track.given_up = true;
      lost.push_back(id);
    }
  }
  if (!lost.empty()) update_floor();
  return lost;
}

bool LoggerFlow::give_up(const std::string& logger) {
  const auto it = loggers_.find(logger);
  if (it == loggers_.end() || it->second.given_up) return false;
  it->second.given_up = true;
  update_floor();
  return true;
}

void LoggerFlow::update_floor() {
  floor_ = std::numeric_limits<uint64_t>::max() - window_;  // none to wait for
  for (const auto& [id, track] : loggers_)
    if (!track.given_up)
      for (const auto& [robot, taken] : track.taken) floor_ = std::min(floor_, taken);
}

}  // namespace lpz::sim
