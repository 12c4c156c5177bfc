// SPDX-License-Identifier: MIT
#include "lpz/log/export.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lpz/log/reader.hpp"
#include "lpz/log/store.hpp"
#include "test_util.hpp"

namespace lpz::log {
namespace {

std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Splits one CSV line (RFC 4180 quoting).
std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// A small run: robot sc0 with 2 sensors and 2 motors, agent ag0 driving it
// with a 2x2 matrix and a vector as internals, a parameter change at step 50.
class RecordedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = Store::open(db_);
    RunMetadata meta;
    meta.name = "default";
    meta.version = "0.1.0";
    meta.started_at = "2026-12-13T16:21:08Z";
    run_ = store.begin_run(meta);
    const auto sensors = store.add_source(run_, "sensors", "sc0", {"ir0", "ir1"});
    const auto motors = store.add_source(run_, "motors", "sc0", {"left", "right"});
    const auto internals = store.add_source(
        run_, "internals", "ag0", {"C[0,0]", "C[0,1]", "C[1,0]", "C[1,1]", "h[0]"}, {1, "sc0"});
    store.add_parameters(run_, "ag0", 0, {{"epsC", 0.1, 0, 1, "learning rate"}});
    for (uint64_t step = 0; step < kSteps; ++step) {
      const double t = 0.01 * static_cast<double>(step);
      // Values that are hard to round-trip in text.
      store.append(sensors, step, t, {std::sin(t) / 3.0, 1e-300 * static_cast<double>(step)});
      store.append(motors, step, t, {-0.0, std::cos(t) * 1e10});
      store.append(internals, step, t, {1.0 / 7.0, t, -t, 2.5, static_cast<double>(step)});
      if (step == 50) store.add_parameter_change(run_, "ag0", 50, t, "epsC", 0.1, 0.2, "console");
    }
    store.end_run(run_, "2026-12-13T16:22:00Z", "{}");
  }

  static constexpr uint64_t kSteps = 200;
  test::TempDir dir_;
  std::string db_ = dir_.file("run.sqlite");
  int64_t run_ = 0;
};

