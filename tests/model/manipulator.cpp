// N-link planar flexible manipulator built from beams: B symmetric positive
// definite; ½ q̇ᵀ B q̇ equal to the kinetic energy integrated over the links
// with point velocities from finite differences of positions (an independent
// kinematics written here); Ḃ − 2C skew-symmetric (Ḃ by finite differences);
// c against Euler–Lagrange by finite differences; one rigid link J ω̇ = τ;
// one flexible link whose clamped frequencies are the beam's ω_i; bad input.

#include "flexinv/model/beam.hpp"
#include "flexinv/model/linearize.hpp"
#include "flexinv/model/manipulator.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using namespace flexinv::model;
namespace ft = flexinv::testing;

namespace {

ManipulatorParameters three_links(InertiaForm form, ModeShapes shapes) {
  ManipulatorParameters p;
  LinkParameters a;  // rigid upper arm with a heavy hub
  a.length = 0.4;
  a.mass = 2.0;
  a.hub_inertia = 0.05;
  LinkParameters b;  // flexible, two modes
  b.length = 0.7;
  b.mass = 1.8;
  b.flexible = true;
  b.modes = 2;
  b.flexural_rigidity = 20.0;
  b.damping_ratio = VectorXd::Constant(2, 0.02);
  b.hub_inertia = 0.01;
  b.hub_mass = 1.0;
  LinkParameters c;  // flexible, three modes
  c.length = 0.5;
  c.mass = 0.6;
  c.flexible = true;
  c.modes = 3;
  c.flexural_rigidity = 8.0;
  c.hub_inertia = 0.004;
  c.hub_mass = 0.5;
  p.links = {a, b, c};
  p.payload_mass = 0.3;
  p.payload_inertia = 0.002;
  p.inertia_form = form;
  p.mode_shapes = shapes;
  return p;
}

// Independent forward kinematics: the beams of every flexible link, built
// here as the model documents (clamped, tip mass = next hub / payload).
struct Kinematics {
  ManipulatorParameters p;
  std::vector<std::optional<BeamModes>> beams;

