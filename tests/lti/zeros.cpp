// Tests of lti::invariant_zeros: planted zeros behind random orthogonal
// similarity transformations, the Jetto, Orsini & Romagnoli eq. (36) plant
// against the quadratic formula in s^2, and the rank drop of the Rosenbrock
// matrix at each computed zero (an independent SVD check).
#include <catch2/catch.hpp>

#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/zeros.hpp"
#include "support/random.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>

using flexinv::CVector;
using flexinv::Matrix;
using flexinv::Vector;
using flexinv::lti::Polynomial;
using flexinv::lti::StateSpace;
using flexinv::lti::TransferFunction;
using C = std::complex<double>;
namespace ft = flexinv::testing;
namespace lti = flexinv::lti;

namespace {

Matrix<double> random_orthogonal(ft::Rng& rng, int n) {
  Matrix<double> M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = ft::uniform(rng, -1, 1);
  Eigen::HouseholderQR<Matrix<double>> qr(M);
  return qr.householderQ() * Matrix<double>::Identity(n, n);
}

// A random orthogonal similarity of the balanced system (balancing is an exact
// power-of-2 diagonal similarity; an orthogonal mix of a raw companion form,
// whose entries span many decades, would itself be ill-conditioned).
StateSpace<double> hide(const StateSpace<double>& ss, ft::Rng& rng) {
  Matrix<double> A = ss.A;
  const Vector<double> dsc = lti::balance(A);
  const Matrix<double> B = ss.B.cwiseQuotient(dsc), Cm = ss.C.cwiseProduct(dsc.transpose());
  const Matrix<double> T = random_orthogonal(rng, int(ss.states()));
  return StateSpace<double>(T.transpose() * A * T, T.transpose() * B, Cm * T, ss.D);
}

double match_error(const CVector<double>& planted, const CVector<double>& got) {
  std::vector<bool> used(got.size(), false);
  double worst = 0;
  for (Eigen::Index i = 0; i < planted.size(); ++i) {
    Eigen::Index best = -1;
    double bd = 0;
    for (Eigen::Index j = 0; j < got.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(planted(i) - got(j));
      if (best < 0 || d < bd) {
        best = j;
        bd = d;
      }
    }
    if (best < 0) return 1e300;
    used[best] = true;
    worst = std::max(worst, bd / std::max(1.0, std::abs(planted(i))));
  }
  return worst;
}

// sigma_min / sigma_max of the Rosenbrock matrix [A - zI, B; C, D].
double rosenbrock_rank_drop(const StateSpace<double>& ss, C z) {
  const Eigen::Index n = ss.states(), m = ss.inputs(), p = ss.outputs();
  Eigen::MatrixXcd R(n + p, n + m);
  R << ss.A.cast<C>() - z * Eigen::MatrixXcd::Identity(n, n), ss.B.cast<C>(), ss.C.cast<C>(),
      ss.D.cast<C>();
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(R);
  const auto& sv = svd.singularValues();
  return sv(sv.size() - 1) / sv(0);
}

CVector<double> random_conj_set(ft::Rng& rng, int n, double lo, double hi) {
  CVector<double> z(n);
  int k = 0;
  while (k + 1 < n) {
    const C w(ft::uniform(rng, lo, hi), ft::uniform(rng, 0.3, 3));
    z(k++) = w;
    z(k++) = std::conj(w);
  }
  if (k < n) z(k) = ft::uniform(rng, lo, hi);
  return z;
}

}  // namespace

