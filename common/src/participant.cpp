#include "lpz/dds/participant.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace lpz::dds {

std::chrono::microseconds Signal::default_spin() {
  static const std::chrono::microseconds spin = [] {
    const char* env = std::getenv("LPZ_SPIN_US");
    return std::chrono::microseconds(env && *env ? std::max(0L, std::strtol(env, nullptr, 10)) : 50L);
  }();
  return spin;
}

void Signal::notify() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1, std::memory_order_release);
  }
  cv_.notify_all();
}

bool Signal::wait(std::chrono::nanoseconds timeout) {
  if (spin_.count() > 0) {
    const auto until = std::chrono::steady_clock::now() + std::min<std::chrono::nanoseconds>(spin_, timeout);
    while (std::chrono::steady_clock::now() < until) {
      const uint64_t g = generation_.load(std::memory_order_acquire);
      if (g != seen_) {
        seen_ = g;
        return true;
      }
      std::this_thread::yield();  // lets the middleware's receive thread run on a busy core
    }
  }
  std::unique_lock<std::mutex> lock(mutex_);
  const bool notified = cv_.wait_for(lock, timeout, [this] { return generation_.load() != seen_; });
  seen_ = generation_.load();
  return notified;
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
