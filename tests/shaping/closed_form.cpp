// ZV, ZVD, ZVDD (Singer & Seering 1990) and MZV with damping: V = 0 at the
// design mode by simulating the shaped step through the mode (lti core), the
// derivative conditions as the order of contact of V at the design frequency
// (V ∝ |Δω|ⁿ for the n-th ZV power, measured by simulation), and the
// undamped insensitivities against V = |cos(πk/2)|ⁿ solved by hand.
#include <catch2/catch.hpp>

#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/vibration.hpp"
#include "shaping/mode_sim.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::shaping;

TEST_CASE("ZV, ZVD, ZVDD and MZV cancel the design mode (simulated) for random damped modes") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(12); ++i) {
    const Mode<double> m{testing::uniform(rng, 0.5, 60), testing::uniform(rng, 0, 0.6)};
    CAPTURE(m.omega, m.zeta);
    for (const auto& s : {zv(m), zvd(m), zvdd(m), mzv(m)}) {
      CAPTURE(s.size());
      REQUIRE(std::abs(s.gain() - 1) < 1e-14);
      REQUIRE(s.min_amplitude() > 0);
      CHECK(testing::simulated_V(s, m.omega, m.zeta) < 1e-8);
      // the unshaped step vibrates: the check can fail
      CHECK(testing::simulated_V(ImpulseSequence<double>{{0.0}, {1.0}}, m.omega, m.zeta) > 0.99);
    }
  }
}

TEST_CASE("ZV powers: V vanishes to order n at the design frequency and damping (derivative conditions)") {
  // V(ω(1+h)) ≈ c hⁿ: doubling h multiplies V by 2ⁿ (simulated); the same in ζ
  for (double zeta : {0.0, 0.1, 0.362}) {
    const Mode<double> m{3.2, zeta};
    CAPTURE(zeta);
    int n = 1;
    for (const auto& s : {zv(m), zvd(m), zvdd(m)}) {
      CAPTURE(n);
      const double h = 0.01;
      const double v1 = testing::simulated_V(s, m.omega * (1 + h), zeta);
      const double v2 = testing::simulated_V(s, m.omega * (1 + 2 * h), zeta);
      CHECK(v2 / v1 == Approx(std::pow(2.0, n)).epsilon(0.06));
      const double dz = 0.01;
      const double w1 = testing::simulated_V(s, m.omega, zeta + dz), w2 = testing::simulated_V(s, m.omega, zeta + 2 * dz);
      if (n > 1) CHECK(w2 / w1 == Approx(std::pow(2.0, n)).epsilon(0.1));
      ++n;
    }
  }
}

TEST_CASE("undamped insensitivities match V = |cos(pi k / 2)|^n solved by hand") {
  const Mode<double> m{2.0, 0.0};
  // |cos(πk/2)|ⁿ ≤ 0.05  ⇔  k ∈ [2 acos(0.05^(1/n))/π, 2 − 2 acos(0.05^(1/n))/π]
  int n = 1;
  for (const auto& s : {zv(m), zvd(m), zvdd(m)}) {
    const double width = 2 - 4 * std::acos(std::pow(0.05, 1.0 / n)) / M_PI;
    CHECK(insensitivity(s, m).width() == Approx(width).margin(1e-9));
    ++n;
  }
  // MZV is between ZV and ZVD
  const double w = insensitivity(mzv(m), m).width();
  CHECK(w > insensitivity(zv(m), m).width());
  CHECK(w < insensitivity(zvd(m), m).width());
}

TEST_CASE("closed forms reject bad modes") {
  CHECK_THROWS_AS(zv(Mode<double>{-1.0, 0.1}), InvalidArgument);
  CHECK_THROWS_AS(zvd(Mode<double>{1.0, 1.0}), InvalidArgument);
  CHECK_THROWS_WITH(mzv(Mode<double>{1.0, -0.1}), Catch::Contains("zeta"));
  CHECK_THROWS_AS(zv_power(Mode<double>{1.0, 0.1}, 0), InvalidArgument);
}
