// The CVODE wrapper: accuracy against closed forms, statistics, every failure
// as SolverError (flag name + time), exceptions from the RHS rethrown, bad
// settings and grids rejected before CVODE runs, and bit-for-bit equality with
// a stock CVODE run (this file links SUNDIALS itself, tests/CMakeLists.txt).

#include "flexinv/error.hpp"
#include "flexinv/sim/cvode.hpp"

#include <catch2/catch.hpp>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>
#include <string>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::sim;

namespace {

// Harmonic oscillator ẍ = −ω² x − 2ζω ẋ, closed-form solution from x(0)=1, ẋ(0)=0.
struct Oscillator {
  double w = 7.0, z = 0.05;
  OdeRhs rhs() const {
    return [w = w, z = z](double, const VectorXd& x, VectorXd& xd) {
      xd(0) = x(1);
      xd(1) = -w * w * x(0) - 2 * z * w * x(1);
    };
  }
  double exact(double t) const {
    const double wd = w * std::sqrt(1 - z * z);
    return std::exp(-z * w * t) * (std::cos(wd * t) + z * w / wd * std::sin(wd * t));
  }
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("CVODE matches a damped oscillator's closed form to its tolerance", "[sim][cvode]") {
  const Oscillator osc;
  const VectorXd times = VectorXd::LinSpaced(101, 0.0, 5.0);
  for (Method method : {Method::bdf, Method::adams}) {
    for (double rtol : {1e-6, 1e-10}) {
      CvodeSettings s;
      s.method = method;
      s.rtol = rtol;
      s.atol = rtol * 1e-2;
      const CvodeResult r = integrate(osc.rhs(), 0.0, VectorXd::Unit(2, 0), times, s);
      double err = 0;
      for (Eigen::Index k = 0; k < times.size(); ++k)
        err = std::max(err, std::abs(r.x(0, k) - osc.exact(times(k))));
      CAPTURE(to_string(method), rtol, err, r.stats.steps);
      // Global error of a 5 s run stays within a couple of orders of rtol.
      CHECK(err < 300 * rtol);
      CHECK(err > 0.0);
      CHECK(r.x(0, 0) == 1.0);  // the time equal to t0 returns x0
      CHECK(r.stats.steps > 10);
      CHECK(r.stats.rhs_evaluations >= r.stats.steps);
      CHECK(r.stats.wall_time_s > 0.0);
      CHECK(r.stats.last_step > 0.0);
    }
  }
}

TEST_CASE("CVODE scalar decay: rtol 1e-10 gives ~1e-9 agreement", "[sim][cvode]") {
  const OdeRhs f = [](double t, const VectorXd& x, VectorXd& xd) { xd(0) = -2.0 * x(0) + std::sin(t); };
  // x(t) = (2 sin t − cos t)/5 + (6/5) e^{−2t} from x(0) = 1.
  const VectorXd times = VectorXd::LinSpaced(21, 0.5, 10.0);
  CvodeSettings s;
  s.rtol = 1e-10;
  s.atol = 1e-12;
  const CvodeResult r = integrate(f, 0.0, VectorXd::Ones(1), times, s);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const double t = times(k);
    err = std::max(err, std::abs(r.x(0, k) - ((2 * std::sin(t) - std::cos(t)) / 5 +
                                              1.2 * std::exp(-2 * t))));
  }
  CAPTURE(err);
  CHECK(err < 1e-8);
}

TEST_CASE("CVODE failures become SolverError naming the flag and the time", "[sim][cvode]") {
  const Oscillator osc;
  const VectorXd times = VectorXd::LinSpaced(3, 1.0, 10.0);

  SECTION("max_steps = 10") {
    CvodeSettings s;
    s.max_steps = 10;
    try {
      integrate(osc.rhs(), 0.0, VectorXd::Unit(2, 0), times, s);
      FAIL("no SolverError");
    } catch (const flexinv::SolverError& e) {
      const std::string msg = e.what();
      CAPTURE(msg);
      CHECK(contains(msg, "CVode"));
      CHECK(contains(msg, "CV_TOO_MUCH_WORK"));
      CHECK(contains(msg, "at t = "));
      CHECK(contains(msg, "max_steps"));
    }
  }

  SECTION("finite-time blow-up x' = x^2 (x(t) = 1/(1 - t))") {
    const OdeRhs f = [](double, const VectorXd& x, VectorXd& xd) { xd(0) = x(0) * x(0); };
    CvodeSettings s;
    s.max_steps = 5000;
    try {
      integrate(f, 0.0, VectorXd::Ones(1), VectorXd::LinSpaced(2, 0.5, 2.0), s);
      FAIL("no SolverError");
    } catch (const flexinv::SolverError& e) {
      const std::string msg = e.what();
      CAPTURE(msg);
      CHECK(contains(msg, "CV_"));
      // The failure time is reported; it lies just before the pole at t = 1.
      const auto pos = msg.find("at t = ");
      REQUIRE(pos != std::string::npos);
      const double t_fail = std::stod(msg.substr(pos + 7));
      CHECK(t_fail > 0.99);
      CHECK(t_fail < 1.0);
    }
  }
}

TEST_CASE("an exception thrown by the RHS is rethrown after CVode returns", "[sim][cvode]") {
  int calls_after = 0;
  const OdeRhs f = [&](double t, const VectorXd& x, VectorXd& xd) {
    if (t > 0.5) {
      ++calls_after;
      throw std::domain_error("model left its domain at t > 0.5");
    }
    xd = -x;
  };
  try {
    integrate(f, 0.0, VectorXd::Ones(2), VectorXd::LinSpaced(2, 0.25, 1.0));
    FAIL("no exception");
  } catch (const std::domain_error& e) {
    CHECK(std::string(e.what()) == "model left its domain at t > 0.5");
  }
  CHECK(calls_after == 1);  // CVODE stopped at the first failing call

  // A flexinv::Error from the RHS keeps its type too.
  const OdeRhs g = [](double, const VectorXd&, VectorXd&) {
    throw flexinv::DimensionError("signal has size 3, expected 2");
  };
  CHECK_THROWS_AS(integrate(g, 0.0, VectorXd::Ones(2), VectorXd::Ones(1)), flexinv::DimensionError);
}

TEST_CASE("bad settings and time grids throw before CVODE runs", "[sim][cvode]") {
  const Oscillator osc;
  const VectorXd x0 = VectorXd::Unit(2, 0);
  const VectorXd grid = VectorXd::LinSpaced(5, 0.0, 1.0);
  auto throws_with = [&](const CvodeSettings& s, const VectorXd& times, double t0,
                         const std::string& part) {
    try {
      integrate(osc.rhs(), t0, x0, times, s);
      return std::string("no exception");
    } catch (const flexinv::InvalidArgument& e) {
      return contains(e.what(), part) ? std::string("ok") : std::string(e.what());
    }
  };
  CvodeSettings s;
  s.rtol = 0.0;
  CHECK(throws_with(s, grid, 0.0, "rtol must be > 0 (got 0)") == "ok");
  s.rtol = -1e-6;
  CHECK(throws_with(s, grid, 0.0, "rtol must be > 0 (got -1e-06)") == "ok");
  s = {};
  s.atol = std::nan("");
  CHECK(throws_with(s, grid, 0.0, "atol must be > 0") == "ok");
  s = {};
  s.max_steps = 0;
  CHECK(throws_with(s, grid, 0.0, "max_steps must be > 0 (got 0)") == "ok");
  s = {};
  s.max_step = -1;
  CHECK(throws_with(s, grid, 0.0, "max_step must be >= 0") == "ok");
  s = {};
  s.max_order = 6;
  CHECK(throws_with(s, grid, 0.0, "max_order must be in [0, 5] for bdf (got 6)") == "ok");
  s = {};
  CHECK(throws_with(s, VectorXd(), 0.0, "output time grid is empty") == "ok");
  VectorXd unsorted(3);
  unsorted << 0.1, 0.3, 0.2;
  CHECK(throws_with(s, unsorted, 0.0, "strictly increasing") == "ok");
  VectorXd dup(3);
  dup << 0.1, 0.2, 0.2;
  CHECK(throws_with(s, dup, 0.0, "strictly increasing") == "ok");
  CHECK(throws_with(s, grid, 0.5, "first output time must be >= t0 = 0.5 (got 0)") == "ok");
  VectorXd nan_grid = grid;
  nan_grid(2) = std::nan("");
  CHECK(throws_with(s, nan_grid, 0.0, "output time 2 must be finite") == "ok");
  CHECK_THROWS_AS(integrate(osc.rhs(), 0.0, VectorXd(), grid), flexinv::InvalidArgument);
  VectorXd bad_x0 = x0;
  bad_x0(1) = std::nan("");
  CHECK_THROWS_AS(integrate(osc.rhs(), 0.0, bad_x0, grid), flexinv::InvalidArgument);
  CHECK_THROWS_AS(integrate(OdeRhs(), 0.0, x0, grid), flexinv::InvalidArgument);
}

TEST_CASE("breakpoints: CVODE stops and restarts at input discontinuities", "[sim][cvode]") {
  // ẋ = −2x + H(t − tb), x(0) = 1: x = e^{−2t} + (1 − e^{−2(t − tb)})/2 after tb.
  for (double tb : {0.3137, 0.5}) {  // between output times, and on one
    const OdeRhs f = [tb](double t, const VectorXd& x, VectorXd& xd) {
      xd(0) = -2.0 * x(0) + (t >= tb ? 1.0 : 0.0);
    };
    auto exact = [tb](double t) {
      return std::exp(-2 * t) + (t > tb ? 0.5 * (1 - std::exp(-2 * (t - tb))) : 0.0);
    };
    const VectorXd times = VectorXd::LinSpaced(11, 0.0, 2.0);
    CvodeSettings s;
    s.rtol = 1e-10;
    s.atol = 1e-12;
    s.breakpoints = {-1.0, tb, 5.0};  // outside (t0, last time) are ignored
    const CvodeResult with = integrate(f, 0.0, VectorXd::Ones(1), times, s);
    s.breakpoints.clear();
    const CvodeResult without = integrate(f, 0.0, VectorXd::Ones(1), times, s);
    double err_with = 0, err_without = 0;
    for (Eigen::Index k = 0; k < times.size(); ++k) {
      err_with = std::max(err_with, std::abs(with.x(0, k) - exact(times(k))));
      err_without = std::max(err_without, std::abs(without.x(0, k) - exact(times(k))));
    }
    CAPTURE(tb, err_with, err_without, with.stats.steps, without.stats.steps,
            with.stats.rhs_evaluations, without.stats.rhs_evaluations);
    CHECK(err_with < 5e-9);
    CHECK(with.stats.steps > 20);  // counters summed over the restart
    CHECK(with.stats.rhs_evaluations > with.stats.steps);
  }
  CvodeSettings s;
  s.breakpoints = {std::nan("")};
  CHECK_THROWS_AS(integrate(Oscillator{}.rhs(), 0.0, VectorXd::Unit(2, 0), VectorXd::Ones(1), s),
                  flexinv::InvalidArgument);
}

namespace {

// ẍ + 2ζω ẋ + ω² x = u(t), u piecewise constant (levels[k] on [b_k, b_{k+1})),
// integrated exactly: on each piece x − u/ω² follows the damped oscillator's
// closed-form transition matrix. An independent path from CVODE.
struct JumpingOscillator {
  double w = 9.0, z = 0.03;
  std::vector<double> jumps;   // sorted switching times
  std::vector<double> levels;  // levels.size() == jumps.size() + 1

