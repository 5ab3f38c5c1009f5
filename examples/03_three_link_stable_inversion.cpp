// De Luca, Panzieri & Ulivi, "Stable inversion control for flexible link
// manipulators": a planar 3-link arm from beams (a rigid shoulder, a flexible
// upper arm with two modes, a flexible forearm with one), tip paths of 7th
// order in T = 2 s; the bounded deformation δ_d by the iterative FFT inversion
// (method 2) on [−Δ, T + Δ], the nominal torque of eq. (6) and the partial
// state feedback of eq. (20), integrated by CVODE on the nonlinear model from
// the preloaded state and from rest. Exit 0 when the preloaded run tracks the
// tip path and the run without preaction does not.
#include <flexinv/inversion/closed_loop.hpp>
#include <flexinv/inversion/fft.hpp>
#include <flexinv/inversion/tip_path.hpp>
#include <flexinv/model/manipulator.hpp>

#include <cstdio>

int main() {
  using namespace flexinv;
  auto link = [](double length, double mass, int modes, double ei, double hub_inertia, double hub_mass) {
    model::LinkParameters l;
    l.length = length;
    l.mass = mass;
    l.modes = modes;
    l.flexible = modes > 0;
    l.flexural_rigidity = ei;
    if (l.flexible) l.damping_ratio = VectorXd::Constant(modes, 0.02);
    l.hub_inertia = hub_inertia;
    l.hub_mass = hub_mass;
    return l;
  };
  model::ManipulatorParameters p;  // m, kg, N m², kg m²
  p.links = {link(0.4, 2.0, 0, 0.0, 0.02, 0.0), link(0.5, 1.0, 2, 25.0, 0.01, 1.0), link(0.4, 0.5, 1, 10.0, 0.005, 0.5)};
  p.payload_mass = 0.1;
  const model::Manipulator arm(p);
  const inversion::DeformationDynamics dyn(arm);

  const double T = 2.0, delta = 0.5;  // motion time and pre-/post-action window (s)
  const VectorXd y1 = (VectorXd(3) << 0.25, -0.2, 0.15).finished();  // tip angles (rad)
  const auto path = inversion::rest_to_rest_tip_path(VectorXd::Zero(3), y1, T);
  const auto fft = inversion::invert_fft(dyn, path, -delta, T + delta);
  const inversion::PeriodicSignal d = fft.delta;
  const inversion::NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });

  const MatrixXd F_P = VectorXd((VectorXd(3) << 60, 30, 10).finished()).asDiagonal();  // N m/rad
  const MatrixXd F_D = VectorXd((VectorXd(3) << 4, 2, 0.6).finished()).asDiagonal();  // N m s/rad
  sim::CvodeSettings cs;
  cs.rtol = 1e-9;
  cs.atol = 1e-11;
  const auto times = VectorXd::LinSpaced(601, -delta, T + delta);
  const auto measure = sim::JointMeasure::collocated;
  const auto pre = inversion::simulate_closed_loop(arm, nom, inversion::pd_loop(nom, F_P, F_D, measure),
                                                   inversion::preloaded_state(nom, -delta), times, cs);
  const auto times_rest = VectorXd::LinSpaced(501, 0.0, T + delta);
  const auto rest = inversion::simulate_closed_loop(arm, nom, inversion::pd_loop(nom, F_P, F_D, measure, 0.0),
                                                    inversion::rest_state(nom, 0.0), times_rest, cs);

  std::printf("fft: %s after %d iterations, residual %.3g N m, wrap error %.2g (relative)\n",
              inversion::to_string(fft.status), fft.iterations, fft.final_residual, fft.wrap_relative);
  std::printf("max tip error: preloaded %.3g rad, from rest %.3g rad (CVODE, %ld steps)\n",
              pre.max_tip_error.maxCoeff(), rest.max_tip_error.maxCoeff(), pre.trajectory.stats.steps);

  bool ok = fft.status == inversion::DeformationStatus::converged;
  ok = ok && pre.max_tip_error.maxCoeff() < 1e-7;                          // exact tracking from the preload
  ok = ok && rest.max_tip_error.maxCoeff() > 10 * pre.max_tip_error.maxCoeff();  // preaction matters
  if (!ok) std::fprintf(stderr, "03_three_link_stable_inversion: a check failed (%s)\n", fft.message.c_str());
  return ok ? 0 : 1;
}
