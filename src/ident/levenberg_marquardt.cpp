#include "flexinv/ident/levenberg_marquardt.hpp"

#include "flexinv/error.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace flexinv::ident {

MatrixXd numeric_jacobian(const Residual& f, const VectorXd& x, Eigen::Index rows, double rel,
                          int* evals) {
  MatrixXd J(rows, x.size());
  const double xmax = x.size() ? x.cwiseAbs().maxCoeff() : 0.0;
  VectorXd xp = x, rp(rows), rm(rows);
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = rel * std::max({std::abs(x(j)), rel * xmax, 1e-12});
    xp(j) = x(j) + h;
    const bool okp = f(xp, rp);
    xp(j) = x(j) - h;
    const bool okm = f(xp, rm);
    xp(j) = x(j);
    if (evals) *evals += 2;
    if (okp && okm)
      J.col(j) = (rp - rm) / (2 * h);
    else {
      VectorXd r0(rows);
      f(x, r0);
      J.col(j) = okp ? VectorXd((rp - r0) / h) : VectorXd((r0 - rm) / h);
    }
  }
  return J;
}

LmResult levenberg_marquardt(const Residual& f, const VectorXd& x0, const LmSettings& s) {
  using flexinv::detail::require_positive;
  require_positive("LmSettings::max_iterations", s.max_iterations);
  require_positive("LmSettings::gradient_tol", s.gradient_tol);
  require_positive("LmSettings::step_tol", s.step_tol);
  require_positive("LmSettings::cost_tol", s.cost_tol);
  require_positive("LmSettings::initial_damping", s.initial_damping);
  require_positive("LmSettings::difference_step", s.difference_step);
  LmResult res;
  res.x = x0;
  VectorXd r;
  // The residual's size is whatever f makes it.
  r.resize(0);
  if (!f(res.x, r) || !r.allFinite()) {
    res.status = LmStatus::not_finite;
    res.message = "the residual is not finite at the start point";
    res.residual = r;
    res.evaluations = 1;
    return res;
  }
  res.evaluations = 1;
  const Eigen::Index m = r.size(), n = x0.size();
  double cost = 0.5 * r.squaredNorm();
  MatrixXd J = numeric_jacobian(f, res.x, m, s.difference_step, &res.evaluations);
  double lambda = -1, nu = 2;
  VectorXd rn(m);
  bool fresh = true;
  for (;;) {
    // Column scaling (Marquardt): solve in y = D x with D = column norms of J.
    VectorXd d = J.colwise().norm().transpose();
    for (Eigen::Index j = 0; j < n; ++j) d(j) = d(j) > 0 ? d(j) : 1.0;
    const MatrixXd Js = J * d.cwiseInverse().asDiagonal();
    const MatrixXd A = Js.transpose() * Js;
    const VectorXd g = Js.transpose() * r;
    if (fresh && g.cwiseAbs().maxCoeff() <= s.gradient_tol * std::sqrt(double(n)) * r.norm()) {
      res.status = LmStatus::gradient;
      res.message = "converged: scaled gradient below gradient_tol";
      break;
    }
    if (lambda < 0) lambda = s.initial_damping * A.diagonal().maxCoeff();
    if (res.iterations >= s.max_iterations) {
      res.status = LmStatus::max_iterations;
      res.message = flexinv::detail::message("not converged in ", s.max_iterations, " iterations");
      break;
    }
    ++res.iterations;
    MatrixXd Ad = A;
    Ad.diagonal().array() += lambda;
    const VectorXd dy = -Ad.ldlt().solve(g);
    const VectorXd dx = d.cwiseInverse().asDiagonal() * dy;
    if (dx.norm() <= s.step_tol * (res.x.norm() + s.step_tol)) {
      res.status = LmStatus::step;
      res.message = "converged: step below step_tol";
      break;
    }
    const VectorXd xn = res.x + dx;
    ++res.evaluations;
    const bool okn = f(xn, rn) && rn.allFinite();
    const double costn = okn ? 0.5 * rn.squaredNorm() : HUGE_VAL;
    const double predicted = 0.5 * dy.dot(lambda * dy - g);  // > 0
    const double rho = okn ? (cost - costn) / predicted : -1;
    if (rho > 0) {
      const double rel_drop = (cost - costn) / std::max(cost, 1e-300);
      res.x = xn;
      r = rn;
      cost = costn;
      J = numeric_jacobian(f, res.x, m, s.difference_step, &res.evaluations);
      lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3));
      nu = 2;
      fresh = true;
      if (rel_drop < s.cost_tol) {
        res.status = LmStatus::cost;
        res.message = "converged: relative cost decrease below cost_tol";
        break;
      }
    } else {
      lambda *= nu;
      nu *= 2;
      fresh = false;
      if (!std::isfinite(lambda) || lambda > 1e300) {
        res.status = LmStatus::step;
        res.message = "converged: no descent step left (damping exhausted)";
        break;
      }
    }
  }
  res.residual = r;
  res.jacobian = J;
  res.cost = cost;
  return res;
}

}  // namespace flexinv::ident
