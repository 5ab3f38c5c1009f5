#pragma once
/// \file model/lumped.hpp
/// The two-link case only (TwoLinkLumpedArm; `LumpedArm` is kept as an alias):
/// a two-link planar arm with a rigid first link and a flexible forearm of n_e
/// assumed modes, given directly by its lumped coefficients (the form of the
/// FLEXARM model of De Luca, Lanari, Lucibello, Panzieri & Ulivi, CDC 1990,
/// restated by Gaz, Cristofaro, Palumbo & De Luca, CDC 2022). With
/// q = (θ1, θ2, δ1 … δ_ne), hδ = Σ h_i δ_i:
///
///     b11 = J1 + J2 + 2 h3 cos θ2 − 2 hδ sin θ2,   b12 = J2 + h3 cos θ2 − hδ sin θ2,
///     b1,2+i = h_i cos θ2,   b22 = J2,   b2,2+i = 0,   B_δδ = I,
///     K = diag(0, 0, ω_i²),  D = diag(0, 0, 2 ζ_i ω_i),
///     G = [1 0; 0 1; 0 φ_i'(0)],   y = (θ1, θ2 + Σ φ_i(ℓ2)/ℓ2 δ_i).
///
/// c(q, q̇) comes from the Euler–Lagrange equations of T = ½ q̇ᵀ B q̇, written
/// out once (recursive_forces_t) and checked against the Christoffel symbols
/// of B by dual numbers (detail/christoffel.hpp) and against finite
/// differences of T.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/model/detail/christoffel.hpp"

#include <cmath>
#include <numbers>

namespace flexinv::model {

/// Lumped coefficients of a two-link arm with a flexible forearm.
struct TwoLinkLumpedArmParameters {
  double J1 = 0;               ///< b11 − b12 at θ2 = π/2, δ = 0 (kg m²)
  double J2 = 0;               ///< forearm inertia about joint 2, b22 (kg m²)
  double h3 = 0;               ///< coupling of the two rigid links, × cos θ2 (kg m²)
  VectorXd h;                  ///< coupling of joint 1 with mode i, × cos θ2
  VectorXd frequency_hz;       ///< f_i of the modes with the joints held (Hz); ω_i = 2π f_i
  VectorXd damping_ratio;      ///< ζ_i ≥ 0 (D_ii = 2 ζ_i ω_i)
  VectorXd slope_at_base;      ///< φ_i'(0): joint-2 torque on mode i (zeros give G = [I; 0])
  VectorXd tip;                ///< φ_i(ℓ2): mode i at the forearm tip (m per unit δ_i)
  double l1 = 0;               ///< first (rigid) link length (m)
  double l2 = 0;               ///< forearm length (m)
  InertiaForm inertia_form = InertiaForm::full;  ///< full B(q) (default) or B(θ, 0)

  /// Number of forearm modes n_e.
  int modes() const { return static_cast<int>(h.size()); }
  /// Throws InvalidArgument / DimensionError naming the first bad entry.
  void validate() const;
};

/// The lumped two-link model (exactly two joints; an N-link arm is
/// model::Manipulator, built from beams). Invariant: parameters() passed
/// validate().
class TwoLinkLumpedArm : public detail::LagrangianModel<TwoLinkLumpedArm> {
 public:
  /// Validates `p` (throws on bad parameters).
  explicit TwoLinkLumpedArm(TwoLinkLumpedArmParameters p) : p_(std::move(p)) {
    p_.validate();
    omega_ = p_.frequency_hz * (2.0 * std::numbers::pi);
  }

  int joints() const override { return 2; }
  int deformations() const override { return p_.modes(); }

  /// The coefficients this model was built from.
  const TwoLinkLumpedArmParameters& parameters() const { return p_; }
  /// Modal angular frequencies ω_i = 2π f_i (rad/s).
  const VectorXd& omega() const { return omega_; }

  /// B(q) on any Scalar (doubles, duals); see the file comment.
  template <class S>
  Matrix<S> inertia_t(const Vector<S>& q) const {
    using std::cos, std::sin;
    const Eigen::Index n = dofs();
    const S c2 = cos(q(1));
    const S s2 = sin(q(1));
    S hd = S(0.0);
    if (p_.inertia_form == InertiaForm::full)
      for (int i = 0; i < p_.modes(); ++i) hd += p_.h(i) * q(2 + i);
    Matrix<S> b = Matrix<S>::Zero(n, n);
    b(0, 0) = p_.J1 + p_.J2 + 2.0 * p_.h3 * c2 - 2.0 * hd * s2;
    b(0, 1) = p_.J2 + p_.h3 * c2 - hd * s2;
    b(1, 0) = b(0, 1);
    b(1, 1) = S(p_.J2);
    for (int i = 0; i < p_.modes(); ++i) {
      b(0, 2 + i) = p_.h(i) * c2;
      b(2 + i, 0) = b(0, 2 + i);
      b(2 + i, 2 + i) = S(1.0);
    }
    return b;
  }

