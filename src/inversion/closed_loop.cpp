#include "flexinv/inversion/closed_loop.hpp"

#include "flexinv/error.hpp"

#include <memory>

namespace flexinv::inversion {

namespace {

// Caches the reference at the last time asked (CVODE asks τ_d, θ_d, θ̇_d at one t).
struct Reference {
  const NominalTrajectory* nom = nullptr;
  MatrixXd measure;  // θ = H q
  double t = std::numeric_limits<double>::quiet_NaN();
  VectorXd tau, theta, theta_dot;
  void at(double s) {
    if (s == t) return;
    const TipSample y = nom->tip(s);
    const DeformationSample d = nom->deformation(s);
    const ConfigurationSample c = nom->dynamics().configuration(y, d);
    tau = nom->dynamics().torque(y, d);
    theta = measure * c.q;
    theta_dot = measure * c.qdot;
    t = s;
  }
};

}  // namespace

sim::PdLoop pd_loop(const NominalTrajectory& nom, const MatrixXd& F_P, const MatrixXd& F_D, sim::JointMeasure measure,
                    double feedforward_from) {
  const int n = nom.dynamics().joints();
  flexinv::detail::require_size("pd_loop: F_P rows", F_P.rows(), n);
  flexinv::detail::require_size("pd_loop: F_P cols", F_P.cols(), n);
  flexinv::detail::require_size("pd_loop: F_D rows", F_D.rows(), n);
  flexinv::detail::require_size("pd_loop: F_D cols", F_D.cols(), n);
  flexinv::detail::require(!std::isnan(feedforward_from), "pd_loop: feedforward_from must not be NaN");
  auto ref = std::make_shared<Reference>();
  ref->nom = &nom;
  ref->measure = sim::joint_measure_matrix(nom.dynamics().model(), measure);
  sim::PdLoop loop;
  loop.tau_d = [ref, feedforward_from](double t) {
    ref->at(t);
    return t < feedforward_from ? VectorXd::Zero(ref->tau.size()).eval() : ref->tau;
  };
  loop.theta_d = [ref](double t) {
    ref->at(t);
    return ref->theta;
  };
  loop.theta_dot_d = [ref](double t) {
    ref->at(t);
    return ref->theta_dot;
  };
  loop.F_P = F_P;
  loop.F_D = F_D;
  loop.measure = measure;
  return loop;
}

sim::InitialState preloaded_state(const NominalTrajectory& nom, double t0) {
  const VectorXd x = nom.state(t0);
  const Eigen::Index nq = x.size() / 2;
  return sim::InitialState{t0, x.head(nq), x.tail(nq)};
}

sim::InitialState rest_state(const NominalTrajectory& nom, double t0) {
  const int n = nom.dynamics().joints();
  const int nq = n + nom.dynamics().deformations();
  VectorXd q = VectorXd::Zero(nq);
  q.head(n) = nom.tip(t0).y;
  return sim::InitialState{t0, q, VectorXd::Zero(nq)};
}

ClosedLoopRun simulate_closed_loop(const model::FlexibleModel& model, const NominalTrajectory& nom,
                                   const sim::PdLoop& loop, const sim::InitialState& x0, const VectorXd& times,
                                   const sim::CvodeSettings& settings) {
  ClosedLoopRun r;
  r.trajectory = sim::simulate(model, loop, x0, times, settings);
  r.max_tip_error = VectorXd::Zero(model.outputs());
  for (Eigen::Index k = 0; k < times.size(); ++k)
    r.max_tip_error = r.max_tip_error.cwiseMax((r.trajectory.y.col(k) - nom.tip(times[k]).y).cwiseAbs());
  return r;
}

}  // namespace flexinv::inversion
