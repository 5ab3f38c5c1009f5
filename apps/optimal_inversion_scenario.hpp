#pragma once
// The scenario file of flexinv-optimal-inversion: its schema (one row per key,
// printed into docs/scenario_schema.md) and its reader, which validates the
// whole file (types, ranges, relations, work limits) before any work is done.

#include "flexinv/inversion/min_time.hpp"
#include "flexinv/io/schema.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::apps::optimal_inversion {

inline constexpr const char* kApp = "flexinv-optimal-inversion";

/// The plant keys under `at` ("plant", "true_plant", "true_plant_variants[]").
inline void add_plant_keys(io::Schema& s, const std::string& at) {
  using io::Key;
  using T = io::KeyType;
  s.add(Key(at + ".comment", T::text, "free text"));
  s.add(Key(at + ".zeros", T::complex_array, "zeros of G(s) (with \"poles\")").in(-1e6, 1e6).items(0, 40).with_unit("rad/s"));
  s.add(Key(at + ".poles", T::complex_array, "poles of G(s) (with \"zeros\")").in(-1e6, 1e6).items(1, 40).with_unit("rad/s"));
  s.add(Key(at + ".num", T::number_array, "numerator coefficients, descending powers (with \"den\")").in(-1e100, 1e100).items(1, 41));
  s.add(Key(at + ".den", T::number_array, "denominator coefficients, descending powers (with \"num\")").in(-1e100, 1e100).items(2, 41));
  s.add(Key(at + ".single_link", T::object, "physical single-link model (Piazzi & Visioli, section II) instead of zeros/poles"));
  s.add(Key(at + ".single_link.length", T::number, "link length h").req().above(0, 1e3).with_unit("m"));
  s.add(Key(at + ".single_link.linear_density", T::number, "linear density gamma").req().above(0, 1e6).with_unit("kg/m"));
  s.add(Key(at + ".single_link.flexural_rigidity", T::number, "flexural rigidity EI").req().above(0, 1e12).with_unit("N m^2"));
  s.add(Key(at + ".single_link.payload_mass", T::number, "tip payload M_p").in(0, 1e6).def(0.0).with_unit("kg"));
  s.add(Key(at + ".single_link.modes", T::integer, "assumed clamped-free modes n").in(1, 10).def(1));
  s.add(Key(at + ".single_link.damping_ratios", T::number_array, "zeta_i per mode").in(0, 10).items(0, 10));
  s.add(Key(at + ".single_link.damping", T::number_array, "c_i of eq. (4) per mode (precedence over damping_ratios)").in(0, 1e9).items(0, 10).with_unit("kg/(m s)"));
  s.add(Key(at + ".gain", T::number, "leading gain of the zeros/poles form (at most one of gain, dc_gain, theta_f)").in(-1e100, 1e100));
  s.add(Key(at + ".dc_gain", T::number, "G(0), nonzero").in(-1e100, 1e100));
  s.add(Key(at + ".theta_f", T::number, "final hub angle: G(0) = y1/theta_f, nonzero").in(-1e3, 1e3).with_unit("rad"));
}

