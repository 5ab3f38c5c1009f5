#pragma once
/// \file shaping/ei.hpp
/// Extra-insensitive shapers with n humps (n = 1: EI, Singhose, Seering &
/// Singer 1994; n = 2, 3: Singhose, Porter, Tuttle & Singer, "Vibration
/// reduction using multi-hump input shapers", 1997), solved from their
/// defining conditions for any damping (no closed form exists with damping).
///
/// Defining conditions, n + 2 positive impulses summing to 1, frequencies in
/// units of the design ω (ζ fixed): V(ω) has 2n + 1 alternating special
/// points ω₀ < ω₁ < … < ω₂ₙ, the even ones zeros and the odd ones humps:
///   zero  ω_k: S(ω_k) = 0 (real and imaginary parts, S of vibration.hpp);
///   hump  ω_k: |S(ω_k)| = V_tol and d|S|²/dω (ω_k) = 0;
/// and the middle point ωₙ is the design frequency (a hump for odd n, a zero
/// for even n). That is 4n + 2 equations in 4n + 2 unknowns (n + 1 free
/// amplitudes, n + 1 times, 2n free frequencies). Solved by Newton (least-
/// squares steps) with continuation in ζ from the undamped closed forms of the
/// two papers.

#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace flexinv::shaping {

/// Settings of the EI-family solver (documented defaults).
template <class Scalar = double>
struct EiSettings {
  Scalar tolerance = Scalar(0.05);        ///< V_tol, the hump height; default 5 %
  Scalar zeta_step = Scalar(0.02);        ///< continuation step in ζ; default 0.02
  int max_newton = 60;                    ///< Newton iterations per continuation step; default 60
  Scalar residual_tol = Scalar(1e-13);    ///< max |equation| to accept; default 1e-13
};

/// How the EI-family solver ended.
enum class EiStatus {
  solved,        ///< every defining equation holds to residual_tol, amplitudes > 0, times increasing
  not_converged,  ///< Newton stalled (the sequence is the last iterate)
  invalid,       ///< converged to a non-positive amplitude or non-increasing times / frequencies
  /// The defining conditions have no solution on the continuation path at
  /// this damping (the highest zero escapes to infinity: about ζ > 0.44 for
  /// two humps, ζ > 0.27 for three); the shaper is the undamped closed form
  /// with the amplitudes weighted by Kⁱ at damped half periods (the
  /// construction of the Klipper firmware), which keeps S(ω_m) of the
  /// undamped design but not the hump conditions.
  fallback,
};

/// "solved", "not_converged", "invalid" or "fallback".
inline const char* to_string(EiStatus s) {
  switch (s) {
    case EiStatus::solved: return "solved";
    case EiStatus::not_converged: return "not_converged";
    case EiStatus::invalid: return "invalid";
    case EiStatus::fallback: return "fallback";
  }
  return "unknown";
}

/// Result of the EI-family solver.
template <class Scalar = double>
struct EiResult {
  using Status = EiStatus;
  Status status = Status::not_converged;
  /// True when status is solved.
  bool ok() const { return status == Status::solved; }
  ImpulseSequence<Scalar> shaper;         ///< the shaper for the design mode (times in s)
  std::vector<Scalar> special_frequencies;  ///< ω₀ … ω₂ₙ (rad/s): zeros (even) and humps (odd)
  Scalar residual = 0;                    ///< max |equation| at the solution
  int iterations = 0;                     ///< Newton iterations over all continuation steps
  double wall_time_s = 0;                 ///< wall time
  std::string message;                    ///< what failed, if anything
};

namespace detail {

/// Undamped starting point of the n-hump EI (ω = 1, T = 2π): the closed forms
/// of Singhose et al. 1994 (n = 1) and 1997 (n = 2, 3).
template <class Scalar>
ImpulseSequence<Scalar> ei_undamped(int humps, Scalar V) {
  ImpulseSequence<Scalar> s;
  const Scalar pi = Scalar(M_PI);
  if (humps == 1) {
    s.amplitudes = {(1 + V) / 4, (1 - V) / 2, (1 + V) / 4};
  } else if (humps == 2) {
    const Scalar X = std::cbrt(V * V * (std::sqrt(1 - V * V) + 1));
    const Scalar a1 = (3 * X * X + 2 * X + 3 * V * V) / (16 * X);
    s.amplitudes = {a1, Scalar(0.5) - a1, Scalar(0.5) - a1, a1};
  } else {
    const Scalar a1 = (1 + 3 * V + 2 * std::sqrt(2 * V * (V + 1))) / 16, a2 = (1 - V) / 4;
    s.amplitudes = {a1, a2, 1 - 2 * (a1 + a2), a2, a1};
  }
  for (std::size_t i = 0; i < s.amplitudes.size(); ++i) s.times.push_back(Scalar(i) * pi);
  return s;
}

}  // namespace detail

