// Tests of model/fit.hpp: planted parameters recovered from their own poles/zeros
// and frequency response; the identifiability report checked against the
// invariances of eq. (5) worked out by hand (docs/models_single_link.md); and the
// Table II question of Piazzi & Visioli.
//
// `test_model_fit "[research]"` (hidden) prints the figures quoted in the docs.

#include "flexinv/model/fit.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <iostream>

using flexinv::MatrixXd;
using flexinv::VectorXcd;
using flexinv::VectorXd;
using namespace flexinv::model;
using cd = std::complex<double>;

namespace {

SingleLinkParameters planted(int n) {
  SingleLinkParameters p;
  p.length = 1.2;
  p.linear_density = 0.9;
  p.flexural_rigidity = 3.5;
  p.payload_mass = 0.3;
  p.modes = n;
  p.damping_ratios = VectorXd::LinSpaced(n, 0.02, 0.05);
  return p;
}

PoleZeroData own_poles_zeros(const SingleLinkParameters& p) {
  const SingleLink link(p);
  return {link.poles(), link.zeros()};
}

// Table II and Table I of Piazzi & Visioli as printed.
PoleZeroData table2() {
  PoleZeroData d;
  d.zeros = VectorXcd(2);
  d.zeros << cd(9.31, 0), cd(-6.93, 0);
  d.poles = VectorXcd(2);
  d.poles << cd(-1.16, 2.99), cd(-1.16, -2.99);
  return d;
}
PoleZeroData table1(double first_pole_real) {
  PoleZeroData d;
  d.zeros = VectorXcd(8);
  d.zeros << cd(-1.87, 77.0), cd(-1.87, -77.0), cd(-1.12, 47.9), cd(-1.12, -47.9), cd(14.3, 4.0),
      cd(14.3, -4.0), cd(-20.1, 0), cd(-8.0, 0);
  d.poles = VectorXcd(8);
  d.poles << cd(-2.07, 102.0), cd(-2.07, -102.0), cd(-0.83, 52.0), cd(-0.83, -52.0),
      cd(-1.66, 18.9), cd(-1.66, -18.9), cd(first_pole_real, 3.0), cd(first_pole_real, -3.0);
  return d;
}

// Σ1/z − Σ1/p (its real part; the imaginary parts cancel by conjugacy) and a
// first-order bound on how much rounding every printed number moves it: each
// entry's real and imaginary parts carry half a unit of their last printed digit
// (hre, him), and ∂Re(1/z)/∂x = (y² − x²)/|z|⁴, ∂Re(1/z)/∂y = −2xy/|z|⁴.
struct Printed {
  VectorXcd value;
  VectorXd hre, him;
};
double re_inv_bound(const Printed& p) {
  double b = 0;
  for (Eigen::Index i = 0; i < p.value.size(); ++i) {
    const double x = p.value(i).real(), y = p.value(i).imag(), r4 = std::pow(std::norm(p.value(i)), 2);
    b += std::abs(y * y - x * x) / r4 * p.hre(i) + std::abs(2 * x * y) / r4 * p.him(i);
  }
  return b;
}
std::pair<double, double> identity_gap(const Printed& z, const Printed& p) {
  const double gap = (1.0 / z.value.array()).sum().real() - (1.0 / p.value.array()).sum().real();
  return {gap, re_inv_bound(z) + re_inv_bound(p)};
}
Printed printed(const VectorXcd& v, std::initializer_list<double> hre, std::initializer_list<double> him) {
  Printed p{v, VectorXd(v.size()), VectorXd(v.size())};
  std::copy(hre.begin(), hre.end(), p.hre.data());
  std::copy(him.begin(), him.end(), p.him.data());
  return p;
}
// Printed digits of Tables II and I (half units of the last digit).
std::pair<double, double> table2_gap(const PoleZeroData& d) {
  return identity_gap(printed(d.zeros, {0.005, 0.005}, {0, 0}),
                      printed(d.poles, {0.005, 0.005}, {0.005, 0.005}));
}
std::pair<double, double> table1_gap(const PoleZeroData& d) {
  return identity_gap(
      printed(d.zeros, {0.005, 0.005, 0.005, 0.005, 0.05, 0.05, 0.05, 0.05},
              {0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0, 0}),
      printed(d.poles, {0.005, 0.005, 0.005, 0.005, 0.005, 0.005, 0.005, 0.005},
              {0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05}));
}

SingleLinkFitProblem all_free(const SingleLinkParameters& start) {
  SingleLinkFitProblem pr;
  pr.start = start;
  pr.length = FitBounds{0.1, 10};
  pr.linear_density = FitBounds{0.01, 100};
  pr.flexural_rigidity = FitBounds{0.01, 1000};
  pr.payload_mass = FitBounds{1e-4, 100};
  pr.damping_ratios.assign(static_cast<std::size_t>(start.modes), FitBounds{1e-4, 2.0});
  return pr;
}

}  // namespace

