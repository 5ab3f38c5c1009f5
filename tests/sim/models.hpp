#pragma once
// Small test models for the simulator tests, written here independently of
// include/flexinv/model (analytic ∂B/∂q, Coriolis from the Christoffel symbols).

#include "flexinv/model/interface.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace simtest {

using flexinv::MatrixXd;
using flexinv::VectorXd;

// Base: c(q, q̇) = Σ_k (∂B/∂q_k q̇_k) q̇ − ½ (q̇ᵀ ∂B/∂q_i q̇)_i.
class ChristoffelModel : public flexinv::model::FlexibleModel {
 public:
  virtual std::vector<MatrixXd> inertia_partials(const VectorXd& q) const = 0;
  VectorXd bias(const VectorXd& q, const VectorXd& qd) const override {
    const auto dB = inertia_partials(q);
    const int n = dofs();
    VectorXd c = VectorXd::Zero(n);
    for (int k = 0; k < n; ++k) c += dB[k] * qd * qd(k);
    for (int i = 0; i < n; ++i) c(i) -= 0.5 * qd.dot(dB[i] * qd);
    return c;
  }
};

// q = (θ1, θ2, δ): two joints and one forearm mode, inertia depending on θ2
// (cos θ2 couplings) and on δ (μ δ² in b11, no Assumption 3); the input map
// reaches the deformation row (g) and the damping can be switched off.
class Arm3 : public ChristoffelModel {
 public:
  double a1 = 0.8, a2 = 0.3, a3 = 0.15, e = 0.2, f = 0.1, mu = 0.5;
  double omega = 2 * std::numbers::pi * 3.0, zeta = 0.02, g = 0.5, phi = -0.8;

  int joints() const override { return 2; }
  int deformations() const override { return 1; }
  MatrixXd inertia(const VectorXd& q) const override {
    const double c2 = std::cos(q(1)), d = q(2);
    MatrixXd B(3, 3);
    B << a1 + 2 * a3 * c2 + mu * d * d, a2 + a3 * c2, e * c2 + f,  //
        a2 + a3 * c2, a2, f,                                       //
        e * c2 + f, f, 1.0;
    return B;
  }
  std::vector<MatrixXd> inertia_partials(const VectorXd& q) const override {
    const double s2 = std::sin(q(1)), d = q(2);
    std::vector<MatrixXd> dB(3, MatrixXd::Zero(3, 3));
    dB[1] << -2 * a3 * s2, -a3 * s2, -e * s2,  //
        -a3 * s2, 0, 0,                        //
        -e * s2, 0, 0;
    dB[2](0, 0) = 2 * mu * d;
    return dB;
  }
  MatrixXd stiffness() const override {
    MatrixXd K = MatrixXd::Zero(3, 3);
    K(2, 2) = omega * omega;
    return K;
  }
  MatrixXd damping() const override {
    MatrixXd D = MatrixXd::Zero(3, 3);
    D(2, 2) = 2 * zeta * omega;
    return D;
  }
  MatrixXd input_map() const override {
    MatrixXd G = MatrixXd::Zero(3, 2);
    G(0, 0) = 1;
    G(1, 1) = 1;
    G(2, 1) = g;
    return G;
  }
  MatrixXd output_map() const override {
    MatrixXd P = MatrixXd::Zero(2, 3);
    P(0, 0) = 1;
    P(1, 1) = 1;
    P(1, 2) = phi;
    return P;
  }
};

// A linear model: constant M, K, D, zero bias.
class LinearTestModel : public flexinv::model::FlexibleModel {
 public:
  MatrixXd M, K, D, G, Phi;
  int nj = 1;
  int joints() const override { return nj; }
  int deformations() const override { return static_cast<int>(M.rows()) - nj; }
  int inputs() const override { return static_cast<int>(G.cols()); }
  int outputs() const override { return static_cast<int>(Phi.rows()); }
  MatrixXd inertia(const VectorXd&) const override { return M; }
  VectorXd bias(const VectorXd& q, const VectorXd&) const override {
    return VectorXd::Zero(q.size());
  }
  MatrixXd stiffness() const override { return K; }
  MatrixXd damping() const override { return D; }
  MatrixXd input_map() const override { return G; }
  MatrixXd output_map() const override { return Phi; }
};

