#pragma once
/// \file inversion/min_time.hpp
/// Minimum-time transition τ* under hub limits (Piazzi & Visioli, problem
/// (14)–(17) and the bisection of section III.B), and the truncation with
/// ε0, ε1 giving the preaction t_s ≤ 0, the settling time t_f and θ_a(t; τ*).

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/lti/exp_poly.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/progress.hpp"
#include "flexinv/settings.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// The constraints (15)–(17) plus an optional jerk bound. The four limits are
/// required (no default: they belong to the problem); validate_problem() names a
/// missing one.
template <class Scalar = double>
struct HubLimits {
  static constexpr Scalar unset = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar theta_min = unset;       ///< θ_p < min(0, θ_f): undershoot limit (rad); required
  Scalar theta_max = unset;       ///< θ_n > max(0, θ_f): overshoot limit (rad); required
  Scalar theta_dot_max = unset;   ///< θ̇max > 0 (rad/s); required
  Scalar theta_ddot_max = unset;  ///< θ̈max > 0 (rad/s²); required
  /// θ⃛max (rad/s³); +inf (the default) leaves the jerk free.
  Scalar theta_dddot_max = std::numeric_limits<Scalar>::infinity();
  /// True when a jerk bound is set.
  bool has_jerk() const { return std::isfinite(theta_dddot_max); }
  /// Symmetric bound of derivative d ≥ 1 (θ̇max, θ̈max, θ⃛max).
  Scalar symmetric(int d) const { return d == 1 ? theta_dot_max : (d == 2 ? theta_ddot_max : theta_dddot_max); }
};

/// Names of the constraints, index = derivative order.
inline constexpr std::array<const char*, 4> constraint_names = {"position", "velocity",
                                                                 "acceleration", "jerk"};

/// Settings of the τ* search (documented defaults; every loop of the search is bounded:
/// see the ranges enforced by minimum_time).
template <class Scalar = double>
struct MinTimeSettings {
  Scalar tau_initial = 1;            ///< first τ tried for the bracket (s), in [1e-9, tau_cap]; default 1
  Scalar growth = 2;                 ///< λ in [1.01, 1e3]: τ_max grows by this until feasible; default 2
  /// ε: final bracket width (s), > 0; default 1e-6. Any positive value terminates: bisection
  /// also stops when no double lies strictly inside the bracket.
  Scalar tau_tolerance = Scalar(1e-6);
  Scalar tau_cap = Scalar(1e4);      ///< no feasible τ up to this (≤ 1e9 s): status infeasible; default 1e4
  /// Optional extra grid of τ values below the bisection result checked for an earlier
  /// feasible island, in [0, 1e4]; default 0 (the certificate below supersedes it, so
  /// more points only cost time: 1e4 certified checks already take seconds).
  int scan_points = 0;
  /// Prove minimality (Minimality::Certified) by branch and bound on τ; default true.
  bool certify = true;
  /// Most τ-intervals the certificate may use before giving up (Minimality::Uncertified);
  /// default 5000.
  long certificate_max_steps = 5000;
  /// The result's status becomes Inaccurate when the predicted tip error of the
  /// inversion at τ* (InversionAccuracy::relative_tip_error) exceeds this; default 1e-6.
  Scalar max_relative_tip_error = Scalar(1e-6);
  /// Settings of every certified check; default ExtremaSettings' except initial_cells = 4
  /// (not 16): the adaptive splitting puts cells where a limit is near, and a constraint far
  /// from its limit is then proved with 5 evaluations per span instead of 17 (the decisions
  /// are certified either way: the same τ*, about half the evaluations per feasible τ).
  ExtremaSettings<Scalar> extrema{.initial_cells = 4};
  /// Called after every feasibility check (stages "bracket", "bisection") and every
  /// certificate step ("certificate"), figure = the τ checked (s); default: none.
  ProgressCallback progress{};

  /// The field descriptors (settings.hpp): the ranges minimum_time enforces. tau_cap
  /// ≤ 1e9 s (a slower transition is not a motion) and growth ≥ 1.01 bound the
  /// bracket to log(1e9 / 1e-9) / log(1.01) < 4200 steps whatever the values; any
  /// tau_tolerance > 0 terminates (the bisection also stops at adjacent doubles);
  /// scan_points ≤ 1e4 bounds the optional scan. The scenario files take these ranges.
  static constexpr const char* settings_name = "MinTimeSettings";
  static constexpr auto fields() {
    using S = MinTimeSettings;
    return std::tuple{
        field("tau_initial", &S::tau_initial, closed(1e-9, 1e9), "s", "first tau tried for the bracket (<= tau_cap)"),
        field("growth", &S::growth, closed(1.01, 1e3), "", "bracket growth factor lambda",
              "a smaller factor needs too many bracket steps; 2 is the usual choice"),
        field("tau_tolerance", &S::tau_tolerance, above(0), "s", "final bracket width (< tau_cap)"),
        field("tau_cap", &S::tau_cap, above(0, 1e9), "s", "largest tau searched (no feasible tau up to it: infeasible)",
              "a transition slower than 1e9 s is not a motion"),
        field("scan_points", &S::scan_points, closed(0, 1e4), "",
              "grid points below tau* checked for an earlier feasible tau (0: off)"),
        flag("certify", &S::certify, "prove minimality by branch and bound on tau"),
        field("certificate_max_steps", &S::certificate_max_steps, at_least(1), "",
              "most tau-intervals the certificate may use before giving up"),
        field("max_relative_tip_error", &S::max_relative_tip_error, above(0), "",
              "status inaccurate above this predicted relative tip error of the inversion at tau*"),
    };
  }
  /// tau_initial <= tau_cap, tau_tolerance < tau_cap.
  void check_relations(const SettingNames& n) const {
    if (!(tau_initial <= tau_cap))
      n.fail("tau_initial", tau_initial, flexinv::detail::message("must be <= ", n.key("tau_cap"), " (", tau_cap, ")"));
    if (!(tau_tolerance < tau_cap))
      n.fail("tau_tolerance", tau_tolerance, flexinv::detail::message("must be < ", n.key("tau_cap"), " (", tau_cap, ")"));
  }
};

/// How far the returned τ* is known to be the smallest feasible τ.
enum class Minimality {
  /// Proved: every τ in (0, certified_below] is infeasible, certified_below ≥ τ* − ε_c
  /// (ε_c = max(tau_tolerance, 2⁻⁴⁰ τ*)), by the small-τ bound below certificate_floor and
  /// branch and bound on τ above it (no sampling in τ).
  Certified,
  /// The certificate could not be completed (an undecided check, a step below the
  /// resolution of doubles, or the step budget): only τ* − ε is known infeasible.
  Uncertified,
  /// certify was false: τ* is the bisection (and optional scan) result only.
  BisectionOnly,
};

/// How the τ* search ended (see docs/conventions.md: a numerical outcome is a status).
enum class MinTimeStatus {
  /// τ* feasible (certified) and τ* − ε infeasible (certified).
  solved,
  /// Some check during the search could not decide (rounding or cells below min_cell;
  /// counted as infeasible); τ* is certified feasible, or NaN when no τ ≤ tau_cap was
  /// (then tau_infeasible is the largest τ tried, as for infeasible, but nothing is proved
  /// infeasible). The message says which setting to change (MinTimeSettings.extrema.min_cell).
  undecided,
  /// The inversion at τ* is predicted to miss the tip by more than
  /// max_relative_tip_error (see accuracy and message); τ* is certified feasible.
  inaccurate,
  /// No τ ≤ tau_cap satisfies the hub limits: tau_star is NaN, tau_infeasible the
  /// largest τ tried; relax the limits or raise MinTimeSettings.tau_cap.
  infeasible,
};

/// "solved", "undecided", "inaccurate" or "infeasible".
inline const char* to_string(MinTimeStatus s) {
  switch (s) {
    case MinTimeStatus::solved: return "solved";
    case MinTimeStatus::undecided: return "undecided";
    case MinTimeStatus::inaccurate: return "inaccurate";
    case MinTimeStatus::infeasible: return "infeasible";
  }
  return "unknown";
}

/// Result of the τ* search.
template <class Scalar = double>
struct MinTimeResult {
  using Status = MinTimeStatus;
  Status status = Status::solved;
  std::string message;          ///< what limited the result (empty when solved and Certified)
  /// True when status is solved (every guarantee of the search holds).
  bool ok() const { return status == Status::solved; }
  Scalar tau_star = 0;          ///< τ* (s), certified feasible (NaN when infeasible)
  Scalar tau_infeasible = 0;    ///< τ* − (≤ ε): a τ that fails (s)
  std::string active_constraint;  ///< first constraint failing at tau_infeasible
  std::vector<std::string> violated_below;  ///< every constraint failing at tau_infeasible
  Minimality minimality = Minimality::BisectionOnly;
  Scalar certified_below = 0;   ///< every τ ≤ this is certified infeasible (s)
  Scalar certificate_floor = 0; ///< every τ ≤ this is infeasible by the small-τ bound (s)
  long certificate_steps = 0;   ///< τ-intervals of the branch and bound
  int restarts = 0;             ///< earlier feasible islands found (by scan or certificate)
  long undecided_checks = 0;    ///< certified checks that could not decide
  long budget_limited_checks = 0;  ///< of those, checks that spent extrema.max_evaluations
  Scalar scan_spacing = 0;      ///< spacing of the optional scan grid below τ* (s)
  bool scan_moved = false;      ///< the scan found an earlier feasible island
  int bracket_steps = 0;        ///< growth steps for the initial τ_max
  int iterations = 0;           ///< bisection iterations (all phases)
  long constraint_checks = 0;   ///< certified bound checks (one per constraint and τ)
  long evaluations = 0;         ///< closed-form evaluations of θ and derivatives
  InversionAccuracy<Scalar> accuracy{};  ///< predicted accuracy of the inversion at τ*
  double wall_time_s = 0;       ///< wall time of the search
};

