#pragma once
/// \file opt/box_lsq.hpp
/// Box-constrained linear least squares  min ‖D f − b‖²  s.t.  lo ≤ f ≤ hi
/// (Jetto, Orsini & Romagnoli, eqs. (11)–(13) and (35)), by a bounded-variable
/// active-set method in the style of Stark & Parker's BVLS on the normal
/// equations S = DᵀD, g = Dᵀb, in range-space form: with S⁻¹ formed once, the
/// minimizer over the free unknowns for bound values β is x = S⁻¹g + S⁻¹E_B μ
/// with (S⁻¹)_BB μ = β − (S⁻¹g)_B, and μ = (Sx − g)_B, the gradient on the
/// bound unknowns, holds their multipliers. Each active-set change
/// up/down-dates the Cholesky factor of the small block (S⁻¹)_BB,
/// O(|B|² + n|B|), instead of a factor of the large free block. A
/// primal-dual active-set guess starts it, and a final corrected semi-normal
/// refinement step runs on D itself.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <limits>
#include <vector>

namespace flexinv::opt {

/// How a box-constrained least-squares solve ended.
enum class BoxLsqStatus {
  optimal,         ///< KKT conditions hold within Settings::kkt_tolerance
  max_iterations,  ///< iteration cap reached; x is feasible, KKT residual reported
};

/// Where each variable sits at the returned point.
enum class BoundState : std::int8_t { lower = -1, free = 0, upper = 1 };

/// Settings of solve_box_lsq; every default is documented beside it.
template <class Scalar = double>
struct BoxLsqSettings {
  /// Cap on active-set changes (one variable freed or bound = one iteration);
  /// 0 means 10 (n + 1).
  int max_iterations = 0;
  /// Optimality: projected-gradient KKT residual ≤ kkt_tolerance · scale with
  /// scale = max(‖Dᵀb‖∞, max_j ‖D e_j‖² · ‖f‖∞, tiny).
  Scalar kkt_tolerance = Scalar(1e-10);
  /// D is called rank deficient when a Cholesky pivot of DᵀD falls below
  /// rank_tolerance times its diagonal entry (about cond(D) > 1/sqrt(rank_tolerance)).
  Scalar rank_tolerance = Scalar(1e-14);
  /// Steps of corrected semi-normal refinement on D for the final free block
  /// (only when D itself is given); 1 restores QR-like accuracy.
  int refinement_steps = 1;
  /// Without a warm start, up to this many primal-dual active-set iterations
  /// (Hintermüller, Ito & Kunisch's semismooth Newton step on the box) guess
  /// the active set first; each costs one small Cholesky factorization of
  /// (S⁻¹)_BB and changes many bounds at once. The active-set method then
  /// starts from the guess and certifies (or corrects) it. 0 disables.
  int pdas_iterations = 50;
};

/// Outcome of solve_box_lsq.
template <class Scalar = double>
struct BoxLsqResult {
  Vector<Scalar> x;                 ///< the solution, always inside the box
  std::vector<BoundState> state;    ///< active set at x
  BoxLsqStatus status = BoxLsqStatus::optimal;
  int iterations = 0;               ///< active-set changes made
  int guess_iterations = 0;         ///< primal-dual iterations spent guessing the start (pdas_iterations)
  /// Max KKT violation in gradient units, w = Dᵀ(b − Dx): free |w_j|, at lower
  /// max(w_j, 0), at upper max(−w_j, 0) (projected gradient / complementarity).
  Scalar kkt_residual = 0;
  Scalar kkt_scale = 1;             ///< the scale the tolerance was applied to
  Scalar objective = 0;             ///< ‖D x − b‖²
  double wall_time_s = 0;           ///< wall time of the solve (factorization included)
};

/// Optional warm start: a point (projected onto the box) and/or an active set.
template <class Scalar = double>
struct BoxLsqWarmStart {
  Vector<Scalar> x;                ///< initial point (empty: unconstrained solution, clipped)
  std::vector<BoundState> state;   ///< initial active set (empty: from x)
};

namespace detail {

/// Cholesky factor L Lᵀ = G(F, F) of a principal block of G for an ordered
/// index list F, up/down-dated when an index enters or leaves F (O(|F|²) each).
/// The active-set method keeps it over G = S⁻¹ for the list of bound unknowns.
template <class Scalar>
class FreeCholesky {
 public:
  FreeCholesky(const Matrix<Scalar>& G, Scalar rank_tol) : G_(G), tol_(rank_tol), L_(G.rows(), G.rows()) {}

  const std::vector<int>& free() const { return F_; }
  int size() const { return static_cast<int>(F_.size()); }

