#pragma once
/// \file inversion/verify.hpp
/// Independent check of an inversion: θ_a is fed through a state-space
/// realization of the plant by the exact forced response of the lti core
/// (matrix exponentials of the plant plus an exosystem for θ_a's terms), which
/// shares nothing with the residue formulas of inversion/analytic.hpp, and the
/// tip motion is compared with the desired transition polynomial.

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/state_space.hpp"

#include <cmath>
#include <complex>

namespace flexinv::inversion {

/// A real modal realization (A, B, C, D) of a proper plant with simple poles:
/// G(s) = D + Σ rⱼ/(s − pⱼ); a real pole is a 1×1 block, a conjugate pair a
/// 2×2 block [σ −ω; ω σ]. Throws NotApplicable for repeated poles, improper G.
template <class Scalar>
lti::StateSpace<Scalar> modal_realization(const ZpkPlant<Scalar>& g) {
  using Complex = std::complex<Scalar>;
  g.validate();
  const Eigen::Index m = g.zeros.size(), n = g.poles.size();
  flexinv::detail::require<NotApplicable>(m <= n, "modal_realization: improper plant (", m, " zeros, ", n,
                                 " poles) has no state-space realization");
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < i; ++j)
      flexinv::detail::require<NotApplicable>(
          std::abs(g.poles[i] - g.poles[j]) > Tolerances<Scalar>::root_merge * std::max(Scalar(1), std::abs(g.poles[i])),
          "modal_realization: repeated pole ", g.poles[i],
          "; use lti::realization (controllable form) for repeated poles");
  Matrix<Scalar> A = Matrix<Scalar>::Zero(n, n), B = Matrix<Scalar>::Zero(n, 1),
                 C = Matrix<Scalar>::Zero(1, n), D = Matrix<Scalar>::Zero(1, 1);
  D(0, 0) = m == n ? g.gain : Scalar(0);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Complex p = g.poles[i];
    if (std::imag(p) < 0) continue;
    Complex r(g.gain);
    for (Eigen::Index j = 0; j < m; ++j) r *= p - g.zeros[j];
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i) r /= p - g.poles[j];
    if (std::imag(p) == Scalar(0)) {
      A(k, k) = std::real(p);
      B(k, 0) = 1;
      C(0, k) = std::real(r);
      k += 1;
    } else {
      // ξ = x1 + i x2, ξ' = p ξ + u, output 2 Re(r ξ)
      A(k, k) = std::real(p);
      A(k, k + 1) = -std::imag(p);
      A(k + 1, k) = std::imag(p);
      A(k + 1, k + 1) = std::real(p);
      B(k, 0) = 1;
      C(0, k) = 2 * std::real(r);
      C(0, k + 1) = -2 * std::imag(r);
      k += 2;
    }
  }
  return lti::StateSpace<Scalar>(A, B, C, D);
}

/// θ_a(t) (d = 0) or its d-th derivative: 0 before t_s, θ on [t_s, t_f], θ_f after.
template <class Scalar>
Scalar truncated_value(const ExactInversion<Scalar>& inv, const Truncation<Scalar>& tr, Scalar t,
                       int d = 0) {
  if (t < tr.t_s) return Scalar(0);
  if (t > tr.t_f) return d == 0 ? inv.theta_f() : Scalar(0);
  return inv.derivative(t, d);
}

/// The tip motion of `plant` driven by θ_a on a time grid, and its errors.
template <class Scalar = double>
struct TipCheck {
  Vector<Scalar> times;      ///< grid (s), starting at or after t_s
  Vector<Scalar> theta;      ///< θ_a on the grid (rad)
  Vector<Scalar> y;          ///< simulated tip position (m)
  Vector<Scalar> y_desired;  ///< y(t; τ) (m)
  Scalar tip_error = 0;      ///< max |y − y_desired| over the grid (m)
  Scalar residual = 0;       ///< max |y − y1| over grid points t ≥ τ (m)
};

/// Feeds θ_a (tr.command) through `plant` from rest at t_s by the exact forced
/// response, at the sorted `times` (all ≥ tr.t_s), and measures the errors.
/// The plant may differ from the one inverted (model mismatch).
template <class Scalar>
TipCheck<Scalar> simulate_tip(const ZpkPlant<Scalar>& plant, const ExactInversion<Scalar>& inv,
                              const Truncation<Scalar>& tr, const Vector<Scalar>& times) {
  flexinv::detail::require(times.size() > 0, "simulate_tip: times is empty; give a time grid");
  flexinv::detail::require(times[0] >= tr.t_s, "simulate_tip: times must start at or after t_s = ", tr.t_s,
                  " (got ", times[0], ")");
  const lti::StateSpace<Scalar> ss = modal_realization(plant);
  lti::ForcedResponder<Scalar> responder(ss);
  const auto resp = responder(tr.command, Vector<Scalar>(), tr.t_s, times);
  const traj::TransitionPolynomial<Scalar> yd(inv.order(), inv.amplitude(), inv.tau());
  TipCheck<Scalar> c;
  c.times = times;
  c.theta.resize(times.size());
  c.y.resize(times.size());
  c.y_desired.resize(times.size());
  for (Eigen::Index i = 0; i < times.size(); ++i) {
    c.theta[i] = truncated_value(inv, tr, times[i]);
    // y = C x + D u with u from the closed form (the states come from the exact response)
    c.y[i] = (ss.C * resp.x.col(i))(0, 0) + ss.D(0, 0) * c.theta[i];
    c.y_desired[i] = yd(times[i]);
    c.tip_error = std::max(c.tip_error, std::abs(c.y[i] - c.y_desired[i]));
    if (times[i] >= inv.tau())
      c.residual = std::max(c.residual, std::abs(c.y[i] - inv.amplitude()));
  }
  return c;
}

/// A uniform grid of n points on [t0, t1].
template <class Scalar>
Vector<Scalar> uniform_grid(Scalar t0, Scalar t1, Eigen::Index n) {
  return Vector<Scalar>::LinSpaced(n, t0, t1);
}

}  // namespace flexinv::inversion
