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

TEST_CASE("fixed unknowns (lo == hi) stay fixed, one-sided bounds") {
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

namespace {
// SchurOperators as a caller with its own factorization would pass them: here
// from dense LLT factors of G (the structure is the caller's business; the
// solver's side is what these tests check).
flexinv::opt::SchurOperators<double> dense_operators(const MatrixXd& G, const std::vector<char>& free_) {
  flexinv::opt::SchurOperators<double> ops;
  const long n = G.rows();
  ops.gram_diagonal = G.diagonal();
  const MatrixXd Gi = G.llt().solve(MatrixXd::Identity(n, n));
  std::vector<long> B;
  for (long j = 0; j < n; ++j)
    if (!free_[static_cast<size_t>(j)]) B.push_back(j);
  ops.Sinv.resize(static_cast<long>(B.size()), static_cast<long>(B.size()));
  for (size_t a = 0; a < B.size(); ++a)
    for (size_t c = 0; c < B.size(); ++c) ops.Sinv(long(a), long(c)) = Gi(B[a], B[c]);
  ops.solve = [G](const VectorXd& h) { return VectorXd(G.llt().solve(h)); };
  ops.multiply = [G](const VectorXd& v) { return VectorXd(G * v); };
  ops.factor_free = [G](const std::vector<char>& fixed) -> std::function<VectorXd(const VectorXd&)> {
    std::vector<long> F;
    for (long j = 0; j < G.rows(); ++j)
      if (!fixed[static_cast<size_t>(j)]) F.push_back(j);
    MatrixXd Gf(long(F.size()), long(F.size()));
    for (size_t a = 0; a < F.size(); ++a)
      for (size_t c = 0; c < F.size(); ++c) Gf(long(a), long(c)) = G(F[a], F[c]);
    const Eigen::LLT<MatrixXd> llt(Gf);
    if (llt.info() != Eigen::Success) return {};
    return [F, llt, n = G.rows()](const VectorXd& h) {
      VectorXd hf(long(F.size()));
      for (size_t a = 0; a < F.size(); ++a) hf(long(a)) = h(F[a]);
      const VectorXd y = llt.solve(hf);
      VectorXd out = VectorXd::Zero(n);
      for (size_t a = 0; a < F.size(); ++a) out(F[a]) = y(long(a));
      return out;
    };
  };
  return ops;
}
}  // namespace

TEST_CASE("BoxLsqSchur from SchurOperators: planted solutions and active sets, as the dense-factor solver") {
  // The mode the staged pseudo-inversion uses (no G inside the solver): the
  // unconstrained minimizer from G⁻¹, the active-set methods on S⁻¹, then Newton
  // steps on the free block. Planted problems (f, active set and multipliers
  // chosen) with and without a residual operator.
  const auto seed = flexinv::testing::seed() + 29;
  Rng rng(seed);
  const int count = flexinv::testing::count(30);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 4 + rep % 25, m = n + 6 + rep % 9;
    const Planted p = planted(rng, m, n);
    std::vector<char> fr(static_cast<size_t>(n), 0);
    for (int j = 0; j < n; ++j) fr[static_cast<size_t>(j)] = (std::isinf(p.lo(j)) && std::isinf(p.hi(j))) ? 1 : 0;
    const MatrixXd G = p.D.transpose() * p.D;
    const VectorXd g = p.D.transpose() * p.b;
    const flexinv::opt::BoxLsqSchur<double> ops(n, fr, dense_operators(G, fr));
    CHECK(ops.size() == n);
    CHECK(ops.gram().size() == 0);
    CAPTURE(seed, rep, m, n);
    const auto on_d = ops.solve(g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, &p.D, &p.b);
    const auto normal = ops.solve(g, p.b.squaredNorm(), p.lo, p.hi);  // no D: residual from G
    for (const auto* res : {&on_d, &normal}) {
      REQUIRE(inside(res->x, p.lo, p.hi));
      CHECK(res->status == BoxLsqStatus::optimal);
      CHECK(res->state == p.state);
      CHECK((res->x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    }
    const auto dense = flexinv::opt::BoxLsqSchur<double>(G, fr).solve(g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, &p.D, &p.b);
    CHECK(on_d.objective == Approx(dense.objective).epsilon(1e-9).margin(1e-14));
  }
}

TEST_CASE("BoxLsqSchur from SchurOperators: clear errors, and a singular free block is reported inaccurate") {
  using flexinv::DimensionError;
  using flexinv::InvalidArgument;
  Rng rng(flexinv::testing::seed() + 31);
  const Planted p = planted(rng, 14, 6);
  std::vector<char> fr(6, 0);
  fr[0] = fr[1] = 1;
  const MatrixXd G = p.D.transpose() * p.D;
  auto ops = dense_operators(G, fr);
  auto bad = ops;
  bad.Sinv = MatrixXd::Identity(3, 3);
  CHECK_THROWS_WITH((flexinv::opt::BoxLsqSchur<double>(6, fr, bad)), Catch::Contains("Sinv must be 4x4"));
  bad = ops;
  bad.multiply = {};
  CHECK_THROWS_WITH((flexinv::opt::BoxLsqSchur<double>(6, fr, bad)), Catch::Contains("must all be set"));
  bad = ops;
  bad.gram_diagonal(3) = 0;
  CHECK_THROWS_WITH((flexinv::opt::BoxLsqSchur<double>(6, fr, bad)), Catch::Contains("column 3 is zero"));
  CHECK_THROWS_AS((flexinv::opt::BoxLsqSchur<double>(0, {}, ops)), DimensionError);
  CHECK_THROWS_AS((flexinv::opt::BoxLsqSchur<double>(6, std::vector<char>(5, 0), ops)), DimensionError);
  // a caller whose free-block factorization fails: no Newton step, status inaccurate
  bad = ops;
  bad.factor_free = [](const std::vector<char>&) { return std::function<VectorXd(const VectorXd&)>{}; };
  const flexinv::opt::BoxLsqSchur<double> solver(6, fr, bad);
  VectorXd lo = p.lo, hi = p.hi;
  lo.head(2).setConstant(-inf);
  hi.head(2).setConstant(inf);
  const auto res = solver.solve(VectorXd(p.D.transpose() * p.b), p.b.squaredNorm(), lo, hi, {}, {}, &p.D, &p.b);
  CHECK(res.status == BoxLsqStatus::inaccurate);
  CHECK_THAT(res.message, Catch::Contains("numerically singular"));
  CHECK(inside(res.x, lo, hi));
}

// ---------------------------------------------------------------------------
// Statuses: each one produced by a problem built for it.

namespace {
// A problem where most unknowns sit at a bound: b = D f0 with f0 far outside the box.
struct Boxed {
  MatrixXd D;
  VectorXd b, lo, hi;
};
Boxed far_outside(Rng& rng, int m, int n) {
  Boxed p{random_matrix(rng, m, n), VectorXd(m), VectorXd::Constant(n, -1.0), VectorXd::Constant(n, 1.0)};
  VectorXd f0(n);
  for (int j = 0; j < n; ++j) f0(j) = uniform(rng, -6, 6);
  p.b = p.D * f0;
  return p;
}

// Max KKT violation of x recomputed from D (not from the solver's bookkeeping).
double kkt_violation(const MatrixXd& D, const VectorXd& b, const VectorXd& lo, const VectorXd& hi, const VectorXd& x) {
  const VectorXd w = D.transpose() * (b - D * x);
  double viol = 0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    if (lo(j) == hi(j)) continue;
    if (x(j) > lo(j) && x(j) < hi(j)) viol = std::max(viol, std::abs(w(j)));
    else if (x(j) == lo(j)) viol = std::max(viol, w(j));
    else viol = std::max(viol, -w(j));
  }
  return viol;
}
}  // namespace

TEST_CASE("status optimal carries a message, the dual active-set start leaves BVLS no change to make") {
  Rng rng(flexinv::testing::seed() + 21);
  const int count = flexinv::testing::count(20);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 20 + 9 * rep, m = n + 10;
    const Planted p = planted(rng, m, n);
    CAPTURE(rep, n);
    const auto res = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi);
    REQUIRE(res.status == BoxLsqStatus::optimal);
    CHECK(std::string(flexinv::opt::to_string(res.status)) == "optimal");
    CHECK(res.message.find("optimal") == 0);
    CHECK(res.state == p.state);
    CHECK((res.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    CHECK(kkt_violation(p.D, p.b, p.lo, p.hi, res.x) <= 1e-9 * (1 + p.b.norm()));
    CHECK(res.iterations == 0);  // the dual method found the planted active set; BVLS only certified it
    CHECK(res.guess_iterations >= 1);
  }
}

TEST_CASE("status max_iterations: the cap stops BVLS, a warm start from there finishes") {
  Rng rng(flexinv::testing::seed() + 22);
  const Boxed p = far_outside(rng, 60, 40);
  flexinv::opt::BoxLsqSettings<double> s;
  s.pdas_iterations = 0;  // BVLS alone, one change at a time
  s.max_iterations = 3;
  const auto capped = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi, s);
  CHECK(capped.status == BoxLsqStatus::max_iterations);
  CHECK(capped.iterations >= 3);
  CHECK(inside(capped.x, p.lo, p.hi));
  CHECK(capped.kkt_residual > s.kkt_tolerance * capped.kkt_scale);
  CHECK(capped.message.find("iteration cap") != std::string::npos);
  flexinv::opt::BoxLsqWarmStart<double> warm;
  warm.x = capped.x;
  warm.state = capped.state;
  const auto done = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi, {}, warm);
  const auto cold = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi);
  REQUIRE(done.status == BoxLsqStatus::optimal);
  REQUIRE(cold.status == BoxLsqStatus::optimal);
  CHECK((done.x - cold.x).cwiseAbs().maxCoeff() <= 1e-10);
  CHECK(kkt_violation(p.D, p.b, p.lo, p.hi, done.x) <= 1e-9 * (1 + p.b.norm()));
}

