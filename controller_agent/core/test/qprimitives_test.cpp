// SPDX-License-Identifier: MIT
// Q-learning over primitives: one learning step computed by hand through the controller, the
// state bins and the sensor reward by hand, primitives restored from stored states, determinism
// with a seed, store/restore continuing bit for bit (primitives included), live parameters, and
// the configuration's errors with file:line.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/qprimitives.hpp"
#include "lpz/ctrl/sox.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::agent_entry;
using lpz::ctrl::test::bit_equal;
using lpz::ctrl::test::config_error;

namespace {



// A folder of its own for the stored states a test writes.
class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/lpz_qprim_XXXXXX";
    path_ = mkdtemp(name);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// A Sox that ran 300 steps on the tanh world (n sensors, m = n motors), stored as an agent state file.
std::string stored_sox(const TempDir& dir, const std::string& name, int n, std::uint64_t seed) {
  AgentCore sox(make_controller("sox"), Wiring(WiringConfig{}), seed);
  sox.init(n, n);
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 0.1), y(n), xn(n);
  x(0) = -0.2 * static_cast<double>(seed % 3);
  for (int t = 0; t < 300; ++t) {
    sox.step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  const std::string path = dir.file(name);
  sox.store_file(path);
  return path;
}

// Two constant primitives (+0.5, -0.5): the motors say which one drives.
const char* kTwoConstants = R"(
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 2, eps: 0.5, discount: 0.9, exploration: 0, blend: 0, near: 0.6, penalty: 1, turn: 0}
      primitives:
        - {kind: constant, params: {value: 0.5}}
        - {kind: constant, params: {value: -0.5}}
      q_state: {sensors: [0], thresholds: [0.5]}
      q_reward: {speed: [0], proximity: [1]}
)";

int action_of(const Eigen::VectorXd& y) { return y(0) > 0 ? 0 : 1; }

}  // namespace

TEST(QPrimitives, StateBinsAndSensorRewardByHand) {
  StateBins bins{{{{0, 2}, {0.2, 0.6}}}};  // 3 bins per sensor, 9 states
  EXPECT_EQ(bins.count(), 9);
  Eigen::VectorXd x(3);
  x << 0.1, 0.9, -0.3;  // |x0| bin 0, |x2| bin 1: state 0 + 1 * 3
  EXPECT_EQ(bins.state_of(x), 3);
  x << -0.7, 0, 0.6;  // bin 2, bin 2 (0.6 is the lower edge of the top bin)
  EXPECT_EQ(bins.state_of(x), 2 + 2 * 3);
  bins.groups.push_back({{1}, {0.5}});  // a second group: x1 in 2 bins, the highest digit
  EXPECT_EQ(bins.count(), 18);
  x << 0.1, -0.9, -0.3;
  EXPECT_EQ(bins.state_of(x), 3 + 1 * 9);

  auto core = make_agent_core(agent_entry(R"(
  - id: q
    controller:
      kind: qprimitives
      params: {near: 0.5, penalty: 2, turn: 0.5, proximity: 0.25, stall: 0.5}
      primitives: [{kind: constant}]
      q_state: {sensors: [2], thresholds: [0.5]}
      q_reward: {speed: [0, 1], proximity: [2, 3]}
)"),
                              1);
  core->init(4, 2);
  const auto& q = static_cast<const QPrimitives&>(core->controller());
  Eigen::VectorXd s(4), y(2);
  y << 0.9, 0.9;  // the motors of the step before: the wheels lag by 0.1 and 0.5
  s << 0.8, 0.4, 0.1, -0.3;  // v = 0.6, spread (0.8 - 0.4) / 2 = 0.2, p = 0.3, stall (0.1 + 0.5) / 2
  EXPECT_DOUBLE_EQ(q.sensor_reward(s, y), 0.6 - 0.5 * 0.2 - 0.25 * 0.3 - 0.5 * 0.3);
  s << 0.8, 0.4, 0.1, -0.51;  // closer than near: the penalty alone
  EXPECT_DOUBLE_EQ(q.sensor_reward(s, y), -2.0);
}

