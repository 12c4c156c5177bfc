// SPDX-License-Identifier: MIT
#include "replay.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "frame_codec.hpp"
#include "frame_json.hpp"
#include "lpz/log/store.hpp"

namespace lpz::viewer {
namespace {

using test::frame_json;

namespace fs = std::filesystem;

// A recording of robot r0 (2 sensors, 2 motors, a pose every 2nd step) and agent sox0.
// With `drives`, the logger's record of who drove r0: free at step 0, agent first from step 0, a hot swap
// to second at step 40, second lost (killed) at 70, third from 85.
std::string write_recording(const std::string& name, bool with_poses, uint64_t steps = 100, bool drives = false) {
  const auto path = (fs::temp_directory_path() / (name + std::to_string(::getpid()) + ".sqlite")).string();
  fs::remove(path);
  auto store = log::Store::open(path);
  log::RunMetadata meta;
  meta.name = "replay_test";
  meta.config_yaml = "sim:\n  id: sim0\n  robots:\n    - id: r0\n      kind: TwoWheeled\n";
  const auto run = store.begin_run(meta);
  const auto sensors = store.add_source(run, "sensors", "r0", {"x[0]", "x[1]"});
  const auto motors = store.add_source(run, "motors", "r0", {"y[0]", "y[1]"});
  const auto agent = store.add_source(run, "internals", "sox0", {"C[0,0]", "C[0,1]", "epsC"}, {1, "r0"});
  int64_t pose = 0;
  if (with_poses) pose = store.add_source(run, "pose", "r0", RobotPose::channel_names(), {0, "r0"});
  store.add_parameters(run, "sox0", 0, {{"epsC", 0.1, 0, 1, "learning rate"}});
  for (uint64_t k = 0; k < steps; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    store.append(sensors, k, t, {std::sin(t), std::cos(t)});
    store.append(motors, k, t, {0.5, -0.5});
    store.append(agent, k, t, {static_cast<double>(k), 2.0 * static_cast<double>(k), 0.1});
    if (with_poses && k % 2 == 0 && k >= 10) {  // the sim began publishing poses at step 10
      std::vector<double> v(13, 0.0);
      v[0] = static_cast<double>(k) * 0.01;  // px moves with the step
      v[6] = 1;                              // qw
      store.append(pose, k, t, v);
    }
    if (k == 50) {
      store.add_parameter_change(run, "sox0", k, t, "epsC", 0.1, 0.3, "test");
      store.add_event(run, "sim0", k, t, "note", "half way");
    }
  }
  if (drives) {
    store.add_event(run, "r0", 0, 0.0, log::kDriverEvent, "");
    store.add_event(run, "r0", 0, 0.0, log::kDriverEvent, "first");
    store.add_event(run, "r0", 40, 0.4, log::kDriverEvent, "second");
    store.add_event(run, "r0", 70, 0.7, log::kDriverDiedEvent, "second");
    store.add_event(run, "r0", 85, 0.85, log::kDriverEvent, "third");
  }
  store.end_run(run, "2026-01-01T00:00:01Z", "{}");
  return path;
}

TEST(Replay, LoadsRobotsStreamsAndSpan) {
  const auto path = write_recording("replay_load", true);
  const auto rec = Recording::load(path);
  EXPECT_EQ(rec.experiment(), "replay_test");
  EXPECT_EQ(rec.first_step(), 0u);
  EXPECT_EQ(rec.last_step(), 99u);
  EXPECT_NEAR(rec.step_size(), 0.01, 1e-12);
  ASSERT_EQ(rec.robots().size(), 1u);
  EXPECT_EQ(rec.robots()[0].robot_id, "r0");
  EXPECT_EQ(rec.robots()[0].kind, "TwoWheeled") << "from the stored configuration";
  EXPECT_EQ(rec.robots()[0].pose_interval, 2u);
  EXPECT_TRUE(rec.warnings().empty());
  fs::remove(path);
}

TEST(Replay, SeekShowsThePoseAndValuesOfThatStep) {
  const auto path = write_recording("replay_seek", true);
  const auto rec = Recording::load(path);
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  auto sub = model.subscribe("p", "internals:sox0", "C[0,*]");
  uint64_t cursor = 0;
  model.frame_since(cursor);
  model.values_since(sub);

  player.seek(40, Player::Clock::now());
  auto frame = frame_json(model, cursor);
  EXPECT_EQ(frame["step"], 40);
  EXPECT_NEAR(frame["bodies"]["r0"][0].get<double>(), 0.40, 1e-6);  // float32 on the wire
  auto values = json::parse(*model.values_since(sub));
  EXPECT_EQ(values["step"], 40);
  EXPECT_EQ(values["values"], json({40.0, 80.0}));

  player.seek(13, Player::Clock::now());  // backwards; poses every 2nd step: step 12's pose
  frame = frame_json(model, cursor);
  EXPECT_EQ(frame["step"], 13);
  EXPECT_NEAR(frame["bodies"]["r0"][0].get<double>(), 0.12, 1e-6);
  EXPECT_THROW(player.seek(100, Player::Clock::now()), std::invalid_argument);
  fs::remove(path);
}

TEST(Replay, SeekingBackBeforeAStreamBeganForgetsItsSample) {
  const auto path = write_recording("replay_before", true);
  const auto rec = Recording::load(path);
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  uint64_t cursor = 0;
  player.seek(30, Player::Clock::now());
  EXPECT_TRUE(frame_json(model, cursor)["bodies"].contains("r0"));
  player.seek(5, Player::Clock::now());  // poses begin at step 10
  auto frame = frame_json(model, cursor);
  EXPECT_EQ(frame["step"], 5);
  EXPECT_FALSE(frame["bodies"].contains("r0")) << frame.dump();
  fs::remove(path);
}

TEST(Replay, ParametersFollowTheRecordedChanges) {
  const auto path = write_recording("replay_params", true);
  const auto rec = Recording::load(path);
  EXPECT_DOUBLE_EQ(rec.parameters_at(10)[0].parameters[0].value, 0.1);
  EXPECT_DOUBLE_EQ(rec.parameters_at(50)[0].parameters[0].value, 0.3);
  fs::remove(path);
}

TEST(Replay, PlaysAtTheAskedSpeedAndStopsAtTheEnd) {
  const auto path = write_recording("replay_play", true);
  const auto rec = Recording::load(path);
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  const auto t0 = Player::Clock::now();
  player.set_speed(2.0, t0);
  player.play(t0);
  player.tick(t0 + std::chrono::milliseconds(100));  // 0.2 s of recording: 20 steps
  EXPECT_EQ(player.step(), 20u);
  uint64_t events = 0;
  player.tick(t0 + std::chrono::seconds(10));
  EXPECT_EQ(player.step(), 99u);
  EXPECT_FALSE(player.playing());
  EXPECT_EQ(model.events_since(events).size(), 1u) << "the event of step 50 was passed";
  EXPECT_THROW(player.set_speed(0, t0), std::invalid_argument);
  fs::remove(path);
}

TEST(Replay, ARecordingWithoutPosesSaysSoAndStillReplaysValues) {
  const auto path = write_recording("replay_nopose", false);
  const auto rec = Recording::load(path);
  ASSERT_EQ(rec.warnings().size(), 1u);
  EXPECT_NE(rec.warnings()[0].find("no poses"), std::string::npos) << rec.warnings()[0];
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  player.seek(30, Player::Clock::now());
  auto sub = model.subscribe("p", "sensors:r0", "x[*]");
  auto values = json::parse(*model.values_since(sub));
  EXPECT_EQ(values["step"], 30);
  fs::remove(path);
}

// The drive list of the status message, as "robot<-agent(state)" texts.
std::vector<std::string> drives_shown(const SceneModel& model) {
  uint64_t cursor = 0;
  std::vector<std::string> out;
  const auto status = json::parse(*model.status_since(cursor, true));
  for (const auto& d : status["drive"])
    out.push_back(d["robot"].get<std::string>() + "<-" + d["agent"].get<std::string>() + "(" +
                  d["state"].get<std::string>() + ")");
  return out;
}

TEST(Replay, TheHudShowsWhoDroveEachRobotAtTheStepShown) {
  const auto path = write_recording("replay_drive", true, 100, true);
  const auto rec = Recording::load(path);
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  using V = std::vector<std::string>;
  EXPECT_EQ(drives_shown(model), V{"r0<-first(driven)"}) << "step 0: the last change of step 0";
  const auto now = Player::Clock::now();
  player.seek(39, now);
  EXPECT_EQ(drives_shown(model), V{"r0<-first(driven)"});
  player.seek(40, now);
  EXPECT_EQ(drives_shown(model), V{"r0<-second(driven)"}) << "the hot swap's step";
  player.seek(75, now);
  EXPECT_EQ(drives_shown(model), V{"r0<-(lost)"}) << "the driver died at step 70";
  player.seek(99, now);
  EXPECT_EQ(drives_shown(model), V{"r0<-third(driven)"});
  player.seek(60, now);  // backwards
  EXPECT_EQ(drives_shown(model), V{"r0<-second(driven)"});
  ASSERT_EQ(rec.drives_at(84).size(), 1u);
  EXPECT_EQ(rec.drives_at(84)[0].state, DriveState::lost);
  EXPECT_EQ(rec.drives_at(84)[0].step, 70u) << "since the step of the change";
  EXPECT_EQ(rec.drives_at(84)[0].sim_id, "sim0") << "from the stored configuration";
  fs::remove(path);
}

TEST(Replay, ARecordingWithoutDriveChangesListsNoDriver) {
  const auto path = write_recording("replay_nodrive", true);
  const auto rec = Recording::load(path);
  SceneModel model;
  rec.describe(model);
  Player player(rec, model);
  player.seek(50, Player::Clock::now());
  EXPECT_TRUE(drives_shown(model).empty()) << "nothing is made up";
  EXPECT_TRUE(rec.drives_at(99).empty());
  fs::remove(path);
}

TEST(Replay, NotADatabaseIsNamed) {
  const auto path = (fs::temp_directory_path() / "replay_not_a_db.sqlite").string();
  { std::ofstream(path) << "hello"; }
  try {
    Recording::load(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  fs::remove(path);
}

}  // namespace
}  // namespace lpz::viewer
