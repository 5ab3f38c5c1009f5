#include "flexinv/inversion/learning.hpp"

#include <Eigen/LU>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace flexinv::inversion {

namespace {

using Complex = std::complex<double>;
using CMatrixXd = Matrix<Complex>;
constexpr double kDeg = 180.0 / std::numbers::pi;

double omega_q(const Window& w, int q) { return 2.0 * std::numbers::pi * q / w.period(); }

// Q(ω) = |1/B_m(iω/ω_c)|² of an m-th order Butterworth run forward and backward.
double q_gain(double om, double wc, int order) { return 1.0 / (1.0 + std::pow(om / wc, 2 * order)); }

// The linear arm at rest at q̄: B̄, K, D, G, Φ, H (joint measure).
struct LinearArm {
  MatrixXd b, k, d, g, phi, h;
  int nq = 0, n = 0;
};

LinearArm linear_arm(const model::FlexibleModel& m, const VectorXd& q0, sim::JointMeasure measure) {
  LinearArm a;
  a.b = m.inertia(q0);
  a.k = m.stiffness();
  a.d = m.damping();
  a.g = m.input_map();
  a.phi = m.output_map();
  a.h = sim::joint_measure_matrix(m, measure);
  a.nq = m.dofs();
  a.n = m.joints();
  return a;
}

// K − ω² B̄ + iω D with the flexible blocks of K × s², of D × s (frequencies × s).
CMatrixXd dynamic_stiffness(const LinearArm& a, double om, double s) {
  MatrixXd k = a.k, d = a.d;
  const int ne = a.nq - a.n;
  k.bottomRightCorner(ne, ne) *= s * s;
  d.bottomRightCorner(ne, ne) *= s;
  k.topRightCorner(a.n, ne) *= s * s;
  k.bottomLeftCorner(ne, a.n) *= s * s;
  CMatrixXd z(a.nq, a.nq);
  for (int c = 0; c < a.nq; ++c)
    for (int r = 0; r < a.nq; ++r) z(r, c) = Complex(k(r, c) - om * om * a.b(r, c), om * d(r, c));
  return z;
}

// M(ω): c ↦ (Δτ, Δθ_r) from [S, −G; Φ, 0] [q; Δτ] = [0; c], Δθ_r = H q.
void model_inverse(const LinearArm& a, double om, double regularization, CMatrixXd& m_tau, CMatrixXd& m_theta) {
  const int nq = a.nq, n = a.n;
  CMatrixXd z = CMatrixXd::Zero(nq + n, nq + n);
  z.topLeftCorner(nq, nq) = dynamic_stiffness(a, om, 1.0);
  z.topRightCorner(nq, n) = -a.g.cast<Complex>();
  z.bottomLeftCorner(n, nq) = a.phi.cast<Complex>();
  CMatrixXd rhs = CMatrixXd::Zero(nq + n, n);
  rhs.bottomRows(n).setIdentity();
  Eigen::PartialPivLU<CMatrixXd> lu(z);
  CMatrixXd sol;
  if (lu.rcond() > 1e-12) {
    sol = lu.solve(rhs);
  } else {
    const double mu = std::pow(regularization * z.norm(), 2);
    flexinv::detail::require<NotApplicable>(mu > 0, "the linear arm [K − ω² B̄ + iω D, −G; Φ, 0] is singular at ω = ",
                                            om, " rad/s and learning.regularization is 0: the learning filter does "
                                            "not exist; set learning.regularization > 0");
    CMatrixXd normal = z.adjoint() * z;
    normal.diagonal().array() += mu;
    sol = normal.partialPivLu().solve(z.adjoint() * rhs);
  }
  m_tau = sol.bottomRows(n);
  m_theta = a.h.cast<Complex>() * sol.topRows(nq);
}

// P_s M at ω: Φ (S_s + G F H)⁻¹ G (M_τ + F M_θ), F = F_P + iω F_D: the closed
// loop with frequencies × s, driven by the model's inverse.
CMatrixXd loop_times_inverse(const LinearArm& a, double om, double s, const MatrixXd& fp, const MatrixXd& fd,
                             const CMatrixXd& m_tau, const CMatrixXd& m_theta) {
  const CMatrixXd f = fp.cast<Complex>() + Complex(0.0, om) * fd.cast<Complex>();
  const CMatrixXd g = a.g.cast<Complex>();
  const CMatrixXd lhs = dynamic_stiffness(a, om, s) + g * f * a.h.cast<Complex>();
  const CMatrixXd x = lhs.partialPivLu().solve(g * (m_tau + f * m_theta));
  return a.phi.cast<Complex>() * x;
}

double max_abs(const MatrixXd& x) { return x.size() ? x.cwiseAbs().maxCoeff() : 0.0; }

}  // namespace

