#pragma once
/// \file io/json.hpp
/// Scenario files in (JSON), summaries out, with errors that name the file and
/// the key.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace flexinv::io {

using Json = nlohmann::json;

/// Limits of read_json / parse_json (a scenario is a few kB, a dozen levels deep).
struct ReadLimits {
  std::uintmax_t max_bytes = 16u << 20;  ///< largest file accepted; default 16 MiB
  int max_depth = 32;                    ///< deepest nesting of arrays/objects; default 32
};

/// Parses the JSON file at `path` (comments allowed); ScenarioError naming the
/// file on a missing file, a folder, a file over limits.max_bytes, a syntax
/// error (with line and column), a number outside the range of double,
/// nesting deeper than limits.max_depth, or a key given twice in one object.
Json read_json(const std::string& path, const ReadLimits& limits = {});

/// parse_json(text): the checks of read_json on text in memory; `where` names it.
Json parse_json(const std::string& text, const std::string& where, const ReadLimits& limits = {});

/// Writes `j` indented by two spaces to `path` (creating parent folders);
/// ScenarioError when the file cannot be opened or any write fails (checked
/// after closing, so a full disk is reported).
void write_json(const std::string& path, const Json& j);

/// Creates the folder `dir` and its parents; ScenarioError if it cannot.
void make_dirs(const std::string& dir);

/// j[key] converted to T; ScenarioError "<where>: key 'key' is missing" or
/// "... must be <type>" otherwise. `where` names the file / object. Strict:
/// an integer T takes only a JSON integer within T's range, a floating T only
/// a number, bool only a boolean (nlohmann alone converts 2.7 or true to int).
template <class T>
T get(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw ScenarioError(detail::message(where, ": key '", key, "' is missing"));
  const Json& v = j.at(key);
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean())
      throw ScenarioError(detail::message(where, ": key '", key, "' = ", v.dump(), " must be true or false"));
  } else if constexpr (std::is_integral_v<T>) {
    bool ok = false;
    if (v.is_number_unsigned()) {
      ok = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    } else if (v.is_number_integer()) {
      const std::int64_t i = v.get<std::int64_t>();
      ok = i >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
           (i <= 0 || static_cast<std::uint64_t>(i) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max()));
    }
    if (!ok)
      throw ScenarioError(detail::message(where, ": key '", key, "' = ", v.dump(), " must be an integer in [",
                                          +std::numeric_limits<T>::min(), ", ", +std::numeric_limits<T>::max(), "]"));
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!v.is_number())
      throw ScenarioError(detail::message(where, ": key '", key, "' = ", v.dump(), " must be a number"));
  }
  try {
    return v.get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw ScenarioError(detail::message(where, ": key '", key, "' has the wrong type (",
                                        e.what(), ")"));
  }
}

/// j[key] converted to T, or `fallback` when the key is absent.
template <class T>
T get_or(const Json& j, const std::string& key, const T& fallback, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return get<T>(j, key, where);
}

/// A JSON array of numbers as a vector; ScenarioError otherwise.
VectorXd get_vector(const Json& j, const std::string& key, const std::string& where);

/// A JSON array of [re, im] pairs or numbers as complex values (poles, zeros).
VectorXcd get_complex_vector(const Json& j, const std::string& key, const std::string& where);

/// An Eigen vector as a JSON array.
Json to_json(const VectorXd& v);

}  // namespace flexinv::io
