#pragma once
// The scenario file of flexinv-bspline-pseudoinversion: its schema (one row per
// key, printed into docs/scenario_schema.md) and its reader, which validates the
// whole file (types, ranges, relations, work limits) before any work is done.

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/io/schema.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::apps::bspline_pseudoinversion {

inline constexpr const char* kApp = "flexinv-bspline-pseudoinversion";

/// Work limits (documented in docs/scenario_schema.md).
inline constexpr long kMaxSamples = 20000;          ///< t_t / t_s'
inline constexpr long kMaxDesignEntries = 5000000;  ///< (t_t / t_s') x control points
inline constexpr long kMaxFineSamples = 2000000;    ///< (t_t / t_s') x fine_factor
inline constexpr long kMaxSetpointSamples = 2000000;  ///< sum of segment durations / t_s'

/// The schema (version 1).
inline const io::Schema& schema() {
  static const io::Schema s = [] {
    using io::Key;
    using T = io::KeyType;
    const inversion::PseudoSettings<double> ps;  // defaults of q1, q2
    io::Schema s{kApp, "1", {}};
    s.add(Key("app", T::string, "the app this file is for").one_of({kApp}));
    s.add(Key("description", T::text, "free text"));
    s.add(Key("comment", T::text, "free text"));
    s.add(Key("units", T::any, "free-form unit annotations (not read)"));
    s.add(Key("plant", T::object, "open-loop plant: num+den or A, B, C (D)").req());
    s.add(Key("plant.type", T::string, "informative").one_of({"transfer_function", "state_space"}));
    s.add(Key("plant.comment", T::text, "free text"));
    s.add(Key("plant.num", T::number_array, "numerator, descending powers (with den)").in(-1e100, 1e100).items(1, 31));
    s.add(Key("plant.den", T::number_array, "denominator, descending powers (with num)").in(-1e100, 1e100).items(2, 31));
    for (const char* m : {"A", "B", "C", "D"})
      s.add(Key(std::string("plant.") + m, T::matrix, std::string("state-space matrix ") + m + " (D optional, zero)")
                .in(-1e100, 1e100).items(1, 30));
    s.add(Key("controller", T::object, "state feedback + error integrator").req());
    s.add(Key("controller.type", T::string, "informative").one_of({"state_feedback_with_integrator"}));
    s.add(Key("controller.comment", T::text, "free text"));
    s.add(Key("controller.poles", T::complex_array, "closed-loop eigenvalues (plant order + 1), conjugate pairs")
              .req().in(-1e6, 1e6).items(1, 31).with_unit("rad/s"));
    s.add(Key("desired", T::object, "desired transient y_d").req());
    s.add(Key("desired.type", T::string, "shape").one_of({"s_curve", "transition_polynomial"}).def("s_curve"));
    s.add(Key("desired.comment", T::text, "free text"));
    s.add(Key("desired.a", T::number, "s_curve: start of the rise (0 <= a < b)").in(0, 1e3).with_unit("s"));
    s.add(Key("desired.b", T::number, "s_curve: end of the rise (<= transient_time)").above(0, 1e3).with_unit("s"));
    s.add(Key("desired.y0", T::number, "initial output").in(-1e6, 1e6).def(0.0));
    s.add(Key("desired.y_final", T::number, "final output").req().in(-1e6, 1e6));
    s.add(Key("desired.order", T::integer, "transition_polynomial: order l").in(1, 12));
    s.add(Key("desired.tau", T::number, "transition_polynomial: transition time (< transient_time)").above(0, 1e3).with_unit("s"));
    s.add(Key("spline", T::object, "B-spline of r_t and u_hat_t").req());
    s.add(Key("spline.control_points", T::integer, "control points l (>= degree + 2)").req().in(2, 1000));
    s.add(Key("spline.degree", T::integer, "degree d").req().in(0, 10));
    s.add(Key("transient_time", T::number, "t_t, end of the transient interval").req().above(0, 1e3).with_unit("s"));
    s.add(Key("sample_step", T::number, "t_s'; t_t / t_s' an integer <= 20000, x control_points <= 5e6").req().above(0, 10).with_unit("s"));
    s.add(Key("q1", T::number, "weight Q1 of the tracking error").above(0, 1e12).def(ps.q1));
    s.add(Key("q2", T::number, "weight Q2 of the effort error").above(0, 1e12).def(ps.q2));
    s.add(Key("bounds", T::object, "effort bounds of the constrained approach").req());
    s.add(Key("bounds.u_min", T::number, "lower bound (< u_max)").req().in(-1e12, 1e12));
    s.add(Key("bounds.u_max", T::number, "upper bound").req().in(-1e12, 1e12));
    s.add(Key("evaluation", T::object, "exact-simulation check"));
    s.add(Key("evaluation.fine_factor", T::integer, "check grid = t_s' / fine_factor; (t_t / t_s') x fine_factor <= 2e6").in(1, 1000).def(10));
    s.add(Key("evaluation.rms_until", T::number, "end of the rms window (<= transient_time)").above(0, 1e3).def(3.0).with_unit("s"));
    s.add(Key("evaluation.settling_band", T::number, "settling band relative to the step").above(0, 1).below(1, 0).def(0.02));
    s.add(Key("evaluation.timing_repeats", T::integer, "runs timed (the minimum is reported)").in(1, 100).def(5));
    s.add(Key("degree_study", T::integer_array, "more degrees solved and checked").in(0, 10).items(0, 10));
    s.add(Key("q2_study", T::number_array, "more Q2 weights").above(0, 1e12).items(0, 10));
    s.add(Key("control_points_study", T::integer_array, "more control-point counts").in(2, 1000).items(0, 10));
    s.add(Key("setpoints", T::object, "set-point switching of Remark 1"));
    s.add(Key("setpoints.times", T::number_array, "switching times, increasing, gaps > transient_time").req().in(0, 1e5).items(1, 100).with_unit("s"));
    s.add(Key("setpoints.values", T::number_array, "set point from each time on (as many as times)").req().in(-1e6, 1e6).items(1, 100));
    s.add(Key("paper", T::object, "the paper's printed figures, for comparison rows"));
    for (const char* k : {"settling_within", "u_steady", "ca_max_abs_u", "ua_max_abs_u"})
      s.add(Key(std::string("paper.") + k, T::number, "printed value").in(-1e12, 1e12));
    s.add(Key("paper.comment", T::text, "free text"));
    return s;
  }();
  return s;
}

/// The desired transient as written.
struct DesiredSpec {
  std::string kind;
  double a = 0, b = 0, y0 = 0, y_final = 0, tau = 0;
  int order = 0;
};

/// Every setting of one run, validated.
struct Settings {
  bool coefficients = false;
  VectorXd num, den;
  MatrixXd A, B, C, D;
  VectorXcd poles;
  DesiredSpec desired;
  inversion::PseudoSettings<double> pseudo;
  int fine = 0, repeats = 0;
  double rms_end = 0, band = 0;
  std::vector<int> degree_study, control_points_study;
  std::vector<double> q2_study;
  std::optional<std::vector<double>> setpoint_times, setpoint_values;
  io::Json paper = io::Json::object();
};

/// Reads and validates `file`; ScenarioError naming the file, key, value and range.
inline Settings read(const std::string& file) {
  const io::Scenario sc(file, schema());
  Settings s;
  s.coefficients = sc.has("plant.num") || sc.has("plant.den");
  const bool ss = sc.has("plant.A") || sc.has("plant.B") || sc.has("plant.C") || sc.has("plant.D");
  if (s.coefficients == ss) sc.fail("plant", "give either \"num\"+\"den\" or \"A\", \"B\", \"C\" (and \"D\")");
  if (s.coefficients) {
    if (!sc.has("plant.num") || !sc.has("plant.den")) sc.fail("plant", "\"num\" and \"den\" go together");
    s.num = sc.vector("plant.num");
    s.den = sc.vector("plant.den");
    if (s.den[0] == 0) sc.fail("plant.den", "the leading coefficient must be nonzero");
    if (s.num.size() > s.den.size()) sc.fail("plant.num", "improper plant: more numerator than denominator coefficients");
  } else {
    for (const char* m : {"plant.A", "plant.B", "plant.C"})
      if (!sc.has(m)) sc.fail(m, "missing: A, B and C go together");
    s.A = sc.matrix("plant.A");
    s.B = sc.matrix("plant.B");
    s.C = sc.matrix("plant.C");
    if (s.A.rows() != s.A.cols()) sc.fail("plant.A", "must be square");
    if (s.B.rows() != s.A.rows()) sc.fail("plant.B", "must have as many rows as A");
    if (s.C.cols() != s.A.rows()) sc.fail("plant.C", "must have as many columns as A has rows");
    s.D = sc.has("plant.D") ? sc.matrix("plant.D") : MatrixXd::Zero(s.C.rows(), s.B.cols());
    if (s.D.rows() != s.C.rows() || s.D.cols() != s.B.cols()) sc.fail("plant.D", "must be rows(C) x cols(B)");
  }
  s.poles = sc.complex_vector("controller.poles");

  auto& p = s.pseudo;
  p.control_points = sc.integer("spline.control_points");
  p.degree = sc.integer("spline.degree");
  p.transient_time = sc.number("transient_time");
  p.sample_step = sc.number("sample_step");
  p.q1 = sc.number("q1");
  p.q2 = sc.number("q2");
  p.u_min = sc.number("bounds.u_min");
  p.u_max = sc.number("bounds.u_max");
  if (!(p.u_min < p.u_max)) sc.fail("bounds.u_min", "must be < bounds.u_max");
  const long extra = p.pin_final ? 1 : 0;
  auto check_points = [&](const std::string& key, int cp, int d) {
    if (cp < d + 1 + extra)
      sc.fail(key, "control_points must be >= degree + 2 = " + std::to_string(d + 1 + extra) +
                       " (degree " + std::to_string(d) + ")");
  };
  check_points("spline.control_points", p.control_points, p.degree);
  if (p.sample_step > p.transient_time) sc.fail("sample_step", "must be <= transient_time");
  const double ratio = p.transient_time / p.sample_step;
  const long n = std::lround(ratio);
  if (!(std::abs(ratio - double(n)) <= 1e-9 * ratio)) sc.fail("sample_step", "transient_time / sample_step must be an integer");
  if (n > kMaxSamples) sc.fail("sample_step", "transient_time / sample_step = " + std::to_string(n) + " is above the limit 20000");

  s.fine = sc.integer("evaluation.fine_factor");
  s.rms_end = sc.number("evaluation.rms_until");
  s.band = sc.number("evaluation.settling_band");
  s.repeats = sc.integer("evaluation.timing_repeats");
  if (n * s.fine > kMaxFineSamples) sc.fail("evaluation.fine_factor", "(transient_time / sample_step) x fine_factor is above the limit 2e6");
  if (s.rms_end > p.transient_time) sc.fail("evaluation.rms_until", "must be <= transient_time");

  auto design = [&](const std::string& key, long cp) {
    if (n * cp > kMaxDesignEntries)
      sc.fail(key, "(transient_time / sample_step) x control_points = " + std::to_string(n * cp) + " is above the limit 5e6");
  };
  design("spline.control_points", p.control_points);
  if (sc.has("degree_study"))
    for (const auto& v : sc.json("degree_study")) {
      s.degree_study.push_back(v.get<int>());
      check_points("degree_study", p.control_points, s.degree_study.back());
    }
  if (sc.has("q2_study"))
    for (const auto& v : sc.json("q2_study")) s.q2_study.push_back(v.get<double>());
  if (sc.has("control_points_study"))
    for (const auto& v : sc.json("control_points_study")) {
      s.control_points_study.push_back(v.get<int>());
      check_points("control_points_study", s.control_points_study.back(), p.degree);
      design("control_points_study", s.control_points_study.back());
    }

  DesiredSpec& d = s.desired;
  d.kind = sc.string("desired.type");
  d.y0 = sc.number("desired.y0");
  d.y_final = sc.number("desired.y_final");
  if (d.kind == "s_curve") {
    for (const char* k : {"desired.a", "desired.b"})
      if (!sc.has(k)) sc.fail(k, "required for an s_curve");
    d.a = sc.number("desired.a");
    d.b = sc.number("desired.b");
    if (!(d.a < d.b)) sc.fail("desired.a", "must be < desired.b");
    if (!(d.b < p.transient_time)) sc.fail("desired.b", "must be < transient_time");
  } else {
    for (const char* k : {"desired.order", "desired.tau"})
      if (!sc.has(k)) sc.fail(k, "required for a transition_polynomial");
    d.order = sc.integer("desired.order");
    d.tau = sc.number("desired.tau");
    if (!(d.tau < p.transient_time)) sc.fail("desired.tau", "must be < transient_time");
  }
  if (d.y_final == d.y0) sc.fail("desired.y_final", "must differ from desired.y0 (no transient to invert)");

  if (sc.has("setpoints")) {
    const VectorXd t = sc.vector("setpoints.times"), v = sc.vector("setpoints.values");
    if (t.size() != v.size()) sc.fail("setpoints.values", "needs one value per entry of setpoints.times");
    double samples = double(n);  // the last segment lasts transient_time
    for (Eigen::Index h = 1; h < t.size(); ++h) {
      if (!(t[h] - t[h - 1] > p.transient_time))
        sc.fail("setpoints.times", "gaps must exceed transient_time (times[" + std::to_string(h) + "])");
      samples += (t[h] - t[h - 1]) / p.sample_step;
    }
    if (samples > double(kMaxSetpointSamples))
      sc.fail("setpoints.times", "the switching run needs more than 2e6 samples of sample_step");
    s.setpoint_times = std::vector<double>(t.data(), t.data() + t.size());
    s.setpoint_values = std::vector<double>(v.data(), v.data() + v.size());
  }
  if (sc.has("paper")) s.paper = sc.json("paper");
  return s;
}

}  // namespace flexinv::apps::bspline_pseudoinversion
