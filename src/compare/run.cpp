// The comparison driver: every method, measured the same way.

#include "flexinv/compare/run.hpp"
#include "flexinv/compare/schema.hpp"

#include "flexinv/io/csv.hpp"
#include "flexinv/version.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace flexinv::compare {

namespace {

using io::Json;

Json num(double v) {
  if (std::isnan(v)) return Json(nullptr);
  if (std::isinf(v)) return Json(v > 0 ? "inf" : "-inf");
  return Json(v);
}

Json vec(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

}  // namespace

shaping::Insensitivity<double> frequency_insensitivity(const CompareScenario& sc,
                                                       const inversion::ZpkPlant<double>& base,
                                                       const lti::PiecewisePolynomial<double>& u) {
  const auto& rb = sc.robustness;
  shaping::InsensitivitySettings<double> is;
  is.tolerance = rb.tolerance;
  is.step = (rb.frequency_max - rb.frequency_min) / (rb.frequency_points - 1);
  is.max_scale = rb.frequency_max;
  is.slack = 0;
  return shaping::insensitivity_of<double>(
      [&](double k) {
        if (k < rb.frequency_min) return 1e300;
        return measure(ModalPlant(perturbed(base, k, 1, rb.overdamped)), u, sc.y1, sc.measure).residual_vibration;
      },
      is);
}

Comparison run_comparison(const CompareScenario& sc) {
  detail::require(!sc.arm.enabled, "run_comparison: the scenario has an arm block; use run_arm_comparison (compare/arm.hpp)");
  const auto t0 = std::chrono::steady_clock::now();
  Comparison c;
  c.scenario = sc;
  const double theta_f = sc.theta_f();
  // shapers
  for (shaping::ShaperType t : sc.shapers) {
    ShaperReport r;
    r.type = t;
    r.design = shaping::design(t, sc.modes, sc.shaping);
    shaping::InsensitivitySettings<double> is;
    is.tolerance = sc.shaping.ei.tolerance;
    for (const auto& m : sc.modes) r.insensitivity.push_back(shaping::insensitivity(r.design.shaper, m, is));
    if (r.design.status != shaping::DesignStatus::solved)
      c.notes.push_back(detail::message(shaping::name(t), ": ", r.design.message));
    c.shapers.push_back(std::move(r));
  }
  // commands
  std::vector<Command> cmds;
  const auto& cl = sc.closed_loop;
  std::optional<ModalPlant> to_input;
  InputBound ib;
  if (cl.enabled) {
    to_input.emplace(cl.to_input);
    ib.to_input = &*to_input;
    ib.bound = cl.input_bound;
    ib.step = cl.peak_step;
    ib.min_duration = cl.min_duration;
    ib.max_duration = cl.max_duration;
    double slow = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < cl.to_input.poles.size(); ++i) slow = std::min(slow, -std::real(cl.to_input.poles[i]));
    ib.tail = cl.peak_tail > 0 ? cl.peak_tail : 8 / slow;
  }
  auto with_input = [&](Command cmd) {  // the plant input's peak of a command that was not built on it
    if (cl.enabled && std::isnan(cmd.input_peak)) {
      const ResponsePeak pk = input_peak(ib, cmd.u);
      cmd.input_peak = pk.value;
      cmd.input_peak_time = pk.time;
      cmd.limits_respected = cmd.limits_respected && pk.value <= ib.bound * (1 + 1e-9);
    }
    return cmd;
  };
  cmds.push_back(cl.enabled ? input_bounded_command("unshaped", nullptr, theta_f, sc.limits, ib)
                            : rigid_command(theta_f, sc.limits));
  for (const auto& s : c.shapers) {
    if (s.design.status == shaping::DesignStatus::failed) {
      c.notes.push_back(detail::message(shaping::name(s.type), ": not run (the design failed)"));
      continue;
    }
    try {
      cmds.push_back(cl.enabled ? input_bounded_command(shaping::name(s.type), &s.design.shaper, theta_f, sc.limits, ib)
                                : shaped_command(shaping::name(s.type), s.design.shaper, theta_f, sc.limits, sc.shaped));
    } catch (const NotApplicable& e) {
      c.notes.push_back(detail::message(shaping::name(s.type), ": not run: ", e.what()));
    }
  }
  if (sc.exact_inversion) {
    try {
      cmds.push_back(with_input(exact_inversion_command(sc.design, sc.y1, sc.limits, sc.inversion, &c.inversion)));
      c.has_inversion = true;
      if (cl.enabled)
        c.notes.push_back("exact_inversion: tau* is minimal under closed_loop.reference_shape, not under the input "
                          "bound; limits_respected checks |u| <= input_bound afterwards");
    } catch (const NotApplicable& e) {
      c.notes.push_back(std::string("exact_inversion: not applicable: ") + e.what());
    }
  }
  if (sc.pseudo.enabled) {
    const auto& ps = sc.pseudo;
    cmds.push_back(pseudo_inversion_command(cl.loop, ps.settings, ps.desired_a, ps.desired_b, sc.y1, ib,
                                            ps.tighten_rounds, &c.pseudo));
    c.has_pseudo = true;
    if (!cmds.back().limits_respected)
      c.notes.push_back(detail::message("pseudo_inversion: |u| peaks at ", cmds.back().input_peak, " > ", ib.bound,
                                        " after ", c.pseudo.rounds, " tightening rounds"));
  }
  // robustness grids
  const auto& rb = sc.robustness;
  for (int i = 0; i < rb.frequency_points; ++i)
    c.frequency_scales.push_back(rb.frequency_min + (rb.frequency_max - rb.frequency_min) * i / (rb.frequency_points - 1));
  for (int i = 0; i < rb.damping_points; ++i)
    c.damping_scales.push_back(rb.damping_min * std::pow(rb.damping_max / rb.damping_min, double(i) / (rb.damping_points - 1)));
  const ModalPlant gd(sc.design), gt(sc.true_plant);
  std::vector<ModalPlant> gf, gz;
  for (double k : c.frequency_scales) gf.emplace_back(perturbed(sc.true_plant, k, 1, rb.overdamped));
  for (double k : c.damping_scales) gz.emplace_back(perturbed(sc.true_plant, 1, k, rb.overdamped));
  for (auto& cmd : cmds) {
    MethodReport m;
    m.on_design = measure(gd, cmd.u, sc.y1, sc.measure);
    m.on_true = measure(gt, cmd.u, sc.y1, sc.measure);
    for (const auto& g : gf) m.frequency_residual.push_back(measure(g, cmd.u, sc.y1, sc.measure).residual_vibration);
    for (const auto& g : gz) m.damping_residual.push_back(measure(g, cmd.u, sc.y1, sc.measure).residual_vibration);
    m.frequency_insensitivity = frequency_insensitivity(sc, sc.true_plant, cmd.u);
    for (double k : c.frequency_scales)
      m.design_frequency_residual.push_back(
          measure(ModalPlant(perturbed(sc.design, k, 1, rb.overdamped)), cmd.u, sc.y1, sc.measure).residual_vibration);
    m.design_frequency_insensitivity = frequency_insensitivity(sc, sc.design, cmd.u);
    m.command = std::move(cmd);
    c.methods.push_back(std::move(m));
  }
  c.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

std::vector<Command> commands_of(const Comparison& c) {
  std::vector<Command> v;
  for (const auto& m : c.methods) v.push_back(m.command);
  return v;
}

Json summary_json(const Comparison& c, const SweepData* sweep, const std::string& app) {
  const auto& sc = c.scenario;
  Json j;
  j["app"] = app;
  j["scenario"] = sc.name;
  j["flexinv_version"] = flexinv::version();
  j["schema"] = scenario_schema().version;
  j["description"] = sc.description;
  j["y1"] = sc.y1;
  j["theta_f"] = sc.theta_f();
  j["settle_band"] = sc.settle_band;
  j["limits"] = Json{{"theta_min", sc.limits.theta_min}, {"theta_max", sc.limits.theta_max},
                     {"theta_dot_max", sc.limits.theta_dot_max}, {"theta_ddot_max", sc.limits.theta_ddot_max},
                     {"theta_dddot_max", num(sc.limits.theta_dddot_max)}};
  Json modes = Json::array();
  for (const auto& m : sc.modes) modes.push_back(Json{{"omega", m.omega}, {"zeta", m.zeta}});
  j["design_modes"] = modes;
  Json shapers = Json::object();
  for (const auto& s : c.shapers) {
    Json e;
    e["times_s"] = s.design.shaper.times;
    e["amplitudes"] = s.design.shaper.amplitudes;
    e["insensitivity"] = s.insensitivity.front().width();
    Json per = Json::array();
    for (const auto& ins : s.insensitivity) per.push_back(Json{{"lo", ins.lo}, {"hi", ins.hi}, {"width", ins.width()}});
    e["insensitivity_per_mode"] = per;
    e["duration_s"] = s.design.shaper.duration();
    e["status"] = s.design.status == shaping::DesignStatus::solved
                      ? "solved"
                      : s.design.status == shaping::DesignStatus::fallback ? "fallback" : "failed";
    if (!s.design.message.empty()) e["message"] = s.design.message;
    e["newton_iterations"] = s.design.iterations;
    e["defining_residual"] = s.design.residual;
    shapers[shaping::name(s.type)] = e;
  }
  j["shapers"] = shapers;
  Json methods = Json::object();
  for (const auto& m : c.methods) {
    const auto& cm = m.command;
    Json e;
    e["settle_time_s"] = num(m.on_true.settle_time);
    e["move_start_s"] = m.on_true.move_start;
    e["command_end_s"] = m.on_true.command_end;
    e["settled_at_s"] = num(m.on_true.move_start + m.on_true.settle_time);
    e["residual_vibration"] = m.on_true.residual_vibration;
    e["peak_velocity"] = cm.peaks.velocity;
    e["peak_acceleration"] = cm.peaks.acceleration;
    if (sc.limits.has_jerk()) e["peak_jerk"] = cm.peaks.jerk;
    e["peak_input"] = std::isnan(cm.input_peak) ? std::max(cm.peaks.max_input, -cm.peaks.min_input) : cm.input_peak;
    if (!std::isnan(cm.input_peak_time)) e["peak_input_time_s"] = cm.input_peak_time;
    e["min_input"] = cm.peaks.min_input;
    e["max_input"] = cm.peaks.max_input;
    e["limits_respected"] = cm.limits_respected;
    e["time_optimality"] = cm.time_optimality;
    e["command_duration_s"] = cm.duration;
    if (!cm.rigid_scale.empty()) e["rigid_limit_scale"] = cm.rigid_scale;
    e["design_plant"] = Json{{"settle_time_s", num(m.on_design.settle_time)},
                             {"residual_vibration", m.on_design.residual_vibration}};
    e["robustness"] = Json{{"frequency_scale", c.frequency_scales},
                           {"residual_vibration", vec(m.frequency_residual)},
                           {"insensitivity", m.frequency_insensitivity.width()},
                           {"insensitivity_interval", {m.frequency_insensitivity.lo, m.frequency_insensitivity.hi}},
                           {"damping_scale", c.damping_scales},
                           {"damping_residual_vibration", vec(m.damping_residual)}};
    e["robustness_design"] = Json{{"frequency_scale", c.frequency_scales},
                                  {"residual_vibration", vec(m.design_frequency_residual)},
                                  {"insensitivity", m.design_frequency_insensitivity.width()},
                                  {"insensitivity_interval", {m.design_frequency_insensitivity.lo, m.design_frequency_insensitivity.hi}}};
    methods[cm.name] = e;
  }
  j["methods"] = methods;
  if (c.has_inversion)
    j["exact_inversion"] = Json{{"tau_star", c.inversion.tau_star}, {"t_s", c.inversion.preaction_start},
                                {"t_f", c.inversion.t_f}, {"theta_f", c.inversion.theta_f},
                                {"active_constraint", c.inversion.active_constraint},
                                {"hermite_input_bound", c.inversion.input_bound}};
  if (c.has_pseudo)
    j["pseudo_inversion"] = Json{{"design_bound", c.pseudo.design_bound}, {"tightening_rounds", c.pseudo.rounds},
                                 {"max_abs_u_samples", c.pseudo.max_abs_u_samples},
                                 {"tracking_cost", c.pseudo.tracking_cost}, {"solver_status", c.pseudo.solver_status},
                                 {"desired_s_curve", {sc.pseudo.desired_a, sc.pseudo.desired_b}}};
  if (sc.closed_loop.enabled) {
    Json ev = Json::array();
    for (Eigen::Index i = 0; i < sc.design.poles.size(); ++i)
      ev.push_back(Json::array({std::real(sc.design.poles[i]), std::imag(sc.design.poles[i])}));
    j["closed_loop"] = Json{{"input_bound", sc.closed_loop.input_bound},
                            {"eigenvalues", ev},
                            {"peak_step_s", sc.closed_loop.peak_step}};
  }
  j["units"] = Json{{"command", sc.units.command}, {"output", sc.units.output}, {"input", sc.units.input},
                    {"settle_time_s", "s"}, {"residual_vibration", "1 (relative to the move)"},
                    {"peak_velocity", sc.units.command + "/s"}, {"peak_acceleration", sc.units.command + "/s^2"},
                    {"peak_input", sc.units.input}};
  j["notes"] = c.notes;
  j["robustness_tolerance"] = sc.robustness.tolerance;
  j["wall_time_s"] = c.wall_time_s;
  if (sweep) j["sweep"] = sweep_summary_json(*sweep, sc.sweep);
  return j;
}

void write_outputs(const Comparison& c, const SweepData* sweep, const std::string& app, const std::string& dir) {
  io::OutputFolder out(dir);
  write_outputs(c, sweep, app, out);
  out.commit();
}

void write_outputs(const Comparison& c, const SweepData* sweep, const std::string& app, io::OutputFolder& out) {
  io::write_json(out.path("summary.json"), summary_json(c, sweep, app));
  // responses of every method on one grid
  double t0 = 0, t1 = 0;
  for (const auto& m : c.methods) {
    t0 = std::min(t0, m.on_true.move_start);
    const double end = std::isfinite(m.on_true.settle_time) ? m.on_true.move_start + m.on_true.settle_time : m.on_true.command_end;
    t1 = std::max({t1, end, m.on_true.command_end});
  }
  t1 += 0.25 * (t1 - t0) + 0.5;
  const Eigen::Index n = 4001;
  const VectorXd grid = VectorXd::LinSpaced(n, t0, t1);
  const ModalPlant gd(c.scenario.design), gt(c.scenario.true_plant);
  const auto& un = c.scenario.units;
  const auto brk = [](const std::string& u) { return " [" + u + "]"; };
  std::optional<ModalPlant> gu;
  if (c.scenario.closed_loop.enabled) gu.emplace(c.scenario.closed_loop.to_input);
  std::vector<std::string> header{"t [s]"};
  std::vector<VectorXd> cols{grid};
  for (const auto& m : c.methods) {
    const auto& u = m.command.u;
    VectorXd uu(n), vv(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      uu[i] = u.derivative_value(grid[i], 0)(0);
      vv[i] = u.derivative_value(grid[i], 1)(0);
    }
    // response from the command's own start (0 before)
    auto resp = [&](const ModalPlant& g) {
      VectorXd y = VectorXd::Zero(n);
      std::vector<Eigen::Index> idx;
      for (Eigen::Index i = 0; i < n; ++i)
        if (grid[i] >= u.breakpoint(0)) idx.push_back(i);
      VectorXd ts(Eigen::Index(idx.size()));
      for (std::size_t i = 0; i < idx.size(); ++i) ts[Eigen::Index(i)] = grid[idx[i]];
      const VectorXd ys = modal_response(g, u, ts);
      for (std::size_t i = 0; i < idx.size(); ++i) y[idx[i]] = ys[Eigen::Index(i)];
      return y;
    };
    header.push_back("u_" + m.command.name + brk(un.command));
    cols.push_back(uu);
    header.push_back("u_dot_" + m.command.name + brk(un.command + "/s"));
    cols.push_back(vv);
    header.push_back("y_true_" + m.command.name + brk(un.output));
    cols.push_back(resp(gt));
    header.push_back("y_design_" + m.command.name + brk(un.output));
    cols.push_back(resp(gd));
    if (gu) {  // the plant input u = W_ru r of a closed loop
      header.push_back("input_" + m.command.name + brk(un.input));
      cols.push_back(resp(*gu));
    }
  }
  io::write_csv(out.path("responses.csv"), header, cols);
  {
    std::vector<std::string> h{"frequency_scale [1]"};
    std::vector<VectorXd> cc{Eigen::Map<const VectorXd>(c.frequency_scales.data(), Eigen::Index(c.frequency_scales.size()))};
    for (const auto& m : c.methods) {
      h.push_back(m.command.name + " [1]");
      cc.push_back(Eigen::Map<const VectorXd>(m.frequency_residual.data(), Eigen::Index(m.frequency_residual.size())));
    }
    io::write_csv(out.path("robustness_frequency.csv"), h, cc);
  }
  {
    std::vector<std::string> h{"frequency_scale [1]"};
    std::vector<VectorXd> cc{Eigen::Map<const VectorXd>(c.frequency_scales.data(), Eigen::Index(c.frequency_scales.size()))};
    for (const auto& m : c.methods) {
      h.push_back(m.command.name + " [1]");
      cc.push_back(Eigen::Map<const VectorXd>(m.design_frequency_residual.data(), Eigen::Index(m.design_frequency_residual.size())));
    }
    io::write_csv(out.path("robustness_frequency_design.csv"), h, cc);
  }
  {
    std::vector<std::string> h{"damping_scale [1]"};
    std::vector<VectorXd> cc{Eigen::Map<const VectorXd>(c.damping_scales.data(), Eigen::Index(c.damping_scales.size()))};
    for (const auto& m : c.methods) {
      h.push_back(m.command.name + " [1]");
      cc.push_back(Eigen::Map<const VectorXd>(m.damping_residual.data(), Eigen::Index(m.damping_residual.size())));
    }
    io::write_csv(out.path("robustness_damping.csv"), h, cc);
  }
  if (sweep) write_sweep_csv(out.path("sweep_runs.csv"), *sweep);
}

}  // namespace flexinv::compare
