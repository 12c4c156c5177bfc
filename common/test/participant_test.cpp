// SPDX-License-Identifier: MIT
// The DDS layer over real Fast DDS and Cyclone DDS participants, in one process,
// loopback only. Each test uses its own domain id so tests may run in parallel.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/types.h>

#include "lpz/dds/participant.hpp"
#include "peer_process.hpp"
#include "take_until.hpp"

namespace lpz::dds {
namespace {

using namespace std::chrono_literals;

struct Pairing {
  Vendor writer;
  Vendor reader;
  int domain;
};

std::string name_of(const testing::TestParamInfo<Pairing>& info) {
  return std::string(to_string(info.param.writer)) + "_to_" + to_string(info.param.reader);
}

class VendorPairing : public testing::TestWithParam<Pairing> {};

// Discovery is asymmetric: a writer may see its reader before the reader sees
// the writer, and a volatile reader drops samples of writers it does not know.
template <class T>
bool wait_matched(const Writer<T>& writer, const Reader<T>& reader, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (writer.matched_readers() < 1 || reader.matched_writers() < 1) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST_P(VendorPairing, SensorFramesArriveInOrderWithEveryField) {
  const auto p = GetParam();
  auto pub = Participant::create(p.writer, p.domain, NetworkProfile::local(), "pub");
  auto sub = Participant::create(p.reader, p.domain, NetworkProfile::local(), "sub");
  auto reader = sub->create_reader<SensorFrame>(topic::sensors("sc0"), qos::frames());
  auto writer = pub->create_writer<SensorFrame>(topic::sensors("sc0"), qos::frames());
  ASSERT_TRUE(wait_matched(writer, reader, 15s)) << "no match between " << to_string(p.writer) << " and "
                                                 << to_string(p.reader);
  for (uint64_t k = 0; k < 50; ++k) writer.write(SensorFrame{"sc0", k, 0.01 * double(k), {double(k), -1.5, 1e-300}});
  const auto got = take_until(reader, 50, 10s);
  ASSERT_EQ(got.size(), 50u);
  for (uint64_t k = 0; k < 50; ++k) {
    EXPECT_EQ(got[k].robot_id, "sc0");
    EXPECT_EQ(got[k].step, k);
    EXPECT_DOUBLE_EQ(got[k].sim_time, 0.01 * double(k));
    EXPECT_EQ(got[k].values, (std::vector<double>{double(k), -1.5, 1e-300}));
  }
}

TEST_P(VendorPairing, LateJoinerGetsTheDescriptionWithNamesAndNestedTypes) {
  const auto p = GetParam();
  auto pub = Participant::create(p.writer, p.domain + 1, NetworkProfile::local(), "pub");
  auto writer = pub->create_writer<RobotDescription>(topic::kRobots, qos::description());
  RobotDescription d{"sc0", "ShortCircuit", "sim0", "w0", {"x[0]", "x[1]"}, {"y[0]", "y[1]"}, 0.01, 2, true};
  writer.write(d);
  auto params = pub->create_writer<ParameterState>(topic::kParameters, qos::description());
  params.write(ParameterState{"sox0", 7, {{"epsC", 0.1, 0, 10, "learning rate of C"}, {"epsA", 0.2, 0, 10, ""}}});

  std::this_thread::sleep_for(300ms);  // the reader joins after the samples were written
  auto sub = Participant::create(p.reader, p.domain + 1, NetworkProfile::local(), "sub");
  auto reader = sub->create_reader<RobotDescription>(topic::kRobots, qos::description());
  auto preader = sub->create_reader<ParameterState>(topic::kParameters, qos::description());
  const auto got = take_until(reader, 1, 15s);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].robot_id, d.robot_id);
  EXPECT_EQ(got[0].kind, d.kind);
  EXPECT_EQ(got[0].sim_id, d.sim_id);
  EXPECT_EQ(got[0].sensor_names, d.sensor_names);
  EXPECT_EQ(got[0].motor_names, d.motor_names);
  EXPECT_EQ(got[0].control_interval, 2u);
  EXPECT_TRUE(got[0].lockstep);
  const auto ps = take_until(preader, 1, 10s);
  ASSERT_EQ(ps.size(), 1u);
  ASSERT_EQ(ps[0].parameters.size(), 2u);
  EXPECT_EQ(ps[0].parameters[0].name, "epsC");
  EXPECT_EQ(ps[0].parameters[0].help, "learning rate of C");
  EXPECT_DOUBLE_EQ(ps[0].parameters[1].value, 0.2);
  EXPECT_EQ(ps[0].step, 7u);
}

TEST_P(VendorPairing, SceneGeometryWithNestedSequencesReachesALateJoiner) {
  const auto p = GetParam();
  auto pub = Participant::create(p.writer, p.domain + 1, NetworkProfile::local(), "pub");
  auto robots = pub->create_writer<RobotGeometry>(topic::kRobotGeometry, qos::description());
  auto worlds = pub->create_writer<WorldGeometry>(topic::kWorldGeometry, qos::description());
  RobotGeometry g{"nimm2", "sim0", "arena", 3, {}, {}};
  g.shapes.push_back(BodyShape{"chassis", ShapeKind::box, {0.4, 0.3, 0.1}, {1, 0, 0, 1}, 0, {0, 0, 0.05}, {0, 0, 0, 1}});
  g.shapes.push_back(BodyShape{"wheel_left", ShapeKind::cylinder, {0.1, 0.02, 0}, {0, 0, 1, 1}, 1, {}, {0.7071, 0, 0, 0.7071}});
  g.rays.push_back(RaySensor{2, 0, {0.2, 0, 0}, {1, 0, 0}, 0.8});
  robots.write(g);
  WorldGeometry w{"sim0", "arena", 1, {}, 2, 3, {4, 6}, {0, 0, -0.1}, {0.4, 0.5, 0.3, 1}, {0, 1, 2, 3, 4, 5}};
  w.shapes.push_back(BodyShape{"ground", ShapeKind::plane, {0, 0, 0}, {0.5, 0.5, 0.5, 1}, kStaticBody, {}, {0, 0, 0, 1}});
  worlds.write(w);

  std::this_thread::sleep_for(300ms);  // the reader joins after the samples were written
  auto sub = Participant::create(p.reader, p.domain + 1, NetworkProfile::local(), "sub");
  auto rreader = sub->create_reader<RobotGeometry>(topic::kRobotGeometry, qos::description());
  auto wreader = sub->create_reader<WorldGeometry>(topic::kWorldGeometry, qos::description());
  const auto got = take_until(rreader, 1, 15s);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].world, "arena");
  EXPECT_EQ(got[0].body_count, 3u);
  ASSERT_EQ(got[0].shapes.size(), 2u);
  EXPECT_EQ(got[0].shapes[1].name, "wheel_left");
  EXPECT_EQ(got[0].shapes[1].shape, ShapeKind::cylinder);
  EXPECT_EQ(got[0].shapes[1].body, 1u);
  EXPECT_EQ(got[0].shapes[1].orientation, (std::array<double, 4>{0.7071, 0, 0, 0.7071}));
  EXPECT_EQ(got[0].shapes[0].size, (std::array<double, 3>{0.4, 0.3, 0.1}));
  ASSERT_EQ(got[0].rays.size(), 1u);
  EXPECT_EQ(got[0].rays[0].channel, 2u);
  EXPECT_DOUBLE_EQ(got[0].rays[0].range, 0.8);
  const auto wgot = take_until(wreader, 1, 15s);
  ASSERT_EQ(wgot.size(), 1u);
  EXPECT_EQ(wgot[0].terrain_rows, 3u);
  EXPECT_EQ(wgot[0].terrain_heights, (std::vector<double>{0, 1, 2, 3, 4, 5}));
  ASSERT_EQ(wgot[0].shapes.size(), 1u);
  EXPECT_EQ(wgot[0].shapes[0].body, kStaticBody);
  EXPECT_EQ(wgot[0].shapes[0].shape, ShapeKind::plane);
}

