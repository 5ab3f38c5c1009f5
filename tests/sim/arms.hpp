#pragma once
// Beam-built N-link arms (model::Manipulator) and one closed-loop move for
// them, shared by the simulator tests and bench/simulation.cpp:
//  - three_link_arm(): the arm of issue #10 — links with 1, 2 and 1 modes,
//    EI = 60 / 25 / 10 N·m², ζ = 0.02 on every mode;
//  - all_flexible_arm(N): N identical flexible links of 2 modes each;
//  - ClosedLoopMove: joints through `stroke` along a degree-7 transition in
//    T = 2 s, simulated on [−0.5, 2.5] s (3 s) with the joint PD of De Luca,
//    Panzieri & Ulivi eq. (20) and the rigid-body inverse-dynamics torque as
//    feedforward (δ_d = 0, θ_d = the joint path), precomputed on a 5 ms grid
//    and interpolated by cubic Hermite pieces so that the simulator's cost is
//    what is measured.

#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace simtest {

inline flexinv::model::ManipulatorParameters three_link_parameters() {
  using flexinv::VectorXd;
  using flexinv::model::LinkParameters;
  flexinv::model::ManipulatorParameters p;
  const double lengths[3] = {0.5, 0.4, 0.3}, masses[3] = {1.2, 0.8, 0.4};
  const double ei[3] = {60.0, 25.0, 10.0};
  const int modes[3] = {1, 2, 1};
  const double hub_inertia[3] = {0.02, 0.008, 0.003}, hub_mass[3] = {0.0, 0.8, 0.4};
  for (int i = 0; i < 3; ++i) {
    LinkParameters l;
    l.length = lengths[i];
    l.mass = masses[i];
    l.flexible = true;
    l.modes = modes[i];
    l.flexural_rigidity = ei[i];
    l.damping_ratio = VectorXd::Constant(modes[i], 0.02);
    l.hub_inertia = hub_inertia[i];
    l.hub_mass = hub_mass[i];
    p.links.push_back(l);
  }
  p.payload_mass = 0.2;
  p.payload_inertia = 0.0005;
  return p;
}

/// The 3-link arm of issue #10 (1, 2, 1 modes; EI 60/25/10 N·m²; ζ = 0.02).
inline flexinv::model::Manipulator three_link_arm() {
  return flexinv::model::Manipulator(three_link_parameters());
}

/// N identical flexible links (0.5 m, 1 kg, EI 40 N·m², 2 modes, ζ = 0.02),
/// hubs of 0.5 kg and 0.005 kg·m² between them, a 0.2 kg payload.
inline flexinv::model::Manipulator all_flexible_arm(int links) {
  using flexinv::VectorXd;
  flexinv::model::ManipulatorParameters p;
  for (int i = 0; i < links; ++i) {
    flexinv::model::LinkParameters l;
    l.length = 0.5;
    l.mass = 1.0;
    l.flexible = true;
    l.modes = 2;
    l.flexural_rigidity = 40.0;
    l.damping_ratio = VectorXd::Constant(2, 0.02);
    l.hub_inertia = 0.005;
    l.hub_mass = i == 0 ? 0.0 : 0.5;
    p.links.push_back(l);
  }
  p.payload_mass = 0.2;
  return flexinv::model::Manipulator(p);
}

/// The joint stroke of the 3-link move: 0.25, −0.2, 0.15 rad.
inline flexinv::VectorXd three_link_stroke() {
  return (flexinv::VectorXd(3) << 0.25, -0.2, 0.15).finished();
}

/// s(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷, x = t/T clamped, and two t-derivatives.
struct Transition7 {
  double T = 2.0;
  double s0(double t) const {
    const double x = std::clamp(t / T, 0.0, 1.0);
    return x * x * x * x * (35 - 84 * x + 70 * x * x - 20 * x * x * x);
  }
  double s1(double t) const {
    if (t <= 0 || t >= T) return 0;
    const double x = t / T;
    return x * x * x * (140 - 420 * x + 420 * x * x - 140 * x * x * x) / T;
  }
  double s2(double t) const {
    if (t <= 0 || t >= T) return 0;
    const double x = t / T;
    return x * x * (420 - 1680 * x + 2100 * x * x - 840 * x * x * x) / (T * T);
  }
};

