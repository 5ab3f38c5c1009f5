#pragma once
/// \file ident/uncertainty.hpp
/// Confidence intervals of an identified ZpkModel by the delta method: the
/// parameter covariance σ² (JᵀJ)⁻¹ of a least-squares fit carried to each
/// mode's natural frequency and damping ratio and to each zero.

#include "flexinv/common.hpp"
#include "flexinv/ident/zpk_model.hpp"

#include <array>
#include <complex>
#include <vector>

namespace flexinv::ident {

/// A lightly damped mode (conjugate pole pair) with its intervals.
struct ModeEstimate {
  std::complex<double> pole;       ///< the member with Im > 0
  double frequency_rad_s = 0;      ///< ω_n = |pole|
  double damping_ratio = 0;        ///< ζ = −Re(pole)/|pole|
  double frequency_se = 0;         ///< standard error of ω_n
  double damping_se = 0;           ///< standard error of ζ
  std::array<double, 2> frequency_ci{};  ///< [lo, hi] at the stated confidence
  std::array<double, 2> damping_ci{};    ///< [lo, hi]
};

/// A real root, or a conjugate pair by its member with Im > 0, with intervals
/// on its real and imaginary parts.
struct RootEstimate {
  std::complex<double> value;
  double real_se = 0, imag_se = 0;
  std::array<double, 2> real_ci{}, imag_ci{};
};

/// Everything the delta method gives for one model.
struct ModelUncertainty {
  std::vector<ModeEstimate> modes;                ///< sorted by frequency
  std::vector<RootEstimate> real_poles;           ///< sorted by |p|
  std::vector<std::vector<RootEstimate>> zeros;   ///< per channel (i * inputs + j), sorted by |z|
  std::vector<RootEstimate> gains;                ///< per channel (real), value in .value.real()
  double confidence = 0.95;                       ///< two-sided level of the intervals
};

/// Two-sided normal quantile z with P(|Z| <= z) = confidence (0 < confidence < 1).
double normal_quantile_two_sided(double confidence);

/// Intervals for the model of parameters theta (layout l) whose covariance is cov.
ModelUncertainty model_uncertainty(const ZpkLayout& l, const VectorXd& theta, const MatrixXd& cov,
                                   double confidence = 0.95);

}  // namespace flexinv::ident
