#pragma once
/// \file inversion/analytic.hpp
/// Exact stable inversion of a proper SISO plant for a transition-polynomial
/// output (Piazzi & Visioli, eqs. (9)–(13)), in closed form over (−∞, ∞).
///
/// G(s)⁻¹ = P(s) + Σᵢ ρᵢ/(s − zᵢ) (P the direct polynomial of degree r, the
/// relative degree; zᵢ the simple zeros of G). Each mode xᵢ obeys
/// ẋᵢ = zᵢ xᵢ + y(t): stable zeros take the causal solution (xᵢ(−∞) = 0), unstable
/// zeros the anti-causal one (xᵢ bounded as t → +∞); that is θ_u + θ_c of
/// eqs. (9), (12), (13). With y the transition polynomial of eq. (7), every
/// piece of θ is a real polynomial plus exponentials, and so are θ̇, θ̈, θ⃛.
///
/// Everything is stored in normalized time s = t/τ (so the polynomial part
/// lives on [0, 1] with O(1) coefficients and the exponential rates are zτ).
/// A mode that is slow compared with 1/τ is kept on [0, 1] as its Taylor
/// series instead (the polynomial + exponential form would cancel).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/traj/transition.hpp"

#include <cmath>
#include <array>
#include <complex>
#include <limits>
#include <vector>

namespace flexinv::inversion {

/// γ_k = k·u/(1 − k·u) with u = ε/2 (Higham's constant): k roundings of
/// relative size ≤ u compose to a relative error ≤ γ_k.
template <class Scalar>
constexpr Scalar rounding_gamma(double k) {
  const Scalar ku = Scalar(k) * std::numeric_limits<Scalar>::epsilon() / 2;
  return ku / (Scalar(1) - ku);
}

/// |z| for the running error bounds: √(x² + y²) where neither overflow nor underflow can
/// occur (|x|, |y| ≤ 1e150 and max ≥ 1e-150; relative error ≤ 2u against hypot's 1u, a
/// second-order change of every bound it feeds, which carry (1 + γ) factors), std::abs
/// (hypot) otherwise. About 4× cheaper than hypot on the hot paths of the checks.
template <class Scalar>
inline Scalar modulus(const std::complex<Scalar>& z) {
  const Scalar x = std::abs(std::real(z)), y = std::abs(std::imag(z));
  const Scalar m = std::max(x, y);
  if (m >= Scalar(1e-150) && m <= Scalar(1e150)) return std::sqrt(x * x + y * y);
  return std::abs(z);
}

namespace detail {

/// sums[d] ≥ Σ_{j≥1} 2^{−j} (L+j)!/(L+j−d)! for d < D (the factor of the truncated Taylor
/// series' tail in ExactInversion): in closed form d! Σ_{k=0..d} C(L+1, k) (the d-th
/// derivative of x^{L+1}/(1 − x) at x = 1/2, Leibniz), rounded up by γ(4d + 8) (each entry
/// takes at most 3d + 3 roundings from the recurrences below).
template <class Scalar, std::size_t D>
std::array<Scalar, D> geometric_tail_sums(long L) {
  std::array<Scalar, D> sums{};
  Scalar binom = 1, partial = 0, fact = 1;  // C(L+1, k), Σ_{i≤k} C(L+1, i), k!
  for (std::size_t d = 0; d < D; ++d) {
    const long k = long(d);
    if (k > 0) {
      binom = k <= L + 1 ? binom * Scalar(L + 2 - k) / Scalar(k) : Scalar(0);
      fact *= Scalar(k);
    }
    partial += binom;
    sums[d] = fact * partial * (1 + rounding_gamma<Scalar>(4.0 * double(d) + 8.0));
  }
  return sums;
}

}  // namespace detail

/// A SISO plant G(s) = gain · Π(s − zᵢ) / Π(s − pⱼ) in zero-pole-gain form.
/// Non-real zeros / poles come in conjugate pairs (checked by validate()).
template <class Scalar = double>
struct ZpkPlant {
  using Complex = std::complex<Scalar>;
  CVector<Scalar> zeros;  ///< zᵢ (m of them)
  CVector<Scalar> poles;  ///< pⱼ (n of them)
  Scalar gain = 1;        ///< ratio of leading coefficients

  /// G(s) at a complex s.
  Complex operator()(const Complex& s) const {
    Complex v(gain);
    for (Eigen::Index i = 0; i < zeros.size(); ++i) v *= s - zeros[i];
    for (Eigen::Index j = 0; j < poles.size(); ++j) v /= s - poles[j];
    return v;
  }
  /// G(0); throws InvalidArgument if a pole lies at the origin.
  Scalar dc_gain() const {
    for (Eigen::Index j = 0; j < poles.size(); ++j)
      flexinv::detail::require(std::abs(poles[j]) > Scalar(0), "plant pole ", j,
                      " lies at s = 0, so G(0) and θ_f = y1/G(0) are undefined; "
                      "the method needs a plant without integrators (hub angle to tip position)");
    return std::real((*this)(Complex(0)));
  }
  /// n − m.
  int relative_degree() const { return int(poles.size() - zeros.size()); }

  /// The same zeros and poles with the gain chosen so that G(0) = g0.
  static ZpkPlant with_dc_gain(CVector<Scalar> z, CVector<Scalar> p, Scalar g0) {
    flexinv::detail::require_finite("dc_gain", g0);
    flexinv::detail::require(g0 != Scalar(0), "dc_gain must be nonzero (got 0)");
    ZpkPlant g{std::move(z), std::move(p), Scalar(1)};
    const Scalar unit = g.dc_gain();
    flexinv::detail::require(unit != Scalar(0), "plant has a zero at s = 0, so G(0) = 0 cannot be set to ",
                    g0);
    g.gain = g0 / unit;
    return g;
  }

  /// Throws InvalidArgument for non-finite data, a zero gain, or roots that are
  /// not closed under conjugation.
  void validate() const {
    flexinv::detail::require_all_finite("plant zeros", zeros);
    flexinv::detail::require_all_finite("plant poles", poles);
    flexinv::detail::require_finite("plant gain", gain);
    flexinv::detail::require(gain != Scalar(0), "plant gain must be nonzero (got 0)");
    check_conjugates("zeros", zeros);
    check_conjugates("poles", poles);
  }

 private:
  static void check_conjugates(const char* what, const CVector<Scalar>& r) {
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      if (std::imag(r[i]) == Scalar(0)) continue;
      Scalar best = std::numeric_limits<Scalar>::infinity();
      for (Eigen::Index j = 0; j < r.size(); ++j)
        if (j != i) best = std::min(best, std::abs(r[j] - std::conj(r[i])));
      flexinv::detail::require(best <= Scalar(1e-9) * std::max(Scalar(1), std::abs(r[i])), "plant ", what,
                      ": ", r[i], " has no complex-conjugate partner; a real plant lists both ",
                      "a ± bi");
    }
  }
};

/// Settings of the analytic inversion (plant-level checks).
template <class Scalar = double>
struct AnalyticSettings {
  /// A zero with |Re z| ≤ imag_axis_tolerance · |z| counts as lying on the
  /// imaginary axis (the method does not apply). Default: Tolerances::imag_axis.
  Scalar imag_axis_tolerance = Tolerances<Scalar>::imag_axis;
  /// Two zeros closer than this (relative) count as one repeated zero, which
  /// this implementation does not handle. Default: Tolerances::root_merge.
  Scalar repeated_tolerance = Tolerances<Scalar>::root_merge;
  /// Longest time constant 1/|Re z| of a zero's mode (s); default 1e3. A zero
  /// nearer the imaginary axis makes the preaction (unstable zero) or the
  /// settling (stable zero) last about ln(1/ε)/|Re z|: 1e-12 gives 1e13 s, a
  /// command no arm can run and no sampling can hold. Such a zero is usually a
  /// fit or rounding artefact of a zero at the origin.
  Scalar max_time_constant = Scalar(1e3);
};

