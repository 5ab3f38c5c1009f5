// Preconditions of the public entry points (issue #14 item 3), one table:
// entry point × bad input → the flexinv::Error subtype and a fragment of its
// message (the argument's name, the value or the expected range). Every row
// must throw that type: no crash, no silent answer. The table in
// docs/hardening.md ("Library preconditions") lists the same rows.
//
// Only header-only entry points are here (the compiled ones have their own
// tests: sim/, inversion/{fft,ilc,regulation}.cpp, model/fit.cpp, io/).

#include "flexinv/error.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/discretize.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/polynomial.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/lti/zeros.hpp"
#include "flexinv/opt/box_lsq.hpp"
#include "flexinv/opt/lsq_linear_ineq.hpp"
#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/design.hpp"
#include "flexinv/shaping/ei.hpp"
#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"
#include "flexinv/traj/bspline.hpp"
#include "flexinv/traj/rest_to_rest.hpp"
#include "flexinv/traj/scurve.hpp"
#include "flexinv/traj/transition.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <typeinfo>
#include <vector>

using namespace flexinv;
using C = std::complex<double>;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

/// An index the compiler cannot see through (a constant -1 propagated into
/// the code behind the check would trip -Warray-bounds in unreachable code).
int opaque(int v) {
  volatile int x = v;
  return x;
}

enum class Kind { invalid_argument, dimension, not_applicable, infeasible };

const char* name(Kind k) {
  switch (k) {
    case Kind::invalid_argument: return "InvalidArgument";
    case Kind::dimension: return "DimensionError";
    case Kind::not_applicable: return "NotApplicable";
    case Kind::infeasible: return "Infeasible";
  }
  return "?";
}

/// One row: the entry point, the bad input, the call, the expected type and a
/// fragment its message must contain.
struct Row {
  const char* entry;
  const char* input;
  std::function<void()> call;
  Kind kind;
  const char* fragment;
};

bool has_kind(const Error& e, Kind k) {
  switch (k) {
    case Kind::invalid_argument: return dynamic_cast<const InvalidArgument*>(&e) != nullptr;
    case Kind::dimension: return dynamic_cast<const DimensionError*>(&e) != nullptr;
    case Kind::not_applicable: return dynamic_cast<const NotApplicable*>(&e) != nullptr;
    case Kind::infeasible: return dynamic_cast<const Infeasible*>(&e) != nullptr;
  }
  return false;
}

void check_rows(const std::vector<Row>& rows) {
  for (const Row& r : rows) {
    CAPTURE(r.entry, r.input, name(r.kind), r.fragment);
    bool threw = false;
    try {
      r.call();
    } catch (const Error& e) {
      threw = true;
      CAPTURE(e.what());
      CHECK(has_kind(e, r.kind));
      CHECK_THAT(std::string(e.what()), Catch::Contains(r.fragment));
    } catch (const std::exception& e) {
      threw = true;
      FAIL_CHECK("not a flexinv::Error: " << typeid(e).name() << ": " << e.what());
    }
    if (!threw) FAIL_CHECK("no exception");
  }
}

lti::StateSpace<double> siso(int n = 2) {
  MatrixXd A = MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1;
  for (int i = 0; i < n; ++i) A(n - 1, i) = -(i + 1.0);
  MatrixXd B = MatrixXd::Zero(n, 1);
  B(n - 1, 0) = 1;
  MatrixXd Cm = MatrixXd::Zero(1, n);
  Cm(0, 0) = 1;
  return lti::StateSpace<double>(A, B, Cm, MatrixXd::Zero(1, 1));
}

inversion::ZpkPlant<double> plant_with_zeros(std::vector<C> z) {
  inversion::ZpkPlant<double> g;
  g.zeros = CVector<double>::Map(z.data(), Eigen::Index(z.size()));
  g.poles = CVector<double>(4);
  g.poles << C(-1, 2), C(-1, -2), C(-3, 0), C(-4, 0);
  g.gain = 1;
  return g;
}

}  // namespace