TEST_F(RecordedRun, CsvValuesEqualTheDatabase) {
  const auto reader = Reader::open(db_);
  const auto files = export_csv(reader, run_, dir_.file("csv"));
  ASSERT_EQ(files.size(), 3u);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  for (const auto& source : reader.sources(run_)) {
    const auto path = dir_.file("csv/" + source.table + ".csv");
    const auto lines = read_lines(path);
    ASSERT_EQ(lines.size(), kSteps + 1) << path;
    // Header: step, sim_time, the channel names exactly.
    const auto header = csv_split(lines[0]);
    ASSERT_EQ(header.size(), source.channels.size() + 2);
    for (std::size_t i = 0; i < source.channels.size(); ++i) {
      EXPECT_EQ(header[i + 2], source.channels[i].name);
    }
    sqlite3_stmt* stmt = nullptr;
    const std::string sql = "SELECT * FROM \"" + source.table + "\" ORDER BY rowid";
    ASSERT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK);
    for (std::size_t row = 1; sqlite3_step(stmt) == SQLITE_ROW; ++row) {
      const auto fields = csv_split(lines.at(row));
      ASSERT_EQ(fields.size(), header.size());
      EXPECT_EQ(std::stoull(fields[0]), static_cast<uint64_t>(sqlite3_column_int64(stmt, 0)));
      for (int column = 1; column < sqlite3_column_count(stmt); ++column) {
        const double in_db = sqlite3_column_double(stmt, column);
        const double in_csv = std::strtod(fields[static_cast<std::size_t>(column)].c_str(), nullptr);
        EXPECT_EQ(in_csv, in_db) << source.table << " row " << row << " column " << column;
        EXPECT_EQ(std::signbit(in_csv), std::signbit(in_db));
      }
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
}

TEST_F(RecordedRun, GuiloggerFileFollowsTheReferenceFormat) {
  const auto reader = Reader::open(db_);
  const auto files = export_guilogger(reader, run_, dir_.file("gl"));
  ASSERT_EQ(files.size(), 1u);  // the agent's file covers its robot
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), "ag0_26-12-13_16-21-08.log");
  const auto lines = read_lines(files[0]);
  ASSERT_GT(lines.size(), kSteps);
  EXPECT_EQ(lines[0], "# Start Sun Dec 13 16:21:08 2026");
  EXPECT_EQ(lines[1], "#N nn_end");
  EXPECT_EQ(lines[2], "# Recording every dataset");
  EXPECT_EQ(lines[3], "# [ag0, lpzdds 0.1.0][ag0]");
  EXPECT_EQ(lines[4], "# epsC=  0.100000  learning rate");
  EXPECT_EQ(lines[5], "# ######");
  EXPECT_EQ(lines[6], "#I D t time (s)");
  EXPECT_EQ(lines[7], "#I [sc0] D x[0] sensor ir0");
  EXPECT_EQ(lines.back(), "#Q");

  std::size_t c_line = 0;
  while (c_line < lines.size() && lines[c_line].rfind("#C ", 0) != 0) ++c_line;
  ASSERT_LT(c_line, lines.size());
  EXPECT_EQ(lines[c_line - 1], "#######");
  EXPECT_EQ(lines[c_line], "#C t x[0] x[1] y[0] y[1] C[0,0] C[0,1] C[1,0] C[1,1] h[0]");
  EXPECT_NE(std::find(lines.begin(), lines.end(), "#I [ag0] D C_ matrix C"), lines.end());

  // Data: 200 lines of 10 numbers with 6 decimals; the change sits just
  // before the line of step 50.
  std::size_t data_lines = 0;
  for (std::size_t i = c_line + 1; i + 1 < lines.size(); ++i) {
    if (lines[i] == "# epsC=0.2") {
      EXPECT_EQ(data_lines, 50u);
      continue;
    }
    std::istringstream fields(lines[i]);
    std::vector<std::string> numbers;
    for (std::string f; fields >> f;) numbers.push_back(f);
    ASSERT_EQ(numbers.size(), 10u) << lines[i];
    for (const auto& n : numbers) {
      ASSERT_NE(n.find('.'), std::string::npos) << n;
      EXPECT_EQ(n.size() - n.find('.') - 1, 6u) << n;
    }
    if (data_lines == 100) {
      EXPECT_EQ(numbers[0], "1.000000");    // t
      EXPECT_EQ(numbers[5], "0.142857");    // C[0,0] = 1/7
      EXPECT_EQ(numbers[9], "100.000000");  // h[0] = step
    }
    ++data_lines;
  }
  EXPECT_EQ(data_lines, kSteps);
  EXPECT_NE(std::find(lines.begin(), lines.end(), "# epsC=0.2"), lines.end());
}

