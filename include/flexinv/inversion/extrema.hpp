#pragma once
/// \file inversion/extrema.hpp
/// Certified global extrema over (−∞, ∞) of θ, θ̇, θ̈, θ⃛ of an ExactInversion
/// (the check behind constraints (15)–(17) of Piazzi & Visioli, Remark 1).
///
/// Method. Left of 0 only the anti-causal modes act and right of τ only the
/// causal ones: |f| is bounded there by Σ w|c||λ|^d e^{Re λ (s − anchor)}, which
/// is monotone, so beyond a computed S the tail lies within `tail` of its limit
/// (0, or θ_f for θ on the right). The finite part is cut into cells; on a cell
/// [a, b] of width h, |f − (linear interpolant)| ≤ M₂ h²/8 with M₂ a rigorous
/// bound of |f''| on the cell from the closed form (Taylor coefficients of the
/// polynomial about the midpoint, exponentials at their worse end). Cells are
/// split until every cell's bound decides the question.
///
/// Rounding. Every evaluation comes with a running error bound (ExpPolyRegion::
/// derivative(s, d, err): the construction's per-coefficient bounds, Horner's
/// running bound, each exponential's), so the brackets hold for the exact closed
/// form of the plant given in doubles, at every order l. Attained values enter as
/// f − err (for the max) and f + err (for the min). When the rounding bound, not
/// the cell width, keeps a bracket wider than the tolerance (high l, slow zeros),
/// the result says so (ExtremaStatus::rounding_limited) and the bracket stays valid.

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/settings.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace flexinv::inversion {

/// Settings of the certified extrema and bound checks.
template <class Scalar = double>
struct ExtremaSettings {
  /// Absolute tolerance of the extrema (in the unit of the derivative asked
  /// for): max_upper − max_lower ≤ tolerance on return. Default 1e-9.
  Scalar tolerance = Scalar(1e-9);
  /// Cells per region at the start. Default 16.
  int initial_cells = 16;
  /// Cells narrower than this (in s = t/τ) are not split further; a bound
  /// check that still cannot decide there reports Undecided. Default 1e-10.
  Scalar min_cell = Scalar(1e-10);
  /// certified_extrema stops splitting after this many evaluations (the bracket stays
  /// valid, status CellLimited); check_bounds stops and reports Undecided. Default 50000.
  long max_evaluations = 50000;

  /// The field descriptors (settings.hpp): the ranges certified_extrema enforces.
  static constexpr const char* settings_name = "ExtremaSettings";
  static constexpr auto fields() {
    using S = ExtremaSettings;
    return std::tuple{
        field("tolerance", &S::tolerance, above(0), "", "absolute tolerance of the extrema (unit of the derivative)"),
        field("initial_cells", &S::initial_cells, closed(1, 1e6), "", "cells per region at the start"),
        field("min_cell", &S::min_cell, above(0), "", "cells narrower than this (in s = t/tau) are not split"),
        field("max_evaluations", &S::max_evaluations, at_least(1), "", "evaluation budget of one search"),
    };
  }
};

/// How a certified extrema search ended; the bracket is valid in every case.
enum class ExtremaStatus {
  certified,         ///< bound ≤ tolerance
  rounding_limited,  ///< the rounding bound of the evaluations keeps the bracket wider than the tolerance
  cell_limited,      ///< cells reached min_cell or the evaluation budget first
};

/// "certified", "rounding_limited" or "cell_limited".
inline const char* to_string(ExtremaStatus s) {
  switch (s) {
    case ExtremaStatus::certified: return "certified";
    case ExtremaStatus::rounding_limited: return "rounding_limited";
    case ExtremaStatus::cell_limited: return "cell_limited";
  }
  return "unknown";
}

/// Certified extrema of one derivative of θ over (−∞, ∞).
template <class Scalar = double>
struct Extrema {
  using Status = ExtremaStatus;
  Status status = Status::certified;
  /// True when the bracket met the tolerance (status certified).
  bool ok() const { return status == Status::certified; }
  Scalar rounding = 0;  ///< largest evaluation error bound used (unit of the derivative)
  Scalar max_lower = -std::numeric_limits<Scalar>::infinity();  ///< attained (or limit) value ≤ sup
  Scalar max_upper = -std::numeric_limits<Scalar>::infinity();  ///< certified ≥ sup
  Scalar t_max = 0;   ///< where max_lower is attained (±inf when it is a limit)
  /// The value of the derivative at t_max (the limit 0 or θ_f at ±inf): attained, so
  /// max_lower ≤ max_value ≤ max_upper up to its rounding; what a summary reports as "max".
  Scalar max_value = -std::numeric_limits<Scalar>::infinity();
  Scalar min_lower = std::numeric_limits<Scalar>::infinity();   ///< certified ≤ inf
  Scalar min_upper = std::numeric_limits<Scalar>::infinity();   ///< attained (or limit) value ≥ inf
  Scalar t_min = 0;   ///< where min_upper is attained
  /// The value of the derivative at t_min (attained; see max_value).
  Scalar min_value = std::numeric_limits<Scalar>::infinity();
  Scalar bound = 0;   ///< guaranteed: max(max_upper − max_lower, min_upper − min_lower)
  long evaluations = 0;  ///< closed-form evaluations used
};

/// Outcome of a certified check lo ≤ f(t) ≤ hi ∀t.
enum class BoundCheck { Holds, Violated, Undecided };

namespace detail {

/// A region restricted to an interval [a, b] of s, with the tail beyond.
template <class Scalar>
struct Span {
  const ExpPolyRegion<Scalar>* region;
  Scalar a, b;
};

/// For a region of pure exponentials on a half line, the S beyond which every
/// term of |f^(d)| (coefficient errors included) is ≤ tail/(number of terms).
template <class Scalar>
Scalar tail_extent(const ExpPolyRegion<Scalar>& r, int d, Scalar tail, int direction) {
  Scalar S = 0;
  const Scalar n = Scalar(std::max<std::size_t>(1, r.terms.size()));
  for (const auto& t : r.terms) {
    const Scalar mu = std::abs(std::real(t.rate));
    Scalar amp = (t.abs_c + t.weight * t.error) * (1 + rounding_gamma<Scalar>(4.0 * d + 16.0));
    for (int k = 0; k < d; ++k) amp *= t.abs_rate;
    if (amp <= tail / n) continue;
    // (the log rounds: 1e-12 relative margin, the exponential's own rounding is covered by 2)
    S = std::max(S, (std::log(amp * n / tail) + Scalar(1e-12)) / mu * (1 + Scalar(1e-12)));
  }
  (void)direction;
  return S;
}

/// v moved outward by its relative rounding δ: up (v + |v|δ) or down (v − |v|δ).
template <class Scalar>
Scalar outward(Scalar v, Scalar delta, bool up) {
  return up ? v + std::abs(v) * delta : v - std::abs(v) * delta;
}

/// The finite spans (in s) and the tail limits of derivative d; tails lie within `tail`.
template <class Scalar>
std::vector<Span<Scalar>> spans_of(const ExactInversion<Scalar>& inv, int d, Scalar tail) {
  std::vector<Span<Scalar>> spans;
  const Scalar SL = tail_extent(inv.left(), d, tail, -1);
  if (SL > 0) spans.push_back({&inv.left(), -SL, Scalar(0)});
  spans.push_back({&inv.middle(), Scalar(0), Scalar(1)});
  const Scalar SR = tail_extent(inv.right(), d, tail, +1);
  if (SR > 0) spans.push_back({&inv.right(), Scalar(1), Scalar(1) + SR});
  return spans;
}

/// Relative rounding of τ^(−d) = pow(τ, −d) (pow is faithful to a few ulps).
template <class Scalar>
Scalar scale_rounding(int d) {
  return rounding_gamma<Scalar>(double(d) + 8.0);
}

}  // namespace detail

/// Certified global extrema of d^dθ/dt^d over (−∞, ∞) (d ≥ 0), to settings.tolerance
/// where rounding allows (status otherwise).
template <class Scalar>
Extrema<Scalar> certified_extrema(const ExactInversion<Scalar>& inv, int d,
                                  const ExtremaSettings<Scalar>& settings = {}) {
  flexinv::detail::require(d >= 0 && d <= inv.max_continuous_derivative() + 1,
                           "derivative order d = ", d, " must be in [0, l − r + 1] = [0, ",
                           inv.max_continuous_derivative() + 1, "]; raise the transition order l");
  validate_settings(settings);  // the ranges of ExtremaSettings::fields()
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));  // f_t = scale · f_s
  const Scalar tol_s = settings.tolerance / scale;
  const Scalar tail = tol_s / 4;
  const Scalar u = std::numeric_limits<Scalar>::epsilon() / 2;
  Extrema<Scalar> e;
  bool rounding_limited = false, cell_limited = false;
  const Scalar right_limit = d == 0 ? inv.theta_f() : Scalar(0);
  const Scalar right_err = d == 0 ? inv.theta_f_error() : Scalar(0);
  auto note_limit = [&](Scalar v, Scalar err, Scalar where) {
    if (v - err > e.max_lower) { e.max_lower = v - err; e.max_value = v; e.t_max = where; }
    if (v + err < e.min_upper) { e.min_upper = v + err; e.min_value = v; e.t_min = where; }
    e.max_upper = std::max(e.max_upper, v + err + tail);
    e.min_lower = std::min(e.min_lower, v - err - tail);
  };
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  note_limit(Scalar(0), Scalar(0), -inf);
  note_limit(right_limit, right_err, inf);
  struct Cell { Scalar a, b, fa, fb, ea, eb; };
  std::vector<Cell> stack;
  for (const auto& sp : detail::spans_of(inv, d, tail)) {
    const auto& R = *sp.region;
    const int n0 = settings.initial_cells;
    auto sample = [&](Scalar s, Scalar v, Scalar err) {
      e.rounding = std::max(e.rounding, err);
      if (v - err > e.max_lower) { e.max_lower = v - err; e.max_value = v; e.t_max = s * inv.tau(); }
      if (v + err < e.min_upper) { e.min_upper = v + err; e.min_value = v; e.t_min = s * inv.tau(); }
    };
    auto point = [&](int k) { return k == n0 ? sp.b : sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n0); };
    Scalar fprev, eprev;
    fprev = R.derivative(sp.a, d, eprev);
    sample(sp.a, fprev, eprev);
    e.evaluations += 1;
    for (int k = 1; k <= n0; ++k) {
      const Scalar a = point(k - 1), b = point(k);
      Scalar eb;
      const Scalar fb = R.derivative(b, d, eb);
      ++e.evaluations;
      sample(b, fb, eb);
      stack.push_back({a, b, fprev, fb, eprev, eb});
      fprev = fb;
      eprev = eb;
    }
    while (!stack.empty()) {
      const Cell c = stack.back();
      stack.pop_back();
      const Scalar h = (c.b - c.a) * (1 + u);
      const Scalar m2 = R.abs_bound(c.a, c.b, d + 2);
      const Scalar curv = m2 * h * h / 8 * (1 + 8 * u);
      const Scalar up = std::max(c.fa + c.ea, c.fb + c.eb) + curv;
      const Scalar lo = std::min(c.fa - c.ea, c.fb - c.eb) - curv;
      // a bracket cannot be narrower than the rounding near the extremum: do not split
      // for less than a few times the largest rounding bound seen
      const Scalar goal = std::max(tol_s, 4 * std::max(c.ea, c.eb));
      const bool need_max = up > e.max_lower + goal;
      const bool need_min = lo < e.min_upper - goal;
      const bool rounding_dominates = curv <= std::max(c.ea, c.eb);
      if (!(up < inf) || !(lo > -inf) || std::isnan(up) || std::isnan(lo)) {
        // an unbounded cell (overflow): the bracket is unbounded
        e.max_upper = inf;
        e.min_lower = -inf;
        rounding_limited = true;
        continue;
      }
      const bool budget = e.evaluations >= settings.max_evaluations;
      if ((!need_max && !need_min) || h < settings.min_cell || rounding_dominates || budget) {
        if (need_max || need_min) (rounding_dominates ? rounding_limited : cell_limited) = true;
        e.max_upper = std::max(e.max_upper, up);
        e.min_lower = std::min(e.min_lower, lo);
        continue;
      }
      const Scalar m = (c.a + c.b) / 2;
      Scalar em;
      const Scalar fm = R.derivative(m, d, em);
      ++e.evaluations;
      sample(m, fm, em);
      stack.push_back({m, c.b, fm, c.fb, em, c.eb});
      stack.push_back({c.a, m, c.fa, fm, c.ea, em});
    }
  }
  // back to time units (the limits' times stay ±inf), rounding of τ^(−d) outward
  const Scalar ds = detail::scale_rounding<Scalar>(d);
  e.max_lower = detail::outward(e.max_lower * scale, ds, false);
  e.max_upper = detail::outward(e.max_upper * scale, ds, true);
  e.min_lower = detail::outward(e.min_lower * scale, ds, false);
  e.min_upper = detail::outward(e.min_upper * scale, ds, true);
  e.rounding *= scale * (1 + ds);
  e.max_value *= scale;
  e.min_value *= scale;
  e.max_upper = std::max(e.max_upper, e.max_lower);
  e.min_lower = std::min(e.min_lower, e.min_upper);
  e.bound = std::max(e.max_upper - e.max_lower, e.min_upper - e.min_lower);
  using St = typename Extrema<Scalar>::Status;
  if (!(e.bound <= settings.tolerance))
    e.status = rounding_limited ? St::rounding_limited : (cell_limited ? St::cell_limited : St::rounding_limited);
  return e;
}

