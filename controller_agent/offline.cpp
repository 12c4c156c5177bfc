// SPDX-License-Identifier: MIT
#include "offline.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/worlds.hpp"

namespace {

std::vector<double> parse_list(const std::string& text) {
  std::vector<double> values;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw std::invalid_argument("--x0: '" + item + "' is not a number");
    values.push_back(v);
  }
  if (values.empty()) throw std::invalid_argument("--x0: empty list");
  return values;
}

std::pair<std::string, double> parse_assignment(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--set expects name=value, got '" + text + "'");
  const std::string value = text.substr(eq + 1);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size())
    throw std::invalid_argument("--set " + text + ": '" + value + "' is not a number");
  return {text.substr(0, eq), v};
}

class CsvWriter {
 public:
  explicit CsvWriter(std::FILE* f) : f_(f) {}
  void header(int n, int m, const std::vector<std::string>& internals) {
    std::fputs("t", f_);
    for (int i = 0; i < n; ++i) std::fprintf(f_, ",x[%d]", i);
    for (int i = 0; i < m; ++i) std::fprintf(f_, ",y[%d]", i);
    // names such as A[0,1] hold a comma: quote them (RFC 4180)
    for (const auto& name : internals)
      std::fprintf(f_, name.find(',') == std::string::npos ? ",%s" : ",\"%s\"", name.c_str());
    std::fputc('\n', f_);
  }
  void row(long t, const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& internals) {
    std::fprintf(f_, "%ld", t);
    for (const Eigen::VectorXd* v : {&x, &y, &internals})
      for (Eigen::Index i = 0; i < v->size(); ++i) std::fprintf(f_, ",%.17g", (*v)(i));
    std::fputc('\n', f_);
  }

 private:
  std::FILE* f_;
};

}  // namespace

int offline_main(int argc, char** argv) {
  CLI::App app{"Runs a controller in a toy world without DDS and writes a CSV trajectory"};
  std::string controller = "sox", world_name = "tanh", x0_text, csv_path, load_path, store_path;
  std::string noise_kind = "colored";
  long steps = 2000;
  int n = 0;
  unsigned long long seed = 1234;
  double noise = 0.0, tau = 0.1;
  std::vector<std::string> sets;
  app.add_option("--controller", controller, "controller kind (" + [] {
    std::string k;
    for (const auto& s : lpz::ctrl::controller_kinds()) k += (k.empty() ? "" : ", ") + s;
    return k;
  }() + ")")->capture_default_str();
  app.add_option("--world", world_name, "toy world: short (x' = y), tanh (x' = tanh(0.9 y + 0.1 x)), rot (n = 2)")
      ->check(CLI::IsMember(lpz::ctrl::world_names()))
      ->capture_default_str();
  app.add_option("--steps", steps, "number of steps")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--x0", x0_text, "initial sensors, comma separated (default 0.1,-0.2 repeated)");
  app.add_option("--n", n, "number of sensors = motors (default: the length of --x0, else 2)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "seed of the agent's drand48 generator")->capture_default_str();
  app.add_option("--noise", noise, "sensor noise strength (0: no noise)")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  app.add_option("--noise-kind", noise_kind, "noise kind when --noise > 0")
      ->check(CLI::IsMember({"white", "colored"}))
      ->capture_default_str();
  app.add_option("--tau", tau, "time constant of the colored noise")->check(CLI::Range(1e-6, 1.0))->capture_default_str();
  app.add_option("--csv", csv_path, "output CSV file ('-' for standard output)")->required();
  app.add_option("--set", sets, "parameter override name=value (repeatable)");
  app.add_option("--load", load_path, "start from this agent/controller state file");
  app.add_option("--store", store_path, "store the agent state here after the run");
  std::string agent_config, agent_id;
  app.add_option("--agent-config", agent_config,
                 "take the controller and wiring from an agent entry of this experiment file (e.g. qprimitives)");
  app.add_option("--agent", agent_id, "with --agent-config: the entry's id (default: the only one)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    std::vector<double> x0v;
    if (!x0_text.empty()) x0v = parse_list(x0_text);
    if (n == 0) n = x0v.empty() ? 2 : static_cast<int>(x0v.size());
    if (!x0v.empty() && static_cast<int>(x0v.size()) != n)
      throw std::invalid_argument("--x0 has " + std::to_string(x0v.size()) + " values but --n is " + std::to_string(n));
    if (x0v.empty())
      for (int i = 0; i < n; ++i) x0v.push_back(i % 2 == 0 ? 0.1 : -0.2);
    if (world_name == "rot" && n != 2) throw std::invalid_argument("--world rot needs n = 2");

    lpz::ctrl::WiringConfig wc;
    wc.noise = noise > 0 ? lpz::ctrl::parse_noise_kind(noise_kind) : lpz::ctrl::NoiseKind::none;
    wc.strength = noise;
    wc.tau = tau;
    std::unique_ptr<lpz::ctrl::AgentCore> core;
    if (agent_config.empty()) {
      core = std::make_unique<lpz::ctrl::AgentCore>(lpz::ctrl::make_controller(controller), lpz::ctrl::Wiring(wc), seed);
    } else {
      const auto file = lpz::config::Node::load_file(agent_config);
      const auto entries = file["agents"].items();
      const lpz::config::Node* entry = nullptr;
      for (const auto& e : entries)
        if (agent_id.empty() ? entries.size() == 1 : e.get<std::string>("id") == agent_id) entry = &e;
      if (!entry)
        throw std::invalid_argument(agent_config + ": " +
                                    (agent_id.empty() ? "several agents: choose one with --agent" : "no agent '" + agent_id + "'"));
      core = lpz::ctrl::make_agent_core(*entry, seed);
    }
    lpz::ctrl::AgentCore& agent = *core;
    for (const auto& s : sets) {
      const auto [name, value] = parse_assignment(s);
      agent.set(name, value);
      // with --load: set again after the state file is loaded (a stored state plus overrides)
      if (agent.controller().has_parameter(name)) agent.parameter_overrides.emplace_back(name, value);
    }
    std::vector<std::string> events;
    agent.on_event = [&](const std::string& e) {
      std::cerr << "offline: " << e << "\n";
      events.push_back(e);
    };
    if (!load_path.empty()) agent.initial_state_file = load_path;
    const auto world = lpz::ctrl::make_world(world_name);
    agent.init(n, n);

    std::FILE* out = csv_path == "-" ? stdout : std::fopen(csv_path.c_str(), "w");
    if (!out) throw std::runtime_error("cannot write '" + csv_path + "'");
    CsvWriter csv(out);
    csv.header(n, n, agent.internal_names());
    Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(x0v.data(), n), y(n), x_next(n), internals;
    for (long t = 0; t < steps; ++t) {
      agent.step(x, y);
      agent.internals(internals);
      csv.row(t, x, y, internals);
      world->advance(x, y, x_next);
      x = x_next;
    }
    const bool write_failed = std::ferror(out) != 0;
    if (out != stdout) std::fclose(out);
    if (write_failed) throw std::runtime_error("writing '" + csv_path + "' failed");
    if (!store_path.empty()) agent.store_file(store_path);
  } catch (const std::exception& e) {
    std::cerr << "offline: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