std::string to_string(LearningStatus status) {
  switch (status) {
    case LearningStatus::running: return "running";
    case LearningStatus::converged: return "converged";
    case LearningStatus::noise_floor: return "noise_floor";
    case LearningStatus::stalled: return "stalled";
    case LearningStatus::diverging: return "diverging";
    case LearningStatus::trial_cap: return "trial_cap";
  }
  return "unknown";
}

void LearningSettings::validate() const {
  using flexinv::detail::require;
  require(std::isfinite(frequency_uncertainty) && frequency_uncertainty >= 0 && frequency_uncertainty < 0.9,
          "learning.frequency_uncertainty (relative, Δ) must be in [0, 0.9) (got ", frequency_uncertainty, ")");
  require(uncertainty_samples >= 1 && uncertainty_samples <= 101 && uncertainty_samples % 2 == 1,
          "learning.uncertainty_samples must be odd and in [1, 101] (got ", uncertainty_samples, ")");
  require(std::isfinite(gain) && gain >= 0 && gain < 2, "learning.gain (γ) must be in (0, 2), or 0 for the rule (got ",
          gain, ")");
  require(std::isfinite(max_gain) && max_gain >= 0.05 && max_gain < 2,
          "learning.max_gain (the rule's largest γ) must be in [0.05, 2) (got ", max_gain, ")");
  require(std::isfinite(cutoff) && cutoff >= 0, "learning.cutoff (ω_c, rad/s) must be >= 0, 0 for the rule (got ",
          cutoff, ")");
  require(q_order >= 1 && q_order <= 8, "learning.q_order must be in [1, 8] (got ", q_order, ")");
  require(band_contraction > 0 && band_contraction < 1, "learning.band_contraction must be in (0, 1) (got ",
          band_contraction, ")");
  flexinv::detail::require_positive("learning.trust_factor", trust_factor);
  require(check_margin > 0 && check_margin < 1, "learning.check_margin must be in (0, 1) (got ", check_margin, ")");
  require(std::isfinite(delay_s) && delay_s >= 0, "learning.delay_s must be >= 0 s (got ", delay_s, ")");
  flexinv::detail::require_positive("learning.max_delay_s", max_delay_s);
  flexinv::detail::require_positive("learning.tolerance (rad)", tolerance);
  flexinv::detail::require_positive("learning.noise_factor", noise_factor);
  require(noise_band > 0 && noise_band < 1, "learning.noise_band must be in (0, 1) (got ", noise_band, ")");
  require(max_trials >= 1, "learning.max_trials must be >= 1 (got ", max_trials, ")");
  require(stall_trials >= 2, "learning.stall_trials must be >= 2 (got ", stall_trials, ")");
  require(stall_ratio > 0 && stall_ratio < 1, "learning.stall_ratio must be in (0, 1) (got ", stall_ratio, ")");
  require(std::isfinite(divergence_growth) && divergence_growth > 1, "learning.divergence_growth must be > 1 (got ",
          divergence_growth, ")");
  for (Eigen::Index i = 0; i < torque_limit.size(); ++i)
    require(std::isfinite(torque_limit[i]) && torque_limit[i] > 0, "learning.torque_limit[", i,
            "] must be > 0 N·m (got ", torque_limit[i], "); leave torque_limit empty for no limit");
  require(torque_margin >= 0 && torque_margin < 1, "learning.torque_margin must be in [0, 1) (got ", torque_margin,
          ")");
  require(std::isfinite(regularization) && regularization >= 0, "learning.regularization must be >= 0 (got ",
          regularization, ")");
  if (theta_bar) flexinv::detail::require_all_finite("learning.theta_bar", *theta_bar);
}

