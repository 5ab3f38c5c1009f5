#pragma once
/// \file lti/balance.hpp
/// Diagonal similarity balancing (Parlett & Reinsch), the one balancing routine
/// of the library: eigenvalues (lti/zeros.hpp, polynomial roots), exponentials
/// and responses of the pseudo-inversion (inversion/pseudo.hpp) all use it.

#include "flexinv/common.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/error.hpp"

#include <cmath>

namespace flexinv::lti {

/// Diagonal similarity balancing (Parlett & Reinsch, as LAPACK xGEBAL without
/// permutations): overwrites `a` by D⁻¹ a D with D = diag(d), powers of 2, so
/// that row and column norms are comparable; returns d. Eigenvalues are
/// unchanged (exactly: the scaling is by powers of the radix).
template <class Scalar>
Vector<Scalar> balance(Matrix<Scalar>& a, int max_sweeps = 100) {
  using std::abs;
  flexinv::detail::require<DimensionError>(a.rows() == a.cols(), "balance: matrix must be square (got ", a.rows(),
                                           "x", a.cols(), ")");
  flexinv::detail::require_all_finite("balance: matrix", a);
  flexinv::detail::require(max_sweeps >= 0, "balance: max_sweeps must be >= 0 (got ", max_sweeps, ")");
  const Eigen::Index n = a.rows();
  Vector<Scalar> d = Vector<Scalar>::Ones(n);
  const Scalar radix = Scalar(2), sqrdx = radix * radix;
  bool done = false;
  for (int sweep = 0; sweep < max_sweeps && !done; ++sweep) {
    done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      Scalar c = 0, r = 0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        c += abs(a(j, i));
        r += abs(a(i, j));
      }
      if (c == Scalar(0) || r == Scalar(0)) continue;
      Scalar g = r / radix, f = 1;
      const Scalar s = c + r;
      while (c < g) {
        f *= radix;
        c *= sqrdx;
      }
      g = r * radix;
      while (c > g) {
        f /= radix;
        c /= sqrdx;
      }
      if ((c + r) / f < Scalar(0.95) * s) {
        done = false;
        a.row(i) /= f;
        a.col(i) *= f;
        d(i) *= f;
      }
    }
  }
  return d;
}

/// The scaling d of balance() for A, leaving A unchanged: diag(d)⁻¹ A diag(d)
/// is the balanced matrix.
template <class Scalar>
Vector<Scalar> balancing_scaling(Matrix<Scalar> a, int max_sweeps = 100) {
  return balance(a, max_sweeps);
}

/// The same system in balanced coordinates x = diag(d) x̃ (d from balance() of
/// A): Ã = D⁻¹ A D, B̃ = D⁻¹ B, C̃ = C D, D unchanged. Transfer function and
/// eigenvalues are those of `sys` (an exact similarity by powers of 2); pole
/// placement and exponentials on a badly scaled companion form need it.
template <class Scalar>
StateSpace<Scalar> balanced(const StateSpace<Scalar>& sys, int max_sweeps = 100) {
  Matrix<Scalar> a = sys.A;
  const Vector<Scalar> d = balance(a, max_sweeps);
  return StateSpace<Scalar>(a, d.cwiseInverse().asDiagonal() * sys.B, sys.C * d.asDiagonal(), sys.D);
}

}  // namespace flexinv::lti
