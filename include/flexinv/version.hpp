#pragma once
/// \file version.hpp

#define FLEXINV_VERSION_STRING "0.1.0"

namespace flexinv {
/// The library's version, "major.minor.patch", as compiled.
const char* version() noexcept;
}  // namespace flexinv
