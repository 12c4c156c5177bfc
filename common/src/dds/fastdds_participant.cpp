// SPDX-License-Identifier: MIT
// The Fast DDS 2.9 adapter: the only file that includes Fast DDS headers.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <type_traits>

#include <spdlog/spdlog.h>

#include "dds/fields.hpp"
#include "lpz/dds/participant.hpp"
#include "lpz_fastdds/lpzdds.h"
#include "lpz_fastdds/lpzddsPubSubTypes.h"

namespace lpz::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps;
using Id = frtps::fixed_string<kMaxIdLength>;

// ---- plain <-> wire conversion, generic over field types ------------------

template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
void put(const T& p, T& w) { w = p; }
template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
void get(const T& w, T& p) { p = w; }
// Plain enums are `enum class : int32_t`, generated ones `enum : uint32_t`.
template <class P, class W, std::enable_if_t<std::is_enum_v<P> && std::is_enum_v<W>, int> = 0>
void put(const P& p, W& w) { w = static_cast<W>(p); }
template <class W, class P, std::enable_if_t<std::is_enum_v<P> && std::is_enum_v<W>, int> = 0>
void get(const W& w, P& p) { p = static_cast<P>(w); }
void put(const std::string& p, std::string& w) { w = p; }
void get(const std::string& w, std::string& p) { p = w; }
void put(const std::string& p, Id& w) {
  // fixed_string would truncate silently; a truncated key names another robot.
  if (p.size() > kMaxIdLength)
    throw std::invalid_argument("id '" + p + "' is longer than " + std::to_string(kMaxIdLength) + " characters");
  w = p;
}
void get(const Id& w, std::string& p) { p = w.to_string(); }
void put(const std::vector<double>& p, std::vector<double>& w) { w = p; }
void get(const std::vector<double>& w, std::vector<double>& p) { p = w; }
template <std::size_t N>
void put(const std::array<double, N>& p, std::array<double, N>& w) { w = p; }
template <std::size_t N>
void get(const std::array<double, N>& w, std::array<double, N>& p) { p = w; }
void put(const std::vector<std::string>& p, std::vector<std::string>& w) { w = p; }
void get(const std::vector<std::string>& w, std::vector<std::string>& p) { p = w; }

void put(const std::vector<std::string>& p, std::vector<Id>& w) {
  w.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) put(p[i], w[i]);
}
void get(const std::vector<Id>& w, std::vector<std::string>& p) {
  p.resize(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) get(w[i], p[i]);
}

