// Exact stable inversion (Piazzi & Visioli eqs. (9)–(13)) checked by forward
// simulation: θ is fed through a modal realization of G by the lti core's
// exact forced response (matrix exponentials), and the tip must follow
// y(t; τ) to 1e-8 of y1 over the whole window.
#include <catch2/catch.hpp>

#include "flexinv/inversion/verify.hpp"
#include "inversion/random_plants.hpp"

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;
using C = std::complex<double>;

TEST_CASE("inversion of random plants reproduces y(t; tau) by forward simulation") {
  const auto seed = testing::seed();
  testing::Rng rng(seed);
  const int cases = testing::count(24);
  for (int k = 0; k < cases; ++k) {
    const int n = 1 + k % 8;
    // relative degree ≤ 4: for higher r the direct part P(D)y of degree r
    // loses digits (about 1e-6 relative at r = 7, l = 9; see docs/optimal_inversion.md)
    const int m = std::max(int(testing::uniform(rng, 0, n + 1 - 1e-9)), n - 4);
    const auto g = testing::random_plant(rng, n, m);
    const int l = std::min(g.relative_degree() + 2, traj::max_transition_order);
    // keep |zτ| ≥ (2l+1)/2 for every zero: then the closed form loses no digits
    // to cancellation (ExactInversion::cancellation() ≤ ~1, see analytic.hpp)
    double zmin = 1e300;
    for (Eigen::Index i = 0; i < g.zeros.size(); ++i) zmin = std::min(zmin, std::abs(g.zeros[i]));
    const double tau = std::max(testing::uniform(rng, 0.5, 3.0), (2 * l + 1) / (2 * zmin));
    const double y1 = 1.0;
    CAPTURE(seed, k, n, m, tau, l, g.zeros, g.poles, g.gain);
    const auto e = InverseExpansion<double>::from_plant(g);
    const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(l, y1, tau));
    // truncation far out: the jumps it leaves are below 1e-13
    const auto tr = truncate(inv, 1e-13, 1e-13);
    const auto grid = uniform_grid(tr.preaction_start, tr.t_f + 2.0, 1500);
    const auto chk = simulate_tip(g, inv, tr, grid);
    CHECK(inv.cancellation() < 10);
    CHECK(chk.tip_error < 1e-8 * y1);
    // bounded, θ → 0 as t → −∞ and θ → θ_f as t → +∞
    const auto x = certified_extrema(inv, 0);
    CHECK(std::isfinite(x.max_upper));
    CHECK(std::isfinite(x.min_lower));
    CHECK(std::abs(inv(tr.preaction_start - 50.0)) < 1e-13);
    CHECK(std::abs(inv(tr.t_f + 50.0) - y1 / g.dc_gain()) < 1e-9);  // rounding of Σ ρ/z
    CHECK(inv.theta_f() == Approx(1.0).epsilon(1e-12));  // DC gain 1
  }
}

TEST_CASE("theta is C^(l-r): derivatives match finite differences and are continuous at 0 and tau") {
  testing::Rng rng(testing::seed(7));
  for (int k = 0; k < 8; ++k) {
    const int n = 2 + k % 5, m = n - 1 - k % 2;
    const auto g = testing::random_plant(rng, n, m);
    const int l = g.relative_degree() + 3;
    double zmin = 1e300;
    for (Eigen::Index i = 0; i < g.zeros.size(); ++i) zmin = std::min(zmin, std::abs(g.zeros[i]));
    const double tau = std::max(1.3, (2 * l + 1) / (2 * zmin));  // no cancellation
    const ExactInversion<double> inv(g, l, 1.0, tau);
    CAPTURE(k, g.zeros, g.poles);
    for (int d = 0; d <= 3; ++d) {
      for (double t : {-0.4 * tau, 0.2 * tau, 0.7 * tau, 1.6 * tau}) {
        const double h = 1e-5;
        const double fd = (inv.derivative(t + h, d) - inv.derivative(t - h, d)) / (2 * h);
        const double scale = 1 + std::abs(inv.derivative(t, d + 1));
        CHECK(std::abs(inv.derivative(t, d + 1) - fd) < 1e-4 * scale);  // FD error ~ h² θ⁽ᵈ⁺³⁾/6
      }
      // continuity at the joints up to order l − r (= 3 here)
      for (double t : {0.0, tau}) {
        const double a = inv.derivative(t * (1 - 1e-13) - 1e-13, d), b = inv.derivative(t + 1e-13, d);
        CHECK(std::abs(a - b) < 1e-6 * (1 + std::abs(a)));  // 1e-13 apart
      }
    }
  }
}

