#pragma once
/// \file ident/frequency_fit.hpp
/// The continuous-time zeros/poles/gain model fitted to frequency-response
/// samples G(iω_k) (measured or swept FRF): Levy's linearized fit iterated as
/// Sanathanan & Koerner (1963) for the start, then Levenberg–Marquardt on the
/// complex error, the number of zeros chosen by an information criterion (or
/// given), and the delta-method intervals of modes and zeros.

#include "flexinv/common.hpp"
#include "flexinv/ident/levenberg_marquardt.hpp"
#include "flexinv/ident/output_error.hpp"
#include "flexinv/ident/uncertainty.hpp"
#include "flexinv/ident/zpk_model.hpp"

#include <string>
#include <vector>

namespace flexinv::ident {

/// Frequency-response samples of a SISO plant.
struct FrequencyData {
  VectorXd omega;            ///< K frequencies [rad/s], > 0, finite
  CVector<double> response;  ///< K complex samples G(iω_k)
  VectorXd weights;          ///< K weights of the error (empty: 1/|G_k|, i.e. relative error)
  std::string source = "frequency response";  ///< for messages
};

/// Settings of fit_frequency_response (defaults in brackets).
struct FrequencyFitSettings {
  int poles = 0;             ///< number of poles n >= 1 (required)
  int zeros = -1;            ///< [-1 = estimate, searched from n down] number of zeros 0..n
  int sk_iterations = 30;    ///< [30] Sanathanan–Koerner iterations for the start, 1..1000
  LmSettings lm;             ///< refinement stop rules
  double confidence = 0.95;  ///< [0.95] two-sided level of the intervals
};

/// Result of fit_frequency_response.
struct FrequencyFitResult {
  OutputErrorStatus status = OutputErrorStatus::failed;
  std::string message;
  int iterations = 0;         ///< Levenberg–Marquardt steps of the chosen fit
  int fits = 0;               ///< fits run by the zero-count search
  double wall_time_s = 0;
  ZpkModel model;             ///< SISO model
  ZpkLayout layout;
  VectorXd theta;
  MatrixXd covariance;
  double noise_std = 0;       ///< standard deviation of the weighted residual (per real part)
  ModelUncertainty uncertainty;
  double rms_relative_error = 0;  ///< sqrt(mean |G(iω_k) − G_k|² / |G_k|²)
  std::vector<ZeroSearchTrial> search;
  bool ok() const { return status == OutputErrorStatus::converged; }
};

/// Throws DataError naming the row for bad samples (non-finite, ω <= 0, sizes).
void validate_frequency_data(const FrequencyData& d);

/// Fits the model; throws InvalidArgument for bad settings, DataError for bad
/// data or more parameters than the data (2K real numbers) can support.
FrequencyFitResult fit_frequency_response(const FrequencyData& d, const FrequencyFitSettings& s);

}  // namespace flexinv::ident
