#pragma once
/// \file traj/bspline.hpp
/// B-splines of any degree by the Cox–de Boor recursion (Jetto, Orsini &
/// Romagnoli, eqs. (1)–(3)), clamped knot vectors with uniform interior knots
/// (their section IV.A), basis values and derivatives, the polynomial piece of a
/// basis function on a knot span, and vector-valued splines (their eqs. (27)–(30)).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace flexinv::traj {

/// Largest degree accepted (Cox–de Boor on more is pointless in double precision).
inline constexpr int kMaxBSplineDegree = 64;
/// Largest knot vector accepted (ℓ + d + 1), far below the int limit.
inline constexpr long long kMaxBSplineKnots = 100000000;

/// Clamped knot vector on [t0, t1] for `control_points` control points and
/// degree `degree`: d+1 knots at t0, d+1 at t1 and control_points-d-1 uniformly
/// spaced interior knots (Jetto, Orsini & Romagnoli, section IV.A). Size ℓ+d+1.
template <class Scalar = double>
Vector<Scalar> clamped_uniform_knots(int control_points, int degree, Scalar t0, Scalar t1) {
  detail::require(degree >= 0 && degree <= kMaxBSplineDegree, "degree must be in [0, ", kMaxBSplineDegree,
                  "] (got ", degree, ")");
  detail::require(control_points >= degree + 1, "control_points must be >= degree + 1 = ",
                  degree + 1, " (got ", control_points, "); use more control points or a lower degree");
  // ℓ + d + 1 knots must be an int (and an Eigen size): refuse before it overflows
  detail::require(static_cast<long long>(control_points) + degree + 1 <= kMaxBSplineKnots, "control_points = ",
                  control_points, " with degree ", degree, " needs more than ", kMaxBSplineKnots, " knots");
  detail::require_finite("t0", t0);
  detail::require_finite("t1", t1);
  detail::require(t1 > t0, "t1 must be > t0 (got t0 = ", t0, ", t1 = ", t1, ")");
  const int ell = control_points, d = degree;
  Vector<Scalar> k(ell + d + 1);
  const int intervals = ell - d;  // number of nonempty knot spans
  for (int i = 0; i <= d; ++i) k(i) = t0;
  for (int j = 1; j < intervals; ++j) k(d + j) = t0 + (t1 - t0) * Scalar(j) / Scalar(intervals);
  for (int i = ell; i < ell + d + 1; ++i) k(i) = t1;
  return k;
}

/// The basis {B_{i,d}}, i = 0..ℓ-1, on a non-decreasing knot vector of size
/// ℓ+d+1 (Jetto, Orsini & Romagnoli, eqs. (2)–(3)). Invariant: knots sorted,
/// finite, with knots[d] < knots[ℓ] (the domain [knots[d], knots[ℓ]] is not
/// empty) and no knot repeated more than d+1 times. The domain is closed: at its
/// right end the last nonempty span is used, so a clamped spline takes its last
/// control point there. Outside the domain every basis function is 0.
template <class Scalar = double>
class BSplineBasis {
 public:
  BSplineBasis() = default;

  /// From knots and degree; throws InvalidArgument when the invariant fails.
  BSplineBasis(Vector<Scalar> knots, int degree) : knots_(std::move(knots)), d_(degree) {
    detail::require(d_ >= 0 && d_ <= kMaxBSplineDegree, "degree must be in [0, ", kMaxBSplineDegree, "] (got ", d_, ")");
    detail::require(knots_.size() <= kMaxBSplineKnots, "knot vector of size ", knots_.size(),
                    " is above the limit ", kMaxBSplineKnots);
    detail::require(knots_.size() >= 2 * d_ + 2, "knot vector of size ", knots_.size(),
                    " is too short for degree ", d_, ": needs at least 2*degree+2 = ", 2 * d_ + 2);
    detail::require_all_finite("knots", knots_);
    for (Eigen::Index i = 1; i < knots_.size(); ++i)
      detail::require(knots_(i) >= knots_(i - 1), "knots must be non-decreasing (knot ", i, " = ",
                      knots_(i), " < knot ", i - 1, " = ", knots_(i - 1), ")");
    detail::require(knots_(d_) < knots_(size()), "the domain [knots[d], knots[l]] is empty");
    for (Eigen::Index i = 0; i + d_ + 1 < knots_.size(); ++i)
      detail::require(knots_(i + d_ + 1) > knots_(i), "knot ", knots_(i), " repeats more than degree+1 = ",
                      d_ + 1, " times");
  }

