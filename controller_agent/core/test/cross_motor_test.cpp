// SPDX-License-Identifier: MIT
// Cross-motor teaching: the mixing of delayed outputs, InvertMotorNStep's teaching step by hand,
// the agent passing the signal to the controller, determinism, store/restore, configuration errors.
#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/cross_motor.hpp"
#include "lpz/ctrl/invertmotornstep.hpp"
#include "lpz/ctrl/sox.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::agent_entry;
using lpz::ctrl::test::bit_equal;
using lpz::ctrl::test::config_error;

namespace {

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double e : v) out(i++) = e;
  return out;
}



}  // namespace

TEST(CrossMotorTeaching, MixesDelayedOutputsOfOtherMotors) {
  // motor 0 <- mean(0.5 y1(t-2), y2(t)); motor 1 no links; motor 2 <- -y0(t-1)
  CrossMotorTeaching cmc({{0, 1, 2, 0.5, ""}, {0, 2, 0, 1.0, ""}, {2, 0, 1, -1.0, ""}}, {}, 0.0);
  cmc.init(3);
  EXPECT_EQ(cmc.max_delay(), 2);
  Eigen::VectorXd teach = vec({9, 9, 9});
  cmc.record(vec({0.1, 0.2, 0.3}));  // t-2
  cmc.record(vec({0.4, 0.5, 0.6}));  // t-1
  EXPECT_FALSE(cmc.compute(teach)) << "history shorter than the longest delay";
  EXPECT_EQ(teach(0), 9);
  cmc.record(vec({0.7, 0.8, 0.9}));  // t
  ASSERT_TRUE(cmc.compute(teach));
  EXPECT_DOUBLE_EQ(teach(0), (0.5 * 0.2 + 0.9) / 2);
  EXPECT_DOUBLE_EQ(teach(1), 0.8) << "no links: taught its own output (no pull)";
  EXPECT_DOUBLE_EQ(teach(2), -0.4);
  cmc.record(vec({-0.1, -0.2, -0.3}));  // the ring moves on
  ASSERT_TRUE(cmc.compute(teach));
  EXPECT_DOUBLE_EQ(teach(0), (0.5 * 0.5 - 0.3) / 2);
  EXPECT_DOUBLE_EQ(teach(2), -0.7);
}

TEST(CrossMotorTeaching, BelowThresholdTeachesTheOwnOutput) {
  CrossMotorTeaching cmc({{0, 1, 0, 1.0, ""}}, {}, 0.4);
  cmc.init(2);
  Eigen::VectorXd teach;
  cmc.record(vec({0.7, 0.3}));
  ASSERT_TRUE(cmc.compute(teach));
  EXPECT_DOUBLE_EQ(teach(0), 0.7);
  cmc.record(vec({0.7, -0.5}));
  ASSERT_TRUE(cmc.compute(teach));
  EXPECT_DOUBLE_EQ(teach(0), -0.5);
}

TEST(CrossMotorTeaching, ChainLinksEachMotorToItsNeighbour) {
  CrossMotorTeaching open({}, {{1, 3, 1.0, false, ""}}, 0.0);
  open.init(4);
  ASSERT_EQ(open.links().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(open.links()[i].to, i);
    EXPECT_EQ(open.links()[i].from, i + 1);
    EXPECT_EQ(open.links()[i].delay, 3);
  }
  CrossMotorTeaching ring({}, {{-1, 2, 1.0, true, ""}}, 0.0);
  ring.init(4);
  ASSERT_EQ(ring.links().size(), 4u);
  EXPECT_EQ(ring.links()[0].from, 3);
  EXPECT_EQ(ring.links()[3].from, 2);
}

