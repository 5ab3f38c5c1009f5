// Seeded, shardable Monte Carlo sweep of the comparison and its exact merge.

#include "flexinv/compare/sweep.hpp"

#include "flexinv/compare/modal_response.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

namespace flexinv::compare {

namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double unit(std::uint64_t& state) { return (double(splitmix64(state) >> 11) + 0.5) * 0x1.0p-53; }

double draw(const Distribution& d, std::uint64_t& state) {
  for (int i = 0; i < 1000; ++i) {
    const double u1 = unit(state), u2 = unit(state);
    const double v = d.draw(u1, u2);
    if (d.type != Distribution::Type::Normal || (v >= d.lo && v <= d.hi)) return v;
  }
  throw InvalidArgument("sweep: a normal distribution's [min, max] is too narrow: 1000 draws fell outside");
}

}  // namespace

std::pair<double, double> sweep_parameters(const SweepSpec& spec, long run) {
  std::uint64_t state = spec.seed * 0xD1B54A32D192ED03ull + std::uint64_t(run) * 0x9E3779B97F4A7C15ull;
  splitmix64(state);
  const double kf = draw(spec.frequency_scale, state);
  const double kd = draw(spec.damping_scale, state);
  return {kf, kd};
}

SweepData run_sweep(const CompareScenario& sc, const std::vector<Command>& commands, int shard, int shards,
                    const ProgressCallback& progress) {
  detail::require(sc.sweep.runs > 0, "run_sweep: the scenario has sweep.runs = 0; set sweep.runs > 0");
  detail::require(shards >= 1 && shard >= 0 && shard < shards, "run_sweep: shard must satisfy 0 <= i < N (got ",
                  shard, "/", shards, ")");
  const auto t0 = std::chrono::steady_clock::now();
  SweepData d;
  d.seed = sc.sweep.seed;
  d.total_runs = sc.sweep.runs;
  d.shard = shard;
  d.shards = shards;
  for (const auto& c : commands) d.methods.push_back(c.name);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long k = shard; k < sc.sweep.runs; k += shards) {
    SweepRun r;
    r.run = k;
    std::tie(r.frequency_scale, r.damping_scale) = sweep_parameters(sc.sweep, k);
    r.settle_time.assign(commands.size(), nan);
    r.residual_vibration.assign(commands.size(), nan);
    try {
      const ModalPlant g(perturbed(sc.true_plant, r.frequency_scale, r.damping_scale, sc.robustness.overdamped));
      for (std::size_t m = 0; m < commands.size(); ++m) {
        const Measurement ms = measure(g, commands[m].u, sc.y1, sc.measure);
        r.settle_time[m] = ms.settle_time;
        r.residual_vibration[m] = ms.residual_vibration;
      }
    } catch (const Error&) {
      // an invalid perturbed plant (overdamped, unstable): the run stays NaN and is counted as failed
    }
    d.runs.push_back(std::move(r));
    detail::report_progress(progress, "sweep", static_cast<long>(d.runs.size()),
                            (sc.sweep.runs - shard + shards - 1) / shards, static_cast<double>(k), t0);
  }
  d.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

SweepData merge_sweeps(const std::vector<SweepData>& parts) {
  detail::require(!parts.empty(), "merge_sweeps: no shards given");
  SweepData m;
  m.seed = parts[0].seed;
  m.total_runs = parts[0].total_runs;
  m.methods = parts[0].methods;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto& p = parts[i];
    detail::require(p.seed == m.seed && p.total_runs == m.total_runs, "merge_sweeps: shard ", i,
                    " has seed ", p.seed, " and ", p.total_runs, " runs, shard 0 has seed ", m.seed, " and ",
                    m.total_runs, "; merge shards of one sweep only");
    detail::require(p.methods == m.methods, "merge_sweeps: shard ", i, " has other methods than shard 0");
    m.runs.insert(m.runs.end(), p.runs.begin(), p.runs.end());
    m.wall_time_s += p.wall_time_s;
  }
  std::sort(m.runs.begin(), m.runs.end(), [](const SweepRun& a, const SweepRun& b) { return a.run < b.run; });
  for (std::size_t i = 0; i < m.runs.size(); ++i) {
    detail::require(i == 0 || m.runs[i].run != m.runs[i - 1].run, "merge_sweeps: run ", m.runs[i].run,
                    " appears in two shards");
  }
  for (long k = 0; k < m.total_runs; ++k)
    detail::require(std::size_t(k) < m.runs.size() && m.runs[std::size_t(k)].run == k,
                    "merge_sweeps: run ", k, " is missing (", m.runs.size(), " of ", m.total_runs,
                    " runs given); pass every shard");
  return m;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  std::vector<double> x;
  for (double a : v) {
    if (std::isnan(a)) ++p.failed;
    else {
      if (std::isinf(a)) ++p.infinite;
      x.push_back(a);
    }
  }
  p.count = long(x.size());
  if (x.empty()) {
    p.p50 = p.p95 = p.max = std::numeric_limits<double>::quiet_NaN();
    return p;
  }
  std::sort(x.begin(), x.end());
  auto q = [&](double f) {
    const double pos = f * double(x.size() - 1);
    const std::size_t lo = std::size_t(std::floor(pos));
    const double frac = pos - double(lo);
    if (frac == 0 || lo + 1 >= x.size()) return x[lo];
    if (std::isinf(x[lo + 1])) return x[lo + 1];
    return x[lo] + (x[lo + 1] - x[lo]) * frac;
  };
  p.p50 = q(0.5);
  p.p95 = q(0.95);
  p.max = x.back();
  return p;
}

