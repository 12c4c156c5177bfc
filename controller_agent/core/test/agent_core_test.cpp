// SPDX-License-Identifier: MIT
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/sox.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::agent_entry;
using lpz::ctrl::test::bit_equal;
using lpz::ctrl::test::config_error;
using lpz::ctrl::test::x0_2d;

namespace {

// A controller that turns its state non-finite at a chosen step.
class PoisonController final : public Controller {
 public:
  explicit PoisonController(int poison_at) : poison_at_(poison_at) {
    state_vector("w", &w_, true);
    state_counter("t", &t_);
  }
  const char* kind() const override { return "poison"; }

 protected:
  void on_init(Drand48&) override {
    w_ = Eigen::VectorXd::Constant(m_, 0.5);
    t_ = 0;
  }
  void on_step(const Eigen::VectorXd&, Eigen::VectorXd& y) override {
    if (++t_ == poison_at_) w_(0) = std::numeric_limits<double>::quiet_NaN();
    y = w_;
  }

 private:
  int poison_at_;
  Eigen::VectorXd w_;
  std::int64_t t_ = 0;
};


const char* kSoxEntry = R"(  - id: sox0
    robot: sc0
    controller:
      kind: sox
      params: {epsC: 0.2, epsA: 0.1}
    wiring:
      kind: one_to_one
      noise: colored
      strength: 0.05
      tau: 0.1
    internals_interval: 2
)";

}  // namespace

TEST(AgentCore, NonFiniteStateResetsReportsAndZeroesTheMotors) {
  AgentCore agent(std::make_unique<PoisonController>(3), Wiring(), 1);
  std::vector<std::string> events;
  agent.on_event = [&](const std::string& e) { events.push_back(e); };
  agent.init(2, 2);
  Eigen::VectorXd y;
  for (int t = 1; t <= 5; ++t) {
    agent.step(x0_2d(), y);
    ASSERT_TRUE(y.allFinite()) << "step " << t;
    if (t == 3) {
      EXPECT_EQ(y, Eigen::VectorXd::Zero(2));
    } else {
      EXPECT_EQ(y, Eigen::VectorXd::Constant(2, 0.5));
    }
  }
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("non-finite"), std::string::npos);
  EXPECT_EQ(agent.resets(), 1);
}

TEST(AgentCore, NonFiniteSensorsNeverReachTheController) {
  AgentCore agent(make_controller("sox"), Wiring(), 1);
  int events = 0;
  agent.on_event = [&](const std::string&) { ++events; };
  agent.init(2, 2);
  Eigen::VectorXd x = x0_2d(), y;
  x(1) = std::numeric_limits<double>::infinity();
  agent.step(x, y);
  EXPECT_EQ(y, Eigen::VectorXd::Zero(2));
  EXPECT_EQ(events, 1);
  EXPECT_TRUE(agent.controller().state_finite());
}

TEST(AgentCore, RejectsDimensionMismatch) {
  AgentCore agent(make_controller("sox"), Wiring(), 1);
  agent.init(2, 2);
  Eigen::VectorXd y;
  EXPECT_THROW(agent.step(Eigen::VectorXd::Zero(3), y), std::invalid_argument);
}

TEST(AgentCore, StepIsWiringWithNoiseThenControllerThenWiringBack) {
  // The agent's controller gets x + colored noise drawn from drand48(seed); Sox draws nothing
  // at init, so the very first draws are the noise of step 1.
  WiringConfig wc;
  wc.noise = NoiseKind::colored;
  wc.strength = 0.05;
  wc.tau = 0.1;
  AgentCore agent(make_controller("sox"), Wiring(wc), 1234);
  agent.init(2, 2);
  Sox shadow;
  Drand48 unused(0);
  shadow.init(2, 2, unused);
  ::srand48(1234);
  double m[2] = {0, 0};
  TanhWorld world;
  Eigen::VectorXd x = x0_2d(), y, ys(2), xn(2), xs(2);
  for (int t = 0; t < 300; ++t) {
    agent.step(x, y);
    for (int i = 0; i < 2; ++i) {
      m[i] = m[i] + ((std::sqrt(0.1) * (2 * ::drand48() - 1)) * 0.05 - 0.1 * m[i]);
      xs(i) = x(i) + m[i];
    }
    shadow.step(xs, ys);
    ASSERT_TRUE(bit_equal(y, ys)) << "step " << t;
    world.advance(x, y, xn);  // the world advances from its noise-free state
    x = xn;
  }
}

TEST(AgentCore, ParametersAreTheControllersPlusTheWirings) {
  AgentCore agent(make_controller("sox"), Wiring(), 1);
  agent.init(2, 2);
  const auto params = agent.parameters();
  EXPECT_EQ(params.front().name, "epsC");
  EXPECT_EQ(params[params.size() - 2].name, "noise");
  agent.set("noise", 0.1);
  EXPECT_EQ(agent.get("noise"), 0.1);
  agent.set("epsA", 0.3);
  EXPECT_EQ(agent.controller().get("epsA"), 0.3);
  try {
    agent.set("bogus", 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("epsC"), std::string::npos) << e.what();
  }
}

