// Strict reading of the comparison's scenario files: check_scenario (the
// schema, compare/schema.hpp) first, then the relations that need the models.

#include "flexinv/compare/scenario.hpp"

#include "flexinv/compare/arm.hpp"
#include "flexinv/compare/schema.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/scenario/arm.hpp"
#include "flexinv/scenario/plant.hpp"
#include "flexinv/scenario/settings.hpp"

#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>

namespace flexinv::compare {

namespace {

using io::Json;

/// ScenarioError unless every key of j is in `allowed` ("comment" always is).
void check_keys(const Json& j, const std::string& where, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) throw ScenarioError(detail::message(where, " must be a JSON object (got ", j.dump(), ")"));
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = it.key() == "comment";
    for (const char* a : allowed) ok = ok || it.key() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw ScenarioError(detail::message(where, ": unknown key '", it.key(), "'; expected one of: ", list,
                                          " (or comment)"));
    }
  }
}

double number(const Json& j, const std::string& key, const std::string& where) {
  const double v = io::get<double>(j, key, where);
  if (!std::isfinite(v)) throw ScenarioError(detail::message(where, ": ", key, " must be finite (got ", v, ")"));
  return v;
}
double number_or(const Json& j, const std::string& key, double fallback, const std::string& where) {
  return j.contains(key) ? number(j, key, where) : fallback;
}
double positive(const Json& j, const std::string& key, double fallback, const std::string& where) {
  const double v = number_or(j, key, fallback, where);
  if (!(v > 0))
    throw ScenarioError(detail::message(where, ": ", key, " must be > 0 (got ", v, ")"));
  return v;
}
long integer_or(const Json& j, const std::string& key, long fallback, long min, const std::string& where) {
  if (!j.contains(key)) return fallback;
  const Json& v = j.at(key);
  if (!v.is_number_integer())
    throw ScenarioError(detail::message(where, ": ", key, " must be an integer (got ", v.dump(), ")"));
  const long x = v.get<long>();
  if (x < min) throw ScenarioError(detail::message(where, ": ", key, " must be >= ", min, " (got ", x, ")"));
  return x;
}
bool boolean_or(const Json& j, const std::string& key, bool fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_boolean())
    throw ScenarioError(detail::message(where, ": ", key, " must be true or false (got ", j.at(key).dump(), ")"));
  return j.at(key).get<bool>();
}

Distribution parse_distribution(const Json& j, const std::string& where) {
  Distribution d;
  if (j.is_number()) {
    d.a = d.b = j.get<double>();
    return d;
  }
  const std::string type = io::get<std::string>(j, "distribution", where);
  if (type == "fixed") {
    check_keys(j, where, {"distribution", "value"});
    d.a = d.b = positive(j, "value", 1, where);
  } else if (type == "uniform") {
    check_keys(j, where, {"distribution", "min", "max"});
    d.type = Distribution::Type::Uniform;
    d.a = positive(j, "min", 1, where);
    d.b = positive(j, "max", 1, where);
    if (!(d.b >= d.a))
      throw ScenarioError(detail::message(where, ": max must be >= min (got min ", d.a, ", max ", d.b, ")"));
  } else if (type == "normal") {
    check_keys(j, where, {"distribution", "mean", "std", "min", "max"});
    d.type = Distribution::Type::Normal;
    d.a = positive(j, "mean", 1, where);
    d.b = number(j, "std", where);
    if (!(d.b >= 0)) throw ScenarioError(detail::message(where, ": std must be >= 0 (got ", d.b, ")"));
    d.lo = positive(j, "min", 1e-3 * d.a, where);
    d.hi = positive(j, "max", 1e3 * d.a, where);
    if (!(d.lo < d.a && d.a < d.hi))
      throw ScenarioError(detail::message(where, ": need min < mean < max (got ", d.lo, ", ", d.a, ", ", d.hi, ")"));
  } else {
    throw ScenarioError(detail::message(where, ": distribution '", type,
                                        "' is unknown; expected fixed, uniform or normal"));
  }
  return d;
}


