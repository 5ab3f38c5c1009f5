// The comparison (flexinv-compare) and its seeded, shardable Monte Carlo sweep:
// the unit of work the Dask sweep (python/flexinv/sweep.py) fans out.
#include "bindings.hpp"

#include "flexinv/compare/run.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/compare/sweep.hpp"

#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <tuple>

namespace flexinv::python {

using namespace flexinv::compare;

namespace {

using SweepState = std::tuple<std::uint64_t, long, int, int, std::vector<std::string>, std::vector<long>,
                              std::vector<double>, std::vector<double>, MatrixXd, MatrixXd, double>;

SweepState state_of(const SweepData& d) {
  const Eigen::Index R = static_cast<Eigen::Index>(d.runs.size()), M = static_cast<Eigen::Index>(d.methods.size());
  std::vector<long> k;
  std::vector<double> kf, kd;
  MatrixXd settle(R, M), resid(R, M);
  for (Eigen::Index i = 0; i < R; ++i) {
    const SweepRun& r = d.runs[static_cast<std::size_t>(i)];
    k.push_back(r.run);
    kf.push_back(r.frequency_scale);
    kd.push_back(r.damping_scale);
    for (Eigen::Index j = 0; j < M; ++j) {
      settle(i, j) = r.settle_time[static_cast<std::size_t>(j)];
      resid(i, j) = r.residual_vibration[static_cast<std::size_t>(j)];
    }
  }
  return {d.seed, d.total_runs, d.shard, d.shards, d.methods, k, kf, kd, settle, resid, d.wall_time_s};
}

SweepData data_of(const SweepState& s) {
  SweepData d;
  d.seed = std::get<0>(s);
  d.total_runs = std::get<1>(s);
  d.shard = std::get<2>(s);
  d.shards = std::get<3>(s);
  d.methods = std::get<4>(s);
  const auto& k = std::get<5>(s);
  const MatrixXd& settle = std::get<8>(s);
  const MatrixXd& resid = std::get<9>(s);
  for (std::size_t i = 0; i < k.size(); ++i) {
    SweepRun r;
    r.run = k[i];
    r.frequency_scale = std::get<6>(s)[i];
    r.damping_scale = std::get<7>(s)[i];
    for (Eigen::Index j = 0; j < settle.cols(); ++j) {
      r.settle_time.push_back(settle(static_cast<Eigen::Index>(i), j));
      r.residual_vibration.push_back(resid(static_cast<Eigen::Index>(i), j));
    }
    d.runs.push_back(std::move(r));
  }
  d.wall_time_s = std::get<10>(s);
  return d;
}

}  // namespace

void bind_compare(nb::module_& m) {
  nb::class_<SweepSpec>(m, "SweepSpec", "The Monte Carlo sweep: N seeded runs over perturbed true plants.")
      .def_rw("runs", &SweepSpec::runs)
      .def_rw("seed", &SweepSpec::seed);
  nb::class_<CompareScenario>(m, "CompareScenario", "A flexinv-compare scenario (read and validated).")
      .def_ro("path", &CompareScenario::path)
      .def_ro("name", &CompareScenario::name)
      .def_ro("design", &CompareScenario::design)
      .def_ro("true_plant", &CompareScenario::true_plant)
      .def_ro("y1", &CompareScenario::y1)
      .def_rw("sweep", &CompareScenario::sweep);
  m.def("read_compare_scenario", &read_scenario, nb::arg("path"),
        "Reads and validates a flexinv-compare scenario (ScenarioError naming the file and key).");

  nb::class_<Command>(m, "Command", "One method's hub command.")
      .def_ro("name", &Command::name)
      .def_ro("limits_respected", &Command::limits_respected)
      .def_ro("time_optimality", &Command::time_optimality)
      .def_ro("duration", &Command::duration);
  nb::class_<Measurement>(m, "Measurement", "A command measured on a plant.")
      .def_ro("move_start", &Measurement::move_start)
      .def_ro("command_end", &Measurement::command_end)
      .def_ro("y_final", &Measurement::y_final)
      .def_ro("settle_time", &Measurement::settle_time)
      .def_ro("residual_vibration", &Measurement::residual_vibration)
      .def_ro("residual_time", &Measurement::residual_time)
      .def_ro("settled", &Measurement::settled)
      .def_ro("samples", &Measurement::samples);
  nb::class_<MethodReport>(m, "MethodReport")
      .def_ro("command", &MethodReport::command)
      .def_ro("on_design", &MethodReport::on_design)
      .def_ro("on_true", &MethodReport::on_true)
      .def_ro("frequency_residual", &MethodReport::frequency_residual)
      .def_ro("damping_residual", &MethodReport::damping_residual);
  nb::class_<Comparison>(m, "Comparison", "Every method of a scenario, measured the same way.")
      .def_ro("scenario", &Comparison::scenario)
      .def_ro("methods", &Comparison::methods)
      .def_ro("notes", &Comparison::notes)
      .def_ro("wall_time_s", &Comparison::wall_time_s)
      .def("commands", [](const Comparison& c) { return commands_of(c); }, "The commands the sweep measures.");
  m.def("run_comparison",
        [](const CompareScenario& sc) {
          nb::gil_scoped_release release;
          return run_comparison(sc);
        },
        nb::arg("scenario"), "Runs every method that applies to the scenario (no sweep).");

  nb::class_<SweepData>(m, "SweepData", "The runs of a sweep or of one shard (picklable: ships between processes).")
      .def_ro("seed", &SweepData::seed)
      .def_ro("total_runs", &SweepData::total_runs)
      .def_ro("shard", &SweepData::shard)
      .def_ro("shards", &SweepData::shards)
      .def_ro("methods", &SweepData::methods)
      .def_ro("wall_time_s", &SweepData::wall_time_s)
      .def("__len__", [](const SweepData& d) { return d.runs.size(); })
      .def_prop_ro("run_index", [](const SweepData& d) { return std::get<5>(state_of(d)); })
      .def_prop_ro("frequency_scale", [](const SweepData& d) { return std::get<6>(state_of(d)); })
      .def_prop_ro("damping_scale", [](const SweepData& d) { return std::get<7>(state_of(d)); })
      .def_prop_ro("settle_time", [](const SweepData& d) { return std::get<8>(state_of(d)); },
                   "runs × methods (s); inf: not settled; NaN: failed")
      .def_prop_ro("residual_vibration", [](const SweepData& d) { return std::get<9>(state_of(d)); },
                   "runs × methods, relative to the move")
      .def("__getstate__", &state_of)
      .def("__setstate__", [](SweepData& d, const SweepState& s) { new (&d) SweepData(data_of(s)); });

  m.def("run_sweep",
        [](const CompareScenario& sc, const std::vector<Command>& commands, int shard, int shards) {
          nb::gil_scoped_release release;
          return run_sweep(sc, commands, shard, shards);
        },
        nb::arg("scenario"), nb::arg("commands"), nb::arg("shard") = 0, nb::arg("shards") = 1,
        "Runs k ≡ shard (mod shards) of the scenario's sweep; values are a pure function of (seed, k).");
  m.def("merge_sweeps", &merge_sweeps, nb::arg("parts"),
        "Joins shards of one sweep run by run (percentiles then equal the single run's bit for bit).");
  nb::class_<Percentiles>(m, "Percentiles", "p50, p95 (numpy's linear rule), max; NaN left out, inf last.")
      .def_ro("p50", &Percentiles::p50)
      .def_ro("p95", &Percentiles::p95)
      .def_ro("max", &Percentiles::max)
      .def_ro("count", &Percentiles::count)
      .def_ro("failed", &Percentiles::failed)
      .def_ro("infinite", &Percentiles::infinite);
  m.def("percentiles", &percentiles, nb::arg("values"), "Percentiles of a sample, as the sweep summary reports them.");
  m.def("sweep_parameters", &sweep_parameters, nb::arg("spec"), nb::arg("run"),
        "(k_f, k_d) of run k: a pure function of (seed, k).");
}

}  // namespace flexinv::python
