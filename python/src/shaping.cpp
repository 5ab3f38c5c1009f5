#include "bindings.hpp"
namespace flexinv::python {
void bind_shaping(nb::module_&) {}
}  // namespace flexinv::python
