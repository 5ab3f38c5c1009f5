// B-spline basis: partition of unity, derivatives against finite differences,
// clamped end values, polynomial pieces against the recursion, convex hull.
#include <catch2/catch.hpp>

#include "flexinv/traj/bspline.hpp"
#include "support/random.hpp"

#include <cmath>
#include <utility>

using flexinv::VectorXd;
using flexinv::traj::BSpline;
using flexinv::traj::BSplineBasis;

namespace {
// Textbook Cox–de Boor recursion (eqs. (2)-(3)), written independently of the
// triangular scheme in the header; right end closed for clamped knots.
double cox_de_boor(const VectorXd& k, int i, int d, double t) {
  if (d == 0) {
    const long last = k.size() - 1;
    if (k(i) <= t && t < k(i + 1)) return 1.0;
    // closed right end: the last nonempty span owns t = k(last)
    if (t == k(last) && k(i + 1) == k(last) && k(i) < k(i + 1)) return 1.0;
    return 0.0;
  }
  double a = 0, b = 0;
  if (k(i + d) > k(i)) a = (t - k(i)) / (k(i + d) - k(i)) * cox_de_boor(k, i, d - 1, t);
  if (k(i + d + 1) > k(i + 1))
    b = (k(i + d + 1) - t) / (k(i + d + 1) - k(i + 1)) * cox_de_boor(k, i + 1, d - 1, t);
  return a + b;
}
}  // namespace

TEST_CASE("clamped uniform knots have d+1 end copies and uniform interior") {
  const auto k = flexinv::traj::clamped_uniform_knots<double>(10, 3, 0.0, 7.0);
  REQUIRE(k.size() == 14);
  for (int i = 0; i < 4; ++i) CHECK(k(i) == 0.0);
  for (int i = 10; i < 14; ++i) CHECK(k(i) == 7.0);
  for (int i = 4; i < 10; ++i) CHECK(k(i) - k(i - 1) == Approx(1.0).epsilon(1e-14));
  CHECK_THROWS_AS(flexinv::traj::clamped_uniform_knots<double>(3, 3, 0.0, 1.0),
                  flexinv::InvalidArgument);
  CHECK_THROWS_AS(flexinv::traj::clamped_uniform_knots<double>(5, 3, 1.0, 1.0),
                  flexinv::InvalidArgument);
}

TEST_CASE("basis matches the plain Cox-de Boor recursion and sums to one") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed());
  for (int d : {0, 1, 2, 3, 5}) {
    for (int ell : {d + 1, d + 4, 17}) {
      const auto basis = BSplineBasis<double>::clamped_uniform(ell, d, -1.0, 2.5);
      CAPTURE(d, ell);
      for (int s = 0; s < 60; ++s) {
        const double t = s == 0 ? -1.0 : s == 1 ? 2.5 : flexinv::testing::uniform(rng, -1.0, 2.5);
        const VectorXd v = basis.values(t);
        CHECK(v.sum() == Approx(1.0).margin(1e-13));
        CHECK(v.minCoeff() >= -1e-15);
        for (int i = 0; i < ell; ++i)
          CHECK(v(i) == Approx(cox_de_boor(basis.knots(), i, d, t)).margin(1e-13));
      }
      CHECK(basis.values(-1.01).isZero());
      CHECK(basis.values(2.51).isZero());
    }
  }
}

TEST_CASE("basis derivatives agree with central finite differences") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 1);
  for (int d : {2, 3, 4, 5}) {
    const auto basis = BSplineBasis<double>::clamped_uniform(12, d, 0.0, 3.0);
    for (int s = 0; s < 40; ++s) {
      const double t = flexinv::testing::uniform(rng, 0.05, 2.95);
      // keep away from knots (derivatives of order d jump there)
      const double h = 1e-5;
      for (int order = 1; order <= std::min(d, 3); ++order) {
        const VectorXd fd = (basis.values(t + h, order - 1) - basis.values(t - h, order - 1)) / (2 * h);
        const VectorXd an = basis.values(t, order);
        CAPTURE(d, order, t);
        const double scale = 1.0 + an.cwiseAbs().maxCoeff();
        // skip samples whose stencil crosses a knot for the top-order derivative
        bool crosses = false;
        for (Eigen::Index j = 0; j < basis.knots().size(); ++j)
          crosses |= std::abs(basis.knots()(j) - t) <= 2 * h;
        if (crosses) continue;
        CHECK((fd - an).cwiseAbs().maxCoeff() <= 1e-5 * scale);
      }
    }
  }
}

