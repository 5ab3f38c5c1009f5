#pragma once
/// \file common.hpp
/// Types and per-Scalar tolerances shared by every module.

#include <Eigen/Core>

#include <complex>
#include <limits>

namespace flexinv {

template <class Scalar>
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
template <class Scalar>
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
template <class Scalar>
using CVector = Eigen::Matrix<std::complex<Scalar>, Eigen::Dynamic, 1>;
template <class Scalar>
using CMatrix = Eigen::Matrix<std::complex<Scalar>, Eigen::Dynamic, Eigen::Dynamic>;

using VectorXd = Vector<double>;
using MatrixXd = Matrix<double>;
using VectorXcd = CVector<double>;

/// Per-Scalar tolerances, in one place (float gets looser ones).
template <class Scalar>
struct Tolerances {
  /// Machine epsilon of Scalar.
  static constexpr Scalar eps = std::numeric_limits<Scalar>::epsilon();
  /// Relative tolerance under which two roots are taken as one (multiplicity).
  static constexpr Scalar root_merge = Scalar(1e-7);
  /// |Re z| / |z| under which a root counts as lying on the imaginary axis.
  static constexpr Scalar imag_axis = Scalar(1e-9);
  /// Relative size of an imaginary part under which a root is taken as real.
  static constexpr Scalar real_root = Scalar(1e-10);
};

template <>
struct Tolerances<float> {
  static constexpr float eps = std::numeric_limits<float>::epsilon();
  static constexpr float root_merge = 1e-3f;
  static constexpr float imag_axis = 1e-4f;
  static constexpr float real_root = 1e-4f;
};

}  // namespace flexinv
