// SPDX-License-Identifier: MIT
#include "container.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <iostream>
#include <sstream>
#include <thread>

namespace lpz::server {

using namespace std::chrono_literals;

std::vector<std::string> parse_agent_list(const std::string& list) {
  if (list == "all") return {};
  std::vector<std::string> ids;
  std::stringstream in(list);
  std::string id;
  while (std::getline(in, id, ','))
    if (!id.empty()) ids.push_back(id);
  if (ids.empty()) throw std::invalid_argument("--agents '" + list + "': expected all or a list of agent ids a,b,c");
  return ids;
}

Container::Container(dds::Participant& participant, const Experiment& exp, ServerConfig config,
                     std::vector<std::unique_ptr<sim::World>> worlds, HostedComponents hosted) {
  if (hosted.logger) {
    // The logger ends once the sims stopped and nothing came for drain_quiet. The frames of the
    // components in this process are in its readers by then (the server waits for their
    // acknowledgements before it says it stopped), and a remote driver's last motors reached the
    // server, and so the logger, before that last step. The default 0.5 s is for loggers far from
    // the run; here it would be most of a short run's end.
    hosted.logger->config.drain_quiet = 20ms;
    // Frames from this process are in its readers once their writers have ended: told so, the
    // logger ends without that wait when nobody else sends (container.run).
    hosted.logger->config.local_nodes.insert(config.id);
    for (const auto& plan : hosted.agents) hosted.logger->config.local_nodes.insert(plan.config.id);
    recording_ = std::make_unique<logger::Recording>(participant, exp, std::move(*hosted.logger));
  }
  server_ = std::make_unique<SimServer>(participant, std::move(config), std::move(worlds));
  for (auto& plan : hosted.agents) plan.config.learn_in_handler = true;
  agents_ = std::make_unique<agent::AgentGroup>(participant, std::move(hosted.agents));
}

Container::~Container() = default;

int Container::run(const std::atomic<bool>& stop) {
  // Nothing of the run could be recorded: it does not start (the server would wait its start_timeout
  // for this logger). The logger tells the experiment why and exits storage_failed.
  if (recording_ && !recording_->can_record()) return recording_->run(stop_components_);
  int logger_code = 0;
  std::thread logger;
  if (recording_)
    logger = std::thread([&] {
      try {
        logger_code = recording_->run(stop_components_);
      } catch (const std::exception& e) {
        std::cerr << "sim_server: logger: error: " << e.what() << "\n";
        logger_code = 1;
      }
    });
  agents_->start(stop_components_);

  int code = 0;
  try {
    server_->run(stop);
  } catch (const RunError& e) {
    std::cerr << "sim_server: " << e.what() << "\n";
    code = 3;
  } catch (const std::exception& e) {
    std::cerr << "sim_server: error: " << e.what() << "\n";
    code = 1;
  }
  // After a failed start nothing will end the agents and the logger but us.
  if (code != 0) stop_components_ = true;
  const auto failures = agents_->join();
  if (recording_) recording_->local_nodes_ended();
  for (const auto& failure : failures) std::cerr << "sim_server: agent " << failure << "\n";
  if (logger.joinable()) logger.join();
  if (code == 0 && !failures.empty()) code = 3;
  if (code == 0) code = logger_code;
  return code;
}

}  // namespace lpz::server
