// One 3 s FLEXARM simulation (De Luca, Panzieri & Ulivi, section 4): tip
// trajectory a 7th-order polynomial, joint 1 through 45°, forearm tip through
// 90° in T = 2 s, then hold, simulated on [−0.5, 2.5] s with the PD loop of
// their eq. (20) on (F_P = diag(100, 130), F_D = diag(6, 8)) and a rough
// feedforward: the rigid-body inverse dynamics torque (δ_d = 0, θ_d = y_d).
// Counters: CVODE steps, RHS calls, and the largest tip error (deg).

#include "flexinv/model/flexarm.hpp"
#include "flexinv/sim/linear.hpp"
#include "flexinv/sim/simulate.hpp"
#include "sim/arms.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace {

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::sim;

constexpr double kT = 2.0;
const VectorXd kStroke = (VectorXd(2) << std::numbers::pi / 4, std::numbers::pi / 2).finished();

// s(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ and its t-derivatives, x = t/T clamped.
double s0(double t) {
  const double x = std::clamp(t / kT, 0.0, 1.0);
  return x * x * x * x * (35 - 84 * x + 70 * x * x - 20 * x * x * x);
}
double s1(double t) {
  if (t <= 0 || t >= kT) return 0;
  const double x = t / kT;
  return x * x * x * (140 - 420 * x + 420 * x * x - 140 * x * x * x) / kT;
}
double s2(double t) {
  if (t <= 0 || t >= kT) return 0;
  const double x = t / kT;
  return x * x * (420 - 1680 * x + 2100 * x * x - 840 * x * x * x) / (kT * kT);
}

struct Setup {
  flexinv::model::LumpedArm arm = flexinv::model::flexarm();
  PdLoop loop;
  VectorXd times = VectorXd::LinSpaced(301, -0.5, 2.5);
  InitialState x0;

  Setup() {
    loop.theta_d = [](double t) -> VectorXd { return s0(t) * kStroke; };
    loop.theta_dot_d = [](double t) -> VectorXd { return s1(t) * kStroke; };
    // Rigid-body inverse dynamics: joint rows of B(q_d) q̈_d + c(q_d, q̇_d), δ = 0.
    loop.tau_d = [this](double t) -> VectorXd {
      VectorXd q = VectorXd::Zero(4), qd = VectorXd::Zero(4), qdd = VectorXd::Zero(4);
      q.head(2) = s0(t) * kStroke;
      qd.head(2) = s1(t) * kStroke;
      qdd.head(2) = s2(t) * kStroke;
      return (arm.inertia(q) * qdd + arm.bias(q, qd)).head(2);
    };
    loop.F_P = VectorXd((VectorXd(2) << 100.0, 130.0).finished()).asDiagonal();
    loop.F_D = VectorXd((VectorXd(2) << 6.0, 8.0).finished()).asDiagonal();
    x0.t0 = times(0);
    x0.q = VectorXd::Zero(4);
    x0.qdot = VectorXd::Zero(4);
  }

  double max_tip_error_deg(const Trajectory& tr) const {
    double e = 0;
    for (Eigen::Index k = 0; k < tr.t.size(); ++k)
      e = std::max(e, (tr.y.col(k) - s0(tr.t(k)) * kStroke).cwiseAbs().maxCoeff());
    return e * 180.0 / std::numbers::pi;
  }
};

// The Christoffel-symbol path the library used before the kinetic-energy
// recursion (c from dofs dual passes of B and an O(dofs³) contraction; no
// exact Jacobian, so CVODE differences f): the "before" of docs/simulation.md.
template <class M>
class ChristoffelReference : public flexinv::model::FlexibleModel {
 public:
  explicit ChristoffelReference(const M& m) : m_(m) {}
  int joints() const override { return m_.joints(); }
  int deformations() const override { return m_.deformations(); }
  MatrixXd inertia(const VectorXd& q) const override { return m_.inertia(q); }
  VectorXd bias(const VectorXd& q, const VectorXd& v) const override {
    return m_.template christoffel_bias_t<double>(q, v);
  }
  MatrixXd stiffness() const override { return m_.stiffness(); }
  MatrixXd damping() const override { return m_.damping(); }
  MatrixXd input_map() const override { return m_.input_map(); }
  MatrixXd output_map() const override { return m_.output_map(); }

 private:
  const M& m_;
};

