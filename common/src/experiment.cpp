#include "lpz/experiment.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace lpz {

void add_common_options(CLI::App& app, CommonOptions& o) {
  app.add_option("-c,--config", o.config_path, "experiment file (YAML)");
  app.add_option("--dds", o.vendor, "DDS vendor: fastdds | cyclone (default: LPZ_DDS_VENDOR, then the file)");
  app.add_option("--domain", o.domain, "DDS domain id 0..232 (default: the file's experiment.domain)");
  app.add_option("--network", o.network, "network profile: local (loopback only, default) | hosts");
  app.add_option("--interface", o.interface, "hosts profile: network interface to use");
  app.add_option("--peers", o.peers, "hosts profile: comma-separated IPv4 addresses of the hosts");
  app.add_option("--steps", o.steps, "control steps to run (0 = until stopped)");
  app.add_option("--seed", o.seed, "random seed of the run");
  app.add_option("--log-level", o.log_level, "trace | debug | info | warn | error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

namespace {
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}
}  // namespace

Experiment load_experiment(const CommonOptions& o) {
  Experiment e;
  if (!o.config_path.empty()) {
    std::ifstream in(o.config_path);
    if (!in) throw config::ConfigError(o.config_path + ": cannot open the experiment file");
    std::stringstream text;
    text << in.rdbuf();
    e.config_text = text.str();
    e.root = config::Node::parse(e.config_text, o.config_path);
    const config::Node& root = *e.root;
    root.expect_only({"experiment", "dds", "sim", "agents", "logger", "bridge", "sweep"});
    const auto exp = root["experiment"];
    exp.expect_only({"name", "seed", "steps", "domain"});
    e.name = exp.get<std::string>("name");
    e.seed = exp.get<unsigned long long>("seed", 1);
    e.steps = exp.get<unsigned long long>("steps", 0);
    e.domain = exp.get<int>("domain", 0);
    if (e.domain < 0 || e.domain > 232) exp["domain"].fail("a DDS domain id is 0..232");
    if (auto d = root.find("dds")) {
      d->expect_only({"vendor", "network", "interface", "peers"});
      if (auto v = d->find("vendor")) {
        try {
          e.vendor = dds::parse_vendor(v->as<std::string>());
        } catch (const std::invalid_argument& err) {
          v->fail(err.what());
        }
      }
      if (auto n = d->find("network")) {
        try {
          e.network.kind = dds::parse_network_kind(n->as<std::string>());
        } catch (const std::invalid_argument& err) {
          n->fail(err.what());
        }
      }
      e.network.interface = d->get<std::string>("interface", "");
      if (auto p = d->find("peers")) e.network.peers = p->as<std::vector<std::string>>();
    }
    e.loggers = root.has("logger") ? 1 : 0;
  }
  // Environment, then the command line.
  e.vendor = dds::select_vendor(o.vendor, e.vendor);
  dds::apply_network_environment(e.network);
  if (!o.network.empty()) e.network.kind = dds::parse_network_kind(o.network);
  if (!o.interface.empty()) e.network.interface = o.interface;
  if (!o.peers.empty()) e.network.peers = split_commas(o.peers);
  if (o.domain >= 0) e.domain = o.domain;
  if (o.steps >= 0) e.steps = static_cast<uint64_t>(o.steps);
  if (o.seed >= 0) e.seed = static_cast<uint64_t>(o.seed);
  if (e.domain < 0 || e.domain > 232) throw std::invalid_argument("--domain: a DDS domain id is 0..232");
  e.network.validate_and_resolve();
  return e;
}

void setup_logging(const std::string& node_id, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(node_id);
  logger->set_pattern("%H:%M:%S.%e [%n] %^%l%$: %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace lpz
