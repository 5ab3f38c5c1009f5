#pragma once
/// \file opt/detail/range_cholesky.hpp
/// An up/down-dated Cholesky factor of a principal block of a fixed SPD
/// matrix: the working factorization of the box-constrained least-squares
/// active-set methods (opt/box_lsq.hpp), kept over G = S⁻¹ for the list of
/// bound unknowns (range-space form).

#include "flexinv/common.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

namespace flexinv::opt::detail {

/// Cholesky factor L Lᵀ = G(F, F) of a principal block of G for an ordered
/// index list F, up/down-dated when an index enters or leaves F (O(|F|²) each).
/// The active-set method keeps it over G = S⁻¹ for the list of bound unknowns.
template <class Scalar>
class FreeCholesky {
 public:
  FreeCholesky(const Matrix<Scalar>& G, Scalar rank_tol) : G_(G), tol_(rank_tol) {}

  const std::vector<int>& free() const { return F_; }
  int size() const { return static_cast<int>(F_.size()); }

  /// Full factorization of G(F,F); false when a pivot is too small.
  bool factor(const std::vector<int>& F) {
    F_ = F;
    const int k = size();
    reserve(k);
    for (int c = 0; c < k; ++c)
      for (int r = c; r < k; ++r) L_(r, c) = G_(F_[r], F_[c]);
    auto block = L_.topLeftCorner(k, k);
    Eigen::LLT<Eigen::Ref<Matrix<Scalar>>> llt(block);  // in place
    if (llt.info() != Eigen::Success) {
      failed_ = -1;
      ratio_ = 0;
      return false;
    }
    for (int c = 0; c < k; ++c)
      if (!(L_(c, c) * L_(c, c) > tol_ * G_(F_[c], F_[c]))) {
        failed_ = F_[c];
        ratio_ = L_(c, c) * L_(c, c) / G_(F_[c], F_[c]);
        return false;
      }
    return true;
  }

  /// Appends variable j; false (and no change) when it would make the block singular.
  bool add(int j) {
    const int k = size();
    reserve(k + 1);
    Vector<Scalar> l(k);
    for (int r = 0; r < k; ++r) l(r) = G_(F_[r], j);
    if (k > 0) L_.topLeftCorner(k, k).template triangularView<Eigen::Lower>().solveInPlace(l);
    const Scalar d2 = G_(j, j) - l.squaredNorm();
    if (!(d2 > tol_ * G_(j, j))) {
      failed_ = j;
      ratio_ = d2 / G_(j, j);
      return false;
    }
    L_.row(k).head(k) = l.transpose();
    L_(k, k) = std::sqrt(d2);
    F_.push_back(j);
    return true;
  }

  /// Position of variable j in F, or -1.
  int position(int j) const {
    const auto it = std::find(F_.begin(), F_.end(), j);
    return it == F_.end() ? -1 : static_cast<int>(it - F_.begin());
  }
  /// The variable whose pivot failed in the last factor()/add() that returned
  /// false (-1: the factorization itself broke down), and its pivot ratio d²/G_jj.
  int failed() const { return failed_; }
  Scalar failed_ratio() const { return ratio_; }

  /// Removes the variable at position p of F (rank-one update of the trailing block).
  void remove(int p) {
    const int k = size();
    const int m = k - p - 1;  // trailing size
    Vector<Scalar> x = L_.col(p).segment(p + 1, m);
    // shift rows/cols p+1.. up/left by one
    for (int c = 0; c < k - 1; ++c) {
      const int src_c = c < p ? c : c + 1;
      for (int r = std::max(c, p); r < k - 1; ++r) L_(r, c) = L_(r + 1, src_c);
    }
    // rank-one update of the trailing m×m block starting at (p, p)
    for (int i = 0; i < m; ++i) {
      const int a = p + i;
      const Scalar Lii = L_(a, a);
      const Scalar r = std::sqrt(Lii * Lii + x(i) * x(i));  // no overflow: |x(i)| <= sqrt(G_jj)
      const Scalar c = r / Lii, s = x(i) / Lii;
      L_(a, a) = r;
      const int rest = m - i - 1;
      if (rest > 0) {
        auto col = L_.col(a).segment(a + 1, rest);
        auto xs = x.segment(i + 1, rest);
        col = (col + s * xs) / c;
        xs = c * xs - s * col;
      }
    }
    F_.erase(F_.begin() + p);
  }

  /// Solves G(F,F) z = rhs in place (rhs ordered like F).
  void solve(Vector<Scalar>& rhs) const {
    const int k = size();
    if (k == 0) return;
    L_.topLeftCorner(k, k).template triangularView<Eigen::Lower>().solveInPlace(rhs);
    L_.topLeftCorner(k, k).transpose().template triangularView<Eigen::Upper>().solveInPlace(rhs);
  }

 private:
  /// L_ holds at least k rows and columns (grown by doubling, contents kept):
  /// the factor is as large as the bound list, not as G.
  void reserve(int k) {
    const Eigen::Index cap = L_.rows();
    if (k <= cap) return;
    const Eigen::Index want = std::min<Eigen::Index>(G_.rows(), std::max<Eigen::Index>({Eigen::Index(k), 2 * cap, 32}));
    L_.conservativeResize(want, want);
  }

  const Matrix<Scalar>& G_;
  Scalar tol_;
  Matrix<Scalar> L_;
  std::vector<int> F_;
  int failed_ = -1;
  Scalar ratio_ = 0;
};

}  // namespace flexinv::opt::detail
