// Tests of lti::partial_fractions: the expansion is checked by reconstruction
// against direct evaluation of num(s)/den(s) at random complex points, and
// against hand-derived closed forms.
#include <catch2/catch.hpp>

#include "flexinv/lti/partial_fractions.hpp"
#include "support/random.hpp"

#include <cmath>

using flexinv::CVector;
using flexinv::Vector;
using flexinv::lti::PartialFractionsSettings;
using flexinv::lti::Polynomial;
using flexinv::lti::Region;
using flexinv::lti::TransferFunction;
using flexinv::lti::partial_fractions;
using C = std::complex<double>;
namespace ft = flexinv::testing;

namespace {

// num(s)/den(s) by Horner in long double: the function the given (rounded)
// coefficients define, to well below double rounding.
C reference(const Polynomial<double>& num, const Polynomial<double>& den, C s) {
  using L = std::complex<long double>;
  auto horner = [&](const Polynomial<double>& p) {
    L v = static_cast<long double>(p.leading());
    for (int i = p.degree() - 1; i >= 0; --i) v = v * L(s) + static_cast<long double>(p[i]);
    return v;
  };
  const L r = horner(num) / horner(den);
  return C(double(r.real()), double(r.imag()));
}

// Poles at least `d` apart (the expansion's accuracy is that of the roots).
bool separated(const CVector<double>& p, double d) {
  for (Eigen::Index i = 0; i < p.size(); ++i)
    for (Eigen::Index j = i + 1; j < p.size(); ++j)
      if (p(i) != p(j) && std::abs(p(i) - p(j)) < d) return false;
  return true;
}

// Largest reconstruction error over random complex points, relative to the
// scale of the sum, |P(s)| + Σ|ρ/(s−p)^j| (≥ |G(s)|): near a zero of G the
// terms cancel and no expansion can do better than eps times that scale.
// `relative_to_g` measures against |G(s)| itself instead.
template <class PF>
double reconstruction_error(const PF& pf, const Polynomial<double>& num,
                            const Polynomial<double>& den, ft::Rng& rng, double radius,
                            int points = 50, bool relative_to_g = false) {
  double worst = 0;
  for (int i = 0; i < points; ++i) {
    const C s(ft::uniform(rng, -radius, radius), ft::uniform(rng, -radius, radius));
    const C ref = reference(num, den, s);
    double scale = std::abs(pf.direct(s));
    for (const auto& t : pf.terms) scale += std::abs(t.residue / std::pow(s - t.pole, t.power));
    if (relative_to_g) scale = std::abs(ref);
    worst = std::max(worst, std::abs(pf.evaluate(s) - ref) / scale);
  }
  return worst;
}

C random_c(ft::Rng& rng, double r) { return C(ft::uniform(rng, -r, r), ft::uniform(rng, 0.3, r)); }

Polynomial<double> random_poly(ft::Rng& rng, int n) {
  Vector<double> c(n + 1);
  for (int i = 0; i <= n; ++i) c(i) = ft::uniform(rng, -2, 2);
  c(n) = 1 + ft::uniform(rng, 0, 1);
  return Polynomial<double>(c);
}

}  // namespace