TEST_CASE("fit recovers planted parameters from their own poles and zeros", "[fit]") {
  const SingleLinkParameters truth = planted(2);
  SingleLinkParameters start = truth;
  start.flexural_rigidity = 1.5;
  start.payload_mass = 0.8;
  start.damping_ratios << 0.1, 0.1;
  SingleLinkFitProblem pr;  // h and γ known (the data cannot give them, see below)
  pr.start = start;
  pr.flexural_rigidity = FitBounds{0.1, 100};
  pr.payload_mass = FitBounds{1e-3, 10};
  pr.damping_ratios.assign(2, FitBounds{1e-3, 1.0});
  FitSettings st;
  st.starts = 3;
  const FitResult r = fit_poles_zeros(pr, own_poles_zeros(truth), st);
  CAPTURE(r.message, r.residual_norm, r.evaluations, r.wall_time_s);
  CHECK(r.status == FitResult::Status::converged);
  CHECK(r.residual_norm <= 1e-9);
  CHECK(r.parameters.flexural_rigidity == Approx(truth.flexural_rigidity).epsilon(1e-7));
  CHECK(r.parameters.payload_mass == Approx(truth.payload_mass).epsilon(1e-7));
  CHECK(r.parameters.damping_ratios(0) == Approx(truth.damping_ratios(0)).epsilon(1e-7));
  CHECK(r.parameters.damping_ratios(1) == Approx(truth.damping_ratios(1)).epsilon(1e-7));
  CHECK(r.parameters.length == truth.length);  // fixed stays fixed
  CHECK(r.rank == 4);
  CHECK(r.undetermined.empty());
}

TEST_CASE("fit reports what poles and zeros cannot determine", "[fit]") {
  // n = 1: G depends on (h, γ, EI, M_p, ζ) only through μ = M_p/(γh), EI/(γh⁴) and ζ,
  // so in log-parameters (h, γ, EI, M_p, ζ) the directions (1,0,4,1,0) and (0,1,1,1,0)
  // leave every pole and zero unchanged; ζ alone is determined.
  const SingleLinkParameters truth = planted(1);
  const FitResult r = fit_poles_zeros(all_free(truth), own_poles_zeros(truth));
  CAPTURE(r.message, r.residual_norm, r.singular_values.transpose());
  CHECK(r.residual_norm <= 1e-12);
  CHECK(r.rank == 3);
  REQUIRE(r.names.size() == 5);
  CHECK(r.null_components(4) <= 1e-6);  // ζ determined
  for (int k = 0; k < 4; ++k) CHECK(r.null_components(k) > 0.1);
  CHECK(r.undetermined.size() == 4);
  const MatrixXd Vn = r.right_singular_vectors.rightCols(5 - r.rank);
  VectorXd v1(5), v2(5);
  v1 << 1, 0, 4, 1, 0;
  v2 << 0, 1, 1, 1, 0;
  for (const VectorXd& v : {v1, v2}) {
    CHECK((Vn * (Vn.transpose() * v) - v).norm() <= 1e-6 * v.norm());  // in the null space
    CHECK((r.jacobian * v).norm() <= 1e-7 * r.jacobian.norm() * v.norm());
  }
}

