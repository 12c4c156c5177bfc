// SPDX-License-Identifier: MIT
// A sim_server hosting agents and a logger in its own process
// (sim_server --agents all --logger): the same shells as controller_agent and
// logger_service, on the server's one DDS participant, each on a thread of
// its own. They speak the same topics, so other processes see them as usual
// and a remote agent or logger can join; readers and writers in the process
// find each other without waiting for network discovery.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <vector>

#include "agent_plan.hpp"
#include "lpz/experiment.hpp"
#include "recording.hpp"
#include "server.hpp"

namespace lpz::server {

struct HostedComponents {
  std::vector<agent::AgentPlan> agents;
  std::optional<logger::RecordingPlan> logger;
};

class Container {
 public:
  // The logger comes first (its readers see the server's descriptions from
  // the start), then the server, then the agents.
  Container(dds::Participant& participant, const Experiment& exp, ServerConfig config,
            std::vector<std::unique_ptr<sim::World>> worlds, HostedComponents hosted);
  ~Container();

  // Runs the server on this thread until its run ends; the agents and the
  // logger finish as they would in processes of their own (the agents when
  // the sim stopped, the logger once it recorded their last frames).
  // `stop` (the process's stop request, SIGINT/SIGTERM) ends the run as after
  // its last step, and everything finishes cleanly; a second signal ends the
  // process at once (lpz/process.hpp).
  // Returns the process's exit code: the server's failure (3) first, then a
  // failed agent (3), then the logger's (5: frames missing), else 0; 6 at
  // once when the logger cannot open its database (the run does not start).
  int run(const std::atomic<bool>& stop);

 private:
  std::atomic<bool> stop_components_{false};  // ends the agents and the logger at once (after a failed start)
  std::unique_ptr<logger::Recording> recording_;
  std::unique_ptr<SimServer> server_;
  std::unique_ptr<agent::AgentGroup> agents_;
};

// "all" or "a,b,c" (--agents) as the agent ids to host; empty for all.
std::vector<std::string> parse_agent_list(const std::string& list);

}  // namespace lpz::server
