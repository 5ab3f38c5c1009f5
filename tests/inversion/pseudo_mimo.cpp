// MIMO B-spline pseudo-inversion (Jetto, Orsini & Romagnoli, eqs. (28)–(35)
// with q references and p efforts): design-matrix columns against the exact
// LTI response of each basis function, the structured products and Gram matrix
// against the dense D, UA recovering a planted reachable output of a coupled
// 2-input 2-output loop (checked by forward simulation), CA with a different
// box per channel (KKT on the dense D, bounds by simulation, EffortBound::samples
// with its own optimality conditions), a decoupled loop reproducing two SISO
// PseudoInverter solutions, and the errors on wrong sizes.
#include <catch2/catch.hpp>

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/pseudo_mimo.hpp"
#include "flexinv/traj/scurve.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <string>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::inversion::Approach;
using flexinv::inversion::EffortBound;
using flexinv::inversion::MimoPseudoInverter;
using flexinv::inversion::MimoPseudoSettings;
using flexinv::inversion::MimoPseudoSolution;
using flexinv::inversion::PseudoInverter;
using flexinv::inversion::PseudoSettings;
using flexinv::inversion::PseudoStatus;
using flexinv::lti::StateSpace;

namespace {

// A coupled, stable 2-input 2-output plant with distinct dynamics per channel
// (a pair at 4 rad/s, ζ = 0.1, mostly on input 1 / output 1; a real pole at
// −0.8 and a pair at 9 rad/s, ζ = 0.05, mostly on input 2 / output 2; every
// input reaches every output), under integral control ξ̇ = r − y,
// u = K_i ξ − K_x x_p with K_i = k G(0)⁻¹ and a little velocity feedback.
// Outputs: y1, y2, u1, u2. W_ry(0) = I (internal model of constants).
// The plant's numbers; the defaults are the fixed loop, random_plant draws a family around it.
struct PlantParams {
  double w1 = 4, z1 = 0.1, p2 = 0.8, w2 = 9, z2 = 0.05, coupling = 1.0, k = 0.4;
};

StateSpace<double> coupled_loop(const PlantParams& pp = {}) {
  const double cpl = pp.coupling;
  MatrixXd Ap = MatrixXd::Zero(5, 5);
  Ap.block(0, 0, 2, 2) << 0, 1, -pp.w1 * pp.w1, -2 * pp.z1 * pp.w1;
  Ap(2, 2) = -pp.p2;
  Ap.block(3, 3, 2, 2) << 0, 1, -pp.w2 * pp.w2, -2 * pp.z2 * pp.w2;
  MatrixXd Bp(5, 2);
  Bp << 0, 0,
        1, 0.3 * cpl,
        0.2 * cpl, 1,
        0, 0,
        0.5 * cpl, 1;
  MatrixXd Cp(2, 5);
  Cp << pp.w1 * pp.w1, 0, 0.3 * cpl, 0.1 * pp.w2 * pp.w2 * cpl, 0,
        2 * cpl, 0, pp.p2, 0.5 * pp.w2 * pp.w2, 0;
  const MatrixXd G0 = -Cp * Ap.partialPivLu().solve(Bp);
  const MatrixXd Ki = pp.k * G0.inverse();
  MatrixXd Kx = MatrixXd::Zero(2, 5);
  Kx(0, 1) = 0.6;  // velocity damping of the first pair through u1
  Kx(1, 4) = 0.4;  // and of the second pair through u2
  MatrixXd A = MatrixXd::Zero(7, 7);
  A.topLeftCorner(5, 5) = Ap - Bp * Kx;
  A.topRightCorner(5, 2) = Bp * Ki;
  A.bottomLeftCorner(2, 5) = -Cp;
  MatrixXd B = MatrixXd::Zero(7, 2);
  B.bottomRows(2).setIdentity();
  MatrixXd C = MatrixXd::Zero(4, 7);
  C.topLeftCorner(2, 5) = Cp;
  C.bottomLeftCorner(2, 5) = -Kx;
  C.bottomRightCorner(2, 2) = Ki;
  return StateSpace<double>(A, B, C, MatrixXd::Zero(4, 2));
}

// A random member of the family, redrawn until the loop is asymptotically stable
// with a slowest time constant below 4 s (so t_t = 12 s covers 3 of them).
StateSpace<double> random_coupled_loop(flexinv::testing::Rng& rng) {
  using flexinv::testing::uniform;
  for (;;) {
    PlantParams pp;
    pp.w1 = uniform(rng, 2.5, 6);
    pp.z1 = uniform(rng, 0.03, 0.2);
    pp.p2 = uniform(rng, 0.5, 1.5);
    pp.w2 = uniform(rng, 7, 12);
    pp.z2 = uniform(rng, 0.02, 0.1);
    pp.coupling = uniform(rng, 0.3, 1.2);
    pp.k = uniform(rng, 0.25, 0.6);
    auto sys = coupled_loop(pp);
    const double abscissa = Eigen::EigenSolver<MatrixXd>(sys.A, false).eigenvalues().real().maxCoeff();
    if (abscissa < -0.25) return sys;
  }
}

MimoPseudoSettings<double> coupled_settings() {
  MimoPseudoSettings<double> s;
  s.control_points = 50;
  s.transient_time = 24.0;
  s.sample_step = 0.02;
  return s;
}

// Two SISO loops (outputs y, u each) side by side: inputs r1, r2; outputs y1, y2, u1, u2.
StateSpace<double> side_by_side(const StateSpace<double>& a, const StateSpace<double>& b) {
  const long na = a.states(), nb = b.states();
  MatrixXd A = MatrixXd::Zero(na + nb, na + nb), B = MatrixXd::Zero(na + nb, 2), C = MatrixXd::Zero(4, na + nb);
  A.topLeftCorner(na, na) = a.A;
  A.bottomRightCorner(nb, nb) = b.A;
  B.block(0, 0, na, 1) = a.B;
  B.block(na, 1, nb, 1) = b.B;
  C.block(0, 0, 1, na) = a.C.row(0);
  C.block(1, na, 1, nb) = b.C.row(0);
  C.block(2, 0, 1, na) = a.C.row(1);
  C.block(3, na, 1, nb) = b.C.row(1);
  return StateSpace<double>(A, B, C, MatrixXd::Zero(4, 2));
}

// SISO loops with W_ry(0) = 1: a slow mode, a lightly damped pair (as in tests/inversion/pseudo.cpp),
// and a second one with different dynamics.
StateSpace<double> siso_loop(int which) {
  MatrixXd A(4, 4), B(4, 1), C(2, 4);
  if (which == 0) {
    A << -1.0, 0.3, 0.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, 0.0, -0.4, 9.0, 0.0, 0.0, -9.0, -0.4;
    B << 0.2, 1.0, 0.0, 1.0;
    C << 1.0, 0.5, 0.2, -0.1, -0.3, 0.0, 1.0, 0.4;
  } else {
    A << -0.6, 1.0, 0.0, 0.0, -4.0, -0.6, 0.5, 0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0, 2.0, -1.5;
    B << 0.0, 1.0, 1.0, 0.3;
    C << 2.0, 0.1, 0.0, 0.4, 0.5, -0.2, 1.5, 0.0;
  }
  const double dc = -(C.row(0) * A.partialPivLu().solve(B))(0, 0);
  C.row(0) /= dc;
  return StateSpace<double>(A, B, C, MatrixXd::Zero(2, 1));
}

// KKT conditions of min ‖D f − b‖² under the box [lo, hi] (pinned entries skipped),
// from the dense D (whose columns are checked against the exact LTI response).
double box_kkt_violation(const MatrixXd& D, const VectorXd& b, const VectorXd& f, const VectorXd& lo,
                         const VectorXd& hi) {
  const VectorXd w = D.transpose() * (b - D * f);
  double v = 0;
  for (long j = 0; j < f.size(); ++j) {
    if (lo(j) == hi(j)) continue;
    if (f(j) <= lo(j)) v = std::max(v, w(j));
    else if (f(j) >= hi(j)) v = std::max(v, -w(j));
    else v = std::max(v, std::abs(w(j)));
  }
  return v;
}

// Two S-curve transitions: y1 0 → 1, y2 0 → −0.5, both over [0, ts].
struct Targets {
  flexinv::traj::SCurve<double> a, b;
  VectorXd final_value;
  explicit Targets(double ts) : a(0.0, ts, 0.0, 1.0), b(0.0, ts, 0.0, -0.5), final_value(2) { final_value << 1.0, -0.5; }
  VectorXd operator()(double t) const {
    VectorXd v(2);
    v << a(t), b(t);
    return v;
  }
};

}  // namespace