TEST_CASE("clamped spline starts at the first and ends at the last control point") {
  auto rng = flexinv::testing::Rng(flexinv::testing::seed() + 2);
  for (int d : {1, 2, 3, 5}) {
    const auto basis = BSplineBasis<double>::clamped_uniform(9, d, 0.0, 15.0);
    flexinv::MatrixXd c(2, 9);
    for (int i = 0; i < c.size(); ++i) c(i) = flexinv::testing::uniform(rng, -4, 4);
    const BSpline<double> s(basis, c);
    CHECK((s(0.0) - c.col(0)).norm() < 1e-14);
    CHECK((s(15.0) - c.col(8)).norm() < 1e-14);
    // convex hull property: values inside the control-point box
    const auto [lo, hi] = s.hull_box();
    for (int k = 0; k <= 300; ++k) {
      const auto v = s(15.0 * k / 300);
      CHECK((v.array() >= lo.array() - 1e-13).all());
      CHECK((v.array() <= hi.array() + 1e-13).all());
    }
  }
}

TEST_CASE("polynomial pieces reproduce the basis on each span, continuity order") {
  const int d = 3, ell = 10;
  const auto basis = BSplineBasis<double>::clamped_uniform(ell, d, 0.0, 7.0);
  const auto& k = basis.knots();
  for (int mu = d; mu < ell; ++mu) {
    for (int i = mu - d; i <= mu; ++i) {
      const VectorXd p = basis.piece(i, mu);
      for (int s = 0; s <= 10; ++s) {
        const double t = k(mu) + (k(mu + 1) - k(mu)) * (s / 10.0) * 0.999;
        double v = 0, x = 1;
        for (int j = 0; j <= d; ++j, x *= (t - k(mu))) v += p(j) * x;
        CHECK(v == Approx(cox_de_boor(k, i, d, t)).margin(1e-13));
      }
    }
  }
  CHECK(basis.piece(0, 8).isZero());
  CHECK(basis.continuity_at_knot(5) == d - 1);  // simple interior knot: C^{d-1}
  CHECK(basis.continuity_at_knot(0) == -1);     // clamped end: d+1 copies
}

TEST_CASE("bad knot vectors are rejected with a clear error") {
  VectorXd k(6);
  k << 0, 0, 1, 0.5, 2, 2;
  CHECK_THROWS_AS(BSplineBasis<double>(k, 1), flexinv::InvalidArgument);
  VectorXd k2(4);
  k2 << 0, 0, 0, 0;
  CHECK_THROWS_AS(BSplineBasis<double>(k2, 1), flexinv::InvalidArgument);
  const auto basis = BSplineBasis<double>::clamped_uniform(5, 2, 0.0, 1.0);
  CHECK_THROWS_AS(BSpline<double>(basis, flexinv::MatrixXd::Zero(1, 4)), flexinv::DimensionError);
}

