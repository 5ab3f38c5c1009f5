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

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <cmath>
#include <cstdio>
#include <complex>
#include <limits>
#include <map>
#include <string>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::inversion::Approach;
using flexinv::inversion::PseudoInverter;
using flexinv::inversion::PseudoSettings;
using flexinv::inversion::PseudoSolution;
using flexinv::inversion::PseudoStatus;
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

// Section V settings (scenarios/jetto-orsini-romagnoli.json): l = 120, d = 3,
// t_t = 15, t_s' = 0.01, Q1 = Q2 = 1, |u| <= 4.
PseudoSettings<double> paper_settings() {
  PseudoSettings<double> s;
  s.control_points = 120;
  s.transient_time = 15.0;
  s.sample_step = 0.01;
  s.u_min = -4;
  s.u_max = 4;
  return s;
}

// A random plant (a lightly damped pair, a real pole, one zero) under state
// feedback + error integrator with random stable poles: outputs y and u.
StateSpace<double> random_loop(flexinv::testing::Rng& rng) {
  const double w = flexinv::testing::uniform(rng, 3, 12), z = flexinv::testing::uniform(rng, 0.02, 0.2);
  const double p = flexinv::testing::uniform(rng, 0.5, 3), zero = flexinv::testing::uniform(rng, 2, 8);
  VectorXd num(2), den(4);
  num << w * w * p / zero, w * w * p;  // (s/zero + 1) w² p / ((s² + 2ζws + w²)(s + p))
  den << 1, 2 * z * w + p, w * w + 2 * z * w * p, w * w * p;
  const auto plant = flexinv::lti::to_state_space(flexinv::lti::TransferFunction<double>::from_coefficients(num, den));
  using C = std::complex<double>;
  flexinv::CVector<double> poles(4);
  const double a = flexinv::testing::uniform(rng, 1, 3), bw = flexinv::testing::uniform(rng, 0.8, 1.2) * w;
  poles << C(-a), C(-1.5 * a), C(-0.3 * bw, bw), C(-0.3 * bw, -bw);
  return flexinv::lti::servo_design(plant, poles).closed_loop;
}

// Independent exact build of design-matrix columns in 50 significant digits:
// the closed loop (the double matrices as given, unbalanced) with the polynomial
// pieces of B_i as exosystem, stepped through the merged sample / knot times by
// exponentials of the augmented matrix from a Taylor series with scaling and
// squaring, each step length computed on its own (no powers, no balancing).
// Returns the sampled y (row 0) and u (row 1) of column i.
using Mp = boost::multiprecision::cpp_bin_float_50;
using MpMatrix = Eigen::Matrix<Mp, Eigen::Dynamic, Eigen::Dynamic>;

MpMatrix mp_expm(const MpMatrix& a) {
  Mp nrm = 0;
  for (long i = 0; i < a.rows(); ++i) {
    Mp row = 0;
    for (long j = 0; j < a.cols(); ++j) row += abs(a(i, j));
    if (row > nrm) nrm = row;
  }
  int squarings = 0;
  Mp scale = 1;
  while (nrm / scale > Mp(0.25)) scale *= 2, ++squarings;
  const MpMatrix x = a / scale;
  MpMatrix term = MpMatrix::Identity(a.rows(), a.cols()), sum = term;
  for (int k = 1; k < 45; ++k) {
    term = (term * x).eval() / Mp(k);
    sum += term;
  }
  for (int k = 0; k < squarings; ++k) sum = (sum * sum).eval();
  return sum;
}

MatrixXd mp_column(const StateSpace<double>& sys, const flexinv::traj::BSplineBasis<double>& basis, long N, double tt,
                   int i) {
  const long n = sys.states(), d = basis.degree(), ell = basis.size(), spans = ell - d, na = n + d + 1;
  MpMatrix M = MpMatrix::Zero(na, na);
  for (long r = 0; r < n; ++r) {
    for (long c = 0; c < n; ++c) M(r, c) = sys.A(r, c);
    M(r, n) = sys.B(r, 0);
  }
  for (long j = 0; j < d; ++j) M(n + j, n + j + 1) = 1;
  // integer time units of t_t / (N spans): sample k at k spans, knot j at j N
  const Mp unit = Mp(tt) / Mp(N * spans);
  std::map<long, MpMatrix> E;
  auto step = [&](long len) -> const MpMatrix& {
    auto it = E.find(len);
    if (it == E.end()) it = E.emplace(len, mp_expm(M * (unit * Mp(len)))).first;
    return it->second;
  };
  MatrixXd out = MatrixXd::Zero(2, N + 1);
  Eigen::Matrix<Mp, Eigen::Dynamic, 1> z = Eigen::Matrix<Mp, Eigen::Dynamic, 1>::Zero(na);
  long pos = 0, k = 0;
  auto emit_until = [&](long until) {  // samples with k spans <= until
    for (; k <= N && k * spans <= until; ++k) {
      z = (step(k * spans - pos) * z).eval();
      pos = k * spans;
      Mp y = 0, u = 0;
      for (long j = 0; j < n; ++j) y += Mp(sys.C(0, j)) * z(j), u += Mp(sys.C(1, j)) * z(j);
      out(0, k) = static_cast<double>(y);
      out(1, k) = static_cast<double>(u);
    }
  };
  const int mu0 = std::max<int>(i, d), mu1 = std::min<int>(i + d, ell - 1);
  for (int mu = mu0; mu <= mu1; ++mu) {
    const long s0 = (mu - d) * N, s1 = s0 + N;
    emit_until(s0);
    z = (step(s0 - pos) * z).eval();
    pos = s0;
    const VectorXd piece = basis.piece(i, mu);  // ascending powers of t − knot
    Mp fact = 1;
    for (long j = 0; j <= d; ++j) {
      if (j > 0) fact *= Mp(j);
      z(n + j) = Mp(piece(j)) * fact;  // r^(j) at the span start
    }
    emit_until(s1);
    z = (step(s1 - pos) * z).eval();
    pos = s1;
    for (long j = 0; j <= d; ++j) z(n + j) = 0;
  }
  emit_until(N * spans);
  return out;
}

}  // namespace