  double input(double t) const {
    const auto k = std::upper_bound(jumps.begin(), jumps.end(), t) - jumps.begin();
    return levels[static_cast<std::size_t>(k)];
  }
  // Exact state from x(t0) = x0 to time t.
  Eigen::Vector2d exact(double t0, Eigen::Vector2d x, double t) const {
    const double a = z * w, wd = w * std::sqrt(1 - z * z);
    auto propagate = [&](Eigen::Vector2d s, double dt, double u) {
      const double xp = u / (w * w);
      s(0) -= xp;
      const double e = std::exp(-a * dt), c = std::cos(wd * dt), sn = std::sin(wd * dt);
      Eigen::Matrix2d P;
      P << c + a / wd * sn, sn / wd, -w * w / wd * sn, c - a / wd * sn;
      s = e * (P * s);
      s(0) += xp;
      return s;
    };
    double tc = t0;
    for (double b : jumps) {
      if (b <= tc) continue;
      if (b >= t) break;
      x = propagate(x, b - tc, input(tc));
      tc = b;
    }
    return propagate(x, t - tc, input(tc));
  }
};

}  // namespace

TEST_CASE("breakpoints are honoured on every output grid, in any order", "[sim][cvode]") {
  // Sweep: 16 output grids (uniform of several densities, random, one with
  // output times on the jumps) × 5 breakpoint sets (sorted, unsorted, with
  // duplicates and out-of-range entries, a jump right after t0, a jump just
  // before the last output), against the exact piecewise response.
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double t0 = 0.0, T = 3.0;
  std::vector<VectorXd> grids;
  for (int n : {1, 2, 3, 4, 6, 9, 13, 31, 61, 150, 301})
    grids.push_back(VectorXd::LinSpaced(n, T / n, T));
  for (int g = 0; g < 4; ++g) {
    std::vector<double> pts;
    for (int i = 0; i < 5 + 9 * g; ++i) pts.push_back(T * U(rng));
    pts.push_back(T);
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    grids.push_back(Eigen::Map<VectorXd>(pts.data(), static_cast<Eigen::Index>(pts.size())));
  }
  grids.push_back((VectorXd(5) << 0.0, 0.7, 1.3, 2.2, T).finished());  // starts at t0, hits jumps
  REQUIRE(grids.size() == 16);
  // LinSpaced(150, …) puts 0.7000000000000001 next to the breakpoint 0.7 (a
  // gap CVODE refuses, CV_TOO_CLOSE): such times count as the breakpoint.
  REQUIRE(grids[9](34) != 0.7);
  REQUIRE(std::abs(grids[9](34) - 0.7) < 1e-15);

  std::vector<std::vector<double>> sets = {
      {0.7, 1.3, 2.2},                       // sorted
      {2.2, 0.7, 1.3},                       // unsorted
      {1.3, 0.7, 1.3, -2.0, 0.0, 2.2, T, 7.0, 0.7},  // duplicates, t0, t_last, outside
      {1e-3, 0.31, 0.3100001, 2.95},         // right after t0, two close jumps
      {2.9999, 1.0 / 3, 0.05},               // just before the last output
  };
  int cases = 0;
  for (const auto& set : sets) {
    std::vector<double> jumps;
    for (double b : set)
      if (b > t0 && b < T) jumps.push_back(b);
    std::sort(jumps.begin(), jumps.end());
    jumps.erase(std::unique(jumps.begin(), jumps.end()), jumps.end());
    JumpingOscillator osc;
    osc.jumps = jumps;
    for (std::size_t k = 0; k <= jumps.size(); ++k)
      osc.levels.push_back(30.0 * (U(rng) - 0.5));
    const OdeRhs f = [&osc](double t, const VectorXd& x, VectorXd& xd) {
      xd(0) = x(1);
      xd(1) = osc.input(t) - osc.w * osc.w * x(0) - 2 * osc.z * osc.w * x(1);
    };
    for (const VectorXd& times : grids) {
      CvodeSettings s;
      s.rtol = 1e-10;
      s.atol = 1e-12;
      s.breakpoints = set;
      const Eigen::Vector2d x0(0.1, -0.5);
      CvodeResult r;
      REQUIRE_NOTHROW(r = integrate(f, t0, x0, times, s));
      double err = 0, scale = 1.0;
      for (Eigen::Index k = 0; k < times.size(); ++k) {
        const Eigen::Vector2d xe = osc.exact(t0, x0, times(k));
        err = std::max(err, (r.x.col(k) - xe).cwiseAbs().maxCoeff());
        scale = std::max(scale, xe.cwiseAbs().maxCoeff());
      }
      // Breakpoints at or beyond the last output time are not needed.
      const auto used = std::count_if(jumps.begin(), jumps.end(),
                                      [&](double b) { return b < times(times.size() - 1); });
      CAPTURE(cases, times.size(), times(0), err, scale, r.stats.steps, r.stats.restarts);
      // rtol 1e-10 with up to four restarts at order 1: global error up to
      // ~2e-8 of the state size (measured 2.1e-8 x max|x| in set 4).
      CHECK(err < 5e-8 * scale);
      CHECK(r.stats.restarts == used);
      ++cases;
    }
  }
  CHECK(cases == 80);
}

TEST_CASE("per-state absolute tolerances (CVodeSVtolerances)", "[sim][cvode]") {
  // Two decoupled oscillators at amplitudes 1e-9 and 1e3 (a modal amplitude
  // beside an angle in degrees): one scalar atol cannot suit both.
  const double w1 = 5.0, w2 = 3.0;
  const OdeRhs f = [=](double, const VectorXd& x, VectorXd& xd) {
    xd(0) = x(1);
    xd(1) = -w1 * w1 * x(0);
    xd(2) = x(3);
    xd(3) = -w2 * w2 * x(2);
  };
  const double a = 1e-9, b = 1e3;
  VectorXd x0(4);
  x0 << a, 0, b, 0;
  const VectorXd times = VectorXd::LinSpaced(41, 0.25, 10.0);
  auto rel_err_small = [&](const CvodeResult& r) {
    double e = 0;
    for (Eigen::Index k = 0; k < times.size(); ++k)
      e = std::max(e, std::abs(r.x(0, k) - a * std::cos(w1 * times(k))) / a);
    return e;
  };
  CvodeSettings scalar;
  scalar.rtol = 1e-8;
  scalar.atol = 1e-6;  // right for the large state, blind to the small one
  CvodeSettings vec = scalar;
  vec.atol_per_state = (VectorXd(4) << 1e-8 * a, 1e-8 * a * w1, 1e-6, 1e-6 * w2).finished();
  const CvodeResult rs = integrate(f, 0.0, x0, times, scalar);
  const CvodeResult rv = integrate(f, 0.0, x0, times, vec);
  CAPTURE(rel_err_small(rs), rel_err_small(rv), rs.stats.steps, rv.stats.steps);
  CHECK(rel_err_small(rv) < 1e-5);
  CHECK(rel_err_small(rs) > 10 * rel_err_small(rv));

  // Equal entries give the scalar run exactly.
  CvodeSettings same = scalar;
  same.atol_per_state = VectorXd::Constant(4, scalar.atol);
  const CvodeResult re = integrate(f, 0.0, x0, times, same);
  CHECK((re.x - rs.x).cwiseAbs().maxCoeff() == 0.0);
  CHECK(re.stats.steps == rs.stats.steps);

  same.atol_per_state = VectorXd::Constant(3, 1e-8);
  CHECK_THROWS_WITH(integrate(f, 0.0, x0, times, same), Catch::Contains("atol_per_state"));
  same.atol_per_state = (VectorXd(4) << 1e-8, -1.0, 1e-8, 1e-8).finished();
  CHECK_THROWS_WITH(integrate(f, 0.0, x0, times, same),
                    Catch::Contains("atol_per_state[1] must be > 0 (got -1)"));
}

TEST_CASE("a supplied Jacobian: same trajectory as difference quotients, fewer f calls",
          "[sim][cvode]") {
  // Van der Pol, μ = 5 (mildly stiff): J = [0 1; −1 − 2μ x y, μ (1 − x²)].
  const double mu = 5.0;
  const OdeRhs f = [=](double, const VectorXd& x, VectorXd& xd) {
    xd(0) = x(1);
    xd(1) = mu * (1 - x(0) * x(0)) * x(1) - x(0);
  };
  int jac_calls = 0;
  const OdeJacobian jac = [&](double, const VectorXd& x, MatrixXd& J) {
    ++jac_calls;
    J << 0, 1, -1 - 2 * mu * x(0) * x(1), mu * (1 - x(0) * x(0));
  };
  const VectorXd times = VectorXd::LinSpaced(101, 0.1, 10.0);
  const VectorXd x0 = (VectorXd(2) << 2.0, 0.0).finished();
  CvodeSettings s;
  s.rtol = 1e-10;
  s.atol = 1e-12;
  const CvodeResult exact = integrate(f, jac, 0.0, x0, times, s);
  const int exact_calls = jac_calls;
  s.jacobian = JacobianMode::finite_difference;
  const CvodeResult fd = integrate(f, jac, 0.0, x0, times, s);
  CAPTURE(exact.stats.steps, fd.stats.steps, exact.stats.rhs_evaluations,
          fd.stats.rhs_evaluations, exact.stats.jacobian_evaluations);
  CHECK(exact_calls == exact.stats.jacobian_evaluations);
  CHECK(exact_calls > 0);
  CHECK(jac_calls == exact_calls);  // finite_difference never calls jac
  CHECK((exact.x - fd.x).cwiseAbs().maxCoeff() < 1e-7);
  CHECK(exact.stats.rhs_evaluations < fd.stats.rhs_evaluations);
  // A Jacobian that throws is rethrown like the right-hand side's errors.
  const OdeJacobian bad = [](double, const VectorXd&, MatrixXd&) {
    throw flexinv::DimensionError("jacobian failed");
  };
  s.jacobian = JacobianMode::exact;
  CHECK_THROWS_AS(integrate(f, bad, 0.0, x0, times, s), flexinv::DimensionError);
}

TEST_CASE("fixed-point iteration (no Jacobian, no linear solve) on a non-stiff problem",
          "[sim][cvode]") {
  const Oscillator osc;
  const VectorXd times = VectorXd::LinSpaced(101, 0.0, 5.0);
  CvodeSettings s;
  s.method = Method::adams;
  s.nonlinear_solver = NonlinearSolver::fixed_point;
  s.rtol = 1e-10;
  s.atol = 1e-12;
  s.breakpoints = {2.5};
  const CvodeResult r = integrate(osc.rhs(), 0.0, VectorXd::Unit(2, 0), times, s);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k)
    err = std::max(err, std::abs(r.x(0, k) - osc.exact(times(k))));
  CAPTURE(err, r.stats.steps, r.stats.rhs_evaluations);
  CHECK(err < 300 * s.rtol);
  CHECK(r.stats.jacobian_evaluations == 0);
  CHECK(r.stats.restarts == 1);
  CHECK(to_string(NonlinearSolver::fixed_point) == "fixed_point");
}