/// A closed-loop move of any FlexibleModel with G = [I; 0] (see the file comment).
struct ClosedLoopMove {
  flexinv::sim::PdLoop loop;
  flexinv::VectorXd times;
  flexinv::sim::InitialState x0;
  flexinv::VectorXd stroke;
  Transition7 path;
  // Feedforward samples (value and slope) on [0, T], 5 ms apart.
  double dt = 0.005;
  std::vector<flexinv::VectorXd> tau, tau_dot;

  ClosedLoopMove(const ClosedLoopMove&) = delete;  // the loop's signals capture `this`
  ClosedLoopMove& operator=(const ClosedLoopMove&) = delete;
  ClosedLoopMove(const flexinv::model::FlexibleModel& m, const flexinv::VectorXd& stroke_in,
                 double kp = 100.0, double kd = 8.0)
      : stroke(stroke_in) {
    using flexinv::VectorXd;
    const int n = m.dofs(), nj = m.joints();
    auto inverse_dynamics = [&](double t) {
      VectorXd q = VectorXd::Zero(n), qd = VectorXd::Zero(n), qdd = VectorXd::Zero(n);
      q.head(nj) = path.s0(t) * stroke;
      qd.head(nj) = path.s1(t) * stroke;
      qdd.head(nj) = path.s2(t) * stroke;
      return VectorXd((m.inertia(q) * qdd + m.bias(q, qd)).head(nj));
    };
    const int samples = static_cast<int>(std::lround(path.T / dt));
    for (int k = 0; k <= samples; ++k) {
      const double t = k * dt, h = 1e-5;
      tau.push_back(inverse_dynamics(t));
      tau_dot.push_back((inverse_dynamics(t + h) - inverse_dynamics(t - h)) / (2 * h));
    }
    tau_dot.front().setZero();
    tau_dot.back().setZero();
    loop.tau_d = [this](double t) -> VectorXd { return feedforward(t); };
    loop.theta_d = [this](double t) -> VectorXd { return path.s0(t) * stroke; };
    loop.theta_dot_d = [this](double t) -> VectorXd { return path.s1(t) * stroke; };
    loop.F_P = flexinv::MatrixXd::Identity(nj, nj) * kp;
    loop.F_D = flexinv::MatrixXd::Identity(nj, nj) * kd;
    times = VectorXd::LinSpaced(301, -0.5, 2.5);
    x0.t0 = times(0);
    x0.q = VectorXd::Zero(n);
    x0.qdot = VectorXd::Zero(n);
  }

  /// Cubic Hermite interpolation of the sampled inverse-dynamics torque (zero outside [0, T]).
  flexinv::VectorXd feedforward(double t) const {
    if (t <= 0 || t >= path.T) return flexinv::VectorXd::Zero(tau.front().size());
    const double u = t / dt;
    const auto k = std::min(static_cast<std::size_t>(u), tau.size() - 2);
    const double s = u - static_cast<double>(k);
    const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
    const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
    return h00 * tau[k] + h10 * dt * tau_dot[k] + h01 * tau[k + 1] + h11 * dt * tau_dot[k + 1];
  }

  /// Largest joint tracking error max_t |θ(t) − θ_d(t)| (rad).
  double max_joint_error(const flexinv::sim::Trajectory& tr) const {
    double e = 0;
    for (Eigen::Index k = 0; k < tr.t.size(); ++k)
      e = std::max(e, (tr.q.col(k).head(stroke.size()) - path.s0(tr.t(k)) * stroke)
                          .cwiseAbs()
                          .maxCoeff());
    return e;
  }
};

}  // namespace simtest
