// The eq. (20) closed loop built from a nominal trajectory. Independent paths:
// the torque CVODE applied, against NominalTrajectory::partial_feedback (eq. (20)
// written from q_d, q̇_d at the simulated state); the simulated tip against the
// hand-written 7th-order path (test::Poly7), from the preloaded state and from rest.
#include <catch2/catch.hpp>

#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "inversion/manipulator_models.hpp"

#include <cmath>
#include <numbers>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

double max_error_against(const sim::Trajectory& tr, const TipPath& oracle) {
  double e = 0;
  for (Eigen::Index k = 0; k < tr.t.size(); ++k) e = std::max(e, (tr.y.col(k) - oracle(tr.t[k]).y).lpNorm<Eigen::Infinity>());
  return e;
}

}  // namespace

TEST_CASE("closed loop of eq. (20): the applied torque is eq. (20), the preloaded start tracks y_d, rest does not") {
  test::TwoLinkFlexibleForearm m(1.0, 0.0);
  const DeformationDynamics dyn(m);
  const double T = 2.0, delta = 0.5;
  const VectorXd y0 = VectorXd::Zero(2), y1 = (VectorXd(2) << 45 * deg, 90 * deg).finished();
  const TipPath path = rest_to_rest_tip_path(y0, y1, T);
  const TipPath oracle = test::poly7_path(y0, y1, T);
  const FftResult f = invert_fft(dyn, path, -delta, T + delta);
  REQUIRE(f.status == DeformationStatus::converged);
  const PeriodicSignal d = f.delta;
  const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
  const MatrixXd fp = (VectorXd(2) << 40.0, 20.0).finished().asDiagonal();
  const MatrixXd fd = (VectorXd(2) << 4.0, 2.0).finished().asDiagonal();
  sim::CvodeSettings cs;
  cs.rtol = 1e-10;
  cs.atol = 1e-12;
  const VectorXd times = VectorXd::LinSpaced(151, -delta, T + delta);

  const sim::InitialState pre = preloaded_state(nom, -delta);
  CHECK(pre.t0 == -delta);
  const ClosedLoopRun run = simulate_closed_loop(m, nom, pd_loop(nom, fp, fd), pre, times, cs);
  // the torque applied is eq. (20) at the simulated state
  double torque_gap = 0, torque_peak = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    VectorXd x(8);
    x << run.trajectory.q.col(k), run.trajectory.qdot.col(k);
    const VectorXd u = nom.partial_feedback(times[k], x, fp, fd);
    torque_gap = std::max(torque_gap, (run.trajectory.u.col(k) - u).lpNorm<Eigen::Infinity>());
    torque_peak = std::max(torque_peak, u.lpNorm<Eigen::Infinity>());
  }
  CAPTURE(torque_gap, torque_peak);
  CHECK(torque_gap <= 1e-12 * torque_peak);
  // preloaded: the tip follows the hand-written path; max_tip_error says the same
  const double err = max_error_against(run.trajectory, oracle);
  CAPTURE(err, run.max_tip_error);
  CHECK(err < 1e-6);
  CHECK(run.max_tip_error.size() == 2);
  CHECK(std::abs(run.max_tip_error.maxCoeff() - err) <= 1e-12);

  // from rest at t = 0 with τ_d from 0 on: no preaction, the tip misses by far more
  const sim::InitialState rest = rest_state(nom, 0.0);
  CHECK(rest.q.head(2) == y0);
  CHECK(rest.q.tail(2).isZero());
  CHECK(rest.qdot.isZero());
  const VectorXd times_rest = VectorXd::LinSpaced(101, 0.0, T + delta);
  const ClosedLoopRun from_rest =
      simulate_closed_loop(m, nom, pd_loop(nom, fp, fd, sim::JointMeasure::coordinates, 0.0), rest, times_rest, cs);
  const double err_rest = max_error_against(from_rest.trajectory, oracle);
  CAPTURE(err_rest);
  CHECK(err_rest > 100 * err);
  WARN("closed loop: preloaded tip error " << err << " rad, from rest " << err_rest << " rad, torque gap "
                                           << torque_gap << " N m (peak " << torque_peak << ")");

  // τ_d switched on only at t = 1 s: before it the torque is the PD term alone
  const sim::PdLoop late = pd_loop(nom, fp, fd, sim::JointMeasure::coordinates, 1.0);
  const ClosedLoopRun r_late = simulate_closed_loop(m, nom, late, pre, times, cs);
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    VectorXd x(8);
    x << r_late.trajectory.q.col(k), r_late.trajectory.qdot.col(k);
    const VectorXd pd = nom.partial_feedback(times[k], x, fp, fd) - (times[k] < 1.0 ? nom.torque(times[k]) : VectorXd::Zero(2));
    CHECK((r_late.trajectory.u.col(k) - pd).lpNorm<Eigen::Infinity>() <= 1e-12 * torque_peak);
  }
}

TEST_CASE("pd_loop names wrong gain sizes") {
  test::TwoLinkFlexibleForearm m(1.0, 0.0);
  const DeformationDynamics dyn(m);
  const TipPath path = rest_to_rest_tip_path(VectorXd::Zero(2), VectorXd::Ones(2), 1.0);
  const NominalTrajectory nom(dyn, path, [](double) {
    return DeformationSample{VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Zero(2)};
  });
  CHECK_THROWS_AS(pd_loop(nom, MatrixXd::Identity(3, 3), MatrixXd::Identity(2, 2)), DimensionError);
  CHECK_THROWS_WITH(pd_loop(nom, MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 1)), Catch::Contains("F_D cols"));
}
