// Tests of model/single_link.hpp (Piazzi & Visioli, eqs. (4)–(6)) through
// independent paths: G(s) of the state space by a linear solve against the
// second-order form, the pole condition det(M p² + C p + K1) = 0, the static
// (physical) gain, harmonic solutions of eq. (4) for the state change, and a
// time-domain RK4 run of the nonlinear eq. (4) against the linear eq. (5).

#include "flexinv/model/single_link.hpp"

#include "support/random.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <complex>

using flexinv::MatrixXd;
using flexinv::VectorXd;
using flexinv::model::SingleLink;
using flexinv::model::SingleLinkParameters;
using cd = std::complex<double>;

namespace {

// G(s) = c (sI − A)⁻¹ b + d by a dense complex linear solve.
cd g_state_space(const flexinv::lti::StateSpace<double>& ss, cd s) {
  const Eigen::Index n = ss.states();
  const Eigen::MatrixXcd P = s * Eigen::MatrixXcd::Identity(n, n) - ss.A.cast<cd>();
  const Eigen::VectorXcd x = P.fullPivLu().solve(ss.B.col(0).cast<cd>());
  return (ss.C.row(0).cast<cd>() * x)(0) + ss.D(0, 0);
}

SingleLinkParameters random_params(flexinv::testing::Rng& rng, int n, bool damped) {
  using flexinv::testing::uniform;
  SingleLinkParameters p;
  p.length = uniform(rng, 0.5, 2.0);
  p.linear_density = uniform(rng, 0.2, 3.0);
  p.flexural_rigidity = uniform(rng, 0.5, 20.0);
  p.payload_mass = uniform(rng, 0.0, 2.0);
  p.modes = n;
  if (damped) {
    p.damping_ratios.resize(n);
    for (int i = 0; i < n; ++i) p.damping_ratios(i) = uniform(rng, 0.001, 0.3);
  }
  return p;
}

}  // namespace

TEST_CASE("state space (5) has the transfer function of eq. (4)", "[single_link]") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed());
  CAPTURE(flexinv::testing::seed());
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 4;
    const SingleLink link(random_params(rng, n, trial % 3 != 0));
    const auto ss = link.state_space();
    REQUIRE(ss.states() == 2 * n);
    for (cd s : {cd(0.3, 0.0), cd(0.0, 2.0), cd(-1.0, 5.0), cd(0.5, 40.0), cd(3.0, -7.0)}) {
      const cd a = g_state_space(ss, s), b = link.frequency_response(s);
      CAPTURE(trial, n, s, a, b);
      CHECK(std::abs(a - b) <= 1e-10 * std::max(1.0, std::abs(b)));
    }
    // DC gain: a static hub rotation moves the tip rigidly, y = h θ.
    CHECK(g_state_space(ss, cd(0.0)).real() == Approx(link.parameters().length).epsilon(1e-11));
    // biproper: G(∞) = d
    CHECK(std::abs(g_state_space(ss, cd(0.0, 1e9)) - ss.D(0, 0)) <= 1e-6 * std::abs(ss.D(0, 0)));
  }
}

TEST_CASE("poles are the roots of det(M s^2 + C s + K1), zeros those of G", "[single_link]") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 1);
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 1 + trial % 4;
    const SingleLink link(random_params(rng, n, true));
    const auto p = link.poles();
    REQUIRE(p.size() == 2 * n);
    const MatrixXd& M = link.mass_matrix();
    const MatrixXd C = link.damping_matrix();
    const MatrixXd& K = link.stiffness_matrix();
    for (Eigen::Index j = 0; j < p.size(); ++j) {
      const Eigen::MatrixXcd P = M.cast<cd>() * p(j) * p(j) + C.cast<cd>() * p(j) + K.cast<cd>();
      Eigen::JacobiSVD<Eigen::MatrixXcd> svd(P);
      const auto& sv = svd.singularValues();
      CAPTURE(trial, j, p(j));
      const double scale = M.norm() * std::norm(p(j)) + C.norm() * std::abs(p(j)) + K.norm();
      CHECK(sv(sv.size() - 1) <= 1e-12 * scale);
      CHECK(p(j).real() < 0);  // damped: stable
    }
    const auto z = link.zeros();
    REQUIRE(z.size() == 2 * n);
    for (Eigen::Index j = 0; j < z.size(); ++j) {
      CAPTURE(trial, j, z(j));
      // |G(z)| small against the size of G's numerator scale near z
      const double scale = std::abs(link.frequency_response(z(j) * cd(1.1)));
      CHECK(std::abs(link.frequency_response(z(j))) <= 1e-9 * std::max(scale, 1.0));
    }
  }
}

