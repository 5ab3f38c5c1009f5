// The comparison's measurement: modal_response against the lti core's exact
// forced response of a modal realization (matrix exponentials), and measure()
// against planted analytic answers (a second-order step response whose 2 %
// settling time and overshoot are found by dense evaluation of its closed form).
#include <catch2/catch.hpp>

#include "flexinv/compare/modal_response.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::compare;
using Cx = std::complex<double>;

namespace {

inversion::ZpkPlant<double> random_plant(testing::Rng& rng, bool proper_direct) {
  const int pairs = 1 + int(rng() % 3);
  CVector<double> p(2 * pairs + 1), z(proper_direct ? 2 * pairs + 1 : 2 * pairs - 1);
  for (int i = 0; i < pairs; ++i) {
    const Cx q(-testing::uniform(rng, 0.05, 3), testing::uniform(rng, 0.5, 80));
    p[2 * i] = q;
    p[2 * i + 1] = std::conj(q);
  }
  p[2 * pairs] = -testing::uniform(rng, 0.5, 20);
  for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = testing::uniform(rng, -30, 30);
  return inversion::ZpkPlant<double>::with_dc_gain(z, p, testing::uniform(rng, 0.5, 2));
}

lti::PiecewisePolynomial<double> random_command(testing::Rng& rng) {
  std::vector<double> br{testing::uniform(rng, -1, 0)};
  std::vector<Eigen::VectorXd> co;
  for (int k = 0; k < 30; ++k) {
    Eigen::VectorXd c(4);
    for (int j = 0; j < 4; ++j) c[j] = testing::uniform(rng, -1, 1);
    co.push_back(c);
    br.push_back(br.back() + testing::uniform(rng, 1e-4, 0.3));
  }
  co.push_back(Eigen::VectorXd::Constant(1, 0.7));
  return lti::PiecewisePolynomial<double>::from_pieces(br, co);
}

}  // namespace

TEST_CASE("modal_response equals the exact forced response of a modal realization") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(10); ++i) {
    const auto g = random_plant(rng, i % 2 == 0);
    const auto u = random_command(rng);
    const VectorXd t = VectorXd::LinSpaced(700, u.breakpoint(0), u.breakpoints().back() + 8);
    const VectorXd y = modal_response(ModalPlant(g), u, t);
    const auto ref = lti::forced_response(inversion::modal_realization(g), u, VectorXd(), u.breakpoint(0), t);
    const double scale = ref.y.cwiseAbs().maxCoeff();
    CAPTURE(i, scale);
    CHECK((y.transpose() - ref.y.row(0)).cwiseAbs().maxCoeff() < 1e-10 * std::max(1.0, scale));
    // G(0) from the residues: rounding relative to the sum of the terms' sizes
    const ModalPlant mp(g);
    double terms = std::abs(mp.direct());
    for (std::size_t k = 0; k < mp.poles().size(); ++k) terms += mp.weights()[k] * std::abs(mp.residues()[k] / mp.poles()[k]);
    CHECK(std::abs(mp.dc_gain() - g.dc_gain()) <= 1e-13 * terms);
  }
}

TEST_CASE("measure: planted second-order step, settle time and residual from the closed form") {
  for (double zeta : {0.05, 0.3, 0.7}) {
    const double w = 2.5, wd = w * std::sqrt(1 - zeta * zeta);
    CAPTURE(zeta);
    CVector<double> p(2), z(0);
    p << Cx(-zeta * w, wd), Cx(-zeta * w, -wd);
    const ModalPlant g(inversion::ZpkPlant<double>::with_dc_gain(z, p, 1.0));
    // a ramp to 1 over [0, 0.4] then hold
    const auto u = lti::PiecewisePolynomial<double>::from_pieces(
        {0.0, 0.4}, {(Eigen::VectorXd(2) << 0.0, 2.5).finished(), Eigen::VectorXd::Constant(1, 1.0)});
    // closed form of the ramp response y(t) = (r(t) − r(t − 0.4)) / 0.4, r the unit-ramp response
    auto ramp = [&](double t) {
      if (t <= 0) return 0.0;
      const double e = std::exp(-zeta * w * t);
      return t - 2 * zeta / w + e * (2 * zeta / w * std::cos(wd * t) + (2 * zeta * zeta - 1) / wd * std::sin(wd * t));
    };
    auto y = [&](double t) { return (ramp(t) - ramp(t - 0.4)) / 0.4; };
    double resid = 0, last_out = 0;
    for (int i = 0; i <= 1000000; ++i) {
      const double t = 0.4 + 100.0 * i / 1000000;
      resid = std::max(resid, std::abs(y(t) - 1));
    }
    for (int i = 0; i <= 1000000; ++i) {
      const double t = 100.0 * i / 1000000;
      if (std::abs(y(t) - 1) > 0.02) last_out = t;
    }
    const auto m = measure(g, u, 1.0);
    CHECK(m.move_start == 0);
    CHECK(m.command_end == 0.4);
    CHECK(m.y_final == Approx(1).margin(1e-14));
    CHECK(m.residual_vibration == Approx(resid).epsilon(1e-6));
    CHECK(m.settle_time == Approx(last_out).margin(1.5e-4));
    CHECK(m.settled);
  }
}

TEST_CASE("measure refuses unstable plants and commands that do not come to rest") {
  CVector<double> p(2), z(0);
  p << Cx(0.1, 3), Cx(0.1, -3);
  const ModalPlant unstable(inversion::ZpkPlant<double>::with_dc_gain(z, p, 1.0));
  const auto step = lti::PiecewisePolynomial<double>::constant(1.0);
  CHECK_THROWS_AS(measure(unstable, step, 1.0), NotApplicable);
  p << Cx(-0.1, 3), Cx(-0.1, -3);
  const ModalPlant g(inversion::ZpkPlant<double>::with_dc_gain(z, p, 1.0));
  CHECK_THROWS_WITH(measure(g, lti::PiecewisePolynomial<double>::polynomial((Eigen::VectorXd(2) << 0, 1).finished()), 1.0),
                    Catch::Contains("constant"));
  CHECK_THROWS_WITH(measure(g, step, 0.0), Catch::Contains("move"));
}
