#include "bindings.hpp"
namespace flexinv::python {
void bind_deluca(nb::module_&) {}
}  // namespace flexinv::python
