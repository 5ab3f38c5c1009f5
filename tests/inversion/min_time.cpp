// τ* search (Piazzi & Visioli section III.B), certified extrema and the
// ε0/ε1 truncation. Independent checks: dense brute-force scans of the closed
// form (the search never sees them), the certified bracket at τ* and τ* − ε,
// and the seed-000 figures reproduced to their printed digit.
#include <catch2/catch.hpp>

#include "flexinv/inversion/min_time.hpp"
#include "inversion/random_plants.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::inversion;
using C = std::complex<double>;

namespace {

struct Scan {
  double max = -1e300, min = 1e300;
};

// Dense brute-force scan of d^dθ/dt^d on [a, b] (n points, plus 0 and τ).
Scan brute(const ExactInversion<double>& inv, int d, double a, double b, int n) {
  Scan s;
  auto take = [&](double t) {
    const double v = inv.derivative(t, d);
    s.max = std::max(s.max, v);
    s.min = std::min(s.min, v);
  };
  for (int i = 0; i < n; ++i) take(a + (b - a) * i / (n - 1));
  take(0.0);
  take(inv.tau());
  return s;
}

double limit_hi(const HubLimits<double>& lim, int d) {
  return d == 0 ? lim.theta_max : d == 1 ? lim.theta_dot_max : lim.theta_ddot_max;
}
double limit_lo(const HubLimits<double>& lim, int d) {
  return d == 0 ? lim.theta_min : -limit_hi(lim, d);
}

}  // namespace

TEST_CASE("seed 000 scenario: tau*, t_s and the active constraint, to the printed digit") {
  const auto g = testing::piazzi_visioli_design_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  const HubLimits<double> lim;  // θ_p = -1e-3, θ_n = 0.084, 1 rad/s, 2 rad/s² (section IV)
  const auto r = minimum_time(e, 2, 0.1, lim);
  CAPTURE(r.tau_star, r.tau_infeasible, r.constraint_checks);
  CHECK(r.status == MinTimeResult<double>::Status::Solved);
  CHECK(r.active_constraint == "acceleration");
  CHECK(r.tau_star - r.tau_infeasible <= 1e-6);
  CHECK(std::round(r.tau_star * 10) / 10 == Approx(0.8));  // paper: τ* = 0.8 s
  const ExactInversion<double> at(e, traj::TransitionPolynomial<double>(2, 0.1, r.tau_star));
  const ExactInversion<double> below(e, traj::TransitionPolynomial<double>(2, 0.1, r.tau_infeasible));
  CHECK(at.theta_f() == Approx(0.083));
  for (int d = 0; d < 3; ++d) {
    const auto x = certified_extrema(at, d);
    CHECK(x.max_upper <= limit_hi(lim, d));
    CHECK(x.min_lower >= limit_lo(lim, d));
  }
  // the acceleration limit fails just below τ*: certified and seen by brute force
  const auto xb = certified_extrema(below, 2);
  CHECK(xb.max_lower > lim.theta_ddot_max);
  CHECK(brute(below, 2, -1.0, 2.0, 3001).max > lim.theta_ddot_max);
  const auto tr = truncate(at, 2e-4, 2e-4);
  CHECK(std::round(tr.t_s * 10) / 10 == Approx(-0.5));  // paper: t_s = -0.5 s
  CHECK(tr.t_f > r.tau_star);
  // t_f: the paper prints 1.6 s; computed ≈ 1.48 s, see docs/optimal_inversion.md
}

TEST_CASE("certified extrema bracket a dense brute-force scan") {
  testing::Rng rng(testing::seed(11));
  const double tol = 1e-9;
  for (int k = 0; k < 12; ++k) {
    const int n = 1 + k % 8, m = std::max(n - 2, int(testing::uniform(rng, 0, n + 1 - 1e-9)));
    const auto g = testing::random_plant(rng, n, m);
    const int l = g.relative_degree() + 2;
    double zmin = 1e300;
    for (Eigen::Index i = 0; i < g.zeros.size(); ++i) zmin = std::min(zmin, std::abs(g.zeros[i]));
    const double tau = std::max(testing::uniform(rng, 0.5, 3.0), (2 * l + 1) / (2 * zmin));
    const ExactInversion<double> inv(g, l, 1.0, tau);
    const auto tr = truncate(inv, 1e-10, 1e-10);
    for (int d = 0; d <= 2; ++d) {
      CAPTURE(k, d, tau, g.zeros, g.poles);
      const auto x = certified_extrema(inv, d, ExtremaSettings<double>{tol, 16, 1e-10});
      const Scan s = brute(inv, d, tr.t_s - 1.0, tr.t_f + 1.0, 20001);
      CHECK(x.bound <= tol * 1.0001);
      CHECK(s.max <= x.max_upper + 1e-12);
      CHECK(s.min >= x.min_lower - 1e-12);
      CHECK(x.max_lower >= s.max - tol - 1e-12);
      CHECK(x.min_upper <= s.min + tol + 1e-12);
      // the attained extremum is where it says
      if (std::isfinite(x.t_max)) CHECK(inv.derivative(x.t_max, d) == Approx(x.max_lower).margin(1e-12));
    }
  }
}

