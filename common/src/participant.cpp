#include "lpz/dds/participant.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace lpz::dds {

std::chrono::microseconds Signal::default_spin() {
  static const std::chrono::microseconds spin = [] {
    const char* env = std::getenv("LPZ_SPIN_US");
    return std::chrono::microseconds(env && *env ? std::max(0L, std::strtol(env, nullptr, 10)) : 0L);
  }();
  return spin;
}

void Signal::set_handler(std::function<void()> handler) {
  std::lock_guard<std::mutex> lock(handler_mutex_);
  handler_ = std::move(handler);
}

void Signal::notify() {
  {
    std::lock_guard<std::mutex> lock(handler_mutex_);
    if (handler_) handler_();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1, std::memory_order_release);
  }
  cv_.notify_all();
}

bool Signal::wait(std::chrono::nanoseconds timeout) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto learn = [&](bool notified) {
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    recent_wait_us_ = 0.8 * recent_wait_us_ + 0.2 * (notified ? us : 1e9);
    return notified;
  };
  const double spin_us = std::min<double>(static_cast<double>(spin_.count()), 1.5 * recent_wait_us_);
  if (spin_.count() > 0 && recent_wait_us_ < static_cast<double>(spin_.count())) {
    const auto until = start + std::min<std::chrono::nanoseconds>(
                                   std::chrono::nanoseconds(static_cast<int64_t>(spin_us * 1000)), timeout);
    while (Clock::now() < until) {
      const uint64_t g = generation_.load(std::memory_order_acquire);
      if (g != seen_) {
        seen_ = g;
        return learn(true);
      }
      std::this_thread::yield();  // lets the middleware's receive thread run on a busy core
    }
  }
  std::unique_lock<std::mutex> lock(mutex_);
  const bool notified = cv_.wait_for(lock, timeout, [this] { return generation_.load() != seen_; });
  seen_ = generation_.load();
  return learn(notified);
}

std::unique_ptr<Participant> Participant::create(Vendor vendor, int domain, NetworkProfile network,
                                                 const std::string& name) {
  // Domain ids above 232 map to UDP ports beyond 65535 (RTPS port formula).
  if (domain < 0 || domain > 232)
    throw std::invalid_argument("DDS domain id " + std::to_string(domain) + " is outside 0..232");
  network.validate_and_resolve();
  return vendor == Vendor::fastdds ? create_fastdds_participant(domain, network, name)
                                   : create_cyclone_participant(domain, network, name);
}

}  // namespace lpz::dds
