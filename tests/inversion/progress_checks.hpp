#pragma once
// The progress-hook checks shared by the iterative inversions' tests (FFT, ILC,
// regulation): one call per iteration, in order, with the iteration's figure.

#include "flexinv/progress.hpp"

#include <catch2/catch.hpp>

#include <string>
#include <vector>

namespace flexinv::test {

/// `seen` holds exactly one call per entry of `figures` (the result's
/// residual_history), numbered from 1, with `stage`, `total`, the figure itself
/// and non-decreasing elapsed times.
inline void check_progress_calls(const std::vector<Progress>& seen, const char* stage, long total,
                                 const std::vector<double>& figures) {
  REQUIRE(seen.size() == figures.size());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    CHECK(std::string(seen[i].stage) == stage);
    CHECK(seen[i].iteration == static_cast<long>(i + 1));
    CHECK(seen[i].total == total);
    CHECK(seen[i].figure == figures[i]);
    if (i > 0) CHECK(seen[i].elapsed_s >= seen[i - 1].elapsed_s);
  }
}

}  // namespace flexinv::test
