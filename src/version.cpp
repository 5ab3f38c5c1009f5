#include "flexinv/version.hpp"

namespace flexinv {
const char* version() noexcept { return FLEXINV_VERSION_STRING; }
}  // namespace flexinv
