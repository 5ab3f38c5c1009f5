#include "flexinv/ident/output_error.hpp"

#include "flexinv/error.hpp"
#include "flexinv/lti/discretize.hpp"
#include "flexinv/lti/polynomial.hpp"

#include <Eigen/QR>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace flexinv::ident {

using flexinv::detail::message;

namespace {

struct Fit {
  LmResult lm;
  ZpkLayout layout;
  double bic = HUGE_VAL;
};

Fit fit(const Record& r, const ZpkModel& start, const VectorXd& scale, const LmSettings& s) {
  Fit f;
  f.layout = ZpkLayout::of(start);
  const ZpkLayout& l = f.layout;
  const double h = r.step();
  const Eigen::Index p = r.output_count(), N = r.samples();
  // Channel outputs cached by (pole parameters, channel parameters): a Jacobian
  // column for a channel's zero or gain re-simulates that channel only.
  const Eigen::Index m_in = r.input_count(), np_poles = 2 * l.pole_pairs + l.real_poles;
  struct Entry {
    VectorXd key, y;
  };
  std::vector<std::vector<Entry>> cache(std::size_t(p * m_in));
  const std::vector<VectorXd> u_rows = [&] {
    std::vector<VectorXd> v;
    for (Eigen::Index j = 0; j < m_in; ++j) v.push_back(r.inputs.row(j).transpose());
    return v;
  }();
  Residual res = [&, m_in, np_poles](const VectorXd& th, VectorXd& out) {
    const ZpkModel m = l.unpack(th);
    for (Eigen::Index k = 0; k < m.poles.size(); ++k)
      if (!(m.poles(k).real() < 0)) return false;
    MatrixXd e = r.outputs;
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = 0; j < m_in; ++j) {
        const std::size_t c = std::size_t(i * m_in + j);
        const Eigen::Index c0 = l.channel_index(c), c1 = l.channel_index(c + 1);
        VectorXd key(np_poles + c1 - c0);
        key << th.head(np_poles), th.segment(c0, c1 - c0);
        auto& slot = cache[c];
        const Entry* hit = nullptr;
        for (const auto& en : slot)
          if (en.key == key) hit = &en;
        if (!hit) {
          if (slot.size() >= 3) slot.erase(slot.begin());
          slot.push_back({key, simulate_channel_zoh(m.channel_zeros(i, j), m.poles, m.gains(i, j),
                                                    u_rows[std::size_t(j)], h)});
          hit = &slot.back();
        }
        e.row(i) -= hit->y.transpose();
      }
    e = scale.cwiseInverse().asDiagonal() * e;
    out = Eigen::Map<const VectorXd>(e.data(), e.size());
    return out.allFinite();
  };
  f.lm = levenberg_marquardt(res, l.pack(start), s);
  const double np = double(N * p);
  if (f.lm.status != LmStatus::not_finite)
    f.bic = np * std::log(std::max(f.lm.residual.squaredNorm() / np, 1e-300)) +
            double(l.size()) * std::log(np);
  return f;
}

