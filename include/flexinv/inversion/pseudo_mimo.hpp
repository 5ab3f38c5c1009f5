#pragma once
/// \file inversion/pseudo_mimo.hpp
/// Multi-input multi-output B-spline pseudo-inversion (Jetto, Orsini &
/// Romagnoli, sections III–IV as formulated there): q reference channels r_t
/// (eq. (29)), q controlled outputs y, p effort channels u and their B-spline
/// images û_t (eq. (30)), each channel with its own ℓ control points on one
/// shared basis (the block-diagonal B̄_rd, B̄_ud of eq. (28)); f = [c_r; c_u]
/// (eq. (32)) minimizes the sampled cost (23) with residual e = b − D f of
/// eqs. (31)–(34). The constrained approach (CA) keeps each channel's control
/// points of û inside its own box u_min,i ≤ c_u^{i,j} ≤ u_max,i (eq. (35));
/// with EffortBound::samples the actual inputs u_i(t_k) too, at every sample.
/// The single-input single-output class stays PseudoInverter (pseudo.hpp).
///
/// Structure (detail/pseudo_mimo_design.hpp): D's blocks G_a, G_b (eq. (33))
/// are q block columns of ℓ columns, one per reference channel; each column is
/// explicit values over its support then a free response from one state, and
/// all channels share the basis and so the tail events. D f and Dᵀ v cost
/// O(m (q + p) n + q ℓ n + ℓ n²) plus the explicit parts; the Gram matrix DᵀD
/// is q² blocks each built like the SISO one, O(q² ℓ² n) plus the near pairs,
/// and the −B̄_ud block is banded (p diagonal blocks of bandwidth d). No dense
/// D on the CA path; UA, as in the SISO code, factors the formed D by pivoted
/// QR (cond(D) forbids the normal equations), O(q m (q ℓ)²).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/detail/pseudo_mimo_design.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/opt/box_lsq.hpp"
#include "flexinv/opt/lsq_linear_ineq.hpp"
#include "flexinv/traj/bspline.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// Settings of the MIMO pseudo-inversion. As PseudoSettings, the problem-dependent
/// numbers (ℓ, t_t, t_s') are required (0 = unset); the effort bounds are per
/// effort channel.
template <class Scalar = double>
struct MimoPseudoSettings {
  int control_points = 0;         ///< ℓ, control points of each channel of r_t and of û_t (required)
  int degree = 3;                 ///< d, shared by every channel (cubic: C² references and efforts)
  Scalar transient_time = 0;      ///< t_t of eq. (18) (required)
  Scalar sample_step = 0;         ///< t_s' of eqs. (8)–(13); t_t / t_s' an integer (required)
  Scalar q1 = 1;                  ///< weight Q1 = q1 I of the tracking errors e1 (eq. (23))
  Scalar q2 = 1;                  ///< weight Q2 = q2 I of the effort errors e2 = û − u (eq. (23))
  /// Lower bounds u_min,i of (16)/(35), one per effort channel (p entries; empty: none; −inf entries allowed). CA only.
  Vector<Scalar> u_min;
  /// Upper bounds u_max,i, one per effort channel (p entries; empty: none; +inf entries allowed). CA only.
  Vector<Scalar> u_max;
  /// Which effort constraint CA enforces (default: the paper's eq. (35) on each channel's control points).
  EffortBound effort_bound = EffortBound::control_points;
  /// Fix each channel's last control points to r̃_i and ũ_i of eq. (21).
  bool pin_final = true;
  /// σ_min(W_ry(0)) below this times ‖C_y‖‖A⁻¹B‖ counts as a zero at s = 0 (A2).
  Scalar dc_gain_tolerance = Scalar(1e-10);
  opt::BoxLsqSettings<Scalar> box;         ///< settings of the box-constrained solver (EffortBound::control_points)
  opt::LinearIneqSettings<Scalar> ineq;    ///< settings of the inequality-constrained solver (EffortBound::samples)
};

/// One solved MIMO transition. Channel i of a matrix of control points is its column i.
template <class Scalar = double>
struct MimoPseudoSolution {
  using Status = PseudoStatus;
  Status status = Status::solved;  ///< how the solve ended
  std::string message;             ///< empty when solved; otherwise what limited it and what to do
  /// True when status is solved.
  bool ok() const { return status == Status::solved; }
  Approach approach = Approach::constrained;
  Matrix<Scalar> c_r;              ///< control points of r_t, ℓ × q (column i: reference channel i)
  Matrix<Scalar> c_u;              ///< control points of û_t, ℓ × p (empty for UA)
  traj::BSpline<Scalar> r_t;       ///< the q-channel reference on [0, t_t] (eq. (29))
  traj::BSpline<Scalar> u_hat;     ///< the p-channel û_t on [0, t_t] (eq. (30)); default-constructed for UA
  Vector<Scalar> r_ss;             ///< r̃ = W_ry(0)⁻¹ ỹ_d (q), applied after t_t
  Vector<Scalar> u_ss;             ///< ũ = W_ru(0) r̃ (p, eq. (21))
  Scalar cost = 0;                 ///< sampled cost ‖Q^{1/2} e‖² t_s' of the approach (≈ (23))
  Scalar tracking_cost = 0;        ///< its Q1 part, Σ_i Σ_k Q1 e1,i(t_k)² t_s'
  EffortBound effort_bound = EffortBound::control_points;  ///< the CA constraint that was enforced
  opt::BoxLsqResult<Scalar> box;   ///< status, iterations, KKT residual (UA, CA with control_points); x = f of eq. (32)
  opt::LinearIneqResult<Scalar> ineq;  ///< status, iterations, KKT figures (CA with EffortBound::samples)
  Vector<Scalar> max_abs_u;        ///< per effort channel, max_k |u_i(t_k)| of the actual input at the samples
  Vector<Scalar> u_violation;      ///< per effort channel, max_k of the amount u_i(t_k) leaves [u_min,i, u_max,i]
  Vector<Scalar> max_abs_uhat;     ///< per effort channel, max |û_i(t)| = max_j |c_u^{i,j}| (zeros for UA)
  Vector<Scalar> uhat_violation;   ///< per effort channel, the amount the control points of û_i leave the box (zeros for UA)
  double rhs_wall_time_s = 0;      ///< time to build b and Dᵀb
  double solve_wall_time_s = 0;    ///< time of the least-squares solve
  int iterations = 0;              ///< active-set changes of the least-squares solve (box or ineq)
  double wall_time_s = 0;          ///< wall time of solve()

