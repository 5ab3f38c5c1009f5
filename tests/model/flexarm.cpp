// FLEXARM preset and the lumped two-link model: B symmetric positive definite,
// Ḃ − 2C skew-symmetric (Ḃ by finite differences), c(q, q̇) against the
// Euler–Lagrange equations evaluated by finite differences of the kinetic
// energy, the modes with the joints held, the preset file, bad parameters.

#include "flexinv/model/flexarm.hpp"
#include "flexinv/scenario/arm.hpp"
#include "flexinv/sim/simulate.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::model;
using flexinv::scenario::load_lumped_model;
using flexinv::scenario::lumped_parameters_from_json;
using flexinv::scenario::to_json;
namespace ft = flexinv::testing;

namespace {

// A random configuration with physically small deformations (tip deflection
// |Σ φ_i(ℓ2) δ_i| well under 0.1 m), joint angles anywhere.
VectorXd random_q(ft::Rng& rng, int n) {
  VectorXd q(n);
  q(0) = ft::uniform(rng, -std::numbers::pi, std::numbers::pi);
  q(1) = ft::uniform(rng, -std::numbers::pi, std::numbers::pi);
  for (int i = 2; i < n; ++i) q(i) = ft::uniform(rng, -0.03, 0.03);
  return q;
}

VectorXd random_qdot(ft::Rng& rng, int n) {
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = ft::uniform(rng, -3.0, 3.0);
  return v;
}

// dB/ds of B(q + s v) at s = 0 by the fourth-order central difference
// (an independent path from the dual numbers that build C).
MatrixXd bdot_fd(const LumpedArm& m, const VectorXd& q, const VectorXd& v) {
  const double h = 1e-3;
  return (8.0 * (m.inertia(q + h * v) - m.inertia(q - h * v)) -
          (m.inertia(q + 2 * h * v) - m.inertia(q - 2 * h * v))) /
         (12.0 * h);
}

double kinetic(const LumpedArm& m, const VectorXd& q, const VectorXd& qdot) {
  return 0.5 * qdot.dot(m.inertia(q) * qdot);
}

// c = d/dt(∂T/∂q̇) − ∂T/∂q at q̈ = 0, every derivative of the scalar T by
// fourth-order central differences.
VectorXd lagrange_bias_fd(const LumpedArm& m, const VectorXd& q, const VectorXd& qdot) {
  const int n = m.dofs();
  const double h = 1e-3;
  auto d4 = [&](auto&& f) { return (8.0 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12.0 * h); };
  VectorXd c(n);
  for (int i = 0; i < n; ++i) {
    const VectorXd ei = VectorXd::Unit(n, i);
    // ∂T/∂q̇_i along the motion q(s) = q + s q̇ (q̈ = 0), differentiated in s.
    auto p_i = [&](double s) {
      return d4([&](double e) { return kinetic(m, q + s * qdot, qdot + e * ei); });
    };
    const double dpdt = d4(p_i);
    const double dTdq = d4([&](double e) { return kinetic(m, q + e * ei, qdot); });
    c(i) = dpdt - dTdq;
  }
  return c;
}

}  // namespace

TEST_CASE("FLEXARM inertia is symmetric positive definite at random q") {
  const auto seed = ft::seed();
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    for (int trial = 0; trial < ft::count(200); ++trial) {
      const VectorXd q = random_q(rng, arm.dofs());
      CAPTURE(trial, q.transpose());
      const MatrixXd b = arm.inertia(q);
      REQUIRE(b.rows() == 4);
      CHECK((b - b.transpose()).cwiseAbs().maxCoeff() == 0.0);
      const double lmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(b).eigenvalues().minCoeff();
      CHECK(lmin > 1e-3);
    }
  }
}

TEST_CASE("FLEXARM: Bdot - 2C is skew-symmetric and c = C qdot") {
  const auto seed = ft::seed(7);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    for (int trial = 0; trial < ft::count(100); ++trial) {
      const VectorXd q = random_q(rng, arm.dofs());
      const VectorXd qd = random_qdot(rng, arm.dofs());
      CAPTURE(trial, q.transpose(), qd.transpose());
      const MatrixXd n = bdot_fd(arm, q, qd) - 2.0 * arm.christoffel(q, qd);
      CHECK((n + n.transpose()).cwiseAbs().maxCoeff() < 1e-10);
      CHECK((arm.christoffel(q, qd) * qd - arm.bias(q, qd)).cwiseAbs().maxCoeff() < 1e-13);
    }
  }
}

