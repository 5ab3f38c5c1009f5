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
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("unknown key 'limits.theta_dot_mx' (did you mean 'limits.theta_dot_max'?)"));
  j = base();
  j["sweep"]["frequency_scale"]["maximum"] = 2;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("unknown key 'sweep.frequency_scale.maximum'"));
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
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("shaping.shapers[1] = \"zx\": not an allowed value (did you mean \"zv\"?)"));
  j = base();
  j["sweep"]["runs"] = 2.5;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("runs") && Catch::Contains("integer"));
  j = base();
  j["sweep"]["damping_scale"]["distribution"] = "gauss";
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("sweep.damping_scale.distribution = \"gauss\": not an allowed value"));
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

TEST_CASE("Overdamped::split turns a pair taken past zeta = 1 into two real poles of the same omega") {
  const auto sc = read_scenario(kFile);
  const auto m0 = shaping::Mode<double>::from_pole(sc.design.poles[0]);  // zeta 0.362
  const double kd = 3.0, zeta = kd * m0.zeta;
  REQUIRE(zeta > 1);
  const auto g = perturbed(sc.design, 1.2, kd, Overdamped::split);
  REQUIRE(g.poles.size() == 2);
  const double w = 1.2 * m0.omega;
  CHECK(std::imag(g.poles[0]) == 0);
  CHECK(std::imag(g.poles[1]) == 0);
  // the pair's characteristic polynomial s² + 2ζω s + ω² from the two roots
  CHECK(std::real(g.poles[0] * g.poles[1]) == Approx(w * w).epsilon(1e-12));
  CHECK(-std::real(g.poles[0] + g.poles[1]) == Approx(2 * zeta * w).epsilon(1e-12));
  CHECK(g.dc_gain() == Approx(sc.design.dc_gain()).epsilon(1e-12));
  CHECK_THROWS_WITH(perturbed(sc.design, 1.0, 3.0, Overdamped::error), Catch::Contains("overdamped"));
}

TEST_CASE("a closed_loop scenario: strict keys, the servo loop's channels match its state space") {
  const auto sc = read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
  REQUIRE(sc.closed_loop.enabled);
  // W_ry and W_ru as zeros/poles/gain against C (sI − A)⁻¹ B of the loop at a few s
  const auto& L = sc.closed_loop.loop;
  for (const std::complex<double> s : {std::complex<double>(0.1, 0.0), {-2.0, 7.0}, {1.0, 45.0}, {0.0, 130.0}}) {
    CAPTURE(s);
    const Eigen::MatrixXcd w = L.C.cast<std::complex<double>>() *
                               (s * Eigen::MatrixXcd::Identity(L.states(), L.states()) - L.A.cast<std::complex<double>>())
                                   .partialPivLu()
                                   .solve(L.B.cast<std::complex<double>>());
    CHECK(std::abs(sc.design(s) - w(0, 0)) <= 1e-8 * std::abs(w(0, 0)));
    CHECK(std::abs(sc.closed_loop.to_input(s) - w(1, 0)) <= 1e-8 * std::abs(w(1, 0)));
  }
  CHECK(std::abs(sc.design.dc_gain() - 1) < 1e-9);  // the error integrator: W_ry(0) = 1
  io::Json j = io::read_json(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
  j["closed_loop"]["input_bund"] = 4;
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("unknown key 'closed_loop.input_bund' (did you mean 'closed_loop.input_bound'?)"));
  j = io::read_json(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
  j["limits"] = io::Json::object();
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("does not apply with closed_loop"));
  j = io::read_json(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
  j.erase("closed_loop");
  CHECK_THROWS_WITH(parse_scenario(j, "f.json"), Catch::Contains("needs a closed_loop"));
}
