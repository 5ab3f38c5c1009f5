#pragma once
/// \file settings.hpp
/// Field descriptors of the Settings structs: the one place where a setting's
/// scenario key, member, range, unit and doc line are written. A Settings
/// struct declares them beside its members,
///
///     static constexpr const char* settings_name = "IlcSettings";
///     static constexpr auto fields() {
///       return std::tuple{field("samples", &IlcSettings::samples, closed(16, 1 << 22), "", "samples on the window"), ...};
///     }
///
/// and optionally the relations between fields,
///
///     void check_relations(const SettingNames& n) const;   // n.fail(...) on a broken one
///
/// The default of a field is the struct's own default member initializer (read
/// from a value-initialized struct), never written again. From the descriptors
/// come validate_settings() (below; the library's validate() calls it), the
/// scenario schema rows and readers (scenario/settings.hpp), the Python
/// attributes and the docs tables (docs/scenario_schema.md, printed from the
/// schemas). This header holds no JSON: the numerical core stays free of it.

#include "flexinv/error.hpp"

#include <climits>
#include <limits>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>

namespace flexinv {

/// The allowed values of a numeric setting: [lo, hi], either end open.
/// lo = -max / hi = +max mean no bound on that side (printed "-inf" / "inf").
struct Range {
  double lo = -std::numeric_limits<double>::max();
  double hi = std::numeric_limits<double>::max();
  bool lo_open = false;  ///< lo itself is not allowed
  bool hi_open = false;  ///< hi itself is not allowed

  /// True when v is finite and in the range.
  constexpr bool contains(double v) const {
    if (!(v == v) || v == std::numeric_limits<double>::infinity() || v == -std::numeric_limits<double>::infinity())
      return false;
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  /// "[1, 100]", "(0, 1)", "> 0", ">= 1" (the spelling of the scenario schema tables).
  std::string text() const {
    auto num = [](double v) {  // 6 significant digits unless they do not give v back (2^22)
      std::ostringstream os;
      os.precision(6);
      os << v;
      if (std::stod(os.str()) == v) return os.str();
      std::ostringstream exact;
      exact.precision(17);
      exact << v;
      return exact.str();
    };
    const bool l = lo != -std::numeric_limits<double>::max(), h = hi != std::numeric_limits<double>::max();
    if (l && h) return std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
    if (l) return std::string(lo_open ? "> " : ">= ") + num(lo);
    if (h) return std::string(hi_open ? "< " : "<= ") + num(hi);
    return "any finite value";
  }
};

/// [lo, hi].
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
/// (lo, hi].
constexpr Range above(double lo, double hi = std::numeric_limits<double>::max()) { return {lo, hi, true, false}; }
/// [lo, hi).
constexpr Range below(double hi, double lo) { return {lo, hi, false, true}; }
/// (lo, hi).
constexpr Range open(double lo, double hi) { return {lo, hi, true, true}; }
/// [lo, inf).
constexpr Range at_least(double lo) { return {lo, std::numeric_limits<double>::max(), false, false}; }

/// One setting: its scenario key, the member that holds it, its range (numbers and
/// integers; for an enum the names of its values 0, 1, ... in `choices`), unit and doc line.
template <class S, class T>
struct Field {
  using Settings = S;
  using Value = T;
  const char* key;
  T S::*member;
  Range range;
  const char* unit;
  const char* doc;
  const char* const* choices = nullptr;  ///< enums: the names of the values 0 .. n_choices - 1
  int n_choices = 0;
  const char* hint = "";  ///< what to do when the value is refused ("" : use a value in the range)
};

namespace detail {
/// The range of an integer field: `r` clipped to the values of T and of int
/// (the scenario readers return int), so no conversion overflows.
template <class T>
constexpr Range integer_range(Range r) {
  const double tmax = double(std::numeric_limits<T>::max()) < double(INT_MAX) ? double(std::numeric_limits<T>::max())
                                                                               : double(INT_MAX);
  const double tmin = std::is_signed_v<T> ? double(INT_MIN) : 0.0;
  if (r.hi > tmax) r = {r.lo, tmax, r.lo_open, false};
  if (r.lo < tmin) r = {tmin, r.hi, false, r.hi_open};
  return r;
}
}  // namespace detail

/// A number or integer field.
template <class S, class T>
constexpr Field<S, T> field(const char* key, T S::*member, Range range, const char* unit, const char* doc,
                            const char* hint = "") {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) range = detail::integer_range<T>(range);
  return Field<S, T>{key, member, range, unit, doc, nullptr, 0, hint};
}
/// A boolean field.
template <class S>
constexpr Field<S, bool> flag(const char* key, bool S::*member, const char* doc) {
  return Field<S, bool>{key, member, Range{}, "", doc};
}
/// An enum field whose values 0 .. N-1 are named by `names`.
template <class S, class E, std::size_t N>
constexpr Field<S, E> choice(const char* key, E S::*member, const char* const (&names)[N], const char* doc) {
  return Field<S, E>{key, member, Range{}, "", doc, names, int(N)};
}

/// How refused settings are named: `where` (e.g. "file.json: ") then `prefix`
/// and the key ("search.growth"; the library's own: "MinTimeSettings.growth").
/// A scenario reader names them in the scenario's words and throws ScenarioError.
struct SettingNames {
  std::string where;
  std::string prefix;
  bool scenario = false;  ///< throw ScenarioError (a file's key) rather than InvalidArgument

