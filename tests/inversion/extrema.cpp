// Certified extrema (inversion/extrema.hpp) against an independent 50-digit
// evaluation of the same inversion (tests/inversion/mp_oracle.hpp): on random
// plants up to transition order l = 12 and relative degree 8, every bracket must
// contain the 50-digit extremum, every evaluation's rounding bound must cover the
// 50-digit value, and a bracket wider than the tolerance must say so (status).
#include <catch2/catch.hpp>

#include "flexinv/inversion/extrema.hpp"
#include "inversion/mp_oracle.hpp"
#include "inversion/random_plants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;
using C = std::complex<double>;

namespace {

struct Case {
  ZpkPlant<double> g;
  int l;
  double tau;
};

// relative degree r = k % 9 (0..8), up to 4 zeros, l in [r + 2, 12], τ in [0.6, 3]
Case random_case(testing::Rng& rng, int k) {
  const int r = k % 9;
  const int m = int(testing::uniform(rng, 0, 4.999));
  const int n = std::min(r + m, 12);
  const auto g = testing::random_plant(rng, n, n - r);
  const int l = k % 3 == 0 ? 12 : std::min(12, r + 2 + int(testing::uniform(rng, 0, 11 - r - 1e-9)));
  return {g, std::max(l, r + 2), testing::uniform(rng, 0.6, 3.0)};
}

}  // namespace

TEST_CASE("every evaluation's running error bound covers the 50-digit value, up to l = 12 and r = 8") {
  testing::Rng rng(testing::seed(41));
  std::vector<double> ratios;
  for (int k = 0; k < 9; ++k) {
    const Case c = random_case(rng, k);
    const ExactInversion<double> inv(c.g, c.l, 1.0, c.tau);
    const testing::MpInversion mp(c.g, c.l, 1.0, c.tau);
    CAPTURE(k, c.l, c.tau, c.g.zeros, c.g.poles);
    for (int i = 0; i <= 16; ++i) {
      const double s = -0.5 + 2.0 * i / 16;
      for (int d = 0; d <= 2; ++d) {
        double err;
        const double v = inv.region_at(s).derivative(s, d, err);
        const double truth = double(mp.derivative_s(testing::Mp(s), d) * pow(testing::Mp(c.tau), d));
        CAPTURE(s, d, v, truth, err);
        CHECK(std::abs(v - truth) <= err);
        if (std::abs(v - truth) > 1e-14 * (1 + std::abs(truth))) ratios.push_back(err / std::abs(v - truth));
      }
    }
  }
  std::sort(ratios.begin(), ratios.end());
  if (!ratios.empty())
    std::printf("evaluation bound / actual error (errors above 1e-14): median %.3g, 90%% %.3g, max %.3g (n = %zu)\n",
                ratios[ratios.size() / 2], ratios[ratios.size() * 9 / 10], ratios.back(), ratios.size());
}

