// Least squares under two-sided linear inequalities (Goldfarb & Idnani dual
// active set): planted KKT solutions on random families, brute force over
// every active set on small problems, inconsistent constraints reported as
// infeasible, and the operator form (rows on demand) equal to the dense one.
#include <catch2/catch.hpp>

#include "flexinv/opt/lsq_linear_ineq.hpp"
#include "support/random.hpp"

#include <Eigen/QR>

#include <cmath>
#include <limits>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::opt::LinearConstraints;
using flexinv::opt::LinearIneqStatus;
using flexinv::opt::lsq_linear_ineq;

namespace {

MatrixXd random_matrix(flexinv::testing::Rng& rng, long r, long c) {
  MatrixXd m(r, c);
  for (long i = 0; i < r; ++i)
    for (long j = 0; j < c; ++j) m(i, j) = flexinv::testing::uniform(rng, -1, 1);
  return m;
}

}  // namespace

TEST_CASE("planted KKT points: the solver recovers x*, its active rows and multipliers") {
  flexinv::testing::Rng rng(flexinv::testing::seed() + 101);
  const int cases = flexinv::testing::count(30);
  for (int c = 0; c < cases; ++c) {
    const long n = 3 + c % 12, K = 2 * n + c % 7;
    const MatrixXd D = random_matrix(rng, n + 5, n);
    const MatrixXd G = D.transpose() * D;
    const MatrixXd A = random_matrix(rng, K, n);
    VectorXd xs(n);
    for (long i = 0; i < n; ++i) xs(i) = flexinv::testing::uniform(rng, -2, 2);
    const VectorXd ax = A * xs;
    // a few active rows (at most n/2, independent for random A) with λ > 0
    const long na = 1 + c % std::max<long>(1, n / 2);
    VectorXd l(K), h(K), grad = VectorXd::Zero(n);
    for (long k = 0; k < K; ++k) {
      if (k < na) {
        const double lam = flexinv::testing::uniform(rng, 0.1, 2.0);
        if (k % 2 == 0) {  // at its lower bound: ∇ = +λ a
          l(k) = ax(k);
          h(k) = ax(k) + flexinv::testing::uniform(rng, 0.5, 2);
          grad += lam * A.row(k).transpose();
        } else {  // at its upper bound: ∇ = −λ a
          h(k) = ax(k);
          l(k) = -std::numeric_limits<double>::infinity();
          grad -= lam * A.row(k).transpose();
        }
      } else {  // strictly inside
        l(k) = ax(k) - flexinv::testing::uniform(rng, 0.1, 1);
        h(k) = k % 3 == 0 ? std::numeric_limits<double>::infinity() : ax(k) + flexinv::testing::uniform(rng, 0.1, 1);
      }
    }
    // stationarity G x* − g = Σ λ σ a  ⇒  g = G x* − grad
    const VectorXd g = G * xs - grad;
    const auto res = lsq_linear_ineq<double>(G, g, LinearConstraints<double>::dense(A, l, h));
    CAPTURE(c, n, K, na, res.iterations, res.message);
    REQUIRE(res.status == LinearIneqStatus::optimal);
    CHECK((res.x - xs).cwiseAbs().maxCoeff() <= 1e-9 * (1 + xs.cwiseAbs().maxCoeff()));
    CHECK(res.max_violation <= 1e-11);
    CHECK(res.stationarity <= 1e-10 * (1 + g.cwiseAbs().maxCoeff()));
    CHECK(static_cast<long>(res.active.size()) == na);
    for (double lam : res.multipliers) CHECK(lam >= 0);
  }
}

TEST_CASE("brute force over every active set on small problems") {
  // The optimum is the feasible minimizer over some active set (equality-
  // constrained least squares); enumerate all subsets of rows at either bound.
  flexinv::testing::Rng rng(flexinv::testing::seed() + 202);
  for (int c = 0; c < 40; ++c) {
    const long n = 2 + c % 3, K = 4 + c % 3;
    const MatrixXd D = random_matrix(rng, n + 2, n);
    const MatrixXd G = D.transpose() * D;
    const VectorXd g = D.transpose() * (3 * random_matrix(rng, n + 2, 1)).col(0);
    const MatrixXd A = random_matrix(rng, K, n);
    const VectorXd xf = 0.3 * random_matrix(rng, n, 1).col(0), axf = A * xf;  // feasible by construction
    VectorXd l(K), h(K);
    for (long k = 0; k < K; ++k) {
      l(k) = axf(k) - flexinv::testing::uniform(rng, 0, 0.5);
      h(k) = axf(k) + flexinv::testing::uniform(rng, 0.05, 0.5);
    }
    double best = std::numeric_limits<double>::infinity();
    VectorXd xbest;
    long combos = 1;
    for (long k = 0; k < K; ++k) combos *= 3;
    for (long code = 0; code < combos; ++code) {
      std::vector<long> rows;
      std::vector<double> vals;
      long cc = code;
      for (long k = 0; k < K; ++k, cc /= 3) {
        if (cc % 3 == 1) rows.push_back(k), vals.push_back(l(k));
        if (cc % 3 == 2) rows.push_back(k), vals.push_back(h(k));
      }
      const long q = static_cast<long>(rows.size());
      if (q > n) continue;
      MatrixXd kkt = MatrixXd::Zero(n + q, n + q);
      VectorXd rhs(n + q);
      kkt.topLeftCorner(n, n) = G;
      rhs.head(n) = g;
      for (long j = 0; j < q; ++j) {
        kkt.block(0, n + j, n, 1) = A.row(rows[j]).transpose();
        kkt.block(n + j, 0, 1, n) = A.row(rows[j]);
        rhs(n + j) = vals[j];
      }
      Eigen::FullPivHouseholderQR<MatrixXd> qr(kkt);
      if (qr.rank() < n + q) continue;
      const VectorXd sol = qr.solve(rhs);
      const VectorXd x = sol.head(n), ax = A * x;
      if (((ax - l).array() < -1e-12).any() || ((ax - h).array() > 1e-12).any()) continue;
      const double f = 0.5 * x.dot(G * x) - g.dot(x);
      if (f < best) best = f, xbest = x;
    }
    REQUIRE(std::isfinite(best));
    const auto res = lsq_linear_ineq<double>(G, g, LinearConstraints<double>::dense(A, l, h));
    CAPTURE(c, n, K, res.message);
    REQUIRE(res.status == LinearIneqStatus::optimal);
    CHECK(res.objective <= best + 1e-11 * (1 + std::abs(best)));
    CHECK((res.x - xbest).cwiseAbs().maxCoeff() <= 1e-8);
  }
}