/// Certified decision of lo ≤ d^dθ/dt^d ≤ hi over (−∞, ∞) for the exact closed form.
/// Violated only when a sample is outside by more than its rounding bound (then
/// certain); Undecided when a cell narrower than settings.min_cell, or one whose
/// rounding bound dominates, still straddles a limit, or an evaluation overflows, and
/// when settings.max_evaluations are spent before a decision (a rounding-limited case
/// would otherwise split every straddling cell down to min_cell: seconds, not ms).
/// `evaluations` (if given) is incremented by the closed-form evaluations used;
/// `violation_at` (if given) receives the s = t/τ of a certain violation.
template <class Scalar>
BoundCheck check_bounds(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi,
                        const ExtremaSettings<Scalar>& settings = {}, long* evaluations = nullptr,
                        Scalar* violation_at = nullptr) {
  flexinv::detail::require(d >= 0 && d <= inv.max_continuous_derivative() + 1, "check_bounds: derivative order d = ",
                           d, " must be in [0, l − r + 1] = [0, ", inv.max_continuous_derivative() + 1, "]");
  flexinv::detail::require(!std::isnan(lo) && !std::isnan(hi) && lo <= hi, "check_bounds: need lo <= hi, not NaN (got lo = ",
                           lo, ", hi = ", hi, ")");
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar ds = detail::scale_rounding<Scalar>(d);
  const Scalar u = std::numeric_limits<Scalar>::epsilon() / 2;
  // inner window (Holds must hold against it) and outer window (Violated must exceed it)
  const Scalar los = lo / scale, his = hi / scale;
  const Scalar los_in = detail::outward(los, 2 * ds, true), his_in = detail::outward(his, 2 * ds, false);
  const Scalar los_out = detail::outward(los, 2 * ds, false), his_out = detail::outward(his, 2 * ds, true);
  if (!(scale > 0) || !(scale < std::numeric_limits<Scalar>::infinity())) return BoundCheck::Undecided;
  const Scalar right_limit = d == 0 ? inv.theta_f() : Scalar(0);
  const Scalar right_err = d == 0 ? inv.theta_f_error() : Scalar(0);
  for (const auto& [v, err] : {std::pair<Scalar, Scalar>(Scalar(0), Scalar(0)), std::pair<Scalar, Scalar>(right_limit, right_err)}) {
    if (v - err > his_out || v + err < los_out) return BoundCheck::Violated;  // tail tends outside
    if (!(v + err < his_in && v - err > los_in)) return BoundCheck::Undecided;
  }
  // tails must fit strictly inside: use half of the smallest gap to the limits
  const Scalar gap = std::min({Scalar(0) - los_in, his_in - Scalar(0), right_limit - right_err - los_in,
                               his_in - right_limit - right_err});
  const Scalar tail = gap / 2;
  if (!(tail > 0)) return BoundCheck::Undecided;
  long evals = 0;
  BoundCheck result = BoundCheck::Holds;
  struct Cell { Scalar a, b, fa, fb, ea, eb; };
  std::vector<Cell> stack;
  std::vector<Scalar> f, fe;
  auto finish = [&](BoundCheck r) {
    if (evaluations) *evaluations += evals;
    return r;
  };
  // middle first: that is where violations usually are
  auto spans = detail::spans_of(inv, d, tail);
  std::stable_partition(spans.begin(), spans.end(),
                        [&](const auto& sp) { return sp.region == &inv.middle(); });
  for (const auto& sp : spans) {
    const auto& R = *sp.region;
    const int n0 = settings.initial_cells;
    f.resize(std::size_t(n0) + 1);
    fe.resize(std::size_t(n0) + 1);
    for (int k = 0; k <= n0; ++k) {
      const Scalar sk = k == n0 ? sp.b : sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n0);
      f[std::size_t(k)] = R.derivative(sk, d, fe[std::size_t(k)]);
      ++evals;
      const Scalar v = f[std::size_t(k)], err = fe[std::size_t(k)];
      if (std::isnan(v) || std::isnan(err)) return finish(BoundCheck::Undecided);
      if (v - err > his_out || v + err < los_out) {
        if (violation_at) *violation_at = sk;
        return finish(BoundCheck::Violated);
      }
    }
    stack.clear();
    for (int k = n0; k >= 1; --k)
      stack.push_back({k - 1 == 0 ? sp.a : sp.a + (sp.b - sp.a) * Scalar(k - 1) / Scalar(n0),
                       k == n0 ? sp.b : sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n0), f[std::size_t(k - 1)],
                       f[std::size_t(k)], fe[std::size_t(k - 1)], fe[std::size_t(k)]});
    while (!stack.empty()) {
      const Cell c = stack.back();
      stack.pop_back();
      const Scalar h = (c.b - c.a) * (1 + u);
      const Scalar curv = R.abs_bound(c.a, c.b, d + 2) * h * h / 8 * (1 + 8 * u);
      const Scalar up = std::max(c.fa + c.ea, c.fb + c.eb) + curv;
      const Scalar low = std::min(c.fa - c.ea, c.fb - c.eb) - curv;
      if (up <= his_in && low >= los_in) continue;
      if (h < settings.min_cell || curv <= std::max(c.ea, c.eb) || std::isnan(up) || std::isnan(low)) {
        result = BoundCheck::Undecided;
        continue;
      }
      // the budget spent before a decision: no certain violation found, so Undecided
      if (evals >= settings.max_evaluations) return finish(BoundCheck::Undecided);
      const Scalar m = (c.a + c.b) / 2;
      Scalar em;
      const Scalar fm = R.derivative(m, d, em);
      ++evals;
      if (fm - em > his_out || fm + em < los_out) {
        if (violation_at) *violation_at = m;
        return finish(BoundCheck::Violated);
      }
      stack.push_back({m, c.b, fm, c.fb, em, c.eb});
      stack.push_back({c.a, m, c.fa, fm, c.ea, em});
    }
  }
  return finish(result);
}

