// SPDX-License-Identifier: MIT
// In-process delivery: the writers and readers of one topic (same vendor, same
// domain) in this process hand samples to each other directly, above both
// vendor adapters. A local write copies the plain sample into each local
// reader's queue and rings its Signal in the writer's thread: no
// serialization, no socket, no middleware thread. Every endpoint still has its
// vendor endpoint for peers in other processes; the adapters make those ignore
// the endpoints of this process (Cyclone: ignorelocal; Fast DDS: participants
// that filter their own process), so nothing arrives twice.
//
// Lock order: topic -> writer -> reader queue. No lock is held while a
// Signal is rung (its handler may write to other local topics).
#pragma once

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "dds/fields.hpp"
#include "lpz/dds/participant.hpp"

namespace lpz::dds::detail {

// Whether a reader with `reader` QoS receives from a writer with `writer` QoS
// (the DDS requested/offered rules for the policies Qos has).
bool qos_compatible(const Qos& writer, const Qos& reader);

// ---- per type: instance key and the wire's checks -------------------------------------

template <class T> std::string instance_key(const T& sample);
template <class T> void check_ids(const T& sample);

void check_id_length(const std::string& id);  // throws std::invalid_argument as the adapters do

#define LPZ_KEY_PART(f) key += sample.f, key += '\x1f';
#define LPZ_CHECK_ID(f) check_id_length(sample.f);
#define LPZ_KEY_OF(Type, id)                                                        \
  template <> inline std::string instance_key<Type>(const Type& sample) {            \
    std::string key;                                                                \
    LPZ_KEYS_##Type(LPZ_KEY_PART) return key;                                        \
  }                                                                                 \
  template <> inline void check_ids<Type>(const Type& sample) {                      \
    LPZ_KEYS_##Type(LPZ_CHECK_ID) LPZ_IDS_##Type(LPZ_CHECK_ID)                        \
  }
LPZ_ALL_TOPIC_TYPES(LPZ_KEY_OF)
#undef LPZ_KEY_OF
#undef LPZ_CHECK_ID
#undef LPZ_KEY_PART

// ---- a history: keep last `depth` per instance, or keep all -----------------------------

// A FIFO of entries in a ring of slots that keep their storage: an entry popped
// or erased leaves its buffers in its slot, and the next push into that slot
// assigns into them. So a writer that copies samples into its readers' queues
// allocates nothing once they are warm (a std::deque allocated a block every
// few samples, freed by the reader's thread), and a sample's own buffers are
// allocated and freed by the thread that takes it, never the writer's.
template <class Entry>
class SlotRing {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  Entry& operator[](std::size_t i) { return slots_[(head_ + i) % slots_.size()]; }
  const Entry& operator[](std::size_t i) const { return slots_[(head_ + i) % slots_.size()]; }
  // The slot after the last entry, holding what an earlier entry left there; it becomes the last.
  Entry& push_back_slot() {
    if (size_ == slots_.size()) grow();
    return (*this)[size_++];
  }
  void pop_front() {
    head_ = (head_ + 1) % slots_.size();
    --size_;
  }
  // Removes entry i; its slot moves to just after the (new) last entry.
  void erase(std::size_t i) {
    for (std::size_t j = i; j + 1 < size_; ++j) std::swap((*this)[j], (*this)[j + 1]);
    --size_;
  }

 private:
  void grow() {
    std::vector<Entry> bigger(std::max<std::size_t>(4, 2 * slots_.size()));
    for (std::size_t i = 0; i < slots_.size(); ++i) bigger[i] = std::move((*this)[i]);
    slots_ = std::move(bigger);
    head_ = 0;
  }
  std::vector<Entry> slots_;
  std::size_t head_ = 0, size_ = 0;
};

// Keep all is unbounded here (as Cyclone's): a reader that does not take grows
// rather than loses samples; the servers' flow control bounds how far loggers lag.
template <class Entry>
class SampleHistory {
 public:
  explicit SampleHistory(const Qos& qos)
      : keep_last_(qos.history == History::keep_last), depth_(static_cast<std::size_t>(std::max(qos.depth, 1))) {}

