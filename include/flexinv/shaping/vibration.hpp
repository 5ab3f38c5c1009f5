#pragma once
/// \file shaping/vibration.hpp
/// Residual vibration V(ω) of an impulse sequence on a damped mode (Singer &
/// Seering 1990, eq. (6)): the amplitude of the vibration left after the last
/// impulse, relative to that of a single impulse of the same total size, and
/// the insensitivity (width of the frequency-scale interval around 1 where
/// V ≤ a tolerance).

#include "flexinv/shaping/impulses.hpp"

#include <cmath>
#include <complex>

namespace flexinv::shaping {

/// A vibration mode: natural frequency ω (rad/s) and damping ratio ζ ∈ [0, 1).
template <class Scalar = double>
struct Mode {
  Scalar omega = 1;  ///< ω > 0 (rad/s)
  Scalar zeta = 0;   ///< 0 ≤ ζ < 1
  /// Damped frequency ω√(1 − ζ²).
  Scalar omega_d() const { return omega * std::sqrt(1 - zeta * zeta); }
  /// Damped period 2π/ω_d (s).
  Scalar period_d() const { return Scalar(2 * M_PI) / omega_d(); }
  /// The mode of the pole pair p, p̄ (Im p ≠ 0, Re p ≤ 0).
  static Mode from_pole(std::complex<Scalar> p) {
    Mode m;
    m.omega = std::abs(p);
    m.zeta = -std::real(p) / m.omega;
    m.validate();
    return m;
  }
  /// Throws InvalidArgument unless ω > 0 and 0 ≤ ζ < 1.
  void validate() const {
    flexinv::detail::require_positive("mode omega", omega);
    flexinv::detail::require(std::isfinite(zeta) && zeta >= 0 && zeta < 1,
                    "mode zeta must be in [0, 1) (got ", zeta, "); an overdamped mode does not vibrate");
  }
};

/// S(ω) = Σ Aᵢ exp(ω c (tᵢ − t_N)) / Σ Aᵢ, c = ζ + i√(1 − ζ²) (ζ held fixed
/// while ω varies); V = |S|. Its ω-derivative goes to *dS when given.
template <class Scalar>
std::complex<Scalar> vibration_vector(const ImpulseSequence<Scalar>& s, Scalar omega, Scalar zeta,
                                      std::complex<Scalar>* dS = nullptr) {
  using C = std::complex<Scalar>;
  flexinv::detail::require<DimensionError>(!s.times.empty() && s.times.size() == s.amplitudes.size(),
                                           "vibration_vector: the shaper needs one time per amplitude and at least "
                                           "one impulse (got ", s.times.size(), " times, ", s.amplitudes.size(),
                                           " amplitudes)");
  flexinv::detail::require(std::isfinite(omega) && omega >= 0, "vibration_vector: omega must be finite and >= 0 (got ",
                           omega, ")");
  flexinv::detail::require(std::isfinite(zeta) && zeta >= 0 && zeta < 1,
                           "vibration_vector: zeta must be in [0, 1) (got ", zeta, ")");
  const C c(zeta, std::sqrt(1 - zeta * zeta));
  const Scalar tN = s.times.back();
  C S(0), D(0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const C e = s.amplitudes[i] * std::exp(omega * c * (s.times[i] - tN));
    S += e;
    D += e * c * (s.times[i] - tN);
  }
  const Scalar g = s.gain();
  if (dS) *dS = D / g;
  return S / g;
}

/// V(ω): residual vibration of the shaped step relative to the unshaped one on
/// the mode (ω, ζ); 0 is a perfect cancellation. Throws for Σ Aᵢ = 0.
template <class Scalar>
Scalar residual_vibration(const ImpulseSequence<Scalar>& s, const Mode<Scalar>& m) {
  s.validate();
  m.validate();
  flexinv::detail::require(s.gain() != Scalar(0), "residual_vibration: the amplitudes sum to 0 (no net motion)");
  return std::abs(vibration_vector(s, m.omega, m.zeta));
}

/// Settings of insensitivity().
template <class Scalar = double>
struct InsensitivitySettings {
  Scalar tolerance = Scalar(0.05);  ///< V_tol; default 5 %
  Scalar step = Scalar(1e-3);       ///< scan step of the frequency scale; default 1e-3
  Scalar max_scale = 4;             ///< scan up to this scale (and down to 0); default 4
  /// Slack on V(1) ≤ tolerance (an EI shaper has V(1) = V_tol exactly); default 1e-9.
  Scalar slack = Scalar(1e-9);
  /// Throws InvalidArgument naming the field: tolerance in (0, 1), max_scale in [1, 1e6],
  /// step > 0 with max_scale / step ≤ 1e7 (the scan's length), slack in [0, 1e-3].
  void validate() const {
    flexinv::detail::require(std::isfinite(tolerance) && tolerance > 0 && tolerance < 1,
                             "InsensitivitySettings.tolerance must be in (0, 1) (got ", tolerance, ")");
    flexinv::detail::require(std::isfinite(max_scale) && max_scale >= 1 && max_scale <= Scalar(1e6),
                             "InsensitivitySettings.max_scale must be in [1, 1e6] (got ", max_scale, ")");
    flexinv::detail::require(std::isfinite(step) && step > 0 && max_scale / step <= Scalar(1e7),
                             "InsensitivitySettings.step must be > 0 with max_scale / step <= 1e7 (got step = ", step,
                             ", max_scale = ", max_scale, "): the scan would not end in reasonable time");
    flexinv::detail::require(std::isfinite(slack) && slack >= 0 && slack <= Scalar(1e-3),
                             "InsensitivitySettings.slack must be in [0, 1e-3] (got ", slack, ")");
  }
};

/// The interval [lo, hi] of frequency scales around 1 where V(scale·ω) ≤ tol.
template <class Scalar = double>
struct Insensitivity {
  Scalar lo = 1, hi = 1;  ///< crossings (bisected to 1e-12); lo = hi = 1 when V(1) > tol
  /// hi − lo (0 when V(1) > tol).
  Scalar width() const { return hi - lo; }
};

/// Insensitivity of a scalar curve f(scale) ≤ tol around scale 1: scans
/// outwards with `step`, then bisects each crossing.
template <class Scalar, class F>
Insensitivity<Scalar> insensitivity_of(F f, const InsensitivitySettings<Scalar>& st = {}) {
  st.validate();
  Insensitivity<Scalar> r;
  const Scalar tol = st.tolerance + st.slack;
  if (!(f(Scalar(1)) <= tol)) return r;
  auto edge = [&](Scalar dir) {
    Scalar inside = 1;
    for (;;) {
      const Scalar next = inside + dir * st.step;
      if (next <= 0) return Scalar(0);
      if (next >= st.max_scale) return st.max_scale;
      if (!(f(next) <= tol)) {
        Scalar a = inside, b = next;
        for (int k = 0; k < 60 && std::abs(b - a) > Scalar(1e-12); ++k) {
          const Scalar mid = (a + b) / 2;
          (f(mid) <= tol ? a : b) = mid;
        }
        return (a + b) / 2;
      }
      inside = next;
    }
  };
  r.lo = edge(Scalar(-1));
  r.hi = edge(Scalar(1));
  return r;
}

/// Insensitivity of the shaper s on the mode m: frequency scales k with
/// V(kω, ζ) ≤ tolerance around k = 1 (Singhose, Seering & Singer 1994).
template <class Scalar>
Insensitivity<Scalar> insensitivity(const ImpulseSequence<Scalar>& s, const Mode<Scalar>& m,
                                    const InsensitivitySettings<Scalar>& st = {}) {
  s.validate();
  m.validate();
  return insensitivity_of<Scalar>(
      [&](Scalar k) { return std::abs(vibration_vector(s, k * m.omega, m.zeta)); }, st);
}

}  // namespace flexinv::shaping
