#pragma once
/// \file opt/detail/symmetry.hpp
/// The symmetry check of a Gram matrix shared by the least-squares solvers.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <algorithm>
#include <cmath>

namespace flexinv::opt::detail {

/// Relative asymmetry a Gram matrix may show (rounding of DᵀD formed by a
/// general product): |G_ij − G_ji| ≤ gram_symmetry_tolerance · sqrt(G_ii G_jj).
template <class Scalar>
constexpr Scalar gram_symmetry_tolerance() {
  return Scalar(1e-10);
}

/// Throws InvalidArgument naming the first entry of G that breaks symmetry.
template <class Scalar>
void check_symmetric(const char* name, const Matrix<Scalar>& G) {
  const Scalar tol = gram_symmetry_tolerance<Scalar>();
  // fast pass by square tiles (vectorized, cache-friendly transposed reads), a
  // hair stricter than the test below; the ordered scan below runs only when it
  // fails, to decide and to name the first offending entry
  if (G.rows() == G.cols()) {
    constexpr Eigen::Index tile = 32;
    const Eigen::Index n = G.rows();
    const Vector<Scalar> sd = G.diagonal().cwiseAbs().cwiseSqrt();
    const Scalar tf = tol * (1 - Scalar(1e-6));
    bool ok = true;
    for (Eigen::Index c0 = 0; ok && c0 < n; c0 += tile) {
      const Eigen::Index wc = std::min(tile, n - c0);
      for (Eigen::Index r0 = c0; ok && r0 < n; r0 += tile) {
        const Eigen::Index wr = std::min(tile, n - r0);
        ok = ((G.block(r0, c0, wr, wc) - G.block(c0, r0, wc, wr).transpose()).array().abs() <=
              tf * (sd.segment(r0, wr) * sd.segment(c0, wc).transpose()).array())
                 .all();
      }
    }
    if (ok) return;
  }
  for (Eigen::Index c = 0; c < G.cols(); ++c)
    for (Eigen::Index r = c + 1; r < G.rows(); ++r) {
      const Scalar d = G(r, c) - G(c, r);
      if (d * d <= tol * tol * std::abs(G(r, r) * G(c, c))) continue;
      {
        const Scalar s = std::sqrt(std::abs(G(r, r) * G(c, c)));
        throw InvalidArgument(::flexinv::detail::message(
            name, " must be symmetric: |G(", r, ",", c, ") - G(", c, ",", r, ")| = ", std::abs(d), " (G(", r, ",", c, ") = ",
            G(r, c), ", G(", c, ",", r, ") = ", G(c, r), ") exceeds ", tol, " * sqrt(G(", r, ",", r, ") G(", c, ",", c,
            ")) = ", tol * s, "; pass D^T D (symmetrize with (G + G^T)/2 if it was formed by a general product)"));
      }
    }
}

}  // namespace flexinv::opt::detail
