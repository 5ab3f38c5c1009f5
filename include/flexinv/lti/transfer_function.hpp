#pragma once
/// \file lti/transfer_function.hpp
/// SISO rational transfer function G(s) = num(s) / den(s) with real coefficients.

#include "flexinv/lti/polynomial.hpp"

namespace flexinv::lti {

/// A SISO transfer function G(s) = num(s)/den(s).
/// Invariant: den is not the zero polynomial; coefficients are finite. No
/// normalization is applied (den need not be monic) and common factors are
/// kept: use minimal_realization to remove cancellations.
template <class Scalar = double>
class TransferFunction {
 public:
  using Complex = std::complex<Scalar>;
  using Poly = Polynomial<Scalar>;

  /// G = 0/1.
  TransferFunction() : num_(), den_(Poly::constant(Scalar(1))) {}

  /// From numerator and denominator polynomials; throws InvalidArgument if
  /// den is the zero polynomial.
  TransferFunction(Poly num, Poly den) : num_(std::move(num)), den_(std::move(den)) {
    flexinv::detail::require(!den_.is_zero(),
                             "TransferFunction: denominator is the zero polynomial; "
                             "give a denominator with a nonzero coefficient");
  }

  /// From coefficients in DESCENDING powers (MATLAB order, as papers print
  /// them): from_coefficients({b_m, ..., b_0}, {a_n, ..., a_0}).
  static TransferFunction from_coefficients(const Vector<Scalar>& num_descending,
                                            const Vector<Scalar>& den_descending) {
    flexinv::detail::require(num_descending.size() > 0,
                             "TransferFunction::from_coefficients: numerator coefficients "
                             "are empty; give at least one");
    flexinv::detail::require(den_descending.size() > 0,
                             "TransferFunction::from_coefficients: denominator coefficients "
                             "are empty; give at least one");
    flexinv::detail::require(den_descending(0) != Scalar(0),
                             "TransferFunction::from_coefficients: leading denominator "
                             "coefficient den[0] must be nonzero (got 0); drop leading zeros");
    return TransferFunction(Poly::from_descending(num_descending),
                            Poly::from_descending(den_descending));
  }

  /// From zeros, poles and gain: G = gain · Π(s − zᵢ) / Π(s − pⱼ); gain is the
  /// ratio of the leading coefficients. Non-real zeros / poles must come in
  /// conjugate pairs.
  static TransferFunction from_zpk(const CVector<Scalar>& zeros, const CVector<Scalar>& poles,
                                   Scalar gain) {
    flexinv::detail::require_finite("TransferFunction::from_zpk: gain", gain);
    if (gain == Scalar(0)) return TransferFunction(Poly(), Poly::from_roots(poles));
    return TransferFunction(Poly::from_roots(zeros, gain), Poly::from_roots(poles));
  }

  /// Numerator polynomial.
  const Poly& num() const { return num_; }
  /// Denominator polynomial.
  const Poly& den() const { return den_; }

  /// Roots of the denominator (common factors with num included).
  CVector<Scalar> poles() const { return den_.roots(); }
  /// Roots of the numerator; throws InvalidArgument if G ≡ 0.
  CVector<Scalar> zeros() const {
    flexinv::detail::require(!num_.is_zero(),
                             "TransferFunction::zeros: G is identically zero; zeros undefined");
    return num_.roots();
  }
  /// deg den − deg num (negative for an improper G).
  int relative_degree() const { return den_.degree() - num_.degree(); }
  /// deg num ≤ deg den.
  bool is_proper() const { return relative_degree() >= 0 || num_.is_zero(); }
  /// deg num < deg den.
  bool is_strictly_proper() const { return relative_degree() > 0 || num_.is_zero(); }

  /// G(0), after cancelling common factors sᵏ; throws NotApplicable if G has a
  /// pole at s = 0 (e.g. rigid-body modes).
  Scalar dc_gain() const {
    int k = 0;
    while (k <= num_.degree() && k <= den_.degree() && num_[k] == Scalar(0) &&
           den_[k] == Scalar(0))
      ++k;
    if (num_.is_zero()) return Scalar(0);
    flexinv::detail::require<NotApplicable>(
        den_[k] != Scalar(0), "TransferFunction::dc_gain: G has a pole at s = 0 (den(0) = 0 "
                              "after cancelling common factors s^",
        k, "); the DC gain is infinite");
    return num_[k] / den_[k];
  }

  /// G(s) at complex s (±inf or NaN at a pole, as division gives).
  Complex operator()(const Complex& s) const { return num_(s) / den_(s); }
  /// G(s) at real s.
  Scalar operator()(Scalar s) const { return num_(s) / den_(s); }

  /// G(iω) for each ω.
  CVector<Scalar> frequency_response(const Vector<Scalar>& omega) const {
    flexinv::detail::require_all_finite("TransferFunction::frequency_response: omega", omega);
    CVector<Scalar> g(omega.size());
    for (Eigen::Index i = 0; i < omega.size(); ++i) g(i) = (*this)(Complex(0, omega(i)));
    return g;
  }

  /// 1/G = den/num; throws InvalidArgument if G ≡ 0.
  TransferFunction inverse() const {
    flexinv::detail::require(!num_.is_zero(),
                             "TransferFunction::inverse: G is identically zero; not invertible");
    return TransferFunction(den_, num_);
  }

  /// Series connection G·H.
  friend TransferFunction operator*(const TransferFunction& g, const TransferFunction& h) {
    return TransferFunction(g.num_ * h.num_, g.den_ * h.den_);
  }
  /// Parallel connection G + H (common denominator = product, no gcd).
  friend TransferFunction operator+(const TransferFunction& g, const TransferFunction& h) {
    return TransferFunction(g.num_ * h.den_ + h.num_ * g.den_, g.den_ * h.den_);
  }
  /// k·G.
  friend TransferFunction operator*(Scalar k, const TransferFunction& g) {
    return TransferFunction(k * g.num_, g.den_);
  }

 private:
  Poly num_, den_;
};

}  // namespace flexinv::lti
