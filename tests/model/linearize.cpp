// Linearization about any configuration: first-order agreement of the
// nonlinear and linearized accelerations (error O(ε²)), dual-number and
// finite-difference paths agree, held-joint frequencies of beam links against
// the closed-form tip-mass frequency equation (solved here), the damped
// held-joint modes as the stiff-PD limit of the linearization, free-joint
// frequencies against eigenvalues of the linearized A and interlacing.

#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/linearize.hpp"
#include "flexinv/model/manipulator.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <utility>
#include <vector>
#include <cstdio>
#include <numbers>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::model;
namespace ft = flexinv::testing;

namespace {

constexpr double two_pi = 2 * std::numbers::pi;

// The same model seen only through the virtual interface (no inertia_t), so
// linearize() takes its finite-difference path.
class Opaque : public FlexibleModel {
 public:
  explicit Opaque(const FlexibleModel& m) : m_(m) {}
  int joints() const override { return m_.joints(); }
  int deformations() const override { return m_.deformations(); }
  MatrixXd inertia(const VectorXd& q) const override { return m_.inertia(q); }
  VectorXd bias(const VectorXd& q, const VectorXd& v) const override { return m_.bias(q, v); }
  MatrixXd stiffness() const override { return m_.stiffness(); }
  MatrixXd damping() const override { return m_.damping(); }
  MatrixXd input_map() const override { return m_.input_map(); }
  MatrixXd output_map() const override { return m_.output_map(); }

 private:
  const FlexibleModel& m_;
};

VectorXd random_vec(ft::Rng& rng, int n, double lo, double hi) {
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = ft::uniform(rng, lo, hi);
  return v;
}

// Sorted moduli of the eigenvalues of A whose modulus exceeds `floor`.
VectorXd eigen_moduli(const MatrixXd& a, double floor) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(a).eigenvalues();
  std::vector<double> m;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (std::abs(ev(i)) > floor) m.push_back(std::abs(ev(i)));
  std::sort(m.begin(), m.end());
  return Eigen::Map<VectorXd>(m.data(), static_cast<Eigen::Index>(m.size()));
}

}  // namespace

TEST_CASE("Linearized and nonlinear accelerations agree to first order") {
  const auto seed = ft::seed(3);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    const int n = arm.dofs();
    for (int trial = 0; trial < ft::count(20); ++trial) {
      VectorXd q0 = random_vec(rng, n, -3.0, 3.0);
      q0.tail(2) = random_vec(rng, 2, -0.02, 0.02);
      const VectorXd v0 = random_vec(rng, n, -2.0, 2.0);
      const VectorXd u0 = random_vec(rng, 2, -5.0, 5.0);
      const VectorXd dq = random_vec(rng, n, -1.0, 1.0), dv = random_vec(rng, n, -1.0, 1.0);
      const VectorXd du = random_vec(rng, 2, -1.0, 1.0);
      CAPTURE(trial, q0.transpose(), v0.transpose(), u0.transpose());
      const Linearization lin = linearize(arm, q0, v0, u0);
      REQUIRE(lin.derivatives_exact);
      VectorXd dx(2 * n);
      dx << dq, dv;
      auto err = [&](double eps) {
        const VectorXd nl = arm.acceleration(q0 + eps * dq, v0 + eps * dv, u0 + eps * du);
        const VectorXd li = lin.qddot0 + eps * (lin.system.A.bottomRows(n) * dx +
                                                lin.system.B.bottomRows(n) * du);
        return (nl - li).norm();
      };
      const double e1 = err(1e-3), e2 = err(5e-4), e3 = err(2.5e-4);
      CAPTURE(e1, e2, e3);
      // Second-order remainder: halving ε divides the error by 4.
      CHECK(e1 / e2 == Approx(4.0).margin(0.3));
      CHECK(e2 / e3 == Approx(4.0).margin(0.3));
      // and it is small against the first-order change itself.
      const double first = 1e-3 * (lin.system.A.bottomRows(n) * dx).norm();
      CHECK(e1 < 1e-2 * first);
      // The top rows are exact: d(q - q0)/dt = q̇.
      CHECK((lin.system.A.topRightCorner(n, n) - MatrixXd::Identity(n, n)).norm() == 0.0);
      CHECK((lin.drift.head(n) - v0).norm() == 0.0);
    }
  }
}

