// The robust pseudo-inversion (inversion/robust_pseudo.hpp) beside the nominal
// design it extends, on the two problems of docs/comparison.md ("Robust
// pseudo-inversion"): the Jetto, Orsini & Romagnoli section V loop (l = 120,
// t_t = 15 s, t_s' = 0.01 s, |u| <= 4) and the four-mode link behind a hub servo
// (l = 120, t_t = 12 s, |theta''| <= 2). Each benchmark is design + one solve
// (constructor and solve(), CA with EffortBound::samples for the nominal one);
// the robust one is run at band 0.15 with 2 and 4 variants.
#include <benchmark/benchmark.h>

#include "support/robust_problems.hpp"

using namespace flexinv;

namespace {

const compare::CompareScenario& problem(int which) {
  static const compare::CompareScenario jetto = testing::jetto(), link = testing::link();
  return which == 0 ? jetto : link;
}

std::function<double(double)> desired(const compare::CompareScenario& sc, double b) {
  const traj::SCurve<double> s(sc.pseudo.desired_a, b, 0.0, sc.y1);
  return [s](double t) { return s(t); };
}

// the nominal design: PseudoInverter (CA, u bounded at every sample), design + solve
void BM_NominalPseudo(benchmark::State& state) {
  const auto& sc = problem(int(state.range(0)));
  auto st = sc.pseudo.settings;
  st.effort_bound = inversion::EffortBound::samples;
  st.u_min = -sc.closed_loop.input_bound;
  st.u_max = sc.closed_loop.input_bound;
  const auto yd = desired(sc, sc.pseudo.desired_b);
  for (auto _ : state) {
    const inversion::PseudoInverter<double> inv(sc.closed_loop.loop, st);
    auto sol = inv.solve(inversion::Approach::constrained, yd, sc.y1, sc.pseudo.desired_b);
    benchmark::DoNotOptimize(sol.c_r.data());
  }
  state.SetLabel(sc.name);
}
BENCHMARK(BM_NominalPseudo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// the robust design at band 0.15 with `points` variants on each side (1 + 2 points loops)
void BM_RobustPseudo(benchmark::State& state) {
  const auto& sc = problem(int(state.range(0)));
  auto st = testing::robust_settings(sc, 0.15);
  st.points = int(state.range(1));
  st.nominal.u_min = -sc.closed_loop.input_bound;
  st.nominal.u_max = sc.closed_loop.input_bound;
  const double b = testing::robust_transition(sc);
  const auto yd = desired(sc, b);
  for (auto _ : state) {
    const inversion::RobustPseudoInverter<double> inv(sc.closed_loop.loop, st);
    auto sol = inv.solve(yd, sc.y1, b);
    benchmark::DoNotOptimize(sol.c_r.data());
  }
  state.SetLabel(sc.name);
}
BENCHMARK(BM_RobustPseudo)->Args({0, 1})->Args({0, 2})->Args({1, 1})->Args({1, 2})->Unit(benchmark::kMillisecond);

}  // namespace
