#include "flexinv/io/json.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

namespace flexinv::io {

namespace {

/// Line and column (1-based) of byte `pos` in `text`.
std::string line_column(const std::string& text, std::size_t pos) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return detail::message("line ", line, ", column ", col);
}

/// The parser's message without nlohmann's "[json.exception.parse_error.101] "
/// id, which names no key and means nothing to the user.
std::string without_id(const char* what) {
  std::string s = what;
  if (s.rfind("[json.exception.", 0) == 0) {
    const auto end = s.find("] ");
    if (end != std::string::npos) s.erase(0, end + 2);
  }
  return s;
}

/// Throws when `text` holds a NUL byte: the parser would stop there and ignore
/// the rest (an unknown key after it included), so a scenario file is text.
void check_no_nul(const std::string& text, const std::string& where) {
  const auto pos = text.find('\0');
  if (pos != std::string::npos)
    throw ScenarioError(detail::message(where, ": ", line_column(text, pos),
                                        ": a NUL byte; a scenario file is text (remove it, or save the file as UTF-8)"));
}

/// Throws unless arrays/objects nest at most `max_depth` deep. A flat scan
/// (strings and comments skipped) before parsing: a 200,000-deep array would
/// otherwise parse fine and overflow the stack when copied or destroyed.
/// Comments end where the parser ends them: `//` at LF or CR (check_no_nul
/// has refused NUL before), so no bracket hides from the scan.
void check_depth(const std::string& text, const std::string& where, int max_depth) {
  int depth = 0;
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '"') {
      for (++i; i < n && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '/') {
      while (i < n && text[i] != '\n' && text[i] != '\r') ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '*') {
      for (i += 2; i + 1 < n && !(text[i] == '*' && text[i + 1] == '/'); ++i) {
      }
      ++i;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth)
        throw ScenarioError(detail::message(where, ": ", line_column(text, i), ": arrays/objects nest deeper than ",
                                            max_depth, " levels (the limit of a scenario file)"));
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

/// One open object or array while parsing: its path and, for objects, the keys seen.
struct Frame {
  bool object = false;
  std::string path;
  std::set<std::string> keys;
  std::string last_key;
  long index = 0;  // arrays: index of the next element
};

std::string child_path(const std::vector<Frame>& stack) {
  if (stack.empty()) return "";
  const Frame& f = stack.back();
  if (f.object) return f.path.empty() ? f.last_key : f.path + "." + f.last_key;
  return f.path + "[" + std::to_string(f.index) + "]";
}

}  // namespace

Json parse_json(const std::string& text, const std::string& where, const ReadLimits& limits) {
  if (text.size() > limits.max_bytes)
    throw ScenarioError(detail::message(where, ": ", text.size(), " bytes, more than the limit of ", limits.max_bytes,
                                        " bytes for a scenario file"));
  check_no_nul(text, where);
  check_depth(text, where, limits.max_depth);
  std::vector<Frame> stack;
  auto element_done = [&stack] {
    if (!stack.empty() && !stack.back().object) ++stack.back().index;
  };
  const Json::parser_callback_t cb = [&](int, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start: {
        Frame f;
        f.object = event == Json::parse_event_t::object_start;
        f.path = child_path(stack);
        stack.push_back(std::move(f));
        break;
      }
      case Json::parse_event_t::key: {
        Frame& f = stack.back();
        f.last_key = parsed.get<std::string>();
        if (!f.keys.insert(f.last_key).second)
          throw ScenarioError(detail::message(where, ": key '", child_path(stack),
                                              "' is given twice (JSON keeps only one; remove the other)"));
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        stack.pop_back();
        element_done();
        break;
      case Json::parse_event_t::value:
        // "\u0000" in a string: a file name would end there ("flexarm.json\u0000x" is flexarm.json)
        if (parsed.is_string() && parsed.get_ref<const std::string&>().find('\0') != std::string::npos)
          throw ScenarioError(detail::message(where, ": the string at '", child_path(stack),
                                              "' holds \\u0000 (a NUL character); remove it"));
        element_done();
        break;
    }
    return true;
  };
  try {
    return Json::parse(text, cb, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw ScenarioError(detail::message(where, ": not valid JSON (", without_id(e.what()), ")"));
  } catch (const nlohmann::json::out_of_range& e) {
    // 406: a literal such as 1e400 beyond the range of double
    throw ScenarioError(detail::message(where, ": a number is outside the range of double (", without_id(e.what()),
                                        "); numbers must be finite, below 1.8e308 in magnitude"));
  } catch (const nlohmann::json::exception& e) {
    throw ScenarioError(detail::message(where, ": cannot read (", without_id(e.what()), ")"));
  }
}

Json read_json(const std::string& path, const ReadLimits& limits) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st))
    throw ScenarioError(detail::message("cannot read scenario file '", path, "': no such file"));
  if (fs::is_directory(st))
    throw ScenarioError(detail::message("cannot read scenario file '", path, "': it is a folder, not a file"));
  if (fs::is_regular_file(st)) {
    const auto size = fs::file_size(path, ec);
    if (!ec && size > limits.max_bytes)
      throw ScenarioError(detail::message(path, ": ", size, " bytes, more than the limit of ", limits.max_bytes,
                                          " bytes for a scenario file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(detail::message("cannot read scenario file '", path, "'"));
  // read at most max_bytes + 1 (a FIFO or device has no size to check first)
  std::string text;
  char buf[65536];
  while (in && text.size() <= limits.max_bytes) {
    in.read(buf, sizeof buf);
    text.append(buf, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw ScenarioError(detail::message("reading scenario file '", path, "' failed"));
  return parse_json(text, path, limits);
}

void make_dirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw ScenarioError(detail::message("cannot create folder '", dir, "': ", ec.message()));
}

void write_json(const std::string& path, const Json& j) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  std::string text;
  try {
    text = j.dump(2) + '\n';
  } catch (const nlohmann::json::exception& e) {  // e.g. invalid UTF-8 in a string
    throw ScenarioError(detail::message("cannot serialize '", path, "' (", e.what(), ")"));
  }
  std::ofstream out(path, std::ios::binary);
  if (!out) throw ScenarioError(detail::message("cannot write '", path, "'"));
  out << text;
  out.close();
  if (!out) throw ScenarioError(detail::message("writing '", path, "' failed (disk full or file too large?)"));
}

VectorXd get_vector(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw ScenarioError(detail::message(where, ": key '", key, "' is missing"));
  const Json& a = j.at(key);
  if (!a.is_array())
    throw ScenarioError(detail::message(where, ": key '", key, "' = ", a.dump(), " must be an array of numbers"));
  VectorXd out(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number())
      throw ScenarioError(detail::message(where, ": ", key, "[", i, "] = ", a[i].dump(), " must be a number"));
    out[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  }
  return out;
}

VectorXcd get_complex_vector(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw ScenarioError(detail::message(where, ": key '", key, "' is missing"));
  const Json& a = j.at(key);
  if (!a.is_array())
    throw ScenarioError(detail::message(where, ": key '", key, "' must be an array"));
  VectorXcd out(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Json& e = a[i];
    if (e.is_number()) {
      out[static_cast<Eigen::Index>(i)] = {e.get<double>(), 0.0};
    } else if (e.is_array() && e.size() == 2 && e[0].is_number() && e[1].is_number()) {
      out[static_cast<Eigen::Index>(i)] = {e[0].get<double>(), e[1].get<double>()};
    } else {
      throw ScenarioError(detail::message(where, ": ", key, "[", i,
                                          "] must be a number or a [re, im] pair"));
    }
  }
  return out;
}

Json to_json(const VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace flexinv::io