TEST(CrossMotorTeaching, RejectsMotorsOutsideTheRobotNamingTheLink) {
  CrossMotorTeaching cmc({{0, 5, 1, 1.0, "exp.yaml:9: links[0]: "}}, {}, 0.0);
  try {
    cmc.init(4);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("exp.yaml:9"), std::string::npos) << msg;
    EXPECT_NE(msg.find("motor 5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("4 motors"), std::string::npos) << msg;
  }
}

// The teaching term of InvertMotorNStep computed by hand for n = m = 1 (docs/controllers.md,
// "Cross-motor teaching"): two identical controllers, one taught; the difference of their C and H
// after one learning step is the teaching term (no clipping: squashsize 1, small rates).
TEST(InvertMotorNStepTeaching, OneLearningStepMatchesTheHandComputedTerm) {
  InvertMotorNStep plain, taught;
  Drand48 r1(3), r2(3);
  for (InvertMotorNStep* c : {&plain, &taught}) {
    c->set("squashsize", 1);
    c->set("epsC", 0.01);
    c->set("epsA", 0.01);
    c->set("noiseB", 0);
    c->set("teacher", 2);
    c->set("buffersize", 12);
  }
  plain.init(1, 1, r1);
  taught.init(1, 1, r2);
  TanhWorld world;
  Eigen::VectorXd x = vec({0.3}), y(1), y2(1), xn(1), x_prev, y_prev;
  for (int t = 0; t < 20; ++t) {
    x_prev = x;
    plain.step(x, y);
    taught.step(x, y2);
    ASSERT_TRUE(bit_equal(y, y2));
    world.advance(x, y, xn);
    x = xn;
    y_prev = y;
  }
  ASSERT_TRUE(bit_equal(plain.C(), taught.C()));
  // state before the taught learning step
  const double A = plain.A()(0, 0), B = plain.B()(0), C = plain.C()(0, 0), H = plain.H()(0);
  const double yG = 0.6;
  taught.set_motor_teaching(vec({yG}));
  plain.step(x, y);
  taught.step(x, y2);
  // xi = x_t - (A y_{t-1} + B); eta = clip_0.5(xi / A); sigma = clip_1(tanh eta); z = C x_{t-1} + H
  const double xi = x(0) - (A * y_prev(0) + B);
  const double eta = std::max(-0.5, std::min(0.5, xi / A));
  const double sigma = std::max(-1.0, std::min(1.0, std::tanh(eta)));
  const double z = C * x_prev(0) + H;
  const double Z = std::max(-3.0, std::min(3.0, z)) + sigma;
  const double gp = 1 - std::tanh(Z) * std::tanh(Z);
  const double R = C * A;
  const double M = (gp * R) * (gp * R) + 0.001;
  const double delta = (yG - y_prev(0)) * gp;
  const double dH = delta / M * 2 * 0.01;
  const double dC = dH * x_prev(0);
  ASSERT_GT(std::abs(dC), 1e-4) << "the test needs a visible teaching term";
  EXPECT_NEAR(taught.C()(0, 0) - plain.C()(0, 0), dC, 1e-12);
  EXPECT_NEAR(taught.H()(0) - plain.H()(0), dH, 1e-12);
}

TEST(InvertMotorNStepTeaching, StrengthZeroOrNoSignalLeavesTheRuleUnchanged) {
  auto run = [](double teacher, bool teach) {
    InvertMotorNStep c;
    Drand48 r(5);
    c.set("buffersize", 12);
    c.set("teacher", teacher);
    c.init(2, 2, r);
    TanhWorld world;
    Eigen::VectorXd x = vec({0.2, -0.3}), y(2), xn(2);
    for (int t = 0; t < 100; ++t) {
      if (teach) c.set_motor_teaching(vec({0.8, -0.8}));
      c.step(x, y);
      world.advance(x, y, xn);
      x = xn;
    }
    return Eigen::MatrixXd(c.C());
  };
  EXPECT_TRUE(bit_equal(run(0, true), run(5, false)));
  EXPECT_FALSE(bit_equal(run(5, true), run(5, false)));
}

TEST(InvertMotorNStepTeaching, RejectsWrongSizes) {
  InvertMotorNStep c;
  Drand48 r(1);
  c.init(3, 2, r);
  EXPECT_THROW(c.set_motor_teaching(vec({0.1})), std::invalid_argument);
  EXPECT_THROW(c.set_sensor_teaching(vec({0.1, 0.2})), std::invalid_argument);
  EXPECT_NO_THROW(c.set_sensor_teaching(vec({0.1, 0.2, 0.3})));
}

namespace {
const char* kCmcEntry = R"(  - id: snake
    controller:
      kind: sox
      params: {gamma: 0.2}
      cross_motor:
        threshold: 0
        chain: {shift: 1, delay: 2}
        links:
          - {to: 3, from: 0, delay: 1, weight: -1}
    wiring: {kind: one_to_one, noise: white, strength: 0.05}
)";
std::string entry_for_imns() {
  return "  - id: a\n    controller:\n      kind: invertmotornstep\n      params: {teacher: 1}\n"
         "      cross_motor: {chain: {shift: -1, delay: 3, wrap: true}}\n";
}
}  // namespace

