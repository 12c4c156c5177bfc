// SPDX-License-Identifier: MIT
// Competing experts: the rules against hand-computed values, the Sox inside unchanged, determinism,
// store/restore, and replaying one expert alone (`play`).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/experts.hpp"
#include "lpz/ctrl/sox.hpp"
#include "lpz/ctrl/worlds.hpp"
#include "test_util.hpp"

using namespace lpz::ctrl;
using lpz::ctrl::test::bit_equal;

namespace {

// An open-loop sensor sequence (the rules do not need a world).
double sensor(int t, int i) { return 0.6 * std::sin(0.3 * t + 1.1 * i) + 0.1 * i; }

Eigen::VectorXd sensors_at(int t, int n) {
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = sensor(t, i);
  return x;
}

// Trains an experts controller in closed loop with the tanh world; returns the last sensors.
Eigen::VectorXd train(Controller& c, int steps, Eigen::VectorXd x) {
  TanhWorld world;
  Eigen::VectorXd y, xn(x.size());
  for (int t = 0; t < steps; ++t) {
    c.step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  return x;
}

std::string stored(const Controller& c) {
  std::ostringstream s;
  c.store(s);
  return s.str();
}

}  // namespace

TEST(ExpertsRules, PenalisedErrorIsTheErrorTimesOnePlusTheRootOfTheScaledSubOptimality) {
  EXPECT_DOUBLE_EQ(penalised_error(0.2, 0.1, 5), 0.2 * (1 + std::sqrt(0.5)));
  EXPECT_EQ(penalised_error(0.2, 0.3, 5), 0.2) << "better than its best: no penalty";
  EXPECT_EQ(penalised_error(0.2, 0.1, 0), 0.2) << "penalty 0: the plain error";
}

TEST(ExpertsRules, RankingSortsByValueAndBreaksTiesByIndex) {
  Eigen::VectorXd v(5);
  v << 0.3, 0.1, 0.3, 0.05, 0.2;
  Eigen::VectorXi order, rank;
  rank_experts(v, order, rank);
  EXPECT_EQ(order(0), 3);
  EXPECT_EQ(rank(3), 0);
  EXPECT_EQ(rank(1), 1);
  EXPECT_EQ(rank(4), 2);
  EXPECT_EQ(rank(0), 3) << "equal values: the lower index first";
  EXPECT_EQ(rank(2), 4);
}

TEST(ExpertsRules, ThePenaltyMakesAnExpertWorseThanItsBestLose) {
  // Expert 0 has the lower error now, but it once was much better (a behaviour it knows); expert
  // 1 is at its best. With the penalty expert 1 wins, so expert 0's primitive is not overwritten.
  Eigen::VectorXd m(2);
  Eigen::VectorXi order, rank;
  m << penalised_error(0.10, 0.01, 5), penalised_error(0.12, 0.12, 5);
  rank_experts(m, order, rank);
  EXPECT_EQ(order(0), 1);
  m << penalised_error(0.10, 0.01, 0), penalised_error(0.12, 0.12, 0);
  rank_experts(m, order, rank);
  EXPECT_EQ(order(0), 0) << "without the penalty the lower error wins";
}

TEST(Experts, DeclaresItsParametersAndTheSoxsWithRanges) {
  Experts c;
  for (const char* name : {"experts", "hidden", "epsExpert", "lambda", "penalty", "tauE1", "tauE2", "tauW",
                           "deltaMin", "play", "epsC", "epsA", "gamma"})
    EXPECT_TRUE(c.has_parameter(name)) << name;
  EXPECT_EQ(c.get("play"), -1);
  EXPECT_THROW(c.set("experts", 1), std::out_of_range);
  EXPECT_THROW(c.set("experts", 2.5), std::invalid_argument);
  c.set("epsC", 0.3);
  EXPECT_EQ(c.sox().get("epsC"), 0.3) << "Sox parameters reach the Sox";
  c.set("useExtendedModel", 0);
  EXPECT_EQ(c.get("causeaware"), 0) << "the Sox's dependent default is mirrored";
}

TEST(Experts, TheSoxInsideDrivesExactlyAsAPlainSox) {
  Experts e;
  Sox s;
  e.set("epsC", 0.2);
  s.set("epsC", 0.2);
  Drand48 r1(5), r2(5);
  e.init(3, 2, r1);
  s.init(3, 2, r2);
  Eigen::VectorXd ye, ys;
  for (int t = 0; t < 300; ++t) {
    const Eigen::VectorXd x = sensors_at(t, 3);
    e.step(x, ye);
    s.step(x, ys);
    ASSERT_TRUE(bit_equal(ye, ys)) << "step " << t;
  }
  EXPECT_TRUE(bit_equal(e.sox().C(), s.C()));
  const auto names = e.internal_names();
  EXPECT_EQ(names.front(), "error[0]");
  EXPECT_NE(std::find(names.begin(), names.end(), "sox.C[1,2]"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "winner"), names.end());
}

TEST(Experts, InitDrawsTheWeightsExpertByExpertRowMajor) {
  Experts c;
  c.set("experts", 2);
  c.set("hidden", 3);
  Drand48 rng(42), ref(42);
  c.init(2, 1, rng);  // input 2n + m = 5, output n + m = 3
  ASSERT_EQ(c.W1().rows(), 6);
  ASSERT_EQ(c.W1().cols(), 5);
  ASSERT_EQ(c.W2().rows(), 6);
  ASSERT_EQ(c.W2().cols(), 3);
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 5; ++j) EXPECT_EQ(c.W1()(k * 3 + i, j), 0.05 * ref.uniform());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_EQ(c.W2()(k * 3 + i, j), 0.05 * ref.uniform());
  }
  EXPECT_EQ(rng.state(), ref.state()) << "nothing else drawn";
  EXPECT_TRUE(c.b1().isZero());
  EXPECT_TRUE(c.b2().isZero());
}

