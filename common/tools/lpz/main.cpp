// SPDX-License-Identifier: MIT
// lpz: look into and steer a running lpzdds experiment, in the manner of
// `ros2 topic` / `ros2 param`:
//   lpz --config configs/shortcircuit_sox.yaml list
//   lpz echo sensors sc0 --count 5
//   lpz param set sox0 epsC 0.2
//   lpz sim pause
//   lpz console
//   lpz check configs/shortcircuit_sox.yaml configs/sweeps/sox_eps.yaml   (no DDS: the files only)
// Exit codes: 0 done, 1 refused by the target, 2 bad input, 3 no node answered.
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "check.hpp"
#include "commands.hpp"
#include "console.hpp"
#include "errors.hpp"
#include "lpz/config.hpp"
#include "lpz/status.hpp"

namespace {

using lpz::cli::Session;

std::chrono::milliseconds to_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(seconds * 1000));
}

std::string history_file() {
  const char* home = std::getenv("HOME");
  return home ? std::string(home) + "/.lpz_history" : "";
}

int run_console(Session& session, double wait_s) {
  // Other tools see the console in `lpz list`, as a tool.
  lpz::StatusPublisher status(session.participant(), lpz::NodeStatus{session.node_id(), lpz::NodeRole::tool,
                                                                      lpz::NodeState::running, "", "", 0, "", "", 0,
                                                                      0, "console", {}});
  session.parameters();  // start discovery of the protocols now, not at the first command
  session.sims();
  session.graph().collect(to_ms(wait_s));
  lpz::cli::Console console(session, std::cout, std::cerr);
  auto reader = lpz::cli::make_line_reader(
      "lpz> ", history_file(),
      [&console](const std::string& before) { return console.complete(before); });
  const int code = console.run(*reader);
  status.set_state(lpz::NodeState::stopped);
  return reader->interactive() ? 0 : code;
}

