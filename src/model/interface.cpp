/// \file src/model/interface.cpp
/// FlexibleModel::acceleration, compiled once (docs/build.md).

#include "flexinv/model/interface.hpp"

#include <Eigen/Cholesky>

namespace flexinv::model {

VectorXd FlexibleModel::acceleration(const VectorXd& q, const VectorXd& qdot, const VectorXd& u) const {
  const VectorXd rhs = input_map() * u - bias(q, qdot) - damping() * qdot - stiffness() * q;
  return inertia(q).ldlt().solve(rhs);
}

}  // namespace flexinv::model
