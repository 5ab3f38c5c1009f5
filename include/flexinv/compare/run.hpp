#pragma once
/// \file compare/run.hpp
/// One problem through every method: designs the shapers and the commands of
/// a scenario, measures each on the design and the true plant (compare/
/// modal_response.hpp), sweeps the true plant's frequency and damping scales,
/// and writes summary.json (the output contract of docs/comparison.md) with
/// the CSVs the plotting script reads.

#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/modal_response.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/compare/sweep.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/shaping/design.hpp"
#include "flexinv/shaping/vibration.hpp"

#include <string>
#include <vector>

namespace flexinv::compare {

/// A designed shaper and its insensitivity on each design mode.
struct ShaperReport {
  shaping::ShaperType type{};
  shaping::DesignResult<double> design;
  std::vector<shaping::Insensitivity<double>> insensitivity;  ///< one per design mode
};

/// One method's command and what the measurements found.
struct MethodReport {
  Command command;
  Measurement on_design;  ///< on the design plant
  Measurement on_true;    ///< on the true plant
  std::vector<double> frequency_residual;  ///< residual vibration at robustness frequency scales
  shaping::Insensitivity<double> frequency_insensitivity;  ///< scales around 1 with residual ≤ tolerance
  std::vector<double> damping_residual;    ///< residual vibration at robustness damping scales
  /// The same frequency sweep on the design plant (the classic insensitivity
  /// of a shaper, for the plant it was designed on).
  std::vector<double> design_frequency_residual;
  shaping::Insensitivity<double> design_frequency_insensitivity;  ///< on the design plant
};

/// The whole comparison (without the sweep).
struct Comparison {
  CompareScenario scenario;
  std::vector<ShaperReport> shapers;
  std::vector<MethodReport> methods;
  std::vector<double> frequency_scales, damping_scales;  ///< the robustness grids
  bool has_inversion = false;
  ExactInversionInfo inversion;  ///< when has_inversion
  bool has_pseudo = false;
  PseudoInfo pseudo;             ///< when has_pseudo
  std::vector<std::string> notes;  ///< methods skipped and why, fallbacks used
  double wall_time_s = 0;
};

/// The width of the frequency-scale band around 1 where the residual of `u` on `base`
/// (every mode's frequency scaled by k) stays under sc.robustness.tolerance: bisected on
/// the measured residual itself (not the sampled curve), as run_comparison reports it.
shaping::Insensitivity<double> frequency_insensitivity(const CompareScenario& sc,
                                                       const inversion::ZpkPlant<double>& base,
                                                       const lti::PiecewisePolynomial<double>& u);

/// Designs, builds and measures every method of the scenario.
Comparison run_comparison(const CompareScenario& sc);

/// The commands of a comparison, in method order (for run_sweep).
std::vector<Command> commands_of(const Comparison& c);

/// summary.json (output contract); `sweep` may be null (no sweep run).
io::Json summary_json(const Comparison& c, const SweepData* sweep, const std::string& app);

/// Writes DIR/summary.json, responses.csv, robustness_frequency.csv,
/// robustness_damping.csv and (with a sweep) sweep_runs.csv, all or none
/// (io::OutputFolder: an error leaves the previous files and no new one).
void write_outputs(const Comparison& c, const SweepData* sweep, const std::string& app, const std::string& dir);
/// The same files under the temporary names of `out` (the caller commits): the
/// app opens the folder before computing, so an unwritable one fails first.
void write_outputs(const Comparison& c, const SweepData* sweep, const std::string& app, io::OutputFolder& out);

}  // namespace flexinv::compare