  /// Full factorization of G(F,F); false when a pivot is too small.
  bool factor(const std::vector<int>& F) {
    F_ = F;
    const int k = size();
    for (int c = 0; c < k; ++c)
      for (int r = c; r < k; ++r) L_(r, c) = G_(F_[r], F_[c]);
    auto block = L_.topLeftCorner(k, k);
    Eigen::LLT<Eigen::Ref<Matrix<Scalar>>> llt(block);  // in place
    if (llt.info() != Eigen::Success) return false;
    for (int c = 0; c < k; ++c)
      if (!(L_(c, c) * L_(c, c) > tol_ * G_(F_[c], F_[c]))) return false;
    return true;
  }

  /// Appends variable j; false (and no change) when it would make the block singular.
  bool add(int j) {
    const int k = size();
    Vector<Scalar> l(k);
    for (int r = 0; r < k; ++r) l(r) = G_(F_[r], j);
    if (k > 0) L_.topLeftCorner(k, k).template triangularView<Eigen::Lower>().solveInPlace(l);
    const Scalar d2 = G_(j, j) - l.squaredNorm();
    if (!(d2 > tol_ * G_(j, j))) return false;
    L_.row(k).head(k) = l.transpose();
    L_(k, k) = std::sqrt(d2);
    F_.push_back(j);
    return true;
  }

  /// Removes the variable at position p of F (rank-one update of the trailing block).
  void remove(int p) {
    const int k = size();
    const int m = k - p - 1;  // trailing size
    Vector<Scalar> x = L_.col(p).segment(p + 1, m);
    // shift rows/cols p+1.. up/left by one
    for (int c = 0; c < k - 1; ++c) {
      const int src_c = c < p ? c : c + 1;
      for (int r = std::max(c, p); r < k - 1; ++r) L_(r, c) = L_(r + 1, src_c);
    }
    // rank-one update of the trailing m×m block starting at (p, p)
    for (int i = 0; i < m; ++i) {
      const int a = p + i;
      const Scalar Lii = L_(a, a);
      const Scalar r = std::sqrt(Lii * Lii + x(i) * x(i));  // no overflow: |x(i)| <= sqrt(G_jj)
      const Scalar c = r / Lii, s = x(i) / Lii;
      L_(a, a) = r;
      const int rest = m - i - 1;
      if (rest > 0) {
        auto col = L_.col(a).segment(a + 1, rest);
        auto xs = x.segment(i + 1, rest);
        col = (col + s * xs) / c;
        xs = c * xs - s * col;
      }
    }
    F_.erase(F_.begin() + p);
  }

  /// Solves G(F,F) z = rhs in place (rhs ordered like F).
  void solve(Vector<Scalar>& rhs) const {
    const int k = size();
    if (k == 0) return;
    L_.topLeftCorner(k, k).template triangularView<Eigen::Lower>().solveInPlace(rhs);
    L_.topLeftCorner(k, k).transpose().template triangularView<Eigen::Upper>().solveInPlace(rhs);
  }

