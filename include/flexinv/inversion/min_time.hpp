#pragma once
/// \file inversion/min_time.hpp
/// Minimum-time transition τ* under hub limits (Piazzi & Visioli, problem
/// (14)–(17) and the bisection of section III.B), and the truncation with
/// ε0, ε1 giving the preaction t_s ≤ 0, the settling time t_f and θ_a(t; τ*).

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/lti/exp_poly.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// The constraints (15)–(17) plus an optional jerk bound.
template <class Scalar = double>
struct HubLimits {
  Scalar theta_min = Scalar(-1e-3);  ///< θ_p < 0: undershoot limit (rad)
  Scalar theta_max = Scalar(0.084);  ///< θ_n > θ_f: overshoot limit (rad)
  Scalar theta_dot_max = 1;          ///< θ̇max > 0 (rad/s)
  Scalar theta_ddot_max = 2;         ///< θ̈max > 0 (rad/s²)
  /// θ⃛max (rad/s³); +inf (the default) leaves the jerk free.
  Scalar theta_dddot_max = std::numeric_limits<Scalar>::infinity();
  /// True when a jerk bound is set.
  bool has_jerk() const { return std::isfinite(theta_dddot_max); }
};

/// Names of the constraints, index = derivative order.
inline constexpr std::array<const char*, 4> constraint_names = {"position", "velocity",
                                                                 "acceleration", "jerk"};

/// Settings of the τ* search (documented defaults).
template <class Scalar = double>
struct MinTimeSettings {
  Scalar tau_initial = 1;            ///< first τ tried for the bracket (s); default 1
  Scalar growth = 2;                 ///< λ > 1: τ_max grows by this until feasible; default 2
  Scalar tau_tolerance = Scalar(1e-6);  ///< ε: final bracket width (s); default 1e-6
  Scalar tau_cap = Scalar(1e4);      ///< no feasible τ up to this: Infeasible thrown; default 1e4
  /// Grid points below the bisection result checked for an earlier feasible τ
  /// (feasibility need not be monotone in τ); 0 disables. Default 64.
  int scan_points = 64;
  ExtremaSettings<Scalar> extrema{};  ///< settings of every certified check
};

/// How far the returned τ* is known to be the smallest feasible τ.
enum class Minimality {
  /// τ* − ε fails and every scan point below τ* fails: smallest feasible τ up
  /// to feasible islands narrower than the scan spacing (not excluded).
  GridChecked,
  /// The scan was disabled: τ* is the bisection result only.
  BisectionOnly,
};

/// Result of the τ* search.
template <class Scalar = double>
struct MinTimeResult {
  enum class Status { Solved, Undecided };
  /// Solved: τ* feasible (certified) and τ* − ε infeasible (certified).
  /// Undecided: some check at the bracket ends could not decide (cells below
  /// min_cell); τ* is still certified feasible.
  Status status = Status::Solved;
  Scalar tau_star = 0;          ///< τ* (s), certified feasible
  Scalar tau_infeasible = 0;    ///< τ* − (≤ ε): a τ that fails (s)
  std::string active_constraint;  ///< first constraint failing at tau_infeasible
  std::vector<std::string> violated_below;  ///< every constraint failing at tau_infeasible
  Minimality minimality = Minimality::GridChecked;
  Scalar scan_spacing = 0;      ///< spacing of the scan grid below τ* (s)
  bool scan_moved = false;      ///< the scan found an earlier feasible island
  int bracket_steps = 0;        ///< growth steps for the initial τ_max
  int iterations = 0;           ///< bisection iterations (all phases)
  long constraint_checks = 0;   ///< certified bound checks (one per constraint and τ)
  long evaluations = 0;         ///< closed-form evaluations of θ and derivatives
  double wall_time_s = 0;       ///< wall time of the search
};

