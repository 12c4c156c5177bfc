// SPDX-License-Identifier: MIT
// sim_server: serves the robots of an experiment's `sim` section over DDS.
//   sim_server --config configs/shortcircuit_sox.yaml [--dds fastdds] [--steps 1000]
//   sim_server --config configs/twowheeled_sox.yaml --agents all --logger   (agents and logger in this process)
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "lpz/experiment.hpp"
#include "lpz/process.hpp"
#include "lpz/sim/world.hpp"
#include "lpz/version.hpp"
#include "container.hpp"
#include "server.hpp"

namespace {
std::vector<std::string> robot_ids(const std::vector<std::unique_ptr<lpz::sim::World>>& worlds) {
  std::vector<std::string> ids;
  for (const auto& w : worlds)
    for (std::size_t i = 0; i < w->robot_count(); ++i) ids.push_back(w->robot_info(i).id);
  return ids;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lpzdds simulation server: Bullet worlds of robots, served over DDS"};
  lpz::CommonOptions options;
  lpz::add_common_options(app, options);
  std::string sim_id;
  app.add_option("--id", sim_id, "id of this server (default: the file's sim.id)");
  bool free_running = false;
  app.add_flag("--free", free_running, "free-running instead of lockstep");
  double rtf = -1;
  app.add_option("--realtime-factor", rtf, "1 = wall clock, k = k times faster, 0 = as fast as possible");
  std::string hosted_agents, db_path;
  bool hosted_logger = false;
  app.add_option("--agents", hosted_agents,
                 "host these agents of the file in this process: all, or their ids a,b,c (one DDS participant)");
  app.add_flag("--logger", hosted_logger, "host the file's logger in this process");
  app.add_option("--db", db_path, "with --logger: its SQLite database (default: logger.database, else runs/<name>.sqlite)");
  CLI11_PARSE(app, argc, argv);

  return lpz::run_main("sim_server", [&] {
    if (options.config_path.empty()) throw std::invalid_argument("--config: an experiment file is required");
    lpz::Experiment exp = lpz::load_experiment(options);
    if (!db_path.empty() && !hosted_logger) throw std::invalid_argument("--db names the database of --logger");
    if (hosted_logger) exp.loggers = std::max(exp.loggers, 1);  // the hosted one is waited for like any other
    const auto sim_section = (*exp.root)["sim"];
    auto config = lpz::server::ServerConfig::from_yaml(sim_section);
    if (!sim_id.empty()) {
      lpz::validate_id(sim_id, "--id");
      config.id = sim_id;
    }
    if (free_running) config.lockstep = false;
    if (rtf >= 0) config.realtime_factor = rtf;
    config.steps = exp.steps;
    config.loggers = exp.loggers;
    lpz::setup_logging(config.id, options.log_level);
    spdlog::info("lpzdds {} ({}), experiment '{}', seed {}, {} domain {}, {}", lpz::version(), lpz::git_revision(),
                 exp.name, exp.seed, lpz::dds::to_string(exp.vendor), exp.domain, exp.network.describe());
    auto worlds = lpz::sim::build_worlds(sim_section, exp.seed);
    // SIGINT/SIGTERM end the run as its last step would: run_end and a final status, so the rest stop too.
    lpz::install_stop_handlers();
    if (!hosted_agents.empty() || hosted_logger) {
      lpz::server::HostedComponents hosted;
      if (!hosted_agents.empty()) {
        try {
          hosted.agents = lpz::agent::plans_from_file(exp, lpz::server::parse_agent_list(hosted_agents));
          lpz::agent::finish_plans(hosted.agents, exp);
        } catch (const lpz::config::ConfigError& e) {  // named as the process would name it
          std::cerr << "sim_server: hosted controller_agent: configuration error: " << e.what() << "\n";
          return 2;
        }
      }
      if (hosted_logger) hosted.logger = lpz::logger::plan_recording(exp, options.config_path, db_path, "", false);
      auto participant = lpz::dds::Participant::create(exp.vendor, exp.domain, exp.network, config.id);
      lpz::server::refuse_if_served_elsewhere(*participant, config, robot_ids(worlds), !exp.network.security.enabled);
      lpz::server::Container container(*participant, exp, config, std::move(worlds), std::move(hosted));
      return container.run(lpz::stop_flag());
    }
    auto participant = lpz::dds::Participant::create(exp.vendor, exp.domain, exp.network, config.id);
    lpz::server::refuse_if_served_elsewhere(*participant, config, robot_ids(worlds), !exp.network.security.enabled);
    lpz::server::SimServer server(*participant, config, std::move(worlds));
    server.run(lpz::stop_flag());
    return 0;
  });
}
