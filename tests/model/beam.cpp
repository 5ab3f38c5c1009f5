// Tests of model/beam.hpp through independent paths: the frequency equation in
// its original (unscaled) long-double form, the asymptotic formula, composite
// Gauss–Legendre quadrature (nodes computed here), finite differences, the
// boundary conditions and known limits.

#include "flexinv/model/beam.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using flexinv::model::BeamModes;
using flexinv::model::BeamParameters;

namespace {

// Gauss–Legendre nodes/weights on [-1, 1] by Newton on P_n (Golub-free, independent).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) {
    for (int i = 0; i < n; ++i) {
      long double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
      long double dp = 0;
      for (int it = 0; it < 100; ++it) {
        long double p0 = 1, p1 = z;
        for (int k = 2; k <= n; ++k) {
          const long double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1);
        const long double dz = p1 / dp;
        z -= dz;
        if (std::fabs(static_cast<double>(dz)) < 1e-19) break;
      }
      x.push_back(static_cast<double>(z));
      w.push_back(static_cast<double>(2 / ((1 - z * z) * dp * dp)));
    }
  }
};

// ∫_0^h f(x) dx by `panels` panels of a 24-point Gauss–Legendre rule.
template <class F>
double integrate(F f, double h, int panels) {
  static const GaussLegendre gl(24);
  double sum = 0;
  for (int p = 0; p < panels; ++p) {
    const double a = h * p / panels, b = h * (p + 1) / panels;
    for (std::size_t j = 0; j < gl.x.size(); ++j)
      sum += 0.5 * (b - a) * gl.w[j] * f(0.5 * (a + b) + 0.5 * (b - a) * gl.x[j]);
  }
  return sum;
}

}  // namespace

TEST_CASE("clamped-free roots solve cos(b) cosh(b) = -1 to 1e-12 relative", "[beam]") {
  for (int i = 0; i < 12; ++i) {
    const double b = flexinv::model::clamped_free_root(i);
    // Residual of the unscaled equation in long double, divided by its slope:
    // a first-order bound on the root error.
    const long double B = b;
    const long double g = std::cos(B) * std::cosh(B) + 1;
    const long double dg = -std::sin(B) * std::cosh(B) + std::cos(B) * std::sinh(B);
    CAPTURE(i, b);
    CHECK(std::fabs(static_cast<double>(g / dg)) <= 1e-12 * b);
    // exactly one root per [iπ, (i+1)π] and increasing
    CHECK(b > i * std::numbers::pi);
    CHECK(b < (i + 1) * std::numbers::pi);
  }
}

TEST_CASE("clamped-free roots follow the asymptotic formula for large i", "[beam]") {
  // b_i = a + δ, a = (2i+1)π/2, δ = ±2e^{−a}e^{−δ} (1 + O(e^{−2a})), so
  // δ = δ0 (1 − δ0) + O(δ0³) with δ0 = (−1)^i 2 e^{−a} (0-based i).
  for (int i : {4, 5, 7, 9, 10, 20, 50, 100, 1000, 10000}) {
    const double a = (2 * i + 1) * std::numbers::pi / 2;
    const double d0 = (i % 2 == 0 ? 2 : -2) * std::exp(-a);
    const double asym = a + d0 * (1 - d0);
    const double b = flexinv::model::clamped_free_root(i);
    CAPTURE(i, b, asym);
    CHECK(std::abs(b - asym) <= 4 * std::numeric_limits<double>::epsilon() * b);
  }
}

TEST_CASE("clamped-free frequency ratios are 1 : 6.267 : 17.55 : 34.39", "[beam]") {
  const auto beam = BeamModes::clamped_free(1.2, 1.3, 2.5, 4);
  const double w1 = beam.frequency(0);
  // printed ratios, compared to their printed digits (half a unit of the last digit)
  CHECK(std::abs(beam.frequency(1) / w1 - 6.267) <= 0.0005);
  CHECK(std::abs(beam.frequency(2) / w1 - 17.55) <= 0.005);
  CHECK(std::abs(beam.frequency(3) / w1 - 34.39) <= 0.005);
  // ω = β² √(EI/(γ h⁴)) from its parts
  const double b0 = flexinv::model::clamped_free_root(0);
  CHECK(w1 == Approx(b0 * b0 * std::sqrt(2.5 / (1.3 * std::pow(1.2, 4)))).epsilon(1e-14));
}

