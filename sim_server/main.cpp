// SPDX-License-Identifier: MIT
// sim_server: serves the robots of an experiment's `sim` section over DDS.
//   sim_server --config configs/shortcircuit_sox.yaml [--dds fastdds] [--steps 1000]
//   sim_server --config configs/twowheeled_sox.yaml --agents all --logger   (agents and logger in this process)
//   sim_server --worker --agents all --logger < requests                  (runs one after another, worker.hpp)
#include <CLI/CLI.hpp>
#include <unistd.h>

#include "lpz/experiment.hpp"
#include "lpz/process.hpp"
#include "serve.hpp"
#include "worker.hpp"

int main(int argc, char** argv) {
  CLI::App app{"lpzdds simulation server: Bullet worlds of robots, served over DDS"};
  lpz::server::ServeOptions options;
  lpz::add_common_options(app, options.common);
  app.add_option("--id", options.sim_id, "id of this server (default: the file's sim.id)");
  app.add_flag("--free", options.free_running, "free-running instead of lockstep");
  app.add_option("--realtime-factor", options.realtime_factor,
                 "1 = wall clock, k = k times faster, 0 = as fast as possible");
  app.add_option("--agents", options.hosted_agents,
                 "host these agents of the file in this process: all, or their ids a,b,c (one DDS participant)");
  app.add_flag("--logger", options.hosted_logger, "host the file's logger in this process");
  app.add_option("--db", options.db_path,
                 "with --logger: its SQLite database (default: logger.database, else runs/<name>.sqlite)");
  bool worker = false;
  app.add_flag("--worker", worker,
               "run the runs requested on stdin one after another, each as this command with its --config would "
               "(one JSON request per line, one answer per run on stdout; docs/sweeps.md)");
  CLI11_PARSE(app, argc, argv);

  return lpz::run_main("sim_server", [&] {
    if (worker) {
      // Answers go to the stdout we were given; anything else a run or the worker prints goes to
      // stderr (or the run's log), never into the answers.
      const int answers = ::dup(1);
      ::dup2(2, 1);
      return lpz::server::run_worker(options, 0, answers);
    }
    // SIGINT/SIGTERM end the run as its last step would: run_end and a final status, so the rest stop too.
    lpz::install_stop_handlers();
    lpz::server::Participants participants;
    return lpz::server::serve(options, participants);
  });
}
