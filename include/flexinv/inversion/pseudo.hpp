#pragma once
/// \file inversion/pseudo.hpp
/// B-spline pseudo-inversion of a stable closed loop under saturation
/// constraints (Jetto, Orsini & Romagnoli, sections III–IV): the reference
/// r_t(t) = B_d(t) c_r (eq. (29)) and the image û_t(t) = B_d(t) c_u of the
/// control effort (eq. (30)) minimize the sampled cost (23) with residual
/// e = b − D f of eqs. (31)–(34); the constrained approach (CA) keeps the
/// control points of û inside the box (eq. (35)), the unconstrained one (UA)
/// drops û and its bounds. With EffortBound::samples CA also keeps the actual
/// input u(t_k) inside the box at every sample (opt/lsq_linear_ineq.hpp).
///
/// Design matrix: the closed-loop responses to every basis function are exact
/// (an augmented exponential with the polynomial pieces as exosystem, stepped
/// through the knots on a grid t_s'/q that holds both the knots and the samples
/// t_k = k t_s'); interior basis functions are shifts of one shape, computed once
/// per sample phase. D is kept in its structure (explicit values over each
/// support, then a free response from one state), so D f, Dᵀ v and the Gram
/// matrix DᵀD cost O(m n²) and O(ℓ² n²) instead of O(m ℓ) and O(m ℓ²)
/// (detail/pseudo_design.hpp).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/detail/pseudo_design.hpp"
#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/opt/box_lsq.hpp"
#include "flexinv/opt/lsq_linear_ineq.hpp"
#include "flexinv/traj/bspline.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// Which effort constraint the constrained approach (CA) enforces.
enum class EffortBound {
  /// u_min ≤ c_u ≤ u_max on the control points of û (eq. (35)): û stays in the
  /// box everywhere (convex hull), the actual u = F x only approximately (the
  /// paper's formulation; a box-constrained LS).
  control_points,
  /// the box of eq. (35) and u_min ≤ u(t_k) ≤ u_max at every sample t_k of the
  /// actual input: a least-squares problem under general linear inequalities,
  /// solved by opt::lsq_linear_ineq on the rows of D's structure.
  samples,
};

/// How the constrained approach factors its normal equations G = DᵀD.
enum class PseudoFactorization {
  /// staged for ℓ ≥ 160 control points, dense below (the crossover of build +
  /// solve measured on the section V loop, n = 7, 1501 samples:
  /// BM_PipelineFactorization in bench/pseudo.cpp, docs/pseudo_inversion.md).
  /// A staged solve factors its free block each time, so for many re-solves on
  /// one inverter dense is faster up to ℓ ≈ 480 (0.6 vs 1.4 ms at ℓ = 240).
  automatic,
  /// dense Cholesky factors of G_UU and of the Schur complement S, and S⁻¹: O(ℓ³)
  dense,
  /// time windows on D's rows in square-root form (detail/pseudo_stages.hpp):
  /// O(ℓ² (n + 2d)) for S⁻¹, O(ℓ (n + 2d)²) per factorization, G never formed
  staged,
};

/// Settings of the pseudo-inversion. The problem-dependent numbers (ℓ, t_t,
/// t_s') have no default: they are required (0 = unset; the constructor names
/// the missing one). Section V of Jetto, Orsini & Romagnoli uses ℓ = 120,
/// t_t = 15 s, t_s' = 0.01 s (scenarios/jetto-orsini-romagnoli.json).
template <class Scalar = double>
struct PseudoSettings {
  int control_points = 0;         ///< ℓ, control points of r_t and of û_t each (required)
  int degree = 3;                 ///< d (the paper does not state it; cubic: C² reference and effort)
  Scalar transient_time = 0;      ///< t_t: the transient interval T_t = [0, t_t] (eq. (18)) (required)
  Scalar sample_step = 0;         ///< t_s' of eqs. (8)–(13); t_t / t_s' must be an integer (required)
  Scalar q1 = 1;                  ///< weight Q1 of the tracking error e1 (eq. (23)); only Q1/Q2 matters
  Scalar q2 = 1;                  ///< weight Q2 of the effort error e2 = û − u (eq. (23))
  Scalar u_min = -std::numeric_limits<Scalar>::infinity();  ///< lower bound of (16)/(35), CA only (−inf: none)
  Scalar u_max = std::numeric_limits<Scalar>::infinity();   ///< upper bound of (16)/(35), CA only (+inf: none)
  /// Which effort constraint CA enforces (default: the paper's eq. (35)).
  EffortBound effort_bound = EffortBound::control_points;
  /// Fix the last control points to the steady state r̃ and ũ of eq. (21), so
  /// r_t and û_t end exactly there (the clamped spline ends at its last point).
  bool pin_final = true;
  /// |W_ry(0)| below this times ‖C‖‖A⁻¹B‖ counts as a zero at s = 0 (A2).
  Scalar dc_gain_tolerance = Scalar(1e-10);
  /// How CA factors DᵀD (both give the same solution to rounding; staged is faster for large ℓ).
  PseudoFactorization factorization = PseudoFactorization::automatic;
  opt::BoxLsqSettings<Scalar> box;         ///< settings of the box-constrained solver (EffortBound::control_points)
  opt::LinearIneqSettings<Scalar> ineq;    ///< settings of the inequality-constrained solver (EffortBound::samples)
};

/// Which of the paper's two approaches.
enum class Approach { unconstrained, constrained };