/// The schema (version 1).
inline const io::Schema& schema() {
  static const io::Schema s = [] {
    using io::Key;
    using T = io::KeyType;
    const inversion::MinTimeSettings<double> ms;
    io::Schema s{kApp, "1", {}};
    s.add(Key("app", T::string, "the app this file is for").one_of({kApp}));
    s.add(Key("description", T::text, "free text"));
    s.add(Key("comment", T::text, "free text"));
    s.add(Key("units", T::any, "free-form unit annotations (not read)"));
    s.add(Key("y1", T::number, "tip motion y1 (nonzero)").req().in(-1e3, 1e3).with_unit("m"));
    s.add(Key("order", T::integer, "transition order l (polynomial degree 2l+1), >= relative degree").req().in(1, 12));
    s.add(Key("plant", T::object, "design plant: zeros+poles, num+den or single_link, then at most one of gain/dc_gain/theta_f").req());
    add_plant_keys(s, "plant");
    s.add(Key("limits", T::object, "hub limits (15)-(17)").req());
    s.add(Key("limits.theta_min", T::number, "lowest hub angle (< theta_max)").req().in(-1e3, 1e3).with_unit("rad"));
    s.add(Key("limits.theta_max", T::number, "highest hub angle").req().in(-1e3, 1e3).with_unit("rad"));
    s.add(Key("limits.theta_dot_max", T::number, "hub speed limit").req().above(0, 1e6).with_unit("rad/s"));
    s.add(Key("limits.theta_ddot_max", T::number, "hub acceleration limit").req().above(0, 1e6).with_unit("rad/s^2"));
    s.add(Key("limits.theta_dddot_max", T::number, "hub jerk limit (absent: none)").above(0, 1e9).with_unit("rad/s^3"));
    s.add(Key("eps0", T::number, "truncation tolerance before the transition (sets t_s)").req().below(1, 1e-14).with_unit("rad"));
    s.add(Key("eps1", T::number, "truncation tolerance after the transition (sets t_f)").req().below(1, 1e-14).with_unit("rad"));
    s.add(Key("search", T::object, "minimum-time search settings"));
    s.add(Key("search.tau_initial", T::number, "first tau tried (<= tau_cap)").above(0, 1e5).def(ms.tau_initial).with_unit("s"));
    s.add(Key("search.growth", T::number, "bracket growth factor").in(1.1, 1e3).def(ms.growth));
    s.add(Key("search.tau_tolerance", T::number, "final bracket width (>= 1e-9 keeps the bisection finite)").in(1e-9, 1).def(ms.tau_tolerance).with_unit("s"));
    s.add(Key("search.tau_cap", T::number, "largest tau searched").above(0, 1e5).def(ms.tau_cap).with_unit("s"));
    s.add(Key("search.scan_points", T::integer, "grid points below tau* checked for an earlier feasible tau (0: off)").in(0, 10000).def(ms.scan_points));
    s.add(Key("simulation", T::object, "verification by exact forced response"));
    s.add(Key("simulation.after_t_f", T::number, "simulated time after max(t_f, tau*)").above(0, 1e3).def(3.0).with_unit("s"));
    s.add(Key("simulation.samples", T::integer, "points of the output grid (the true plants use 4x)").in(101, 1000001).def(4001));
    s.add(Key("simulation.true_horizon", T::number, "horizon of the true-plant residual").above(0, 1e4).def(20.0).with_unit("s"));
    s.add(Key("true_plant", T::object, "a plant with model mismatch fed the same command (keys as plant)"));
    add_plant_keys(s, "true_plant");
    s.add(Key("true_plant_variants", T::object_array, "more true plants, each with a name (keys as plant)").items(0, 20));
    s.add(Key("true_plant_variants[].name", T::string, "label of the variant").req());
    add_plant_keys(s, "true_plant_variants[]");
    s.add(Key("paper", T::object, "the paper's printed figures, for comparison rows"));
    for (const char* k : {"tau_star", "t_s", "t_f", "hub_motion_time", "theta_f"})
      s.add(Key(std::string("paper.") + k, T::number, "printed value").in(-1e6, 1e6));
    s.add(Key("paper.active_constraint", T::string, "printed active constraint"));
    s.add(Key("paper.comment", T::text, "free text"));
    return s;
  }();
  return s;
}

/// A plant as written in the file (built into a ZpkPlant by the app).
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
  std::string name;  ///< variants only
};

/// Every setting of one run, validated.
struct Settings {
  std::string file, stem;
  double y1 = 0;
  int order = 0;
  PlantSpec plant;
  inversion::HubLimits<double> limits;
  double eps0 = 0, eps1 = 0;
  inversion::MinTimeSettings<double> search;
  double after_t_f = 0, true_horizon = 0;
  int samples = 0;
  std::optional<PlantSpec> true_plant;
  std::vector<PlantSpec> variants;
  io::Json paper = io::Json::object();
};

