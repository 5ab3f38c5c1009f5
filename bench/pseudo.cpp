// Benchmarks of the seed problem of Jetto, Orsini & Romagnoli, section V (CA)
// at l = 120, 240, 480 control points: building D and DᵀD, building b and Dᵀb,
// the box-constrained solve alone (cold and warm started), the generic solver
// given H = DᵀD (what a QP peer gets), and the whole pipeline. With
// FLEXINV_EXPORT_LSQ=FILE the l = 120 CA problem (D, b, lo, hi) and the C++
// solution are written to FILE for bench/compare_scipy.py; with
// FLEXINV_EXPORT_QP=DIR the QP at each l for bench/compare_qp.py (formats in
// those scripts).
#include <benchmark/benchmark.h>

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/traj/scurve.hpp"

#include <complex>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <limits>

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

inversion::PseudoSettings<double> paper_settings(int ell, int degree) {
  inversion::PseudoSettings<double> s;
  s.control_points = ell;
  s.degree = degree;
  s.transient_time = 15;  // the paper's settings (now required: no defaults)
  s.sample_step = 0.01;
  s.u_min = -4;
  s.u_max = 4;
  return s;
}

const traj::SCurve<double> kDesired(0.0, 0.3, 0.0, 1.0);
double y_d(double t) { return kDesired(t); }

struct Problem {
  inversion::PseudoInverter<double> inv;
  MatrixXd D;  // dense, only for the plain-solver comparison and the export
  VectorXd b, g, lo, hi;
  Problem(int ell, int degree) : inv(paper_loop(), paper_settings(ell, degree)) {
    D = inv.design_matrix(Approach::constrained);
    b = inv.rhs(Approach::constrained, y_d);
    g = inv.design_apply_transpose(Approach::constrained, b);
    const long n = D.cols();
    lo = VectorXd::Constant(n, -std::numeric_limits<double>::infinity());
    hi = VectorXd::Constant(n, std::numeric_limits<double>::infinity());
    lo.tail(ell).setConstant(-4);
    hi.tail(ell).setConstant(4);
    lo(ell - 1) = hi(ell - 1) = 1.0;  // pinned r~ = y~_d (W_ry(0) = 1)
    lo(n - 1) = hi(n - 1) = 0.0;      // pinned u~ = 0 (W_ru(0) = 0)
  }
};

void export_problem(const Problem& p, const opt::BoxLsqResult<double>& res) {
  const char* path = std::getenv("FLEXINV_EXPORT_LSQ");
  if (path == nullptr || *path == 0) return;
  const MatrixXd& D = p.D;
  std::ofstream f(path, std::ios::binary);
  const std::int64_t m = D.rows(), n = D.cols();
  f.write("FXLSQ1\0\0", 8);
  f.write(reinterpret_cast<const char*>(&m), 8);
  f.write(reinterpret_cast<const char*>(&n), 8);
  auto put = [&](const double* x, std::int64_t k) { f.write(reinterpret_cast<const char*>(x), 8 * k); };
  put(D.data(), m * n);  // column-major
  put(p.b.data(), m);
  put(p.lo.data(), n);
  put(p.hi.data(), n);
  put(res.x.data(), n);
  const double extra[3] = {res.wall_time_s, res.kkt_residual, double(res.iterations)};
  put(extra, 3);
}

// With FLEXINV_EXPORT_QP=DIR, the CA problem at each l is written to DIR/ca_qp_<l>.bin
// for bench/compare_qp.py: the QP min ½ fᵀ G f − gᵀ f, lo ≤ f ≤ hi with G = DᵀD,
// g = Dᵀb (the same H, g and bounds every peer gets), and the C++ solution:
//   8 bytes magic "FXQP1\0\0\0", int64 n, G (n*n float64, column-major), g (n),
//   lo (n), hi (n), x_cpp (n), then [bᵀb, KKT residual of x_cpp, C++ status (0 = optimal)]
void export_qp(const Problem& p, int ell) {
  const char* dir = std::getenv("FLEXINV_EXPORT_QP");
  if (dir == nullptr || *dir == 0) return;
  const MatrixXd G = p.inv.gram(Approach::constrained);
  const double btb = p.b.squaredNorm();
  const auto res = opt::solve_box_lsq_normal<double>(G, p.g, btb, p.lo, p.hi, {}, {}, &p.D, &p.b);
  std::ofstream f(std::string(dir) + "/ca_qp_" + std::to_string(ell) + ".bin", std::ios::binary);
  const std::int64_t n = G.rows();
  f.write("FXQP1\0\0\0", 8);
  f.write(reinterpret_cast<const char*>(&n), 8);
  auto put = [&](const double* x, std::int64_t k) { f.write(reinterpret_cast<const char*>(x), 8 * k); };
  put(G.data(), n * n);
  put(p.g.data(), n);
  put(p.lo.data(), n);
  put(p.hi.data(), n);
  put(res.x.data(), n);
  const double extra[3] = {btb, res.kkt_residual, double(static_cast<int>(res.status))};
  put(extra, 3);
}

// The inverter's constructor: D's structure and CA's factorization (dense
// from the Gram matrix below l = 160, staged from D's rows above).
void BM_BuildDesign(benchmark::State& state) {
  const auto loop = paper_loop();
  const auto s = paper_settings(int(state.range(0)), int(state.range(1)));
  for (auto _ : state) {
    inversion::PseudoInverter<double> inv(loop, s);
    benchmark::DoNotOptimize(&inv);
    benchmark::ClobberMemory();
  }
}

