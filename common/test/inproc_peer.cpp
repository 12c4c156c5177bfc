// SPDX-License-Identifier: MIT
// lpz_inproc_peer: a DDS peer in another process for the in-process delivery
// tests (two participants in one process would deliver in-process).
//   lpz_inproc_peer read  VENDOR DOMAIN TOPIC COUNT         -> "count=N duplicates=D ordered=0|1"
//   lpz_inproc_peer write VENDOR DOMAIN TOPIC COUNT ROBOT LINGER_MS
//   lpz_inproc_peer motors VENDOR DOMAIN TOPIC 0          -> "pid=N", then a driver answering every 100 ms for 60 s
//   lpz_inproc_peer status VENDOR DOMAIN TOPIC 0          -> "pid=N", then a node's status (automatic liveliness) for 60 s
// The reader says "ready" once its reader exists; it stops COUNT samples in,
// or after 20 s, and listens 300 ms longer for duplicates. The writer waits for
// a reader, writes steps 0..COUNT-1 as robot ROBOT, says "written", and stays
// LINGER_MS so the other side can watch it leave.
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "lpz/dds/participant.hpp"

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: lpz_inproc_peer read|write VENDOR DOMAIN TOPIC COUNT [ROBOT LINGER_MS]\n");
    return 2;
  }
  const std::string role = argv[1], topic = argv[4];
  const auto vendor = lpz::dds::parse_vendor(argv[2]);
  const int domain = std::stoi(argv[3]);
  const std::size_t count = std::stoul(argv[5]);
  auto p = lpz::dds::Participant::create(vendor, domain, lpz::dds::NetworkProfile::local(), "inproc_peer_" + role);
  if (role == "read") {
    auto reader = p->create_reader<lpz::SensorFrame>(topic, lpz::qos::frame_reader());
    std::printf("ready\n");
    std::fflush(stdout);
    std::vector<lpz::SensorFrame> got;
    auto deadline = Clock::now() + 20s;
    while (got.size() < count && Clock::now() < deadline) {
      reader.take(got);
      if (got.size() < count) reader.wait(20ms);
    }
    deadline = Clock::now() + 300ms;
    while (Clock::now() < deadline) {
      reader.wait(20ms);
      reader.take(got);
    }
    std::set<std::pair<std::string, uint64_t>> seen;
    std::map<std::string, uint64_t> next;
    std::size_t duplicates = 0;
    bool ordered = true;
    for (const auto& f : got) {
      if (!seen.insert({f.robot_id, f.step}).second) ++duplicates;
      if (next.count(f.robot_id) && f.step < next[f.robot_id]) ordered = false;
      next[f.robot_id] = f.step + 1;
    }
    std::printf("count=%zu duplicates=%zu ordered=%d\n", got.size(), duplicates, ordered ? 1 : 0);
    return 0;
  }
  if (role == "motors") {  // a driver: its writer asserts the driver lease; the test stops and continues us
    auto writer = p->create_writer<lpz::MotorFrame>(topic, lpz::qos::motors());
    std::printf("pid=%d\n", static_cast<int>(getpid()));
    std::fflush(stdout);
    for (uint64_t k = 0; k < 600; ++k) {  // an answer every 100 ms, for a minute
      writer.write(lpz::MotorFrame{"pp", "peer", k, {0.0}});
      std::this_thread::sleep_for(100ms);
    }
    return 0;
  }
  if (role == "status") {  // another process that runs on: the middleware asserts its status writer
    auto writer = p->create_writer<lpz::NodeStatus>(topic, lpz::qos::status());
    lpz::NodeStatus status;
    status.node_id = "peer";
    writer.write(status);
    std::printf("pid=%d\n", static_cast<int>(getpid()));
    std::fflush(stdout);
    std::this_thread::sleep_for(60s);
    return 0;
  }
  if (role == "write" && argc >= 8) {
    auto writer = p->create_writer<lpz::SensorFrame>(topic, lpz::qos::frames());
    if (!writer.wait_for_readers(1, 20s)) return 3;
    std::this_thread::sleep_for(200ms);  // the reader's side of discovery (volatile peers would miss samples)
    for (uint64_t k = 0; k < count; ++k) writer.write(lpz::SensorFrame{argv[6], k, 0.01 * double(k), {double(k)}});
    writer.wait_for_acks(5s);
    std::printf("written\n");
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(std::stoi(argv[7])));
    return 0;
  }
  std::fprintf(stderr, "lpz_inproc_peer: unknown role '%s'\n", role.c_str());
  return 2;
}
