// B-spline pseudo-inversion (Jetto, Orsini & Romagnoli): design-matrix columns
// against an independent RK4 simulation, UA recovering a planted reachable
// output, CA on the section V scenario (û inside the box, u checked by exact
// simulation), and the clear errors of assumptions A1 / A2 and bad settings.
#include <catch2/catch.hpp>

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/traj/scurve.hpp"
#include "support/random.hpp"

#include <cmath>
#include <complex>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::inversion::Approach;
using flexinv::inversion::PseudoInverter;
using flexinv::inversion::PseudoSettings;
using flexinv::lti::StateSpace;

namespace {

// A small, well-scaled stable closed loop with an integrator-like slow mode, a
// lightly damped pair and W_ry(0) = 1 (C chosen for unit DC gain).
StateSpace<double> small_loop() {
  MatrixXd A(4, 4);
  A << -1.0, 0.3, 0.0, 0.0,
       0.0, -2.0, 1.0, 0.0,
       0.0, 0.0, -0.4, 9.0,
       0.0, 0.0, -9.0, -0.4;
  MatrixXd B(4, 1);
  B << 0.2, 1.0, 0.0, 1.0;
  MatrixXd C(2, 4);
  C << 1.0, 0.5, 0.2, -0.1,
       -0.3, 0.0, 1.0, 0.4;
  const double dc = -(C.row(0) * A.partialPivLu().solve(B))(0, 0);
  C.row(0) /= dc;
  return StateSpace<double>(A, B, C, MatrixXd::Zero(2, 1));
}

// Classical RK4 with the input evaluated at the stage times (fine step).
MatrixXd rk4_response(const StateSpace<double>& sys, const std::function<double(double)>& r, double t_end,
                      double h, int every) {
  const long steps = std::lround(t_end / h);
  MatrixXd out(2, steps / every + 1);
  VectorXd x = VectorXd::Zero(sys.states());
  auto f = [&](double t, const VectorXd& xx) { return VectorXd(sys.A * xx + sys.B * r(t)); };
  for (long k = 0; k <= steps; ++k) {
    if (k % every == 0) out.col(k / every) = sys.C * x;
    const double t = k * h;
    const VectorXd k1 = f(t, x), k2 = f(t + h / 2, x + h / 2 * k1), k3 = f(t + h / 2, x + h / 2 * k2),
                   k4 = f(t + h, x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return out;
}

// The section V closed loop: plant (36) with state feedback + error integrator.
StateSpace<double> paper_loop() {
  VectorXd num(5), den(7);
  num << -0.295, 0, 98.736, 0, 3331956.636;
  den << 1, 0, 19015.243, 0, 25179356.808, 0, 0;
  const auto plant = flexinv::lti::to_state_space(flexinv::lti::TransferFunction<double>::from_coefficients(num, den));
  using C = std::complex<double>;
  flexinv::CVector<double> poles(7);
  poles << C(-573.2), C(-3.435, 60), C(-3.435, -60), C(-3.445, 3.456), C(-3.445, -3.456), C(-0.5858), C(-1);
  return flexinv::lti::servo_design(plant, poles).closed_loop;
}

}  // namespace

TEST_CASE("design-matrix columns equal an independent fine-step RK4 simulation") {
  const auto sys = small_loop();
  for (int ell : {20, 23}) {  // knot spacing 400/17 samples (fine grid q = 17) and exactly 20 samples
    PseudoSettings<double> s;
    s.control_points = ell;
    s.degree = 3;
    s.transient_time = 4.0;
    s.sample_step = 0.01;
    s.q1 = 2.0;
    s.q2 = 0.5;
    const PseudoInverter<double> inv(sys, s);
    const MatrixXd& D = inv.design_matrix(Approach::constrained);
    const long m = inv.sample_times().size();
    REQUIRE(D.rows() == 2 * m);
    REQUIRE(D.cols() == 2 * ell);
    const double w1 = std::sqrt(2.0 * 0.01), w2 = std::sqrt(0.5 * 0.01);
    for (int i : {0, 1, 2, 5, ell / 2, ell - 3, ell - 1}) {
      const auto& basis = inv.basis();
      const MatrixXd ref = rk4_response(sys, [&](double t) { return basis.value(i, t); }, 4.0, 1e-4, 100);
      CAPTURE(ell, i);
      const double scale_y = ref.row(0).cwiseAbs().maxCoeff(), scale_u = ref.row(1).cwiseAbs().maxCoeff();
      for (long k = 0; k < m; ++k) {
        CHECK(std::abs(D(k, i) / w1 - ref(0, k)) <= 1e-9 * scale_y);
        CHECK(std::abs(D(m + k, i) / w2 - ref(1, k)) <= 1e-9 * scale_u);
        // the û block is -B_i(t_k) (eq. (33))
        CHECK(D(m + k, ell + i) / w2 == Approx(-basis.value(i, inv.sample_times()(k))).margin(1e-15));
      }
    }
    // Gram matrix formed by blocks equals DᵀD
    const MatrixXd G = D.transpose() * D;
    CHECK((inv.gram(Approach::constrained) - G).cwiseAbs().maxCoeff() <= 1e-12 * G.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("structured products D f, D^T v and the Gram matrices equal the dense design matrix") {
  // The solver never forms D: its products run forward / adjoint recursions
  // through the tails and the Gram matrix comes from Gramian recursions. The
  // dense D (columns checked against RK4 above) is the reference. Cases: knot
  // spacing a non-integer number of samples, an integer one, barely more than
  // one sample, degrees 1, 2, 5, and few control points (long free tails, gaps
  // of many samples between tail starts).
  const auto sys = small_loop();
  flexinv::testing::Rng rng(flexinv::testing::seed() + 5);
  struct Case { int ell, degree; double tt; };
  for (const Case c : {Case{20, 3, 4.0}, Case{23, 3, 4.0}, Case{300, 3, 4.0}, Case{380, 2, 4.0}, Case{17, 1, 4.0},
                       Case{31, 5, 4.0}, Case{7, 3, 6.0}, Case{4, 3, 3.0}}) {
    PseudoSettings<double> s;
    s.control_points = c.ell;
    s.degree = c.degree;
    s.transient_time = c.tt;
    s.sample_step = 0.01;
    s.q1 = 2.0;
    s.q2 = 0.5;
    s.pin_final = false;
    CAPTURE(c.ell, c.degree, c.tt);
    const PseudoInverter<double> inv(sys, s);
    for (Approach a : {Approach::unconstrained, Approach::constrained}) {
      const MatrixXd D = inv.design_matrix(a);
      VectorXd f(D.cols()), v(D.rows());
      for (long i = 0; i < f.size(); ++i) f(i) = flexinv::testing::uniform(rng, -1, 1);
      for (long i = 0; i < v.size(); ++i) v(i) = flexinv::testing::uniform(rng, -1, 1);
      const VectorXd Df = D * f, Dtv = D.transpose() * v;
      CHECK((inv.design_apply(a, f) - Df).cwiseAbs().maxCoeff() <= 1e-12 * (1 + Df.cwiseAbs().maxCoeff()));
      CHECK((inv.design_apply_transpose(a, v) - Dtv).cwiseAbs().maxCoeff() <= 1e-12 * (1 + Dtv.cwiseAbs().maxCoeff()));
      const MatrixXd G = D.transpose() * D;
      CHECK((inv.gram(a) - G).cwiseAbs().maxCoeff() <= 1e-12 * G.cwiseAbs().maxCoeff());
    }
  }
}

TEST_CASE("UA reproduces a planted output the closed loop can reach exactly (eq. (6))") {
  const auto sys = small_loop();
  PseudoSettings<double> s;
  s.control_points = 25;
  s.transient_time = 6.0;
  s.sample_step = 0.01;
  const PseudoInverter<double> inv(sys, s);
  // planted reference: random control points ending at r~ = 1
  flexinv::testing::Rng rng(flexinv::testing::seed());
  VectorXd c(25);
  for (int i = 0; i < 25; ++i) c(i) = flexinv::testing::uniform(rng, -1, 2);
  c(24) = 1.0;
  flexinv::inversion::PseudoSolution<double> planted;
  planted.c_r = c;
  planted.r_t = flexinv::traj::BSpline<double>::scalar(inv.basis(), c);
  planted.r_ss = 1.0;
  const auto tr = flexinv::inversion::simulate(sys, planted, inv.sample_times());
  const VectorXd& times = inv.sample_times();
  auto y_d = [&](double t) {
    const long k = std::lround(t / 0.01);
    REQUIRE(std::abs(times(k) - t) < 1e-12);
    return tr.y(k);
  };
  const auto sol = inv.solve(Approach::unconstrained, y_d, 1.0, 5.0);  // pinned r~ = c(24) = 1
  CHECK(sol.tracking_cost <= 1e-20);
  CHECK((sol.c_r - c).cwiseAbs().maxCoeff() <= 1e-6);
}

TEST_CASE("CA on Jetto, Orsini & Romagnoli section V: û in the box, u close to it, UA violates") {
  const auto sys = paper_loop();
  PseudoSettings<double> s;  // defaults: l = 120, d = 3, t_t = 15, t_s' = 0.01, Q1 = Q2 = 1
  s.u_min = -4;
  s.u_max = 4;
  const PseudoInverter<double> inv(sys, s);
  CHECK(inv.dc_gain_y() == Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(inv.dc_gain_u()) < 1e-9);
  const flexinv::traj::SCurve<double> yd(0.0, 0.3, 0.0, 1.0);
  auto f = [&](double t) { return yd(t); };
  const auto ca = inv.solve(Approach::constrained, f, 1.0, 0.3);
  const auto ua = inv.solve(Approach::unconstrained, f, 1.0, 0.3);
  CHECK(ca.box.status == flexinv::opt::BoxLsqStatus::optimal);
  CHECK(ca.box.kkt_residual <= 1e-10 * ca.box.kkt_scale);
  // control points of û inside the box always (eq. (35))
  CHECK(ca.c_u.maxCoeff() <= 4.0);
  CHECK(ca.c_u.minCoeff() >= -4.0);
  // exact simulation on a grid 10x finer than t_s'
  const VectorXd t = VectorXd::LinSpaced(15001, 0.0, 15.0);
  const auto tr_ca = flexinv::inversion::simulate(sys, ca, t);
  const auto tr_ua = flexinv::inversion::simulate(sys, ua, t);
  CHECK(tr_ca.u_hat.cwiseAbs().maxCoeff() <= 4.0 + 1e-12);  // convex hull: û inside the box everywhere
  const double max_u_ca = tr_ca.u.cwiseAbs().maxCoeff(), max_u_ua = tr_ua.u.cwiseAbs().maxCoeff();
  CAPTURE(max_u_ca, max_u_ua);
  CHECK(max_u_ua > 4.0);          // UA violates |u| <= 4
  CHECK(max_u_ca < 1.06 * 4.0);   // with Q2 = 1 CA's u overshoots the bound by ~5 % (docs)
  CHECK(ua.tracking_cost < ca.tracking_cost);  // UA tracks better
  // both settle to 1 within [0, 6] (2 % band)
  for (long k = 6000; k < t.size(); ++k) {
    CHECK(std::abs(tr_ca.y(k) - 1.0) <= 0.02);
    CHECK(std::abs(tr_ua.y(k) - 1.0) <= 0.02);
  }
  // the same optimum from the plain active-set method (no primal-dual first guess)
  PseudoSettings<double> no_guess = s;
  no_guess.box.pdas_iterations = 0;
  const auto ca0 = PseudoInverter<double>(sys, no_guess).solve(Approach::constrained, f, 1.0, 0.3);
  CHECK(ca0.box.guess_iterations == 0);
  CHECK(ca0.box.status == flexinv::opt::BoxLsqStatus::optimal);
  CHECK((ca0.box.x - ca.box.x).cwiseAbs().maxCoeff() <= 1e-9 * ca.box.x.cwiseAbs().maxCoeff());
  // a heavier Q2 pulls u onto û: within 1 % of the bound
  s.q2 = 1e4;
  const PseudoInverter<double> heavy(sys, s);
  const auto ca2 = heavy.solve(Approach::constrained, f, 1.0, 0.3);
  const auto tr2 = flexinv::inversion::simulate(sys, ca2, t);
  CAPTURE(tr2.u.cwiseAbs().maxCoeff());
  CHECK(tr2.u.cwiseAbs().maxCoeff() <= 1.01 * 4.0);
}

TEST_CASE("clear errors: A1, A2, t_t <= t_s, too few control points, infeasible steady state") {
  const auto sys = small_loop();
  PseudoSettings<double> s;
  s.control_points = 12;
  s.transient_time = 3.0;
  // A1: unstable closed loop
  MatrixXd A = sys.A;
  A(0, 0) = 0.5;
  CHECK_THROWS_AS(PseudoInverter<double>(StateSpace<double>(A, sys.B, sys.C, sys.D), s), flexinv::NotApplicable);
  // A2: W_ry(0) = 0 (output row orthogonal to the DC direction)
  const VectorXd dcdir = sys.A.partialPivLu().solve(sys.B.col(0));
  MatrixXd C = sys.C;
  C.row(0) -= (C.row(0).dot(dcdir) / dcdir.squaredNorm()) * dcdir.transpose();
  CHECK_THROWS_AS(PseudoInverter<double>(StateSpace<double>(sys.A, sys.B, C, sys.D), s), flexinv::NotApplicable);
  // too few control points for the degree
  PseudoSettings<double> few = s;
  few.control_points = 4;
  few.degree = 3;
  CHECK_THROWS_AS(PseudoInverter<double>(sys, few), flexinv::InvalidArgument);
  // t_t / t_s' not an integer
  PseudoSettings<double> odd = s;
  odd.sample_step = 0.007;
  CHECK_THROWS_AS(PseudoInverter<double>(sys, odd), flexinv::InvalidArgument);
  // t_t not larger than t_s
  const PseudoInverter<double> inv(sys, s);
  auto step = [](double) { return 1.0; };
  CHECK_THROWS_AS(inv.solve(Approach::constrained, step, 1.0, 3.0), flexinv::InvalidArgument);
  // steady state outside the bounds: u~ = W_ru(0) y~_d (eq. (21))
  PseudoSettings<double> tight = s;
  const double wru0 = inv.dc_gain_u();
  REQUIRE(std::abs(wru0) > 1e-3);
  tight.u_min = -0.5 * std::abs(wru0);
  tight.u_max = 0.5 * std::abs(wru0);
  const PseudoInverter<double> inv2(sys, tight);
  CHECK_THROWS_AS(inv2.solve(Approach::constrained, step, 1.0, 0.5), flexinv::Infeasible);
  CHECK_NOTHROW(inv2.solve(Approach::constrained, step, 0.4, 0.5));
  // wrong shapes
  CHECK_THROWS_AS(PseudoInverter<double>(StateSpace<double>(sys.A, sys.B, sys.C.topRows(1), MatrixXd::Zero(1, 1)), s),
                  flexinv::DimensionError);
}

TEST_CASE("set-point switching (Remark 1): each transition starts from the state the last one left") {
  const auto sys = small_loop();
  PseudoSettings<double> s;
  s.control_points = 30;
  s.transient_time = 6.0;
  s.u_min = -3;
  s.u_max = 3;
  const PseudoInverter<double> inv(sys, s);
  const std::vector<double> times = {0.0, 7.0, 14.5}, values = {1.0, -0.5, 0.25};
  const auto segs = flexinv::inversion::switch_setpoints(inv, Approach::constrained, times, values, 0.0, 1.0);
  REQUIRE(segs.size() == 3);
  for (size_t h = 0; h < segs.size(); ++h) {
    CAPTURE(h);
    CHECK(segs[h].compute_time_s > 0);
    CHECK(segs[h].solution.c_u.cwiseAbs().maxCoeff() <= 3.0);
    // simulate the segment from its start state: it ends at its set-point
    VectorXd grid(2);
    grid << s.transient_time, (h + 1 < times.size() ? times[h + 1] - times[h] : s.transient_time);
    const auto tr = flexinv::inversion::simulate(sys, segs[h].solution, grid, segs[h].x_start);
    CHECK(std::abs(tr.y(1) - values[h]) <= 0.01 * std::abs(values[h] - segs[h].from));
    if (h + 1 < times.size()) CHECK((tr.x_end - segs[h + 1].x_start).norm() <= 1e-12 * (1 + tr.x_end.norm()));
  }
  CHECK_THROWS_AS(flexinv::inversion::switch_setpoints(inv, Approach::constrained, {0.0, 5.0}, {1.0, 0.0}, 0.0, 1.0),
                  flexinv::InvalidArgument);
}