/// A vector of `n` entries, each finite and > 0 (or +inf when allow_inf; "inf" as a string).
VectorXd positive_vector(const Json& j, const std::string& key, Eigen::Index n, const std::string& where,
                         bool allow_inf = false) {
  if (!j.contains(key)) throw ScenarioError(detail::message(where, ": ", key, " is required (one entry per joint)"));
  const Json& a = j.at(key);
  if (!a.is_array() || Eigen::Index(a.size()) != n)
    throw ScenarioError(detail::message(where, ": ", key, " must be an array of ", n, " numbers (one per joint; got ",
                                        a.dump(), ")"));
  VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Json& x = a[std::size_t(i)];
    if (allow_inf && x.is_string() && x.get<std::string>() == "inf") {
      v[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    if (!x.is_number())
      throw ScenarioError(detail::message(where, ": ", key, "[", i, "] must be a number", allow_inf ? " or \"inf\"" : "",
                                          " (got ", x.dump(), ")"));
    v[i] = x.get<double>();
    if (!(std::isfinite(v[i]) && v[i] > 0))
      throw ScenarioError(detail::message(where, ": ", key, "[", i, "] must be finite and > 0 (got ", v[i], ")"));
  }
  return v;
}

/// The "arm" block (ArmSpec); every value checked, the models built once to validate them.
void parse_arm(const Json& j, const std::string& where, ArmSpec& a) {
  a.enabled = true;
  {
    if (!j.contains("model")) throw ScenarioError(where + ": model is required (\"flexarm\" or an object of lumped coefficients)");
    const Json& m = j.at("model");
    try {
      if (m.is_string()) {
        if (m.get<std::string>() != "flexarm")
          throw ScenarioError(detail::message(where, ": model is '", m.get<std::string>(),
                                              "'; expected \"flexarm\" (the preset) or an object of lumped coefficients "
                                              "(the schema of scenarios/flexarm.json)"));
        a.design = model::flexarm_parameters();
      } else if (m.is_object()) {
        a.design = scenario::lumped_parameters_from_json(m, where + ": model");
      } else {
        throw ScenarioError(where + ": model must be \"flexarm\" or an object of lumped coefficients");
      }
      a.design.validate();
    } catch (const ScenarioError&) {
      throw;
    } catch (const Error& e) {
      throw ScenarioError(where + ": model: " + e.what());
    }
  }
  const Eigen::Index n = 2;  // the lumped two-link arm
  {
    const std::string w = where + ": path";
    const Json& p = io::get<Json>(j, "path", where);
    a.start = io::get_vector(p, "start_deg", w) * (M_PI / 180);
    a.end = io::get_vector(p, "end_deg", w) * (M_PI / 180);
    if (a.start.size() != n || a.end.size() != n)
      throw ScenarioError(detail::message(w, ": start_deg and end_deg need ", n, " entries (one per joint; got ",
                                          a.start.size(), " and ", a.end.size(), ")"));
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!std::isfinite(a.start[i]) || !std::isfinite(a.end[i]))
        throw ScenarioError(detail::message(w, ": start_deg and end_deg must be finite"));
      if (a.end[i] == a.start[i])
        throw ScenarioError(detail::message(w, ": joint ", i + 1, " does not move (start_deg = end_deg = ",
                                            a.start[i] * 180 / M_PI, "); every joint needs a nonzero move"));
    }
    a.transition_order = int(integer_or(p, "transition_order", 3, 1, w));
    if (a.transition_order > 10)
      throw ScenarioError(detail::message(w, ": transition_order must be in [1, 10] (got ", a.transition_order, ")"));
  }
  {
    const std::string w = where + ": feedback";
    const Json& f = io::get<Json>(j, "feedback", where);
    a.F_P = positive_vector(f, "F_P", n, w).asDiagonal();
    a.F_D = positive_vector(f, "F_D", n, w).asDiagonal();
    const std::string ms = io::get_or<std::string>(f, "measure", "collocated", w);
    if (ms != "collocated" && ms != "coordinates")
      throw ScenarioError(detail::message(w, ": measure is '", ms, "'; expected \"collocated\" or \"coordinates\""));
    a.measure = ms == "collocated" ? sim::JointMeasure::collocated : sim::JointMeasure::coordinates;
  }
  {
    const std::string w = where + ": limits";
    const Json& l = io::get<Json>(j, "limits", where);
    a.velocity = positive_vector(l, "velocity", n, w);
    a.acceleration = positive_vector(l, "acceleration", n, w);
    a.jerk = l.contains("jerk") ? positive_vector(l, "jerk", n, w, true)
                                : VectorXd::Constant(n, std::numeric_limits<double>::infinity());
    a.torque = positive_vector(l, "torque", n, w);
  }
  {
    const std::string w = where + ": inversion";
    const Json iv = io::get_or<Json>(j, "inversion", Json::object(), where);
    if (iv.contains("methods")) {
      if (!iv.at("methods").is_array()) throw ScenarioError(w + ": methods must be an array of names");
      for (const auto& m : iv.at("methods")) {
        const std::string name = m.is_string() ? m.get<std::string>() : m.dump();
        if (name != "fft" && name != "ilc" && name != "regulation")
          throw ScenarioError(detail::message(w, ": methods: '", name, "' is unknown; expected fft, ilc or regulation"));
        a.inversion_methods.push_back(name);
      }
    } else {
      a.inversion_methods = {"fft", "ilc", "regulation"};
    }
    a.T = positive(iv, "T", 2.0, w);
    a.minimum_time = boolean_or(iv, "minimum_time", true, w);
    a.T_tolerance = positive(iv, "T_tolerance", 1e-3, w);
    if (!(a.T_tolerance < 0.5)) throw ScenarioError(detail::message(w, ": T_tolerance must be < 0.5 (got ", a.T_tolerance, ")"));
    a.delta = positive(iv, "delta", 0.5, w);
    // the method settings (validated by check_scenario against their descriptors' rows)
    auto method = [&](const char* m) { return iv.contains(m) ? iv.at(m) : Json(); };
    a.fft = scenario::read_settings(method("fft"), where, "inversion.fft", a.fft);
    a.ilc = scenario::read_settings(method("ilc"), where, "inversion.ilc", a.ilc);
    a.regulation = scenario::read_settings(method("regulation"), where, "inversion.regulation", a.regulation);
  }
  {
    const std::string w = where + ": true_arm";
    const Json t = io::get_or<Json>(j, "true_arm", Json::object(), where);
    a.true_frequency_scale = positive(t, "frequency_scale", 1, w);
    a.true_damping_scale = positive(t, "damping_scale", 1, w);
    try {
      a.true_arm = perturbed_arm(a.design, a.true_frequency_scale, a.true_damping_scale);
    } catch (const Error& e) {
      throw ScenarioError(w + ": " + e.what());
    }
  }
  {
    const std::string w = where + ": simulation";
    const Json si = io::get_or<Json>(j, "simulation", Json::object(), where);
    a.cvode.rtol = positive(si, "rtol", 1e-8, w);
    a.cvode.atol = positive(si, "atol", 1e-10, w);
    a.output_step = positive(si, "output_step", 2e-3, w);
    a.tail = positive(si, "tail", 3, w);
    a.robustness_rtol = positive(si, "robustness_rtol", 1e-6, w);
    if (!(a.robustness_rtol < 1e-2))
      throw ScenarioError(detail::message(w, ": robustness_rtol must be < 1e-2 (got ", a.robustness_rtol, ")"));
    if (!(a.cvode.rtol < 1e-2)) throw ScenarioError(detail::message(w, ": rtol must be < 1e-2 (got ", a.cvode.rtol, ")"));
    if (!(a.output_step <= 0.1)) throw ScenarioError(detail::message(w, ": output_step must be <= 0.1 s (got ", a.output_step, ")"));
    if (!(a.tail <= 600)) throw ScenarioError(detail::message(w, ": tail must be <= 600 s (got ", a.tail, ")"));
  }
}

}  // namespace

