// The three simulation modes, each checked through a path that shares none of
// its formulas: the lti core's exact forced response of a state space built
// here from (M, D, K, G); the exact-response closed loops of sim/linear.hpp;
// first-order agreement of nonlinear and linearized closed loops.

// GCC 12 -O3 reports a false -Wuse-after-free in Eigen's aligned_free inlined
// from lti::PiecewisePolynomial::local_derivative; silenced for this file.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/linearize.hpp"
#include "flexinv/sim/linear.hpp"
#include "flexinv/sim/simulate.hpp"
#include "sim/models.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <numbers>
#include <string>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::lti::PiecewisePolynomial;
using namespace flexinv::sim;

namespace {

CvodeSettings tight() {
  CvodeSettings s;
  s.rtol = 1e-10;
  s.atol = 1e-12;
  return s;
}

// Coefficients (ascending in t) of A · s(t/T), s = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷.
VectorXd poly7_coefficients(double A, double T) {
  VectorXd c = VectorXd::Zero(8);
  c(4) = 35 * A / std::pow(T, 4);
  c(5) = -84 * A / std::pow(T, 5);
  c(6) = 70 * A / std::pow(T, 6);
  c(7) = -20 * A / std::pow(T, 7);
  return c;
}

// Coefficients of the k-th derivative of the polynomial c.
VectorXd derivative(const VectorXd& c, int k = 1) {
  VectorXd d = c;
  for (int r = 0; r < k; ++r) {
    VectorXd e = VectorXd::Zero(d.size());
    for (Eigen::Index j = 1; j < d.size(); ++j) e(j - 1) = double(j) * d(j);
    d = e;
  }
  return d;
}

double max_abs(const MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// First-order state space x = (q, q̇) of M q̈ + D q̇ + K q = G u, written here.
flexinv::lti::StateSpace<double> state_space(const simtest::LinearTestModel& m) {
  const Eigen::Index n = m.M.rows();
  const MatrixXd Minv = m.M.inverse();
  MatrixXd A = MatrixXd::Zero(2 * n, 2 * n), B = MatrixXd::Zero(2 * n, m.G.cols());
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -Minv * m.K;
  A.bottomRightCorner(n, n) = -Minv * m.D;
  B.bottomRows(n) = Minv * m.G;
  return {A, B, MatrixXd::Identity(2 * n, 2 * n), MatrixXd::Zero(2 * n, m.G.cols())};
}

InitialState rest(int n, double t0 = 0.0) {
  InitialState x0;
  x0.t0 = t0;
  x0.q = VectorXd::Zero(n);
  x0.qdot = VectorXd::Zero(n);
  return x0;
}

}  // namespace

TEST_CASE("open loop: CVODE agrees with the exact LTI response on a linear model",
          "[sim][simulate][linear]") {
  const simtest::LinearTestModel m = simtest::mass_spring();
  // u1: transition 0 → 1 on [0, 1.5] then held; u2: 4 t²(1.5 − t)² then zero.
  MatrixXd P0 = MatrixXd::Zero(8, 2), P1 = MatrixXd::Zero(8, 2);
  P0.col(0) = poly7_coefficients(1.0, 1.5);
  P0(2, 1) = 4 * 2.25;
  P0(3, 1) = -4 * 3.0;
  P0(4, 1) = 4.0;
  P1(0, 0) = 1.0;
  const PiecewisePolynomial<double> pp({0.0, 1.5}, {P0, P1});
  const Signal u = [&](double t) { return pp.value(t); };
  InitialState x0 = rest(4);
  x0.q(2) = 0.01;
  x0.qdot(0) = -0.2;
  const VectorXd times = VectorXd::LinSpaced(61, 0.0, 3.0);

  VectorXd xi(8);
  xi << x0.q, x0.qdot;
  const auto exact = flexinv::lti::forced_response(state_space(m), pp, xi, 0.0, times);
  const double scale = max_abs(exact.x.topRows(4));

  for (Method method : {Method::bdf, Method::adams}) {
    CvodeSettings s = tight();
    s.method = method;
    const Trajectory tr = simulate(m, u, x0, times, s);
    const double err_q = max_abs(tr.q - exact.x.topRows(4)) / scale;
    const double err_v = max_abs(tr.qdot - exact.x.bottomRows(4)) / max_abs(exact.x.bottomRows(4));
    CAPTURE(to_string(method), err_q, err_v, tr.stats.steps);
    CHECK(err_q < 1e-8);
    CHECK(err_v < 1e-8);
    CHECK(max_abs(tr.y - m.Phi * exact.x.topRows(4)) < 1e-8 * scale);
    CHECK(max_abs(tr.u.col(10) - pp.value(times(10))) == 0.0);
  }
  // The exact-response path of sim/linear.hpp, degree 7: exact to rounding.
  const Trajectory lin = simulate_linear(linear_model(m, VectorXd::Zero(4)), u, x0, times, {7});
  CHECK(max_abs(lin.q - exact.x.topRows(4)) / scale < 1e-11);
}

TEST_CASE("PD loop (De Luca, Panzieri & Ulivi eq. (20)): CVODE vs exact closed loop",
          "[sim][simulate][linear]") {
  const simtest::LinearTestModel m = simtest::mass_spring();
  const simtest::Poly7 p{1.2};
  PdLoop loop;
  loop.theta_d = [&](double t) {
    VectorXd v(2);
    v << 0.8 * p.value(t), -0.5 * p.value(t);
    return v;
  };
  loop.theta_dot_d = [&](double t) {
    VectorXd v(2);
    v << 0.8 * p.d1(t), -0.5 * p.d1(t);
    return v;
  };
  loop.tau_d = [&](double t) {
    VectorXd v(2);
    v << 1.6 * p.d2(t), 0.3 * p.d2(t) - 10.0 * p.value(t);
    return v;
  };
  loop.F_P = MatrixXd(MatrixXd::Identity(2, 2) * 100.0);
  loop.F_P(1, 1) = 130;
  loop.F_D = MatrixXd(MatrixXd::Identity(2, 2) * 6.0);
  loop.F_D(1, 1) = 8;
  const VectorXd times = VectorXd::LinSpaced(121, 0.0, 3.0);  // 1.2 is a grid point
  for (JointMeasure measure : {JointMeasure::coordinates, JointMeasure::collocated}) {
    loop.measure = measure;
    const Trajectory nl = simulate(m, loop, rest(4), times, tight());
    const Trajectory lin = simulate_linear(linear_model(m, VectorXd::Zero(4)), loop, rest(4), times, {7});
    const double scale = max_abs(lin.q);
    CAPTURE(static_cast<int>(measure), scale, nl.stats.steps);
    CHECK(scale > 0.1);
    CHECK(max_abs(nl.q - lin.q) < 1e-8 * scale);
    CHECK(max_abs(nl.qdot - lin.qdot) < 1e-8 * max_abs(lin.qdot));
    CHECK(max_abs(nl.u - lin.u) < 1e-7 * max_abs(lin.u));
    // The applied torque is eq. (20) evaluated on the simulated state.
    const MatrixXd H = joint_measure_matrix(m, measure);
    const Eigen::Index k = 37;
    const VectorXd u_k = loop.tau_d(times(k)) + loop.F_P * (loop.theta_d(times(k)) - H * nl.q.col(k)) +
                         loop.F_D * (loop.theta_dot_d(times(k)) - H * nl.qdot.col(k));
    CHECK(max_abs(nl.u.col(k) - u_k) < 1e-12 * max_abs(u_k));
  }
}

TEST_CASE("prescribed hub motion reproduces the exact deformation response of a single link",
          "[sim][simulate][prescribed]") {
  const simtest::LinearTestModel m = simtest::single_link();
  const double T = 1.0, A = 0.5;
  const VectorXd c = poly7_coefficients(A, T);
  const PiecewisePolynomial<double> theta({0.0, T},
                                          {MatrixXd(c), MatrixXd::Constant(1, 1, A)});
  const PiecewisePolynomial<double> theta_ddot({0.0, T},
                                               {MatrixXd(derivative(c, 2)), MatrixXd::Zero(1, 1)});
  // Independent path: M_δδ δ̈ + D_δδ δ̇ + K_δδ δ = −M_δθ θ̈, exactly, for θ̈ piecewise polynomial.
  const MatrixXd Mdd = m.M.bottomRightCorner(2, 2), Mdt = m.M.bottomLeftCorner(2, 1);
  const MatrixXd Minv = Mdd.inverse();
  MatrixXd Ad = MatrixXd::Zero(4, 4), Bd = MatrixXd::Zero(4, 1);
  Ad.topRightCorner(2, 2).setIdentity();
  Ad.bottomLeftCorner(2, 2) = -Minv * m.K.bottomRightCorner(2, 2);
  Ad.bottomRightCorner(2, 2) = -Minv * m.D.bottomRightCorner(2, 2);
  Bd.bottomRows(2) = -Minv * Mdt;
  const flexinv::lti::StateSpace<double> sys(Ad, Bd, MatrixXd::Identity(4, 4), MatrixXd::Zero(4, 1));
  const VectorXd times = VectorXd::LinSpaced(151, 0.0, 3.0);
  const auto exact = flexinv::lti::forced_response(sys, theta_ddot, VectorXd::Zero(4), 0.0, times);
  const double scale = max_abs(exact.x.topRows(2));

  JointMotion motion;
  motion.theta = [&](double t) { return theta.value(t); };
  motion.theta_dot = [&](double t) { return theta.derivative_value(t, 1); };
  motion.theta_ddot = [&](double t) { return theta_ddot.value(t); };

  const Trajectory tr = simulate(m, motion, rest(3), times, tight());
  const double err = max_abs(tr.q.bottomRows(2) - exact.x.topRows(2)) / scale;
  const double err_v = max_abs(tr.qdot.bottomRows(2) - exact.x.bottomRows(2)) /
                       max_abs(exact.x.bottomRows(2));
  CAPTURE(err, err_v, scale, tr.stats.steps, tr.stats.rhs_evaluations);
  CHECK(scale > 1e-3);
  CHECK(err < 1e-8);
  CHECK(err_v < 5e-8);
  // The hub follows θ(t) exactly and the residual vibration after T is real.
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    CHECK(tr.q(0, k) == theta.value(times(k))(0));
    CHECK(tr.qdot(0, k) == theta.derivative_value(times(k), 1)(0));
  }
  CHECK(max_abs(exact.x.topRows(2).rightCols(20)) > 0.05 * scale);
  // The torque: u = M_θθ θ̈ + M_θδ δ̈ with δ̈ from the exact state.
  double err_u = 0, u_scale = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const double thdd = theta_ddot.value(times(k))(0);
    const VectorXd ddd = Ad.bottomRows(2) * exact.x.col(k) + Bd.bottomRows(2) * thdd;
    const double u = m.M(0, 0) * thdd + (m.M.topRightCorner(1, 2) * ddd)(0);
    err_u = std::max(err_u, std::abs(tr.u(0, k) - u));
    u_scale = std::max(u_scale, std::abs(u));
  }
  CAPTURE(err_u, u_scale);
  CHECK(err_u < 1e-7 * u_scale);
  // The exact-response path of sim/linear.hpp (θ is degree 7 between grid points).
  const Trajectory lin = simulate_linear(linear_model(m, VectorXd::Zero(3)), motion, rest(3), times, {7});
  CHECK(max_abs(lin.q.bottomRows(2) - exact.x.topRows(2)) < 1e-11 * scale);
  CHECK(max_abs(lin.u - tr.u) < 1e-7 * u_scale);
}

