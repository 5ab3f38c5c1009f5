#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/detail/small_inverse.hpp"

#include <Eigen/Eigenvalues>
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

double omega_k(const Window& w, int k) { return 2.0 * std::numbers::pi * k / w.period(); }

// H(ω) = K̄ − ω² B̄ + iω D̄.
CMatrixXd operator_at(const LinearDeformation& lin, double om) {
  return lin.stiffness.cast<Complex>() - (om * om) * lin.mass.cast<Complex>() +
         Complex(0.0, om) * lin.damping.cast<Complex>();
}

// The zero-phase low-pass: a first-order low-pass run forward and backward,
// |1/(1 + iω/ω_c)|² = 1/(1 + ω²/ω_c²), taps (ω_c/2) e^{−ω_c |t|}.
double low_pass_gain(double om, double wc) { return 1.0 / (1.0 + om * om / (wc * wc)); }

// K̄ F(ω_q), F = (Hᴴ H + μ I)⁻¹ Hᴴ: the regularized inverse of the damped
// operator, entry (r, c) into spec(r + N_e c, q); NE = Eigen::Dynamic or the
// fixed N_e (workspaces shared by every frequency, no allocation per ω_q).
template <int NE>
void model_inverse_spectrum(const IlcSettings& s, const LinearDeformation& lin, const Window& w, CMatrixXd& spec) {
  using Small = Eigen::Matrix<Complex, NE, NE>;
  const int ne = static_cast<int>(lin.stiffness.rows());
  const int n = w.samples;
  const double mu = std::pow(s.regularization * lin.stiffness.operatorNorm(), 2);
  const Small k = lin.stiffness.cast<Complex>();
  Small h(ne, ne), normal(ne, ne), work(ne, ne), inv(ne, ne), f(ne, ne);
  for (int q = 0; q < n / 2; ++q) {
    const double om = omega_k(w, q);
    for (int c = 0; c < ne; ++c)
      for (int r = 0; r < ne; ++r)
        h(r, c) = Complex(lin.stiffness(r, c) - om * om * lin.mass(r, c), om * lin.damping(r, c));
    normal.noalias() = h.adjoint().lazyProduct(h);
    normal.diagonal().array() += mu;
    work = normal;
    const bool regular = detail::gauss_jordan_inverse(work, inv);
    // exact 1/(‖N‖₁ ‖N⁻¹‖₁), never above the LU estimate: never less strict
    flexinv::detail::require<NotApplicable>(
        regular && detail::reciprocal_condition(normal, inv) > 1e-15,
        "the deformation operator K̄ − ω² B̄ + iω D̄ is singular at ω = ", om,
        " rad/s and ilc.regularization is 0: the model_inverse filter does not exist; set "
        "ilc.regularization > 0");
    work.noalias() = inv.lazyProduct(h.adjoint());
    f.noalias() = k.lazyProduct(work);
    for (int c = 0; c < ne; ++c)
      for (int r = 0; r < ne; ++r) spec(r + ne * c, q) = f(r, c);
  }
}

// FIR spectrum (Ne² rows, entry (r, c) at row r + Ne c; N/2 one-sided
// columns) of the learning filter, after truncating its taps.
CMatrixXd filter_spectrum(const IlcSettings& s, const LinearDeformation& lin, const Window& w, double wc,
                          int& half_length) {
  const int ne = static_cast<int>(lin.stiffness.rows());
  const int n = w.samples;
  CMatrixXd spec = CMatrixXd::Zero(ne * ne, n / 2);
  if (s.filter == LearningFilter::model_inverse) {
    if (ne == 2)  // the two-link arms: fixed-size workspaces, the same arithmetic
      model_inverse_spectrum<2>(s, lin, w, spec);
    else
      model_inverse_spectrum<Eigen::Dynamic>(s, lin, w, spec);
  } else {
    for (int q = 0; q < n / 2; ++q) {
      const double g = low_pass_gain(omega_k(w, q), wc);
      for (int i = 0; i < ne; ++i) spec(i + ne * i, q) = g;
    }
  }
  half_length = n / 2;
  if (s.kernel_tolerance <= 0) return spec;
  // Truncate: keep the offsets whose taps reach kernel_tolerance of the peak.
  MatrixXd taps = PeriodicSignal::samples_of(w, spec);
  VectorXd mag(n);
  for (int m = 0; m < n; ++m) mag[m] = taps.col(m).lpNorm<Eigen::Infinity>();
  const double peak = mag.maxCoeff();
  half_length = 0;
  for (int m = 0; m < n; ++m)
    if (mag[m] >= s.kernel_tolerance * peak) half_length = std::max(half_length, circular_offset(m, n));
  for (int m = 0; m < n; ++m)
    if (circular_offset(m, n) > half_length) taps.col(m).setZero();
  return PeriodicSignal::spectrum_of(w, taps);
}

