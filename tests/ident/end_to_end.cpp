// Issue 23, done-when item 2: a plant identified from a noisy record goes into the
// minimum-time inversion unchanged (zeros, poles, DC gain: the `plant` block of
// flexinv-optimal-inversion); its τ* is within 2 % of the one designed on the true
// plant, and its command fed through the TRUE plant (exact forced response) leaves a
// residual within 1 % of the move, or twice that of the true-plant design if larger.
#include "flexinv/ident.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/verify.hpp"
#include "inversion/random_plants.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace flexinv;
using namespace flexinv::testing;

namespace {

struct Design {
  double tau_star;
  double residual_true;  // residual of its command through the true plant
};

Design design(const inversion::ZpkPlant<double>& model, const inversion::ZpkPlant<double>& truth, double y1,
              const inversion::HubLimits<double>& lim) {
  const auto e = inversion::InverseExpansion<double>::from_plant(model);
  const auto r = inversion::minimum_time(e, 2, y1, lim);
  REQUIRE(std::isfinite(r.tau_star));
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(2, y1, r.tau_star));
  const auto tr = inversion::truncate(inv, 1e-9, 1e-9);
  const double t_end = std::max(tr.t_f, r.tau_star) + 20.0;
  const auto grid = inversion::uniform_grid(tr.preaction_start, t_end, 20001);
  const auto c = inversion::simulate_tip(truth, inv, tr, grid);
  return {r.tau_star, c.residual};
}

}  // namespace

TEST_CASE("identify -> minimum_time: Piazzi & Visioli's Table I plant identified at 1 % noise") {
  const auto g = piazzi_visioli_table1_plant();
  TruePlant t{"piazzi_visioli_table1", inversion::modal_realization(g), g.poles, {g.zeros}};
  const auto rec = measured_record(t, 8000, 0.005, 0.01, seed(31), 2);
  ident::IdentifySettings st;
  st.subspace.max_order = 20;  // a longer horizon (0.22 s) resolves the 3 rad/s mode beside the 102 rad/s one
  const auto id = ident::identify(rec, st);
  CAPTURE(id.message, id.refined.model.poles.transpose(), id.refined.model.zeros[0].transpose());
  REQUIRE(id.ok());
  const auto model = id.refined.model.channel();
  const double y1 = 0.1;
  const inversion::HubLimits<double> lim{-1e-3, 0.084, 1.0, 2.0};
  const Design on_truth = design(g, g, y1, lim);
  const Design on_model = design(model, g, y1, lim);
  const double dtau = std::abs(on_model.tau_star - on_truth.tau_star) / on_truth.tau_star;
  std::cout << "end to end: tau* true " << on_truth.tau_star << ", identified " << on_model.tau_star << " (rel "
            << dtau << "); residual through the true plant " << on_model.residual_true << " m (true design "
            << on_truth.residual_true << " m, move " << y1 << " m)\n";
  CAPTURE(on_truth.tau_star, on_model.tau_star, on_truth.residual_true, on_model.residual_true);
  CHECK(dtau < 0.02);
  CHECK(on_model.residual_true <= std::max(0.01 * y1, 2 * on_truth.residual_true));
}
