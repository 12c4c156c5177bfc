// `lpz_log check`: recount every source from its stored steps and compare
// with the logger's own counters, so a loss shows up even if the logger
// died before it could report.
#include <algorithm>
#include <optional>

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
  for (const auto& e : events)
    if (e.kind == kDriverEvent && e.source == robot) spans.push_back(DriveSpan{e.step, !e.text.empty()});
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
    // A robot's motors come only while it is driven: a jump over steps in which it ran free is no loss.
    const auto spans = source.kind == "motors" ? drive_spans(events, source.name) : std::vector<DriveSpan>{};
    std::optional<uint64_t> previous;
    reader.for_each_step(source, [&](uint64_t step) {
      recount.observe(step);
      if (previous && step > *previous + 1) result.while_free += undriven_steps(spans, *previous + 1, step);
      previous = step;
    });
    result.rows = reader.row_count(source);
    result.missing = recount.stats().gaps - std::min(recount.stats().gaps, result.while_free);
    result.restarts = recount.stats().restarts;
    result.gaps = reader.gaps(source.id);
    result.source = std::move(source);
    report.sources.push_back(std::move(result));
  }
  return report;
}

}  // namespace lpz::log
