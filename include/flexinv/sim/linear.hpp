#pragma once
/// \file sim/linear.hpp
/// The closed loops of sim/simulate.hpp on the model linearized about an
/// equilibrium, computed through an exact LTI forced response instead of
/// CVODE, for cross-checks:
///
///     M Δq̈ + D_l Δq̇ + K_l Δq = G Δu,    Δq = q − q0, Δu = u − u0,  y = Φ q.
///
/// On each interval between two consecutive output times (and from t0 to the
/// first one) every input signal is replaced by its interpolating polynomial
/// of degree `LinearSettings::degree` at equispaced points (end points
/// included), and the state is propagated by the lti core's exact forced
/// response to that piecewise polynomial (lti/forced_response.hpp). The response is therefore
/// exact to rounding for signals that are polynomials of that degree between
/// output times, and O(h^(degree+1)) accurate otherwise.

#include "flexinv/common.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/model/interface.hpp"
#include "flexinv/sim/simulate.hpp"

namespace flexinv::sim {

/// Second-order linear model about the equilibrium (q0, q̇ = 0, u0).
/// Invariant: M symmetric positive definite n×n; D, K n×n; G n×m; Phi p×n;
/// q0 has n entries, u0 m; the first `joints` entries of q are joint angles.
struct LinearModel {
  MatrixXd M;    ///< Inertia B(q0).
  MatrixXd D;    ///< Damping D + ∂c/∂q̇ at (q0, 0).
  MatrixXd K;    ///< Stiffness K + ∂c/∂q at (q0, 0).
  MatrixXd G;    ///< Input map.
  MatrixXd Phi;  ///< Output map.
  VectorXd q0;   ///< Linearization point.
  VectorXd u0;   ///< Input holding the equilibrium.
  int joints = 0;  ///< Number of joint coordinates θ.

  /// Number of generalized coordinates.
  int dofs() const { return static_cast<int>(M.rows()); }
  /// Number of deformation coordinates.
  int deformations() const { return dofs() - joints; }
  /// Number of inputs.
  int inputs() const { return static_cast<int>(G.cols()); }
  /// Open-loop state space with x = (Δq, q̇), input Δu, output Δy = Φ Δq.
  lti::StateSpace<double> state_space() const;
  /// Throws DimensionError / InvalidArgument unless the invariant holds.
  void validate() const;
};

/// Linearizes `model` about (q0, q̇ = 0, u0) (u0 empty means zero) in second-order
/// form (M, D_l, K_l, G, Φ), which the prescribed-motion loop needs; ∂c/∂q and
/// ∂c/∂q̇ by central differences (exact for the quadratic velocity terms).
/// model::linearize (model/linearize.hpp) gives the first-order state space.
/// Throws InvalidArgument unless (q0, 0, u0) is an equilibrium:
/// G u0 = c(q0, 0) + K q0.
LinearModel linear_model(const model::FlexibleModel& model, const VectorXd& q0,
                      const VectorXd& u0 = VectorXd());

/// Settings of the exact-response simulations.
struct LinearSettings {
  /// Degree of the polynomial that represents each input signal between two
  /// output times, 0..10; default 3 (exact for piecewise cubics).
  int degree = 3;
  /// Throws InvalidArgument unless 0 <= degree <= 10.
  void validate() const;
};

/// Open loop under u(t); Trajectory holds absolute q, q̇, y, u.
Trajectory simulate_linear(const LinearModel& lin, const Signal& u, const InitialState& x0,
                           const VectorXd& times, const LinearSettings& settings = {});

/// Feedforward + joint PD loop (De Luca, Panzieri & Ulivi eq. (20)) on the
/// linear model. JointMeasure::collocated uses Gᵀ.
Trajectory simulate_linear(const LinearModel& lin, const PdLoop& loop, const InitialState& x0,
                           const VectorXd& times, const LinearSettings& settings = {});

/// Prescribed joint motion on the linear model (only x0's δ, δ̇ are used).
Trajectory simulate_linear(const LinearModel& lin, const JointMotion& motion,
                           const InitialState& x0, const VectorXd& times,
                           const LinearSettings& settings = {});

namespace detail {
/// States x(times(k)) of ẋ = A x + B v(t), x(t0) = x0, with v replaced on each
/// interval by its degree-`degree` interpolating polynomial (see file
/// comment); column k at times(k).
MatrixXd exact_response(const MatrixXd& A, const MatrixXd& B, const Signal& v, double t0,
                        const VectorXd& x0, const VectorXd& times, int degree);
}  // namespace detail

}  // namespace flexinv::sim