/// G(s)⁻¹ = P(s) + Σᵢ ρᵢ/(s − zᵢ): the plant-only part of the inversion,
/// computed once and reused for every τ. Complex pairs are stored once (the
/// member with Im z > 0, weight 2). Invariant: simple zeros off the imaginary axis.
template <class Scalar = double>
struct InverseExpansion {
  using Complex = std::complex<Scalar>;
  /// One simple zero of G with its residue in G⁻¹.
  struct Mode {
    Complex zero;     ///< zᵢ
    Complex residue;  ///< ρᵢ
    Scalar weight;    ///< 1 for a real zero, 2 for the representative of a pair
    bool unstable;    ///< Re zᵢ > 0: anti-causal solution
  };
  /// Shadow of direct[k] (the long division on absolute values): |direct[k] − exact| ≤
  /// γ(error_depth) · direct_shadow[k].
  Vector<Scalar> direct_shadow;
  /// Longest chain of roundings (complex operations counted by their own bounds) behind
  /// direct and the residues: 12 (n + m) + 16.
  double error_depth = 0;
  /// |ρᵢ − exact| ≤ residue_error_rel · |ρᵢ| for every mode (products and quotients only).
  Scalar residue_error_rel = 0;
  /// Upper bound of ∫|g(t)| dt, g the impulse response of G (|D| + Σ w|rⱼ|/|Re pⱼ| over
  /// the simple stable poles): |Δy| ≤ plant_l1 · sup|Δθ| for an input error Δθ.
  /// +inf when G has a repeated or non-stable pole (no bound of this form).
  Scalar plant_l1 = std::numeric_limits<Scalar>::infinity();
  /// The plant expanded (kept for estimate_accuracy's higher-precision re-evaluation).
  ZpkPlant<Scalar> plant;
  Vector<Scalar> direct;    ///< ascending coefficients of P(s), degree r
  std::vector<Mode> modes;  ///< the zeros, one per real zero or conjugate pair
  int relative_degree = 0;  ///< r = n − m
  Scalar dc_gain = 1;       ///< G(0)
  int unstable_zeros = 0;   ///< number of zeros with Re z > 0 (counting pairs twice)

  /// Builds the expansion; throws NotApplicable for an improper plant, zeros on
  /// the imaginary axis or repeated zeros, InvalidArgument for a bad plant.
  static InverseExpansion from_plant(const ZpkPlant<Scalar>& g,
                                     const AnalyticSettings<Scalar>& settings = {}) {
    g.validate();
    const Eigen::Index m = g.zeros.size(), n = g.poles.size();
    flexinv::detail::require<NotApplicable>(
        m <= n, "improper plant: ", m, " zeros and ", n,
        " poles; the inversion needs a proper G(s) (at most as many zeros as poles): add poles "
        "(e.g. actuator or sensor dynamics) or use the B-spline pseudo-inversion");
    for (Eigen::Index i = 0; i < m; ++i) {
      const Complex z = g.zeros[i];
      flexinv::detail::require<NotApplicable>(
          std::abs(std::real(z)) > settings.imag_axis_tolerance * std::abs(z) &&
              std::abs(z) > Scalar(0),
          "zero at ", std::real(z), (std::imag(z) < 0 ? "" : "+"), std::imag(z),
          "i lies on (or within ", settings.imag_axis_tolerance,
          " relative of) the imaginary axis: the analytic stable inversion needs none (its mode "
          "neither decays forward nor backward); use the B-spline pseudo-inversion "
          "(inversion/pseudo.hpp)");
      flexinv::detail::require<NotApplicable>(
          std::abs(std::real(z)) * settings.max_time_constant >= Scalar(1), "zero at ", std::real(z),
          (std::imag(z) < 0 ? "" : "+"), std::imag(z), "i is ", std::abs(std::real(z)),
          " rad/s from the imaginary axis: its mode's time constant 1/|Re z| = ", Scalar(1) / std::abs(std::real(z)),
          " s exceeds max_time_constant = ", settings.max_time_constant,
          " s, and the ", (std::real(z) > 0 ? "preaction" : "settling"), " would last about 30 times that; a zero "
          "this near the origin is usually an artefact of a zero at s = 0 (a plant that blocks DC has no bounded "
          "inverse): remove it from the plant, or raise max_time_constant if the arm can run such a command");
      for (Eigen::Index j = 0; j < i; ++j)
        flexinv::detail::require<NotApplicable>(
            std::abs(z - g.zeros[j]) > settings.repeated_tolerance * std::max(Scalar(1), std::abs(z)),
            "zeros ", g.zeros[j], " and ", z,
            " coincide (repeated zero): this analytic inversion handles simple zeros only; "
            "separate them slightly or use the B-spline pseudo-inversion");
    }
    InverseExpansion e;
    e.plant = g;
    e.relative_degree = int(n - m);
    e.dc_gain = g.dc_gain();
    // P(s) = quotient of Π(s − p) by Π(s − z), divided by the gain.
    CVector<Scalar> num = poly_from_roots(g.poles), den = poly_from_roots(g.zeros);
    CVector<Scalar> quot = CVector<Scalar>::Zero(n - m + 1);
    for (Eigen::Index k = n - m; k >= 0; --k) {
      const Complex q = num[k + m] / den[m];
      quot[k] = q;
      for (Eigen::Index j = 0; j <= m; ++j) num[k + j] -= q * den[j];
    }
    e.direct.resize(n - m + 1);
    for (Eigen::Index k = 0; k <= n - m; ++k) e.direct[k] = std::real(quot[k]) / g.gain;
    // running bound of the division: the same recursion on absolute values (the
    // shadow) times γ of the longest chain of roundings (4 per complex multiply-add)
    {
      Vector<Scalar> anum = abs_poly_from_roots(g.poles), aden = abs_poly_from_roots(g.zeros);
      Vector<Scalar> aq = Vector<Scalar>::Zero(n - m + 1);
      for (Eigen::Index k = n - m; k >= 0; --k) {
        aq[k] = anum[k + m];
        for (Eigen::Index j = 0; j <= m; ++j) anum[k + j] += aq[k] * aden[j];
      }
      const Scalar gam = rounding_gamma<Scalar>(8.0 * double(n + m) + 4.0 * double(n - m + 1) + 16.0);
      (void)gam;
      e.direct_shadow = aq.array().abs() / std::abs(g.gain);
    }
    e.error_depth = 12.0 * double(n + m) + 16.0;
    e.residue_error_rel = rounding_gamma<Scalar>(e.error_depth);
    // L1 bound of the impulse response from the residues of G at its (simple, stable) poles
    {
      bool simple = true;
      Scalar l1 = m == n ? std::abs(g.gain) : Scalar(0);
      for (Eigen::Index i = 0; i < n && simple; ++i) {
        const Complex p = g.poles[i];
        if (!(std::real(p) < 0)) { simple = false; break; }
        Complex r(g.gain);
        for (Eigen::Index j = 0; j < m; ++j) r *= p - g.zeros[j];
        for (Eigen::Index j = 0; j < n; ++j) {
          if (j == i) continue;
          if (std::abs(p - g.poles[j]) <= Tolerances<Scalar>::root_merge * std::max(Scalar(1), std::abs(p))) {
            simple = false;
            break;
          }
          r /= p - g.poles[j];
        }
        l1 += std::abs(r) / std::abs(std::real(p));
      }
      if (simple) e.plant_l1 = l1 * (Scalar(1) + rounding_gamma<Scalar>(12.0 * double(n + m) + 16.0));
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      const Complex z = g.zeros[i];
      if (std::real(z) > 0) ++e.unstable_zeros;
      if (std::imag(z) < 0) continue;  // the Im > 0 member stands for the pair
      Complex rho(Scalar(1) / g.gain);
      for (Eigen::Index j = 0; j < n; ++j) rho *= z - g.poles[j];
      for (Eigen::Index j = 0; j < m; ++j)
        if (j != i) rho /= z - g.zeros[j];
      const bool real = std::imag(z) == Scalar(0);
      e.modes.push_back(Mode{real ? Complex(std::real(z), 0) : z,
                             real ? Complex(std::real(rho), 0) : rho, real ? Scalar(1) : Scalar(2),
                             std::real(z) > 0});
    }
    return e;
  }

  /// Ascending coefficients of Π(s + |rᵢ|): a bound of the coefficients' magnitudes.
  static Vector<Scalar> abs_poly_from_roots(const CVector<Scalar>& r) {
    Vector<Scalar> c = Vector<Scalar>::Zero(r.size() + 1);
    c[0] = 1;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      const Scalar a = std::abs(r[i]);
      for (Eigen::Index k = i + 1; k >= 1; --k) c[k] = c[k - 1] + a * c[k];
      c[0] = a * c[0];
    }
    return c;
  }

  /// Ascending coefficients of Π(s − rᵢ).
  static CVector<Scalar> poly_from_roots(const CVector<Scalar>& r) {
    CVector<Scalar> c = CVector<Scalar>::Zero(r.size() + 1);
    c[0] = 1;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      for (Eigen::Index k = i + 1; k >= 1; --k) c[k] = c[k - 1] - r[i] * c[k];
      c[0] = -r[i] * c[0];
    }
    return c;
  }
};

