#include "flexinv/io/schema.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace flexinv::io {

namespace {

const char* type_name(KeyType t) {
  switch (t) {
    case KeyType::number: return "number";
    case KeyType::integer: return "integer";
    case KeyType::boolean: return "boolean";
    case KeyType::string: return "string";
    case KeyType::text: return "text";
    case KeyType::object: return "object";
    case KeyType::object_array: return "array of objects";
    case KeyType::number_array: return "array of numbers";
    case KeyType::integer_array: return "array of integers";
    case KeyType::complex_array: return "array of numbers or [re, im]";
    case KeyType::matrix: return "array of rows of numbers";
    case KeyType::string_or_object: return "file name or object";
    case KeyType::string_array: return "array of strings";
    case KeyType::number_or_object: return "number or object";
    case KeyType::string_or_object_array: return "string or array of objects";
    case KeyType::any: return "any";
  }
  return "?";
}

std::string num(double v) {
  if (v == std::numeric_limits<double>::max()) return "inf";
  if (v == -std::numeric_limits<double>::max()) return "-inf";
  // 6 significant digits unless they do not give v back (4194304 = 2^22, 1000001)
  for (const int digits : {6, 17}) {
    std::ostringstream os;
    os.precision(digits);
    os << v;
    if (digits == 17 || std::stod(os.str()) == v) return os.str();
  }
  return "";
}

bool has_range(const Key& k) {
  return k.min != -std::numeric_limits<double>::max() || k.max != std::numeric_limits<double>::max();
}

/// "[1, 100]", "(0, 1)", "> 0", ...
std::string range_text(const Key& k) {
  const bool lo = k.min != -std::numeric_limits<double>::max(), hi = k.max != std::numeric_limits<double>::max();
  if (lo && hi)
    return detail::message(k.min_open ? "(" : "[", num(k.min), ", ", num(k.max), k.max_open ? ")" : "]");
  if (lo) return detail::message(k.min_open ? "> " : ">= ", num(k.min));
  if (hi) return detail::message(k.max_open ? "< " : "<= ", num(k.max));
  return "";
}

bool in_range(const Key& k, double v) {
  if (!std::isfinite(v)) return false;
  if (k.min_open ? !(v > k.min) : !(v >= k.min)) return false;
  if (k.max_open ? !(v < k.max) : !(v <= k.max)) return false;
  return true;
}

std::string show(const Json& v) {
  std::string s = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

/// What the key accepts, for messages: "an integer in [1, 100] (s)".
std::string expected(const Key& k) {
  std::string e;
  switch (k.type) {
    case KeyType::number: e = "a number"; break;
    case KeyType::integer: e = "an integer"; break;
    case KeyType::boolean: e = "true or false"; break;
    case KeyType::string:
    case KeyType::text: e = "a string"; break;
    case KeyType::object: e = "an object"; break;
    case KeyType::object_array: e = "an array of objects"; break;
    case KeyType::number_array: e = "an array of numbers"; break;
    case KeyType::integer_array: e = "an array of integers"; break;
    case KeyType::complex_array: e = "an array of numbers or [re, im] pairs"; break;
    case KeyType::matrix: e = "an array of rows (arrays of numbers of equal length)"; break;
    case KeyType::string_or_object: e = "a file name or an object"; break;
    case KeyType::string_array: e = "an array of strings"; break;
    case KeyType::number_or_object: e = "a number or an object"; break;
    case KeyType::string_or_object_array: e = "a string or an array of objects"; break;
    case KeyType::any: e = "anything"; break;
  }
  if (!k.choices.empty()) {
    e += ", one of";
    for (std::size_t i = 0; i < k.choices.size(); ++i) e += (i ? ", \"" : " \"") + k.choices[i] + "\"";
  }
  if (has_range(k)) {
    const bool array = k.type != KeyType::number && k.type != KeyType::integer && k.type != KeyType::number_or_object;
    const std::string r = range_text(k);  // "[1, 100]", "(0, 1)" read "in ..."; "> 0" reads as it is
    e += array ? " with entries " : " ";
    e += (r[0] == '>' || r[0] == '<' ? "" : "in ") + r;
  }
  if (!k.unit.empty()) e += " (" + k.unit + ")";
  return e;
}

std::string parent_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? "" : path.substr(0, dot);
}

std::string leaf_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

struct Validator {
  const Schema& schema;
  const std::string& file;

