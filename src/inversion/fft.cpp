#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/detail/small_inverse.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#pragma GCC diagnostic pop
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace flexinv::inversion {

namespace {

using Complex = std::complex<double>;
using CMatrixXd = Matrix<Complex>;

// One-sided DFT (k = 0..N/2−1) of every row of `samples`.
// One FFT object per thread: it caches the twiddle factors of each size.
// Real-input transforms on the half spectrum (kissfft's real-optimized
// paths: one complex FFT of N/2 points when N is a multiple of 4).
Eigen::FFT<double>& fft_engine() {
  thread_local Eigen::FFT<double> fft = [] {
    Eigen::FFT<double> f;
    f.SetFlag(Eigen::FFT<double>::HalfSpectrum);
    // inverse_dft applies 1/N while copying the result out (no extra pass).
    f.SetFlag(Eigen::FFT<double>::Unscaled);
    return f;
  }();
  return fft;
}

// One-sided DFT (k = 0..N/2−1) of every row of `samples`.
CMatrixXd one_sided_dft(const MatrixXd& samples) {
  const Eigen::Index n = samples.cols();
  Eigen::FFT<double>& fft = fft_engine();
  CMatrixXd x(samples.rows(), n / 2);
  thread_local std::vector<double> in;
  thread_local std::vector<Complex> out;
  in.resize(static_cast<std::size_t>(n));
  out.resize(static_cast<std::size_t>(n / 2 + 1));
  for (Eigen::Index r = 0; r < samples.rows(); ++r) {
    if (samples.row(r).isZero(0.0)) {  // e.g. the zero first iterate: no transform needed
      x.row(r).setZero();
      continue;
    }
    for (Eigen::Index j = 0; j < n; ++j) in[static_cast<std::size_t>(j)] = samples(r, j);
    fft.fwd(out.data(), in.data(), n);
    for (Eigen::Index k = 0; k < n / 2; ++k) x(r, k) = out[static_cast<std::size_t>(k)];
  }
  return x;
}

// Grid samples of the order-th derivative of the real signal with one-sided
// coefficients x (Nyquist 0): the inverse DFT of (iω_k)^order X_k, the factor
// applied while filling the FFT input (no scaled copy of x is formed).
MatrixXd inverse_dft(const CMatrixXd& x, Eigen::Index n, int order = 0, double w1 = 0.0) {
  Eigen::FFT<double>& fft = fft_engine();
  MatrixXd samples(x.rows(), n);
  thread_local std::vector<Complex> in;
  thread_local std::vector<double> out;
  in.resize(static_cast<std::size_t>(n / 2 + 1));
  out.resize(static_cast<std::size_t>(n));
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    if (x.row(r).isZero(0.0)) {  // no transform for an all-zero spectrum
      samples.row(r).setZero();
      continue;
    }
    // k = 0: ω = 0, so only the mean of the signal itself survives.
    in[0] = order == 0 ? Complex(x(r, 0).real(), 0.0) : Complex(0.0, 0.0);
    // Row r of x read as interleaved (re, im) doubles with stride 2 rows: two
    // scalar loads per coefficient instead of a std::complex copy, which GCC
    // spilled to the stack and reloaded as one 16-byte load (a store-to-load
    // forwarding stall per k, ~30 % of this function). Same arithmetic.
    const double* xr = reinterpret_cast<const double*>(x.data()) + 2 * r;
    const Eigen::Index stride = 2 * x.rows();
    if (order == 0) {
      for (Eigen::Index k = 1; k < n / 2; ++k) in[static_cast<std::size_t>(k)] = x(r, k);
    } else if (order == 1) {
      for (Eigen::Index k = 1; k < n / 2; ++k) {
        const double re = xr[k * stride], im = xr[k * stride + 1];
        const double wk = w1 * double(k);
        in[static_cast<std::size_t>(k)] = Complex(-wk * im, wk * re);  // iω X
      }
    } else {
      for (Eigen::Index k = 1; k < n / 2; ++k) {
        const double re = xr[k * stride], im = xr[k * stride + 1];
        const double wk = w1 * double(k);
        in[static_cast<std::size_t>(k)] = Complex(-(wk * (wk * re)), -(wk * (wk * im)));  // (iω)² X
      }
    }
    in[static_cast<std::size_t>(n / 2)] = Complex(0.0, 0.0);
    fft.inv(out.data(), in.data(), n);
    const double scale = 1.0 / double(n);  // the factor Eigen::FFT applies unless Unscaled
    for (Eigen::Index j = 0; j < n; ++j) samples(r, j) = out[static_cast<std::size_t>(j)] * scale;
  }
  return samples;
}

double omega(const Window& w, Eigen::Index k) { return 2.0 * std::numbers::pi * double(k) / w.period(); }

// H(ω_k)⁻¹ for k = 0..N/2−1 into `inverse` (N_e × N_e N/2, H(ω_k)⁻¹ in
// columns k N_e …), by Gauss–Jordan with partial pivoting in one workspace
// (no allocation per ω_k); NE = Eigen::Dynamic or the fixed N_e.
template <int NE>
void factor_operator(const LinearDeformation& lin, const Window& window, CMatrixXd& inverse) {
  using Small = Eigen::Matrix<Complex, NE, NE>;
  const Eigen::Index ne = lin.stiffness.rows();
  const int half = window.samples / 2;
  Small h(ne, ne), work(ne, ne), inv(ne, ne);
  for (int j = 0; j < half; ++j) {
    const double w = omega(window, j);
    for (Eigen::Index c = 0; c < ne; ++c)
      for (Eigen::Index r = 0; r < ne; ++r)
        h(r, c) = Complex(lin.stiffness(r, c) - w * w * lin.mass(r, c), w * lin.damping(r, c));
    work = h;
    const bool regular = detail::gauss_jordan_inverse(work, inv);
    // The exact reciprocal 1-norm condition 1/(‖H‖₁ ‖H⁻¹‖₁) from the inverse
    // just formed (never above an LU estimate of it, so never less strict).
    const double rcond = regular ? detail::reciprocal_condition(h, inv) : 0.0;
    flexinv::detail::require<NotApplicable>(
        rcond > 1e-13, "the deformation operator K̄ − ω² B̄ + iω D̄ is singular at ω = ", w,
        " rad/s (a resonance of the linearized deformation dynamics on the FFT grid); the "
        "frequency-domain method needs damping or a non-resonant tip output");
    inverse.middleCols(j * ne, ne) = inv;
  }
}


}  // namespace

