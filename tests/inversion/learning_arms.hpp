#pragma once
/// \file tests/inversion/learning_arms.hpp
/// The learning test bed shared by tests/inversion/learning.cpp and
/// bench/learning.cpp: a design arm, its model-based command (FFT inversion,
/// De Luca, Panzieri & Ulivi method 2, into the PD loop of eq. (20)), and a
/// TRUE arm simulated by CVODE on its nonlinear model, read by a sensor with
/// Gaussian noise, a delay and quantization. The true tip error is measured
/// on the simulated tip (no noise), independently of the learner's history.

#include "flexinv/compare/arm.hpp"
#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/learning.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/manipulator.hpp"
#include "inversion/manipulator_models.hpp"
#include "support/random.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace flexinv::test {

constexpr double kDegree = std::numbers::pi / 180.0;

/// A design arm with its model-based command on the learning grid.
struct LearningBed {
  std::string name;
  std::unique_ptr<model::FlexibleModel> design;
  std::unique_ptr<inversion::DeformationDynamics> dyn;
  inversion::TipPath path;
  inversion::Window window;
  MatrixXd fp, fd;
  sim::JointMeasure measure = sim::JointMeasure::collocated;
  std::unique_ptr<inversion::NominalTrajectory> nom;
  sim::PdLoop base_loop;
  sim::InitialState x0;
  MatrixXd y_d;
  inversion::TrialCommand base;
  VectorXd torque_limit;
};

inline void finish_bed(LearningBed& b, const VectorXd& y1, double T, double delta, int samples) {
  const int n = b.design->joints();
  b.path = inversion::rest_to_rest_tip_path(VectorXd::Zero(n), y1, T);
  b.window = inversion::Window{-delta, T + delta, samples};
  inversion::FftSettings fs;
  fs.samples = samples;
  const inversion::FftResult f = inversion::invert_fft(*b.dyn, b.path, -delta, T + delta, fs);
  const inversion::PeriodicSignal d = f.delta;
  b.nom = std::make_unique<inversion::NominalTrajectory>(*b.dyn, b.path,
                                                         [d](double t) { return d.sample(t); });
  b.base_loop = inversion::pd_loop(*b.nom, b.fp, b.fd, b.measure);
  b.x0 = inversion::preloaded_state(*b.nom, -delta);
  b.y_d.resize(n, samples);
  b.base.tau.resize(n, samples);
  b.base.theta.resize(n, samples);
  b.base.theta_dot.resize(n, samples);
  for (int j = 0; j < samples; ++j) {
    const double t = b.window.time(j);
    b.y_d.col(j) = b.path(t).y;
    b.base.tau.col(j) = b.base_loop.tau_d(t);
    b.base.theta.col(j) = b.base_loop.theta_d(t);
    b.base.theta_dot.col(j) = b.base_loop.theta_dot_d(t);
  }
  // actuator limit: 1.5 × the model-based command's peak feedforward
  b.torque_limit = 1.5 * b.base.tau.cwiseAbs().rowwise().maxCoeff();
}

/// FLEXARM (scenarios/deluca-panzieri-ulivi.json): 0 → (45°, 90°) in 2 s, Δ = 0.5 s,
/// F_P = diag(100, 130), F_D = diag(6, 8), collocated joint measure.
inline LearningBed flexarm_bed(int samples = 2048) {
  LearningBed b;
  b.name = "FLEXARM";
  auto arm = std::make_unique<model::LumpedArm>(model::flexarm_parameters());
  b.dyn = std::make_unique<inversion::DeformationDynamics>(*arm);
  b.design = std::move(arm);
  b.fp = (VectorXd(2) << 100, 130).finished().asDiagonal();
  b.fd = (VectorXd(2) << 6, 8).finished().asDiagonal();
  finish_bed(b, (VectorXd(2) << 45 * kDegree, 90 * kDegree).finished(), 2.0, 0.5, samples);
  return b;
}

/// The three-link arm (scenarios/three-link.json): F_P = diag(60, 30, 10), F_D = diag(4, 2, 0.6).
inline LearningBed three_link_bed(int samples = 2048) {
  LearningBed b;
  b.name = "three-link";
  auto arm = std::make_unique<model::Manipulator>(three_link_parameters());
  b.dyn = std::make_unique<inversion::DeformationDynamics>(*arm);
  b.design = std::move(arm);
  b.fp = (VectorXd(3) << 60, 30, 10).finished().asDiagonal();
  b.fd = (VectorXd(3) << 4, 2, 0.6).finished().asDiagonal();
  finish_bed(b, (VectorXd(3) << 0.25, -0.2, 0.15).finished(), 2.0, 0.5, samples);
  return b;
}

