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
/// split until every cell's bound decides the question. The guarantee holds up
/// to floating-point rounding of the evaluations, covered by a relative slack
/// of 64 ε on every bound.

#include "flexinv/inversion/analytic.hpp"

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
};

/// Certified extrema of one derivative of θ over (−∞, ∞).
template <class Scalar = double>
struct Extrema {
  Scalar max_lower = -std::numeric_limits<Scalar>::infinity();  ///< attained (or limit) value ≤ sup
  Scalar max_upper = -std::numeric_limits<Scalar>::infinity();  ///< certified ≥ sup
  Scalar t_max = 0;   ///< where max_lower is attained (±inf when it is a limit)
  Scalar min_lower = std::numeric_limits<Scalar>::infinity();   ///< certified ≤ inf
  Scalar min_upper = std::numeric_limits<Scalar>::infinity();   ///< attained (or limit) value ≥ inf
  Scalar t_min = 0;   ///< where min_upper is attained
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
/// term of |f^(d)| is ≤ tail/(number of terms); direction −1: s → −∞, +1: s → +∞.
template <class Scalar>
Scalar tail_extent(const ExpPolyRegion<Scalar>& r, int d, Scalar tail, int direction) {
  Scalar S = 0;
  const Scalar n = Scalar(std::max<std::size_t>(1, r.terms.size()));
  for (const auto& t : r.terms) {
    const Scalar mu = std::abs(std::real(t.rate));
    Scalar amp = t.abs_c;
    for (int k = 0; k < d; ++k) amp *= t.abs_rate;
    if (amp <= tail / n) continue;
    S = std::max(S, std::log(amp * n / tail) / mu);
  }
  (void)direction;
  return S;
}

template <class Scalar>
Scalar slack(Scalar v) {
  return Scalar(64) * std::numeric_limits<Scalar>::epsilon() * std::max(Scalar(1), std::abs(v));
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

}  // namespace detail

/// Certified global extrema of d^dθ/dt^d over (−∞, ∞) (d ≥ 0), to settings.tolerance.
template <class Scalar>
Extrema<Scalar> certified_extrema(const ExactInversion<Scalar>& inv, int d,
                                  const ExtremaSettings<Scalar>& settings = {}) {
  flexinv::detail::require(d >= 0 && d <= inv.max_continuous_derivative() + 1,
                           "derivative order d = ", d, " must be in [0, l − r + 1] = [0, ",
                           inv.max_continuous_derivative() + 1, "]; raise the transition order l");
  flexinv::detail::require_positive("ExtremaSettings.tolerance", settings.tolerance);
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));  // f_t = scale · f_s
  const Scalar tol_s = settings.tolerance / scale;
  const Scalar tail = tol_s / 4;
  Extrema<Scalar> e;
  // tail limits: s → −∞ gives 0; s → +∞ gives θ_f (d = 0) or 0
  const Scalar right_limit = d == 0 ? inv.theta_f() / 1 : Scalar(0);
  auto note_limit = [&](Scalar v, Scalar where) {
    if (v > e.max_lower) { e.max_lower = v; e.t_max = where; }
    if (v < e.min_upper) { e.min_upper = v; e.t_min = where; }
    e.max_upper = std::max(e.max_upper, v + tail);
    e.min_lower = std::min(e.min_lower, v - tail);
  };
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  note_limit(Scalar(0), -inf);
  note_limit(right_limit, inf);
  struct Cell { Scalar a, b, fa, fb; };
  std::vector<Cell> stack;
  for (const auto& sp : detail::spans_of(inv, d, tail)) {
    const auto& R = *sp.region;
    const int n0 = settings.initial_cells;
    auto sample = [&](Scalar s, Scalar v) {
      if (v > e.max_lower) { e.max_lower = v; e.t_max = s * inv.tau(); }
      if (v < e.min_upper) { e.min_upper = v; e.t_min = s * inv.tau(); }
    };
    std::vector<Scalar> f(std::size_t(n0) + 1);
    R.sample(sp.a, sp.b, n0, d, f.data());
    e.evaluations += n0 + 1;
    sample(sp.a, f[0]);
    for (int k = 1; k <= n0; ++k) {
      const Scalar b = sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n0);
      const Scalar a = sp.a + (sp.b - sp.a) * Scalar(k - 1) / Scalar(n0);
      sample(b, f[std::size_t(k)]);
      stack.push_back({a, b, f[std::size_t(k - 1)], f[std::size_t(k)]});
    }
    while (!stack.empty()) {
      const Cell c = stack.back();
      stack.pop_back();
      const Scalar h = c.b - c.a;
      const Scalar m2 = R.abs_bound(c.a, c.b, d + 2);
      const Scalar pad = m2 * h * h / 8 + detail::slack(std::max(std::abs(c.fa), std::abs(c.fb)));
      const Scalar up = std::max(c.fa, c.fb) + pad, lo = std::min(c.fa, c.fb) - pad;
      const bool need_max = up > e.max_lower + tol_s;
      const bool need_min = lo < e.min_upper - tol_s;
      if ((!need_max && !need_min) || h < settings.min_cell) {
        e.max_upper = std::max(e.max_upper, up);
        e.min_lower = std::min(e.min_lower, lo);
        continue;
      }
      const Scalar m = (c.a + c.b) / 2;
      const Scalar fm = R.derivative(m, d);
      ++e.evaluations;
      sample(m, fm);
      stack.push_back({m, c.b, fm, c.fb});
      stack.push_back({c.a, m, c.fa, fm});
    }
  }
  // back to time units (the limits' times stay ±inf)
  e.max_lower *= scale;
  e.max_upper *= scale;
  e.min_lower *= scale;
  e.min_upper *= scale;
  e.max_upper = std::max(e.max_upper, e.max_lower);
  e.min_lower = std::min(e.min_lower, e.min_upper);
  e.bound = std::max(e.max_upper - e.max_lower, e.min_upper - e.min_lower);
  return e;
}

