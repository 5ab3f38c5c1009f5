#pragma once
/// \file progress.hpp
/// A progress hook for the iterative methods (minimum-time search, FFT
/// inversion, ILC, the compare sweep): the solver calls it once per step with
/// a small struct and never prints. The hook must not throw; it cannot change
/// the result (the solver reads nothing back).

#include <chrono>
#include <functional>

namespace flexinv {

/// One step of an iterative method, as passed to a ProgressCallback.
struct Progress {
  const char* stage = "";  ///< what is iterated: "bracket", "bisection", "certificate", "fft", "ilc", "sweep"
  long iteration = 0;      ///< steps done so far in this call (1 on the first call)
  long total = 0;          ///< steps expected (an upper bound: the iteration cap, the runs); 0 unknown
  /// The step's figure: the τ just checked (s) for the minimum-time search; the
  /// step max‖δ^(k+1) − δ^(k)‖∞ for FFT; max_t ‖e‖∞ (N·m) for ILC; the run index for the sweep.
  double figure = 0;
  double elapsed_s = 0;    ///< wall time since the call began (s)
};

/// Called by an iterative method after each step; empty (the default): not called.
using ProgressCallback = std::function<void(const Progress&)>;

namespace detail {

/// Calls `cb` (when set) with the step, timing from `start`.
inline void report_progress(const ProgressCallback& cb, const char* stage, long iteration, long total,
                            double figure, std::chrono::steady_clock::time_point start) {
  if (!cb) return;
  Progress p;
  p.stage = stage;
  p.iteration = iteration;
  p.total = total;
  p.figure = figure;
  p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cb(p);
}

}  // namespace detail
}  // namespace flexinv
