// The comparison's commands: rigid, shaped (limits raised as far as allowed),
// and Piazzi & Visioli's minimum-time exact inversion.

#include "flexinv/compare/commands.hpp"

#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/traj/rest_to_rest.hpp"
#include "flexinv/traj/scurve.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flexinv::compare {

namespace {

/// Max and min of the polynomial c (ascending) on [0, h], exact for degree ≤ 2
/// of c' (stationary points by the quadratic formula), sampled otherwise.
void poly_range(const VectorXd& c, double h, double& lo, double& hi, bool& exact) {
  auto val = [&](double t) {
    double v = 0;
    for (Eigen::Index j = c.size() - 1; j >= 0; --j) v = v * t + c[j];
    return v;
  };
  auto take = [&](double t) {
    const double v = val(t);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  };
  take(0);
  if (!(h > 0)) return;
  take(h);
  const Eigen::Index deg = c.size() - 1;
  if (deg <= 1) return;
  if (deg == 2) {
    if (c[2] != 0) {
      const double t = -c[1] / (2 * c[2]);
      if (t > 0 && t < h) take(t);
    }
    return;
  }
  if (deg == 3) {  // c' = c1 + 2 c2 t + 3 c3 t²
    const double A = 3 * c[3], B = 2 * c[2], Cc = c[1];
    if (A == 0) {
      if (B != 0) {
        const double t = -Cc / B;
        if (t > 0 && t < h) take(t);
      }
      return;
    }
    const double disc = B * B - 4 * A * Cc;
    if (disc < 0) return;
    const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
    for (double t : {q / A, q != 0 ? Cc / q : -1.0})
      if (t > 0 && t < h) take(t);
    return;
  }
  exact = false;
  for (int i = 1; i < 256; ++i) take(h * i / 256.0);
}

}  // namespace

CommandPeaks command_peaks(const lti::PiecewisePolynomial<double>& u) {
  CommandPeaks p;
  double lo = 0, hi = 0;  // the command is 0 before its first breakpoint
  double vlo = 0, vhi = 0, alo = 0, ahi = 0, jlo = 0, jhi = 0;
  for (Eigen::Index k = 0; k < u.pieces(); ++k) {
    const bool last = k + 1 == u.pieces();
    const double h = last ? 0.0 : u.breakpoint(k + 1) - u.breakpoint(k);
    VectorXd c = u.coefficients(k).col(0);
    poly_range(c, h, lo, hi, p.exact);
    // derivatives: ascending coefficients of c', c'', c'''
    for (int d = 1; d <= 3; ++d) {
      VectorXd dc = VectorXd::Zero(std::max<Eigen::Index>(1, c.size() - 1));
      for (Eigen::Index j = 1; j < c.size(); ++j) dc[j - 1] = double(j) * c[j];
      c = dc;
      double& a = d == 1 ? vlo : d == 2 ? alo : jlo;
      double& b = d == 1 ? vhi : d == 2 ? ahi : jhi;
      poly_range(c, h, a, b, p.exact);
    }
  }
  p.max_input = hi;
  p.min_input = lo;
  p.velocity = std::max(-vlo, vhi);
  p.acceleration = std::max(-alo, ahi);
  p.jerk = std::max(-jlo, jhi);
  return p;
}

bool within_limits(const CommandPeaks& p, const HubLimits& lim, double tol) {
  auto le = [&](double v, double l) { return v <= l + tol * std::abs(l); };
  return le(p.max_input, lim.theta_max) && le(-p.min_input, -lim.theta_min) &&
         le(p.velocity, lim.theta_dot_max) && le(p.acceleration, lim.theta_ddot_max) &&
         (!lim.has_jerk() || le(p.jerk, lim.theta_dddot_max));
}

namespace {

traj::RestToRestLimits<double> rigid_limits(const HubLimits& lim, const std::vector<double>& s) {
  traj::RestToRestLimits<double> r;
  r.velocity = lim.theta_dot_max * s[0];
  r.acceleration = lim.theta_ddot_max * s[1];
  r.jerk = lim.has_jerk() ? lim.theta_dddot_max * s[2] : std::numeric_limits<double>::infinity();
  return r;
}

}  // namespace