#define LPZ_PUT_FIELD(f) put(p.f, w.f());
#define LPZ_GET_FIELD(f) get(w.f(), p.f);
// Structs nested in topic types (sequences of them below).
#define LPZ_NESTED(Type)                                                              \
  void put(const Type& p, lpzdds::Type& w) { LPZ_FIELDS_##Type(LPZ_PUT_FIELD) } \
  void get(const lpzdds::Type& w, Type& p) { LPZ_FIELDS_##Type(LPZ_GET_FIELD) }
LPZ_NESTED(Parameter)
LPZ_NESTED(BodyShape)
LPZ_NESTED(RaySensor)
LPZ_NESTED(DriveChange)
#undef LPZ_NESTED
template <class P, class W>
void put(const std::vector<P>& p, std::vector<W>& w) {
  w.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) put(p[i], w[i]);
}
template <class W, class P>
void get(const std::vector<W>& w, std::vector<P>& p) {
  p.resize(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) get(w[i], p[i]);
}

#define LPZ_CONVERT(Type, id)                                                    \
  [[maybe_unused]] void to_wire(const Type& p, lpzdds::Type& w) { LPZ_FIELDS_##Type(LPZ_PUT_FIELD) } \
  [[maybe_unused]] void from_wire(const lpzdds::Type& w, Type& p) { LPZ_FIELDS_##Type(LPZ_GET_FIELD) }
LPZ_ALL_TOPIC_TYPES(LPZ_CONVERT)
#undef LPZ_CONVERT
#undef LPZ_PUT_FIELD
#undef LPZ_GET_FIELD

// ---- QoS ---------------------------------------------------------------------

frtps::Duration_t to_duration(std::chrono::milliseconds ms) {
  return frtps::Duration_t(static_cast<double>(ms.count()) / 1000.0);
}

template <class EndpointQos>
void apply_common(const Qos& q, EndpointQos& out) {
  out.reliability().kind = q.reliability == Reliability::reliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                  : fdds::BEST_EFFORT_RELIABILITY_QOS;
  out.durability().kind = q.durability == Durability::transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                      : fdds::VOLATILE_DURABILITY_QOS;
  out.history().kind = q.history == History::keep_last ? fdds::KEEP_LAST_HISTORY_QOS : fdds::KEEP_ALL_HISTORY_QOS;
  out.history().depth = q.depth;
  // Fast DDS defaults to 10 instances and 400 samples per instance: too few
  // for 50 robots on one keyed topic, or for a keep-all reader of a fast stream.
  // (Fast DDS 2.9 fails every write when these are LENGTH_UNLIMITED: finite limits.)
  constexpr int32_t kMaxInstances = 4096;
  constexpr int32_t kMaxKeepAll = 1 << 20;
  auto& limits = out.resource_limits();
  limits.max_instances = kMaxInstances;
  limits.max_samples_per_instance = q.history == History::keep_last ? q.depth : kMaxKeepAll;
  limits.max_samples = q.history == History::keep_last ? kMaxInstances * q.depth : kMaxKeepAll;
  // A Fast DDS reader tracks its writers' liveliness (alive_writers) only when it asks for a finite
  // lease itself, and it times each writer by that lease and kind of its own, not by the writer's;
  // without one, a silent writer is noticed only when its participant's lease (below) ends. And
  // with automatic liveliness, an automatic assertion from any participant renews every automatic
  // writer it tracks: one live process keeps a stopped one alive. Manual by topic is judged per
  // writer. So a reader that must notice a silent writer in time asks for manual-by-topic liveliness
  // with the writer's lease (qos::motor_reader). Cyclone tracks every writer by the writer's lease.
  // Automatic writers assert it four times per lease.
  if (q.liveliness_lease.count() > 0) {
    out.liveliness().kind = q.liveliness == Liveliness::manual_by_topic ? fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS
                                                                        : fdds::AUTOMATIC_LIVELINESS_QOS;
    out.liveliness().lease_duration = to_duration(q.liveliness_lease);
    out.liveliness().announcement_period = to_duration(q.liveliness_lease / 4);
  }
}

fdds::DataWriterQos writer_qos(const Qos& q) {
  fdds::DataWriterQos out = fdds::DATAWRITER_QOS_DEFAULT;
  apply_common(q, out);
  // The default 3 s heartbeat would make a lost packet stall a lockstep loop for seconds.
  out.reliable_writer_qos().times.heartbeatPeriod = frtps::Duration_t(0, 50'000'000);
  return out;
}

fdds::DataReaderQos reader_qos(const Qos& q) {
  fdds::DataReaderQos out = fdds::DATAREADER_QOS_DEFAULT;
  apply_common(q, out);
  return out;
}

frtps::rtps::Locator_t udp_locator(const std::string& address) {
  frtps::rtps::Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  if (!frtps::rtps::IPLocator::setIPv4(loc, address))
    throw std::invalid_argument("not an IPv4 address: '" + address + "'");
  loc.port = 0;  // 0: Fast DDS uses the well-known ports of the domain
  return loc;
}

// DDS Security through the builtin plugins (names per Fast DDS 2.9 docs);
// files are passed as file:// URIs of absolute paths.
void add_security(fdds::DomainParticipantQos& q, const SecurityProfile& sec) {
  if (!sec.enabled) return;
  auto& props = q.properties().properties();
  auto file = [](const std::string& path) { return "file://" + path; };
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(sec.ca));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(sec.identity_cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(sec.identity_key));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(sec.permissions_ca));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(sec.governance));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(sec.permissions));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

fdds::DomainParticipantQos participant_qos(const NetworkProfile& net, const std::string& name) {
  fdds::DomainParticipantQos q = fdds::PARTICIPANT_QOS_DEFAULT;
  q.name(name);
  auto& transport = q.transport();
  transport.use_builtin_transports = false;  // the builtin UDP transport listens on every interface
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  // Initial peers are probed on this many participant ports: enough for a sweep's
  // processes (each has two participants with in-process delivery on, see FastContext).
  udp->maxInitialPeersRange = inproc_enabled() ? 64 : 32;
  auto& builtin = q.wire_protocol().builtin;
  builtin.avoid_builtin_multicast = true;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.discovery_config.leaseDuration = frtps::Duration_t(5, 0);
  builtin.discovery_config.leaseDuration_announcementperiod = frtps::Duration_t(1, 0);
  if (net.kind == NetworkProfile::Kind::local) {
    udp->interfaceWhiteList.push_back("127.0.0.1");
    transport.user_transports.push_back(udp);
    // Shared memory between Fast DDS processes on this host; Cyclone peers use UDP.
    transport.user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    builtin.metatrafficUnicastLocatorList.push_back(udp_locator("127.0.0.1"));
    builtin.initialPeersList.push_back(udp_locator("127.0.0.1"));
  } else {
    // No shared memory: it would bypass the network between two namespaces of one machine.
    udp->interfaceWhiteList.push_back(net.interface_address);
    transport.user_transports.push_back(udp);
    builtin.metatrafficUnicastLocatorList.push_back(udp_locator(net.interface_address));
    q.wire_protocol().default_unicast_locator_list.push_back(udp_locator(net.interface_address));
    for (const auto& peer : net.peers) builtin.initialPeersList.push_back(udp_locator(peer));
  }
  add_security(q, net.security.resolved(name, Vendor::fastdds));
  return q;
}