TEST_CASE("transfer_function() b(s)/a(s) of eq. (6) matches the state space", "[single_link]") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 5);
  for (int trial = 0; trial < 8; ++trial) {
    const SingleLink link(random_params(rng, 1 + trial % 4, trial % 2 == 0));
    const auto ss = link.state_space();
    const auto tf = link.transfer_function();
    CHECK(tf.relative_degree() == 0);  // biproper
    CHECK(tf.dc_gain() == Approx(link.parameters().length).epsilon(1e-9));
    for (cd s : {cd(0.1, 0.0), cd(0.0, 1.5), cd(-0.7, 9.0), cd(2.0, 30.0)}) {
      const cd a = g_state_space(ss, s), b = tf(s);
      CAPTURE(trial, s, a, b);
      CHECK(std::abs(a - b) <= 1e-8 * std::max(1.0, std::abs(a)));
    }
  }
}

TEST_CASE("undamped clamped-free link: poles ±iω_i, zeros symmetric ±z", "[single_link]") {
  SingleLinkParameters p;
  p.length = 1.2;
  p.linear_density = 1.1;
  p.flexural_rigidity = 4.0;
  p.modes = 3;
  const SingleLink link(p);
  const auto poles = link.poles();
  for (int i = 0; i < 3; ++i) {
    const double w = link.beam().frequency(i);
    int hits = 0;
    for (Eigen::Index j = 0; j < poles.size(); ++j)
      if (std::abs(std::abs(poles(j).imag()) - w) <= 1e-10 * w && std::abs(poles(j).real()) <= 1e-10 * w)
        ++hits;
    CHECK(hits == 2);
  }
  p.payload_mass = 0.7;
  const auto z = SingleLink(p).zeros();
  for (Eigen::Index j = 0; j < z.size(); ++j) {
    double best = 1e300;
    for (Eigen::Index k = 0; k < z.size(); ++k) best = std::min(best, std::abs(z(k) + z(j)));
    CAPTURE(j, z(j));
    CHECK(best <= 1e-8 * std::abs(z(j)));
  }
}

TEST_CASE("structure of eq. (5): sum of 1/zeros equals sum of 1/poles", "[single_link]") {
  // b(s) = h a(s) − s² (...): the s⁰, s¹ coefficients of b are h times those of a.
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 2);
  for (int trial = 0; trial < 12; ++trial) {
    const SingleLink link(random_params(rng, 1 + trial % 4, true));
    const auto z = link.zeros();
    const auto p = link.poles();
    const cd sz = (1.0 / z.array()).sum(), sp = (1.0 / p.array()).sum();
    CAPTURE(trial, sz, sp);
    CHECK(std::abs(sz - sp) <= 1e-9 * (1.0 / p.array()).abs().sum());
  }
}

