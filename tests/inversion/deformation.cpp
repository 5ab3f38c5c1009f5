// Deformation dynamics along a tip path (De Luca, Panzieri & Ulivi, eq. (5)),
// checked through the model's forward dynamics: a motion produced by any
// torque satisfies the unactuated rows, and the nominal torque (eq. (6))
// recovers the torque that produced it.

#include "flexinv/inversion/deformation.hpp"
#include "flexinv/model/flexarm.hpp"
#include "inversion/manipulator_models.hpp"
#include "support/random.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <memory>
#include <catch2/catch.hpp>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

// Split a forward-dynamics point (q, q̇, q̈) into tip and deformation samples.
std::pair<TipSample, DeformationSample> split(const model::FlexibleModel& m, const VectorXd& q,
                                              const VectorXd& qd, const VectorXd& qdd) {
  const MatrixXd phi = m.output_map();
  const int n = m.joints();
  const int ne = m.deformations();
  return {TipSample{phi * q, phi * qd, phi * qdd},
          DeformationSample{q.tail(ne), qd.tail(ne), qdd.tail(ne)}};
  (void)n;
}

// The two-link arm with a passive elbow: torque 2 acts on the forearm's modes
// only (a bending actuator), so the joint block G_θ = diag(1, 0) is singular
// while G has rank 2.
struct PassiveElbow : test::TwoLinkFlexibleForearm {
  MatrixXd input_map() const override {
    MatrixXd g = MatrixXd::Zero(4, 2);
    g(0, 0) = 1.0;
    g(2, 1) = 1.0;
    g(3, 1) = -0.5;
    return g;
  }
};

}  // namespace

TEST_CASE("an input map with a singular joint block: A from the SVD, checked by forward dynamics") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  PassiveElbow m;
  DeformationDynamics dyn(m);
  const MatrixXd a = dyn.annihilator();
  CHECK(a.rows() == 2);
  CHECK((a * m.input_map()).cwiseAbs().maxCoeff() < 1e-14);
  CHECK((a * a.transpose() - MatrixXd::Identity(2, 2)).cwiseAbs().maxCoeff() < 1e-14);  // orthonormal rows
  for (int rep = 0; rep < testing::count(20); ++rep) {
    VectorXd q(4), qd(4), u(2);
    for (int i = 0; i < 4; ++i) {
      q[i] = testing::uniform(rng, i < 2 ? -3.0 : -0.02, i < 2 ? 3.0 : 0.02);
      qd[i] = testing::uniform(rng, -2.0, 2.0);
    }
    u << testing::uniform(rng, -5, 5), testing::uniform(rng, -5, 5);
    const VectorXd qdd = m.acceleration(q, qd, u);
    const auto [tip, def] = split(m, q, qd, qdd);
    CAPTURE(rep, q.transpose(), qd.transpose(), u.transpose());
    CHECK(dyn.residual(tip, def).lpNorm<Eigen::Infinity>() < 1e-11);
    CHECK((dyn.torque(tip, def) - u).lpNorm<Eigen::Infinity>() < 1e-11);
  }
  // A rank-deficient input map is refused, naming the rank.
  struct Redundant : test::TwoLinkFlexibleForearm {
    MatrixXd input_map() const override {
      MatrixXd g = MatrixXd::Zero(4, 2);
      g(0, 0) = g(0, 1) = 1.0;
      return g;
    }
  } bad;
  CHECK_THROWS_AS(DeformationDynamics(bad), NotApplicable);
  CHECK_THROWS_WITH(DeformationDynamics(bad), Catch::Contains("rank 1 of 2"));
}

