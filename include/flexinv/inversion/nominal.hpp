#pragma once
/// \file inversion/nominal.hpp
/// From a bounded deformation history δ_d(t) to the reference the arm must
/// follow (De Luca, Panzieri & Ulivi, section 3 and 3.4): the joint motion
/// θ_d = Φ_θ⁻¹ (y_d − Φ_δ δ_d) (eq. (7)), the nominal torque τ_d from the
/// actuated rows (eq. (6)), the state on the reference at any time (the
/// preloaded initial state), and the closed-loop commands of eq. (19) and of
/// the partial state feedback eq. (20), usable over the whole window.

#include "flexinv/inversion/deformation.hpp"

#include <utility>

namespace flexinv::inversion {

/// The nominal trajectory of one method's δ_d. Invariant: the dynamics (and
/// its model) outlive this object; tip and deformation paths are set.
class NominalTrajectory {
 public:
  /// The reference built from δ_d (`deformation`) along the tip path `tip`.
  NominalTrajectory(const DeformationDynamics& dyn, TipPath tip, DeformationPath deformation)
      : dyn_(&dyn), tip_(std::move(tip)), deformation_(std::move(deformation)) {
    flexinv::detail::require(static_cast<bool>(tip_), "tip path must be set (got an empty function)");
    flexinv::detail::require(static_cast<bool>(deformation_),
                    "deformation path must be set (got an empty function)");
  }

  /// The dynamics the trajectory was built on.
  const DeformationDynamics& dynamics() const { return *dyn_; }
  /// y_d and derivatives at t.
  TipSample tip(double t) const { return tip_(t); }
  /// δ_d and derivatives at t.
  DeformationSample deformation(double t) const { return deformation_(t); }
  /// q_d = (θ_d, δ_d), q̇_d, q̈_d at t (eq. (7)).
  ConfigurationSample reference(double t) const { return dyn_->configuration(tip_(t), deformation_(t)); }
  /// Nominal torque τ_d at t (eq. (6)).
  VectorXd torque(double t) const { return dyn_->torque(tip_(t), deformation_(t)); }
  /// Deformation torque error e(t) of δ_d (eq. (5)); ≈ 0 on a converged δ_d.
  VectorXd residual(double t) const { return dyn_->residual(tip_(t), deformation_(t)); }
  /// The state x = (q_d, q̇_d) on the reference at t: the (preloaded)
  /// initial state from which τ_d alone reproduces y_d exactly.
  VectorXd state(double t) const {
    const ConfigurationSample c = reference(t);
    VectorXd x(2 * c.q.size());
    x << c.q, c.qdot;
    return x;
  }

  /// Eq. (20): τ = τ_d + F_P (θ_d − θ) + F_D (θ̇_d − θ̇), with x = (q, q̇).
  VectorXd partial_feedback(double t, const VectorXd& x, const MatrixXd& f_p, const MatrixXd& f_d) const {
    const int n = dyn_->joints();
    const int nq = n + dyn_->deformations();
    flexinv::detail::require_size("state x", x.size(), 2 * nq);
    flexinv::detail::require_size("F_P rows", f_p.rows(), n);
    flexinv::detail::require_size("F_P cols", f_p.cols(), n);
    flexinv::detail::require_size("F_D rows", f_d.rows(), n);
    flexinv::detail::require_size("F_D cols", f_d.cols(), n);
    const TipSample y = tip_(t);
    const DeformationSample d = deformation_(t);
    const ConfigurationSample c = dyn_->configuration(y, d);
    return dyn_->torque(y, d) + f_p * (c.q.head(n) - x.head(n)) + f_d * (c.qdot.head(n) - x.segment(nq, n));
  }

  /// Eq. (19): τ = τ_d + F (x_d − x) with x = (θ, θ̇, δ, δ̇) ordered as in the
  /// paper; F is joints × 2·dofs.
  VectorXd state_feedback(double t, const VectorXd& x, const MatrixXd& f) const {
    const int n = dyn_->joints();
    const int ne = dyn_->deformations();
    const int nq = n + ne;
    flexinv::detail::require_size("state x", x.size(), 2 * nq);
    flexinv::detail::require_size("F rows", f.rows(), n);
    flexinv::detail::require_size("F cols", f.cols(), 2 * nq);
    const TipSample y = tip_(t);
    const DeformationSample d = deformation_(t);
    const ConfigurationSample c = dyn_->configuration(y, d);
    VectorXd err(2 * nq);
    err << c.q.head(n) - x.head(n), c.qdot.head(n) - x.segment(nq, n), c.q.tail(ne) - x.segment(n, ne),
        c.qdot.tail(ne) - x.tail(ne);
    return dyn_->torque(y, d) + f * err;
  }

 private:
  const DeformationDynamics* dyn_;
  TipPath tip_;
  DeformationPath deformation_;
};

}  // namespace flexinv::inversion
