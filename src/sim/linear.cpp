// Exact-response simulations of the linearized model (cross-checks of the
// CVODE simulations in simulate.cpp) through lti::forced_response.

#include "flexinv/sim/linear.hpp"

// GCC 12 reports a false -Wuse-after-free inside Eigen's aligned_free when it
// inlines lti::PiecewisePolynomial::local_derivative (`acc = acc * tau + ...`)
// here; the code is correct. Silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include "flexinv/error.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <chrono>
#include <cmath>
#include <vector>

namespace flexinv::sim {

namespace {

using flexinv::detail::message;
using flexinv::detail::require;

VectorXd eval(const Signal& s, double t, Eigen::Index size, const char* name) {
  VectorXd v = s(t);
  if (v.size() != size)
    throw DimensionError(message("sim::simulate_linear: signal ", name, "(t = ", t, ") has size ",
                                 v.size(), ", expected ", size));
  return v;
}

MatrixXd measure_matrix(const LinearModel& lin, JointMeasure measure) {
  const int N = lin.joints, n = lin.dofs();
  if (measure == JointMeasure::coordinates) {
    MatrixXd H = MatrixXd::Zero(N, n);
    H.leftCols(N).setIdentity();
    return H;
  }
  require<NotApplicable>(lin.inputs() == N,
                         "JointMeasure::collocated needs one torque per joint (inputs() = ",
                         lin.inputs(), ", joints = ", N, "); use JointMeasure::coordinates");
  return lin.G.transpose();
}

void validate_state(const LinearModel& lin, const InitialState& x0, const VectorXd& times,
                    const char* where) {
  require<DimensionError>(x0.q.size() == lin.dofs() && x0.qdot.size() == lin.dofs(), where,
                          ": initial q and qdot must have dofs() = ", lin.dofs(),
                          " entries (got ", x0.q.size(), " and ", x0.qdot.size(), ")");
  flexinv::detail::require_all_finite("initial q", x0.q);
  flexinv::detail::require_all_finite("initial qdot", x0.qdot);
  detail::validate_time_grid(where, times, x0.t0);
}

// A = [0 I; −M⁻¹K −M⁻¹D], Bu = [0; M⁻¹G] for x = (Δq, q̇).
void first_order(const LinearModel& lin, MatrixXd& A, MatrixXd& Bu) {
  const int n = lin.dofs();
  Eigen::LDLT<MatrixXd> ldlt(lin.M);
  A = MatrixXd::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -ldlt.solve(lin.K);
  A.bottomRightCorner(n, n) = -ldlt.solve(lin.D);
  Bu = MatrixXd::Zero(2 * n, lin.inputs());
  Bu.bottomRows(n) = ldlt.solve(lin.G);
}

Trajectory finish(const LinearModel& lin, const VectorXd& times, MatrixXd q, MatrixXd qd,
                  MatrixXd u, std::chrono::steady_clock::time_point start) {
  Trajectory tr;
  tr.t = times;
  tr.y = lin.Phi * q;
  tr.q = std::move(q);
  tr.qdot = std::move(qd);
  tr.u = std::move(u);
  tr.stats.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return tr;
}

}  // namespace

void LinearModel::validate() const {
  const int n = dofs();
  require<DimensionError>(M.rows() == M.cols() && n > 0, "LinearModel: M must be square and non-empty (got ",
                          M.rows(), "x", M.cols(), ")");
  require<DimensionError>(D.rows() == n && D.cols() == n && K.rows() == n && K.cols() == n,
                          "LinearModel: D and K must be ", n, "x", n);
  require<DimensionError>(G.rows() == n, "LinearModel: G must have ", n, " rows (got ", G.rows(), ")");
  require<DimensionError>(Phi.cols() == n, "LinearModel: Phi must have ", n, " columns (got ",
                          Phi.cols(), ")");
  require<DimensionError>(q0.size() == n && u0.size() == G.cols(), "LinearModel: q0 and u0 must have ",
                          n, " and ", G.cols(), " entries (got ", q0.size(), " and ", u0.size(), ")");
  require<DimensionError>(joints >= 0 && joints <= n, "LinearModel: joints must be in [0, ", n,
                          "] (got ", joints, ")");
  flexinv::detail::require_all_finite("LinearModel: M", M);
  flexinv::detail::require_all_finite("LinearModel: D", D);
  flexinv::detail::require_all_finite("LinearModel: K", K);
  flexinv::detail::require_all_finite("LinearModel: G", G);
  flexinv::detail::require_all_finite("LinearModel: Phi", Phi);
  Eigen::LLT<MatrixXd> llt(M);
  require(llt.info() == Eigen::Success, "LinearModel: M must be symmetric positive definite");
}

lti::StateSpace<double> LinearModel::state_space() const {
  validate();
  MatrixXd A, Bu;
  first_order(*this, A, Bu);
  MatrixXd C = MatrixXd::Zero(Phi.rows(), 2 * dofs());
  C.leftCols(dofs()) = Phi;
  return lti::StateSpace<double>(A, Bu, C, MatrixXd::Zero(Phi.rows(), inputs()));
}

LinearModel linear_model(const model::FlexibleModel& model, const VectorXd& q0, const VectorXd& u0) {
  const int n = model.dofs(), m = model.inputs();
  require<DimensionError>(q0.size() == n, "sim::linear_model: q0 has size ", q0.size(),
                          ", expected dofs() = ", n);
  flexinv::detail::require_all_finite("sim::linear_model: q0", q0);
  const VectorXd u = u0.size() == 0 ? VectorXd::Zero(m) : u0;
  require<DimensionError>(u.size() == m, "sim::linear_model: u0 has size ", u.size(),
                          ", expected inputs() = ", m);
  LinearModel lin;
  lin.M = model.inertia(q0);
  lin.G = model.input_map();
  lin.Phi = model.output_map();
  lin.q0 = q0;
  lin.u0 = u;
  lin.joints = model.joints();
  const VectorXd zero = VectorXd::Zero(n);
  const VectorXd c0 = model.bias(q0, zero);
  const MatrixXd K = model.stiffness();
  const VectorXd r0 = lin.G * u - c0 - K * q0;
  const double scale = 1.0 + (K * q0).lpNorm<Eigen::Infinity>() + (lin.G * u).lpNorm<Eigen::Infinity>();
  require(r0.lpNorm<Eigen::Infinity>() <= 1e-9 * scale, "sim::linear_model: (q0, qdot = 0, u0) is not an "
          "equilibrium (|G u0 - c - K q0| = ", r0.lpNorm<Eigen::Infinity>(),
          "); choose q0 with zero deformation or give the holding torque u0");
  MatrixXd dcdq(n, n), dcdqd(n, n);
  for (int j = 0; j < n; ++j) {
    const double h = 1e-6 * (1.0 + std::abs(q0(j)));
    VectorXd qp = q0, qm = q0;
    qp(j) += h;
    qm(j) -= h;
    dcdq.col(j) = (model.bias(qp, zero) - model.bias(qm, zero)) / (2 * h);
    VectorXd vp = zero, vm = zero;
    vp(j) = 1e-6;
    vm(j) = -1e-6;
    dcdqd.col(j) = (model.bias(q0, vp) - model.bias(q0, vm)) / 2e-6;
  }
  lin.K = K + dcdq;
  lin.D = model.damping() + dcdqd;
  lin.validate();
  return lin;
}

void LinearSettings::validate() const {
  require(degree >= 0 && degree <= 10, "LinearSettings.degree must be in [0, 10] (got ", degree,
          "); use 3, or the degree of your piecewise-polynomial input");
}

namespace detail {

MatrixXd exact_response(const MatrixXd& A, const MatrixXd& B, const Signal& v, double t0,
                        const VectorXd& x0, const VectorXd& times, int degree) {
  const Eigen::Index n = A.rows(), m = B.cols();
  const int p = degree;
  // Interpolation at σ_i = i/p on [0, 1] of each interval: a = V⁻¹ samples,
  // v(t_k + σ h) = Σ a_j σ^j = Σ (a_j / h^j) (t − t_k)^j.
  MatrixXd V(p + 1, p + 1);
  for (int i = 0; i <= p; ++i)
    for (int j = 0; j <= p; ++j) V(i, j) = std::pow(p == 0 ? 0.0 : double(i) / p, j);
  const Eigen::PartialPivLU<MatrixXd> Vlu(V);

  std::vector<double> breaks;
  std::vector<MatrixXd> coeffs;
  double t_prev = t0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const double h = times(k) - t_prev;
    if (h > 0) {
      MatrixXd S(p + 1, m);
      for (int i = 0; i <= p; ++i) {
        const double ti = p == 0 ? t_prev : t_prev + h * double(i) / p;
        S.row(i) = eval(v, ti, m, "input").transpose();
      }
      MatrixXd a = Vlu.solve(S);  // (p+1) × m, ascending in σ
      for (int j = 1; j <= p; ++j) a.row(j) /= std::pow(h, j);
      breaks.push_back(t_prev);
      coeffs.push_back(std::move(a));
    }
    t_prev = times(k);
  }
  if (breaks.empty()) return x0.replicate(1, times.size());
  // The last piece would continue past the grid; nothing is asked beyond it.
  const lti::StateSpace<double> sys(A, B, MatrixXd::Zero(0, n), MatrixXd::Zero(0, m));
  const lti::PiecewisePolynomial<double> u(std::move(breaks), std::move(coeffs));
  return lti::forced_response(sys, u, x0, t0, times).x;
}

}  // namespace detail

