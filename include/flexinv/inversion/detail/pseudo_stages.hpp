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
/// g_newᵀθ_new: a discrete-time LQ problem, solved by a backward sweep (the
/// cost to go ½zᵀP z − qᵀz) and a forward pass. The sweep is in square-root
/// form, P = RᵀR: per window one Householder QR of [L_I; R Π] with the new
/// unknowns first, so it works at D's conditioning, never at DᵀD's (the
/// normal-equation Riccati, H = LᵀL + ΠᵀPΠ, lost up to 38× the dense
/// Cholesky's accuracy). Each stage Hessian H_nn = R_nnᵀR_nn is a Schur
/// complement of G (the unknowns eliminated in reverse order of time), so it
/// is positive definite when G is and its pivots R_nn(j,j)² are pivots of G
/// (the rank check).
///
/// G⁻¹ is the covariance of θ ~ N(0, G⁻¹), and the sweep writes θ_new,I =
/// K_I z_I + ε_I with independent ε_I ~ N(0, H_nn,I⁻¹): the covariances follow
/// forward through the n + |T| states z (covariance()), so a dense block of G⁻¹
/// costs O(ℓ² (n + |T|)) and no O(ℓ³) step. Here |T| ≤ 2(d + 1), k = n + |T|
/// plus the window's new unknowns.

