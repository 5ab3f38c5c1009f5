#pragma once
/// \file sim/cvode.hpp
/// A thin, exception-safe wrapper of SUNDIALS CVODE (6.x API, with a
/// SUNContext) for ẋ = f(t, x): BDF or Adams–Moulton, Newton iteration with a
/// dense direct linear solver and CVODE's difference-quotient Jacobian.
/// No SUNDIALS type appears here: the glue is compiled in src/sim/cvode.cpp.
///
/// Error channel: a wrong setting or argument throws InvalidArgument /
/// DimensionError before CVODE is called; any CVODE failure (negative flag)
/// throws SolverError naming the CVODE function, the flag name and the time t
/// it happened at. An exception thrown by the right-hand side is caught inside
/// the C callback (it never crosses the C boundary), CVODE is told to stop
/// (non-recoverable error), and the original exception is rethrown.

#include "flexinv/common.hpp"

#include <functional>
#include <string>
#include <vector>

namespace flexinv::sim {

/// Linear multistep family used by CVODE.
enum class Method {
  bdf,    ///< Backward differentiation formulas (orders 1–5), for stiff problems.
  adams,  ///< Adams–Moulton (orders 1–12), for non-stiff problems.
};

/// Name of a Method ("bdf", "adams").
std::string to_string(Method m);

/// Which Jacobian ∂f/∂x the Newton iteration uses.
enum class JacobianMode {
  exact,              ///< the caller's Jacobian when one is given (else difference quotients)
  finite_difference,  ///< CVODE's dense difference quotients (one f call per state), always
};

/// How CVODE solves the implicit equation of each step.
enum class NonlinearSolver {
  newton,       ///< Newton iteration with the dense direct linear solver (stiff-safe).
  fixed_point,  ///< Functional iteration (SUNNonlinSol_FixedPoint): no Jacobian, no linear
                ///< solve; cheaper steps for non-stiff problems (with Adams), may fail
                ///< to converge on stiff ones (then SolverError).
};

/// Name of a NonlinearSolver ("newton", "fixed_point").
std::string to_string(NonlinearSolver s);

/// Name of a JacobianMode ("exact", "finite_difference").
std::string to_string(JacobianMode m);

/// Settings of one CVODE integration. Every default is stated beside it.
struct CvodeSettings {
  /// Integration method; default BDF (the closed loops with high PD gains and
  /// stiff modes are mildly stiff).
  Method method = Method::bdf;
  /// Relative tolerance, > 0; default 1e-8.
  double rtol = 1e-8;
  /// Absolute tolerance (same for every state), > 0; default 1e-10. Used
  /// when atol_per_state is empty.
  double atol = 1e-10;
  /// Per-state absolute tolerances (CVodeSVtolerances), for states that mix
  /// units (radians, modal amplitudes, their rates); empty (default) = `atol`
  /// for every state, else one finite entry > 0 per state.
  /// sim::state_tolerances() derives one from a model by a documented rule.
  VectorXd atol_per_state;
  /// Jacobian of the Newton iteration; default exact (used when the caller
  /// or the model supplies one; sim::simulate does for models with
  /// dual-number derivatives). finite_difference keeps CVODE's difference
  /// quotients, for comparison.
  JacobianMode jacobian = JacobianMode::exact;
  /// Nonlinear solver of each step; default newton. fixed_point ignores the
  /// Jacobian settings.
  NonlinearSolver nonlinear_solver = NonlinearSolver::newton;
  /// Maximum number of internal steps between two output times, > 0; default 100000.
  long max_steps = 100000;
  /// Initial step size; 0 (default) lets CVODE estimate it.
  double initial_step = 0.0;
  /// Largest step size; 0 (default) means no limit.
  double max_step = 0.0;
  /// Maximum method order; 0 (default) keeps CVODE's (5 for BDF, 12 for Adams).
  int max_order = 0;
  /// Times at which the right-hand side may jump (a torque switched on, the
  /// end of a piecewise input, ...), finite, in any order; empty by default.
  /// They are sorted and de-duplicated; those outside (t0, last output time)
  /// are ignored. CVODE never steps past the next breakpoint (its stop time,
  /// CVodeSetStopTime, is always the next one, so outputs before it are
  /// interpolated as usual), stops exactly there and restarts (CVodeReInit),
  /// so no step straddles a discontinuity, whatever the output grid.
  /// Statistics are summed over the restarts.
  std::vector<double> breakpoints;

  /// Throws InvalidArgument naming the field unless every setting is valid.
  void validate() const;
};

/// Counters reported by CVODE after an integration, plus wall time.
struct CvodeStatistics {
  long steps = 0;                    ///< Internal steps taken (CVodeGetNumSteps).
  long rhs_evaluations = 0;          ///< Calls of f, including those for the Jacobian.
  long jacobian_evaluations = 0;     ///< Jacobian evaluations, exact or difference-quotient (CVodeGetNumJacEvals).
  long restarts = 0;                 ///< Restarts at breakpoints (CVodeReInit).
  long error_test_failures = 0;      ///< Local error test failures (CVodeGetNumErrTestFails).
  long nonlinear_iterations = 0;     ///< Newton iterations (CVodeGetNumNonlinSolvIters).
  long nonlinear_failures = 0;       ///< Newton convergence failures (CVodeGetNumNonlinSolvConvFails).
  double last_step = 0.0;            ///< Last internal step size used (s).
  double wall_time_s = 0.0;          ///< Wall-clock time of the whole call (s).
};

/// Right-hand side f(t, x, xdot): writes ẋ into xdot (already sized like x).
using OdeRhs = std::function<void(double t, const VectorXd& x, VectorXd& xdot)>;

/// Jacobian J = ∂f/∂x at (t, x): writes into J (already sized states × states,
/// zero-filled).
using OdeJacobian = std::function<void(double t, const VectorXd& x, MatrixXd& J)>;

/// Result of integrate(): the states at the requested times.
struct CvodeResult {
  VectorXd t;             ///< The requested output times (copied).
  MatrixXd x;             ///< x.col(k) = state at t(k); states() × t.size().
  CvodeStatistics stats;  ///< Counters and wall time.
};

/// Integrates ẋ = f(t, x), x(t0) = x0, and returns x at every time of
/// `times` (strictly increasing, times(0) >= t0; a time equal to t0 returns
/// x0). Throws InvalidArgument on bad settings, empty/unsorted/non-finite
/// times, non-finite x0; SolverError on any CVODE failure; rethrows whatever
/// f throws.
CvodeResult integrate(const OdeRhs& f, double t0, const VectorXd& x0, const VectorXd& times,
                      const CvodeSettings& settings = {});

/// integrate() with the Jacobian ∂f/∂x supplied (used unless settings.jacobian
/// is finite_difference; an empty `jac` means difference quotients).
CvodeResult integrate(const OdeRhs& f, const OdeJacobian& jac, double t0, const VectorXd& x0,
                      const VectorXd& times, const CvodeSettings& settings = {});

namespace detail {
/// Throws InvalidArgument unless `times` is non-empty, finite, strictly
/// increasing and times(0) >= t0. `name` is used in the message.
void validate_time_grid(const char* name, const VectorXd& times, double t0);
}  // namespace detail

}  // namespace flexinv::sim
