// The comparison's Monte Carlo sweep on the Piazzi & Visioli scenario (nine
// methods per run, each measured on a perturbed four-mode true plant), and one
// measurement per method. Target: 10,000 runs in under a minute (one core).
#include <benchmark/benchmark.h>

#include "flexinv/compare/run.hpp"

using namespace flexinv;
using namespace flexinv::compare;

namespace {

struct Setup {
  CompareScenario sc;
  std::vector<Command> commands;
  Setup() : sc(read_scenario(FLEXINV_SOURCE_DIR "/scenarios/compare-piazzi-visioli.json")) {
    sc.robustness.frequency_points = 3;  // the robustness curves are not what is timed
    sc.robustness.damping_points = 3;
    commands = commands_of(run_comparison(sc));
  }
};

const Setup& setup() {
  static const Setup s;
  return s;
}

void BM_sweep(benchmark::State& state) {
  CompareScenario sc = setup().sc;
  sc.sweep.runs = state.range(0);
  long failed = 0;
  for (auto _ : state) {
    const SweepData d = run_sweep(sc, setup().commands);
    failed = 0;
    for (const auto& r : d.runs) failed += std::isnan(r.settle_time[0]) ? 1 : 0;
    benchmark::DoNotOptimize(d.runs.data());
  }
  state.counters["runs"] = double(sc.sweep.runs);
  state.counters["methods"] = double(setup().commands.size());
  state.counters["failed_runs"] = double(failed);
}
BENCHMARK(BM_sweep)->Arg(1000)->Arg(10000)->Unit(benchmark::kSecond)->Iterations(1);

void BM_measure(benchmark::State& state) {
  const auto& s = setup();
  const ModalPlant g(s.sc.true_plant);
  const Command& c = s.commands[std::size_t(state.range(0))];
  for (auto _ : state) {
    const Measurement m = measure(g, c.u, s.sc.y1, s.sc.measure);
    benchmark::DoNotOptimize(m.settle_time);
  }
  state.SetLabel(c.name);
}
BENCHMARK(BM_measure)->DenseRange(0, 8)->Unit(benchmark::kMicrosecond);

}  // namespace
