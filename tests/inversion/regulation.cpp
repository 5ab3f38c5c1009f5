// Method 1 of De Luca, Panzieri & Ulivi (section 3.1): approximate nonlinear
// regulation. Checked off the collocation nodes, by open-loop CVODE from the
// (hypothetically preloaded) state at t = 0, and by what happens without it.

#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "inversion/manipulator_models.hpp"
#include "inversion/progress_checks.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

TipPath seed_path(double T, double y1 = 45 * deg, double y2 = 90 * deg) {
  const test::Poly7 p1{0.0, y1, T}, p2{0.0, y2, T};
  return [=](double t) {
    TipSample s;
    s.y = (VectorXd(2) << p1(t, 0), p2(t, 0)).finished();
    s.y_dot = (VectorXd(2) << p1(t, 1), p2(t, 1)).finished();
    s.y_ddot = (VectorXd(2) << p1(t, 2), p2(t, 2)).finished();
    return s;
  };
}

double open_loop_error(const model::FlexibleModel& m, const NominalTrajectory& nom, const VectorXd& x0, double T) {
  sim::InitialState init{0.0, x0.head(4), x0.tail(4)};
  const VectorXd times = VectorXd::LinSpaced(101, 0.0, T);
  sim::CvodeSettings cs;
  cs.rtol = 1e-11;
  cs.atol = 1e-13;
  const sim::Trajectory tr = sim::simulate(m, sim::Signal([&](double t) { return nom.torque(t); }), init, times, cs);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k)
    err = std::max(err, (tr.y.col(k) - nom.tip(times[k]).y).lpNorm<Eigen::Infinity>());
  return err;
}

}  // namespace

TEST_CASE("regulation: polynomial deformation satisfies eq. (8) on [0, T], but cannot be preloaded") {
  test::TwoLinkFlexibleForearm m(1.0, 0.15);
  DeformationDynamics dyn(m);
  const double T = 2.0;
  const TipPath path = seed_path(T);
  const RegulationResult r = invert_regulation(dyn, path, T);
  CAPTURE(r.message, r.iterations, r.final_residual, r.preload_jump, r.discharge_jump);
  REQUIRE(r.status == DeformationStatus::converged);
  // Off the collocation nodes (1001-point grid) the residual is small.
  CHECK(r.final_residual < 1e-7);
  // The causal solution is not at rest at 0 and T: it needs a preload.
  CHECK(r.preload_jump > 1e-6);
  CHECK(r.discharge_jump > 1e-6);

  const RegulatedDeformation d = r.delta;
  NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
  // Were the arm preloaded to δ̂(0), τ_d alone would track on [0, T].
  const double err = open_loop_error(m, nom, nom.state(0.0), T);
  // From rest it cannot (the cost of causality).
  VectorXd rest = nom.state(0.0);
  rest.segment(2, 2).setZero();
  rest.segment(6, 2).setZero();
  rest.head(2) = path(0.0).y;
  const double err_rest = open_loop_error(m, nom, rest, T);
  CAPTURE(err, err_rest);
  CHECK(err < 1e-6);
  CHECK(err_rest > 10 * err);
  WARN("regulation: iterations " << r.iterations << " residual " << r.final_residual << " preloaded tip error "
                                 << err << " from rest " << err_rest);
}

TEST_CASE("regulation reports divergence and the iteration cap") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  const RegulationResult r = invert_regulation(dyn, seed_path(0.15, 90 * deg, 180 * deg), 0.15);
  CAPTURE(r.message);
  CHECK(r.status == DeformationStatus::diverged);
  RegulationSettings s;
  s.max_iterations = 1;
  const RegulationResult c = invert_regulation(dyn, seed_path(2.0), 2.0, s);
  CHECK(c.status == DeformationStatus::max_iterations);
  RegulationSettings bad;
  bad.degree = 1;
  CHECK_THROWS_WITH(invert_regulation(dyn, seed_path(2.0), 2.0, bad), Catch::Contains("degree"));
  CHECK_THROWS_AS(invert_regulation(dyn, seed_path(2.0), -1.0), InvalidArgument);
}

TEST_CASE("regulation on 3- and 4-link arms: preloaded open-loop CVODE follows the tip path on [0, T]") {
  for (const test::ArmCase& c : test::arm_cases()) {
    CAPTURE(c.name);
    const model::Manipulator arm(c.parameters);
    const DeformationDynamics dyn(arm);
    const TipPath path = test::poly7_path(VectorXd::Zero(arm.joints()), c.y1, c.T);
    RegulationSettings s;
    s.degree = 40;
    const RegulationResult r = invert_regulation(dyn, path, c.T, s);
    CAPTURE(r.message, r.iterations, r.final_residual, r.preload_jump, r.discharge_jump);
    REQUIRE(r.status == DeformationStatus::converged);
    CHECK(r.final_residual < 1e-8);
    const RegulatedDeformation d = r.delta;
    const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
    // From the (hypothetically preloaded) state δ̂(0⁺) at t = 0, over the motion only:
    // the method is causal and leaves a jump at T.
    const double err = test::open_loop_tip_error(arm, nom, 0.0, c.T);
    CAPTURE(err);
    CHECK(err < 1e-8);
    CHECK(r.preload_jump > 1e-6);
    WARN("regulation " << c.name << ": iterations " << r.iterations << " residual " << r.final_residual
                       << " N m, preloaded open-loop tip error on [0, T] " << err << " rad, preload jump "
                       << r.preload_jump << ", " << r.wall_time_s << " s");
  }
}

TEST_CASE("regulation progress callback: one call per iteration with the step, results unchanged") {
  test::TwoLinkFlexibleForearm m(1.0, 0.15);
  DeformationDynamics dyn(m);
  const double T = 2.0;
  const TipPath path = seed_path(T);
  const RegulationResult plain = invert_regulation(dyn, path, T);
  RegulationSettings s;
  std::vector<Progress> seen;
  s.progress = [&](const Progress& p) { seen.push_back(p); };
  const RegulationResult r = invert_regulation(dyn, path, T, s);
  REQUIRE(r.status == DeformationStatus::converged);
  CHECK(r.iterations == plain.iterations);
  CHECK(r.residual_history == plain.residual_history);
  CHECK(r.final_residual == plain.final_residual);
  CHECK(r.preload_jump == plain.preload_jump);
  REQUIRE(seen.size() == static_cast<std::size_t>(r.iterations));
  test::check_progress_calls(seen, "regulation", s.max_iterations, r.residual_history);
  CHECK(seen.back().elapsed_s <= r.wall_time_s);
}
