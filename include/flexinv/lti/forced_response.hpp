#pragma once
/// \file lti/forced_response.hpp
/// Exact forced response of x' = A x + B u, y = C x + D u to piecewise
/// polynomial and piecewise polynomial x exponential inputs, from a given
/// initial state, on any sorted time grid (not necessarily uniform).
///
/// Method: on a piece the input is the output of a small exosystem
/// (a derivative chain w_j = u^{(j)} for polynomials, Jordan blocks with
/// eigenvalue lambda for exponential terms), so (x, w) obeys a linear ODE
/// z' = M z and z(s + h) = exp(M h) z(s) exactly. The exosystem state is
/// re-evaluated in closed form at the start of every step, so errors do not
/// accumulate in it; the plant state is carried from step to step. Exponentials
/// of repeated step lengths are cached.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/exp_poly.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/state_space.hpp"

#include <cmath>
#include <complex>
#include <map>
#include <type_traits>
#include <utility>

namespace flexinv::lti {

/// States and outputs on a time grid: column i of x and y belongs to times(i).
template <class Scalar = double>
struct ForcedResponse {
  Vector<Scalar> times;  ///< the grid asked for (N)
  Matrix<Scalar> x;      ///< states, n x N
  Matrix<Scalar> y;      ///< outputs, p x N
};

namespace detail {

/// Checks x0 (size n, or empty = zero state), t0 and the grid; returns x0.
template <class Scalar>
Vector<Scalar> check_response_args(const StateSpace<Scalar>& sys, const Vector<Scalar>& x0,
                                   Scalar t0, const Vector<Scalar>& times) {
  sys.validate();
  flexinv::detail::require_finite("forced_response: t0", t0);
  flexinv::detail::require_all_finite("forced_response: times", times);
  flexinv::detail::require_all_finite("forced_response: x0", x0);
  Vector<Scalar> x = x0;
  if (x.size() == 0) x = Vector<Scalar>::Zero(sys.states());
  flexinv::detail::require_size("forced_response: x0", x.size(), sys.states(),
                                "one entry per state, or empty for the zero state");
  for (Eigen::Index i = 0; i < times.size(); ++i) {
    flexinv::detail::require<InvalidArgument>(
        times(i) >= t0, "forced_response: times(", i, ") = ", times(i),
        " is before the initial time t0 = ", t0, "; times must satisfy t0 <= times(0)");
    if (i > 0)
      flexinv::detail::require<InvalidArgument>(
          times(i) >= times(i - 1), "forced_response: times must be sorted (times(", i,
          ") = ", times(i), " < times(", i - 1, ") = ", times(i - 1), ")");
  }
  return x;
}

}  // namespace detail

/// Exact responses of one system; keeps its cache of exponentials across calls
/// (useful when many inputs with the same step lengths go through one system,
/// e.g. B-spline basis functions). Not thread-safe: one per thread.
template <class Scalar = double>
class ForcedResponder {
 public:
  /// Keeps a copy of sys (validated).
  explicit ForcedResponder(StateSpace<Scalar> sys) : sys_(std::move(sys)) { sys_.validate(); }

  /// The system.
  const StateSpace<Scalar>& system() const { return sys_; }

  /// Response to the piecewise polynomial u (u.channels() == inputs) from
  /// x(t0) = x0 (empty x0 = zero state) at the sorted times (all >= t0).
  ForcedResponse<Scalar> operator()(const PiecewisePolynomial<Scalar>& u,
                                    const Vector<Scalar>& x0, Scalar t0,
                                    const Vector<Scalar>& times) {
    Vector<Scalar> x = detail::check_response_args(sys_, x0, t0, times);
    flexinv::detail::require_size("forced_response: input channels", u.channels(),
                                  sys_.inputs(), "one channel per system input");
    ForcedResponse<Scalar> r{times, Matrix<Scalar>(sys_.states(), times.size()),
                             Matrix<Scalar>(sys_.outputs(), times.size())};
    Scalar tc = t0;
    Eigen::Index piece = u.piece_at(t0);
    for (Eigen::Index i = 0; i < times.size(); ++i) {
      const Scalar ti = times(i);
      while (piece + 1 < u.pieces() && u.breakpoint(piece + 1) <= ti) {
        x = advance_poly(u, piece, x, tc, u.breakpoint(piece + 1) - tc);
        tc = u.breakpoint(piece + 1);
        ++piece;
      }
      x = advance_poly(u, piece, x, tc, ti - tc);
      tc = ti;
      r.x.col(i) = x;
      r.y.col(i) = sys_.C * x + sys_.D * u.value(ti);
    }
    return r;
  }

