// The Monte Carlo sweep: two (and three) shards merged give exactly the runs
// and percentiles of one run with the same seed; the CSV round trip is exact;
// percentiles against a hand-computed planted sample; merge refuses
// incomplete or inconsistent shard sets.
#include <catch2/catch.hpp>

#include "flexinv/compare/run.hpp"
#include "flexinv/compare/sweep.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::compare;

namespace {

CompareScenario small_scenario(long runs) {
  CompareScenario sc = read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-piazzi-visioli.json");
  sc.sweep.runs = runs;
  sc.sweep.seed = 777;
  return sc;
}

std::vector<Command> few_commands(const CompareScenario& sc) {
  const double thf = sc.theta_f();
  std::vector<Command> c{rigid_command(thf, sc.limits)};
  c.push_back(shaped_command("zvd", shaping::zvd(sc.modes[0]), thf, sc.limits));
  return c;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

TEST_CASE("shards merged equal the single run bit for bit") {
  const auto sc = small_scenario(23);
  const auto cmds = few_commands(sc);
  const SweepData one = run_sweep(sc, cmds);
  REQUIRE(one.runs.size() == 23);
  for (int shards : {2, 3}) {
    std::vector<SweepData> parts;
    for (int i = 0; i < shards; ++i) parts.push_back(run_sweep(sc, cmds, i, shards));
    const SweepData m = merge_sweeps(parts);
    REQUIRE(m.runs.size() == one.runs.size());
    for (std::size_t k = 0; k < m.runs.size(); ++k) {
      CAPTURE(shards, k);
      REQUIRE(m.runs[k].run == one.runs[k].run);
      REQUIRE(m.runs[k].frequency_scale == one.runs[k].frequency_scale);
      for (std::size_t j = 0; j < cmds.size(); ++j) {
        REQUIRE(same(m.runs[k].settle_time[j], one.runs[k].settle_time[j]));
        REQUIRE(same(m.runs[k].residual_vibration[j], one.runs[k].residual_vibration[j]));
      }
    }
    for (std::size_t j = 0; j < cmds.size(); ++j) {
      std::vector<double> a, b;
      for (std::size_t k = 0; k < m.runs.size(); ++k) {
        a.push_back(m.runs[k].settle_time[j]);
        b.push_back(one.runs[k].settle_time[j]);
      }
      const auto pa = percentiles(a), pb = percentiles(b);
      CHECK(pa.p50 == pb.p50);
      CHECK(pa.p95 == pb.p95);
      CHECK(pa.max == pb.max);
    }
  }
  // the parameters are drawn, not constant, and inside their distribution
  CHECK(one.runs[0].frequency_scale != one.runs[1].frequency_scale);
  for (const auto& r : one.runs) {
    CHECK(r.frequency_scale >= 0.8);
    CHECK(r.frequency_scale <= 1.2);
    CHECK(r.damping_scale >= 0.5);
    CHECK(r.damping_scale <= 2.0);
  }
}

TEST_CASE("sweep CSV round trip is exact (through the app's files)") {
  const auto sc = small_scenario(7);
  const auto d = run_sweep(sc, few_commands(sc), 1, 2);
  const auto dir = std::filesystem::temp_directory_path() / "flexinv_test_sweep_csv";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "sweep_runs.csv").string();
  write_sweep_csv(path, d);
  const auto r = read_sweep_csv(path, d.seed, d.total_runs, 1, 2);
  REQUIRE(r.methods == d.methods);
  REQUIRE(r.runs.size() == d.runs.size());
  for (std::size_t k = 0; k < r.runs.size(); ++k) {
    CHECK(r.runs[k].run == d.runs[k].run);
    CHECK(r.runs[k].damping_scale == d.runs[k].damping_scale);
    for (std::size_t j = 0; j < d.methods.size(); ++j) CHECK(same(r.runs[k].residual_vibration[j], d.runs[k].residual_vibration[j]));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("percentiles: linear interpolation between order statistics, NaN left out, inf last") {
  // sorted 1..11: p50 = 6, p95 at position 9.5 → 10.5, max 11
  std::vector<double> v{11, 3, 1, 7, 5, 9, 2, 4, 6, 8, 10, std::numeric_limits<double>::quiet_NaN()};
  const auto p = percentiles(v);
  CHECK(p.p50 == 6);
  CHECK(p.p95 == 10.5);
  CHECK(p.max == 11);
  CHECK(p.failed == 1);
  v.back() = std::numeric_limits<double>::infinity();
  const auto q = percentiles(v);
  CHECK(std::isinf(q.max));
  CHECK(std::isinf(q.p95));  // between 11 and inf
  CHECK(q.infinite == 1);
}

TEST_CASE("merge refuses missing, duplicated or foreign shards") {
  const auto sc = small_scenario(6);
  const auto cmds = few_commands(sc);
  const auto a = run_sweep(sc, cmds, 0, 2), b = run_sweep(sc, cmds, 1, 2);
  CHECK_THROWS_WITH(merge_sweeps({a}), Catch::Contains("run 1 is missing"));
  CHECK_THROWS_WITH(merge_sweeps({a, b, a}), Catch::Contains("appears in two shards"));
  auto c = b;
  c.seed = 1;
  CHECK_THROWS_WITH(merge_sweeps({a, c}), Catch::Contains("seed"));
  CHECK_THROWS_WITH(run_sweep(sc, cmds, 2, 2), Catch::Contains("shard"));
}

TEST_CASE("sweep progress callback: one call per run of the shard, runs unchanged") {
  const auto sc = small_scenario(9);
  const auto cmds = few_commands(sc);
  const SweepData plain = run_sweep(sc, cmds, 1, 2);
  std::vector<Progress> seen;
  const SweepData d = run_sweep(sc, cmds, 1, 2, [&](const Progress& p) { seen.push_back(p); });
  REQUIRE(d.runs.size() == plain.runs.size());
  REQUIRE(seen.size() == d.runs.size());  // runs 1, 3, 5, 7
  for (std::size_t k = 0; k < d.runs.size(); ++k) {
    CHECK(d.runs[k].run == plain.runs[k].run);
    for (std::size_t j = 0; j < cmds.size(); ++j) {
      CHECK(same(d.runs[k].settle_time[j], plain.runs[k].settle_time[j]));
      CHECK(same(d.runs[k].residual_vibration[j], plain.runs[k].residual_vibration[j]));
    }
    CHECK(std::string(seen[k].stage) == "sweep");
    CHECK(seen[k].iteration == static_cast<long>(k + 1));
    CHECK(seen[k].total == 4);
    CHECK(seen[k].figure == static_cast<double>(d.runs[k].run));
  }
}
