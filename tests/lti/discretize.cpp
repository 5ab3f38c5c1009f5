// Exact discretization and sampled-input responses (lti/discretize.hpp),
// checked against closed forms: trigonometric Phi / Gamma of an oscillator,
// first- and second-order ODE solutions stitched interval by interval
// (undetermined coefficients, no matrix exponential), and the convergence
// order of ZOH / FOH sampling of a sinusoid.
#include <catch2/catch.hpp>

#include "flexinv/lti/discretize.hpp"
#include "support/random.hpp"

#include <cmath>
#include <complex>
#include <cstdio>

using namespace flexinv;
using lti::Hold;
using lti::StateSpace;
using cd = std::complex<double>;

namespace {

// x'' + a1 x' + a0 x = b0 (p0 + p1 tau) on one interval, local time tau from
// (x0, v0): particular polynomial + homogeneous part with distinct roots.
void second_order_linear_step(double a1, double a0, double b0, double p0, double p1, double h,
                              double& x, double& v) {
  const double q1 = b0 * p1 / a0;
  const double q0 = (b0 * p0 - a1 * q1) / a0;
  const cd disc = std::sqrt(cd(a1 * a1 - 4 * a0));
  const cd r1 = (-a1 + disc) / 2.0, r2 = (-a1 - disc) / 2.0;
  const double e0 = x - q0, e1 = v - q1;
  const cd c2 = (e1 - r1 * e0) / (r2 - r1), c1 = e0 - c2;
  x = q0 + q1 * h + std::real(c1 * std::exp(r1 * h) + c2 * std::exp(r2 * h));
  v = q1 + std::real(c1 * r1 * std::exp(r1 * h) + c2 * r2 * std::exp(r2 * h));
}

StateSpace<double> second_order(double a1, double a0, double b0) {
  MatrixXd A(2, 2), B(2, 1), C(1, 2), D(1, 1);
  A << 0, 1, -a0, -a1;
  B << 0, b0;
  C << 1, 0;
  D << 0.5;
  return {A, B, C, D};
}

VectorXd random_grid(testing::Rng& rng, int n, double t0, double t1) {
  VectorXd t(n);
  t(0) = t0;
  for (int i = 1; i < n; ++i) t(i) = testing::uniform(rng, t0, t1);
  std::sort(t.data(), t.data() + n);
  return t;
}

}  // namespace

TEST_CASE("discretize matches the closed form of an undamped oscillator", "[lti]") {
  const double w = 3.0;
  const StateSpace<double> sys = second_order(0.0, w * w, 1.0);
  for (double h : {1e-3, 0.1, 0.7, 2.5}) {
    CAPTURE(h);
    const auto d = lti::discretize(sys, h, Hold::foh);
    const double c = std::cos(w * h), s = std::sin(w * h);
    MatrixXd Phi(2, 2);
    Phi << c, s / w, -w * s, c;
    CHECK((d.Phi - Phi).norm() <= 1e-14);
    CHECK(std::abs(d.Gamma0(0, 0) - (1 - c) / (w * w)) <= 1e-14);
    CHECK(std::abs(d.Gamma0(1, 0) - s / w) <= 1e-14);
    // Gamma1 = (1/h) int_0^h (h - r) [sin(wr)/w; cos(wr)] dr
    const double g10 = (h * (1 - c) / w - (s - w * h * c) / (w * w)) / w / h;
    const double g11 = (h * s / w - (c + w * h * s - 1) / (w * w)) / h;
    CHECK(std::abs(d.Gamma1(0, 0) - g10) <= 1e-13);
    CHECK(std::abs(d.Gamma1(1, 0) - g11) <= 1e-13);
    const auto z = lti::discretize(sys, h, Hold::zoh);
    CHECK((z.Phi - d.Phi).norm() <= 1e-15);
    CHECK(z.Gamma1.norm() == 0.0);
  }
}

TEST_CASE("ZOH is exact for piecewise-constant inputs on a nonuniform grid", "[lti]") {
  testing::Rng rng(testing::seed());
  CAPTURE(testing::seed());
  const double a = -1.3, b = 0.7;
  StateSpace<double> sys(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                         MatrixXd::Constant(1, 1, 2.0), MatrixXd::Constant(1, 1, -1.0));
  const VectorXd t = random_grid(rng, 80, 0.0, 5.0);
  MatrixXd U(1, t.size());
  for (int i = 0; i < t.size(); ++i) U(0, i) = testing::uniform(rng, -1, 1);
  const auto r = lti::forced_response_zoh(sys, t, U, VectorXd::Constant(1, 0.4));
  double x = 0.4;
  for (int i = 0; i < t.size(); ++i) {
    if (i > 0) {
      const double h = t(i) - t(i - 1);
      x = std::exp(a * h) * x + b / a * std::expm1(a * h) * U(0, i - 1);
    }
    CHECK(std::abs(r.x(0, i) - x) <= 1e-12);
    CHECK(std::abs(r.y(0, i) - (2 * x - U(0, i))) <= 1e-12);
  }
  // the same input as a PiecewisePolynomial through forced_response
  const auto u = lti::PiecewisePolynomial<double>::zero_order_hold(t, U);
  const auto rp = lti::forced_response(sys, u, VectorXd::Constant(1, 0.4), 0.0, t);
  CHECK((rp.x - r.x).cwiseAbs().maxCoeff() <= 1e-12);
}

