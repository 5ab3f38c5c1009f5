#pragma once
/// \file inversion/detail/small_inverse.hpp
/// Inverse of a small dense matrix (the N_e × N_e operators of one grid
/// frequency) by Gauss–Jordan elimination with partial pivoting, in place and
/// without allocation, with its exact reciprocal 1-norm condition number.

#include "flexinv/common.hpp"

#include <cmath>
#include <complex>
#include <limits>

namespace flexinv::inversion::detail {

/// inv = a⁻¹ by Gauss–Jordan elimination with partial pivoting (pivot of
/// largest |·|², so no hypot per candidate); `a` is overwritten (pass a copy).
/// Returns false when a pivot is exactly zero (inv is then meaningless).
template <class Work, class Out>
bool gauss_jordan_inverse(Work& a, Out&& inv) {
  using Scalar = typename Work::Scalar;
  using std::norm;
  const Eigen::Index m = a.rows();
  inv.setIdentity();
  for (Eigen::Index k = 0; k < m; ++k) {
    Eigen::Index p = k;
    double best = norm(a(k, k));
    for (Eigen::Index i = k + 1; i < m; ++i)
      if (const double v = norm(a(i, k)); v > best) {
        best = v;
        p = i;
      }
    if (best == 0.0) return false;
    if (p != k) {
      a.row(p).swap(a.row(k));
      inv.row(p).swap(inv.row(k));
    }
    const Scalar piv = Scalar(1.0) / a(k, k);
    a.row(k) *= piv;
    inv.row(k) *= piv;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (i == k) continue;
      const Scalar f = a(i, k);
      if (f == Scalar(0.0)) continue;
      a.row(i) -= f * a.row(k);
      inv.row(i) -= f * inv.row(k);
    }
  }
  return true;
}

/// 1 / (‖a‖₁ ‖a⁻¹‖₁) from a and its computed inverse (0 when the inverse is
/// not finite): the exact value that an LU condition estimate bounds from above.
template <class A, class Inv>
double reciprocal_condition(const A& a, const Inv& inv) {
  const double na = a.cwiseAbs().colwise().sum().maxCoeff();
  const double ni = inv.cwiseAbs().colwise().sum().maxCoeff();
  return std::isfinite(ni) && ni > 0 && na > 0 ? 1.0 / (na * ni) : 0.0;
}

}  // namespace flexinv::inversion::detail