TEST_CASE("MIMO design-matrix columns equal the exact LTI response of each basis function on each channel") {
  // Column (j, i) of D is w1 y / w2 u of the closed loop driven by r_j = B_i (the
  // other channel at 0): simulated by lti::ForcedResponder on the spline's
  // piecewise polynomial, a path that shares nothing with the structured build.
  const auto sys = coupled_loop();
  const auto s = coupled_settings();
  const MimoPseudoInverter<double> inv(sys, s);
  REQUIRE(inv.references() == 2);
  REQUIRE(inv.efforts() == 2);
  const MatrixXd D = inv.design_matrix(Approach::constrained);
  const long ell = s.control_points, m = inv.sample_times().size();
  const double w1 = std::sqrt(s.q1 * s.sample_step), w2 = std::sqrt(s.q2 * s.sample_step);
  double worst = 0;
  for (int ch = 0; ch < 2; ++ch)
    for (int i : {0, 1, 2, 3, 7, 24, 25, 46, 48, 49}) {
      MimoPseudoSolution<double> unit;
      unit.c_r = MatrixXd::Zero(ell, 2);
      unit.c_r(i, ch) = 1.0;
      unit.r_t = flexinv::traj::BSpline<double>(inv.basis(), unit.c_r.transpose());
      unit.r_ss = VectorXd::Zero(2);
      const auto tr = flexinv::inversion::simulate(sys, unit, inv.sample_times());
      const long col = ch * ell + i;
      for (int o = 0; o < 2; ++o) {
        const VectorXd dy = D.col(col).segment(o * m, m) / w1 - tr.y.col(o);
        const VectorXd du = D.col(col).segment((2 + o) * m, m) / w2 - tr.u.col(o);
        worst = std::max({worst, dy.cwiseAbs().maxCoeff() / (1 + tr.y.col(o).cwiseAbs().maxCoeff()),
                          du.cwiseAbs().maxCoeff() / (1 + tr.u.col(o).cwiseAbs().maxCoeff())});
      }
    }
  CAPTURE(worst);
  CHECK(worst <= 1e-11);
}

