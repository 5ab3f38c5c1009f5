// Nonlinear simulation of a FlexibleModel with CVODE: open loop, feedforward +
// joint PD (De Luca, Panzieri & Ulivi eq. (20)), prescribed joint motion
// (ideal hub position control of Piazzi & Visioli).

#include "flexinv/sim/simulate.hpp"

#include "flexinv/error.hpp"

#include <Eigen/LU>

#include <chrono>
#include <cmath>

namespace flexinv::sim {

namespace {

using flexinv::detail::message;
using flexinv::detail::require;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Checks the constant matrices of the model and B at q once, before integrating.
void validate_model(const model::FlexibleModel& m, const VectorXd& q, const char* where) {
  const int n = m.dofs();
  require(m.joints() >= 0 && m.deformations() >= 0 && n > 0, where,
          ": model must have dofs() > 0 (got joints() = ", m.joints(), ", deformations() = ",
          m.deformations(), ")");
  const MatrixXd B = m.inertia(q), K = m.stiffness(), D = m.damping(), G = m.input_map(),
                 Phi = m.output_map();
  require<DimensionError>(B.rows() == n && B.cols() == n, where, ": model inertia() is ", B.rows(),
                          "x", B.cols(), ", expected ", n, "x", n);
  require<DimensionError>(K.rows() == n && K.cols() == n, where, ": model stiffness() is ",
                          K.rows(), "x", K.cols(), ", expected ", n, "x", n);
  require<DimensionError>(D.rows() == n && D.cols() == n, where, ": model damping() is ", D.rows(),
                          "x", D.cols(), ", expected ", n, "x", n);
  require<DimensionError>(G.rows() == n && G.cols() == m.inputs(), where, ": model input_map() is ",
                          G.rows(), "x", G.cols(), ", expected ", n, "x", m.inputs());
  require<DimensionError>(Phi.rows() == m.outputs() && Phi.cols() == n, where,
                          ": model output_map() is ", Phi.rows(), "x", Phi.cols(), ", expected ",
                          m.outputs(), "x", n);
}

void validate_state(const model::FlexibleModel& m, const InitialState& x0, const char* where) {
  require<DimensionError>(x0.q.size() == m.dofs(), where, ": initial q has size ", x0.q.size(),
                          ", expected dofs() = ", m.dofs());
  require<DimensionError>(x0.qdot.size() == m.dofs(), where, ": initial qdot has size ",
                          x0.qdot.size(), ", expected dofs() = ", m.dofs());
  flexinv::detail::require_all_finite("initial q", x0.q);
  flexinv::detail::require_all_finite("initial qdot", x0.qdot);
}

// Evaluates a signal and checks its size.
VectorXd eval(const Signal& s, double t, Eigen::Index size, const char* name) {
  VectorXd v = s(t);
  if (v.size() != size)
    throw DimensionError(message("sim::simulate: signal ", name, "(t = ", t, ") has size ",
                                 v.size(), ", expected ", size));
  return v;
}

Trajectory assemble(const model::FlexibleModel& m, const VectorXd& times, MatrixXd q,
                    MatrixXd qdot, MatrixXd u, const CvodeStatistics& stats) {
  Trajectory tr;
  tr.t = times;
  tr.y = m.output_map() * q;
  tr.q = std::move(q);
  tr.qdot = std::move(qdot);
  tr.u = std::move(u);
  tr.stats = stats;
  return tr;
}

// Workspace of one right-hand side: q̈ = B⁻¹ (G u − c − D q̇ − K q) with the
// vectors, B and the LDLᵀ factor kept between calls, and B and c written in
// place by the model (inertia_into, bias_into): no allocation per step for
// the library's models beyond the user's signals.
struct RhsWork {
  VectorXd q, qd, u, f, c, qdd;
  MatrixXd b;
  Eigen::LDLT<MatrixXd> ldlt;
  explicit RhsWork(int n) : q(n), qd(n), f(n), c(n), qdd(n), b(n, n), ldlt(n) {}
  void accelerations(const model::FlexibleModel& model, const MatrixXd& G, const MatrixXd& D,
                     const MatrixXd& K) {
    // Coefficient-based products: dofs × dofs or dofs × inputs against one
    // vector is far below what GEMV's kernel pays off for.
    f.noalias() = G.lazyProduct(u);
    model.bias_into(q, qd, c);  // in place for the library's models
    f -= c;
    f.noalias() -= D.lazyProduct(qd);
    f.noalias() -= K.lazyProduct(q);
    model.inertia_into(q, b);
    ldlt.compute(b);
    qdd = ldlt.solve(f);
  }
};

// The exact Jacobian of x = (q, q̇) ↦ (q̇, B⁻¹ (g(t, q, q̇) − c)) with
// g = G u − D q̇ − K q the non-inertial forces, whose state dependence beyond
// −D, −K is −Gq (on q) and −Gqd (on q̇), constant:
//   ∂q̈/∂q = −B⁻¹ (∂(B q̈ + c)/∂q + K + Gq),  ∂q̈/∂q̇ = −B⁻¹ (∂c/∂q̇ + D + Gqd),
// with ∂(B q̈ + c)/∂q at the current q̈ from model.force_derivatives. Empty
// (difference quotients) when the model has no exact derivatives.
template <class Forces>
OdeJacobian model_jacobian(const model::FlexibleModel& model, const VectorXd& q0,
                           Forces forces, const MatrixXd& Gq, const MatrixXd& Gqd) {
  const int n = model.dofs();
  {
    MatrixXd a, b;
    if (!model.force_derivatives(q0, VectorXd::Zero(n), VectorXd::Zero(n), a, b))
      return OdeJacobian();
  }
  const MatrixXd K = model.stiffness(), D = model.damping();
  return [&model, forces, K, D, Gq, Gqd, n](double t, const VectorXd& x, MatrixXd& J) {
    const VectorXd q = x.head(n), qd = x.tail(n);
    const Eigen::LDLT<MatrixXd> ldlt(model.inertia(q));
    const VectorXd qdd = ldlt.solve(forces(t, q, qd) - model.bias(q, qd));
    MatrixXd dF_dq, dc_dqd;
    model.force_derivatives(q, qd, qdd, dF_dq, dc_dqd);
    J.topRightCorner(n, n).setIdentity();
    J.bottomLeftCorner(n, n) = -ldlt.solve(dF_dq + K + Gq);
    J.bottomRightCorner(n, n) = -ldlt.solve(dc_dqd + D + Gqd);
  };
}

}  // namespace

MatrixXd state_jacobian(const model::FlexibleModel& model, const PdLoop& loop, double t,
                        const VectorXd& x) {
  const char* where = "sim::state_jacobian";
  const int n = model.dofs(), m = model.inputs(), N = model.joints();
  require<DimensionError>(x.size() == 2 * n, where, ": x has size ", x.size(),
                          ", expected 2 dofs() = ", 2 * n);
  require<DimensionError>(loop.F_P.rows() == m && loop.F_P.cols() == N && loop.F_D.rows() == m &&
                              loop.F_D.cols() == N,
                          where, ": F_P and F_D must be inputs() x joints() = ", m, "x", N);
  const MatrixXd H = joint_measure_matrix(model, loop.measure);
  const MatrixXd K = model.stiffness(), D = model.damping(), G = model.input_map();
  auto forces = [&](double tt, const VectorXd& q, const VectorXd& qd) -> VectorXd {
    const VectorXd u = eval(loop.tau_d, tt, m, "tau_d") +
                       loop.F_P * (eval(loop.theta_d, tt, N, "theta_d") - H * q) +
                       loop.F_D * (eval(loop.theta_dot_d, tt, N, "theta_dot_d") - H * qd);
    return G * u - D * qd - K * q;
  };
  const OdeJacobian jac = model_jacobian(model, x.head(n), forces, G * loop.F_P * H, G * loop.F_D * H);
  require<NotApplicable>(static_cast<bool>(jac), where,
                         ": the model has no exact derivatives (force_derivatives returned false)");
  MatrixXd J = MatrixXd::Zero(2 * n, 2 * n);
  jac(t, x, J);
  return J;
}

VectorXd state_tolerances(const model::FlexibleModel& model, double atol, const VectorXd& q0) {
  require(std::isfinite(atol) && atol > 0, "sim::state_tolerances: atol must be > 0 (got ", atol,
          "); use e.g. 1e-10");
  validate_model(model, q0, "sim::state_tolerances");
  const int n = model.dofs(), N = model.joints();
  const MatrixXd Phi = model.output_map(), K = model.stiffness(), B = model.inertia(q0);
  VectorXd tol(2 * n);
  for (int j = 0; j < n; ++j) {
    double pos = atol, rate = atol;
    if (j >= N) {
      const double reach = Phi.col(j).cwiseAbs().maxCoeff();
      if (reach > 0) pos = atol / reach;
      const double w2 = K(j, j) / B(j, j);
      rate = pos * (w2 > 1.0 ? std::sqrt(w2) : 1.0);
    }
    tol(j) = pos;
    tol(n + j) = rate;
  }
  return tol;
}

MatrixXd joint_measure_matrix(const model::FlexibleModel& model, JointMeasure measure) {
  const int N = model.joints(), n = model.dofs();
  if (measure == JointMeasure::coordinates) {
    MatrixXd H = MatrixXd::Zero(N, n);
    H.leftCols(N).setIdentity();
    return H;
  }
  require(measure == JointMeasure::collocated, "joint measure must be coordinates or collocated (got ",
          static_cast<int>(measure), ")");
  require<NotApplicable>(model.inputs() == N,
                         "JointMeasure::collocated needs one torque per joint (inputs() = ",
                         model.inputs(), ", joints() = ", N, "); use JointMeasure::coordinates");
  return model.input_map().transpose();
}

double mechanical_energy(const model::FlexibleModel& model, const VectorXd& q,
                         const VectorXd& qdot) {
  return 0.5 * qdot.dot(model.inertia(q) * qdot) + 0.5 * q.dot(model.stiffness() * q);
}

Trajectory simulate(const model::FlexibleModel& model, const Signal& u, const InitialState& x0,
                    const VectorXd& times, const CvodeSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  validate_state(model, x0, "sim::simulate (open loop)");
  validate_model(model, x0.q, "sim::simulate (open loop)");
  detail::validate_time_grid("sim::simulate (open loop)", times, x0.t0);
  require(static_cast<bool>(u), "sim::simulate (open loop): the torque signal u is empty");
  const int n = model.dofs(), m = model.inputs();

  const MatrixXd K = model.stiffness(), D = model.damping(), G = model.input_map();
  RhsWork w(n);
  auto rhs = [&](double t, const VectorXd& x, VectorXd& xdot) {
    w.q = x.head(n);
    w.qd = x.tail(n);
    w.u = eval(u, t, m, "u");
    w.accelerations(model, G, D, K);
    xdot.head(n) = w.qd;
    xdot.tail(n) = w.qdd;
  };
  const MatrixXd zero_gain = MatrixXd::Zero(n, n);
  const OdeJacobian jac = model_jacobian(model, x0.q, [&](double t, const VectorXd& q,
                                                          const VectorXd& qd) -> VectorXd {
    return G * eval(u, t, m, "u") - D * qd - K * q;
  }, zero_gain, zero_gain);
  VectorXd xi(2 * n);
  xi << x0.q, x0.qdot;
  CvodeResult r = integrate(rhs, jac, x0.t0, xi, times, settings);
  MatrixXd us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) us.col(k) = eval(u, times(k), m, "u");
  r.stats.wall_time_s = seconds_since(start);
  return assemble(model, times, r.x.topRows(n), r.x.bottomRows(n), std::move(us), r.stats);
}