  /// Response to a scalar polynomial x exponential signal (single-input
  /// systems); the state is real because the input is the real part (see
  /// ExpPolySignal).
  ForcedResponse<Scalar> operator()(const ExpPolySignal<Scalar>& u, const Vector<Scalar>& x0,
                                    Scalar t0, const Vector<Scalar>& times) {
    Vector<Scalar> x = detail::check_response_args(sys_, x0, t0, times);
    flexinv::detail::require_size("forced_response: system inputs for an ExpPolySignal",
                                  sys_.inputs(), 1, "ExpPolySignal drives single-input systems");
    ForcedResponse<Scalar> r{times, Matrix<Scalar>(sys_.states(), times.size()),
                             Matrix<Scalar>(sys_.outputs(), times.size())};
    Scalar tc = t0;
    Eigen::Index piece = u.piece_at(t0);
    exp_cache_.clear();
    cached_piece_ = piece;
    for (Eigen::Index i = 0; i < times.size(); ++i) {
      const Scalar ti = times(i);
      while (piece + 1 < u.pieces() && u.breakpoint(piece + 1) <= ti) {
        x = advance_exp(u, piece, x, tc, u.breakpoint(piece + 1) - tc);
        tc = u.breakpoint(piece + 1);
        ++piece;
      }
      x = advance_exp(u, piece, x, tc, ti - tc);
      tc = ti;
      r.x.col(i) = x;
      r.y.col(i) = sys_.C * x + sys_.D * Vector<Scalar>::Constant(1, u.value(ti));
    }
    return r;
  }

  /// Number of cached polynomial-input exponentials (for diagnostics).
  std::size_t cache_size() const { return poly_cache_.size(); }

  /// Upper bound on cached exponentials; beyond it new step lengths are not cached.
  static constexpr std::size_t max_cache = 4096;

 private:
  // Top n rows [Phi | Gamma_0 ... Gamma_d] of exp(M h), M = [[A, B, 0..],
  // [0, 0, I, ..], ..., [0 ... 0]] on z = (x, u, u', ..., u^(d)); d = -1 means
  // no input (before the signal starts).
  const Matrix<Scalar>& poly_block(int d, Scalar h) {
    const auto key = std::make_pair(d, h);
    auto it = poly_cache_.find(key);
    if (it != poly_cache_.end()) return it->second;
    const Eigen::Index n = sys_.states(), m = sys_.inputs();
    const Eigen::Index q = d < 0 ? 0 : m * (d + 1);
    Matrix<Scalar> M = Matrix<Scalar>::Zero(n + q, n + q);
    M.topLeftCorner(n, n) = sys_.A;
    if (d >= 0) {
      M.block(0, n, n, m) = sys_.B;
      for (int j = 0; j < d; ++j) M.block(n + j * m, n + (j + 1) * m, m, m).setIdentity();
    }
    Matrix<Scalar> top = expm(Matrix<Scalar>(M * h)).topRows(n);
    if (poly_cache_.size() >= max_cache) {
      scratch_ = std::move(top);
      return scratch_;
    }
    return poly_cache_.emplace(key, std::move(top)).first->second;
  }

  Vector<Scalar> advance_poly(const PiecewisePolynomial<Scalar>& u, Eigen::Index piece,
                              const Vector<Scalar>& x, Scalar s, Scalar h) {
    if (h <= Scalar(0)) return x;
    if (piece < 0) return poly_block(-1, h) * x;
    const auto& c = u.coefficients(piece);
    const int d = static_cast<int>(c.rows()) - 1;
    const Eigen::Index n = sys_.states(), m = sys_.inputs();
    Vector<Scalar> z(n + m * (d + 1));
    z.head(n) = x;
    const Scalar tau = s - u.breakpoint(piece);
    for (int j = 0; j <= d; ++j) z.segment(n + j * m, m) = u.local_derivative(piece, tau, j);
    return poly_block(d, h) * z;
  }

