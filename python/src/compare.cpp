#include "bindings.hpp"
namespace flexinv::python {
void bind_compare(nb::module_&) {}
}  // namespace flexinv::python