TEST_CASE("fit recovers planted parameters from a frequency response", "[fit]") {
  const SingleLinkParameters truth = planted(2);
  const SingleLink link(truth);
  FrequencyResponseData d;
  d.omega = VectorXd::LinSpaced(60, 0.2, 2.5 * link.beam().frequency(1));
  d.response.resize(d.omega.size());
  for (Eigen::Index k = 0; k < d.omega.size(); ++k)
    d.response(k) = link.frequency_response({0.0, d.omega(k)});
  SingleLinkParameters start = truth;
  start.length = 0.9;
  start.flexural_rigidity = 2.0;
  start.payload_mass = 0.5;
  start.damping_ratios << 0.08, 0.01;
  // all free: mass scaling (γ, EI, M_p, c all ∝ γ) leaves G unchanged -> rank 4 of 5
  FitSettings st;
  st.starts = 4;
  const FitResult all = fit_frequency_response(all_free(start), d, st);
  CAPTURE(all.message, all.residual_norm, all.singular_values.transpose());
  CHECK(all.residual_norm <= 1e-8);
  CHECK(all.rank == 5);  // 6 names with 2 ratios: h, γ, EI, M_p, ζ1, ζ2 -> 6 − 1
  CHECK(all.names.size() == 6);
  CHECK(all.parameters.length == Approx(truth.length).epsilon(1e-7));  // G(0) = h
  std::vector<std::string> expect = {"linear density gamma", "flexural rigidity EI",
                                     "payload mass M_p"};
  CHECK(all.undetermined == expect);
  // γ known: everything recovered
  SingleLinkFitProblem pr = all_free(start);
  pr.linear_density.reset();
  const FitResult r = fit_frequency_response(pr, d, st);
  CAPTURE(r.message, r.residual_norm);
  CHECK(r.status == FitResult::Status::converged);
  CHECK(r.residual_norm <= 1e-9);
  CHECK(r.parameters.length == Approx(truth.length).epsilon(1e-7));
  CHECK(r.parameters.flexural_rigidity == Approx(truth.flexural_rigidity).epsilon(1e-7));
  CHECK(r.parameters.payload_mass == Approx(truth.payload_mass).epsilon(1e-7));
  CHECK(r.parameters.damping_ratios(0) == Approx(truth.damping_ratios(0)).epsilon(1e-6));
  CHECK(r.parameters.damping_ratios(1) == Approx(truth.damping_ratios(1)).epsilon(1e-6));
  CHECK(r.undetermined.empty());
}

