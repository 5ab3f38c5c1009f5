#pragma once
/// \file lti/piecewise.hpp
/// Piecewise-polynomial signals, the inputs the exact forced response takes
/// (transition polynomials, B-spline basis functions, steps, ramps, ...).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace flexinv::lti {

/// A vector signal u: R -> R^m made of polynomial pieces.
///
/// Invariant: breakpoints t_0 < t_1 < ... < t_K (finite, strictly increasing)
/// and exactly one coefficient matrix per breakpoint. Piece k holds on
/// [t_k, t_{k+1}) and the LAST piece holds on [t_K, +inf): it continues past
/// t_K (so a step, a ramp or a final constant needs no extra breakpoint; a
/// signal that returns to zero ends with a zero piece). Before t_0 the signal
/// is 0. Piece k is u(t) = sum_j P_k.row(j)^T (t - t_k)^j: the coefficient
/// matrix P_k is (degree_k + 1) x m, rows ascending in LOCAL time t - t_k, one
/// column per channel. Pieces may have different degrees, all have m columns.
/// The signal is right-continuous at breakpoints (value(t_k) uses piece k).
template <class Scalar = double>
class PiecewisePolynomial {
 public:
  using Coefficients = Matrix<Scalar>;

  /// The zero signal with one channel and no pieces.
  PiecewisePolynomial() = default;

  /// From breakpoints and one coefficient matrix per breakpoint (see the class
  /// comment); throws InvalidArgument / DimensionError on bad input.
  PiecewisePolynomial(std::vector<Scalar> breakpoints, std::vector<Coefficients> coefficients)
      : breaks_(std::move(breakpoints)), coeffs_(std::move(coefficients)) {
    validate();
  }

  /// Single-channel signal from breakpoints and one coefficient vector per
  /// breakpoint (ascending in local time).
  static PiecewisePolynomial from_pieces(const std::vector<Scalar>& breakpoints,
                                         const std::vector<Vector<Scalar>>& coefficients) {
    std::vector<Coefficients> c;
    c.reserve(coefficients.size());
    for (const auto& v : coefficients) c.emplace_back(Coefficients(v));
    return PiecewisePolynomial(breakpoints, std::move(c));
  }

  /// The step u(t) = value for t >= t0 (0 before), one channel per entry.
  static PiecewisePolynomial constant(const Vector<Scalar>& value, Scalar t0 = Scalar(0)) {
    return PiecewisePolynomial({t0}, {Coefficients(value.transpose())});
  }

  /// The scalar step u(t) = value for t >= t0 (0 before).
  static PiecewisePolynomial constant(Scalar value, Scalar t0 = Scalar(0)) {
    return PiecewisePolynomial({t0}, {Coefficients::Constant(1, 1, value)});
  }

  /// One scalar polynomial sum_j c_j (t - t0)^j for t >= t0 (0 before).
  static PiecewisePolynomial polynomial(const Vector<Scalar>& c, Scalar t0 = Scalar(0)) {
    return PiecewisePolynomial({t0}, {Coefficients(c)});
  }

  /// Piecewise-constant (zero-order hold) signal through samples: on
  /// [times(i), times(i+1)) it equals samples.col(i); the last sample is held.
  /// samples is m x N for N = times.size().
  static PiecewisePolynomial zero_order_hold(const Vector<Scalar>& times,
                                             const Matrix<Scalar>& samples) {
    flexinv::detail::require_size("zero_order_hold: samples columns", samples.cols(), times.size(),
                         "one column per time");
    std::vector<Scalar> b(times.data(), times.data() + times.size());
    std::vector<Coefficients> c;
    for (Eigen::Index i = 0; i < times.size(); ++i) c.emplace_back(samples.col(i).transpose());
    return PiecewisePolynomial(std::move(b), std::move(c));
  }

  /// Piecewise-linear (first-order hold) interpolation of samples (m x N) at
  /// times (N >= 2); the last sample is held constant after times(N-1).
  static PiecewisePolynomial first_order_hold(const Vector<Scalar>& times,
                                              const Matrix<Scalar>& samples) {
    flexinv::detail::require_size("first_order_hold: samples columns", samples.cols(), times.size(),
                         "one column per time");
    flexinv::detail::require<InvalidArgument>(times.size() >= 2,
                                     "first_order_hold: needs at least 2 samples (got ",
                                     times.size(), ")");
    std::vector<Scalar> b(times.data(), times.data() + times.size());
    std::vector<Coefficients> c;
    const Eigen::Index m = samples.rows();
    for (Eigen::Index i = 0; i + 1 < times.size(); ++i) {
      Coefficients p(2, m);
      p.row(0) = samples.col(i).transpose();
      p.row(1) = (samples.col(i + 1) - samples.col(i)).transpose() / (times(i + 1) - times(i));
      c.push_back(std::move(p));
    }
    c.emplace_back(samples.col(times.size() - 1).transpose());
    return PiecewisePolynomial(std::move(b), std::move(c));
  }

