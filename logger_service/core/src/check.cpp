// `lpz_log check`: recount every source from its stored steps and compare
// with the logger's own counters, so a loss shows up even if the logger
// died before it could report.
#include "lpz/log/export.hpp"
#include "sequence.hpp"

namespace lpz::log {

bool CheckReport::ok() const {
  if (integrity != "ok") return false;
  for (const auto& s : sources) {
    if (!s.ok()) return false;
  }
  return true;
}

CheckReport check(const Reader& reader, int64_t run) {
  reader.run(run);  // a clear error for an unknown run
  CheckReport report;
  report.integrity = reader.integrity_check();
  for (auto& source : reader.sources(run)) {
    SourceCheck result;
    SequenceTracker recount(source.step_interval);
    reader.for_each_step(source, [&recount](uint64_t step) { recount.observe(step); });
    result.rows = reader.row_count(source);
    result.missing = recount.stats().gaps;
    result.restarts = recount.stats().restarts;
    result.gaps = reader.gaps(source.id);
    result.source = std::move(source);
    report.sources.push_back(std::move(result));
  }
  return report;
}

}  // namespace lpz::log
