// Impulse sequences: convolution (V of a ∗ b = V(a)·V(b) by simulation) and
// the shaped command against the pointwise sum Σ Aᵢ u(t − tᵢ).
#include <catch2/catch.hpp>

#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/impulses.hpp"
#include "flexinv/traj/rest_to_rest.hpp"
#include "shaping/mode_sim.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::shaping;

TEST_CASE("convolution multiplies the residual vibrations (simulated)") {
  const auto a = zv(Mode<double>{2.0, 0.1});
  const ImpulseSequence<double> b{{0.0, 0.3, 0.9}, {0.5, 0.2, 0.3}};
  const auto c = convolve(a, b);
  CHECK(std::abs(c.gain() - a.gain() * b.gain()) < 1e-15);
  CHECK(c.size() == 6);
  for (double w : {0.7, 1.9, 5.0}) {
    CAPTURE(w);
    CHECK(testing::simulated_V(c, w, 0.05) ==
          Approx(testing::simulated_V(a, w, 0.05) * testing::simulated_V(b, w, 0.05)).epsilon(1e-5).margin(1e-9));
  }
  // coinciding impulses merge: ZV ∗ ZV of the same mode is ZVD
  const auto zz = convolve(a, a);
  const auto d = zvd(Mode<double>{2.0, 0.1});
  REQUIRE(zz.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) CHECK(zz.amplitudes[i] == Approx(d.amplitudes[i]).margin(1e-15));
}

TEST_CASE("apply gives the delayed sum of the command, exactly, derivatives included") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  traj::RestToRestLimits<double> lim{1.0, 2.0, 15.0};
  const auto p = traj::rest_to_rest(0.5, lim);
  const ImpulseSequence<double> s{{0.0, 0.21, 0.5, 0.5 + p.duration}, {0.4, 0.3, 0.2, 0.1}};
  const auto u = apply(s, p.position);
  for (int i = 0; i < 200; ++i) {
    const double t = testing::uniform(rng, -0.5, 3.5);
    for (int d = 0; d <= 2; ++d) {
      double ref = 0;
      for (std::size_t k = 0; k < s.size(); ++k) ref += s.amplitudes[k] * p(t - s.times[k], d);
      CAPTURE(t, d);
      CHECK(u.derivative_value(t, d)(0) == Approx(ref).margin(1e-12));
    }
  }
}

TEST_CASE("impulse sequences are validated") {
  CHECK_THROWS_AS(convolve(ImpulseSequence<double>{{0.0}, {1.0, 2.0}}, ImpulseSequence<double>{{0.0}, {1.0}}),
                  DimensionError);
  CHECK_THROWS_WITH((ImpulseSequence<double>{{}, {}}.validate()), Catch::Contains("no impulses"));
}
