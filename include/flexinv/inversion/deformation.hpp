#pragma once
/// \file inversion/deformation.hpp
/// The deformation dynamics along a desired tip path (De Luca, Panzieri &
/// Ulivi, eq. (5)), written against model::FlexibleModel:
///
///     B(q) q̈ + c(q, q̇) + D q̇ + K q = G u,   y = Φ q = Φ_θ θ + Φ_δ δ.
///
/// θ is eliminated through the output map (the generalization of eq. (7)):
/// θ = Φ_θ⁻¹ (y − Φ_δ δ). The unactuated part of the equations of motion is
/// A (B q̈ + c + D q̇ + K q) = 0 with A a basis of the left null space of the
/// input map, A G = 0, taken from the SVD of G (any rank-N map). When the
/// joint block G_θ is invertible the basis is normalized to A = [−G_δ G_θ⁻¹, I]
/// (so that for the seed models, G = [I; 0], A = [0, I] and A(...) is exactly
/// the left-hand side of eq. (5), in N·m); otherwise A is the orthonormal SVD
/// basis (rows of unit norm, so e keeps generalized-force units).
/// The residual e = A(...) is the "deformation torque error" of eq. (14)
/// (with ÿ_d and δ̈ as in eq. (5): eq. (5) is what must hold).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/model/detail/christoffel.hpp"
#include "flexinv/model/interface.hpp"

#include <complex>
#include <concepts>
#include <functional>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// Desired tip motion y_d and its first two derivatives at one instant.
struct TipSample {
  VectorXd y;       ///< y_d (rad), outputs().
  VectorXd y_dot;   ///< ẏ_d (rad/s).
  VectorXd y_ddot;  ///< ÿ_d (rad/s²).
};

/// A desired tip path t ↦ (y_d, ẏ_d, ÿ_d); at rest outside its motion interval.
using TipPath = std::function<TipSample(double)>;

/// Link deformation δ and its first two time derivatives at one instant.
struct DeformationSample {
  VectorXd delta;       ///< δ, deformations().
  VectorXd delta_dot;   ///< δ̇.
  VectorXd delta_ddot;  ///< δ̈.
};

/// A deformation history t ↦ (δ, δ̇, δ̈), as computed by one of the methods.
using DeformationPath = std::function<DeformationSample(double)>;

/// A tip path sampled on a grid: outputs × samples, column j at sample j.
struct TipGrid {
  MatrixXd y;       ///< y_d (rad).
  MatrixXd y_dot;   ///< ẏ_d (rad/s).
  MatrixXd y_ddot;  ///< ÿ_d (rad/s²).
};

/// Generalized coordinates on the reference: q = (θ, δ), q̇, q̈.
struct ConfigurationSample {
  VectorXd q;      ///< (θ, δ).
  VectorXd qdot;   ///< (θ̇, δ̇).
  VectorXd qddot;  ///< (θ̈, δ̈).
};

/// Constant-coefficient linearization of the deformation dynamics about a
/// joint configuration θ̄ (eqs. (9)–(10)): e ≈ mass δ̈ + damping δ̇ +
/// stiffness δ + f, with mass = B̄ = A B(θ̄) S_δ (= B_δδ − B_θδᵀ(θ̄) Φ_e for
/// the seed models), damping = A D S_δ, stiffness = A K S_δ, where
/// S_δ = ∂q/∂δ at fixed y = [−Φ_θ⁻¹ Φ_δ; I].
struct LinearDeformation {
  MatrixXd mass;       ///< B̄.
  MatrixXd damping;    ///< D̄.
  MatrixXd stiffness;  ///< K̄.
  /// The zeros z of the zero dynamics: the finite roots of the damped
  /// quadratic eigenproblem det(B̄ z² + D̄ z + K̄) = 0, ordered by |Re z|
  /// ascending (slowest decay first). The unstable ones force the preaction,
  /// the stable ones the discharge; each tail decays as e^{−|Re z| |t|}.
  std::vector<std::complex<double>> zeros;
  /// |z| of those zeros, ascending.
  std::vector<double> zero_magnitudes;
  /// Smallest |Re z| over the zeros (1/s): the slowest tail of the stable
  /// inversion decays as e^{−min_decay |t|}; 0 if a zero lies on the imaginary axis.
  double min_decay = 0.0;
  /// The zero with the smallest |Re z| (0 if there is none).
  std::complex<double> slowest_zero{0.0, 0.0};
};

