#pragma once
/// \file io/json.hpp
/// Scenario files in (JSON), summaries out, with errors that name the file and
/// the key.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace flexinv::io {

using Json = nlohmann::json;

/// Parses the JSON file at `path`; ScenarioError naming the file and the line
/// on a syntax error or a missing file.
Json read_json(const std::string& path);

/// Writes `j` indented by two spaces to `path` (creating parent folders).
void write_json(const std::string& path, const Json& j);

/// Creates the folder `dir` and its parents; ScenarioError if it cannot.
void make_dirs(const std::string& dir);

/// j[key] converted to T; ScenarioError "<where>: key 'key' is missing" or
/// "... must be <type>" otherwise. `where` names the file / object.
template <class T>
T get(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw ScenarioError(detail::message(where, ": key '", key, "' is missing"));
  try {
    return j.at(key).get<T>();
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