  [[noreturn]] void fail(const std::string& path, const Json& v, const Key& k, const std::string& why = "") const {
    throw ScenarioError(detail::message(file, ": ", path, " = ", show(v), (why.empty() ? "" : ": " + why),
                                        ": expected ", expected(k), (k.doc.empty() ? "" : " — " + k.doc)));
  }

  bool integral(const Json& v) const { return v.is_number_integer(); }

  void number_in_range(const std::string& path, const Json& whole, const Json& v, const Key& k, bool integer) const {
    if (!v.is_number() || (integer && !integral(v))) {
      std::string why;
      if (v.is_boolean()) why = "a boolean is not a number";
      else if (integer && v.is_number_float() && std::isfinite(v.get<double>()) &&
               v.get<double>() == std::floor(v.get<double>()) && std::abs(v.get<double>()) < 1e15)
        why = "write integers without a fraction or an exponent";
      fail(path, whole, k, why);
    }
    if (!in_range(k, v.get<double>())) fail(path, whole, k, "out of range");
  }

  void items(const std::string& path, const Json& v, const Key& k) const {
    const long n = static_cast<long>(v.size());
    if (n < k.min_items || n > k.max_items)
      fail(path, v, k, detail::message(n, " entries; allowed ", k.min_items, " to ", k.max_items));
  }

  void choice(const std::string& path, const Json& v, const Key& k) const {
    if (!v.is_string()) fail(path, v, k);
    if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), v.get<std::string>()) == k.choices.end()) {
      const std::string near = closest(v.get<std::string>(), k.choices);
      fail(path, v, k, near.empty() ? "not an allowed value" : "not an allowed value (did you mean \"" + near + "\"?)");
    }
  }

  void objects(const std::string& path, const std::string& row, const Json& v, const Key& k) const {
    if (!v.is_array()) fail(path, v, k);
    items(path, v, k);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string p = detail::message(path, "[", i, "]");
      if (!v[i].is_object()) fail(p, v[i], k, "each entry must be an object");
      object(p, row + "[]", v[i]);
    }
  }

  void value(const std::string& path, const std::string& row, const Json& v, const Key& k) const {
    switch (k.type) {
      case KeyType::number:
      case KeyType::integer:
        number_in_range(path, v, v, k, k.type == KeyType::integer);
        break;
      case KeyType::boolean:
        if (!v.is_boolean()) fail(path, v, k);
        break;
      case KeyType::string:
        choice(path, v, k);
        break;
      case KeyType::string_array:
        if (!v.is_array()) fail(path, v, k);
        items(path, v, k);
        for (std::size_t i = 0; i < v.size(); ++i) choice(detail::message(path, "[", i, "]"), v[i], k);
        break;
      case KeyType::number_or_object:
        if (v.is_object()) {
          object(path, row, v);
        } else {
          number_in_range(path, v, v, k, false);
        }
        break;
      case KeyType::string_or_object_array:
        if (v.is_string()) {
          choice(path, v, k);
        } else {
          objects(path, row, v, k);
        }
        break;
      case KeyType::text:
        if (!v.is_string()) fail(path, v, k);
        break;
      case KeyType::object:
        if (!v.is_object()) fail(path, v, k);
        object(path, row, v);
        break;
      case KeyType::string_or_object:
        if (v.is_string()) break;
        if (!v.is_object()) fail(path, v, k);
        object(path, row, v);
        break;
      case KeyType::object_array:
        objects(path, row, v, k);
        break;
      case KeyType::number_array:
      case KeyType::integer_array:
        if (!v.is_array()) fail(path, v, k);
        items(path, v, k);
        for (std::size_t i = 0; i < v.size(); ++i)
          number_in_range(detail::message(path, "[", i, "]"), v[i], v[i], k, k.type == KeyType::integer_array);
        break;
      case KeyType::complex_array:
        if (!v.is_array()) fail(path, v, k);
        items(path, v, k);
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string p = detail::message(path, "[", i, "]");
          const Json& e = v[i];
          if (e.is_number()) {
            number_in_range(p, e, e, k, false);
          } else if (e.is_array() && e.size() == 2) {
            number_in_range(p + "[0]", e, e[0], k, false);
            number_in_range(p + "[1]", e, e[1], k, false);
          } else {
            fail(p, e, k);
          }
        }
        break;
      case KeyType::matrix: {
        if (!v.is_array() || v.empty() || !v[0].is_array()) fail(path, v, k);
        items(path, v, k);
        const std::size_t cols = v[0].size();
        for (std::size_t r = 0; r < v.size(); ++r) {
          const std::string p = detail::message(path, "[", r, "]");
          if (!v[r].is_array()) fail(p, v[r], k, "each row must be an array");
          if (v[r].size() != cols) fail(p, v[r], k, detail::message("row has ", v[r].size(), " entries, row 0 has ", cols));
          items(p, v[r], k);
          for (std::size_t c = 0; c < cols; ++c) number_in_range(detail::message(p, "[", c, "]"), v[r][c], v[r][c], k, false);
        }
        break;
      }
      case KeyType::any:
        break;
    }
  }

  /// Checks the keys of object `v` at JSON path `path` against the rows under `row`.
  void object(const std::string& path, const std::string& row, const Json& v) const {
    std::vector<const Key*> children;
    for (const auto& k : schema.keys)
      if (parent_of(k.path) == row) children.push_back(&k);
    for (auto it = v.begin(); it != v.end(); ++it) {
      const std::string p = path.empty() ? it.key() : path + "." + it.key();
      const Key* k = nullptr;
      for (const Key* c : children)
        if (leaf_of(c->path) == it.key()) k = c;
      if (!k) {
        std::vector<std::string> names;
        for (const Key* c : children) names.push_back(leaf_of(c->path));
        const std::string near = closest(it.key(), names);
        std::string known;
        for (std::size_t i = 0; i < names.size(); ++i) known += (i ? ", " : "") + names[i];
        throw ScenarioError(detail::message(
            file, ": unknown key '", p, "'",
            near.empty() ? "" : " (did you mean '" + (path.empty() ? near : path + "." + near) + "'?)",
            "; known keys ", path.empty() ? "at the top level" : "in '" + path + "'", ": ", known));
      }
      value(p, k->path, it.value(), *k);
    }
    for (const Key* c : children)
      if (c->required && !v.contains(leaf_of(c->path))) {
        const std::string p = path.empty() ? leaf_of(c->path) : path + "." + leaf_of(c->path);
        throw ScenarioError(detail::message(file, ": key '", p, "' is missing: expected ", expected(*c),
                                            (c->doc.empty() ? "" : " — " + c->doc)));
      }
  }
};

