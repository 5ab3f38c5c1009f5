#include "flexinv/ident/zpk_model.hpp"

#include "flexinv/error.hpp"
#include "flexinv/lti/discretize.hpp"

#include <algorithm>
#include <cmath>

namespace flexinv::ident {

using flexinv::detail::message;

namespace {

/// Roots split into the members with Im > 0 of conjugate pairs and the real ones.
void split_roots(const CVector<double>& r, std::vector<std::complex<double>>& pairs,
                 std::vector<double>& reals, const char* what) {
  std::vector<std::complex<double>> up, down;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const auto z = r(i);
    const double tol = 1e-10 * std::max(1.0, std::abs(z));
    if (std::abs(z.imag()) <= tol)
      reals.push_back(z.real());
    else if (z.imag() > 0)
      up.push_back(z);
    else
      down.push_back(z);
  }
  flexinv::detail::require(up.size() == down.size(), what, ": ", up.size(), " roots above the real axis but ",
                           down.size(), " below; non-real roots must come in conjugate pairs");
  pairs = up;
}

struct Section {
  double a1 = 0, a0 = 0;  // den s^2 + a1 s + a0 (order 2) or s + a0 (order 1)
  int order = 0;
  VectorXd num;           // ascending, size <= order + 1
};

void poly_mul(VectorXd& p, const VectorXd& q) {
  VectorXd r = VectorXd::Zero(p.size() + q.size() - 1);
  for (Eigen::Index i = 0; i < p.size(); ++i)
    for (Eigen::Index j = 0; j < q.size(); ++j) r(i + j) += p(i) * q(j);
  p = r;
}

}  // namespace

lti::StateSpace<double> zpk_realization(const CVector<double>& zeros, const CVector<double>& poles,
                                        double gain) {
  flexinv::detail::require_finite("zpk_realization: gain", gain);
  flexinv::detail::require(zeros.size() <= poles.size(), "zpk_realization: ", zeros.size(),
                           " zeros but ", poles.size(), " poles; the model must be proper");
  std::vector<std::complex<double>> pp, zp;
  std::vector<double> pr, zr;
  split_roots(poles, pp, pr, "zpk_realization: poles");
  split_roots(zeros, zp, zr, "zpk_realization: zeros");
  std::vector<Section> secs;
  for (const auto& p : pp) secs.push_back({-2 * p.real(), std::norm(p), 2, VectorXd::Ones(1)});
  for (std::size_t k = 0; k + 1 < pr.size(); k += 2)
    secs.push_back({-(pr[k] + pr[k + 1]), pr[k] * pr[k + 1], 2, VectorXd::Ones(1)});
  if (pr.size() % 2) secs.push_back({0, -pr.back(), 1, VectorXd::Ones(1)});
  // Zero pairs into empty second-order sections, then real zeros anywhere with room.
  std::size_t s = 0;
  for (const auto& z : zp) {
    while (secs[s].order != 2 || secs[s].num.size() != 1) ++s;
    VectorXd q(3);
    q << std::norm(z), -2 * z.real(), 1;
    poly_mul(secs[s].num, q);
  }
  for (double z : zr) {
    std::size_t t = 0;
    while (secs[t].num.size() > Eigen::Index(secs[t].order)) ++t;
    VectorXd q(2);
    q << -z, 1;
    poly_mul(secs[t].num, q);
  }
  const Eigen::Index n = poles.size();
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), C = MatrixXd::Zero(1, n),
           D = MatrixXd::Constant(1, 1, gain);
  // Series connection: x_k' = A_k x_k + B_k v_{k-1}, v_k = C_k x_k + D_k v_{k-1}, v_0 = u.
  // Track how the current signal v depends on (x, u): v = Cv x + Dv u.
  MatrixXd Cv = MatrixXd::Zero(1, n);
  double Dv = gain;
  Eigen::Index off = 0;
  for (const auto& sec : secs) {
    const int o = sec.order;
    VectorXd b = VectorXd::Zero(o + 1);
    b.head(sec.num.size()) = sec.num;
    MatrixXd Ak(o, o), Bk = MatrixXd::Zero(o, 1), Ck(1, o);
    const double dk = b(o);
    if (o == 2) {
      Ak << 0, 1, -sec.a0, -sec.a1;
      Bk(1, 0) = 1;
      Ck << b(0) - dk * sec.a0, b(1) - dk * sec.a1;
    } else {
      Ak << -sec.a0;
      Bk(0, 0) = 1;
      Ck << b(0) - dk * sec.a0;
    }
    A.block(off, off, o, o) = Ak;
    A.block(off, 0, o, n) += Bk * Cv;
    B.middleRows(off, o) = Bk * Dv;
    MatrixXd Cn = dk * Cv;
    Cn.block(0, off, 1, o) += Ck;
    Cv = Cn;
    Dv *= dk;
    off += o;
  }
  C = Cv;
  D(0, 0) = Dv;
  return lti::StateSpace<double>(A, B, C, D);
}

inversion::ZpkPlant<double> ZpkModel::channel(Eigen::Index i, Eigen::Index j) const {
  inversion::ZpkPlant<double> p;
  p.zeros = channel_zeros(i, j);
  p.poles = poles;
  p.gain = gains(i, j);
  return p;
}

CVector<double> ZpkModel::frequency_response(const VectorXd& omega, Eigen::Index i,
                                             Eigen::Index j) const {
  const auto p = channel(i, j);
  CVector<double> g(omega.size());
  for (Eigen::Index k = 0; k < omega.size(); ++k) g(k) = p(std::complex<double>(0, omega(k)));
  return g;
}

