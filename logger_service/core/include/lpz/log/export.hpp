// SPDX-License-Identifier: MIT
// Exports of a recorded run to the formats users' tools read:
// CSV (one file per source) and the reference's guilogger/gnuplot text
// format (../shared/docs/formats.md), one file per agent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lpz/log/reader.hpp"

namespace lpz::log {

// Writes <out_dir>/<table>.csv for every source of `run`: header
// "step,sim_time,<channel names>" (RFC 4180 quoting, so "A[0,1]" is quoted),
// values in the shortest form that reads back to the same double, NULL as an
// empty field. Creates out_dir. Returns the files written.
std::vector<std::string> export_csv(const Reader& reader, int64_t run, const std::string& out_dir);

// Writes one reference-format file per agent (internals source): columns
// t, x[..] (its robot's sensors), y[..] (motors), then the internals, one
// line per internals frame; sensors and motors are the latest frame at or
// before that step ("nan" before the first). Robots no agent claims get a
// file with t, x, y. Parameter changes of the agent or its robot appear as
// "# name=value" at their step. File name <name>_YY-MM-DD_HH-MM-SS.log from
// the run's start time. Returns the files written.
std::vector<std::string> export_guilogger(const Reader& reader, int64_t run,
                                          const std::string& out_dir);

// Building blocks, exposed for tests.
// "2026-12-13T16:21:08Z" -> "sc0_26-12-13_16-21-08.log" (current UTC time if
// started_at does not parse).
std::string guilogger_file_name(const std::string& name, const std::string& started_at);
// 6 decimals, '.' separator whatever the locale, "nan"/"inf"/"-inf".
std::string format_fixed6(double value);
// Shortest text that parses back to exactly `value`; "" for NaN.
std::string format_exact(double value);
// RFC 4180: quoted (with doubled quotes) if it holds , " or a line break.
std::string csv_field(const std::string& text);

// What `lpz_log check` reports: stored rows against the counters and the
// step sequence.
struct SourceCheck {
  SourceInfo source;
  int64_t rows = 0;          // rows in the table
  uint64_t missing = 0;      // missing frames found by scanning the steps (not the two below)
  uint64_t outside = 0;      // of `missing`: before the first or after the last stored step (a lost step 0)
  uint64_t while_free = 0;   // motors: steps skipped while the robot ran free (kDriverEvent): no loss
  uint64_t with_dead_driver = 0;  // motors: a killed driver's last steps (kDriverDiedEvent): not the recording's loss
  uint64_t not_held = 0;     // lost where the server did not keep them for the logger (kNotHeldEvent): named, not missing
  uint64_t restarts = 0;     // step went backwards
  std::vector<GapRow> gaps;  // gaps the logger recorded
  // The stored steps decide: the logger's own gap counter follows the arrival order, in which a hot
  // swap's two agents interleave (a "gap" the other agent fills), so it is shown, not required.
  bool ok() const {
    return missing == 0 && source.recorded.malformed == 0 && static_cast<uint64_t>(rows) == source.recorded.received;
  }
};
struct CheckReport {
  std::string integrity;  // "ok" or SQLite's problems
  std::vector<SourceCheck> sources;
  bool ok() const;
};
CheckReport check(const Reader& reader, int64_t run);

}  // namespace lpz::log