  explicit Kinematics(const ManipulatorParameters& pp) : p(pp) {
    for (std::size_t i = 0; i < p.links.size(); ++i) {
      const LinkParameters& l = p.links[i];
      if (!l.flexible) {
        beams.emplace_back();
        continue;
      }
      BeamParameters bp{l.length, l.mass / l.length, l.flexural_rigidity, 0.0, 0.0};
      if (p.mode_shapes == ModeShapes::tip_mass) {
        const bool last = i + 1 == p.links.size();
        bp.tip_mass = last ? p.payload_mass : p.links[i + 1].hub_mass;
        bp.tip_inertia = last ? p.payload_inertia : p.links[i + 1].hub_inertia;
      }
      beams.emplace_back(BeamModes(bp, l.modes));
    }
  }
  // Position of point x of link i and the absolute angle of the material
  // tangent there (for hubs: x = 0; payload: x = ℓ of the last link).
  void at(const VectorXd& q, int i, double x, Eigen::Vector2d& pos, double& angle) const {
    Eigen::Vector2d o(0, 0);
    double a = 0;
    int off = static_cast<int>(p.links.size());
    for (int k = 0; k <= i; ++k) {
      const LinkParameters& l = p.links[static_cast<std::size_t>(k)];
      a += q(k);
      const double xx = k == i ? x : l.length;
      double w = 0, dw = 0;
      for (int j = 0; j < (l.flexible ? l.modes : 0); ++j) {
        w += q(off + j) * beams[static_cast<std::size_t>(k)]->phi(j, xx);
        dw += q(off + j) * beams[static_cast<std::size_t>(k)]->dphi(j, xx);
      }
      const double c = std::cos(a), s = std::sin(a);
      const Eigen::Vector2d pt = o + Eigen::Vector2d(c * xx - s * w, s * xx + c * w);
      if (k == i) {
        pos = pt;
        angle = a + dw;
        return;
      }
      o = pt;
      a += dw;
      off += l.flexible ? l.modes : 0;
    }
  }
  // T = ½ Σ ∫ γ |ṗ|² + hubs + payload, velocities by differences of positions.
  double kinetic(const VectorXd& q, const VectorXd& v) const {
    // Sixth-order central differences: the tip slopes of high modes make
    // the angles move fast along v, so a fourth-order rule would leave 1e-7.
    const double h = 5e-4;
    auto vel = [&](int i, double x, Eigen::Vector2d& pv, double& av) {
      pv.setZero();
      av = 0;
      const double wk[3] = {45.0, -9.0, 1.0};
      for (int k = 1; k <= 3; ++k) {
        Eigen::Vector2d pp = Eigen::Vector2d::Zero(), pm = Eigen::Vector2d::Zero();
        double ap = 0, am = 0;
        at(q + k * h * v, i, x, pp, ap);
        at(q - k * h * v, i, x, pm, am);
        pv += wk[k - 1] * (pp - pm) / (60 * h);
        av += wk[k - 1] * (ap - am) / (60 * h);
      }
    };
    VectorXd gx, gw;
    flexinv::model::detail::gauss_legendre01(20, gx, gw);
    double t = 0;
    const int nl = static_cast<int>(p.links.size());
    for (int i = 0; i < nl; ++i) {
      const LinkParameters& l = p.links[static_cast<std::size_t>(i)];
      Eigen::Vector2d pv;
      double av = 0;
      vel(i, 0.0, pv, av);
      t += 0.5 * l.hub_mass * pv.squaredNorm();
      // the hub turns with the link frame at its base: angle of the tangent at x = 0
      t += 0.5 * l.hub_inertia * av * av;
      const int panels = 8;
      for (int pn = 0; pn < panels; ++pn)
        for (Eigen::Index g = 0; g < gx.size(); ++g) {
          const double x = l.length * (pn + gx(g)) / panels;
          vel(i, x, pv, av);
          t += 0.5 * (l.mass / l.length) * pv.squaredNorm() * l.length * gw(g) / panels;
        }
    }
    Eigen::Vector2d pv;
    double av = 0;
    vel(nl - 1, p.links.back().length, pv, av);
    t += 0.5 * p.payload_mass * pv.squaredNorm() + 0.5 * p.payload_inertia * av * av;
    return t;
  }
};

VectorXd random_q(ft::Rng& rng, const Manipulator& m) {
  VectorXd q(m.dofs());
  for (int i = 0; i < m.joints(); ++i) q(i) = ft::uniform(rng, -3.0, 3.0);
  for (int i = m.joints(); i < m.dofs(); ++i) q(i) = ft::uniform(rng, -0.02, 0.02);
  return q;
}
VectorXd random_v(ft::Rng& rng, int n) {
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = ft::uniform(rng, -2.0, 2.0);
  return v;
}

// d/ds f(s) at 0 by the sixth-order central difference, step h.
template <class F>
auto d6(F&& f, double h) {
  return ((45.0 * (f(h) - f(-h)) - 9.0 * (f(2 * h) - f(-2 * h)) + (f(3 * h) - f(-3 * h))) /
          (60.0 * h))
      .eval();
}

MatrixXd bdot_fd(const Manipulator& m, const VectorXd& q, const VectorXd& v) {
  return d6([&](double s) { return m.inertia(q + s * v); }, 5e-4);
}

}  // namespace

TEST_CASE("Manipulator: B symmetric positive definite and equal to the kinetic energy") {
  const auto seed = ft::seed(5);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (ModeShapes shapes : {ModeShapes::clamped_free, ModeShapes::tip_mass}) {
    const auto p = three_links(InertiaForm::full, shapes);
    const Manipulator arm(p);
    const Kinematics kin(p);
    REQUIRE(arm.joints() == 3);
    REQUIRE(arm.deformations() == 5);
    for (int trial = 0; trial < ft::count(10); ++trial) {
      const VectorXd q = random_q(rng, arm);
      const VectorXd v = random_v(rng, arm.dofs());
      CAPTURE(trial, q.transpose(), v.transpose());
      const MatrixXd b = arm.inertia(q);
      CHECK((b - b.transpose()).cwiseAbs().maxCoeff() < 1e-15 * b.cwiseAbs().maxCoeff());
      CHECK(Eigen::SelfAdjointEigenSolver<MatrixXd>(b).eigenvalues().minCoeff() > 0);
      const double t_model = 0.5 * v.dot(b * v);
      const double t_quad = kin.kinetic(q, v);
      CHECK(t_model == Approx(t_quad).epsilon(1e-9));
      // The tip as the model computes it, against the independent kinematics.
      Eigen::Vector2d tip;
      double ang = 0;
      kin.at(q, 2, p.links[2].length, tip, ang);
      CHECK((arm.tip_position(q) - tip).norm() < 1e-14);
    }
  }
}

