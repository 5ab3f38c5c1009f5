#pragma once
// Random proper plants for the analytic-inversion tests and benchmark: stable
// poles, simple zeros (stable and unstable, real and complex) kept away from
// the imaginary axis, DC gain 1.

#include "flexinv/inversion/analytic.hpp"
#include "support/random.hpp"

#include <complex>
#include <vector>

namespace flexinv::testing {

/// A random plant with n poles (1..8) and m ≤ n zeros; about half the zeros unstable.
inline inversion::ZpkPlant<double> random_plant(Rng& rng, int n, int m) {
  using C = std::complex<double>;
  std::vector<C> z, p;
  auto add = [&](std::vector<C>& v, int count, bool allow_unstable, double min_ratio) {
    while (int(v.size()) < count) {
      const double mag = uniform(rng, 0.8, 12.0);
      const bool complex_pair = int(v.size()) + 2 <= count && uniform(rng, 0, 1) < 0.5;
      double re = -mag * uniform(rng, min_ratio, 1.0);
      if (allow_unstable && uniform(rng, 0, 1) < 0.5) re = -re;
      if (complex_pair) {
        const double im = std::sqrt(std::max(mag * mag - re * re, 0.25));
        v.push_back(C(re, im));
        v.push_back(C(re, -im));
      } else {
        v.push_back(C(re, 0));
      }
    }
  };
  add(p, n, false, 0.05);
  add(z, m, true, 0.25);
  CVector<double> zz(m), pp(n);
  for (int i = 0; i < m; ++i) zz[i] = z[std::size_t(i)];
  for (int i = 0; i < n; ++i) pp[i] = p[std::size_t(i)];
  return inversion::ZpkPlant<double>::with_dc_gain(zz, pp, 1.0);
}

/// The one-mode plant of Piazzi & Visioli Table II with θ_f = 0.083 rad for y1 = 0.1 m.
inline inversion::ZpkPlant<double> piazzi_visioli_design_plant() {
  using C = std::complex<double>;
  CVector<double> z(2), p(2);
  z << 9.31, -6.93;
  p << C(-1.16, 2.99), C(-1.16, -2.99);
  return inversion::ZpkPlant<double>::with_dc_gain(z, p, 0.1 / 0.083);
}

/// An 8th-order plant (4 lightly damped modes; 6 zeros: an unstable and a stable pair, one
/// stable and one unstable real zero), G(0) = 1.2: the minimum-time benchmark's and tests' larger case.
inline inversion::ZpkPlant<double> eighth_order_plant() {
  using C = std::complex<double>;
  CVector<double> z(6), p(8);
  z << C(9.0, 4.0), C(9.0, -4.0), C(-3.0, 25.0), C(-3.0, -25.0), -6.5, 12.0;
  p << C(-1.2, 3.0), C(-1.2, -3.0), C(-1.7, 18.9), C(-1.7, -18.9), C(-0.9, 52.0), C(-0.9, -52.0), C(-2.1, 102.0),
      C(-2.1, -102.0);
  return inversion::ZpkPlant<double>::with_dc_gain(z, p, 1.2);
}

/// Piazzi & Visioli's Table I plant (the "true" plant; its last pole pair read as −0.17 ± 3i),
/// with G(0) = y1/θ_f for y1 = 0.1 m, θ_f = 0.083 rad.
inline inversion::ZpkPlant<double> piazzi_visioli_table1_plant() {
  using C = std::complex<double>;
  CVector<double> z(8), p(8);
  z << C(-1.87, 77.0), C(-1.87, -77.0), C(-1.12, 47.9), C(-1.12, -47.9), C(14.3, 4.0), C(14.3, -4.0), -20.1, -8.0;
  p << C(-2.07, 102.0), C(-2.07, -102.0), C(-0.83, 52.0), C(-0.83, -52.0), C(-1.66, 18.9), C(-1.66, -18.9),
      C(-0.17, 3.0), C(-0.17, -3.0);
  return inversion::ZpkPlant<double>::with_dc_gain(z, p, 0.1 / 0.083);
}

}  // namespace flexinv::testing
