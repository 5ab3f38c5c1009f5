// τ* search (Piazzi & Visioli section III.B), its certificate of minimality and
// the ε0/ε1 truncation. Independent checks: a 50-digit re-implementation of the
// inversion (tests/inversion/mp_oracle.hpp) scanned densely at τ* and τ* − 2ε
// (the search never sees it), and the seed-000 figures reproduced to their printed digit.
#include <catch2/catch.hpp>

#include "flexinv/inversion/min_time.hpp"
#include "inversion/mp_oracle.hpp"
#include "inversion/random_plants.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;
using C = std::complex<double>;

namespace {

const HubLimits<double> paper_limits{-1e-3, 0.084, 1.0, 2.0};  // section IV

// Largest violation of the limits over t ∈ [a, b] in 50 digits (> 0: infeasible), for d ≤ dmax.
double mp_violation(const ZpkPlant<double>& g, int l, double y1, double tau, const HubLimits<double>& lim,
                    double a, double b, int n = 1500, int* worst_d = nullptr) {
  const testing::MpInversion mp(g, l, y1, tau);
  double worst = -1e300;
  for (int d = 0; d <= (lim.has_jerk() ? 3 : 2); ++d) {
    const auto [lo, hi] = constraint_window(lim, d);
    const auto x = testing::mp_extreme(mp, d, a, b, n, {0.0, tau});
    const double v = std::max(double(x.max) - hi, lo - double(x.min));
    if (v > worst) {
      worst = v;
      if (worst_d) *worst_d = d;
    }
  }
  return worst;
}

// The certificate's claim sampled independently: every τ of a grid in [lo, hi] (log-spaced,
// plus a linear grid over the top tenth, where margins are smallest) violates a limit in
// 50 digits (n samples of t, 8n where n find none). Returns the grid points that did not
// (empty: the scan agrees).
// (this file is in CI's ASan subset, where 50 digits cost ~5× more: a coarser τ-grid there)
#ifdef __SANITIZE_ADDRESS__
constexpr int tau_scan_points = 4;
#else
constexpr int tau_scan_points = 12;
#endif

std::vector<double> mp_feasible_below(const ZpkPlant<double>& g, int l, double y1, const HubLimits<double>& lim,
                                      double lo, double hi, double t_before, double t_after, int points, int n) {
  std::vector<double> taus, bad;
  for (int i = 0; i < points; ++i) taus.push_back(lo * std::pow(hi / lo, double(i) / (points - 1)));
  for (int i = 0; i < points / 2; ++i) taus.push_back(hi - 0.1 * (hi - lo) * double(i) / (points / 2));
  for (double tau : taus)
    // (a violation narrow in t may fall between n samples: such a point is sampled 8× finer)
    if (!(mp_violation(g, l, y1, tau, lim, -t_before, tau + t_after, n) > 0) &&
        !(mp_violation(g, l, y1, tau, lim, -t_before, tau + t_after, 8 * n) > 0))
      bad.push_back(tau);
  return bad;
}

}  // namespace

TEST_CASE("seed 000 scenario: tau* certified minimal, acceleration active in 50 digits, t_s as printed") {
  const auto g = testing::piazzi_visioli_design_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  const auto r = minimum_time(e, 2, 0.1, paper_limits);
  CAPTURE(r.tau_star, r.tau_infeasible, r.certified_below, r.certificate_steps, r.message);
  CHECK(r.status == MinTimeResult<double>::Status::solved);
  CHECK(r.minimality == Minimality::Certified);
  CHECK(r.certified_below >= r.tau_star - 1e-6);
  CHECK(r.certificate_floor > 0);
  CHECK(r.active_constraint == "acceleration");
  CHECK(r.accuracy.status == AccuracyStatus::accurate);
  // independent: feasible at τ*, infeasible 2 µs below, the acceleration within 1e-5 of 2 rad/s²
  int d_below = -1;
  CHECK(mp_violation(g, 2, 0.1, r.tau_star, paper_limits, -3.0, 4.0) <= 1e-12);
  CHECK(mp_violation(g, 2, 0.1, r.tau_star - 2e-6, paper_limits, -3.0, 4.0, 1500, &d_below) > 0);
  CHECK(d_below == 2);
  const testing::MpInversion mp(g, 2, 0.1, r.tau_star);
  CHECK(double(testing::mp_extreme(mp, 2, -3.0, 4.0, 1500).max) >= 2.0 - 1e-5);
  CHECK(std::round(r.tau_star * 10) / 10 == Approx(0.8));  // the paper prints τ* = 0.8 s
  // t_s: |θ| ≤ ε0 before it (50-digit scan), exceeded just after; the paper prints −0.5 s
  const ExactInversion<double> at(e, traj::TransitionPolynomial<double>(2, 0.1, r.tau_star));
  const auto tr = truncate(at, 2e-4, 2e-4);
  for (int i = 0; i <= 400; ++i) CHECK(abs(mp.derivative(tr.preaction_start - 5.0 * i / 400, 0)) <= 2e-4 * (1 + 1e-12));
  CHECK(abs(mp.derivative(tr.preaction_start + 1e-6, 0)) > 2e-4);
  CHECK(std::round(tr.preaction_start * 10) / 10 == Approx(-0.5));
  CHECK(at.theta_f() == Approx(0.083).epsilon(1e-14));
}

