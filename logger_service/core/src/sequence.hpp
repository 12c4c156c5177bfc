// SPDX-License-Identifier: MIT
// Per-source step bookkeeping: which frames are missing, repeated or start a
// new sequence. Pure logic, separate from SQLite so it is easy to test.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <iterator>

#include "lpz/log/store.hpp"

namespace lpz::log {

class SequenceTracker {
 public:
  enum class Verdict { first, next, gap, duplicate, restart };
  struct Observation {
    Verdict verdict;
    uint64_t previous_step = 0;  // last step before this frame
    uint64_t missing = 0;        // frames missing before this one (Verdict::gap)
  };

  // interval: expected stride between frames; 0 = learn it from the first
  // two frames (gaps before that cannot be seen).
  explicit SequenceTracker(uint32_t interval) : interval_(interval) {}

  Observation observe(uint64_t step) {
    if (!started_) {
      started_ = true;
      stats_.first_step = stats_.last_step = step;
      ++stats_.received;
      return {Verdict::first, step, 0};
    }
    const uint64_t previous = stats_.last_step;
    if (step == previous) {
      ++stats_.duplicates;
      return {Verdict::duplicate, previous, 0};
    }
    stats_.last_step = step;
    ++stats_.received;
    if (step < previous) {
      ++stats_.restarts;
      return {Verdict::restart, previous, 0};
    }
    const uint64_t delta = step - previous;
    if (interval_ == 0) interval_ = delta > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(delta);
    if (delta <= interval_) return {Verdict::next, previous, 0};
    const uint64_t missing = (delta + interval_ - 1) / interval_ - 1;  // ceil(delta/interval) - 1
    stats_.gaps += missing;
    return {Verdict::gap, previous, missing};
  }

  // A frame of a new incarnation of the stream's server: its steps begin again (a restart).
  Observation restart(uint64_t step) {
    if (!started_) return observe(step);
    const uint64_t previous = stats_.last_step;
    stats_.last_step = step;
    ++stats_.received;
    ++stats_.restarts;
    return {Verdict::restart, previous, 0};
  }
  void count_duplicate() { ++stats_.duplicates; }
  void count_malformed() { ++stats_.malformed; }
  const SourceStats& stats() const { return stats_; }
  uint32_t interval() const { return interval_; }

 private:
  uint32_t interval_;
  bool started_ = false;
  SourceStats stats_;
};

// Which frames of a stream are new: each (incarnation, step) is stored once. A writer sends its
// history again when a reader matches it again (after an outage longer than the participant lease,
// Cyclone does): those steps of the incarnation we hold are repeats. A restarted server is a new
// incarnation whose steps begin at 0 again: new. Per incarnation the newest kWindow steps held are
// kept (more than any writer's history, so no repeat can reach below them), for the newest
// kIncarnations (an older server is gone, and its writers' histories with it); a step below the
// window, or of an older incarnation, is taken as new: memory stays bounded and nothing is dropped
// by mistake.
class StepLedger {
 public:
  static constexpr std::size_t kWindow = 4096;
  static constexpr std::size_t kIncarnations = 2;
  // True if the frame is new (it is then held).
  bool admit(uint64_t incarnation, uint64_t step) {
    auto it = std::find_if(held_.begin(), held_.end(), [&](const Held& h) { return h.incarnation == incarnation; });
    if (it == held_.end()) {
      if (held_.size() == kIncarnations) held_.pop_front();
      held_.push_back(Held{incarnation, {}});
      it = std::prev(held_.end());
    }
    auto& steps = it->steps;
    const auto at = std::lower_bound(steps.begin(), steps.end(), step);
    if (at != steps.end() && *at == step) return false;
    if (steps.size() >= kWindow && at == steps.begin()) return true;  // older than any repeat can be
    steps.insert(at, step);
    if (steps.size() > kWindow) steps.pop_front();
    return true;
  }

 private:
  struct Held {
    uint64_t incarnation;
    std::deque<uint64_t> steps;  // its newest steps held, sorted
  };
  std::deque<Held> held_;  // the newest incarnations, in the order they began
};

}  // namespace lpz::log
