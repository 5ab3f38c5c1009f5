// Pole placement and servo design (lti/pole_placement.hpp), checked by the
// eigenvalues of the closed-loop matrix (Eigen's QR algorithm, not the
// placement formulas), Cayley-Hamilton for repeated poles, DC gains from
// -C A^{-1} B + D, and step responses through the exact forced response.
#include <catch2/catch.hpp>

#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <vector>

using namespace flexinv;
using lti::StateSpace;
using cd = std::complex<double>;

namespace {

// Requested vs achieved poles. The eigenvalues of M are computed in long
// double (so the eigen-solver's own error does not count against place()) and
// each request is matched to the nearest unused eigenvalue. Besides the
// relative error, `ratio` compares each error with what the problem's
// conditioning allows: kappa_i * eps * (||A|| + ||b|| ||K||), kappa_i the
// eigenvalue condition number (|left| |right| / |left^H right|). Rounding the
// exact K to double alone causes ratios of order 1.
struct PoleCheck {
  double max_rel = 0;
  double max_ratio = 0;
  double max_bound_rel = 0;  // largest kappa_i * eps * scale / |lambda_i|
};

PoleCheck check_poles(const MatrixXd& A, const MatrixXd& b, const MatrixXd& K,
                      const VectorXcd& want) {
  using LD = long double;
  using CL = std::complex<LD>;
  const Eigen::Matrix<CL, -1, -1> M = (A - b * K).cast<LD>().cast<CL>();
  Eigen::ComplexEigenSolver<Eigen::Matrix<CL, -1, -1>> es(M);
  const auto& V = es.eigenvectors();
  const Eigen::Matrix<CL, -1, -1> W = V.inverse();
  const double scale = A.norm() + b.norm() * K.norm();
  const double eps = std::numeric_limits<double>::epsilon();
  std::vector<bool> used(std::size_t(want.size()), false);
  PoleCheck pc;
  for (Eigen::Index i = 0; i < want.size(); ++i) {
    Eigen::Index best = -1;
    for (Eigen::Index j = 0; j < want.size(); ++j) {
      const cd gj(double(es.eigenvalues()(j).real()), double(es.eigenvalues()(j).imag()));
      if (used[std::size_t(j)]) continue;
      const cd gb = best < 0 ? cd(0) : cd(double(es.eigenvalues()(best).real()),
                                           double(es.eigenvalues()(best).imag()));
      if (best < 0 || std::abs(gj - want(i)) < std::abs(gb - want(i))) best = j;
    }
    used[std::size_t(best)] = true;
    const cd got(double(es.eigenvalues()(best).real()), double(es.eigenvalues()(best).imag()));
    const double kappa = double(W.row(best).norm() * V.col(best).norm());
    const double err = std::abs(got - want(i));
    pc.max_rel = std::max(pc.max_rel, err / std::abs(want(i)));
    pc.max_ratio = std::max(pc.max_ratio, err / (kappa * eps * scale));
    pc.max_bound_rel = std::max(pc.max_bound_rel, kappa * eps * scale / std::abs(want(i)));
  }
  return pc;
}

double dc_gain(const StateSpace<double>& s) {
  return (-s.C * s.A.partialPivLu().solve(s.B) + s.D)(0, 0);
}

// Jetto, Orsini & Romagnoli eq. (36): y_tip / T = N(s) / (s^2 (s^4 + a2 s^2 + a0)).
const double n4 = -0.295, n2 = 98.736, n0 = 3331956.636, a2 = 19015.243, a0 = 25179356.808;

cd tf36(cd s) {
  return (n4 * std::pow(s, 4) + n2 * s * s + n0) / (s * s * (std::pow(s, 4) + a2 * s * s + a0));
}

// Modal realization of (36): G = c/s^2 + b1/(s^2 + w1^2) + b2/(s^2 + w2^2).
StateSpace<double> plant36_modal() {
  const double disc = std::sqrt(a2 * a2 - 4 * a0);
  const double W1 = (a2 - disc) / 2, W2 = (a2 + disc) / 2;  // w^2
  auto N = [](double s2) { return n4 * s2 * s2 + n2 * s2 + n0; };
  const double c = n0 / (W1 * W2);
  const double b1 = N(-W1) / ((-W1) * (W2 - W1));
  const double b2 = N(-W2) / ((-W2) * (W1 - W2));
  MatrixXd A = MatrixXd::Zero(6, 6), B = MatrixXd::Zero(6, 1), C = MatrixXd::Zero(1, 6);
  A(0, 1) = 1;
  A(2, 3) = 1;
  A(3, 2) = -W1;
  A(4, 5) = 1;
  A(5, 4) = -W2;
  B(1, 0) = B(3, 0) = B(5, 0) = 1;
  C(0, 0) = c;
  C(0, 2) = b1;
  C(0, 4) = b2;
  return {A, B, C, MatrixXd::Zero(1, 1)};
}

// Controllable companion realization of (36) (large, badly scaled entries).
StateSpace<double> plant36_companion() {
  // denominator s^6 + a2 s^4 + a0 s^2, numerator n4 s^4 + n2 s^2 + n0
  MatrixXd A = MatrixXd::Zero(6, 6), B = MatrixXd::Zero(6, 1), C = MatrixXd::Zero(1, 6);
  for (int i = 0; i < 5; ++i) A(i, i + 1) = 1;
  A(5, 2) = -a0;
  A(5, 4) = -a2;
  B(5, 0) = 1;
  C(0, 0) = n0;
  C(0, 2) = n2;
  C(0, 4) = n4;
  return {A, B, C, MatrixXd::Zero(1, 1)};
}

cd eval_tf(const StateSpace<double>& s, cd x) {
  const Eigen::Index n = s.states();
  Eigen::MatrixXcd M = x * Eigen::MatrixXcd::Identity(n, n) - s.A.cast<cd>();
  return (s.C.cast<cd>() * M.partialPivLu().solve(s.B.cast<cd>()))(0, 0) + s.D(0, 0);
}

VectorXcd paper_poles() {
  VectorXcd p(7);
  p << -573.2, cd(-3.435, 60), cd(-3.435, -60), cd(-3.445, 3.456), cd(-3.445, -3.456), -0.5858,
      -1.0;
  return p;
}

MatrixXd random_orthogonal(testing::Rng& rng, int n) {
  MatrixXd G(n, n);
  std::normal_distribution<double> nd;
  for (int i = 0; i < n * n; ++i) G.data()[i] = nd(rng);
  return Eigen::HouseholderQR<MatrixXd>(G).householderQ();
}

}  // namespace