// Every second step a choice; the reward of an interval is the mean of its steps' rewards (the
// sensors after the choice); each choice learns the transition before the last one.
TEST(QPrimitives, LearningStepsByHandThroughTheController) {
  auto core = make_agent_core(agent_entry(kTwoConstants), 1);
  core->init(2, 1);
  auto& q = static_cast<QPrimitives&>(core->controller());
  // sensors per step: x0 (state: |x0| >= 0.5 -> 1) and x1 (proximity)
  const double xs[][2] = {{0.1, 0}, {0.3, 0}, {0.7, 0}, {0.2, 0.9}, {0.9, 0}, {0.4, 0}, {0.6, 0}};
  std::vector<int> actions, states;
  Eigen::VectorXd x(2), y(1);
  for (int t = 0; t < 7; ++t) {
    x << xs[t][0], xs[t][1];
    core->step(x, y);
    if (t % 2 == 0) {
      actions.push_back(action_of(y));
      states.push_back(std::abs(x(0)) >= 0.5 ? 1 : 0);
      EXPECT_EQ(q.chosen(), actions.back());
      EXPECT_EQ(q.state(), states.back());
    }
    EXPECT_EQ(action_of(y), actions.back()) << "the primitive holds between choices, step " << t;
  }
  // interval rewards: (x1 + x2) / 2, then (-1 [proximity 0.9 > near] + x4) / 2, then (x5 + x6) / 2
  const double R0 = (0.3 + 0.7) / 2, R1 = (-1 + 0.9) / 2;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2, 2);
  // choice at t = 4 learns (s0, a0, R0) -> s1; the choice at t = 6 learns (s1, a1, R1) -> s2
  Q(states[0], actions[0]) += 0.5 * (R0 + 0.9 * Q.row(states[1]).maxCoeff() - Q(states[0], actions[0]));
  Q(states[1], actions[1]) += 0.5 * (R1 + 0.9 * Q.row(states[2]).maxCoeff() - Q(states[1], actions[1]));
  EXPECT_TRUE(bit_equal(q.Q(), Q)) << q.Q() << "\n--\n" << Q;
  EXPECT_NE(q.Q().norm(), 0.0);
  // the internals: state, action, step reward, interval reward, then Q row-major
  const auto names = core->internal_names();
  ASSERT_GE(names.size(), 8u);
  EXPECT_EQ(names[0], "state");
  EXPECT_EQ(names[1], "action");
  EXPECT_EQ(names[2], "reward");
  EXPECT_EQ(names[3], "interval_reward");
  EXPECT_EQ(names[4], "Q[0,0]");
  Eigen::VectorXd in;
  core->internals(in);
  EXPECT_EQ(in(0), states[3]);
  EXPECT_EQ(in(1), actions[3]);
  EXPECT_DOUBLE_EQ(in(2), 0.6);
  EXPECT_DOUBLE_EQ(in(3), (0.4 + 0.6) / 2);
  EXPECT_EQ(in(5), Q(0, 1));
}

TEST(QPrimitives, BlendsIntoANewPrimitive) {
  auto core = make_agent_core(agent_entry(R"(
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 10, exploration: 1, blend: 4}
      primitives:
        - {kind: constant, params: {value: 0.8}}
        - {kind: constant, params: {value: -0.8}}
      q_state: {sensors: [0], thresholds: []}
      q_reward: {speed: [0]}
)"),
                              3);
  core->init(1, 1);
  const auto& q = static_cast<const QPrimitives&>(core->controller());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1), y(1);
  int switches = 0, previous = -1;
  for (int t = 0; t < 400; ++t) {
    core->step(x, y);
    const int since = t % 10;
    const double target = q.chosen() == 0 ? 0.8 : -0.8;
    if (since == 0 && previous >= 0 && previous != q.chosen()) ++switches;
    if (previous >= 0 && previous != q.chosen() && since < 4)
      EXPECT_NEAR(y(0), -target * (1 - since / 4.0) + target * since / 4.0, 1e-12) << t;
    else
      EXPECT_EQ(y(0), target) << t;
    if (since == 9) previous = q.chosen();
  }
  EXPECT_GT(switches, 5) << "exploration 1 switches often";
}

