// SPDX-License-Identifier: MIT
#include "recording.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <ctime>
#include <filesystem>
#include <iostream>

#include "lpz/log/logger_section.hpp"
#include "lpz/process.hpp"
#include "lpz/status.hpp"
#include "lpz/version.hpp"

namespace lpz::logger {

namespace {
std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

log::Store open_store(const std::string& db_path) {
  const auto parent = std::filesystem::path(db_path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  return log::Store::open(db_path);
}
}  // namespace

RecordingPlan plan_recording(const Experiment& exp, const std::string& config_path, std::string db_path,
                             const std::string& id, bool follow) {
  RecordingPlan plan;
  plan.config_path = config_path;
  if (exp.root && exp.root->has("logger")) {
    // The same reader `lpz check` uses.
    const auto section = log::read_logger_section((*exp.root)["logger"]);
    plan.config.id = section.id;
    if (db_path.empty()) db_path = section.database;
  }
  if (!id.empty()) plan.config.id = id;
  validate_id(plan.config.id, "logger id");
  plan.db_path = db_path.empty() ? "runs/" + exp.name + ".sqlite" : db_path;
  plan.config.exit_when_sims_stop = !follow;
  return plan;
}

Recording::Recording(dds::Participant& participant, const Experiment& exp, RecordingPlan plan)
    : participant_(participant), plan_(std::move(plan)) {
  try {
    store_.emplace(open_store(plan_.db_path));
    log::RunMetadata meta;
    meta.name = exp.name;
    meta.config_yaml = exp.config_text;
    meta.config_path = plan_.config_path;
    meta.seed = std::to_string(exp.seed);
    meta.vendor = dds::to_string(exp.vendor);
    meta.version = version();
    meta.git_revision = git_revision();
    meta.host = host_name();
    meta.started_at = utc_now();
    run_id_ = store_->begin_run(meta);
  } catch (const std::runtime_error& e) {  // also std::filesystem_error: a folder that cannot be made
    open_error_ = e.what();
    const auto parent = std::filesystem::path(plan_.db_path).parent_path();
    const std::string folder = parent.empty() ? "." : parent.string();
    if (access(folder.c_str(), W_OK) != 0)
      open_error_ += " (the folder " + folder + " is not writable: " + std::strerror(errno) + ")";
    store_.reset();
    return;
  }
  spdlog::info("recording run {} of '{}' into {} ({} domain {}, {})", run_id_, exp.name, plan_.db_path,
               dds::to_string(exp.vendor), exp.domain, exp.network.describe());
  service_ = std::make_unique<LoggerService>(participant, *store_, run_id_, plan_.config);
}

Recording::~Recording() = default;

int Recording::run(const std::atomic<bool>& stop) {
  if (!store_) {
    StatusPublisher status(participant_, plan_.config.id, NodeRole::logger, NodeState::starting);
    announce_recording_stopped(participant_, status, 0, open_error_);
    std::cerr << "logger_service: cannot record into " << plan_.db_path << ": " << open_error_ << "\n";
    return exit_code::storage_failed;
  }
  const auto summary = service_->run(stop);
  const std::string json = "{\"frames\": " + std::to_string(summary.frames) +
                           ", \"missing\": " + std::to_string(summary.missing) +
                           ", \"died_with_driver\": " + std::to_string(summary.died_with_driver) +
                           ", \"not_held\": " + std::to_string(summary.not_held) + "}";
  if (!summary.storage_error.empty()) {
    std::cerr << "logger_service: recording into " << plan_.db_path << " stopped after " << summary.frames
              << " frames: " << summary.storage_error << "; what was committed before is kept (lpz_log check --db "
              << plan_.db_path << ")\n";
    return exit_code::storage_failed;
  }
  store_->end_run(run_id_, utc_now(), json);
  std::cout << summary.text << std::flush;
  if (summary.missing > 0) {
    spdlog::error("{} frames were missing: see the lines marked MISSING above", summary.missing);
    return exit_code::frames_missing;
  }
  if (summary.died_with_driver > 0)
    spdlog::warn("{} frames died with the agents that drove (from an agent's last recorded frame until its "
                 "death was noticed; an answer may have reached the server only): not a loss of the recording, "
                 "see above", summary.died_with_driver);
  if (summary.not_held > 0)
    spdlog::warn("{} frames were not kept for this logger by its servers (they went on without it: given up "
                 "after sim.logger_timeout, or a joining not confirmed): named, see above", summary.not_held);
  spdlog::info("run {} recorded: {} frames, none missing, in {}", run_id_, summary.frames, plan_.db_path);
  return 0;
}

}  // namespace lpz::logger
