#pragma once
/// \file inversion/detail/pseudo_mimo_design.hpp
/// The structured design matrix of the multi-input multi-output B-spline
/// pseudo-inversion (Jetto, Orsini & Romagnoli, eqs. (28)–(34) with q
/// reference channels and p effort channels), never formed densely on the hot
/// path. The generalisation of detail/pseudo_design.hpp's SplineResponses to
/// q inputs and r output rows.
///
/// Column (j, i) is the sampled response of every output row to the basis
/// function B_i applied on input channel j. All channels share the basis and the
/// sample grid, so they share each column's support geometry (explicit rows
/// [first_i, k0_i), tail from k0_i) and the tail events: column (j, i) is a
/// block of explicit values over its support (r rows), then a free response
/// C Φ^s X_{j,i} from one state. Hence
///   - D f and Dᵀ v run one forward / adjoint recursion of one tail state for
///     all channels: O(m r n + q ℓ n + ℓ n²) plus the explicit parts;
///   - the Gram matrix is q² blocks, each computed like the SISO one (near pairs
///     through the explicit overlap and X_{a,i}ᵀ ρ_{b,j}, far pairs through the
///     propagated tails): O(q² (ℓ² n + ℓ·support·(r + n)) + q ℓ·support·n²);
/// with m samples, ℓ control points per channel, n states.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/detail/pseudo_design.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/traj/bspline.hpp"

#include <Eigen/Core>

#include <map>
#include <numeric>
#include <vector>

namespace flexinv::inversion::detail {

/// Sampled responses Y = C x (r rows) of ẋ = A x + B r_in (q input channels) to
/// each basis function on each input channel, on t_k = k t_s', k = 0..N. A, B,
/// C in the (balanced) coordinates the caller chose. Column index j ℓ + i:
/// channel j, basis function i (the stacking of eq. (28)).
template <class Scalar>
class MultiSplineResponses {
 public:
  using Index = Eigen::Index;

  MultiSplineResponses() = default;

