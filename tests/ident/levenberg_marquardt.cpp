// Levenberg–Marquardt on planted problems: the minimizer is known.
#include "flexinv/error.hpp"
#include "flexinv/ident/levenberg_marquardt.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace flexinv;

TEST_CASE("levenberg_marquardt: Rosenbrock as least squares reaches (1, 1)") {
  ident::Residual f = [](const VectorXd& x, VectorXd& r) {
    r.resize(2);
    r << 10 * (x(1) - x(0) * x(0)), 1 - x(0);
    return true;
  };
  VectorXd x0(2);
  x0 << -1.2, 1;
  const auto res = ident::levenberg_marquardt(f, x0);
  CAPTURE(res.message, res.iterations);
  REQUIRE(res.ok());
  CHECK(std::abs(res.x(0) - 1) < 1e-8);
  CHECK(std::abs(res.x(1) - 1) < 1e-8);
}

TEST_CASE("levenberg_marquardt: planted exponential fit, Jacobian against the analytic one") {
  // y_k = a e^{-b t_k} + c, planted (a, b, c) = (2, 0.7, -0.3), no noise.
  VectorXd t = VectorXd::LinSpaced(40, 0, 5), y(40);
  for (int k = 0; k < 40; ++k) y(k) = 2 * std::exp(-0.7 * t(k)) - 0.3;
  ident::Residual f = [&](const VectorXd& x, VectorXd& r) {
    r = (x(0) * (-x(1) * t.array()).exp() + x(2)).matrix() - y;
    return true;
  };
  VectorXd x0(3);
  x0 << 1, 0.2, 0;
  const auto res = ident::levenberg_marquardt(f, x0);
  REQUIRE(res.ok());
  CHECK(std::abs(res.x(0) - 2) < 1e-8);
  CHECK(std::abs(res.x(1) - 0.7) < 1e-8);
  CHECK(std::abs(res.x(2) + 0.3) < 1e-8);
  MatrixXd J(40, 3);
  for (int k = 0; k < 40; ++k) {
    const double e = std::exp(-res.x(1) * t(k));
    J.row(k) << e, -res.x(0) * t(k) * e, 1;
  }
  CHECK((res.jacobian - J).norm() < 1e-6 * J.norm());
}

TEST_CASE("levenberg_marquardt: undefined start and bad settings") {
  ident::Residual f = [](const VectorXd&, VectorXd& r) {
    r = VectorXd::Constant(1, NAN);
    return true;
  };
  const auto res = ident::levenberg_marquardt(f, VectorXd::Zero(1));
  CHECK(res.status == ident::LmStatus::not_finite);
  CHECK(!res.ok());
  ident::LmSettings s;
  s.gradient_tol = -1;
  REQUIRE_THROWS_AS(ident::levenberg_marquardt(f, VectorXd::Zero(1), s), InvalidArgument);
}
