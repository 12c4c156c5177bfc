// SPDX-License-Identifier: MIT
// The Cyclone DDS 0.10 adapter (C API): the only file that includes Cyclone headers.
#include <dds/dds.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <type_traits>

#include <spdlog/spdlog.h>

#include "dds/fields.hpp"
#include "lpz/dds/participant.hpp"

#include "lpz_cyclone/lpzdds.h"

namespace lpz::dds {
namespace {

std::string cyclone_error(const std::string& what, dds_return_t rc) {
  return "Cyclone DDS: " + what + ": " + dds_strretcode(rc);
}

// ---- plain -> wire: the wire sample points into the plain sample ---------------

// A vector cannot hold C arrays: a struct of one has the same layout.
struct IdBuf {
  lpzdds_Id id;
};
static_assert(sizeof(IdBuf) == sizeof(lpzdds_Id), "IdBuf must be laid out as lpzdds_Id");

// Scratch arrays for sequences of strings / structs, reused from write to write.
class WireArena {
 public:
  void reset() {
    std::apply([](auto&... pool) { ((pool.next = 0), ...); }, pools_);
  }
  // n elements of T, valid until the next reset().
  template <class T>
  T* array(std::size_t n) {
    auto& pool = std::get<Pool<T>>(pools_);
    if (pool.next == pool.arrays.size()) pool.arrays.emplace_back();
    auto& v = pool.arrays[pool.next++];
    v.resize(n);
    return v.data();
  }
  lpzdds_Id* ids(std::size_t n) { return &array<IdBuf>(n)->id; }

