// SPDX-License-Identifier: MIT
#include "lpz/log/store.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <fstream>
#include <set>
#include <thread>

#include "sequence.hpp"
#include "test_util.hpp"

namespace lpz::log {
namespace {

using test::query_int;
using test::query_text;

RunMetadata example_metadata() {
  RunMetadata meta;
  meta.name = "default";
  meta.config_yaml = "# experiment.yaml\nseed: 42\n";
  meta.config_path = "configs/default.yaml";
  meta.seed = "42";
  meta.vendor = "fastdds";
  meta.version = "0.1.0";
  meta.git_revision = "abc123";
  meta.host = "testhost";
  meta.started_at = "2026-12-13T16:21:08Z";
  return meta;
}

TEST(Store, CreatesSchemaInWalMode) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  { Store::open(path); }
  for (const char* table :
       {"runs", "sources", "channels", "gaps", "events", "parameter_changes", "parameters"}) {
    EXPECT_EQ(query_int(path, std::string("SELECT count(*) FROM sqlite_master WHERE name='") +
                                  table + "'"),
              1)
        << table;
  }
  EXPECT_EQ(query_text(path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(query_int(path, "PRAGMA user_version"), kSchemaVersion);
}

TEST(Store, RecordsRunMetadata) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  int64_t run = 0;
  {
    auto store = Store::open(path);
    run = store.begin_run(example_metadata());
    store.end_run(run, "2026-12-13T16:30:00Z", R"({"ok":true})");
  }
  const auto where = " FROM runs WHERE id=" + std::to_string(run);
  EXPECT_EQ(query_text(path, "SELECT name" + where), "default");
  EXPECT_EQ(query_text(path, "SELECT config_yaml" + where), "# experiment.yaml\nseed: 42\n");
  EXPECT_EQ(query_text(path, "SELECT config_path" + where), "configs/default.yaml");
  EXPECT_EQ(query_text(path, "SELECT seed" + where), "42");
  EXPECT_EQ(query_text(path, "SELECT vendor" + where), "fastdds");
  EXPECT_EQ(query_text(path, "SELECT version" + where), "0.1.0");
  EXPECT_EQ(query_text(path, "SELECT git_revision" + where), "abc123");
  EXPECT_EQ(query_text(path, "SELECT host" + where), "testhost");
  EXPECT_EQ(query_text(path, "SELECT started_at" + where), "2026-12-13T16:21:08Z");
  EXPECT_EQ(query_text(path, "SELECT ended_at" + where), "2026-12-13T16:30:00Z");
  EXPECT_EQ(query_text(path, "SELECT summary_json" + where), R"({"ok":true})");
}

TEST(Store, OneWideTablePerSourceNamedLikeTheChannels) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    const auto source = store.add_source(run, "sensors", "sc0", {"x[0]", "x[1]", "A[0,1]"});
    for (uint64_t step = 0; step < 100; ++step) {
      const double values[] = {step * 0.5, -1.0 * step, 1e-9 * step};
      store.append(source, step, step * 0.01, values, 3);
    }
    store.flush();
    EXPECT_EQ(store.stats(source).received, 100u);
    EXPECT_TRUE(store.stats(source).lossless());
  }
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "sensors_sc0")"), 100);
  EXPECT_EQ(query_text(path, R"(SELECT group_concat(name, ' ') FROM pragma_table_info('sensors_sc0'))"),
            "step sim_time x[0] x[1] A[0,1]");
  EXPECT_EQ(query_text(path, R"(SELECT "x[0]" FROM "sensors_sc0" WHERE step = 7)"), "3.5");
  EXPECT_EQ(query_text(path, R"(SELECT "x[1]" FROM "sensors_sc0" WHERE step = 7)"), "-7.0");
  EXPECT_EQ(query_text(path, "SELECT table_name FROM sources"), "sensors_sc0");
  EXPECT_EQ(query_int(path, "SELECT received FROM sources"), 100);
  EXPECT_EQ(query_int(path, "SELECT count(*) FROM channels"), 3);
}

TEST(Store, RecordsGapsDuplicatesAndMalformedFrames) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    const auto source = store.add_source(run, "internals", "ag0", {"C[0,0]", "C[0,1]"}, {2, "sc0"});
    const std::vector<double> values = {1, 2};
    for (uint64_t step : {0, 2, 4, 10, 10, 12}) store.append(source, step, step * 0.01, values);
    store.append(source, 14, 0.14, values.data(), 1);  // one value short
    store.flush();
    const auto stats = store.stats(source);
    EXPECT_EQ(stats.received, 6u);
    EXPECT_EQ(stats.gaps, 2u);  // 6 and 8
    EXPECT_EQ(stats.duplicates, 1u);
    EXPECT_EQ(stats.malformed, 1u);
    EXPECT_EQ(stats.expected(), 8u);
  }
  EXPECT_EQ(query_text(path, "SELECT after_step || '-' || next_step || ':' || missing FROM gaps"),
            "4-10:2");
  EXPECT_EQ(query_int(path, "SELECT gaps FROM sources"), 2);
  EXPECT_EQ(query_int(path, "SELECT duplicates FROM sources"), 1);
  EXPECT_EQ(query_int(path, "SELECT malformed FROM sources"), 1);
  EXPECT_EQ(query_text(path, "SELECT robot FROM sources"), "sc0");
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "internals_ag0" WHERE "C[0,1]" IS NULL)"), 1);
}