 private:
  const Matrix<Scalar>& G_;
  Scalar tol_;
  Matrix<Scalar> L_;
  std::vector<int> F_;
};

template <class Scalar>
void check_bounds(const Vector<Scalar>& lo, const Vector<Scalar>& hi, Eigen::Index n) {
  ::flexinv::detail::require_size("lo", lo.size(), n, "one lower bound per unknown (use -inf for none)");
  ::flexinv::detail::require_size("hi", hi.size(), n, "one upper bound per unknown (use +inf for none)");
  for (Eigen::Index j = 0; j < n; ++j) {
    ::flexinv::detail::require(!std::isnan(lo(j)) && !std::isnan(hi(j)), "bounds of unknown ", j, " are NaN");
    ::flexinv::detail::require(lo(j) < std::numeric_limits<Scalar>::infinity() && hi(j) > -std::numeric_limits<Scalar>::infinity(),
            "bounds of unknown ", j, " exclude every finite value (lo = ", lo(j), ", hi = ", hi(j), ")");
    if (lo(j) > hi(j))
      throw Infeasible(::flexinv::detail::message("lo > hi for unknown ", j, " (lo = ", lo(j), ", hi = ", hi(j),
                               "): the box is empty; swap or widen the bounds"));
  }
}


/// Primal-dual active-set guess of the optimal bounds (see
/// BoxLsqSettings::pdas_iterations): from the unconstrained solution, binds
/// the unknowns outside the box, solves with them at their bounds, keeps bound
/// those whose multiplier has the right sign and binds the free ones that left
/// the box; stops when the set repeats. S is not an M-matrix here, so the
/// iteration may cycle (it stops at the first set seen before): then st is the
/// set with the fewest KKT violations seen.
/// Returns whether the set converged (it is then optimal).
template <class Scalar>
bool pdas_guess(const Matrix<Scalar>& Sinv, const Matrix<Scalar>& S, const Vector<Scalar>& xu,
                const Vector<Scalar>& lo, const Vector<Scalar>& hi, int iterations, std::vector<BoundState>& st,
                int& used) {
  using State = BoundState;
  const Eigen::Index n = Sinv.rows();
  st.assign(static_cast<size_t>(n), State::free);
  for (Eigen::Index j = 0; j < n; ++j)
    st[j] = (lo(j) == hi(j) || xu(j) <= lo(j)) ? State::lower : xu(j) >= hi(j) ? State::upper : State::free;
  std::vector<int> B;
  std::vector<State> best;
  std::vector<std::vector<State>> seen;
  int best_violations = static_cast<int>(n) + 1;
  Matrix<Scalar> H;
  Vector<Scalar> mu, z;
  used = 0;
  for (int it = 0; it < iterations; ++it) {
    ++used;
    B.clear();
    for (int j = 0; j < n; ++j)
      if (st[j] != State::free) B.push_back(j);
    const int k = static_cast<int>(B.size());
    H.resize(k, k);
    mu.resize(k);
    for (int c = 0; c < k; ++c) {
      for (int r = 0; r < k; ++r) H(r, c) = Sinv(B[r], B[c]);
      const int j = B[c];
      mu(c) = (st[j] == State::lower ? lo(j) : hi(j)) - xu(j);
    }
    Eigen::LLT<Matrix<Scalar>> llt(H);
    if (llt.info() != Eigen::Success) return false;
    llt.solveInPlace(mu);
    z = xu;
    for (int c = 0; c < k; ++c) z.noalias() += mu(c) * Sinv.col(B[c]);
    std::vector<State> next(st);
    for (int c = 0; c < k; ++c) {  // bound: keep if the multiplier (gradient) has the right sign
      const int j = B[c];
      if (lo(j) == hi(j)) continue;
      const Scalar trial = (st[j] == State::lower ? lo(j) : hi(j)) - mu(c) / S(j, j);
      next[j] = trial < lo(j) ? State::lower : trial > hi(j) ? State::upper : State::free;
    }
    for (int j = 0; j < n; ++j)
      if (st[j] == State::free) next[j] = z(j) < lo(j) ? State::lower : z(j) > hi(j) ? State::upper : State::free;
    int violations = 0;  // KKT violations of the current set
    for (int j = 0; j < n; ++j) violations += next[j] != st[j] ? 1 : 0;
    if (violations == 0) return true;
    if (violations < best_violations) {  // the set closest to optimal so far
      best_violations = violations;
      best = st;
    }
    seen.push_back(st);
    if (std::find(seen.begin(), seen.end(), next) != seen.end()) break;  // a cycle: stop guessing
    st.swap(next);
  }
  if (!best.empty()) st.swap(best);
  return false;
}

/// The range-space active-set method on min ½xᵀSx − gᵀx, lo ≤ x ≤ hi, given
/// Sinv = S⁻¹ and xu = S⁻¹g. chol (over Sinv) is left holding the factor of
/// (S⁻¹)_BB for the final bound list. Returns the iterations (active-set
/// changes). It stops when every multiplier has the right sign within
/// kkt_tolerance · max(gscale, gdiag ‖x‖∞), or at the iteration cap, or when a
/// bound cannot be added (the caller's KKT check reports either).
/// Without a warm start it starts from pdas_guess (guess_iterations: its count).
template <class Scalar>
int bvls_range_space(const Matrix<Scalar>& Sinv, const Matrix<Scalar>& S, const Vector<Scalar>& xu, const Vector<Scalar>& lo,
                     const Vector<Scalar>& hi, const BoxLsqSettings<Scalar>& settings,
                     const BoxLsqWarmStart<Scalar>& warm, Scalar gscale, Scalar gdiag, FreeCholesky<Scalar>& chol,
                     Vector<Scalar>& x, std::vector<BoundState>& st, int& guess_iterations) {
  using State = BoundState;
  const Eigen::Index n = Sinv.rows();
  const int max_it = settings.max_iterations > 0 ? settings.max_iterations : 10 * (static_cast<int>(n) + 1);
  if (warm.x.size() == n) {
    x = warm.x;
    ::flexinv::detail::require_all_finite("warm start x", x);
  } else {
    ::flexinv::detail::require(warm.x.size() == 0, "warm start x has size ", warm.x.size(), ", expected ", n, " or 0");
    x = xu;  // unconstrained solution (eq. (6))
  }
  x = x.cwiseMax(lo).cwiseMin(hi);
  std::vector<State> guess;
  const bool cold = warm.x.size() == 0 && warm.state.empty();
  guess_iterations = 0;
  if (cold && settings.pdas_iterations > 0)
    pdas_guess(Sinv, S, xu, lo, hi, settings.pdas_iterations, guess, guess_iterations);
  const std::vector<State>& start = cold ? guess : warm.state;
  st.assign(static_cast<size_t>(n), State::free);
  if (start.size() == static_cast<size_t>(n)) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const State w = start[static_cast<size_t>(j)];
      if (w == State::lower && std::isfinite(lo(j))) { x(j) = lo(j); st[j] = w; }
      else if (w == State::upper && std::isfinite(hi(j))) { x(j) = hi(j); st[j] = w; }
    }
  } else {
    for (Eigen::Index j = 0; j < n; ++j)
      st[j] = (x(j) <= lo(j)) ? State::lower : (x(j) >= hi(j)) ? State::upper : State::free;
  }
  for (Eigen::Index j = 0; j < n; ++j)
    if (lo(j) == hi(j)) st[j] = State::lower;  // fixed unknowns stay bound
  std::vector<int> B;
  for (int j = 0; j < n; ++j)
    if (st[j] != State::free) B.push_back(j);
  if (!chol.factor(B)) {  // (S⁻¹)_BB numerically singular: start from the fixed unknowns only
    B.clear();
    for (int j = 0; j < n; ++j) {
      if (lo(j) == hi(j)) B.push_back(j);
      else st[j] = State::free;
    }
    ::flexinv::detail::require(chol.factor(B), "D is rank deficient on the bound unknowns");
  }

