#pragma once
// The scenario file of flexinv-optimal-inversion: its schema (one row per key,
// printed into docs/scenario_schema.md) and its reader, which validates the
// whole file (types, ranges, relations, work limits) before any work is done.

#include "flexinv/inversion/min_time.hpp"
#include "flexinv/io/schema.hpp"
#include "flexinv/scenario/plant.hpp"
#include "flexinv/scenario/settings.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::apps::optimal_inversion {

inline constexpr const char* kApp = "flexinv-optimal-inversion";

/// The schema (version 1).
inline const io::Schema& schema() {
  static const io::Schema s = [] {
    using io::Key;
    using T = io::KeyType;
    io::Schema s{kApp, "1", {}};
    s.add(Key("app", T::string, "the app this file is for").one_of({kApp}));
    s.add(Key("description", T::text, "free text"));
    s.add(Key("comment", T::text, "free text"));
    s.add(Key("units", T::any, "free-form unit annotations (not read)"));
    s.add(Key("y1", T::number, "tip motion y1 (nonzero)").req().in(-1e3, 1e3).with_unit("m"));
    s.add(Key("order", T::integer, "transition order l (polynomial degree 2l+1), >= relative degree").req().in(1, 12));
    s.add(Key("plant", T::object, "design plant: zeros+poles, num+den or single_link, then at most one of gain/dc_gain/theta_f").req());
    scenario::add_plant_keys(s, "plant");
    s.add(Key("limits", T::object, "hub limits (15)-(17)").req());
    s.add(Key("limits.theta_min", T::number, "lowest hub angle (< theta_max)").req().in(-1e3, 1e3).with_unit("rad"));
    s.add(Key("limits.theta_max", T::number, "highest hub angle").req().in(-1e3, 1e3).with_unit("rad"));
    s.add(Key("limits.theta_dot_max", T::number, "hub speed limit").req().above(0, 1e6).with_unit("rad/s"));
    s.add(Key("limits.theta_ddot_max", T::number, "hub acceleration limit").req().above(0, 1e6).with_unit("rad/s^2"));
    s.add(Key("limits.theta_dddot_max", T::number, "hub jerk limit (absent: none)").above(0, 1e9).with_unit("rad/s^3"));
    s.add(Key("eps0", T::number, "truncation tolerance before the transition (sets t_s)").req().below(1, 1e-14).with_unit("rad"));
    s.add(Key("eps1", T::number, "truncation tolerance after the transition (sets t_f)").req().below(1, 1e-14).with_unit("rad"));
    s.add(Key("search", T::object, "minimum-time search settings"));
    scenario::add_setting_keys<inversion::MinTimeSettings<double>>(s, "search");
    s.add(Key("simulation", T::object, "verification by exact forced response"));
    s.add(Key("simulation.after_t_f", T::number, "simulated time after max(t_f, tau*)").above(0, 1e3).def(3.0).with_unit("s"));
    s.add(Key("simulation.samples", T::integer, "points of the output grid (the true plants use 4x)").in(101, 1000001).def(4001));
    s.add(Key("simulation.true_horizon", T::number, "horizon of the true-plant residual").above(0, 1e4).def(20.0).with_unit("s"));
    s.add(Key("true_plant", T::object, "a plant with model mismatch fed the same command (keys as plant)"));
    scenario::add_plant_keys(s, "true_plant");
    s.add(Key("true_plant_variants", T::object_array, "more true plants, each with a name (keys as plant)").items(0, 20));
    s.add(Key("true_plant_variants[].name", T::string, "label of the variant").req());
    scenario::add_plant_keys(s, "true_plant_variants[]");
    s.add(Key("paper", T::object, "the paper's printed figures, for comparison rows"));
    for (const char* k : {"tau_star", "t_s", "t_f", "hub_motion_time", "theta_f"})
      s.add(Key(std::string("paper.") + k, T::number, "printed value").in(-1e6, 1e6));
    s.add(Key("paper.active_constraint", T::string, "printed active constraint"));
    s.add(Key("paper.comment", T::text, "free text"));
    return s;
  }();
  return s;
}

/// Every setting of one run, validated.
struct Settings {
  std::string file, stem;
  double y1 = 0;
  int order = 0;
  scenario::PlantSpec plant;
  inversion::HubLimits<double> limits;
  double eps0 = 0, eps1 = 0;
  inversion::MinTimeSettings<double> search;
  double after_t_f = 0, true_horizon = 0;
  int samples = 0;
  std::optional<scenario::PlantSpec> true_plant;
  std::vector<scenario::PlantSpec> variants;
  io::Json paper = io::Json::object();
};

/// Reads and validates `file`; ScenarioError naming the file, key, value and range.
inline Settings read(const std::string& file) {
  const io::Scenario sc(file, schema());
  Settings s;
  s.file = file;
  s.y1 = sc.number("y1");
  if (s.y1 == 0) sc.fail("y1", "must be nonzero (a rest-to-rest motion of the tip)");
  s.order = sc.integer("order");
  s.plant = scenario::read_plant(sc, "plant");
  s.limits.theta_min = sc.number("limits.theta_min");
  s.limits.theta_max = sc.number("limits.theta_max");
  if (!(s.limits.theta_min < s.limits.theta_max)) sc.fail("limits.theta_min", "must be < limits.theta_max");
  s.limits.theta_dot_max = sc.number("limits.theta_dot_max");
  s.limits.theta_ddot_max = sc.number("limits.theta_ddot_max");
  s.limits.theta_dddot_max = sc.has("limits.theta_dddot_max") ? sc.number("limits.theta_dddot_max") : INFINITY;
  s.eps0 = sc.number("eps0");
  s.eps1 = sc.number("eps1");
  s.search = scenario::read_settings<inversion::MinTimeSettings<double>>(sc, "search");
  s.after_t_f = sc.number("simulation.after_t_f");
  s.samples = sc.integer("simulation.samples");
  s.true_horizon = sc.number("simulation.true_horizon");
  if (sc.has("true_plant")) s.true_plant = scenario::read_plant(sc, "true_plant");
  if (sc.has("true_plant_variants"))
    for (std::size_t i = 0; i < sc.json("true_plant_variants").size(); ++i) {
      const std::string at = "true_plant_variants[" + std::to_string(i) + "]";
      scenario::PlantSpec p = scenario::read_plant(sc, at);
      p.name = sc.string(at + ".name");
      s.variants.push_back(std::move(p));
    }
  if (sc.has("paper")) s.paper = sc.json("paper");
  return s;
}

}  // namespace flexinv::apps::optimal_inversion