/// A true FLEXARM: frequencies × k_f (compare::perturbed_arm), h × k_h (the
/// forearm's coupling inertias: a payload change).
inline std::unique_ptr<model::FlexibleModel> true_flexarm(double k_f, double k_h = 1.0) {
  model::LumpedArmParameters p = compare::perturbed_arm(model::flexarm_parameters(), k_f, 1.0);
  p.h *= k_h;
  return std::make_unique<model::LumpedArm>(p);
}

/// A true three-link arm: every EI × k_f² (frequencies × k_f), payload × k_m.
inline std::unique_ptr<model::FlexibleModel> true_three_link(double k_f, double k_m = 1.0) {
  model::ManipulatorParameters p = three_link_parameters();
  for (model::LinkParameters& l : p.links) l.flexural_rigidity *= k_f * k_f;
  p.payload_mass *= k_m;
  return std::make_unique<model::Manipulator>(p);
}

/// The sensor of the trials.
struct Sensor {
  double noise = 0.002 * kDegree;  ///< σ of the Gaussian noise (rad)
  double delay = 0.002;            ///< s
  double quantum = 1e-6;           ///< quantization step (rad); 0: none
  std::uint64_t seed = 1;
};

/// One simulated trial: the record and what the tip really did.
struct SimulatedTrial {
  inversion::TrialRecord record;
  double true_max_error = 0;  ///< max_j ‖y(t_j) − y_d(t_j)‖∞ of the simulated tip (rad)
  double peak_torque = 0;     ///< max |u| applied over the run (N·m)
  VectorXd peak_torque_per_joint;
};

/// Runs the learner's command on `arm` (CVODE, the PD loop of eq. (20)) from
/// the preloaded state at the window start, and reads it with `sensor`
/// (noise drawn from seed + trial).
inline SimulatedTrial run_trial(const LearningBed& b, const model::FlexibleModel& arm, const inversion::Learner& learner,
                                const Sensor& sensor, int trial, double rtol = 1e-9) {
  const inversion::TrialCommand corr = learner.correction();
  const inversion::PeriodicSignal dtau(b.window, corr.tau), dtheta(b.window, corr.theta);
  sim::PdLoop loop = b.base_loop;
  const sim::PdLoop base = b.base_loop;
  loop.tau_d = [base, dtau](double t) { return VectorXd(base.tau_d(t) + dtau.value(t)); };
  loop.theta_d = [base, dtheta](double t) { return VectorXd(base.theta_d(t) + dtheta.value(t)); };
  loop.theta_dot_d = [base, dtheta](double t) { return VectorXd(base.theta_dot_d(t) + dtheta.value(t, 1)); };
  const int N = b.window.samples, n = arm.joints();
  std::vector<double> ts;
  for (int j = 0; j < N; ++j) {
    ts.push_back(b.window.time(j));
    if (b.window.time(j) - sensor.delay > b.window.t_begin) ts.push_back(b.window.time(j) - sensor.delay);
  }
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
  const VectorXd times = Eigen::Map<const VectorXd>(ts.data(), static_cast<Eigen::Index>(ts.size()));
  sim::CvodeSettings cs;
  cs.rtol = rtol;
  cs.atol = rtol * 1e-2;
  const sim::Trajectory tr = sim::simulate(arm, loop, b.x0, times, cs);
  const MatrixXd H = sim::joint_measure_matrix(arm, b.measure);
  auto at = [&](double t) {
    const auto it = std::lower_bound(ts.begin(), ts.end(), t - 1e-12);
    return static_cast<Eigen::Index>(it - ts.begin());
  };
  SimulatedTrial out;
  out.record.joint.resize(n, N);
  out.record.tip.resize(n, N);
  out.record.torque.resize(n, N);
  testing::Rng rng(sensor.seed * 1000003ULL + static_cast<std::uint64_t>(trial));
  std::normal_distribution<double> noise(0.0, 1.0);
  auto read = [&](double v) {
    v += sensor.noise * noise(rng);
    return sensor.quantum > 0 ? sensor.quantum * std::round(v / sensor.quantum) : v;
  };
  for (int j = 0; j < N; ++j) {
    const double t = b.window.time(j);
    const Eigen::Index k = at(t);
    out.true_max_error = std::max(out.true_max_error, (tr.y.col(k) - b.y_d.col(j)).lpNorm<Eigen::Infinity>());
    const double ti = t - sensor.delay;
    const Eigen::Index kd = ti > b.window.t_begin ? at(ti) : 0;
    const VectorXd th = H * tr.q.col(kd);
    for (int i = 0; i < n; ++i) {
      out.record.joint(i, j) = read(th[i]);
      out.record.tip(i, j) = read(tr.y(i, kd));
      out.record.torque(i, j) = tr.u(i, kd);  // the drive's torque reading, delayed alike
    }
  }
  out.peak_torque_per_joint = tr.u.cwiseAbs().rowwise().maxCoeff();
  out.peak_torque = out.peak_torque_per_joint.maxCoeff();
  return out;
}

}  // namespace flexinv::test
