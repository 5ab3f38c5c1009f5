#pragma once
/// \file inversion/detail/pseudo_stages.hpp
/// The pseudo-inversion's normal equations G = DᵀD solved stage by stage in
/// time, without forming or factoring G densely: O(ℓ k²) per factorization
/// and per solve, O(ℓ² n) for a dense block of G⁻¹, instead of O(ℓ³).
///
/// Every column of D (detail/pseudo_design.hpp) is explicit on a few samples
/// [first, end) and, for a response column, a free response C̃ Φ^(k−end) X from
/// a tail state X after them. Cut the samples into windows [K_I, K_I+1). The
/// rows of window I depend on the earlier unknowns only through
///   z_I = (s_I, θ_T):  s_I = Σ Φ^(K_I − end_c) X_c θ_c over the tails started
///   by K_I (the closed-loop state they left), and θ_T the unknowns whose
///   explicit rows straddle K_I;
/// and z_I+1 = Π_z z_I + Π_n θ_new is linear in z_I and the unknowns new in
/// window I (first ∈ window). So ½θᵀGθ − gᵀθ = Σ_I ½‖L_I (z_I, θ_new,I)‖² −
/// g_newᵀθ_new: a discrete-time LQ problem, solved by a backward Riccati sweep
/// (the cost to go ½zᵀP z − qᵀz) and a forward pass. Each stage Hessian H_nn
/// is a Schur complement of G (the unknowns eliminated in reverse order of
/// time), so it is positive definite when G is and its Cholesky pivots are
/// pivots of G (the rank check).
///
/// G⁻¹ is the covariance of θ ~ N(0, G⁻¹), and the sweep writes θ_new,I =
/// K_I z_I + ε_I with independent ε_I ~ N(0, H_nn,I⁻¹): the covariances follow
/// forward through the n + |T| states z (covariance()), so a dense block of G⁻¹
/// costs O(ℓ² (n + |T|)) and no O(ℓ³) step.

#include "flexinv/common.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include <algorithm>
#include <limits>
#include <numeric>
#include <vector>

namespace flexinv::inversion::detail {

/// One column of D in structured form: rows [first, end) of both outputs
/// explicit (values, 2 × (end − first)), then, if tail, C̃ Φ^(k − end) X.
template <class Scalar>
struct StagedColumn {
  Eigen::Index first = 0, end = 0;
  Matrix<Scalar> values;
  bool tail = false;
  Vector<Scalar> X;
};

/// How a factorization ended: ok, or the first unknown whose pivot failed
/// (-1 with ok = false: a stage Hessian was not positive definite at all).
template <class Scalar>
struct StagedFactorStatus {
  bool ok = true;
  int unknown = -1;
  Scalar ratio = 0;  ///< that pivot over G_jj
};

template <class Scalar>
class StagedNormalEquations {
 public:
  using Index = Eigen::Index;

  StagedNormalEquations() = default;

  /// Φ = e^{A t_s'} (n×n), C̃ (2×n: the two output rows of D for a tail), the
  /// columns, m samples, and the window length in samples (≥ 1).
  StagedNormalEquations(Matrix<Scalar> phi, Matrix<Scalar> Ct, std::vector<StagedColumn<Scalar>> cols, Index m,
                        Index window)
      : phi_(std::move(phi)), Ct_(std::move(Ct)), cols_(std::move(cols)), m_(m), W_(std::max<Index>(window, 1)) {
    const Index n = phi_.rows();
    pw_.push_back(Matrix<Scalar>::Identity(n, n));
    for (Index s = 1; s <= W_; ++s) pw_.push_back(phi_ * pw_.back());
    obs_.resize(W_);
    for (Index s = 0; s < W_; ++s) obs_[static_cast<size_t>(s)] = Ct_ * pw_[static_cast<size_t>(s)];
    by_first_.resize(cols_.size());
    std::iota(by_first_.begin(), by_first_.end(), 0);
    std::stable_sort(by_first_.begin(), by_first_.end(),
                     [&](int a, int b) { return cols_[static_cast<size_t>(a)].first < cols_[static_cast<size_t>(b)].first; });
  }

