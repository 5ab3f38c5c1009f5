// Compile-time probe (scripts/compile_time): a consumer of flexinv.hpp that uses
// every method in one file: the minimum-time inversion, the B-spline
// pseudo-inversion, the three manipulator inversions (FFT, ILC, regulation)
// with a CVODE check, and a ZVD input shaper.
#include <flexinv/flexinv.hpp>

#include <cstdio>

namespace {

bool min_time() {
  using namespace flexinv;
  // A non-minimum-phase plant: zeros +-6, poles -1, -2 +- 10i.
  inversion::ZpkPlant<double> g;
  g.zeros = (VectorXcd(2) << 6.0, -6.0).finished();
  g.poles = (VectorXcd(3) << -1.0, std::complex<double>(-2, 10), std::complex<double>(-2, -10)).finished();
  g = inversion::ZpkPlant<double>::with_dc_gain(g.zeros, g.poles, 1.0);
  inversion::HubLimits<double> lim;
  lim.theta_min = -10.0;
  lim.theta_max = 10.0;
  lim.theta_dot_max = 2.0;
  lim.theta_ddot_max = 10.0;
  const auto e = inversion::InverseExpansion<double>::from_plant(g);
  const auto r = inversion::minimum_time(e, 3, 1.0, lim);
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(3, 1.0, r.tau_star));
  const auto tr = inversion::truncate(inv, 1e-6, 1e-6);
  const auto check = inversion::simulate_tip(g, inv, tr, inversion::uniform_grid(tr.preaction_start, tr.t_f + 1.0, 2001));
  std::printf("tau* %.6f s, tip error %.2e m\n", r.tau_star, check.tip_error);
  return check.tip_error < 1e-3;
}

bool pseudo() {
  using namespace flexinv;
  const auto plant = lti::to_state_space(lti::TransferFunction<double>::from_coefficients(
      (VectorXd(1) << 4.0).finished(), (VectorXd(3) << 1.0, 0.4, 4.0).finished()));
  const auto servo = lti::servo_design(plant, (VectorXcd(3) << -2.0, -2.5, -3.0).finished());
  inversion::PseudoSettings<double> s;
  s.control_points = 20;
  s.transient_time = 4.0;
  s.sample_step = 0.02;
  s.u_min = -2.0;
  s.u_max = 2.0;
  const inversion::PseudoInverter<double> inv(servo.closed_loop, s);
  const traj::SCurve<double> y(0.0, 2.0, 0.0, 1.0);
  const auto sol = inv.solve(inversion::Approach::constrained, [&](double t) { return y(t); }, 1.0, 2.0);
  const VectorXd grid = VectorXd::LinSpaced(401, 0.0, 4.0);
  const auto tr = inversion::simulate(servo.closed_loop, sol, grid);
  std::printf("cost %.3e\n", sol.cost);
  return tr.y.size() > 0;
}

bool manipulator() {
  using namespace flexinv;
  using namespace flexinv::inversion;
  const auto arm = model::flexarm();
  const DeformationDynamics dyn(arm);
  const traj::TransitionPolynomial<double> p(3, 0.5, 1.0);
  const int n = arm.joints();
  const TipPath path = [p, n](double t) {
    return TipSample{VectorXd::Constant(n, p.derivative(t, 0)), VectorXd::Constant(n, p.derivative(t, 1)),
                     VectorXd::Constant(n, p.derivative(t, 2))};
  };
  const FftResult r = invert_fft(dyn, path, -1.0, 2.0, FftSettings{});
  const PeriodicSignal d = r.delta;
  const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
  sim::PdLoop loop;
  loop.tau_d = [&](double t) { return dyn.torque(nom.tip(t), nom.deformation(t)); };
  loop.theta_d = [&](double t) { return VectorXd(dyn.configuration(nom.tip(t), nom.deformation(t)).q.head(n)); };
  loop.theta_dot_d = [&](double t) { return VectorXd(dyn.configuration(nom.tip(t), nom.deformation(t)).qdot.head(n)); };
  loop.F_P = 50.0 * MatrixXd::Identity(n, n);
  loop.F_D = 5.0 * MatrixXd::Identity(n, n);
  const VectorXd x0 = nom.state(-1.0);
  const sim::InitialState init{-1.0, x0.head(arm.dofs()), x0.tail(arm.dofs())};
  const auto tr = sim::simulate(arm, loop, init, VectorXd::LinSpaced(301, -1.0, 2.0), sim::CvodeSettings{});
  std::printf("fft residual %.2e, %ld steps\n", r.final_residual, static_cast<long>(tr.stats.steps));
  const IlcResult il = invert_ilc(dyn, path, -1.0, 2.0, IlcSettings{});
  const RegulationResult rg = invert_regulation(dyn, path, 1.0, RegulationSettings{});
  std::printf("ilc residual %.2e, regulation residual %.2e\n", il.final_residual, rg.final_residual);
  return true;
}

bool shaper() {
  using namespace flexinv;
  const auto d = shaping::design(shaping::ShaperType::ZVD, shaping::Mode<double>{10.0, 0.05});
  std::printf("ZVD: %zu impulses\n", d.shaper.times.size());
  return true;
}

}  // namespace

int main() { return min_time() && pseudo() && manipulator() && shaper() ? 0 : 1; }
