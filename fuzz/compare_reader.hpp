#pragma once
// The fuzz target's view of flexinv-compare's reader: the file read (size,
// depth, duplicate keys, number range) and checked against the compare schema
// and its work limits (compare::check_scenario), i.e. everything read_scenario
// does before it builds the models (those steps need the whole library; their
// inputs are then inside the schema's ranges).
#include "flexinv/compare/schema.hpp"

#include <string>

namespace flexinv::apps::compare_reader {

inline void read(const std::string& file) { compare::check_scenario(io::read_json(file), file); }

}  // namespace flexinv::apps::compare_reader