/// The n-hump extra-insensitive shaper (n = 1, 2, 3) for the mode m.
template <class Scalar>
EiResult<Scalar> ei_shaper(const Mode<Scalar>& m, int humps, const EiSettings<Scalar>& st = {}) {
  using C = std::complex<Scalar>;
  using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const auto t0 = std::chrono::steady_clock::now();
  m.validate();
  flexinv::detail::require(humps >= 1 && humps <= 3, "ei_shaper: humps must be 1, 2 or 3 (got ", humps, ")");
  flexinv::detail::require(st.tolerance > 0 && st.tolerance < Scalar(0.5),
                           "ei_shaper: tolerance (V_tol) must be in (0, 0.5) (got ", st.tolerance, ")");
  flexinv::detail::require_positive("ei_shaper: zeta_step", st.zeta_step);
  const int n = humps, ni = n + 2, nf = 2 * n + 1, nu = 4 * n + 2;
  const Scalar V = st.tolerance;
  EiResult<Scalar> r;

  // unknowns x = [A_0..A_n (A_{n+1} = 1 − ΣA), t_1..t_{n+1}, free frequencies (all but the middle)]
  auto unpack = [&](const Vec& x, ImpulseSequence<Scalar>& s, std::vector<Scalar>& w) {
    s.amplitudes.assign(ni, 0);
    s.times.assign(ni, 0);
    Scalar sum = 0;
    for (int i = 0; i <= n; ++i) sum += (s.amplitudes[i] = x[i]);
    s.amplitudes[n + 1] = 1 - sum;
    for (int i = 1; i < ni; ++i) s.times[i] = x[n + i];
    w.assign(nf, 1);
    int k = 2 * n + 2;
    for (int j = 0; j < nf; ++j)
      if (j != n) w[j] = x[k++];
  };
  auto equations = [&](const Vec& x, Scalar zeta) {
    ImpulseSequence<Scalar> s;
    std::vector<Scalar> w;
    unpack(x, s, w);
    Vec f(nu);
    int e = 0;
    for (int j = 0; j < nf; ++j) {
      C dS;
      // vibration_vector needs t_N as the reference; no validation here (iterates may be unordered)
      const C c(zeta, std::sqrt(1 - zeta * zeta));
      C S(0), D(0);
      for (int i = 0; i < ni; ++i) {
        const C term = s.amplitudes[i] * std::exp(w[j] * c * (s.times[i] - s.times[ni - 1]));
        S += term;
        D += term * c * (s.times[i] - s.times[ni - 1]);
      }
      dS = D;
      if (j % 2 == 0) {
        f[e++] = std::real(S);
        f[e++] = std::imag(S);
      } else {
        f[e++] = std::norm(S) - V * V;
        f[e++] = std::real(std::conj(S) * dS);
      }
    }
    return f;
  };

  // starting point: the undamped closed form, special frequencies from a scan of V
  ImpulseSequence<Scalar> s0 = detail::ei_undamped<Scalar>(n, V);
  std::vector<Scalar> w0;
  {
    std::vector<Scalar> grid, val;
    for (Scalar k = Scalar(0.02); k < Scalar(1.98); k += Scalar(1e-4)) {
      grid.push_back(k);
      val.push_back(std::abs(vibration_vector(s0, k, Scalar(0))));
    }
    std::vector<Scalar> ext;  // local extrema in increasing frequency
    for (std::size_t i = 1; i + 1 < grid.size(); ++i)
      if ((val[i] <= val[i - 1] && val[i] < val[i + 1]) || (val[i] >= val[i - 1] && val[i] > val[i + 1]))
        ext.push_back(grid[i]);
    // the 2n + 1 extrema centred on 1
    std::size_t mid = 0;
    for (std::size_t i = 0; i < ext.size(); ++i)
      if (std::abs(ext[i] - 1) < std::abs(ext[mid] - 1)) mid = i;
    flexinv::detail::require<SolverError>(mid >= std::size_t(n) && mid + n < ext.size(),
                                          "ei_shaper: internal: undamped scan found too few extrema");
    for (int j = -n; j <= n; ++j) w0.push_back(ext[mid + j]);
  }
  Vec x(nu);
  for (int i = 0; i <= n; ++i) x[i] = s0.amplitudes[i];
  for (int i = 1; i < ni; ++i) x[n + i] = s0.times[i];
  {
    int k = 2 * n + 2;
    for (int j = 0; j < nf; ++j)
      if (j != n) x[k++] = w0[j];
  }

  // adaptive continuation in ζ: halve the step when Newton does not converge
  auto newton = [&](Vec& xx, Scalar zeta) {
    Vec f = equations(xx, zeta);
    Scalar res = f.cwiseAbs().maxCoeff();
    for (int it = 0; it < st.max_newton && res > st.residual_tol; ++it) {
      Mat J(nu, nu);
      for (int k = 0; k < nu; ++k) {
        const Scalar h = Scalar(1e-7) * std::max(Scalar(1), std::abs(xx[k]));
        Vec xp = xx, xm = xx;
        xp[k] += h;
        xm[k] -= h;
        J.col(k) = (equations(xp, zeta) - equations(xm, zeta)) / (2 * h);
      }
      const Vec dx = J.completeOrthogonalDecomposition().solve(-f);
      Scalar lambda = 1;  // backtracking on max |f|
      Vec xn = xx + dx;
      Vec fn = equations(xn, zeta);
      while (!(fn.cwiseAbs().maxCoeff() < res) && lambda > Scalar(1e-4)) {
        lambda /= 2;
        xn = xx + lambda * dx;
        fn = equations(xn, zeta);
      }
      ++r.iterations;
      if (!(fn.cwiseAbs().maxCoeff() < res)) break;
      xx = xn;
      f = fn;
      res = f.cwiseAbs().maxCoeff();
    }
    return res;
  };
  Scalar res = newton(x, Scalar(0));
  Scalar zeta = 0, dz = std::min(st.zeta_step, m.zeta);
  while (res <= st.residual_tol && zeta < m.zeta) {
    const Scalar zn = std::min(m.zeta, zeta + dz);
    Vec xn = x;
    const Scalar rn = newton(xn, zn);
    if (rn <= st.residual_tol) {
      x = xn;
      zeta = zn;
      dz = std::min(st.zeta_step, dz * Scalar(1.5));
    } else if (dz > Scalar(1e-5)) {
      dz /= 2;
    } else {
      res = rn;
      x = xn;
      break;
    }
  }
  ImpulseSequence<Scalar> s;
  std::vector<Scalar> w;
  unpack(x, s, w);
  r.residual = res;
  // back to physical units: the design ω; times were in units of 1/ω
  for (auto& t : s.times) t /= m.omega;
  for (auto& v : w) v *= m.omega;
  r.shaper = s;
  r.special_frequencies = w;
  bool ordered = true;
  for (std::size_t i = 1; i < s.size(); ++i) ordered = ordered && s.times[i] > s.times[i - 1];
  for (std::size_t i = 1; i < w.size(); ++i) ordered = ordered && w[i] > w[i - 1];
  const bool positive = s.min_amplitude() > 0;
  if (res > st.residual_tol) {
    // no solution at this damping: the K-weighted undamped closed form
    ImpulseSequence<Scalar> f = detail::ei_undamped<Scalar>(n, V);
    const Scalar K = std::exp(-m.zeta * Scalar(M_PI) / std::sqrt(1 - m.zeta * m.zeta));
    Scalar sum = 0, Kp = 1;
    for (std::size_t i = 0; i < f.size(); ++i, Kp *= K) sum += (f.amplitudes[i] *= Kp);
    for (std::size_t i = 0; i < f.size(); ++i) {
      f.amplitudes[i] /= sum;
      f.times[i] = Scalar(i) * m.period_d() / 2;
    }
    r.shaper = f;
    r.special_frequencies.clear();
    r.status = EiStatus::fallback;
    r.message = flexinv::detail::message(
        n, "-hump EI: the defining conditions have no solution on the continuation path at zeta = ",
        m.zeta, " (Newton reached max |equation| = ", res, " at zeta = ", zeta,
        "); used the K-weighted undamped closed form instead");
  } else if (!ordered || !positive) {
    r.status = EiStatus::invalid;
    r.message = flexinv::detail::message("converged to ", positive ? "unordered times/frequencies" : "a non-positive amplitude",
                                         " (zeta = ", m.zeta, ")");
  } else {
    r.status = EiStatus::solved;
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace flexinv::shaping