  // Exponential-term exosystem: one Jordan block (rate, size power+1) per
  // term, w_i = tau^i/i! e^{rate tau}; u = sum c * power! * w_power.
  Vector<Scalar> advance_exp(const ExpPolySignal<Scalar>& u, Eigen::Index piece,
                             const Vector<Scalar>& x, Scalar s, Scalar h) {
    using C = std::complex<Scalar>;
    if (h <= Scalar(0)) return x;
    if (piece < 0) return poly_block(-1, h) * x;
    if (piece != cached_piece_) {
      exp_cache_.clear();
      cached_piece_ = piece;
    }
    const auto& terms = u.terms(piece);
    const Eigen::Index n = sys_.states();
    Eigen::Index q = 0;
    for (const auto& t : terms) q += t.power + 1;
    auto it = exp_cache_.find(h);
    if (it == exp_cache_.end()) {
      Matrix<C> M = Matrix<C>::Zero(n + q, n + q);
      M.topLeftCorner(n, n) = sys_.A.template cast<C>();
      Eigen::Index off = n;
      for (const auto& t : terms) {
        Scalar fact = 1;
        for (int i = 2; i <= t.power; ++i) fact *= Scalar(i);
        M.block(0, off + t.power, n, 1) = sys_.B.template cast<C>() * (t.coefficient * fact);
        for (int i = 0; i <= t.power; ++i) {
          M(off + i, off + i) = t.rate;
          if (i > 0) M(off + i, off + i - 1) = C(1);
        }
        off += t.power + 1;
      }
      Matrix<C> top = expm(Matrix<C>(M * C(h))).topRows(n);
      if (exp_cache_.size() >= max_cache) exp_cache_.clear();
      it = exp_cache_.emplace(h, std::move(top)).first;
    }
    Vector<C> z(n + q);
    z.head(n) = x.template cast<C>();
    const Scalar tau = s - u.breakpoint(piece);
    Eigen::Index off = n;
    for (const auto& t : terms) {
      const C e = std::exp(t.rate * tau);
      Scalar p = 1;  // tau^i / i!
      for (int i = 0; i <= t.power; ++i) {
        z(off + i) = p * e;
        p = p * tau / Scalar(i + 1);
      }
      off += t.power + 1;
    }
    return (it->second * z).real();
  }

  StateSpace<Scalar> sys_;
  std::map<std::pair<int, Scalar>, Matrix<Scalar>> poly_cache_;
  Matrix<Scalar> scratch_;
  std::map<Scalar, Matrix<std::complex<Scalar>>> exp_cache_;
  Eigen::Index cached_piece_ = -2;
};

/// Exact response of sys to the piecewise polynomial u from x(t0) = x0 (empty
/// x0 = zero state), at the sorted times (all >= t0, any spacing).
template <class Scalar>
ForcedResponse<Scalar> forced_response(const StateSpace<Scalar>& sys,
                                       const PiecewisePolynomial<Scalar>& u,
                                       const std::type_identity_t<Vector<Scalar>>& x0,
                                       std::type_identity_t<Scalar> t0,
                                       const std::type_identity_t<Vector<Scalar>>& times) {
  ForcedResponder<Scalar> r(sys);
  return r(u, x0, t0, times);
}

/// Exact response of a single-input sys to the polynomial x exponential
/// signal u (its real part), from x(t0) = x0, at the sorted times.
template <class Scalar>
ForcedResponse<Scalar> forced_response(const StateSpace<Scalar>& sys,
                                       const ExpPolySignal<Scalar>& u,
                                       const std::type_identity_t<Vector<Scalar>>& x0,
                                       std::type_identity_t<Scalar> t0,
                                       const std::type_identity_t<Vector<Scalar>>& times) {
  ForcedResponder<Scalar> r(sys);
  return r(u, x0, t0, times);
}

}  // namespace flexinv::lti