Trajectory simulate_linear(const LinearModel& lin, const Signal& u, const InitialState& x0,
                           const VectorXd& times, const LinearSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const char* where = "sim::simulate_linear (open loop)";
  lin.validate();
  settings.validate();
  validate_state(lin, x0, times, where);
  require(static_cast<bool>(u), where, ": the torque signal u is empty");
  const int n = lin.dofs(), m = lin.inputs();
  MatrixXd A, Bu;
  first_order(lin, A, Bu);
  VectorXd xi(2 * n);
  xi << x0.q - lin.q0, x0.qdot;
  Signal du = [&](double t) -> VectorXd { return eval(u, t, m, "u") - lin.u0; };
  const MatrixXd X = detail::exact_response(A, Bu, du, x0.t0, xi, times, settings.degree);
  MatrixXd us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) us.col(k) = eval(u, times(k), m, "u");
  return finish(lin, times, X.topRows(n).colwise() + lin.q0, X.bottomRows(n), std::move(us), start);
}

Trajectory simulate_linear(const LinearModel& lin, const PdLoop& loop, const InitialState& x0,
                           const VectorXd& times, const LinearSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const char* where = "sim::simulate_linear (PD loop)";
  lin.validate();
  settings.validate();
  validate_state(lin, x0, times, where);
  const int n = lin.dofs(), m = lin.inputs(), N = lin.joints;
  require(static_cast<bool>(loop.tau_d) && static_cast<bool>(loop.theta_d) &&
              static_cast<bool>(loop.theta_dot_d),
          where, ": PdLoop needs tau_d, theta_d and theta_dot_d (one is empty)");
  require<DimensionError>(loop.F_P.rows() == m && loop.F_P.cols() == N && loop.F_D.rows() == m &&
                              loop.F_D.cols() == N,
                          where, ": F_P and F_D must be inputs() x joints() = ", m, "x", N);
  const MatrixXd H = measure_matrix(lin, loop.measure);
  MatrixXd A, Bu;
  first_order(lin, A, Bu);
  MatrixXd F(m, 2 * n);
  F << loop.F_P * H, loop.F_D * H;
  const MatrixXd Acl = A - Bu * F;
  // Δu = w(t) − F x with w = τ_d − u0 + F_P (θ_d − H q0) + F_D θ̇_d.
  Signal w = [&](double t) -> VectorXd {
    return eval(loop.tau_d, t, m, "tau_d") - lin.u0 +
           loop.F_P * (eval(loop.theta_d, t, N, "theta_d") - H * lin.q0) +
           loop.F_D * eval(loop.theta_dot_d, t, N, "theta_dot_d");
  };
  VectorXd xi(2 * n);
  xi << x0.q - lin.q0, x0.qdot;
  const MatrixXd X = detail::exact_response(Acl, Bu, w, x0.t0, xi, times, settings.degree);
  MatrixXd us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) us.col(k) = lin.u0 + w(times(k)) - F * X.col(k);
  return finish(lin, times, X.topRows(n).colwise() + lin.q0, X.bottomRows(n), std::move(us), start);
}