/// Checks Proposition 3's conditions, that every limit is set, and the order l; throws
/// InvalidArgument / NotApplicable naming what to change.
template <class Scalar>
void validate_problem(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                      const HubLimits<Scalar>& lim) {
  traj::TransitionPolynomial<Scalar>::validate_order(order);
  flexinv::detail::require_finite("y1", y1);
  flexinv::detail::require(y1 != Scalar(0), "y1 must be nonzero (got 0): nothing to move");
  const std::pair<const char*, Scalar> fields[] = {{"theta_min", lim.theta_min}, {"theta_max", lim.theta_max},
                                                   {"theta_dot_max", lim.theta_dot_max},
                                                   {"theta_ddot_max", lim.theta_ddot_max}};
  for (const auto& [name, v] : fields)
    flexinv::detail::require(!std::isnan(v), "HubLimits.", name,
                             " is not set: the hub limits belong to the problem and have no default; set "
                             "theta_min, theta_max, theta_dot_max and theta_ddot_max (Piazzi & Visioli (15)–(17))");
  flexinv::detail::require_finite("HubLimits.theta_min", lim.theta_min);
  flexinv::detail::require_finite("HubLimits.theta_max", lim.theta_max);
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

/// Lower and upper limits of constraint d.
template <class Scalar>
std::pair<Scalar, Scalar> constraint_window(const HubLimits<Scalar>& lim, int d) {
  if (d == 0) return {lim.theta_min, lim.theta_max};
  return {-lim.symmetric(d), lim.symmetric(d)};
}

namespace detail {

/// Where d^dθ/ds^d of region R has a critical point near s0: up to 4 Newton steps on
/// f^(d+1) (f^(d+2) as the slope), kept inside [lo, hi] (the region's closure); s0 when a
/// step fails. Plain evaluations (no error bound): it only chooses where to look.
template <class Scalar>
Scalar nearby_extremum(const ExpPolyRegion<Scalar>& R, int d, Scalar s0, Scalar lo, Scalar hi, long& evaluations) {
  Scalar s = s0;
  for (int it = 0; it < 4; ++it) {
    const Scalar f1 = R.derivative(s, d + 1), f2 = R.derivative(s, d + 2);
    evaluations += 2;
    if (!(f2 != 0) || std::isnan(f1)) break;
    const Scalar next = std::clamp(s - f1 / f2, lo, hi);
    if (std::isnan(next)) break;
    const bool done = std::abs(next - s) <= Scalar(1e-13) * (1 + std::abs(s));
    s = next;
    if (done) break;
  }
  return s;
}

/// The closure [lo, hi] in s of the region holding s (left (−∞, 0], middle [0, 1], right [1, ∞)).
template <class Scalar>
std::pair<Scalar, Scalar> region_span(const ExactInversion<Scalar>& inv, Scalar s) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const auto& R = inv.region_at(s);
  if (&R == &inv.left()) return {-inf, Scalar(0)};
  if (&R == &inv.middle()) return {Scalar(0), Scalar(1)};
  return {Scalar(1), inf};
}

/// A certain violation of lo ≤ θ^(d) ≤ hi near the normalized time s0 (a violation found at a
/// nearby τ): the critical point of θ^(d) near s0 (nearby_extremum) is evaluated with its
/// rounding bound and accepted only when it lies outside the outer window of check_bounds
/// (the same test as check_bounds' Violated). Returns that s, or NaN when it proves nothing
/// (the caller then runs check_bounds).
template <class Scalar>
Scalar probe_violation(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi, Scalar s0, long& evaluations) {
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  if (!(scale > 0) || !(scale < std::numeric_limits<Scalar>::infinity())) return nan;
  const Scalar ds = scale_rounding<Scalar>(d);
  const Scalar los_out = outward(lo / scale, 2 * ds, false), his_out = outward(hi / scale, 2 * ds, true);
  const auto& R = inv.region_at(s0);
  const auto [a, b] = region_span(inv, s0);
  const Scalar s = nearby_extremum(R, d, s0, a, b, evaluations);
  auto violates = [&](Scalar at) {
    Scalar err;
    const Scalar v = R.derivative(at, d, err);
    ++evaluations;
    return !std::isnan(v) && !std::isnan(err) && (v - err > his_out || v + err < los_out);
  };
  if (violates(s)) return s;
  // a peak at a region's end (θ^(d+1) jumps there) is no critical point: s0 itself
  return s != s0 && violates(s0) ? s0 : nan;
}

/// Where to look for the violation next time: the critical point of θ^(d) near s0
/// (nearby_extremum), or s0 itself when its plain excess max(f − hi, lo − f) is larger there
/// (a peak at a region's end). Plain evaluations: it only chooses where to look.
template <class Scalar>
Scalar peak_near(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi, Scalar s0, long& evaluations) {
  const auto [a, b] = region_span(inv, s0);
  const auto& R = inv.region_at(s0);
  const Scalar s = nearby_extremum(R, d, s0, a, b, evaluations);
  if (s == s0) return s;
  const Scalar sc = std::pow(inv.tau(), Scalar(-d));
  const Scalar v0 = R.derivative(s0, d) * sc, v1 = R.derivative(s, d) * sc;
  evaluations += 2;
  return std::max(v1 - hi, lo - v1) >= std::max(v0 - hi, lo - v0) ? s : s0;
}

}  // namespace detail

/// Certified check of every constraint at τ; returns the failing derivative
/// orders (empty: feasible). `undecided` is set when a check could not decide
/// (counted as failing; also counted in stats.undecided_checks). With `all` false it
/// stops at the first failure. `hints` (optional, 4 normalized times, NaN = none): where
/// each constraint was last violated (at a nearby τ); a certain violation there (probed
/// at the nearby extremum, detail::probe_violation) decides that constraint without the
/// cell search, and every violation found updates its hint. The outcome is that of the
/// checks without hints, except that a probe can turn an Undecided into a certain violation.
template <class Scalar>
std::vector<int> failing_constraints(const ExactInversion<Scalar>& inv, const HubLimits<Scalar>& lim,
                                     const ExtremaSettings<Scalar>& es, bool all,
                                     MinTimeResult<Scalar>& stats, bool* undecided = nullptr,
                                     Scalar* hints = nullptr) {
  std::vector<int> fail;
  const int nd = lim.has_jerk() ? 4 : 3;
  // acceleration first: it is the usual active constraint (cheap early exit)
  const int sequence[4] = {2, 1, 0, 3};
  for (int i = 0; i < 4; ++i) {
    const int d = sequence[i];
    if (d >= nd) continue;
    const auto [lo, hi] = constraint_window(lim, d);
    ++stats.constraint_checks;
    if (hints && !std::isnan(hints[d])) {
      const Scalar at = detail::probe_violation(inv, d, lo, hi, hints[d], stats.evaluations);
      if (!std::isnan(at)) {
        hints[d] = at;
        fail.push_back(d);
        if (!all) break;
        continue;
      }
    }
    Scalar at = std::numeric_limits<Scalar>::quiet_NaN();
    const long before = stats.evaluations;
    const BoundCheck c = check_bounds(inv, d, lo, hi, es, &stats.evaluations, &at);
    if (hints && c == BoundCheck::Violated && !std::isnan(at))
      hints[d] = detail::peak_near(inv, d, lo, hi, at, stats.evaluations);
    if (c == BoundCheck::Holds) continue;
    if (c == BoundCheck::Undecided) {
      ++stats.undecided_checks;
      if (stats.evaluations - before >= es.max_evaluations) ++stats.budget_limited_checks;
      if (undecided) *undecided = true;
    }
    fail.push_back(d);
    if (!all) break;
  }
  return fail;
}

/// The same check of the inversion at τ, built from the expansion (see above).
template <class Scalar>
std::vector<int> failing_constraints(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                                     const HubLimits<Scalar>& lim, Scalar tau,
                                     const ExtremaSettings<Scalar>& es, bool all,
                                     MinTimeResult<Scalar>& stats, bool* undecided = nullptr,
                                     Scalar* hints = nullptr) {
  const ExactInversion<Scalar> inv(e, traj::TransitionPolynomial<Scalar>(order, y1, tau));
  return failing_constraints(inv, lim, es, all, stats, undecided, hints);
}

