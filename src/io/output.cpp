#include "flexinv/io/output.hpp"

#include "flexinv/error.hpp"

#include <filesystem>
#include <fstream>
#include <system_error>
#include <unistd.h>

namespace flexinv::io {

namespace fs = std::filesystem;

namespace {
std::string temporary_name(const std::string& name) {
  return "." + name + ".tmp-" + std::to_string(static_cast<long>(::getpid()));
}
}  // namespace

OutputFolder::OutputFolder(std::string dir) : dir_(std::move(dir)) {
  if (dir_.empty()) throw ScenarioError("output folder: the name is empty");
  std::error_code ec;
  const fs::path p(dir_);
  if (fs::exists(p, ec) && !fs::is_directory(p, ec))
    throw ScenarioError(detail::message("output folder '", dir_, "' exists and is not a folder"));
  // remember which folders are new, to remove them again if the run fails
  for (fs::path q = p; !q.empty() && !fs::exists(q, ec); q = q.parent_path()) {
    created_.insert(created_.begin(), q.string());
    if (q == q.parent_path()) break;
  }
  fs::create_directories(p, ec);
  if (ec) {
    created_.clear();
    throw ScenarioError(detail::message("cannot create output folder '", dir_, "': ", ec.message()));
  }
  const std::string probe = (p / temporary_name("probe")).string();
  {
    std::ofstream f(probe);
    if (!f) {
      for (auto it = created_.rbegin(); it != created_.rend(); ++it) fs::remove(*it, ec);
      created_.clear();
      throw ScenarioError(detail::message("cannot write into output folder '", dir_, "'"));
    }
  }
  fs::remove(probe, ec);
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  for (const auto& f : files_) fs::remove(f.second, ec);
  if (!committed_)
    for (auto it = created_.rbegin(); it != created_.rend(); ++it)
      if (fs::is_empty(*it, ec)) fs::remove(*it, ec);
}

std::string OutputFolder::path(const std::string& name) {
  detail::require<ScenarioError>(!name.empty() && name.find('/') == std::string::npos && name != "." && name != "..",
                                 "output file name '", name, "' must be a plain file name");
  for (const auto& f : files_)
    detail::require<ScenarioError>(f.first != name, "output file '", name, "' is written twice in one run");
  files_.emplace_back(name, (fs::path(dir_) / temporary_name(name)).string());
  return files_.back().second;
}

void OutputFolder::commit() {
  std::error_code ec;
  for (const auto& f : files_) {
    fs::rename(f.second, fs::path(dir_) / f.first, ec);
    if (ec)
      throw ScenarioError(detail::message("cannot move '", f.second, "' to '", f.first, "' in '", dir_,
                                          "': ", ec.message()));
  }
  committed_ = true;
}

std::vector<std::string> OutputFolder::names() const {
  std::vector<std::string> n;
  for (const auto& f : files_) n.push_back(f.first);
  return n;
}

}  // namespace flexinv::io