TEST_CASE("Manipulator: Assumption 3 gives B(theta, 0)") {
  const Manipulator full(three_links(InertiaForm::full, ModeShapes::clamped_free));
  const Manipulator a3(three_links(InertiaForm::undeformed, ModeShapes::clamped_free));
  ft::Rng rng(ft::seed(9));
  const VectorXd q = random_q(rng, full);
  VectorXd q0 = q;
  q0.tail(full.deformations()).setZero();
  CHECK((a3.inertia(q) - full.inertia(q0)).norm() == 0.0);
  CHECK((full.inertia(q) - full.inertia(q0)).norm() > 1e-4);
  // B(θ, 0) depends on δ nowhere, so c_δ has no δ and c depends on δ̇ only through q̇.
  const VectorXd v = random_v(rng, full.dofs());
  CHECK((a3.bias(q, v) - a3.bias(q0, v)).norm() == 0.0);
}

TEST_CASE("Manipulator: Bdot - 2C skew-symmetric, c matches Euler-Lagrange") {
  const auto seed = ft::seed(13);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    const Manipulator arm(three_links(form, ModeShapes::tip_mass));
    const int n = arm.dofs();
    for (int trial = 0; trial < ft::count(10); ++trial) {
      const VectorXd q = random_q(rng, arm);
      const VectorXd v = random_v(rng, n);
      CAPTURE(trial, q.transpose(), v.transpose());
      const MatrixXd cm = arm.christoffel(q, v);
      // Ḃ by differences of B: accurate to ~1e-11 relative, so checked against
      // the size of Ḃ (entries up to ~100 here).
      const MatrixXd bd = bdot_fd(arm, q, v);
      const MatrixXd nn = bd - 2.0 * cm;
      CHECK((nn + nn.transpose()).cwiseAbs().maxCoeff() < 1e-10 * (1.0 + bd.cwiseAbs().maxCoeff()));
      // Ḃ by one dual-number pass along q̇ (a directional derivative, not the
      // per-coordinate partials that build C): skew to 1e-10 absolute.
      using D = flexinv::model::detail::Dual<double>;
      flexinv::Vector<D> qd(n);
      for (int i = 0; i < n; ++i) qd(i) = D(q(i), v(i));
      const flexinv::Matrix<D> bq = arm.inertia_t(qd);
      MatrixXd bd_ad(n, n);
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) bd_ad(i, j) = bq(i, j).d;
      const MatrixXd na = bd_ad - 2.0 * cm;
      CHECK((na + na.transpose()).cwiseAbs().maxCoeff() < 1e-10);
      // c = d/dt(B q̇) − ∂T/∂q at q̈ = 0, by differences of B and of T.
      const double h = 5e-4;
      auto d4 = [&](auto&& f) { return d6(f, h); };
      auto tkin = [&](const VectorXd& qq) { return 0.5 * v.dot(arm.inertia(qq) * v); };
      VectorXd dtdq(n);
      for (int i = 0; i < n; ++i) {
        const VectorXd ei = VectorXd::Unit(n, i);
        dtdq(i) = d4([&](double e) { return Eigen::Matrix<double, 1, 1>(tkin(q + e * ei)); })(0);
      }
      const VectorXd dp = d4([&](double s) { return (arm.inertia(q + s * v) * v).eval(); });
      const VectorXd c_fd = dp - dtdq;
      const VectorXd c = arm.bias(q, v);
      CHECK((c - c_fd).cwiseAbs().maxCoeff() < 1e-8 * (1.0 + c_fd.cwiseAbs().maxCoeff()));
    }
  }
}

