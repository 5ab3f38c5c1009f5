#pragma once
/// \file ident/levenberg_marquardt.hpp
/// Levenberg–Marquardt for small nonlinear least squares min ½‖r(x)‖², with a
/// central-difference Jacobian, Marquardt's diagonal scaling and Nielsen's
/// damping update; the stop rule and the outcome are in the Result.

#include "flexinv/common.hpp"

#include <functional>
#include <string>

namespace flexinv::ident {

/// Settings of levenberg_marquardt (defaults in brackets; all must be > 0).
struct LmSettings {
  int max_iterations = 100;     ///< [100] accepted + rejected steps, 1..1e6
  double gradient_tol = 1e-10;  ///< [1e-10] stop when ‖Jᵀr‖∞ ≤ tol · ‖J‖_F ‖r‖ (scaled gradient)
  double step_tol = 1e-10;      ///< [1e-10] stop when ‖δ‖ ≤ tol (‖x‖ + tol)
  double cost_tol = 1e-12;      ///< [1e-12] stop when an accepted step lowers the cost by < tol relative
  double initial_damping = 1e-3;  ///< [1e-3] λ₀ relative to the largest diagonal of the scaled JᵀJ
  double difference_step = 1e-6;  ///< [1e-6] relative central-difference step for the Jacobian
};

/// How levenberg_marquardt stopped.
enum class LmStatus {
  gradient,        ///< scaled gradient below gradient_tol (converged)
  step,            ///< step below step_tol (converged)
  cost,            ///< relative cost decrease below cost_tol (converged)
  max_iterations,  ///< iteration budget spent (not converged)
  not_finite,      ///< the residual is not finite at the start point
};

/// Outcome of levenberg_marquardt.
struct LmResult {
  VectorXd x;          ///< the minimizer found
  VectorXd residual;   ///< r(x)
  MatrixXd jacobian;   ///< ∂r/∂x at x (central differences)
  double cost = 0;     ///< ½‖r(x)‖²
  int iterations = 0;  ///< steps tried (accepted and rejected)
  int evaluations = 0; ///< residual evaluations, Jacobians included
  LmStatus status = LmStatus::max_iterations;
  std::string message;
  /// True for the three converged statuses.
  bool ok() const {
    return status == LmStatus::gradient || status == LmStatus::step || status == LmStatus::cost;
  }
};

/// A residual function: fills r for parameters x; returns false where it is
/// undefined (e.g. an unstable model), which the solver treats as a rejected step.
using Residual = std::function<bool(const VectorXd& x, VectorXd& r)>;

/// Central-difference Jacobian of `f` at x (r0 = f(x) gives the row count);
/// steps h_j = rel · max(|x_j|, rel·‖x‖∞, 1e-12). Adds the evaluations to *evals.
MatrixXd numeric_jacobian(const Residual& f, const VectorXd& x, Eigen::Index rows, double rel,
                          int* evals = nullptr);

/// Minimizes ½‖f(x)‖² from x0. Throws InvalidArgument for bad settings.
LmResult levenberg_marquardt(const Residual& f, const VectorXd& x0, const LmSettings& s = {});

}  // namespace flexinv::ident