/// One exponential term weight · Re(coefficient · e^{rate (s − anchor)}) in normalized time s.
template <class Scalar = double>
struct ExpTerm {
  std::complex<Scalar> rate;         ///< λ = zτ
  std::complex<Scalar> coefficient;  ///< c
  Scalar anchor;                     ///< s at which the exponential is 1 (0 or 1)
  Scalar weight;                     ///< 1 (real zero) or 2 (conjugate pair)
  Scalar abs_c = 0;                  ///< weight · |c| (kept by finalize() for the bounds)
  Scalar abs_rate = 0;               ///< |λ|
  /// |c − exact c| ≤ error (running bound of the construction; the exact c is the
  /// one of the plant's double zeros, poles, gain and the double τ, y1).
  Scalar error = 0;
  /// Refreshes abs_c and abs_rate after coefficient or rate changes.
  void finalize() {
    abs_c = weight * std::abs(coefficient);
    abs_rate = std::abs(rate);
  }
};

/// Upper bound of |d^d q/ds^d| over [center − half, center + half] for the
/// polynomial q (ascending in s): Taylor coefficients of q^(d) about center.
template <class Scalar>
Scalar poly_abs_bound(const Vector<Scalar>& q, Scalar center, Scalar half, int d) {
  const Eigen::Index n = q.size();
  if (n <= d) return Scalar(0);
  constexpr Eigen::Index cap = 160;
  Scalar g[cap];
  const Eigen::Index deg = std::min<Eigen::Index>(n - 1 - d, cap - 1);
  for (Eigen::Index j = 0; j <= deg; ++j) {
    Scalar fall = 1;
    for (int k = 0; k < d; ++k) fall *= Scalar(j + d - k);
    g[j] = fall * q[j + d];
  }
  for (Eigen::Index i = 0; i < deg; ++i)
    for (Eigen::Index j = deg - 1; j >= i; --j) g[j] += center * g[j + 1];
  Scalar bound = 0, hk = 1;
  for (Eigen::Index k = 0; k <= deg; ++k) {
    bound += std::abs(g[k]) * hk;
    hk *= half;
  }
  return bound;
}

/// Rigorous upper bound of |d^d q_exact/ds^d| over [center − half, center + half], where
/// |q[j] − q_exact[j]| ≤ qe[j] (qe empty: q exact): poly_abs_bound plus the rounding of
/// the Taylor shift (the same shift on absolute values, times γ) and the coefficient errors.
template <class Scalar>
Scalar poly_abs_bound(const Vector<Scalar>& q, const Vector<Scalar>& qe, Scalar center, Scalar half,
                      int d) {
  const Eigen::Index n = q.size();
  if (n <= d) return Scalar(0);
  constexpr Eigen::Index cap = 160;
  Scalar g[cap], a[cap];
  const Eigen::Index deg = std::min<Eigen::Index>(n - 1 - d, cap - 1);
  const Scalar gam = rounding_gamma<Scalar>(2.0 * double(deg) + double(d) + 4.0);
  for (Eigen::Index j = 0; j <= deg; ++j) {
    Scalar fall = 1;
    for (int k = 0; k < d; ++k) fall *= Scalar(j + d - k);
    g[j] = fall * q[j + d];
    a[j] = gam * std::abs(g[j]) + (qe.size() > j + d ? fall * qe[j + d] : Scalar(0));
  }
  const Scalar ac = std::abs(center);
  for (Eigen::Index i = 0; i < deg; ++i)
    for (Eigen::Index j = deg - 1; j >= i; --j) {
      g[j] += center * g[j + 1];
      a[j] += ac * a[j + 1];
    }
  Scalar bound = 0, hk = 1;
  for (Eigen::Index k = 0; k <= deg; ++k) {
    bound += (std::abs(g[k]) + a[k]) * hk;
    hk *= half;
  }
  return bound * (Scalar(1) + gam);
}

/// Value of the d-th derivative of the polynomial c (ascending) at x by Horner, and in
/// `err` a rigorous bound of |value − exact| for coefficients within ce of the exact ones.
template <class Scalar>
Scalar poly_derivative_with_error(const Vector<Scalar>& c, const Vector<Scalar>& ce, Scalar x, int d,
                                  Scalar& err) {
  const Eigen::Index n = c.size();
  err = 0;
  if (d >= n) return Scalar(0);
  // Horner with its running error bound (Higham, Algorithm 5.1): μ accumulates |acc|,
  // error ≤ u (2μ − |acc|), plus the rounding of fall·c[j] and the coefficient errors
  const Scalar u = std::numeric_limits<Scalar>::epsilon() / 2;
  Scalar acc = 0, mu = 0, aabs = 0, aerr = 0;
  const Scalar ax = std::abs(x);
  // fall = j (j − 1) … (j − d + 1), updated as fall · (j − d)/j where that is exact (every
  // product an integer below 2⁵³ and the quotient an integer); the product afresh otherwise
  Scalar fall = 1;
  for (int m = 0; m < d; ++m) fall *= Scalar(n - 1 - m);
  const bool exact = fall * Scalar(n) < Scalar(9e15);
  for (Eigen::Index j = n - 1; j >= d; --j) {
    if (!exact) {
      fall = 1;
      for (int m = 0; m < d; ++m) fall *= Scalar(j - m);
    }
    acc = acc * x + c[j] * fall;
    mu = mu * ax + std::abs(acc);
    aabs = aabs * ax + std::abs(c[j]) * fall;
    aerr = aerr * ax + (ce.size() > j ? ce[j] : Scalar(0)) * fall;
    if (exact && j > d) fall = fall * Scalar(j - d) / Scalar(j);
  }
  err = (u * (2 * mu + aabs) + aerr) * (1 + rounding_gamma<Scalar>(2.0 * double(n) + 4.0));
  return acc;
}

/// f(s) = poly(s − center) + Σ weight · Re(c e^{λ(s − anchor)}) on one region of
/// normalized time (the middle region is centred at s = 1/2, where the transition
/// polynomial's coefficients are small; the tails hold constants).
template <class Scalar = double>
struct ExpPolyRegion {
  Vector<Scalar> poly;                      ///< ascending coefficients in s − center (may be empty)
  Scalar center = 0;                        ///< expansion point of poly
  std::vector<ExpTerm<Scalar>> terms;       ///< exponential terms
  Vector<Scalar> poly_error;                ///< |poly[k] − exact| ≤ poly_error[k]
  /// series_error[d]: bound of the d-th derivative of the truncated Taylor tails of
  /// slow modes over the middle region; zero without such modes.
  std::array<Scalar, 24> series_error{};

  /// d-th derivative at s, with `err` set to a rigorous bound of |value − exact| (the exact
  /// closed form of the plant given in doubles): the coefficients' running bounds, the
  /// rounding of Horner and of each exponential term, and of the final sum.
  Scalar derivative(Scalar s, int d, Scalar& err) const {
    Scalar e0 = 0;
    const Scalar x0 = s - center;
    Scalar v = poly_derivative_with_error(poly, poly_error, x0, d, e0);
    // (s − center is rounded: that moves the point, not the value — a shift by at most
    // u|x0| — covered through |f'| ≤ the next derivative's Horner magnitude; below 1e-16 relative)
    Scalar mag = std::abs(v);
    err = e0 + series_error[std::size_t(std::min(d, 23))];
    const Scalar gd = rounding_gamma<Scalar>(4.0 * d + 16.0);
    for (const auto& t : terms) {
      std::complex<Scalar> c = t.coefficient;
      for (int k = 0; k < d; ++k) c *= t.rate;
      const Scalar x = s - t.anchor;
      const std::complex<Scalar> ex = std::exp(t.rate * x);
      const Scalar term = t.weight * std::real(c * ex);
      v += term;
      Scalar rd = t.weight;
      for (int k = 0; k < d; ++k) rd *= t.abs_rate;
      const Scalar m = rd * modulus(ex);
      const Scalar ac = modulus(t.coefficient);
      mag += m * ac;
      err += m * (t.error + ac * gd * (Scalar(1) + t.abs_rate * (std::abs(x) + 1)));
    }
    err += rounding_gamma<Scalar>(double(terms.size()) + 4.0) * mag;
    err *= Scalar(1) + rounding_gamma<Scalar>(64.0);
    return v;
  }


  /// d-th derivative with respect to s at s.
  Scalar derivative(Scalar s, int d) const {
    Scalar v = traj::TransitionPolynomial<Scalar>::normalized_derivative(poly, s - center, d);
    for (const auto& t : terms) {
      std::complex<Scalar> c = t.coefficient;
      for (int k = 0; k < d; ++k) c *= t.rate;
      v += t.weight * std::real(c * std::exp(t.rate * (s - t.anchor)));
    }
    return v;
  }

