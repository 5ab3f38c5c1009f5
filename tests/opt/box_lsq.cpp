// Box-constrained least squares: planted KKT solutions, brute force on tiny
// problems, exactness without bounds, warm starts, errors.
#include <catch2/catch.hpp>

#include "flexinv/opt/box_lsq.hpp"
#include "support/random.hpp"

#include <Eigen/QR>

#include <cmath>
#include <limits>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::opt::BoundState;
using flexinv::opt::BoxLsqStatus;
using flexinv::opt::solve_box_lsq;
using flexinv::testing::Rng;
using flexinv::testing::uniform;

namespace {
const double inf = std::numeric_limits<double>::infinity();

MatrixXd random_matrix(Rng& rng, int m, int n) {
  MatrixXd D(m, n);
  for (int i = 0; i < D.size(); ++i) D(i) = uniform(rng, -1, 1);
  return D;
}

bool inside(const VectorXd& x, const VectorXd& lo, const VectorXd& hi) {
  return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
}

// Planted problem: f* with a chosen active set and strictly signed multipliers;
// b = D (f* + (DᵀD)⁻¹ w*) so that Dᵀ(b − D f*) = w* (computed by QR, not by the solver).
struct Planted {
  MatrixXd D;
  VectorXd b, lo, hi, f;
  std::vector<BoundState> state;
};

Planted planted(Rng& rng, int m, int n) {
  Planted p;
  p.D = random_matrix(rng, m, n);
  p.lo.resize(n);
  p.hi.resize(n);
  p.f.resize(n);
  VectorXd w = VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    const double u = uniform(rng, 0, 1);
    p.lo(j) = uniform(rng, -2, -0.5);
    p.hi(j) = uniform(rng, 0.5, 2);
    if (u < 0.3) {
      p.state.push_back(BoundState::lower);
      p.f(j) = p.lo(j);
      w(j) = -uniform(rng, 0.1, 1.0);
    } else if (u < 0.6) {
      p.state.push_back(BoundState::upper);
      p.f(j) = p.hi(j);
      w(j) = uniform(rng, 0.1, 1.0);
    } else {
      p.state.push_back(BoundState::free);
      p.f(j) = uniform(rng, p.lo(j) + 0.1, p.hi(j) - 0.1);
      if (uniform(rng, 0, 1) < 0.3) {  // some unbounded unknowns
        p.lo(j) = -inf;
        if (uniform(rng, 0, 1) < 0.5) p.hi(j) = inf;
      }
    }
  }
  const MatrixXd G = p.D.transpose() * p.D;
  const VectorXd shift = G.colPivHouseholderQr().solve(w);
  p.b = p.D * (p.f + shift);
  return p;
}
}  // namespace

TEST_CASE("unconstrained problem is solved exactly (eq. (6))") {
  Rng rng(flexinv::testing::seed());
  for (int rep = 0; rep < 10; ++rep) {
    const MatrixXd D = random_matrix(rng, 40, 9);
    VectorXd b(40);
    for (int i = 0; i < 40; ++i) b(i) = uniform(rng, -3, 3);
    const VectorXd lo = VectorXd::Constant(9, -inf), hi = VectorXd::Constant(9, inf);
    const auto res = solve_box_lsq<double>(D, b, lo, hi);
    const VectorXd ref = D.householderQr().solve(b);
    CHECK(res.status == BoxLsqStatus::optimal);
    CHECK((res.x - ref).norm() <= 1e-12 * (1 + ref.norm()));
    CHECK(res.objective == Approx((D * ref - b).squaredNorm()).epsilon(1e-12));
    CHECK(res.iterations == 0);
  }
}