/// A certified violation witness of lo ≤ d^dθ/dt^d ≤ hi: the largest margin found by
/// sampling (n + 1 points per span, then a local refinement around the best of all) such
/// that f(t) − err(t) − hi ≥ margin or lo − f(t) − err(t) ≥ margin at t = `at`. Margin
/// ≤ 0 when no sample is certainly outside. In the unit of the derivative.
template <class Scalar = double>
struct Witness {
  Scalar margin = -std::numeric_limits<Scalar>::infinity();  ///< certified distance outside the limits
  Scalar at = 0;                                               ///< where (s)
  long evaluations = 0;                                        ///< closed-form evaluations used
};

/// A witness near a previous one: golden-section search of the margin on
/// [s0 − radius, s0 + radius] in the region holding s0 (cheap: `iterations` + 3 evaluations).
template <class Scalar>
Witness<Scalar> local_witness(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi, Scalar s0,
                              Scalar radius, int iterations = 12) {
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar ds = detail::scale_rounding<Scalar>(d);
  Witness<Scalar> w;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const ExpPolyRegion<Scalar>& R = inv.region_at(s0);
  // stay inside the region holding s0
  Scalar a = s0 - radius, b = s0 + radius;
  if (&R == &inv.middle()) { a = std::max(a, Scalar(0)); b = std::min(b, Scalar(1)); }
  else if (&R == &inv.left()) b = std::min(b, -std::numeric_limits<Scalar>::min());
  else a = std::max(a, Scalar(1) + std::numeric_limits<Scalar>::epsilon());
  auto margin_at = [&](Scalar s) {
    Scalar err;
    const Scalar v = R.derivative(s, d, err);
    ++w.evaluations;
    if (std::isnan(v) || std::isnan(err)) return -inf;
    const Scalar up = detail::outward((v + err) * scale, 2 * ds, true);
    const Scalar dn = detail::outward((v - err) * scale, 2 * ds, false);
    return std::max(dn - hi, lo - up) -
           std::numeric_limits<Scalar>::epsilon() * (std::abs(hi) + std::abs(lo) + std::abs(v * scale));
  };
  const Scalar g = Scalar(0.3819660112501051);
  Scalar best = margin_at(s0), bs = s0;
  Scalar x1 = a + g * (b - a), x2 = b - g * (b - a);
  Scalar m1 = margin_at(x1), m2 = margin_at(x2);
  for (int it = 0; it < iterations; ++it) {
    if (m1 > m2) { b = x2; x2 = x1; m2 = m1; x1 = a + g * (b - a); m1 = margin_at(x1); }
    else { a = x1; x1 = x2; m1 = m2; x2 = b - g * (b - a); m2 = margin_at(x2); }
  }
  if (m1 > best) { best = m1; bs = x1; }
  if (m2 > best) { best = m2; bs = x2; }
  w.margin = best;
  w.at = bs;
  return w;
}