// ---- endpoints -----------------------------------------------------------------

// What endpoints share with their participant; kept alive by every endpoint,
// so endpoints may outlive the Participant object that made them.
// With in-process delivery on, readers live in a second Fast DDS participant and
// both filter participants of this process: Fast DDS 2.9 cannot make endpoints
// of one participant ignore each other, so writers and readers are kept in two
// (the layer delivers between them itself, local_bus.hpp).
struct FastContext {
  fdds::DomainParticipant* participant = nullptr;  // writers (and readers unless in-process delivery is on)
  fdds::DomainParticipant* reader_participant = nullptr;  // readers: `participant` or a second one
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  SecurityProfile security;  // resolved; for the hint when access control refuses an endpoint
  std::mutex mutex;  // guards topics
  std::map<std::pair<fdds::DomainParticipant*, std::string>, fdds::Topic*> topics;

  ~FastContext() {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    if (reader_participant && reader_participant != participant) {
      reader_participant->delete_contained_entities();
      factory->delete_participant(reader_participant);
    }
    if (participant) {
      participant->delete_contained_entities();
      factory->delete_participant(participant);
    }
  }

  template <class PubSubType>
  fdds::Topic* topic(fdds::DomainParticipant* owner, const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = topics.find({owner, name});
    if (it != topics.end()) return it->second;
    fdds::TypeSupport type(new PubSubType());
    // Registering a type twice is refused harmlessly; create_topic checks it exists.
    type.register_type(owner);
    fdds::Topic* t = owner->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("Fast DDS: cannot create topic '" + name + "'");
    topics.emplace(std::make_pair(owner, name), t);
    return t;
  }
};

template <class Plain, class Wire>
class FastWriter final : public detail::AnyWriter, private fdds::DataWriterListener {
 public:
  FastWriter(std::shared_ptr<FastContext> ctx, fdds::Topic* topic, const Qos& qos) : ctx_(std::move(ctx)) {
    // The matched count is kept from the listener: in-process delivery asks for it at every write.
    writer_ = ctx_->publisher->create_datawriter(topic, writer_qos(qos), this,
                                                 fdds::StatusMask::publication_matched());
    if (!writer_)
      throw std::runtime_error("Fast DDS: cannot create a writer on '" + topic->get_name() + "'" +
                               ctx_->security.refusal_hint(topic->get_name(), true));
  }
  ~FastWriter() override {
    writer_->set_listener(nullptr);
    ctx_->publisher->delete_datawriter(writer_);
  }

  void write(const void* sample) override {
    std::lock_guard<std::mutex> lock(mutex_);
    to_wire(*static_cast<const Plain*>(sample), wire_);
    if (writer_->write(&wire_) != true) throw std::runtime_error("Fast DDS: write failed");
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return writer_->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
  }
  int matched_readers() const override { return matched_.load(); }
  // Manual by topic: a heartbeat with the liveliness flag to the matched readers.
  void assert_liveliness() override { writer_->assert_liveliness(); }

 private:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& status) override {
    matched_.store(status.current_count);
  }

  std::shared_ptr<FastContext> ctx_;
  std::atomic<int> matched_{0};
  fdds::DataWriter* writer_ = nullptr;
  std::mutex mutex_;
  Wire wire_;  // reused: no allocation per write once sized
};