  /// inertia_t<double>(q) written into b (no allocation once b is dofs × dofs).
  void inertia_into(const VectorXd& q, MatrixXd& b) const override {
    check_q("q", q);
    const Eigen::Index n = dofs();
    const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
    double hd = 0.0;
    if (p_.inertia_form == InertiaForm::full)
      for (int i = 0; i < p_.modes(); ++i) hd += p_.h(i) * q(2 + i);
    b.setZero(n, n);
    b(0, 0) = p_.J1 + p_.J2 + 2.0 * p_.h3 * c2 - 2.0 * hd * s2;
    b(0, 1) = p_.J2 + p_.h3 * c2 - hd * s2;
    b(1, 0) = b(0, 1);
    b(1, 1) = p_.J2;
    for (int i = 0; i < p_.modes(); ++i) {
      b(0, 2 + i) = p_.h(i) * c2;
      b(2 + i, 0) = b(0, 2 + i);
      b(2 + i, 2 + i) = 1.0;
    }
  }

  /// Kinetic energy T = ½ q̇ᵀ B(q) q̇ on any Scalar, written out from the
  /// entries of B (file comment) without forming it; bias_t takes the
  /// Euler–Lagrange forces from it.
  template <class S>
  S kinetic_energy_t(const Vector<S>& q, const Vector<S>& qd) const {
    using std::cos, std::sin;
    const S c2 = cos(q(1)), s2 = sin(q(1));
    S hd = S(0.0), hdd = S(0.0), dd = S(0.0);
    for (int i = 0; i < p_.modes(); ++i) {
      if (p_.inertia_form == InertiaForm::full) hd += p_.h(i) * q(2 + i);
      hdd += p_.h(i) * qd(2 + i);
      dd += qd(2 + i) * qd(2 + i);
    }
    const S w1 = qd(0), w2 = qd(1);
    const S b11 = p_.J1 + p_.J2 + 2.0 * p_.h3 * c2 - 2.0 * hd * s2;
    const S b12 = p_.J2 + p_.h3 * c2 - hd * s2;
    return 0.5 * (b11 * w1 * w1 + 2.0 * b12 * w1 * w2 + p_.J2 * w2 * w2 + dd) +
           w1 * c2 * hdd;
  }

