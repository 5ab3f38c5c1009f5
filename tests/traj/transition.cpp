// Transition polynomials (Piazzi & Visioli, eq. (7)) checked against the
// literal sum of eq. (7) and the integral form eq. (8) by Gauss–Legendre
// quadrature, and for C^(l) continuity at 0 and τ.
#include <catch2/catch.hpp>

#include "flexinv/traj/transition.hpp"

#include <cmath>
#include <vector>

using flexinv::traj::TransitionPolynomial;

namespace {

double factorial(int n) {
  double f = 1;
  for (int k = 2; k <= n; ++k) f *= k;
  return f;
}

// Eq. (7) written out term by term, as printed.
double eq7(int l, double y1, double tau, double t) {
  double sum = 0;
  for (int i = 0; i <= l; ++i)
    sum += std::pow(-1.0, l - i) / (factorial(i) * factorial(l - i) * (2 * l - i + 1)) *
           std::pow(tau, i) * std::pow(t, 2 * l - i + 1);
  return y1 * factorial(2 * l + 1) / (factorial(l) * std::pow(tau, 2 * l + 1)) * sum;
}

// n-point Gauss–Legendre nodes/weights on [-1, 1] (Newton on P_n).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0);
  w.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

// Eq. (8) by quadrature (exact for the polynomial integrand of degree 2l).
double eq8(int l, double y1, double tau, double t) {
  std::vector<double> x, w;
  gauss_legendre(20, x, w);
  double integral = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double v = 0.5 * t * (x[i] + 1);
    integral += 0.5 * t * w[i] * std::pow(v, l) * std::pow(tau - v, l);
  }
  return y1 * factorial(2 * l + 1) / (factorial(l) * factorial(l) * std::pow(tau, 2 * l + 1)) *
         integral;
}

}  // namespace

TEST_CASE("transition polynomial agrees with eq. (7) and eq. (8)") {
  for (int l = 0; l <= 8; ++l) {
    for (double tau : {0.3, 0.8, 2.5}) {
      const double y1 = 0.1;
      TransitionPolynomial<double> y(l, y1, tau);
      for (int k = 0; k <= 40; ++k) {
        const double t = tau * k / 40.0;
        CAPTURE(l, tau, t);
        CHECK(y(t) == Approx(eq7(l, y1, tau, t)).margin(1e-14));
        CHECK(y(t) == Approx(eq8(l, y1, tau, t)).margin(1e-14));
      }
      CHECK(y(-1.0) == 0.0);
      CHECK(y(tau + 1) == y1);
      CHECK(y(tau) == Approx(y1).margin(1e-15));
    }
  }
}

TEST_CASE("transition polynomial is C^(l) over R and its derivatives match finite differences") {
  for (int l = 0; l <= 6; ++l) {
    const double tau = 0.8, y1 = 1.0;
    TransitionPolynomial<double> y(l, y1, tau);
    const double h = 1e-9;
    for (int k = 0; k <= l; ++k) {
      CAPTURE(l, k);
      // continuity at the joints: polynomial branch value equals the outside value
      CHECK(std::abs(y.derivative(0.0, k) - y.derivative(-h, k)) < 1e-6);
      CHECK(std::abs(y.derivative(tau, k) - y.derivative(tau + h, k)) < 1e-6);
    }
    // the (l+1)-th derivative jumps at t = 0 (it is (2l+1)!/(l!)^2 y1/τ^(l+1) · l! ≠ 0)
    CHECK(std::abs(y.derivative(0.0, l + 1)) > 1e-3);
    // derivatives match central differences inside (0, τ)
    for (int k = 0; k < 3; ++k) {
      for (double t : {0.1, 0.37, 0.61}) {
        const double fd = (y.derivative(t + 1e-6, k) - y.derivative(t - 1e-6, k)) / 2e-6;
        CHECK(y.derivative(t, k + 1) == Approx(fd).epsilon(1e-6).margin(1e-6));
      }
    }
    // monotone increase (ẏ ≥ 0 by eq. (8))
    for (int k = 1; k < 100; ++k) CHECK(y.derivative(tau * k / 100.0, 1) > 0);
  }
}

TEST_CASE("transition polynomial rejects invalid arguments with clear messages") {
  CHECK_THROWS_AS(TransitionPolynomial<double>(-1, 0.1, 1.0), flexinv::InvalidArgument);
  CHECK_THROWS_WITH(TransitionPolynomial<double>(-1, 0.1, 1.0), Catch::Contains("order l"));
  CHECK_THROWS_AS(TransitionPolynomial<double>(40, 0.1, 1.0), flexinv::InvalidArgument);
  CHECK_THROWS_WITH(TransitionPolynomial<double>(2, 0.1, -1.0), Catch::Contains("tau must be > 0"));
  CHECK_THROWS_AS(TransitionPolynomial<double>(2, NAN, 1.0), flexinv::InvalidArgument);
}
