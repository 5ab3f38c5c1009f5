/// \file src/model/flexarm.cpp
/// The FLEXARM preset.

#include "flexinv/model/flexarm.hpp"

namespace flexinv::model {

LumpedArmParameters flexarm_parameters(InertiaForm form) {
  LumpedArmParameters p;
  p.J1 = 0.447;
  p.J2 = 0.303;
  p.h3 = 0.195;
  p.h = (VectorXd(2) << 0.336, 0.126).finished();
  p.frequency_hz = (VectorXd(2) << 4.716, 14.395).finished();
  p.damping_ratio = (VectorXd(2) << 0.07, 0.03).finished();
  p.slope_at_base = (VectorXd(2) << 5.74, 11.64).finished();
  p.tip = (VectorXd(2) << -1.446, 1.369).finished();
  p.l1 = 0.3;
  p.l2 = 0.7;
  p.inertia_form = form;
  return p;
}

LumpedArm flexarm(InertiaForm form) { return LumpedArm(flexarm_parameters(form)); }

}  // namespace flexinv::model