TEST_F(RecordedRun, GnuplotPlotsTheGuiloggerFile) {
  if (!std::filesystem::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot not installed";
  const auto reader = Reader::open(db_);
  const auto files = export_guilogger(reader, run_, dir_.file("gl"));
  ASSERT_EQ(files.size(), 1u);
  const auto png = dir_.file("plot.png");
  const std::string command = "/usr/bin/gnuplot -e \"set terminal png; set output '" + png +
                              "'; plot '" + files[0] + "' using 1:2 with lines, '' using 1:7\" 2>" +
                              dir_.file("gnuplot.err");
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  ASSERT_TRUE(std::filesystem::exists(png));
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::string errors;
  for (const auto& line : read_lines(dir_.file("gnuplot.err"))) errors += line + "\n";
  EXPECT_EQ(errors.find("warning"), std::string::npos) << errors;
}

TEST_F(RecordedRun, CheckPassesForALosslessRun) {
  const auto reader = Reader::open(db_);
  const auto report = check(reader, run_);
  EXPECT_EQ(report.integrity, "ok");
  ASSERT_EQ(report.sources.size(), 3u);
  for (const auto& s : report.sources) {
    EXPECT_EQ(s.rows, static_cast<int64_t>(kSteps));
    EXPECT_TRUE(s.ok()) << s.source.label();
  }
  EXPECT_TRUE(report.ok());
}

TEST(Check, ReportsGaps) {
  test::TempDir dir;
  const auto path = dir.file("gappy.sqlite");
  int64_t run = 0;
  {
    auto store = Store::open(path);
    run = store.begin_run({});
    const auto s = store.add_source(run, "sensors", "r", {"x[0]"});
    for (uint64_t step : {0, 1, 2, 5, 6, 9}) store.append(s, step, 0, {1.0});
  }
  const auto report = check(Reader::open(path), run);
  ASSERT_EQ(report.sources.size(), 1u);
  EXPECT_EQ(report.sources[0].missing, 4u);
  EXPECT_EQ(report.sources[0].source.recorded.gaps, 4u);
  EXPECT_EQ(report.sources[0].gaps.size(), 2u);
  EXPECT_FALSE(report.ok());
}

// A killed agent, its robot free from step 3, an heir from step 7: the motors
// skip 3..6, which is no loss; a frame lost while driven (step 8) is one.
TEST(Check, MotorsSkippedWhileTheRobotRanFreeAreNoLoss) {
  test::TempDir dir;
  const auto path = dir.file("free.sqlite");
  int64_t run = 0;
  for (const bool lose_one : {false, true}) {
    {
      auto store = Store::open(path);
      run = store.begin_run({});
      const auto m = store.add_source(run, "motors", "r", {"y[0]"});
      const auto other = store.add_source(run, "motors", "r2", {"y[0]"});
      store.add_event(run, "r", 0, 0, kDriverEvent, "");
      store.add_event(run, "r", 0, 0, kDriverEvent, "victim");
      store.add_event(run, "r", 3, 0.03, kDriverEvent, "");
      store.add_event(run, "r", 7, 0.07, kDriverEvent, "heir");
      for (uint64_t step : {0, 1, 2, 7, 8, 9})
        if (!(lose_one && step == 8)) store.append(m, step, 0, {1.0});
      for (uint64_t step : {0, 1, 2, 7, 8, 9}) store.append(other, step, 0, {1.0});  // no driver events: a loss
    }
    const auto report = check(Reader::open(path), run);
    ASSERT_EQ(report.sources.size(), 2u);
    const auto& r = report.sources[0];
    EXPECT_EQ(r.while_free, 4u);
    EXPECT_EQ(r.missing, lose_one ? 1u : 0u);
    EXPECT_EQ(r.ok(), !lose_one);
    EXPECT_EQ(report.sources[1].missing, 4u) << "another robot's events do not count";
    EXPECT_FALSE(report.sources[1].ok());
  }
}

// One stream checked: robot "r"'s events (the logger's driver events), then the
// frames of `kind` from `name` (internals: of an agent on "r") in this order,
// without the step `lose` (none if negative).
struct RobotEvent {
  uint64_t step;
  const char* kind;
  std::string text;
};
CheckReport check_stream(const std::string& path, const std::string& kind, const std::string& name,
                         const std::vector<RobotEvent>& events, const std::vector<uint64_t>& steps, int64_t lose) {
  int64_t run = 0;
  {
    auto store = Store::open(path);
    run = store.begin_run({});
    SourceOptions options;
    if (kind == "internals") options.robot = "r";
    const auto source = store.add_source(run, kind, name, {"v[0]"}, options);
    for (const auto& e : events) store.add_event(run, "r", e.step, 0.01 * static_cast<double>(e.step), e.kind, e.text);
    for (uint64_t step : steps)
      if (static_cast<int64_t>(step) != lose) store.append(source, step, 0, {1.0});
  }
  return check(Reader::open(path), run);
}

// The victim answered step 2, the server took it, the logger never had it: the
// agent was killed and declared lost at step 3 (kDriverDiedEvent). That frame
// died with the agent; a clean detach at the same step would make it a loss.
TEST(Check, TheLastFrameOfAKilledAgentIsNamedNotALoss) {
  test::TempDir dir;
  const auto path = dir.file("died.sqlite");
  for (const bool died : {true, false}) {
    const RobotEvent freed = died ? RobotEvent{3, kDriverDiedEvent, "victim"} : RobotEvent{3, kDriverEvent, ""};
    const auto report = check_stream(path, "motors", "r", {{0, kDriverEvent, "victim"}, freed, {7, kDriverEvent, "heir"}},
                                     {0, 1, 7, 8, 9}, -1);
    ASSERT_EQ(report.sources.size(), 1u);
    const auto& r = report.sources[0];
    EXPECT_EQ(r.while_free, 4u);
    EXPECT_EQ(r.with_dead_driver, died ? 1u : 0u);
    EXPECT_EQ(r.missing, died ? 0u : 1u);
    EXPECT_EQ(r.ok(), died);
  }
}

// A logger ready before its lockstep server started records that the robot's
// streams are due from step 0; the server's run_end bounds them at the end. So
// check sees a lost step 0 and lost last frames, not only gaps between stored steps.
TEST(Check, ALostFirstOrLastFrameIsALossWhenTheStreamWasDueFromStepZero) {
  test::TempDir dir;
  const auto path = dir.file("bounds.sqlite");
  struct Case {
    bool from_zero_event;
    uint64_t first, last;
    uint64_t missing;
  };
  for (const Case c : {Case{true, 1, 9, 1}, Case{true, 0, 7, 2}, Case{true, 0, 9, 0}, Case{false, 1, 7, 0}}) {
    int64_t run = 0;
    {
      auto store = Store::open(path);
      run = store.begin_run({});
      const auto s = store.add_source(run, "sensors", "r", {"x[0]"});
      const auto m = store.add_source(run, "motors", "r", {"y[0]"});
      if (c.from_zero_event) store.add_event(run, "r", 0, 0, kFromStepZeroEvent, from_step_zero_text("sim0", true, true));
      store.add_event(run, "r", 0, 0, kDriverEvent, "agent");
      for (uint64_t step = c.first; step <= c.last; ++step) {
        store.append(s, step, 0, {1.0});
        store.append(m, step, 0, {1.0});
      }
      store.add_event(run, "other_sim", 20, 0.2, kRunEndEvent, "20 steps");  // another server's end: no bound
      store.add_event(run, "sim0", 10, 0.1, kRunEndEvent, "10 steps");
    }
    const auto report = check(Reader::open(path), run);
    ASSERT_EQ(report.sources.size(), 2u);
    for (const auto& r : report.sources) {
      EXPECT_EQ(r.missing, c.missing) << r.source.kind << " " << c.first << ".." << c.last;
      EXPECT_EQ(r.outside, c.missing);
      EXPECT_EQ(r.ok(), c.missing == 0);
    }
  }
}

// A hot swap: both agents answer steps 4..6, the old one's 5 after the new
// one's 6 and 7 in the table. Nothing is missing; losing step 8 is.
TEST(Check, AHotSwapsInterleavedAnswersAreNoLoss) {
  test::TempDir dir;
  const auto path = dir.file("swap.sqlite");
  for (const bool lose_one : {false, true}) {
    const auto report = check_stream(path, "motors", "r", {{0, kDriverEvent, "first"}, {4, kDriverEvent, "second"}},
                                     {0, 1, 2, 3, 4, 4, 6, 7, 5, 6, 8, 9}, lose_one ? 8 : -1);
    ASSERT_EQ(report.sources.size(), 1u);
    EXPECT_EQ(report.sources[0].missing, lose_one ? 1u : 0u);
    EXPECT_EQ(report.sources[0].ok(), !lose_one);
    EXPECT_GT(report.sources[0].restarts, 0u);
    EXPECT_GT(report.sources[0].source.recorded.gaps, 0u) << "in arrival order 5 -> 7 looked like a gap";
  }
}

// An agent killed and started again under the same id: its internals skip the
// steps in which its robot ran free, which is no loss; one lost while it drove is.
TEST(Check, InternalsOfAnAgentRestartedUnderItsIdSkipNothingWhileFree) {
  test::TempDir dir;
  const auto path = dir.file("restart.sqlite");
  for (const bool lose_one : {false, true}) {
    const auto report = check_stream(path, "internals", "sox0",
                                     {{0, kDriverEvent, "sox0"}, {4, kDriverDiedEvent, "sox0"}, {9, kDriverEvent, "sox0"}},
                                     {0, 1, 2, 3, 9, 10, 11, 12}, lose_one ? 11 : -1);
    ASSERT_EQ(report.sources.size(), 1u);
    EXPECT_EQ(report.sources[0].while_free, 5u);
    EXPECT_EQ(report.sources[0].missing, lose_one ? 1u : 0u);
    EXPECT_EQ(report.sources[0].ok(), !lose_one);
  }
}

// A run across a server restart, the logger there late for the first start (steps 50..99 of 100)
// and from step 0 of the second (0..29 of 30). A scan of the stream's distinct steps would count
// the steps 30..49 between them as lost; per incarnation none is, but a frame lost in the second
// start is (its last one, 29, and 10).
TEST(Check, CountsARunAcrossAServerRestartPerIncarnation) {
  test::TempDir dir;
  const auto path = dir.file("restart.sqlite");
  const uint64_t first = 11, second = 22;
  for (const bool lose_one : {false, true}) {
    int64_t run = 0;
    {
      auto store = Store::open(path);
      run = store.begin_run({});
      const auto s = store.add_source(run, "sensors", "r", {"x[0]"});
      const auto m = store.add_source(run, "motors", "r", {"y[0]"});
      store.add_event(run, "r", 0, 0, kDriverEvent, "agent", first);
      for (uint64_t step = 50; step < 100; ++step) {
        store.append(s, step, 0, {1.0}, first);
        store.append(m, step, 0, {1.0}, first);
      }
      store.add_event(run, "sim1", 100, 1.0, kRunEndEvent, "100 steps", first);
      store.add_event(run, "r", 0, 0, kDriverEvent, "", second);
      store.add_event(run, "r", 0, 0, kDriverEvent, "agent", second);
      store.add_event(run, "r", 0, 0, kFromStepZeroEvent, from_step_zero_text("sim1", true, true), second);
      for (uint64_t step = 0; step < 29; ++step) {  // the last one (29) lost: due up to run_end
        if (lose_one && step == 10) continue;
        store.append(s, step, 0, {1.0}, second);
        store.append(m, step, 0, {1.0}, second);
      }
      store.add_event(run, "sim1", 30, 0.3, kRunEndEvent, "30 steps", second);
    }
    const auto report = check(Reader::open(path), run);
    ASSERT_EQ(report.sources.size(), 2u);
    for (const auto& r : report.sources) {
      EXPECT_EQ(r.restarts, 1u);
      EXPECT_EQ(r.missing, lose_one ? 2u : 1u) << r.source.kind << ": the second start's step 29 (and 10)";
      EXPECT_EQ(r.outside, 1u);
    }
  }
}

// A server gave the logger up (kNotHeldEvent at 4) and waited for it again (kHeldAgainEvent at 8): the
// sensor frames absent in between are not kept for the logger, named, no loss; one absent outside is.
TEST(Check, FramesTheServerDidNotKeepForTheLoggerAreNamedNotALoss) {
  test::TempDir dir;
  const auto path = dir.file("not_held.sqlite");
  for (const bool lose_one : {false, true}) {
    const auto report = check_stream(path, "sensors", "r", {{4, kNotHeldEvent, "given up"}, {8, kHeldAgainEvent, ""}},
                                     {0, 1, 2, 3, 6, 8, 9, 10, 11}, lose_one ? 10 : -1);
    ASSERT_EQ(report.sources.size(), 1u);
    const auto& r = report.sources[0];
    EXPECT_EQ(r.not_held, 3u) << "4, 5 and 7";
    EXPECT_EQ(r.missing, lose_one ? 1u : 0u);
    EXPECT_EQ(r.ok(), !lose_one);
  }
}

TEST(Check, FromStepZeroTextRoundTrips) {
  const auto f = parse_from_step_zero(from_step_zero_text("sim:0", true, false));
  EXPECT_EQ(f.server, "sim:0");
  EXPECT_TRUE(f.sensors);
  EXPECT_FALSE(f.motors);
  EXPECT_TRUE(parse_from_step_zero(from_step_zero_text("s", true, true)).motors);
  EXPECT_TRUE(parse_from_step_zero("nonsense").server.empty());
}

TEST(Guilogger, RobotWithoutAgentGetsItsOwnFile) {
  test::TempDir dir;
  const auto path = dir.file("robots.sqlite");
  int64_t run = 0;
  {
    auto store = Store::open(path);
    RunMetadata meta;
    meta.started_at = "2027-01-02T03:04:05Z";
    run = store.begin_run(meta);
    const auto s = store.add_source(run, "sensors", "r1", {"a"});
    const auto m = store.add_source(run, "motors", "r1", {"b"});
    store.add_source(run, "sensors", "r2", {"a"});
    for (uint64_t step = 0; step < 3; ++step) {
      store.append(s, step, 0.5 * static_cast<double>(step), {1.0});
      if (step > 0) store.append(m, step, 0.5 * static_cast<double>(step), {-2.0});
    }
  }
  const auto files = export_guilogger(Reader::open(path), run, dir.file("out"));
  ASSERT_EQ(files.size(), 2u);
  const auto lines = read_lines(dir.file("out/r1_27-01-02_03-04-05.log"));
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[lines.size() - 5], "#C t x[0] y[0]");
  EXPECT_EQ(lines[lines.size() - 4], "0.000000 1.000000 nan");  // no motor frame yet
  EXPECT_EQ(lines[lines.size() - 3], "0.500000 1.000000 -2.000000");
  EXPECT_EQ(lines[lines.size() - 1], "#Q");
}