Learner::Learner(const model::FlexibleModel& model, const Window& window, MatrixXd y_d, TrialCommand base,
                 const MatrixXd& F_P, const MatrixXd& F_D, sim::JointMeasure measure, const LearningSettings& settings)
    : model_(&model), window_(window), y_d_(std::move(y_d)), base_(std::move(base)), settings_(settings), fp_(F_P),
      fd_(F_D) {
  window_.validate();
  settings_.validate();
  n_ = model.joints();
  const int N = window_.samples;
  flexinv::detail::require(model.inputs() == n_ && model.outputs() == n_,
                           "learning needs as many inputs and tip outputs as joints (got ", model.inputs(), " inputs, ",
                           model.outputs(), " outputs, ", n_, " joints)");
  using flexinv::detail::require_size;
  require_size("y_d rows", y_d_.rows(), n_);
  require_size("y_d cols", y_d_.cols(), N);
  require_size("base.tau rows", base_.tau.rows(), n_);
  require_size("base.tau cols", base_.tau.cols(), N);
  require_size("base.theta rows", base_.theta.rows(), n_);
  require_size("base.theta cols", base_.theta.cols(), N);
  require_size("base.theta_dot rows", base_.theta_dot.rows(), n_);
  require_size("base.theta_dot cols", base_.theta_dot.cols(), N);
  require_size("F_P rows", F_P.rows(), n_);
  require_size("F_P cols", F_P.cols(), n_);
  require_size("F_D rows", F_D.rows(), n_);
  require_size("F_D cols", F_D.cols(), n_);
  if (settings_.torque_limit.size()) require_size("learning.torque_limit", settings_.torque_limit.size(), n_);
  flexinv::detail::require_all_finite("y_d", y_d_.reshaped());
  flexinv::detail::require_all_finite("base.tau", base_.tau.reshaped());
  flexinv::detail::require_all_finite("base.theta", base_.theta.reshaped());

  // θ̄: at rest at the tips (Φ_θ θ = y, δ = 0) at the window's end and start.
  const MatrixXd phi = model.output_map();
  Eigen::FullPivLU<MatrixXd> phi_lu(phi.leftCols(n_));
  flexinv::detail::require<NotApplicable>(phi_lu.isInvertible(), "the joint block Φ_θ of the output map is singular: "
                                          "the rest configuration at y_d is undefined; set learning.theta_bar");
  auto rest_q = [&](const VectorXd& theta) {
    VectorXd q = VectorXd::Zero(model.dofs());
    q.head(n_) = theta;
    return q;
  };
  VectorXd theta_end = settings_.theta_bar ? *settings_.theta_bar : VectorXd(phi_lu.solve(y_d_.col(N - 1)));
  require_size("learning.theta_bar", theta_end.size(), n_);
  const LinearArm arm_end = linear_arm(model, rest_q(theta_end), measure);
  const LinearArm arm_start = linear_arm(model, rest_q(phi_lu.solve(y_d_.col(0))), measure);

  const int nf = N / 2;
  m_tau_.resize(n_, static_cast<Eigen::Index>(n_) * nf);
  m_theta_.resize(n_, static_cast<Eigen::Index>(n_) * nf);
  check_.frequencies.resize(nf);
  check_.contraction.resize(nf);
  check_.gains.resize(nf);
  const int ns = settings_.uncertainty_samples;
  // γ candidates: the setting, or the rule's grid 0.05, 0.10, …, max_gain.
  std::vector<double> gammas;
  if (settings_.gain > 0)
    gammas.push_back(settings_.gain);
  else
    for (int i = 1; 0.05 * i <= settings_.max_gain + 1e-12; ++i) gammas.push_back(0.05 * i);
  CMatrixXd mt, mth;
  std::vector<CMatrixXd> pms(static_cast<std::size_t>(ns));
  for (int q = 0; q < nf; ++q) {
    const double om = omega_q(window_, q);
    check_.frequencies[q] = om;
    model_inverse(arm_end, om, settings_.regularization, mt, mth);
    m_tau_.middleCols(static_cast<Eigen::Index>(q) * n_, n_) = mt;
    m_theta_.middleCols(static_cast<Eigen::Index>(q) * n_, n_) = mth;
    for (int i = 0; i < ns; ++i) {
      const double d = ns == 1 ? 0.0 : settings_.frequency_uncertainty * (2.0 * i / (ns - 1) - 1.0);
      pms[static_cast<std::size_t>(i)] = loop_times_inverse(arm_end, om, 1.0 + d, F_P, F_D, mt, mth);
    }
    // ρ(γ) = max_d ‖I − γ P_d M‖₂; the rule takes the γ of least ρ (the largest on a tie).
    double best = std::numeric_limits<double>::infinity(), best_gamma = gammas.front();
    for (double g : gammas) {
      double rho = 0;
      for (const CMatrixXd& pm : pms)
        rho = std::max(rho, Eigen::JacobiSVD<CMatrixXd>(CMatrixXd::Identity(n_, n_) - g * pm).singularValues()(0));
      if (rho <= best) {
        best = rho;
        best_gamma = g;
      }
    }
    check_.contraction[q] = best;
    check_.gains[q] = best_gamma;
  }
  check_.gain = check_.gains[0];

  // The trust weight w(ω): 1 where ρ <= band_contraction, 0 where ρ >= 1, linear between.
  check_.trust.resize(nf);
  for (int q = 0; q < nf; ++q)
    check_.trust[q] = std::clamp((1.0 - check_.contraction[q]) / (1.0 - settings_.band_contraction), 0.0, 1.0);
  // The model's flexible modes (free joints): the generalized eigenvalues of (K, B̄).
  {
    Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> es(arm_end.k, arm_end.b, Eigen::EigenvaluesOnly);
    check_.highest_mode = std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
  }
  auto sup_of = [&](double wc, double& at) {
    double sup = 0;
    for (int q = 0; q < nf; ++q)
      if (const double v = q_gain(check_.frequencies[q], wc, settings_.q_order) * check_.trust[q] * check_.contraction[q];
          v > sup) {
        sup = v;
        at = check_.frequencies[q];
      }
    return sup;
  };
  if (settings_.cutoff > 0) {
    check_.cutoff = settings_.cutoff;
  } else {
    flexinv::detail::require<NotApplicable>(
        check_.contraction[0] < 1.0, "the learning update does not contract even at DC within the stated frequency "
        "uncertainty (ρ(0) = ", check_.contraction[0], "): lower learning.frequency_uncertainty (now ",
        settings_.frequency_uncertainty, ") or set learning.gain");
    // The band: from DC up to the first run of two or more bins that do not
    // contract (an isolated one is only notched out by w), capped at
    // trust_factor (1 + Δ) × the highest modeled mode: above it the modes are not modeled.
    int last = 0;
    for (int q = 1; q < nf; ++q) {
      if (check_.contraction[q] < 1.0) {
        last = q;
        continue;
      }
      if (q + 1 < nf && check_.contraction[q + 1] < 1.0) continue;
      break;
    }
    const double cap = settings_.trust_factor * (1.0 + settings_.frequency_uncertainty) * check_.highest_mode;
    check_.cutoff = std::min(std::max(check_.frequencies[std::max(last, 1)], omega_q(window_, 1)), cap);
    double at = 0;
    for (int it = 0; it < 200 && sup_of(check_.cutoff, at) > settings_.check_margin; ++it) check_.cutoff *= 0.9;
  }
  check_.q.resize(nf);
  for (int q = 0; q < nf; ++q)
    check_.q[q] = q_gain(check_.frequencies[q], check_.cutoff, settings_.q_order) * check_.trust[q];
  q_ = check_.q;
  check_.sup = sup_of(check_.cutoff, check_.sup_frequency);
  check_.monotone = check_.sup < 1.0;
  check_.message = flexinv::detail::message(
      "γ(0) = ", check_.gain, ", ω_c = ", check_.cutoff, " rad/s (Q of order ", settings_.q_order, "); sup_ω Q ‖I − γ P M‖ = ",
      check_.sup, " at ω = ", check_.sup_frequency, " rad/s for every frequency error within ±",
      settings_.frequency_uncertainty * 100, " %: ", check_.monotone ? "monotone" : "NOT monotone");

  state_.correction = MatrixXd::Zero(n_, N);
  state_.best_correction = state_.correction;
  state_.best_error = std::numeric_limits<double>::infinity();
}

