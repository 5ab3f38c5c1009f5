#include "flexinv/inversion/fft.hpp"

#include <Eigen/LU>
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

namespace flexinv::inversion {

namespace {

using Complex = std::complex<double>;
using CMatrixXd = Matrix<Complex>;

// One-sided DFT (k = 0..N/2−1) of every row of `samples`.
CMatrixXd one_sided_dft(const MatrixXd& samples) {
  const Eigen::Index n = samples.cols();
  Eigen::FFT<double> fft;
  CMatrixXd x(samples.rows(), n / 2);
  std::vector<double> in(static_cast<std::size_t>(n));
  std::vector<Complex> out;
  for (Eigen::Index r = 0; r < samples.rows(); ++r) {
    for (Eigen::Index j = 0; j < n; ++j) in[static_cast<std::size_t>(j)] = samples(r, j);
    fft.fwd(out, in);
    for (Eigen::Index k = 0; k < n / 2; ++k) x(r, k) = out[static_cast<std::size_t>(k)];
  }
  return x;
}

// Grid samples of the real signal with one-sided coefficients x (Nyquist 0).
MatrixXd inverse_dft(const CMatrixXd& x, Eigen::Index n) {
  Eigen::FFT<double> fft;
  MatrixXd samples(x.rows(), n);
  std::vector<Complex> in(static_cast<std::size_t>(n));
  std::vector<Complex> out;
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    in.assign(static_cast<std::size_t>(n), Complex(0.0, 0.0));
    in[0] = Complex(x(r, 0).real(), 0.0);
    for (Eigen::Index k = 1; k < n / 2; ++k) {
      in[static_cast<std::size_t>(k)] = x(r, k);
      in[static_cast<std::size_t>(n - k)] = std::conj(x(r, k));
    }
    fft.inv(out, in);
    for (Eigen::Index j = 0; j < n; ++j) samples(r, j) = out[static_cast<std::size_t>(j)].real();
  }
  return samples;
}

double omega(const Window& w, Eigen::Index k) { return 2.0 * std::numbers::pi * double(k) / w.period(); }

}  // namespace

void Window::validate() const {
  flexinv::detail::require_finite("window.t_begin", t_begin);
  flexinv::detail::require_finite("window.t_end", t_end);
  flexinv::detail::require(t_end > t_begin, "window.t_end must be > window.t_begin (got [", t_begin,
                           ", ", t_end, "]); the window is [−Δ, T + Δ]");
  flexinv::detail::require(samples >= 16 && samples % 2 == 0,
                           "window.samples must be even and >= 16 (got ", samples,
                           "); use a power of two such as 2048");
}

PeriodicSignal::PeriodicSignal(const Window& window, const MatrixXd& samples) : window_(window) {
  window.validate();
  flexinv::detail::require_size("samples.cols()", samples.cols(), window.samples);
  flexinv::detail::require_all_finite("samples", samples);
  spectrum_ = one_sided_dft(samples);
  fill_grid_values();
}

PeriodicSignal PeriodicSignal::from_spectrum(const Window& window, const CMatrixXd& x) {
  window.validate();
  flexinv::detail::require_size("spectrum.cols()", x.cols(), window.samples / 2);
  PeriodicSignal s;
  s.window_ = window;
  s.spectrum_ = x;
  s.spectrum_.col(0) = s.spectrum_.col(0).real().cast<Complex>();
  s.fill_grid_values();
  return s;
}

void PeriodicSignal::fill_grid_values() {
  const Eigen::Index n = window_.samples;
  CMatrixXd d = spectrum_;
  for (int order = 0; order < 3; ++order) {
    if (order > 0)
      for (Eigen::Index k = 0; k < d.cols(); ++k) d.col(k) *= Complex(0.0, omega(window_, k));
    values_[order] = inverse_dft(d, n);
  }
}

const MatrixXd& PeriodicSignal::grid_derivative(int order) const {
  flexinv::detail::require(order >= 0 && order <= 2, "grid derivative order must be 0, 1 or 2 (got ",
                           order, ")");
  return values_[order];
}

VectorXd PeriodicSignal::value(double t, int order) const {
  flexinv::detail::require(order >= 0, "derivative order must be >= 0 (got ", order, ")");
  const Eigen::Index n = window_.samples;
  const double tau = t - window_.t_begin;
  const double w1 = omega(window_, 1);
  const Complex step = std::polar(1.0, w1 * tau);
  Complex z(1.0, 0.0);
  VectorXd out = VectorXd::Zero(channels());
  if (order == 0) out = spectrum_.col(0).real() / double(n);
  // Re Σ_{k≥1} (2/N) X_k (iω_k)^m e^{iω_k τ}; the phase is recomputed exactly
  // every 64 terms so that the recurrence does not drift.
  for (Eigen::Index k = 1; k < n / 2; ++k) {
    if (k % 64 == 0)
      z = std::polar(1.0, std::fmod(w1 * double(k) * tau, 2.0 * std::numbers::pi));
    else
      z *= step;
    const Complex factor = std::pow(Complex(0.0, w1 * double(k)), order) * z * (2.0 / double(n));
    out += (spectrum_.col(k) * factor).real();
  }
  return out;
}