  Vector<Scalar> mu, z(n);
  // minimizer over the free unknowns for the current bound list and values
  auto minimizer = [&]() {
    const auto& bl = chol.free();
    const int k = static_cast<int>(bl.size());
    mu.resize(k);
    for (int i = 0; i < k; ++i) mu(i) = x(bl[static_cast<size_t>(i)]) - xu(bl[static_cast<size_t>(i)]);
    chol.solve(mu);
    z = xu;
    for (int i = 0; i < k; ++i) z.noalias() += mu(i) * Sinv.col(bl[static_cast<size_t>(i)]);
  };
  int it = 0;
  bool stuck = false;
  auto inner = [&]() {
    while (true) {
      minimizer();
      Scalar alpha = 1;
      int hit = -1;
      for (int j = 0; j < n; ++j) {
        if (st[j] != State::free) continue;
        if (z(j) < lo(j) || z(j) > hi(j)) {
          const Scalar bound = z(j) < lo(j) ? lo(j) : hi(j);
          const Scalar a = (bound - x(j)) / (z(j) - x(j));
          if (a < alpha) { alpha = std::max(a, Scalar(0)); hit = j; }
        }
      }
      if (hit < 0) {  // reached the free minimizer
        for (int j = 0; j < n; ++j)
          if (st[j] == State::free) x(j) = z(j);
        return;
      }
      for (int j = 0; j < n; ++j) {
        if (st[j] != State::free) continue;
        x(j) += alpha * (z(j) - x(j));
        // bind every free variable at (or, by rounding, beyond) its bounds
        const bool at_lo = (j == hit && z(j) < lo(j)) || x(j) <= lo(j);
        const bool at_hi = (j == hit && z(j) > hi(j)) || x(j) >= hi(j);
        if (!(at_lo || at_hi)) continue;
        x(j) = at_lo ? lo(j) : hi(j);
        if (!chol.add(j)) {  // (S⁻¹)_BB would be singular: cannot bind j
          stuck = true;
          return;
        }
        st[static_cast<size_t>(j)] = at_lo ? State::lower : State::upper;
        ++it;
      }
      if (it >= max_it) return;
    }
  };