TEST_CASE("clamped-free modes: orthonormal by quadrature, boundary conditions", "[beam]") {
  const double h = 0.9;
  const int n = 12;
  const auto beam = BeamModes::clamped_free(h, 2.0, 3.0, n);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      const double ip = integrate([&](double x) { return beam.phi(i, x) * beam.phi(j, x); }, h, 64);
      CAPTURE(i, j, ip);
      CHECK(std::abs(ip - (i == j ? 1.0 : 0.0)) <= 1e-12);
    }
    const double k = beam.wavenumber(i), s = 1 / std::sqrt(h);  // scale of φ
    CAPTURE(i);
    CHECK(std::abs(beam.phi(i, 0)) <= 1e-13 * s);
    CHECK(std::abs(beam.dphi(i, 0)) <= 1e-13 * s * k);
    CHECK(std::abs(beam.ddphi(i, h)) <= 1e-11 * s * k * k);
    CHECK(std::abs(beam.dddphi(i, h)) <= 1e-11 * s * k * k * k);
    CHECK(beam.ddphi(i, 0) > 0);  // the sign convention of eq. (3) with c_i > 0
    // tip value ±2/√h alternating (classical property of the normalized mode)
    CHECK(beam.tip_phi(i) == Approx((i % 2 == 0 ? 2 : -2) * s).epsilon(1e-12));
    CHECK(beam.tip_phi(i) == Approx(beam.phi(i, h)).epsilon(1e-13));
    CHECK(beam.tip_dphi(i) == Approx(beam.dphi(i, h)).epsilon(1e-13));
    // integrals the models need, against quadrature
    const double i1 = integrate([&](double x) { return beam.phi(i, x); }, h, 64);
    const double ix = integrate([&](double x) { return x * beam.phi(i, x); }, h, 64);
    CHECK(std::abs(beam.integral_phi(i) - i1) <= 1e-12 * std::sqrt(h));
    CHECK(std::abs(beam.integral_x_phi(i) - ix) <= 1e-12 * h * std::sqrt(h));
    // modal stiffness ∫ EI φ''² = γ ω² by quadrature
    const double kk =
        integrate([&](double x) { return 3.0 * beam.ddphi(i, x) * beam.ddphi(i, x); }, h, 64);
    CHECK(kk == Approx(beam.modal_stiffness(i, i)).epsilon(1e-11));
  }
}

TEST_CASE("high modes keep their digits (no sinh/cosh cancellation)", "[beam]") {
  const double h = 1.0;
  const auto beam = BeamModes::clamped_free(h, 1.0, 1.0, 60);
  for (int i : {40, 49, 59}) {
    for (int j : {40, 49, 59}) {
      const double ip =
          integrate([&](double x) { return beam.phi(i, x) * beam.phi(j, x); }, h, 256);
      CAPTURE(i, j, ip);
      CHECK(std::abs(ip - (i == j ? 1.0 : 0.0)) <= 1e-11);
    }
    CHECK(std::abs(beam.ddphi(i, h)) <= 1e-10 * std::pow(beam.wavenumber(i), 2));
    CHECK(beam.tip_phi(i) == Approx(i % 2 == 0 ? 2.0 : -2.0).epsilon(1e-11));
  }
}

TEST_CASE("derivatives agree with central finite differences", "[beam]") {
  const auto cf = BeamModes::clamped_free(1.3, 0.7, 5.0, 6);
  const auto tm = BeamModes(BeamParameters{1.3, 0.7, 5.0, 0.4, 0.02}, 6);
  for (const BeamModes* b : {&cf, &tm}) {
    const double h = b->parameters().length;
    for (int i = 0; i < b->modes(); ++i) {
      const double k = b->wavenumber(i);
      const double d = 1e-4 / k;
      for (double x : {0.1 * h, 0.37 * h, 0.5 * h, 0.81 * h}) {
        auto fd = [&](auto f) { return (f(x + d) - f(x - d)) / (2 * d); };
        const double s = 1 / std::sqrt(h);
        CAPTURE(i, x);
        CHECK(std::abs(fd([&](double y) { return b->phi(i, y); }) - b->dphi(i, x)) <= 1e-7 * s * k);
        CHECK(std::abs(fd([&](double y) { return b->dphi(i, y); }) - b->ddphi(i, x)) <=
              1e-7 * s * k * k);
        CHECK(std::abs(fd([&](double y) { return b->ddphi(i, y); }) - b->dddphi(i, x)) <=
              1e-7 * s * k * k * k);
      }
    }
  }
}