// One competition and learning step computed by hand for n = m = 1, K = 2, H = 1: the first (which
// starts the averages), the next, and a later one where the penalty is active.
TEST(Experts, CompetitionAndLearningStepAgainstAHandComputation) {
  Experts c;
  c.set("experts", 2);
  c.set("hidden", 1);
  c.set("epsExpert", 0.2);
  c.set("lambda", 1.5);
  c.set("penalty", 5);
  Drand48 rng(7);
  c.init(1, 1, rng);
  std::vector<double> x, y;
  Eigen::VectorXd out;
  auto step = [&](int t) {
    x.push_back(sensor(t, 0));
    c.step(Eigen::VectorXd::Constant(1, x.back()), out);
    y.push_back(out(0));
  };
  for (int t = 0; t < Experts::kLearnFrom; ++t) step(t);
  EXPECT_EQ(c.wins().sum(), 0) << "no competition before the learning start";

  struct Net { double w1[3], b1, w2[2], b2[2]; };
  auto net = [&](int k) {
    Net n{};
    for (int j = 0; j < 3; ++j) n.w1[j] = c.W1()(k, j);
    n.b1 = c.b1()(k);
    for (int r = 0; r < 2; ++r) n.w2[r] = c.W2()(2 * k + r, 0), n.b2[r] = c.b2()(2 * k + r);
    return n;
  };
  const double tau1 = 20, tau2 = 200, drift = 0.001 / 1000;
  // Step t by hand from the state before it; returns whether the penalty changed an error.
  auto check_step = [&](int t, bool first) {
    const Net before[2] = {net(0), net(1)};
    double E1[2], E2[2], Emin[2], rate[2];
    for (int k = 0; k < 2; ++k)
      E1[k] = c.errors()(k), E2[k] = c.long_errors()(k), Emin[k] = c.min_errors()(k), rate[k] = c.rate_factors()(k);
    const double wins_before = c.wins().sum();
    step(t);
    const double u[3] = {x[t - 1], x[t - 2], y[t - 2]}, target[2] = {x[t], y[t - 1]};
    double a[2], o[2][2], e[2], M[2];
    bool penalised = false;
    for (int k = 0; k < 2; ++k) {
      const Net& n = before[k];
      a[k] = std::tanh(n.b1 + n.w1[0] * u[0] + n.w1[1] * u[1] + n.w1[2] * u[2]);
      o[k][0] = n.b2[0] + n.w2[0] * a[k];
      o[k][1] = n.b2[1] + n.w2[1] * a[k];
      e[k] = (target[0] - o[k][0]) * (target[0] - o[k][0]) + (target[1] - o[k][1]) * (target[1] - o[k][1]);
      if (first) E1[k] = E2[k] = Emin[k] = e[k] * 20;  // the averages start at 20 times the first error
      E1[k] = E1[k] * (1 - 1 / tau1) + e[k] * (1 / tau1);
      E2[k] = E2[k] * (1 - 1 / tau2) + e[k] * (1 / tau2);
      M[k] = E1[k] * (1 + std::sqrt(5 * std::max(0.0, E1[k] - Emin[k])));
      penalised = penalised || M[k] != E1[k];
    }
    const int w = M[1] < M[0] ? 1 : 0, l = 1 - w;
    EXPECT_EQ(c.winner(), w) << "step " << t;
    EXPECT_DOUBLE_EQ(c.errors()(0), E1[0]);
    EXPECT_DOUBLE_EQ(c.errors()(1), E1[1]);
    EXPECT_DOUBLE_EQ(c.long_errors()(1), E2[1]);
    EXPECT_DOUBLE_EQ(c.penalised()(0), M[0]);
    EXPECT_DOUBLE_EQ(c.penalised()(1), M[1]);
    Emin[w] = std::min(Emin[w], E2[w]);
    for (int k = 0; k < 2; ++k) {
      // winner rank 0: eps rate_w; loser rank 1: eps rate_l exp(-lambda)
      const double eps = 0.2 * rate[k] * std::exp(-1.5 * (k == w ? 0 : 1));
      const Net& n = before[k];
      const double d0 = target[0] - o[k][0], d1 = target[1] - o[k][1];
      const double dh = (n.w2[0] * d0 + n.w2[1] * d1) * (1 - a[k] * a[k]);
      EXPECT_DOUBLE_EQ(c.W2()(2 * k, 0), n.w2[0] + eps * d0 * a[k]) << "step " << t << " k " << k;
      EXPECT_DOUBLE_EQ(c.W2()(2 * k + 1, 0), n.w2[1] + eps * d1 * a[k]);
      EXPECT_DOUBLE_EQ(c.b2()(2 * k + 1), n.b2[1] + eps * d1);
      for (int j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(c.W1()(k, j), n.w1[j] + eps * dh * u[j]) << "k " << k << " j " << j;
      EXPECT_DOUBLE_EQ(c.b1()(k), n.b1 + eps * 0.5 * dh);
    }
    rate[w] = std::min(1.0, rate[w] * (1 - 1 / 1000.0) + drift);
    rate[l] = std::min(1.0, rate[l] + drift);
    Emin[0] += drift;
    Emin[1] += drift;
    EXPECT_DOUBLE_EQ(c.rate_factors()(w), rate[w]);
    EXPECT_EQ(c.rate_factors()(l), rate[l]);
    EXPECT_DOUBLE_EQ(c.min_errors()(0), Emin[0]);
    EXPECT_DOUBLE_EQ(c.min_errors()(1), Emin[1]);
    EXPECT_EQ(c.wins().sum(), wins_before + 1);
    return penalised;
  };
  check_step(Experts::kLearnFrom, true);
  check_step(Experts::kLearnFrom + 1, false);
  // On: until an expert is worse than its best, then that step by hand with the penalty at work.
  int t = Experts::kLearnFrom + 2;
  for (; t < 5000 && !(c.errors().array() > c.min_errors().array() + 1e-3).any(); ++t) step(t);
  ASSERT_LT(t, 5000) << "no expert ever got worse than its best";
  EXPECT_TRUE(check_step(t, false)) << "the penalty changed no error";
}

TEST(Experts, TheWinnerLearnsMostTheOthersByRank) {
  // lambda infinite in effect: only the winner moves; lambda 0: all move alike.
  for (double lambda : {50.0, 0.0}) {
    Experts c;
    c.set("experts", 4);
    c.set("lambda", lambda);
    c.set("epsExpert", 0.1);
    Drand48 rng(3);
    c.init(2, 2, rng);
    Eigen::VectorXd y;
    for (int t = 0; t < Experts::kLearnFrom; ++t) c.step(sensors_at(t, 2), y);
    const Eigen::MatrixXd w1 = c.W1();
    c.step(sensors_at(Experts::kLearnFrom, 2), y);
    const int h = c.hidden_count();
    int moved = 0;
    for (int k = 0; k < 4; ++k) moved += (c.W1().middleRows(k * h, h) - w1.middleRows(k * h, h)).norm() > 1e-25;
    EXPECT_EQ(moved, lambda > 0 ? 1 : 4) << "lambda " << lambda;
  }
}

TEST(Experts, ExpertsLearnToReproduceTheBehaviour) {
  Experts c;
  c.set("epsExpert", 0.05);
  Drand48 rng(11);
  c.init(2, 2, rng);
  Eigen::VectorXd y;
  for (int t = 0; t < 30; ++t) c.step(sensors_at(t, 2), y);
  const double early = c.errors()(c.winner());
  for (int t = 30; t < 3000; ++t) c.step(sensors_at(t, 2), y);
  EXPECT_LT(c.errors()(c.winner()), early / 4) << "the winner's error falls as it learns";
  EXPECT_GT(c.wins().maxCoeff(), 100);
}

TEST(Experts, SameSeedSameRunOtherSeedOtherExperts) {
  auto run = [](std::uint64_t seed) {
    WiringConfig wc;
    wc.noise = NoiseKind::colored;
    wc.strength = 0.05;
    AgentCore a(make_controller("experts"), Wiring(wc), seed);
    a.init(2, 2);
    TanhWorld world;
    Eigen::VectorXd x = lpz::ctrl::test::x0_2d(), y, xn(2), v;
    for (int t = 0; t < 500; ++t) {
      a.step(x, y);
      world.advance(x, y, xn);
      x = xn;
    }
    std::ostringstream s;
    a.store(s);
    return s.str();
  };
  EXPECT_EQ(run(4), run(4));
  EXPECT_NE(run(4), run(5));
}

TEST(Experts, StoreRestoreRoundTripsTheExperts) {
  Experts a, b;
  a.set("experts", 3);
  b.set("experts", 3);
  Drand48 r1(1), r2(2);
  a.init(2, 2, r1);
  b.init(2, 2, r2);
  train(a, 400, lpz::ctrl::test::x0_2d());
  const std::string file = stored(a);
  EXPECT_NE(file, stored(b));
  std::istringstream in(file);
  b.restore(in);
  EXPECT_EQ(stored(b), file);
  EXPECT_TRUE(bit_equal(a.W1(), b.W1()));
  EXPECT_TRUE(bit_equal(a.sox().C(), b.sox().C()));
  // A file with another number of experts is refused and changes nothing.
  Experts other;
  Drand48 r3(3);
  other.init(2, 2, r3);
  const std::string before = stored(other);
  std::istringstream again(file);
  EXPECT_THROW(other.restore(again), std::runtime_error);
  EXPECT_EQ(stored(other), before);
  // A file whose `play` names no expert, or with a value out of its range: refused as a bad file
  // (std::runtime_error naming the parameter) before anything is applied.
  for (const auto& [name, value] : {std::pair{"play", "3"}, std::pair{"epsExpert", "7"}, std::pair{"epsC", "99"}}) {
    std::string bad = file;  // the parameter's line "name value" replaced
    const auto at = bad.find(std::string("\n") + name + " ") + 1;
    ASSERT_NE(at, 0u) << name;
    bad.replace(at, bad.find('\n', at) - at, std::string(name) + " " + value);
    const std::string b_before = stored(b);
    std::istringstream in_bad(bad);
    try {
      b.restore(in_bad);
      ADD_FAILURE() << "accepted " << name << " " << value;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + name + "'"), std::string::npos) << e.what();
    }
    EXPECT_EQ(stored(b), b_before) << name;
  }
}