  Index unknowns() const { return static_cast<Index>(cols_.size()); }

  /// The sweep over the unknowns with active[c] != 0 (the others are absent:
  /// the factorization of G restricted to the active rows and columns).
  class Factor {
   public:
    const StagedFactorStatus<Scalar>& status() const { return status_; }

   private:
    friend class StagedNormalEquations;
    struct Stage {
      std::vector<int> present;  ///< straddlers (in the order of z) then the new unknowns
      Index nT = 0;
      Matrix<Scalar> L, Pz, Pn, K;
      Matrix<Scalar> Rnn;  ///< H_nn = R_nnᵀ R_nn (upper triangular)
      /// H_nn⁻¹ v
      template <class V>
      Matrix<Scalar> hsolve(const V& v) const {
        Matrix<Scalar> t = Rnn.transpose().template triangularView<Eigen::Lower>().solve(v);
        return Rnn.template triangularView<Eigen::Upper>().solve(t);
      }
    };
    std::vector<Stage> stages_;
    StagedFactorStatus<Scalar> status_;
  };

  /// Builds and factors the stages; diag = G's diagonal (for the pivot ratios),
  /// tol the rank tolerance. The status says whether a pivot failed.
  Factor factor(const std::vector<char>& active, const Vector<Scalar>& diag, Scalar tol) const {
    const Index n = phi_.rows();
    Factor f;
    std::vector<int> T;  // straddlers at the current window start
    size_t ptr = 0;
    for (Index K0 = 0; K0 < m_; K0 += W_) {
      const Index K1 = std::min(m_, K0 + W_), w = K1 - K0;
      typename Factor::Stage st;
      st.present = T;
      st.nT = static_cast<Index>(T.size());
      for (; ptr < by_first_.size() && cols_[static_cast<size_t>(by_first_[ptr])].first < K1; ++ptr)
        if (active[static_cast<size_t>(by_first_[ptr])]) st.present.push_back(by_first_[ptr]);
      const Index np = static_cast<Index>(st.present.size()), nz = n + st.nT, nn = np - st.nT;
      st.L.setZero(2 * w, nz + nn);
      for (Index k = K0; k < K1; ++k) st.L.block(2 * (k - K0), 0, 2, n) = obs_[static_cast<size_t>(k - K0)];
      std::vector<int> Tn;
      for (Index p = 0; p < np; ++p) {
        const auto& c = cols_[static_cast<size_t>(st.present[static_cast<size_t>(p)])];
        for (Index k = std::max(K0, c.first); k < K1; ++k) {
          if (k < c.end)
            st.L.block(2 * (k - K0), n + p, 2, 1) = c.values.col(k - c.first);
          else if (c.tail)
            st.L.block(2 * (k - K0), n + p, 2, 1).noalias() = obs_[static_cast<size_t>(k - c.end)] * c.X;
        }
        if (c.end > K1) Tn.push_back(st.present[static_cast<size_t>(p)]);
      }
      const Index nz1 = n + static_cast<Index>(Tn.size());
      Matrix<Scalar> Pi = Matrix<Scalar>::Zero(nz1, nz + nn);
      Pi.topLeftCorner(n, n) = pw_[static_cast<size_t>(w)];
      Index t = 0;
      for (Index p = 0; p < np; ++p) {
        const int id = st.present[static_cast<size_t>(p)];
        const auto& c = cols_[static_cast<size_t>(id)];
        if (c.end > K1) {
          Pi(n + t++, n + p) = 1;
        } else if (c.tail) {
          Pi.block(0, n + p, n, 1).noalias() = pw_[static_cast<size_t>(K1 - c.end)] * c.X;
        }
      }
      st.Pz = Pi.leftCols(nz);
      st.Pn = Pi.rightCols(nn);
      f.stages_.push_back(std::move(st));
      T = std::move(Tn);
    }
    // backward sweep in square-root form: P = RᵀR, and per stage the QR of
    // [L_I; R Π] with the new unknowns first gives R_nn (H_nn = R_nnᵀR_nn), R_nz
    // and the next R (never LᵀL: the conditioning of D, not of G)
    Matrix<Scalar> R(0, n + static_cast<Index>(T.size())), M;
    for (size_t I = f.stages_.size(); I-- > 0;) {
      auto& st = f.stages_[I];
      const Index nz = st.Pz.cols(), nn = st.Pn.cols(), rl = st.L.rows(), rr = R.rows();
      M.resize(rl + rr, nn + nz);
      M.topLeftCorner(rl, nn) = st.L.rightCols(nn);
      M.topRightCorner(rl, nz) = st.L.leftCols(nz);
      if (rr > 0) {
        M.bottomLeftCorner(rr, nn).noalias() = R * st.Pn;
        M.bottomRightCorner(rr, nz).noalias() = R * st.Pz;
      }
      const Index rk = std::min(M.rows(), M.cols());
      Eigen::HouseholderQR<Eigen::Ref<Matrix<Scalar>>> qr(M);
      if (rk < nn) {  // fewer rows than new unknowns: singular
        f.status_ = {false, st.present[static_cast<size_t>(st.nT + rk)], Scalar(0)};
        return f;
      }
      st.Rnn = M.topLeftCorner(nn, nn).template triangularView<Eigen::Upper>();
      for (Index j = 0; j < nn; ++j) {
        const int id = st.present[static_cast<size_t>(st.nT + j)];
        const Scalar piv = st.Rnn(j, j) * st.Rnn(j, j);
        if (!(piv > tol * diag(id))) {
          f.status_ = {false, id, piv / diag(id)};
          return f;
        }
      }
      st.K = -st.Rnn.template triangularView<Eigen::Upper>().solve(M.block(0, nn, nn, nz));
      R = M.block(nn, nn, rk - nn, nz).template triangularView<Eigen::Upper>();
      st.L.resize(0, 0);
    }
    return f;
  }

