#pragma once
/// \file model/flexarm.hpp
/// The FLEXARM preset: the two-link planar arm with a rigid first link
/// (ℓ1 = 0.3 m) and a flexible forearm (ℓ2 = 0.7 m, 1.8 kg, two modes at 4.7 and
/// 14.4 Hz) of De Luca, Panzieri & Ulivi, section 4, with the lumped model of
/// De Luca, Lanari, Lucibello, Panzieri & Ulivi (CDC 1990) as restated by Gaz,
/// Cristofaro, Palumbo & De Luca (CDC 2022). The same numbers are in
/// scenarios/flexarm.json.

#include "flexinv/model/lumped.hpp"

#include <string>

namespace flexinv::model {

/// The published FLEXARM coefficients: J1 = 0.447, J2 = 0.303, h3 = 0.195 kg m²,
/// h = (0.336, 0.126), f = (4.716, 14.395) Hz, ζ = (0.07, 0.03),
/// φ'(0) = (5.74, 11.64), φ(ℓ2) = (−1.446, 1.369), ℓ1 = 0.3 m, ℓ2 = 0.7 m.
LumpedArmParameters flexarm_parameters(InertiaForm form = InertiaForm::full);

/// The FLEXARM model with the published coefficients (full B(q) by default;
/// InertiaForm::undeformed gives Assumption 3 of De Luca, Panzieri & Ulivi).
LumpedArm flexarm(InertiaForm form = InertiaForm::full);

// Reading these coefficients from a scenario file (the schema of
// scenarios/flexarm.json) is scenario::lumped_parameters_from_json
// (scenario/arm.hpp): the model knows nothing of JSON.

}  // namespace flexinv::model
