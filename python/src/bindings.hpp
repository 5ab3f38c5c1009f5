#pragma once
// Shared by the binding translation units of flexinv._flexinv: one register
// function per part of the library (each in its own .cpp).

#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/complex.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/optional.h>

namespace flexinv::python {

namespace nb = nanobind;

void bind_errors(nb::module_& m);
void bind_lti(nb::module_& m);
void bind_piazzi_visioli(nb::module_& m);
void bind_jetto(nb::module_& m);
void bind_deluca(nb::module_& m);
void bind_shaping(nb::module_& m);
void bind_compare(nb::module_& m);

}  // namespace flexinv::python