TEST_CASE("random plants: tau* feasible and tau* - 2 eps infeasible in 50 digits, minimality certified (or said not to be in a larger sweep)") {
  testing::Rng rng(testing::seed(23));
  const int cases = testing::count(8);
  int certified = 0;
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
    CAPTURE(r.tau_star, r.active_constraint, r.message, r.certificate_steps);
    CHECK(r.tau_star - r.tau_infeasible <= 1e-6);
    const ExactInversion<double> at(e, traj::TransitionPolynomial<double>(l, 1.0, r.tau_star));
    const auto tr = truncate(at, 1e-12, 1e-12);
    CHECK(mp_violation(g, l, 1.0, r.tau_star, lim, tr.preaction_start - 1.0, tr.t_f + 1.0) <= 1e-12);
    CHECK(mp_violation(g, l, 1.0, r.tau_star - 2e-6, lim, tr.preaction_start - 1.0, tr.t_f + 1.0) > 0);
    if (r.minimality == Minimality::Certified) {
      ++certified;
      CHECK(r.certified_below >= r.tau_star - 1e-6);
    } else {
      CHECK(r.minimality == Minimality::Uncertified);
      CHECK_FALSE(r.message.empty());
    }
    // the default sweep certifies every plant (a larger one may meet a plant that does not,
    // which must then say so above)
    if (cases == 8 && testing::seed(23) == 23) CHECK(r.minimality == Minimality::Certified);
  }
  std::printf("min_time random plants: %d of %d certified minimal\n", certified, cases);
}

TEST_CASE("non-monotone feasibility: two feasible intervals, an island narrower than tau*/64, found and certified, and a 50-digit scan agrees") {
  // lightly damped zeros: the peak acceleration falls, rises and falls again as τ grows;
  // with θ̈max = 5 the feasible set is a narrow island near 3.27 s and τ ≥ 3.65 s
  CVector<double> z(2), p(2);
  z << C(-0.2, 6), C(-0.2, -6);
  p << C(-1, 1), C(-1, -1);
  const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
  const auto e = InverseExpansion<double>::from_plant(g);
  const HubLimits<double> lim{-0.5, 1.3, 10.0, 5.0};
  MinTimeSettings<double> plain;
  plain.certify = false;
  const auto rb = minimum_time(e, 2, 1.0, lim, plain);
  const auto rc = minimum_time(e, 2, 1.0, lim);  // default budget
  CAPTURE(rb.tau_star, rc.tau_star, rc.message, rc.certificate_steps, rc.restarts);
  CHECK(rb.minimality == Minimality::BisectionOnly);
  CHECK(rc.minimality == Minimality::Certified);
  CHECK(rc.restarts >= 1);
  CHECK(rc.tau_star < rb.tau_star - 0.3);
  // independent (50 digits): τ* feasible, τ* − 2ε infeasible, the island ends before τ* + τ*/64,
  // infeasible between the intervals, feasible again in the second one
  auto viol = [&](double tau) { return mp_violation(g, 2, 1.0, tau, lim, -10.0, 25.0, 2500); };
  CHECK(viol(rc.tau_star) <= 1e-12);
  CHECK(viol(rc.tau_star - 2e-6) > 0);
  CHECK(viol(rc.tau_star + rc.tau_star / 64) > 0);
  CHECK(viol(3.45) > 0);
  CHECK(viol(rb.tau_star) <= 1e-12);
  CHECK(viol(3.9) <= 1e-12);
  const auto bad = mp_feasible_below(g, 2, 1.0, lim, rc.certificate_floor, rc.tau_star - 2e-6, 10.0, 25.0, tau_scan_points, 800);
  CAPTURE(bad);
  CHECK(bad.empty());
}

