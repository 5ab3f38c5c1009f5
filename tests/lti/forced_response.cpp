// Exact forced response (lti/forced_response.hpp) checked against closed-form
// solutions of first- and second-order ODEs (undetermined coefficients plus a
// homogeneous part fitted to the initial state: no matrix exponential), and
// against itself only for grid independence and piece-by-piece stitching.
#include <catch2/catch.hpp>

#include "flexinv/lti/forced_response.hpp"
#include "support/random.hpp"

#include <cmath>
#include <complex>

using namespace flexinv;
using lti::ExpPolySignal;
using lti::ExpPolyTerm;
using lti::PiecewisePolynomial;
using lti::StateSpace;
using cd = std::complex<double>;

namespace {

VectorXd random_grid(testing::Rng& rng, int n, double t0, double t1) {
  VectorXd t(n);
  for (int i = 0; i < n; ++i) t(i) = testing::uniform(rng, t0, t1);
  std::sort(t.data(), t.data() + n);
  return t;
}

double factorial(int k) { return k <= 1 ? 1.0 : k * factorial(k - 1); }

// x' = a x + b t^k, x(0) = x0: x = e^{at} x0 + b k!/a^{k+1} (e^{at} - sum_{j<=k} (at)^j/j!).
double first_order_monomial(double a, double b, double x0, int k, double t) {
  double s = 0;
  for (int j = 0; j <= k; ++j) s += std::pow(a * t, j) / factorial(j);
  return std::exp(a * t) * x0 + b * factorial(k) / std::pow(a, k + 1) * (std::exp(a * t) - s);
}

// Second order x'' + a1 x' + a0 x = b0 p(t) (p polynomial, ascending coeffs),
// x(0) = x0, x'(0) = v0: particular polynomial q by undetermined coefficients,
// homogeneous c1 e^{r1 t} + c2 e^{r2 t} (distinct roots).
struct SecondOrder {
  double a1, a0, b0, x0, v0;
  VectorXd p;
  VectorXd q;
  cd r1, r2, c1, c2;
  SecondOrder(double a1_, double a0_, double b0_, double x0_, double v0_, VectorXd p_)
      : a1(a1_), a0(a0_), b0(b0_), x0(x0_), v0(v0_), p(std::move(p_)) {
    const int d = static_cast<int>(p.size()) - 1;
    q = VectorXd::Zero(d + 3);
    for (int j = d; j >= 0; --j)
      q(j) = (b0 * p(j) - a1 * (j + 1) * q(j + 1) - (j + 2) * (j + 1) * q(j + 2)) / a0;
    const cd disc = std::sqrt(cd(a1 * a1 - 4 * a0));
    r1 = (-a1 + disc) / 2.0;
    r2 = (-a1 - disc) / 2.0;
    const double e0 = x0 - q(0), e1 = v0 - q(1);
    c2 = (e1 - r1 * e0) / (r2 - r1);
    c1 = e0 - c2;
  }
  double x(double t) const {
    double s = 0;
    for (int j = static_cast<int>(q.size()) - 1; j >= 0; --j) s = s * t + q(j);
    return s + std::real(c1 * std::exp(r1 * t) + c2 * std::exp(r2 * t));
  }
  double v(double t) const {
    double s = 0;
    for (int j = static_cast<int>(q.size()) - 1; j >= 1; --j) s = s * t + j * q(j);
    return s + std::real(c1 * r1 * std::exp(r1 * t) + c2 * r2 * std::exp(r2 * t));
  }
  StateSpace<double> system(double d) const {
    MatrixXd A(2, 2), B(2, 1), C(1, 2), D(1, 1);
    A << 0, 1, -a0, -a1;
    B << 0, b0;
    C << 1, 0;
    D << d;
    return {A, B, C, D};
  }
};

}  // namespace