  /// A (n×n), B (n×q), C (r×n); basis clamped uniform on [0, N t_s'].
  MultiSplineResponses(const Matrix<Scalar>& A, const Matrix<Scalar>& B, const Matrix<Scalar>& C,
                       const traj::BSplineBasis<Scalar>& basis, Index N, Scalar ts)
      : n_(A.rows()), m_(N + 1), ell_(basis.size()), d_(basis.degree()), nin_(static_cast<int>(B.cols())),
        nout_(static_cast<int>(C.rows())), C_(C) {
    const long spans = ell_ - d_;
    const long gg = std::gcd(static_cast<long>(N), spans);
    p_ = N / gg;       // knot spacing in fine steps t_s'/q
    q_ = spans / gg;   // sample spacing in fine steps
    const Index na = n_ + d_ + 1;
    Vector<Scalar> fact(d_ + 1);
    fact(0) = 1;
    for (int j = 1; j <= d_; ++j) fact(j) = fact(j - 1) * Scalar(j);
    // support geometry, shared by the channels
    first_.resize(static_cast<size_t>(ell_));
    k0_.resize(static_cast<size_t>(ell_));
    for (int i = 0; i < ell_; ++i) {
      const int mu0 = std::max(i, d_), mu1 = std::min(i + d_, ell_ - 1);
      const Index S0 = static_cast<Index>(mu0 - d_) * p_, T1 = static_cast<Index>(mu1 - d_ + 1) * p_;
      first_[static_cast<size_t>(i)] = (S0 + q_ - 1) / q_;
      k0_[static_cast<size_t>(i)] = T1 / q_ + 1;
    }
    seg_.assign(static_cast<size_t>(nin_), std::vector<Matrix<Scalar>>(static_cast<size_t>(ell_)));
    X_.assign(static_cast<size_t>(nin_), Matrix<Scalar>::Zero(n_, ell_));
    for (int ch = 0; ch < nin_; ++ch) {
      Matrix<Scalar> M = Matrix<Scalar>::Zero(na, na);
      M.topLeftCorner(n_, n_) = A;
      M.block(0, n_, n_, 1) = B.col(ch);
      for (int j = 0; j < d_; ++j) M(n_ + j, n_ + j + 1) = 1;
      std::vector<Matrix<Scalar>> E(static_cast<size_t>(q_ + 1));
      E[0] = Matrix<Scalar>::Identity(na, na);
      const Matrix<Scalar> E1 = lti::expm(Matrix<Scalar>(M * (ts / Scalar(q_))));
      for (Index j = 1; j < q_; ++j) E[static_cast<size_t>(j)] = E1 * E[static_cast<size_t>(j - 1)];
      E[static_cast<size_t>(q_)] = q_ == 1 ? E1 : lti::expm(Matrix<Scalar>(M * ts));
      if (ch == 0) phi_ = E[static_cast<size_t>(q_)].topLeftCorner(n_, n_);
      std::map<Index, int> interior_by_phase;
      Vector<Scalar> z(na), z2(na);
      for (int i = 0; i < ell_; ++i) {
        const int mu0 = std::max(i, d_), mu1 = std::min(i + d_, ell_ - 1);
        const Index S0 = static_cast<Index>(mu0 - d_) * p_, T1 = static_cast<Index>(mu1 - d_ + 1) * p_;
        const Index first = first_[static_cast<size_t>(i)], last = k0_[static_cast<size_t>(i)] - 1;
        const bool interior = i >= d_ && i <= ell_ - d_ - 1;
        const Index phase = first * q_ - S0;
        if (interior) {
          const auto hit = interior_by_phase.find(phase);
          if (hit != interior_by_phase.end()) {  // a shift of a column already computed
            seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)] = seg_[static_cast<size_t>(ch)][static_cast<size_t>(hit->second)];
            if (last + 1 < m_) X_[static_cast<size_t>(ch)].col(i) = X_[static_cast<size_t>(ch)].col(hit->second);
            continue;
          }
          interior_by_phase.emplace(phase, i);
        }
        Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        S.resize(std::max<Index>(last - first + 1, 0), nout_);
        z.setZero();
        Index k = first;
        for (int mu = mu0; mu <= mu1; ++mu) {
          const Index Ss = static_cast<Index>(mu - d_) * p_, Se = Ss + p_;
          Index pos = Ss;
          z.tail(d_ + 1) = basis.piece(i, mu).cwiseProduct(fact);  // w_j = r^(j) at the span start
          for (; k <= last && k * q_ <= Se; ++k) {
            z2.noalias() = E[static_cast<size_t>(k * q_ - pos)] * z;
            z.swap(z2);
            pos = k * q_;
            S.row(k - first).noalias() = (C_ * z.head(n_)).transpose();
          }
          z2.noalias() = E[static_cast<size_t>(Se - pos)] * z;
          z.swap(z2);
        }
        if (last + 1 < m_) {  // free response to the first sample past the support
          const Index delta = (last + 1) * q_ - T1;
          X_[static_cast<size_t>(ch)].col(i).noalias() = E[static_cast<size_t>(delta)].topLeftCorner(n_, n_) * z.head(n_);
        }
      }
      for (int i = 0; i < ell_; ++i)
        if (k0_[static_cast<size_t>(i)] >= m_) X_[static_cast<size_t>(ch)].col(i).setZero();
    }
    // tail events (shared): distinct k0 < m
    MatrixPowers<Scalar> P(phi_);
    Index maxgap = 0;
    for (int i = 0; i < ell_; ++i) {
      const Index k0 = k0_[static_cast<size_t>(i)];
      if (k0 >= m_) break;
      if (ev_.empty() || ev_.back() != k0) {
        ev_.push_back(k0);
        ev_first_.push_back(i);
      }
    }
    ev_first_.push_back(ell_);
    for (size_t e = 0; e < ev_.size(); ++e) {
      const Index gap = (e + 1 < ev_.size() ? ev_[e + 1] : m_) - ev_[e];
      maxgap = std::max(maxgap, gap);
      ev_step_.push_back(P(gap));
    }
    O_.assign(static_cast<size_t>(nout_), Matrix<Scalar>(maxgap, n_));
    for (int o = 0; o < nout_; ++o) {
      Eigen::Matrix<Scalar, 1, Eigen::Dynamic> c = C_.row(o);
      for (Index s = 0; s < maxgap; ++s) {
        O_[static_cast<size_t>(o)].row(s) = c;
        c = (c * phi_).eval();
      }
    }
  }

  /// Fine-grid factor: the knots lie on the grid t_s'/q.
  Index fine_factor() const { return q_; }
  /// Input channels q.
  int inputs() const { return nin_; }
  /// Output rows r.
  int outputs() const { return nout_; }
  /// Samples m.
  Index samples() const { return m_; }

  /// Y = R c (m × r): the sampled outputs for the stacked control points c (q ℓ).
  Matrix<Scalar> apply(const Vector<Scalar>& c) const {
    Matrix<Scalar> Y = Matrix<Scalar>::Zero(m_, nout_);
    for (int ch = 0; ch < nin_; ++ch)
      for (int i = 0; i < ell_; ++i) {
        const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        Y.middleRows(first_[static_cast<size_t>(i)], S.rows()) += c(ch * ell_ + i) * S;
      }
    Vector<Scalar> z = Vector<Scalar>::Zero(n_), z2(n_);
    for (size_t e = 0; e < ev_.size(); ++e) {
      for (int ch = 0; ch < nin_; ++ch)
        for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) z.noalias() += c(ch * ell_ + i) * X_[static_cast<size_t>(ch)].col(i);
      const Index K = ev_[e], gap = (e + 1 < ev_.size() ? ev_[e + 1] : m_) - K;
      for (int o = 0; o < nout_; ++o) Y.col(o).segment(K, gap).noalias() += O_[static_cast<size_t>(o)].topRows(gap) * z;
      z2.noalias() = ev_step_[e] * z;
      z.swap(z2);
    }
    return Y;
  }

  /// out(j ℓ + i) = Σ_o w_o Σ_k R_o(k, (j, i)) V(k, o) (adjoint recursion); V is m × r.
  Vector<Scalar> apply_transpose(const Matrix<Scalar>& V, const Vector<Scalar>& w) const {
    Vector<Scalar> out(nin_ * ell_);
    const Matrix<Scalar> Vw = V * w.asDiagonal();
    for (int ch = 0; ch < nin_; ++ch)
      for (int i = 0; i < ell_; ++i) {
        const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        out(ch * ell_ + i) = S.cwiseProduct(Vw.middleRows(first_[static_cast<size_t>(i)], S.rows())).sum();
      }
    Vector<Scalar> lam = Vector<Scalar>::Zero(n_), l2(n_);
    for (size_t e = ev_.size(); e-- > 0;) {
      const Index K = ev_[e], gap = (e + 1 < ev_.size() ? ev_[e + 1] : m_) - K;
      l2.noalias() = ev_step_[e].transpose() * lam;
      for (int o = 0; o < nout_; ++o)
        if (w(o) != 0) l2.noalias() += O_[static_cast<size_t>(o)].topRows(gap).transpose() * Vw.col(o).segment(K, gap);
      lam.swap(l2);
      for (int ch = 0; ch < nin_; ++ch)
        for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) out(ch * ell_ + i) += X_[static_cast<size_t>(ch)].col(i).dot(lam);
    }
    return out;
  }

  /// Σ_o w_o R_oᵀ R_o (q ℓ × q ℓ), by q² channel blocks from the structure.
  Matrix<Scalar> gram(const Vector<Scalar>& w) const {
    const Index L = static_cast<Index>(nin_) * ell_;
    Matrix<Scalar> G(L, L);
    const Matrix<Scalar> Q = C_.transpose() * w.asDiagonal() * C_;
    const Matrix<Scalar> Cw = w.asDiagonal() * C_;  // row o: w_o c_o
    MatrixPowers<Scalar> P(phi_);
    // R[ch][j] on [first_j, k0_j]: adjoint state of column (ch, j), started from W(k0_j) X_{ch,j}
    std::vector<std::vector<Matrix<Scalar>>> R(static_cast<size_t>(nin_), std::vector<Matrix<Scalar>>(static_cast<size_t>(ell_)));
    {
      Matrix<Scalar> W = Matrix<Scalar>::Zero(n_, n_);
      Index Kw = m_;
      std::vector<Matrix<Scalar>> Vc{Matrix<Scalar>::Zero(n_, n_)};
      for (int j = ell_ - 1; j >= 0; --j) {
        const Index K = k0_[static_cast<size_t>(j)], len = K - first_[static_cast<size_t>(j)];
        if (K < m_) {
          const Index delta = Kw - K;
          while (static_cast<Index>(Vc.size()) <= delta) {
            const Matrix<Scalar>& Ps = P(static_cast<Index>(Vc.size()) - 1);
            Vc.push_back(Vc.back() + Ps.transpose() * Q * Ps);
          }
          if (delta > 0) {
            const Matrix<Scalar>& Pd = P(delta);
            W = Vc[static_cast<size_t>(delta)] + Pd.transpose() * W * Pd;
            Kw = K;
          }
        }
        for (int ch = 0; ch < nin_; ++ch) {
          Matrix<Scalar>& Rj = R[static_cast<size_t>(ch)][static_cast<size_t>(j)];
          const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(j)];
          Rj.resize(n_, len + 1);
          if (K < m_) Rj.col(len).noalias() = W * X_[static_cast<size_t>(ch)].col(j);
          else Rj.col(len).setZero();
          for (Index c = len - 1; c >= 0; --c)
            Rj.col(c).noalias() = Cw.transpose() * S.row(c).transpose() + phi_.transpose() * Rj.col(c + 1);
        }
      }
    }
    // U_ab(i, j), i <= j: column (a, i) against column (b, j)
    Matrix<Scalar> U(ell_, ell_);
    std::vector<Matrix<Scalar>> Ups(static_cast<size_t>(nin_ * nin_));
    for (int a = 0; a < nin_; ++a)
      for (int b = 0; b < nin_; ++b) {
        U.setZero();
        for (int j = 0; j < ell_; ++j) {
          const Index fj = first_[static_cast<size_t>(j)];
          const Matrix<Scalar>& Sj = seg_[static_cast<size_t>(b)][static_cast<size_t>(j)];
          for (int i = j; i >= 0 && k0_[static_cast<size_t>(i)] > fj; --i) {
            const Index k0i = k0_[static_cast<size_t>(i)], fi = first_[static_cast<size_t>(i)];
            const Index len = k0i - fj;
            const Matrix<Scalar>& Si = seg_[static_cast<size_t>(a)][static_cast<size_t>(i)];
            Scalar v = (Si.middleRows(fj - fi, len) * w.asDiagonal()).cwiseProduct(Sj.topRows(len)).sum();
            if (k0i < m_) v += X_[static_cast<size_t>(a)].col(i).dot(R[static_cast<size_t>(b)][static_cast<size_t>(j)].col(len));
            U(i, j) = v;
          }
        }
        walk_tails(P, a, [&](int j) { return first_[static_cast<size_t>(j)]; },
                   [&](int j, const Eigen::Ref<const Matrix<Scalar>>& Z) {
                     const Index nn = std::min<Index>(Z.cols(), j + 1);
                     if (nn > 0)
                       U.col(j).head(nn).noalias() = Z.leftCols(nn).transpose() * R[static_cast<size_t>(b)][static_cast<size_t>(j)].col(0);
                   });
        Ups[static_cast<size_t>(a * nin_ + b)] = U.template triangularView<Eigen::Upper>();
      }
    for (int a = 0; a < nin_; ++a)
      for (int b = 0; b < nin_; ++b) {
        Matrix<Scalar> blk = Ups[static_cast<size_t>(a * nin_ + b)];
        blk.template triangularView<Eigen::StrictlyLower>() = Ups[static_cast<size_t>(b * nin_ + a)].transpose();
        G.block(a * ell_, b * ell_, ell_, ell_) = blk;
      }
    // exact symmetry (the two triangles of a diagonal block and the pairs of off-diagonal blocks are one set of figures)
    G.template triangularView<Eigen::StrictlyLower>() = G.transpose();
    return G;
  }

  /// R_oᵀ Bu for channel ch (ℓ × ℓ): output row o's responses against the sampled basis.
  Matrix<Scalar> cross(const SampledBasis<Scalar>& bu, int o, int ch) const {
    Matrix<Scalar> Cm = Matrix<Scalar>::Zero(ell_, ell_);
    MatrixPowers<Scalar> P(phi_);
    const Eigen::Matrix<Scalar, 1, Eigen::Dynamic> co = C_.row(o);
    std::vector<Matrix<Scalar>> nu(static_cast<size_t>(ell_));  // ν_j on [r0_j, r1_j + 1]
    for (int j = 0; j < ell_; ++j) {
      const Index r0 = bu.first_row(j), r1 = bu.last_row(j);
      if (r1 < r0) continue;
      Matrix<Scalar>& N = nu[static_cast<size_t>(j)];
      N.resize(n_, r1 - r0 + 2);
      N.col(r1 - r0 + 1).setZero();
      for (Index c = r1 - r0; c >= 0; --c)
        N.col(c).noalias() = bu.value(r0 + c, j) * co.transpose() + phi_.transpose() * N.col(c + 1);
    }
    const Matrix<Scalar>& Xc = X_[static_cast<size_t>(ch)];
    for (int j = 0; j < ell_; ++j) {
      const Index r0 = bu.first_row(j), r1 = bu.last_row(j);
      if (r1 < r0) continue;
      for (int i = 0; i < ell_; ++i) {
        const Index k0i = k0_[static_cast<size_t>(i)], fi = first_[static_cast<size_t>(i)];
        if (k0i <= r0 || fi > r1) continue;
        const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        Scalar v = 0;
        for (Index k = std::max(r0, fi); k <= std::min(k0i - 1, r1); ++k) v += S(k - fi, o) * bu.value(k, j);
        if (k0i <= r1) v += Xc.col(i).dot(nu[static_cast<size_t>(j)].col(k0i - r0));
        Cm(i, j) = v;
      }
    }
    walk_tails(P, ch, [&](int j) { return bu.last_row(j) < bu.first_row(j) ? Index(-1) : bu.first_row(j); },
               [&](int j, const Eigen::Ref<const Matrix<Scalar>>& Z) {
                 if (Z.cols() > 0) Cm.col(j).head(Z.cols()).noalias() = Z.transpose() * nu[static_cast<size_t>(j)].col(0);
               });
    return Cm;
  }

  /// Dense R_o (m × q ℓ) of output row o.
  Matrix<Scalar> dense(int o) const {
    Matrix<Scalar> Ob(m_, n_);  // row s: c_o Φ^s
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> c = C_.row(o);
    for (Index s = 0; s < m_; ++s) {
      Ob.row(s) = c;
      c = (c * phi_).eval();
    }
    Matrix<Scalar> R = Matrix<Scalar>::Zero(m_, static_cast<Index>(nin_) * ell_);
    for (int ch = 0; ch < nin_; ++ch)
      for (int i = 0; i < ell_; ++i) {
        const Index f = first_[static_cast<size_t>(i)], k0 = k0_[static_cast<size_t>(i)];
        const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        R.col(ch * ell_ + i).segment(f, S.rows()) = S.col(o);
        if (k0 < m_) R.col(ch * ell_ + i).segment(k0, m_ - k0).noalias() = Ob.topRows(m_ - k0) * X_[static_cast<size_t>(ch)].col(i);
      }
    return R;
  }

  /// Row k of R_o (q ℓ): every column's response at t_k, from the structure.
  Vector<Scalar> row(int o, Index k) const {
    Vector<Scalar> a = Vector<Scalar>::Zero(static_cast<Index>(nin_) * ell_);
    for (int ch = 0; ch < nin_; ++ch)
      for (int i = 0; i < ell_; ++i) {
        const Index f = first_[static_cast<size_t>(i)];
        const Matrix<Scalar>& S = seg_[static_cast<size_t>(ch)][static_cast<size_t>(i)];
        if (k >= f && k < f + S.rows()) a(ch * ell_ + i) = S(k - f, o);
      }
    size_t e = 0;
    while (e < ev_.size() && ev_[e] <= k) ++e;
    if (e == 0) return a;
    --e;
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> ob = O_[static_cast<size_t>(o)].row(k - ev_[e]);
    for (;;) {
      for (int ch = 0; ch < nin_; ++ch)
        for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) a(ch * ell_ + i) += ob.dot(X_[static_cast<size_t>(ch)].col(i));
      if (e == 0) break;
      --e;
      ob = (ob * ev_step_[e]).eval();
    }
    return a;
  }

  /// Free response Y(k, ·) = (C Φ^k x0)ᵀ, m × r.
  Matrix<Scalar> free_response(const Vector<Scalar>& x0) const {
    Matrix<Scalar> Y(m_, nout_);
    Vector<Scalar> z = x0, z2(n_);
    for (Index k = 0; k < m_; ++k) {
      Y.row(k).noalias() = (C_ * z).transpose();
      z2.noalias() = phi_ * z;
      z.swap(z2);
    }
    return Y;
  }

 private:
  /// As SplineResponses::walk_tails, on the tail states of channel ch.
  template <class Event, class Visit>
  void walk_tails(MatrixPowers<Scalar>& P, int ch, Event event, Visit visit) const {
    const Matrix<Scalar>& X = X_[static_cast<size_t>(ch)];
    Matrix<Scalar> Z(n_, ell_), T;
    Index pos = 0;
    int act = 0;
    auto advance = [&](Index to) {
      if (to > pos && act > 0) {
        T.noalias() = P(to - pos) * Z.leftCols(act);
        Z.leftCols(act) = T;
      }
      pos = std::max(pos, to);
    };
    for (int j = 0; j < ell_; ++j) {
      const Index K = event(j);
      if (K < 0) continue;
      while (act < ell_ && k0_[static_cast<size_t>(act)] <= K) {
        advance(k0_[static_cast<size_t>(act)]);
        Z.col(act) = X.col(act);
        ++act;
      }
      advance(K);
      visit(j, Eigen::Ref<const Matrix<Scalar>>(Z.leftCols(act)));
    }
  }

  Index n_ = 0, m_ = 0, p_ = 1, q_ = 1;
  int ell_ = 0, d_ = 0, nin_ = 0, nout_ = 0;
  Matrix<Scalar> C_;
  Matrix<Scalar> phi_;
  std::vector<Index> first_, k0_;                      ///< explicit rows [first, k0), tail from k0 (m: none)
  std::vector<std::vector<Matrix<Scalar>>> seg_;       ///< [channel][i]: explicit values on [first, k0) (rows) × outputs
  std::vector<Matrix<Scalar>> X_;                      ///< [channel]: tail states at sample k0 (columns)
  std::vector<Index> ev_;                              ///< distinct tail starts k0 < m, ascending
  std::vector<int> ev_first_;                          ///< columns ev_first_[e] .. ev_first_[e+1]-1 start at ev_[e]
  std::vector<Matrix<Scalar>> ev_step_;                ///< Φ^(gap to the next event, or to m)
  std::vector<Matrix<Scalar>> O_;                      ///< [o]: rows c_o Φ^s for s < the largest gap
};

}  // namespace flexinv::inversion::detail
