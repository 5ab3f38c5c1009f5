// Trial-to-trial learning from measured records (inversion/learning.hpp).
// Independent path: every trial runs on a TRUE arm (the nonlinear model with
// its frequencies, payload or coupling changed) integrated by CVODE under the
// PD loop of eq. (20), read by a sensor with noise 0.002°, a 2 ms delay and
// quantization; the tracking error checked is that of the simulated tip, not
// the learner's own history.
// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's DenseStorage
// when a LearningSettings (its std::optional<VectorXd> theta_bar) is copied:
// silence it for the headers only, as tests/inversion/fft.cpp does.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop

#include <catch2/catch.hpp>

#include "inversion/learning_arms.hpp"

#include <cstdio>
#include <sstream>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

// CVODE tolerance of the true-arm trials: 1e-6 relative leaves ~1e-7 rad on
// the tip, far below the 0.01° (1.7e-4 rad) the tests resolve.
constexpr double kRtol = 1e-6;

struct Run {
  LearningResult result;
  std::vector<double> true_error;  // per trial (rad)
  double peak_torque = 0;          // over every trial (N·m)
  VectorXd peak_per_joint;         // applied (feedback included), over every trial
  VectorXd peak_feedforward;       // of the commands the learner gave
  std::string text;
};

Run learn_on(const test::LearningBed& b, const model::FlexibleModel& arm, const test::Sensor& sensor,
             LearningSettings s, double rtol = 1e-9) {
  Run r;
  s.delay_s = s.estimate_delay ? 0.0 : sensor.delay;
  if (s.torque_limit.size() == 0) s.torque_limit = b.torque_limit;
  Learner learner(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
  r.peak_per_joint = VectorXd::Zero(b.design->joints());
  r.peak_feedforward = VectorXd::Zero(b.design->joints());
  r.result = learn(learner, [&](const Learner& l, int trial) {
    r.peak_feedforward = r.peak_feedforward.cwiseMax(l.command().tau.cwiseAbs().rowwise().maxCoeff());
    const test::SimulatedTrial t = test::run_trial(b, arm, l, sensor, trial, rtol);
    r.true_error.push_back(t.true_max_error);
    r.peak_per_joint = r.peak_per_joint.cwiseMax(t.peak_torque_per_joint);
    return t.record;
  });
  r.peak_torque = r.peak_per_joint.maxCoeff();
  std::ostringstream os;
  os << b.name << ": " << r.result.check.message << "\n  true max error per trial [deg]:";
  for (double e : r.true_error) os << ' ' << e / test::kDegree;
  os << "\n  measured max |Q e| [deg]:";
  for (const TrialSummary& h : r.result.history) os << ' ' << h.max_filtered_error / test::kDegree;
  os << "\n  noise floor [deg] " << r.result.history.back().noise_floor / test::kDegree << ", delay used "
     << r.result.history.back().delay_s << " s, " << to_string(r.result.status) << ": " << r.result.message;
  r.text = os.str();
  return r;
}

// No trial's true error more than 10 % above the previous one's.
bool monotone(const std::vector<double>& e) {
  for (std::size_t k = 1; k < e.size(); ++k)
    if (e[k] > 1.1 * e[k - 1]) return false;
  return true;
}

void check_learned(const Run& r, const test::LearningBed& b) {
  INFO(r.text);
  CAPTURE(r.true_error, r.result.best_trial);
  // trial 1 is the model-based command: its error is the figure to beat
  CHECK(r.true_error.front() > 0.01 * test::kDegree);
  CHECK(r.result.ok());
  CHECK(r.result.trials <= 15);
  CHECK(monotone(r.true_error));
  // the returned command's error, measured on the simulated tip of its trial
  CHECK(r.true_error[static_cast<std::size_t>(r.result.best_trial - 1)] <= 0.01 * test::kDegree);
  // the actuator limit held in every trial (the applied torque, feedback included)
  CHECK((r.peak_per_joint.array() <= b.torque_limit.array()).all());
}

const test::LearningBed& three_link() {
  static const test::LearningBed b = test::three_link_bed();
  return b;
}

const test::LearningBed& flexarm() {
  static const test::LearningBed b = test::flexarm_bed();
  return b;
}

}  // namespace

TEST_CASE("learning on the three-link arm: ±10 % frequency error removed to 0.01° through noisy, delayed records") {
  for (auto [kf, seed] : {std::pair{1.1, 1}, std::pair{0.9, 2}}) {
    CAPTURE(kf, seed);
    const auto arm = test::true_three_link(kf);
    LearningSettings s;
    s.frequency_uncertainty = 0.1;
    const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = static_cast<std::uint64_t>(seed)}, s, kRtol);
    check_learned(r, three_link());
    WARN("k_f = " << kf << ": " << r.text);
  }
}