  /// r(t) for t ≥ 0 (q channels) as a piecewise polynomial: the spline on [0, t_t], r̃ after.
  lti::PiecewisePolynomial<Scalar> reference() const {
    const auto& basis = r_t.basis();
    const int d = basis.degree(), ell = basis.size();
    const Eigen::Index q = c_r.cols();
    std::vector<Scalar> br;
    std::vector<Matrix<Scalar>> co;
    for (int mu = d; mu < ell; ++mu) {
      if (!(basis.knots()(mu + 1) > basis.knots()(mu))) continue;
      Matrix<Scalar> c = Matrix<Scalar>::Zero(d + 1, q);
      for (int i = mu - d; i <= mu; ++i) c += basis.piece(i, mu) * c_r.row(i);
      br.push_back(basis.knots()(mu));
      co.push_back(std::move(c));
    }
    br.push_back(basis.t_end());
    co.emplace_back(Matrix<Scalar>(r_ss.transpose()));
    return lti::PiecewisePolynomial<Scalar>(std::move(br), std::move(co));
  }
};

/// The MIMO pseudo-inversion of one closed loop Σ_fc with its effort maps:
/// builds the structured design matrices once, then solves transitions.
/// Invariant: the closed loop is asymptotically stable (A1) and W_ry(0) is
/// invertible (A2).
template <class Scalar = double>
class MimoPseudoInverter {
 public:
  /// closed_loop: ẋ = A x + B r with q = inputs ≥ 1 reference channels and
  /// q + p outputs: rows 0..q−1 the controlled outputs y = C x (eq. (15)),
  /// rows q..q+p−1 the efforts u = F x (p ≥ 1); no feedthrough. (W_ry(0) is
  /// q × q: r̃ = W_ry(0)⁻¹ ỹ_d as in the paper.) Throws DimensionError (shapes,
  /// bound sizes), NotApplicable (A1, A2, feedthrough), InvalidArgument (settings).
  MimoPseudoInverter(lti::StateSpace<Scalar> closed_loop, MimoPseudoSettings<Scalar> settings);

  /// The settings in use.
  const MimoPseudoSettings<Scalar>& settings() const { return s_; }
  /// The closed loop.
  const lti::StateSpace<Scalar>& closed_loop() const { return sys_; }
  /// Reference channels q (= controlled outputs).
  int references() const { return nq_; }
  /// Effort channels p.
  int efforts() const { return np_; }
  /// The B-spline basis shared by every channel.
  const traj::BSplineBasis<Scalar>& basis() const { return basis_; }
  /// Sample times t_k = k t_s', k = 0..N.
  const Vector<Scalar>& sample_times() const { return times_; }
  /// W_ry(0) (q × q).
  const Matrix<Scalar>& dc_gain_y() const { return wry0_; }
  /// W_ru(0) (p × q).
  const Matrix<Scalar>& dc_gain_u() const { return wru0_; }
  /// Wall time of building D's structure and its Gram matrix (the constructor).
  double design_wall_time_s() const { return design_wall_time_s_; }
  /// Unknowns of approach a: q ℓ (UA) or (q + p) ℓ (CA), ordered as f of eq. (32), channel by channel.
  Eigen::Index unknowns(Approach a) const;

  /// The weighted design matrix D of eq. (33), formed densely on request. Rows:
  /// e1 channel by channel (m each), then for CA e2 channel by channel; columns
  /// as f. CA: (q + p) m × (q + p) ℓ; UA: q m × q ℓ.
  Matrix<Scalar> design_matrix(Approach a) const;
  /// D f through the structure.
  Vector<Scalar> design_apply(Approach a, const Vector<Scalar>& f) const;
  /// Dᵀ v through the structure (adjoint recursion).
  Vector<Scalar> design_apply_transpose(Approach a, const Vector<Scalar>& v) const;
  /// DᵀD of design_matrix(a) from the structure.
  Matrix<Scalar> gram(Approach a) const;
  /// The weighted observation vector b of eq. (34) for y_d (q entries at each t) and x(0) = x0 (empty: 0).
  Vector<Scalar> rhs(Approach a, const std::function<Vector<Scalar>(Scalar)>& y_d, const Vector<Scalar>& x0 = {}) const;

