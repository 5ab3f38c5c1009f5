#pragma once
/// \file lti/partial_fractions.hpp
/// Partial-fraction expansion of a proper or improper real rational function
///   num(s)/den(s) = P(s) + Σ_k Σ_{j=1..m_k} ρ_{k,j} / (s − p_k)^j,
/// with repeated poles (multiplicity m_k) handled by the Taylor-coefficient
/// (derivative) formula ρ_{k,j} = [ (s−p_k)^{m_k} num/den ]^{(m_k−j)}(p_k) / (m_k−j)!,
/// and the split of the terms into stable / anti-stable / imaginary-axis
/// groups (the decomposition behind exact stable inversion, DESIGN.md).

#include "flexinv/lti/transfer_function.hpp"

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
  /// Roots of den closer than merge_tol·|p| are one pole of higher multiplicity
  /// (default Tolerances::root_merge = 1e-7 for double; a k-fold root computed
  /// from coefficients spreads by about eps^(1/k): for k ≥ 3 pass the poles
  /// explicitly or raise this).
  Scalar merge_tol = Tolerances<Scalar>::root_merge;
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
    for (int power = 1; power <= m; ++power) pf.terms.push_back({p, power, h(m - power)});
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

/// Groups roots closer than tol·|z| (single linkage); returns centers (means,
/// snapped to real when |Im| ≤ Tolerances::real_root·|c|) and multiplicities.
template <class Scalar>
void cluster_roots(const CVector<Scalar>& roots, Scalar tol, CVector<Scalar>& centers,
                   std::vector<int>& mult) {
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
    centers(label[i]) += roots(i);
    ++mult[label[i]];
  }
  for (int k = 0; k < nl; ++k) {
    centers(k) /= Scalar(mult[k]);
    if (abs(centers(k).imag()) <= Tolerances<Scalar>::real_root * abs(centers(k)))
      centers(k) = std::complex<Scalar>(centers(k).real(), 0);
  }
}

/// Refines the center c of each m-fold cluster (m ≥ 2) by Newton steps on
/// den^(m−1), of which c is a simple root: the companion eigenvalues of an
/// m-fold root spread by about eps^(1/m), and their mean is not exact.
/// A step is kept only if it reduces |den^(m−1)|; conjugate pairs stay exact.
template <class Scalar>
void refine_multiple(const Polynomial<Scalar>& den, CVector<Scalar>& centers,
                     const std::vector<int>& mult) {
  using std::abs;
  using C = std::complex<Scalar>;
  for (Eigen::Index k = 0; k < centers.size(); ++k) {
    const int m = mult[k];
    if (m < 2 || centers(k).imag() < Scalar(0)) continue;
    const Polynomial<Scalar> f = den.derivative(m - 1), df = den.derivative(m);
    C z = centers(k);
    const bool real = z.imag() == Scalar(0);
    Scalar fz = abs(f(z));
    for (int it = 0; it < 8 && fz > Scalar(0); ++it) {
      const C d = df(z);
      if (d == C(0)) break;
      C zn = z - f(z) / d;
      if (real) zn = C(zn.real(), 0);
      const Scalar fn = abs(f(zn));
      if (!(fn < fz)) break;
      z = zn;
      fz = fn;
    }
    const C old = centers(k);
    centers(k) = z;
    if (!real)  // the conjugate cluster takes the conjugate center
      for (Eigen::Index j = 0; j < centers.size(); ++j)
        if (j != k && mult[j] == m && abs(centers(j) - std::conj(old)) <=
                                          Tolerances<Scalar>::root_merge * abs(old) * Scalar(10))
          centers(j) = std::conj(z);
  }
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
  detail::cluster_roots(den.roots(), settings.merge_tol, centers, mult);
  detail::check_multiplicities(centers, mult, settings);
  detail::refine_multiple(den, centers, mult);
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
  detail::cluster_roots(poles, settings.merge_tol, centers, mult);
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
