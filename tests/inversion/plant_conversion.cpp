// lti::TransferFunction ↔ inversion::ZpkPlant. Independent path: G(s) evaluated
// from the coefficients (Horner) against the product of root factors, at
// random complex points, on a seeded family of random plants; the roots
// survive the round trip.
#include <catch2/catch.hpp>

#include "flexinv/inversion/plant_conversion.hpp"
#include "inversion/random_plants.hpp"

#include <algorithm>
#include <complex>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;
using C = std::complex<double>;

namespace {

// The largest distance from a root of `a` to its nearest root of `b`, relative to max(1, |root|).
double root_distance(const CVector<double>& a, const CVector<double>& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    double best = 1e300;
    for (Eigen::Index j = 0; j < b.size(); ++j) best = std::min(best, std::abs(a[i] - b[j]));
    worst = std::max(worst, best / std::max(1.0, std::abs(a[i])));
  }
  return worst;
}

}  // namespace

TEST_CASE("ZpkPlant -> TransferFunction -> ZpkPlant: same G(s) at random points, same roots") {
  testing::Rng rng(testing::seed(41));
  CAPTURE(testing::seed(41));
  const int cases = testing::count(40);
  for (int k = 0; k < cases; ++k) {
    const int n = 1 + k % 7, m = int(testing::uniform(rng, 0, n + 1 - 1e-9));
    ZpkPlant<double> p = testing::random_plant(rng, n, m);
    p.gain *= testing::uniform(rng, -3.0, 3.0);
    CAPTURE(k, p.zeros, p.poles, p.gain);
    const lti::TransferFunction<double> g = to_transfer_function(p);
    CHECK(g.num().degree() == m);
    CHECK(g.den().degree() == n);
    for (int i = 0; i < 10; ++i) {
      const C s(testing::uniform(rng, -15, 15), testing::uniform(rng, -15, 15));
      const C a = p(s), b = g(s);
      CAPTURE(s, a, b);
      CHECK(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)));
    }
    const ZpkPlant<double> q = to_zpk(g);
    CHECK(q.zeros.size() == m);
    CHECK(q.poles.size() == n);
    CHECK(q.gain == Approx(p.gain).epsilon(1e-12));
    CHECK(root_distance(p.zeros, q.zeros) < 1e-7);
    CHECK(root_distance(q.zeros, p.zeros) < 1e-7);
    CHECK(root_distance(p.poles, q.poles) < 1e-7);
    CHECK(q.dc_gain() == Approx(p.dc_gain()).epsilon(1e-9));
  }
}

TEST_CASE("TransferFunction from coefficients -> ZpkPlant: the frequency response and the inversion's theta_f") {
  // G(s) = 3 (s - 2)(s + 5) / ((s + 1)(s^2 + 2 s + 10)(s + 4)): a non-minimum-phase zero at 2
  const VectorXd num = (VectorXd(3) << 3, 9, -30).finished();
  const VectorXd den = (VectorXd(5) << 1, 7, 24, 58, 40).finished();
  const auto g = lti::TransferFunction<double>::from_coefficients(num, den);
  const ZpkPlant<double> p = to_zpk(g);
  CHECK(p.gain == 3.0);
  CHECK(p.relative_degree() == 2);
  for (double w : {0.0, 0.3, 1.0, 3.16, 10.0, 100.0}) {
    CAPTURE(w);
    CHECK(std::abs(p(C(0, w)) - g(C(0, w))) <= 1e-12 * std::abs(g(C(0, w))));
  }
  // G(0) = 3 (−2)(5) / (1 · 10 · 4) = −0.75 by hand
  CHECK(p.dc_gain() == Approx(-0.75).epsilon(1e-13));
  const auto e = InverseExpansion<double>::from_plant(p);
  const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(2, 1.5, 1.0));
  CHECK(inv.theta_f() == Approx(-2.0).epsilon(1e-12));
}

TEST_CASE("plant conversions refuse what has no plant") {
  const auto zero = lti::TransferFunction<double>::from_coefficients((VectorXd(1) << 0).finished(),
                                                                     (VectorXd(2) << 1, 1).finished());
  CHECK_THROWS_AS(to_zpk(zero), InvalidArgument);
  CHECK_THROWS_WITH(to_zpk(zero), Catch::Contains("numerator is zero"));
  ZpkPlant<double> bad;
  bad.zeros = (CVector<double>(1) << C(1, 2)).finished();  // no conjugate partner
  bad.poles = (CVector<double>(2) << C(-1, 0), C(-2, 0)).finished();
  CHECK_THROWS_WITH(to_transfer_function(bad), Catch::Contains("conjugate"));
}
