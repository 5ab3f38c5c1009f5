#pragma once
/// \file ident/record.hpp
/// A measured input/output record for identification: a uniform time vector,
/// the zero-order-held inputs and the sampled outputs, with the names of the
/// file and columns they came from (so every complaint about the data can say
/// where it is), and the checks the identifiers run before they start.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <string>
#include <vector>

namespace flexinv::ident {

/// Bad measured data (non-uniform time, NaN, a constant input, too few samples
/// for the order asked, ...). The message names the file, the column and the
/// row, what was expected and what to do.
class DataError : public ScenarioError {
 public:
  using ScenarioError::ScenarioError;
};

/// One record: samples k = 0..N-1 at times(k) (uniform step h), inputs.col(k)
/// held constant on [t_k, t_k+1) (zero-order hold), outputs.col(k) measured at
/// t_k. The plant is taken to be at rest at times(0) (zero initial state).
/// Invariant (after validate_record): times strictly increasing and uniform,
/// inputs m x N, outputs p x N, all finite, every input channel varying.
struct Record {
  VectorXd times;    ///< N sample times [s]
  MatrixXd inputs;   ///< m x N, one row per input channel
  MatrixXd outputs;  ///< p x N, one row per output channel
  std::string source = "record";           ///< file name (or a label) for messages
  std::string time_name = "time";          ///< name of the time column
  std::vector<std::string> input_names;    ///< one per input row (empty: "u0", "u1", ...)
  std::vector<std::string> output_names;   ///< one per output row (empty: "y0", "y1", ...)

  /// Number of samples N.
  Eigen::Index samples() const { return times.size(); }
  /// Number of input channels m.
  Eigen::Index input_count() const { return inputs.rows(); }
  /// Number of output channels p.
  Eigen::Index output_count() const { return outputs.rows(); }
  /// Sample step h = (t_{N-1} - t_0) / (N - 1).
  double step() const;
  /// Name of input row j ("u<j>" when none was given).
  std::string input_name(Eigen::Index j) const;
  /// Name of output row i ("y<i>" when none was given).
  std::string output_name(Eigen::Index i) const;
};

/// A record from arrays (times N, inputs m x N, outputs p x N), validated.
Record make_record(VectorXd times, MatrixXd inputs, MatrixXd outputs,
                   std::string source = "record");

/// Throws DataError (naming source, column and 1-based data row) unless the
/// record satisfies its invariant: sizes agree, N >= 2, times finite, strictly
/// increasing and uniform (each step within `uniform_tol` relative of the mean
/// step), no NaN or infinity, no constant input channel.
void validate_record(const Record& r, double uniform_tol = 1e-6);

/// Throws DataError unless the record can support a model of `order` states
/// identified with `horizon` block rows: N >= 2 horizon + order-dependent
/// columns, horizon * outputs > order, and the input persistently exciting of
/// order 2 * horizon (the block Hankel matrix of the inputs has full row
/// rank); the message gives the reason and what to do.
void require_order_supported(const Record& r, int order, int horizon);

/// Reads a CSV file (one header line of column names, numeric cells, ',' as
/// separator) into a record with the named time, input and output columns,
/// then validates it. Throws DataError naming the file, column and row for a
/// missing column, a non-numeric or empty cell, a short row, and everything
/// validate_record refuses; ScenarioError if the file cannot be read.
Record read_record(const std::string& path, const std::string& time_column,
                   const std::vector<std::string>& input_columns,
                   const std::vector<std::string>& output_columns);

/// NRMSE fit in percent as MATLAB's `compare` reports it, per output channel:
/// 100 (1 - ||y - y_sim|| / ||y - mean(y)||); 100 is a perfect fit.
VectorXd nrmse_fit_percent(const MatrixXd& measured, const MatrixXd& simulated);

}  // namespace flexinv::ident