TEST_P(VendorPairing, EnumsAndBooleansSurviveTheWire) {
  const auto p = GetParam();
  auto pub = Participant::create(p.writer, p.domain + 2, NetworkProfile::local(), "pub");
  auto sub = Participant::create(p.reader, p.domain + 2, NetworkProfile::local(), "sub");
  auto reader = sub->create_reader<SimCommand>(topic::kSimCommands, qos::commands());
  auto writer = pub->create_writer<SimCommand>(topic::kSimCommands, qos::commands());
  ASSERT_TRUE(wait_matched(writer, reader, 15s));
  writer.write(SimCommand{"sim0", "cli", 3, SimCommandKind::set_speed, 2.5});
  writer.write(SimCommand{"sim0", "cli", 4, SimCommandKind::quit, 0});
  const auto got = take_until(reader, 2, 10s);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].kind, SimCommandKind::set_speed);
  EXPECT_DOUBLE_EQ(got[0].value, 2.5);
  EXPECT_EQ(got[1].kind, SimCommandKind::quit);
  EXPECT_EQ(got[1].seq, 4u);
}

// A driver's motor writer in another process that stops running (SIGSTOP: a laptop that sleeps; a
// cable pulled looks the same to the reader) is no longer alive for a server's motor reader within
// the driver lease, in every pairing, and alive again once it continues; while another process (a
// logger) runs on with its automatic status writer, which the server also reads. (A Fast DDS reader
// asking for no lease counts no writer alive, and one asking for automatic liveliness takes that
// other process's assertions for the stopped driver's too.)
TEST_P(VendorPairing, AStoppedDriverIsNotAliveWithinTheDriverLease) {
  const auto p = GetParam();
  auto sub = Participant::create(p.reader, p.domain, NetworkProfile::local(), "server");
  auto reader = sub->create_reader<MotorFrame>(topic::motors("pp"), qos::motor_reader());
  auto nodes = sub->create_reader<NodeStatus>(topic::kNodes, qos::status());
  const std::string args = std::string(to_string(p.writer)) + " " + std::to_string(p.domain) + " ";
  Peer other("status " + args + topic::kNodes + " 0");
  Peer driver("motors " + args + topic::motors("pp") + " 0");
  struct Reap {  // whatever fails below, no peer stays stopped or behind (before the Peers close)
    std::vector<pid_t> pids;
    ~Reap() {
      for (pid_t pid : pids) ::kill(pid, SIGKILL);
    }
  } reap;
  auto start_peer = [&](Peer& peer) {
    const std::string said = peer.line();
    if (said.rfind("pid=", 0) != 0) return pid_t{-1};
    reap.pids.push_back(std::stoi(said.substr(4)));
    return reap.pids.back();
  };
  ASSERT_GT(start_peer(other), 0);
  const pid_t pid = start_peer(driver);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_until(10s, [&] { return reader.alive_writers() == 1 && nodes.alive_writers() == 1; }))
      << "the driver and the other process never seen alive";

  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  const auto stopped = std::chrono::steady_clock::now();
  const bool lost = wait_until(5s, [&] { return reader.alive_writers() == 0; });
  const auto after = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - stopped);
  ::kill(pid, SIGCONT);
  ASSERT_TRUE(lost) << "a stopped driver still alive after 5 s";
  std::printf("stopped driver (%s writer, %s reader) not alive after %lld ms (lease %lld ms)\n",
              to_string(p.writer), to_string(p.reader), static_cast<long long>(after.count()),
              static_cast<long long>(qos::kDriverLease.count()));
  // The last assertion came at most a lease before the stop; a loaded machine adds the rest.
  EXPECT_LT(after, 2 * qos::kDriverLease);
  EXPECT_TRUE(wait_until(10s, [&] { return reader.alive_writers() == 1; })) << "not alive again after SIGCONT";
  EXPECT_EQ(nodes.alive_writers(), 1) << "the other process ran on";
}