  /// Clamped basis with uniform interior knots on [t0, t1] (see clamped_uniform_knots).
  static BSplineBasis clamped_uniform(int control_points, int degree, Scalar t0, Scalar t1) {
    return BSplineBasis(clamped_uniform_knots<Scalar>(control_points, degree, t0, t1), degree);
  }

  /// Degree d.
  int degree() const { return d_; }
  /// Number of basis functions ℓ (= number of control points).
  int size() const { return static_cast<int>(knots_.size()) - d_ - 1; }
  /// The knot vector (size ℓ+d+1).
  const Vector<Scalar>& knots() const { return knots_; }
  /// Left end of the domain, knots[d].
  Scalar t_begin() const { return knots_(d_); }
  /// Right end of the domain, knots[ℓ].
  Scalar t_end() const { return knots_(size()); }

  /// Index mu of the knot span holding t: knots[mu] <= t < knots[mu+1] with
  /// d <= mu <= ℓ-1 (t clamped to the domain; t = t_end gives the last nonempty span).
  /// Throws InvalidArgument when t is NaN.
  int span(Scalar t) const {
    using std::isnan;
    detail::require(!isnan(t), "span: t must not be NaN");
    const int ell = size();
    if (t >= knots_(ell)) {
      int mu = ell - 1;
      while (knots_(mu) >= knots_(mu + 1)) --mu;
      return mu;
    }
    if (t <= knots_(d_)) {
      int mu = d_;
      while (knots_(mu + 1) <= knots_(mu)) ++mu;
      return mu;
    }
    const Scalar* first = knots_.data() + d_;
    const Scalar* last = knots_.data() + ell + 1;
    const Scalar* it = std::upper_bound(first, last, t);  // first knot > t
    return static_cast<int>(it - knots_.data()) - 1;
  }

