#pragma once
/// \file compare/modal_response.hpp
/// The measurement every method of the comparison goes through: the exact
/// response of a plant G(s) = D + Σ rⱼ/(s − pⱼ) (simple poles) to a piecewise-
/// polynomial command, one complex first-order mode per real pole or
/// conjugate pair (closed-form integrals of polynomial × exponential over each
/// piece), and from it the settle time and the residual vibration.
/// Fast enough for Monte Carlo sweeps; checked against lti::forced_response
/// (matrix exponentials) in tests/compare/modal_response.cpp.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <complex>
#include <vector>

namespace flexinv::compare {

/// G(s) = D + Σ wⱼ Re(rⱼ/(s − pⱼ)) over real poles (w = 1) and the upper
/// member of each conjugate pair (w = 2). Invariant: proper, simple poles.
class ModalPlant {
 public:
  /// Throws NotApplicable for an improper plant or repeated poles.
  explicit ModalPlant(const inversion::ZpkPlant<double>& g);
  /// D (nonzero when G has as many zeros as poles).
  double direct() const { return direct_; }
  /// pⱼ (Im ≥ 0).
  const std::vector<std::complex<double>>& poles() const { return poles_; }
  /// rⱼ.
  const std::vector<std::complex<double>>& residues() const { return residues_; }
  /// wⱼ (1 or 2).
  const std::vector<double>& weights() const { return weights_; }
  /// G(0) (InvalidArgument for a pole at 0).
  double dc_gain() const;
  /// True when every pole has Re p < 0.
  bool stable() const;

 private:
  double direct_ = 0;
  std::vector<std::complex<double>> poles_, residues_;
  std::vector<double> weights_;
};

/// y(t) of `plant` from rest at the first breakpoint of u, at the sorted
/// `times` (all ≥ that breakpoint). The reference path is lti::forced_response.
VectorXd modal_response(const ModalPlant& plant, const lti::PiecewisePolynomial<double>& u,
                        const VectorXd& times);

/// The largest |y| of a response and where it is.
struct ResponsePeak {
  double value = 0;  ///< max |y| (sampled, then refined around the largest sample)
  double time = 0;   ///< where (s)
  long samples = 0;  ///< samples evaluated
};

/// max |y(t)| of `plant` under u (from rest at u's first breakpoint) for t from
/// that breakpoint to the last one + `tail`, sampled with `step` and refined by
/// golden section between the largest sample's neighbours (a peak narrower
/// than the step can be missed: the step is the caller's resolution).
/// InvalidArgument for step ≤ 0 or tail < 0.
ResponsePeak response_peak(const ModalPlant& plant, const lti::PiecewisePolynomial<double>& u, double step,
                           double tail);

/// Settings of measure().
struct MeasureSettings {
  double settle_band = 0.02;  ///< settled: |y − y_final| ≤ settle_band·|move| from then on; default 0.02
  /// Largest sampling step (s); 0 (default): 1/60 of the period of the fastest significant mode.
  double max_step = 0;
  double horizon = 600;       ///< give up (settled = false) this long after the command ends (s); default 600
  /// A mode whose residual amplitude is below significance·|move| sets no sampling step; default 1e-9.
  double significance = 1e-9;
};

/// What a command does to a plant, measured the same way for every method.
struct Measurement {
  double move_start = 0;       ///< first non-zero command (s)
  double command_end = 0;      ///< last breakpoint: the command is constant after (s)
  double y_final = 0;          ///< G(0)·u(∞)
  double settle_time = 0;      ///< from move_start until |y − y_final| stays ≤ band·|move| (s); +inf if not within horizon
  double residual_vibration = 0;  ///< max |y − y_final| for t ≥ command_end, relative to |move|
  double residual_time = 0;    ///< where that max is (s)
  bool settled = true;         ///< the band was entered for good within the horizon
  long samples = 0;            ///< output samples evaluated
};

/// Measures u on `plant` for a move of size `move` (the desired output
/// change, y1). Throws NotApplicable for an unstable plant (no bounded
/// residual), InvalidArgument for a command whose last piece is not constant.
/// The residual peak is sampled (step ≤ max_step) and refined by parabolic
/// interpolation; the settle time is the last band crossing, bisected to 1e-9 s
/// (inside the command, sampled at 1/60 of the period of the fastest mode whose
/// contribution |w r x| at a breakpoint reaches 1e-3 of the band).
Measurement measure(const ModalPlant& plant, const lti::PiecewisePolynomial<double>& u, double move,
                    const MeasureSettings& settings = {});

}  // namespace flexinv::compare