TEST_CASE("status stuck_factorization: S passes the rank test, (S^-1)_BB does not") {
  // D = Lᵀ with L unit lower triangular, -1/2 below the diagonal: every Cholesky
  // pivot of S = DᵀD is >= 0.14 of its diagonal (n = 24), but S⁻¹ is graded so
  // strongly (cond(S) = 2e9) that with rank_tolerance = 1e-6 its principal
  // blocks over many bound unknowns fail the same test.
  const int n = 24;
  const MatrixXd L = MatrixXd::Identity(n, n) - 0.5 * MatrixXd::Ones(n, n).triangularView<Eigen::StrictlyLower>().toDenseMatrix();
  const MatrixXd D = L.transpose();
  const VectorXd lo = VectorXd::Constant(n, -1.0), hi = VectorXd::Constant(n, 1.0);
  const VectorXd b = D * VectorXd::Constant(n, 5.0);  // every unknown wants to be above its upper bound
  flexinv::opt::BoxLsqSettings<double> s;
  s.rank_tolerance = 1e-6;
  const auto res = solve_box_lsq<double>(D, b, lo, hi, s);
  CHECK(res.status == BoxLsqStatus::stuck_factorization);
  CHECK(inside(res.x, lo, hi));
  CHECK(res.kkt_residual > s.kkt_tolerance * res.kkt_scale);
  CHECK(res.message.find("stuck") == 0);
  CHECK(res.message.find("rank_tolerance") != std::string::npos);
  // the same problem with the default tolerance is solved: all unknowns at hi
  // is the optimum (w = Dᵀ(b − D·1) = S·4·1 > 0 componentwise? checked below)
  const auto ok = solve_box_lsq<double>(D, b, lo, hi);
  CHECK(ok.status == BoxLsqStatus::optimal);
  CHECK(kkt_violation(D, b, lo, hi, ok.x) <= 1e-9 * (1 + b.norm()));
}