TEST_CASE("first-order responses to steps, ramps and t^2 match the closed form", "[lti]") {
  testing::Rng rng(testing::seed());
  CAPTURE(testing::seed());
  for (double a : {-2.0, -0.3, 0.7}) {
    for (int k = 0; k <= 3; ++k) {
      const double b = 1.7, x0 = -0.4;
      StateSpace<double> sys(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                             MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
      VectorXd c = VectorXd::Zero(k + 1);
      c(k) = 1.0;
      const auto u = PiecewisePolynomial<double>::polynomial(c, 0.0);
      const VectorXd t = random_grid(rng, 60, 0.0, 3.0);
      const auto r = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0, t);
      for (int i = 0; i < t.size(); ++i) {
        CAPTURE(a, k, t(i));
        const double ref = first_order_monomial(a, b, x0, k, t(i));
        CHECK(std::abs(r.x(0, i) - ref) <= 1e-10 * std::max(1.0, std::abs(ref)));
        CHECK(r.y(0, i) == r.x(0, i));
      }
    }
  }
}

TEST_CASE("second-order responses, under- and overdamped, from non-zero x0", "[lti]") {
  testing::Rng rng(testing::seed() + 1);
  struct Case {
    double a1, a0;
  };
  // zeta = 0.1, omega = 5 (underdamped); roots -1, -4 (overdamped); unstable
  // oscillatory pair 0.2 +- 3i.
  for (Case cs : {Case{1.0, 25.0}, Case{5.0, 4.0}, Case{-0.4, 9.04}}) {
    for (int deg = 0; deg <= 2; ++deg) {
      VectorXd p(deg + 1);
      for (int j = 0; j <= deg; ++j) p(j) = testing::uniform(rng, -2, 2);
      const SecondOrder ode(cs.a1, cs.a0, 3.0, 0.8, -1.5, p);
      const double dfeed = 0.3;
      const auto sys = ode.system(dfeed);
      const auto u = PiecewisePolynomial<double>::polynomial(p, 0.0);
      const VectorXd t = random_grid(rng, 50, 0.0, 4.0);
      VectorXd x0(2);
      x0 << ode.x0, ode.v0;
      const auto r = lti::forced_response(sys, u, x0, 0.0, t);
      for (int i = 0; i < t.size(); ++i) {
        CAPTURE(cs.a1, cs.a0, deg, t(i));
        const double xr = ode.x(t(i)), vr = ode.v(t(i));
        CHECK(std::abs(r.x(0, i) - xr) <= 1e-10 * std::max(1.0, std::abs(xr)));
        CHECK(std::abs(r.x(1, i) - vr) <= 1e-10 * std::max(1.0, std::abs(vr)));
        const double ur = u.value(t(i), 0);
        CHECK(std::abs(r.y(0, i) - (xr + dfeed * ur)) <= 1e-10 * std::max(1.0, std::abs(xr)));
      }
    }
  }
}

TEST_CASE("piecewise input: switching, late start, grid independence, stitching", "[lti]") {
  // First order a = -1.5: input 0 before 0.5, ramp 2 (t - 0.5) on [0.5, 1.3),
  // constant 0.4 after. Closed form by superposition of shifted monomials.
  const double a = -1.5, b = 1.0, x0 = 0.25;
  StateSpace<double> sys(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                         MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
  const auto u = PiecewisePolynomial<double>::from_pieces(
      {0.5, 1.3}, {(VectorXd(2) << 0.0, 2.0).finished(), VectorXd::Constant(1, 0.4)});
  // zero-state response to c (t - s)^k for t >= s: b * c * first_order_monomial(a, 1, 0, k, t - s).
  auto ref = [&](double t) {
    double x = std::exp(a * t) * x0;
    if (t > 0.5) x += b * 2.0 * first_order_monomial(a, 1, 0, 1, t - 0.5);
    if (t > 1.3) {
      // remove the ramp from 1.3 on: ramp = 2(t-1.3) + 1.6, replace by 0.4.
      x -= b * 2.0 * first_order_monomial(a, 1, 0, 1, t - 1.3);
      x += b * (0.4 - 1.6) * first_order_monomial(a, 1, 0, 0, t - 1.3);
    }
    return x;
  };
  VectorXd t = VectorXd::LinSpaced(41, 0.0, 4.0);  // hits both breakpoints? 0.5 yes, 1.3 yes
  const auto r = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0, t);
  for (int i = 0; i < t.size(); ++i) {
    CAPTURE(t(i));
    CHECK(std::abs(r.x(0, i) - ref(t(i))) <= 1e-12);
  }
  // Grid independence: one far point vs a dense non-uniform grid.
  testing::Rng rng(testing::seed() + 2);
  VectorXd dense = random_grid(rng, 2000, 0.0, 3.9);
  dense.conservativeResize(2001);
  dense(2000) = 3.9;
  const auto rd = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0, dense);
  const auto r1 = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0,
                                       VectorXd::Constant(1, 3.9));
  CHECK(std::abs(rd.x(0, 2000) - r1.x(0, 0)) <= 1e-12);
  CHECK(std::abs(r1.x(0, 0) - ref(3.9)) <= 1e-12);
  // Stitching: stop at the breakpoint 1.3, restart from that state.
  const auto ra = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0,
                                       VectorXd::Constant(1, 1.3));
  const auto rb = lti::forced_response(sys, u, ra.x.col(0), 1.3, VectorXd::Constant(1, 3.9));
  CHECK(std::abs(rb.x(0, 0) - r1.x(0, 0)) <= 1e-13);
  // Start mid-piece (t0 = 0.9 inside the ramp) from the exact state there.
  const auto rm = lti::forced_response(sys, u, VectorXd::Constant(1, ref(0.9)), 0.9,
                                       VectorXd::Constant(1, 3.9));
  CHECK(std::abs(rm.x(0, 0) - ref(3.9)) <= 1e-12);
}