namespace detail {

/// Rigorous upper bound of sup over s ∈ [0, 1] of |q^(k)| for a polynomial q given
/// in σ = s − 1/2 (coefficients within qe): 32 cells, Taylor bounds on each.
template <class Scalar>
Scalar sup_poly_bound(const Vector<Scalar>& q, const Vector<Scalar>& qe, int k) {
  Scalar b = 0;
  for (int c = 0; c < 32; ++c) {
    const Scalar mid = Scalar(-0.5) + (Scalar(c) + Scalar(0.5)) / 32;
    b = std::max(b, poly_abs_bound(q, qe, mid, Scalar(1) / 64 * (1 + Scalar(1e-12)), k));
  }
  return b;
}

/// Constants of the τ-certificate for order l: A[k] ≥ sup |p^(k)|, a[k] ≤ sup |p^(k)|
/// (attained) on [0, 1], p the transition polynomial of eq. (7), kept in σ = s − 1/2 with its
/// coefficient bounds (p, pe).
template <class Scalar>
struct CertificateConstants {
  std::vector<Scalar> A, a;
  Vector<Scalar> p, pe;
  explicit CertificateConstants(int l) {
    p = traj::TransitionPolynomial<Scalar>::centered_coefficients(l);
    pe = p.array().abs().matrix() * rounding_gamma<Scalar>(4.0 * l + 8.0);
    for (int k = 0; k <= l + 1; ++k) {
      A.push_back(sup_poly_bound(p, pe, k));
      // attained: the largest |p^(k)| on a 257-point grid, minus its rounding bound
      Scalar best = 0;
      for (int i = 0; i <= 256; ++i) {
        Scalar err;
        const Scalar v = poly_derivative_with_error(p, pe, Scalar(-0.5) + Scalar(i) / 256, k, err);
        best = std::max(best, std::abs(v) - err);
      }
      a.push_back(best);
    }
  }
  /// The constants of order l (0 ≤ l ≤ traj::max_transition_order), built once per process
  /// and order (they depend on l only; about 17 µs at l = 2, 1 ms at l = 12) and shared by
  /// every search (thread-safe: one std::call_once per order).
  static const CertificateConstants& cached(int l) {
    traj::TransitionPolynomial<Scalar>::validate_order(l);
    constexpr std::size_t n = std::size_t(traj::max_transition_order) + 1;
    static std::array<std::once_flag, n> once;
    static std::array<std::optional<CertificateConstants>, n> table;
    std::call_once(once[std::size_t(l)], [&] { table[std::size_t(l)].emplace(l); });
    return *table[std::size_t(l)];
  }
  /// Upper bound of |p^(k)(s)| at one s (p ≡ 0 before 0 and ≡ 1 after 1).
  Scalar abs_at(Scalar s, int k) const {
    if (s < 0) return 0;
    if (s > 1) return k == 0 ? Scalar(1) : Scalar(0);
    Scalar err;
    const Scalar v = poly_derivative_with_error(p, pe, s - Scalar(0.5), k, err);
    return (std::abs(v) + err) * (1 + rounding_gamma<Scalar>(2.0));
  }
};

/// Plant quantities of the certificate: |P_j| bounds (upper, and lower for j = r), and
/// per mode w|ρ| (upper), |Re z| (lower), |z| (upper) and the side (unstable: anti-causal).
template <class Scalar>
struct CertificatePlant {
  std::vector<Scalar> P_up;
  Scalar Pr_low = 0;
  std::vector<Scalar> rho_up, re_z, abs_z;
  std::vector<bool> unstable;
  explicit CertificatePlant(const InverseExpansion<Scalar>& e) {
    const Scalar g = rounding_gamma<Scalar>(e.error_depth);
    for (Eigen::Index j = 0; j < e.direct.size(); ++j) {
      const Scalar err = g * (e.direct_shadow.size() > j ? e.direct_shadow[j] : std::abs(e.direct[j]));
      P_up.push_back((std::abs(e.direct[j]) + err) * (1 + rounding_gamma<Scalar>(2.0)));
      if (j + 1 == e.direct.size()) Pr_low = (std::abs(e.direct[j]) - err) * (1 - rounding_gamma<Scalar>(2.0));
    }
    for (const auto& m : e.modes) {
      rho_up.push_back(m.weight * std::abs(m.residue) * (1 + e.residue_error_rel + rounding_gamma<Scalar>(2.0)));
      re_z.push_back(std::abs(std::real(m.zero)) * (1 - rounding_gamma<Scalar>(2.0)));
      abs_z.push_back(std::abs(m.zero) * (1 + rounding_gamma<Scalar>(2.0)));
      unstable.push_back(m.unstable);
    }
  }
};

/// Upper bound of sup over τ ∈ [a, b] (0 < a ≤ b) of |∂²/∂τ² θ^(d)(sτ; τ)| at a fixed
/// normalized time s. In s, θ^(d)(sτ; τ) = y1 [Σ_j P_j τ^−(j+d) p^(j+d)(s) +
/// Σ_i w Re(ρ_i τ^(1−d) X_i(z_i τ))] with X(λ) = ∫_0^∞ e^{λu} p^(d)(s − u) du for a stable
/// zero (x' = λx + p, causal) and −∫_0^∞ e^{−λu} p^(d)(s + u) du for an unstable one; so
/// |∂_λ^q X| ≤ A_d ∫_{u0}^{u1} u^q e^{−|Re z| a u} du (bounded below), the support [u0, u1]
/// of p^(d)(s ∓ u) in u being known from s. The direct part is differentiated exactly; each
/// mode takes the smallest of its equivalent forms (see the loop). Rigorous for the exact
/// closed form: |P_j|, w|ρ|, |z| are the rounding-covered bounds of CertificatePlant, A those
/// of CertificateConstants, and the sum is rounded up by γ.
template <class Scalar>
Scalar tau_curvature(const CertificatePlant<Scalar>& P, const CertificateConstants<Scalar>& K, Scalar y1,
                     int d, Scalar s, Scalar a, Scalar b) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  // max(a^ex, b^ex) for 0 < a ≤ b: b^ex for ex ≥ 0, a^ex below, by products (a table of
  // (1/a)^n; ≤ n + 1 roundings each, covered by the factor γ(E + 2) at the end) instead of pow
  const int E = int(K.A.size()) + int(P.P_up.size()) + d + 4;  // largest −ex used below
  constexpr int cap = 96;
  Scalar ia[cap], bp[3];
  const int En = std::min(E, cap - 1);
  ia[0] = 1;
  const Scalar inv_a = 1 / a;
  for (int n = 1; n <= En; ++n) ia[n] = ia[n - 1] * inv_a;
  bp[0] = 1; bp[1] = b; bp[2] = b * b;
  // |p^(k)(s)| bounds, k = d .. l + 1 (each used by the direct part and by every mode)
  Scalar pabs[cap];
  const int nk = std::min(int(K.A.size()), cap);
  for (int k = d; k < nk; ++k) pabs[k] = K.abs_at(s, k);
  auto abs_at = [&](int k) { return k < nk ? pabs[k] : K.abs_at(s, k); };
  auto powmax = [&](int ex) {
    if (ex >= 0) return ex <= 2 ? bp[ex] : std::pow(b, Scalar(ex));
    return -ex <= En ? ia[-ex] : std::pow(a, Scalar(ex));
  };
  Scalar M = 0;
  for (std::size_t j = 0; j < P.P_up.size(); ++j) {
    const int k = int(j) + d;
    M += P.P_up[j] * Scalar(k) * Scalar(k + 1) * powmax(-(k + 2)) * abs_at(k);
  }
  for (std::size_t i = 0; i < P.rho_up.size(); ++i) {
    const Scalar re = P.re_z[i], az = P.abs_z[i];
    // |∂_τ² (c τ^m X_k(zτ))| over [a, b], X_k the kernel integral of p^(k) (see above)
    auto form = [&](Scalar c, int m, int k) {
      // support [u0, u1] of p^(k)(s − u) (stable) or p^(k)(s + u) (unstable) for u ≥ 0
      Scalar u0 = 0, u1 = inf;
      if (!P.unstable[i]) {
        if (s <= 0) return Scalar(0);  // causal mode: zero before the motion starts
        u1 = s;
        if (k >= 1) u0 = std::max(Scalar(0), s - 1);
      } else {
        if (k >= 1) {
          if (s >= 1) return Scalar(0);  // anti-causal: p^(k) ≡ 0 after the motion ends
          u1 = 1 - s;
        }
        u0 = std::max(Scalar(0), -s);
      }
      // ∫_{u0}^{u1} u^q e^{−c u} du (c = |Re z| a) ≤ e^{−c u0} min((u1^(q+1) − u0^(q+1))/(q+1),
      // Σ_i C(q, i) u0^(q−i) i!/c^(i+1)) (the second: u = u0 + v over v ≥ 0)
      const Scalar rl = re * a, decay = std::exp(-rl * u0);
      const Scalar g0 = rl > 0 ? 1 / rl : inf, g1 = rl > 0 ? 1 / (rl * rl) : inf, g2 = rl > 0 ? 2 / (rl * rl * rl) : inf;
      const Scalar gam[3] = {g0, u0 * g0 + g1, u0 * u0 * g0 + 2 * u0 * g1 + g2};
      Scalar Bk[3];
      Scalar p1 = u1, p0 = u0;  // u1^(q+1), u0^(q+1)
      for (int q = 0; q < 3; ++q) {
        const Scalar span = u1 < inf ? (p1 - p0) / Scalar(q + 1) : inf;
        Bk[q] = K.A[std::size_t(k)] * decay * std::min(gam[q], span);
        p1 *= u1;
        p0 *= u0;
      }
      return c * (std::abs(Scalar(m * (m - 1))) * powmax(m - 2) * Bk[0] +
                  2 * std::abs(Scalar(m)) * powmax(m - 1) * az * Bk[1] + powmax(m) * az * az * Bk[2]);
    };
    // ρ τ^(1−d) X_d, or, from x^(d) = (x^(d+1) − p^(d))/λ applied k times,
    // (ρ/z^k) τ^(1−d−k) X_(d+k) − Σ_{j<k} (ρ/z^(j+1)) τ^(−d−j) p^(d+j)(s) (k ≤ l + 1 − d, p^(l+1)
    // bounded): each 1/λ takes a factor |z| off the τ-derivatives, and the polynomial terms are
    // exact; the form with the smallest bound is used
    const Scalar iz = (1 + rounding_gamma<Scalar>(4.0)) / (az * (1 - rounding_gamma<Scalar>(4.0)));  // ≥ 1/|z|
    const int kmax = int(K.A.size()) - 1 - d;
    Scalar best = form(P.rho_up[i], 1 - d, d), c = P.rho_up[i], poly = 0;
    for (int k = 1; k <= kmax; ++k) {
      c *= iz;  // |ρ|/|z|^k
      const int j = k - 1;
      poly += c * Scalar(d + j) * Scalar(d + j + 1) * powmax(-d - j - 2) * abs_at(d + j);
      best = std::min(best, form(c, 1 - d - k, d + k) + poly);
    }
    M += best;
  }
  return M * std::abs(y1) *
         (1 + rounding_gamma<Scalar>(4.0 * double(P.P_up.size() + P.rho_up.size()) + 64.0 + double(E) + 2.0));
}

