// Subspace start: exact on noiseless data (the inverse ZOH recovers the continuous
// poles), the stabilization test rejects the noise modes an over-estimated order
// brings in, and a fixed order is honoured.
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace flexinv;
using namespace flexinv::testing;

namespace {
double closest(const CVector<double>& est, std::complex<double> truth) {
  double best = HUGE_VAL;
  for (Eigen::Index k = 0; k < est.size(); ++k) best = std::min(best, std::abs(est(k) - truth));
  return best / std::abs(truth);
}
}  // namespace

TEST_CASE("subspace_identify: noiseless record gives the continuous poles and zeros") {
  for (const auto& t : {plant_lightly_damped_nmp(), plant_biproper(), plant_mimo()}) {
    CAPTURE(t.name);
    const auto rec = measured_record(t, 2000, 0.02, 0.0, seed(3));
    const auto r = ident::subspace_identify(rec);
    REQUIRE(r.ok());
    CHECK(r.order == t.poles.size());
    for (Eigen::Index k = 0; k < t.poles.size(); ++k) CHECK(closest(r.model.poles, t.poles(k)) < 1e-6);
    if (t.ss.is_siso())
      for (Eigen::Index k = 0; k < t.zeros[0].size(); ++k) CHECK(closest(r.model.zeros[0], t.zeros[0](k)) < 5e-3);  // the start only: zeros of a model with a tiny D
  }
}

TEST_CASE("subspace_identify: stabilization rejects noise modes of an over-estimated order") {
  const auto t = plant_close_modes();
  const auto rec = measured_record(t, 3000, 0.02, 0.05, seed(4));
  ident::SubspaceSettings s;
  s.noise_factor = 0.5;  // the singular-value rule now keeps noise directions
  const auto r = ident::subspace_identify(rec, s);
  REQUIRE(r.ok());
  CAPTURE(r.message, r.order_from_singular_values);
  CHECK(r.order_from_singular_values > 4);
  CHECK(r.order < r.order_from_singular_values);
  CHECK(r.rejected.size() >= 2);
  for (const auto& why : r.rejected) CHECK(why.find("not stable across orders") != std::string::npos);
  for (Eigen::Index k = 0; k < t.poles.size(); ++k) CHECK(closest(r.model.poles, t.poles(k)) < 0.01);
  // the diagram holds every order
  CHECK(r.diagram.back().order >= r.order_from_singular_values);
}

TEST_CASE("subspace_identify: a fixed order is kept, bad settings refused") {
  const auto t = plant_biproper();
  const auto rec = measured_record(t, 1500, 0.02, 0.01, seed(5));
  ident::SubspaceSettings s;
  s.order = 5;
  const auto r = ident::subspace_identify(rec, s);
  REQUIRE(r.ok());
  CHECK(r.order_from_singular_values == 5);
  CHECK(r.order + int(r.rejected.size()) >= 4);
  s.order = -1;
  REQUIRE_THROWS_AS(ident::subspace_identify(rec, s), InvalidArgument);
  s.order = 0;
  s.max_order = 0;
  REQUIRE_THROWS_AS(ident::subspace_identify(rec, s), InvalidArgument);
}
