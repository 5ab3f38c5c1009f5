// Jetto, Orsini & Romagnoli, "Constrained optimal end-effector positioning
// using pseudo-inversion and B-splines": the pseudo-inverter (design matrices
// built once, transitions solved many times), UA and CA, set-point switching,
// the servo design that makes the closed loop, and the box solver.
#include "bindings.hpp"

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
#include "flexinv/lti/balance.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/opt/box_lsq.hpp"
#include "flexinv/traj/scurve.hpp"
#include "flexinv/traj/transition.hpp"

#include <nanobind/stl/function.h>

#include <functional>

namespace flexinv::python {

using namespace flexinv::inversion;
using SS = lti::StateSpace<double>;

namespace {

/// A desired output path y_d on [0, transition_time] (t_s of eq. (18)) reaching y_final, then constant. The
/// C++ paths (S-curve, transition polynomial) run without the GIL; a Python
/// callable takes the GIL for each evaluation.
struct DesiredPath {
  std::function<double(double)> y;
  double transition_time = 0;
  double y_final = 0;
  double y0 = 0;
};

// --- result types, bound in this one place
void bind_results(nb::module_& m) {
  nb::enum_<opt::BoxLsqStatus>(m, "BoxLsqStatus")
      .value("OPTIMAL", opt::BoxLsqStatus::optimal)
      .value("MAX_ITERATIONS", opt::BoxLsqStatus::max_iterations)
      .value("STUCK_FACTORIZATION", opt::BoxLsqStatus::stuck_factorization)
      .value("RANK_DEFICIENT", opt::BoxLsqStatus::rank_deficient)
      .value("CYCLING", opt::BoxLsqStatus::cycling)
      .value("REFINEMENT_CLIPPED", opt::BoxLsqStatus::refinement_clipped)
      .value("INACCURATE", opt::BoxLsqStatus::inaccurate);
  using BR = opt::BoxLsqResult<double>;
  nb::class_<BR>(m, "BoxLsqResult", "Outcome of a box-constrained least-squares solve.")
      .def_ro("x", &BR::x, "the solution, always inside the box")
      .def_ro("status", &BR::status)
      .def_ro("message", &BR::message)
      .def_ro("iterations", &BR::iterations)
      .def_ro("guess_iterations", &BR::guess_iterations)
      .def_ro("refinement_clipped", &BR::refinement_clipped)
      .def_ro("kkt_residual", &BR::kkt_residual)
      .def_ro("kkt_scale", &BR::kkt_scale)
      .def_ro("objective", &BR::objective, "‖D x − b‖²")
      .def_ro("wall_time_s", &BR::wall_time_s);

  nb::enum_<opt::LinearIneqStatus>(m, "LinearIneqStatus")
      .value("OPTIMAL", opt::LinearIneqStatus::optimal)
      .value("INFEASIBLE", opt::LinearIneqStatus::infeasible)
      .value("MAX_ITERATIONS", opt::LinearIneqStatus::max_iterations)
      .value("DEPENDENT", opt::LinearIneqStatus::dependent);
  using LR = opt::LinearIneqResult<double>;
  nb::class_<LR>(m, "LinearIneqResult", "Outcome of the inequality-constrained least-squares solve.")
      .def_ro("x", &LR::x)
      .def_ro("status", &LR::status)
      .def_ro("message", &LR::message)
      .def_ro("iterations", &LR::iterations)
      .def_ro("active", &LR::active)
      .def_ro("active_side", &LR::active_side)
      .def_ro("multipliers", &LR::multipliers)
      .def_ro("max_violation", &LR::max_violation)
      .def_ro("stationarity", &LR::stationarity)
      .def_ro("objective", &LR::objective)
      .def_ro("wall_time_s", &LR::wall_time_s);

  using PS = PseudoSolution<double>;
  nb::enum_<PseudoStatus>(m, "PseudoStatus", "How PseudoInverter.solve ended.")
      .value("SOLVED", PseudoStatus::solved)
      .value("SOLVER_LIMITED", PseudoStatus::solver_limited)
      .value("INFEASIBLE", PseudoStatus::infeasible);
  nb::class_<PS>(m, "PseudoSolution", "One solved transition (Jetto, Orsini & Romagnoli eqs. (29)–(35)).")
      .def_ro("status", &PS::status, "how the solve ended")
      .def_ro("message", &PS::message, "empty when solved; otherwise what limited it and what to do")
      .def("ok", &PS::ok, "True when status is SOLVED")
      .def_ro("iterations", &PS::iterations, "active-set changes of the least-squares solve")
      .def_ro("wall_time_s", &PS::wall_time_s, "wall time of solve() (s)")
      .def_ro("c_r", &PS::c_r, "control points of the reference r_t")
      .def_ro("c_u", &PS::c_u, "control points of û_t (empty for UA)")
      .def_ro("r_ss", &PS::r_ss, "r̃ applied after t_t")
      .def_ro("u_ss", &PS::u_ss, "ũ = W_ru(0) r̃ (eq. (21))")
      .def_ro("cost", &PS::cost)
      .def_ro("tracking_cost", &PS::tracking_cost)
      .def_ro("effort_bound", &PS::effort_bound)
      .def_ro("box", &PS::box, "box solver outcome (UA, CA with control-point bounds)")
      .def_ro("ineq", &PS::ineq, "inequality solver outcome (CA with sample bounds)")
      .def_ro("max_abs_u", &PS::max_abs_u)
      .def_ro("u_violation", &PS::u_violation)
      .def_ro("max_abs_uhat", &PS::max_abs_uhat)
      .def_ro("uhat_violation", &PS::uhat_violation)
      .def_ro("rhs_wall_time_s", &PS::rhs_wall_time_s)
      .def_ro("solve_wall_time_s", &PS::solve_wall_time_s)
      .def("reference", [](const PS& s, const VectorXd& t) {
             const auto r = s.reference();
             VectorXd out(t.size());
             for (Eigen::Index i = 0; i < t.size(); ++i) out[i] = r.value(t[i])(0);
             return out;
           }, nb::arg("t"), "r(t) at the times t: the spline on [0, t_t], r̃ after.");

  using PT = PseudoTrace<double>;
  nb::class_<PT>(m, "PseudoTrace", "The closed loop driven by a solution's r(t), exact on a grid.")
      .def_ro("times", &PT::times)
      .def_ro("r", &PT::r)
      .def_ro("y", &PT::y)
      .def_ro("u", &PT::u)
      .def_ro("u_hat", &PT::u_hat)
      .def_ro("x_end", &PT::x_end);

  using SG = SetpointSegment<double>;
  nb::class_<SG>(m, "SetpointSegment", "One transition of a set-point sequence (Remark 1).")
      .def_ro("t_start", &SG::t_start)
      .def_ro("from_value", &SG::from)
      .def_ro("to_value", &SG::to)
      .def_ro("x_start", &SG::x_start)
      .def_ro("solution", &SG::solution)
      .def_ro("compute_time_s", &SG::compute_time_s);

  using SD = lti::ServoDesign<double>;
  nb::class_<SD>(m, "ServoDesign", "State feedback + error integrator: the closed loop r → (y, u).")
      .def_ro("K", &SD::K)
      .def_ro("K_state", &SD::K_state)
      .def_ro("k_integral", &SD::k_integral)
      .def_ro("closed_loop", &SD::closed_loop)
      .def_ro("r_to_y", &SD::r_to_y)
      .def_ro("r_to_u", &SD::r_to_u);
}

}  // namespace

void bind_jetto(nb::module_& m) {
  bind_results(m);

  nb::class_<DesiredPath>(m, "DesiredPath", "A desired output y_d(t) on [0, transition_time] reaching y_final.")
      .def_static("s_curve",
                  [](double a, double b, double y0, double y_final) {
                    const traj::SCurve<double> s(a, b, y0, y_final);
                    return DesiredPath{[s](double t) { return s(t); }, s.b, y_final, y0};
                  },
                  nb::arg("a"), nb::arg("b"), nb::arg("y0"), nb::arg("y_final"),
                  "The S-curve of Jetto, Orsini & Romagnoli section V between t = a and t = b.")
      .def_static("transition",
                  [](int order, double y0, double y_final, double tau) {
                    const traj::TransitionPolynomial<double> p(order, y_final - y0, tau);
                    return DesiredPath{[p, y0](double t) { return y0 + p(t); }, tau, y_final, y0};
                  },
                  nb::arg("order"), nb::arg("y0"), nb::arg("y_final"), nb::arg("tau"),
                  "y0 + the transition polynomial of order l from y0 to y_final in τ.")
      .def_static("from_callable",
                  [](nb::callable f, double transition_time, double y_final) {
                    auto held = std::make_shared<nb::callable>(std::move(f));
                    return DesiredPath{[held](double t) {
                                         nb::gil_scoped_acquire acquire;
                                         return nb::cast<double>((*held)(t));
                                       },
                                       transition_time, y_final, 0.0};
                  },
                  nb::arg("f"), nb::arg("transition_time"), nb::arg("y_final"),
                  "Any Python function y_d(t) (slower: it holds the GIL for every call).")
      .def("__call__", [](const DesiredPath& d, const VectorXd& t) {
             VectorXd out(t.size());
             for (Eigen::Index i = 0; i < t.size(); ++i) out[i] = d.y(t[i]);
             return out;
           }, nb::arg("t"))
      .def_ro("transition_time", &DesiredPath::transition_time, "end of the transition t_s of eq. (18) (s)")
      .def_ro("y_final", &DesiredPath::y_final)
      .def_ro("y0", &DesiredPath::y0);

  m.def("balance_plant",
        [](const SS& raw) {
          MatrixXd a = raw.A;
          const VectorXd d = lti::balance(a);
          return SS(a, d.cwiseInverse().asDiagonal() * raw.B, raw.C * d.asDiagonal(), raw.D);
        },
        nb::arg("plant"), "The plant in balanced coordinates (an exact similarity by powers of two).");
  m.def("servo_design",
        [](const SS& plant, const CVector<double>& poles) { return lti::servo_design(plant, poles); },
        nb::arg("plant"), nb::arg("poles"),
        "State feedback + error integrator placing the n + 1 closed-loop poles (conjugate pairs).");

  nb::enum_<Approach>(m, "Approach", "UA or CA of Jetto, Orsini & Romagnoli.")
      .value("UNCONSTRAINED", Approach::unconstrained)
      .value("CONSTRAINED", Approach::constrained);
  nb::enum_<EffortBound>(m, "EffortBound", "Which effort constraint CA enforces.")
      .value("CONTROL_POINTS", EffortBound::control_points)
      .value("SAMPLES", EffortBound::samples);
  nb::enum_<PseudoFactorization>(m, "PseudoFactorization",
                                            "How CA factors D^T D: AUTOMATIC (staged from 160 control points), "
                                            "DENSE (O(l^3)) or STAGED (time windows, O(l^2 n)).")
      .value("AUTOMATIC", PseudoFactorization::automatic)
      .value("DENSE", PseudoFactorization::dense)
      .value("STAGED", PseudoFactorization::staged);

  using BS = opt::BoxLsqSettings<double>;
  nb::class_<BS>(m, "BoxLsqSettings")
      .def(nb::init<>())
      .def_rw("max_iterations", &BS::max_iterations)
      .def_rw("kkt_tolerance", &BS::kkt_tolerance)
      .def_rw("allow_rank_deficient", &BS::allow_rank_deficient);

  using PSet = PseudoSettings<double>;
  nb::class_<PSet>(m, "PseudoSettings", "Settings of the pseudo-inversion (ℓ, t_t and t_s' required).")
      .def(nb::init<>())
      .def_rw("control_points", &PSet::control_points)
      .def_rw("degree", &PSet::degree)
      .def_rw("transient_time", &PSet::transient_time)
      .def_rw("sample_step", &PSet::sample_step)
      .def_rw("q1", &PSet::q1)
      .def_rw("q2", &PSet::q2)
      .def_rw("u_min", &PSet::u_min)
      .def_rw("u_max", &PSet::u_max)
      .def_rw("effort_bound", &PSet::effort_bound)
      .def_rw("pin_final", &PSet::pin_final)
      .def_rw("dc_gain_tolerance", &PSet::dc_gain_tolerance)
      .def_rw("factorization", &PSet::factorization)
      .def_rw("box", &PSet::box);

  using PI = PseudoInverter<double>;
  nb::class_<PI>(m, "PseudoInverter",
                 "The pseudo-inversion of one closed loop: design matrices built once, transitions solved many times.")
      .def("__init__",
           [](PI* p, const SS& closed_loop, const PSet& s) {
             nb::gil_scoped_release release;
             new (p) PI(closed_loop, s);
           },
           nb::arg("closed_loop"), nb::arg("settings"))
      .def_prop_ro("settings", [](const PI& i) { return i.settings(); }, "A copy of the settings in use.")
      .def_prop_ro("closed_loop", [](const PI& i) { return i.closed_loop(); }, "A copy of the closed loop.")
      .def_prop_ro("sample_times", &PI::sample_times)
      .def("dc_gain_y", &PI::dc_gain_y)
      .def("dc_gain_u", &PI::dc_gain_u)
      .def("fine_factor", &PI::fine_factor)
      .def("design_wall_time_s", &PI::design_wall_time_s)
      .def("design_matrix", &PI::design_matrix, nb::arg("approach"), "The weighted design matrix D of eq. (33), dense.")
      .def("gram", &PI::gram, nb::arg("approach"))
      .def("solve",
           [](const PI& inv, Approach a, const DesiredPath& d, const VectorXd& x0) {
             nb::gil_scoped_release release;
             return inv.solve(a, d.y, d.y_final, d.transition_time, x0);
           },
           nb::arg("approach"), nb::arg("desired"), nb::arg("x0") = VectorXd(),
           "Solves one transition to the desired path from x(0) = x0 (empty: 0).");

  m.def("simulate_closed_loop",
        [](const SS& loop, const PseudoSolution<double>& sol, const VectorXd& times, const VectorXd& x0) {
          nb::gil_scoped_release release;
          return simulate(loop, sol, times, x0);
        },
        nb::arg("closed_loop"), nb::arg("solution"), nb::arg("times"), nb::arg("x0") = VectorXd(),
        "The closed loop under the solution's r(t), by the exact response (independent of D).");

  m.def("switch_setpoints",
        [](const PI& inv, Approach a, const std::vector<double>& times, const std::vector<double>& values,
           double y_initial, double transition_time, const VectorXd& x0) {
          nb::gil_scoped_release release;
          return switch_setpoints(inv, a, times, values, y_initial, transition_time, x0);
        },
        nb::arg("inverter"), nb::arg("approach"), nb::arg("times"), nb::arg("values"), nb::arg("y_initial"),
        nb::arg("transition_time"), nb::arg("x0") = VectorXd(), "Set-point switching of Remark 1, solved on line.");

  m.def("solve_box_lsq",
        [](const MatrixXd& D, const VectorXd& b, const VectorXd& lo, const VectorXd& hi, const BS& s) {
          nb::gil_scoped_release release;
          return opt::solve_box_lsq(D, b, lo, hi, s);
        },
        nb::arg("D"), nb::arg("b"), nb::arg("lo"), nb::arg("hi"), nb::arg("settings") = BS{},
        "min ‖D f − b‖² subject to lo ≤ f ≤ hi (entries may be ±inf).");
}

}  // namespace flexinv::python
