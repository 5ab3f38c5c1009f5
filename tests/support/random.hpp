#pragma once
// Seeded random generators shared by tests, benchmarks and apps. The seed comes
// from FLEXINV_TEST_SEED when set (so CI or a developer can sweep), otherwise
// a fixed default; tests CAPTURE it so a failure prints its reproducer.

#include <cstdint>
#include <cstdlib>
#include <random>

namespace flexinv::testing {

/// The seed for this run: $FLEXINV_TEST_SEED, or `fallback`.
inline std::uint64_t seed(std::uint64_t fallback = 20261214) {
  if (const char* s = std::getenv("FLEXINV_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  return fallback;
}

/// How many random cases a sweep runs: $FLEXINV_TEST_COUNT, or `fallback`.
inline int count(int fallback) {
  if (const char* s = std::getenv("FLEXINV_TEST_COUNT")) return std::atoi(s);
  return fallback;
}

using Rng = std::mt19937_64;

inline double uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace flexinv::testing
