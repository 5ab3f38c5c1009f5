// CVODE glue of flexinv::sim::integrate (SUNDIALS 6.x API with a SUNContext).
// Every SUNDIALS object is owned by an RAII holder; every negative flag becomes
// a SolverError naming the function, the flag and the time.

#include "flexinv/sim/cvode.hpp"

#include "flexinv/error.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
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

// Data shared with the C callbacks.
struct CallbackData {
  const OdeRhs* f = nullptr;
  VectorXd x, xdot;
  std::exception_ptr error;  // first exception thrown by f
  std::string last_message;  // last message of CVODE's error handler
};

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

}  // namespace

CvodeResult integrate(const OdeRhs& f, double t0, const VectorXd& x0, const VectorXd& times,
                      const CvodeSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  flexinv::detail::require(static_cast<bool>(f), "sim::integrate: the right-hand side f is empty");
  flexinv::detail::require(x0.size() > 0, "sim::integrate: x0 is empty; give the initial state");
  flexinv::detail::require_all_finite("sim::integrate: x0", x0);
  detail::validate_time_grid("sim::integrate", times, t0);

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

  CvodeHolder cv;
  cv.mem = CVodeCreate(settings.method == Method::bdf ? CV_BDF : CV_ADAMS, ctx.ctx);
  check_null(cv.mem, "CVodeCreate");
  check(CVodeSetErrHandlerFn(cv.mem, error_handler, &data), "CVodeSetErrHandlerFn", t0, data);
  check(CVodeInit(cv.mem, rhs_callback, t0, y.v), "CVodeInit", t0, data);
  check(CVodeSStolerances(cv.mem, settings.rtol, settings.atol), "CVodeSStolerances", t0, data);
  check(CVodeSetUserData(cv.mem, &data), "CVodeSetUserData", t0, data);

  MatrixHolder a;
  a.m = SUNDenseMatrix(n, n, ctx.ctx);
  check_null(a.m, "SUNDenseMatrix");
  LinSolHolder ls;
  ls.ls = SUNLinSol_Dense(y.v, a.m, ctx.ctx);
  check_null(ls.ls, "SUNLinSol_Dense");
  check(CVodeSetLinearSolver(cv.mem, ls.ls, a.m), "CVodeSetLinearSolver", t0, data);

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
  realtype t_reached = t0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    if (times(k) == t0) {
      result.x.col(k) = x0;
      continue;
    }
    const int flag = CVode(cv.mem, times(k), y.v, &t_reached, CV_NORMAL);
    if (data.error) std::rethrow_exception(data.error);
    check(flag, "CVode", static_cast<double>(t_reached), data);
    result.x.col(k) = Eigen::Map<const VectorXd>(N_VGetArrayPointer_Serial(y.v), x0.size());
  }

  auto& s = result.stats;
  long nfe = 0, nfe_ls = 0;
  if (times(times.size() - 1) > t0) {
    check(CVodeGetNumSteps(cv.mem, &s.steps), "CVodeGetNumSteps", t_reached, data);
    check(CVodeGetNumRhsEvals(cv.mem, &nfe), "CVodeGetNumRhsEvals", t_reached, data);
    check(CVodeGetNumLinRhsEvals(cv.mem, &nfe_ls), "CVodeGetNumLinRhsEvals", t_reached, data);
    check(CVodeGetNumJacEvals(cv.mem, &s.jacobian_evaluations), "CVodeGetNumJacEvals", t_reached,
          data);
    check(CVodeGetNumErrTestFails(cv.mem, &s.error_test_failures), "CVodeGetNumErrTestFails",
          t_reached, data);
    check(CVodeGetNumNonlinSolvIters(cv.mem, &s.nonlinear_iterations),
          "CVodeGetNumNonlinSolvIters", t_reached, data);
    check(CVodeGetNumNonlinSolvConvFails(cv.mem, &s.nonlinear_failures),
          "CVodeGetNumNonlinSolvConvFails", t_reached, data);
    realtype h = 0;
    check(CVodeGetLastStep(cv.mem, &h), "CVodeGetLastStep", t_reached, data);
    s.last_step = static_cast<double>(h);
  }
  s.rhs_evaluations = nfe + nfe_ls;
  s.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace flexinv::sim
