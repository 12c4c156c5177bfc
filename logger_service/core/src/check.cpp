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
// Whether an event belongs to a stream's incarnation: its own, or one that names none (a node that
// does not tell, an older recording).
bool of_incarnation(const EventRow& e, uint64_t incarnation) {
  return e.incarnation == 0 || e.incarnation == incarnation;
}

// The spans in which `robot` was driven in an incarnation, from the logger's driver events.
std::vector<DriveSpan> drive_spans(const std::vector<EventRow>& events, const std::string& robot,
                                   uint64_t incarnation) {
  std::vector<DriveSpan> spans;
  for (const auto& e : events) {
    if (e.source != robot || !of_incarnation(e, incarnation)) continue;
    if (e.kind == kDriverEvent) spans.push_back(DriveSpan{e.step, !e.text.empty(), false, e.text});
    if (e.kind == kDriverDiedEvent) spans.push_back(DriveSpan{e.step, false, true, ""});
  }
  return spans;
}

// Where the server of `robot` did not keep its frames for the logger in an incarnation (its not_held and
// held_again events).
std::vector<StepRange> not_held(const std::vector<EventRow>& events, const std::string& robot, uint64_t incarnation) {
  std::vector<HoldMark> marks;
  for (const auto& e : events)
    if ((e.kind == kNotHeldEvent || e.kind == kHeldAgainEvent) && e.source == robot && of_incarnation(e, incarnation))
      marks.push_back(HoldMark{e.step, e.kind == kHeldAgainEvent});
  return not_held_ranges(marks);
}

// How far a robot's per-step streams were due, as far as the logger knew: from
// step 0 (kFromStepZeroEvent) and up to its server's run_end (both recorded).
struct StreamBounds {
  bool sensors_from_zero = false, motors_from_zero = false;
  uint64_t server_steps = 0;  // 0: unknown
};
StreamBounds stream_bounds(const std::vector<EventRow>& events, const std::string& robot, uint64_t incarnation) {
  StreamBounds b;
  std::string server;
  for (const auto& e : events)
    if (e.kind == kFromStepZeroEvent && e.source == robot && of_incarnation(e, incarnation)) {
      const auto f = parse_from_step_zero(e.text);
      server = f.server;
      b.sensors_from_zero = f.sensors;
      b.motors_from_zero = f.motors;
    }
  if (!server.empty())
    for (const auto& e : events)
      if (e.kind == kRunEndEvent && e.source == server && of_incarnation(e, incarnation)) b.server_steps = e.step;
  return b;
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
    // Per incarnation of the stream's server (a restarted server's steps begin again).
    const auto spans_of = [&](uint64_t incarnation) {
      std::vector<DriveSpan> spans;
      if (source.kind == "motors") spans = drive_spans(events, source.name, incarnation);
      if (source.kind == "internals" && !source.robot.empty())
        spans = spans_of_driver(drive_spans(events, source.robot, incarnation), source.name);
      return spans;
    };
    bool driven_stream = false;
    const auto held = reader.steps_by_incarnation(source);
    for (const auto& h : held) driven_stream = driven_stream || !spans_of(h.incarnation).empty();
    reader.for_each_step(source, [&](uint64_t step) { recount.observe(step); });
    result.rows = reader.row_count(source);
    // Poses are due as the sensors are, at their interval (the logger's summary applies the same rule).
    const bool poses = source.kind == "pose" || source.kind == kBodiesKind || source.kind == kWorldBodiesKind;
    const bool per_step = ((source.kind == "sensors" || source.kind == "motors") && source.step_interval <= 1) ||
                          (poses && source.step_interval >= 1);
    if (per_step || driven_stream) {
      // What is absent from the steps held (sorted: two writers during a hot swap interleave), within the
      // bounds the logger knew (a lost step 0 counts), and between the stored steps alone.
      const auto bounds_of = [&](bool with_bounds) {
        return [&, with_bounds](uint64_t incarnation) {
          IncarnationBounds b;
          b.spans = spans_of(incarnation);
          b.not_held = not_held(events, source.kind == "internals" ? source.robot : source.name, incarnation);
          if (!with_bounds) return b;
          const bool internals = source.kind == "internals";
          const auto known = stream_bounds(events, internals ? source.robot : source.name, incarnation);
          b.server_steps = known.server_steps;
          b.from_step_zero = source.kind == "motors" || internals ? known.motors_from_zero : known.sensors_from_zero;
          return b;
        };
      };
      const auto account = account_incarnations(source.kind, per_step, source.step_interval, held, bounds_of(true));
      const auto between = account_incarnations(source.kind, per_step, source.step_interval, held, bounds_of(false));
      result.missing = account.absent.missing;
      result.outside = account.absent.missing - std::min(account.absent.missing, between.absent.missing);
      result.while_free = account.absent.while_free;
      result.with_dead_driver = account.absent.with_dead_driver;
      result.not_held = account.absent.not_held;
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
