// flexinv-optimal-inversion SCENARIO [--out DIR]
//
// Minimum-time exact stable inversion of Piazzi & Visioli: reads a plant
// (zeros / poles / gain, or transfer-function coefficients), the transition
// order l, y1, the hub limits (15)–(17), ε0, ε1 and optionally a "true" plant
// (model mismatch); computes τ* (certified checks), t_s, t_f, θ_a; feeds θ_a
// through the design and true plants by exact forced response; writes
// DIR/summary.json and DIR/trajectory.csv (see docs/optimal_inversion.md).

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/plant_conversion.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/io/csv.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/model/single_link.hpp"
#include "flexinv/version.hpp"

#include "optimal_inversion_scenario.hpp"
#include "progress_line.hpp"
#include "scenario_main.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

using namespace flexinv;
using inversion::ZpkPlant;
using io::Json;

namespace {

namespace optimal_inversion = flexinv::apps::optimal_inversion;
using optimal_inversion::kApp;

bool stable(const ZpkPlant<double>& g) {
  for (Eigen::Index i = 0; i < g.poles.size(); ++i)
    if (std::real(g.poles[i]) >= 0) return false;
  return true;
}

Json extrema_json(const inversion::Extrema<double>& e) {
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(v > 0 ? "+inf" : "-inf"); };
  return Json{{"max", e.max_value}, {"max_upper_bound", e.max_upper}, {"t_max", num(e.t_max)},
              {"min", e.min_value}, {"min_lower_bound", e.min_lower}, {"t_min", num(e.t_min)},
              {"certified_bound", e.bound}, {"evaluations", e.evaluations}};
}

Json row(const std::string& q, const Json& computed, const Json& paper, const std::string& unit) {
  return Json{{"quantity", q}, {"computed", computed}, {"paper", paper}, {"unit", unit}};
}

/// ε (log-bisection) for which `f(ε)` crosses `target`, f monotone decreasing in ε.
template <class F>
double solve_eps(F f, double target) {
  double lo = std::log(1e-9), hi = std::log(1e-1);
  if ((f(std::exp(lo)) - target) * (f(std::exp(hi)) - target) > 0) return NAN;
  for (int i = 0; i < 60; ++i) {
    const double mid = (lo + hi) / 2;
    if ((f(std::exp(mid)) - target) * (f(std::exp(lo)) - target) > 0) lo = mid;
    else hi = mid;
  }
  return std::exp((lo + hi) / 2);
}