  /// A rigorous bound of the error bound of derivative(s, d, err) over s ∈ [a, b] (a may be
  /// −inf and b +inf where the region's exponentials decay that way; the polynomials are
  /// then required to be constant): sup_s err(s) without evaluating.
  Scalar sup_error(Scalar a, Scalar b, int d) const {
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    auto poly_sup = [&](const Vector<Scalar>& c, const Vector<Scalar>& ce, Scalar xmax) {
      const Eigen::Index n = c.size();
      Scalar aabs = 0, aerr = 0;
      for (Eigen::Index j = n - 1; j >= d; --j) {
        Scalar fall = 1;
        for (int m = 0; m < d; ++m) fall *= Scalar(j - m);
        const Scalar xp = j > d ? std::pow(xmax, Scalar(j - d)) : Scalar(1);
        aabs += std::abs(c[j]) * fall * xp;
        aerr += (ce.size() > j ? ce[j] : Scalar(0)) * fall * xp;
      }
      const Scalar gam = rounding_gamma<Scalar>(2.0 * double(n) + double(d) + 4.0);
      return std::pair<Scalar, Scalar>((gam * aabs + aerr) * (1 + gam), aabs);
    };
    Scalar err = series_error[std::size_t(std::min(d, 23))], mag = 0;
    const Scalar sx = std::max(std::abs(a - center), std::abs(b - center));
    if (poly.size() > 0) {
      const auto [e0, m0] = poly_sup(poly, poly_error, poly.size() > 1 ? sx : Scalar(1));
      err += e0;
      mag += m0;
    }
    const Scalar gd = rounding_gamma<Scalar>(8.0 * d + 40.0);
    for (const auto& t : terms) {
      const Scalar mu = std::real(t.rate), xa = a - t.anchor, xb = b - t.anchor;
      // h(x) = e^{μx} (A + B|x|) on [xa, xb]: e^{μx} ≤ e^{max μx}; e^{μx}|x| ≤ 1/(e|μ|) where
      // the exponential decays towards the far end
      const Scalar emax = std::exp(std::max(mu * xa, mu * xb));
      const Scalar xabs = std::max(std::abs(xa), std::abs(xb));
      Scalar xe = emax * xabs;
      if (!(xe < inf) || mu != 0) xe = std::min(xe, Scalar(1) / (Scalar(2.718281828459045) * std::abs(mu)));
      if (std::isnan(xe)) xe = inf;
      Scalar rd = t.weight;
      for (int k = 0; k < d; ++k) rd *= t.abs_rate;
      const Scalar ca = std::abs(t.coefficient);
      err += rd * (emax * (t.error + ca * gd * (1 + t.abs_rate)) + ca * gd * t.abs_rate * xe);
      mag += rd * ca * emax;
    }
    err += rounding_gamma<Scalar>(double(terms.size()) + 4.0) * mag;
    return err * (Scalar(1) + rounding_gamma<Scalar>(80.0));
  }

  /// d-th derivative at the n+1 uniform points a + k(b − a)/n, k = 0..n, into
  /// out[0..n]; the exponentials by recurrence (one complex product per point).
  void sample(Scalar a, Scalar b, int n, int d, Scalar* out) const {
    const Scalar h = (b - a) / Scalar(n);
    for (int k = 0; k <= n; ++k)
      out[k] = traj::TransitionPolynomial<Scalar>::normalized_derivative(poly, a + h * Scalar(k) - center, d);
    for (const auto& t : terms) {
      std::complex<Scalar> c = t.coefficient * t.weight;
      for (int k = 0; k < d; ++k) c *= t.rate;
      std::complex<Scalar> e = c * std::exp(t.rate * (a - t.anchor));
      const std::complex<Scalar> step = std::exp(t.rate * h);
      for (int k = 0; k <= n; ++k) {
        out[k] += std::real(e);
        e *= step;
      }
    }
  }

  /// An upper bound of |d^d f/ds^d| over [a, b] (Taylor coefficients of the
  /// polynomial about the midpoint, |e^{λ(s−anchor)}| at the worse end).
  /// Rigorous for the exact closed form: the coefficients' running bounds, the
  /// rounding of the shift and of the exponentials, and the Taylor tails are included.
  Scalar abs_bound(Scalar a, Scalar b, int d) const {
    const Scalar mid = (a + b) / 2;
    const Scalar half = std::max(b - mid, mid - a) * (Scalar(1) + std::numeric_limits<Scalar>::epsilon());
    Scalar bound = poly_abs_bound(poly, poly_error, mid - center, half, d);
    bound += series_error[std::size_t(std::min(d, 23))];
    const Scalar gd = rounding_gamma<Scalar>(8.0 * d + 40.0);
    for (const auto& t : terms) {
      const Scalar mu = std::real(t.rate);
      const Scalar worst = (mu > 0 ? b : a) - t.anchor;
      Scalar rd = t.abs_c + t.weight * t.error;
      for (int k = 0; k < d; ++k) rd *= t.abs_rate;
      bound += rd * std::exp(mu * worst) * (Scalar(1) + gd * (Scalar(1) + t.abs_rate * (std::abs(worst) + 1)));
    }
    return bound * (Scalar(1) + rounding_gamma<Scalar>(double(terms.size()) + 8.0));
  }
};

/// How the predicted tip error of an ExactInversion compares with |y1|
/// (thresholds InversionAccuracy::warn_relative, refuse_relative).
enum class AccuracyStatus {
  accurate,    ///< tip_error ≤ warn_relative · |y1|
  degraded,    ///< tip_error ≤ refuse_relative · |y1|: usable, digits lost (say so)
  unreliable,  ///< above: the closed form has lost the motion (use a larger τ or long double)
};

/// "accurate", "degraded" or "unreliable".
inline const char* to_string(AccuracyStatus s) {
  switch (s) {
    case AccuracyStatus::accurate: return "accurate";
    case AccuracyStatus::degraded: return "degraded";
    case AccuracyStatus::unreliable: return "unreliable";
  }
  return "unknown";
}

/// Predicted accuracy of an ExactInversion evaluated in floating point (running error bounds).
template <class Scalar = double>
struct InversionAccuracy {
  using Status = AccuracyStatus;
  Status status = Status::accurate;
  /// True when status is accurate.
  bool ok() const { return status == Status::accurate; }
  Scalar theta_error = 0;  ///< rigorous bound of sup_t |θ̃(t) − θ(t)| (rad), θ̃ as evaluated
  Scalar tip_error = 0;    ///< plant_l1 · theta_error: bound of the tip error θ̃ causes (m)
  Scalar relative_tip_error = 0;  ///< tip_error / |y1| (the status uses this)
  /// estimate_accuracy only (0 otherwise): max over its samples of |θ̃ − θ_ld|, θ_ld the same
  /// inversion built in long double (an estimate of sup_t |θ̃ − θ|) ...
  Scalar theta_error_estimate = 0;
  /// ... and the predictor of the tip error: θ̃ − θ_ld taken through G (≤ tip_error).
  Scalar tip_error_estimate = 0;
  /// estimate_accuracy only: the part of tip_error_estimate from the coefficient errors
  /// (with the interpolation term) ...
  Scalar tip_error_smooth = 0;
  /// ... and from the evaluation's rounding noise.
  Scalar tip_error_rounding = 0;
  /// Default warning threshold (relative to |y1|).
  static constexpr Scalar warn_relative = Scalar(1e-8);
  /// Default refusal threshold (relative to |y1|).
  static constexpr Scalar refuse_relative = Scalar(1e-4);
};

/// The exact stable inversion θ(t; τ) of Piazzi & Visioli eq. (13) for the
/// transition polynomial of order l, amplitude y1 and time τ: three regions
/// in s = t/τ, left (s < 0: anti-causal modes only, → 0 as s → −∞), middle
/// (0 ≤ s ≤ 1) and right (s > 1: causal modes decaying to θ_f).
/// Invariant: θ ∈ C^(l − r) over R (Proposition 1 generalized by the relative degree r).
template <class Scalar = double>
class ExactInversion {
 public:
  using Complex = std::complex<Scalar>;