TEST_CASE("one mode: |z1 z2| / |p1 p2| >= b^2/(4 - b^2), equality without payload",
          "[single_link]") {
  // n = 1: the s² coefficients of b and a are γ(h − φ(h)∫xφ) and γ + M_p φ(h)²,
  // with φ(h)∫xφ = 4h/b² (b = k_1 h), so z1 z2 / (p1 p2) = −(1 + 4μ)(4/b² − 1)⁻¹.
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 4);
  const double b = flexinv::model::clamped_free_root(0);
  const double bound = b * b / (4 - b * b);
  for (int trial = 0; trial < 10; ++trial) {
    SingleLinkParameters p = random_params(rng, 1, trial % 2 == 0);
    if (trial < 3) p.payload_mass = 0;
    const SingleLink link(p);
    const auto z = link.zeros();
    const auto pl = link.poles();
    const double ratio = std::abs(z(0) * z(1)) / std::abs(pl(0) * pl(1));
    const double mu = p.payload_mass / (p.linear_density * p.length);
    CAPTURE(trial, ratio, bound, mu);
    CHECK(ratio >= bound * (1 - 1e-12));
    CHECK(ratio == Approx(bound * (1 + 4 * mu)).epsilon(1e-10));
    // real zeros of opposite signs: non-minimum phase
    CHECK(std::abs(z(0).imag()) + std::abs(z(1).imag()) == 0.0);
    CHECK(z(0).real() * z(1).real() < 0);
  }
}

TEST_CASE("state change of eq. (5) maps harmonic solutions of eq. (4) onto (5)", "[single_link]") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 3);
  const SingleLink link(random_params(rng, 3, true));
  const auto ss = link.state_space();
  const int n = link.modes();
  const double w = 2.7;
  const cd s(0.0, w);
  // θ = e^{st}: the linearized eq. (4) gives q = Q e^{st}, Q = −s² (M s² + C s + K1)⁻¹ m.
  const Eigen::MatrixXcd P = link.mass_matrix().cast<cd>() * s * s +
                             link.damping_matrix().cast<cd>() * s +
                             link.stiffness_matrix().cast<cd>();
  const Eigen::VectorXcd Q = -(s * s) * P.lu().solve(link.coupling().cast<cd>());
  for (double t : {0.0, 0.4, 1.3}) {
    const cd e = std::exp(s * t);
    const VectorXd q = (Q * e).real(), qd = (Q * s * e).real(), qdd = (Q * s * s * e).real();
    const double th = e.real(), thd = (s * e).real(), thdd = (s * s * e).real();
    const VectorXd v = link.state(q, qd, th, thd);
    const VectorXd vdot = link.state(qd, qdd, thd, thdd);  // the map is linear and constant
    const VectorXd res = vdot - ss.A * v - ss.B.col(0) * th;
    CAPTURE(t);
    CHECK(res.norm() <= 1e-10 * (ss.A * v).norm());
    const double y = link.tip_position(th, q);
    CHECK((ss.C * v)(0) + ss.D(0, 0) * th == Approx(y).epsilon(1e-11));
    // eq. (4) itself, by its acceleration (θ̇² term dropped as in the linearization)
    const VectorXd acc = link.acceleration(q, qd, 0.0, thdd);
    CHECK((acc - qdd).norm() <= 1e-10 * qdd.norm());
  }
  (void)n;
}