/// "−0.96 ± 61.1i (Re z/|z| = 0.016)" or "−25.3 (real)": a zero for messages.
std::string describe_zero(std::complex<double> z);

/// Verdict of the window check (detail::window_verdict): whether the window
/// [−Δ, T + Δ] is long enough and, when it is not, why.
struct WindowVerdict {
  bool ok = false;              ///< Measured wrap error within the tolerance.
  double required_side = 0.0;   ///< Δ (s) for e^{−min_decay Δ} <= wrap tolerance; ∞ if min_decay = 0.
  bool longer_delta_helps = true;  ///< false: the slowest zero is too close to the imaginary axis.
  std::string message;          ///< Empty when ok; otherwise names the slowest zero and what to do.
};

/// How an iterative deformation method (FFT, ILC, regulation) ended.
enum class DeformationStatus {
  converged,       ///< The stopping test of the method held.
  diverged,        ///< Residual grew beyond the divergence factor, became
                   ///< non-finite, or the deformation left the model's validity.
  max_iterations,  ///< The iteration cap was reached first.
};

/// The name before session 4 (kept so existing code compiles; prefer DeformationStatus).
using StopReason = DeformationStatus;

/// "converged", "diverged" or "max_iterations".
const char* to_string(DeformationStatus status);

}  // namespace flexinv::inversion

namespace flexinv::detail {
/// e += a f for a thin a (rows × inner, a few entries) against a grid f
/// (inner × samples), column by column on plain doubles: no GEMM packing, no
/// dynamic-size kernel; fixed sizes for a 2 × 4 a (the two-link arms).
void add_thin_product(const MatrixXd& a, const MatrixXd& f, MatrixXd& e);
}  // namespace flexinv::detail

namespace flexinv::inversion {

/// The deformation dynamics of one model. Invariant: the model outlives this
/// object; outputs() == joints() == inputs(); Φ_θ is invertible and G has
/// full column rank.
class DeformationDynamics {
 public:
  /// Throws DimensionError if outputs() or inputs() differ from joints(),
  /// NotApplicable if Φ_θ is singular (θ cannot be eliminated, eq. (7)) or G
  /// is rank deficient (some torque combination acts on nothing).
  explicit DeformationDynamics(const model::FlexibleModel& model);
  /// The same for a model that writes its dynamics once as a Scalar template
  /// (LumpedArm, Manipulator): residuals() then evaluates A (B q̈ + c) per
  /// sample from the model's forces_t<double> — its link recursion
  /// (recursive_forces_t, O(Σ modes²) operations, no matrix formed) when it
  /// applies, else the Euler–Lagrange forces of its kinetic energy — instead
  /// of forming B and differentiating it. The dual-number Christoffel form
  /// of B is the test oracle for it (tests/inversion/deformation.cpp).
  template <class M>
    requires std::derived_from<M, model::detail::LagrangianModel<M>>
  explicit DeformationDynamics(const M& model)
      : DeformationDynamics(static_cast<const model::FlexibleModel&>(model)) {
    unactuated_forces_ = [&model](const MatrixXd& q, const MatrixXd& qd, const MatrixXd& qdd, const MatrixXd& a,
                                  MatrixXd& e) {
      // A model with a grid form of its recursion evaluates every sample in
      // one pass; e += A F is then one product over the grid.
      if constexpr (requires(MatrixXd& out) { model.recursive_forces_grid(q, qd, qdd, out); }) {
        if (model.recursive_forces_apply()) {
          thread_local MatrixXd forces;
          model.recursive_forces_grid(q, qd, qdd, forces);
          flexinv::detail::add_thin_product(a, forces, e);  // e += A F
          return;
        }
      }
      // Workspaces reused across calls: no allocation per sample (the
      // model's forces_into writes in place when it has one).
      thread_local VectorXd qj, qdj, qddj, f;
      const Eigen::Index n = q.rows();
      qj.resize(n);
      qdj.resize(n);
      qddj.resize(n);
      f.resize(n);
      for (Eigen::Index j = 0; j < q.cols(); ++j) {
        qj = q.col(j);
        qdj = qd.col(j);
        qddj = qdd.col(j);
        if constexpr (requires { model.recursive_forces_into(qj, qdj, qddj, f); }) {
          if (model.recursive_forces_apply())
            model.recursive_forces_into(qj, qdj, qddj, f);
          else
            f = model.template forces_t<double>(qj, qdj, qddj);
        } else {
          f = model.template forces_t<double>(qj, qdj, qddj);
        }
        e.col(j).noalias() += a.lazyProduct(f);
      }
    };
  }