  /// Throws InvalidArgument if l < r (θ would not be continuous; say which l).
  ExactInversion(const InverseExpansion<Scalar>& e, const traj::TransitionPolynomial<Scalar>& y)
      : l_(y.order()), r_(e.relative_degree), y1_(y.amplitude()), tau_(y.tau()) {
    flexinv::detail::require(l_ >= r_, "transition order l = ", l_, " is below the relative degree r = ",
                    r_, " of G: θ would contain impulses; use l >= ", r_,
                    " (l >= r + 2 for a continuous hub acceleration)");
    theta_f_ = y1_ / e.dc_gain;
    theta_f_error_ = rounding_gamma<Scalar>(e.error_depth + 4) * std::abs(theta_f_);
    plant_l1_ = e.plant_l1;
    // the middle region in σ = s − 1/2 (the transition polynomial's centred form)
    const Vector<Scalar> p = traj::TransitionPolynomial<Scalar>::centered_coefficients(l_);
    const Eigen::Index N = p.size();
    const Scalar half(0.5);
    middle_.center = half;
    // Running error analysis (Higham, §3.3): every intermediate carries a bound of its
    // absolute error, updated per operation from the computed magnitudes (CE below).
    const Scalar gp = rounding_gamma<Scalar>(4.0 * l_ + 8.0);  // eq. (8) coefficients
    const Scalar gplant = rounding_gamma<Scalar>(e.error_depth);
    middle_.poly = Vector<Scalar>::Zero(N);
    right_.poly = Vector<Scalar>::Zero(1);
    Vector<Scalar> em = Vector<Scalar>::Zero(N), er = Vector<Scalar>::Zero(1);
    auto accumulate = [](Scalar& acc, Scalar& err, Scalar term, Scalar term_err) {
      acc += term;
      err += term_err + unit() * std::abs(acc);
    };
    // direct part Σ_j P_j τ^(−j) p^(j)(s)
    Scalar tpow = 1;
    for (Eigen::Index j = 0; j < e.direct.size(); ++j) {
      const Scalar dj_err = gplant * (e.direct_shadow.size() > j ? e.direct_shadow[j] : std::abs(e.direct[j]));
      for (Eigen::Index k = 0; k + j < N; ++k) {
        Scalar fall = 1;
        for (Eigen::Index q = 0; q < j; ++q) fall *= Scalar(k + j - q);
        const Scalar term = e.direct[j] * tpow * fall * p[k + j];
        const Scalar rel = rounding_gamma<Scalar>(double(j) + 4.0) + gp;
        accumulate(middle_.poly[k], em[k], term, std::abs(term) * rel + dj_err * tpow * fall * std::abs(p[k + j]));
      }
      tpow /= tau_;
    }
    accumulate(right_.poly[0], er[0], e.direct[0], gplant * (e.direct_shadow.size() > 0 ? e.direct_shadow[0] : std::abs(e.direct[0])));
    std::vector<CE> up(static_cast<std::size_t>(N));
    std::vector<Scalar> err_mid, err_left, err_right;
    for (const auto& mode : e.modes) {
      const CE lam{mode.zero * tau_, 2 * unit() * std::abs(mode.zero * tau_)};
      const Scalar alam = std::abs(lam.v);
      // the particular solution's coefficients grow like k!/|λ|^k and cancel
      // against the exponential when |zτ| is small: track the amplification
      Scalar amp = 1, amp_max = 1;
      for (Eigen::Index k = 1; k < N; ++k) {
        amp *= Scalar(k) / alam;
        amp_max = std::max(amp_max, amp);
      }
      amp = amp_max;
      const bool taylor = uses_taylor(lam.v, N);
      // the Taylor form (below) loses about e^{2|λ|} instead
      cancellation_ = std::max(cancellation_, taylor ? std::min(amp, std::exp(Scalar(2) * alam)) : amp);
      const Complex rho_v = mode.residue * tau_;
      const CE rho{rho_v, (e.residue_error_rel + 2 * unit()) * std::abs(rho_v)};
      if (taylor) {
        add_taylor_mode(mode, lam, rho, y.normalized(), gp, em, er, err_left, err_right);
        continue;
      }
      // particular solution u_p of u' = λu + p: u_k = ((k+1) u_{k+1} − p_k)/λ
      CE next{Complex(0), 0};
      for (Eigen::Index k = N - 1; k >= 0; --k) {
        const CE pk{Complex(p[k]), gp * std::abs(p[k])};
        up[std::size_t(k)] = div(sub(scale(next, Scalar(k + 1)), pk), lam);
        next = up[std::size_t(k)];
      }
      for (Eigen::Index k = 0; k < N; ++k) {
        const CE t = mul(rho, up[std::size_t(k)]);
        accumulate(middle_.poly[k], em[k], mode.weight * std::real(t.v), mode.weight * t.e);
      }
      const CE inv_lam = div(CE{Complex(1), 0}, lam);
      const CE rl = mul(rho, inv_lam);
      accumulate(right_.poly[0], er[0], -mode.weight * std::real(rl.v), mode.weight * rl.e);
      // u_p at s = 1 (σ = 1/2) and s = 0 (σ = −1/2), Horner with running error
      const CE up1 = horner(up, half), up0 = horner(up, -half);
      if (!mode.unstable) {
        const CE c0 = neg(up0);
        const CE cm = mul(rho, c0);
        middle_.terms.push_back({lam.v, cm.v, Scalar(0), mode.weight});
        err_mid.push_back(cm.e);
        const CE u1 = add(up1, mul(c0, cexp(lam)));
        const CE cr = mul(rho, add(u1, inv_lam));
        right_.terms.push_back({lam.v, cr.v, Scalar(1), mode.weight});
        err_right.push_back(cr.e);
      } else {
        const CE c1 = sub(neg(inv_lam), up1);
        const CE cm = mul(rho, c1);
        middle_.terms.push_back({lam.v, cm.v, Scalar(1), mode.weight});
        err_mid.push_back(cm.e);
        const CE u0 = add(up0, mul(c1, cexp(neg(lam))));
        const CE cl = mul(rho, u0);
        left_.terms.push_back({lam.v, cl.v, Scalar(0), mode.weight});
        err_left.push_back(cl.e);
      }
    }
    // fold in the amplitude (one more rounding each)
    const Scalar ay = std::abs(y1_);
    auto fold_poly = [&](Vector<Scalar>& c, const Vector<Scalar>& ce, Vector<Scalar>& out) {
      c *= y1_;
      out = ce * ay + c.array().abs().matrix() * unit();
      out *= 1 + rounding_gamma<Scalar>(4.0);
    };
    fold_poly(middle_.poly, em, middle_.poly_error);
    fold_poly(right_.poly, er, right_.poly_error);
    for (auto& v : middle_.series_error) v *= ay * (1 + rounding_gamma<Scalar>(4.0));
    auto fold = [&](ExpPolyRegion<Scalar>& r, const std::vector<Scalar>& errs) {
      for (std::size_t i = 0; i < r.terms.size(); ++i) {
        auto& t = r.terms[i];
        t.coefficient *= y1_;
        t.error = (errs[i] * ay + 2 * unit() * std::abs(t.coefficient)) * (1 + rounding_gamma<Scalar>(4.0));
        t.finalize();
      }
    };
    fold(left_, err_left);
    fold(middle_, err_mid);
    fold(right_, err_right);
  }

  /// Convenience: builds the expansion of `plant` first.
  ExactInversion(const ZpkPlant<Scalar>& plant, int order, Scalar y1, Scalar tau)
      : ExactInversion(InverseExpansion<Scalar>::from_plant(plant),
                       traj::TransitionPolynomial<Scalar>(order, y1, tau)) {}

  /// d^d θ/dt^d at t (d = 0: θ, 1: θ̇, 2: θ̈, 3: θ⃛, ...), any real t.
  Scalar derivative(Scalar t, int d = 0) const {
    flexinv::detail::require(d >= 0 && d <= 64, "ExactInversion::derivative: order d must be in [0, 64] (got ", d, ")");
    flexinv::detail::require(!std::isnan(t), "ExactInversion::derivative: t must not be NaN");
    const Scalar s = t / tau_;
    return region_at(s).derivative(s, d) / std::pow(tau_, Scalar(d));
  }
  /// θ(t; τ).
  Scalar operator()(Scalar t) const { return derivative(t, 0); }

  /// The region holding normalized time s (middle includes both ends).
  const ExpPolyRegion<Scalar>& region_at(Scalar s) const {
    return s < 0 ? left_ : (s <= 1 ? middle_ : right_);
  }
  /// s < 0: anti-causal modes only.
  const ExpPolyRegion<Scalar>& left() const { return left_; }
  /// 0 ≤ s ≤ 1.
  const ExpPolyRegion<Scalar>& middle() const { return middle_; }
  /// s > 1: θ_f plus decaying causal modes.
  const ExpPolyRegion<Scalar>& right() const { return right_; }

