// The EI family from its defining conditions: undamped solutions against the
// closed forms of Singhose et al. (1994, 1997), and for damped modes the hump
// and zero conditions checked by simulating the shaped step through the mode
// at the special frequencies the solver reports (V = 5 % at every hump, a
// local maximum; V = 0 at every zero; V ≤ 5 % between the outer zeros).
#include <catch2/catch.hpp>

#include "flexinv/shaping/ei.hpp"
#include "shaping/mode_sim.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::shaping;
using Status = EiResult<double>::Status;

TEST_CASE("undamped EI, two- and three-hump EI equal the published closed forms") {
  const Mode<double> m{1.0, 0.0};
  const double V = 0.05;
  const auto e1 = ei_shaper(m, 1), e2 = ei_shaper(m, 2), e3 = ei_shaper(m, 3);
  REQUIRE(e1.status == Status::solved);
  REQUIRE(e2.status == Status::solved);
  REQUIRE(e3.status == Status::solved);
  // Singhose, Seering & Singer 1994: [(1+V)/4, (1−V)/2, (1+V)/4] at 0, T/2, T
  CHECK(e1.shaper.amplitudes[0] == Approx((1 + V) / 4).margin(1e-12));
  CHECK(e1.shaper.amplitudes[1] == Approx((1 - V) / 2).margin(1e-12));
  CHECK(e1.shaper.times[2] == Approx(2 * M_PI).margin(1e-11));
  // Singhose, Porter, Tuttle & Singer 1997, two humps
  const double X = std::cbrt(V * V * (std::sqrt(1 - V * V) + 1));
  CHECK(e2.shaper.amplitudes[0] == Approx((3 * X * X + 2 * X + 3 * V * V) / (16 * X)).margin(1e-12));
  CHECK(e2.shaper.times[3] == Approx(3 * M_PI).margin(1e-11));
  // three humps
  CHECK(e3.shaper.amplitudes[0] == Approx((1 + 3 * V + 2 * std::sqrt(2 * V * (V + 1))) / 16).margin(1e-12));
  CHECK(e3.shaper.amplitudes[1] == Approx((1 - V) / 4).margin(1e-12));
  CHECK(e3.shaper.times[4] == Approx(4 * M_PI).margin(1e-11));
  // the literature's insensitivities at 5 % (EI ≈ 0.40, 2-hump ≈ 0.72, 3-hump ≈ 0.96 of the frequency)
  CHECK(insensitivity(e1.shaper, m).width() == Approx(0.40).margin(0.01));
  CHECK(insensitivity(e2.shaper, m).width() == Approx(0.72).margin(0.01));
  CHECK(insensitivity(e3.shaper, m).width() == Approx(0.96).margin(0.01));
}

TEST_CASE("damped EI family: the defining conditions hold on the simulated mode") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(4); ++i) {
    const double omega = testing::uniform(rng, 0.5, 40);
    for (int humps = 1; humps <= 3; ++humps) {
      const double zeta = testing::uniform(rng, 0.01, humps == 3 ? 0.25 : 0.4);
      CAPTURE(omega, zeta, humps);
      const Mode<double> m{omega, zeta};
      const auto r = ei_shaper(m, humps);
      REQUIRE(r.status == Status::solved);
      REQUIRE(std::abs(r.shaper.gain() - 1) < 1e-12);
      REQUIRE(r.shaper.min_amplitude() > 0);
      REQUIRE(int(r.special_frequencies.size()) == 2 * humps + 1);
      CHECK(r.special_frequencies[std::size_t(humps)] == Approx(omega).epsilon(1e-12));
      for (std::size_t k = 0; k < r.special_frequencies.size(); ++k) {
        const double w = r.special_frequencies[k];
        CAPTURE(k, w);
        if (k % 2 == 0) {
          CHECK(testing::simulated_V(r.shaper, w, zeta) < 1e-8);  // a zero
        } else {  // a hump: V = V_tol and a local maximum
          const double v = testing::simulated_V(r.shaper, w, zeta);
          CHECK(v == Approx(0.05).margin(2e-6));
          CHECK(testing::simulated_V(r.shaper, w * (1 + 1e-3), zeta) < v);
          CHECK(testing::simulated_V(r.shaper, w * (1 - 1e-3), zeta) < v);
        }
      }
      // V ≤ V_tol between the outer zeros (simulated at 40 frequencies)
      const double lo = r.special_frequencies.front(), hi = r.special_frequencies.back();
      for (int k = 0; k <= 40; ++k)
        CHECK(testing::simulated_V(r.shaper, lo + (hi - lo) * k / 40.0, zeta) < 0.05 + 2e-6);
    }
  }
}

TEST_CASE("EI beyond the damping where its conditions have a solution: K-weighted fallback, said so") {
  const Mode<double> m{3.207, 0.3617};  // the Piazzi & Visioli design mode
  const auto r = ei_shaper(m, 3);
  REQUIRE(r.status == Status::fallback);
  CHECK_THAT(r.message, Catch::Contains("no solution"));
  CHECK(r.shaper.min_amplitude() > 0);
  CHECK(std::abs(r.shaper.gain() - 1) < 1e-12);
  CHECK(testing::simulated_V(r.shaper, m.omega, m.zeta) <= 0.05);
}

TEST_CASE("ei_shaper rejects bad arguments") {
  const Mode<double> m{1.0, 0.1};
  CHECK_THROWS_WITH(ei_shaper(m, 4), Catch::Contains("humps"));
  EiSettings<double> st;
  st.tolerance = 0.7;
  CHECK_THROWS_WITH(ei_shaper(m, 1, st), Catch::Contains("tolerance"));
}
