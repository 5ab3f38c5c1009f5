#pragma once
/// \file inversion/tip_path.hpp
/// The rest-to-rest desired tip path of the manipulator methods: per output
/// y_d,i(t) = y0_i + p_l(t/T) (y1_i − y0_i) with the transition polynomial
/// p_l of degree 2l + 1 (Piazzi & Visioli, eq. (8); De Luca, Panzieri &
/// Ulivi use the 7th-order one, l = 3), y0 before t = 0, y1 after T.

#include "flexinv/error.hpp"
#include "flexinv/inversion/deformation.hpp"
#include "flexinv/traj/transition.hpp"

#include <cstddef>
#include <vector>

namespace flexinv::inversion {

/// The tip path from rest at `y0` (t ≤ 0) to rest at `y1` (t ≥ T), one entry
/// per output (rad), transition order `order` (C^order; 3: a 7th-order
/// polynomial). Throws InvalidArgument for sizes that differ, T ≤ 0, an order
/// outside the transition polynomials' range, or non-finite entries.
inline TipPath rest_to_rest_tip_path(const VectorXd& y0, const VectorXd& y1, double T, int order = 3) {
  flexinv::detail::require_size("rest_to_rest_tip_path: y1", y1.size(), y0.size());
  flexinv::detail::require(y0.size() > 0, "rest_to_rest_tip_path: y0 is empty; give one entry per output");
  flexinv::detail::require_all_finite("rest_to_rest_tip_path: y0", y0);
  flexinv::detail::require_positive("rest_to_rest_tip_path: T", T);
  const Eigen::Index n = y0.size();
  std::vector<traj::TransitionPolynomial<double>> polys;
  for (Eigen::Index i = 0; i < n; ++i) polys.emplace_back(order, y1[i] - y0[i], T);
  return [polys, y0, n](double t) {
    TipSample s{VectorXd(n), VectorXd(n), VectorXd(n)};
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& p = polys[static_cast<std::size_t>(i)];
      s.y[i] = y0[i] + p.derivative(t, 0);
      s.y_dot[i] = p.derivative(t, 1);
      s.y_ddot[i] = p.derivative(t, 2);
    }
    return s;
  };
}

}  // namespace flexinv::inversion