  /// Derivatives of orders 0..order of the d+1 basis functions that may be
  /// nonzero on span mu, evaluated at t with the polynomial pieces of that span
  /// (so t = knots[mu] gives right limits). Row k of `out` is the k-th
  /// derivative, column j belongs to B_{mu-d+j}. (Cox–de Boor with the
  /// derivative recursion, as in Piegl & Tiller's DersBasisFuns.)
  /// Throws InvalidArgument unless d <= mu <= ℓ-1 with knots[mu] < knots[mu+1]
  /// (a nonempty span), 0 <= order <= 64 and t finite.
  void derivatives_on_span(int mu, Scalar t, int order, Matrix<Scalar>& out) const {
    const int d = d_;
    detail::require(mu >= d && mu < size(), "derivatives_on_span: span index mu must be in [", d, ", ",
                    size() - 1, "] (got ", mu, ")");
    detail::require(knots_(mu) < knots_(mu + 1), "derivatives_on_span: span ", mu, " is empty (knots[", mu,
                    "] = knots[", mu + 1, "] = ", knots_(mu), "); use span(t)");
    detail::require(order >= 0 && order <= kMaxBSplineDegree, "derivative order must be in [0, ",
                    kMaxBSplineDegree, "] (got ", order, ")");
    detail::require_finite("derivatives_on_span: t", t);
    out.setZero(order + 1, d + 1);
    Matrix<Scalar> ndu(d + 1, d + 1);
    Vector<Scalar> left(d + 1), right(d + 1);
    ndu(0, 0) = Scalar(1);
    for (int j = 1; j <= d; ++j) {
      left(j) = t - knots_(mu + 1 - j);
      right(j) = knots_(mu + j) - t;
      Scalar saved = Scalar(0);
      for (int r = 0; r < j; ++r) {
        ndu(j, r) = right(r + 1) + left(j - r);  // knot differences (lower triangle)
        const Scalar tmp = ndu(r, j - 1) / ndu(j, r);
        ndu(r, j) = saved + right(r + 1) * tmp;
        saved = left(j - r) * tmp;
      }
      ndu(j, j) = saved;
    }
    for (int j = 0; j <= d; ++j) out(0, j) = ndu(j, d);
    const int n = std::min(order, d);
    Matrix<Scalar> a(2, d + 1);
    for (int r = 0; r <= d; ++r) {
      int s1 = 0, s2 = 1;
      a(0, 0) = Scalar(1);
      for (int k = 1; k <= n; ++k) {
        Scalar dv = Scalar(0);
        const int rk = r - k, pk = d - k;
        if (r >= k) {
          a(s2, 0) = a(s1, 0) / ndu(pk + 1, rk);
          dv = a(s2, 0) * ndu(rk, pk);
        }
        const int j1 = (rk >= -1) ? 1 : -rk;
        const int j2 = (r - 1 <= pk) ? k - 1 : d - r;
        for (int j = j1; j <= j2; ++j) {
          a(s2, j) = (a(s1, j) - a(s1, j - 1)) / ndu(pk + 1, rk + j);
          dv += a(s2, j) * ndu(rk + j, pk);
        }
        if (r <= pk) {
          a(s2, k) = -a(s1, k - 1) / ndu(pk + 1, r);
          dv += a(s2, k) * ndu(r, pk);
        }
        out(k, r) = dv;
        std::swap(s1, s2);
      }
    }
    Scalar f = Scalar(d);
    for (int k = 1; k <= n; ++k) {
      out.row(k) *= f;
      f *= Scalar(d - k);
    }
  }

  /// All ℓ basis functions (or their derivative of order `order`) at t; zero
  /// outside the domain. Sums to 1 inside the domain for order 0 (partition of unity).
  Vector<Scalar> values(Scalar t, int order = 0) const {
    using std::isnan;
    detail::require(!isnan(t), "values: t must not be NaN");
    Vector<Scalar> v = Vector<Scalar>::Zero(size());
    if (!(t >= t_begin() && t <= t_end())) return v;
    const int mu = span(t);
    Matrix<Scalar> ders;
    derivatives_on_span(mu, t, order, ders);
    v.segment(mu - d_, d_ + 1) = ders.row(order).transpose();
    return v;
  }

  /// B_{i,d}(t) or its derivative of order `order`.
  Scalar value(int i, Scalar t, int order = 0) const {
    detail::require(i >= 0 && i < size(), "basis index must be in [0, ", size() - 1, "] (got ", i, ")");
    return values(t, order)(i);
  }

  /// Coefficients (ascending powers of t - knots[mu]) of the polynomial that B_i
  /// equals on span mu (size d+1; all zero when B_i vanishes there or the span is
  /// empty). InvalidArgument unless 0 <= i < ℓ and d <= mu < ℓ.
  Vector<Scalar> piece(int i, int mu) const {
    detail::require(i >= 0 && i < size(), "piece: basis index i must be in [0, ", size() - 1, "] (got ", i, ")");
    detail::require(mu >= d_ && mu < size(), "piece: span index mu must be in [", d_, ", ", size() - 1, "] (got ", mu,
                    ")");
    Vector<Scalar> c = Vector<Scalar>::Zero(d_ + 1);
    if (!(knots_(mu + 1) > knots_(mu)) || i < mu - d_ || i > mu) return c;
    Matrix<Scalar> ders;
    derivatives_on_span(mu, knots_(mu), d_, ders);
    Scalar fact = Scalar(1);
    for (int k = 0; k <= d_; ++k) {
      if (k > 0) fact *= Scalar(k);
      c(k) = ders(k, i - (mu - d_)) / fact;
    }
    return c;
  }

