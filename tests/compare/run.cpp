// One problem through every method (Piazzi & Visioli scenario): the exact
// inversion's residual on the design plant is within the truncation bound
// (|Δθ| ≤ max(ε0, ε1) through the plant's L1 gain), each V = 0 shaper leaves
// nothing on the design plant and EI 5 % of the unshaped residual amplitude,
// every command respects the limits, robustness arrays have the grid's size.
#include <catch2/catch.hpp>

#include "flexinv/compare/run.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::compare;

TEST_CASE("Piazzi & Visioli comparison: every method measured the same way") {
  CompareScenario sc = read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-piazzi-visioli.json");
  sc.robustness.frequency_points = 21;
  sc.robustness.damping_points = 5;
  const Comparison c = run_comparison(sc);
  REQUIRE(c.has_inversion);
  REQUIRE(c.methods.size() == 9);
  // L1 norm of the design plant's impulse response, bounded from the modal form
  const ModalPlant g(sc.design);
  double l1 = std::abs(g.direct());
  for (std::size_t k = 0; k < g.poles().size(); ++k)
    l1 += g.weights()[k] * std::abs(g.residues()[k]) / std::abs(std::real(g.poles()[k]));
  const double eps = std::max(sc.inversion.eps0, sc.inversion.eps1);
  double unshaped = 0;
  for (const auto& m : c.methods) {
    CAPTURE(m.command.name);
    CHECK(m.command.limits_respected);
    CHECK(m.frequency_residual.size() == 21);
    CHECK(m.damping_residual.size() == 5);
    CHECK(m.on_true.settled);
    const std::string& n = m.command.name;
    if (n == "unshaped") unshaped = m.on_design.residual_vibration;
    if (n == "exact_inversion") {
      CHECK(m.on_design.residual_vibration <= (l1 * eps + c.inversion.input_bound * l1) / sc.y1);
      CHECK(m.on_design.move_start < 0);
    }
    if (n == "zv" || n == "zvd" || n == "zvdd" || n == "mzv" || n == "ei2") CHECK(m.on_design.residual_vibration < 1e-9);
  }
  REQUIRE(unshaped > 0.01);
  // EI holds the design mode to V = 5 % of the rigid profile's residual amplitude |γ|; the
  // measured peak of a decaying sinusoid lies in [K|γ|, |γ|], K = exp(−ζπ/√(1 − ζ²)) its half-period decay
  const double z = sc.modes[0].zeta, K = std::exp(-z * M_PI / std::sqrt(1 - z * z));
  for (const auto& m : c.methods)
    if (m.command.name == "ei") {
      CHECK(m.on_design.residual_vibration <= 0.05 * unshaped / K * (1 + 1e-9));
      CHECK(m.on_design.residual_vibration >= 0.05 * unshaped * K * (1 - 1e-9));
    }
  // the summary carries the output contract
  const auto j = summary_json(c, nullptr, "flexinv-compare");
  for (const char* k : {"zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv"}) {
    CAPTURE(k);
    CHECK(j["shapers"][k].contains("times_s"));
    CHECK(j["shapers"][k].contains("amplitudes"));
    CHECK(j["shapers"][k].contains("insensitivity"));
    CHECK(j["methods"][k]["robustness"].contains("insensitivity"));
  }
  CHECK(j["methods"]["exact_inversion"].contains("settle_time_s"));
  CHECK(j["methods"]["unshaped"].contains("peak_input"));
}
