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
#include "flexinv/lti/piecewise.hpp"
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
  flexinv::detail::require(d >= 0, "truncated_value: derivative order d must be >= 0 (got ", d, ")");
  flexinv::detail::require(!std::isnan(t), "truncated_value: t must not be NaN");
  if (t < tr.preaction_start) return Scalar(0);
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
  Scalar input_bound = 0;    ///< bound of |input − θ| (Hermite interpolation and truncation) (rad)
};

/// θ_a as cubic Hermite pieces of width ≤ h through the closed-form θ, θ̇ at
/// the nodes, with t_s, 0, τ, t_f among the nodes, narrowed where needed so
/// that h⁴/384 · sup|θ⁽⁴⁾| ≤ target (at most max_cells pieces per region);
/// sets *bound (if given) to the rigorous interpolation error bound reached
/// (at least the truncation jump max(ε0, ε1)).
/// (Low-degree pieces keep the lti core's exact response well conditioned; a
/// degree-2l+1 piece with large coefficients loses digits in its exosystem.)
template <class Scalar>
lti::PiecewisePolynomial<Scalar> hermite_command(const ExactInversion<Scalar>& inv,
                                                 const Truncation<Scalar>& tr, Scalar h,
                                                 Scalar* bound = nullptr, Scalar target = Scalar(1e-13),
                                                 long max_cells = 200000) {
  flexinv::detail::require_positive("hermite_command: h", h);
  const Scalar tau = inv.tau();
  std::vector<Scalar> nodes{tr.preaction_start};
  for (Scalar b : {Scalar(0), tau, tr.t_f})
    if (b > nodes.back() && b <= tr.t_f) nodes.push_back(b);
  std::vector<Scalar> breaks;
  std::vector<Vector<Scalar>> coeffs;
  Scalar worst = 0;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    const Scalar a = nodes[k], b = nodes[k + 1];
    const ExpPolyRegion<Scalar>& R = inv.region_at((a + b) / 2 / tau);
    // width from the interpolation target: h⁴/384 · sup|θ⁽⁴⁾| ≤ target
    const Scalar m4_all = R.abs_bound(a / tau, b / tau, 4) / std::pow(tau, Scalar(4));
    Scalar hw = h;
    if (target > 0 && m4_all > 0) hw = std::min(hw, std::pow(Scalar(384) * target / m4_all, Scalar(0.25)));
    hw = std::max(hw, (b - a) / Scalar(max_cells));
    const long cells = std::max(1L, long(std::ceil((b - a) / hw)));
    const Scalar w = (b - a) / Scalar(cells);
    auto f = [&](Scalar t, int d) { return R.derivative(t / tau, d) / std::pow(tau, Scalar(d)); };
    for (long i = 0; i < cells; ++i) {
      const Scalar t0 = a + w * Scalar(i), t1 = (i + 1 == cells) ? b : a + w * Scalar(i + 1);
      const Scalar hh = t1 - t0;
      const Scalar f0 = f(t0, 0), f1 = f(t1, 0), d0 = f(t0, 1), d1 = f(t1, 1);
      Vector<Scalar> c(4);
      c << f0, d0, (Scalar(3) * (f1 - f0) / hh - Scalar(2) * d0 - d1) / hh,
          (Scalar(2) * (f0 - f1) / hh + d0 + d1) / (hh * hh);
      breaks.push_back(t0);
      coeffs.push_back(std::move(c));
      const Scalar m4 = R.abs_bound(t0 / tau, t1 / tau, 4) / std::pow(tau, Scalar(4));
      worst = std::max(worst, m4 * hh * hh * hh * hh / Scalar(384));
    }
  }
  // the constant θ_f starts where the last cell ends (t_f): a cell narrower than h must not
  // be extended (its cubic extrapolated past t_f reached 0.1 rad on a relative-degree-5 plant)
  breaks.push_back(tr.t_f);
  coeffs.push_back(Vector<Scalar>::Constant(1, inv.theta_f()));
  if (bound) *bound = std::max(worst, tr.jump_bound);
  return lti::PiecewisePolynomial<Scalar>::from_pieces(breaks, coeffs);
}

