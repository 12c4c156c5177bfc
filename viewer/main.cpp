// SPDX-License-Identifier: MIT
// viewer: serves a web page that shows an experiment live (its DDS topics) or
// a recording (--replay), see docs/viewer.md.
//   viewer --config exp.yaml --port 8080 [--listen ADDR] [--control]
//   viewer --replay runs/x.sqlite --port 8080
// Exit status: 0 stopped by a signal, 2 bad input (options, file, port in use).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <thread>

#include "live_feed.hpp"
#include "lpz/experiment.hpp"
#include "replay.hpp"
#include "web_server.hpp"

namespace {

using lpz::viewer::Backend;
using lpz::viewer::json;

// Play, pause, speed and seek of a recording, for the page.
class ReplayBackend : public Backend {
 public:
  ReplayBackend(lpz::viewer::Recording recording, lpz::viewer::SceneModel& model)
      : recording_(std::move(recording)), player_((recording_.describe(model), recording_), model) {}

  std::string mode() const override { return "replay"; }
  json hello_fields() const override {
    return {{"replay",
             {{"first_step", recording_.first_step()},
              {"last_step", recording_.last_step()},
              {"step_size", recording_.step_size()},
              {"control_interval", recording_.control_interval()}}},
            {"warnings", recording_.warnings()}};
  }
  void tick(Clock::time_point now) override { player_.tick(now); }
  void replay_command(const json& m, Clock::time_point now) override {
    const std::string type = m.value("type", std::string());
    if (type == "play") player_.play(now);
    else if (type == "pause") player_.pause();
    else if (type == "speed") {
      if (!m.contains("value") || !m["value"].is_number()) throw std::invalid_argument("speed needs a number \"value\"");
      player_.set_speed(m["value"].get<double>(), now);
    } else if (type == "seek") {
      if (!m.contains("step") || !m["step"].is_number_integer() || m["step"].get<long long>() < 0)
        throw std::invalid_argument("seek needs a step number \"step\" >= 0");
      player_.seek(m["step"].get<uint64_t>(), now);
    }
  }

 private:
  lpz::viewer::Recording recording_;
  lpz::viewer::Player player_;
};

// The page: --web, else next to the sources (a build tree), else installed.
std::string find_web_dir(const std::string& requested) {
  namespace fs = std::filesystem;
  if (!requested.empty()) return requested;
  if (fs::exists(fs::path(LPZ_VIEWER_SOURCE_WEB_DIR) / "index.html")) return LPZ_VIEWER_SOURCE_WEB_DIR;
  std::error_code ec;
  const auto exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "lpzdds" / "viewer" / "web";
    if (fs::exists(installed / "index.html")) return installed.string();
  }
  return LPZ_VIEWER_SOURCE_WEB_DIR;
}

// Watching must not slow the experiment: on a host whose cores the experiment's processes fill, a
// viewer at a higher nice value gets the time they leave, and its threads (the middleware's receive
// threads woken by every pose sample among them) do not preempt theirs. Before any thread starts,
// since threads inherit it. Never lowers a nice value the viewer was started with.
std::string yield_cpu(int nice) {
  errno = 0;
  const int now = getpriority(PRIO_PROCESS, 0);
  if (errno != 0 || nice <= now) return "";
  if (setpriority(PRIO_PROCESS, 0, nice) != 0) return std::string("cannot set nice ") + std::to_string(nice) + ": " + std::strerror(errno);
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lpzdds viewer: watch an experiment or a recording in a browser"};
  lpz::CommonOptions common;
  lpz::add_common_options(app, common);
  lpz::viewer::ServerOptions options;
  std::string replay_path, web_dir;
  int64_t run = 0;
  app.add_option("--port", options.port, "HTTP and WebSocket port (0: any free port)");
  app.add_option("--listen", options.listen, "address to bind (default 127.0.0.1: this host only)");
  app.add_flag("--control", options.control, "let the page change parameters (read-only without it)");
  app.add_option("--replay", replay_path, "serve this recording (logger database) instead of a live experiment")
      ->check(CLI::ExistingFile);
  app.add_option("--run", run, "with --replay: the run to show (default: the newest)");
  app.add_option("--web", web_dir, "serve the page from this folder");
  app.add_option("--three", options.three_dir, "three.js folder (default Debian's libjs-three)");
  int nice = 10;
  app.add_option("--nice", nice, "CPU priority while watching a live experiment (nice value; default 10: the "
                                 "experiment's processes come first; 0: as started)")
      ->check(CLI::Range(0, 19));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  // Signals go to one thread that stops the server; the others never see them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  const std::string nice_problem = replay_path.empty() ? yield_cpu(nice) : "";
  lpz::setup_logging("viewer", common.log_level);
  if (!nice_problem.empty()) spdlog::warn("{}", nice_problem);
  options.web_dir = find_web_dir(web_dir);
  if (!std::filesystem::exists(std::filesystem::path(options.web_dir) / "index.html"))
    spdlog::warn("no page in {} (index.html missing): only the WebSocket works", options.web_dir);

  lpz::viewer::SceneModel model;
  std::unique_ptr<Backend> backend;
  std::string what;
  try {
    if (!replay_path.empty()) {
      auto recording = lpz::viewer::Recording::load(replay_path, run);
      for (const auto& w : recording.warnings()) spdlog::warn("{}", w);
      options.experiment = recording.experiment();
      what = "replay of " + replay_path + ", steps " + std::to_string(recording.first_step()) + ".." +
             std::to_string(recording.last_step());
      if (options.control) spdlog::warn("--control has no effect on a replay");
      options.control = false;
      backend = std::make_unique<ReplayBackend>(std::move(recording), model);
    } else {
      const auto experiment = lpz::load_experiment(common);
      experiment.network.security.require_identity("the viewer");
      options.experiment = experiment.name;
      backend = std::make_unique<lpz::viewer::LiveFeed>(experiment, model);
      what = "live, domain " + std::to_string(experiment.domain) + " (" + lpz::dds::to_string(experiment.vendor) +
             ", " + experiment.network.describe() + ")" + (options.control ? ", with --control" : ", read-only");
    }
  } catch (const std::exception& e) {
    std::cerr << "viewer: " << e.what() << "\n";
    return 2;
  }

  lpz::viewer::WebServer server(options, model, *backend);
  try {
    server.listen();
  } catch (const std::exception& e) {
    std::cerr << "viewer: " << e.what() << "\n";
    return 2;
  }
  const std::string host = options.listen == "0.0.0.0" ? "127.0.0.1" : options.listen;
  std::cout << "viewer: serving http://" << host << ":" << server.port() << "/ (" << what << ")" << std::endl;

  std::thread signal_thread([&] {
    int received = 0;
    sigwait(&signals, &received);
    server.stop();
  });
  server.run();
  // run() also returns when the server failed on its own: wake the signal thread then.
  ::kill(::getpid(), SIGTERM);
  signal_thread.join();
  return 0;
}