/// Checks Proposition 3's conditions and the order l; throws InvalidArgument /
/// NotApplicable naming what to change.
template <class Scalar>
void validate_problem(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                      const HubLimits<Scalar>& lim) {
  traj::TransitionPolynomial<Scalar>::validate_order(order);
  flexinv::detail::require_finite("y1", y1);
  flexinv::detail::require(y1 != Scalar(0), "y1 must be nonzero (got 0): nothing to move");
  flexinv::detail::require_positive("theta_dot_max", lim.theta_dot_max);
  flexinv::detail::require_positive("theta_ddot_max", lim.theta_ddot_max);
  flexinv::detail::require(!(lim.theta_dddot_max <= Scalar(0)) && !std::isnan(lim.theta_dddot_max),
                           "theta_dddot_max must be > 0 or +inf for no jerk bound (got ",
                           lim.theta_dddot_max, ")");
  const Scalar theta_f = y1 / e.dc_gain;
  const Scalar lo = std::min(Scalar(0), theta_f), hi = std::max(Scalar(0), theta_f);
  flexinv::detail::require(lim.theta_min < lo, "theta_min (θ_p) must be < min(0, θ_f) = ", lo,
                           " (got ", lim.theta_min, "), Proposition 3 of Piazzi & Visioli");
  flexinv::detail::require(lim.theta_max > hi, "theta_max (θ_n) must be > max(0, θ_f) = ", hi,
                           " where θ_f = y1/G(0) (got ", lim.theta_max,
                           "), Proposition 3 of Piazzi & Visioli");
  const int need = e.relative_degree + (lim.has_jerk() ? 3 : 2);
  flexinv::detail::require(order >= need, "transition order l = ", order, " too low: G has relative degree ",
                           e.relative_degree, ", so θ ∈ C^(l − ", e.relative_degree,
                           ") (Proposition 1) and the ", (lim.has_jerk() ? "jerk" : "acceleration"),
                           " constraint needs l >= ", need);
}

/// Certified check of every constraint at τ; returns the failing derivative
/// orders (empty: feasible). `undecided` is set when a check could not decide
/// (counted as failing). With `all` false it stops at the first failure.
template <class Scalar>
std::vector<int> failing_constraints(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                                     const HubLimits<Scalar>& lim, Scalar tau,
                                     const ExtremaSettings<Scalar>& es, bool all,
                                     MinTimeResult<Scalar>& stats, bool* undecided = nullptr) {
  const ExactInversion<Scalar> inv(e, traj::TransitionPolynomial<Scalar>(order, y1, tau));
  std::vector<int> fail;
  const int nd = lim.has_jerk() ? 4 : 3;
  // acceleration first: it is the usual active constraint (cheap early exit)
  const int sequence[4] = {2, 1, 0, 3};
  for (int i = 0; i < 4; ++i) {
    const int d = sequence[i];
    if (d >= nd) continue;
    Scalar lo, hi;
    if (d == 0) { lo = lim.theta_min; hi = lim.theta_max; }
    else {
      hi = d == 1 ? lim.theta_dot_max : (d == 2 ? lim.theta_ddot_max : lim.theta_dddot_max);
      lo = -hi;
    }
    ++stats.constraint_checks;
    const BoundCheck c = check_bounds(inv, d, lo, hi, es, &stats.evaluations);
    if (c == BoundCheck::Holds) continue;
    if (c == BoundCheck::Undecided && undecided) *undecided = true;
    fail.push_back(d);
    if (!all) break;
  }
  return fail;
}

