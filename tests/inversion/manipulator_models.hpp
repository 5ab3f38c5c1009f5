#pragma once
/// \file tests/inversion/manipulator_models.hpp
/// Test models for the manipulator inversion tests: a two-link planar arm
/// with a rigid upper arm and a flexible forearm (two clamped-free modes),
/// derived from its kinetic energy under De Luca, Panzieri & Ulivi
/// Assumption 3 (B(q) depends on θ2 only, as cos θ2), with c(q, q̇) from the
/// Christoffel symbols of B. Parameters near the FLEXARM data (ℓ1 = 0.3 m,
/// ℓ2 = 0.7 m, forearm 1.8 kg, 4.7 and 14.4 Hz); the modal integrals were
/// computed once for a uniform clamped-free beam. Optionally the input map
/// reaches the deformation rows (as lumped models do).

#include "flexinv/inversion/deformation.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/model/interface.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace flexinv::test {

class TwoLinkFlexibleForearm : public model::FlexibleModel {
 public:
  /// `frequency_scale` scales both modal frequencies; `input_coupling` is
  /// the input map's deformation block entry for torque 2 on each mode.
  explicit TwoLinkFlexibleForearm(double frequency_scale = 1.0, double input_coupling = 0.0,
                                  double damping_ratio = 0.02)
      : g_delta_(input_coupling) {
    const double l1 = 0.3, m2 = 1.8, l2 = 0.7;
    const double j1 = 0.5;               // upper arm, hub, elbow motor
    const double j2 = m2 * l2 * l2 / 3;  // forearm about the elbow
    const double mc = m2 * l2 / 2;       // first moment of the forearm
    const double v[2] = {0.53421187, 0.08524349};  // ∫ρ x φ_i
    const double w[2] = {1.05049367, 0.58218609};  // ∫ρ φ_i
    tip_[0] = 2.12958855;                           // φ_i(ℓ2)/ℓ2
    tip_[1] = -2.12958854;
    b0_ = MatrixXd::Zero(4, 4);
    b1_ = MatrixXd::Zero(4, 4);
    b0_(0, 0) = j1 + m2 * l1 * l1 + j2;
    b0_(0, 1) = b0_(1, 0) = j2;
    b0_(1, 1) = j2;
    b1_(0, 0) = 2 * l1 * mc;
    b1_(0, 1) = b1_(1, 0) = l1 * mc;
    for (int i = 0; i < 2; ++i) {
      b0_(0, 2 + i) = b0_(2 + i, 0) = v[i];
      b0_(1, 2 + i) = b0_(2 + i, 1) = v[i];
      b0_(2 + i, 2 + i) = 1.0;
      b1_(0, 2 + i) = b1_(2 + i, 0) = l1 * w[i];
    }
    const double f[2] = {4.7, 14.4};
    k_ = MatrixXd::Zero(4, 4);
    d_ = MatrixXd::Zero(4, 4);
    for (int i = 0; i < 2; ++i) {
      const double om = 2 * std::numbers::pi * f[i] * frequency_scale;
      k_(2 + i, 2 + i) = om * om;
      d_(2 + i, 2 + i) = 2 * damping_ratio * om;
    }
  }

  int joints() const override { return 2; }
  int deformations() const override { return 2; }
  MatrixXd inertia(const VectorXd& q) const override { return b0_ + std::cos(q[1]) * b1_; }
  VectorXd bias(const VectorXd& q, const VectorXd& qd) const override {
    // c = Ḃ q̇ − ½ ∂(q̇ᵀ B q̇)/∂q with ∂B/∂θ2 = −sin θ2 B1 the only dependence.
    const MatrixXd db = -std::sin(q[1]) * b1_;
    VectorXd c = db * qd * qd[1];
    c[1] -= 0.5 * qd.dot(db * qd);
    return c;
  }
  MatrixXd stiffness() const override { return k_; }
  MatrixXd damping() const override { return d_; }
  MatrixXd input_map() const override {
    MatrixXd g = MatrixXd::Zero(4, 2);
    g(0, 0) = g(1, 1) = 1.0;
    g(2, 1) = g_delta_;
    g(3, 1) = -g_delta_;
    return g;
  }
  MatrixXd output_map() const override {
    MatrixXd phi = MatrixXd::Zero(2, 4);
    phi(0, 0) = 1.0;
    phi(1, 1) = 1.0;
    phi(1, 2) = tip_[0];
    phi(1, 3) = tip_[1];
    return phi;
  }

 private:
  MatrixXd b0_, b1_, k_, d_;
  double tip_[2];
  double g_delta_;
};

/// Rest-to-rest 7th-order polynomial (zero velocity, acceleration, jerk at
/// both ends) from y0 to y1 over [0, T], and its first two derivatives.
struct Poly7 {
  double y0, y1, T;
  double operator()(double t, int k) const {
    if (t <= 0) return k == 0 ? y0 : 0.0;
    if (t >= T) return k == 0 ? y1 : 0.0;
    const double s = t / T, a = y1 - y0;
    const double c[4] = {35, -84, 70, -20};
    const int p[4] = {4, 5, 6, 7};
    double r = 0;
    for (int i = 0; i < 4; ++i) {
      double fall = 1;
      for (int m = 0; m < k; ++m) fall *= p[i] - m;
      r += c[i] * fall * std::pow(s, p[i] - k);
    }
    return (k == 0 ? y0 : 0.0) + a * r / std::pow(T, k);
  }
};

}  // namespace flexinv::test