INSTANTIATE_TEST_SUITE_P(AllPairings, VendorPairing,
                         testing::Values(Pairing{Vendor::fastdds, Vendor::fastdds, 110},
                                         Pairing{Vendor::cyclone, Vendor::cyclone, 113},
                                         Pairing{Vendor::fastdds, Vendor::cyclone, 116},
                                         Pairing{Vendor::cyclone, Vendor::fastdds, 119}),
                         name_of);

TEST(Participant, RejectsAnIdLongerThanTheKeyAllows) {
  for (Vendor v : {Vendor::fastdds, Vendor::cyclone}) {
    auto p = Participant::create(v, 122, NetworkProfile::local(), "pub");
    auto w = p->create_writer<SensorFrame>(topic::sensors("x"), qos::frames());
    EXPECT_THROW(w.write(SensorFrame{"robot_id_of_15c", 0, 0, {}}), std::invalid_argument) << to_string(v);
  }
}

TEST(Participant, RejectsADomainOutsideTheRtpsRange) {
  EXPECT_THROW(Participant::create(Vendor::cyclone, 233, NetworkProfile::local(), "p"), std::invalid_argument);
  EXPECT_THROW(Participant::create(Vendor::fastdds, -1, NetworkProfile::local(), "p"), std::invalid_argument);
}

TEST(Participant, SharedSignalWakesForAnyOfItsReaders) {
  auto p = Participant::create(Vendor::cyclone, 123, NetworkProfile::local(), "p");
  auto signal = std::make_shared<Signal>();
  auto r1 = p->create_reader<Event>(topic::kEvents, qos::events(), signal);
  auto r2 = p->create_reader<SimCommand>(topic::kSimCommands, qos::commands(), signal);
  auto w2 = p->create_writer<SimCommand>(topic::kSimCommands, qos::commands());
  ASSERT_TRUE(w2.wait_for_readers(1, 10s));
  signal->wait(0ms);  // forget the match notifications
  w2.write(SimCommand{"sim0", "t", 1, SimCommandKind::pause, 0});
  ASSERT_TRUE(signal->wait(5s));
  std::vector<SimCommand> cmds;
  for (int i = 0; i < 100 && cmds.empty(); ++i) {
    r2.take(cmds);
    if (cmds.empty()) signal->wait(20ms);
  }
  EXPECT_EQ(cmds.size(), 1u);
  EXPECT_TRUE(r1.take().empty());
}

}  // namespace
}  // namespace lpz::dds