TEST_CASE("Table I plant, theta_n just above theta_f: two feasible intervals, the island found and certified, and a 50-digit scan agrees") {
  // Table I (four modes; last pair read as −0.17 ± 3i): θ_n = θ_f + 1e-4 makes the feasible set
  // an island near 0.52 s (narrower than τ*/64) plus τ ≳ 0.615 s (the overshoot oscillates with τ).
  const auto g = testing::piazzi_visioli_table1_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  const HubLimits<double> lim{-1e-3, 0.083 + 1e-4, 10.0, 20.0};
  MinTimeSettings<double> plain;
  plain.certify = false;
  const auto rb = minimum_time(e, 2, 0.1, lim, plain);
  const auto r = minimum_time(e, 2, 0.1, lim);  // default budget
  CAPTURE(rb.tau_star, r.tau_star, r.message, r.certificate_steps, r.restarts, r.certificate_floor);
  CHECK(r.status == MinTimeStatus::solved);
  CHECK(r.minimality == Minimality::Certified);
  CHECK(r.certified_below >= r.tau_star - 1e-6);
  CHECK(r.restarts >= 1);
  CHECK(r.tau_star < rb.tau_star - 0.05);  // bisection alone lands on the second interval
  // independent (50 digits): τ* feasible, τ* − 2ε infeasible, the island ends before τ* + τ*/64,
  // infeasible between the intervals, feasible again on the second one
  auto viol = [&](double tau) { return mp_violation(g, 2, 0.1, tau, lim, -3.0, tau + 3.0, 3000); };
  CHECK(viol(r.tau_star) <= 1e-12);
  CHECK(viol(r.tau_star - 2e-6) > 0);
  CHECK(viol(r.tau_star + r.tau_star / 64) > 0);
  CHECK(viol(0.57) > 0);
  CHECK(viol(rb.tau_star) <= 1e-12);
  // and no feasible τ below τ* − ε on a 50-digit τ-grid down to the certificate's floor
  const auto bad = mp_feasible_below(g, 2, 0.1, lim, r.certificate_floor, r.tau_star - 2e-6, 3.0, 3.0, tau_scan_points, 500);
  CAPTURE(bad);
  CHECK(bad.empty());
}

TEST_CASE("8th-order plant (l = 4): the certificate completes, and a 50-digit scan agrees") {
  const auto g = testing::eighth_order_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  const HubLimits<double> lim{-2e-3, 0.1, 1.0, 2.0};
  const auto r = minimum_time(e, 4, 0.1, lim);  // default budget
  CAPTURE(r.tau_star, r.message, r.certificate_steps, r.restarts, r.certificate_floor);
  CHECK(r.status == MinTimeStatus::solved);
  CHECK(r.minimality == Minimality::Certified);
  CHECK(r.certified_below >= r.tau_star - 1e-6);
  auto viol = [&](double tau) { return mp_violation(g, 4, 0.1, tau, lim, -3.0, tau + 4.0, 3000); };
  CHECK(viol(r.tau_star) <= 1e-12);
  CHECK(viol(r.tau_star - 2e-6) > 0);
  const auto bad = mp_feasible_below(g, 4, 0.1, lim, r.certificate_floor, r.tau_star - 2e-6, 3.0, 4.0, tau_scan_points, 500);
  CAPTURE(bad);
  CHECK(bad.empty());
}

