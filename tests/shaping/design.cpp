// design() by name and multi-mode shapers: each design mode of a convolved
// shaper is cancelled (ZV family, MZV, two-hump EI) or held to 5 % (EI, three-
// hump EI), checked by simulating the shaped step through each mode.
#include <catch2/catch.hpp>

#include "flexinv/shaping/design.hpp"
#include "shaping/mode_sim.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::shaping;

TEST_CASE("multi-mode shapers cancel every design mode (simulated)") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(3); ++i) {
    std::vector<Mode<double>> modes;
    double w = testing::uniform(rng, 1, 5);
    for (int k = 0; k < 3; ++k) {
      modes.push_back({w, testing::uniform(rng, 0.0, 0.2)});
      w *= testing::uniform(rng, 2.5, 6);
    }
    for (ShaperType t : all_shaper_types) {
      CAPTURE(name(t));
      const auto r = design(t, modes);
      REQUIRE(r.status == DesignResult<double>::Status::solved);
      REQUIRE(r.factors.size() == 3);
      CHECK(std::abs(r.shaper.gain() - 1) < 1e-12);
      const bool hump_at_design = t == ShaperType::EI || t == ShaperType::EI3;
      for (const auto& m : modes) {
        CAPTURE(m.omega, m.zeta);
        const double v = testing::simulated_V(r.shaper, m.omega, m.zeta);
        // the other factors' V multiplies this mode's: ≤ 5 % at a hump, 0 at a zero
        if (hump_at_design) CHECK(v <= 0.05 + 2e-6);
        else CHECK(v < 1e-8);
      }
    }
  }
}

TEST_CASE("shaper names round-trip and unknown names are refused with the list") {
  for (ShaperType t : all_shaper_types) CHECK(parse_shaper_type(name(t)) == t);
  CHECK_THROWS_WITH(parse_shaper_type("zvdd2"), Catch::Contains("zv, zvd, zvdd, ei, ei2, ei3, mzv"));
  CHECK_THROWS_AS(design(ShaperType::ZV, std::vector<Mode<double>>{}), InvalidArgument);
}