TEST_CASE("lti entry points refuse bad input with a clear error") {
  using lti::Polynomial;
  using lti::StateSpace;
  using lti::TransferFunction;
  const auto sys = siso();
  std::vector<Row> rows = {
      {"Polynomial(ascending)", "NaN coefficient", [] { Polynomial<double>(VectorXd::Constant(2, kNaN)); },
       Kind::invalid_argument, "finite"},
      {"Polynomial::monomial", "k = -1", [] { Polynomial<double>::monomial(opaque(-1)); }, Kind::invalid_argument, "got -1"},
      {"Polynomial::monomial", "k = INT_MAX (k + 1 overflows)",
       [] { Polynomial<double>::monomial(std::numeric_limits<int>::max()); }, Kind::invalid_argument, "2147483647"},
      {"Polynomial::derivative", "k = -2", [] { Polynomial<double>::monomial(1).derivative(opaque(-2)); },
       Kind::invalid_argument, "got -2"},
      {"TransferFunction", "zero denominator",
       [] { TransferFunction<double>(Polynomial<double>::constant(1.0), Polynomial<double>::constant(0.0)); },
       Kind::invalid_argument, "denominator"},
      {"StateSpace", "B with the wrong rows",
       [] { StateSpace<double>(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1)); },
       Kind::dimension, "B must have 2 rows"},
      {"StateSpace", "NaN in A",
       [] { StateSpace<double>(MatrixXd::Constant(1, 1, kNaN), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1)); },
       Kind::invalid_argument, "StateSpace: A"},
      {"discretize", "h = 0", [&] { lti::discretize(sys, 0.0); }, Kind::invalid_argument, "discretize: h"},
      {"discretize", "h = NaN", [&] { lti::discretize(sys, kNaN); }, Kind::invalid_argument, "discretize: h"},
      {"expm", "non-square", [] { lti::expm(MatrixXd::Ones(2, 3)); }, Kind::dimension, "square"},
      {"expm", "inf entry", [] { lti::expm(MatrixXd::Constant(2, 2, kInf)); }, Kind::invalid_argument, "finite"},
      {"balance", "non-square", [] { MatrixXd a = MatrixXd::Ones(2, 3); lti::balance(a); }, Kind::dimension, "square"},
      {"balance", "NaN entry", [] { MatrixXd a = MatrixXd::Constant(2, 2, kNaN); lti::balance(a); },
       Kind::invalid_argument, "finite"},
      {"balance", "max_sweeps = -1", [] { MatrixXd a = MatrixXd::Identity(2, 2); lti::balance(a, -1); },
       Kind::invalid_argument, "max_sweeps"},
      {"forced_response", "unsorted times",
       [&] { VectorXd t(3); t << 0, 2, 1; lti::forced_response(sys, lti::PiecewisePolynomial<double>::constant(1.0), VectorXd(), 0.0, t); },
       Kind::invalid_argument, "sorted"},
      {"forced_response", "x0 of the wrong size",
       [&] { lti::forced_response(sys, lti::PiecewisePolynomial<double>::constant(1.0), VectorXd::Zero(5), 0.0, VectorXd::LinSpaced(3, 0, 1)); },
       Kind::dimension, "x0"},
      {"forced_response", "NaN time",
       [&] { VectorXd t(2); t << 0, kNaN; lti::forced_response(sys, lti::PiecewisePolynomial<double>::constant(1.0), VectorXd(), 0.0, t); },
       Kind::invalid_argument, "times"},
      {"PiecewisePolynomial", "decreasing breakpoints",
       [] { lti::PiecewisePolynomial<double>({1.0, 0.0}, {MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1)}); },
       Kind::invalid_argument, "increasing"},
      {"PiecewisePolynomial", "breakpoints and pieces differ in number",
       [] { lti::PiecewisePolynomial<double>({0.0, 1.0}, {MatrixXd::Ones(1, 1)}); }, Kind::dimension,
       "one coefficient matrix per breakpoint"},
      {"PiecewisePolynomial::zero_order_hold", "values of the wrong size",
       [] { lti::PiecewisePolynomial<double>::zero_order_hold(VectorXd::LinSpaced(3, 0, 1), MatrixXd::Ones(2, 1)); },
       Kind::dimension, ""},
      {"to_transfer_function(ss, i, j)", "output index out of range",
       [&] { lti::to_transfer_function(sys, opaque(3), 0); }, Kind::dimension, "output index i = 3"},
      {"to_transfer_function(ss, i, j)", "input index -1", [&] { lti::to_transfer_function(sys, 0, opaque(-1)); },
       Kind::dimension, "input index j = -1"},
      {"controllability_matrix", "B with the wrong rows",
       [] { lti::controllability_matrix<double>(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1)); }, Kind::dimension,
       "B n x m"},
      {"invariant_zeros", "NaN in C",
       [] { MatrixXd Cn = MatrixXd::Constant(1, 2, kNaN); lti::invariant_zeros(StateSpace<double>(MatrixXd::Identity(2, 2), MatrixXd::Ones(2, 1), Cn, MatrixXd::Zero(1, 1))); },
       Kind::invalid_argument, "C"},
      {"place", "wrong number of poles",
       [&] { CVector<double> p(3); p << C(-1, 0), C(-2, 0), C(-3, 0); lti::place<double>(sys.A, sys.B, p); },
       Kind::dimension, "3"},
      {"place", "a complex pole without its conjugate",
       [&] { CVector<double> p(2); p << C(-1, 1), C(-2, 0); lti::place<double>(sys.A, sys.B, p); },
       Kind::invalid_argument, "conjugate"},
      {"place", "NaN pole",
       [&] { CVector<double> p(2); p << C(kNaN, 0), C(-2, 0); lti::place<double>(sys.A, sys.B, p); },
       Kind::invalid_argument, "finite"},
  };
  check_rows(rows);
}