TEST_CASE("FLEXARM: Christoffel c(q, qdot) matches Euler-Lagrange by finite differences") {
  const auto seed = ft::seed(11);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    for (int trial = 0; trial < ft::count(30); ++trial) {
      const VectorXd q = random_q(rng, arm.dofs());
      const VectorXd qd = random_qdot(rng, arm.dofs());
      CAPTURE(trial, q.transpose(), qd.transpose());
      const VectorXd c = arm.bias(q, qd);
      const VectorXd c_fd = lagrange_bias_fd(arm, q, qd);
      CHECK((c - c_fd).cwiseAbs().maxCoeff() < 1e-8 * (1.0 + c_fd.cwiseAbs().maxCoeff()));
    }
  }
}

TEST_CASE("FLEXARM: hand-derived centrifugal terms of the rigid part") {
  // With δ = δ̇ = 0 the rigid two-link terms are the textbook ones,
  // c1 = −h3 sin θ2 (2 θ̇1 θ̇2 + θ̇2²), c2 = h3 sin θ2 θ̇1²; the δ rows derived
  // by hand from b1δ = h cos θ2 and the δ terms of b11, b12.
  const LumpedArm arm = flexarm(InertiaForm::full);
  const double t2 = 0.7, w1 = 1.3, w2 = -0.4;
  VectorXd q = VectorXd::Zero(4), qd = VectorXd::Zero(4);
  q(1) = t2;
  qd(0) = w1;
  qd(1) = w2;
  const VectorXd c = arm.bias(q, qd);
  const double h3 = 0.195, s = std::sin(t2);
  CHECK(c(0) == Approx(-h3 * s * (2 * w1 * w2 + w2 * w2)).epsilon(1e-13));
  CHECK(c(1) == Approx(h3 * s * w1 * w1).epsilon(1e-13));
  // c_δi = d/dt(b_1δi θ̇1) − ½ ∂(q̇ᵀBq̇)/∂δ_i = −h_i s θ̇2 θ̇1 + h_i s (θ̇1² + θ̇1 θ̇2)
  //      = h_i sin θ2 θ̇1².
  CHECK(c(2) == Approx(0.336 * s * w1 * w1).epsilon(1e-13));
  CHECK(c(3) == Approx(0.126 * s * w1 * w1).epsilon(1e-13));
  // Under Assumption 3 B does not depend on δ, so c_δ = −½ ∂T/∂δ vanishes
  // apart from d/dt(b_1δ θ̇1) = −h_i s θ̇1 θ̇2.
  const VectorXd c3 = flexarm(InertiaForm::undeformed).bias(q, qd);
  CHECK(c3(2) == Approx(-0.336 * s * w1 * w2).epsilon(1e-13));
}

TEST_CASE("FLEXARM: held-joint modes seen in a CVODE free vibration (frequency and decay)") {
  // The joints are held by the simulator's prescribed-motion mode (θ ≡ θ0,
  // the torques solved at every instant through [B Z, −G]) and the forearm is
  // released from a deformation along one coordinate. The frequency and the
  // damping are then measured from the nonlinear time response — interpolated
  // zero crossings and successive peak ratios (logarithmic decrement) — not
  // read from the coefficients: a path through the inertia coupling, the
  // Christoffel/energy forces, the input map and CVODE.
  const LumpedArm arm = flexarm();
  const auto& p = arm.parameters();
  for (double t2 : {0.0, 1.0, 2.5}) {
    for (int mode = 0; mode < 2; ++mode) {
      const double f_expected = p.frequency_hz(mode), zeta = p.damping_ratio(mode);
      const double fd = f_expected * std::sqrt(1 - zeta * zeta);
      const double periods = mode == 0 ? 6.0 : 15.0;
      const int per_period = 400;
      const int samples = static_cast<int>(periods * per_period);
      const VectorXd times = VectorXd::LinSpaced(samples + 1, 0.0, periods / fd);
      flexinv::sim::JointMotion hold;
      hold.theta = [t2](double) { return VectorXd((VectorXd(2) << 0.3, t2).finished()); };
      hold.theta_dot = [](double) { return VectorXd(VectorXd::Zero(2)); };
      hold.theta_ddot = [](double) { return VectorXd(VectorXd::Zero(2)); };
      flexinv::sim::InitialState x0;
      x0.q = VectorXd::Zero(4);
      x0.q(0) = 0.3;
      x0.q(1) = t2;
      x0.q(2 + mode) = 1e-4;  // small: the linear frequency
      x0.qdot = VectorXd::Zero(4);
      flexinv::sim::CvodeSettings s;
      s.rtol = 1e-11;
      s.atol = 1e-15;
      const auto tr = flexinv::sim::simulate(arm, hold, x0, times, s);
      const VectorXd d = tr.q.row(2 + mode).transpose();
      // Zero crossings by linear interpolation between samples.
      std::vector<double> zc;
      for (Eigen::Index k = 1; k < d.size(); ++k)
        if ((d(k - 1) < 0) != (d(k) < 0))
          zc.push_back(times(k - 1) + (times(k) - times(k - 1)) * d(k - 1) / (d(k - 1) - d(k)));
      REQUIRE(zc.size() >= 10);
      const double half_period = (zc.back() - zc.front()) / static_cast<double>(zc.size() - 1);
      const double f_measured = 1.0 / (2 * half_period);
      // Logarithmic decrement over whole periods: |δ| at t = k T_d from the start.
      const double td = 1.0 / f_measured;
      const int whole = static_cast<int>(periods) - 1;
      auto at = [&](double t) {
        const double u = t / (times(1) - times(0));
        const auto k = static_cast<Eigen::Index>(u);
        return d(k) + (u - static_cast<double>(k)) * (d(k + 1) - d(k));
      };
      const double decrement = std::log(at(0.0) / at(whole * td)) / whole;
      const double zeta_measured = decrement / std::sqrt(4 * std::numbers::pi * std::numbers::pi +
                                                         decrement * decrement);
      CAPTURE(t2, mode, f_measured, zeta_measured, zc.size());
      // Interpolation error of crossings with 400 samples per period is far
      // below 1e-6 relative; CVODE at rtol 1e-11 likewise.
      CHECK(f_measured == Approx(fd).epsilon(1e-6));
      CHECK(zeta_measured == Approx(zeta).epsilon(1e-4));
      // The other mode stays at rest: B_δδ = I and K diagonal decouple them.
      CHECK(tr.q.row(3 - mode).cwiseAbs().maxCoeff() < 1e-12);
    }
  }
}