TEST_CASE("inconsistent rows are reported as infeasible, bad input throws") {
  MatrixXd G = MatrixXd::Identity(2, 2);
  VectorXd g(2);
  g << 1, 1;
  MatrixXd A(3, 2);
  A << 1, 0,
       1, 0,
       0, 1;
  VectorXd l(3), h(3);
  const double inf = std::numeric_limits<double>::infinity();
  l << 1, -inf, 0;
  h << inf, 0, 0.5;  // x0 >= 1 and x0 <= 0
  const auto res = lsq_linear_ineq<double>(G, g, LinearConstraints<double>::dense(A, l, h));
  CHECK(res.status == LinearIneqStatus::infeasible);
  CHECK(!res.message.empty());
  VectorXd l2 = l;
  l2(2) = 1;  // l > h on row 2
  CHECK_THROWS_AS(lsq_linear_ineq<double>(G, g, LinearConstraints<double>::dense(A, l2, h)), flexinv::InvalidArgument);
  MatrixXd Gs = MatrixXd::Zero(2, 2);
  CHECK_THROWS_AS(lsq_linear_ineq<double>(Gs, g, LinearConstraints<double>::dense(A, l, h)), flexinv::InvalidArgument);
  CHECK_THROWS_AS(lsq_linear_ineq<double>(G, VectorXd::Ones(3), LinearConstraints<double>::dense(A, l, h)),
                  flexinv::DimensionError);
}

TEST_CASE("many more rows than unknowns (a sampled signal kept in a band), operator form") {
  // x are coefficients of a cubic polynomial p(t); rows: p(t_k) in [−1, 1] on
  // 400 samples; the target is a polynomial that leaves the band. Rows are
  // generated on demand (the operator form) and must give the dense answer.
  const long n = 4, K = 400;
  MatrixXd A(K, n);
  for (long k = 0; k < K; ++k) {
    const double t = -1.0 + 2.0 * k / (K - 1);
    for (long j = 0; j < n; ++j) A(k, j) = std::pow(t, static_cast<double>(j));
  }
  VectorXd target(n);
  target << 0.2, 1.5, 0.0, -0.4;  // p(t) = 0.2 + 1.5 t − 0.4 t³: max 1.49 > 1
  const MatrixXd G = A.transpose() * A;
  const VectorXd g = G * target;
  const VectorXd l = VectorXd::Constant(K, -1), h = VectorXd::Constant(K, 1);
  const auto dense = lsq_linear_ineq<double>(G, g, LinearConstraints<double>::dense(A, l, h));
  LinearConstraints<double> op;
  op.rows = K;
  op.values = [&](const VectorXd& x, VectorXd& v) { v = A * x; };
  op.row = [&](Eigen::Index k, VectorXd& a) { a = A.row(k).transpose(); };
  op.lower = l;
  op.upper = h;
  const auto res = lsq_linear_ineq<double>(G, g, op);
  REQUIRE(res.status == LinearIneqStatus::optimal);
  CHECK((res.x - dense.x).cwiseAbs().maxCoeff() <= 1e-14);
  const VectorXd p = A * res.x;
  CHECK(p.cwiseAbs().maxCoeff() <= 1 + 1e-12);
  CHECK(p.cwiseAbs().maxCoeff() >= 1 - 1e-12);  // the band is active
  CHECK(res.stationarity <= 1e-9 * g.cwiseAbs().maxCoeff());
  // optimality against a feasible perturbation: no feasible direction decreases f
  auto f = [&](const VectorXd& x) { return 0.5 * x.dot(G * x) - g.dot(x); };
  flexinv::testing::Rng rng(flexinv::testing::seed() + 303);
  for (int t = 0; t < 200; ++t) {
    VectorXd dx(n);
    for (long j = 0; j < n; ++j) dx(j) = flexinv::testing::uniform(rng, -1e-3, 1e-3);
    const VectorXd y = res.x + dx;
    if ((A * y).cwiseAbs().maxCoeff() <= 1) CHECK(f(y) >= f(res.x) - 1e-12);
  }
}
