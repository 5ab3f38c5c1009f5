// CPU time of flexinv::ident on the test plants of tests/ident (records from the exact
// continuous-time response + 1 % output noise, N = 3000, h = 0.02 s; FRF: 400 samples).
// Run: build/release/bench/bench_ident --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace flexinv;
using namespace flexinv::testing;

namespace {

TruePlant plant(int k) {
  switch (k) {
    case 0: return plant_lightly_damped_nmp();
    case 1: return plant_close_modes();
    case 2: return plant_biproper();
    default: return plant_mimo();
  }
}

void BM_subspace(benchmark::State& st) {
  const auto t = plant(int(st.range(0)));
  const auto rec = measured_record(t, 3000, 0.02, 0.01, 11);
  for (auto _ : st) benchmark::DoNotOptimize(ident::subspace_identify(rec));
  st.SetLabel(t.name);
}

void BM_identify(benchmark::State& st) {
  const auto t = plant(int(st.range(0)));
  const auto rec = measured_record(t, 3000, 0.02, 0.01, 11);
  for (auto _ : st) benchmark::DoNotOptimize(ident::identify(rec));
  st.SetLabel(t.name);
}

void BM_frequency_fit(benchmark::State& st) {
  const auto t = plant(int(st.range(0)));
  const auto g = lti::to_transfer_function(t.ss);
  ident::FrequencyData d;
  d.omega = VectorXd::LinSpaced(400, std::log(0.3), std::log(60.0)).array().exp();
  d.response = g.frequency_response(d.omega);
  ident::FrequencyFitSettings s;
  s.poles = int(t.poles.size());
  for (auto _ : st) benchmark::DoNotOptimize(ident::fit_frequency_response(d, s));
  st.SetLabel(t.name);
}

// FLEXINV_IDENT_RECORDS=dir (bench/ident_peers.py sets it): identify every dir/*.csv
// (columns t, u, y) and write its poles and zeros to dir/<stem>.flexinv.txt.
const int register_csv_records = [] {
  const char* dir = std::getenv("FLEXINV_IDENT_RECORDS");
  if (!dir) return 0;
  for (const auto& f : std::filesystem::directory_iterator(dir)) {
    if (f.path().extension() != ".csv") continue;
    const std::string path = f.path().string(), stem = f.path().stem().string();
    const std::string out = (f.path().parent_path() / (stem + ".flexinv.txt")).string();
    benchmark::RegisterBenchmark(("BM_identify_csv/" + stem).c_str(), [path, out](benchmark::State& st) {
      const auto rec = ident::read_record(path, "t", {"u"}, {"y"});
      ident::IdentifyResult r;
      for (auto _ : st) r = ident::identify(rec);
      std::ofstream o(out);
      o.precision(17);
      for (Eigen::Index k = 0; k < r.refined.model.poles.size(); ++k)
        o << "pole " << r.refined.model.poles(k).real() << " " << r.refined.model.poles(k).imag() << "\n";
      for (Eigen::Index k = 0; k < r.refined.model.zeros[0].size(); ++k)
        o << "zero " << r.refined.model.zeros[0](k).real() << " " << r.refined.model.zeros[0](k).imag() << "\n";
    })->Unit(benchmark::kMillisecond)->Iterations(3);
  }
  return 0;
}();

}  // namespace

BENCHMARK(BM_subspace)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_identify)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_frequency_fit)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
