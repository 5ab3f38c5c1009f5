// Compile-time probe (scripts/compile_time): a consumer of flexinv.hpp that uses
// one method, the FFT stable inversion of the FLEXARM model (De Luca, Panzieri
// & Ulivi), and checks the tip along the nominal closed loop with CVODE.
#include <flexinv/flexinv.hpp>

#include <cstdio>

int main() {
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
  return 0;
}
