// An outside program using the installed flexinv through its umbrella header:
// header-only parts (lti), compiled parts (the FLEXARM preset, JSON io) and the
// error channel. Exits non-zero if anything it checks is off.
#include <flexinv/flexinv.hpp>

#include <cmath>
#include <cstdio>
#include <string>

int main() {
  using namespace flexinv;
  if (std::string(version()) != FLEXINV_VERSION_STRING) {
    std::fprintf(stderr, "version mismatch: %s\n", version());
    return 1;
  }
  // G(s) = (s - 2) / (s^2 + 3 s + 2): poles -1, -2, zero +2, G(0) = -1.
  const auto g = lti::TransferFunction<double>::from_coefficients((VectorXd(2) << 1, -2).finished(),
                                                                  (VectorXd(3) << 1, 3, 2).finished());
  if (std::abs(g.dc_gain() + 1.0) > 1e-14 || std::abs(g.zeros()[0] - 2.0) > 1e-12) {
    std::fprintf(stderr, "transfer function: wrong G(0) or zero\n");
    return 1;
  }
  const auto ss = lti::to_state_space(g);
  if (ss.states() != 2) {
    std::fprintf(stderr, "realization has %ld states, expected 2\n", static_cast<long>(ss.states()));
    return 1;
  }
  const auto arm = model::flexarm();
  if (arm.dofs() != 4) {
    std::fprintf(stderr, "FLEXARM preset has %d dofs, expected 4\n", arm.dofs());
    return 1;
  }
  try {
    detail::require_finite("x", std::nan(""));
    std::fprintf(stderr, "NaN was accepted\n");
    return 1;
  } catch (const InvalidArgument&) {
  }
  std::printf("flexinv %s consumer: ok\n", version());
  return 0;
}