  /// Number of pieces (= number of breakpoints).
  Eigen::Index pieces() const { return static_cast<Eigen::Index>(breaks_.size()); }
  /// Number of channels m.
  Eigen::Index channels() const { return coeffs_.empty() ? 1 : coeffs_.front().cols(); }
  /// Largest piece degree (0 for the zero signal).
  int degree() const {
    Eigen::Index d = 0;
    for (const auto& c : coeffs_) d = std::max(d, c.rows() - 1);
    return static_cast<int>(d);
  }
  /// The breakpoints t_0 < ... < t_K.
  const std::vector<Scalar>& breakpoints() const { return breaks_; }
  /// Coefficient matrix of piece k ((degree_k+1) x m, ascending local time).
  const Coefficients& coefficients(Eigen::Index k) const { return coeffs_.at(std::size_t(k)); }
  /// Start of piece k.
  Scalar breakpoint(Eigen::Index k) const { return breaks_.at(std::size_t(k)); }

  /// Index of the piece holding t, or -1 when t < t_0 (or no pieces).
  Eigen::Index piece_at(Scalar t) const {
    auto it = std::upper_bound(breaks_.begin(), breaks_.end(), t);
    return static_cast<Eigen::Index>(it - breaks_.begin()) - 1;
  }

  /// u(t), all channels.
  Vector<Scalar> value(Scalar t) const { return derivative_value(t, 0); }

  /// Channel `channel` of u(t).
  Scalar value(Scalar t, Eigen::Index channel) const {
    flexinv::detail::require<DimensionError>(channel >= 0 && channel < channels(),
                                    "PiecewisePolynomial::value: channel ", channel,
                                    " out of range (signal has ", channels(), ")");
    return derivative_value(t, 0)(channel);
  }

  /// The k-th time derivative of u at t (right derivative at breakpoints).
  Vector<Scalar> derivative_value(Scalar t, int k) const {
    flexinv::detail::require<InvalidArgument>(k >= 0, "derivative_value: order must be >= 0 (got ", k,
                                     ")");
    const Eigen::Index piece = piece_at(t);
    if (piece < 0) return Vector<Scalar>::Zero(channels());
    return local_derivative(piece, t - breaks_[std::size_t(piece)], k);
  }

  /// The k-th derivative of piece `piece` at local time tau (no piece lookup).
  Vector<Scalar> local_derivative(Eigen::Index piece, Scalar tau, int k) const {
    const Coefficients& c = coeffs_[std::size_t(piece)];
    Vector<Scalar> acc = Vector<Scalar>::Zero(c.cols());
    for (Eigen::Index j = c.rows() - 1; j >= k; --j) {
      Scalar f = 1;
      for (Eigen::Index i = 0; i < k; ++i) f *= Scalar(j - i);
      acc *= tau;  // in place: no temporary (and no GCC 12 -Wuse-after-free false positive)
      acc.noalias() += f * c.row(j).transpose();
    }
    return acc;
  }

  /// The signal d^k u / dt^k as a piecewise polynomial (same breakpoints; the
  /// jumps of u at breakpoints are NOT turned into impulses).
  PiecewisePolynomial derivative(int k = 1) const {
    flexinv::detail::require<InvalidArgument>(k >= 0, "derivative: order must be >= 0 (got ", k, ")");
    std::vector<Coefficients> c;
    for (const auto& p : coeffs_) {
      if (p.rows() <= k) {
        c.push_back(Coefficients::Zero(1, p.cols()));
        continue;
      }
      Coefficients d(p.rows() - k, p.cols());
      for (Eigen::Index j = k; j < p.rows(); ++j) {
        Scalar f = 1;
        for (Eigen::Index i = 0; i < k; ++i) f *= Scalar(j - i);
        d.row(j - k) = f * p.row(j);
      }
      c.push_back(std::move(d));
    }
    return PiecewisePolynomial(breaks_, std::move(c));
  }

  /// The signal delayed by dt: returns v with v(t) = u(t - dt).
  PiecewisePolynomial shifted(Scalar dt) const {
    flexinv::detail::require_finite("shifted: dt", dt);
    std::vector<Scalar> b = breaks_;
    for (auto& t : b) t += dt;
    return PiecewisePolynomial(std::move(b), coeffs_);
  }

 private:
  void validate() const {
    flexinv::detail::require<DimensionError>(breaks_.size() == coeffs_.size(),
                                    "PiecewisePolynomial: needs one coefficient matrix per "
                                    "breakpoint (got ",
                                    breaks_.size(), " breakpoints and ", coeffs_.size(),
                                    " coefficient matrices)");
    for (std::size_t k = 0; k < breaks_.size(); ++k) {
      flexinv::detail::require_finite("PiecewisePolynomial: breakpoint", breaks_[k]);
      if (k > 0)
        flexinv::detail::require<InvalidArgument>(breaks_[k] > breaks_[k - 1],
                                         "PiecewisePolynomial: breakpoints must be strictly "
                                         "increasing (breakpoint ",
                                         k, " is ", breaks_[k], " after ", breaks_[k - 1], ")");
      flexinv::detail::require<InvalidArgument>(coeffs_[k].rows() >= 1 && coeffs_[k].cols() >= 1,
                                       "PiecewisePolynomial: piece ", k,
                                       " has an empty coefficient matrix (", coeffs_[k].rows(),
                                       "x", coeffs_[k].cols(), ")");
      flexinv::detail::require<DimensionError>(coeffs_[k].cols() == coeffs_[0].cols(),
                                      "PiecewisePolynomial: piece ", k, " has ",
                                      coeffs_[k].cols(), " channels, piece 0 has ",
                                      coeffs_[0].cols());
      flexinv::detail::require_all_finite("PiecewisePolynomial: coefficients", coeffs_[k]);
    }
  }

  std::vector<Scalar> breaks_;
  std::vector<Coefficients> coeffs_;
};

}  // namespace flexinv::lti
