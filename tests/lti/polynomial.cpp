// Tests of lti::Polynomial: each property checked through an independent path
// (direct power sums, finite differences, planted roots, the quadratic formula).
#include <catch2/catch.hpp>

#include "flexinv/lti/polynomial.hpp"
#include "support/random.hpp"

#include <cmath>
#include <limits>

using flexinv::CVector;
using flexinv::Vector;
using flexinv::lti::Polynomial;
using C = std::complex<double>;

namespace {

// Direct power sum, independent of Horner.
C power_sum(const Vector<double>& c, C s) {
  C v = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v += c(i) * std::pow(s, int(i));
  return v;
}

Vector<double> random_coeffs(flexinv::testing::Rng& rng, int n) {
  Vector<double> c(n + 1);
  for (int i = 0; i <= n; ++i) c(i) = flexinv::testing::uniform(rng, -2, 2);
  c(n) += c(n) < 0 ? -0.5 : 0.5;
  return c;
}

// Max over planted roots of the distance to the nearest computed root,
// relative to max(1, |root|); each computed root used once.
double match_error(const CVector<double>& planted, const CVector<double>& got) {
  std::vector<bool> used(got.size(), false);
  double worst = 0;
  for (Eigen::Index i = 0; i < planted.size(); ++i) {
    Eigen::Index best = -1;
    double bd = 0;
    for (Eigen::Index j = 0; j < got.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(planted(i) - got(j));
      if (best < 0 || d < bd) {
        best = j;
        bd = d;
      }
    }
    used[best] = true;
    worst = std::max(worst, bd / std::max(1.0, std::abs(planted(i))));
  }
  return worst;
}

}  // namespace

TEST_CASE("evaluation agrees with direct power sums", "[polynomial]") {
  const auto seed = flexinv::testing::seed();
  CAPTURE(seed);
  flexinv::testing::Rng rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector<double> c = random_coeffs(rng, 1 + trial % 8);
    const Polynomial<double> p(c);
    const C s(flexinv::testing::uniform(rng, -3, 3), flexinv::testing::uniform(rng, -3, 3));
    const C ref = power_sum(c, s);
    CHECK(std::abs(p(s) - ref) <= 1e-13 * (1 + std::abs(ref)) * std::pow(1 + std::abs(s), c.size()));
    CHECK(p(s.real()) == Approx(power_sum(c, C(s.real())).real()).epsilon(1e-12).margin(1e-12));
  }
}

TEST_CASE("descending order, trimming and accessors", "[polynomial]") {
  const Vector<double> desc = (Vector<double>(4) << 0, 2, -3, 5).finished();
  const auto p = Polynomial<double>::from_descending(desc);  // 2 s^2 - 3 s + 5
  CHECK(p.degree() == 2);
  CHECK(p.leading() == 2);
  CHECK(p[0] == 5);
  CHECK(p[1] == -3);
  CHECK(p[7] == 0);
  CHECK(p(2.0) == 7.0);
  CHECK(p.descending()(0) == 2);
  CHECK(Polynomial<double>().is_zero());
  CHECK(Polynomial<double>({0.0, 0.0}).is_zero());
  CHECK(Polynomial<double>({1.0, 1e-20}).trimmed(1e-15).degree() == 0);
  CHECK(Polynomial<double>::monomial(3, 2.0)(2.0) == 16.0);
}

TEST_CASE("derivative matches central finite differences", "[polynomial]") {
  flexinv::testing::Rng rng(flexinv::testing::seed(7));
  for (int trial = 0; trial < 10; ++trial) {
    const Polynomial<double> p(random_coeffs(rng, 2 + trial % 6));
    const double x = flexinv::testing::uniform(rng, -1, 1), h = 1e-5;
    const double fd = (p(x + h) - p(x - h)) / (2 * h);
    CHECK(p.derivative()(x) == Approx(fd).epsilon(1e-8).margin(1e-8));
    const double fd2 = (p(x + h) - 2 * p(x) + p(x - h)) / (h * h);
    CHECK(p.derivative(2)(x) == Approx(fd2).epsilon(1e-4).margin(1e-4));
    CHECK(p.derivative(p.degree() + 1).is_zero());
  }
}

