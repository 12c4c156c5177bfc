// SPDX-License-Identifier: MIT
// `lpz_log check`: recount every source from its stored steps and compare
// with the logger's own counters, so a loss shows up even if the logger
// died before it could report.
#include <algorithm>

#include "lpz/log/export.hpp"
#include "lpz/log/store.hpp"
#include "sequence.hpp"

namespace lpz::log {

bool CheckReport::ok() const {
  if (integrity != "ok") return false;
  for (const auto& s : sources) {
    if (!s.ok()) return false;
  }
  return true;
}

namespace {
// The spans in which `robot` was driven, from the logger's driver events.
std::vector<DriveSpan> drive_spans(const std::vector<EventRow>& events, const std::string& robot) {
  std::vector<DriveSpan> spans;
  for (const auto& e : events) {
    if (e.source != robot) continue;
    if (e.kind == kDriverEvent) spans.push_back(DriveSpan{e.step, !e.text.empty(), false, e.text});
    if (e.kind == kDriverDiedEvent) spans.push_back(DriveSpan{e.step, false, true, ""});
  }
  return spans;
}

// How far a robot's per-step streams were due, as far as the logger knew: from
// step 0 (kFromStepZeroEvent) and up to its server's run_end (both recorded).
struct StreamBounds {
  bool sensors_from_zero = false, motors_from_zero = false;
  uint64_t server_steps = 0;  // 0: unknown
};
StreamBounds stream_bounds(const std::vector<EventRow>& events, const std::string& robot) {
  StreamBounds b;
  std::string server;
  for (const auto& e : events)
    if (e.kind == kFromStepZeroEvent && e.source == robot) {
      const auto f = parse_from_step_zero(e.text);
      server = f.server;
      b.sensors_from_zero = f.sensors;
      b.motors_from_zero = f.motors;
    }
  if (!server.empty())
    for (const auto& e : events)
      if (e.kind == kRunEndEvent && e.source == server) b.server_steps = e.step;
  return b;
}

// The stream as the database tells it, for the one rule of what it should hold (account_stream).
StreamFacts facts_of(const std::string& kind, const SourceStats& stats, const StepGapFinder& held,
                     const std::vector<DriveSpan>& spans, bool per_step, const StreamBounds& b, uint32_t interval) {
  StreamFacts f;
  f.kind = kind;
  f.stats = held.bounded(stats);  // the stored steps' bounds, the gaps between them
  f.stats.gaps = 0;
  for (const auto& g : held.gaps()) f.stats.gaps += (g.next_step - g.after_step) / (interval ? interval : 1) - 1;
  f.gaps = held.gaps();
  f.per_step = per_step;
  f.spans = spans;
  f.server_steps = b.server_steps;
  f.from_step_zero = kind == "motors" ? b.motors_from_zero : b.sensors_from_zero;
  f.interval = interval;
  return f;
}
}  // namespace

CheckReport check(const Reader& reader, int64_t run) {
  reader.run(run);  // a clear error for an unknown run
  CheckReport report;
  report.integrity = reader.integrity_check();
  const auto events = reader.events(run);
  for (auto& source : reader.sources(run)) {
    SourceCheck result;
    SequenceTracker recount(source.step_interval);
    // A robot's motors come only while it is driven, an agent's internals only while it drives: a jump
    // over steps in which the robot ran free is no loss, nor one over the last steps of a driver that
    // died (the logger's own account).
    std::vector<DriveSpan> spans;
    if (source.kind == "motors") spans = drive_spans(events, source.name);
    if (source.kind == "internals" && !source.robot.empty())
      spans = spans_of_driver(drive_spans(events, source.robot), source.name);
    reader.for_each_step(source, [&](uint64_t step) { recount.observe(step); });
    result.rows = reader.row_count(source);
    // Poses are due as the sensors are, at their interval (the logger's summary applies the same rule).
    const bool poses = source.kind == "pose" || source.kind == kBodiesKind || source.kind == kWorldBodiesKind;
    const bool per_step = ((source.kind == "sensors" || source.kind == "motors") && source.step_interval <= 1) ||
                          (poses && source.step_interval >= 1);
    if (per_step || !spans.empty()) {
      // What is absent from the steps held (sorted: two writers during a hot swap interleave), within the
      // bounds the logger knew (a lost step 0 counts), and between the stored steps alone.
      StepGapFinder held(source.step_interval);
      reader.for_each_distinct_step(source, [&](uint64_t step) { held.observe(step); });
      const auto bounds = stream_bounds(events, source.name);
      const auto account = account_stream(
          facts_of(source.kind, recount.stats(), held, spans, per_step, bounds, source.step_interval));
      const auto between = account_stream(
          facts_of(source.kind, recount.stats(), held, spans, per_step, StreamBounds{}, source.step_interval));
      result.missing = account.absent.missing;
      result.outside = account.absent.missing - std::min(account.absent.missing, between.absent.missing);
      result.while_free = account.absent.while_free;
      result.with_dead_driver = account.absent.with_dead_driver;
    } else {
      result.missing = recount.stats().gaps;
    }
    result.restarts = recount.stats().restarts;
    result.gaps = reader.gaps(source.id);
    result.source = std::move(source);
    report.sources.push_back(std::move(result));
  }
  return report;
}

}  // namespace lpz::log
