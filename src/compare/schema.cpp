// The scenario schema of flexinv-compare and the checks that need no model.
// The method settings' rows come from their field descriptors (settings.hpp,
// scenario/settings.hpp: keys, ranges, defaults written once, beside the
// structs); the other defaults written here are the library's (tests/compare/
// schema.cpp checks them). This unit needs headers only beyond io/, so that the
// fuzz target (fuzz/) builds it without the rest of the library.

#include "flexinv/compare/schema.hpp"

#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/scenario/plant.hpp"
#include "flexinv/scenario/settings.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

namespace flexinv::compare {

namespace {

using io::Key;
using T = io::KeyType;

/// Range (lo, hi): both ends excluded.
Key open(Key k, double lo, double hi) {
  k.in(lo, hi);
  k.min_open = k.max_open = true;
  return k;
}

/// An object row and the free-text "comment" every object takes.
void section(io::Schema& s, const std::string& path, const std::string& doc, bool required = false) {
  Key k(path, T::object, doc);
  if (required) k.req();
  s.add(k);
  s.add(Key(path + ".comment", T::text, "free text"));
}

/// A sweep distribution under `at`: a number (fixed) or {"distribution", ...}.
void add_distribution_keys(io::Schema& s, const std::string& at, const std::string& doc) {
  s.add(Key(at, T::number_or_object, doc + ": a number (fixed) or {\"distribution\": \"fixed\" | \"uniform\" | \"normal\", ...}").above(0, 100).def(1.0));
  s.add(Key(at + ".comment", T::text, "free text"));
  s.add(Key(at + ".distribution", T::string, "the distribution; its keys: fixed value; uniform min, max; normal mean, std, min, max").req().one_of({"fixed", "uniform", "normal"}));
  s.add(Key(at + ".value", T::number, "fixed: the value").above(0, 100).def(1.0));
  s.add(Key(at + ".min", T::number, "uniform: lower end; normal: draws below are redrawn (default mean/1000)").above(0, 100));
  s.add(Key(at + ".max", T::number, "uniform: upper end (>= min); normal: draws above are redrawn (default 1000 x mean)").above(0, 100));
  s.add(Key(at + ".mean", T::number, "normal: mean (min < mean < max)").above(0, 100).def(1.0));
  s.add(Key(at + ".std", T::number, "normal: standard deviation (required there)").in(0, 100));
}

/// A robustness grid under `at`.
void add_grid_keys(io::Schema& s, const std::string& at, const std::string& doc, double lo, double hi, int points) {
  section(s, at, doc);
  s.add(open(Key(at + ".min", T::number, "lowest scale (< 1)"), 0, 1).def(lo));
  s.add(Key(at + ".max", T::number, "highest scale (> 1)").above(1, 100).def(hi));
  s.add(Key(at + ".points", T::integer, "grid points (with an arm: frequency + damping points <= 400)").in(3, 1001).def(points));
}

void add_arm_keys(io::Schema& s) {
  section(s, "arm", "a nonlinear two-link arm instead of a plant (De Luca, Panzieri & Ulivi); excludes plant, true_plant, y1, limits, closed_loop, pseudo_inversion, exact_inversion, measure");
  s.add(Key("arm.model", T::string_or_object, "\"flexarm\" (the FLEXARM preset) or an object of lumped coefficients (keys below)").req());
  // the rows of a lumped model file (flexinv-manipulator-inversion's add_model_keys, apps/), inline here
  const std::string p = "arm.model.";
  s.add(Key(p + "model", T::string, "model kind (preset files)").one_of({"lumped_two_link"}));
  s.add(Key(p + "description", T::text, "free text"));
  s.add(Key(p + "comment", T::text, "free text"));
  s.add(Key(p + "units", T::any, "free-form unit annotations (not read)"));
  s.add(Key(p + "inertia_form", T::string, "full B(q) or B(theta, 0)").one_of({"full", "undeformed"}).def("full"));
  s.add(Key(p + "J1", T::number, "b11 - b12 at theta2 = pi/2").req().above(0, 1e6).with_unit("kg m^2"));
  s.add(Key(p + "J2", T::number, "forearm inertia about joint 2").req().above(0, 1e6).with_unit("kg m^2"));
  s.add(Key(p + "h3", T::number, "coupling of the rigid links (x cos theta2)").req().in(-1e6, 1e6).with_unit("kg m^2"));
  s.add(Key(p + "h", T::number_array, "coupling of joint 1 with each mode").req().in(-1e6, 1e6).items(1, 10));
  s.add(Key(p + "frequency_hz", T::number_array, "mode frequencies, joints held").req().above(0, 1e4).items(1, 10).with_unit("Hz"));
  s.add(Key(p + "damping_ratio", T::number_array, "modal damping ratios").req().in(0, 10).items(1, 10));
  s.add(Key(p + "mode_slope_at_base", T::number_array, "phi_i'(0) per mode").req().in(-1e6, 1e6).items(1, 10).with_unit("rad per unit delta"));
  s.add(Key(p + "mode_at_tip", T::number_array, "phi_i(l2) per mode").req().in(-1e6, 1e6).items(1, 10).with_unit("m per unit delta"));
  s.add(Key(p + "l1", T::number, "first link length").req().above(0, 1e3).with_unit("m"));
  s.add(Key(p + "l2", T::number, "forearm length").req().above(0, 1e3).with_unit("m"));
  s.add(Key(p + "forearm_mass", T::number, "informative").in(0, 1e6).with_unit("kg"));
  section(s, "arm.path", "the rest-to-rest tip move", true);
  s.add(Key("arm.path.start_deg", T::number_array, "tip (= joint at rest) angles before the move, one per joint").req().in(-360, 360).items(2, 2).with_unit("deg"));
  s.add(Key("arm.path.end_deg", T::number_array, "tip angles after the move (every joint moves)").req().in(-360, 360).items(2, 2).with_unit("deg"));
  s.add(Key("arm.path.transition_order", T::integer, "order of the inversion methods' tip path (3: 7th order)").in(1, 10).def(3));
  section(s, "arm.feedback", "the PD loop, eq. (20)", true);
  s.add(Key("arm.feedback.F_P", T::number_array, "proportional gains (diagonal), one per joint").req().above(0, 1e4).items(2, 2).with_unit("N m/rad"));
  s.add(Key("arm.feedback.F_D", T::number_array, "derivative gains (diagonal), one per joint").req().above(0, 1e3).items(2, 2).with_unit("N m s/rad"));
  s.add(Key("arm.feedback.measure", T::string, "joint angles fed back").one_of({"collocated", "coordinates"}).def("collocated"));
  section(s, "arm.limits", "limits of the joint reference and of the torque", true);
  s.add(Key("arm.limits.velocity", T::number_array, "joint-reference speed limits, one per joint").req().above(0, 1e6).items(2, 2).with_unit("rad/s"));
  s.add(Key("arm.limits.acceleration", T::number_array, "joint-reference acceleration limits").req().above(0, 1e6).items(2, 2).with_unit("rad/s^2"));
  s.add(Key("arm.limits.jerk", T::any, "joint-reference jerk limits: 2 entries, each a number in (0, 1e9] or \"inf\" (absent: none)").with_unit("rad/s^3"));
  s.add(Key("arm.limits.torque", T::number_array, "|tau_i| <= torque_i on the true arm").req().above(0, 1e6).items(2, 2).with_unit("N m"));
  section(s, "arm.inversion", "the stable-inversion methods with feedforward torque");
  s.add(Key("arm.inversion.methods", T::string_array, "methods run (in the order fft, ilc, regulation)").one_of({"fft", "ilc", "regulation"}).items(0, 3).def(io::Json::array({"fft", "ilc", "regulation"})));
  s.add(Key("arm.inversion.T", T::number, "motion time of the tip path; upper end of the minimum-time search").above(0, 60).def(2.0).with_unit("s"));
  s.add(Key("arm.inversion.minimum_time", T::boolean, "search the smallest T whose reference and torque respect the limits").def(true));
  s.add(open(Key("arm.inversion.T_tolerance", T::number, "relative bracket width of that search"), 0, 0.5).def(1e-3));
  s.add(Key("arm.inversion.delta", T::number, "FFT/ILC window margin: window [-delta, T + delta]").above(0, 30).def(0.5).with_unit("s"));
  section(s, "arm.inversion.fft", "method 2, iterative FFT");
  scenario::add_setting_keys<inversion::FftSettings>(s, "arm.inversion.fft");
  section(s, "arm.inversion.ilc", "method 3, iterative learning");
  scenario::add_setting_keys<inversion::IlcSettings>(s, "arm.inversion.ilc");
  section(s, "arm.inversion.regulation", "method 1, regulation (Chebyshev collocation)");
  scenario::add_setting_keys<inversion::RegulationSettings>(s, "arm.inversion.regulation");
  section(s, "arm.true_arm", "the arm the methods are measured on: the design arm scaled");
  s.add(Key("arm.true_arm.frequency_scale", T::number, "flexible frequencies x this (stiffness x its square)").in(0.01, 100).def(1.0));
  s.add(Key("arm.true_arm.damping_scale", T::number, "modal damping ratios x this").in(0.01, 100).def(1.0));
  section(s, "arm.simulation", "CVODE runs of the nonlinear arm; (T + 2 delta + tail) / output_step <= 1e5");
  s.add(Key("arm.simulation.rtol", T::number, "relative tolerance of the nominal runs").below(1e-2, 1e-13).def(1e-8));
  s.add(Key("arm.simulation.atol", T::number, "absolute tolerance").in(1e-16, 1).def(1e-10));
  s.add(Key("arm.simulation.output_step", T::number, "sampling step of the measured tip").in(1e-4, 0.1).def(2e-3).with_unit("s"));
  s.add(Key("arm.simulation.tail", T::number, "simulated this long after the command ends").above(0, 600).def(3.0).with_unit("s"));
  s.add(Key("arm.simulation.robustness_rtol", T::number, "rtol of the robustness and sweep runs").below(1e-2, 1e-13).def(1e-6));
}

io::Schema build() {
  io::Schema s{kCompareApp, "1", {}};
  s.add(Key("app", T::string, "the app this file is for").one_of({kCompareApp}));
  s.add(Key("description", T::text, "free text"));
  s.add(Key("comment", T::text, "free text"));
  section(s, "units", "units of the signals, written into the CSV headers");
  s.add(Key("units.command", T::text, "the command (hub angle, or a loop's reference)").def("rad"));
  s.add(Key("units.output", T::text, "the tip output").def("m"));
  s.add(Key("units.input", T::text, "the plant input (default: the command's unit; with closed_loop \"rad\")"));
  s.add(Key("y1", T::number, "tip move (nonzero; required unless arm)").in(-1e3, 1e3).with_unit("m"));
  s.add(Key("plant", T::object, "design plant: zeros+poles or num+den, then at most one of gain/dc_gain/theta_f (required unless arm; with closed_loop the open loop u -> y)"));
  scenario::add_plant_keys(s, "plant");
  s.add(Key("true_plant", T::object, "the plant the methods are measured on (keys as plant; default: plant)"));
  scenario::add_plant_keys(s, "true_plant");
  section(s, "limits", "hub limits (15)-(17) of Piazzi & Visioli (required without closed_loop and arm)");
  s.add(Key("limits.theta_min", T::number, "lowest hub angle (< min(0, theta_f))").req().in(-1e3, 1e3).with_unit("rad"));
  s.add(Key("limits.theta_max", T::number, "highest hub angle (> max(0, theta_f))").req().in(-1e3, 1e3).with_unit("rad"));
  s.add(Key("limits.theta_dot_max", T::number, "hub speed limit").req().in(1e-6, 1e6).with_unit("rad/s"));
  s.add(Key("limits.theta_ddot_max", T::number, "hub acceleration limit").req().in(1e-6, 1e6).with_unit("rad/s^2"));
  s.add(Key("limits.theta_dddot_max", T::number, "hub jerk limit (absent: none)").in(1e-6, 1e9).with_unit("rad/s^3"));
  s.add(open(Key("settle_band", T::number, "settle band relative to the move"), 0, 1).def(0.02));
  section(s, "shaping", "the input shapers on the rigid time-optimal profile");
  s.add(Key("shaping.shapers", T::string_array, "shapers run (default: all seven)").one_of({"zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv"}).items(0, 20));
  s.add(Key("shaping.tolerance", T::number, "residual vibration the EI shapers allow (V_tol; below 1e-6 their design scan fails)").below(0.5, 1e-6).def(0.05));
  s.add(Key("shaping.modes", T::string_or_object_array, "modes shaped for: \"design_plant\" (its complex pole pairs; default), \"design_arm\" (with arm; default there) or [{omega, zeta}, ...]").one_of({"design_plant", "design_arm"}).items(1, 20));
  s.add(Key("shaping.modes[].omega", T::number, "natural frequency").req().above(0, 1e6).with_unit("rad/s"));
  s.add(Key("shaping.modes[].zeta", T::number, "damping ratio").req().below(1, 0));
  s.add(Key("shaping.rescale_rigid_limits", T::boolean, "raise the rigid profile's limits as far as the shaped command respects the real ones").def(true));
  s.add(Key("shaping.max_duration", T::number, "longest shaper taken; a longer one (a very slow mode) is not run, with a note (closed_loop: closed_loop.max_duration)").above(0, 1e4).def(60.0).with_unit("s"));
  s.add(Key("shaping.grid", T::integer, "grid points per factor of that rescaling").in(2, 1000).def(12));
  section(s, "exact_inversion", "Piazzi & Visioli's minimum-time exact inversion (plant scenarios)");
  s.add(Key("exact_inversion.enabled", T::boolean, "run it").def(true));
  s.add(Key("exact_inversion.order", T::integer, "transition order l, >= relative degree").in(1, 12).def(2));
  s.add(Key("exact_inversion.eps0", T::number, "truncation tolerance before the transition").below(1, 1e-14).def(2e-4).with_unit("rad"));
  s.add(Key("exact_inversion.eps1", T::number, "truncation tolerance after the transition").below(1, 1e-14).def(2e-4).with_unit("rad"));
  s.add(Key("exact_inversion.hermite_step", T::number, "widest Hermite piece of the sampled command; search.tau_cap / hermite_step <= 1e7").in(1e-5, 1).def(1e-3).with_unit("s"));
  section(s, "exact_inversion.search", "the minimum-time search");
  scenario::add_setting_keys<inversion::MinTimeSettings<double>>(s, "exact_inversion.search");
  section(s, "closed_loop", "the loop of Jetto, Orsini & Romagnoli around plant; the command is its reference r (excludes limits, true_plant)");
  section(s, "closed_loop.controller", "the controller", true);
  s.add(Key("closed_loop.controller.type", T::string, "controller kind").req().one_of({"state_feedback_with_integrator"}));
  s.add(Key("closed_loop.controller.poles", T::complex_array, "the n + 1 placed closed-loop poles").req().in(-1e6, 1e6).items(1, 41).with_unit("rad/s"));
  s.add(Key("closed_loop.input_bound", T::number, "|u| <= input_bound").req().above(0, 1e9));
  section(s, "closed_loop.reference_shape", "the rigid reference's shape before its time scaling", true);
  s.add(Key("closed_loop.reference_shape.velocity", T::number, "speed").req().in(1e-6, 1e6));
  s.add(Key("closed_loop.reference_shape.acceleration", T::number, "acceleration").req().in(1e-6, 1e6));
  s.add(Key("closed_loop.reference_shape.jerk", T::number, "jerk (absent: none)").in(1e-6, 1e9));
  s.add(Key("closed_loop.peak_step", T::number, "sampling step of the input's peak").in(1e-5, 1).def(1e-3).with_unit("s"));
  s.add(Key("closed_loop.peak_tail", T::number, "u sampled this long after the command (0: 8 time constants of the slowest pole)").in(0, 1e4).def(0.0).with_unit("s"));
  s.add(Key("closed_loop.min_duration", T::number, "shortest rigid reference the time scaling considers").above(0, 1e3).def(1e-2).with_unit("s"));
  s.add(Key("closed_loop.max_duration", T::number, "longest rigid reference the time scaling considers (> min_duration; (max_duration + peak tail) / peak_step <= 1e7)").above(0, 1e4).def(60.0).with_unit("s"));
  section(s, "pseudo_inversion", "Jetto, Orsini & Romagnoli's constrained B-spline pseudo-inversion (needs closed_loop)");
  s.add(Key("pseudo_inversion.enabled", T::boolean, "run it").def(true));
  s.add(Key("pseudo_inversion.control_points", T::integer, "control points l (>= degree + 2); (t_t / t_s') x l <= 5e6").req().in(4, 1000));
  s.add(Key("pseudo_inversion.degree", T::integer, "spline degree d").in(1, 10).def(3));
  s.add(Key("pseudo_inversion.transient_time", T::number, "t_t").req().above(0, 1e5).with_unit("s"));
  s.add(Key("pseudo_inversion.sample_step", T::number, "t_s' (t_t / t_s' an integer <= 20000)").req().above(0, 1e5).with_unit("s"));
  s.add(Key("pseudo_inversion.q1", T::number, "weight Q1").above(0, 1e12).def(1.0));
  s.add(Key("pseudo_inversion.q2", T::number, "weight Q2").above(0, 1e12).def(1.0));
  section(s, "pseudo_inversion.desired", "the desired tip transient y_d", true);
  s.add(Key("pseudo_inversion.desired.type", T::string, "its kind").req().one_of({"s_curve"}));
  s.add(Key("pseudo_inversion.desired.a", T::number, "start of the S-curve (0 <= a < b)").in(0, 1e5).def(0.0).with_unit("s"));
  s.add(Key("pseudo_inversion.desired.b", T::number, "end of the S-curve (< transient_time)").req().in(0, 1e5).with_unit("s"));
  s.add(Key("pseudo_inversion.tighten_rounds", T::integer, "rounds that tighten the bound so the sampled peak of u stays inside it").in(0, 100).def(8));
  add_arm_keys(s);
  section(s, "robustness", "the robustness grids (true plant or arm scaled, every method re-measured)");
  add_grid_keys(s, "robustness.frequency_scale", "frequency scale grid", 0.5, 1.5, 101);
  add_grid_keys(s, "robustness.damping_scale", "damping scale grid (log spaced)", 0.5, 2.0, 31);
  s.add(open(Key("robustness.tolerance", T::number, "residual vibration counted as insensitive"), 0, 1).def(0.05));
  s.add(Key("robustness.overdamped", T::string, "a pole pair scaled to zeta >= 1: an error, or split into two real poles").one_of({"error", "split"}).def("error"));
  section(s, "sweep", "the seeded Monte Carlo sweep over perturbed true plants (or arms)");
  s.add(Key("sweep.runs", T::integer, "runs N (0: none; with an arm <= 2000)").in(0, 100000).def(0));
  s.add(Key("sweep.seed", T::integer, "run k draws from splitmix64(seed, k)").in(0, 9007199254740991.0).def(1));
  add_distribution_keys(s, "sweep.frequency_scale", "scales every pole and zero of the true plant");
  add_distribution_keys(s, "sweep.damping_scale", "scales zeta of every complex pole pair");
  section(s, "measure", "how the responses are sampled (plant scenarios)");
  s.add(Key("measure.max_step", T::number, "largest sampling step (0: 1/60 of the fastest significant mode's period)").in(0, 10).def(0.0).with_unit("s"));
  s.add(Key("measure.horizon", T::number, "give up (not settled) this long after the command ends").above(0, 1e4).def(600.0).with_unit("s"));
  return s;
}

double at(const io::Json& j, const char* a, const char* b, double fallback) {
  if (!j.contains(a) || !j.at(a).contains(b)) return fallback;
  return j.at(a).at(b).get<double>();
}

}  // namespace

const io::Schema& scenario_schema() {
  static const io::Schema s = build();
  return s;
}

void check_scenario(const io::Json& j, const std::string& file) {
  // a file of another app: say so before its keys show up as unknown
  if (j.is_object() && j.contains("app") && j.at("app").is_string() && j.at("app").get<std::string>() != kCompareApp)
    throw ScenarioError(detail::message(file, ": app = \"", j.at("app").get<std::string>(),
                                        "\": this file is for another app (expected \"", kCompareApp, "\")"));
  // sections that exclude each other (before their keys are checked)
  if (j.is_object() && j.contains("arm"))
    for (const char* k : {"plant", "true_plant", "y1", "limits", "closed_loop", "pseudo_inversion", "exact_inversion", "measure"})
      if (j.contains(k))
        throw ScenarioError(detail::message(file, ": '", k, "' does not apply with arm (the arm block holds the ",
                                            "model, the move, the limits and the inversion; the true arm is ",
                                            "arm.true_arm); remove it"));
  if (j.is_object() && j.contains("closed_loop"))
    for (const char* k : {"limits", "true_plant"})
      if (j.contains(k))
        throw ScenarioError(detail::message(file, ": '", k, "' does not apply with closed_loop (the limit is ",
                                            "closed_loop.input_bound on |u|, the reference's shape is ",
                                            "closed_loop.reference_shape; the true plant is the design loop); remove it"));
  io::validate(j, scenario_schema(), file);
  const auto fail = [&](const std::string& key, const io::Json& v, const std::string& what) {
    throw ScenarioError(detail::message(file, ": ", key, " = ", v.dump(), ": ", what));
  };
  if (j.contains("pseudo_inversion")) {
    const io::Json& p = j.at("pseudo_inversion");
    const double tt = p.at("transient_time").get<double>(), ts = p.at("sample_step").get<double>();
    const double n = tt / ts;
    if (!(n <= 20000))
      fail("pseudo_inversion.sample_step", p.at("sample_step"),
           detail::message("transient_time / sample_step = ", n, ": at most 20000 samples of the transient"));
    if (n * p.at("control_points").get<double>() > 5e6)
      fail("pseudo_inversion.control_points", p.at("control_points"),
           detail::message("(transient_time / sample_step) x control_points = ", n * p.at("control_points").get<double>(),
                           ": at most 5e6 (the design matrix)"));
  }
  if (j.contains("closed_loop")) {
    // the loop's eigenvalues are the placed poles: stable, and the input's peak is sampled for
    // 8 time constants of the slowest one (or peak_tail) at peak_step
    const io::Json& cl = j.at("closed_loop");
    const io::Json& poles = cl.at("controller").at("poles");
    double slowest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < poles.size(); ++i) {
      const double re = poles[i].is_number() ? poles[i].get<double>() : poles[i][0].get<double>();
      if (!(re < 0))
        fail(detail::message("closed_loop.controller.poles[", i, "]"), poles[i],
             "the placed poles must lie in the open left half-plane (a stable loop)");
      slowest = std::min(slowest, -re);
    }
    // distinct: a repeated placed pole is a defective eigenvalue of the loop, computed as a
    // pair split by about sqrt(eps) (a spurious slow "mode" and residues near 1/sqrt(eps))
    auto pole = [&](std::size_t i) {
      return poles[i].is_number() ? std::complex<double>(poles[i].get<double>(), 0)
                                  : std::complex<double>(poles[i][0].get<double>(), poles[i][1].get<double>());
    };
    for (std::size_t i = 0; i < poles.size(); ++i)
      for (std::size_t k = 0; k < i; ++k)
        if (std::abs(pole(i) - pole(k)) <= 1e-6 * std::max(1.0, std::abs(pole(i))))
          fail(detail::message("closed_loop.controller.poles[", i, "]"), poles[i],
               detail::message("repeats poles[", k, "] (within 1e-6 relative): the placed poles must be distinct ",
                               "(the modal measurement needs simple poles); move one of them"));
    const double step = cl.contains("peak_step") ? cl.at("peak_step").get<double>() : 1e-3;
    const double tail = cl.contains("peak_tail") && cl.at("peak_tail").get<double>() > 0 ? cl.at("peak_tail").get<double>()
                                                                                        : 8 / slowest;
    const double dmin = cl.contains("min_duration") ? cl.at("min_duration").get<double>() : 1e-2;
    const double dmax = cl.contains("max_duration") ? cl.at("max_duration").get<double>() : 60;
    if (!(dmax > dmin))
      fail("closed_loop.max_duration", io::Json(dmax),
           detail::message("must be > closed_loop.min_duration (", dmin, ")"));
    // every peak evaluation of the time scaling samples the slowest reference considered plus the tail
    if (!((dmax + tail) / step <= 1e7))
      fail("closed_loop.peak_step", io::Json(step),
           detail::message("the input's peak sampled over ", dmax + tail, " s (max_duration ", dmax,
                           " s of the slowest reference considered, plus peak_tail or 8 time constants of the ",
                           "slowest placed pole) at this step is ", (dmax + tail) / step, " samples: at most 1e7"));
  }
  if (j.contains("exact_inversion")) {
    const io::Json& e = j.at("exact_inversion");
    const auto search = scenario::read_settings<inversion::MinTimeSettings<double>>(
        e.contains("search") ? e.at("search") : io::Json(), file, "exact_inversion.search");  // its relations
    const double cap = search.tau_cap;
    const double h = e.contains("hermite_step") ? e.at("hermite_step").get<double>() : 1e-3;
    if (cap / h > 1e7 * (1 + 1e-12))
      fail("exact_inversion.hermite_step", io::Json(h),
           detail::message("search.tau_cap / hermite_step = ", cap / h, ": at most 1e7 Hermite pieces"));
  }
  if (j.contains("arm")) {
    const io::Json& a = j.at("arm");
    const double T = at(a, "inversion", "T", 2.0), delta = at(a, "inversion", "delta", 0.5);
    const double step = at(a, "simulation", "output_step", 2e-3), tail = at(a, "simulation", "tail", 3.0);
    const double n = (T + 2 * delta + tail) / step;
    if (!(n <= 1e5))
      fail("arm.simulation.output_step", io::Json(step),
           detail::message("(T + 2 delta + tail) / output_step = ", n, ": at most 1e5 output samples"));
    const io::Json iv = a.contains("inversion") ? a.at("inversion") : io::Json::object();
    auto method = [&](const char* m) { return iv.contains(m) ? iv.at(m) : io::Json(); };
    (void)scenario::read_settings<inversion::FftSettings>(method("fft"), file, "arm.inversion.fft");  // relations
    (void)scenario::read_settings<inversion::IlcSettings>(method("ilc"), file, "arm.inversion.ilc");
    (void)scenario::read_settings<inversion::RegulationSettings>(method("regulation"), file, "arm.inversion.regulation");
    if (j.contains("sweep") && j.at("sweep").contains("runs") && j.at("sweep").at("runs").get<long>() > 2000)
      fail("sweep.runs", j.at("sweep").at("runs"), "with an arm at most 2000 runs (each a CVODE run per method)");
    long points = 0;
    for (const char* g : {"frequency_scale", "damping_scale"})
      points += j.contains("robustness") && j.at("robustness").contains(g) && j.at("robustness").at(g).contains("points")
                    ? j.at("robustness").at(g).at("points").get<long>()
                    : (g[0] == 'f' ? 101 : 31);
    if (points > 400)
      fail("robustness.frequency_scale.points", io::Json(points),
           "with an arm frequency + damping points at most 400 (each a CVODE run per method)");
  }
}

}  // namespace flexinv::compare