TEST_CASE("Jetto, Orsini & Romagnoli eq. (36): invariant zeros equal the TF zeros",
          "[zeros][paper]") {
  const auto g = TransferFunction<double>::from_coefficients(
      (Vector<double>(5) << -0.295, 0, 98.736, 0, 3331956.636).finished(),
      (Vector<double>(7) << 1, 0, 19015.243, 0, 25179356.808, 0, 0).finished());
  // Independent: x = s^2 solves -0.295 x^2 + 98.736 x + 3331956.636 = 0.
  const double a = -0.295, b = 98.736, c = 3331956.636;
  const double q = -0.5 * (b + std::copysign(std::sqrt(b * b - 4 * a * c), b));
  const double x1 = q / a, x2 = c / q;
  CVector<double> planted(4);
  planted << std::sqrt(C(x1)), -std::sqrt(C(x1)), std::sqrt(C(x2)), -std::sqrt(C(x2));
  const auto ss = lti::to_state_space(g);
  const CVector<double> z = lti::invariant_zeros(ss);
  CAPTURE(z.transpose(), planted.transpose());
  REQUIRE(z.size() == 4);
  CHECK(match_error(planted, z) < 1e-10);
  // Also after hiding the canonical structure.
  ft::Rng rng(ft::seed(31));
  const CVector<double> zh = lti::invariant_zeros(hide(ss, rng));
  REQUIRE(zh.size() == 4);
  CHECK(match_error(planted, zh) < 1e-7);
  // The printed figures: ±56.5i and ±59.43.
  for (Eigen::Index i = 0; i < 4; ++i) {
    if (z(i).imag() == 0) CHECK(std::abs(z(i).real()) == Approx(59.43).margin(0.005));
    else CHECK(std::abs(z(i).imag()) == Approx(56.5).margin(0.05));
  }
}

TEST_CASE("planted zeros of random SISO systems, every relative degree", "[zeros]") {
  const auto seed = ft::seed(32);
  CAPTURE(seed);
  ft::Rng rng(seed);
  const int count = ft::count(40);
  for (int trial = 0; trial < count; ++trial) {
    const int n = 2 + trial % 7, m = trial % (n + 1);
    const CVector<double> zp = random_conj_set(rng, m, -3, 3);
    const CVector<double> pp = random_conj_set(rng, n, -4, 1);
    // Skip near pole-zero cancellations (those are then decoupling zeros).
    bool ok = true;
    for (Eigen::Index i = 0; i < zp.size(); ++i)
      for (Eigen::Index j = 0; j < pp.size(); ++j) ok = ok && std::abs(zp(i) - pp(j)) > 0.3;
    for (Eigen::Index i = 0; i < zp.size(); ++i)
      for (Eigen::Index j = i + 1; j < zp.size(); ++j) ok = ok && std::abs(zp(i) - zp(j)) > 0.3;
    if (!ok) continue;
    const auto g = TransferFunction<double>::from_zpk(zp, pp, ft::uniform(rng, 0.5, 3));
    const auto ss = hide(lti::to_state_space(g), rng);
    CAPTURE(trial, n, m, zp.transpose());
    const CVector<double> z = lti::invariant_zeros(ss);
    REQUIRE(z.size() == m);
    CHECK(match_error(zp, z) < 1e-8);
    // The raw canonical form too (balanced inside invariant_zeros).
    const CVector<double> zc = lti::invariant_zeros(lti::to_state_space(g));
    REQUIRE(zc.size() == m);
    CHECK(match_error(zp, zc) < 1e-8);
    for (Eigen::Index i = 0; i < z.size(); ++i) CHECK(rosenbrock_rank_drop(ss, z(i)) < 1e-10);
  }
}

