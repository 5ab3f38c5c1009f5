#pragma once
/// \file model/detail/christoffel.hpp
/// Coriolis and centrifugal forces from the inertia matrix alone:
///
///     c_i(q, q̇) = Σ_jk Γ_ijk q̇_j q̇_k,   Γ_ijk = ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i),
///
/// (Christoffel symbols of the first kind of B; De Luca, Panzieri & Ulivi,
/// eq. (2) takes c from the Euler–Lagrange equations of T = ½ q̇ᵀ B(q) q̇). The
/// partial derivatives ∂B/∂q_k come from forward-mode automatic
/// differentiation: a model writes its inertia once, templated on the Scalar,
/// and is evaluated here on dual numbers. Duals nest (Dual<Dual<double>>), so
/// c itself can be differentiated again (linearization).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/model/interface.hpp"

#include <cmath>
#include <type_traits>
#include <vector>

namespace flexinv::model {

/// Which inertia matrix a model uses. `full`: B(θ, δ) as the kinematics give
/// it. `undeformed`: B(θ, 0), the kinetic energy evaluated in the undeformed
/// configuration (De Luca, Panzieri & Ulivi, Assumption 3), so that B and c do
/// not depend on δ.
enum class InertiaForm { full, undeformed };

namespace detail {

// flexinv::model::detail hides flexinv::detail inside flexinv::model; make the
// error helpers (detail::require, ...) visible through it again, for every
// model header.
using namespace flexinv::detail;

/// Forward-mode dual number v + d ε (ε² = 0); T may itself be a Dual.
template <class T>
struct Dual {
  T v{};  ///< value
  T d{};  ///< derivative along the seeded direction

  Dual() = default;
  Dual(const T& value, const T& deriv) : v(value), d(deriv) {}
  /// A constant (zero derivative) from a number or from the inner type.
  template <class U>
    requires std::is_arithmetic_v<U> || std::is_same_v<U, T>
  Dual(const U& x) : v(T(x)), d(T(0)) {}  // NOLINT: implicit on purpose

