// Identification of plants made here (issue 23, done-when item 1): records from the
// exact continuous-time response of the true plant (lti::ForcedResponder, not the
// identifier's lti::discretize simulator) plus seeded noise; validation on a second
// record with another input and noise realization.
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>

using namespace flexinv;
using namespace flexinv::testing;

namespace {

/// Relative distance of the closest root of `est` to `truth` (absolute if truth = 0).
double closest(const CVector<double>& est, std::complex<double> truth) {
  double best = HUGE_VAL;
  for (Eigen::Index k = 0; k < est.size(); ++k) best = std::min(best, std::abs(est(k) - truth));
  return best / std::max(std::abs(truth), 1e-300);
}

/// The estimate of zero `truth` (Im >= 0 member) and whether its intervals hold it.
bool zero_in_interval(const std::vector<ident::RootEstimate>& zs, std::complex<double> truth) {
  for (const auto& z : zs)
    if (std::abs(z.value - std::complex<double>(truth.real(), std::abs(truth.imag()))) <
        0.2 * std::abs(truth))
      return z.real_ci[0] <= truth.real() && truth.real() <= z.real_ci[1] &&
             z.imag_ci[0] <= std::abs(truth.imag()) && std::abs(truth.imag()) <= z.imag_ci[1];
  return false;
}

struct Case {
  TruePlant plant;
  double noise;
};

void check_plant(const TruePlant& t, double noise, std::uint64_t seed, Eigen::Index N = 3000) {
  const double h = 0.02;
  const auto est = measured_record(t, N, h, noise, seed);
  const auto val = measured_record(t, N, h, noise, seed + 1000);
  const auto r = ident::identify(est);
  CAPTURE(t.name, noise, seed, r.message);
  REQUIRE(r.ok());
  const auto& m = r.refined.model;
  REQUIRE(m.poles.size() == t.poles.size());
  // Modes: natural frequency within 0.5 %, damping ratio within 25 %.
  const auto& modes = r.refined.uncertainty.modes;
  std::vector<std::complex<double>> true_pairs;
  for (Eigen::Index k = 0; k < t.poles.size(); ++k)
    if (t.poles(k).imag() > 0) true_pairs.push_back(t.poles(k));
  std::sort(true_pairs.begin(), true_pairs.end(),
            [](auto a, auto b) { return std::abs(a) < std::abs(b); });
  REQUIRE(modes.size() == true_pairs.size());
  double worst_w = 0, worst_z = 0, worst_zero = 0;
  for (std::size_t q = 0; q < modes.size(); ++q) {
    const double wn = std::abs(true_pairs[q]), zeta = -true_pairs[q].real() / wn;
    const double ew = std::abs(modes[q].frequency_rad_s - wn) / wn;
    const double ez = std::abs(modes[q].damping_ratio - zeta) / zeta;
    CAPTURE(q, wn, zeta, modes[q].frequency_rad_s, modes[q].damping_ratio);
    CHECK(ew < 0.005);
    CHECK(ez < 0.25);
    worst_w = std::max(worst_w, ew);
    worst_z = std::max(worst_z, ez);
  }
  // Poles overall (real poles included) within 0.5 %.
  for (Eigen::Index k = 0; k < t.poles.size(); ++k) CHECK(closest(m.poles, t.poles(k)) < 0.005);
  // Zeros: the right number per channel, each within 2 % or inside its intervals.
  for (std::size_t c = 0; c < t.zeros.size(); ++c) {
    CAPTURE(c, t.zeros[c].transpose(), m.zeros[c].transpose());
    REQUIRE(m.zeros[c].size() == t.zeros[c].size());
    for (Eigen::Index k = 0; k < t.zeros[c].size(); ++k) {
      const double e = closest(m.zeros[c], t.zeros[c](k));
      worst_zero = std::max(worst_zero, e);
      CHECK((e < 0.02 || zero_in_interval(r.refined.uncertainty.zeros[c], t.zeros[c](k))));
    }
  }
  const VectorXd fit = ident::validation_nrmse_percent(m, val);
  CAPTURE(fit.transpose());
  // At 1 % noise the done-when target is 95 %; the noise alone caps the fit near
  // 100 (1 − noise), so at 5 % noise we ask for 90 %.
  CHECK(fit.minCoeff() >= (noise <= 0.01 ? 95.0 : 90.0));
  std::cout << t.name << " noise " << 100 * noise << " %: max |dw|/w " << worst_w << ", max |dzeta|/zeta "
            << worst_z << ", max |dz|/|z| " << worst_zero << ", validation NRMSE " << fit.transpose()
            << ", fits " << r.refined.fits << ", time " << r.subspace.wall_time_s + r.refined.wall_time_s
            << " s\n";
}

}  // namespace

TEST_CASE("identify: lightly damped modes (zeta <= 0.02), non-minimum-phase zero, strictly proper") {
  for (double noise : {0.01, 0.05}) check_plant(plant_lightly_damped_nmp(), noise, seed(11));
}

TEST_CASE("identify: close modes (8 % apart) with an antiresonance between") {
  for (double noise : {0.01, 0.05}) check_plant(plant_close_modes(), noise, seed(11));
}

TEST_CASE("identify: biproper plant with a non-minimum-phase zero and a real pole") {
  for (double noise : {0.01, 0.05}) check_plant(plant_biproper(), noise, seed(11));
}

TEST_CASE("identify: 2x2 MIMO modal plant, common poles, zeros per channel") {
  for (double noise : {0.01, 0.05}) check_plant(plant_mimo(), noise, seed(11));
}

TEST_CASE("refine_output_error: a given relative degree is kept") {
  const auto t = plant_lightly_damped_nmp();
  const auto est = measured_record(t, 3000, 0.02, 0.01, seed(11));
  ident::IdentifySettings s;
  s.refine.relative_degree = 3;
  const auto r = ident::identify(est, s);
  REQUIRE(r.ok());
  CHECK(r.refined.fits == 1);
  REQUIRE(r.refined.model.zeros[0].size() == 1);
  CHECK(std::abs(r.refined.model.zeros[0](0) - 20.0) < 0.4);
  ident::OutputErrorSettings bad;
  bad.relative_degree = 9;
  REQUIRE_THROWS_AS(ident::refine_output_error(est, r.subspace.model, bad), InvalidArgument);
}
