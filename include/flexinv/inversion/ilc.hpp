#pragma once
/// \file inversion/ilc.hpp
/// Method 3 of De Luca, Panzieri & Ulivi (section 3.3, eqs. (14)–(18)):
/// iterative learning of δ_d in the time domain, on the window [−Δ, T + Δ].
/// Each trial evaluates the deformation torque error e^(k) (eq. (16); with
/// ÿ_d and δ̈ as in eq. (5), which is what must hold — eq. (14) as printed
/// has ẏ_d and δ̇ there), stops when max_t ‖e^(k)‖∞ ≤ ε_e (eq. (17)), else
/// filters it with a zero-phase FIR filter and applies the PD-like update
///
///     δ^(k+1) = δ^(k) − K_LP e_f^(k) − K_LD ė_f^(k)                     (18)
///
/// with K_LP = gain_p K̄⁻¹ and K_LD = gain_d K̄⁻¹ (K̄ the deformation
/// stiffness of the linearization at θ̄, which makes the gains
/// dimensionless and the DC step exact for gain_p = 1).
///
/// Filters (the taps are symmetric in time, hence zero phase, and are
/// truncated where they fall below kernel_tolerance of their peak):
///  - model_inverse (default): the non-causal impulse response of
///    K̄ (K̄ − ω² B̄)⁻¹, the undamped linearized deformation dynamics at θ̄;
///    with it the update is a relaxed Newton step and the error contracts at
///    every frequency by about |1 − gain_p| plus the nonlinear and damping
///    mismatch. Converges in a few tens of trials on FLEXARM.
///  - low_pass: a Gaussian FIR e^{−ω²/(2ω_c²)}, the classical choice of
///    Panzieri & Ulivi's learning controllers; it only learns below ω_c and
///    needs gain_p · max_ω |1 − ω² λ(B̄K̄⁻¹)| e^{−ω²/2ω_c²} < 2 to converge.
///
/// Derivatives δ̇, δ̈ and ė_f are spectral on the periodic grid (the window
/// must let δ return to rest at its ends, which wrap_error reports).

#include "flexinv/inversion/fft.hpp"

#include <optional>

namespace flexinv::inversion {

/// The zero-phase FIR filter of the learning update.
enum class LearningFilter {
  model_inverse,  ///< Truncated impulse response of K̄ (K̄ − ω² B̄)⁻¹ (default).
  low_pass,       ///< Gaussian low-pass with cutoff ω_c.
};

/// Settings of the learning method (section 3.3).
struct IlcSettings {
  /// Samples N on the window, even; default 2048 (≈1.5 ms on a 3 s window).
  int samples = 2048;
  /// ε_e of eq. (17) (N·m); default 1e-6, the value of the FLEXARM experiment.
  double tolerance = 1e-6;
  /// Trial cap; default 100.
  int max_iterations = 100;
  /// Diverged when max_t ‖e‖∞ exceeds divergence_factor × its first value; default 1e3.
  double divergence_factor = 1e3;
  /// Diverged when the tip deflection ‖Φ_δ δ‖∞ exceeds this (rad): the path has
  /// left the small-deformation model (Assumption 1); default 0.35 rad (20°).
  double max_tip_deflection = 0.35;
  /// The learning filter; default model_inverse.
  LearningFilter filter = LearningFilter::model_inverse;
  /// K_LP = gain_p K̄⁻¹ (dimensionless gain_p > 0); default 0.9.
  double gain_p = 0.9;
  /// K_LD = gain_d K̄⁻¹ (gain_d in s, >= 0); default 0: the D term adds phase,
  /// useful only to offset a phase lag of heavy damping.
  double gain_d = 0.0;
  /// ω_c of the low_pass filter (rad/s); 0 (default) = the smallest zero magnitude.
  double cutoff = 0.0;
  /// FIR taps are kept while ‖h_m‖ >= kernel_tolerance · max ‖h‖; default 0:
  /// every tap of the circular grid (an FIR of N taps). Truncation changes
  /// the contraction rate only, never the converged δ (which solves e = 0
  /// whatever the filter); but the model_inverse taps have a kink at t = 0
  /// whose aliasing leaves a floor of about 1e-5 of the peak, and cutting
  /// above it stops the learning of the highest frequencies.
  double kernel_tolerance = 0.0;
  /// θ̄ for K̄, B̄; default: the final configuration at rest at y_d(T+Δ).
  std::optional<VectorXd> theta_bar;
  /// Largest accepted wrap error relative to max_t ‖δ‖∞ for window_ok; default 1e-4.
  double wrap_tolerance = 1e-4;

  /// Throws InvalidArgument naming the field unless every setting is valid.
  void validate() const;
};

/// Result of invert_ilc(); residual_history holds max_t ‖e^(k)‖∞ per trial (N·m).
struct IlcResult : IterationReport {
  PeriodicSignal delta;            ///< δ_d on the window.
  LinearDeformation linearization; ///< K̄, B̄, D̄ at θ̄.
  VectorXd theta_bar;              ///< The θ̄ used.
  int fir_half_length = 0;         ///< FIR taps on each side of the centre tap.
  double wrap_error = 0.0;         ///< As FftResult::wrap_error.
  double wrap_relative = 0.0;      ///< wrap_error / max_t ‖δ‖∞.
  bool window_ok = false;          ///< wrap_relative <= wrap_tolerance.
  double max_tip_deflection = 0.0; ///< max_t ‖Φ_δ δ(t)‖∞ (rad).
};

/// Method 3: δ_d on [t_begin, t_end) = [−Δ, T + Δ) by iterative learning,
/// starting from δ^(0) ≡ 0. Throws InvalidArgument on bad settings,
/// NotApplicable if the model_inverse filter does not exist (K̄ − ω² B̄
/// singular at a grid frequency: a zero on the imaginary axis; use low_pass).
IlcResult invert_ilc(const DeformationDynamics& dyn, const TipPath& path, double t_begin, double t_end,
                     const IlcSettings& settings = {});

}  // namespace flexinv::inversion