TEST_CASE("status rank_deficient: dependent columns with allow_rank_deficient, the minimum is the reduced one") {
  Rng rng(flexinv::testing::seed() + 23);
  for (int rep = 0; rep < 10; ++rep) {
    MatrixXd D = random_matrix(rng, 12, 4);
    D.col(3) = 2.0 * D.col(1);  // f1 and f3 act only through y = f1 + 2 f3 in [-3, 3]
    VectorXd b(12);
    for (int i = 0; i < 12; ++i) b(i) = uniform(rng, -4, 4);
    const VectorXd lo = VectorXd::Constant(4, -1.0), hi = VectorXd::Constant(4, 1.0);
    flexinv::opt::BoxLsqSettings<double> s;
    CHECK_THROWS_AS(solve_box_lsq<double>(D, b, lo, hi, s), flexinv::InvalidArgument);
    s.allow_rank_deficient = true;
    const auto res = solve_box_lsq<double>(D, b, lo, hi, s);
    CHECK(res.status == BoxLsqStatus::rank_deficient);
    CHECK(res.message.find("rank deficient") == 0);
    REQUIRE(inside(res.x, lo, hi));
    // brute force on the reduced problem in (f0, y, f2) with y in [-3, 3]
    MatrixXd R(12, 3);
    R << D.col(0), D.col(1), D.col(2);
    const VectorXd rlo = (VectorXd(3) << -1, -3, -1).finished(), rhi = (VectorXd(3) << 1, 3, 1).finished();
    double best = inf;
    for (int c = 0; c < 27; ++c) {
      VectorXd x(3);
      std::vector<int> fr;
      for (int j = 0, code = c; j < 3; ++j, code /= 3) {
        if (code % 3 == 0) x(j) = rlo(j);
        else if (code % 3 == 1) x(j) = rhi(j);
        else fr.push_back(j);
      }
      VectorXd rhs = b;
      for (int j = 0; j < 3; ++j)
        if (std::find(fr.begin(), fr.end(), j) == fr.end()) rhs -= R.col(j) * x(j);
      if (!fr.empty()) {
        MatrixXd Rf(12, static_cast<long>(fr.size()));
        for (size_t k = 0; k < fr.size(); ++k) Rf.col(static_cast<long>(k)) = R.col(fr[k]);
        const VectorXd z = Rf.householderQr().solve(rhs);
        for (size_t k = 0; k < fr.size(); ++k) x(fr[k]) = z(static_cast<long>(k));
      }
      if ((x.array() < rlo.array() - 1e-14).any() || (x.array() > rhi.array() + 1e-14).any()) continue;
      best = std::min(best, (R * x - b).squaredNorm());
    }
    CAPTURE(rep, best, res.objective);
    CHECK(res.objective <= best * (1 + 1e-9) + 1e-12);
    CHECK(res.objective >= best * (1 - 1e-9) - 1e-12);
  }
}

