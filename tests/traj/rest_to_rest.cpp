// Rigid time-optimal rest-to-rest profiles: limits and boundary conditions by
// dense sampling, Pontryagin's structure (at every instant one limit is
// active), and the minimal time against independent computations: the
// trapezoid by integrating dt = dx / v_max(x) along the velocity limit curve,
// the jerk-limited profile by nested 1-D searches over symmetric seven-segment
// timings.
#include <catch2/catch.hpp>

#include "flexinv/traj/rest_to_rest.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::traj;

namespace {

// minimal time by quadrature of the velocity limit curve (no jerk limit):
// T = ∫ dx / min(v, √(2ax), √(2a(D − x))) = 2 ∫_0^{D/2} dx / min(v, √(2ax)); with
// x = (D/2)σ² the integrand D σ / min(v, σ√(aD)) is bounded (midpoint rule)
double trapezoid_time_by_quadrature(double D, double v, double a) {
  const int n = 2000000;
  double T = 0;
  for (int i = 0; i < n; ++i) {
    const double s = (i + 0.5) / n;
    T += 2 * D * s / std::min(v, s * std::sqrt(a * D)) / n;
  }
  return T;
}

// minimal time over symmetric seven-segment timings by nested 1-D searches:
// for a peak velocity v_p ≤ v_max, the shortest ramp 0 → v_p with peak
// acceleration a_p ≤ min(a_max, √(v_p j)) lasts T1 = a_p/j + v_p/a_p (convex in
// a_p: ternary search); the move lasts T1 + D/v_p if v_p·T1 ≤ D (grid search
// over v_p with local refinement)
double jerk_time_by_search(double D, double v, double a, double j) {
  auto ramp = [&](double vp) {
    double lo = 1e-12, hi = std::min(a, std::sqrt(vp * j));
    for (int it = 0; it < 200; ++it) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (m1 / j + vp / m1 <= m2 / j + vp / m2) hi = m2;
      else lo = m1;
    }
    const double ap = (lo + hi) / 2;
    return ap / j + vp / ap;
  };
  auto total = [&](double vp) {
    const double T1 = ramp(vp);
    return vp * T1 <= D ? T1 + D / vp : 1e300;
  };
  double best = 1e300, bv = 0, lo = 0, hi = v;
  for (int pass = 0; pass < 30; ++pass) {
    for (int i = 1; i <= 400; ++i) {
      const double vp = lo + (hi - lo) * i / 400;
      const double T = total(vp);
      if (T < best) {
        best = T;
        bv = vp;
      }
    }
    const double w = (hi - lo) / 50;
    lo = std::max(0.0, bv - w);
    hi = std::min(v, bv + w);
  }
  return best;
}

void check_profile(const RestToRest<double>& r, const RestToRestLimits<double>& lim) {
  const double D = r.distance, T = r.duration;
  CHECK(r(T + 1e-9, 0) == Approx(D).margin(1e-12));
  CHECK(std::abs(r(T - 1e-12, 1)) < 1e-9);
  for (int i = 0; i <= 4000; ++i) {
    const double t = T * i / 4000.0;
    CAPTURE(t);
    const double v = std::abs(r(t, 1)), a = std::abs(r(t, 2)), jj = std::abs(r(t, 3));
    REQUIRE(v <= lim.velocity * (1 + 1e-12));
    REQUIRE(a <= lim.acceleration * (1 + 1e-12));
    if (std::isfinite(lim.jerk)) REQUIRE(jj <= lim.jerk * (1 + 1e-12));
    // Pontryagin: one limit active (strictly inside segments)
    const bool active = v >= lim.velocity * (1 - 1e-9) || a >= lim.acceleration * (1 - 1e-9) ||
                        (std::isfinite(lim.jerk) && jj >= lim.jerk * (1 - 1e-9));
    bool at_switch = false;
    for (double s : r.switch_times) at_switch = at_switch || std::abs(t - s) < 1e-9;
    if (!at_switch) CHECK(active);
  }
}

}  // namespace

