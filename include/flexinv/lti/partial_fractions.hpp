#pragma once
/// \file lti/partial_fractions.hpp
/// Partial-fraction expansion of a proper or improper real rational function
///   num(s)/den(s) = P(s) + Σ_k Σ_{j=1..m_k} ρ_{k,j} / (s − p_k)^j,
/// with repeated poles (multiplicity m_k) handled by the Taylor-coefficient
/// (derivative) formula ρ_{k,j} = [ (s−p_k)^{m_k} num/den ]^{(m_k−j)}(p_k) / (m_k−j)!,
/// and the split of the terms into stable / anti-stable / imaginary-axis
/// groups (the decomposition behind exact stable inversion, DESIGN.md).

#include "flexinv/lti/transfer_function.hpp"

#include <type_traits>
#include <vector>

namespace flexinv::lti {

/// Where a pole lies in the complex plane.
enum class Region {
  stable,          ///< Re p < 0 (causal mode)
  anti_stable,     ///< Re p > 0 (anti-causal mode)
  imaginary_axis,  ///< |Re p| ≤ tol·|p| (includes p = 0)
};

/// Region of p: on the imaginary axis when |Re p| ≤ tol·|p| (so p = 0 too).
template <class Scalar>
Region region_of(const std::complex<Scalar>& p, Scalar tol = Tolerances<Scalar>::imag_axis) {
  using std::abs;
  if (abs(p.real()) <= tol * abs(p)) return Region::imaginary_axis;
  return p.real() < Scalar(0) ? Region::stable : Region::anti_stable;
}

/// Human-readable name of a Region.
inline const char* to_string(Region r) {
  switch (r) {
    case Region::stable: return "stable";
    case Region::anti_stable: return "anti-stable";
    case Region::imaginary_axis: return "imaginary-axis";
  }
  return "?";
}

/// One term ρ / (s − p)^power.
template <class Scalar = double>
struct PartialFractionTerm {
  std::complex<Scalar> pole;      ///< p
  int power = 1;                  ///< j ≥ 1
  std::complex<Scalar> residue;   ///< ρ
};

/// Options of partial_fractions, defaults beside each.
template <class Scalar = double>
struct PartialFractionsSettings {
  /// Roots closer than merge_tol·|p| are always one pole of higher
  /// multiplicity (default Tolerances::root_merge = 1e-7 for double).
  Scalar merge_tol = Tolerances<Scalar>::root_merge;
  /// Roots of den within multiple_search_tol·|p| of each other (a k-fold root
  /// computed from rounded coefficients spreads by about (κ·eps)^(1/k)) are
  /// merged when their refined center is a numerical k-fold root of den:
  /// den^(j)(c) at rounding level for j < k. 0 disables (default 1e-2).
  Scalar multiple_search_tol = Scalar(1e-2);
  /// Largest multiplicity accepted; above it NotApplicable is thrown (default 4).
  int max_multiplicity = 4;
};

/// The expansion num/den = direct(s) + Σ terms.
/// Invariant: terms of one pole are consecutive with powers 1..m; a non-real
/// pole's conjugate carries exactly conjugate residues.
template <class Scalar = double>
struct PartialFractions {
  using Complex = std::complex<Scalar>;
  using Term = PartialFractionTerm<Scalar>;

  Polynomial<Scalar> direct;  ///< P(s), the polynomial part (0 for strictly proper)
  std::vector<Term> terms;    ///< the pole terms

  /// P(s) + Σ ρ/(s−p)^j at complex s (reconstruction).
  Complex evaluate(const Complex& s) const {
    Complex v = direct(s);
    for (const Term& t : terms) v += t.residue / std::pow(s - t.pole, t.power);
    return v;
  }

  /// Terms grouped by Region (with tolerance tol, see region_of).
  struct Split {
    std::vector<Term> stable, anti_stable, imaginary_axis;
  };

