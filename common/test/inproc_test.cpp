// SPDX-License-Identifier: MIT
// In-process delivery (common/src/dds/local_bus.hpp) over real Fast DDS and
// Cyclone DDS participants: readers in this process get samples straight from
// writers in this process, in the writer's thread; readers and writers in
// another process (lpz_inproc_peer, a child) still meet them over DDS, and
// nobody gets a sample twice. Each test uses its own domain ids (124..134; both
// vendors alike: the lpz_unit_domains lock never runs two of these at once).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <atomic>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "dds/local_bus.hpp"
#include "lpz/dds/participant.hpp"
#include "peer_process.hpp"
#include "take_until.hpp"

namespace lpz::dds {
namespace {

using namespace std::chrono_literals;

SensorFrame frame(const std::string& robot, uint64_t step) { return SensorFrame{robot, step, 0.01 * double(step), {double(step), 2}}; }

struct Case {
  Vendor vendor;
  int domain;
};
std::string name_of(const testing::TestParamInfo<Case>& info) { return to_string(info.param.vendor); }

class InprocParticipant : public testing::TestWithParam<Case> {
 protected:
  std::unique_ptr<Participant> participant(int offset, const std::string& name) {
    return Participant::create(GetParam().vendor, GetParam().domain + offset, NetworkProfile::local(), name);
  }
  std::string peer_args(const std::string& role, int offset, const std::string& topic, std::size_t count) {
    return role + " " + to_string(GetParam().vendor) + " " + std::to_string(GetParam().domain + offset) + " " + topic +
           " " + std::to_string(count);
  }
};

TEST_P(InprocParticipant, IsOnByDefault) { EXPECT_TRUE(inproc_enabled()) << "these tests need LPZ_INPROC unset"; }

TEST_P(InprocParticipant, ALocalReaderHasEverySampleInOrderWhenWriteReturns) {
  auto pub = participant(0, "pub");
  auto sub = participant(0, "sub");
  auto reader = sub->create_reader<SensorFrame>(topic::sensors("sc0"), qos::frame_reader());
  auto writer = pub->create_writer<SensorFrame>(topic::sensors("sc0"), qos::frames());
  EXPECT_EQ(writer.matched_readers(), 1);  // at once: no discovery in between
  EXPECT_EQ(reader.matched_writers(), 1);
  EXPECT_EQ(reader.alive_writers(), 1);
  std::vector<SensorFrame> got;
  for (uint64_t k = 0; k < 100; ++k) {
    writer.write(frame("sc0", k));
    ASSERT_EQ(reader.take(got), 1u) << "step " << k << " was not delivered in the writer's call";
  }
  for (uint64_t k = 0; k < 100; ++k) {
    EXPECT_EQ(got[k].step, k);
    EXPECT_EQ(got[k].values, (std::vector<double>{double(k), 2}));
  }
  EXPECT_TRUE(writer.wait_for_acks(1s));
}

TEST_P(InprocParticipant, LocalAndRemoteReadersTogetherGetEverySampleOnce) {
  const std::string topic = topic::sensors("lr");
  Peer remote(peer_args("read", 1, topic, 300));
  ASSERT_EQ(remote.line(), "ready");
  auto p = participant(1, "p");
  auto local = p->create_reader<SensorFrame>(topic, qos::frame_reader());
  auto writer = p->create_writer<SensorFrame>(topic, qos::frames());
  ASSERT_TRUE(writer.wait_for_readers(2, 15s)) << "the remote reader was not matched";
  for (uint64_t k = 0; k < 300; ++k) writer.write(frame("lr", k));
  ASSERT_TRUE(writer.wait_for_acks(10s));
  EXPECT_EQ(remote.line(), "count=300 duplicates=0 ordered=1");
  const auto got = take_until(local, 300, 1s);
  ASSERT_EQ(got.size(), 300u);
  for (uint64_t k = 0; k < 300; ++k) EXPECT_EQ(got[k].step, k);
  EXPECT_TRUE(local.take().empty()) << "a local reader got a sample twice";
}

TEST_P(InprocParticipant, ALocalAndARemoteWriterReachALocalReaderOnceEach) {
  const std::string topic = topic::sensors("lw");
  auto p = participant(2, "p");
  auto reader = p->create_reader<SensorFrame>(topic, qos::frame_reader());
  auto writer = p->create_writer<SensorFrame>(topic, qos::frames());
  Peer remote(peer_args("write", 2, topic, 200) + " far 1500");
  ASSERT_TRUE(wait_until(15s, [&] { return reader.matched_writers() == 2; }));
  EXPECT_EQ(writer.matched_readers(), 1) << "only the local reader reads this topic";
  for (uint64_t k = 0; k < 200; ++k) writer.write(frame("near", k));
  ASSERT_EQ(remote.line(), "written");
  std::vector<SensorFrame> got = take_until(reader, 400, 10s);
  std::this_thread::sleep_for(300ms);
  reader.take(got);
  std::set<std::pair<std::string, uint64_t>> seen;
  for (const auto& f : got) EXPECT_TRUE(seen.insert({f.robot_id, f.step}).second) << f.robot_id << " " << f.step << " twice";
  EXPECT_EQ(got.size(), 400u);
  EXPECT_EQ(seen.size(), 400u);
  // The remote writer leaves: it stops counting (by DDS), the local one still counts.
  ASSERT_TRUE(wait_until(10s, [&] { return reader.matched_writers() == 1; }));
  EXPECT_EQ(reader.alive_writers(), 1);
}

TEST_P(InprocParticipant, ADestroyedLocalWriterStopsCountingAndTheReaderIsTold) {
  auto p = participant(3, "p");
  auto reader = p->create_reader<NodeStatus>(topic::kNodes, qos::status());
  {
    auto writer = p->create_writer<NodeStatus>(topic::kNodes, qos::status());
    EXPECT_EQ(reader.matched_writers(), 1);
    EXPECT_EQ(reader.alive_writers(), 1);
    reader.wait(0ms);  // forget the match
  }
  EXPECT_TRUE(reader.wait(0ms)) << "the reader's signal was not rung";
  EXPECT_EQ(reader.matched_writers(), 0);
  EXPECT_EQ(reader.alive_writers(), 0);
}

TEST_P(InprocParticipant, ALateJoinerInTheProcessGetsTheKeptHistory) {
  auto p = participant(4, "p");
  auto descriptions = p->create_writer<RobotDescription>(topic::kRobots, qos::description());
  for (const char* id : {"a", "b"})
    for (int v = 0; v < 3; ++v)  // keep last 1 per instance: the reader gets v = 2 of each
      descriptions.write(RobotDescription{id, "K" + std::to_string(v), "sim0", "w", {}, {}, 0.01, 1, true, 0});
  auto frames = p->create_writer<SensorFrame>(topic::sensors("h"), qos::frames());
  for (uint64_t k = 0; k < 50; ++k) frames.write(frame("h", k));

  auto dreader = p->create_reader<RobotDescription>(topic::kRobots, qos::description());
  auto freader = p->create_reader<SensorFrame>(topic::sensors("h"), qos::frame_reader());
  auto volatile_reader = p->create_reader<SensorFrame>(topic::sensors("h"), Qos{}.reliable().keep_all());
  const auto d = dreader.take();  // there at creation
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].robot_id, "a");
  EXPECT_EQ(d[0].kind, "K2");
  EXPECT_EQ(d[1].robot_id, "b");
  EXPECT_EQ(d[1].kind, "K2");
  const auto f = freader.take();
  ASSERT_EQ(f.size(), 50u);
  for (uint64_t k = 0; k < 50; ++k) EXPECT_EQ(f[k].step, k);
  EXPECT_TRUE(volatile_reader.take().empty()) << "a volatile reader got history";
}

