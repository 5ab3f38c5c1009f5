// flexinv-manipulator-inversion SCENARIO [--out DIR]
//
// Stable inversion for an N-link flexible manipulator (De Luca, Panzieri &
// Ulivi, section 3) on the FLEXARM experiment of their section 4, or on an
// N-link arm from beams (scenarios/three-link.json): the tip
// path (7th-order rest-to-rest polynomials), δ_d by regulation (method 1),
// iterative FFT (method 2) and iterative learning (method 3), the nominal
// torque of eq. (6), and CVODE runs of the nonlinear model under eq. (20)
// from the preloaded state, from rest at t = 0, and on a perturbed model.
// Writes DIR/summary.json and DIR/<method>.csv (docs/manipulator_inversion.md).

#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "flexinv/io/csv.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/scenario/arm.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "flexinv/version.hpp"

#include "manipulator_inversion_scenario.hpp"
#include "progress_line.hpp"
#include "scenario_main.hpp"

#include <cmath>
#include <complex>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;
using io::Json;

namespace {

namespace manipulator_inversion = flexinv::apps::manipulator_inversion;
using manipulator_inversion::kApp;
constexpr double kDeg = 180.0 / std::numbers::pi;

Json headline(const std::string& q, const Json& computed, const Json& paper, const std::string& unit) {
  return Json{{"quantity", q}, {"computed", computed}, {"paper", paper}, {"unit", unit}};
}

Json vec(const VectorXd& v) { return io::to_json(v); }

struct Run {
  sim::Trajectory tr;
  VectorXd max_err_deg;
};

Run closed_loop(const model::FlexibleModel& m, const NominalTrajectory& nom, const MatrixXd& fp, const MatrixXd& fd,
                sim::JointMeasure measure, const sim::InitialState& x0, const VectorXd& times,
                const sim::CvodeSettings& cs, double t_from = -1e300) {
  ClosedLoopRun c = simulate_closed_loop(m, nom, pd_loop(nom, fp, fd, measure, t_from), x0, times, cs);
  return Run{std::move(c.trajectory), c.max_tip_error * kDeg};
}

// The arm of a scenario, its perturbed copy and the deformation dynamics
// (built from the concrete model type, so the Lagrangian fast path applies).
struct Arm {
  std::unique_ptr<model::FlexibleModel> nominal, perturbed;
  std::unique_ptr<DeformationDynamics> dyn;
  Json perturbation;
};

// The models of the validated settings; a model the library refuses becomes a
// ScenarioError naming where it came from.
Arm load_arm(const manipulator_inversion::Settings& S, const std::string& where) {
  auto built = [](const std::string& what, auto make) {
    try {
      return make();
    } catch (const ScenarioError&) {
      throw;
    } catch (const Error& e) {
      throw ScenarioError(what + ": " + e.what());
    }
  };
  Arm a;
  if (S.manipulator) {
    // Perturbed: every EI and the payload scaled (modal frequencies scale as √EI).
    const model::ManipulatorParameters par = scenario::manipulator_parameters_from_json(S.model);
    model::ManipulatorParameters ppar = par;
    for (model::LinkParameters& l : ppar.links) l.flexural_rigidity *= S.ei_scale;
    ppar.payload_mass *= S.payload_scale;
    auto nominal = built(S.model_where, [&] { return std::make_unique<model::Manipulator>(par); });
    a.dyn = built(S.model_where, [&] { return std::make_unique<DeformationDynamics>(*nominal); });
    a.nominal = std::move(nominal);
    a.perturbed = built(where + ": perturbation", [&] { return std::make_unique<model::Manipulator>(ppar); });
    a.perturbation = Json{{"flexural_rigidity_scale", S.ei_scale}, {"payload_scale", S.payload_scale}};
    return a;
  }
  const model::LumpedArmParameters par = scenario::lumped_parameters_from_json(S.model, S.model_where);
  // Perturbed: modal frequencies and h1, h2 scaled.
  model::LumpedArmParameters ppar = par;
  ppar.frequency_hz *= S.fscale;
  ppar.h *= S.hscale;
  auto nominal = built(S.model_where, [&] { return std::make_unique<model::LumpedArm>(par); });
  a.dyn = built(S.model_where, [&] { return std::make_unique<DeformationDynamics>(*nominal); });
  a.nominal = std::move(nominal);
  a.perturbed = built(where + ": perturbation", [&] { return std::make_unique<model::LumpedArm>(ppar); });
  a.perturbation = Json{{"frequency_scale", S.fscale}, {"h_scale", S.hscale}};
  return a;
}

MatrixXd diag_from(const VectorXd& v, const std::string& key, int n) {
  flexinv::detail::require_size(key.c_str(), v.size(), n);
  return v.asDiagonal();
}

int run(const std::string& scenario, std::string out_dir) {
  namespace fs = std::filesystem;
  // --- every setting read and validated, the models built, the output folder checked: before any work
  const manipulator_inversion::Settings S = manipulator_inversion::read(scenario);
  const std::string stem = fs::path(scenario).stem().string();
  if (out_dir.empty()) out_dir = "out/" + stem;
  const std::string where = scenario;

  // Model: an inline lumped object, a file next to the scenario, or an inline
  // N-link arm from beams ("type": "manipulator").
  const Arm a = load_arm(S, where);
  const model::FlexibleModel& arm = *a.nominal;
  const model::FlexibleModel& perturbed = *a.perturbed;
  const DeformationDynamics& dyn = *a.dyn;
  const int n = arm.joints();

  // Tip path: 7th-order rest-to-rest polynomial per output (transition order 3).
  const VectorXd y0 = S.start_deg / kDeg;
  const VectorXd y1 = S.end_deg / kDeg;
  flexinv::detail::require_size("path.start_deg", y0.size(), n);
  flexinv::detail::require_size("path.end_deg", y1.size(), n);
  const double T = S.T;
  const int order = S.order;
  const TipPath path = rest_to_rest_tip_path(y0, y1, T, order);
  const double delta = S.delta;
  const double t0 = -delta, t1 = T + delta;

  const MatrixXd fp = diag_from(S.F_P, "feedback.F_P", n);
  const MatrixXd fd = diag_from(S.F_D, "feedback.F_D", n);
  const sim::JointMeasure measure = S.measure == "collocated" ? sim::JointMeasure::collocated : sim::JointMeasure::coordinates;

  sim::CvodeSettings cs;
  cs.rtol = S.rtol;
  cs.atol = S.atol;
  const double dt_out = S.dt_out;
  const int n_out = static_cast<int>(std::round((t1 - t0) / dt_out)) + 1;
  const VectorXd times = VectorXd::LinSpaced(n_out, t0, t1);
  const int n_rest = static_cast<int>(std::round(t1 / dt_out)) + 1;
  const VectorXd times_rest = VectorXd::LinSpaced(n_rest, 0.0, t1);
  io::OutputFolder out(out_dir);

  const Json paper = S.paper;
  Json summary;
  summary["app"] = kApp;
  summary["flexinv_version"] = flexinv::version();
  summary["schema"] = manipulator_inversion::schema().version;
  summary["scenario"] = stem;
  summary["motion_time_s"] = T;
  summary["delta_s"] = delta;
  summary["perturbation"] = a.perturbation;
  summary["zeros"] = Json::array();
  for (const std::complex<double>& z : dyn.linearize(dyn.joint_angles(path(t1).y, dyn.rest_deformation(path(t1).y))).zeros)
    summary["zeros"].push_back(Json{{"re", z.real()}, {"im", z.imag()}, {"text", describe_zero(z)}});
  Json headlines = Json::array();
  Json jm_out = Json::object();
  double sim_wall = 0;
  std::map<std::string, DeformationPath> paths;
  long sim_steps = 0;

  for (const std::string name : {"regulation", "fft", "ilc"}) {
    if ((name == "regulation" && !S.regulation) || (name == "fft" && !S.fft) || (name == "ilc" && !S.ilc)) continue;
    IterationReport rep;
    DeformationPath dpath;
    Json extra = Json::object();
    if (name == "regulation") {
      RegulationSettings s = *S.regulation;
      s.progress = flexinv::apps::progress_line(kApp);
      const RegulationResult r = invert_regulation(dyn, path, T, s);
      rep = r;
      const RegulatedDeformation d = r.delta;
      dpath = [d](double t) { return d.sample(t); };
      extra = Json{{"preload_jump", r.preload_jump}, {"discharge_jump", r.discharge_jump},
                   {"max_tip_deflection_rad", r.max_tip_deflection}};
    } else if (name == "fft") {
      FftSettings s = *S.fft;
      s.progress = flexinv::apps::progress_line(kApp);
      const FftResult r = invert_fft(dyn, path, t0, t1, s);
      rep = r;
      const PeriodicSignal d = r.delta;
      dpath = [d](double t) { return d.sample(t); };
      extra = Json{{"wrap_error", r.wrap_error}, {"wrap_relative", r.wrap_relative}, {"window_ok", r.window_ok},
                   {"window_message", r.window.message}, {"max_tip_deflection_rad", r.max_tip_deflection}};
    } else {
      IlcSettings s = *S.ilc;
      s.progress = flexinv::apps::progress_line(kApp);
      const IlcResult r = invert_ilc(dyn, path, t0, t1, s);
      rep = r;
      const PeriodicSignal d = r.delta;
      dpath = [d](double t) { return d.sample(t); };
      extra = Json{{"wrap_error", r.wrap_error}, {"wrap_relative", r.wrap_relative}, {"window_ok", r.window_ok},
                   {"window_message", r.window.message}, {"max_tip_deflection_rad", r.max_tip_deflection},
                   {"filter", to_string(r.filter)}, {"gain_p_used", r.gain_p}, {"cutoff_used", r.cutoff}};
    }
    if (rep.status == DeformationStatus::diverged)
      throw Error(flexinv::detail::message(name, " diverged: ", rep.message));
    if (extra.contains("window_ok") && !extra["window_ok"].get<bool>())
      std::cerr << kApp << ": warning: " << name << ": " << extra["window_message"].get<std::string>() << "\n";

    paths[name] = dpath;
    const NominalTrajectory nom(dyn, path, dpath);
    const sim::InitialState pre = preloaded_state(nom, t0);
    const Run nominal = closed_loop(arm, nom, fp, fd, measure, pre, times, cs);
    sim_wall = nominal.tr.stats.wall_time_s;
    sim_steps = nominal.tr.stats.steps;
    const sim::InitialState rest = rest_state(nom, 0.0);
    const Run from_rest = closed_loop(arm, nom, fp, fd, measure, rest, times_rest, cs, 0.0);
    const Run pert = closed_loop(perturbed, nom, fp, fd, measure, pre, times, cs);
    VectorXd peak = VectorXd::Zero(n);
    for (Eigen::Index k = 0; k < times.size(); ++k) peak = peak.cwiseMax(nominal.tr.u.col(k).cwiseAbs());

    Json jr = {{"iterations", rep.iterations},
               {"final_residual", rep.final_residual},
               {"stop_reason", to_string(rep.status)},
               {"message", rep.message},
               {"wall_time_s", rep.wall_time_s},
               {"residual_history", rep.residual_history},
               {"max_tracking_error_deg", vec(nominal.max_err_deg)},
               {"max_tracking_error_deg_from_rest", vec(from_rest.max_err_deg)},
               {"max_tracking_error_deg_perturbed", vec(pert.max_err_deg)},
               {"peak_torque", vec(peak)}};
    jr.update(extra);
    jm_out[name] = jr;

    // CSV for the figures: desired / actual outputs, errors, torques,
    // joint velocities, tip deformation angle Φ_δ δ and its rate.
    const MatrixXd phi = arm.output_map();
    const MatrixXd phid = phi.rightCols(arm.deformations());
    std::vector<std::string> header{"t [s]"};
    std::vector<VectorXd> cols(1, times);
    auto add = [&](const std::string& h, const VectorXd& c) { header.push_back(h); cols.push_back(c); };
    const Eigen::Index K = times.size();
    MatrixXd yd(n, K), thd(n, K), wtip(2, K), wtip_a(2, K), tau_d(n, K), yp(n, K);
    for (Eigen::Index k = 0; k < K; ++k) {
      const ConfigurationSample c = nom.reference(times[k]);
      yd.col(k) = nom.tip(times[k]).y;
      thd.col(k) = c.qdot.head(n);
      tau_d.col(k) = nom.torque(times[k]);
      wtip(0, k) = (phid * c.q.tail(arm.deformations()))(n - 1);
      wtip(1, k) = (phid * c.qdot.tail(arm.deformations()))(n - 1);
      wtip_a(0, k) = (phid * nominal.tr.q.col(k).tail(arm.deformations()))(n - 1);
      wtip_a(1, k) = (phid * nominal.tr.qdot.col(k).tail(arm.deformations()))(n - 1);
      yp.col(k) = pert.tr.y.col(k);
    }
    for (int i = 0; i < n; ++i) {
      const std::string s = std::to_string(i + 1);
      add("y" + s + "_d [deg]", yd.row(i).transpose() * kDeg);
      add("y" + s + " [deg]", nominal.tr.y.row(i).transpose() * kDeg);
      add("e" + s + " [deg]", (nominal.tr.y.row(i) - yd.row(i)).transpose() * kDeg);
      add("e" + s + "_perturbed [deg]", (yp.row(i) - yd.row(i)).transpose() * kDeg);
      add("tau" + s + "_d [N m]", tau_d.row(i).transpose());
      add("tau" + s + " [N m]", nominal.tr.u.row(i).transpose());
      add("theta" + s + "_dot_d [rad/s]", thd.row(i).transpose());
      add("theta" + s + "_dot [rad/s]", nominal.tr.qdot.row(i).transpose());
    }
    add("tip_deflection_d [deg]", wtip.row(0).transpose() * kDeg);
    add("tip_deflection [deg]", wtip_a.row(0).transpose() * kDeg);
    add("tip_deflection_rate_d [rad/s]", wtip.row(1).transpose());
    add("tip_deflection_rate [rad/s]", wtip_a.row(1).transpose());
    io::write_csv(out.path(name + ".csv"), header, cols);
    // Same run from rest (no preaction), for the comparison figure.
    std::vector<VectorXd> rc{times_rest};
    std::vector<std::string> rh{"t [s]"};
    for (int i = 0; i < n; ++i) {
      VectorXd e(times_rest.size());
      for (Eigen::Index k = 0; k < times_rest.size(); ++k)
        e[k] = (from_rest.tr.y(i, k) - nom.tip(times_rest[k]).y[i]) * kDeg;
      rh.push_back("e" + std::to_string(i + 1) + " [deg]");
      rc.push_back(e);
    }
    io::write_csv(out.path(name + "_from_rest.csv"), rh, rc);

    const Json pe = paper.contains("max_tracking_error_deg") ? paper.at("max_tracking_error_deg") : Json(nullptr);
    if (name == "ilc") {
      headlines.push_back(headline("ilc iterations to eps_e", rep.iterations,
                                   paper.contains("ilc_iterations") ? paper.at("ilc_iterations") : Json(nullptr), "1"));
      headlines.push_back(headline("ilc final eps_e", rep.final_residual, Json(nullptr), "N m"));
    }
    headlines.push_back(headline(name + " max tracking error (nominal model; paper: real arm)",
                                 vec(nominal.max_err_deg), pe, "deg"));
    headlines.push_back(headline(name + " max tracking error (perturbed model)", vec(pert.max_err_deg), pe, "deg"));
    headlines.push_back(headline(name + " max tracking error from rest", vec(from_rest.max_err_deg), Json(nullptr), "deg"));

    std::cout << name << ": " << to_string(rep.status) << " after " << rep.iterations << " iterations, residual "
              << rep.final_residual << " N m, max error [deg] nominal " << nominal.max_err_deg.transpose() << ", from rest "
              << from_rest.max_err_deg.transpose() << ", perturbed " << pert.max_err_deg.transpose() << ", peak torque "
              << peak.transpose() << " N m, " << rep.wall_time_s << " s\n";
  }
  summary["methods"] = jm_out;
  // Method comparison: max over the window of the tip-deflection difference (deg).
  Json cmp = Json::object();
  const MatrixXd phid = arm.output_map().rightCols(arm.deformations());
  for (auto a = paths.begin(); a != paths.end(); ++a)
    for (auto b = std::next(a); b != paths.end(); ++b) {
      double dmax = 0;
      for (Eigen::Index k = 0; k < times.size(); ++k)
        dmax = std::max(dmax, (phid * (a->second(times[k]).delta - b->second(times[k]).delta)).lpNorm<Eigen::Infinity>());
      cmp[a->first + "_vs_" + b->first] = dmax * kDeg;
      std::cout << "max tip-deflection difference " << a->first << " vs " << b->first << ": " << dmax * kDeg << " deg\n";
    }
  summary["max_tip_deflection_difference_deg"] = cmp;
  if (cmp.contains("fft_vs_ilc"))
    headlines.push_back(headline("fft vs ilc max tip-deflection difference", cmp["fft_vs_ilc"], Json(nullptr), "deg"));
  summary["simulation_wall_time_s"] = sim_wall;
  summary["simulation_steps"] = sim_steps;
  summary["headline"] = headlines;
  io::write_json(out.path("summary.json"), summary);
  out.commit();
  std::cout << "wrote " << out_dir << "/summary.json\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return flexinv::apps::scenario_main(argc, argv, kApp, "Stable inversion for flexible manipulators (De Luca, Panzieri & Ulivi), FLEXARM experiment", "scenarios/deluca-panzieri-ulivi.json",
                                       manipulator_inversion::schema(),
                                       [](const std::string& f) { manipulator_inversion::read(f); }, run);
}