#include "flexinv/common.hpp"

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
    std::vector<Matrix<Scalar>> pw{Matrix<Scalar>::Identity(n, n)}, obs;
    for (Index s = 1; s <= W_; ++s) pw.push_back(phi_ * pw.back());
    for (Index s = 0; s < W_; ++s) obs.push_back(Ct_ * pw[static_cast<size_t>(s)]);
    std::vector<int> by_first(cols_.size());
    std::iota(by_first.begin(), by_first.end(), 0);
    std::stable_sort(by_first.begin(), by_first.end(),
                     [&](int a, int b) { return cols_[static_cast<size_t>(a)].first < cols_[static_cast<size_t>(b)].first; });
    // every column's rows in each window it meets, and what it leaves in z' (for
    // all unknowns: a factorization over a subset takes its columns from these)
    std::vector<int> T;
    size_t ptr = 0;
    for (Index K0 = 0; K0 < m_; K0 += W_) {
      const Index K1 = std::min(m_, K0 + W_), w = K1 - K0;
      Window win;
      win.present = T;
      win.nT = static_cast<Index>(T.size());
      for (; ptr < by_first.size() && cols_[static_cast<size_t>(by_first[ptr])].first < K1; ++ptr)
        win.present.push_back(by_first[ptr]);
      const Index np = static_cast<Index>(win.present.size());
      win.Ls.resize(2 * w, n);
      for (Index k = K0; k < K1; ++k) win.Ls.middleRows(2 * (k - K0), 2) = obs[static_cast<size_t>(k - K0)];
      win.Lc.setZero(2 * w, np);
      win.tail.setZero(n, np);
      win.stays.assign(static_cast<size_t>(np), 0);
      win.Phw = pw[static_cast<size_t>(w)];
      std::vector<int> Tn;
      for (Index p = 0; p < np; ++p) {
        const auto& c = cols_[static_cast<size_t>(win.present[static_cast<size_t>(p)])];
        for (Index k = std::max(K0, c.first); k < K1; ++k) {
          if (k < c.end)
            win.Lc.block(2 * (k - K0), p, 2, 1) = c.values.col(k - c.first);
          else if (c.tail)
            win.Lc.block(2 * (k - K0), p, 2, 1).noalias() = obs[static_cast<size_t>(k - c.end)] * c.X;
        }
        if (c.end > K1) {
          win.stays[static_cast<size_t>(p)] = 1;
          Tn.push_back(win.present[static_cast<size_t>(p)]);
        } else if (c.tail) {
          win.tail.col(p).noalias() = pw[static_cast<size_t>(K1 - c.end)] * c.X;
        }
      }
      windows_.push_back(std::move(win));
      T = std::move(Tn);
    }
  }

  /// D θ (2 rows per sample: output 0, output 1), window by window.
  Vector<Scalar> apply(const Vector<Scalar>& theta) const {
    const Index n = phi_.rows();
    Vector<Scalar> r(2 * m_), sv = Vector<Scalar>::Zero(n), s1(n), tp;
    Index row = 0;
    for (const Window& win : windows_) {
      tp.resize(static_cast<Index>(win.present.size()));
      for (Index p = 0; p < tp.size(); ++p) tp(p) = theta(win.present[static_cast<size_t>(p)]);
      auto rr = r.segment(row, win.Ls.rows());
      rr.noalias() = win.Ls * sv;
      rr.noalias() += win.Lc * tp;
      s1.noalias() = win.Phw * sv;
      s1.noalias() += win.tail * tp;
      sv.swap(s1);
      row += win.Ls.rows();
    }
    return r;
  }
  /// Dᵀ r (the adjoint of apply).
  Vector<Scalar> apply_transpose(const Vector<Scalar>& r) const {
    const Index n = phi_.rows();
    Vector<Scalar> g = Vector<Scalar>::Zero(unknowns()), lam = Vector<Scalar>::Zero(n), l1(n), tp;
    Index row = 2 * m_;
    for (size_t I = windows_.size(); I-- > 0;) {
      const Window& win = windows_[I];
      row -= win.Ls.rows();
      const auto rr = r.segment(row, win.Ls.rows());
      tp.noalias() = win.Lc.transpose() * rr;
      tp.noalias() += win.tail.transpose() * lam;
      for (Index p = 0; p < tp.size(); ++p) g(win.present[static_cast<size_t>(p)]) += tp(p);
      l1.noalias() = win.Ls.transpose() * rr;
      l1.noalias() += win.Phw.transpose() * lam;
      lam.swap(l1);
    }
    return g;
  }

  /// G's diagonal, ‖D e_j‖², from the structure (the tails by the observability
  /// sums of C̃ Φ^s, accumulated backward in time): O(m n³ + ℓ n²).
  Vector<Scalar> gram_diagonal() const {
    const Index n = phi_.rows();
    Vector<Scalar> d(unknowns());
    std::vector<Index> order(cols_.size());
    std::iota(order.begin(), order.end(), Index(0));
    std::sort(order.begin(), order.end(),
              [&](Index a, Index b) { return cols_[static_cast<size_t>(a)].end > cols_[static_cast<size_t>(b)].end; });
    const Matrix<Scalar> Q = Ct_.transpose() * Ct_;
    Matrix<Scalar> Wo = Matrix<Scalar>::Zero(n, n), tmp(n, n);  // Wo = Σ_{k ≥ K} Φ^(k−K)ᵀ Q Φ^(k−K) at K
    Index K = m_;
    for (const Index j : order) {
      const auto& c = cols_[static_cast<size_t>(j)];
      d(j) = c.values.squaredNorm();
      if (!c.tail) continue;
      for (; K > c.end; --K) {
        tmp.noalias() = Wo * phi_;
        Wo = Q;
        Wo.noalias() += phi_.transpose() * tmp;
      }
      d(j) += c.X.dot(Wo * c.X);
    }
    return d;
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
    f.stages_.resize(windows_.size());
    std::vector<Index> cz, cn;  // the window's present columns in z (active straddlers) and new ones
    for (size_t I = 0; I < windows_.size(); ++I) {
      const Window& win = windows_[I];
      auto& st = f.stages_[I];
      cz.clear();
      cn.clear();
      for (Index p = 0; p < static_cast<Index>(win.present.size()); ++p)
        if (active[static_cast<size_t>(win.present[static_cast<size_t>(p)])]) (p < win.nT ? cz : cn).push_back(p);
      const Index nT = static_cast<Index>(cz.size()), nn = static_cast<Index>(cn.size()), nz = n + nT;
      st.nT = nT;
      st.present.clear();
      for (const Index p : cz) st.present.push_back(win.present[static_cast<size_t>(p)]);
      for (const Index p : cn) st.present.push_back(win.present[static_cast<size_t>(p)]);
      // rows: [new | z] (the QR below eliminates the new unknowns first)
      st.L.resize(win.Ls.rows(), nn + nz);
      for (Index a = 0; a < nn; ++a) st.L.col(a) = win.Lc.col(cn[static_cast<size_t>(a)]);
      st.L.middleCols(nn, n) = win.Ls;
      for (Index a = 0; a < nT; ++a) st.L.col(nn + n + a) = win.Lc.col(cz[static_cast<size_t>(a)]);
      // z' = Π [z; new]: the state part, then the straddlers that stay (active ones, in order)
      Index nT1 = 0;
      for (Index p = 0; p < static_cast<Index>(win.present.size()); ++p)
        nT1 += win.stays[static_cast<size_t>(p)] && active[static_cast<size_t>(win.present[static_cast<size_t>(p)])];
      st.Pz.setZero(n + nT1, nz);
      st.Pn.setZero(n + nT1, nn);
      st.Pz.topLeftCorner(n, n) = win.Phw;
      Index t = 0;
      auto place = [&](Index p, auto&& col) {
        if (win.stays[static_cast<size_t>(p)])
          col(n + t++) = 1;
        else
          col.head(n) = win.tail.col(p);
      };
      // straddlers that stay keep their order in present; z' lists them before new ones
      for (Index p = 0; p < static_cast<Index>(win.present.size()); ++p) {
        if (!active[static_cast<size_t>(win.present[static_cast<size_t>(p)])]) continue;
        if (p < win.nT) {
          const Index a = static_cast<Index>(std::find(cz.begin(), cz.end(), p) - cz.begin());
          auto col = st.Pz.col(n + a);
          place(p, col);
        } else {
          const Index a = static_cast<Index>(std::find(cn.begin(), cn.end(), p) - cn.begin());
          auto col = st.Pn.col(a);
          place(p, col);
        }
      }
    }
    const Index nlast = f.stages_.empty() ? n : f.stages_.back().Pz.rows();
    // backward sweep in square-root form: P = RᵀR, and per stage the QR of
    // [L_I; R Π] with the new unknowns first gives R_nn (H_nn = R_nnᵀR_nn), R_nz
    // and the next R (never LᵀL: the conditioning of D, not of G)
    Matrix<Scalar> R(0, nlast), M;
    for (size_t I = f.stages_.size(); I-- > 0;) {
      auto& st = f.stages_[I];
      const Index nz = st.Pz.cols(), nn = st.Pn.cols(), rl = st.L.rows(), rr = R.rows();
      M.resize(rl + rr, nn + nz);
      M.topRows(rl) = st.L;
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
      const Index nn = st.Pn.cols();
      Vector<Scalar> hn = st.Pn.transpose() * q;
      for (Index j = 0; j < nn; ++j) hn(j) += g(st.present[static_cast<size_t>(st.nT + j)]);
      h.noalias() = st.Pz.transpose() * q;
      if (nn > 0) {
        k[I] = st.hsolve(hn);
        h.noalias() += st.K.transpose() * hn;
      }
      q.swap(h);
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
    Index nw = 0, nzmax = n;
    for (size_t c = 0; c < cols_.size(); ++c) nw += wanted[c] ? 1 : 0;
    for (const auto& st : f.stages_) nzmax = std::max(nzmax, st.Pz.rows());
    // acc: G⁻¹ over the wanted unknowns in their order of appearance (upper
    // triangle, written by column blocks); order[i]: the unknown that appeared i-th
    Matrix<Scalar> acc(nw, nw);
    std::vector<int> order;
    order.reserve(static_cast<size_t>(nw));
    // Cov(z_J, earlier wanted) = [Π C_b, C_r]: C_b at a base stage (its columns
    // are the first nb of acc), Π = A_{J-1}···A_base, C_r the columns new since,
    // carried every stage; re-based every kRebase columns. So the z-transition
    // touches every earlier column once per kRebase new ones, not once per stage.
    constexpr Index kRebase = 64;
    Matrix<Scalar> Sig = Matrix<Scalar>::Zero(n, n), A, KS, Hinv, M, S1, Kw, PnH, T;
    Index nnmax = 0;
    for (const auto& st : f.stages_) nnmax = std::max(nnmax, st.Pn.cols());
    Matrix<Scalar> Cb(nzmax, nw), Cr(nzmax, nw), Crn(nzmax, nw), Pi = Matrix<Scalar>::Identity(n, n);
    Matrix<Scalar> Y(kRebase + nnmax, nzmax);  // rows K_w Π of the columns new since the base
    Index nzb = n, nb = 0, nr_ = 0, nzc = n;  // base rows / columns, recent columns, rows of z now
    std::vector<Index> rows;
    for (const auto& st : f.stages_) {
      const Index nz = st.Pz.cols(), nn = st.Pn.cols(), nz1 = st.Pz.rows(), nd = nb + nr_;
      A = st.Pz;
      if (nn > 0) A.noalias() += st.Pn * st.K;
      rows.clear();
      for (Index j = 0; j < nn; ++j)
        if (wanted[static_cast<size_t>(st.present[static_cast<size_t>(st.nT + j)])]) rows.push_back(j);
      const Index nr = static_cast<Index>(rows.size());
      if (nn > 0) {
        Hinv = st.hsolve(Matrix<Scalar>::Identity(nn, nn));
        KS.noalias() = st.K * Sig;
      }
      if (nr > 0) {
        Kw.resize(nr, nz);
        for (Index a = 0; a < nr; ++a) Kw.row(a) = st.K.row(rows[static_cast<size_t>(a)]);
        if (nb > 0) Y.block(nr_, 0, nr, nzb).noalias() = Kw * Pi;  // the base block waits for the re-base (one product)
        if (nr_ > 0) acc.block(nb, nd, nr_, nr).noalias() = Cr.topLeftCorner(nzc, nr_).transpose() * Kw.transpose();
        for (Index a = 0; a < nr; ++a)
          for (Index b = 0; b <= a; ++b) {
            const Index ja = rows[static_cast<size_t>(a)], jb = rows[static_cast<size_t>(b)];
            acc(nd + b, nd + a) = KS.row(ja).dot(st.K.row(jb)) + Hinv(ja, jb);
          }
      }
      // z' = A z + Π_n ε: Π ← A Π, C_r ← [A C_r, Cov(z', θ_new,wanted)] with
      // Cov(z', θ_new) = A Σ Kᵀ + Π_n H⁻¹
      T.noalias() = A * Pi;
      Pi.swap(T);
      if (nr_ > 0) Crn.topLeftCorner(nz1, nr_).noalias() = A * Cr.topLeftCorner(nzc, nr_);
      if (nr > 0) {
        M.noalias() = A * KS.transpose();
        M.noalias() += st.Pn * Hinv;
        for (Index a = 0; a < nr; ++a) {
          Crn.block(0, nr_ + a, nz1, 1) = M.col(rows[static_cast<size_t>(a)]);
          order.push_back(st.present[static_cast<size_t>(st.nT + rows[static_cast<size_t>(a)])]);
        }
      }
      Cr.swap(Crn);
      nzc = nz1;
      nr_ += nr;
      if (nr_ >= kRebase || &st == &f.stages_.back()) {  // C_b ← [Π C_b, C_r], Π ← I
        if (nb > 0 && nr_ > 0)
          acc.block(0, nb, nb, nr_).noalias() = Cb.topLeftCorner(nzb, nb).transpose() * Y.topLeftCorner(nr_, nzb).transpose();
        if (nb > 0) Crn.topLeftCorner(nz1, nb).noalias() = Pi * Cb.topLeftCorner(nzb, nb);
        Crn.block(0, nb, nz1, nr_) = Cr.topLeftCorner(nz1, nr_);
        Cb.swap(Crn);
        nb += nr_;
        nr_ = 0;
        nzb = nz1;
        Pi.setIdentity(nz1, nz1);
      }
      S1.noalias() = A * Sig * A.transpose();
      if (nn > 0) {
        PnH.noalias() = st.Pn * Hinv;
        S1.noalias() += PnH * st.Pn.transpose();
      }
      Sig = Scalar(0.5) * (S1 + S1.transpose());
    }
    acc.template triangularView<Eigen::StrictlyLower>() = acc.transpose();
    // back to increasing order of the unknowns
    std::vector<Index> pos(cols_.size(), -1), perm(static_cast<size_t>(nw));
    Index k = 0;
    for (size_t c = 0; c < cols_.size(); ++c)
      if (wanted[c]) pos[c] = k++;
    bool identity = true;
    for (Index i = 0; i < nw; ++i) {
      perm[static_cast<size_t>(i)] = pos[static_cast<size_t>(order[static_cast<size_t>(i)])];
      identity = identity && perm[static_cast<size_t>(i)] == i;
    }
    if (identity) return acc;
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, Index> P(nw);  // P e_i = e_perm[i], applied in place
    for (Index i = 0; i < nw; ++i) P.indices()(i) = perm[static_cast<size_t>(i)];
    acc = P * acc;
    acc = acc * P.transpose();
    return acc;
  }

 private:
  Matrix<Scalar> phi_, Ct_;
  std::vector<StagedColumn<Scalar>> cols_;
  Index m_ = 0, W_ = 1;
  /// One window of samples with every column it meets (present: the
  /// straddlers at its start, nT of them, then the new ones).
  struct Window {
    std::vector<int> present;
    Index nT = 0;
    Matrix<Scalar> Ls, Lc;    ///< its rows of D: for the state s, for the present columns
    Matrix<Scalar> tail, Phw; ///< what each present column adds to s' (if its tail starts here); Φ^w
    std::vector<char> stays;  ///< the column straddles the window's end (it stays in z')
  };
  std::vector<Window> windows_;
};

}  // namespace flexinv::inversion::detail
