#pragma once
// The scenario file of flexinv-manipulator-inversion: its schema (one row per
// key, printed into docs/scenario_schema.md) and its reader, which validates the
// whole file (types, ranges, relations, work limits), and the model file it
// names, before any work is done.

#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/io/schema.hpp"
#include "flexinv/scenario/settings.hpp"

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

namespace flexinv::apps::manipulator_inversion {

using inversion::FftSettings;
using inversion::IlcSettings;
using inversion::LearningFilter;
using inversion::RegulationSettings;

inline constexpr const char* kApp = "flexinv-manipulator-inversion";
/// Work limit: output samples of one closed-loop run, (T + 2 delta) / output_step.
inline constexpr double kMaxOutputSamples = 100000;
/// Joints of the lumped two-link model.
inline constexpr long kJoints = 2;
/// Most links of an N-link arm from beams ("type": "manipulator").
inline constexpr long kMaxLinks = 8;

/// The keys of a lumped two-link model under `at` ("" for a model file, "model" inline).
/// Inline, the model may instead be an N-link arm ("type": "manipulator"), so there
/// the lumped keys are required by read() only when the model is lumped.
inline void add_model_keys(io::Schema& s, const std::string& at) {
  using io::Key;
  using T = io::KeyType;
  const std::string p = at.empty() ? "" : at + ".";
  auto req = [&](Key k) { return at.empty() ? k.req() : k; };
  s.add(Key(p + "model", T::string, "model kind (preset files)").one_of({"lumped_two_link"}));
  s.add(Key(p + "description", T::text, "free text"));
  s.add(Key(p + "comment", T::text, "free text"));
  s.add(Key(p + "units", T::any, "free-form unit annotations (not read)"));
  s.add(Key(p + "inertia_form", T::string, "full B(q) or B(theta, 0)").one_of({"full", "undeformed"}).def("full"));
  s.add(req(Key(p + "J1", T::number, "b11 - b12 at theta2 = pi/2")).above(0, 1e6).with_unit("kg m^2"));
  s.add(req(Key(p + "J2", T::number, "forearm inertia about joint 2")).above(0, 1e6).with_unit("kg m^2"));
  s.add(req(Key(p + "h3", T::number, "coupling of the rigid links (x cos theta2)")).in(-1e6, 1e6).with_unit("kg m^2"));
  s.add(req(Key(p + "h", T::number_array, "coupling of joint 1 with each mode")).in(-1e6, 1e6).items(1, 10));
  s.add(req(Key(p + "frequency_hz", T::number_array, "mode frequencies, joints held")).above(0, 1e4).items(1, 10).with_unit("Hz"));
  s.add(req(Key(p + "damping_ratio", T::number_array, "modal damping ratios")).in(0, 10).items(1, 10));
  s.add(req(Key(p + "mode_slope_at_base", T::number_array, "phi_i'(0) per mode")).in(-1e6, 1e6).items(1, 10).with_unit("rad per unit delta"));
  s.add(req(Key(p + "mode_at_tip", T::number_array, "phi_i(l2) per mode")).in(-1e6, 1e6).items(1, 10).with_unit("m per unit delta"));
  s.add(req(Key(p + "l1", T::number, "first link length")).above(0, 1e3).with_unit("m"));
  s.add(req(Key(p + "l2", T::number, "forearm length")).above(0, 1e3).with_unit("m"));
  s.add(Key(p + "forearm_mass", T::number, "informative").in(0, 1e6).with_unit("kg"));
}

/// The schema of a model file named by "model" (version 1).
inline const io::Schema& model_schema() {
  static const io::Schema s = [] {
    io::Schema s{"lumped_two_link model file", "1", {}};
    add_model_keys(s, "");
    return s;
  }();
  return s;
}

/// The scenario schema (version 1).
inline const io::Schema& schema() {
  static const io::Schema s = [] {
    using io::Key;
    using T = io::KeyType;
    io::Schema s{kApp, "1", {}};
    s.add(Key("app", T::string, "the app this file is for").one_of({kApp}));
    s.add(Key("description", T::text, "free text"));
    s.add(Key("comment", T::text, "free text"));
    s.add(Key("units", T::any, "free-form unit annotations (not read)"));
    s.add(Key("model", T::string_or_object, "lumped two-link model: a file next to the scenario, or inline (keys below); or inline an N-link arm from beams (\"type\": \"manipulator\")").req());
    add_model_keys(s, "model");
    s.add(Key("model.type", T::string, "\"manipulator\": an N-link planar arm from beams (keys model.links, model.payload_*); absent: the lumped model").one_of({"manipulator"}));
    s.add(Key("model.links", T::object_array, "the links from base to tip (type manipulator)").items(1, kMaxLinks));
    s.add(Key("model.links[].length", T::number, "link length").req().above(0, 1e3).with_unit("m"));
    s.add(Key("model.links[].mass", T::number, "link mass").req().above(0, 1e6).with_unit("kg"));
    s.add(Key("model.links[].modes", T::integer, "assumed clamped-free modes (0: a rigid link)").in(0, 6).def(0));
    s.add(Key("model.links[].flexural_rigidity", T::number, "EI of a flexible link").in(0, 1e9).def(0.0).with_unit("N m^2"));
    s.add(Key("model.links[].damping_ratio", T::number, "modal damping ratio of every mode of the link").in(0, 10).def(0.0));
    s.add(Key("model.links[].hub_inertia", T::number, "inertia of the joint hub at the link's base").in(0, 1e6).def(0.0).with_unit("kg m^2"));
    s.add(Key("model.links[].hub_mass", T::number, "mass of the joint hub at the link's base").in(0, 1e6).def(0.0).with_unit("kg"));
    s.add(Key("model.payload_mass", T::number, "tip payload mass (type manipulator)").in(0, 1e6).def(0.0).with_unit("kg"));
    s.add(Key("model.payload_inertia", T::number, "tip payload inertia (type manipulator)").in(0, 1e6).def(0.0).with_unit("kg m^2"));
    s.add(Key("path", T::object, "tip path: rest-to-rest polynomials").req());
    s.add(Key("path.start_deg", T::number_array, "initial tip angles, one per joint").req().in(-1e4, 1e4).items(1, kMaxLinks).with_unit("deg"));
    s.add(Key("path.end_deg", T::number_array, "final tip angles, one per joint").req().in(-1e4, 1e4).items(1, kMaxLinks).with_unit("deg"));
    s.add(Key("path.T", T::number, "motion time").req().above(0, 60).with_unit("s"));
    s.add(Key("path.transition_order", T::integer, "transition order (3: 7th-order polynomial)").in(1, 10).def(3));
    s.add(Key("delta", T::number, "window [-delta, T + delta] for preload and discharge").req().above(0, 30).with_unit("s"));
    s.add(Key("feedback", T::object, "partial state feedback, eq. (20)").req());
    s.add(Key("feedback.F_P", T::number_array, "proportional gains (diagonal), one per joint").req().in(0, 1e4).items(1, kMaxLinks).with_unit("N m/rad"));
    s.add(Key("feedback.F_D", T::number_array, "derivative gains (diagonal), one per joint").req().in(0, 1e3).items(1, kMaxLinks).with_unit("N m s/rad"));
    s.add(Key("feedback.measure", T::string, "joint measure fed back").one_of({"collocated", "coordinates"}).def("collocated"));
    s.add(Key("methods", T::object, "deformation methods to run (at least one)").req());
    s.add(Key("methods.regulation", T::object, "method 1, regulation (Chebyshev collocation)"));
    scenario::add_setting_keys<RegulationSettings>(s, "methods.regulation");
    s.add(Key("methods.fft", T::object, "method 2, iterative FFT"));
    scenario::add_setting_keys<FftSettings>(s, "methods.fft");
    s.add(Key("methods.ilc", T::object, "method 3, iterative learning"));
    scenario::add_setting_keys<IlcSettings>(s, "methods.ilc");
    s.add(Key("perturbation", T::object, "perturbed model for the robustness run"));
    s.add(Key("perturbation.frequency_scale", T::number, "lumped model: modal frequencies scaled by").in(0.1, 10).def(1.1));
    s.add(Key("perturbation.h_scale", T::number, "lumped model: h1, h2 scaled by").in(0.1, 10).def(1.1));
    s.add(Key("perturbation.flexural_rigidity_scale", T::number, "type manipulator: every EI scaled by (frequencies by its square root)").in(0.01, 100).def(1.21));
    s.add(Key("perturbation.payload_scale", T::number, "type manipulator: payload mass scaled by").in(0, 100).def(1.1));
    s.add(Key("simulation", T::object, "CVODE runs of the nonlinear model"));
    s.add(Key("simulation.rtol", T::number, "relative tolerance").in(1e-13, 1e-2).def(1e-9));
    s.add(Key("simulation.atol", T::number, "absolute tolerance").in(1e-16, 1).def(1e-11));
    s.add(Key("simulation.output_step", T::number, "output grid step; (T + 2 delta) / output_step <= 1e5").in(1e-4, 1).def(0.005).with_unit("s"));
    s.add(Key("paper", T::object, "the paper's printed figures, for comparison rows"));
    s.add(Key("paper.ilc_iterations", T::number, "printed value").in(0, 1e6));
    s.add(Key("paper.max_tracking_error_deg", T::number_array, "printed value").in(0, 1e6).items(0, 10).with_unit("deg"));
    s.add(Key("paper.comment", T::text, "free text"));
    return s;
  }();
  return s;
}

/// Every setting of one run, validated.
struct Settings {
  io::Json model;          ///< the lumped model (validated; from the file when "model" names one)
  std::string model_where;  ///< "file: model" or the model file, for messages
  bool manipulator = false;  ///< "type": "manipulator" (an N-link arm from beams), else lumped
  long joints = kJoints;     ///< joints of the arm
  VectorXd start_deg, end_deg, F_P, F_D;
  double T = 0, delta = 0, fscale = 0, hscale = 0, rtol = 0, atol = 0, dt_out = 0;
  double ei_scale = 0, payload_scale = 0;  ///< perturbation of a manipulator
  int order = 0;
  std::string measure;
  std::optional<RegulationSettings> regulation;
  std::optional<FftSettings> fft;
  std::optional<IlcSettings> ilc;
  io::Json paper = io::Json::object();
};

/// Reads and validates `file` (and the model file it names); ScenarioError
/// naming the file, key, value and range.
inline Settings read(const std::string& file) {
  const io::Scenario sc(file, schema());
  Settings s;
  const io::Json jm = sc.json("model");
  if (jm.is_string()) {
    const std::string name = jm.get<std::string>();
    if (name.empty()) sc.fail("model", "an empty file name");
    const std::string path = (std::filesystem::path(file).parent_path() / name).string();
    const io::Scenario m(path, model_schema());  // the model file fits its own schema
    s.model = m.root();
    s.model_where = path;
  } else {
    s.model = jm;
    s.model_where = file + ": model";
    s.manipulator = sc.has("model.type");
    static const char* lumped[] = {"J1", "J2", "h3", "h", "frequency_hz", "damping_ratio", "mode_slope_at_base",
                                   "mode_at_tip", "l1", "l2", "inertia_form", "forearm_mass", "model"};
    if (s.manipulator) {
      if (!sc.has("model.links")) sc.fail("model.type", "needs model.links, the links from base to tip");
      for (const char* k : lumped)
        if (sc.has(std::string("model.") + k))
          sc.fail(std::string("model.") + k, "is a key of the lumped model; an arm of type manipulator takes model.links");
      s.joints = static_cast<long>(s.model.at("links").size());
      for (std::size_t i = 0; i < s.model.at("links").size(); ++i) {
        const io::Json& l = s.model.at("links")[i];
        const int modes = l.value("modes", 0);
        if (modes > 0 && !(l.value("flexural_rigidity", 0.0) > 0))
          sc.fail(flexinv::detail::message("model.links[", i, "].flexural_rigidity"),
                  "must be > 0 for a flexible link (modes > 0)");
      }
    } else {
      for (const char* k : {"links", "payload_mass", "payload_inertia"})
        if (sc.has(std::string("model.") + k))
          sc.fail(std::string("model.") + k, "belongs to an arm of \"type\": \"manipulator\"; add that key or remove this one");
      for (const char* k : {"J1", "J2", "h3", "h", "frequency_hz", "damping_ratio", "mode_slope_at_base", "mode_at_tip",
                            "l1", "l2"})
        if (!sc.has(std::string("model.") + k))
          sc.fail(std::string("model.") + k, "is missing: the lumped two-link model needs it (or give \"type\": \"manipulator\" and links)");
    }
  }
  for (const char* k : {"path.start_deg", "path.end_deg", "feedback.F_P", "feedback.F_D"})
    if (sc.vector(k).size() != s.joints)
      sc.fail(k, flexinv::detail::message("has ", sc.vector(k).size(), " entries; the arm has ", s.joints, " joints"));
  static const char* lumped_perturbation[] = {"perturbation.frequency_scale", "perturbation.h_scale"};
  static const char* arm_perturbation[] = {"perturbation.flexural_rigidity_scale", "perturbation.payload_scale"};
  for (const char* k : s.manipulator ? lumped_perturbation : arm_perturbation)
    if (sc.has(k))
      sc.fail(k, s.manipulator ? "applies to the lumped model; an arm of type manipulator takes flexural_rigidity_scale and payload_scale"
                               : "applies to an arm of type manipulator; the lumped model takes frequency_scale and h_scale");
  s.start_deg = sc.vector("path.start_deg");
  s.end_deg = sc.vector("path.end_deg");
  s.T = sc.number("path.T");
  s.order = sc.integer("path.transition_order");
  s.delta = sc.number("delta");
  s.F_P = sc.vector("feedback.F_P");
  s.F_D = sc.vector("feedback.F_D");
  s.measure = sc.string("feedback.measure");
  s.fscale = sc.number("perturbation.frequency_scale");
  s.hscale = sc.number("perturbation.h_scale");
  s.ei_scale = sc.number("perturbation.flexural_rigidity_scale");
  s.payload_scale = sc.number("perturbation.payload_scale");
  s.rtol = sc.number("simulation.rtol");
  s.atol = sc.number("simulation.atol");
  s.dt_out = sc.number("simulation.output_step");
  if ((s.T + 2 * s.delta) / s.dt_out > kMaxOutputSamples)
    sc.fail("simulation.output_step", "(path.T + 2 delta) / output_step is above the limit 1e5 samples");
  if (!sc.has("methods.regulation") && !sc.has("methods.fft") && !sc.has("methods.ilc"))
    sc.fail("methods", "names no method: give at least one of \"regulation\", \"fft\", \"ilc\"");
  if (sc.has("methods.regulation")) s.regulation = scenario::read_settings<RegulationSettings>(sc, "methods.regulation");
  if (sc.has("methods.fft")) s.fft = scenario::read_settings<FftSettings>(sc, "methods.fft");
  if (sc.has("methods.ilc")) s.ilc = scenario::read_settings<IlcSettings>(sc, "methods.ilc");
  if (sc.has("paper")) s.paper = sc.json("paper");
  return s;
}

}  // namespace flexinv::apps::manipulator_inversion
