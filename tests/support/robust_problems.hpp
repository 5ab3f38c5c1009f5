#pragma once
// The two problems the robust pseudo-inversion is measured on, shared by
// tests/inversion/robust_pseudo.cpp and bench/robust_pseudo.cpp:
//  - jetto(): scenarios/compare-jetto.json as the comparison reads it (the
//    servo loop of Jetto, Orsini & Romagnoli, section V, |u| <= 4 N m);
//  - link(): Piazzi & Visioli's single link on its full four-mode model
//    (Table I, the design and the true plant) behind a hub position servo
//    H(s) = p1 p2 p3 / ((s + p1)(s + p2)(s + p3)): the command is the servo's
//    reference r, the effort bounded is the hub acceleration θ'' (the active
//    limit of Piazzi & Visioli's section IV, |θ''| <= 2 rad/s^2).
// And the measurement of one command exactly as compare::run_comparison does
// it (the same calls), plus the robust command built as
// compare::pseudo_inversion_command builds the nominal one.
#include "flexinv/compare/run.hpp"
#include "flexinv/inversion/robust_pseudo.hpp"
#include "flexinv/traj/scurve.hpp"

#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace flexinv::testing {

inline compare::CompareScenario jetto() {
  return compare::read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
}

/// Servo poles of link() (rad/s): well below the 52 and 102 rad/s modes, above the 3 and 18.9 rad/s ones.
inline constexpr double kServoPoles[3] = {20, 25, 30};

/// The single link on its four-mode model (Table I of Piazzi & Visioli, as
/// scenarios/compare-piazzi-visioli.json reads it) behind the hub servo.
inline compare::CompareScenario link() {
  using C = std::complex<double>;
  compare::CompareScenario sc = compare::read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-piazzi-visioli.json");
  const inversion::ZpkPlant<double> g = sc.true_plant;  // θ → y, four modes
  const compare::ModalPlant gm(g);
  // state space of G in real modal form: one 2-state block per pole pair, z' = p z + θ, y = D θ + 2 Re(r z)
  const Eigen::Index ng = 2 * static_cast<Eigen::Index>(gm.poles().size()), n = ng + 3;
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), Cm = MatrixXd::Zero(2, n);
  for (size_t j = 0; j < gm.poles().size(); ++j) {
    const Eigen::Index i = 2 * static_cast<Eigen::Index>(j);
    const C p = gm.poles()[j], r = gm.residues()[j];
    A(i, i) = p.real();
    A(i, i + 1) = -p.imag();
    A(i + 1, i) = p.imag();
    A(i + 1, i + 1) = p.real();
    A(i, ng) = 1;  // driven by θ (state ng)
    Cm(0, i) = 2 * r.real();
    Cm(0, i + 1) = -2 * r.imag();
  }
  Cm(0, ng) = gm.direct();
  // hub servo, states θ, θ', θ''
  const double p1 = kServoPoles[0], p2 = kServoPoles[1], p3 = kServoPoles[2];
  const double a0 = p1 * p2 * p3, a1 = p1 * p2 + p1 * p3 + p2 * p3, a2 = p1 + p2 + p3;
  A(ng, ng + 1) = 1;
  A(ng + 1, ng + 2) = 1;
  A(ng + 2, ng) = -a0;
  A(ng + 2, ng + 1) = -a1;
  A(ng + 2, ng + 2) = -a2;
  B(ng + 2, 0) = a0;
  Cm(1, ng + 2) = 1;  // the effort: θ''
  // W_ry = G H and W_ru = s² H as zeros, poles, gain
  inversion::ZpkPlant<double> wry;
  wry.zeros = g.zeros;
  wry.poles.resize(g.poles.size() + 3);
  wry.poles << g.poles, C(-p1), C(-p2), C(-p3);
  wry.gain = g.gain * a0;
  inversion::ZpkPlant<double> wru;
  wru.zeros.resize(2);
  wru.zeros << C(0), C(0);
  wru.poles.resize(3);
  wru.poles << C(-p1), C(-p2), C(-p3);
  wru.gain = a0;
  sc.name = "link-four-mode-servo";
  sc.description = "Piazzi & Visioli's single link, four-mode model (Table I), behind a hub servo (poles -20, -25, -30); "
                   "command: the servo reference; bound: |theta''| <= 2 rad/s^2";
  sc.design = sc.true_plant = wry;
  sc.modes.clear();
  for (Eigen::Index i = 0; i < wry.poles.size(); ++i)
    if (std::imag(wry.poles[i]) > 0) sc.modes.push_back(shaping::Mode<double>::from_pole(wry.poles[i]));
  sc.exact_inversion = false;  // the command is the servo's reference, not the hub angle the limits are on
  auto& cl = sc.closed_loop;
  cl.enabled = true;
  cl.loop = lti::StateSpace<double>(A, B, Cm, MatrixXd::Zero(2, 1));
  cl.to_input = wru;
  cl.input_bound = 2;
  cl.peak_step = 1e-3;
  cl.peak_tail = 4;  // the servo's input decays within 0.5 s; 4 s of margin
  sc.units = {"rad", "m", "rad/s^2"};
  auto& ps = sc.pseudo;
  ps.enabled = true;
  ps.settings.control_points = 120;
  ps.settings.degree = 3;
  ps.settings.transient_time = 12;
  ps.settings.sample_step = 0.01;
  ps.settings.q1 = 100;  // y in m (0.1 m move) against θ'' in rad/s² (bound 2)
  ps.settings.q2 = 1;
  ps.desired_a = 0;
  ps.desired_b = 0.8;
  ps.tighten_rounds = 8;
  sc.sweep.runs = 0;
  return sc;
}