TEST_P(InprocParticipant, AKeepAllReaderKeepsABurstUntilTaken) {
  auto p = participant(5, "p");
  auto reader = p->create_reader<SensorFrame>(topic::sensors("b"), qos::frame_reader());
  auto writer = p->create_writer<SensorFrame>(topic::sensors("b"), qos::frames());
  constexpr uint64_t kBurst = 50000;  // far beyond the writer's history depth
  for (uint64_t k = 0; k < kBurst; ++k) writer.write(frame("b", k));
  const auto got = reader.take();
  ASSERT_EQ(got.size(), kBurst);
  for (uint64_t k = 0; k < kBurst; ++k) ASSERT_EQ(got[k].step, k);
}

TEST_P(InprocParticipant, HandlersPingPongInTheWritersThreadWithoutDeadlock) {
  auto p = participant(6, "p");
  auto ping_signal = std::make_shared<Signal>();
  auto pong_signal = std::make_shared<Signal>();
  auto ping_in = p->create_reader<MotorFrame>(topic::motors("pp"), qos::frame_reader(), ping_signal);
  auto pong_in = p->create_reader<SensorFrame>(topic::sensors("pp"), qos::frame_reader(), pong_signal);
  auto ping_out = p->create_writer<SensorFrame>(topic::sensors("pp"), qos::frames());
  auto pong_out = p->create_writer<MotorFrame>(topic::motors("pp"), qos::frames());
  const auto test_thread = std::this_thread::get_id();
  int answered = 0, other_threads = 0;
  uint64_t last = 0;
  std::vector<SensorFrame> sensors;
  std::vector<MotorFrame> motors;
  pong_signal->set_handler([&] {  // the agent: answers every sensor frame
    sensors.clear();
    pong_in.take(sensors);
    for (const auto& s : sensors) pong_out.write(MotorFrame{"pp", "agent", s.step, s.values});
  });
  ping_signal->set_handler([&] {  // the simulator: the next step as soon as the motors are in
    if (std::this_thread::get_id() != test_thread) ++other_threads;
    motors.clear();
    ping_in.take(motors);
    for (const auto& m : motors) {
      ++answered;
      last = m.step;
      if (m.step < 999) ping_out.write(frame("pp", m.step + 1));
    }
  });
  ping_out.write(frame("pp", 0));  // the whole exchange runs inside this call
  EXPECT_EQ(answered, 1000);
  EXPECT_EQ(last, 999u);
  EXPECT_EQ(other_threads, 0);
  pong_signal->set_handler({});
  ping_signal->set_handler({});
}

