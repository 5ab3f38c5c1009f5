// Piazzi & Visioli, "End-point control of a flexible link via optimal dynamic
// inversion": the minimum-time exact inversion of a non-minimum-phase plant.
// The hub-angle-to-tip transfer function of their Table II, a C² transition
// y(t; τ) of 0.1 m, hub limits (15)–(17); τ* by the certified search, then the
// command θ_a fed through the plant by an exact forced response. Exit 0 when
// the tip follows y(t; τ*) and the command keeps the limits.
#include <flexinv/inversion/min_time.hpp>
#include <flexinv/inversion/plant_conversion.hpp>
#include <flexinv/inversion/verify.hpp>
#include <flexinv/lti/transfer_function.hpp>

#include <algorithm>
#include <cstdio>

int main() {
  using namespace flexinv;
  // G(s) = K (s − 9.31)(s + 6.93) / (s² + 2.32 s + 10.2857): a zero at +9.31 (non-minimum phase)
  VectorXd num(3), den(3);
  num << 1, -2.38, -64.5183;
  den << 1, 2.32, 10.2857;
  const double y1 = 0.1, theta_f = 0.083;  // tip move (m) and final hub angle (rad)
  num *= (y1 / theta_f) * den(2) / num(2);  // K such that G(0) = y1 / θ_f
  const auto plant = inversion::to_zpk(lti::TransferFunction<double>::from_coefficients(num, den));

  const int order = 2;                                            // y ∈ C², transition polynomial of degree 5
  const inversion::HubLimits<double> lim{-1e-3, 0.084, 1.0, 2.0};  // θ_p, θ_n (rad), θ̇max (rad/s), θ̈max (rad/s²)
  const auto e = inversion::InverseExpansion<double>::from_plant(plant);
  const auto r = inversion::minimum_time(e, order, y1, lim);
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(order, y1, r.tau_star));
  const auto tr = inversion::truncate(inv, 2e-4, 2e-4);  // preaction from t_s, settled by t_f

  // independent check: θ_a through a state-space realization of G by the exact forced response
  const auto exact = inversion::truncate(inv, 1e-14, 1e-14);
  const auto tip = inversion::simulate_tip(plant, inv, exact, inversion::uniform_grid(exact.preaction_start, exact.t_f + 1.0, 2001));
  const auto acc = inversion::certified_extrema(inv, 2);  // θ̈ over (−∞, ∞)
  const double peak_acc = std::max(acc.max_upper, -acc.min_lower);

  std::printf("tau* = %.6f s (%s active), t_s = %.4f s, t_f = %.4f s, theta_f = %.5f rad\n", r.tau_star,
              r.active_constraint.c_str(), tr.preaction_start, tr.t_f, inv.theta_f());
  std::printf("peak |theta_ddot| <= %.6f rad/s^2 (limit %.1f), tip error %.3g m, minimality %s\n", peak_acc,
              lim.theta_ddot_max, tip.tip_error,
              r.minimality == inversion::Minimality::Certified ? "certified" : "not certified");

  bool ok = r.status == inversion::MinTimeStatus::solved;
  ok = ok && r.minimality == inversion::Minimality::Certified;
  ok = ok && peak_acc <= lim.theta_ddot_max * (1 + 1e-6);  // the active limit is met, not exceeded
  ok = ok && peak_acc >= lim.theta_ddot_max * (1 - 1e-3);  // and it is active: τ* is the minimum
  ok = ok && tr.preaction_start < 0;                                   // non-minimum phase: the hub moves first
  ok = ok && tip.tip_error < 1e-9;                         // the tip follows y(t; τ*)
  if (!ok) std::fprintf(stderr, "01_min_time_inversion: a check failed (%s)\n", r.message.c_str());
  return ok ? 0 : 1;
}