TEST_CASE("design-matrix columns equal an independent 50-digit exact build to 1e-11 (paper loop and others)") {
  // Jetto, Orsini & Romagnoli section V: l = 120 (knot spacing 500/39 samples),
  // and the small loop with l = 23 (an integer knot spacing) and l = 20.
  struct Case { StateSpace<double> sys; int ell; double tt; };
  const std::vector<Case> cases = {{paper_loop(), 120, 15.0}, {small_loop(), 23, 4.0}, {small_loop(), 20, 4.0}};
  for (const auto& c : cases) {
    PseudoSettings<double> s;
    s.control_points = c.ell;
    s.transient_time = c.tt;
    s.sample_step = 0.01;
    const PseudoInverter<double> inv(c.sys, s);
    const MatrixXd D = inv.design_matrix(Approach::constrained);
    const long m = inv.sample_times().size(), N = m - 1;
    const double w = std::sqrt(0.01);
    for (int i : {0, 1, 2, 5, c.ell / 2, c.ell - 3, c.ell - 1}) {
      const MatrixXd ref = mp_column(c.sys, inv.basis(), N, c.tt, i);
      double ey = 0, eu = 0;
      for (long k = 0; k < m; ++k) {
        ey = std::max(ey, std::abs(D(k, i) / w - ref(0, k)));
        eu = std::max(eu, std::abs(D(m + k, i) / w - ref(1, k)));
      }
      ey /= ref.row(0).cwiseAbs().maxCoeff();
      eu /= ref.row(1).cwiseAbs().maxCoeff();
      CAPTURE(c.ell, i, ey, eu);
      CHECK(ey <= 1e-11);
      CHECK(eu <= 1e-11);
    }
  }
}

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

