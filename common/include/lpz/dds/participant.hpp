// SPDX-License-Identifier: MIT
// The vendor-neutral DDS layer: a Participant makes typed Writers and Readers
// of the plain topic types in lpz/topics.hpp. Exactly two files know a vendor:
// common/src/dds/fastdds_participant.cpp and common/src/dds/cyclone_participant.cpp.
//
//   auto p = lpz::dds::Participant::create(Vendor::cyclone, domain, NetworkProfile::local(), "sim");
//   auto w = p->create_writer<lpz::SensorFrame>(lpz::topic::sensors("sc0"), lpz::qos::frames());
//   w.write(frame);
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <string>
#include <vector>

#include "lpz/dds/network.hpp"
#include "lpz/dds/qos.hpp"
#include "lpz/topic_types.hpp"
#include "lpz/topics.hpp"

namespace lpz::dds {

// One id per topic type (lpz/topic_types.hpp); adapters switch on it to pick the generated type.
enum class TypeId {
#define LPZ_DDS_TYPE_ID(Type, id) id,
  LPZ_ALL_TOPIC_TYPES(LPZ_DDS_TYPE_ID)
#undef LPZ_DDS_TYPE_ID
};

template <class T> struct TypeIdOf;
#define LPZ_DDS_TYPE_ID(Type, id) \
  template <> struct TypeIdOf<Type> { static constexpr TypeId value = TypeId::id; };
LPZ_ALL_TOPIC_TYPES(LPZ_DDS_TYPE_ID)
#undef LPZ_DDS_TYPE_ID

// A wake-up rung by the middleware when a reader has news (data, or a change
// in the writers it sees), or by a writer in this process delivering to it
// directly. Several readers may share one Signal, so one thread can wait for
// any of them (what a DDS WaitSet does, without vendor code).
class Signal {
 public:
  void notify();
  // Waits until notify() was called since the last wait returned true, or
  // until the timeout. Returns true if notified. Optionally spins first while
  // recent waits were short (adaptive, like an adaptive mutex): on an idle
  // many-core host that saves the wake-up of a sleeping thread; on two busy
  // cores it steals time from the middleware's receive threads and halved the
  // lockstep loop's rate (measured), hence off by default.
  bool wait(std::chrono::nanoseconds timeout);
  // The most wait() ever spins; default LPZ_SPIN_US, else 0 (never spin).
  void set_spin(std::chrono::microseconds spin) { spin_ = spin; }
  // A handler runs inside notify(), before any waiter wakes: on the
  // middleware's thread for remote samples, in the writer's thread for a
  // writer in this process. Answering there saves the hand-over to another
  // thread (the way ddsperf's pong answers in its listener). It may take from
  // its readers and write to other topics; it must be short and must not wait.
  // Calls never overlap and no lock is held while it runs: a notify() that
  // comes while it runs (from its own writes, e.g. sim -> agent -> sim in one
  // thread, or from another thread) makes it run once more when it returns,
  // instead of blocking. An empty handler removes it; set_handler returns once
  // no call is running (so never call it from the handler itself).
  void set_handler(std::function<void()> handler);
  bool has_handler() const { return has_handler_.load(std::memory_order_acquire); }

 private:
  std::mutex mutex_;  // guards the handler's state; waiters sleep on it
  std::condition_variable cv_;
  std::condition_variable handler_idle_;
  std::function<void()> handler_;
  std::atomic<bool> has_handler_{false};  // notify()'s fast path: no handler, so no lock needed
  std::atomic<int> waiters_{0};           // threads in wait()'s sleep: only then does notify() wake anyone
  bool handler_running_ = false;
  bool handler_again_ = false;  // notified while the handler ran: run it once more
  std::atomic<uint64_t> generation_{0};
  uint64_t seen_ = 0;
  std::chrono::microseconds spin_ = default_spin();
  double recent_wait_us_ = 1e9;  // moving average of how long waits took (starts: "long")
  static std::chrono::microseconds default_spin();
};

// In-process delivery (on unless LPZ_INPROC=0, read once per process): a
// writer hands its samples to the readers of its topic in this process
// (same vendor, same domain) directly, and the DDS endpoints of this process
// ignore each other. See docs/architecture.md, "The DDS layer".
bool inproc_enabled();

// Holds back the wake-ups of the in-process deliveries this thread makes while
// a batch is open: every reader signal without a handler that they rang is rung
// once, when the outermost batch of the thread closes (or when the thread
// waits on a Signal). The samples are in the readers' queues at once; only the
// waking waits. A server opens one around the publishing of a step, so a logger
// in its process wakes once per step for the frames of all robots, instead of
// at the first frame and again and again while they come. Handlers still run
// at once (a hosted agent answers inside the write); remote samples are not
// affected.
class DeliveryBatch {
 public:
  DeliveryBatch();
  ~DeliveryBatch();
  DeliveryBatch(const DeliveryBatch&) = delete;
  DeliveryBatch& operator=(const DeliveryBatch&) = delete;
};

namespace detail {
// Type-erased endpoints implemented by the adapters. `sample` points to the
// plain type that matches the endpoint's TypeId.
class AnyWriter {
 public:
  virtual ~AnyWriter() = default;
  virtual void write(const void* sample) = 0;
  virtual int matched_readers() const = 0;
  virtual bool wait_for_acks(std::chrono::milliseconds timeout) = 0;
  virtual void assert_liveliness() = 0;
};

// Rings a reader's signal for an in-process delivery: at once, or when this
// thread's DeliveryBatch closes.
void ring_local(const std::shared_ptr<Signal>& signal);

class AnyReader {
 public:
  virtual ~AnyReader() = default;
  // Appends up to `max` samples (0: all available) to the std::vector<T>
  // behind `out`; returns how many were appended.
  virtual std::size_t take(void* out, std::size_t max) = 0;
  virtual int matched_writers() const = 0;
  // Writers currently alive per their liveliness lease.
  virtual int alive_writers() const = 0;
};
}  // namespace detail

template <class T>
class Writer {
 public:
  Writer() = default;
  explicit Writer(std::unique_ptr<detail::AnyWriter> impl) : impl_(std::move(impl)) {}
  void write(const T& sample) { impl_->write(&sample); }
  int matched_readers() const { return impl_->matched_readers(); }
  // Waits until every matched reliable reader acknowledged all samples; false on timeout.
  bool wait_for_acks(std::chrono::milliseconds timeout) { return impl_->wait_for_acks(timeout); }
  // A writer with manual-by-topic liveliness says it is alive without writing (e.g. while its
  // robot's server is paused); call it well within the lease (every write says so too).
  void assert_liveliness() { impl_->assert_liveliness(); }
  // Waits until at least `count` readers are matched; returns false on timeout.
  bool wait_for_readers(int count, std::chrono::milliseconds timeout) const;
  explicit operator bool() const { return impl_ != nullptr; }