DeformationSample PeriodicSignal::sample(double t) const {
  // One pass for the three derivatives.
  const Eigen::Index n = window_.samples;
  const double tau = t - window_.t_begin;
  const double w1 = omega(window_, 1);
  const Complex step = std::polar(1.0, w1 * tau);
  Complex z(1.0, 0.0);
  DeformationSample s;
  s.delta = spectrum_.col(0).real() / double(n);
  s.delta_dot = VectorXd::Zero(channels());
  s.delta_ddot = VectorXd::Zero(channels());
  for (Eigen::Index k = 1; k < n / 2; ++k) {
    if (k % 64 == 0)
      z = std::polar(1.0, std::fmod(w1 * double(k) * tau, 2.0 * std::numbers::pi));
    else
      z *= step;
    const double wk = w1 * double(k);
    for (Eigen::Index r = 0; r < spectrum_.rows(); ++r) {
      const Complex v = spectrum_(r, k) * z * (2.0 / double(n));
      s.delta[r] += v.real();
      s.delta_dot[r] += -wk * v.imag();
      s.delta_ddot[r] += -wk * wk * v.real();
    }
  }
  return s;
}

DeformationSample PeriodicSignal::grid_sample(int j) const {
  return {values_[0].col(j), values_[1].col(j), values_[2].col(j)};
}

PeriodicSignal solve_periodic(const LinearDeformation& lin, const Window& window,
                              const MatrixXd& forcing) {
  window.validate();
  const Eigen::Index ne = lin.stiffness.rows();
  flexinv::detail::require_size("forcing.rows()", forcing.rows(), ne);
  flexinv::detail::require_size("forcing.cols()", forcing.cols(), window.samples);
  const CMatrixXd f = one_sided_dft(forcing);
  CMatrixXd x(ne, f.cols());
  const CMatrixXd m = lin.mass.cast<Complex>();
  const CMatrixXd d = lin.damping.cast<Complex>();
  const CMatrixXd k = lin.stiffness.cast<Complex>();
  for (Eigen::Index j = 0; j < f.cols(); ++j) {
    const double w = omega(window, j);
    const CMatrixXd h = k - (w * w) * m + Complex(0.0, w) * d;
    Eigen::PartialPivLU<CMatrixXd> lu(h);
    const double rcond = lu.rcond();
    flexinv::detail::require<NotApplicable>(
        rcond > 1e-13, "the deformation operator K̄ − ω² B̄ + iω D̄ is singular at ω = ", w,
        " rad/s (a resonance of the linearized deformation dynamics on the FFT grid); the "
        "frequency-domain method needs damping or a non-resonant tip output");
    x.col(j) = lu.solve(f.col(j));
  }
  return PeriodicSignal::from_spectrum(window, x);
}

void FftSettings::validate() const {
  flexinv::detail::require(samples >= 16 && samples % 2 == 0,
                           "fft.samples must be even and >= 16 (got ", samples, ")");
  flexinv::detail::require_positive("fft.tolerance", tolerance);
  flexinv::detail::require(max_iterations >= 1, "fft.max_iterations must be >= 1 (got ",
                           max_iterations, ")");
  flexinv::detail::require(divergence_factor > 1.0, "fft.divergence_factor must be > 1 (got ",
                           divergence_factor, ")");
  flexinv::detail::require_positive("fft.max_tip_deflection", max_tip_deflection);
  flexinv::detail::require_positive("fft.wrap_tolerance", wrap_tolerance);
  if (theta_bar) flexinv::detail::require_all_finite("fft.theta_bar", *theta_bar);
}

namespace detail {

std::vector<TipSample> sample_path(const TipPath& path, const Window& window, int outputs) {
  flexinv::detail::require(static_cast<bool>(path), "tip path must be set (got an empty function)");
  std::vector<TipSample> tips;
  tips.reserve(static_cast<std::size_t>(window.samples));
  for (int j = 0; j < window.samples; ++j) {
    TipSample s = path(window.time(j));
    flexinv::detail::require_size("tip path y", s.y.size(), outputs);
    flexinv::detail::require_all_finite("tip path y", s.y);
    flexinv::detail::require_all_finite("tip path y_dot", s.y_dot);
    flexinv::detail::require_all_finite("tip path y_ddot", s.y_ddot);
    tips.push_back(std::move(s));
  }
  return tips;
}

double wrap_error(const DeformationDynamics& dyn, const TipPath& path, const PeriodicSignal& delta,
                  const LinearDeformation& lin) {
  const DeformationSample d0 = delta.grid_sample(0);
  const double e0 = (d0.delta - dyn.rest_deformation(path(delta.window().t_begin).y)).lpNorm<Eigen::Infinity>();
  const double e1 = (d0.delta - dyn.rest_deformation(path(delta.window().t_end).y)).lpNorm<Eigen::Infinity>();
  // δ̇ in deformation units over the slowest zero's time constant (the two
  // ends of a symmetric motion can cancel in δ at the join, never in both).
  const double scale = lin.zero_magnitudes.empty() ? delta.window().period() / (2 * std::numbers::pi)
                                                   : 1.0 / lin.zero_magnitudes.front();
  return std::max({e0, e1, scale * d0.delta_dot.lpNorm<Eigen::Infinity>()});
}

double max_residual(const DeformationDynamics& dyn, const std::vector<TipSample>& tips,
                    const PeriodicSignal& delta) {
  double r = 0.0;
  for (int j = 0; j < static_cast<int>(tips.size()); ++j)
    r = std::max(r, dyn.residual(tips[static_cast<std::size_t>(j)], delta.grid_sample(j))
                        .lpNorm<Eigen::Infinity>());
  return r;
}

}  // namespace detail