TEST_P(InprocParticipant, ARemoteLateJoinerGetsAPeriodicWritersHistoryAtTheNextWrite) {
  const std::string topic = topic::sensors("rl");
  auto p = participant(7, "p");
  auto writer = p->create_writer<SensorFrame>(topic, qos::frames());
  for (uint64_t k = 0; k < 20; ++k) writer.write(frame("rl", k));  // nobody remote: not on the wire
  Peer remote(peer_args("read", 7, topic, 21));
  ASSERT_EQ(remote.line(), "ready");
  ASSERT_TRUE(writer.wait_for_readers(1, 15s));
  std::this_thread::sleep_for(200ms);
  writer.write(frame("rl", 20));
  EXPECT_EQ(remote.line(), "count=21 duplicates=0 ordered=1");
}

TEST_P(InprocParticipant, IncompatibleQosDoesNotMatchLocally) {
  auto p = participant(8, "p");
  auto reader = p->create_reader<SensorFrame>(topic::sensors("q"), qos::frame_reader());  // reliable, transient local
  auto writer = p->create_writer<SensorFrame>(topic::sensors("q"), Qos{}.best_effort().keep_last(4));
  EXPECT_EQ(writer.matched_readers(), 0);
  EXPECT_EQ(reader.matched_writers(), 0);
  writer.write(frame("q", 1));
  EXPECT_TRUE(reader.take().empty());
}

TEST_P(InprocParticipant, TheWiresIdLimitHoldsInTheProcessToo) {
  auto p = participant(8, "p");
  auto w = p->create_writer<SensorFrame>(topic::sensors("x"), qos::frames());
  EXPECT_THROW(w.write(SensorFrame{"robot_id_of_15c", 0, 0, {}}), std::invalid_argument);
}

TEST_P(InprocParticipant, WritersInTwoThreadsWhileReadersComeAndGo) {
  auto p = participant(9, "p");
  const std::string topic = topic::sensors("mt");
  auto signal = std::make_shared<Signal>();
  auto reader = p->create_reader<SensorFrame>(topic, qos::frame_reader(), signal);
  std::vector<SensorFrame> got;
  signal->set_handler([&] { reader.take(got); });  // takes in whichever writer's thread rings
  constexpr uint64_t kEach = 20000;
  std::atomic<bool> writing{true};
  auto write = [&](const char* robot) {
    auto w = p->create_writer<SensorFrame>(topic, qos::frames());
    for (uint64_t k = 0; k < kEach; ++k) w.write(frame(robot, k));
  };
  std::thread churn([&] {  // readers created (with history) and destroyed meanwhile
    while (writing.load()) {
      auto r = p->create_reader<SensorFrame>(topic, qos::frame_reader());
      r.take();
    }
  });
  std::thread a(write, "a"), b(write, "b");
  a.join();
  b.join();
  writing.store(false);
  churn.join();
  signal->set_handler({});
  reader.take(got);
  ASSERT_EQ(got.size(), 2 * kEach);
  uint64_t next_a = 0, next_b = 0;
  for (const auto& f : got) {
    uint64_t& next = f.robot_id == "a" ? next_a : next_b;
    ASSERT_EQ(f.step, next) << f.robot_id;
    ++next;
  }
}