TEST_CASE("FLEXARM: maps and preset file") {
  const LumpedArm arm = flexarm();
  const MatrixXd g = arm.input_map();
  REQUIRE(g.rows() == 4);
  REQUIRE(g.cols() == 2);
  CHECK(g(2, 1) == 5.74);
  CHECK(g(3, 1) == 11.64);
  CHECK(g(2, 0) == 0.0);
  const MatrixXd phi = arm.output_map();
  CHECK(phi(1, 2) == Approx(-1.446 / 0.7));
  CHECK(phi(1, 3) == Approx(1.369 / 0.7));
  CHECK(phi(0, 2) == 0.0);
  VectorXd q(4);
  q << 0.1, 0.2, 0.01, -0.02;
  CHECK((arm.joint_angle_map() * q)(1) == Approx(0.2 + 5.74 * 0.01 - 11.64 * 0.02));
  // Tip position against the planar geometry at a straight forearm.
  q << 0.3, 0.4, 0.0, 0.0;
  const Eigen::Vector2d tip = arm.tip_position(q);
  CHECK(tip(0) == Approx(0.3 * std::cos(0.3) + 0.7 * std::cos(0.7)));
  CHECK(tip(1) == Approx(0.3 * std::sin(0.3) + 0.7 * std::sin(0.7)));

  const LumpedArm file = load_lumped_model(FLEXINV_SOURCE_DIR "/scenarios/flexarm.json");
  const auto& a = file.parameters();
  const auto b = flexarm_parameters();
  CHECK(a.J1 == b.J1);
  CHECK(a.J2 == b.J2);
  CHECK(a.h3 == b.h3);
  CHECK(a.h == b.h);
  CHECK(a.frequency_hz == b.frequency_hz);
  CHECK(a.damping_ratio == b.damping_ratio);
  CHECK(a.slope_at_base == b.slope_at_base);
  CHECK(a.tip == b.tip);
  CHECK(a.l1 == b.l1);
  CHECK(a.l2 == b.l2);
  CHECK(a.inertia_form == InertiaForm::full);
  // Round trip through JSON.
  const auto c = lumped_parameters_from_json(to_json(b), "round trip");
  CHECK(c.h == b.h);
  CHECK(c.tip == b.tip);
}

TEST_CASE("Lumped arm: bad parameters throw clear errors") {
  using flexinv::InvalidArgument;
  auto p = flexarm_parameters();
  p.J2 = -0.25;
  CHECK_THROWS_WITH(LumpedArm(p), Catch::Contains("J2") && Catch::Contains("-0.25"));
  p = flexarm_parameters();
  p.l2 = 0.0;
  CHECK_THROWS_AS(LumpedArm(p), InvalidArgument);
  p = flexarm_parameters();
  p.frequency_hz(1) = std::nan("");
  CHECK_THROWS_WITH(LumpedArm(p), Catch::Contains("frequency_hz[1]"));
  p = flexarm_parameters();
  p.h.resize(0);
  CHECK_THROWS_WITH(LumpedArm(p), Catch::Contains("0 modes"));
  p = flexarm_parameters();
  p.tip.resize(3);
  CHECK_THROWS_AS(LumpedArm(p), flexinv::DimensionError);
  p = flexarm_parameters();
  p.h3 = 0.5;  // J1 J2 < h3²: not positive definite
  CHECK_THROWS_WITH(LumpedArm(p), Catch::Contains("positive definite"));
  const LumpedArm arm = flexarm();
  CHECK_THROWS_AS(arm.inertia(VectorXd::Zero(3)), flexinv::DimensionError);
  VectorXd q = VectorXd::Zero(4);
  q(2) = std::nan("");
  CHECK_THROWS_AS(arm.bias(q, VectorXd::Zero(4)), InvalidArgument);
  CHECK_THROWS_AS(load_lumped_model(FLEXINV_SOURCE_DIR "/scenarios/no_such_file.json"),
                  flexinv::ScenarioError);
}

