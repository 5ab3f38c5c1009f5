#pragma once
/// \file ident/output_error.hpp
/// Refinement of a continuous-time zeros/poles/gains model by minimizing the
/// simulated output error on a record (exact zero-order-hold simulation,
/// Levenberg–Marquardt), the relative degree of each channel estimated by an
/// information criterion (or given), and the delta-method intervals of the
/// modes and zeros. Also `identify`: subspace start + this refinement.

#include "flexinv/common.hpp"
#include "flexinv/ident/levenberg_marquardt.hpp"
#include "flexinv/ident/record.hpp"
#include "flexinv/ident/subspace.hpp"
#include "flexinv/ident/uncertainty.hpp"
#include "flexinv/ident/zpk_model.hpp"

#include <string>
#include <vector>

namespace flexinv::ident {

/// Settings of refine_output_error (defaults in brackets).
struct OutputErrorSettings {
  LmSettings lm;            ///< the Levenberg–Marquardt stop rules
  int relative_degree = -1; ///< [-1 = estimate] poles − zeros of every channel, 0..n when given
  double confidence = 0.95; ///< [0.95] two-sided level of the intervals, in (0, 1)
  int max_zero_drops = 8;   ///< [8] zeros the relative-degree search may drop per channel
  int search_iterations = 30;  ///< [30] LM budget of each search trial (the chosen one is then run to lm's stop rules), >= 1
};

/// How refine_output_error ended.
enum class OutputErrorStatus {
  converged,      ///< Levenberg–Marquardt met a stop rule
  not_converged,  ///< iteration budget spent; the model is the best found
  failed,         ///< the start model cannot be simulated (unstable or not finite)
};

/// One fit of the relative-degree search.
struct ZeroSearchTrial {
  std::vector<int> zeros;  ///< zeros per channel
  double bic = 0;          ///< its criterion (lower is better)
  int iterations = 0;      ///< Levenberg–Marquardt steps
  LmStatus status = LmStatus::max_iterations;
};

/// Result of refine_output_error.
struct OutputErrorResult {
  OutputErrorStatus status = OutputErrorStatus::failed;
  std::string message;
  int iterations = 0;         ///< Levenberg–Marquardt steps of the final fit
  int fits = 0;               ///< fits run by the relative-degree search
  double wall_time_s = 0;
  ZpkModel model;             ///< the refined model
  ZpkLayout layout;           ///< its parameter layout
  VectorXd theta;             ///< its parameters
  MatrixXd covariance;        ///< of theta (delta method input)
  VectorXd noise_std;         ///< residual standard deviation per output
  ModelUncertainty uncertainty;    ///< modes, zeros, gains with intervals
  VectorXd estimation_nrmse_percent;  ///< fit on the estimation record per output
  double bic = 0;             ///< N p log(mean squared scaled residual) + k log(N p)
  std::vector<ZeroSearchTrial> search;  ///< every fit of the relative-degree search, in order
  bool ok() const { return status == OutputErrorStatus::converged; }
};

/// Refines `start` on record r (validated). Throws InvalidArgument for bad
/// settings, DimensionError if the model and record channel counts disagree.
OutputErrorResult refine_output_error(const Record& r, const ZpkModel& start,
                                      const OutputErrorSettings& s = {});

/// Settings of identify: the subspace start, then the refinement.
struct IdentifySettings {
  SubspaceSettings subspace;
  OutputErrorSettings refine;
};

/// Result of identify.
struct IdentifyResult {
  SubspaceResult subspace;
  OutputErrorResult refined;
  std::string message;
  bool ok() const { return subspace.ok() && refined.ok(); }
};

/// Subspace identification of r, then output-error refinement of its model.
IdentifyResult identify(const Record& r, const IdentifySettings& s = {});

/// NRMSE fit (percent, per output) of the model's simulation on another record.
VectorXd validation_nrmse_percent(const ZpkModel& model, const Record& r);

}  // namespace flexinv::ident