namespace {

/// The fixed-s cases of the certificate's τ-derivative bounds (seed 41): the paper, Table I,
/// 8th-order and 4 random plants, l = r + 2; three τ-intervals [a, b] each, s in every region,
/// d = 0..2, three τ inside. bound(P, K, y1, d, s, a, b) is the bound under test,
/// difference(G, tau, h) the 50-digit central difference of G(τ) = θ^(d)(sτ; τ) it must bound
/// (h = 1e-4 τ). Checks |difference| ≤ bound at every point; returns the sorted ratios
/// bound / |difference| where the difference is significant.
template <class Bound, class Difference>
std::vector<double> fixed_s_bound_ratios(const Bound& bound, const Difference& difference) {
  testing::Rng rng(testing::seed(41));
  std::vector<std::pair<ZpkPlant<double>, double>> plants = {{testing::piazzi_visioli_design_plant(), 0.1},
                                                             {testing::piazzi_visioli_table1_plant(), 0.1},
                                                             {testing::eighth_order_plant(), 0.1}};
  for (int k = 0; k < 4; ++k) plants.push_back({testing::random_plant(rng, 2 + 2 * k, 2 * k), 1.0});
  std::vector<double> ratios;
  for (const auto& [g, y1] : plants) {
    const auto e = InverseExpansion<double>::from_plant(g);
    const int l = g.relative_degree() + 2;
    const inversion::detail::CertificateConstants<double> K(l);
    const inversion::detail::CertificatePlant<double> P(e);
    for (int rep = 0; rep < 3; ++rep) {
      const double a = testing::uniform(rng, 0.2, 2.0), b = a * testing::uniform(rng, 1.01, 1.3);
      for (double s : {-0.7, 0.0, 0.3, 0.9, 1.0, 1.6}) {
        for (int d = 0; d <= 2; ++d) {
          const double M = bound(P, K, y1, d, s, a, b);
          for (int i = 0; i < 3; ++i) {
            const double tau = a + (b - a) * (0.2 + 0.3 * i), h = 1e-4 * tau;
            auto G = [&](double t) { return testing::MpInversion(g, l, y1, t).derivative_s(testing::Mp(s), d); };
            const double diff = difference(G, tau, h);
            CAPTURE(g.zeros, d, s, a, b, tau, M, diff);
            CHECK(std::abs(diff) <= M);
            if (std::abs(diff) > 1e-9 * M) ratios.push_back(M / std::abs(diff));
          }
        }
      }
    }
  }
  std::sort(ratios.begin(), ratios.end());
  return ratios;
}

}  // namespace

TEST_CASE("the certificate's tau-curvature bound holds against 50-digit second differences at fixed s") {
  // detail::tau_curvature bounds |∂²θ^(d)(sτ; τ)/∂τ²| over [a, b]; checked by central second
  // differences of the 50-digit oracle (h = 1e-4 τ: the difference's own error ≈ h²·θ⁗ is far
  // below the bounds) on the paper, Table I, 8th-order and random plants, d = 0..2, s in every region
  const auto ratios = fixed_s_bound_ratios(
      [](const auto& P, const auto& K, double y1, int d, double s, double a, double b) {
        return inversion::detail::tau_curvature(P, K, y1, d, s, a, b);
      },
      [](const auto& G, double tau, double h) {
        return double((G(tau + h) - 2 * G(tau) + G(tau - h)) / (testing::Mp(h) * testing::Mp(h)));
      });
  REQUIRE(!ratios.empty());
  std::printf("tau_curvature / |50-digit second difference|: min %.3g, median %.3g, max %.3g (%zu cases)\n",
              ratios.front(), ratios[ratios.size() / 2], ratios.back(), ratios.size());
}

TEST_CASE("the certificate's third tau-derivative bound holds against 50-digit third differences at fixed s") {
  // detail::tau_third_derivative bounds |∂³θ^(d)(sτ; τ)/∂τ³| over [a, b]; checked by central
  // third differences of the 50-digit oracle (h = 1e-4 τ: the difference's own error ≈ h²·θ^(5)/4
  // is far below the bounds), same plants, points and seed as the second-order test above
  const auto ratios = fixed_s_bound_ratios(
      [](const auto& P, const auto& K, double y1, int d, double s, double a, double b) {
        return inversion::detail::tau_third_derivative(P, K, y1, d, s, a, b);
      },
      [](const auto& G, double tau, double h) {
        const testing::Mp mh(h);
        return double((G(tau + 1.5 * h) - 3 * G(tau + 0.5 * h) + 3 * G(tau - 0.5 * h) - G(tau - 1.5 * h)) /
                      (mh * mh * mh));
      });
  REQUIRE(!ratios.empty());
  std::printf("tau_third_derivative / |50-digit third difference|: min %.3g, median %.3g, max %.3g (%zu cases)\n",
              ratios.front(), ratios[ratios.size() / 2], ratios.back(), ratios.size());
}

