// Robust B-spline pseudo-inversion (inversion/robust_pseudo.hpp), checked by
// simulation through the loops themselves (lti::ForcedResponder via
// inversion::simulate, and the comparison's modal response of the true plant
// W_ry(s/k) built from zeros and poles): exact at the nominal loop, the effort
// box held by the simulated u of every variant, the KKT conditions of the
// solve, less tracking error than the nominal design on perturbed loops, and
// clear errors for bad settings. The hidden case [.table] prints the
// comparison table of docs/comparison.md ("Robust pseudo-inversion").
#include <catch2/catch.hpp>

#include "support/robust_problems.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace flexinv;
using inversion::RobustPseudoInverter;
using inversion::RobustPseudoSettings;

namespace {

lti::StateSpace<double> scaled(lti::StateSpace<double> s, double k) {
  s.A *= k;
  s.B *= k;
  return s;
}

std::function<double(double)> desired(const compare::CompareScenario& sc) {
  const traj::SCurve<double> s(sc.pseudo.desired_a, sc.pseudo.desired_b, 0.0, sc.y1);
  return [s](double t) { return s(t); };
}

// a 4x finer grid than the design's samples
VectorXd fine_grid(double t_end, double step) {
  const long n = std::lround(t_end / step);
  VectorXd t(n + 1);
  for (long k = 0; k <= n; ++k) t(k) = step * double(k);
  return t;
}

}  // namespace

TEST_CASE("robust pseudo-inversion, Jetto loop: exact at the nominal loop, box in every variant, KKT") {
  const auto sc = testing::jetto();
  auto st = testing::robust_settings(sc, 0.15);
  st.nominal.u_min = -4;
  st.nominal.u_max = 4;
  const RobustPseudoInverter<double> inv(sc.closed_loop.loop, st);
  REQUIRE(inv.frequency_scales().size() == 5);
  const auto sol = inv.solve(desired(sc), sc.y1, sc.pseudo.desired_b);
  REQUIRE(sol.ok());
  CHECK(sol.ineq.stationarity <= 1e-8 * std::max(1.0, sol.ineq.x.cwiseAbs().maxCoeff()));
  for (Eigen::Index i = 0; i < sol.ineq.multipliers.size(); ++i) CHECK(sol.ineq.multipliers(i) >= 0);
  // û inside the box exactly (eq. (35))
  CHECK(sol.c_u.maxCoeff() <= 4);
  CHECK(sol.c_u.minCoeff() >= -4);
  // nominal: the loop simulated through its own state space (exact piecewise-polynomial response)
  const double tt = st.nominal.transient_time;
  const VectorXd t = fine_grid(tt + 5, st.nominal.sample_step / 4);
  const auto tr = inversion::simulate(sc.closed_loop.loop, sol, t);
  double after = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k)
    if (t(k) >= tt) after = std::max(after, std::abs(tr.y(k) - sc.y1));
  CHECK(after <= 1e-4 * sc.y1);
  // and on the comparison's true plant W_ry (zeros and poles, not the design's state space)
  const auto m = compare::measure(compare::ModalPlant(sc.design), sol.reference(), sc.y1, sc.measure);
  CHECK(m.residual_vibration <= 1e-4);
  // every variant: u simulated at the samples inside the box (solver tolerance), and
  // on the 4x finer grid within what sampling allows (|u'| t_s'/8 between samples)
  for (size_t i = 0; i < inv.frequency_scales().size(); ++i) {
    const double k = inv.frequency_scales()[i];
    CAPTURE(k);
    const auto tv = inversion::simulate(scaled(sc.closed_loop.loop, k), sol, t);
    double at_samples = 0, fine = 0, slope = 0;
    for (Eigen::Index j = 0; j < t.size(); ++j) {
      fine = std::max(fine, std::abs(tv.u(j)));
      if (j % 4 == 0) at_samples = std::max(at_samples, std::abs(tv.u(j)));
      if (j > 0) slope = std::max(slope, std::abs(tv.u(j) - tv.u(j - 1)) / (t(j) - t(j - 1)));
    }
    CHECK(at_samples <= 4 * (1 + 1e-9));
    CHECK(fine <= 4 + slope * st.nominal.sample_step / 2);
    CHECK(std::abs(sol.variant_max_abs_u[i] - at_samples) <= 1e-9 * 4);
  }
  CHECK(sol.max_u_violation <= 1e-9 * 4);
}

