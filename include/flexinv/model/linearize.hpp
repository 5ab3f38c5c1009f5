#pragma once
/// \file model/linearize.hpp
/// Linearization of a flexible manipulator B(q) q̈ + c(q, q̇) + D q̇ + K q = G u,
/// y = Φ q (De Luca, Panzieri & Ulivi, eq. (2)–(3)) about any configuration,
/// as an lti::StateSpace, and the natural frequencies of its flexible modes
/// with the joints held, free, or held at the motors.
///
/// With x = (q − q0, q̇ − q̇0) and v = u − u0, to first order
///     ẋ = f0 + A x + B v,   y − Φ q0 = C x,
///     A = [0, I; −B⁻¹(∂c/∂q + K + ∂B/∂q·q̈0), −B⁻¹(∂c/∂q̇ + D)],   B = [0; B⁻¹ G],
/// f0 = (q̇0, q̈0) (zero at an equilibrium). Models that write their inertia as
/// a Scalar template (LumpedArm, Manipulator) are differentiated exactly by
/// dual numbers; any other FlexibleModel by central differences.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/model/detail/christoffel.hpp"
#include "flexinv/model/interface.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <concepts>
#include <cmath>
#include <vector>

namespace flexinv::model {

/// Models whose B and c can be evaluated on dual numbers.
template <class M>
concept TemplatedInertia = requires(const M& m, const Vector<detail::Dual<double>>& q) {
  { m.inertia_t(q) } -> std::convertible_to<Matrix<detail::Dual<double>>>;
  { m.bias_t(q, q) } -> std::convertible_to<Vector<detail::Dual<double>>>;
};

/// A linearization ẋ = drift + A x + B v, y − y0 = C x about (q0, q̇0, u0).
struct Linearization {
  lti::StateSpace<double> system;  ///< (A, B, C, D) in x = (q − q0, q̇ − q̇0), v = u − u0
  VectorXd q0;                     ///< configuration linearized about
  VectorXd qdot0;                  ///< velocity linearized about
  VectorXd u0;                     ///< input linearized about
  VectorXd qddot0;                 ///< q̈ at (q0, q̇0, u0); zero at an equilibrium
  VectorXd drift;                  ///< f0 = (q̇0, q̈0); zero at an equilibrium
  VectorXd y0;                     ///< Φ q0
  bool derivatives_exact = false;  ///< true: dual numbers; false: central differences
};

namespace detail {

void check_point(const FlexibleModel& m, const VectorXd& q0, const VectorXd& qdot0, const VectorXd& u0);

/// ∂c/∂q (first) and ∂c/∂q̇ (second) by dual numbers on the templated bias.
template <class M>
void bias_jacobians_exact(const M& m, const VectorXd& q, const VectorXd& qd, MatrixXd& dc_dq,
                          MatrixXd& dc_dqd) {
  using D = Dual<double>;
  const Eigen::Index n = q.size();
  dc_dq.resize(n, n);
  dc_dqd.resize(n, n);
  Vector<D> qx(n), vx(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    qx(i) = D(q(i), 0.0);
    vx(i) = D(qd(i), 0.0);
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    qx(k).d = 1.0;
    const Vector<D> cq = m.bias_t(qx, vx);
    qx(k).d = 0.0;
    vx(k).d = 1.0;
    const Vector<D> cv = m.bias_t(qx, vx);
    vx(k).d = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      dc_dq(i, k) = cq(i).d;
      dc_dqd(i, k) = cv(i).d;
    }
  }
}

}  // namespace detail

/// Linearizes `model` about (q0, qdot0, u0); see the file comment. Throws
/// DimensionError / InvalidArgument on wrong sizes or non-finite points.
template <class Model>
  requires std::derived_from<Model, FlexibleModel>