TEST_CASE("traj entry points refuse bad input with a clear error") {
  using traj::BSplineBasis;
  const auto basis = BSplineBasis<double>::clamped_uniform(8, 3, 0.0, 1.0);
  std::vector<Row> rows = {
      {"TransitionPolynomial", "tau = 0", [] { traj::TransitionPolynomial<double>(2, 1.0, 0.0); },
       Kind::invalid_argument, "tau"},
      {"TransitionPolynomial", "order = -1", [] { traj::TransitionPolynomial<double>(-1, 1.0, 1.0); },
       Kind::invalid_argument, "order"},
      {"TransitionPolynomial", "y1 = NaN", [] { traj::TransitionPolynomial<double>(2, kNaN, 1.0); },
       Kind::invalid_argument, "y1"},
      {"SCurve", "b <= a", [] { traj::SCurve<double>(1.0, 1.0, 0.0, 1.0); }, Kind::invalid_argument, "a < b"},
      {"rest_to_rest", "velocity limit 0",
       [] { traj::RestToRestLimits<double> l; l.velocity = 0; traj::rest_to_rest(1.0, l); },
       Kind::invalid_argument, "velocity"},
      {"rest_to_rest", "distance inf", [] { traj::rest_to_rest(kInf, traj::RestToRestLimits<double>{}); },
       Kind::invalid_argument, "distance"},
      {"clamped_uniform_knots", "control_points = INT_MAX (ℓ + d + 1 overflows)",
       [] { traj::clamped_uniform_knots<double>(std::numeric_limits<int>::max(), 3, 0.0, 1.0); },
       Kind::invalid_argument, "control_points"},
      {"BSplineBasis", "decreasing knots",
       [] { VectorXd k(8); k << 0, 0, 0, 0, 1, 0.5, 1, 1; BSplineBasis<double>(k, 3); }, Kind::invalid_argument,
       "non-decreasing"},
      {"BSplineBasis::span", "t = NaN", [&] { (void)basis.span(kNaN); }, Kind::invalid_argument, "NaN"},
      {"BSplineBasis::support", "i = ℓ", [&] { (void)basis.support(opaque(8)); }, Kind::invalid_argument, "got 8"},
      {"BSplineBasis::support", "i = -1", [&] { (void)basis.support(opaque(-1)); }, Kind::invalid_argument, "got -1"},
      {"BSplineBasis::continuity_at_knot", "j past the knots", [&] { (void)basis.continuity_at_knot(opaque(12)); },
       Kind::invalid_argument, "12"},
      {"BSplineBasis::derivatives_on_span", "mu below the degree",
       [&] { MatrixXd o; basis.derivatives_on_span(opaque(1), 0.1, 1, o); }, Kind::invalid_argument, "mu"},
      {"BSplineBasis::value", "i = ℓ", [&] { (void)basis.value(opaque(8), 0.5); }, Kind::invalid_argument, "got 8"},
      {"BSplineBasis::piece", "i = -1", [&] { (void)basis.piece(opaque(-1), 4); }, Kind::invalid_argument, "got -1"},
      {"BSplineBasis::piece", "mu = ℓ", [&] { (void)basis.piece(3, opaque(8)); }, Kind::invalid_argument, "got 8"},
      {"BSplineBasis::values", "order = -1", [&] { (void)basis.values(0.5, opaque(-1)); }, Kind::invalid_argument, "order"},
      {"BSpline", "control points of the wrong count",
       [&] { traj::BSpline<double>::scalar(basis, VectorXd::Zero(5)); }, Kind::dimension, "control points"},
      {"BSpline", "inf control point",
       [&] { VectorXd c = VectorXd::Zero(8); c(2) = kInf; traj::BSpline<double>::scalar(basis, c); },
       Kind::invalid_argument, "finite"},
  };
  check_rows(rows);
}