io::Json sweep_summary_json(const SweepData& sweep, const SweepSpec& spec) {
  using io::Json;
  auto num = [](double v) {
    if (std::isnan(v)) return Json(nullptr);
    if (std::isinf(v)) return Json(v > 0 ? "inf" : "-inf");
    return Json(v);
  };
  Json s;
  s["runs"] = sweep.total_runs;
  s["seed"] = sweep.seed;
  s["runs_here"] = long(sweep.runs.size());
  s["shard"] = detail::message(sweep.shard, "/", sweep.shards);  // "0/1" for a whole (or merged) sweep
  s["complete"] = long(sweep.runs.size()) == sweep.total_runs;
  s["wall_time_s"] = sweep.wall_time_s;
  auto dist = [](const Distribution& d) {
    switch (d.type) {
      case Distribution::Type::Fixed: return Json{{"distribution", "fixed"}, {"value", d.a}};
      case Distribution::Type::Uniform: return Json{{"distribution", "uniform"}, {"min", d.a}, {"max", d.b}};
      case Distribution::Type::Normal:
        return Json{{"distribution", "normal"}, {"mean", d.a}, {"std", d.b}, {"min", d.lo}, {"max", d.hi}};
    }
    return Json();
  };
  s["frequency_scale"] = dist(spec.frequency_scale);
  s["damping_scale"] = dist(spec.damping_scale);
  for (std::size_t m = 0; m < sweep.methods.size(); ++m) {
    std::vector<double> st, rv;
    for (const auto& r : sweep.runs) {
      st.push_back(r.settle_time[m]);
      rv.push_back(r.residual_vibration[m]);
    }
    const Percentiles a = percentiles(st), b = percentiles(rv);
    s[sweep.methods[m]] = Json{
        {"settle_time_s", {{"p50", num(a.p50)}, {"p95", num(a.p95)}, {"max", num(a.max)}, {"not_settled", a.infinite}, {"failed", a.failed}}},
        {"residual_vibration", {{"p50", num(b.p50)}, {"p95", num(b.p95)}, {"max", num(b.max)}, {"failed", b.failed}}}};
  }
  return s;
}

void write_sweep_csv(const std::string& path, const SweepData& d) {
  std::ofstream f(path);
  if (!f) throw ScenarioError("write_sweep_csv: cannot write " + path);
  f << "run [1],frequency_scale [1],damping_scale [1]";
  for (const auto& m : d.methods) f << "," << m << "_settle_time [s]," << m << "_residual_vibration [1]";
  f << "\n";
  char buf[64];
  auto num = [&](double v) {
    if (std::isnan(v)) return std::string("nan");
    if (std::isinf(v)) return std::string(v > 0 ? "inf" : "-inf");
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  for (const auto& r : d.runs) {
    f << r.run << "," << num(r.frequency_scale) << "," << num(r.damping_scale);
    for (std::size_t m = 0; m < d.methods.size(); ++m)
      f << "," << num(r.settle_time[m]) << "," << num(r.residual_vibration[m]);
    f << "\n";
  }
  f.close();  // flushes: a full disk shows here
  if (!f) throw ScenarioError("write_sweep_csv: error while writing " + path + " (disk full or file too large?)");
}

SweepData read_sweep_csv(const std::string& path, std::uint64_t seed, long total_runs, int shard, int shards) {
  std::ifstream f(path);
  if (!f) throw ScenarioError("read_sweep_csv: cannot read " + path + " (is it a shard's output folder?)");
  SweepData d;
  d.seed = seed;
  d.total_runs = total_runs;
  d.shard = shard;
  d.shards = shards;
  std::string line;
  std::getline(f, line);
  {
    std::stringstream ss(line);
    std::string cell;
    int col = 0;
    while (std::getline(ss, cell, ',')) {
      if (col >= 3 && (col - 3) % 2 == 0) {
        // "<method>_settle_time [s]" (and the older unitless "<method>_settle_time_s")
        std::string name = cell.substr(0, cell.find(" ["));
        for (const std::string suffix : {"_settle_time_s", "_settle_time"})
          if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
            name.resize(name.size() - suffix.size());
            break;
          }
        d.methods.push_back(name);
      }
      ++col;
    }
    detail::require<ScenarioError>(col >= 3 && (col - 3) % 2 == 0, path, ": not a sweep_runs.csv header: ", line);
  }
  long lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    detail::require<ScenarioError>(v.size() == 3 + 2 * d.methods.size(), path, ": line ", lineno, " has ",
                                   v.size(), " cells, expected ", 3 + 2 * d.methods.size());
    SweepRun r;
    r.run = long(v[0]);
    r.frequency_scale = v[1];
    r.damping_scale = v[2];
    for (std::size_t m = 0; m < d.methods.size(); ++m) {
      r.settle_time.push_back(v[3 + 2 * m]);
      r.residual_vibration.push_back(v[4 + 2 * m]);
    }
    d.runs.push_back(std::move(r));
  }
  return d;
}

}  // namespace flexinv::compare