/// Feeds θ_a through `plant` from rest at t_s by the exact forced response of
/// the lti core (input: hermite_command with pieces of width `h`), at the
/// sorted `times` (all ≥ tr.preaction_start), and measures the errors. The plant may
/// differ from the one inverted (model mismatch).
template <class Scalar>
TipCheck<Scalar> simulate_tip(const ZpkPlant<Scalar>& plant, const ExactInversion<Scalar>& inv,
                              const Truncation<Scalar>& tr, const Vector<Scalar>& times,
                              Scalar h = Scalar(0)) {
  flexinv::detail::require(times.size() > 0, "simulate_tip: times is empty; give a time grid");
  flexinv::detail::require(times[0] >= tr.preaction_start, "simulate_tip: times must start at or after t_s = ", tr.preaction_start,
                  " (got ", times[0], ")");
  if (!(h > 0)) h = std::min(inv.tau() * Scalar(1e-3), (tr.t_f - tr.preaction_start) / Scalar(20000));
  if (!(h > 0)) h = inv.tau() * Scalar(1e-3);
  const lti::StateSpace<Scalar> ss = modal_realization(plant);
  lti::ForcedResponder<Scalar> responder(ss);
  TipCheck<Scalar> c;
  const auto u = hermite_command(inv, tr, h, &c.input_bound);
  const auto resp = responder(u, Vector<Scalar>(), tr.preaction_start, times);
  const traj::TransitionPolynomial<Scalar> yd(inv.order(), inv.amplitude(), inv.tau());
  c.times = times;
  c.theta.resize(times.size());
  c.y.resize(times.size());
  c.y_desired.resize(times.size());
  for (Eigen::Index i = 0; i < times.size(); ++i) {
    c.theta[i] = truncated_value(inv, tr, times[i]);
    c.y[i] = resp.y(0, i);
    c.y_desired[i] = yd(times[i]);
    c.tip_error = std::max(c.tip_error, std::abs(c.y[i] - c.y_desired[i]));
    if (times[i] >= inv.tau())
      c.residual = std::max(c.residual, std::abs(c.y[i] - inv.amplitude()));
  }
  return c;
}

/// A uniform grid of n points on [t0, t1]: t0, t1 finite, t1 ≥ t0 (t1 > t0 when
/// n ≥ 2), 1 ≤ n ≤ 1e8 (InvalidArgument otherwise).
template <class Scalar>
Vector<Scalar> uniform_grid(Scalar t0, Scalar t1, Eigen::Index n) {
  flexinv::detail::require_finite("uniform_grid: t0", t0);
  flexinv::detail::require_finite("uniform_grid: t1", t1);
  flexinv::detail::require(n >= 1 && n <= 100000000, "uniform_grid: n must be in [1, 1e8] points (got ", n,
                           "); a finer grid does not fit in memory");
  flexinv::detail::require(n == 1 ? t1 >= t0 : t1 > t0, "uniform_grid: t1 = ", t1, " must be > t0 = ", t0);
  return Vector<Scalar>::LinSpaced(n, t0, t1);
}

// The double instantiations are compiled once, in src/inversion/min_time.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template lti::StateSpace<double> modal_realization<double>(const ZpkPlant<double>&);
extern template lti::PiecewisePolynomial<double> hermite_command<double>(const ExactInversion<double>&,
                                                                         const Truncation<double>&, double,
                                                                         double*, double, long);
extern template TipCheck<double> simulate_tip<double>(const ZpkPlant<double>&, const ExactInversion<double>&,
                                                       const Truncation<double>&, const Vector<double>&, double);

}  // namespace flexinv::inversion