void Window::validate() const {
  flexinv::detail::require_finite("window.t_begin", t_begin);
  flexinv::detail::require_finite("window.t_end", t_end);
  flexinv::detail::require(t_end > t_begin, "window.t_end must be > window.t_begin (got [", t_begin,
                           ", ", t_end, "]); the window is [−Δ, T + Δ]");
  flexinv::detail::require(samples >= 16 && samples % 2 == 0 && samples <= (1 << 22),
                           "window.samples must be even and in [16, 4194304] (got ", samples,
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
  for (int order = 0; order < 3; ++order) values_[order] = inverse_dft(spectrum_, n, order, omega(window_, 1));
}

Matrix<Complex> PeriodicSignal::spectrum_of(const Window& window, const MatrixXd& samples) {
  window.validate();
  flexinv::detail::require_size("samples.cols()", samples.cols(), window.samples);
  return one_sided_dft(samples);
}

MatrixXd PeriodicSignal::samples_of(const Window& window, const Matrix<Complex>& x) {
  window.validate();
  flexinv::detail::require_size("spectrum.cols()", x.cols(), window.samples / 2);
  return inverse_dft(x, window.samples);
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

PeriodicOperator::PeriodicOperator(const LinearDeformation& lin, const Window& window) : window_(window) {
  window.validate();
  ne_ = lin.stiffness.rows();
  flexinv::detail::require_size("linearization.mass rows", lin.mass.rows(), ne_);
  flexinv::detail::require_size("linearization.damping rows", lin.damping.rows(), ne_);
  inverse_.resize(ne_, ne_ * (window.samples / 2));
  if (ne_ == 2)  // the two-link arms: fixed-size workspaces, the same arithmetic
    factor_operator<2>(lin, window, inverse_);
  else
    factor_operator<Eigen::Dynamic>(lin, window, inverse_);
}

PeriodicSignal PeriodicOperator::solve(const MatrixXd& forcing) const {
  flexinv::detail::require_size("forcing.rows()", forcing.rows(), ne_);
  flexinv::detail::require_size("forcing.cols()", forcing.cols(), window_.samples);
  CMatrixXd x = one_sided_dft(forcing);
  Eigen::VectorXcd tmp(ne_);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    tmp.noalias() = inverse_.middleCols(j * ne_, ne_).lazyProduct(x.col(j));
    x.col(j) = tmp;
  }
  return PeriodicSignal::from_spectrum(window_, x);
}

PeriodicSignal PeriodicOperator::correct(const PeriodicSignal& x, const MatrixXd& residual) const {
  flexinv::detail::require_size("residual.rows()", residual.rows(), ne_);
  flexinv::detail::require_size("residual.cols()", residual.cols(), window_.samples);
  flexinv::detail::require_size("x.channels()", x.channels(), ne_);
  flexinv::detail::require_size("x samples", x.window().samples, window_.samples);
  const CMatrixXd r = one_sided_dft(residual);
  CMatrixXd next = x.spectrum();
  const Eigen::Index ne = ne_;
  for (Eigen::Index j = 0; j < r.cols(); ++j) {
    const Complex* h = inverse_.data() + j * ne * ne;  // H(ω_j)⁻¹, column-major
    const Complex* rj = r.data() + j * ne;
    Complex* xj = next.data() + j * ne;
    for (Eigen::Index i = 0; i < ne; ++i) {
      Complex s(0.0, 0.0);
      for (Eigen::Index c = 0; c < ne; ++c) s += h[i + c * ne] * rj[c];
      xj[i] -= s;
    }
  }
  return PeriodicSignal::from_spectrum(window_, next);
}

PeriodicSignal solve_periodic(const LinearDeformation& lin, const Window& window,
                              const MatrixXd& forcing) {
  return PeriodicOperator(lin, window).solve(forcing);
}

void FftSettings::validate() const {
  validate_settings(*this);  // the ranges of FftSettings::fields(), samples even
  if (theta_bar) flexinv::detail::require_all_finite("FftSettings.theta_bar", *theta_bar);
}

namespace detail {

TipGrid sample_path(const TipPath& path, const Window& window, int outputs) {
  flexinv::detail::require(static_cast<bool>(path), "tip path must be set (got an empty function)");
  TipGrid g{MatrixXd(outputs, window.samples), MatrixXd(outputs, window.samples), MatrixXd(outputs, window.samples)};
  for (int j = 0; j < window.samples; ++j) {
    const TipSample s = path(window.time(j));
    flexinv::detail::require_size("tip path y", s.y.size(), outputs);
    flexinv::detail::require_size("tip path y_dot", s.y_dot.size(), outputs);
    flexinv::detail::require_size("tip path y_ddot", s.y_ddot.size(), outputs);
    flexinv::detail::require_all_finite("tip path y", s.y);
    flexinv::detail::require_all_finite("tip path y_dot", s.y_dot);
    flexinv::detail::require_all_finite("tip path y_ddot", s.y_ddot);
    g.y.col(j) = s.y;
    g.y_dot.col(j) = s.y_dot;
    g.y_ddot.col(j) = s.y_ddot;
  }
  return g;
}

InversionSetup setup_inversion(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                               double t_end, int samples, const std::optional<VectorXd>& theta_bar,
                               const std::string& field) {
  InversionSetup s;
  s.window = Window{t_begin, t_end, samples};
  s.window.validate();
  s.tips = sample_path(path, s.window, dyn.joints());
  if (theta_bar) {
    s.theta_bar = *theta_bar;
  } else {
    const VectorXd y_end = path(t_end).y;
    s.theta_bar = dyn.joint_angles(y_end, dyn.rest_deformation(y_end));
  }
  flexinv::detail::require_size((field + ".theta_bar").c_str(), s.theta_bar.size(), dyn.joints());
  s.linearization = dyn.linearize(s.theta_bar);
  return s;
}

double wrap_error(const DeformationDynamics& dyn, const TipPath& path, const PeriodicSignal& delta,
                  const LinearDeformation& lin) {
  const DeformationSample d0 = delta.grid_sample(0);
  const double e0 = (d0.delta - dyn.rest_deformation(path(delta.window().t_begin).y)).lpNorm<Eigen::Infinity>();
  const double e1 = (d0.delta - dyn.rest_deformation(path(delta.window().t_end).y)).lpNorm<Eigen::Infinity>();
  // δ̇ in deformation units over the slowest zero's time scale 1/|z| (the
  // tail ~ e^{−σ|t|} cos(ω t) has |δ̇| ≈ |z| |δ|; the two ends of a
  // symmetric motion can cancel in δ at the join, never in both).
  const double mag = lin.zeros.empty() ? 0.0 : std::abs(lin.slowest_zero);
  const double scale = mag > 0 ? 1.0 / mag : delta.window().period() / (2 * std::numbers::pi);
  return std::max({e0, e1, scale * d0.delta_dot.lpNorm<Eigen::Infinity>()});
}

WindowVerdict window_verdict(const LinearDeformation& lin, const Window& window, double wrap_relative,
                             double tolerance) {
  WindowVerdict v;
  v.ok = wrap_relative <= tolerance;
  const double sigma = lin.min_decay;
  v.required_side = sigma > 0 ? std::log(1.0 / tolerance) / sigma : std::numeric_limits<double>::infinity();
  const double side_now = 0.5 * (window.period());  // an upper bound on each side's Δ
  // A practical window is at most ten times the present one.
  v.longer_delta_helps = v.required_side <= 10.0 * window.period();
  if (v.ok) return v;
  const std::string zero = lin.zeros.empty() ? std::string("(none)") : describe_zero(lin.slowest_zero);
  if (v.longer_delta_helps) {
    v.message = flexinv::detail::message(
        "window too short: the wrap error is ", wrap_relative, " of the peak deformation (tolerance ", tolerance,
        "); the slowest zero ", zero, " decays as e^{-", sigma, " |t|}, so Δ ≈ ", v.required_side,
        " s on each side of the motion reaches the tolerance; lengthen the window to [−Δ, T + Δ] with that Δ");
  } else if (sigma == 0.0) {
    v.message = flexinv::detail::message(
        "window too short, and no window is long enough: the zero ", zero,
        " lies on the imaginary axis, so the stable-inversion tail never decays; the wrap error is ", wrap_relative,
        " of the peak deformation. Add damping to the mode behind that zero");
  } else {
    v.message = flexinv::detail::message(
        "window too short, and no practical window is long enough: the zero ", zero,
        " is too close to the imaginary axis (|Re z| = ", sigma, " 1/s), so the stable-inversion tail needs Δ ≈ ",
        v.required_side, " s on each side (more than 10 × the present window of ", window.period(),
        " s, each side ≤ ", side_now, " s); the wrap error is ", wrap_relative,
        " of the peak deformation. Raise the damping of the mode behind that zero, or accept the wrap error");
  }
  return v;
}

std::string growth_cause(const LinearDeformation& lin, const Window& window, const MatrixXd& growth) {
  if (!growth.allFinite() || growth.cols() != window.samples) return {};
  const CMatrixXd g = one_sided_dft(growth);
  Eigen::Index kmax = 0;
  double best = -1;
  for (Eigen::Index k = 1; k < g.cols(); ++k) {
    const double v = g.col(k).norm();
    if (v > best) {
      best = v;
      kmax = k;
    }
  }
  const double w = omega(window, kmax), dw = omega(window, 1);
  for (const Complex& z : lin.zeros) {
    const double ratio = std::abs(z.real()) / std::abs(z);
    if (ratio >= 0.05 || std::abs(z.imag()) == 0.0) continue;
    if (std::abs(w - std::abs(z.imag())) <= std::max(5 * std::abs(z.real()), 3 * dw))
      return flexinv::detail::message(
          "the growth is at ω ≈ ", w, " rad/s, next to the lightly damped zero pair ", describe_zero(z),
          ": there the linearized deformation operator is nearly singular and amplifies the nonlinear part of "
          "eq. (12) by ~1/(2|Re z||z|) instead of contracting it");
  }
  return {};
}

}  // namespace detail

FftResult invert_fft(const DeformationDynamics& dyn, const TipPath& path, double t_begin,
                     double t_end, const FftSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  detail::InversionSetup setup =
      detail::setup_inversion(dyn, path, t_begin, t_end, settings.samples, settings.theta_bar, "fft");
  const Window& window = setup.window;
  const int ne = dyn.deformations();
  const int n = window.samples;

  FftResult res;
  res.theta_bar = setup.theta_bar;
  res.linearization = std::move(setup.linearization);
  const LinearDeformation& lin = res.linearization;
  const PeriodicOperator op(lin, window);

  PeriodicSignal delta(window, MatrixXd::Zero(ne, n));
  MatrixXd e_delta;  // e(δ) of the current iterate (eq. (5))
  bool have_residual = false;
  double first_step = 0.0;
  res.status = DeformationStatus::max_iterations;
  res.message = flexinv::detail::message("no convergence to ε_δ = ", settings.tolerance, " within ",
                                         settings.max_iterations, " iterations");
  for (int it = 1; it <= settings.max_iterations; ++it) {
    // eq. (12): f^(k) = e(δ^(k)) − (B̄ δ̈^(k) + D̄ δ̇^(k) + K̄ δ^(k)).
    const MatrixXd& d0 = delta.samples();
    const MatrixXd& d1 = delta.grid_derivative(1);
    const MatrixXd& d2 = delta.grid_derivative(2);
    e_delta = dyn.residuals(setup.tips, d0, d1, d2);
    have_residual = true;
    // eq. (13), B̄ δ̈^(k+1) + D̄ δ̇^(k+1) + K̄ δ^(k+1) = −f^(k), in the frequency
    // domain: the linear part of f^(k) transforms to H(ω) X^(k) exactly (δ^(k)
    // is a trigonometric interpolant), so X^(k+1) = X^(k) − H(ω)⁻¹ E^(k) and
    // only the residual is transformed.
    PeriodicSignal next = op.correct(delta, e_delta);
    const MatrixXd change = next.samples() - delta.samples();
    const double step = change.allFinite() ? change.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
    res.residual_history.push_back(step);
    res.iterations = it;
    flexinv::detail::report_progress(settings.progress, "fft", it, settings.max_iterations, step, start);
    if (it == 1) first_step = step;
    const double deflection = next.samples().allFinite() ? dyn.max_tip_deflection(next.samples())
                                                         : std::numeric_limits<double>::infinity();
    const bool grew = !std::isfinite(step) || step > settings.divergence_factor * first_step;
    if (grew || deflection > settings.max_tip_deflection) {
      res.status = DeformationStatus::diverged;
      const std::string cause = detail::growth_cause(lin, window, change);
      const std::string what =
          grew ? flexinv::detail::message("step ‖δ^(k+1) − δ^(k)‖ = ", step, " at iteration ", it, " grew beyond ",
                                          settings.divergence_factor, " × the first step ", first_step)
               : flexinv::detail::message("tip deflection ", deflection, " rad exceeds max_tip_deflection ",
                                          settings.max_tip_deflection, " rad at iteration ", it);
      if (!cause.empty())
        res.message = what + ": " + cause +
                      "; the fixed-point iteration of eq. (13) cannot contract there: lower the path's amplitude, "
                      "or raise the damping of that mode";
      else if (grew)
        res.message = what + ": the nonlinear part of eq. (12) is too large for the linearization at θ̄; lower "
                             "the path's amplitude or slow it down";
      else
        res.message = what + ": the path leaves the small-deformation model (Assumption 1); slow the path down";
      if (!grew) delta = std::move(next);
      break;
    }
    if (step <= settings.tolerance) {
      // Return δ^(k), whose residual e_delta is known: it is within ε_δ of δ^(k+1).
      res.status = DeformationStatus::converged;
      res.message = flexinv::detail::message("step ", step, " <= ε_δ = ", settings.tolerance);
      break;
    }
    delta = std::move(next);
    have_residual = false;
  }
  res.delta = delta;
  if (delta.samples().allFinite()) {
    if (!have_residual)
      e_delta = dyn.residuals(setup.tips, delta.samples(), delta.grid_derivative(1), delta.grid_derivative(2));
    res.final_residual = e_delta.lpNorm<Eigen::Infinity>();
    res.wrap_error = detail::wrap_error(dyn, path, delta, lin);
    const double peak = delta.samples().lpNorm<Eigen::Infinity>();
    res.wrap_relative = peak > 0 ? res.wrap_error / peak : 0.0;
    res.max_tip_deflection = dyn.max_tip_deflection(delta.samples());
  } else {
    res.final_residual = std::numeric_limits<double>::infinity();
    res.wrap_error = std::numeric_limits<double>::infinity();
    res.wrap_relative = std::numeric_limits<double>::infinity();
  }
  res.window = detail::window_verdict(lin, window, res.wrap_relative, settings.wrap_tolerance);
  res.window_ok = res.window.ok;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
