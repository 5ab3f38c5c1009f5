#pragma once
/// \file io/schema.hpp
/// Declarative scenario schemas: one table of keys per app (JSON path, type,
/// range, default, unit, description) that validates a whole scenario before
/// any work, reads its values with the table's defaults, and prints itself as
/// the Markdown of docs/scenario_schema.md.

#include "flexinv/common.hpp"
#include "flexinv/io/json.hpp"

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace flexinv::io {

/// What a key holds.
enum class KeyType {
  number,         ///< a JSON number (not a boolean), finite, in [min, max]
  integer,        ///< a JSON integer (written without a fraction or exponent) in [min, max]
  boolean,        ///< true or false
  string,         ///< a string; one of `choices` when that is not empty
  text,           ///< free text (comments, descriptions): any string
  object,         ///< an object whose keys are the rows below it
  object_array,   ///< an array of objects whose keys are the rows "path[].key"
  number_array,   ///< an array of numbers, each in [min, max]
  integer_array,  ///< an array of integers, each in [min, max]
  complex_array,  ///< an array of numbers or [re, im] pairs, |re|, |im| <= max(|min|, |max|)
  matrix,         ///< an array of rows of equal length, numbers in [min, max]
  string_or_object,  ///< a file name (string) or an object whose keys are the rows below it
  string_array,   ///< an array of strings, each one of `choices` when that is not empty
  number_or_object,  ///< a number in [min, max] or an object whose keys are the rows below it
  string_or_object_array,  ///< a string (one of `choices` when not empty) or an array of objects (rows "path[].key")
  any,            ///< anything (free-form annotations such as "units"); not read
};

/// One key of a scenario file. Ranges are closed unless *_open is set.
struct Key {
  std::string path;   ///< dotted JSON path; elements of an object array: "list[].key"
  KeyType type = KeyType::number;
  bool required = false;  ///< must be present whenever its parent is
  double min = -std::numeric_limits<double>::max();  ///< smallest allowed value (entries of arrays)
  double max = std::numeric_limits<double>::max();   ///< largest allowed value
  bool min_open = false;  ///< min itself is not allowed
  bool max_open = false;  ///< max itself is not allowed
  Json default_value = nullptr;  ///< used when the key is absent (null: no default)
  std::string unit;      ///< physical unit ("s", "rad/s^2", "" for dimensionless)
  std::string doc;       ///< one line: what the key sets
  long min_items = 0;    ///< arrays: fewest entries (matrices: rows and columns)
  long max_items = 100000;  ///< arrays: most entries (a work limit)
  std::vector<std::string> choices = {};  ///< strings: the allowed values

  Key() = default;
  /// A row: `path`, `type`, one-line `doc` (the setters below fill the rest).
  Key(std::string p, KeyType t, std::string d) : path(std::move(p)), type(t), doc(std::move(d)) {}
  /// Marks the key required.
  Key& req() { required = true; return *this; }
  /// Closed range [lo, hi].
  Key& in(double lo, double hi) { min = lo; max = hi; return *this; }
  /// Range (lo, hi]: lo excluded.
  Key& above(double lo, double hi = std::numeric_limits<double>::max()) { min = lo; min_open = true; max = hi; return *this; }
  /// Range [lo, hi): hi excluded.
  Key& below(double hi, double lo = -std::numeric_limits<double>::max()) { max = hi; max_open = true; min = lo; return *this; }
  /// Default value when absent.
  Key& def(Json v) { default_value = std::move(v); return *this; }
  /// Physical unit.
  Key& with_unit(std::string u) { unit = std::move(u); return *this; }
  /// Array length limits.
  Key& items(long lo, long hi) { min_items = lo; max_items = hi; return *this; }
  /// Allowed strings.
  Key& one_of(std::vector<std::string> c) { choices = std::move(c); return *this; }
};

/// The keys of one app's scenario file.
struct Schema {
  std::string app;        ///< app name, e.g. "flexinv-optimal-inversion"
  std::string version;    ///< schema version written into summary.json ("1")
  std::vector<Key> keys;  ///< every key, parents before children

  /// The row of `path`, or nullptr.
  const Key* find(const std::string& path) const;
  /// Appends `k` (returns *this, for chaining).
  Schema& add(Key k);
  /// Appends a copy of every row under `from` re-rooted under `to`
  /// (e.g. the plant keys under "true_plant").
  Schema& copy_subtree(const std::string& from, const std::string& to);
};

/// Throws ScenarioError naming `file`, the JSON path, the value and the allowed
/// range/type on the first key that breaks the schema: wrong type, out of range,
/// unknown (with the closest known key when one is near), missing when required.
void validate(const Json& root, const Schema& schema, const std::string& file);

/// Levenshtein distance (for "did you mean" hints).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate closest to `word` when it is near (distance ≤ max(2, size/3)); "" otherwise.
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

/// The table of `schema` as Markdown (one row per key: key, type, range,
/// default, unit, description); docs/scenario_schema.md holds these verbatim.
std::string schema_markdown(const Schema& schema);

/// A scenario file read and validated against its schema; accessors return the
/// value at a dotted path or the schema's default. Construction throws
/// ScenarioError (see validate and read_json).
class Scenario {
 public:
  /// Reads `file` (limits of read_json) and validates it against `schema`.
  Scenario(const std::string& file, const Schema& schema);
  /// Validates an already parsed document (fuzzing, tests); `file` names it in messages.
  Scenario(Json root, const std::string& file, const Schema& schema);

  /// The file name used in messages.
  const std::string& file() const { return file_; }
  /// The parsed document.
  const Json& root() const { return root_; }
  /// True when the key at `path` is present.
  bool has(const std::string& path) const;
  /// The JSON at `path`, or the schema default (null when there is none).
  Json json(const std::string& path) const;
  /// A number key (or its default).
  double number(const std::string& path) const;
  /// An integer key (or its default).
  int integer(const std::string& path) const;
  /// A boolean key (or its default).
  bool boolean(const std::string& path) const;
  /// A string key (or its default).
  std::string string(const std::string& path) const;
  /// A number array.
  VectorXd vector(const std::string& path) const;
  /// A complex array (numbers or [re, im] pairs).
  VectorXcd complex_vector(const std::string& path) const;
  /// A matrix (array of rows).
  MatrixXd matrix(const std::string& path) const;
  /// ScenarioError "<file>: <path> = <value>: <what>" (for relations between keys).
  [[noreturn]] void fail(const std::string& path, const std::string& what) const;

 private:
  const Json* lookup(const std::string& path) const;
  const Key& row(const std::string& path) const;
  Json root_;
  std::string file_;
  const Schema* schema_;
};

/// Reads the number/array value `j` of a row as Eigen types (no checks: validate first).
VectorXd json_vector(const Json& j);
/// Complex array as VectorXcd (no checks: validate first).
VectorXcd json_complex_vector(const Json& j);
/// Array of rows as a matrix (no checks: validate first).
MatrixXd json_matrix(const Json& j);

}  // namespace flexinv::io
