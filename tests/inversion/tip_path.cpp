// The rest-to-rest tip path. Independent path: the 7th-order polynomial
// 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷ written out by hand (test::Poly7) for order 3; for
// every order the rest conditions at both ends and central differences.
#include <catch2/catch.hpp>

#include "flexinv/inversion/tip_path.hpp"
#include "inversion/manipulator_models.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::inversion;

TEST_CASE("order 3 is the 7th-order rest-to-rest polynomial, per output") {
  testing::Rng rng(testing::seed(51));
  for (int k = 0; k < 10; ++k) {
    const int n = 1 + k % 4;
    VectorXd y0(n), y1(n);
    for (int i = 0; i < n; ++i) {
      y0[i] = testing::uniform(rng, -1.5, 1.5);
      y1[i] = i == 1 ? y0[i] : testing::uniform(rng, -1.5, 1.5);  // one output that does not move
    }
    const double T = testing::uniform(rng, 0.3, 4.0);
    CAPTURE(k, y0, y1, T);
    const TipPath path = rest_to_rest_tip_path(y0, y1, T);
    const TipPath oracle = test::poly7_path(y0, y1, T);
    for (int j = -5; j <= 105; ++j) {
      const double t = T * j / 100.0;
      const TipSample a = path(t), b = oracle(t);
      CAPTURE(t);
      CHECK((a.y - b.y).lpNorm<Eigen::Infinity>() <= 1e-13 * (1 + b.y.lpNorm<Eigen::Infinity>()));
      CHECK((a.y_dot - b.y_dot).lpNorm<Eigen::Infinity>() <= 1e-12 * (1 + b.y_dot.lpNorm<Eigen::Infinity>()));
      CHECK((a.y_ddot - b.y_ddot).lpNorm<Eigen::Infinity>() <= 1e-11 * (1 + b.y_ddot.lpNorm<Eigen::Infinity>()));
    }
  }
}

TEST_CASE("every order: at rest at y0 before 0 and at y1 after T, derivatives are the derivatives") {
  const VectorXd y0 = (VectorXd(2) << 0.2, -0.4).finished(), y1 = (VectorXd(2) << -0.7, 0.9).finished();
  const double T = 1.7;
  for (int order = 1; order <= 5; ++order) {
    CAPTURE(order);
    const TipPath path = rest_to_rest_tip_path(y0, y1, T, order);
    for (double t : {-2.0, -1e-9, 0.0}) {
      CHECK((path(t).y - y0).lpNorm<Eigen::Infinity>() <= 1e-15);
      CHECK(path(t).y_dot.lpNorm<Eigen::Infinity>() <= 1e-12);
    }
    for (double t : {T, T + 1e-9, T + 3.0}) {
      CHECK((path(t).y - y1).lpNorm<Eigen::Infinity>() <= 1e-14);
      CHECK(path(t).y_dot.lpNorm<Eigen::Infinity>() <= 1e-12);
    }
    const double h = 1e-5;
    for (double t : {0.1, 0.5 * T, 0.93 * T}) {
      const VectorXd fd1 = (path(t + h).y - path(t - h).y) / (2 * h);
      const VectorXd fd2 = (path(t + h).y_dot - path(t - h).y_dot) / (2 * h);
      CHECK((fd1 - path(t).y_dot).lpNorm<Eigen::Infinity>() <= 1e-7);
      CHECK((fd2 - path(t).y_ddot).lpNorm<Eigen::Infinity>() <= 1e-6);
    }
    // monotone between the rests (the transition polynomials are)
    for (int i = 0; i < 2; ++i) {
      double prev = y0[i];
      for (int j = 1; j <= 200; ++j) {
        const double v = path(T * j / 200).y[i];
        CHECK((v - prev) * (y1[i] - y0[i]) >= -1e-15);
        prev = v;
      }
    }
  }
}

TEST_CASE("rest_to_rest_tip_path names a bad argument") {
  const VectorXd a = VectorXd::Zero(2), b = VectorXd::Ones(3);
  CHECK_THROWS_AS(rest_to_rest_tip_path(a, b, 1.0), DimensionError);
  CHECK_THROWS_WITH(rest_to_rest_tip_path(a, a, -1.0), Catch::Contains("T") && Catch::Contains("-1"));
  CHECK_THROWS_WITH(rest_to_rest_tip_path(VectorXd(), VectorXd(), 1.0), Catch::Contains("empty"));
  CHECK_THROWS_WITH(rest_to_rest_tip_path(a, a, 1.0, 99), Catch::Contains("transition order"));
}
