/// \file src/model/single_link.cpp
/// The single-link model of Piazzi & Visioli, eqs. (4)–(6), compiled once (its
/// eigen-solvers and LDLT solves cost every consumer of model/single_link.hpp
/// seconds of compile time when inline; docs/build.md).

#include "flexinv/model/single_link.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <complex>
#include <utility>

namespace flexinv::model {

void SingleLinkParameters::validate() const {
  flexinv::detail::require_positive("single link length h (m)", length);
  flexinv::detail::require_positive("single link linear density gamma (kg/m)", linear_density);
  flexinv::detail::require_positive("single link flexural rigidity EI (N m^2)", flexural_rigidity);
  flexinv::detail::require_finite("single link payload mass M_p (kg)", payload_mass);
  flexinv::detail::require(payload_mass >= 0, "single link payload mass M_p (kg) must be >= 0 (got ",
                  payload_mass, ")");
  flexinv::detail::require(modes >= 1 && modes <= 1000, "single link modes n must be in [1, 1000] (got ", modes,
                  "); eq. (4) needs at least one flexible mode, and a few describe the arm");
  auto check = [&](const VectorXd& v, const char* name) {
    if (v.size() == 0) return;
    flexinv::detail::require_size(name, v.size(), modes, "give one value per mode or none");
    flexinv::detail::require_all_finite(name, v);
    for (Eigen::Index i = 0; i < v.size(); ++i)
      flexinv::detail::require(v(i) >= 0, name, " must be >= 0 (entry ", i, " is ", v(i), ")");
  };
  check(damping, "single link damping c_i");
  check(damping_ratios, "single link damping_ratios zeta_i");
}

SingleLink::SingleLink(SingleLinkParameters p)
    : p_(std::move(p)),
      beam_((p_.validate(), BeamModes::clamped_free(p_.length, p_.linear_density, p_.flexural_rigidity, p_.modes))) {
  const int n = p_.modes;
  const double g = p_.linear_density, Mp = p_.payload_mass, h = p_.length;
  phi_h_ = beam_.tip_values();
  M_ = g * MatrixXd::Identity(n, n) + Mp * phi_h_ * phi_h_.transpose();
  c_.resize(n);
  m_.resize(n);
  MatrixXd k1 = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    const double w = beam_.frequency(i);
    k1(i, i) = g * w * w;
    if (p_.damping.size() == n) c_(i) = p_.damping(i);
    else if (p_.damping_ratios.size() == n) c_(i) = 2 * p_.damping_ratios(i) * g * w;
    else c_(i) = 0;
    m_(i) = g * beam_.integral_x_phi(i) + Mp * h * phi_h_(i);
  }
  K1_ = std::move(k1);
}

VectorXd SingleLink::acceleration(const VectorXd& q, const VectorXd& qdot, double theta_dot,
                                  double theta_ddot) const {
  flexinv::detail::require_size("SingleLink::acceleration: q", q.size(), modes());
  flexinv::detail::require_size("SingleLink::acceleration: qdot", qdot.size(), modes());
  const VectorXd rhs = theta_dot * theta_dot * (M_ * q) - m_ * theta_ddot - c_.cwiseProduct(qdot) -
                       K1_ * q;
  return M_.ldlt().solve(rhs);
}

lti::StateSpace<double> SingleLink::state_space() const {
  const int n = modes();
  const auto ldlt = M_.ldlt();
  const MatrixXd MiC = ldlt.solve(MatrixXd(c_.asDiagonal()));
  const MatrixXd MiK = ldlt.solve(K1_);
  const VectorXd Mim = ldlt.solve(m_);
  MatrixXd A = MatrixXd::Zero(2 * n, 2 * n);
  A.topLeftCorner(n, n) = -MiC;
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -MiK;
  MatrixXd b(2 * n, 1);
  b.topRows(n) = MiC * Mim;
  b.bottomRows(n) = MiK * Mim;
  MatrixXd c = MatrixXd::Zero(1, 2 * n);
  c.leftCols(n) = phi_h_.transpose();
  MatrixXd d(1, 1);
  d(0, 0) = feedthrough();
  return lti::StateSpace<double>(std::move(A), std::move(b), std::move(c), std::move(d));
}

double SingleLink::feedthrough() const { return p_.length - phi_h_.dot(M_.ldlt().solve(m_)); }

VectorXd SingleLink::state(const VectorXd& dq, const VectorXd& dqdot, double dtheta, double dtheta_dot) const {
  flexinv::detail::require_size("SingleLink::state: dq", dq.size(), modes());
  flexinv::detail::require_size("SingleLink::state: dqdot", dqdot.size(), modes());
  const auto ldlt = M_.ldlt();
  const VectorXd Mim = ldlt.solve(m_);
  VectorXd v(2 * modes());
  v.head(modes()) = dq + Mim * dtheta;
  v.tail(modes()) = dqdot + Mim * dtheta_dot + ldlt.solve(VectorXd(c_.cwiseProduct(dq)));
  return v;
}

std::complex<double> SingleLink::frequency_response(std::complex<double> s) const {
  const CMatrix<double> P = M_.cast<std::complex<double>>() * (s * s) +
                            MatrixXd(c_.asDiagonal()).cast<std::complex<double>>() * s +
                            K1_.cast<std::complex<double>>();
  const CVector<double> x = P.partialPivLu().solve(m_.cast<std::complex<double>>());
  return p_.length - s * s * (phi_h_.cast<std::complex<double>>().dot(x));
}

lti::TransferFunction<double> SingleLink::transfer_function() const {
  return lti::TransferFunction<double>::from_zpk(zeros(), poles(), feedthrough());
}

CVector<double> SingleLink::poles() const { return sorted(Eigen::EigenSolver<MatrixXd>(state_space().A).eigenvalues()); }

CVector<double> SingleLink::zeros() const {
  const auto ss = state_space();
  const double d = ss.D(0, 0);
  flexinv::detail::require<NotApplicable>(std::abs(d) > 1e-12 * p_.length,
                                 "SingleLink::zeros: feedthrough d = ", d,
                                 " vanishes, G(s) is not biproper for these parameters");
  const MatrixXd Az = ss.A - ss.B * ss.C / d;
  return sorted(Eigen::EigenSolver<MatrixXd>(Az).eigenvalues());
}

CVector<double> SingleLink::sorted(CVector<double> v) {
  std::sort(v.data(), v.data() + v.size(), [](const auto& a, const auto& b) {
    return a.imag() != b.imag() ? a.imag() < b.imag() : a.real() < b.real();
  });
  return v;
}

}  // namespace flexinv::model