// A run of 100 steps (0..99) as its server announced it at its stop.
SourceStats received_steps(uint64_t first, uint64_t last, uint64_t gaps = 0, uint64_t interval = 1) {
  SourceStats s;
  s.first_step = first;
  s.last_step = last;
  s.received = (last - first) / interval + 1 - gaps;
  s.gaps = gaps;
  return s;
}

TEST(ExpectedFrames, ALateJoinerIsNotBlamedForWhatCameBefore) {
  EXPECT_EQ(expected_frames(received_steps(40, 99), 100, false), 60u);
}

TEST(ExpectedFrames, FromStepZeroALostFirstFrameIsMissing) {
  EXPECT_EQ(expected_frames(received_steps(1, 99), 100, true), 100u) << "step 0 lost";
  EXPECT_EQ(expected_frames(received_steps(0, 99), 100, true), 100u);
}

TEST(ExpectedFrames, FramesAfterTheLastAreMissingIfTheServerWentFurther) {
  EXPECT_EQ(expected_frames(received_steps(0, 89, 3), 100, false), 100u) << "3 gaps and 10 at the end";
  EXPECT_EQ(expected_frames(received_steps(0, 89), 0, false), 90u) << "server's end unknown";
}

TEST(ExpectedFrames, NothingReceived) {
  EXPECT_EQ(expected_frames(SourceStats{}, 100, true), 100u) << "ours from step 0: all missing";
  EXPECT_EQ(expected_frames(SourceStats{}, 100, false), 0u) << "never ours (e.g. a robot nobody drives: no motors)";
  // Poses every 4th step of 100 (steps 0, 4, ..., 96: 25 frames).
  EXPECT_EQ(expected_frames(received_steps(0, 96, 0, 4), 100, true, 4), 25u);
  EXPECT_EQ(expected_frames(received_steps(8, 88, 0, 4), 100, true, 4), 25u) << "0, 4 and 92, 96 lost";
  EXPECT_EQ(expected_frames(received_steps(8, 88, 0, 4), 100, false, 4), 23u) << "not ours from step 0";
  EXPECT_EQ(expected_frames(SourceStats{}, 100, true, 4), 25u);
  EXPECT_EQ(expected_frames(received_steps(0, 96, 0, 4), 97, false, 4), 25u) << "the server's last step was 96";
}

// A motor stream as the logger saw it: steps first..last received except `lost`.
struct MotorStream {
  SourceStats stats;
  std::vector<StepGap> gaps;
};
MotorStream motor_stream(uint64_t first, uint64_t last, const std::set<uint64_t>& lost = {}) {
  MotorStream m;
  SequenceTracker tracker(1);
  StepGapFinder held;
  for (uint64_t step = first; step <= last; ++step) {
    if (lost.count(step)) continue;
    tracker.observe(step);
    held.observe(step);
  }
  m.stats = held.bounded(tracker.stats());
  m.gaps = held.gaps();
  return m;
}
std::set<uint64_t> steps(uint64_t from, uint64_t to) {  // [from, to)
  std::set<uint64_t> s;
  for (uint64_t k = from; k < to; ++k) s.insert(k);
  return s;
}
DrivenAccount account(const MotorStream& m, uint64_t server_steps, bool from_step_zero,
                     const std::vector<DriveSpan>& spans) {
  return account_driven_frames(m.stats, m.gaps, server_steps, from_step_zero, spans);
}

// A hot swap: the old agent's answer to 5 comes after the new one's to 6 and 7
// (both answer 7: stored once); step 8 is lost. In arrival order the stream
// jumps (4 -> 6, a "gap" the old agent fills); sorted, only 8 is absent.
TEST(Store, GivesTheStepsHeldSortedWhateverTheArrivalOrder) {
  test::TempDir dir;
  auto store = Store::open(dir.file("swap.sqlite"));
  const auto run = store.begin_run({});
  const auto m = store.add_source(run, "motors", "r", {"y[0]"});
  // The new driver's 6 and 7 overtake the old one's 5; both answer 7 (the repeat is dropped).
  for (uint64_t step : {0, 1, 2, 3, 4, 6, 5, 7, 7, 9, 10}) store.append(m, step, 0, {1.0});
  EXPECT_GT(store.stats(m).restarts, 0u) << "the arrival order went backwards";
  EXPECT_EQ(store.stats(m).duplicates, 1u);
  std::vector<uint64_t> held;
  store.for_each_distinct_step(m, [&](uint64_t step) { held.push_back(step); });
  EXPECT_EQ(held, (std::vector<uint64_t>{0, 1, 2, 3, 4, 5, 6, 7, 9, 10}));
  StepGapFinder finder;
  for (uint64_t step : held) finder.observe(step);
  ASSERT_EQ(finder.gaps().size(), 1u);
  EXPECT_EQ(finder.gaps()[0].after_step, 7u);
  EXPECT_EQ(finder.gaps()[0].next_step, 9u);
  const auto a = account_driven_frames(finder.bounded(store.stats(m)), finder.gaps(), 11, true, {{0, true, false, "a"}});
  EXPECT_EQ(a.absent.missing, 1u) << "step 8";
  EXPECT_EQ(a.expected, store.stats(m).received + 1);
}