inline PlantSpec read_plant(const io::Scenario& sc, const std::string& at) {
  PlantSpec p;
  p.where = sc.file() + ": " + at;
  auto has = [&](const char* k) { return sc.has(at + "." + k); };
  p.single_link = has("single_link");
  p.coefficients = has("num") || has("den");
  const bool zp = has("zeros") || has("poles");
  if (int(p.single_link) + int(p.coefficients) + int(zp) != 1)
    sc.fail(at, "give exactly one plant form: \"zeros\"+\"poles\", \"num\"+\"den\" or \"single_link\"");
  if (p.coefficients) {
    if (!has("num") || !has("den")) sc.fail(at, "\"num\" and \"den\" go together");
    p.num = sc.vector(at + ".num");
    p.den = sc.vector(at + ".den");
    if (p.den[0] == 0) sc.fail(at + ".den", "the leading coefficient must be nonzero");
    if (p.num.size() > p.den.size()) sc.fail(at + ".num", "improper plant: more numerator than denominator coefficients");
  } else if (zp) {
    if (!has("zeros") || !has("poles")) sc.fail(at, "\"zeros\" and \"poles\" go together");
    p.zeros = sc.complex_vector(at + ".zeros");
    p.poles = sc.complex_vector(at + ".poles");
    if (p.zeros.size() > p.poles.size()) sc.fail(at + ".zeros", "improper plant: more zeros than poles");
  } else {
    const std::string l = at + ".single_link";
    p.length = sc.number(l + ".length");
    p.linear_density = sc.number(l + ".linear_density");
    p.flexural_rigidity = sc.number(l + ".flexural_rigidity");
    p.payload_mass = sc.number(l + ".payload_mass");
    p.modes = sc.integer(l + ".modes");
    if (sc.has(l + ".damping_ratios")) p.damping_ratios = sc.vector(l + ".damping_ratios");
    if (sc.has(l + ".damping")) p.damping = sc.vector(l + ".damping");
    for (const char* k : {"damping_ratios", "damping"})
      if (sc.has(l + "." + k) && sc.vector(l + "." + k).size() != p.modes)
        sc.fail(l + "." + k, "one entry per mode (modes = " + std::to_string(p.modes) + ")");
  }
  const int given = int(has("gain")) + int(has("dc_gain")) + int(has("theta_f"));
  if (given > 1) sc.fail(at, "give at most one of 'gain', 'dc_gain', 'theta_f'");
  for (const char* k : {"gain", "dc_gain", "theta_f"})
    if (has(k) && sc.number(at + "." + k) == 0) sc.fail(at + "." + k, "must be nonzero");
  if (has("gain")) p.gain = sc.number(at + ".gain");
  if (has("dc_gain")) p.dc_gain = sc.number(at + ".dc_gain");
  if (has("theta_f")) p.theta_f = sc.number(at + ".theta_f");
  if (p.gain && p.coefficients) sc.fail(at + ".gain", "the num/den form carries its own gain; use dc_gain or theta_f");
  return p;
}

/// Reads and validates `file`; ScenarioError naming the file, key, value and range.
inline Settings read(const std::string& file) {
  const io::Scenario sc(file, schema());
  Settings s;
  s.file = file;
  s.y1 = sc.number("y1");
  if (s.y1 == 0) sc.fail("y1", "must be nonzero (a rest-to-rest motion of the tip)");
  s.order = sc.integer("order");
  s.plant = read_plant(sc, "plant");
  s.limits.theta_min = sc.number("limits.theta_min");
  s.limits.theta_max = sc.number("limits.theta_max");
  if (!(s.limits.theta_min < s.limits.theta_max)) sc.fail("limits.theta_min", "must be < limits.theta_max");
  s.limits.theta_dot_max = sc.number("limits.theta_dot_max");
  s.limits.theta_ddot_max = sc.number("limits.theta_ddot_max");
  s.limits.theta_dddot_max = sc.has("limits.theta_dddot_max") ? sc.number("limits.theta_dddot_max") : INFINITY;
  s.eps0 = sc.number("eps0");
  s.eps1 = sc.number("eps1");
  s.search.tau_initial = sc.number("search.tau_initial");
  s.search.growth = sc.number("search.growth");
  s.search.tau_tolerance = sc.number("search.tau_tolerance");
  s.search.tau_cap = sc.number("search.tau_cap");
  s.search.scan_points = sc.integer("search.scan_points");
  if (s.search.tau_initial > s.search.tau_cap) sc.fail("search.tau_initial", "must be <= search.tau_cap");
  if (s.search.tau_tolerance >= s.search.tau_cap) sc.fail("search.tau_tolerance", "must be < search.tau_cap");
  s.after_t_f = sc.number("simulation.after_t_f");
  s.samples = sc.integer("simulation.samples");
  s.true_horizon = sc.number("simulation.true_horizon");
  if (sc.has("true_plant")) s.true_plant = read_plant(sc, "true_plant");
  if (sc.has("true_plant_variants"))
    for (std::size_t i = 0; i < sc.json("true_plant_variants").size(); ++i) {
      const std::string at = "true_plant_variants[" + std::to_string(i) + "]";
      PlantSpec p = read_plant(sc, at);
      p.name = sc.string(at + ".name");
      s.variants.push_back(std::move(p));
    }
  if (sc.has("paper")) s.paper = sc.json("paper");
  return s;
}

}  // namespace flexinv::apps::optimal_inversion