TEST_CASE("learning on the three-link arm: +20 % frequency error removed to 0.01°") {
  const auto arm = test::true_three_link(1.2);
  LearningSettings s;
  s.frequency_uncertainty = 0.2;
  const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = 3}, s, kRtol);
  check_learned(r, three_link());
  WARN("k_f = 1.2: " << r.text);
}

TEST_CASE("learning on the three-link arm: -20 % frequency error removed to 0.01°") {
  const auto arm = test::true_three_link(0.8);
  LearningSettings s;
  s.frequency_uncertainty = 0.2;
  const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = 4}, s, kRtol);
  check_learned(r, three_link());
  WARN("k_f = 0.8: " << r.text);
}

TEST_CASE("learning on the three-link arm: +20 % payload removed to 0.01°") {
  const auto arm = test::true_three_link(1.0, 1.2);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = 5}, s, kRtol);
  check_learned(r, three_link());
  WARN("payload × 1.2: " << r.text);
}

TEST_CASE("learning on the three-link arm: -20 % payload removed to 0.01°") {
  const auto arm = test::true_three_link(1.0, 0.8);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = 6}, s, kRtol);
  check_learned(r, three_link());
  WARN("payload × 0.8: " << r.text);
}

TEST_CASE("learning with the delay estimated from the records: 0.01° reached, the estimate within 0.2 ms") {
  // A delay and a tracking lag look alike in the tip record: the learner and
  // the estimate settle together on a small bias, so the in-band error stalls
  // above the noise floor while the true error is below 0.01°.
  const auto arm = test::true_three_link(1.0, 1.2);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  s.estimate_delay = true;
  const Run r = learn_on(three_link(), *arm, test::Sensor{.seed = 10}, s, kRtol);
  INFO(r.text);
  CAPTURE(r.true_error);
  CHECK(r.result.status != LearningStatus::diverging);
  CHECK(r.result.trials <= 15);
  CHECK(monotone(r.true_error));
  CHECK(r.true_error[static_cast<std::size_t>(r.result.best_trial - 1)] <= 0.01 * test::kDegree);
  for (const TrialSummary& h : r.result.history) CHECK(std::abs(h.delay_s - 0.002) <= 2e-4);
  if (r.result.status == LearningStatus::stalled) CHECK(r.result.message.find("learning.delay_s") != std::string::npos);
  WARN("delay estimated: " << r.text);
}

TEST_CASE("learning divergence is caught: FLEXARM with a 50 % frequency error stops with the last good command") {
  const test::LearningBed& b = flexarm();
  const auto arm = test::true_flexarm(0.5);
  LearningSettings s;
  s.frequency_uncertainty = 0.2;
  const Run r = learn_on(b, *arm, test::Sensor{.seed = 7}, s, kRtol);
  INFO(r.text);
  CAPTURE(r.true_error);
  CHECK_FALSE(r.result.ok());
  CHECK((r.result.status == LearningStatus::diverging || r.result.status == LearningStatus::stalled));
  // the message names a setting that would change the outcome
  CHECK(r.result.message.find("learning.") != std::string::npos);
  // every command the learner gave stayed inside the limit less the feedback margin
  CHECK((r.peak_feedforward.array() <= (1 - s.torque_margin) * b.torque_limit.array()).all());
  CHECK((r.result.command.tau.cwiseAbs().rowwise().maxCoeff().array() <=
         (1 - s.torque_margin) * b.torque_limit.array()).all());
  WARN("FLEXARM k_f = 0.5: " << r.text << "\n  applied peak torque " << r.peak_per_joint.transpose() << " N m, limit "
                             << b.torque_limit.transpose());
}

TEST_CASE("learning divergence is caught: no trial applies a torque past the limit (FLEXARM ±10 %)") {
  // A limit of 3.75 × the model-based feedforward peak: room to learn, then the
  // predicted applied torque of the next command stops it.
  const test::LearningBed& b = flexarm();
  const auto arm = test::true_flexarm(1.1);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  s.torque_limit = 2.5 * b.torque_limit;
  const Run r = learn_on(b, *arm, test::Sensor{.seed = 8}, s, kRtol);
  INFO(r.text);
  CAPTURE(r.true_error);
  CHECK(r.result.status == LearningStatus::diverging);
  CHECK(r.result.message.find("torque_limit") != std::string::npos);
  CHECK(r.result.message.find("learning.gain") != std::string::npos);
  // the applied torque (PD feedback included) stayed inside the limit in every trial
  CHECK((r.peak_per_joint.array() <= s.torque_limit.array()).all());
  // what it did learn before the stop is kept: the best trial beats the model-based command
  CHECK(r.true_error[static_cast<std::size_t>(r.result.best_trial - 1)] < 0.7 * r.true_error.front());
  WARN("FLEXARM k_f = 1.1: " << r.text << "\n  applied peak torque " << r.peak_per_joint.transpose() << " N m, limit "
                             << s.torque_limit.transpose());
}