 private:
  template <class T>
  struct Pool {
    std::vector<std::vector<T>> arrays;
    std::size_t next = 0;
  };
  std::tuple<Pool<char*>, Pool<IdBuf>, Pool<lpzdds_Parameter>, Pool<lpzdds_BodyShape>, Pool<lpzdds_RaySensor>,
             Pool<lpzdds_DriveChange>>
      pools_;
};

template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
void put(const T& p, T& w, WireArena&) { w = p; }
template <class P, class W, std::enable_if_t<std::is_enum_v<P> && std::is_enum_v<W>, int> = 0>
void put(const P& p, W& w, WireArena&) { w = static_cast<W>(p); }
void put(const std::string& p, char*& w, WireArena&) { w = const_cast<char*>(p.c_str()); }
void put(const std::string& p, char (&w)[kMaxIdLength + 1], WireArena&) {
  if (p.size() > kMaxIdLength)
    throw std::invalid_argument("id '" + p + "' is longer than " + std::to_string(kMaxIdLength) + " characters");
  std::memcpy(w, p.c_str(), p.size() + 1);
}
template <std::size_t N>
void put(const std::array<double, N>& p, double (&w)[N], WireArena&) { std::copy(p.begin(), p.end(), w); }
void put(const std::vector<double>& p, dds_sequence_double& w, WireArena&) {
  w._buffer = const_cast<double*>(p.data());
  w._length = w._maximum = static_cast<uint32_t>(p.size());
  w._release = false;
}
void put(const std::vector<uint64_t>& p, dds_sequence_unsigned_long_long& w, WireArena&) {
  w._buffer = const_cast<uint64_t*>(p.data());
  w._length = w._maximum = static_cast<uint32_t>(p.size());
  w._release = false;
}
void put(const std::vector<std::string>& p, dds_sequence_string& w, WireArena& arena) {
  char** array = arena.array<char*>(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) array[i] = const_cast<char*>(p[i].c_str());
  w._buffer = array;
  w._length = w._maximum = static_cast<uint32_t>(p.size());
  w._release = false;
}

void put(const std::vector<std::string>& p, dds_sequence_lpzdds_Id& w, WireArena& arena) {
  lpzdds_Id* array = arena.ids(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) put(p[i], array[i], arena);
  w._buffer = array;
  w._length = w._maximum = static_cast<uint32_t>(p.size());
  w._release = false;
}

#define LPZ_PUT_FIELD(f) put(p.f, w.f, arena);
#define LPZ_NESTED_PUT(Type) \
  void put(const Type& p, lpzdds_##Type& w, WireArena& arena) { LPZ_FIELDS_##Type(LPZ_PUT_FIELD) }
LPZ_NESTED_PUT(Parameter)
LPZ_NESTED_PUT(BodyShape)
LPZ_NESTED_PUT(RaySensor)
LPZ_NESTED_PUT(DriveChange)
#undef LPZ_NESTED_PUT
// A sequence of nested structs (the arena holds the wire array until the next write).
template <class P, class Seq>
auto put(const std::vector<P>& p, Seq& w, WireArena& arena) -> decltype(w._release, void()) {
  using Element = std::remove_pointer_t<decltype(w._buffer)>;
  Element* array = arena.array<Element>(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) put(p[i], array[i], arena);
  w._buffer = array;
  w._length = w._maximum = static_cast<uint32_t>(p.size());
  w._release = false;
}

// ---- wire -> plain -------------------------------------------------------------------

template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
void get(const T& w, T& p) { p = w; }
template <class W, class P, std::enable_if_t<std::is_enum_v<P> && std::is_enum_v<W>, int> = 0>
void get(const W& w, P& p) { p = static_cast<P>(w); }
void get(char* const& w, std::string& p) { p.assign(w ? w : ""); }
void get(const char (&w)[kMaxIdLength + 1], std::string& p) { p.assign(w, strnlen(w, kMaxIdLength)); }
template <std::size_t N>
void get(const double (&w)[N], std::array<double, N>& p) { std::copy(w, w + N, p.begin()); }
void get(const dds_sequence_double& w, std::vector<double>& p) { p.assign(w._buffer, w._buffer + w._length); }
void get(const dds_sequence_unsigned_long_long& w, std::vector<uint64_t>& p) {
  p.assign(w._buffer, w._buffer + w._length);
}
void get(const dds_sequence_string& w, std::vector<std::string>& p) {
  p.resize(w._length);
  for (uint32_t i = 0; i < w._length; ++i) get(w._buffer[i], p[i]);
}
void get(const dds_sequence_lpzdds_Id& w, std::vector<std::string>& p) {
  p.resize(w._length);
  // (const: else the char* overload is as good a match as the array one)
  for (uint32_t i = 0; i < w._length; ++i) get(static_cast<const lpzdds_Id&>(w._buffer[i]), p[i]);
}
#define LPZ_GET_FIELD(f) get(w.f, p.f);
#define LPZ_NESTED_GET(Type) \
  void get(const lpzdds_##Type& w, Type& p) { LPZ_FIELDS_##Type(LPZ_GET_FIELD) }
LPZ_NESTED_GET(Parameter)
LPZ_NESTED_GET(BodyShape)
LPZ_NESTED_GET(RaySensor)
LPZ_NESTED_GET(DriveChange)
#undef LPZ_NESTED_GET
template <class Seq, class P>
auto get(const Seq& w, std::vector<P>& p) -> decltype(w._release, void()) {
  p.resize(w._length);
  for (uint32_t i = 0; i < w._length; ++i) get(w._buffer[i], p[i]);
}

#define LPZ_CONVERT(Type, id)                                                                          \
  [[maybe_unused]] void to_wire(const Type& p, lpzdds_##Type& w, WireArena& arena) {                   \
    LPZ_FIELDS_##Type(LPZ_PUT_FIELD)                                                                   \
  }                                                                                                    \
  [[maybe_unused]] void from_wire(const lpzdds_##Type& w, Type& p) { LPZ_FIELDS_##Type(LPZ_GET_FIELD) } \
  [[maybe_unused]] const dds_topic_descriptor_t* descriptor_of(const lpzdds_##Type*) { return &lpzdds_##Type##_desc; }
LPZ_ALL_TOPIC_TYPES(LPZ_CONVERT)
#undef LPZ_CONVERT
#undef LPZ_PUT_FIELD
#undef LPZ_GET_FIELD

// ---- QoS ----------------------------------------------------------------------------------

struct QosHandle {
  explicit QosHandle(const Qos& q) : qos(dds_create_qos()) {
    dds_qset_reliability(qos, q.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE
                                                                    : DDS_RELIABILITY_BEST_EFFORT,
                         DDS_SECS(1));
    const bool keep_last = q.history == History::keep_last;
    const auto history = keep_last ? DDS_HISTORY_KEEP_LAST : DDS_HISTORY_KEEP_ALL;
    dds_qset_history(qos, history, q.depth);
    if (q.durability == Durability::transient_local) {
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
      // Without this a Cyclone writer replays only the last sample per instance
      // to late joiners (measured; see docs/topics.md).
      dds_qset_durability_service(qos, 0, history, q.depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED);
    } else {
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    }
    if (q.liveliness_lease.count() > 0)
      dds_qset_liveliness(qos,
                          q.liveliness == Liveliness::manual_by_topic ? DDS_LIVELINESS_MANUAL_BY_TOPIC
                                                                      : DDS_LIVELINESS_AUTOMATIC,
                          DDS_MSECS(q.liveliness_lease.count()));
    // The layer delivers between the endpoints of this process itself (local_bus.hpp):
    // over DDS they neither match nor count each other.
    if (inproc_enabled()) dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PROCESS);
  }
  ~QosHandle() { dds_delete_qos(qos); }
  QosHandle(const QosHandle&) = delete;
  QosHandle& operator=(const QosHandle&) = delete;
  dds_qos_t* qos;
};

// ---- domains: Cyclone allows one configuration per domain id and process -----------------

std::string domain_config(const NetworkProfile& net) {
  std::ostringstream xml;
  xml << "<CycloneDDS><Domain id=\"any\"><General><Interfaces>";
  if (net.kind == NetworkProfile::Kind::local)
    xml << "<NetworkInterface name=\"lo\"/>";
  else
    xml << "<NetworkInterface name=\"" << net.interface << "\"/>";
  // Unicast discovery only: nothing is sent to multicast groups on any interface.
  xml << "</Interfaces><AllowMulticast>false</AllowMulticast></General>"
      << "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
      << "<MaxAutoParticipantIndex>99</MaxAutoParticipantIndex>"
      // The participant lease of Fast DDS's participants too (5 s): a peer cut off
      // for less (a pulled cable, a dropped WiFi) is not forgotten, so nothing has
      // to be discovered again when it is back; a Fast DDS sim that forgot a Cyclone
      // logger did not always learn its readers again. A dead driver is noticed by
      // its motor writer's own lease (manual by topic, 500 ms), not by this one.
      // Cyclone announces a participant at 4/5 of its lease unless told to do it
      // sooner: twice a second, as it did with the shorter lease, so that a peer
      // that starts late (or lost a handshake message) learns of us as fast.
      << "<LeaseDuration>5s</LeaseDuration><SPDPInterval>0.5s</SPDPInterval><Peers>";
  if (net.kind == NetworkProfile::Kind::local)
    xml << "<Peer address=\"127.0.0.1\"/>";
  else
    for (const auto& peer : net.peers) xml << "<Peer address=\"" << peer << "\"/>";
  xml << "</Peers></Discovery></Domain></CycloneDDS>";
  return xml.str();
}

class DomainRegistry {
 public:
  static DomainRegistry& instance() {
    static DomainRegistry registry;
    return registry;
  }
  void acquire(int domain, const NetworkProfile& net) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string config = domain_config(net);
    auto it = domains_.find(domain);
    if (it != domains_.end()) {
      if (it->second.config != config)
        throw std::runtime_error("Cyclone DDS: domain " + std::to_string(domain) +
                                 " is already open in this process with another network profile");
      ++it->second.users;
      return;
    }
    const dds_entity_t handle = dds_create_domain(static_cast<dds_domainid_t>(domain), config.c_str());
    if (handle < 0) throw std::runtime_error(cyclone_error("cannot create domain " + std::to_string(domain), handle));
    domains_[domain] = Entry{handle, config, 1};
  }
  void release(int domain) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = domains_.find(domain);
    if (it == domains_.end() || --it->second.users > 0) return;
    dds_delete(it->second.handle);
    domains_.erase(it);
  }

 private:
  struct Entry {
    dds_entity_t handle;
    std::string config;
    int users;
  };
  std::mutex mutex_;
  std::map<int, Entry> domains_;
};

// ---- endpoints ----------------------------------------------------------------------------

struct CycloneContext {
  int domain = -1;  // set once the domain is acquired
  dds_entity_t participant = 0;
  std::mutex mutex;  // guards topics
  std::map<std::string, dds_entity_t> topics;
  SecurityProfile security;  // resolved; for the hint when access control refuses an endpoint

  ~CycloneContext() {
    if (participant > 0) dds_delete(participant);
    if (domain >= 0) DomainRegistry::instance().release(domain);
  }

  dds_entity_t topic(const std::string& name, const dds_topic_descriptor_t* desc) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = topics.find(name);
    if (it != topics.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr);
    if (t < 0) throw std::runtime_error(cyclone_error("cannot create topic '" + name + "'", t));
    topics.emplace(name, t);
    return t;
  }
};

extern "C" void lpz_cyclone_writer_matched(dds_entity_t, const dds_publication_matched_status_t status, void* arg) {
  static_cast<std::atomic<int>*>(arg)->store(static_cast<int>(status.current_count));
}

template <class Plain, class Wire>
class CycloneWriter final : public detail::AnyWriter {
 public:
  CycloneWriter(std::shared_ptr<CycloneContext> ctx, const std::string& topic, const Qos& qos)
      : ctx_(std::move(ctx)) {
    QosHandle q(qos);
    // The matched count is kept from the listener: in-process delivery asks for it
    // at every write, and Cyclone's status call costs about half a microsecond.
    dds_listener_t* listener = dds_create_listener(matched_.get());
    dds_lset_publication_matched(listener, lpz_cyclone_writer_matched);
    writer_ = dds_create_writer(ctx_->participant, ctx_->topic(topic, descriptor_of(&wire_)), q.qos, listener);
    dds_delete_listener(listener);  // the writer keeps its own copy
    if (writer_ < 0)
      throw std::runtime_error(cyclone_error("cannot create a writer on '" + topic + "'", writer_) +
                               ctx_->security.refusal_hint(topic, true));
  }
  ~CycloneWriter() override { dds_delete(writer_); }