TEST_CASE("Dual-number and finite-difference linearizations agree") {
  const LumpedArm arm = flexarm();
  const Opaque opaque(arm);
  VectorXd q0(4), v0(4), u0(2);
  q0 << 0.4, -1.1, 0.01, -0.005;
  v0 << 0.8, -1.5, 0.3, 0.9;
  u0 << 1.0, -2.0;
  const Linearization a = linearize(arm, q0, v0, u0);
  const Linearization b = linearize(opaque, q0, v0, u0);
  REQUIRE(a.derivatives_exact);
  REQUIRE_FALSE(b.derivatives_exact);
  const double scale = a.system.A.cwiseAbs().maxCoeff();
  CHECK((a.system.A - b.system.A).cwiseAbs().maxCoeff() < 1e-6 * scale);
  CHECK((a.system.B - b.system.B).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((a.system.C - arm.output_map() * MatrixXd::Identity(4, 8)).norm() == 0.0);
}

namespace {

// Clamped beam (EI, γ, L) with a tip mass M and rotary inertia J: the roots
// λ = βL of the 2×2 boundary determinant at x = L,
//   EI w″(L) − J ω² w′(L) = 0,   EI w‴(L) + M ω² w(L) = 0,
// for w = a (cosh βx − cos βx) + b (sinh βx − sin βx) (clamped at 0), with
// ω² = β⁴ EI/γ. Written here from the boundary conditions (sign-change scan +
// bisection on the determinant scaled by 1/cosh² λ), independently of
// model/beam.hpp's root finder. Returns the first n ω (rad/s).
std::vector<double> tip_mass_frequencies(double ei, double gamma, double len, double M, double J,
                                         int n) {
  auto det = [&](double lam) {
    const double b = lam / len, w2 = b * b * b * b * ei / gamma;
    const double ch = std::cosh(lam), sh = std::sinh(lam), c = std::cos(lam), s = std::sin(lam);
    // derivatives of u1 = cosh − cos and u2 = sinh − sin at x = L
    const double u1 = ch - c, u1p = b * (sh + s), u1pp = b * b * (ch + c), u1ppp = b * b * b * (sh - s);
    const double u2 = sh - s, u2p = b * (ch - c), u2pp = b * b * (sh + s), u2ppp = b * b * b * (ch + c);
    const double r11 = ei * u1pp - J * w2 * u1p, r12 = ei * u2pp - J * w2 * u2p;
    const double r21 = ei * u1ppp + M * w2 * u1, r22 = ei * u2ppp + M * w2 * u2;
    return (r11 * r22 - r12 * r21) / (ch * ch * ei * ei * b * b * b * b * b);
  };
  std::vector<double> w;
  const double step = 1e-3;
  double flo = det(step);
  for (double hi = 2 * step; static_cast<int>(w.size()) < n; hi += step) {
    const double fhi = det(hi);
    if ((flo < 0) != (fhi < 0)) {
      double a = hi - step, b = hi, fa = flo;
      for (int it = 0; it < 200 && b - a > 1e-15 * b; ++it) {
        const double m = 0.5 * (a + b), fm = det(m);
        if ((fm < 0) == (fa < 0)) {
          a = m;
          fa = fm;
        } else {
          b = m;
        }
      }
      const double lam = 0.5 * (a + b);
      w.push_back(lam * lam / (len * len) * std::sqrt(ei / gamma));
    }
    flo = fhi;
  }
  return w;
}

Manipulator one_link(int modes, ModeShapes shapes, double M, double J) {
  ManipulatorParameters p;
  LinkParameters l;
  l.length = 0.8;
  l.mass = 1.6;
  l.flexible = true;
  l.modes = modes;
  l.flexural_rigidity = 30.0;
  l.damping_ratio = VectorXd::Constant(modes, 0.02);
  l.hub_inertia = 0.05;
  p.links = {l};
  p.payload_mass = M;
  p.payload_inertia = J;
  p.mode_shapes = shapes;
  return Manipulator(p);
}

}  // namespace

TEST_CASE("Held-joint frequencies of a beam link against the tip-mass frequency equation") {
  // Independent route: the roots of the boundary determinant above. Two
  // model paths: exact tip-mass assumed modes (quadrature of the link
  // integrals; equal to rounding), and clamped-free modes, whose held-joint
  // eigenvalues are a Rayleigh–Ritz approximation of the payload-loaded beam:
  // above the exact ones and decreasing as modes are added.
  const double ei = 30.0, gamma = 1.6 / 0.8, len = 0.8;
  for (const auto& [M, J] : {std::pair{0.0, 0.0}, std::pair{0.4, 0.0}, std::pair{0.4, 0.006},
                             std::pair{2.0, 0.02}}) {
    CAPTURE(M, J);
    const std::vector<double> exact = tip_mass_frequencies(ei, gamma, len, M, J, 4);
    VectorXd q0 = VectorXd::Zero(5);
    q0(0) = 0.4;
    const VectorXd w_tm = natural_frequencies(one_link(4, ModeShapes::tip_mass, M, J), q0,
                                              JointCondition::held);
    for (int i = 0; i < 4; ++i)
      CHECK(w_tm(i) == Approx(exact[static_cast<std::size_t>(i)]).epsilon(1e-9));
    VectorXd previous = VectorXd::Constant(2, 1e300);
    for (int modes : {2, 4, 8}) {
      VectorXd q = VectorXd::Zero(1 + modes);
      q(0) = -1.1;
      const VectorXd w = natural_frequencies(one_link(modes, ModeShapes::clamped_free, M, J), q,
                                             JointCondition::held);
      CAPTURE(modes, w.transpose());
      for (int i = 0; i < 2; ++i) {
        CHECK(w(i) >= exact[static_cast<std::size_t>(i)] * (1 - 1e-12));
        CHECK(w(i) <= previous(i) * (1 + 1e-12));
      }
      previous = w.head(2);
    }
    // Eight clamped-free modes bring the first frequency within 1 % (the
    // tip shear these modes lack converges slowly).
    CHECK(previous(0) == Approx(exact[0]).epsilon(1e-2));
  }
}

TEST_CASE("Damped held-joint modes as the stiff-PD limit of the linearization") {
  // The held-joint damped modes λ = −ζω ± iω√(1−ζ²) seen through
  // linearize(): a joint PD of growing stiffness k_p (k_d = 0.2√k_p) clamps
  // the joint in the limit, so the closed-loop eigenvalues nearest the beam's
  // modes converge to the held ones. A is built by dual numbers from B(q) and
  // c(q, q̇); the limit comes from the tip-mass frequency equation above and
  // the ζ = 0.02 the link was given.
  const Manipulator arm = one_link(4, ModeShapes::tip_mass, 0.4, 0.006);
  const std::vector<double> w = tip_mass_frequencies(30.0, 2.0, 0.8, 0.4, 0.006, 2);
  VectorXd q0 = VectorXd::Zero(5);
  q0(0) = 0.9;
  const Linearization lin = linearize(arm, q0);
  double previous_err = 1e300;
  for (double kp : {1e4, 1e6, 1e8}) {
    MatrixXd fb = MatrixXd::Zero(1, 10);
    fb(0, 0) = kp;
    fb(0, 5) = 0.2 * std::sqrt(kp);
    const Eigen::VectorXcd ev =
        Eigen::EigenSolver<MatrixXd>(lin.system.A - lin.system.B * fb).eigenvalues();
    double err = 0;
    for (int mode = 0; mode < 2; ++mode) {
      const double wm = w[static_cast<std::size_t>(mode)];
      const std::complex<double> target(-0.02 * wm, wm * std::sqrt(1 - 0.02 * 0.02));
      double best = 1e300;
      for (Eigen::Index i = 0; i < ev.size(); ++i) best = std::min(best, std::abs(ev(i) - target));
      err = std::max(err, best / std::abs(target));
    }
    CAPTURE(kp, err);
    CHECK(err < previous_err);
    previous_err = err;
  }
  CHECK(previous_err < 1e-4);
}

TEST_CASE("Free-joint frequencies: eigenvalues of the undamped linearization, interlacing") {
  auto p = flexarm_parameters();
  p.damping_ratio.setZero();
  const LumpedArm arm(p);
  for (double t2 : {0.0, 0.9, 2.2}) {
    VectorXd q0 = VectorXd::Zero(4);
    q0(1) = t2;
    CAPTURE(t2);
    const VectorXd free = natural_frequencies(arm, q0, JointCondition::free);
    const VectorXd held = natural_frequencies(arm, q0, JointCondition::held);
    const VectorXd motors = natural_frequencies(arm, q0, JointCondition::motors_held);
    REQUIRE(free.size() == 2);
    REQUIRE(motors.size() == 2);
    // Independent path: the undamped, unforced linearization's eigenvalues ±iω.
    const VectorXd w = eigen_moduli(linearize(arm, q0).system.A, 1e-3);
    REQUIRE(w.size() == 4);  // two pairs; the rigid-body zeros are dropped
    CHECK(w(0) == Approx(free(0)).epsilon(1e-9));
    CHECK(w(2) == Approx(free(1)).epsilon(1e-9));
    // Interlacing (Rayleigh): the free system has two rigid-body zeros more
    // than either constrained one, so each constrained flexible frequency is
    // at most the free one of the same rank.
    CHECK(held(0) <= free(0));
    CHECK(held(1) <= free(1));
    CHECK(motors(0) <= free(0));
    CHECK(motors(1) <= free(1));
  }
  // With G = [I; 0] the motor angles are the joint coordinates.
  p.slope_at_base.setZero();
  const LumpedArm plain(p);
  const VectorXd q0 = VectorXd::Zero(4);
  const VectorXd a = natural_frequencies(plain, q0, JointCondition::held);
  const VectorXd b = natural_frequencies(plain, q0, JointCondition::motors_held);
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-9 * a.maxCoeff());
}

