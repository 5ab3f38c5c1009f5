#pragma once
// The independent path of the shaping tests: a shaped unit step fed through
// the damped second-order mode ω²/(s² + 2ζωs + ω²) by the lti core's exact
// forced response (matrix exponentials; nothing of shaping/vibration.hpp),
// and the residual vibration amplitude read off the simulated output.

#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/shaping/impulses.hpp"

#include <cmath>
#include <vector>

namespace flexinv::testing {

/// Amplitude of the residual vibration of the mode (ω, ζ) driven by the steps
/// Σ Aᵢ 1(t − tᵢ): the mode's residual after the last step is
/// |γ| e^{−ζω(t − t_N)} cos(ω_d t + φ), so max over one damped period of
/// |y − Σ Aᵢ| e^{ζω(t − t_N)} is |γ| (sampled at `n` points).
inline double simulated_amplitude(const std::vector<double>& times, const std::vector<double>& amps, double omega,
                                  double zeta, int n = 4000) {
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2), D(1, 1);
  A << 0, 1, -omega * omega, -2 * zeta * omega;
  B << 0, 1;
  C << omega * omega, 0;
  D << 0;
  const lti::StateSpace<double> ss(A, B, C, D);
  std::vector<Eigen::VectorXd> co;
  double level = 0;
  for (double a : amps) co.push_back(Eigen::VectorXd::Constant(1, level += a));
  const auto u = lti::PiecewisePolynomial<double>::from_pieces(times, co);
  const double tN = times.back(), Td = 2 * M_PI / (omega * std::sqrt(1 - zeta * zeta));
  const Eigen::VectorXd grid = Eigen::VectorXd::LinSpaced(n, tN, tN + Td);
  const auto r = lti::forced_response(ss, u, Eigen::VectorXd(), times.front(), grid);
  double amp = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    amp = std::max(amp, std::abs(r.y(0, i) - level) * std::exp(zeta * omega * (grid[i] - tN)));
  return amp;
}

/// V measured by simulation: the shaped step's residual amplitude over the
/// unshaped unit step's, per unit of net motion.
inline double simulated_V(const shaping::ImpulseSequence<double>& s, double omega, double zeta) {
  const double shaped = simulated_amplitude(s.times, s.amplitudes, omega, zeta);
  const double plain = simulated_amplitude({0.0}, {1.0}, omega, zeta);
  return shaped / (plain * std::abs(s.gain()));
}

}  // namespace flexinv::testing