TEST_CASE("learning with noise above the signal stops at the noise floor on the model-based command") {
  const test::LearningBed& b = three_link();
  const auto arm = test::true_three_link(1.1);
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  test::Sensor noisy{.noise = 0.5 * test::kDegree, .seed = 9};
  const Run r = learn_on(b, *arm, noisy, s, kRtol);
  INFO(r.text);
  CHECK(r.result.status == LearningStatus::noise_floor);
  CHECK(r.result.trials == 1);
  // σ̂ within 10 % of the sensor's σ (2048 samples, half the band)
  CHECK(std::abs(r.result.history[0].noise_floor - noisy.noise) <= 0.1 * noisy.noise);
  CHECK(r.result.command.tau == b.base.tau);
  CHECK(r.result.command.theta == b.base.theta);
  CHECK(r.result.message.find("sensor") != std::string::npos);
}

TEST_CASE("learning filter M is the arm's linear inverse: a planted tip correction appears at the simulated tip") {
  // The arm at rest (no motion): the command base + M c must move the tip by c
  // (CVODE on the nonlinear arm, so up to the O(c²) nonlinearity).
  for (int which = 0; which < 2; ++which) {
    test::LearningBed b;
    if (which == 0) {
      auto arm = std::make_unique<model::LumpedArm>(model::flexarm_parameters());
      b.dyn = std::make_unique<DeformationDynamics>(*arm);
      b.design = std::move(arm);
      b.fp = (VectorXd(2) << 100, 130).finished().asDiagonal();
      b.fd = (VectorXd(2) << 6, 8).finished().asDiagonal();
      b.name = "FLEXARM";
    } else {
      auto arm = std::make_unique<model::Manipulator>(test::three_link_parameters());
      b.dyn = std::make_unique<DeformationDynamics>(*arm);
      b.design = std::move(arm);
      b.fp = (VectorXd(3) << 60, 30, 10).finished().asDiagonal();
      b.fd = (VectorXd(3) << 4, 2, 0.6).finished().asDiagonal();
      b.name = "three-link";
    }
    const int n = b.design->joints();
    // a window long enough for the inverse's pre- and post-action to die out
    // (the three-link arm's slowest zero decays at 0.62 1/s)
    const double margin = which == 0 ? 1.0 : 12.0;
    test::finish_bed(b, VectorXd::Zero(n), 1.0, margin, which == 0 ? 1024 : 4096);
    LearningSettings s;
    s.cutoff = 1e6;  // Q ≈ 1: the planted c is used as is
    s.frequency_uncertainty = 0.0;
    Learner l(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
    LearnerState st = l.state();
    const double a = 1e-4;
    for (int j = 0; j < b.window.samples; ++j) {
      const double t = b.window.time(j);  // a bump on [0, 1] s, rest elsewhere
      const double ph = 2 * std::numbers::pi * std::clamp(t, 0.0, 1.0);
      for (int i = 0; i < n; ++i) st.correction(i, j) = a * (i + 1) * 0.25 * (1 - std::cos(ph)) * (1 - std::cos(ph));
    }
    l.restore(st);
    const test::SimulatedTrial t = test::run_trial(b, *b.design, l, test::Sensor{.noise = 0, .delay = 0, .quantum = 0}, 1, 1e-10);
    const MatrixXd moved = t.record.tip - b.y_d;
    const double gap = (moved - st.correction).cwiseAbs().maxCoeff();
    CAPTURE(b.name, gap, a);
    CHECK(gap <= 1e-3 * a * n);
    WARN(b.name << ": planted tip correction " << a * n << " rad reproduced within " << gap << " rad");
  }
}

TEST_CASE("learning restores from its state bit for bit and its update is deterministic") {
  const test::LearningBed& b = flexarm();
  LearningSettings s;
  s.frequency_uncertainty = 0.1;
  s.delay_s = 0.002;
  s.trust_factor = 1.0;
  Learner a(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
  testing::Rng rng(11);
  std::normal_distribution<double> noise(0.0, 1e-5);
  auto record = [&](int k) {
    TrialRecord r;
    r.joint = b.base.theta;
    r.tip = b.y_d;
    for (int j = 0; j < b.window.samples; ++j)
      for (int i = 0; i < 2; ++i)
        r.tip(i, j) += 1e-3 / (k + 1) * std::sin(2 * std::numbers::pi * (i + 1) * j / b.window.samples) + noise(rng);
    return r;
  };
  std::vector<TrialRecord> recs;
  for (int k = 0; k < 4; ++k) recs.push_back(record(k));
  a.update(recs[0]);
  a.update(recs[1]);
  const LearnerState saved = a.state();
  a.update(recs[2]);
  a.update(recs[3]);
  Learner b2(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
  b2.restore(saved);
  b2.update(recs[2]);
  b2.update(recs[3]);
  CHECK(a.command().tau == b2.command().tau);
  CHECK(a.command().theta == b2.command().theta);
  CHECK(a.state().correction == b2.state().correction);
  CHECK(a.state().history.size() == 4);
  CHECK_THROWS_AS(b2.restore(LearnerState{}), DimensionError);
}

TEST_CASE("learning settings and records are validated with messages naming the field") {
  const test::LearningBed& b = three_link();
  auto make = [&](const LearningSettings& s) { return Learner(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s); };
  {
    LearningSettings s;
    s.frequency_uncertainty = 0.95;
    CHECK_THROWS_WITH(make(s), Catch::Contains("learning.frequency_uncertainty"));
  }
  {
    LearningSettings s;
    s.gain = 2.5;
    CHECK_THROWS_WITH(make(s), Catch::Contains("learning.gain"));
  }
  {
    LearningSettings s;
    s.torque_limit = VectorXd::Constant(3, -1);
    CHECK_THROWS_WITH(make(s), Catch::Contains("learning.torque_limit"));
  }
  {
    LearningSettings s;
    s.torque_limit = VectorXd::Constant(2, 1);
    CHECK_THROWS_AS(make(s), DimensionError);
  }
  const LearningSettings defaults;
  Learner l = make(defaults);
  TrialRecord r;
  r.joint = MatrixXd::Zero(3, 10);
  r.tip = r.joint;
  CHECK_THROWS_AS(l.update(r), DimensionError);
  r.joint = MatrixXd::Zero(3, b.window.samples);
  r.tip = r.joint;
  r.tip(0, 5) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(l.update(r), Catch::Contains("record.tip"));
}

// The sweep behind docs/manipulator_inversion.md (hidden: run with "[.sweep]").
TEST_CASE("learning sweep: FLEXARM and three-link, ±10/±20 % frequency, ±20 % payload, several seeds", "[.sweep]") {
  const int seeds = testing::count(2);
  struct Case { const char* arm; double kf, km, du; };
  const std::vector<Case> cases = {{"three-link", 1.1, 1, 0.1}, {"three-link", 0.9, 1, 0.1}, {"three-link", 1.2, 1, 0.2},
                                   {"three-link", 0.8, 1, 0.2}, {"three-link", 1, 1.2, 0.1}, {"three-link", 1, 0.8, 0.1},
                                   {"FLEXARM", 1.1, 1, 0.1},    {"FLEXARM", 0.9, 1, 0.1},    {"FLEXARM", 1.2, 1, 0.2},
                                   {"FLEXARM", 0.8, 1, 0.2},    {"FLEXARM", 1, 1.2, 0.1},    {"FLEXARM", 1, 0.8, 0.1}};
  for (const Case& c : cases)
    for (int seed = 1; seed <= seeds; ++seed) {
      const bool fa = std::string(c.arm) == "FLEXARM";
      const auto arm = fa ? test::true_flexarm(c.kf, c.km) : test::true_three_link(c.kf, c.km);
      LearningSettings s;
      s.frequency_uncertainty = c.du;
      const Run r = learn_on(fa ? flexarm() : three_link(), *arm, test::Sensor{.seed = static_cast<std::uint64_t>(100 + seed)}, s, 1e-8);
      std::printf("SWEEP %s k_f %.2f payload %.2f Δ %.2f seed %d: trials %d best %d status %s monotone %d true [deg]:", c.arm, c.kf,
                  c.km, c.du, seed, r.result.trials, r.result.best_trial, to_string(r.result.status).c_str(),
                  monotone(r.true_error) ? 1 : 0);
      for (double e : r.true_error) std::printf(" %.3g", e / test::kDegree);
      std::printf(" | floor %.3g deg\n", r.result.history.back().noise_floor / test::kDegree);
    }
}