// Cyclone sends a writer's history again to a reader that matches it again after an outage
// longer than the participant lease: the steps of the incarnation we hold are dropped, the ones
// we missed meanwhile stored. A restarted server (a new incarnation) begins at step 0 again: stored.
TEST(Store, StoresEachStepOfAnIncarnationOnce) {
  test::TempDir dir;
  const auto path = dir.file("replay.sqlite");
  const uint64_t first = 0x1234567890abcdefull, second = 0xfedcba0987654321ull;
  {
    auto store = Store::open(path);
    const auto run = store.begin_run({});
    const auto s = store.add_source(run, "sensors", "r", {"x[0]"});
    for (uint64_t step = 0; step < 100; ++step) store.append(s, step, 0.01 * step, {1.0}, first);
    for (uint64_t step = 40; step < 150; ++step) store.append(s, step, 0.01 * step, {2.0}, first);  // the history again
    for (uint64_t step = 0; step < 30; ++step) store.append(s, step, 0.01 * step, {3.0}, second);   // restarted
    for (uint64_t step = 140; step < 150; ++step) store.append(s, step, 0.01 * step, {4.0}, first);  // late, again
    const auto stats = store.stats(s);
    EXPECT_EQ(stats.received, 180u);
    EXPECT_EQ(stats.duplicates, 70u);
    EXPECT_EQ(stats.restarts, 1u) << "only the new incarnation starts again";
    EXPECT_EQ(stats.gaps, 0u);
    const auto held = store.steps_by_incarnation(s);
    ASSERT_EQ(held.size(), 2u);
    EXPECT_EQ(held[0].incarnation, first);
    EXPECT_EQ(held[0].steps.size(), 150u);
    EXPECT_EQ(held[0].steps.back(), 149u);
    EXPECT_EQ(held[1].incarnation, second);
    EXPECT_EQ(held[1].steps.size(), 30u);
  }
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "sensors_r")"), 180);
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "sensors_r" WHERE "x[0]" = 2.0)"), 50) << "the missed steps 100..149";
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM (SELECT step FROM "sensors_r" GROUP BY step HAVING count(*) > 1))"), 30)
      << "steps 0..29 twice: once per incarnation";
  EXPECT_EQ(query_int(path, "SELECT count(*) FROM incarnations"), 2);
  EXPECT_EQ(query_int(path, "SELECT duplicates FROM sources"), 70);
}

TEST(StepLedger, KeepsABoundedWindowOfTheNewestIncarnations) {
  StepLedger ledger;
  for (uint64_t step = 0; step < 3 * StepLedger::kWindow; ++step) ASSERT_TRUE(ledger.admit(7, step));
  EXPECT_FALSE(ledger.admit(7, 3 * StepLedger::kWindow - 1));
  EXPECT_FALSE(ledger.admit(7, 2 * StepLedger::kWindow + 5)) << "within the window: a repeat";
  EXPECT_TRUE(ledger.admit(7, 10)) << "below the window no writer's history reaches: taken as new, not dropped";
  EXPECT_TRUE(ledger.admit(8, 10)) << "another incarnation";
  EXPECT_FALSE(ledger.admit(8, 10));
  EXPECT_FALSE(ledger.admit(7, 3 * StepLedger::kWindow - 2)) << "the one before is still held";
  EXPECT_TRUE(ledger.admit(9, 0)) << "a third";
  EXPECT_FALSE(ledger.admit(8, 10));
  EXPECT_TRUE(ledger.admit(7, 3 * StepLedger::kWindow - 2)) << "the oldest is let go: its frames are taken as new";
}

TEST(IncarnationSorter, SortsRowsIntoTheirIncarnations) {
  // Rows 1..3 of a, 4..5 of b, 6 of a again (a late frame of the old server), 7 of b.
  IncarnationSorter sorter({{1, 10}, {4, 20}, {6, 10}, {7, 20}});
  const std::vector<uint64_t> steps{5, 6, 7, 0, 1, 8, 2};
  for (std::size_t i = 0; i < steps.size(); ++i) sorter.row(static_cast<int64_t>(i + 1), steps[i]);
  const auto held = sorter.finish();
  ASSERT_EQ(held.size(), 2u);
  EXPECT_EQ(held[0].incarnation, 10u);
  EXPECT_EQ(held[0].steps, (std::vector<uint64_t>{5, 6, 7, 8}));
  EXPECT_EQ(held[1].incarnation, 20u);
  EXPECT_EQ(held[1].steps, (std::vector<uint64_t>{0, 1, 2}));
  IncarnationSorter none({});
  none.row(1, 3);
  none.row(2, 3);
  ASSERT_EQ(none.finish().size(), 1u) << "an older recording: one incarnation";
}