namespace {

// max |y_nl − y_lin| / max |y_lin − y0| for a small closed-loop motion of size eps.
template <class MakeRun>
double relative_gap(MakeRun run, double eps) {
  const auto [nl, lin, y0] = run(eps);
  const double amp = max_abs(lin.y.colwise() - y0);
  return max_abs(nl.y - lin.y) / amp;
}

}  // namespace

TEST_CASE("nonlinear and linearized PD closed loops agree to first order for small motions",
          "[sim][simulate][linear]") {
  const simtest::Arm3 arm;
  const flexinv::model::LumpedArm flexarm = flexinv::model::flexarm();
  struct Case {
    const flexinv::model::FlexibleModel* model;
    VectorXd q0;
    std::string name;
  };
  VectorXd qa(3), qf(4);
  qa << 0.2, 0.6, 0.0;
  qf << 0.0, std::numbers::pi / 3, 0.0, 0.0;
  for (const Case& cs : {Case{&arm, qa, "Arm3"}, Case{&flexarm, qf, "FLEXARM"}}) {
    const auto& model = *cs.model;
    const int n = model.dofs();
    const LinearModel lin = linear_model(model, cs.q0);
    const simtest::Poly7 p{1.0};
    const VectorXd times = VectorXd::LinSpaced(61, 0.0, 3.0);
    auto run = [&](double eps) {
      PdLoop loop;
      const VectorXd dir = (VectorXd(2) << 1.0, -0.7).finished();
      loop.theta_d = [&, eps, dir](double t) -> VectorXd {
        return cs.q0.head(2) + eps * p.value(t) * dir;
      };
      loop.theta_dot_d = [&, eps, dir](double t) -> VectorXd { return eps * p.d1(t) * dir; };
      loop.tau_d = [](double) -> VectorXd { return VectorXd::Zero(2); };
      loop.F_P = VectorXd((VectorXd(2) << 100.0, 130.0).finished()).asDiagonal();
      loop.F_D = VectorXd((VectorXd(2) << 6.0, 8.0).finished()).asDiagonal();
      InitialState x0 = rest(n);
      x0.q = cs.q0;
      CvodeSettings s = tight();
      s.rtol = 1e-11;
      s.atol = 1e-13;
      const Trajectory a = simulate(model, loop, x0, times, s);
      const Trajectory b = simulate_linear(lin, loop, x0, times, {7});
      return std::tuple{a, b, VectorXd(model.output_map() * cs.q0)};
    };
    const double g1 = relative_gap(run, 0.04), g2 = relative_gap(run, 0.02),
                 g3 = relative_gap(run, 0.01);
    CAPTURE(cs.name, g1, g2, g3, g1 / g2, g2 / g3);
    // The gap relative to the motion is O(eps): it halves with eps.
    CHECK(g3 < 0.02);
    CHECK(g1 / g2 == Approx(2.0).epsilon(0.1));
    CHECK(g2 / g3 == Approx(2.0).epsilon(0.1));
  }
}

