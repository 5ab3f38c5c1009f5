#pragma once
// An independent high-precision evaluation of the exact stable inversion θ(t; τ)
// (Piazzi & Visioli eqs. (9)–(13)) in boost::multiprecision::cpp_bin_float_50,
// written apart from inversion/analytic.hpp: its own complex arithmetic, the
// transition polynomial in monomials of s (50 digits absorb their conditioning),
// every zero summed on its own (no conjugate pairing), G⁻¹ = P + Σρ/(s − z) by its
// own long division, each mode x' = λx + p solved by the particular-solution
// recursion (fast modes) or by its Taylor series (slow modes), derivatives through
// the ODE. The oracle of the rounding bounds (tests/inversion/{extrema,analytic,min_time}.cpp).

#include "flexinv/inversion/analytic.hpp"

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <vector>

namespace flexinv::testing {

using Mp = boost::multiprecision::cpp_bin_float_50;

/// Complex numbers over Mp (std::complex is unspecified for non-builtin types).
struct MpC {
  Mp re = 0, im = 0;
  MpC() = default;
  MpC(Mp r, Mp i = 0) : re(std::move(r)), im(std::move(i)) {}
  friend MpC operator+(const MpC& a, const MpC& b) { return {a.re + b.re, a.im + b.im}; }
  friend MpC operator-(const MpC& a, const MpC& b) { return {a.re - b.re, a.im - b.im}; }
  friend MpC operator*(const MpC& a, const MpC& b) {
    return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
  }
  friend MpC operator*(const MpC& a, const Mp& b) { return {a.re * b, a.im * b}; }
  friend MpC operator/(const MpC& a, const MpC& b) {
    const Mp d = b.re * b.re + b.im * b.im;
    return {(a.re * b.re + a.im * b.im) / d, (a.im * b.re - a.re * b.im) / d};
  }
  Mp abs() const { return sqrt(re * re + im * im); }
};
inline MpC mp_exp(const MpC& z) {
  const Mp m = exp(z.re);
  return {m * cos(z.im), m * sin(z.im)};
}

/// θ^(d)(t; τ) of a plant (zeros, poles, gain as given in doubles) in 50 digits.
class MpInversion {
 public:
  MpInversion(const inversion::ZpkPlant<double>& g, int l, double y1, double tau) : y1_(y1), tau_(tau) {
    const int N = 2 * l + 2;
    p_.assign(std::size_t(N), Mp(0));
    Mp lead = 1;
    for (int k = l + 1; k <= 2 * l + 1; ++k) lead *= k;
    for (int k = 1; k <= l; ++k) lead /= k;
    Mp binom = 1;
    for (int i = 0; i <= l; ++i) {
      p_[std::size_t(l + i + 1)] = lead * binom * (i % 2 ? -1 : 1) / Mp(l + i + 1);
      binom = binom * Mp(l - i) / Mp(i + 1);
    }
    const int m = int(g.zeros.size()), n = int(g.poles.size());
    std::vector<MpC> z(static_cast<std::size_t>(m)), pl(static_cast<std::size_t>(n));
    for (int i = 0; i < m; ++i) z[std::size_t(i)] = MpC(Mp(g.zeros[i].real()), Mp(g.zeros[i].imag()));
    for (int j = 0; j < n; ++j) pl[std::size_t(j)] = MpC(Mp(g.poles[j].real()), Mp(g.poles[j].imag()));
    const Mp gain(g.gain);
    auto from_roots = [](const std::vector<MpC>& r) {
      std::vector<MpC> c(r.size() + 1, MpC(0));
      c[0] = MpC(1);
      for (std::size_t i = 0; i < r.size(); ++i) {
        for (std::size_t k = i + 1; k >= 1; --k) c[k] = c[k - 1] - r[i] * c[k];
        c[0] = MpC(0) - r[i] * c[0];
      }
      return c;
    };
    std::vector<MpC> num = from_roots(pl), den = from_roots(z);
    direct_.assign(std::size_t(n - m + 1), Mp(0));
    for (int k = n - m; k >= 0; --k) {
      const MpC q = num[std::size_t(k + m)] / den[std::size_t(m)];
      direct_[std::size_t(k)] = q.re / gain;
      for (int j = 0; j <= m; ++j) num[std::size_t(k + j)] = num[std::size_t(k + j)] - q * den[std::size_t(j)];
    }
    MpC dc(gain);
    for (const auto& zi : z) dc = dc * (MpC(0) - zi);
    for (const auto& pj : pl) dc = dc / (MpC(0) - pj);
    dc_ = dc.re;
    for (int i = 0; i < m; ++i) {
      MpC rho(Mp(1) / gain);
      for (int j = 0; j < n; ++j) rho = rho * (z[std::size_t(i)] - pl[std::size_t(j)]);
      for (int k = 0; k < m; ++k)
        if (k != i) rho = rho / (z[std::size_t(i)] - z[std::size_t(k)]);
      Mode md;
      md.lam = z[std::size_t(i)] * Mp(tau);
      md.rho = rho * Mp(tau);
      md.unstable = z[std::size_t(i)].re > 0;
      solve(md);
      modes_.push_back(std::move(md));
    }
  }

