#pragma once
/// \file lti/pole_placement.hpp
/// Single-input pole placement by state feedback, and the servo design of
/// Jetto, Orsini & Romagnoli (sections III and V): state feedback plus an
/// integrator of the tracking error (the internal model of constants), with
/// the closed-loop systems r -> y and r -> u.
///
/// Method of place(): an orthogonal similarity T brings (A, b) to controller
/// Hessenberg form (T^T A T = H upper Hessenberg, T^T b = beta e_1); (A, b) is
/// controllable iff beta and every subdiagonal entry h_{i+1,i} are nonzero.
/// In these coordinates the closed loop H - e_1 g^T differs from H only in its
/// first row, so for each requested pole lambda the rows 2..n of
/// (H - lambda I) x = 0 fix the eigenvector x(lambda) by back substitution
/// (x_n = 1, divisions only by h_{i+1,i}), and the first row gives one linear
/// equation g^T x(lambda) = (H - lambda I)_{1,:} x(lambda). A pole of
/// multiplicity mu adds the equations of the Taylor coefficients of
/// x(lambda) up to order mu - 1; a conjugate pair gives the real and imaginary
/// parts of one complex equation. The n real equations (rows scaled to unit
/// norm) are solved by column-pivoted QR. No controllability matrix or
/// characteristic polynomial coefficients are formed (Ackermann's formula is
/// not used), so orders ~10 with widely spread poles are fine.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/state_space.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <type_traits>
#include <vector>