TEST_CASE("multi-input response of a diagonal system matches per-channel closed forms",
          "[lti]") {
  // x_i' = a_i x_i + u_i, two independent channels: t^2 on channel 0, 1 + t on 1.
  MatrixXd A = VectorXd((VectorXd(2) << -1.0, -3.0).finished()).asDiagonal();
  MatrixXd B = MatrixXd::Identity(2, 2);
  StateSpace<double> sys(A, B, MatrixXd::Identity(2, 2), MatrixXd::Zero(2, 2));
  MatrixXd P(3, 2);
  P << 0, 1, 0, 1, 1, 0;
  const lti::PiecewisePolynomial<double> u({0.0}, {P});
  VectorXd x0(2);
  x0 << 0.5, -0.5;
  const VectorXd t = VectorXd::LinSpaced(17, 0.0, 2.0);
  const auto r = lti::forced_response(sys, u, x0, 0.0, t);
  for (int i = 0; i < t.size(); ++i) {
    const double x0r = first_order_monomial(-1.0, 1.0, 0.5, 2, t(i));
    const double x1r = first_order_monomial(-3.0, 1.0, -0.5, 0, t(i)) +
                       first_order_monomial(-3.0, 1.0, 0.0, 1, t(i));
    CHECK(std::abs(r.y(0, i) - x0r) <= 1e-12);
    CHECK(std::abs(r.y(1, i) - x1r) <= 1e-12);
  }
}

TEST_CASE("polynomial x exponential inputs: damped sinusoid, resonance, t e^{mu t}", "[lti]") {
  const double a = -0.8, x0 = 0.3;
  StateSpace<double> sys(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, 1.0),
                         MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
  const VectorXd t = VectorXd::LinSpaced(31, 0.0, 3.0);
  const cd mu(-0.2, 4.0);
  SECTION("e^{-0.2 t} cos 4t as a conjugate pair") {
    ExpPolySignal<double> u({0.0}, {{ExpPolyTerm<double>{0.5, mu, 0},
                                      ExpPolyTerm<double>{0.5, std::conj(mu), 0}}});
    const auto r = lti::forced_response(sys, u, VectorXd::Constant(1, x0), 0.0, t);
    for (int i = 0; i < t.size(); ++i) {
      // x = e^{at} x0 + Re[(e^{mu t} - e^{a t}) / (mu - a)]
      const double ref =
          std::exp(a * t(i)) * x0 + std::real((std::exp(mu * t(i)) - std::exp(a * t(i))) / (mu - a));
      CHECK(std::abs(r.x(0, i) - ref) <= 1e-12);
      CHECK(std::abs(u.value(t(i)) - std::exp(-0.2 * t(i)) * std::cos(4 * t(i))) <= 1e-14);
    }
  }
  SECTION("resonant input e^{a t} gives t e^{a t}") {
    ExpPolySignal<double> u({0.0}, {{ExpPolyTerm<double>{1.0, a, 0}}});
    const auto r = lti::forced_response(sys, u, VectorXd::Zero(1), 0.0, t);
    for (int i = 0; i < t.size(); ++i) CHECK(std::abs(r.x(0, i) - t(i) * std::exp(a * t(i))) <= 1e-13);
  }
  SECTION("t e^{mu t}, single term taken by its real part") {
    ExpPolySignal<double> u({0.0}, {{ExpPolyTerm<double>{1.0, mu, 1}}});
    const auto r = lti::forced_response(sys, u, VectorXd::Zero(1), 0.0, t);
    const cd k = mu - a;
    for (int i = 0; i < t.size(); ++i) {
      const double ti = t(i);
      const double ref = std::real(std::exp(a * ti) *
                                   ((ti / k - 1.0 / (k * k)) * std::exp(k * ti) + 1.0 / (k * k)));
      CHECK(std::abs(r.x(0, i) - ref) <= 1e-12);
    }
  }
  SECTION("a polynomial written as an ExpPolySignal gives the polynomial response") {
    const SecondOrder ode(1.0, 25.0, 3.0, 0.0, 0.0, (VectorXd(3) << 1.0, -0.5, 0.25).finished());
    const auto p = PiecewisePolynomial<double>::polynomial(ode.p, 0.0);
    const auto e = ExpPolySignal<double>::from_polynomial(p);
    const auto r = lti::forced_response(ode.system(0.0), e, VectorXd::Zero(2), 0.0, t);
    for (int i = 0; i < t.size(); ++i) CHECK(std::abs(r.x(0, i) - ode.x(t(i))) <= 1e-12);
  }
}