// In a DeliveryBatch the sample is in the local reader's queue when write()
// returns; only the reader's wake-up waits for the batch to close.
TEST_P(InprocParticipant, ADeliveryBatchHoldsBackTheWakeUpNotTheSample) {
  auto p = participant(10, "p");
  auto reader = p->create_reader<SensorFrame>(topic::sensors("db"), qos::frame_reader());
  auto writer = p->create_writer<SensorFrame>(topic::sensors("db"), qos::frames());
  auto rung_elsewhere = [&] {  // another thread's wait: ours would ring what the batch holds
    bool rung = false;
    std::thread t([&] { rung = reader.wait(0ms); });
    t.join();
    return rung;
  };
  while (rung_elsewhere()) {}  // the rings of matching
  std::vector<SensorFrame> got;
  {
    DeliveryBatch batch;
    for (uint64_t k = 0; k < 3; ++k) writer.write(frame("db", k));
    EXPECT_EQ(reader.take(got), 3u);
    EXPECT_FALSE(rung_elsewhere()) << "woken inside the batch";
  }
  EXPECT_TRUE(rung_elsewhere()) << "not woken when the batch closed";
  EXPECT_FALSE(rung_elsewhere()) << "woken more than once";
  writer.write(frame("db", 3));  // without a batch: at once
  EXPECT_TRUE(rung_elsewhere());
  EXPECT_EQ(reader.take(got), 1u);
}

INSTANTIATE_TEST_SUITE_P(Vendors, InprocParticipant,
                         testing::Values(Case{Vendor::fastdds, 124}, Case{Vendor::cyclone, 124}), name_of);

TEST(QosCompatible, FollowsRequestedOffered) {
  using detail::qos_compatible;
  EXPECT_TRUE(qos_compatible(qos::frames(), qos::frame_reader()));
  EXPECT_FALSE(qos_compatible(Qos{}.best_effort(), Qos{}.reliable()));
  EXPECT_TRUE(qos_compatible(Qos{}.reliable(), Qos{}.best_effort()));
  EXPECT_FALSE(qos_compatible(Qos{}.reliable(), Qos{}.reliable().transient_local()));
  EXPECT_TRUE(qos_compatible(qos::status(), qos::status()));
  EXPECT_FALSE(qos_compatible(Qos{}.lease(1000ms), Qos{}.lease(500ms)));
  EXPECT_FALSE(qos_compatible(Qos{}, Qos{}.lease(500ms)));
  // Manual by topic is the stronger offer.
  EXPECT_TRUE(qos_compatible(qos::motors(), qos::motor_reader()));
  EXPECT_TRUE(qos_compatible(qos::motors(), qos::frame_reader())) << "a logger reads the motors too";
  EXPECT_TRUE(qos_compatible(Qos{}.manual_lease(500ms), Qos{}.lease(500ms)));
  EXPECT_FALSE(qos_compatible(Qos{}.lease(500ms), Qos{}.manual_lease(500ms)));
  EXPECT_FALSE(qos_compatible(qos::frames(), qos::motor_reader())) << "a writer without the lease drives nothing";
}

TEST(Signal, ANotifyFromItsOwnHandlerRunsItAgainInsteadOfDeadlocking) {
  Signal s;
  int calls = 0;
  s.set_handler([&] {
    if (++calls < 5) s.notify();
  });
  s.notify();
  EXPECT_EQ(calls, 5);
  EXPECT_TRUE(s.wait(0ms));
  s.set_handler({});
}