TEST_CASE("status cycling: degenerate bounds with the KKT tolerance below rounding") {
  // Planted optimum where unknowns 0..3 sit at their lower bounds with zero
  // multipliers: freeing one leaves it at its bound in exact arithmetic, so
  // with kkt_tolerance far below rounding the rounding noise of the
  // multipliers decides. Whenever a freed unknown is rebound at once the
  // solver must say cycling, naming it; otherwise the noise left on the free
  // unknowns makes it inaccurate. Never max_iterations, never optimal, and
  // x is the optimum to rounding either way.
  Rng rng(flexinv::testing::seed() + 24);
  int cycling = 0;
  const int reps = 60;
  for (int rep = 0; rep < reps; ++rep) {
    const int n = 8, m = 14;
    const MatrixXd D = random_matrix(rng, m, n);
    VectorXd f(n), w = VectorXd::Zero(n), lo = VectorXd::Constant(n, -1.0), hi = VectorXd::Constant(n, 1.0);
    for (int j = 0; j < n; ++j) f(j) = uniform(rng, -0.5, 0.5);
    for (int j = 0; j < 4; ++j) f(j) = lo(j);  // degenerate: bound, multiplier 0
    f(4) = hi(4);
    w(4) = 0.5;  // a strictly active bound too
    const VectorXd b = D * (f + (D.transpose() * D).colPivHouseholderQr().solve(w));
    flexinv::opt::BoxLsqSettings<double> s;
    s.kkt_tolerance = 1e-300;
    s.pdas_iterations = 0;
    s.refinement_steps = 0;
    const auto res = solve_box_lsq_normal<double>(MatrixXd(D.transpose() * D), VectorXd(D.transpose() * b),
                                                  b.squaredNorm(), lo, hi, s);
    CAPTURE(rep, flexinv::opt::to_string(res.status), res.message);
    REQUIRE(inside(res.x, lo, hi));
    CHECK((res.status == BoxLsqStatus::cycling || res.status == BoxLsqStatus::inaccurate));
    CHECK((res.x - f).cwiseAbs().maxCoeff() <= 1e-9);  // still the optimum, to rounding
    if (res.status == BoxLsqStatus::cycling) {
      ++cycling;
      CHECK(res.message.find("cycling: freeing unknown ") == 0);
      const int j = std::stoi(res.message.substr(std::string("cycling: freeing unknown ").size()));
      CHECK((j >= 0 && j < 4));  // one of the degenerate ones
    }
  }
  WARN("cycling reported in " << cycling << " of " << reps << " degenerate problems");
  CHECK(cycling >= 1);
}

