// GCC 12+ reports a false -Wmaybe-uninitialized inside Eigen 3.4's
// triangular matrix-vector kernels (used by EigenSolver's Hessenberg step);
// silence it for Eigen's headers only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#pragma GCC diagnostic pop

#include "flexinv/inversion/deformation.hpp"


#include <algorithm>
#include <cmath>

namespace flexinv::inversion {

std::string to_string(StopReason reason) {
  switch (reason) {
    case StopReason::converged: return "converged";
    case StopReason::diverged: return "diverged";
    case StopReason::max_iterations: return "max_iterations";
  }
  return "unknown";
}

DeformationDynamics::DeformationDynamics(const model::FlexibleModel& model) : model_(&model) {
  const int n = model.joints();
  const int ne = model.deformations();
  detail::require<DimensionError>(n > 0, "model.joints() must be > 0 (got ", n, ")");
  detail::require<DimensionError>(ne > 0, "model.deformations() must be > 0 (got ", ne,
                                  "); a rigid arm needs no stable inversion");
  detail::require_size("model.outputs()", model.outputs(), n,
                       "the deformation dynamics need one tip output per joint (eq. (3))");
  detail::require_size("model.inputs()", model.inputs(), n,
                       "the deformation dynamics need one torque per joint (eq. (2))");
  const MatrixXd phi = model.output_map();
  detail::require_size("output_map().rows()", phi.rows(), n);
  detail::require_size("output_map().cols()", phi.cols(), n + ne);
  const MatrixXd phi_theta = phi.leftCols(n);
  Eigen::FullPivLU<MatrixXd> lu_phi(phi_theta);
  detail::require<NotApplicable>(lu_phi.isInvertible(),
                                 "the joint block of the output map is singular (rank ", lu_phi.rank(),
                                 " of ", n, "): θ cannot be eliminated through y = Φ q (eq. (7))");
  phi_theta_inv_ = lu_phi.inverse();
  phi_delta_ = phi.rightCols(ne);
  s_delta_.resize(n + ne, ne);
  s_delta_.topRows(n) = -phi_theta_inv_ * phi_delta_;
  s_delta_.bottomRows(ne).setIdentity();

  input_map_ = model.input_map();
  detail::require_size("input_map().rows()", input_map_.rows(), n + ne);
  detail::require_size("input_map().cols()", input_map_.cols(), n);
  Eigen::FullPivLU<MatrixXd> lu_g(input_map_.topRows(n));
  detail::require<NotApplicable>(lu_g.isInvertible(),
                                 "the joint block G_θ of the input map is singular (rank ", lu_g.rank(),
                                 " of ", n, "): the torques do not act on every joint");
  annihilator_.resize(ne, n + ne);
  annihilator_.leftCols(n) = -input_map_.bottomRows(ne) * lu_g.inverse();
  annihilator_.rightCols(ne).setIdentity();
  input_theta_inv_ = lu_g.inverse();

  stiffness_ = model.stiffness();
  damping_ = model.damping();
  detail::require_size("stiffness().rows()", stiffness_.rows(), n + ne);
  detail::require_size("damping().rows()", damping_.rows(), n + ne);
}

VectorXd DeformationDynamics::joint_angles(const VectorXd& y, const VectorXd& delta) const {
  return phi_theta_inv_ * (y - phi_delta_ * delta);
}

ConfigurationSample DeformationDynamics::configuration(const TipSample& y,
                                                       const DeformationSample& d) const {
  const int n = joints();
  const int ne = deformations();
  detail::require_size("y", y.y.size(), n);
  detail::require_size("y_dot", y.y_dot.size(), n);
  detail::require_size("y_ddot", y.y_ddot.size(), n);
  detail::require_size("delta", d.delta.size(), ne);
  detail::require_size("delta_dot", d.delta_dot.size(), ne);
  detail::require_size("delta_ddot", d.delta_ddot.size(), ne);
  ConfigurationSample c;
  c.q.resize(n + ne);
  c.qdot.resize(n + ne);
  c.qddot.resize(n + ne);
  c.q << joint_angles(y.y, d.delta), d.delta;
  c.qdot << joint_angles(y.y_dot, d.delta_dot), d.delta_dot;
  c.qddot << joint_angles(y.y_ddot, d.delta_ddot), d.delta_ddot;
  return c;
}

VectorXd DeformationDynamics::generalized_force(const ConfigurationSample& c) const {
  return model_->inertia(c.q) * c.qddot + model_->bias(c.q, c.qdot) + damping_ * c.qdot +
         stiffness_ * c.q;
}

VectorXd DeformationDynamics::residual(const TipSample& y, const DeformationSample& d) const {
  return annihilator_ * generalized_force(configuration(y, d));
}

VectorXd DeformationDynamics::torque(const TipSample& y, const DeformationSample& d) const {
  return input_theta_inv_ * generalized_force(configuration(y, d)).head(joints());
}

VectorXd DeformationDynamics::rest_deformation(const VectorXd& y) const {
  detail::require_size("y", y.size(), joints());
  const int n = joints();
  VectorXd q0(n + deformations());
  q0 << phi_theta_inv_ * y, VectorXd::Zero(deformations());
  const MatrixXd k_bar = annihilator_ * stiffness_ * s_delta_;
  Eigen::FullPivLU<MatrixXd> lu(k_bar);
  detail::require<NotApplicable>(lu.isInvertible(),
                                 "the deformation stiffness A K S_δ is singular: no unique rest "
                                 "deformation; check model.stiffness()");
  return lu.solve(-(annihilator_ * stiffness_ * q0));
}

VectorXd DeformationDynamics::tip_deflection(const VectorXd& delta) const {
  return phi_delta_ * delta;
}

LinearDeformation DeformationDynamics::linearize(const VectorXd& theta_bar) const {
  detail::require_size("theta_bar", theta_bar.size(), joints());
  detail::require_all_finite("theta_bar", theta_bar);
  VectorXd q(joints() + deformations());
  q << theta_bar, VectorXd::Zero(deformations());
  LinearDeformation lin;
  lin.mass = annihilator_ * model_->inertia(q) * s_delta_;
  lin.damping = annihilator_ * damping_ * s_delta_;
  lin.stiffness = annihilator_ * stiffness_ * s_delta_;
  Eigen::FullPivLU<MatrixXd> lu(lin.stiffness);
  if (lu.isInvertible()) {
    const MatrixXd m = lu.solve(-lin.mass);
    Eigen::EigenSolver<MatrixXd> es(m);
    for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
      // μ = 1/z²: z = ±1/√μ.
      const std::complex<double> mu = es.eigenvalues()[i];
      if (std::abs(mu) == 0.0) continue;
      const std::complex<double> z = 1.0 / std::sqrt(mu);
      lin.zero_magnitudes.push_back(std::abs(z));
      const double decay = std::abs(z.real());
      lin.min_decay = lin.zero_magnitudes.size() == 1 ? decay : std::min(lin.min_decay, decay);
    }
    std::sort(lin.zero_magnitudes.begin(), lin.zero_magnitudes.end());
  }
  return lin;
}

}  // namespace flexinv::inversion
