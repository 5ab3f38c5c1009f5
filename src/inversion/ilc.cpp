#include "flexinv/inversion/ilc.hpp"

#include <Eigen/LU>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace flexinv::inversion {

namespace {

using Complex = std::complex<double>;
using CMatrixXd = Matrix<Complex>;

// Distance of sample m from the centre tap on the circular grid.
int circular_offset(int m, int n) { return m <= n / 2 ? m : n - m; }

// FIR taps (Ne² rows, entry (r, c) at row r + Ne c; N columns, tap m at
// column m, negative offsets wrapped) of the learning filter, truncated.
MatrixXd filter_taps(const IlcSettings& s, const LinearDeformation& lin, const Window& w, int& half_length) {
  const int ne = static_cast<int>(lin.stiffness.rows());
  const int n = w.samples;
  MatrixXd taps = MatrixXd::Zero(ne * ne, n);
  if (s.filter == LearningFilter::model_inverse) {
    // Spectrum K̄ (K̄ − ω² B̄)⁻¹ at the grid frequencies (real: zero phase).
    CMatrixXd spec(ne * ne, n / 2);
    for (int k = 0; k < n / 2; ++k) {
      const double om = 2.0 * std::numbers::pi * k / w.period();
      Eigen::PartialPivLU<MatrixXd> lu((lin.stiffness - om * om * lin.mass).transpose());
      flexinv::detail::require<NotApplicable>(
          lu.rcond() > 1e-13, "the undamped deformation operator K̄ − ω² B̄ is singular at ω = ", om,
          " rad/s: the model_inverse learning filter has no decaying kernel; use filter low_pass");
      // (K̄ (K̄ − ω²B̄)⁻¹)ᵀ = (K̄ − ω²B̄)⁻ᵀ K̄ᵀ.
      const MatrixXd h = lu.solve(lin.stiffness.transpose()).transpose();
      for (int c = 0; c < ne; ++c)
        for (int r = 0; r < ne; ++r) spec(r + ne * c, k) = Complex(h(r, c), 0.0);
    }
    taps = PeriodicSignal::from_spectrum(w, spec).samples();
  } else {
    const double wc = s.cutoff > 0 ? s.cutoff
                                   : (lin.zero_magnitudes.empty() ? 0.0 : lin.zero_magnitudes.front());
    flexinv::detail::require<NotApplicable>(wc > 0, "ilc.cutoff is 0 and the linearization has no zero to "
                                                    "take it from; set ilc.cutoff (rad/s)");
    double sum = 0;
    VectorXd g(n);
    for (int m = 0; m < n; ++m) {
      const double t = circular_offset(m, n) * w.step();
      g[m] = std::exp(-0.5 * t * t * wc * wc);
      sum += g[m];
    }
    for (int i = 0; i < ne; ++i) taps.row(i + ne * i) = g.transpose() / sum;
  }
  // Truncate: keep the offsets whose taps reach kernel_tolerance of the peak.
  VectorXd mag(n);
  for (int m = 0; m < n; ++m) mag[m] = taps.col(m).lpNorm<Eigen::Infinity>();
  const double peak = mag.maxCoeff();
  half_length = 0;
  for (int m = 0; m < n; ++m)
    if (mag[m] >= s.kernel_tolerance * peak) half_length = std::max(half_length, circular_offset(m, n));
  for (int m = 0; m < n; ++m)
    if (circular_offset(m, n) > half_length) taps.col(m).setZero();
  return taps;
}

}  // namespace

void IlcSettings::validate() const {
  flexinv::detail::require(samples >= 16 && samples % 2 == 0, "ilc.samples must be even and >= 16 (got ",
                           samples, ")");
  flexinv::detail::require_positive("ilc.tolerance (epsilon_e, N m)", tolerance);
  flexinv::detail::require(max_iterations >= 1, "ilc.max_iterations must be >= 1 (got ", max_iterations, ")");
  flexinv::detail::require(divergence_factor > 1.0, "ilc.divergence_factor must be > 1 (got ",
                           divergence_factor, ")");
  flexinv::detail::require_positive("ilc.max_tip_deflection", max_tip_deflection);
  flexinv::detail::require_positive("ilc.gain_p (K_LP = gain_p K̄⁻¹)", gain_p);
  flexinv::detail::require(std::isfinite(gain_d) && gain_d >= 0,
                           "ilc.gain_d (K_LD = gain_d K̄⁻¹, s) must be >= 0 (got ", gain_d, ")");
  flexinv::detail::require(std::isfinite(cutoff) && cutoff >= 0, "ilc.cutoff must be >= 0 rad/s (got ",
                           cutoff, "); 0 takes the smallest zero magnitude");
  flexinv::detail::require(kernel_tolerance >= 0 && kernel_tolerance < 1,
                           "ilc.kernel_tolerance must be in [0, 1) (got ", kernel_tolerance, ")");
  flexinv::detail::require_positive("ilc.wrap_tolerance", wrap_tolerance);
  if (theta_bar) flexinv::detail::require_all_finite("ilc.theta_bar", *theta_bar);
}

