#pragma once
/// \file scenario/settings.hpp
/// A Settings struct's scenario keys, from its field descriptors (settings.hpp):
/// the schema rows (key, type, range, default, unit, doc line — the default read
/// from the struct's own initializer) and the reader that fills the struct from
/// a validated scenario object and checks the relations between its fields,
/// naming keys in the scenario's words ("file.json: search.growth = ...").

#include "flexinv/io/json.hpp"
#include "flexinv/io/schema.hpp"
#include "flexinv/settings.hpp"

#include <string>
#include <type_traits>

namespace flexinv::scenario {

/// The schema row of one field under `at` ("search" -> "search.growth"), default from `defaults`.
template <class S, class T>
io::Key setting_key(const Field<S, T>& fd, const std::string& at, const S& defaults) {
  const std::string path = at.empty() ? std::string(fd.key) : at + "." + fd.key;
  const T& v = defaults.*(fd.member);
  if constexpr (std::is_same_v<T, bool>) {
    return io::Key(path, io::KeyType::boolean, fd.doc).def(v);
  } else if constexpr (std::is_enum_v<T>) {
    std::vector<std::string> names(fd.choices, fd.choices + fd.n_choices);
    io::Key k(path, io::KeyType::string, fd.doc);
    k.one_of(names).def(names.at(std::size_t(static_cast<int>(v))));
    return k;
  } else {
    io::Key k(path, std::is_integral_v<T> ? io::KeyType::integer : io::KeyType::number, fd.doc);
    k.min = fd.range.lo;
    k.max = fd.range.hi;
    k.min_open = fd.range.lo_open;
    k.max_open = fd.range.hi_open;
    if constexpr (std::is_integral_v<T>) k.def(static_cast<long long>(v));
    else k.def(static_cast<double>(v));
    return k.with_unit(fd.unit);
  }
}

/// Appends one row per field of S under `at`, defaults those of `defaults`
/// (the struct's own unless a caller's defaults differ on purpose).
template <class S>
void add_setting_keys(io::Schema& schema, const std::string& at, const S& defaults = S{}) {
  for_each_field<S>([&](const auto& fd) { schema.add(setting_key(fd, at, defaults)); });
}

/// Fills the fields of `s` given in `obj` (a JSON object already validated
/// against rows from add_setting_keys; null or absent keys keep s's values),
/// then checks the relations of S; ScenarioError "<file>: <at>.<key> = <value>: ...".
template <class S>
S read_settings(const io::Json& obj, const std::string& file, const std::string& at, S s = S{}) {
  if (obj.is_object()) {
    for_each_field<S>([&](const auto& fd) {
      using T = typename std::decay_t<decltype(fd)>::Value;
      const auto it = obj.find(fd.key);
      if (it == obj.end()) return;
      if constexpr (std::is_enum_v<T>) {
        const std::string name = it->template get<std::string>();
        for (int i = 0; i < fd.n_choices; ++i)
          if (name == fd.choices[i]) s.*(fd.member) = static_cast<T>(i);
      } else if constexpr (std::is_same_v<T, bool> || std::is_integral_v<T>) {
        s.*(fd.member) = it->template get<T>();
      } else {
        s.*(fd.member) = T(it->template get<double>());
      }
    });
  }
  validate_settings(s, SettingNames{file + ": ", at.empty() ? std::string() : at + ".", true});
  return s;
}

/// read_settings of the object at `at` in a validated scenario.
template <class S>
S read_settings(const io::Scenario& sc, const std::string& at, S s = S{}) {
  return read_settings(sc.has(at) ? sc.json(at) : io::Json(), sc.file(), at, std::move(s));
}

}  // namespace flexinv::scenario
