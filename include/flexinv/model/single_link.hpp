#pragma once
/// \file model/single_link.hpp
/// The single flexible link of Piazzi & Visioli, section II: a uniform clamped-free
/// beam (h, γ, EI) with a payload M_p at the tip, n assumed modes (eq. (3)), the
/// hub position θ as input (ideal hub position control) and the tip position
/// y = h θ + Φ(h) q as output (eqs. (1)–(2)):
///
///     M q̈ + C q̇ + K1 q = θ̇² K2 q − m θ̈                                  (4)
///
/// with M = K2 = γ I + M_p Φ(h)ᵀ Φ(h), C = diag(c_i), K1 = γ diag(ω_i²),
/// m_i = γ ∫ x φ_i dx + M_p h φ_i(h). Its linearization about rest is eq. (5)
/// in the state v = [δq + M⁻¹m δθ; δq̇ + M⁻¹m δθ̇ + M⁻¹C δq]; G(s) = c(sI−A)⁻¹b + d
/// (eq. (6)) equals h − s² Φ(h) (M s² + C s + K1)⁻¹ m.
///
/// Structure worth knowing (see docs/models_single_link.md): the s⁰ and s¹
/// coefficients of b(s) are h times those of a(s), so G(0) = h and, for every
/// parameter choice, Σ 1/z_i = Σ 1/p_j over zeros and poles; undamped models have
/// zeros and poles symmetric about the imaginary axis (±z).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/model/beam.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <complex>
#include <utility>

namespace flexinv::model {

/// Physical parameters of the single link. Invariant (validate()): h, γ, EI > 0;
/// M_p >= 0; modes >= 1; damping (if given) has `modes` entries >= 0, else
/// damping_ratios (if given) has `modes` entries >= 0; all finite.
struct SingleLinkParameters {
  double length = 1.0;             ///< h (m)
  double linear_density = 1.0;     ///< γ (kg/m)
  double flexural_rigidity = 1.0;  ///< EI (N·m²)
  double payload_mass = 0.0;       ///< M_p (kg), point mass at the tip
  int modes = 1;                   ///< n, number of assumed clamped-free modes
  /// c_i of eq. (4) (kg/(m·s) in the units of M), one per mode. Takes precedence
  /// over damping_ratios when not empty.
  VectorXd damping;
  /// ζ_i: c_i = 2 ζ_i γ ω_i (the exact damping ratio of mode i when M_p = 0).
  /// Both empty: undamped.
  VectorXd damping_ratios;

  /// Throws InvalidArgument naming the first bad parameter.
  void validate() const;
};

/// The single-link model of Piazzi & Visioli, eqs. (4)–(6). Invariant: parameters
/// valid; the matrices below are built once by the constructor.
class SingleLink {
 public:
  /// Builds M, C, K1, K2, m and Φ(h); throws InvalidArgument on bad parameters.
  explicit SingleLink(SingleLinkParameters p);

  /// The parameters the model was built from.
  const SingleLinkParameters& parameters() const { return p_; }
  /// The clamped-free modes used (eq. (3)).
  const BeamModes& beam() const { return beam_; }
  /// Number of modes n.
  int modes() const { return p_.modes; }

  /// M of eq. (4) (= K2).
  const MatrixXd& mass_matrix() const { return M_; }
  /// C = diag(c_i) of eq. (4).
  MatrixXd damping_matrix() const { return c_.asDiagonal(); }
  /// c_i, one per mode.
  const VectorXd& damping_coefficients() const { return c_; }
  /// K1 = γ diag(ω_i²) of eq. (4).
  const MatrixXd& stiffness_matrix() const { return K1_; }
  /// K2 of eq. (4) (the centrifugal term θ̇² K2 q); equal to M.
  const MatrixXd& centrifugal_matrix() const { return M_; }
  /// m of eq. (4), the coupling of hub acceleration into the modes.
  const VectorXd& coupling() const { return m_; }
  /// Φ(h) = [φ_1(h) ... φ_n(h)].
  const VectorXd& tip_shape() const { return phi_h_; }

  /// q̈ of the nonlinear eq. (4) for prescribed hub motion θ̇, θ̈.
  VectorXd acceleration(const VectorXd& q, const VectorXd& qdot, double theta_dot,
                        double theta_ddot) const;

  /// Tip position y = h θ + Φ(h) q (eqs. (1)–(2) at x = h).
  double tip_position(double theta, const VectorXd& q) const {
    flexinv::detail::require_size("SingleLink::tip_position: q", q.size(), modes());
    return p_.length * theta + phi_h_.dot(q);
  }

  /// The linearization (A, b, c, d) of eq. (5): 2n states, input δθ, output δy.
  lti::StateSpace<double> state_space() const;

  /// d = h − Φ(h) M⁻¹ m = G(∞) of eq. (5).
  double feedthrough() const;

  /// The state v of eq. (5) from perturbations δq, δq̇, δθ, δθ̇.
  VectorXd state(const VectorXd& dq, const VectorXd& dqdot, double dtheta, double dtheta_dot) const;

  /// G(s) of eq. (6) at complex s, evaluated from the second-order form
  /// h − s² Φ(h) (M s² + C s + K1)⁻¹ m (n×n complex solve).
  std::complex<double> frequency_response(std::complex<double> s) const;

  /// G(s) = b(s)/a(s) of eq. (6), built from zeros(), poles() and the gain d = G(∞)
  /// (b and a then have the leading coefficients d and 1).
  lti::TransferFunction<double> transfer_function() const;

  /// G(0) = h (static hub rotation moves the unloaded tip rigidly).
  double dc_gain() const { return p_.length; }

  /// Poles of G: eigenvalues of A, sorted by imaginary part, then real part.
  CVector<double> poles() const;

  /// Zeros of G: eigenvalues of A − b c / d (d ≠ 0 since G is biproper); throws
  /// NotApplicable when |d| is below 1e-12 h (G is then not biproper).
  CVector<double> zeros() const;

 private:
  static CVector<double> sorted(CVector<double> v);

  SingleLinkParameters p_;
  BeamModes beam_;
  MatrixXd M_, K1_;
  VectorXd c_, m_, phi_h_;
};

}  // namespace flexinv::model
