#pragma once
/// \file compare/schema.hpp
/// The schema of flexinv-compare's scenario files (one io::Schema table, printed
/// by `flexinv-compare --schema` into docs/scenario_schema.md) and the checks
/// that need no model: types, finiteness, ranges, unknown keys, wrong-kind
/// sections and the work limits. read_scenario() runs them before anything else;
/// they depend only on io/ (the fuzz target links nothing more).

#include "flexinv/io/json.hpp"
#include "flexinv/io/schema.hpp"

#include <string>

namespace flexinv::compare {

/// The app the files are for.
inline constexpr const char* kCompareApp = "flexinv-compare";

/// The scenario schema (version 1): plant, closed-loop and arm scenarios.
const io::Schema& scenario_schema();

/// Validates `j` against scenario_schema() and the work limits between keys
/// (docs/hardening.md); ScenarioError naming `file`, the key, the value and
/// the allowed range. No model is built (read_scenario checks the rest).
void check_scenario(const io::Json& j, const std::string& file);

}  // namespace flexinv::compare
