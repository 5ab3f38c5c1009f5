// flexinv._flexinv: the compiled part of the Python package (python/flexinv).
#include "bindings.hpp"

#include "flexinv/error.hpp"
#include "flexinv/version.hpp"

#include <Python.h>

namespace flexinv::python {

namespace {

// The Python classes of flexinv's exceptions, created once at import.
struct ErrorTypes {
  PyObject* error = nullptr;
  PyObject* invalid_argument = nullptr;
  PyObject* dimension_error = nullptr;
  PyObject* not_applicable = nullptr;
  PyObject* infeasible = nullptr;
  PyObject* solver_error = nullptr;
  PyObject* scenario_error = nullptr;
};
ErrorTypes types;

PyObject* new_type(nb::module_& m, const char* name, PyObject* bases, const char* doc) {
  const std::string full = std::string("flexinv.") + name;
  PyObject* t = PyErr_NewExceptionWithDoc(full.c_str(), doc, bases, nullptr);
  if (!t) throw nb::python_error();
  m.attr(name) = nb::borrow(t);
  return t;
}

}  // namespace

void bind_errors(nb::module_& m) {
  types.error = new_type(m, "Error", PyExc_RuntimeError, "Base of every exception flexinv raises.");
  nb::object ia_bases = nb::make_tuple(nb::handle(types.error), nb::handle(PyExc_ValueError));
  types.invalid_argument = new_type(m, "InvalidArgument", ia_bases.ptr(),
                                    "An argument has a wrong value: NaN, out of range, non-positive, ...");
  types.dimension_error = new_type(m, "DimensionError", types.invalid_argument,
                                   "Vector / matrix sizes that do not fit together.");
  types.not_applicable = new_type(m, "NotApplicable", types.error,
                                  "The method does not apply to this input; the message names the method that does.");
  types.infeasible = new_type(m, "Infeasible", types.invalid_argument,
                              "Bounds inconsistent on their face (lo > hi); an InvalidArgument as in C++.");
  types.solver_error = new_type(m, "SolverError", types.error,
                                "An external numerical library (CVODE, NLopt) failed; the message names its flag.");
  types.scenario_error = new_type(m, "ScenarioError", types.error,
                                  "A scenario or data file that cannot be read or does not fit its schema.");
  // Most derived first: a DimensionError and an Infeasible are also InvalidArguments.
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const flexinv::DimensionError& e) {
      PyErr_SetString(types.dimension_error, e.what());
    } catch (const flexinv::Infeasible& e) {
      PyErr_SetString(types.infeasible, e.what());
    } catch (const flexinv::InvalidArgument& e) {
      PyErr_SetString(types.invalid_argument, e.what());
    } catch (const flexinv::NotApplicable& e) {
      PyErr_SetString(types.not_applicable, e.what());
    } catch (const flexinv::SolverError& e) {
      PyErr_SetString(types.solver_error, e.what());
    } catch (const flexinv::ScenarioError& e) {
      PyErr_SetString(types.scenario_error, e.what());
    } catch (const flexinv::Error& e) {
      PyErr_SetString(types.error, e.what());
    }
  });
}

}  // namespace flexinv::python

NB_MODULE(_flexinv, m) {
  namespace py = flexinv::python;
  m.doc() = "flexinv's C++ core: exact feedforward inversion for flexible arms.";
  m.attr("__version__") = flexinv::version();
  py::bind_errors(m);
  py::bind_lti(m);
  py::bind_piazzi_visioli(m);
  py::bind_jetto(m);
  py::bind_deluca(m);
  py::bind_shaping(m);
  py::bind_compare(m);
}
