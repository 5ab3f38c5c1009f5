#pragma once
/// \file lti/realization.hpp
/// Between transfer functions and state space: controllable canonical
/// realization of a proper G(s), the SISO transfer function of (A, B, C, D),
/// controllability / observability tests and minimal realization by
/// orthogonal (Krylov / staircase) reduction.

#include "flexinv/lti/state_space.hpp"
#include "flexinv/lti/transfer_function.hpp"

#include <Eigen/QR>

namespace flexinv::lti {

/// Controllable canonical realization of a proper G = num/den:
/// with den normalized monic, sⁿ + a_{n-1}sⁿ⁻¹ + … + a₀, A has ones on the
/// superdiagonal and last row −[a₀ … a_{n-1}], B = e_n, C = [c₀ … c_{n-1}]
/// where num/den = D + (c_{n-1}sⁿ⁻¹ + … + c₀)/den, D = b_n/a_n (nonzero for
/// biproper G). Common factors of num and den are kept (the realization is
/// then controllable but not observable). Throws NotApplicable for improper G.
template <class Scalar>
StateSpace<Scalar> to_state_space(const TransferFunction<Scalar>& g) {
  flexinv::detail::require<NotApplicable>(
      g.is_proper(), "to_state_space: G is improper (deg num = ", g.num().degree(),
      " > deg den = ", g.den().degree(),
      "); a state-space realization needs deg num <= deg den");
  const int n = g.den().degree();
  const Vector<Scalar> a = g.den().coefficients() / g.den().leading();
  Vector<Scalar> b = Vector<Scalar>::Zero(n + 1);
  b.head(g.num().degree() + 1) = g.num().coefficients() / g.den().leading();
  const Scalar d = b(n);
  Matrix<Scalar> A = Matrix<Scalar>::Zero(n, n), B = Matrix<Scalar>::Zero(n, 1),
                 C(1, n), D(1, 1);
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1;
  for (int i = 0; i < n; ++i) {
    A(n - 1, i) = -a(i);
    C(0, i) = b(i) - d * a(i);
  }
  if (n > 0) B(n - 1, 0) = 1;
  D(0, 0) = d;
  return StateSpace<Scalar>(std::move(A), std::move(B), std::move(C), std::move(D));
}

namespace detail {

/// Monic characteristic polynomial det(sI − A) from the eigenvalues of the
/// balanced A.
template <class Scalar>
Polynomial<Scalar> char_poly(Matrix<Scalar> a) {
  if (a.rows() == 0) return Polynomial<Scalar>::constant(Scalar(1));
  lti::balance(a);
  Eigen::EigenSolver<Matrix<Scalar>> es(a, false);
  flexinv::detail::require<SolverError>(es.info() == Eigen::Success,
                                        "char_poly: eigenvalue iteration did not converge (n = ",
                                        a.rows(), ")");
  return Polynomial<Scalar>::from_roots(es.eigenvalues(), Scalar(1),
                                        Scalar(1e4) * Tolerances<Scalar>::eps);
}

/// Orthonormal basis of the Krylov space span{B, AB, A²B, …} (the
/// controllable subspace), built block by block with two passes of
/// Gram–Schmidt and a rank-revealing QR on each new block: a direction is
/// kept when its norm after orthogonalization exceeds tol·scale, with scale
/// = max(‖A‖, ‖B‖) (Frobenius norms).
template <class Scalar>
Matrix<Scalar> krylov_basis(const Matrix<Scalar>& a, const Matrix<Scalar>& b, Scalar tol) {
  const Eigen::Index n = a.rows();
  const Scalar scale = std::max(a.norm(), b.norm());
  Matrix<Scalar> V(n, 0);
  if (n == 0 || scale == Scalar(0)) return V;
  Matrix<Scalar> W = b;
  while (V.cols() < n && W.cols() > 0) {
    for (int pass = 0; pass < 2; ++pass) W -= V * (V.transpose() * W);
    Eigen::ColPivHouseholderQR<Matrix<Scalar>> qr(W);
    Eigen::Index r = 0;
    const auto& R = qr.matrixR();
    for (Eigen::Index i = 0; i < std::min(W.rows(), W.cols()); ++i)
      if (std::abs(R(i, i)) > tol * scale) ++r;
    r = std::min<Eigen::Index>(r, n - V.cols());
    if (r == 0) break;
    Matrix<Scalar> Q = qr.householderQ() * Matrix<Scalar>::Identity(n, r);
    for (int pass = 0; pass < 2; ++pass) Q -= V * (V.transpose() * Q);
    // Re-normalize (Q is orthonormal up to rounding against V).
    Eigen::HouseholderQR<Matrix<Scalar>> q2(Q);
    Q = q2.householderQ() * Matrix<Scalar>::Identity(n, r);
    Matrix<Scalar> Vn(n, V.cols() + r);
    Vn << V, Q;
    V = std::move(Vn);
    W = a * Q;
  }
  return V;
}

template <class Scalar>
Scalar default_rank_tol() {
  return std::pow(Tolerances<Scalar>::eps, Scalar(0.75));
}

}  // namespace detail

/// Transfer function C(sI − A)⁻¹B + D of a SISO system. den = det(sI − A)
/// (from the eigenvalues of the balanced A); num from the identity
/// det(sI − A + k·BC) = det(sI − A)(1 + k·C(sI − A)⁻¹B) with k scaling BC to
/// the size of A, plus D·den. Numerator coefficients below `tol` relative
/// (scaled by ρ = spectral radius of A, see Polynomial::trimmed) are dropped.
/// Throws DimensionError unless SISO.
template <class Scalar>
TransferFunction<Scalar> to_transfer_function(const StateSpace<Scalar>& ss,
                                              Scalar tol = Scalar(1e-9)) {
  ss.validate();
  flexinv::detail::require<DimensionError>(
      ss.is_siso(), "to_transfer_function: system must be SISO (got ", ss.outputs(), " outputs, ",
      ss.inputs(), " inputs); select one channel with to_transfer_function(ss, i, j)");
  const Eigen::Index n = ss.states();
  const Scalar d = ss.D(0, 0);
  if (n == 0) return TransferFunction<Scalar>(Polynomial<Scalar>::constant(d),
                                              Polynomial<Scalar>::constant(Scalar(1)));
  const Polynomial<Scalar> den = detail::char_poly<Scalar>(ss.A);
  const Matrix<Scalar> bc = ss.B * ss.C;
  const Scalar nbc = bc.norm();
  Vector<Scalar> num = d * den.coefficients();
  if (nbc > Scalar(0)) {
    const Scalar na = ss.A.norm();
    const Scalar k = na > Scalar(0) ? na / nbc : Scalar(1);
    const Polynomial<Scalar> pk = detail::char_poly<Scalar>(Matrix<Scalar>(ss.A - k * bc));
    for (Eigen::Index i = 0; i < n; ++i) num(i) += (pk[int(i)] - den[int(i)]) / k;
    // The s^(n-1) coefficient is exactly C·B + D·a_{n-1} (trace identity).
    num(n - 1) = (ss.C * ss.B)(0, 0) + d * den[int(n - 1)];
  }
  Scalar rho = 0;
  const CVector<Scalar> poles = den.roots();
  for (Eigen::Index i = 0; i < n; ++i) rho = std::max(rho, std::abs(poles(i)));
  if (rho == Scalar(0)) rho = 1;
  Polynomial<Scalar> p(num);
  if (d == Scalar(0)) p = p.trimmed(tol, rho);
  return TransferFunction<Scalar>(p, den);
}

/// Transfer function from input j to output i of a MIMO system.
template <class Scalar>
TransferFunction<Scalar> to_transfer_function(const StateSpace<Scalar>& ss, Eigen::Index i,
                                              Eigen::Index j, Scalar tol = Scalar(1e-9)) {
  flexinv::detail::require<DimensionError>(i >= 0 && i < ss.outputs(),
                                           "to_transfer_function: output index i = ", i,
                                           " out of range [0, ", ss.outputs(), ")");
  flexinv::detail::require<DimensionError>(j >= 0 && j < ss.inputs(),
                                           "to_transfer_function: input index j = ", j,
                                           " out of range [0, ", ss.inputs(), ")");
  StateSpace<Scalar> sub(ss.A, ss.B.col(j), ss.C.row(i), ss.D.block(i, j, 1, 1));
  return to_transfer_function(sub, tol);
}

/// [B, AB, …, Aⁿ⁻¹B] (for display and small checks; its rank is ill-conditioned,
/// is_controllable uses the orthogonal Krylov basis instead).
template <class Scalar>
Matrix<Scalar> controllability_matrix(const Matrix<Scalar>& a, const Matrix<Scalar>& b) {
  flexinv::detail::require<DimensionError>(a.rows() == a.cols() && b.rows() == a.rows(),
                                           "controllability_matrix: A must be n x n and B n x m "
                                           "(got A ", a.rows(), "x", a.cols(), ", B ", b.rows(),
                                           "x", b.cols(), ")");
  const Eigen::Index n = a.rows(), m = b.cols();
  Matrix<Scalar> K(n, n * m);
  Matrix<Scalar> blk = b;
  for (Eigen::Index k = 0; k < n; ++k) {
    K.middleCols(k * m, m) = blk;
    blk = a * blk;
  }
  return K;
}

/// [C; CA; …; CAⁿ⁻¹].
template <class Scalar>
Matrix<Scalar> observability_matrix(const Matrix<Scalar>& a, const Matrix<Scalar>& c) {
  return controllability_matrix<Scalar>(a.transpose(), c.transpose()).transpose();
}

/// Dimension of the controllable subspace of (A, B) (orthogonal Krylov basis,
/// directions below tol·max(‖A‖,‖B‖) dropped).
template <class Scalar>
Eigen::Index controllable_dimension(const StateSpace<Scalar>& ss,
                                    Scalar tol = detail::default_rank_tol<Scalar>()) {
  return detail::krylov_basis<Scalar>(ss.A, ss.B, tol).cols();
}

/// True if (A, B) is controllable.
template <class Scalar>
bool is_controllable(const StateSpace<Scalar>& ss,
                     Scalar tol = detail::default_rank_tol<Scalar>()) {
  return controllable_dimension(ss, tol) == ss.states();
}

/// True if (A, C) is observable.
template <class Scalar>
bool is_observable(const StateSpace<Scalar>& ss,
                   Scalar tol = detail::default_rank_tol<Scalar>()) {
  return detail::krylov_basis<Scalar>(ss.A.transpose(), ss.C.transpose(), tol).cols() ==
         ss.states();
}

/// A minimal realization with the same transfer matrix: the controllable part
/// (orthogonal projection on the Krylov space of (A, B)), then its observable
/// part (same on (Aᵀ, Cᵀ)). Orthogonal transformations only; `tol` as in
/// controllable_dimension (default eps^(3/4) ≈ 2e-12 for double).
template <class Scalar>
StateSpace<Scalar> minimal_realization(const StateSpace<Scalar>& ss,
                                       Scalar tol = detail::default_rank_tol<Scalar>()) {
  ss.validate();
  flexinv::detail::require_positive("minimal_realization: tol", tol);
  // Controllable part.
  const Matrix<Scalar> Vc = detail::krylov_basis<Scalar>(ss.A, ss.B, tol);
  Matrix<Scalar> A1 = Vc.transpose() * ss.A * Vc, B1 = Vc.transpose() * ss.B, C1 = ss.C * Vc;
  // Observable part of the controllable part.
  const Matrix<Scalar> Vo = detail::krylov_basis<Scalar>(A1.transpose(), C1.transpose(), tol);
  Matrix<Scalar> A2 = Vo.transpose() * A1 * Vo, B2 = Vo.transpose() * B1, C2 = C1 * Vo;
  return StateSpace<Scalar>(std::move(A2), std::move(B2), std::move(C2), ss.D);
}

}  // namespace flexinv::lti