TEST_CASE("closed forms with simple and repeated poles", "[partial_fractions]") {
  // 1/(s (s+1)) = 1/s - 1/(s+1)
  auto pf = partial_fractions(Polynomial<double>({1.0}), Polynomial<double>({0.0, 1.0, 1.0}));
  REQUIRE(pf.terms.size() == 2);
  CHECK(pf.direct.is_zero());
  for (const auto& t : pf.terms) {
    CHECK(t.power == 1);
    if (t.pole == C(0)) CHECK(std::abs(t.residue - 1.0) < 1e-15);
    else CHECK(std::abs(t.residue + 1.0) < 1e-15);
  }
  // 1/((s+1)^2 (s+2)) = 1/(s+2) - 1/(s+1) + 1/(s+1)^2, den from coefficients
  const Polynomial<double> den = Polynomial<double>({1.0, 1.0}) * Polynomial<double>({1.0, 1.0}) *
                                 Polynomial<double>({2.0, 1.0});
  pf = partial_fractions(Polynomial<double>({1.0}), den);
  REQUIRE(pf.terms.size() == 3);
  for (const auto& t : pf.terms) {
    CAPTURE(t.pole, t.power, t.residue);
    if (std::abs(t.pole + 2.0) < 1e-6) {
      CHECK(std::abs(t.residue - 1.0) < 1e-12);
    } else if (t.power == 1) {
      CHECK(std::abs(t.residue + 1.0) < 1e-12);
    } else {
      CHECK(t.power == 2);
      CHECK(std::abs(t.residue - 1.0) < 1e-12);
    }
  }
  // Improper: (s^3 + 2)/(s + 1) = s^2 - s + 1 + 1/(s + 1)
  pf = partial_fractions(Polynomial<double>({2.0, 0.0, 0.0, 1.0}), Polynomial<double>({1.0, 1.0}));
  REQUIRE(pf.terms.size() == 1);
  CHECK(pf.direct.degree() == 2);
  CHECK((pf.direct.coefficients() - Vector<double>::Constant(3, 1.0).cwiseProduct(
                                        (Vector<double>(3) << 1, -1, 1).finished()))
            .norm() < 1e-15);
  CHECK(std::abs(pf.terms[0].residue - 1.0) < 1e-15);
}

TEST_CASE("reconstruction to 1e-12: random simple poles, proper and improper", "[partial_fractions]") {
  const auto seed = ft::seed(101);
  CAPTURE(seed);
  ft::Rng rng(seed);
  const int count = ft::count(20);
  for (int trial = 0; trial < count; ++trial) {
    const int npairs = 1 + trial % 3, nreal = 1 + trial % 2;
    CVector<double> p(2 * npairs + nreal);
    for (int k = 0; k < npairs; ++k) {
      p(2 * k) = random_c(rng, 4);
      p(2 * k + 1) = std::conj(p(2 * k));
    }
    for (int k = 0; k < nreal; ++k) p(2 * npairs + k) = C(ft::uniform(rng, -4, 4), 0);
    if (!separated(p, 0.5)) continue;
    const auto den = Polynomial<double>::from_roots(p, ft::uniform(rng, 0.5, 2));
    const int degnum = int(p.size()) - 2 + trial % 5;  // proper, biproper, improper
    const auto num = random_poly(rng, degnum);
    CAPTURE(trial, p.transpose(), degnum);
    const auto pf = partial_fractions(num, den);
    CHECK(pf.direct.degree() == std::max(0, degnum - int(p.size())));
    CHECK(reconstruction_error(pf, num, den, rng, 6) < 1e-12);
    // Independent residue formula for simple poles: rho = num(p) / den'(p).
    const auto dden = den.derivative();
    for (const auto& t : pf.terms) {
      REQUIRE(t.power == 1);
      // Evaluation condition of num(p) and den'(p) bounds the reference's accuracy.
      double cn = 0, cd = 0;
      for (int i = 0; i <= num.degree(); ++i) cn += std::abs(num[i]) * std::pow(std::abs(t.pole), i);
      for (int i = 0; i <= dden.degree(); ++i) cd += std::abs(dden[i]) * std::pow(std::abs(t.pole), i);
      const double cond = cn / std::abs(num(t.pole)) + cd / std::abs(dden(t.pole));
      const C ref = num(t.pole) / dden(t.pole);
      CHECK(std::abs(t.residue - ref) <= 1e-12 * std::max(100.0, cond) * std::abs(ref));
    }
  }
}