TEST(ExpertsPlay, ReplaysOneExpertBitIdenticallyAndLearnsNothing) {
  Experts trained;
  Drand48 rng(21);
  trained.init(2, 2, rng);
  const Eigen::VectorXd x_end = train(trained, 1500, lpz::ctrl::test::x0_2d());
  const std::string file = stored(trained);

  auto replay = [&](int k, std::vector<Eigen::VectorXd>& ys) {
    Experts c;
    Drand48 r(99);  // another seed: the restored state decides everything
    c.init(2, 2, r);
    std::istringstream in(file);
    c.restore(in);
    c.set("play", k);
    const std::string before = stored(c);
    TanhWorld world;
    Eigen::VectorXd x = x_end, y, xn(2);
    for (int t = 0; t < 300; ++t) {
      c.step(x, y);
      ys.push_back(y);
      world.advance(x, y, xn);
      x = xn;
    }
    EXPECT_TRUE(bit_equal(c.W1(), trained.W1()) && bit_equal(c.W2(), trained.W2()) &&
                bit_equal(c.b1(), trained.b1()) && bit_equal(c.b2(), trained.b2()))
        << "the experts did not learn";
    EXPECT_TRUE(bit_equal(c.sox().C(), trained.sox().C()) && bit_equal(c.sox().A(), trained.sox().A()))
        << "the Sox did not learn";
    EXPECT_TRUE(bit_equal(c.errors(), trained.errors()) && bit_equal(c.wins(), trained.wins()));
    EXPECT_NE(stored(c), before) << "the history moves on";
  };
  std::vector<Eigen::VectorXd> a, b, other;
  replay(1, a);
  replay(1, b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t t = 0; t < a.size(); ++t) ASSERT_TRUE(bit_equal(a[t], b[t])) << "step " << t;
  replay(0, other);
  double diff = 0;
  for (std::size_t t = 0; t < a.size(); ++t) diff += (a[t] - other[t]).norm();
  EXPECT_GT(diff, 1e-6) << "another expert drives differently";
}

