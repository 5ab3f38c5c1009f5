/// \file src/scenario/plant_build.cpp
/// The ZpkPlant of a scenario's PlantSpec.

#include "flexinv/inversion/plant_conversion.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/model/single_link.hpp"
#include "flexinv/scenario/plant.hpp"

namespace flexinv::scenario {

/// The plant of `p` ({"zeros", "poles"}, {"num", "den" (descending coefficients)}
/// or {"single_link": {physical parameters}}, then optionally one of "gain" |
/// "dc_gain" | "theta_f"); library errors are prefixed with the file and key.
inversion::ZpkPlant<double> build_plant(const PlantSpec& p, double y1) try {
  using inversion::ZpkPlant;
  ZpkPlant<double> g;
  if (p.single_link) {
    // the physical model of Piazzi & Visioli section II (eqs. (3)-(6)); G(0) = h
    model::SingleLinkParameters sp;
    sp.length = p.length;
    sp.linear_density = p.linear_density;
    sp.flexural_rigidity = p.flexural_rigidity;
    sp.payload_mass = p.payload_mass;
    sp.modes = p.modes;
    sp.damping_ratios = p.damping_ratios;
    sp.damping = p.damping;
    const model::SingleLink link(sp);
    g = ZpkPlant<double>::with_dc_gain(link.zeros(), link.poles(), link.dc_gain());
  } else if (p.coefficients) {
    g = inversion::to_zpk(lti::TransferFunction<double>::from_coefficients(p.num, p.den));
  } else {
    g.zeros = p.zeros;
    g.poles = p.poles;
    g.gain = 1;
  }
  if (p.gain) g.gain = *p.gain;
  if (p.dc_gain) g = ZpkPlant<double>::with_dc_gain(g.zeros, g.poles, *p.dc_gain);
  if (p.theta_f) g = ZpkPlant<double>::with_dc_gain(g.zeros, g.poles, y1 / *p.theta_f);
  g.validate();
  return g;
} catch (const ScenarioError&) {
  throw;
} catch (const Error& e) {
  throw ScenarioError(p.where + ": " + e.what());
}

}  // namespace flexinv::scenario