/// Splits "a.b[2].c" into segments {"a", "b[2]", "c"}.
std::vector<std::string> segments(const std::string& path) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : path) {
    if (c == '.') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// "list[3].key" -> "list[].key" (the row of an element's key).
std::string row_path(const std::string& path) {
  std::string out;
  bool skip = false;
  for (char c : path) {
    if (c == '[') {
      out += "[]";
      skip = true;
    } else if (c == ']') {
      skip = false;
    } else if (!skip) {
      out += c;
    }
  }
  return out;
}

}  // namespace

const Key* Schema::find(const std::string& path) const {
  for (const auto& k : keys)
    if (k.path == path) return &k;
  return nullptr;
}

Schema& Schema::add(Key k) {
  keys.push_back(std::move(k));
  return *this;
}

Schema& Schema::copy_subtree(const std::string& from, const std::string& to) {
  std::vector<Key> add_rows;
  for (const auto& k : keys)
    if (k.path.rfind(from + ".", 0) == 0) {
      Key c = k;
      c.path = to + k.path.substr(from.size());
      add_rows.push_back(std::move(c));
    }
  for (auto& k : add_rows) keys.push_back(std::move(k));
  return *this;
}

void validate(const Json& root, const Schema& schema, const std::string& file) {
  if (!root.is_object())
    throw ScenarioError(detail::message(file, ": the scenario must be a JSON object {...} (got ", show(root), ")"));
  Validator{schema, file}.object("", "", root);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string schema_markdown(const Schema& schema) {
  std::ostringstream os;
  os << "| key | type | range | default | unit | description |\n";
  os << "|---|---|---|---|---|---|\n";
  for (const auto& k : schema.keys) {
    std::string range = range_text(k);
    if (!k.choices.empty()) {
      range.clear();
      for (std::size_t i = 0; i < k.choices.size(); ++i) range += (i ? ", " : "") + ("`\"" + k.choices[i] + "\"`");
    }
    const bool array = k.type == KeyType::number_array || k.type == KeyType::integer_array ||
                       k.type == KeyType::complex_array || k.type == KeyType::matrix ||
                       k.type == KeyType::object_array || k.type == KeyType::string_array ||
                       k.type == KeyType::string_or_object_array;
    if (array && (k.min_items > 0 || k.max_items != 100000))
      range += (range.empty() ? "" : "; ") + detail::message(k.min_items, "–", k.max_items, " entries");
    std::string def = k.required ? "required" : (k.default_value.is_null() ? "—" : "`" + k.default_value.dump() + "`");
    os << "| `" << k.path << "` | " << type_name(k.type) << " | " << range << " | " << def << " | " << k.unit
       << " | " << k.doc << " |\n";
  }
  return os.str();
}

Scenario::Scenario(const std::string& file, const Schema& schema) : Scenario(read_json(file), file, schema) {}

Scenario::Scenario(Json root, const std::string& file, const Schema& schema)
    : root_(std::move(root)), file_(file), schema_(&schema) {
  validate(root_, schema, file_);
}

const Json* Scenario::lookup(const std::string& path) const {
  const Json* j = &root_;
  for (const std::string& seg : segments(path)) {
    std::string name = seg;
    long index = -1;
    if (const auto b = seg.find('['); b != std::string::npos) {
      name = seg.substr(0, b);
      index = std::stol(seg.substr(b + 1));
    }
    if (!j->is_object() || !j->contains(name)) return nullptr;
    j = &j->at(name);
    if (index >= 0) {
      if (!j->is_array() || index >= static_cast<long>(j->size())) return nullptr;
      j = &(*j)[static_cast<std::size_t>(index)];
    }
  }
  return j;
}

const Key& Scenario::row(const std::string& path) const {
  const Key* k = schema_->find(row_path(path));
  detail::require<ScenarioError>(k != nullptr, "internal: '", path, "' is not in the schema of ", schema_->app);
  return *k;
}

bool Scenario::has(const std::string& path) const { return lookup(path) != nullptr; }

Json Scenario::json(const std::string& path) const {
  const Key& k = row(path);
  const Json* j = lookup(path);
  return j ? *j : k.default_value;
}

namespace {
[[noreturn]] void no_value(const std::string& file, const std::string& path) {
  throw ScenarioError(detail::message(file, ": key '", path, "' is missing (it has no default)"));
}
}  // namespace

double Scenario::number(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_number()) no_value(file_, path);
  return v.get<double>();
}