TEST(QPrimitives, RestoresStoredControllersAsPrimitives) {
  TempDir dir;
  const std::string a = stored_sox(dir, "a.ctrl", 2, 1), b = stored_sox(dir, "b.ctrl", 2, 2);
  auto core = make_agent_core(agent_entry(R"(
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 5}
      primitives:
        - {state: )" + a + R"(, params: {epsC: 0, epsA: 0}}
        - {state: )" + b + R"(, params: {epsC: 0.05}}
      q_state: {sensors: [0], thresholds: [0.5]}
      q_reward: {speed: [0, 1]}
)"),
                              1);
  core->init(2, 2);
  const auto& q = static_cast<const QPrimitives&>(core->controller());
  // the primitive is the stored Sox with the override applied
  Sox reference;
  Drand48 rng;
  reference.init(2, 2, rng);
  std::ifstream in(a);
  reference.restore(in);
  EXPECT_EQ(q.primitive(0).get("epsC"), 0.0);
  EXPECT_EQ(q.primitive(0).get("epsA"), 0.0);
  EXPECT_EQ(q.primitive(1).get("epsC"), 0.05);
  EXPECT_EQ(q.primitive(1).get("epsA"), reference.get("epsA"));
  EXPECT_EQ(test::block(q.primitive(0), "C["), test::block(reference, "C["));
  // driving changes the primitives' states (buffers, counters) ...
  reference.set("epsC", 0);
  reference.set("epsA", 0);
  std::stringstream s0;
  reference.store(s0);
  Eigen::VectorXd x(2), y(2);
  x << 0.2, -0.1;
  for (int t = 0; t < 60; ++t) core->step(x, y);
  std::stringstream s1;
  q.primitive(0).store(s1);
  EXPECT_NE(s1.str(), s0.str());
  // ... and a new init returns them to their stored states, overrides included
  core->init(2, 2);
  std::stringstream s2;
  q.primitive(0).store(s2);
  EXPECT_EQ(s2.str(), s0.str());
}

TEST(QPrimitives, SameSeedSameRunOtherSeedOtherChoices) {
  const std::string entry = R"(
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 4, exploration: 0.3, eligibility: 3}
      primitives:
        - {kind: sine, params: {period: 20}}
        - {kind: constant, params: {value: 0.7}}
        - {kind: babbling, params: {amplitude: 0.5}}
      q_state: {sensors: [0, 1], thresholds: [0.3, 0.6]}
      q_reward: {speed: [0], proximity: [1]}
    wiring: {noise: colored, strength: 0.05}
)";
  auto run = [&](std::uint64_t seed) {
    auto core = make_agent_core(agent_entry(entry), seed);
    core->init(2, 2);
    TanhWorld world;
    Eigen::VectorXd x = test::x0_2d(), y(2), xn(2), in;
    std::vector<double> trace;
    for (int t = 0; t < 800; ++t) {
      core->step(x, y);
      core->internals(in);
      trace.push_back(y(0));
      trace.push_back(in(1));  // the chosen primitive
      world.advance(x, y, xn);
      x = xn;
    }
    return trace;
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(QPrimitives, StoreRestoreContinuesBitForBit) {
  TempDir dir;
  const std::string sox = stored_sox(dir, "s.ctrl", 2, 4);
  const std::string entry = R"(
  - id: q
    controller:
      kind: qprimitives
      params: {interval: 3, exploration: 0.2, eligibility: 2, blend: 2}
      primitives:
        - {state: )" + sox + R"(}
        - {kind: sine, params: {period: 30}}
        - {kind: babbling}
      q_state: {sensors: [0, 1], thresholds: [0.2, 0.5]}
      q_reward: {speed: [0], proximity: [1]}
    wiring: {noise: colored, strength: 0.05}
)";
  auto a = make_agent_core(agent_entry(entry), 7), b = make_agent_core(agent_entry(entry), 99);
  a->init(2, 2);
  b->init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = test::x0_2d(), y(2), xn(2), yb(2), ia, ib;
  for (int t = 0; t < 500; ++t) {
    a->step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  std::stringstream state;
  a->store(state);
  EXPECT_NE(state.str().find("child primitive[0]"), std::string::npos);
  b->restore(state);
  Eigen::VectorXd xb = x;
  for (int t = 0; t < 500; ++t) {
    a->step(x, y);
    b->step(xb, yb);
    ASSERT_TRUE(bit_equal(y, yb)) << "step " << t;
    world.advance(x, y, xn);
    x = xn;
    xb = xn;
  }
  a->internals(ia);
  b->internals(ib);
  EXPECT_TRUE(bit_equal(ia, ib));
  const auto& q = static_cast<const QPrimitives&>(a->controller());
  EXPECT_NE(q.Q().norm(), 0.0) << "the table learned something";

  // a broken primitive state inside the file: nothing changes
  std::stringstream good;
  a->store(good);
  std::string text = good.str();
  const auto at = text.find("kind sine");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 9, "kind sino");
  std::stringstream broken(text);
  std::stringstream before;
  b->store(before);
  try {
    b->restore(broken);
    ADD_FAILURE() << "a broken child state must fail";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("primitive[1]"), std::string::npos) << e.what();
  }
  std::stringstream after;
  b->store(after);
  EXPECT_EQ(before.str(), after.str());
}

