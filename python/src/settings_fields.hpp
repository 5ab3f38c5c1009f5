#pragma once
// The Python attributes of a Settings struct from its field descriptors
// (flexinv/settings.hpp): one read-write attribute per field with the
// descriptor's doc line, range and unit; `fields()` lists the descriptors
// (key, range, unit, doc, default) and `validate()` runs the library's check,
// so the Python tests walk the same table as the C++ ones.

#include "flexinv/settings.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <deque>
#include <string>
#include <type_traits>

namespace flexinv::python {

/// def_rw for every field of S on `cls`, plus the static fields() and validate().
template <class S, class... Extra>
nanobind::class_<S, Extra...>& def_fields(nanobind::class_<S, Extra...>& cls) {
  namespace nb = nanobind;
  for_each_field<S>([&](const auto& fd) {
    using T = typename std::decay_t<decltype(fd)>::Value;
    std::string doc = fd.doc;
    if constexpr (!std::is_same_v<T, bool> && !std::is_enum_v<T>) doc += std::string("; range ") + fd.range.text();
    if (*fd.unit) doc += std::string(" (") + fd.unit + ")";
    // nanobind keeps the docstring pointer: the strings live as long as the module
    static std::deque<std::string> kept;
    kept.push_back(doc);
    cls.def_rw(fd.key, fd.member, kept.back().c_str());
  });
  cls.def_static(
      "fields",
      [] {
        nb::list out;
        const S defaults{};
        for_each_field<S>([&](const auto& fd) {
          using T = typename std::decay_t<decltype(fd)>::Value;
          nb::dict d;
          d["key"] = fd.key;
          d["unit"] = fd.unit;
          d["doc"] = fd.doc;
          d["lo"] = fd.range.lo;
          d["hi"] = fd.range.hi;
          d["lo_open"] = fd.range.lo_open;
          d["hi_open"] = fd.range.hi_open;
          d["kind"] = std::is_same_v<T, bool> ? "boolean" : std::is_enum_v<T> ? "choice" : std::is_integral_v<T> ? "integer" : "number";
          d["default"] = nb::cast(defaults.*(fd.member));
          out.append(d);
        });
        return out;
      },
      "The field descriptors of this settings struct (key, range, unit, doc, default), as the C++ and the scenario schemas use them.");
  cls.def("validate", [](const S& s) { validate_settings(s); },
          "Raises flexinv.InvalidArgument naming the first setting outside its range (the C++ validate).");
  return cls;
}

}  // namespace flexinv::python