TEST(Guilogger, EveryKthInternalsAndVeryWideMatrices) {
  test::TempDir dir;
  const auto path = dir.file("wide.sqlite");
  int64_t run = 0;
  const std::size_t n = 2100;  // more than one table holds
  {
    auto store = Store::open(path);
    RunMetadata meta;
    meta.started_at = "2027-01-02T03:04:05Z";
    run = store.begin_run(meta);
    const auto s = store.add_source(run, "sensors", "r1", {"a", "b"});
    std::vector<std::string> names;
    for (std::size_t i = 0; i < n; ++i) names.push_back("W[" + std::to_string(i / 100) + "," + std::to_string(i % 100) + "]");
    const auto in = store.add_source(run, "internals", "ag", names, {5, "r1"});
    std::vector<double> wide(n);
    for (std::size_t i = 0; i < n; ++i) wide[i] = static_cast<double>(i);
    for (uint64_t step = 0; step < 20; ++step) {
      store.append(s, step, 0.1 * static_cast<double>(step), {static_cast<double>(step), 0.0});
      if (step % 5 == 0) store.append(in, step, 0.1 * static_cast<double>(step), wide);
    }
  }
  const auto files = export_guilogger(Reader::open(path), run, dir.file("out"));
  ASSERT_EQ(files.size(), 1u);
  const auto lines = read_lines(files[0]);
  EXPECT_EQ(lines[2], "# Recording every 5th dataset");
  std::size_t c_line = 0;
  while (lines[c_line].rfind("#C ", 0) != 0) ++c_line;
  std::istringstream header(lines[c_line]);
  std::vector<std::string> columns;
  for (std::string c; header >> c;) columns.push_back(c);
  ASSERT_EQ(columns.size(), 2 + 2 + n);  // "#C", t, x[0], x[1], W...
  EXPECT_EQ(columns.back(), "W[20,99]");
  ASSERT_EQ(lines.size(), c_line + 1 + 4 + 1);  // 4 internals frames, then #Q
  std::istringstream last(lines[c_line + 4]);
  std::vector<std::string> values;
  for (std::string v; last >> v;) values.push_back(v);
  ASSERT_EQ(values.size(), 1 + 2 + n);
  EXPECT_EQ(values[0], "1.500000");  // t at step 15
  EXPECT_EQ(values[1], "15.000000");  // x[0] of the same step
  EXPECT_EQ(values.back(), "2099.000000");
}