  void write(const void* sample) override {
    std::lock_guard<std::mutex> lock(mutex_);
    arena_.reset();
    to_wire(*static_cast<const Plain*>(sample), wire_, arena_);
    const dds_return_t rc = dds_write(writer_, &wire_);
    if (rc != DDS_RETCODE_OK) throw std::runtime_error(cyclone_error("write failed", rc));
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  int matched_readers() const override { return matched_->load(); }
  void assert_liveliness() override { dds_assert_liveliness(writer_); }

 private:
  std::shared_ptr<CycloneContext> ctx_;
  std::unique_ptr<std::atomic<int>> matched_ = std::make_unique<std::atomic<int>>(0);  // outlives the writer's listener
  dds_entity_t writer_ = 0;
  std::mutex mutex_;
  Wire wire_{};
  WireArena arena_;
};

extern "C" void lpz_cyclone_notify(dds_entity_t, void* arg) { static_cast<Signal*>(arg)->notify(); }
extern "C" void lpz_cyclone_liveliness(dds_entity_t, const dds_liveliness_changed_status_t, void* arg) {
  static_cast<Signal*>(arg)->notify();
}
extern "C" void lpz_cyclone_matched(dds_entity_t, const dds_subscription_matched_status_t, void* arg) {
  static_cast<Signal*>(arg)->notify();
}

template <class Plain, class Wire>
class CycloneReader final : public detail::AnyReader {
 public:
  CycloneReader(std::shared_ptr<CycloneContext> ctx, const std::string& topic, const Qos& qos,
                std::shared_ptr<Signal> signal)
      : ctx_(std::move(ctx)), signal_(std::move(signal)) {
    QosHandle q(qos);
    dds_listener_t* listener = dds_create_listener(signal_.get());
    dds_lset_data_available(listener, lpz_cyclone_notify);
    dds_lset_liveliness_changed(listener, lpz_cyclone_liveliness);
    dds_lset_subscription_matched(listener, lpz_cyclone_matched);
    Wire* type_tag = nullptr;
    reader_ = dds_create_reader(ctx_->participant, ctx_->topic(topic, descriptor_of(type_tag)), q.qos, listener);
    dds_delete_listener(listener);  // the reader keeps its own copy
    if (reader_ < 0)
      throw std::runtime_error(cyclone_error("cannot create a reader on '" + topic + "'", reader_) +
                               ctx_->security.refusal_hint(topic, false));
  }
  ~CycloneReader() override { dds_delete(reader_); }