TEST_CASE("Table II of Piazzi & Visioli is not a pole-zero set of eq. (5)", "[fit][table2]") {
  // Every model of eq. (5) has Σ1/z = Σ1/p (tests/model/single_link.cpp); Table II
  // violates it far beyond what rounding its printed digits can explain.
  const auto [gap, bound] = table2_gap(table2());
  CAPTURE(gap, bound);
  CHECK(std::abs(gap) > 50 * bound);
  // ... so the best fit of a one-mode model leaves a large residual.
  SingleLinkParameters start;
  start.length = 1.2;
  start.modes = 1;
  start.damping_ratios = VectorXd::Constant(1, 0.3);
  start.flexural_rigidity = 10;
  start.payload_mass = 0.5;
  FitSettings st;
  st.starts = 12;
  const FitResult r = fit_poles_zeros(all_free(start), table2(), st);
  CAPTURE(r.message, r.residual_norm, r.model_poles.transpose(), r.model_zeros.transpose());
  CHECK(r.status == FitResult::Status::converged);
  CHECK(r.residual_norm > 0.1);  // > 10 % relative error on some pole/zero
  // With poles x ± 2.99i, x chosen by the identity from the printed zeros (x ≈ −0.165,
  // −0.16 or −0.17 within rounding; Table I has ∓0.17 ± 3.0i), the first constraint
  // holds, but a second one bites: for n = 1, |z1 z2| / |p1 p2| >= b²/(4 − b²) = 7.264
  // (b = k_1 h; equality at M_p = 0), while the table gives 64.52 / 8.967 = 7.195.
  // The best fit sits at M_p -> 0 and misses by a few per mille.
  const double sz = 1 / 9.31 - 1 / 6.93;  // Σ1/z = 2x / (x² + 2.99²)
  double x = 0;
  for (int it = 0; it < 50; ++it) x = sz * (x * x + 2.99 * 2.99) / 2;
  CHECK(x == Approx(-0.165).margin(0.005));
  PoleZeroData consistent = table2();
  consistent.poles << cd(x, 2.99), cd(x, -2.99);
  const double b = clamped_free_root(0);
  const double ratio_min = b * b / (4 - b * b);
  // even the most favourable rounding of the printed digits stays below the bound
  CHECK((9.315 * 6.935) / (x * x + 2.985 * 2.985) < ratio_min);
  const FitResult r2 = fit_poles_zeros(all_free(start), consistent, st);
  CAPTURE(x, r2.residual_norm, r2.model_poles.transpose(), r2.model_zeros.transpose());
  CHECK(r2.residual_norm > 1e-3);
  CHECK(r2.max_residual < 0.005);
  CHECK(r2.parameters.payload_mass <= 1.01e-4);  // pushed to its lower bound
  // and the printed −0.16 is consistent with the printed zeros within rounding
  PoleZeroData fixed = table2();
  fixed.poles << cd(-0.16, 2.99), cd(-0.16, -2.99);
  const auto [gap2, bound2] = table2_gap(fixed);
  CAPTURE(gap2, bound2);
  CHECK(std::abs(gap2) <= bound2);
}

TEST_CASE("Table I: the printed pole 0.17 ± 3.0i violates the structure, -0.17 fits it",
          "[fit][table1]") {
  const auto [gap_printed, b1] = table1_gap(table1(0.17));
  const auto [gap_fixed, b2] = table1_gap(table1(-0.17));
  CAPTURE(gap_printed, b1, gap_fixed, b2);
  CHECK(std::abs(gap_printed) > 5 * b1);
  CHECK(std::abs(gap_fixed) <= b2);
}

TEST_CASE("bad fit problems and data throw", "[fit]") {
  using flexinv::InvalidArgument;
  SingleLinkParameters p = planted(1);
  SingleLinkFitProblem pr;
  pr.start = p;
  CHECK_THROWS_WITH(fit_poles_zeros(pr, own_poles_zeros(p)), Catch::Contains("no free parameter"));
  pr.length = FitBounds{0.0, 2.0};
  CHECK_THROWS_WITH(fit_poles_zeros(pr, own_poles_zeros(p)), Catch::Contains("lower must be"));
  pr.length = FitBounds{2.0, 3.0};
  CHECK_THROWS_WITH(fit_poles_zeros(pr, own_poles_zeros(p)), Catch::Contains("outside its bounds"));
  pr.length = FitBounds{0.5, 3.0};
  PoleZeroData bad = own_poles_zeros(planted(2));
  CHECK_THROWS_WITH(fit_poles_zeros(pr, bad), Catch::Contains("more modes"));
  bad = own_poles_zeros(p);
  bad.poles(0) = cd(NAN, 0);
  CHECK_THROWS_AS(fit_poles_zeros(pr, bad), InvalidArgument);
  FrequencyResponseData fr;
  fr.omega = VectorXd::LinSpaced(3, -1, 1);
  fr.response = VectorXcd::Ones(3);
  CHECK_THROWS_WITH(fit_frequency_response(pr, fr), Catch::Contains("omega must be > 0"));
  fr.response = VectorXcd::Ones(2);
  CHECK_THROWS_AS(fit_frequency_response(pr, fr), flexinv::DimensionError);
}