TEST(Formatting, Numbers) {
  EXPECT_EQ(format_fixed6(0.2), "0.200000");
  EXPECT_EQ(format_fixed6(-1.0 / 3.0), "-0.333333");
  EXPECT_EQ(format_fixed6(std::nan("")), "nan");
  EXPECT_EQ(format_exact(0.1), "0.1");
  EXPECT_EQ(format_exact(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(format_exact(std::nan("")), "");
  EXPECT_EQ(csv_field("A[0,1]"), "\"A[0,1]\"");
  EXPECT_EQ(csv_field("x[0]"), "x[0]");
  EXPECT_EQ(guilogger_file_name("ag0", "2026-12-13T16:21:08Z"), "ag0_26-12-13_16-21-08.log");
}

TEST(ReaderOpen, ClearErrors) {
  test::TempDir dir;
  const auto garbage = dir.file("garbage.sqlite");
  {
    std::ofstream out(garbage, std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(i * 31));
  }
  const auto message_of = [](const std::string& path) {
    try {
      Reader::open(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message_of(garbage).find(garbage + ": not a SQLite database or corrupt"),
            std::string::npos)
      << message_of(garbage);
  EXPECT_NE(message_of(dir.file("missing.sqlite")).find("cannot open"), std::string::npos);

  const auto other = dir.file("other.sqlite");
  sqlite3* db = nullptr;
  sqlite3_open(other.c_str(), &db);
  sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  EXPECT_NE(message_of(other).find("not a logger database"), std::string::npos);

  { Store::open(dir.file("empty.sqlite")).begin_run({}); }
  try {
    Reader::open(dir.file("empty.sqlite")).run(7);
    ADD_FAILURE() << "no error for an unknown run";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no run 7 (runs: 1)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lpz::log