// A DriveStatus keeps its robot's last spans, so that a logger cut off while the driver changed
// (it gets only the newest status: keep last 1) learns the spans it missed.
TEST(DriverSpans, AStatusHistoryAddsTheSpansALoggerMissed) {
  DriveStatus status;
  status.agent_id = "a";
  status.state = DriveState::driven;
  status.step = 600;
  status.history = {{"", DriveState::free, 0}, {"a", DriveState::driven, 0}, {"", DriveState::lost, 500},
                    {"a", DriveState::driven, 600}};
  const auto told = spans_of_status(status);
  ASSERT_EQ(told.size(), 4u);
  EXPECT_TRUE(told[2].driver_died);
  EXPECT_FALSE(told[2].driven);
  const std::vector<DriveSpan> known{{0, false, false, ""}, {0, true, false, "a"}};
  std::vector<DriveSpan> added;
  const auto merged = merge_drive_spans(known, told, &added);
  ASSERT_EQ(merged.size(), 4u);
  ASSERT_EQ(added.size(), 2u);
  EXPECT_EQ(added[0].from, 500u);
  EXPECT_EQ(added[1].from, 600u);
  // The steps 510..590 the robot ran free are no loss, which only the history tells.
  const auto a = account_driven_frames(received_steps(0, 700, 99), {{500, 600}}, 0, false, merged);
  EXPECT_EQ(a.absent.missing, 0u);
  EXPECT_EQ(a.absent.while_free, 99u);
  const auto without = account_driven_frames(received_steps(0, 700, 99), {{500, 600}}, 0, false, known);
  EXPECT_EQ(without.absent.missing, 99u) << "the newest status alone: the free steps look lost";
  // A history that begins later keeps what was known before it; a status without one is its own span.
  DriveStatus old_server;
  old_server.agent_id = "b";
  old_server.state = DriveState::driven;
  old_server.step = 700;
  const auto later = merge_drive_spans(merged, spans_of_status(old_server));
  ASSERT_EQ(later.size(), 5u);
  EXPECT_EQ(later.back().driver, "b");
}

TEST(Store, GivesTheGapsItRecorded) {
  test::TempDir dir;
  auto store = Store::open(dir.file("gaps.sqlite"));
  const auto run = store.begin_run({});
  const auto m = store.add_source(run, "motors", "r", {"y[0]"});
  for (uint64_t step : {0, 1, 4, 5, 9}) store.append(m, step, 0, {1.0});
  const auto gaps = store.gaps(m);  // before a flush too: the open transaction's rows count
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0].after_step, 1u);
  EXPECT_EQ(gaps[0].next_step, 4u);
  EXPECT_EQ(gaps[1].after_step, 5u);
  EXPECT_EQ(gaps[1].next_step, 9u);
  EXPECT_THROW(store.gaps(m + 100), std::invalid_argument);
}

TEST(MotorAccount, NoneAreMissingWhileTheRobotRanFree) {
  // Driven from step 0, its agent detached at step 506, 20000 steps in all.
  const std::vector<DriveSpan> spans{{0, false, false, ""}, {0, true, false, "a"}, {506, false, false, ""}};
  EXPECT_EQ(account(motor_stream(0, 505), 20000, true, spans).expected, 506u);
  EXPECT_EQ(account(motor_stream(0, 505), 20000, true, spans).absent.while_free, 20000u - 506u);
  EXPECT_EQ(account(motor_stream(0, 504), 20000, true, spans).expected, 506u) << "step 505 lost";
}

TEST(MotorAccount, AGapWhileFreeIsNotMissingButOneWhileDrivenIs) {
  // Free from 506, an heir drives from 600: motors 0..505 and 600..999.
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {506, false, false, ""}, {600, true, false, "a"}};
  const auto free_gap = steps(506, 600);
  EXPECT_EQ(account(motor_stream(0, 999, free_gap), 1000, true, spans).expected, 906u);
  auto one_more = free_gap;
  one_more.insert(700);
  const auto lossy = account(motor_stream(0, 999, one_more), 1000, true, spans);
  EXPECT_EQ(lossy.expected, 906u) << "one lost while driven";
  EXPECT_EQ(lossy.absent.missing, 1u);
  EXPECT_EQ(account(motor_stream(0, 899, free_gap), 1000, true, spans).expected, 906u) << "the last 100 lost";
}

TEST(MotorAccount, AnAnswerInFlightAtTheDetachIsNoLoss) {
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {100, false, false, ""}};
  EXPECT_EQ(account(motor_stream(0, 100), 200, true, spans).expected, 101u);
}

TEST(MotorAccount, WithoutSpansAsEveryStream) {
  EXPECT_EQ(account(motor_stream(0, 89), 100, false, {}).expected, 100u);
  EXPECT_EQ(account(motor_stream(0, 89, {5, 6}), 100, false, {}).expected, 100u);
}

// The case CI met: the agent answered step 202, the server took the answer
// and stepped on, the agent was SIGKILLed before the logger had its copy, and
// the server declared it lost at step 203; an heir drives from 561.
TEST(MotorAccount, TheLastAnswersOfAKilledAgentDiedWithIt) {
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {203, false, true, ""}, {561, true, false, "a"}};
  const auto a = account(motor_stream(0, 3999, steps(202, 561)), 4000, true, spans);
  EXPECT_EQ(a.absent.with_dead_driver, 1u);
  EXPECT_EQ(a.absent.while_free, 561u - 203u);
  EXPECT_EQ(a.absent.missing, 0u);
  EXPECT_EQ(a.expected, 4000u - (561u - 202u)) << "none missing: every received frame expected";
}