IlcResult invert_ilc(const DeformationDynamics& dyn, const TipPath& path, double t_begin, double t_end,
                     const IlcSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  const Window window{t_begin, t_end, settings.samples};
  window.validate();
  const int ne = dyn.deformations();
  const int n = window.samples;
  const std::vector<TipSample> tips = detail::sample_path(path, window, dyn.joints());

  IlcResult res;
  res.theta_bar = settings.theta_bar ? *settings.theta_bar
                                     : dyn.joint_angles(path(t_end).y, dyn.rest_deformation(path(t_end).y));
  flexinv::detail::require_size("ilc.theta_bar", res.theta_bar.size(), dyn.joints());
  res.linearization = dyn.linearize(res.theta_bar);
  const LinearDeformation& lin = res.linearization;
  Eigen::FullPivLU<MatrixXd> k_lu(lin.stiffness);
  flexinv::detail::require<NotApplicable>(k_lu.isInvertible(),
                                          "the deformation stiffness K̄ is singular: K_LP = gain_p K̄⁻¹ "
                                          "is undefined; check model.stiffness()");
  const MatrixXd k_inv = k_lu.inverse();

  // FIR frequency response, one-sided, Ne × Ne per grid frequency.
  const MatrixXd taps = filter_taps(settings, lin, window, res.fir_half_length);
  const CMatrixXd fir = PeriodicSignal(window, taps).spectrum();

  PeriodicSignal delta(window, MatrixXd::Zero(ne, n));
  MatrixXd e(ne, n);
  double first = 0.0;
  res.stop_reason = StopReason::max_iterations;
  res.message = flexinv::detail::message("max_t ‖e‖ did not reach ε_e = ", settings.tolerance, " N·m within ",
                                         settings.max_iterations, " updates");
  for (int k = 0;; ++k) {
    // eq. (16): the deformation torque error of trial k.
    for (int j = 0; j < n; ++j) e.col(j) = dyn.residual(tips[static_cast<std::size_t>(j)], delta.grid_sample(j));
    const double r = e.allFinite() ? e.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
    res.residual_history.push_back(r);
    res.iterations = k;
    if (k == 0) first = r;
    double deflection = 0.0;
    for (int j = 0; j < n; ++j)
      deflection = std::max(deflection, dyn.tip_deflection(delta.samples().col(j)).lpNorm<Eigen::Infinity>());
    if (r <= settings.tolerance) {  // eq. (17)
      res.stop_reason = StopReason::converged;
      res.message = flexinv::detail::message("max_t ‖e‖ = ", r, " N·m <= ε_e = ", settings.tolerance,
                                             " after ", k, " updates");
      break;
    }
    if (!std::isfinite(r) || r > settings.divergence_factor * first) {
      res.stop_reason = StopReason::diverged;
      res.message = flexinv::detail::message("max_t ‖e‖ = ", r, " N·m after ", k, " updates grew beyond ",
                                             settings.divergence_factor, " × its first value ", first,
                                             "; lower ilc.gain_p / gain_d or use filter model_inverse");
      break;
    }
    if (deflection > settings.max_tip_deflection) {
      res.stop_reason = StopReason::diverged;
      res.message = flexinv::detail::message(
          "tip deflection ", deflection, " rad exceeds max_tip_deflection ", settings.max_tip_deflection,
          " rad after ", k, " updates: the path leaves the small-deformation model (Assumption 1)");
      break;
    }
    if (k == settings.max_iterations) break;
    // eq. (18) in the frequency domain of the grid: circular FIR filtering.
    const CMatrixXd espec = PeriodicSignal(window, e).spectrum();
    CMatrixXd dspec = delta.spectrum();
    for (int q = 0; q < n / 2; ++q) {
      CMatrixXd f(ne, ne);
      for (int c = 0; c < ne; ++c)
        for (int rr = 0; rr < ne; ++rr) f(rr, c) = fir(rr + ne * c, q);
      const Eigen::VectorXcd ef = f * espec.col(q);
      const double om = 2.0 * std::numbers::pi * q / window.period();
      const Eigen::VectorXcd step =
          settings.gain_p * (k_inv * ef) + settings.gain_d * Complex(0.0, om) * (k_inv * ef);
      dspec.col(q) -= step;
    }
    delta = PeriodicSignal::from_spectrum(window, dspec);
  }
  res.delta = delta;
  res.final_residual = res.residual_history.back();
  if (std::isfinite(res.final_residual)) {
    res.wrap_error = detail::wrap_error(dyn, path, delta, lin);
    const double peak = delta.samples().lpNorm<Eigen::Infinity>();
    res.wrap_relative = peak > 0 ? res.wrap_error / peak : 0.0;
    for (int j = 0; j < n; ++j)
      res.max_tip_deflection =
          std::max(res.max_tip_deflection, dyn.tip_deflection(delta.samples().col(j)).lpNorm<Eigen::Infinity>());
  } else {
    res.wrap_error = res.wrap_relative = std::numeric_limits<double>::infinity();
  }
  res.window_ok = res.wrap_relative <= settings.wrap_tolerance;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