/// How PseudoInverter::solve ended.
enum class PseudoStatus {
  solved,          ///< the least-squares problem was solved to optimality (KKT within tolerance)
  /// The box / inequality solver stopped short of optimal (its own status and message
  /// in box / ineq); the control points are feasible but not certified optimal.
  solver_limited,
  /// The steady state ũ = W_ru(0) ỹ_d of eq. (21) violates the CA bounds: no
  /// transition can end there; nothing else is computed (message says what to change).
  infeasible,
};

/// "solved", "solver_limited" or "infeasible".
inline const char* to_string(PseudoStatus s) {
  switch (s) {
    case PseudoStatus::solved: return "solved";
    case PseudoStatus::solver_limited: return "solver_limited";
    case PseudoStatus::infeasible: return "infeasible";
  }
  return "unknown";
}

/// One solved transition.
template <class Scalar = double>
struct PseudoSolution {
  using Status = PseudoStatus;
  Status status = Status::solved;  ///< how the solve ended
  std::string message;             ///< empty when solved; otherwise what limited it and what to do
  /// True when status is solved.
  bool ok() const { return status == Status::solved; }
  Approach approach = Approach::constrained;
  Vector<Scalar> c_r;              ///< control points of r_t (ℓ)
  Vector<Scalar> c_u;              ///< control points of û_t (ℓ; empty for UA)
  traj::BSpline<Scalar> r_t;       ///< reference on [0, t_t] (eq. (29))
  traj::BSpline<Scalar> u_hat;     ///< û_t on [0, t_t] (eq. (30)); default-constructed for UA
  Scalar r_ss = 0;                 ///< r̃ = W_ry(0)⁻¹ ỹ_d, applied after t_t
  Scalar u_ss = 0;                 ///< ũ = W_ru(0) r̃ (eq. (21))
  Scalar cost = 0;                 ///< sampled cost ‖Q^{1/2} e‖² t_s' of the approach (≈ (23))
  Scalar tracking_cost = 0;        ///< its Q1 part, Σ Q1 e1(t_k)² t_s'
  EffortBound effort_bound = EffortBound::control_points;  ///< the CA constraint that was enforced
  opt::BoxLsqResult<Scalar> box;   ///< status, iterations, KKT residual, wall time (UA, CA with control_points)
  opt::LinearIneqResult<Scalar> ineq;  ///< status, iterations, KKT figures (CA with EffortBound::samples)
  /// max_k |u(t_k)| of the actual input at the samples (from the responses in D).
  Scalar max_abs_u = 0;
  /// max_k of the amount u(t_k) leaves [u_min, u_max] (0 when inside; bounds of the settings).
  Scalar u_violation = 0;
  /// max |û(t)| (= max |c_u| by the convex hull; 0 for UA).
  Scalar max_abs_uhat = 0;
  /// the amount the control points of û leave [u_min, u_max] (0 inside; 0 for UA).
  Scalar uhat_violation = 0;
  double rhs_wall_time_s = 0;      ///< time to build b and Dᵀb
  double solve_wall_time_s = 0;    ///< time of the least-squares solve
  int iterations = 0;              ///< active-set changes of the least-squares solve (box or ineq)
  double wall_time_s = 0;          ///< wall time of solve() (b, Dᵀb and the least squares)

  /// r(t) for t ≥ 0 as a piecewise polynomial: the spline on [0, t_t], r̃ after.
  lti::PiecewisePolynomial<Scalar> reference() const {
    const auto& basis = r_t.basis();
    const int d = basis.degree(), ell = basis.size();
    std::vector<Scalar> br;
    std::vector<Matrix<Scalar>> co;
    for (int mu = d; mu < ell; ++mu) {
      if (!(basis.knots()(mu + 1) > basis.knots()(mu))) continue;
      Vector<Scalar> c = Vector<Scalar>::Zero(d + 1);
      for (int i = mu - d; i <= mu; ++i) c += c_r(i) * basis.piece(i, mu);
      br.push_back(basis.knots()(mu));
      co.emplace_back(Matrix<Scalar>(c));
    }
    br.push_back(basis.t_end());
    co.emplace_back(Matrix<Scalar>::Constant(1, 1, r_ss));
    return lti::PiecewisePolynomial<Scalar>(std::move(br), std::move(co));
  }
};

/// The pseudo-inversion of one closed loop Σ_fc with its effort map: builds the
/// design matrices of UA and CA once (they do not depend on y_d or x(0)), then
/// solves transitions. Invariant: the closed loop is asymptotically stable (A1)
/// and W_ry(0) ≠ 0 (A2).
template <class Scalar = double>
class PseudoInverter {
 public:
  /// closed_loop: ẋ = A x + B r with two outputs, row 0 the controlled output
  /// y = C x (eq. (15)), row 1 the control effort u = F x; no feedthrough.
  /// Throws DimensionError (shapes), NotApplicable (A1, A2, feedthrough),
  /// InvalidArgument (settings).
  PseudoInverter(lti::StateSpace<Scalar> closed_loop, PseudoSettings<Scalar> settings);

  /// The settings in use.
  const PseudoSettings<Scalar>& settings() const { return s_; }
  /// The closed loop.
  const lti::StateSpace<Scalar>& closed_loop() const { return sys_; }
  /// The B-spline basis shared by r_t and û_t.
  const traj::BSplineBasis<Scalar>& basis() const { return basis_; }
  /// Sample times t_k = k t_s', k = 0..N.
  const Vector<Scalar>& sample_times() const { return times_; }
  /// W_ry(0) (1 with an internal model of constants).
  Scalar dc_gain_y() const { return wry0_; }
  /// W_ru(0).
  Scalar dc_gain_u() const { return wru0_; }
  /// Fine-grid refinement q: the responses were computed on steps t_s'/q.
  int fine_factor() const { return q_; }
  /// Wall time of building D and its Gram matrix (the constructor).
  double design_wall_time_s() const { return design_wall_time_s_; }

