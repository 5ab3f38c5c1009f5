// Input shapers (ZV … EI3, multi-mode by convolution) and their vibration figures.
#include "bindings.hpp"

#include "flexinv/shaping/design.hpp"
#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"

namespace flexinv::python {

void bind_shaping(nb::module_& m) {
  using namespace flexinv::shaping;
  nb::enum_<ShaperType>(m, "ShaperType")
      .value("ZV", ShaperType::ZV)
      .value("ZVD", ShaperType::ZVD)
      .value("ZVDD", ShaperType::ZVDD)
      .value("MZV", ShaperType::MZV)
      .value("EI", ShaperType::EI)
      .value("EI2", ShaperType::EI2)
      .value("EI3", ShaperType::EI3);
  nb::class_<Mode<double>>(m, "Mode", "A vibration mode: ω (rad/s), 0 ≤ ζ < 1.")
      .def("__init__", [](Mode<double>* p, double omega, double zeta) { new (p) Mode<double>{omega, zeta}; },
           nb::arg("omega"), nb::arg("zeta") = 0.0)
      .def_rw("omega", &Mode<double>::omega)
      .def_rw("zeta", &Mode<double>::zeta);
  nb::class_<ImpulseSequence<double>>(m, "ImpulseSequence", "Impulses Aᵢ at tᵢ (a unit-gain shaper: Σ Aᵢ = 1).")
      .def_ro("times", &ImpulseSequence<double>::times)
      .def_ro("amplitudes", &ImpulseSequence<double>::amplitudes);
  using DR = DesignResult<double>;
  nb::class_<DR> dr(m, "ShaperDesign", "A designed shaper and how it was obtained.");
  nb::enum_<DR::Status>(dr, "Status")
      .value("SOLVED", DR::Status::solved)
      .value("FALLBACK", DR::Status::fallback)
      .value("FAILED", DR::Status::failed);
  dr.def_ro("status", &DR::status)
      .def_ro("shaper", &DR::shaper)
      .def_ro("factors", &DR::factors)
      .def_ro("iterations", &DR::iterations)
      .def_ro("residual", &DR::residual)
      .def_ro("wall_time_s", &DR::wall_time_s)
      .def_ro("message", &DR::message);
  m.def("design_shaper",
        [](ShaperType t, const std::vector<Mode<double>>& modes) { return design(t, modes); },
        nb::arg("type"), nb::arg("modes"), "The shaper of this type for the modes (multi-mode by convolution).");
  m.def("residual_vibration", &residual_vibration<double>, nb::arg("shaper"), nb::arg("mode"),
        "Residual vibration V of the shaped step on one mode (relative to the unshaped one).");
}

}  // namespace flexinv::python