  /// prefix + key.
  std::string key(std::string_view k) const { return prefix + std::string(k); }
  /// Throws "<where><prefix><key> = <value>: <what>".
  template <class V>
  [[noreturn]] void fail(std::string_view k, const V& value, const std::string& what) const {
    const std::string m = detail::message(where, key(k), " = ", value, ": ", what);
    if (scenario) throw ScenarioError(m);
    throw InvalidArgument(m);
  }
};

/// Calls f(field) for every field of S.
template <class S, class F>
constexpr void for_each_field(F&& f) {
  std::apply([&](const auto&... fd) { (f(fd), ...); }, S::fields());
}

/// The value of a field as a double (for ranges, messages and tables).
template <class T>
double field_value(const T& v) {
  if constexpr (std::is_enum_v<T>) return double(static_cast<int>(v));
  else return static_cast<double>(v);
}

/// Throws (InvalidArgument, or ScenarioError when names.scenario) naming the first
/// field of `s` outside its range, then checks the relations (S::check_relations).
template <class S>
void validate_settings(const S& s, const SettingNames& names) {
  for_each_field<S>([&](const auto& fd) {
    using T = typename std::decay_t<decltype(fd)>::Value;
    if constexpr (std::is_same_v<T, bool>) {
      return;  // any value
    } else if constexpr (std::is_enum_v<T>) {
      const int i = static_cast<int>(s.*(fd.member));
      if (i < 0 || i >= fd.n_choices) names.fail(fd.key, i, "not one of the allowed values");
    } else {
      const T& v = s.*(fd.member);
      if (!fd.range.contains(field_value(v)))
        names.fail(fd.key, v,
                   detail::message("must be ", fd.range.lo != -std::numeric_limits<double>::max() &&
                                                       fd.range.hi != std::numeric_limits<double>::max()
                                                   ? "in "
                                                   : "",
                                   fd.range.text(), *fd.unit ? std::string(" ") + fd.unit : std::string(), " (",
                                   fd.doc, "); ", *fd.hint ? fd.hint : "use a value in that range"));
    }
  });
  if constexpr (requires { s.check_relations(names); }) s.check_relations(names);
}

/// validate_settings with the library's names ("IlcSettings.samples"), InvalidArgument.
template <class S>
void validate_settings(const S& s) {
  validate_settings(s, SettingNames{"", std::string(S::settings_name) + ".", false});
}

}  // namespace flexinv
