#pragma once
/// \file model/interface.hpp
/// The one interface through which the inversion methods and the simulator see
/// a flexible manipulator, whatever built it (beams + assumed modes, or lumped
/// parameters given directly):
///
///     B(q) q̈ + c(q, q̇) + D q̇ + K q = G u,        y = Φ q,
///
/// with q = (θ, δ): the first joints() entries are joint angles θ (rad), the
/// remaining deformations() entries are modal deformations δ. u holds one
/// torque per joint (N·m). (De Luca, Panzieri & Ulivi, eq. (2)–(4).)

#include "flexinv/common.hpp"

#include <Eigen/Cholesky>

namespace flexinv::model {

/// Abstract flexible-manipulator model. Invariant: dofs() = joints() +
/// deformations(); inertia() is symmetric positive definite; stiffness() and
/// damping() are symmetric positive semidefinite and constant; input_map() is
/// dofs() × inputs(); output_map() is outputs() × dofs().
class FlexibleModel {
 public:
  virtual ~FlexibleModel() = default;

  /// Number of joint coordinates θ (the first entries of q).
  virtual int joints() const = 0;
  /// Number of deformation coordinates δ (the last entries of q).
  virtual int deformations() const = 0;
  /// Number of generalized coordinates, joints() + deformations().
  int dofs() const { return joints() + deformations(); }
  /// Number of inputs (torques); joints() for the models of the papers.
  virtual int inputs() const { return joints(); }
  /// Number of outputs of y = Φ q; joints() for the models of the papers.
  virtual int outputs() const { return joints(); }

  /// Inertia matrix B(q), dofs() × dofs(), symmetric positive definite.
  virtual MatrixXd inertia(const VectorXd& q) const = 0;
  /// Coriolis and centrifugal forces c(q, q̇) (and gravity, if any), dofs().
  virtual VectorXd bias(const VectorXd& q, const VectorXd& qdot) const = 0;
  /// inertia(q) written into b (resized to dofs() × dofs()); models that
  /// override it write in place, without allocating once b has that size
  /// (the simulator's right-hand side calls it at every step).
  virtual void inertia_into(const VectorXd& q, MatrixXd& b) const { b = inertia(q); }
  /// bias(q, q̇) written into c (resized to dofs()); in place where overridden.
  virtual void bias_into(const VectorXd& q, const VectorXd& qdot, VectorXd& c) const { c = bias(q, qdot); }
  /// Stiffness K, dofs() × dofs() (zero rows/columns on rigid joints).
  virtual MatrixXd stiffness() const = 0;
  /// Viscous damping D, dofs() × dofs().
  virtual MatrixXd damping() const = 0;
  /// Input map G, dofs() × inputs(): generalized forces = G u. Seed models
  /// have [I; 0]; lumped models may reach the deformation rows too.
  virtual MatrixXd input_map() const = 0;
  /// Output map Φ, outputs() × dofs(): y = Φ q (tip angles, rad).
  virtual MatrixXd output_map() const = 0;

  /// Generalized acceleration q̈ = B⁻¹ (G u − c − D q̇ − K q).
  VectorXd acceleration(const VectorXd& q, const VectorXd& qdot, const VectorXd& u) const;

  /// Exact derivatives of the inertial forces F(q, q̇) = B(q) q̈ + c(q, q̇) at
  /// a given q̈: writes ∂F/∂q into dforces_dq and ∂c/∂q̇ into dbias_dqdot
  /// (both dofs() × dofs()) and returns true; returns false (the default) if
  /// the model has no exact derivatives, and callers fall back to finite
  /// differences. Models with dual-number derivatives (LagrangianModel) do.
  virtual bool force_derivatives(const VectorXd& q, const VectorXd& qdot, const VectorXd& qddot,
                                 MatrixXd& dforces_dq, MatrixXd& dbias_dqdot) const {
    (void)q, (void)qdot, (void)qddot, (void)dforces_dq, (void)dbias_dqdot;
    return false;
  }
};

}  // namespace flexinv::model