TEST_CASE("nonlinear eq. (4) and linear eq. (5) agree to first order for small motion",
          "[single_link]") {
  SingleLinkParameters p;
  p.length = 1.2;
  p.linear_density = 1.0;
  p.flexural_rigidity = 3.0;
  p.payload_mass = 0.2;
  p.modes = 2;
  p.damping_ratios = VectorXd::Constant(2, 0.05);
  const SingleLink link(p);
  const auto ss = link.state_space();
  const int n = 2;
  // hub motion θ = a (1 − cos(ωt)) on [0, T]; RK4 on both systems with the same step.
  const double w = 3.0, T = 3.0, dt = 1e-3;
  double rel[2];
  for (int ia = 0; ia < 2; ++ia) {
    const double a = ia == 0 ? 1e-4 : 1e-2;
    auto th = [&](double t) { return a * (1 - std::cos(w * t)); };
    auto thd = [&](double t) { return a * w * std::sin(w * t); };
    auto thdd = [&](double t) { return a * w * w * std::cos(w * t); };
    VectorXd x = VectorXd::Zero(2 * n);  // (q, q̇)
    VectorXd v = VectorXd::Zero(2 * n);  // state of eq. (5); θ(0) = θ̇(0) = 0 so v(0) = 0
    auto f_nl = [&](double t, const VectorXd& z) {
      VectorXd dz(2 * n);
      dz.head(n) = z.tail(n);
      dz.tail(n) = link.acceleration(z.head(n), z.tail(n), thd(t), thdd(t));
      return dz;
    };
    auto f_lin = [&](double t, const VectorXd& z) -> VectorXd { return ss.A * z + ss.B.col(0) * th(t); };
    double max_err = 0, max_y = 0;
    for (double t = 0; t < T - 1e-12; t += dt) {
      auto rk4 = [&](auto& f, VectorXd& z) {
        const VectorXd k1 = f(t, z), k2 = f(t + dt / 2, z + dt / 2 * k1),
                       k3 = f(t + dt / 2, z + dt / 2 * k2), k4 = f(t + dt, z + dt * k3);
        z += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      };
      rk4(f_nl, x);
      rk4(f_lin, v);
      const double y_nl = link.tip_position(th(t + dt), x.head(n));
      const double y_lin = (ss.C * v)(0) + ss.D(0, 0) * th(t + dt);
      max_err = std::max(max_err, std::abs(y_nl - y_lin));
      max_y = std::max(max_y, std::abs(y_lin));
    }
    rel[ia] = max_err / max_y;
  }
  CAPTURE(rel[0], rel[1]);
  // The neglected term θ̇² K2 q is cubic in the amplitude a (θ̇² ~ a², q ~ a): the
  // relative difference is O(a²) and grows 10⁴-fold from a = 1e-4 to 1e-2.
  CHECK(rel[0] <= 1e-7);
  CHECK(rel[1] / rel[0] == Approx(1e4).epsilon(0.05));
}


TEST_CASE("damping given as c_i or as ratios", "[single_link]") {
  SingleLinkParameters p;
  p.modes = 2;
  p.damping_ratios = VectorXd::Constant(2, 0.1);
  const SingleLink a(p);
  const auto poles = a.poles();  // M_p = 0: each mode has ratio exactly ζ
  for (Eigen::Index j = 0; j < poles.size(); ++j)
    CHECK(-poles(j).real() / std::abs(poles(j)) == Approx(0.1).epsilon(1e-10));
  p.damping = a.damping_coefficients();
  p.damping_ratios = VectorXd::Constant(2, 0.5);  // ignored: c_i take precedence
  CHECK((SingleLink(p).poles() - poles).norm() <= 1e-12 * poles.norm());
}

TEST_CASE("bad single-link parameters throw errors naming them", "[single_link]") {
  // one block per parameter (a lambda returning a modified copy trips GCC 12's
  // -Wuse-after-free false positive inside Eigen)
#define FLEXINV_BAD(field, value, text)                                  \
  {                                                                      \
    SingleLinkParameters p;                                              \
    p.field = value;                                                     \
    CHECK_THROWS_WITH(SingleLink{p}, Catch::Contains(text));             \
    CHECK_THROWS_AS(SingleLink{p}, flexinv::InvalidArgument);            \
  }
  FLEXINV_BAD(length, 0.0, "length h")
  FLEXINV_BAD(length, NAN, "length h")
  FLEXINV_BAD(linear_density, -1.0, "gamma")
  FLEXINV_BAD(flexural_rigidity, 0.0, "EI")
  FLEXINV_BAD(payload_mass, -0.1, "M_p")
  FLEXINV_BAD(modes, 0, "modes n")
  FLEXINV_BAD(damping, VectorXd::Ones(3), "one value per mode")
  FLEXINV_BAD(damping_ratios, VectorXd::Constant(1, -0.1), "zeta")
  FLEXINV_BAD(damping, VectorXd::Constant(1, NAN), "c_i")
#undef FLEXINV_BAD
}