Command rigid_command(double theta_f, const HubLimits& lim) {
  const auto r = traj::rest_to_rest(theta_f, rigid_limits(lim, {1, 1, 1}));
  Command c;
  c.name = "unshaped";
  c.u = r.position;
  c.peaks = command_peaks(c.u);
  c.limits_respected = within_limits(c.peaks, lim);
  c.duration = r.duration;
  c.time_optimality = lim.has_jerk()
                          ? "rigid seven-segment jerk-limited rest-to-rest profile: closed-form minimal time under the velocity, acceleration and jerk limits"
                          : "rigid bang-coast-bang rest-to-rest profile: closed-form minimal time under the velocity and acceleration limits";
  return c;
}

Command shaped_command(const std::string& name, const shaping::ImpulseSequence<double>& shaper, double theta_f,
                       const HubLimits& lim, const ShapedSettings& st) {
  shaper.validate("shaped_command: shaper");
  detail::require<NotApplicable>(shaper.min_amplitude() > 0, "shaped_command: shaper '", name,
                                 "' has an amplitude ", shaper.min_amplitude(), " <= 0 (a mode damped so heavily, zeta ",
                                 "near 1, that an impulse underflows, or a shaper with negative impulses); the time ",
                                 "scaling under the limits needs positive amplitudes: shape only the lightly damped modes");
  detail::require(std::isfinite(st.max_duration) && st.max_duration > 0,
                  "shaped_command: max_duration must be finite and > 0 (got ", st.max_duration, ")");
  detail::require<NotApplicable>(shaper.duration() <= st.max_duration, "shaped_command: the shaper ", name, " lasts ",
                                 shaper.duration(), " s, longer than max_duration = ", st.max_duration,
                                 " s; shape only the modes that matter, or raise max_duration "
                                 "(ShapedSettings::max_duration; shaping.max_duration in a comparison scenario)");
  const int dims = lim.has_jerk() ? 3 : 2;
  auto build = [&](const std::vector<double>& s) {
    return shaping::apply(shaper, traj::rest_to_rest(theta_f, rigid_limits(lim, s)).position);
  };
  auto duration = [&](const std::vector<double>& s) {
    return traj::rest_to_rest(theta_f, rigid_limits(lim, s)).duration;
  };
  auto feasible = [&](const std::vector<double>& s) { return within_limits(command_peaks(build(s)), lim); };
  std::vector<double> best{1, 1, 1};
  if (st.rescale_rigid_limits) {
    // grid over [1, smax]^dims (log spaced), then a pattern search raising each factor
    const double smax = 1.0 / shaper.min_amplitude() / shaper.gain();
    const int G = std::max(2, st.grid);
    double best_T = duration(best);
    std::vector<int> idx(dims, 0);
    for (;;) {
      std::vector<double> s{1, 1, 1};
      for (int d = 0; d < dims; ++d) s[d] = std::pow(smax, double(idx[d]) / (G - 1));
      const double T = duration(s);
      if (T < best_T && feasible(s)) {
        best_T = T;
        best = s;
      }
      int d = 0;
      while (d < dims && ++idx[d] == G) idx[d++] = 0;
      if (d == dims) break;
    }
    double step = std::log(smax) / (G - 1);
    for (int it = 0; it < st.refine; ++it) {
      bool moved = false;
      for (int d = 0; d < dims; ++d)
        for (double sign : {1.0, -1.0}) {
          std::vector<double> s = best;
          s[d] = std::max(1.0, s[d] * std::exp(sign * step));
          const double T = duration(s);
          if (T < best_T && feasible(s)) {
            best_T = T;
            best = s;
            moved = true;
          }
        }
      if (!moved) step /= 2;
    }
  }
  Command c;
  c.name = name;
  c.u = build(best);
  c.peaks = command_peaks(c.u);
  c.limits_respected = within_limits(c.peaks, lim);
  c.duration = c.u.breakpoints().back() - c.u.breakpoints().front();
  c.rigid_scale.assign(best.begin(), best.begin() + dims);
  c.time_optimality = st.rescale_rigid_limits
                          ? "shaper convolved with the rigid time-optimal profile whose limits are raised by the factors rigid_limit_scale, the largest (grid + pattern search) for which the shaped command still respects every limit; duration = rigid move + shaper length"
                          : "shaper convolved with the rigid time-optimal profile at the limits (positive amplitudes summing to 1 keep the peaks inside them)";
  return c;
}

