#pragma once
/// \file inversion/plant_conversion.hpp
/// The plant as the README writes it (lti::TransferFunction, coefficients)
/// and as the exact inversion takes it (inversion::ZpkPlant, roots): the two
/// conversions, so that a G(s) goes straight into InverseExpansion::from_plant.

#include "flexinv/error.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/lti/transfer_function.hpp"

namespace flexinv::inversion {

/// The zeros, poles and gain (ratio of leading coefficients) of `g`; G(s) is
/// unchanged. Throws InvalidArgument for a zero numerator (no plant to invert)
/// or roots that ZpkPlant::validate() refuses.
template <class Scalar>
ZpkPlant<Scalar> to_zpk(const lti::TransferFunction<Scalar>& g) {
  flexinv::detail::require(!g.num().is_zero(),
                           "to_zpk: the transfer function's numerator is zero (G = 0): nothing to invert");
  ZpkPlant<Scalar> p;
  p.zeros = g.zeros();
  p.poles = g.poles();
  p.gain = g.num().leading() / g.den().leading();
  p.validate();
  return p;
}

/// G(s) = gain · Π(s − zᵢ) / Π(s − pⱼ) as coefficients (monic denominator).
/// Throws InvalidArgument if ZpkPlant::validate() refuses `p`.
template <class Scalar>
lti::TransferFunction<Scalar> to_transfer_function(const ZpkPlant<Scalar>& p) {
  p.validate();
  return lti::TransferFunction<Scalar>::from_zpk(p.zeros, p.poles, p.gain);
}

}  // namespace flexinv::inversion
