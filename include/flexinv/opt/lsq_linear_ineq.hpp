#pragma once
/// \file opt/lsq_linear_ineq.hpp
/// Least squares under general two-sided linear inequalities,
///   min ½ xᵀ G x − gᵀ x   s.t.   l_k ≤ a_kᵀ x ≤ h_k,  k = 0..K−1
/// (G = DᵀD, g = Dᵀb: min ‖D x − b‖²), by the dual active-set method of
/// Goldfarb & Idnani (1983): start from the unconstrained minimizer, add the
/// most violated constraint, take the primal/dual step that makes it hold,
/// dropping constraints whose multiplier would change sign; every iterate is
/// the minimizer over its active set (dual feasible), so the method ends at the
/// optimum or proves the constraints inconsistent. The factorization is
/// J = L⁻ᵀ Q with R upper triangular (N_A = Q [R; 0] in L⁻¹ coordinates),
/// up/down-dated by Givens rotations: O(n²) per change.
///
/// The rows are given through an operator (all values A x at once, and single
/// rows on demand), so a structured A (the responses of the pseudo-inversion,
/// never formed densely) costs only its products plus the rows that become
/// active. Used by inversion/pseudo.hpp to keep the actual input u(t_k) inside
/// its bounds (Jetto, Orsini & Romagnoli's eq. (16) at the samples).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/opt/detail/symmetry.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace flexinv::opt {

/// The constraint rows l ≤ A x ≤ h of lsq_linear_ineq as an operator.
template <class Scalar = double>
struct LinearConstraints {
  Eigen::Index rows = 0;  ///< K, number of rows
  /// values(x, v): v = A x (size K).
  std::function<void(const Vector<Scalar>& x, Vector<Scalar>& v)> values;
  /// row(k, a): a = A.row(k)ᵀ (size n).
  std::function<void(Eigen::Index k, Vector<Scalar>& a)> row;
  Vector<Scalar> lower;  ///< l (−inf: none)
  Vector<Scalar> upper;  ///< h (+inf: none)

  /// From a dense A (K × n); A is copied.
  static LinearConstraints dense(Matrix<Scalar> A, Vector<Scalar> l, Vector<Scalar> h) {
    LinearConstraints c;
    c.rows = A.rows();
    auto shared = std::make_shared<const Matrix<Scalar>>(std::move(A));
    c.values = [shared](const Vector<Scalar>& x, Vector<Scalar>& v) { v.noalias() = *shared * x; };
    c.row = [shared](Eigen::Index k, Vector<Scalar>& a) { a = shared->row(k).transpose(); };
    c.lower = std::move(l);
    c.upper = std::move(h);
    return c;
  }
};

/// How lsq_linear_ineq ended.
enum class LinearIneqStatus {
  optimal,          ///< every constraint holds within feasibility_tolerance; multipliers ≥ 0
  infeasible,       ///< the constraints are inconsistent (a violated row cannot be satisfied)
  max_iterations,   ///< iteration cap; x is the minimizer over the last active set (may violate rows)
  dependent,        ///< a row to add was numerically dependent on the active ones (rank tolerance)
};

/// "optimal", "infeasible", "max_iterations" or "dependent".
inline const char* to_string(LinearIneqStatus s) {
  switch (s) {
    case LinearIneqStatus::optimal: return "optimal";
    case LinearIneqStatus::infeasible: return "infeasible";
    case LinearIneqStatus::max_iterations: return "max_iterations";
    case LinearIneqStatus::dependent: return "dependent";
  }
  return "unknown";
}

/// Settings of lsq_linear_ineq; every default documented beside it.
template <class Scalar = double>
struct LinearIneqSettings {
  /// A row counts as satisfied when violated by at most this times
  /// max(1, |bound|) (absolute in the rows' units).
  Scalar feasibility_tolerance = Scalar(1e-12);
  /// Cap on active-set changes (additions + drops); 0 means 10 (n + K).
  int max_iterations = 0;
  /// A row whose component outside the active rows' span is below this times
  /// its norm (in L⁻¹ coordinates) is numerically dependent.
  Scalar rank_tolerance = Scalar(1e-12);
};