Linearization linearize(const Model& model, const VectorXd& q0, const VectorXd& qdot0,
                        const VectorXd& u0) {
  detail::check_point(model, q0, qdot0, u0);
  const Eigen::Index n = model.dofs();
  const MatrixXd b = model.inertia(q0);
  const Eigen::LDLT<MatrixXd> ldlt(b);
  const MatrixXd K = model.stiffness(), Dm = model.damping(), G = model.input_map();
  const VectorXd qdd0 = model.acceleration(q0, qdot0, u0);

  MatrixXd dqdd_dq(n, n), dqdd_dqd(n, n);
  bool exact = false;
  if constexpr (TemplatedInertia<Model>) {
    MatrixXd dc_dq, dc_dqd;
    detail::bias_jacobians_exact(model, q0, qdot0, dc_dq, dc_dqd);
    const std::vector<MatrixXd> db = model.inertia_partials_t(q0);
    MatrixXd rhs_q = -dc_dq - K;
    for (Eigen::Index k = 0; k < n; ++k) rhs_q.col(k) -= db[static_cast<std::size_t>(k)] * qdd0;
    dqdd_dq = ldlt.solve(rhs_q);
    dqdd_dqd = ldlt.solve(-dc_dqd - Dm);
    exact = true;
  } else {
    // Central differences of q̈ itself, step scaled to each coordinate.
    for (Eigen::Index k = 0; k < n; ++k) {
      const double hq = 1e-6 * (1.0 + std::abs(q0(k)));
      const double hv = 1e-6 * (1.0 + std::abs(qdot0(k)));
      const VectorXd ek = VectorXd::Unit(n, k);
      dqdd_dq.col(k) = (model.acceleration(q0 + hq * ek, qdot0, u0) -
                        model.acceleration(q0 - hq * ek, qdot0, u0)) / (2 * hq);
      dqdd_dqd.col(k) = (model.acceleration(q0, qdot0 + hv * ek, u0) -
                         model.acceleration(q0, qdot0 - hv * ek, u0)) / (2 * hv);
    }
  }

  MatrixXd A = MatrixXd::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = dqdd_dq;
  A.bottomRightCorner(n, n) = dqdd_dqd;
  MatrixXd Bm = MatrixXd::Zero(2 * n, model.inputs());
  Bm.bottomRows(n) = ldlt.solve(G);
  const MatrixXd phi = model.output_map();
  MatrixXd C = MatrixXd::Zero(phi.rows(), 2 * n);
  C.leftCols(n) = phi;
  const MatrixXd Dd = MatrixXd::Zero(phi.rows(), model.inputs());

  Linearization lin;
  lin.system = lti::StateSpace<double>(A, Bm, C, Dd);
  lin.q0 = q0;
  lin.qdot0 = qdot0;
  lin.u0 = u0;
  lin.qddot0 = qdd0;
  lin.drift.resize(2 * n);
  lin.drift << qdot0, qdd0;
  lin.y0 = phi * q0;
  lin.derivatives_exact = exact;
  return lin;
}

/// Linearization about rest at q0 with zero input (an equilibrium when K q0 = 0,
/// e.g. any joint configuration with δ = 0).
template <class Model>
  requires std::derived_from<Model, FlexibleModel>
Linearization linearize(const Model& model, const VectorXd& q0) {
  return linearize(model, q0, VectorXd::Zero(model.dofs()), VectorXd::Zero(model.inputs()));
}

/// How the joints are treated when computing natural frequencies.
enum class JointCondition {
  held,         ///< θ fixed: K_δδ v = ω² B_δδ v (the model's joint coordinates clamped)
  free,         ///< u = 0, nothing fixed ("pinned" joints); the rigid-body zeros are dropped
  motors_held,  ///< the motor angles Gᵀ q fixed (differs from `held` when G reaches δ)
};

/// Undamped natural frequencies (rad/s, ascending) of the flexible modes at
/// rest about q0, one per deformation coordinate. Throws on wrong sizes.
VectorXd natural_frequencies(const FlexibleModel& model, const VectorXd& q0, JointCondition condition);

}  // namespace flexinv::model