TrialCommand Learner::command_of(const MatrixXd& c) const {
  const int nf = window_.samples / 2;
  const CMatrixXd cs = PeriodicSignal::spectrum_of(window_, c);
  CMatrixXd st(n_, nf), sth(n_, nf), sthd(n_, nf);
  for (int q = 0; q < nf; ++q) {
    const Eigen::Index o = static_cast<Eigen::Index>(q) * n_;
    st.col(q) = m_tau_.middleCols(o, n_) * cs.col(q);
    sth.col(q) = m_theta_.middleCols(o, n_) * cs.col(q);
    sthd.col(q) = Complex(0.0, omega_q(window_, q)) * sth.col(q);
  }
  return {PeriodicSignal::samples_of(window_, st), PeriodicSignal::samples_of(window_, sth),
          PeriodicSignal::samples_of(window_, sthd)};
}

TrialCommand Learner::correction() const { return command_of(state_.correction); }

TrialCommand Learner::command() const {
  TrialCommand c = correction();
  c.tau += base_.tau;
  c.theta += base_.theta;
  c.theta_dot += base_.theta_dot;
  return c;
}

MatrixXd Learner::shifted(const MatrixXd& x, double delay) const {
  // x(t_j + delay) by linear interpolation; past the last sample it is held.
  const int N = window_.samples;
  const double s = delay / window_.step();
  MatrixXd out(x.rows(), N);
  for (int j = 0; j < N; ++j) {
    const double t = j + s;
    const int i0 = static_cast<int>(std::floor(t));
    if (i0 >= N - 1) {
      out.col(j) = x.col(N - 1);
    } else {
      const double f = t - i0;
      out.col(j) = (1.0 - f) * x.col(i0) + f * x.col(i0 + 1);
    }
  }
  return out;
}