  Dual& operator+=(const Dual& b) { v += b.v; d += b.d; return *this; }
  Dual& operator-=(const Dual& b) { v -= b.v; d -= b.d; return *this; }
  Dual& operator*=(const Dual& b) { d = d * b.v + v * b.d; v *= b.v; return *this; }
  Dual& operator/=(const Dual& b) { *this = *this / b; return *this; }
  friend Dual operator-(const Dual& a) { return {-a.v, -a.d}; }
  friend Dual operator+(const Dual& a) { return a; }
  friend Dual operator+(const Dual& a, const Dual& b) { return {a.v + b.v, a.d + b.d}; }
  friend Dual operator-(const Dual& a, const Dual& b) { return {a.v - b.v, a.d - b.d}; }
  friend Dual operator*(const Dual& a, const Dual& b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
  friend Dual operator/(const Dual& a, const Dual& b) {
    const T inv = T(1) / b.v;
    return {a.v * inv, (a.d - a.v * inv * b.d) * inv};
  }
  friend bool operator<(const Dual& a, const Dual& b) { return a.v < b.v; }
  friend bool operator>(const Dual& a, const Dual& b) { return a.v > b.v; }
  friend bool operator<=(const Dual& a, const Dual& b) { return a.v <= b.v; }
  friend bool operator>=(const Dual& a, const Dual& b) { return a.v >= b.v; }
  friend bool operator==(const Dual& a, const Dual& b) { return a.v == b.v; }
  friend bool operator!=(const Dual& a, const Dual& b) { return a.v != b.v; }

  friend Dual sin(const Dual& a) { using std::sin, std::cos; return {sin(a.v), a.d * cos(a.v)}; }
  friend Dual cos(const Dual& a) { using std::sin, std::cos; return {cos(a.v), -(a.d * sin(a.v))}; }
  friend Dual exp(const Dual& a) { using std::exp; const T e = exp(a.v); return {e, a.d * e}; }
  friend Dual sqrt(const Dual& a) {
    using std::sqrt;
    const T s = sqrt(a.v);
    return {s, a.d / (T(2) * s)};
  }
  friend Dual abs(const Dual& a) { return a.v < T(0) ? -a : a; }
  friend bool isfinite(const Dual& a) { using std::isfinite; return isfinite(a.v) && isfinite(a.d); }
};

// Mixed arithmetic with plain numbers (any nesting depth).
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator+(const Dual<T>& a, U b) { return {a.v + T(b), a.d}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator+(U b, const Dual<T>& a) { return {T(b) + a.v, a.d}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator-(const Dual<T>& a, U b) { return {a.v - T(b), a.d}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator-(U b, const Dual<T>& a) { return {T(b) - a.v, -a.d}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator*(const Dual<T>& a, U b) { return {a.v * T(b), a.d * T(b)}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator*(U b, const Dual<T>& a) { return {T(b) * a.v, T(b) * a.d}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator/(const Dual<T>& a, U b) { return {a.v / T(b), a.d / T(b)}; }
template <class T, class U> requires std::is_arithmetic_v<U>
Dual<T> operator/(U b, const Dual<T>& a) { return Dual<T>(T(b)) / a; }

/// The derivative part of a dual number.
template <class T>
const T& tangent(const Dual<T>& x) { return x.d; }

/// ∂B/∂q_k for k = 0 … n−1 at q: one forward pass of `inertia` on duals per
/// coordinate. `inertia` is a generic callable Vector<S> → Matrix<S>.
template <class Scalar, class InertiaFn>
std::vector<Matrix<Scalar>> inertia_partials(const InertiaFn& inertia, const Vector<Scalar>& q) {
  using D = Dual<Scalar>;
  const Eigen::Index n = q.size();
  Vector<D> qd(n);
  for (Eigen::Index i = 0; i < n; ++i) qd(i) = D(q(i), Scalar(0));
  std::vector<Matrix<Scalar>> partials(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) {
    qd(k).d = Scalar(1);
    const Matrix<D> b = inertia(qd);
    qd(k).d = Scalar(0);
    Matrix<Scalar>& pk = partials[static_cast<std::size_t>(k)];
    pk.resize(b.rows(), b.cols());
    for (Eigen::Index j = 0; j < b.cols(); ++j)
      for (Eigen::Index i = 0; i < b.rows(); ++i) pk(i, j) = b(i, j).d;
  }
  return partials;
}

/// The Christoffel matrix C(q, q̇), C_ij = Σ_k Γ_ijk q̇_k, so that c = C q̇ and
/// Ḃ − 2C is skew-symmetric.
template <class Scalar>
Matrix<Scalar> christoffel_matrix(const std::vector<Matrix<Scalar>>& partials,
                                  const Vector<Scalar>& qdot) {
  const Eigen::Index n = qdot.size();
  Matrix<Scalar> bdot = Matrix<Scalar>::Zero(n, n);  // Σ_k ∂_k B q̇_k
  Matrix<Scalar> p(n, n);                             // column j: ∂_j B q̇
  for (Eigen::Index k = 0; k < n; ++k) {
    const Matrix<Scalar>& bk = partials[static_cast<std::size_t>(k)];
    bdot += bk * qdot(k);
    p.col(k) = bk * qdot;
  }
  return (bdot + p - p.transpose()) * Scalar(0.5);
}

/// c(q, q̇) = C(q, q̇) q̇ = Ḃ q̇ − ½ ∇_q (q̇ᵀ B q̇), from ∂B/∂q.
template <class Scalar>
Vector<Scalar> christoffel_bias(const std::vector<Matrix<Scalar>>& partials,
                                const Vector<Scalar>& qdot) {
  const Eigen::Index n = qdot.size();
  Vector<Scalar> c = Vector<Scalar>::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Vector<Scalar> bk_qdot = partials[static_cast<std::size_t>(k)] * qdot;
    c += bk_qdot * qdot(k);                           // Ḃ q̇
    c(k) -= Scalar(0.5) * qdot.dot(bk_qdot);          // − ½ q̇ᵀ ∂_k B q̇
  }
  return c;
}

/// Base of the models that write their inertia once as a Scalar template
/// `Matrix<S> Derived::inertia_t<S>(const Vector<S>& q) const` and get inertia(),
/// bias() and the Christoffel matrix from it. Invariant: bias() is exactly the
/// Euler–Lagrange velocity term of T = ½ q̇ᵀ B(q) q̇ (no gravity).
template <class Derived>
class LagrangianModel : public FlexibleModel {
 public:
  /// B(q) (checks the size and finiteness of q).
  MatrixXd inertia(const VectorXd& q) const override {
    check_q("q", q);
    return self().template inertia_t<double>(q);
  }
  /// c(q, q̇) from the Christoffel symbols of B.
  VectorXd bias(const VectorXd& q, const VectorXd& qdot) const override {
    check_q("q", q);
    check_q("qdot", qdot);
    return bias_t<double>(q, qdot);
  }
  /// c(q, q̇) on any Scalar (e.g. duals, to differentiate c itself).
  template <class S>
  Vector<S> bias_t(const Vector<S>& q, const Vector<S>& qdot) const {
    return christoffel_bias<S>(inertia_partials_t<S>(q), qdot);
  }
  /// ∂B/∂q_k, k = 0 … dofs()−1, by automatic differentiation.
  template <class S>
  std::vector<Matrix<S>> inertia_partials_t(const Vector<S>& q) const {
    return inertia_partials<S>([this](const auto& x) { return self().inertia_t(x); }, q);
  }
  /// The Christoffel matrix C(q, q̇) (c = C q̇; Ḃ − 2C skew-symmetric).
  MatrixXd christoffel(const VectorXd& q, const VectorXd& qdot) const {
    check_q("q", q);
    check_q("qdot", qdot);
    return christoffel_matrix<double>(inertia_partials_t<double>(q), qdot);
  }

 protected:
  void check_q(const char* name, const VectorXd& v) const {
    flexinv::detail::require_size(name, v.size(), dofs(),
                                  "pass one entry per coordinate (theta, delta)");
    flexinv::detail::require_all_finite(name, v);
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace detail
}  // namespace flexinv::model

namespace Eigen {
/// Lets Eigen matrices hold flexinv's dual numbers.
template <class T>
struct NumTraits<flexinv::model::detail::Dual<T>> : NumTraits<T> {
  using Real = flexinv::model::detail::Dual<T>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2 * NumTraits<T>::ReadCost,
    AddCost = 2 * NumTraits<T>::AddCost,
    MulCost = 3 * NumTraits<T>::MulCost + NumTraits<T>::AddCost
  };
  static Real epsilon() { return Real(NumTraits<T>::epsilon()); }
  static Real dummy_precision() { return Real(NumTraits<T>::dummy_precision()); }
  static Real highest() { return Real(NumTraits<T>::highest()); }
  static Real lowest() { return Real(NumTraits<T>::lowest()); }
  static int digits10() { return NumTraits<T>::digits10(); }
};
}  // namespace Eigen
