// The comparison's scenario files: the shipped ones parse; an unknown key (a
// typo) is an error naming the file and the key; bad values name the key and
// the value; perturbed() scales frequencies and damping as documented.
#include <catch2/catch.hpp>

#include "flexinv/compare/scenario.hpp"
#include "flexinv/shaping/vibration.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::compare;
using io::Json;

namespace {
const std::string kFile = FLEXINV_SOURCE_DIR "/scenarios/compare-piazzi-visioli.json";
Json base() { return io::read_json(kFile); }
}  // namespace

TEST_CASE("the Piazzi & Visioli comparison scenario parses") {
  const auto sc = read_scenario(kFile);
  CHECK(sc.name == "compare-piazzi-visioli");
  CHECK(sc.shapers.size() == 7);
  REQUIRE(sc.modes.size() == 1);
  CHECK(sc.modes[0].omega == Approx(std::hypot(1.16, 2.99)).epsilon(1e-12));
  CHECK(sc.theta_f() == Approx(0.083).epsilon(1e-12));
  CHECK(sc.true_plant.poles.size() == 8);
  CHECK(sc.sweep.runs > 0);
}

TEST_CASE("unknown keys are errors that name the file, the object and the key") {
  Json j = base();
  j["setle_band"] = 0.05;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("f.json") && Catch::Contains("'setle_band'"));
  j = base();
  j["limits"]["theta_dot_mx"] = 2;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("limits") && Catch::Contains("'theta_dot_mx'"));
  j = base();
  j["sweep"]["frequency_scale"]["maximum"] = 2;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("frequency_scale") && Catch::Contains("'maximum'"));
  j = base();
  j["plant"]["pole"] = 1;
  CHECK_THROWS_AS(parse_scenario(j, "f.json"), ScenarioError);
}

TEST_CASE("bad values name the key and the value") {
  Json j = base();
  j["settle_band"] = 1.5;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("settle_band") && Catch::Contains("1.5"));
  j = base();
  j["limits"]["theta_ddot_max"] = -2;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("theta_ddot_max") && Catch::Contains("-2"));
  j = base();
  j["shaping"]["shapers"] = {"zv", "zx"};
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("'zx'"));
  j = base();
  j["sweep"]["runs"] = 2.5;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("runs") && Catch::Contains("integer"));
  j = base();
  j["sweep"]["damping_scale"]["distribution"] = "gauss";
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("'gauss'"));
  j = base();
  j["limits"]["theta_max"] = 0.05;  // below theta_f = 0.083
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("theta_max") && Catch::Contains("0.05"));
  j = base();
  j["app"] = "flexinv-optimal-inversion";
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("another app"));
}

TEST_CASE("perturbed scales frequencies and damping ratios, keeps the DC gain") {
  const auto sc = read_scenario(kFile);
  const auto g = perturbed(sc.true_plant, 1.3, 2.0);
  CHECK(g.dc_gain() == Approx(sc.true_plant.dc_gain()).epsilon(1e-12));
  for (Eigen::Index i = 0; i < g.poles.size(); ++i) {
    if (std::imag(g.poles[i]) <= 0) continue;
    const auto m0 = shaping::Mode<double>::from_pole(sc.true_plant.poles[i]);
    const auto m1 = shaping::Mode<double>::from_pole(g.poles[i]);
    CHECK(m1.omega == Approx(1.3 * m0.omega).epsilon(1e-12));
    CHECK(m1.zeta == Approx(2.0 * m0.zeta).epsilon(1e-12));
  }
  // G(s/k) at s·k equals G(s) with only frequency scaling
  const auto h = perturbed(sc.true_plant, 0.7, 1.0);
  const std::complex<double> s(0.3, 2.0);
  CHECK(std::abs(h(s * 0.7) - sc.true_plant(s)) < 1e-12 * std::abs(sc.true_plant(s)));
  CHECK_THROWS_WITH(perturbed(sc.design, 1.0, 3.0), Catch::Contains("overdamped"));
}