TEST_CASE("Linearize rejects bad points") {
  const LumpedArm arm = flexarm();
  CHECK_THROWS_AS(linearize(arm, VectorXd::Zero(3)), flexinv::DimensionError);
  VectorXd q = VectorXd::Zero(4);
  q(0) = std::nan("");
  CHECK_THROWS_WITH(linearize(arm, q), Catch::Contains("q0"));
  CHECK_THROWS_AS(linearize(arm, VectorXd::Zero(4), VectorXd::Zero(4), VectorXd::Zero(3)),
                  flexinv::DimensionError);
}

TEST_CASE("FLEXARM frequency report", "[.][report]") {
  // Run with "[report]" to print the table quoted in docs/models_manipulator.md.
  const LumpedArm arm = flexarm();
  for (double t2 : {0.0, std::numbers::pi / 2, std::numbers::pi}) {
    VectorXd q0 = VectorXd::Zero(4);
    q0(1) = t2;
    const VectorXd h = natural_frequencies(arm, q0, JointCondition::held) / two_pi;
    const VectorXd f = natural_frequencies(arm, q0, JointCondition::free) / two_pi;
    const VectorXd m = natural_frequencies(arm, q0, JointCondition::motors_held) / two_pi;
    // Joint PD of De Luca, Panzieri & Ulivi sect. 4 (F_P = 100, 130; F_D = 6, 8)
    // on the motor angles Gᵀq: u = −F_P Gᵀ q − F_D Gᵀ q̇.
    const Linearization lin = linearize(arm, q0);
    const MatrixXd gt = arm.input_map().transpose();
    MatrixXd fb = MatrixXd::Zero(2, 8);
    fb.leftCols(4) = Eigen::Vector2d(100, 130).asDiagonal() * gt;
    fb.rightCols(4) = Eigen::Vector2d(6, 8).asDiagonal() * gt;
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(lin.system.A - lin.system.B * fb).eigenvalues();
    std::printf("theta2 = %.4f: held %.4f %.4f Hz | free %.4f %.4f Hz | motors held %.4f %.4f Hz\n",
                t2, h(0), h(1), f(0), f(1), m(0), m(1));
    std::printf("  PD closed loop eigenvalues (|lambda|/2pi Hz, zeta):");
    for (Eigen::Index i = 0; i < ev.size(); ++i)
      if (ev(i).imag() > 0)
        std::printf(" (%.4f, %.4f)", std::abs(ev(i)) / two_pi, -ev(i).real() / std::abs(ev(i)));
    std::printf("\n");
    // The same gains on the model coordinates θ (u = −F_P θ − F_D θ̇).
    MatrixXd ft = MatrixXd::Zero(2, 8);
    ft(0, 0) = 100;
    ft(1, 1) = 130;
    ft(0, 4) = 6;
    ft(1, 5) = 8;
    const Eigen::VectorXcd et = Eigen::EigenSolver<MatrixXd>(lin.system.A - lin.system.B * ft).eigenvalues();
    std::printf("  PD on theta, eigenvalues (Hz, zeta):");
    for (Eigen::Index i = 0; i < et.size(); ++i)
      if (et(i).imag() > 0)
        std::printf(" (%.4f, %.4f)", std::abs(et(i)) / two_pi, -et(i).real() / std::abs(et(i)));
    std::printf("\n");
  }
}