VectorXd simulate_channel_zoh(const CVector<double>& zeros, const CVector<double>& poles, double gain,
                              const VectorXd& u, double h) {
  const auto ss = zpk_realization(zeros, poles, gain);
  const auto d = lti::discretize(ss, h);
  const Eigen::Index n = ss.states(), N = u.size();
  VectorXd x = VectorXd::Zero(n), xn(n), y(N);
  const VectorXd g = d.Gamma0.col(0), c = ss.C.row(0).transpose();
  const double dd = ss.D(0, 0);
  for (Eigen::Index k = 0; k < N; ++k) {
    y(k) = c.dot(x) + dd * u(k);
    xn.noalias() = d.Phi * x;
    x = xn + g * u(k);
  }
  return y;
}

MatrixXd simulate_zoh(const ZpkModel& model, const MatrixXd& inputs, double h) {
  flexinv::detail::require_size("simulate_zoh: input rows", inputs.rows(), model.inputs,
                                "one row per model input");
  MatrixXd y = MatrixXd::Zero(model.outputs, inputs.cols());
  for (Eigen::Index i = 0; i < model.outputs; ++i)
    for (Eigen::Index j = 0; j < model.inputs; ++j)
      y.row(i) += simulate_channel_zoh(model.channel_zeros(i, j), model.poles, model.gains(i, j),
                                       VectorXd(inputs.row(j).transpose()), h)
                      .transpose();
  return y;
}

ZpkLayout ZpkLayout::of(const ZpkModel& m) {
  ZpkLayout l;
  l.inputs = m.inputs;
  l.outputs = m.outputs;
  std::vector<std::complex<double>> pp;
  std::vector<double> pr;
  split_roots(m.poles, pp, pr, "ZpkLayout: poles");
  l.pole_pairs = int(pp.size());
  l.real_poles = int(pr.size());
  for (const auto& z : m.zeros) {
    std::vector<std::complex<double>> zp;
    std::vector<double> zr;
    split_roots(z, zp, zr, "ZpkLayout: zeros");
    l.zero_pairs.push_back(int(zp.size()));
    l.real_zeros.push_back(int(zr.size()));
  }
  return l;
}

Eigen::Index ZpkLayout::channel_index(std::size_t c) const {
  Eigen::Index k = 2 * pole_pairs + real_poles;
  for (std::size_t q = 0; q < c; ++q) k += 2 * zero_pairs[q] + real_zeros[q] + 1;
  return k;
}

Eigen::Index ZpkLayout::size() const { return channel_index(zero_pairs.size()); }

VectorXd ZpkLayout::pack(const ZpkModel& m) const {
  VectorXd t(size());
  std::vector<std::complex<double>> pp;
  std::vector<double> pr;
  split_roots(m.poles, pp, pr, "ZpkLayout::pack: poles");
  flexinv::detail::require(int(pp.size()) == pole_pairs && int(pr.size()) == real_poles,
                           "ZpkLayout::pack: the model's poles do not fit the layout");
  Eigen::Index k = 0;
  for (const auto& p : pp) {
    t(k++) = p.real();
    t(k++) = p.imag();
  }
  for (double p : pr) t(k++) = p;
  for (std::size_t c = 0; c < m.zeros.size(); ++c) {
    std::vector<std::complex<double>> zp;
    std::vector<double> zr;
    split_roots(m.zeros[c], zp, zr, "ZpkLayout::pack: zeros");
    flexinv::detail::require(int(zp.size()) == zero_pairs[c] && int(zr.size()) == real_zeros[c],
                             "ZpkLayout::pack: channel ", c, "'s zeros do not fit the layout");
    for (const auto& z : zp) {
      t(k++) = z.real();
      t(k++) = z.imag();
    }
    for (double z : zr) t(k++) = z;
    t(k++) = m.gains(Eigen::Index(c) / m.inputs, Eigen::Index(c) % m.inputs);
  }
  return t;
}

ZpkModel ZpkLayout::unpack(const VectorXd& t) const {
  ZpkModel m;
  m.inputs = inputs;
  m.outputs = outputs;
  m.poles.resize(2 * pole_pairs + real_poles);
  Eigen::Index k = 0, q = 0;
  for (int i = 0; i < pole_pairs; ++i, k += 2) {
    const std::complex<double> p(t(k), std::abs(t(k + 1)));
    m.poles(q++) = p;
    m.poles(q++) = std::conj(p);
  }
  for (int i = 0; i < real_poles; ++i) m.poles(q++) = t(k++);
  m.gains.resize(outputs, inputs);
  for (std::size_t c = 0; c < zero_pairs.size(); ++c) {
    CVector<double> z(2 * zero_pairs[c] + real_zeros[c]);
    Eigen::Index w = 0;
    for (int i = 0; i < zero_pairs[c]; ++i, k += 2) {
      const std::complex<double> v(t(k), std::abs(t(k + 1)));
      z(w++) = v;
      z(w++) = std::conj(v);
    }
    for (int i = 0; i < real_zeros[c]; ++i) z(w++) = t(k++);
    m.zeros.push_back(z);
    m.gains(Eigen::Index(c) / inputs, Eigen::Index(c) % inputs) = t(k++);
  }
  return m;
}

}  // namespace flexinv::ident
