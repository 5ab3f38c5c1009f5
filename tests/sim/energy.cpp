// Physical checks of the nonlinear simulation: with no damping and no torque
// the total energy ½ q̇ᵀ B(q) q̇ + ½ qᵀ K q is constant; with damping and a
// torque its change equals the work of G u minus the dissipation q̇ᵀ D q̇
// (the Coriolis forces do no work). Energy is evaluated here from B and K
// directly, never from the simulator.

#include "flexinv/model/flexarm.hpp"
#include "flexinv/sim/simulate.hpp"
#include "sim/models.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::sim;

namespace {

double energy(const flexinv::model::FlexibleModel& m, const VectorXd& q, const VectorXd& qd) {
  return 0.5 * qd.dot(m.inertia(q) * qd) + 0.5 * q.dot(m.stiffness() * q);
}

// Largest |E(t) − E(0)| / E(0) over the trajectory.
double energy_drift(const flexinv::model::FlexibleModel& m, const Trajectory& tr) {
  const double e0 = energy(m, tr.q.col(0), tr.qdot.col(0));
  double drift = 0;
  for (Eigen::Index k = 0; k < tr.t.size(); ++k)
    drift = std::max(drift, std::abs(energy(m, tr.q.col(k), tr.qdot.col(k)) - e0) / e0);
  return drift;
}

CvodeSettings tight(Method method) {
  CvodeSettings s;
  s.method = method;
  s.rtol = 1e-12;
  s.atol = 1e-14;
  s.max_steps = 1000000;
  return s;
}

const Signal zero2 = [](double) { return VectorXd::Zero(2); };

}  // namespace

TEST_CASE("free undamped motion conserves energy over 10 s (own 3-DOF arm)", "[sim][energy]") {
  simtest::Arm3 m;
  m.zeta = 0.0;
  InitialState x0;
  x0.q = VectorXd::Zero(3);
  x0.q << 0.3, 0.9, 0.05;
  x0.qdot = VectorXd::Zero(3);
  x0.qdot << 1.5, -2.0, 0.4;
  const VectorXd times = VectorXd::LinSpaced(501, 0.0, 10.0);
  for (Method method : {Method::bdf, Method::adams}) {
    const Trajectory tr = simulate(m, zero2, x0, times, tight(method));
    const double drift = energy_drift(m, tr);
    // The motion is genuinely nonlinear: θ2 sweeps a wide range.
    const double range = tr.q.row(1).maxCoeff() - tr.q.row(1).minCoeff();
    CAPTURE(to_string(method), drift, range, tr.stats.steps, tr.stats.rhs_evaluations);
    CHECK(drift < 1e-8);
    CHECK(range > 1.0);
    CHECK(mechanical_energy(m, tr.q.col(500), tr.qdot.col(500)) ==
          Approx(energy(m, tr.q.col(500), tr.qdot.col(500))).epsilon(1e-14));
  }
}

TEST_CASE("free undamped motion conserves energy over 10 s (FLEXARM, damping zero)",
          "[sim][energy][flexarm]") {
  auto p = flexinv::model::flexarm_parameters();
  p.damping_ratio.setZero();
  const flexinv::model::LumpedArm m(p);
  REQUIRE(m.damping().norm() == 0.0);
  InitialState x0;
  x0.q = VectorXd::Zero(4);
  x0.q << 0.0, 0.5, 0.01, -0.002;
  x0.qdot = VectorXd::Zero(4);
  x0.qdot << 2.0, -1.0, 0.2, 0.1;
  const Trajectory tr = simulate(m, zero2, x0, VectorXd::LinSpaced(501, 0.0, 10.0),
                                 tight(Method::bdf));
  const double drift = energy_drift(m, tr);
  CAPTURE(drift, tr.stats.steps, tr.stats.rhs_evaluations);
  CHECK(drift < 1e-8);
  CHECK(tr.q.row(1).maxCoeff() - tr.q.row(1).minCoeff() > 1.0);
}

TEST_CASE("energy balance with damping and torque: dE/dt = uᵀGᵀq̇ − q̇ᵀDq̇", "[sim][energy]") {
  simtest::Arm3 m;
  m.zeta = 0.05;
  const Signal u = [](double t) {
    VectorXd v(2);
    v << 0.8 * std::sin(3 * t), -0.5 * std::cos(2 * t);
    return v;
  };
  InitialState x0;
  x0.q = VectorXd::Zero(3);
  x0.qdot = VectorXd::Zero(3);
  x0.qdot(0) = 1.0;
  const int n = 4001;  // fine grid for Simpson's rule
  const VectorXd times = VectorXd::LinSpaced(n, 0.0, 4.0);
  const Trajectory tr = simulate(m, u, x0, times, tight(Method::bdf));
  const MatrixXd G = m.input_map(), D = m.damping();
  VectorXd power(n);
  for (int k = 0; k < n; ++k) {
    const VectorXd qd = tr.qdot.col(k);
    power(k) = tr.u.col(k).dot(G.transpose() * qd) - qd.dot(D * qd);
  }
  const double h = times(1) - times(0);
  double work = power(0) + power(n - 1);
  for (int k = 1; k < n - 1; ++k) work += (k % 2 ? 4.0 : 2.0) * power(k);
  work *= h / 3.0;
  const double e0 = energy(m, tr.q.col(0), tr.qdot.col(0));
  const double e1 = energy(m, tr.q.col(n - 1), tr.qdot.col(n - 1));
  CAPTURE(e0, e1, work);
  CHECK(std::abs((e1 - e0) - work) < 1e-7 * (std::abs(e0) + std::abs(work)));
  CHECK(std::abs(e1 - e0) > 1e-2);  // the balance is not trivially zero
}
