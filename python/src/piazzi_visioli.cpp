// Piazzi & Visioli, "End-point control of a flexible link via optimal dynamic
// inversion": exact stable inversion, certified extrema, the minimum-time
// search and the truncation, with the exact-response check (inversion/verify.hpp).
#include "bindings.hpp"
#include "settings_fields.hpp"

#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/model/single_link.hpp"
#include "flexinv/traj/transition.hpp"

namespace flexinv::python {

using namespace flexinv::inversion;
using Plant = ZpkPlant<double>;
using Expansion = InverseExpansion<double>;
using Inversion = ExactInversion<double>;

namespace {

// --- result types: every field of the C++ results, bound in this one place
void bind_results(nb::module_& m) {
  nb::class_<InversionAccuracy<double>> acc(m, "InversionAccuracy",
                                            "Predicted accuracy of the closed-form inversion.");
  nb::enum_<InversionAccuracy<double>::Status>(acc, "Status")
      .value("ACCURATE", AccuracyStatus::accurate)
      .value("DEGRADED", AccuracyStatus::degraded)
      .value("UNRELIABLE", AccuracyStatus::unreliable);
  acc.def_ro("status", &InversionAccuracy<double>::status)
      .def_ro("theta_error", &InversionAccuracy<double>::theta_error, "rigorous bound of sup |θ̃ − θ| (rad)")
      .def_ro("tip_error", &InversionAccuracy<double>::tip_error, "bound of the tip error θ̃ causes (m)")
      .def_ro("relative_tip_error", &InversionAccuracy<double>::relative_tip_error, "tip_error / |y1|")
      .def_ro("theta_error_estimate", &InversionAccuracy<double>::theta_error_estimate,
              "estimate_accuracy only: max |θ̃ − θ_ld| over its samples (rad)")
      .def_ro("tip_error_estimate", &InversionAccuracy<double>::tip_error_estimate,
              "estimate_accuracy only: θ̃ − θ_ld taken through G, the predictor of the tip error (m)")
      .def_ro("tip_error_smooth", &InversionAccuracy<double>::tip_error_smooth,
              "estimate_accuracy only: the part of tip_error_estimate from the coefficient errors (m)")
      .def_ro("tip_error_rounding", &InversionAccuracy<double>::tip_error_rounding,
              "estimate_accuracy only: the part from the evaluation's rounding noise (m)");

  nb::enum_<Minimality>(m, "Minimality", "How far the minimality of τ* is proved.")
      .value("CERTIFIED", Minimality::Certified)
      .value("UNCERTIFIED", Minimality::Uncertified)
      .value("BISECTION_ONLY", Minimality::BisectionOnly);

  using R = MinTimeResult<double>;
  nb::class_<R> r(m, "MinTimeResult", "Result of minimum_time (Piazzi & Visioli, section III).");
  nb::enum_<R::Status>(r, "Status")
      .value("SOLVED", R::Status::solved)
      .value("UNDECIDED", R::Status::undecided)
      .value("INACCURATE", R::Status::inaccurate)
      .value("INFEASIBLE", R::Status::infeasible);
  r.def_ro("status", &R::status)
      .def_ro("minimality", &R::minimality)
      .def_ro("message", &R::message, "what limited the result (empty when solved and certified)")
      .def_ro("tau_star", &R::tau_star, "τ* (s), certified feasible")
      .def_ro("tau_infeasible", &R::tau_infeasible, "τ* − (≤ ε): a τ that fails (s)")
      .def_ro("active_constraint", &R::active_constraint, "first constraint failing at tau_infeasible")
      .def_ro("violated_below", &R::violated_below, "every constraint failing at tau_infeasible")
      .def_ro("certified_below", &R::certified_below, "every τ ≤ this is certified infeasible (s)")
      .def_ro("certificate_floor", &R::certificate_floor)
      .def_ro("certificate_steps", &R::certificate_steps)
      .def_ro("restarts", &R::restarts)
      .def_ro("undecided_checks", &R::undecided_checks)
      .def_ro("scan_spacing", &R::scan_spacing)
      .def_ro("scan_moved", &R::scan_moved)
      .def_ro("bracket_steps", &R::bracket_steps)
      .def_ro("iterations", &R::iterations, "bisection iterations (all phases)")
      .def_ro("constraint_checks", &R::constraint_checks)
      .def_ro("evaluations", &R::evaluations)
      .def_ro("accuracy", &R::accuracy)
      .def_ro("wall_time_s", &R::wall_time_s, "wall time of the search (s)");

  using E = Extrema<double>;
  nb::class_<E> e(m, "Extrema", "Certified global extrema of one derivative of θ over (−∞, ∞).");
  nb::enum_<E::Status>(e, "Status")
      .value("CERTIFIED", E::Status::certified)
      .value("ROUNDING_LIMITED", E::Status::rounding_limited)
      .value("CELL_LIMITED", E::Status::cell_limited);
  e.def_ro("status", &E::status)
      .def_ro("rounding", &E::rounding)
      .def_ro("max_lower", &E::max_lower, "attained value ≤ sup")
      .def_ro("max_upper", &E::max_upper, "certified ≥ sup")
      .def_ro("max_value", &E::max_value, "the value at t_max (attained)")
      .def_ro("min_value", &E::min_value, "the value at t_min (attained)")
      .def_ro("t_max", &E::t_max)
      .def_ro("min_lower", &E::min_lower, "certified ≤ inf")
      .def_ro("min_upper", &E::min_upper, "attained value ≥ inf")
      .def_ro("t_min", &E::t_min)
      .def_ro("bound", &E::bound)
      .def_ro("evaluations", &E::evaluations);

  using T = Truncation<double>;
  nb::class_<T>(m, "Truncation", "The truncated command θ_a of section III.B.")
      .def_ro("preaction_start", &T::preaction_start, "preaction start t_s (s), ≤ 0")
      .def_ro("t_f", &T::t_f, "settling time: |θ − θ_f| ≤ ε1 for t ≥ t_f (s)")
      .def_ro("eps0", &T::eps0)
      .def_ro("eps1", &T::eps1)
      .def_ro("jump_bound", &T::jump_bound, "max |θ_a − θ| over R");

  using C = TipCheck<double>;
  nb::class_<C>(m, "TipCheck", "Tip motion of a plant driven by θ_a (exact forced response).")
      .def_ro("times", &C::times)
      .def_ro("theta", &C::theta)
      .def_ro("y", &C::y, "simulated tip position (m)")
      .def_ro("y_desired", &C::y_desired)
      .def_ro("tip_error", &C::tip_error, "max |y − y_desired| over the grid (m)")
      .def_ro("residual", &C::residual, "max |y − y1| over grid points t ≥ τ (m)")
      .def_ro("input_bound", &C::input_bound);
}

}  // namespace

void bind_piazzi_visioli(nb::module_& m) {
  bind_results(m);

  nb::class_<Plant>(m, "ZpkPlant", "G(s) = gain · Π(s − zᵢ) / Π(s − pⱼ), conjugate pairs complete.")
      .def("__init__",
           [](Plant* p, const CVector<double>& zeros, const CVector<double>& poles, double gain) {
             new (p) Plant{zeros, poles, gain};
             p->validate();
           },
           nb::arg("zeros"), nb::arg("poles"), nb::arg("gain") = 1.0)
      .def_static("with_dc_gain", &Plant::with_dc_gain, nb::arg("zeros"), nb::arg("poles"), nb::arg("dc_gain"),
                  "The plant with these zeros and poles and G(0) = dc_gain.")
      .def_rw("zeros", &Plant::zeros)
      .def_rw("poles", &Plant::poles)
      .def_rw("gain", &Plant::gain)
      .def("dc_gain", &Plant::dc_gain, "G(0)")
      .def("validate", &Plant::validate, "Raises unless the plant is finite with complete conjugate pairs.")
      .def("__call__", [](const Plant& g, std::complex<double> s) { return g(s); }, nb::arg("s"));

  nb::class_<AnalyticSettings<double>>(m, "AnalyticSettings")
      .def(nb::init<>())
      .def_rw("imag_axis_tolerance", &AnalyticSettings<double>::imag_axis_tolerance)
      .def_rw("repeated_tolerance", &AnalyticSettings<double>::repeated_tolerance)
      .def_rw("max_time_constant", &AnalyticSettings<double>::max_time_constant);

  nb::class_<Expansion>(m, "InverseExpansion",
                        "G(s)⁻¹ = P(s) + Σ ρᵢ/(s − zᵢ): the plant part of the inversion, built once per plant.")
      .def_static("from_plant", &Expansion::from_plant, nb::arg("plant"),
                  nb::arg("settings") = AnalyticSettings<double>{})
      .def_ro("direct", &Expansion::direct, "ascending coefficients of P(s)")
      .def_ro("relative_degree", &Expansion::relative_degree)
      .def_ro("dc_gain", &Expansion::dc_gain)
      .def_ro("unstable_zeros", &Expansion::unstable_zeros);

  nb::class_<HubLimits<double>>(m, "HubLimits", "The hub limits (15)–(17) of Piazzi & Visioli.")
      .def("__init__",
           [](HubLimits<double>* h, double theta_min, double theta_max, double theta_dot_max,
              double theta_ddot_max, double theta_dddot_max) {
             new (h) HubLimits<double>{theta_min, theta_max, theta_dot_max, theta_ddot_max, theta_dddot_max};
           },
           nb::arg("theta_min"), nb::arg("theta_max"), nb::arg("theta_dot_max"), nb::arg("theta_ddot_max"),
           nb::arg("theta_dddot_max") = std::numeric_limits<double>::infinity())
      .def_rw("theta_min", &HubLimits<double>::theta_min)
      .def_rw("theta_max", &HubLimits<double>::theta_max)
      .def_rw("theta_dot_max", &HubLimits<double>::theta_dot_max)
      .def_rw("theta_ddot_max", &HubLimits<double>::theta_ddot_max)
      .def_rw("theta_dddot_max", &HubLimits<double>::theta_dddot_max)
      .def("has_jerk", &HubLimits<double>::has_jerk);

  using ES = ExtremaSettings<double>;
  auto es = nb::class_<ES>(m, "ExtremaSettings");
  es.def(nb::init<>());
  def_fields(es);  // one attribute per field descriptor (settings.hpp)

  using MS = MinTimeSettings<double>;
  auto ms = nb::class_<MS>(m, "MinTimeSettings", "Settings of the τ* search (defaults as in C++).");
  ms.def(nb::init<>()).def_rw("extrema", &MS::extrema);
  def_fields(ms);

  m.def("minimum_time",
        [](const Expansion& e, int order, double y1, const HubLimits<double>& lim, const MS& s) {
          nb::gil_scoped_release release;
          return minimum_time(e, order, y1, lim, s);
        },
        nb::arg("expansion"), nb::arg("order"), nb::arg("y1"), nb::arg("limits"), nb::arg("settings") = MS{},
        "Minimum transition time τ* within the hub limits, certified (Piazzi & Visioli, section III).");

  nb::class_<Inversion>(m, "ExactInversion",
                        "θ(t; τ) of Piazzi & Visioli eq. (13) for the transition polynomial of order l.")
      .def("__init__",
           [](Inversion* p, const Expansion& e, int order, double y1, double tau) {
             new (p) Inversion(e, traj::TransitionPolynomial<double>(order, y1, tau));
           },
           nb::arg("expansion"), nb::arg("order"), nb::arg("y1"), nb::arg("tau"))
      .def("derivative",
           [](const Inversion& inv, const VectorXd& t, int d) {
             VectorXd out(t.size());
             for (Eigen::Index i = 0; i < t.size(); ++i) out[i] = inv.derivative(t[i], d);
             return out;
           },
           nb::arg("t"), nb::arg("d") = 0, "d-th derivative of θ at the times t (array).")
      .def("__call__", [](const Inversion& inv, double t) { return inv(t); }, nb::arg("t"))
      .def_prop_ro("theta_f", &Inversion::theta_f)
      .def_prop_ro("tau", &Inversion::tau)
      .def_prop_ro("amplitude", &Inversion::amplitude)
      .def_prop_ro("order", &Inversion::order)
      .def_prop_ro("relative_degree", &Inversion::relative_degree)
      .def_prop_ro("cancellation", &Inversion::cancellation)
      .def("max_continuous_derivative", &Inversion::max_continuous_derivative)
      .def("accuracy", [](const Inversion& inv) { return inv.accuracy(); },
           "Rigorous predicted accuracy of the closed form.");

  m.def("certified_extrema",
        [](const Inversion& inv, int d, const ES& s) {
          nb::gil_scoped_release release;
          return certified_extrema(inv, d, s);
        },
        nb::arg("inversion"), nb::arg("d"), nb::arg("settings") = ES{},
        "Certified global extrema of the d-th derivative of θ over (−∞, ∞).");
  m.def("truncate",
        [](const Inversion& inv, double eps0, double eps1, double resolution) {
          nb::gil_scoped_release release;
          return truncate(inv, eps0, eps1, resolution);
        },
        nb::arg("inversion"), nb::arg("eps0"), nb::arg("eps1"), nb::arg("resolution") = 1e-9,
        "t_s, t_f and θ_a (Piazzi & Visioli, section III.B).");
  m.def("truncated_value",
        [](const Inversion& inv, const Truncation<double>& tr, const VectorXd& t, int d) {
          VectorXd out(t.size());
          for (Eigen::Index i = 0; i < t.size(); ++i) out[i] = truncated_value(inv, tr, t[i], d);
          return out;
        },
        nb::arg("inversion"), nb::arg("truncation"), nb::arg("t"), nb::arg("d") = 0,
        "θ_a (or its d-th derivative) at the times t: 0 before t_s, θ_f after t_f.");
  m.def("simulate_tip",
        [](const Plant& g, const Inversion& inv, const Truncation<double>& tr, const VectorXd& times, double h) {
          nb::gil_scoped_release release;
          return simulate_tip(g, inv, tr, times, h);
        },
        nb::arg("plant"), nb::arg("inversion"), nb::arg("truncation"), nb::arg("times"), nb::arg("h") = 0.0,
        "Feeds θ_a through the plant by the exact forced response and measures the tip errors.");
  m.def("uniform_grid", [](double t0, double t1, Eigen::Index n) { return uniform_grid(t0, t1, n); },
        nb::arg("t0"), nb::arg("t1"), nb::arg("n"),
        "n points on [t0, t1] (Eigen's LinSpaced, the grid the C++ apps use; numpy's linspace may differ in the last bit).");
  m.def("modal_realization", &modal_realization<double>, nb::arg("plant"),
        "A real modal state-space realization of a plant with simple poles.");

  using SP = model::SingleLinkParameters;
  nb::class_<SP>(m, "SingleLinkParameters", "Physical single link of Piazzi & Visioli section II.")
      .def(nb::init<>())
      .def_rw("length", &SP::length)
      .def_rw("linear_density", &SP::linear_density)
      .def_rw("flexural_rigidity", &SP::flexural_rigidity)
      .def_rw("payload_mass", &SP::payload_mass)
      .def_rw("modes", &SP::modes)
      .def_rw("damping_ratios", &SP::damping_ratios)
      .def_rw("damping", &SP::damping);
  m.def("single_link_plant",
        [](const SP& sp) {
          const model::SingleLink link(sp);
          return Plant::with_dc_gain(link.zeros(), link.poles(), link.dc_gain());
        },
        nb::arg("parameters"), "The hub-to-tip plant of a physical single link (eqs. (3)–(6)).");
}

}  // namespace flexinv::python
