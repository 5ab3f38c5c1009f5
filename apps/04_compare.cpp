// flexinv-compare SCENARIO [--out DIR] [--shard i/N] [--merge DIR...]
//
// One plant, one rest-to-rest tip move, one set of hub limits, run through
// every method that applies (unshaped, the input shapers on the rigid
// time-optimal profile, Piazzi & Visioli's minimum-time exact inversion, and
// for a closed loop with an input bound Jetto, Orsini & Romagnoli's
// constrained pseudo-inversion) and
// measured the same way on the true plant; robustness curves and a seeded
// Monte Carlo sweep. --shard i/N runs the runs k with k mod N = i (0 <= i < N);
// --merge joins the shards' output folders exactly. Writes DIR/summary.json
// and CSVs (docs/comparison.md); plots: python scripts/plot.py DIR.

#include "flexinv/compare/arm.hpp"
#include "flexinv/compare/run.hpp"
#include "flexinv/compare/schema.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"

#include "progress_line.hpp"
#include "scenario_main.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

using namespace flexinv;

namespace {

const char* kApp = compare::kCompareApp;

// The nonlinear arm (an "arm" block): the same outputs, per-joint peaks.
template <class Merge>
int run_arm(const compare::CompareScenario& sc, io::OutputFolder& folder, int shard, int shards, Merge* merged) {
  const std::string& out = folder.dir();
  const compare::ArmComparison c = compare::run_arm_comparison(sc);
  compare::SweepData sweep;
  const bool has_sweep = merged || sc.sweep.runs > 0;
  if (merged)
    sweep = (*merged)();
  else if (has_sweep)
    sweep = compare::run_arm_sweep(c, shard, shards, flexinv::apps::progress_line(kApp));
  compare::write_arm_outputs(c, has_sweep ? &sweep : nullptr, kApp, folder);
  folder.commit();
  std::printf("%s: %s (true arm; settle band %.3g of each tip's move; %ld CVODE runs, %.2f s)\n", kApp, sc.name.c_str(),
              sc.settle_band, c.simulations, c.wall_time_s);
  std::printf("  %-12s %9s %10s %11s %11s %9s %20s %20s %8s\n", "method", "start [s]", "settle [s]", "resid true",
              "resid dsgn", "insens.", "|v| [rad/s]", "|tau| [N m]", "limits");
  for (const auto& m : c.methods) {
    const auto& cm = m.command;
    const auto& pt = m.on_true.peak_torque;
    std::printf("  %-12s %9.4f %10.4f %11.3e %11.3e %9.3f %9.4f %10.4f %9.4f %10.4f %8s\n", cm.name.c_str(),
                m.on_true.move_start, m.on_true.settle_time, m.on_true.residual_vibration,
                m.on_design.residual_vibration, m.frequency_insensitivity.width(), cm.peak_velocity[0],
                cm.peak_velocity[1], pt[0], pt[1],
                cm.reference_within_limits && m.on_true.torque_within_bound ? "ok" : "VIOLATED");
  }
  for (const auto& n : c.notes) std::printf("  note: %s\n", n.c_str());
  if (has_sweep)
    std::printf("  sweep: %ld of %ld runs (shard %d/%d), %.2f s\n", long(sweep.runs.size()), sweep.total_runs,
                sweep.shard, sweep.shards, sweep.wall_time_s);
  std::printf("  wrote %s/summary.json, responses.csv, robustness_*.csv%s\n", out.c_str(),
              has_sweep ? ", sweep_runs.csv" : "");
  return 0;
}

int run(const std::string& path, std::string out, const std::string& shard_arg, const std::vector<std::string>& merge) {
  const compare::CompareScenario sc = compare::read_scenario(path);
  if (out.empty()) out = "out/" + sc.name;
  int shard = 0, shards = 1;
  if (!shard_arg.empty()) {
    const auto slash = shard_arg.find('/');
    std::size_t a = 0, b = 0;
    try {
      if (slash == std::string::npos) throw std::invalid_argument("");
      shard = std::stoi(shard_arg.substr(0, slash), &a);
      shards = std::stoi(shard_arg.substr(slash + 1), &b);
    } catch (const std::exception&) {
      a = 0;
    }
    if (a != slash || b != shard_arg.size() - slash - 1 || shards < 1 || shard < 0 || shard >= shards)
      throw InvalidArgument("--shard must be i/N with 0 <= i < N (got '" + shard_arg + "')");
    if (sc.sweep.runs == 0) throw InvalidArgument("--shard given but " + path + " has no sweep (sweep.runs = 0)");
  }
  io::OutputFolder folder(out);  // created and probed before any work: an unwritable one fails first
  compare::SweepData sweep;
  bool has_sweep = false;
  auto merged = [&] {
    std::vector<compare::SweepData> parts;
    for (const auto& dir : merge) {
      const io::Json s = io::read_json(dir + "/summary.json");
      const io::Json& sw = io::get<io::Json>(s, "sweep", dir + "/summary.json");
      const std::string sh = io::get<std::string>(sw, "shard", dir + "/summary.json: sweep");
      const int i = std::stoi(sh.substr(0, sh.find('/'))), n = std::stoi(sh.substr(sh.find('/') + 1));
      parts.push_back(compare::read_sweep_csv(dir + "/sweep_runs.csv", sw.at("seed").get<std::uint64_t>(),
                                              sw.at("runs").get<long>(), i, n));
    }
    compare::SweepData m = compare::merge_sweeps(parts);
    if (m.seed != sc.sweep.seed || m.total_runs != sc.sweep.runs)
      throw InvalidArgument(detail::message("--merge: the shards have seed ", m.seed, " and ", m.total_runs,
                                            " runs, ", path, " has seed ", sc.sweep.seed, " and ", sc.sweep.runs));
    return m;
  };
  if (sc.arm.enabled) return run_arm(sc, folder, shard, shards, merge.empty() ? nullptr : &merged);
  const compare::Comparison c = compare::run_comparison(sc);
  if (!merge.empty()) {
    sweep = merged();
    has_sweep = true;
  } else if (sc.sweep.runs > 0) {
    sweep = compare::run_sweep(sc, compare::commands_of(c), shard, shards, flexinv::apps::progress_line(kApp));
    has_sweep = true;
  }
  compare::write_outputs(c, has_sweep ? &sweep : nullptr, kApp, folder);
  folder.commit();

  std::printf("%s: %s (true plant; settle band %.3g of the move)\n", kApp, sc.name.c_str(), sc.settle_band);
  const auto& un = sc.units;
  const std::string v_unit = "[" + un.command + "/s]", a_unit = "[" + un.command + "/s2]", u_unit = "[" + un.input + "]";
  std::printf("  %-16s %10s %10s %12s %12s %11s %12s %10s %7s\n", "method", "start [s]", "settle [s]",
              "resid true", "resid dsgn", ("|v| " + v_unit).c_str(), ("|a| " + a_unit).c_str(),
              ("|u| " + u_unit).c_str(), "limits");
  std::printf("  %-16s %10s %10s %12s %12s %11s %12s %10s %7s\n", "", "", "", "[1]", "[1]", "", "", "", "");
  for (const auto& m : c.methods) {
    const auto& pk = m.command.peaks;
    const double uin = std::isnan(m.command.input_peak) ? std::max(pk.max_input, -pk.min_input) : m.command.input_peak;
    std::printf("  %-16s %10.4f %10.4f %12.3e %12.3e %11.4f %12.4f %10.4f %7s\n", m.command.name.c_str(),
                m.on_true.move_start, m.on_true.settle_time, m.on_true.residual_vibration,
                m.on_design.residual_vibration, pk.velocity, pk.acceleration, uin,
                m.command.limits_respected ? "ok" : "VIOLATED");
  }
  for (const auto& n : c.notes) std::printf("  note: %s\n", n.c_str());
  if (has_sweep && !merge.empty())
    std::printf("  sweep: %ld of %ld runs merged from %zu shard folders\n", long(sweep.runs.size()), sweep.total_runs,
                merge.size());
  else if (has_sweep)
    std::printf("  sweep: %ld of %ld runs (shard %d/%d), %.2f s\n", long(sweep.runs.size()), sweep.total_runs,
                sweep.shard, sweep.shards, sweep.wall_time_s);
  std::printf("  wrote %s/summary.json, responses.csv, robustness_*.csv%s\n", out.c_str(),
              has_sweep ? ", sweep_runs.csv" : "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string shard;
  std::vector<std::string> merge;
  return flexinv::apps::scenario_main(
      argc, argv, kApp, "One problem through every method: input shaping vs exact inversion, robustness and sweeps",
      "scenarios/compare-piazzi-visioli.json", compare::scenario_schema(),
      [](const std::string& f) { (void)compare::read_scenario(f); },
      [&](const std::string& f, const std::string& out) { return run(f, out, shard, merge); },
      [&](CLI::App& app) {
        auto* s = app.add_option("--shard", shard, "run only the sweep runs k with k mod N = i (i/N, 0 <= i < N)");
        auto* m = app.add_option("--merge", merge, "output folders of the shards to merge (instead of running the sweep)");
        s->excludes(m);
      });
}
