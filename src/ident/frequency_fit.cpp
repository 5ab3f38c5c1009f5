#include "flexinv/ident/frequency_fit.hpp"

#include "flexinv/error.hpp"
#include "flexinv/lti/polynomial.hpp"

#include <Eigen/QR>

#include <chrono>
#include <cmath>

namespace flexinv::ident {

using flexinv::detail::message;
using Complex = std::complex<double>;

void validate_frequency_data(const FrequencyData& d) {
  const Eigen::Index K = d.omega.size();
  if (d.response.size() != K)
    throw DataError(message(d.source, ": ", K, " frequencies but ", d.response.size(),
                            " response samples; one per frequency"));
  if (d.weights.size() != 0 && d.weights.size() != K)
    throw DataError(message(d.source, ": ", d.weights.size(), " weights for ", K,
                            " samples; give one per sample or none"));
  for (Eigen::Index k = 0; k < K; ++k) {
    if (!(std::isfinite(d.omega(k)) && d.omega(k) > 0))
      throw DataError(message(d.source, ": row ", k + 1, ": frequency ", d.omega(k),
                              " must be finite and > 0 [rad/s]"));
    if (!(std::isfinite(d.response(k).real()) && std::isfinite(d.response(k).imag())))
      throw DataError(message(d.source, ": row ", k + 1, ": response ", d.response(k), " is not finite"));
    if (d.weights.size() && !(std::isfinite(d.weights(k)) && d.weights(k) > 0))
      throw DataError(message(d.source, ": row ", k + 1, ": weight ", d.weights(k), " must be > 0"));
    if (d.weights.size() == 0 && d.response(k) == Complex(0))
      throw DataError(message(d.source, ": row ", k + 1,
                              ": response 0 cannot take the default relative weight 1/|G|; give weights"));
  }
}

namespace {

/// Sanathanan–Koerner: monic den of degree n, num of degree nz, in s' = s/w0.
ZpkModel sk_start(const FrequencyData& d, const VectorXd& w, int n, int nz, int iters) {
  const Eigen::Index K = d.omega.size();
  const double w0 = d.omega.maxCoeff();
  VectorXd prev = VectorXd::Ones(K);  // |D_prev(s_k)|
  VectorXd b, a;
  for (int it = 0; it < iters; ++it) {
    MatrixXd M(2 * K, nz + 1 + n);
    VectorXd rhs(2 * K);
    for (Eigen::Index k = 0; k < K; ++k) {
      const Complex s(0, d.omega(k) / w0), H = d.response(k);
      const double wk = w(k) / prev(k);
      Complex sp(1);
      for (int i = 0; i <= nz; ++i, sp *= s) {
        M(2 * k, i) = wk * sp.real();
        M(2 * k + 1, i) = wk * sp.imag();
      }
      sp = 1;
      for (int i = 0; i < n; ++i, sp *= s) {
        const Complex v = -H * sp;
        M(2 * k, nz + 1 + i) = wk * v.real();
        M(2 * k + 1, nz + 1 + i) = wk * v.imag();
      }
      const Complex r = H * std::pow(s, n);
      rhs(2 * k) = wk * r.real();
      rhs(2 * k + 1) = wk * r.imag();
    }
    const VectorXd x = M.colPivHouseholderQr().solve(rhs);
    b = x.head(nz + 1);
    a = VectorXd::Ones(n + 1);
    a.head(n) = x.tail(n);
    const lti::Polynomial<double> den{VectorXd(a)};
    for (Eigen::Index k = 0; k < K; ++k) prev(k) = std::max(std::abs(den(Complex(0, d.omega(k) / w0))), 1e-300);
  }
  ZpkModel m;
  m.inputs = m.outputs = 1;
  CVector<double> p = lti::Polynomial<double>{VectorXd(a)}.roots();
  for (Eigen::Index k = 0; k < p.size(); ++k) p(k) = Complex(-std::abs(p(k).real()), p(k).imag()) * w0;
  m.poles = p;
  CVector<double> z = nz > 0 ? lti::Polynomial<double>{VectorXd(b)}.roots() : CVector<double>(0);
  m.zeros.push_back(z * w0);
  m.gains = MatrixXd::Constant(1, 1, b(nz) * std::pow(w0, n - nz));
  return m;
}

struct FFit {
  LmResult lm;
  ZpkLayout layout;
  double bic = HUGE_VAL;
};

FFit ffit(const FrequencyData& d, const VectorXd& w, const ZpkModel& start, const LmSettings& s) {
  FFit f;
  f.layout = ZpkLayout::of(start);
  const ZpkLayout& l = f.layout;
  const Eigen::Index K = d.omega.size();
  Residual res = [&](const VectorXd& th, VectorXd& out) {
    const auto g = l.unpack(th).channel();
    for (Eigen::Index k = 0; k < g.poles.size(); ++k)
      if (!(g.poles(k).real() < 0)) return false;
    out.resize(2 * K);
    for (Eigen::Index k = 0; k < K; ++k) {
      const Complex e = (g(Complex(0, d.omega(k))) - d.response(k)) * w(k);
      out(2 * k) = e.real();
      out(2 * k + 1) = e.imag();
    }
    return out.allFinite();
  };
  f.lm = levenberg_marquardt(res, l.pack(start), s);
  const double np = double(2 * K);
  if (f.lm.status != LmStatus::not_finite)
    f.bic = np * std::log(std::max(f.lm.residual.squaredNorm() / np, 1e-300)) + double(l.size()) * std::log(np);
  return f;
}

}  // namespace

FrequencyFitResult fit_frequency_response(const FrequencyData& d, const FrequencyFitSettings& s) {
  const auto t0 = std::chrono::steady_clock::now();
  validate_frequency_data(d);
  flexinv::detail::require(s.poles >= 1, "FrequencyFitSettings::poles must be >= 1 (got ", s.poles, ")");
  flexinv::detail::require(s.zeros >= -1 && s.zeros <= s.poles, "FrequencyFitSettings::zeros must be -1 (estimate) or in 0..poles = ",
                           s.poles, " (got ", s.zeros, ")");
  flexinv::detail::require(s.sk_iterations >= 1 && s.sk_iterations <= 1000,
                           "FrequencyFitSettings::sk_iterations must be in 1..1000 (got ", s.sk_iterations, ")");
  const Eigen::Index K = d.omega.size();
  if (2 * K <= 2 * s.poles + 2)
    throw DataError(message(d.source, ": ", K, " frequency samples cannot support ", s.poles,
                            " poles (", 2 * s.poles + 1, "+ real parameters from ", 2 * K,
                            " real numbers); measure more frequencies or lower the order"));
  VectorXd w = d.weights;
  if (w.size() == 0) w = d.response.cwiseAbs().cwiseInverse();
  FrequencyFitResult out;
  auto log_trial = [&](const FFit& f) {
    ZeroSearchTrial t;
    t.zeros = {2 * f.layout.zero_pairs[0] + f.layout.real_zeros[0]};
    t.bic = f.bic;
    t.iterations = f.lm.iterations;
    t.status = f.lm.status;
    out.search.push_back(t);
    ++out.fits;
  };
  FFit best;
  const int first = s.zeros >= 0 ? s.zeros : s.poles;
  best = ffit(d, w, sk_start(d, w, s.poles, first, s.sk_iterations), s.lm);
  log_trial(best);
  if (s.zeros < 0) {
    int worse = 0;
    for (int nz = first - 1; nz >= 0 && worse < 2; --nz) {
      FFit f = ffit(d, w, sk_start(d, w, s.poles, nz, s.sk_iterations), s.lm);
      log_trial(f);
      if (f.bic < best.bic) {
        best = std::move(f);
        worse = 0;
      } else {
        worse = f.bic > best.bic + 10 * std::log(double(2 * K)) ? 2 : worse + 1;
      }
    }
  }
  out.layout = best.layout;
  out.iterations = best.lm.iterations;
  if (best.lm.status == LmStatus::not_finite) {
    out.status = OutputErrorStatus::failed;
    out.message = "the start model has unstable poles or a non-finite response";
    return out;
  }
  out.theta = best.lm.x;
  out.model = best.layout.unpack(out.theta);
  const Eigen::Index k = out.theta.size();
  const double var = best.lm.residual.squaredNorm() / std::max(double(2 * K - k), 1.0);
  out.noise_std = std::sqrt(var);
  const MatrixXd& J = best.lm.jacobian;
  VectorXd dsc = J.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < k; ++j) dsc(j) = dsc(j) > 0 ? dsc(j) : 1.0;
  Eigen::ColPivHouseholderQR<MatrixXd> qr(J * dsc.cwiseInverse().asDiagonal());
  const MatrixXd R = qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>();
  const MatrixXd Ri = R.triangularView<Eigen::Upper>().solve(MatrixXd::Identity(k, k));
  const MatrixXd P = qr.colsPermutation();
  out.covariance = var * dsc.cwiseInverse().asDiagonal() * (P * (Ri * Ri.transpose()) * P.transpose()) *
                   dsc.cwiseInverse().asDiagonal();
  out.uncertainty = model_uncertainty(out.layout, out.theta, out.covariance, s.confidence);
  const auto g = out.model.frequency_response(d.omega);
  out.rms_relative_error =
      std::sqrt(((g - d.response).cwiseAbs2().array() / d.response.cwiseAbs2().array()).mean());
  out.status = best.lm.ok() ? OutputErrorStatus::converged : OutputErrorStatus::not_converged;
  out.message = message(best.lm.message, "; ", out.fits, " fit(s) in the zero-count search");
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace flexinv::ident
