#include "flexinv/ident/record.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace flexinv::ident {

using flexinv::detail::message;

double Record::step() const {
  return times.size() < 2 ? 0.0 : (times(times.size() - 1) - times(0)) / double(times.size() - 1);
}

std::string Record::input_name(Eigen::Index j) const {
  return j < Eigen::Index(input_names.size()) ? input_names[std::size_t(j)] : message("u", j);
}

std::string Record::output_name(Eigen::Index i) const {
  return i < Eigen::Index(output_names.size()) ? output_names[std::size_t(i)] : message("y", i);
}

Record make_record(VectorXd times, MatrixXd inputs, MatrixXd outputs, std::string source) {
  Record r;
  r.times = std::move(times);
  r.inputs = std::move(inputs);
  r.outputs = std::move(outputs);
  r.source = std::move(source);
  validate_record(r);
  return r;
}

namespace {

void check_finite_rows(const Record& r, const MatrixXd& m, bool is_input) {
  for (Eigen::Index c = 0; c < m.rows(); ++c)
    for (Eigen::Index k = 0; k < m.cols(); ++k)
      if (!std::isfinite(m(c, k)))
        throw DataError(message(r.source, ": column '", is_input ? r.input_name(c) : r.output_name(c),
                                "', row ", k + 1, " (t = ", r.times(k), "): value ", m(c, k),
                                " is not finite; remove or interpolate the sample"));
}

}  // namespace

void validate_record(const Record& r, double uniform_tol) {
  const Eigen::Index n = r.samples();
  if (r.inputs.cols() != n || r.outputs.cols() != n)
    throw DataError(message(r.source, ": ", n, " time samples but ", r.inputs.cols(),
                            " input and ", r.outputs.cols(),
                            " output samples; every column needs one value per row"));
  if (r.inputs.rows() < 1) throw DataError(message(r.source, ": no input column; name at least one"));
  if (r.outputs.rows() < 1)
    throw DataError(message(r.source, ": no output column; name at least one"));
  if (n < 2)
    throw DataError(message(r.source, ": ", n, " rows; identification needs a record of many samples"));
  for (Eigen::Index k = 0; k < n; ++k)
    if (!std::isfinite(r.times(k)))
      throw DataError(message(r.source, ": column '", r.time_name, "', row ", k + 1, ": time ",
                              r.times(k), " is not finite"));
  for (Eigen::Index k = 1; k < n; ++k)
    if (!(r.times(k) > r.times(k - 1)))
      throw DataError(message(r.source, ": column '", r.time_name, "', row ", k + 1, ": time ",
                              r.times(k), " is not after the previous row's ", r.times(k - 1),
                              "; times must increase strictly (sort the record, drop duplicates)"));
  const double h = r.step();
  for (Eigen::Index k = 1; k < n; ++k) {
    const double hk = r.times(k) - r.times(k - 1);
    if (std::abs(hk - h) > uniform_tol * h)
      throw DataError(message(r.source, ": column '", r.time_name, "', row ", k + 1, ": step ", hk,
                              " differs from the mean step ", h, " by more than ", uniform_tol,
                              " relative; the identifiers need uniform sampling (resample the record)"));
  }
  check_finite_rows(r, r.inputs, true);
  check_finite_rows(r, r.outputs, false);
  for (Eigen::Index c = 0; c < r.inputs.rows(); ++c) {
    const double lo = r.inputs.row(c).minCoeff(), hi = r.inputs.row(c).maxCoeff();
    if (!(hi - lo > 1e-12 * std::max(1.0, std::max(std::abs(lo), std::abs(hi)))))
      throw DataError(message(r.source, ": input column '", r.input_name(c), "' is constant (", lo,
                              ") over all ", n, " rows: it does not excite the plant; record a "
                              "varying input (steps, chirp, PRBS, noise)"));
  }
}