Trajectory simulate(const model::FlexibleModel& model, const PdLoop& loop, const InitialState& x0,
                    const VectorXd& times, const CvodeSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const char* where = "sim::simulate (PD loop)";
  settings.validate();
  validate_state(model, x0, where);
  validate_model(model, x0.q, where);
  detail::validate_time_grid(where, times, x0.t0);
  const int n = model.dofs(), m = model.inputs(), N = model.joints();
  require(static_cast<bool>(loop.tau_d) && static_cast<bool>(loop.theta_d) &&
              static_cast<bool>(loop.theta_dot_d),
          where, ": PdLoop needs tau_d, theta_d and theta_dot_d (one is empty)");
  require<DimensionError>(loop.F_P.rows() == m && loop.F_P.cols() == N, where, ": F_P is ",
                          loop.F_P.rows(), "x", loop.F_P.cols(), ", expected inputs() x joints() = ",
                          m, "x", N);
  require<DimensionError>(loop.F_D.rows() == m && loop.F_D.cols() == N, where, ": F_D is ",
                          loop.F_D.rows(), "x", loop.F_D.cols(), ", expected inputs() x joints() = ",
                          m, "x", N);
  flexinv::detail::require_all_finite("PdLoop.F_P", loop.F_P);
  flexinv::detail::require_all_finite("PdLoop.F_D", loop.F_D);
  const MatrixXd H = joint_measure_matrix(model, loop.measure);

  const MatrixXd K = model.stiffness(), D = model.damping(), G = model.input_map();
  auto control = [&](double t, const VectorXd& q, const VectorXd& qd) -> VectorXd {
    return eval(loop.tau_d, t, m, "tau_d") + loop.F_P * (eval(loop.theta_d, t, N, "theta_d") - H * q) +
           loop.F_D * (eval(loop.theta_dot_d, t, N, "theta_dot_d") - H * qd);
  };
  RhsWork w(n);
  VectorXd err(N);  // θ_d − H q, then θ̇_d − H q̇
  // control() in place: u = τ_d + F_P (θ_d − H q) + F_D (θ̇_d − H q̇), the same
  // operations without a temporary per term.
  auto control_into = [&](double t, const VectorXd& q, const VectorXd& qd, VectorXd& u) {
    u = eval(loop.tau_d, t, m, "tau_d");
    err = eval(loop.theta_d, t, N, "theta_d");
    err.noalias() -= H.lazyProduct(q);
    u.noalias() += loop.F_P.lazyProduct(err);
    err = eval(loop.theta_dot_d, t, N, "theta_dot_d");
    err.noalias() -= H.lazyProduct(qd);
    u.noalias() += loop.F_D.lazyProduct(err);
  };
  auto rhs = [&](double t, const VectorXd& x, VectorXd& xdot) {
    w.q = x.head(n);
    w.qd = x.tail(n);
    control_into(t, w.q, w.qd, w.u);
    w.accelerations(model, G, D, K);
    xdot.head(n) = w.qd;
    xdot.tail(n) = w.qdd;
  };
  // u depends on the state: ∂(G u)/∂q = −G F_P H, ∂(G u)/∂q̇ = −G F_D H.
  const OdeJacobian jac = model_jacobian(model, x0.q, [&](double t, const VectorXd& q,
                                                          const VectorXd& qd) -> VectorXd {
    return G * control(t, q, qd) - D * qd - K * q;
  }, G * loop.F_P * H, G * loop.F_D * H);
  VectorXd xi(2 * n);
  xi << x0.q, x0.qdot;
  CvodeResult r = integrate(rhs, jac, x0.t0, xi, times, settings);
  MatrixXd us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k)
    us.col(k) = control(times(k), r.x.col(k).head(n), r.x.col(k).tail(n));
  r.stats.wall_time_s = seconds_since(start);
  return assemble(model, times, r.x.topRows(n), r.x.bottomRows(n), std::move(us), r.stats);
}