  /// θ_f = y1/G(0), the final hub position.
  Scalar theta_f() const { return theta_f_; }
  /// τ.
  Scalar tau() const { return tau_; }
  /// y1.
  Scalar amplitude() const { return y1_; }
  /// Transition order l.
  int order() const { return l_; }
  /// Relative degree r of G.
  int relative_degree() const { return r_; }
  /// Heuristic (kept for reports; accuracy() is the rigorous predictor): max over zeros and
  /// k ≤ 2l+1 of k!/|zτ|^k, θ carries about log10(cancellation) fewer digits. Large when a
  /// zero is slow compared with 1/τ (|zτ| ≲ (2l+1)/e); above ~1e6 prefer a larger τ.
  Scalar cancellation() const { return cancellation_; }
  /// Bound of |theta_f() − y1/G(0) exactly|.
  Scalar theta_f_error() const { return theta_f_error_; }
  /// Rigorous bound of sup_t of the evaluation error of d^dθ/dt^d (derivative(t, d) in
  /// normalized time, times τ^(−d)); the error bound behind accuracy().
  Scalar error_bound(int d = 0) const {
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    const Scalar e = std::max({left_.sup_error(-inf, Scalar(0), d), middle_.sup_error(Scalar(0), Scalar(1), d),
                               right_.sup_error(Scalar(1), inf, d)});
    return e * std::pow(tau_, Scalar(-d)) * (1 + rounding_gamma<Scalar>(double(d) + 4.0));
  }
  /// Predicted accuracy: a rigorous bound of |θ̃ − θ| over R (error_bound(0)) and of the tip
  /// error it causes through G (times ∫|g|, InverseExpansion::plant_l1), with a status against
  /// warn / refuse thresholds relative to |y1| (defaults in InversionAccuracy). Replaces the
  /// heuristic cancellation(): it counts the residues, the direct part and the order.
  InversionAccuracy<Scalar> accuracy(Scalar warn_relative = InversionAccuracy<Scalar>::warn_relative,
                                     Scalar refuse_relative = InversionAccuracy<Scalar>::refuse_relative) const {
    InversionAccuracy<Scalar> a;
    a.theta_error = error_bound(0);
    a.tip_error = plant_l1_ * a.theta_error;
    a.relative_tip_error = a.tip_error / std::abs(y1_);
    using S = typename InversionAccuracy<Scalar>::Status;
    a.status = !(a.relative_tip_error <= refuse_relative) ? S::unreliable
               : a.relative_tip_error > warn_relative     ? S::degraded
                                                          : S::accurate;
    return a;
  }
  /// Highest derivative of θ that is continuous over R: l − r.
  int max_continuous_derivative() const { return l_ - r_; }

  /// Modes whose closed form would lose more than this factor (k!/|λ|^k) ...
  static constexpr Scalar taylor_threshold = Scalar(100);
  /// ... and with |λ| = |z|τ at most this, use the Taylor form on [0, 1].
  static constexpr Scalar taylor_max_rate = Scalar(4);

 private:
  /// A slow mode (|zτ| small) on [0, 1] as its Taylor series — about s = 0 for
  /// the causal solution (x(0) = 0), about s = 1 for the anti-causal one
  /// (x(1) = −1/λ) — added to the middle polynomials; the tails keep their
  /// exponential form with the series' end values. x' = λx + p gives
  /// (n+1) x_{n+1} = λ x_n + p_n; terms are added until they are below 1e-18
  /// of the largest one and the ratio |λ|/(n+1) is below 1/2.

  /// Unit roundoff u = ε/2.
  static constexpr Scalar unit() { return std::numeric_limits<Scalar>::epsilon() / 2; }
  /// A complex value with a bound of its absolute error (running error analysis); the
  /// operations add their own rounding (complex product ≤ √5 u, quotient ≤ 6 u, exp ≤ 8 u
  /// relative; std::complex's algorithms) to the propagated first-order errors.
  struct CE {
    Complex v;
    Scalar e;
  };
  static CE add(const CE& a, const CE& b) {
    const Complex v = a.v + b.v;
    return {v, a.e + b.e + unit() * modulus(v)};
  }
  static CE sub(const CE& a, const CE& b) {
    const Complex v = a.v - b.v;
    return {v, a.e + b.e + unit() * modulus(v)};
  }
  static CE neg(const CE& a) { return {-a.v, a.e}; }
  static CE scale(const CE& a, Scalar r) {
    const Complex v = a.v * r;
    return {v, std::abs(r) * a.e + unit() * modulus(v)};
  }
  static CE mul(const CE& a, const CE& b) {
    const Complex v = a.v * b.v;
    return {v, modulus(a.v) * b.e + modulus(b.v) * a.e + a.e * b.e + 3 * unit() * modulus(v)};
  }
  static CE div(const CE& a, const CE& b) {
    const Complex v = a.v / b.v;
    const Scalar av = modulus(v), bb = modulus(b.v) - b.e;
    const Scalar e = bb > 0 ? (a.e + av * b.e) / bb + 6 * unit() * av
                            : std::numeric_limits<Scalar>::infinity();
    return {v, e};
  }
  /// Σ c[k] x^k by Horner (x exact), with the propagated and the running rounding bound.
  static CE horner(const std::vector<CE>& c, Scalar x) {
    CE acc{Complex(0), 0};
    for (auto it = c.rbegin(); it != c.rend(); ++it) acc = add(scale(acc, x), *it);
    return acc;
  }
  static CE cexp(const CE& a) {
    const Complex v = std::exp(a.v);
    return {v, modulus(v) * (std::expm1(a.e) * (1 + 4 * unit()) + 8 * unit())};
  }

  /// Whether the mode with λ = zτ uses the Taylor form on [0, 1] (see taylor_threshold).
  static bool uses_taylor(const Complex& lam, Eigen::Index N) {
    const Scalar alam = std::abs(lam);
    Scalar amp = 1, amp_max = 1;
    for (Eigen::Index k = 1; k < N; ++k) {
      amp *= Scalar(k) / alam;
      amp_max = std::max(amp_max, amp);
    }
    return amp_max > taylor_threshold && alam <= taylor_max_rate;
  }
  /// Most series terms of a Taylor mode.
  static constexpr int taylor_max_terms = 150;