Command exact_inversion_command(const inversion::ZpkPlant<double>& design, double y1, const HubLimits& lim,
                                const ExactInversionSettings& st, ExactInversionInfo* info) {
  const auto e = inversion::InverseExpansion<double>::from_plant(design);
  const auto r = inversion::minimum_time(e, st.order, y1, lim, st.search);
  if (r.status == inversion::MinTimeStatus::infeasible || std::isnan(r.tau_star))
    throw NotApplicable("exact_inversion: " + r.message);
  const inversion::ExactInversion<double> inv(e, traj::TransitionPolynomial<double>(st.order, y1, r.tau_star));
  const auto tr = inversion::truncate(inv, st.eps0, st.eps1);
  Command c;
  c.name = "exact_inversion";
  double bound = 0;
  c.u = inversion::hermite_command(inv, tr, st.hermite_step, &bound);
  // peaks of θ_a itself (certified), not of its Hermite interpolant
  const auto e0 = inversion::certified_extrema(inv, 0), e1 = inversion::certified_extrema(inv, 1),
             e2 = inversion::certified_extrema(inv, 2);
  c.peaks.max_input = e0.max_upper;
  c.peaks.min_input = e0.min_lower;
  c.peaks.velocity = std::max(e1.max_upper, -e1.min_lower);
  c.peaks.acceleration = std::max(e2.max_upper, -e2.min_lower);
  if (lim.has_jerk()) {
    const auto e3 = inversion::certified_extrema(inv, 3);
    c.peaks.jerk = std::max(e3.max_upper, -e3.min_lower);
  }
  c.limits_respected = within_limits(c.peaks, lim, 1e-6);
  c.duration = tr.t_f - tr.preaction_start;
  c.time_optimality = "minimum transition time tau* of Piazzi & Visioli problem (14)-(17) by certified bisection under the same limits; the command starts at the preaction t_s < 0 and ends at t_f (truncation eps0, eps1)";
  if (info) {
    info->tau_star = r.tau_star;
    info->preaction_start = tr.preaction_start;
    info->t_f = tr.t_f;
    info->theta_f = inv.theta_f();
    info->active_constraint = r.active_constraint;
    info->input_bound = bound;
  }
  return c;
}

ResponsePeak input_peak(const InputBound& b, const lti::PiecewisePolynomial<double>& r) {
  detail::require(b.to_input != nullptr, "input_peak: the bound has no plant (to_input is null)");
  return response_peak(*b.to_input, r, b.step, b.tail);
}

Command input_bounded_command(const std::string& name, const shaping::ImpulseSequence<double>* shaper, double r_f,
                              const HubLimits& shape, const InputBound& bound, double rel_tol) {
  detail::require(bound.to_input != nullptr, "input_bounded_command: the bound has no plant (to_input is null)");
  detail::require_positive("input_bounded_command: bound", bound.bound);
  detail::require(rel_tol > 0 && rel_tol < 0.1, "input_bounded_command: rel_tol must be in (0, 0.1) (got ", rel_tol, ")");
  if (shaper) shaper->validate("input_bounded_command: shaper");
  auto build = [&](double sigma) {
    const auto p = traj::rest_to_rest(r_f, rigid_limits(shape, {sigma, sigma * sigma, sigma * sigma * sigma})).position;
    return shaper ? shaping::apply(*shaper, p) : p;
  };
  auto peak = [&](double sigma) { return input_peak(bound, build(sigma)).value; };
  detail::require_positive("input_bounded_command: min_duration", bound.min_duration);
  detail::require(std::isfinite(bound.max_duration) && bound.max_duration > bound.min_duration,
                  "input_bounded_command: max_duration must be finite and > min_duration = ", bound.min_duration,
                  " (got ", bound.max_duration, ")");
  if (shaper)
    detail::require<NotApplicable>(shaper->duration() <= bound.max_duration, "input_bounded_command: the shaper ",
                                   name, " lasts ", shaper->duration(), " s, longer than max_duration = ",
                                   bound.max_duration, " s; shape only the modes that matter, or raise max_duration "
                                   "(InputBound::max_duration; closed_loop.max_duration in a comparison scenario)");
  // the rigid move's duration is T(1)/σ: σ_max makes it min_duration, σ_min max_duration
  const double t1 = traj::rest_to_rest(r_f, rigid_limits(shape, {1, 1, 1})).duration;
  const double smax = t1 / bound.min_duration, smin = t1 / bound.max_duration;
  double lo = std::clamp(1.0, smin, smax), hi = lo;
  double plo = peak(lo);
  bool capped = false;
  if (plo <= bound.bound) {
    for (int i = 0; i < 80 && (hi == lo ? plo : peak(hi)) <= bound.bound; ++i) {
      lo = hi;
      if (hi >= smax) {
        capped = true;
        break;
      }
      hi = std::min(2 * hi, smax);
    }
  } else {
    // halvings down to the slowest reference considered: the peak's sampling cost grows with
    // the duration, so max_duration bounds the work (at most log2(σ/σ_min) + 1 halvings)
    while (plo > bound.bound && lo > smin) {
      hi = lo;
      lo = std::max(lo / 2, smin);
      plo = peak(lo);
    }
  }
  detail::require<NotApplicable>(plo <= bound.bound, "input_bounded_command: even the reference slowed to ", lo,
                                 " of its shape's speed (the rigid move lasting ", t1 / lo, " s, at most max_duration = ",
                                 bound.max_duration, " s) needs |u| = ", plo, " > ", bound.bound,
                                 "; is the steady input above the bound? raise input_bound, slow reference_shape, or "
                                 "allow a slower move (InputBound::max_duration; closed_loop.max_duration in a "
                                 "comparison scenario)");
  for (int it = 0; !capped && it < 200 && hi / lo - 1 > rel_tol; ++it) {
    const double mid = std::sqrt(lo * hi);
    (peak(mid) <= bound.bound ? lo : hi) = mid;
  }
  Command c;
  c.name = name;
  c.u = build(lo);
  c.peaks = command_peaks(c.u);
  const ResponsePeak pk = input_peak(bound, c.u);
  c.input_peak = pk.value;
  c.input_peak_time = pk.time;
  c.limits_respected = pk.value <= bound.bound * (1 + 1e-9);
  c.duration = c.u.breakpoints().back() - c.u.breakpoints().front();
  c.rigid_scale = {lo};
  c.time_optimality = detail::message(
      shaper ? "shaper convolved with the rigid " : "the rigid ",
      shape.has_jerk() ? "jerk-limited" : "bang-coast-bang",
      " rest-to-rest reference of the scenario's shape, time-scaled by the largest speed factor (rigid_limit_scale, "
      "bisection to ", rel_tol, " relative) whose plant input keeps |u| <= ", bound.bound,
      " (sampled every ", bound.step, " s, peak refined)",
      capped ? detail::message("; even the shortest rigid move considered (", bound.min_duration,
                               " s, a step in the limit) keeps |u| inside, so it is the one used")
             : std::string());
  return c;
}