/// Upper bound of sup over τ ∈ [a, b] (0 < a ≤ b) of |∂³/∂τ³ θ^(d)(sτ; τ)| at a fixed normalized
/// time s: tau_curvature's bound one order higher (the remainder of the certificate's quadratic
/// interpolation in τ). Term by term as there: the direct part P_j τ^−(j+d) p^(j+d)(s) gives
/// (k)(k+1)(k+2) τ^−(k+3) |P_j p^(k)(s)| (k = j + d); a mode's form c τ^m X_k(zτ) gives
/// Σ_i C(3, i) |(m)_(3−i)| τ^(m−3+i) |z|^i |∂_λ^i X_k| ((m)_j the falling factorial) with
/// |∂_λ^i X_k| ≤ A_k e^{−c u0} min((u1^(i+1) − u0^(i+1))/(i+1), Σ_q C(i, q) u0^(i−q) q!/c^(q+1)),
/// c = |Re z| a; the polynomial terms (ρ/z^(j+1)) τ^(−d−j) p^(d+j)(s) of the forms k ≥ 1 give
/// (d+j)(d+j+1)(d+j+2) τ^−(d+j+3). Each mode takes the smallest of its forms; the sum is rounded
/// up by γ. Checked against 50-digit third differences (test_inversion_min_time).
template <class Scalar>
Scalar tau_third_derivative(const CertificatePlant<Scalar>& P, const CertificateConstants<Scalar>& K, Scalar y1,
                            int d, Scalar s, Scalar a, Scalar b) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const int E = int(K.A.size()) + int(P.P_up.size()) + d + 6;  // largest −ex used below
  constexpr int cap = 96;
  Scalar ia[cap];
  const int En = std::min(E, cap - 1);
  ia[0] = 1;
  const Scalar inv_a = 1 / a;
  for (int n = 1; n <= En; ++n) ia[n] = ia[n - 1] * inv_a;
  Scalar pabs[cap];
  const int nk = std::min(int(K.A.size()), cap);
  for (int k = d; k < nk; ++k) pabs[k] = K.abs_at(s, k);
  auto abs_at = [&](int k) { return k < nk ? pabs[k] : K.abs_at(s, k); };
  auto powmax = [&](int ex) {  // max(a^ex, b^ex)
    if (ex >= 0) return std::pow(b, Scalar(ex));
    return -ex <= En ? ia[-ex] : std::pow(a, Scalar(ex));
  };
  auto rising3 = [](int k) { return Scalar(k) * Scalar(k + 1) * Scalar(k + 2); };
  Scalar M = 0;
  for (std::size_t j = 0; j < P.P_up.size(); ++j) {
    const int k = int(j) + d;
    M += P.P_up[j] * rising3(k) * powmax(-(k + 3)) * abs_at(k);
  }
  for (std::size_t i = 0; i < P.rho_up.size(); ++i) {
    const Scalar re = P.re_z[i], az = P.abs_z[i];
    auto form = [&](Scalar c, int m, int k) {
      Scalar u0 = 0, u1 = inf;
      if (!P.unstable[i]) {
        if (s <= 0) return Scalar(0);
        u1 = s;
        if (k >= 1) u0 = std::max(Scalar(0), s - 1);
      } else {
        if (k >= 1) {
          if (s >= 1) return Scalar(0);
          u1 = 1 - s;
        }
        u0 = std::max(Scalar(0), -s);
      }
      const Scalar rl = re * a, decay = std::exp(-rl * u0);
      // ∫_{u0}^∞ u^q e^{−rl u} du · e^{rl u0} = Σ_i C(q, i) u0^(q−i) i!/rl^(i+1), q = 0..3
      Scalar g[4] = {inf, inf, inf, inf};
      if (rl > 0) {
        const Scalar f0 = 1 / rl, f1 = f0 / rl, f2 = 2 * f1 / rl, f3 = 3 * f2 / rl;  // i!/rl^(i+1)
        g[0] = f0;
        g[1] = u0 * f0 + f1;
        g[2] = u0 * u0 * f0 + 2 * u0 * f1 + f2;
        g[3] = u0 * u0 * u0 * f0 + 3 * u0 * u0 * f1 + 3 * u0 * f2 + f3;
      }
      Scalar Bk[4];
      Scalar p1 = u1, p0 = u0;
      for (int q = 0; q < 4; ++q) {
        const Scalar span = u1 < inf ? (p1 - p0) / Scalar(q + 1) : inf;
        Bk[q] = K.A[std::size_t(k)] * decay * std::min(g[q], span);
        p1 *= u1;
        p0 *= u0;
      }
      // ∂³(τ^m X(zτ)) = Σ_i C(3, i) (m)_(3−i) τ^(m−3+i) z^i X^(i)(zτ)
      const Scalar mm = Scalar(m);
      const Scalar f3 = std::abs(mm * (mm - 1) * (mm - 2)), f2 = std::abs(mm * (mm - 1)), f1 = std::abs(mm);
      return c * (f3 * powmax(m - 3) * Bk[0] + 3 * f2 * powmax(m - 2) * az * Bk[1] +
                  3 * f1 * powmax(m - 1) * az * az * Bk[2] + powmax(m) * az * az * az * Bk[3]);
    };
    const Scalar iz = (1 + rounding_gamma<Scalar>(4.0)) / (az * (1 - rounding_gamma<Scalar>(4.0)));  // ≥ 1/|z|
    const int kmax = int(K.A.size()) - 1 - d;
    Scalar best = form(P.rho_up[i], 1 - d, d), c = P.rho_up[i], poly = 0;
    for (int k = 1; k <= kmax; ++k) {
      c *= iz;
      const int j = k - 1;
      poly += c * rising3(d + j) * powmax(-d - j - 3) * abs_at(d + j);
      best = std::min(best, form(c, 1 - d - k, d + k) + poly);
    }
    M += best;
  }
  return M * std::abs(y1) *
         (1 + rounding_gamma<Scalar>(4.0 * double(P.P_up.size() + P.rho_up.size()) + 80.0 + double(E) + 2.0));
}

/// Certified margin by which θ^(d)(sτ) of `inv` lies above hi (side > 0) or below lo (side < 0)
/// at the normalized time s (> 0: certainly outside; rounding bound of the evaluation and of
/// τ^(−d) taken off).
template <class Scalar>
Scalar margin_at(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi, Scalar s, int side) {
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar ds = scale_rounding<Scalar>(d);
  Scalar err;
  const Scalar v = inv.region_at(s).derivative(s, d, err);
  if (std::isnan(v) || std::isnan(err)) return -std::numeric_limits<Scalar>::infinity();
  const Scalar up = outward((v + err) * scale, 2 * ds, true);
  const Scalar dn = outward((v - err) * scale, 2 * ds, false);
  return (side > 0 ? dn - hi : lo - up) -
         std::numeric_limits<Scalar>::epsilon() * (std::abs(hi) + std::abs(lo) + std::abs(v * scale));
}

