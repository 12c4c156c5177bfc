// SPDX-License-Identifier: MIT
// lpz_inproc_peer as a child process: a DDS peer the tests' participants meet over DDS only.
#pragma once

#include <cstdio>
#include <string>

namespace lpz::dds {

// A peer process; its stdout is read line by line.
class Peer {
 public:
  explicit Peer(const std::string& args) : pipe_(popen((std::string(LPZ_INPROC_PEER) + " " + args).c_str(), "r")) {}
  ~Peer() {
    if (pipe_) pclose(pipe_);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;
  std::string line() {
    char buf[512];
    if (!pipe_ || !fgets(buf, sizeof buf, pipe_)) return "";
    std::string s(buf);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }

 private:
  FILE* pipe_;
};

}  // namespace lpz::dds
