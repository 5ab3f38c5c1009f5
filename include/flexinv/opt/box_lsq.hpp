#pragma once
/// \file opt/box_lsq.hpp
/// Box-constrained linear least squares  min ‖D f − b‖²  s.t.  lo ≤ f ≤ hi
/// (Jetto, Orsini & Romagnoli, eqs. (11)–(13) and (35)) on the normal
/// equations S = DᵀD, g = Dᵀb, in range-space form (opt/detail/box_active_set.hpp):
/// with S⁻¹ formed once, the minimizer over the free unknowns for bound values
/// β is x = S⁻¹g + S⁻¹E_B μ with (S⁻¹)_BB μ = β − (S⁻¹g)_B, and μ, the
/// gradient on the bound unknowns, holds their multipliers. A dual active-set
/// method (Goldfarb & Idnani) finds the active set; a bounded-variable active-set method in the style of
/// Stark & Parker's BVLS certifies or corrects it one change at a time; a
/// corrected semi-normal refinement step runs on D itself. Unknowns with no
/// finite bound are eliminated first by a Schur complement of DᵀD.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/opt/detail/box_active_set.hpp"
#include "flexinv/opt/detail/range_cholesky.hpp"
#include "flexinv/opt/detail/symmetry.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

namespace flexinv::opt {

/// How a box-constrained least-squares solve ended. Every status but optimal
/// comes with a feasible x (inside the box), its KKT residual and a message.
enum class BoxLsqStatus {
  optimal,              ///< KKT conditions hold within Settings::kkt_tolerance
  max_iterations,       ///< the active-set method reached its iteration cap (Settings::max_iterations)
  stuck_factorization,  ///< a bound could not be added: (S⁻¹)_BB numerically singular (pivot below rank_tolerance)
  rank_deficient,       ///< D is rank deficient (Settings::allow_rank_deficient): x is one minimizer, not unique
  cycling,              ///< the active set repeats: freeing a wrong-sign bound rebinds it (multipliers at rounding level)
  refinement_clipped,   ///< the refinement on D moved free unknowns out of the box; clipped, KKT fails there
  inaccurate,           ///< the normal equations are satisfied but the KKT residual on D is not: D too ill-conditioned
};

/// The status as a word ("optimal", "max_iterations", ...), for summaries.
inline const char* to_string(BoxLsqStatus s) {
  switch (s) {
    case BoxLsqStatus::optimal: return "optimal";
    case BoxLsqStatus::max_iterations: return "max_iterations";
    case BoxLsqStatus::stuck_factorization: return "stuck_factorization";
    case BoxLsqStatus::rank_deficient: return "rank_deficient";
    case BoxLsqStatus::cycling: return "cycling";
    case BoxLsqStatus::refinement_clipped: return "refinement_clipped";
    case BoxLsqStatus::inaccurate: return "inaccurate";
  }
  return "unknown";
}

/// Settings of solve_box_lsq; every default is documented beside it.
template <class Scalar = double>
struct BoxLsqSettings {
  /// Cap on single active-set changes of the certifying BVLS method (one
  /// variable freed or bound = one iteration); 0 means 10 (n + 1).
  int max_iterations = 0;
  /// Optimality: projected-gradient KKT residual ≤ kkt_tolerance · scale with
  /// scale = max(‖Dᵀb‖∞, max_j ‖D e_j‖² · ‖f‖∞, tiny). Must be finite and > 0.
  Scalar kkt_tolerance = Scalar(1e-10);
  /// D is called rank deficient when a Cholesky pivot of DᵀD falls below
  /// rank_tolerance times its diagonal entry (about cond(D) > 1/sqrt(rank_tolerance));
  /// the same test on (S⁻¹)_BB stops the active-set methods (stuck_factorization).
  /// In (0, 1).
  Scalar rank_tolerance = Scalar(1e-14);
  /// Steps of corrected semi-normal refinement on D for the final free block
  /// (only when D itself is given); 1 restores QR-like accuracy. ≥ 0.
  int refinement_steps = 1;
  /// Without a warm start, up to this many steps of the dual active-set
  /// method (Goldfarb & Idnani; one bound added or dropped per step, about as
  /// many steps as bounds active at the optimum, no cycling) find the active
  /// set first; the BVLS method then starts from it and certifies (or
  /// corrects) it. 0 disables (BVLS alone from the clipped unconstrained
  /// solution). The method is finite: the cap only guards rounding loops. ≥ 0.
  /// (The name is kept from the primal-dual active-set guess it replaces.)
  int pdas_iterations = 100000;
  /// What a rank-deficient D does in solve_box_lsq / solve_box_lsq_normal:
  /// false (default) throws InvalidArgument; true solves with DᵀD + δ diag(DᵀD),
  /// δ = 100 rank_tolerance, and returns status rank_deficient: x is one
  /// minimizer within the KKT residual reported, the objective is the minimum,
  /// x itself is not unique.
  bool allow_rank_deficient = false;
};

/// Outcome of solve_box_lsq.
template <class Scalar = double>
struct BoxLsqResult {
  Vector<Scalar> x;                 ///< the solution, always inside the box
  std::vector<BoundState> state;    ///< active set at x
  using Status = BoxLsqStatus;
  Status status = Status::optimal;
  std::string message;              ///< what happened, in words (which unknown, which figure, what to do)
  /// True when status is optimal.
  bool ok() const { return status == Status::optimal; }
  int iterations = 0;               ///< single active-set changes of the certifying method (BVLS)
  int guess_iterations = 0;         ///< dual active-set steps spent finding the active set (pdas_iterations)
  int refinement_clipped = 0;       ///< unknowns the refinement on D pushed out of the box (clipped back)
  /// Max KKT violation in gradient units, w = Dᵀ(b − Dx): free |w_j|, at lower
  /// max(w_j, 0), at upper max(−w_j, 0) (projected gradient / complementarity).
  Scalar kkt_residual = 0;
  Scalar kkt_scale = 1;             ///< the scale the tolerance was applied to
  Scalar objective = 0;             ///< ‖D x − b‖²
  double wall_time_s = 0;           ///< wall time of the solve (factorization included)
};

/// Optional warm start: a point (projected onto the box) and/or an active set.
/// Each is empty or has one entry per unknown (else DimensionError).
template <class Scalar = double>
struct BoxLsqWarmStart {
  Vector<Scalar> x;                ///< initial point (empty: unconstrained solution, clipped)
  std::vector<BoundState> state;   ///< initial active set (empty: from x)
};

namespace detail {

/// Settings checked once, with the field named in the message.
template <class Scalar>
void check_settings(const BoxLsqSettings<Scalar>& s) {
  using ::flexinv::detail::require;
  require(std::isfinite(s.kkt_tolerance) && s.kkt_tolerance > 0, "BoxLsqSettings::kkt_tolerance must be finite and > 0 (got ",
          s.kkt_tolerance, ")");
  require(s.rank_tolerance > 0 && s.rank_tolerance < 1, "BoxLsqSettings::rank_tolerance must be in (0, 1) (got ",
          s.rank_tolerance, ")");
  require(s.max_iterations >= 0, "BoxLsqSettings::max_iterations must be >= 0 (got ", s.max_iterations,
          "); 0 means 10 (n + 1)");
  require(s.refinement_steps >= 0, "BoxLsqSettings::refinement_steps must be >= 0 (got ", s.refinement_steps, ")");
  require(s.pdas_iterations >= 0, "BoxLsqSettings::pdas_iterations must be >= 0 (got ", s.pdas_iterations,
          "); 0 disables the dual active-set start");
}


/// In-place inverse of the lower triangle of L (recursive blocks, ≈ n³/3
/// flops, against n³ for a triangular solve with the identity).
template <class Scalar>
void invert_lower(Eigen::Ref<Matrix<Scalar>> L) {
  const Eigen::Index n = L.rows();
  if (n <= 48) {
    Matrix<Scalar> I = Matrix<Scalar>::Identity(n, n);
    L.template triangularView<Eigen::Lower>().solveInPlace(I);
    L.template triangularView<Eigen::Lower>() = I;
    return;
  }
  const Eigen::Index h = n / 2, r = n - h;
  invert_lower<Scalar>(L.topLeftCorner(h, h));
  invert_lower<Scalar>(L.bottomRightCorner(r, r));
  // [A 0; B C]⁻¹ = [A⁻¹ 0; −C⁻¹ B A⁻¹  C⁻¹]
  Matrix<Scalar> BA = L.bottomLeftCorner(r, h) * L.topLeftCorner(h, h).template triangularView<Eigen::Lower>();
  L.bottomLeftCorner(r, h).noalias() = -(L.bottomRightCorner(r, r).template triangularView<Eigen::Lower>() * BA);
}

/// The lower triangle of X = Mᵀ M for lower-triangular M (recursive blocks,
/// ≈ n³/3 flops, against n³ for a product that ignores the zeros).
template <class Scalar>
void lower_gram_of_lower(const Eigen::Ref<const Matrix<Scalar>>& M, Eigen::Ref<Matrix<Scalar>> X) {
  const Eigen::Index n = M.rows();
  if (n <= 48) {
    const Matrix<Scalar> T = M.template triangularView<Eigen::Lower>();
    X.template triangularView<Eigen::Lower>() = T.transpose() * T;
    return;
  }
  const Eigen::Index h = n / 2, r = n - h;
  // [A 0; B C]ᵀ[A 0; B C] = [AᵀA + BᵀB, BᵀC; CᵀB, CᵀC]
  lower_gram_of_lower<Scalar>(M.topLeftCorner(h, h), X.topLeftCorner(h, h));
  X.topLeftCorner(h, h).template selfadjointView<Eigen::Lower>().rankUpdate(M.bottomLeftCorner(r, h).transpose());
  X.bottomLeftCorner(r, h).noalias() =
      M.bottomRightCorner(r, r).template triangularView<Eigen::Lower>().transpose() * M.bottomLeftCorner(r, h);
  lower_gram_of_lower<Scalar>(M.bottomRightCorner(r, r), X.bottomRightCorner(r, r));
}


/// Block width of the profile-aware products below (columns per GEMM panel).
inline constexpr Eigen::Index kProfileBlock = 48;

/// In-place X = L⁻¹ B for lower-triangular L when column c of B is zero above
/// row r0[c] and r0 is non-decreasing (a "profile"): rows above r0[c] of the
/// solution are zero too, so each panel of columns is solved on the trailing
/// block L(r, r) only. ≈ Σ_c (n − r0[c])² flops instead of n² per column.
template <class Scalar>
void lower_solve_profile(const Matrix<Scalar>& L, Eigen::Ref<Matrix<Scalar>> B, const std::vector<Eigen::Index>& r0) {
  const Eigen::Index n = L.rows(), nc = B.cols();
  for (Eigen::Index c0 = 0; c0 < nc; c0 += kProfileBlock) {
    const Eigen::Index w = std::min(kProfileBlock, nc - c0), r = std::min(r0[static_cast<size_t>(c0)], n);
    if (r < n)
      L.bottomRightCorner(n - r, n - r).template triangularView<Eigen::Lower>().solveInPlace(
          B.block(r, c0, n - r, w));
  }
}

/// S −= WᵀW (the full symmetric result) when column c of W is zero above row
/// r0[c], r0 non-decreasing: panel A of columns meets the earlier columns only
/// in rows ≥ r0[first of A]. ≈ Σ_c (n − r0[c]) c flops instead of n c.
template <class Scalar>
void subtract_gram_profile(Eigen::Ref<Matrix<Scalar>> S, const Matrix<Scalar>& W, const std::vector<Eigen::Index>& r0) {
  const Eigen::Index n = W.rows(), nc = W.cols();
  for (Eigen::Index c0 = 0; c0 < nc; c0 += kProfileBlock) {
    const Eigen::Index w = std::min(kProfileBlock, nc - c0), r = std::min(r0[static_cast<size_t>(c0)], n);
    if (r < n)  // rows c0..c0+w of S, columns 0..c0+w (the lower part and the diagonal panel)
      S.block(c0, 0, w, c0 + w).noalias() -= W.block(r, c0, n - r, w).transpose() * W.block(r, 0, n - r, c0 + w);
  }
  S.template triangularView<Eigen::StrictlyUpper>() = S.transpose();
}

}  // namespace detail

/// The residual of a least-squares problem given as an operator: for x it sets
/// h = Dᵀ(b − D x) and returns ‖b − D x‖². Lets structured problems (a design
/// matrix never formed densely) refine and report on D itself.
template <class Scalar = double>
using LsqResidual = std::function<Scalar(const Vector<Scalar>& x, Vector<Scalar>& h)>;

/// What BoxLsqSchur needs of G = DᵀD when the caller factors it by its
/// structure instead (the pseudo-inversion's time stages,
/// inversion/detail/pseudo_stages.hpp): G is then neither formed nor factored
/// densely. B: the unknowns not always free, in increasing order of index.
template <class Scalar = double>
struct SchurOperators {
  Vector<Scalar> gram_diagonal;  ///< G's diagonal (all > 0)
  Matrix<Scalar> Sinv;           ///< S⁻¹ = (G⁻¹)_BB
  /// G⁻¹ h (h and the result: one entry per unknown)
  std::function<Vector<Scalar>(const Vector<Scalar>&)> solve;
  /// G v
  std::function<Vector<Scalar>(const Vector<Scalar>&)> multiply;
  /// For the unknowns F with fixed[j] == 0: a solver of G_FF y_F = h_F (the
  /// result zero off F), or an empty function when G_FF is numerically singular.
  /// The final Newton steps on the free unknowns use it (no range-space projection).
  std::function<std::function<Vector<Scalar>(const Vector<Scalar>&)>(const std::vector<char>& fixed)> factor_free;
};

/// Box-constrained least squares from the normal equations G = DᵀD, in which
/// some unknowns may never be bounded (here: the control points of the
/// reference r_t): those are eliminated once by a Schur complement of G, so each
/// solve runs the active-set methods on the bounded unknowns only, then recovers
/// the others and refines the whole free block on D. Built once per D (the
/// Schur complement S, its Cholesky factor and S⁻¹); solve() for any g = Dᵀb and
/// any bounds on the bounded unknowns (set-point switching re-solves this way).
/// Invariant: G symmetric positive definite.
template <class Scalar = double>
class BoxLsqSchur {
 public:
  /// G = DᵀD and the unknowns that are always unbounded (always_free[j] != 0).
  /// Throws DimensionError when G is empty or not square, InvalidArgument when
  /// G has a non-finite entry, is not symmetric (within
  /// detail::gram_symmetry_tolerance, 1e-10 relative) or is singular (D rank
  /// deficient: a pivot below rank_tolerance, in (0, 1), times its diagonal).
  BoxLsqSchur(Matrix<Scalar> G, const std::vector<char>& always_free, Scalar rank_tolerance = Scalar(1e-14))
      : G_(std::move(G)), n_(G_.rows()), tol_(rank_tolerance) {
    const Eigen::Index n = G_.rows();
    ::flexinv::detail::require<DimensionError>(G_.cols() == n, "G must be square (got ", G_.rows(), "x", G_.cols(), ")");
    ::flexinv::detail::require<DimensionError>(n > 0, "G is 0x0: the problem has no unknowns; pass D with at least one column");
    ::flexinv::detail::require_size("always_free", static_cast<long>(always_free.size()), n, "one flag per unknown");
    ::flexinv::detail::require(rank_tolerance > 0 && rank_tolerance < 1, "rank_tolerance must be in (0, 1) (got ",
                               rank_tolerance, ")");
    if (!G_.allFinite()) ::flexinv::detail::require_all_finite("G (D^T D)", G_);  // names the entry
    detail::check_symmetric("G (D^T D)", G_);
    for (int j = 0; j < n; ++j) {
      ::flexinv::detail::require(G_(j, j) > 0, "D is rank deficient: column ", j, " is zero (G(", j, ",", j, ") = ",
                                 G_(j, j), "); remove that unknown");
      (always_free[static_cast<size_t>(j)] ? U_ : B_).push_back(j);
    }
    Gdiag_ = G_.diagonal();
    const Eigen::Index nu = static_cast<Eigen::Index>(U_.size()), nb = static_cast<Eigen::Index>(B_.size());
    // Profile of G_UB: column c is zero outside the rows [first, last] of U. When
    // the always-free unknowns are causal responses (a later unknown meets only
    // later bounded ones, as the reference points of the pseudo-inversion), the
    // reversed order of U puts every column's zeros on top, and W = L⁻¹G_UB keeps
    // them: W and S = G_BB − WᵀW then cost ≈ n³/3 instead of n³ each. Which order
    // of U is cheaper is decided from the zeros themselves (a dense G_UB keeps U).
    std::vector<Eigen::Index> first(static_cast<size_t>(nb), nu), last(static_cast<size_t>(nb), -1);
    for (Eigen::Index c = 0; c < nb; ++c) {  // scans from both ends, stops at the first nonzero
      Eigen::Index r = 0;
      while (r < nu && G_(U_[r], B_[c]) == 0) ++r;
      if (r == nu) continue;  // an all-zero column: first = nu, last = -1
      first[static_cast<size_t>(c)] = r;
      r = nu - 1;
      while (G_(U_[r], B_[c]) == 0) --r;
      last[static_cast<size_t>(c)] = r;
    }
    double cost_fwd = 0, cost_rev = 0;
    for (Eigen::Index c = 0; c < nb; ++c) {
      const double kf = double(nu - first[static_cast<size_t>(c)]), kr = double(last[static_cast<size_t>(c)] + 1);
      cost_fwd += kf * kf;
      cost_rev += kr * kr;
    }
    if (cost_rev < cost_fwd) std::reverse(U_.begin(), U_.end());
    // r0[c]: first nonzero row of column c in the order of U; the columns are
    // visited by increasing r0 (perm), S is assembled back in the order of B.
    std::vector<Eigen::Index> r0(static_cast<size_t>(nb));
    for (Eigen::Index c = 0; c < nb; ++c)
      r0[static_cast<size_t>(c)] = cost_rev < cost_fwd ? nu - 1 - last[static_cast<size_t>(c)] : first[static_cast<size_t>(c)];
    std::vector<Eigen::Index> perm(static_cast<size_t>(nb));
    std::iota(perm.begin(), perm.end(), Eigen::Index(0));
    std::stable_sort(perm.begin(), perm.end(),
                     [&](Eigen::Index a, Eigen::Index b) { return r0[static_cast<size_t>(a)] < r0[static_cast<size_t>(b)]; });
    std::vector<Eigen::Index> r0s(static_cast<size_t>(nb));
    for (Eigen::Index c = 0; c < nb; ++c) r0s[static_cast<size_t>(c)] = std::min(r0[static_cast<size_t>(perm[static_cast<size_t>(c)])], nu);
    // Gather G_UU (order of U), G_UB (columns in the order perm) and G_BB (order
    // perm). When U and B are index ranges (the pseudo-inversion's layout) and perm
    // keeps B's order, these are block copies (reversed when U is); else gathers.
    auto step_of = [](const std::vector<int>& v) -> int {  // +1 / -1: consecutive up / down; 0: neither
      if (v.size() < 2) return 1;
      const int s = v[1] - v[0];
      if (s != 1 && s != -1) return 0;
      for (size_t i = 1; i < v.size(); ++i)
        if (v[i] - v[i - 1] != s) return 0;
      return s;
    };
    bool perm_id = true;
    for (Eigen::Index c = 0; c < nb; ++c) perm_id = perm_id && perm[static_cast<size_t>(c)] == c;
    const int su = step_of(U_), sb = step_of(B_);
    const Eigen::Index u0 = nu > 0 ? std::min(U_.front(), U_.back()) : 0, b0 = nb > 0 ? B_.front() : 0;
    Matrix<Scalar> Guu, Gub, Sp;  // Gub: columns in the order perm; Sp: G_BB, then S, in the order perm
    if (su == 1)
      Guu = G_.block(u0, u0, nu, nu);
    else if (su == -1)
      Guu = G_.block(u0, u0, nu, nu).reverse();
    else
      Guu = G_(U_, U_);
    if (perm_id && sb == 1) {
      Sp = G_.block(b0, b0, nb, nb);
      if (su == 1)
        Gub = G_.block(u0, b0, nu, nb);
      else if (su == -1)
        Gub = G_.block(u0, b0, nu, nb).colwise().reverse();
      else
        Gub = G_(U_, B_);
    } else {
      std::vector<int> Bp(static_cast<size_t>(nb));
      for (Eigen::Index c = 0; c < nb; ++c) Bp[static_cast<size_t>(c)] = B_[static_cast<size_t>(perm[static_cast<size_t>(c)])];
      Gub = G_(U_, Bp);
      Sp = G_(Bp, Bp);
    }
    auto first_bad_pivot = [&](const Matrix<Scalar>& L, const Vector<Scalar>& a) -> Eigen::Index {
      for (Eigen::Index j = 0; j < L.rows(); ++j)
        if (!(L(j, j) * L(j, j) > tol_ * a(j))) return j;
      return -1;
    };
    auto rank_error = [&](const std::vector<int>& idx, Eigen::Index j, const Matrix<Scalar>& L, const Vector<Scalar>& a) {
      const Scalar ratio = j >= 0 ? L(j, j) * L(j, j) / a(j) : Scalar(0);
      return InvalidArgument(::flexinv::detail::message(
          "D is rank deficient: the Cholesky pivot of D^T D at unknown ", j >= 0 ? idx[static_cast<size_t>(j)] : -1,
          " is ", ratio, " of its diagonal, below rank_tolerance = ", tol_,
          ": the least-squares solution is not unique; remove dependent columns, add regularization, or set "
          "BoxLsqSettings::allow_rank_deficient"));
    };
    // The Cholesky factors are computed in place (only their lower triangles are
    // read afterwards); the diagonals they are checked against are kept first.
    if (nu > 0) {
      const Vector<Scalar> duu = Guu.diagonal();
      Luu_ = std::move(Guu);
      Eigen::LLT<Eigen::Ref<Matrix<Scalar>>> llt(Luu_);
      if (llt.info() != Eigen::Success) throw rank_error(U_, -1, Luu_, duu);
      if (const auto j = first_bad_pivot(Luu_, duu); j >= 0) throw rank_error(U_, j, Luu_, duu);
      if (nb > 0) {  // (Eigen's triangular solve does not accept zero right-hand sides)
        detail::lower_solve_profile<Scalar>(Luu_, Gub, r0s);  // W = L⁻¹ G_UB
        detail::subtract_gram_profile<Scalar>(Sp, Gub, r0s);  // S = G_BB − WᵀW
      }
      if (perm_id) {
        W_ = std::move(Gub);
      } else {
        W_.resize(nu, nb);
        for (Eigen::Index c = 0; c < nb; ++c) W_.col(perm[static_cast<size_t>(c)]) = Gub.col(c);
      }
    } else {
      Luu_.resize(0, 0);
      W_ = Matrix<Scalar>::Zero(0, nb);
    }
    if (perm_id) {
      Ls_ = std::move(Sp);
    } else {  // S back in the order of B
      Ls_.resize(nb, nb);
      for (Eigen::Index c = 0; c < nb; ++c)
        for (Eigen::Index r = 0; r < nb; ++r)
          Ls_(perm[static_cast<size_t>(r)], perm[static_cast<size_t>(c)]) = Sp(r, c);
    }
    Sdiag_ = Ls_.diagonal();
    if (nb > 0) {
      Eigen::LLT<Eigen::Ref<Matrix<Scalar>>> llt(Ls_);
      if (llt.info() != Eigen::Success) throw rank_error(B_, -1, Ls_, Sdiag_);
      if (const auto j = first_bad_pivot(Ls_, Sdiag_); j >= 0) throw rank_error(B_, j, Ls_, Sdiag_);
      // S⁻¹ = L⁻ᵀ L⁻¹, both steps by triangular blocks
      Matrix<Scalar> Linv = Ls_;
      detail::invert_lower<Scalar>(Linv);
      Sinv_.setZero(nb, nb);
      detail::lower_gram_of_lower<Scalar>(Linv, Sinv_);
      Sinv_.template triangularView<Eigen::StrictlyUpper>() = Sinv_.transpose();
    }
  }