// integrate() runs CVODE with its own one-pass error weights and serial
// N_Vector operations (src/sim/cvode.cpp); they must give exactly the stock
// SUNDIALS run: the same program written directly against CVODE with
// N_VNew_Serial and CVodeSStolerances / CVodeSVtolerances, compared bit for
// bit (a nonlinear, damped 4-state system; difference-quotient Jacobian, so
// CVODE's own dense DQ Jacobian also runs through the replaced operations).
namespace {
int stock_rhs(realtype, N_Vector y, N_Vector ydot, void*) {
  const double* x = N_VGetArrayPointer_Serial(y);
  double* xd = N_VGetArrayPointer_Serial(ydot);
  xd[0] = x[1];
  xd[1] = -40.0 * std::sin(x[0]) - 0.3 * x[1] + 5.0 * (x[2] - x[0]);
  xd[2] = x[3];
  xd[3] = -900.0 * x[2] - 0.8 * x[3] + 30.0 * std::cos(x[0]) * x[1] * x[1];
  return 0;
}
MatrixXd stock_run(int method, const VectorXd& x0, const VectorXd& times, double rtol, double atol,
                   const VectorXd& atol_vec, long& steps) {
  SUNContext ctx = nullptr;
  REQUIRE(SUNContext_Create(nullptr, &ctx) == 0);
  const auto n = static_cast<sunindextype>(x0.size());
  N_Vector y = N_VNew_Serial(n, ctx);
  for (sunindextype i = 0; i < n; ++i) N_VGetArrayPointer_Serial(y)[i] = x0(i);
  void* mem = CVodeCreate(method, ctx);
  REQUIRE(CVodeInit(mem, stock_rhs, 0.0, y) == 0);
  N_Vector av = nullptr;
  if (atol_vec.size() != 0) {
    av = N_VNew_Serial(n, ctx);
    for (sunindextype i = 0; i < n; ++i) N_VGetArrayPointer_Serial(av)[i] = atol_vec(i);
    REQUIRE(CVodeSVtolerances(mem, rtol, av) == 0);
  } else {
    REQUIRE(CVodeSStolerances(mem, rtol, atol) == 0);
  }
  SUNMatrix a = SUNDenseMatrix(n, n, ctx);
  SUNLinearSolver ls = SUNLinSol_Dense(y, a, ctx);
  REQUIRE(CVodeSetLinearSolver(mem, ls, a) == 0);
  REQUIRE(CVodeSetMaxNumSteps(mem, CvodeSettings{}.max_steps) == 0);
  MatrixXd out(x0.size(), times.size());
  realtype t = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    REQUIRE(CVode(mem, times(k), y, &t, CV_NORMAL) >= 0);
    for (sunindextype i = 0; i < n; ++i) out(i, k) = N_VGetArrayPointer_Serial(y)[i];
  }
  CVodeGetNumSteps(mem, &steps);
  CVodeFree(&mem);
  SUNLinSolFree(ls);
  SUNMatDestroy(a);
  if (av) N_VDestroy(av);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  return out;
}
}  // namespace