TEST_CASE("plant (36) realizations reproduce the transfer function", "[lti]") {
  for (const auto& sys : {plant36_modal(), plant36_companion()})
    for (cd s : {cd(0.3, 2.0), cd(-5.0, 40.0), cd(10.0, -100.0)})
      CHECK(std::abs(eval_tf(sys, s) - tf36(s)) <= 1e-10 * std::abs(tf36(s)));
}

TEST_CASE("servo design puts the 7 poles of Jetto, Orsini & Romagnoli section V", "[lti]") {
  const VectorXcd want = paper_poles();
  struct Named {
    const char* name;
    StateSpace<double> sys;
    double tol;
  };
  // The modal realization is well scaled; the companion one has entries up to
  // 2.5e7 and loses accuracy to its conditioning, not to the algorithm.
  for (const auto& [name, plant, tol] :
       {Named{"modal", plant36_modal(), 1e-8}, Named{"companion", plant36_companion(), 2e-7}}) {
    CAPTURE(name);
    const auto d = lti::servo_design(plant, want);
    // the augmented pair the design placed
    MatrixXd Aa = MatrixXd::Zero(7, 7), Ba = MatrixXd::Zero(7, 1);
    Aa.topLeftCorner(6, 6) = plant.A;
    Aa.bottomLeftCorner(1, 6) = -plant.C;
    Ba.topRows(6) = plant.B;
    CHECK((Aa - Ba * d.K - d.closed_loop.A).norm() == 0.0);
    const PoleCheck pc = check_poles(Aa, Ba, d.K, want);
    std::printf("plant (36), %s realization: max relative pole error %.3e, %.2e x conditioning\n",
                name, pc.max_rel, pc.max_ratio);
    CHECK(pc.max_rel <= tol);
    CHECK(pc.max_ratio <= 100.0);
    // W_ry(0) = 1 and W_ru(0) = 0 from -C A^{-1} B + D.
    CHECK(std::abs(dc_gain(d.r_to_y) - 1.0) <= 1e-9);
    CHECK(std::abs(dc_gain(d.r_to_u)) <= 1e-9 * d.K.norm());
    // The structure: u = -K (x_p, x_c), x_c' = r - y.
    CHECK((d.closed_loop.C.row(0) - d.r_to_y.C).norm() == 0.0);
    CHECK((d.closed_loop.C.row(1) - d.r_to_u.C).norm() == 0.0);
  }
  // Unit step of r through the exact response: y -> 1, u -> 0 (slowest pole
  // -0.5858, e^{-0.5858 * 60} ~ 5e-16).
  const auto d = lti::servo_design(plant36_modal(), want);
  const auto r = lti::forced_response(d.closed_loop, lti::PiecewisePolynomial<double>::constant(1.0),
                                      VectorXd(), 0.0, VectorXd::Constant(1, 60.0));
  CHECK(std::abs(r.y(0, 0) - 1.0) <= 1e-9);
  CHECK(std::abs(r.y(1, 0)) <= 1e-9 * d.K.norm());
}

