#pragma once
/// \file scenario/plant.hpp
/// A SISO plant G(s) in a scenario file: its schema rows, the reader of what
/// the file says (PlantSpec, checked for the relations between its keys) and
/// the ZpkPlant built from it. The forms: {"zeros", "poles"}, {"num", "den"}
/// (descending coefficients) or {"single_link": physical parameters of Piazzi
/// & Visioli, section II}, then at most one of "gain" | "dc_gain" | "theta_f"
/// (G(0) = y1 / theta_f). flexinv-optimal-inversion and flexinv-compare read
/// their plants with it.

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/io/schema.hpp"

#include <optional>
#include <string>

namespace flexinv::scenario {

/// A plant as written in the file (build_plant makes the ZpkPlant).
struct PlantSpec {
  std::string where;  ///< "file: plant" for messages
  bool single_link = false;
  bool coefficients = false;
  VectorXcd zeros, poles;
  VectorXd num, den;
  double length = 0, linear_density = 0, flexural_rigidity = 0, payload_mass = 0;
  int modes = 1;
  VectorXd damping_ratios, damping;
  std::optional<double> gain, dc_gain, theta_f;
  std::string name;  ///< variants only (read by the caller)
};

/// The plant keys under `at` ("plant", "true_plant", "true_plant_variants[]").
void add_plant_keys(io::Schema& s, const std::string& at);

/// The plant at `at` of a validated scenario; ScenarioError naming the file and
/// key when the keys do not fit together (two forms, num without den, improper, ...).
PlantSpec read_plant(const io::Scenario& sc, const std::string& at);

/// The ZpkPlant of `p` (a single link through model::SingleLink); a plant the
/// library refuses becomes a ScenarioError prefixed with p.where.
inversion::ZpkPlant<double> build_plant(const PlantSpec& p, double y1);

}  // namespace flexinv::scenario