TEST_CASE("FLEXARM: written-out, energy-route and Christoffel forces, exact derivatives") {
  // B q̈ + c written out (the default), from the Euler–Lagrange equations of
  // the kinetic energy by nested duals, and from the Christoffel symbols of B
  // by dual numbers: three routes; the exact
  // derivatives of B q̈ + c against fourth-order central differences.
  const auto seed = ft::seed(31);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    for (int trial = 0; trial < ft::count(20); ++trial) {
      const VectorXd q = random_q(rng, 4), v = random_qdot(rng, 4), a = random_qdot(rng, 4);
      CAPTURE(trial, q.transpose(), v.transpose());
      CHECK(arm.kinetic_energy_t(q, v) == Approx(kinetic(arm, q, v)).epsilon(1e-14));
      const VectorXd c = arm.bias(q, v), c_chr = arm.christoffel_bias_t<double>(q, v);
      CHECK((c - c_chr).cwiseAbs().maxCoeff() < 1e-13 * (1.0 + c_chr.cwiseAbs().maxCoeff()));
      // B q̈ + c written out, by the energy route, by B + the Christoffel form.
      const VectorXd f = arm.forces_t<double>(q, v, a), f_chr = arm.inertia(q) * a + c_chr;
      CHECK((f - f_chr).cwiseAbs().maxCoeff() < 1e-13 * (1.0 + f_chr.cwiseAbs().maxCoeff()));
      const VectorXd f_en = arm.energy_forces_t<double>(q, v, a);
      CHECK((f_en - f_chr).cwiseAbs().maxCoeff() < 1e-13 * (1.0 + f_chr.cwiseAbs().maxCoeff()));
      MatrixXd dfdq, dcdv;
      REQUIRE(arm.force_derivatives(q, v, a, dfdq, dcdv));
      const double h = 1e-3;
      for (int k = 0; k < 4; ++k) {
        const VectorXd ek = VectorXd::Unit(4, k);
        auto f = [&](double s) { return VectorXd(arm.inertia(q + s * ek) * a + arm.bias(q + s * ek, v)); };
        const VectorXd fq = (8.0 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12.0 * h);
        auto g = [&](double s) { return arm.bias(q, v + s * ek); };
        const VectorXd fv = (g(h) - g(-h)) / (2 * h);  // exact for a quadratic in q̇
        CHECK((dfdq.col(k) - fq).cwiseAbs().maxCoeff() < 1e-9 * (1.0 + fq.cwiseAbs().maxCoeff()));
        CHECK((dcdv.col(k) - fv).cwiseAbs().maxCoeff() < 1e-11 * (1.0 + fv.cwiseAbs().maxCoeff()));
      }
    }
  }
}

TEST_CASE("FLEXARM: inertia_into and bias_into write B and c in place, equal to inertia() and bias()") {
  // The simulator's right-hand side calls the in-place forms at every step;
  // they must be the same numbers as the allocating ones (which the tests
  // above check against the Christoffel form and Euler–Lagrange), whatever
  // the output buffers held, and must check q like them.
  const auto seed = ft::seed();
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const LumpedArm arm = flexarm(form);
    const flexinv::model::FlexibleModel& base = arm;
    MatrixXd b = MatrixXd::Constant(7, 3, 99.0);  // wrong size and stale values
    VectorXd c = VectorXd::Constant(2, -5.0);
    for (int trial = 0; trial < ft::count(100); ++trial) {
      const VectorXd q = random_q(rng, arm.dofs()), qd = random_q(rng, arm.dofs());
      CAPTURE(trial);
      base.inertia_into(q, b);
      base.bias_into(q, qd, c);
      CHECK((b - arm.inertia(q)).cwiseAbs().maxCoeff() == 0.0);
      CHECK((c - arm.bias(q, qd)).cwiseAbs().maxCoeff() == 0.0);
    }
    VectorXd bad = VectorXd::Zero(4);
    bad(2) = std::nan("");
    CHECK_THROWS_AS(base.inertia_into(bad, b), flexinv::InvalidArgument);
    CHECK_THROWS_AS(base.bias_into(VectorXd::Zero(4), bad, c), flexinv::InvalidArgument);
  }
}
