// Compile-time probe (scripts/compile_time): a consumer of flexinv.hpp that uses
// one method, the B-spline pseudo-inversion with a box bound (Jetto, Orsini &
// Romagnoli), and simulates the closed loop.
#include <flexinv/flexinv.hpp>

#include <cstdio>

int main() {
  using namespace flexinv;
  const auto plant = lti::to_state_space(lti::TransferFunction<double>::from_coefficients(
      (VectorXd(1) << 4.0).finished(), (VectorXd(3) << 1.0, 0.4, 4.0).finished()));
  const auto servo = lti::servo_design(plant, (VectorXcd(3) << -2.0, -2.5, -3.0).finished());
  inversion::PseudoSettings<double> s;
  s.control_points = 20;
  s.transient_time = 4.0;
  s.sample_step = 0.02;
  s.u_min = -2.0;
  s.u_max = 2.0;
  const inversion::PseudoInverter<double> inv(servo.closed_loop, s);
  const traj::SCurve<double> y(0.0, 2.0, 0.0, 1.0);
  const auto sol = inv.solve(inversion::Approach::constrained, [&](double t) { return y(t); }, 1.0, 2.0);
  const VectorXd grid = VectorXd::LinSpaced(401, 0.0, 4.0);
  const auto tr = inversion::simulate(servo.closed_loop, sol, grid);
  std::printf("cost %.3e\n", sol.cost);
  return tr.y.size() > 0 ? 0 : 1;
}
