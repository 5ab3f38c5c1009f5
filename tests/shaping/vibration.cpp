// V(ω) of arbitrary impulse sequences against the simulated shaped step, and
// insensitivity() on curves with planted crossings.
#include <catch2/catch.hpp>

#include "flexinv/shaping/vibration.hpp"
#include "shaping/mode_sim.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::shaping;

TEST_CASE("residual_vibration of random sequences equals the simulated residual ratio") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(20); ++i) {
    ImpulseSequence<double> s;
    const int n = 1 + int(rng() % 5);
    double t = 0;
    for (int k = 0; k < n; ++k) {
      s.times.push_back(t);
      s.amplitudes.push_back(testing::uniform(rng, -0.3, 1.0));
      t += testing::uniform(rng, 0.05, 1.5);
    }
    if (std::abs(s.gain()) < 0.1) continue;
    const Mode<double> m{testing::uniform(rng, 0.5, 20), testing::uniform(rng, 0, 0.5)};
    CAPTURE(i, n, m.omega, m.zeta);
    CHECK(residual_vibration(s, m) == Approx(testing::simulated_V(s, m.omega, m.zeta)).epsilon(1e-5).margin(1e-9));
  }
}

TEST_CASE("vibration_vector's omega-derivative matches central differences") {
  const ImpulseSequence<double> s{{0.0, 0.4, 1.1}, {0.3, 0.5, 0.2}};
  std::complex<double> d;
  const double w = 3.0, z = 0.2, h = 1e-6;
  vibration_vector(s, w, z, &d);
  const auto fd = (vibration_vector(s, w + h, z) - vibration_vector(s, w - h, z)) / (2 * h);
  CHECK(std::abs(d - fd) < 1e-8);
}

TEST_CASE("insensitivity_of finds planted crossings") {
  // f(k) = 0.05 |k − 1| / 0.2 + 0.01 on the left side ... asymmetric V-shape
  auto f = [](double k) { return k < 1 ? 0.2 * (1 - k) : 0.1 * (k - 1); };  // ≤ 0.05 on [0.75, 1.5]
  const auto r = insensitivity_of<double>(f);
  CHECK(r.lo == Approx(0.75).margin(1e-10));
  CHECK(r.hi == Approx(1.5).margin(1e-10));
  CHECK(r.width() == Approx(0.75).margin(1e-10));
  // V(1) above the tolerance: width 0
  CHECK(insensitivity_of<double>([](double) { return 0.2; }).width() == 0);
}

TEST_CASE("residual_vibration rejects bad input") {
  const Mode<double> m{1.0, 0.1};
  CHECK_THROWS_WITH(residual_vibration(ImpulseSequence<double>{{0.0, 1.0}, {1.0, -1.0}}, m), Catch::Contains("sum to 0"));
  CHECK_THROWS_WITH(residual_vibration(ImpulseSequence<double>{{0.0, 0.0}, {0.5, 0.5}}, m), Catch::Contains("increasing"));
  CHECK_THROWS_WITH(residual_vibration(ImpulseSequence<double>{{0.1}, {1.0}}, m), Catch::Contains("t = 0"));
  CHECK_THROWS_AS(residual_vibration(ImpulseSequence<double>{{0.0}, {1.0}}, Mode<double>{0.0, 0.1}), InvalidArgument);
}
