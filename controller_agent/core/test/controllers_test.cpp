// SPDX-License-Identifier: MIT
// Properties of every controller kind, and of Sos, InvertMotorNStep, DEP and the simple ones.
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/dep.hpp"
#include "lpz/ctrl/invertmotornstep.hpp"
#include "lpz/ctrl/sos.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::bit_equal;
using lpz::ctrl::test::run_loop;
using lpz::ctrl::test::x0_2d;

TEST(Factory, KnowsAllKindsAndListsThemOnError) {
  for (const auto& kind : controller_kinds()) {
    auto c = make_controller(kind);
    EXPECT_EQ(std::string(c->kind()), kind);
  }
  EXPECT_EQ(controller_kinds().size(), 8u);
  try {
    make_controller("homeokinesis");
    FAIL();
  } catch (const std::invalid_argument& e) {
    for (const auto& kind : controller_kinds()) EXPECT_NE(std::string(e.what()).find(kind), std::string::npos);
  }
}

class EveryKind : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryKind, FiniteBoundedAndSelfDescribing) {
  WiringConfig wc;
  wc.noise = NoiseKind::colored;
  wc.strength = 0.05;
  wc.tau = 0.1;
  AgentCore agent(make_controller(GetParam()), Wiring(wc), 1234);
  int events = 0;
  agent.on_event = [&](const std::string&) { ++events; };
  agent.init(3, 3);
  const auto names = agent.internal_names();
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "names are unique";
  TanhWorld world;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(3, 0.1), y, xn(3), v;
  for (int t = 0; t < 300; ++t) {
    agent.step(x, y);
    ASSERT_TRUE(y.allFinite());
    ASSERT_LE(y.cwiseAbs().maxCoeff(), 1.0);
    world.advance(x, y, xn);
    x = xn;
  }
  agent.internals(v);
  EXPECT_EQ(v.size(), static_cast<Eigen::Index>(names.size()));
  EXPECT_EQ(events, 0);
  for (const ParamDecl& p : agent.parameters()) {
    EXPECT_GE(p.default_value, p.min_value) << p.name;
    EXPECT_LE(p.default_value, p.max_value) << p.name;
    EXPECT_FALSE(p.help.empty()) << p.name;
  }
}

