/// \file src/model/flexarm.cpp
/// The FLEXARM preset and the JSON schema of lumped two-link models.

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

LumpedArmParameters lumped_parameters_from_json(const io::Json& j, const std::string& where) {
  LumpedArmParameters p;
  p.J1 = io::get<double>(j, "J1", where);
  p.J2 = io::get<double>(j, "J2", where);
  p.h3 = io::get<double>(j, "h3", where);
  p.h = io::get_vector(j, "h", where);
  p.frequency_hz = io::get_vector(j, "frequency_hz", where);
  p.damping_ratio = io::get_vector(j, "damping_ratio", where);
  p.slope_at_base = io::get_vector(j, "mode_slope_at_base", where);
  p.tip = io::get_vector(j, "mode_at_tip", where);
  p.l1 = io::get<double>(j, "l1", where);
  p.l2 = io::get<double>(j, "l2", where);
  const std::string form = io::get_or<std::string>(j, "inertia_form", "full", where);
  if (form == "full") {
    p.inertia_form = InertiaForm::full;
  } else if (form == "undeformed") {
    p.inertia_form = InertiaForm::undeformed;
  } else {
    throw ScenarioError(flexinv::detail::message(where, ": key 'inertia_form' must be \"full\" or "
                                               "\"undeformed\" (got \"", form, "\")"));
  }
  return p;
}

LumpedArm load_lumped_model(const std::string& path) {
  const io::Json j = io::read_json(path);
  if (j.is_object() && j.contains("model") && j.at("model").is_object())
    return LumpedArm(lumped_parameters_from_json(j.at("model"), path + ": model"));
  return LumpedArm(lumped_parameters_from_json(j, path));
}

io::Json to_json(const LumpedArmParameters& p) {
  io::Json j;
  j["J1"] = p.J1;
  j["J2"] = p.J2;
  j["h3"] = p.h3;
  j["h"] = io::to_json(p.h);
  j["frequency_hz"] = io::to_json(p.frequency_hz);
  j["damping_ratio"] = io::to_json(p.damping_ratio);
  j["mode_slope_at_base"] = io::to_json(p.slope_at_base);
  j["mode_at_tip"] = io::to_json(p.tip);
  j["l1"] = p.l1;
  j["l2"] = p.l2;
  j["inertia_form"] = p.inertia_form == InertiaForm::full ? "full" : "undeformed";
  return j;
}

}  // namespace flexinv::model