TEST_CASE("the certificate's quadratic tau-interpolation bound lies below the 50-digit margin on the whole interval") {
  // detail::quadratic_margin_bound, from double enclosures at a, (a + b)/2, b and the third-order
  // bound, claims a lower bound of θ^(d)(sτ; τ) − hi (side +1) or lo − θ^(d)(sτ; τ) (side −1) over
  // τ ∈ [a, b]; here hi = lo = 0, so it bounds θ^(d) itself from below (above), and the 50-digit
  // oracle is scanned at 41 τ of [a, b]. Short intervals (b/a − 1 from 1e-3 to 0.1, the
  // certificate's range) make the bound sharp, so a wrong remainder or gap would show.
  testing::Rng rng(testing::seed(47));
  std::vector<std::pair<ZpkPlant<double>, double>> plants = {{testing::piazzi_visioli_design_plant(), 0.1},
                                                             {testing::eighth_order_plant(), 0.1}};
  for (int k = 0; k < 3; ++k) plants.push_back({testing::random_plant(rng, 2 + 2 * k, 2 * k), 1.0});
  std::vector<double> slack;
  long positive = 0, cases = 0;
  for (const auto& [g, y1] : plants) {
    const auto e = InverseExpansion<double>::from_plant(g);
    const int l = g.relative_degree() + 2;
    const inversion::detail::CertificateConstants<double> K(l);
    const inversion::detail::CertificatePlant<double> P(e);
    for (int rep = 0; rep < 4; ++rep) {
      const double a = testing::uniform(rng, 0.1, 2.0), b = a * (1 + std::pow(10.0, testing::uniform(rng, -3.0, -1.0)));
      const ExactInversion<double> ia(e, traj::TransitionPolynomial<double>(l, y1, a)),
          im(e, traj::TransitionPolynomial<double>(l, y1, a + (b - a) / 2)), ib(e, traj::TransitionPolynomial<double>(l, y1, b));
      for (double s : {-0.4, 0.0, 0.15, 0.5, 0.85, 1.0, 1.3}) {
        for (int d = 0; d <= 2; ++d) {
          const double M3 = inversion::detail::tau_third_derivative(P, K, y1, d, s, a, b);
          std::vector<double> exact;  // 50-digit θ^(d)(sτ; τ) over [a, b]
          for (int i = 0; i <= 40; ++i)
            exact.push_back(double(testing::MpInversion(g, l, y1, a + (b - a) * i / 40.0).derivative_s(testing::Mp(s), d)));
          const double range = *std::max_element(exact.begin(), exact.end()) - *std::min_element(exact.begin(), exact.end());
          for (int side : {1, -1}) {
            double ga, gb;
            const double ma = inversion::detail::margin_with_gap(ia, d, 0.0, 0.0, s, side, ga);
            const double mb = inversion::detail::margin_with_gap(ib, d, 0.0, 0.0, s, side, gb);
            const double mm = inversion::detail::margin_at(im, d, 0.0, 0.0, s, side);
            const double L = inversion::detail::quadratic_margin_bound(ma, ga, mm, mb, gb, M3, b - a);
            double lowest = 1e300;
            for (double v : exact) lowest = std::min(lowest, side * v);
            CAPTURE(g.zeros, d, s, a, b, side, L, lowest, M3, ga, gb);
            CHECK(L <= lowest);
            ++cases;
            if (std::abs(lowest) > 0 && L > lowest - 0.5 * std::abs(lowest)) ++positive;
            if (range > 0) slack.push_back((lowest - L) / range);
          }
        }
      }
    }
  }
  std::sort(slack.begin(), slack.end());
  REQUIRE(!slack.empty());
  // sharp in most cases: within half of |the extremum| of it (else the check would prove nothing)
  CHECK(positive > cases / 2);
  std::printf("quadratic tau-bound: %ld cases, %ld within 50%% of the 50-digit extremum; (exact − bound)/range over "
              "[a, b]: min %.3g, median %.3g, max %.3g\n",
              cases, positive, slack.front(), slack[slack.size() / 2], slack.back());
}

