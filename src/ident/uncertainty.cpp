#include "flexinv/ident/uncertainty.hpp"

#include "flexinv/error.hpp"

#include <algorithm>
#include <cmath>

namespace flexinv::ident {

double normal_quantile_two_sided(double confidence) {
  flexinv::detail::require(confidence > 0 && confidence < 1,
                           "confidence must be in (0, 1) (got ", confidence, ")");
  double lo = 0, hi = 40;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (std::erf(mid / std::sqrt(2.0)) < confidence ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

RootEstimate root(double re, double im, const MatrixXd& cov, Eigen::Index k, bool pair, double z) {
  RootEstimate e;
  e.value = {re, pair ? std::abs(im) : 0.0};
  e.real_se = std::sqrt(std::max(cov(k, k), 0.0));
  e.imag_se = pair ? std::sqrt(std::max(cov(k + 1, k + 1), 0.0)) : 0.0;
  e.real_ci = {re - z * e.real_se, re + z * e.real_se};
  e.imag_ci = {e.value.imag() - z * e.imag_se, e.value.imag() + z * e.imag_se};
  return e;
}

}  // namespace

ModelUncertainty model_uncertainty(const ZpkLayout& l, const VectorXd& t, const MatrixXd& cov,
                                   double confidence) {
  flexinv::detail::require_size("model_uncertainty: theta", t.size(), l.size(), "one per parameter");
  flexinv::detail::require<DimensionError>(cov.rows() == t.size() && cov.cols() == t.size(),
                                           "model_uncertainty: cov must be ", t.size(), "x", t.size());
  const double z = normal_quantile_two_sided(confidence);
  ModelUncertainty u;
  u.confidence = confidence;
  for (int q = 0; q < l.pole_pairs; ++q) {
    const Eigen::Index k = l.pole_pair_index(q);
    const double s = t(k), w = std::abs(t(k + 1));
    const double wn = std::hypot(s, w);
    Eigen::Vector2d gw(s / wn, w / wn), gz(-(w * w) / (wn * wn * wn), s * w / (wn * wn * wn));
    if (t(k + 1) < 0) {  // Im = |θ|: flip the sign of its derivative
      gw(1) = -gw(1);
      gz(1) = -gz(1);
    }
    const Eigen::Matrix2d c = cov.block(k, k, 2, 2);
    ModeEstimate m;
    m.pole = {s, w};
    m.frequency_rad_s = wn;
    m.damping_ratio = -s / wn;
    m.frequency_se = std::sqrt(std::max(gw.dot(c * gw), 0.0));
    m.damping_se = std::sqrt(std::max(gz.dot(c * gz), 0.0));
    m.frequency_ci = {wn - z * m.frequency_se, wn + z * m.frequency_se};
    m.damping_ci = {m.damping_ratio - z * m.damping_se, m.damping_ratio + z * m.damping_se};
    u.modes.push_back(m);
  }
  std::sort(u.modes.begin(), u.modes.end(),
            [](const ModeEstimate& a, const ModeEstimate& b) { return a.frequency_rad_s < b.frequency_rad_s; });
  for (int q = 0; q < l.real_poles; ++q) {
    const Eigen::Index k = l.real_pole_index(q);
    u.real_poles.push_back(root(t(k), 0, cov, k, false, z));
  }
  auto by_mag = [](const RootEstimate& a, const RootEstimate& b) { return std::abs(a.value) < std::abs(b.value); };
  std::sort(u.real_poles.begin(), u.real_poles.end(), by_mag);
  for (std::size_t c = 0; c < l.zero_pairs.size(); ++c) {
    Eigen::Index k = l.channel_index(c);
    std::vector<RootEstimate> zs;
    for (int q = 0; q < l.zero_pairs[c]; ++q, k += 2) zs.push_back(root(t(k), t(k + 1), cov, k, true, z));
    for (int q = 0; q < l.real_zeros[c]; ++q, ++k) zs.push_back(root(t(k), 0, cov, k, false, z));
    std::sort(zs.begin(), zs.end(), by_mag);
    u.zeros.push_back(zs);
    u.gains.push_back(root(t(k), 0, cov, k, false, z));
  }
  return u;
}

}  // namespace flexinv::ident