TEST_CASE("zeros at the origin, decoupling zeros and biproper systems", "[zeros]") {
  ft::Rng rng(ft::seed(33));
  // G = s (s - 2) / ((s + 1)(s + 3)(s + 5)): zeros 0 and 2.
  const TransferFunction<double> g(Polynomial<double>({0.0, -2.0, 1.0}),
                                   Polynomial<double>({15.0, 23.0, 9.0, 1.0}));
  CVector<double> z = lti::invariant_zeros(hide(lti::to_state_space(g), rng));
  REQUIRE(z.size() == 2);
  CHECK(match_error((CVector<double>(2) << 0.0, 2.0).finished(), z) < 1e-10);
  // Biproper: (2 s + 1)/(s + 4) has the zero -1/2.
  const TransferFunction<double> bp(Polynomial<double>({1.0, 2.0}), Polynomial<double>({4.0, 1.0}));
  z = lti::invariant_zeros(lti::to_state_space(bp));
  REQUIRE(z.size() == 1);
  CHECK(std::abs(z(0) + 0.5) < 1e-14);
  // A planted cancellation: the mode -1 is unobservable and shows up as an
  // (output-decoupling) invariant zero.
  const TransferFunction<double> pc(Polynomial<double>({1.0, 1.0}) * Polynomial<double>({3.0, 1.0}),
                                    Polynomial<double>({1.0, 1.0}) * Polynomial<double>({4.0, 1.0}) *
                                        Polynomial<double>({5.0, 1.0}));
  z = lti::invariant_zeros(hide(lti::to_state_space(pc), rng));
  REQUIRE(z.size() == 2);
  CHECK(match_error((CVector<double>(2) << -1.0, -3.0).finished(), z) < 1e-8);
  // Pure delay-free gain chain: 1/s^3 has no finite zeros.
  const TransferFunction<double> tri(Polynomial<double>({1.0}),
                                     Polynomial<double>({0.0, 0.0, 0.0, 1.0}));
  CHECK(lti::invariant_zeros(lti::to_state_space(tri)).size() == 0);
}

TEST_CASE("square MIMO with invertible D", "[zeros]") {
  ft::Rng rng(ft::seed(34));
  const int n = 5;
  Matrix<double> A(n, n), B(n, 2), Cm(2, n), D(2, 2);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = ft::uniform(rng, -1, 1);
  for (int i = 0; i < n; ++i) {
    B(i, 0) = ft::uniform(rng, -1, 1);
    B(i, 1) = ft::uniform(rng, -1, 1);
    Cm(0, i) = ft::uniform(rng, -1, 1);
    Cm(1, i) = ft::uniform(rng, -1, 1);
  }
  D << 2, 0.5, -0.3, 1.5;
  const StateSpace<double> ss(A, B, Cm, D);
  const CVector<double> z = lti::invariant_zeros(ss);
  REQUIRE(z.size() == n);
  for (Eigen::Index i = 0; i < z.size(); ++i) CHECK(rosenbrock_rank_drop(ss, z(i)) < 1e-12);
}

TEST_CASE("invariant zeros bad input", "[zeros][errors]") {
  const StateSpace<double> zero_tf(Matrix<double>::Identity(2, 2), Matrix<double>::Zero(2, 1),
                                   Matrix<double>::Ones(1, 2), Matrix<double>::Zero(1, 1));
  CHECK_THROWS_AS(lti::invariant_zeros(zero_tf), flexinv::NotApplicable);
  CHECK_THROWS_WITH(lti::invariant_zeros(zero_tf), Catch::Contains("identically zero"));
  const StateSpace<double> wide(Matrix<double>::Identity(2, 2), Matrix<double>::Identity(2, 2),
                                Matrix<double>::Ones(1, 2), Matrix<double>::Zero(1, 2));
  CHECK_THROWS_AS(lti::invariant_zeros(wide), flexinv::NotApplicable);
  const StateSpace<double> singular_d(Matrix<double>::Identity(2, 2), Matrix<double>::Identity(2, 2),
                                      Matrix<double>::Identity(2, 2), Matrix<double>::Zero(2, 2));
  CHECK_THROWS_WITH(lti::invariant_zeros(singular_d), Catch::Contains("invertible"));
  lti::ZerosSettings<double> s;
  s.tol = -1;
  CHECK_THROWS_AS(lti::invariant_zeros(zero_tf, s), flexinv::InvalidArgument);
  // Hidden zero transfer function: C orthogonal to the reachable subspace.
  Matrix<double> A = Matrix<double>::Zero(3, 3);
  A(0, 0) = -1;
  A(1, 1) = -2;
  A(2, 2) = -3;
  Matrix<double> B(3, 1), Cm(1, 3);
  B << 1, 1, 0;
  Cm << 0, 0, 1;
  CHECK_THROWS_AS(lti::invariant_zeros(StateSpace<double>(A, B, Cm, Matrix<double>::Zero(1, 1))),
                  flexinv::NotApplicable);
}