TEST_CASE("tip-mass modes: boundary conditions, mass-weighted orthonormality", "[beam]") {
  const double h = 1.1, g = 0.8, EI = 4.0;
  for (auto [Mp, Jp] : {std::pair{0.3, 0.0}, std::pair{1.5, 0.05}, std::pair{0.0, 0.2},
                        std::pair{10.0, 0.001}}) {
    const BeamModes beam(BeamParameters{h, g, EI, Mp, Jp}, 8);
    for (int i = 0; i < beam.modes(); ++i) {
      const double w = beam.frequency(i), k = beam.wavenumber(i), s = 1 / std::sqrt(h);
      CAPTURE(Mp, Jp, i, beam.root(i));
      // clamped root
      CHECK(std::abs(beam.phi(i, 0)) <= 1e-13 * s);
      CHECK(std::abs(beam.dphi(i, 0)) <= 1e-13 * s * k);
      // shear: EI φ'''(h) = −M_p ω² φ(h); moment: EI φ''(h) = J_p ω² φ'(h)
      const double scale3 = EI * s * k * k * k;
      CHECK(std::abs(EI * beam.dddphi(i, h) + Mp * w * w * beam.phi(i, h)) <= 1e-10 * scale3);
      const double scale2 = EI * s * k * k;
      CHECK(std::abs(EI * beam.ddphi(i, h) - Jp * w * w * beam.dphi(i, h)) <= 1e-10 * scale2);
      if (i > 0) CHECK(beam.root(i) > beam.root(i - 1));
      for (int j = i; j < beam.modes(); ++j) {
        const double ip =
            integrate([&](double x) { return beam.phi(i, x) * beam.phi(j, x); }, h, 64);
        const double mw = ip + Mp / g * beam.phi(i, h) * beam.phi(j, h) +
                          Jp / g * beam.dphi(i, h) * beam.dphi(j, h);
        CAPTURE(j, mw);
        CHECK(std::abs(mw - (i == j ? 1.0 : 0.0)) <= 1e-12);
        CHECK(std::abs(ip - beam.integral_phi_phi(i, j)) <= 1e-12);
        const double kij = integrate(
            [&](double x) { return EI * beam.ddphi(i, x) * beam.ddphi(j, x); }, h, 64);
        CHECK(std::abs(kij - beam.modal_stiffness(i, j)) <=
              1e-11 * g * beam.frequency(j) * beam.frequency(j));
      }
      const double i1 = integrate([&](double x) { return beam.phi(i, x); }, h, 64);
      const double ix = integrate([&](double x) { return x * beam.phi(i, x); }, h, 64);
      CHECK(std::abs(beam.integral_phi(i) - i1) <= 1e-12 * std::sqrt(h));
      CHECK(std::abs(beam.integral_x_phi(i) - ix) <= 1e-12 * h * std::sqrt(h));
    }
    // a payload lowers every frequency (Rayleigh: more kinetic energy, same stiffness)
    const auto cf = BeamModes::clamped_free(h, g, EI, 8);
    for (int i = 0; i < 8; ++i) CHECK(beam.frequency(i) < cf.frequency(i));
  }
}

TEST_CASE("tip-mass roots tend to the known limits", "[beam]") {
  // M_p → 0: clamped-free; M_p → ∞ (J_p = 0): the tip becomes pinned, so roots
  // 2, 3, ... tend to the clamped-pinned roots tan b = tanh b (3.9266, 7.0686).
  const auto small = flexinv::model::tip_mass_roots(4, 1e-12, 0.0);
  for (int i = 0; i < 4; ++i)
    CHECK(small[i] == Approx(flexinv::model::clamped_free_root(i)).epsilon(1e-10));
  const auto big = flexinv::model::tip_mass_roots(3, 1e8, 0.0);
  for (int i = 1; i < 3; ++i) {
    const double b = big[i];
    CAPTURE(i, b);
    CHECK(std::abs(std::tan(b) - std::tanh(b)) <= 1e-6);
  }
  // heavy payload on a massless-like beam: ω_1 → √(3EI/(M_p h³)) (static tip stiffness)
  const double mu = 1e4;
  const double b1 = flexinv::model::tip_mass_roots(1, mu, 0.0)[0];
  CHECK(std::pow(b1, 4) * mu == Approx(3.0).epsilon(1e-3));
}

TEST_CASE("bad beam parameters throw errors that name them", "[beam]") {
  using flexinv::InvalidArgument;
  CHECK_THROWS_AS(BeamModes::clamped_free(0.0, 1, 1, 2), InvalidArgument);
  CHECK_THROWS_WITH(BeamModes::clamped_free(-1.0, 1, 1, 2), Catch::Contains("length"));
  CHECK_THROWS_WITH(BeamModes::clamped_free(1.0, 0, 1, 2), Catch::Contains("gamma"));
  CHECK_THROWS_WITH(BeamModes::clamped_free(1.0, 1, NAN, 2), Catch::Contains("EI"));
  CHECK_THROWS_WITH(BeamModes::clamped_free(1.0, 1, 1, 0), Catch::Contains("modes"));
  CHECK_THROWS_WITH(BeamModes(BeamParameters{1, 1, 1, -0.1, 0}, 2), Catch::Contains("M_p"));
  CHECK_THROWS_WITH(BeamModes(BeamParameters{1, 1, 1, 0, NAN}, 2), Catch::Contains("J_p"));
  const auto b = BeamModes::clamped_free(1.0, 1, 1, 2);
  CHECK_THROWS_WITH(b.phi(2, 0.5), Catch::Contains("0-based"));
  CHECK_THROWS_WITH(b.phi(0, 1.5), Catch::Contains("position x"));
  CHECK_THROWS_AS(flexinv::model::clamped_free_root(-1), InvalidArgument);
}
