// CVODE glue of flexinv::sim::integrate (SUNDIALS 6.x API with a SUNContext).
// Every SUNDIALS object is owned by an RAII holder; every negative flag becomes
// a SolverError naming the function, the flag and the time.

#include "flexinv/sim/cvode.hpp"

#include "flexinv/error.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <string>

namespace flexinv::sim {

std::string to_string(Method m) {
  switch (m) {
    case Method::bdf:
      return "bdf";
    case Method::adams:
      return "adams";
  }
  return "unknown";
}

std::string to_string(NonlinearSolver s) {
  switch (s) {
    case NonlinearSolver::newton:
      return "newton";
    case NonlinearSolver::fixed_point:
      return "fixed_point";
  }
  return "unknown";
}

std::string to_string(JacobianMode m) {
  switch (m) {
    case JacobianMode::exact:
      return "exact";
    case JacobianMode::finite_difference:
      return "finite_difference";
  }
  return "unknown";
}

void CvodeSettings::validate() const {
  flexinv::detail::require(method == Method::bdf || method == Method::adams,
                  "CvodeSettings.method must be Method::bdf or Method::adams (got ",
                  static_cast<int>(method), ")");
  flexinv::detail::require(std::isfinite(rtol) && rtol > 0.0, "CvodeSettings.rtol must be > 0 (got ", rtol,
                  "); use e.g. 1e-8");
  flexinv::detail::require(std::isfinite(atol) && atol > 0.0, "CvodeSettings.atol must be > 0 (got ", atol,
                  "); use e.g. 1e-10");
  flexinv::detail::require(max_steps > 0, "CvodeSettings.max_steps must be > 0 (got ", max_steps,
                  "); use e.g. 100000");
  flexinv::detail::require(std::isfinite(initial_step) && initial_step >= 0.0,
                  "CvodeSettings.initial_step must be >= 0 (got ", initial_step,
                  "); use 0 to let CVODE choose");
  flexinv::detail::require(std::isfinite(max_step) && max_step >= 0.0,
                  "CvodeSettings.max_step must be >= 0 (got ", max_step, "); use 0 for no limit");
  const int order_cap = method == Method::bdf ? 5 : 12;
  flexinv::detail::require(max_order >= 0 && max_order <= order_cap, "CvodeSettings.max_order must be in [0, ",
                  order_cap, "] for ", to_string(method), " (got ", max_order,
                  "); use 0 for CVODE's default");
  flexinv::detail::require(jacobian == JacobianMode::exact || jacobian == JacobianMode::finite_difference,
                           "CvodeSettings.jacobian must be JacobianMode::exact or "
                           "JacobianMode::finite_difference (got ",
                           static_cast<int>(jacobian), ")");
  flexinv::detail::require(
      nonlinear_solver == NonlinearSolver::newton || nonlinear_solver == NonlinearSolver::fixed_point,
      "CvodeSettings.nonlinear_solver must be NonlinearSolver::newton or "
      "NonlinearSolver::fixed_point (got ",
      static_cast<int>(nonlinear_solver), ")");
  for (Eigen::Index i = 0; i < atol_per_state.size(); ++i)
    flexinv::detail::require(std::isfinite(atol_per_state(i)) && atol_per_state(i) > 0.0,
                             "CvodeSettings.atol_per_state[", i, "] must be > 0 (got ",
                             atol_per_state(i), "); use e.g. 1e-10, or leave atol_per_state empty");
  for (std::size_t i = 0; i < breakpoints.size(); ++i)
    flexinv::detail::require(std::isfinite(breakpoints[i]), "CvodeSettings.breakpoints[", i,
                             "] must be finite (got ", breakpoints[i], ")");
}

namespace detail {

void validate_time_grid(const char* name, const VectorXd& times, double t0) {
  flexinv::detail::require(std::isfinite(t0), name, ": initial time t0 must be finite (got ", t0,
                           ")");
  flexinv::detail::require(times.size() > 0, name,
                           ": the output time grid is empty; give at least one time >= t0 = ", t0);
  for (Eigen::Index k = 0; k < times.size(); ++k)
    flexinv::detail::require(std::isfinite(times(k)), name, ": output time ", k,
                             " must be finite (got ", times(k), ")");
  flexinv::detail::require(times(0) >= t0, name, ": the first output time must be >= t0 = ", t0,
                           " (got ", times(0), ")");
  for (Eigen::Index k = 1; k < times.size(); ++k)
    flexinv::detail::require(times(k) > times(k - 1), name,
                             ": output times must be strictly increasing (times(", k - 1,
                             ") = ", times(k - 1), ", times(", k, ") = ", times(k),
                             "); sort them and remove duplicates");
}

}  // namespace detail

namespace {

// RAII holders -------------------------------------------------------------
struct ContextHolder {
  SUNContext ctx = nullptr;
  ~ContextHolder() {
    if (ctx) SUNContext_Free(&ctx);
  }
};
struct VectorHolder {
  N_Vector v = nullptr;
  ~VectorHolder() {
    if (v) N_VDestroy(v);
  }
};
struct MatrixHolder {
  SUNMatrix m = nullptr;
  ~MatrixHolder() {
    if (m) SUNMatDestroy(m);
  }
};
struct NonlinSolHolder {
  SUNNonlinearSolver nls = nullptr;
  ~NonlinSolHolder() {
    if (nls) SUNNonlinSolFree(nls);
  }
};
struct LinSolHolder {
  SUNLinearSolver ls = nullptr;
  ~LinSolHolder() {
    if (ls) SUNLinSolFree(ls);
  }
};
struct CvodeHolder {
  void* mem = nullptr;
  ~CvodeHolder() {
    if (mem) CVodeFree(&mem);
  }
};

// Hot N_Vector operations on the serial vectors of one integration. CVODE
// does about 25 of them per step on a state of a few entries, so the call
// through N_VLinearSum_Serial's own dispatch is a visible part of a step.
// These write the serial vector's data directly and take exactly the same
// branches and arithmetic as SUNDIALS 6.4's nvector_serial.c (the special
// cases a = ±1, b = ±1, a = b, a = −b change the rounding), so results are
// bit for bit those of the stock operations (tests/sim/cvode.cpp checks a run
// against the stock vectors).
// The serial content directly (NV_DATA_S / NV_LENGTH_S): no call per access.
inline double* vdata(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype vlen(N_Vector v) { return NV_LENGTH_S(v); }

void fast_linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const sunindextype n = vlen(x);
  const double* xd = vdata(x);
  const double* yd = vdata(y);
  double* zd = vdata(z);
  const auto axpy = [n](double c, const double* u, double* w) {  // w += c u
    if (c == 1.0) {
      for (sunindextype i = 0; i < n; ++i) w[i] += u[i];
    } else if (c == -1.0) {
      for (sunindextype i = 0; i < n; ++i) w[i] -= u[i];
    } else {
      for (sunindextype i = 0; i < n; ++i) w[i] += c * u[i];
    }
  };
  if (b == 1.0 && z == y) return axpy(a, xd, zd);
  if (a == 1.0 && z == x) return axpy(b, yd, zd);
  if (a == 1.0 && b == 1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + yd[i];
    return;
  }
  if (bool t = (a == 1.0 && b == -1.0); t || (a == -1.0 && b == 1.0)) {
    const double* v1 = t ? yd : xd;
    const double* v2 = t ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = v2[i] - v1[i];
    return;
  }
  if (bool t = (a == 1.0); t || b == 1.0) {
    const double c = t ? b : a;
    const double* v1 = t ? yd : xd;
    const double* v2 = t ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = (c * v1[i]) + v2[i];
    return;
  }
  if (bool t = (a == -1.0); t || b == -1.0) {
    const double c = t ? b : a;
    const double* v1 = t ? yd : xd;
    const double* v2 = t ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = (c * v1[i]) - v2[i];
    return;
  }
  if (a == b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
    return;
  }
  if (a == -b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
    return;
  }
  for (sunindextype i = 0; i < n; ++i) zd[i] = (a * xd[i]) + (b * yd[i]);
}

void fast_scale(realtype c, N_Vector x, N_Vector z) {
  // Stock: z = x ⇒ x *= c; c = 1 copy; c = −1 negate; else c x: all equal c x bit for bit.
  const sunindextype n = vlen(x);
  const double* xd = vdata(x);
  double* zd = vdata(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
}

void fast_const(realtype c, N_Vector z) {
  const sunindextype n = vlen(z);
  double* zd = vdata(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

realtype fast_wrms_norm(N_Vector x, N_Vector w) {
  const sunindextype n = vlen(x);
  const double* xd = vdata(x);
  const double* wd = vdata(w);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  const double mean = sum / static_cast<double>(n);
  return mean <= 0.0 ? 0.0 : std::sqrt(mean);  // SUNRsqrt
}

// The error weights w_i = 1 / (rtol |y_i| + atol_i) of CVODE's scalar and
// vector tolerance modes (cvEwtSetSS / cvEwtSetSV: |y|, × rtol, + atol, 1/·),
// in one pass instead of four vector operations; −1 (CVODE then stops) if a
// denominator is not positive, as CVODE's own check.
struct Tolerances {
  double rtol = 0.0, atol = 0.0;
  const double* atol_per_state = nullptr;  // null: the scalar atol
};
// Data shared with the C callbacks.
struct CallbackData {
  const OdeRhs* f = nullptr;
  const OdeJacobian* jac = nullptr;
  VectorXd x, xdot;
  MatrixXd J;
  std::exception_ptr error;  // first exception thrown by f
  std::string last_message;  // last message of CVODE's error handler
  Tolerances tolerances;     // for error_weights
};

int error_weights(N_Vector y, N_Vector w, void* user_data) {
  const Tolerances* tol = &static_cast<const CallbackData*>(user_data)->tolerances;
  const sunindextype n = vlen(y);
  const double* yd = vdata(y);
  double* wd = vdata(w);
  for (sunindextype i = 0; i < n; ++i) {
    const double d = (tol->rtol * std::abs(yd[i])) + (tol->atol_per_state ? tol->atol_per_state[i] : tol->atol);
    if (d <= 0.0) return -1;
    wd[i] = 1.0 / d;
  }
  return 0;
}

int rhs_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    const auto n = static_cast<Eigen::Index>(N_VGetLength_Serial(y));
    data->x = Eigen::Map<const VectorXd>(N_VGetArrayPointer_Serial(y), n);
    data->xdot.setZero(n);
    (*data->f)(static_cast<double>(t), data->x, data->xdot);
    if (data->xdot.size() != n)
      throw DimensionError(flexinv::detail::message(
          "sim::integrate: the right-hand side resized xdot to ", data->xdot.size(),
          " entries, expected ", n, "; write into the given vector"));
    for (Eigen::Index i = 0; i < n; ++i)
      if (!std::isfinite(data->xdot(i)))
        return 1;  // recoverable: CVODE retries with a smaller step
    Eigen::Map<VectorXd>(N_VGetArrayPointer_Serial(ydot), n) = data->xdot;
    return 0;
  } catch (...) {
    if (!data->error) data->error = std::current_exception();
    return -1;  // non-recoverable: CVODE stops and returns CV_RHSFUNC_FAIL
  }
}

int jac_callback(realtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jm, void* user_data,
                 N_Vector, N_Vector, N_Vector) {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    const auto n = static_cast<Eigen::Index>(N_VGetLength_Serial(y));
    data->x = Eigen::Map<const VectorXd>(N_VGetArrayPointer_Serial(y), n);
    data->J.setZero(n, n);
    (*data->jac)(static_cast<double>(t), data->x, data->J);
    if (data->J.rows() != n || data->J.cols() != n)
      throw DimensionError(flexinv::detail::message(
          "sim::integrate: the Jacobian resized J to ", data->J.rows(), "x", data->J.cols(),
          ", expected ", n, "x", n, "; write into the given matrix"));
    if (!data->J.allFinite()) return 1;  // recoverable: CVODE retries with a smaller step
    // SUNDIALS dense matrices are column-major with leading dimension n.
    Eigen::Map<MatrixXd>(SUNDenseMatrix_Data(jm), n, n) = data->J;
    return 0;
  } catch (...) {
    if (!data->error) data->error = std::current_exception();
    return -1;
  }
}

void error_handler(int /*error_code*/, const char* module, const char* function, char* msg,
                   void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  data->last_message = std::string(module ? module : "CVODE") + "::" +
                       (function ? function : "?") + ": " + (msg ? msg : "");
}

std::string flag_name(long flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string s = name ? name : "unknown flag";
  std::free(name);
  return s;
}

// Throws SolverError if flag < 0.
void check(int flag, const char* function, double t, const CallbackData& data) {
  if (flag >= 0) return;
  std::string msg = flexinv::detail::message("sim::integrate: ", function, " failed with ",
                                             flag_name(flag), " (", flag, ") at t = ", t);
  if (!data.last_message.empty()) msg += " [" + data.last_message + "]";
  if (flag == CV_TOO_MUCH_WORK) msg += "; raise CvodeSettings.max_steps";
  if (flag == CV_TOO_MUCH_ACC) msg += "; loosen CvodeSettings.rtol/atol";
  if (flag == CV_ERR_FAILURE || flag == CV_CONV_FAILURE)
    msg += "; the problem may be unstable or stiffer than expected: check the model and gains";
  throw SolverError(msg);
}

void check_null(const void* p, const char* function) {
  if (!p)
    throw SolverError(flexinv::detail::message("sim::integrate: ", function,
                                               " returned NULL (out of memory?)"));
}

// Adds the counters CVODE holds now, minus those it held at the last restart.
struct Counters {
  long steps = 0, nfe = 0, nfe_ls = 0, nje = 0, netf = 0, nni = 0, ncfn = 0;
};
Counters read_counters(void* mem, double t, const CallbackData& data, bool linear_solver) {
  Counters c;
  check(CVodeGetNumSteps(mem, &c.steps), "CVodeGetNumSteps", t, data);
  check(CVodeGetNumRhsEvals(mem, &c.nfe), "CVodeGetNumRhsEvals", t, data);
  if (linear_solver) {  // the CVLS counters exist only with a linear solver
    check(CVodeGetNumLinRhsEvals(mem, &c.nfe_ls), "CVodeGetNumLinRhsEvals", t, data);
    check(CVodeGetNumJacEvals(mem, &c.nje), "CVodeGetNumJacEvals", t, data);
  }
  check(CVodeGetNumErrTestFails(mem, &c.netf), "CVodeGetNumErrTestFails", t, data);
  check(CVodeGetNumNonlinSolvIters(mem, &c.nni), "CVodeGetNumNonlinSolvIters", t, data);
  check(CVodeGetNumNonlinSolvConvFails(mem, &c.ncfn), "CVodeGetNumNonlinSolvConvFails", t, data);
  return c;
}
void accumulate(CvodeStatistics& s, const Counters& now, const Counters& base) {
  s.steps += now.steps - base.steps;
  s.rhs_evaluations += (now.nfe - base.nfe) + (now.nfe_ls - base.nfe_ls);
  s.jacobian_evaluations += now.nje - base.nje;
  s.error_test_failures += now.netf - base.netf;
  s.nonlinear_iterations += now.nni - base.nni;
  s.nonlinear_failures += now.ncfn - base.ncfn;
}

}  // namespace

CvodeResult integrate(const OdeRhs& f, double t0, const VectorXd& x0, const VectorXd& times,
                      const CvodeSettings& settings) {
  return integrate(f, OdeJacobian(), t0, x0, times, settings);
}

CvodeResult integrate(const OdeRhs& f, const OdeJacobian& jac, double t0, const VectorXd& x0,
                      const VectorXd& times, const CvodeSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  flexinv::detail::require(static_cast<bool>(f), "sim::integrate: the right-hand side f is empty");
  flexinv::detail::require(x0.size() > 0, "sim::integrate: x0 is empty; give the initial state");
  flexinv::detail::require_all_finite("sim::integrate: x0", x0);
  detail::validate_time_grid("sim::integrate", times, t0);
  if (settings.atol_per_state.size() != 0)
    flexinv::detail::require_size("sim::integrate: CvodeSettings.atol_per_state",
                                  settings.atol_per_state.size(), x0.size(),
                                  "one absolute tolerance per state, or leave it empty");

  const auto n = static_cast<sunindextype>(x0.size());
  CallbackData data;
  data.f = &f;

  ContextHolder ctx;
  if (SUNContext_Create(nullptr, &ctx.ctx) != 0 || !ctx.ctx)
    throw SolverError("sim::integrate: SUNContext_Create failed");
  VectorHolder y;
  y.v = N_VNew_Serial(n, ctx.ctx);
  check_null(y.v, "N_VNew_Serial");
  Eigen::Map<VectorXd>(N_VGetArrayPointer_Serial(y.v), x0.size()) = x0;
  // Every vector CVODE clones from y inherits these operations (see fast_linear_sum).
  y.v->ops->nvlinearsum = fast_linear_sum;
  y.v->ops->nvscale = fast_scale;
  y.v->ops->nvconst = fast_const;
  y.v->ops->nvwrmsnorm = fast_wrms_norm;

  CvodeHolder cv;
  cv.mem = CVodeCreate(settings.method == Method::bdf ? CV_BDF : CV_ADAMS, ctx.ctx);
  check_null(cv.mem, "CVodeCreate");
  check(CVodeSetErrHandlerFn(cv.mem, error_handler, &data), "CVodeSetErrHandlerFn", t0, data);
  check(CVodeInit(cv.mem, rhs_callback, t0, y.v), "CVodeInit", t0, data);
  check(CVodeSetUserData(cv.mem, &data), "CVodeSetUserData", t0, data);
  // rtol |y| + atol (scalar or per state) through error_weights: the weights
  // of CVodeSStolerances / CVodeSVtolerances, bit for bit, in one pass.
  data.tolerances.rtol = settings.rtol;
  data.tolerances.atol = settings.atol;
  if (settings.atol_per_state.size() != 0) data.tolerances.atol_per_state = settings.atol_per_state.data();
  check(CVodeWFtolerances(cv.mem, error_weights), "CVodeWFtolerances", t0, data);

  const bool with_ls = settings.nonlinear_solver == NonlinearSolver::newton;
  MatrixHolder a;
  LinSolHolder ls;
  NonlinSolHolder nls;
  if (settings.nonlinear_solver == NonlinearSolver::newton) {
    a.m = SUNDenseMatrix(n, n, ctx.ctx);
    check_null(a.m, "SUNDenseMatrix");
    ls.ls = SUNLinSol_Dense(y.v, a.m, ctx.ctx);
    check_null(ls.ls, "SUNLinSol_Dense");
    check(CVodeSetLinearSolver(cv.mem, ls.ls, a.m), "CVodeSetLinearSolver", t0, data);
    if (jac && settings.jacobian == JacobianMode::exact) {
      data.jac = &jac;
      check(CVodeSetJacFn(cv.mem, jac_callback), "CVodeSetJacFn", t0, data);
    }
  } else {
    nls.nls = SUNNonlinSol_FixedPoint(y.v, 0, ctx.ctx);
    check_null(nls.nls, "SUNNonlinSol_FixedPoint");
    check(CVodeSetNonlinearSolver(cv.mem, nls.nls), "CVodeSetNonlinearSolver", t0, data);
  }

  check(CVodeSetMaxNumSteps(cv.mem, settings.max_steps), "CVodeSetMaxNumSteps", t0, data);
  if (settings.initial_step > 0)
    check(CVodeSetInitStep(cv.mem, settings.initial_step), "CVodeSetInitStep", t0, data);
  if (settings.max_step > 0)
    check(CVodeSetMaxStep(cv.mem, settings.max_step), "CVodeSetMaxStep", t0, data);
  if (settings.max_order > 0)
    check(CVodeSetMaxOrd(cv.mem, settings.max_order), "CVodeSetMaxOrd", t0, data);

  CvodeResult result;
  result.t = times;
  result.x.resize(x0.size(), times.size());
  auto& stats = result.stats;
  realtype t_reached = t0;
  double t_now = t0;        // where the state y.v is
  bool started = false;     // CVode has been called since the last (re)initialization
  Counters base;            // counters at the last restart
  const double t_last = times(times.size() - 1);
  const double t_beyond = t_last + 1.0 + std::abs(t_last - t0);
  // Two times closer than a few rounding units are the same time: CVODE
  // refuses to integrate over such a gap (CV_TOO_CLOSE), and the state moves
  // by |ẋ| × 1e-16 s across it.
  auto same_time = [](double a, double b) {
    return std::abs(a - b) <= 16.0 * std::numeric_limits<double>::epsilon() *
                                  std::max(std::abs(a), std::abs(b));
  };
  // Breakpoints strictly inside (t0, t_last), sorted, without duplicates.
  std::vector<double> bps;
  for (double b : settings.breakpoints)
    if (b > t0 && b < t_last && !same_time(b, t0) && !same_time(b, t_last)) bps.push_back(b);
  std::sort(bps.begin(), bps.end());
  bps.erase(std::unique(bps.begin(), bps.end(), same_time), bps.end());
  std::size_t ib = 0;  // next breakpoint
  // CVODE's stop time is always the next breakpoint: in CV_NORMAL mode it
  // steps beyond an output time and interpolates back, so a stop time set
  // only when the output loop reaches the breakpoint may already be behind
  // it (CV_ILL_INPUT). CVODE 6.4 keeps the stop time through CVodeReInit
  // and has no CVodeClearStopTime: after the last breakpoint it is moved
  // beyond the last output time.
  auto arm_stop = [&](double t_at) {
    check(CVodeSetStopTime(cv.mem, ib < bps.size() ? bps[ib] : t_beyond), "CVodeSetStopTime", t_at,
          data);
  };
  if (!bps.empty()) arm_stop(t0);
  auto advance = [&](double tout) {
    const int flag = CVode(cv.mem, tout, y.v, &t_reached, CV_NORMAL);
    if (data.error) std::rethrow_exception(data.error);
    check(flag, "CVode", static_cast<double>(t_reached), data);
    started = true;
    t_now = tout;
  };
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const double tout = times(k);
    // Stop exactly at every breakpoint in (t_now, tout], then restart there.
    while (ib < bps.size() && (bps[ib] <= tout || same_time(bps[ib], tout))) {
      const double b = bps[ib++];
      if (same_time(b, t_now))
        t_now = b;  // an output time just before b left the state there
      else
        advance(b);
      accumulate(stats, read_counters(cv.mem, b, data, with_ls), base);
      check(CVodeReInit(cv.mem, b, y.v), "CVodeReInit", b, data);
      ++stats.restarts;
      arm_stop(b);
      base = read_counters(cv.mem, b, data, with_ls);
      started = false;
    }
    if (tout > t_now && !same_time(tout, t_now)) advance(tout);
    result.x.col(k) = Eigen::Map<const VectorXd>(N_VGetArrayPointer_Serial(y.v), x0.size());
  }
  if (started) {
    accumulate(stats, read_counters(cv.mem, t_now, data, with_ls), base);
    realtype h = 0;
    check(CVodeGetLastStep(cv.mem, &h), "CVodeGetLastStep", t_now, data);
    stats.last_step = static_cast<double>(h);
  }
  stats.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace flexinv::sim