TEST_CASE("complex zero pairs give a real theta: pairing and full complex sum agree") {
  // The pair is stored once (weight 2); the differential equation of G,
  // a(D) y = k b(D) θ, written with the complex polynomial coefficients of
  // both members, must hold with a real left-hand side.
  CVector<double> z(3), p(4);
  z << C(3.0, 4.0), C(3.0, -4.0), -2.0;
  p << C(-1.0, 2.0), C(-1.0, -2.0), -3.0, -5.0;
  const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
  const int l = 1 + 4;  // r = 1; y^(4) is needed by a(D) y and must be continuous
  const ExactInversion<double> inv(g, l, 1.0, 1.0);
  const traj::TransitionPolynomial<double> y(l, 1.0, 1.0);
  const auto a = InverseExpansion<double>::poly_from_roots(p);
  const auto b = InverseExpansion<double>::poly_from_roots(z);
  for (double t : {-0.7, -0.1, 0.25, 0.5, 0.8, 1.4, 2.5}) {
    C lhs(0), rhs(0);
    // y = Gθ means a(D) y = k b(D) θ
    for (Eigen::Index k = 0; k < b.size(); ++k) lhs += g.gain * b[k] * inv.derivative(t, int(k));
    for (Eigen::Index k = 0; k < a.size(); ++k) rhs += a[k] * y.derivative(t, int(k));
    CAPTURE(t);
    CHECK(std::abs(std::imag(lhs)) < 1e-12);
    CHECK(std::abs(lhs - rhs) < 1e-8 * (1 + std::abs(rhs)));
  }
}

TEST_CASE("plants the method does not apply to give errors that say what to do") {
  CVector<double> p(2);
  p << C(-1, 2), C(-1, -2);
  SECTION("zero on the imaginary axis points to the pseudo-inversion") {
    CVector<double> z(2);
    z << C(0, 5), C(0, -5);
    const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
    CHECK_THROWS_AS(InverseExpansion<double>::from_plant(g), NotApplicable);
    CHECK_THROWS_WITH(InverseExpansion<double>::from_plant(g), Catch::Contains("pseudo-inversion"));
  }
  SECTION("near-imaginary zero is caught by the tolerance") {
    CVector<double> z(2);
    z << C(1e-12, 5), C(1e-12, -5);
    const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
    CHECK_THROWS_WITH(InverseExpansion<double>::from_plant(g), Catch::Contains("imaginary axis"));
  }
  SECTION("improper plant") {
    CVector<double> z(3), pp(1);
    z << -1.0, -2.0, 3.0;
    pp << -4.0;
    const auto g = ZpkPlant<double>::with_dc_gain(z, pp, 1.0);
    CHECK_THROWS_AS(InverseExpansion<double>::from_plant(g), NotApplicable);
    CHECK_THROWS_WITH(InverseExpansion<double>::from_plant(g), Catch::Contains("improper"));
  }
  SECTION("order l below the relative degree") {
    CVector<double> z(0);
    const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);  // r = 2
    CHECK_THROWS_WITH(ExactInversion<double>(g, 1, 1.0, 1.0), Catch::Contains("use l >= 2"));
  }
  SECTION("zero without conjugate partner") {
    CVector<double> z(1);
    z << C(1.0, 1.0);
    CHECK_THROWS_AS(ZpkPlant<double>::with_dc_gain(z, p, 1.0).validate(), InvalidArgument);
  }
}

TEST_CASE("slow zeros (|z tau| small) keep their accuracy through the Taylor form") {
  // without the Taylor form the particular solution's coefficients grow like
  // k!/|zτ|^k and cancel against the exponential (1e6 at τ = 8, 1e20 at τ = 0.5)
  CVector<double> z(4), p(5);
  z << -0.3, 0.2, C(-0.25, 0.3), C(-0.25, -0.3);
  p << -1.0, C(-2, 3), C(-2, -3), -4.0, -0.5;
  const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
  for (double tau : {0.5, 8.0}) {
    const int l = 6;
    const ExactInversion<double> inv(g, l, 1.0, tau);
    CAPTURE(tau, inv.cancellation());
    CHECK(inv.cancellation() < 1e3);
    const auto tr = truncate(inv, 1e-13, 1e-13);
    const auto chk = simulate_tip(g, inv, tr, uniform_grid(tr.preaction_start, tr.t_f + 2.0, 1500));
    CHECK(chk.tip_error < 1e-8);
  }
}

