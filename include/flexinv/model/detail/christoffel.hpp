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
///
/// A model that also writes its kinetic energy T(q, q̇) as a Scalar template
/// (`kinetic_energy_t`, O(dofs) operations for a chain) gets c from the
/// Euler–Lagrange equations of T directly,
///
///     B q̈ + c = d/dt ∂T/∂q̇ − ∂T/∂q,
///
/// with d/dt ∂T/∂q̇_i the mixed coefficient of one nested-dual pass of T and
/// ∂T/∂q_i one single-dual pass: 2 dofs passes of an O(dofs) function, so
/// O(dofs²), where the Christoffel route costs dofs passes of B (O(links ×
/// dofs²) each) plus an O(dofs³) contraction.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/model/interface.hpp"

#include <cmath>
#include <concepts>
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

namespace flexinv::model {
namespace detail {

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

/// B(q) q̈ + c(q, q̇) = d/dt ∂T/∂q̇ − ∂T/∂q from the kinetic energy
/// `kinetic(q, q̇)` (a generic callable on any Scalar): per coordinate i, one
/// pass on Dual<Dual<Scalar>> seeded with (q + ε q̇, q̇ + ε q̈ + η e_i) gives
/// d/dt ∂T/∂q̇_i as its εη coefficient, one pass on Dual<Scalar> seeded with
/// q + ε e_i gives ∂T/∂q_i.
template <class Scalar, class EnergyFn>
Vector<Scalar> lagrangian_forces(const EnergyFn& kinetic, const Vector<Scalar>& q,
                                 const Vector<Scalar>& qdot, const Vector<Scalar>& qddot) {
  using D1 = Dual<Scalar>;
  using D2 = Dual<D1>;
  const Eigen::Index n = q.size();
  const Scalar zero(0.0), one(1.0);
  Vector<D2> qx(n), vx(n);
  Vector<D1> qy(n), vy(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    qx(j) = D2(D1(q(j), zero), D1(qdot(j), zero));
    vx(j) = D2(D1(qdot(j), zero), D1(qddot(j), zero));
    qy(j) = D1(q(j), zero);
    vy(j) = D1(qdot(j), zero);
  }
  Vector<Scalar> f(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    vx(i).v.d = one;
    const D2 t2 = kinetic(qx, vx);
    vx(i).v.d = zero;
    qy(i).d = one;
    const D1 t1 = kinetic(qy, vy);
    qy(i).d = zero;
    f(i) = t2.d.d - t1.d;
  }
  return f;
}

/// Models with a templated kinetic energy `S kinetic_energy_t<S>(q, q̇)`.
template <class M>
concept HasKineticEnergy = requires(const M& m, const Vector<Dual<double>>& q) {
  { m.kinetic_energy_t(q, q) } -> std::convertible_to<Dual<double>>;
};

/// Models with a recursive `Vector<S> recursive_forces_t<S>(q, q̇, q̈)` = B q̈ + c
/// and `bool recursive_forces_apply()`.
template <class M>
concept HasRecursiveForces = requires(const M& m, const Vector<Dual<double>>& q) {
  { m.recursive_forces_t(q, q, q) } -> std::convertible_to<Vector<Dual<double>>>;
  { m.recursive_forces_apply() } -> std::convertible_to<bool>;
};

/// Base of the models that write their inertia once as a Scalar template
/// `Matrix<S> Derived::inertia_t<S>(const Vector<S>& q) const` and get inertia(),
/// bias() and the Christoffel matrix from it. Invariant: bias() is exactly the
/// Euler–Lagrange velocity term of T = ½ q̇ᵀ B(q) q̇ (no gravity).
template <class Derived>
class LagrangianModel : public FlexibleModel {
 public:
  /// B(q) (checks the size and finiteness of q).
  MatrixXd inertia(const VectorXd& q) const override;
  /// c(q, q̇) from the Christoffel symbols of B.
  VectorXd bias(const VectorXd& q, const VectorXd& qdot) const override;
  /// bias(q, q̇) into c: in place through Derived's recursive_forces_into at
  /// q̈ = 0 when it has one (the same operations as bias()).
  void bias_into(const VectorXd& q, const VectorXd& qdot, VectorXd& c) const override;
  /// c(q, q̇) on any Scalar (e.g. duals, to differentiate c itself):
  /// forces_t at q̈ = 0 when Derived has a recursion or a kinetic energy, else
  /// the Christoffel symbols of B.
  template <class S>
  Vector<S> bias_t(const Vector<S>& q, const Vector<S>& qdot) const {
    if constexpr (HasKineticEnergy<Derived> || HasRecursiveForces<Derived>)
      return forces_t<S>(q, qdot, Vector<S>::Zero(q.size()));
    else
      return christoffel_bias_t<S>(q, qdot);
  }
  /// c(q, q̇) from the Christoffel symbols of B (whatever Derived provides).
  template <class S>
  Vector<S> christoffel_bias_t(const Vector<S>& q, const Vector<S>& qdot) const {
    return christoffel_bias<S>(inertia_partials_t<S>(q), qdot);
  }
  /// B(q) q̈ + c(q, q̇) on any Scalar: Derived's recursion when it has one and
  /// it applies, else the Euler–Lagrange forces of Derived's kinetic energy,
  /// else B q̈ + the Christoffel form.
  template <class S>
  Vector<S> forces_t(const Vector<S>& q, const Vector<S>& qdot, const Vector<S>& qddot) const {
    if constexpr (HasRecursiveForces<Derived>)
      if (self().recursive_forces_apply()) return self().recursive_forces_t(q, qdot, qddot);
    if constexpr (HasKineticEnergy<Derived>)
      return energy_forces_t<S>(q, qdot, qddot);
    else
      return self().template inertia_t<S>(q) * qddot + christoffel_bias_t<S>(q, qdot);
  }
  /// B(q) q̈ + c(q, q̇) from Derived's kinetic energy (lagrangian_forces).
  template <class S>
    requires HasKineticEnergy<Derived>
  Vector<S> energy_forces_t(const Vector<S>& q, const Vector<S>& qdot,
                            const Vector<S>& qddot) const {
    return lagrangian_forces<S>(
        [this](const auto& x, const auto& v) { return self().kinetic_energy_t(x, v); }, q, qdot,
        qddot);
  }
  /// ∂(B q̈ + c)/∂q and ∂c/∂q̇ at (q, q̇) with q̈ held, by dual numbers (one
  /// pass of forces_t per column); always available (returns true).
  bool force_derivatives(const VectorXd& q, const VectorXd& qdot, const VectorXd& qddot,
                         MatrixXd& dforces_dq, MatrixXd& dbias_dqdot) const override;
  /// ∂B/∂q_k, k = 0 … dofs()−1, by automatic differentiation.
  template <class S>
  std::vector<Matrix<S>> inertia_partials_t(const Vector<S>& q) const {
    return inertia_partials<S>([this](const auto& x) { return self().inertia_t(x); }, q);
  }
  /// The Christoffel matrix C(q, q̇) (c = C q̇; Ḃ − 2C skew-symmetric).
  MatrixXd christoffel(const VectorXd& q, const VectorXd& qdot) const;

