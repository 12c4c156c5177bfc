// SPDX-License-Identifier: MIT
#include "lpz/sleep_watch.hpp"

#include <time.h>

#include <thread>

namespace lpz {

bool SleepDetector::look(Duration now) {
  const bool first = previous_.count() < 0;
  const Duration gap = now - previous_;
  previous_ = now;
  if (first || gap <= threshold_) return false;
  ++sleeps_;
  last_ = gap;
  return true;
}

SleepWatch& SleepWatch::process() {
  static SleepWatch* watch = new SleepWatch();  // never destroyed: its thread lives as long as the process
  return *watch;
}

SleepWatch::SleepWatch() : detector_(std::chrono::milliseconds(250)) {
  detector_.look(now());
  std::thread([this] {
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      std::lock_guard<std::mutex> lock(mutex_);
      detector_.look(now());
    }
  }).detach();
}

SleepWatch::Sleeps SleepWatch::sleeps() {
  std::lock_guard<std::mutex> lock(mutex_);
  detector_.look(now());
  return {detector_.sleeps(), std::chrono::duration_cast<std::chrono::milliseconds>(detector_.last_sleep())};
}

bool SleepWatch::slept_since(uint64_t& seen, std::chrono::milliseconds min, std::chrono::milliseconds& slept) {
  const Sleeps s = sleeps();
  if (s.count == seen) return false;
  seen = s.count;
  slept = s.last;
  return s.last >= min;
}

SleepDetector::Duration SleepWatch::now() {
  timespec ts{};
  clock_gettime(CLOCK_BOOTTIME, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

}  // namespace lpz
