// The simulator's exact Jacobian and per-state tolerances on beam-built arms
// (tests/sim/arms.hpp) and FLEXARM: the Jacobian against central differences
// of a first-order right-hand side written here from model.acceleration() and
// the PD law; the same closed-loop trajectory with the exact and the
// difference-quotient Jacobian; energy conservation of the 3- and 4-link arms
// with the energy-route Coriolis forces; the tolerance scale rule.

#include "flexinv/model/flexarm.hpp"
#include "flexinv/sim/simulate.hpp"
#include "sim/arms.hpp"
#include "sim/models.hpp"
#include "support/random.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::sim;
namespace ft = flexinv::testing;

namespace {

// ẋ = (q̇, B⁻¹(G u − c − D q̇ − K q)), u the PD law of eq. (20), written here.
VectorXd rhs(const flexinv::model::FlexibleModel& m, const PdLoop& loop, double t,
             const VectorXd& x) {
  const int n = m.dofs();
  const VectorXd q = x.head(n), qd = x.tail(n);
  const MatrixXd H = joint_measure_matrix(m, loop.measure);
  const VectorXd u = loop.tau_d(t) + loop.F_P * (loop.theta_d(t) - H * q) +
                     loop.F_D * (loop.theta_dot_d(t) - H * qd);
  VectorXd f(2 * n);
  f << qd, m.acceleration(q, qd, u);
  return f;
}

double max_abs(const MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("state_jacobian matches central differences of the closed-loop RHS", "[sim][jacobian]") {
  const auto seed = ft::seed(41);
  CAPTURE(seed);
  ft::Rng rng(seed);
  const flexinv::model::Manipulator arm3 = simtest::three_link_arm();
  const flexinv::model::Manipulator arm4 = simtest::all_flexible_arm(4);
  const flexinv::model::LumpedArm flexarm = flexinv::model::flexarm();
  const simtest::ClosedLoopMove m3(arm3, simtest::three_link_stroke());
  const simtest::ClosedLoopMove m4(arm4, VectorXd::Constant(4, 0.2));
  const simtest::ClosedLoopMove mf(flexarm, (VectorXd(2) << 0.7, 1.5).finished());
  struct Case {
    const flexinv::model::FlexibleModel* model;
    const simtest::ClosedLoopMove* move;
  };
  for (const Case& c : {Case{&arm3, &m3}, Case{&arm4, &m4}, Case{&flexarm, &mf}}) {
    const int n = c.model->dofs();
    for (int trial = 0; trial < 4; ++trial) {
      VectorXd x(2 * n);
      for (int i = 0; i < n; ++i) {
        x(i) = i < c.model->joints() ? ft::uniform(rng, -2.0, 2.0) : ft::uniform(rng, -0.01, 0.01);
        x(n + i) = ft::uniform(rng, -1.5, 1.5);
      }
      const double t = ft::uniform(rng, 0.0, 2.0);
      CAPTURE(n, trial, t);
      const MatrixXd J = state_jacobian(*c.model, c.move->loop, t, x);
      MatrixXd Jfd(2 * n, 2 * n);
      for (int k = 0; k < 2 * n; ++k) {
        const double h = 1e-4 * (1.0 + std::abs(x(k)));
        const VectorXd e = VectorXd::Unit(2 * n, k) * h;
        // fourth-order central difference
        Jfd.col(k) = (8.0 * (rhs(*c.model, c.move->loop, t, x + e) - rhs(*c.model, c.move->loop, t, x - e)) -
                      (rhs(*c.model, c.move->loop, t, x + 2 * e) - rhs(*c.model, c.move->loop, t, x - 2 * e))) /
                     (12.0 * h);
      }
      CAPTURE(max_abs(J - Jfd), max_abs(J));
      CHECK(max_abs(J - Jfd) < 1e-7 * max_abs(J));
    }
  }
  // A model seen only through the interface has no exact derivatives.
  simtest::Arm3 opaque;
  PdLoop loop;
  loop.F_P = MatrixXd::Identity(2, 2);
  loop.F_D = MatrixXd::Identity(2, 2);
  CHECK_THROWS_AS(state_jacobian(opaque, loop, 0.0, VectorXd::Zero(6)), flexinv::NotApplicable);
}

TEST_CASE("exact and difference-quotient Jacobians give the same closed-loop trajectory",
          "[sim][jacobian]") {
  const flexinv::model::Manipulator arm3 = simtest::three_link_arm();
  const flexinv::model::LumpedArm flexarm = flexinv::model::flexarm();
  const simtest::ClosedLoopMove m3(arm3, simtest::three_link_stroke());
  const simtest::ClosedLoopMove mf(flexarm, (VectorXd(2) << 0.7, 1.5).finished());
  for (const auto& [model, move] :
       {std::pair<const flexinv::model::FlexibleModel*, const simtest::ClosedLoopMove*>{&arm3, &m3},
        {&flexarm, &mf}}) {
    CvodeSettings s;
    s.rtol = 1e-10;
    s.atol = 1e-12;
    const Trajectory exact = simulate(*model, move->loop, move->x0, move->times, s);
    s.jacobian = JacobianMode::finite_difference;
    const Trajectory fd = simulate(*model, move->loop, move->x0, move->times, s);
    const double dq = max_abs(exact.q - fd.q), scale = max_abs(exact.q);
    CAPTURE(model->dofs(), dq, scale, exact.stats.steps, fd.stats.steps,
            exact.stats.rhs_evaluations, fd.stats.rhs_evaluations,
            exact.stats.jacobian_evaluations, fd.stats.jacobian_evaluations);
    // Both are CVODE runs at rtol 1e-10: they differ by the integration error,
    // not by the Jacobian (which only steers the Newton iteration).
    CHECK(dq < 1e-8 * scale);
    CHECK(max_abs(exact.y - fd.y) < 1e-8 * scale);
    CHECK(exact.stats.jacobian_evaluations > 0);
    // Difference quotients cost one RHS call per state and Jacobian.
    CHECK(exact.stats.rhs_evaluations < fd.stats.rhs_evaluations);
    // The move is tracked (a sanity check on the setup, not on the Jacobian).
    CHECK(move->max_joint_error(exact) < 0.05);
  }
}

TEST_CASE("beam-built arms conserve energy with the energy-route forces", "[sim][energy]") {
  // No damping, no torque, a nonlinear swing: ½ q̇ᵀ B q̇ + ½ qᵀ K q evaluated
  // here from B and K stays constant, with both Jacobians.
  for (int links : {3, 4}) {
    auto p = links == 3 ? simtest::three_link_parameters()
                        : simtest::all_flexible_arm(4).parameters();
    for (auto& l : p.links) l.damping_ratio = VectorXd();
    const flexinv::model::Manipulator arm(p);
    const int n = arm.dofs();
    InitialState x0;
    x0.q = VectorXd::Zero(n);
    x0.qdot = VectorXd::Zero(n);
    for (int i = 0; i < links; ++i) x0.qdot(i) = 1.5 - 0.8 * i;
    x0.q(links) = 0.005;
    const VectorXd times = VectorXd::LinSpaced(101, 0.0, 2.0);
    for (JacobianMode jm : {JacobianMode::exact, JacobianMode::finite_difference}) {
      CvodeSettings s;
      s.rtol = 1e-11;
      s.atol = 1e-13;
      s.jacobian = jm;
      const Signal zero = [links](double) { return VectorXd(VectorXd::Zero(links)); };
      const Trajectory tr = simulate(arm, zero, x0, times, s);
      auto energy = [&](Eigen::Index k) {
        const VectorXd q = tr.q.col(k), v = tr.qdot.col(k);
        return 0.5 * v.dot(arm.inertia(q) * v) + 0.5 * q.dot(arm.stiffness() * q);
      };
      const double e0 = energy(0);
      double drift = 0;
      for (Eigen::Index k = 0; k < times.size(); ++k) drift = std::max(drift, std::abs(energy(k) - e0) / e0);
      const double swing = tr.q.row(1).maxCoeff() - tr.q.row(1).minCoeff();
      CAPTURE(links, to_string(jm), drift, swing, tr.stats.steps);
      CHECK(drift < 1e-8);
      CHECK(swing > 0.15);  // θ2 swings: the motion is nonlinear
    }
  }
}

TEST_CASE("state_tolerances: the scale rule and a simulation that uses it", "[sim][tolerances]") {
  const flexinv::model::Manipulator arm = simtest::three_link_arm();
  const int n = arm.dofs(), N = arm.joints();
  const VectorXd q0 = VectorXd::Zero(n);
  const VectorXd tol = state_tolerances(arm, 1e-10, q0);
  REQUIRE(tol.size() == 2 * n);
  const MatrixXd Phi = arm.output_map(), K = arm.stiffness(), B = arm.inertia(q0);
  for (int j = 0; j < N; ++j) {
    CHECK(tol(j) == 1e-10);
    CHECK(tol(n + j) == 1e-10);
  }
  for (int j = N; j < n; ++j) {
    // an error of tol(j) in δ_j moves no tip angle by more than 1e-10 rad
    CHECK(Phi.col(j).cwiseAbs().maxCoeff() * tol(j) == Approx(1e-10).epsilon(1e-14));
    CHECK(tol(n + j) == Approx(tol(j) * std::sqrt(K(j, j) / B(j, j))).epsilon(1e-14));
  }
  // The closed loop with these tolerances agrees with a much tighter run.
  const simtest::ClosedLoopMove move(arm, simtest::three_link_stroke());
  CvodeSettings s;
  s.rtol = 1e-8;
  s.atol_per_state = tol;
  const Trajectory a = simulate(arm, move.loop, move.x0, move.times, s);
  CvodeSettings tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  const Trajectory b = simulate(arm, move.loop, move.x0, move.times, tight);
  CAPTURE(max_abs(a.y - b.y), a.stats.steps, b.stats.steps);
  CHECK(max_abs(a.y - b.y) < 1e-6);
  CHECK_THROWS_AS(state_tolerances(arm, 0.0, q0), flexinv::InvalidArgument);
}
