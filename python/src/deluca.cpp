// De Luca, Panzieri & Ulivi, "Stable inversion control for flexible link
// manipulators": the models (FLEXARM preset, N-link arms from beams), the
// deformation dynamics, the three methods (regulation, FFT, ILC), the nominal
// torque of eq. (6) and CVODE runs of the nonlinear model under eq. (20).
#include "bindings.hpp"
#include "settings_fields.hpp"

#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/deformation.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/scenario/arm.hpp"
#include "flexinv/model/lumped.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "flexinv/traj/transition.hpp"

#include <nanobind/stl/shared_ptr.h>

#include <limits>
#include <memory>

namespace flexinv::python {

using namespace flexinv::inversion;

namespace {

/// A tip path y_d(t) with its derivatives (a C++ function: no GIL needed).
struct PyTipPath {
  TipPath f;
};

/// Matrix of one sample per column from a function of t.
template <class F>
MatrixXd columns(const VectorXd& t, int rows, F f) {
  MatrixXd out(rows, t.size());
  for (Eigen::Index k = 0; k < t.size(); ++k) out.col(k) = f(t[k]);
  return out;
}

// --- result types, bound in this one place
void bind_results(nb::module_& m) {
  nb::enum_<DeformationStatus>(m, "DeformationStatus", "How an iterative inversion ended.")
      .value("CONVERGED", DeformationStatus::converged)
      .value("DIVERGED", DeformationStatus::diverged)
      .value("MAX_ITERATIONS", DeformationStatus::max_iterations);

  nb::class_<LinearDeformation>(m, "LinearDeformation", "B̄, D̄, K̄ of the linearized zero dynamics (eqs. (9)–(10)).")
      .def_ro("mass", &LinearDeformation::mass)
      .def_ro("damping", &LinearDeformation::damping)
      .def_ro("stiffness", &LinearDeformation::stiffness)
      .def_ro("zeros", &LinearDeformation::zeros)
      .def_ro("zero_magnitudes", &LinearDeformation::zero_magnitudes)
      .def_ro("min_decay", &LinearDeformation::min_decay)
      .def_ro("slowest_zero", &LinearDeformation::slowest_zero);

  nb::class_<WindowVerdict>(m, "WindowVerdict")
      .def_ro("ok", &WindowVerdict::ok)
      .def_ro("required_side", &WindowVerdict::required_side)
      .def_ro("longer_delta_helps", &WindowVerdict::longer_delta_helps)
      .def_ro("message", &WindowVerdict::message);

  nb::class_<IterationReport>(m, "IterationReport", "What every method reports.")
      .def_ro("status", &IterationReport::status)
      .def_ro("iterations", &IterationReport::iterations)
      .def_ro("residual_history", &IterationReport::residual_history)
      .def_ro("final_residual", &IterationReport::final_residual, "max_t ‖e(t)‖∞ of the returned δ (N·m)")
      .def_ro("wall_time_s", &IterationReport::wall_time_s)
      .def_ro("message", &IterationReport::message);

  nb::class_<RegulatedDeformation>(m, "RegulatedDeformation", "δ̂ of method 1 (Chebyshev on [0, T]).")
      .def("sample", [](const RegulatedDeformation& d, double t) {
             const auto s = d.sample(t);
             return nb::make_tuple(s.delta, s.delta_dot, s.delta_ddot);
           }, nb::arg("t"), "(δ, δ̇, δ̈) at t.")
      .def_prop_ro("coefficients", &RegulatedDeformation::coefficients)
      .def_prop_ro("motion_time", &RegulatedDeformation::motion_time);
  nb::class_<PeriodicSignal>(m, "PeriodicSignal", "δ_d of methods 2 and 3 on the periodic window.")
      .def("sample", [](const PeriodicSignal& d, double t) {
             const auto s = d.sample(t);
             return nb::make_tuple(s.delta, s.delta_dot, s.delta_ddot);
           }, nb::arg("t"), "(δ, δ̇, δ̈) at t.")
      .def_prop_ro("samples", &PeriodicSignal::samples)
      .def("channels", &PeriodicSignal::channels);

  nb::class_<RegulationResult, IterationReport>(m, "RegulationResult")
      .def_ro("delta", &RegulationResult::delta)
      .def_ro("linearization", &RegulationResult::linearization)
      .def_ro("theta_bar", &RegulationResult::theta_bar)
      .def_ro("preload_jump", &RegulationResult::preload_jump)
      .def_ro("discharge_jump", &RegulationResult::discharge_jump)
      .def_ro("max_tip_deflection", &RegulationResult::max_tip_deflection);
  nb::class_<FftResult, IterationReport>(m, "FftResult")
      .def_ro("delta", &FftResult::delta)
      .def_ro("linearization", &FftResult::linearization)
      .def_ro("theta_bar", &FftResult::theta_bar)
      .def_ro("wrap_error", &FftResult::wrap_error)
      .def_ro("wrap_relative", &FftResult::wrap_relative)
      .def_ro("window_ok", &FftResult::window_ok)
      .def_ro("window", &FftResult::window)
      .def_ro("max_tip_deflection", &FftResult::max_tip_deflection);
  nb::class_<IlcResult, IterationReport>(m, "IlcResult")
      .def_ro("delta", &IlcResult::delta)
      .def_ro("linearization", &IlcResult::linearization)
      .def_ro("theta_bar", &IlcResult::theta_bar)
      .def_ro("fir_half_length", &IlcResult::fir_half_length)
      .def_ro("filter", &IlcResult::filter)
      .def_ro("gain_p", &IlcResult::gain_p)
      .def_ro("gain_d", &IlcResult::gain_d)
      .def_ro("cutoff", &IlcResult::cutoff)
      .def_ro("wrap_error", &IlcResult::wrap_error)
      .def_ro("wrap_relative", &IlcResult::wrap_relative)
      .def_ro("window_ok", &IlcResult::window_ok)
      .def_ro("window", &IlcResult::window)
      .def_ro("max_tip_deflection", &IlcResult::max_tip_deflection);

  using CS = sim::CvodeStatistics;
  nb::class_<CS>(m, "CvodeStatistics")
      .def_ro("steps", &CS::steps)
      .def_ro("rhs_evaluations", &CS::rhs_evaluations)
      .def_ro("jacobian_evaluations", &CS::jacobian_evaluations)
      .def_ro("restarts", &CS::restarts)
      .def_ro("error_test_failures", &CS::error_test_failures)
      .def_ro("nonlinear_iterations", &CS::nonlinear_iterations)
      .def_ro("nonlinear_failures", &CS::nonlinear_failures)
      .def_ro("last_step", &CS::last_step)
      .def_ro("wall_time_s", &CS::wall_time_s);
  using TR = sim::Trajectory;
  nb::class_<TR>(m, "Trajectory", "A CVODE run: q, q̇, y and u per output time (one column each).")
      .def_ro("t", &TR::t)
      .def_ro("q", &TR::q)
      .def_ro("qdot", &TR::qdot)
      .def_ro("y", &TR::y)
      .def_ro("u", &TR::u)
      .def_ro("stats", &TR::stats);
}

void bind_models(nb::module_& m) {
  nb::enum_<model::InertiaForm>(m, "InertiaForm")
      .value("FULL", model::InertiaForm::full)
      .value("UNDEFORMED", model::InertiaForm::undeformed);
  nb::enum_<model::ModeShapes>(m, "ModeShapes")
      .value("CLAMPED_FREE", model::ModeShapes::clamped_free)
      .value("TIP_MASS", model::ModeShapes::tip_mass);

  using FM = model::FlexibleModel;
  nb::class_<FM>(m, "FlexibleModel", "B(q) q̈ + c(q, q̇) + D q̇ + K q = G u, y = Φ q.")
      .def("joints", &FM::joints)
      .def("deformations", &FM::deformations)
      .def("dofs", &FM::dofs)
      .def("inputs", &FM::inputs)
      .def("outputs", &FM::outputs)
      .def("inertia", &FM::inertia, nb::arg("q"))
      .def("bias", &FM::bias, nb::arg("q"), nb::arg("qdot"))
      .def("stiffness", &FM::stiffness)
      .def("damping", &FM::damping)
      .def("input_map", &FM::input_map)
      .def("output_map", &FM::output_map);

  using LP = model::LumpedArmParameters;
  nb::class_<LP>(m, "LumpedArmParameters", "Lumped coefficients of a two-link arm with a flexible forearm.")
      .def(nb::init<>())
      .def_rw("J1", &LP::J1)
      .def_rw("J2", &LP::J2)
      .def_rw("h3", &LP::h3)
      .def_rw("h", &LP::h)
      .def_rw("frequency_hz", &LP::frequency_hz)
      .def_rw("damping_ratio", &LP::damping_ratio)
      .def_rw("slope_at_base", &LP::slope_at_base)
      .def_rw("tip", &LP::tip)
      .def_rw("l1", &LP::l1)
      .def_rw("l2", &LP::l2)
      .def_rw("inertia_form", &LP::inertia_form);
  nb::class_<model::LumpedArm, FM>(m, "LumpedArm", "Two-link arm, flexible forearm, lumped model (FLEXARM).")
      .def(nb::init<LP>(), nb::arg("parameters"))
      .def_prop_ro("parameters", [](const model::LumpedArm& a) { return a.parameters(); }, "A copy of the coefficients.");
  m.def("flexarm_parameters", &model::flexarm_parameters, nb::arg("form") = model::InertiaForm::full,
        "The published FLEXARM coefficients (De Luca, Panzieri & Ulivi, section 4).");
  m.def("flexarm", &model::flexarm, nb::arg("form") = model::InertiaForm::full, "The FLEXARM model.");
  m.def("load_lumped_model", &scenario::load_lumped_model, nb::arg("path"),
        "The lumped model in a JSON file (schema of scenarios/flexarm.json).");

  using L = model::LinkParameters;
  nb::class_<L>(m, "LinkParameters", "One link of an N-link planar arm: rigid, or an Euler–Bernoulli beam.")
      .def("__init__",
           [](L* p, double length, double mass, int modes, double flexural_rigidity, double damping_ratio,
              double hub_inertia, double hub_mass) {
             new (p) L();
             p->length = length;
             p->mass = mass;
             p->modes = modes;
             p->flexible = modes > 0;
             p->flexural_rigidity = flexural_rigidity;
             if (modes > 0) p->damping_ratio = VectorXd::Constant(modes, damping_ratio);
             p->hub_inertia = hub_inertia;
             p->hub_mass = hub_mass;
           },
           nb::arg("length") = 1.0, nb::arg("mass") = 1.0, nb::arg("modes") = 0, nb::arg("flexural_rigidity") = 0.0,
           nb::arg("damping_ratio") = 0.0, nb::arg("hub_inertia") = 0.0, nb::arg("hub_mass") = 0.0,
           "modes = 0: a rigid link; damping_ratio applies to every mode.")
      .def_rw("length", &L::length)
      .def_rw("mass", &L::mass)
      .def_rw("flexible", &L::flexible)
      .def_rw("modes", &L::modes)
      .def_rw("flexural_rigidity", &L::flexural_rigidity)
      .def_rw("damping_ratio", &L::damping_ratio)
      .def_rw("hub_inertia", &L::hub_inertia)
      .def_rw("hub_mass", &L::hub_mass);
  using MP = model::ManipulatorParameters;
  nb::class_<MP>(m, "ManipulatorParameters", "An N-link planar arm from beams, base to tip.")
      .def("__init__",
           [](MP* p, std::vector<L> links, double payload_mass, double payload_inertia) {
             new (p) MP();
             p->links = std::move(links);
             p->payload_mass = payload_mass;
             p->payload_inertia = payload_inertia;
           },
           nb::arg("links"), nb::arg("payload_mass") = 0.0, nb::arg("payload_inertia") = 0.0)
      .def_rw("links", &MP::links)
      .def_rw("payload_mass", &MP::payload_mass)
      .def_rw("payload_inertia", &MP::payload_inertia)
      .def_rw("inertia_form", &MP::inertia_form)
      .def_rw("mode_shapes", &MP::mode_shapes);
  nb::class_<model::Manipulator, FM>(m, "Manipulator", "N-link planar arm with assumed-mode flexible links.")
      .def(nb::init<MP>(), nb::arg("parameters"))
      .def_prop_ro("parameters", [](const model::Manipulator& a) { return a.parameters(); }, "A copy of the parameters.");
}

}  // namespace

void bind_deluca(nb::module_& m) {
  bind_results(m);
  bind_models(m);

  nb::class_<PyTipPath>(m, "TipPath", "A tip path y_d(t) with ẏ_d, ÿ_d.")
      .def_static("rest_to_rest",
                  [](const VectorXd& start, const VectorXd& end, double T, int order) {
                    flexinv::detail::require_size("rest_to_rest: end", end.size(), start.size(), "one angle per joint");
                    const int n = static_cast<int>(start.size());
                    std::vector<traj::TransitionPolynomial<double>> polys;
                    for (int i = 0; i < n; ++i) polys.emplace_back(order, end[i] - start[i], T);
                    return PyTipPath{[polys, start, n](double t) {
                      TipSample s{VectorXd(n), VectorXd(n), VectorXd(n)};
                      for (int i = 0; i < n; ++i) {
                        s.y[i] = start[i] + polys[static_cast<std::size_t>(i)].derivative(t, 0);
                        s.y_dot[i] = polys[static_cast<std::size_t>(i)].derivative(t, 1);
                        s.y_ddot[i] = polys[static_cast<std::size_t>(i)].derivative(t, 2);
                      }
                      return s;
                    }};
                  },
                  nb::arg("start"), nb::arg("end"), nb::arg("T"), nb::arg("order") = 3,
                  "Per output, the rest-to-rest transition polynomial of order l (2l + 1 = 7 for l = 3) "
                  "from start to end (rad) in T.")
      .def("__call__", [](const PyTipPath& p, double t) {
             const TipSample s = p.f(t);
             return nb::make_tuple(s.y, s.y_dot, s.y_ddot);
           }, nb::arg("t"), "(y_d, ẏ_d, ÿ_d) at t.");

  nb::class_<DeformationDynamics>(m, "DeformationDynamics",
                                  "The unactuated rows along a tip path (De Luca, Panzieri & Ulivi eqs. (5)–(7)).")
      .def("__init__",
           [](DeformationDynamics* d, const model::FlexibleModel& mdl) {
             // the Lagrangian fast path for the concrete models, the generic one otherwise
             if (const auto* a = dynamic_cast<const model::LumpedArm*>(&mdl)) new (d) DeformationDynamics(*a);
             else if (const auto* b = dynamic_cast<const model::Manipulator*>(&mdl)) new (d) DeformationDynamics(*b);
             else new (d) DeformationDynamics(mdl);
           },
           nb::arg("model"), nb::keep_alive<1, 2>())
      .def("joints", &DeformationDynamics::joints)
      .def("deformations", &DeformationDynamics::deformations)
      .def("joint_angles", &DeformationDynamics::joint_angles, nb::arg("y"), nb::arg("delta"))
      .def("rest_deformation", &DeformationDynamics::rest_deformation, nb::arg("y"))
      .def("tip_deflection", &DeformationDynamics::tip_deflection, nb::arg("delta"))
      .def("linearize", &DeformationDynamics::linearize, nb::arg("theta_bar"),
           "B̄, D̄, K̄ and the zeros about the joint configuration θ̄ (eqs. (9)–(10)).");

  using RS = RegulationSettings;
  auto rs_cls = nb::class_<RS>(m, "RegulationSettings", "Method 1 (regulation) settings.")
      .def(nb::init<>())
      .def_prop_rw("theta_bar", [](const RS& s) { return s.theta_bar.value_or(VectorXd()); },
                   [](RS& s, const VectorXd& v) { if (v.size()) s.theta_bar = v; else s.theta_bar.reset(); },
                   "θ̄ of the linearization (empty: the default, at rest at the final tip position)");
  def_fields(rs_cls);  // one attribute per field descriptor (settings.hpp)
  using FS = FftSettings;
  auto fs_cls = nb::class_<FS>(m, "FftSettings", "Method 2 (iterative FFT) settings.")
      .def(nb::init<>())
      .def_prop_rw("theta_bar", [](const FS& s) { return s.theta_bar.value_or(VectorXd()); },
                   [](FS& s, const VectorXd& v) { if (v.size()) s.theta_bar = v; else s.theta_bar.reset(); },
                   "θ̄ of the linearization (empty: the default, at rest at the final tip position)");
  def_fields(fs_cls);  // one attribute per field descriptor (settings.hpp)
  nb::enum_<LearningFilter>(m, "LearningFilter")
      .value("MODEL_INVERSE", LearningFilter::model_inverse)
      .value("LOW_PASS", LearningFilter::low_pass);
  using IS = IlcSettings;
  auto is_cls = nb::class_<IS>(m, "IlcSettings", "Method 3 (iterative learning) settings.")
      .def(nb::init<>())
      .def_prop_rw("theta_bar", [](const IS& s) { return s.theta_bar.value_or(VectorXd()); },
                   [](IS& s, const VectorXd& v) { if (v.size()) s.theta_bar = v; else s.theta_bar.reset(); },
                   "θ̄ of the linearization (empty: the default, at rest at the final tip position)");
  def_fields(is_cls);  // one attribute per field descriptor (settings.hpp)

  m.def("invert_regulation",
        [](const DeformationDynamics& dyn, const PyTipPath& p, double T, const RS& s) {
          nb::gil_scoped_release release;
          return invert_regulation(dyn, p.f, T, s);
        },
        nb::arg("dynamics"), nb::arg("path"), nb::arg("T"), nb::arg("settings") = RS{},
        "Method 1: δ on [0, T] by regulation (causal; preload and discharge jumps reported).");
  m.def("invert_fft",
        [](const DeformationDynamics& dyn, const PyTipPath& p, double t0, double t1, const FS& s) {
          nb::gil_scoped_release release;
          return invert_fft(dyn, p.f, t0, t1, s);
        },
        nb::arg("dynamics"), nb::arg("path"), nb::arg("t_begin"), nb::arg("t_end"), nb::arg("settings") = FS{},
        "Method 2: δ on the window [t_begin, t_end] by the iterative FFT.");
  m.def("invert_ilc",
        [](const DeformationDynamics& dyn, const PyTipPath& p, double t0, double t1, const IS& s) {
          nb::gil_scoped_release release;
          return invert_ilc(dyn, p.f, t0, t1, s);
        },
        nb::arg("dynamics"), nb::arg("path"), nb::arg("t_begin"), nb::arg("t_end"), nb::arg("settings") = IS{},
        "Method 3: δ on the window by iterative learning (eq. (18) or the regularized model inverse).");

  nb::class_<NominalTrajectory>(m, "NominalTrajectory",
                                "The reference of one method's δ_d: θ_d (eq. (7)), τ_d (eq. (6)), the preloaded state.")
      .def("__init__",
           [](NominalTrajectory* n, const DeformationDynamics& dyn, const PyTipPath& p, const RegulationResult& r) {
             const RegulatedDeformation d = r.delta;
             new (n) NominalTrajectory(dyn, p.f, [d](double t) { return d.sample(t); });
           },
           nb::arg("dynamics"), nb::arg("path"), nb::arg("result"), nb::keep_alive<1, 2>())
      .def("__init__",
           [](NominalTrajectory* n, const DeformationDynamics& dyn, const PyTipPath& p, const FftResult& r) {
             const PeriodicSignal d = r.delta;
             new (n) NominalTrajectory(dyn, p.f, [d](double t) { return d.sample(t); });
           },
           nb::arg("dynamics"), nb::arg("path"), nb::arg("result"), nb::keep_alive<1, 2>())
      .def("__init__",
           [](NominalTrajectory* n, const DeformationDynamics& dyn, const PyTipPath& p, const IlcResult& r) {
             const PeriodicSignal d = r.delta;
             new (n) NominalTrajectory(dyn, p.f, [d](double t) { return d.sample(t); });
           },
           nb::arg("dynamics"), nb::arg("path"), nb::arg("result"), nb::keep_alive<1, 2>())
      .def("torque",
           [](const NominalTrajectory& n, const VectorXd& t) {
             return columns(t, n.dynamics().joints(), [&](double s) { return n.torque(s); });
           },
           nb::arg("t"), "τ_d at the times t (joints × len(t)), eq. (6).")
      .def("residual",
           [](const NominalTrajectory& n, const VectorXd& t) {
             return columns(t, n.dynamics().deformations(), [&](double s) { return n.residual(s); });
           },
           nb::arg("t"), "Deformation torque error e(t) of δ_d (eq. (5)), deformations × len(t).")
      .def("q",
           [](const NominalTrajectory& n, const VectorXd& t) {
             return columns(t, n.dynamics().model().dofs(), [&](double s) { return n.reference(s).q; });
           },
           nb::arg("t"), "q_d = (θ_d, δ_d) at the times t (dofs × len(t)).")
      .def("state", &NominalTrajectory::state, nb::arg("t"),
           "x = (q_d, q̇_d) at t: the preloaded initial state.");

  nb::enum_<sim::JointMeasure>(m, "JointMeasure")
      .value("COORDINATES", sim::JointMeasure::coordinates)
      .value("COLLOCATED", sim::JointMeasure::collocated);
  nb::enum_<sim::Method>(m, "CvodeMethod")
      .value("BDF", sim::Method::bdf)
      .value("ADAMS", sim::Method::adams);
  using CV = sim::CvodeSettings;
  nb::class_<CV>(m, "CvodeSettings", "CVODE settings (defaults as in C++).")
      .def(nb::init<>())
      .def_rw("method", &CV::method)
      .def_rw("rtol", &CV::rtol)
      .def_rw("atol", &CV::atol)
      .def_rw("atol_per_state", &CV::atol_per_state)
      .def_rw("max_steps", &CV::max_steps)
      .def_rw("initial_step", &CV::initial_step)
      .def_rw("max_step", &CV::max_step)
      .def_rw("max_order", &CV::max_order)
      .def_rw("breakpoints", &CV::breakpoints);

  m.def("simulate_pd",
        [](const model::FlexibleModel& mdl, const NominalTrajectory& nom, const MatrixXd& fp, const MatrixXd& fd,
           sim::JointMeasure measure, double t0, const VectorXd& q0, const VectorXd& qdot0, const VectorXd& times,
           const CV& cs, double feedforward_from) {
          nb::gil_scoped_release release;
          const sim::PdLoop loop = pd_loop(nom, fp, fd, measure, feedforward_from);
          return sim::simulate(mdl, loop, sim::InitialState{t0, q0, qdot0}, times, cs);
        },
        nb::arg("model"), nb::arg("nominal"), nb::arg("F_P"), nb::arg("F_D"), nb::arg("measure"), nb::arg("t0"),
        nb::arg("q0"), nb::arg("qdot0"), nb::arg("times"), nb::arg("settings") = CV{},
        nb::arg("feedforward_from") = -std::numeric_limits<double>::infinity(),
        "CVODE run of `model` (possibly not the one inverted) under eq. (20): τ = τ_d + F_P (θ_d − θ) + "
        "F_D (θ̇_d − θ̇), τ_d switched on at feedforward_from, from (q0, q̇0) at t0.");
  m.def("simulate_open_loop",
        [](const model::FlexibleModel& mdl, const NominalTrajectory& nom, double t0, const VectorXd& q0,
           const VectorXd& qdot0, const VectorXd& times, const CV& cs) {
          nb::gil_scoped_release release;
          const NominalTrajectory* n = &nom;
          return sim::simulate(mdl, sim::Signal([n](double t) { return n->torque(t); }),
                               sim::InitialState{t0, q0, qdot0}, times, cs);
        },
        nb::arg("model"), nb::arg("nominal"), nb::arg("t0"), nb::arg("q0"), nb::arg("qdot0"), nb::arg("times"),
        nb::arg("settings") = CV{}, "CVODE run of `model` under the nominal torque τ_d alone.");
}

}  // namespace flexinv::python
