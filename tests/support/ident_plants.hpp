#pragma once
// Test plants and "measured" records for flexinv::ident. The records come from
// the exact continuous-time response of the true plant to the zero-order-held
// input (lti::ForcedResponder, an exosystem exponential per step) — not from the
// identifier's own simulator (lti::discretize) — plus seeded Gaussian noise.

#include "flexinv/ident/record.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/lti/zeros.hpp"
#include "support/random.hpp"

#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace flexinv::testing {

/// ω_n, ζ → the pole with Im > 0 and its conjugate appended to `v`.
inline void add_mode(std::vector<std::complex<double>>& v, double wn, double zeta) {
  const std::complex<double> p(-zeta * wn, wn * std::sqrt(1 - zeta * zeta));
  v.push_back(p);
  v.push_back(std::conj(p));
}

inline CVector<double> cvec(const std::vector<std::complex<double>>& v) {
  CVector<double> c(Eigen::Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) c(Eigen::Index(i)) = v[i];
  return c;
}

/// A true plant: a MIMO state space (SISO for one input and output) and, per
/// channel, its true zeros (from the realization: the truth, not the identifier).
struct TruePlant {
  std::string name;
  lti::StateSpace<double> ss;
  CVector<double> poles;
  std::vector<CVector<double>> zeros;  // i * inputs + j
};

/// SISO plant from zeros, poles and DC gain.
inline TruePlant siso_plant(std::string name, const std::vector<std::complex<double>>& z,
                            const std::vector<std::complex<double>>& p, double dc) {
  const auto g = inversion::ZpkPlant<double>::with_dc_gain(cvec(z), cvec(p), dc);
  const auto tf = lti::TransferFunction<double>::from_zpk(g.zeros, g.poles, g.gain);
  return {std::move(name), lti::to_state_space(tf), g.poles, {g.zeros}};
}

/// A 2x2 modal plant: modes (ω_k, ζ_k), input and output mode shapes.
inline TruePlant mimo_modal_plant(const std::vector<double>& w, const std::vector<double>& zeta,
                                  const MatrixXd& bphi, const MatrixXd& cphi) {
  const Eigen::Index K = Eigen::Index(w.size()), n = 2 * K;
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, bphi.cols()), C = MatrixXd::Zero(cphi.rows(), n);
  std::vector<std::complex<double>> poles;
  for (Eigen::Index k = 0; k < K; ++k) {
    A(2 * k, 2 * k + 1) = 1;
    A(2 * k + 1, 2 * k) = -w[std::size_t(k)] * w[std::size_t(k)];
    A(2 * k + 1, 2 * k + 1) = -2 * zeta[std::size_t(k)] * w[std::size_t(k)];
    B.row(2 * k + 1) = bphi.row(k);
    C.col(2 * k) = cphi.col(k);
    add_mode(poles, w[std::size_t(k)], zeta[std::size_t(k)]);
  }
  TruePlant t{"mimo_2x2", lti::StateSpace<double>(A, B, C, MatrixXd::Zero(C.rows(), B.cols())),
              cvec(poles), {}};
  for (Eigen::Index i = 0; i < C.rows(); ++i)
    for (Eigen::Index j = 0; j < B.cols(); ++j)
      t.zeros.push_back(lti::invariant_zeros(
          lti::StateSpace<double>(A, B.col(j), C.row(i), MatrixXd::Zero(1, 1))));
  return t;
}

/// Random input levels held for `hold` samples each (seeded), m x N.
inline MatrixXd random_steps(Eigen::Index m, Eigen::Index N, int hold, Rng& rng) {
  std::normal_distribution<double> g(0, 1);
  MatrixXd u(m, N);
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index k = 0; k < N; k += hold) {
      const double v = g(rng);
      for (Eigen::Index q = k; q < std::min<Eigen::Index>(N, k + hold); ++q) u(c, q) = v;
    }
  return u;
}

/// The exact sampled response of the true plant from rest to the zero-order-held input.
inline MatrixXd true_response(const TruePlant& t, const VectorXd& times, const MatrixXd& u) {
  lti::ForcedResponder<double> resp(t.ss);
  const auto pw = lti::PiecewisePolynomial<double>::zero_order_hold(times, u);
  return resp(pw, VectorXd(), times(0), times).y;
}

/// A measured record: true response + Gaussian noise of std noise × RMS(y_i) per output.
inline ident::Record measured_record(const TruePlant& t, Eigen::Index N, double h, double noise,
                                     std::uint64_t seed, int hold = 5) {
  Rng rng(seed);
  const VectorXd times = VectorXd::LinSpaced(N, 0.0, h * double(N - 1));
  const MatrixXd u = random_steps(t.ss.inputs(), N, hold, rng);
  MatrixXd y = true_response(t, times, u);
  std::normal_distribution<double> g(0, 1);
  for (Eigen::Index i = 0; i < y.rows(); ++i) {
    const double rms = y.row(i).norm() / std::sqrt(double(N));
    for (Eigen::Index k = 0; k < N; ++k) y(i, k) += noise * rms * g(rng);
  }
  return ident::make_record(times, u, y, t.name);
}

/// The plants of issue 23's "done when" item 1.
inline TruePlant plant_lightly_damped_nmp() {  // strictly proper, relative degree 3, NMP zero
  std::vector<std::complex<double>> p;
  add_mode(p, 4.0, 0.02);
  add_mode(p, 15.0, 0.01);
  return siso_plant("lightly_damped_nmp", {{20.0, 0.0}}, p, 1.0);
}
inline TruePlant plant_close_modes() {  // strictly proper, relative degree 2, modes 8 % apart
  std::vector<std::complex<double>> p, z;
  add_mode(p, 10.0, 0.015);
  add_mode(p, 10.8, 0.01);
  add_mode(z, 10.4, 0.03);
  return siso_plant("close_modes", z, p, 1.0);
}
inline TruePlant plant_biproper() {  // biproper, NMP real zero, complex zero pair
  std::vector<std::complex<double>> p, z;
  add_mode(p, 6.0, 0.02);
  p.push_back({-3.0, 0.0});
  add_mode(z, 9.0, 0.03);
  z.push_back({12.0, 0.0});
  return siso_plant("biproper_nmp", z, p, 1.0);
}
inline TruePlant plant_mimo() {
  MatrixXd b(2, 2), c(2, 2);
  b << 1.0, 0.5, 0.8, -1.0;
  c << 1.0, 0.7, 0.6, -1.2;
  return mimo_modal_plant({3.0, 11.0}, {0.02, 0.01}, b, c);
}

}  // namespace flexinv::testing
