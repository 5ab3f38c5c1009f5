#pragma once
/// \file lti/zeros.hpp
/// Invariant zeros of a state-space system: the finite s where the Rosenbrock
/// pencil [A − sI, B; C, D] loses rank. The pencil is first compressed by
/// orthogonal transformations to a regular one without infinite eigenvalues,
/// then the zeros are ordinary eigenvalues (Emami-Naeini & Van Dooren style
/// deflation, specialised to SISO; square MIMO systems with invertible D use
/// eig(A − B D⁻¹ C)).

#include "flexinv/lti/polynomial.hpp"
#include "flexinv/lti/state_space.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Householder>
#include <Eigen/LU>

namespace flexinv::lti {

namespace detail {

/// Eigenvalues of a real matrix (balanced first), sorted, real ones with
/// exactly zero imaginary part and pairs exactly conjugate.
template <class Scalar>
CVector<Scalar> real_eigenvalues(Matrix<Scalar> a, const char* where) {
  if (a.rows() == 0) return CVector<Scalar>(0);
  lti::balance(a);
  Eigen::EigenSolver<Matrix<Scalar>> es(a, false);
  flexinv::detail::require<SolverError>(es.info() == Eigen::Success, where,
                                        ": eigenvalue iteration did not converge (n = ", a.rows(),
                                        ")");
  CVector<Scalar> ev = es.eigenvalues();
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (std::abs(ev(i).imag()) <= Tolerances<Scalar>::real_root * std::abs(ev(i)))
      ev(i) = std::complex<Scalar>(ev(i).real(), 0);
  sort_complex(ev);
  return ev;
}

}  // namespace detail

/// Options of invariant_zeros.
template <class Scalar = double>
struct ZerosSettings {
  /// A feedthrough d (after a deflation step) within `safety` times its
  /// rounding-error estimate counts as zero (that estimate is propagated
  /// through the deflation steps: ×‖A‖/‖c‖ per step, backward errors eps). Default 10.
  Scalar safety = Scalar(10);
  /// Absolute floor on that test for the normalized d (b, c unit vectors);
  /// default 10·eps.
  Scalar tol = Scalar(10) * Tolerances<Scalar>::eps;
};

/// Invariant zeros of a SISO system, or of a square MIMO system with
/// invertible D. For SISO they are the roots of the numerator of
/// C(sI − A)⁻¹B + D after no cancellation: with A balanced and (b, c, d)
/// normalized, while d is negligible a Householder reflection maps c to
/// γ·e_nᵀ, and the pencil's determinant reduces to γ times that of the
/// (n−1)-state system (A₁₁, b₁, a₂₁, b₂); once d is not negligible the zeros
/// are eig(A − b c / d). Throws NotApplicable if the transfer function is
/// identically zero (every s is then a zero) or for MIMO systems that are
/// not square with invertible D; DimensionError / InvalidArgument via
/// StateSpace::validate.
template <class Scalar>
CVector<Scalar> invariant_zeros(const StateSpace<Scalar>& ss,
                                const ZerosSettings<Scalar>& settings = {}) {
  using std::abs;
  ss.validate();
  flexinv::detail::require_positive("invariant_zeros: settings.tol", settings.tol);
  flexinv::detail::require_positive("invariant_zeros: settings.safety", settings.safety);
  const Scalar tol = settings.tol;
  if (!ss.is_siso()) {
    flexinv::detail::require<NotApplicable>(
        ss.inputs() == ss.outputs(), "invariant_zeros: MIMO systems must be square (got ",
        ss.outputs(), " outputs, ", ss.inputs(),
        " inputs); compute the zeros of each SISO channel or square sub-system");
    Eigen::FullPivLU<Matrix<Scalar>> lu(ss.D);
    lu.setThreshold(std::sqrt(Tolerances<Scalar>::eps));
    flexinv::detail::require<NotApplicable>(
        lu.isInvertible(), "invariant_zeros: for MIMO systems D must be invertible (rank ",
        lu.rank(), " of ", ss.D.rows(),
        "); strictly proper MIMO zeros are not supported, use SISO channels");
    return detail::real_eigenvalues<Scalar>(Matrix<Scalar>(ss.A - ss.B * lu.solve(ss.C)),
                                            "invariant_zeros");
  }
  Matrix<Scalar> A = ss.A;
  const Vector<Scalar> dscale = lti::balance(A);
  Vector<Scalar> b = ss.B.col(0).cwiseQuotient(dscale);
  Vector<Scalar> c = ss.C.row(0).transpose().cwiseProduct(dscale);
  Scalar d = ss.D(0, 0);
  const Scalar a_scale = A.norm() > Scalar(0) ? A.norm() : Scalar(1);
  auto identically_zero = [&](Eigen::Index step) {
    return NotApplicable(flexinv::detail::message(
        "invariant_zeros: the transfer function is identically zero (no input-output path "
        "left after ",
        step, " deflation steps); every s is then a zero. Check B and C"));
  };
  if (b.norm() == Scalar(0) || c.norm() == Scalar(0) || A.rows() == 0) {
    if (d != Scalar(0)) return CVector<Scalar>(0);  // G = D: no finite zeros
    throw identically_zero(0);
  }
  d /= b.norm() * c.norm();
  b.normalize();
  c.normalize();
  const Scalar eps = Tolerances<Scalar>::eps, safety = settings.safety;
  Scalar err_b = eps, err_c = eps, noise_d = 0;  // relative rounding estimates
  for (Eigen::Index step = 0;; ++step) {
    const Eigen::Index n = A.rows();
    // (b, c unit vectors here.) A d at rounding level would only create
    // zeros ~|cᵀb|/|d|, (|cᵀAb|/|d|)^(1/2), ... that lie at infinity.
    if (abs(d) > safety * noise_d + tol)
      return detail::real_eigenvalues<Scalar>(Matrix<Scalar>(A - b * c.transpose() / d),
                                              "invariant_zeros");
    if (n == 1) return CVector<Scalar>(0);  // c b / (s − a): no finite zero
    // Householder reflection H (symmetric, orthogonal) with H c = β e_n, so the
    // output row becomes cᵀH = β e_nᵀ: built on the reversed vector.
    Vector<Scalar> rev = c.reverse();
    Vector<Scalar> essential(n - 1);
    Scalar tau = 0, beta = 0;
    rev.makeHouseholder(essential, tau, beta);
    Vector<Scalar> u(n);
    u(0) = 1;
    u.tail(n - 1) = essential;
    const Vector<Scalar> w = u.reverse();
    const Matrix<Scalar> H = Matrix<Scalar>::Identity(n, n) - tau * w * w.transpose();
    const Matrix<Scalar> At = H * A * H;
    const Vector<Scalar> bt = H * b;
    // det [A − sI, b; cᵀ, d] = ±β det [A₁₁ − sI, b₁; a₂₁, b₂]: an (n−1)-state system.
    A = At.topLeftCorner(n - 1, n - 1);
    c = At.row(n - 1).head(n - 1).transpose();
    b = bt.head(n - 1);
    d = bt(n - 1);
    const Scalar nb = b.norm(), nc = c.norm();
    // Absolute errors: of b and d from H's direction error; of the new c from At.
    const Scalar eb = err_b + err_c + eps;
    const Scalar ec = (eps + err_c) * a_scale;
    if (nb <= safety * eb + tol || nc <= safety * ec + tol * a_scale) {
      // No dynamic path left: G reduces to the constant d (its zeros are the
      // decoupling zeros eig(A − b cᵀ/d)), or to 0.
      if (abs(d) > safety * eb + tol)
        return detail::real_eigenvalues<Scalar>(Matrix<Scalar>(A - b * c.transpose() / d),
                                                "invariant_zeros");
      throw identically_zero(step + 1);
    }
    d /= nb * nc;
    b /= nb;
    c /= nc;
    noise_d = eb / (nb * nc);
    err_b = eb / nb;
    err_c = ec / nc;
  }
}

}  // namespace flexinv::lti
