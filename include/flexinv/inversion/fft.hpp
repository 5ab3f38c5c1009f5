#pragma once
/// \file inversion/fft.hpp
/// Method 2 of De Luca, Panzieri & Ulivi (section 3.2, eqs. (9)–(13)):
/// iterative inversion in the frequency domain. On the window [−Δ, T + Δ]
/// the deformation equation is split as B̄ δ̈ + D̄ δ̇ + K̄ δ + f = 0 (eq. (10))
/// with B̄ the linearization at θ̄; each step solves the periodic problem
/// B̄ δ̈ + D̄ δ̇ + K̄ δ = −f^(k) (eq. (13)) exactly on the sample grid by FFT,
/// then re-evaluates f^(k+1) (eq. (12)), until max_t ‖δ^(k+1) − δ^(k)‖ ≤ ε_δ;
/// it then returns δ^(k), the iterate whose residual it has evaluated.
///
/// The periodic solution equals the bounded (non-causal) one only if the
/// window is long enough for the preload and discharge to die out at its
/// ends; FftResult::wrap_error reports what the periodic wrap leaves there.
///
/// PeriodicSignal, the trigonometric interpolant on the grid, is also the
/// representation the learning method (ilc.hpp) and the nominal trajectory
/// (nominal.hpp) use: it gives δ, δ̇, δ̈ at any time, not only on the grid.

#include "flexinv/inversion/deformation.hpp"
#include "flexinv/progress.hpp"
#include "flexinv/settings.hpp"

#include <optional>

namespace flexinv::inversion {

/// Uniform periodic sample grid t_j = t_begin + j (t_end − t_begin)/N,
/// j = 0..N−1, on the window [t_begin, t_end) = [−Δ, T + Δ).
struct Window {
  double t_begin = 0.0;  ///< −Δ (s).
  double t_end = 1.0;    ///< T + Δ (s).
  int samples = 2048;    ///< N, even, in [16, 2^22].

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
  /// One-sided DFT coefficients of grid samples (channels × N), without
  /// forming the derivative grids: PeriodicSignal(window, samples).spectrum().
  static Matrix<std::complex<double>> spectrum_of(const Window& window, const MatrixXd& samples);
  /// Grid values of the signal with one-sided coefficients x, without the
  /// derivative grids: from_spectrum(window, x).samples().
  static MatrixXd samples_of(const Window& window, const Matrix<std::complex<double>>& x);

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

/// The periodic operator H(ω_k) = K̄ − ω_k² B̄ + iω_k D̄ of a linearization on
/// the grid frequencies of a window, factored once (its inverse at every
/// ω_k), so that each solve is one FFT, N/2 small products and one inverse FFT.
class PeriodicOperator {
 public:
  /// Factors H(ω_k), k = 0..N/2−1. Throws NotApplicable naming ω if H is
  /// singular there (reciprocal condition <= 1e-13: a resonance on the grid).
  PeriodicOperator(const LinearDeformation& lin, const Window& window);
  /// The grid.
  const Window& window() const { return window_; }
  /// Periodic x̄ with B̄ x̄'' + D̄ x̄' + K̄ x̄ = forcing (channels × N).
  PeriodicSignal solve(const MatrixXd& forcing) const;
  /// One step of eq. (13) from x: the periodic x̄ with
  /// B̄ x̄'' + D̄ x̄' + K̄ x̄ = B̄ x'' + D̄ x' + K̄ x − residual, i.e. the spectrum
  /// X − H(ω)⁻¹ R: one FFT per channel of the residual (channels × N), the
  /// linear part of x needs none. Equal to solve() of that right-hand side.
  PeriodicSignal correct(const PeriodicSignal& x, const MatrixXd& residual) const;