  /// x = G_a⁻¹ g on the active unknowns of f (g, x: one entry per unknown; x is
  /// zero on the others).
  Vector<Scalar> solve(const Factor& f, const Vector<Scalar>& g) const {
    const Index n = phi_.rows();
    const size_t p = f.stages_.size();
    std::vector<Vector<Scalar>> k(p);
    Vector<Scalar> q = Vector<Scalar>::Zero(p > 0 ? f.stages_.back().Pz.rows() : n), h;
    for (size_t I = p; I-- > 0;) {
      const auto& st = f.stages_[I];
      const Index nz = st.Pz.cols(), nn = st.Pn.cols();
      Vector<Scalar> hn = st.Pn.transpose() * q;
      for (Index j = 0; j < nn; ++j) hn(j) += g(st.present[static_cast<size_t>(st.nT + j)]);
      h.noalias() = st.Pz.transpose() * q;
      if (nn > 0) {
        k[I] = st.hsolve(hn);
        h.noalias() += st.K.transpose() * hn;
      }
      q.swap(h);
      (void)nz;
    }
    Vector<Scalar> x = Vector<Scalar>::Zero(unknowns()), z = Vector<Scalar>::Zero(n), th, z1;
    for (size_t I = 0; I < p; ++I) {
      const auto& st = f.stages_[I];
      const Index nn = st.Pn.cols();
      z1.noalias() = st.Pz * z;
      if (nn > 0) {
        th.noalias() = st.K * z;
        th += k[I];
        for (Index j = 0; j < nn; ++j) x(st.present[static_cast<size_t>(st.nT + j)]) = th(j);
        z1.noalias() += st.Pn * th;
      }
      z.swap(z1);
    }
    return x;
  }