TEST_CASE("opt entry points refuse bad input with a clear error") {
  using opt::solve_box_lsq;
  using opt::solve_box_lsq_normal;
  const MatrixXd D = (MatrixXd(3, 2) << 1, 0, 0, 1, 1, 1).finished();
  const VectorXd b = VectorXd::Ones(3), lo = VectorXd::Constant(2, -1), hi = VectorXd::Constant(2, 1);
  const MatrixXd G = D.transpose() * D;
  const VectorXd g = D.transpose() * b;
  std::vector<Row> rows = {
      {"solve_box_lsq", "D with no columns", [] { solve_box_lsq<double>(MatrixXd(3, 0), VectorXd::Ones(3), VectorXd(), VectorXd()); },
       Kind::dimension, "no columns"},
      {"solve_box_lsq", "b of the wrong size", [&] { solve_box_lsq<double>(D, VectorXd::Ones(2), lo, hi); },
       Kind::dimension, "b"},
      {"solve_box_lsq", "NaN in D", [&] { MatrixXd Dn = D; Dn(1, 1) = kNaN; solve_box_lsq<double>(Dn, b, lo, hi); },
       Kind::invalid_argument, "D"},
      {"solve_box_lsq", "lo > hi", [&] { VectorXd l2 = lo; l2(1) = 2; solve_box_lsq<double>(D, b, l2, hi); },
       Kind::infeasible, "lo(1) = 2 > hi(1) = 1"},
      {"solve_box_lsq", "NaN bound", [&] { VectorXd l2 = lo; l2(0) = kNaN; solve_box_lsq<double>(D, b, l2, hi); },
       Kind::invalid_argument, "lo(0)"},
      {"solve_box_lsq", "warm start x of the wrong size",
       [&] { opt::BoxLsqWarmStart<double> w; w.x = VectorXd::Zero(5); solve_box_lsq<double>(D, b, lo, hi, {}, w); },
       Kind::dimension, "warm start x"},
      {"solve_box_lsq", "warm start state of the wrong size",
       [&] { opt::BoxLsqWarmStart<double> w; w.state.assign(1, opt::BoundState::free); solve_box_lsq<double>(D, b, lo, hi, {}, w); },
       Kind::dimension, "warm start"},
      {"solve_box_lsq", "kkt_tolerance = 0",
       [&] { opt::BoxLsqSettings<double> s; s.kkt_tolerance = 0; solve_box_lsq<double>(D, b, lo, hi, s); },
       Kind::invalid_argument, "kkt_tolerance"},
      {"solve_box_lsq_normal", "G 0x0", [] { solve_box_lsq_normal<double>(MatrixXd(0, 0), VectorXd(), 0.0, VectorXd(), VectorXd()); },
       Kind::dimension, "no unknowns"},
      {"solve_box_lsq_normal", "asymmetric G",
       [&] { MatrixXd Ga = G; Ga(0, 1) += 0.5; solve_box_lsq_normal<double>(Ga, g, b.squaredNorm(), lo, hi); },
       Kind::invalid_argument, "symmetric"},
      {"solve_box_lsq_normal", "g of the wrong size",
       [&] { solve_box_lsq_normal<double>(G, VectorXd::Ones(3), 1.0, lo, hi); }, Kind::dimension, "g"},
      {"solve_box_lsq_normal", "btb = NaN", [&] { solve_box_lsq_normal<double>(G, g, kNaN, lo, hi); },
       Kind::invalid_argument, "btb"},
      {"lsq_linear_ineq", "G 0x0",
       [] { opt::lsq_linear_ineq<double>(MatrixXd(0, 0), VectorXd(), opt::LinearConstraints<double>{}); },
       Kind::dimension, "no unknowns"},
      {"lsq_linear_ineq", "asymmetric G",
       [&] { MatrixXd Ga = G; Ga(0, 1) += 0.5; opt::lsq_linear_ineq<double>(Ga, g, opt::LinearConstraints<double>{}); },
       Kind::invalid_argument, "symmetric"},
      {"lsq_linear_ineq", "NaN in g",
       [&] { VectorXd gn = g; gn(0) = kNaN; opt::lsq_linear_ineq<double>(G, gn, opt::LinearConstraints<double>{}); },
       Kind::invalid_argument, "g"},
      {"lsq_linear_ineq", "NaN bound of a row",
       [&] { auto c = opt::LinearConstraints<double>::dense(MatrixXd::Identity(2, 2), VectorXd::Constant(2, kNaN), VectorXd::Ones(2)); opt::lsq_linear_ineq<double>(G, g, c); },
       Kind::invalid_argument, "lower"},
      {"lsq_linear_ineq", "constraint row of the wrong width",
       [&] { auto c = opt::LinearConstraints<double>::dense(MatrixXd::Identity(3, 3), -VectorXd::Ones(3), VectorXd::Ones(3)); opt::lsq_linear_ineq<double>(G, g, c); },
       Kind::dimension, "row"},
      {"lsq_linear_ineq", "lower > upper",
       [&] { auto c = opt::LinearConstraints<double>::dense(MatrixXd::Identity(2, 2), VectorXd::Constant(2, 2), VectorXd::Ones(2)); opt::lsq_linear_ineq<double>(G, g, c); },
       Kind::invalid_argument, "lower = 2 > upper = 1"},
      {"lsq_linear_ineq", "feasibility_tolerance = -1",
       [&] { opt::LinearIneqSettings<double> s; s.feasibility_tolerance = -1; opt::lsq_linear_ineq<double>(G, g, opt::LinearConstraints<double>{}, s); },
       Kind::invalid_argument, "feasibility_tolerance"},
  };
  check_rows(rows);
}

