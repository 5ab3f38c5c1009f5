// Method 3 of De Luca, Panzieri & Ulivi (section 3.3): iterative learning.
// Checked against method 2 (an independent solver of the same eq. (5)), by
// open-loop CVODE simulation of the nonlinear FLEXARM model, and on cases
// built to diverge or to hit the iteration cap.

#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/model/flexarm.hpp"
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

double max_difference(const PeriodicSignal& a, const PeriodicSignal& b) {
  return (a.samples() - b.samples()).lpNorm<Eigen::Infinity>();
}

}  // namespace

TEST_CASE("ILC converges to eps_e on the seed path and agrees with the FFT method") {
  for (double coupling : {0.0, 0.15}) {
    CAPTURE(coupling);
    test::TwoLinkFlexibleForearm m(1.0, coupling);
    DeformationDynamics dyn(m);
    const TipPath path = seed_path(2.0);
    const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5);
    CAPTURE(r.message, r.iterations, r.final_residual, r.fir_half_length);
    REQUIRE(r.status == DeformationStatus::converged);
    CHECK(r.final_residual <= 1e-6);
    CHECK(r.iterations <= 30);
    CHECK(r.residual_history.size() == static_cast<std::size_t>(r.iterations + 1));
    CHECK(r.window_ok);
    const FftResult f = invert_fft(dyn, path, -0.5, 2.5);
    REQUIRE(f.status == DeformationStatus::converged);
    // e = 1e-6 N·m moves δ by about e / K̄ (K̄ >= 870 N·m): agreement to 1e-8.
    const double diff = max_difference(r.delta, f.delta);
    CAPTURE(diff, f.delta.samples().lpNorm<Eigen::Infinity>());
    CHECK(diff < 1e-8);
    WARN("ilc: updates " << r.iterations << " residual " << r.final_residual << " N m, |delta_ilc - delta_fft| "
                         << diff << ", fir taps ±" << r.fir_half_length);
  }
}

TEST_CASE("ILC on FLEXARM: open-loop CVODE from the computed state follows the tip path") {
  const model::LumpedArm arm = model::flexarm();
  DeformationDynamics dyn(arm);
  const TipPath path = seed_path(2.0);
  IlcSettings s;
  s.tolerance = 1e-9;
  // FLEXARM's slowest zero decays at about 25 1/s: a 1.0 s window side makes
  // the periodic wrap negligible (the paper's Δ = 0.5 s leaves ~1e-6 relative).
  const double delta = 1.0;
  const IlcResult r = invert_ilc(dyn, path, -delta, 2.0 + delta, s);
  CAPTURE(r.message, r.iterations, r.final_residual, r.wrap_relative);
  REQUIRE(r.status == DeformationStatus::converged);
  CHECK(r.window_ok);
  const PeriodicSignal d = r.delta;
  NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
  const VectorXd x0 = nom.state(-delta);
  sim::InitialState init{-delta, x0.head(4), x0.tail(4)};
  const VectorXd times = VectorXd::LinSpaced(161, -delta, 2.0 + delta);
  sim::CvodeSettings cs;
  cs.rtol = 1e-11;
  cs.atol = 1e-13;
  const sim::Trajectory tr =
      sim::simulate(arm, sim::Signal([&](double t) { return nom.torque(t); }), init, times, cs);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k)
    err = std::max(err, (tr.y.col(k) - nom.tip(times[k]).y).lpNorm<Eigen::Infinity>());
  CAPTURE(err);
  CHECK(err < 1e-6);
  WARN("ilc flexarm: updates " << r.iterations << " open-loop tip error " << err << " rad, slowest zero decay "
                               << r.linearization.min_decay << " 1/s");
}