TEST(QPrimitives, ParametersAreLive) {
  auto core = make_agent_core(agent_entry(kTwoConstants), 1);
  core->init(2, 1);
  Eigen::VectorXd x(2), y(1);
  x << 0.9, 0;
  for (int t = 0; t < 40; ++t) core->step(x, y);  // constant 0 pays 0.9 per step: it wins
  const auto& q = static_cast<const QPrimitives&>(core->controller());
  EXPECT_GT(q.Q()(1, 0), q.Q()(1, 1));
  core->set("eps", 0);
  const Eigen::MatrixXd frozen = q.Q();
  for (int t = 0; t < 40; ++t) core->step(x, y);
  EXPECT_EQ(q.Q(), frozen) << "eps 0: no learning";
  core->set("exploration", 1);
  int other = 0;
  for (int t = 0; t < 400; ++t) {
    core->step(x, y);
    other += action_of(y) == 1;
  }
  EXPECT_GT(other, 100) << "exploration 1: both primitives";
  core->set("interval", 7);
  EXPECT_EQ(core->get("interval"), 7);
  EXPECT_THROW(core->set("interval", 0), std::out_of_range);
}

TEST(QPrimitives, ConfigurationErrorsNameFileLineAndKey) {
  TempDir dir;
  const std::string sox2 = stored_sox(dir, "two.ctrl", 2, 1), sox3 = stored_sox(dir, "three.ctrl", 3, 1);
  auto entry = [](const std::string& primitives, const std::string& rest = "      q_state: {sensors: [0], thresholds: [0.5]}\n      q_reward: {speed: [0]}\n") {
    return "  - id: q\n    controller:\n      kind: qprimitives\n      primitives:\n" + primitives + rest;
  };
  std::string e = config_error(entry("        - {state: /nonexistent/x.ctrl}\n"));
  EXPECT_NE(e.find("test.yaml:6: agents[0].controller.primitives[0].state: file not found"), std::string::npos) << e;
  e = config_error(entry("        - {state: " + sox2 + "}\n        - {state: " + sox3 + "}\n"));
  EXPECT_NE(e.find("test.yaml:7: agents[0].controller.primitives[1].state"), std::string::npos) << e;
  EXPECT_NE(e.find("3 sensors x 3 motors"), std::string::npos) << e;
  e = config_error(entry("        - {state: " + sox2 + ", kind: sine}\n"));
  EXPECT_NE(e.find("holds a 'sox' controller"), std::string::npos) << e;
  e = config_error(entry("        - {state: " + sox2 + ", params: {epsX: 1}}\n"));
  EXPECT_NE(e.find("primitives[0].params.epsX: unknown parameter of controller 'sox'"), std::string::npos) << e;
  e = config_error(entry("        - {kind: constant, parms: {}}\n"));
  EXPECT_NE(e.find("parms"), std::string::npos) << e;
  e = config_error(entry("        - {}\n"));
  EXPECT_NE(e.find("needs 'state'"), std::string::npos) << e;
  e = config_error(entry("        - {kind: constant}\n", "      q_reward: {speed: [0]}\n"));
  EXPECT_NE(e.find("q_state"), std::string::npos) << e;
  e = config_error(entry("        - {kind: constant}\n", "      q_state: {sensors: [0], thresholds: [0.5, 0.2]}\n      q_reward: {speed: [0]}\n"));
  EXPECT_NE(e.find("ascending"), std::string::npos) << e;
  e = config_error(entry("        - {kind: constant}\n", "      q_state: {sensors: [0], thresholds: [0.5]}\n"));
  EXPECT_NE(e.find("learns from a reward"), std::string::npos) << e;
  e = config_error("  - id: q\n    controller: {kind: sox, primitives: []}\n");
  EXPECT_NE(e.find("only for controller kind 'qprimitives'"), std::string::npos) << e;
  // a text file that is no stored state
  const std::string junk = dir.file("junk.ctrl");
  std::ofstream(junk) << "hello\n";
  e = config_error(entry("        - {state: " + junk + "}\n"));
  EXPECT_NE(e.find("is not a stored controller state"), std::string::npos) << e;

  // stored for 2 x 2, the robot gives 4 x 2: init names the primitive's file:line
  auto core = make_agent_core(agent_entry(entry("        - {kind: constant}\n        - {state: " + sox2 + "}\n")), 1);
  try {
    core->init(4, 2);
    ADD_FAILURE() << "init must refuse the stored state of other dimensions";
  } catch (const std::invalid_argument& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("test.yaml:7: agents[0].controller.primitives[1]"), std::string::npos) << m;
    EXPECT_NE(m.find("2 sensors x 2 motors, the robot's controller has 4 x 2"), std::string::npos) << m;
  }
  // a state sensor the robot does not have
  auto other = make_agent_core(agent_entry(entry("        - {kind: constant}\n", "      q_state: {sensors: [5], thresholds: [0.5]}\n      q_reward: {speed: [0]}\n")), 1);
  EXPECT_THROW(other->init(2, 2), std::invalid_argument);
}

