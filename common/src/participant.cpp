// SPDX-License-Identifier: MIT
#include "lpz/dds/participant.hpp"

#include "dds/local_bus.hpp"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <tuple>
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
  std::unique_lock<std::mutex> lock(mutex_);
  handler_idle_.wait(lock, [this] { return !handler_running_; });
  handler_ = std::move(handler);
  has_handler_.store(static_cast<bool>(handler_), std::memory_order_release);
}

void Signal::notify() {
  // Without a handler a ring is a counter and, only if a thread sleeps in wait(), a wake-up: a writer
  // ringing a busy reader thousands of times a second takes no lock. A waiter counts itself under the
  // mutex before it checks the counter, so either it sees this ring or we see it (both seq_cst) and
  // take the mutex, which it holds until it sleeps.
  if (!has_handler_.load(std::memory_order_acquire)) {
    generation_.fetch_add(1, std::memory_order_seq_cst);
    if (waiters_.load(std::memory_order_seq_cst) == 0) return;
    { std::lock_guard<std::mutex> lock(mutex_); }
    cv_.notify_all();
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (handler_) {
    if (handler_running_) {  // re-entered (or another thread): the running call goes once more
      handler_again_ = true;
      return;
    }
    handler_running_ = true;
    struct Done {  // also if the handler throws
      Signal& s;
      std::unique_lock<std::mutex>& lock;
      ~Done() {
        if (!lock.owns_lock()) lock.lock();
        s.handler_running_ = false;
        s.handler_idle_.notify_all();
      }
    } done{*this, lock};
    do {
      handler_again_ = false;
      lock.unlock();
      handler_();  // set_handler waits for handler_running_ to clear: safe without the lock
      lock.lock();
    } while (handler_again_);
  }
  generation_.fetch_add(1, std::memory_order_release);
  lock.unlock();
  cv_.notify_all();
}

namespace {
// The signals a thread's open DeliveryBatch holds back (few: the readers' threads' shared ones).
struct HeldRings {
  int depth = 0;
  std::vector<std::shared_ptr<Signal>> signals;
  void ring() {
    std::vector<std::shared_ptr<Signal>> now;
    now.swap(signals);
    for (auto& s : now) s->notify();
  }
};
thread_local HeldRings held_rings;
}  // namespace

DeliveryBatch::DeliveryBatch() { ++held_rings.depth; }
DeliveryBatch::~DeliveryBatch() {
  if (--held_rings.depth == 0) held_rings.ring();
}

void detail::ring_local(const std::shared_ptr<Signal>& signal) {
  if (held_rings.depth == 0 || signal->has_handler()) {
    signal->notify();
    return;
  }
  for (const auto& s : held_rings.signals)
    if (s == signal) return;
  held_rings.signals.push_back(signal);
}

bool Signal::wait(std::chrono::nanoseconds timeout) {
  using Clock = std::chrono::steady_clock;
  if (!held_rings.signals.empty()) held_rings.ring();  // waiting inside a batch: what it held goes first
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
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  const bool notified = cv_.wait_for(lock, timeout, [this] { return generation_.load() != seen_; });
  waiters_.fetch_sub(1, std::memory_order_relaxed);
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

bool inproc_enabled() {
  static const bool enabled = [] {
    const char* env = std::getenv("LPZ_INPROC");
    return !(env && std::string(env) == "0");
  }();
  return enabled;
}

namespace detail {

bool qos_compatible(const Qos& writer, const Qos& reader) {
  if (reader.reliability == Reliability::reliable && writer.reliability != Reliability::reliable) return false;
  if (reader.durability == Durability::transient_local && writer.durability != Durability::transient_local)
    return false;
  // A reader asking for a lease needs a writer offering one at most as long (zero: infinite).
  if (reader.liveliness_lease.count() > 0 &&
      (writer.liveliness_lease.count() == 0 || writer.liveliness_lease > reader.liveliness_lease))
    return false;
  // Manual by topic is the stronger offer: a reader asking for it needs a writer offering it.
  if (reader.liveliness == Liveliness::manual_by_topic && writer.liveliness != Liveliness::manual_by_topic)
    return false;
  return true;
}

void check_id_length(const std::string& id) {
  if (id.size() > kMaxIdLength)
    throw std::invalid_argument("id '" + id + "' is longer than " + std::to_string(kMaxIdLength) + " characters");
}

std::shared_ptr<void> local_topic(Vendor vendor, int domain, const std::string& topic, TypeId type,
                                  std::shared_ptr<void> (*make)()) {
  struct Entry {
    TypeId type;
    std::weak_ptr<void> topic;
  };
  static std::mutex mutex;
  static std::map<std::tuple<Vendor, int, std::string>, Entry> topics;
  std::lock_guard<std::mutex> lock(mutex);
  auto& entry = topics[{vendor, domain, topic}];
  if (auto existing = entry.topic.lock()) {
    if (entry.type != type)
      throw std::runtime_error("topic '" + topic + "' is already used with another type in this process");
    return existing;
  }
  auto made = make();
  entry = Entry{type, made};
  return made;
}

}  // namespace detail

std::unique_ptr<detail::AnyWriter> Participant::open_writer(TypeId type, const std::string& topic, const Qos& qos) {
  auto remote = make_writer(type, topic, qos);
  if (!inproc_enabled()) return remote;
  switch (type) {
#define LPZ_LOCAL_WRITER(Type, id) \
  case TypeId::id:                 \
    return std::make_unique<detail::LocalWriter<Type>>(detail::local_topic<Type>(vendor(), domain_, topic), qos, std::move(remote));
    LPZ_ALL_TOPIC_TYPES(LPZ_LOCAL_WRITER)
#undef LPZ_LOCAL_WRITER
  }
  throw std::logic_error("unknown topic type");
}

std::unique_ptr<detail::AnyReader> Participant::open_reader(TypeId type, const std::string& topic, const Qos& qos,
                                                            std::shared_ptr<Signal> signal) {
  if (!inproc_enabled()) return make_reader(type, topic, qos, std::move(signal));
  switch (type) {
#define LPZ_LOCAL_READER(Type, id)                                                                            \
  case TypeId::id: {                                                                                          \
    auto local = std::make_unique<detail::LocalReader<Type>>(detail::local_topic<Type>(vendor(), domain_, topic), \
                                                             qos, signal);                                    \
    local->attach(make_reader(type, topic, qos, detail::LocalReader<Type>::remote_signal(local->remote_pending(), signal))); \
    return local;                                                                                             \
  }
    LPZ_ALL_TOPIC_TYPES(LPZ_LOCAL_READER)
#undef LPZ_LOCAL_READER
  }
  throw std::logic_error("unknown topic type");
}

}  // namespace lpz::dds