  std::vector<char> blocked(static_cast<size_t>(n), 0);
  inner();
  while (!stuck && it < max_it) {
    // multipliers of the bound unknowns: gradient_j = mu_j, w_j = -mu_j
    const Scalar tol = settings.kkt_tolerance *
                       std::max({gscale, gdiag * x.cwiseAbs().maxCoeff(), std::numeric_limits<Scalar>::min()});
    const auto& bl = chol.free();
    int p = -1;
    Scalar best = tol;
    for (size_t i = 0; i < bl.size(); ++i) {
      const int j = bl[i];
      if (lo(j) == hi(j) || blocked[static_cast<size_t>(j)]) continue;
      const Scalar v = st[static_cast<size_t>(j)] == State::lower ? -mu(static_cast<Eigen::Index>(i))
                                                                  : mu(static_cast<Eigen::Index>(i));
      if (v > best) { best = v; p = static_cast<int>(i); }
    }
    if (p < 0) break;
    const int t = bl[static_cast<size_t>(p)];
    const State prev = st[static_cast<size_t>(t)];
    const Scalar xt = x(t);
    chol.remove(p);
    st[static_cast<size_t>(t)] = State::free;
    ++it;
    inner();
    if (st[static_cast<size_t>(t)] == prev && x(t) == xt) {
      blocked[static_cast<size_t>(t)] = 1;  // freeing t made no progress: try the next one
    } else {
      std::fill(blocked.begin(), blocked.end(), 0);
    }
  }
  return it;
}

/// Projects a step δ onto the free unknowns in range-space form: δ ← δ + S⁻¹E_B ν
/// with (S⁻¹)_BB ν = −δ_B, so that δ_B = 0 and, for δ = S⁻¹h, δ_F = S_FF⁻¹ h_F.
template <class Scalar>
void project_to_free(const Matrix<Scalar>& Sinv, const FreeCholesky<Scalar>& chol, Vector<Scalar>& delta) {
  const auto& bl = chol.free();
  const int k = static_cast<int>(bl.size());
  if (k == 0) return;
  Vector<Scalar> nu(k);
  for (int i = 0; i < k; ++i) nu(i) = -delta(bl[static_cast<size_t>(i)]);
  chol.solve(nu);
  for (int i = 0; i < k; ++i) delta.noalias() += nu(i) * Sinv.col(bl[static_cast<size_t>(i)]);
  for (int j : bl) delta(j) = 0;
}

}  // namespace detail

/// The residual of a least-squares problem given as an operator: for x it sets
/// h = Dᵀ(b − D x) and returns ‖b − D x‖². Lets structured problems (a design
/// matrix never formed densely) refine and report on D itself.
template <class Scalar = double>
using LsqResidual = std::function<Scalar(const Vector<Scalar>& x, Vector<Scalar>& h)>;

