#pragma once
/// \file lti/polynomial.hpp
/// Real polynomials in s with coefficients in ascending powers: evaluation
/// (Horner, real and complex), derivative, arithmetic, division with remainder,
/// construction from roots and roots (balanced companion-matrix eigenvalues,
/// then Newton polishing on the original polynomial).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/balance.hpp"
// Parsed before flexinv::lti::detail opens below: state_space.hpp names
// flexinv::detail helpers as plain `detail::` from inside flexinv::lti.
#include "flexinv/lti/state_space.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <utility>
#include <vector>

namespace flexinv::lti {

namespace detail {

/// Sorts complex numbers by real part, then imaginary part (deterministic order).
template <class Scalar>
void sort_complex(CVector<Scalar>& z) {
  std::sort(z.data(), z.data() + z.size(), [](const auto& a, const auto& b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return a.imag() < b.imag();
  });
}

}  // namespace detail

/// A real polynomial p(s) = Σ c[i] sⁱ, coefficients in ASCENDING powers.
/// Invariant: at least one coefficient, all finite, no exactly-zero leading
/// coefficient unless p is the zero polynomial (stored as the single entry 0).
template <class Scalar = double>
class Polynomial {
 public:
  using Complex = std::complex<Scalar>;

  /// The zero polynomial.
  Polynomial() : c_(Vector<Scalar>::Zero(1)) {}

  /// From coefficients in ascending powers (c[i] multiplies sⁱ). Throws
  /// InvalidArgument on an empty vector or a non-finite entry. Exactly-zero
  /// leading coefficients are trimmed.
  explicit Polynomial(Vector<Scalar> ascending) : c_(std::move(ascending)) {
    flexinv::detail::require(c_.size() > 0,
                             "Polynomial: coefficients must not be empty (got size 0); "
                             "use Polynomial() for the zero polynomial");
    flexinv::detail::require_all_finite("Polynomial: coefficients", c_);
    trim_exact();
  }

  /// From coefficients in ascending powers given as a list {c0, c1, ...}.
  Polynomial(std::initializer_list<Scalar> ascending)
      : Polynomial(Vector<Scalar>(Eigen::Map<const Vector<Scalar>>(
            ascending.begin(), static_cast<Eigen::Index>(ascending.size())))) {}

  /// From coefficients in DESCENDING powers (MATLAB order, as papers print them).
  static Polynomial from_descending(const Vector<Scalar>& descending) {
    return Polynomial(Vector<Scalar>(descending.reverse()));
  }

  /// The constant polynomial c.
  static Polynomial constant(Scalar c) { return Polynomial(Vector<Scalar>::Constant(1, c)); }

  /// The monomial a sᵏ.
  static Polynomial monomial(int k, Scalar a = Scalar(1)) {
    flexinv::detail::require(k >= 0 && k <= 1000000, "Polynomial::monomial: power k must be in [0, 1e6] (got ", k,
                             "); a higher degree is not a model of anything flexinv handles");
    Vector<Scalar> c = Vector<Scalar>::Zero(k + 1);
    c(k) = a;
    return Polynomial(std::move(c));
  }