// ---------------------------------------------------------------------------
// N-link arms built from beams (model::Manipulator), for the N-link tests,
// the three-link scenario and the benchmarks.


namespace flexinv::test {

/// One link: rigid when modes == 0, else a uniform beam of `modes` clamped-free modes.
inline model::LinkParameters beam_link(double length, double mass, int modes, double ei, double zeta,
                                       double hub_inertia, double hub_mass) {
  model::LinkParameters l;
  l.length = length;
  l.mass = mass;
  l.flexible = modes > 0;
  l.modes = modes;
  l.flexural_rigidity = modes > 0 ? ei : 0.0;
  if (modes > 0) l.damping_ratio = VectorXd::Constant(modes, zeta);
  l.hub_inertia = hub_inertia;
  l.hub_mass = hub_mass;
  return l;
}

/// The three-link arm of scenarios/three-link.json: a rigid shoulder link
/// (0.4 m, 2 kg), a flexible upper arm with 2 modes (0.5 m, 1 kg, EI 25 N·m²)
/// and a flexible forearm with 1 mode (0.4 m, 0.5 kg, EI 10 N·m²), ζ = 0.02,
/// hubs 0.02/0.01/0.005 kg·m² with 1.0/0.5 kg hub masses at joints 2 and 3,
/// payload 0.1 kg.
inline model::ManipulatorParameters three_link_parameters() {
  model::ManipulatorParameters p;
  p.links = {beam_link(0.4, 2.0, 0, 0.0, 0.0, 0.02, 0.0), beam_link(0.5, 1.0, 2, 25.0, 0.02, 0.01, 1.0),
             beam_link(0.4, 0.5, 1, 10.0, 0.02, 0.005, 0.5)};
  p.payload_mass = 0.1;
  return p;
}

/// A four-link arm with lightly damped zeros: flexible (1 mode, EI 40),
/// rigid, flexible (3 modes, EI 20), rigid; ζ = 0.005 on every mode.
inline model::ManipulatorParameters four_link_parameters() {
  model::ManipulatorParameters p;
  p.links = {beam_link(0.4, 1.5, 1, 40.0, 0.005, 0.02, 0.0), beam_link(0.3, 1.0, 0, 0.0, 0.0, 0.01, 0.8),
             beam_link(0.5, 0.8, 3, 20.0, 0.005, 0.005, 0.5), beam_link(0.25, 0.3, 0, 0.0, 0.0, 0.002, 0.3)};
  p.payload_mass = 0.05;
  return p;
}

/// Rest-to-rest Poly7 tip path from y0 to y1 (one entry per output) in T.
inline inversion::TipPath poly7_path(const VectorXd& y0, const VectorXd& y1, double T) {
  return [y0, y1, T](double t) {
    const Eigen::Index n = y0.size();
    inversion::TipSample s{VectorXd(n), VectorXd(n), VectorXd(n)};
    for (Eigen::Index i = 0; i < n; ++i) {
      const Poly7 p{y0[i], y1[i], T};
      s.y[i] = p(t, 0);
      s.y_dot[i] = p(t, 1);
      s.y_ddot[i] = p(t, 2);
    }
    return s;
  };
}

/// Independent check of an inversion: CVODE on the nonlinear model driven by
/// τ_d alone (no feedback) from the reference state at t0; the largest tip
/// error ‖y(t) − y_d(t)‖∞ (rad) over `outputs` uniform times in [t0, t1].
inline double open_loop_tip_error(const model::FlexibleModel& m, const inversion::NominalTrajectory& nom,
                                  double t0, double t1, int outputs = 121) {
  const VectorXd x0 = nom.state(t0);
  const int nq = m.dofs();
  const sim::InitialState init{t0, x0.head(nq), x0.tail(nq)};
  const VectorXd times = VectorXd::LinSpaced(outputs, t0, t1);
  sim::CvodeSettings cs;
  cs.rtol = 1e-11;
  cs.atol = 1e-13;
  const sim::Trajectory tr =
      sim::simulate(m, sim::Signal([&](double t) { return nom.torque(t); }), init, times, cs);
  double err = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k)
    err = std::max(err, (tr.y.col(k) - nom.tip(times[k]).y).lpNorm<Eigen::Infinity>());
  return err;
}

/// An N-link test case: arm, tip path and motion time.
struct ArmCase {
  std::string name;
  model::ManipulatorParameters parameters;
  VectorXd y1;  ///< final tip angles (rad), from 0
  double T = 2.0;
};

/// The 3- and 4-link arms of the N-link tests.
inline std::vector<ArmCase> arm_cases() {
  return {{"three-link", three_link_parameters(), (VectorXd(3) << 0.25, -0.2, 0.15).finished(), 2.0},
          {"four-link", four_link_parameters(), (VectorXd(4) << 0.2, -0.15, 0.15, 0.1).finished(), 2.0}};
}

}  // namespace flexinv::test