Trajectory simulate_linear(const LinearModel& lin, const JointMotion& motion,
                           const InitialState& x0, const VectorXd& times,
                           const LinearSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const char* where = "sim::simulate_linear (prescribed joint motion)";
  lin.validate();
  settings.validate();
  validate_state(lin, x0, times, where);
  const int n = lin.dofs(), m = lin.inputs(), N = lin.joints, ne = lin.deformations();
  require(static_cast<bool>(motion.theta) && static_cast<bool>(motion.theta_dot) &&
              static_cast<bool>(motion.theta_ddot),
          where, ": JointMotion needs theta, theta_dot and theta_ddot (one is empty)");
  require<NotApplicable>(m == N, where, ": needs one torque per joint (inputs() = ", m,
                         ", joints = ", N, ")");
  require<NotApplicable>(ne > 0, where, ": the model has no deformations to integrate");
  const MatrixXd H = measure_matrix(lin, motion.measure);
  Eigen::FullPivLU<MatrixXd> Hlu(H.leftCols(N));
  require<NotApplicable>(Hlu.isInvertible(), where, ": the joint block of the joint measure is singular");
  MatrixXd P = MatrixXd::Zero(n, N), Z = MatrixXd::Zero(n, ne);
  P.topRows(N) = Hlu.inverse();
  Z.topRows(N) = -Hlu.solve(H.rightCols(ne));
  Z.bottomRows(ne).setIdentity();
  MatrixXd S(n, ne + m);
  S << lin.M * Z, -lin.G;
  Eigen::FullPivLU<MatrixXd> Slu(S);
  require<NotApplicable>(Slu.isInvertible(), where,
                         ": [M Z, -G] is singular: the torques cannot realize the joint motion");
  const MatrixXd W = Slu.inverse();
  const MatrixXd Wd = W.topRows(ne), Wu = W.bottomRows(m);
  // ξ = (Δδ, δ̇), v = (Δr, ṙ, r̈) with Δr = θ − H q0.
  MatrixXd A = MatrixXd::Zero(2 * ne, 2 * ne), Bv = MatrixXd::Zero(2 * ne, 3 * N);
  A.topRightCorner(ne, ne).setIdentity();
  A.bottomLeftCorner(ne, ne) = -Wd * lin.K * Z;
  A.bottomRightCorner(ne, ne) = -Wd * lin.D * Z;
  Bv.bottomRows(ne) << -Wd * lin.K * P, -Wd * lin.D * P, -Wd * lin.M * P;
  const VectorXd r0 = H * lin.q0;
  Signal v = [&](double t) -> VectorXd {
    VectorXd s(3 * N);
    s << eval(motion.theta, t, N, "theta") - r0, eval(motion.theta_dot, t, N, "theta_dot"),
        eval(motion.theta_ddot, t, N, "theta_ddot");
    return s;
  };
  const VectorXd d0 = lin.q0.tail(ne);
  VectorXd xi(2 * ne);
  xi << x0.q.tail(ne) - d0, x0.qdot.tail(ne);
  const MatrixXd X = detail::exact_response(A, Bv, v, x0.t0, xi, times, settings.degree);
  MatrixXd q(n, times.size()), qd(n, times.size()), us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const VectorXd vk = v(times(k));
    const VectorXd dq = P * vk.head(N) + Z * X.col(k).head(ne);
    q.col(k) = lin.q0 + dq;
    qd.col(k) = P * vk.segment(N, N) + Z * X.col(k).tail(ne);
    us.col(k) = lin.u0 + Wu * (-lin.M * (P * vk.tail(N)) - lin.D * qd.col(k) - lin.K * dq);
  }
  return finish(lin, times, std::move(q), std::move(qd), std::move(us), start);
}

}  // namespace flexinv::sim
