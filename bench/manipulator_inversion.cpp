// The three deformation solvers of De Luca, Panzieri & Ulivi on the FLEXARM
// scenario (45°/90° 7th-order path, T = 2 s, Δ = 0.5 s) and on the three-link
// arm of scenarios/three-link.json (tests/inversion/manipulator_models.hpp):
// CPU time per solve, with iterations and final residual as counters; and
// one CVODE run of the eq. (20) closed loop over the window.
//
// With FLEXINV_EXPORT_FFT=<file>, BM_fft writes its δ on the grid for
// bench/compare_numpy_fft.py: 8 bytes b"FXFFT1\0\0", int64 rows, int64 cols,
// then rows × cols float64, row-major.

#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "flexinv/traj/transition.hpp"
#include "inversion/manipulator_models.hpp"

#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <numbers>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

constexpr double kT = 2.0, kDelta = 0.5;

TipPath flexarm_path() {
  const double d = std::numbers::pi / 180.0;
  const traj::TransitionPolynomial<double> p1(3, 45 * d, kT), p2(3, 90 * d, kT);
  return [p1, p2](double t) {
    TipSample s{VectorXd(2), VectorXd(2), VectorXd(2)};
    s.y << p1.derivative(t, 0), p2.derivative(t, 0);
    s.y_dot << p1.derivative(t, 1), p2.derivative(t, 1);
    s.y_ddot << p1.derivative(t, 2), p2.derivative(t, 2);
    return s;
  };
}

void export_delta(const MatrixXd& d) {
  const char* file = std::getenv("FLEXINV_EXPORT_FFT");
  if (file == nullptr) return;
  std::ofstream out(file, std::ios::binary);
  const char magic[8] = {'F', 'X', 'F', 'F', 'T', '1', 0, 0};
  const std::int64_t rows = d.rows(), cols = d.cols();
  out.write(magic, 8);
  out.write(reinterpret_cast<const char*>(&rows), sizeof rows);
  out.write(reinterpret_cast<const char*>(&cols), sizeof cols);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = d;
  out.write(reinterpret_cast<const char*>(rm.data()), static_cast<std::streamsize>(sizeof(double) * rm.size()));
}

// One benchmark body for every (arm, method): `solve` returns the report.
template <class Solve>
void run(benchmark::State& state, Solve solve) {
  IterationReport r;
  for (auto _ : state) {
    r = solve();
    const double residual = r.final_residual;
    benchmark::DoNotOptimize(residual);  // const: the "+r" form garbles doubles on GCC
  }
  state.counters["iterations"] = r.iterations;
  state.counters["residual_Nm"] = r.final_residual;
  if (r.status != DeformationStatus::converged) state.SkipWithError(r.message.c_str());
}

void BM_regulation(benchmark::State& state) {
  const model::LumpedArm arm = model::flexarm();
  const DeformationDynamics dyn(arm);
  const TipPath path = flexarm_path();
  run(state, [&] { return IterationReport(invert_regulation(dyn, path, kT)); });
}
BENCHMARK(BM_regulation)->Unit(benchmark::kMillisecond);

void BM_fft(benchmark::State& state) {
  const model::LumpedArm arm = model::flexarm();
  const DeformationDynamics dyn(arm);
  const TipPath path = flexarm_path();
  FftSettings s;
  s.samples = static_cast<int>(state.range(0));
  run(state, [&] { return IterationReport(invert_fft(dyn, path, -kDelta, kT + kDelta, s)); });
  export_delta(invert_fft(dyn, path, -kDelta, kT + kDelta, s).delta.samples());
}
BENCHMARK(BM_fft)->Arg(1024)->Arg(2048)->Arg(4096)->Unit(benchmark::kMillisecond);

void BM_ilc(benchmark::State& state) {
  const model::LumpedArm arm = model::flexarm();
  const DeformationDynamics dyn(arm);
  const TipPath path = flexarm_path();
  IlcSettings s;
  s.samples = static_cast<int>(state.range(0));
  run(state, [&] { return IterationReport(invert_ilc(dyn, path, -kDelta, kT + kDelta, s)); });
}
BENCHMARK(BM_ilc)->Arg(1024)->Arg(2048)->Arg(4096)->Unit(benchmark::kMillisecond);

// The three-link arm (scenarios/three-link.json): 0.25/−0.2/0.15 rad in 2 s, Δ = 0.5 s, N = 2048.
void BM_three_link(benchmark::State& state) {
  const model::Manipulator arm(test::three_link_parameters());
  const DeformationDynamics dyn(arm);
  const TipPath path = test::poly7_path(VectorXd::Zero(3), (VectorXd(3) << 0.25, -0.2, 0.15).finished(), kT);
  if (state.range(0) == 0) {
    run(state, [&] { return IterationReport(invert_fft(dyn, path, -kDelta, kT + kDelta)); });
  } else {
    run(state, [&] { return IterationReport(invert_ilc(dyn, path, -kDelta, kT + kDelta)); });
  }
  state.SetLabel(state.range(0) == 0 ? "fft" : "ilc");
}
BENCHMARK(BM_three_link)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_closed_loop_eq20(benchmark::State& state) {
  const model::LumpedArm arm = model::flexarm();
  const DeformationDynamics dyn(arm);
  const TipPath path = flexarm_path();
  const FftResult r = invert_fft(dyn, path, -kDelta, kT + kDelta);
  const PeriodicSignal d = r.delta;
  const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
  sim::PdLoop loop;
  loop.tau_d = [&](double t) { return nom.torque(t); };
  loop.theta_d = [&](double t) { return nom.reference(t).q.head(2).eval(); };
  loop.theta_dot_d = [&](double t) { return nom.reference(t).qdot.head(2).eval(); };
  loop.F_P = Eigen::Vector2d(100, 130).asDiagonal();
  loop.F_D = Eigen::Vector2d(6, 8).asDiagonal();
  const VectorXd x0 = nom.state(-kDelta);
  const sim::InitialState init{-kDelta, x0.head(4), x0.tail(4)};
  const VectorXd times = VectorXd::LinSpaced(601, -kDelta, kT + kDelta);
  long steps = 0;
  for (auto _ : state) {
    const sim::Trajectory tr = sim::simulate(arm, loop, init, times);
    steps = tr.stats.steps;
    benchmark::DoNotOptimize(tr.y.data());
  }
  state.counters["cvode_steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_closed_loop_eq20)->Unit(benchmark::kMillisecond);

}  // namespace