TEST(MotorAccount, OnlyTheTailBeforeTheDeathDiedWithTheDriver) {
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {203, false, true, ""}, {561, true, false, "a"}};
  // A gap that ends before the death (frames came after it) is the recording's loss.
  auto lost = steps(203, 561);
  lost.insert(100);
  const auto a = account(motor_stream(0, 3999, lost), 4000, true, spans);
  EXPECT_EQ(a.absent.missing, 1u);
  EXPECT_EQ(a.absent.with_dead_driver, 0u);
  // The same tail at a clean detach (free, not lost) is missing: a living agent's frames arrive.
  const std::vector<DriveSpan> detached{{0, true, false, "a"}, {203, false, false, ""}, {561, true, false, "a"}};
  const auto b = account(motor_stream(0, 3999, steps(202, 561)), 4000, true, detached);
  EXPECT_EQ(b.absent.missing, 1u);
  EXPECT_EQ(b.absent.with_dead_driver, 0u);
  // The heir's steps are not the dead driver's: losing its first frame is missing.
  const auto c = account(motor_stream(0, 3999, steps(202, 562)), 4000, true, spans);
  EXPECT_EQ(c.absent.with_dead_driver, 1u);
  EXPECT_EQ(c.absent.missing, 1u);
}

// A robot driven by a from 0, taken over by b at 300, b killed and declared
// lost at 500, a again (restarted under its id) from 600.
const std::vector<DriveSpan> kSwapAndRestart{
    {0, true, false, "a"}, {300, true, false, "b"}, {500, false, true, ""}, {600, true, false, "a"}};

TEST(DriverSpans, AnAgentsSpansAreThoseItDrove) {
  const auto a = spans_of_driver(kSwapAndRestart, "a");
  ASSERT_EQ(a.size(), 4u);
  EXPECT_TRUE(a[0].driven);
  EXPECT_FALSE(a[1].driven) << "b drove";
  EXPECT_FALSE(a[2].driven);
  EXPECT_FALSE(a[2].driver_died) << "b died, not a";
  EXPECT_TRUE(a[3].driven);
  const auto b = spans_of_driver(kSwapAndRestart, "b");
  EXPECT_FALSE(b[0].driven);
  EXPECT_TRUE(b[1].driven);
  EXPECT_TRUE(b[2].driver_died);
  EXPECT_FALSE(b[3].driven);
}

// Internals every 10th step: a's from 0..290 and 600..990, b's 300..490.
TEST(DrivenAccount, InternalsAreDueOnlyWhileTheirAgentDrove) {
  const auto stream = [](std::vector<std::pair<uint64_t, uint64_t>> ranges, std::set<uint64_t> lost) {
    MotorStream m;
    SequenceTracker tracker(10);
    StepGapFinder held(10);
    for (const auto& [from, to] : ranges)
      for (uint64_t step = from; step < to; step += 10)
        if (!lost.count(step)) tracker.observe(step), held.observe(step);
    m.stats = held.bounded(tracker.stats());
    m.gaps = held.gaps();
    return m;
  };
  const auto a = stream({{0, 300}, {600, 1000}}, {});
  const auto account_a =
      account_driven_frames(a.stats, a.gaps, 0, false, spans_of_driver(kSwapAndRestart, "a"), 10);
  EXPECT_EQ(account_a.absent.missing, 0u) << "a restarted under its id: the gap 300..600 is no loss";
  EXPECT_EQ(account_a.absent.while_free, 30u) << "steps 300, 310, ..., 590";
  const auto lossy = stream({{0, 300}, {600, 1000}}, {700});
  EXPECT_EQ(account_driven_frames(lossy.stats, lossy.gaps, 0, false, spans_of_driver(kSwapAndRestart, "a"), 10)
                .absent.missing,
            1u);
  // b's last frame (490) never came before it was declared lost at 500: it died with b.
  const auto b = stream({{300, 490}}, {});
  const auto account_b =
      account_driven_frames(b.stats, b.gaps, 1000, false, spans_of_driver(kSwapAndRestart, "b"), 10);
  EXPECT_EQ(account_b.absent.with_dead_driver, 1u);
  EXPECT_EQ(account_b.absent.missing, 0u);
}

TEST(MotorAccount, AnAgentKilledBeforeAnyFrameReachedTheLogger) {
  // Free until 50, driven 50..79, killed: every answer of that driver died with it.
  const std::vector<DriveSpan> spans{{0, false, false, ""}, {50, true, false, "a"}, {80, false, true, ""}};
  const auto a = account(MotorStream{}, 100, true, spans);
  EXPECT_EQ(a.absent.with_dead_driver, 30u);
  EXPECT_EQ(a.absent.while_free, 70u);
  EXPECT_EQ(a.expected, 0u);
}

TEST(Store, SplitsVeryWideSourcesOverContinuationTables) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  const std::size_t n = 4500;  // e.g. a 67x67 matrix
  std::vector<std::string> channels;
  std::vector<double> values;
  for (std::size_t i = 0; i < n; ++i) {
    channels.push_back("C[" + std::to_string(i) + "]");
    values.push_back(static_cast<double>(i));
  }
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    const auto source = store.add_source(run, "internals", "big", channels);
    for (uint64_t step = 0; step < 3; ++step) store.append(source, step, 0.1 * step, values);
  }
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "internals_big")"), 3);
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "internals_big_part3")"), 3);
  EXPECT_EQ(query_int(path, R"(SELECT "C[4499]" FROM "internals_big_part3" WHERE step = 2)"), 4499);
  EXPECT_EQ(query_int(path, R"(SELECT b."C[2000]" FROM "internals_big" a
                               JOIN "internals_big_part2" b ON a.rowid = b.rowid WHERE a.step = 1)"),
            2000);
  EXPECT_EQ(query_text(path, R"(SELECT table_name FROM channels WHERE name = 'C[4000]')"),
            "internals_big_part3");
}