TEST_CASE("ILC reports divergence, the iteration cap, and bad settings") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  const TipPath path = seed_path(2.0);
  SECTION("gain_p beyond 2 over-corrects every frequency: diverged") {
    IlcSettings s;
    s.gain_p = 3.0;
    const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5, s);
    CAPTURE(r.message);
    CHECK(r.status == DeformationStatus::diverged);
    CHECK(r.residual_history.back() > r.residual_history.front());
    // The hint is one that changes the outcome: gain_p = 0.9 converges.
    CHECK_THAT(r.message, Catch::Contains("lower it below 1"));
  }
  SECTION("a low-pass filter with too high a gain: diverged") {
    IlcSettings s;
    s.filter = LearningFilter::low_pass;
    s.cutoff = 400;
    s.gain_p = 1.0;
    const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5, s);
    CAPTURE(r.message);
    CHECK(r.status == DeformationStatus::diverged);
    // The hint is a different filter (the default converges, first test case), never the one in use.
    CHECK_THAT(r.message, Catch::Contains("use filter model_inverse"));
  }
  SECTION("iteration cap") {
    IlcSettings s;
    s.max_iterations = 3;
    const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5, s);
    CHECK(r.status == DeformationStatus::max_iterations);
    CHECK(r.iterations == 3);
    CHECK(r.residual_history.size() == 4);
    CHECK(r.final_residual > 1e-6);
    // Contracting: the hint is a larger cap, and that cap converges.
    CHECK_THAT(r.message, Catch::Contains("raise max_iterations to"));
    const auto at = r.message.find("raise max_iterations to ");
    IlcSettings more;
    more.max_iterations = std::stoi(r.message.substr(at + 24));
    CHECK(invert_ilc(dyn, path, -0.5, 2.5, more).status == DeformationStatus::converged);
  }
  SECTION("a path far outside the small-deformation model: diverged, with the reason") {
    IlcSettings s;
    s.samples = 1024;
    const IlcResult r = invert_ilc(dyn, seed_path(0.15, 90 * deg, 180 * deg), -0.5, 0.65, s);
    CAPTURE(r.message);
    CHECK(r.status == DeformationStatus::diverged);
  }
  SECTION("bad settings throw, naming the field") {
    IlcSettings s;
    s.gain_p = -1;
    CHECK_THROWS_WITH(invert_ilc(dyn, path, -0.5, 2.5, s), Catch::Contains("gain_p"));
    IlcSettings t;
    t.tolerance = 0;
    CHECK_THROWS_WITH(invert_ilc(dyn, path, -0.5, 2.5, t), Catch::Contains("tolerance"));
  }
}

TEST_CASE("method 3 as published: the PD-like rule (18) with a zero-phase FIR low-pass converges on FLEXARM") {
  const model::LumpedArm arm = model::flexarm();
  DeformationDynamics dyn(arm);
  const TipPath path = seed_path(2.0);
  IlcSettings s;
  s.filter = LearningFilter::low_pass;  // cut-off and gain_p by learning_rule()
  s.max_iterations = 200;
  const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5, s);
  CAPTURE(r.message, r.iterations, r.final_residual, r.cutoff, r.gain_p);
  REQUIRE(r.status == DeformationStatus::converged);
  CHECK(r.final_residual <= 1e-6);
  // The rule: ω_c from the zeros, gain_p from the largest L|λ| (see ilc.hpp).
  const LearningRule rule = learning_rule(r.linearization, Window{-0.5, 2.5, s.samples});
  CHECK(r.cutoff == rule.cutoff);
  CHECK(r.gain_p == rule.gain_p);
  // The residual decreases trial by trial (a contraction, not luck).
  for (std::size_t k = 1; k < r.residual_history.size(); ++k) CHECK(r.residual_history[k] < r.residual_history[k - 1]);
  // Same δ as the model-inverse update and the FFT method: both solve e = 0.
  const FftResult f = invert_fft(dyn, path, -0.5, 2.5);
  REQUIRE(f.status == DeformationStatus::converged);
  const double diff = max_difference(r.delta, f.delta);
  CAPTURE(diff);
  CHECK(diff < 1e-8);
  // K_LD > 0: ė_f grows as ω where L λ is bounded, so the D term of (18)
  // does not contract at the top of the grid — the rule keeps K_LD = 0, and
  // the stop message names the frequency and the filter that works.
  IlcSettings pd = s;
  pd.gain_d = 0.2 / r.cutoff;
  const IlcResult rd = invert_ilc(dyn, path, -0.5, 2.5, pd);
  CAPTURE(rd.message);
  CHECK(rd.status == DeformationStatus::diverged);
  CHECK_THAT(rd.message, Catch::Contains("use filter model_inverse"));
  WARN("ilc low-pass (18) on FLEXARM: " << r.iterations << " trials (paper: about 30), omega_c " << r.cutoff
                                        << " rad/s, gain_p " << r.gain_p << "; with gain_d " << pd.gain_d << " s: "
                                        << to_string(rd.status) << " after " << rd.iterations << " trials; |delta - delta_fft| " << diff);
}

