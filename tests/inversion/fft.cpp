// Method 2 of De Luca, Panzieri & Ulivi (section 3.2): iterative periodic
// inversion by FFT. Checked by planted periodic solutions, and end to end by
// feeding δ_d, θ_d, τ_d to the CVODE simulation of the nonlinear model from
// the computed initial state, without feedback.

// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's triangular
// kernels (EigenSolver in single_link.hpp): silence it for the headers only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/model/single_link.hpp"
#include "flexinv/traj/transition.hpp"
#pragma GCC diagnostic pop

#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "inversion/manipulator_models.hpp"
#include "inversion/progress_checks.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

TipPath seed_path(double T, double y1 = 45 * deg, double y2 = 90 * deg) {
  const test::Poly7 p1{0.0, y1, T}, p2{0.0, y2, T};
  return [=](double t) {
    TipSample s;
    s.y = (VectorXd(2) << p1(t, 0), p2(t, 0)).finished();
    s.y_dot = (VectorXd(2) << p1(t, 1), p2(t, 1)).finished();
    s.y_ddot = (VectorXd(2) << p1(t, 2), p2(t, 2)).finished();
    return s;
  };
}

}  // namespace

TEST_CASE("periodic signal differentiates a trigonometric polynomial exactly, on and off the grid") {
  const Window w{-0.5, 2.5, 64};
  const double w0 = 2 * std::numbers::pi / w.period();
  MatrixXd s(1, w.samples);
  for (int j = 0; j < w.samples; ++j) s(0, j) = 0.3 + std::sin(3 * w0 * w.time(j)) - 0.2 * std::cos(7 * w0 * w.time(j));
  const PeriodicSignal sig(w, s);
  for (double t : {-0.41, 0.0, 1.234, 2.49}) {
    const DeformationSample d = sig.sample(t);
    const double a = 3 * w0, b = 7 * w0;
    CHECK(d.delta[0] == Approx(0.3 + std::sin(a * t) - 0.2 * std::cos(b * t)).margin(1e-13));
    CHECK(d.delta_dot[0] == Approx(a * std::cos(a * t) + 0.2 * b * std::sin(b * t)).margin(1e-11));
    CHECK(d.delta_ddot[0] == Approx(-a * a * std::sin(a * t) + 0.2 * b * b * std::cos(b * t)).margin(1e-9));
    CHECK(sig.value(t, 1)[0] == Approx(d.delta_dot[0]).margin(1e-11));
  }
  CHECK(sig.grid_derivative(1)(0, 5) == Approx(3 * w0 * std::cos(3 * w0 * w.time(5)) +
                                               0.2 * 7 * w0 * std::sin(7 * w0 * w.time(5))).margin(1e-10));
}

