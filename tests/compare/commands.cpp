// The comparison's commands: exact peaks against dense sampling, every command
// inside the hub limits by dense sampling of its derivatives (not by
// command_peaks), raised rigid limits never slower than the plain shaped
// profile, and the exact inversion's τ* feasible under the same limits.
// input_bounded_command on random input channels: the input simulated by
// matrix exponentials stays inside the bound and 0.1 % faster breaks it.
#include <catch2/catch.hpp>

#include "flexinv/compare/commands.hpp"
#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/ei.hpp"
#include "support/random.hpp"

#include <cmath>

using namespace flexinv;
using namespace flexinv::compare;

namespace {

struct Sampled {
  double lo = 0, hi = 0, v = 0, a = 0;
};
Sampled sample(const lti::PiecewisePolynomial<double>& u, int n = 200000) {
  Sampled s;
  const double t0 = u.breakpoint(0) - 0.1, t1 = u.breakpoints().back() + 0.1;
  std::vector<double> ts;
  for (int i = 0; i <= n; ++i) ts.push_back(t0 + (t1 - t0) * i / n);
  for (double b : u.breakpoints()) {  // both one-sided values at the (discontinuous) joints
    ts.push_back(b - 1e-12);
    ts.push_back(b);
  }
  for (double t : ts) {
    const double x = u.derivative_value(t, 0)(0);
    s.lo = std::min(s.lo, x);
    s.hi = std::max(s.hi, x);
    s.v = std::max(s.v, std::abs(u.derivative_value(t, 1)(0)));
    s.a = std::max(s.a, std::abs(u.derivative_value(t, 2)(0)));
  }
  return s;
}

HubLimits pv_limits() {
  HubLimits l;
  l.theta_min = -1e-3;
  l.theta_max = 0.084;
  l.theta_dot_max = 1;
  l.theta_ddot_max = 2;
  return l;
}

}  // namespace

TEST_CASE("command_peaks equals dense sampling on random cubic pieces (from above, tightly)") {
  const auto seed = testing::seed();
  CAPTURE(seed);
  testing::Rng rng(seed);
  for (int i = 0; i < testing::count(10); ++i) {
    std::vector<double> br{0};
    std::vector<Eigen::VectorXd> co;
    for (int k = 0; k < 8; ++k) {
      Eigen::VectorXd c(4);
      for (int j = 0; j < 4; ++j) c[j] = testing::uniform(rng, -2, 2);
      co.push_back(c);
      br.push_back(br.back() + testing::uniform(rng, 0.1, 1));
    }
    co.push_back(Eigen::VectorXd::Constant(1, 0.5));
    const auto u = lti::PiecewisePolynomial<double>::from_pieces(br, co);
    const auto p = command_peaks(u);
    const auto s = sample(u);
    CHECK(p.exact);
    CHECK(p.max_input >= s.hi - 1e-12);
    CHECK(p.max_input <= s.hi + 1e-6);
    CHECK(p.min_input <= s.lo + 1e-12);
    CHECK(p.velocity >= s.v - 1e-12);
    CHECK(p.velocity <= s.v + 1e-5);
    CHECK(p.acceleration >= s.a - 1e-12);
  }
}