// A single flexible link (hub θ + two modes) of the structure of Piazzi &
// Visioli eq. (4): M = [J m1 m2; m1 1 0; m2 0 1], K = diag(0, ω1², ω2²),
// D = diag(0, 2ζ1ω1, 2ζ2ω2), torque on the hub only, y = θ + Σ φ_i(h)/h δ_i.
inline LinearTestModel single_link() {
  LinearTestModel m;
  m.nj = 1;
  const double w1 = 2 * std::numbers::pi * 2.0, w2 = 2 * std::numbers::pi * 11.0;
  m.M.resize(3, 3);
  m.M << 1.2, 0.45, -0.2,  //
      0.45, 1.0, 0.0,      //
      -0.2, 0.0, 1.0;
  m.K = MatrixXd::Zero(3, 3);
  m.K(1, 1) = w1 * w1;
  m.K(2, 2) = w2 * w2;
  m.D = MatrixXd::Zero(3, 3);
  m.D(1, 1) = 2 * 0.03 * w1;
  m.D(2, 2) = 2 * 0.01 * w2;
  m.G = MatrixXd::Zero(3, 1);
  m.G(0, 0) = 1.0;
  m.Phi.resize(1, 3);
  m.Phi << 1.0, 1.6, -1.2;
  return m;
}

// A two-input mass-spring-damper chain with a rigid-body mode, the input also
// reaching a deformation row.
inline LinearTestModel mass_spring() {
  LinearTestModel m;
  m.nj = 2;
  m.M.resize(4, 4);
  m.M << 2.0, 0.3, 0.2, 0.0,  //
      0.3, 1.0, 0.1, 0.2,     //
      0.2, 0.1, 1.0, 0.0,     //
      0.0, 0.2, 0.0, 1.0;
  m.K = MatrixXd::Zero(4, 4);
  m.K.bottomRightCorner(2, 2) << 400.0, -50.0, -50.0, 3000.0;
  m.K(1, 1) = 20.0;
  m.D = 0.002 * m.K;
  m.D(0, 0) = 0.1;
  m.G = MatrixXd::Zero(4, 2);
  m.G(0, 0) = 1;
  m.G(1, 1) = 1;
  m.G(3, 1) = 0.7;
  m.Phi = MatrixXd::Zero(2, 4);
  m.Phi(0, 0) = 1;
  m.Phi(1, 1) = 1;
  m.Phi(1, 2) = 0.5;
  m.Phi(1, 3) = -0.3;
  return m;
}

// Transition polynomial of degree 7 (zero velocity, acceleration and jerk at
// both ends): s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = t/T clamped to [0, 1];
// returns value, first and second derivatives in t.
struct Poly7 {
  double T = 1.0;
  double value(double t) const {
    const double x = std::clamp(t / T, 0.0, 1.0);
    return x * x * x * x * (35 - 84 * x + 70 * x * x - 20 * x * x * x);
  }
  double d1(double t) const {
    if (t <= 0 || t >= T) return 0.0;
    const double x = t / T;
    return x * x * x * (140 - 420 * x + 420 * x * x - 140 * x * x * x) / T;
  }
  double d2(double t) const {
    if (t <= 0 || t >= T) return 0.0;
    const double x = t / T;
    return x * x * (420 - 1680 * x + 2100 * x * x - 840 * x * x * x) / (T * T);
  }
};

inline VectorXd linspace(double a, double b, int n) { return VectorXd::LinSpaced(n, a, b); }

}  // namespace simtest