TEST_CASE("trapezoidal profiles: limits, rest at both ends, minimal time by quadrature") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(6); ++i) {
    RestToRestLimits<double> lim{testing::uniform(rng, 0.2, 3), testing::uniform(rng, 0.2, 5)};
    const double D = testing::uniform(rng, 0.01, 4) * (i % 2 ? -1 : 1);
    CAPTURE(D, lim.velocity, lim.acceleration);
    const auto r = rest_to_rest(D, lim);
    REQUIRE(r.kind == RestToRest<double>::Kind::Trapezoidal);
    check_profile(r, lim);
    CHECK(r.duration == Approx(trapezoid_time_by_quadrature(std::abs(D), lim.velocity, lim.acceleration)).epsilon(1e-7));
  }
}

TEST_CASE("jerk-limited profiles: limits, Pontryagin structure, minimal time by search") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(8); ++i) {
    RestToRestLimits<double> lim{testing::uniform(rng, 0.2, 3), testing::uniform(rng, 0.2, 5),
                                 testing::uniform(rng, 0.5, 40)};
    const double D = testing::uniform(rng, 0.005, 4);
    CAPTURE(D, lim.velocity, lim.acceleration, lim.jerk);
    const auto r = rest_to_rest(D, lim);
    REQUIRE(r.kind == RestToRest<double>::Kind::JerkLimited);
    check_profile(r, lim);
    const double Ts = jerk_time_by_search(D, lim.velocity, lim.acceleration, lim.jerk);
    CHECK(r.duration <= Ts * (1 + 1e-9));  // nothing the search finds is faster ...
    CHECK(r.duration == Approx(Ts).epsilon(1e-9));  // ... and the search gets there
    // a jerk limit only adds constraints: never faster than the trapezoid
    CHECK(r.duration >= rest_to_rest(D, RestToRestLimits<double>{lim.velocity, lim.acceleration}).duration);
  }
  // a huge jerk limit tends to the trapezoid
  const RestToRestLimits<double> stiff{1.0, 2.0, 1e7};
  CHECK(rest_to_rest(0.7, stiff).duration == Approx(rest_to_rest(0.7, RestToRestLimits<double>{1.0, 2.0}).duration).epsilon(1e-5));
}

TEST_CASE("moves exactly at the case boundaries (segments of zero or rounding-level length)") {
  const RestToRestLimits<double> lim{1.0, 2.0, 10.0}, trap{1.0, 2.0};
  // velocity limit just reached; acceleration limit just reached; trapezoid just touching v_max
  for (double D : {1.0 * (1.0 / 2.0 + 2.0 / 10.0), 2 * 8.0 / 100.0, 0.7, 0.3 * 3.0 * (0.3 / 3.0 + 3.0 / 7.0)}) {
    CAPTURE(D);
    check_profile(rest_to_rest(D, lim), lim);
    CHECK(rest_to_rest(D, lim).duration == Approx(jerk_time_by_search(D, 1.0, 2.0, 10.0)).epsilon(1e-9));
  }
  check_profile(rest_to_rest(0.5, trap), trap);  // D = v²/a
  const RestToRestLimits<double> odd{0.3, 3.0, 7.0};
  check_profile(rest_to_rest(0.3 * (0.3 / 3.0 + 3.0 / 7.0), odd), odd);
}

TEST_CASE("rest_to_rest rejects bad limits and a zero move") {
  CHECK_THROWS_WITH(rest_to_rest(1.0, RestToRestLimits<double>{-1.0, 1.0}), Catch::Contains("velocity"));
  CHECK_THROWS_WITH(rest_to_rest(1.0, RestToRestLimits<double>{1.0, 0.0}), Catch::Contains("acceleration"));
  CHECK_THROWS_WITH(rest_to_rest(1.0, RestToRestLimits<double>{1.0, 1.0, -2.0}), Catch::Contains("jerk"));
  CHECK_THROWS_WITH(rest_to_rest(0.0, RestToRestLimits<double>{}), Catch::Contains("nonzero"));
}