TEST_CASE("shaped commands respect the limits (sampled) and raising the rigid limits only helps") {
  const HubLimits lim = pv_limits();
  const shaping::Mode<double> m{std::hypot(1.16, 2.99), 1.16 / std::hypot(1.16, 2.99)};
  for (double thf : {0.083, 0.5}) {
    HubLimits l = lim;
    l.theta_max = thf + 1e-3;
    for (const auto& s : {shaping::zv(m), shaping::zvd(m), shaping::mzv(m), shaping::ei_shaper(m, 1).shaper}) {
      CAPTURE(thf, s.size());
      ShapedSettings plain;
      plain.rescale_rigid_limits = false;
      const auto a = shaped_command("x", s, thf, l, plain), b = shaped_command("x", s, thf, l);
      const auto sa = sample(a.u), sb = sample(b.u);
      CHECK(a.limits_respected);
      CHECK(b.limits_respected);
      CHECK(sb.v <= l.theta_dot_max * (1 + 1e-9));
      CHECK(sb.a <= l.theta_ddot_max * (1 + 1e-9));
      CHECK(sb.lo >= -1e-15);
      CHECK(sb.hi <= thf * (1 + 1e-12));
      CHECK(b.duration <= a.duration + 1e-12);
      CHECK(b.u.derivative_value(b.u.breakpoints().back() + 1, 0)(0) == Approx(thf).epsilon(1e-13));
      (void)sa;
    }
  }
  // a short move under a two-impulse ZV: no overlap, the acceleration can be raised to 1/max A
  const auto zv = shaping::zv(m);
  const auto c = shaped_command("zv", zv, 0.083, lim);
  REQUIRE(c.rigid_scale.size() == 2);
  CHECK(c.rigid_scale[1] == Approx(1 / zv.amplitudes[0]).epsilon(1e-3));
}

TEST_CASE("shaped_command refuses a shaper with an amplitude <= 0 or one longer than max_duration") {
  const HubLimits lim = pv_limits();
  // ZV of a pole pair -1.16 +/- 1e-6i (zeta = 1 - 4e-13): K = exp(-zeta pi / sqrt(1 - zeta^2)) underflows
  const auto flat = shaping::zv(shaping::Mode<double>::from_pole(std::complex<double>(-1.16, 1e-6)));
  REQUIRE(flat.min_amplitude() == 0);
  CHECK_THROWS_AS(shaped_command("zv", flat, 0.083, lim), NotApplicable);
  CHECK_THROWS_WITH(shaped_command("zv", flat, 0.083, lim), Catch::Contains("amplitude 0 <= 0"));
  // a lightly damped mode at 0.01 rad/s: its ZV lasts about 314 s
  const auto slow = shaping::zv(shaping::Mode<double>{0.01, 0.05});
  REQUIRE(slow.duration() > 300);
  CHECK_THROWS_AS(shaped_command("zv", slow, 0.083, lim), NotApplicable);
  CHECK_THROWS_WITH(shaped_command("zv", slow, 0.083, lim), Catch::Contains("max_duration = 60"));
  // raised as the message says, it runs: the shaped command ends at rest at theta_f inside the limits
  ShapedSettings st;
  st.max_duration = 400;
  const Command c = shaped_command("zv", slow, 0.083, lim, st);
  CHECK(c.limits_respected);
  const auto sc = sample(c.u);
  CHECK(sc.v <= lim.theta_dot_max * (1 + 1e-9));
  CHECK(sc.a <= lim.theta_ddot_max * (1 + 1e-9));
  CHECK(c.u.derivative_value(c.u.breakpoints().back() + 1, 0)(0) == Approx(0.083).epsilon(1e-13));
  CHECK(c.duration >= slow.duration());
  st.max_duration = 0;
  CHECK_THROWS_AS(shaped_command("zv", slow, 0.083, lim, st), InvalidArgument);
}

TEST_CASE("exact inversion command: minimum time feasible under the same limits, preaction before 0") {
  CVector<double> z(2), p(2);
  z << 9.31, -6.93;
  p << std::complex<double>(-1.16, 2.99), std::complex<double>(-1.16, -2.99);
  const auto g = inversion::ZpkPlant<double>::with_dc_gain(z, p, 0.1 / 0.083);
  ExactInversionInfo info;
  const auto c = exact_inversion_command(g, 0.1, pv_limits(), ExactInversionSettings{}, &info);
  CHECK(c.limits_respected);
  CHECK(info.preaction_start < 0);
  CHECK(info.active_constraint == "acceleration");
  CHECK(c.peaks.acceleration == Approx(2.0).epsilon(1e-4));  // the active constraint at tau*
  const auto s = sample(c.u);
  CHECK(s.v <= 1.0 + 1e-3);  // the Hermite interpolant stays within its error bound of θ_a
  CHECK(c.u.breakpoint(0) == Approx(info.preaction_start));
}