int Scenario::integer(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_number_integer()) no_value(file_, path);
  return v.get<int>();  // validated to the row's range, which is within int
}

bool Scenario::boolean(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_boolean()) no_value(file_, path);
  return v.get<bool>();
}

std::string Scenario::string(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_string()) no_value(file_, path);
  return v.get<std::string>();
}

VectorXd Scenario::vector(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_array()) no_value(file_, path);
  return json_vector(v);
}

VectorXcd Scenario::complex_vector(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_array()) no_value(file_, path);
  return json_complex_vector(v);
}

MatrixXd Scenario::matrix(const std::string& path) const {
  const Json v = json(path);
  if (!v.is_array()) no_value(file_, path);
  return json_matrix(v);
}

void Scenario::fail(const std::string& path, const std::string& what) const {
  const Json* j = lookup(path);
  throw ScenarioError(detail::message(file_, ": ", path, j ? " = " + show(*j) : std::string(" (absent)"), ": ", what));
}

VectorXd json_vector(const Json& j) {
  VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v[static_cast<Eigen::Index>(i)] = j[i].get<double>();
  return v;
}

VectorXcd json_complex_vector(const Json& j) {
  VectorXcd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Json& e = j[i];
    v[static_cast<Eigen::Index>(i)] = e.is_number() ? std::complex<double>(e.get<double>(), 0.0)
                                                    : std::complex<double>(e[0].get<double>(), e[1].get<double>());
  }
  return v;
}

MatrixXd json_matrix(const Json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size()), cols = static_cast<Eigen::Index>(j.empty() ? 0 : j[0].size());
  MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c)
      m(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  return m;
}

}  // namespace flexinv::io
