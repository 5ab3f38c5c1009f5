#pragma once
/// \file scenario/arm.hpp
/// Arms from scenario files: the lumped two-link model (the schema of
/// scenarios/flexarm.json, FLEXARM's published coefficients) and the N-link
/// manipulator built from beams. The models themselves (model/) take plain
/// parameter structs and know nothing of JSON.

#include "flexinv/io/json.hpp"
#include "flexinv/model/lumped.hpp"
#include "flexinv/model/manipulator.hpp"

#include <string>

namespace flexinv::scenario {

/// Lumped coefficients from a JSON object (the schema of scenarios/flexarm.json:
/// J1, J2, h3, h, frequency_hz, damping_ratio, mode_slope_at_base, mode_at_tip,
/// l1, l2, optional inertia_form "full" | "undeformed"); ScenarioError naming
/// `where` and the key when a key is missing or has the wrong type.
model::LumpedArmParameters lumped_parameters_from_json(const io::Json& j, const std::string& where);

/// The lumped model in the JSON file at `path` (ScenarioError if unreadable,
/// InvalidArgument if a coefficient is out of range). A top-level "model"
/// object is used when present, so a scenario can embed the preset.
model::LumpedArm load_lumped_model(const std::string& path);

/// `p` as a JSON object in the schema that lumped_parameters_from_json reads.
io::Json to_json(const model::LumpedArmParameters& p);

/// An N-link arm from beams, from a JSON object already validated by a scenario
/// schema (flexinv-manipulator-inversion's "model" rows): {"type": "manipulator",
/// "links": [{length, mass, modes (0 = rigid), flexural_rigidity, damping_ratio,
/// hub_inertia, hub_mass}], payload_mass, payload_inertia}.
model::ManipulatorParameters manipulator_parameters_from_json(const io::Json& j);

}  // namespace flexinv::scenario
