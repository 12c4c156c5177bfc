// SPDX-License-Identifier: MIT
// Microseconds per controller step, learning included, for n = m = 2 ... 32.
// The loop is closed through the ShortCircuit (x_{t+1} = y_t: a copy), so the figure is the
// controller alone. Every controller is warmed up past its learning start before timing.
#include <benchmark/benchmark.h>

#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/worlds.hpp"

namespace {

void controller_step(benchmark::State& state, const char* kind) {
  const int n = static_cast<int>(state.range(0));
  auto c = lpz::ctrl::make_controller(kind);
  lpz::ctrl::Drand48 rng(1234);
  c->init(n, n, rng);
  Eigen::VectorXd x(n), y(n);
  for (int i = 0; i < n; ++i) x(i) = (i % 2 == 0 ? 0.1 : -0.2);
  for (int t = 0; t < 200; ++t) {  // past every learning start (InvertMotorNStep: 52)
    c->step(x, y);
    x = y;
  }
  for (auto _ : state) {
    c->step(x, y);
    x.swap(y);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["finite"] = c->state_finite() ? 1 : 0;
}

#define LPZ_CONTROLLER_BENCH(kind) \
  BENCHMARK_CAPTURE(controller_step, kind, #kind)->RangeMultiplier(2)->Range(2, 32)->Unit(benchmark::kMicrosecond)

LPZ_CONTROLLER_BENCH(sox);
LPZ_CONTROLLER_BENCH(sos);
LPZ_CONTROLLER_BENCH(invertmotornstep);
LPZ_CONTROLLER_BENCH(dep);
LPZ_CONTROLLER_BENCH(sine);
LPZ_CONTROLLER_BENCH(constant);
LPZ_CONTROLLER_BENCH(babbling);
LPZ_CONTROLLER_BENCH(experts);

}  // namespace

BENCHMARK_MAIN();