/// The model with the given poles and, per channel, `counts[c]` zeros and a gain
/// fitted by linear least squares: for fixed poles the output of channel (i, j) is
/// linear in its numerator coefficients, Σ_k b_k s^k/den(s) u_j, whose basis
/// responses are the states of the canonical realization of 1/den (and, for
/// k = n, u − Σ a_k x_k), computed in the scaled variable s/w0. The start point of each relative-degree trial.
ZpkModel ls_start(const Record& r, const CVector<double>& poles, const std::vector<int>& counts) {
  const Eigen::Index n = poles.size(), m = r.input_count(), p = r.output_count(), N = r.samples();
  // In s' = s / w0 (w0 the geometric mean of |p|) the companion realization stays
  // well scaled: den'(s') = Π(s' − p/w0), time runs w0 times faster (step w0 h).
  double w0 = 0;
  for (Eigen::Index q = 0; q < n; ++q) w0 += std::log(std::max(std::abs(poles(q)), 1e-12));
  w0 = std::exp(w0 / double(std::max<Eigen::Index>(n, 1)));
  const lti::Polynomial<double> den = lti::Polynomial<double>::from_roots(CVector<double>(poles / w0));
  const VectorXd a = den.coefficients() / den.leading();  // ascending, monic
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1);
  for (Eigen::Index q = 0; q + 1 < n; ++q) A(q, q + 1) = 1;
  for (Eigen::Index q = 0; q < n; ++q) A(n - 1, q) = -a(q);
  B(n - 1, 0) = 1;
  const auto d = lti::discretize(lti::StateSpace<double>(A, B, MatrixXd::Identity(n, n), MatrixXd::Zero(n, 1)),
                                 w0 * r.step());
  std::vector<MatrixXd> basis;  // per input: N x (n + 1), column k = s^k/den u_j
  for (Eigen::Index j = 0; j < m; ++j) {
    MatrixXd X(N, n + 1);
    VectorXd x = VectorXd::Zero(n);
    for (Eigen::Index k = 0; k < N; ++k) {
      const double u = r.inputs(j, k);
      X.row(k).head(n) = x.transpose();
      X(k, n) = u - a.head(n).dot(x);
      x = d.Phi * x + d.Gamma0.col(0) * u;
    }
    basis.push_back(X);
  }
  ZpkModel zm;
  zm.inputs = m;
  zm.outputs = p;
  zm.poles = poles;
  zm.gains.resize(p, m);
  zm.zeros.resize(std::size_t(p * m));
  for (Eigen::Index i = 0; i < p; ++i) {
    Eigen::Index cols = 0;
    for (Eigen::Index j = 0; j < m; ++j) cols += counts[std::size_t(i * m + j)] + 1;
    MatrixXd Phi(N, cols);
    Eigen::Index c = 0;
    for (Eigen::Index j = 0; j < m; ++j) {
      const int nz = counts[std::size_t(i * m + j)];
      Phi.middleCols(c, nz + 1) = basis[std::size_t(j)].leftCols(nz + 1);
      c += nz + 1;
    }
    VectorXd sc = Phi.colwise().norm().transpose();
    for (Eigen::Index q = 0; q < cols; ++q) sc(q) = sc(q) > 0 ? sc(q) : 1.0;
    const VectorXd b = sc.cwiseInverse().asDiagonal() *
                       (Phi * sc.cwiseInverse().asDiagonal()).colPivHouseholderQr().solve(
                           VectorXd(r.outputs.row(i).transpose()));
    c = 0;
    for (Eigen::Index j = 0; j < m; ++j) {
      const int nz = counts[std::size_t(i * m + j)];
      const lti::Polynomial<double> num{VectorXd(b.segment(c, nz + 1))};
      zm.gains(i, j) = b(c + nz) * std::pow(w0, double(n - nz));
      zm.zeros[std::size_t(i * m + j)] = nz > 0 ? CVector<double>(num.roots() * w0) : CVector<double>(0);
      c += nz + 1;
    }
  }
  return zm;
}

}  // namespace

