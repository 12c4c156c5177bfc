// SPDX-License-Identifier: MIT
// What every process's main shares: a stop request from SIGINT or SIGTERM
// that the process's loops poll or wait on, the errors a run ends with, and
// the exit codes they mean (docs/architecture.md):
//   0 done, 1 anything else, 2 bad input, 3 the run could not go on,
//   5 the logger found frames missing, 6 the logger's store failed.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>

namespace lpz {

namespace exit_code {
constexpr int done = 0;
constexpr int failed = 1;          // anything not foreseen below
constexpr int bad_input = 2;       // configuration or option; the message names file, line and key
constexpr int cannot_go_on = 3;    // no peer, refused attach, no board
constexpr int frames_missing = 5;  // the logger's recording has gaps
constexpr int storage_failed = 6;  // the logger's store failed (disk full, read-only): what was committed is kept
}  // namespace exit_code

// A failure that ends the process with `code()`. std::invalid_argument and
// config::ConfigError end it with exit_code::bad_input, anything else with
// exit_code::failed.
class ProcessError : public std::runtime_error {
 public:
  ProcessError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// The run cannot start or go on (no agent attached in time, attach refused,
// the board does not answer): exit code 3.
class RunError : public ProcessError {
 public:
  explicit RunError(const std::string& message) : ProcessError(exit_code::cannot_go_on, message) {}
};

// ---- the stop request ---------------------------------------------------------------------------------
// The first SIGINT or SIGTERM asks the process to stop: stop_flag() turns
// true, the on_stop() callbacks run (on a thread of their own, not in the
// signal handler, so they may lock and notify), then wait_for_stop() returns. A
// second signal ends the process at once, the way it would without handlers.

// Installs the handlers (once; later calls do nothing).
void install_stop_handlers();
// True once a stop was requested; pass it to the loops that poll.
const std::atomic<bool>& stop_flag();
bool stop_requested();
// The signal that asked (SIGINT, SIGTERM), 0 when none did (or request_stop()).
int stop_signal();
// Asks to stop as a signal would (a quit command, a test).
void request_stop();
// Waits up to `timeout` for a stop request and its callbacks; true if one came.
bool wait_for_stop(std::chrono::milliseconds timeout);
// Runs `callback` when a stop is requested (at once if one was already): to
// wake a thread that waits on something else, e.g. a dds::Signal.
void on_stop(std::function<void()> callback);

// ---- the entry point ------------------------------------------------------------------------------------
// Runs a main's body and turns what it throws into the exit code above, with
// the message on stderr prefixed by the program's name:
//   int main(int argc, char** argv) { ...parse...; return lpz::run_main("sim_server", [&] { ...; return 0; }); }
int run_main(const std::string& program, const std::function<int()>& body);

}  // namespace lpz
