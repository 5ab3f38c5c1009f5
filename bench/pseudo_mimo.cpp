// Benchmarks of the MIMO B-spline pseudo-inversion (inversion/pseudo_mimo.hpp)
// on the coupled 2-input 2-output loop of tests/inversion/pseudo_mimo.cpp
// (7 states, t_t = 12 s, t_s' = 0.02 s: m = 601 samples) at l = 60 and 120
// control points per channel: the design build (D's structure, DᵀD, the Schur
// factorization), one CA solve (box on each channel's û), one UA solve and one
// CA solve with EffortBound::samples. Beside them, the SISO PseudoInverter on a
// 4-state loop with the same l, t_t, t_s' for the ratio.
#include <benchmark/benchmark.h>

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/pseudo_mimo.hpp"
#include "flexinv/traj/scurve.hpp"

using namespace flexinv;
using inversion::Approach;

namespace {

// The coupled loop of tests/inversion/pseudo_mimo.cpp (default parameters).
lti::StateSpace<double> coupled_loop() {
  MatrixXd Ap = MatrixXd::Zero(5, 5);
  Ap.block(0, 0, 2, 2) << 0, 1, -16, -0.8;
  Ap(2, 2) = -0.8;
  Ap.block(3, 3, 2, 2) << 0, 1, -81, -0.9;
  MatrixXd Bp(5, 2);
  Bp << 0, 0, 1, 0.3, 0.2, 1, 0, 0, 0.5, 1;
  MatrixXd Cp(2, 5);
  Cp << 16, 0, 0.3, 8.1, 0, 2, 0, 0.8, 40.5, 0;
  const MatrixXd Ki = 0.4 * (-Cp * Ap.partialPivLu().solve(Bp)).inverse();
  MatrixXd Kx = MatrixXd::Zero(2, 5);
  Kx(0, 1) = 0.6;
  Kx(1, 4) = 0.4;
  MatrixXd A = MatrixXd::Zero(7, 7);
  A.topLeftCorner(5, 5) = Ap - Bp * Kx;
  A.topRightCorner(5, 2) = Bp * Ki;
  A.bottomLeftCorner(2, 5) = -Cp;
  MatrixXd B = MatrixXd::Zero(7, 2);
  B.bottomRows(2).setIdentity();
  MatrixXd C = MatrixXd::Zero(4, 7);
  C.topLeftCorner(2, 5) = Cp;
  C.bottomLeftCorner(2, 5) = -Kx;
  C.bottomRightCorner(2, 2) = Ki;
  return lti::StateSpace<double>(A, B, C, MatrixXd::Zero(4, 2));
}

// A SISO loop (tests/inversion/pseudo.cpp's small_loop).
lti::StateSpace<double> siso_loop() {
  MatrixXd A(4, 4), B(4, 1), C(2, 4);
  A << -1.0, 0.3, 0.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, 0.0, -0.4, 9.0, 0.0, 0.0, -9.0, -0.4;
  B << 0.2, 1.0, 0.0, 1.0;
  C << 1.0, 0.5, 0.2, -0.1, -0.3, 0.0, 1.0, 0.4;
  C.row(0) /= -(C.row(0) * A.partialPivLu().solve(B))(0, 0);
  return lti::StateSpace<double>(A, B, C, MatrixXd::Zero(2, 1));
}

// Boxes as in the test's CA case (they bind on both channels).
inversion::MimoPseudoSettings<double> mimo_settings(int ell, inversion::EffortBound eb) {
  inversion::MimoPseudoSettings<double> s;
  s.control_points = ell;
  s.transient_time = 12.0;
  s.sample_step = 0.02;
  s.u_max = Vector<double>(2);
  s.u_max << 1.5455, 1.0641;
  s.u_min = -s.u_max;
  s.effort_bound = eb;
  return s;
}

const traj::SCurve<double> kA(0.0, 1.0, 0.0, 1.0), kB(0.0, 1.0, 0.0, -0.5);
VectorXd y_d(double t) {
  VectorXd v(2);
  v << kA(t), kB(t);
  return v;
}
VectorXd y_final() {
  VectorXd v(2);
  v << 1.0, -0.5;
  return v;
}

void BM_MimoDesign(benchmark::State& st) {
  const auto sys = coupled_loop();
  const auto s = mimo_settings(static_cast<int>(st.range(0)), inversion::EffortBound::control_points);
  for (auto _ : st) {
    inversion::MimoPseudoInverter<double> inv(sys, s);
    benchmark::DoNotOptimize(&inv);
  }
}
BENCHMARK(BM_MimoDesign)->Arg(60)->Arg(120)->Unit(benchmark::kMillisecond);

void BM_MimoSolve(benchmark::State& st, Approach a, inversion::EffortBound eb) {
  const inversion::MimoPseudoInverter<double> inv(coupled_loop(), mimo_settings(static_cast<int>(st.range(0)), eb));
  const VectorXd yf = y_final();
  int iterations = 0;
  for (auto _ : st) {
    const auto sol = inv.solve(a, y_d, yf, 1.0);
    if (!sol.ok()) st.SkipWithError(sol.message.c_str());
    iterations = sol.iterations;
    benchmark::DoNotOptimize(sol.box.x.data());
  }
  st.counters["active_set_changes"] = iterations;
}
BENCHMARK_CAPTURE(BM_MimoSolve, ca, Approach::constrained, inversion::EffortBound::control_points)
    ->Arg(60)->Arg(120)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MimoSolve, ua, Approach::unconstrained, inversion::EffortBound::control_points)
    ->Arg(60)->Arg(120)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MimoSolve, ca_samples, Approach::constrained, inversion::EffortBound::samples)
    ->Arg(60)->Unit(benchmark::kMillisecond);

// The SISO class on a 4-state loop with the same l, t_t, t_s' (no bounds: the solve
// then does the same factor-and-refine work as an inactive box).
inversion::PseudoSettings<double> siso_settings(int ell) {
  inversion::PseudoSettings<double> s;
  s.control_points = ell;
  s.transient_time = 12.0;
  s.sample_step = 0.02;
  return s;
}

void BM_SisoDesign(benchmark::State& st) {
  const auto sys = siso_loop();
  const auto s = siso_settings(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    inversion::PseudoInverter<double> inv(sys, s);
    benchmark::DoNotOptimize(&inv);
  }
}
BENCHMARK(BM_SisoDesign)->Arg(60)->Arg(120)->Unit(benchmark::kMillisecond);

void BM_SisoSolveCA(benchmark::State& st) {
  const inversion::PseudoInverter<double> inv(siso_loop(), siso_settings(static_cast<int>(st.range(0))));
  auto f = [](double t) { return kA(t); };
  for (auto _ : st) {
    const auto sol = inv.solve(Approach::constrained, f, 1.0, 1.0);
    benchmark::DoNotOptimize(sol.box.x.data());
  }
}
BENCHMARK(BM_SisoSolveCA)->Arg(60)->Arg(120)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
