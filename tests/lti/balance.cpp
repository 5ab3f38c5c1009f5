// Diagonal balancing (lti/balance.hpp), the one balancing routine of the
// library: an exact similarity by powers of two, row and column norms brought
// together, and eigenvalues of badly scaled realizations recovered — the
// Jetto, Orsini & Romagnoli section V loop on the companion realization of
// plant (36) has its closed-loop eigenvalues within 1e-9 of the placed poles.
#include <catch2/catch.hpp>

#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "support/random.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>

using flexinv::MatrixXd;
using flexinv::VectorXd;

namespace {

// max over the wanted poles of the distance to the nearest computed eigenvalue,
// relative to the pole's modulus.
double pole_error(const Eigen::VectorXcd& ev, const Eigen::VectorXcd& poles) {
  double worst = 0;
  for (long i = 0; i < poles.size(); ++i) {
    double best = 1e300;
    for (long j = 0; j < ev.size(); ++j) best = std::min(best, std::abs(ev(j) - poles(i)));
    worst = std::max(worst, best / std::abs(poles(i)));
  }
  return worst;
}

}  // namespace

TEST_CASE("balancing is an exact similarity by powers of two that equalizes row and column norms") {
  flexinv::testing::Rng rng(flexinv::testing::seed() + 11);
  for (int c = 0; c < 20; ++c) {
    const long n = 2 + c % 9;
    MatrixXd A(n, n);
    VectorXd s(n);
    for (long i = 0; i < n; ++i) s(i) = std::pow(10.0, flexinv::testing::uniform(rng, -6, 6));
    for (long i = 0; i < n; ++i)
      for (long j = 0; j < n; ++j) A(i, j) = flexinv::testing::uniform(rng, -1, 1) * s(i) / s(j);
    MatrixXd a = A;
    const VectorXd d = flexinv::lti::balance(a);
    CAPTURE(c, n);
    for (long i = 0; i < n; ++i) {
      int e = 0;
      CHECK(std::frexp(d(i), &e) == 0.5);  // a power of two: the similarity is exact
    }
    // a == diag(d)^-1 A diag(d) exactly
    CHECK((a - d.cwiseInverse().asDiagonal() * A * d.asDiagonal()).cwiseAbs().maxCoeff() == 0.0);
    CHECK(flexinv::lti::balancing_scaling<double>(A) == d);
    // off-diagonal row and column 1-norms within the radix-2 window (factor 4 with the 0.95 rule)
    for (long i = 0; i < n; ++i) {
      const double r = a.row(i).cwiseAbs().sum() - std::abs(a(i, i)), col = a.col(i).cwiseAbs().sum() - std::abs(a(i, i));
      if (r > 0 && col > 0) CHECK(std::max(r / col, col / r) <= 4.5);
    }
  }
}

TEST_CASE("closed-loop eigenvalues of the section V loop within 1e-9 of the placed poles once balanced") {
  VectorXd num(5), den(7);
  num << -0.295, 0, 98.736, 0, 3331956.636;
  den << 1, 0, 19015.243, 0, 25179356.808, 0, 0;
  const auto plant = flexinv::lti::to_state_space(flexinv::lti::TransferFunction<double>::from_coefficients(num, den));
  using C = std::complex<double>;
  flexinv::CVector<double> poles(7);
  poles << C(-573.2), C(-3.435, 60), C(-3.435, -60), C(-3.445, 3.456), C(-3.445, -3.456), C(-0.5858), C(-1);
  auto balanced_eigs = [](MatrixXd a) {
    flexinv::lti::balance(a);
    return Eigen::VectorXcd(Eigen::EigenSolver<MatrixXd>(a, false).eigenvalues());
  };
  // placed on the companion realization itself: its gains carry the imbalance
  const auto loop = flexinv::lti::servo_design(plant, poles).closed_loop;
  const double err_comp = pole_error(balanced_eigs(loop.A), poles);
  const double err_raw = pole_error(Eigen::EigenSolver<MatrixXd>(loop.A, false).eigenvalues(), poles);
  // placed on the balanced realization (an exact similarity of the plant): app 02 does this
  MatrixXd ab = plant.A;
  const VectorXd d = flexinv::lti::balance(ab);
  const flexinv::lti::StateSpace<double> pb(ab, d.cwiseInverse().asDiagonal() * plant.B, plant.C * d.asDiagonal(), plant.D);
  const auto loop_b = flexinv::lti::servo_design(pb, poles).closed_loop;
  const double err_bal = pole_error(balanced_eigs(loop_b.A), poles);
  // and the eigenvalues in long double (balanced too) of the same double matrix:
  // the placement itself is that accurate, not only the double eigensolver
  Eigen::Matrix<long double, -1, -1> al = loop_b.A.cast<long double>();
  flexinv::lti::balance(al);
  const auto evl = Eigen::EigenSolver<Eigen::Matrix<long double, -1, -1>>(al, false).eigenvalues();
  const double err_ld = pole_error(evl.cast<std::complex<double>>(), poles);
  CAPTURE(err_bal, err_comp, err_raw, err_ld, loop.A.cwiseAbs().maxCoeff(), loop_b.A.cwiseAbs().maxCoeff());
  CHECK(err_bal <= 1e-9);
  CHECK(err_ld <= 1e-9);
  CHECK(err_comp < err_raw);  // balancing the eigenvalue problem alone already gains 4 digits
}

TEST_CASE("balanced(sys): the transfer function from the coefficients at random points, the same pole placement") {
  VectorXd num(5), den(7);
  num << -0.295, 0, 98.736, 0, 3331956.636;
  den << 1, 0, 19015.243, 0, 25179356.808, 0, 0;
  const auto g = flexinv::lti::TransferFunction<double>::from_coefficients(num, den);
  const auto plant = flexinv::lti::to_state_space(g);
  const auto pb = flexinv::lti::balanced(plant);
  REQUIRE(pb.states() == plant.states());
  using C = std::complex<double>;
  flexinv::testing::Rng rng(flexinv::testing::seed(61));
  for (int i = 0; i < 20; ++i) {
    const C s(flexinv::testing::uniform(rng, -50, 50), flexinv::testing::uniform(rng, 1, 300));
    const Eigen::MatrixXcd si = s * Eigen::MatrixXcd::Identity(pb.states(), pb.states()) - pb.A.cast<C>();
    const C h = (pb.C.cast<C>() * si.partialPivLu().solve(pb.B.cast<C>()))(0, 0) + pb.D(0, 0);
    CAPTURE(s, h, g(s));
    CHECK(std::abs(h - g(s)) <= 1e-9 * std::abs(g(s)));  // Horner on the coefficients: an independent path
  }
  // the imbalance is gone: the largest entry of A drops by orders of magnitude
  CHECK(pb.A.cwiseAbs().maxCoeff() < 1e-2 * plant.A.cwiseAbs().maxCoeff());
  // the app 02 recipe written out gives the same matrices bit for bit
  MatrixXd ab = plant.A;
  const VectorXd d = flexinv::lti::balance(ab);
  CHECK(pb.A == ab);
  CHECK(pb.B == d.cwiseInverse().asDiagonal() * plant.B);
  CHECK(pb.C == plant.C * d.asDiagonal());
}