OutputErrorResult refine_output_error(const Record& r, const ZpkModel& start,
                                      const OutputErrorSettings& s) {
  const auto t0 = std::chrono::steady_clock::now();
  validate_record(r);
  flexinv::detail::require_size("refine_output_error: model inputs", start.inputs, r.input_count(),
                                "the model must have the record's input count");
  flexinv::detail::require_size("refine_output_error: model outputs", start.outputs, r.output_count(),
                                "the model must have the record's output count");
  flexinv::detail::require(s.confidence > 0 && s.confidence < 1,
                           "OutputErrorSettings::confidence must be in (0, 1) (got ", s.confidence, ")");
  flexinv::detail::require(s.relative_degree >= -1,
                           "OutputErrorSettings::relative_degree must be -1 (estimate) or >= 0 (got ",
                           s.relative_degree, ")");
  flexinv::detail::require(s.max_zero_drops >= 0, "OutputErrorSettings::max_zero_drops must be >= 0 (got ",
                           s.max_zero_drops, ")");
  const Eigen::Index p = r.output_count(), N = r.samples();
  const Eigen::Index n = start.poles.size();
  flexinv::detail::require(s.relative_degree <= n, "OutputErrorSettings::relative_degree ", s.relative_degree,
                           " exceeds the model order ", n);
  VectorXd scale(p);
  for (Eigen::Index i = 0; i < p; ++i)
    scale(i) = std::max(r.outputs.row(i).norm() / std::sqrt(double(N)), 1e-300);

  OutputErrorResult out;
  auto log_trial = [&](const Fit& f) {
    ZeroSearchTrial t;
    for (std::size_t c = 0; c < f.layout.zero_pairs.size(); ++c)
      t.zeros.push_back(2 * f.layout.zero_pairs[c] + f.layout.real_zeros[c]);
    t.bic = f.bic;
    t.iterations = f.lm.iterations;
    t.status = f.lm.status;
    out.search.push_back(t);
    ++out.fits;
  };
  auto counts_of = [](const ZpkModel& m) {
    std::vector<int> c;
    for (const auto& z : m.zeros) c.push_back(int(z.size()));
    return c;
  };
  flexinv::detail::require(s.search_iterations >= 1, "OutputErrorSettings::search_iterations must be >= 1 (got ",
                           s.search_iterations, ")");
  LmSettings screen = s.lm;  // search trials: a short budget; the chosen structure is polished below
  screen.max_iterations = std::min(s.lm.max_iterations, s.search_iterations);
  Fit best;
  if (s.relative_degree >= 0) {
    std::vector<int> counts = counts_of(start);
    for (auto& c : counts) c = int(n) - s.relative_degree;
    best = fit(r, ls_start(r, start.poles, counts), scale, s.lm);
    log_trial(best);
  } else {
    best = fit(r, start, scale, screen);
    log_trial(best);
    if (best.lm.status != LmStatus::not_finite) {
      // The same zero counts from the least-squares numerators; keep the better.
      Fit f = fit(r, ls_start(r, best.layout.unpack(best.lm.x).poles, counts_of(start)), scale, screen);
      log_trial(f);
      if (f.bic < best.bic) best = std::move(f);
    }
    // Per channel, one zero fewer at a time (least-squares numerators on the best
    // poles so far) until two trials in a row do not improve the criterion or one
    // is clearly worse.
    for (std::size_t c = 0; c < start.zeros.size() && best.lm.status != LmStatus::not_finite; ++c) {
      std::vector<int> counts = counts_of(best.layout.unpack(best.lm.x));
      int worse = 0;
      for (int d = 0; d < s.max_zero_drops && worse < 2 && counts[c] > 0; ++d) {
        --counts[c];
        Fit f = fit(r, ls_start(r, best.layout.unpack(best.lm.x).poles, counts), scale, screen);
        log_trial(f);
        if (f.bic < best.bic) {
          best = std::move(f);
          worse = 0;
        } else {
          // Clearly worse (by more than 10 log(Np), i.e. ten parameters' worth): a
          // zero the data need was dropped, fewer will not do better.
          worse = f.bic > best.bic + 10 * std::log(double(N * p)) ? 2 : worse + 1;
        }
      }
    }
    // Polish the chosen structure to the full stop rules.
    if (best.lm.status != LmStatus::not_finite && !best.lm.ok()) {
      Fit f = fit(r, best.layout.unpack(best.lm.x), scale, s.lm);
      log_trial(f);
      if (f.lm.status != LmStatus::not_finite) best = std::move(f);
    }
  }
  out.layout = best.layout;
  out.iterations = best.lm.iterations;
  if (best.lm.status == LmStatus::not_finite) {
    out.status = OutputErrorStatus::failed;
    out.message = "the start model cannot be simulated (unstable poles or non-finite output)";
    return out;
  }
  out.theta = best.lm.x;
  out.model = best.layout.unpack(out.theta);
  out.bic = best.bic;
  // Covariance with a noise level per output: (Σ_i J_iᵀ J_i / σ_i²)⁻¹ on the unscaled error.
  const Eigen::Index k = out.theta.size();
  const MatrixXd& J = best.lm.jacobian;  // rows ordered sample-major: row q = k_sample * p + i
  const VectorXd& e = best.lm.residual;
  out.noise_std.resize(p);
  MatrixXd Jw(J.rows(), k);
  for (Eigen::Index i = 0; i < p; ++i) {
    double ss = 0;
    for (Eigen::Index q = i; q < e.size(); q += p) ss += e(q) * e(q);
    const double var_scaled = ss / std::max(double(N) - double(k) / double(p), 1.0);
    out.noise_std(i) = std::sqrt(var_scaled) * scale(i);
    for (Eigen::Index q = i; q < e.size(); q += p) Jw.row(q) = J.row(q) / std::sqrt(var_scaled);
  }
  VectorXd d = Jw.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < k; ++j) d(j) = d(j) > 0 ? d(j) : 1.0;
  const MatrixXd Js = Jw * d.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<MatrixXd> qr(Js);
  const MatrixXd Rr = qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>();
  const MatrixXd Rinv = Rr.triangularView<Eigen::Upper>().solve(MatrixXd::Identity(k, k));
  const MatrixXd P = qr.colsPermutation();
  const MatrixXd covs = P * (Rinv * Rinv.transpose()) * P.transpose();
  out.covariance = d.cwiseInverse().asDiagonal() * covs * d.cwiseInverse().asDiagonal();
  out.uncertainty = model_uncertainty(out.layout, out.theta, out.covariance, s.confidence);
  out.estimation_nrmse_percent = nrmse_fit_percent(r.outputs, simulate_zoh(out.model, r.inputs, r.step()));
  out.status = best.lm.ok() ? OutputErrorStatus::converged : OutputErrorStatus::not_converged;
  out.message = message(best.lm.message, "; ", out.fits, " fit(s) in the relative-degree search");
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

IdentifyResult identify(const Record& r, const IdentifySettings& s) {
  IdentifyResult res;
  res.subspace = subspace_identify(r, s.subspace);
  if (!res.subspace.ok()) {
    res.message = "subspace: " + res.subspace.message;
    return res;
  }
  res.refined = refine_output_error(r, res.subspace.model, s.refine);
  res.message = "subspace: " + res.subspace.message + "; refinement: " + res.refined.message;
  return res;
}

VectorXd validation_nrmse_percent(const ZpkModel& model, const Record& r) {
  validate_record(r);
  return nrmse_fit_percent(r.outputs, simulate_zoh(model, r.inputs, r.step()));
}

}  // namespace flexinv::ident