void BM_FlexarmPdLoop(benchmark::State& state) {
  const Setup setup;
  CvodeSettings s;
  s.method = state.range(0) == 0 ? Method::bdf : Method::adams;
  s.jacobian = state.range(1) == 0 ? JacobianMode::exact : JacobianMode::finite_difference;
  if (state.range(1) == 3) s.nonlinear_solver = NonlinearSolver::fixed_point;
  s.rtol = 1e-8;
  s.atol = 1e-10;
  // range(1) == 2: the model through the Christoffel route (the "before").
  const ChristoffelReference<flexinv::model::LumpedArm> before(setup.arm);
  const bool reference = state.range(1) == 2;
  const flexinv::model::FlexibleModel& model =
      reference ? static_cast<const flexinv::model::FlexibleModel&>(before) : setup.arm;
  Trajectory tr;
  for (auto _ : state) {
    tr = simulate(model, setup.loop, setup.x0, setup.times, s);
    benchmark::DoNotOptimize(tr.q.data());
  }
  state.SetLabel(to_string(s.method) + " " +
                 (reference ? std::string("Christoffel reference (before)")
                  : s.nonlinear_solver == NonlinearSolver::fixed_point
                      ? std::string("fixed_point")
                      : to_string(s.jacobian)) +
                 " rtol 1e-8");
  state.counters["steps"] = static_cast<double>(tr.stats.steps);
  state.counters["rhs_calls"] = static_cast<double>(tr.stats.rhs_evaluations);
  state.counters["jac_evals"] = static_cast<double>(tr.stats.jacobian_evaluations);
  state.counters["tip_err_deg"] = setup.max_tip_error_deg(tr);
}
BENCHMARK(BM_FlexarmPdLoop)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 0})
    ->Args({1, 3})
    ->Unit(benchmark::kMillisecond);

// Beam-built arms (tests/sim/arms.hpp): the 3-link arm of issue #10 (1, 2, 1
// modes) through 0.25 / −0.2 / 0.15 rad in 2 s, and N all-flexible links of 2
// modes each through 0.2 rad per joint; 3 s closed loop, PD gains 100 / 8,
// BDF, rtol 1e-8, atol 1e-10.
void run_arm(benchmark::State& state, const flexinv::model::Manipulator& arm,
             const VectorXd& stroke) {
  const simtest::ClosedLoopMove move(arm, stroke);
  CvodeSettings s;
  s.rtol = 1e-8;
  s.atol = 1e-10;
  s.jacobian = state.range(1) == 0 ? JacobianMode::exact : JacobianMode::finite_difference;
  const ChristoffelReference<flexinv::model::Manipulator> before(arm);
  const bool reference = state.range(1) == 2;
  const flexinv::model::FlexibleModel& model =
      reference ? static_cast<const flexinv::model::FlexibleModel&>(before) : arm;
  Trajectory tr;
  for (auto _ : state) {
    tr = simulate(model, move.loop, move.x0, move.times, s);
    benchmark::DoNotOptimize(tr.q.data());
  }
  state.SetLabel(std::to_string(arm.joints()) + " links, " + std::to_string(arm.dofs()) +
                 " dofs, " + (reference ? std::string("Christoffel reference (before)") : to_string(s.jacobian)));
  state.counters["steps"] = static_cast<double>(tr.stats.steps);
  state.counters["rhs_calls"] = static_cast<double>(tr.stats.rhs_evaluations);
  state.counters["jac_evals"] = static_cast<double>(tr.stats.jacobian_evaluations);
  state.counters["joint_err_rad"] = move.max_joint_error(tr);
}

void BM_ThreeLinkPdLoop(benchmark::State& state) {
  run_arm(state, simtest::three_link_arm(), simtest::three_link_stroke());
}
BENCHMARK(BM_ThreeLinkPdLoop)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Unit(benchmark::kMillisecond);

void BM_AllFlexiblePdLoop(benchmark::State& state) {
  const auto links = static_cast<int>(state.range(0));
  run_arm(state, simtest::all_flexible_arm(links), VectorXd::Constant(links, 0.2));
}
BENCHMARK(BM_AllFlexiblePdLoop)
    ->ArgsProduct({{1, 2, 3, 4}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);

// The same closed loop on the model linearized at q = 0 (exact LTI response,
// degree-7 input pieces between the 10 ms output times), for comparison.
void BM_FlexarmPdLoopLinear(benchmark::State& state) {
  const Setup setup;
  const LinearModel lin = linear_model(setup.arm, VectorXd::Zero(4));
  Trajectory tr;
  for (auto _ : state) {
    tr = simulate_linear(lin, setup.loop, setup.x0, setup.times, {7});
    benchmark::DoNotOptimize(tr.q.data());
  }
  state.SetLabel("linearized, exact response");
  state.counters["tip_err_deg"] = setup.max_tip_error_deg(tr);
}
BENCHMARK(BM_FlexarmPdLoopLinear)->Unit(benchmark::kMillisecond);

}  // namespace