  /// leading · Π (s − rᵢ). Non-real roots must come in conjugate pairs (matched
  /// within a relative tolerance `pair_tol`); roots whose imaginary part is
  /// below Tolerances::real_root relative to their modulus count as real.
  /// Throws InvalidArgument for an unpaired non-real root or non-finite input.
  static Polynomial from_roots(const CVector<Scalar>& roots, Scalar leading = Scalar(1),
                               Scalar pair_tol = Tolerances<Scalar>::root_merge) {
    using std::abs;
    flexinv::detail::require_all_finite("Polynomial::from_roots: roots", roots);
    flexinv::detail::require_finite("Polynomial::from_roots: leading", leading);
    flexinv::detail::require(leading != Scalar(0),
                             "Polynomial::from_roots: leading must be nonzero (got 0)");
    const Eigen::Index n = roots.size();
    std::vector<bool> used(static_cast<std::size_t>(n), false);
    Polynomial p = constant(leading);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (used[i]) continue;
      const Complex z = roots(i);
      used[i] = true;
      if (abs(z.imag()) <= Tolerances<Scalar>::real_root * abs(z)) {
        p = p * Polynomial({-z.real(), Scalar(1)});
        continue;
      }
      // Find the closest unused partner to conj(z).
      Eigen::Index best = -1;
      Scalar best_d = 0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (used[j]) continue;
        const Scalar dist = abs(roots(j) - std::conj(z));
        if (best < 0 || dist < best_d) {
          best = j;
          best_d = dist;
        }
      }
      flexinv::detail::require(
          best >= 0 && best_d <= pair_tol * abs(z), "Polynomial::from_roots: root ", z,
          " (index ", i, ") has no complex-conjugate partner (closest distance ",
          best < 0 ? Scalar(-1) : best_d,
          "); a real polynomial needs non-real roots in conjugate pairs");
      used[best] = true;
      const Complex w = (z + std::conj(roots(best))) / Scalar(2);
      p = p * Polynomial({std::norm(w), Scalar(-2) * w.real(), Scalar(1)});
    }
    return p;
  }

  /// Degree (0 for constants, including the zero polynomial).
  int degree() const { return static_cast<int>(c_.size()) - 1; }
  /// Coefficients in ascending powers.
  const Vector<Scalar>& coefficients() const { return c_; }
  /// Coefficients in descending powers (MATLAB order).
  Vector<Scalar> descending() const { return c_.reverse(); }
  /// Coefficient of sⁱ (0 beyond the degree).
  Scalar operator[](int i) const { return (i >= 0 && i <= degree()) ? c_(i) : Scalar(0); }
  /// Leading coefficient c[degree()].
  Scalar leading() const { return c_(c_.size() - 1); }
  /// True for the zero polynomial.
  bool is_zero() const { return c_.size() == 1 && c_(0) == Scalar(0); }

  /// p(s) at real s (Horner).
  Scalar operator()(Scalar s) const {
    Scalar v = c_(c_.size() - 1);
    for (Eigen::Index i = c_.size() - 2; i >= 0; --i) v = v * s + c_(i);
    return v;
  }
  /// p(s) at complex s (Horner).
  Complex operator()(const Complex& s) const {
    Complex v = c_(c_.size() - 1);
    for (Eigen::Index i = c_.size() - 2; i >= 0; --i) v = v * s + c_(i);
    return v;
  }

  /// The k-th derivative.
  Polynomial derivative(int k = 1) const {
    flexinv::detail::require(k >= 0, "Polynomial::derivative: k must be >= 0 (got ", k, ")");
    if (k > degree()) return Polynomial();
    Vector<Scalar> d(c_.size() - k);
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      Scalar f = 1;
      for (int j = 0; j < k; ++j) f *= Scalar(i + k - j);
      d(i) = c_(i + k) * f;
    }
    return Polynomial(std::move(d));
  }

  /// Leading coefficient made 1; throws for the zero polynomial.
  Polynomial monic() const {
    flexinv::detail::require(!is_zero(), "Polynomial::monic: the zero polynomial has no monic form");
    return Polynomial(Vector<Scalar>(c_ / leading()));
  }

  /// Copy with leading coefficients of relative size (|cᵢ| ρⁱ against the
  /// largest |cⱼ| ρʲ) at most `rel_tol` removed; ρ > 0 is the scale of s.
  Polynomial trimmed(Scalar rel_tol, Scalar rho = Scalar(1)) const {
    using std::abs;
    using std::pow;
    Scalar mx = 0;
    for (Eigen::Index i = 0; i < c_.size(); ++i) mx = std::max(mx, abs(c_(i)) * pow(rho, Scalar(i)));
    Eigen::Index n = c_.size();
    while (n > 1 && abs(c_(n - 1)) * pow(rho, Scalar(n - 1)) <= rel_tol * mx) --n;
    return Polynomial(Vector<Scalar>(c_.head(n)));
  }

  friend Polynomial operator+(const Polynomial& a, const Polynomial& b) {
    Vector<Scalar> c = Vector<Scalar>::Zero(std::max(a.c_.size(), b.c_.size()));
    c.head(a.c_.size()) += a.c_;
    c.head(b.c_.size()) += b.c_;
    return Polynomial(std::move(c));
  }
  friend Polynomial operator-(const Polynomial& a) { return Polynomial(Vector<Scalar>(-a.c_)); }
  friend Polynomial operator-(const Polynomial& a, const Polynomial& b) { return a + (-b); }
  friend Polynomial operator*(const Polynomial& a, const Polynomial& b) {
    Vector<Scalar> c = Vector<Scalar>::Zero(a.c_.size() + b.c_.size() - 1);
    for (Eigen::Index i = 0; i < a.c_.size(); ++i)
      for (Eigen::Index j = 0; j < b.c_.size(); ++j) c(i + j) += a.c_(i) * b.c_(j);
    return Polynomial(std::move(c));
  }
  friend Polynomial operator*(Scalar k, const Polynomial& a) {
    return Polynomial(Vector<Scalar>(k * a.c_));
  }
  friend Polynomial operator*(const Polynomial& a, Scalar k) { return k * a; }

  /// Quotient and remainder of a division.
  struct DivMod {
    Polynomial quotient;   ///< q with p = q·d + r
    Polynomial remainder;  ///< r with degree(r) < degree(d) (or r = 0)
  };

  /// Long division p = q·d + r. Throws InvalidArgument if d is the zero polynomial.
  DivMod divmod(const Polynomial& d) const {
    flexinv::detail::require(!d.is_zero(),
                             "Polynomial::divmod: divisor is the zero polynomial; cannot divide");
    const int n = degree(), m = d.degree();
    if (n < m) return {Polynomial(), *this};
    Vector<Scalar> r = c_;
    Vector<Scalar> q = Vector<Scalar>::Zero(n - m + 1);
    for (int k = n - m; k >= 0; --k) {
      q(k) = r(k + m) / d.leading();
      for (int j = 0; j <= m; ++j) r(k + j) -= q(k) * d.c_(j);
      r(k + m) = 0;  // exactly cancelled by construction
    }
    Vector<Scalar> rem = (m == 0) ? Vector<Scalar>::Zero(1) : Vector<Scalar>(r.head(m));
    return {Polynomial(std::move(q)), Polynomial(std::move(rem))};
  }

  /// The degree() roots, in order of real part then imaginary part.
  /// Exact zero roots are split off first (zero low-order coefficients), the
  /// rest are eigenvalues of the balanced companion matrix, each polished by
  /// Newton steps on the original polynomial (a step is kept only if it
  /// reduces |p|). Roots with |Im| ≤ Tolerances::real_root·|z| get Im = 0;
  /// non-real roots come in exactly conjugate pairs.
  /// Throws InvalidArgument for the zero polynomial.
  CVector<Scalar> roots(int newton_steps = 3) const {
    using std::abs;
    flexinv::detail::require(!is_zero(),
                             "Polynomial::roots: the zero polynomial has no finite root set");
    const int n = degree();
    CVector<Scalar> out(n);
    int nz = 0;
    while (nz < n && c_(nz) == Scalar(0)) ++nz;
    for (int i = 0; i < nz; ++i) out(i) = Complex(0);
    const int m = n - nz;  // degree of the deflated polynomial
    if (m == 0) return out;
    const Vector<Scalar> q = c_.segment(nz, m + 1) / c_(n);
    for (int i = 0; i < m; ++i)
      flexinv::detail::require(std::isfinite(q(i)), "Polynomial::roots: coefficient ", nz + i, " / leading coefficient ",
                               c_(n), " is not finite; drop a leading coefficient at rounding level (trimmed())");
    Matrix<Scalar> comp = Matrix<Scalar>::Zero(m, m);
    // Companion with the coefficients in the last column: eigenvalues = roots.
    for (int i = 1; i < m; ++i) comp(i, i - 1) = 1;
    for (int i = 0; i < m; ++i) comp(i, m - 1) = -q(i);
    balance(comp);
    Eigen::EigenSolver<Matrix<Scalar>> es(comp, false);
    flexinv::detail::require<SolverError>(es.info() == Eigen::Success,
                                          "Polynomial::roots: companion eigenvalue iteration "
                                          "did not converge (degree ",
                                          m, ")");
    // Eigen returns a conjugate pair consecutively, positive imaginary part
    // first: polish that one, its partner is made its exact conjugate.
    CVector<Scalar> ev = es.eigenvalues();
    for (int i = 0; i < m; ++i) {
      const bool pair = ev(i).imag() > Scalar(0) && i + 1 < m;
      ev(i) = polish(ev(i), newton_steps);
      if (pair) {
        ev(i + 1) = std::conj(ev(i));
        ++i;
      }
    }
    out.tail(m) = ev;
    detail::sort_complex(out);
    return out;
  }

 private:
  // Newton steps on p from z, each kept only if it reduces |p(z)|; a real z
  // stays real; |Im| below Tolerances::real_root·|z| is set to 0.
  Complex polish(Complex z, int steps) const {
    using std::abs;
    auto snap = [](Complex w) {
      return abs(w.imag()) <= Tolerances<Scalar>::real_root * abs(w) ? Complex(w.real(), 0) : w;
    };
    z = snap(z);
    const Polynomial dp = derivative();
    Scalar pz = abs((*this)(z));
    for (int k = 0; k < steps && pz > Scalar(0); ++k) {
      const Complex d = dp(z);
      if (d == Complex(0)) break;
      Complex zn = z - (*this)(z) / d;
      if (z.imag() == Scalar(0)) zn = Complex(zn.real(), 0);
      const Scalar pn = abs((*this)(zn));
      if (!(pn < pz)) break;
      z = zn;
      pz = pn;
    }
    return snap(z);
  }

  void trim_exact() {
    Eigen::Index n = c_.size();
    while (n > 1 && c_(n - 1) == Scalar(0)) --n;
    if (n != c_.size()) c_.conservativeResize(n);
  }

  Vector<Scalar> c_;
};

}  // namespace flexinv::lti