  /// The same problem with G given through SchurOperators (n unknowns): S⁻¹,
  /// the solves and the products come from the caller, nothing O(n³) is done
  /// here and gram() is empty. The multipliers' scale in the active-set methods
  /// is max |g| and max (G_BB)_jj (S itself is not formed).
  BoxLsqSchur(Eigen::Index n, const std::vector<char>& always_free, SchurOperators<Scalar> ops,
              Scalar rank_tolerance = Scalar(1e-14))
      : n_(n), tol_(rank_tolerance) {
    ::flexinv::detail::require<DimensionError>(n > 0, "the problem has no unknowns (n = ", n, "); pass at least one");
    ::flexinv::detail::require_size("always_free", static_cast<long>(always_free.size()), n, "one flag per unknown");
    ::flexinv::detail::require_size("SchurOperators::gram_diagonal", ops.gram_diagonal.size(), n, "G's diagonal");
    ::flexinv::detail::require(rank_tolerance > 0 && rank_tolerance < 1, "rank_tolerance must be in (0, 1) (got ",
                               rank_tolerance, ")");
    for (int j = 0; j < n; ++j) {
      ::flexinv::detail::require(ops.gram_diagonal(j) > 0, "D is rank deficient: column ", j, " is zero (G(", j, ",", j,
                                 ") = ", ops.gram_diagonal(j), "); remove that unknown");
      (always_free[static_cast<size_t>(j)] ? U_ : B_).push_back(j);
    }
    const Eigen::Index nb = static_cast<Eigen::Index>(B_.size());
    ::flexinv::detail::require<DimensionError>(ops.Sinv.rows() == nb && ops.Sinv.cols() == nb, "SchurOperators::Sinv must be ",
                                               nb, "x", nb, " (one row per bounded unknown), got ", ops.Sinv.rows(), "x",
                                               ops.Sinv.cols());
    ::flexinv::detail::require(ops.solve && ops.multiply && ops.factor_free,
                               "SchurOperators::solve, multiply and factor_free must all be set");
    Gdiag_ = std::move(ops.gram_diagonal);
    Sinv_ = std::move(ops.Sinv);
    Sdiag_.resize(nb);
    for (Eigen::Index i = 0; i < nb; ++i) Sdiag_(i) = Gdiag_(B_[static_cast<size_t>(i)]);
    ops_ = std::make_shared<const SchurOperators<Scalar>>(std::move(ops));
  }