TEST_CASE("inversion entry points refuse bad input with a clear error") {
  using namespace flexinv::inversion;
  const auto g = plant_with_zeros({C(-2, 0), C(3, 0)});
  const auto e = InverseExpansion<double>::from_plant(g);
  const ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(2, 1.0, 1.0));
  const double theta_f = 1.0 / g.dc_gain();  // y1 = 1
  const HubLimits<double> lim{std::min(0.0, theta_f) - 1.0, std::max(0.0, theta_f) + 1.0, 10.0, 10.0};
  const auto tr = truncate(inv, 1e-4, 1e-4);
  std::vector<Row> rows = {
      {"InverseExpansion::from_plant", "zero on the imaginary axis",
       [] { InverseExpansion<double>::from_plant(plant_with_zeros({C(0, 2), C(0, -2)})); }, Kind::not_applicable,
       "imaginary axis"},
      {"InverseExpansion::from_plant", "improper plant (more zeros than poles)",
       [] { InverseExpansion<double>::from_plant(plant_with_zeros({C(-1, 0), C(-2, 0), C(-3, 0), C(-5, 0), C(-6, 0)})); },
       Kind::not_applicable, "improper"},
      {"InverseExpansion::from_plant", "NaN zero",
       [] { InverseExpansion<double>::from_plant(plant_with_zeros({C(kNaN, 0)})); }, Kind::invalid_argument,
       "plant zeros"},
      {"InverseExpansion::from_plant", "gain 0",
       [] { auto p = plant_with_zeros({C(-2, 0)}); p.gain = 0; InverseExpansion<double>::from_plant(p); },
       Kind::invalid_argument, "gain"},
      {"ExactInversion", "transition order below the relative degree",
       [&] { ExactInversion<double>(e, traj::TransitionPolynomial<double>(0, 1.0, 1.0)); }, Kind::invalid_argument,
       "order"},
      {"certified_extrema", "d = -1", [&] { certified_extrema(inv, opaque(-1)); }, Kind::invalid_argument, "d = -1"},
      {"certified_extrema", "d above l − r + 1", [&] { certified_extrema(inv, opaque(9)); }, Kind::invalid_argument, "d = 9"},
      {"certified_extrema", "tolerance 0",
       [&] { ExtremaSettings<double> s; s.tolerance = 0; certified_extrema(inv, 0, s); }, Kind::invalid_argument,
       "tolerance"},
      {"check_bounds", "lo > hi", [&] { check_bounds(inv, opaque(0), 1.0, -1.0); }, Kind::invalid_argument, "lo"},
      {"check_bounds", "lo NaN", [&] { check_bounds(inv, 0, kNaN, 1.0); }, Kind::invalid_argument, "lo"},
      {"minimum_time", "y1 = 0", [&] { minimum_time(e, 4, 0.0, lim); }, Kind::invalid_argument, "y1 must be nonzero"},
      {"minimum_time", "order l below r + 2 (θ̈ not continuous)", [&] { minimum_time(e, 2, 1.0, lim); },
       Kind::invalid_argument, "needs l >= 4"},
      {"minimum_time", "limits unset", [&] { minimum_time(e, 4, 1.0, HubLimits<double>{}); }, Kind::invalid_argument,
       "is not set"},
      {"minimum_time", "tau_tolerance = 0",
       [&] { MinTimeSettings<double> s; s.tau_tolerance = 0; minimum_time(e, 4, 1.0, lim, s); },
       Kind::invalid_argument, "tau_tolerance"},
      {"minimum_time", "growth = 1",
       [&] { MinTimeSettings<double> s; s.growth = 1; minimum_time(e, 4, 1.0, lim, s); }, Kind::invalid_argument,
       "growth"},
      {"minimum_time", "tau_cap = inf",
       [&] { MinTimeSettings<double> s; s.tau_cap = kInf; minimum_time(e, 4, 1.0, lim, s); }, Kind::invalid_argument,
       "tau_cap"},
      {"minimum_time", "certificate_max_steps = 0",
       [&] { MinTimeSettings<double> s; s.certificate_max_steps = 0; minimum_time(e, 4, 1.0, lim, s); },
       Kind::invalid_argument, "certificate_max_steps"},
      {"minimum_time", "max_relative_tip_error = NaN",
       [&] { MinTimeSettings<double> s; s.max_relative_tip_error = kNaN; minimum_time(e, 4, 1.0, lim, s); },
       Kind::invalid_argument, "max_relative_tip_error"},
      {"truncate", "eps0 = 0", [&] { truncate(inv, 0.0, 1e-4); }, Kind::invalid_argument, "eps0"},
      {"truncate", "eps1 = 5e-324 (below the rounding of θ)", [&] { truncate(inv, 1e-4, 5e-324); },
       Kind::invalid_argument, "eps1"},
      {"truncate", "eps0 = inf", [&] { truncate(inv, kInf, 1e-4); }, Kind::invalid_argument, "eps0"},
      {"truncate", "resolution NaN", [&] { truncate(inv, 1e-4, 1e-4, kNaN); }, Kind::invalid_argument, "resolution"},
      {"uniform_grid", "n = 0", [] { uniform_grid(0.0, 1.0, 0); }, Kind::invalid_argument, "n"},
      {"uniform_grid", "t1 < t0", [] { uniform_grid(1.0, 0.0, 10); }, Kind::invalid_argument, "t1"},
      {"uniform_grid", "t0 NaN", [] { uniform_grid(kNaN, 1.0, 10); }, Kind::invalid_argument, "t0"},
      {"uniform_grid", "n = 1e12 (8 TB)", [] { uniform_grid(0.0, 1.0, Eigen::Index(1e12)); }, Kind::invalid_argument,
       "n"},
      {"simulate_tip", "times before t_s",
       [&] { simulate_tip(g, inv, tr, uniform_grid(tr.preaction_start - 1.0, 2.0, 10)); }, Kind::invalid_argument,
       "t_s"},
      {"simulate_tip", "unsorted times",
       [&] { VectorXd t(3); t << 0.5, 0.2, 1.0; simulate_tip(g, inv, tr, t); }, Kind::invalid_argument, "sorted"},
      {"hermite_command", "h = 0", [&] { hermite_command(inv, tr, 0.0); }, Kind::invalid_argument, "hermite_command: h"},
      {"truncated_value", "derivative order -1", [&] { truncated_value(inv, tr, 0.5, opaque(-1)); }, Kind::invalid_argument,
       "order"},
  };
  check_rows(rows);
}