/// Box-constrained least squares from the normal equations G = DᵀD, in which
/// some unknowns may never be bounded (here: the control points of the
/// reference r_t): those are eliminated once by a Schur complement of G, so each
/// solve runs the active-set method on the bounded unknowns only, then recovers
/// the others and refines the whole free block on D. Built once per D (the
/// Schur complement S, its Cholesky factor and S⁻¹); solve() for any g = Dᵀb and
/// any bounds on the bounded unknowns (set-point switching re-solves this way).
/// With no always-free unknowns it is the plain solver (solve_box_lsq_normal).
/// Invariant: G symmetric positive definite.
template <class Scalar = double>
class BoxLsqSchur {
 public:
  /// G = DᵀD and the unknowns that are always unbounded (always_free[j] != 0).
  /// Throws InvalidArgument when G is singular (D rank deficient).
  BoxLsqSchur(Matrix<Scalar> G, const std::vector<char>& always_free, Scalar rank_tolerance = Scalar(1e-14))
      : G_(std::move(G)), tol_(rank_tolerance) {
    const Eigen::Index n = G_.rows();
    ::flexinv::detail::require<DimensionError>(G_.cols() == n, "G must be square (got ", G_.rows(), "x", G_.cols(), ")");
    ::flexinv::detail::require_size("always_free", static_cast<long>(always_free.size()), n, "one flag per unknown");
    ::flexinv::detail::require_all_finite("G (D^T D)", G_);
    for (int j = 0; j < n; ++j) {
      ::flexinv::detail::require(G_(j, j) > 0, "D is rank deficient: column ", j,
                                 " is zero; remove that unknown or fix its bounds (lo = hi)");
      (always_free[static_cast<size_t>(j)] ? U_ : B_).push_back(j);
    }
    const Eigen::Index nu = static_cast<Eigen::Index>(U_.size()), nb = static_cast<Eigen::Index>(B_.size());
    Matrix<Scalar> Guu(nu, nu), Gub(nu, nb);
    S_.resize(nb, nb);
    for (Eigen::Index c = 0; c < nu; ++c)
      for (Eigen::Index r = 0; r < nu; ++r) Guu(r, c) = G_(U_[r], U_[c]);
    for (Eigen::Index c = 0; c < nb; ++c)
      for (Eigen::Index r = 0; r < nu; ++r) Gub(r, c) = G_(U_[r], B_[c]);
    for (Eigen::Index c = 0; c < nb; ++c)
      for (Eigen::Index r = 0; r < nb; ++r) S_(r, c) = G_(B_[r], B_[c]);
    auto pivots_ok = [&](const Matrix<Scalar>& L, const Matrix<Scalar>& A) {
      for (Eigen::Index j = 0; j < L.rows(); ++j)
        if (!(L(j, j) * L(j, j) > tol_ * A(j, j))) return false;
      return true;
    };
    const std::string rank_message = ::flexinv::detail::message(
        "D is rank deficient (a Cholesky pivot of D^T D is below rank_tolerance = ", tol_,
        " of its diagonal): the least-squares solution is not unique; remove dependent columns or add regularization");
    if (nu > 0) {
      Eigen::LLT<Matrix<Scalar>> llt(Guu);
      if (llt.info() == Eigen::Success) Luu_ = llt.matrixL();
      if (llt.info() != Eigen::Success || !pivots_ok(Luu_, Guu)) throw InvalidArgument(rank_message);
      if (nb > 0) {  // (Eigen's triangular solve does not accept zero right-hand sides)
        Luu_.template triangularView<Eigen::Lower>().solveInPlace(Gub);  // W = L⁻¹ G_UB
        S_.template selfadjointView<Eigen::Lower>().rankUpdate(Gub.transpose(), Scalar(-1));  // S = G_BB − WᵀW
        S_.template triangularView<Eigen::StrictlyUpper>() = S_.transpose();
      }
      W_ = std::move(Gub);
    } else {
      Luu_.resize(0, 0);
      W_ = Matrix<Scalar>::Zero(0, nb);
    }
    if (nb > 0) {
      Eigen::LLT<Matrix<Scalar>> llt(S_);
      if (llt.info() == Eigen::Success) Ls_ = llt.matrixL();
      if (llt.info() != Eigen::Success || !pivots_ok(Ls_, S_)) throw InvalidArgument(rank_message);
      // S⁻¹ = L⁻ᵀ L⁻¹
      Matrix<Scalar> Linv = Matrix<Scalar>::Identity(nb, nb);
      Ls_.template triangularView<Eigen::Lower>().solveInPlace(Linv);
      Sinv_.setZero(nb, nb);
      Sinv_.template selfadjointView<Eigen::Lower>().rankUpdate(Linv.transpose());
      Sinv_.template triangularView<Eigen::StrictlyUpper>() = Sinv_.transpose();
    }
  }

  /// Number of unknowns.
  Eigen::Index size() const { return G_.rows(); }
  /// G = DᵀD as given.
  const Matrix<Scalar>& gram() const { return G_; }

  /// Solves with g = Dᵀb, btb = bᵀb; lo/hi must be ±inf on the always-free
  /// unknowns. D and b (may be null) enable the refinement and the objective
  /// from the residual. Same errors as solve_box_lsq_normal.
  BoxLsqResult<Scalar> solve(const Vector<Scalar>& g, Scalar btb, const Vector<Scalar>& lo, const Vector<Scalar>& hi,
                             const BoxLsqSettings<Scalar>& settings, const BoxLsqWarmStart<Scalar>& warm,
                             const Matrix<Scalar>* D, const Vector<Scalar>* b) const {
    LsqResidual<Scalar> residual;
    if (D != nullptr && b != nullptr) {
      ::flexinv::detail::require<DimensionError>(D->cols() == size() && b->size() == D->rows(),
                                                 "D must have ", size(), " columns and b one entry per row of D");
      residual = [D, b](const Vector<Scalar>& x, Vector<Scalar>& h) {
        const Vector<Scalar> r = *b - *D * x;
        h.noalias() = D->transpose() * r;
        return r.squaredNorm();
      };
    }
    return solve(g, btb, lo, hi, settings, warm, residual);
  }