  /// θ_f = y1/G(0).
  Mp theta_f() const { return Mp(y1_) / dc_; }

  /// d^dθ/dt^d at t.
  Mp derivative(double t, int d) const { return derivative_s(Mp(t) / Mp(tau_), d); }

  /// d^dθ/dt^d at normalized time s = t/τ.
  Mp derivative_s(const Mp& s, int d) const {
    Mp v = 0;
    if (s >= 0 && s <= 1) {
      Mp tp = 1;
      for (std::size_t j = 0; j < direct_.size(); ++j) {
        v += direct_[j] * tp * poly_d(p_, s, int(j) + d);
        tp /= Mp(tau_);
      }
    } else if (s > 1 && d == 0) {
      v += direct_[0];
    }
    for (const auto& md : modes_) v += (md.rho * mode_value(md, s, d)).re;
    return v * Mp(y1_) / pow(Mp(tau_), d);
  }

 private:
  struct Mode {
    MpC lam, rho;
    bool unstable = false, series = false;
    std::vector<MpC> c;  // particular solution in s, or Taylor coefficients (about 0 / about 1)
    MpC x0, x1;          // x(0), x(1)
    MpC up0, up1;        // particular solution at 0 and 1
  };

  static Mp poly_d(const std::vector<Mp>& c, const Mp& s, int k) {
    Mp acc = 0;
    for (int j = int(c.size()) - 1; j >= k; --j) {
      Mp fall = 1;
      for (int q = 0; q < k; ++q) fall *= (j - q);
      acc = acc * s + c[std::size_t(j)] * fall;
    }
    return acc;
  }
  static MpC horner(const std::vector<MpC>& c, const Mp& x) {
    MpC v(0);
    for (std::size_t k = c.size(); k-- > 0;) v = v * MpC(x) + c[k];
    return v;
  }

  void solve(Mode& md) const {
    const int N = int(p_.size());
    const Mp al = md.lam.abs();
    Mp amp = 1, amp_max = 1;
    for (int k = 1; k < N; ++k) {
      amp *= Mp(k) / al;
      if (amp > amp_max) amp_max = amp;
    }
    const MpC minus_inv = MpC(Mp(-1)) / md.lam;
    if (amp_max < Mp(1e15)) {
      md.c.assign(std::size_t(N), MpC(0));
      MpC next(0);
      for (int k = N - 1; k >= 0; --k) {
        md.c[std::size_t(k)] = (next * Mp(k + 1) - MpC(p_[std::size_t(k)])) / md.lam;
        next = md.c[std::size_t(k)];
      }
      md.up0 = md.c[0];
      md.up1 = horner(md.c, Mp(1));
      if (!md.unstable) {
        md.x0 = MpC(0);
        md.x1 = md.up1 - md.up0 * mp_exp(md.lam);
      } else {
        md.x1 = minus_inv;
        md.x0 = md.up0 + (minus_inv - md.up1) * mp_exp(MpC(0) - md.lam);
      }
      return;
    }
    md.series = true;
    std::vector<Mp> q = p_;
    if (md.unstable)  // p(1 + σ)
      for (int i = 0; i + 1 < N; ++i)
        for (int j = N - 2; j >= i; --j) q[std::size_t(j)] += q[std::size_t(j + 1)];
    md.c.clear();
    md.c.push_back(md.unstable ? minus_inv : MpC(0));
    for (int k = 0; k < 400; ++k) {
      const MpC nx = (md.lam * md.c.back() + MpC(k < N ? q[std::size_t(k)] : Mp(0))) / MpC(Mp(k + 1));
      md.c.push_back(nx);
      if (k > N && nx.abs() < Mp(1e-70)) break;
    }
    if (!md.unstable) {
      md.x0 = MpC(0);
      md.x1 = horner(md.c, Mp(1));
    } else {
      md.x1 = minus_inv;
      md.x0 = horner(md.c, Mp(-1));
    }
  }

