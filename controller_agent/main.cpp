// controller_agent: one controller driving one robot over DDS.
//   controller_agent --config configs/shortcircuit_sox.yaml --agent sox0
//   controller_agent --robot sc0 --controller sox --set epsC=0.2 --noise 0.05 [--dds fastdds]
//   controller_agent offline --controller sox --world tanh ...   (no DDS, see --help there)
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <iostream>
#include <sstream>

#include "agent.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/experiment.hpp"
#include "lpz/version.hpp"
#include "offline.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// The agent entry of the file: by id, or the only one.
lpz::config::Node agent_entry(const lpz::Experiment& exp, const std::string& id) {
  const auto agents = (*exp.root)["agents"].items();
  if (agents.empty()) (*exp.root)["agents"].fail("the list of agents is empty");
  std::string ids;
  for (const auto& a : agents) {
    const auto aid = a.get<std::string>("id");
    if (aid == id || (id.empty() && agents.size() == 1)) return a;
    ids += " " + aid;
  }
  if (id.empty()) throw std::invalid_argument("the file has several agents: choose one with --agent (" + ids + " )");
  throw std::invalid_argument("no agent '" + id + "' in " + exp.root->file() + " (agents:" + ids + " )");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "offline") == 0) return offline_main(argc - 1, argv + 1);

  CLI::App app{"lpzdds controller agent: drives a robot (simulated or real) with a self-organizing controller"};
  lpz::CommonOptions options;
  lpz::add_common_options(app, options);
  std::string agent_id, id_override, robot, robot_kind, controller = "sox", noise_kind = "colored", state_file;
  std::vector<std::string> sets;
  double noise = 0.05, tau = 0.1;
  int internals_interval = 1;
  bool take_over = false;
  double attach_timeout = 30;
  app.add_option("--agent", agent_id, "the agent entry of the experiment file to run (its id)");
  app.add_option("--id", id_override, "id of this agent (default: the entry's id; at most 11 characters)");
  app.add_option("--robot", robot, "id of the robot to drive (default: the entry's robot, else the first free)");
  app.add_option("--robot-kind", robot_kind, "drive the first free robot of this kind");
  app.add_option("--controller", controller, "without a file: controller kind (sox, sos, invertmotornstep, dep, ...)");
  app.add_option("--set", sets, "without a file: controller parameter, name=value (repeatable)");
  app.add_option("--noise", noise, "without a file: noise strength");
  app.add_option("--noise-kind", noise_kind, "without a file: none | white | colored");
  app.add_option("--tau", tau, "without a file: colored noise time constant");
  app.add_option("--internals-interval", internals_interval, "without a file: publish internals every k-th step");
  app.add_option("--state", state_file, "start from this stored controller state");
  app.add_flag("--take-over", take_over, "replace the robot's current agent (hot swap)");
  app.add_option("--attach-timeout", attach_timeout, "seconds to wait for the robot and the attach");
  CLI11_PARSE(app, argc, argv);

  try {
    const lpz::Experiment exp = lpz::load_experiment(options);
    lpz::agent::AgentConfig config;
    std::unique_ptr<lpz::ctrl::AgentCore> core;
    uint64_t seed = exp.seed;
    if (exp.root) {
      const auto entry = agent_entry(exp, agent_id);
      entry.expect_only({"id", "robot", "robot_kind", "take_over", "seed", "controller", "wiring",
                         "internals_interval"});
      config.id = entry.get<std::string>("id");
      config.robot_id = entry.get<std::string>("robot", "");
      config.robot_kind = entry.get<std::string>("robot_kind", "");
      config.take_over = entry.get<bool>("take_over", false);
      seed = entry.get<unsigned long long>("seed", seed);
      core = lpz::ctrl::make_agent_core(entry, seed);
    } else {
      // The command line as an agent entry, so it is checked exactly like a file.
      std::ostringstream yaml;
      yaml << "controller:\n  kind: " << controller << "\n  params: {";
      for (std::size_t i = 0; i < sets.size(); ++i) {
        const auto eq = sets[i].find('=');
        if (eq == std::string::npos) throw std::invalid_argument("--set '" + sets[i] + "': expected name=value");
        yaml << (i ? ", " : "") << sets[i].substr(0, eq) << ": " << sets[i].substr(eq + 1);
      }
      yaml << "}\nwiring: {kind: one_to_one, noise: " << noise_kind << ", strength: " << noise << ", tau: " << tau
           << "}\ninternals_interval: " << internals_interval << "\n";
      core = lpz::ctrl::make_agent_core(lpz::config::Node::parse(yaml.str(), "<command line>"), seed);
      config.id = agent_id.empty() ? controller.substr(0, 6) + "_" + std::to_string(::getpid() % 10000) : agent_id;
    }
    if (!id_override.empty()) config.id = id_override;
    if (!robot.empty()) config.robot_id = robot;
    if (!robot_kind.empty()) config.robot_kind = robot_kind;
    if (take_over) config.take_over = true;
    if (!state_file.empty()) core->initial_state_file = state_file;
    lpz::validate_id(config.id, "agent id");
    if (!config.robot_id.empty()) lpz::validate_id(config.robot_id, "robot id");
    config.loggers = exp.loggers;
    config.secured = exp.network.security.enabled;
    config.attach_timeout = std::chrono::milliseconds(static_cast<long long>(attach_timeout * 1000));
    lpz::setup_logging(config.id, options.log_level);
    spdlog::info("lpzdds {} ({}), {} with seed {}, {} domain {}, {}", lpz::version(), lpz::git_revision(),
                 core->controller().kind(), seed, lpz::dds::to_string(exp.vendor), exp.domain,
                 exp.network.describe());

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    auto participant = lpz::dds::Participant::create(exp.vendor, exp.domain, exp.network, config.id);
    lpz::agent::Agent agent(*participant, config, std::move(core));
    agent.run(g_stop);
    return 0;
  } catch (const lpz::config::ConfigError& e) {
    std::cerr << "controller_agent: configuration error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "controller_agent: " << e.what() << "\n";
    return 2;
  } catch (const lpz::agent::AgentError& e) {
    std::cerr << "controller_agent: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "controller_agent: error: " << e.what() << "\n";
    return 1;
  }
}
