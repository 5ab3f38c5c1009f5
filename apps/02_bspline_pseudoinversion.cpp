// flexinv-bspline-pseudoinversion SCENARIO [--out DIR]
//
// B-spline pseudo-inversion under saturation constraints (Jetto, Orsini &
// Romagnoli): reads the plant (transfer function or state space), the
// closed-loop eigenvalues of the state feedback + error integrator, the desired
// transient (S-curve of section V or a transition polynomial), l, d, t_t, t_s',
// Q1, Q2 and the effort bounds; solves the unconstrained (UA) and constrained
// (CA) approaches, checks both by exact simulation on a grid 10x finer than
// t_s', runs the degree / Q2 studies and the set-point switching of Remark 1,
// and writes DIR/summary.json, transient.csv, control_points.csv and
// setpoints.csv (see docs/pseudo_inversion.md).

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
#include "flexinv/io/csv.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/traj/scurve.hpp"
#include "flexinv/traj/transition.hpp"
#include "flexinv/version.hpp"

#include "bspline_pseudoinversion_scenario.hpp"
#include "scenario_main.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <iostream>
#include <string>
#include <vector>

using namespace flexinv;
using inversion::Approach;
using io::Json;

namespace {

namespace bspline_pseudoinversion = flexinv::apps::bspline_pseudoinversion;
using bspline_pseudoinversion::kApp;

lti::StateSpace<double> parse_plant(const bspline_pseudoinversion::Settings& S) {
  if (S.coefficients) return lti::to_state_space(lti::TransferFunction<double>::from_coefficients(S.num, S.den));
  return lti::StateSpace<double>(S.A, S.B, S.C, S.D);
}

struct Desired {
  std::function<double(double)> y;
  double transition_time = 0, y0 = 0, y_final = 1;  ///< transition_time: t_s of eq. (18)
  std::string kind;
};

Desired parse_desired(const bspline_pseudoinversion::DesiredSpec& j) {
  Desired d;
  d.kind = j.kind;
  if (d.kind == "s_curve") {
    const traj::SCurve<double> s(j.a, j.b, j.y0, j.y_final);
    d.y = [s](double t) { return s(t); };
    d.transition_time = s.b;
    d.y0 = s.y0;
    d.y_final = s.y_final;
  } else {
    const double y0 = j.y0, y1 = j.y_final;
    const traj::TransitionPolynomial<double> p(j.order, y1 - y0, j.tau);
    d.y = [p, y0](double t) { return y0 + p(t); };
    d.transition_time = p.tau();
    d.y0 = y0;
    d.y_final = y1;
  }
  return d;
}

/// A solution whose status is infeasible (the steady state violates the bounds) ends
/// the run with that message, as a bad scenario does.
inversion::PseudoSolution<double> feasible(inversion::PseudoSolution<double> sol) {
  if (sol.status == inversion::PseudoStatus::infeasible) throw Infeasible(sol.message);
  return sol;
}

Json row(const std::string& q, const Json& computed, const Json& paper, const std::string& unit) {
  return Json{{"quantity", q}, {"computed", computed}, {"paper", paper}, {"unit", unit}};
}

/// Figures of one approach from an exact simulation on a fine grid.
struct Metrics {
  double cost = 0, tracking_cost = 0, max_abs_u = 0, max_tracking_error = 0, rms_tracking_error = 0;
  double settling_time = 0, max_abs_uhat = 0, max_abs_u_minus_uhat = 0;
};

Metrics evaluate(const inversion::PseudoSolution<double>& sol, const inversion::PseudoTrace<double>& tr,
                 const Desired& d, double rms_end, double band) {
  Metrics m;
  m.cost = sol.cost;
  m.tracking_cost = sol.tracking_cost;
  m.max_abs_u = tr.u.cwiseAbs().maxCoeff();
  double se = 0;
  long ns = 0;
  const double tol = band * std::max(std::abs(d.y_final - d.y0), 1e-300);
  for (long k = 0; k < tr.times.size(); ++k) {
    const double t = tr.times(k), e = tr.y(k) - d.y(t);
    m.max_tracking_error = std::max(m.max_tracking_error, std::abs(e));
    if (t <= rms_end + 1e-12) {
      se += e * e;
      ++ns;
    }
    if (std::abs(tr.y(k) - d.y_final) > tol) m.settling_time = t;
    if (sol.c_u.size() > 0) {
      m.max_abs_uhat = std::max(m.max_abs_uhat, std::abs(tr.u_hat(k)));
      m.max_abs_u_minus_uhat = std::max(m.max_abs_u_minus_uhat, std::abs(tr.u(k) - tr.u_hat(k)));
    }
  }
  m.rms_tracking_error = std::sqrt(se / std::max(ns, 1L));
  return m;
}

Json to_json(const Metrics& m, bool ca) {
  Json j{{"cost", m.cost},
         {"tracking_cost", m.tracking_cost},
         {"max_abs_u", m.max_abs_u},
         {"max_tracking_error", m.max_tracking_error},
         {"rms_tracking_error", m.rms_tracking_error},
         {"settling_time", m.settling_time}};
  if (ca) {
    j["max_abs_uhat"] = m.max_abs_uhat;
    j["max_abs_u_minus_uhat"] = m.max_abs_u_minus_uhat;
  }
  return j;
}

int run(const std::string& scenario, std::string out_dir) {
  // --- every setting read and validated, the models built, the output folder checked: before any work
  const bspline_pseudoinversion::Settings S = bspline_pseudoinversion::read(scenario);
  const std::string stem = std::filesystem::path(scenario).stem().string();
  if (out_dir.empty()) out_dir = "out/" + stem;
  const std::string where = scenario;
  auto in_file = [&](const char* key, auto make) {
    try {
      return make();
    } catch (const ScenarioError&) {
      throw;
    } catch (const Error& e) {
      throw ScenarioError(where + ": " + key + ": " + e.what());
    }
  };

  // Balanced first (an exact similarity by powers of two): placing the poles on the raw
  // companion realization of (36) (entries up to 9e7) leaves them 1e-8 off, on the
  // balanced one to rounding (tests/lti/balance.cpp). y and u are unchanged.
  const auto plant = in_file("plant", [&] { return lti::balanced(parse_plant(S)); });
  const VectorXcd poles = S.poles;
  const auto servo = in_file("controller.poles", [&] { return lti::servo_design(plant, poles); });
  const auto& loop = servo.closed_loop;
  const Desired des = in_file("desired", [&] { return parse_desired(S.desired); });

  const inversion::PseudoSettings<double> s = S.pseudo;
  const int fine = S.fine;
  const double rms_end = S.rms_end;
  const double band = S.band;
  const int repeats = S.repeats;
  const Json paper = S.paper;
  auto paper_value = [&](const char* key) { return paper.contains(key) ? paper.at(key) : Json(nullptr); };
  io::OutputFolder out(out_dir);

  const long nfine = std::lround(s.transient_time / s.sample_step) * fine;
  const VectorXd tf = VectorXd::LinSpaced(nfine + 1, 0.0, s.transient_time);

  // Main run; timings are the minimum over `repeats` (build = D and DᵀD + b; solve = LSQ).
  double build_s = 1e300, solve_s = 1e300, rhs_s = 1e300, ua_solve_s = 1e300;
  std::unique_ptr<inversion::PseudoInverter<double>> inv;
  inversion::PseudoSolution<double> ca, ua;
  for (int r = 0; r < repeats; ++r) {
    inv = std::make_unique<inversion::PseudoInverter<double>>(loop, s);
    ca = feasible(inv->solve(Approach::constrained, des.y, des.y_final, des.transition_time));
    ua = feasible(inv->solve(Approach::unconstrained, des.y, des.y_final, des.transition_time));
    build_s = std::min(build_s, inv->design_wall_time_s());
    rhs_s = std::min(rhs_s, ca.rhs_wall_time_s);
    solve_s = std::min(solve_s, ca.solve_wall_time_s);
    ua_solve_s = std::min(ua_solve_s, ua.solve_wall_time_s);
  }
  const auto tr_ca = inversion::simulate(loop, ca, tf), tr_ua = inversion::simulate(loop, ua, tf);
  const Metrics mca = evaluate(ca, tr_ca, des, rms_end, band), mua = evaluate(ua, tr_ua, des, rms_end, band);
  // CA with the actual input u(t_k) bounded at the samples too (EffortBound::samples)
  auto s_act = s;
  s_act.effort_bound = inversion::EffortBound::samples;
  const inversion::PseudoInverter<double> inv_act(loop, s_act);
  const auto cs = feasible(inv_act.solve(Approach::constrained, des.y, des.y_final, des.transition_time));
  const auto tr_cs = inversion::simulate(loop, cs, tf);
  const Metrics mcs = evaluate(cs, tr_cs, des, rms_end, band);

  Json summary;
  summary["app"] = kApp;
  summary["flexinv_version"] = flexinv::version();
  summary["schema"] = bspline_pseudoinversion::schema().version;
  summary["scenario"] = stem;
  summary["degree"] = s.degree;
  summary["control_points"] = s.control_points;
  summary["transient_time"] = s.transient_time;
  summary["sample_step"] = s.sample_step;
  summary["u_bounds"] = Json::array({s.u_min, s.u_max});
  summary["fine_grid_step"] = s.sample_step / fine;
  summary["fine_factor_design"] = inv->fine_factor();
  summary["dc_gain_ry"] = inv->dc_gain_y();
  summary["dc_gain_ru"] = inv->dc_gain_u();
  summary["u_steady"] = ca.u_ss;
  summary["r_steady"] = ca.r_ss;
  Json poles_cl = Json::array();
  double pole_err = 0;  // max over placed poles of |nearest eigenvalue - pole| / |pole|
  {
    MatrixXd ab = loop.A;
    lti::balance(ab);  // the companion realization has entries up to 9e7: balance first
    Eigen::EigenSolver<MatrixXd> es(ab, false);
    for (long i = 0; i < es.eigenvalues().size(); ++i)
      poles_cl.push_back(Json::array({es.eigenvalues()(i).real(), es.eigenvalues()(i).imag()}));
    for (long i = 0; i < poles.size(); ++i) {
      double best = 1e300;
      for (long j = 0; j < es.eigenvalues().size(); ++j) best = std::min(best, std::abs(es.eigenvalues()(j) - poles(i)));
      pole_err = std::max(pole_err, best / std::max(std::abs(poles(i)), 1e-300));
    }
  }
  summary["closed_loop_eigenvalues"] = poles_cl;
  summary["closed_loop_eigenvalue_error"] = pole_err;
  summary["ua"] = to_json(mua, false);
  summary["ua"]["solve_wall_time_s"] = ua_solve_s;
  summary["ca"] = to_json(mca, true);
  summary["ca"]["kkt_residual"] = ca.box.kkt_residual;
  summary["ca"]["kkt_scale"] = ca.box.kkt_scale;
  summary["ca"]["iterations"] = ca.box.iterations;              // active-set changes
  summary["ca"]["guess_iterations"] = ca.box.guess_iterations;  // primal-dual first-guess iterations
  summary["ca"]["status"] = opt::to_string(ca.box.status);
  summary["ca"]["max_abs_u_samples"] = ca.max_abs_u;    // |u(t_k)| at the samples t_k = k t_s'
  summary["ca"]["u_violation_samples"] = ca.u_violation;  // how far u(t_k) leaves the bounds
  summary["ca"]["uhat_violation"] = ca.uhat_violation;
  summary["ca_samples"] = to_json(mcs, true);
  summary["ca_samples"]["max_abs_u_samples"] = cs.max_abs_u;
  summary["ca_samples"]["u_violation_samples"] = cs.u_violation;
  summary["ca_samples"]["uhat_violation"] = cs.uhat_violation;
  summary["ca_samples"]["status"] = cs.ineq.status == opt::LinearIneqStatus::optimal ? "optimal" : cs.ineq.message;
  summary["ca_samples"]["iterations"] = cs.ineq.iterations;
  summary["ca_samples"]["active_rows"] = static_cast<long>(cs.ineq.active.size());
  summary["ca_samples"]["stationarity"] = cs.ineq.stationarity;
  summary["ca_samples"]["solve_wall_time_s"] = cs.solve_wall_time_s;
  summary["ca_samples"]["tracking_cost_increase"] = cs.tracking_cost / ca.tracking_cost - 1;
  long at_bound = 0;
  for (long i = 0; i < ca.c_u.size(); ++i) at_bound += (ca.c_u(i) <= s.u_min || ca.c_u(i) >= s.u_max) ? 1 : 0;
  summary["ca"]["control_points_at_bounds"] = at_bound;
  summary["build_wall_time_s"] = build_s + rhs_s;
  summary["design_wall_time_s"] = build_s;
  summary["rhs_wall_time_s"] = rhs_s;
  summary["solve_wall_time_s"] = solve_s;
  summary["timing_repeats"] = repeats;

  // Studies: other degrees, heavier Q2 (does u approach the bound?), more control points.
  auto study = [&](inversion::PseudoSettings<double> st) {
    const inversion::PseudoInverter<double> iv(loop, st);
    const auto c = feasible(iv.solve(Approach::constrained, des.y, des.y_final, des.transition_time));
    const auto u = feasible(iv.solve(Approach::unconstrained, des.y, des.y_final, des.transition_time));
    const Metrics a = evaluate(c, inversion::simulate(loop, c, tf), des, rms_end, band);
    const Metrics b = evaluate(u, inversion::simulate(loop, u, tf), des, rms_end, band);
    return Json{{"degree", st.degree}, {"control_points", st.control_points}, {"q2", st.q2},
                {"ca", to_json(a, true)}, {"ua", to_json(b, false)},
                {"ca_iterations", c.box.iterations}, {"ca_guess_iterations", c.box.guess_iterations},
                {"ca_solve_wall_time_s", c.solve_wall_time_s}};
  };
  Json studies = Json::array();
  for (const int v : S.degree_study) {
    auto st = s;
    st.degree = v;
    studies.push_back(study(st));
  }
  for (const double v : S.q2_study) {
    auto st = s;
    st.q2 = v;
    studies.push_back(study(st));
  }
  for (const int v : S.control_points_study) {
    auto st = s;
    st.control_points = v;
    studies.push_back(study(st));
  }
  summary["studies"] = studies;

  // Set-point switching (Remark 1).
  std::vector<double> sw_t, sw_y, sw_r, sw_u, sw_yd;
  if (S.setpoint_times) {
    const std::vector<double>& times = *S.setpoint_times;
    const std::vector<double>& values = *S.setpoint_values;
    const auto segs = inversion::switch_setpoints(*inv, Approach::constrained, times, values, des.y0, des.transition_time);
    if (!segs.empty()) feasible(segs.back().solution);
    Json js = Json::array();
    for (size_t h = 0; h < segs.size(); ++h) {
      const double dur = h + 1 < segs.size() ? times[h + 1] - times[h] : s.transient_time;
      const long n = std::lround(dur / s.sample_step);
      const VectorXd tl = VectorXd::LinSpaced(n + 1, 0.0, dur);
      const auto tr = inversion::simulate(loop, segs[h].solution, tl, segs[h].x_start);
      const traj::SCurve<double> shape(0.0, des.transition_time, segs[h].from, segs[h].to);
      for (long k = 0; k < (h + 1 < segs.size() ? n : n + 1); ++k) {
        sw_t.push_back(times[h] + tl(k));
        sw_y.push_back(tr.y(k));
        sw_r.push_back(tr.r(k));
        sw_u.push_back(tr.u(k));
        sw_yd.push_back(shape(tl(k)));
      }
      js.push_back(Json{{"t_start", segs[h].t_start}, {"from", segs[h].from}, {"to", segs[h].to},
                        {"compute_time_s", segs[h].compute_time_s},
                        {"iterations", segs[h].solution.box.iterations},
                        {"max_abs_u", tr.u.cwiseAbs().maxCoeff()},
                        {"final_error", std::abs(tr.y(tr.y.size() - 1) - segs[h].to)}});
    }
    summary["setpoints"] = js;
  }

  Json headline = Json::array();
  headline.push_back(row("CA max |u| (bound " + detail::message(s.u_max) + ")", mca.max_abs_u, paper_value("ca_max_abs_u"), "N m"));
  headline.push_back(row("CA max |u(t_k)| at the samples, u_hat bounded (paper)", ca.max_abs_u, nullptr, "N m"));
  headline.push_back(row("CA max |u(t_k)| at the samples, u(t_k) bounded too", cs.max_abs_u, nullptr, "N m"));
  headline.push_back(row("CA max |u| on the fine grid, u(t_k) bounded too", mcs.max_abs_u, nullptr, "N m"));
  headline.push_back(row("CA tracking cost, u_hat bounded (paper)", ca.tracking_cost, nullptr, "m^2 s"));
  headline.push_back(row("CA tracking cost, u(t_k) bounded too", cs.tracking_cost, nullptr, "m^2 s"));
  headline.push_back(row("closed-loop eigenvalues vs placed poles (max relative)", pole_err, nullptr, "1"));
  headline.push_back(row("UA max |u| (violates the bound)", mua.max_abs_u, paper_value("ua_max_abs_u"), "N m"));
  headline.push_back(row("CA max |u_hat| (<= bound by convex hull)", mca.max_abs_uhat, nullptr, "N m"));
  headline.push_back(row("CA max |u - u_hat|", mca.max_abs_u_minus_uhat, nullptr, "N m"));
  headline.push_back(row("UA rms tracking error on [0, 3]", mua.rms_tracking_error, nullptr, "m"));
  headline.push_back(row("CA rms tracking error on [0, 3]", mca.rms_tracking_error, nullptr, "m"));
  headline.push_back(row("UA settling time (2 % band)", mua.settling_time, paper_value("settling_within"), "s"));
  headline.push_back(row("CA settling time (2 % band)", mca.settling_time, paper_value("settling_within"), "s"));
  headline.push_back(row("steady-state effort u~ = W_ru(0) y~_d", ca.u_ss, paper_value("u_steady"), "N m"));
  headline.push_back(row("CA box solve wall time", solve_s, nullptr, "s"));
  headline.push_back(row("CA build (D, D^T D, b) wall time", build_s + rhs_s, nullptr, "s"));
  summary["headline"] = headline;

  {
    std::vector<VectorXd> cols;
    VectorXd yd(tf.size());
    for (long k = 0; k < tf.size(); ++k) yd(k) = des.y(tf(k));
    cols = {tf, yd, tr_ua.y, tr_ca.y, tr_ua.u, tr_ca.u, tr_ca.u_hat, tr_ua.r, tr_ca.r, tr_cs.y, tr_cs.u, tr_cs.u_hat};
    io::write_csv(out.path("transient.csv"), {"t", "y_d", "y_ua", "y_ca", "u_ua", "u_ca", "uhat_ca", "r_ua", "r_ca",
                                              "y_cas", "u_cas", "uhat_cas"},
                  cols);
    // control points at their Greville abscissae t_i = mean of knots i+1..i+d
    const auto& kn = inv->basis().knots();
    const int ell = s.control_points, d = s.degree;
    VectorXd tg(ell);
    for (int i = 0; i < ell; ++i) tg(i) = d == 0 ? kn(i) : kn.segment(i + 1, d).mean();
    io::write_csv(out.path("control_points.csv"), {"t", "c_r_ua", "c_r_ca", "c_u_ca"}, {tg, ua.c_r, ca.c_r, ca.c_u});
    if (!sw_t.empty()) {
      auto v = [](const std::vector<double>& x) { return VectorXd(Eigen::Map<const VectorXd>(x.data(), long(x.size()))); };
      io::write_csv(out.path("setpoints.csv"), {"t", "y_d", "y", "r", "u"}, {v(sw_t), v(sw_yd), v(sw_y), v(sw_r), v(sw_u)});
    }
  }
  io::write_json(out.path("summary.json"), summary);
  out.commit();

  std::printf("%s: %s (l = %d, d = %d, t_t = %g s, t_s' = %g s, Q1 = %g, Q2 = %g, %g <= u <= %g)\n", kApp, stem.c_str(),
              s.control_points, s.degree, s.transient_time, s.sample_step, s.q1, s.q2, s.u_min, s.u_max);
  std::printf("  UA: max|u| = %.4g, max|e| = %.4g m, rms e[0,%g] = %.4g m, settles at %.3g s\n", mua.max_abs_u,
              mua.max_tracking_error, rms_end, mua.rms_tracking_error, mua.settling_time);
  std::printf("  CA: max|u| = %.4g, max|u_hat| = %.4g, max|u-u_hat| = %.4g, max|e| = %.4g m, rms e = %.4g m, settles at %.3g s\n",
              mca.max_abs_u, mca.max_abs_uhat, mca.max_abs_u_minus_uhat, mca.max_tracking_error,
              mca.rms_tracking_error, mca.settling_time);
  std::printf("  CA, u(t_k) bounded too: max|u(t_k)| = %.10g, max|u| (fine grid) = %.6g, rms e = %.4g m, "
              "tracking cost %.4g (paper formulation %.4g), %d active-set changes, %.3f ms\n",
              cs.max_abs_u, mcs.max_abs_u, mcs.rms_tracking_error, cs.tracking_cost, ca.tracking_cost,
              cs.ineq.iterations, cs.solve_wall_time_s * 1e3);
  std::printf("  closed-loop eigenvalues (balanced) vs placed poles: %.2e relative\n", pole_err);
  std::printf("  CA solve: %d primal-dual guesses + %d active-set changes, KKT residual %.3g, %.3f ms; "
              "build D, D^T D, b: %.3f ms\n", ca.box.guess_iterations, ca.box.iterations, ca.box.kkt_residual,
              solve_s * 1e3, (build_s + rhs_s) * 1e3);
  std::printf("  wrote %s/summary.json, transient.csv, control_points.csv%s\n", out_dir.c_str(),
              sw_t.empty() ? "" : ", setpoints.csv");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return flexinv::apps::scenario_main(argc, argv, kApp, "B-spline pseudo-inversion under saturation constraints (Jetto, Orsini & Romagnoli)", "scenarios/jetto-orsini-romagnoli.json",
                                       bspline_pseudoinversion::schema(),
                                       [](const std::string& f) { bspline_pseudoinversion::read(f); }, run);
}