namespace flexinv::lti {

/// Settings of place().
template <class Scalar = double>
struct PlaceSettings {
  /// (A, b) counts as uncontrollable when beta or a subdiagonal entry of the
  /// controller Hessenberg form is below controllability_tol * ||[A b]||_F.
  /// Default: 1e3 machine epsilons.
  Scalar controllability_tol = Scalar(1e3) * std::numeric_limits<Scalar>::epsilon();
  /// Two requested poles closer than merge_tol * max(1, |p|) are one repeated
  /// pole, and a complex pole's conjugate partner must lie that close to its
  /// conjugate. Default 1e-10.
  Scalar merge_tol = Scalar(1e-10);
};

/// Controller Hessenberg form of a single-input pair: A = T H T^T, b = T e_1 beta.
template <class Scalar = double>
struct ControllerHessenberg {
  Matrix<Scalar> H;  ///< upper Hessenberg
  Matrix<Scalar> T;  ///< orthogonal
  Scalar beta = 0;   ///< T^T b = beta e_1
};

/// Orthogonal reduction of (A, b) (n x n, n x 1) to controller Hessenberg form.
template <class Scalar>
ControllerHessenberg<Scalar> controller_hessenberg(const Matrix<Scalar>& A,
                                                   const Matrix<Scalar>& b) {
  const Eigen::Index n = A.rows();
  flexinv::detail::require<DimensionError>(A.cols() == n, "controller_hessenberg: A must be square (got ",
                                  A.rows(), "x", A.cols(), ")");
  flexinv::detail::require<DimensionError>(b.rows() == n && b.cols() == 1,
                                  "controller_hessenberg: b must be ", n, "x1 (got ", b.rows(),
                                  "x", b.cols(), "); place() handles single-input systems");
  flexinv::detail::require_all_finite("controller_hessenberg: A", A);
  flexinv::detail::require_all_finite("controller_hessenberg: b", b);
  ControllerHessenberg<Scalar> out;
  // Householder P (symmetric, orthogonal) with P b = beta e_1.
  Vector<Scalar> essential(std::max<Eigen::Index>(n - 1, 0));
  Scalar tau = 0, beta = 0;
  Vector<Scalar> bv = b.col(0);
  if (n > 0) bv.makeHouseholder(essential, tau, beta);
  // makeHouseholder yields (I - tau v v^T) b = beta e_1 with v = (1, essential).
  Vector<Scalar> v(n);
  if (n > 0) {
    v(0) = 1;
    v.tail(n - 1) = essential;
  }
  const Matrix<Scalar> P = Matrix<Scalar>::Identity(n, n) - tau * v * v.transpose();
  const Matrix<Scalar> A1 = P * A * P.transpose();
  if (n <= 2) {
    out.H = A1;
    out.T = P.transpose();
  } else {
    Eigen::HessenbergDecomposition<Matrix<Scalar>> hd(A1);
    out.H = hd.matrixH();
    const Matrix<Scalar> Q = hd.matrixQ();  // Q e_1 = e_1
    out.T = P.transpose() * Q;
  }
  for (Eigen::Index j = 0; j + 2 < n; ++j) out.H.col(j).tail(n - j - 2).setZero();
  out.beta = beta;
  return out;
}

namespace detail {

/// Sorted distinct poles (upper half plane for pairs) with multiplicities.
template <class Scalar>
struct PoleGroup {
  std::complex<Scalar> value;
  int multiplicity;
  bool complex_pair;  // value has Im > 0 and stands for itself and its conjugate
};

template <class Scalar>
std::vector<PoleGroup<Scalar>> group_poles(const CVector<Scalar>& poles, Scalar merge_tol) {
  using C = std::complex<Scalar>;
  std::vector<C> p(poles.data(), poles.data() + poles.size());
  auto close = [&](C a, C b) {
    return std::abs(a - b) <= merge_tol * std::max<Scalar>(Scalar(1), std::abs(a));
  };
  std::vector<bool> used(p.size(), false);
  std::vector<PoleGroup<Scalar>> groups;
  // Pair complex poles first; make real poles exactly real.
  std::vector<C> upper, reals;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (used[i]) continue;
    used[i] = true;
    if (std::abs(p[i].imag()) <= merge_tol * std::max<Scalar>(Scalar(1), std::abs(p[i]))) {
      reals.push_back(C(p[i].real(), 0));
      continue;
    }
    std::size_t best = p.size();
    for (std::size_t j = 0; j < p.size(); ++j)
      if (!used[j] && close(std::conj(p[i]), p[j]) &&
          (best == p.size() || std::abs(std::conj(p[i]) - p[j]) <
                                   std::abs(std::conj(p[i]) - p[best])))
        best = j;
    flexinv::detail::require<InvalidArgument>(
        best != p.size(), "place: complex pole ", p[i],
        " has no conjugate partner in poles; complex poles must come in conjugate pairs");
    used[best] = true;
    const C a = p[i].imag() > 0 ? p[i] : std::conj(p[i]);
    const C b = p[best].imag() > 0 ? p[best] : std::conj(p[best]);
    upper.push_back((a + b) / Scalar(2));
  }
  auto merge = [&](const std::vector<C>& list, bool pair) {
    std::vector<bool> taken(list.size(), false);
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (taken[i]) continue;
      int mult = 1;
      for (std::size_t j = i + 1; j < list.size(); ++j)
        if (!taken[j] && close(list[i], list[j])) {
          taken[j] = true;
          ++mult;
        }
      groups.push_back(PoleGroup<Scalar>{list[i], mult, pair});
    }
  };
  merge(reals, false);
  merge(upper, true);
  return groups;
}

}  // namespace detail