  /// A slow mode (|zτ| small) on [0, 1] as its Taylor series — about s = 0 for
  /// the causal solution (x(0) = 0), about s = 1 for the anti-causal one
  /// (x(1) = −1/λ) — added to the middle polynomials; the tails keep their
  /// exponential form with the series' end values. x' = λx + p gives
  /// (n+1) x_{n+1} = λ x_n + p_n; terms are added until they are below 1e-18
  /// of the largest one and the ratio |λ|/(n+1) is below 1/2. Errors: running
  /// bounds of the recursion plus the series' truncated tail (geometric, ratio < 1/2).
  template <class P>
  void add_taylor_mode(const typename InverseExpansion<Scalar>::Mode& mode, const CE& lam, const CE& rho,
                       const P& p, Scalar gp, Vector<Scalar>& em, Vector<Scalar>& er,
                       std::vector<Scalar>& err_left, std::vector<Scalar>& err_right) {
    const Eigen::Index N = p.size();
    const Scalar alam = std::abs(lam.v);
    std::vector<CE> q(std::size_t(N), CE{Complex(0), 0});  // forcing in the series variable
    if (!mode.unstable) {
      for (Eigen::Index k = 0; k < N; ++k) q[std::size_t(k)] = CE{Complex(p[k]), gp * std::abs(p[k])};
    } else {
      // p(1 + σ): Taylor shift of p to s = 1 (with the running bound of the additions)
      Vector<Scalar> c = p, ce = p.array().abs().matrix() * gp;
      for (Eigen::Index i = 0; i + 1 < N; ++i)
        for (Eigen::Index j = N - 2; j >= i; --j) {
          c[j] += c[j + 1];
          ce[j] += ce[j + 1] + unit() * std::abs(c[j]);
        }
      for (Eigen::Index k = 0; k < N; ++k) q[std::size_t(k)] = CE{Complex(c[k]), ce[k]};
    }
    const CE x0 = mode.unstable ? neg(div(CE{Complex(1), 0}, lam)) : CE{Complex(0), 0};
    std::vector<CE> x;
    x.reserve(std::size_t(taylor_max_terms) + 1);  // (one allocation: 6 % of the 8th-order search)
    x.push_back(x0);
    Scalar biggest = std::abs(x0.v);
    for (Eigen::Index n = 0; n < taylor_max_terms; ++n) {
      const CE qn = n < N ? q[std::size_t(n)] : CE{Complex(0), 0};
      const CE next = scale(add(mul(lam, x.back()), qn), Scalar(1) / Scalar(n + 1));
      const Scalar anext = modulus(next.v);
      x.push_back(CE{next.v, next.e + unit() * anext});  // (1/(n+1) rounded)
      biggest = std::max(biggest, anext);
      if (n + 1 >= N && anext <= Scalar(1e-18) * biggest && alam / Scalar(n + 2) < Scalar(0.5))
        break;
    }
    // the series beyond the last term L: |x_{L+j}| ≤ |x_L| 2^{-j} (ratio |λ|/(L+1) < 1/2
    // and no forcing past N), so the tail of the d-th derivative on |σ| ≤ 1 is at most
    // |x_L| Σ_j 2^{-j} (L+j)!/(L+j−d)!; without convergence (150 terms) the bound is +inf
    const Eigen::Index L = Eigen::Index(x.size()) - 1;
    const bool converged = alam / Scalar(L + 1) < Scalar(0.5) && L + 1 >= N;
    const Scalar xl = (std::abs(x.back().v) + x.back().e) * (1 + rounding_gamma<Scalar>(4.0));
    const Scalar arho = (std::abs(rho.v) + rho.e) * mode.weight;
    {
      const std::array<Scalar, 24> sums = detail::geometric_tail_sums<Scalar, 24>(L);
      for (std::size_t d = 0; d < middle_.series_error.size(); ++d)
        middle_.series_error[d] += converged ? arho * xl * sums[d] : std::numeric_limits<Scalar>::infinity();
    }
    const Scalar tail_abs = converged ? (std::abs(rho.v) + rho.e) * xl : std::numeric_limits<Scalar>::infinity();
    // ρ·x in the series variable, then Taylor-shifted to σ = s − 1/2 (by +1/2 from s,
    // by −1/2 from s − 1): the series decays like |λ|^n/n!, the shift is benign
    const Scalar shift = mode.unstable ? -Scalar(0.5) : Scalar(0.5);
    const Eigen::Index M = Eigen::Index(x.size());
    Vector<Scalar> c(M), ce(M);
    for (Eigen::Index n = 0; n < M; ++n) {
      const CE t = mul(rho, x[std::size_t(n)]);
      c[n] = mode.weight * std::real(t.v);
      ce[n] = mode.weight * t.e;
    }
    for (Eigen::Index i = 0; i + 1 < M; ++i)
      for (Eigen::Index j = M - 2; j >= i; --j) {
        c[j] += shift * c[j + 1];
        ce[j] += std::abs(shift) * ce[j + 1] + 2 * unit() * std::abs(c[j]);
      }
    auto grow = [&](Vector<Scalar>& v) {
      if (v.size() >= M) return;
      Vector<Scalar> grown = Vector<Scalar>::Zero(M);
      grown.head(v.size()) = v;
      v = grown;
    };
    grow(middle_.poly);
    grow(em);
    for (Eigen::Index n = 0; n < M; ++n) {
      middle_.poly[n] += c[n];
      em[n] += ce[n] + unit() * std::abs(middle_.poly[n]);
    }
    const CE rl = mul(rho, div(CE{Complex(1), 0}, lam));
    right_.poly[0] -= mode.weight * std::real(rl.v);
    er[0] += mode.weight * rl.e + unit() * std::abs(right_.poly[0]);
    if (!mode.unstable) {
      CE u1{Complex(0), 0};
      for (auto it = x.rbegin(); it != x.rend(); ++it) u1 = add(u1, *it);  // x at s = 1
      const CE cr = mul(rho, add(u1, div(CE{Complex(1), 0}, lam)));
      right_.terms.push_back({lam.v, cr.v, Scalar(1), mode.weight});
      err_right.push_back(cr.e + tail_abs);
    } else {
      CE u0{Complex(0), 0};
      for (auto it = x.rbegin(); it != x.rend(); ++it) u0 = add(neg(u0), *it);  // x at σ = −1
      // (Horner at σ = −1: u0 = x_0 − (x_1 − (x_2 − ...)))
      const CE cl = mul(rho, u0);
      left_.terms.push_back({lam.v, cl.v, Scalar(0), mode.weight});
      err_left.push_back(cl.e + tail_abs);
    }
  }

  int l_, r_;
  Scalar y1_, tau_, theta_f_ = 0, theta_f_error_ = 0, cancellation_ = 1;
  Scalar plant_l1_ = std::numeric_limits<Scalar>::infinity();
  ExpPolyRegion<Scalar> left_, middle_, right_;
};

namespace detail {

/// The exact response of G(s) = D + Σⱼ rⱼ/(s − pⱼ) (simple stable poles; a conjugate pair kept
/// once, weight 2, real part) to a piecewise-linear input, carried in long double: per step of
/// length h, xⱼ ← e^{pⱼh} xⱼ + h (u₀ φ₁(pⱼh) + (u₁ − u₀) φ₂(pⱼh)) with φ₁(q) = (e^q − 1)/q,
/// φ₂(q) = (e^q − 1 − q)/q² (series for |q| < 1/2). estimate_accuracy takes θ̃ − θ through it.
struct ModalPropagator {
  using L = long double;
  using CL = std::complex<L>;
  std::vector<CL> poles, residues, x, e, f1, f2;
  std::vector<L> weight;
  L direct = 0, step_length = -1;

  /// From the plant (false when a pole is repeated or not strictly stable: no such form).
  template <class Scalar>
  bool build(const ZpkPlant<Scalar>& g) {
    const Eigen::Index m = g.zeros.size(), n = g.poles.size();
    direct = m == n ? L(g.gain) : L(0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const CL p(L(std::real(g.poles[i])), L(std::imag(g.poles[i])));
      if (!(std::real(p) < 0)) return false;
      if (std::imag(p) < 0) continue;
      CL r(L(g.gain));
      for (Eigen::Index j = 0; j < m; ++j) r *= p - CL(L(std::real(g.zeros[j])), L(std::imag(g.zeros[j])));
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        const CL q = p - CL(L(std::real(g.poles[j])), L(std::imag(g.poles[j])));
        if (std::abs(q) <= L(Tolerances<Scalar>::root_merge) * std::max(L(1), std::abs(p))) return false;
        r /= q;
      }
      poles.push_back(p);
      residues.push_back(r);
      weight.push_back(std::imag(p) == 0 ? L(1) : L(2));
    }
    x.assign(poles.size(), CL(0));
    e = f1 = f2 = x;
    return true;
  }
  /// Sets the step length h (t units).
  void set_step(L h) {
    if (h == step_length) return;
    step_length = h;
    for (std::size_t j = 0; j < poles.size(); ++j) {
      const CL q = poles[j] * h;
      e[j] = std::exp(q);
      if (std::abs(q) < L(0.5)) {
        CL a1(0), a2(0), t(1);
        L fact = 1;  // k!
        for (int k = 0; k < 28; ++k) {
          a1 += t / (fact * L(k + 1));
          a2 += t / (fact * L(k + 1) * L(k + 2));
          t *= q;
          fact *= L(k + 1);
        }
        f1[j] = a1;
        f2[j] = a2;
      } else {
        f1[j] = (e[j] - L(1)) / q;
        f2[j] = (e[j] - L(1) - q) / (q * q);
      }
    }
  }
  /// One step with the input going linearly from u0 to u1 (real arithmetic written out: the
  /// library's complex long double product checks for infinities and is several times slower).
  void step(L u0, L u1) {
    const L a = step_length * u0, b = step_length * (u1 - u0);
    for (std::size_t j = 0; j < poles.size(); ++j) {
      const L xr = std::real(x[j]), xi = std::imag(x[j]), er = std::real(e[j]), ei = std::imag(e[j]);
      x[j] = CL(er * xr - ei * xi + a * std::real(f1[j]) + b * std::real(f2[j]),
                er * xi + ei * xr + a * std::imag(f1[j]) + b * std::imag(f2[j]));
    }
  }
  /// y = D u + Σ w Re(r x) for the current input value u.
  L output(L u) const {
    L y = direct * u;
    for (std::size_t j = 0; j < poles.size(); ++j)
      y += weight[j] * (std::real(residues[j]) * std::real(x[j]) - std::imag(residues[j]) * std::imag(x[j]));
    return y;
  }
  /// Bound of |y| from here on with the input held at u: the steady output G(0) u plus
  /// Σ w |r| |x − x_ss| (x_ss = −u/p; the departure from it decays, |e^{pt}| ≤ 1).
  L hold_bound(L u) const {
    L b = direct * u, free = 0;
    for (std::size_t j = 0; j < poles.size(); ++j) {
      b -= weight[j] * std::real(residues[j] * u / poles[j]);
      free += weight[j] * std::abs(residues[j]) * std::abs(x[j] + u / poles[j]);
    }
    return std::abs(b) + free;
  }
};

/// The region of `inv` (left, middle, right) with its coefficients converted to long double
/// (exactly): evaluated in long double it is the double closed form without its evaluation
/// rounding.
template <class Scalar>
ExpPolyRegion<long double> widened(const ExpPolyRegion<Scalar>& r) {
  using L = long double;
  ExpPolyRegion<L> o;
  o.poly = r.poly.template cast<L>();
  o.center = L(r.center);
  for (const auto& t : r.terms) {
    ExpTerm<L> u{std::complex<L>(L(std::real(t.rate)), L(std::imag(t.rate))),
                 std::complex<L>(L(std::real(t.coefficient)), L(std::imag(t.coefficient))), L(t.anchor),
                 L(t.weight)};
    u.finalize();
    o.terms.push_back(u);
  }
  return o;
}

}  // namespace detail