#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/traj/rest_to_rest.hpp"

#include <limits>

TEST_CASE("input_bounded_command: the fastest time scale whose input stays inside the bound, by simulation") {
  const auto sd = flexinv::testing::seed();
  CAPTURE(sd);
  flexinv::testing::Rng rng(sd);
  const int n = flexinv::testing::count(6);
  for (int k = 0; k < n; ++k) {
    CAPTURE(k);
    // a random stable input channel r -> u of relative degree 1 with u(∞) = 0 (a zero at s = 0, as
    // W_ru of a loop around a rigid-body plant): a lightly damped pair, a real pole, two zeros
    const double w = flexinv::testing::uniform(rng, 2, 20), z = flexinv::testing::uniform(rng, 0.02, 0.3);
    const double pr = -flexinv::testing::uniform(rng, 0.5, 5), zr = -flexinv::testing::uniform(rng, 0.2, 8);
    CVector<double> zeros(2), poles(3);
    zeros << std::complex<double>(0, 0), std::complex<double>(zr, 0);
    poles << std::complex<double>(-z * w, w * std::sqrt(1 - z * z)), std::complex<double>(-z * w, -w * std::sqrt(1 - z * z)),
        std::complex<double>(pr, 0);
    const inversion::ZpkPlant<double> gu{zeros, poles, flexinv::testing::uniform(rng, 0.5, 3) * w * w};
    const ModalPlant mu(gu);
    HubLimits shape;
    shape.theta_min = -1e300;
    shape.theta_max = 1e300;
    shape.theta_dot_max = 1;
    shape.theta_ddot_max = flexinv::testing::uniform(rng, 2, 20);
    const double rf = flexinv::testing::uniform(rng, 0.3, 2);
    // the independent path: the channel's companion realization by matrix exponentials
    lti::ForcedResponder<double> fr(lti::to_state_space(lti::TransferFunction<double>::from_zpk(zeros, poles, gu.gain)));
    auto sim_peak = [&](const lti::PiecewisePolynomial<double>& r) {
      const double t0 = r.breakpoint(0), t1 = r.breakpoint(r.pieces() - 1) + 8 / std::min(z * w, -pr);
      const VectorXd ts = VectorXd::LinSpaced(Eigen::Index((t1 - t0) / 2e-4) + 1, t0, t1);
      return fr(r, VectorXd::Zero(3), t0, ts).y.row(0).cwiseAbs().maxCoeff();
    };
    InputBound b;
    b.to_input = &mu;
    b.step = 1e-3;
    b.tail = 8 / std::min(z * w, -pr);
    b.min_duration = 1e-2;
    // a bound that is active: half the peak of the reference at its shape's own speed
    const auto r1 = traj::rest_to_rest(rf, traj::RestToRestLimits<double>{1.0, shape.theta_ddot_max,
                                                                         std::numeric_limits<double>::infinity()});
    b.bound = 0.5 * sim_peak(r1.position);
    const auto zv = shaping::zv(shaping::Mode<double>{w, z});
    for (const shaping::ImpulseSequence<double>* sh : {static_cast<const shaping::ImpulseSequence<double>*>(nullptr), &zv}) {
      CAPTURE(sh != nullptr);
      const Command c = input_bounded_command("c", sh, rf, shape, b);
      REQUIRE(c.rigid_scale.size() == 1);
      const double sigma = c.rigid_scale[0];
      if (!sh) CHECK(sigma < 1);  // the bound (half its own peak at sigma = 1) made it slower than its shape
      CHECK(c.limits_respected);
      const double p = sim_peak(c.u);
      CHECK(p <= b.bound * (1 + 1e-5));
      CHECK(std::abs(p - c.input_peak) <= 1e-5 * b.bound);
      // 0.1 % faster breaks the bound: the time scale is the fastest (to the sampling's resolution)
      const auto faster = traj::rest_to_rest(rf, traj::RestToRestLimits<double>{1.001 * sigma, shape.theta_ddot_max * 1.001 * 1.001 * sigma * sigma,
                                                                              std::numeric_limits<double>::infinity()});
      CHECK(sim_peak(sh ? shaping::apply(*sh, faster.position) : faster.position) > b.bound);
    }
  }
}

