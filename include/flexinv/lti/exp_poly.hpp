#pragma once
/// \file lti/exp_poly.hpp
/// Piecewise polynomial-times-exponential scalar signals, the closed forms the
/// analytic (residue-cancellation) inversion produces: on each piece
/// u(t) = Re sum_j c_j (t - t_k)^{m_j} exp(lambda_j (t - t_k)).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace flexinv::lti {

/// One term c * tau^power * exp(rate * tau) of an ExpPolySignal piece, tau the
/// local time t - t_k of its piece.
template <class Scalar = double>
struct ExpPolyTerm {
  std::complex<Scalar> coefficient{0};  ///< c
  std::complex<Scalar> rate{0};         ///< lambda (0 gives a plain monomial)
  int power = 0;                        ///< m >= 0
};

/// A scalar signal made of pieces that are sums of polynomial x exponential
/// terms. Same piece convention as PiecewisePolynomial: breakpoints
/// t_0 < ... < t_K, piece k holds on [t_k, t_{k+1}), the last piece on
/// [t_K, +inf), the signal is 0 before t_0.
///
/// The value is the REAL PART of the sum of the terms. A real signal written
/// with complex rates lists conjugate pairs (c, lambda) and (conj c, conj
/// lambda), whose sum is real; writing only one term of each pair with 2c gives
/// the same signal. Invariant: strictly increasing finite breakpoints, one
/// (possibly empty = zero) term list per breakpoint, finite c and lambda,
/// power >= 0.
template <class Scalar = double>
class ExpPolySignal {
 public:
  using Term = ExpPolyTerm<Scalar>;
  using Complex = std::complex<Scalar>;

  /// The zero signal.
  ExpPolySignal() = default;

  /// From breakpoints and one term list per breakpoint; throws on bad input.
  ExpPolySignal(std::vector<Scalar> breakpoints, std::vector<std::vector<Term>> pieces)
      : breaks_(std::move(breakpoints)), pieces_(std::move(pieces)) {
    validate();
  }

  /// The same signal as a single-channel PiecewisePolynomial (rate-0 terms).
  static ExpPolySignal from_polynomial(const PiecewisePolynomial<Scalar>& u) {
    flexinv::detail::require_size("ExpPolySignal::from_polynomial: channels", u.channels(), 1,
                         "only scalar signals");
    std::vector<std::vector<Term>> p;
    for (Eigen::Index k = 0; k < u.pieces(); ++k) {
      std::vector<Term> terms;
      const auto& c = u.coefficients(k);
      for (Eigen::Index j = 0; j < c.rows(); ++j)
        terms.push_back(Term{Complex(c(j, 0)), Complex(0), static_cast<int>(j)});
      p.push_back(std::move(terms));
    }
    return ExpPolySignal(u.breakpoints(), std::move(p));
  }

  /// Number of pieces (= number of breakpoints).
  Eigen::Index pieces() const { return static_cast<Eigen::Index>(breaks_.size()); }
  /// The breakpoints.
  const std::vector<Scalar>& breakpoints() const { return breaks_; }
  /// Start of piece k.
  Scalar breakpoint(Eigen::Index k) const { return breaks_.at(std::size_t(k)); }
  /// Terms of piece k.
  const std::vector<Term>& terms(Eigen::Index k) const { return pieces_.at(std::size_t(k)); }

  /// Index of the piece holding t, or -1 when t < t_0.
  Eigen::Index piece_at(Scalar t) const {
    auto it = std::upper_bound(breaks_.begin(), breaks_.end(), t);
    return static_cast<Eigen::Index>(it - breaks_.begin()) - 1;
  }

  /// u(t) (real part of the sum of the terms of the piece holding t).
  Scalar value(Scalar t) const { return derivative_value(t, 0); }

  /// The k-th time derivative of u at t (right derivative at breakpoints).
  Scalar derivative_value(Scalar t, int k) const {
    flexinv::detail::require<InvalidArgument>(k >= 0, "ExpPolySignal::derivative_value: order must be "
                                             ">= 0 (got ",
                                     k, ")");
    const Eigen::Index p = piece_at(t);
    if (p < 0) return Scalar(0);
    const Scalar tau = t - breaks_[std::size_t(p)];
    Complex acc(0);
    for (const Term& term : pieces_[std::size_t(p)]) acc += term_derivative(term, tau, k);
    return std::real(acc);
  }

  /// x^n for n >= 0 by repeated multiplication: std::pow(complex(0), 0.0) is
  /// NaN in libstdc++, and zero rates (polynomial terms) are common.
  static Complex ipow(Complex x, int n) {
    Complex r(1);
    for (; n > 0; --n) r *= x;
    return r;
  }

  /// d^k/dtau^k of c tau^m e^{lambda tau} (Leibniz rule).
  static Complex term_derivative(const Term& term, Scalar tau, int k) {
    // sum_i binom(k,i) (d^i tau^m) (lambda^{k-i} e^{lambda tau})
    Complex sum(0);
    Scalar binom = 1;
    for (int i = 0; i <= std::min(k, term.power); ++i) {
      Scalar falling = 1;
      for (int q = 0; q < i; ++q) falling *= Scalar(term.power - q);
      sum += binom * falling * ipow(Complex(tau), term.power - i) * ipow(term.rate, k - i);
      binom = binom * Scalar(k - i) / Scalar(i + 1);
    }
    return term.coefficient * sum * std::exp(term.rate * tau);
  }

 private:
  void validate() const {
    flexinv::detail::require<DimensionError>(breaks_.size() == pieces_.size(),
                                    "ExpPolySignal: needs one term list per breakpoint (got ",
                                    breaks_.size(), " breakpoints and ", pieces_.size(),
                                    " term lists)");
    for (std::size_t k = 0; k < breaks_.size(); ++k) {
      flexinv::detail::require_finite("ExpPolySignal: breakpoint", breaks_[k]);
      if (k > 0)
        flexinv::detail::require<InvalidArgument>(breaks_[k] > breaks_[k - 1],
                                         "ExpPolySignal: breakpoints must be strictly "
                                         "increasing (breakpoint ",
                                         k, " is ", breaks_[k], " after ", breaks_[k - 1], ")");
      for (const Term& t : pieces_[k]) {
        using std::isfinite;
        flexinv::detail::require<InvalidArgument>(
            isfinite(t.coefficient.real()) && isfinite(t.coefficient.imag()) &&
                isfinite(t.rate.real()) && isfinite(t.rate.imag()),
            "ExpPolySignal: term coefficient and rate must be finite (got c = ", t.coefficient,
            ", lambda = ", t.rate, " in piece ", k, ")");
        flexinv::detail::require<InvalidArgument>(t.power >= 0, "ExpPolySignal: term power must be >= 0 "
                                                       "(got ",
                                         t.power, " in piece ", k, ")");
      }
    }
  }

  std::vector<Scalar> breaks_;
  std::vector<std::vector<Term>> pieces_;
};

}  // namespace flexinv::lti
