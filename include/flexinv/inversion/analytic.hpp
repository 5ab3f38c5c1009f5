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
#include <complex>
#include <vector>

namespace flexinv::inversion {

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
      for (Eigen::Index j = 0; j < i; ++j)
        flexinv::detail::require<NotApplicable>(
            std::abs(z - g.zeros[j]) > settings.repeated_tolerance * std::max(Scalar(1), std::abs(z)),
            "zeros ", g.zeros[j], " and ", z,
            " coincide (repeated zero): this analytic inversion handles simple zeros only; "
            "separate them slightly or use the B-spline pseudo-inversion");
    }
    InverseExpansion e;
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

/// f(s) = poly(s) + poly1(s − 1) + Σ weight · Re(c e^{λ(s − anchor)}) on one
/// region of normalized time (poly1 holds the Taylor series of slow
/// anti-causal modes about s = 1; empty otherwise).
template <class Scalar = double>
struct ExpPolyRegion {
  Vector<Scalar> poly;                      ///< ascending coefficients in s (may be empty)
  Vector<Scalar> poly1;                     ///< ascending coefficients in s − 1 (may be empty)
  std::vector<ExpTerm<Scalar>> terms;       ///< exponential terms

  /// d-th derivative with respect to s at s.
  Scalar derivative(Scalar s, int d) const {
    Scalar v = traj::TransitionPolynomial<Scalar>::normalized_derivative(poly, s, d);
    if (poly1.size() > 0) v += traj::TransitionPolynomial<Scalar>::normalized_derivative(poly1, s - 1, d);
    for (const auto& t : terms) {
      std::complex<Scalar> c = t.coefficient;
      for (int k = 0; k < d; ++k) c *= t.rate;
      v += t.weight * std::real(c * std::exp(t.rate * (s - t.anchor)));
    }
    return v;
  }

  /// d-th derivative at the n+1 uniform points a + k(b − a)/n, k = 0..n, into
  /// out[0..n]; the exponentials by recurrence (one complex product per point).
  void sample(Scalar a, Scalar b, int n, int d, Scalar* out) const {
    const Scalar h = (b - a) / Scalar(n);
    for (int k = 0; k <= n; ++k)
      out[k] = traj::TransitionPolynomial<Scalar>::normalized_derivative(poly, a + h * Scalar(k), d);
    if (poly1.size() > 0)
      for (int k = 0; k <= n; ++k)
        out[k] += traj::TransitionPolynomial<Scalar>::normalized_derivative(poly1, a + h * Scalar(k) - 1, d);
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
  Scalar abs_bound(Scalar a, Scalar b, int d) const {
    const Scalar mid = (a + b) / 2, half = (b - a) / 2;
    Scalar bound = poly_abs_bound(poly, mid, half, d);
    if (poly1.size() > 0) bound += poly_abs_bound(poly1, mid - 1, half, d);
    for (const auto& t : terms) {
      const Scalar mu = std::real(t.rate);
      const Scalar worst = (mu > 0 ? b : a) - t.anchor;
      Scalar rd = t.abs_c;
      for (int k = 0; k < d; ++k) rd *= t.abs_rate;
      bound += rd * std::exp(mu * worst);
    }
    return bound;
  }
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
    const Vector<Scalar>& p = y.normalized();
    const Eigen::Index N = p.size();
    middle_.poly = Vector<Scalar>::Zero(N);
    right_.poly = Vector<Scalar>::Zero(1);
    // direct part Σ_j P_j τ^(−j) p^(j)(s)
    Scalar tpow = 1;
    for (Eigen::Index j = 0; j < e.direct.size(); ++j) {
      for (Eigen::Index k = 0; k + j < N; ++k) {
        Scalar fall = 1;
        for (Eigen::Index q = 0; q < j; ++q) fall *= Scalar(k + j - q);
        middle_.poly[k] += e.direct[j] * tpow * fall * p[k + j];
      }
      tpow /= tau_;
    }
    right_.poly[0] += e.direct[0];
    CVector<Scalar> up(N);
    for (const auto& mode : e.modes) {
      const Complex lam = mode.zero * tau_;
      // the particular solution's coefficients grow like k!/|λ|^k and cancel
      // against the exponential when |zτ| is small: track the amplification
      Scalar amp = 1, amp_max = 1;
      for (Eigen::Index k = 1; k < N; ++k) {
        amp *= Scalar(k) / std::abs(lam);
        amp_max = std::max(amp_max, amp);
      }
      amp = amp_max;
      // the Taylor form (below) loses about e^{2|λ|} instead
      cancellation_ = std::max(cancellation_, (amp > taylor_threshold && std::abs(lam) <= taylor_max_rate)
                                                  ? std::min(amp, std::exp(Scalar(2) * std::abs(lam)))
                                                  : amp);
      const Complex rho = mode.residue * tau_;
      if (amp > taylor_threshold && std::abs(lam) <= taylor_max_rate) {
        add_taylor_mode(mode, lam, rho, p);
        continue;
      }
      // particular solution u_p of u' = λu + p: u_k = ((k+1) u_{k+1} − p_k)/λ
      Complex next(0);
      for (Eigen::Index k = N - 1; k >= 0; --k) {
        up[k] = (Scalar(k + 1) * next - p[k]) / lam;
        next = up[k];
      }
      for (Eigen::Index k = 0; k < N; ++k) middle_.poly[k] += mode.weight * std::real(rho * up[k]);
      right_.poly[0] += mode.weight * std::real(-rho / lam);
      Complex up1(0);
      for (Eigen::Index k = N - 1; k >= 0; --k) up1 = up1 + up[k];
      if (!mode.unstable) {
        const Complex c0 = -up[0];
        middle_.terms.push_back({lam, rho * c0, Scalar(0), mode.weight});
        const Complex u1 = up1 + c0 * std::exp(lam);
        right_.terms.push_back({lam, rho * (u1 + Scalar(1) / lam), Scalar(1), mode.weight});
      } else {
        const Complex c1 = -Scalar(1) / lam - up1;
        middle_.terms.push_back({lam, rho * c1, Scalar(1), mode.weight});
        const Complex u0 = up[0] + c1 * std::exp(-lam);
        left_.terms.push_back({lam, rho * u0, Scalar(0), mode.weight});
      }
    }
    // fold in the amplitude
    for (ExpPolyRegion<Scalar>* r : {&left_, &middle_, &right_}) {
      r->poly *= y1_;
      r->poly1 *= y1_;
      for (auto& t : r->terms) {
        t.coefficient *= y1_;
        t.finalize();
      }
    }
  }

