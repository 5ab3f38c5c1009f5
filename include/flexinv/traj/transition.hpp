#pragma once
/// \file traj/transition.hpp
/// Transition polynomials y(t; τ) of Piazzi & Visioli, eq. (7): a rest-to-rest
/// motion from 0 to y1 over [0, τ] that is C^(l) over the whole real line.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <cmath>

namespace flexinv::traj {

/// Highest order l accepted: beyond it (2l+1)! and the alternating coefficients
/// of eq. (7) lose too many digits in double precision.
inline constexpr int max_transition_order = 12;

/// The transition polynomial of Piazzi & Visioli, eq. (7)/(8), of order l ≥ 0,
/// amplitude y1 and transition time τ > 0: y = 0 for t ≤ 0, y = y1 for t ≥ τ,
/// y = y1 p(t/τ) in between, with p(s) = (2l+1)!/(l!)² ∫₀ˢ v^l (1−v)^l dv.
/// Invariant: 0 ≤ l ≤ max_transition_order, τ > 0, y1 finite.
template <class Scalar = double>
class TransitionPolynomial {
 public:
  /// Throws InvalidArgument for l outside [0, max_transition_order], τ ≤ 0, y1 not finite.
  TransitionPolynomial(int order, Scalar y1, Scalar tau) : l_(order), y1_(y1), tau_(tau) {
    validate_order(order);
    detail::require_finite("y1", y1);
    detail::require_positive("tau", tau);
    p_ = normalized_coefficients(order);
  }

  /// Throws InvalidArgument unless 0 ≤ l ≤ max_transition_order.
  static void validate_order(int order) {
    detail::require(order >= 0 && order <= max_transition_order, "transition order l must be in [0, ",
                    max_transition_order, "] (got ", order,
                    "); l sets the smoothness y ∈ C^(l): use l = 2 for continuous hub acceleration");
  }

  /// Ascending coefficients of the normalized p(s), s = t/τ, degree 2l+1, p(0)=0, p(1)=1:
  /// p(s) = (2l+1)!/(l!)² Σ_i C(l,i) (−1)^i s^(l+i+1)/(l+i+1), the expansion of eq. (8).
  static Vector<Scalar> normalized_coefficients(int order) {
    validate_order(order);
    const int l = order;
    Vector<Scalar> c = Vector<Scalar>::Zero(2 * l + 2);
    // (2l+1)!/(l!)^2 = (2l+1) C(2l, l)
    Scalar lead = Scalar(2 * l + 1);
    for (int k = 1; k <= l; ++k) lead = lead * Scalar(l + k) / Scalar(k);
    Scalar binom = 1;  // C(l, i)
    for (int i = 0; i <= l; ++i) {
      const Scalar sign = (i % 2 == 0) ? Scalar(1) : Scalar(-1);
      c[l + i + 1] = lead * binom * sign / Scalar(l + i + 1);
      binom = binom * Scalar(l - i) / Scalar(i + 1);
    }
    return c;
  }

  /// Ascending coefficients of p(1/2 + σ) in σ = s − 1/2, |σ| ≤ 1/2 on the transition:
  /// p = 1/2 + (2l+1)!/(l!)² Σ_i C(l,i) (−1)^i 4^(i−l) σ^(2i+1)/(2i+1), from p'(s) ∝
  /// (1/4 − σ²)^l. Far better conditioned than the monomials in s (Σ|c_k| 2^−k ≈ 1e3 at
  /// l = 12 against Σ|c_k| ≈ 1.5e10); each coefficient carries at most 4l + 8 roundings.
  static Vector<Scalar> centered_coefficients(int order) {
    validate_order(order);
    const int l = order;
    Vector<Scalar> c = Vector<Scalar>::Zero(2 * l + 2);
    Scalar lead = Scalar(2 * l + 1);
    for (int k = 1; k <= l; ++k) lead = lead * Scalar(l + k) / Scalar(k);
    c[0] = Scalar(1) / 2;
    Scalar binom = 1;  // C(l, i)
    for (int i = 0; i <= l; ++i) {
      const Scalar sign = (i % 2 == 0) ? Scalar(1) : Scalar(-1);
      c[2 * i + 1] = lead * binom * sign * std::ldexp(Scalar(1), 2 * (i - l)) / Scalar(2 * i + 1);
      binom = binom * Scalar(l - i) / Scalar(i + 1);
    }
    return c;
  }

  /// Order l (y ∈ C^(l)).
  int order() const { return l_; }
  /// Amplitude y1 (final value).
  Scalar amplitude() const { return y1_; }
  /// Transition time τ.
  Scalar tau() const { return tau_; }
  /// Ascending coefficients of p(s) (normalized time s = t/τ, unit amplitude).
  const Vector<Scalar>& normalized() const { return p_; }

  /// Ascending coefficients in t of y(t; τ) on [0, τ] (degree 2l+1).
  Vector<Scalar> coefficients() const {
    Vector<Scalar> c = p_;
    Scalar scale = y1_;
    for (Eigen::Index k = 0; k < c.size(); ++k) {
      c[k] *= scale;
      scale /= tau_;
    }
    return c;
  }

  /// d^k y/dt^k at t, for any real t (the polynomial branch is used on the closed [0, τ]).
  Scalar derivative(Scalar t, int k = 0) const {
    detail::require(k >= 0, "derivative order k must be >= 0 (got ", k, ")");
    if (t < Scalar(0)) return Scalar(0);
    if (t > tau_) return k == 0 ? y1_ : Scalar(0);
    return y1_ * normalized_derivative(p_, t / tau_, k) / std::pow(tau_, Scalar(k));
  }

  /// y(t; τ).
  Scalar operator()(Scalar t) const { return derivative(t, 0); }

  /// d^k p/ds^k at s of a polynomial with ascending coefficients c (Horner).
  static Scalar normalized_derivative(const Vector<Scalar>& c, Scalar s, int k) {
    const Eigen::Index n = c.size();
    if (k >= n) return Scalar(0);
    Scalar acc = 0;
    for (Eigen::Index j = n - 1; j >= k; --j) {
      Scalar fall = 1;  // j (j-1) ... (j-k+1)
      for (int m = 0; m < k; ++m) fall *= Scalar(j - m);
      acc = acc * s + c[j] * fall;
    }
    return acc;
  }

 private:
  int l_;
  Scalar y1_;
  Scalar tau_;
  Vector<Scalar> p_;
};

}  // namespace flexinv::traj