/// Certified decision of lo ≤ d^dθ/dt^d ≤ hi over (−∞, ∞). Stops at the first
/// violation found (a sample outside), which is then certain; Undecided when a
/// cell narrower than settings.min_cell still straddles a limit. `evaluations`
/// (if given) is incremented by the closed-form evaluations used.
template <class Scalar>
BoundCheck check_bounds(const ExactInversion<Scalar>& inv, int d, Scalar lo, Scalar hi,
                        const ExtremaSettings<Scalar>& settings = {}, long* evaluations = nullptr) {
  const Scalar scale = std::pow(inv.tau(), Scalar(-d));
  const Scalar los = lo / scale, his = hi / scale;
  const Scalar right_limit = d == 0 ? inv.theta_f() : Scalar(0);
  if (!(Scalar(0) >= los && Scalar(0) <= his) || !(right_limit >= los && right_limit <= his))
    return BoundCheck::Violated;  // the tails tend to a value outside: violated near ±∞
  // tails must fit strictly inside: use half of the smallest gap to the limits
  const Scalar gap = std::min({Scalar(0) - los, his - Scalar(0), right_limit - los, his - right_limit});
  const Scalar tail = gap > 0 ? gap / 2 : Scalar(0);
  if (!(tail > 0)) return BoundCheck::Undecided;
  long evals = 0;
  BoundCheck result = BoundCheck::Holds;
  struct Cell { Scalar a, b, fa, fb; };
  std::vector<Cell> stack;
  std::vector<Scalar> f;
  // middle first: that is where violations usually are
  auto spans = detail::spans_of(inv, d, tail);
  std::stable_partition(spans.begin(), spans.end(),
                        [&](const auto& sp) { return sp.region == &inv.middle(); });
  for (const auto& sp : spans) {
    const auto& R = *sp.region;
    const int n0 = settings.initial_cells;
    f.resize(std::size_t(n0) + 1);
    R.sample(sp.a, sp.b, n0, d, f.data());
    evals += n0 + 1;
    for (int k = 0; k <= n0; ++k) {
      if (f[std::size_t(k)] > his || f[std::size_t(k)] < los) {
        if (evaluations) *evaluations += evals;
        return BoundCheck::Violated;
      }
    }
    stack.clear();
    for (int k = n0; k >= 1; --k)
      stack.push_back({sp.a + (sp.b - sp.a) * Scalar(k - 1) / Scalar(n0),
                       sp.a + (sp.b - sp.a) * Scalar(k) / Scalar(n0), f[std::size_t(k - 1)],
                       f[std::size_t(k)]});
    while (!stack.empty()) {
      const Cell c = stack.back();
      stack.pop_back();
      const Scalar h = c.b - c.a;
      const Scalar m2 = R.abs_bound(c.a, c.b, d + 2);
      const Scalar pad = m2 * h * h / 8 + detail::slack(std::max(std::abs(c.fa), std::abs(c.fb)));
      if (std::max(c.fa, c.fb) + pad <= his && std::min(c.fa, c.fb) - pad >= los) continue;
      if (h < settings.min_cell) {
        result = BoundCheck::Undecided;
        continue;
      }
      const Scalar m = (c.a + c.b) / 2;
      const Scalar fm = R.derivative(m, d);
      ++evals;
      if (fm > his || fm < los) {
        if (evaluations) *evaluations += evals;
        return BoundCheck::Violated;
      }
      stack.push_back({m, c.b, fm, c.fb});
      stack.push_back({c.a, m, c.fa, fm});
    }
  }
  if (evaluations) *evaluations += evals;
  return result;
}

}  // namespace flexinv::inversion
