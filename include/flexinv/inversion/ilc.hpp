#pragma once
/// \file inversion/ilc.hpp
/// Method 3 of De Luca, Panzieri & Ulivi (section 3.3, eqs. (14)–(18)):
/// iterative learning of δ_d in the time domain, on the window [−Δ, T + Δ].
/// Each trial evaluates the deformation torque error e^(k) (eq. (16); with
/// ÿ_d and δ̈ as in eq. (5), which is what must hold — eq. (14) as printed
/// has ẏ_d and δ̇ there), stops when max_t ‖e^(k)‖∞ ≤ ε_e (eq. (17)), else
/// filters it with an FIR filter and applies the update.
///
/// Filters (circular FIR filters on the grid, applied in its frequency domain;
/// kernel_tolerance truncates the taps where they fall below a fraction of their peak):
///  - low_pass: the method as published. A zero-phase FIR low-pass of the
///    error — a first-order low-pass run forward and backward (filtfilt),
///    L(ω) = 1/(1 + ω²/ω_c²), taps (ω_c/2) e^{−ω_c|t|} — and the PD-like rule
///
///        δ^(k+1) = δ^(k) − K_LP e_f^(k) − K_LD ė_f^(k),               (18)
///
///    K_LP = gain_p K̄⁻¹, K_LD = gain_d K̄⁻¹ (K̄ the deformation stiffness at
///    θ̄: dimensionless gains, exact DC step for gain_p = 1). With e ≈ H δ,
///    H(ω) = K̄ − ω² B̄ + iω D̄, each frequency contracts by
///    |1 − (gain_p + iω gain_d) L(ω) λ_i(ω)|, λ_i the eigenvalues of K̄⁻¹ H.
///    Above the zeros λ_i ≈ −ω² μ_i (μ_i the eigenvalues of K̄⁻¹B̄) grows as
///    ω², and L falls as ω_c²/ω², so L λ_i tends to −ω_c² μ_i: the update
///    keeps learning at every frequency, which ε_e = 1e-6 N·m needs (the
///    error of a 7th-order path falls only as ω⁻², far past any mode).
///    The rule (learning_rule(), used when cutoff / gain_p are 0):
///    ω_c = min |z| over the zeros; gain_p = min(1, 1 / max_ω max_i L |λ_i|),
///    so the most amplified frequency is corrected at most once per trial;
///    gain_d = 0 unless set (the D term only adds phase, which helps against
///    a damping lag). It converges when every λ_i stays in the right half
///    plane: real-dominated zero pairs ±z (non-minimum phase, μ_i < 0). An
///    oscillatory zero pair (|Im z| > |Re z|, μ_i > 0) turns λ_i negative above
///    |z|; no positive filter contracts there, and the stop message says so.
///  - model_inverse (default, the fast option): the regularized inverse of
///    the damped linearization, F(ω) = (Hᴴ H + μ I)⁻¹ Hᴴ with
///    μ = (regularization ‖K̄‖₂)², δ^(k+1) = δ^(k) − gain_p F e^(k): a
///    relaxed Newton step with the linear model where H is well conditioned,
///    and a gain capped at 1/(2 regularization ‖K̄‖) near a lightly damped
///    zero, where the plain inverse would amplify the nonlinear mismatch.
///
/// Derivatives δ̇, δ̈ and ė_f are spectral on the periodic grid (the window
/// must let δ return to rest at its ends, which wrap_error reports).

#include "flexinv/inversion/fft.hpp"
#include "flexinv/settings.hpp"

#include <optional>

namespace flexinv::inversion {

/// The zero-phase FIR filter of the learning update.
enum class LearningFilter {
  model_inverse,  ///< Regularized inverse (Hᴴ H + μ I)⁻¹ Hᴴ of the damped linearization (default).
  low_pass,       ///< Zero-phase first-order low-pass (forward–backward) with cut-off ω_c and the PD rule (18).
};

/// "model_inverse" or "low_pass".
std::string to_string(LearningFilter filter);
/// The names of the LearningFilter values, in their order.
inline constexpr const char* learning_filter_names[] = {"model_inverse", "low_pass"};

/// Settings of the learning method (section 3.3).
struct IlcSettings {
  /// Samples N on the window, even, in [16, 2^22]; default 2048 (≈1.5 ms on a 3 s window).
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
  /// K_LP = gain_p K̄⁻¹ (dimensionless, >= 0); 0 (default): by the rule of
  /// the filter — 0.9 for model_inverse, learning_rule() for low_pass.
  double gain_p = 0.0;
  /// K_LD = gain_d K̄⁻¹ (gain_d in s, >= 0); default 0: the D term adds phase,
  /// useful only to offset a phase lag of heavy damping.
  double gain_d = 0.0;
  /// ω_c of the low_pass filter (rad/s); 0 (default): learning_rule().
  double cutoff = 0.0;
  /// ρ of the model_inverse regularization μ = (ρ ‖K̄‖₂)² (>= 0); default
  /// 1e-4: the update gain is capped at 5000/‖K̄‖ (1/(2ρ) relative to the DC
  /// gain), which matters only next to a zero on or very near the imaginary axis.
  double regularization = 1e-4;
  /// FIR taps are kept while ‖h_m‖ >= kernel_tolerance · max ‖h‖; default 0:
  /// every tap of the circular grid (an FIR of N taps). Truncation changes
  /// the contraction rate only, never the converged δ (which solves e = 0
  /// whatever the filter); cutting taps that carry the highest frequencies
  /// stops their learning.
  double kernel_tolerance = 0.0;
  /// θ̄ for K̄, B̄; default: the final configuration at rest at y_d(T+Δ).
  std::optional<VectorXd> theta_bar;
  /// Largest accepted wrap error relative to max_t ‖δ‖∞ for window_ok; default 1e-4.
  double wrap_tolerance = 1e-4;
  /// Called after every trial's residual (stage "ilc", iteration = trials done,
  /// figure = max_t ‖e‖∞ in N·m, total = max_iterations + 1); default: none.
  ProgressCallback progress{};

