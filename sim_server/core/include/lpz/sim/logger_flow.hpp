// SPDX-License-Identifier: MIT
// Flow control between a server and the loggers recording its robots: the
// server publishes step k only when every logger it waits for has taken each
// robot's frames up to k - window, so no more than `window` frames are ever
// untaken, and all of them are still in the writers' history (window <= depth).
// Step 0 is confirmed first: nothing after it is published until every logger
// waited for has taken it (the first frame after matching is the one a reader
// may miss, and the server can still resend it). Pure bookkeeping: the server
// feeds it RecordProgress and its clock.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace lpz::sim {

class LoggerFlow {
 public:
  using Clock = std::chrono::steady_clock;

  explicit LoggerFlow(uint32_t window) : window_(window) {}  // window 0: never wait

  // A logger that said it is ready for `robot` before the run started: waited
  // for from step 0 on, although it has taken nothing yet.
  void expect(const std::string& logger, const std::string& robot, Clock::time_point now);
  // RecordProgress: `logger` has taken `robot`'s frames up to `step`. A logger
  // not expected joins here. Returns true if it had been given up (it moves again).
  // `logger_incarnation`: its process's start (0: unknown); a new one (the logger started again under its
  // id) begins anew, whatever the one before had taken.
  bool progress(const std::string& logger, const std::string& robot, uint64_t step, Clock::time_point now,
                uint64_t logger_incarnation = 0);
  // RecordProgress `joining`: `logger` records `robot` and has taken nothing yet (a logger joining a
  // running server): waited for from here, whatever it had taken before. Returns true if it had been
  // given up.
  bool join(const std::string& logger, const std::string& robot, Clock::time_point now,
            uint64_t logger_incarnation = 0);
  // The joinings taken and not yet followed by progress of that robot, of the loggers waited for: the
  // server confirms them (NodeStatus), and the logger makes its readers of the robot's frames only then.
  struct Joining {
    std::string robot;
    uint64_t logger_incarnation = 0;
  };
  std::vector<Joining> joinings() const;
  // The first step of `logger`'s robots it has not taken (the fewest steps taken of any): from there a
  // server that gives it up no longer keeps its frames for it.
  uint64_t untaken_by(const std::string& logger) const;
  // Gives up the loggers that took nothing for `timeout`; returns their ids. One that has taken every step
  // published (`published`: the steps out so far) is not silent: it waits, as we do, for another logger
  // (one joining, say), and is never given up for that.
  std::vector<std::string> give_up_silent(Clock::time_point now, std::chrono::duration<double> timeout,
                                          uint64_t published = 0);
  // Gives up a logger that said it stopped (NodeStatus stopped) at once, not after a timeout. True if it
  // was waited for. Like a silent one, it is waited for again once it moves.
  bool give_up(const std::string& logger);

  // The hot path, once per step.
  bool may_publish(uint64_t step) const {
    return window_ == 0 || (step < floor_ + window_ && (step == 0 || floor_ > 0));
  }
  uint32_t window() const { return window_; }

 private:
  struct Track {
    std::map<std::string, uint64_t> taken;  // robot id -> steps taken (newest taken + 1; 0: none yet)
    std::map<std::string, bool> joining;    // robot id -> joined, no progress of it since
    Clock::time_point advanced;             // when it last took something
    bool given_up = false;                  // silent too long: not waited for until it moves again
    uint64_t incarnation = 0;               // the logger's start
  };
  // The track of `logger`, begun anew if it is another start of the logger.
  Track& track_of(const std::string& logger, uint64_t logger_incarnation);
  void update_floor();

  uint32_t window_;
  std::map<std::string, Track> loggers_;
  uint64_t floor_ = std::numeric_limits<uint64_t>::max() / 2;  // fewest steps taken by any logger waited for
};

}  // namespace lpz::sim
