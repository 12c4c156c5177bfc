// SPDX-License-Identifier: MIT
#include "scene_model.hpp"

#include <gtest/gtest.h>

#include "frame_codec.hpp"
#include "frame_json.hpp"

namespace lpz::viewer {
namespace {

using test::frame_json;

RobotDescription robot(const std::string& id) {
  RobotDescription d;
  d.robot_id = id;
  d.kind = "TwoWheeled";
  d.sim_id = "sim0";
  d.sensor_names = {"x[0]", "x[1]"};
  d.motor_names = {"y[0]", "y[1]"};
  d.pose_interval = 4;
  return d;
}

std::vector<json> parse(const std::vector<std::string>& texts) {
  std::vector<json> out;
  for (const auto& t : texts) out.push_back(json::parse(t));
  return out;
}

TEST(SceneModel, AnnouncesRobotsAndTheirStreamsOnceEach) {
  SceneModel model;
  model.set_robot(robot("r0"));
  uint64_t cursor = 0;
  auto first = parse(model.announcements_since(cursor));
  ASSERT_EQ(first.size(), 4u);  // robot, sensors, motors, pose
  EXPECT_EQ(first[0]["type"], "robot");
  EXPECT_EQ(first[0]["description"]["robot_id"], "r0");
  EXPECT_TRUE(first[0]["geometry"].is_null());
  EXPECT_EQ(first[1]["source"], "sensors:r0");
  EXPECT_EQ(first[1]["names"], json({"x[0]", "x[1]"}));
  EXPECT_TRUE(model.announcements_since(cursor).empty());

  RobotGeometry g;
  g.robot_id = "r0";
  g.body_count = 1;
  g.shapes.push_back(BodyShape{"chassis", ShapeKind::box, {0.2, 0.1, 0.05}, {1, 0, 0, 1}, 0, {}, {0, 0, 0, 1}});
  model.set_robot_geometry(g);
  EXPECT_FALSE(model.has_rays("r0"));
  g.rays.push_back(RaySensor{0, 0, {0, 0, 0}, {1, 0, 0}, 0.5});
  model.set_robot_geometry(g);
  EXPECT_TRUE(model.has_rays("r0")) << "sensors are read for robots with rays";
  auto again = parse(model.announcements_since(cursor));
  ASSERT_EQ(again.size(), 1u);  // only the robot again, now with its geometry
  EXPECT_EQ(again[0]["geometry"]["shapes"][0]["shape"], "box");
}

TEST(SceneModel, FrameHoldsBodyPosesOrTheMainBodyAndOnlyTheNewest) {
  SceneModel model;
  model.set_robot(robot("r0"));
  model.set_robot(robot("r1"));
  uint64_t cursor = 0;
  EXPECT_FALSE(model.frame_since(cursor));

  RobotPose p;
  p.robot_id = "r0";
  p.step = 8;
  p.sim_time = 0.08;
  p.position = {1, 2, 3};
  model.set_robot_pose(p);
  p.step = 12;
  p.position = {4, 5, 6};
  model.set_robot_pose(p);
  BodyPoses b;
  b.owner_id = "r1";
  b.step = 12;
  b.poses = {1, 1, 1, 0, 0, 0, 1, 2, 2, 2, 0, 0, 0, 1};
  model.set_body_poses(b);

  auto frame = frame_json(model, cursor);
  EXPECT_EQ(frame["type"], "frame");
  EXPECT_EQ(frame["step"], 12);
  EXPECT_EQ(frame["bodies"]["r0"], json({4, 5, 6, 0, 0, 0, 1}));
  EXPECT_EQ(frame["bodies"]["r1"].size(), 14u);
  EXPECT_FALSE(model.frame_since(cursor)) << "no news, no frame";
}

TEST(SceneModel, ASimThatRestartsCountsFromZeroAgain) {
  SceneModel model;
  model.set_robot(robot("r0"));
  SensorFrame f;
  f.robot_id = "r0";
  f.step = 500;
  f.values = {0.1, 0.2};
  model.set_sensors(f);
  EXPECT_EQ(model.step(), 500u);
  model.set_robot(robot("r0"));  // the restarted sim announces again
  f.step = 0;
  f.values = {0.3, 0.4};
  model.set_sensors(f);
  uint64_t cursor = 0;
  auto frame = frame_json(model, cursor);
  EXPECT_EQ(frame["step"], 0);
  EXPECT_EQ(frame["sensors"]["r0"], json({0.3f, 0.4f}));  // float32 on the wire
}

TEST(SceneModel, SubscriptionsSelectChannelsByPattern) {
  SceneModel model;
  InternalsDescription a;
  a.agent_id = "sox0";
  a.names = {"C[0,0]", "C[0,1]", "C[1,0]", "C[1,1]", "epsC"};
  model.set_agent(a);
  auto sub = model.subscribe("p1", "internals:sox0", "C[1,*]");
  EXPECT_EQ(sub.channels, (std::vector<std::size_t>{2, 3}));
  EXPECT_FALSE(model.values_since(sub)) << "no sample yet";

  InternalsFrame f;
  f.agent_id = "sox0";
  f.step = 7;
  f.values = {1, 2, 3, 4, 5};
  model.set_internals(f);
  auto values = json::parse(*model.values_since(sub));
  EXPECT_EQ(values["step"], 7);
  EXPECT_EQ(values["id"], "p1");
  EXPECT_EQ(values["values"], json({3, 4}));
  EXPECT_FALSE(model.values_since(sub));

  EXPECT_EQ(model.subscribe("p2", "internals:sox0", "").channels.size(), 5u) << "no pattern: every channel";
}

TEST(SceneModel, UnknownSourceAndBadPatternNameTheProblem) {
  SceneModel model;
  model.set_robot(robot("r0"));
  try {
    model.subscribe("p", "internals:nobody", "C[*]");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown source 'internals:nobody'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sensors:r0"), std::string::npos) << "names the known: " << e.what();
  }
  try {
    model.subscribe("p", "sensors:r0", "nothing[*]");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors:r0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x[0]"), std::string::npos) << "names the channels: " << e.what();
  }
  EXPECT_THROW(model.subscribe("p", "sensors:r0", "x[0"), std::invalid_argument);
}

TEST(SceneModel, StatusTellsWhoDrivesWhichRobot) {
  SceneModel model;
  model.set_robot(robot("r0"));
  uint64_t cursor = 0;
  DriveStatus d;
  d.robot_id = "r0";
  d.agent_id = "sox0";
  d.state = DriveState::driven;
  model.set_drive(d);
  auto status = json::parse(*model.status_since(cursor, false));
  EXPECT_EQ(status["drive"][0]["agent"], "sox0");
  EXPECT_EQ(status["drive"][0]["state"], "driven");
  EXPECT_FALSE(model.status_since(cursor, false));
  EXPECT_TRUE(model.status_since(cursor, true)) << "forced once a second";

  NodeStatus n;
  n.node_id = "sim0";
  n.role = NodeRole::sim;
  n.state = NodeState::running;
  n.step = 100;
  n.rate_hz = 200;
  model.set_node(n);
  status = json::parse(*model.status_since(cursor, false));
  EXPECT_EQ(status["sims"][0]["id"], "sim0");
  EXPECT_DOUBLE_EQ(status["sims"][0]["realtime_factor"].get<double>(), 2.0);
  n.step = 200;
  model.set_node(n);
  EXPECT_FALSE(model.status_since(cursor, false)) << "progress alone waits for the once-a-second status";
}

TEST(SceneModel, KeepsTheLastEventsAndParameters) {
  SceneModel model;
  uint64_t events = 0, announcements = 0;
  for (int i = 0; i < 300; ++i) model.add_event(Event{"sim0", static_cast<uint64_t>(i), 0, "note", "e"});
  auto sent = parse(model.events_since(events));
  ASSERT_EQ(sent.size(), 200u);
  EXPECT_EQ(sent.back()["step"], 299);
  ParameterState p;
  p.owner_id = "sox0";
  p.parameters = {{"epsC", 0.1, 0, 1, "learning rate"}};
  model.set_parameters(p);
  auto params = parse(model.announcements_since(announcements));
  ASSERT_EQ(params.size(), 1u);
  EXPECT_EQ(params[0]["parameters"][0]["name"], "epsC");
  EXPECT_DOUBLE_EQ(params[0]["parameters"][0]["max_value"].get<double>(), 1.0);
}

TEST(SceneModel, InterestCountsSubscriptions) {
  SceneModel model;
  model.add_interest("internals:a", 1);
  model.add_interest("internals:a", 1);
  model.add_interest("internals:a", -1);
  EXPECT_EQ(model.wanted_sources().count("internals:a"), 1u);
  model.add_interest("internals:a", -1);
  EXPECT_TRUE(model.wanted_sources().empty());
}

}  // namespace
}  // namespace lpz::viewer