TEST_CASE("random plants: every constraint holds at tau* and one fails at tau* - eps") {
  testing::Rng rng(testing::seed(23));
  const int cases = testing::count(10);
  for (int k = 0; k < cases; ++k) {
    const int n = 1 + k % 8, m = std::max(n - 2, int(testing::uniform(rng, 0, n + 1 - 1e-9)));
    const auto g = testing::random_plant(rng, n, m);
    const int l = g.relative_degree() + 2;
    const auto e = InverseExpansion<double>::from_plant(g);
    HubLimits<double> lim;
    lim.theta_min = -testing::uniform(rng, 0.05, 0.5);
    lim.theta_max = 1 + testing::uniform(rng, 0.05, 0.5);  // θ_f = 1 (DC gain 1)
    lim.theta_dot_max = testing::uniform(rng, 0.5, 3.0);
    lim.theta_ddot_max = testing::uniform(rng, 1.0, 10.0);
    CAPTURE(k, g.zeros, g.poles, lim.theta_min, lim.theta_max, lim.theta_dot_max, lim.theta_ddot_max);
    const auto r = minimum_time(e, l, 1.0, lim);
    CAPTURE(r.tau_star, r.active_constraint);
    CHECK(r.tau_star - r.tau_infeasible <= 1e-6);
    const ExactInversion<double> at(e, traj::TransitionPolynomial<double>(l, 1.0, r.tau_star));
    const ExactInversion<double> below(e, traj::TransitionPolynomial<double>(l, 1.0, r.tau_infeasible));
    bool fails_below = false;
    for (int d = 0; d < 3; ++d) {
      // the search's check is exact (Holds); the extrema carry tolerance 1e-9
      const auto x = certified_extrema(at, d);
      CHECK(x.max_lower <= limit_hi(lim, d));
      CHECK(x.min_upper >= limit_lo(lim, d));
      CHECK(x.max_upper <= limit_hi(lim, d) + 1e-9);
      CHECK(x.min_lower >= limit_lo(lim, d) - 1e-9);
      const auto xb = certified_extrema(below, d);
      const bool f = xb.max_lower > limit_hi(lim, d) || xb.min_upper < limit_lo(lim, d);
      if (f) CHECK(std::find(r.violated_below.begin(), r.violated_below.end(),
                             std::string(constraint_names[std::size_t(d)])) != r.violated_below.end());
      fails_below = fails_below || f;
    }
    CHECK(fails_below);
  }
}

TEST_CASE("non-monotone feasibility: the scan finds the earlier feasible island bisection misses") {
  // lightly damped zeros: the peak acceleration rises and falls as τ grows
  CVector<double> z(2), p(2);
  z << C(-0.2, 6), C(-0.2, -6);
  p << C(-1, 1), C(-1, -1);
  const auto e = InverseExpansion<double>::from_plant(ZpkPlant<double>::with_dc_gain(z, p, 1.0));
  HubLimits<double> lim{-0.5, 1.3, 10.0, 5.2};
  MinTimeSettings<double> plain;
  plain.scan_points = 0;
  const auto rb = minimum_time(e, 2, 1.0, lim, plain);
  MinTimeSettings<double> scanned;
  scanned.scan_points = 400;
  const auto rs = minimum_time(e, 2, 1.0, lim, scanned);
  CAPTURE(rb.tau_star, rs.tau_star);
  CHECK(rb.minimality == Minimality::BisectionOnly);
  CHECK(rs.scan_moved);
  CHECK(rs.tau_star < rb.tau_star - 0.1);
  // independent: a fine τ grid below rs.tau_star holds no feasible point
  MinTimeResult<double> stats;
  bool und = false;
  for (double tau = 0.05; tau < rs.tau_infeasible; tau += 2e-3)
    CHECK_FALSE(failing_constraints(e, 2, 1.0, lim, tau, ExtremaSettings<double>{}, false, stats, &und).empty());
  CHECK(failing_constraints(e, 2, 1.0, lim, rs.tau_star, ExtremaSettings<double>{}, true, stats, &und).empty());
}