TEST_CASE("input_bounded_command: no move slower than max_duration is considered, a longer one or shaper is refused") {
  // the channel of the case above with fixed numbers: a lightly damped pair at 5 rad/s, a real pole at -1,
  // zeros at 0 and -2 (u(∞) = 0), so a slower move always lowers |u|
  const double w = 5, z = 0.1;
  CVector<double> zeros(2), poles(3);
  zeros << std::complex<double>(0, 0), std::complex<double>(-2, 0);
  poles << std::complex<double>(-z * w, w * std::sqrt(1 - z * z)), std::complex<double>(-z * w, -w * std::sqrt(1 - z * z)),
      std::complex<double>(-1, 0);
  const ModalPlant mu(inversion::ZpkPlant<double>{zeros, poles, 2 * w * w});
  HubLimits shape;
  shape.theta_min = -1e300;
  shape.theta_max = 1e300;
  shape.theta_dot_max = 1;
  shape.theta_ddot_max = 10;
  const double rf = 1;
  const double t1 = traj::rest_to_rest(rf, traj::RestToRestLimits<double>{1.0, 10.0, std::numeric_limits<double>::infinity()}).duration;
  InputBound b;
  b.to_input = &mu;
  b.tail = 8 / (z * w);
  b.max_duration = 1e3;
  b.bound = 0.01 * input_peak(b, traj::rest_to_rest(rf, traj::RestToRestLimits<double>{1.0, 10.0, std::numeric_limits<double>::infinity()}).position).value;
  // the fastest move for a bound 100 times below the shape's own peak: several halvings below sigma = 1
  const Command c = input_bounded_command("c", nullptr, rf, shape, b);
  const double sigma = c.rigid_scale.at(0), dstar = t1 / sigma;
  CAPTURE(sigma, dstar);
  REQUIRE(sigma < 0.1);
  CHECK(c.limits_respected);
  CHECK(c.duration == Approx(dstar).epsilon(1e-12));  // unshaped: the command is the rigid move
  // a cap above that duration does not bind: the same time scale
  b.max_duration = 2 * dstar;
  CHECK(input_bounded_command("c", nullptr, rf, shape, b).rigid_scale.at(0) == Approx(sigma).epsilon(1e-8));
  // a cap below it: refused, naming the setting that would change the outcome
  b.max_duration = dstar / 2;
  try {
    (void)input_bounded_command("c", nullptr, rf, shape, b);
    FAIL("accepted a bound that needs a move longer than max_duration");
  } catch (const NotApplicable& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(what.find("max_duration = " + detail::message(dstar / 2)) != std::string::npos);
    CHECK(what.find("closed_loop.max_duration") != std::string::npos);
  }
  // raising the cap as the message says gives the answer back
  b.max_duration = 1.5 * dstar;
  CHECK(input_bounded_command("c", nullptr, rf, shape, b).rigid_scale.at(0) == Approx(sigma).epsilon(1e-8));
  // a shaper for a 1e-3 rad/s mode lasts about 3142 s: refused before any sampling
  b.max_duration = 60;
  const auto slow = shaping::zv(shaping::Mode<double>{1e-3, 0.1});
  REQUIRE(slow.duration() > 3000);
  CHECK_THROWS_AS(input_bounded_command("zv", &slow, rf, shape, b), NotApplicable);
  CHECK_THROWS_WITH(input_bounded_command("zv", &slow, rf, shape, b), Catch::Contains("lasts") && Catch::Contains("max_duration = 60"));
  // a cap not above min_duration is a bad argument
  b.max_duration = b.min_duration;
  CHECK_THROWS_AS(input_bounded_command("c", nullptr, rf, shape, b), InvalidArgument);
}