TEST_CASE("pseudo-inversion entry points refuse bad input with a clear error") {
  using namespace flexinv::inversion;
  // a stable second-order closed loop with outputs y and u
  MatrixXd A(2, 2), B(2, 1), Cm(2, 2), Dm = MatrixXd::Zero(2, 1);
  A << 0, 1, -4, -2;
  B << 0, 4;
  Cm << 1, 0, 4, -0.5;
  const lti::StateSpace<double> sys(A, B, Cm, Dm);
  PseudoSettings<double> s;
  s.control_points = 12;
  s.transient_time = 6;
  s.sample_step = 0.05;
  s.u_min = -5;
  s.u_max = 5;
  const PseudoInverter<double> pinv(sys, s);
  auto step = [](double) { return 1.0; };
  std::vector<Row> rows = {
      {"PseudoInverter", "control_points unset",
       [&] { auto t = s; t.control_points = 0; PseudoInverter<double>(sys, t); }, Kind::invalid_argument,
       "control_points"},
      {"PseudoInverter", "sample_step not dividing t_t",
       [&] { auto t = s; t.sample_step = 0.07; PseudoInverter<double>(sys, t); }, Kind::invalid_argument, ""},
      {"PseudoInverter", "u_min > u_max", [&] { auto t = s; t.u_min = 6; PseudoInverter<double>(sys, t); },
       Kind::invalid_argument, "u_min"},
      {"PseudoInverter", "unstable closed loop",
       [&] { MatrixXd Au = A; Au(1, 1) = 2; PseudoInverter<double>(lti::StateSpace<double>(Au, B, Cm, Dm), s); },
       Kind::not_applicable, ""},
      {"PseudoInverter::solve", "transition_time >= t_t", [&] { pinv.solve(Approach::constrained, step, 1.0, 6.0); },
       Kind::invalid_argument, "transition_time"},
      {"PseudoInverter::solve", "transition_time NaN", [&] { pinv.solve(Approach::constrained, step, 1.0, kNaN); },
       Kind::invalid_argument, "transition_time"},
      {"PseudoInverter::solve", "y_d_final inf", [&] { pinv.solve(Approach::constrained, step, kInf, 1.0); },
       Kind::invalid_argument, "y_d_final"},
      {"PseudoInverter::solve", "x0 of the wrong size",
       [&] { pinv.solve(Approach::constrained, step, 1.0, 1.0, VectorXd::Ones(3)); }, Kind::dimension, "x0"},
      {"PseudoInverter::solve", "y_d returns NaN",
       [&] { pinv.solve(Approach::constrained, [](double) { return kNaN; }, 1.0, 1.0); }, Kind::invalid_argument,
       "y_d("},
      {"PseudoInverter::solve", "warm start of the wrong size",
       [&] { opt::BoxLsqWarmStart<double> w; w.x = VectorXd::Zero(3); pinv.solve(Approach::constrained, step, 1.0, 1.0, {}, w); },
       Kind::dimension, "warm start"},
      {"switch_setpoints", "values and times differ in number",
       [&] { switch_setpoints(pinv, Approach::constrained, {0.0, 10.0}, {1.0}, 0.0, 1.0); }, Kind::dimension,
       "setpoint values"},
      {"switch_setpoints", "gap not above t_t",
       [&] { switch_setpoints(pinv, Approach::constrained, {0.0, 3.0}, {1.0, 0.0}, 0.0, 1.0); },
       Kind::invalid_argument, "must exceed t_t"},
      {"switch_setpoints", "NaN time",
       [&] { switch_setpoints(pinv, Approach::constrained, {0.0, kNaN}, {1.0, 0.0}, 0.0, 1.0); },
       Kind::invalid_argument, "times"},
  };
  check_rows(rows);
}