/// The robust settings measured in docs/comparison.md: the scenario's pseudo-inversion
/// settings, variants at 1 ± band/2 and 1 ± band with weight 0.3 each on their rows after
/// the transition, the reference held over the last 1 s and the nominal loop at rest over
/// the last 30 samples (equalities: the nominal residual vanishes).
inline inversion::RobustPseudoSettings<double> robust_settings(const compare::CompareScenario& sc, double band) {
  inversion::RobustPseudoSettings<double> st;
  st.nominal = sc.pseudo.settings;
  st.band = band;
  st.points = 2;
  st.variant_weight = 0.3;
  st.hold_time = 1;
  st.exact_samples = 30;
  return st;
}

/// The transition time the robust design is given (s): the scenario's S-curve for the
/// Jetto loop (0.3 s); 2.2 s for the link, about the 2.1 s period of its slowest mode
/// (what ZVD spends on it; the nominal design's 0.8 s leaves no time to be insensitive).
inline double robust_transition(const compare::CompareScenario& sc) {
  return sc.name == "link-four-mode-servo" ? 2.2 : sc.pseudo.desired_b;
}

/// The input bound of a closed-loop scenario, as run_comparison builds it (to_input must outlive it).
inline compare::InputBound input_bound(const compare::CompareScenario& sc, const compare::ModalPlant& to_input) {
  const auto& cl = sc.closed_loop;
  compare::InputBound ib;
  ib.to_input = &to_input;
  ib.bound = cl.input_bound;
  ib.step = cl.peak_step;
  ib.min_duration = cl.min_duration;
  ib.max_duration = cl.max_duration;
  double slow = 1e300;
  for (Eigen::Index i = 0; i < cl.to_input.poles.size(); ++i) slow = std::min(slow, -std::real(cl.to_input.poles[i]));
  ib.tail = cl.peak_tail > 0 ? cl.peak_tail : 8 / slow;
  return ib;
}

/// The robust pseudo-inversion's command, built as compare::pseudo_inversion_command
/// builds the nominal one: the solver's bound tightened by bound/peak until the
/// sampled continuous-time peak of the nominal u stays inside it.
inline compare::Command robust_command(const compare::CompareScenario& sc, inversion::RobustPseudoSettings<double> st,
                                       const compare::InputBound& ib, const std::string& name,
                                       inversion::RobustPseudoSolution<double>* out = nullptr,
                                       double* design_s = nullptr) {
  const auto& ps = sc.pseudo;
  const double tb = robust_transition(sc);
  const traj::SCurve<double> s(ps.desired_a, tb, 0.0, sc.y1);
  const std::function<double(double)> yd = [s](double t) { return s(t); };
  double db = ib.bound;
  compare::Command c;
  c.name = name;
  for (int k = 0;; ++k) {
    st.nominal.u_min = -db;
    st.nominal.u_max = db;
    const inversion::RobustPseudoInverter<double> inv(sc.closed_loop.loop, st);
    if (design_s) *design_s = inv.design_wall_time_s();
    const auto sol = inv.solve(yd, sc.y1, tb);
    c.u = sol.reference();
    const compare::ResponsePeak pk = compare::input_peak(ib, c.u);
    c.input_peak = pk.value;
    c.input_peak_time = pk.time;
    if (out) *out = sol;
    if (pk.value <= ib.bound * (1 + 1e-9) || k >= ps.tighten_rounds) break;
    db *= ib.bound / pk.value * (1 - 1e-7);
  }
  c.peaks = compare::command_peaks(c.u);
  c.limits_respected = c.input_peak <= ib.bound * (1 + 1e-9);
  c.duration = c.u.breakpoints().back() - c.u.breakpoints().front();
  return c;
}