  /// Support [knots[i], knots[i+d+1]] of B_i; InvalidArgument unless 0 <= i < ℓ.
  std::pair<Scalar, Scalar> support(int i) const {
    detail::require(i >= 0 && i < size(), "support: basis index must be in [0, ", size() - 1, "] (got ", i, ")");
    return {knots_(i), knots_(i + d_ + 1)};
  }

  /// Order of continuity of splines at the knot value of knots[j] (Jetto, Orsini
  /// & Romagnoli, Property 2): d - m for a knot of multiplicity m (-1: a jump).
  /// InvalidArgument unless 0 <= j < ℓ+d+1.
  int continuity_at_knot(int j) const {
    detail::require(j >= 0 && j < knots_.size(), "continuity_at_knot: knot index must be in [0, ",
                    knots_.size() - 1, "] (got ", j, ")");
    const Scalar v = knots_(j);
    int m = 0;
    for (Eigen::Index i = 0; i < knots_.size(); ++i) m += (knots_(i) == v) ? 1 : 0;
    return d_ - m;
  }

 private:
  Vector<Scalar> knots_;
  int d_ = 0;
};

/// A vector-valued spline s(t) = Σ_i c_i B_{i,d}(t) (Jetto, Orsini & Romagnoli,
/// eqs. (27)–(30)): control points are the columns of a dim × ℓ matrix.
/// Invariant: control.cols() == basis.size(), entries finite.
template <class Scalar = double>
class BSpline {
 public:
  BSpline() = default;

  /// Throws DimensionError when control has not basis.size() columns.
  BSpline(BSplineBasis<Scalar> basis, Matrix<Scalar> control)
      : basis_(std::move(basis)), control_(std::move(control)) {
    detail::require_size("BSpline: control points (columns)", control_.cols(), basis_.size(),
                         "one column per basis function");
    detail::require_all_finite("BSpline: control points", control_);
  }

  /// Scalar spline from a vector of ℓ control points.
  static BSpline scalar(BSplineBasis<Scalar> basis, const Vector<Scalar>& c) {
    return BSpline(std::move(basis), Matrix<Scalar>(c.transpose()));
  }

  /// The basis.
  const BSplineBasis<Scalar>& basis() const { return basis_; }
  /// Control points, dim × ℓ.
  const Matrix<Scalar>& control() const { return control_; }
  /// Dimension of the values.
  Eigen::Index dim() const { return control_.rows(); }

  /// s(t), or its derivative of order `order` (zero outside the domain).
  Vector<Scalar> operator()(Scalar t, int order = 0) const {
    using std::isnan;
    detail::require(!isnan(t), "BSpline: t must not be NaN");
    Vector<Scalar> v = Vector<Scalar>::Zero(dim());
    if (!(t >= basis_.t_begin() && t <= basis_.t_end())) return v;
    const int mu = basis_.span(t), d = basis_.degree();
    Matrix<Scalar> ders;
    basis_.derivatives_on_span(mu, t, order, ders);
    if (order > d) return v;
    v.noalias() = control_.middleCols(mu - d, d + 1) * ders.row(order).transpose();
    return v;
  }

  /// Componentwise [min, max] of the control points: by the convex hull property
  /// (Jetto, Orsini & Romagnoli, Property 1) s(t) stays inside this box on the domain.
  std::pair<Vector<Scalar>, Vector<Scalar>> hull_box() const {
    return {control_.rowwise().minCoeff(), control_.rowwise().maxCoeff()};
  }

 private:
  BSplineBasis<Scalar> basis_;
  Matrix<Scalar> control_;
};

}  // namespace flexinv::traj