FftResult invert_fft(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                     double t_end, const FftSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  const Window window{t_begin, t_end, settings.samples};
  window.validate();
  const int ne = dyn.deformations();
  const int n = window.samples;
  const std::vector<TipSample> tips = detail::sample_path(path, window, dyn.joints());

  FftResult res;
  res.theta_bar = settings.theta_bar ? *settings.theta_bar
                                     : dyn.joint_angles(path(t_end).y, dyn.rest_deformation(path(t_end).y));
  flexinv::detail::require_size("fft.theta_bar", res.theta_bar.size(), dyn.joints());
  res.linearization = dyn.linearize(res.theta_bar);
  const LinearDeformation& lin = res.linearization;

  PeriodicSignal delta(window, MatrixXd::Zero(ne, n));
  MatrixXd forcing(ne, n);
  double first_step = 0.0;
  res.stop_reason = StopReason::max_iterations;
  res.message = flexinv::detail::message("no convergence to ε_δ = ", settings.tolerance, " within ",
                                         settings.max_iterations, " iterations");
  for (int it = 1; it <= settings.max_iterations; ++it) {
    // eq. (12): f^(k) = e(δ^(k)) − (B̄ δ̈^(k) + D̄ δ̇^(k) + K̄ δ^(k)).
    for (int j = 0; j < n; ++j) {
      const DeformationSample d = delta.grid_sample(j);
      forcing.col(j) = -(dyn.residual(tips[static_cast<std::size_t>(j)], d) -
                         (lin.mass * d.delta_ddot + lin.damping * d.delta_dot + lin.stiffness * d.delta));
    }
    PeriodicSignal next = solve_periodic(lin, window, forcing);  // eq. (13)
    const double step = (next.samples() - delta.samples()).lpNorm<Eigen::Infinity>();
    res.residual_history.push_back(step);
    res.iterations = it;
    if (it == 1) first_step = step;
    double deflection = 0.0;
    for (int j = 0; j < n; ++j)
      deflection = std::max(deflection, dyn.tip_deflection(next.samples().col(j)).lpNorm<Eigen::Infinity>());
    if (!std::isfinite(step) || step > settings.divergence_factor * first_step) {
      res.stop_reason = StopReason::diverged;
      res.message = flexinv::detail::message("step ‖δ^(k+1) − δ^(k)‖ = ", step, " at iteration ", it,
                                             " grew beyond ", settings.divergence_factor,
                                             " × the first step ", first_step);
      break;
    }
    if (deflection > settings.max_tip_deflection) {
      res.stop_reason = StopReason::diverged;
      res.message = flexinv::detail::message(
          "tip deflection ", deflection, " rad exceeds max_tip_deflection ", settings.max_tip_deflection,
          " rad at iteration ", it, ": the path leaves the small-deformation model (Assumption 1); "
          "slow the path down");
      delta = std::move(next);
      break;
    }
    delta = std::move(next);
    if (step <= settings.tolerance) {
      res.stop_reason = StopReason::converged;
      res.message = flexinv::detail::message("step ", step, " <= ε_δ = ", settings.tolerance);
      break;
    }
  }
  res.delta = delta;
  if (res.stop_reason != StopReason::diverged || std::isfinite(delta.samples().sum())) {
    res.final_residual = detail::max_residual(dyn, tips, delta);
    res.wrap_error = detail::wrap_error(dyn, path, delta, lin);
    const double peak = delta.samples().lpNorm<Eigen::Infinity>();
    res.wrap_relative = peak > 0 ? res.wrap_error / peak : 0.0;
    for (int j = 0; j < n; ++j)
      res.max_tip_deflection =
          std::max(res.max_tip_deflection, dyn.tip_deflection(delta.samples().col(j)).lpNorm<Eigen::Infinity>());
  } else {
    res.final_residual = std::numeric_limits<double>::infinity();
    res.wrap_error = std::numeric_limits<double>::infinity();
    res.wrap_relative = std::numeric_limits<double>::infinity();
  }
  res.window_ok = res.wrap_relative <= settings.wrap_tolerance;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