TEST_CASE("arithmetic and division with remainder", "[polynomial]") {
  flexinv::testing::Rng rng(flexinv::testing::seed(11));
  for (int trial = 0; trial < 20; ++trial) {
    const Polynomial<double> a(random_coeffs(rng, 1 + trial % 7));
    const Polynomial<double> b(random_coeffs(rng, trial % 4));
    const C s(flexinv::testing::uniform(rng, -2, 2), flexinv::testing::uniform(rng, -2, 2));
    CHECK(std::abs((a * b)(s) - a(s) * b(s)) <= 1e-12 * (1 + std::abs(a(s) * b(s))));
    CHECK(std::abs((a + b)(s) - (a(s) + b(s))) <= 1e-12 * (1 + std::abs(a(s)) + std::abs(b(s))));
    CHECK(std::abs((a - b)(s) - (a(s) - b(s))) <= 1e-12 * (1 + std::abs(a(s)) + std::abs(b(s))));
    const auto dm = a.divmod(b);
    CHECK((dm.remainder.is_zero() || dm.remainder.degree() < std::max(1, b.degree())));
    const Polynomial<double> back = dm.quotient * b + dm.remainder;
    CHECK(back.degree() == a.degree());
    CHECK((back.coefficients() - a.coefficients()).norm() <= 1e-12 * a.coefficients().norm() * 10);
  }
}

TEST_CASE("from_roots gives real coefficients vanishing at the roots", "[polynomial]") {
  CVector<double> r(5);
  r << C(-1, 2), C(-1, -2), C(3, 0), C(0.5, 0.25), C(0.5, -0.25);
  const auto p = Polynomial<double>::from_roots(r, 2.0);
  CHECK(p.degree() == 5);
  CHECK(p.leading() == 2.0);
  for (Eigen::Index i = 0; i < r.size(); ++i) CHECK(std::abs(p(r(i))) < 1e-13);
  // (s^2 + 2s + 5)(s - 3): at s = 1, 8 * (-2) * ((1-0.5)^2 + 0.0625) * 2
  CHECK(p(1.0) == Approx(8.0 * -2.0 * 0.3125 * 2.0).epsilon(1e-14));
}

TEST_CASE("roots recover planted well-separated roots", "[polynomial]") {
  const auto seed = flexinv::testing::seed(3);
  CAPTURE(seed);
  flexinv::testing::Rng rng(seed);
  const int count = flexinv::testing::count(30);
  for (int trial = 0; trial < count; ++trial) {
    const int npairs = 1 + trial % 4, nreal = trial % 3;
    CVector<double> r(2 * npairs + nreal);
    for (int k = 0; k < npairs; ++k) {
      const C z(flexinv::testing::uniform(rng, -5, 5), flexinv::testing::uniform(rng, 0.5, 5));
      r(2 * k) = z;
      r(2 * k + 1) = std::conj(z);
    }
    for (int k = 0; k < nreal; ++k) r(2 * npairs + k) = C(flexinv::testing::uniform(rng, -5, 5), 0);
    // Keep only well-separated sets (pairwise distance >= 0.3).
    bool ok = true;
    for (Eigen::Index i = 0; i < r.size(); ++i)
      for (Eigen::Index j = i + 1; j < r.size(); ++j) ok = ok && std::abs(r(i) - r(j)) >= 0.3;
    if (!ok) continue;
    CAPTURE(trial, r.transpose());
    const auto p = Polynomial<double>::from_roots(r, flexinv::testing::uniform(rng, 0.5, 3));
    const CVector<double> got = p.roots();
    REQUIRE(got.size() == r.size());
    CHECK(match_error(r, got) < 1e-10);
    for (Eigen::Index i = 0; i < got.size(); ++i) {
      // real roots exactly real; non-real ones exactly conjugate-paired
      if (got(i).imag() != 0) {
        bool partner = false;
        for (Eigen::Index j = 0; j < got.size(); ++j) partner = partner || got(j) == std::conj(got(i));
        CHECK(partner);
      }
    }
    int nreal_got = 0;
    for (Eigen::Index i = 0; i < got.size(); ++i) nreal_got += got(i).imag() == 0;
    CHECK(nreal_got == nreal);
  }
}

TEST_CASE("exact zero roots and low degrees", "[polynomial]") {
  const Polynomial<double> p({0.0, 0.0, -4.0, 0.0, 1.0});  // s^2 (s^2 - 4)
  const CVector<double> r = p.roots();
  REQUIRE(r.size() == 4);
  int zeros = 0;
  for (Eigen::Index i = 0; i < 4; ++i) zeros += r(i) == C(0, 0);
  CHECK(zeros == 2);
  CHECK(match_error((CVector<double>(4) << 0, 0, 2, -2).finished(), r) < 1e-14);
  CHECK(Polynomial<double>({3.0}).roots().size() == 0);
  CHECK(Polynomial<double>({3.0, 2.0}).roots()(0) == C(-1.5, 0));
}