TEST_CASE("the zeros are the invariant zeros of the linearized arm: the Rosenbrock pencil loses rank there") {
  std::vector<std::unique_ptr<model::FlexibleModel>> models;
  models.push_back(std::make_unique<test::TwoLinkFlexibleForearm>(1.0, 0.15));
  models.push_back(std::make_unique<model::Manipulator>(test::three_link_parameters()));
  models.push_back(std::make_unique<model::Manipulator>(test::four_link_parameters()));
  for (const auto& mp : models) {
    const model::FlexibleModel& m = *mp;
    DeformationDynamics dyn(m);
    const int n = m.joints(), nq = m.dofs();
    const VectorXd theta_bar = VectorXd::LinSpaced(n, 0.3, -0.2);
    const LinearDeformation lin = dyn.linearize(theta_bar);
    CAPTURE(n, nq);
    REQUIRE(static_cast<int>(lin.zeros.size()) == 2 * m.deformations());
    // The system matrix of the model itself at rest, [B z² + D z + K, −G; Φ, 0]
    // (second-order Rosenbrock pencil), loses rank exactly at the invariant
    // zeros. Rows and columns are equilibrated (rank is invariant under
    // diagonal scaling) so that σ_min/σ_max is meaningful.
    VectorXd q0 = VectorXd::Zero(nq);
    q0.head(n) = theta_bar;
    const MatrixXd bm = m.inertia(q0), dm = m.damping(), km = m.stiffness(), g = m.input_map(), phi = m.output_map();
    auto relative_smin = [&](std::complex<double> s) {
      Eigen::MatrixXcd p = Eigen::MatrixXcd::Zero(nq + n, nq + n);
      p.topLeftCorner(nq, nq) = (s * s) * bm.cast<std::complex<double>>() + s * dm.cast<std::complex<double>>() +
                                km.cast<std::complex<double>>();
      p.topRightCorner(nq, n) = -g.cast<std::complex<double>>();
      p.bottomLeftCorner(n, nq) = phi.cast<std::complex<double>>();
      for (int pass = 0; pass < 4; ++pass) {
        for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) /= p.row(i).cwiseAbs().maxCoeff();
        for (Eigen::Index j = 0; j < p.cols(); ++j) p.col(j) /= p.col(j).cwiseAbs().maxCoeff();
      }
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(p);
      return svd.singularValues().tail(1)(0) / svd.singularValues()(0);
    };
    for (const std::complex<double>& z : lin.zeros) {
      const double at = relative_smin(z), off = relative_smin(z * 1.05);
      CAPTURE(describe_zero(z), at, off);
      CHECK(at < 1e-10);
      CHECK(off > 1e4 * at);
      CHECK(off > 1e-6);
    }
    // Ordered by |Re z|: min_decay and slowest_zero are the first.
    for (std::size_t i = 1; i < lin.zeros.size(); ++i)
      CHECK(std::abs(lin.zeros[i].real()) >= std::abs(lin.zeros[i - 1].real()));
    CHECK(lin.min_decay == std::abs(lin.zeros.front().real()));
    std::string list;
    for (const auto& z : lin.zeros) list += describe_zero(z) + "; ";
    WARN("zeros (" << n << " links, " << m.deformations() << " modes): " << list);
  }
}

TEST_CASE("forward-dynamics motions satisfy eq. (5) and eq. (6) recovers their torque") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (double coupling : {0.0, 0.15}) {
    CAPTURE(coupling);
    test::TwoLinkFlexibleForearm m(1.0, coupling);
    DeformationDynamics dyn(m);
    // A G = 0 (annihilator of the input map).
    CHECK((dyn.annihilator() * m.input_map()).cwiseAbs().maxCoeff() < 1e-15);
    for (int rep = 0; rep < testing::count(20); ++rep) {
      VectorXd q(4), qd(4), u(2);
      for (int i = 0; i < 4; ++i) {
        q[i] = testing::uniform(rng, i < 2 ? -3.0 : -0.02, i < 2 ? 3.0 : 0.02);
        qd[i] = testing::uniform(rng, -2.0, 2.0);
      }
      u << testing::uniform(rng, -5, 5), testing::uniform(rng, -5, 5);
      const VectorXd qdd = m.acceleration(q, qd, u);
      const auto [tip, def] = split(m, q, qd, qdd);
      const VectorXd e = dyn.residual(tip, def);
      CAPTURE(rep, q.transpose(), qd.transpose(), u.transpose());
      CHECK(e.lpNorm<Eigen::Infinity>() < 1e-11);
      CHECK((dyn.torque(tip, def) - u).lpNorm<Eigen::Infinity>() < 1e-11);
      // θ recovered through the output map, eq. (7).
      CHECK((dyn.joint_angles(tip.y, def.delta) - q.head(2)).lpNorm<Eigen::Infinity>() < 1e-14);
    }
  }
}

