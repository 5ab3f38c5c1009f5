#pragma once
/// \file sim/simulate.hpp
/// Forward simulation of a model::FlexibleModel
///
///     B(q) q̈ + c(q, q̇) + D q̇ + K q = G u,        y = Φ q,
///
/// with CVODE (sim/cvode.hpp), in three modes:
///  1. open loop: a torque signal u(t);
///  2. closed loop: torque feedforward plus joint PD feedback,
///     u = τ_d(t) + F_P (θ_d(t) − θ) + F_D (θ̇_d(t) − θ̇)
///     (De Luca, Panzieri & Ulivi, eq. (20); θ is the joint angle vector,
///     θ_d the required joint motion of their eq. (7));
///  3. prescribed hub / joint motion θ(t) ("ideal hub position control" of
///     Piazzi & Visioli): θ, θ̇, θ̈ are forced, only the unactuated
///     deformation dynamics are integrated, and the torque that realizes the
///     motion is solved for at every instant.
/// Output at the requested times: q, q̇, y = Φ q and the input u used.
///
/// Jacobian: in open loop and PD loop the Newton iteration gets the exact
/// Jacobian of the first-order system from model.force_derivatives() (dual
/// numbers for the library's models) unless CvodeSettings::jacobian is
/// finite_difference or the model has none; the prescribed-motion mode uses
/// difference quotients.

#include "flexinv/common.hpp"
#include "flexinv/model/interface.hpp"
#include "flexinv/sim/cvode.hpp"

#include <functional>

namespace flexinv::sim {

/// A vector signal of time, s(t) (N·m for torques, rad for angles).
using Signal = std::function<VectorXd(double t)>;

/// Which joint angle the PD loop feeds back / the prescribed mode forces.
enum class JointMeasure {
  /// θ = the first joints() entries of q (De Luca, Panzieri & Ulivi eq. (20)
  /// and Piazzi & Visioli: deformations measured in frames clamped at the
  /// link bases, so θ is the motor angle). Default.
  coordinates,
  /// θ = Gᵀ q, the angle collocated with the torque (the motor angle when the
  /// input map also reaches the deformation rows, e.g. FLEXARM's lumped model
  /// where it is θ2 + Σ φ_i'(0) δ_i). Equal to `coordinates` for G = [I; 0].
  collocated,
};

/// The samples of one simulation; column k of every matrix is at time t(k).
struct Trajectory {
  VectorXd t;             ///< Output times (s).
  MatrixXd q;             ///< Generalized coordinates q = (θ, δ), dofs() × t.size().
  MatrixXd qdot;          ///< Velocities q̇, dofs() × t.size().
  MatrixXd y;             ///< Outputs y = Φ q (tip angles, rad), outputs() × t.size().
  MatrixXd u;             ///< Input used (N·m), inputs() × t.size().
  CvodeStatistics stats;  ///< CVODE counters and wall time (zero counters for exact LTI runs).
};

/// Initial condition of a simulation started at time t0.
struct InitialState {
  double t0 = 0.0;  ///< Start time (s).
  VectorXd q;       ///< q(t0), dofs(). In prescribed mode only the δ part is used.
  VectorXd qdot;    ///< q̇(t0), dofs(). In prescribed mode only the δ̇ part is used.
};

/// Torque feedforward plus joint PD feedback, De Luca, Panzieri & Ulivi eq. (20).
struct PdLoop {
  Signal tau_d;        ///< Feedforward torque τ_d(t), inputs() entries.
  Signal theta_d;      ///< Joint reference θ_d(t), joints() entries (their eq. (7)).
  Signal theta_dot_d;  ///< Joint velocity reference θ̇_d(t), joints() entries.
  MatrixXd F_P;        ///< Proportional gain, inputs() × joints() (positive definite diagonal in the paper).
  MatrixXd F_D;        ///< Derivative gain, inputs() × joints().
  JointMeasure measure = JointMeasure::coordinates;  ///< Which θ is fed back; default coordinates.
};

/// A prescribed joint (hub) motion: θ(t), θ̇(t), θ̈(t), each joints() entries.
struct JointMotion {
  Signal theta;       ///< θ(t) (rad).
  Signal theta_dot;   ///< θ̇(t) (rad/s), must be the derivative of theta.
  Signal theta_ddot;  ///< θ̈(t) (rad/s²), must be the derivative of theta_dot.
  JointMeasure measure = JointMeasure::coordinates;  ///< Which θ is forced; default coordinates.
};

/// Open loop: integrates the model under the torque u(t) (inputs() entries).
/// Throws InvalidArgument / DimensionError on bad sizes, settings or time
/// grid; SolverError if CVODE fails.
Trajectory simulate(const model::FlexibleModel& model, const Signal& u, const InitialState& x0,
                    const VectorXd& times, const CvodeSettings& settings = {});

/// Closed loop with feedforward and joint PD feedback (De Luca, Panzieri &
/// Ulivi eq. (20)); Trajectory::u is the total torque applied.
Trajectory simulate(const model::FlexibleModel& model, const PdLoop& loop, const InitialState& x0,
                    const VectorXd& times, const CvodeSettings& settings = {});

/// Prescribed joint motion (ideal hub position control): the joint angles
/// follow `motion` exactly, the deformations δ (from x0's δ, δ̇) respond, and
/// Trajectory::u is the torque that realizes the motion. Needs inputs() ==
/// joints() and an invertible map from torques to the joint rows (throws
/// NotApplicable otherwise).
Trajectory simulate(const model::FlexibleModel& model, const JointMotion& motion,
                    const InitialState& x0, const VectorXd& times,
                    const CvodeSettings& settings = {});

/// The joints() × dofs() matrix H with θ = H q for the given measure.
MatrixXd joint_measure_matrix(const model::FlexibleModel& model, JointMeasure measure);

/// The exact Jacobian ∂f/∂x that simulate() gives CVODE for the PD loop, at
/// (t, x = (q, q̇)): [0, I; −B⁻¹(∂(Bq̈ + c)/∂q + K + G F_P H), −B⁻¹(∂c/∂q̇ + D + G F_D H)]
/// with q̈ the acceleration at (t, x). Throws NotApplicable if the model has no
/// exact derivatives (model::FlexibleModel::force_derivatives).
MatrixXd state_jacobian(const model::FlexibleModel& model, const PdLoop& loop, double t,
                        const VectorXd& x);

/// Per-state absolute tolerances for CvodeSettings::atol_per_state, by a
/// scale rule: a joint angle and its rate get `atol` (rad, rad/s); a
/// deformation δ_j gets atol / max_i |Φ_ij| (so that its error moves no tip
/// angle y = Φ q by more than atol; atol if Φ does not reach it) and its rate
/// that times ω_j = sqrt(K_jj / B_jj(q0)) when ω_j > 1 rad/s (an amplitude a at
/// ω_j has rate a ω_j). Throws InvalidArgument unless atol > 0 and q0 fits.
VectorXd state_tolerances(const model::FlexibleModel& model, double atol, const VectorXd& q0);

/// Total mechanical energy ½ q̇ᵀ B(q) q̇ + ½ qᵀ K q (J) at one state.
double mechanical_energy(const model::FlexibleModel& model, const VectorXd& q,
                         const VectorXd& qdot);

}  // namespace flexinv::sim