  /// The weighted design matrix D of eq. (33) (CA: 2(N+1) × 2ℓ; UA: (N+1) × ℓ),
  /// formed densely on request (for inspection and comparison; the solves use
  /// its structure through design_apply / design_apply_transpose instead).
  Matrix<Scalar> design_matrix(Approach a) const;
  /// D f for the design matrix of approach a (f: ℓ or 2ℓ control points), by a
  /// forward recursion: O(m n + ℓ n²) plus the explicit parts of the columns.
  Vector<Scalar> design_apply(Approach a, const Vector<Scalar>& f) const;
  /// Dᵀ v for the design matrix of approach a, by the adjoint recursion (same cost).
  Vector<Scalar> design_apply_transpose(Approach a, const Vector<Scalar>& v) const;
  /// The residual operator of min ‖D f − b‖² for approach a (see opt::LsqResidual);
  /// holds a copy of b and a reference to this inverter.
  opt::LsqResidual<Scalar> residual(Approach a, Vector<Scalar> b) const;
  /// The CA box solver (reference control points eliminated by a Schur complement;
  /// built from SchurOperators, its gram() empty, with the staged factorization).
  const opt::BoxLsqSchur<Scalar>& ca_solver() const { return *schur_; }
  /// DᵀD of design_matrix(a) (CA: the one the dense factorization uses; staged and UA: computed on request).
  Matrix<Scalar> gram(Approach a) const;
  /// The sampled responses y(t_k) = R_y c_r and u(t_k) = R_u c_r to the reference with
  /// control points c_r (ℓ), from rest, unweighted (the forward recursion of D's structure).
  void responses(const Vector<Scalar>& c_r, Vector<Scalar>& y, Vector<Scalar>& u) const {
    ::flexinv::detail::require_size("c_r", c_r.size(), s_.control_points, "one entry per control point of r_t");
    resp_.apply(c_r, y, u);
  }
  /// Row k of R_y (output 0) or R_u (output 1), unweighted: every basis function's response at t_k.
  Vector<Scalar> response_row(int output, Eigen::Index k) const {
    ::flexinv::detail::require(output == 0 || output == 1, "response_row: output must be 0 (y) or 1 (u) (got ",
                               output, ")");
    ::flexinv::detail::require(k >= 0 && k < times_.size(), "response_row: sample k must be in [0, ", times_.size(),
                               ") (got ", k, ")");
    return resp_.row(output, k);
  }

  /// The weighted observation vector b of eq. (34) for y_d and x(0) = x0 (empty: 0).
  Vector<Scalar> rhs(Approach a, const std::function<Scalar(Scalar)>& y_d, const Vector<Scalar>& x0 = {}) const;

  /// Solves one transition: y_d on [0, transition_time] (t_s of eq. (18)) reaching
  /// y_d_final, then constant; x(0) = x0 (empty: 0). Throws InvalidArgument when
  /// t_t ≤ transition_time or on non-finite input, DimensionError on sizes. When the
  /// steady state ũ = W_ru(0) ỹ_d of eq. (21) violates the CA bounds the status is
  /// infeasible (nothing else computed); a least-squares solve that ends short of
  /// optimal gives status solver_limited (see box / ineq).
  PseudoSolution<Scalar> solve(Approach a, const std::function<Scalar(Scalar)>& y_d, Scalar y_d_final,
                               Scalar transition_time, const Vector<Scalar>& x0 = {},
                               const opt::BoxLsqWarmStart<Scalar>& warm = {}) const;

 private:
  using Index = Eigen::Index;

  /// CA with EffortBound::samples: min ‖D f − b‖² (G = DᵀD, g = Dᵀb) subject to
  /// lo ≤ f ≤ hi on the control points of û (eq. (35)) and u_min ≤ u(t_k) ≤ u_max,
  /// u = R_u c_r + fu, at every sample. Pinned control points are eliminated;
  /// the sample rows come from D's structure (values by the forward recursion,
  /// single rows by SplineResponses::row).
  opt::LinearIneqResult<Scalar> solve_samples(const Vector<Scalar>& g, const Vector<Scalar>& lo,
                                              const Vector<Scalar>& hi, const Vector<Scalar>& fu) const;

  void validate();

  void build();
  Matrix<Scalar> ca_gram() const;  ///< DᵀD of the CA design matrix from the structure

  lti::StateSpace<Scalar> sys_;
  PseudoSettings<Scalar> s_;
  traj::BSplineBasis<Scalar> basis_;
  Vector<Scalar> times_;
  Index N_ = 0;
  int q_ = 1;
  Scalar wry0_ = 1, wru0_ = 0;
  Scalar w1_ = 1, w2_ = 1;                           ///< sqrt(Q1 t_s'), sqrt(Q2 t_s') of eq. (33)
  Vector<Scalar> sc_;                                ///< balancing: x' = diag(sc)⁻¹ x
  detail::SplineResponses<Scalar> resp_;             ///< closed-loop responses to the basis (y and u rows)
  detail::SampledBasis<Scalar> bu_;                  ///< the basis at the samples (û block)
  std::optional<opt::BoxLsqSchur<Scalar>> schur_;  ///< CA normal equations with c_r eliminated
  double design_wall_time_s_ = 0;
};