TEST_CASE("a motion that violates the unactuated rows has a non-zero residual") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  VectorXd q = VectorXd::Zero(4), qd = VectorXd::Zero(4), u = VectorXd::Zero(2);
  q[2] = 0.01;
  VectorXd qdd = m.acceleration(q, qd, u);
  qdd[3] += 1.0;  // one unit of δ̈2 that no torque produced
  const auto [tip, def] = split(m, q, qd, qdd);
  CHECK(dyn.residual(tip, def).norm() > 0.1);
}

TEST_CASE("linearization matches finite differences of the residual at rest") {
  test::TwoLinkFlexibleForearm m(1.0, 0.15);
  DeformationDynamics dyn(m);
  const VectorXd theta_bar = (VectorXd(2) << 0.3, 1.1).finished();
  const LinearDeformation lin = dyn.linearize(theta_bar);
  // At y fixed (ẏ = ÿ = 0) at θ̄ with δ = 0, e is linear in (δ, δ̇, δ̈) to first order.
  const VectorXd y = m.output_map().leftCols(2) * theta_bar;
  const TipSample tip{y, VectorXd::Zero(2), VectorXd::Zero(2)};
  const double h = 1e-6;
  for (int j = 0; j < 2; ++j) {
    DeformationSample d{VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Zero(2)};
    d.delta_ddot[j] = h;
    const VectorXd col_m = dyn.residual(tip, d) / h;
    d.delta_ddot[j] = 0;
    d.delta_dot[j] = h;
    const VectorXd col_d = dyn.residual(tip, d) / h;
    d.delta_dot[j] = 0;
    // a δ shift moves θ through eq. (7): the linear part is K̄ only to first order.
    d.delta[j] = h;
    d.delta[1 - j] = 0;
    const VectorXd col_k = dyn.residual(tip, d) / h;
    CHECK((col_m - lin.mass.col(j)).norm() < 1e-6 * lin.mass.norm());
    CHECK((col_d - lin.damping.col(j)).norm() < 1e-6 * (1 + lin.damping.norm()));
    CHECK((col_k - lin.stiffness.col(j)).norm() < 1e-6 * lin.stiffness.norm());
  }
  // Non-minimum phase tip output: the zeros of det(K̄ + B̄ s²) off the imaginary axis.
  CHECK(lin.stiffness.determinant() > 0);
}

TEST_CASE("rest deformation is zero for joint-free stiffness and the residual vanishes there") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  const VectorXd y = (VectorXd(2) << 0.4, -0.7).finished();
  const VectorXd d = dyn.rest_deformation(y);
  CHECK(d.norm() < 1e-15);
  const TipSample tip{y, VectorXd::Zero(2), VectorXd::Zero(2)};
  CHECK(dyn.residual(tip, {d, VectorXd::Zero(2), VectorXd::Zero(2)}).norm() < 1e-15);
}

namespace {
struct BadOutput : test::TwoLinkFlexibleForearm {
  MatrixXd output_map() const override {
    MatrixXd phi = MatrixXd::Zero(2, 4);
    phi(0, 0) = 1;
    phi(1, 0) = 2;  // θ2 does not enter: Φ_θ singular
    phi(1, 2) = 1;
    return phi;
  }
};
}  // namespace

TEST_CASE("a singular joint block of the output map is reported as not applicable") {
  BadOutput m;
  CHECK_THROWS_AS(DeformationDynamics(m), NotApplicable);
  CHECK_THROWS_WITH(DeformationDynamics(m), Catch::Contains("eq. (7)"));
  test::TwoLinkFlexibleForearm ok;
  DeformationDynamics dyn(ok);
  CHECK_THROWS_AS(dyn.linearize(VectorXd::Zero(3)), DimensionError);
  CHECK(std::string(to_string(DeformationStatus::max_iterations)) == "max_iterations");
}

#include "flexinv/inversion/nominal.hpp"