TEST(AgentCore, InternalsAppendTheColoredNoiseState) {
  WiringConfig wc;
  wc.noise = NoiseKind::colored;
  wc.strength = 0.05;
  AgentCore agent(make_controller("sox"), Wiring(wc), 1);
  agent.init(2, 2);
  const auto names = agent.internal_names();
  EXPECT_EQ(names.front(), "A[0,0]");
  EXPECT_EQ(names.back(), "noise[1]");
  Eigen::VectorXd y, v;
  agent.step(x0_2d(), y);
  agent.internals(v);
  ASSERT_EQ(v.size(), static_cast<Eigen::Index>(names.size()));
  EXPECT_NEAR(v(v.size() - 2), agent.controller_sensors()(0) - 0.1, 1e-16);
  EXPECT_NE(v(v.size() - 2), 0.0);
}

TEST(AgentCore, StoreRestoreContinuesIdenticallyWithNoise) {
  auto make = [] {
    return make_agent_core(agent_entry(kSoxEntry), 77);
  };
  auto a = make(), b = make();
  a->init(2, 2);
  b->init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = x0_2d(), y, xn(2);
  for (int t = 0; t < 300; ++t) {
    a->step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  std::stringstream f;
  a->store(f);
  b->restore(f);
  Eigen::VectorXd xb = x, yb, xbn(2);
  for (int t = 0; t < 300; ++t) {
    a->step(x, y);
    b->step(xb, yb);
    ASSERT_TRUE(bit_equal(y, yb)) << "step " << t;
    world.advance(x, y, xn);
    world.advance(xb, yb, xbn);
    x = xn;
    xb = xbn;
  }
}

// The shell sends the motors between act() and finish_step(): every kind must give exactly
// what step() gives, motors and internals, with noise and learning.
TEST(AgentCore, ActThenFinishStepIsBitIdenticalToStep) {
  for (const char* kind : {"sox", "sos", "invertmotornstep", "dep", "sine", "experts"}) {
    const std::string entry = std::string("  - id: a0\n    controller: {kind: ") + kind +
                              "}\n    wiring: {kind: one_to_one, noise: colored, strength: 0.05, tau: 0.1}\n";
    auto a = make_agent_core(agent_entry(entry), 9), b = make_agent_core(agent_entry(entry), 9);
    a->init(2, 2);
    b->init(2, 2);
    TanhWorld world;
    Eigen::VectorXd xa = x0_2d(), xb = x0_2d(), ya, yb, next(2), ia, ib;
    for (int t = 0; t < 2000; ++t) {
      a->step(xa, ya);
      b->act(xb, yb);
      ASSERT_TRUE(bit_equal(ya, yb)) << kind << " motors, step " << t;
      b->finish_step();
      a->internals(ia);
      b->internals(ib);
      ASSERT_TRUE(bit_equal(ia, ib)) << kind << " internals, step " << t;
      world.advance(xa, ya, next);
      xa = next;
      world.advance(xb, yb, next);
      xb = next;
    }
    EXPECT_GT(ya.cwiseAbs().maxCoeff(), 0.01) << kind << " moves";
  }
}

// A stored state plus the configuration's parameters: the parameters win over the file's (a frozen
// Sox is {state: file, params: {epsC: 0, epsA: 0}}).
TEST(AgentCore, ConfiguredParametersOverrideTheStateFile) {
  auto trainer = make_agent_core(agent_entry(kSoxEntry), 3);
  trainer->init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = x0_2d(), y, next(2);
  for (int t = 0; t < 300; ++t) {
    trainer->step(x, y);
    world.advance(x, y, next);
    x = next;
  }
  const std::string path = ::testing::TempDir() + "agent_override.state";
  trainer->store_file(path);
  auto frozen = make_agent_core(agent_entry("  - id: f\n    controller: {kind: sox, state: " + path +
                                            ", params: {epsC: 0, epsA: 0}}\n"),
                                1);
  auto plain = make_agent_core(agent_entry("  - id: p\n    controller: {kind: sox, state: " + path + "}\n"), 1);
  frozen->init(2, 2);
  plain->init(2, 2);
  EXPECT_EQ(frozen->get("epsC"), 0);
  EXPECT_EQ(frozen->get("epsA"), 0);
  EXPECT_EQ(plain->get("epsC"), 0.2) << "without params: the file's";
  const auto& sox = dynamic_cast<const Sox&>(frozen->controller());
  const Eigen::MatrixXd c0 = sox.C(), a0 = sox.A();
  for (int t = 0; t < 200; ++t) {
    frozen->step(x, y);
    world.advance(x, y, next);
    x = next;
  }
  EXPECT_TRUE(bit_equal(sox.C(), c0) && bit_equal(sox.A(), a0)) << "a frozen Sox learns nothing";
}

// Sox learns in finish_step(): act() alone leaves the learned state as it was.
TEST(AgentCore, SoxLearnsInFinishStep) {
  auto agent = make_agent_core(agent_entry(kSoxEntry), 3);
  agent->init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = x0_2d(), y, next(2), before, after_act, after_finish;
  for (int t = 0; t < 50; ++t) {
    agent->step(x, y);
    world.advance(x, y, next);
    x = next;
  }
  agent->internals(before);
  agent->act(x, y);
  agent->internals(after_act);
  agent->finish_step();
  agent->internals(after_finish);
  const auto names = agent->internal_names();
  const auto c00 = std::find(names.begin(), names.end(), "C[0,0]") - names.begin();
  EXPECT_EQ(after_act(c00), before(c00)) << "act() must not learn";
  EXPECT_NE(after_finish(c00), before(c00)) << "finish_step() learns";
}

// A controller whose learning (finish_step) turns its state non-finite at a chosen step.
class PoisonLearner final : public Controller {
 public:
  explicit PoisonLearner(int poison_at) : poison_at_(poison_at) {
    state_vector("w", &w_, true);
    state_counter("t", &t_);
  }
  const char* kind() const override { return "poison_learner"; }

 protected:
  void on_init(Drand48&) override {
    w_ = Eigen::VectorXd::Constant(m_, 0.5);
    t_ = 0;
  }
  void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) override {
    on_act(x, y);
    on_finish_step();
  }
  void on_act(const Eigen::VectorXd&, Eigen::VectorXd& y) override { y = w_; }
  void on_finish_step() override {
    if (++t_ == poison_at_) w_(0) = std::numeric_limits<double>::quiet_NaN();
  }

 private:
  int poison_at_;
  Eigen::VectorXd w_;
  std::int64_t t_ = 0;
};

