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

TEST_CASE("inversion of random plants reproduces y(t, tau) by forward simulation") {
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
  SECTION("a zero near the origin is refused with its time constant, not run for 1e13 s") {
    // Hardening finding (#26): zeros = [1e-12, -6.93] on the paper scenario ran for more
    // than 300 s (truncate split a 1e13-wide tail down to the spacing of double forever)
    for (double z0 : {1e-12, -1e-12, 1e-9, -1e-6}) {
      CAPTURE(z0);
      CVector<double> z(2);
      z << z0, -6.93;
      const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
      CHECK_THROWS_AS(InverseExpansion<double>::from_plant(g), NotApplicable);
      CHECK_THROWS_WITH(InverseExpansion<double>::from_plant(g),
                        Catch::Contains("max_time_constant") && Catch::Contains("time constant"));
    }
    // the default keeps a slow but runnable zero (time constant 500 s)
    CVector<double> z(2);
    z << 2e-3, -6.93;
    CHECK_NOTHROW(InverseExpansion<double>::from_plant(ZpkPlant<double>::with_dc_gain(z, p, 1.0)));
  }
  SECTION("zero without conjugate partner") {
    CVector<double> z(1);
    z << C(1.0, 1.0);
    CHECK_THROWS_AS(ZpkPlant<double>::with_dc_gain(z, p, 1.0).validate(), InvalidArgument);
  }
}

TEST_CASE("truncate ends on the tail of a zero near the origin (max_time_constant raised)") {
  // With the cap raised, a zero at +1e-9 leaves a left tail ~3e10 s long, where the
  // spacing of double exceeds truncate's resolution: the cell split must stop there.
  CVector<double> z(2), p(2);
  z << 1e-9, -6.93;
  p << C(-1.16, 2.99), C(-1.16, -2.99);
  const auto g = ZpkPlant<double>::with_dc_gain(z, p, 1.0);
  AnalyticSettings<double> as;
  as.max_time_constant = 1e10;
  const InverseExpansion<double> e = InverseExpansion<double>::from_plant(g, as);
  const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(2, 0.1, 1.0));
  const auto tr = truncate(inv, 2e-4, 2e-4);
  CAPTURE(tr.preaction_start, tr.t_f);
  // |θ| ≤ ε0 before t_s and |θ(t_s⁺)| has reached ε0 within the spacing of t there: the
  // preaction starts on the 1e9 s scale of the mode (ln(|θ(0)|/ε0)/1e-9), checked on θ itself
  REQUIRE(tr.preaction_start < -1e8);
  CHECK(std::abs(inv(tr.preaction_start)) <= 2e-4);
  CHECK(std::abs(inv(tr.preaction_start * (1 - 1e-3))) > 2e-4);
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

