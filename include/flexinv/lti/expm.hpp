#pragma once
/// \file lti/expm.hpp
/// Matrix exponential and the augmented-exponential blocks the exact responses
/// are built from. One place for the choice of algorithm: Eigen's unsupported
/// MatrixFunctions module (Padé approximant with scaling and squaring, Higham
/// 2005), which works for real and complex matrices.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace flexinv::lti {

/// exp(M) of a square matrix M (real or complex); throws on a non-square or
/// non-finite M.
template <class Derived>
Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, Eigen::Dynamic> expm(
    const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  flexinv::detail::require<DimensionError>(m.rows() == m.cols(), "expm: matrix must be square (got ",
                                  m.rows(), "x", m.cols(), ")");
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> a = m;
  flexinv::detail::require_all_finite("expm: matrix", a);
  if (a.rows() == 0) return a;
  return a.exp();
}

}  // namespace flexinv::lti