TEST_P(EveryKind, StoreRestoreContinuesBitIdentically) {
  WiringConfig wc;
  wc.noise = NoiseKind::colored;
  wc.strength = 0.1;
  AgentCore a(make_controller(GetParam()), Wiring(wc), 99), b(make_controller(GetParam()), Wiring(wc), 5);
  a.init(2, 2);
  b.init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = x0_2d(), y, xn(2);
  for (int t = 0; t < 120; ++t) {
    a.step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  std::stringstream f;
  a.store(f);
  b.restore(f);
  Eigen::VectorXd xb = x, yb, xbn(2), ia, ib;
  for (int t = 0; t < 200; ++t) {
    a.step(x, y);
    b.step(xb, yb);
    ASSERT_TRUE(bit_equal(y, yb)) << "step " << t;
    world.advance(x, y, xn);
    world.advance(xb, yb, xbn);
    x = xn;
    xb = xbn;
  }
  a.internals(ia);
  b.internals(ib);
  EXPECT_TRUE(bit_equal(ia, ib));
}

TEST_P(EveryKind, ResetRestoresTheInitialInternals) {
  auto c = make_controller(GetParam());
  Drand48 rng(3);
  c->init(2, 2, rng);
  Eigen::VectorXd i0, i1;
  c->internals(i0);
  run_loop(*c, TanhWorld(), x0_2d(), 100);
  c->reset();
  c->internals(i1);
  EXPECT_TRUE(bit_equal(i0, i1));
}

TEST_P(EveryKind, RejectsWrongSensorCount) {
  auto c = make_controller(GetParam());
  Drand48 rng(3);
  c->init(2, 2, rng);
  Eigen::VectorXd y;
  EXPECT_THROW(c->step(Eigen::VectorXd::Zero(5), y), std::invalid_argument);
  EXPECT_THROW(c->set("no_such_parameter", 1), std::invalid_argument);
}

namespace {
std::string kind_name(const ::testing::TestParamInfo<std::string>& p) { return p.param; }
}  // namespace
INSTANTIATE_TEST_SUITE_P(Kinds, EveryKind, ::testing::ValuesIn(controller_kinds()), kind_name);

// ---- Sos ----------------------------------------------------------------------------------

TEST(Sos, OnTheShortCircuitTheModelIsExactSoOnlyTheDecayChangesA) {
  // x_{t+1} = y_t and A = I, b = 0 predict exactly: xi = 0, so the first learning step changes A
  // by the decay term -0.003 A alone (clipped to 0.1), and b not at all.
  Sos sos;
  Drand48 rng(1);
  sos.init(2, 2, rng);
  run_loop(sos, ShortCircuitWorld(), x0_2d(), 11);
  EXPECT_EQ(sos.A()(0, 0), 1.0 + -0.003);
  EXPECT_EQ(sos.A()(1, 1), 1.0 + -0.003);
  EXPECT_EQ(sos.A()(0, 1), 0.0);
  EXPECT_TRUE(sos.b().isZero(0.0));
  // without model learning there is no decay either: A stays I exactly
  Sos fixed;
  fixed.set("epsA", 0);
  fixed.init(2, 2, rng);
  run_loop(fixed, ShortCircuitWorld(), x0_2d(), 2000);
  EXPECT_TRUE(bit_equal(fixed.A(), Eigen::MatrixXd::Identity(2, 2)));
}

TEST(Sos, LearningStartsAfterTheBuffer) {
  Sos sos;
  Drand48 rng(1);
  sos.init(2, 2, rng);
  const Eigen::MatrixXd C0 = sos.C();
  run_loop(sos, TanhWorld(), x0_2d(), 10);
  EXPECT_TRUE(bit_equal(sos.C(), C0));
  run_loop(sos, TanhWorld(), x0_2d(), 1);
  EXPECT_FALSE(bit_equal(sos.C(), C0));
}

// ---- InvertMotorNStep ---------------------------------------------------------------------

TEST(InvertMotorNStep, InitDrawsNTimesMPlusOneNumbersRowMajor) {
  InvertMotorNStep c;
  c.set("cNonDiag", 0.5);
  c.set("cInit", 0.8);
  Drand48 rng(17), shadow(17);
  c.init(3, 2, rng);
  double u[6];
  for (double& e : u) e = shadow.uniform();
  shadow.next();  // t_rand
  EXPECT_EQ(rng.state(), shadow.state());
  EXPECT_EQ(c.C()(0, 1), (0 + u[1] * 0.5) * 0.8);  // C is motors x sensors, drawn row by row
  EXPECT_EQ(c.C()(1, 0), (0 + u[3] * 0.5) * 0.8);
  EXPECT_EQ(c.C()(1, 1), (1 + u[4] * 0.5) * 0.8);
  // and with cNonDiag = 0 the same n*m + 1 numbers are drawn (reference quirk)
  InvertMotorNStep d;
  Drand48 r2(17);
  d.init(3, 2, r2);
  EXPECT_EQ(r2.state(), shadow.state());
  EXPECT_TRUE(bit_equal(d.C(), Eigen::MatrixXd::Identity(2, 3)));
}

TEST(InvertMotorNStep, OnTheShortCircuitWithoutNoiseTheModelStaysExact) {
  InvertMotorNStep c;
  c.set("noiseB", 0);
  Drand48 rng(1);
  c.init(2, 2, rng);
  run_loop(c, ShortCircuitWorld(), x0_2d(), 2000);
  EXPECT_TRUE(bit_equal(c.A(), Eigen::MatrixXd::Identity(2, 2)));
  EXPECT_TRUE(c.B().isZero(0.0));
  // with the default bias noise the model wanders only by the small noise (clipped 0.001 U)
  InvertMotorNStep noisy;
  noisy.init(2, 2, rng);
  run_loop(noisy, ShortCircuitWorld(), x0_2d(), 2000);
  EXPECT_LT((noisy.A() - Eigen::MatrixXd::Identity(2, 2)).cwiseAbs().maxCoeff(), 0.05);
}

TEST(InvertMotorNStep, FirstLearningIn52ndCallAndFirstControllerUpdateIsZeroed) {
  InvertMotorNStep c;
  Drand48 rng(1);
  c.init(2, 2, rng);
  const Eigen::MatrixXd A0 = c.A(), C0 = c.C();
  TanhWorld world;
  run_loop(c, world, x0_2d(), 53, [&](int t, const Eigen::VectorXd&, const Eigen::VectorXd&) {
    const int call = t + 1;
    if (call <= 51) {
      ASSERT_TRUE(bit_equal(c.A(), A0)) << "call " << call;
    } else {
      ASSERT_FALSE(bit_equal(c.A(), A0)) << "call " << call;
    }
    if (call <= 52) {
      ASSERT_TRUE(bit_equal(c.C(), C0)) << "call " << call;  // reinforcefactor 0 in call 52
    } else {
      ASSERT_FALSE(bit_equal(c.C(), C0)) << "call " << call;
    }
  });
}

TEST(InvertMotorNStep, NeedsAtLeastAsManySensorsAsMotors) {
  InvertMotorNStep c;
  Drand48 rng(1);
  EXPECT_THROW(c.init(2, 3, rng), std::invalid_argument);
}

// ---- DEP ----------------------------------------------------------------------------------

TEST(Dep, RowsOfCHaveTheNormTheNormalisationSets) {
  for (double synboost : {5.0, 2.0}) {
    Dep dep;
    dep.set("synboost", synboost);
    Drand48 rng(1);
    dep.init(2, 2, rng);
    Eigen::VectorXd x(2);
    x << 0.1, -0.2;
    run_loop(dep, TanhWorld(), x, 2, [&](int, const Eigen::VectorXd&, const Eigen::VectorXd& y) {
      EXPECT_TRUE(y.isZero(0.0)) << "C = 0 before the first correlation update";
      EXPECT_EQ(dep.normmor()(0), 0.3 * synboost / 1e-12);
    });
    run_loop(dep, TanhWorld(), x0_2d(), 100, [&](int, const Eigen::VectorXd&, const Eigen::VectorXd&) {
      const Eigen::MatrixXd CA = dep.C() * dep.A();
      for (Eigen::Index i = 0; i < CA.rows(); ++i) {
        const double row = dep.C_update().row(i).norm();  // |(C_u A)_i| with A = I
        if (row == 0) continue;
        EXPECT_NEAR(CA.row(i).norm(), 0.3 * synboost * row / (row + 1e-12), 1e-12);
        EXPECT_LE(CA.row(i).norm(), 0.3 * synboost * (1 + 1e-15));
      }
    });
  }
}

TEST(Dep, GlobalNormalisationScalesCAsAWhole) {
  Dep dep;
  dep.set("indnorm", 0);
  dep.set("synboost", 2);
  Drand48 rng(1);
  dep.init(2, 2, rng);
  run_loop(dep, TanhWorld(), x0_2d(), 50, [&](int t, const Eigen::VectorXd&, const Eigen::VectorXd&) {
    if (t < 2) return;
    const double cu = (dep.C_update() * dep.A()).norm();
    ASSERT_GT(cu, 0.0);
    if (dep.C().cwiseAbs().maxCoeff() < 5) {
      EXPECT_NEAR((dep.C() * dep.A()).norm(), 2 * cu / (cu + 1e-12), 1e-12);
    }
  });
}

TEST(Dep, ModelLearningUsesTheVelocities) {
  // the model learns ydot = A^T xdot; on the ShortCircuit xdot_t = y_{t-1} - y_{t-2} = ydot exactly,
  // so A = I is exact and stays; on the tanh world it is not and A learns
  Dep exact, learning;
  exact.set("epsA", 0.1);
  learning.set("epsA", 0.1);
  Drand48 rng(1);
  exact.init(2, 2, rng);
  learning.init(2, 2, rng);
  run_loop(exact, ShortCircuitWorld(), x0_2d(), 300);
  EXPECT_TRUE(bit_equal(exact.A(), Eigen::MatrixXd::Identity(2, 2)));
  run_loop(learning, TanhWorld(), x0_2d(), 300);
  EXPECT_FALSE(bit_equal(learning.A(), Eigen::MatrixXd::Identity(2, 2)));
  EXPECT_TRUE(learning.A().allFinite());
}

TEST(Dep, ModelFixedByDefault) {
  Dep dep;
  Drand48 rng(1);
  dep.init(2, 2, rng);
  run_loop(dep, TanhWorld(), x0_2d(), 200);
  EXPECT_TRUE(bit_equal(dep.A(), Eigen::MatrixXd::Identity(2, 2)));
}

// ---- simple controllers -------------------------------------------------------------------

TEST(Simple, SineFollowsItsFormula) {
  auto c = make_controller("sine");
  c->set("period", 20);
  c->set("phaseshift", 0.5);
  c->set("period[1]", 10);
  c->set("phase[0]", 0.25);
  Drand48 rng(1);
  c->init(1, 2, rng);
  Eigen::VectorXd y;
  const double pi = std::acos(-1.0);
  for (int t = 0; t < 30; ++t) {
    c->step(Eigen::VectorXd::Zero(1), y);
    EXPECT_NEAR(y(0), std::sin(2 * pi * t / 20 + 0.25), 1e-12);
    EXPECT_NEAR(y(1), std::sin(2 * pi * t / 10 + 0.5 * pi), 1e-12);
  }
}

TEST(Simple, ConstantAndZero) {
  auto c = make_controller("constant");
  Drand48 rng(1);
  c->init(2, 3, rng);
  Eigen::VectorXd y;
  c->step(x0_2d(), y);
  EXPECT_TRUE(y.isZero(0.0));
  c->set("value", -0.4);
  c->step(x0_2d(), y);
  EXPECT_EQ(y, Eigen::VectorXd::Constant(3, -0.4));
  EXPECT_THROW(c->set("value", 2), std::out_of_range);
  c->set("value[0]", 0.3);
  c->set("value[2]", -0.9);
  c->step(x0_2d(), y);
  EXPECT_EQ(y, Eigen::VectorXd::Constant(3, -0.4)) << "value[i] only with per_motor";
  c->set("per_motor", 1);
  c->step(x0_2d(), y);
  EXPECT_EQ(y(0), 0.3);
  EXPECT_EQ(y(1), 0.0);
  EXPECT_EQ(y(2), -0.9);
}

TEST(Simple, BabblingDrawsFromTheAgentsGenerator) {
  auto c = make_controller("babbling");
  c->set("amplitude", 0.5);
  Drand48 rng(21);
  c->init(2, 3, rng);
  ::srand48(21);
  Eigen::VectorXd y;
  for (int t = 0; t < 20; ++t) {
    c->step(x0_2d(), y);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(y(i), (2 * ::drand48() - 1) * 0.5);
  }
}