TEST_CASE("the periodic solve recovers a planted periodic solution") {
  LinearDeformation lin;
  lin.mass = (MatrixXd(2, 2) << -0.3, 0.4, 0.1, -0.8).finished();
  lin.damping = (MatrixXd(2, 2) << 0.2, 0, 0, 0.5).finished();
  lin.stiffness = (MatrixXd(2, 2) << 900, 10, 10, 8000).finished();
  const Window w{-0.5, 2.5, 256};
  const double w0 = 2 * std::numbers::pi / w.period();
  MatrixXd x(2, w.samples), f(2, w.samples);
  for (int j = 0; j < w.samples; ++j) {
    const double t = w.time(j);
    VectorXd v(2), vd(2), vdd(2);
    v[0] = std::sin(2 * w0 * t);
    v[1] = std::cos(5 * w0 * t);
    vd[0] = 2 * w0 * std::cos(2 * w0 * t);
    vd[1] = -5 * w0 * std::sin(5 * w0 * t);
    vdd[0] = -4 * w0 * w0 * std::sin(2 * w0 * t);
    vdd[1] = -25 * w0 * w0 * std::cos(5 * w0 * t);
    const VectorXd fj = lin.mass * vdd + lin.damping * vd + lin.stiffness * v;
    for (int i = 0; i < 2; ++i) {
      x(i, j) = v[i];
      f(i, j) = fj[i];
    }
  }
  const PeriodicSignal sol = solve_periodic(lin, w, f);
  CHECK((sol.samples() - x).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("FFT inversion: open-loop CVODE from the computed state reproduces the tip path to 1e-6 rad") {
  for (double coupling : {0.0, 0.15}) {
    CAPTURE(coupling);
    test::TwoLinkFlexibleForearm m(1.0, coupling);
    DeformationDynamics dyn(m);
    const double T = 2.0, delta = 0.5;
    const TipPath path = seed_path(T);
    const FftResult r = invert_fft(dyn, path, -delta, T + delta);
    CAPTURE(r.message, r.iterations, r.final_residual, r.wrap_error);
    REQUIRE(r.status == DeformationStatus::converged);
    CHECK(r.iterations < 30);
    CHECK(r.final_residual < 1e-8);
    CHECK(r.window_ok);
    // The history of steps is what the stopping test used.
    CHECK(r.residual_history.size() == static_cast<std::size_t>(r.iterations));
    CHECK(r.residual_history.back() <= 1e-12);

    const PeriodicSignal d = r.delta;
    NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
    // Preaction before 0 and discharge after T, bounded, and ≈ rest at the ends.
    double pre = 0, post = 0, peak = 0;
    for (double t = -delta; t < T + delta; t += 0.01) {
      const double v = d.sample(t).delta.lpNorm<Eigen::Infinity>();
      peak = std::max(peak, v);
      if (t < 0) pre = std::max(pre, v);
      if (t > T) post = std::max(post, v);
    }
    CAPTURE(pre, post, peak);
    CHECK(pre > 1e-5 * peak);
    CHECK(post > 1e-5 * peak);
    CHECK(peak < 0.05);
    CHECK(d.sample(-delta).delta.lpNorm<Eigen::Infinity>() < 1e-6 * peak);
    // The continuous-time residual between grid points is small too.
    double e_off = 0;
    for (double t = -delta + 1e-4; t < T + delta; t += 0.0137)
      e_off = std::max(e_off, nom.residual(t).lpNorm<Eigen::Infinity>());
    CHECK(e_off < 1e-6);
    // Independent path: CVODE on the nonlinear model, torque only.
    const double err = test::open_loop_tip_error(m, nom, -delta, T + delta, 201);
    CAPTURE(err);
    CHECK(err < 1e-6);
    // Without the preload (rest at t = 0, τ_d from 0 on) the tip path is lost.
    const NominalTrajectory rest(dyn, path, [d](double t) {
      return t <= 0 ? DeformationSample{VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Zero(2)} : d.sample(t);
    });
    const double err_rest = test::open_loop_tip_error(m, rest, 0.0, T + delta, 201);
    CAPTURE(err_rest);
    CHECK(err_rest > 100 * err);
    WARN("fft: iterations " << r.iterations << " residual " << r.final_residual << " wrap " << r.wrap_relative
                            << " open-loop tip error " << err << " without preload " << err_rest);
  }
}

TEST_CASE("FFT inversion reports divergence on a path that leaves the model's validity") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  FftSettings s;
  s.samples = 1024;
  // 90°/180° in 0.15 s: deformations far beyond the small-deformation model.
  const FftResult r = invert_fft(dyn, seed_path(0.15, 90 * deg, 180 * deg), -0.5, 0.65, s);
  CAPTURE(r.message, r.iterations);
  CHECK(r.status == DeformationStatus::diverged);
  CHECK_THAT(r.message, Catch::Contains("max_tip_deflection") || Catch::Contains("grew beyond"));
  // An iteration cap that is too small is reported as such.
  FftSettings capped;
  capped.max_iterations = 2;
  const FftResult c = invert_fft(dyn, seed_path(2.0), -0.5, 2.5, capped);
  CHECK(c.status == DeformationStatus::max_iterations);
  CHECK(c.iterations == 2);
}

TEST_CASE("FFT inversion flags a window too short to preload") {
  test::TwoLinkFlexibleForearm m;
  DeformationDynamics dyn(m);
  const FftResult r = invert_fft(dyn, seed_path(2.0), -0.02, 2.02);
  CAPTURE(r.wrap_relative);
  CHECK_FALSE(r.window_ok);
  CHECK(r.wrap_relative > FftSettings{}.wrap_tolerance);
  FftSettings bad;
  bad.samples = 15;
  CHECK_THROWS_AS(invert_fft(dyn, seed_path(2.0), -0.5, 2.5, bad), InvalidArgument);
  CHECK_THROWS_AS(invert_fft(dyn, seed_path(2.0), 2.5, -0.5), InvalidArgument);
}

// ---------------------------------------------------------------------------
// Linear cross-check: the single flexible link of Piazzi & Visioli (hub
// position θ in, tip y = h θ + Φ(h) q out) written as a FlexibleModel; the FFT
// method's θ_d = (y_d − Φ(h) δ_d)/h (eq. (7)) against the closed-form exact
// stable inversion of inversion/analytic.hpp on the same plant and path.

namespace {

class LinearLink : public model::FlexibleModel {
 public:
  explicit LinearLink(const model::SingleLink& l) : n_(static_cast<int>(l.mass_matrix().rows())) {
    const MatrixXd& mm = l.mass_matrix();
    const VectorXd& m = l.coupling();
    b_ = MatrixXd::Zero(n_ + 1, n_ + 1);
    b_(0, 0) = m.dot(mm.ldlt().solve(m)) + 1.0;  // any hub inertia keeping B > 0
    b_.block(1, 0, n_, 1) = m;
    b_.block(0, 1, 1, n_) = m.transpose();
    b_.block(1, 1, n_, n_) = mm;
    k_ = MatrixXd::Zero(n_ + 1, n_ + 1);
    k_.block(1, 1, n_, n_) = l.stiffness_matrix();
    d_ = MatrixXd::Zero(n_ + 1, n_ + 1);
    d_.block(1, 1, n_, n_) = l.damping_coefficients().asDiagonal();
    phi_ = MatrixXd::Zero(1, n_ + 1);
    phi_(0, 0) = l.parameters().length;
    phi_.block(0, 1, 1, n_) = l.tip_shape().transpose();
  }
  int joints() const override { return 1; }
  int deformations() const override { return n_; }
  MatrixXd inertia(const VectorXd&) const override { return b_; }
  VectorXd bias(const VectorXd&, const VectorXd&) const override { return VectorXd::Zero(n_ + 1); }
  MatrixXd stiffness() const override { return k_; }
  MatrixXd damping() const override { return d_; }
  MatrixXd input_map() const override {
    MatrixXd g = MatrixXd::Zero(n_ + 1, 1);
    g(0, 0) = 1;
    return g;
  }
  MatrixXd output_map() const override { return phi_; }

 private:
  int n_;
  MatrixXd b_, k_, d_, phi_;
};

}  // namespace

TEST_CASE("FFT inversion of a linear single link agrees with the analytic inversion, better with window and samples") {
  model::SingleLinkParameters p;
  p.length = 1.0;
  p.linear_density = 1.0;
  p.flexural_rigidity = 10.0;
  p.payload_mass = 0.2;
  p.modes = 2;
  const model::SingleLink link(p);
  const LinearLink lin_model(link);
  DeformationDynamics dyn(lin_model);
  const double tau = 1.0, y1 = 1.0;
  const traj::TransitionPolynomial<double> yp(3, y1, tau);
  const TipPath path = [yp](double t) {
    return TipSample{VectorXd::Constant(1, yp.derivative(t, 0)), VectorXd::Constant(1, yp.derivative(t, 1)),
                     VectorXd::Constant(1, yp.derivative(t, 2))};
  };
  const inversion::ZpkPlant<double> plant{link.zeros(), link.poles(), link.feedthrough()};
  const inversion::ExactInversion<double> exact(plant, 3, y1, tau);
  const double decay = dyn.linearize(VectorXd::Zero(1)).min_decay;
  CAPTURE(decay);
  auto error = [&](double delta, int samples, double* wrap) {
    FftSettings s;
    s.samples = samples;
    const FftResult r = invert_fft(dyn, path, -delta, tau + delta, s);
    REQUIRE(r.status == DeformationStatus::converged);
    double err = 0;
    for (int j = 0; j < samples; ++j) {
      const double t = r.delta.window().time(j);
      const double theta = dyn.joint_angles(path(t).y, r.delta.grid_sample(j).delta)[0];
      err = std::max(err, std::abs(theta - exact(t)));
    }
    if (wrap) *wrap = r.wrap_error;
    WARN("linear link: delta " << delta << " samples " << samples << " max |theta_fft - theta_exact| " << err
                               << " wrap " << r.wrap_error);
    return err;
  };
  // More samples on a long window: aliasing error falls like N^-3.
  const double e256 = error(1.0, 256, nullptr), e1024 = error(1.0, 1024, nullptr), e4096 = error(1.0, 4096, nullptr);
  CHECK(e1024 < e256 / 16);
  CHECK(e4096 < e1024 / 16);
  CHECK(e4096 < 1e-9);
  // Longer windows at many samples: the wrap-around error falls like e^{-decay Δ}.
  double w1 = 0, w2 = 0;
  const double s1 = error(0.1, 4096, &w1), s2 = error(0.3, 4096, &w2);
  CHECK(s1 > s2);
  CHECK(s2 > e4096);
  CHECK(w1 > w2);
  // The reported wrap error is a fair estimate of what the window costs.
  CHECK(w1 > s1 / 3);
  CHECK(w1 < 3 * s1);
  CHECK(w2 > s2 / 3);
  CHECK(w2 < 3 * s2);
}

// ---------------------------------------------------------------------------
// N-link arms from beams (model::Manipulator): 3 and 4 links, rigid and
// flexible links mixed, 1–3 modes per flexible link; the four-link arm's
// zeros are lightly damped (Re z/|z| < 0.02).

TEST_CASE("FFT inversion on 3- and 4-link arms: open-loop CVODE reproduces the tip path to 1e-8 rad") {
  for (const test::ArmCase& c : test::arm_cases()) {
    CAPTURE(c.name);
    const model::Manipulator arm(c.parameters);
    const DeformationDynamics dyn(arm);
    const double delta = 0.5;
    const TipPath path = test::poly7_path(VectorXd::Zero(arm.joints()), c.y1, c.T);
    const FftResult r = invert_fft(dyn, path, -delta, c.T + delta);
    CAPTURE(r.message, r.iterations, r.final_residual, r.wrap_relative, r.window.message);
    REQUIRE(r.status == DeformationStatus::converged);
    // The N = 2048 grid's aliasing floor of e is 1.6e-8 (three-link) / 1.9e-8 (four-link) N·m.
    CHECK(r.final_residual < 5e-8);
    const PeriodicSignal d = r.delta;
    const NominalTrajectory nom(dyn, path, [d](double t) { return d.sample(t); });
    const double err = test::open_loop_tip_error(arm, nom, -delta, c.T + delta);
    CAPTURE(err);
    CHECK(err < 1e-8);
    WARN("fft " << c.name << ": iterations " << r.iterations << " residual " << r.final_residual
                << " N m, open-loop tip error " << err << " rad, wrap " << r.wrap_relative << ", slowest zero "
                << describe_zero(r.linearization.slowest_zero) << ", " << r.wall_time_s << " s");
  }
}

TEST_CASE("the window check names the slowest zero and says whether a longer window helps") {
  const std::vector<test::ArmCase> cases = test::arm_cases();
  SECTION("a lightly damped zero pair: no practical window, the message names the zero") {
    const model::Manipulator arm(cases[1].parameters);
    const DeformationDynamics dyn(arm);
    const TipPath path = test::poly7_path(VectorXd::Zero(4), cases[1].y1, 2.0);
    FftSettings s;
    s.samples = 1024;
    const FftResult r = invert_fft(dyn, path, -0.5, 2.5, s);
    REQUIRE(r.status == DeformationStatus::converged);
    const std::complex<double> z = r.linearization.slowest_zero;
    CAPTURE(r.window.message, describe_zero(z));
    CHECK(std::abs(z.real()) / std::abs(z) < 0.02);
    CHECK_FALSE(r.window_ok);
    CHECK_FALSE(r.window.longer_delta_helps);
    CHECK_THAT(r.window.message, Catch::Contains("too close to the imaginary axis"));
    CHECK_THAT(r.window.message, Catch::Contains(describe_zero(z)));
  }
  SECTION("a window merely too short: Δ from the slowest |Re z| is enough") {
    test::TwoLinkFlexibleForearm m;
    const DeformationDynamics dyn(m);
    const FftResult r = invert_fft(dyn, seed_path(2.0), -0.02, 2.02);
    CAPTURE(r.window.message);
    CHECK_FALSE(r.window_ok);
    CHECK(r.window.longer_delta_helps);
    CHECK_THAT(r.window.message, Catch::Contains("lengthen the window"));
    // The advised Δ does pass the check.
    const double side = r.window.required_side;
    const FftResult longer = invert_fft(dyn, seed_path(2.0), -side, 2.0 + side);
    CAPTURE(side, longer.wrap_relative);
    CHECK(longer.window_ok);
  }
  SECTION("a zero pair on the imaginary axis: the FFT stop names it, not Assumption 1") {
    model::ManipulatorParameters p = cases[0].parameters;
    for (model::LinkParameters& l : p.links)
      if (l.flexible) l.damping_ratio.setZero();
    const model::Manipulator arm(p);
    const DeformationDynamics dyn(arm);
    const FftResult r = invert_fft(dyn, test::poly7_path(VectorXd::Zero(3), cases[0].y1, 2.0), -0.5, 2.5);
    CAPTURE(r.message);
    CHECK(r.status == DeformationStatus::diverged);
    CHECK_THAT(r.message, Catch::Contains("lightly damped zero pair"));
    CHECK_THAT(r.message, !Catch::Contains("Assumption 1"));
    // The same arm with its damping (ζ = 0.02) converges: the hint "raise the damping" changes the outcome.
    const model::Manipulator damped(cases[0].parameters);
    const DeformationDynamics dyn_damped(damped);
    const FftResult ok = invert_fft(dyn_damped, test::poly7_path(VectorXd::Zero(3), cases[0].y1, 2.0), -0.5, 2.5);
    CHECK(ok.status == DeformationStatus::converged);
  }
}

TEST_CASE("the periodic operator: planted solutions of random 4-channel systems, and resonances on the grid refused") {
  const Window w{-0.5, 2.5, 128};
  const double w0 = 2 * std::numbers::pi / w.period();
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int c = 0; c < 5; ++c) {
    LinearDeformation lin;
    // a zero diagonal in the mass forces row exchanges at high frequency
    lin.mass = MatrixXd::NullaryExpr(4, 4, [&] { return u(rng); });
    lin.mass.diagonal().setZero();
    lin.damping = MatrixXd::NullaryExpr(4, 4, [&] { return 0.3 * u(rng); });
    lin.stiffness = MatrixXd::NullaryExpr(4, 4, [&] { return 50.0 * u(rng); });
    lin.stiffness.diagonal().array() += 400.0;
    MatrixXd x(4, w.samples), f(4, w.samples);
    for (int j = 0; j < w.samples; ++j) {
      const double t = w.time(j);
      VectorXd v(4), vd(4), vdd(4);
      for (int i = 0; i < 4; ++i) {
        const double k = 1 + 7 * i + c, ph = 0.3 * i;
        v[i] = std::sin(k * w0 * t + ph);
        vd[i] = k * w0 * std::cos(k * w0 * t + ph);
        vdd[i] = -k * k * w0 * w0 * std::sin(k * w0 * t + ph);
      }
      x.col(j) = v;
      f.col(j) = lin.mass * vdd + lin.damping * vd + lin.stiffness * v;
    }
    const PeriodicSignal sol = solve_periodic(lin, w, f);
    CAPTURE(c);
    CHECK((sol.samples() - x).cwiseAbs().maxCoeff() < 1e-11);
  }
  // an undamped mode exactly at the grid frequency 5 ω_1: H(5 ω_1) = 0
  LinearDeformation res;
  res.mass = MatrixXd::Identity(2, 2);
  res.damping = MatrixXd::Zero(2, 2);
  res.stiffness = (MatrixXd(2, 2) << 25 * w0 * w0, 0, 0, 3000).finished();
  CHECK_THROWS_AS(PeriodicOperator(res, w), NotApplicable);
  CHECK_THROWS_WITH(PeriodicOperator(res, w), Catch::Contains("singular at ω"));
  // nearly singular (H(5 ω_1)₀₀ ≈ 1e-13, reciprocal condition ≈ 4e-17) is refused too;
  // half a grid step off resonance is not
  res.stiffness(0, 0) = 25 * w0 * w0 * (1 + 1e-15);
  CHECK_THROWS_AS(PeriodicOperator(res, w), NotApplicable);
  res.stiffness(0, 0) = 25.5 * w0 * w0;
  CHECK_NOTHROW(PeriodicOperator(res, w));
}

