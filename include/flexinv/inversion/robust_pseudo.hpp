#pragma once
/// \file inversion/robust_pseudo.hpp
/// Robust B-spline pseudo-inversion: Jetto, Orsini & Romagnoli's constrained
/// approach (CA, eqs. (23), (31)–(35)) with the sampled cost summed over a set
/// of plant variants, so that one reference r_t serves the nominal closed loop
/// and the loops whose modal frequencies are off by a band.
///
/// Variants: the closed loop with every pole and zero scaled by k (W(s/k),
/// realized exactly as (kA, kB, C): the DC gains, hence r̃ and ũ of eq. (21),
/// are those of the nominal loop), for k = 1 ± band·j/points, j = 1..points.
/// This is the frequency scaling the comparison's robustness and sweep apply
/// (compare::perturbed), and the least-squares counterpart of the derivative
/// constraints that make ZVD insensitive: the residual is pressed down on a
/// band of frequencies instead of at one.
///
/// Problem (unknowns f = [c_r; c_u]; û is the image of the nominal effort):
///   min  w_0 ‖D_0 f − b_0‖² + Σ_v w_v Σ_{t_k ≥ t_s} Q1 t_s' (y_v(t_k) − y_d(t_k))²
///   s.t. u_min ≤ c_u ≤ u_max                                  (eq. (35))
///        u_min ≤ u_v(t_k) ≤ u_max  at every sample of every loop (eq. (16))
///        y_0(t_k) = y_d(t_k) on the last exact_samples samples  (optional)
/// with D_0, b_0 the nominal loop's CA design matrix and observation vector
/// (tracking over [0, t_t] and the effort image, eqs. (31)–(34)) and y_v the
/// output of variant v: only its rows after the transition are fitted (during
/// the transition a detuned loop lags or leads by nature), its effort is
/// bounded, not fitted. Each loop is a PseudoInverter (no second copy of the
/// design-matrix builder): its Gram matrix, D f, Dᵀ v and single effort rows.
/// The last control points are pinned to r̃, ũ (PseudoSettings::pin_final), and
/// those reaching into the last hold_time seconds too; solved by
/// opt::lsq_linear_ineq (dual active set) with the effort rows on demand.
///
/// Exactness at the design point: with exact_samples ≥ the loop order and
/// hold_time ≥ exact_samples t_s', the nominal loop is at rest at t_t, so its
/// residual after the command vanishes (4e-13 of the move on the four-mode
/// link of docs/comparison.md). The nominal output between t_s and t_t is fitted,
/// not pinned: the sum trades a small nominal vibration there for quieter
/// variants (docs/comparison.md, "Robust pseudo-inversion", reads the figures).
///
/// Cost: one design matrix per loop (1 + 2 points of them) and their effort
/// rows in the inequality solve: design + solve 2.3× (points = 1) and 3.6×
/// (points = 2) the nominal design's CPU time on the paper's loop (bench/robust_pseudo.cpp).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/opt/lsq_linear_ineq.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// Settings of the robust pseudo-inversion: the nominal design's settings and
/// how much robustness. The effort bound is always enforced at the samples of
/// every variant (EffortBound::samples); nominal.effort_bound is ignored.
template <class Scalar = double>
struct RobustPseudoSettings {
  PseudoSettings<Scalar> nominal;  ///< ℓ, d, t_t, t_s', Q1, Q2, u_min, u_max of the design (required fields as there)
  /// The robustness: variants at frequency scales 1 ± band·j/points, j = 1..points
  /// (default 0.15: ±15 %). In (0, 0.9]. Its price in settle time is measured per band
  /// in docs/comparison.md ("Robust pseudo-inversion").
  Scalar band = Scalar(0.15);
  int points = 2;                  ///< variants on each side of 1 (default 2: 1 ± band/2, 1 ± band); ≥ 1
  Scalar nominal_weight = 1;       ///< w_0 of the nominal loop's rows (default 1); > 0
  /// w_v of every variant's rows (default 1: each weighs as the nominal); > 0. Larger buys
  /// band at the price of nominal vibration before t_t (docs/comparison.md measures 0.3).
  Scalar variant_weight = 1;
  /// The reference is held at r̃ (and û at ũ) over the last hold_time seconds of t_t:
  /// every control point whose basis function reaches into (t_t − hold_time, t_t] is
  /// pinned, so the vibration each loop keeps after the move is inside the fitted
  /// window instead of past it (default 0: only pin_final's last point). In [0, t_t − t_s).
  Scalar hold_time = 0;
  /// Exactness at the nominal loop as equalities: its output y(t_k) = ỹ_d at the last
  /// exact_samples samples up to t_t (0: none, the nominal only weighted; default 0). With
  /// the reference held there (hold_time ≥ exact_samples t_s') and at least as many
  /// samples as the loop has states, y constant on them means the nominal loop is at
  /// rest (sampled observability): no residual vibration at the design point. In [0, 1000].
  int exact_samples = 0;
  opt::LinearIneqSettings<Scalar> ineq;  ///< settings of the inequality-constrained solver
};