  /// The field descriptors (settings.hpp). samples ≤ 2^22: more do not fit the
  /// per-sample matrices in memory. gain_p has no upper bound: a gain that
  /// over-corrects (≥ 2 for model_inverse) is a diverged status, not a bad argument.
  static constexpr const char* settings_name = "IlcSettings";
  static constexpr auto fields() {
    using S = IlcSettings;
    return std::tuple{
        field("samples", &S::samples, closed(16, 1 << 22), "", "samples on the window, even"),
        field("tolerance", &S::tolerance, above(0), "N m", "eps_e of eq. (17)"),
        field("max_iterations", &S::max_iterations, at_least(1), "", "trial cap"),
        field("divergence_factor", &S::divergence_factor, above(1), "", "diverged when the residual exceeds this x its first value"),
        field("max_tip_deflection", &S::max_tip_deflection, above(0), "rad", "diverged above this tip deflection (Assumption 1)"),
        choice("filter", &S::filter, learning_filter_names, "learning filter"),
        field("gain_p", &S::gain_p, at_least(0), "", "K_LP = gain_p K^-1 (0: by the documented rule)", "0 takes the rule"),
        field("gain_d", &S::gain_d, at_least(0), "s", "K_LD = gain_d K^-1"),
        field("cutoff", &S::cutoff, at_least(0), "rad/s", "low_pass cutoff (0: smallest zero magnitude)"),
        field("regularization", &S::regularization, at_least(0), "", "model_inverse: rho of mu = (rho ||K||)^2 in (H^H H + mu)^-1 H^H"),
        field("kernel_tolerance", &S::kernel_tolerance, below(1, 0), "", "FIR taps kept while ||h_m|| >= this x max ||h|| (0: all)"),
        field("wrap_tolerance", &S::wrap_tolerance, above(0), "", "largest accepted wrap error relative to the peak deformation"),
    };
  }
  /// samples even (the half-spectrum of the FFT).
  void check_relations(const SettingNames& n) const {
    if (samples % 2) n.fail("samples", samples, "must be even");
  }

  /// Throws InvalidArgument naming the field unless every setting is valid.
  void validate() const;
};

/// Result of invert_ilc(); residual_history holds max_t ‖e^(k)‖∞ per trial (N·m).
struct IlcResult : IterationReport {
  PeriodicSignal delta;            ///< δ_d on the window.
  LinearDeformation linearization; ///< K̄, B̄, D̄ at θ̄.
  VectorXd theta_bar;              ///< The θ̄ used.
  int fir_half_length = 0;         ///< FIR taps on each side of the centre tap.
  LearningFilter filter = LearningFilter::model_inverse;  ///< The filter used.
  double gain_p = 0.0;             ///< The gain_p used (after the rule).
  double gain_d = 0.0;             ///< The gain_d used.
  double cutoff = 0.0;             ///< ω_c used by low_pass (rad/s); 0 for model_inverse.
  /// Largest linear contraction factor max_ω max_i |1 − g L λ_i| over the
  /// frequencies the filter passes (L >= 1e-3); > 1 predicts divergence there.
  double worst_contraction = 0.0;
  /// The frequency of worst_contraction (rad/s).
  double worst_frequency = 0.0;
  double wrap_error = 0.0;         ///< As FftResult::wrap_error.
  double wrap_relative = 0.0;      ///< wrap_error / max_t ‖δ‖∞.
  bool window_ok = false;          ///< wrap_relative <= wrap_tolerance.
  double max_tip_deflection = 0.0; ///< max_t ‖Φ_δ δ(t)‖∞ (rad).
  WindowVerdict window;            ///< The window check in full (as FftResult::window).
};

/// The documented low_pass rule (see the file comment): ω_c from the zeros of
/// `lin`, gain_p from the largest L(ω) |λ_i(ω)| on the grid of `window`.
struct LearningRule {
  double cutoff = 0.0;  ///< ω_c (rad/s).
  double gain_p = 0.0;  ///< gain_p.
};
/// `cutoff` > 0 fixes ω_c and only gain_p follows the rule. Throws
/// NotApplicable if ω_c must come from the zeros and `lin` has none.
LearningRule learning_rule(const LinearDeformation& lin, const Window& window, double cutoff = 0.0);

/// Method 3: δ_d on [t_begin, t_end) = [−Δ, T + Δ) by iterative learning,
/// starting from δ^(0) ≡ 0. Throws InvalidArgument on bad settings,
/// NotApplicable if K̄ is singular (K_LP undefined). Stop messages name the
/// cause (a frequency the rule cannot contract, a lightly damped zero) and
/// only suggest what would change the outcome.
IlcResult invert_ilc(const DeformationDynamics& dyn, const TipPath& path, double t_begin, double t_end,
                     const IlcSettings& settings = {});

}  // namespace flexinv::inversion