TEST_CASE("MIMO structured products D f, D^T v and the Gram matrix equal the dense design matrix") {
  flexinv::testing::Rng rng(flexinv::testing::seed() + 31);
  // the coupled loop, and three reference channels / two efforts (the coupled loop
  // with a third reference added to the integrators through a random column)
  const auto two = coupled_loop();
  MatrixXd B3 = MatrixXd::Zero(8, 3), A3 = MatrixXd::Zero(8, 8), C3 = MatrixXd::Zero(5, 8);
  A3.topLeftCorner(7, 7) = two.A;
  A3(7, 7) = -1.3;
  A3(0, 7) = 0.4;
  B3.topLeftCorner(7, 2) = two.B;
  B3(7, 2) = 1.0;
  B3(2, 2) = 0.3;
  C3.topLeftCorner(2, 7) = two.C.topRows(2);
  C3(2, 7) = 1.0;
  C3(2, 1) = 0.2;
  C3.block(3, 0, 2, 7) = two.C.bottomRows(2);
  const StateSpace<double> three(A3, B3, C3, MatrixXd::Zero(5, 3));
  struct Case { const StateSpace<double>* sys; int ell, degree; double tt; };
  for (const Case c : {Case{&two, 50, 3, 24.0}, Case{&two, 23, 2, 6.0}, Case{&two, 7, 3, 6.0}, Case{&three, 31, 5, 8.0}}) {
    MimoPseudoSettings<double> s;
    s.control_points = c.ell;
    s.degree = c.degree;
    s.transient_time = c.tt;
    s.sample_step = 0.02;
    s.q1 = 2.0;
    s.q2 = 0.5;
    s.pin_final = false;
    CAPTURE(c.ell, c.degree, c.tt, c.sys->inputs());
    const MimoPseudoInverter<double> inv(*c.sys, s);
    for (Approach a : {Approach::unconstrained, Approach::constrained}) {
      const MatrixXd D = inv.design_matrix(a);
      REQUIRE(D.cols() == inv.unknowns(a));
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

TEST_CASE("MIMO UA reproduces a planted output of the coupled 2x2 loop, checked by forward simulation") {
  // The reachable target: the exact response to random control points on both
  // channels ending at r~. UA must find it (tracking cost at rounding level, as the
  // SISO planted test), and the exact simulation of the computed r(t) must follow it.
  const auto sys = coupled_loop();
  auto s = coupled_settings();
  s.control_points = 30;
  const MimoPseudoInverter<double> inv(sys, s);
  flexinv::testing::Rng rng(flexinv::testing::seed() + 3);
  const int cases = flexinv::testing::count(3);
  for (int c = 0; c < cases; ++c) {
    MatrixXd cr(30, 2);
    for (long i = 0; i < cr.size(); ++i) cr.data()[i] = flexinv::testing::uniform(rng, -1, 2);
    VectorXd rss(2);
    rss << flexinv::testing::uniform(rng, 0.5, 1.5), flexinv::testing::uniform(rng, -1.0, -0.2);
    cr.row(29) = rss.transpose();
    MimoPseudoSolution<double> planted;
    planted.c_r = cr;
    planted.r_t = flexinv::traj::BSpline<double>(inv.basis(), cr.transpose());
    planted.r_ss = rss;
    const auto tr = flexinv::inversion::simulate(sys, planted, inv.sample_times());
    const VectorXd& times = inv.sample_times();
    auto y_d = [&](double t) {
      const long k = std::lround(t / s.sample_step);
      REQUIRE(std::abs(times(k) - t) < 1e-12);
      return VectorXd(tr.y.row(k).transpose());
    };
    // y~_d = W_ry(0) r~ = r~ (integral action): the pinned last points are the planted ones
    const auto sol = inv.solve(Approach::unconstrained, y_d, rss, 20.0);
    CAPTURE(c, sol.tracking_cost, sol.box.kkt_residual);
    REQUIRE(sol.ok());
    CHECK(sol.tracking_cost <= 1e-20);
    CHECK((sol.c_r - cr).cwiseAbs().maxCoeff() <= 1e-6);
    const auto back = flexinv::inversion::simulate(sys, sol, times);
    const double err = (back.y - tr.y).cwiseAbs().maxCoeff();
    CAPTURE(err);
    CHECK(err <= 1e-9);
  }
}

TEST_CASE("MIMO CA on the coupled 2x2 loop: a box per channel, KKT on the dense D, bounds by simulation") {
  const auto sys = coupled_loop();
  auto s = coupled_settings();
  s.control_points = 60;  // knots 0.21 s apart over t_t = 12 s (5 slowest time constants)
  s.transient_time = 12.0;
  const Targets yd(1.0);
  auto f = [&](double t) { return yd(t); };
  // the unconstrained effort peaks (UA), then boxes that cut half of each channel's excursion beyond
  // its steady state (different per channel)
  const MimoPseudoInverter<double> free_inv(sys, s);
  const auto ua = free_inv.solve(Approach::unconstrained, f, yd.final_value, 1.0);
  REQUIRE(ua.ok());
  const VectorXd t = VectorXd::LinSpaced(4801, 0.0, 24.0);  // 5 ms grid over twice t_t
  const auto tr_ua = flexinv::inversion::simulate(sys, ua, t);
  VectorXd peak(2);
  for (int c = 0; c < 2; ++c) peak(c) = tr_ua.u.col(c).cwiseAbs().maxCoeff();
  CAPTURE(peak.transpose(), ua.u_ss.transpose());
  s.u_max.resize(2);
  for (int c = 0; c < 2; ++c) {
    REQUIRE(peak(c) > std::abs(ua.u_ss(c)) + 0.05);
    s.u_max(c) = std::abs(ua.u_ss(c)) + 0.5 * (peak(c) - std::abs(ua.u_ss(c)));
  }
  s.u_min = -s.u_max;
  REQUIRE(std::abs(s.u_max(0) - s.u_max(1)) > 0.05 * s.u_max.maxCoeff());  // the two boxes differ
  const MimoPseudoInverter<double> inv(sys, s);
  const auto ca = inv.solve(Approach::constrained, f, yd.final_value, 1.0);
  CAPTURE(ca.message, ca.box.iterations, ca.box.kkt_residual);
  REQUIRE(ca.ok());
  // optimality through the dense D (not the structured Schur path)
  const long ell = s.control_points, L = 4 * ell;
  const MatrixXd D = inv.design_matrix(Approach::constrained);
  const VectorXd b = inv.rhs(Approach::constrained, f);
  VectorXd lo = VectorXd::Constant(L, -1e300), hi = VectorXd::Constant(L, 1e300);
  for (int c = 0; c < 2; ++c) {
    lo.segment((2 + c) * ell, ell).setConstant(s.u_min(c));
    hi.segment((2 + c) * ell, ell).setConstant(s.u_max(c));
    lo(c * ell + ell - 1) = hi(c * ell + ell - 1) = ca.r_ss(c);
    lo((2 + c) * ell + ell - 1) = hi((2 + c) * ell + ell - 1) = ca.u_ss(c);
  }
  const double kkt = box_kkt_violation(D, b, ca.box.x, lo, hi);
  CAPTURE(kkt);
  CHECK(kkt <= 1e-9 * (D.transpose() * b).cwiseAbs().maxCoeff());
  // both boxes matter: some control points of each channel sit on a bound
  for (int c = 0; c < 2; ++c) {
    CHECK(ca.c_u.col(c).maxCoeff() <= s.u_max(c));
    CHECK(ca.c_u.col(c).minCoeff() >= s.u_min(c));
    CHECK(ca.c_u.col(c).cwiseAbs().maxCoeff() >= s.u_max(c) * (1 - 1e-12));
  }
  // forward simulation (exact, independent of D): û in its box everywhere (convex hull),
  // the reported u figures equal the simulated u at the samples, the outputs settle
  const auto tr = flexinv::inversion::simulate(sys, ca, t);
  for (int c = 0; c < 2; ++c) {
    CHECK(tr.u_hat.col(c).cwiseAbs().maxCoeff() <= s.u_max(c) + 1e-12);
    double max_uk = 0;
    for (long k = 0; k < 601 * 4; k += 4) max_uk = std::max(max_uk, std::abs(tr.u(k, c)));
    CHECK(std::abs(ca.max_abs_u(c) - max_uk) <= 1e-9 * max_uk);
    CHECK(std::abs(ca.u_violation(c) - std::max(0.0, max_uk - s.u_max(c))) <= 1e-9 * max_uk);
  }
  for (long k = 10 * 200; k < t.size(); ++k) {  // after 10 s, both outputs within 2 % of their targets
    CHECK(std::abs(tr.y(k, 0) - 1.0) <= 0.02);
    CHECK(std::abs(tr.y(k, 1) + 0.5) <= 0.01);
  }
  // the tracking error the constrained solve pays (figures for the docs)
  double rms = 0;
  for (long k = 0; k < 601 * 4; k += 4) rms += (tr.y.row(k).transpose() - yd(t(k))).squaredNorm();
  rms = std::sqrt(rms / 601);
  CAPTURE(rms, ca.tracking_cost, ua.tracking_cost, ca.u_violation.transpose(), ca.max_abs_u.transpose());
  CHECK(ca.tracking_cost >= ua.tracking_cost);
  WARN("MIMO CA: rms tracking error " << rms << ", tracking cost " << ca.tracking_cost << " (UA " << ua.tracking_cost
       << "), max|u| " << ca.max_abs_u.transpose() << " against " << s.u_max.transpose() << ", u violation "
       << ca.u_violation.transpose() << ", box iterations " << ca.box.iterations << ", UA peaks " << peak.transpose());

  // EffortBound::samples: the actual inputs u_i(t_k) in their boxes at every sample
  auto ss = s;
  ss.effort_bound = EffortBound::samples;
  const MimoPseudoInverter<double> sinv(sys, ss);
  const auto cs = sinv.solve(Approach::constrained, f, yd.final_value, 1.0);
  CAPTURE(cs.ineq.iterations, cs.ineq.message, cs.ineq.stationarity);
  REQUIRE(cs.ineq.status == flexinv::opt::LinearIneqStatus::optimal);
  const auto trs = flexinv::inversion::simulate(sys, cs, t);
  const long m = inv.sample_times().size();
  for (int c = 0; c < 2; ++c) {
    double max_uk = 0;
    for (long k = 0; k < m * 4; k += 4) max_uk = std::max(max_uk, std::abs(trs.u(k, c)));
    CAPTURE(c, max_uk);
    CHECK(max_uk <= s.u_max(c) + 1e-9);
    CHECK(max_uk >= s.u_max(c) - 1e-9);  // active on each channel (the paper's formulation leaves the box)
    CHECK(cs.u_violation(c) <= 1e-9);
    CHECK(trs.u_hat.col(c).cwiseAbs().maxCoeff() <= s.u_max(c) + 1e-12);
  }
  WARN("MIMO samples: tracking cost " << cs.tracking_cost << ", lsq_linear_ineq iterations " << cs.ineq.iterations
       << ", paper formulation's u violation " << ca.u_violation.transpose());
  // optimality of the samples problem from the dense D and dense rows of R_u:
  // stationarity of the Lagrangian with λ >= 0 on the active rows
  const MatrixXd Ds = sinv.design_matrix(Approach::constrained);
  const VectorXd bs = sinv.rhs(Approach::constrained, f);
  VectorXd grad = Ds.transpose() * (Ds * cs.box.x - bs);
  const long Lq = 2 * ell;
  // û rows: the free û unknowns with finite bounds, in order (each channel's last one is pinned)
  std::vector<long> uhat_unknowns;
  for (long j = Lq; j < L; ++j)
    if ((j - Lq) % ell != ell - 1) uhat_unknowns.push_back(j);
  for (size_t j = 0; j < cs.ineq.active.size(); ++j) {
    const long k = cs.ineq.active[j];
    const double lam = cs.ineq.multipliers(static_cast<long>(j)), sig = cs.ineq.active_side[j] < 0 ? 1.0 : -1.0;
    CHECK(lam >= 0);
    if (k < 2 * m) {
      const int c = static_cast<int>(k / m);
      const VectorXd row = Ds.row((2 + c) * m + k % m).head(Lq).transpose() / std::sqrt(ss.q2 * ss.sample_step);
      const double uk = row.dot(cs.box.x.head(Lq));
      CHECK(std::abs(uk - (sig > 0 ? ss.u_min(c) : ss.u_max(c))) <= 1e-9);
      grad.head(Lq) -= lam * sig * row;
    } else {
      grad(uhat_unknowns[static_cast<size_t>(k - 2 * m)]) -= lam * sig;
    }
  }
  for (int c = 0; c < 4; ++c) grad(c * ell + ell - 1) = 0;  // pinned unknowns carry no condition
  CAPTURE(grad.cwiseAbs().maxCoeff());
  CHECK(grad.cwiseAbs().maxCoeff() <= 1e-8 * (Ds.transpose() * bs).cwiseAbs().maxCoeff());
  CHECK(cs.tracking_cost >= ca.tracking_cost * (1 - 1e-12));
}

TEST_CASE("MIMO on random coupled 2x2 loops: UA planted by forward simulation, CA boxes by KKT and simulation") {
  flexinv::testing::Rng rng(flexinv::testing::seed() + 47);
  const int cases = flexinv::testing::count(4);
  double worst_track = 0, worst_kkt = 0;
  for (int c = 0; c < cases; ++c) {
    const auto sys = random_coupled_loop(rng);
    MimoPseudoSettings<double> s;
    s.control_points = 30 + 5 * c;
    s.transient_time = 12.0;
    s.sample_step = 0.02;
    s.q2 = flexinv::testing::uniform(rng, 0.5, 4);
    const MimoPseudoInverter<double> inv(sys, s);
    const long ell = s.control_points;
    // UA: a planted reachable output (random control points, r~ pinned) is recovered
    MatrixXd cr(ell, 2);
    for (long i = 0; i < cr.size(); ++i) cr.data()[i] = flexinv::testing::uniform(rng, -1, 1);
    MimoPseudoSolution<double> planted;
    planted.c_r = cr;
    planted.r_t = flexinv::traj::BSpline<double>(inv.basis(), cr.transpose());
    planted.r_ss = cr.row(ell - 1).transpose();
    const auto tr = flexinv::inversion::simulate(sys, planted, inv.sample_times());
    auto y_d = [&](double t) { return VectorXd(tr.y.row(std::lround(t / s.sample_step)).transpose()); };
    const auto ua = inv.solve(Approach::unconstrained, y_d, planted.r_ss, 10.0);
    CAPTURE(c, ua.tracking_cost);
    REQUIRE(ua.ok());
    CHECK(ua.tracking_cost <= 1e-20);
    const double back = (flexinv::inversion::simulate(sys, ua, inv.sample_times()).y - tr.y).cwiseAbs().maxCoeff();
    CHECK(back <= 1e-9);
    worst_track = std::max(worst_track, back);
    // CA: a random box per channel for a fast double transition
    const Targets yd(flexinv::testing::uniform(rng, 0.5, 1.0));
    auto f = [&](double t) { return yd(t); };
    auto sb = s;
    // (CA without bounds: its control points of û are the excursion a box must cut to bind)
    const auto free_sol = inv.solve(Approach::constrained, f, yd.final_value, 1.5);
    sb.u_max.resize(2);
    for (int ch = 0; ch < 2; ++ch) {  // a random fraction of the excursion beyond the steady state
      const double peak = free_sol.c_u.col(ch).cwiseAbs().maxCoeff(), uss = std::abs(free_sol.u_ss(ch));
      REQUIRE(peak > uss + 0.01);
      sb.u_max(ch) = uss + flexinv::testing::uniform(rng, 0.3, 0.7) * (peak - uss);
    }
    sb.u_min = -sb.u_max;
    const MimoPseudoInverter<double> cinv(sys, sb);
    const auto ca = cinv.solve(Approach::constrained, f, yd.final_value, 1.5);
    CAPTURE(ca.message, sb.u_max.transpose());
    REQUIRE(ca.ok());
    const MatrixXd D = cinv.design_matrix(Approach::constrained);
    const VectorXd b = cinv.rhs(Approach::constrained, f);
    VectorXd lo = VectorXd::Constant(4 * ell, -1e300), hi = VectorXd::Constant(4 * ell, 1e300);
    for (int ch = 0; ch < 2; ++ch) {
      lo.segment((2 + ch) * ell, ell).setConstant(sb.u_min(ch));
      hi.segment((2 + ch) * ell, ell).setConstant(sb.u_max(ch));
      lo(ch * ell + ell - 1) = hi(ch * ell + ell - 1) = ca.r_ss(ch);
      lo((2 + ch) * ell + ell - 1) = hi((2 + ch) * ell + ell - 1) = ca.u_ss(ch);
    }
    const double kkt = box_kkt_violation(D, b, ca.box.x, lo, hi) / (D.transpose() * b).cwiseAbs().maxCoeff();
    CAPTURE(kkt);
    CHECK(kkt <= 1e-9);
    worst_kkt = std::max(worst_kkt, kkt);
    const auto trc = flexinv::inversion::simulate(sys, ca, VectorXd(VectorXd::LinSpaced(2401, 0.0, 12.0)));
    for (int ch = 0; ch < 2; ++ch) {
      CHECK(trc.u_hat.col(ch).cwiseAbs().maxCoeff() <= sb.u_max(ch) + 1e-12);
      CHECK(ca.c_u.col(ch).cwiseAbs().maxCoeff() >= sb.u_max(ch) * (1 - 1e-12));  // each box binds
    }
  }
  WARN("random coupled loops: worst UA forward-simulation error " << worst_track << ", worst CA relative KKT " << worst_kkt);
}

TEST_CASE("MIMO on a decoupled loop reproduces the two SISO PseudoInverter solutions (planted check)") {
  const auto l0 = siso_loop(0), l1 = siso_loop(1);
  const auto sys = side_by_side(l0, l1);
  const flexinv::traj::SCurve<double> y0(0.0, 0.5, 0.0, 1.0), y1(0.0, 0.8, 0.0, -0.7);
  VectorXd yf(2);
  yf << 1.0, -0.7;
  double worst_cr = 0, worst_cu = 0;
  for (EffortBound eb : {EffortBound::control_points, EffortBound::samples}) {
    PseudoSettings<double> s;
    s.control_points = 40;
    s.transient_time = 8.0;
    s.sample_step = 0.01;
    s.q2 = 2.0;
    s.effort_bound = eb;
    MimoPseudoSettings<double> ms;
    ms.control_points = 40;
    ms.transient_time = 8.0;
    ms.sample_step = 0.01;
    ms.q2 = 2.0;
    ms.effort_bound = eb;
    // bounds that bind on each loop (half the unconstrained excursion beyond the steady state, from the SISO UA)
    VectorXd umax(2);
    for (int c = 0; c < 2; ++c) {
      const PseudoInverter<double> inv(c == 0 ? l0 : l1, s);
      const auto& yc = c == 0 ? y0 : y1;
      const auto ua = inv.solve(Approach::unconstrained, [&](double t) { return yc(t); }, yf(c), c == 0 ? 0.5 : 0.8);
      const double peak = flexinv::inversion::simulate(c == 0 ? l0 : l1, ua, inv.sample_times()).u.cwiseAbs().maxCoeff();
      REQUIRE(peak > std::abs(ua.u_ss) + 0.05);
      umax(c) = std::abs(ua.u_ss) + 0.5 * (peak - std::abs(ua.u_ss));
    }
    ms.u_max = umax;
    ms.u_min = -umax;
    const MimoPseudoInverter<double> minv(sys, ms);
    // both channels move over [0, 0.8]: y0's S-curve has ended by 0.5 and stays constant
    auto f = [&](double t) {
      VectorXd v(2);
      v << y0(t), y1(t);
      return v;
    };
    for (Approach a : {Approach::unconstrained, Approach::constrained}) {
      const auto mimo = minv.solve(a, f, yf, 0.8);
      CAPTURE(mimo.message);
      REQUIRE(mimo.ok());
      double tracking = 0;
      for (int c = 0; c < 2; ++c) {
        auto sc = s;
        sc.u_min = -umax(c);
        sc.u_max = umax(c);
        const PseudoInverter<double> inv(c == 0 ? l0 : l1, sc);
        const auto& yc = c == 0 ? y0 : y1;
        const auto siso = inv.solve(a, [&](double t) { return yc(t); }, yf(c), 0.8);
        REQUIRE(siso.ok());
        tracking += siso.tracking_cost;
        CAPTURE(a == Approach::constrained, eb == EffortBound::samples, c);
        const double scale = siso.c_r.cwiseAbs().maxCoeff();
        const double dr = (mimo.c_r.col(c) - siso.c_r).cwiseAbs().maxCoeff() / scale;
        CHECK(dr <= 1e-9);
        worst_cr = std::max(worst_cr, dr);
        if (a == Approach::constrained) {
          const double du = (mimo.c_u.col(c) - siso.c_u).cwiseAbs().maxCoeff() / siso.c_u.cwiseAbs().maxCoeff();
          CHECK(du <= 1e-9);
          worst_cu = std::max(worst_cu, du);
          CHECK(std::abs(mimo.max_abs_u(c) - siso.max_abs_u) <= 1e-9 * siso.max_abs_u);
          CHECK(siso.c_u.cwiseAbs().maxCoeff() >= umax(c) * (1 - 1e-12));  // the bound binds
        }
      }
      CHECK(std::abs(mimo.tracking_cost - tracking) <= 1e-8 * tracking);
    }
  }
  WARN("decoupled MIMO vs two SISO: max relative difference c_r " << worst_cr << ", c_u " << worst_cu);
}

TEST_CASE("MIMO clear errors: wrong sizes name the argument, and A1, A2, missing settings, infeasible steady state") {
  const auto sys = coupled_loop();
  const auto s = coupled_settings();
  auto throws_naming = [](auto&& call, const std::string& fragment) {
    try {
      call();
      FAIL("no error; expected one naming " << fragment);
    } catch (const flexinv::DimensionError& e) {
      CAPTURE(e.what());
      CHECK(std::string(e.what()).find(fragment) != std::string::npos);
    }
  };
  // two outputs for two inputs: no effort rows
  throws_naming([&] { MimoPseudoInverter<double>(StateSpace<double>(sys.A, sys.B, sys.C.topRows(2), MatrixXd::Zero(2, 2)), s); },
                "closed_loop outputs");
  auto bad = s;
  bad.u_max = VectorXd::Constant(3, 1.0);
  throws_naming([&] { MimoPseudoInverter<double>(sys, bad); }, "u_max");
  bad = s;
  bad.u_min = VectorXd::Constant(1, -1.0);
  throws_naming([&] { MimoPseudoInverter<double>(sys, bad); }, "u_min");
  const MimoPseudoInverter<double> inv(sys, s);
  const VectorXd yf = VectorXd::Ones(2);
  auto good = [](double) { return VectorXd(VectorXd::Zero(2)); };
  throws_naming([&] { inv.solve(Approach::constrained, good, VectorXd::Ones(3), 2.0); }, "y_d_final");
  throws_naming([&] { inv.solve(Approach::constrained, [](double) { return VectorXd(VectorXd::Zero(1)); }, yf, 2.0); },
                "y_d(t)");
  throws_naming([&] { inv.solve(Approach::constrained, good, yf, 2.0, VectorXd::Zero(3)); }, "x0");
  throws_naming([&] { inv.design_apply(Approach::constrained, VectorXd::Zero(2 * 50)); }, "f");
  throws_naming([&] { inv.design_apply_transpose(Approach::unconstrained, VectorXd::Zero(7)); }, "v");
  // A1: an unstable loop
  MatrixXd Au = sys.A;
  Au(0, 0) += 5.0;
  CHECK_THROWS_AS(MimoPseudoInverter<double>(StateSpace<double>(Au, sys.B, sys.C, sys.D), s), flexinv::NotApplicable);
  // A2: both references drive the loop the same way, W_ry(0) singular
  MatrixXd Bs = sys.B;
  Bs.col(1) = Bs.col(0);
  CHECK_THROWS_AS(MimoPseudoInverter<double>(StateSpace<double>(sys.A, Bs, sys.C, sys.D), s), flexinv::NotApplicable);
  // a missing required setting is named
  auto missing = s;
  missing.control_points = 0;
  try {
    MimoPseudoInverter<double> x(sys, missing);
    FAIL("no error for a missing control_points");
  } catch (const flexinv::InvalidArgument& e) {
    CHECK(std::string(e.what()).find("control_points") != std::string::npos);
  }
  // a steady state outside one channel's box: status infeasible naming the channel
  auto tight = s;
  tight.u_max = VectorXd::Constant(2, 10.0);
  tight.u_min = VectorXd::Constant(2, -10.0);
  tight.u_max(1) = 1e-3;
  const MimoPseudoInverter<double> tinv(sys, tight);
  VectorXd target(2);
  target << 1.0, 1.0;
  const VectorXd uss = tinv.dc_gain_u() * tinv.dc_gain_y().inverse() * target;
  REQUIRE(uss(1) > 1e-3);
  const auto sol = tinv.solve(Approach::constrained, good, target, 2.0);
  CHECK(sol.status == PseudoStatus::infeasible);
  CHECK(sol.message.find("u~_1") != std::string::npos);
}