double Distribution::draw(double u1, double u2) const {
  switch (type) {
    case Type::Fixed: return a;
    case Type::Uniform: return a + (b - a) * u1;
    case Type::Normal: return a + b * std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  return a;
}

inversion::ZpkPlant<double> perturbed(const inversion::ZpkPlant<double>& g, double kf, double kd, Overdamped ov) {
  detail::require_positive("perturbed: frequency scale", kf);
  detail::require_positive("perturbed: damping scale", kd);
  const double g0 = g.dc_gain();
  CVector<double> z = g.zeros * kf, p = g.poles;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    std::complex<double> q = p[i] * kf;
    if (std::imag(q) != 0) {
      const double w = std::abs(q), zeta = -std::real(q) / w * kd;
      if (ov == Overdamped::split && zeta > 1) {  // the upper member takes the slow root, the lower one the fast
        const double r = std::sqrt(zeta * zeta - 1);
        q = std::complex<double>(-w * (std::imag(q) > 0 ? zeta - r : zeta + r), 0.0);
      } else {
        detail::require(zeta < 1, "perturbed: damping scale ", kd, " makes the pole pair ", p[i],
                        " overdamped (zeta = ", zeta, "); use a smaller damping scale",
                        ov == Overdamped::error ? " or robustness.overdamped = \"split\"" : "");
        q = std::complex<double>(-zeta * w, std::copysign(w * std::sqrt(1 - zeta * zeta), std::imag(q)));
      }
    }
    p[i] = q;
  }
  return inversion::ZpkPlant<double>::with_dc_gain(z, p, g0);
}