TEST_CASE("robust pseudo-inversion, Jetto loop: settles sooner than the nominal design on detuned loops") {
  const auto sc = testing::jetto();
  const compare::ModalPlant wru(sc.closed_loop.to_input);
  const auto ib = testing::input_bound(sc, wru);
  const compare::Command nom = compare::pseudo_inversion_command(sc.closed_loop.loop, sc.pseudo.settings,
                                                                 sc.pseudo.desired_a, sc.pseudo.desired_b, sc.y1, ib,
                                                                 sc.pseudo.tighten_rounds);
  const compare::Command rob = testing::robust_command(sc, testing::robust_settings(sc, 0.3), ib, "robust_pseudo");
  CHECK(rob.limits_respected);
  // the latest settle time over the loops W_ry(s/k), k = 0.85 … 1.15, by compare::measure on the scaled zeros and poles
  CHECK(testing::worst_settle(sc, rob.u, 0.15) < testing::worst_settle(sc, nom.u, 0.15));
}

TEST_CASE("robust pseudo-inversion, four-mode link behind a hub servo: exact at the design point, beats ZVD") {
  const auto sc = testing::link();
  // the loop's state space and the comparison's W_ry (zeros and poles) agree: step responses
  {
    const VectorXd t = fine_grid(6, 0.05);
    const lti::PiecewisePolynomial<double> step({0.0}, {MatrixXd::Constant(1, 1, 1.0)});
    const VectorXd ym = compare::modal_response(compare::ModalPlant(sc.design), step, t);
    const auto fr = lti::ForcedResponder<double>(sc.closed_loop.loop)(step, VectorXd(), 0.0, t);
    CHECK((ym - fr.y.row(0).transpose()).cwiseAbs().maxCoeff() <= 1e-9 * ym.cwiseAbs().maxCoeff());
  }
  const compare::ModalPlant wru(sc.closed_loop.to_input);
  const auto ib = testing::input_bound(sc, wru);
  inversion::RobustPseudoSolution<double> sol;
  const auto rob = testing::robust_command(sc, testing::robust_settings(sc, 0.15), ib, "robust_pseudo", &sol);
  REQUIRE(sol.ok());
  CHECK(rob.limits_respected);
  // ZVD on the loop's four pole pairs, time-scaled under the same bound, as the comparison builds it
  const auto zvd = shaping::design(shaping::ShaperType::ZVD, sc.modes, sc.shaping);
  const auto cz = compare::input_bounded_command("zvd", &zvd.shaper, sc.theta_f(), sc.limits, ib);
  REQUIRE(cz.limits_respected);
  auto coarse = sc;  // the insensitivity scanned in steps of 0.05 (then bisected), to keep the case short under ASan
  coarse.robustness.frequency_points = 21;
  const auto mr = testing::measure_method(coarse, rob);
  const auto mz = testing::measure_method(coarse, cz);
  // exact at the design point: the residual after the command on the true plant
  CHECK(mr.on_true.residual_vibration <= 1e-4);
  // settles no later than ZVD, and at least as insensitive, by the comparison's measure and
  // by the residual after ZVD's own end (a time common to both)
  CHECK(mr.on_true.move_start + mr.on_true.settle_time <= mz.on_true.move_start + mz.on_true.settle_time);
  CHECK(mr.frequency_insensitivity.width() >= mz.frequency_insensitivity.width());
  const double t_c = mz.on_true.command_end;
  CHECK(testing::band_after(coarse, rob.u, t_c).width() >= testing::band_after(coarse, cz.u, t_c).width());
}