TEST_CASE("Manipulator: one rigid link obeys J omega_dot = tau") {
  ManipulatorParameters p;
  LinkParameters l;
  l.length = 0.8;
  l.mass = 1.5;
  l.hub_inertia = 0.02;
  p.links = {l};
  p.payload_mass = 0.4;
  p.payload_inertia = 0.003;
  const Manipulator arm(p);
  REQUIRE(arm.dofs() == 1);
  const double j = 0.02 + 1.5 * 0.8 * 0.8 / 3 + 0.4 * 0.8 * 0.8 + 0.003;
  for (double th : {0.0, 1.0, -2.5}) {
    const VectorXd q = VectorXd::Constant(1, th), w = VectorXd::Constant(1, 1.7);
    CHECK(arm.acceleration(q, w, VectorXd::Constant(1, 2.0))(0) == Approx(2.0 / j).epsilon(1e-14));
    CHECK(arm.bias(q, w)(0) == 0.0);
  }
  CHECK(arm.output_map()(0, 0) == 1.0);
  CHECK(arm.tip_position(VectorXd::Constant(1, 0.5)).x() == Approx(0.8 * std::cos(0.5)));
}

TEST_CASE("Manipulator: one flexible link, clamped frequencies are the beam's") {
  for (int modes : {1, 3, 6}) {
    for (bool payload : {false, true}) {
      CAPTURE(modes, payload);
      ManipulatorParameters p;
      LinkParameters l;
      l.length = 0.9;
      l.mass = 2.7;
      l.flexible = true;
      l.modes = modes;
      l.flexural_rigidity = 35.0;
      l.hub_inertia = 0.1;
      p.links = {l};
      if (payload) {
        p.payload_mass = 0.5;
        p.payload_inertia = 0.004;
        p.mode_shapes = ModeShapes::tip_mass;
      }
      const Manipulator arm(p);
      const BeamModes beam(BeamParameters{0.9, 3.0, 35.0, p.payload_mass, p.payload_inertia}, modes);
      VectorXd q0 = VectorXd::Zero(arm.dofs());
      q0(0) = 0.7;
      const VectorXd w = natural_frequencies(arm, q0, JointCondition::held);
      REQUIRE(w.size() == modes);
      for (int i = 0; i < modes; ++i) CHECK(w(i) == Approx(beam.frequency(i)).epsilon(1e-10));
      // Output map: y = θ + Σ φ_i(ℓ)/ℓ δ_i (eqs. (3)–(4)).
      for (int i = 0; i < modes; ++i)
        CHECK(arm.output_map()(0, 1 + i) == Approx(beam.phi(i, 0.9) / 0.9).epsilon(1e-13));
      // Free (pinned) frequencies lie above the clamped ones (interlacing).
      const VectorXd wf = natural_frequencies(arm, q0, JointCondition::free);
      for (int i = 0; i < modes; ++i) CHECK(wf(i) >= w(i));
    }
  }
}

TEST_CASE("Manipulator: linearization by dual numbers is first-order exact") {
  const Manipulator arm(three_links(InertiaForm::full, ModeShapes::clamped_free));
  ft::Rng rng(ft::seed(17));
  const int n = arm.dofs();
  const VectorXd q0 = random_q(rng, arm), v0 = random_v(rng, n), u0 = random_v(rng, 3);
  const VectorXd dq = random_v(rng, n), dv = random_v(rng, n), du = random_v(rng, 3);
  const Linearization lin = linearize(arm, q0, v0, u0);
  REQUIRE(lin.derivatives_exact);
  VectorXd dx(2 * n);
  dx << dq, dv;
  auto err = [&](double eps) {
    const VectorXd nl = arm.acceleration(q0 + eps * dq, v0 + eps * dv, u0 + eps * du);
    return (nl - lin.qddot0 - eps * (lin.system.A.bottomRows(n) * dx +
                                     lin.system.B.bottomRows(n) * du)).norm();
  };
  CHECK(err(1e-4) / err(5e-5) == Approx(4.0).margin(0.3));
}