/// Row gain K (1 x n) with eig(A - b K) = poles, for single-input (A, b).
/// poles: n values, complex ones in conjugate pairs, repeated values allowed.
/// Throws InvalidArgument when (A, b) is not controllable (the message lists
/// the eigenvalues feedback cannot move) or poles are not conjugate-closed,
/// DimensionError on sizes.
template <class Scalar>
Eigen::Matrix<Scalar, 1, Eigen::Dynamic> place(
    const Matrix<Scalar>& A, const std::type_identity_t<Matrix<Scalar>>& b,
    const std::type_identity_t<CVector<Scalar>>& poles,
    const PlaceSettings<Scalar>& settings = {}) {
  using C = std::complex<Scalar>;
  const Eigen::Index n = A.rows();
  flexinv::detail::require_size("place: poles", poles.size(), n, "one requested pole per state");
  flexinv::detail::require_all_finite("place: poles", poles);
  const ControllerHessenberg<Scalar> ch = controller_hessenberg(A, b);
  const Eigen::Index n_rows = n;
  Matrix<Scalar> Ab(n, n + 1);
  Ab << A, b;
  const Scalar scale = std::max(Ab.norm(), std::numeric_limits<Scalar>::min());
  const Scalar tol = settings.controllability_tol * scale;
  {
    Eigen::Index k = std::abs(ch.beta) <= tol ? 0 : n;
    for (Eigen::Index i = 0; i + 1 < n && k == n; ++i)
      if (std::abs(ch.H(i + 1, i)) <= tol) k = i + 1;
    if (k < n) {
      const Matrix<Scalar> U = ch.H.bottomRightCorner(n - k, n - k);
      const CVector<Scalar> ev = U.eigenvalues();
      std::ostringstream os;
      os.precision(10);
      for (Eigen::Index i = 0; i < ev.size(); ++i) os << (i ? ", " : "") << ev(i);
      throw InvalidArgument(flexinv::detail::message(
          "place: (A, b) is not controllable: the controllable subspace has dimension ", k,
          " of ", n, "; state feedback cannot move the eigenvalue(s) {", os.str(),
          "}; remove the uncontrollable modes (minimal realization) first"));
    }
  }
  if (n == 0) return Eigen::Matrix<Scalar, 1, Eigen::Dynamic>(1, 0);
  const auto groups = detail::group_poles(poles, settings.merge_tol);

  Matrix<Scalar> X(n_rows, n);
  Vector<Scalar> w(n_rows);
  Eigen::Index row = 0;
  const Matrix<Scalar>& H = ch.H;
  for (const auto& g : groups) {
    const C lambda = g.value;
    Matrix<C> R = H.template cast<C>();
    R.diagonal().array() -= lambda;
    std::vector<Vector<C>> xs;  // Taylor coefficients x^[k]
    for (int k = 0; k < g.multiplicity; ++k) {
      Vector<C> x = Vector<C>::Zero(n);
      x(n - 1) = k == 0 ? C(1) : C(0);
      for (Eigen::Index i = n - 2; i >= 0; --i) {
        C s = k == 0 ? C(0) : xs[std::size_t(k - 1)](i + 1);
        for (Eigen::Index j = i + 1; j < n; ++j) s -= R(i + 1, j) * x(j);
        x(i) = s / R(i + 1, i);
      }
      C rhs = R.row(0) * x;
      if (k > 0) rhs -= xs[std::size_t(k - 1)](0);
      xs.push_back(x);
      // one complex equation g^T x = rhs, or its real and imaginary parts
      auto put = [&](const Vector<Scalar>& coeff, Scalar r) {
        const Scalar nrm = coeff.norm();
        X.row(row) = coeff.transpose() / nrm;
        w(row) = r / nrm;
        ++row;
      };
      if (g.complex_pair) {
        put(x.real(), rhs.real());
        put(x.imag(), rhs.imag());
      } else {
        put(x.real(), rhs.real());
      }
    }
  }
  // row == n by construction (sizes were checked).
  const Vector<Scalar> gvec = X.colPivHouseholderQr().solve(w);
  // H - e_1 g^T = T^T (A - b K) T with b = T e_1 beta  =>  K = g^T T^T / beta.
  return (gvec.transpose() * ch.T.transpose()) / ch.beta;
}