inversion::ZpkPlant<double> close_loop(ClosedLoopSpec& cl) {
  const auto& g = cl.open_loop;
  g.validate();
  // balanced first (an exact similarity by powers of two): the companion realization of
  // Jetto, Orsini & Romagnoli's (36) has entries up to 9e7
  const lti::StateSpace<double> plant =
      lti::balanced(lti::to_state_space(lti::TransferFunction<double>::from_zpk(g.zeros, g.poles, g.gain)));
  const auto servo = lti::servo_design(plant, cl.poles);
  cl.loop = servo.closed_loop;
  MatrixXd acl = cl.loop.A;
  lti::balance(acl);  // eigenvalues of the balanced matrix (similar): accurate to rounding
  const CVector<double> p = Eigen::EigenSolver<MatrixXd>(acl, false).eigenvalues();
  // gains matched to the state space at s0 (away from every pole): W(s0) = C (s0 I − A)⁻¹ B
  const std::complex<double> s0(0.37, 1.3);
  const Eigen::MatrixXcd res = (s0 * Eigen::MatrixXcd::Identity(acl.rows(), acl.cols()) - cl.loop.A.cast<std::complex<double>>())
                                   .partialPivLu()
                                   .solve(cl.loop.B.cast<std::complex<double>>());
  const Eigen::MatrixXcd w = cl.loop.C.cast<std::complex<double>>() * res;
  auto with_value = [&](const CVector<double>& z, std::complex<double> ws0) {
    inversion::ZpkPlant<double> h{z, p, 1.0};
    h.gain = std::real(ws0 / h(s0));
    h.validate();
    return h;
  };
  cl.to_input = with_value(g.poles, w(1, 0));
  return with_value(g.zeros, w(0, 0));
}