// The agent hands each step's signal to the controller: a Sox taught by hand with the same
// signals (computed from its own outputs) follows the agent's bit for bit.
TEST(CrossMotorAgent, PassesTheSignalToTheControllerEveryStep) {
  auto agent = make_agent_core(agent_entry(R"(  - id: a
    controller:
      kind: sox
      params: {gamma: 0.3}
      cross_motor: {threshold: 0, links: [{to: 0, from: 1, delay: 2}]}
)"),
                               4);
  agent->init(2, 2);
  Sox manual;
  manual.set("gamma", 0.3);
  Drand48 rng(4);
  manual.init(2, 2, rng);
  TanhWorld world;
  Eigen::VectorXd x = vec({0.2, -0.1}), y, ym(2), xn(2);
  std::vector<Eigen::VectorXd> outputs;
  bool taught = false;
  for (int t = 0; t < 200; ++t) {
    agent->step(x, y);
    manual.act(x, ym);
    outputs.push_back(ym);
    if (outputs.size() >= 3) {
      Eigen::VectorXd teach = ym;
      teach(0) = outputs[outputs.size() - 3](1);
      manual.set_motor_teaching(teach);
      taught = true;
    }
    manual.finish_step();
    ASSERT_TRUE(bit_equal(y, ym)) << "step " << t;
    world.advance(x, y, xn);
    x = xn;
  }
  EXPECT_TRUE(taught);
  EXPECT_TRUE(bit_equal(dynamic_cast<const Sox&>(agent->controller()).C(), manual.C()));
  // and the teaching changed the learning (else this test could not fail)
  Sox untaught;
  untaught.set("gamma", 0.3);
  Drand48 r2(4);
  untaught.init(2, 2, r2);
  lpz::ctrl::test::run_loop(untaught, world, vec({0.2, -0.1}), 200);
  EXPECT_GT((untaught.C() - manual.C()).cwiseAbs().maxCoeff(), 1e-6);
  // the signal is an internal: teach[0] = y_1(t-2), teach[1] = y_1(t) (own output)
  const auto names = agent->internal_names();
  Eigen::VectorXd v;
  agent->internals(v);
  ASSERT_EQ(names.end()[-2], "teach[0]");
  ASSERT_EQ(names.back(), "teach[1]");
  EXPECT_EQ(v(v.size() - 2), outputs[outputs.size() - 3](1));
  EXPECT_EQ(v(v.size() - 1), outputs.back()(1));
}