TEST_CASE("ILC on 3- and 4-link arms: both updates converge or name the cause, CVODE checks the result") {
  for (const test::ArmCase& c : test::arm_cases()) {
    CAPTURE(c.name);
    const model::Manipulator arm(c.parameters);
    const DeformationDynamics dyn(arm);
    const double delta = 0.5;
    const TipPath path = test::poly7_path(VectorXd::Zero(arm.joints()), c.y1, c.T);
    IlcSettings s;
    s.tolerance = 1e-7;  // above the N = 2048 grid's residual floor (1.6e-8 N·m on the three-link arm)
    const IlcResult r = invert_ilc(dyn, path, -delta, c.T + delta, s);
    CAPTURE(r.message, r.iterations, r.final_residual);
    REQUIRE(r.status == DeformationStatus::converged);
    const PeriodicSignal d = r.delta;
    const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
    const double err = test::open_loop_tip_error(arm, nom, -delta, c.T + delta);
    CAPTURE(err);
    CHECK(err < 1e-8);
    IlcSettings lp;
    lp.filter = LearningFilter::low_pass;
    lp.max_iterations = 300;
    const IlcResult l = invert_ilc(dyn, path, -delta, c.T + delta, lp);
    CAPTURE(l.message, l.iterations, l.final_residual, l.cutoff, l.gain_p);
    if (l.status != DeformationStatus::converged) {
      // The stop reason names the cause and a change that alters the outcome.
      CHECK_THAT(l.message, Catch::Contains("use filter model_inverse") || Catch::Contains("raise max_iterations"));
    }
    WARN("ilc " << c.name << ": model_inverse " << r.iterations << " trials, residual " << r.final_residual
                << " N m, open-loop tip error " << err << " rad, " << r.wall_time_s << " s; low_pass "
                << to_string(l.status) << " after " << l.iterations << " trials, residual " << l.final_residual
                << " (" << l.message << ")");
  }
}

TEST_CASE("ILC progress callback: one call per trial with max_t |e|, results unchanged") {
  test::TwoLinkFlexibleForearm m(1.0, 0.15);
  DeformationDynamics dyn(m);
  const TipPath path = seed_path(2.0);
  const IlcResult plain = invert_ilc(dyn, path, -0.5, 2.5);
  IlcSettings s;
  std::vector<Progress> seen;
  s.progress = [&](const Progress& p) { seen.push_back(p); };
  const IlcResult r = invert_ilc(dyn, path, -0.5, 2.5, s);
  REQUIRE(r.status == DeformationStatus::converged);
  CHECK(r.iterations == plain.iterations);
  CHECK(r.residual_history == plain.residual_history);
  CHECK((r.delta.samples() - plain.delta.samples()).lpNorm<Eigen::Infinity>() == 0.0);
  test::check_progress_calls(seen, "ilc", s.max_iterations + 1, r.residual_history);
  CHECK(seen.back().figure <= s.tolerance);  // the last trial met ε_e
}
