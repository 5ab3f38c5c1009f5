#pragma once
/// \file traj/scurve.hpp
/// The S-shaped desired output of Jetto, Orsini & Romagnoli, section V: two
/// parabolic arcs joined at (a+b)/2, from y(0) on [0, a] to ỹ_d for t ≥ b.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

namespace flexinv::traj {

/// y_d(t) = y0 on t ≤ a; 2Δ((t−a)/(b−a))² + y0 on [a, (a+b)/2];
/// Δ(1 − 2((t−b)/(b−a))²) + y0 on [(a+b)/2, b]; y_final for t ≥ b, Δ = y_final − y0.
/// C¹ everywhere, ÿ piecewise constant. Invariant: 0 ≤ a < b, all finite.
template <class Scalar = double>
struct SCurve {
  Scalar a = 0;        ///< start of the transition
  Scalar b = 1;        ///< end of the transition (the settling time t_s of eq. (17))
  Scalar y0 = 0;       ///< initial value y(0)
  Scalar y_final = 1;  ///< set-point ỹ_d

  SCurve() = default;
  /// Checks the invariant; throws InvalidArgument.
  SCurve(Scalar a_, Scalar b_, Scalar y0_, Scalar y_final_) : a(a_), b(b_), y0(y0_), y_final(y_final_) {
    detail::require_finite("SCurve a", a);
    detail::require_finite("SCurve b", b);
    detail::require_finite("SCurve y0", y0);
    detail::require_finite("SCurve y_final", y_final);
    detail::require(a >= 0 && b > a, "SCurve needs 0 <= a < b (got a = ", a, ", b = ", b, ")");
  }

  /// Derivative of order `order` (0, 1, 2; higher ones are 0 off the joints) at t.
  Scalar operator()(Scalar t, int order = 0) const {
    const Scalar D = y_final - y0, w = b - a, m = (a + b) / 2;
    if (t <= a || t >= b) return order == 0 ? (t <= a ? y0 : y_final) : Scalar(0);
    if (t <= m) {
      const Scalar s = (t - a) / w;
      if (order == 0) return 2 * D * s * s + y0;
      if (order == 1) return 4 * D * s / w;
      if (order == 2) return 4 * D / (w * w);
      return Scalar(0);
    }
    const Scalar s = (t - b) / w;
    if (order == 0) return D * (1 - 2 * s * s) + y0;
    if (order == 1) return -4 * D * s / w;
    if (order == 2) return -4 * D / (w * w);
    return Scalar(0);
  }

  /// End of the transient, t_s = b.
  Scalar settling_time() const { return b; }
};

}  // namespace flexinv::traj