  /// B(q) q̈ + c(q, q̇) on any Scalar, written out from the Euler–Lagrange
  /// equations of kinetic_energy_t (p = ∂T/∂q̇, F = ṗ − ∂T/∂q; about 60
  /// operations). Checked against the energy route and the Christoffel form of
  /// B in tests/model/flexarm.cpp; used by bias_t and the Jacobians.
  template <class S>
  Vector<S> recursive_forces_t(const Vector<S>& q, const Vector<S>& qd,
                               const Vector<S>& qdd) const {
    Vector<S> f(dofs());
    recursive_forces_into(q, qd, qdd, f);
    return f;
  }
  /// recursive_forces_t written into f (resized to dofs(); no allocation
  /// once f has that size).
  template <class S>
  void recursive_forces_into(const Vector<S>& q, const Vector<S>& qd, const Vector<S>& qdd,
                             Vector<S>& f) const {
    using std::cos, std::sin;
    const bool full = p_.inertia_form == InertiaForm::full;
    const S c2 = cos(q(1)), s2 = sin(q(1));
    S hd = S(0.0), hv = S(0.0), ha = S(0.0);  // Σ h_i δ_i (full only), Σ h_i δ̇_i, Σ h_i δ̈_i
    for (int i = 0; i < p_.modes(); ++i) {
      if (full) hd += p_.h(i) * q(2 + i);
      hv += p_.h(i) * qd(2 + i);
      ha += p_.h(i) * qdd(2 + i);
    }
    const S hdot = full ? hv : S(0.0);  // d/dt of hd
    const S w1 = qd(0), w2 = qd(1), a1 = qdd(0), a2 = qdd(1);
    const S b11 = p_.J1 + p_.J2 + 2.0 * p_.h3 * c2 - 2.0 * hd * s2;
    const S b12 = p_.J2 + p_.h3 * c2 - hd * s2;
    // ∂b/∂θ2 and the total time derivatives of b11, b12
    const S b11p = -2.0 * p_.h3 * s2 - 2.0 * hd * c2, b12p = -(p_.h3 * s2) - hd * c2;
    const S b11d = b11p * w2 - 2.0 * hdot * s2, b12d = b12p * w2 - hdot * s2;
    f.resize(dofs());
    f(0) = b11 * a1 + b12 * a2 + c2 * ha + b11d * w1 + b12d * w2 - s2 * w2 * hv;
    const S dT_dtheta2 = 0.5 * b11p * w1 * w1 + b12p * w1 * w2 - w1 * s2 * hv;
    f(1) = b12 * a1 + p_.J2 * a2 + b12d * w1 - dT_dtheta2;
    const S dT_ddelta = full ? -(s2 * (w1 * w1 + w1 * w2)) : S(0.0);  // × h_i
    for (int i = 0; i < p_.modes(); ++i)
      f(2 + i) = qdd(2 + i) + p_.h(i) * (a1 * c2 - w1 * s2 * w2) - p_.h(i) * dT_ddelta;
  }
  /// Always applies (both inertia forms are written out).
  bool recursive_forces_apply() const { return true; }
  /// recursive_forces_into at every column of a grid (q, q̇, q̈ are dofs ×
  /// samples; f is resized to match): the same formula in one pass over the
  /// samples on plain doubles, without a vector per sample, for the residual
  /// of the inversion methods (DeformationDynamics::residuals).
  void recursive_forces_grid(const MatrixXd& q, const MatrixXd& qd, const MatrixXd& qdd, MatrixXd& f) const {
    const Eigen::Index n = dofs(), cols = q.cols();
    f.resize(n, cols);
    const int modes = p_.modes();
    const bool full = p_.inertia_form == InertiaForm::full;
    const double j1 = p_.J1, j2 = p_.J2, h3 = p_.h3;
    const double* h = p_.h.data();
    for (Eigen::Index j = 0; j < cols; ++j) {
      const double* x = q.data() + j * n;
      const double* v = qd.data() + j * n;
      const double* a = qdd.data() + j * n;
      double* out = f.data() + j * n;
      const double c2 = std::cos(x[1]), s2 = std::sin(x[1]);
      double hd = 0.0, hv = 0.0, ha = 0.0;
      for (int i = 0; i < modes; ++i) {
        hd += h[i] * x[2 + i];
        hv += h[i] * v[2 + i];
        ha += h[i] * a[2 + i];
      }
      if (!full) hd = 0.0;
      const double hdot = full ? hv : 0.0;
      const double w1 = v[0], w2 = v[1], a1 = a[0], a2 = a[1];
      const double b11 = j1 + j2 + 2.0 * h3 * c2 - 2.0 * hd * s2;
      const double b12 = j2 + h3 * c2 - hd * s2;
      const double b11p = -2.0 * h3 * s2 - 2.0 * hd * c2, b12p = -(h3 * s2) - hd * c2;
      const double b11d = b11p * w2 - 2.0 * hdot * s2, b12d = b12p * w2 - hdot * s2;
      out[0] = b11 * a1 + b12 * a2 + c2 * ha + b11d * w1 + b12d * w2 - s2 * w2 * hv;
      const double dT_dtheta2 = 0.5 * b11p * w1 * w1 + b12p * w1 * w2 - w1 * s2 * hv;
      out[1] = b12 * a1 + j2 * a2 + b12d * w1 - dT_dtheta2;
      const double dT_ddelta = full ? -(s2 * (w1 * w1 + w1 * w2)) : 0.0;
      const double common = a1 * c2 - w1 * s2 * w2 - dT_ddelta;
      for (int i = 0; i < modes; ++i) out[2 + i] = a[2 + i] + h[i] * common;
    }
  }