TEST_CASE("signal types: values, derivatives, shifts", "[lti]") {
  const auto u = PiecewisePolynomial<double>::from_pieces(
      {1.0, 2.0}, {(VectorXd(3) << 1.0, 2.0, 3.0).finished(), VectorXd::Constant(1, -1.0)});
  CHECK(u.value(0.5, 0) == 0.0);
  CHECK(u.value(1.5, 0) == Approx(1.0 + 2 * 0.5 + 3 * 0.25).epsilon(1e-15));
  CHECK(u.value(2.0, 0) == -1.0);
  CHECK(u.value(50.0, 0) == -1.0);  // the last piece continues
  const auto du = u.derivative();
  // finite difference of the first piece
  const double h = 1e-6;
  CHECK(du.value(1.4, 0) == Approx((u.value(1.4 + h, 0) - u.value(1.4 - h, 0)) / (2 * h)).epsilon(1e-8));
  CHECK(u.derivative_value(1.4, 2)(0) == Approx(6.0));
  const auto s = u.shifted(0.25);
  CHECK(s.value(1.75, 0) == u.value(1.5, 0));
  const cd mu(-1.0, 2.0);
  ExpPolySignal<double> e({0.0}, {{ExpPolyTerm<double>{cd(0.3, -0.2), mu, 2}}});
  const double t = 0.7;
  CHECK(e.derivative_value(t, 1) ==
        Approx((e.value(t + h) - e.value(t - h)) / (2 * h)).epsilon(1e-7));
  CHECK(e.derivative_value(t, 2) ==
        Approx((e.derivative_value(t + h, 1) - e.derivative_value(t - h, 1)) / (2 * h)).epsilon(1e-7));
}

