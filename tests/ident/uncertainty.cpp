// The 95 % intervals cover the truth at their stated rate: a seeded Monte Carlo over
// noise realizations (and inputs) of the biproper test plant at 5 % output noise.
// FLEXINV_TEST_COUNT seeds, default 200 (3 s in release, 16 s under ASan + UBSan at -O1). The pass band is the Monte Carlo's own
// error: 95 % ± 3 binomial standard deviations sqrt(0.95 · 0.05 / S). A seed whose
// identified structure is wrong (mode or zero count) counts as a miss for every quantity.
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace flexinv;
using namespace flexinv::testing;

namespace {
bool in(const std::array<double, 2>& ci, double v) { return ci[0] <= v && v <= ci[1]; }
}  // namespace

TEST_CASE("normal_quantile_two_sided") {
  CHECK(ident::normal_quantile_two_sided(0.95) == Approx(1.959963984540054).epsilon(1e-12));
  CHECK(std::erf(ident::normal_quantile_two_sided(0.5) / std::sqrt(2.0)) == Approx(0.5));
  REQUIRE_THROWS_AS(ident::normal_quantile_two_sided(1.0), InvalidArgument);
}

TEST_CASE("intervals cover the truth at 95 % over noise seeds (biproper plant, 5 % noise)") {
  const auto t = plant_biproper();
  const int S = count(200);
  const std::uint64_t base = seed(1000);
  // truth: mode (6, 0.02), real pole -3, zero pair 9 / 0.03, real zero 12
  const double wn = 6.0, zeta = 0.02, preal = -3.0;
  std::complex<double> zpair;
  for (Eigen::Index k = 0; k < t.zeros[0].size(); ++k)
    if (t.zeros[0](k).imag() > 0) zpair = t.zeros[0](k);
  const double zreal = 12.0;
  const char* names[] = {"omega_n", "zeta", "real pole", "zero pair Re", "zero pair Im", "real zero"};
  int hits[6] = {}, structure_misses = 0;
  for (int q = 0; q < S; ++q) {
    const auto rec = measured_record(t, 2000, 0.02, 0.05, base + std::uint64_t(q));
    const auto r = ident::identify(rec);
    const auto& u = r.refined.uncertainty;
    if (!r.ok() || u.modes.size() != 1 || u.real_poles.size() != 1 || u.zeros[0].size() != 2) {
      ++structure_misses;
      continue;
    }
    const auto& zp = u.zeros[0][0].value.imag() != 0 ? u.zeros[0][0] : u.zeros[0][1];
    const auto& zr = u.zeros[0][0].value.imag() != 0 ? u.zeros[0][1] : u.zeros[0][0];
    hits[0] += in(u.modes[0].frequency_ci, wn);
    hits[1] += in(u.modes[0].damping_ci, zeta);
    hits[2] += in(u.real_poles[0].real_ci, preal);
    hits[3] += in(zp.real_ci, zpair.real());
    hits[4] += in(zp.imag_ci, zpair.imag());
    hits[5] += in(zr.real_ci, zreal);
  }
  const double sd = std::sqrt(0.95 * 0.05 / S);
  int total = 0;
  std::cout << "coverage over " << S << " seeds (binomial sd " << 100 * sd << " %), structure misses "
            << structure_misses << ":";
  for (int k = 0; k < 6; ++k) {
    CAPTURE(names[k], hits[k], S);
    CHECK(std::abs(double(hits[k]) / S - 0.95) <= 3 * sd);
    total += hits[k];
    std::cout << " " << names[k] << " " << 100.0 * hits[k] / S << " %;";
  }
  std::cout << " pooled " << 100.0 * total / (6 * S) << " %\n";
  // A seed whose model has the wrong structure counts as not covered above; such
  // seeds must stay rare.
  CHECK(structure_misses <= std::max(1, S / 50));
}