  /// As above with the residual of the problem as an operator (may be empty:
  /// no refinement, objective and KKT residual from the normal equations).
  BoxLsqResult<Scalar> solve(const Vector<Scalar>& g, Scalar btb, const Vector<Scalar>& lo, const Vector<Scalar>& hi,
                             const BoxLsqSettings<Scalar>& settings = {}, const BoxLsqWarmStart<Scalar>& warm = {},
                             const LsqResidual<Scalar>& residual = {}) const {
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::Index n = G_.rows(), nu = static_cast<Eigen::Index>(U_.size()),
                       nb = static_cast<Eigen::Index>(B_.size());
    ::flexinv::detail::require_size("g", g.size(), n, "g = D^T b has one entry per unknown");
    ::flexinv::detail::require_all_finite("g (D^T b)", g);
    detail::check_bounds(lo, hi, n);
    ::flexinv::detail::require(settings.kkt_tolerance > 0, "kkt_tolerance must be > 0 (got ", settings.kkt_tolerance, ")");
    for (int j : U_)
      ::flexinv::detail::require(std::isinf(lo(j)) && std::isinf(hi(j)), "unknown ", j,
                                 " was declared always free but has bounds [", lo(j), ", ", hi(j), "]");
    Vector<Scalar> gu(nu), gb(nb), lob(nb), hib(nb);
    for (Eigen::Index i = 0; i < nu; ++i) gu(i) = g(U_[i]);
    for (Eigen::Index i = 0; i < nb; ++i) {
      gb(i) = g(B_[i]);
      lob(i) = lo(B_[i]);
      hib(i) = hi(B_[i]);
    }
    // reduced problem on the bounded unknowns: min ½ xᵀ S x − g̃ᵀ x
    auto reduce = [&](const Vector<Scalar>& hu, const Vector<Scalar>& hb, Vector<Scalar>& vu) {
      vu = nu > 0 ? Vector<Scalar>(Luu_.template triangularView<Eigen::Lower>().solve(hu)) : Vector<Scalar>(0);
      return Vector<Scalar>(hb - W_.transpose() * vu);
    };
    auto solve_S = [&](Vector<Scalar> r) {  // S⁻¹ r by the Cholesky factor (more accurate than Sinv · r)
      Ls_.template triangularView<Eigen::Lower>().solveInPlace(r);
      Ls_.transpose().template triangularView<Eigen::Upper>().solveInPlace(r);
      return r;
    };
    auto recover_u = [&](const Vector<Scalar>& vv, const Vector<Scalar>& xb_part) {  // x_U = L⁻ᵀ (v − W x_B)
      Vector<Scalar> t = vv - W_ * xb_part;
      Luu_.transpose().template triangularView<Eigen::Upper>().solveInPlace(t);
      return t;
    };
    Vector<Scalar> v;
    const Vector<Scalar> gt = reduce(gu, gb, v);
    BoxLsqWarmStart<Scalar> wb;
    if (warm.x.size() == n) {
      wb.x.resize(nb);
      for (Eigen::Index i = 0; i < nb; ++i) wb.x(i) = warm.x(B_[i]);
    }
    if (warm.state.size() == static_cast<size_t>(n))
      for (Eigen::Index i = 0; i < nb; ++i) wb.state.push_back(warm.state[static_cast<size_t>(B_[i])]);
    detail::FreeCholesky<Scalar> chol(Sinv_, tol_);
    Vector<Scalar> xb(nb);
    std::vector<BoundState> stb;
    int iterations = 0, guess_iterations = 0;
    if (nb > 0) {
      const Scalar gscale = gt.cwiseAbs().maxCoeff(), gdiag = S_.diagonal().maxCoeff();
      iterations = detail::bvls_range_space<Scalar>(Sinv_, S_, solve_S(gt), lob, hib, settings, wb, gscale, gdiag, chol,
                                                    xb, stb, guess_iterations);
    }
    Vector<Scalar> x(n);
    for (Eigen::Index i = 0; i < nb; ++i) x(B_[i]) = xb(i);
    if (nu > 0) {
      const Vector<Scalar> xu = recover_u(v, xb);
      for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) = xu(i);
    }
    BoxLsqResult<Scalar> res;
    Vector<Scalar> h;
    if (residual) {
      // corrected semi-normal refinement: one Newton step on the free unknowns, on D itself
      for (int step = 0; step < settings.refinement_steps; ++step) {
        residual(x, h);  // h = Dᵀ(b − D x)
        ::flexinv::detail::require_size("residual h", h.size(), n, "the residual operator must return D^T (b - D x)");
        Vector<Scalar> hu(nu), hb(nb), vu;
        for (Eigen::Index i = 0; i < nu; ++i) hu(i) = h(U_[i]);
        for (Eigen::Index i = 0; i < nb; ++i) hb(i) = h(B_[i]);
        const Vector<Scalar> ht = reduce(hu, hb, vu);
        Vector<Scalar> db = nb > 0 ? solve_S(ht) : Vector<Scalar>(0);
        if (nb > 0) detail::project_to_free(Sinv_, chol, db);
        for (Eigen::Index i = 0; i < nb; ++i) x(B_[i]) = std::min(std::max(x(B_[i]) + db(i), lob(i)), hib(i));
        if (nu > 0) {
          const Vector<Scalar> du = recover_u(vu, db);
          for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) += du(i);
        }
      }
      res.objective = residual(x, h);  // and h = −gradient, evaluated on D itself
    } else {
      h = g - G_ * x;
      res.objective = std::max(Scalar(0), x.dot(G_ * x) - 2 * g.dot(x) + btb);
    }
    res.state.assign(static_cast<size_t>(n), BoundState::free);
    for (Eigen::Index i = 0; i < nb; ++i) res.state[static_cast<size_t>(B_[i])] = stb[static_cast<size_t>(i)];
    Scalar r = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (lo(j) == hi(j)) continue;
      const auto stj = res.state[static_cast<size_t>(j)];
      r = std::max(r, stj == BoundState::free ? std::abs(h(j)) : stj == BoundState::lower ? std::max(h(j), Scalar(0))
                                                                                          : std::max(-h(j), Scalar(0)));
    }
    res.kkt_residual = r;
    res.kkt_scale = std::max({g.cwiseAbs().maxCoeff(), G_.diagonal().maxCoeff() * x.cwiseAbs().maxCoeff(),
                              std::numeric_limits<Scalar>::min()});
    res.status = (r <= settings.kkt_tolerance * res.kkt_scale) ? BoxLsqStatus::optimal : BoxLsqStatus::max_iterations;
    res.iterations = iterations;
    res.guess_iterations = guess_iterations;
    res.x = std::move(x);
    res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }

 private:
  Matrix<Scalar> G_, Luu_, W_, S_, Ls_, Sinv_;
  std::vector<int> U_, B_;
  Scalar tol_;
};

