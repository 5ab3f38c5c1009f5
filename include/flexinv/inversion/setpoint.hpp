#pragma once
/// \file inversion/setpoint.hpp
/// Set-point switching (Jetto, Orsini & Romagnoli, Remark 1): at instants t_h
/// the set-point jumps to a new value; each transition is solved on line from
/// the closed-loop state the previous one left, with the same design matrix
/// (built once), and the computation time of each solve is reported.

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/traj/scurve.hpp"

#include <chrono>
#include <vector>

namespace flexinv::inversion {

/// One transition of a set-point sequence.
template <class Scalar = double>
struct SetpointSegment {
  Scalar t_start = 0;             ///< switching instant t_h
  Scalar from = 0, to = 0;        ///< previous and new set-point
  Vector<Scalar> x_start;         ///< closed-loop state at t_h
  PseudoSolution<Scalar> solution;  ///< r_t, û_t on [t_h, t_h + t_t] (local time)
  double compute_time_s = 0;      ///< wall time of the on-line solve (b, Dᵀb and the LSQ)
};

/// Solves the transitions of a set-point sequence: values[h] is reached from
/// values[h-1] (values[-1] = y_initial) by an S-curve of duration transition_time started
/// at times[h]. Requires times increasing with gaps > t_t (Remark 1), times[0] = 0
/// is the start of the first transition. x0: the closed-loop state at times[0]
/// (empty: at rest at y_initial). Throws InvalidArgument on bad sequences and as
/// PseudoInverter::solve; stops after the first segment whose solution has status
/// infeasible (that segment is the last one returned: check solution.status).
template <class Scalar = double>
std::vector<SetpointSegment<Scalar>> switch_setpoints(const PseudoInverter<Scalar>& inv, Approach approach,
                                                      const std::vector<Scalar>& times,
                                                      const std::vector<Scalar>& values, Scalar y_initial,
                                                      Scalar transition_time, const Vector<Scalar>& x0 = {}) {
  ::flexinv::detail::require_size("setpoint values", static_cast<long>(values.size()),
                                  static_cast<long>(times.size()), "one value per switching instant");
  ::flexinv::detail::require(!times.empty(), "setpoint times must not be empty");
  const Scalar tt = inv.settings().transient_time;
  for (size_t h = 1; h < times.size(); ++h)
    ::flexinv::detail::require(times[h] - times[h - 1] > tt, "setpoint times[", h, "] - times[", h - 1, "] = ",
                               times[h] - times[h - 1], " must exceed t_t = ", tt,
                               " (Remark 1: each transient must end before the next switch)");
  std::vector<SetpointSegment<Scalar>> out;
  Vector<Scalar> x = x0;
  if (x.size() == 0) {  // at rest at y_initial: x = -A⁻¹ B r~ with r~ = y_initial / W_ry(0)
    const auto& sys = inv.closed_loop();
    x = -sys.A.partialPivLu().solve(sys.B.col(0)) * (y_initial / inv.dc_gain_y());
  }
  Scalar from = y_initial;
  for (size_t h = 0; h < times.size(); ++h) {
    SetpointSegment<Scalar> seg;
    seg.t_start = times[h];
    seg.from = from;
    seg.to = values[h];
    seg.x_start = x;
    const traj::SCurve<Scalar> shape(Scalar(0), transition_time, from, values[h]);
    const auto t0 = std::chrono::steady_clock::now();
    seg.solution = inv.solve(approach, [&](Scalar t) { return shape(t); }, values[h], transition_time, x);
    seg.compute_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (seg.solution.status == PseudoStatus::infeasible) {
      out.push_back(std::move(seg));
      break;
    }
    if (h + 1 < times.size()) {
      Vector<Scalar> grid(1);
      grid(0) = times[h + 1] - times[h];
      x = simulate(inv.closed_loop(), seg.solution, grid, x).x_end;
    }
    from = values[h];
    out.push_back(std::move(seg));
  }
  return out;
}

// The double instantiations are compiled once, in src/inversion/pseudo.cpp (compile time,
// docs/build.md); a consumer only links them.
extern template std::vector<SetpointSegment<double>> switch_setpoints<double>(
    const PseudoInverter<double>&, Approach, const std::vector<double>&, const std::vector<double>&, double, double,
    const Vector<double>&);

}  // namespace flexinv::inversion
