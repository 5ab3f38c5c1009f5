// Tests of lti::TransferFunction against closed forms and direct products.
#include <catch2/catch.hpp>

#include "flexinv/lti/transfer_function.hpp"
#include "support/random.hpp"

#include <cmath>

using flexinv::CVector;
using flexinv::Vector;
using flexinv::lti::Polynomial;
using flexinv::lti::TransferFunction;
using C = std::complex<double>;

namespace {
Vector<double> vec(std::initializer_list<double> v) {
  return Eigen::Map<const Vector<double>>(v.begin(), Eigen::Index(v.size()));
}

TransferFunction<double> jetto_eq36() {
  // Jetto, Orsini & Romagnoli, eq. (36): tip displacement over base torque.
  return TransferFunction<double>::from_coefficients(
      vec({-0.295, 0, 98.736, 0, 3331956.636}), vec({1, 0, 19015.243, 0, 25179356.808, 0, 0}));
}
}  // namespace

TEST_CASE("Jetto, Orsini & Romagnoli eq. (36): structure, poles and zeros", "[tf][paper]") {
  const auto g = jetto_eq36();
  CHECK(g.relative_degree() == 2);
  CHECK(g.is_proper());
  CHECK(g.is_strictly_proper());
  CHECK_THROWS_AS(g.dc_gain(), flexinv::NotApplicable);
  const CVector<double> p = g.poles(), z = g.zeros();
  REQUIRE(p.size() == 6);
  REQUIRE(z.size() == 4);
  // Imaginary parts of the poles, sorted: 0, 0, ±37.84, ±132.60 (coefficients
  // are authoritative over the printed 132.26).
  std::vector<double> pim;
  for (Eigen::Index i = 0; i < p.size(); ++i) pim.push_back(std::abs(p(i).imag()));
  std::sort(pim.begin(), pim.end());
  CHECK(pim[0] == 0);
  CHECK(pim[1] == 0);
  CHECK(pim[2] == Approx(37.84).margin(0.005));
  CHECK(pim[4] == Approx(132.60).margin(0.005));
  int imag_zeros = 0, real_zeros = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    if (z(i).real() == 0) {
      ++imag_zeros;
      CHECK(std::abs(z(i).imag()) == Approx(56.5).margin(0.05));
    } else if (z(i).imag() == 0) {
      ++real_zeros;
      CHECK(std::abs(z(i).real()) == Approx(59.43).margin(0.005));
    }
  }
  CHECK(imag_zeros == 2);
  CHECK(real_zeros == 2);
}

TEST_CASE("from_zpk evaluates as the product form", "[tf]") {
  flexinv::testing::Rng rng(flexinv::testing::seed(5));
  CVector<double> z(3), p(4);
  z << C(-1, 0), C(2, 3), C(2, -3);
  p << C(-0.5, 4), C(-0.5, -4), C(-3, 0), C(0.25, 0);
  const double k = -1.75;
  const auto g = TransferFunction<double>::from_zpk(z, p, k);
  CHECK(g.num().leading() / g.den().leading() == Approx(k));
  for (int t = 0; t < 10; ++t) {
    const C s(flexinv::testing::uniform(rng, -4, 4), flexinv::testing::uniform(rng, -4, 4));
    C ref = k;
    for (Eigen::Index i = 0; i < z.size(); ++i) ref *= s - z(i);
    for (Eigen::Index i = 0; i < p.size(); ++i) ref /= s - p(i);
    CHECK(std::abs(g(s) - ref) <= 1e-13 * std::abs(ref));
  }
  CHECK(TransferFunction<double>::from_zpk(z, p, 0.0).num().is_zero());
}

TEST_CASE("DC gain, frequency response and inverse against closed forms", "[tf]") {
  // G = (s + 2) / (s^2 + 3 s + 4): G(0) = 1/2.
  const auto g = TransferFunction<double>::from_coefficients(vec({1, 2}), vec({1, 3, 4}));
  CHECK(g.dc_gain() == Approx(0.5).epsilon(1e-15));
  // s / (s (s + 4)) -> common s cancelled: 1/4.
  const TransferFunction<double> h(Polynomial<double>({0.0, 1.0}),
                                   Polynomial<double>({0.0, 4.0, 1.0}));
  CHECK(h.dc_gain() == Approx(0.25).epsilon(1e-15));
  // First order a/(s + a): |G(iw)| = a / sqrt(w^2 + a^2), arg = -atan(w/a).
  const double a = 3.0;
  const TransferFunction<double> f(Polynomial<double>({a}), Polynomial<double>({a, 1.0}));
  const Vector<double> w = vec({0, 0.1, 1, 3, 10, 1000});
  const CVector<double> fr = f.frequency_response(w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    CHECK(std::abs(fr(i)) == Approx(a / std::hypot(w(i), a)).epsilon(1e-14));
    CHECK(std::arg(fr(i)) == Approx(-std::atan(w(i) / a)).margin(1e-14));
  }
  const auto gi = g.inverse();
  CHECK(gi.relative_degree() == -1);
  CHECK_FALSE(gi.is_proper());
  for (double x : {0.3, -1.7, 5.0}) CHECK(g(x) * gi(x) == Approx(1.0).epsilon(1e-14));
  const auto gg = g * gi;
  CHECK(std::abs(gg(C(1, 1)) - 1.0) < 1e-14);
  const auto sum = g + f;
  CHECK(std::abs(sum(C(0.5, 2)) - (g(C(0.5, 2)) + f(C(0.5, 2)))) < 1e-14);
}

TEST_CASE("transfer function bad input throws", "[tf][errors]") {
  using flexinv::InvalidArgument;
  CHECK_THROWS_AS(TransferFunction<double>(Polynomial<double>({1.0}), Polynomial<double>()),
                  InvalidArgument);
  CHECK_THROWS_AS(TransferFunction<double>::from_coefficients(Vector<double>(0), vec({1, 2})),
                  InvalidArgument);
  CHECK_THROWS_AS(TransferFunction<double>::from_coefficients(vec({1}), Vector<double>(0)),
                  InvalidArgument);
  CHECK_THROWS_WITH(TransferFunction<double>::from_coefficients(vec({1}), vec({0, 1, 2})),
                    Catch::Contains("leading"));
  CHECK_THROWS_AS(TransferFunction<double>::from_coefficients(vec({1}), vec({1, std::nan("")})),
                  InvalidArgument);
  CHECK_THROWS_AS(TransferFunction<double>().inverse(), InvalidArgument);
  CHECK_THROWS_AS(TransferFunction<double>().zeros(), InvalidArgument);
  CHECK_THROWS_AS(jetto_eq36().frequency_response(vec({1, std::nan("")})), InvalidArgument);
}
