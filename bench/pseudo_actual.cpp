// The constrained approach of Jetto, Orsini & Romagnoli, section V, with the
// actual input bounded at every sample (EffortBound::samples: 1501 rows on top
// of the û box, solved by opt::lsq_linear_ineq on D's structured rows) beside
// the paper's formulation (û's control points only, opt::BoxLsqSchur). Solve
// only: D and its Gram matrix are built once outside the timed loop.
#include <benchmark/benchmark.h>

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/traj/scurve.hpp"

#include <complex>

using namespace flexinv;
using inversion::Approach;

namespace {

lti::StateSpace<double> paper_loop() {
  VectorXd num(5), den(7);
  num << -0.295, 0, 98.736, 0, 3331956.636;
  den << 1, 0, 19015.243, 0, 25179356.808, 0, 0;
  const auto plant = lti::to_state_space(lti::TransferFunction<double>::from_coefficients(num, den));
  using C = std::complex<double>;
  CVector<double> poles(7);
  poles << C(-573.2), C(-3.435, 60), C(-3.435, -60), C(-3.445, 3.456), C(-3.445, -3.456), C(-0.5858), C(-1);
  return lti::servo_design(plant, poles).closed_loop;
}

inversion::PseudoSettings<double> settings(inversion::EffortBound eb) {
  inversion::PseudoSettings<double> s;
  s.control_points = 120;
  s.transient_time = 15;
  s.sample_step = 0.01;
  s.u_min = -4;
  s.u_max = 4;
  s.effort_bound = eb;
  return s;
}

const traj::SCurve<double> kDesired(0.0, 0.3, 0.0, 1.0);
double y_d(double t) { return kDesired(t); }

void solve(benchmark::State& state, inversion::EffortBound eb) {
  const inversion::PseudoInverter<double> inv(paper_loop(), settings(eb));
  int iterations = 0;
  for (auto _ : state) {
    const auto sol = inv.solve(Approach::constrained, y_d, 1.0, 0.3);
    iterations = eb == inversion::EffortBound::samples ? sol.ineq.iterations : sol.box.iterations;
    benchmark::DoNotOptimize(sol.c_r.data());
  }
  state.counters["active_set_changes"] = iterations;
}

void BM_SolvePaperFormulation(benchmark::State& state) { solve(state, inversion::EffortBound::control_points); }
void BM_SolveActualInputBounded(benchmark::State& state) { solve(state, inversion::EffortBound::samples); }

}  // namespace

BENCHMARK(BM_SolvePaperFormulation)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SolveActualInputBounded)->Unit(benchmark::kMillisecond);
