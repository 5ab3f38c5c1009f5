// Compile-time probe (scripts/compile_time): a consumer of flexinv.hpp that uses
// one method, the minimum-time inversion (Piazzi & Visioli), and checks its
// tip through the exact LTI simulation.
#include <flexinv/flexinv.hpp>

#include <cstdio>

int main() {
  using namespace flexinv;
  // A non-minimum-phase plant: zeros +-6, poles -1, -2 +- 10i.
  inversion::ZpkPlant<double> g;
  g.zeros = (VectorXcd(2) << 6.0, -6.0).finished();
  g.poles = (VectorXcd(3) << -1.0, std::complex<double>(-2, 10), std::complex<double>(-2, -10)).finished();
  g = inversion::ZpkPlant<double>::with_dc_gain(g.zeros, g.poles, 1.0);
  inversion::HubLimits<double> lim;
  lim.theta_min = -10.0;
  lim.theta_max = 10.0;
  lim.theta_dot_max = 2.0;
  lim.theta_ddot_max = 10.0;
  const auto e = inversion::InverseExpansion<double>::from_plant(g);
  const auto r = inversion::minimum_time(e, 3, 1.0, lim);
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(3, 1.0, r.tau_star));
  const auto tr = inversion::truncate(inv, 1e-6, 1e-6);
  const auto check = inversion::simulate_tip(g, inv, tr, inversion::uniform_grid(tr.preaction_start, tr.t_f + 1.0, 2001));
  std::printf("tau* %.6f s, tip error %.2e m\n", r.tau_star, check.tip_error);
  return check.tip_error < 1e-3 ? 0 : 1;
}
