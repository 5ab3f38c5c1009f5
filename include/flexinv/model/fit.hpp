#pragma once
/// \file model/fit.hpp
/// Fitting the physical parameters of the single link (Piazzi & Visioli, eqs. (4)–(6))
/// to given poles and zeros or to a measured frequency response, within bounds, by
/// NLopt; with an identifiability report from the singular values of the residual's
/// Jacobian with respect to the log-parameters.
///
/// Method: the free parameters are fitted in log space (scale-free, keeps them
/// positive) by NLopt's LN_BOBYQA (Powell): derivative-free, bound-constrained and
/// built on quadratic models, so it converges fast on a smooth least-squares
/// objective of a few parameters without the noisy finite-difference gradients a
/// gradient method would need here (the residual goes through eigenvalues and a
/// pole/zero matching). LN_SBPLX is used when a single parameter is free (BOBYQA
/// needs two). Several starts (the given one, then log-uniform in the box from a
/// fixed seed) guard against local minima.
///
/// Residuals (dimensionless): pole/zero data — each datum is matched to a distinct
/// model pole (zero) greedily by relative distance and contributes
/// (Re, Im) of (model − datum)/|datum|; frequency response — (Re, Im) of
/// (G_model(iω) − G_data)/|G_data| at each ω.

#include "flexinv/common.hpp"
#include "flexinv/model/single_link.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::model {

/// Bounds of one fitted parameter, in its physical unit; lower > 0 (log scale).
struct FitBounds {
  double lower;  ///< > 0
  double upper;  ///< >= lower; equal bounds fix the parameter
};

/// What is fitted: `start` gives the model size (modes), the starting point and the
/// value of every parameter without bounds (those stay fixed). Damping is handled
/// as ratios ζ_i (start.damping_ratios, one per mode; start.damping must be empty).
struct SingleLinkFitProblem {
  SingleLinkParameters start;
  std::optional<FitBounds> length;             ///< h (m)
  std::optional<FitBounds> linear_density;     ///< γ (kg/m)
  std::optional<FitBounds> flexural_rigidity;  ///< EI (N m²)
  std::optional<FitBounds> payload_mass;       ///< M_p (kg)
  /// ζ_i bounds, one per mode, or empty (damping fixed at start.damping_ratios).
  std::vector<FitBounds> damping_ratios;
};

/// Poles and zeros to fit (conjugate pairs complete); at most 2n of each.
struct PoleZeroData {
  VectorXcd poles;
  VectorXcd zeros;
};

/// A measured frequency response G(iω_k) (ω_k > 0 in rad/s).
struct FrequencyResponseData {
  VectorXd omega;
  VectorXcd response;
};

/// Settings of the fit; every default stated.
struct FitSettings {
  /// Stop when a step changes every log-parameter by less than this (relative to 1).
  double xtol = 1e-12;
  /// Cap on objective evaluations per start.
  int max_evaluations = 20000;
  /// Cap on wall time per fit, over all starts (s).
  double max_time = 30.0;
  /// Number of starts: the given start, then log-uniform points in the box.
  int starts = 1;
  /// Seed of the random starts.
  std::uint64_t seed = 1;
  /// Central-difference step in the log-parameters for the Jacobian.
  double jacobian_step = 1e-6;
  /// A singular value below rank_tolerance × the largest counts as zero.
  double rank_tolerance = 1e-6;
  /// A parameter whose unit vector has a component larger than this in the null
  /// space of the Jacobian is reported as undetermined by the data.
  double undetermined_threshold = 0.1;
};

/// How a fit ended.
enum class FitStatus {
  converged,        ///< NLopt stopped on xtol / ftol
  max_evaluations,  ///< stopped by max_evaluations
  max_time,         ///< stopped by max_time
  failed            ///< NLopt failure (message says which)
};

/// Outcome of a fit.
struct FitResult {
  using Status = FitStatus;
  Status status = Status::failed;
  /// True when status is converged.
  bool ok() const { return status == Status::converged; }
  std::string message;              ///< NLopt's return code, in words
  SingleLinkParameters parameters;  ///< best parameters found
  double residual_norm = 0;         ///< ‖r‖₂ (dimensionless, relative errors)
  double max_residual = 0;          ///< max |r_k|
  VectorXd residuals;               ///< r at the solution
  int evaluations = 0;              ///< objective evaluations over all starts
  int iterations = 0;               ///< = evaluations (derivative-free)
  int starts = 0;                   ///< starts run
  double wall_time_s = 0;           ///< wall time of the fit (s)
  std::vector<std::string> names;   ///< free parameters, in Jacobian column order
  MatrixXd jacobian;                ///< ∂r/∂log(parameter) at the solution
  VectorXd singular_values;         ///< of jacobian, decreasing
  MatrixXd right_singular_vectors;  ///< columns = directions in log-parameter space
  int rank = 0;                     ///< numerical rank of jacobian
  /// Per free parameter: norm of its unit vector's projection on the null space
  /// (0 = determined by the data, 1 = not at all).
  VectorXd null_components;
  std::vector<std::string> undetermined;  ///< names with null component above threshold
  VectorXcd model_poles;                  ///< of the fitted model
  VectorXcd model_zeros;                  ///< of the fitted model
};

/// "converged", "max_evaluations", "max_time" or "failed".
const char* to_string(FitStatus s);

/// Fits the free parameters of `problem` to poles and zeros. Throws InvalidArgument
/// on bad bounds / data (sizes, NaN, more data than the model has poles/zeros).
FitResult fit_poles_zeros(const SingleLinkFitProblem& problem, const PoleZeroData& data,
                          const FitSettings& settings = {});

/// Fits the free parameters of `problem` to a frequency response.
FitResult fit_frequency_response(const SingleLinkFitProblem& problem,
                                 const FrequencyResponseData& data,
                                 const FitSettings& settings = {});

/// The residual vector of the pole/zero fit at `params` (as used by the fit).
VectorXd pole_zero_residuals(const SingleLinkParameters& params, const PoleZeroData& data);

/// The residual vector of the frequency-response fit at `params`.
VectorXd frequency_response_residuals(const SingleLinkParameters& params,
                                      const FrequencyResponseData& data);

}  // namespace flexinv::model