TEST_CASE("prescribed joint motion on FLEXARM: forced angles and first-order agreement",
          "[sim][simulate][prescribed][flexarm]") {
  const flexinv::model::LumpedArm m = flexinv::model::flexarm();
  const simtest::Poly7 p{2.0};
  const VectorXd dir = (VectorXd(2) << std::numbers::pi / 4, std::numbers::pi / 2).finished();
  const VectorXd times = VectorXd::LinSpaced(61, 0.0, 3.0);
  const LinearModel lin = linear_model(m, VectorXd::Zero(4));
  for (JointMeasure measure : {JointMeasure::coordinates, JointMeasure::collocated}) {
    const MatrixXd H = joint_measure_matrix(m, measure);
    auto run = [&](double eps) {
      JointMotion motion;
      motion.theta = [&, eps](double t) -> VectorXd { return eps * p.value(t) * dir; };
      motion.theta_dot = [&, eps](double t) -> VectorXd { return eps * p.d1(t) * dir; };
      motion.theta_ddot = [&, eps](double t) -> VectorXd { return eps * p.d2(t) * dir; };
      motion.measure = measure;
      const Trajectory a = simulate(m, motion, rest(4), times, tight());
      const Trajectory b = simulate_linear(lin, motion, rest(4), times, {7});
      for (Eigen::Index k = 0; k < times.size(); k += 7)
        CHECK(max_abs(H * a.q.col(k) - motion.theta(times(k))) < 1e-14);
      return std::tuple{a, b, VectorXd(VectorXd::Zero(2))};
    };
    // The full motion (45°, 90°) runs, with a deformation of a few hundredths.
    const auto [full, full_lin, y0] = run(1.0);
    CAPTURE(static_cast<int>(measure), full.stats.steps, max_abs(full.q.bottomRows(2)));
    CHECK(max_abs(full.q.bottomRows(2)) > 1e-3);
    // About q = 0, B(−q) = B(q) and c(−q, −q̇) = −c(q, q̇): the response is odd
    // in eps, so the relative gap is O(eps²) (quarters with eps), not just O(eps).
    const double g1 = relative_gap(run, 0.02), g2 = relative_gap(run, 0.01);
    CAPTURE(g1, g2, g1 / g2);
    CHECK(g2 < 1e-5);
    CHECK(g1 / g2 == Approx(4.0).epsilon(0.05));
  }
}