TEST(ExpertsPlay, TheMotorsAreTheExpertsOutputForTheHistory) {
  Experts c;
  Drand48 rng(8);
  c.init(2, 2, rng);
  train(c, 200, lpz::ctrl::test::x0_2d());
  c.set("play", 3);
  Eigen::VectorXd x_prev, y_prev, y, out, u(6);
  for (int t = 0; t < 5; ++t) {
    const Eigen::VectorXd x = sensors_at(t, 2);
    c.step(x, y);
    if (t > 0) {  // u = (x_t, x_{t-1}, y_{t-1}); the motors are the expert's y_t, clipped to [-1, 1]
      u << x, x_prev, y_prev;
      c.predict(3, u, out);
      EXPECT_EQ(y(0), std::max(-1.0, std::min(1.0, out(2)))) << "step " << t;
      EXPECT_EQ(y(1), std::max(-1.0, std::min(1.0, out(3)))) << "step " << t;
    }
    x_prev = x;
    y_prev = y;
  }
}

TEST(ExpertsPlay, AnExpertThatDoesNotExistIsRefused) {
  Experts c;
  c.set("experts", 4);
  c.set("play", 6);  // before init: K may still change
  Drand48 rng(1);
  EXPECT_THROW(c.init(2, 2, rng), std::out_of_range);
  c.set("play", 2);
  c.init(2, 2, rng);
  EXPECT_THROW(c.set("play", 4), std::out_of_range);
  EXPECT_EQ(c.get("play"), 2) << "the old value stays";
}

