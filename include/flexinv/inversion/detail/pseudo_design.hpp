#pragma once
/// \file inversion/detail/pseudo_design.hpp
/// The structured design matrix of the B-spline pseudo-inversion (Jetto,
/// Orsini & Romagnoli, eqs. (31)–(34)), never formed densely on the hot path.
///
/// Column i of the response blocks is the sampled closed-loop response to the
/// basis function B_i: explicit values while B_i's support lasts, then a free
/// response C Φ^s X_i from the state X_i at the first sample past the support
/// (Φ = e^{A t_s'}). So
///   - D f and Dᵀ v are a forward / adjoint recursion of one tail state that
///     steps from one tail start to the next with C Φ^s tables: O(m n + ℓ n²)
///     plus the explicit parts, instead of O(m ℓ);
///   - the Gram blocks cost O(ℓ² n + ℓ² n²/32 + ℓ·support·n²): the part of a column pair
///     that lies in the later column's tail is X_iᵀ ρ_j(k0_i), with ρ_j the
///     adjoint state of column j, itself started from the finite-horizon
///     observability Gramian W(k0_j) X_j;
/// where m = t_t / t_s' + 1 samples, ℓ columns, n states.
///
/// Responses are exact: the polynomial pieces of B_i are an exosystem of the
/// augmented exponential, stepped to the samples through the knots with the
/// powers of e^{M t_s'/q} (the knots lie on the grid t_s'/q). Interior basis
/// functions are shifts of one shape, so their responses are computed once per
/// distinct sample phase.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/detail/pseudo_stages.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/traj/bspline.hpp"

#include <Eigen/Core>

#include <map>
#include <numeric>
#include <vector>

namespace flexinv::inversion::detail {

/// Powers Φ^k, computed on demand by repeated products and cached.
template <class Scalar>
class MatrixPowers {
 public:
  explicit MatrixPowers(const Matrix<Scalar>& phi) {
    p_.push_back(Matrix<Scalar>::Identity(phi.rows(), phi.rows()));
    p_.push_back(phi);
  }
  const Matrix<Scalar>& operator()(Eigen::Index k) {
    while (static_cast<Eigen::Index>(p_.size()) <= k) p_.push_back(p_.back() * p_[1]);
    return p_[static_cast<size_t>(k)];
  }

