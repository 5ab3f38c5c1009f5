#pragma once
/// \file compare/sweep.hpp
/// The Monte Carlo sweep over perturbed true plants: run k draws its
/// parameters from a counter-based generator (splitmix64 of the seed and k),
/// so a shard i/N (runs k ≡ i mod N) computes exactly the values the single
/// run computes for those k; merge_sweeps() joins shards run by run and the
/// percentiles of the merged set equal those of the single run bit for bit.

#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/progress.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace flexinv::compare {

/// One run of the sweep.
struct SweepRun {
  long run = 0;                     ///< index k in 0 … N − 1
  double frequency_scale = 1;       ///< drawn k_f
  double damping_scale = 1;         ///< drawn k_d
  std::vector<double> settle_time;  ///< per method (s); +inf: not settled; NaN: the run failed
  std::vector<double> residual_vibration;  ///< per method, relative to the move; NaN: failed
};

/// The runs of a sweep or of one shard.
struct SweepData {
  std::uint64_t seed = 1;
  long total_runs = 0;              ///< N of the whole sweep
  int shard = 0, shards = 1;        ///< this part: runs k with k mod shards == shard
  std::vector<std::string> methods;  ///< method names, the column order of the per-run vectors
  std::vector<SweepRun> runs;       ///< sorted by run index
  double wall_time_s = 0;           ///< time spent computing these runs
};

/// (k_f, k_d) of run k: a pure function of (seed, k).
std::pair<double, double> sweep_parameters(const SweepSpec& spec, long run);

/// Runs the shard `shard` of `shards` of the scenario's sweep with the given
/// commands (measured on the perturbed true plant). Throws InvalidArgument for
/// a bad shard or runs = 0. `progress` (when set) is called after every run
/// (stage "sweep", iteration = runs done in this shard, total = the shard's runs,
/// figure = the run index k).
SweepData run_sweep(const CompareScenario& sc, const std::vector<Command>& commands, int shard = 0,
                    int shards = 1, const ProgressCallback& progress = {});

/// Joins shards of one sweep; throws InvalidArgument when seeds, totals or
/// methods differ, a run appears twice, or runs are missing (names the first).
SweepData merge_sweeps(const std::vector<SweepData>& parts);

/// p50, p95 (linear interpolation between order statistics, as numpy's
/// default) and max of a sample, NaN entries (failed runs) left out; +inf
/// entries (not settled) sort last.
struct Percentiles {
  double p50 = 0, p95 = 0, max = 0;
  long count = 0;      ///< entries used
  long failed = 0;     ///< NaN entries left out
  long infinite = 0;   ///< +inf entries (not settled within the horizon)
};
/// See Percentiles.
Percentiles percentiles(std::vector<double> values);

/// The summary.json "sweep" block of the output contract: runs, seed, shard,
/// the scenario's distributions and, per method, the p50 / p95 / max of the
/// settle time and residual vibration (inf as "inf", NaN as null).
io::Json sweep_summary_json(const SweepData& sweep, const SweepSpec& spec);

/// Writes the runs as CSV (17 significant digits: read back exactly).
void write_sweep_csv(const std::string& path, const SweepData& d);
/// Reads a CSV written by write_sweep_csv; seed, totals and shard come from the caller.
SweepData read_sweep_csv(const std::string& path, std::uint64_t seed, long total_runs, int shard, int shards);

}  // namespace flexinv::compare