  /// The model the dynamics were built from.
  const model::FlexibleModel& model() const { return *model_; }
  /// Number of joints N (= outputs = inputs).
  int joints() const { return model_->joints(); }
  /// Number of deformation coordinates N_e.
  int deformations() const { return model_->deformations(); }

  /// The annihilator A of the input map, N_e × dofs, A G = 0, full row rank.
  const MatrixXd& annihilator() const { return annihilator_; }
  /// S_δ = ∂q/∂δ at fixed y, dofs × N_e.
  const MatrixXd& deformation_direction() const { return s_delta_; }

  /// q, q̇, q̈ with θ = Φ_θ⁻¹ (y − Φ_δ δ) (eq. (7)) and its derivatives.
  ConfigurationSample configuration(const TipSample& y, const DeformationSample& d) const;
  /// Joint angles θ = Φ_θ⁻¹ (y − Φ_δ δ) (eq. (7)).
  VectorXd joint_angles(const VectorXd& y, const VectorXd& delta) const;
  /// B(q) q̈ + c(q, q̇) + D q̇ + K q: the generalized force the motion needs.
  VectorXd generalized_force(const ConfigurationSample& c) const;
  /// Deformation torque error e = A (B q̈ + c + D q̇ + K q) along (y, δ)
  /// (eqs. (5), (14)); zero on an admissible deformation history.
  VectorXd residual(const TipSample& y, const DeformationSample& d) const;
  /// e at every column j of a grid: residual(tips column j, δ columns j); the
  /// linear terms A D q̇ + A K q are one matrix product over the grid.
  MatrixXd residuals(const TipGrid& tips, const MatrixXd& delta, const MatrixXd& delta_dot,
                     const MatrixXd& delta_ddot) const;
  /// Nominal input u with G u = B q̈ + c + D q̇ + K q: the actuated rows
  /// G_θ⁻¹ (...)_θ (eq. (6)) when G_θ is invertible, else the least-squares
  /// solution by the SVD of G; with e = 0 both solve G u = (...) exactly.
  VectorXd torque(const TipSample& y, const DeformationSample& d) const;
  /// Static deformation at rest at tip position y: A K q = 0 with q̇ = q̈ = 0.
  VectorXd rest_deformation(const VectorXd& y) const;
  /// Tip deflection Φ_δ δ (rad): the quantity Assumption 1 keeps small.
  VectorXd tip_deflection(const VectorXd& delta) const;
  /// max over the columns of ‖Φ_δ δ‖∞ (rad), δ given as N_e × samples.
  double max_tip_deflection(const MatrixXd& delta) const;

  /// Linearization about the joint configuration theta_bar (eqs. (9)–(10)).
  LinearDeformation linearize(const VectorXd& theta_bar) const;

 private:
  const model::FlexibleModel* model_;
  MatrixXd phi_theta_inv_;  // Φ_θ⁻¹
  bool phi_theta_identity_ = false;  // Φ_θ = I exactly (then Φ_θ⁻¹ = I)
  MatrixXd phi_delta_;      // Φ_δ
  MatrixXd s_delta_;        // [−Φ_θ⁻¹ Φ_δ; I]
  MatrixXd annihilator_;    // A
  MatrixXd input_map_;      // G
  MatrixXd stiffness_;      // K
  MatrixXd damping_;        // D
  MatrixXd a_stiffness_;    // A K
  MatrixXd a_damping_;      // A D
  // e += A (B q̈ + c) at every grid column for Lagrangian models (empty: model_->inertia/bias).
  std::function<void(const MatrixXd&, const MatrixXd&, const MatrixXd&, const MatrixXd&, MatrixXd&)>
      unactuated_forces_;
  MatrixXd input_solve_;    // G_θ⁻¹ acting on the θ rows, or G⁺ on all rows
  bool input_theta_invertible_ = true;
};

/// Common report of an iterative deformation solver.
struct IterationReport {
  using Status = DeformationStatus;
  Status status = Status::max_iterations;  ///< How it ended (why it stopped).
  /// True when status is converged.
  bool ok() const { return status == Status::converged; }
  int iterations = 0;                   ///< Completed updates of δ.
  std::vector<double> residual_history; ///< The method's stopping quantity per iteration.
  double final_residual = 0.0;          ///< max_t ‖e(t)‖∞ of the returned δ (N·m).
  double wall_time_s = 0.0;             ///< Wall time of the solve (s).
  std::string message;                  ///< One line on why it stopped.
};

}  // namespace flexinv::inversion