TEST_CASE("robust pseudo-inversion: bad settings are refused with the field named") {
  const auto sc = testing::jetto();
  auto bad = [&](auto edit, const char* what) {
    auto st = testing::robust_settings(sc, 0.15);
    edit(st);
    CHECK_THROWS_WITH(RobustPseudoInverter<double>(sc.closed_loop.loop, st), Catch::Contains(what));
  };
  bad([](auto& s) { s.band = 0; }, "band must be in (0, 0.9]");
  bad([](auto& s) { s.band = 0.95; }, "band must be in (0, 0.9]");
  bad([](auto& s) { s.band = std::nan(""); }, "band must be in (0, 0.9]");
  bad([](auto& s) { s.points = 0; }, "points must be in [1, 50]");
  bad([](auto& s) { s.nominal_weight = -1; }, "nominal_weight must be > 0");
  bad([](auto& s) { s.variant_weight = 0; }, "variant_weight must be > 0");
  bad([](auto& s) { s.nominal.control_points = 0; }, "control_points");
  bad([](auto& s) { s.hold_time = -1; }, "hold_time must be in [0, transient_time");
  bad([](auto& s) { s.hold_time = 15; }, "hold_time must be in [0, transient_time");
  bad([](auto& s) { s.exact_samples = -1; }, "exact_samples must be in [0, 1000]");
  auto st = testing::robust_settings(sc, 0.15);
  st.nominal.u_min = -4;
  st.nominal.u_max = 4;
  const RobustPseudoInverter<double> inv(sc.closed_loop.loop, st);
  st.hold_time = 14.9;
  const RobustPseudoInverter<double> long_hold(sc.closed_loop.loop, st);
  CHECK_THROWS_WITH(long_hold.solve([](double) { return 0.0; }, 1.0, 0.3), Catch::Contains("hold_time = 14.9"));
  CHECK_THROWS_WITH(inv.solve([](double) { return 0.0; }, 1.0, 20.0), Catch::Contains("transient_time"));
}

namespace {

void print_row(const compare::CompareScenario& sc, const compare::MethodReport& m, double t_c,
               double design_s = std::nan("")) {
  const auto& c = m.command;
  const auto ba = testing::band_after(sc, c.u, t_c);
  const double r_after = testing::residual_after(compare::ModalPlant(sc.true_plant), c.u, sc.y1, t_c);
  std::printf("| %s | %.3f | %.3g | %.3g | %.3f | %.3f (%.3f-%.3f) | %.2f | %.4f | %s | %s |\n", c.name.c_str(),
              m.on_true.move_start + m.on_true.settle_time, m.on_true.residual_vibration, r_after,
              m.frequency_insensitivity.width(), ba.width(), ba.lo, ba.hi, testing::worst_settle(sc, c.u, 0.15),
              c.input_peak, c.limits_respected ? "yes" : "no",
              std::isnan(design_s) ? "—" : (std::to_string(design_s * 1e3).substr(0, 5) + " ms").c_str());
}

void table(compare::CompareScenario sc) {
  const auto c = compare::run_comparison(sc);
  double t_c = 0;  // ZVD's command end: the residual of every method is also measured from there
  for (const auto& m : c.methods)
    if (m.command.name == "zvd") t_c = m.on_true.command_end;
  std::printf("\n%s (t_c = %.3f s)\n| method | settled at (s) | residual after command | residual after t_c | "
              "insensitivity (compare) | band after t_c | worst settle +/-15 %% (s) | peak effort | limits | design |\n"
              "|---|---|---|---|---|---|---|---|---|---|\n", sc.name.c_str(), t_c);
  for (const auto& m : c.methods) print_row(sc, m, t_c);
  const compare::ModalPlant wru(sc.closed_loop.to_input);
  const auto ib = testing::input_bound(sc, wru);
  for (double band : {0.05, 0.1, 0.15, 0.2, 0.25, 0.3}) {
    inversion::RobustPseudoSolution<double> sol;
    double design_s = 0;
    auto st = testing::robust_settings(sc, band);
    const auto cmd = testing::robust_command(sc, st, ib,
                                             "robust_pseudo_" + std::to_string(int(std::lround(band * 100))), &sol,
                                             &design_s);
    print_row(sc, testing::measure_method(sc, cmd), t_c, design_s + sol.wall_time_s);
    if (std::getenv("RP_DEBUG"))
      std::printf("  status %s %s it %d active %zu viol %g\n", inversion::to_string(sol.status), sol.message.c_str(),
                  sol.iterations, sol.ineq.active.size(), sol.ineq.max_violation);
  }
}

}  // namespace

TEST_CASE("robust pseudo-inversion: the comparison table of docs/comparison.md", "[.table]") {
  const char* which = std::getenv("RP_TABLE");
  if (!which || std::string(which) == "jetto") table(testing::jetto());
  if (!which || std::string(which) == "link") table(testing::link());
}