TEST_CASE("every loop of the search terminates for any finite setting") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  SECTION("tau_tolerance far below the resolution of doubles: bisection stops at adjacent doubles") {
    for (double tol : {1e-300, 5e-324}) {
      MinTimeSettings<double> s;
      s.tau_tolerance = tol;
      const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
      CAPTURE(tol, r.tau_star, r.tau_infeasible, r.iterations, r.message);
      CHECK(r.tau_infeasible < r.tau_star);
      CHECK(std::nextafter(r.tau_infeasible, 1.0) == r.tau_star);
      CHECK(r.iterations < 200);
      CHECK(r.minimality == Minimality::Certified);
    }
  }
  SECTION("growth too close to 1 is refused") {
    MinTimeSettings<double> s;
    s.growth = 1.000000000000001;
    CHECK_THROWS_AS(minimum_time(e, 2, 0.1, paper_limits, s), InvalidArgument);
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, paper_limits, s), Catch::Contains("growth"));
  }
  SECTION("tau_initial and tau_cap out of range are refused; the largest allowed terminates") {
    MinTimeSettings<double> s;
    s.tau_initial = 1e300;
    s.tau_cap = 1e300;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, paper_limits, s), Catch::Contains("tau_cap"));
    s.tau_cap = 1e9;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, paper_limits, s), Catch::Contains("tau_initial"));
    s.tau_initial = 1e9;
    const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
    CHECK(r.tau_star == Approx(minimum_time(e, 2, 0.1, paper_limits).tau_star).margin(2e-6));
  }
  SECTION("scan_points near INT_MAX is refused (no overflow of scan_points + 1)") {
    MinTimeSettings<double> s;
    s.scan_points = INT_MAX;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, paper_limits, s), Catch::Contains("scan_points"));
    s.scan_points = -1;
    CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, paper_limits, s), Catch::Contains("scan_points"));
  }
  SECTION("a certificate budget of one step ends Uncertified, saying why") {
    MinTimeSettings<double> s;
    s.certificate_max_steps = 1;
    const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
    CHECK(r.minimality == Minimality::Uncertified);
    CHECK_THAT(r.message, Catch::Contains("certificate_max_steps"));
  }
}

TEST_CASE("hub limits have no defaults: a missing one is named") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  HubLimits<double> lim;
  lim.theta_min = -1e-3;
  lim.theta_max = 0.084;
  lim.theta_dot_max = 1.0;
  CHECK_THROWS_AS(minimum_time(e, 2, 0.1, lim), InvalidArgument);
  CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, lim), Catch::Contains("HubLimits.theta_ddot_max is not set"));
  HubLimits<double> none;
  CHECK_THROWS_WITH(minimum_time(e, 2, 0.1, none), Catch::Contains("HubLimits.theta_min is not set"));
}

TEST_CASE("an undecided check reaches the status, a predicted inaccuracy reaches it too") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  MinTimeSettings<double> s;
  // 16 cells of 1/16 that may not be split: near τ* the checks cannot decide (far from it
  // they can; the search's default of 4 initial cells could decide nothing with these)
  s.extrema.initial_cells = 16;
  s.extrema.min_cell = 0.3;
  const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
  CAPTURE(r.tau_star, r.message);
  CHECK(r.status == MinTimeResult<double>::Status::undecided);
  CHECK(r.undecided_checks > 0);
  CHECK_THAT(r.message, Catch::Contains("could not decide"));
  CHECK_THAT(r.message, Catch::Contains("extrema.min_cell = 0.3"));  // the hint (applied in the next test)
  MinTimeSettings<double> strict;
  strict.max_relative_tip_error = 1e-300;
  const auto q = minimum_time(e, 2, 0.1, paper_limits, strict);
  CHECK(q.status == MinTimeResult<double>::Status::inaccurate);
  CHECK_THAT(q.message, Catch::Contains("predicted tip error"));
}

TEST_CASE("every check undecided is status undecided, not infeasible, its hint, applied, certifies tau*") {
  // cells of 1/4 that may not be split (min_cell 0.3): no check can decide at any τ, so the
  // bracket runs to tau_cap without a certified feasible τ — and without a proof of infeasibility
  const auto g = testing::piazzi_visioli_design_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  MinTimeSettings<double> s;
  s.extrema.initial_cells = 4;
  s.extrema.min_cell = 0.3;
  const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
  CAPTURE(r.message, r.tau_infeasible, r.bracket_steps);
  CHECK(r.status == MinTimeStatus::undecided);
  CHECK(std::string(to_string(r.status)) == "undecided");
  CHECK_FALSE(r.ok());
  CHECK(std::isnan(r.tau_star));
  CHECK(r.undecided_checks > 0);
  CHECK_THAT(r.message, Catch::Contains("could not decide"));
  CHECK_THAT(r.message, Catch::Contains("extrema.min_cell = 0.3"));
  CHECK_THAT(r.message, Catch::Contains("lower it"));
  CHECK_THAT(r.message, !Catch::Contains("relax the limits"));
  // the first τ tried (tau_initial = 1 s) is feasible in 50 digits: the search met it and
  // could not decide it, so "infeasible" would have been wrong
  CHECK(r.tau_infeasible >= s.tau_initial);
  CHECK(mp_violation(g, 2, 0.1, s.tau_initial, paper_limits, -3.0, 4.0) < 0);
  // the hint applied (min_cell back to the ExtremaSettings default), for this case and for the
  // one of the test above (16 cells), gives a solved, certified τ*: feasible in 50 digits at
  // τ*, infeasible at the reported infeasible end
  for (const int cells : {4, 16}) {
    MinTimeSettings<double> fixed = s;
    fixed.extrema.initial_cells = cells;
    fixed.extrema.min_cell = ExtremaSettings<double>{}.min_cell;
    const auto q = minimum_time(e, 2, 0.1, paper_limits, fixed);
    CAPTURE(cells, q.message, q.tau_star, q.tau_infeasible);
    CHECK(q.status == MinTimeStatus::solved);
    CHECK(q.minimality == Minimality::Certified);
    CHECK(q.undecided_checks == 0);
    CHECK(q.message.empty());
    CHECK(q.tau_star - q.tau_infeasible <= fixed.tau_tolerance);
    CHECK(mp_violation(g, 2, 0.1, q.tau_star, paper_limits, -3.0, 4.0) <= 0);
    CHECK(mp_violation(g, 2, 0.1, q.tau_infeasible, paper_limits, -3.0, 4.0) > 0);
  }
}

