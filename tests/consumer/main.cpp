// Uses the installed flexinv through its umbrella header; exits non-zero if
// anything it checks is off.
#include <flexinv/flexinv.hpp>

#include <cmath>
#include <cstdio>

int main() {
  if (std::string(flexinv::version()) != FLEXINV_VERSION_STRING) {
    std::fprintf(stderr, "version mismatch: %s\n", flexinv::version());
    return 1;
  }
  try {
    flexinv::detail::require_finite("x", std::nan(""));
    std::fprintf(stderr, "NaN was accepted\n");
    return 1;
  } catch (const flexinv::InvalidArgument&) {
  }
  return 0;
}
