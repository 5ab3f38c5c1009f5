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
  // Transactional: every check before the first rename, then the previous
  // files moved aside, the new ones moved in, the previous ones deleted. A
  // failure at any step undoes the steps before it, so a failed commit leaves
  // the folder exactly as it was.
  std::error_code ec;
  const fs::path d(dir_);
  for (const auto& f : files_) {
    const auto st = fs::symlink_status(d / f.first, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw ScenarioError(detail::message("cannot write '", f.first, "' in output folder '", dir_, "': ",
                                          fs::is_directory(st) ? "a folder" : "something other than a file",
                                          " of that name is there; move it away or choose another --out"));
  }
  std::vector<std::pair<fs::path, fs::path>> aside;  // (final, backup) of the previous run's files
  std::vector<fs::path> placed;                      // finals moved in, still undoable
  auto undo = [&] {
    std::error_code e;
    for (auto it = placed.rbegin(); it != placed.rend(); ++it) fs::remove(*it, e);
    for (auto it = aside.rbegin(); it != aside.rend(); ++it) fs::rename(it->second, it->first, e);
  };
  for (const auto& f : files_) {
    const fs::path final_path = d / f.first;
    if (!fs::exists(fs::symlink_status(final_path, ec))) continue;
    const fs::path backup = d / ("." + f.first + ".previous-" + std::to_string(static_cast<long>(::getpid())));
    fs::rename(final_path, backup, ec);
    if (ec) {
      const std::string why = ec.message();
      undo();
      throw ScenarioError(detail::message("cannot replace '", f.first, "' in '", dir_, "': ", why,
                                          " (the folder is unchanged)"));
    }
    aside.emplace_back(final_path, backup);
  }
  for (const auto& f : files_) {
    const fs::path final_path = d / f.first;
    fs::rename(f.second, final_path, ec);
    if (ec) {
      const std::string why = ec.message();
      undo();
      throw ScenarioError(detail::message("cannot move '", f.second, "' to '", f.first, "' in '", dir_, "': ",
                                          why, " (the folder is unchanged)"));
    }
    placed.push_back(final_path);
  }
  for (const auto& a : aside) fs::remove(a.second, ec);
  committed_ = true;
}

std::vector<std::string> OutputFolder::names() const {
  std::vector<std::string> n;
  for (const auto& f : files_) n.push_back(f.first);
  return n;
}

}  // namespace flexinv::io