TEST_CASE("Jetto, Orsini & Romagnoli eq. (36): roots against the quadratic formula in s^2",
          "[polynomial][paper]") {
  // den = s^2 (s^4 + 19015.243 s^2 + 25179356.808), num = -0.295 s^4 + 98.736 s^2 + 3331956.636
  const auto den = Polynomial<double>::from_descending(
      (Vector<double>(7) << 1, 0, 19015.243, 0, 25179356.808, 0, 0).finished());
  const auto num = Polynomial<double>::from_descending(
      (Vector<double>(5) << -0.295, 0, 98.736, 0, 3331956.636).finished());
  // Independent path: x = s^2 solves a x^2 + b x + c = 0 (stable quadratic formula).
  auto quad = [](double a, double b, double c) {
    const double q = -0.5 * (b + std::copysign(std::sqrt(b * b - 4 * a * c), b));
    return std::pair<double, double>{q / a, c / q};
  };
  auto sqrt_roots = [](double x) {  // the two s with s^2 = x
    const C r = std::sqrt(C(x, 0));
    return std::pair<C, C>{r, -r};
  };
  const auto [x1, x2] = quad(1, 19015.243, 25179356.808);
  CVector<double> poles(6);
  poles << 0, 0, sqrt_roots(x1).first, sqrt_roots(x1).second, sqrt_roots(x2).first,
      sqrt_roots(x2).second;
  const auto [y1, y2] = quad(-0.295, 98.736, 3331956.636);
  CVector<double> zeros(4);
  zeros << sqrt_roots(y1).first, sqrt_roots(y1).second, sqrt_roots(y2).first,
      sqrt_roots(y2).second;
  const CVector<double> p = den.roots(), z = num.roots();
  CAPTURE(p.transpose(), z.transpose());
  CHECK(match_error(poles, p) < 1e-12);
  CHECK(match_error(zeros, z) < 1e-12);
  // The published figures (two significant decimals): poles ±37.84i, ±132.60i
  // (the paper prints 132.26, its coefficients give 132.60); zeros ±56.5i, ±59.43.
  CHECK(std::abs(std::sqrt(-x1) - 132.60) < 0.005);
  CHECK(std::abs(std::sqrt(-x2) - 37.84) < 0.005);
  for (Eigen::Index i = 0; i < 6; ++i)
    if (p(i) != C(0)) CHECK(p(i).real() == 0.0);  // purely imaginary pairs come out exact
  CHECK(std::abs(std::sqrt(-std::min(y1, y2)) - 56.5) < 0.05);
  CHECK(std::abs(std::sqrt(std::max(y1, y2)) - 59.43) < 0.005);
}

TEST_CASE("bad input throws with a message", "[polynomial][errors]") {
  using flexinv::InvalidArgument;
  CHECK_THROWS_AS(Polynomial<double>(Vector<double>(0)), InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>({1.0, std::nan("")}), InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>({1.0, std::numeric_limits<double>::infinity()}),
                  InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>().roots(), InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>({1.0, 1.0}).divmod(Polynomial<double>()), InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>().monic(), InvalidArgument);
  CVector<double> unpaired(2);
  unpaired << C(1, 1), C(2, -1);
  CHECK_THROWS_WITH(Polynomial<double>::from_roots(unpaired),
                    Catch::Contains("conjugate"));
  CHECK_THROWS_AS(Polynomial<double>::from_roots(unpaired.head(1)), InvalidArgument);
  CHECK_THROWS_AS(Polynomial<double>::from_roots(unpaired, 0.0), InvalidArgument);
}

TEST_CASE("float instantiation works with looser tolerances", "[polynomial][float]") {
  CVector<float> r(3);
  r << std::complex<float>(-1, 1), std::complex<float>(-1, -1), std::complex<float>(2, 0);
  const auto p = Polynomial<float>::from_roots(r);
  const CVector<float> got = p.roots();
  REQUIRE(got.size() == 3);
  double worst = 0;
  for (Eigen::Index i = 0; i < 3; ++i) {
    double bd = 1e9;
    for (Eigen::Index j = 0; j < 3; ++j) bd = std::min(bd, double(std::abs(got(j) - r(i))));
    worst = std::max(worst, bd);
  }
  CHECK(worst < 1e-5);
}