  // Appends; keep last drops the oldest of the same instance beyond the depth.
  // `fill` assigns the sample into an entry that may hold an older one's buffers.
  template <class Fill>
  void append(const std::string& key, Fill&& fill) {
    if (keep_last_) {
      std::size_t& count = count_of(key);
      if (count >= depth_) {
        std::size_t i = 0;
        while (entries_[i].key != key) ++i;  // the oldest of this instance (the front for one instance)
        if (i == 0) entries_.pop_front();
        else entries_.erase(i);
        --count;
      }
      ++count;
    }
    Entry& e = entries_.push_back_slot();
    e.key = key;
    fill(e);
  }
  // Removes up to max (0 = all) of the oldest entries, handing each to `out`,
  // which copies what it needs (the entry's storage stays for a later append).
  template <class Out>
  std::size_t take(std::size_t max, Out&& out) {
    std::size_t n = 0;
    while (!entries_.empty() && (max == 0 || n < max)) {
      const Entry& e = entries_[0];
      if (keep_last_) {
        auto c = counts_.find(e.key);
        if (--c->second == 0) {
          if (last_count_ == &*c) last_count_ = nullptr;
          counts_.erase(c);
        }
      }
      out(e);
      entries_.pop_front();
      ++n;
    }
    return n;
  }
  template <class Visit>
  void for_each(Visit&& visit) {
    for (std::size_t i = 0; i < entries_.size(); ++i) visit(entries_[i]);
  }
  std::size_t size() const { return entries_.size(); }

 private:
  // The count of an instance; a writer of one instance asks for the same key every time.
  std::size_t& count_of(const std::string& key) {
    if (last_count_ == nullptr || last_count_->first != key) last_count_ = &*counts_.try_emplace(key).first;
    return last_count_->second;
  }
  bool keep_last_;
  std::size_t depth_;
  SlotRing<Entry> entries_;
  std::map<std::string, std::size_t> counts_;  // entries per instance (keep last)
  std::pair<const std::string, std::size_t>* last_count_ = nullptr;  // the last one asked for
};

template <class T>
struct Sample {
  std::string key;
  T value;
  bool on_wire = false;  // writers' histories: also written through DDS
};

// ---- a local reader's queue ----------------------------------------------------------

template <class T>
class LocalReaderState {
 public:
  LocalReaderState(const Qos& reader_qos, std::shared_ptr<Signal> reader_signal)
      : qos(reader_qos), signal(std::move(reader_signal)), queue_(reader_qos) {}

  void push(const std::string& key, const T& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.append(key, [&](Sample<T>& s) { s.value = sample; });
  }
  std::size_t take(std::vector<T>& out, std::size_t max) {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.take(max, [&](const Sample<T>& s) { out.push_back(s.value); });
  }

  const Qos qos;
  const std::shared_ptr<Signal> signal;
  std::atomic<int> local_writers{0};

