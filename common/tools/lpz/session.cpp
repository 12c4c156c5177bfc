#include "session.hpp"

#include <unistd.h>

#include <csignal>

namespace lpz::cli {

std::atomic<bool> g_interrupted{false};

namespace {
void on_interrupt(int) { g_interrupted = true; }
}  // namespace

void install_interrupt_handler() {
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
}

std::string Session::make_node_id() {
  // Ids are at most 11 characters (lpz::kMaxIdLength); the pid tells two tools apart.
  return "cli_" + std::to_string(::getpid() % 10000);
}

Session::Session(const Experiment& experiment, std::chrono::milliseconds timeout)
    : experiment_(experiment),
      timeout_(timeout),
      node_id_(make_node_id()),
      participant_(dds::Participant::create(experiment.vendor, experiment.domain, experiment.network, node_id_)),
      graph_(*participant_, node_id_) {}

ParameterClient& Session::parameters() {
  if (!parameters_) parameters_ = std::make_unique<ParameterClient>(*participant_, node_id_, graph_, timeout_);
  return *parameters_;
}

SimControl& Session::sims() {
  if (!sims_) sims_ = std::make_unique<SimControl>(*participant_, node_id_, graph_, timeout_);
  return *sims_;
}

std::string Session::describe() const {
  return "domain " + std::to_string(domain()) + " (" + dds::to_string(experiment_.vendor) + ", " +
         experiment_.network.describe() + ")";
}

}  // namespace lpz::cli