// Without a handler a notify takes no lock and wakes only a sleeping waiter: a ring
// before the wait is kept, and a waiter asleep in another thread is woken, every time.
TEST(Signal, ARingWithoutAWaiterIsKeptAndASleepingWaiterIsWoken) {
  Signal s;
  s.notify();
  EXPECT_TRUE(s.wait(0ms));   // kept for the next wait
  EXPECT_FALSE(s.wait(0ms));  // and counted once
  for (int round = 0; round < 200; ++round) {
    std::atomic<bool> woken{false};
    std::thread waiter([&] { woken = s.wait(10s); });
    std::this_thread::sleep_for(round % 2 ? 0ms : 1ms);  // sometimes before it sleeps, sometimes after
    const auto start = std::chrono::steady_clock::now();
    s.notify();
    waiter.join();
    ASSERT_TRUE(woken) << "round " << round;
    ASSERT_LT(std::chrono::steady_clock::now() - start, 5s) << "round " << round << ": the ring was lost";
  }
}

TEST(DeliveryBatch, HoldsRingsUntilTheOutermostBatchClosesAndRunsHandlersAtOnce) {
  auto plain = std::make_shared<Signal>();
  auto handled = std::make_shared<Signal>();
  int handler_calls = 0;
  handled->set_handler([&] { ++handler_calls; });
  auto rung_elsewhere = [&] {
    bool rung = false;
    std::thread t([&] { rung = plain->wait(0ms); });
    t.join();
    return rung;
  };
  {
    DeliveryBatch outer;
    {
      DeliveryBatch inner;
      detail::ring_local(plain);
      detail::ring_local(plain);
      detail::ring_local(handled);
      EXPECT_EQ(handler_calls, 1) << "a handler waits for no batch";
    }
    EXPECT_FALSE(rung_elsewhere()) << "an inner batch closing rang";
  }
  EXPECT_TRUE(rung_elsewhere()) << "the outer batch closing did not ring";
  EXPECT_FALSE(rung_elsewhere()) << "two rings in a batch woke twice";
  detail::ring_local(plain);  // no batch: at once
  EXPECT_TRUE(rung_elsewhere());
  handled->set_handler({});
}

TEST(DeliveryBatch, AWaitInsideABatchRingsWhatItHeldFirst) {
  auto s = std::make_shared<Signal>();
  DeliveryBatch batch;
  detail::ring_local(s);
  EXPECT_TRUE(s->wait(0ms));
}

struct Entry {
  std::string key;
  std::vector<double> value;
};

// A queue reuses the slots of taken entries: whatever an older, larger sample
// left in a slot, each sample comes out as it went in, in order, across the
// ring's wrap-around and growth.
TEST(SampleHistory, KeepAllHandsOutEverySampleInOrderWhileItsSlotsAreReused) {
  detail::SampleHistory<Entry> q(Qos{}.keep_all());
  std::vector<std::vector<double>> in, out;
  int next = 0;
  for (int round = 0; round < 50; ++round) {
    for (int i = 0; i < round % 7 + 1; ++i, ++next) {  // bursts of 1..7: the ring wraps and grows
      std::vector<double> v(static_cast<std::size_t>((next * 5) % 11), next);  // 0..10 values, sizes vary
      in.push_back(v);
      q.append("k", [&](Entry& e) { e.value = v; });
    }
    q.take(round % 3 == 0 ? 0 : 2, [&](const Entry& e) { out.push_back(e.value); });
  }
  q.take(0, [&](const Entry& e) { out.push_back(e.value); });
  EXPECT_EQ(q.size(), 0u);
  EXPECT_EQ(out, in);
}

TEST(SampleHistory, KeepLastDropsTheOldestOfTheSameInstanceOnly) {
  detail::SampleHistory<Entry> q(Qos{}.keep_last(2));
  auto put = [&](const std::string& key, double v) { q.append(key, [&](Entry& e) { e.value = {v}; }); };
  put("a", 1);
  put("b", 2);
  put("a", 3);
  put("a", 4);  // drops a:1 (the front)
  put("b", 5);
  put("b", 6);  // drops b:2 (in the middle)
  std::vector<std::pair<std::string, double>> got;
  q.take(0, [&](const Entry& e) { got.emplace_back(e.key, e.value.at(0)); });
  const std::vector<std::pair<std::string, double>> want{{"a", 3}, {"a", 4}, {"b", 5}, {"b", 6}};
  EXPECT_EQ(got, want);
  put("a", 7);  // counts start again after a take
  put("a", 8);
  put("a", 9);
  got.clear();
  q.take(0, [&](const Entry& e) { got.emplace_back(e.key, e.value.at(0)); });
  const std::vector<std::pair<std::string, double>> want2{{"a", 8}, {"a", 9}};
  EXPECT_EQ(got, want2);
}

}  // namespace
}  // namespace lpz::dds