TEST_CASE("figures for docs/models_single_link.md", "[.][research]") {
  auto show = [](const char* what, const FitResult& r) {
    std::cout << what << ": status " << to_string(r.status) << ", |r| = " << r.residual_norm
              << ", max |r| = " << r.max_residual << ", evaluations " << r.evaluations
              << ", " << r.wall_time_s << " s\n  h = " << r.parameters.length
              << ", gamma = " << r.parameters.linear_density
              << ", EI = " << r.parameters.flexural_rigidity
              << ", M_p = " << r.parameters.payload_mass
              << ", zeta = " << r.parameters.damping_ratios.transpose()
              << "\n  poles " << r.model_poles.transpose() << "\n  zeros "
              << r.model_zeros.transpose() << "\n  singular values "
              << r.singular_values.transpose() << " rank " << r.rank << "\n  undetermined:";
    for (const auto& n : r.undetermined) std::cout << " [" << n << "]";
    std::cout << "\n";
  };
  std::cout.precision(6);
  const auto [g2, b2] = table2_gap(table2());
  std::cout << "Table II: sum 1/z - sum 1/p = " << g2 << " (rounding bound " << b2 << ")\n";
  PoleZeroData t2f = table2();
  t2f.poles << cd(-0.16, 2.99), cd(-0.16, -2.99);
  const auto [g3, b3] = table2_gap(t2f);
  std::cout << "Table II with -0.16: gap " << g3 << " (bound " << b3 << ")\n";
  for (double re : {0.17, -0.17}) {
    const auto [g, b] = table1_gap(table1(re));
    std::cout << "Table I with first pole " << re << " +- 3.0i: gap " << g << " (bound " << b << ")\n";
  }
  SingleLinkParameters start;
  start.length = 1.2;
  start.modes = 1;
  start.damping_ratios = VectorXd::Constant(1, 0.3);
  start.flexural_rigidity = 10;
  start.payload_mass = 0.5;
  FitSettings st;
  st.starts = 12;
  show("Table II, one mode, all free", fit_poles_zeros(all_free(start), table2(), st));
  PoleZeroData poles_only = table2();
  poles_only.zeros.resize(0);
  PoleZeroData zeros_only = table2();
  zeros_only.poles.resize(0);
  show("Table II zeros only", fit_poles_zeros(all_free(start), zeros_only, st));
  PoleZeroData fixed = table2();
  fixed.poles << cd(-0.16, 2.99), cd(-0.16, -2.99);
  show("Table II with poles -0.16 +- 2.99i", fit_poles_zeros(all_free(start), fixed, st));
  const double sz = 1 / 9.31 - 1 / 6.93;
  double x = 0;
  for (int it = 0; it < 50; ++it) x = sz * (x * x + 2.99 * 2.99) / 2;
  PoleZeroData consistent = table2();
  consistent.poles << cd(x, 2.99), cd(x, -2.99);
  std::cout << "consistent real part x = " << x << "\n";
  show("Table II zeros with poles x +- 2.99i", fit_poles_zeros(all_free(start), consistent, st));
  SingleLinkFitProblem h_known = all_free(start);
  h_known.length = FitBounds{1.2, 1.2};
  h_known.linear_density = FitBounds{1.0, 1.0};
  show("  same, h = 1.2, gamma = 1 fixed", fit_poles_zeros(h_known, fixed, st));
  SingleLinkParameters s4 = start;
  s4.modes = 4;
  s4.damping_ratios = VectorXd::Constant(4, 0.03);
  show("Table I (0.17 as printed), four modes", fit_poles_zeros(all_free(s4), table1(0.17), st));
  show("Table I (-0.17), four modes", fit_poles_zeros(all_free(s4), table1(-0.17), st));
  PoleZeroData t1p = table1(-0.17);
  t1p.zeros.resize(0);
  show("Table I (-0.17) poles only, four modes", fit_poles_zeros(all_free(s4), t1p, st));
  const auto cf = BeamModes::clamped_free(1, 1, 1, 4);
  std::cout << "clamped-free ratios:";
  for (int i = 0; i < 4; ++i) std::cout << " " << cf.frequency(i) / cf.frequency(0);
  std::cout << "\nTable I |p| ratios:";
  const auto t1 = table1(-0.17);
  for (int i : {6, 4, 2, 0}) std::cout << " " << std::abs(t1.poles(i)) / std::abs(t1.poles(6));
  std::cout << "\n";
}
