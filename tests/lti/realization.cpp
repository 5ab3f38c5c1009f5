// Tests of lti realization: tf -> ss is checked by evaluating C (sI - A)^-1 B + D
// with a linear solve (independent of the polynomial path); ss -> tf by round
// trips and planted similarity transformations; minimal realization by planted
// uncontrollable / unobservable modes.
#include <catch2/catch.hpp>

#include "flexinv/lti/realization.hpp"
#include "support/random.hpp"

#include <Eigen/LU>
#include <Eigen/QR>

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

// C (sI - A)^-1 B + D by a complex LU solve; `scale` receives |C||x| + |D|,
// the size of the terms summed (near a zero of G they cancel).
C ss_eval(const StateSpace<double>& ss, C s, double* scale = nullptr) {
  const Eigen::Index n = ss.states();
  if (scale) *scale = std::abs(ss.D(0, 0));
  if (n == 0) return ss.D(0, 0);
  Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(n, n) - ss.A.cast<C>();
  Eigen::VectorXcd x = M.partialPivLu().solve(ss.B.col(0).cast<C>());
  if (scale) *scale += (ss.C.row(0).cwiseAbs() * x.cwiseAbs())(0, 0);
  return (ss.C.row(0).cast<C>() * x)(0, 0) + ss.D(0, 0);
}

// Largest |ss(s) - g(s)| relative to max(|g(s)|, scale of the state-space sum).
double max_rel_diff(const StateSpace<double>& ss, const TransferFunction<double>& g, ft::Rng& rng,
                    double radius) {
  double worst = 0;
  for (int i = 0; i < 30; ++i) {
    const C s(ft::uniform(rng, -radius, radius), ft::uniform(rng, -radius, radius));
    const C ref = g(s);
    double scale = 0;
    const C v = ss_eval(ss, s, &scale);
    worst = std::max(worst, std::abs(v - ref) / std::max(std::abs(ref), scale));
  }
  return worst;
}

TransferFunction<double> random_plant(ft::Rng& rng, int n, int m) {
  CVector<double> p(n);
  int k = 0;
  while (k + 1 < n) {
    const C z(ft::uniform(rng, -3, 1), ft::uniform(rng, 0.2, 4));
    p(k++) = z;
    p(k++) = std::conj(z);
  }
  if (k < n) p(k) = ft::uniform(rng, -3, 1);
  Vector<double> b(m + 1);
  for (int i = 0; i <= m; ++i) b(i) = ft::uniform(rng, -2, 2);
  b(m) = 0.5 + ft::uniform(rng, 0, 1);
  return TransferFunction<double>(Polynomial<double>(b),
                                  Polynomial<double>::from_roots(p, ft::uniform(rng, 0.5, 2)));
}

Matrix<double> random_orthogonal(ft::Rng& rng, int n) {
  Matrix<double> M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = ft::uniform(rng, -1, 1);
  Eigen::HouseholderQR<Matrix<double>> qr(M);
  return qr.householderQ() * Matrix<double>::Identity(n, n);
}

}  // namespace

TEST_CASE("controllable canonical form realizes G (checked by linear solves)", "[realization]") {
  ft::Rng rng(ft::seed(21));
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 7, m = trial % (n + 1);
    const auto g = random_plant(rng, n, m);
    const auto ss = lti::to_state_space(g);
    CAPTURE(trial, n, m);
    CHECK(ss.states() == n);
    CHECK((m == n) == (ss.D(0, 0) != 0));
    // The reference solve with the raw companion sI − A (entries up to ~1e3
    // for n = 8) itself loses cond·eps: 1e-11 here, 1e-12 elsewhere.
    CHECK(max_rel_diff(ss, g, rng, 5) < 1e-11);
    CHECK(lti::is_controllable(ss));
    CHECK(lti::is_observable(ss));
  }
  // Static gain (n = 0).
  const TransferFunction<double> k(Polynomial<double>({6.0}), Polynomial<double>({2.0}));
  const auto s0 = lti::to_state_space(k);
  CHECK(s0.states() == 0);
  CHECK(s0.D(0, 0) == 3.0);
  CHECK(lti::to_transfer_function(s0).dc_gain() == 3.0);
}