  /// Number of unknowns.
  Eigen::Index size() const { return n_; }
  /// G = DᵀD as given (empty when built from SchurOperators).
  const Matrix<Scalar>& gram() const { return G_; }

  /// Solves with g = Dᵀb, btb = bᵀb; lo/hi must be ±inf on the always-free
  /// unknowns. D and b (may be null) enable the refinement and the objective
  /// from the residual. Same errors as solve_box_lsq_normal.
  BoxLsqResult<Scalar> solve(const Vector<Scalar>& g, Scalar btb, const Vector<Scalar>& lo, const Vector<Scalar>& hi,
                             const BoxLsqSettings<Scalar>& settings, const BoxLsqWarmStart<Scalar>& warm,
                             const Matrix<Scalar>* D, const Vector<Scalar>* b) const {
    LsqResidual<Scalar> residual;
    if (D != nullptr && b != nullptr) {
      ::flexinv::detail::require<DimensionError>(D->cols() == size() && b->size() == D->rows(), "D must have ", size(),
                                                 " columns (got ", D->cols(), ") and b one entry per row of D (got ",
                                                 b->size(), " for ", D->rows(), " rows)");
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
    using ::flexinv::detail::message;
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::Index n = n_, nu = static_cast<Eigen::Index>(U_.size()), nb = static_cast<Eigen::Index>(B_.size());
    ::flexinv::detail::require_size("g", g.size(), n, "g = D^T b has one entry per unknown");
    ::flexinv::detail::require_all_finite("g (D^T b)", g);
    ::flexinv::detail::require(std::isfinite(btb) && btb >= 0, "btb = b^T b must be finite and >= 0 (got ", btb, ")");
    detail::check_bounds(lo, hi, n);
    detail::check_settings(settings);
    ::flexinv::detail::require<DimensionError>(warm.x.size() == 0 || warm.x.size() == n, "warm start x has size ",
                                               warm.x.size(), ", expected ", n, " (one per unknown) or 0 (none)");
    ::flexinv::detail::require<DimensionError>(warm.state.empty() || warm.state.size() == static_cast<size_t>(n),
                                               "warm start state has size ", warm.state.size(), ", expected ", n,
                                               " (one per unknown) or 0 (none)");
    ::flexinv::detail::require_all_finite("warm start x", warm.x);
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
    // with SchurOperators: the unconstrained minimizer from G⁻¹ (xfull), no reduction
    const bool ops = static_cast<bool>(ops_);
    Vector<Scalar> v, xfull, gt;
    if (ops) {
      xfull = ops_->solve(g);
    } else {
      gt = reduce(gu, gb, v);
    }
    detail::FreeCholesky<Scalar> chol(Sinv_, tol_);
    Vector<Scalar> xb(nb);
    std::vector<BoundState> stb;
    detail::ActiveSetOutcome guess, bvls;
    bvls.converged = true;
    if (nb > 0) {
      const Scalar gscale = ops ? g.cwiseAbs().maxCoeff() : gt.cwiseAbs().maxCoeff(), gdiag = Sdiag_.maxCoeff();
      Vector<Scalar> xu(nb);
      if (ops) {
        for (Eigen::Index i = 0; i < nb; ++i) xu(i) = xfull(B_[i]);
      } else {
        xu = solve_S(gt);
      }
      std::vector<BoundState> start;
      if (warm.x.size() == n) {
        for (Eigen::Index i = 0; i < nb; ++i) xb(i) = warm.x(B_[i]);
      } else {
        xb = xu;  // unconstrained solution (eq. (6)), clipped
      }
      if (!warm.state.empty()) {
        for (Eigen::Index i = 0; i < nb; ++i) start.push_back(warm.state[static_cast<size_t>(B_[i])]);
      } else if (warm.x.size() == 0 && settings.pdas_iterations > 0) {
        guess = detail::dual_active_set<Scalar>(Sinv_, xu, lob, hib, settings.pdas_iterations, tol_, chol, start);
      }
      const int max_it = settings.max_iterations > 0 ? settings.max_iterations : 10 * (static_cast<int>(nb) + 1);
      bvls = detail::bvls_range_space<Scalar>(Sinv_, xu, lob, hib, max_it, settings.kkt_tolerance, start, gscale, gdiag,
                                              chol, xb, stb);
    }
    Vector<Scalar> x(n);
    for (Eigen::Index i = 0; i < nb; ++i) x(B_[i]) = xb(i);
    BoxLsqResult<Scalar> res;
    Vector<Scalar> h;
    bool free_singular = false;  // SchurOperators: G_FF could not be factored
    if (ops) {
      // Newton steps on the free unknowns (U and the free bounded ones) from the
      // active set's x_B and the unconstrained x_U, by a factorization of G_FF: the
      // first solves (a quadratic), then refinement_steps more refine on D
      for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) = xfull(U_[i]);
      std::vector<char> fixed(static_cast<size_t>(n), 0);
      for (Eigen::Index i = 0; i < nb; ++i)
        fixed[static_cast<size_t>(B_[i])] = stb[static_cast<size_t>(i)] != BoundState::free || lob(i) == hib(i);
      const auto free_solve = ops_->factor_free(fixed);
      free_singular = !free_solve;
      for (int step = 0; free_solve && step < 1 + settings.refinement_steps; ++step) {
        if (residual) {
          residual(x, h);  // h = Dᵀ(b − D x)
          ::flexinv::detail::require_size("residual h", h.size(), n, "the residual operator must return D^T (b - D x)");
          ::flexinv::detail::require_all_finite("residual h (D^T (b - D x))", h);
        } else {
          h = g - ops_->multiply(x);
        }
        const Vector<Scalar> dx = free_solve(h);
        for (Eigen::Index i = 0; i < nb; ++i) {
          if (fixed[static_cast<size_t>(B_[i])]) continue;
          const Scalar moved = x(B_[i]) + dx(B_[i]), kept = std::min(std::max(moved, lob(i)), hib(i));
          if (kept != moved) ++res.refinement_clipped;
          x(B_[i]) = kept;
        }
        for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) += dx(U_[i]);
      }
      if (residual) {
        res.objective = residual(x, h);
      } else {
        const Vector<Scalar> Gx = ops_->multiply(x);
        h = g - Gx;
        res.objective = std::max(Scalar(0), x.dot(Gx) - 2 * g.dot(x) + btb);
      }
    } else if (nu > 0) {
      const Vector<Scalar> xu = recover_u(v, xb);
      for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) = xu(i);
    }
    if (!ops && residual) {
      // corrected semi-normal refinement: one Newton step on the free unknowns, on D itself
      for (int step = 0; step < settings.refinement_steps; ++step) {
        residual(x, h);  // h = Dᵀ(b − D x)
        ::flexinv::detail::require_size("residual h", h.size(), n, "the residual operator must return D^T (b - D x)");
        ::flexinv::detail::require_all_finite("residual h (D^T (b - D x))", h);
        Vector<Scalar> hu(nu), hb(nb), vu;
        for (Eigen::Index i = 0; i < nu; ++i) hu(i) = h(U_[i]);
        for (Eigen::Index i = 0; i < nb; ++i) hb(i) = h(B_[i]);
        const Vector<Scalar> ht = reduce(hu, hb, vu);
        Vector<Scalar> db = nb > 0 ? solve_S(ht) : Vector<Scalar>(0);
        if (nb > 0 && !bvls.stuck) detail::project_to_free(Sinv_, chol, db);
        for (Eigen::Index i = 0; i < nb; ++i) {
          const Scalar moved = x(B_[i]) + db(i), kept = std::min(std::max(moved, lob(i)), hib(i));
          if (kept != moved) ++res.refinement_clipped;
          db(i) = kept - x(B_[i]);
          x(B_[i]) = kept;
        }
        if (nu > 0) {
          const Vector<Scalar> du = recover_u(vu, db);
          for (Eigen::Index i = 0; i < nu; ++i) x(U_[i]) += du(i);
        }
      }
      res.objective = residual(x, h);  // and h = −gradient, evaluated on D itself
    } else if (!ops) {
      h = g - G_ * x;
      res.objective = std::max(Scalar(0), x.dot(G_ * x) - 2 * g.dot(x) + btb);
    }
    res.state.assign(static_cast<size_t>(n), BoundState::free);
    for (Eigen::Index i = 0; i < nb; ++i) res.state[static_cast<size_t>(B_[i])] = stb[static_cast<size_t>(i)];
    Scalar r = 0;
    Eigen::Index worst = -1;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (lo(j) == hi(j)) continue;
      const auto stj = res.state[static_cast<size_t>(j)];
      const Scalar rj = stj == BoundState::free    ? std::abs(h(j))
                        : stj == BoundState::lower ? std::max(h(j), Scalar(0))
                                                   : std::max(-h(j), Scalar(0));
      if (rj > r) { r = rj; worst = j; }
    }
    res.kkt_residual = r;
    res.kkt_scale = std::max({g.cwiseAbs().maxCoeff(), Gdiag_.maxCoeff() * x.cwiseAbs().maxCoeff(),
                              std::numeric_limits<Scalar>::min()});
    const Scalar limit = settings.kkt_tolerance * res.kkt_scale;
    const std::string kkt = message("KKT residual ", r, " (worst at unknown ", worst, ") against ", limit,
                                    " = kkt_tolerance * scale");
    auto original = [&](int i) { return i >= 0 ? B_[static_cast<size_t>(i)] : -1; };
    if (r <= limit) {
      res.status = BoxLsqStatus::optimal;
      res.message = message("optimal: ", kkt, "; ", guess.iterations, " dual active-set steps, ", bvls.iterations,
                            " single changes",
                            res.refinement_clipped > 0 ? message("; the refinement clipped ", res.refinement_clipped,
                                                                 " unknowns at their bounds")
                                                       : std::string());
    } else if (bvls.stuck) {
      res.status = BoxLsqStatus::stuck_factorization;
      res.message = message("stuck: binding unknown ", original(bvls.stuck_unknown),
                            " would make (S^-1)_BB singular (pivot ratio ", bvls.stuck_ratio, " below rank_tolerance ",
                            tol_, "); ", kkt, "; D is nearly rank deficient: scale or drop dependent columns");
    } else if (bvls.cycled) {
      res.status = BoxLsqStatus::cycling;
      res.message = message("cycling: freeing unknown ", original(bvls.cycled_unknown),
                            " (wrong-sign multiplier) rebinds it or leads back to an earlier active set; ", kkt,
                            "; the multipliers are at rounding level: raise kkt_tolerance");
    } else if (bvls.capped) {
      res.status = BoxLsqStatus::max_iterations;
      res.message = message("iteration cap: ", bvls.iterations, " single changes (max_iterations = ",
                            settings.max_iterations, ", 0 means 10 (n + 1)); ", kkt,
                            "; raise max_iterations or warm-start from this result");
    } else if (free_singular) {
      res.status = BoxLsqStatus::inaccurate;
      res.message = message("inaccurate: the free block of G (this active set) is numerically singular, so the free "
                            "unknowns were not solved for; ", kkt, "; D is nearly rank deficient: scale or drop dependent columns");
    } else if (res.refinement_clipped > 0) {
      res.status = BoxLsqStatus::refinement_clipped;
      res.message = message("the refinement on D moved ", res.refinement_clipped,
                            " free unknowns out of the box (clipped back); ", kkt,
                            "; the normal equations and D disagree: check that g = D^T b and G = D^T D describe D");
    } else {
      res.status = BoxLsqStatus::inaccurate;
      res.message = message("inaccurate: the active set is optimal on the normal equations but not on D; ", kkt,
                            "; D is too ill-conditioned for the normal equations (raise refinement_steps)");
    }
    res.iterations = bvls.iterations;
    res.guess_iterations = guess.iterations;
    res.x = std::move(x);
    res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }

 private:
  Matrix<Scalar> G_, Luu_, W_, Ls_, Sinv_;  ///< Luu_, Ls_: factors in their lower triangles (upper: stale)
  Eigen::Index n_ = 0;                        ///< unknowns
  Vector<Scalar> Gdiag_;                      ///< diagonal of G
  Vector<Scalar> Sdiag_;                      ///< diagonal of the Schur complement S (with SchurOperators: of G_BB)
  std::shared_ptr<const SchurOperators<Scalar>> ops_;  ///< null: the dense factors above
  std::vector<int> U_, B_;
  Scalar tol_;
};