/// See Witness.
template <class Scalar>
Witness<Scalar> violation_witness(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi,
                                  int n = 48) {
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar ds = detail::scale_rounding<Scalar>(d);
  Witness<Scalar> w;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  auto margin_at = [&](const ExpPolyRegion<Scalar>& R, Scalar s) {
    Scalar err;
    const Scalar v = R.derivative(s, d, err);
    ++w.evaluations;
    if (std::isnan(v) || std::isnan(err)) return -inf;
    // time units, rounding of the scale and of the subtraction taken off
    const Scalar up = detail::outward((v + err) * scale, 2 * ds, true);
    const Scalar dn = detail::outward((v - err) * scale, 2 * ds, false);
    const Scalar m = std::max(dn - hi, lo - up);
    return m - std::numeric_limits<Scalar>::epsilon() * (std::abs(hi) + std::abs(lo) + std::abs(v * scale));
  };
  const Scalar tail = (hi - lo) / scale / 8;
  // n + 1 samples per span, then a golden-section refinement around the best sample of all
  const ExpPolyRegion<Scalar>* best_region = nullptr;
  Scalar best = -inf, bs = 0, ba = 0, bb = 0;
  for (const auto& sp : detail::spans_of(inv, d, tail)) {
    for (int k = 0; k <= n; ++k) {
      const Scalar sk = sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n);
      const Scalar m = margin_at(*sp.region, sk);
      if (m > best) {
        best = m;
        bs = sk;
        best_region = sp.region;
        ba = std::max(sp.a, sk - (sp.b - sp.a) / Scalar(n));
        bb = std::min(sp.b, sk + (sp.b - sp.a) / Scalar(n));
      }
    }
  }
  if (best_region) {
    const auto& R = *best_region;
    Scalar a = ba, b = bb;
    const Scalar g = Scalar(0.3819660112501051);
    Scalar x1 = a + g * (b - a), x2 = b - g * (b - a);
    Scalar m1 = margin_at(R, x1), m2 = margin_at(R, x2);
    for (int it = 0; it < 24; ++it) {
      if (m1 > m2) { b = x2; x2 = x1; m2 = m1; x1 = a + g * (b - a); m1 = margin_at(R, x1); }
      else { a = x1; x1 = x2; m1 = m2; x2 = b - g * (b - a); m2 = margin_at(R, x2); }
    }
    if (m1 > best) { best = m1; bs = x1; }
    if (m2 > best) { best = m2; bs = x2; }
    w.margin = best;
    w.at = bs;
  }
  return w;
}

// The double instantiations are compiled once, in src/inversion/min_time.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template Extrema<double> certified_extrema<double>(const ExactInversion<double>&, int,
                                                           const ExtremaSettings<double>&);
extern template BoundCheck check_bounds<double>(const ExactInversion<double>&, int, double, double,
                                                const ExtremaSettings<double>&, long*, double*);

}  // namespace flexinv::inversion