namespace {

/// The tip error of the double inversion θ̃, measured by forward simulation: θ̃ as the cubic
/// Hermite input of simulate_tip (θ̃, θ̃' at the nodes, its default piece width) through the
/// plant's modal realization by the lti core's exact forced response (matrix exponentials),
/// in long double, against the desired transition polynomial. In double (simulate_tip's path,
/// run too) the response's own rounding (states rounded at each of ~2e5 steps, times the modal
/// output's cancellation Σ|cⱼxⱼ| ≫ |y|) reached 2e-2 on the clustered-pole plant; the floor
/// counts the double response's departure from the long-double one scaled by 2^-11 (11 more
/// bits) × 16, plus plant_l1 times the Hermite interpolation bound of θ.
struct TipMeasurement {
  double error = 0;         ///< max over the grid of |y − y_d| (long-double response)
  double double_error = 0;  ///< the same with the double response
  double floor = 0;         ///< what the measurement cannot resolve
};

TipMeasurement measure_tip(const ZpkPlant<double>& g, const InverseExpansion<double>& e,
                           const ExactInversion<double>& inv) {
  using L = long double;
  const auto tr = truncate(inv, 1e-13, 1e-13);
  const double tau = inv.tau();
  // simulate_tip's input (its default piece width)
  double h = std::min(tau * 1e-3, (tr.t_f - tr.preaction_start) / 20000);
  if (!(h > 0)) h = tau * 1e-3;
  double bound = 0;
  const auto u = hermite_command(inv, tr, h, &bound);
  // the grid: the whole window and the motion itself (slow zeros make the window long), each
  // time moved to the next piece boundary (whole pieces are steps of few distinct lengths,
  // whose exponentials the responder caches), then 2 s after t_f
  std::vector<double> nodes, t;
  for (Eigen::Index k = 0; k < u.pieces(); ++k) nodes.push_back(u.breakpoint(k));
  auto snap = [&](double v) { t.push_back(*std::lower_bound(nodes.begin(), nodes.end() - 1, v)); };
  for (double v : uniform_grid(tr.preaction_start, tr.t_f, 1500)) snap(v);
  for (double v : uniform_grid(std::max(tr.preaction_start, -0.5 * tau), std::min(1.5 * tau, tr.t_f), 500)) snap(v);
  for (int k = 1; k <= 200; ++k) t.push_back(tr.t_f + 0.01 * k);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  const Vector<double> grid = Eigen::Map<const Vector<double>>(t.data(), Eigen::Index(t.size()));
  lti::ForcedResponder<double> responder(modal_realization(g));
  const auto resp = responder(u, Vector<double>(), tr.preaction_start, grid);
  // the same input in long double
  std::vector<L> breaks;
  std::vector<Vector<L>> coeffs;
  for (Eigen::Index k = 0; k < u.pieces(); ++k) {
    breaks.push_back(L(u.breakpoint(k)));
    coeffs.push_back(u.coefficients(k).col(0).cast<L>());
  }
  ZpkPlant<L> gl;
  gl.zeros = g.zeros.cast<std::complex<L>>();
  gl.poles = g.poles.cast<std::complex<L>>();
  gl.gain = L(g.gain);
  lti::ForcedResponder<L> responder_l(modal_realization(gl));
  const Vector<L> grid_l = grid.cast<L>();
  const auto resp_l = responder_l(lti::PiecewisePolynomial<L>::from_pieces(breaks, coeffs), Vector<L>(),
                                  L(tr.preaction_start), grid_l);
  const traj::TransitionPolynomial<L> yd(inv.order(), L(inv.amplitude()), L(tau));
  TipMeasurement m;
  L departure = 0;
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    const L want = yd(grid_l[i]);
    m.error = std::max(m.error, double(std::abs(resp_l.y(0, i) - want)));
    m.double_error = std::max(m.double_error, double(std::abs(L(resp.y(0, i)) - want)));
    departure = std::max(departure, std::abs(resp_l.y(0, i) - L(resp.y(0, i))));
  }
  m.floor = e.plant_l1 * bound + double(departure) * 16 / 2048 + 1e-15;
  return m;
}

struct Distribution {
  std::vector<double> q;
  void add(double v) { q.push_back(v); }
  double at(double f) {
    std::sort(q.begin(), q.end());
    return q.empty() ? 0.0 : q[std::min(q.size() - 1, std::size_t(f * double(q.size())))];
  }
  int within(double k) const { return int(std::count_if(q.begin(), q.end(), [&](double v) { return v <= k; })); }
};

}  // namespace