// This executable's path (sweep files are checked run by run with it).
std::string self_path(const char* argv0) {
  std::error_code error;
  const auto path = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string(argv0) : path.string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lpz: look into and steer a running lpzdds experiment (nodes, robots, agents, parameters, sims)"};
  app.require_subcommand(1);
  app.fallthrough();  // common options also after the subcommand: lpz list --domain 42
  lpz::CommonOptions options;
  options.log_level = "warn";  // a tool's output is its tables, not the DDS layer's info lines
  lpz::add_common_options(app, options);
  double timeout_s = 5;
  app.add_option("--timeout", timeout_s, "seconds to wait for a node to answer (default 5)")
      ->check(CLI::PositiveNumber);

  double wait_s = 1.5;
  std::string what;
  auto* list = app.add_subcommand("list", "nodes, robots and agents with their state and rates");
  list->add_option("what", what, "nodes | robots | agents (default: all three)")
      ->check(CLI::IsMember({"nodes", "robots", "agents"}));
  list->add_option("--wait", wait_s, "discovery time in seconds (default 1.5)")->check(CLI::NonNegativeNumber);

  lpz::cli::EchoOptions echo_options;
  std::string echo_kind;
  auto* echo = app.add_subcommand("echo", "print a robot's sensors, motors or pose, or an agent's internals");
  echo->add_option("what", echo_kind, "sensors | motors | pose (of a ROBOT) | internals (of an AGENT)")
      ->required()
      ->check(CLI::IsMember({"sensors", "motors", "pose", "internals"}));
  echo->add_option("id", echo_options.id, "ROBOT or AGENT id")->required();
  echo->add_option("--channels", echo_options.channels, "channels to print, e.g. 'C[*]', 'x[0..1]', epsC");
  echo->add_option("--count", echo_options.count, "frames to print, then exit (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  echo->add_flag("--rate", echo_options.rate, "print the measured frame rate instead of the values");

  std::string node, name, value, file;
  auto* param = app.add_subcommand("param", "list, get or set the parameters of an agent or a sim");
  param->require_subcommand(1);
  auto* param_list = param->add_subcommand("list", "every parameter of NODE with value, range and help");
  param_list->add_option("node", node, "agent or sim id")->required();
  auto* param_get = param->add_subcommand("get", "one parameter's value");
  param_get->add_option("node", node, "agent or sim id")->required();
  param_get->add_option("name", name, "parameter name")->required();
  auto* param_set = param->add_subcommand("set", "change a parameter (refused outside its range)");
  param_set->add_option("node", node, "agent or sim id")->required();
  param_set->add_option("name", name, "parameter name")->required();
  param_set->add_option("value", value, "the new value (a number; negative ones after --)")->required();

  auto* store = app.add_subcommand("store", "store an agent's controller to FILE (a path on the agent's host)");
  store->add_option("agent", node, "agent id")->required();
  store->add_option("file", file, "file on the agent's host")->required();
  auto* load = app.add_subcommand("load", "load an agent's controller from FILE (a path on the agent's host)");
  load->add_option("agent", node, "agent id")->required();
  load->add_option("file", file, "file on the agent's host")->required();

  std::string sim_kind, sim_id = "*";
  auto* sim = app.add_subcommand("sim", "pause | resume | step | reset | quit | speed FACTOR");
  sim->add_option("command", sim_kind, "pause | resume | step | reset | quit | speed")
      ->required()
      ->check(CLI::IsMember({"pause", "resume", "step", "reset", "quit", "speed"}));
  sim->add_option("factor", value, "speed: real-time factor (1 = wall clock, 0 = as fast as possible)");
  sim->add_option("--sim", sim_id, "the sim to command (default: every sim, \"*\")");

  auto* console = app.add_subcommand("console", "interactive console: help, list, ls, set, show, store, load, view, "
                                                 "pause, resume, step, reset, speed, quit");
  console->add_option("--wait", wait_s, "discovery time before the first prompt (default 1.5)")
      ->check(CLI::NonNegativeNumber);

  lpz::cli::CheckOptions check_options;
  auto* check = app.add_subcommand("check", "check experiment or sweep files completely, before running them "
                                            "(no DDS; exit 2 and file:line messages for every problem)");
  check->add_option("files", check_options.files, "experiment or sweep files (YAML)")->required();
  check->add_flag("--quiet", check_options.quiet, "print the problems only");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : lpz::cli::kBadInput;  // --help is not an error; a bad option is bad input
  }

  if (*check) return lpz::cli::check_files(check_options, self_path(argv[0]), std::cout, std::cerr);

  return lpz::run_main("lpz", [&] {
    const lpz::Experiment experiment = lpz::load_experiment(options);
    experiment.network.security.require_identity("the lpz tool");  // its node id (cli_<pid>) names no identity
    lpz::setup_logging("lpz", options.log_level);
    lpz::cli::install_interrupt_handler();
    Session session(experiment, to_ms(timeout_s));
    std::ostream& out = std::cout;
    if (*list) {
      session.graph().collect(to_ms(wait_s));
      lpz::cli::print_list(session.graph(), lpz::cli::parse_list_what(what), out);
    } else if (*echo) {
      echo_options.kind = lpz::cli::parse_echo_kind(echo_kind);
      lpz::cli::echo(session, echo_options, out);
    } else if (*param_list) {
      lpz::cli::param_list(session, node, out);
    } else if (*param_get) {
      lpz::cli::param_get(session, node, name, out);
    } else if (*param_set) {
      lpz::cli::param_set(session, node, name, value, out);
    } else if (*store) {
      lpz::cli::store_state(session, node, file, out);
    } else if (*load) {
      lpz::cli::load_state(session, node, file, out);
    } else if (*sim) {
      lpz::cli::sim_command(session, sim_id, sim_kind, value, out);
    } else if (*console) {
      return run_console(session, wait_s);
    }
    return 0;
  });
}