TEST(Store, CollidingChannelNamesGetSuffixes) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    store.add_source(run, "sensors", "r", {"a", "A", "step", "", "we\"ird"});
  }
  EXPECT_EQ(query_text(path, R"(SELECT group_concat(name, ' ') FROM pragma_table_info('sensors_r'))"),
            "step sim_time a A~2 step~2 c3 we\"ird");
  EXPECT_EQ(query_text(path, "SELECT name FROM channels WHERE position = 1"), "A");
}

TEST(Store, SecondRunInTheSameDatabaseGetsItsOwnTables) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  {
    auto store = Store::open(path);
    const auto first = store.begin_run(example_metadata());
    const auto a = store.add_source(first, "sensors", "sc0", {"x[0]"});
    EXPECT_EQ(store.add_source(first, "sensors", "sc0", {"x[0]"}), a);  // same source again
    const auto second = store.begin_run(example_metadata());
    store.add_source(second, "sensors", "sc0", {"x[0]"});
  }
  EXPECT_EQ(query_text(path, "SELECT group_concat(table_name, ' ') FROM sources"),
            "sensors_sc0 sensors_sc0_r2");
}

TEST(Store, EventsAndParameterChanges) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    store.add_event(run, "sim0", 5, 0.05, "reset", "user pressed r");
    store.add_parameter_change(run, "ag0", 7, 0.07, "epsC", 0.1, 0.2, "console");
    store.add_parameters(run, "ag0", 0, {{"epsC", 0.1, 0, 1, "learning rate of the controller"}});
    EXPECT_GT(store.pending_rows(), 0u);
    store.flush();
    EXPECT_EQ(store.pending_rows(), 0u);
  }
  EXPECT_EQ(query_text(path, "SELECT kind || ':' || text || ':' || step FROM events"),
            "reset:user pressed r:5");
  EXPECT_EQ(query_text(path, "SELECT owner || ' ' || name || ' ' || old_value || ' ' || new_value "
                             "|| ' ' || changed_by FROM parameter_changes"),
            "ag0 epsC 0.1 0.2 console");
  EXPECT_EQ(query_text(path, "SELECT help FROM parameters"), "learning rate of the controller");
}

TEST(Store, NothingIsVisibleBeforeFlushButEverythingAfter) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  auto store = Store::open(path);
  const auto run = store.begin_run(example_metadata());
  const auto source = store.add_source(run, "motors", "sc0", {"y[0]"});
  const double value = 1;
  store.append(source, 0, 0, &value, 1);
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "motors_sc0")"), 0);  // readers see committed data only
  store.flush();
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "motors_sc0")"), 1);
}

TEST(Store, CommitsOnItsOwnAfterHalfASecond) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  auto store = Store::open(path);
  const auto run = store.begin_run(example_metadata());
  const auto source = store.add_source(run, "motors", "sc0", {"y[0]"});
  const double value = 1;
  store.append(source, 0, 0, &value, 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  store.append(source, 1, 0.01, &value, 1);
  EXPECT_EQ(query_int(path, R"(SELECT count(*) FROM "motors_sc0")"), 2);
}

