// The comparison on the nonlinear arm (compare/arm.hpp), each checked through
// another path than the one under test:
//  - the frequency-scale perturbation moves the held-joint natural
//    frequencies (an eigen solve of the built model) by exactly s, and the
//    damping scale the modal damping ratios of the held-joint eigenvalues;
//  - the linearized PD loop agrees with a CVODE run of the nonlinear arm
//    under a tiny reference step;
//  - the shaped joint references cancel the design modes of the linearized
//    loop: its state after the command, integrated by an independent RK4 and
//    projected on the left eigenvectors, has no design-mode content left;
//  - the FFT feedforward alone (open loop, no PD) from the preloaded state
//    reproduces the tip path on the design arm by CVODE, and the comparison's
//    residual is at the method's level; its minimum-time T has an active limit
//    measured on the simulated joint motion and torque;
//  - shards of the arm sweep merge into the single run bit for bit;
//  - the sampled insensitivity on a planted piecewise-linear curve.
#include <catch2/catch.hpp>

#include "flexinv/compare/arm.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/linearize.hpp"
#include "flexinv/shaping/closed_form.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::compare;

namespace {

CompareScenario flexarm_scenario() {
  io::Json j = io::read_json(FLEXINV_SOURCE_DIR "/scenarios/compare-flexarm.json");
  j["robustness"]["frequency_scale"]["points"] = 3;
  j["robustness"]["damping_scale"]["points"] = 3;
  j["sweep"]["runs"] = 7;
  return parse_scenario(j, "compare-flexarm (test)");
}

model::LumpedArmParameters random_arm(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  model::LumpedArmParameters p = model::flexarm_parameters();
  p.J1 *= 0.7 + 0.6 * u(rng);
  p.J2 *= 0.7 + 0.6 * u(rng);
  p.h3 *= 0.5 + 0.5 * u(rng);
  p.h *= 0.5 + 0.5 * u(rng);
  p.frequency_hz[0] = 2 + 6 * u(rng);
  p.frequency_hz[1] = p.frequency_hz[0] * (2 + 2 * u(rng));
  p.damping_ratio[0] = 0.01 + 0.1 * u(rng);
  p.damping_ratio[1] = 0.01 + 0.1 * u(rng);
  return p;
}

/// Eigenvalues (Im > 0) of the held-joint deformation dynamics δ̈ + B_δδ⁻¹(D δ̇ + K δ) = 0 of a built model.
std::vector<std::complex<double>> held_poles(const model::LumpedArm& m) {
  const int n = m.joints(), ne = m.deformations();
  VectorXd q = VectorXd::Zero(m.dofs());
  const MatrixXd B = m.inertia(q).bottomRightCorner(ne, ne);
  const MatrixXd K = m.stiffness().bottomRightCorner(ne, ne), D = m.damping().bottomRightCorner(ne, ne);
  MatrixXd A = MatrixXd::Zero(2 * ne, 2 * ne);
  A.topRightCorner(ne, ne).setIdentity();
  A.bottomLeftCorner(ne, ne) = -B.ldlt().solve(K);
  A.bottomRightCorner(ne, ne) = -B.ldlt().solve(D);
  (void)n;
  const CVector<double> ev = Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues();
  std::vector<std::complex<double>> p;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (std::imag(ev[i]) > 0) p.push_back(ev[i]);
  std::sort(p.begin(), p.end(), [](auto a, auto b) { return std::abs(a) < std::abs(b); });
  return p;
}

/// RK4 of ẋ = A x + B r(t) with r = (θ_d, θ̇_d) from `loop` (an integrator of its own).
VectorXd rk4(const lti::StateSpace<double>& sys, const sim::PdLoop& loop, const VectorXd& start, double t1, double h) {
  const Eigen::Index nx = sys.A.rows();
  VectorXd x = VectorXd::Zero(nx);
  auto r = [&](double t) {
    VectorXd v(2 * start.size());
    v << loop.theta_d(t) - start, loop.theta_dot_d(t);
    return v;
  };
  auto f = [&](double t, const VectorXd& y) -> VectorXd { return sys.A * y + sys.B * r(t); };
  const long steps = long(std::ceil(t1 / h));
  const double dt = t1 / double(steps);
  for (long k = 0; k < steps; ++k) {
    const double t = dt * double(k);
    const VectorXd k1 = f(t, x), k2 = f(t + dt / 2, x + dt / 2 * k1), k3 = f(t + dt / 2, x + dt / 2 * k2),
                   k4 = f(t + dt, x + dt * k3);
    x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

}  // namespace

TEST_CASE("arm perturbation: frequency scale s moves the held-joint frequencies by s, damping scale the ratios") {
  std::mt19937 rng(20261216);
  for (int trial = 0; trial < 6; ++trial) {
    const model::LumpedArmParameters p = trial == 0 ? model::flexarm_parameters() : random_arm(rng);
    const model::LumpedArm base(p);
    const auto p0 = held_poles(base);
    const VectorXd w0 = model::natural_frequencies(base, VectorXd::Zero(base.dofs()), model::JointCondition::held);
    for (double s : {0.5, 0.83, 1.0, 1.27, 1.5}) {
      CAPTURE(trial, s);
      const model::LumpedArm m(perturbed_arm(p, s, 1));
      const VectorXd w = model::natural_frequencies(m, VectorXd::Zero(m.dofs()), model::JointCondition::held);
      for (Eigen::Index i = 0; i < w.size(); ++i) CHECK(w[i] == Approx(s * w0[i]).epsilon(1e-10));
      // the stiffness scales by s², the damping ratio is kept (poles scale by s)
      const auto ps = held_poles(m);
      for (std::size_t i = 0; i < ps.size(); ++i) CHECK(std::abs(ps[i] - s * p0[i]) <= 1e-9 * std::abs(s * p0[i]));
    }
    for (double kd : {0.5, 1.4, 2.0}) {
      const auto pd = held_poles(model::LumpedArm(perturbed_arm(p, 1, kd)));
      for (std::size_t i = 0; i < pd.size(); ++i) {
        CAPTURE(trial, kd, i);
        CHECK(-std::real(pd[i]) / std::abs(pd[i]) == Approx(kd * -std::real(p0[i]) / std::abs(p0[i])).epsilon(1e-9));
        CHECK(std::abs(pd[i]) == Approx(std::abs(p0[i])).epsilon(1e-9));  // ω kept
      }
    }
  }
  CHECK_THROWS_AS(perturbed_arm(model::flexarm_parameters(), 0, 1), InvalidArgument);
  CHECK_THROWS_AS(perturbed_arm(model::flexarm_parameters(), 1, -1), InvalidArgument);
}

TEST_CASE("linearized PD loop: a tiny reference step through the nonlinear arm (CVODE) matches it") {
  const CompareScenario sc = flexarm_scenario();
  const ArmSpec& a = sc.arm;
  const model::LumpedArm arm(a.design);
  const auto sys = linearized_closed_loop(arm, a.start, a.F_P, a.F_D, a.measure);
  const double eps = 1e-5;
  const VectorXd step = (VectorXd(2) << eps, -2 * eps).finished();
  sim::PdLoop loop;
  loop.tau_d = [](double) { return VectorXd::Zero(2); };
  loop.theta_d = [&](double) { VectorXd v = a.start + step; return v; };
  loop.theta_dot_d = [](double) { return VectorXd::Zero(2); };
  loop.F_P = a.F_P;
  loop.F_D = a.F_D;
  loop.measure = a.measure;
  sim::InitialState x0;
  x0.q = VectorXd::Zero(arm.dofs());
  x0.q.head(2) = a.start;
  x0.qdot = VectorXd::Zero(arm.dofs());
  const double t1 = 0.7;
  sim::CvodeSettings cs;
  cs.rtol = 1e-10;
  cs.atol = 1e-14;
  const sim::Trajectory tr = sim::simulate(arm, loop, x0, (VectorXd(2) << 0.0, t1).finished(), cs);
  const VectorXd xl = rk4(sys, loop, a.start, t1, 1e-4);
  const VectorXd yl = sys.C * xl;
  const VectorXd yn = tr.y.col(1) - a.start;
  CHECK((yn - yl).lpNorm<Eigen::Infinity>() <= 1e-3 * yl.lpNorm<Eigen::Infinity>());
  CHECK(yl.lpNorm<Eigen::Infinity>() > 0.3 * eps);  // it moved
  // and the design modes are its complex eigenvalues
  const auto modes = arm_design_modes(arm, a.start, a.F_P, a.F_D, a.measure);
  REQUIRE(modes.size() == sc.modes.size());
  for (std::size_t i = 0; i < modes.size(); ++i) CHECK(modes[i].omega == Approx(sc.modes[i].omega).epsilon(1e-12));
}

TEST_CASE("shaped joint references cancel the design modes of the linearized loop (independent RK4)") {
  CompareScenario sc = flexarm_scenario();
  sc.arm.inversion_methods.clear();
  sc.shapers = {shaping::ShaperType::ZV, shaping::ShaperType::ZVD, shaping::ShaperType::ZVDD};
  const ArmSpec& a = sc.arm;
  const model::LumpedArm arm(a.design);
  const auto sys = linearized_closed_loop(arm, a.start, a.F_P, a.F_D, a.measure);
  Eigen::EigenSolver<MatrixXd> es(sys.A);
  const Eigen::MatrixXcd W = es.eigenvectors().inverse();  // rows: left eigenvectors
  const CVector<double> ev = es.eigenvalues();
  // the equilibrium of the final reference
  VectorXd r_end(4);
  r_end << a.end - a.start, VectorXd::Zero(2);
  const VectorXd x_inf = -sys.A.partialPivLu().solve(sys.B * r_end);
  std::vector<ShaperReport> shapers;
  for (auto t : sc.shapers) {
    ShaperReport r;
    r.type = t;
    r.design = shaping::design(t, sc.modes, sc.shaping);
    shapers.push_back(r);
  }
  std::vector<std::string> notes;
  const auto cmds = arm_commands(sc, arm_models(a), shapers, notes);
  REQUIRE(cmds.size() == 4);
  auto content = [&](const ArmCommand& c) {  // |w_i^H (x(t_e) − x_∞)| per design mode
    const VectorXd x = rk4(sys, c.loop, a.start, c.command_end, 2e-4);
    std::vector<double> amp;
    for (const auto& m : sc.modes) {
      Eigen::Index best = 0;
      for (Eigen::Index i = 1; i < ev.size(); ++i)
        if (std::abs(ev[i] - std::complex<double>(-m.zeta * m.omega, m.omega_d())) <
            std::abs(ev[best] - std::complex<double>(-m.zeta * m.omega, m.omega_d())))
          best = i;
      const Eigen::VectorXcd dx = (x - x_inf).cast<std::complex<double>>();
      amp.push_back(std::abs(W.row(best).dot(dx.conjugate())));
    }
    return amp;
  };
  const auto un = content(cmds[0]);
  for (std::size_t k = 1; k < cmds.size(); ++k) {
    const auto sh = content(cmds[k]);
    for (std::size_t i = 0; i < un.size(); ++i) {
      CAPTURE(cmds[k].name, i, un[i], sh[i]);
      CHECK(un[i] > 1e-4);
      CHECK(sh[i] <= 1e-6 * un[i] + 1e-12);
    }
  }
}

TEST_CASE("fft on the arm: the feedforward torque alone reproduces the tip path (CVODE), T has an active limit") {
  CompareScenario sc = flexarm_scenario();
  sc.arm.inversion_methods = {"fft"};
  sc.shapers.clear();
  const ArmSpec& a = sc.arm;
  const auto models = arm_models(a);
  std::vector<std::string> notes;
  const auto cmds = arm_commands(sc, models, {}, notes);
  REQUIRE(cmds.size() == 2);
  const ArmCommand& f = cmds[1];
  REQUIRE(f.name == "fft");
  CHECK(f.reference_within_limits);
  // open loop: τ_d only, from the preloaded state at −Δ
  const double t1 = f.command_end;
  const VectorXd times = VectorXd::LinSpaced(3001, f.move_start, t1);
  sim::CvodeSettings cs;
  cs.rtol = 1e-10;
  cs.atol = 1e-12;
  const sim::Trajectory open = sim::simulate(*models->design, f.loop.tau_d, f.x0, times, cs);
  const auto path = inversion::rest_to_rest_tip_path(a.start, a.end, f.motion_time, a.transition_order);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k)
    err = std::max(err, (open.y.col(k) - path(times[k]).y).lpNorm<Eigen::Infinity>());
  CHECK(err <= 2e-5);  // rad, open loop over 2.9 s (FFT truncation and wrap)
  // through the comparison's measurement (PD loop) the residual is at that level too
  const ArmMeasurement m = measure_arm(*models->design, f, a, sc.settle_band, true);
  CHECK(m.residual_vibration <= 1e-6);
  CHECK(m.torque_within_bound);
  // minimum time: on the simulated motion some limit is active (within 2 %), none exceeded by > 0.5 %
  const sim::Trajectory& tr = m.trajectory;
  const MatrixXd H = sim::joint_measure_matrix(*models->design, a.measure);
  double ratio = 0, worst = 0;
  const double h = tr.t[1] - tr.t[0];
  for (Eigen::Index k = 2; k < tr.t.size(); ++k) {
    if (tr.t[k] > f.command_end) break;
    const VectorXd v = H * tr.qdot.col(k), v1 = H * tr.qdot.col(k - 1), v2 = H * tr.qdot.col(k - 2);
    const VectorXd acc = (v - v1) / h, jerk = (v - 2 * v1 + v2) / (h * h);
    for (int i = 0; i < 2; ++i) {
      for (double r : {std::abs(v[i]) / a.velocity[i], std::abs(acc[i]) / a.acceleration[i],
                       std::abs(jerk[i]) / a.jerk[i], std::abs(tr.u(i, k)) / a.torque[i]}) {
        ratio = std::max(ratio, r);
        worst = std::max(worst, r);
      }
    }
  }
  CHECK(ratio >= 0.98);
  CHECK(worst <= 1.005);
}

TEST_CASE("arm sweep: two and three shards merged equal the single run bit for bit") {
  CompareScenario sc = flexarm_scenario();
  sc.arm.inversion_methods = {"regulation"};
  sc.shapers = {shaping::ShaperType::ZVD};
  sc.robustness.frequency_points = 3;
  sc.robustness.damping_points = 3;
  const ArmComparison c = run_arm_comparison(sc);
  REQUIRE(c.methods.size() == 3);
  const SweepData one = run_arm_sweep(c);
  REQUIRE(one.runs.size() == 7);
  for (int n : {2, 3}) {
    std::vector<SweepData> parts;
    for (int i = 0; i < n; ++i) parts.push_back(run_arm_sweep(c, i, n));
    const SweepData m = merge_sweeps(parts);
    REQUIRE(m.runs.size() == one.runs.size());
    for (std::size_t k = 0; k < m.runs.size(); ++k)
      for (std::size_t j = 0; j < m.methods.size(); ++j) {
        CHECK(m.runs[k].settle_time[j] == one.runs[k].settle_time[j]);
        CHECK(m.runs[k].residual_vibration[j] == one.runs[k].residual_vibration[j]);
      }
  }
  // a perturbed run differs from the nominal one (the sweep does perturb the true arm)
  bool differs = false;
  for (const auto& r : one.runs) differs = differs || r.residual_vibration[1] != c.methods[1].on_true.residual_vibration;
  CHECK(differs);
}

TEST_CASE("sampled insensitivity: crossings of a planted piecewise-linear curve") {
  std::vector<double> k, r;
  for (int i = 0; i <= 100; ++i) {
    k.push_back(0.5 + 0.01 * i);
    r.push_back(std::abs(k.back() - 1) * (k.back() < 1 ? 0.5 : 1.0));  // 5 % at 0.9 and 1.05
  }
  const auto ins = sampled_insensitivity(k, r, 0.05);
  CHECK(ins.lo == Approx(0.9).epsilon(1e-12));
  CHECK(ins.hi == Approx(1.05).epsilon(1e-12));
  std::vector<double> bad(r.size(), 0.2);
  CHECK(sampled_insensitivity(k, bad, 0.05).width() == 0);
  CHECK_THROWS_AS(sampled_insensitivity(k, std::vector<double>(3, 0.0), 0.05), InvalidArgument);
}

TEST_CASE("arm scenario: strict keys and validated values") {
  const io::Json base = io::read_json(FLEXINV_SOURCE_DIR "/scenarios/compare-flexarm.json");
  auto fails = [&](auto edit, const std::string& fragment) {
    io::Json j = base;
    edit(j);
    try {
      parse_scenario(j, "t.json");
      FAIL("accepted: " << fragment);
    } catch (const ScenarioError& e) {
      CHECK_THAT(e.what(), Catch::Contains(fragment));
    }
  };
  fails([](io::Json& j) { j["arm"]["limitz"] = 1; }, "unknown key 'arm.limitz' (did you mean 'arm.limits'?)");
  fails([](io::Json& j) { j["arm"]["limits"]["torque"] = {1, 2, 3}; }, "arm.limits.torque = [1,2,3]: 3 entries; allowed 2 to 2");
  fails([](io::Json& j) { j["arm"]["limits"]["velocity"] = {1, -2}; }, "arm.limits.velocity[1] = -2: out of range");
  fails([](io::Json& j) { j["plant"] = io::Json::object(); }, "'plant' does not apply with arm");
  fails([](io::Json& j) { j["arm"]["model"] = "flexarn"; }, "expected \"flexarm\"");
  fails([](io::Json& j) { j["arm"]["path"]["end_deg"] = {0, 90}; }, "joint 1 does not move");
  fails([](io::Json& j) { j["arm"]["inversion"]["methods"] = {"fft", "newton"}; }, "arm.inversion.methods[1] = \"newton\": not an allowed value");
  fails([](io::Json& j) { j["arm"]["true_arm"]["frequency_scale"] = 0; }, "arm.true_arm.frequency_scale = 0: out of range");
  fails([](io::Json& j) { j["shaping"]["modes"] = "design_plant"; }, "expected \"design_arm\"");
  fails([](io::Json& j) { j["arm"]["inversion"]["fft"]["samples"] = 1001; }, "arm.inversion.fft.samples = 1001: must be even");
  const CompareScenario sc = parse_scenario(base, "t.json");
  CHECK(sc.arm.enabled);
  CHECK(sc.modes.size() == 3);
  CHECK_THROWS_AS(run_comparison(sc), InvalidArgument);
}