TEST_CASE("one spectral step X − H⁻¹R lands on a planted periodic solution (2 and 3 channels)") {
  // PeriodicOperator::correct(x, r) must be the periodic x̄ with
  // L x̄ = L x − r, L = B̄ d²/dt² + D̄ d/dt + K̄. Planted: x and x̄ are random
  // trigonometric polynomials with analytic derivatives, r = L x − L x̄ is
  // formed from those in the time domain (no FFT), and the step must return
  // x̄ and its derivatives on the grid. Two channels run the fixed-size 2 × 2
  // set-up, three the dynamic one.
  const Window w{-0.5, 2.5, 256};
  const double w0 = 2 * std::numbers::pi / w.period();
  std::mt19937_64 rng(6102026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> harmonic(0, 40);
  for (int c = 0; c < 6; ++c) {
    const int ne = 2 + c % 2;
    LinearDeformation lin;
    lin.mass = MatrixXd::NullaryExpr(ne, ne, [&] { return 0.2 * u(rng); });
    lin.mass.diagonal().array() += 1.0;
    lin.damping = MatrixXd::NullaryExpr(ne, ne, [&] { return 0.5 * u(rng); });
    lin.stiffness = MatrixXd::NullaryExpr(ne, ne, [&] { return 80.0 * u(rng); });
    lin.stiffness.diagonal().array() += 900.0;
    // three harmonics per channel for each signal, random amplitude and phase
    struct Term {
      int k;
      double a, ph;
    };
    auto draw = [&] {
      std::vector<std::vector<Term>> terms(static_cast<std::size_t>(ne));
      for (auto& ch : terms)
        for (int m = 0; m < 3; ++m) ch.push_back({harmonic(rng), 0.01 * u(rng), 3.0 * u(rng)});
      return terms;
    };
    const auto tx = draw(), tbar = draw();
    auto eval = [&](const std::vector<std::vector<Term>>& terms, double t, int order) {
      VectorXd v = VectorXd::Zero(ne);
      for (int i = 0; i < ne; ++i)
        for (const Term& term : terms[static_cast<std::size_t>(i)]) {
          const double om = term.k * w0, arg = om * t + term.ph;
          v[i] += term.a * (order == 0 ? std::cos(arg) : order == 1 ? -om * std::sin(arg) : -om * om * std::cos(arg));
        }
      return v;
    };
    MatrixXd x(ne, w.samples), r(ne, w.samples), xbar[3] = {MatrixXd(ne, w.samples), MatrixXd(ne, w.samples),
                                                            MatrixXd(ne, w.samples)};
    for (int j = 0; j < w.samples; ++j) {
      const double t = w.time(j);
      x.col(j) = eval(tx, t, 0);
      for (int o = 0; o < 3; ++o) xbar[o].col(j) = eval(tbar, t, o);
      r.col(j) = lin.mass * (eval(tx, t, 2) - xbar[2].col(j)) + lin.damping * (eval(tx, t, 1) - xbar[1].col(j)) +
                 lin.stiffness * (x.col(j) - xbar[0].col(j));
    }
    const PeriodicOperator op(lin, w);
    const PeriodicSignal got = op.correct(PeriodicSignal(w, x), r);
    CAPTURE(c, ne);
    const double scale = xbar[0].cwiseAbs().maxCoeff();
    CHECK((got.samples() - xbar[0]).cwiseAbs().maxCoeff() < 1e-12 * std::max(1.0, scale) + 1e-14);
    CHECK((got.grid_derivative(1) - xbar[1]).cwiseAbs().maxCoeff() < 1e-10 * (40 * w0) * 0.03 + 1e-13);
    CHECK((got.grid_derivative(2) - xbar[2]).cwiseAbs().maxCoeff() < 1e-10 * (40 * w0) * (40 * w0) * 0.03 + 1e-12);
    // the same as solving the full right-hand side L x − r
    MatrixXd rhs(ne, w.samples);
    for (int j = 0; j < w.samples; ++j)
      rhs.col(j) = lin.mass * eval(tx, w.time(j), 2) + lin.damping * eval(tx, w.time(j), 1) +
                   lin.stiffness * x.col(j) - r.col(j);
    CHECK((op.solve(rhs).samples() - got.samples()).cwiseAbs().maxCoeff() < 1e-14);
  }
  LinearDeformation l2;
  l2.mass = MatrixXd::Identity(2, 2);
  l2.damping = MatrixXd::Identity(2, 2);
  l2.stiffness = 400 * MatrixXd::Identity(2, 2);
  const PeriodicOperator op2(l2, w);
  CHECK_THROWS_WITH(op2.correct(PeriodicSignal(w, MatrixXd::Zero(2, w.samples)), MatrixXd::Zero(3, w.samples)),
                    Catch::Contains("residual.rows()"));
}

TEST_CASE("FFT progress callback: one call per iteration with the step, results unchanged") {
  test::TwoLinkFlexibleForearm m(1.0, 0.0);
  DeformationDynamics dyn(m);
  const TipPath path = seed_path(2.0);
  const FftResult plain = invert_fft(dyn, path, -0.5, 2.5);
  FftSettings s;
  std::vector<Progress> seen;
  s.progress = [&](const Progress& p) { seen.push_back(p); };
  const FftResult r = invert_fft(dyn, path, -0.5, 2.5, s);
  REQUIRE(r.status == DeformationStatus::converged);
  CHECK(r.iterations == plain.iterations);
  CHECK(r.residual_history == plain.residual_history);
  CHECK(r.final_residual == plain.final_residual);
  CHECK((r.delta.samples() - plain.delta.samples()).lpNorm<Eigen::Infinity>() == 0.0);
  REQUIRE(seen.size() == static_cast<std::size_t>(r.iterations));
  test::check_progress_calls(seen, "fft", s.max_iterations, r.residual_history);
  CHECK(seen.back().elapsed_s <= r.wall_time_s);
}