template <class Scalar>
PseudoInverter<Scalar>::PseudoInverter(lti::StateSpace<Scalar> closed_loop, PseudoSettings<Scalar> settings)
    : sys_(std::move(closed_loop)), s_(std::move(settings)) {
  const auto t0 = std::chrono::steady_clock::now();
  validate();
  build();
  design_wall_time_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class Scalar>
Matrix<Scalar> PseudoInverter<Scalar>::design_matrix(Approach a) const {
  const Index m = times_.size();
  const int ell = s_.control_points;
  const Matrix<Scalar> Ry = resp_.dense(0);
  if (a == Approach::unconstrained) return w1_ * Ry;
  Matrix<Scalar> D(2 * m, 2 * ell);
  D.topLeftCorner(m, ell) = w1_ * Ry;
  D.topRightCorner(m, ell).setZero();
  D.bottomLeftCorner(m, ell) = w2_ * resp_.dense(1);
  D.bottomRightCorner(m, ell) = -w2_ * bu_.dense();
  return D;
}

template <class Scalar>
Vector<Scalar> PseudoInverter<Scalar>::design_apply(Approach a, const Vector<Scalar>& f) const {
  const Index m = times_.size();
  const int ell = s_.control_points;
  ::flexinv::detail::require_size("f", f.size(), a == Approach::constrained ? 2 * ell : ell,
                                  "control points of r_t (and of u^ for CA)");
  Vector<Scalar> y, u;
  resp_.apply(f.head(ell), y, u);
  if (a == Approach::unconstrained) return w1_ * y;
  Vector<Scalar> out(2 * m);
  out.head(m) = w1_ * y;
  out.tail(m) = w2_ * (u - bu_.apply(f.tail(ell)));
  return out;
}

template <class Scalar>
Vector<Scalar> PseudoInverter<Scalar>::design_apply_transpose(Approach a, const Vector<Scalar>& v) const {
  const Index m = times_.size();
  const int ell = s_.control_points;
  ::flexinv::detail::require_size("v", v.size(), a == Approach::constrained ? 2 * m : m, "one entry per row of D");
  if (a == Approach::unconstrained) return resp_.apply_transpose(v, Vector<Scalar>::Zero(m), w1_, Scalar(0));
  Vector<Scalar> out(2 * ell);
  out.head(ell) = resp_.apply_transpose(v.head(m), v.tail(m), w1_, w2_);
  out.tail(ell) = -w2_ * bu_.apply_transpose(v.tail(m));
  return out;
}

template <class Scalar>
opt::LsqResidual<Scalar> PseudoInverter<Scalar>::residual(Approach a, Vector<Scalar> b) const {
  return [this, a, b = std::move(b)](const Vector<Scalar>& f, Vector<Scalar>& h) {
    const Vector<Scalar> r = b - design_apply(a, f);
    h = design_apply_transpose(a, r);
    return r.squaredNorm();
  };
}

template <class Scalar>
Matrix<Scalar> PseudoInverter<Scalar>::gram(Approach a) const {
  if (a == Approach::unconstrained) return resp_.gram(w1_ * w1_, Scalar(0));
  return schur_->gram().size() > 0 ? schur_->gram() : ca_gram();
}

template <class Scalar>
Vector<Scalar> PseudoInverter<Scalar>::rhs(Approach a, const std::function<Scalar(Scalar)>& y_d, const Vector<Scalar>& x0) const {
  const Index m = times_.size();
  Vector<Scalar> x = x0.size() == 0 ? Vector<Scalar>::Zero(sys_.states()) : x0;
  ::flexinv::detail::require_size("x0", x.size(), sys_.states(), "one entry per closed-loop state, or empty");
  ::flexinv::detail::require_all_finite("x0", x);
  Vector<Scalar> b(a == Approach::constrained ? 2 * m : m);
  Vector<Scalar> fy = Vector<Scalar>::Zero(m), fu = Vector<Scalar>::Zero(m);
  if (x0.size() > 0 && !x.isZero(0)) resp_.free_response(sc_.cwiseInverse().asDiagonal() * x, fy, fu);
  for (Index k = 0; k < m; ++k) {
    const Scalar yd = y_d(times_(k));
    ::flexinv::detail::require(std::isfinite(yd), "y_d(", times_(k), ") is not finite (got ", yd, ")");
    b(k) = w1_ * (yd - fy(k));
  }
  if (a == Approach::constrained) b.tail(m) = -w2_ * fu;
  return b;
}

template <class Scalar>
PseudoSolution<Scalar> PseudoInverter<Scalar>::solve(Approach a, const std::function<Scalar(Scalar)>& y_d, Scalar y_d_final,
                             Scalar transition_time, const Vector<Scalar>& x0,
                             const opt::BoxLsqWarmStart<Scalar>& warm) const {
  const auto t_call = std::chrono::steady_clock::now();
  ::flexinv::detail::require_finite("y_d_final", y_d_final);
  ::flexinv::detail::require(std::isfinite(transition_time) && transition_time >= 0,
                             "transition_time (t_s of eq. (18)) must be finite and >= 0 (got ", transition_time, ")");
  ::flexinv::detail::require(s_.transient_time > transition_time, "transient_time t_t = ", s_.transient_time,
                             " must be > transition_time t_s = ", transition_time,
                             " (eq. (18)); take t_t several closed-loop time constants beyond t_s");
  PseudoSolution<Scalar> sol;
  sol.approach = a;
  sol.r_ss = y_d_final / wry0_;
  sol.u_ss = wru0_ * sol.r_ss;
  const int ell = s_.control_points;
  if (a == Approach::constrained && !(sol.u_ss >= s_.u_min && sol.u_ss <= s_.u_max)) {
    const Scalar um = std::min(std::abs(s_.u_min), std::abs(s_.u_max));
    sol.status = PseudoStatus::infeasible;
    sol.message = ::flexinv::detail::message(
        "the steady state u~ = W_ru(0) y~_d = ", sol.u_ss, " violates the bounds [", s_.u_min, ", ", s_.u_max,
        "] (eq. (21)); choose |y~_d| <= u_m / |W_ru(0)| = ", um / std::abs(wru0_), " or widen the bounds");
    sol.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_call).count();
    return sol;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Vector<Scalar> b = rhs(a, y_d, x0);
  const Vector<Scalar> g = design_apply_transpose(a, b);
  const auto t1 = std::chrono::steady_clock::now();
  sol.rhs_wall_time_s = std::chrono::duration<double>(t1 - t0).count();

  const Index nv = g.size();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  Vector<Scalar> lo = Vector<Scalar>::Constant(nv, -inf), hi = Vector<Scalar>::Constant(nv, inf);
  if (a == Approach::constrained) {
    lo.tail(ell).setConstant(s_.u_min);
    hi.tail(ell).setConstant(s_.u_max);
  }
  if (s_.pin_final) {
    lo(ell - 1) = hi(ell - 1) = sol.r_ss;
    if (a == Approach::constrained) lo(nv - 1) = hi(nv - 1) = sol.u_ss;
  }
  Vector<Scalar> e;  // residual b − D f at the solution
  Vector<Scalar> fu;  // free response of u from x0 (empty: none)
  if (x0.size() > 0 && !x0.isZero(0)) {
    Vector<Scalar> fy;
    resp_.free_response(sc_.cwiseInverse().asDiagonal() * x0, fy, fu);
  }
  sol.effort_bound = s_.effort_bound;
  if (a == Approach::constrained && s_.effort_bound == EffortBound::samples) {
    sol.ineq = solve_samples(g, lo, hi, fu);
    sol.box.x = sol.ineq.x;
    sol.box.status = sol.ineq.status == opt::LinearIneqStatus::optimal ? opt::BoxLsqStatus::optimal
                                                                        : opt::BoxLsqStatus::max_iterations;
    sol.box.iterations = sol.ineq.iterations;
    sol.box.wall_time_s = sol.ineq.wall_time_s;
  } else if (a == Approach::constrained) {
    // the reference's control points are unbounded: eliminated once (Schur complement);
    // refinement and objective on D itself through its structure
    sol.box = schur_->solve(g, b.squaredNorm(), lo, hi, s_.box, warm,
                            [&](const Vector<Scalar>& f, Vector<Scalar>& h) {
                              e = b - design_apply(a, f);
                              h = design_apply_transpose(a, e);
                              return e.squaredNorm();
                            });
  } else {
    // UA is eq. (6): D is too ill-conditioned for the normal equations
    // (cond(D) ~ 1e7 on the paper's loop), so use a pivoted QR of D itself.
    const Matrix<Scalar> D = design_matrix(a);
    const Index nf = s_.pin_final ? nv - 1 : nv;
    Vector<Scalar> rhs_ua = b;
    if (s_.pin_final) rhs_ua -= D.col(nv - 1) * sol.r_ss;
    Eigen::ColPivHouseholderQR<Matrix<Scalar>> qr(D.leftCols(nf));
    ::flexinv::detail::require(qr.rank() == nf, "the UA design matrix is rank deficient (rank ", qr.rank(),
                               " of ", nf, "); use fewer control points or a longer t_t");
    sol.box.x.resize(nv);
    sol.box.x.head(nf) = qr.solve(rhs_ua);
    if (s_.pin_final) sol.box.x(nv - 1) = sol.r_ss;
    sol.box.state.assign(static_cast<size_t>(nv), opt::BoundState::free);
    if (s_.pin_final) sol.box.state.back() = opt::BoundState::lower;
    e = b - D * sol.box.x;
    const Vector<Scalar> w = D.leftCols(nf).transpose() * e;
    sol.box.kkt_residual = w.cwiseAbs().maxCoeff();
    sol.box.objective = e.squaredNorm();
    sol.box.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  sol.solve_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  sol.c_r = sol.box.x.head(ell);
  sol.r_t = traj::BSpline<Scalar>::scalar(basis_, sol.c_r);
  if (a == Approach::constrained) {
    sol.c_u = sol.box.x.tail(ell);
    sol.u_hat = traj::BSpline<Scalar>::scalar(basis_, sol.c_u);
  }
  if (e.size() != b.size()) e = b - design_apply(a, sol.box.x);
  sol.cost = e.squaredNorm();
  sol.tracking_cost = e.head(times_.size()).squaredNorm();
  // the actual input at the samples, and how far each formulation's effort leaves the box
  Vector<Scalar> yk, uk;
  resp_.apply(sol.c_r, yk, uk);
  if (fu.size() > 0) uk += fu;
  sol.max_abs_u = uk.cwiseAbs().maxCoeff();
  sol.u_violation = std::max({Scalar(0), uk.maxCoeff() - s_.u_max, s_.u_min - uk.minCoeff()});
  if (sol.c_u.size() > 0) {
    sol.max_abs_uhat = sol.c_u.cwiseAbs().maxCoeff();
    sol.uhat_violation = std::max({Scalar(0), sol.c_u.maxCoeff() - s_.u_max, s_.u_min - sol.c_u.minCoeff()});
  }
  const bool samples = a == Approach::constrained && s_.effort_bound == EffortBound::samples;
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
opt::LinearIneqResult<Scalar> PseudoInverter<Scalar>::solve_samples(const Vector<Scalar>& g, const Vector<Scalar>& lo,
                                            const Vector<Scalar>& hi, const Vector<Scalar>& fu) const {
  const int ell = s_.control_points;
  const Index m = times_.size(), nv = 2 * ell;
  std::vector<Index> freev, pinned;
  for (Index j = 0; j < nv; ++j) (lo(j) == hi(j) ? pinned : freev).push_back(j);
  const Index nf = static_cast<Index>(freev.size());
  const Matrix<Scalar> G = gram(Approach::constrained);
  Vector<Scalar> fpin = Vector<Scalar>::Zero(nv);
  for (Index j : pinned) fpin(j) = lo(j);
  Matrix<Scalar> Gr(nf, nf);
  Vector<Scalar> gr(nf);
  const Vector<Scalar> Gp = G * fpin;
  for (Index a = 0; a < nf; ++a) {
    gr(a) = g(freev[a]) - Gp(freev[a]);
    for (Index c = 0; c < nf; ++c) Gr(a, c) = G(freev[a], freev[c]);
  }
  // rows: u(t_k), k < m, then the free control points of û (those with finite bounds)
  std::vector<Index> uhat_rows;  // position in freev of each bounded û unknown
  for (Index a = 0; a < nf; ++a)
    if (freev[a] >= ell && (std::isfinite(lo(freev[a])) || std::isfinite(hi(freev[a])))) uhat_rows.push_back(a);
  Vector<Scalar> y0, u0;
  resp_.apply(fpin.head(ell), y0, u0);  // u of the pinned part
  if (fu.size() > 0) u0 += fu;
  opt::LinearConstraints<Scalar> con;
  con.rows = m + static_cast<Index>(uhat_rows.size());
  con.lower.resize(con.rows);
  con.upper.resize(con.rows);
  con.lower.head(m) = Vector<Scalar>::Constant(m, s_.u_min) - u0;
  con.upper.head(m) = Vector<Scalar>::Constant(m, s_.u_max) - u0;
  for (size_t r = 0; r < uhat_rows.size(); ++r) {
    con.lower(m + static_cast<Index>(r)) = lo(freev[uhat_rows[r]]);
    con.upper(m + static_cast<Index>(r)) = hi(freev[uhat_rows[r]]);
  }
  // column a of the reduced problem is c_r(freev[a]) when freev[a] < ell
  con.values = [&, this](const Vector<Scalar>& x, Vector<Scalar>& v) {
    Vector<Scalar> cr = Vector<Scalar>::Zero(ell), yy, uu;
    for (Index a = 0; a < nf; ++a)
      if (freev[a] < ell) cr(freev[a]) = x(a);
    resp_.apply(cr, yy, uu);
    v.resize(con.rows);
    v.head(m) = uu;
    for (size_t r = 0; r < uhat_rows.size(); ++r) v(m + static_cast<Index>(r)) = x(uhat_rows[r]);
  };
  con.row = [&, this](Index k, Vector<Scalar>& row) {
    row.setZero(nf);
    if (k < m) {
      const Vector<Scalar> full = resp_.row(1, k);
      for (Index a = 0; a < nf; ++a)
        if (freev[a] < ell) row(a) = full(freev[a]);
    } else {
      row(uhat_rows[static_cast<size_t>(k - m)]) = 1;
    }
  };
  opt::LinearIneqResult<Scalar> r = opt::lsq_linear_ineq<Scalar>(Gr, gr, con, s_.ineq);
  Vector<Scalar> f = fpin;
  for (Index a = 0; a < nf; ++a) f(freev[a]) = r.x(a);
  // The box of eq. (35) exactly: lsq_linear_ineq holds its rows within
  // feasibility_tolerance (1e-12 relative), so a control point of û at its bound
  // may sit that far outside; these rows are simple bounds, so project onto them
  // (a move of at most that tolerance; the status and figures stay the solver's).
  for (Index j = ell; j < nv; ++j) f(j) = std::min(std::max(f(j), lo(j)), hi(j));
  r.x = std::move(f);
  return r;
}

template <class Scalar>
void PseudoInverter<Scalar>::validate() {
  sys_.validate();
  ::flexinv::detail::require_size("closed_loop inputs", sys_.inputs(), 1, "one reference input r");
  ::flexinv::detail::require_size("closed_loop outputs", sys_.outputs(), 2,
                                  "row 0 the output y = C x, row 1 the effort u = F x");
  ::flexinv::detail::require<NotApplicable>(sys_.D.isZero(0), "closed_loop has a direct feedthrough D = ",
                                            sys_.D.transpose(), "; eqs. (14)-(15) have none");
  // the problem-dependent settings have no default (0 = unset)
  ::flexinv::detail::require(s_.control_points != 0, "PseudoSettings::control_points (l, the number of control "
                             "points of r_t and u^_t) is required and was not set; choose it so that the knot "
                             "spacing t_t / (l - d) resolves the fastest closed-loop mode you want to use");
  ::flexinv::detail::require(s_.transient_time != 0, "PseudoSettings::transient_time (t_t, eq. (18)) is required "
                             "and was not set; take t_t several closed-loop time constants beyond the "
                             "transition time t_s");
  ::flexinv::detail::require(s_.sample_step != 0, "PseudoSettings::sample_step (t_s', eqs. (8)-(13)) is required "
                             "and was not set; take it well below the fastest closed-loop time constant, "
                             "with t_t / t_s' an integer");
  ::flexinv::detail::require(s_.degree >= 0, "degree must be >= 0 (got ", s_.degree, ")");
  ::flexinv::detail::require(s_.control_points >= s_.degree + 1 + (s_.pin_final ? 1 : 0),
                             "control_points must be >= degree + ", 1 + (s_.pin_final ? 1 : 0), " = ",
                             s_.degree + 1 + (s_.pin_final ? 1 : 0), " (got ", s_.control_points,
                             "); use more control points or a lower degree");
  ::flexinv::detail::require_positive("transient_time", s_.transient_time);
  ::flexinv::detail::require_positive("sample_step", s_.sample_step);
  ::flexinv::detail::require_positive("q1", s_.q1);
  ::flexinv::detail::require_positive("q2", s_.q2);
  ::flexinv::detail::require(!(s_.u_min > s_.u_max), "u_min must be <= u_max (got u_min = ", s_.u_min,
                             ", u_max = ", s_.u_max, ")");
  const Scalar ratio = s_.transient_time / s_.sample_step;
  N_ = static_cast<Index>(std::llround(ratio));
  ::flexinv::detail::require(N_ >= 1 && std::abs(ratio - Scalar(N_)) <= Scalar(1e-9) * ratio,
                             "transient_time / sample_step must be an integer (got ", ratio,
                             "); adjust t_t or t_s'");
  // A1: asymptotic stability.
  Eigen::EigenSolver<Matrix<Scalar>> es(sys_.A, false);
  for (Index i = 0; i < es.eigenvalues().size(); ++i) {
    const auto lam = es.eigenvalues()(i);
    if (!(lam.real() < 0))
      throw NotApplicable(::flexinv::detail::message(
          "closed loop is not asymptotically stable: eigenvalue ", lam.real(), (lam.imag() >= 0 ? "+" : ""),
          lam.imag(), "i has real part >= 0 (assumption A1 of Jetto, Orsini & Romagnoli); "
          "redesign the stabilizing controller"));
  }
  // A2: no zero of W_ry at s = 0; dc gains W(0) = -C A^-1 B.
  const Matrix<Scalar> AinvB = sys_.A.partialPivLu().solve(sys_.B);
  wry0_ = -(sys_.C.row(0) * AinvB)(0, 0);
  wru0_ = -(sys_.C.row(1) * AinvB)(0, 0);
  const Scalar scale = sys_.C.row(0).norm() * AinvB.norm();
  if (!(std::abs(wry0_) > s_.dc_gain_tolerance * scale))
    throw NotApplicable(::flexinv::detail::message(
        "W_ry(0) = ", wry0_, ": the closed loop has a transmission zero at s = 0 (assumption A2 of "
        "Jetto, Orsini & Romagnoli), so no constant reference reaches y~_d; add an internal model or "
        "change the controller"));
}

template <class Scalar>
void PseudoInverter<Scalar>::build() {
  const int ell = s_.control_points, d = s_.degree;
  const Index m = N_ + 1;
  // Work in balanced coordinates x' = diag(sc)⁻¹ x (outputs unchanged).
  sc_ = lti::balancing_scaling<Scalar>(sys_.A);
  const Matrix<Scalar> Ab = sc_.cwiseInverse().asDiagonal() * sys_.A * sc_.asDiagonal();
  const Matrix<Scalar> Bb = sc_.cwiseInverse().asDiagonal() * sys_.B;
  const Matrix<Scalar> Cb = sys_.C * sc_.asDiagonal();
  basis_ = traj::BSplineBasis<Scalar>::clamped_uniform(ell, d, Scalar(0), s_.transient_time);
  times_.resize(m);
  for (Index k = 0; k < m; ++k) times_(k) = s_.sample_step * Scalar(k);
  resp_ = detail::SplineResponses<Scalar>(Ab, Bb, Cb, basis_, N_, s_.sample_step);
  q_ = static_cast<int>(resp_.fine_factor());
  bu_ = detail::SampledBasis<Scalar>(basis_, times_);
  w1_ = std::sqrt(s_.q1 * s_.sample_step);
  w2_ = std::sqrt(s_.q2 * s_.sample_step);
  std::vector<char> always_free(static_cast<size_t>(2 * ell), 0);
  for (int i = 0; i < (s_.pin_final ? ell - 1 : ell); ++i) always_free[static_cast<size_t>(i)] = 1;
  const bool staged = s_.factorization == PseudoFactorization::staged ||
                      (s_.factorization == PseudoFactorization::automatic && ell >= 160);
  if (!staged) {
    schur_.emplace(ca_gram(), always_free, s_.box.rank_tolerance);
    return;
  }
  // G is neither formed nor factored densely: the time-staged sweeps
  // (detail/pseudo_stages.hpp) give G⁻¹, S⁻¹ = (G⁻¹)_BB in O(ℓ² n) and the free
  // blocks' factors, on D's rows (square-root form). Windows of about 6 knot
  // spans (6 new control points of each kind per stage: the fastest of 4-16
  // spans at l = 120 and 480 in BM_PipelineFactorization).
  std::vector<detail::StagedColumn<Scalar>> cols;
  resp_.staged_columns(w1_, w2_, cols);
  bu_.staged_columns(-w2_, cols);
  const Scalar span_samples = s_.transient_time / Scalar(ell - d) / s_.sample_step;
  const Index window = std::max<Index>(8, static_cast<Index>(std::ceil(6 * span_samples)));
  using Staged = detail::StagedNormalEquations<Scalar>;
  auto sne = std::make_shared<const Staged>(resp_.phi(), resp_.output_map(w1_, w2_), std::move(cols), m, window);
  const Scalar tol = s_.box.rank_tolerance;
  opt::SchurOperators<Scalar> ops;
  ops.gram_diagonal = sne->gram_diagonal();
  const auto full = std::make_shared<const typename Staged::Factor>(
      sne->factor(std::vector<char>(static_cast<size_t>(2 * ell), 1), ops.gram_diagonal, tol));
  if (const auto& st = full->status(); !st.ok)
    throw InvalidArgument(::flexinv::detail::message(
        "D is rank deficient: the pivot of D^T D at unknown ", st.unknown, " is ", st.ratio,
        " of its diagonal, below rank_tolerance = ", tol,
        ": the least-squares solution is not unique; use fewer control points or a longer transient_time"));
  std::vector<char> bounded(static_cast<size_t>(2 * ell));
  for (size_t j = 0; j < bounded.size(); ++j) bounded[j] = always_free[j] ? 0 : 1;
  ops.Sinv = sne->covariance(*full, bounded);
  ops.solve = [sne, full](const Vector<Scalar>& h) { return sne->solve(*full, h); };
  ops.multiply = [sne](const Vector<Scalar>& v) { return sne->apply_transpose(sne->apply(v)); };
  ops.factor_free = [sne, diag = ops.gram_diagonal, tol](const std::vector<char>& fixed)
      -> std::function<Vector<Scalar>(const Vector<Scalar>&)> {
    std::vector<char> active(fixed.size());
    for (size_t j = 0; j < fixed.size(); ++j) active[j] = fixed[j] ? 0 : 1;
    auto f = std::make_shared<const typename Staged::Factor>(sne->factor(active, diag, tol));
    if (!f->status().ok) return {};
    return [sne, f](const Vector<Scalar>& h) { return sne->solve(*f, h); };
  };
  schur_.emplace(2 * ell, always_free, std::move(ops), tol);
}

template <class Scalar>
Matrix<Scalar> PseudoInverter<Scalar>::ca_gram() const {
  // G_CA = [w1² RyᵀRy + w2² RuᵀRu, −w2² RuᵀBu; ·, w2² BuᵀBu] from the structure
  // (each block written in place: no ℓ × ℓ temporaries)
  const int ell = s_.control_points;
  Matrix<Scalar> G(2 * ell, 2 * ell);
  resp_.gram_into(w1_ * w1_, w2_ * w2_, G.topLeftCorner(ell, ell));
  resp_.cross_u_into(bu_, G.topRightCorner(ell, ell));
  G.topRightCorner(ell, ell) *= -(w2_ * w2_);
  G.bottomLeftCorner(ell, ell) = G.topRightCorner(ell, ell).transpose();
  bu_.gram_into(G.bottomRightCorner(ell, ell));
  G.bottomRightCorner(ell, ell) *= w2_ * w2_;
  return G;
}

/// The closed loop driven by a solution's r(t), evaluated exactly on a grid.
template <class Scalar = double>
struct PseudoTrace {
  Vector<Scalar> times;  ///< the grid
  Vector<Scalar> r;      ///< reference r(t)
  Vector<Scalar> y;      ///< actual output y(t)
  Vector<Scalar> u;      ///< actual effort u(t)
  Vector<Scalar> u_hat;  ///< û(t) (zeros for UA)
  Vector<Scalar> x_end;  ///< closed-loop state at the last time
};

/// Simulates closed_loop (outputs y, u) under sol.reference() from x(0) = x0
/// at `times` with the exact piecewise-polynomial response of the lti core, in
/// balanced coordinates. A path independent of the design matrix.
template <class Scalar = double>
PseudoTrace<Scalar> simulate(const lti::StateSpace<Scalar>& closed_loop, const PseudoSolution<Scalar>& sol,
                             const Vector<Scalar>& times, const Vector<Scalar>& x0 = {}) {
  const Vector<Scalar> sc = lti::balancing_scaling<Scalar>(closed_loop.A);
  const lti::StateSpace<Scalar> bal(sc.cwiseInverse().asDiagonal() * closed_loop.A * sc.asDiagonal(),
                                    sc.cwiseInverse().asDiagonal() * closed_loop.B, closed_loop.C * sc.asDiagonal(),
                                    closed_loop.D);
  Vector<Scalar> xb;
  if (x0.size() > 0) xb = sc.cwiseInverse().asDiagonal() * x0;
  lti::ForcedResponder<Scalar> fr(bal);
  const auto ref = sol.reference();
  const auto resp = fr(ref, xb, Scalar(0), times);
  PseudoTrace<Scalar> tr;
  tr.times = times;
  tr.y = resp.y.row(0).transpose();
  tr.u = resp.y.row(1).transpose();
  if (times.size() > 0) tr.x_end = sc.asDiagonal() * resp.x.col(times.size() - 1);
  tr.r.resize(times.size());
  tr.u_hat = Vector<Scalar>::Zero(times.size());
  const bool has_uhat = sol.c_u.size() > 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    tr.r(k) = ref.value(times(k), 0);
    if (has_uhat) tr.u_hat(k) = times(k) <= sol.u_hat.basis().t_end() ? sol.u_hat(times(k))(0) : sol.u_ss;
  }
  return tr;
}

// The double instantiations are compiled once, in src/inversion/pseudo.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template class PseudoInverter<double>;
extern template PseudoTrace<double> simulate<double>(const lti::StateSpace<double>&, const PseudoSolution<double>&,
                                                      const Vector<double>&, const Vector<double>&);

}  // namespace flexinv::inversion
