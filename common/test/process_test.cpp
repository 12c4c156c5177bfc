// SPDX-License-Identifier: MIT
#include "lpz/process.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

#include "lpz/config.hpp"
#include "lpz/sleep_watch.hpp"

namespace {

using lpz::SleepDetector;
using lpz::SleepWatch;

int exit_code_of(const std::function<void()>& body) {
  return lpz::run_main("test", [&] {
    body();
    return 0;
  });
}

TEST(Process, ExceptionsBecomeTheDocumentedExitCodes) {
  EXPECT_EQ(exit_code_of([] {}), 0);
  EXPECT_EQ(exit_code_of([] { throw lpz::config::ConfigError("exp.yaml:3: sim.mode: expected lockstep"); }), 2);
  EXPECT_EQ(exit_code_of([] { throw std::invalid_argument("--config: an experiment file is required"); }), 2);
  EXPECT_EQ(exit_code_of([] { throw lpz::RunError("no agent attached"); }), 3);
  EXPECT_EQ(exit_code_of([] { throw lpz::ProcessError(lpz::exit_code::frames_missing, "gaps"); }), 5);
  EXPECT_EQ(exit_code_of([] { throw std::runtime_error("disk full"); }), 1);
  EXPECT_EQ(lpz::run_main("test", [] { return 5; }), 5);
}

TEST(Process, TheMessageGoesToStderrWithTheProgramName) {
  testing::internal::CaptureStderr();
  exit_code_of([] { throw lpz::RunError("no agent attached"); });
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "test: no agent attached\n");
}

// In a child process (a death test): the stop request is once per process.
int signal_requests_stop(int sig) {
  lpz::install_stop_handlers();
  std::atomic<int> called{0};
  lpz::on_stop([&] { ++called; });
  if (lpz::stop_requested() || lpz::wait_for_stop(std::chrono::milliseconds(20))) return 10;
  std::raise(sig);  // the process goes on: the handler only asks to stop
  if (!lpz::stop_flag()) return 11;
  if (!lpz::wait_for_stop(std::chrono::seconds(5))) return 12;
  if (lpz::stop_signal() != sig) return 13;
  if (called != 1) return 14;
  lpz::on_stop([&] { ++called; });  // registered late: runs at once
  if (called != 2) return 15;
  return 0;
}

TEST(Process, SigtermRequestsAStop) {
  EXPECT_EXIT(std::exit(signal_requests_stop(SIGTERM)), testing::ExitedWithCode(0), "");
}
TEST(Process, SigintRequestsAStop) {
  EXPECT_EXIT(std::exit(signal_requests_stop(SIGINT)), testing::ExitedWithCode(0), "");
}

TEST(Process, TheSecondSignalEndsTheProcessAtOnce) {
  EXPECT_EXIT(
      {
        lpz::install_stop_handlers();
        std::raise(SIGTERM);
        std::raise(SIGTERM);
        std::exit(0);  // not reached
      },
      testing::KilledBySignal(SIGTERM), "");
}

}  // namespace

// ---- noticing that the process slept ----------------------------------------------------------------------

TEST(SleepDetector, AGapLongerThanTheThresholdIsASleep) {
  using std::chrono::milliseconds;
  SleepDetector d(milliseconds(250));
  EXPECT_FALSE(d.look(milliseconds(1000))) << "the first look has nothing to compare with";
  EXPECT_FALSE(d.look(milliseconds(1050)));
  EXPECT_FALSE(d.look(milliseconds(1300))) << "exactly the threshold is no sleep";
  EXPECT_TRUE(d.look(milliseconds(3300)));
  EXPECT_FALSE(d.look(milliseconds(3350)));
  EXPECT_EQ(d.sleeps(), 1u);
  EXPECT_EQ(d.last_sleep(), milliseconds(2000));
}

// The real thing: this process stops itself (SIGSTOP) and a child continues it 700 ms later.
TEST(SleepWatch, NoticesThatTheProcessWasStoppedAndContinued) {
  using std::chrono::milliseconds;
  auto& watch = SleepWatch::process();
  uint64_t seen = watch.sleeps().count;
  std::this_thread::sleep_for(milliseconds(120));
  milliseconds slept{0};
  EXPECT_FALSE(watch.slept_since(seen, milliseconds(0), slept)) << "running, not sleeping";
  const pid_t parent = getpid();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    usleep(700 * 1000);
    kill(parent, SIGCONT);
    _exit(0);
  }
  raise(SIGSTOP);
  waitpid(child, nullptr, 0);
  uint64_t other = seen;  // a second user of the watch learns of it too
  EXPECT_TRUE(watch.slept_since(seen, milliseconds(500), slept));
  EXPECT_GE(slept.count(), 500) << "stopped for about 700 ms";
  EXPECT_LT(slept.count(), 5000);
  EXPECT_FALSE(watch.slept_since(seen, milliseconds(0), slept)) << "told once";
  EXPECT_FALSE(watch.slept_since(other, milliseconds(5000), slept)) << "shorter than that user's minimum";
}