/// margin_at's certified margin μ̃ together with `gap` ≥ μ − μ̃ (μ the exact margin): the
/// exact margin lies in [μ̃, μ̃ + gap] (the width of the evaluation's enclosure plus the
/// roundings of the subtractions). The quadratic interpolation of the certificate needs both
/// sides, its Lagrange weights being negative in places.
template <class Scalar>
Scalar margin_with_gap(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi, Scalar s, int side, Scalar& gap) {
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar ds = scale_rounding<Scalar>(d);
  Scalar err;
  const Scalar v = inv.region_at(s).derivative(s, d, err);
  gap = std::numeric_limits<Scalar>::infinity();
  if (std::isnan(v) || std::isnan(err)) return -std::numeric_limits<Scalar>::infinity();
  const Scalar up = outward((v + err) * scale, 2 * ds, true);
  const Scalar dn = outward((v - err) * scale, 2 * ds, false);
  const Scalar S = std::abs(hi) + std::abs(lo) + std::abs(v * scale);
  gap = (up - dn) * (1 + 2 * std::numeric_limits<Scalar>::epsilon()) + 4 * std::numeric_limits<Scalar>::epsilon() * S;
  return (side > 0 ? dn - hi : lo - up) - std::numeric_limits<Scalar>::epsilon() * S;
}

/// A certified lower bound of the exact margin μ over [a, b] from its enclosures at a, the
/// midpoint m and b (μ ∈ [μ̃_i, μ̃_i + g_i]) and M3 ≥ sup |μ‴| on [a, b]: μ ≥ p − R with p the
/// quadratic through the exact values and |R| ≤ M3/6 · max|(τ − a)(τ − m)(τ − b)| =
/// M3 h³/(72√3) (h = b − a); p ≥ p̃ − (g_a + g_b)/8 (p̃ through the μ̃_i: the end weights of
/// the Lagrange basis are ≥ −1/8 on [a, b], the middle one ≥ 0); min p̃ from its ends and its
/// vertex, less 1e-13 of the data's magnitude for the rounding of that minimum (≤ 80ε of it).
template <class Scalar>
Scalar quadratic_margin_bound(Scalar mu_a, Scalar g_a, Scalar mu_m, Scalar mu_b, Scalar g_b, Scalar M3, Scalar h) {
  const Scalar B = -3 * mu_a + 4 * mu_m - mu_b, C = 2 * mu_a - 4 * mu_m + 2 * mu_b;
  Scalar low = std::min(mu_a, mu_b);
  if (C > 0 && -B > 0 && -B < 2 * C) low = std::min(low, mu_a - B * B / (4 * C));
  const Scalar slack = Scalar(1e-13) * (std::abs(mu_a) + std::abs(mu_m) + std::abs(mu_b));
  return low - slack - (g_a + g_b) / 8 - M3 * h * h * h * Scalar(0.0080188) * (1 + Scalar(1e-12));
}

/// The largest τ_floor (found by bisection, certified at the returned value) such that
/// for every τ ≤ τ_floor the symmetric constraint d ≥ 1 fails: sup|θ^(d)| ≥
/// |y1| [|P_r| a_{r+d} τ^−(r+d) − Σ_{j<r} |P_j| A_{j+d} τ^−(j+d) − Σ w|ρ| A_d τ^(1−d)] > H_d,
/// where the bracket times τ^(r+d) is decreasing in τ. 0 when no such τ exists.
template <class Scalar>
Scalar small_tau_floor(const CertificatePlant<Scalar>& P, const CertificateConstants<Scalar>& K, Scalar y1,
                       int r, int d, Scalar H) {
  Scalar M = 0;
  for (Scalar v : P.rho_up) M += v;
  auto phi = [&](Scalar tau) {  // > 0 ⇒ every τ' ≤ τ violates constraint d (value × τ^(r+d)/|y1|)
    Scalar v = P.Pr_low * K.a[std::size_t(r + d)] * (1 - rounding_gamma<Scalar>(8.0));
    Scalar sub = 0;
    for (int j = 0; j < r; ++j) sub += P.P_up[std::size_t(j)] * K.A[std::size_t(j + d)] * std::pow(tau, Scalar(r - j));
    sub += M * K.A[std::size_t(d)] * std::pow(tau, Scalar(r + 1));
    sub += H / std::abs(y1) * std::pow(tau, Scalar(r + d));
    return v - sub * (1 + rounding_gamma<Scalar>(4.0 * r + 32.0));
  };
  Scalar lo = 0, hi = 1;
  if (!(phi(Scalar(1e-300)) > 0)) return 0;
  while (phi(hi) > 0 && hi < Scalar(1e12)) { lo = hi; hi *= 2; }
  if (lo == 0) lo = Scalar(1e-300);
  for (int it = 0; it < 200 && hi - lo > lo * Scalar(1e-9); ++it) {
    const Scalar mid = lo + (hi - lo) / 2;
    (phi(mid) > 0 ? lo : hi) = mid;
  }
  return lo;  // phi(lo) > 0 was evaluated
}

}  // namespace detail

