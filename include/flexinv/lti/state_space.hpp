#pragma once
/// \file lti/state_space.hpp
/// Continuous-time state-space system ẋ = A x + B u, y = C x + D u.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

namespace flexinv::lti {

/// A continuous-time LTI system (A, B, C, D) with n states, m inputs, p outputs.
/// Invariant: A is n×n, B n×m, C p×n, D p×m, all entries finite (checked by the
/// constructor; the members are public for reading, use the constructor to build).
template <class Scalar = double>
struct StateSpace {
  Matrix<Scalar> A, B, C, D;

  StateSpace() = default;

  /// Checks sizes and finiteness; throws DimensionError / InvalidArgument.
  StateSpace(Matrix<Scalar> a, Matrix<Scalar> b, Matrix<Scalar> c, Matrix<Scalar> d)
      : A(std::move(a)), B(std::move(b)), C(std::move(c)), D(std::move(d)) {
    validate();
  }

  /// Number of states n.
  Eigen::Index states() const { return A.rows(); }
  /// Number of inputs m.
  Eigen::Index inputs() const { return B.cols(); }
  /// Number of outputs p.
  Eigen::Index outputs() const { return C.rows(); }
  /// True for one input and one output.
  bool is_siso() const { return inputs() == 1 && outputs() == 1; }

  /// Throws unless the invariant holds.
  void validate() const {
    flexinv::detail::require<DimensionError>(A.rows() == A.cols(), "StateSpace: A must be square (got ",
                                    A.rows(), "x", A.cols(), ")");
    flexinv::detail::require<DimensionError>(B.rows() == A.rows(), "StateSpace: B must have ", A.rows(),
                                    " rows like A (got ", B.rows(), ")");
    flexinv::detail::require<DimensionError>(C.cols() == A.rows(), "StateSpace: C must have ", A.rows(),
                                    " columns like A (got ", C.cols(), ")");
    flexinv::detail::require<DimensionError>(D.rows() == C.rows() && D.cols() == B.cols(),
                                    "StateSpace: D must be ", C.rows(), "x", B.cols(), " (got ",
                                    D.rows(), "x", D.cols(), ")");
    flexinv::detail::require_all_finite("StateSpace: A", A);
    flexinv::detail::require_all_finite("StateSpace: B", B);
    flexinv::detail::require_all_finite("StateSpace: C", C);
    flexinv::detail::require_all_finite("StateSpace: D", D);
  }
};

}  // namespace flexinv::lti
