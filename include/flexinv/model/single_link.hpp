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
  void validate() const {
    flexinv::detail::require_positive("single link length h (m)", length);
    flexinv::detail::require_positive("single link linear density gamma (kg/m)", linear_density);
    flexinv::detail::require_positive("single link flexural rigidity EI (N m^2)", flexural_rigidity);
    flexinv::detail::require_finite("single link payload mass M_p (kg)", payload_mass);
    flexinv::detail::require(payload_mass >= 0, "single link payload mass M_p (kg) must be >= 0 (got ",
                    payload_mass, ")");
    flexinv::detail::require(modes >= 1 && modes <= 1000, "single link modes n must be in [1, 1000] (got ", modes,
                    "); eq. (4) needs at least one flexible mode, and a few describe the arm");
    auto check = [&](const VectorXd& v, const char* name) {
      if (v.size() == 0) return;
      flexinv::detail::require_size(name, v.size(), modes, "give one value per mode or none");
      flexinv::detail::require_all_finite(name, v);
      for (Eigen::Index i = 0; i < v.size(); ++i)
        flexinv::detail::require(v(i) >= 0, name, " must be >= 0 (entry ", i, " is ", v(i), ")");
    };
    check(damping, "single link damping c_i");
    check(damping_ratios, "single link damping_ratios zeta_i");
  }
};