/// τ* of problem (14)–(17) by bracket growth and a safeguarded bisection (section III.B;
/// steered by the known peaks' excess, ITP, every τ decided by the certified check), then (by
/// default) a certificate of minimality: every τ below τ* − ε_c is proved infeasible —
/// below certificate_floor by a bound of the direct part, above it by branch and bound
/// on τ: a witness (constraint d, normalized time s, side of the limit) outside its limit
/// by certified margins μ(a), μ(b) at both ends of [a, b] stays outside on all of it when
/// min(μ(a), μ(b)) > (b − a)²/8 · M₂, M₂ a rigorous bound of |∂²θ^(d)(sτ; τ)/∂τ²| on [a, b]
/// (detail::tau_curvature), or, with the margin at the midpoint too, when the quadratic
/// interpolant less M₃(b − a)³/(72√3) stays positive (detail::quadratic_margin_bound,
/// detail::tau_third_derivative; docs/optimal_inversion.md). A feasible τ met on the way restarts
/// the bisection below it. No τ ≤ tau_cap feasible:
/// status infeasible (not an exception: it depends on the data). Bad arguments throw
/// InvalidArgument / NotApplicable (validate_problem and the settings' ranges).
template <class Scalar>
MinTimeResult<Scalar> minimum_time(const InverseExpansion<Scalar>& e, int order, Scalar y1,
                                   const HubLimits<Scalar>& lim,
                                   const MinTimeSettings<Scalar>& s = {}) {
  const auto start = std::chrono::steady_clock::now();
  validate_problem(e, order, y1, lim);
  validate_settings(s);  // the ranges of MinTimeSettings::fields() and its relations
  MinTimeResult<Scalar> r;
  bool undecided = false;
  long steps = 0;
  const char* stage = "bracket";
  // where each constraint was last violated (normalized time): the next checks probe there first
  Scalar hints[4];
  std::fill(hints, hints + 4, std::numeric_limits<Scalar>::quiet_NaN());
  // what to change when a check could not decide: only a setting that lets the cells split
  // (a spent evaluation budget, or min_cell above the ExtremaSettings default); otherwise
  // rounding decides nothing more
  auto undecided_message = [&]() {
    const Scalar default_min_cell = ExtremaSettings<Scalar>{}.min_cell;
    std::string m = std::to_string(r.undecided_checks) + " certified check(s) could not decide (counted as infeasible): ";
    if (r.budget_limited_checks > 0)
      m += flexinv::detail::message(r.budget_limited_checks, " of them spent their evaluation budget MinTimeSettings.extrema.max_evaluations = ",
                                    s.extrema.max_evaluations, "; raise it");
    else if (s.extrema.min_cell > default_min_cell)
      m += flexinv::detail::message("cells may not be split below MinTimeSettings.extrema.min_cell = ", s.extrema.min_cell,
                                    "; lower it (the ExtremaSettings default is ", default_min_cell, ")");
    else
      m += flexinv::detail::message("rounding of the closed form dominates (extrema.min_cell = ", s.extrema.min_cell,
                                    " is already at most the default ", default_min_cell,
                                    "): no extrema setting decides these checks");
    return m;
  };
  // Steering of the bisection (it chooses where to check next and decides nothing): the
  // peaks of θ^(d) where a constraint was once violated (up to 4 per constraint, normalized
  // times), followed to their nearby extremum at each τ checked; g(τ) = the largest relative
  // excess max(θ^(d) − hi, lo − θ^(d))/max(|lo|, |hi|) over them (plain evaluations), > 0 where
  // a known peak violates, ≤ 0 where none does. Every peak found keeps steering, so a peak that
  // decides near τ* is followed even after another one was violated last.
  const int n_constraints = lim.has_jerk() ? 4 : 3;
  constexpr int peaks_per_constraint = 4;
  Scalar peaks[4][peaks_per_constraint];
  for (auto& row : peaks) std::fill(row, row + peaks_per_constraint, std::numeric_limits<Scalar>::quiet_NaN());
  auto steering = [&](const ExactInversion<Scalar>& inv) {
    Scalar g = -std::numeric_limits<Scalar>::infinity();
    for (int d = 0; d < n_constraints; ++d) {
      // a new violation point joins the peaks (unless one is within 1/256 in s)
      if (!std::isnan(hints[d])) {
        int k = 0;
        while (k < peaks_per_constraint && !std::isnan(peaks[d][k]) && std::abs(peaks[d][k] - hints[d]) > Scalar(1) / 256) ++k;
        if (k < peaks_per_constraint && std::isnan(peaks[d][k])) peaks[d][k] = hints[d];
      }
      const auto [clo, chi] = constraint_window(lim, d);
      const Scalar H = std::max(std::abs(clo), std::abs(chi)), scale = std::pow(inv.tau(), Scalar(-d));
      for (int k = 0; k < peaks_per_constraint && !std::isnan(peaks[d][k]); ++k) {
        const auto [a, b] = detail::region_span(inv, peaks[d][k]);
        const auto& R = inv.region_at(peaks[d][k]);
        // the nearby extremum, or the point itself when larger (a peak at a region's end,
        // where θ^(d+1) jumps, is no critical point)
        const Scalar at = detail::nearby_extremum(R, d, peaks[d][k], a, b, r.evaluations);
        const Scalar v0 = R.derivative(peaks[d][k], d) * scale, v1 = R.derivative(at, d) * scale;
        r.evaluations += 2;
        const Scalar g0 = std::max(v0 - chi, clo - v0) / H, g1 = std::max(v1 - chi, clo - v1) / H;
        if (g1 > g0) peaks[d][k] = at;
        if (!std::isnan(g0)) g = std::max(g, g0);
        if (!std::isnan(g1)) g = std::max(g, g1);
        // two peaks that met are one
        for (int q = 0; q < k; ++q)
          if (std::abs(peaks[d][q] - peaks[d][k]) <= Scalar(1) / 256) {
            std::copy(peaks[d] + k + 1, peaks[d] + peaks_per_constraint, peaks[d] + k);
            peaks[d][peaks_per_constraint - 1] = std::numeric_limits<Scalar>::quiet_NaN();
            --k;
            break;
          }
      }
    }
    return g;
  };
  // (τ, g(τ)) of every check, for the steering at the bracket's ends
  std::vector<std::pair<Scalar, Scalar>> steered;
  auto steering_at = [&](Scalar tau) {
    for (auto it = steered.rbegin(); it != steered.rend(); ++it)
      if (it->first == tau) return it->second;
    return std::numeric_limits<Scalar>::quiet_NaN();
  };
  auto feasible = [&](Scalar tau) {
    const ExactInversion<Scalar> inv(e, traj::TransitionPolynomial<Scalar>(order, y1, tau));
    const bool ok = failing_constraints(inv, lim, s.extrema, false, r, &undecided, hints).empty();
    steered.emplace_back(tau, steering(inv));
    flexinv::detail::report_progress(s.progress, stage, ++steps, 0, double(tau), start);
    return ok;
  };
  // small-τ floor: every τ ≤ floor violates a symmetric constraint (a bound, no search)
  const detail::CertificateConstants<Scalar>& K = detail::CertificateConstants<Scalar>::cached(order);
  const detail::CertificatePlant<Scalar> P(e);
  Scalar floor = 0;
  for (int d = 1; d <= (lim.has_jerk() ? 3 : 2); ++d)
    floor = std::max(floor, detail::small_tau_floor(P, K, y1, e.relative_degree, d, lim.symmetric(d)));
  r.certificate_floor = floor;
  // bracket: τ_max grows by λ until feasible; τ_min = largest infeasible seen (or the floor).
  // At most log(tau_cap/tau_initial)/log(λ) + 1 ≤ 4200 steps.
  Scalar tmin = floor, tmax = std::max(s.tau_initial, floor * s.growth);
  while (!feasible(tmax)) {
    tmin = tmax;
    tmax *= s.growth;
    ++r.bracket_steps;
    if (tmax > s.tau_cap) {
      r.tau_star = std::numeric_limits<Scalar>::quiet_NaN();
      r.tau_infeasible = tmin;
      const auto fail = failing_constraints(e, order, y1, lim, tmin, s.extrema, true, r, &undecided);
      for (int d : fail) r.violated_below.push_back(constraint_names[std::size_t(d)]);
      if (!fail.empty()) r.active_constraint = constraint_names[std::size_t(fail.front())];
      if (undecided) {
        // an undecided τ is not a proof of infeasibility: say so, and what to change
        r.status = MinTimeStatus::undecided;
        r.message = flexinv::detail::message("no transition time τ <= tau_cap = ", s.tau_cap,
                                             " s was certified feasible, and that proves no infeasibility: ") +
                    undecided_message();
      } else {
        r.status = MinTimeStatus::infeasible;
        r.message = flexinv::detail::message(
            "no transition time τ <= tau_cap = ", s.tau_cap,
            " s satisfies the hub limits (θ_p = ", lim.theta_min, ", θ_n = ", lim.theta_max,
            ", θ̇max = ", lim.theta_dot_max, ", θ̈max = ", lim.theta_ddot_max,
            "); relax the limits or raise MinTimeSettings.tau_cap");
      }
      r.minimality = Minimality::BisectionOnly;
      r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return r;
    }
  }
  if (r.bracket_steps == 0) {
    // τ_initial feasible at once: shrink until infeasible (or the floor) to get a bracket;
    // at most log(tau_initial/floor)/log(λ) steps, and 2100 without a floor (doubles)
    Scalar t = tmax;
    for (int k = 0; k < 4400 && t / s.growth > floor && t / s.growth > 0 && feasible(t / s.growth); ++k)
      t /= s.growth;
    tmax = t;
    tmin = std::max(floor, t / s.growth);
  }
  // bisection; stops at the tolerance or when no double lies strictly between the ends
  // (≤ 2100 halvings of a double interval)
  // Safeguarded bisection (ITP: interpolate, truncate, project; Oliveira & Takahashi, ACM TOMS
  // 47 (2021) 5): the next τ is the regula-falsi root of the steering g between the ends,
  // nudged towards the midpoint by max(κ1 w², ε/4) (so that both ends move) and kept within
  // r_j of the midpoint, r_j = (ε/2) 2^(n_max − j) − w/2 (ε = tau_tolerance, n_max = n_½ + 1,
  // n_½ the bisection's count): never more than one check beyond plain bisection, far fewer
  // where g is smooth near τ*. Plain midpoints while g is unknown at an end or does not change
  // sign (g > 0 at the infeasible end, ≤ 0 at the feasible one), and after an interpolated step
  // that did not halve the bracket. Each check is the certified one; only its place changes.
  // Stops at the tolerance or when no double lies strictly between the ends (≤ 2100 steps).
  auto bisect = [&](Scalar lo, Scalar hi) {
    stage = "bisection";
    const Scalar eps = s.tau_tolerance / 2, w0 = hi - lo;
    const Scalar n_half = std::ceil(std::log2(w0 / s.tau_tolerance));
    const int n_max = (n_half >= 0 && n_half < 4000) ? int(n_half) + 1 : -1;  // -1: plain bisection
    const Scalar kappa1 = Scalar(0.2) / w0;
    Scalar glo = steering_at(lo), ghi = steering_at(hi);
    bool slow = false;
    for (int j = 0; hi - lo > s.tau_tolerance; ++j) {
      const Scalar w = hi - lo, mid = lo + w / 2;
      if (!(mid > lo && mid < hi)) break;
      Scalar x = mid;
      // (a midpoint after an interpolated step that did not halve the bracket: g is then not
      // what decides near τ*, e.g. another peak not met yet)
      const bool interpolate = !slow;
      slow = false;
      if (interpolate && n_max >= 0 && glo > 0 && ghi <= 0 && std::isfinite(glo) && std::isfinite(ghi)) {
        const Scalar xf = lo + w * glo / (glo - ghi);  // regula falsi (g(lo) > 0 ≥ g(hi))
        const Scalar sigma = mid >= xf ? Scalar(1) : Scalar(-1);
        // (at least ε/4 of nudge: the ends then stay ≈ ε/4 clear of the crossing, where the
        // certified checks still decide, instead of closing in on it at rounding level)
        const Scalar delta = std::max(kappa1 * w * w, eps / 2);
        const Scalar xt = delta <= std::abs(mid - xf) ? xf + sigma * delta : mid;
        const Scalar rj = std::max(Scalar(0), std::ldexp(eps, std::max(0, n_max - j)) - w / 2);
        const Scalar xp = std::abs(xt - mid) <= rj ? xt : mid - sigma * rj;
        if (xp > lo && xp < hi) x = xp;
      }
      ++r.iterations;
      if (feasible(x)) { hi = x; ghi = steered.back().second; }
      else { lo = x; glo = steered.back().second; }
      if (x != mid && hi - lo > w / 2) slow = true;
    }
    return std::pair<Scalar, Scalar>(lo, hi);
  };
  auto [lo, hi] = bisect(tmin, tmax);
  if (s.scan_points > 0) {
    r.scan_spacing = hi / (Scalar(s.scan_points) + 1);
    Scalar prev = floor;
    for (long j = 1; j <= long(s.scan_points); ++j) {
      const Scalar t = hi * Scalar(j) / (Scalar(s.scan_points) + 1);
      if (t >= lo) break;
      if (t <= floor) continue;
      if (feasible(t)) {
        r.scan_moved = true;
        ++r.restarts;
        std::tie(lo, hi) = bisect(prev, t);
        break;
      }
      prev = t;
    }
  }
  // the certificate
  r.minimality = s.certify ? Minimality::Certified : Minimality::BisectionOnly;
  if (s.certify) {
    const int nd = lim.has_jerk() ? 4 : 3;
    std::string why;
    // start: the infeasible bisection end, or 2^-40 τ* below τ* if the bracket is tighter
    auto start_point = [&](Scalar l, Scalar h) { return std::min(l, h - std::ldexp(h, -40)); };
    const Scalar eps_c = std::max(s.tau_tolerance, std::ldexp(hi, -40));
    using Inv = ExactInversion<Scalar>;
    auto make = [&](Scalar tau) { return Inv(e, traj::TransitionPolynomial<Scalar>(order, y1, tau)); };
    struct Wit { int d = -1, side = 1; Scalar s = 0, mu = 0; };
    // the τ-step a witness (d, s, μ) at b closes by itself: (b − a)²/8 · M2(a, b) < μ, iterated
    // from b/2 downward (M2 over a larger interval bounds the smaller one)
    auto step_for = [&](const Wit& w, Scalar b) {
      Scalar delta = b / 2;
      for (int it = 0; it < 6; ++it) {
        const Scalar M = detail::tau_curvature(P, K, y1, w.d, w.s, b - delta, b);
        const Scalar next = Scalar(0.9) * std::sqrt(8 * w.mu / M);
        if (!(next < delta)) break;
        delta = next;
      }
      return delta;
    };
    // the same from the third-order bound: (b − a)³ · 0.00802 M3(a, b) < μ (quadratic
    // interpolation through a, the midpoint and b; detail::quadratic_margin_bound)
    auto step_for3 = [&](const Wit& w, Scalar b) {
      Scalar delta = b / 2;
      for (int it = 0; it < 6; ++it) {
        const Scalar M3 = detail::tau_third_derivative(P, K, y1, w.d, w.s, b - delta, b);
        const Scalar next = Scalar(0.9) * std::cbrt(w.mu / (Scalar(0.0080188) * M3));
        if (!(next < delta)) break;
        delta = next;
      }
      return delta;
    };
    // every constraint: the sampled witness with the largest step
    // (sampled witnesses of every constraint first; the cell search, which can find a
    // violation too narrow for the samples, only when no constraint has one: a constraint
    // that holds would cost a whole proof)
    auto full_search = [&](const Inv& inv, Scalar b) {
      Wit best;
      Scalar best_step = 0;
      auto consider = [&](int d, const Witness<Scalar>& w) {
        if (!(w.margin > 0)) return;
        const auto [clo, chi] = constraint_window(lim, d);
        // the side of the limit the witness lies beyond (the margin is the larger of the two)
        const int side = detail::margin_at(inv, d, clo, chi, w.at, 1) > 0 ? 1 : -1;
        const Wit c{d, side, w.at, detail::margin_at(inv, d, clo, chi, w.at, side)};
        if (!(c.mu > 0)) return;
        const Scalar st = step_for(c, b);
        if (st > best_step) { best_step = st; best = c; }
      };
      for (int d = 0; d < nd; ++d) {
        const auto [clo, chi] = constraint_window(lim, d);
        const Witness<Scalar> w = violation_witness(inv, d, clo, chi, 24);
        r.evaluations += w.evaluations;
        consider(d, w);
      }
      for (int d = 0; d < nd && best.d < 0; ++d) {
        // the check's own violating sample, refined locally
        const auto [clo, chi] = constraint_window(lim, d);
        Scalar at = 0;
        ++r.constraint_checks;
        if (check_bounds(inv, d, clo, chi, s.extrema, &r.evaluations, &at) == BoundCheck::Violated) {
          const Witness<Scalar> w = local_witness(inv, d, clo, chi, at, Scalar(1) / 4096);
          r.evaluations += w.evaluations;
          consider(d, w);
        }
      }
      return best;
    };
    Scalar b = start_point(lo, hi);
    std::optional<Inv> inv_b;
    Wit w;
    Scalar cap = 0;  // > 0: the last try at this b failed; the next stays below this
    int since_full = 0;  // closed steps since the last full witness search
    bool restart = true;
    while (b > floor) {
      if (restart) {
        inv_b.emplace(make(b));
        w = full_search(*inv_b, b);
        cap = 0;
        restart = false;
        if (w.d < 0) {
          // no witness: decide b itself
          bool und = false;
          if (failing_constraints(e, order, y1, lim, b, s.extrema, false, r, &und, hints).empty()) {
            // an earlier feasible island: bisect below it and certify again from there
            ++r.restarts;
            std::tie(lo, hi) = bisect(floor, b);
            b = start_point(lo, hi);
            restart = true;
            continue;
          }
          why = und ? "a constraint check could not decide near τ = " + std::to_string(double(b))
                    : "no certified violation witness near τ = " + std::to_string(double(b));
          break;
        }
      }
      if (r.certificate_steps >= s.certificate_max_steps) {
        why = "the certificate used its certificate_max_steps τ-intervals";
        break;
      }
      ++r.certificate_steps;
      flexinv::detail::report_progress(s.progress, "certificate", ++steps, 0, double(b), start);
      // the second-order step (one inversion, at a), or the third-order one (two, at a and the
      // midpoint) when it is more than 1.5 times as long
      Scalar delta = step_for(w, b);
      bool third = false;
      {
        const Scalar delta3 = step_for3(w, b);
        if (delta3 > Scalar(1.5) * delta) { delta = delta3; third = true; }
      }
      if (cap > 0) delta = std::min(delta, cap);
      // steps below the tolerance: closing on a feasible island's upper end? probe ε/2 below
      if (delta < eps_c / 4 && b - eps_c / 2 > floor) {
        bool und = false;
        if (failing_constraints(e, order, y1, lim, b - eps_c / 2, s.extrema, false, r, &und, hints).empty()) {
          ++r.restarts;
          std::tie(lo, hi) = bisect(floor, b - eps_c / 2);
          b = start_point(lo, hi);
          restart = true;
          continue;
        }
      }
      const Scalar a = std::max(floor, b - delta);
      if (!(a < b)) {
        why = "a τ-interval of the certificate fell below the resolution of doubles near τ = " +
              std::to_string(double(b));
        break;
      }
      Inv inv_a = make(a);
      const auto [clo, chi] = constraint_window(lim, w.d);
      const Scalar mu_a = detail::margin_at(inv_a, w.d, clo, chi, w.s, w.side);
      const Scalar M = detail::tau_curvature(P, K, y1, w.d, w.s, a, b);
      const Scalar h = b - a;
      bool closed = std::min(mu_a, w.mu) > h * h / 8 * M * (1 + Scalar(1e-12));
      if (!closed && third && mu_a > 0) {
        Scalar g_a, g_b;
        const Scalar mu_a2 = detail::margin_with_gap(inv_a, w.d, clo, chi, w.s, w.side, g_a);
        const Scalar mu_b2 = detail::margin_with_gap(*inv_b, w.d, clo, chi, w.s, w.side, g_b);
        const Inv inv_m = make(a + h / 2);
        const Scalar mu_m = detail::margin_at(inv_m, w.d, clo, chi, w.s, w.side);
        r.evaluations += 3;
        const Scalar M3 = detail::tau_third_derivative(P, K, y1, w.d, w.s, a, b);
        closed = detail::quadratic_margin_bound(mu_a2, g_a, mu_m, mu_b2, g_b, M3, h) > 0;
      }
      if (closed) {
        // [a, b] closed: θ^(w.d)(w.s τ; τ) stays outside its limit on the whole interval
        b = a;
        cap = 0;
        if (!(b > floor)) break;
        // the witness at a: refined locally; a full search when its margin fell
        // (Newton to the nearby extremum first, ~5 plain evaluations; the golden-section
        // search of local_witness, ~15 certified ones, only when that does not raise the margin)
        const Scalar mu_prev = w.mu;
        Scalar s_loc = w.s, mu_loc = mu_a;
        {
          const auto [ra, rb] = detail::region_span(inv_a, w.s);
          const Scalar sn = detail::nearby_extremum(inv_a.region_at(w.s), w.d, w.s, std::max(ra, w.s - Scalar(1) / 64),
                                                    std::min(rb, w.s + Scalar(1) / 64), r.evaluations);
          if (sn != w.s) {
            const Scalar mn = detail::margin_at(inv_a, w.d, clo, chi, sn, w.side);
            ++r.evaluations;
            if (mn > mu_loc) { s_loc = sn; mu_loc = mn; }
          }
        }
        if (!(mu_loc > mu_a)) {
          const Witness<Scalar> loc = local_witness(inv_a, w.d, clo, chi, w.s, Scalar(1) / 64);
          r.evaluations += loc.evaluations + 1;
          if (loc.margin > mu_a) {
            const Scalar ml = detail::margin_at(inv_a, w.d, clo, chi, loc.at, w.side);
            if (ml > mu_loc) { s_loc = loc.at; mu_loc = ml; }
          }
        }
        if (mu_loc > mu_a) w = Wit{w.d, w.side, s_loc, mu_loc};
        else w.mu = mu_a;
        inv_b.emplace(std::move(inv_a));
        // another peak may have taken over: a full search when the margin fell, and every
        // 8th step while the steps are short (below b/32: with the third-order steps a search
        // every 8th step of 1–10 % of τ cost more than the witnesses it found saved)
        if (w.mu < Scalar(0.5) * mu_prev || (++since_full >= 8 && h < b / 32)) {
          since_full = 0;
          const Wit f = full_search(*inv_b, b);
          if (f.d >= 0 && step_for(f, b) > step_for(w, b)) w = f;
        }
        continue;
      }
      // not closed: a shorter step (from the smaller margin), or, the witness lost at a,
      // a quarter of it; a feasible a is an earlier island
      if (!(mu_a > 0)) {
        bool und = false;
        if (failing_constraints(e, order, y1, lim, a, s.extrema, false, r, &und, hints).empty()) {
          ++r.restarts;
          std::tie(lo, hi) = bisect(floor, a);
          b = start_point(lo, hi);
          restart = true;
          continue;
        }
        // another witness, found at a, may close [a, b]
        {
          const Wit f = full_search(inv_a, a);
          if (f.d >= 0) {
            const auto [flo, fhi] = constraint_window(lim, f.d);
            const Scalar mu_b = detail::margin_at(*inv_b, f.d, flo, fhi, f.s, f.side);
            const Scalar Mf = detail::tau_curvature(P, K, y1, f.d, f.s, a, b);
            if (std::min(mu_b, f.mu) > h * h / 8 * Mf * (1 + Scalar(1e-12))) {
              b = a;
              cap = 0;
              w = f;
              inv_b.emplace(std::move(inv_a));
              continue;
            }
          }
        }
        cap = h / 4;
        if (cap < eps_c / 4) {
          // this witness cannot close any step: another one at b
          const Wit f = full_search(*inv_b, b);
          if (f.d >= 0 && !(f.d == w.d && f.s == w.s && f.side == w.side)) { w = f; cap = 0; continue; }
          why = "no certified violation witness closes a τ-interval below τ = " + std::to_string(double(b));
          break;
        }
      } else {
        cap = third ? h / 2 : std::min(h / 2, Scalar(0.9) * std::sqrt(8 * std::min(mu_a, w.mu) / M));
      }
    }
    if (!why.empty()) {
      r.minimality = Minimality::Uncertified;
      r.message = "minimality not certified: " + why;
      r.certified_below = floor;
    } else {
      r.certified_below = start_point(lo, hi);
    }
  }
  r.tau_star = hi;
  r.tau_infeasible = lo;
  bool undecided_end = false;
  if (lo > 0) {
    const auto fail = failing_constraints(e, order, y1, lim, lo, s.extrema, true, r, &undecided_end, hints);
    for (int d : fail) r.violated_below.push_back(constraint_names[std::size_t(d)]);
    if (!fail.empty()) r.active_constraint = constraint_names[std::size_t(fail.front())];
  }
  if (undecided_end || undecided) {
    r.status = MinTimeStatus::undecided;
    r.message += std::string(r.message.empty() ? "" : "; ") + undecided_message();
  }
  // predicted accuracy of the inversion at τ*
  {
    const ExactInversion<Scalar> inv(e, traj::TransitionPolynomial<Scalar>(order, y1, hi));
    r.accuracy = inv.accuracy();
    // the rigorous bound is pessimistic (≈1e2–1e4×): sharpen it before warning
    if (r.accuracy.relative_tip_error > s.max_relative_tip_error) r.accuracy = estimate_accuracy(e, inv);
    if (r.accuracy.relative_tip_error > s.max_relative_tip_error) {
      r.status = MinTimeStatus::inaccurate;
      r.message += std::string(r.message.empty() ? "" : "; ") + "predicted tip error " +
                   std::to_string(double(r.accuracy.tip_error_estimate > 0 ? r.accuracy.tip_error_estimate
                                                                           : r.accuracy.tip_error)) + " exceeds max_relative_tip_error · |y1|";
    }
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

/// The truncated command θ_a(t; τ) of section III.B: 0 before the preaction start t_s,
/// θ on [t_s, t_f], θ_f after t_f.
template <class Scalar = double>
struct Truncation {
  Scalar preaction_start = 0;  ///< t_s of the paper: preaction start, min(0, t_0) ≤ 0 (s)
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
    const Scalar m = (c.a + c.b) / 2;
    // h < res, or a cell that double cannot split any more (|s| ~ 1e13 on the tail of a
    // zero near the origin, where the spacing of s exceeds res: the midpoint equals an
    // end, and splitting pushed the same cell forever)
    if (h < res || !(m > c.a && m < c.b)) {
      // the crossing (or an undecided stretch) lies in this cell, after its
      // near end, which is clear: return the near end, so the returned point
      // keeps |f − ref| ≤ level on its side, and is within res of the crossing
      // (or within the spacing of s there)
      return direction > 0 ? c.a : c.b;
    }
    if (direction > 0) { stack.push_back({m, c.b}); stack.push_back({c.a, m}); }
    else { stack.push_back({c.a, m}); stack.push_back({m, c.b}); }
  }
  return std::numeric_limits<Scalar>::quiet_NaN();
}

}  // namespace detail

