// Input shaping, the baseline users know: the rigid time-optimal hub move of
// 0.083 rad under the Piazzi & Visioli section IV limits, unshaped and
// convolved with a ZVD shaper designed on the plant's mode, measured on the
// plant (exact modal response) against the minimum-time exact inversion.
// Exit 0 when ZVD removes the residual vibration that the rigid move leaves.
#include <flexinv/compare/commands.hpp>
#include <flexinv/compare/modal_response.hpp>
#include <flexinv/inversion/plant_conversion.hpp>
#include <flexinv/shaping/closed_form.hpp>

#include <cstdio>

int main() {
  using namespace flexinv;
  VectorXd num(3), den(3);  // G(s) = K (s − 9.31)(s + 6.93) / (s² + 2.32 s + 10.2857), hub angle to tip (m)
  num << 1, -2.38, -64.5183;
  den << 1, 2.32, 10.2857;
  const double y1 = 0.1, theta_f = 0.083;
  num *= (y1 / theta_f) * den(2) / num(2);
  const auto plant = inversion::to_zpk(lti::TransferFunction<double>::from_coefficients(num, den));
  const compare::HubLimits lim{-1e-3, 0.084, 1.0, 2.0};
  const auto mode = shaping::Mode<double>::from_pole(plant.poles[0].imag() > 0 ? plant.poles[0] : plant.poles[1]);

  const compare::ModalPlant g(plant);
  const auto rigid = compare::rigid_command(theta_f, lim);
  const auto zvd = compare::shaped_command("zvd", shaping::zvd(mode), theta_f, lim);
  const auto exact = compare::exact_inversion_command(plant, y1, lim, {});
  std::printf("mode: %.4f rad/s, zeta %.4f\n", mode.omega, mode.zeta);
  bool ok = true;
  for (const auto* c : {&rigid, &zvd, &exact}) {
    const auto m = compare::measure(g, c->u, y1);
    std::printf("%-16s settles in %.4f s, residual vibration %.2e of the move, limits %s\n", c->name.c_str(),
                m.settle_time, m.residual_vibration, c->limits_respected ? "kept" : "VIOLATED");
    ok = ok && c->limits_respected;
    if (c == &rigid) ok = ok && m.residual_vibration > 1e-2;  // the rigid move rings
    if (c == &zvd) ok = ok && m.residual_vibration < 1e-9;    // ZVD on the exact mode does not
  }
  if (!ok) std::fprintf(stderr, "04_input_shaping: a check failed\n");
  return ok ? 0 : 1;
}
