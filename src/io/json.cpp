#include "flexinv/io/json.hpp"

#include <filesystem>
#include <fstream>

namespace flexinv::io {

Json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(detail::message("cannot read scenario file '", path, "'"));
  try {
    return Json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw ScenarioError(detail::message(path, ": not valid JSON (", e.what(), ")"));
  }
}

void make_dirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw ScenarioError(detail::message("cannot create folder '", dir, "': ", ec.message()));
}

void write_json(const std::string& path, const Json& j) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  std::ofstream out(path);
  if (!out) throw ScenarioError(detail::message("cannot write '", path, "'"));
  out << j.dump(2) << '\n';
}

VectorXd get_vector(const Json& j, const std::string& key, const std::string& where) {
  const auto v = get<std::vector<double>>(j, key, where);
  return Eigen::Map<const VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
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