int run(const std::string& scenario_path, std::string out_dir) {
  // --- every setting read and validated, every plant built, the output folder checked: before any work
  const optimal_inversion::Settings S = optimal_inversion::read(scenario_path);
  const std::string stem = std::filesystem::path(scenario_path).stem().string();
  if (out_dir.empty()) out_dir = "out/" + stem;

  const double y1 = S.y1;
  const int order = S.order;
  const auto plant = scenario::build_plant(S.plant, y1);
  const inversion::HubLimits<double> lim = S.limits;
  const double eps0 = S.eps0;
  const double eps1 = S.eps1;
  const inversion::MinTimeSettings<double> ms = S.search;
  const double t_end_extra = S.after_t_f;
  const int samples = S.samples;
  const double true_horizon = S.true_horizon;
  const Json paper = S.paper;
  auto paper_value = [&](const char* key) { return paper.contains(key) ? paper.at(key) : Json(nullptr); };
  std::optional<ZpkPlant<double>> true_plant;
  if (S.true_plant) true_plant = scenario::build_plant(*S.true_plant, y1);
  std::vector<ZpkPlant<double>> variant_plants;
  for (const auto& v : S.variants) variant_plants.push_back(scenario::build_plant(v, y1));
  io::OutputFolder out(out_dir);

  // --- design: expansion, τ* search, certified peaks, truncation
  const auto e = inversion::InverseExpansion<double>::from_plant(plant);
  inversion::MinTimeSettings<double> ms_progress = ms;  // the first call reports progress, the timed repeats do not
  ms_progress.progress = flexinv::apps::progress_line(kApp);
  const auto r = inversion::minimum_time(e, order, y1, lim, ms_progress);
  // no feasible τ (infeasible, or undecided with no certified feasible τ): nothing to verify
  // or write; ends the run as a bad scenario does
  if (r.status == inversion::MinTimeStatus::infeasible || std::isnan(r.tau_star)) throw Infeasible(r.message);
  // repeat the search to time it without first-call effects
  double best = r.wall_time_s;
  for (int i = 0; i < 20; ++i) best = std::min(best, inversion::minimum_time(e, order, y1, lim, ms).wall_time_s);
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(order, y1, r.tau_star));
  std::vector<inversion::Extrema<double>> ex;
  for (int d = 0; d < (lim.has_jerk() ? 4 : 3); ++d) ex.push_back(inversion::certified_extrema(inv, d));
  const auto tr = inversion::truncate(inv, eps0, eps1);

  // --- verification on the design plant (exact forced response, not the inversion's formulas)
  const double t_end = std::max(tr.t_f, r.tau_star) + t_end_extra;
  const VectorXd grid = inversion::uniform_grid(tr.preaction_start, t_end, samples);
  const auto design = inversion::simulate_tip(plant, inv, tr, grid);
  // the exact (untruncated) inversion, truncated far out: the inversion error alone
  const auto tr_exact = inversion::truncate(inv, 1e-14, 1e-14);
  const auto exact = inversion::simulate_tip(
      plant, inv, tr_exact, inversion::uniform_grid(tr_exact.preaction_start, std::max(tr_exact.t_f, t_end), samples));

  Json summary;
  summary["app"] = kApp;
  summary["flexinv_version"] = flexinv::version();
  summary["schema"] = optimal_inversion::schema().version;
  summary["scenario"] = stem;
  summary["tau_star"] = r.tau_star;
  summary["tau_infeasible"] = r.tau_infeasible;
  summary["active_constraint"] = r.active_constraint;
  summary["violated_below_tau_star"] = r.violated_below;
  summary["search_status"] = inversion::to_string(r.status);
  summary["search_message"] = r.message;
  summary["minimality"] = r.minimality == inversion::Minimality::Certified
                              ? "certified: every tau <= certified_below is infeasible (small-tau bound below certificate_floor, branch and bound on tau above)"
                              : (r.minimality == inversion::Minimality::Uncertified ? "not certified: " + r.message
                                                                                     : std::string("bisection only"));
  summary["certified_below"] = r.certified_below;
  summary["certificate_floor"] = r.certificate_floor;
  summary["certificate_steps"] = r.certificate_steps;
  summary["scan_spacing"] = r.scan_spacing;
  summary["scan_found_earlier_island"] = r.scan_moved;
  summary["t_s"] = tr.preaction_start;
  summary["t_f"] = tr.t_f;
  summary["hub_motion_time"] = tr.t_f - tr.preaction_start;
  summary["theta_f"] = inv.theta_f();
  summary["peak_theta"] = ex[0].max_value;
  summary["min_theta"] = ex[0].min_value;
  summary["peak_theta_dot"] = std::max(ex[1].max_value, -ex[1].min_value);
  summary["peak_theta_ddot"] = std::max(ex[2].max_value, -ex[2].min_value);
  summary["extrema"] = Json{{"theta", extrema_json(ex[0])}, {"theta_dot", extrema_json(ex[1])},
                            {"theta_ddot", extrema_json(ex[2])}};
  if (lim.has_jerk()) {
    summary["peak_theta_dddot"] = std::max(ex[3].max_value, -ex[3].min_value);
    summary["extrema"]["theta_dddot"] = extrema_json(ex[3]);
  }
  summary["tip_error_design"] = design.tip_error;
  summary["tip_error_design_untruncated"] = exact.tip_error;
  summary["residual_design"] = design.residual;
  summary["cancellation"] = inv.cancellation();
  const auto acc = inv.accuracy();
  summary["predicted_theta_error_bound"] = acc.theta_error;
  summary["predicted_tip_error_bound"] = acc.tip_error;
  summary["search_wall_time_s"] = best;
  summary["search"] = Json{{"constraint_checks", r.constraint_checks}, {"evaluations", r.evaluations},
                           {"bisection_iterations", r.iterations}, {"bracket_steps", r.bracket_steps},
                           {"tau_tolerance", ms.tau_tolerance}, {"scan_points", ms.scan_points},
                           {"wall_time_first_call_s", r.wall_time_s}};
  summary["limits"] = Json{{"theta_min", lim.theta_min}, {"theta_max", lim.theta_max},
                           {"theta_dot_max", lim.theta_dot_max}, {"theta_ddot_max", lim.theta_ddot_max}};
  summary["eps0"] = eps0;
  summary["eps1"] = eps1;

  // --- the truncation readings that reproduce the printed t_s, t_f (docs)
  if (paper.contains("t_f")) {
    const double target = paper.at("t_f").get<double>();
    summary["eps1_reproducing_paper_t_f"] =
        solve_eps([&](double eps) { return inversion::truncate(inv, eps0, eps).t_f; }, target);
  }
  if (paper.contains("t_s")) {
    const double target = paper.at("t_s").get<double>();
    summary["eps0_reproducing_paper_t_s"] =
        solve_eps([&](double eps) { return -inversion::truncate(inv, eps, eps1).preaction_start; }, -target);
  }

  // --- true plant(s): model mismatch
  std::vector<VectorXd> columns{design.times, design.theta, VectorXd(grid.size()), VectorXd(grid.size()),
                                design.y_desired, design.y};
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    columns[2][i] = inversion::truncated_value(inv, tr, grid[i], 1);
    columns[3][i] = inversion::truncated_value(inv, tr, grid[i], 2);
  }
  std::vector<std::string> header{"t [s]", "theta [rad]", "theta_dot [rad/s]", "theta_ddot [rad/s^2]",
                                  "y_desired [m]", "y_simulated [m]"};
  Json headline = Json::array();
  headline.push_back(row("tau* (minimum transition time)", r.tau_star, paper_value("tau_star"), "s"));
  headline.push_back(row("t_s (preaction start)", tr.preaction_start, paper_value("t_s"), "s"));
  headline.push_back(row("t_f (hub settles)", tr.t_f, paper_value("t_f"), "s"));
  if (paper.contains("t_f"))
    headline.push_back(row("t_f with eps1 = 1e-4 (the reading that prints as the paper's t_f)",
                           inversion::truncate(inv, eps0, 1e-4).t_f, paper_value("t_f"), "s"));
  headline.push_back(row("t_f - t_s (hub motion time)", tr.t_f - tr.preaction_start, paper_value("hub_motion_time"), "s"));
  headline.push_back(row("theta_f = y1/G(0)", inv.theta_f(), paper_value("theta_f"), "rad"));
  headline.push_back(row("peak |theta_ddot| (limit " + detail::message(lim.theta_ddot_max) + ")",
                         summary["peak_theta_ddot"], nullptr, "rad/s^2"));
  headline.push_back(row("peak |theta_dot| (limit " + detail::message(lim.theta_dot_max) + ")",
                         summary["peak_theta_dot"], nullptr, "rad/s"));
  headline.push_back(row("tip error on design plant (eps0, eps1 truncation)", design.tip_error, nullptr, "m"));
  headline.push_back(row("tip error on design plant (untruncated)", exact.tip_error, nullptr, "m"));
  if (true_plant) {
    const auto& gt = *true_plant;
    const VectorXd tgrid = inversion::uniform_grid(tr.preaction_start, std::max(t_end, true_horizon), samples * 4);
    const auto tc = inversion::simulate_tip(gt, inv, tr, tgrid);
    summary["residual_true"] = tc.residual;
    summary["tip_error_true"] = tc.tip_error;
    summary["true_plant_stable"] = stable(gt);
    headline.push_back(row("residual |y - y1| after tau*, true plant", tc.residual, nullptr, "m"));
    // on the CSV grid
    const auto tcg = inversion::simulate_tip(gt, inv, tr, grid);
    columns.push_back(tcg.y);
    header.push_back("y_true [m]");
  }
  if (!S.variants.empty()) {
    Json variants = Json::array();
    for (std::size_t vi = 0; vi < S.variants.size(); ++vi) {
      const std::string& name = S.variants[vi].name;
      const auto& gv = variant_plants[vi];
      const VectorXd tgrid = inversion::uniform_grid(tr.preaction_start, std::max(t_end, true_horizon), samples * 4);
      const auto vc = inversion::simulate_tip(gv, inv, tr, tgrid);
      const bool st = stable(gv);
      if (st) {  // stable readings go to the CSV too
        columns.push_back(inversion::simulate_tip(gv, inv, tr, grid).y);
        header.push_back("y_variant_" + std::to_string(variants.size()) + " [m]");
      }
      headline.push_back(row("residual over " + detail::message(tgrid[tgrid.size() - 1]) + " s, " + name,
                             vc.residual, nullptr, "m"));
      variants.push_back(Json{{"name", name}, {"stable", st},
                              {"residual_over_horizon", vc.residual}, {"horizon", tgrid[tgrid.size() - 1]},
                              {"note", st ? "bounded residual" : "unstable pole: no bounded residual; the value grows with the horizon"}});
    }
    summary["true_plant_variants"] = variants;
  }
  summary["headline"] = headline;
  io::write_json(out.path("summary.json"), summary);
  io::write_csv(out.path("trajectory.csv"), header, columns);
  out.commit();

  std::printf("%s: %s\n", kApp, stem.c_str());
  std::printf("  tau* = %.6f s (paper %s), active constraint: %s, search %.1f us (%ld checks)\n", r.tau_star,
              paper_value("tau_star").dump().c_str(), r.active_constraint.c_str(), best * 1e6,
              r.constraint_checks);
  std::printf("  t_s = %.4f s (paper %s), t_f = %.4f s (paper %s), theta_f = %.5f rad\n", tr.preaction_start,
              paper_value("t_s").dump().c_str(), tr.t_f, paper_value("t_f").dump().c_str(), inv.theta_f());
  std::printf("  peaks: theta %.5f rad, |theta_dot| %.4f rad/s, |theta_ddot| %.4f rad/s^2\n",
              ex[0].max_value, summary["peak_theta_dot"].get<double>(), summary["peak_theta_ddot"].get<double>());
  std::printf("  tip error on design plant %.3g m (untruncated %.3g m)", design.tip_error, exact.tip_error);
  if (summary.contains("residual_true")) std::printf(", residual on true plant %.4g m", summary["residual_true"].get<double>());
  if (acc.status != inversion::AccuracyStatus::accurate)
    std::printf("\n  warning: the closed form is predicted to miss the tip by up to %.2g m (theta error bound %.2g rad): "
                "use a larger tau or a lower order", acc.tip_error, acc.theta_error);
  std::printf("\n  wrote %s/summary.json, trajectory.csv\n", out_dir.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return flexinv::apps::scenario_main(argc, argv, kApp, "Minimum-time exact stable inversion with transition polynomials (Piazzi & Visioli)", "scenarios/piazzi-visioli.json",
                                       flexinv::apps::optimal_inversion::schema(),
                                       [](const std::string& f) { flexinv::apps::optimal_inversion::read(f); }, run);
}