/// Result of lsq_linear_ineq.
template <class Scalar = double>
struct LinearIneqResult {
  Vector<Scalar> x;                   ///< the solution
  using Status = LinearIneqStatus;
  Status status = Status::optimal;
  std::string message;                ///< what happened, in words (empty when optimal)
  /// True when status is optimal.
  bool ok() const { return status == Status::optimal; }
  int iterations = 0;                 ///< active-set changes (additions + drops)
  std::vector<Eigen::Index> active;   ///< active rows at x
  std::vector<int> active_side;       ///< −1: at its lower bound, +1: at its upper bound
  Vector<Scalar> multipliers;         ///< λ ≥ 0 of the active rows (same order)
  Scalar max_violation = 0;           ///< max_k of the amount a_kᵀx leaves [l_k, h_k] (≤ 0 inside)
  /// ‖G x − g − Σ_j λ_j σ_j a_j‖∞ with σ_j = +1 at a lower bound, −1 at an
  /// upper one (stationarity of the Lagrangian), from the rows themselves.
  Scalar stationarity = 0;
  Scalar objective = 0;               ///< ½ xᵀ G x − gᵀ x
  double wall_time_s = 0;             ///< wall time of the solve
};

/// Solves min ½ xᵀGx − gᵀx s.t. l ≤ A x ≤ h (see the file comment). G must be
/// symmetric positive definite (throws InvalidArgument otherwise);
/// DimensionError on sizes, InvalidArgument when l_k > h_k.
template <class Scalar = double>
LinearIneqResult<Scalar> lsq_linear_ineq(const Matrix<Scalar>& G, const Vector<Scalar>& g,
                                         const LinearConstraints<Scalar>& con,
                                         const LinearIneqSettings<Scalar>& s = {}) {
  using Index = Eigen::Index;
  const auto t0 = std::chrono::steady_clock::now();
  const Index n = G.rows();
  ::flexinv::detail::require_size("G columns", G.cols(), n, "G must be square");
  ::flexinv::detail::require<DimensionError>(n > 0, "lsq_linear_ineq: G is 0x0: the problem has no unknowns; pass at least one");
  ::flexinv::detail::require_size("g", g.size(), n, "one entry per unknown");
  ::flexinv::detail::require_all_finite("lsq_linear_ineq: G", G);
  ::flexinv::detail::require_all_finite("lsq_linear_ineq: g", g);
  detail::check_symmetric("lsq_linear_ineq: G", G);
  ::flexinv::detail::require(std::isfinite(s.feasibility_tolerance) && s.feasibility_tolerance > 0,
                             "LinearIneqSettings::feasibility_tolerance must be finite and > 0 (got ",
                             s.feasibility_tolerance, ")");
  ::flexinv::detail::require(s.rank_tolerance > 0 && s.rank_tolerance < 1,
                             "LinearIneqSettings::rank_tolerance must be in (0, 1) (got ", s.rank_tolerance, ")");
  ::flexinv::detail::require(s.max_iterations >= 0, "LinearIneqSettings::max_iterations must be >= 0 (got ",
                             s.max_iterations, "; 0 means 10 (n + K))");
  const Index K = con.rows;
  ::flexinv::detail::require(K >= 0, "constraints: rows must be >= 0 (got ", K, ")");
  ::flexinv::detail::require_size("constraints lower", con.lower.size(), K, "one lower bound per row");
  ::flexinv::detail::require_size("constraints upper", con.upper.size(), K, "one upper bound per row");
  ::flexinv::detail::require(K == 0 || (con.values && con.row), "constraints: values and row operators must be set");
  for (Index k = 0; k < K; ++k) {
    ::flexinv::detail::require(!std::isnan(con.lower(k)) && con.lower(k) != std::numeric_limits<Scalar>::infinity(),
                               "constraint row ", k, ": lower = ", con.lower(k),
                               " must be a number or -inf (no bound)");
    ::flexinv::detail::require(!std::isnan(con.upper(k)) && con.upper(k) != -std::numeric_limits<Scalar>::infinity(),
                               "constraint row ", k, ": upper = ", con.upper(k),
                               " must be a number or +inf (no bound)");
    ::flexinv::detail::require(!(con.lower(k) > con.upper(k)), "constraint row ", k, ": lower = ", con.lower(k),
                               " > upper = ", con.upper(k), "; swap or widen the bounds");
  }
  if (K > 0) {  // the operators' shapes, once
    Vector<Scalar> a0, v0;
    con.row(0, a0);
    ::flexinv::detail::require_size("constraint row 0 (row operator)", a0.size(), n, "each row has one entry per unknown");
    con.values(Vector<Scalar>::Zero(n), v0);
    ::flexinv::detail::require_size("constraint values (values operator)", v0.size(), K, "A x has one entry per row");
  }
  LinearIneqResult<Scalar> res;
  const Eigen::LLT<Matrix<Scalar>> llt(G);
  ::flexinv::detail::require(llt.info() == Eigen::Success, "G is not positive definite (the least-squares "
                                                           "matrix D is rank deficient); regularize or reduce unknowns");
  // J = L⁻ᵀ (columns q.. span the null space of the active rows in the G metric)
  Matrix<Scalar> J = llt.matrixU().solve(Matrix<Scalar>::Identity(n, n));
  Matrix<Scalar> R = Matrix<Scalar>::Zero(n, n);
  Vector<Scalar> x = llt.solve(g);
  const int max_it = s.max_iterations > 0 ? s.max_iterations : static_cast<int>(10 * (n + K));
  std::vector<Index> act;
  std::vector<int> side;
  std::vector<Vector<Scalar>> rows;  // the active rows' normals σ a (σ = +1 lower, −1 upper)
  Vector<Scalar> u;                  // multipliers of the active rows
  std::vector<char> is_active(static_cast<size_t>(K), 0);
  Vector<Scalar> v(K), np(n), d(n), z(n), r;
  int q = 0;

  auto tol_of = [&](Scalar bound) { return s.feasibility_tolerance * std::max(Scalar(1), std::abs(bound)); };
  // adds normal nrm: Givens rotations zero d = Jᵀ nrm below position q (applied to J)
  auto add_row = [&](const Vector<Scalar>& nrm) -> bool {
    d.noalias() = J.transpose() * nrm;
    for (Index j = n - 1; j >= q + 1; --j) {
      Scalar cc = d(j - 1), ss = d(j);
      const Scalar h = std::hypot(cc, ss);
      if (h == 0) continue;
      d(j) = 0;
      cc /= h;
      ss /= h;
      if (cc < 0) {
        cc = -cc;
        ss = -ss;
        d(j - 1) = -h;
      } else {
        d(j - 1) = h;
      }
      const Scalar xny = ss / (1 + cc);
      for (Index k = 0; k < n; ++k) {
        const Scalar t1 = J(k, j - 1), t2 = J(k, j);
        J(k, j - 1) = t1 * cc + t2 * ss;
        J(k, j) = xny * (t1 + J(k, j - 1)) - t2;
      }
    }
    if (!(std::abs(d(q)) > s.rank_tolerance * d.head(q + 1).norm())) return false;
    R.col(q).head(q + 1) = d.head(q + 1);
    ++q;
    return true;
  };
  auto drop_row = [&](int l) {
    for (int i = l; i < q - 1; ++i) R.col(i) = R.col(i + 1);
    R.col(q - 1).setZero();
    act.erase(act.begin() + l);
    side.erase(side.begin() + l);
    rows.erase(rows.begin() + l);
    for (int i = l; i < q - 1; ++i) u(i) = u(i + 1);
    u.conservativeResize(q - 1);
    --q;
    for (int j = l; j < q; ++j) {
      Scalar cc = R(j, j), ss = R(j + 1, j);
      const Scalar h = std::hypot(cc, ss);
      if (h == 0) continue;
      cc /= h;
      ss /= h;
      R(j + 1, j) = 0;
      if (cc < 0) {
        R(j, j) = -h;
        cc = -cc;
        ss = -ss;
      } else {
        R(j, j) = h;
      }
      const Scalar xny = ss / (1 + cc);
      for (Index k = j + 1; k < q; ++k) {
        const Scalar t1 = R(j, k), t2 = R(j + 1, k);
        R(j, k) = t1 * cc + t2 * ss;
        R(j + 1, k) = xny * (t1 + R(j, k)) - t2;
      }
      for (Index k = 0; k < n; ++k) {
        const Scalar t1 = J(k, j), t2 = J(k, j + 1);
        J(k, j) = t1 * cc + t2 * ss;
        J(k, j + 1) = xny * (J(k, j) + t1) - t2;
      }
    }
  };

  bool done = false;
  while (!done) {
    if (K == 0) break;
    con.values(x, v);
    // most violated inactive row
    Index p = -1;
    int sp_side = 0;
    Scalar worst = 0;
    for (Index k = 0; k < K; ++k) {
      if (is_active[static_cast<size_t>(k)]) continue;
      const Scalar lo = con.lower(k) - v(k), hi = v(k) - con.upper(k);
      if (lo > tol_of(con.lower(k)) && lo > worst) {
        worst = lo;
        p = k;
        sp_side = -1;
      }
      if (hi > tol_of(con.upper(k)) && hi > worst) {
        worst = hi;
        p = k;
        sp_side = +1;
      }
    }
    if (p < 0) break;  // feasible: optimal
    if (res.iterations >= max_it) {
      res.status = LinearIneqStatus::max_iterations;
      res.message = ::flexinv::detail::message("iteration cap ", max_it, " reached with ", q, " active rows");
      break;
    }
    // normal of the violated row, as σ a ≥ σ b
    con.row(p, np);
    const Scalar sigma = sp_side < 0 ? Scalar(1) : Scalar(-1);
    np *= sigma;
    const Scalar bp = sigma * (sp_side < 0 ? con.lower(p) : con.upper(p));
    Scalar sval = sigma * v(p) - bp;  // < 0
    Scalar uplus = 0;
    for (;;) {  // step 2: until p is added
      d.noalias() = J.transpose() * np;
      z.noalias() = J.rightCols(n - q) * d.tail(n - q);
      r.resize(q);
      if (q > 0) {
        r = d.head(q);
        R.topLeftCorner(q, q).template triangularView<Eigen::Upper>().solveInPlace(r);
      }
      Scalar t1 = std::numeric_limits<Scalar>::infinity();
      int l = -1;
      for (int j = 0; j < q; ++j)
        if (r(j) > 0 && u(j) / r(j) < t1) {
          t1 = u(j) / r(j);
          l = j;
        }
      // zᵀn = ‖d_2‖²: zero when n lies in the span of the active rows
      Scalar t2 = std::numeric_limits<Scalar>::infinity();
      if (d.tail(n - q).norm() > s.rank_tolerance * d.norm()) t2 = -sval / z.dot(np);
      if (!std::isfinite(t1) && !std::isfinite(t2)) {
        res.status = LinearIneqStatus::infeasible;
        res.message = ::flexinv::detail::message("constraint row ", p, " cannot be satisfied together with the ", q,
                                                 " active rows: the constraints are inconsistent");
        done = true;
        break;
      }
      if (!std::isfinite(t2)) {  // partial step in the dual space only
        if (q > 0) u -= t1 * r;
        uplus += t1;
        is_active[static_cast<size_t>(act[static_cast<size_t>(l)])] = 0;
        drop_row(l);
        ++res.iterations;
        continue;
      }
      const Scalar t = std::min(t1, t2);
      x += t * z;
      if (q > 0) u -= t * r;
      uplus += t;
      if (t == t2) {  // full step: p joins the active set
        if (!add_row(np)) {
          res.status = LinearIneqStatus::dependent;
          res.message = ::flexinv::detail::message("constraint row ", p, " is numerically dependent on the ", q,
                                                   " active rows (rank tolerance ", s.rank_tolerance, ")");
          done = true;
          break;
        }
        act.push_back(p);
        side.push_back(sp_side);
        rows.push_back(np);
        u.conservativeResize(q);
        u(q - 1) = uplus;
        is_active[static_cast<size_t>(p)] = 1;
        ++res.iterations;
        break;
      }
      // partial step: drop l, p still violated
      is_active[static_cast<size_t>(act[static_cast<size_t>(l)])] = 0;
      drop_row(l);
      ++res.iterations;
      sval = np.dot(x) - bp;
      if (res.iterations >= max_it) {
        res.status = LinearIneqStatus::max_iterations;
        res.message = ::flexinv::detail::message("iteration cap ", max_it, " reached while adding row ", p);
        done = true;
        break;
      }
    }
  }
  res.x = x;
  res.active = act;
  res.active_side = side;
  res.multipliers = u.size() == q ? u : Vector<Scalar>::Zero(q);
  // independent checks from the rows themselves
  if (K > 0) {
    con.values(x, v);
    res.max_violation = -std::numeric_limits<Scalar>::infinity();
    for (Index k = 0; k < K; ++k)
      res.max_violation = std::max({res.max_violation, con.lower(k) - v(k), v(k) - con.upper(k)});
  }
  Vector<Scalar> st = G * x - g;
  for (int j = 0; j < q; ++j) st -= res.multipliers(j) * rows[static_cast<size_t>(j)];
  res.stationarity = st.size() ? st.cwiseAbs().maxCoeff() : Scalar(0);
  res.objective = Scalar(0.5) * x.dot(G * x) - g.dot(x);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace flexinv::opt