TEST_CASE("tf -> ss -> tf round trips on random plants", "[realization]") {
  const auto seed = ft::seed(22);
  CAPTURE(seed);
  ft::Rng rng(seed);
  const int count = ft::count(30);
  for (int trial = 0; trial < count; ++trial) {
    const int n = 1 + trial % 8, m = trial % (n + 1);
    const auto g = random_plant(rng, n, m);
    // A random orthogonal similarity hides the canonical structure.
    const auto cc = lti::to_state_space(g);
    const Matrix<double> T = random_orthogonal(rng, n);
    const StateSpace<double> ss(T.transpose() * cc.A * T, T.transpose() * cc.B, cc.C * T, cc.D);
    const auto back = lti::to_transfer_function(ss);
    CAPTURE(trial, n, m);
    CHECK(back.den().degree() == n);
    CHECK(back.num().degree() == m);
    // Compare normalized coefficients (den monic).
    const double lead = g.den().leading();
    const Vector<double> dg = g.den().coefficients() / lead, db = back.den().coefficients();
    const Vector<double> ng = g.num().coefficients() / lead, nb = back.num().coefficients();
    CHECK((dg - db).norm() <= 1e-10 * dg.norm());
    CHECK((ng - nb).norm() <= 1e-10 * ng.norm());
  }
}

TEST_CASE("Jetto, Orsini & Romagnoli eq. (36) realization round trip", "[realization][paper]") {
  const auto g = TransferFunction<double>::from_coefficients(
      (Vector<double>(5) << -0.295, 0, 98.736, 0, 3331956.636).finished(),
      (Vector<double>(7) << 1, 0, 19015.243, 0, 25179356.808, 0, 0).finished());
  const auto ss = lti::to_state_space(g);
  ft::Rng rng(ft::seed(23));
  CHECK(max_rel_diff(ss, g, rng, 200) < 1e-12);
  CHECK(lti::is_controllable(ss));
  CHECK(lti::is_observable(ss));
  const auto back = lti::to_transfer_function(ss);
  CHECK(back.num().degree() == 4);
  CHECK(back.den().degree() == 6);
  CHECK((back.num().coefficients() - g.num().coefficients()).norm() <=
        1e-9 * g.num().coefficients().norm());
  CHECK((back.den().coefficients() - g.den().coefficients()).norm() <=
        1e-9 * g.den().coefficients().norm());
}

TEST_CASE("minimal realization removes a planted pole-zero cancellation", "[realization]") {
  // G = (s + 1)(s + 2) / ((s + 1)(s + 3)(s^2 + s + 4)): the factor (s + 1) cancels.
  const auto num = Polynomial<double>({1.0, 1.0}) * Polynomial<double>({2.0, 1.0});
  const auto den = Polynomial<double>({1.0, 1.0}) * Polynomial<double>({3.0, 1.0}) *
                   Polynomial<double>({4.0, 1.0, 1.0});
  const TransferFunction<double> g(num, den);
  const auto ss = lti::to_state_space(g);
  CHECK(ss.states() == 4);
  CHECK(lti::is_controllable(ss));
  CHECK_FALSE(lti::is_observable(ss));
  const auto mr = lti::minimal_realization(ss);
  REQUIRE(mr.states() == 3);
  CHECK(lti::is_controllable(mr));
  CHECK(lti::is_observable(mr));
  ft::Rng rng(ft::seed(24));
  CHECK(max_rel_diff(mr, g, rng, 5) < 1e-12);
  // The remaining poles are -3 and the roots of s^2 + s + 4 (not -1).
  const auto back = lti::to_transfer_function(mr);
  const Polynomial<double> expect = Polynomial<double>({3.0, 1.0}) * Polynomial<double>({4.0, 1.0, 1.0});
  CHECK((back.den().coefficients() - expect.coefficients()).norm() < 1e-12 * expect.coefficients().norm());
}

