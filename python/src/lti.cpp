// flexinv::lti: transfer functions, state space, zeros, exact forced response.
#include "bindings.hpp"

#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/lti/zeros.hpp"

namespace flexinv::python {

using TF = lti::TransferFunction<double>;
using SS = lti::StateSpace<double>;

void bind_lti(nb::module_& m) {
  nb::class_<TF>(m, "TransferFunction", "G(s) = num(s) / den(s), real coefficients.")
      .def_static("from_coefficients", &TF::from_coefficients, nb::arg("num"), nb::arg("den"),
                  "From numerator and denominator coefficients in descending powers (as scipy.signal).")
      .def_static("from_zpk", &TF::from_zpk, nb::arg("zeros"), nb::arg("poles"), nb::arg("gain"),
                  "From zeros, poles and the ratio of leading coefficients.")
      .def_prop_ro("num", [](const TF& g) { return VectorXd(g.num().coefficients().reverse()); },
                   "numerator coefficients, descending powers")
      .def_prop_ro("den", [](const TF& g) { return VectorXd(g.den().coefficients().reverse()); },
                   "denominator coefficients, descending powers")
      .def("zeros", &TF::zeros, "Roots of the numerator.")
      .def("poles", &TF::poles, "Roots of the denominator.")
      .def("dc_gain", &TF::dc_gain, "G(0) (the first nonzero term when G has a pole or zero at 0).")
      .def("relative_degree", &TF::relative_degree)
      .def("is_proper", &TF::is_proper)
      .def("is_strictly_proper", &TF::is_strictly_proper)
      .def("frequency_response", &TF::frequency_response, nb::arg("omega"), "G(jω) at the frequencies ω (rad/s).")
      .def("__call__", [](const TF& g, std::complex<double> s) { return g(s); }, nb::arg("s"))
      .def("to_state_space", [](const TF& g) { return lti::to_state_space(g); },
           "A controllable canonical realization (proper G).");

  nb::class_<SS>(m, "StateSpace", "x' = A x + B u, y = C x + D u.")
      .def(nb::init<MatrixXd, MatrixXd, MatrixXd, MatrixXd>(), nb::arg("A"), nb::arg("B"), nb::arg("C"),
           nb::arg("D"))
      .def_rw("A", &SS::A)
      .def_rw("B", &SS::B)
      .def_rw("C", &SS::C)
      .def_rw("D", &SS::D)
      .def("states", &SS::states)
      .def("inputs", &SS::inputs)
      .def("outputs", &SS::outputs)
      .def("zeros", [](const SS& s) { return lti::invariant_zeros(s); }, "Invariant zeros (SISO or square MIMO).")
      .def("to_transfer_function", [](const SS& s, double tol) { return lti::to_transfer_function(s, tol); },
           nb::arg("tol") = 1e-9, "The SISO transfer function of the system.");

  using FR = lti::ForcedResponse<double>;
  nb::class_<FR>(m, "ForcedResponse", "States (n × N) and outputs (p × N) on a time grid.")
      .def_ro("times", &FR::times)
      .def_ro("x", &FR::x)
      .def_ro("y", &FR::y);

  m.def("forced_response",
        [](const SS& sys, const VectorXd& times, const MatrixXd& u, const VectorXd& x0, const std::string& hold) {
          MatrixXd samples = u;
          if (samples.cols() == 1 && samples.rows() == times.size() && times.size() != 1)
            samples.transposeInPlace();  // a 1-D input arrives as a column
          nb::gil_scoped_release release;
          const auto sig = hold == "zoh" ? lti::PiecewisePolynomial<double>::zero_order_hold(times, samples)
                                         : lti::PiecewisePolynomial<double>::first_order_hold(times, samples);
          flexinv::detail::require(hold == "zoh" || hold == "foh", "forced_response: hold must be 'foh' or 'zoh' (got '",
                                   hold, "')");
          return lti::forced_response(sys, sig, x0, times.size() ? times[0] : 0.0, times);
        },
        nb::arg("sys"), nb::arg("times"), nb::arg("u"), nb::arg("x0") = VectorXd(), nb::arg("hold") = "foh",
        "Exact response to the samples u (m × N, or N for one input) held linearly ('foh', as "
        "scipy.signal.lsim) or constant ('zoh') between the sorted times, from x(times[0]) = x0.");
}

}  // namespace flexinv::python