  /// The terms split into stable / anti-stable / imaginary-axis groups.
  Split split(Scalar tol = Tolerances<Scalar>::imag_axis) const {
    Split out;
    for (const Term& t : terms) {
      switch (region_of(t.pole, tol)) {
        case Region::stable: out.stable.push_back(t); break;
        case Region::anti_stable: out.anti_stable.push_back(t); break;
        case Region::imaginary_axis: out.imaginary_axis.push_back(t); break;
      }
    }
    return out;
  }
};

namespace detail {

/// Coefficients of p(a + t) in powers of t, up to t^(order-1) (repeated
/// synthetic division at a).
template <class Scalar>
CVector<Scalar> taylor_at(const Polynomial<Scalar>& p, const std::complex<Scalar>& a, int order) {
  const int n = p.degree();
  CVector<Scalar> c = p.coefficients().template cast<std::complex<Scalar>>();
  CVector<Scalar> out = CVector<Scalar>::Zero(order);
  for (int k = 0; k < order && k <= n; ++k) {
    // Synthetic division of c (degree n-k) by (t - a): remainder is the value.
    for (int i = n - 1; i >= k; --i) c(i) += a * c(i + 1);
    out(k) = c(k);
  }
  return out;
}

/// Expansion given the distinct poles with multiplicities; `lead` is the
/// leading coefficient of den = lead · Π (s − p_k)^{m_k}.
template <class Scalar>
PartialFractions<Scalar> expand_clusters(const Polynomial<Scalar>& num,
                                         const Polynomial<Scalar>& den,
                                         const CVector<Scalar>& centers,
                                         const std::vector<int>& mult) {
  using C = std::complex<Scalar>;
  PartialFractions<Scalar> pf;
  auto dm = num.divmod(den);
  pf.direct = dm.quotient;
  const Polynomial<Scalar>& r = dm.remainder;
  if (r.is_zero()) return pf;  // num is a multiple of den: no pole terms
  const Scalar lead = den.leading();
  const Eigen::Index K = centers.size();
  for (Eigen::Index k = 0; k < K; ++k) {
    const int m = mult[k];
    const C p = centers(k);
    // h(p + t) = r(p + t) / (lead · Π_{j≠k} (p − p_j + t)^{m_j}), to order m-1.
    CVector<Scalar> h = taylor_at(r, p, m) / C(lead);
    for (Eigen::Index j = 0; j < K; ++j) {
      if (j == k) continue;
      const C a = p - centers(j);
      const int mj = mult[j];
      // 1/(a + t)^mj = a^-mj Σ_l (-1)^l binom(mj+l-1, l) (t/a)^l
      CVector<Scalar> f(m);
      C coef = C(1) / std::pow(a, mj);
      for (int l = 0; l < m; ++l) {
        f(l) = coef;
        coef *= -C(Scalar(mj + l)) / (C(Scalar(l + 1)) * a);
      }
      CVector<Scalar> g = CVector<Scalar>::Zero(m);
      for (int u = 0; u < m; ++u)
        for (int v = 0; u + v < m; ++v) g(u + v) += h(u) * f(v);
      h = g;
    }
    for (int power = 1; power <= m; ++power) {
      C rho = h(m - power);
      if (p.imag() == Scalar(0)) rho = C(rho.real(), 0);  // real pole: real residue
      pf.terms.push_back({p, power, rho});
    }
  }
  // Exact conjugate symmetry: a pole with Im < 0 takes the conjugate residues
  // of its partner (found among the Im > 0 poles).
  for (std::size_t i = 0; i < pf.terms.size(); ++i) {
    auto& t = pf.terms[i];
    if (t.pole.imag() >= Scalar(0)) continue;
    std::size_t best = pf.terms.size();
    Scalar bd = 0;
    for (std::size_t j = 0; j < pf.terms.size(); ++j) {
      const auto& u = pf.terms[j];
      if (u.pole.imag() <= Scalar(0) || u.power != t.power) continue;
      const Scalar d = std::abs(u.pole - std::conj(t.pole));
      if (best == pf.terms.size() || d < bd) {
        best = j;
        bd = d;
      }
    }
    if (best != pf.terms.size() &&
        bd <= Scalar(64) * Tolerances<Scalar>::eps * std::abs(t.pole)) {
      t.pole = std::conj(pf.terms[best].pole);
      t.residue = std::conj(pf.terms[best].residue);
    }
  }
  return pf;
}

/// Groups points closer than tol·|z| (single linkage); each point carries a
/// multiplicity. Returns the weighted-mean centers (snapped to real when
/// |Im| ≤ Tolerances::real_root·|c|), total multiplicities and, per point, the
/// index of its group.
template <class Scalar>
std::vector<int> cluster_roots(const CVector<Scalar>& roots, const std::vector<int>& weight,
                               Scalar tol, CVector<Scalar>& centers, std::vector<int>& mult) {
  using std::abs;
  const Eigen::Index n = roots.size();
  std::vector<int> label(static_cast<std::size_t>(n), -1);
  int nl = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (label[i] >= 0) continue;
    label[i] = nl;
    std::vector<Eigen::Index> stack{i};
    while (!stack.empty()) {
      const Eigen::Index a = stack.back();
      stack.pop_back();
      for (Eigen::Index j = 0; j < n; ++j) {
        if (label[j] >= 0) continue;
        const Scalar d = abs(roots(a) - roots(j));
        if (d == Scalar(0) || d <= tol * std::max(abs(roots(a)), abs(roots(j)))) {
          label[j] = nl;
          stack.push_back(j);
        }
      }
    }
    ++nl;
  }
  centers = CVector<Scalar>::Zero(nl);
  mult.assign(static_cast<std::size_t>(nl), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    centers(label[i]) += Scalar(weight[i]) * roots(i);
    mult[label[i]] += weight[i];
  }
  for (int k = 0; k < nl; ++k) {
    centers(k) /= Scalar(mult[k]);
    if (abs(centers(k).imag()) <= Tolerances<Scalar>::real_root * abs(centers(k)))
      centers(k) = std::complex<Scalar>(centers(k).real(), 0);
  }
  return label;
}

/// Newton steps on f from z (kept only while |f| decreases; real z stays
/// real), evaluated in a wider type (long double for double) so that the
/// refined center of a multiple root is limited by the coefficients only.
template <class Scalar>
std::complex<Scalar> newton_refine(const Polynomial<Scalar>& f, std::complex<Scalar> z0,
                                   int steps = 8) {
  using W = std::conditional_t<std::is_same_v<Scalar, float>, double, long double>;
  using CW = std::complex<W>;
  using std::abs;
  auto eval = [](const Polynomial<Scalar>& p, CW s) {
    CW v = W(p.leading());
    for (int i = p.degree() - 1; i >= 0; --i) v = v * s + W(p[i]);
    return v;
  };
  const Polynomial<Scalar> df = f.derivative();
  const bool real = z0.imag() == Scalar(0);
  CW z(W(z0.real()), W(z0.imag()));
  W fz = abs(eval(f, z));
  for (int it = 0; it < steps && fz > W(0); ++it) {
    const CW d = eval(df, z);
    if (d == CW(0)) break;
    CW zn = z - eval(f, z) / d;
    if (real) zn = CW(zn.real(), 0);
    const W fn = abs(eval(f, zn));
    if (!(fn < fz)) break;
    z = zn;
    fz = fn;
  }
  return std::complex<Scalar>(Scalar(z.real()), Scalar(z.imag()));
}

/// Makes the centers with Im < 0 the exact conjugates of their partners.
template <class Scalar>
void symmetrize(CVector<Scalar>& centers, const std::vector<int>& mult) {
  using std::abs;
  for (Eigen::Index k = 0; k < centers.size(); ++k) {
    if (centers(k).imag() >= Scalar(0)) continue;
    Eigen::Index best = -1;
    Scalar bd = 0;
    for (Eigen::Index j = 0; j < centers.size(); ++j) {
      if (centers(j).imag() <= Scalar(0) || mult[j] != mult[k]) continue;
      const Scalar d = abs(centers(j) - std::conj(centers(k)));
      if (best < 0 || d < bd) {
        best = j;
        bd = d;
      }
    }
    if (best >= 0) centers(k) = std::conj(centers(best));
  }
}

/// True if c is a numerical m-fold root of p: |p^(j)(c)| within
/// gamma·eps·Σ|p^(j)_i||c|^i (what rounding of p's coefficients and of the
/// evaluation can produce at an exact m-fold root) for j = 0..m−1.
template <class Scalar>
bool is_numerical_multiple_root(const Polynomial<Scalar>& p, const std::complex<Scalar>& c, int m,
                                Scalar gamma) {
  using std::abs;
  Polynomial<Scalar> d = p;
  for (int j = 0; j < m; ++j) {
    Scalar absval = 0, r = 1;
    for (int i = 0; i <= d.degree(); ++i, r *= abs(c)) absval += abs(d[i]) * r;
    if (abs(d(c)) > gamma * Tolerances<Scalar>::eps * absval) return false;
    d = d.derivative();
  }
  return true;
}

/// Poles of den with multiplicities: roots merged below settings.merge_tol,
/// each merged center refined by Newton on den^(m−1) (a simple root of it),
/// then groups within settings.multiple_search_tol accepted as one m-fold pole
/// when is_numerical_multiple_root holds at their refined center.
template <class Scalar>
void poles_with_multiplicity(const Polynomial<Scalar>& den, const CVector<Scalar>& roots,
                             const PartialFractionsSettings<Scalar>& settings,
                             CVector<Scalar>& centers, std::vector<int>& mult) {
  cluster_roots(roots, std::vector<int>(static_cast<std::size_t>(roots.size()), 1),
                settings.merge_tol, centers, mult);
  for (Eigen::Index k = 0; k < centers.size(); ++k)
    if (mult[k] >= 2) centers(k) = newton_refine(den.derivative(mult[k] - 1), centers(k));
  symmetrize(centers, mult);
  if (!(settings.multiple_search_tol > settings.merge_tol)) return;
  CVector<Scalar> coarse;
  std::vector<int> cmult;
  const std::vector<int> label =
      cluster_roots(centers, mult, settings.multiple_search_tol, coarse, cmult);
  const Scalar gamma = Scalar(100) * Scalar(den.degree() + 1);
  CVector<Scalar> out_c(centers.size());
  std::vector<int> out_m;
  Eigen::Index no = 0;
  for (Eigen::Index g = 0; g < coarse.size(); ++g) {
    int members = 0;
    for (int l : label) members += (l == int(g));
    bool merged = false;
    if (members > 1) {
      const std::complex<Scalar> c = newton_refine(den.derivative(cmult[g] - 1), coarse(g));
      if (is_numerical_multiple_root(den, c, cmult[g], gamma)) {
        out_c(no++) = c;
        out_m.push_back(cmult[g]);
        merged = true;
      }
    }
    if (!merged)
      for (Eigen::Index k = 0; k < centers.size(); ++k)
        if (label[k] == int(g)) {
          out_c(no++) = centers(k);
          out_m.push_back(mult[k]);
        }
  }
  centers = out_c.head(no);
  mult = out_m;
  symmetrize(centers, mult);
}

template <class Scalar>
void check_multiplicities(const CVector<Scalar>& centers, const std::vector<int>& mult,
                          const PartialFractionsSettings<Scalar>& settings) {
  for (Eigen::Index k = 0; k < centers.size(); ++k)
    flexinv::detail::require<NotApplicable>(
        mult[k] <= settings.max_multiplicity, "partial_fractions: pole ", centers(k),
        " has multiplicity ", mult[k], ", above max_multiplicity = ", settings.max_multiplicity,
        "; raise PartialFractionsSettings::max_multiplicity if this is intended");
}

}  // namespace detail