TEST_CASE("random controllable systems are placed correctly", "[lti]") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  std::normal_distribution<double> nd;
  const int cases = testing::count(200);
  double worst = 0, worst_ratio = 0;
  int within_1e8 = 0;
  for (int c = 0; c < cases; ++c) {
    const int n = 1 + c % 10;
    MatrixXd A(n, n), b(n, 1);
    for (int i = 0; i < n * n; ++i) A.data()[i] = nd(rng);
    for (int i = 0; i < n; ++i) b(i, 0) = nd(rng);
    VectorXcd p(n);
    int i = 0;
    while (i < n) {
      if (i + 1 < n && testing::uniform(rng, 0, 1) < 0.5) {
        const cd z(testing::uniform(rng, -3, -0.2), testing::uniform(rng, 0.2, 3));
        p(i++) = z;
        p(i++) = std::conj(z);
      } else {
        p(i++) = testing::uniform(rng, -3, -0.2);
      }
    }
    CAPTURE(c, n, A, b, p);
    const auto K = lti::place(A, b, p);
    const PoleCheck pc = check_poles(A, b, K, p);
    worst = std::max(worst, pc.max_rel);
    worst_ratio = std::max(worst_ratio, pc.max_ratio);
    CHECK(pc.max_ratio <= 100.0);
    // where the conditioning allows 1e-5, a wrong gain cannot hide behind the ratio
    if (pc.max_bound_rel <= 1e-5) CHECK(pc.max_rel <= 1e-3);
    if (n <= 4) CHECK(pc.max_rel <= 1e-8);
    if (pc.max_rel <= 1e-8) ++within_1e8;
  }
  std::printf("random placement, %d cases n = 1..10: %d within 1e-8 relative; worst relative "
              "pole error %.3e, worst %.2e x conditioning\n",
              cases, within_1e8, worst, worst_ratio);
}

TEST_CASE("repeated poles: Cayley-Hamilton of the closed loop", "[lti]") {
  testing::Rng rng(testing::seed() + 7);
  std::normal_distribution<double> nd;
  const int n = 4;
  MatrixXd A(n, n), b(n, 1);
  for (int i = 0; i < n * n; ++i) A.data()[i] = nd(rng);
  for (int i = 0; i < n; ++i) b(i, 0) = nd(rng);
  VectorXcd p(n);
  p << -1.0, -1.0, -1.0, -2.0;
  const auto K = lti::place(A, b, p);
  const MatrixXd M = A - b * K;
  const MatrixXd I = MatrixXd::Identity(n, n);
  const MatrixXd chp = (M + I) * (M + I) * (M + I) * (M + 2 * I);
  CHECK(chp.norm() <= 1e-10 * std::pow(1.0 + M.norm(), 4));
  // a repeated complex pair
  VectorXcd q(n);
  q << cd(-1, 2), cd(-1, -2), cd(-1, 2), cd(-1, -2);
  const auto K2 = lti::place(A, b, q);
  const MatrixXd M2 = A - b * K2;
  const MatrixXd quad = M2 * M2 + 2 * M2 + 5 * I;  // (s+1)^2 + 4
  CHECK((quad * quad).norm() <= 1e-10 * std::pow(1.0 + M2.norm(), 4));
}

TEST_CASE("uncontrollable pairs and bad poles throw", "[lti]") {
  testing::Rng rng(testing::seed() + 11);
  MatrixXd A = VectorXd((VectorXd(3) << -1.0, -2.0, -3.0).finished()).asDiagonal();
  MatrixXd b(3, 1);
  b << 1, 1, 0;  // mode -3 unreachable
  const MatrixXd Q = random_orthogonal(rng, 3);
  const MatrixXd Ar = Q * A * Q.transpose(), br = Q * b;
  VectorXcd p(3);
  p << -4.0, -5.0, -6.0;
  CHECK_THROWS_AS(lti::place(Ar, br, p), InvalidArgument);
  CHECK_THROWS_WITH(lti::place(Ar, br, p), Catch::Contains("not controllable") &&
                                               Catch::Contains("-3"));
  CHECK_THROWS_AS(lti::place(Ar, MatrixXd::Zero(3, 1), p), InvalidArgument);
  // complex pole without its conjugate
  VectorXcd bad(3);
  bad << cd(-1, 1), cd(-1, 2), -3.0;
  CHECK_THROWS_WITH(lti::place(A, (MatrixXd(3, 1) << 1, 1, 1).finished(), bad),
                    Catch::Contains("conjugate"));
  CHECK_THROWS_AS(lti::place(A, (MatrixXd(3, 1) << 1, 1, 1).finished(), VectorXcd::Ones(2)),
                  DimensionError);
  CHECK_THROWS_AS(lti::place(A, MatrixXd::Ones(3, 2), p), DimensionError);
  // servo design of a plant with a zero at s = 0: G = s / (s^2 + 3s + 2)
  MatrixXd Ap(2, 2), Bp(2, 1), Cp(1, 2);
  Ap << 0, 1, -2, -3;
  Bp << 0, 1;
  Cp << 0, 1;
  StateSpace<double> zplant(Ap, Bp, Cp, MatrixXd::Zero(1, 1));
  VectorXcd pp(3);
  pp << -1.0, -2.0, -3.0;
  CHECK_THROWS_WITH(lti::servo_design(zplant, pp), Catch::Contains("zero at s = 0"));
}
