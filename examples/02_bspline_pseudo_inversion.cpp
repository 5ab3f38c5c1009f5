// Jetto, Orsini & Romagnoli, "Constrained optimal end-effector positioning
// using pseudo-inversion and B-splines": the single flexible link of their
// eq. (36) under state feedback with an error integrator, an S-curve tip move
// of 1 m in 0.3 s, and the B-spline reference r(t) that tracks it best while
// the control effort û stays in the box −4 ≤ u ≤ 4 N m (eq. (35)). The result
// is simulated by the exact response of the closed loop. Exit 0 when the
// effort keeps the box and the tip settles at 1 m.
#include <flexinv/inversion/pseudo.hpp>
#include <flexinv/lti/balance.hpp>
#include <flexinv/lti/pole_placement.hpp>
#include <flexinv/lti/realization.hpp>
#include <flexinv/lti/transfer_function.hpp>
#include <flexinv/traj/scurve.hpp>

#include <cmath>
#include <complex>
#include <cstdio>

int main() {
  using namespace flexinv;
  using C = std::complex<double>;
  VectorXd num(5), den(7);  // base torque (N m) to tip displacement (m), eq. (36)
  num << -0.295, 0, 98.736, 0, 3331956.636;
  den << 1, 0, 19015.243, 0, 25179356.808, 0, 0;
  const auto plant = lti::balanced(lti::to_state_space(lti::TransferFunction<double>::from_coefficients(num, den)));
  CVector<double> poles(7);  // the closed-loop poles of section V (plant + integrator)
  poles << C(-573.2), C(-3.435, 60), C(-3.435, -60), C(-3.445, 3.456), C(-3.445, -3.456), C(-0.5858), C(-1);
  const auto loop = lti::servo_design(plant, poles).closed_loop;  // outputs: y and u

  inversion::PseudoSettings<double> s;
  s.control_points = 120;  // ℓ
  s.transient_time = 15;   // t_t (s)
  s.sample_step = 0.01;    // t_s' (s)
  s.u_min = -4;
  s.u_max = 4;
  const traj::SCurve<double> y_d(0.0, 0.3, 0.0, 1.0);  // 0 → 1 m on [0, 0.3] s
  const inversion::PseudoInverter<double> inv(loop, s);
  const auto ca = inv.solve(inversion::Approach::constrained, [&](double t) { return y_d(t); }, 1.0, 0.3);
  const auto ua = inv.solve(inversion::Approach::unconstrained, [&](double t) { return y_d(t); }, 1.0, 0.3);

  // independent check: the exact response of the closed loop to r(t), on a grid 10x finer than t_s'
  const VectorXd t = VectorXd::LinSpaced(15001, 0.0, 15.0);
  const auto sim_ca = inversion::simulate(loop, ca, t), sim_ua = inversion::simulate(loop, ua, t);
  double settle = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k)
    if (std::abs(sim_ca.y(k) - 1.0) > 0.02) settle = t(k);  // 2 % band
  const double u_hat_max = sim_ca.u_hat.cwiseAbs().maxCoeff(), u_max = sim_ca.u.cwiseAbs().maxCoeff();

  std::printf("UA: max |u| = %.1f N m (violates the box)\n", sim_ua.u.cwiseAbs().maxCoeff());
  std::printf("CA: max |u_hat| = %.4f, max |u| = %.4f N m, settles (2 %%) at %.3f s, y(15 s) = %.6f m, %s\n",
              u_hat_max, u_max, settle, sim_ca.y(t.size() - 1), opt::to_string(ca.box.status));

  bool ok = ca.box.status == opt::BoxLsqStatus::optimal;
  ok = ok && u_hat_max <= 4 * (1 + 1e-12);                 // û inside the box (convex hull of its control points)
  ok = ok && u_max <= 4.5;                                 // the actual u only approximately (û ≈ u)
  ok = ok && sim_ua.u.cwiseAbs().maxCoeff() > 10 * 4;      // without the bound the effort is far outside
  ok = ok && settle < 6.0;                                 // section V: settled within 6 s
  ok = ok && std::abs(sim_ca.y(t.size() - 1) - 1.0) < 1e-3;  // and at the target
  if (!ok) std::fprintf(stderr, "02_bspline_pseudo_inversion: a check failed\n");
  return ok ? 0 : 1;
}