TEST_CASE("bad input throws with a message naming the argument", "[lti]") {
  StateSpace<double> sys(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Constant(1, 1, 1.0),
                         MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
  const auto u = PiecewisePolynomial<double>::constant(1.0);
  CHECK_THROWS_AS(lti::forced_response(sys, u, VectorXd::Zero(1), 0.0,
                                       (VectorXd(2) << 1.0, 0.5).finished()),
                  InvalidArgument);
  CHECK_THROWS_AS(lti::forced_response(sys, u, VectorXd::Zero(1), 1.0, VectorXd::Constant(1, 0.5)),
                  InvalidArgument);
  CHECK_THROWS_AS(lti::forced_response(sys, u, VectorXd::Zero(2), 0.0, VectorXd::Constant(1, 1.0)),
                  DimensionError);
  const lti::PiecewisePolynomial<double> u2({0.0}, {MatrixXd::Ones(1, 2)});
  CHECK_THROWS_AS(lti::forced_response(sys, u2, VectorXd::Zero(1), 0.0, VectorXd::Constant(1, 1.0)),
                  DimensionError);
  CHECK_THROWS_AS(PiecewisePolynomial<double>::from_pieces({1.0, 1.0}, {VectorXd::Ones(1), VectorXd::Ones(1)}),
                  InvalidArgument);
  CHECK_THROWS_AS(PiecewisePolynomial<double>::from_pieces({0.0}, {VectorXd::Constant(1, NAN)}),
                  InvalidArgument);
  CHECK_THROWS_WITH(PiecewisePolynomial<double>::from_pieces({0.0, 1.0}, {VectorXd::Ones(1)}),
                    Catch::Contains("one coefficient matrix per breakpoint"));
}

TEST_CASE("shift invariance and the exponential cache (B-spline use)", "[lti]") {
  // Quadratic B-spline bump on knots 0,1,2,3 through an underdamped system.
  const SecondOrder ode(0.8, 16.0, 2.0, 0.0, 0.0, VectorXd::Ones(1));
  const auto sys = ode.system(0.1);
  const auto u = PiecewisePolynomial<double>::from_pieces(
      {0.0, 1.0, 2.0, 3.0},
      {(VectorXd(3) << 0, 0, 0.5).finished(), (VectorXd(3) << 0.5, 1, -1).finished(),
       (VectorXd(3) << 0.5, -1, 0.5).finished(), VectorXd::Zero(1)});
  // the bump is C^1: values and slopes agree at the knots
  for (double k : {1.0, 2.0, 3.0}) {
    CHECK(std::abs(u.value(k, 0) - u.value(k - 1e-12, 0)) <= 1e-11);
    CHECK(std::abs(u.derivative_value(k, 1)(0) - u.derivative_value(k - 1e-12, 1)(0)) <= 1e-11);
  }
  lti::ForcedResponder<double> fr(sys);
  const VectorXd t = VectorXd::LinSpaced(161, 0.0, 8.0);  // step 0.05
  const auto r0 = fr(u, VectorXd(), 0.0, t);
  const std::size_t cached = fr.cache_size();
  const auto r1 = fr(u.shifted(1.0), VectorXd(), 0.0, t);  // shift = 20 grid steps
  CHECK(fr.cache_size() <= cached + 8);                    // the same step lengths reappear
  for (int i = 20; i < t.size(); ++i) CHECK(std::abs(r1.y(0, i) - r0.y(0, i - 20)) <= 1e-12);
  for (int i = 0; i < 20; ++i) CHECK(r1.y(0, i) == 0.0);
  // zero-state response to a signal that starts later = 0 until it starts
  CHECK(r1.x.leftCols(20).norm() == 0.0);
  // superposition with the closed form for a polynomial on [0, 1) at t = 0.5
  CHECK(std::abs(r0.x(0, 10) - SecondOrder(0.8, 16.0, 2.0, 0.0, 0.0,
                                           (VectorXd(3) << 0, 0, 0.5).finished())
                                    .x(0.5)) <= 1e-12);
}

TEST_CASE("polynomial terms (rate 0) of an ExpPolySignal give the PiecewisePolynomial response") {
  // Regression: std::pow(complex(0), 0.0) is NaN in libstdc++, which made y NaN
  // for biproper systems fed zero-rate terms. Checked against the independent
  // piecewise-polynomial path on the same input 1 + 2t.
  const lti::StateSpace<double> sys((MatrixXd(2, 2) << 0, 1, -4, -0.4).finished(),
                                    (MatrixXd(2, 1) << 0, 1).finished(),
                                    (MatrixXd(1, 2) << 1, 0.5).finished(),
                                    (MatrixXd(1, 1) << 0.3).finished());
  using Term = lti::ExpPolySignal<double>::Term;
  const lti::ExpPolySignal<double> u_exp(std::vector<double>{0.0},
                                         {{Term{{2.0, 0.0}, {0.0, 0.0}, 1}, Term{{1.0, 0.0}, {0.0, 0.0}, 0}}});
  const auto u_poly = lti::PiecewisePolynomial<double>::polynomial((VectorXd(2) << 1, 2).finished());
  const VectorXd times = VectorXd::LinSpaced(21, 0.0, 4.0);
  const auto a = lti::forced_response(sys, u_exp, VectorXd(), 0.0, times);
  const auto b = lti::forced_response(sys, u_poly, VectorXd(), 0.0, times);
  REQUIRE(a.y.allFinite());
  REQUIRE((a.y - b.y).cwiseAbs().maxCoeff() <= 1e-10 * b.y.cwiseAbs().maxCoeff());
}