/// τ* of problem (14)–(17) by bracket growth and bisection (section III.B),
/// then a scan of scan_points τ values below the result for an earlier feasible
/// island (re-bisected if found). Throws Infeasible when no τ ≤ tau_cap is feasible.
template <class Scalar>
MinTimeResult<Scalar> minimum_time(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                                   const HubLimits<Scalar>& lim,
                                   const MinTimeSettings<Scalar>& s = {}) {
  const auto start = std::chrono::steady_clock::now();
  validate_problem(e, order, y1, lim);
  flexinv::detail::require_positive("MinTimeSettings.tau_initial", s.tau_initial);
  flexinv::detail::require(s.growth > 1, "MinTimeSettings.growth (λ) must be > 1 (got ", s.growth, ")");
  flexinv::detail::require_positive("MinTimeSettings.tau_tolerance", s.tau_tolerance);
  flexinv::detail::require(s.tau_cap >= s.tau_initial, "MinTimeSettings.tau_cap must be >= tau_initial (got ",
                           s.tau_cap, " < ", s.tau_initial, ")");
  MinTimeResult<Scalar> r;
  bool undecided = false;
  auto feasible = [&](Scalar tau) {
    return failing_constraints(e, order, y1, lim, tau, s.extrema, false, r, &undecided).empty();
  };
  // bracket: τ_max grows by λ until feasible; τ_min = largest infeasible seen (or 0)
  Scalar tmin = 0, tmax = s.tau_initial;
  while (!feasible(tmax)) {
    tmin = tmax;
    tmax *= s.growth;
    ++r.bracket_steps;
    if (tmax > s.tau_cap)
      throw Infeasible(flexinv::detail::message(
          "no transition time τ <= tau_cap = ", s.tau_cap,
          " s satisfies the hub limits (θ_p = ", lim.theta_min, ", θ_n = ", lim.theta_max,
          ", θ̇max = ", lim.theta_dot_max, ", θ̈max = ", lim.theta_ddot_max,
          "); relax the limits or raise MinTimeSettings.tau_cap"));
  }
  if (tmin == 0 && r.bracket_steps == 0) {
    // τ_initial feasible at once: shrink until infeasible to get a bracket
    Scalar t = tmax;
    while (t > s.tau_tolerance && feasible(t / s.growth)) t /= s.growth;
    tmax = t;
    tmin = t / s.growth;
  }
  auto bisect = [&](Scalar lo, Scalar hi) {
    while (hi - lo > s.tau_tolerance) {
      const Scalar mid = (lo + hi) / 2;
      ++r.iterations;
      if (feasible(mid)) hi = mid;
      else lo = mid;
    }
    return std::pair<Scalar, Scalar>(lo, hi);
  };
  auto [lo, hi] = bisect(tmin, tmax);
  if (s.scan_points > 0) {
    r.minimality = Minimality::GridChecked;
    r.scan_spacing = hi / Scalar(s.scan_points + 1);
    Scalar prev = 0;
    for (int j = 1; j <= s.scan_points; ++j) {
      const Scalar t = hi * Scalar(j) / Scalar(s.scan_points + 1);
      if (t >= lo) break;
      if (feasible(t)) {
        r.scan_moved = true;
        std::tie(lo, hi) = bisect(prev, t);
        break;
      }
      prev = t;
    }
  } else {
    r.minimality = Minimality::BisectionOnly;
  }
  r.tau_star = hi;
  r.tau_infeasible = lo;
  bool undecided_end = false;
  if (lo > 0) {
    const auto fail = failing_constraints(e, order, y1, lim, lo, s.extrema, true, r, &undecided_end);
    for (int d : fail) r.violated_below.push_back(constraint_names[std::size_t(d)]);
    if (!fail.empty()) r.active_constraint = constraint_names[std::size_t(fail.front())];
  }
  if (undecided_end) r.status = MinTimeResult<Scalar>::Status::Undecided;
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

/// The truncated command θ_a(t; τ) of section III.B: 0 before t_s, θ on
/// [t_s, t_f], θ_f after t_f.
template <class Scalar = double>
struct Truncation {
  Scalar t_s = 0;  ///< preaction start, t_s = min(0, t_0) ≤ 0 (s)
  Scalar t_f = 0;  ///< settling time: |θ − θ_f| ≤ ε1 for all t ≥ t_f (s)
  Scalar eps0 = 0, eps1 = 0;  ///< the ε0, ε1 used
  /// θ_a = polynomial_part + exponential_part: the polynomial terms as an
  /// lti::PiecewisePolynomial (the exact response takes it through a derivative
  /// chain, well conditioned for high degrees) ...
  lti::PiecewisePolynomial<Scalar> polynomial_part;
  /// ... and the exponential terms (nonzero rates) as an lti::ExpPolySignal.
  lti::ExpPolySignal<Scalar> exponential_part;
  /// max |θ_a − θ| over R, certified ≤ max(ε0, ε1).
  Scalar jump_bound = 0;
};

namespace detail {

/// The point, within `res`, where |f − ref| first exceeds level going forward (direction +1;
/// −1: backward), on the clear side of the crossing; returns NaN when |f − ref| ≤ level on the whole span (certified).
template <class Scalar>
Scalar first_exceedance(const ExpPolyRegion<Scalar>& R, Scalar a, Scalar b, Scalar ref,
                        Scalar level, Scalar res, int direction) {
  struct Cell { Scalar a, b; };
  std::vector<Cell> stack{{a, b}};
  while (!stack.empty()) {
    const Cell c = stack.back();
    stack.pop_back();
    const Scalar fa = R.derivative(c.a, 0) - ref, fb = R.derivative(c.b, 0) - ref;
    const Scalar near = direction > 0 ? fa : fb;
    if (std::abs(near) > level) return direction > 0 ? c.a : c.b;
    const Scalar h = c.b - c.a;
    const Scalar pad = R.abs_bound(c.a, c.b, 2) * h * h / 8;
    if (std::max(std::abs(fa), std::abs(fb)) + pad <= level) continue;
    if (h < res) {
      // the crossing (or an undecided stretch) lies in this cell, after its
      // near end, which is clear: return the near end, so the returned point
      // keeps |f − ref| ≤ level on its side, and is within res of the crossing
      return direction > 0 ? c.a : c.b;
    }
    const Scalar m = (c.a + c.b) / 2;
    if (direction > 0) { stack.push_back({m, c.b}); stack.push_back({c.a, m}); }
    else { stack.push_back({c.a, m}); stack.push_back({m, c.b}); }
  }
  return std::numeric_limits<Scalar>::quiet_NaN();
}

}  // namespace detail

/// t_s, t_f and θ_a for the inversion `inv` (section III.B), times to `resolution` (s).
template <class Scalar>
Truncation<Scalar> truncate(const ExactInversion<Scalar>& inv, Scalar eps0, Scalar eps1,
                            Scalar resolution = Scalar(1e-9)) {
  flexinv::detail::require_positive("eps0", eps0);
  flexinv::detail::require_positive("eps1", eps1);
  flexinv::detail::require_positive("resolution", resolution);
  Truncation<Scalar> tr;
  tr.eps0 = eps0;
  tr.eps1 = eps1;
  const Scalar tau = inv.tau(), res = resolution / tau;
  // t_0: first time |θ| > ε0 going forward from −∞ (left region, then middle, then right)
  const Scalar SL = detail::tail_extent(inv.left(), 0, eps0 / 2, -1);
  const Scalar SR = detail::tail_extent(inv.right(), 0, eps1 / 2, +1);
  Scalar s0 = std::numeric_limits<Scalar>::quiet_NaN();
  if (SL > 0) s0 = detail::first_exceedance(inv.left(), -SL, Scalar(0), Scalar(0), eps0, res, +1);
  if (std::isnan(s0)) s0 = detail::first_exceedance(inv.middle(), Scalar(0), Scalar(1), Scalar(0), eps0, res, +1);
  tr.t_s = std::isnan(s0) ? Scalar(0) : std::min(Scalar(0), s0 * tau);
  // t_f: last time |θ − θ_f| > ε1 going backward from +∞
  const Scalar thf = inv.theta_f();
  Scalar s1 = std::numeric_limits<Scalar>::quiet_NaN();
  if (SR > 0) s1 = detail::first_exceedance(inv.right(), Scalar(1), Scalar(1) + SR, thf, eps1, res, -1);
  if (std::isnan(s1)) s1 = detail::first_exceedance(inv.middle(), Scalar(0), Scalar(1), thf, eps1, res, -1);
  if (std::isnan(s1) && SL > 0) s1 = detail::first_exceedance(inv.left(), -SL, Scalar(0), thf, eps1, res, -1);
  tr.t_f = std::isnan(s1) ? tr.t_s : s1 * tau;
  tr.jump_bound = std::max(eps0, eps1);
  // θ_a as pieces [t_s, 0), [0, τ), [τ, t_f) clipped to [t_s, t_f], then θ_f
  using Term = lti::ExpPolyTerm<Scalar>;
  std::vector<Scalar> breaks;
  std::vector<Vector<Scalar>> polys;
  std::vector<std::vector<Term>> exps;
  auto add_piece = [&](const ExpPolyRegion<Scalar>& R, Scalar t0, Scalar t1) {
    if (!(t1 > t0)) return;
    // polynomial in s = t/τ → local time u = t − t0: Taylor shift to t0/τ, scale by τ^−k
    const Eigen::Index n = std::max<Eigen::Index>({Eigen::Index(1), R.poly.size(), R.poly1.size()});
    const Scalar s0v = t0 / tau;
    auto shifted = [&](const Vector<Scalar>& q, Scalar at) {
      Vector<Scalar> c = Vector<Scalar>::Zero(n);
      c.head(q.size()) = q;
      for (Eigen::Index i = 0; i + 1 < n; ++i)
        for (Eigen::Index j = n - 2; j >= i; --j) c[j] += at * c[j + 1];
      return c;
    };
    Vector<Scalar> c = shifted(R.poly, s0v);
    if (R.poly1.size() > 0) c += shifted(R.poly1, s0v - 1);
    Scalar sc = 1;
    for (Eigen::Index k = 0; k < n; ++k) {
      c[k] *= sc;
      sc /= tau;
    }
    std::vector<Term> terms;
    for (const auto& t : R.terms)
      terms.push_back(Term{t.weight * t.coefficient * std::exp(t.rate * (s0v - t.anchor)),
                           t.rate / tau, 0});
    breaks.push_back(t0);
    polys.push_back(std::move(c));
    exps.push_back(std::move(terms));
  };
  add_piece(inv.left(), tr.t_s, std::min(Scalar(0), tr.t_f));
  add_piece(inv.middle(), std::max(Scalar(0), tr.t_s), std::min(tau, tr.t_f));
  add_piece(inv.right(), std::max(tau, tr.t_s), tr.t_f);
  Scalar last = tr.t_f;
  if (!breaks.empty() && last <= breaks.back()) last = breaks.back() + resolution;
  breaks.push_back(last);
  polys.push_back(Vector<Scalar>::Constant(1, thf));
  exps.push_back({});
  tr.polynomial_part = lti::PiecewisePolynomial<Scalar>::from_pieces(breaks, polys);
  tr.exponential_part = lti::ExpPolySignal<Scalar>(std::move(breaks), std::move(exps));
  return tr;
}

}  // namespace flexinv::inversion