  /// (G_a⁻¹)(wanted, wanted) for the active unknowns wanted[c] != 0, in
  /// increasing order of c: the covariances carried forward through z.
  Matrix<Scalar> covariance(const Factor& f, const std::vector<char>& wanted) const {
    const Index n = phi_.rows();
    std::vector<Index> pos(cols_.size(), -1);
    Index nw = 0;
    for (size_t c = 0; c < cols_.size(); ++c)
      if (wanted[c]) pos[c] = nw++;
    Matrix<Scalar> out = Matrix<Scalar>::Zero(nw, nw);
    Matrix<Scalar> Sig = Matrix<Scalar>::Zero(n, n), C(n, 0), A, KS, Hinv, M, S1, C1, KC, Kw;
    std::vector<Index> done;  // output positions of the columns of C
    std::vector<Index> rows;  // rows of K (stage-local) that are wanted
    for (const auto& st : f.stages_) {
      const Index nz = st.Pz.cols(), nn = st.Pn.cols(), nd = static_cast<Index>(done.size());
      A = st.Pz;
      if (nn == 0) {
        C1.noalias() = A * C;
        C.swap(C1);
        S1.noalias() = A * Sig * A.transpose();
        Sig = Scalar(0.5) * (S1 + S1.transpose());
        continue;
      }
      A.noalias() += st.Pn * st.K;
      Hinv = st.hsolve(Matrix<Scalar>::Identity(nn, nn));
      KS.noalias() = st.K * Sig;
      rows.clear();
      for (Index j = 0; j < nn; ++j)
        if (pos[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + j)])] >= 0) rows.push_back(j);
      const Index nr = static_cast<Index>(rows.size());
      if (nr > 0) {
        Kw.resize(nr, nz);
        for (Index a = 0; a < nr; ++a) Kw.row(a) = st.K.row(rows[static_cast<size_t>(a)]);
        if (nd > 0) {
          KC.noalias() = Kw * C;  // Cov(θ_new, earlier wanted)
          for (Index a = 0; a < nr; ++a) {
            const Index pa = pos[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + rows[static_cast<size_t>(a)])])];
            for (Index b = 0; b < nd; ++b) out(pa, done[static_cast<size_t>(b)]) = out(done[static_cast<size_t>(b)], pa) = KC(a, b);
          }
        }
        for (Index a = 0; a < nr; ++a)
          for (Index b = 0; b < nr; ++b) {
            const Index ja = rows[static_cast<size_t>(a)], jb = rows[static_cast<size_t>(b)];
            out(pos[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + ja)])],
                pos[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + jb)])]) =
                KS.row(ja).dot(st.K.row(jb)) + Hinv(ja, jb);
          }
      }
      // Cov(z', θ_new) = A Σ Kᵀ + Π_n H⁻¹, wanted columns only; C' = [A C, that]
      M.noalias() = A * KS.transpose();
      M.noalias() += st.Pn * Hinv;
      C1.resize(A.rows(), nd + nr);
      if (nd > 0) C1.leftCols(nd).noalias() = A * C;
      for (Index a = 0; a < nr; ++a) {
        C1.col(nd + a) = M.col(rows[static_cast<size_t>(a)]);
        done.push_back(pos[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + rows[static_cast<size_t>(a)])])]);
      }
      C.swap(C1);
      S1.noalias() = A * Sig * A.transpose();
      S1.noalias() += st.Pn * Hinv * st.Pn.transpose();
      Sig = Scalar(0.5) * (S1 + S1.transpose());
    }
    return out;
  }

 private:
  Matrix<Scalar> phi_, Ct_;
  std::vector<StagedColumn<Scalar>> cols_;
  Index m_ = 0, W_ = 1;
  std::vector<Matrix<Scalar>> pw_, obs_;  ///< Φ^s (s ≤ W), C̃ Φ^s (s < W)
  std::vector<int> by_first_;
};

}  // namespace flexinv::inversion::detail