/// One command measured as run_comparison measures every method (design and
/// true plant, the frequency-scale insensitivity bisected on the measured residual).
inline compare::MethodReport measure_method(const compare::CompareScenario& sc, compare::Command cmd) {
  using namespace compare;
  MethodReport m;
  m.on_design = measure(ModalPlant(sc.design), cmd.u, sc.y1, sc.measure);
  m.on_true = measure(ModalPlant(sc.true_plant), cmd.u, sc.y1, sc.measure);
  m.frequency_insensitivity = frequency_insensitivity(sc, sc.true_plant, cmd.u);
  const bool same = sc.design.zeros == sc.true_plant.zeros && sc.design.poles == sc.true_plant.poles &&
                    sc.design.gain == sc.true_plant.gain;
  m.design_frequency_insensitivity = same ? m.frequency_insensitivity : frequency_insensitivity(sc, sc.design, cmd.u);
  m.command = std::move(cmd);
  return m;
}

/// max |y(t) − y_final| / |move| over t ∈ [t_c, t_c + horizon] on `plant` (the modal
/// response sampled every `step`): the residual after a time common to every
/// method (the comparison's own residual starts at each command's end, which
/// favours a long command).
inline double residual_after(const compare::ModalPlant& plant, const lti::PiecewisePolynomial<double>& u, double move,
                             double t_c, double horizon = 30, double step = 2.5e-3) {
  const long n = std::lround(horizon / step);
  VectorXd t(n + 1);
  for (long k = 0; k <= n; ++k) t(k) = t_c + step * double(k);
  const VectorXd y = compare::modal_response(plant, u, t);
  const double y_final = plant.dc_gain() * u.value(u.breakpoints().back(), 0);
  return (y.array() - y_final).abs().maxCoeff() / std::abs(move);
}

/// The frequency-scale band around 1 where residual_after(t_c) ≤ the scenario's
/// tolerance, bisected as the comparison bisects its insensitivity.
inline shaping::Insensitivity<double> band_after(const compare::CompareScenario& sc,
                                                 const lti::PiecewisePolynomial<double>& u, double t_c) {
  const auto& rb = sc.robustness;
  shaping::InsensitivitySettings<double> is;
  is.tolerance = rb.tolerance;
  is.step = (rb.frequency_max - rb.frequency_min) / (rb.frequency_points - 1);
  is.max_scale = rb.frequency_max;
  is.slack = 0;
  return shaping::insensitivity_of<double>(
      [&](double k) {
        if (k < rb.frequency_min) return 1e300;
        return residual_after(compare::ModalPlant(compare::perturbed(sc.true_plant, k, 1, rb.overdamped)), u, sc.y1, t_c);
      },
      is);
}

/// The latest settle time (compare::measure) over frequency scales 1 ± band (`points` each side).
inline double worst_settle(const compare::CompareScenario& sc, const lti::PiecewisePolynomial<double>& u, double band,
                           int points = 3) {
  double w = 0;
  for (int j = -points; j <= points; ++j) {
    const double k = 1 + band * double(j) / double(points);
    const auto m = compare::measure(compare::ModalPlant(compare::perturbed(sc.true_plant, k, 1, sc.robustness.overdamped)),
                                    u, sc.y1, sc.measure);
    w = std::max(w, m.move_start + m.settle_time);
  }
  return w;
}

}  // namespace flexinv::testing