void BM_BuildRhs(benchmark::State& state) {
  const Problem p(int(state.range(0)), int(state.range(1)));
  for (auto _ : state) {
    VectorXd b = p.inv.rhs(Approach::constrained, y_d);
    VectorXd g = p.inv.design_apply_transpose(Approach::constrained, b);
    benchmark::DoNotOptimize(g.data());
  }
}

// The CA solve as the pipeline runs it: Schur-eliminated reference points,
// refinement and objective on D through its structure.
void BM_BoxSolve(benchmark::State& state) {
  const Problem p(int(state.range(0)), int(state.range(1)));
  const auto residual = p.inv.residual(Approach::constrained, p.b);
  opt::BoxLsqResult<double> res;
  for (auto _ : state) {
    res = p.inv.ca_solver().solve(p.g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, residual);
    benchmark::DoNotOptimize(res.x.data());
  }
  state.counters["iterations"] = res.iterations;
  state.counters["guess"] = res.guess_iterations;
  state.counters["kkt"] = res.kkt_residual;
  if (state.range(0) == 120 && state.range(1) == 3) export_problem(p, res);
}

// The generic solver given H = G = DᵀD, g = Dᵀb and the bounds (what a QP
// peer is given): factorization of G included, no refinement on D (the peers
// see no D either). The reference points (no finite bound) are eliminated by
// the solver itself.
void BM_BoxSolveGeneric(benchmark::State& state) {
  const Problem p(int(state.range(0)), int(state.range(1)));
  const MatrixXd G = p.inv.gram(Approach::constrained);
  if (state.range(1) == 3) export_qp(p, int(state.range(0)));
  opt::BoxLsqResult<double> res;
  for (auto _ : state) {
    res = opt::solve_box_lsq_normal<double>(G, p.g, p.b.squaredNorm(), p.lo, p.hi);
    benchmark::DoNotOptimize(res.x.data());
  }
  state.counters["iterations"] = res.iterations;
  state.counters["guess"] = res.guess_iterations;
  state.counters["kkt_rel"] = res.kkt_residual / res.kkt_scale;
}

void BM_BoxSolveWarm(benchmark::State& state) {
  const Problem p(int(state.range(0)), int(state.range(1)));
  const auto residual = p.inv.residual(Approach::constrained, p.b);
  const auto cold = p.inv.ca_solver().solve(p.g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, residual);
  opt::BoxLsqWarmStart<double> warm;
  warm.state = cold.state;  // the active set of a previous, similar solve
  opt::BoxLsqResult<double> res;
  for (auto _ : state) {
    res = p.inv.ca_solver().solve(p.g, p.b.squaredNorm(), p.lo, p.hi, {}, warm, residual);
    benchmark::DoNotOptimize(res.x.data());
  }
  state.counters["iterations"] = res.iterations;
}

void BM_Pipeline(benchmark::State& state) {
  const auto loop = paper_loop();
  const auto s = paper_settings(int(state.range(0)), int(state.range(1)));
  for (auto _ : state) {
    inversion::PseudoInverter<double> inv(loop, s);
    auto sol = inv.solve(Approach::constrained, y_d, 1.0, 0.3);
    benchmark::DoNotOptimize(sol.c_u.data());
  }
}

// The whole pipeline with the factorization forced (range 1: 0 dense, 1 staged):
// where PseudoFactorization::automatic switches (ℓ ≥ 160).
void BM_PipelineFactorization(benchmark::State& state) {
  const auto loop = paper_loop();
  auto s = paper_settings(int(state.range(0)), 3);
  s.factorization = state.range(1) == 0 ? inversion::PseudoFactorization::dense : inversion::PseudoFactorization::staged;
  for (auto _ : state) {
    inversion::PseudoInverter<double> inv(loop, s);
    auto sol = inv.solve(Approach::constrained, y_d, 1.0, 0.3);
    benchmark::DoNotOptimize(sol.c_u.data());
  }
}

// One CA transition on an inverter built once (b, Dᵀb and the solve): the
// C++ side of PseudoInverter.solve called from Python (bench/python_overhead.py).
void BM_SolveTransition(benchmark::State& state) {
  const inversion::PseudoInverter<double> inv(paper_loop(), paper_settings(int(state.range(0)), int(state.range(1))));
  for (auto _ : state) {
    auto sol = inv.solve(Approach::constrained, y_d, 1.0, 0.3);
    benchmark::DoNotOptimize(sol.c_u.data());
  }
}

}  // namespace

BENCHMARK(BM_BuildDesign)->Args({120, 3})->Args({120, 5})->Args({123, 3})->Args({240, 3})->Args({480, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BuildRhs)->Args({120, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BoxSolve)->Args({120, 3})->Args({120, 5})->Args({240, 3})->Args({480, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BoxSolveGeneric)->Args({120, 3})->Args({240, 3})->Args({480, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BoxSolveWarm)->Args({120, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SolveTransition)->Args({120, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pipeline)->Args({120, 3})->Args({240, 3})->Args({480, 3})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PipelineFactorization)
    ->ArgsProduct({{120, 160, 200, 240, 320, 480}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