 private:
  Window window_;
  Eigen::Index ne_ = 0;
  Matrix<std::complex<double>> inverse_;  // H(ω_k)⁻¹ in columns k N_e … (k + 1) N_e − 1
};

/// Periodic solution of mass x̄'' + damping x̄' + stiffness x̄ = forcing on
/// the grid of `window`, exact for the trigonometric interpolant of the
/// forcing (channels × N). Throws NotApplicable if the operator is singular
/// at a grid frequency (a resonance on the grid).
PeriodicSignal solve_periodic(const LinearDeformation& lin, const Window& window,
                              const MatrixXd& forcing);

/// Settings of the frequency-domain method (section 3.2).
struct FftSettings {
  /// Samples N on the window, even, in [16, 2^22]; default 2048 (≈1.5 ms on a 3 s window).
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
  /// Called after every iteration (stage "fft", figure = the step
  /// max_t ‖δ^(k+1) − δ^(k)‖∞, total = max_iterations); default: none.
  ProgressCallback progress{};

  /// The field descriptors (settings.hpp). samples ≤ 2^22: more do not fit the
  /// per-sample matrices in memory.
  static constexpr const char* settings_name = "FftSettings";
  static constexpr auto fields() {
    using S = FftSettings;
    return std::tuple{
        field("samples", &S::samples, closed(16, 1 << 22), "", "samples on the window, even"),
        field("tolerance", &S::tolerance, above(0), "rad", "step size at stop"),
        field("max_iterations", &S::max_iterations, at_least(1), "", "iteration cap"),
        field("divergence_factor", &S::divergence_factor, above(1), "", "diverged when a step exceeds this x the first step"),
        field("max_tip_deflection", &S::max_tip_deflection, above(0), "rad", "diverged above this tip deflection (Assumption 1)"),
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

/// Result of invert_fft(). Stop messages name the cause: a tip deflection or
/// a growing step that concentrates next to a lightly damped zero pair is
/// reported as that zero pair, not as Assumption 1.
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
  /// The window check in full: required Δ from the slowest |Re z|, whether a
  /// longer Δ helps, and a message naming the slowest zero when it fails.
  WindowVerdict window;
  /// max_t ‖Φ_δ δ(t)‖∞ (rad).
  double max_tip_deflection = 0.0;
};

/// Method 2: bounded δ_d on [t_begin, t_end) = [−Δ, T + Δ) for the tip path.
/// Throws InvalidArgument on bad settings or window; numerical outcomes are
/// in the result's status.
FftResult invert_fft(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                     double t_end, const FftSettings& settings = {});

namespace detail {
/// What invert_fft and invert_ilc share: the window, the sampled path, θ̄
/// (default: θ at rest at y_d(t_end)) and the linearization at θ̄.
struct InversionSetup {
  Window window;
  TipGrid tips;
  VectorXd theta_bar;
  LinearDeformation linearization;
};
/// Validates the window, samples the path, picks θ̄ and linearizes; `field`
/// ("fft", "ilc") prefixes the names in error messages.
InversionSetup setup_inversion(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                               double t_end, int samples, const std::optional<VectorXd>& theta_bar,
                               const std::string& field);
/// What the periodic wrap leaves where the grid joins t_end to t_begin: the
/// largest of ‖δ − δ_rest(y(end))‖∞ at both ends and ‖δ̇‖∞ / |z| (the
/// zero of `lin` with the smallest |Re z|); the bounded solution has 0 at ±∞.
double wrap_error(const DeformationDynamics& dyn, const TipPath& path, const PeriodicSignal& delta,
                  const LinearDeformation& lin);
/// The window check: ok when wrap_relative <= tolerance; otherwise the Δ at
/// which e^{−min_decay Δ} reaches the tolerance, and whether that Δ is
/// practical (<= 10 × the window) or the slowest zero is too close to the
/// imaginary axis, in a message naming the zero.
WindowVerdict window_verdict(const LinearDeformation& lin, const Window& window, double wrap_relative,
                             double tolerance);
/// Why an iteration grew: if the spectrum of `growth` (channels × N) peaks
/// next to a lightly damped zero of `lin` (|Re z|/|z| < 0.05, within
/// max(5 |Re z|, 3 grid spacings) of |Im z|), a sentence naming that zero;
/// else empty.
std::string growth_cause(const LinearDeformation& lin, const Window& window, const MatrixXd& growth);
/// The tip path sampled on the window grid.
TipGrid sample_path(const TipPath& path, const Window& window, int outputs);
}  // namespace detail

}  // namespace flexinv::inversion