TEST(ExpertsPlay, AStoredStatePlusParameterOverridesFromTheConfiguration) {
  // The form of a primitive: {state: file, params: {play: k}}; the configured parameters win over
  // the file's (the file says play -1).
  WiringConfig wc;
  AgentCore trainer(make_controller("experts"), Wiring(wc), 3);
  trainer.init(2, 2);
  TanhWorld world;
  Eigen::VectorXd x = lpz::ctrl::test::x0_2d(), y, xn(2);
  for (int t = 0; t < 600; ++t) {
    trainer.step(x, y);
    world.advance(x, y, xn);
    x = xn;
  }
  const std::string path = ::testing::TempDir() + "experts_primitive.state";
  trainer.store_file(path);
  const auto entry = lpz::config::Node::parse("agents:\n  - id: p\n    robot: r\n    controller:\n      kind: experts\n"
                                              "      state: " + path + "\n      params: {play: 5, epsC: 0}\n",
                                              "test.yaml")["agents"]
                         .items()
                         .at(0);
  auto a = make_agent_core(entry, 1), b = make_agent_core(entry, 2);
  a->init(2, 2);
  b->init(2, 2);
  EXPECT_EQ(a->get("play"), 5);
  EXPECT_EQ(a->get("epsC"), 0);
  const auto& ex = dynamic_cast<const Experts&>(a->controller());
  EXPECT_TRUE(bit_equal(ex.W1(), dynamic_cast<const Experts&>(trainer.controller()).W1()));
  Eigen::VectorXd ya, yb, xa = x, xb = x;
  for (int t = 0; t < 100; ++t) {
    a->step(xa, ya);
    b->step(xb, yb);
    ASSERT_TRUE(bit_equal(ya, yb)) << "step " << t << ": the stored state decides, not the seed";
    world.advance(xa, ya, xn);
    xa = xn;
    world.advance(xb, yb, xn);
    xb = xn;
  }
}