TEST_CASE("integrate equals a stock CVODE run bit for bit (error weights, vector operations)", "[sim][cvode]") {
  const OdeRhs f = [](double t, const VectorXd& x, VectorXd& xd) {
    (void)t;
    xd(0) = x(1);
    xd(1) = -40.0 * std::sin(x(0)) - 0.3 * x(1) + 5.0 * (x(2) - x(0));
    xd(2) = x(3);
    xd(3) = -900.0 * x(2) - 0.8 * x(3) + 30.0 * std::cos(x(0)) * x(1) * x(1);
  };
  const VectorXd x0 = (VectorXd(4) << 1.2, -0.5, 0.01, 0.3).finished();
  const VectorXd times = VectorXd::LinSpaced(97, 0.013, 4.0);
  for (const int method : {CV_BDF, CV_ADAMS}) {
    for (const bool per_state : {false, true}) {
      CvodeSettings s;
      s.method = method == CV_BDF ? Method::bdf : Method::adams;
      s.jacobian = JacobianMode::finite_difference;
      s.rtol = 1e-9;
      s.atol = 1e-11;
      if (per_state) s.atol_per_state = (VectorXd(4) << 1e-10, 1e-9, 1e-13, 3e-11).finished();
      long steps = 0;
      const MatrixXd stock = stock_run(method, x0, times, s.rtol, s.atol, s.atol_per_state, steps);
      const CvodeResult r = integrate(f, 0.0, x0, times, s);
      CAPTURE(method, per_state, steps, r.stats.steps);
      CHECK(r.stats.steps == steps);
      CHECK(steps > 500);  // a real workout of the step and order control
      CHECK((r.x - stock).cwiseAbs().maxCoeff() == 0.0);
    }
  }
}