CompareScenario parse_scenario(const Json& j, const std::string& where) {
  check_scenario(j, where);  // types, ranges, unknown keys, work limits: before any model is built
  const io::Scenario sc(j, where, scenario_schema());  // the readers of the scenario layer
  auto plant = [&](const char* at, double y1) { return scenario::build_plant(scenario::read_plant(sc, at), y1); };
  CompareScenario s;
  if (j.contains("app") && io::get<std::string>(j, "app", where) != "flexinv-compare")
    throw ScenarioError(detail::message(where, ": app is '", j.at("app").get<std::string>(),
                                        "'; this file is for another app (expected flexinv-compare)"));
  s.description = io::get_or<std::string>(j, "description", "", where);
  if (j.contains("arm")) {
    for (const char* k : {"plant", "true_plant", "y1", "limits", "closed_loop", "pseudo_inversion", "exact_inversion", "measure"})
      if (j.contains(k))
        throw ScenarioError(detail::message(where, ": '", k, "' does not apply with arm (the arm block holds the ",
                                            "model, the move, the limits and the inversion; the true arm is ",
                                            "arm.true_arm); remove it"));
    parse_arm(j.at("arm"), where + ": arm", s.arm);
    s.exact_inversion = false;
    s.y1 = 1;  // unused: every tip's move is arm.end - arm.start
  } else {
    s.y1 = number(j, "y1", where);
    if (s.y1 == 0) throw ScenarioError(where + ": y1 must be nonzero (got 0): nothing to move");
  }
  if (j.contains("closed_loop")) {
    const std::string w = where + ": closed_loop";
    const Json& cj = j.at("closed_loop");
    for (const char* k : {"limits", "true_plant"})
      if (j.contains(k))
        throw ScenarioError(detail::message(where, ": '", k, "' does not apply with closed_loop (the limit is ",
                                            "closed_loop.input_bound on |u|, the reference's shape is ",
                                            "closed_loop.reference_shape; the true plant is the design loop); remove it"));
    auto& cl = s.closed_loop;
    cl.enabled = true;
    cl.open_loop = plant("plant", s.y1);
    {
      const std::string wc = w + ": controller";
      const Json& c = io::get<Json>(cj, "controller", w);
      const std::string type = io::get<std::string>(c, "type", wc);
      if (type != "state_feedback_with_integrator")
        throw ScenarioError(detail::message(wc, ": type is '", type, "'; expected \"state_feedback_with_integrator\""));
      cl.poles = io::get_complex_vector(c, "poles", wc);
    }
    cl.input_bound = positive(cj, "input_bound", 0, w);
    if (!cj.contains("input_bound")) throw ScenarioError(w + ": input_bound is required (|u| <= input_bound)");
    cl.peak_step = positive(cj, "peak_step", cl.peak_step, w);
    cl.peak_tail = number_or(cj, "peak_tail", 0, w);
    cl.min_duration = positive(cj, "min_duration", cl.min_duration, w);
    cl.max_duration = positive(cj, "max_duration", cl.max_duration, w);
    if (cl.peak_tail < 0) throw ScenarioError(detail::message(w, ": peak_tail must be >= 0 (got ", cl.peak_tail, ")"));
    try {
      s.design = close_loop(cl);
    } catch (const Error& e) {
      throw ScenarioError(w + ": controller: " + e.what());
    }
    s.true_plant = s.design;
    const std::string ws = w + ": reference_shape";
    const Json& rs = io::get<Json>(cj, "reference_shape", w);
    if (!rs.contains("velocity") || !rs.contains("acceleration"))
      throw ScenarioError(ws + ": velocity and acceleration are required (the rigid reference's shape before its time scaling)");
    s.limits.theta_min = -1e300;
    s.limits.theta_max = 1e300;
    s.limits.theta_dot_max = positive(rs, "velocity", 1, ws);
    s.limits.theta_ddot_max = positive(rs, "acceleration", 1, ws);
    s.limits.theta_dddot_max = rs.contains("jerk") ? positive(rs, "jerk", 1, ws) : std::numeric_limits<double>::infinity();
  } else if (!s.arm.enabled) {
    s.design = plant("plant", s.y1);
    s.true_plant = j.contains("true_plant") ? plant("true_plant", s.y1) : s.design;
  }
  if (j.contains("pseudo_inversion")) {
    const std::string w = where + ": pseudo_inversion";
    const Json& pj = j.at("pseudo_inversion");
    auto& ps = s.pseudo;
    ps.enabled = boolean_or(pj, "enabled", true, w);
    if (ps.enabled && !s.closed_loop.enabled)
      throw ScenarioError(w + ": the pseudo-inversion needs a closed_loop block (it shapes the loop's reference)");
    auto& st = ps.settings;
    for (const char* k : {"control_points", "transient_time", "sample_step"})
      if (!pj.contains(k)) throw ScenarioError(detail::message(w, ": ", k, " is required"));
    st.control_points = int(integer_or(pj, "control_points", 0, 4, w));
    st.degree = int(integer_or(pj, "degree", st.degree, 1, w));
    st.transient_time = positive(pj, "transient_time", 1, w);
    st.sample_step = positive(pj, "sample_step", 1, w);
    st.q1 = positive(pj, "q1", st.q1, w);
    st.q2 = positive(pj, "q2", st.q2, w);
    st.effort_bound = inversion::EffortBound::samples;
    st.u_min = -s.closed_loop.input_bound;
    st.u_max = s.closed_loop.input_bound;
    ps.tighten_rounds = int(integer_or(pj, "tighten_rounds", ps.tighten_rounds, 0, w));
    const std::string wd = w + ": desired";
    const Json& d = io::get<Json>(pj, "desired", w);
    const std::string type = io::get<std::string>(d, "type", wd);
    if (type != "s_curve") throw ScenarioError(detail::message(wd, ": type is '", type, "'; expected \"s_curve\""));
    ps.desired_a = number_or(d, "a", 0, wd);
    ps.desired_b = number(d, "b", wd);
    if (!(ps.desired_a >= 0 && ps.desired_b > ps.desired_a && ps.desired_b < st.transient_time))
      throw ScenarioError(detail::message(wd, ": need 0 <= a < b < transient_time (got a ", ps.desired_a, ", b ",
                                          ps.desired_b, ", transient_time ", st.transient_time, ")"));
  }
  if (!s.closed_loop.enabled && !s.arm.enabled) {
    const std::string w = where + ": limits";
    const Json& l = io::get<Json>(j, "limits", where);
    s.limits.theta_min = number(l, "theta_min", w);
    s.limits.theta_max = number(l, "theta_max", w);
    s.limits.theta_dot_max = positive(l, "theta_dot_max", 1, w);
    s.limits.theta_ddot_max = positive(l, "theta_ddot_max", 1, w);
    if (!l.contains("theta_dot_max") || !l.contains("theta_ddot_max"))
      throw ScenarioError(w + ": theta_dot_max and theta_ddot_max are required");
    s.limits.theta_dddot_max = l.contains("theta_dddot_max") ? positive(l, "theta_dddot_max", 1, w)
                                                              : std::numeric_limits<double>::infinity();
    const double thf = s.theta_f();
    if (!(s.limits.theta_min < std::min(0.0, thf) && s.limits.theta_max > std::max(0.0, thf)))
      throw ScenarioError(detail::message(w, ": need theta_min < min(0, theta_f) and theta_max > max(0, theta_f) "
                                          "with theta_f = y1/G(0) = ", thf, " (got theta_min ", s.limits.theta_min,
                                          ", theta_max ", s.limits.theta_max, ")"));
  }
  s.settle_band = number_or(j, "settle_band", 0.02, where);
  if (!(s.settle_band > 0 && s.settle_band < 1))
    throw ScenarioError(detail::message(where, ": settle_band must be in (0, 1) (got ", s.settle_band, ")"));
  s.measure.settle_band = s.settle_band;

  const Json sh = io::get_or<Json>(j, "shaping", Json::object(), where);
  {
    const std::string w = where + ": shaping";
    if (sh.contains("shapers")) {
      if (!sh.at("shapers").is_array()) throw ScenarioError(w + ": shapers must be an array of names");
      for (const auto& n : sh.at("shapers")) {
        if (!n.is_string()) throw ScenarioError(detail::message(w, ": shapers: ", n.dump(), " is not a name"));
        try {
          s.shapers.push_back(shaping::parse_shaper_type(n.get<std::string>()));
        } catch (const InvalidArgument& e) {
          throw ScenarioError(w + ": shapers: " + e.what());
        }
      }
    } else {
      s.shapers.assign(shaping::all_shaper_types.begin(), shaping::all_shaper_types.end());
    }
    s.shaping.ei.tolerance = number_or(sh, "tolerance", 0.05, w);
    if (!(s.shaping.ei.tolerance > 0 && s.shaping.ei.tolerance < 0.5))
      throw ScenarioError(detail::message(w, ": tolerance must be in (0, 0.5) (got ", s.shaping.ei.tolerance, ")"));
    s.shaped.rescale_rigid_limits = boolean_or(sh, "rescale_rigid_limits", true, w);
    s.shaped.grid = int(integer_or(sh, "grid", s.shaped.grid, 2, w));
    s.shaped.max_duration = positive(sh, "max_duration", s.shaped.max_duration, w);
    const Json modes = sh.contains("modes") ? sh.at("modes") : Json(s.arm.enabled ? "design_arm" : "design_plant");
    if (s.arm.enabled && modes.is_string()) {
      if (modes.get<std::string>() != "design_arm")
        throw ScenarioError(detail::message(w, ": modes is '", modes.get<std::string>(),
                                            "'; with an arm expected \"design_arm\" or an array of {omega, zeta}"));
      try {
        const model::LumpedArm arm(s.arm.design);
        s.modes = arm_design_modes(arm, s.arm.start, s.arm.F_P, s.arm.F_D, s.arm.measure);
      } catch (const Error& e) {
        throw ScenarioError(w + ": modes: " + e.what());
      }
      s.modes_source = "design_arm: every complex pole pair of the design arm linearized at rest at the start "
                       "configuration and closed by the PD loop (reference theta_d -> tip)";
    } else if (modes.is_string()) {
      s.modes_source = "design_plant: the design plant's complex pole pairs";
      if (modes.get<std::string>() != "design_plant")
        throw ScenarioError(detail::message(w, ": modes is '", modes.get<std::string>(),
                                            "'; expected \"design_plant\" or an array of {omega, zeta}"));
      for (Eigen::Index i = 0; i < s.design.poles.size(); ++i)
        if (std::imag(s.design.poles[i]) > 0) s.modes.push_back(shaping::Mode<double>::from_pole(s.design.poles[i]));
      if (s.modes.empty()) throw ScenarioError(w + ": the design plant has no complex pole pair to shape for; give modes");
    } else if (modes.is_array()) {
      for (std::size_t i = 0; i < modes.size(); ++i) {
        const std::string wm = detail::message(w, ": modes[", i, "]");
        shaping::Mode<double> m{positive(modes[i], "omega", 1, wm), number(modes[i], "zeta", wm)};
        if (!modes[i].contains("omega")) throw ScenarioError(wm + ": omega is required");
        if (!(m.zeta >= 0 && m.zeta < 1))
          throw ScenarioError(detail::message(wm, ": zeta must be in [0, 1) (got ", m.zeta, ")"));
        s.modes.push_back(m);
      }
      if (s.modes.empty()) throw ScenarioError(w + ": modes is empty");
      s.modes_source = "given in the scenario (shaping.modes)";
    } else {
      throw ScenarioError(w + ": modes must be \"design_plant\" or an array of {omega, zeta}");
    }
  }

  const Json ei = io::get_or<Json>(j, "exact_inversion", Json::object(), where);
  {
    const std::string w = where + ": exact_inversion";
    s.exact_inversion = boolean_or(ei, "enabled", true, w);
    s.inversion.order = int(integer_or(ei, "order", 2, 1, w));
    if (s.exact_inversion && !s.arm.enabled) {
      // Proposition 1 of Piazzi & Visioli: θ ∈ C^(l − r), so the acceleration (jerk) limit needs
      // l ≥ r + 2 (+ 3); checked here, before any work, where the inversion applies at all
      std::optional<inversion::InverseExpansion<double>> e;
      try {
        e.emplace(inversion::InverseExpansion<double>::from_plant(s.design));
      } catch (const NotApplicable&) {
        // the run notes that the exact inversion does not apply (zeros on the imaginary axis, ...)
      }
      const int need = e ? e->relative_degree + (s.limits.has_jerk() ? 3 : 2) : 0;
      if (e && s.inversion.order < need)
        throw ScenarioError(detail::message(where, ": exact_inversion.order = ", s.inversion.order,
                                            ": too low: the design plant has relative degree ", e->relative_degree,
                                            ", so the ", s.limits.has_jerk() ? "jerk" : "acceleration",
                                            " limit needs order >= ", need,
                                            " (Piazzi & Visioli, Proposition 1); set it to ", need,
                                            " or more, or exact_inversion.enabled = false"));
    }
    s.inversion.eps0 = positive(ei, "eps0", 2e-4, w);
    s.inversion.eps1 = positive(ei, "eps1", 2e-4, w);
    s.inversion.hermite_step = positive(ei, "hermite_step", 1e-3, w);
    s.inversion.search = scenario::read_settings(ei.contains("search") ? ei.at("search") : Json(), where,
                                                 "exact_inversion.search", s.inversion.search);
  }

  const Json rb = io::get_or<Json>(j, "robustness", Json::object(), where);
  {
    const std::string w = where + ": robustness";
    auto grid = [&](const char* key, double& lo, double& hi, int& n) {
      if (!rb.contains(key)) return;
      const std::string wg = w + ": " + key;
      lo = positive(rb.at(key), "min", lo, wg);
      hi = positive(rb.at(key), "max", hi, wg);
      n = int(integer_or(rb.at(key), "points", n, 3, wg));
      if (!(lo < 1 && hi > 1))
        throw ScenarioError(detail::message(wg, ": need min < 1 < max (got ", lo, ", ", hi, ")"));
    };
    auto& r = s.robustness;
    grid("frequency_scale", r.frequency_min, r.frequency_max, r.frequency_points);
    grid("damping_scale", r.damping_min, r.damping_max, r.damping_points);
    r.tolerance = positive(rb, "tolerance", 0.05, w);
    const std::string ov = io::get_or<std::string>(rb, "overdamped", "error", w);
    if (ov != "error" && ov != "split")
      throw ScenarioError(detail::message(w, ": overdamped is '", ov, "'; expected \"error\" or \"split\""));
    r.overdamped = ov == "split" ? Overdamped::split : Overdamped::error;
  }

  const Json sw = io::get_or<Json>(j, "sweep", Json::object(), where);
  {
    const std::string w = where + ": sweep";
    s.sweep.runs = integer_or(sw, "runs", 0, 0, w);
    s.sweep.seed = std::uint64_t(integer_or(sw, "seed", 1, 0, w));
    if (sw.contains("frequency_scale"))
      s.sweep.frequency_scale = parse_distribution(sw.at("frequency_scale"), w + ": frequency_scale");
    if (sw.contains("damping_scale"))
      s.sweep.damping_scale = parse_distribution(sw.at("damping_scale"), w + ": damping_scale");
  }

  const Json un = io::get_or<Json>(j, "units", Json::object(), where);
  {
    const std::string w = where + ": units";
    s.units.command = io::get_or<std::string>(un, "command", s.units.command, w);
    s.units.output = io::get_or<std::string>(un, "output", s.units.output, w);
    s.units.input = io::get_or<std::string>(un, "input", s.closed_loop.enabled ? s.units.input : s.units.command, w);
  }

  const Json me = io::get_or<Json>(j, "measure", Json::object(), where);
  {
    const std::string w = where + ": measure";
    s.measure.max_step = number_or(me, "max_step", 0, w);
    if (s.measure.max_step < 0) throw ScenarioError(detail::message(w, ": max_step must be >= 0 (got ", s.measure.max_step, ")"));
    s.measure.horizon = positive(me, "horizon", 600, w);
  }
  return s;
}

CompareScenario read_scenario(const std::string& path) {
  CompareScenario s = parse_scenario(io::read_json(path), path);
  s.path = path;
  s.name = std::filesystem::path(path).stem().string();
  return s;
}

}  // namespace flexinv::compare
