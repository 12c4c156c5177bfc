#include "lpz/dds/participant.hpp"

#include <stdexcept>

namespace lpz::dds {

void Signal::notify() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

bool Signal::wait(std::chrono::nanoseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool notified = cv_.wait_for(lock, timeout, [this] { return generation_ != seen_; });
  seen_ = generation_;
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