TEST_CASE("a spent evaluation budget is status undecided naming max_evaluations, raised, tau* is certified") {
  // 20 closed-form evaluations per check: the initial grid (17) fits, the first split does not,
  // so no check that needs refinement can decide
  const auto g = testing::piazzi_visioli_design_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  MinTimeSettings<double> s;
  s.extrema.max_evaluations = 20;
  s.extrema.initial_cells = 16;
  const auto r = minimum_time(e, 2, 0.1, paper_limits, s);
  CAPTURE(r.message, r.undecided_checks, r.budget_limited_checks);
  CHECK_FALSE(r.status == MinTimeStatus::solved);
  CHECK(r.budget_limited_checks > 0);
  CHECK(r.budget_limited_checks <= r.undecided_checks);
  CHECK_THAT(r.message, Catch::Contains("extrema.max_evaluations = 20"));
  CHECK_THAT(r.message, Catch::Contains("raise it"));
  // the hint applied: the default budget solves and certifies, feasible in 50 digits at τ*
  MinTimeSettings<double> fixed = s;
  fixed.extrema.max_evaluations = ExtremaSettings<double>{}.max_evaluations;
  const auto q = minimum_time(e, 2, 0.1, paper_limits, fixed);
  CAPTURE(q.message);
  CHECK(q.status == MinTimeStatus::solved);
  CHECK(q.minimality == Minimality::Certified);
  CHECK(q.budget_limited_checks == 0);
  CHECK(mp_violation(g, 2, 0.1, q.tau_star, paper_limits, -3.0, 4.0) <= 0);
  CHECK(mp_violation(g, 2, 0.1, q.tau_infeasible, paper_limits, -3.0, 4.0) > 0);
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
    CAPTURE(k, tr.preaction_start, tr.t_f, g.zeros);
    CHECK(tr.preaction_start <= 0);
    for (int i = 0; i <= 2000; ++i) {
      const double t = tr.preaction_start - 20.0 * i / 2000;
      CHECK(std::abs(inv(t)) <= eps0 * (1 + 1e-12));
      const double u = tr.t_f + 20.0 * i / 2000;
      CHECK(std::abs(inv(u) - inv.theta_f()) <= eps1 * (1 + 1e-12));
    }
    if (tr.preaction_start < 0) CHECK(std::abs(inv(tr.preaction_start + 1e-7)) > eps0 * (1 - 1e-6));
    CHECK(std::abs(inv(tr.t_f - 1e-7) - inv.theta_f()) > eps1 * (1 - 1e-6));
  }
}

TEST_CASE("bad problems give errors that say what to change") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  HubLimits<double> lim = paper_limits;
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
}