TEST_CASE("truncation: |theta| <= eps0 before t_s, |theta - theta_f| <= eps1 after t_f, tight") {
  testing::Rng rng(testing::seed(5));
  for (int k = 0; k < 8; ++k) {
    const int n = 2 + k % 6, m = n - k % 2;
    const auto g = testing::random_plant(rng, n, m);
    const int l = g.relative_degree() + 2;
    const ExactInversion<double> inv(g, l, 1.0, 1.5);
    const double eps0 = 1e-4, eps1 = 3e-4;
    const auto tr = truncate(inv, eps0, eps1);
    CAPTURE(k, tr.t_s, tr.t_f, g.zeros);
    CHECK(tr.t_s <= 0);
    for (int i = 0; i <= 2000; ++i) {
      const double t = tr.t_s - 20.0 * i / 2000;
      CHECK(std::abs(inv(t)) <= eps0 * (1 + 1e-12));
      const double u = tr.t_f + 20.0 * i / 2000;
      CHECK(std::abs(inv(u) - inv.theta_f()) <= eps1 * (1 + 1e-12));
    }
    if (tr.t_s < 0) CHECK(std::abs(inv(tr.t_s + 1e-7)) > eps0 * (1 - 1e-6));
    CHECK(std::abs(inv(tr.t_f - 1e-7) - inv.theta_f()) > eps1 * (1 - 1e-6));
  }
}

TEST_CASE("bad problems give errors that say what to change") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  HubLimits<double> lim;
  SECTION("theta_n below theta_f (Proposition 3)") {
    lim.theta_max = 0.08;
    CHECK_THROWS_AS(minimum_time(e, 2, 0.1, lim), InvalidArgument);
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim), Catch::Contains("Proposition 3"));
  }
  SECTION("theta_p not negative") {
    lim.theta_min = 0.0;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim), Catch::Contains("theta_min"));
  }
  SECTION("non-positive acceleration limit") {
    lim.theta_ddot_max = -2;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim), Catch::Contains("theta_ddot_max must be > 0 (got -2)"));
  }
  SECTION("order too low for a continuous acceleration") {
    CHECK_THROWS_WITH(minimum_time(e, 1, 0.1, lim), Catch::Contains("needs l >= 2"));
  }
  SECTION("jerk bound needs l >= 3") {
    lim.theta_dddot_max = 50;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim), Catch::Contains("needs l >= 3"));
  }
  SECTION("no feasible tau within the cap") {
    MinTimeSettings<double> s;
    s.tau_cap = 0.5;
    s.tau_initial = 0.1;
    CHECK_THROWS_AS(minimum_time(e, 2, 0.1, lim, s), Infeasible);
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim, s), Catch::Contains("tau_cap"));
  }
}

TEST_CASE("jerk bound: tau* grows and the jerk constraint can be the active one") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  HubLimits<double> lim;
  lim.theta_max = 0.1;  // room for the overshoot that l = 3 brings
  lim.theta_dddot_max = 8;
  const auto r = minimum_time(e, 3, 0.1, lim);
  CAPTURE(r.tau_star, r.active_constraint);
  const ExactInversion<double> at(e, traj::TransitionPolynomial<double>(3, 0.1, r.tau_star));
  const auto x3 = certified_extrema(at, 3);
  CHECK(std::max(x3.max_lower, -x3.min_upper) <= 8.0);
  CHECK(r.active_constraint == "jerk");
}

TEST_CASE("bracket from a feasible start, minimum-phase and zero-free plants") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  const HubLimits<double> lim;
  MinTimeSettings<double> from_above;
  from_above.tau_initial = 10.0;  // feasible at once: the bracket shrinks instead of growing
  const auto a = minimum_time(e, 2, 0.1, lim, from_above);
  const auto b = minimum_time(e, 2, 0.1, lim);
  CHECK(std::abs(a.tau_star - b.tau_star) <= 2e-6);
  // minimum phase: no preaction, t_s = 0 and θ ≡ 0 before 0
  CVector<double> z(1), p(2);
  z << -3.0;
  p << C(-1, 2), C(-1, -2);
  const ExactInversion<double> mp(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 3, 1.0, 1.0);
  CHECK(truncate(mp, 1e-6, 1e-6).t_s == 0.0);
  CHECK(mp(-0.5) == 0.0);
  // no zeros at all: θ = P(D) y is a polynomial on [0, τ] and θ_f after
  CVector<double> none(0);
  const ExactInversion<double> nz(ZpkPlant<double>::with_dc_gain(none, p, 2.0), 4, 1.0, 1.0);
  CHECK(nz(1.5) == Approx(0.5));
  const auto tr = truncate(nz, 1e-9, 1e-9);
  CHECK(tr.t_s == 0.0);
  CHECK(tr.t_f <= 1.0 + 1e-9);
}