TEST_CASE("planted KKT solutions are recovered with their active sets") {
  const auto seed = flexinv::testing::seed();
  Rng rng(seed);
  const int count = flexinv::testing::count(60);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 3 + rep % 30, m = n + 5 + rep % 11;
    const Planted p = planted(rng, m, n);
    CAPTURE(seed, rep, m, n);
    const auto res = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi);
    REQUIRE(inside(res.x, p.lo, p.hi));
    CHECK(res.status == BoxLsqStatus::optimal);
    CHECK((res.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    for (int j = 0; j < n; ++j) CHECK(res.state[static_cast<size_t>(j)] == p.state[static_cast<size_t>(j)]);
    // KKT residual recomputed here from D directly
    const VectorXd w = p.D.transpose() * (p.b - p.D * res.x);
    double viol = 0;
    for (int j = 0; j < n; ++j) {
      if (res.x(j) > p.lo(j) && res.x(j) < p.hi(j)) viol = std::max(viol, std::abs(w(j)));
      else if (res.x(j) == p.lo(j)) viol = std::max(viol, w(j));
      else viol = std::max(viol, -w(j));
    }
    CHECK(viol <= 1e-9 * (1 + w.cwiseAbs().maxCoeff()));
    CHECK(res.kkt_residual <= 1e-9);

    // warm start from the answer: no active-set change needed
    flexinv::opt::BoxLsqWarmStart<double> warm;
    warm.x = p.f;
    warm.state = p.state;
    const auto again = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi, {}, warm);
    CHECK(again.iterations == 0);
    CHECK((again.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    // warm start from a wrong point (all at lower bounds where finite)
    warm.x = p.lo.cwiseMax(VectorXd::Constant(n, -1.0));
    warm.state.clear();
    const auto wrong = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi, {}, warm);
    REQUIRE(inside(wrong.x, p.lo, p.hi));
    CHECK((wrong.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
  }
}

TEST_CASE("tiny problems agree with brute force over all active sets") {
  const auto seed = flexinv::testing::seed() + 7;
  Rng rng(seed);
  const int count = flexinv::testing::count(200);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 1 + rep % 4, m = n + rep % 3;
    const MatrixXd D = random_matrix(rng, m, n);
    VectorXd b(m), lo(n), hi(n);
    for (int i = 0; i < m; ++i) b(i) = uniform(rng, -3, 3);
    for (int j = 0; j < n; ++j) {
      lo(j) = uniform(rng, -1, 0.3);
      hi(j) = lo(j) + uniform(rng, 0.0, 1.5);
    }
    // brute force: every assignment lower / upper / free, keep the best feasible
    double best = inf;
    VectorXd best_x;
    int combos = 1;
    for (int j = 0; j < n; ++j) combos *= 3;
    for (int c = 0; c < combos; ++c) {
      VectorXd x(n);
      std::vector<int> fr;
      int code = c;
      for (int j = 0; j < n; ++j, code /= 3) {
        if (code % 3 == 0) x(j) = lo(j);
        else if (code % 3 == 1) x(j) = hi(j);
        else fr.push_back(j);
      }
      if (!fr.empty()) {
        MatrixXd Df(m, static_cast<long>(fr.size()));
        VectorXd rhs = b;
        for (int j = 0; j < n; ++j) {
          bool is_free = std::find(fr.begin(), fr.end(), j) != fr.end();
          if (!is_free) rhs -= D.col(j) * x(j);
        }
        for (size_t k = 0; k < fr.size(); ++k) Df.col(static_cast<long>(k)) = D.col(fr[k]);
        const VectorXd z = Df.colPivHouseholderQr().solve(rhs);
        for (size_t k = 0; k < fr.size(); ++k) x(fr[k]) = z(static_cast<long>(k));
      }
      if (!((x.array() >= lo.array() - 1e-14).all() && (x.array() <= hi.array() + 1e-14).all())) continue;
      const double obj = (D * x - b).squaredNorm();
      if (obj < best) { best = obj; best_x = x; }
    }
    CAPTURE(seed, rep, m, n);
    if (std::abs(D.colPivHouseholderQr().rank() - n) != 0) continue;  // solver would reject
    const auto res = solve_box_lsq<double>(D, b, lo, hi);
    REQUIRE(inside(res.x, lo, hi));
    CHECK(res.objective <= best * (1 + 1e-10) + 1e-13);
    CHECK((res.x - best_x).cwiseAbs().maxCoeff() <= 1e-7);
  }
}

TEST_CASE("fixed unknowns (lo == hi) stay fixed; one-sided bounds") {
  Rng rng(flexinv::testing::seed() + 3);
  const MatrixXd D = random_matrix(rng, 20, 6);
  VectorXd b(20);
  for (int i = 0; i < 20; ++i) b(i) = uniform(rng, -5, 5);
  VectorXd lo = VectorXd::Constant(6, -inf), hi = VectorXd::Constant(6, inf);
  lo(2) = hi(2) = 0.25;
  lo(4) = 0.0;  // x4 >= 0
  const auto res = solve_box_lsq<double>(D, b, lo, hi);
  REQUIRE(inside(res.x, lo, hi));
  CHECK(res.x(2) == 0.25);
  // independent check: eliminate x2 and solve the rest (with x4 free or at 0) by QR
  double best = inf;
  for (int bind4 = 0; bind4 < 2; ++bind4) {
    std::vector<int> fr = {0, 1, 3, 5};
    if (!bind4) fr.push_back(4);
    MatrixXd Df(20, static_cast<long>(fr.size()));
    for (size_t k = 0; k < fr.size(); ++k) Df.col(static_cast<long>(k)) = D.col(fr[k]);
    const VectorXd z = Df.householderQr().solve(b - D.col(2) * 0.25);
    VectorXd x = VectorXd::Zero(6);
    x(2) = 0.25;
    for (size_t k = 0; k < fr.size(); ++k) x(fr[k]) = z(static_cast<long>(k));
    if (x(4) < 0) continue;
    best = std::min(best, (D * x - b).squaredNorm());
  }
  CHECK(res.objective == Approx(best).epsilon(1e-12));
}

TEST_CASE("clear errors: rank deficiency, empty box, sizes") {
  Rng rng(flexinv::testing::seed() + 4);
  MatrixXd D = random_matrix(rng, 10, 4);
  D.col(3) = 2.0 * D.col(1);
  VectorXd b = VectorXd::Ones(10), lo = VectorXd::Constant(4, -1), hi = VectorXd::Constant(4, 1);
  CHECK_THROWS_AS(solve_box_lsq<double>(D, b, lo, hi), flexinv::InvalidArgument);
  D = random_matrix(rng, 10, 4);
  lo(1) = 2;
  CHECK_THROWS_AS(solve_box_lsq<double>(D, b, lo, hi), flexinv::Infeasible);
  lo(1) = -1;
  CHECK_THROWS_AS(solve_box_lsq<double>(D, VectorXd::Ones(9), lo, hi), flexinv::DimensionError);
  CHECK_THROWS_AS(solve_box_lsq<double>(D, b, VectorXd::Zero(3), hi), flexinv::DimensionError);
  CHECK_THROWS_AS(solve_box_lsq<double>(random_matrix(rng, 3, 4), VectorXd::Ones(3), lo, hi),
                  flexinv::InvalidArgument);
  try {
    lo(1) = 2;
    solve_box_lsq<double>(D, b, lo, hi);
  } catch (const flexinv::Error& e) {
    CHECK(std::string(e.what()).find("unknown 1") != std::string::npos);
  }
}

TEST_CASE("Schur-eliminated solver agrees with the plain one and with planted solutions") {
  const auto seed = flexinv::testing::seed() + 11;
  Rng rng(seed);
  const int count = flexinv::testing::count(40);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 4 + rep % 25, m = n + 6 + rep % 9;
    Planted p = planted(rng, m, n);
    // declare the unknowns with no finite bound as always free
    std::vector<char> fr(static_cast<size_t>(n), 0);
    for (int j = 0; j < n; ++j) fr[static_cast<size_t>(j)] = (std::isinf(p.lo(j)) && std::isinf(p.hi(j))) ? 1 : 0;
    const MatrixXd G = p.D.transpose() * p.D;
    const VectorXd g = p.D.transpose() * p.b;
    const flexinv::opt::BoxLsqSchur<double> schur(G, fr);
    CAPTURE(seed, rep, m, n);
    // with and without the primal-dual first guess, with D given as a matrix or as an operator
    for (int pdas : {0, 3, 20}) {
      flexinv::opt::BoxLsqSettings<double> settings;
      settings.pdas_iterations = pdas;
      CAPTURE(pdas);
      const auto res = schur.solve(g, p.b.squaredNorm(), p.lo, p.hi, settings, {}, &p.D, &p.b);
      REQUIRE(inside(res.x, p.lo, p.hi));
      CHECK(res.status == BoxLsqStatus::optimal);
      CHECK(res.guess_iterations <= pdas);
      CHECK((res.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
      CHECK(res.state == p.state);
      const flexinv::opt::LsqResidual<double> op = [&](const VectorXd& x, VectorXd& h) {
        const VectorXd r = p.b - p.D * x;
        h = p.D.transpose() * r;
        return r.squaredNorm();
      };
      const auto via_op = schur.solve(g, p.b.squaredNorm(), p.lo, p.hi, settings, {}, op);
      CHECK((via_op.x - res.x).cwiseAbs().maxCoeff() == 0);
      CHECK(via_op.objective == res.objective);
    }
    const auto res = schur.solve(g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, &p.D, &p.b);
    const auto plain = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi);
    CHECK((res.x - plain.x).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    CHECK(res.objective == Approx(plain.objective).epsilon(1e-9).margin(1e-14));
  }
  // bounds on an always-free unknown are refused
  const Planted p = planted(rng, 12, 5);
  std::vector<char> fr(5, 1);
  const flexinv::opt::BoxLsqSchur<double> schur(MatrixXd(p.D.transpose() * p.D), fr);
  CHECK_THROWS_AS(schur.solve(VectorXd(p.D.transpose() * p.b), 0.0, VectorXd::Constant(5, -1.0),
                              VectorXd::Constant(5, 1.0)), flexinv::InvalidArgument);
}