void require_order_supported(const Record& r, int order, int horizon) {
  const Eigen::Index n = r.samples(), m = r.input_count(), p = r.output_count();
  if (order < 1)
    throw DataError(message(r.source, ": model order ", order, " asked; the order must be >= 1"));
  if (horizon < 1)
    throw DataError(message(r.source, ": horizon ", horizon, " asked; it must be >= 1"));
  if (Eigen::Index(horizon) * p <= order)
    throw DataError(message(r.source, ": order ", order, " needs a horizon of more than ", order / p,
                            " block rows with ", p, " output(s) (got ", horizon,
                            "); raise the horizon or lower the order"));
  const Eigen::Index rows = 2 * horizon * (m + p);
  const Eigen::Index cols = n - 2 * horizon + 1;
  if (cols < rows)
    throw DataError(message(r.source, ": ", n, " rows are too few for order ", order, " with horizon ",
                            horizon, ": the subspace method needs at least ",
                            rows + 2 * horizon - 1, " samples (", rows,
                            " Hankel columns); record longer or lower the order"));
  // Persistent excitation of order 2*horizon: the input block Hankel matrix has full row rank.
  const Eigen::Index ur = 2 * horizon * m;
  MatrixXd H(ur, cols);
  for (Eigen::Index b = 0; b < 2 * horizon; ++b) H.middleRows(b * m, m) = r.inputs.middleCols(b, cols);
  Eigen::JacobiSVD<MatrixXd> svd(H * H.transpose());
  const VectorXd s = svd.singularValues();
  const double tol = 1e-10 * s(0);
  Eigen::Index rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) rank += s(i) > tol;
  if (rank < ur)
    throw DataError(message(r.source, ": the input is not persistently exciting of order ",
                            2 * horizon, " (its block Hankel matrix has rank ", rank, " < ", ur,
                            "), so it cannot identify order ", order,
                            " with horizon ", horizon, "; an input made of few sinusoids or steps "
                            "excites few modes: use a richer input (PRBS, noise, chirp) or a lower order"));
}

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) {
    const auto b = c.find_first_not_of(" \t\r"), e = c.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? std::string() : c.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

Record read_record(const std::string& path, const std::string& time_column,
                   const std::vector<std::string>& input_columns,
                   const std::vector<std::string>& output_columns) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(message("cannot read '", path, "'"));
  std::string line;
  if (!std::getline(in, line))
    throw DataError(message(path, ": empty file; expected a header line of column names"));
  const auto header = split(line);
  auto index_of = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      std::string have;
      for (const auto& h : header) have += (have.empty() ? "'" : ", '") + h + "'";
      throw DataError(message(path, ": no column '", name, "' in the header (columns: ", have, ")"));
    }
    return std::size_t(it - header.begin());
  };
  const std::size_t tc = index_of(time_column);
  std::vector<std::size_t> ic, oc;
  for (const auto& c : input_columns) ic.push_back(index_of(c));
  for (const auto& c : output_columns) oc.push_back(index_of(c));
  std::vector<std::vector<double>> cols(header.size());
  long row = 0;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ++row;
    const auto cells = split(line);
    if (cells.size() != header.size())
      throw DataError(message(path, ": row ", row, " (line ", row + 1, ") has ", cells.size(),
                              " cells, expected ", header.size(), " like the header"));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const bool used = c == tc || std::find(ic.begin(), ic.end(), c) != ic.end() ||
                        std::find(oc.begin(), oc.end(), c) != oc.end();
      if (!used) continue;
      std::size_t pos = 0;
      double v = 0;
      bool okv = !cells[c].empty();
      if (okv) try {
          v = std::stod(cells[c], &pos);
          okv = pos == cells[c].size();
        } catch (const std::exception&) {
          okv = false;
        }
      if (!okv)
        throw DataError(message(path, ": column '", header[c], "', row ", row, " (line ", row + 1,
                                "): '", cells[c], "' is not a number"));
      cols[c].push_back(v);
    }
  }
  const Eigen::Index n = Eigen::Index(row);
  Record r;
  r.source = path;
  r.time_name = time_column;
  r.input_names = input_columns;
  r.output_names = output_columns;
  r.times = Eigen::Map<VectorXd>(cols[tc].data(), n);
  r.inputs.resize(Eigen::Index(ic.size()), n);
  r.outputs.resize(Eigen::Index(oc.size()), n);
  for (std::size_t j = 0; j < ic.size(); ++j)
    r.inputs.row(Eigen::Index(j)) = Eigen::Map<VectorXd>(cols[ic[j]].data(), n).transpose();
  for (std::size_t j = 0; j < oc.size(); ++j)
    r.outputs.row(Eigen::Index(j)) = Eigen::Map<VectorXd>(cols[oc[j]].data(), n).transpose();
  validate_record(r);
  return r;
}

VectorXd nrmse_fit_percent(const MatrixXd& measured, const MatrixXd& simulated) {
  flexinv::detail::require<DimensionError>(
      measured.rows() == simulated.rows() && measured.cols() == simulated.cols(),
      "nrmse_fit_percent: measured is ", measured.rows(), "x", measured.cols(), ", simulated ",
      simulated.rows(), "x", simulated.cols(), "; they must agree");
  VectorXd f(measured.rows());
  for (Eigen::Index i = 0; i < measured.rows(); ++i) {
    const double mean = measured.row(i).mean();
    const double den = (measured.row(i).array() - mean).matrix().norm();
    f(i) = 100.0 * (1.0 - (measured.row(i) - simulated.row(i)).norm() / den);
  }
  return f;
}

}  // namespace flexinv::ident
