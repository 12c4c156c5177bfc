// SPDX-License-Identifier: MIT
#include "lpz/process.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <iostream>
#include <mutex>
#include <thread>
#include <condition_variable>
#include <vector>

#include "lpz/config.hpp"

namespace lpz {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
int g_pipe[2] = {-1, -1};  // the handler writes a byte; the watcher thread reads it

std::mutex g_mutex;
std::condition_variable g_stopped;
bool g_announced = false;  // the watcher has seen the request (under g_mutex)
bool g_callbacks_ran = false;  // ... and the stop callbacks have run: waiters wake after them (under g_mutex)
std::vector<std::function<void()>> g_callbacks;

extern "C" void on_signal(int sig) {
  if (g_stop.exchange(true)) {  // the second signal: end now, as without a handler
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
  const char byte = 1;
  if (g_pipe[1] >= 0) (void)!::write(g_pipe[1], &byte, 1);
}

// Runs the callbacks, then wakes the waiters, once: a waiter that wakes can rely on the callbacks having run.
void announce() {
  std::vector<std::function<void()>> callbacks;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_announced) return;
    g_announced = true;
    callbacks = g_callbacks;
  }
  for (const auto& callback : callbacks) callback();
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_callbacks_ran = true;
  }
  g_stopped.notify_all();
}

void watch() {
  char byte = 0;
  while (::read(g_pipe[0], &byte, 1) < 0 && errno == EINTR) {
  }
  announce();
}

}  // namespace

void install_stop_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (::pipe2(g_pipe, O_CLOEXEC) != 0) throw std::runtime_error("cannot create the stop request's pipe");
    std::thread(watch).detach();
    struct sigaction action {};
    action.sa_handler = on_signal;
    action.sa_flags = SA_RESTART;  // blocking calls go on; the loops poll the flag
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
  });
}

const std::atomic<bool>& stop_flag() { return g_stop; }

bool stop_requested() { return g_stop; }

int stop_signal() { return g_signal; }

void request_stop() {
  if (g_stop.exchange(true)) return;
  announce();
}

bool wait_for_stop(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(g_mutex);
  return g_stopped.wait_for(lock, timeout, [] { return g_callbacks_ran; });
}

void on_stop(std::function<void()> callback) {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (!g_announced) {
      g_callbacks.push_back(std::move(callback));
      return;
    }
  }
  callback();
}

int run_main(const std::string& program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const ProcessError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return e.code();
  } catch (const config::ConfigError& e) {
    std::cerr << program << ": configuration error: " << e.what() << "\n";
    return exit_code::bad_input;
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return exit_code::bad_input;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return exit_code::failed;
  }
}

}  // namespace lpz