  /// Convenience: builds the expansion of `plant` first.
  ExactInversion(const ZpkPlant<Scalar>& plant, int order, Scalar y1, Scalar tau)
      : ExactInversion(InverseExpansion<Scalar>::from_plant(plant),
                       traj::TransitionPolynomial<Scalar>(order, y1, tau)) {}

  /// d^d θ/dt^d at t (d = 0: θ, 1: θ̇, 2: θ̈, 3: θ⃛, ...), any real t.
  Scalar derivative(Scalar t, int d = 0) const {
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
  /// Rounding amplification of the closed form, max over zeros and k ≤ 2l+1 of
  /// k!/|zτ|^k: θ carries about log10(cancellation) fewer digits. Large when a
  /// zero is slow compared with 1/τ (|zτ| ≲ (2l+1)/e); above ~1e6 prefer a larger τ.
  Scalar cancellation() const { return cancellation_; }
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
  template <class P>
  void add_taylor_mode(const typename InverseExpansion<Scalar>::Mode& mode, const Complex& lam,
                       const Complex& rho, const P& p) {
    const Eigen::Index N = p.size();
    std::vector<Complex> q(std::size_t(N), Complex(0));  // forcing in the series variable
    Complex x0;
    if (!mode.unstable) {
      for (Eigen::Index k = 0; k < N; ++k) q[std::size_t(k)] = p[k];
      x0 = Complex(0);
    } else {
      // p(1 + σ): Taylor shift of p to s = 1
      Vector<Scalar> c = p;
      for (Eigen::Index i = 0; i + 1 < N; ++i)
        for (Eigen::Index j = N - 2; j >= i; --j) c[j] += c[j + 1];
      for (Eigen::Index k = 0; k < N; ++k) q[std::size_t(k)] = c[k];
      x0 = -Scalar(1) / lam;
    }
    std::vector<Complex> x{x0};
    Scalar biggest = std::abs(x0);
    for (Eigen::Index n = 0; n < 150; ++n) {
      const Complex qn = n < N ? q[std::size_t(n)] : Complex(0);
      const Complex next = (lam * x.back() + qn) / Scalar(n + 1);
      x.push_back(next);
      biggest = std::max(biggest, std::abs(next));
      if (n + 1 >= N && std::abs(next) <= Scalar(1e-18) * biggest &&
          std::abs(lam) / Scalar(n + 2) < Scalar(0.5))
        break;
    }
    Vector<Scalar>& target = mode.unstable ? middle_.poly1 : middle_.poly;
    if (target.size() < Eigen::Index(x.size())) {
      Vector<Scalar> grown = Vector<Scalar>::Zero(Eigen::Index(x.size()));
      grown.head(target.size()) = target;
      target = grown;
    }
    for (std::size_t n = 0; n < x.size(); ++n)
      target[Eigen::Index(n)] += mode.weight * std::real(rho * x[n]);
    right_.poly[0] += mode.weight * std::real(-rho / lam);
    if (!mode.unstable) {
      Complex u1(0);
      for (auto it = x.rbegin(); it != x.rend(); ++it) u1 += *it;  // x at s = 1
      right_.terms.push_back({lam, rho * (u1 + Scalar(1) / lam), Scalar(1), mode.weight});
    } else {
      Complex u0(0);
      for (auto it = x.rbegin(); it != x.rend(); ++it) u0 = -u0 + *it;  // x at σ = −1
      // (Horner at σ = −1: u0 = x_0 − (x_1 − (x_2 − ...)))
      left_.terms.push_back({lam, rho * u0, Scalar(0), mode.weight});
    }
  }

  int l_, r_;
  Scalar y1_, tau_, theta_f_ = 0, cancellation_ = 1;
  ExpPolyRegion<Scalar> left_, middle_, right_;
};

}  // namespace flexinv::inversion
