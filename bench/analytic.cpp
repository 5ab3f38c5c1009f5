// τ* search of Piazzi & Visioli (certified checks, bisection to 1e-6 s, then the
// certificate of minimality: small-τ bound + branch and bound on τ) on the seed-000
// plant (Table II) and on an 8th-order plant; Arg(1): with the certificate, Arg(0):
// bisection only. Counters: constraint checks, closed-form evaluations, certificate
// τ-intervals. Targets (issue 11): whole search incl. certificate ≤ 100 µs (paper
// plant) and ≤ 1 ms (8th order). Below: the cost of estimate_accuracy().
#include <benchmark/benchmark.h>

#include "flexinv/inversion/min_time.hpp"
#include "inversion/random_plants.hpp"

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

void run_search(benchmark::State& state, const ZpkPlant<double>& g, int l, double y1,
                const HubLimits<double>& lim, bool certify) {
  MinTimeSettings<double> s;
  s.certify = certify;
  MinTimeResult<double> r;
  for (auto _ : state) {
    // the plant expansion is part of a re-plan: include it
    const auto e = InverseExpansion<double>::from_plant(g);
    r = minimum_time(e, l, y1, lim, s);
    benchmark::ClobberMemory();  // (DoNotOptimize on a double lvalue corrupts it with this GCC)
  }
  state.counters["tau_star_ms"] = benchmark::Counter(r.tau_star * 1e3);
  state.counters["search_cpu_us"] = benchmark::Counter(r.wall_time_s * 1e6);
  state.counters["checks"] = double(r.constraint_checks);
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["bisections"] = r.iterations;
  state.counters["cert_steps"] = double(r.certificate_steps);
  state.counters["certified"] = r.minimality == Minimality::Certified ? 1.0 : 0.0;
  state.SetLabel(r.active_constraint);
}

void BM_search_seed000(benchmark::State& state) {
  run_search(state, testing::piazzi_visioli_design_plant(), 2, 0.1, HubLimits<double>{-1e-3, 0.084, 1.0, 2.0},
             state.range(0) != 0);
}
BENCHMARK(BM_search_seed000)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_search_8th_order(benchmark::State& state) {
  HubLimits<double> lim{-2e-3, 0.1, 1.0, 2.0};
  run_search(state, testing::eighth_order_plant(), 2 + 2, 0.1, lim, state.range(0) != 0);
}
BENCHMARK(BM_search_8th_order)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_certified_extrema_seed000(benchmark::State& state) {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(2, 0.1, 0.82));
  long evals = 0;
  for (auto _ : state) {
    for (int d = 0; d < 3; ++d) {
      const auto x = certified_extrema(inv, d);
      evals = x.evaluations;
      const double v = x.max_upper;
      benchmark::DoNotOptimize(v);
    }
  }
  state.counters["evaluations_last"] = double(evals);
}
BENCHMARK(BM_certified_extrema_seed000)->Unit(benchmark::kMicrosecond);

// estimate_accuracy(), which minimum_time calls when accuracy() exceeds max_relative_tip_error:
// Arg(0) the seed-000 plant (l = 2, τ = 0.82 s), Arg(1) the 8th-order plant (l = 4, τ = 1 s),
// Arg(2) one zero and nine poles over −1…−4 (relative degree 8, l = 10, τ = 1 s). Counter:
// the predicted tip error.
void BM_estimate_accuracy(benchmark::State& state) {
  using C = std::complex<double>;
  ZpkPlant<double> g;
  int l = 2;
  double tau = 0.82;
  if (state.range(0) == 0) {
    g = testing::piazzi_visioli_design_plant();
  } else if (state.range(0) == 1) {
    g = testing::eighth_order_plant();
    l = 4;
    tau = 1.0;
  } else {
    CVector<double> z(1), p(9);
    z << C(-1.5, 0);
    p << -1.0, -1.4, -1.8, -2.2, -2.6, -3.0, -3.4, -3.7, -4.0;
    g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
    l = 10;
    tau = 1.0;
  }
  const auto e = InverseExpansion<double>::from_plant(g);
  const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(l, 1.0, tau));
  double estimate = 0;
  for (auto _ : state) {
    const auto a = estimate_accuracy(e, inv);
    estimate = a.tip_error_estimate;
    benchmark::ClobberMemory();
  }
  state.counters["tip_error_estimate"] = benchmark::Counter(estimate);
}
BENCHMARK(BM_estimate_accuracy)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

}  // namespace