  // x^(d)(s) of one mode (normalized time)
  MpC mode_value(const Mode& md, const Mp& s, int d) const {
    MpC lk(1);
    for (int k = 0; k < d; ++k) lk = lk * md.lam;
    const MpC minus_inv = MpC(Mp(-1)) / md.lam;
    if (s < 0) return md.unstable ? lk * md.x0 * mp_exp(md.lam * s) : MpC(0);
    if (s > 1) {
      if (md.unstable) return d == 0 ? minus_inv : MpC(0);
      const MpC dx = (md.x1 - minus_inv) * mp_exp(md.lam * (s - 1));
      return (d == 0 ? minus_inv : MpC(0)) + lk * dx;
    }
    MpC x;
    if (!md.series) {
      const MpC up = horner(md.c, s);
      x = md.unstable ? up + (md.x1 - md.up1) * mp_exp(md.lam * (s - 1)) : up - md.up0 * mp_exp(md.lam * s);
    } else {
      x = horner(md.c, md.unstable ? s - 1 : s);
    }
    // x^(d) = λ^d x + Σ_{j<d} λ^(d−1−j) p^(j)
    MpC r(0), lj(1);
    for (int j = d - 1; j >= 0; --j) {
      r = r + lj * MpC(poly_d(p_, s, j));
      lj = lj * md.lam;
    }
    return r + lk * x;
  }

  double y1_, tau_;
  std::vector<Mp> p_, direct_;
  Mp dc_;
  std::vector<Mode> modes_;
};

}  // namespace flexinv::testing

namespace flexinv::testing {

/// Max and min of θ^(d) over t ∈ [a, b] in 50 digits: n uniform samples, then a golden-section
/// refinement (golden_steps, default 60) around the best sample of each (and the extra points `also`).
struct MpExtreme {
  Mp max = -1e300, min = 1e300;
  double t_max = 0, t_min = 0;
};
inline MpExtreme mp_extreme(const MpInversion& mp, int d, double a, double b, int n,
                            std::vector<double> also = {}, int golden_steps = 60) {
  MpExtreme x;
  auto take = [&](double t) {
    const Mp v = mp.derivative(t, d);
    if (v > x.max) { x.max = v; x.t_max = t; }
    if (v < x.min) { x.min = v; x.t_min = t; }
  };
  for (int i = 0; i <= n; ++i) take(a + (b - a) * i / n);
  for (double t : also) take(t);
  const double h = (b - a) / n;
  for (int sign : {1, -1}) {
    double lo = (sign > 0 ? x.t_max : x.t_min) - h, hi = (sign > 0 ? x.t_max : x.t_min) + h;
    const double g = 0.3819660112501051;
    double x1 = lo + g * (hi - lo), x2 = hi - g * (hi - lo);
    Mp f1 = sign * mp.derivative(x1, d), f2 = sign * mp.derivative(x2, d);
    for (int it = 0; it < golden_steps; ++it) {
      if (f1 > f2) { hi = x2; x2 = x1; f2 = f1; x1 = lo + g * (hi - lo); f1 = sign * mp.derivative(x1, d); }
      else { lo = x1; x1 = x2; f1 = f2; x2 = hi - g * (hi - lo); f2 = sign * mp.derivative(x2, d); }
    }
    take(x1);
    take(x2);
  }
  return x;
}

}  // namespace flexinv::testing