double Learner::estimate_delay(const MatrixXd& tip) const {
  // Least squares over d: Σ_j ‖tip(t_j) − y_d(t_j − d)‖² (linear interpolation,
  // held before t_begin), on a grid of step/8, then a parabola through the
  // best three. The tip's tracking error biases it; learning removes that.
  const int N = window_.samples;
  const MatrixXd& ref = y_d_;
  const double h = window_.step() / 8;
  const int m = static_cast<int>(std::ceil(settings_.max_delay_s / h));
  VectorXd cost(m + 1);
  for (int l = 0; l <= m; ++l) {
    const double s = l * h / window_.step();
    double acc = 0;
    for (int j = 0; j < N; ++j) {
      const double t = j - s;
      VectorXd r;
      if (t <= 0) {
        r = ref.col(0);
      } else {
        const int i0 = static_cast<int>(std::floor(t));
        const double f = t - i0;
        r = (1.0 - f) * ref.col(i0) + f * ref.col(std::min(i0 + 1, N - 1));
      }
      acc += (tip.col(j) - r).squaredNorm();
    }
    cost[l] = acc;
  }
  Eigen::Index l;
  cost.minCoeff(&l);
  double frac = 0;
  if (l > 0 && l < m) {
    const double den = cost[l - 1] - 2 * cost[l] + cost[l + 1];
    if (den > 0) frac = 0.5 * (cost[l - 1] - cost[l + 1]) / den;
  }
  return std::max(0.0, (static_cast<double>(l) + frac) * h);
}

