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

}  // namespace flexinv::testing
