// SPDX-License-Identifier: MIT
// Notices that this process was not running for a while: stopped and continued (SIGSTOP or Ctrl-Z,
// then SIGCONT), or its machine suspended and resumed (a laptop that sleeps). Its peers' liveliness
// leases may have run out meanwhile: an agent then asks to drive its robot again, a server does
// not blame its agents for the time it was away (docs/robustness.md).
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>

namespace lpz {

// The rule, without a clock of its own: a gap between two looks longer than the threshold is a
// sleep. Looks come at least every 50 ms from a thread that does nothing else, so a thread busy
// with work cannot pass for a sleep; only a machine starved for longer than the threshold can.
class SleepDetector {
 public:
  using Duration = std::chrono::nanoseconds;
  explicit SleepDetector(Duration threshold) : threshold_(threshold) {}
  // A look at time `now`. Returns true if the gap since the previous look was a sleep.
  bool look(Duration now);
  uint64_t sleeps() const { return sleeps_; }     // how many so far
  Duration last_sleep() const { return last_; }    // the length of the newest

 private:
  Duration threshold_;
  Duration previous_{-1};
  uint64_t sleeps_ = 0;
  Duration last_{0};
};

// The process's watch: a thread of its own looks every 50 ms on the boot clock (which, unlike the
// steady clock, counts a suspend); gaps over 250 ms count. Every caller looks first, so a thread
// that runs before the watcher after a wake-up still learns of the sleep. Each user keeps the
// count it has seen (several agents may share a process).
class SleepWatch {
 public:
  struct Sleeps {
    uint64_t count = 0;
    std::chrono::milliseconds last{0};  // the newest one's length
  };
  static SleepWatch& process();  // the thread starts at the first call
  Sleeps sleeps();
  // Whether a sleep came since `seen` (then updated), and at least `min` long; `slept` gets its length.
  bool slept_since(uint64_t& seen, std::chrono::milliseconds min, std::chrono::milliseconds& slept);

  SleepWatch(const SleepWatch&) = delete;
  SleepWatch& operator=(const SleepWatch&) = delete;

 private:
  SleepWatch();
  static SleepDetector::Duration now();
  std::mutex mutex_;
  SleepDetector detector_;
};

}  // namespace lpz