/// Predicted accuracy of `inv` with a sharp estimate of the tip error θ̃ causes through G: the
/// error Δθ = θ̃ − θ is split into its smooth part S (the double closed form's coefficient and
/// rate errors: that closed form evaluated in long double minus the same inversion built in
/// long double from e.plant) and its rounding noise N (θ̃ as evaluated in double minus that
/// closed form in long double), both sampled on `samples` uniform points per region (more in
/// a region whose exponentials turn faster, ≤ 1/10 rad per sample; tails out to where they fall
/// below e^-40), and both
/// taken through the plant by its exact response to the piecewise-linear interpolant, in long
/// double (detail::ModalPropagator; the same samples at half the rate give the interpolation
/// error of S, Richardson). tip_error_estimate = (1 + 1/32) · (max|G S| + |interpolation
/// term| + min(8 · max|G N|, plant_l1 · max|N|)), the maxima including the time after the last
/// sample (the input held: 40 time constants of the slowest pole or 1024 steps of 1/(2|p|max),
/// then a bound of the free response), capped by the rigorous accuracy() bound; theta_error_estimate = max over the samples of |θ̃ − θ_ld|. The
/// factor 8 on the noise's response covers another realization sampled up to 16× more
/// coarsely (the response of independent roundings grows like √spacing) and the spread of
/// the maximum; 1/32 the long-double reference's own error (the same algorithm with 11 more
/// bits, about 2^-11 of θ̃'s). Falls back to accuracy() (rigorous, no estimate) when long
/// double carries no more digits than Scalar, and the estimate is the rigorous bound when G
/// has a repeated or unstable pole. docs/optimal_inversion.md, "Accuracy predictor".
template <class Scalar>
InversionAccuracy<Scalar> estimate_accuracy(const InverseExpansion<Scalar>& e, const ExactInversion<Scalar>& inv,
                                            int samples = 2048,
                                            Scalar warn_relative = InversionAccuracy<Scalar>::warn_relative,
                                            Scalar refuse_relative = InversionAccuracy<Scalar>::refuse_relative) {
  using L = long double;
  InversionAccuracy<Scalar> a = inv.accuracy(warn_relative, refuse_relative);
  if (std::numeric_limits<L>::digits <= std::numeric_limits<Scalar>::digits || e.plant.poles.size() == 0 ||
      samples < 2)
    return a;
  samples += samples % 2;  // even: the half-rate pass lands on the region ends
  const auto& g = e.plant;
  ZpkPlant<L> gl;
  gl.zeros = g.zeros.template cast<std::complex<L>>();
  gl.poles = g.poles.template cast<std::complex<L>>();
  gl.gain = L(g.gain);
  const InverseExpansion<L> el = InverseExpansion<L>::from_plant(gl);
  const ExactInversion<L> il(el, traj::TransitionPolynomial<L>(inv.order(), L(inv.amplitude()), L(inv.tau())));
  const ExpPolyRegion<L> wl = detail::widened(inv.left()), wm = detail::widened(inv.middle()),
                         wr = detail::widened(inv.right());
  detail::ModalPropagator fine_s, coarse_s, fine_n;
  const bool modal = fine_s.build(g) && std::isfinite(e.plant_l1);
  if (modal) coarse_s = fine_n = fine_s;
  // tail extent (e^{μ s} below e^-40) and the fastest |λ| of a region's exponentials
  auto extent = [](const auto& region) {
    double S = 0;
    for (const auto& t : region.terms) {
      const double mu = std::abs(double(std::real(t.rate)));
      if (mu > 0) S = std::max(S, 40.0 / mu);
    }
    return std::min(S, 1e6);
  };
  auto fastest = [](const auto& region) {
    double f = 0;
    for (const auto& t : region.terms) f = std::max(f, double(std::abs(t.rate)));
    return f;
  };
  const L tau = L(inv.tau());
  Scalar worst = 0;
  L sup_n = 0, ys = 0, yn = 0, yinterp = 0, last_s = 0, last_n = 0;
  bool started = false, bad = false;
  auto scan = [&](double a0, double b0, const ExpPolyRegion<Scalar>& R, const ExpPolyRegion<L>& W,
                  const ExpPolyRegion<L>& RL, double rate) {
    // at most 1/10 rad of the fastest exponential per sample, within 16× samples
    long n = std::max<long>(samples, long(std::ceil((b0 - a0) * rate * 10.0)));
    n = std::min<long>(n, 16L * samples);
    n += n % 2;
    const L h = tau * (L(b0) - L(a0)) / L(n);
    if (modal) {
      fine_s.set_step(h);
      fine_n.set_step(h);
      coarse_s.set_step(2 * h);
    }
    L prev2_s = last_s;  // S at the last even sample (the coarse pass's node)
    for (long k = started ? 1 : 0; k <= n; ++k) {
      const double sd = a0 + (b0 - a0) * double(k) / double(n);
      const Scalar s(sd);
      const Scalar v = R.derivative(s, 0);
      const L c = W.derivative(L(s), 0), w = RL.derivative(L(s), 0);
      const L S = c - w, N = L(v) - c;
      const Scalar diff = Scalar(std::abs(L(v) - w));
      if (!(diff <= worst)) worst = diff;
      if (!std::isfinite(double(S)) || !std::isfinite(double(N))) bad = true;
      sup_n = std::max(sup_n, std::abs(N));
      if (modal && started) {
        fine_s.step(last_s, S);
        fine_n.step(last_n, N);
        const L yf = fine_s.output(S);
        ys = std::max(ys, std::abs(yf));
        yn = std::max(yn, std::abs(fine_n.output(N)));
        if (k % 2 == 0) {
          coarse_s.step(prev2_s, S);
          yinterp = std::max(yinterp, std::abs(coarse_s.output(S) - yf));
          prev2_s = S;
        }
      }
      if (!started) prev2_s = S;
      started = true;
      last_s = S;
      last_n = N;
    }
  };
  const double SL = extent(inv.left()), SR = extent(inv.right());
  if (SL > 0) scan(-SL, 0, inv.left(), wl, il.left(), fastest(inv.left()));
  scan(0, 1, inv.middle(), wm, il.middle(), fastest(inv.middle()));
  scan(1, 1 + std::max(SR, 1.0), inv.right(), wr, il.right(), fastest(inv.right()));
  if (std::isnan(worst) || bad) worst = std::numeric_limits<Scalar>::infinity();
  a.theta_error_estimate = worst;
  if (!modal || !std::isfinite(worst)) {
    a.tip_error_estimate = a.tip_error;  // no sharper form: the rigorous bound
  } else {
    // after the last sample the input stays at its last values (S, N constant: the right
    // region's constant parts): the plant settles, from its state, to G(0) times them. Carry
    // it on for 40 time constants of the slowest pole (≤ 1024 steps), then bound the rest.
    L slow = std::numeric_limits<L>::infinity(), fast = 0;
    for (const auto& p : fine_s.poles) {
      slow = std::min(slow, -std::real(p));
      fast = std::max(fast, std::abs(p));
    }
    const L T = std::min(L(40) / slow, L(1024) * L(0.5) / fast);
    const L dt = T / L(1024);
    fine_s.set_step(dt);
    fine_n.set_step(dt);
    for (int k = 0; k < 1024; ++k) {
      fine_s.step(last_s, last_s);
      fine_n.step(last_n, last_n);
      ys = std::max(ys, std::abs(fine_s.output(last_s)));
      yn = std::max(yn, std::abs(fine_n.output(last_n)));
    }
    ys = std::max(ys, fine_s.hold_bound(last_s));
    yn = std::max(yn, fine_n.hold_bound(last_n));
    const L noise = std::min(L(8) * yn, L(e.plant_l1) * sup_n);
    const L est = (L(1) + L(1) / L(32)) * (ys + yinterp + noise);
    a.tip_error_estimate = std::min(Scalar(est), a.tip_error);
    a.tip_error_smooth = Scalar(ys + yinterp);
    a.tip_error_rounding = Scalar(noise);
  }
  a.relative_tip_error = a.tip_error_estimate / std::abs(inv.amplitude());
  using S = typename InversionAccuracy<Scalar>::Status;
  a.status = !(a.relative_tip_error <= refuse_relative) ? S::unreliable
             : a.relative_tip_error > warn_relative     ? S::degraded
                                                        : S::accurate;
  return a;
}

}  // namespace flexinv::inversion
