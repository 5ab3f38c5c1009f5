// The comparison on a nonlinear flexible arm: joint references and
// feedforward torques through the PD loop, measured by CVODE on the true arm.

#include "flexinv/compare/arm.hpp"
#include "flexinv/compare/schema.hpp"

#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "flexinv/io/csv.hpp"
#include "flexinv/version.hpp"
#include "flexinv/model/linearize.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

namespace flexinv::compare {

namespace {

using io::Json;
constexpr double kInf = std::numeric_limits<double>::infinity();  // not settled

Json num(double v) {
  if (std::isnan(v)) return Json(nullptr);
  if (std::isinf(v)) return Json(v > 0 ? "inf" : "-inf");
  return Json(v);
}
Json vec(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}
Json vec(const VectorXd& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(num(v[i]));
  return a;
}

HubLimits joint_limits(const ArmSpec& a, Eigen::Index i) {
  HubLimits l;
  l.theta_min = -1e300;
  l.theta_max = 1e300;
  l.theta_dot_max = a.velocity[i];
  l.theta_ddot_max = a.acceleration[i];
  l.theta_dddot_max = a.jerk[i];
  return l;
}

bool le(double v, double l) { return v <= l * (1 + 1e-9); }

bool kinematics_within(const ArmCommand& c, const ArmSpec& a) {
  for (Eigen::Index i = 0; i < a.velocity.size(); ++i)
    if (!le(c.peak_velocity[i], a.velocity[i]) || !le(c.peak_acceleration[i], a.acceleration[i]) ||
        (std::isfinite(a.jerk[i]) && !le(c.peak_jerk[i], a.jerk[i])))
      return false;
  return true;
}

/// The rest command at the end of the move: θ_d = H q_rest, τ_d at rest.
struct RestCommand {
  VectorXd theta, tau;
};
RestCommand rest_at(const inversion::DeformationDynamics& dyn, const MatrixXd& H, const VectorXd& y) {
  const Eigen::Index n = y.size(), ne = dyn.deformations();
  const inversion::TipSample ts{y, VectorXd::Zero(n), VectorXd::Zero(n)};
  const inversion::DeformationSample ds{dyn.rest_deformation(y), VectorXd::Zero(ne), VectorXd::Zero(ne)};
  const inversion::ConfigurationSample c = dyn.configuration(ts, ds);
  return {H * c.q, dyn.torque(ts, ds)};
}

}  // namespace

model::LumpedArmParameters perturbed_arm(const model::LumpedArmParameters& p, double kf, double kd) {
  detail::require_positive("perturbed_arm: frequency scale", kf);
  detail::require_positive("perturbed_arm: damping scale", kd);
  model::LumpedArmParameters q = p;
  q.frequency_hz *= kf;   // K_ii = ω_i² (unit modal mass): stiffness × k_f²
  q.damping_ratio *= kd;  // D_ii = 2 ζ_i ω_i
  q.validate();
  return q;
}

lti::StateSpace<double> linearized_closed_loop(const model::LumpedArm& arm, const VectorXd& theta,
                                               const MatrixXd& F_P, const MatrixXd& F_D, sim::JointMeasure measure) {
  const int n = arm.joints(), nq = arm.dofs();
  detail::require_size("linearized_closed_loop: theta", theta.size(), n);
  detail::require_size("linearized_closed_loop: F_P rows", F_P.rows(), arm.inputs());
  detail::require_size("linearized_closed_loop: F_P cols", F_P.cols(), n);
  detail::require_size("linearized_closed_loop: F_D rows", F_D.rows(), arm.inputs());
  detail::require_size("linearized_closed_loop: F_D cols", F_D.cols(), n);
  VectorXd q0 = VectorXd::Zero(nq);
  q0.head(n) = theta;
  const model::Linearization lin = model::linearize(arm, q0);
  const MatrixXd H = sim::joint_measure_matrix(arm, measure);
  MatrixXd K(arm.inputs(), 2 * nq);
  K << F_P * H, F_D * H;
  MatrixXd Bin(arm.inputs(), 2 * n);
  Bin << F_P, F_D;
  const MatrixXd A = lin.system.A - lin.system.B * K;
  const MatrixXd B = lin.system.B * Bin;
  return lti::StateSpace<double>(A, B, lin.system.C, MatrixXd::Zero(lin.system.C.rows(), 2 * n));
}

std::vector<shaping::Mode<double>> arm_design_modes(const model::LumpedArm& arm, const VectorXd& theta,
                                                    const MatrixXd& F_P, const MatrixXd& F_D,
                                                    sim::JointMeasure measure) {
  const auto sys = linearized_closed_loop(arm, theta, F_P, F_D, measure);
  const CVector<double> ev = Eigen::EigenSolver<MatrixXd>(sys.A, false).eigenvalues();
  std::vector<shaping::Mode<double>> modes;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (std::imag(ev[i]) > 1e-9 * std::abs(ev[i])) {
      detail::require<NotApplicable>(std::real(ev[i]) < 0, "arm_design_modes: the linearized PD loop has the unstable pole ",
                                     ev[i], "; raise F_D or lower F_P");
      modes.push_back(shaping::Mode<double>::from_pole(ev[i]));
    }
  detail::require<NotApplicable>(!modes.empty(), "arm_design_modes: the linearized PD loop has no complex pole pair to shape for");
  std::sort(modes.begin(), modes.end(), [](const auto& a, const auto& b) { return a.omega < b.omega; });
  return modes;
}

std::shared_ptr<const ArmModels> arm_models(const ArmSpec& spec) {
  auto m = std::make_shared<ArmModels>();
  m->design = std::make_unique<model::LumpedArm>(spec.design);
  m->true_arm = std::make_unique<model::LumpedArm>(spec.true_arm);
  m->dynamics = std::make_unique<inversion::DeformationDynamics>(*m->design);
  return m;
}

namespace {


/// δ_d of an FFT / ILC solution tabulated on `points` + 1 equidistant instants
/// of [t0, t1] (δ, δ̇, δ̈ from the method's own trigonometric interpolant) and
/// evaluated by quintic Hermite interpolation: the same δ_d to ~(ω h)⁶ (below
/// 1e-9 of it at 4 points per FFT sample on FLEXARM), at a fixed cost per call
/// instead of a sum over every harmonic.
inversion::DeformationPath tabulated(const inversion::DeformationPath& f, double t0, double t1, long points) {
  struct Table {
    double t0, h;
    long m;
    MatrixXd d, v, a;
  };
  auto tb = std::make_shared<Table>();
  tb->t0 = t0;
  tb->m = points;
  tb->h = (t1 - t0) / double(points);
  const inversion::DeformationSample s0 = f(t0);
  const Eigen::Index ne = s0.delta.size();
  tb->d.resize(ne, points + 1);
  tb->v.resize(ne, points + 1);
  tb->a.resize(ne, points + 1);
  for (long k = 0; k <= points; ++k) {
    const inversion::DeformationSample s = f(t0 + tb->h * double(k));
    tb->d.col(k) = s.delta;
    tb->v.col(k) = s.delta_dot;
    tb->a.col(k) = s.delta_ddot;
  }
  return [tb](double t) {
    const Table& T = *tb;
    double x = (t - T.t0) / T.h;
    x = std::clamp(x, 0.0, double(T.m));
    const long k = std::min(long(x), T.m - 1);
    const double s = x - double(k), h = T.h;
    const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
    const double H0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, H1 = s - 6 * s3 + 8 * s4 - 3 * s5,
                 H2 = (s2 - 3 * s3 + 3 * s4 - s5) / 2, H3 = (s3 - 2 * s4 + s5) / 2, H4 = -4 * s3 + 7 * s4 - 3 * s5,
                 H5 = 10 * s3 - 15 * s4 + 6 * s5;
    const double D0 = -30 * s2 + 60 * s3 - 30 * s4, D1 = 1 - 18 * s2 + 32 * s3 - 15 * s4,
                 D2 = (2 * s - 9 * s2 + 12 * s3 - 5 * s4) / 2, D3 = (3 * s2 - 8 * s3 + 5 * s4) / 2,
                 D4 = -12 * s2 + 28 * s3 - 15 * s4, D5 = 30 * s2 - 60 * s3 + 30 * s4;
    const double A0 = -60 * s + 180 * s2 - 120 * s3, A1 = -36 * s + 96 * s2 - 60 * s3,
                 A2 = (2 - 18 * s + 36 * s2 - 20 * s3) / 2, A3 = (6 * s - 24 * s2 + 20 * s3) / 2,
                 A4 = -24 * s + 84 * s2 - 60 * s3, A5 = 60 * s - 180 * s2 + 120 * s3;
    const auto p0 = T.d.col(k), p1 = T.d.col(k + 1);
    const VectorXd v0 = T.v.col(k) * h, v1 = T.v.col(k + 1) * h, a0 = T.a.col(k) * (h * h),
                   a1 = T.a.col(k + 1) * (h * h);
    return inversion::DeformationSample{H0 * p0 + H1 * v0 + H2 * a0 + H3 * a1 + H4 * v1 + H5 * p1,
                                        (D0 * p0 + D1 * v0 + D2 * a0 + D3 * a1 + D4 * v1 + D5 * p1) / h,
                                        (A0 * p0 + A1 * v0 + A2 * a0 + A3 * a1 + A4 * v1 + A5 * p1) / (h * h)};
  };
}

/// unshaped (shaper null) or shaped: per joint the rigid profile (shaped_command's time scaling), τ_d = 0.
ArmCommand profile_command(const std::string& name, const shaping::ImpulseSequence<double>* shaper,
                           const CompareScenario& sc, const model::FlexibleModel& arm) {
  const ArmSpec& a = sc.arm;
  const Eigen::Index n = a.start.size();
  std::vector<lti::PiecewisePolynomial<double>> u;
  ArmCommand c;
  c.name = name;
  c.peak_velocity.resize(n);
  c.peak_acceleration.resize(n);
  c.peak_jerk.resize(n);
  bool ok = true;
  std::string how;
  for (Eigen::Index i = 0; i < n; ++i) {
    const HubLimits lim = joint_limits(a, i);
    const double d = a.end[i] - a.start[i];
    Command ci = shaper ? shaped_command(name, *shaper, d, lim, sc.shaped) : rigid_command(d, lim);
    c.peak_velocity[i] = ci.peaks.velocity;
    c.peak_acceleration[i] = ci.peaks.acceleration;
    c.peak_jerk[i] = ci.peaks.jerk;
    c.kinematics_exact = c.kinematics_exact && ci.peaks.exact;
    ok = ok && ci.limits_respected;
    c.command_end = std::max(c.command_end, ci.u.breakpoint(ci.u.pieces() - 1));
    how = ci.time_optimality;
    u.push_back(std::move(ci.u));
  }
  c.reference_within_limits = ok;
  c.move_start = 0;
  c.duration = c.command_end;
  c.time_optimality = how + "; per joint, each joint's own minimal time; tau_d = 0 (PD loop only)";
  const VectorXd start = a.start;
  const int inputs = arm.inputs();
  c.loop.tau_d = [inputs](double) { return VectorXd::Zero(inputs); };
  c.loop.theta_d = [u, start](double t) {
    VectorXd th = start;
    for (std::size_t i = 0; i < u.size(); ++i) th[Eigen::Index(i)] += u[i].derivative_value(std::max(t, u[i].breakpoint(0)), 0)(0);
    return th;
  };
  c.loop.theta_dot_d = [u](double t) {
    VectorXd v(Eigen::Index(u.size()));
    for (std::size_t i = 0; i < u.size(); ++i)
      v[Eigen::Index(i)] = t < u[i].breakpoint(0) ? 0.0 : u[i].derivative_value(t, 1)(0);
    return v;
  };
  c.loop.F_P = a.F_P;
  c.loop.F_D = a.F_D;
  c.loop.measure = a.measure;
  c.x0.t0 = 0;
  c.x0.q = VectorXd::Zero(arm.dofs());
  c.x0.q.head(n) = a.start;
  c.x0.qdot = VectorXd::Zero(arm.dofs());
  c.target = a.end;
  return c;
}

/// One inversion method at motion time T: the command, or nullopt-like (ok = false) when it failed.
struct InversionTry {
  bool ok = false;
  bool feasible = false;
  std::string message;
  ArmCommand cmd;
  VectorXd max_tau;  ///< max |τ_d| per joint over the window (N m)
};

InversionTry inversion_command(const std::string& method, double T, const CompareScenario& sc,
                               const std::shared_ptr<const ArmModels>& models, bool tabulate = false) {
  const ArmSpec& a = sc.arm;
  const auto& dyn = *models->dynamics;
  const auto& arm = *models->design;
  const Eigen::Index n = a.start.size();
  InversionTry r;
  const inversion::TipPath path = inversion::rest_to_rest_tip_path(a.start, a.end, T, a.transition_order);
  inversion::DeformationPath dpath;
  ArmCommand& c = r.cmd;
  c.name = method;
  c.motion_time = T;
  try {
    if (method == "fft") {
      const inversion::FftResult f = inversion::invert_fft(dyn, path, -a.delta, T + a.delta, a.fft);
      c.status = inversion::to_string(f.status);
      c.iterations = f.iterations;
      if (f.status == inversion::DeformationStatus::diverged) {
        r.message = f.message;
        return r;
      }
      const inversion::PeriodicSignal d = f.delta;
      dpath = [d](double t) { return d.sample(t); };
      if (tabulate) dpath = tabulated(dpath, -a.delta, T + a.delta, 4L * a.fft.samples);
    } else if (method == "ilc") {
      const inversion::IlcResult f = inversion::invert_ilc(dyn, path, -a.delta, T + a.delta, a.ilc);
      c.status = inversion::to_string(f.status);
      c.iterations = f.iterations;
      if (f.status == inversion::DeformationStatus::diverged) {
        r.message = f.message;
        return r;
      }
      const inversion::PeriodicSignal d = f.delta;
      dpath = [d](double t) { return d.sample(t); };
      if (tabulate) dpath = tabulated(dpath, -a.delta, T + a.delta, 4L * a.ilc.samples);
    } else {
      const inversion::RegulationResult f = inversion::invert_regulation(dyn, path, T, a.regulation);
      c.status = inversion::to_string(f.status);
      c.iterations = f.iterations;
      if (f.status == inversion::DeformationStatus::diverged) {
        r.message = f.message;
        return r;
      }
      const inversion::RegulatedDeformation d = f.delta;
      dpath = [d](double t) { return d.sample(t); };
    }
  } catch (const Error& e) {
    r.message = e.what();
    return r;
  }
  const bool causal = method == "regulation";
  c.move_start = causal ? 0.0 : -a.delta;
  c.command_end = causal ? T : T + a.delta;
  c.duration = c.command_end - c.move_start;
  auto nom = std::make_shared<const inversion::NominalTrajectory>(dyn, path, dpath);
  const MatrixXd H = sim::joint_measure_matrix(arm, a.measure);
  const RestCommand end = rest_at(dyn, H, a.end), begin = rest_at(dyn, H, a.start);
  const double t0 = c.move_start, t1 = c.command_end;
  c.breakpoints = {t1};  // the switch to the rest command (regulation: the discharge jump)
  // eq. (20) on the nominal trajectory as inversion::pd_loop builds it (θ_d = H q_d, θ̇_d = H q̇_d,
  // τ_d of eq. (6)), evaluated once per instant for the three signals (the RHS asks for all
  // three at the same t); outside [t0, t1] the rest commands. The signals keep the models
  // and the nominal trajectory alive.
  struct Eval {
    const void* key = nullptr;
    double t = 0;
    VectorXd tau, theta, theta_dot;
  };
  auto at = [nom, models, H, t0, t1, end, begin, n](double t) -> const Eval& {
    thread_local Eval e;
    if (e.key == nom.get() && e.t == t) return e;
    e.key = nom.get();
    e.t = t;
    if (t > t1 || t < t0) {
      const RestCommand& r = t > t1 ? end : begin;
      e.tau = r.tau;
      e.theta = r.theta;
      e.theta_dot = VectorXd::Zero(n);
    } else {
      const inversion::TipSample y = nom->tip(t);
      const inversion::DeformationSample d = nom->deformation(t);
      const inversion::ConfigurationSample q = nom->dynamics().configuration(y, d);
      e.tau = nom->dynamics().torque(y, d);
      e.theta = H * q.q;
      e.theta_dot = H * q.qdot;
    }
    return e;
  };
  c.loop.tau_d = [at](double t) { return at(t).tau; };
  c.loop.theta_d = [at](double t) { return at(t).theta; };
  c.loop.theta_dot_d = [at](double t) { return at(t).theta_dot; };
  c.loop.F_P = a.F_P;
  c.loop.F_D = a.F_D;
  c.loop.measure = a.measure;
  c.x0 = causal ? inversion::rest_state(*nom, 0.0) : inversion::preloaded_state(*nom, -a.delta);
  c.target = a.end;
  // peaks of θ_d = H q_d and of τ_d, sampled every output_step (jerk by differences of θ̈_d)
  const long K = std::max(2L, long(std::ceil((t1 - t0) / a.output_step)) + 1);
  const double h = (t1 - t0) / double(K - 1);
  c.peak_velocity = VectorXd::Zero(n);
  c.peak_acceleration = VectorXd::Zero(n);
  c.peak_jerk = VectorXd::Zero(n);
  c.kinematics_exact = false;
  VectorXd prev_acc;
  r.max_tau = VectorXd::Zero(n);
  for (long k = 0; k < K; ++k) {
    const double t = t0 + h * double(k);
    const inversion::ConfigurationSample s = nom->reference(t);
    const VectorXd v = H * s.qdot, acc = H * s.qddot;
    c.peak_velocity = c.peak_velocity.cwiseMax(v.cwiseAbs());
    c.peak_acceleration = c.peak_acceleration.cwiseMax(acc.cwiseAbs());
    if (k > 0) c.peak_jerk = c.peak_jerk.cwiseMax(((acc - prev_acc) / h).cwiseAbs());
    prev_acc = acc;
    r.max_tau = r.max_tau.cwiseMax(nom->torque(t).cwiseAbs());
  }
  c.reference_within_limits = kinematics_within(c, a);
  {
    const inversion::ConfigurationSample s0 = nom->reference(t0), s1 = nom->reference(t1);
    c.reference_jump = std::max((H * s0.q - begin.theta).lpNorm<Eigen::Infinity>(),
                                (H * s1.q - end.theta).lpNorm<Eigen::Infinity>());
  }
  r.ok = true;
  r.feasible = c.reference_within_limits;
  for (Eigen::Index i = 0; i < n; ++i) r.feasible = r.feasible && le(r.max_tau[i], a.torque[i]);
  return r;
}

ArmCommand inversion_with_time(const std::string& method, const CompareScenario& sc,
                               const std::shared_ptr<const ArmModels>& models, std::vector<std::string>& notes,
                               bool& ok) {
  const ArmSpec& a = sc.arm;
  int solves = 1;
  InversionTry best = inversion_command(method, a.T, sc, models);
  ok = best.ok;
  if (!best.ok) {
    notes.push_back(detail::message(method, ": not run: at T = ", a.T, " s the method failed: ", best.message));
    return best.cmd;
  }
  std::string how;
  if (!a.minimum_time) {
    how = detail::message("motion time T = ", a.T, " s as given (no search); window [", best.cmd.move_start, ", ",
                          best.cmd.command_end, "] s");
  } else {
    // from T: grow ×1.5 until feasible, or halve until infeasible; then bisect
    // (takes feasibility as monotone in T)
    double hi = a.T, lo = a.T;
    bool found_lo = false;
    if (!best.feasible) {
      found_lo = true;
      bool found_hi = false;
      for (int i = 0; i < 8 && !found_hi; ++i) {
        lo = hi;
        hi *= 1.5;
        InversionTry t = inversion_command(method, hi, sc, models);
        ++solves;
        if (t.ok && t.feasible) {
          found_hi = true;
          best = std::move(t);
        }
      }
      if (!found_hi) {
        how = detail::message("no T up to ", hi, " s keeps the joint reference and tau_d inside the limits; run at T = ",
                              a.T, " s as given (limits_respected false)");
        notes.push_back(method + ": " + how);
        best = inversion_command(method, a.T, sc, models);
        ++solves;
      }
    }
    for (int i = 0; i < 10 && !found_lo; ++i) {
      lo = hi / 2;
      InversionTry t = inversion_command(method, lo, sc, models);
      ++solves;
      if (t.ok && t.feasible) {
        hi = lo;
        best = std::move(t);
      } else {
        found_lo = true;
      }
    }
    while (found_lo && (hi - lo) > a.T_tolerance * hi) {
      const double mid = std::sqrt(lo * hi);
      InversionTry t = inversion_command(method, mid, sc, models);
      ++solves;
      if (t.ok && t.feasible) {
        hi = mid;
        best = std::move(t);
      } else {
        lo = mid;
      }
    }
    if (how.empty())
      how = detail::message("smallest motion time T of the ", 2 * a.transition_order + 1,
                          "th-order tip path whose joint reference (|dtheta_d|, |ddtheta_d|, |dddtheta_d| sampled every ",
                          a.output_step, " s) and nominal tau_d keep the limits: T = ", hi,
                          " s by halving (or growing x1.5) from ", a.T, " s then bisection on log T to ", a.T_tolerance,
                          " relative (feasibility taken as monotone in T), ", solves, " solves");
  }
  if (method != "regulation") {  // the chosen T again, δ_d tabulated for the simulations
    const double T_best = best.cmd.motion_time;
    best = inversion_command(method, T_best, sc, models, true);
    ++solves;
  }
  best.cmd.search_solves = solves;
  best.cmd.time_optimality = how + (method == "regulation" ? "; from rest at 0 (causal), tau_d on [0, T]"
                                                           : "; preloaded at -Delta (the computed initial state)");
  return best.cmd;
}

}  // namespace

std::vector<ArmCommand> arm_commands(const CompareScenario& sc, const std::shared_ptr<const ArmModels>& models,
                                     const std::vector<ShaperReport>& shapers, std::vector<std::string>& notes) {
  std::vector<ArmCommand> cmds;
  cmds.push_back(profile_command("unshaped", nullptr, sc, *models->design));
  for (const auto& s : shapers) {
    if (s.design.status == shaping::DesignStatus::failed) {
      notes.push_back(detail::message(shaping::name(s.type), ": not run (the design failed)"));
      continue;
    }
    try {
      cmds.push_back(profile_command(shaping::name(s.type), &s.design.shaper, sc, *models->design));
    } catch (const NotApplicable& e) {
      notes.push_back(detail::message(shaping::name(s.type), ": not run: ", e.what()));
    }
  }
  for (const auto& m : sc.arm.inversion_methods) {
    bool ok = false;
    ArmCommand c = inversion_with_time(m, sc, models, notes, ok);
    if (ok) cmds.push_back(std::move(c));
  }
  return cmds;
}

ArmMeasurement measure_arm(const model::FlexibleModel& arm, const ArmCommand& cmd, const ArmSpec& spec,
                           double band, bool keep, double rtol) {
  const double t0 = cmd.move_start, t1 = cmd.command_end + spec.tail;
  const long K = std::max(3L, long(std::ceil((t1 - t0) / spec.output_step)) + 1);
  const VectorXd times = VectorXd::LinSpaced(K, t0, t1);
  sim::InitialState x0 = cmd.x0;
  x0.t0 = t0;
  sim::CvodeSettings cs = spec.cvode;
  if (rtol > 0) {
    cs.atol *= rtol / cs.rtol;
    cs.rtol = rtol;
  }
  cs.breakpoints = cmd.breakpoints;
  sim::Trajectory tr = sim::simulate(arm, cmd.loop, x0, times, cs);
  ArmMeasurement m;
  m.wall_time_s = tr.stats.wall_time_s;
  m.move_start = t0;
  m.command_end = cmd.command_end;
  m.steps = tr.stats.steps;
  const Eigen::Index n = cmd.target.size();
  const VectorXd move = (spec.end - spec.start).cwiseAbs();
  std::vector<double> e(std::size_t(K), 0.0);  // max_i |y_i − target_i| / (band |move_i|)
  for (long k = 0; k < K; ++k) {
    double ek = 0, rk = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d = std::abs(tr.y(i, k) - cmd.target[i]);
      ek = std::max(ek, d / (band * move[i]));
      rk = std::max(rk, d / move[i]);
    }
    e[std::size_t(k)] = ek;
    if (times[k] >= cmd.command_end) m.residual_vibration = std::max(m.residual_vibration, rk);
  }
  long last = -1;
  for (long k = K - 1; k >= 0; --k)
    if (e[std::size_t(k)] > 1) {
      last = k;
      break;
    }
  if (last == K - 1) {
    m.settled = false;
    m.settle_time = kInf;
  } else if (last < 0) {
    m.settle_time = 0;
  } else {
    const double a = e[std::size_t(last)], b = e[std::size_t(last + 1)];
    const double frac = (a - 1) / (a - b);
    m.settle_time = times[last] + frac * (times[last + 1] - times[last]) - t0;
  }
  m.peak_torque = tr.u.cwiseAbs().rowwise().maxCoeff();
  m.torque_within_bound = true;
  for (Eigen::Index i = 0; i < n; ++i) m.torque_within_bound = m.torque_within_bound && le(m.peak_torque[i], spec.torque[i]);
  if (keep) m.trajectory = std::move(tr);
  return m;
}