TEST_CASE("reconstruction to 1e-12 with repeated poles", "[partial_fractions]") {
  const auto seed = ft::seed(202);
  CAPTURE(seed);
  ft::Rng rng(seed);
  for (int trial = 0; trial < 10; ++trial) {
    // Double real pole, double complex pair, a simple pole: from coefficients.
    const double a = ft::uniform(rng, -3, 3);
    const C z = random_c(rng, 3);
    CVector<double> p(7);
    p << a, a, z, std::conj(z), z, std::conj(z), C(ft::uniform(rng, -3, 3) + 7.0, 0);
    if (!separated(p, 0.5)) continue;
    const auto den = Polynomial<double>::from_roots(p);
    const auto num = random_poly(rng, 3 + trial % 6);
    CAPTURE(trial, p.transpose());
    const auto pf = partial_fractions(num, den);
    CHECK(pf.terms.size() == 7);
    // Rounded coefficients make a double root ill-conditioned: its center is
    // known to ~eps·κ (≈1e-12 here), which limits the double-pole term near
    // the pole. Measured worst ≈ 7e-10 over many seeds; the exact-coefficient
    // test below holds repeated poles to 1e-12.
    CHECK(reconstruction_error(pf, num, den, rng, 5) < 1e-8);
    // Triple pole: passed explicitly (a triple root from coefficients spreads by eps^(1/3)).
    CVector<double> q(5);
    q << a, a, a, z, std::conj(z);
    const auto pf3 = partial_fractions(num, q, 2.0);
    CHECK(pf3.terms.size() == 5);
    // Reference in product form num(s) / (2 Π (s − q_i)).
    double worst = 0;
    for (int i = 0; i < 50; ++i) {
      const C s(ft::uniform(rng, -5, 5), ft::uniform(rng, -5, 5));
      C ref = num(s) / 2.0;
      for (Eigen::Index j = 0; j < q.size(); ++j) ref /= s - q(j);
      double scale = std::abs(pf3.direct(s));
      for (const auto& t : pf3.terms) scale += std::abs(t.residue / std::pow(s - t.pole, t.power));
      worst = std::max(worst, std::abs(pf3.evaluate(s) - ref) / scale);
    }
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("reconstruction to 1e-12: repeated poles with exactly representable coefficients",
          "[partial_fractions]") {
  // Roots from a set of small dyadic numbers: den's coefficients are exact in
  // double, so the product form is an exact reference for num/den.
  const auto seed = ft::seed(205);
  CAPTURE(seed);
  ft::Rng rng(seed);
  auto dyadic = [&](double lo, double hi) { return std::round(ft::uniform(rng, lo, hi) * 4) / 4; };
  for (int trial = 0; trial < 10; ++trial) {
    const double a = dyadic(-3, 3), b = dyadic(-3, 3) + 6.5;
    const C z(dyadic(-2, 2), dyadic(0.5, 3));
    CVector<double> p(7);
    p << a, a, z, std::conj(z), z, std::conj(z), b;
    const auto den = Polynomial<double>::from_roots(p);
    const auto num = random_poly(rng, 2 + trial % 9);
    CAPTURE(trial, p.transpose());
    const auto pf = partial_fractions(num, den);
    REQUIRE(pf.terms.size() == 7);
    double worst = 0, worst_g = 0;
    for (int i = 0; i < 50; ++i) {
      const C s(ft::uniform(rng, -5, 5), ft::uniform(rng, -5, 5));
      C ref = num(s);
      for (Eigen::Index j = 0; j < p.size(); ++j) ref /= s - p(j);
      double scale = std::abs(pf.direct(s));
      for (const auto& t : pf.terms) scale += std::abs(t.residue / std::pow(s - t.pole, t.power));
      const double e = std::abs(pf.evaluate(s) - ref);
      worst = std::max(worst, e / scale);
      if (scale < 10 * std::abs(ref)) worst_g = std::max(worst_g, e / std::abs(ref));
    }
    CHECK(worst < 1e-12);
    CHECK(worst_g < 1e-12);
  }
}

TEST_CASE("conjugate poles carry exactly conjugate residues", "[partial_fractions]") {
  ft::Rng rng(ft::seed(303));
  const auto den = Polynomial<double>({5.0, 2.0, 1.0}) * Polynomial<double>({13.0, -4.0, 1.0});
  const auto pf = partial_fractions(random_poly(rng, 6), den);
  for (const auto& t : pf.terms) {
    bool found = false;
    for (const auto& u : pf.terms)
      found = found || (u.pole == std::conj(t.pole) && u.power == t.power &&
                        u.residue == std::conj(t.residue));
    CHECK(found);
  }
}

TEST_CASE("Jetto, Orsini & Romagnoli eq. (36): split of the inverse", "[partial_fractions][paper]") {
  // G^-1 = den/num is improper (relative degree -2); its poles are the zeros of G.
  const auto num = Polynomial<double>::from_descending(
      (Vector<double>(7) << 1, 0, 19015.243, 0, 25179356.808, 0, 0).finished());
  const auto den = Polynomial<double>::from_descending(
      (Vector<double>(5) << -0.295, 0, 98.736, 0, 3331956.636).finished());
  const auto pf = partial_fractions(num, den);
  CHECK(pf.direct.degree() == 2);
  ft::Rng rng(ft::seed(404));
  CHECK(reconstruction_error(pf, num, den, rng, 100) < 1e-12);
  // Relative to |G^-1| itself at points at least 5 away from its zeros and poles.
  CVector<double> special(10);
  special << num.roots(), den.roots();
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const C s(ft::uniform(rng, -150, 150), ft::uniform(rng, -150, 150));
    if ((special.array() - s).abs().minCoeff() < 5) continue;
    const C ref = num(s) / den(s);
    worst = std::max(worst, std::abs(pf.evaluate(s) - ref) / std::abs(ref));
  }
  CHECK(worst < 1e-12);
  const auto sp = pf.split();
  CHECK(sp.stable.size() == 1);
  CHECK(sp.anti_stable.size() == 1);
  CHECK(sp.imaginary_axis.size() == 2);
  CHECK(sp.stable[0].pole.real() == Approx(-59.43).margin(0.005));
  CHECK(sp.anti_stable[0].pole.real() == Approx(59.43).margin(0.005));
  CHECK(flexinv::lti::region_of(C(0, 0)) == Region::imaginary_axis);
  CHECK(flexinv::lti::region_of(C(-1e-3, 1), 1e-2) == Region::imaginary_axis);
  CHECK(flexinv::lti::region_of(C(-1e-3, 1), 1e-4) == Region::stable);
}

TEST_CASE("partial fractions bad input", "[partial_fractions][errors]") {
  const Polynomial<double> cube = Polynomial<double>({1.0, 1.0}) * Polynomial<double>({1.0, 1.0}) *
                                  Polynomial<double>({1.0, 1.0});
  PartialFractionsSettings<double> s;
  s.max_multiplicity = 2;
  CVector<double> q(3);
  q << -1.0, -1.0, -1.0;
  CHECK_THROWS_WITH(partial_fractions(Polynomial<double>({1.0}), q, 1.0, s),
                    Catch::Contains("multiplicity 3"));
  CHECK_THROWS_AS(partial_fractions(Polynomial<double>({1.0}), q, 1.0, s), flexinv::NotApplicable);
  CHECK_THROWS_AS(partial_fractions(Polynomial<double>({1.0}), Polynomial<double>()),
                  flexinv::InvalidArgument);
  s = {};
  s.merge_tol = -1;
  CHECK_THROWS_AS(partial_fractions(Polynomial<double>({1.0}), cube, s), flexinv::InvalidArgument);
  // The zero numerator gives no terms.
  CHECK(partial_fractions(Polynomial<double>(), cube).direct.is_zero());
}
