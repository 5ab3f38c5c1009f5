#include "flexinv/io/csv.hpp"

#include "flexinv/error.hpp"

#include <fstream>
#include <sstream>

namespace flexinv::io {

void write_csv(const std::string& path, const std::vector<std::string>& header,
               const std::vector<VectorXd>& columns) {
  detail::require_size("write_csv: columns", static_cast<long>(columns.size()),
                       static_cast<long>(header.size()), "one column per header name");
  const Eigen::Index rows = columns.empty() ? 0 : columns.front().size();
  for (std::size_t c = 0; c < columns.size(); ++c)
    detail::require<DimensionError>(columns[c].size() == rows, "write_csv: column '", header[c],
                                    "' has ", columns[c].size(), " rows, expected ", rows);
  std::ofstream out(path);
  if (!out) throw ScenarioError(detail::message("cannot write '", path, "'"));
  out.precision(17);
  for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "," : "") << header[c];
  out << '\n';
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c][r];
    out << '\n';
  }
  out.close();  // flushes: a full disk shows here
  if (!out) throw ScenarioError(detail::message("writing '", path, "' failed (disk full or file too large?)"));
}

std::vector<VectorXd> read_csv(const std::string& path, std::vector<std::string>* header) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(detail::message("cannot read '", path, "'"));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) names.push_back(cell);
  }
  std::vector<std::vector<double>> cols(names.size());
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::size_t c = 0;
    while (std::getline(ss, cell, ',')) {
      if (c >= cols.size())
        throw ScenarioError(detail::message(path, ":", lineno, ": more cells than header names"));
      try {
        cols[c++].push_back(std::stod(cell));
      } catch (const std::exception&) {
        throw ScenarioError(detail::message(path, ":", lineno, ": '", cell, "' is not a number"));
      }
    }
    if (c != cols.size())
      throw ScenarioError(detail::message(path, ":", lineno, ": ", c, " cells, expected ",
                                          cols.size()));
  }
  std::vector<VectorXd> out;
  for (auto& c : cols) out.push_back(Eigen::Map<VectorXd>(c.data(), static_cast<Eigen::Index>(c.size())));
  if (header) *header = names;
  return out;
}

}  // namespace flexinv::io