  std::size_t take(void* out, std::size_t max) override {
    auto& samples = *static_cast<std::vector<Plain>*>(out);
    constexpr int kBatch = 64;
    void* loans[kBatch];
    dds_sample_info_t infos[kBatch];
    std::size_t n = 0;
    for (;;) {
      const std::size_t want = max == 0 ? kBatch : std::min<std::size_t>(kBatch, max - n);
      if (want == 0) break;
      loans[0] = nullptr;  // null: Cyclone lends its own samples, no copy into ours
      const int got = dds_take(reader_, loans, infos, want, static_cast<uint32_t>(want));
      if (got <= 0) break;
      for (int i = 0; i < got; ++i) {
        if (!infos[i].valid_data) continue;
        samples.emplace_back();
        from_wire(*static_cast<const Wire*>(loans[i]), samples.back());
        ++n;
      }
      dds_return_loan(reader_, loans, got);
      if (got < static_cast<int>(want)) break;
    }
    return n;
  }
  int matched_writers() const override {
    dds_subscription_matched_status_t status{};
    dds_get_subscription_matched_status(reader_, &status);
    return static_cast<int>(status.current_count);
  }
  int alive_writers() const override {
    dds_liveliness_changed_status_t status{};
    dds_get_liveliness_changed_status(reader_, &status);
    return static_cast<int>(status.alive_count);
  }