 private:
  std::unique_ptr<detail::AnyWriter> impl_;
};

template <class T>
class Reader {
 public:
  Reader() = default;
  Reader(std::unique_ptr<detail::AnyReader> impl, std::shared_ptr<Signal> signal)
      : impl_(std::move(impl)), signal_(std::move(signal)) {}

  // Appends what is available (up to max, 0 = all) to `out`.
  std::size_t take(std::vector<T>& out, std::size_t max = 0) { return impl_->take(&out, max); }
  std::vector<T> take() {
    std::vector<T> out;
    take(out);
    return out;
  }
  // Waits for news on this reader's signal (shared signals wake for any reader).
  bool wait(std::chrono::nanoseconds timeout) { return signal_->wait(timeout); }
  int matched_writers() const { return impl_->matched_writers(); }
  int alive_writers() const { return impl_->alive_writers(); }
  const std::shared_ptr<Signal>& signal() const { return signal_; }
  explicit operator bool() const { return impl_ != nullptr; }

 private:
  std::unique_ptr<detail::AnyReader> impl_;
  std::shared_ptr<Signal> signal_;
};

class Participant {
 public:
  // Creates a participant of `vendor` in `domain` (0..232) confined to
  // `network`. `name` identifies the process in vendor tools.
  // Throws std::runtime_error with the vendor's reason if that fails.
  static std::unique_ptr<Participant> create(Vendor vendor, int domain,
                                             NetworkProfile network, const std::string& name);
  virtual ~Participant() = default;

  virtual Vendor vendor() const = 0;
  int domain() const { return domain_; }

  template <class T>
  Writer<T> create_writer(const std::string& topic, const Qos& qos) {
    return Writer<T>(open_writer(TypeIdOf<T>::value, topic, qos));
  }
  // `signal`: share one to wait on several readers at once; null: a new one.
  template <class T>
  Reader<T> create_reader(const std::string& topic, const Qos& qos,
                          std::shared_ptr<Signal> signal = nullptr) {
    if (!signal) signal = std::make_shared<Signal>();
    return Reader<T>(open_reader(TypeIdOf<T>::value, topic, qos, signal), signal);
  }

 protected:
  explicit Participant(int domain) : domain_(domain) {}
  virtual std::unique_ptr<detail::AnyWriter> make_writer(TypeId type, const std::string& topic,
                                                         const Qos& qos) = 0;
  virtual std::unique_ptr<detail::AnyReader> make_reader(TypeId type, const std::string& topic,
                                                         const Qos& qos,
                                                         std::shared_ptr<Signal> signal) = 0;

 private:
  // The vendor's endpoint, joined to the process's local bus when in-process
  // delivery is on (participant.cpp).
  std::unique_ptr<detail::AnyWriter> open_writer(TypeId type, const std::string& topic, const Qos& qos);
  std::unique_ptr<detail::AnyReader> open_reader(TypeId type, const std::string& topic, const Qos& qos,
                                                 std::shared_ptr<Signal> signal);
  int domain_;
};

// Adapters (one per vendor); use Participant::create instead.
std::unique_ptr<Participant> create_fastdds_participant(int domain, const NetworkProfile& network,
                                                        const std::string& name);
std::unique_ptr<Participant> create_cyclone_participant(int domain, const NetworkProfile& network,
                                                        const std::string& name);

template <class T>
bool Writer<T>::wait_for_readers(int count, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_readers() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace lpz::dds