// The contract with the competing experts: {state: experts.ctrl, params: {play: k}} is expert k
// replayed alone, here bit for bit as an Experts restored by hand and set to play k. The stored
// file has 3 experts (a parameter applied at init): the loader sizes the controller by it.
TEST(QPrimitives, AStoredExpertsControllerReplaysOneExpert) {
  TempDir dir;
  const std::string path = dir.file("experts.ctrl");
  {
    AgentCore trainer(make_controller("experts"), Wiring(WiringConfig{}), 3);
    trainer.set("experts", 3);
    trainer.init(2, 2);
    TanhWorld world;
    Eigen::VectorXd x = test::x0_2d(), y(2), xn(2);
    for (int t = 0; t < 400; ++t) {
      trainer.step(x, y);
      world.advance(x, y, xn);
      x = xn;
    }
    trainer.store_file(path);
  }
  auto core = make_agent_core(agent_entry(R"(
  - id: q
    controller:
      kind: qprimitives
      params: {exploration: 0}
      primitives: [{state: )" + path + R"(, params: {play: 1}}]
      q_state: {sensors: [0], thresholds: [0.5]}
      q_reward: {speed: [0]}
)"),
                              1);
  core->init(2, 2);
  auto reference = make_controller("experts");
  reference->set("experts", 3);
  Drand48 rng;
  reference->init(2, 2, rng);
  std::ifstream in(path);
  reference->restore(in);
  reference->set("play", 1);
  TanhWorld world;
  Eigen::VectorXd x = test::x0_2d(), y(2), y_ref(2), xn(2);
  for (int t = 0; t < 100; ++t) {
    core->step(x, y);
    reference->step(x, y_ref);
    ASSERT_TRUE(bit_equal(y, y_ref)) << "step " << t;
    world.advance(x, y, xn);
    x = xn;
  }
  EXPECT_EQ(static_cast<const QPrimitives&>(core->controller()).primitive(0).get("experts"), 3);
}