// W_q: the update δ_q −= W_q e_q at grid frequency q, (gain_p + iω gain_d) K̄⁻¹ FIR_q,
// side by side in one contiguous matrix (W_q in columns q N_e … q N_e + N_e − 1,
// so the update loop reads them in order, with no allocation per frequency).
CMatrixXd update_operators(const CMatrixXd& fir, const MatrixXd& k_inv, double gp, double gd, const Window& w) {
  const Eigen::Index ne = k_inv.rows();
  CMatrixXd ops(ne, ne * fir.cols());
  for (Eigen::Index q = 0; q < fir.cols(); ++q) {
    const Complex g(gp, omega_k(w, static_cast<int>(q)) * gd);
    Complex* wq = ops.data() + q * ne * ne;
    // FIR_q entry (r, c) is fir(r + ne c, q).
    for (Eigen::Index c = 0; c < ne; ++c)
      for (Eigen::Index r = 0; r < ne; ++r) {
        Complex s(0.0, 0.0);
        for (Eigen::Index m = 0; m < ne; ++m) s += k_inv(r, m) * fir(m + ne * c, q);
        wq[r + c * ne] = g * s;
      }
  }
  return ops;
}

// Worst linear contraction max |eig(I − W_q H_q)| over the frequencies where
// the update acts (‖W_q K̄‖ >= 1e-3 gain_p), and where it occurs.
void worst_contraction(const CMatrixXd& ops, const LinearDeformation& lin, const Window& w,
                       double gp, double& worst, double& at) {
  worst = 0.0;
  at = 0.0;
  const Eigen::Index ne = lin.stiffness.rows();
  const CMatrixXd k = lin.stiffness.cast<Complex>();
  for (Eigen::Index q = 0; q < ops.cols() / ne; ++q) {
    const CMatrixXd wq = ops.middleCols(q * ne, ne);
    if ((wq * k).norm() < 1e-3 * std::max(gp, 1e-12)) continue;
    const double om = omega_k(w, static_cast<int>(q));
    const CMatrixXd m = CMatrixXd::Identity(ne, ne) - wq * operator_at(lin, om);
    Eigen::ComplexEigenSolver<CMatrixXd> es(m, false);
    const double r = es.eigenvalues().cwiseAbs().maxCoeff();
    if (r > worst) {
      worst = r;
      at = om;
    }
  }
}

}  // namespace

std::string to_string(LearningFilter filter) {
  return filter == LearningFilter::low_pass ? "low_pass" : "model_inverse";
}

LearningRule learning_rule(const LinearDeformation& lin, const Window& window, double cutoff) {
  LearningRule rule;
  if (cutoff > 0) {
    rule.cutoff = cutoff;
  } else {
    flexinv::detail::require<NotApplicable>(!lin.zeros.empty(), "the linearization has no zero to take the "
                                                                "low-pass cut-off from; set ilc.cutoff (rad/s)");
    rule.cutoff = std::numeric_limits<double>::infinity();
    for (const Complex& z : lin.zeros) rule.cutoff = std::min(rule.cutoff, std::abs(z));
  }
  Eigen::FullPivLU<MatrixXd> k_lu(lin.stiffness);
  const MatrixXd k_inv = k_lu.inverse();
  double peak = 0.0;
  for (int q = 0; q < window.samples / 2; ++q) {
    const double om = omega_k(window, q);
    const double l = low_pass_gain(om, rule.cutoff);
    const CMatrixXd m = k_inv.cast<Complex>() * operator_at(lin, om);
    Eigen::ComplexEigenSolver<CMatrixXd> es(m, false);
    peak = std::max(peak, l * es.eigenvalues().cwiseAbs().maxCoeff());
  }
  rule.gain_p = peak > 0 ? std::min(1.0, 1.0 / peak) : 1.0;
  return rule;
}

void IlcSettings::validate() const {
  validate_settings(*this);  // the ranges of IlcSettings::fields(), samples even
  if (theta_bar) flexinv::detail::require_all_finite("IlcSettings.theta_bar", *theta_bar);
}

