// Trial-to-trial learning from measured records (inversion/learning.hpp).
// Independent path: every trial runs on a TRUE arm (the nonlinear model with
// its frequencies, payload or coupling changed) integrated by CVODE under the
// PD loop of eq. (20), read by a sensor with noise 0.002°, a 2 ms delay and
// quantization; the tracking error checked is that of the simulated tip, not
// the learner's own history.
#include <catch2/catch.hpp>

#include "inversion/learning_arms.hpp"

#include <cstdio>
#include <sstream>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

struct Run {
  LearningResult result;
  std::vector<double> true_error;  // per trial (rad)
  double peak_torque = 0;          // over every trial (N·m)
  VectorXd peak_per_joint;
  std::string text;
};

Run learn_on(const test::LearningBed& b, const model::FlexibleModel& arm, const test::Sensor& sensor,
             LearningSettings s, double rtol = 1e-9) {
  Run r;
  s.delay_s = s.estimate_delay ? 0.0 : sensor.delay;
  if (s.torque_limit.size() == 0) s.torque_limit = b.torque_limit;
  Learner learner(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
  r.peak_per_joint = VectorXd::Zero(b.design->joints());
  r.result = learn(learner, [&](const Learner& l, int trial) {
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

}  // namespace

TEST_CASE("learning explore", "[.explore]") {
  const test::LearningBed b = test::flexarm_bed();
  for (double kf : {1.1, 0.9, 1.2, 0.8}) {
    const auto arm = test::true_flexarm(kf);
    LearningSettings s;
    s.frequency_uncertainty = std::abs(kf - 1) < 0.15 ? 0.1 : 0.2;
    const Run r = learn_on(b, *arm, test::Sensor{}, s);
    WARN("k_f = " << kf << ": " << r.text);
  }
}

TEST_CASE("learning rho", "[.rho]") {
  const test::LearningBed b = test::flexarm_bed();
  for (double du : {0.0, 0.1, 0.2}) {
    LearningSettings s;
    s.frequency_uncertainty = du;
    s.cutoff = 50;
    Learner l(*b.design, b.window, b.y_d, b.base, b.fp, b.fd, b.measure, s);
    std::ostringstream os;
    for (int q : {0, 1, 2, 4, 8, 16, 32, 64, 128, 256, 512})
      os << l.check().frequencies[q] << ":" << l.check().contraction[q] << " ";
    WARN("Δ " << du << ": " << os.str());
  }
}