TEST_CASE("FOH is exact for piecewise-linear inputs (second order, under/overdamped)",
          "[lti]") {
  testing::Rng rng(testing::seed() + 1);
  for (auto [a1, a0] : {std::pair{0.6, 16.0}, std::pair{5.0, 4.0}}) {
    CAPTURE(a1, a0);
    const double b0 = 2.0;
    const auto sys = second_order(a1, a0, b0);
    const VectorXd t = random_grid(rng, 60, 0.0, 4.0);
    MatrixXd U(1, t.size());
    for (int i = 0; i < t.size(); ++i) U(0, i) = testing::uniform(rng, -1, 1);
    VectorXd x0(2);
    x0 << 0.3, -0.8;
    const auto r = lti::forced_response_foh(sys, t, U, x0);
    double x = x0(0), v = x0(1);
    for (int i = 0; i < t.size(); ++i) {
      if (i > 0) {
        const double h = t(i) - t(i - 1);
        if (h > 0)
          second_order_linear_step(a1, a0, b0, U(0, i - 1), (U(0, i) - U(0, i - 1)) / h, h, x, v);
      }
      CHECK(std::abs(r.x(0, i) - x) <= 1e-11 * std::max(1.0, std::abs(x)));
      CHECK(std::abs(r.x(1, i) - v) <= 1e-11 * std::max(1.0, std::abs(v)));
      CHECK(std::abs(r.y(0, i) - (x + 0.5 * U(0, i))) <= 1e-11 * std::max(1.0, std::abs(x)));
    }
  }
}

TEST_CASE("sampling a sinusoid: ZOH converges at order 1, FOH at order 2", "[lti]") {
  // x' = -x + sin 3t, x(0) = 0: x = (sin 3t - 3 cos 3t + 3 e^{-t}) / 10.
  StateSpace<double> sys(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Constant(1, 1, 1.0),
                         MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
  const double T = 3.0;
  auto ref = [](double t) { return (std::sin(3 * t) - 3 * std::cos(3 * t) + 3 * std::exp(-t)) / 10; };
  double ez[3], ef[3];  // max error over the grid
  int k = 0;
  for (int N : {60, 120, 240}) {
    const VectorXd t = VectorXd::LinSpaced(N + 1, 0.0, T);
    const MatrixXd U = t.array().unaryExpr([](double s) { return std::sin(3 * s); }).matrix().transpose();
    const auto rz = lti::forced_response_zoh(sys, t, U);
    const auto rf = lti::forced_response_foh(sys, t, U);
    ez[k] = ef[k] = 0;
    for (int i = 0; i <= N; ++i) {
      ez[k] = std::max(ez[k], std::abs(rz.x(0, i) - ref(t(i))));
      ef[k] = std::max(ef[k], std::abs(rf.x(0, i) - ref(t(i))));
    }
    ++k;
  }
  const double pz = std::log2(ez[1] / ez[2]), pf = std::log2(ef[1] / ef[2]);
  std::printf("ZOH errors %.3e %.3e %.3e (order %.3f); FOH %.3e %.3e %.3e (order %.3f)\n", ez[0],
              ez[1], ez[2], pz, ef[0], ef[1], ef[2], pf);
  CHECK(pz == Approx(1.0).margin(0.1));
  CHECK(pf == Approx(2.0).margin(0.1));
  CHECK(std::log2(ez[0] / ez[1]) == Approx(1.0).margin(0.15));
  CHECK(std::log2(ef[0] / ef[1]) == Approx(2.0).margin(0.15));
}

TEST_CASE("discretize and sampled responses reject bad input", "[lti]") {
  const auto sys = second_order(1.0, 4.0, 1.0);
  CHECK_THROWS_WITH(lti::discretize(sys, 0.0), Catch::Contains("h must be > 0"));
  CHECK_THROWS_AS(lti::discretize(sys, -1.0, Hold::foh), InvalidArgument);
  CHECK_THROWS_AS(lti::discretize(sys, NAN), InvalidArgument);
  const VectorXd t = (VectorXd(3) << 0.0, 0.2, 0.1).finished();
  CHECK_THROWS_AS(lti::forced_response_zoh(sys, t, MatrixXd::Zero(1, 3)), InvalidArgument);
  CHECK_THROWS_AS(lti::forced_response_foh(sys, VectorXd::LinSpaced(3, 0, 1), MatrixXd::Zero(1, 2)),
                  DimensionError);
  CHECK_THROWS_AS(lti::forced_response_foh(sys, VectorXd::LinSpaced(3, 0, 1), MatrixXd::Zero(1, 3),
                                           VectorXd::Zero(3)),
                  DimensionError);
}