/// Solves min ‖D f − b‖² s.t. lo ≤ f ≤ hi from the normal equations G = DᵀD,
/// g = Dᵀb, btb = bᵀb. Unknowns with no finite bound (lo = −inf, hi = +inf)
/// are eliminated by a Schur complement (BoxLsqSchur). If D and b are passed
/// too (may be null), the final free block is refined on D (corrected
/// semi-normal equations) and the objective is evaluated from the residual.
/// Throws InvalidArgument when D is rank deficient (unless
/// settings.allow_rank_deficient), when G is not symmetric or data are not
/// finite, Infeasible (an InvalidArgument) when lo > hi somewhere, DimensionError on sizes.
template <class Scalar = double>
BoxLsqResult<Scalar> solve_box_lsq_normal(const Matrix<Scalar>& G, const Vector<Scalar>& g, Scalar btb,
                                          const Vector<Scalar>& lo, const Vector<Scalar>& hi,
                                          const BoxLsqSettings<Scalar>& settings = {},
                                          const BoxLsqWarmStart<Scalar>& warm = {},
                                          const Matrix<Scalar>* D = nullptr,
                                          const Vector<Scalar>* b = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index n = G.rows();
  ::flexinv::detail::require<DimensionError>(G.cols() == n, "G must be square (got ", G.rows(), "x", G.cols(), ")");
  ::flexinv::detail::require<DimensionError>(n > 0, "G is 0x0: the problem has no unknowns; pass at least one");
  ::flexinv::detail::require_size("g", g.size(), n, "g = D^T b has one entry per unknown");
  detail::check_bounds(lo, hi, n);
  detail::check_settings(settings);
  std::vector<char> always_free(static_cast<size_t>(n), 0);
  for (Eigen::Index j = 0; j < n; ++j) always_free[static_cast<size_t>(j)] = std::isinf(lo(j)) && std::isinf(hi(j));
  BoxLsqResult<Scalar> res;
  try {
    const BoxLsqSchur<Scalar> solver(G, always_free, settings.rank_tolerance);
    res = solver.solve(g, btb, lo, hi, settings, warm, D, b);
  } catch (const DimensionError&) {
    throw;
  } catch (const InvalidArgument& e) {
    if (!settings.allow_rank_deficient || std::string(e.what()).find("rank deficient") == std::string::npos) throw;
    const Scalar delta = 100 * settings.rank_tolerance * G.diagonal().cwiseAbs().maxCoeff();
    Matrix<Scalar> Gr = G;
    Gr.diagonal().array() += delta;
    const BoxLsqSchur<Scalar> solver(std::move(Gr), always_free, settings.rank_tolerance);
    res = solver.solve(g, btb, lo, hi, settings, warm, D, b);
    res.status = BoxLsqStatus::rank_deficient;
    res.message = ::flexinv::detail::message("rank deficient: ", e.what(), "; solved with D^T D + ", delta,
                                             " I instead: x is one minimizer, not unique (", res.message, ")");
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

/// Solves min ‖D f − b‖² s.t. lo ≤ f ≤ hi (entries may be ±inf). Forms the
/// normal equations, runs the active-set methods and refines on D. Exact (to
/// rounding) on the unconstrained problem, eq. (6) of Jetto, Orsini & Romagnoli.
/// Errors as solve_box_lsq_normal; also InvalidArgument when D or b is not
/// finite or D has fewer rows than columns (rank deficient, unless allowed).
template <class Scalar = double>
BoxLsqResult<Scalar> solve_box_lsq(const Matrix<Scalar>& D, const Vector<Scalar>& b, const Vector<Scalar>& lo,
                                   const Vector<Scalar>& hi, const BoxLsqSettings<Scalar>& settings = {},
                                   const BoxLsqWarmStart<Scalar>& warm = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  ::flexinv::detail::require<DimensionError>(D.cols() > 0, "D has no columns (", D.rows(), "x", D.cols(),
                                             "): the problem has no unknowns; pass at least one");
  ::flexinv::detail::require_size("b", b.size(), D.rows(), "one entry per row of D");
  ::flexinv::detail::require(settings.allow_rank_deficient || D.rows() >= D.cols(), "D has fewer rows (", D.rows(),
                             ") than unknowns (", D.cols(),
                             "): it is rank deficient; add rows, remove unknowns or set allow_rank_deficient");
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