TEST(CrossMotorAgent, SameSeedSameRunAndStoreRestoreContinuesIdentically) {
  auto run = [](std::uint64_t seed, int steps, std::string* stored, const std::string* resume) {
    auto agent = make_agent_core(agent_entry(kCmcEntry), seed);
    agent->init(4, 4);
    if (resume) {
      std::istringstream in(*resume);
      agent->restore(in);
    }
    TanhWorld world;
    Eigen::VectorXd x = vec({0.1, -0.2, 0.3, 0.05}), y, xn(4), v;
    for (int t = 0; t < steps; ++t) {
      agent->step(x, y);
      world.advance(x, y, xn);
      x = xn;
      if (stored && t == steps / 2 - 1) {
        std::ostringstream out;
        agent->store(out);
        *stored = out.str() + "\n";
        std::ostringstream xs;
        xs.precision(17);
        for (Eigen::Index i = 0; i < x.size(); ++i) xs << x(i) << " ";
        *stored += "#x " + xs.str();
      }
    }
    agent->internals(v);
    return v;
  };
  const Eigen::VectorXd a = run(11, 400, nullptr, nullptr), b = run(11, 400, nullptr, nullptr);
  EXPECT_TRUE(bit_equal(a, b));
  EXPECT_FALSE(bit_equal(a, run(12, 400, nullptr, nullptr)));
  // store at half time, restore into a fresh agent and continue from the same sensors
  auto agent = make_agent_core(agent_entry(kCmcEntry), 11);
  agent->init(4, 4);
  TanhWorld world;
  Eigen::VectorXd x = vec({0.1, -0.2, 0.3, 0.05}), y, xn(4), va, vb;
  for (int t = 0; t < 200; ++t) {
    agent->step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  std::stringstream state;
  agent->store(state);
  EXPECT_NE(state.str().find("cross_motor 4 2"), std::string::npos) << state.str();
  auto other = make_agent_core(agent_entry(kCmcEntry), 99);
  other->init(4, 4);
  other->restore(state);
  Eigen::VectorXd x2 = x, y2;
  for (int t = 0; t < 200; ++t) {
    agent->step(x, y);
    other->step(x2, y2);
    ASSERT_TRUE(bit_equal(y, y2)) << "step " << t;
    world.advance(x, y, xn);
    x = xn;
    x2 = xn;
  }
  agent->internals(va);
  other->internals(vb);
  EXPECT_TRUE(bit_equal(va, vb));
}

TEST(CrossMotorConfig, ErrorsNameFileLineAndKey) {
  auto entry = [](const std::string& kind, const std::string& cmc) {
    return "  - id: a\n    controller:\n      kind: " + kind + "\n      cross_motor: " + cmc + "\n";
  };
  const std::string typo = config_error(entry("sox", "{lnks: []}"));
  EXPECT_NE(typo.find("test.yaml:5"), std::string::npos) << typo;
  EXPECT_NE(typo.find("lnks"), std::string::npos) << typo;
  const std::string none = config_error(entry("sox", "{threshold: 0.1}"));
  EXPECT_NE(none.find("needs 'links' or 'chain'"), std::string::npos) << none;
  const std::string delay = config_error(entry("sox", "{links: [{to: 0, from: 1, delay: 500}]}"));
  EXPECT_NE(delay.find("delay"), std::string::npos) << delay;
  EXPECT_NE(delay.find("[0, 100]"), std::string::npos) << delay;
  const std::string self = config_error(entry("sox", "{links: [{to: 1, from: 1}]}"));
  EXPECT_NE(self.find("cannot teach itself"), std::string::npos) << self;
  const std::string shift = config_error(entry("invertmotornstep", "{chain: {shift: 0}}"));
  EXPECT_NE(shift.find("shift"), std::string::npos) << shift;
  const std::string kind = config_error(entry("dep", "{chain: {shift: 1}}"));
  EXPECT_NE(kind.find("teachable"), std::string::npos) << kind;
  EXPECT_NE(kind.find("cross_motor"), std::string::npos) << kind;
  const std::string range = config_error(entry("sox", "{threshold: 2, chain: {}}"));
  EXPECT_NE(range.find("threshold"), std::string::npos) << range;
  // a motor the robot lacks is found at init, named by the link's place in the file
  auto agent = make_agent_core(agent_entry(entry("sox", "{links: [{to: 0, from: 7}]}")), 1);
  try {
    agent->init(3, 3);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("test.yaml:5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("motor 7"), std::string::npos) << msg;
  }
}

TEST(CrossMotorConfig, InvertMotorNStepAcceptsAChain) {
  auto agent = make_agent_core(agent_entry(entry_for_imns()), 2);
  agent->init(3, 3);
  ASSERT_NE(agent->cross_motor(), nullptr);
  EXPECT_EQ(agent->cross_motor()->links().size(), 3u);
  EXPECT_EQ(agent->get("teacher"), 1);
}