/// The single-link model of Piazzi & Visioli, eqs. (4)–(6). Invariant: parameters
/// valid; the matrices below are built once by the constructor.
class SingleLink {
 public:
  /// Builds M, C, K1, K2, m and Φ(h); throws InvalidArgument on bad parameters.
  explicit SingleLink(SingleLinkParameters p)
      : p_(std::move(p)),
        beam_((p_.validate(), BeamModes::clamped_free(p_.length, p_.linear_density,
                                                      p_.flexural_rigidity, p_.modes))) {
    const int n = p_.modes;
    const double g = p_.linear_density, Mp = p_.payload_mass, h = p_.length;
    phi_h_ = beam_.tip_values();
    M_ = g * MatrixXd::Identity(n, n) + Mp * phi_h_ * phi_h_.transpose();
    c_.resize(n);
    m_.resize(n);
    MatrixXd k1 = MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      const double w = beam_.frequency(i);
      k1(i, i) = g * w * w;
      if (p_.damping.size() == n) c_(i) = p_.damping(i);
      else if (p_.damping_ratios.size() == n) c_(i) = 2 * p_.damping_ratios(i) * g * w;
      else c_(i) = 0;
      m_(i) = g * beam_.integral_x_phi(i) + Mp * h * phi_h_(i);
    }
    K1_ = std::move(k1);
  }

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
                        double theta_ddot) const {
    flexinv::detail::require_size("SingleLink::acceleration: q", q.size(), modes());
    flexinv::detail::require_size("SingleLink::acceleration: qdot", qdot.size(), modes());
    const VectorXd rhs = theta_dot * theta_dot * (M_ * q) - m_ * theta_ddot - c_.cwiseProduct(qdot) -
                         K1_ * q;
    return M_.ldlt().solve(rhs);
  }

  /// Tip position y = h θ + Φ(h) q (eqs. (1)–(2) at x = h).
  double tip_position(double theta, const VectorXd& q) const {
    flexinv::detail::require_size("SingleLink::tip_position: q", q.size(), modes());
    return p_.length * theta + phi_h_.dot(q);
  }

  /// The linearization (A, b, c, d) of eq. (5): 2n states, input δθ, output δy.
  lti::StateSpace<double> state_space() const {
    const int n = modes();
    const auto ldlt = M_.ldlt();
    const MatrixXd MiC = ldlt.solve(MatrixXd(c_.asDiagonal()));
    const MatrixXd MiK = ldlt.solve(K1_);
    const VectorXd Mim = ldlt.solve(m_);
    MatrixXd A = MatrixXd::Zero(2 * n, 2 * n);
    A.topLeftCorner(n, n) = -MiC;
    A.topRightCorner(n, n).setIdentity();
    A.bottomLeftCorner(n, n) = -MiK;
    MatrixXd b(2 * n, 1);
    b.topRows(n) = MiC * Mim;
    b.bottomRows(n) = MiK * Mim;
    MatrixXd c = MatrixXd::Zero(1, 2 * n);
    c.leftCols(n) = phi_h_.transpose();
    MatrixXd d(1, 1);
    d(0, 0) = feedthrough();
    return lti::StateSpace<double>(std::move(A), std::move(b), std::move(c), std::move(d));
  }

  /// d = h − Φ(h) M⁻¹ m = G(∞) of eq. (5).
  double feedthrough() const { return p_.length - phi_h_.dot(M_.ldlt().solve(m_)); }

  /// The state v of eq. (5) from perturbations δq, δq̇, δθ, δθ̇.
  VectorXd state(const VectorXd& dq, const VectorXd& dqdot, double dtheta, double dtheta_dot) const {
    flexinv::detail::require_size("SingleLink::state: dq", dq.size(), modes());
    flexinv::detail::require_size("SingleLink::state: dqdot", dqdot.size(), modes());
    const auto ldlt = M_.ldlt();
    const VectorXd Mim = ldlt.solve(m_);
    VectorXd v(2 * modes());
    v.head(modes()) = dq + Mim * dtheta;
    v.tail(modes()) = dqdot + Mim * dtheta_dot + ldlt.solve(VectorXd(c_.cwiseProduct(dq)));
    return v;
  }

  /// G(s) of eq. (6) at complex s, evaluated from the second-order form
  /// h − s² Φ(h) (M s² + C s + K1)⁻¹ m (n×n complex solve).
  std::complex<double> frequency_response(std::complex<double> s) const {
    const CMatrix<double> P = M_.cast<std::complex<double>>() * (s * s) +
                              MatrixXd(c_.asDiagonal()).cast<std::complex<double>>() * s +
                              K1_.cast<std::complex<double>>();
    const CVector<double> x = P.partialPivLu().solve(m_.cast<std::complex<double>>());
    return p_.length - s * s * (phi_h_.cast<std::complex<double>>().dot(x));
  }

  /// G(s) = b(s)/a(s) of eq. (6), built from zeros(), poles() and the gain d = G(∞)
  /// (b and a then have the leading coefficients d and 1).
  lti::TransferFunction<double> transfer_function() const {
    return lti::TransferFunction<double>::from_zpk(zeros(), poles(), feedthrough());
  }

  /// G(0) = h (static hub rotation moves the unloaded tip rigidly).
  double dc_gain() const { return p_.length; }

  /// Poles of G: eigenvalues of A, sorted by imaginary part, then real part.
  CVector<double> poles() const { return sorted(Eigen::EigenSolver<MatrixXd>(state_space().A).eigenvalues()); }

  /// Zeros of G: eigenvalues of A − b c / d (d ≠ 0 since G is biproper); throws
  /// NotApplicable when |d| is below 1e-12 h (G is then not biproper).
  CVector<double> zeros() const {
    const auto ss = state_space();
    const double d = ss.D(0, 0);
    flexinv::detail::require<NotApplicable>(std::abs(d) > 1e-12 * p_.length,
                                   "SingleLink::zeros: feedthrough d = ", d,
                                   " vanishes, G(s) is not biproper for these parameters");
    const MatrixXd Az = ss.A - ss.B * ss.C / d;
    return sorted(Eigen::EigenSolver<MatrixXd>(Az).eigenvalues());
  }

 private:
  static CVector<double> sorted(CVector<double> v) {
    std::sort(v.data(), v.data() + v.size(), [](const auto& a, const auto& b) {
      return a.imag() != b.imag() ? a.imag() < b.imag() : a.real() < b.real();
    });
    return v;
  }

  SingleLinkParameters p_;
  BeamModes beam_;
  MatrixXd M_, K1_;
  VectorXd c_, m_, phi_h_;
};

}  // namespace flexinv::model