/// One robust transition: the PseudoSolution fields (command, status, figures of
/// the nominal loop) and the figures of every variant.
template <class Scalar = double>
struct RobustPseudoSolution : PseudoSolution<Scalar> {
  std::vector<Scalar> frequency_scales;        ///< k of each loop (index 0: the nominal, k = 1)
  std::vector<Scalar> variant_tracking_cost;   ///< Σ Q1 e1(t_k)² t_s' of each loop
  std::vector<Scalar> variant_settle_cost;     ///< the same over t_k ≥ t_s only (the rows a variant is fitted on)
  std::vector<Scalar> variant_max_abs_u;       ///< max_k |u(t_k)| of each loop
  /// max over the loops and samples of the amount u(t_k) leaves [u_min, u_max] (0 inside).
  Scalar max_u_violation = 0;
};

/// The robust pseudo-inversion of one closed loop r → (y, u = F x). Builds a
/// PseudoInverter for the nominal loop and each frequency variant once, then
/// solves transitions. Invariant: every variant satisfies A1 and A2 (they share
/// the nominal's eigenvalue signs and DC gains).
template <class Scalar = double>
class RobustPseudoInverter {
 public:
  /// closed_loop as for PseudoInverter. Throws what PseudoInverter throws, and
  /// InvalidArgument naming the field for band, points or a weight out of range.
  RobustPseudoInverter(const lti::StateSpace<Scalar>& closed_loop, RobustPseudoSettings<Scalar> settings)
      : s_(std::move(settings)) {
    const auto t0 = std::chrono::steady_clock::now();
    ::flexinv::detail::require(std::isfinite(s_.band) && s_.band > 0 && s_.band <= Scalar(0.9),
                               "RobustPseudoSettings::band must be in (0, 0.9] (got ", s_.band,
                               "); it is the half width of the frequency-scale band, e.g. 0.15 for +/-15 %");
    ::flexinv::detail::require(s_.points >= 1 && s_.points <= 50, "RobustPseudoSettings::points must be in [1, 50] (got ",
                               s_.points, "); variants on each side of the nominal frequency scale");
    ::flexinv::detail::require_positive("RobustPseudoSettings::nominal_weight", s_.nominal_weight);
    ::flexinv::detail::require_positive("RobustPseudoSettings::variant_weight", s_.variant_weight);
    ::flexinv::detail::require(s_.exact_samples >= 0 && s_.exact_samples <= 1000,
                               "RobustPseudoSettings::exact_samples must be in [0, 1000] (got ", s_.exact_samples, ")");
    ::flexinv::detail::require(std::isfinite(s_.hold_time) && s_.hold_time >= 0 &&
                                   s_.hold_time < s_.nominal.transient_time,
                               "RobustPseudoSettings::hold_time must be in [0, transient_time = ",
                               s_.nominal.transient_time, ") (got ", s_.hold_time, ")");
    s_.nominal.effort_bound = EffortBound::samples;
    scales_.push_back(Scalar(1));
    for (int j = 1; j <= s_.points; ++j)
      for (Scalar sign : {Scalar(-1), Scalar(1)}) scales_.push_back(1 + sign * s_.band * Scalar(j) / Scalar(s_.points));
    for (Scalar k : scales_) {
      lti::StateSpace<Scalar> v = closed_loop;
      v.A *= k;
      v.B *= k;
      loops_.push_back(std::make_unique<const PseudoInverter<Scalar>>(std::move(v), s_.nominal));
      // a variant's tracking rows w1 R_y, dense (it is fitted on the rows after the transition only)
      if (k != Scalar(1)) tracking_.push_back(loops_.back()->design_matrix(Approach::unconstrained));
    }
    design_wall_time_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  /// The settings in use.
  const RobustPseudoSettings<Scalar>& settings() const { return s_; }
  /// k of each loop (index 0 the nominal, k = 1).
  const std::vector<Scalar>& frequency_scales() const { return scales_; }
  /// The pseudo-inverter of loop i (0: the nominal).
  const PseudoInverter<Scalar>& loop(size_t i) const { return *loops_.at(i); }
  /// The nominal loop's pseudo-inverter.
  const PseudoInverter<Scalar>& nominal() const { return *loops_.front(); }
  /// Wall time of the constructor (every variant's design matrix).
  double design_wall_time_s() const { return design_wall_time_s_; }

  /// Solves one transition from rest: y_d on [0, transition_time] reaching
  /// y_d_final, then constant (as PseudoInverter::solve, constrained approach).
  /// Status infeasible when ũ violates the box; solver_limited when the
  /// inequality solver stops short of optimal (its status in ineq).
  RobustPseudoSolution<Scalar> solve(const std::function<Scalar(Scalar)>& y_d, Scalar y_d_final,
                                     Scalar transition_time) const;

 private:
  Scalar weight(size_t i) const { return i == 0 ? s_.nominal_weight : s_.variant_weight; }

  RobustPseudoSettings<Scalar> s_;
  std::vector<Scalar> scales_;
  std::vector<std::unique_ptr<const PseudoInverter<Scalar>>> loops_;
  std::vector<Matrix<Scalar>> tracking_;  ///< w1 R_y of each variant (index i − 1 for loop i)
  double design_wall_time_s_ = 0;
};

template <class Scalar>
RobustPseudoSolution<Scalar> RobustPseudoInverter<Scalar>::solve(const std::function<Scalar(Scalar)>& y_d,
                                                                 Scalar y_d_final, Scalar transition_time) const {
  using Index = Eigen::Index;
  const auto t_call = std::chrono::steady_clock::now();
  const PseudoSettings<Scalar>& ps = s_.nominal;
  const PseudoInverter<Scalar>& nom = nominal();
  ::flexinv::detail::require_finite("y_d_final", y_d_final);
  ::flexinv::detail::require(std::isfinite(transition_time) && transition_time >= 0,
                             "transition_time (t_s of eq. (18)) must be finite and >= 0 (got ", transition_time, ")");
  ::flexinv::detail::require(ps.transient_time > transition_time, "transient_time t_t = ", ps.transient_time,
                             " must be > transition_time t_s = ", transition_time,
                             " (eq. (18)); take t_t several closed-loop time constants beyond t_s");
  RobustPseudoSolution<Scalar> sol;
  sol.approach = Approach::constrained;
  sol.effort_bound = EffortBound::samples;
  sol.frequency_scales = scales_;
  sol.r_ss = y_d_final / nom.dc_gain_y();
  sol.u_ss = nom.dc_gain_u() * sol.r_ss;
  if (!(sol.u_ss >= ps.u_min && sol.u_ss <= ps.u_max)) {
    sol.status = PseudoStatus::infeasible;
    sol.message = ::flexinv::detail::message("the steady state u~ = W_ru(0) y~_d = ", sol.u_ss,
                                             " violates the bounds [", ps.u_min, ", ", ps.u_max,
                                             "] (eq. (21)); choose a smaller move or widen the bounds");
    sol.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_call).count();
    return sol;
  }
  const int ell = ps.control_points;
  const Index m = nom.sample_times().size(), nv = 2 * ell, L = static_cast<Index>(loops_.size());
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Vector<Scalar>> b(loops_.size());
  // the nominal loop: its CA rows (tracking over [0, t_t] and the effort image)
  b[0] = nom.rhs(Approach::constrained, y_d);
  Vector<Scalar> g = s_.nominal_weight * nom.design_apply_transpose(Approach::constrained, b[0]);
  Matrix<Scalar> G = s_.nominal_weight * nom.gram(Approach::constrained);
  // each variant: its tracking rows after the transition (t_k ≥ t_s), where the tip
  // should be at rest; during the transition a detuned loop lags or leads by nature
  Index k0 = 0;
  while (k0 < m && nom.sample_times()(k0) < transition_time) ++k0;
  for (size_t i = 1; i < loops_.size(); ++i) {
    b[i] = loops_[i]->rhs(Approach::unconstrained, y_d);
    const auto T = tracking_[i - 1].bottomRows(m - k0);
    G.topLeftCorner(ell, ell).noalias() += s_.variant_weight * (T.transpose() * T);
    g.head(ell).noalias() += s_.variant_weight * (T.transpose() * b[i].segment(k0, m - k0));
  }
  G = Scalar(0.5) * (G + G.transpose()).eval();  // exact symmetry for the solver's check
  sol.rhs_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto t1 = std::chrono::steady_clock::now();
  // bounds of the unknowns: û in the box (eq. (35)), the last control points pinned
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  Vector<Scalar> lo = Vector<Scalar>::Constant(nv, -inf), hi = Vector<Scalar>::Constant(nv, inf);
  lo.tail(ell).setConstant(ps.u_min);
  hi.tail(ell).setConstant(ps.u_max);
  ::flexinv::detail::require(s_.hold_time < ps.transient_time - transition_time, "hold_time = ", s_.hold_time,
                             " must be < transient_time - transition_time = ", ps.transient_time - transition_time,
                             ": the reference cannot be held at its final value during the transition");
  const Scalar t_hold = ps.transient_time - s_.hold_time;
  const auto& knots = nom.basis().knots();
  for (int i = 0; i < ell; ++i) {
    const bool last = i == ell - 1 && ps.pin_final;
    if (!last && !(s_.hold_time > 0 && knots(i + ps.degree + 1) > t_hold)) continue;
    lo(i) = hi(i) = sol.r_ss;
    lo(ell + i) = hi(ell + i) = sol.u_ss;
  }
  std::vector<Index> freev, pinned;
  for (Index j = 0; j < nv; ++j) (lo(j) == hi(j) ? pinned : freev).push_back(j);
  const Index nf = static_cast<Index>(freev.size());
  Vector<Scalar> fpin = Vector<Scalar>::Zero(nv);
  for (Index j : pinned) fpin(j) = lo(j);
  const Vector<Scalar> Gp = G * fpin;
  Matrix<Scalar> Gr(nf, nf);
  Vector<Scalar> gr(nf);
  for (Index a = 0; a < nf; ++a) {
    gr(a) = g(freev[a]) - Gp(freev[a]);
    for (Index c = 0; c < nf; ++c) Gr(a, c) = G(freev[a], freev[c]);
  }
  std::vector<Index> uhat_rows;  // positions in freev of the bounded û unknowns
  for (Index a = 0; a < nf; ++a)
    if (freev[a] >= ell && (std::isfinite(lo(freev[a])) || std::isfinite(hi(freev[a])))) uhat_rows.push_back(a);
  // samples of the nominal exactness rows: the last exact_samples ones (≥ t_s)
  std::vector<Index> exact_k;
  for (Index k = std::max(k0, m - s_.exact_samples); k < m; ++k) exact_k.push_back(k);
  // rows: u_i(t_k) of loop i at row i m + k, then the free control points of û, then
  // the nominal y(t_k) at the exactness samples (equalities)
  const Index U = L * m + static_cast<Index>(uhat_rows.size());
  opt::LinearConstraints<Scalar> con;
  con.rows = U + static_cast<Index>(exact_k.size());
  con.lower.resize(con.rows);
  con.upper.resize(con.rows);
  {
    Vector<Scalar> y0, u0;
    for (Index i = 0; i < L; ++i) {
      loops_[static_cast<size_t>(i)]->responses(fpin.head(ell), y0, u0);  // u (and y) of the pinned part
      con.lower.segment(i * m, m) = Vector<Scalar>::Constant(m, ps.u_min) - u0;
      con.upper.segment(i * m, m) = Vector<Scalar>::Constant(m, ps.u_max) - u0;
      if (i == 0)
        for (size_t r = 0; r < exact_k.size(); ++r)
          con.lower(U + static_cast<Index>(r)) = con.upper(U + static_cast<Index>(r)) =
              y_d(nom.sample_times()(exact_k[r])) - y0(exact_k[r]);
    }
  }
  for (size_t r = 0; r < uhat_rows.size(); ++r) {
    con.lower(L * m + static_cast<Index>(r)) = lo(freev[uhat_rows[r]]);
    con.upper(L * m + static_cast<Index>(r)) = hi(freev[uhat_rows[r]]);
  }
  con.values = [&, this](const Vector<Scalar>& x, Vector<Scalar>& v) {
    Vector<Scalar> cr = Vector<Scalar>::Zero(ell), yy, uu;
    for (Index a = 0; a < nf; ++a)
      if (freev[a] < ell) cr(freev[a]) = x(a);
    v.resize(con.rows);
    for (Index i = 0; i < L; ++i) {
      loops_[static_cast<size_t>(i)]->responses(cr, yy, uu);
      v.segment(i * m, m) = uu;
      if (i == 0)
        for (size_t r = 0; r < exact_k.size(); ++r) v(U + static_cast<Index>(r)) = yy(exact_k[r]);
    }
    for (size_t r = 0; r < uhat_rows.size(); ++r) v(L * m + static_cast<Index>(r)) = x(uhat_rows[r]);
  };
  con.row = [&, this](Index k, Vector<Scalar>& row) {
    row.setZero(nf);
    if (k < L * m) {
      const Vector<Scalar> full = loops_[static_cast<size_t>(k / m)]->response_row(1, k % m);
      for (Index a = 0; a < nf; ++a)
        if (freev[a] < ell) row(a) = full(freev[a]);
    } else if (k < U) {
      row(uhat_rows[static_cast<size_t>(k - L * m)]) = 1;
    } else {
      const Vector<Scalar> full = nom.response_row(0, exact_k[static_cast<size_t>(k - U)]);
      for (Index a = 0; a < nf; ++a)
        if (freev[a] < ell) row(a) = full(freev[a]);
    }
  };
  sol.ineq = opt::lsq_linear_ineq<Scalar>(Gr, gr, con, s_.ineq);
  Vector<Scalar> f = fpin;
  for (Index a = 0; a < nf; ++a) f(freev[a]) = sol.ineq.x(a);
  // the box of eq. (35) exactly (its rows hold within the solver's feasibility tolerance)
  for (Index j = ell; j < nv; ++j) f(j) = std::min(std::max(f(j), lo(j)), hi(j));
  sol.solve_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  sol.box.x = f;
  sol.c_r = f.head(ell);
  sol.c_u = f.tail(ell);
  sol.r_t = traj::BSpline<Scalar>::scalar(nom.basis(), sol.c_r);
  sol.u_hat = traj::BSpline<Scalar>::scalar(nom.basis(), sol.c_u);
  sol.iterations = sol.ineq.iterations;
  // figures of every loop from its own structure
  Vector<Scalar> yy, uu;
  sol.cost = 0;
  for (size_t i = 0; i < loops_.size(); ++i) {
    const Vector<Scalar> e = i == 0 ? Vector<Scalar>(b[i] - loops_[i]->design_apply(Approach::constrained, f))
                                    : Vector<Scalar>(b[i] - loops_[i]->design_apply(Approach::unconstrained, sol.c_r));
    sol.cost += i == 0 ? weight(i) * e.squaredNorm() : weight(i) * e.tail(m - k0).squaredNorm();
    sol.variant_tracking_cost.push_back(e.head(m).squaredNorm());
    sol.variant_settle_cost.push_back(e.segment(k0, m - k0).squaredNorm());
    loops_[i]->responses(sol.c_r, yy, uu);
    sol.variant_max_abs_u.push_back(uu.cwiseAbs().maxCoeff());
    const Scalar viol = std::max({Scalar(0), uu.maxCoeff() - ps.u_max, ps.u_min - uu.minCoeff()});
    sol.max_u_violation = std::max(sol.max_u_violation, viol);
    if (i == 0) {
      sol.tracking_cost = sol.variant_tracking_cost.front();
      sol.max_abs_u = sol.variant_max_abs_u.front();
      sol.u_violation = viol;
    }
  }
  sol.max_abs_uhat = sol.c_u.cwiseAbs().maxCoeff();
  sol.uhat_violation = std::max({Scalar(0), sol.c_u.maxCoeff() - ps.u_max, ps.u_min - sol.c_u.minCoeff()});
  if (!sol.ineq.ok()) {
    sol.status = PseudoStatus::solver_limited;
    sol.message = std::string("lsq_linear_ineq ended ") + opt::to_string(sol.ineq.status) + ": " + sol.ineq.message;
  }
  sol.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_call).count();
  return sol;
}

extern template class RobustPseudoInverter<double>;

}  // namespace flexinv::inversion
