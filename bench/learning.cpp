// One learning update of inversion/learning.hpp for FLEXARM (and the
// three-link arm) at 2048 samples on the [−0.5, 2.5] s window: the record's
// delay shift, its spectrum, the noise floor, the Q-filtered update and the
// next command through the model inverse M (and its torque check). The
// learner's construction (M, the check) is set-up, not timed. The record is a
// planted one: y_d plus a smooth error and noise, so that no stop ends the
// loop; the state is restored before every update (the same trial 1 each time).

#include "flexinv/inversion/learning.hpp"
#include "inversion/learning_arms.hpp"

#include <benchmark/benchmark.h>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

void run_update(benchmark::State& state, const test::LearningBed& b) {
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  s.delay_s = 0.002;
  s.torque_limit = 100 * b.torque_limit;
  Learner learner(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
  const LearnerState start = learner.state();
  TrialRecord rec;
  rec.joint = b.base.theta;
  rec.tip = b.y_d;
  testing::Rng rng(1);
  std::normal_distribution<double> noise(0.0, 0.002 * test::kDegree);
  for (Eigen::Index j = 0; j < rec.tip.cols(); ++j)
    for (Eigen::Index i = 0; i < rec.tip.rows(); ++i)
      rec.tip(i, j) += 1e-3 * std::sin(2 * std::numbers::pi * 3 * j / rec.tip.cols()) + noise(rng);
  for (auto _ : state) {
    state.PauseTiming();
    learner.restore(start);
    state.ResumeTiming();
    benchmark::DoNotOptimize(learner.update(rec));
  }
  state.counters["samples"] = b.window.samples;
  state.counters["cutoff_rad_s"] = learner.check().cutoff;
}

void BM_learning_update_flexarm(benchmark::State& state) {
  static const test::LearningBed b = test::flexarm_bed(2048);
  run_update(state, b);
}

void BM_learning_update_three_link(benchmark::State& state) {
  static const test::LearningBed b = test::three_link_bed(2048);
  run_update(state, b);
}

// The set-up: M, the check over the uncertainty family and the rule.
void BM_learning_setup_flexarm(benchmark::State& state) {
  static const test::LearningBed b = test::flexarm_bed(2048);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  for (auto _ : state) {
    Learner learner(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
    benchmark::DoNotOptimize(learner.check().sup);
  }
}

}  // namespace

BENCHMARK(BM_learning_update_flexarm)->Unit(benchmark::kMillisecond)->Repetitions(10)->ReportAggregatesOnly(true);
BENCHMARK(BM_learning_update_three_link)->Unit(benchmark::kMillisecond)->Repetitions(10)->ReportAggregatesOnly(true);
BENCHMARK(BM_learning_setup_flexarm)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);