  /// Solves one transition: y_d (q channels) on [0, transition_time] reaching
  /// y_d_final (q), then constant; x(0) = x0 (empty: 0). Errors and statuses as
  /// PseudoInverter::solve (infeasible when some ũ_i violates its bounds).
  MimoPseudoSolution<Scalar> solve(Approach a, const std::function<Vector<Scalar>(Scalar)>& y_d,
                                   const Vector<Scalar>& y_d_final, Scalar transition_time,
                                   const Vector<Scalar>& x0 = {}, const opt::BoxLsqWarmStart<Scalar>& warm = {}) const;

 private:
  using Index = Eigen::Index;

  opt::LinearIneqResult<Scalar> solve_samples(const Vector<Scalar>& g, const Vector<Scalar>& lo,
                                              const Vector<Scalar>& hi, const Matrix<Scalar>& fu) const;
  void validate();
  void build();
  /// The row weights (q entries w1, then p entries w2 or 0).
  Vector<Scalar> weights(Scalar w2) const;

  lti::StateSpace<Scalar> sys_;
  MimoPseudoSettings<Scalar> s_;
  int nq_ = 0, np_ = 0;
  Vector<Scalar> umin_, umax_;  ///< bounds with the empty ones expanded to ∓inf
  traj::BSplineBasis<Scalar> basis_;
  Vector<Scalar> times_;
  Index N_ = 0;
  Matrix<Scalar> wry0_, wru0_;
  Scalar w1_ = 1, w2_ = 1;
  Vector<Scalar> sc_;
  detail::MultiSplineResponses<Scalar> resp_;
  detail::SampledBasis<Scalar> bu_;
  std::optional<opt::BoxLsqSchur<Scalar>> schur_;
  double design_wall_time_s_ = 0;
};