TEST(Store, AppendsFromSeveralThreads) {
  test::TempDir dir;
  const auto path = dir.file("run.sqlite");
  auto store = Store::open(path);
  const auto run = store.begin_run(example_metadata());
  std::vector<int64_t> sources;
  for (int i = 0; i < 4; ++i) {
    sources.push_back(store.add_source(run, "sensors", "r" + std::to_string(i), {"x[0]", "x[1]"}));
  }
  std::vector<std::thread> threads;
  for (auto source : sources) {
    threads.emplace_back([&store, source] {
      const double values[] = {1, 2};
      for (uint64_t step = 0; step < 2000; ++step) store.append(source, step, 0.01 * step, values, 2);
    });
  }
  std::thread flusher([&store] {
    for (int i = 0; i < 20; ++i) {
      store.flush();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  for (auto& t : threads) t.join();
  flusher.join();
  store.flush();
  for (auto source : sources) EXPECT_EQ(store.stats(source).received, 2000u);
  EXPECT_EQ(query_int(path, "SELECT sum(received) FROM sources"), 8000);
}

TEST(Store, UnknownSourceIsAnError) {
  test::TempDir dir;
  auto store = Store::open(dir.file("run.sqlite"));
  const double value = 0;
  EXPECT_THROW(store.append(99, 0, 0, &value, 1), std::invalid_argument);
  EXPECT_THROW(store.stats(99), std::invalid_argument);
}

// --- Bad input: clear messages naming the file.

std::string open_error(const std::string& path) {
  try {
    Store::open(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(StoreOpen, GarbageFileIsReportedAsNotADatabase) {
  test::TempDir dir;
  const auto path = dir.file("garbage.sqlite");
  {
    std::ofstream out(path, std::ios::binary);
    for (int i = 0; i < 8192; ++i) out.put(static_cast<char>((i * 7919) & 0xff));
  }
  const auto message = open_error(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("not a SQLite database or corrupt"), std::string::npos) << message;
}

TEST(StoreOpen, LockedDatabaseIsReported) {
  test::TempDir dir;
  const auto path = dir.file("locked.sqlite");
  { Store::open(path); }
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto message = open_error(path);
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("locked"), std::string::npos) << message;
}

TEST(StoreOpen, MissingDirectoryIsReported) {
  const auto message = open_error("/nonexistent/dir/run.sqlite");
  EXPECT_NE(message.find("/nonexistent/dir/run.sqlite"), std::string::npos) << message;
}

}  // namespace
}  // namespace lpz::log

namespace lpz::log {
namespace {

// Load: 50 robots x 64 channels plus internals for 200 steps, appended from
// 5 threads while a timer flushes; every count must match afterwards.
TEST(StoreLoad, FiftyRobotsCountsMatch) {
  test::TempDir dir;
  const auto path = dir.file("load.sqlite");
  constexpr int kRobots = 50;
  constexpr uint64_t kSteps = 200;
  std::vector<int64_t> sources;
  {
    auto store = Store::open(path);
    const auto run = store.begin_run(example_metadata());
    std::vector<std::string> x, c;
    for (int i = 0; i < 64; ++i) x.push_back("x[" + std::to_string(i) + "]");
    for (int i = 0; i < 128; ++i) c.push_back("C[" + std::to_string(i / 16) + "," + std::to_string(i % 16) + "]");
    for (int r = 0; r < kRobots; ++r) {
      sources.push_back(store.add_source(run, "sensors", "r" + std::to_string(r), x));
      sources.push_back(store.add_source(run, "internals", "a" + std::to_string(r), c, {2, ""}));
    }
    std::atomic<bool> done{false};
    std::thread flusher([&] {
      while (!done) {
        store.flush();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
    std::vector<std::thread> producers;
    for (int t = 0; t < 5; ++t) {
      producers.emplace_back([&, t] {
        std::vector<double> values(128, 0.25);
        for (uint64_t step = 0; step < kSteps; ++step) {
          for (std::size_t k = static_cast<std::size_t>(t); k < sources.size(); k += 5) {
            const bool internals = k % 2 == 1;
            if (internals && step % 2 != 0) continue;  // internals every 2nd step
            store.append(sources[k], step, 0.01 * static_cast<double>(step), values.data(),
                         internals ? 128 : 64);
          }
        }
      });
    }
    for (auto& p : producers) p.join();
    done = true;
    flusher.join();
    for (const auto& report : store.report()) {
      EXPECT_TRUE(report.stats.lossless()) << report.kind << ":" << report.name;
    }
  }
  EXPECT_EQ(query_int(path, "SELECT count(*) FROM sources WHERE received = "
                            "CASE kind WHEN 'sensors' THEN 200 ELSE 100 END AND gaps = 0"),
            2 * kRobots);
  for (int r = 0; r < kRobots; r += 7) {
    EXPECT_EQ(query_int(path, "SELECT count(*) FROM \"sensors_r" + std::to_string(r) + "\""), 200);
    EXPECT_EQ(query_int(path, "SELECT count(*) FROM \"internals_a" + std::to_string(r) + "\""), 100);
  }
}

// account_stream: the rule per kind of stream that the logger and `lpz_log check` share.
StreamFacts facts(const std::string& kind, const MotorStream& m, bool per_step, const std::vector<DriveSpan>& spans,
                  uint64_t server_steps, bool from_step_zero, uint32_t interval = 1) {
  StreamFacts f;
  f.kind = kind;
  f.stats = m.stats;
  f.gaps = m.gaps;
  f.per_step = per_step;
  f.spans = spans;
  f.server_steps = server_steps;
  f.from_step_zero = from_step_zero;
  f.interval = interval;
  return f;
}

TEST(StreamAccount, MotorsAreDueOnlyWhileDriven) {
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {506, false, false, ""}};
  const auto a = account_stream(facts("motors", motor_stream(0, 505), true, spans, 1000, true));
  EXPECT_EQ(a.expected, 506u);
  EXPECT_EQ(a.absent.while_free, 1000u - 506u);
  EXPECT_EQ(a.absent.missing, 0u);
}

TEST(StreamAccount, SensorsAreDueEveryStepUpToTheServersEnd) {
  const auto a = account_stream(facts("sensors", motor_stream(1, 89, {5}), true, {}, 100, true));
  EXPECT_EQ(a.expected, 100u);
  EXPECT_EQ(a.absent.missing, 12u) << "step 0, step 5 and 90..99";
  const auto unknown_end = account_stream(facts("sensors", motor_stream(0, 89), true, {}, 0, false));
  EXPECT_EQ(unknown_end.absent.missing, 0u) << "the server's end unknown: nothing after the last is due";
}

TEST(StreamAccount, AnAgentsInternalsAreDueWhileItDrivesAtItsInterval) {
  // Every 2nd step; the agent was killed at 100 and drives again (restarted under its id) from 300.
  MotorStream m;
  SequenceTracker tracker(2);
  StepGapFinder held(2);
  for (uint64_t k = 0; k < 400; k += 2)
    if (k < 100 || k >= 300) tracker.observe(k), held.observe(k);
  m.stats = held.bounded(tracker.stats());
  m.gaps = held.gaps();
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {100, false, true, ""}, {300, true, false, "a"}};
  const auto a = account_stream(facts("internals", m, false, spans, 0, false, 2));
  EXPECT_EQ(a.absent.missing, 0u);
  EXPECT_EQ(a.absent.while_free, 100u) << "steps 100..298, every 2nd";
  const auto without_spans = account_stream(facts("internals", m, false, {}, 0, false, 2));
  EXPECT_EQ(without_spans.absent.missing, 100u) << "without the driver's spans the gap is missing";
}

TEST(StreamAccount, AnAgentsFirstInternalsAreDueIfTheLoggerWasReadyWithItsDriverBeforeTheStart) {
  // Every 2nd step from 6 on: the frames of steps 0, 2 and 4 never came.
  MotorStream m;
  SequenceTracker tracker(2);
  StepGapFinder held(2);
  for (uint64_t k = 6; k < 100; k += 2) tracker.observe(k), held.observe(k);
  m.stats = held.bounded(tracker.stats());
  m.gaps = held.gaps();
  const std::vector<DriveSpan> from_start{{0, true, false, "a"}};
  EXPECT_EQ(account_stream(facts("internals", m, false, from_start, 0, true, 2)).absent.missing, 3u);
  EXPECT_EQ(account_stream(facts("internals", m, false, from_start, 0, false, 2)).absent.missing, 0u)
      << "a logger that joined later knows nothing of what came before its first frame";
  const std::vector<DriveSpan> attached_later{{0, false, false, ""}, {4, true, false, "a"}};
  const auto later = account_stream(facts("internals", m, false, attached_later, 0, true, 2));
  EXPECT_EQ(later.absent.missing, 1u) << "step 4 only: the agent drove from there";
  EXPECT_EQ(later.absent.while_free, 2u);
}

TEST(StreamAccount, OtherStreamsAreDueFromTheirFirstFrameToTheirLast) {
  const auto a = account_stream(facts("pose", motor_stream(10, 59, {20, 21}), false, {}, 100, true));
  EXPECT_EQ(a.expected, 50u) << "not per step: neither step 0 nor the server's end count";
  EXPECT_EQ(a.absent.missing, 2u);
}

// A server that gave the logger up (kNotHeldEvent) until it waited for it again (kHeldAgainEvent): frames
// absent in between are lost for that named cause, not missing; before and after, missing as ever.
TEST(StreamAccount, FramesNotKeptForTheLoggerAreNamedApart) {
  EXPECT_TRUE(not_held_ranges({}).empty());
  const auto ranges = not_held_ranges({{40, false}, {45, false}, {60, true}, {80, true}, {90, false}});
  ASSERT_EQ(ranges.size(), 2u) << "a second not_held while not held, a second held_again while held: nothing new";
  EXPECT_EQ(ranges[0].from, 40u);
  EXPECT_EQ(ranges[0].to, 60u);
  EXPECT_EQ(ranges[1].from, 90u);
  EXPECT_EQ(ranges[1].to, UINT64_MAX) << "not held to the end";

  // Sensors 0..99, lost: 5, 50..54 (not held 40..60) and 95..99 after the last (not held from 90).
  auto f = facts("sensors", motor_stream(0, 94, {5, 50, 51, 52, 53, 54}), true, {}, 100, true);
  const auto plain = account_stream(f);
  EXPECT_EQ(plain.absent.missing, 11u);
  f.not_held = ranges;
  const auto a = account_stream(f);
  EXPECT_EQ(a.absent.not_held, 10u) << "50..54 and 95..99";
  EXPECT_EQ(a.absent.missing, 1u) << "step 5: the server kept it for us";
  EXPECT_EQ(a.expected, 89u + 1u) << "received and missing";

  // A driver's motors: the same ranges, and the robot free from 52 to 70 (no frames due then).
  const std::vector<DriveSpan> spans{{0, true, false, "a"}, {52, false, false, ""}, {70, true, false, "a"}};
  auto m = facts("motors", motor_stream(0, 94, {5, 50, 51, 52, 53, 54}), true, spans, 100, true);
  m.not_held = ranges;
  const auto driven = account_stream(m);
  EXPECT_EQ(driven.absent.while_free, 3u) << "52..54";
  EXPECT_EQ(driven.absent.not_held, 7u) << "50, 51 and 95..99";
  EXPECT_EQ(driven.absent.missing, 1u);

  // The same per incarnation (the logger's summary after a restart, and `lpz_log check`): ranges of one
  // incarnation do not excuse another's holes.
  const std::vector<HeldSteps> held{{7, {0, 1, 2, 4}}, {8, {0, 1, 2, 4}}};
  const auto both = account_incarnations("sensors", true, 1, held, [](uint64_t incarnation) {
    IncarnationBounds b;
    if (incarnation == 7) b.not_held = {StepRange{3, 4}};
    return b;
  });
  EXPECT_EQ(both.absent.not_held, 1u);
  EXPECT_EQ(both.absent.missing, 1u) << "step 3 of incarnation 8";
}

}  // namespace
}  // namespace lpz::log
