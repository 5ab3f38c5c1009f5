// Frequency-response fit: samples of the true G(iω) (evaluated from its
// transfer-function coefficients, not the identifier's ZpkPlant) times
// (1 + complex noise); the same accuracy targets as the time-domain fit.
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace flexinv;
using namespace flexinv::testing;

namespace {

ident::FrequencyData frf(const TruePlant& t, double noise, std::uint64_t sd) {
  const auto g = lti::to_transfer_function(t.ss);
  ident::FrequencyData d;
  d.omega = VectorXd::LinSpaced(400, std::log(0.3), std::log(60.0)).array().exp();
  d.response = g.frequency_response(d.omega);
  Rng rng(sd);
  std::normal_distribution<double> n(0, noise / std::sqrt(2.0));
  for (Eigen::Index k = 0; k < d.response.size(); ++k)
    d.response(k) *= std::complex<double>(1 + n(rng), n(rng));
  return d;
}

double closest(const CVector<double>& est, std::complex<double> truth) {
  double best = HUGE_VAL;
  for (Eigen::Index k = 0; k < est.size(); ++k) best = std::min(best, std::abs(est(k) - truth));
  return best / std::abs(truth);
}

}  // namespace

TEST_CASE("fit_frequency_response: three plants, 1 % and 5 % noise") {
  for (const auto& t : {plant_lightly_damped_nmp(), plant_close_modes(), plant_biproper()})
    for (double noise : {0.01, 0.05}) {
      ident::FrequencyFitSettings s;
      s.poles = int(t.poles.size());
      const auto r = ident::fit_frequency_response(frf(t, noise, seed(21)), s);
      CAPTURE(t.name, noise, r.message, r.model.poles.transpose(), r.model.zeros[0].transpose());
      REQUIRE(r.ok());
      double ew = 0, ez = 0, eq = 0;
      for (Eigen::Index k = 0; k < t.poles.size(); ++k) {
        if (t.poles(k).imag() <= 0) continue;
        const double wn = std::abs(t.poles(k)), zeta = -t.poles(k).real() / wn;
        bool found = false;
        for (const auto& m : r.uncertainty.modes)
          if (std::abs(m.frequency_rad_s - wn) < 0.005 * wn) {
            found = true;
            ez = std::max(ez, std::abs(m.damping_ratio - zeta) / zeta);
            ew = std::max(ew, std::abs(m.frequency_rad_s - wn) / wn);
          }
        CHECK(found);
      }
      CHECK(ez < 0.25);
      for (Eigen::Index k = 0; k < t.poles.size(); ++k) CHECK(closest(r.model.poles, t.poles(k)) < 0.005);
      REQUIRE(r.model.zeros[0].size() == t.zeros[0].size());
      for (Eigen::Index k = 0; k < t.zeros[0].size(); ++k) {
        eq = std::max(eq, closest(r.model.zeros[0], t.zeros[0](k)));
        CHECK(closest(r.model.zeros[0], t.zeros[0](k)) < 0.02);
      }
      CHECK(r.rms_relative_error < 2 * noise);
      std::cout << "FRF " << t.name << " noise " << 100 * noise << " %: max |dw|/w " << ew
                << ", max |dzeta|/zeta " << ez << ", max |dz|/|z| " << eq << ", rms rel error "
                << r.rms_relative_error << ", fits " << r.fits << "\n";
    }
}

TEST_CASE("fit_frequency_response: bad data and settings") {
  ident::FrequencyData d;
  d.omega = VectorXd::LinSpaced(10, 1, 10);
  d.response = CVector<double>::Ones(10);
  d.source = "sweep.csv";
  ident::FrequencyFitSettings s;
  s.poles = 2;
  d.omega(3) = -1;
  REQUIRE_THROWS_WITH(ident::fit_frequency_response(d, s), Catch::Matchers::Contains("sweep.csv") &&
                                                               Catch::Matchers::Contains("row 4"));
  d.omega(3) = 4;
  s.poles = 0;
  REQUIRE_THROWS_AS(ident::fit_frequency_response(d, s), InvalidArgument);
  s.poles = 9;
  REQUIRE_THROWS_AS(ident::fit_frequency_response(d, s), ident::DataError);
}