 private:
  std::mutex mutex_;
  SampleHistory<Sample<T>> queue_;
};

template <class T>
using ReaderList = std::vector<std::shared_ptr<LocalReaderState<T>>>;

// ---- a local writer: its matched local readers and, if transient local, its history ----

template <class T>
class LocalWriterState {
 public:
  explicit LocalWriterState(const Qos& writer_qos) : qos(writer_qos), history(writer_qos) {}
  const Qos qos;
  std::mutex mutex;  // guards readers, history, remote_before
  std::shared_ptr<const ReaderList<T>> readers = std::make_shared<const ReaderList<T>>();
  SampleHistory<Sample<T>> history;
  bool remote_before = false;  // the last write found a remote reader
};

// ---- one topic in this process ------------------------------------------------------

template <class T>
class LocalTopic {
 public:
  // Adds a reader: it matches the local writers now, and a transient-local one
  // gets their histories first. Rings the reader's signal if anything matched.
  void add(const std::shared_ptr<LocalReaderState<T>>& reader) {
    bool news = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      readers_.push_back(reader);
      for (auto& writer : writers_) {
        if (!qos_compatible(writer->qos, reader->qos)) continue;
        std::lock_guard<std::mutex> wlock(writer->mutex);
        if (reader->qos.durability == Durability::transient_local)
          writer->history.for_each([&](const Sample<T>& s) { reader->push(s.key, s.value); });
        auto list = std::make_shared<ReaderList<T>>(*writer->readers);
        list->push_back(reader);
        writer->readers = std::move(list);
        reader->local_writers.fetch_add(1);
        news = true;
      }
    }
    if (news) reader->signal->notify();
  }
  void remove(const std::shared_ptr<LocalReaderState<T>>& reader) {
    std::lock_guard<std::mutex> lock(mutex_);
    erase_from(readers_, reader);
    for (auto& writer : writers_) {
      std::lock_guard<std::mutex> wlock(writer->mutex);
      auto list = std::make_shared<ReaderList<T>>(*writer->readers);
      if (erase_from(*list, reader)) writer->readers = std::move(list);
    }
  }
  // Adds a writer: the compatible local readers match it (and are told).
  void add(const std::shared_ptr<LocalWriterState<T>>& writer) {
    ReaderList<T> told;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writers_.push_back(writer);
      auto list = std::make_shared<ReaderList<T>>();
      for (auto& reader : readers_)
        if (qos_compatible(writer->qos, reader->qos)) list->push_back(reader);
      for (auto& reader : *list) reader->local_writers.fetch_add(1);
      std::lock_guard<std::mutex> wlock(writer->mutex);
      told = *list;
      writer->readers = std::move(list);
    }
    for (auto& reader : told) reader->signal->notify();
  }
  // Removes a writer: its readers stop counting it (as DDS unmatches a writer
  // whose process died) and are told.
  void remove(const std::shared_ptr<LocalWriterState<T>>& writer) {
    std::shared_ptr<const ReaderList<T>> told;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      erase_from(writers_, writer);
      std::lock_guard<std::mutex> wlock(writer->mutex);
      told = writer->readers;
      writer->readers = std::make_shared<const ReaderList<T>>();
      for (auto& reader : *told) reader->local_writers.fetch_sub(1);
    }
    for (auto& reader : *told) reader->signal->notify();
  }

 private:
  template <class List, class Item>
  static bool erase_from(List& list, const Item& item) {
    for (auto it = list.begin(); it != list.end(); ++it)
      if (*it == item) {
        list.erase(it);
        return true;
      }
    return false;
  }
  std::mutex mutex_;
  std::vector<std::shared_ptr<LocalWriterState<T>>> writers_;
  ReaderList<T> readers_;
};

// The process-wide registry of local topics by vendor, domain and name
// (participant.cpp). Throws if the topic is in use with another type.
std::shared_ptr<void> local_topic(Vendor vendor, int domain, const std::string& topic, TypeId type,
                                  std::shared_ptr<void> (*make)());

template <class T>
std::shared_ptr<LocalTopic<T>> local_topic(Vendor vendor, int domain, const std::string& topic) {
  return std::static_pointer_cast<LocalTopic<T>>(local_topic(
      vendor, domain, topic, TypeIdOf<T>::value, [] { return std::shared_ptr<void>(std::make_shared<LocalTopic<T>>()); }));
}

// ---- the endpoints Participant hands out when in-process delivery is on ------------

template <class T>
class LocalWriter final : public AnyWriter {
 public:
  LocalWriter(std::shared_ptr<LocalTopic<T>> topic, const Qos& qos, std::unique_ptr<AnyWriter> remote)
      : topic_(std::move(topic)), state_(std::make_shared<LocalWriterState<T>>(qos)), remote_(std::move(remote)) {
    topic_->add(state_);
  }
  ~LocalWriter() override { topic_->remove(state_); }