Trajectory simulate(const model::FlexibleModel& model, const JointMotion& motion,
                    const InitialState& x0, const VectorXd& times, const CvodeSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const char* where = "sim::simulate (prescribed joint motion)";
  settings.validate();
  validate_state(model, x0, where);
  validate_model(model, x0.q, where);
  detail::validate_time_grid(where, times, x0.t0);
  const int n = model.dofs(), m = model.inputs(), N = model.joints(), ne = model.deformations();
  require(static_cast<bool>(motion.theta) && static_cast<bool>(motion.theta_dot) &&
              static_cast<bool>(motion.theta_ddot),
          where, ": JointMotion needs theta, theta_dot and theta_ddot (one is empty)");
  require<NotApplicable>(m == N, where, ": needs one torque per joint (inputs() = ", m,
                         ", joints() = ", N, ")");

  // θ = H q = H_θ θ_q + H_δ δ  ⇒  q = P r + Z δ with P = [H_θ⁻¹; 0], Z = [−H_θ⁻¹ H_δ; I].
  const MatrixXd H = joint_measure_matrix(model, motion.measure);
  Eigen::FullPivLU<MatrixXd> Hlu(H.leftCols(N));
  require<NotApplicable>(Hlu.isInvertible(), where,
                         ": the joint block of the joint measure is singular; the joint angles "
                         "cannot be prescribed with this measure");
  MatrixXd P = MatrixXd::Zero(n, N), Z = MatrixXd::Zero(n, ne);
  P.topRows(N) = Hlu.inverse();
  Z.topRows(N) = -Hlu.solve(H.rightCols(ne));
  Z.bottomRows(ne).setIdentity();

  const MatrixXd K = model.stiffness(), D = model.damping(), G = model.input_map();
  // Solves [B Z, −G] [δ̈; u] = −B P r̈ − c − D q̇ − K q at one instant.
  struct Instant {
    VectorXd q, qdot, delta_ddot, u;
  };
  auto solve = [&](double t, const VectorXd& d, const VectorXd& dd) {
    const VectorXd r = eval(motion.theta, t, N, "theta");
    const VectorXd rd = eval(motion.theta_dot, t, N, "theta_dot");
    const VectorXd rdd = eval(motion.theta_ddot, t, N, "theta_ddot");
    Instant s;
    s.q = P * r + Z * d;
    s.qdot = P * rd + Z * dd;
    const MatrixXd B = model.inertia(s.q);
    MatrixXd S(n, ne + m);
    S << B * Z, -G;
    const VectorXd rhs = -B * (P * rdd) - model.bias(s.q, s.qdot) - D * s.qdot - K * s.q;
    Eigen::PartialPivLU<MatrixXd> lu(S);
    const VectorXd z = lu.solve(rhs);
    s.delta_ddot = z.head(ne);
    s.u = z.tail(m);
    return s;
  };
  {  // the torque-to-joint-row map must be invertible at the start
    const MatrixXd B = model.inertia(x0.q);
    MatrixXd S(n, ne + m);
    S << B * Z, -G;
    Eigen::FullPivLU<MatrixXd> lu(S);
    require<NotApplicable>(lu.isInvertible(), where,
                           ": [B Z, -G] is singular at the initial state: the torques cannot "
                           "realize the prescribed joint motion");
  }

  const VectorXd d0 = x0.q.tail(ne), dd0 = x0.qdot.tail(ne);
  MatrixXd dx(2 * ne, times.size());
  CvodeStatistics stats;
  if (ne > 0) {
    auto rhs = [&](double t, const VectorXd& x, VectorXd& xdot) {
      const Instant s = solve(t, x.head(ne), x.tail(ne));
      xdot.head(ne) = x.tail(ne);
      xdot.tail(ne) = s.delta_ddot;
    };
    VectorXd xi(2 * ne);
    xi << d0, dd0;
    CvodeResult r = integrate(rhs, x0.t0, xi, times, settings);
    dx = std::move(r.x);
    stats = r.stats;
  } else {
    detail::validate_time_grid(where, times, x0.t0);
  }
  MatrixXd q(n, times.size()), qd(n, times.size()), us(m, times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const Instant s = solve(times(k), dx.col(k).head(ne), dx.col(k).tail(ne));
    q.col(k) = s.q;
    qd.col(k) = s.qdot;
    us.col(k) = s.u;
  }
  stats.wall_time_s = seconds_since(start);
  return assemble(model, times, std::move(q), std::move(qd), std::move(us), stats);
}

}  // namespace flexinv::sim
