#pragma once
/// \file shaping/impulses.hpp
/// Impulse sequences (input shapers): Σ Aᵢ δ(t − tᵢ), their convolution
/// (multi-mode shapers) and their application to a command (the shaped
/// command u ∗ shaper = Σ Aᵢ u(t − tᵢ)).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace flexinv::shaping {

/// Σ Aᵢ δ(t − tᵢ). Invariant (checked by validate()): same sizes, at least one
/// impulse, finite entries, times strictly increasing and starting at 0.
template <class Scalar = double>
struct ImpulseSequence {
  std::vector<Scalar> times;       ///< tᵢ (s), t₀ = 0, strictly increasing
  std::vector<Scalar> amplitudes;  ///< Aᵢ (a unit-gain shaper has Σ Aᵢ = 1)

  /// Number of impulses.
  std::size_t size() const { return times.size(); }
  /// t_last − t₀: the delay the shaper adds to a command (s).
  Scalar duration() const { return times.empty() ? Scalar(0) : times.back() - times.front(); }
  /// Σ Aᵢ.
  Scalar gain() const {
    Scalar s = 0;
    for (Scalar a : amplitudes) s += a;
    return s;
  }
  /// Smallest amplitude.
  Scalar min_amplitude() const { return *std::min_element(amplitudes.begin(), amplitudes.end()); }

  /// Throws InvalidArgument naming the offending entry.
  void validate(const char* name = "impulse sequence") const {
    flexinv::detail::require<DimensionError>(times.size() == amplitudes.size(), name, ": ", times.size(),
                                    " times but ", amplitudes.size(), " amplitudes; give one time per amplitude");
    flexinv::detail::require(!times.empty(), name, ": no impulses; give at least one");
    for (std::size_t i = 0; i < times.size(); ++i) {
      flexinv::detail::require(std::isfinite(times[i]) && std::isfinite(amplitudes[i]), name, ": impulse ", i,
                      " is not finite (t = ", times[i], ", A = ", amplitudes[i], ")");
      if (i > 0)
        flexinv::detail::require(times[i] > times[i - 1], name, ": times must be strictly increasing (t[", i,
                        "] = ", times[i], " after ", times[i - 1], ")");
    }
    flexinv::detail::require(times.front() == Scalar(0), name, ": the first impulse must be at t = 0 (got ",
                    times.front(), ")");
  }
};

/// The convolution a ∗ b: impulses at tᵢ + tⱼ with amplitude AᵢBⱼ; impulses
/// closer than merge_tol (relative to the total duration) are merged. The
/// residual vibration of the result is the product of the two (Singer &
/// Seering's multi-mode construction).
template <class Scalar>
ImpulseSequence<Scalar> convolve(const ImpulseSequence<Scalar>& a, const ImpulseSequence<Scalar>& b,
                                 Scalar merge_tol = Scalar(1e-12)) {
  a.validate("convolve: a");
  b.validate("convolve: b");
  std::vector<std::pair<Scalar, Scalar>> all;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      all.emplace_back(a.times[i] + b.times[j], a.amplitudes[i] * b.amplitudes[j]);
  std::sort(all.begin(), all.end());
  const Scalar tol = merge_tol * std::max(Scalar(1), a.duration() + b.duration());
  ImpulseSequence<Scalar> c;
  for (const auto& [t, amp] : all) {
    if (!c.times.empty() && t - c.times.back() <= tol) {
      c.amplitudes.back() += amp;
    } else {
      c.times.push_back(t);
      c.amplitudes.push_back(amp);
    }
  }
  c.times.front() = 0;
  return c;
}

/// The shaped command Σ Aᵢ u(t − tᵢ) as one piecewise polynomial (exact: the
/// breakpoints of every delayed copy are merged; single-channel u).
template <class Scalar>
lti::PiecewisePolynomial<Scalar> apply(const ImpulseSequence<Scalar>& s,
                                       const lti::PiecewisePolynomial<Scalar>& u) {
  s.validate("apply: shaper");
  flexinv::detail::require<DimensionError>(u.channels() == 1, "apply: the command must have one channel (got ",
                                  u.channels(), ")");
  if (u.pieces() == 0) return u;
  std::vector<Scalar> br;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (Scalar b : u.breakpoints()) br.push_back(b + s.times[i]);
  std::sort(br.begin(), br.end());
  // merge breakpoints closer than rounding (a delayed breakpoint meeting another)
  std::vector<Scalar> merged;
  const Scalar span = std::max(Scalar(1), std::abs(br.back()) + std::abs(br.front()));
  for (Scalar b : br)
    if (merged.empty() || b - merged.back() > 64 * Tolerances<Scalar>::eps * span) merged.push_back(b);
  int deg = u.degree();
  std::vector<Vector<Scalar>> coeffs(merged.size(), Vector<Scalar>::Zero(deg + 1));
  for (std::size_t k = 0; k < merged.size(); ++k) {
    const Scalar t0 = merged[k];
    // Taylor coefficients at t0 of every delayed copy active on [t0, next)
    const Scalar probe = k + 1 < merged.size() ? (t0 + merged[k + 1]) / 2 : t0 + 1;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Index piece = u.piece_at(probe - s.times[i]);
      if (piece < 0) continue;
      const Scalar tau = t0 - s.times[i] - u.breakpoint(piece);  // local time of t0 in that piece
      Scalar fact = 1;
      for (int d = 0; d <= deg; ++d) {
        if (d > 0) fact *= Scalar(d);
        coeffs[k][d] += s.amplitudes[i] * u.local_derivative(piece, tau, d)(0) / fact;
      }
    }
  }
  for (auto& c : coeffs) {  // exact trailing zeros off (a final constant piece is degree 0)
    Eigen::Index n = c.size();
    while (n > 1 && c[n - 1] == Scalar(0)) --n;
    c.conservativeResize(n);
  }
  return lti::PiecewisePolynomial<Scalar>::from_pieces(merged, coeffs);
}

}  // namespace flexinv::shaping