 protected:
  void check_q(const char* name, const VectorXd& v) const {
    flexinv::detail::require_size(name, v.size(), dofs(),
                                  "pass one entry per coordinate (theta, delta)");
    flexinv::detail::require_all_finite(name, v);
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

// The non-template members are defined out of the class (not inline) so that
// `extern template class LagrangianModel<M>;` beside each model (manipulator.hpp,
// lumped.hpp) keeps every consumer from compiling them again: their double
// instantiations live in src/model/lagrangian.cpp (compile time, docs/build.md).

template <class Derived>
MatrixXd LagrangianModel<Derived>::inertia(const VectorXd& q) const {
  check_q("q", q);
  return self().template inertia_t<double>(q);
}

template <class Derived>
VectorXd LagrangianModel<Derived>::bias(const VectorXd& q, const VectorXd& qdot) const {
  check_q("q", q);
  check_q("qdot", qdot);
  return bias_t<double>(q, qdot);
}

template <class Derived>
void LagrangianModel<Derived>::bias_into(const VectorXd& q, const VectorXd& qdot, VectorXd& c) const {
  if constexpr (HasRecursiveForces<Derived> &&
                requires(const Derived& m, const VectorXd& x, VectorXd& out) {
                  m.recursive_forces_into(x, x, x, out);
                }) {
    if (self().recursive_forces_apply()) {
      check_q("q", q);
      check_q("qdot", qdot);
      thread_local VectorXd zero;
      if (zero.size() != q.size()) zero = VectorXd::Zero(q.size());
      self().recursive_forces_into(q, qdot, zero, c);
      return;
    }
  }
  c = bias(q, qdot);
}

template <class Derived>
bool LagrangianModel<Derived>::force_derivatives(const VectorXd& q, const VectorXd& qdot, const VectorXd& qddot,
                                                MatrixXd& dforces_dq, MatrixXd& dbias_dqdot) const {
  check_q("q", q);
  check_q("qdot", qdot);
  check_q("qddot", qddot);
  using D = Dual<double>;
  const Eigen::Index n = q.size();
  dforces_dq.resize(n, n);
  dbias_dqdot.resize(n, n);
  Vector<D> qx(n), vx(n), ax(n), a0(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    qx(i) = D(q(i), 0.0);
    vx(i) = D(qdot(i), 0.0);
    ax(i) = D(qddot(i), 0.0);
    a0(i) = D(0.0, 0.0);
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    qx(k).d = 1.0;
    const Vector<D> fq = forces_t<D>(qx, vx, ax);
    qx(k).d = 0.0;
    vx(k).d = 1.0;
    const Vector<D> fv = forces_t<D>(qx, vx, a0);  // B q̈ does not depend on q̇
    vx(k).d = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      dforces_dq(i, k) = fq(i).d;
      dbias_dqdot(i, k) = fv(i).d;
    }
  }
  return true;
}

template <class Derived>
MatrixXd LagrangianModel<Derived>::christoffel(const VectorXd& q, const VectorXd& qdot) const {
  check_q("q", q);
  check_q("qdot", qdot);
  return christoffel_matrix<double>(inertia_partials_t<double>(q), qdot);
}

}  // namespace detail
}  // namespace flexinv::model