  MatrixXd stiffness() const override {
    MatrixXd k = MatrixXd::Zero(dofs(), dofs());
    k.diagonal().tail(p_.modes()) = omega_.array().square().matrix();
    return k;
  }
  MatrixXd damping() const override {
    MatrixXd d = MatrixXd::Zero(dofs(), dofs());
    d.diagonal().tail(p_.modes()) = 2.0 * p_.damping_ratio.cwiseProduct(omega_);
    return d;
  }
  MatrixXd input_map() const override {
    MatrixXd g = MatrixXd::Zero(dofs(), 2);
    g(0, 0) = 1.0;
    g(1, 1) = 1.0;
    g.col(1).tail(p_.modes()) = p_.slope_at_base;
    return g;
  }
  /// y = (θ1, θ2 + Σ φ_i(ℓ2)/ℓ2 δ_i): joint 1 and the forearm tip angle
  /// relative to link 1 (De Luca, Panzieri & Ulivi, eq. (21)).
  MatrixXd output_map() const override {
    MatrixXd phi = MatrixXd::Zero(2, dofs());
    phi(0, 0) = 1.0;
    phi(1, 1) = 1.0;
    phi.row(1).tail(p_.modes()) = p_.tip.transpose() / p_.l2;
    return phi;
  }
  /// Joint (motor) angles (θ1, θ2 + Σ φ_i'(0) δ_i) = Gᵀ q: the second is the
  /// angle of the forearm's base tangent, which an encoder on joint 2 reads.
  MatrixXd joint_angle_map() const { return input_map().transpose(); }
  /// Planar tip position (x, y) in m: ℓ1 (cos θ1, sin θ1) + R(θ1 + θ2) (ℓ2, Σ φ_i(ℓ2) δ_i).
  Eigen::Vector2d tip_position(const VectorXd& q) const {
    check_q("q", q);
    const double w = p_.tip.dot(q.tail(p_.modes()));
    const double a = q(0) + q(1);
    return {p_.l1 * std::cos(q(0)) + p_.l2 * std::cos(a) - w * std::sin(a),
            p_.l1 * std::sin(q(0)) + p_.l2 * std::sin(a) + w * std::cos(a)};
  }

 private:
  TwoLinkLumpedArmParameters p_;
  VectorXd omega_;
};

// Compiled once in src/model/lagrangian.cpp (compile time, docs/build.md).
extern template class detail::LagrangianModel<TwoLinkLumpedArm>;

/// Former names, kept as aliases: the lumped model is the two-link case.
using LumpedArm = TwoLinkLumpedArm;
using LumpedArmParameters = TwoLinkLumpedArmParameters;

inline void TwoLinkLumpedArmParameters::validate() const {
  using flexinv::detail::message;
  flexinv::detail::require_positive("lumped arm J1", J1);
  flexinv::detail::require_positive("lumped arm J2", J2);
  flexinv::detail::require_finite("lumped arm h3", h3);
  flexinv::detail::require_positive("lumped arm l1", l1);
  flexinv::detail::require_positive("lumped arm l2", l2);
  flexinv::detail::require<InvalidArgument>(
      modes() >= 1, "lumped arm h must have one entry per forearm mode (got 0 modes); give at least one");
  const char* hint = "give one entry per forearm mode, like h";
  flexinv::detail::require_size("lumped arm frequency_hz", frequency_hz.size(), modes(), hint);
  flexinv::detail::require_size("lumped arm damping_ratio", damping_ratio.size(), modes(), hint);
  flexinv::detail::require_size("lumped arm slope_at_base", slope_at_base.size(), modes(), hint);
  flexinv::detail::require_size("lumped arm tip", tip.size(), modes(), hint);
  flexinv::detail::require_all_finite("lumped arm h", h);
  flexinv::detail::require_all_finite("lumped arm slope_at_base", slope_at_base);
  flexinv::detail::require_all_finite("lumped arm tip", tip);
  for (int i = 0; i < modes(); ++i) {
    flexinv::detail::require<InvalidArgument>(
        std::isfinite(frequency_hz(i)) && frequency_hz(i) > 0, "lumped arm frequency_hz[", i,
        "] must be > 0 (got ", frequency_hz(i), ")");
    flexinv::detail::require<InvalidArgument>(
        std::isfinite(damping_ratio(i)) && damping_ratio(i) >= 0, "lumped arm damping_ratio[", i,
        "] must be >= 0 (got ", damping_ratio(i), ")");
  }
  // B(θ, 0) must be positive definite for every θ2: the Schur complement of
  // B_δδ = I leaves det = J1 J2 − (J2 Σh_i² + h3²) cos²θ2 on the joint block.
  const double worst = J1 * J2 - (J2 * h.squaredNorm() + h3 * h3);
  flexinv::detail::require<InvalidArgument>(
      worst > 0,
      message("lumped arm: B(theta, 0) is not positive definite at cos(theta2) = +-1 (J1 J2 - (J2 |h|^2 + "
              "h3^2) = ",
              worst, "); check J1, J2, h3, h"));
}

}  // namespace flexinv::model