TEST_CASE("shaping entry points refuse bad input with a clear error") {
  using namespace flexinv::shaping;
  const Mode<double> m{2.0, 0.05};
  std::vector<Row> rows = {
      {"zv", "zeta = 1", [] { zv(Mode<double>{2.0, 1.0}); }, Kind::invalid_argument, "zeta"},
      {"zv", "omega = 0", [] { zv(Mode<double>{0.0, 0.1}); }, Kind::invalid_argument, "omega"},
      {"zv_power", "n = 0", [&] { zv_power(m, opaque(0)); }, Kind::invalid_argument, "n must be"},
      {"ei_shaper", "humps = 4", [&] { ei_shaper(m, opaque(4)); }, Kind::invalid_argument, "humps"},
      {"convolve", "times and amplitudes differ in number",
       [&] { ImpulseSequence<double> a{{0.0, 1.0}, {1.0}}; convolve(a, zv(m)); }, Kind::dimension, ""},
      {"apply", "an empty shaper",
       [&] { apply(ImpulseSequence<double>{}, lti::PiecewisePolynomial<double>::constant(1.0)); },
       Kind::invalid_argument, "no impulses"},
      {"residual_vibration", "amplitudes summing to 0",
       [&] { residual_vibration(ImpulseSequence<double>{{0.0, 1.0}, {1.0, -1.0}}, m); }, Kind::invalid_argument,
       "sum to 0"},
      {"vibration_vector", "omega NaN", [&] { vibration_vector(zv(m), kNaN, 0.0); }, Kind::invalid_argument, "omega"},
      {"vibration_vector", "zeta = 1", [&] { vibration_vector(zv(m), 1.0, 1.0); }, Kind::invalid_argument, "zeta"},
      {"insensitivity", "tolerance 0",
       [&] { InsensitivitySettings<double> st; st.tolerance = 0; insensitivity(zv(m), m, st); },
       Kind::invalid_argument, "tolerance"},
      {"insensitivity", "step = 0 (the scan never ends)",
       [&] { InsensitivitySettings<double> st; st.step = 0; insensitivity(zv(m), m, st); }, Kind::invalid_argument,
       "step"},
      {"insensitivity", "step = 1e-300 (1e300 scan points)",
       [&] { InsensitivitySettings<double> st; st.step = 1e-300; insensitivity(zv(m), m, st); },
       Kind::invalid_argument, "step"},
      {"design", "no modes", [] { design(ShaperType::ZV, std::vector<Mode<double>>{}); }, Kind::invalid_argument,
       "mode"},
      {"parse_shaper_type", "unknown name", [] { parse_shaper_type("ZX"); }, Kind::invalid_argument, "ZX"},
  };
  check_rows(rows);
}