TEST_CASE("status refinement_clipped and inaccurate: the residual operator disagrees with the normal equations") {
  Rng rng(flexinv::testing::seed() + 25);
  const int n = 10, m = 25;
  const MatrixXd D = random_matrix(rng, m, n);
  VectorXd f(n), lo = VectorXd::Constant(n, -1.0), hi = VectorXd::Constant(n, 1.0);
  for (int j = 0; j < n; ++j) f(j) = uniform(rng, -0.5, 0.5);
  f(4) = 0.999;  // free, just inside its upper bound
  const VectorXd b = D * f;  // f is the unconstrained (and constrained) optimum
  const MatrixXd G = D.transpose() * D;
  const VectorXd g = D.transpose() * b;
  // the operator describes b' = b + 0.01 D e_4: its free optimum has f_4 = 1.009 > hi
  const VectorXd b2 = b + 0.01 * D.col(4);
  const flexinv::opt::LsqResidual<double> op = [&](const VectorXd& x, VectorXd& h) {
    const VectorXd r = b2 - D * x;
    h = D.transpose() * r;
    return r.squaredNorm();
  };
  const flexinv::opt::BoxLsqSchur<double> solver(G, std::vector<char>(n, 0));
  const auto clipped = solver.solve(g, b.squaredNorm(), lo, hi, {}, {}, op);
  CHECK(clipped.status == BoxLsqStatus::refinement_clipped);
  CHECK(clipped.refinement_clipped == 1);
  CHECK(clipped.x(4) == hi(4));
  CHECK(inside(clipped.x, lo, hi));
  CHECK(clipped.message.find("clipped") != std::string::npos);
  // without refinement the point is the normal equations' optimum, which the operator rejects
  flexinv::opt::BoxLsqSettings<double> s;
  s.refinement_steps = 0;
  const auto off = solver.solve(g, b.squaredNorm(), lo, hi, s, {}, op);
  CHECK(off.status == BoxLsqStatus::inaccurate);
  CHECK((off.x - f).cwiseAbs().maxCoeff() <= 1e-10);
  CHECK(off.message.find("inaccurate") == 0);
  // and with the matching operator: optimal, nothing clipped
  const auto good = solver.solve(g, b.squaredNorm(), lo, hi, {}, {}, &D, &b);
  CHECK(good.status == BoxLsqStatus::optimal);
  CHECK(good.refinement_clipped == 0);
}

// ---------------------------------------------------------------------------
// Preconditions (issue #14): every bad input a clear flexinv::Error naming it.

namespace {
template <class E, class F>
void check_error(F&& f, const std::string& words) {
  try {
    f();
    FAIL("no exception; expected one mentioning: " << words);
  } catch (const E& e) {
    CAPTURE(e.what());
    CHECK(std::string(e.what()).find(words) != std::string::npos);
  }
}
}  // namespace

