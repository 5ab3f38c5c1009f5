#pragma once
/// \file opt/detail/box_active_set.hpp
/// The two active-set methods behind opt/box_lsq.hpp, both in range-space form
/// on the reduced problem min ½xᵀSx − gᵀx, lo ≤ x ≤ hi, given S⁻¹ and
/// xu = S⁻¹g: for bound unknowns B at values β, the minimizer over the others
/// is z = xu + S⁻¹E_B μ with (S⁻¹)_BB μ = β − xu_B, and μ = (Sz − g)_B is the
/// gradient on B (the multipliers). dual_active_set finds the active set from
/// the unconstrained minimizer; bvls_range_space certifies (or corrects) it.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/opt/detail/range_cholesky.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace flexinv::opt {

/// Where each variable sits at the returned point.
enum class BoundState : std::int8_t { lower = -1, free = 0, upper = 1 };

}  // namespace flexinv::opt

namespace flexinv::opt::detail {

/// Checks one pair of bound vectors: sizes, NaN, an empty box (lo > hi:
/// Infeasible), bounds that admit no finite value.
template <class Scalar>
void check_bounds(const Vector<Scalar>& lo, const Vector<Scalar>& hi, Eigen::Index n) {
  using ::flexinv::detail::message;
  ::flexinv::detail::require_size("lo", lo.size(), n, "one lower bound per unknown (use -inf for none)");
  ::flexinv::detail::require_size("hi", hi.size(), n, "one upper bound per unknown (use +inf for none)");
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  for (Eigen::Index j = 0; j < n; ++j) {
    ::flexinv::detail::require(!std::isnan(lo(j)), "lo(", j, ") is NaN; use -inf for no lower bound");
    ::flexinv::detail::require(!std::isnan(hi(j)), "hi(", j, ") is NaN; use +inf for no upper bound");
    ::flexinv::detail::require(lo(j) < inf, "lo(", j, ") = +inf excludes every finite value; use a finite bound or -inf");
    ::flexinv::detail::require(hi(j) > -inf, "hi(", j, ") = -inf excludes every finite value; use a finite bound or +inf");
    if (lo(j) > hi(j))
      throw Infeasible(message("lo(", j, ") = ", lo(j), " > hi(", j, ") = ", hi(j),
                               " for unknown ", j, ": the box is empty; swap or widen the bounds"));
  }
}

/// Outcome of one of the active-set methods.
struct ActiveSetOutcome {
  int iterations = 0;       ///< steps (dual method) or single active-set changes (BVLS)
  bool converged = false;   ///< every multiplier and every free value within tolerance
  bool capped = false;      ///< stopped at the iteration cap
  bool stuck = false;       ///< a bound could not be added: (S⁻¹)_BB numerically singular
  int stuck_unknown = -1;   ///< which (reduced index), -1 if the factorization broke down as a whole
  double stuck_ratio = 0;   ///< its pivot ratio d²/(S⁻¹)_jj
  bool cycled = false;      ///< an active set repeated (the method gave up on a change)
  int cycled_unknown = -1;  ///< the unknown whose change undid itself (reduced index)
};

/// Dual active-set method of Goldfarb & Idnani ("A numerically stable dual
/// method for solving strictly convex quadratic programs", 1983) on the
/// bounds, in range-space form. From the unconstrained minimizer (the fixed
/// unknowns bound), it repeatedly takes the most violated bound p and moves
/// the primal point and the multipliers along the direction that satisfies it
/// while keeping every multiplier of the right sign: a full step binds p; a
/// partial step frees the bound whose multiplier reaches zero first, and the
/// step toward p continues. The dual objective increases at every step, so no
/// active set repeats (no cycling in exact arithmetic); the number of steps is
/// about the number of bounds active at the optimum. Each step costs one
/// solve with the factor of (S⁻¹)_AA (up/down-dated: O(|A|²)) and one
/// update of x (O(n|A|)). On return st is the active set reached.
template <class Scalar>
ActiveSetOutcome dual_active_set(const Matrix<Scalar>& Sinv, const Vector<Scalar>& xu, const Vector<Scalar>& lo,
                                 const Vector<Scalar>& hi, int max_iterations, Scalar rank_tol,
                                 FreeCholesky<Scalar>& chol, std::vector<BoundState>& st) {
  using State = BoundState;
  const int n = static_cast<int>(Sinv.rows());
  ActiveSetOutcome out;
  st.assign(static_cast<size_t>(n), State::free);
  std::vector<int> A;
  for (int j = 0; j < n; ++j)
    if (lo(j) == hi(j)) {
      st[static_cast<size_t>(j)] = State::lower;
      A.push_back(j);
    }
  auto stuck = [&](int j) {
    out.stuck = true;
    out.stuck_unknown = j;
    out.stuck_ratio = static_cast<double>(chol.failed_ratio());
    return out;
  };
  if (!chol.factor(A)) return stuck(chol.failed());
  Vector<Scalar> x = xu, lam = Vector<Scalar>::Zero(n), q, r;
  if (!A.empty()) {  // the minimizer with the fixed unknowns at their values
    q.resize(static_cast<Eigen::Index>(A.size()));
    for (size_t i = 0; i < A.size(); ++i) q(static_cast<Eigen::Index>(i)) = lo(A[i]) - xu(A[i]);
    chol.solve(q);
    for (size_t i = 0; i < A.size(); ++i) {
      x.noalias() += q(static_cast<Eigen::Index>(i)) * Sinv.col(A[i]);
      lam(A[i]) = q(static_cast<Eigen::Index>(i));
    }
    for (int j : A) x(j) = lo(j);
  }
  const Scalar eps = std::numeric_limits<Scalar>::epsilon(), inf = std::numeric_limits<Scalar>::infinity();
  auto sigma = [&](int j) { return st[static_cast<size_t>(j)] == State::upper ? Scalar(-1) : Scalar(1); };
  while (true) {
    // the most violated inactive bound (beyond rounding)
    const Scalar ftol = 8 * eps * std::max(Scalar(1), x.cwiseAbs().maxCoeff());
    int p = -1;
    Scalar vmax = ftol, sp = 1;
    for (int j = 0; j < n; ++j) {
      if (st[static_cast<size_t>(j)] != State::free) continue;
      if (lo(j) - x(j) > vmax) { vmax = lo(j) - x(j); p = j; sp = 1; }
      if (x(j) - hi(j) > vmax) { vmax = x(j) - hi(j); p = j; sp = -1; }
    }
    if (p < 0) {
      out.converged = true;
      return out;
    }
    const Scalar bound_p = sp > 0 ? lo(p) : hi(p);
    Scalar lam_p = 0;
    while (true) {  // move toward bound p until it binds
      if (out.iterations >= max_iterations) {
        out.capped = true;
        return out;
      }
      ++out.iterations;
      const auto& bl = chol.free();
      const int k = static_cast<int>(bl.size());
      q.resize(k);
      for (int i = 0; i < k; ++i) q(i) = Sinv(bl[static_cast<size_t>(i)], p);
      chol.solve(q);  // q = (S⁻¹)_AA⁻¹ (S⁻¹)_Ap
      Scalar d = Sinv(p, p);
      for (int i = 0; i < k; ++i) d -= Sinv(p, bl[static_cast<size_t>(i)]) * q(i);
      // multipliers move by −t r, r_i = σ_i σ_p q_i; the primal point by t σ_p (S⁻¹_p − S⁻¹_A q)
      r.resize(k);
      Scalar t2 = inf;
      int drop = -1;
      for (int i = 0; i < k; ++i) {
        const int j = bl[static_cast<size_t>(i)];
        r(i) = sigma(j) * sp * q(i);
        if (lo(j) == hi(j) || !(r(i) > 0)) continue;
        const Scalar t = std::max(Scalar(0), lam(j) / r(i));
        if (t < t2) { t2 = t; drop = i; }
      }
      const bool dependent = !(d > rank_tol * Sinv(p, p));
      if (dependent && drop < 0) return stuck(p);
      const Scalar t1 = dependent ? inf : std::max(Scalar(0), sp * (bound_p - x(p))) / d;
      const Scalar t = std::min(t1, t2);
      x.noalias() += (t * sp) * Sinv.col(p);
      for (int i = 0; i < k; ++i) {
        const int j = bl[static_cast<size_t>(i)];
        x.noalias() -= (t * sp * q(i)) * Sinv.col(j);
        lam(j) -= t * r(i);
      }
      for (int i = 0; i < k; ++i) {  // bound unknowns stay exactly at their bounds
        const int j = bl[static_cast<size_t>(i)];
        x(j) = st[static_cast<size_t>(j)] == State::upper ? hi(j) : lo(j);
      }
      lam_p += t;
      if (t1 <= t2) {  // full step: p binds
        x(p) = bound_p;
        if (!chol.add(p)) return stuck(p);
        st[static_cast<size_t>(p)] = sp > 0 ? State::lower : State::upper;
        lam(p) = lam_p;
        break;
      }
      const int j = bl[static_cast<size_t>(drop)];  // partial step: j's multiplier reached zero
      chol.remove(drop);
      st[static_cast<size_t>(j)] = State::free;
      lam(j) = 0;
    }
  }
}

/// The range-space active-set method (Stark & Parker's BVLS, one change at a
/// time) on min ½xᵀSx − gᵀx, lo ≤ x ≤ hi, given Sinv = S⁻¹ and xu = S⁻¹g,
/// from the start x / start set (projected onto the box; a start set of the
/// wrong size is taken from x). chol (over Sinv) is left holding the factor
/// of (S⁻¹)_BB for the final bound list and mu the multipliers. It stops when
/// every multiplier has the right sign within kkt_tolerance · max(gscale,
/// gdiag ‖x‖∞) (converged), at the iteration cap (capped), when a bound
/// cannot be added (stuck), or when freeing every wrong-sign unknown undid
/// itself (cycled).
template <class Scalar>
ActiveSetOutcome bvls_range_space(const Matrix<Scalar>& Sinv, const Vector<Scalar>& xu, const Vector<Scalar>& lo,
                                  const Vector<Scalar>& hi, int max_it, Scalar kkt_tolerance,
                                  const std::vector<BoundState>& start, Scalar gscale, Scalar gdiag,
                                  FreeCholesky<Scalar>& chol, Vector<Scalar>& x, std::vector<BoundState>& st) {
  using State = BoundState;
  const Eigen::Index n = Sinv.rows();
  ActiveSetOutcome out;
  x = x.cwiseMax(lo).cwiseMin(hi);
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
    if (!chol.factor(B)) {
      out.stuck = true;
      out.stuck_unknown = chol.failed();
      out.stuck_ratio = static_cast<double>(chol.failed_ratio());
      return out;
    }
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
  int& it = out.iterations;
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
          out.stuck = true;
          out.stuck_unknown = j;
          out.stuck_ratio = static_cast<double>(chol.failed_ratio());
          return;
        }
        st[static_cast<size_t>(j)] = at_lo ? State::lower : State::upper;
        ++it;
      }
      if (it >= max_it) return;
    }
  };

  std::vector<char> blocked(static_cast<size_t>(n), 0);
  // active sets seen after each outer step: a repeat means no progress (cycling)
  std::vector<std::vector<State>> seen;
  std::unordered_multimap<std::uint64_t, size_t> seen_hash;
  auto repeated = [&]() {
    std::uint64_t h = 1469598103934665603ull;
    for (State s : st) h = (h ^ static_cast<std::uint64_t>(static_cast<int>(s) + 1)) * 1099511628211ull;
    const auto range = seen_hash.equal_range(h);
    for (auto i = range.first; i != range.second; ++i)
      if (seen[i->second] == st) return true;
    seen_hash.emplace(h, seen.size());
    seen.push_back(st);
    return false;
  };
  inner();
  while (!out.stuck && it < max_it) {
    // multipliers of the bound unknowns: gradient_j = mu_j, w_j = -mu_j
    const Scalar tol =
        kkt_tolerance * std::max({gscale, gdiag * x.cwiseAbs().maxCoeff(), std::numeric_limits<Scalar>::min()});
    const auto& bl = chol.free();
    int p = -1, p_blocked = -1;
    Scalar best = tol;
    for (size_t i = 0; i < bl.size(); ++i) {
      const int j = bl[i];
      if (lo(j) == hi(j)) continue;
      const Scalar v = st[static_cast<size_t>(j)] == State::lower ? -mu(static_cast<Eigen::Index>(i))
                                                                  : mu(static_cast<Eigen::Index>(i));
      if (v > tol && blocked[static_cast<size_t>(j)]) p_blocked = j;
      if (blocked[static_cast<size_t>(j)]) continue;
      if (v > best) { best = v; p = static_cast<int>(i); }
    }
    if (p < 0) {
      if (p_blocked >= 0) {  // wrong-sign multipliers remain, but freeing each one rebinds it
        out.cycled = true;
        out.cycled_unknown = p_blocked;
      } else {
        out.converged = true;
      }
      return out;
    }
    const int t = bl[static_cast<size_t>(p)];
    const State prev = st[static_cast<size_t>(t)];
    const Scalar xt = x(t);
    chol.remove(p);
    st[static_cast<size_t>(t)] = State::free;
    ++it;
    inner();
    if (st[static_cast<size_t>(t)] == prev && x(t) == xt) {
      blocked[static_cast<size_t>(t)] = 1;  // freeing t made no progress: try the next one
    } else if (!out.stuck && repeated()) {  // freeing t led back to an earlier active set
      out.cycled = true;
      out.cycled_unknown = t;
      return out;
    } else {
      std::fill(blocked.begin(), blocked.end(), 0);
    }
  }
  out.capped = !out.stuck;
  return out;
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

}  // namespace flexinv::opt::detail