TEST_CASE("minimal realization removes planted uncontrollable and unobservable modes",
          "[realization]") {
  ft::Rng rng(ft::seed(25));
  for (int trial = 0; trial < 5; ++trial) {
    // Block form: x1 controllable & observable (3), x2 uncontrollable (2), x3 unobservable (1).
    Matrix<double> A = Matrix<double>::Zero(6, 6), B = Matrix<double>::Zero(6, 1),
                   Cm = Matrix<double>::Zero(1, 6);
    A.topLeftCorner(3, 3) << 0, 1, 0, 0, 0, 1, -6, -11, -6;
    A.block(3, 3, 2, 2) << -0.5, 2, -2, -0.5;
    A(5, 5) = -4;
    A.block(0, 3, 3, 2).setConstant(0.3);  // coupling from the uncontrollable part
    A(5, 0) = 1.0;                         // coupling into the unobservable part
    B(2, 0) = 1;
    B(5, 0) = 1;
    Cm.leftCols(3) << 5, 1, 0;
    Cm(0, 3) = 0.7;
    const Matrix<double> T = random_orthogonal(rng, 6);
    const StateSpace<double> ss(T.transpose() * A * T, T.transpose() * B, Cm * T,
                                Matrix<double>::Constant(1, 1, 0.25));
    CHECK(lti::controllable_dimension(ss) == 4);
    const auto mr = lti::minimal_realization(ss);
    CHECK(mr.states() == 3);
    // Same transfer function as the 3-state core: (s + 5) / ((s+1)(s+2)(s+3)) + 0.25.
    const TransferFunction<double> core(Polynomial<double>({5.0, 1.0}) + 0.25 * Polynomial<double>({6.0, 11.0, 6.0, 1.0}),
                                        Polynomial<double>({6.0, 11.0, 6.0, 1.0}));
    CHECK(max_rel_diff(mr, core, rng, 5) < 1e-12);
    CHECK(max_rel_diff(ss, core, rng, 5) < 1e-12);
  }
}

TEST_CASE("minimal realization of a MIMO system keeps the transfer matrix", "[realization]") {
  ft::Rng rng(ft::seed(26));
  // Two inputs, two outputs; diagonal modes -1..-5; mode -4 reaches no output,
  // mode -5 is driven by no input.
  Matrix<double> A = Matrix<double>::Zero(5, 5), B(5, 2), Cm(2, 5);
  for (int i = 0; i < 5; ++i) A(i, i) = -(i + 1.0);
  B << 1, 0, 0, 1, 1, 1, 0.5, -1, 0, 0;
  Cm << 1, 0, 1, 0, 2, 0, 1, -1, 0, 1;
  const Matrix<double> T = random_orthogonal(rng, 5);
  const StateSpace<double> ss(T.transpose() * A * T, T.transpose() * B, Cm * T,
                              Matrix<double>::Zero(2, 2));
  const auto mr = lti::minimal_realization(ss);
  CHECK(mr.states() == 3);
  CHECK(mr.inputs() == 2);
  CHECK(mr.outputs() == 2);
  // Same transfer matrix at random points (complex solves on both).
  for (int k = 0; k < 10; ++k) {
    const C s(ft::uniform(rng, -3, 3), ft::uniform(rng, -3, 3));
    auto tm = [&](const StateSpace<double>& sys) {
      const Eigen::Index n = sys.states();
      Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(n, n) - sys.A.cast<C>();
      return Eigen::MatrixXcd(sys.C.cast<C>() * M.partialPivLu().solve(sys.B.cast<C>()) +
                              sys.D.cast<C>());
    };
    const Eigen::MatrixXcd g0 = tm(ss), g1 = tm(mr);
    CHECK((g0 - g1).norm() <= 1e-12 * g0.norm());
  }
}

TEST_CASE("realization bad input", "[realization][errors]") {
  const TransferFunction<double> improper(Polynomial<double>({1.0, 1.0, 1.0}),
                                          Polynomial<double>({1.0, 1.0}));
  CHECK_THROWS_AS(lti::to_state_space(improper), flexinv::NotApplicable);
  CHECK_THROWS_WITH(lti::to_state_space(improper), Catch::Contains("improper"));
  const StateSpace<double> mimo(Matrix<double>::Identity(2, 2), Matrix<double>::Identity(2, 2),
                                Matrix<double>::Identity(2, 2), Matrix<double>::Zero(2, 2));
  CHECK_THROWS_AS(lti::to_transfer_function(mimo), flexinv::DimensionError);
  CHECK(lti::to_transfer_function(mimo, 1, 1).den().degree() == 2);
  CHECK_THROWS_AS(lti::to_transfer_function(mimo, 2, 0), flexinv::DimensionError);
  CHECK_THROWS_AS(lti::minimal_realization(mimo, -1.0), flexinv::InvalidArgument);
}
