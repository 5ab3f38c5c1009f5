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

#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/forced_response.hpp"

TEST_CASE("Jetto, Orsini & Romagnoli comparison: every command simulated through the servo loop's state space") {
  CompareScenario sc = read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-jetto.json");
  REQUIRE(sc.closed_loop.enabled);
  sc.robustness.frequency_points = 11;
  sc.robustness.damping_points = 5;
  const Comparison c = run_comparison(sc);
  REQUIRE_FALSE(c.has_inversion);  // zeros ±56.5i of (36): not applicable, and said so
  bool noted = false;
  for (const auto& n : c.notes) noted = noted || n.find("exact_inversion: not applicable") != std::string::npos;
  CHECK(noted);
  REQUIRE(c.has_pseudo);
  REQUIRE(c.methods.size() == 9);  // unshaped, 7 shapers, pseudo_inversion
  // the independent path: the loop r -> (y, u) of lti::servo_design, balanced, by exact matrix exponentials
  const auto& L = sc.closed_loop.loop;
  const VectorXd dsc = lti::balancing_scaling<double>(L.A);
  const lti::StateSpace<double> bal(dsc.cwiseInverse().asDiagonal() * L.A * dsc.asDiagonal(),
                                    dsc.cwiseInverse().asDiagonal() * L.B, L.C * dsc.asDiagonal(), L.D);
  lti::ForcedResponder<double> fr(bal);
  const double bound = sc.closed_loop.input_bound, band = sc.settle_band * std::abs(sc.y1);
  double settle_unshaped = 0, settle_pseudo = 0;
  for (const auto& m : c.methods) {
    CAPTURE(m.command.name);
    const auto& r = m.command.u;
    const double t0 = r.breakpoint(0), t1 = r.breakpoint(r.pieces() - 1) + 20;
    const VectorXd ts = VectorXd::LinSpaced(Eigen::Index((t1 - t0) / 2.5e-4) + 1, t0, t1);
    const auto resp = fr(r, VectorXd::Zero(bal.states()), t0, ts);
    const VectorXd y = resp.y.row(0).transpose(), u = resp.y.row(1).transpose();
    // the limit, recomputed on a grid 4x finer than the method's own
    const double umax = u.cwiseAbs().maxCoeff();
    CHECK(m.command.limits_respected);
    CHECK(umax <= bound * (1 + 1e-6));
    CHECK(std::abs(umax - m.command.input_peak) <= 1e-4 * bound);
    // the modal measurement of y agrees with the state-space one
    CHECK((y - modal_response(ModalPlant(sc.design), r, ts)).cwiseAbs().maxCoeff() <= 1e-8);
    // settle time: inside the band from then on, outside just before
    REQUIRE(m.on_true.settled);
    const double ts_abs = m.on_true.move_start + m.on_true.settle_time;
    double after = 0, before = 0;
    for (Eigen::Index i = 0; i < ts.size(); ++i) {
      const double e = std::abs(y[i] - sc.y1);
      if (ts[i] >= ts_abs + 1e-6) after = std::max(after, e);
      if (ts[i] < ts_abs - 1e-6 && ts[i] > ts_abs - 0.05) before = std::max(before, e);
    }
    CHECK(after <= band * (1 + 1e-9));
    CHECK(before > band * (1 - 1e-3));
    if (m.command.name == "unshaped") settle_unshaped = m.on_true.settle_time;
    if (m.command.name == "pseudo_inversion") settle_pseudo = m.on_true.settle_time;
    // residual vibration after the command: from the simulated y
    double resid = 0;
    for (Eigen::Index i = 0; i < ts.size(); ++i)
      if (ts[i] >= r.breakpoint(r.pieces() - 1)) resid = std::max(resid, std::abs(y[i] - sc.y1));
    CHECK(std::abs(resid - m.on_true.residual_vibration * std::abs(sc.y1)) <= 1e-3 * std::max(resid, 1e-9) + 1e-9);
  }
  // the inversion of the loop moves faster than any reference the loop merely follows
  CHECK(settle_pseudo < 0.6 * settle_unshaped);
  const auto j = summary_json(c, nullptr, "flexinv-compare");
  for (const char* k : {"unshaped", "zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv", "pseudo_inversion"}) {
    CAPTURE(k);
    for (const char* f : {"settle_time_s", "move_start_s", "residual_vibration", "peak_velocity", "peak_acceleration",
                          "peak_input", "limits_respected"})
      CHECK(j["methods"][k].contains(f));
    CHECK(j["methods"][k]["robustness"]["residual_vibration"].size() == 11);
    CHECK(j["methods"][k]["robustness"].contains("insensitivity"));
  }
  CHECK(j["closed_loop"]["input_bound"].get<double>() == bound);
}