TEST_CASE("Gram blocks with far pairs taken by panels equal the dense products entrywise, a planted LS is recovered") {
  // SplineResponses::gram and cross_u take the pairs whose later column starts
  // after the earlier one's tail has begun in panels of 32 columns (the started
  // tails advanced once per panel, the panel's adjoints stepped back to it; tails
  // that start inside a panel one by one). Reference: the dense D formed column by
  // column. Every entry is compared relative to sqrt(G_ii G_jj), so the small far
  // entries count as much as the diagonal. Random loops, l across 1..7 panels,
  // degrees 2-4; then a planted problem b = D f* (f* strictly inside the box) is
  // solved by the CA solver built on the structured Gram matrix.
  flexinv::testing::Rng rng(flexinv::testing::seed() + 73);
  struct Case { int ell, degree; };
  for (const Case c : {Case{40, 3}, Case{97, 2}, Case{150, 3}, Case{210, 4}}) {
    const auto sys = random_loop(rng);
    PseudoSettings<double> s;
    s.control_points = c.ell;
    s.degree = c.degree;
    s.transient_time = 6.0;
    s.sample_step = 0.01;
    s.q1 = 1.5;
    s.q2 = 0.7;
    s.u_min = -1e3;
    s.u_max = 1e3;
    s.pin_final = false;
    CAPTURE(c.ell, c.degree);
    const PseudoInverter<double> inv(sys, s);
    const MatrixXd D = inv.design_matrix(Approach::constrained);
    const MatrixXd G = D.transpose() * D, Gs = inv.gram(Approach::constrained);
    const long n = G.rows();
    double worst = 0;
    for (long j = 0; j < n; ++j)
      for (long i = 0; i < n; ++i) worst = std::max(worst, std::abs(Gs(i, j) - G(i, j)) / std::sqrt(G(i, i) * G(j, j)));
    CAPTURE(worst);
    CHECK(worst <= 1e-12);  // measured 1.9e-15 .. 2.9e-15
    VectorXd fs(n);
    for (long j = 0; j < n; ++j) fs(j) = flexinv::testing::uniform(rng, -1, 1);
    const VectorXd b = D * fs;
    VectorXd lo = VectorXd::Constant(n, -std::numeric_limits<double>::infinity()), hi = -lo;
    lo.tail(c.ell).setConstant(-1e3);
    hi.tail(c.ell).setConstant(1e3);
    const auto pl = inv.ca_solver().solve(D.transpose() * b, b.squaredNorm(), lo, hi, s.box, {}, &D, &b);
    REQUIRE(pl.status == flexinv::opt::BoxLsqStatus::optimal);
    const double dpl = (pl.x - fs).cwiseAbs().maxCoeff();
    CAPTURE(dpl);
    CHECK(dpl <= 1e-9);  // measured 8.6e-15 .. 1.1e-13
    char line[160];
    std::snprintf(line, sizeof line, "far pairs by panels, l = %d, d = %d: max |G - D^T D| / sqrt(G_ii G_jj) %.2e, "
                  "|x - x_planted| %.2e", c.ell, c.degree, worst, dpl);
    WARN(line);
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

// KKT conditions of min ‖D f − b‖² under the CA box, from the dense D (whose
// columns are checked against RK4 and a 50-digit build): free unknowns
// w_j = [Dᵀ(b − D f)]_j = 0, at a lower bound w_j ≤ 0, at an upper bound w_j ≥ 0.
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

TEST_CASE("CA on Jetto, Orsini & Romagnoli section V: optimal on the dense D, u reported as simulated, UA violates") {
  const auto sys = paper_loop();
  const auto s = paper_settings();
  const PseudoInverter<double> inv(sys, s);
  CHECK(inv.dc_gain_y() == Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(inv.dc_gain_u()) < 1e-9);
  const flexinv::traj::SCurve<double> yd(0.0, 0.3, 0.0, 1.0);
  auto f = [&](double t) { return yd(t); };
  const auto ca = inv.solve(Approach::constrained, f, 1.0, 0.3);
  const auto ua = inv.solve(Approach::unconstrained, f, 1.0, 0.3);
  CHECK(ca.box.status == flexinv::opt::BoxLsqStatus::optimal);
  // optimality through the dense D, not the solver's structured Schur path
  const MatrixXd D = inv.design_matrix(Approach::constrained);
  const VectorXd b = inv.rhs(Approach::constrained, f);
  const long ell = s.control_points;
  VectorXd lo = VectorXd::Constant(2 * ell, -1e300), hi = VectorXd::Constant(2 * ell, 1e300);
  lo.tail(ell).setConstant(-4.0);
  hi.tail(ell).setConstant(4.0);
  lo(ell - 1) = hi(ell - 1) = 1.0;
  lo(2 * ell - 1) = hi(2 * ell - 1) = 0.0;
  const double kkt = box_kkt_violation(D, b, ca.box.x, lo, hi);
  CAPTURE(kkt);
  CHECK(kkt <= 1e-9 * (D.transpose() * b).cwiseAbs().maxCoeff());
  CHECK(ca.c_u.maxCoeff() <= 4.0);
  CHECK(ca.c_u.minCoeff() >= -4.0);
  // exact simulation (independent of D) on a grid 10x finer than t_s'
  const VectorXd t = VectorXd::LinSpaced(15001, 0.0, 15.0);
  const auto tr_ca = flexinv::inversion::simulate(sys, ca, t);
  const auto tr_ua = flexinv::inversion::simulate(sys, ua, t);
  CHECK(tr_ca.u_hat.cwiseAbs().maxCoeff() <= 4.0 + 1e-12);  // convex hull: û inside the box everywhere
  // the figures PseudoSolution reports are those of the simulated u at the samples
  double max_uk = 0;
  for (long k = 0; k < t.size(); k += 10) max_uk = std::max(max_uk, std::abs(tr_ca.u(k)));
  CHECK(std::abs(ca.max_abs_u - max_uk) <= 1e-9 * max_uk);
  CHECK(std::abs(ca.u_violation - std::max(0.0, max_uk - 4.0)) <= 1e-9 * max_uk);
  CHECK(ca.max_abs_uhat <= 4.0);
  CHECK(ca.uhat_violation == 0.0);
  // the paper's formulation bounds û, not u: u leaves the box (issue #11; docs)
  CHECK(ca.u_violation > 0.01);
  CHECK(tr_ua.u.cwiseAbs().maxCoeff() > 100.0);  // UA ignores the bound (610 in the docs)
  // both settle to 1 within [0, 6] (2 % band)
  for (long k = 6000; k < t.size(); ++k) {
    CHECK(std::abs(tr_ca.y(k) - 1.0) <= 0.02);
    CHECK(std::abs(tr_ua.y(k) - 1.0) <= 0.02);
  }
  // the same optimum from the plain active-set method (no primal-dual first guess)
  auto no_guess = s;
  no_guess.box.pdas_iterations = 0;
  const auto ca0 = PseudoInverter<double>(sys, no_guess).solve(Approach::constrained, f, 1.0, 0.3);
  CHECK(ca0.box.guess_iterations == 0);
  CHECK(ca0.box.status == flexinv::opt::BoxLsqStatus::optimal);
  CHECK((ca0.box.x - ca.box.x).cwiseAbs().maxCoeff() <= 1e-9 * ca.box.x.cwiseAbs().maxCoeff());
  // a heavier Q2 pulls u onto û: within 1 % of the bound
  auto heavy_s = s;
  heavy_s.q2 = 1e4;
  const PseudoInverter<double> heavy(sys, heavy_s);
  const auto ca2 = heavy.solve(Approach::constrained, f, 1.0, 0.3);
  const auto tr2 = flexinv::inversion::simulate(sys, ca2, t);
  CAPTURE(tr2.u.cwiseAbs().maxCoeff());
  CHECK(tr2.u.cwiseAbs().maxCoeff() <= 1.01 * 4.0);
}

TEST_CASE("CA at l = 240 and 480: the structured Schur solve equals a dense reference (KKT on D, planted optimum)") {
  // At l = 240 and 480 the CA solver runs the staged factorization (automatic
  // from l = 160: time windows of D's rows, no dense D^T D; the dense Schur path
  // is compared with it at l = 120 in "CA staged and dense factorizations ...").
  // Reference path: the dense D formed column by column (checked against RK4 and
  // a 50-digit build above), its Gram matrix by a plain product, an LDLT of it
  // for the planted problem, and a solve with the reference points shuffled (no
  // zero profile: the dense elimination runs).
  flexinv::testing::Rng rng(flexinv::testing::seed() + 41);
  struct Case { int ell; bool paper; };
  for (const Case c : {Case{480, true}, Case{240, false}, Case{480, false}}) {
    const auto sys = c.paper ? paper_loop() : random_loop(rng);
    auto s = paper_settings();
    s.control_points = c.ell;
    if (!c.paper) s.u_min = -1e3, s.u_max = 1e3;  // bounds chosen below from the unconstrained effort
    CAPTURE(c.ell, c.paper);
    const PseudoInverter<double> inv(sys, s);
    const flexinv::traj::SCurve<double> yd(0.0, 0.3, 0.0, 1.0);
    auto f = [&](double t) { return yd(t); };
    const auto ca0 = inv.solve(Approach::constrained, f, 1.0, 0.3);
    REQUIRE(ca0.ok());
    const long ell = c.ell, n = 2 * ell;
    const double ub = c.paper ? 4.0 : 0.5 * ca0.c_u.head(ell - 1).cwiseAbs().maxCoeff();
    VectorXd lo = VectorXd::Constant(n, -std::numeric_limits<double>::infinity()), hi = -lo;
    lo.tail(ell).setConstant(-ub);
    hi.tail(ell).setConstant(ub);
    lo(ell - 1) = hi(ell - 1) = ca0.r_ss;
    lo(n - 1) = hi(n - 1) = ca0.u_ss;
    const VectorXd b = inv.rhs(Approach::constrained, f);
    // the solve as PseudoInverter::solve runs it (structured g, residual on D's structure)
    const auto ca = inv.ca_solver().solve(inv.design_apply_transpose(Approach::constrained, b), b.squaredNorm(), lo,
                                          hi, s.box, {}, inv.residual(Approach::constrained, b));
    REQUIRE(ca.status == flexinv::opt::BoxLsqStatus::optimal);
    if (c.paper) CHECK((ca.x - ca0.box.x).cwiseAbs().maxCoeff() == 0.0);  // the paper's bounds: the same solve
    const MatrixXd D = inv.design_matrix(Approach::constrained);
    const double gscale = (D.transpose() * b).cwiseAbs().maxCoeff();
    CHECK(box_kkt_violation(D, b, ca.x, lo, hi) <= 1e-9 * gscale);
    long at_bounds = 0;
    for (long j = ell; j < n - 1; ++j) at_bounds += ca.x(j) == lo(j) || ca.x(j) == hi(j);
    CAPTURE(at_bounds);
    CHECK(at_bounds >= 10);  // the box is active: the test is not the unconstrained LS
    CHECK(at_bounds <= ell - 20);  // and not every point at a bound
    // dense reference: reference points shuffled (their profile destroyed), same bounds
    std::vector<long> order(static_cast<size_t>(n));
    for (long j = 0; j < n; ++j) order[static_cast<size_t>(j)] = j;
    for (long i = ell - 2; i > 0; --i)
      std::swap(order[static_cast<size_t>(i)],
                order[static_cast<size_t>(static_cast<long>(flexinv::testing::uniform(rng, 0, 1) * (i + 1)) % (i + 1))]);
    MatrixXd Ds(D.rows(), n);
    VectorXd los(n), his(n);
    for (long j = 0; j < n; ++j) {
      Ds.col(j) = D.col(order[static_cast<size_t>(j)]);
      los(j) = lo(order[static_cast<size_t>(j)]);
      his(j) = hi(order[static_cast<size_t>(j)]);
    }
    const auto ref = flexinv::opt::solve_box_lsq<double>(Ds, b, los, his);
    REQUIRE(ref.status == flexinv::opt::BoxLsqStatus::optimal);
    VectorXd xr(n);
    for (long j = 0; j < n; ++j) {
      xr(order[static_cast<size_t>(j)]) = ref.x(j);
    }
    const double xs = ca.x.cwiseAbs().maxCoeff();
    const double dref = (ca.x - xr).cwiseAbs().maxCoeff() / xs;
    CAPTURE(dref);
    CHECK(dref <= 1e-9);  // measured 8e-12 (paper, staged at l = 480, cond S ≈ 1.8e10), 2e-14 (random loops)
    CHECK(ca.objective == Approx(ref.objective).epsilon(1e-10));
    // planted: f* with a chosen active set on the effort points and multipliers
    // w* of the right signs (not the solver's structured Gram or Schur path)
    VectorXd fs(n), ws = VectorXd::Zero(n);
    std::vector<flexinv::opt::BoundState> sts(static_cast<size_t>(n), flexinv::opt::BoundState::free);
    for (long j = 0; j < ell; ++j) fs(j) = ca.x(j) + flexinv::testing::uniform(rng, -0.1, 0.1);
    fs(ell - 1) = lo(ell - 1);
    for (long j = ell; j < n - 1; ++j) {
      const double u = flexinv::testing::uniform(rng, 0, 1);
      if (u < 0.25) {
        fs(j) = lo(j), ws(j) = -flexinv::testing::uniform(rng, 0.1, 1.0) * 1e-6 * gscale;
        sts[static_cast<size_t>(j)] = flexinv::opt::BoundState::lower;
      } else if (u < 0.5) {
        fs(j) = hi(j), ws(j) = flexinv::testing::uniform(rng, 0.1, 1.0) * 1e-6 * gscale;
        sts[static_cast<size_t>(j)] = flexinv::opt::BoundState::upper;
      } else {
        fs(j) = flexinv::testing::uniform(rng, 0.8 * lo(j), 0.8 * hi(j));
      }
    }
    fs(n - 1) = lo(n - 1);
    // b* = D f* + y with Dᵀy = w*: y = Q R⁻ᵀ w* from a Householder QR of D (only
    // cond(D) enters, not cond(D)²); small multipliers keep the residual small
    const Eigen::HouseholderQR<MatrixXd> qr(D);
    VectorXd z = VectorXd::Zero(D.rows());
    z.head(n) = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>().transpose().solve(ws);
    const VectorXd bp = D * fs + VectorXd(qr.householderQ() * z);
    const VectorXd gp = D.transpose() * bp;
    const auto pl = inv.ca_solver().solve(gp, bp.squaredNorm(), lo, hi, s.box, {}, &D, &bp);
    CHECK(pl.status == flexinv::opt::BoxLsqStatus::optimal);
    CHECK(box_kkt_violation(D, bp, pl.x, lo, hi) <= 1e-9 * gp.cwiseAbs().maxCoeff());
    for (long j = ell; j < n - 1; ++j) CHECK(pl.state[static_cast<size_t>(j)] == sts[static_cast<size_t>(j)]);
    const double dpl = (pl.x - fs).cwiseAbs().maxCoeff() / fs.cwiseAbs().maxCoeff();
    CAPTURE(dpl);
    CHECK(dpl <= 1e-9);  // measured 2e-13 (paper), 5e-15 (random loops)
    char line[200];
    std::snprintf(line, sizeof line, "l = %d%s: |x - x_dense| %.2e, |x - x_planted| %.2e (relative), %ld at bounds",
                  c.ell, c.paper ? " (paper)" : "", dref, dpl, at_bounds);
    WARN(line);
  }
}

TEST_CASE("staged normal equations: G^-1 g, G_UU^-1 g and (G^-1)_BB against a long-double dense reference") {
  // detail::StagedNormalEquations factors G = DᵀD by time windows in square-root
  // form (QR of D's rows, never DᵀD). Reference: the dense D of the same columns,
  // G = DᵀD and its Cholesky in long double (64-bit mantissa). Errors are
  // relative to the reference's largest entry; the double dense Cholesky of the
  // same G is measured beside it.
  using flexinv::inversion::detail::SampledBasis;
  using flexinv::inversion::detail::SplineResponses;
  using flexinv::inversion::detail::StagedColumn;
  using flexinv::inversion::detail::StagedNormalEquations;
  using ML = Eigen::Matrix<long double, -1, -1>;
  using VL = Eigen::Matrix<long double, -1, 1>;
  flexinv::testing::Rng rng(flexinv::testing::seed() + 97);
  struct Case { int ell; bool paper; long window; };
  for (const Case c : {Case{120, true, 101}, Case{240, true, 24}, Case{60, false, 16}, Case{150, false, 40}}) {
    const auto sys = c.paper ? paper_loop() : random_loop(rng);
    const double tt = c.paper ? 15.0 : 6.0, ts = 0.01, w1 = 0.1, w2 = 0.07;
    const long N = std::lround(tt / ts);
    const auto basis = flexinv::traj::BSplineBasis<double>::clamped_uniform(c.ell, 3, 0.0, tt);
    VectorXd times(N + 1);
    for (long k = 0; k <= N; ++k) times(k) = ts * double(k);
    const SplineResponses<double> resp(sys.A, sys.B, sys.C, basis, N, ts);
    const SampledBasis<double> bu(basis, times);
    std::vector<StagedColumn<double>> cols;
    resp.staged_columns(w1, w2, cols);
    bu.staged_columns(-w2, cols);
    const long ell = c.ell, n = 2 * ell, m = N + 1;
    MatrixXd D(2 * m, n);
    D << w1 * resp.dense(0), MatrixXd::Zero(m, ell), w2 * resp.dense(1), -w2 * bu.dense();
    const MatrixXd G = D.transpose() * D;
    const StagedNormalEquations<double> sne(resp.phi(), resp.output_map(w1, w2), cols, m, c.window);
    std::vector<char> all(static_cast<size_t>(n), 1), U(static_cast<size_t>(n), 0), B(static_cast<size_t>(n), 0);
    for (long j = 0; j < ell - 1; ++j) U[static_cast<size_t>(j)] = 1;
    for (long j = ell - 1; j < n; ++j) B[static_cast<size_t>(j)] = 1;
    const auto full = sne.factor(all, G.diagonal(), 1e-14), fu = sne.factor(U, G.diagonal(), 1e-14);
    REQUIRE(full.status().ok);
    REQUIRE(fu.status().ok);
    VectorXd g(n);
    for (long j = 0; j < n; ++j) g(j) = flexinv::testing::uniform(rng, -1, 1);
    const ML GL = D.cast<long double>().transpose() * D.cast<long double>();
    const Eigen::LLT<ML> lL(GL);
    const VL xl = lL.solve(g.cast<long double>());
    const ML Gi = lL.solve(ML::Identity(n, n));
    const ML SiL = Gi.bottomRightCorner(ell + 1, ell + 1);
    const VL xul = GL.topLeftCorner(ell - 1, ell - 1).llt().solve(g.head(ell - 1).cast<long double>());
    auto rel = [](const auto& a, const auto& ref) {
      return double((a.template cast<long double>() - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff());
    };
    const VectorXd x = sne.solve(full, g);
    VectorXd gu = VectorXd::Zero(n);
    gu.head(ell - 1) = g.head(ell - 1);
    const VectorXd xu = sne.solve(fu, gu);
    const MatrixXd Si = sne.covariance(full, B);
    const double ex = rel(x, xl), eu = rel(VectorXd(xu.head(ell - 1)), xul), es = rel(Si, SiL);
    const Eigen::LLT<MatrixXd> ld(G);
    const double ex_dense = rel(VectorXd(ld.solve(g)), xl),
                 es_dense = rel(MatrixXd(ld.solve(MatrixXd::Identity(n, n)).bottomRightCorner(ell + 1, ell + 1)), SiL);
    CAPTURE(c.ell, c.paper, ex, eu, es, ex_dense, es_dense);
    CHECK((xu.tail(ell + 1).array() == 0).all());  // the absent unknowns stay zero
    CHECK(ex <= 1e-9);
    CHECK(eu <= 1e-9);
    CHECK(es <= 1e-8);
    CHECK(ex <= 10 * ex_dense + 1e-12);  // never much worse than the dense Cholesky of G
    // the structure's own products and diagonal against the dense D
    const VectorXd Dg = D * g, DtDg = D.transpose() * Dg;
    VectorXd Dg_rows(2 * m);  // apply() interleaves the two outputs per sample
    for (long k = 0; k < m; ++k) Dg_rows(2 * k) = Dg(k), Dg_rows(2 * k + 1) = Dg(m + k);
    CHECK((sne.apply(g) - Dg_rows).cwiseAbs().maxCoeff() <= 1e-13 * Dg.cwiseAbs().maxCoeff());
    CHECK((sne.apply_transpose(sne.apply(g)) - DtDg).cwiseAbs().maxCoeff() <= 1e-12 * DtDg.cwiseAbs().maxCoeff());
    CHECK((sne.gram_diagonal() - G.diagonal()).cwiseQuotient(G.diagonal()).cwiseAbs().maxCoeff() <= 1e-12);
    char line[220];
    std::snprintf(line, sizeof line,
                  "staged l = %d%s (window %ld): G^-1 g %.2e, G_UU^-1 g %.2e, (G^-1)_BB %.2e; dense Cholesky of G "
                  "%.2e, %.2e (relative to the long-double reference)",
                  c.ell, c.paper ? " (paper)" : "", c.window, ex, eu, es, ex_dense, es_dense);
    WARN(line);
  }
}

TEST_CASE("CA staged and dense factorizations give the same solution (paper at l = 120, random loops)") {
  // PseudoFactorization::staged against ::dense on one problem: the same active
  // set, x to rounding, and the KKT conditions on the dense D for both.
  flexinv::testing::Rng rng(flexinv::testing::seed() + 53);
  for (int trial = 0; trial < 3; ++trial) {
    const bool paper = trial == 0;
    const auto sys = paper ? paper_loop() : random_loop(rng);
    auto s = paper_settings();
    if (!paper) s.transient_time = 8.0, s.control_points = 90;
    const flexinv::traj::SCurve<double> yd(0.0, paper ? 0.3 : 0.2, 0.0, 1.0);
    auto f = [&](double t) { return yd(t); };
    if (!paper) {  // a box that binds: half the unconstrained effort's peak
      s.factorization = flexinv::inversion::PseudoFactorization::dense;
      const auto free = PseudoInverter<double>(sys, s).solve(Approach::constrained, f, 1.0, 0.3);
      REQUIRE(free.ok());
      s.u_max = 0.5 * free.c_u.cwiseAbs().maxCoeff();
      s.u_min = -s.u_max;
    }
    s.factorization = flexinv::inversion::PseudoFactorization::dense;
    const PseudoInverter<double> dense(sys, s);
    s.factorization = flexinv::inversion::PseudoFactorization::staged;
    const PseudoInverter<double> staged(sys, s);
    const auto a = dense.solve(Approach::constrained, f, 1.0, 0.3), b = staged.solve(Approach::constrained, f, 1.0, 0.3);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    const long n = a.box.x.size();
    long differ = 0, bound = 0;
    for (long j = 0; j < n; ++j) {
      differ += a.box.state[static_cast<size_t>(j)] != b.box.state[static_cast<size_t>(j)];
      bound += a.box.state[static_cast<size_t>(j)] != flexinv::opt::BoundState::free;
    }
    const double dx = (a.box.x - b.box.x).cwiseAbs().maxCoeff() / a.box.x.cwiseAbs().maxCoeff();
    const MatrixXd D = dense.design_matrix(Approach::constrained);
    const VectorXd rhs = dense.rhs(Approach::constrained, f);
    VectorXd lo = VectorXd::Constant(n, -std::numeric_limits<double>::infinity()), hi = -lo;
    const long ell = n / 2;
    lo.tail(ell).setConstant(s.u_min);
    hi.tail(ell).setConstant(s.u_max);
    lo(ell - 1) = hi(ell - 1) = a.r_ss;
    lo(n - 1) = hi(n - 1) = a.u_ss;
    const double gs = (D.transpose() * rhs).cwiseAbs().maxCoeff();
    const double ka = box_kkt_violation(D, rhs, a.box.x, lo, hi) / gs, kb = box_kkt_violation(D, rhs, b.box.x, lo, hi) / gs;
    CAPTURE(trial, differ, bound, dx, ka, kb);
    CHECK(differ == 0);
    CHECK(bound >= 5);  // the box binds
    CHECK(dx <= 1e-9);
    CHECK(kb <= 1e-9);
    char line[200];
    std::snprintf(line, sizeof line, "staged vs dense%s: %ld at bounds, |dx| %.2e (relative), KKT on D %.2e / %.2e",
                  paper ? " (paper, l = 120)" : "", bound, dx, ka, kb);
    WARN(line);
  }
}

TEST_CASE("CA with the actual input bounded at the samples (EffortBound::samples), section V") {
  const auto sys = paper_loop();
  auto s = paper_settings();
  s.effort_bound = flexinv::inversion::EffortBound::samples;
  const PseudoInverter<double> inv(sys, s);
  const PseudoInverter<double> paper(sys, paper_settings());
  const flexinv::traj::SCurve<double> yd(0.0, 0.3, 0.0, 1.0);
  auto f = [&](double t) { return yd(t); };
  const auto cs = inv.solve(Approach::constrained, f, 1.0, 0.3);
  const auto cp = paper.solve(Approach::constrained, f, 1.0, 0.3);
  CAPTURE(cs.ineq.iterations, cs.ineq.message, cs.ineq.stationarity, cs.ineq.wall_time_s);
  REQUIRE(cs.ineq.status == flexinv::opt::LinearIneqStatus::optimal);
  // independent check: the exact closed-loop simulation of r(t) at 0.1 ms
  const long fine = 100;
  const VectorXd t = VectorXd::LinSpaced(1500 * fine + 1, 0.0, 15.0);
  const auto tr = flexinv::inversion::simulate(sys, cs, t);
  double max_samples = 0, max_all = 0, max_udd = 0;
  const double h = t(1) - t(0);
  for (long k = 0; k < t.size(); ++k) {
    max_all = std::max(max_all, std::abs(tr.u(k)));
    if (k % fine == 0) max_samples = std::max(max_samples, std::abs(tr.u(k)));
    if (k > 0 && k + 1 < t.size()) max_udd = std::max(max_udd, std::abs(tr.u(k + 1) - 2 * tr.u(k) + tr.u(k - 1)) / (h * h));
  }
  // intersample bound: at an interior maximum u' = 0, so |u(t*)| <= |u(t_k)| + max|u''| (t_s'/2)^2 / 2
  const double ts = s.sample_step, inter_bound = max_udd * ts * ts / 8;
  CAPTURE(max_samples, max_all, max_udd, inter_bound, cs.tracking_cost, cp.tracking_cost);
  CHECK(max_samples <= 4.0 + 1e-9);
  CHECK(std::abs(cs.max_abs_u - max_samples) <= 1e-9 * max_samples);
  CHECK(cs.u_violation <= 1e-9);
  CHECK(max_all <= 4.0 + inter_bound + 1e-9);
  CHECK(tr.u_hat.cwiseAbs().maxCoeff() <= 4.0 + 1e-12);  // û's box is kept too
  // the bound is active (the paper's solution violates it), and costs tracking
  CHECK(max_samples >= 4.0 - 1e-9);
  CHECK(cs.tracking_cost >= cp.tracking_cost);
  // optimality from the dense D and dense rows of R_u: stationarity with λ >= 0
  const MatrixXd D = inv.design_matrix(Approach::constrained);
  const VectorXd b = inv.rhs(Approach::constrained, f);
  const long ell = s.control_points, m = inv.sample_times().size();
  const MatrixXd Ru = D.block(m, 0, m, ell) / std::sqrt(s.q2 * s.sample_step);
  VectorXd grad = D.transpose() * (D * cs.box.x - b);  // ∇ of ½‖Df − b‖²
  const VectorXd uk = Ru * cs.c_r;
  CHECK((uk.cwiseAbs().maxCoeff()) <= 4.0 + 1e-9);
  for (size_t j = 0; j < cs.ineq.active.size(); ++j) {
    const long k = cs.ineq.active[j];
    const double lam = cs.ineq.multipliers(static_cast<long>(j)), sig = cs.ineq.active_side[j] < 0 ? 1.0 : -1.0;
    CHECK(lam >= 0);
    if (k < m) {
      CHECK(std::abs(uk(k) - (sig > 0 ? -4.0 : 4.0)) <= 1e-9);
      grad.head(ell) -= lam * sig * Ru.row(k).transpose();
    } else {
      // û rows: the free û unknowns in order, skipping the pinned last one
      grad(ell + (k - m)) -= lam * sig;
    }
  }
  grad(ell - 1) = grad(2 * ell - 1) = 0;  // pinned unknowns carry no condition
  CAPTURE(grad.cwiseAbs().maxCoeff());
  CHECK(grad.cwiseAbs().maxCoeff() <= 1e-8 * (D.transpose() * b).cwiseAbs().maxCoeff());
}

TEST_CASE("EffortBound::samples on random loops: u(t_k) in the box by simulation, from rest and from a state") {
  flexinv::testing::Rng rng(flexinv::testing::seed() + 17);
  const int cases = flexinv::testing::count(4);
  for (int c = 0; c < cases; ++c) {
    const auto sys = random_loop(rng);
    PseudoSettings<double> s;
    s.control_points = 30 + 7 * c;
    s.transient_time = 8.0;
    s.sample_step = 0.01;
    s.q2 = flexinv::testing::uniform(rng, 0.5, 5);
    // the bound: u_max cuts 40 % off the unconstrained overshoot of u above ũ (a fast S-curve)
    const PseudoInverter<double> free_inv(sys, s);
    const flexinv::traj::SCurve<double> yd(0.0, 0.4, 0.0, 1.0);
    auto f = [&](double t) { return yd(t); };
    const auto fr = free_inv.solve(Approach::constrained, f, 1.0, 0.4);
    const double peak = flexinv::inversion::simulate(sys, fr, free_inv.sample_times()).u.maxCoeff();
    REQUIRE(peak > fr.u_ss + 0.1);
    const double u_hi = fr.u_ss + 0.6 * (peak - fr.u_ss), u_lo = -u_hi;
    s.u_min = u_lo;
    s.u_max = u_hi;
    s.effort_bound = flexinv::inversion::EffortBound::samples;
    const PseudoInverter<double> inv(sys, s);
    VectorXd x0 = VectorXd::Zero(sys.states());
    if (c % 2 == 1)
      for (long i = 0; i < x0.size(); ++i) x0(i) = flexinv::testing::uniform(rng, -0.05, 0.05);
    const auto sol = inv.solve(Approach::constrained, f, 1.0, 0.4, x0);
    CAPTURE(c, u_lo, u_hi, peak, sol.ineq.iterations, sol.ineq.message);
    REQUIRE(sol.ineq.status == flexinv::opt::LinearIneqStatus::optimal);
    const auto tr = flexinv::inversion::simulate(sys, sol, inv.sample_times(), x0);
    CHECK(tr.u.maxCoeff() <= u_hi + 1e-9 * std::max(1.0, u_hi));
    CHECK(tr.u.minCoeff() >= u_lo - 1e-9 * std::max(1.0, u_hi));
    CHECK(!sol.ineq.active.empty());  // the bounds matter (u or û at a bound)
    CHECK(std::abs(sol.max_abs_u - tr.u.cwiseAbs().maxCoeff()) <= 1e-9 * std::max(1.0, u_hi));
    CHECK(sol.c_u.maxCoeff() <= u_hi);
    CHECK(sol.c_u.minCoeff() >= u_lo);
    CHECK(std::abs(tr.y(tr.y.size() - 1) - 1.0) <= 0.05);
  }
}

TEST_CASE("required settings: l, t_t and t_s' have no default and a missing one is named") {
  const auto sys = small_loop();
  auto named = [&](const PseudoSettings<double>& s, const std::string& field) {
    try {
      PseudoInverter<double> inv(sys, s);
      FAIL("no error for a missing " << field);
    } catch (const flexinv::InvalidArgument& e) {
      CHECK_THAT(e.what(), Catch::Contains(field));
    }
  };
  PseudoSettings<double> s;
  s.control_points = 20;
  s.transient_time = 4.0;
  s.sample_step = 0.01;
  CHECK_NOTHROW(PseudoInverter<double>(sys, s));
  auto a = s;
  a.control_points = 0;
  named(a, "control_points");
  auto b = s;
  b.transient_time = 0;
  named(b, "transient_time");
  auto c = s;
  c.sample_step = 0;
  named(c, "sample_step");
  named(PseudoSettings<double>{}, "control_points");
}

TEST_CASE("clear errors: A1, A2, t_t <= t_s, too few control points, infeasible steady state") {
  const auto sys = small_loop();
  PseudoSettings<double> s;
  s.control_points = 12;
  s.transient_time = 3.0;
  s.sample_step = 0.01;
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
  // more control points than samples: D is rank deficient, refused by either factorization
  for (const auto fac : {flexinv::inversion::PseudoFactorization::dense, flexinv::inversion::PseudoFactorization::staged}) {
    PseudoSettings<double> many = s;
    many.transient_time = 0.2;  // 21 samples for 30 control points of û
    many.control_points = 30;
    many.factorization = fac;
    CHECK_THROWS_WITH(PseudoInverter<double>(sys, many), Catch::Contains("rank deficient"));
  }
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
  // a numerical outcome of the data: a status and a message, not an exception
  PseudoSolution<double> bad;
  REQUIRE_NOTHROW(bad = inv2.solve(Approach::constrained, step, 1.0, 0.5));
  CHECK(bad.status == PseudoStatus::infeasible);
  CHECK_FALSE(bad.ok());
  CHECK(std::string(to_string(bad.status)) == "infeasible");
  CHECK_THAT(bad.message, Catch::Contains("eq. (21)"));
  CHECK(std::abs(bad.u_ss) > tight.u_max);  // the reported steady state does leave the box
  CHECK(bad.c_r.size() == 0);               // nothing else computed
  const auto good = inv2.solve(Approach::constrained, step, 0.4, 0.5);
  CHECK(good.status == PseudoStatus::solved);
  CHECK(good.ok());
  CHECK(good.box.ok());
  // wrong shapes
  CHECK_THROWS_AS(PseudoInverter<double>(StateSpace<double>(sys.A, sys.B, sys.C.topRows(1), MatrixXd::Zero(1, 1)), s),
                  flexinv::DimensionError);
}

TEST_CASE("set-point switching (Remark 1): each transition starts from the state the last one left") {
  const auto sys = small_loop();
  PseudoSettings<double> s;
  s.control_points = 30;
  s.transient_time = 6.0;
  s.sample_step = 0.01;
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
