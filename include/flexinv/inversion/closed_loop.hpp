#pragma once
/// \file inversion/closed_loop.hpp
/// From a nominal trajectory (inversion/nominal.hpp) to a CVODE run of the
/// arm under De Luca, Panzieri & Ulivi eq. (20): the sim::PdLoop that feeds
/// τ_d forward and θ_d, θ̇_d back (the joint-feedback form of their eq. (19)),
/// the preloaded and the at-rest initial states, and the run with its tip
/// tracking error against y_d.

#include "flexinv/common.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/model/interface.hpp"
#include "flexinv/sim/simulate.hpp"

#include <limits>

namespace flexinv::inversion {

/// The eq. (20) loop following `nom`: τ = τ_d + F_P (θ_d − θ) + F_D (θ̇_d − θ̇)
/// with θ = H q for `measure` (sim::joint_measure_matrix) and θ_d = H q_d, so
/// the feedback is zero on the reference. τ_d is replaced by 0 before
/// `feedforward_from` (default −∞: always on; 0 for a start from rest at t = 0).
/// `nom` (and its dynamics) must outlive the loop. Throws DimensionError unless
/// F_P, F_D are joints × joints.
sim::PdLoop pd_loop(const NominalTrajectory& nom, const MatrixXd& F_P, const MatrixXd& F_D,
                    sim::JointMeasure measure = sim::JointMeasure::coordinates,
                    double feedforward_from = -std::numeric_limits<double>::infinity());

/// The state on the reference at t0, (q_d(t0), q̇_d(t0)): preloaded, so that
/// τ_d alone reproduces y_d from t0 on (NominalTrajectory::state).
sim::InitialState preloaded_state(const NominalTrajectory& nom, double t0);

/// At rest at y_d(t0) with no deformation: θ = the first joints() entries of q
/// set to y_d(t0), δ = 0, q̇ = 0 (the arm before a start without preaction;
/// for Φ_θ = I, as in the seed models, the tip is at y_d(t0)).
sim::InitialState rest_state(const NominalTrajectory& nom, double t0);

/// A closed-loop run and its tracking error.
struct ClosedLoopRun {
  sim::Trajectory trajectory;  ///< CVODE samples at the requested times.
  /// max_k |y(t_k) − y_d(t_k)| per output (rad), over the requested times.
  VectorXd max_tip_error;
};

/// Integrates `model` (the nominal arm or a perturbed one with the same sizes)
/// under `loop` from `x0` with CVODE and measures the tip against nom's y_d.
/// Throws as sim::simulate does.
ClosedLoopRun simulate_closed_loop(const model::FlexibleModel& model, const NominalTrajectory& nom,
                                   const sim::PdLoop& loop, const sim::InitialState& x0, const VectorXd& times,
                                   const sim::CvodeSettings& settings = {});

}  // namespace flexinv::inversion