// A state that turns non-finite while learning is reset in finish_step(), reported once; the
// motors already sent were finite, the next ones come from the reset state.
TEST(AgentCore, NonFiniteLearningIsResetInFinishStep) {
  AgentCore agent(std::make_unique<PoisonLearner>(3), Wiring(), 1);
  std::vector<std::string> events;
  agent.on_event = [&](const std::string& e) { events.push_back(e); };
  agent.init(2, 2);
  Eigen::VectorXd y;
  for (int t = 1; t <= 5; ++t) {
    agent.act(x0_2d(), y);
    EXPECT_EQ(y, Eigen::VectorXd::Constant(2, 0.5)) << "step " << t;
    agent.finish_step();
    EXPECT_TRUE(agent.controller().state_finite()) << "step " << t;
  }
  EXPECT_EQ(agent.resets(), 1);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("non-finite while learning at step 3"), std::string::npos) << events[0];
}

TEST(MakeAgentCore, ReadsTheExperimentEntry) {
  auto agent = make_agent_core(agent_entry(kSoxEntry), 5);
  EXPECT_STREQ(agent->controller().kind(), "sox");
  EXPECT_EQ(agent->controller().get("epsC"), 0.2);
  EXPECT_EQ(agent->wiring().config().noise, NoiseKind::colored);
  EXPECT_EQ(agent->wiring().config().tau, 0.1);
  EXPECT_EQ(agent->internals_interval, 2);
  EXPECT_EQ(agent->seed(), 5u);
}

namespace {
}  // namespace

TEST(MakeAgentCore, UnknownParameterNamesFileLineKeyAndTheKnownNames) {
  const std::string msg = config_error("  - id: a\n    controller:\n      kind: sox\n      params: {epsc: 0.1}\n");
  EXPECT_NE(msg.find("test.yaml:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("epsc"), std::string::npos) << msg;
  EXPECT_NE(msg.find("epsC"), std::string::npos) << msg;
}

TEST(MakeAgentCore, OutOfRangeNamesTheRange) {
  const std::string msg = config_error("  - id: a\n    controller:\n      kind: sox\n      params:\n        epsA: 9\n");
  EXPECT_NE(msg.find("test.yaml:6"), std::string::npos) << msg;
  EXPECT_NE(msg.find("epsA"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[0, 5]"), std::string::npos) << msg;
}

TEST(MakeAgentCore, UnknownKindListsTheKinds) {
  const std::string msg = config_error("  - id: a\n    controller:\n      kind: soxx\n");
  EXPECT_NE(msg.find("soxx"), std::string::npos) << msg;
  EXPECT_NE(msg.find("sox, "), std::string::npos) << msg;
  const std::string noise = config_error("  - id: a\n    controller: {kind: sox}\n    wiring: {noise: pink}\n");
  EXPECT_NE(noise.find("colored"), std::string::npos) << noise;
  const std::string typo = config_error("  - id: a\n    controller: {kind: sox}\n    wiring: {strenght: 1}\n");
  EXPECT_NE(typo.find("strenght"), std::string::npos) << typo;
}
