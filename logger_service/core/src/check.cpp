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

// The frames absent from a per-step stream within the bounds, by cause.
AbsentFrames absent_frames(const std::string& kind, const SourceStats& stats, const std::vector<StepGap>& gaps,
                           const std::vector<DriveSpan>& spans, const StreamBounds& b) {
  if (kind == "motors" && !spans.empty())
    return account_driven_frames(stats, gaps, b.server_steps, b.motors_from_zero, spans).absent;
  const bool from_zero = kind == "motors" ? b.motors_from_zero : b.sensors_from_zero;
  AbsentFrames absent;
  uint64_t between = 0;
  for (const auto& g : gaps) between += g.next_step - g.after_step - 1;
  SourceStats held = stats;  // the stored steps' bounds, the gaps between them
  held.gaps = between;
  absent.missing = expected_frames(held, b.server_steps, from_zero) - held.received;
  return absent;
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
    const bool per_step = (source.kind == "sensors" || source.kind == "motors") && source.step_interval <= 1;
    if (per_step) {
      // What is absent from the steps held (sorted: two writers during a hot swap interleave), within the
      // bounds the logger knew (a lost step 0 counts), and between the stored steps alone.
      StepGapFinder held;
      reader.for_each_distinct_step(source, [&](uint64_t step) { held.observe(step); });
      const SourceStats stats = held.bounded(recount.stats());
      const auto absent = absent_frames(source.kind, stats, held.gaps(), spans, stream_bounds(events, source.name));
      const auto between = absent_frames(source.kind, stats, held.gaps(), spans, StreamBounds{});
      result.missing = absent.missing;
      result.outside = absent.missing - std::min(absent.missing, between.missing);
      result.while_free = absent.while_free;
      result.with_dead_driver = absent.with_dead_driver;
    } else if (source.kind == "internals" && !spans.empty()) {
      // A restart under the same id leaves a gap while the robot ran free.
      StepGapFinder held(source.step_interval);
      reader.for_each_distinct_step(source, [&](uint64_t step) { held.observe(step); });
      const auto account = account_driven_frames(held.bounded(recount.stats()), held.gaps(), 0, false, spans,
                                                 source.step_interval);
      result.missing = account.absent.missing;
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