/// t_s, t_f and θ_a for the inversion `inv` (section III.B), times to `resolution` (s).
/// eps0, eps1 must be finite and ≥ 64 u max(1, |θ_f|) (u the unit roundoff; 1.4e-14 for
/// double and |θ_f| ≤ 1): below that, rounding in θ itself decides the crossings and
/// the bound max(ε0, ε1) on |θ_a − θ| is no longer certified.
template <class Scalar>
Truncation<Scalar> truncate(const ExactInversion<Scalar>& inv, Scalar eps0, Scalar eps1,
                            Scalar resolution = Scalar(1e-9)) {
  const Scalar eps_min = 64 * std::numeric_limits<Scalar>::epsilon() / 2 * std::max(Scalar(1), std::abs(inv.theta_f()));
  flexinv::detail::require(std::isfinite(eps0) && eps0 >= eps_min, "truncate: eps0 must be finite and >= ", eps_min,
                           " (64 u max(1, |theta_f|)) (got ", eps0, ")");
  flexinv::detail::require(std::isfinite(eps1) && eps1 >= eps_min, "truncate: eps1 must be finite and >= ", eps_min,
                           " (64 u max(1, |theta_f|)) (got ", eps1, ")");
  flexinv::detail::require_positive("truncate: resolution", resolution);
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
  tr.preaction_start = std::isnan(s0) ? Scalar(0) : std::min(Scalar(0), s0 * tau);
  // t_f: last time |θ − θ_f| > ε1 going backward from +∞
  const Scalar thf = inv.theta_f();
  Scalar s1 = std::numeric_limits<Scalar>::quiet_NaN();
  if (SR > 0) s1 = detail::first_exceedance(inv.right(), Scalar(1), Scalar(1) + SR, thf, eps1, res, -1);
  if (std::isnan(s1)) s1 = detail::first_exceedance(inv.middle(), Scalar(0), Scalar(1), thf, eps1, res, -1);
  if (std::isnan(s1) && SL > 0) s1 = detail::first_exceedance(inv.left(), -SL, Scalar(0), thf, eps1, res, -1);
  tr.t_f = std::isnan(s1) ? tr.preaction_start : s1 * tau;
  tr.jump_bound = std::max(eps0, eps1);
  // θ_a as pieces [t_s, 0), [0, τ), [τ, t_f) clipped to [t_s, t_f], then θ_f
  using Term = lti::ExpPolyTerm<Scalar>;
  std::vector<Scalar> breaks;
  std::vector<Vector<Scalar>> polys;
  std::vector<std::vector<Term>> exps;
  auto add_piece = [&](const ExpPolyRegion<Scalar>& R, Scalar t0, Scalar t1) {
    if (!(t1 > t0)) return;
    // polynomial in s = t/τ → local time u = t − t0: Taylor shift to t0/τ, scale by τ^−k
    const Eigen::Index n = std::max<Eigen::Index>(Eigen::Index(1), R.poly.size());
    const Scalar s0v = t0 / tau;
    auto shifted = [&](const Vector<Scalar>& q, Scalar at) {
      Vector<Scalar> c = Vector<Scalar>::Zero(n);
      c.head(q.size()) = q;
      for (Eigen::Index i = 0; i + 1 < n; ++i)
        for (Eigen::Index j = n - 2; j >= i; --j) c[j] += at * c[j + 1];
      return c;
    };
    Vector<Scalar> c = shifted(R.poly, s0v - R.center);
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
  add_piece(inv.left(), tr.preaction_start, std::min(Scalar(0), tr.t_f));
  add_piece(inv.middle(), std::max(Scalar(0), tr.preaction_start), std::min(tau, tr.t_f));
  add_piece(inv.right(), std::max(tau, tr.preaction_start), tr.t_f);
  Scalar last = tr.t_f;
  if (!breaks.empty() && last <= breaks.back()) last = breaks.back() + resolution;
  breaks.push_back(last);
  polys.push_back(Vector<Scalar>::Constant(1, thf));
  exps.push_back({});
  tr.polynomial_part = lti::PiecewisePolynomial<Scalar>::from_pieces(breaks, polys);
  tr.exponential_part = lti::ExpPolySignal<Scalar>(std::move(breaks), std::move(exps));
  return tr;
}

// The double instantiations are compiled once, in src/inversion/min_time.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template MinTimeResult<double> minimum_time<double>(const InverseExpansion<double>&, int, double,
                                                            const HubLimits<double>&, const MinTimeSettings<double>&);
extern template Truncation<double> truncate<double>(const ExactInversion<double>&, double, double, double);

}  // namespace flexinv::inversion