Command pseudo_inversion_command(const lti::StateSpace<double>& loop, inversion::PseudoSettings<double> st, double a,
                                 double b, double y1, const InputBound& bound, int rounds, PseudoInfo* info) {
  detail::require(bound.to_input != nullptr, "pseudo_inversion_command: the bound has no plant (to_input is null)");
  detail::require_positive("pseudo_inversion_command: bound", bound.bound);
  const traj::SCurve<double> sc(a, b, 0.0, y1);
  const std::function<double(double)> yd = [sc](double t) { return sc(t); };
  st.effort_bound = inversion::EffortBound::samples;
  double db = bound.bound;
  Command c;
  c.name = "pseudo_inversion";
  PseudoInfo in;
  for (int k = 0;; ++k) {
    st.u_min = -db;
    st.u_max = db;
    const inversion::PseudoInverter<double> inv(loop, st);
    const auto sol = inv.solve(inversion::Approach::constrained, yd, y1, b);
    c.u = sol.reference();
    const ResponsePeak pk = input_peak(bound, c.u);
    c.input_peak = pk.value;
    c.input_peak_time = pk.time;
    in.design_bound = db;
    in.rounds = k;
    in.max_abs_u_samples = sol.max_abs_u;
    in.tracking_cost = sol.tracking_cost;
    in.solver_status = sol.ineq.status == opt::LinearIneqStatus::optimal ? std::string("optimal") : sol.ineq.message;
    if (pk.value <= bound.bound * (1 + 1e-9) || k >= rounds) break;
    db *= bound.bound / pk.value * (1 - 1e-7);
  }
  c.peaks = command_peaks(c.u);
  c.limits_respected = c.input_peak <= bound.bound * (1 + 1e-9);
  c.duration = c.u.breakpoints().back() - c.u.breakpoints().front();
  c.time_optimality = detail::message(
      "Jetto, Orsini & Romagnoli's constrained approach (CA): the reference whose tip response is the least-squares "
      "closest to the desired S-curve on [", a, ", ", b, "] s (faster than the bound allows) with |u(t_k)| <= ",
      in.design_bound, " at every sample (EffortBound::samples; the bound ", bound.bound, " tightened in ", in.rounds,
      " rounds so the sampled continuous-time |u| stays inside it); a least-squares fit, not a minimum-time search");
  if (info) *info = in;
  return c;
}

}  // namespace flexinv::compare
