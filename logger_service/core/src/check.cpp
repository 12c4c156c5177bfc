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
    if (e.kind == kDriverEvent) spans.push_back(DriveSpan{e.step, !e.text.empty(), false});
    if (e.kind == kDriverDiedEvent) spans.push_back(DriveSpan{e.step, false, true});
  }
  return spans;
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
    // A robot's motors come only while it is driven: a jump over steps in which it ran free is no
    // loss, nor one over the last steps of a driver that died (the logger's own account).
    const auto spans = source.kind == "motors" ? drive_spans(events, source.name) : std::vector<DriveSpan>{};
    std::vector<StepGap> gaps;
    reader.for_each_step(source, [&](uint64_t step) {
      const auto seen = recount.observe(step);
      if (seen.verdict == SequenceTracker::Verdict::gap) gaps.push_back(StepGap{seen.previous_step, step});
    });
    result.rows = reader.row_count(source);
    if (source.kind == "motors" && !spans.empty() && source.step_interval <= 1) {
      const auto account = account_motor_frames(recount.stats(), gaps, 0, false, spans);
      result.while_free = account.absent.while_free;
      result.with_dead_driver = account.absent.with_dead_driver;
      result.missing = account.absent.missing;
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