 private:
  std::shared_ptr<CycloneContext> ctx_;
  std::shared_ptr<Signal> signal_;
  dds_entity_t reader_ = 0;
};

// DDS Security as participant QoS properties: Cyclone loads its plugin
// libraries by name; files are passed as file: URIs of absolute paths.
void add_security(dds_qos_t* qos, const SecurityProfile& sec) {
  if (!sec.enabled) return;
  const std::pair<const char*, const char*> plugins[] = {
      {"auth", "authentication"}, {"access", "access_control"}, {"crypto", "crypto"}};
  for (const auto& [key, what] : plugins) {
    const std::string base = std::string("dds.sec.") + key + ".library.";
    const std::string lib = std::string("dds_security_") + (std::string(key) == "access" ? "ac" : key);
    dds_qset_prop(qos, (base + "path").c_str(), lib.c_str());
    dds_qset_prop(qos, (base + "init").c_str(), (std::string("init_") + what).c_str());
    dds_qset_prop(qos, (base + "finalize").c_str(), (std::string("finalize_") + what).c_str());
  }
  auto file = [](const std::string& path) { return "file:" + path; };
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", file(sec.ca).c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", file(sec.identity_cert).c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", file(sec.identity_key).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", file(sec.permissions_ca).c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", file(sec.governance).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", file(sec.permissions).c_str());
}

class CycloneParticipant final : public Participant {
 public:
  CycloneParticipant(int domain, const NetworkProfile& net, const std::string& name)
      : Participant(domain), ctx_(std::make_shared<CycloneContext>()) {
    const SecurityProfile security = net.security.resolved(name, Vendor::cyclone);  // throws before anything is opened
    DomainRegistry::instance().acquire(domain, net);
    ctx_->domain = domain;
    dds_qos_t* qos = dds_create_qos();
    add_security(qos, security);
    ctx_->participant = dds_create_participant(static_cast<dds_domainid_t>(domain), qos, nullptr);
    dds_delete_qos(qos);
    if (ctx_->participant < 0)
      throw std::runtime_error(cyclone_error("cannot create a participant in domain " + std::to_string(domain) +
                                                 " (" + net.describe() + ")" +
                                                 (security.enabled ? " (check the security files: certificate "
                                                                     "signed by the CA, key matching it, governance "
                                                                     "and permissions signed and valid now)"
                                                                   : ""),
                                             ctx_->participant));
    if (security.enabled) spdlog::info("DDS Security on: identity '{}' ({})", security.identity, security.identity_cert);
    ctx_->security = security;
  }

  Vendor vendor() const override { return Vendor::cyclone; }

 protected:
  std::unique_ptr<detail::AnyWriter> make_writer(TypeId type, const std::string& topic, const Qos& qos) override {
    switch (type) {
#define LPZ_WRITER_CASE(Type, id) \
  case TypeId::id:                \
    return std::make_unique<CycloneWriter<Type, lpzdds_##Type>>(ctx_, topic, qos);
      LPZ_ALL_TOPIC_TYPES(LPZ_WRITER_CASE)
#undef LPZ_WRITER_CASE
    }
    throw std::logic_error("unknown topic type");
  }
  std::unique_ptr<detail::AnyReader> make_reader(TypeId type, const std::string& topic, const Qos& qos,
                                                 std::shared_ptr<Signal> signal) override {
    switch (type) {
#define LPZ_READER_CASE(Type, id) \
  case TypeId::id:                \
    return std::make_unique<CycloneReader<Type, lpzdds_##Type>>(ctx_, topic, qos, std::move(signal));
      LPZ_ALL_TOPIC_TYPES(LPZ_READER_CASE)
#undef LPZ_READER_CASE
    }
    throw std::logic_error("unknown topic type");
  }

 private:
  std::shared_ptr<CycloneContext> ctx_;
};

}  // namespace

std::unique_ptr<Participant> create_cyclone_participant(int domain, const NetworkProfile& network,
                                                        const std::string& name) {
  return std::make_unique<CycloneParticipant>(domain, network, name);
}

}  // namespace lpz::dds