IlcResult invert_ilc(const DeformationDynamics& dyn, const TipPath& path, double t_begin, double t_end,
                     const IlcSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  detail::InversionSetup setup =
      detail::setup_inversion(dyn, path, t_begin, t_end, settings.samples, settings.theta_bar, "ilc");
  const Window& window = setup.window;
  const int ne = dyn.deformations();
  const int n = window.samples;

  IlcResult res;
  res.theta_bar = setup.theta_bar;
  res.linearization = std::move(setup.linearization);
  const LinearDeformation& lin = res.linearization;
  Eigen::FullPivLU<MatrixXd> k_lu(lin.stiffness);
  flexinv::detail::require<NotApplicable>(k_lu.isInvertible(),
                                          "the deformation stiffness K̄ is singular: K_LP = gain_p K̄⁻¹ "
                                          "is undefined; check model.stiffness()");
  const MatrixXd k_inv = k_lu.inverse();

  res.filter = settings.filter;
  res.gain_d = settings.gain_d;
  if (settings.filter == LearningFilter::low_pass) {
    const LearningRule rule = learning_rule(lin, window, settings.cutoff);
    res.cutoff = rule.cutoff;
    res.gain_p = settings.gain_p > 0 ? settings.gain_p : rule.gain_p;
  } else {
    res.gain_p = settings.gain_p > 0 ? settings.gain_p : 0.9;
  }
  const CMatrixXd fir = filter_spectrum(settings, lin, window, res.cutoff, res.fir_half_length);
  const CMatrixXd packed = update_operators(fir, k_inv, res.gain_p, res.gain_d, window);

  PeriodicSignal delta(window, MatrixXd::Zero(ne, n));
  MatrixXd e(ne, n);
  double first = 0.0;
  res.status = DeformationStatus::max_iterations;
  for (int k = 0;; ++k) {
    // eq. (16): the deformation torque error of trial k.
    e = dyn.residuals(setup.tips, delta.samples(), delta.grid_derivative(1), delta.grid_derivative(2));
    const double r = e.allFinite() ? e.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
    res.residual_history.push_back(r);
    res.iterations = k;
    flexinv::detail::report_progress(settings.progress, "ilc", k + 1, settings.max_iterations + 1, r, start);
    if (k == 0) first = r;
    const double deflection = delta.samples().allFinite() ? dyn.max_tip_deflection(delta.samples())
                                                          : std::numeric_limits<double>::infinity();
    if (r <= settings.tolerance) {  // eq. (17)
      res.status = DeformationStatus::converged;
      res.message = flexinv::detail::message("max_t ‖e‖ = ", r, " N·m <= ε_e = ", settings.tolerance,
                                             " after ", k, " updates");
      break;
    }
    if (!std::isfinite(r) || r > settings.divergence_factor * first || deflection > settings.max_tip_deflection) {
      res.status = DeformationStatus::diverged;
      res.message = std::isfinite(r) && r <= settings.divergence_factor * first
                        ? flexinv::detail::message("tip deflection ", deflection, " rad exceeds max_tip_deflection ",
                                                   settings.max_tip_deflection, " rad after ", k, " updates")
                        : flexinv::detail::message("max_t ‖e‖ = ", r, " N·m after ", k, " updates grew beyond ",
                                                   settings.divergence_factor, " × its first value ", first);
      break;
    }
    if (k == settings.max_iterations) break;
    // eq. (18) in the frequency domain of the grid: circular FIR filtering.
    const CMatrixXd espec = PeriodicSignal::spectrum_of(window, e);
    CMatrixXd dspec = delta.spectrum();
    for (int q = 0; q < n / 2; ++q) {
      const Complex* w = packed.data() + static_cast<Eigen::Index>(q) * ne * ne;  // W_q, column-major
      const Complex* eq = espec.data() + static_cast<Eigen::Index>(q) * ne;
      Complex* dq = dspec.data() + static_cast<Eigen::Index>(q) * ne;
      // (a + ib)(c + id) written out: the arithmetic of std::complex's
      // product without its NaN-recovery branch (finite inputs here).
      for (int c = 0; c < ne; ++c) {
        const double er = eq[c].real(), ei = eq[c].imag();
        for (int r = 0; r < ne; ++r) {
          const double wr = w[r + c * ne].real(), wi = w[r + c * ne].imag();
          dq[r] -= Complex(wr * er - wi * ei, wr * ei + wi * er);
        }
      }
    }
    delta = PeriodicSignal::from_spectrum(window, dspec);
  }

  if (res.status != DeformationStatus::converged) {
    // Name the cause, and only suggest what would change the outcome.
    worst_contraction(packed, lin, window, res.gain_p, res.worst_contraction, res.worst_frequency);
    const std::string head = res.status == DeformationStatus::diverged
                                 ? res.message
                                 : flexinv::detail::message("max_t ‖e‖ = ", res.residual_history.back(),
                                                            " N·m did not reach ε_e = ", settings.tolerance,
                                                            " N·m within ", settings.max_iterations, " updates");
    std::string near_zero;
    for (const Complex& z : lin.zeros)
      if (std::abs(z.imag()) > std::abs(z.real()) &&
          std::abs(res.worst_frequency - std::abs(z.imag())) <= std::max(0.5 * std::abs(z), 5 * std::abs(z.real()))) {
        near_zero = describe_zero(z);
        break;
      }
    std::string why;
    if (res.worst_contraction > 1.0) {
      why = flexinv::detail::message("the update does not contract at ω ≈ ", res.worst_frequency,
                                     " rad/s (linear factor |1 − g L λ| = ", res.worst_contraction, ")");
      if (!near_zero.empty()) why += ", next to the zero pair " + near_zero;
      if (settings.filter == LearningFilter::low_pass)
        why += "; use filter model_inverse, whose update contracts at every frequency";
      else if (res.gain_p >= 1.5)
        why += flexinv::detail::message("; gain_p = ", res.gain_p, " over-corrects: lower it below 1");
      else
        why += flexinv::detail::message("; raise ilc.regularization (now ", settings.regularization,
                                        ") to cap the gain there");
    } else if (res.status == DeformationStatus::diverged) {
      const std::string cause = detail::growth_cause(lin, window, delta.samples());
      why = "the linear part contracts (factor <= " + flexinv::detail::message(res.worst_contraction) +
            "), so the nonlinear mismatch drives the growth" + (cause.empty() ? std::string() : ": " + cause);
      if (settings.filter == LearningFilter::model_inverse)
        why += flexinv::detail::message("; raise ilc.regularization (now ", settings.regularization,
                                        ") or lower gain_p (now ", res.gain_p, "), or slow the path down");
      else
        why += "; slow the path down";
    } else {
      // Cap reached while contracting: say how many trials the observed rate needs.
      const auto& h = res.residual_history;
      const int m = std::min<int>(5, static_cast<int>(h.size()) - 1);
      const double rate = m > 0 && h[h.size() - 1 - static_cast<std::size_t>(m)] > 0
                              ? std::pow(h.back() / h[h.size() - 1 - static_cast<std::size_t>(m)], 1.0 / m)
                              : 1.0;
      if (rate < 0.999) {
        const double more = std::log(settings.tolerance / h.back()) / std::log(rate);
        // A quarter more than the observed rate needs, against a rate that slows down.
        why = flexinv::detail::message("the residual falls by a factor ", rate, " per trial; about ", std::ceil(more),
                                       " more trials reach ε_e: raise max_iterations to ",
                                       settings.max_iterations + static_cast<int>(std::ceil(1.25 * more)) + 2);
      } else {
        why = flexinv::detail::message("the residual stalls (factor ", rate, " per trial) with a linear worst "
                                       "contraction of ", res.worst_contraction, " at ω ≈ ", res.worst_frequency,
                                       " rad/s");
        if (settings.filter == LearningFilter::low_pass && res.worst_contraction >= 0.9)
          why += flexinv::detail::message(": the error above the cut-off ω_c = ", res.cutoff,
                                          " rad/s is not learned; use filter model_inverse");
        else if (res.worst_contraction >= 0.9)
          why += flexinv::detail::message(": the regularization caps the learning there; lower "
                                          "ilc.regularization (now ", settings.regularization, ")");
        else
          why += flexinv::detail::message(": every frequency contracts, so this is the residual floor of the ",
                                          settings.samples, "-sample grid (aliasing of the interpolant); raise "
                                          "ilc.samples or ilc.tolerance");
      }
    }
    res.message = head + "; " + why;
  }
  res.delta = delta;
  res.final_residual = res.residual_history.back();
  if (std::isfinite(res.final_residual) && delta.samples().allFinite()) {
    res.wrap_error = detail::wrap_error(dyn, path, delta, lin);
    const double peak = delta.samples().lpNorm<Eigen::Infinity>();
    res.wrap_relative = peak > 0 ? res.wrap_error / peak : 0.0;
    res.max_tip_deflection = dyn.max_tip_deflection(delta.samples());
  } else {
    res.wrap_error = res.wrap_relative = std::numeric_limits<double>::infinity();
  }
  res.window = detail::window_verdict(lin, window, res.wrap_relative, settings.wrap_tolerance);
  res.window_ok = res.window.ok;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