TEST_CASE("estimate_accuracy() is >= the tip error of forward simulation, within 100x in most cases, and flags lost digits") {
  // sweep (fixed seed): random plants up to relative degree 10 and l = 12, nearly coincident
  // zeros (1e-3 ... 1e-6 apart, real and complex), lightly damped zeros, zeros near the origin
  // (slow modes), and one zero with nine poles over -1..-4; measured: measure_tip above
  testing::Rng rng(testing::seed(61));
  Distribution estimate, rigorous;
  int cases = 0, flagged = 0, resolved = 0;
  auto run = [&](const ZpkPlant<double>& g, int l, double tau, const char* what) {
    const auto e = InverseExpansion<double>::from_plant(g);
    const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(l, 1.0, tau));
    const auto acc = estimate_accuracy(e, inv);
    const auto m = measure_tip(g, e, inv);
    CAPTURE(what, cases, l, tau, g.zeros, g.poles, acc.tip_error, acc.tip_error_estimate, acc.tip_error_smooth,
            acc.tip_error_rounding, m.error, m.double_error, m.floor);
    CHECK(acc.tip_error + m.floor >= m.error);           // rigorous
    CHECK(acc.tip_error_estimate + m.floor >= m.error);  // the estimate, every case
    CHECK(acc.tip_error_estimate <= acc.tip_error * 1.0001 + 1e-30);
    ++cases;
    if (m.error > 10 * m.floor) {  // the measurement resolves the error to 10 %
      ++resolved;
      CHECK(acc.tip_error_estimate >= m.error);
      estimate.add(acc.tip_error_estimate / m.error);
      rigorous.add(acc.tip_error / m.error);
    }
    if (acc.relative_tip_error > InversionAccuracy<double>::warn_relative) {
      ++flagged;
      CHECK(acc.status != AccuracyStatus::accurate);
    }
    // a measured loss above a threshold is never reported below it (y1 = 1)
    const double proven = m.error - m.floor;  // the loss the measurement proves
    if (proven > InversionAccuracy<double>::refuse_relative) CHECK(acc.status == AccuracyStatus::unreliable);
    if (proven > InversionAccuracy<double>::warn_relative) CHECK(acc.status != AccuracyStatus::accurate);
  };
  using C = std::complex<double>;
  for (int k = 0; k < 24; ++k) {
    const int r = 2 + k % 9;  // 2..10
    const int m = int(testing::uniform(rng, 1, 3.999));
    const auto g = testing::random_plant(rng, r + m, m);
    const int l = std::min(12, r + 2 + int(testing::uniform(rng, 0, 2.999)));
    run(g, l, testing::uniform(rng, 0.5, 2.0), "random, high relative degree");
  }
  for (double sep : {1e-3, 1e-4, 1e-5, 1e-6}) {
    CVector<double> z(2), p(4);
    z << 2.0, 2.0 + sep;
    p << -1.0, -2.0, -3.0, -4.0;
    for (double tau : {1.0, 3.0}) run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 4, tau, "nearly coincident zeros");
  }
  for (double sep : {1e-3, 1e-5}) {
    CVector<double> z(2), p(5);
    z << -2.0, -2.0 - sep;  // stable
    p << -1.0, C(-1.5, 4.0), C(-1.5, -4.0), -3.0, -6.0;
    run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 5, 1.5, "nearly coincident stable zeros");
  }
  for (double sep : {1e-3, 1e-4}) {
    CVector<double> z(4), p(6);
    z << C(1.5, 2.0), C(1.5, -2.0), C(1.5 + sep, 2.0), C(1.5 + sep, -2.0);
    p << -1.0, C(-0.8, 3.0), C(-0.8, -3.0), -2.5, C(-2.0, 6.0), C(-2.0, -6.0);
    run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 4, 2.0, "nearly coincident complex pairs");
  }
  for (int k = 0; k < 6; ++k) {
    // lightly damped zeros: ζ = 0.02 or 0.05, stable or unstable, ω 5..10
    const double zeta = k % 2 == 0 ? 0.02 : 0.05, w = testing::uniform(rng, 5.0, 10.0);
    const double re = (k % 3 == 0 ? 1.0 : -1.0) * zeta * w, im = w * std::sqrt(1 - zeta * zeta);
    const int r = 4 + 2 * (k % 3);  // 4, 6, 8 with the two zeros
    const auto base = testing::random_plant(rng, r + 2, 0);
    CVector<double> z(2);
    z << C(re, im), C(re, -im);
    run(ZpkPlant<double>::with_dc_gain(z, base.poles, 1.0), r + 2, testing::uniform(rng, 1.0, 2.0),
        "lightly damped zeros");
  }
  for (double z0 : {0.05, -0.05, 0.1, -0.2}) {
    // a zero near the origin (a slow mode: the Taylor form on [0, 1]) beside a fast one
    const auto base = testing::random_plant(rng, 8, 0);
    CVector<double> z(2);
    z << z0, 6.0;
    run(ZpkPlant<double>::with_dc_gain(z, base.poles, 1.0), 8, testing::uniform(rng, 1.0, 2.0), "zero near the origin");
  }
  {
    CVector<double> z(1), p(9);
    z << -1.5;
    p << -1.0, -1.4, -1.8, -2.2, -2.6, -3.0, -3.4, -3.7, -4.0;  // relative degree 8
    for (double tau : {0.5, 1.0, 2.0}) run(ZpkPlant<double>::with_dc_gain(z, p, 1.0), 10, tau, "one zero, poles over -1..-4");
  }
  const int n = int(estimate.q.size());
  std::printf("estimate_accuracy(): %d cases, %d flagged, %d resolved by the measurement (error > 10 x its floor); "
              "predicted / measured tip error: min %.3g, median %.3g, 90th percentile %.3g, max %.3g; "
              "within 10x: %d, within 100x: %d of %d\n",
              cases, flagged, resolved, estimate.at(0), estimate.at(0.5), estimate.at(0.9), estimate.at(1.0),
              estimate.within(10), estimate.within(100), n);
  std::printf("rigorous accuracy() tip bound / measured over the same cases: min %.3g, median %.3g, max %.3g\n",
              rigorous.at(0), rigorous.at(0.5), rigorous.at(1.0));
  CHECK(n >= 16);                                // a fraction over fewer cases says little
  CHECK(10 * estimate.within(100) >= 8 * n);     // at least 80 % within 100x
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