TEST_CASE("preconditions: empty problems, warm starts of the wrong size, asymmetric Gram, non-finite data, empty box") {
  using flexinv::DimensionError;
  using flexinv::InvalidArgument;
  using flexinv::opt::BoxLsqSchur;
  using flexinv::opt::solve_box_lsq_normal;
  Rng rng(flexinv::testing::seed() + 26);
  const MatrixXd D = random_matrix(rng, 10, 4);
  const VectorXd b = VectorXd::Ones(10), lo = VectorXd::Constant(4, -1), hi = VectorXd::Constant(4, 1);
  const MatrixXd G = D.transpose() * D;
  const VectorXd g = D.transpose() * b;
  const VectorXd none(0);
  // zero unknowns
  check_error<DimensionError>([&] { solve_box_lsq<double>(MatrixXd(10, 0), b, none, none); }, "no columns");
  check_error<DimensionError>([&] { solve_box_lsq_normal<double>(MatrixXd(0, 0), none, 0.0, none, none); }, "no unknowns");
  check_error<DimensionError>([&] { BoxLsqSchur<double>(MatrixXd(0, 0), {}); }, "no unknowns");
  // warm starts of the wrong size
  flexinv::opt::BoxLsqWarmStart<double> warm;
  warm.x = VectorXd::Zero(3);
  check_error<DimensionError>([&] { solve_box_lsq<double>(D, b, lo, hi, {}, warm); }, "warm start x has size 3, expected 4");
  warm.x = VectorXd::Zero(4);
  warm.state.assign(5, BoundState::free);
  check_error<DimensionError>([&] { solve_box_lsq<double>(D, b, lo, hi, {}, warm); }, "warm start state has size 5, expected 4");
  warm.state.clear();
  warm.x(2) = std::nan("");
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hi, {}, warm); }, "warm start x");
  // asymmetric Gram matrices: rejected beyond the documented tolerance, accepted at rounding level
  MatrixXd Ga = G;
  Ga(2, 1) += 1e-6 * std::sqrt(G(1, 1) * G(2, 2));
  check_error<InvalidArgument>([&] { solve_box_lsq_normal<double>(Ga, g, b.squaredNorm(), lo, hi); }, "symmetric: |G(2,1)");
  check_error<InvalidArgument>([&] { BoxLsqSchur<double>(Ga, std::vector<char>(4, 0)); }, "symmetric");
  Ga = G;
  Ga(2, 1) *= 1 + 1e-14;  // what a general product's rounding does
  CHECK(solve_box_lsq_normal<double>(Ga, g, b.squaredNorm(), lo, hi).status == BoxLsqStatus::optimal);
  // non-finite data
  MatrixXd Dn = D;
  Dn(3, 2) = inf;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(Dn, b, lo, hi); }, "D must have finite entries");
  VectorXd bn = b;
  bn(7) = std::nan("");
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, bn, lo, hi); }, "b must have finite entries");
  VectorXd gn = g;
  gn(0) = -inf;
  check_error<InvalidArgument>([&] { solve_box_lsq_normal<double>(G, gn, 1.0, lo, hi); }, "g (D^T b)");
  MatrixXd Gn = G;
  Gn(1, 1) = std::nan("");
  check_error<InvalidArgument>([&] { solve_box_lsq_normal<double>(Gn, g, 1.0, lo, hi); }, "G (D^T D)");
  check_error<InvalidArgument>([&] { solve_box_lsq_normal<double>(G, g, std::nan(""), lo, hi); }, "btb");
  VectorXd lon = lo;
  lon(2) = std::nan("");
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lon, hi); }, "lo(2) is NaN");
  VectorXd hin = hi;
  hin(1) = -inf;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hin); }, "hi(1) = -inf");
  // lower > upper
  VectorXd lo2 = lo;
  lo2(3) = 1.5;
  check_error<flexinv::Infeasible>([&] { solve_box_lsq<double>(D, b, lo2, hi); }, "lo(3) = 1.5 > hi(3) = 1");
  // settings out of range
  flexinv::opt::BoxLsqSettings<double> s;
  s.kkt_tolerance = 0;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hi, s); }, "kkt_tolerance");
  s = {};
  s.rank_tolerance = 2;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hi, s); }, "rank_tolerance");
  s = {};
  s.max_iterations = -1;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hi, s); }, "max_iterations");
  s = {};
  s.pdas_iterations = -2;
  check_error<InvalidArgument>([&] { solve_box_lsq<double>(D, b, lo, hi, s); }, "pdas_iterations");
}