 private:
  std::vector<Matrix<Scalar>> p_;
};

/// The B-spline basis sampled at t_k = k t_s' (the û block of eq. (33)): each
/// sample row holds at most d+1 nonzero values, those of B_{first(k)..first(k)+d}.
template <class Scalar>
class SampledBasis {
 public:
  SampledBasis() = default;
  SampledBasis(const traj::BSplineBasis<Scalar>& basis, const Vector<Scalar>& times)
      : ell_(basis.size()), d_(basis.degree()) {
    const Eigen::Index m = times.size();
    first_.resize(static_cast<size_t>(m));
    vals_.resize(m, d_ + 1);
    r0_.assign(static_cast<size_t>(ell_), m);
    r1_.assign(static_cast<size_t>(ell_), -1);
    Matrix<Scalar> ders;
    for (Eigen::Index k = 0; k < m; ++k) {
      const int mu = basis.span(times(k));
      basis.derivatives_on_span(mu, times(k), 0, ders);
      first_[static_cast<size_t>(k)] = mu - d_;
      vals_.row(k) = ders.row(0);
      for (int a = 0; a <= d_; ++a) {
        if (ders(0, a) == 0) continue;
        const size_t i = static_cast<size_t>(mu - d_ + a);
        r0_[i] = std::min(r0_[i], k);
        r1_[i] = std::max(r1_[i], k);
      }
    }
  }
  Eigen::Index samples() const { return vals_.rows(); }
  /// First and last sample where B_j is nonzero (r0 > r1: none).
  Eigen::Index first_row(int j) const { return r0_[static_cast<size_t>(j)]; }
  Eigen::Index last_row(int j) const { return r1_[static_cast<size_t>(j)]; }
  /// B_j(t_k).
  Scalar value(Eigen::Index k, int j) const {
    const int a = j - first_[static_cast<size_t>(k)];
    return (a >= 0 && a <= d_) ? vals_(k, a) : Scalar(0);
  }
  /// y(k) = Σ_j B_j(t_k) c_j.
  Vector<Scalar> apply(const Vector<Scalar>& c) const {
    Vector<Scalar> y(samples());
    for (Eigen::Index k = 0; k < samples(); ++k)
      y(k) = vals_.row(k).dot(c.segment(first_[static_cast<size_t>(k)], d_ + 1));
    return y;
  }
  /// out(j) = Σ_k B_j(t_k) v(k).
  Vector<Scalar> apply_transpose(const Vector<Scalar>& v) const {
    Vector<Scalar> out = Vector<Scalar>::Zero(ell_);
    for (Eigen::Index k = 0; k < samples(); ++k)
      out.segment(first_[static_cast<size_t>(k)], d_ + 1) += v(k) * vals_.row(k).transpose();
    return out;
  }
  /// Appends the columns w [0; B] (output 0 zero, output 1 w B_j(t_k)) in
  /// structured form (detail/pseudo_stages.hpp): explicit only, no tail.
  void staged_columns(Scalar w, std::vector<StagedColumn<Scalar>>& out) const {
    for (int j = 0; j < ell_; ++j) {
      StagedColumn<Scalar> c;
      const Eigen::Index r0 = r0_[static_cast<size_t>(j)], r1 = r1_[static_cast<size_t>(j)];
      c.first = r1 < r0 ? 0 : r0;
      c.end = r1 < r0 ? 0 : r1 + 1;
      c.values = Matrix<Scalar>::Zero(2, c.end - c.first);
      for (Eigen::Index k = c.first; k < c.end; ++k) c.values(1, k - c.first) = w * value(k, j);
      out.push_back(std::move(c));
    }
  }
  /// Σ_k B_i(t_k) B_j(t_k) (banded).
  Matrix<Scalar> gram() const {
    Matrix<Scalar> G(ell_, ell_);
    gram_into(G);
    return G;
  }
  /// The same written into G (ℓ × ℓ, e.g. a block of a larger matrix).
  void gram_into(Eigen::Ref<Matrix<Scalar>> G) const {
    G.setZero();
    for (Eigen::Index k = 0; k < samples(); ++k)
      G.block(first_[static_cast<size_t>(k)], first_[static_cast<size_t>(k)], d_ + 1, d_ + 1).noalias() +=
          vals_.row(k).transpose() * vals_.row(k);
  }
  /// The dense m × ℓ matrix.
  Matrix<Scalar> dense() const {
    Matrix<Scalar> B = Matrix<Scalar>::Zero(samples(), ell_);
    for (Eigen::Index k = 0; k < samples(); ++k)
      B.row(k).segment(first_[static_cast<size_t>(k)], d_ + 1) = vals_.row(k);
    return B;
  }

 private:
  int ell_ = 0, d_ = 0;
  std::vector<int> first_;
  Matrix<Scalar> vals_;
  std::vector<Eigen::Index> r0_, r1_;
};

/// Sampled responses y = C_y x, u = C_u x of ẋ = A x + B r to each basis
/// function r = B_i, on t_k = k t_s', k = 0..N, stored as explicit segments
/// and tail states. A, B, C in the (balanced) coordinates the caller chose.
template <class Scalar>
class SplineResponses {
 public:
  using Index = Eigen::Index;

  SplineResponses() = default;