/// Solves min ‖D f − b‖² s.t. lo ≤ f ≤ hi from the normal equations G = DᵀD,
/// g = Dᵀb, btb = bᵀb. If D and b are passed too (may be null), the final free
/// block is refined on D (corrected semi-normal equations) and the objective is
/// evaluated from the residual. Throws InvalidArgument when D is rank deficient,
/// Infeasible when lo > hi somewhere, DimensionError on sizes.
template <class Scalar = double>
BoxLsqResult<Scalar> solve_box_lsq_normal(const Matrix<Scalar>& G, const Vector<Scalar>& g, Scalar btb,
                                          const Vector<Scalar>& lo, const Vector<Scalar>& hi,
                                          const BoxLsqSettings<Scalar>& settings = {},
                                          const BoxLsqWarmStart<Scalar>& warm = {},
                                          const Matrix<Scalar>* D = nullptr,
                                          const Vector<Scalar>* b = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  ::flexinv::detail::require<DimensionError>(G.cols() == G.rows(), "G must be square (got ", G.rows(), "x", G.cols(), ")");
  ::flexinv::detail::require_size("g", g.size(), G.rows(), "g = D^T b has one entry per unknown");
  detail::check_bounds(lo, hi, G.rows());
  const BoxLsqSchur<Scalar> solver(G, std::vector<char>(static_cast<size_t>(G.rows()), 0), settings.rank_tolerance);
  auto res = solver.solve(g, btb, lo, hi, settings, warm, D, b);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

/// Solves min ‖D f − b‖² s.t. lo ≤ f ≤ hi (entries may be ±inf). Forms the
/// normal equations, runs the active-set method and refines on D. Exact (to
/// rounding) on the unconstrained problem, eq. (6) of Jetto, Orsini & Romagnoli.
template <class Scalar = double>
BoxLsqResult<Scalar> solve_box_lsq(const Matrix<Scalar>& D, const Vector<Scalar>& b, const Vector<Scalar>& lo,
                                   const Vector<Scalar>& hi, const BoxLsqSettings<Scalar>& settings = {},
                                   const BoxLsqWarmStart<Scalar>& warm = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  ::flexinv::detail::require_size("b", b.size(), D.rows(), "one entry per row of D");
  ::flexinv::detail::require(D.rows() >= D.cols(), "D has fewer rows (", D.rows(), ") than unknowns (", D.cols(),
                             "): it is rank deficient; add rows or remove unknowns");
  ::flexinv::detail::require_all_finite("D", D);
  ::flexinv::detail::require_all_finite("b", b);
  const Eigen::Index n = D.cols();
  Matrix<Scalar> G = Matrix<Scalar>::Zero(n, n);
  G.template selfadjointView<Eigen::Lower>().rankUpdate(D.transpose());
  G.template triangularView<Eigen::StrictlyUpper>() = G.transpose();
  const Vector<Scalar> g = D.transpose() * b;
  auto res = solve_box_lsq_normal<Scalar>(G, g, b.squaredNorm(), lo, hi, settings, warm, &D, &b);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace flexinv::opt
