// SPDX-License-Identifier: MIT
// sim_server --worker: runs one after another in one process, each as a fresh
// `sim_server` with the same options and the run's `--config` would run it
// (its own worlds, seed, agents, logger and recording), so that a sweep of
// short runs does not pay a process's start and end per run.
//
// Protocol (docs/sweeps.md): a request per line on stdin, a JSON object
//   {"config": "/abs/run/config.yaml", "dir": "/abs/run", "log": "sim_server.log", "id": "run_0003"}
// ("dir": the folder the run runs in, as a process started there; "log": its
// output, relative to "dir", else the worker's stderr; "id": echoed), and, when
// the run has ended, a line on stdout
//   {"id": "run_0003", "code": 0, "seconds": 0.213}
// with the exit code the process would have had ("stopped": true when a
// SIGINT/SIGTERM ended it). A request that cannot run (a bad line, a log that
// cannot be opened) is answered with code 2 and "error". The worker ends at the
// end of its input, or after the run a signal stopped.
#pragma once

#include <optional>
#include <string>

#include "serve.hpp"

namespace lpz::server {

struct RunRequest {
  std::string config;
  std::string dir;
  std::string log;
  std::string id;
};

// Throws std::invalid_argument naming what is wrong with the line.
RunRequest parse_run_request(const std::string& line);

// The answer line (without its newline).
std::string run_answer(const std::string& id, int code, double seconds, bool stopped, const std::string& error = "");

// Reads requests from `in_fd` until its end or a stop request, answers on
// `out_fd`; returns the process's exit code (0, or 2 for bad options).
int run_worker(const ServeOptions& options, int in_fd, int out_fd);

}  // namespace lpz::server
