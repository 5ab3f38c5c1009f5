#pragma once
/// \file shaping/design.hpp
/// One entry point for every shaper by name, and multi-mode shapers: the
/// convolution of one shaper per design mode (Singer & Seering 1990): since
/// V of a convolution is the product of the factors' V, each mode is
/// cancelled (or held to V_tol) as by its own shaper.

#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/ei.hpp"
#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace flexinv::shaping {

/// The shapers flexinv builds.
enum class ShaperType { ZV, ZVD, ZVDD, MZV, EI, EI2, EI3 };

/// Every shaper type, in the order of the output contract.
inline constexpr std::array<ShaperType, 7> all_shaper_types = {
    ShaperType::ZV, ShaperType::ZVD, ShaperType::ZVDD, ShaperType::EI,
    ShaperType::EI2, ShaperType::EI3, ShaperType::MZV};

/// "zv", "zvd", "zvdd", "mzv", "ei", "ei2", "ei3".
inline const char* name(ShaperType t) {
  switch (t) {
    case ShaperType::ZV: return "zv";
    case ShaperType::ZVD: return "zvd";
    case ShaperType::ZVDD: return "zvdd";
    case ShaperType::MZV: return "mzv";
    case ShaperType::EI: return "ei";
    case ShaperType::EI2: return "ei2";
    case ShaperType::EI3: return "ei3";
  }
  return "?";
}

/// The type named `s`; InvalidArgument listing the names otherwise.
inline ShaperType parse_shaper_type(std::string_view s) {
  for (ShaperType t : all_shaper_types)
    if (s == name(t)) return t;
  throw InvalidArgument(flexinv::detail::message("unknown shaper '", std::string(s),
                                        "'; expected one of zv, zvd, zvdd, ei, ei2, ei3, mzv"));
}

/// Settings of design().
template <class Scalar = double>
struct DesignSettings {
  EiSettings<Scalar> ei{};  ///< the EI family's solver (V_tol = ei.tolerance, default 5 %)
};

/// How design() ended.
enum class DesignStatus {
  solved,    ///< every factor solved its defining conditions
  fallback,  ///< an EI factor has no solution at its damping: K-weighted closed form used (see message)
  failed,    ///< an EI factor did not converge (see message); the shaper is the last iterate
};

/// "solved", "fallback" or "failed".
inline const char* to_string(DesignStatus s) {
  switch (s) {
    case DesignStatus::solved: return "solved";
    case DesignStatus::fallback: return "fallback";
    case DesignStatus::failed: return "failed";
  }
  return "unknown";
}

/// Result of design().
template <class Scalar = double>
struct DesignResult {
  using Status = DesignStatus;
  Status status = Status::solved;
  /// True when status is solved.
  bool ok() const { return status == Status::solved; }
  ImpulseSequence<Scalar> shaper;  ///< the (multi-mode) shaper
  std::vector<ImpulseSequence<Scalar>> factors;  ///< one per design mode
  int iterations = 0;      ///< Newton iterations (EI family)
  Scalar residual = 0;     ///< worst defining-equation residual (EI family; 0 for closed forms)
  double wall_time_s = 0;  ///< wall time
  std::string message;     ///< what failed, if anything
};

/// The single-mode shaper of type t for m.
template <class Scalar>
DesignResult<Scalar> design(ShaperType t, const Mode<Scalar>& m, const DesignSettings<Scalar>& st = {}) {
  DesignResult<Scalar> r;
  switch (t) {
    case ShaperType::ZV: r.shaper = zv(m); break;
    case ShaperType::ZVD: r.shaper = zvd(m); break;
    case ShaperType::ZVDD: r.shaper = zvdd(m); break;
    case ShaperType::MZV: r.shaper = mzv(m); break;
    case ShaperType::EI:
    case ShaperType::EI2:
    case ShaperType::EI3: {
      const int humps = t == ShaperType::EI ? 1 : t == ShaperType::EI2 ? 2 : 3;
      const auto e = ei_shaper(m, humps, st.ei);
      r.shaper = e.shaper;
      r.iterations = e.iterations;
      r.residual = e.residual;
      r.wall_time_s = e.wall_time_s;
      if (e.status != EiStatus::solved) {
        r.status = e.status == EiStatus::fallback ? DesignStatus::fallback
                                                                   : DesignStatus::failed;
        r.message = flexinv::detail::message(name(t), ": ", e.message);
      }
      break;
    }
  }
  r.factors = {r.shaper};
  return r;
}

/// The multi-mode shaper of type t: the convolution of one shaper per mode.
template <class Scalar>
DesignResult<Scalar> design(ShaperType t, const std::vector<Mode<Scalar>>& modes,
                            const DesignSettings<Scalar>& st = {}) {
  flexinv::detail::require(!modes.empty(), "design: no modes given; give at least one (omega, zeta)");
  DesignResult<Scalar> r = design(t, modes.front(), st);
  for (std::size_t i = 1; i < modes.size(); ++i) {
    const auto f = design(t, modes[i], st);
    r.shaper = convolve(r.shaper, f.shaper);
    r.factors.push_back(f.shaper);
    r.iterations += f.iterations;
    r.residual = std::max(r.residual, f.residual);
    r.wall_time_s += f.wall_time_s;
    if (f.status != DesignStatus::solved) {
      if (r.status != DesignStatus::failed) r.status = f.status;
      r.message += (r.message.empty() ? "" : "; ") + f.message;
    }
  }
  return r;
}

}  // namespace flexinv::shaping
