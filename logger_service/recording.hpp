// SPDX-License-Identifier: MIT
// One recording from start to end: the store opened and the run begun, the
// LoggerService recording until the simulations stop, the run ended with its
// summary. What logger_service and a sim_server hosting a logger (--logger) share.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "lpz/experiment.hpp"
#include "lpz/log/store.hpp"
#include "service.hpp"

namespace lpz::logger {

struct RecordingPlan {
  LoggerConfig config;
  std::string db_path;
  std::string config_path;  // the experiment file, for the record
};

// From the file's `logger` section and the overrides (empty: the file's or the
// default): db runs/<name>.sqlite, id log0. Throws ConfigError / invalid_argument.
RecordingPlan plan_recording(const Experiment& exp, const std::string& config_path, std::string db_path,
                             const std::string& id, bool follow);

class Recording {
 public:
  // Opens (creates) the database and begins the run; the service's readers exist from here on.
  // A database that cannot be opened (a read-only folder, a full disk) is not thrown: run() then
  // tells the experiment why (an Event, a stopped NodeStatus) and returns exit_code::storage_failed.
  Recording(dds::Participant& participant, const Experiment& exp, RecordingPlan plan);
  ~Recording();
  // Records until the simulations stopped (or `stop`), ends the run, prints the
  // summary on stdout. Returns the exit code: 0, 5 when frames were missing,
  // 6 when the store failed (what was committed before is kept).
  int run(const std::atomic<bool>& stop);
  // False when the database could not be opened: run() then only says why.
  bool can_record() const { return store_.has_value(); }
  // The components of the plan's config.local_nodes have ended (LoggerConfig::local_nodes).
  void local_nodes_ended() {
    if (service_) service_->local_nodes_ended();
  }

 private:
  dds::Participant& participant_;
  RecordingPlan plan_;
  std::optional<log::Store> store_;
  std::string open_error_;  // why the store could not be opened
  int64_t run_id_ = 0;
  std::unique_ptr<LoggerService> service_;
};

}  // namespace lpz::logger
