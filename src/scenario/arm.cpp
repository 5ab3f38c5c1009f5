/// \file src/scenario/arm.cpp
/// Arms from scenario files: the JSON schema of lumped two-link models and of
/// N-link manipulators from beams.

#include "flexinv/scenario/arm.hpp"

namespace flexinv::scenario {

using model::InertiaForm;

model::LumpedArmParameters lumped_parameters_from_json(const io::Json& j, const std::string& where) {
  model::LumpedArmParameters p;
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

model::LumpedArm load_lumped_model(const std::string& path) {
  const io::Json j = io::read_json(path);
  if (j.is_object() && j.contains("model") && j.at("model").is_object())
    return model::LumpedArm(lumped_parameters_from_json(j.at("model"), path + ": model"));
  return model::LumpedArm(lumped_parameters_from_json(j, path));
}

io::Json to_json(const model::LumpedArmParameters& p) {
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

model::ManipulatorParameters manipulator_parameters_from_json(const io::Json& j) {
  model::ManipulatorParameters p;
  for (const io::Json& jl : j.at("links")) {
    model::LinkParameters l;
    l.length = jl.at("length").get<double>();
    l.mass = jl.at("mass").get<double>();
    l.modes = jl.value("modes", 0);
    l.flexible = l.modes > 0;
    l.flexural_rigidity = jl.value("flexural_rigidity", 0.0);
    if (l.flexible) l.damping_ratio = VectorXd::Constant(l.modes, jl.value("damping_ratio", 0.0));
    l.hub_inertia = jl.value("hub_inertia", 0.0);
    l.hub_mass = jl.value("hub_mass", 0.0);
    p.links.push_back(l);
  }
  p.payload_mass = j.value("payload_mass", 0.0);
  p.payload_inertia = j.value("payload_inertia", 0.0);
  return p;
}

}  // namespace flexinv::scenario
