// SPDX-License-Identifier: MIT
#include "serve.hpp"

#include <spdlog/spdlog.h>

#include <iostream>
#include <vector>

#include "container.hpp"
#include "lpz/process.hpp"
#include "lpz/sim/world.hpp"
#include "lpz/version.hpp"
#include "server.hpp"

namespace lpz::server {

namespace {
std::vector<std::string> robot_ids(const std::vector<std::unique_ptr<sim::World>>& worlds) {
  std::vector<std::string> ids;
  for (const auto& w : worlds)
    for (std::size_t i = 0; i < w->robot_count(); ++i) ids.push_back(w->robot_info(i).id);
  return ids;
}
}  // namespace

dds::Participant& Participants::for_run(const Experiment& exp, const std::string& name) {
  // Hosts profiles and security stay one participant per run: their settings (interfaces, peers,
  // identities) are more than this key can tell apart.
  const bool reusable = exp.network.kind == dds::NetworkProfile::Kind::local && !exp.network.security.enabled;
  const std::string key = reusable ? std::string(dds::to_string(exp.vendor)) + "/" + std::to_string(exp.domain) +
                                         "/" + name
                                   : "";
  if (!participant_ || key.empty() || key != key_) {
    participant_.reset();  // before its successor: one participant of a domain at a time
    participant_ = dds::Participant::create(exp.vendor, exp.domain, exp.network, name);
  }
  key_ = key;
  return *participant_;
}

int serve(const ServeOptions& options, Participants& participants) {
  if (options.common.config_path.empty()) throw std::invalid_argument("--config: an experiment file is required");
  Experiment exp = load_experiment(options.common);
  if (!options.db_path.empty() && !options.hosted_logger)
    throw std::invalid_argument("--db names the database of --logger");
  if (options.hosted_logger) exp.loggers = std::max(exp.loggers, 1);  // the hosted one is waited for like any other
  const auto sim_section = (*exp.root)["sim"];
  auto config = ServerConfig::from_yaml(sim_section);
  if (!options.sim_id.empty()) {
    validate_id(options.sim_id, "--id");
    config.id = options.sim_id;
  }
  if (options.free_running) config.lockstep = false;
  if (options.realtime_factor >= 0) config.realtime_factor = options.realtime_factor;
  config.steps = exp.steps;
  config.loggers = exp.loggers;
  spdlog::drop(config.id);  // a worker's earlier run registered it
  setup_logging(config.id, options.common.log_level);
  spdlog::info("lpzdds {} ({}), experiment '{}', seed {}, {} domain {}, {}", version(), git_revision(), exp.name,
               exp.seed, dds::to_string(exp.vendor), exp.domain, exp.network.describe());
  auto worlds = sim::build_worlds(sim_section, exp.seed);
  if (!options.hosted_agents.empty() || options.hosted_logger) {
    HostedComponents hosted;
    if (!options.hosted_agents.empty()) {
      try {
        hosted.agents = agent::plans_from_file(exp, parse_agent_list(options.hosted_agents));
        agent::finish_plans(hosted.agents, exp);
      } catch (const config::ConfigError& e) {  // named as the process would name it
        std::cerr << "sim_server: hosted controller_agent: configuration error: " << e.what() << "\n";
        return exit_code::bad_input;
      }
    }
    if (options.hosted_logger)
      hosted.logger = logger::plan_recording(exp, options.common.config_path, options.db_path, "", false);
    auto& participant = participants.for_run(exp, config.id);
    refuse_if_served_elsewhere(participant, config, robot_ids(worlds), !exp.network.security.enabled);
    Container container(participant, exp, config, std::move(worlds), std::move(hosted));
    return container.run(stop_flag());
  }
  auto& participant = participants.for_run(exp, config.id);
  refuse_if_served_elsewhere(participant, config, robot_ids(worlds), !exp.network.security.enabled);
  SimServer server(participant, config, std::move(worlds));
  server.run(stop_flag());
  return exit_code::done;
}

}  // namespace lpz::server
