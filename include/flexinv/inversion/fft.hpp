#pragma once
/// \file inversion/fft.hpp
/// Method 2 of De Luca, Panzieri & Ulivi (section 3.2, eqs. (9)–(13)):
/// iterative inversion in the frequency domain. On the window [−Δ, T + Δ]
/// the deformation equation is split as B̄ δ̈ + D̄ δ̇ + K̄ δ + f = 0 (eq. (10))
/// with B̄ the linearization at θ̄; each step solves the periodic problem
/// B̄ δ̈ + D̄ δ̇ + K̄ δ = −f^(k) (eq. (13)) exactly on the sample grid by FFT,
/// then re-evaluates f^(k+1) (eq. (12)), until max_t ‖δ^(k+1) − δ^(k)‖ ≤ ε_δ.
///
/// The periodic solution equals the bounded (non-causal) one only if the
/// window is long enough for the preload and discharge to die out at its
/// ends; FftResult::wrap_error reports what the periodic wrap leaves there.
///
/// PeriodicSignal, the trigonometric interpolant on the grid, is also the
/// representation the learning method (ilc.hpp) and the nominal trajectory
/// (nominal.hpp) use: it gives δ, δ̇, δ̈ at any time, not only on the grid.

#include "flexinv/inversion/deformation.hpp"

#include <optional>

namespace flexinv::inversion {

/// Uniform periodic sample grid t_j = t_begin + j (t_end − t_begin)/N,
/// j = 0..N−1, on the window [t_begin, t_end) = [−Δ, T + Δ).
struct Window {
  double t_begin = 0.0;  ///< −Δ (s).
  double t_end = 1.0;    ///< T + Δ (s).
  int samples = 2048;    ///< N, even, >= 16.

  /// Throws InvalidArgument naming the field unless t_begin < t_end, both
  /// finite, and samples is even and >= 16.
  void validate() const;
  /// Window length t_end − t_begin (s): the period of the FFT.
  double period() const { return t_end - t_begin; }
  /// Sample spacing (s).
  double step() const { return period() / samples; }
  /// Time of sample j.
  double time(int j) const { return t_begin + j * step(); }
};

/// A real vector signal on a periodic grid, held as its trigonometric
/// interpolant (the Nyquist component is dropped). Invariant: samples() is
/// even, spectrum has channels() × samples()/2 one-sided coefficients.
class PeriodicSignal {
 public:
  PeriodicSignal() = default;
  /// From grid samples, channels × N (N even >= 2).
  PeriodicSignal(const Window& window, const MatrixXd& samples);
  /// From one-sided DFT coefficients X_k, k = 0..N/2−1 (channels × N/2).
  static PeriodicSignal from_spectrum(const Window& window, const Matrix<std::complex<double>>& x);

  /// The grid.
  const Window& window() const { return window_; }
  /// Number of channels (rows).
  int channels() const { return static_cast<int>(spectrum_.rows()); }
  /// Grid values, channels × N.
  const MatrixXd& samples() const { return values_[0]; }
  /// Grid values of the derivative of the given order (0, 1, 2), spectral.
  const MatrixXd& grid_derivative(int order) const;
  /// One-sided DFT coefficients X_k, k = 0..N/2−1.
  const Matrix<std::complex<double>>& spectrum() const { return spectrum_; }
  /// The interpolant's derivative of the given order at any time t (periodic).
  VectorXd value(double t, int order = 0) const;
  /// (δ, δ̇, δ̈) at time t.
  DeformationSample sample(double t) const;
  /// (δ, δ̇, δ̈) at grid sample j.
  DeformationSample grid_sample(int j) const;

 private:
  void fill_grid_values();
  Window window_;
  Matrix<std::complex<double>> spectrum_;  // one-sided X_k
  MatrixXd values_[3];                     // δ, δ̇, δ̈ on the grid
};

/// Periodic solution of mass x̄'' + damping x̄' + stiffness x̄ = forcing on
/// the grid of `window`, exact for the trigonometric interpolant of the
/// forcing (channels × N). Throws NotApplicable if the operator is singular
/// at a grid frequency (a resonance on the grid).
PeriodicSignal solve_periodic(const LinearDeformation& lin, const Window& window,
                              const MatrixXd& forcing);

/// Settings of the frequency-domain method (section 3.2).
struct FftSettings {
  /// Samples N on the window, even; default 2048 (≈1.5 ms on a 3 s window).
  int samples = 2048;
  /// ε_δ of step 3: stop when max_t ‖δ^(k+1) − δ^(k)‖∞ ≤ tolerance; default 1e-12.
  double tolerance = 1e-12;
  /// Iteration cap; default 100.
  int max_iterations = 100;
  /// Diverged when a step exceeds divergence_factor × the first step; default 1e3.
  double divergence_factor = 1e3;
  /// Diverged when the tip deflection ‖Φ_δ δ‖∞ exceeds this (rad): the path has
  /// left the small-deformation model (Assumption 1); default 0.35 rad (20°).
  double max_tip_deflection = 0.35;
  /// The configuration θ̄ of eq. (9); default: the final one, θ at rest at y_d(T+Δ).
  std::optional<VectorXd> theta_bar;
  /// Largest accepted wrap error relative to max_t ‖δ‖∞ for window_ok; default 1e-4.
  double wrap_tolerance = 1e-4;

  /// Throws InvalidArgument naming the field unless every setting is valid.
  void validate() const;
};

/// Result of invert_fft().
struct FftResult : IterationReport {
  PeriodicSignal delta;            ///< δ_d on the window (δ, δ̇, δ̈ at any t).
  LinearDeformation linearization; ///< B̄, D̄, K̄ at θ̄ (eq. (10)).
  VectorXd theta_bar;              ///< The θ̄ used.
  /// What the periodic wrap leaves at the window ends (deformation units):
  /// max of ‖δ(end) − δ_rest(end)‖∞ and ‖δ̇(end)‖∞/|z_min| (detail::wrap_error).
  double wrap_error = 0.0;
  /// wrap_error / max_t ‖δ‖∞.
  double wrap_relative = 0.0;
  /// wrap_relative <= FftSettings::wrap_tolerance: the window is long enough.
  bool window_ok = false;
  /// max_t ‖Φ_δ δ(t)‖∞ (rad).
  double max_tip_deflection = 0.0;
};

/// Method 2: bounded δ_d on [t_begin, t_end) = [−Δ, T + Δ) for the tip path.
/// Throws InvalidArgument on bad settings or window; numerical outcomes are
/// in the result's stop_reason.
FftResult invert_fft(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                     double t_end, const FftSettings& settings = {});

namespace detail {
/// What the periodic wrap leaves where the grid joins t_end to t_begin: the
/// largest of ‖δ − δ_rest(y(end))‖∞ at both ends and ‖δ̇‖∞ / |z_min| (the
/// slowest zero of `lin`); the bounded non-periodic solution has 0 at ±∞.
double wrap_error(const DeformationDynamics& dyn, const TipPath& path, const PeriodicSignal& delta,
                  const LinearDeformation& lin);
/// max_t ‖e(t)‖∞ over the grid.
double max_residual(const DeformationDynamics& dyn, const std::vector<TipSample>& tips,
                    const PeriodicSignal& delta);
/// The tip path sampled on the window grid.
std::vector<TipSample> sample_path(const TipPath& path, const Window& window, int outputs);
}  // namespace detail

}  // namespace flexinv::inversion