TEST_CASE("no feasible tau within the cap is a status, not an exception, the reported tau fails in 50 digits") {
  const auto g = testing::piazzi_visioli_design_plant();
  const auto e = InverseExpansion<double>::from_plant(g);
  MinTimeSettings<double> s;
  s.tau_cap = 0.5;  // tau* of the paper's limits is about 0.8 s
  s.tau_initial = 0.1;
  MinTimeResult<double> r;
  REQUIRE_NOTHROW(r = minimum_time(e, 2, 0.1, paper_limits, s));
  CHECK(r.status == MinTimeStatus::infeasible);
  CHECK_FALSE(r.ok());
  CHECK(std::string(to_string(r.status)) == "infeasible");
  CHECK(std::isnan(r.tau_star));
  CHECK_THAT(r.message, Catch::Contains("tau_cap = 0.5"));
  CHECK_THAT(r.message, Catch::Contains("raise MinTimeSettings.tau_cap"));
  // the largest τ tried lies within a growth factor of the cap and violates a limit,
  // checked by the 50-digit oracle (not by the search's own check)
  CHECK(r.tau_infeasible <= s.tau_cap);
  CHECK(r.tau_infeasible * s.growth > s.tau_cap);
  CHECK(mp_violation(g, 2, 0.1, r.tau_infeasible, paper_limits, -3.0, 4.0) > 0);
  CHECK_FALSE(r.active_constraint.empty());
  // and a cap above τ* solves the same problem
  s.tau_cap = 2;
  const auto ok = minimum_time(e, 2, 0.1, paper_limits, s);
  CHECK(ok.status == MinTimeStatus::solved);
  CHECK(ok.ok());
  CHECK(ok.tau_star <= 2);
}

TEST_CASE("jerk bound: tau* grows and the jerk constraint can be the active one") {
  const auto e = InverseExpansion<double>::from_plant(testing::piazzi_visioli_design_plant());
  HubLimits<double> lim = paper_limits;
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
  const HubLimits<double> lim = paper_limits;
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
  CHECK(truncate(mp, 1e-6, 1e-6).preaction_start == 0.0);
  CHECK(mp(-0.5) == 0.0);
  // no zeros at all: θ = P(D) y is a polynomial on [0, τ] and θ_f after
  CVector<double> none(0);
  const ExactInversion<double> nz(ZpkPlant<double>::with_dc_gain(none, p, 2.0), 4, 1.0, 1.0);
  CHECK(nz(1.5) == Approx(0.5));
  const auto tr = truncate(nz, 1e-9, 1e-9);
  CHECK(tr.preaction_start == 0.0);
  CHECK(tr.t_f <= 1.0 + 1e-9);
}

TEST_CASE("progress callback: called on every check and certificate step, results unchanged") {
  testing::Rng rng(testing::seed(31));
  CAPTURE(testing::seed(31));
  for (int k = 0; k < 4; ++k) {
    const auto g = k == 0 ? testing::piazzi_visioli_design_plant() : testing::random_plant(rng, 4, 2);
    const int l = k == 0 ? 2 : g.relative_degree() + 2;
    const double y1 = k == 0 ? 0.1 : 1.0;  // θ_f = 1 for the random plants (DC gain 1)
    const HubLimits<double> lim = k == 0 ? paper_limits : HubLimits<double>{-0.3, 1.3, 2.0, 5.0};
    CAPTURE(k, g.zeros, g.poles);
    const auto e = InverseExpansion<double>::from_plant(g);
    const auto plain = minimum_time(e, l, y1, lim);
    MinTimeSettings<double> s;
    std::vector<Progress> seen;
    s.progress = [&](const Progress& p) { seen.push_back(p); };
    const auto r = minimum_time(e, l, y1, lim, s);
    // the hook reads nothing back: the same search, bit for bit
    CHECK(r.tau_star == plain.tau_star);
    CHECK(r.tau_infeasible == plain.tau_infeasible);
    CHECK(r.iterations == plain.iterations);
    CHECK(r.constraint_checks == plain.constraint_checks);
    CHECK(r.evaluations == plain.evaluations);
    CHECK(r.certificate_steps == plain.certificate_steps);
    CHECK(r.certified_below == plain.certified_below);
    REQUIRE(!seen.empty());
    long certificate = 0, bisection = 0;
    bool saw_tau_star = false;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      CHECK(seen[i].iteration == static_cast<long>(i + 1));
      if (i > 0) CHECK(seen[i].elapsed_s >= seen[i - 1].elapsed_s);
      const std::string stage = seen[i].stage;
      CHECK((stage == "bracket" || stage == "bisection" || stage == "certificate"));
      certificate += stage == "certificate";
      bisection += stage == "bisection";
      saw_tau_star = saw_tau_star || (stage != "certificate" && seen[i].figure == r.tau_star);
    }
    CHECK(certificate == r.certificate_steps);
    CHECK(bisection >= r.iterations);
    CHECK(saw_tau_star);  // τ* itself was checked feasible and reported
    CHECK(seen.back().elapsed_s <= r.wall_time_s);
  }
}
