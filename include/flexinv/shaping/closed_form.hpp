#pragma once
/// \file shaping/closed_form.hpp
/// The shapers with a closed form under damping: ZV, ZVD, ZVDD (Singer &
/// Seering, "Preshaping command inputs to reduce system vibration", 1990) and
/// MZV (three impulses 3/8 of a damped period apart, as in Singhose's modified
/// shapers and the Klipper firmware). With K = exp(−ζπ/√(1 − ζ²)):
///   ZV   [1, K]/(1 + K)                at 0, T_d/2
///   ZVD  [1, 2K, K²]/(1 + K)²          at 0, T_d/2, T_d
///   ZVDD [1, 3K, 3K², K³]/(1 + K)³     at 0, T_d/2, T_d, 3T_d/2
/// (the n-th power of ZV: V and its first n − 1 derivatives in ω and ζ vanish
/// at the design mode); MZV: [a, bK', aK'²]/(2a + bK' + aK'²) at 0, 3T_d/8,
/// 3T_d/4 with a = 1 − 1/√2, b = √2 − 1, K' = exp(−(3/4)ζπ/√(1 − ζ²)), V = 0.

#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"

#include <cmath>

namespace flexinv::shaping {

/// The n-fold ZV convolution power (n = 1: ZV, 2: ZVD, 3: ZVDD, ...): binomial
/// amplitudes C(n, i) Kⁱ / (1 + K)ⁿ at i·T_d/2.
template <class Scalar>
ImpulseSequence<Scalar> zv_power(const Mode<Scalar>& m, int n) {
  m.validate();
  flexinv::detail::require(n >= 1 && n <= 12, "zv_power: n must be in 1..12 (got ", n, ")");
  const Scalar K = std::exp(-m.zeta * Scalar(M_PI) / std::sqrt(1 - m.zeta * m.zeta));
  ImpulseSequence<Scalar> s;
  Scalar binom = 1, Kp = 1;
  const Scalar norm = std::pow(1 + K, Scalar(n));
  for (int i = 0; i <= n; ++i) {
    s.times.push_back(Scalar(i) * m.period_d() / 2);
    s.amplitudes.push_back(binom * Kp / norm);
    binom = binom * Scalar(n - i) / Scalar(i + 1);
    Kp *= K;
  }
  return s;
}

/// Zero vibration (two impulses): V = 0 at the design mode.
template <class Scalar>
ImpulseSequence<Scalar> zv(const Mode<Scalar>& m) { return zv_power(m, 1); }
/// Zero vibration and derivative (three impulses).
template <class Scalar>
ImpulseSequence<Scalar> zvd(const Mode<Scalar>& m) { return zv_power(m, 2); }
/// Zero vibration and two derivatives (four impulses).
template <class Scalar>
ImpulseSequence<Scalar> zvdd(const Mode<Scalar>& m) { return zv_power(m, 3); }

/// Modified ZV: three impulses 3T_d/8 apart with V = 0 at the design mode;
/// shorter than ZVD (3/4 of a period), more robust than ZV.
template <class Scalar>
ImpulseSequence<Scalar> mzv(const Mode<Scalar>& m) {
  m.validate();
  const Scalar a = 1 - 1 / std::sqrt(Scalar(2)), b = std::sqrt(Scalar(2)) - 1;
  const Scalar K = std::exp(-Scalar(0.75) * m.zeta * Scalar(M_PI) / std::sqrt(1 - m.zeta * m.zeta));
  const Scalar norm = a + b * K + a * K * K;
  const Scalar dt = Scalar(0.375) * m.period_d();
  return ImpulseSequence<Scalar>{{Scalar(0), dt, 2 * dt}, {a / norm, b * K / norm, a * K * K / norm}};
}

}  // namespace flexinv::shaping
