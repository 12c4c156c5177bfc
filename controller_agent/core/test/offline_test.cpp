// SPDX-License-Identifier: MIT
#include <algorithm>
#include <cmath>
#include <utility>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "offline.hpp"

namespace {
int run_offline(std::vector<std::string> args) {
  args.insert(args.begin(), "offline");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return offline_main(static_cast<int>(argv.size()), argv.data());
}
std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
// CSV fields, with "quoted" fields that may hold commas.
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char c : s) {
    if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted)
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}
std::string temp_path(const char* name) { return ::testing::TempDir() + name; }
}  // namespace

TEST(Offline, CsvHeaderAndRowCount) {
  const std::string csv = temp_path("offline_sox.csv");
  ASSERT_EQ(run_offline({"--controller", "sox", "--world", "tanh", "--steps", "50", "--x0", "0.1,-0.2", "--seed",
                         "1234", "--noise", "0", "--csv", csv}),
            0);
  const auto lines = read_lines(csv);
  ASSERT_EQ(lines.size(), 51u);
  const auto header = split(lines[0]);
  // t, x[0..1], y[0..1], then the Sox internals A S C L h b R v_avg for n = m = 2
  ASSERT_EQ(header.size(), 1u + 2 + 2 + (4 + 4 + 4 + 4 + 2 + 2 + 4 + 2));
  EXPECT_EQ(header[0], "t");
  EXPECT_EQ(header[1], "x[0]");
  EXPECT_EQ(header[3], "y[0]");
  EXPECT_EQ(header[5], "A[0,0]");
  EXPECT_NE(lines[0].find(",\"A[0,1]\","), std::string::npos) << "names with a comma are quoted";
  EXPECT_EQ(header.back(), "v_avg[1]");
  const auto row0 = split(lines[1]);
  ASSERT_EQ(row0.size(), header.size());
  EXPECT_EQ(row0[0], "0");
  EXPECT_EQ(std::stod(row0[1]), 0.1);  // row t holds the input x_t
  EXPECT_EQ(std::stod(row0[3]), std::tanh(0.1));
  EXPECT_EQ(row0[1], "0.10000000000000001");  // 17 significant digits
  EXPECT_EQ(split(lines[50])[0], "49");
}

TEST(Offline, StoreThenLoadContinuesTheRun) {
  const std::string full = temp_path("full.csv"), first = temp_path("first.csv"), second = temp_path("second.csv");
  const std::string state = temp_path("state.txt");
  ASSERT_EQ(run_offline({"--world", "short", "--steps", "40", "--csv", full, "--noise", "0.05"}), 0);
  ASSERT_EQ(run_offline({"--world", "short", "--steps", "20", "--csv", first, "--noise", "0.05", "--store", state}), 0);
  const auto f = read_lines(full), a = read_lines(first);
  // continue from the last x of the first part: x_20 = y_19 on the ShortCircuit
  const auto last = split(a.back());
  ASSERT_EQ(run_offline({"--world", "short", "--steps", "20", "--csv", second, "--noise", "0.05", "--load", state,
                         "--x0", last[3] + "," + last[4]}),
            0);
  const auto b = read_lines(second);
  ASSERT_EQ(b.size(), 21u);
  for (std::size_t i = 1; i < b.size(); ++i) {
    auto expected = split(f[20 + i]), got = split(b[i]);
    expected.erase(expected.begin());
    got.erase(got.begin());
    ASSERT_EQ(expected, got) << "row " << i;
  }
}

// The competing experts in the offline runner: their internals in the CSV, and a stored run replayed
// with one expert (--load ... --set play=k: the override applies after the state is loaded).
TEST(Offline, RunsTheExpertsAndReplaysAStoredExpert) {
  const std::string csv = temp_path("experts.csv"), state = temp_path("experts.state");
  ASSERT_EQ(run_offline({"--controller", "experts", "--world", "tanh", "--steps", "300", "--csv", csv, "--store",
                         state, "--set", "experts=3"}),
            0);
  const auto lines = read_lines(csv);
  ASSERT_EQ(lines.size(), 301u);
  const auto header = split(lines[0]);
  EXPECT_EQ(header[5], "error[0]");
  EXPECT_NE(std::find(header.begin(), header.end(), "winner"), header.end());
  EXPECT_NE(std::find(header.begin(), header.end(), "sox.C[0,1]"), header.end());
  const std::string play1 = temp_path("play1.csv"), play2 = temp_path("play2.csv"), play0 = temp_path("play0.csv");
  for (const auto& [path, k] : {std::pair{play1, "1"}, std::pair{play2, "1"}, std::pair{play0, "0"}})
    ASSERT_EQ(run_offline({"--controller", "experts", "--world", "tanh", "--steps", "50", "--csv", path, "--load",
                           state, "--set", "experts=3", "--set", std::string("play=") + k}),
              0);
  const auto a = read_lines(play1), b = read_lines(play2), c = read_lines(play0);
  EXPECT_EQ(a, b) << "a replay is deterministic";
  EXPECT_NE(a, c) << "another expert drives otherwise";
  const auto first = split(a[1]), last = split(a.back());
  const auto winner = std::find(header.begin(), header.end(), "wins[0]") - header.begin();
  EXPECT_EQ(first[static_cast<std::size_t>(winner)], last[static_cast<std::size_t>(winner)])
      << "no competition while replaying";
}

TEST(Offline, BadArgumentsFailWithNonZero) {
  const std::string csv = temp_path("bad.csv");
  EXPECT_NE(run_offline({"--controller", "nope", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--world", "moon", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--set", "epsC=abc", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--set", "epsC=99", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--world", "rot", "--n", "3", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--x0", "0.1,x", "--csv", csv}), 0);
  EXPECT_NE(run_offline({"--steps", "5"}), 0);  // --csv is required
}

// A controller built from an agent entry of a file: Q-learning over primitives in the tanh world.
TEST(Offline, RunsAnAgentEntryOfAFile) {
  const std::string yaml = temp_path("offline_qprimitives.yaml"), csv = temp_path("offline_qprimitives.csv");
  std::ofstream(yaml) << R"(agents:
  - id: q0
    controller:
      kind: qprimitives
      params: {interval: 5, exploration: 0.2}
      primitives: [{kind: sine, params: {period: 20}}, {kind: constant, params: {value: 0.5}}]
      q_state: {sensors: [0, 1], thresholds: [0.3]}
      q_reward: {speed: [0, 1]}
)";
  ASSERT_EQ(run_offline({"--agent-config", yaml, "--world", "tanh", "--steps", "100", "--csv", csv, "--set",
                         "eps=0.5"}),
            0);
  const auto lines = read_lines(csv);
  ASSERT_EQ(lines.size(), 101u);
  const auto header = split(lines[0]);
  ASSERT_GE(header.size(), 9u);
  EXPECT_EQ(header[5], "state");
  EXPECT_EQ(header[6], "action");
  EXPECT_EQ(header.back(), "Q[3,1]");
  // the motors are those of the chosen primitive: constant 0.5 whenever action is 1, past the fade
  // (blend 4, at most interval / 2 = 2.5 steps: 3 steps after each choice)
  int constant_rows = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split(lines[i]);
    if (std::stod(f[6]) == 1 && (i - 1) % 5 >= 3) {
      EXPECT_EQ(std::stod(f[3]), 0.5) << lines[i];
      ++constant_rows;
    }
  }
  EXPECT_GT(constant_rows, 5);
  EXPECT_NE(run_offline({"--agent-config", yaml, "--agent", "other", "--world", "tanh", "--csv", csv}), 0);
}