TEST_CASE("bad arguments give clear errors", "[sim][simulate]") {
  const simtest::Arm3 m;
  const Signal u = [](double) { return VectorXd::Zero(2); };
  const VectorXd times = VectorXd::LinSpaced(5, 0.0, 1.0);
  auto message_of = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const flexinv::Error& e) {
      return e.what();
    }
    return "no exception";
  };
  InitialState bad = rest(2);
  CHECK_THROWS_AS(simulate(m, u, bad, times), flexinv::DimensionError);
  CHECK(message_of([&] { simulate(m, u, bad, times); }).find("initial q has size 2, expected dofs() = 3") !=
        std::string::npos);
  const Signal wrong = [](double) { return VectorXd::Zero(3); };
  CHECK(message_of([&] { simulate(m, wrong, rest(3), times); })
            .find("signal u(t = 0) has size 3, expected 2") != std::string::npos);
  CvodeSettings s;
  s.rtol = -1;
  CHECK_THROWS_AS(simulate(m, u, rest(3), times, s), flexinv::InvalidArgument);
  CHECK_THROWS_AS(simulate(m, u, rest(3), VectorXd()), flexinv::InvalidArgument);
  VectorXd unsorted = times;
  std::swap(unsorted(1), unsorted(3));
  CHECK(message_of([&] { simulate(m, u, rest(3), unsorted); }).find("strictly increasing") !=
        std::string::npos);
  PdLoop loop{u, u, u, MatrixXd::Identity(2, 3), MatrixXd::Identity(2, 2)};
  CHECK(message_of([&] { simulate(m, loop, rest(3), times); }).find("F_P is 2x3") != std::string::npos);
  loop.F_P = MatrixXd::Identity(2, 2);
  loop.theta_dot_d = nullptr;
  CHECK_THROWS_AS(simulate(m, loop, rest(3), times), flexinv::InvalidArgument);
  // CVODE failure through simulate: too few steps.
  s = {};
  s.max_steps = 10;
  const Signal shake = [](double t) { return (VectorXd(2) << std::sin(40 * t), 0.0).finished(); };
  CHECK(message_of([&] { simulate(m, shake, rest(3), times, s); }).find("CV_TOO_MUCH_WORK") !=
        std::string::npos);
  // Linearization away from an equilibrium, bad degree, prescribed mode without one torque per joint.
  VectorXd qd = VectorXd::Zero(3);
  qd(2) = 0.1;
  CHECK(message_of([&] { linear_model(m, qd); }).find("not an equilibrium") != std::string::npos);
  CHECK_THROWS_AS(simulate_linear(linear_model(m, VectorXd::Zero(3)), u, rest(3), times, {11}),
                  flexinv::InvalidArgument);
  simtest::LinearTestModel two_inputs = simtest::single_link();
  two_inputs.G = MatrixXd::Identity(3, 2);
  JointMotion motion{[](double) { return VectorXd::Zero(1); }, [](double) { return VectorXd::Zero(1); },
                     [](double) { return VectorXd::Zero(1); }};
  CHECK_THROWS_AS(simulate(two_inputs, motion, rest(3), times), flexinv::NotApplicable);
}

TEST_CASE("second-order linear model matches model::linearize on FLEXARM", "[sim][linear][flexarm]") {
  const flexinv::model::LumpedArm m = flexinv::model::flexarm();
  VectorXd q0 = VectorXd::Zero(4);
  q0(1) = 0.7;
  const auto ref = flexinv::model::linearize(m, q0);  // dual-number derivatives
  const auto ss = linear_model(m, q0).state_space();
  CAPTURE(max_abs(ss.A - ref.system.A), max_abs(ss.B - ref.system.B));
  CHECK(max_abs(ss.A - ref.system.A) < 1e-7 * max_abs(ref.system.A));
  CHECK(max_abs(ss.B - ref.system.B) < 1e-12 * max_abs(ref.system.B));
  CHECK(max_abs(ss.C - ref.system.C) == 0.0);
}