TEST_CASE("eq. (19)/(20) commands equal tau_d on the reference and are linear in the state error") {
  test::TwoLinkFlexibleForearm m(1.0, 0.15);
  DeformationDynamics dyn(m);
  const TipPath tip = [](double t) {
    return TipSample{(VectorXd(2) << 0.3 * t, 0.1 * t * t).finished(), (VectorXd(2) << 0.3, 0.2 * t).finished(),
                     (VectorXd(2) << 0.0, 0.2).finished()};
  };
  const DeformationPath def = [](double t) {
    return DeformationSample{(VectorXd(2) << 1e-3 * std::sin(t), -2e-4 * t).finished(),
                             (VectorXd(2) << 1e-3 * std::cos(t), -2e-4).finished(),
                             (VectorXd(2) << -1e-3 * std::sin(t), 0.0).finished()};
  };
  const NominalTrajectory nom(dyn, tip, def);
  const double t = 0.7;
  const VectorXd x = nom.state(t);
  const MatrixXd fp = Eigen::Vector2d(100, 130).asDiagonal(), fd = Eigen::Vector2d(6, 8).asDiagonal();
  CHECK((nom.partial_feedback(t, x, fp, fd) - nom.torque(t)).norm() < 1e-14);
  VectorXd dx = VectorXd::Zero(8);
  dx[1] = 0.01;   // θ2 error
  dx[5] = -0.02;  // θ̇2 error
  dx[2] = 0.005;  // δ1 error: not fed back by eq. (20)
  const VectorXd u = nom.partial_feedback(t, x + dx, fp, fd);
  CHECK(u[0] == Approx(nom.torque(t)[0]).margin(1e-14));
  CHECK(u[1] == Approx(nom.torque(t)[1] - 130 * 0.01 + 8 * 0.02).margin(1e-12));
  // eq. (19): F acts on (θ, θ̇, δ, δ̇) errors in that order.
  MatrixXd f = MatrixXd::Zero(2, 8);
  f(1, 4) = 50;  // δ1 error → torque 2
  const VectorXd u19 = nom.state_feedback(t, x + dx, f);
  CHECK(u19[1] == Approx(nom.torque(t)[1] - 50 * 0.005).margin(1e-12));
  CHECK_THROWS_AS(nom.partial_feedback(t, VectorXd::Zero(3), fp, fd), DimensionError);
  // θ_d from eq. (7) and the residual of a non-admissible δ are reported, not hidden.
  CHECK((nom.reference(t).q.head(2) - dyn.joint_angles(tip(t).y, def(t).delta)).norm() < 1e-15);
  CHECK(nom.residual(t).norm() > 1e-3);
}

namespace {

// Oracle for the grid residuals: A (B q̈ + c + D q̇ + K q) per column with B
// formed by inertia_t<double> and c from the Christoffel symbols of B (∂B/∂q by
// dual numbers, christoffel_bias_t) — a different route from the link
// recursion (recursive_forces_into) that DeformationDynamics uses for these models.
template <class M>
MatrixXd christoffel_residuals(const M& m, const DeformationDynamics& dyn, const TipGrid& tips,
                               const MatrixXd& d0, const MatrixXd& d1, const MatrixXd& d2) {
  MatrixXd e(m.deformations(), d0.cols());
  for (Eigen::Index j = 0; j < d0.cols(); ++j) {
    const ConfigurationSample c = dyn.configuration(TipSample{tips.y.col(j), tips.y_dot.col(j), tips.y_ddot.col(j)},
                                                    DeformationSample{d0.col(j), d1.col(j), d2.col(j)});
    const VectorXd f = m.template inertia_t<double>(c.q) * c.qddot + m.template christoffel_bias_t<double>(c.q, c.qdot) +
                       m.damping() * c.qdot + m.stiffness() * c.q;
    e.col(j) = dyn.annihilator() * f;
  }
  return e;
}

template <class M>
void check_grid_residuals(const M& m, testing::Rng& rng, double& worst) {
  const DeformationDynamics dyn(m);
  const int n = m.joints(), ne = m.deformations(), cols = 40;
  TipGrid tips{MatrixXd(n, cols), MatrixXd(n, cols), MatrixXd(n, cols)};
  MatrixXd d0(ne, cols), d1(ne, cols), d2(ne, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < n; ++i) {
      tips.y(i, j) = testing::uniform(rng, -1.5, 1.5);
      tips.y_dot(i, j) = testing::uniform(rng, -2.0, 2.0);
      tips.y_ddot(i, j) = testing::uniform(rng, -10.0, 10.0);
    }
    for (int i = 0; i < ne; ++i) {
      d0(i, j) = testing::uniform(rng, -0.05, 0.05);
      d1(i, j) = testing::uniform(rng, -1.0, 1.0);
      d2(i, j) = testing::uniform(rng, -20.0, 20.0);
    }
  }
  const MatrixXd fast = dyn.residuals(tips, d0, d1, d2);
  const MatrixXd oracle = christoffel_residuals(m, dyn, tips, d0, d1, d2);
  const double scale = std::max(1.0, oracle.lpNorm<Eigen::Infinity>());
  const double err = (fast - oracle).lpNorm<Eigen::Infinity>() / scale;
  worst = std::max(worst, err);
  CHECK(err < 1e-12);
}

}  // namespace