  void write(const void* p) override {
    const T& sample = *static_cast<const T*>(p);
    check_ids(sample);
    const std::string key = instance_key(sample);
    std::shared_ptr<const ReaderList<T>> readers;
    {
      // The DDS write happens under the writer's lock, so remote readers see
      // this writer's samples in order even when a local reader's handler
      // writes again through this writer (from inside the notify below).
      std::lock_guard<std::mutex> lock(state_->mutex);
      const bool keep = state_->qos.durability == Durability::transient_local;
      const bool remote = !skips_dds() || remote_->matched_readers() > 0;
      if (remote && keep && state_->qos.periodic && !state_->remote_before) replay_history();
      state_->remote_before = remote;
      if (remote) remote_->write(p);
      if (keep) state_->history.append(key, [&](Sample<T>& s) {
        s.value = sample;
        s.on_wire = remote;
      });
      readers = state_->readers;
    }
    for (auto& reader : *readers) reader->push(key, sample);
    for (auto& reader : *readers) ring_local(reader->signal);
  }
  // Local readers are delivered to at write(): only remote ones may lag.
  bool wait_for_acks(std::chrono::milliseconds timeout) override { return remote_->wait_for_acks(timeout); }
  // Local readers count a local writer alive as long as it exists: only remote ones are told.
  void assert_liveliness() override { remote_->assert_liveliness(); }
  int matched_readers() const override {
    std::shared_ptr<const ReaderList<T>> readers;
    {
      std::lock_guard<std::mutex> lock(state_->mutex);
      readers = state_->readers;
    }
    return static_cast<int>(readers->size()) + remote_->matched_readers();
  }

 private:
  // Volatile writers, and transient-local ones written often, write through DDS
  // only while a reader in another process is matched.
  bool skips_dds() const {
    return state_->qos.durability == Durability::volatile_ || state_->qos.periodic;
  }
  // A remote reader appeared: it gets what it missed of the kept history.
  void replay_history() {
    state_->history.for_each([&](Sample<T>& s) {
      if (s.on_wire) return;
      remote_->write(&s.value);
      s.on_wire = true;
    });
  }

  std::shared_ptr<LocalTopic<T>> topic_;
  std::shared_ptr<LocalWriterState<T>> state_;
  std::unique_ptr<AnyWriter> remote_;
};

template <class T>
class LocalReader final : public AnyReader {
 public:
  // `signal` is the user's; the vendor reader rings `remote_signal`, which
  // notes that DDS has news and passes the ring on.
  LocalReader(std::shared_ptr<LocalTopic<T>> topic, const Qos& qos, std::shared_ptr<Signal> signal)
      : topic_(std::move(topic)), state_(std::make_shared<LocalReaderState<T>>(qos, signal)) {}
  // Joins the topic once the vendor reader exists (its transient-local history comes first).
  void attach(std::unique_ptr<AnyReader> remote) {
    remote_ = std::move(remote);
    topic_->add(state_);
  }
  ~LocalReader() override { topic_->remove(state_); }

  static std::shared_ptr<Signal> remote_signal(std::shared_ptr<std::atomic<bool>> pending, std::shared_ptr<Signal> user) {
    auto s = std::make_shared<Signal>();
    s->set_handler([pending = std::move(pending), user = std::move(user)] {
      pending->store(true, std::memory_order_release);
      user->notify();
    });
    return s;
  }
  const std::shared_ptr<std::atomic<bool>>& remote_pending() const { return remote_pending_; }

  std::size_t take(void* out, std::size_t max) override {
    auto& samples = *static_cast<std::vector<T>*>(out);
    std::size_t n = state_->take(samples, max);
    if (max != 0 && n >= max) return n;
    // Ask DDS only when its reader rang since the last take (saves a vendor take per local sample).
    if (remote_pending_->exchange(false, std::memory_order_acq_rel)) {
      const std::size_t want = max == 0 ? 0 : max - n;
      const std::size_t got = remote_->take(out, want);
      n += got;
      if (want != 0 && got == want) remote_pending_->store(true);  // maybe more left
    }
    return n;
  }
  int matched_writers() const override { return state_->local_writers.load() + remote_->matched_writers(); }
  // A local writer is alive while it exists: its death is this process's.
  int alive_writers() const override { return state_->local_writers.load() + remote_->alive_writers(); }

 private:
  std::shared_ptr<LocalTopic<T>> topic_;
  std::shared_ptr<LocalReaderState<T>> state_;
  std::shared_ptr<std::atomic<bool>> remote_pending_ = std::make_shared<std::atomic<bool>>(true);
  std::unique_ptr<AnyReader> remote_;
};

}  // namespace lpz::dds::detail
