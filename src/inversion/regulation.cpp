#include "flexinv/inversion/regulation.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/LU>
#pragma GCC diagnostic pop

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace flexinv::inversion {

namespace {

// T_c(x), T_c'(x), T_c''(x) for c = 0..p (derivatives with respect to x).
void chebyshev(double x, int p, VectorXd& t0, VectorXd& t1, VectorXd& t2) {
  t0.resize(p + 1);
  t1.resize(p + 1);
  t2.resize(p + 1);
  t0[0] = 1;
  t1[0] = 0;
  t2[0] = 0;
  if (p >= 1) {
    t0[1] = x;
    t1[1] = 1;
    t2[1] = 0;
  }
  for (int n = 1; n < p; ++n) {
    t0[n + 1] = 2 * x * t0[n] - t0[n - 1];
    t1[n + 1] = 2 * t0[n] + 2 * x * t1[n] - t1[n - 1];
    t2[n + 1] = 4 * t1[n] + 2 * x * t2[n] - t2[n - 1];
  }
}

}  // namespace

void RegulationSettings::validate() const {
  validate_settings(*this);  // the ranges of RegulationSettings::fields()
  if (theta_bar) flexinv::detail::require_all_finite("RegulationSettings.theta_bar", *theta_bar);
}

DeformationSample RegulatedDeformation::sample(double t) const {
  const Eigen::Index ne = c_.rows();
  if (t < 0) return {rest0_, VectorXd::Zero(ne), VectorXd::Zero(ne)};
  if (t > T_) return {rest1_, VectorXd::Zero(ne), VectorXd::Zero(ne)};
  const double x = 2 * t / T_ - 1, s = 2 / T_;
  VectorXd b0, b1, b2;
  chebyshev(x, static_cast<int>(c_.cols()) - 1, b0, b1, b2);
  return {c_ * b0, s * (c_ * b1), s * s * (c_ * b2)};
}

RegulationResult invert_regulation(const DeformationDynamics& dyn, const TipPath& path, double T,
                                   const RegulationSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  flexinv::detail::require_positive("motion time T (s)", T);
  flexinv::detail::require(static_cast<bool>(path), "tip path must be set (got an empty function)");
  const int ne = dyn.deformations();
  const int p = settings.degree;
  const int nodes = p + 1;

  RegulationResult res;
  const VectorXd rest0 = dyn.rest_deformation(path(0.0).y);
  const VectorXd rest1 = dyn.rest_deformation(path(T).y);
  res.theta_bar = settings.theta_bar ? *settings.theta_bar : dyn.joint_angles(path(T).y, rest1);
  flexinv::detail::require_size("regulation.theta_bar", res.theta_bar.size(), dyn.joints());
  res.linearization = dyn.linearize(res.theta_bar);
  const LinearDeformation& lin = res.linearization;

  // Collocation operator at the Chebyshev nodes: rows (node i, channel r),
  // columns (coefficient c, channel q) — B̄ T_c'' s² + D̄ T_c' s + K̄ T_c.
  std::vector<TipSample> tips;
  std::vector<double> times;
  const double sc = 2 / T;
  MatrixXd op(ne * nodes, ne * nodes), val(nodes, nodes), der(nodes, nodes), der2(nodes, nodes);
  for (int i = 0; i < nodes; ++i) {
    const double x = std::cos(std::numbers::pi * (i + 0.5) / nodes);
    times.push_back(0.5 * T * (1 + x));
    tips.push_back(path(times.back()));
    VectorXd b0, b1, b2;
    chebyshev(x, p, b0, b1, b2);
    val.row(i) = b0.transpose();
    der.row(i) = sc * b1.transpose();
    der2.row(i) = sc * sc * b2.transpose();
  }
  for (int i = 0; i < nodes; ++i)
    for (int c = 0; c < nodes; ++c)
      op.block(i * ne, c * ne, ne, ne) =
          lin.mass * der2(i, c) + lin.damping * der(i, c) + lin.stiffness * val(i, c);
  Eigen::PartialPivLU<MatrixXd> lu(op);

  MatrixXd coef = MatrixXd::Zero(ne, nodes);
  auto at_node = [&](const MatrixXd& c, int i) {
    return DeformationSample{c * val.row(i).transpose(), c * der.row(i).transpose(), c * der2.row(i).transpose()};
  };
  double first = 0.0;
  res.status = DeformationStatus::max_iterations;
  res.message = flexinv::detail::message("no convergence to ", settings.tolerance, " within ",
                                         settings.max_iterations, " iterations");
  VectorXd rhs(ne * nodes);
  for (int it = 1; it <= settings.max_iterations; ++it) {
    for (int i = 0; i < nodes; ++i) {
      const DeformationSample d = at_node(coef, i);
      const VectorXd f = dyn.residual(tips[static_cast<std::size_t>(i)], d) -
                         (lin.mass * d.delta_ddot + lin.damping * d.delta_dot + lin.stiffness * d.delta);
      rhs.segment(i * ne, ne) = -f;
    }
    const VectorXd sol = lu.solve(rhs);
    MatrixXd next(ne, nodes);
    for (int c = 0; c < nodes; ++c) next.col(c) = sol.segment(c * ne, ne);
    const double step = next.allFinite() ? (next - coef).lpNorm<Eigen::Infinity>()
                                         : std::numeric_limits<double>::infinity();
    res.residual_history.push_back(step);
    res.iterations = it;
    flexinv::detail::report_progress(settings.progress, "regulation", it, settings.max_iterations, step, start);
    if (it == 1) first = step;
    if (!std::isfinite(step) || step > settings.divergence_factor * first) {
      res.status = DeformationStatus::diverged;
      res.message = flexinv::detail::message("coefficient step ", step, " at iteration ", it, " grew beyond ",
                                             settings.divergence_factor, " × the first step ", first);
      break;
    }
    coef = next;
    double deflection = 0;
    for (int i = 0; i < nodes; ++i)
      deflection = std::max(deflection, dyn.tip_deflection(at_node(coef, i).delta).lpNorm<Eigen::Infinity>());
    if (deflection > settings.max_tip_deflection) {
      res.status = DeformationStatus::diverged;
      res.message = flexinv::detail::message("tip deflection ", deflection, " rad exceeds max_tip_deflection ",
                                             settings.max_tip_deflection, " rad at iteration ", it,
                                             ": the path leaves the small-deformation model (Assumption 1)");
      break;
    }
    if (step <= settings.tolerance) {
      res.status = DeformationStatus::converged;
      res.message = flexinv::detail::message("coefficient step ", step, " <= ", settings.tolerance);
      break;
    }
  }
  res.delta = RegulatedDeformation(T, coef, rest0, rest1);
  double r = 0;
  for (int k = 0; k < settings.check_points; ++k) {
    const double t = T * k / (settings.check_points - 1);
    const DeformationSample d = res.delta.sample(t);
    r = std::max(r, dyn.residual(path(t), d).lpNorm<Eigen::Infinity>());
    res.max_tip_deflection = std::max(res.max_tip_deflection, dyn.tip_deflection(d.delta).lpNorm<Eigen::Infinity>());
  }
  res.final_residual = r;
  res.preload_jump = (res.delta.sample(0.0).delta - rest0).lpNorm<Eigen::Infinity>();
  res.discharge_jump = (res.delta.sample(T).delta - rest1).lpNorm<Eigen::Infinity>();
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace flexinv::inversion
