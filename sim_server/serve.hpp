// SPDX-License-Identifier: MIT
// One run of sim_server, as its command line asks for it: the worlds, the
// server, and the agents and logger it hosts (--agents, --logger). A process
// does one (main.cpp); a worker does one after another (worker.hpp).
#pragma once

#include <memory>
#include <string>

#include "lpz/dds/participant.hpp"
#include "lpz/experiment.hpp"

namespace lpz::server {

struct ServeOptions {
  CommonOptions common;
  std::string sim_id;         // --id
  bool free_running = false;  // --free
  double realtime_factor = -1;
  std::string hosted_agents;  // --agents
  bool hosted_logger = false; // --logger
  std::string db_path;        // --db
};

// The DDS participant of a process's runs. A run gets a fresh one, except that
// a worker's next run keeps the last one when nothing it was made from changed
// (vendor, domain, name, the local network profile, no security): its
// endpoints are all gone by then, so the next run starts from an empty
// participant without paying for a new one.
class Participants {
 public:
  dds::Participant& for_run(const Experiment& exp, const std::string& name);
  void release() { participant_.reset(); }

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::string key_;  // what it was made from; empty: not to be reused
};

// Runs one run to its end; returns the exit code (0, 3, 5; lpz/process.hpp)
// and throws what lpz::run_main turns into the others.
int serve(const ServeOptions& options, Participants& participants);

}  // namespace lpz::server