TEST_CASE("accuracy() bounds the tip error of forward simulation, within 100x in most cases, and flags lost digits") {
  // sweep: random plants up to relative degree 10 and l = 12, nearly coincident zeros,
  // slow zeros (|zτ| small); measured: the double forward simulation's tip error
  testing::Rng rng(testing::seed(61));
  std::vector<double> ratios, rigorous;
  int cases = 0, flagged = 0;
  auto run = [&](const ZpkPlant<double>& g, int l, double tau, const char* what) {
    const auto e = InverseExpansion<double>::from_plant(g);
    const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(l, 1.0, tau));
    const auto acc = estimate_accuracy(e, inv);
    const auto tr = truncate(inv, 1e-13, 1e-13);
    const auto chk = simulate_tip(g, inv, tr, uniform_grid(tr.preaction_start, tr.t_f + 2.0, 1500));
    // the simulation's own floor: the Hermite input error through G, and rounding of the response
    const double floor = e.plant_l1 * chk.input_bound + 1e-10;  // (double forward simulation, y1 = 1)
    CAPTURE(what, l, tau, g.zeros, g.poles, acc.tip_error, acc.tip_error_estimate, acc.theta_error, chk.tip_error, floor);
    CHECK(acc.tip_error + floor >= chk.tip_error);           // rigorous
    CHECK(acc.tip_error_estimate + floor >= chk.tip_error);  // sharp estimate
    CHECK(acc.tip_error_estimate <= acc.tip_error * 1.0001 + 1e-30);
    ++cases;
    if (chk.tip_error > 100 * floor) {
      ratios.push_back(acc.tip_error_estimate / chk.tip_error);
      rigorous.push_back(acc.tip_error / chk.tip_error);
    }
    if (acc.relative_tip_error > InversionAccuracy<double>::warn_relative) {
      ++flagged;
      CHECK(acc.status != AccuracyStatus::accurate);
    }
    // a measured loss above a threshold is never reported below it
    if (chk.tip_error > InversionAccuracy<double>::refuse_relative) CHECK(acc.status == AccuracyStatus::unreliable);
    if (chk.tip_error > InversionAccuracy<double>::warn_relative) CHECK(acc.status != AccuracyStatus::accurate);
  };
  for (int k = 0; k < 16; ++k) {
    const int r = 2 + k % 9;  // 2..10
    const int m = int(testing::uniform(rng, 1, 3.999));
    const auto g = testing::random_plant(rng, r + m, m);
    const int l = std::min(12, r + 2 + int(testing::uniform(rng, 0, 2.999)));
    run(g, l, testing::uniform(rng, 0.5, 2.0), "random, high relative degree");
  }
  for (double sep : {1e-3, 1e-4, 1e-5}) {
    CVector<double> z(2), p(4);
    z << 2.0, 2.0 + sep;
    p << -1.0, -2.0, -3.0, -4.0;
    for (double tau : {1.0, 3.0}) run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 4, tau, "nearly coincident zeros");
  }
  {
    CVector<double> z(1), p(9);
    z << -1.5;
    p << -1.0, -1.4, -1.8, -2.2, -2.6, -3.0, -3.4, -3.7, -4.0;  // relative degree 8
    for (double tau : {0.5, 1.0, 2.0}) run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 10, tau, "one zero, poles over -1..-4");
  }
  std::sort(ratios.begin(), ratios.end());
  std::sort(rigorous.begin(), rigorous.end());
  if (!rigorous.empty())
    std::printf("rigorous accuracy() tip bound / measured: min %.3g, median %.3g, max %.3g\n", rigorous.front(),
                rigorous[rigorous.size() / 2], rigorous.back());
  int within = 0;
  for (double q : ratios) within += q <= 100;
  std::printf("estimate_accuracy(): %d cases, %d flagged; predicted/measured tip error over %zu cases above the simulation floor: "
              "min %.3g, median %.3g, max %.3g, within 100x: %d\n",
              cases, flagged, ratios.size(), ratios.empty() ? 0.0 : ratios.front(),
              ratios.empty() ? 0.0 : ratios[ratios.size() / 2], ratios.empty() ? 0.0 : ratios.back(), within);
  for (double q : ratios) CHECK(q >= 1);
  CHECK(2 * within >= int(ratios.size()));  // at least half within 100x
}

TEST_CASE("the Taylor form's tail factor: closed form bounds the series summed in 50 digits, tightly") {
  // detail::geometric_tail_sums(L)[d] ≥ Σ_{j≥1} 2^{−j} (L+j)!/(L+j−d)!, summed term by term in
  // 50 digits up to j = 3000 (the rest is below 1e-300 of the sum for L ≤ 200, d < 24)
  using Mp = boost::multiprecision::cpp_bin_float_50;
  double worst = 0;
  for (long L : {2L, 3L, 7L, 10L, 25L, 40L, 77L, 120L, 150L, 151L}) {
    const auto sums = inversion::detail::geometric_tail_sums<double, 24>(L);
    for (int d = 0; d < 24; ++d) {
      Mp total = 0, pw = 1;
      for (long j = 1; j <= 3000; ++j) {
        pw /= 2;
        Mp fall = pw;
        for (int k = 0; k < d; ++k) fall *= Mp(L + j - k);
        total += fall;
      }
      CAPTURE(L, d, sums[std::size_t(d)], double(total));
      CHECK(Mp(sums[std::size_t(d)]) >= total);
      const double rel = double(Mp(sums[std::size_t(d)]) / total - 1);
      CHECK(rel <= 1e-13);
      worst = std::max(worst, rel);
    }
  }
  std::printf("geometric_tail_sums: largest relative excess over the 50-digit sum %.2e\n", worst);
}
