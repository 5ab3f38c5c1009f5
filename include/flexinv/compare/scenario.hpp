#pragma once
/// \file compare/scenario.hpp
/// The comparison's scenario file (docs/comparison.md lists every key): one
/// design plant, one true plant, one rest-to-rest tip move, one set of hub
/// limits, the shapers, the inversion settings, the robustness grids and the
/// Monte Carlo distribution. Strict: an unknown key is an error (a typo must
/// not fall back to a default), and a bad value names the file, key and value.

#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/modal_response.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/shaping/design.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace flexinv::compare {

/// A scalar parameter distribution of the sweep.
struct Distribution {
  enum class Type { Fixed, Uniform, Normal };
  Type type = Type::Fixed;
  double a = 1;  ///< Fixed: the value; Uniform: min; Normal: mean
  double b = 1;  ///< Uniform: max; Normal: standard deviation
  double lo = -1e300, hi = 1e300;  ///< Normal only: draws outside [lo, hi] are redrawn
  /// A draw from two independent uniforms u1, u2 ∈ (0, 1) (Box–Muller for Normal).
  double draw(double u1, double u2) const;
};

/// The Monte Carlo sweep: N seeded runs over perturbed true plants.
struct SweepSpec {
  long runs = 0;           ///< N (0: no sweep)
  std::uint64_t seed = 1;  ///< run k draws from splitmix64(seed, k): shards reproduce the single run
  Distribution frequency_scale;  ///< scales every pole and zero of the true plant: G(s/k)
  Distribution damping_scale;    ///< scales ζ of every complex pole pair (ω kept)
};

/// The robustness grids (true plant scaled, every method re-measured).
struct RobustnessSpec {
  double frequency_min = 0.5, frequency_max = 1.5;  ///< frequency scale range; default 0.5…1.5
  int frequency_points = 101;                        ///< default 101
  double damping_min = 0.5, damping_max = 2.0;      ///< damping scale range; default ×0.5…×2
  int damping_points = 31;                           ///< log spaced; default 31
  double tolerance = 0.05;  ///< residual vibration counted as "insensitive"; default 5 %
};

/// A parsed comparison scenario.
struct CompareScenario {
  std::string path;         ///< the file read
  std::string name;         ///< its stem
  std::string description;  ///< free text
  inversion::ZpkPlant<double> design;      ///< the plant the methods are designed on (θ → y)
  inversion::ZpkPlant<double> true_plant;  ///< the plant they are measured on (default: design)
  double y1 = 0;            ///< tip move (m)
  HubLimits limits;         ///< hub limits (15)–(17) (+ jerk)
  double settle_band = 0.02;  ///< settle band relative to the move; default 0.02
  std::vector<shaping::ShaperType> shapers;  ///< default: all seven
  std::vector<shaping::Mode<double>> modes;  ///< design modes; default: the design plant's complex poles
  shaping::DesignSettings<double> shaping{};
  ShapedSettings shaped{};
  bool exact_inversion = true;   ///< run Piazzi & Visioli's method; default true
  ExactInversionSettings inversion{};
  RobustnessSpec robustness{};
  SweepSpec sweep{};
  MeasureSettings measure{};
  /// The hub target θ_f = y1 / G_design(0).
  double theta_f() const { return y1 / design.dc_gain(); }
};

/// Reads and validates `path` (ScenarioError naming the file, key and value).
CompareScenario read_scenario(const std::string& path);

/// Validates an already parsed JSON object; `where` names it in messages.
CompareScenario parse_scenario(const io::Json& j, const std::string& where);

/// The plant from {"zeros", "poles"} or {"num", "den"} and at most one of
/// "gain" | "dc_gain" | "theta_f" (with y1: G(0) = y1/θ_f).
inversion::ZpkPlant<double> parse_plant(const io::Json& j, const std::string& where, double y1);

/// g with every zero and pole scaled by k_f (G(s/k_f)) and the damping ratio
/// of every complex pole pair scaled by k_d (natural frequency kept), DC gain
/// kept. Throws InvalidArgument for k ≤ 0 or a scaled ζ ≥ 1.
inversion::ZpkPlant<double> perturbed(const inversion::ZpkPlant<double>& g, double k_f, double k_d);

}  // namespace flexinv::compare