  /// A (n×n), B (n×1), C (2×n: rows y and u); basis clamped uniform on [0, N t_s'].
  SplineResponses(const Matrix<Scalar>& A, const Matrix<Scalar>& B, const Matrix<Scalar>& C,
                  const traj::BSplineBasis<Scalar>& basis, Index N, Scalar ts)
      : n_(A.rows()), m_(N + 1), ell_(basis.size()), d_(basis.degree()), cy_(C.row(0)), cu_(C.row(1)) {
    const long spans = ell_ - d_;
    const long gg = std::gcd(static_cast<long>(N), spans);
    p_ = N / gg;       // knot spacing in fine steps t_s'/q
    q_ = spans / gg;   // sample spacing in fine steps
    const Index na = n_ + d_ + 1;
    Matrix<Scalar> M = Matrix<Scalar>::Zero(na, na);
    M.topLeftCorner(n_, n_) = A;
    M.block(0, n_, n_, 1) = B;
    for (int j = 0; j < d_; ++j) M(n_ + j, n_ + j + 1) = 1;
    // powers e^{M j t_s'/q}, j = 0..q (the last one computed directly)
    std::vector<Matrix<Scalar>> E(static_cast<size_t>(q_ + 1));
    E[0] = Matrix<Scalar>::Identity(na, na);
    const Matrix<Scalar> E1 = lti::expm(Matrix<Scalar>(M * (ts / Scalar(q_))));
    for (Index j = 1; j < q_; ++j) E[static_cast<size_t>(j)] = E1 * E[static_cast<size_t>(j - 1)];
    E[static_cast<size_t>(q_)] = q_ == 1 ? E1 : lti::expm(Matrix<Scalar>(M * ts));
    phi_ = E[static_cast<size_t>(q_)].topLeftCorner(n_, n_);

    Vector<Scalar> fact(d_ + 1);
    fact(0) = 1;
    for (int j = 1; j <= d_; ++j) fact(j) = fact(j - 1) * Scalar(j);
    first_.resize(static_cast<size_t>(ell_));
    k0_.resize(static_cast<size_t>(ell_));
    segy_.resize(static_cast<size_t>(ell_));
    segu_.resize(static_cast<size_t>(ell_));
    X_ = Matrix<Scalar>::Zero(n_, ell_);
    std::map<Index, int> interior_by_phase;
    Vector<Scalar> z(na), z2(na);
    for (int i = 0; i < ell_; ++i) {
      const int mu0 = std::max(i, d_), mu1 = std::min(i + d_, ell_ - 1);
      const Index S0 = static_cast<Index>(mu0 - d_) * p_, T1 = static_cast<Index>(mu1 - d_ + 1) * p_;
      const Index first = (S0 + q_ - 1) / q_, last = T1 / q_;  // samples with S0 <= k q <= T1
      first_[static_cast<size_t>(i)] = first;
      k0_[static_cast<size_t>(i)] = last + 1;
      const bool interior = i >= d_ && i <= ell_ - d_ - 1;
      const Index phase = first * q_ - S0;
      if (interior) {
        const auto hit = interior_by_phase.find(phase);
        if (hit != interior_by_phase.end()) {  // a shift of a column already computed
          const size_t src = static_cast<size_t>(hit->second);
          segy_[static_cast<size_t>(i)] = segy_[src];
          segu_[static_cast<size_t>(i)] = segu_[src];
          if (last + 1 < m_) X_.col(i) = X_.col(hit->second);
          continue;
        }
        interior_by_phase.emplace(phase, i);
      }
      const Index len = last - first + 1;
      Vector<Scalar>& sy = segy_[static_cast<size_t>(i)];
      Vector<Scalar>& su = segu_[static_cast<size_t>(i)];
      sy.resize(std::max<Index>(len, 0));
      su.resize(std::max<Index>(len, 0));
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
          sy(k - first) = cy_.dot(z.head(n_));
          su(k - first) = cu_.dot(z.head(n_));
        }
        z2.noalias() = E[static_cast<size_t>(Se - pos)] * z;
        z.swap(z2);
      }
      if (last + 1 < m_) {  // free response to the first sample past the support
        const Index delta = (last + 1) * q_ - T1;
        X_.col(i).noalias() = E[static_cast<size_t>(delta)].topLeftCorner(n_, n_) * z.head(n_);
      }
    }
    for (int i = 0; i < ell_; ++i)
      if (k0_[static_cast<size_t>(i)] >= m_) X_.col(i).setZero();
    // Tail events: distinct k0 < m; between two of them the tail state evolves
    // freely, so the recursions step event to event with C Φ^s tables.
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
    oy_.resize(maxgap, n_);
    ou_.resize(maxgap, n_);
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> oy = cy_, ou = cu_;
    for (Index s = 0; s < maxgap; ++s) {
      oy_.row(s) = oy;
      ou_.row(s) = ou;
      oy = (oy * phi_).eval();
      ou = (ou * phi_).eval();
    }
  }

  /// Fine-grid factor q: the knots lie on the grid t_s'/q.
  Index fine_factor() const { return q_; }

  /// Φ = e^{A t_s'}.
  const Matrix<Scalar>& phi() const { return phi_; }
  /// The two output rows of D for a tail state, [wy C_y; wu C_u] (2 × n).
  Matrix<Scalar> output_map(Scalar wy, Scalar wu) const {
    Matrix<Scalar> Ct(2, n_);
    Ct.row(0) = wy * cy_;
    Ct.row(1) = wu * cu_;
    return Ct;
  }
  /// Appends the columns [wy R_y; wu R_u] in structured form (detail/pseudo_stages.hpp).
  void staged_columns(Scalar wy, Scalar wu, std::vector<StagedColumn<Scalar>>& out) const {
    for (int i = 0; i < ell_; ++i) {
      StagedColumn<Scalar> c;
      c.first = first_[static_cast<size_t>(i)];
      const Index len = segy_[static_cast<size_t>(i)].size();
      c.end = c.first + len;
      c.values.resize(2, len);
      c.values.row(0) = wy * segy_[static_cast<size_t>(i)].transpose();
      c.values.row(1) = wu * segu_[static_cast<size_t>(i)].transpose();
      c.tail = k0_[static_cast<size_t>(i)] < m_;
      if (c.tail) c.X = X_.col(i);
      out.push_back(std::move(c));
    }
  }

  /// y = R_y c and u = R_u c (forward recursion through the tails).
  void apply(const Vector<Scalar>& c, Vector<Scalar>& y, Vector<Scalar>& u) const {
    y.setZero(m_);
    u.setZero(m_);
    for (int i = 0; i < ell_; ++i) {
      const Index f = first_[static_cast<size_t>(i)], len = segy_[static_cast<size_t>(i)].size();
      y.segment(f, len) += c(i) * segy_[static_cast<size_t>(i)];
      u.segment(f, len) += c(i) * segu_[static_cast<size_t>(i)];
    }
    Vector<Scalar> z = Vector<Scalar>::Zero(n_), z2(n_);
    for (size_t e = 0; e < ev_.size(); ++e) {
      for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) z.noalias() += c(i) * X_.col(i);
      const Index K = ev_[e], gap = (e + 1 < ev_.size() ? ev_[e + 1] : m_) - K;
      y.segment(K, gap).noalias() += oy_.topRows(gap) * z;
      u.segment(K, gap).noalias() += ou_.topRows(gap) * z;
      z2.noalias() = ev_step_[e] * z;
      z.swap(z2);
    }
  }

  /// out(i) = Σ_k wy R_y(k,i) vy(k) + wu R_u(k,i) vu(k) (adjoint recursion).
  Vector<Scalar> apply_transpose(const Vector<Scalar>& vy, const Vector<Scalar>& vu, Scalar wy, Scalar wu) const {
    Vector<Scalar> out(ell_);
    for (int i = 0; i < ell_; ++i) {
      const Index f = first_[static_cast<size_t>(i)], len = segy_[static_cast<size_t>(i)].size();
      out(i) = wy * segy_[static_cast<size_t>(i)].dot(vy.segment(f, len)) +
               wu * segu_[static_cast<size_t>(i)].dot(vu.segment(f, len));
    }
    Vector<Scalar> lam = Vector<Scalar>::Zero(n_), l2(n_);
    for (size_t e = ev_.size(); e-- > 0;) {
      const Index K = ev_[e], gap = (e + 1 < ev_.size() ? ev_[e + 1] : m_) - K;
      l2.noalias() = ev_step_[e].transpose() * lam;
      l2.noalias() += wy * (oy_.topRows(gap).transpose() * vy.segment(K, gap));
      if (wu != 0) l2.noalias() += wu * (ou_.topRows(gap).transpose() * vu.segment(K, gap));
      lam.swap(l2);
      for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) out(i) += X_.col(i).dot(lam);
    }
    return out;
  }

  /// Σ_k wy R_y(k,i) R_y(k,j) + wu R_u(k,i) R_u(k,j), ℓ × ℓ.
  Matrix<Scalar> gram(Scalar wy, Scalar wu) const {
    Matrix<Scalar> G(ell_, ell_);
    gram_into(wy, wu, G);
    return G;
  }

  /// The same written into G (ℓ × ℓ, e.g. a block of a larger matrix).
  void gram_into(Scalar wy, Scalar wu, Eigen::Ref<Matrix<Scalar>> G) const {
    G.setZero();
    const Matrix<Scalar> Q = wy * cy_.transpose() * cy_ + wu * cu_.transpose() * cu_;
    MatrixPowers<Scalar> P(phi_);
    // ρ_j on [first_j, k0_j]: adjoint state of column j (started from W(k0_j) X_j).
    std::vector<Matrix<Scalar>> R(static_cast<size_t>(ell_));
    {
      Matrix<Scalar> W = Matrix<Scalar>::Zero(n_, n_);
      Index Kw = m_;                 // W = W(Kw) = Σ_{s=0}^{m-1-Kw} Φ^{sT} Q Φ^s
      std::vector<Matrix<Scalar>> Vc{Matrix<Scalar>::Zero(n_, n_)};  // Vc[Δ] = Σ_{s<Δ} Φ^{sT} Q Φ^s
      for (int j = ell_ - 1; j >= 0; --j) {
        const Index K = k0_[static_cast<size_t>(j)], len = segy_[static_cast<size_t>(j)].size();
        Matrix<Scalar>& Rj = R[static_cast<size_t>(j)];
        Rj.resize(n_, len + 1);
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
          Rj.col(len).noalias() = W * X_.col(j);
        } else {
          Rj.col(len).setZero();
        }
        for (Index c = len - 1; c >= 0; --c)
          Rj.col(c).noalias() = wy * segy_[static_cast<size_t>(j)](c) * cy_.transpose() +
                                wu * segu_[static_cast<size_t>(j)](c) * cu_.transpose() +
                                phi_.transpose() * Rj.col(c + 1);
      }
    }
    // near pairs (i <= j, k0_i > first_j): explicit overlap + X_iᵀ ρ_j(k0_i)
    for (int j = 0; j < ell_; ++j) {
      const Index fj = first_[static_cast<size_t>(j)];
      for (int i = j; i >= 0 && k0_[static_cast<size_t>(i)] > fj; --i) {
        const Index k0i = k0_[static_cast<size_t>(i)], fi = first_[static_cast<size_t>(i)];
        const Index len = k0i - fj;  // overlap [fj, k0i)
        Scalar v = wy * segy_[static_cast<size_t>(i)].segment(fj - fi, len).dot(segy_[static_cast<size_t>(j)].head(len)) +
                   wu * segu_[static_cast<size_t>(i)].segment(fj - fi, len).dot(segu_[static_cast<size_t>(j)].head(len));
        if (k0i < m_) v += X_.col(i).dot(R[static_cast<size_t>(j)].col(len));
        G(i, j) = v;
      }
    }
    // far pairs (k0_i <= first_j, i <= j): Z_i(first_j)ᵀ ρ_j(first_j), Z_i(K) = Φ^{K-k0_i} X_i
    far_pairs(
        P, [&](int j) { return first_[static_cast<size_t>(j)]; }, [](int j) { return Index(j) + 1; },
        [&](int j) -> const auto& { return R[static_cast<size_t>(j)]; }, G);
    G.template triangularView<Eigen::StrictlyLower>() = G.transpose();
  }

  /// R_uᵀ Bu (ℓ × ℓ): responses' u rows against the sampled basis.
  Matrix<Scalar> cross_u(const SampledBasis<Scalar>& bu) const {
    Matrix<Scalar> Cm(ell_, ell_);
    cross_u_into(bu, Cm);
    return Cm;
  }

  /// The same written into Cm (ℓ × ℓ, e.g. a block of a larger matrix).
  void cross_u_into(const SampledBasis<Scalar>& bu, Eigen::Ref<Matrix<Scalar>> Cm) const {
    Cm.setZero();
    MatrixPowers<Scalar> P(phi_);
    std::vector<Matrix<Scalar>> nu(static_cast<size_t>(ell_));  // ν_j on [r0_j, r1_j + 1]
    for (int j = 0; j < ell_; ++j) {
      const Index r0 = bu.first_row(j), r1 = bu.last_row(j);
      if (r1 < r0) continue;
      Matrix<Scalar>& N = nu[static_cast<size_t>(j)];
      N.resize(n_, r1 - r0 + 2);
      N.col(r1 - r0 + 1).setZero();
      for (Index c = r1 - r0; c >= 0; --c)
        N.col(c).noalias() = bu.value(r0 + c, j) * cu_.transpose() + phi_.transpose() * N.col(c + 1);
    }
    // near: k0_i > r0_j and first_i <= r1_j
    for (int j = 0; j < ell_; ++j) {
      const Index r0 = bu.first_row(j), r1 = bu.last_row(j);
      if (r1 < r0) continue;
      for (int i = 0; i < ell_; ++i) {
        const Index k0i = k0_[static_cast<size_t>(i)], fi = first_[static_cast<size_t>(i)];
        if (k0i <= r0 || fi > r1) continue;
        Scalar v = 0;
        for (Index k = std::max(r0, fi); k <= std::min(k0i - 1, r1); ++k)
          v += segu_[static_cast<size_t>(i)](k - fi) * bu.value(k, j);
        if (k0i <= r1) v += X_.col(i).dot(nu[static_cast<size_t>(j)].col(k0i - r0));
        Cm(i, j) = v;
      }
    }
    // far: k0_i <= r0_j
    far_pairs(
        P, [&](int j) { return bu.last_row(j) < bu.first_row(j) ? Index(-1) : bu.first_row(j); },
        [&](int) { return Index(ell_); }, [&](int j) -> const auto& { return nu[static_cast<size_t>(j)]; }, Cm);
  }

  /// Dense R_y (output 0) or R_u (output 1), m × ℓ.
  Matrix<Scalar> dense(int output) const {
    const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>& c = output == 0 ? cy_ : cu_;
    const std::vector<Vector<Scalar>>& seg = output == 0 ? segy_ : segu_;
    Matrix<Scalar> O(m_, n_);  // row s: c Φ^s
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> o = c;
    for (Index s = 0; s < m_; ++s) {
      O.row(s) = o;
      o = (o * phi_).eval();
    }
    Matrix<Scalar> R = Matrix<Scalar>::Zero(m_, ell_);
    for (int i = 0; i < ell_; ++i) {
      const Index f = first_[static_cast<size_t>(i)], k0 = k0_[static_cast<size_t>(i)];
      R.col(i).segment(f, seg[static_cast<size_t>(i)].size()) = seg[static_cast<size_t>(i)];
      if (k0 < m_) R.col(i).segment(k0, m_ - k0).noalias() = O.topRows(m_ - k0) * X_.col(i);
    }
    return R;
  }

  /// Row k of R_y (output 0) or R_u (output 1): every column's response at t_k,
  /// from the structure (explicit values, then C Φ^(k−k0) X_i stepped back
  /// event to event): O(ℓ n + (events) n²).
  Vector<Scalar> row(int output, Index k) const {
    const std::vector<Vector<Scalar>>& seg = output == 0 ? segy_ : segu_;
    const Matrix<Scalar>& O = output == 0 ? oy_ : ou_;
    Vector<Scalar> a = Vector<Scalar>::Zero(ell_);
    for (int i = 0; i < ell_; ++i) {
      const Index f = first_[static_cast<size_t>(i)], len = seg[static_cast<size_t>(i)].size();
      if (k >= f && k < f + len) a(i) = seg[static_cast<size_t>(i)](k - f);
    }
    size_t e = 0;
    while (e < ev_.size() && ev_[e] <= k) ++e;
    if (e == 0) return a;
    --e;  // the last tail start <= k
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> o = O.row(k - ev_[e]);
    for (;;) {
      for (int i = ev_first_[e]; i < ev_first_[e + 1]; ++i) a(i) += o.dot(X_.col(i));
      if (e == 0) break;
      --e;
      o = (o * ev_step_[e]).eval();
    }
    return a;
  }

  /// Free response y(k) = C_y Φ^k x0, u(k) = C_u Φ^k x0.
  void free_response(const Vector<Scalar>& x0, Vector<Scalar>& y, Vector<Scalar>& u) const {
    y.resize(m_);
    u.resize(m_);
    Vector<Scalar> z = x0, z2(n_);
    for (Index k = 0; k < m_; ++k) {
      y(k) = cy_.dot(z);
      u(k) = cu_.dot(z);
      z2.noalias() = phi_ * z;
      z.swap(z2);
    }
  }

 private:
  /// Far pairs by panels of columns: for every visited column j (event(j) ≥ 0,
  /// non-decreasing in j) and every column i < limit(j) whose tail has started by
  /// K = event(j) (k0_i ≤ K), sets M(i, j) = (Φ^{K−k0_i} X_i)ᵀ v_j with v_j the
  /// first column of adjoint(j). Per panel of kFarPanel columns the started tails
  /// are advanced once to the panel's first event K_p (Z_i = Φ^{K_p−k0_i} X_i) and the panel's
  /// adjoints are stepped back to it (λ_j = Φ^{(K−K_p)ᵀ} v_j), so the bulk is one
  /// product Zᵀ Λ; tails that start inside the panel are taken one by one.
  /// O(ℓ² n + ℓ² n² / kFarPanel) instead of O(ℓ² n²) for one advance per column.
  template <class Event, class Limit, class Adjoint>
  void far_pairs(MatrixPowers<Scalar>& P, Event event, Limit limit, Adjoint adjoint, Eigen::Ref<Matrix<Scalar>> M) const {
    constexpr int kFarPanel = 32;
    Matrix<Scalar> Z(n_, ell_), T, Lam(n_, kFarPanel);
    Index pos = 0;
    int act = 0;
    std::vector<int> cols;
    cols.reserve(kFarPanel);
    int j = 0;
    while (j < ell_) {
      cols.clear();
      for (; j < ell_ && static_cast<int>(cols.size()) < kFarPanel; ++j)
        if (event(j) >= 0) cols.push_back(j);
      if (cols.empty()) break;
      const Index Kp = event(cols.front());
      if (act > 0 && Kp > pos) {  // the started tails, advanced once
        T.noalias() = P(Kp - pos) * Z.leftCols(act);
        Z.leftCols(act) = T;
      }
      pos = std::max(pos, Kp);
      for (; act < ell_ && k0_[static_cast<size_t>(act)] <= Kp; ++act)  // tails started since, each from X_i
        Z.col(act).noalias() = P(pos - k0_[static_cast<size_t>(act)]) * X_.col(act);
      const Index w = static_cast<Index>(cols.size());
      for (Index c = 0; c < w; ++c) {  // the panel's adjoints, stepped back to K_p
        const int jc = cols[static_cast<size_t>(c)];
        Lam.col(c).noalias() = P(event(jc) - pos).transpose() * adjoint(jc).col(0);
      }
      if (act > 0) T.noalias() = Z.leftCols(act).transpose() * Lam.leftCols(w);
      for (Index c = 0; c < w; ++c) {
        const int jc = cols[static_cast<size_t>(c)];
        const Index K = event(jc), lim = std::min<Index>(limit(jc), ell_);
        const Index na = std::min<Index>(act, lim);
        if (na > 0) M.col(jc).head(na) = T.col(c).head(na);
        for (Index i = act; i < lim && k0_[static_cast<size_t>(i)] <= K; ++i)  // tails started inside the panel
          M(i, jc) = (P(K - k0_[static_cast<size_t>(i)]) * X_.col(i)).dot(adjoint(jc).col(0));
      }
    }
  }

  Index n_ = 0, m_ = 0, p_ = 1, q_ = 1;
  int ell_ = 0, d_ = 0;
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> cy_, cu_;
  Matrix<Scalar> phi_;
  std::vector<Index> first_, k0_;            ///< explicit rows [first, k0), tail from k0 (m: none)
  std::vector<Vector<Scalar>> segy_, segu_;  ///< explicit values on [first, k0)
  Matrix<Scalar> X_;                          ///< tail states at sample k0 (columns)
  std::vector<Index> ev_;                     ///< distinct tail starts k0 < m, ascending
  std::vector<int> ev_first_;                 ///< columns ev_first_[e] .. ev_first_[e+1]-1 start at ev_[e]
  std::vector<Matrix<Scalar>> ev_step_;       ///< Φ^(gap to the next event, or to m)
  Matrix<Scalar> oy_, ou_;                    ///< rows C_y Φ^s, C_u Φ^s for s < the largest gap
};

}  // namespace flexinv::inversion::detail