TEST_CASE("the dual active-set start on large planted problems with many active bounds agrees with BVLS alone") {
  const auto seed = flexinv::testing::seed() + 27;
  Rng rng(seed);
  const int count = flexinv::testing::count(6);
  for (int rep = 0; rep < count; ++rep) {
    const int n = 60 + 40 * rep, m = n + 20;
    const Planted p = planted(rng, m, n);
    CAPTURE(seed, rep, n);
    const auto fast = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi);
    flexinv::opt::BoxLsqSettings<double> s;
    s.pdas_iterations = 0;
    const auto slow = solve_box_lsq<double>(p.D, p.b, p.lo, p.hi, s);
    REQUIRE(fast.status == BoxLsqStatus::optimal);
    REQUIRE(slow.status == BoxLsqStatus::optimal);
    CHECK(fast.state == p.state);
    CHECK((fast.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    CHECK((slow.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * (1 + p.f.cwiseAbs().maxCoeff()));
    CHECK(fast.iterations == 0);
    CHECK(slow.iterations >= 1);
  }
}

// ---------------------------------------------------------------------------
// The Schur elimination exploits a profile of G_UB (causal always-free columns,
// local bounded ones: the reference and effort points of the pseudo-inversion).
// It must give the planted solution and the same answer as the dense path,
// which the same problem takes when its always-free columns are shuffled.

namespace {
// D = [A | Bl]: always-free column i nonzero on rows [s_i, m) (a causal
// response), bounded column j on rows [t_j, t_j + w) (a local basis function);
// with `dense_bounded` the first bounded column is nonzero everywhere (a pinned
// reference point). Planted as above: b = D (f* + G⁻¹ w*) by a pivoted QR of G.
struct Causal {
  MatrixXd D;
  VectorXd b, lo, hi, f;
  std::vector<BoundState> state;
  std::vector<char> always_free;
};

Causal causal_planted(Rng& rng, int m, int nu, int nb, int w, bool dense_bounded) {
  Causal p;
  const int n = nu + nb;
  p.D = MatrixXd::Zero(m, n);
  for (int i = 0; i < nu; ++i) {
    const int s = (i * (m - 2 * w)) / nu;
    for (int r = s; r < m; ++r) p.D(r, i) = uniform(rng, -1, 1) * std::exp(-0.002 * (r - s));
  }
  for (int j = 0; j < nb; ++j) {
    const int t = (j * (m - w)) / nb, r0 = (dense_bounded && j == 0) ? 0 : t, r1 = (dense_bounded && j == 0) ? m : t + w;
    for (int r = r0; r < r1; ++r) p.D(r, nu + j) = uniform(rng, -1, 1);
  }
  p.lo = VectorXd::Constant(n, -inf);
  p.hi = VectorXd::Constant(n, inf);
  p.f.resize(n);
  p.always_free.assign(static_cast<size_t>(n), 0);
  VectorXd wv = VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    if (j < nu) {
      p.always_free[static_cast<size_t>(j)] = 1;
      p.f(j) = uniform(rng, -3, 3);
      p.state.push_back(BoundState::free);
      continue;
    }
    p.lo(j) = uniform(rng, -2, -0.5);
    p.hi(j) = uniform(rng, 0.5, 2);
    const double u = uniform(rng, 0, 1);
    if (u < 0.3) {
      p.state.push_back(BoundState::lower);
      p.f(j) = p.lo(j);
      wv(j) = -uniform(rng, 0.1, 1.0);
    } else if (u < 0.6) {
      p.state.push_back(BoundState::upper);
      p.f(j) = p.hi(j);
      wv(j) = uniform(rng, 0.1, 1.0);
    } else {
      p.state.push_back(BoundState::free);
      p.f(j) = uniform(rng, p.lo(j) + 0.1, p.hi(j) - 0.1);
    }
  }
  const MatrixXd G = p.D.transpose() * p.D;
  p.b = p.D * (p.f + VectorXd(G.colPivHouseholderQr().solve(wv)));
  return p;
}
}  // namespace

TEST_CASE("profile-aware Schur elimination: planted solutions, and the dense path on shuffled columns agrees") {
  const auto seed = flexinv::testing::seed() + 29;
  Rng rng(seed);
  struct Size { int m, nu, nb, w; bool dense_bounded; };
  // the last one has the pseudo-inversion's l = 480 shape: 479 free reference
  // points, 481 bounded (480 effort points and one pinned reference point)
  const std::vector<Size> sizes = {{60, 8, 9, 6, false}, {90, 20, 21, 8, true}, {200, 40, 41, 12, true},
                                   {300, 63, 64, 9, false}, {500, 120, 121, 10, true}, {1400, 479, 481, 10, true}};
  for (size_t k = 0; k < sizes.size(); ++k) {
    const Size sz = sizes[k];
    const Causal p = causal_planted(rng, sz.m, sz.nu, sz.nb, sz.w, sz.dense_bounded);
    const int n = sz.nu + sz.nb;
    CAPTURE(seed, k, sz.m, sz.nu, sz.nb);
    const MatrixXd G = p.D.transpose() * p.D;
    const VectorXd g = p.D.transpose() * p.b;
    const flexinv::opt::BoxLsqSchur<double> schur(G, p.always_free);
    const auto res = schur.solve(g, p.b.squaredNorm(), p.lo, p.hi, {}, {}, &p.D, &p.b);
    REQUIRE(inside(res.x, p.lo, p.hi));
    CHECK(res.status == BoxLsqStatus::optimal);
    CHECK(res.state == p.state);
    const double xs = 1 + p.f.cwiseAbs().maxCoeff();
    CHECK((res.x - p.f).cwiseAbs().maxCoeff() <= 1e-9 * xs);
    // KKT recomputed from D (not from the solver's bookkeeping), relative to ‖Dᵀb‖∞
    CHECK(kkt_violation(p.D, p.b, p.lo, p.hi, res.x) <= 1e-10 * g.cwiseAbs().maxCoeff());
    // the same problem with the always-free columns shuffled has no profile
    // (the dense elimination runs); unshuffled, its solution must be the same
    std::vector<int> order(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) order[static_cast<size_t>(j)] = j;
    for (int i = sz.nu - 1; i > 0; --i)
      std::swap(order[static_cast<size_t>(i)], order[static_cast<size_t>(static_cast<int>(uniform(rng, 0, 1) * (i + 1)) % (i + 1))]);
    MatrixXd Ds(sz.m, n);
    VectorXd los(n), his(n);
    std::vector<char> frs(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) {
      const int o = order[static_cast<size_t>(j)];
      Ds.col(j) = p.D.col(o);
      los(j) = p.lo(o);
      his(j) = p.hi(o);
      frs[static_cast<size_t>(j)] = p.always_free[static_cast<size_t>(o)];
    }
    const flexinv::opt::BoxLsqSchur<double> dense(MatrixXd(Ds.transpose() * Ds), frs);
    const auto ref = dense.solve(VectorXd(Ds.transpose() * p.b), p.b.squaredNorm(), los, his, {}, {}, &Ds, &p.b);
    REQUIRE(ref.status == BoxLsqStatus::optimal);
    VectorXd xr(n);
    for (int j = 0; j < n; ++j) xr(order[static_cast<size_t>(j)]) = ref.x(j);
    CHECK((res.x - xr).cwiseAbs().maxCoeff() <= 1e-9 * xs);
    CHECK(res.objective == Approx(ref.objective).epsilon(1e-9).margin(1e-14));
  }
}