TEST_CASE("grid residuals from the link recursion equal the dual-number Christoffel form of B") {
  const std::uint64_t s = testing::seed();
  CAPTURE(s);
  testing::Rng rng(s);
  double worst = 0.0;
  // the three- and four-link arms of the N-link tests, in both inertia forms
  for (const test::ArmCase& a : test::arm_cases())
    for (const model::InertiaForm form : {model::InertiaForm::full, model::InertiaForm::undeformed}) {
      model::ManipulatorParameters p = a.parameters;
      p.inertia_form = form;
      check_grid_residuals(model::Manipulator(p), rng, worst);
    }
  // a randomized family: 2–4 links, each rigid or with 1–3 modes
  for (int c = 0; c < testing::count(6); ++c) {
    model::ManipulatorParameters p;
    const int links = 2 + static_cast<int>(rng() % 3);
    for (int i = 0; i < links; ++i) {
      const int modes = static_cast<int>(rng() % 4);
      p.links.push_back(test::beam_link(testing::uniform(rng, 0.2, 0.6), testing::uniform(rng, 0.3, 2.0), modes,
                                        testing::uniform(rng, 10.0, 60.0), 0.02, testing::uniform(rng, 0.0, 0.02),
                                        i == 0 ? 0.0 : testing::uniform(rng, 0.0, 1.0)));
    }
    p.links.front().flexible = true;  // at least one deformation coordinate
    if (p.links.front().modes == 0) p.links.front() = test::beam_link(0.4, 1.0, 1, 30.0, 0.02, 0.01, 0.0);
    p.payload_mass = testing::uniform(rng, 0.0, 0.2);
    p.payload_inertia = testing::uniform(rng, 0.0, 0.001);
    check_grid_residuals(model::Manipulator(p), rng, worst);
  }
  // the lumped FLEXARM, in both inertia forms
  for (const model::InertiaForm form : {model::InertiaForm::full, model::InertiaForm::undeformed}) {
    model::TwoLinkLumpedArmParameters p = model::flexarm().parameters();
    p.inertia_form = form;
    check_grid_residuals(model::TwoLinkLumpedArm(p), rng, worst);
  }
  // randomized lumped arms (1–3 forearm modes; recursive_forces_grid), both forms
  for (int c = 0; c < testing::count(4); ++c) {
    model::TwoLinkLumpedArmParameters p = model::flexarm().parameters();
    const int modes = 1 + static_cast<int>(rng() % 3);
    p.h.resize(modes);
    p.frequency_hz.resize(modes);
    p.damping_ratio.resize(modes);
    p.slope_at_base.resize(modes);
    p.tip.resize(modes);
    for (int i = 0; i < modes; ++i) {
      p.h(i) = testing::uniform(rng, -0.3, 0.3);
      p.frequency_hz(i) = testing::uniform(rng, 2.0, 30.0);
      p.damping_ratio(i) = testing::uniform(rng, 0.0, 0.1);
      p.slope_at_base(i) = testing::uniform(rng, -10.0, 10.0);
      p.tip(i) = testing::uniform(rng, -1.5, 1.5);
    }
    p.h3 = testing::uniform(rng, -0.2, 0.2);
    p.J2 = testing::uniform(rng, 0.2, 0.4);
    p.J1 = (p.J2 * p.h.squaredNorm() + p.h3 * p.h3) / p.J2 + testing::uniform(rng, 0.1, 0.5);  // B(θ, 0) > 0
    p.inertia_form = c % 2 == 0 ? model::InertiaForm::full : model::InertiaForm::undeformed;
    check_grid_residuals(model::TwoLinkLumpedArm(p), rng, worst);
  }
  INFO("worst relative difference " << worst);
  CHECK(worst < 1e-12);
}