template <class Plain, class Wire>
class FastReader final : public detail::AnyReader, private fdds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<FastContext> ctx, fdds::Topic* topic, const Qos& qos, std::shared_ptr<Signal> signal)
      : ctx_(std::move(ctx)), signal_(std::move(signal)) {
    fdds::StatusMask mask = fdds::StatusMask::data_available() << fdds::StatusMask::liveliness_changed()
                            << fdds::StatusMask::subscription_matched();
    reader_ = ctx_->subscriber->create_datareader(topic, reader_qos(qos), this, mask);
    if (!reader_)
      throw std::runtime_error("Fast DDS: cannot create a reader on '" + topic->get_name() + "'" +
                               ctx_->security.refusal_hint(topic->get_name(), false));
  }
  ~FastReader() override {
    reader_->set_listener(nullptr);
    ctx_->subscriber->delete_datareader(reader_);
  }

  std::size_t take(void* out, std::size_t max) override {
    auto& samples = *static_cast<std::vector<Plain>*>(out);
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t n = 0;
    fdds::SampleInfo info;
    while ((max == 0 || n < max) && reader_->take_next_sample(&wire_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // dispose / unregister notifications
      samples.emplace_back();
      from_wire(wire_, samples.back());
      ++n;
    }
    return n;
  }
  int matched_writers() const override {
    fdds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  int alive_writers() const override {
    fdds::LivelinessChangedStatus status;
    reader_->get_liveliness_changed_status(status);
    return status.alive_count;
  }

 private:
  void on_data_available(fdds::DataReader*) override { signal_->notify(); }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus&) override { signal_->notify(); }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus&) override {
    signal_->notify();
  }

  std::shared_ptr<FastContext> ctx_;
  std::shared_ptr<Signal> signal_;
  fdds::DataReader* reader_ = nullptr;
  std::mutex mutex_;
  Wire wire_;
};

class FastParticipant final : public Participant {
 public:
  FastParticipant(int domain, const NetworkProfile& net, const std::string& name)
      : Participant(domain), ctx_(std::make_shared<FastContext>()) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    auto qos = participant_qos(net, name);
    if (inproc_enabled())
      qos.wire_protocol().builtin.discovery_config.ignoreParticipantFlags =
          eprosima::fastrtps::rtps::ParticipantFilteringFlags::FILTER_SAME_PROCESS;
    ctx_->participant = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
    ctx_->reader_participant = ctx_->participant;
    if (ctx_->participant && inproc_enabled()) {
      qos.name(name + "_readers");
      ctx_->reader_participant = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
    }
    if (!ctx_->participant || !ctx_->reader_participant)
      throw std::runtime_error("Fast DDS: cannot create a participant in domain " + std::to_string(domain) +
                               " (" + net.describe() + ")" +
                               (net.security.enabled ? ": check the security files (certificate signed by the CA, "
                                                       "key matching it, governance and permissions signed and "
                                                       "valid now); Fast DDS logs the reason above"
                                                     : ""));
    if (net.security.enabled) {
      ctx_->security = net.security.resolved(name, Vendor::fastdds);
      spdlog::info("DDS Security on: identity '{}' ({})", ctx_->security.identity, ctx_->security.identity_cert);
    }
    ctx_->publisher = ctx_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    ctx_->subscriber = ctx_->reader_participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!ctx_->publisher || !ctx_->subscriber) throw std::runtime_error("Fast DDS: cannot create publisher/subscriber");
  }

  Vendor vendor() const override { return Vendor::fastdds; }

 protected:
  std::unique_ptr<detail::AnyWriter> make_writer(TypeId type, const std::string& topic, const Qos& qos) override {
    switch (type) {
#define LPZ_WRITER_CASE(Type, id) \
  case TypeId::id:                \
    return std::make_unique<FastWriter<Type, lpzdds::Type>>(ctx_, ctx_->topic<lpzdds::Type##PubSubType>(ctx_->participant, topic), qos);
      LPZ_ALL_TOPIC_TYPES(LPZ_WRITER_CASE)
#undef LPZ_WRITER_CASE
    }
    throw std::logic_error("unknown topic type");
  }
  std::unique_ptr<detail::AnyReader> make_reader(TypeId type, const std::string& topic, const Qos& qos,
                                                 std::shared_ptr<Signal> signal) override {
    switch (type) {
#define LPZ_READER_CASE(Type, id)                                                                              \
  case TypeId::id:                                                                                             \
    return std::make_unique<FastReader<Type, lpzdds::Type>>(ctx_, ctx_->topic<lpzdds::Type##PubSubType>(ctx_->reader_participant, topic), \
                                                            qos, std::move(signal));
      LPZ_ALL_TOPIC_TYPES(LPZ_READER_CASE)
#undef LPZ_READER_CASE
    }
    throw std::logic_error("unknown topic type");
  }

 private:
  std::shared_ptr<FastContext> ctx_;
};

}  // namespace

std::unique_ptr<Participant> create_fastdds_participant(int domain, const NetworkProfile& network,
                                                        const std::string& name) {
  return std::make_unique<FastParticipant>(domain, network, name);
}

}  // namespace lpz::dds
