/// \file src/model/linearize.cpp
/// The non-template parts of model/linearize.hpp, compiled once (the natural
/// frequencies' generalized eigensolver is costly to compile; docs/build.md).

#include "flexinv/model/linearize.hpp"

#include <algorithm>

namespace flexinv::model {

namespace detail {

void check_point(const FlexibleModel& m, const VectorXd& q0, const VectorXd& qdot0, const VectorXd& u0) {
  require_size("linearize: q0", q0.size(), m.dofs(), "one entry per coordinate (theta, delta)");
  require_size("linearize: qdot0", qdot0.size(), m.dofs(), "one entry per coordinate");
  require_size("linearize: u0", u0.size(), m.inputs(), "one entry per input torque");
  require_all_finite("linearize: q0", q0);
  require_all_finite("linearize: qdot0", qdot0);
  require_all_finite("linearize: u0", u0);
}

}  // namespace detail

VectorXd natural_frequencies(const FlexibleModel& model, const VectorXd& q0, JointCondition condition) {
  flexinv::detail::require_size("natural_frequencies: q0", q0.size(), model.dofs(),
                                "one entry per coordinate (theta, delta)");
  flexinv::detail::require_all_finite("natural_frequencies: q0", q0);
  const int n = model.dofs(), nj = model.joints(), ne = model.deformations();
  const MatrixXd b = model.inertia(q0), k = model.stiffness();
  MatrixXd z;  // basis of the admissible motions
  int drop = 0;
  switch (condition) {
    case JointCondition::held:
      z = MatrixXd::Zero(n, ne);
      z.bottomRows(ne).setIdentity();
      break;
    case JointCondition::free:
      z = MatrixXd::Identity(n, n);
      drop = nj;
      break;
    case JointCondition::motors_held: {
      const MatrixXd gt = model.input_map().transpose();
      Eigen::FullPivLU<MatrixXd> lu(gt);
      z = lu.kernel();
      drop = static_cast<int>(z.cols()) - ne;
      break;
    }
  }
  const MatrixXd kz = z.transpose() * k * z, bz = z.transpose() * b * z;
  Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> es(0.5 * (kz + kz.transpose()),
                                                        0.5 * (bz + bz.transpose()));
  VectorXd lam = es.eigenvalues();
  std::sort(lam.data(), lam.data() + lam.size());
  VectorXd w = lam.tail(lam.size() - std::max(drop, 0)).cwiseMax(0.0).cwiseSqrt();
  return w;
}

}  // namespace flexinv::model
