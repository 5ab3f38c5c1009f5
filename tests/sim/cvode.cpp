// The CVODE wrapper: accuracy against closed forms, statistics, every failure
// as SolverError (flag name + time), exceptions from the RHS rethrown, bad
// settings and grids rejected before CVODE runs.

#include "flexinv/error.hpp"
#include "flexinv/sim/cvode.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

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
      CHECK(r.stats.wall_time > 0.0);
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
  s.breakpoints = {0.5, 0.2};
  CHECK_THROWS_AS(integrate(Oscillator{}.rhs(), 0.0, VectorXd::Unit(2, 0), VectorXd::Ones(1), s),
                  flexinv::InvalidArgument);
  s.breakpoints = {std::nan("")};
  CHECK_THROWS_AS(integrate(Oscillator{}.rhs(), 0.0, VectorXd::Unit(2, 0), VectorXd::Ones(1), s),
                  flexinv::InvalidArgument);
}