shaping::Insensitivity<double> sampled_insensitivity(const std::vector<double>& k, const std::vector<double>& r,
                                                     double tol) {
  detail::require(k.size() == r.size() && k.size() >= 2, "sampled_insensitivity: need as many residuals as scales (>= 2), got ",
                  k.size(), " and ", r.size());
  shaping::Insensitivity<double> ins;
  // the grid point nearest 1
  std::size_t c = 0;
  for (std::size_t i = 1; i < k.size(); ++i)
    if (std::abs(k[i] - 1) < std::abs(k[c] - 1)) c = i;
  if (!(r[c] <= tol)) return ins;  // lo = hi = 1
  std::size_t i = c;
  while (i > 0 && r[i - 1] <= tol) --i;
  ins.lo = i == 0 ? k[0] : k[i - 1] + (tol - r[i - 1]) / (r[i] - r[i - 1]) * (k[i] - k[i - 1]);
  std::size_t j = c;
  while (j + 1 < k.size() && r[j + 1] <= tol) ++j;
  ins.hi = j + 1 == k.size() ? k[j] : k[j] + (tol - r[j]) / (r[j + 1] - r[j]) * (k[j + 1] - k[j]);
  return ins;
}

ArmComparison run_arm_comparison(const CompareScenario& sc, const ProgressCallback& progress) {
  detail::require(sc.arm.enabled, "run_arm_comparison: the scenario has no arm block (use run_comparison)");
  const auto t0 = std::chrono::steady_clock::now();
  ArmComparison c;
  c.scenario = sc;
  const ArmSpec& a = sc.arm;
  c.models = arm_models(a);
  for (shaping::ShaperType t : sc.shapers) {
    ShaperReport r;
    r.type = t;
    r.design = shaping::design(t, sc.modes, sc.shaping);
    shaping::InsensitivitySettings<double> is;
    is.tolerance = sc.shaping.ei.tolerance;
    for (const auto& m : sc.modes) r.insensitivity.push_back(shaping::insensitivity(r.design.shaper, m, is));
    if (r.design.status != shaping::DesignStatus::solved)
      c.notes.push_back(detail::message(shaping::name(t), ": ", r.design.message));
    c.shapers.push_back(std::move(r));
  }
  std::vector<ArmCommand> cmds = arm_commands(sc, c.models, c.shapers, c.notes);
  c.commands_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& rb = sc.robustness;
  for (int i = 0; i < rb.frequency_points; ++i)
    c.frequency_scales.push_back(rb.frequency_min + (rb.frequency_max - rb.frequency_min) * i / (rb.frequency_points - 1));
  for (int i = 0; i < rb.damping_points; ++i)
    c.damping_scales.push_back(rb.damping_min * std::pow(rb.damping_max / rb.damping_min, double(i) / (rb.damping_points - 1)));
  std::vector<model::LumpedArm> gf, gz;
  for (double k : c.frequency_scales) gf.emplace_back(perturbed_arm(a.true_arm, k, 1));
  for (double k : c.damping_scales) gz.emplace_back(perturbed_arm(a.true_arm, 1, k));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto residual = [&](const model::LumpedArm& arm, const ArmCommand& cmd) {
    ++c.simulations;
    try {
      return measure_arm(arm, cmd, a, sc.settle_band, false, a.robustness_rtol).residual_vibration;
    } catch (const Error&) {
      return nan;  // CVODE failed on this arm: a gap in the curve
    }
  };
  long done = 0;
  const long total = long(cmds.size());
  for (auto& cmd : cmds) {
    ArmMethodReport m;
    m.on_design = measure_arm(*c.models->design, cmd, a, sc.settle_band);
    m.on_true = measure_arm(*c.models->true_arm, cmd, a, sc.settle_band);
    c.simulations += 2;
    for (const auto& g : gf) m.frequency_residual.push_back(residual(g, cmd));
    for (const auto& g : gz) m.damping_residual.push_back(residual(g, cmd));
    m.frequency_insensitivity = sampled_insensitivity(c.frequency_scales, m.frequency_residual, rb.tolerance);
    m.command = std::move(cmd);
    c.methods.push_back(std::move(m));
    detail::report_progress(progress, "robustness", ++done, total, 0.0, t0);
  }
  c.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

SweepData run_arm_sweep(const ArmComparison& c, int shard, int shards, const ProgressCallback& progress) {
  const CompareScenario& sc = c.scenario;
  detail::require(sc.sweep.runs > 0, "run_arm_sweep: the scenario has sweep.runs = 0; set sweep.runs > 0");
  detail::require(shards >= 1 && shard >= 0 && shard < shards, "run_arm_sweep: shard must satisfy 0 <= i < N (got ",
                  shard, "/", shards, ")");
  const auto t0 = std::chrono::steady_clock::now();
  SweepData d;
  d.seed = sc.sweep.seed;
  d.total_runs = sc.sweep.runs;
  d.shard = shard;
  d.shards = shards;
  for (const auto& m : c.methods) d.methods.push_back(m.command.name);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long k = shard; k < sc.sweep.runs; k += shards) {
    SweepRun r;
    r.run = k;
    std::tie(r.frequency_scale, r.damping_scale) = sweep_parameters(sc.sweep, k);
    r.settle_time.assign(c.methods.size(), nan);
    r.residual_vibration.assign(c.methods.size(), nan);
    try {
      const model::LumpedArm arm(perturbed_arm(sc.arm.true_arm, r.frequency_scale, r.damping_scale));
      for (std::size_t m = 0; m < c.methods.size(); ++m) {
        try {
          const ArmMeasurement ms =
              measure_arm(arm, c.methods[m].command, sc.arm, sc.settle_band, false, sc.arm.robustness_rtol);
          r.settle_time[m] = ms.settle_time;
          r.residual_vibration[m] = ms.residual_vibration;
        } catch (const Error&) {
          // CVODE failed on this arm: this method's run stays NaN (counted as failed)
        }
      }
    } catch (const Error&) {
      // an invalid perturbed arm: the run stays NaN
    }
    d.runs.push_back(std::move(r));
    detail::report_progress(progress, "sweep", static_cast<long>(d.runs.size()),
                            (sc.sweep.runs - shard + shards - 1) / shards, static_cast<double>(k), t0);
  }
  d.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

Json arm_summary_json(const ArmComparison& c, const SweepData* sweep, const std::string& app) {
  const auto& sc = c.scenario;
  const ArmSpec& a = sc.arm;
  Json j;
  j["app"] = app;
  j["scenario"] = sc.name;
  j["flexinv_version"] = flexinv::version();
  j["schema"] = scenario_schema().version;
  j["description"] = sc.description;
  j["settle_band"] = sc.settle_band;
  j["arm"] = Json{{"start", vec(a.start)},
                  {"end", vec(a.end)},
                  {"F_P", vec(VectorXd(a.F_P.diagonal()))},
                  {"F_D", vec(VectorXd(a.F_D.diagonal()))},
                  {"measure", a.measure == sim::JointMeasure::collocated ? "collocated" : "coordinates"},
                  {"design_frequency_hz", vec(a.design.frequency_hz)},
                  {"design_damping_ratio", vec(a.design.damping_ratio)},
                  {"true_frequency_hz", vec(a.true_arm.frequency_hz)},
                  {"true_damping_ratio", vec(a.true_arm.damping_ratio)},
                  {"true_frequency_scale", a.true_frequency_scale},
                  {"true_damping_scale", a.true_damping_scale},
                  {"simulations", c.simulations}};
  j["limits"] = Json{{"velocity", vec(a.velocity)}, {"acceleration", vec(a.acceleration)}, {"jerk", vec(a.jerk)},
                     {"torque", vec(a.torque)}};
  Json modes = Json::array();
  for (const auto& m : sc.modes) modes.push_back(Json{{"omega", m.omega}, {"zeta", m.zeta}, {"hz", m.omega / (2 * M_PI)}});
  j["design_modes"] = modes;
  j["design_modes_source"] = sc.modes_source;
  try {  // the same linearization at the end configuration: how far the modes move along the path
    Json me = Json::array();
    for (const auto& m : arm_design_modes(*c.models->design, a.end, a.F_P, a.F_D, a.measure))
      me.push_back(Json{{"omega", m.omega}, {"zeta", m.zeta}, {"hz", m.omega / (2 * M_PI)}});
    j["linearized_modes_at_end"] = me;
  } catch (const Error&) {
    j["linearized_modes_at_end"] = nullptr;
  }
  Json shapers = Json::object();
  for (const auto& s : c.shapers) {
    Json e;
    e["times_s"] = s.design.shaper.times;
    e["amplitudes"] = s.design.shaper.amplitudes;
    e["insensitivity"] = s.insensitivity.front().width();
    Json per = Json::array();
    for (const auto& ins : s.insensitivity) per.push_back(Json{{"lo", ins.lo}, {"hi", ins.hi}, {"width", ins.width()}});
    e["insensitivity_per_mode"] = per;
    e["duration_s"] = s.design.shaper.duration();
    e["status"] = s.design.status == shaping::DesignStatus::solved
                      ? "solved"
                      : s.design.status == shaping::DesignStatus::fallback ? "fallback" : "failed";
    if (!s.design.message.empty()) e["message"] = s.design.message;
    shapers[shaping::name(s.type)] = e;
  }
  j["shapers"] = shapers;
  Json methods = Json::object();
  for (const auto& m : c.methods) {
    const auto& cm = m.command;
    Json e;
    e["settle_time_s"] = num(m.on_true.settle_time);
    e["move_start_s"] = m.on_true.move_start;
    e["command_end_s"] = m.on_true.command_end;
    e["settled_at_s"] = num(m.on_true.move_start + m.on_true.settle_time);
    e["residual_vibration"] = m.on_true.residual_vibration;
    e["peak_velocity"] = vec(cm.peak_velocity);
    e["peak_acceleration"] = vec(cm.peak_acceleration);
    e["peak_jerk"] = vec(cm.peak_jerk);
    e["peak_input"] = vec(m.on_true.peak_torque);
    e["reference_within_limits"] = cm.reference_within_limits;
    e["reference_jump_rad"] = cm.reference_jump;
    e["torque_within_bound"] = m.on_true.torque_within_bound;
    e["limits_respected"] = cm.reference_within_limits && m.on_true.torque_within_bound;
    e["peaks_exact"] = cm.kinematics_exact;
    e["time_optimality"] = cm.time_optimality;
    e["command_duration_s"] = cm.duration;
    if (cm.motion_time > 0) {
      e["motion_time_s"] = cm.motion_time;
      e["stop_reason"] = cm.status;
      e["iterations"] = cm.iterations;
      e["search_solves"] = cm.search_solves;
    }
    e["cvode_steps"] = m.on_true.steps;
    e["cvode_wall_time_s"] = m.on_true.wall_time_s;
    e["design_arm"] = Json{{"settle_time_s", num(m.on_design.settle_time)},
                           {"residual_vibration", m.on_design.residual_vibration},
                           {"peak_input", vec(m.on_design.peak_torque)}};
    e["robustness"] = Json{{"frequency_scale", c.frequency_scales},
                           {"residual_vibration", vec(m.frequency_residual)},
                           {"insensitivity", m.frequency_insensitivity.width()},
                           {"insensitivity_interval", {m.frequency_insensitivity.lo, m.frequency_insensitivity.hi}},
                           {"damping_scale", c.damping_scales},
                           {"damping_residual_vibration", vec(m.damping_residual)}};
    methods[cm.name] = e;
  }
  j["methods"] = methods;
  j["units"] = Json{{"start", "rad"}, {"end", "rad"}, {"settle_time_s", "s"},
                    {"residual_vibration", "1 (max over the tips, relative to each tip's move)"},
                    {"peak_velocity", "rad/s per joint (joint reference)"},
                    {"peak_acceleration", "rad/s^2 per joint"}, {"peak_jerk", "rad/s^3 per joint"},
                    {"peak_input", "N m per joint (applied torque on the true arm)"},
                    {"F_P", "N m/rad"}, {"F_D", "N m s/rad"}};
  j["notes"] = c.notes;
  j["robustness_tolerance"] = sc.robustness.tolerance;
  j["robustness_note"] =
      "frequency scale k: every flexible frequency of the true arm x k (modal stiffness x k^2, unit modal mass); "
      "damping scale: every modal damping ratio x k; insensitivity from the sampled curve, crossings by linear "
      "interpolation between grid points";
  j["wall_time_s"] = c.wall_time_s;
  j["commands_wall_time_s"] = c.commands_wall_time_s;
  if (sweep) j["sweep"] = sweep_summary_json(*sweep, sc.sweep);
  return j;
}

void write_arm_outputs(const ArmComparison& c, const SweepData* sweep, const std::string& app, const std::string& dir) {
  io::OutputFolder out(dir);
  write_arm_outputs(c, sweep, app, out);
  out.commit();
}

void write_arm_outputs(const ArmComparison& c, const SweepData* sweep, const std::string& app, io::OutputFolder& out) {
  io::write_json(out.path("summary.json"), arm_summary_json(c, sweep, app));
  const ArmSpec& a = c.scenario.arm;
  double t0 = 0, t1 = 0;
  for (const auto& m : c.methods) {
    t0 = std::min(t0, m.command.move_start);
    t1 = std::max(t1, m.command.command_end);
  }
  t1 += a.tail;
  const Eigen::Index K = Eigen::Index(std::ceil((t1 - t0) / a.output_step)) + 1;
  const VectorXd grid = VectorXd::LinSpaced(K, t0, t1);
  const Eigen::Index n = a.start.size();
  std::vector<std::string> header{"t [s]"};
  std::vector<VectorXd> cols{grid};
  for (const auto& m : c.methods) {
    const ArmCommand& cmd = m.command;
    Eigen::Index first = 0;
    while (first < K && grid[first] < cmd.move_start) ++first;
    VectorXd ts = grid.tail(K - first);
    if (ts.size() == 0 || ts[0] > cmd.move_start) {  // start the run at the command's own start
      VectorXd t2(ts.size() + 1);
      t2 << cmd.move_start, ts;
      ts = t2;
    }
    sim::InitialState x0 = cmd.x0;
    x0.t0 = cmd.move_start;
    const sim::Trajectory tr = sim::simulate(*c.models->true_arm, cmd.loop, x0, ts, a.cvode);
    const Eigen::Index off = ts.size() - (K - first);  // 1 when the start was prepended
    for (Eigen::Index i = 0; i < n; ++i) {
      VectorXd y(K), th(K), tau(K);
      for (Eigen::Index k = 0; k < K; ++k) {
        if (k < first) {
          y[k] = tr.y(i, 0);
          tau[k] = 0;
        } else {
          y[k] = tr.y(i, k - first + off);
          tau[k] = tr.u(i, k - first + off);
        }
        th[k] = cmd.loop.theta_d(grid[k])[i];
      }
      const std::string s = std::to_string(i + 1);
      header.push_back("y" + s + "_true_" + cmd.name + " [rad]");
      cols.push_back(y);
      header.push_back("theta" + s + "_d_" + cmd.name + " [rad]");
      cols.push_back(th);
      header.push_back("tau" + s + "_" + cmd.name + " [N m]");
      cols.push_back(tau);
    }
  }
  io::write_csv(out.path("responses.csv"), header, cols);
  auto curve = [&](const std::string& file, const std::string& xname, const std::vector<double>& x,
                   std::vector<double> ArmMethodReport::*field) {
    std::vector<std::string> h{xname + " [1]"};
    std::vector<VectorXd> cc{Eigen::Map<const VectorXd>(x.data(), Eigen::Index(x.size()))};
    for (const auto& m : c.methods) {
      h.push_back(m.command.name + " [1]");
      const auto& v = m.*field;
      cc.push_back(Eigen::Map<const VectorXd>(v.data(), Eigen::Index(v.size())));
    }
    io::write_csv(out.path(file), h, cc);
  };
  curve("robustness_frequency.csv", "frequency_scale", c.frequency_scales, &ArmMethodReport::frequency_residual);
  curve("robustness_damping.csv", "damping_scale", c.damping_scales, &ArmMethodReport::damping_residual);
  if (sweep) write_sweep_csv(out.path("sweep_runs.csv"), *sweep);
}

}  // namespace flexinv::compare