TEST_CASE("certified brackets contain the 50-digit extremum on random plants up to l = 12 and r = 8") {
  testing::Rng rng(testing::seed(43));
  const double tol = 1e-9;
  std::vector<double> widths, relative;
  int certified = 0, wide = 0, values = 0, values_1e12 = 0;
  for (int k = 0; k < 9; ++k) {
    const Case c = random_case(rng, k);
    const ExactInversion<double> inv(c.g, c.l, 1.0, c.tau);
    const testing::MpInversion mp(c.g, c.l, 1.0, c.tau);
    // the span to scan: the tails beyond are within 1e-13 of their limits (rigorous tail extents)
    const auto spans = inversion::detail::spans_of(inv, 0, 1e-13);
    const double a = spans.front().a * c.tau - 0.1, b = spans.back().b * c.tau + 0.1;
    for (int d = 0; d <= 2; ++d) {
      CAPTURE(k, d, c.l, c.g.relative_degree(), c.tau, c.g.zeros, c.g.poles);
      const auto x = certified_extrema(inv, d, ExtremaSettings<double>{tol, 16, 1e-10, 50000});
      const auto truth = testing::mp_extreme(mp, d, a, b, 150, {std::isfinite(x.t_max) ? x.t_max : 0.0,
                                                                std::isfinite(x.t_min) ? x.t_min : 0.0}, 40);
      // the limits at ±∞ belong to the sup / inf too
      const testing::Mp lim_hi = d == 0 ? mp.theta_f() : testing::Mp(0);
      const testing::Mp sup = std::max(std::max(truth.max, lim_hi), testing::Mp(0));
      const testing::Mp inf = std::min(std::min(truth.min, lim_hi), testing::Mp(0));
      CAPTURE(x.max_lower, x.max_upper, double(sup), x.min_lower, x.min_upper, double(inf), x.bound, int(x.status));
      CHECK(testing::Mp(x.max_upper) >= sup);
      CHECK(testing::Mp(x.min_lower) <= inf);
      // the attained values are below the sup / above the inf
      const testing::Mp at_max = std::isfinite(x.t_max) ? mp.derivative(x.t_max, d) : (x.t_max > 0 ? lim_hi : testing::Mp(0));
      const testing::Mp at_min = std::isfinite(x.t_min) ? mp.derivative(x.t_min, d) : (x.t_min > 0 ? lim_hi : testing::Mp(0));
      CHECK(testing::Mp(x.max_lower) <= at_max);
      CHECK(testing::Mp(x.min_upper) >= at_min);
      // max_value / min_value are the values at t_max / t_min (#26: the summary's max/min
      // were bracket ends), within the rounding bound of that evaluation, and inside the bracket
      const double val_tol_max = std::max(x.rounding, 1e-12 * std::max(1.0, std::abs(double(at_max))));
      const double val_tol_min = std::max(x.rounding, 1e-12 * std::max(1.0, std::abs(double(at_min))));
      CAPTURE(x.max_value, double(at_max), x.min_value, double(at_min), x.rounding);
      CHECK(double(abs(testing::Mp(x.max_value) - at_max)) <= val_tol_max);
      CHECK(double(abs(testing::Mp(x.min_value) - at_min)) <= val_tol_min);
      CHECK(x.max_lower <= x.max_value);
      CHECK(x.max_value <= x.max_upper);
      CHECK(x.min_lower <= x.min_value);
      CHECK(x.min_value <= x.min_upper);
      if (double(abs(testing::Mp(x.max_value) - at_max)) <= 1e-12 * std::max(1.0, std::abs(double(at_max)))) ++values_1e12;
      ++values;
      if (x.status == ExtremaStatus::certified) {
        CHECK(x.bound <= tol);
        ++certified;
      } else {
        CHECK(x.bound > tol);
        ++wide;
      }
      widths.push_back(x.bound);
      relative.push_back(x.bound / std::max({std::abs(x.max_lower), std::abs(x.min_upper), 1e-300}));
      std::printf("  l = %2d r = %d tau = %.2f d = %d: width %.3g (relative %.3g) %s\n", c.l, c.g.relative_degree(), c.tau,
                  d, x.bound, relative.back(), x.status == ExtremaStatus::certified ? "certified" : "wide (status)");
    }
  }
  std::sort(widths.begin(), widths.end());
  std::sort(relative.begin(), relative.end());
  std::printf("extrema brackets: %d certified to 1e-9, %d wider (status says so); width median %.3g, max %.3g; "
              "relative width median %.3g, max %.3g\n",
              certified, wide, widths[widths.size() / 2], widths.back(), relative[relative.size() / 2], relative.back());
  std::printf("attained max values within 1e-12 (relative to max(1, |value|)) of the 50-digit value: %d of %d\n",
              values_1e12, values);
}

TEST_CASE("a bracket that rounding keeps wide says so, and check_bounds never decides it wrongly") {
  // Table II plant at l = 12 and τ = 0.8: the slow-mode cancellation (k!/|zτ|^k ≈ 4e6) and the
  // order leave θ̈ with a rounding bound far above 1e-9
  const auto g = testing::piazzi_visioli_design_plant();
  const ExactInversion<double> inv(g, 12, 0.1, 0.8);
  const testing::MpInversion mp(g, 12, 0.1, 0.8);
  const auto x = certified_extrema(inv, 2);
  const auto truth = testing::mp_extreme(mp, 2, -3.0, 4.0, 700, {std::isfinite(x.t_max) ? x.t_max : 0.0});
  CAPTURE(x.max_lower, x.max_upper, double(truth.max), x.bound);
  CHECK(x.status != ExtremaStatus::certified);
  CHECK(testing::Mp(x.max_upper) >= truth.max);
  CHECK(testing::Mp(x.max_lower) <= truth.max);
  // limits around the true peak: a decision, when made, agrees with the 50-digit truth
  const double peak = double(truth.max), lo = double(truth.min) - 1.0;
  for (double rel : {-1e-2, -1e-4, -1e-6, 1e-6, 1e-4, 1e-2}) {
    const double hi = peak * (1 + rel);
    const ExtremaSettings<double> es;
    long evaluations = 0;
    const BoundCheck c = check_bounds(inv, 2, lo, hi, es, &evaluations);
    CAPTURE(rel, int(c), evaluations);
    // the evaluation budget holds (overshoot at most one span's initial grid)
    CHECK(evaluations <= es.max_evaluations + es.initial_cells + 1);
    if (c == BoundCheck::Holds) CHECK(rel > 0);
    if (c == BoundCheck::Violated) CHECK(rel < 0);
  }
  // a well-conditioned case decides both sides 1e-6 away from the 50-digit peak
  const ExactInversion<double> good(g, 2, 0.1, 0.8);
  const testing::MpInversion mpg(g, 2, 0.1, 0.8);
  const double pk = double(testing::mp_extreme(mpg, 2, -3.0, 4.0, 700).max);
  CHECK(check_bounds(good, 2, -100.0, pk * (1 + 1e-6)) == BoundCheck::Holds);
  CHECK(check_bounds(good, 2, -100.0, pk * (1 - 1e-6)) == BoundCheck::Violated);
  // a budget too small to prove the bound says Undecided, never Holds
  ExtremaSettings<double> tiny;
  tiny.max_evaluations = 1;
  CHECK(check_bounds(good, 2, -100.0, pk * (1 + 1e-6), tiny) == BoundCheck::Undecided);
}