template <class Scalar>
MimoPseudoInverter<Scalar>::MimoPseudoInverter(lti::StateSpace<Scalar> closed_loop, MimoPseudoSettings<Scalar> settings)
    : sys_(std::move(closed_loop)), s_(std::move(settings)) {
  const auto t0 = std::chrono::steady_clock::now();
  validate();
  build();
  design_wall_time_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class Scalar>
Eigen::Index MimoPseudoInverter<Scalar>::unknowns(Approach a) const {
  return static_cast<Index>(a == Approach::constrained ? nq_ + np_ : nq_) * s_.control_points;
}

template <class Scalar>
Vector<Scalar> MimoPseudoInverter<Scalar>::weights(Scalar w2) const {
  Vector<Scalar> w(nq_ + np_);
  w.head(nq_).setConstant(w1_);
  w.tail(np_).setConstant(w2);
  return w;
}

template <class Scalar>
Matrix<Scalar> MimoPseudoInverter<Scalar>::design_matrix(Approach a) const {
  const Index m = times_.size(), ell = s_.control_points, Lq = nq_ * ell;
  const bool ca = a == Approach::constrained;
  Matrix<Scalar> D = Matrix<Scalar>::Zero((ca ? nq_ + np_ : nq_) * m, unknowns(a));
  for (int o = 0; o < nq_; ++o) D.block(o * m, 0, m, Lq) = w1_ * resp_.dense(o);
  if (ca) {
    const Matrix<Scalar> Bu = bu_.dense();
    for (int c = 0; c < np_; ++c) {
      D.block((nq_ + c) * m, 0, m, Lq) = w2_ * resp_.dense(nq_ + c);
      D.block((nq_ + c) * m, Lq + c * ell, m, ell) = -w2_ * Bu;
    }
  }
  return D;
}

template <class Scalar>
Vector<Scalar> MimoPseudoInverter<Scalar>::design_apply(Approach a, const Vector<Scalar>& f) const {
  const Index m = times_.size(), ell = s_.control_points, Lq = nq_ * ell;
  ::flexinv::detail::require_size("f", f.size(), unknowns(a),
                                  "q l control points of r_t (and p l of u^ for CA), channel by channel");
  const Matrix<Scalar> Y = resp_.apply(f.head(Lq));
  const bool ca = a == Approach::constrained;
  Vector<Scalar> out((ca ? nq_ + np_ : nq_) * m);
  for (int o = 0; o < nq_; ++o) out.segment(o * m, m) = w1_ * Y.col(o);
  if (ca)
    for (int c = 0; c < np_; ++c)
      out.segment((nq_ + c) * m, m) = w2_ * (Y.col(nq_ + c) - bu_.apply(f.segment(Lq + c * ell, ell)));
  return out;
}

template <class Scalar>
Vector<Scalar> MimoPseudoInverter<Scalar>::design_apply_transpose(Approach a, const Vector<Scalar>& v) const {
  const Index m = times_.size(), ell = s_.control_points, Lq = nq_ * ell;
  const bool ca = a == Approach::constrained;
  ::flexinv::detail::require_size("v", v.size(), (ca ? nq_ + np_ : nq_) * m, "one entry per row of D");
  Matrix<Scalar> V = Matrix<Scalar>::Zero(m, nq_ + np_);
  for (int o = 0; o < (ca ? nq_ + np_ : nq_); ++o) V.col(o) = v.segment(o * m, m);
  Vector<Scalar> out(unknowns(a));
  out.head(Lq) = resp_.apply_transpose(V, weights(ca ? w2_ : Scalar(0)));
  if (ca)
    for (int c = 0; c < np_; ++c) out.segment(Lq + c * ell, ell) = -w2_ * bu_.apply_transpose(V.col(nq_ + c));
  return out;
}

template <class Scalar>
Matrix<Scalar> MimoPseudoInverter<Scalar>::gram(Approach a) const {
  return a == Approach::constrained ? schur_->gram() : resp_.gram(weights(Scalar(0)).cwiseAbs2());
}

template <class Scalar>
Vector<Scalar> MimoPseudoInverter<Scalar>::rhs(Approach a, const std::function<Vector<Scalar>(Scalar)>& y_d,
                                               const Vector<Scalar>& x0) const {
  const Index m = times_.size();
  Vector<Scalar> x = x0.size() == 0 ? Vector<Scalar>::Zero(sys_.states()) : x0;
  ::flexinv::detail::require_size("x0", x.size(), sys_.states(), "one entry per closed-loop state, or empty");
  ::flexinv::detail::require_all_finite("x0", x);
  const bool ca = a == Approach::constrained;
  Vector<Scalar> b((ca ? nq_ + np_ : nq_) * m);
  Matrix<Scalar> F = Matrix<Scalar>::Zero(m, nq_ + np_);
  if (x0.size() > 0 && !x.isZero(0)) F = resp_.free_response(sc_.cwiseInverse().asDiagonal() * x);
  for (Index k = 0; k < m; ++k) {
    const Vector<Scalar> yd = y_d(times_(k));
    ::flexinv::detail::require_size("y_d(t)", yd.size(), nq_, "one desired value per controlled output");
    ::flexinv::detail::require(yd.allFinite(), "y_d(", times_(k), ") is not finite (got ", yd.transpose(), ")");
    for (int o = 0; o < nq_; ++o) b(o * m + k) = w1_ * (yd(o) - F(k, o));
  }
  if (ca)
    for (int c = 0; c < np_; ++c) b.segment((nq_ + c) * m, m) = -w2_ * F.col(nq_ + c);
  return b;
}

template <class Scalar>
MimoPseudoSolution<Scalar> MimoPseudoInverter<Scalar>::solve(Approach a, const std::function<Vector<Scalar>(Scalar)>& y_d,
                                                              const Vector<Scalar>& y_d_final, Scalar transition_time,
                                                              const Vector<Scalar>& x0,
                                                              const opt::BoxLsqWarmStart<Scalar>& warm) const {
  const auto t_call = std::chrono::steady_clock::now();
  ::flexinv::detail::require_size("y_d_final", y_d_final.size(), nq_, "one final value per controlled output");
  ::flexinv::detail::require_all_finite("y_d_final", y_d_final);
  ::flexinv::detail::require(std::isfinite(transition_time) && transition_time >= 0,
                             "transition_time (t_s of eq. (18)) must be finite and >= 0 (got ", transition_time, ")");
  ::flexinv::detail::require(s_.transient_time > transition_time, "transient_time t_t = ", s_.transient_time,
                             " must be > transition_time t_s = ", transition_time,
                             " (eq. (18)); take t_t several closed-loop time constants beyond t_s");
  const bool ca = a == Approach::constrained;
  const Index ell = s_.control_points, Lq = nq_ * ell, m = times_.size();
  MimoPseudoSolution<Scalar> sol;
  sol.approach = a;
  sol.r_ss = wry0_.partialPivLu().solve(y_d_final);
  sol.u_ss = wru0_ * sol.r_ss;
  if (ca) {
    for (int c = 0; c < np_; ++c)
      if (!(sol.u_ss(c) >= umin_(c) && sol.u_ss(c) <= umax_(c))) {
        sol.status = PseudoStatus::infeasible;
        sol.message = ::flexinv::detail::message(
            "the steady state u~_", c, " = (W_ru(0) W_ry(0)^-1 y~_d)_", c, " = ", sol.u_ss(c), " violates its bounds [",
            umin_(c), ", ", umax_(c), "] (eq. (21)); choose y~_d with ||y~_d||_inf <= u_m / ||W_ru(0) W_ry(0)^-1||_inf "
            "or widen the bounds of effort channel ", c);
        sol.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_call).count();
        return sol;
      }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Vector<Scalar> b = rhs(a, y_d, x0);
  const Vector<Scalar> g = design_apply_transpose(a, b);
  const auto t1 = std::chrono::steady_clock::now();
  sol.rhs_wall_time_s = std::chrono::duration<double>(t1 - t0).count();

  const Index nv = g.size();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  Vector<Scalar> lo = Vector<Scalar>::Constant(nv, -inf), hi = Vector<Scalar>::Constant(nv, inf);
  if (ca)
    for (int c = 0; c < np_; ++c) {
      lo.segment(Lq + c * ell, ell).setConstant(umin_(c));
      hi.segment(Lq + c * ell, ell).setConstant(umax_(c));
    }
  std::vector<Index> pinned;  // each channel's last control point
  if (s_.pin_final) {
    for (int o = 0; o < nq_; ++o) {
      lo(o * ell + ell - 1) = hi(o * ell + ell - 1) = sol.r_ss(o);
      pinned.push_back(o * ell + ell - 1);
    }
    if (ca)
      for (int c = 0; c < np_; ++c) lo(Lq + c * ell + ell - 1) = hi(Lq + c * ell + ell - 1) = sol.u_ss(c);
  }
  Vector<Scalar> e;
  Matrix<Scalar> fu;  // free response of the efforts from x0 (m × p; empty: none)
  if (x0.size() > 0 && !x0.isZero(0)) fu = resp_.free_response(sc_.cwiseInverse().asDiagonal() * x0).rightCols(np_);
  sol.effort_bound = s_.effort_bound;
  if (ca && s_.effort_bound == EffortBound::samples) {
    sol.ineq = solve_samples(g, lo, hi, fu);
    sol.box.x = sol.ineq.x;
    sol.box.status = sol.ineq.status == opt::LinearIneqStatus::optimal ? opt::BoxLsqStatus::optimal
                                                                        : opt::BoxLsqStatus::max_iterations;
    sol.box.iterations = sol.ineq.iterations;
    sol.box.wall_time_s = sol.ineq.wall_time_s;
  } else if (ca) {
    sol.box = schur_->solve(g, b.squaredNorm(), lo, hi, s_.box, warm,
                            [&](const Vector<Scalar>& f, Vector<Scalar>& h) {
                              e = b - design_apply(a, f);
                              h = design_apply_transpose(a, e);
                              return e.squaredNorm();
                            });
  } else {
    // UA (eq. (6)) by a pivoted QR of D itself, as PseudoInverter does (cond(D) ~ 1e7)
    const Matrix<Scalar> D = design_matrix(a);
    std::vector<Index> freec;
    for (Index j = 0, pi = 0; j < nv; ++j) {
      if (pi < static_cast<Index>(pinned.size()) && pinned[static_cast<size_t>(pi)] == j) { ++pi; continue; }
      freec.push_back(j);
    }
    const Index nf = static_cast<Index>(freec.size());
    Vector<Scalar> rhs_ua = b;
    for (size_t o = 0; o < pinned.size(); ++o) rhs_ua -= D.col(pinned[o]) * lo(pinned[o]);
    Matrix<Scalar> Df(D.rows(), nf);
    for (Index c = 0; c < nf; ++c) Df.col(c) = D.col(freec[static_cast<size_t>(c)]);
    Eigen::ColPivHouseholderQR<Matrix<Scalar>> qr(Df);
    ::flexinv::detail::require(qr.rank() == nf, "the UA design matrix is rank deficient (rank ", qr.rank(), " of ", nf,
                               "); use fewer control points or a longer t_t");
    const Vector<Scalar> xf = qr.solve(rhs_ua);
    sol.box.x = lo;  // pinned entries; the free ones overwritten
    for (Index c = 0; c < nf; ++c) sol.box.x(freec[static_cast<size_t>(c)]) = xf(c);
    sol.box.state.assign(static_cast<size_t>(nv), opt::BoundState::free);
    for (Index j : pinned) sol.box.state[static_cast<size_t>(j)] = opt::BoundState::lower;
    e = b - D * sol.box.x;
    sol.box.kkt_residual = (Df.transpose() * e).cwiseAbs().maxCoeff();
    sol.box.objective = e.squaredNorm();
    sol.box.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  sol.solve_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  sol.c_r = Eigen::Map<const Matrix<Scalar>>(sol.box.x.data(), ell, nq_);
  sol.r_t = traj::BSpline<Scalar>(basis_, sol.c_r.transpose());
  if (ca) {
    sol.c_u = Eigen::Map<const Matrix<Scalar>>(sol.box.x.data() + Lq, ell, np_);
    sol.u_hat = traj::BSpline<Scalar>(basis_, sol.c_u.transpose());
  }
  if (e.size() != b.size()) e = b - design_apply(a, sol.box.x);
  sol.cost = e.squaredNorm();
  sol.tracking_cost = e.head(nq_ * m).squaredNorm();
  Matrix<Scalar> U = resp_.apply(sol.box.x.head(Lq)).rightCols(np_);
  if (fu.size() > 0) U += fu;
  sol.max_abs_u.resize(np_);
  sol.u_violation.resize(np_);
  sol.max_abs_uhat = Vector<Scalar>::Zero(np_);
  sol.uhat_violation = Vector<Scalar>::Zero(np_);
  for (int c = 0; c < np_; ++c) {
    sol.max_abs_u(c) = U.col(c).cwiseAbs().maxCoeff();
    sol.u_violation(c) = std::max({Scalar(0), U.col(c).maxCoeff() - umax_(c), umin_(c) - U.col(c).minCoeff()});
    if (ca) {
      sol.max_abs_uhat(c) = sol.c_u.col(c).cwiseAbs().maxCoeff();
      sol.uhat_violation(c) =
          std::max({Scalar(0), sol.c_u.col(c).maxCoeff() - umax_(c), umin_(c) - sol.c_u.col(c).minCoeff()});
    }
  }
  const bool samples = ca && s_.effort_bound == EffortBound::samples;
  sol.iterations = samples ? sol.ineq.iterations : sol.box.iterations;
  if (samples ? !sol.ineq.ok() : !sol.box.ok()) {
    sol.status = PseudoStatus::solver_limited;
    sol.message = samples ? std::string("lsq_linear_ineq ended ") + opt::to_string(sol.ineq.status) + ": " + sol.ineq.message
                          : std::string("solve_box_lsq ended ") + opt::to_string(sol.box.status) + ": " + sol.box.message;
  }
  sol.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_call).count();
  return sol;
}

template <class Scalar>
opt::LinearIneqResult<Scalar> MimoPseudoInverter<Scalar>::solve_samples(const Vector<Scalar>& g, const Vector<Scalar>& lo,
                                                                        const Vector<Scalar>& hi,
                                                                        const Matrix<Scalar>& fu) const {
  const Index ell = s_.control_points, Lq = nq_ * ell, m = times_.size(), nv = g.size();
  std::vector<Index> freev, pinned;
  for (Index j = 0; j < nv; ++j) (lo(j) == hi(j) ? pinned : freev).push_back(j);
  const Index nf = static_cast<Index>(freev.size());
  const Matrix<Scalar>& G = schur_->gram();
  Vector<Scalar> fpin = Vector<Scalar>::Zero(nv);
  for (Index j : pinned) fpin(j) = lo(j);
  Matrix<Scalar> Gr(nf, nf);
  Vector<Scalar> gr(nf);
  const Vector<Scalar> Gp = G * fpin;
  for (Index a = 0; a < nf; ++a) {
    gr(a) = g(freev[static_cast<size_t>(a)]) - Gp(freev[static_cast<size_t>(a)]);
    for (Index c = 0; c < nf; ++c) Gr(a, c) = G(freev[static_cast<size_t>(a)], freev[static_cast<size_t>(c)]);
  }
  // rows: u_c(t_k) channel by channel (p m), then the free control points of û with finite bounds
  std::vector<Index> uhat_rows;
  for (Index a = 0; a < nf; ++a) {
    const Index j = freev[static_cast<size_t>(a)];
    if (j >= Lq && (std::isfinite(lo(j)) || std::isfinite(hi(j)))) uhat_rows.push_back(a);
  }
  Matrix<Scalar> U0 = resp_.apply(fpin.head(Lq)).rightCols(np_);  // u of the pinned part
  if (fu.size() > 0) U0 += fu;
  const Index pm = static_cast<Index>(np_) * m;
  opt::LinearConstraints<Scalar> con;
  con.rows = pm + static_cast<Index>(uhat_rows.size());
  con.lower.resize(con.rows);
  con.upper.resize(con.rows);
  for (int c = 0; c < np_; ++c) {
    con.lower.segment(c * m, m) = Vector<Scalar>::Constant(m, umin_(c)) - U0.col(c);
    con.upper.segment(c * m, m) = Vector<Scalar>::Constant(m, umax_(c)) - U0.col(c);
  }
  for (size_t r = 0; r < uhat_rows.size(); ++r) {
    con.lower(pm + static_cast<Index>(r)) = lo(freev[static_cast<size_t>(uhat_rows[r])]);
    con.upper(pm + static_cast<Index>(r)) = hi(freev[static_cast<size_t>(uhat_rows[r])]);
  }
  con.values = [&, this](const Vector<Scalar>& x, Vector<Scalar>& v) {
    Vector<Scalar> cr = Vector<Scalar>::Zero(Lq);
    for (Index a = 0; a < nf; ++a)
      if (freev[static_cast<size_t>(a)] < Lq) cr(freev[static_cast<size_t>(a)]) = x(a);
    const Matrix<Scalar> Y = resp_.apply(cr);
    v.resize(con.rows);
    for (int c = 0; c < np_; ++c) v.segment(c * m, m) = Y.col(nq_ + c);
    for (size_t r = 0; r < uhat_rows.size(); ++r) v(pm + static_cast<Index>(r)) = x(uhat_rows[r]);
  };
  con.row = [&, this](Index k, Vector<Scalar>& row) {
    row.setZero(nf);
    if (k < pm) {
      const Vector<Scalar> full = resp_.row(nq_ + static_cast<int>(k / m), k % m);
      for (Index a = 0; a < nf; ++a)
        if (freev[static_cast<size_t>(a)] < Lq) row(a) = full(freev[static_cast<size_t>(a)]);
    } else {
      row(uhat_rows[static_cast<size_t>(k - pm)]) = 1;
    }
  };
  opt::LinearIneqResult<Scalar> r = opt::lsq_linear_ineq<Scalar>(Gr, gr, con, s_.ineq);
  Vector<Scalar> f = fpin;
  for (Index a = 0; a < nf; ++a) f(freev[static_cast<size_t>(a)]) = r.x(a);
  r.x = std::move(f);
  return r;
}

template <class Scalar>
void MimoPseudoInverter<Scalar>::validate() {
  sys_.validate();
  nq_ = static_cast<int>(sys_.inputs());
  np_ = static_cast<int>(sys_.outputs()) - nq_;
  ::flexinv::detail::require<DimensionError>(nq_ >= 1, "closed_loop inputs has size ", nq_,
                                             ", expected >= 1 reference channel r");
  ::flexinv::detail::require<DimensionError>(
      np_ >= 1, "closed_loop outputs has size ", sys_.outputs(), ", expected inputs + p = ", nq_,
      " + p with p >= 1: rows 0..", nq_ - 1, " the controlled outputs y = C x (one per reference channel, so that "
      "W_ry(0) is square), then one row u = F x per effort channel");
  ::flexinv::detail::require<NotApplicable>(sys_.D.isZero(0), "closed_loop has a direct feedthrough D != 0 (max |D| = ",
                                            sys_.D.cwiseAbs().maxCoeff(), "); eqs. (14)-(15) have none");
  ::flexinv::detail::require(s_.control_points != 0, "MimoPseudoSettings::control_points (l, the number of control "
                             "points of each channel of r_t and u^_t) is required and was not set; choose it so that "
                             "the knot spacing t_t / (l - d) resolves the fastest closed-loop mode you want to use");
  ::flexinv::detail::require(s_.transient_time != 0, "MimoPseudoSettings::transient_time (t_t, eq. (18)) is required "
                             "and was not set; take t_t several closed-loop time constants beyond the transition time t_s");
  ::flexinv::detail::require(s_.sample_step != 0, "MimoPseudoSettings::sample_step (t_s', eqs. (8)-(13)) is required "
                             "and was not set; take it well below the fastest closed-loop time constant, with t_t / t_s' "
                             "an integer");
  ::flexinv::detail::require(s_.degree >= 0, "degree must be >= 0 (got ", s_.degree, ")");
  ::flexinv::detail::require(s_.control_points >= s_.degree + 1 + (s_.pin_final ? 1 : 0),
                             "control_points must be >= degree + ", 1 + (s_.pin_final ? 1 : 0), " = ",
                             s_.degree + 1 + (s_.pin_final ? 1 : 0), " (got ", s_.control_points,
                             "); use more control points or a lower degree");
  ::flexinv::detail::require_positive("transient_time", s_.transient_time);
  ::flexinv::detail::require_positive("sample_step", s_.sample_step);
  ::flexinv::detail::require_positive("q1", s_.q1);
  ::flexinv::detail::require_positive("q2", s_.q2);
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  auto bound = [&](const char* name, const Vector<Scalar>& v, Scalar fill) {
    if (v.size() == 0) return Vector<Scalar>(Vector<Scalar>::Constant(np_, fill));
    ::flexinv::detail::require_size(name, v.size(), np_, "one bound per effort channel (closed_loop outputs - inputs), or empty for none");
    for (Index c = 0; c < v.size(); ++c)
      ::flexinv::detail::require(!std::isnan(v(c)), name, "(", c, ") is NaN; use -inf / +inf for no bound");
    return v;
  };
  umin_ = bound("u_min", s_.u_min, -inf);
  umax_ = bound("u_max", s_.u_max, inf);
  for (int c = 0; c < np_; ++c)
    ::flexinv::detail::require(!(umin_(c) > umax_(c)), "u_min(", c, ") must be <= u_max(", c, ") (got ", umin_(c),
                               " > ", umax_(c), ")");
  const Scalar ratio = s_.transient_time / s_.sample_step;
  N_ = static_cast<Index>(std::llround(ratio));
  ::flexinv::detail::require(N_ >= 1 && std::abs(ratio - Scalar(N_)) <= Scalar(1e-9) * ratio,
                             "transient_time / sample_step must be an integer (got ", ratio, "); adjust t_t or t_s'");
  Eigen::EigenSolver<Matrix<Scalar>> es(sys_.A, false);
  for (Index i = 0; i < es.eigenvalues().size(); ++i) {
    const auto lam = es.eigenvalues()(i);
    if (!(lam.real() < 0))
      throw NotApplicable(::flexinv::detail::message(
          "closed loop is not asymptotically stable: eigenvalue ", lam.real(), (lam.imag() >= 0 ? "+" : ""), lam.imag(),
          "i has real part >= 0 (assumption A1 of Jetto, Orsini & Romagnoli); redesign the stabilizing controller"));
  }
  const Matrix<Scalar> AinvB = sys_.A.partialPivLu().solve(sys_.B);
  wry0_ = -(sys_.C.topRows(nq_) * AinvB);
  wru0_ = -(sys_.C.bottomRows(np_) * AinvB);
  const Scalar scale = sys_.C.topRows(nq_).norm() * AinvB.norm();
  Eigen::JacobiSVD<Matrix<Scalar>> svd(wry0_);
  const Scalar smin = svd.singularValues()(nq_ - 1);
  if (!(smin > s_.dc_gain_tolerance * scale))
    throw NotApplicable(::flexinv::detail::message(
        "W_ry(0) is singular (smallest singular value ", smin, "): the closed loop has a transmission zero at s = 0 "
        "(assumption A2 of Jetto, Orsini & Romagnoli), so not every constant y~_d is reachable; add an internal model "
        "or change the controller"));
}

template <class Scalar>
void MimoPseudoInverter<Scalar>::build() {
  const int ell = s_.control_points, d = s_.degree;
  const Index m = N_ + 1, Lq = static_cast<Index>(nq_) * ell, nv = static_cast<Index>(nq_ + np_) * ell;
  sc_ = lti::balancing_scaling<Scalar>(sys_.A);
  const Matrix<Scalar> Ab = sc_.cwiseInverse().asDiagonal() * sys_.A * sc_.asDiagonal();
  const Matrix<Scalar> Bb = sc_.cwiseInverse().asDiagonal() * sys_.B;
  const Matrix<Scalar> Cb = sys_.C * sc_.asDiagonal();
  basis_ = traj::BSplineBasis<Scalar>::clamped_uniform(ell, d, Scalar(0), s_.transient_time);
  times_.resize(m);
  for (Index k = 0; k < m; ++k) times_(k) = s_.sample_step * Scalar(k);
  resp_ = detail::MultiSplineResponses<Scalar>(Ab, Bb, Cb, basis_, N_, s_.sample_step);
  bu_ = detail::SampledBasis<Scalar>(basis_, times_);
  w1_ = std::sqrt(s_.q1 * s_.sample_step);
  w2_ = std::sqrt(s_.q2 * s_.sample_step);
  // G_CA = [Σ w_o² R_oᵀR_o, −w2² R_uᵀ B̄_ud; ·, w2² I_p ⊗ BuᵀBu] from the structure
  Matrix<Scalar> G = Matrix<Scalar>::Zero(nv, nv);
  G.topLeftCorner(Lq, Lq) = resp_.gram(weights(w2_).cwiseAbs2());
  const Matrix<Scalar> Bg = (w2_ * w2_) * bu_.gram();
  for (int c = 0; c < np_; ++c) {
    for (int a = 0; a < nq_; ++a) {
      const Matrix<Scalar> X = -(w2_ * w2_) * resp_.cross(bu_, nq_ + c, a);
      G.block(a * ell, Lq + c * ell, ell, ell) = X;
      G.block(Lq + c * ell, a * ell, ell, ell) = X.transpose();
    }
    G.block(Lq + c * ell, Lq + c * ell, ell, ell) = Bg;
  }
  std::vector<char> always_free(static_cast<size_t>(nv), 0);
  for (int a = 0; a < nq_; ++a)
    for (int i = 0; i < (s_.pin_final ? ell - 1 : ell); ++i) always_free[static_cast<size_t>(a * ell + i)] = 1;
  schur_.emplace(std::move(G), always_free, s_.box.rank_tolerance);
}

/// The closed loop driven by a MIMO solution's r(t), evaluated exactly on a grid.
template <class Scalar = double>
struct MimoPseudoTrace {
  Vector<Scalar> times;  ///< the grid (T points)
  Matrix<Scalar> r;      ///< reference r(t), T × q
  Matrix<Scalar> y;      ///< controlled outputs y(t), T × q
  Matrix<Scalar> u;      ///< efforts u(t), T × p
  Matrix<Scalar> u_hat;  ///< û(t), T × p (zeros for UA)
  Vector<Scalar> x_end;  ///< closed-loop state at the last time
};

/// Simulates closed_loop (q inputs; outputs y then u) under sol.reference()
/// from x(0) = x0 at `times` with the exact piecewise-polynomial response of
/// the lti core, in balanced coordinates: a path independent of the design matrix.
template <class Scalar = double>
MimoPseudoTrace<Scalar> simulate(const lti::StateSpace<Scalar>& closed_loop, const MimoPseudoSolution<Scalar>& sol,
                                 const Vector<Scalar>& times, const Vector<Scalar>& x0 = {}) {
  const Eigen::Index q = closed_loop.inputs(), p = closed_loop.outputs() - q;
  ::flexinv::detail::require_size("sol reference channels", sol.c_r.cols(), q, "one per closed_loop input");
  const Vector<Scalar> sc = lti::balancing_scaling<Scalar>(closed_loop.A);
  const lti::StateSpace<Scalar> bal(sc.cwiseInverse().asDiagonal() * closed_loop.A * sc.asDiagonal(),
                                    sc.cwiseInverse().asDiagonal() * closed_loop.B, closed_loop.C * sc.asDiagonal(),
                                    closed_loop.D);
  Vector<Scalar> xb;
  if (x0.size() > 0) xb = sc.cwiseInverse().asDiagonal() * x0;
  lti::ForcedResponder<Scalar> fr(bal);
  const auto ref = sol.reference();
  const auto resp = fr(ref, xb, Scalar(0), times);
  MimoPseudoTrace<Scalar> tr;
  tr.times = times;
  tr.y = resp.y.topRows(q).transpose();
  tr.u = resp.y.bottomRows(p).transpose();
  if (times.size() > 0) tr.x_end = sc.asDiagonal() * resp.x.col(times.size() - 1);
  tr.r.resize(times.size(), q);
  tr.u_hat = Matrix<Scalar>::Zero(times.size(), p);
  const bool has_uhat = sol.c_u.size() > 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    tr.r.row(k) = ref.value(times(k)).transpose();
    if (has_uhat)
      tr.u_hat.row(k) = (times(k) <= sol.u_hat.basis().t_end() ? sol.u_hat(times(k)) : sol.u_ss).transpose();
  }
  return tr;
}

// The double instantiations are compiled once, in src/inversion/pseudo_mimo.cpp
// (compile time, docs/build.md); a consumer only links them.
extern template class MimoPseudoInverter<double>;
extern template MimoPseudoTrace<double> simulate<double>(const lti::StateSpace<double>&,
                                                          const MimoPseudoSolution<double>&, const Vector<double>&,
                                                          const Vector<double>&);

}  // namespace flexinv::inversion