/// State feedback plus integrator of the tracking error (Jetto, Orsini &
/// Romagnoli, internal model of constants): gains and closed loops.
///
/// Controller: x_c' = r - y, u = -K_x x_p - k_c x_c, i.e. the pair
/// ([[A, 0], [-C, 0]], [B; -D]) is placed with K = [K_x, k_c]. The reference r
/// enters ONLY through the error integrator (unitary feedback of y, as in the
/// paper's Sigma_fc, eqs. (14)-(15)), so W_ry(0) = 1 whenever the loop is
/// stable, and W_ru(0) = 0 when the plant has a pole at s = 0.
/// Closed-loop state (x_p, x_c); n_p + 1 states.
template <class Scalar = double>
struct ServoDesign {
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> K;          ///< [K_x, k_c], u = -K (x_p, x_c)
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> K_state;    ///< K_x (plant states)
  Scalar k_integral = 0;                               ///< k_c (integrator state)
  StateSpace<Scalar> closed_loop;  ///< r -> (y, u): two outputs, y first
  StateSpace<Scalar> r_to_y;       ///< W_ry (Sigma_fc of eqs. (14)-(15))
  StateSpace<Scalar> r_to_u;       ///< W_ru (Sigma_fu)
};

/// Servo design for a single-input single-output plant with the n_p + 1
/// closed-loop poles `poles` (conjugate pairs). Throws when the augmented pair
/// is not controllable: the plant uncontrollable or with a zero at s = 0.
template <class Scalar>
ServoDesign<Scalar> servo_design(const StateSpace<Scalar>& plant,
                                 const std::type_identity_t<CVector<Scalar>>& poles,
                                 const PlaceSettings<Scalar>& settings = {}) {
  plant.validate();
  flexinv::detail::require<DimensionError>(plant.is_siso(), "servo_design: plant must be SISO (got ",
                                  plant.inputs(), " inputs, ", plant.outputs(), " outputs)");
  const Eigen::Index n = plant.states();
  flexinv::detail::require_size("servo_design: poles", poles.size(), n + 1,
                       "plant states + 1 (the error integrator)");
  Matrix<Scalar> Aa = Matrix<Scalar>::Zero(n + 1, n + 1);
  Aa.topLeftCorner(n, n) = plant.A;
  Aa.bottomLeftCorner(1, n) = -plant.C;
  Matrix<Scalar> Ba(n + 1, 1);
  Ba.topRows(n) = plant.B;
  Ba(n, 0) = -plant.D(0, 0);
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> K;
  try {
    K = place<Scalar>(Aa, Ba, poles, settings);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(flexinv::detail::message(
        "servo_design: ", e.what(),
        " (the plant with an error integrator must be controllable: plant (A, B) controllable "
        "and no plant zero at s = 0)"));
  }
  ServoDesign<Scalar> d;
  d.K = K;
  d.K_state = K.head(n);
  d.k_integral = K(n);
  const Matrix<Scalar> Acl = Aa - Ba * K;
  Matrix<Scalar> Bcl = Matrix<Scalar>::Zero(n + 1, 1);
  Bcl(n, 0) = 1;
  Matrix<Scalar> Cy(1, n + 1);
  Cy << plant.C, Matrix<Scalar>::Zero(1, 1);
  Cy -= plant.D(0, 0) * K;
  const Matrix<Scalar> Cu = -K;
  Matrix<Scalar> Cboth(2, n + 1);
  Cboth << Cy, Cu;
  d.closed_loop = StateSpace<Scalar>(Acl, Bcl, Cboth, Matrix<Scalar>::Zero(2, 1));
  d.r_to_y = StateSpace<Scalar>(Acl, Bcl, Cy, Matrix<Scalar>::Zero(1, 1));
  d.r_to_u = StateSpace<Scalar>(Acl, Bcl, Cu, Matrix<Scalar>::Zero(1, 1));
  return d;
}

// The double instantiations are compiled once, in src/inversion/pseudo.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template Eigen::Matrix<double, 1, Eigen::Dynamic> place<double>(const Matrix<double>&, const Matrix<double>&,
                                                                        const CVector<double>&,
                                                                        const PlaceSettings<double>&);
extern template ServoDesign<double> servo_design<double>(const StateSpace<double>&, const CVector<double>&,
                                                          const PlaceSettings<double>&);

}  // namespace flexinv::lti
