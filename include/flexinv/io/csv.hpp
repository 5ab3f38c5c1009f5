#pragma once
/// \file io/csv.hpp
/// Column CSV output for plotting: one header line, then one row per sample.

#include "flexinv/common.hpp"

#include <string>
#include <vector>

namespace flexinv::io {

/// Writes `columns` (all the same length) under `header` to `path`, with 17
/// significant digits. Throws ScenarioError if the file cannot be opened or a
/// write fails (the stream is checked after closing),
/// DimensionError if the sizes disagree.
void write_csv(const std::string& path, const std::vector<std::string>& header,
               const std::vector<VectorXd>& columns);

/// Reads a CSV written by write_csv (numeric columns, one header line).
/// Returns the header in `header` and the columns.
std::vector<VectorXd> read_csv(const std::string& path, std::vector<std::string>* header = nullptr);

}  // namespace flexinv::io