LearningStatus Learner::update(const TrialRecord& record) {
  const int N = window_.samples, nf = N / 2;
  flexinv::detail::require<NotApplicable>(state_.status == LearningStatus::running, "the learner has stopped (",
                                          to_string(state_.status), ": ", state_.message,
                                          "); its command() is the last good one; build a new learner to restart");
  using flexinv::detail::require_size;
  require_size("record.joint rows", record.joint.rows(), n_);
  require_size("record.joint cols", record.joint.cols(), N);
  require_size("record.tip rows", record.tip.rows(), n_);
  require_size("record.tip cols", record.tip.cols(), N);
  flexinv::detail::require_all_finite("record.joint", record.joint.reshaped());
  flexinv::detail::require_all_finite("record.tip", record.tip.reshaped());
  if (record.torque.size()) {
    require_size("record.torque rows", record.torque.rows(), n_);
    require_size("record.torque cols", record.torque.cols(), N);
    flexinv::detail::require_all_finite("record.torque", record.torque.reshaped());
  }

  TrialSummary sum;
  sum.trial = state_.trials + 1;
  const MatrixXd y = record.tip_is_deflection ? MatrixXd(record.joint + record.tip) : record.tip;
  sum.delay_s = settings_.estimate_delay ? estimate_delay(y) : settings_.delay_s;
  const MatrixXd e = y_d_ - (sum.delay_s > 0 ? shifted(y, sum.delay_s) : y);
  const CMatrixXd es = PeriodicSignal::spectrum_of(window_, e);

  // σ̂: the content of the unshifted error (the shift's interpolation filters
  // the noise) above noise_band × Nyquist, scaled to the whole band.
  const int q_noise = std::clamp(static_cast<int>(std::ceil(settings_.noise_band * nf)), 1, nf - 1);
  CMatrixXd hf = sum.delay_s > 0 ? CMatrixXd(PeriodicSignal::spectrum_of(window_, MatrixXd(y_d_ - y))) : es;
  hf.leftCols(q_noise).setZero();
  const MatrixXd ehf = PeriodicSignal::samples_of(window_, hf);
  const double frac = static_cast<double>(nf - q_noise) / nf;
  for (int i = 0; i < n_; ++i)
    sum.noise_floor = std::max(sum.noise_floor, std::sqrt(ehf.row(i).squaredNorm() / N / frac));

  // the in-band floor: white noise through Q, rms σ̂ (Σ Q² / (N/2))^½
  sum.noise_floor_in_band = sum.noise_floor * std::sqrt(q_.squaredNorm() / nf);
  CMatrixXd ef = es;
  for (int q = 0; q < nf; ++q) ef.col(q) *= q_[q];
  const MatrixXd efs = PeriodicSignal::samples_of(window_, ef);
  sum.max_error = e.cwiseAbs().rowwise().maxCoeff();
  sum.rms_error = (e.rowwise().squaredNorm() / N).cwiseSqrt();
  sum.max_filtered_error = max_abs(efs);
  const double err = sum.max_filtered_error;

  sum.max_applied_torque = max_abs(record.torque);
  int applied_over = -1;
  for (Eigen::Index i = 0; i < settings_.torque_limit.size() && record.torque.size(); ++i)
    if (record.torque.row(i).cwiseAbs().maxCoeff() > settings_.torque_limit[i] && applied_over < 0)
      applied_over = static_cast<int>(i);

  ++state_.trials;
  const double prev = state_.history.empty() ? std::numeric_limits<double>::infinity()
                                             : state_.history.back().max_filtered_error;
  const double prev2 = state_.history.size() < 2 ? std::numeric_limits<double>::infinity()
                                                 : state_.history[state_.history.size() - 2].max_filtered_error;
  const MatrixXd last_error = state_.last_error;
  state_.last_error = e;
  const bool improved = err < state_.best_error && applied_over < 0;
  const double best_before = state_.best_error;
  if (improved) {
    state_.best_error = err;
    state_.best_trial = sum.trial;
    state_.best_correction = state_.correction;
  }
  auto stop = [&](LearningStatus s, std::string msg) {
    state_.status = s;
    state_.message = std::move(msg);
    state_.correction = state_.best_correction;
  };
  auto dominant = [&](const CMatrixXd& x) {
    Eigen::Index at = 0;
    VectorXd mag(nf);
    for (int q = 0; q < nf; ++q) mag[q] = x.col(q).norm();
    mag.maxCoeff(&at);
    return omega_q(window_, static_cast<int>(at));
  };
  const std::string floor_text = flexinv::detail::message("noise floor σ̂ = ", sum.noise_floor * kDeg, "°");
  const auto& S = settings_;

  if (applied_over >= 0) {
    stop(LearningStatus::diverging,
         flexinv::detail::message(
             "trial ", sum.trial, " applied |τ_", applied_over + 1, "| = ",
             record.torque.row(applied_over).cwiseAbs().maxCoeff(), " N·m, past torque_limit ",
             S.torque_limit[applied_over], " N·m (max |Q e| = ", err * kDeg, "°)",
             sum.trial == 1 ? std::string("; the base command already does on this arm: a slower path, softer "
                                          "feedback gains or a higher learning.torque_limit") :
                              flexinv::detail::message("; raise learning.torque_margin (now ", S.torque_margin,
                                                       ") or lower learning.gain (now ", check_.gain, ")"),
             state_.best_trial > 0 ? flexinv::detail::message("; returning the command of trial ", state_.best_trial)
                                   : std::string("; returning the base command")));
  } else if (err <= S.tolerance) {
    stop(LearningStatus::converged, flexinv::detail::message("max |Q e| = ", err * kDeg, "° <= tolerance ",
                                                             S.tolerance * kDeg, "° at trial ", sum.trial, "; ",
                                                             floor_text));
  } else if (err <= S.noise_factor * sum.noise_floor_in_band) {
    stop(LearningStatus::noise_floor,
         flexinv::detail::message("max |Q e| = ", err * kDeg, "° is within ", S.noise_factor, " × the in-band noise floor ",
                                  sum.noise_floor_in_band * kDeg, "° (", floor_text, ")",
                                  " at trial ", sum.trial, " (tolerance ", S.tolerance * kDeg,
                                  "° is below what this sensor resolves: average repeated records or use a "
                                  "quieter sensor to go lower)"));
  } else if (const double noise = S.noise_factor * sum.noise_floor_in_band;  // rises within it are noise
             err > S.divergence_growth * best_before + noise ||
             (err > 1.05 * prev + noise && prev > 1.05 * prev2 + noise)) {
    // Where the in-band error grew: the frequency of the largest change.
    CMatrixXd de = es;
    if (last_error.size() == e.size()) de -= PeriodicSignal::spectrum_of(window_, last_error);
    for (int q = 0; q < nf; ++q) de.col(q) *= q_[q];
    const double w = dominant(de);
    stop(LearningStatus::diverging,
         flexinv::detail::message(
             "max |Q e| grew to ", err * kDeg, "° at trial ", sum.trial, " (best ", state_.best_error * kDeg,
             "° at trial ", state_.best_trial, "), mostly at ω ≈ ", w, " rad/s: the true arm is outside what the "
             "check (", check_.message, ") covers there; raise learning.frequency_uncertainty (now ",
             S.frequency_uncertainty, ") so that the rule narrows the band, or lower learning.cutoff below ", w,
             " rad/s or learning.gain (now ", check_.gain, "); returning the command of trial ", state_.best_trial));
  } else {
    // stalled: the best improved by less than 1 − stall_ratio over stall_trials trials
    const int k = static_cast<int>(state_.history.size());  // summaries before this one
    double best_then = std::numeric_limits<double>::infinity();
    if (k >= S.stall_trials)
      for (int i = 0; i <= k - S.stall_trials; ++i) best_then = std::min(best_then, state_.history[i].max_filtered_error);
    if (std::isfinite(best_then) && state_.best_error > S.stall_ratio * best_then &&
        state_.best_error <= 3 * S.noise_factor * sum.noise_floor_in_band) {
      stop(LearningStatus::noise_floor,
           flexinv::detail::message("max |Q e| stalls at ", state_.best_error * kDeg, "° (trial ", state_.best_trial,
                                    "), within 3 × ", S.noise_factor, " × the in-band noise floor ",
                                    sum.noise_floor_in_band * kDeg, "° (", floor_text,
                                    "): the update now learns the sensor's noise; average repeated records or use a "
                                    "quieter sensor to go lower; returning the command of trial ", state_.best_trial));
    } else if (std::isfinite(best_then) && state_.best_error > S.stall_ratio * best_then) {
      const double w = dominant(ef);
      stop(LearningStatus::stalled,
           flexinv::detail::message(
               "max |Q e| = ", err * kDeg, "° stalls (best ", state_.best_error * kDeg, "° at trial ",
               state_.best_trial, ", ", best_then * kDeg, "° ", S.stall_trials, " trials earlier); ", floor_text,
               "; the remaining in-band error is mostly at ω ≈ ", w, " rad/s with ω_c = ", check_.cutoff,
               " rad/s: ", w > 0.5 * check_.cutoff ? "it sits where Q rolls off; a better model (smaller "
               "learning.frequency_uncertainty, now " + flexinv::detail::message(S.frequency_uncertainty) +
               ") widens the band"
               : "well inside the band, so the record limits it (a delay error — " +
                     flexinv::detail::message(S.estimate_delay ? "estimated " : "stated ", sum.delay_s) +
                     " s —, noise or quantization): state the delay exactly (learning.delay_s) or raise "
                     "learning.stall_trials (now " + flexinv::detail::message(S.stall_trials) + ")",
               "; returning the command of trial ", state_.best_trial));
    } else if (state_.trials >= S.max_trials) {
      stop(LearningStatus::trial_cap,
           flexinv::detail::message("max |Q e| = ", err * kDeg, "° after ", sum.trial, " trials (the cap; tolerance ",
                                    S.tolerance * kDeg, "°, ", floor_text, "): raise learning.max_trials (now ",
                                    S.max_trials, "); returning the command of trial ", state_.best_trial));
    }
  }

  if (state_.status == LearningStatus::running) {
    // (L): c ← Q (c + γ e), in the grid's frequency domain.
    CMatrixXd cs = PeriodicSignal::spectrum_of(window_, state_.correction);
    for (int q = 0; q < nf; ++q) cs.col(q) = q_[q] * (cs.col(q) + check_.gains[q] * es.col(q));
    const MatrixXd next = PeriodicSignal::samples_of(window_, cs);
    const TrialCommand before = command_of(state_.correction);
    const TrialCommand after = command_of(next);
    sum.torque_change = max_abs(after.tau - before.tau);
    const MatrixXd tau = after.tau + base_.tau;
    sum.max_command_torque = max_abs(tau);
    int over = -1;
    double peak = 0;
    for (Eigen::Index i = 0; i < S.torque_limit.size(); ++i) {
      const double p = tau.row(i).cwiseAbs().maxCoeff();
      if (p > (1.0 - S.torque_margin) * S.torque_limit[i] && over < 0) {
        over = static_cast<int>(i);
        peak = p;
      }
    }
    // With the applied torque: this trial's plus the change of τ_ff + F_P θ_r +
    // F_D θ̇_r (the feedback's reaction on the true arm left out; on FLEXARM
    // ±10 % it predicted 4.72 N·m for 4.58 N·m applied).
    double predicted = 0;
    int predicted_over = -1;
    if (record.torque.size() && S.torque_limit.size() && over < 0) {
      const MatrixXd next_applied = record.torque + (after.tau - before.tau) + fp_ * (after.theta - before.theta) +
                                    fd_ * (after.theta_dot - before.theta_dot);
      for (Eigen::Index i = 0; i < S.torque_limit.size(); ++i)
        if (const double p = next_applied.row(i).cwiseAbs().maxCoeff(); p > S.torque_limit[i] && predicted_over < 0) {
          predicted_over = static_cast<int>(i);
          predicted = p;
        }
    }
    if (predicted_over >= 0) {
      stop(LearningStatus::diverging,
           flexinv::detail::message(
               "the next command's applied torque is predicted at |τ_", predicted_over + 1, "| = ", predicted,
               " N·m, past torque_limit ", S.torque_limit[predicted_over], " N·m (max |Q e| = ", err * kDeg,
               "° at trial ", sum.trial, "); not applied: lower learning.gain (now ", check_.gain,
               ") or learning.cutoff (now ", check_.cutoff, " rad/s), or slow the path down; returning the command "
               "of trial ", state_.best_trial));
      sum.torque_change = sum.max_command_torque = 0;
    } else if (over >= 0) {
      stop(LearningStatus::diverging,
           flexinv::detail::message(
               "the next command's feedforward |τ_", over + 1, "| = ", peak, " N·m would exceed (1 − torque_margin) × "
               "torque_limit = ", (1.0 - S.torque_margin) * S.torque_limit[over], " N·m (max |Q e| = ", err * kDeg,
               "° at trial ", sum.trial, "); not applied: lower learning.gain (now ", check_.gain,
               ") or learning.cutoff (now ", check_.cutoff, " rad/s), raise learning.frequency_uncertainty, or slow "
               "the path down; returning the command of trial ", state_.best_trial));
      sum.torque_change = sum.max_command_torque = 0;
    } else {
      state_.correction = next;
    }
  }
  state_.history.push_back(sum);
  return state_.status;
}

void Learner::restore(LearnerState state) {
  using flexinv::detail::require_size;
  require_size("state.correction rows", state.correction.rows(), n_);
  require_size("state.correction cols", state.correction.cols(), window_.samples);
  require_size("state.best_correction rows", state.best_correction.rows(), n_);
  require_size("state.best_correction cols", state.best_correction.cols(), window_.samples);
  state_ = std::move(state);
}

LearningResult learn(Learner& learner, const TrialRunner& run) {
  flexinv::detail::require(static_cast<bool>(run), "learn: the trial runner must be set (got an empty function)");
  const auto start = std::chrono::steady_clock::now();
  LearningResult res;
  while (learner.state().status == LearningStatus::running) {
    const TrialRecord rec = run(learner, learner.state().trials + 1);
    const auto t0 = std::chrono::steady_clock::now();
    learner.update(rec);
    res.learning_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const LearnerState& s = learner.state();
  res.status = s.status;
  res.message = s.message;
  res.trials = s.trials;
  res.history = s.history;
  res.command = learner.command();
  res.best_trial = s.best_trial;
  res.check = learner.check();
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