TEST_CASE("Manipulator: bad parameters throw clear errors") {
  using flexinv::InvalidArgument;
  auto base = three_links(InertiaForm::full, ModeShapes::clamped_free);
  auto p = base;
  p.links[1].length = -0.7;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("links[1].length") && Catch::Contains("> 0"));
  p = base;
  p.links[0].mass = 0.0;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("links[0].mass"));
  p = base;
  p.links[2].flexural_rigidity = 0.0;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("EI"));
  p = base;
  p.links[1].modes = 0;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("links[1].modes must be in [1, 50]") && Catch::Contains("got 0"));
  p = base;
  p.links[1].modes = 51;  // the memory limit of a flexible link
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("links[1].modes must be in [1, 50]") && Catch::Contains("got 51"));
  p = base;
  p.links[0].modes = 2;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("rigid link"));
  p = base;
  p.links[1].mass = std::nan("");
  CHECK_THROWS_AS(Manipulator(p), InvalidArgument);
  p = base;
  p.payload_mass = -1;
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("payload_mass"));
  p = base;
  p.links[1].damping_ratio = VectorXd::Constant(3, 0.1);
  CHECK_THROWS_AS(Manipulator(p), flexinv::DimensionError);
  p.links.clear();
  CHECK_THROWS_WITH(Manipulator(p), Catch::Contains("at least one link"));
  const Manipulator arm(base);
  CHECK_THROWS_AS(arm.inertia(VectorXd::Zero(3)), flexinv::DimensionError);
}

TEST_CASE("Manipulator: link recursion, kinetic-energy recursion, Christoffel form, derivatives") {
  // Routes that share no code beyond the link integrals: T from the
  // O(dofs) recursion (kinetic_energy_t) against ½ q̇ᵀ B q̇ with B from the
  // Jacobian assembly (inertia_t); B q̈ + c from the Newton–Euler-like link
  // recursion (the default for the full B), from T's Euler–Lagrange
  // equations, and from B plus the Christoffel symbols of B; the
  // exact derivatives of B q̈ + c (force_derivatives, dual numbers) against
  // sixth-order central differences of inertia() and bias().
  const auto seed = ft::seed(29);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (InertiaForm form : {InertiaForm::full, InertiaForm::undeformed}) {
    for (ModeShapes shapes : {ModeShapes::clamped_free, ModeShapes::tip_mass}) {
      const Manipulator arm(three_links(form, shapes));
      const int n = arm.dofs();
      for (int trial = 0; trial < ft::count(8); ++trial) {
        const VectorXd q = random_q(rng, arm), v = random_v(rng, n), a = random_v(rng, n);
        CAPTURE(trial, q.transpose(), v.transpose());
        const double t_b = 0.5 * v.dot(arm.inertia(q) * v);
        CHECK(arm.kinetic_energy_t(q, v) == Approx(t_b).epsilon(1e-13));
        const VectorXd c = arm.bias(q, v), c_chr = arm.christoffel_bias_t<double>(q, v);
        CHECK((c - c_chr).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + c_chr.cwiseAbs().maxCoeff()));
        // B q̈ + c by the link recursion (full B) or the energy (B(θ, 0)), by
        // the energy route, and by B from inertia_t plus the Christoffel form.
        const VectorXd f = arm.forces_t<double>(q, v, a);
        const VectorXd f_chr = arm.inertia(q) * a + c_chr;
        const VectorXd f_energy = arm.energy_forces_t<double>(q, v, a);
        CHECK((f - f_chr).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + f_chr.cwiseAbs().maxCoeff()));
        CHECK((f_energy - f_chr).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + f_chr.cwiseAbs().maxCoeff()));
        CHECK(arm.recursive_forces_apply() == (form == InertiaForm::full));
        MatrixXd dfdq, dcdv;
        REQUIRE(arm.force_derivatives(q, v, a, dfdq, dcdv));
        const double h = 1e-3;
        for (int k = 0; k < n; ++k) {
          const VectorXd ek = VectorXd::Unit(n, k);
          const VectorXd fq = d6([&](double s) {
            return (arm.inertia(q + s * ek) * a + arm.bias(q + s * ek, v)).eval();
          }, h);
          const VectorXd fv = d6([&](double s) { return arm.bias(q, v + s * ek); }, h);
          CHECK((dfdq.col(k) - fq).cwiseAbs().maxCoeff() < 1e-8 * (1.0 + fq.cwiseAbs().maxCoeff()));
          // c is quadratic in q̇: the central difference is exact to rounding.
          CHECK((dcdv.col(k) - fv).cwiseAbs().maxCoeff() < 1e-10 * (1.0 + fv.cwiseAbs().maxCoeff()));
        }
      }
    }
  }
}