/// Expansion of num/den (proper or improper). The poles are the roots of den
/// (Polynomial::roots), grouped into multiple poles by settings.merge_tol.
/// Throws InvalidArgument if den is zero, NotApplicable for a multiplicity
/// above settings.max_multiplicity.
template <class Scalar>
PartialFractions<Scalar> partial_fractions(const Polynomial<Scalar>& num,
                                           const Polynomial<Scalar>& den,
                                           const PartialFractionsSettings<Scalar>& settings = {}) {
  flexinv::detail::require(!den.is_zero(),
                           "partial_fractions: den is the zero polynomial; give a nonzero one");
  flexinv::detail::require_positive("partial_fractions: settings.merge_tol", settings.merge_tol);
  CVector<Scalar> centers;
  std::vector<int> mult;
  detail::poles_with_multiplicity(den, den.roots(), settings, centers, mult);
  detail::check_multiplicities(centers, mult, settings);
  return detail::expand_clusters(num, den, centers, mult);
}

/// Expansion of num / (leading · Π (s − poles_i)) with the poles given
/// explicitly (repeat a pole to give its multiplicity; exactly equal entries
/// always merge). Non-real poles must come in conjugate pairs.
template <class Scalar>
PartialFractions<Scalar> partial_fractions(const Polynomial<Scalar>& num,
                                           const CVector<Scalar>& poles, Scalar leading,
                                           const PartialFractionsSettings<Scalar>& settings = {}) {
  const Polynomial<Scalar> den = Polynomial<Scalar>::from_roots(poles, leading);
  CVector<Scalar> centers;
  std::vector<int> mult;
  detail::cluster_roots(poles, std::vector<int>(static_cast<std::size_t>(poles.size()), 1),
                        settings.merge_tol, centers, mult);
  detail::check_multiplicities(centers, mult, settings);
  return detail::expand_clusters(num, den, centers, mult);
}

/// Expansion of a transfer function G = num/den.
template <class Scalar>
PartialFractions<Scalar> partial_fractions(const TransferFunction<Scalar>& g,
                                           const PartialFractionsSettings<Scalar>& settings = {}) {
  return partial_fractions(g.num(), g.den(), settings);
}

}  // namespace flexinv::lti