TEST_CASE("every index and argument of the basis is range-checked (no out-of-bounds read)") {
  using flexinv::InvalidArgument;
  const int ell = 7, d = 3;
  const auto basis = BSplineBasis<double>::clamped_uniform(ell, d, 0.0, 1.0);
  const auto& k = basis.knots();
  // support: valid ends are the knots i and i+d+1; one past either end throws
  CHECK(basis.support(0) == std::make_pair(k(0), k(d + 1)));
  CHECK(basis.support(ell - 1) == std::make_pair(k(ell - 1), k(ell + d)));
  CHECK_THROWS_AS(basis.support(-1), InvalidArgument);
  CHECK_THROWS_AS(basis.support(ell), InvalidArgument);
  CHECK_THROWS_WITH(basis.support(ell), Catch::Contains("[0, 6]") && Catch::Contains("got 7"));
  // continuity_at_knot: indices 0..ell+d
  CHECK(basis.continuity_at_knot(ell + d) == -1);  // clamped right end
  CHECK_THROWS_AS(basis.continuity_at_knot(-1), InvalidArgument);
  CHECK_THROWS_AS(basis.continuity_at_knot(ell + d + 1), InvalidArgument);
  // derivatives_on_span: only the nonempty spans d..ell-1
  flexinv::MatrixXd ders;
  for (int mu = d; mu < ell; ++mu) CHECK_NOTHROW(basis.derivatives_on_span(mu, k(mu), 1, ders));
  CHECK_THROWS_AS(basis.derivatives_on_span(d - 1, 0.0, 0, ders), InvalidArgument);  // empty span at a clamped end
  CHECK_THROWS_AS(basis.derivatives_on_span(ell, 1.0, 0, ders), InvalidArgument);
  CHECK_THROWS_AS(basis.derivatives_on_span(-5, 0.0, 0, ders), InvalidArgument);
  CHECK_THROWS_AS(basis.derivatives_on_span(d, 0.5, -1, ders), InvalidArgument);
  CHECK_THROWS_AS(basis.derivatives_on_span(d, std::nan(""), 0, ders), InvalidArgument);
  // span(NaN) used to return an index outside [d, ell-1]; values/operator() gave silent zeros
  CHECK_THROWS_AS(basis.span(std::nan("")), InvalidArgument);
  CHECK_THROWS_AS(basis.values(std::nan("")), InvalidArgument);
  const auto spline = BSpline<double>::scalar(basis, VectorXd::Ones(ell));
  CHECK_THROWS_AS(spline(std::nan("")), InvalidArgument);
  // ±inf are ordinary arguments: clamped to the domain ends by span, zero outside for values
  CHECK(basis.span(INFINITY) == ell - 1);
  CHECK(basis.span(-INFINITY) == d);
  CHECK(basis.values(INFINITY).isZero());
  // the partition of unity still holds at the domain ends (a regression guard for the checks above)
  CHECK(basis.values(0.0).sum() == Approx(1.0).epsilon(1e-15));
  CHECK(basis.values(1.0).sum() == Approx(1.0).epsilon(1e-15));
}

TEST_CASE("clamped_uniform_knots refuses counts whose knot count overflows int") {
  using flexinv::InvalidArgument;
  using flexinv::traj::clamped_uniform_knots;
  // ell + d + 1 with ell = INT_MAX was signed overflow (UBSan) before the check
  CHECK_THROWS_AS(clamped_uniform_knots<double>(2147483647, 3, 0.0, 1.0), InvalidArgument);
  CHECK_THROWS_WITH(clamped_uniform_knots<double>(2147483647, 3, 0.0, 1.0), Catch::Contains("2147483647"));
  CHECK_THROWS_AS(clamped_uniform_knots<double>(10, 2147483647, 0.0, 1.0), InvalidArgument);
  CHECK_THROWS_AS(clamped_uniform_knots<double>(10, -1, 0.0, 1.0), InvalidArgument);
  CHECK_THROWS_AS(clamped_uniform_knots<double>(10, 3, 0.0, std::nan("")), InvalidArgument);
  CHECK_THROWS_AS(clamped_uniform_knots<double>(10, 3, 1.0, 1.0), InvalidArgument);
  CHECK_THROWS_AS(BSplineBasis<double>(VectorXd::LinSpaced(200, 0, 1), 99), InvalidArgument);  // degree > 64
  // the largest accepted count still yields the right size (no allocation of ell here: count only)
  CHECK(clamped_uniform_knots<double>(1000, 3, 0.0, 1.0).size() == 1004);
}
