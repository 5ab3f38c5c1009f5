#pragma once
/// \file io/output.hpp
/// All-or-nothing output of one run: files are written under temporary names
/// in the output folder and renamed into place only when the run succeeds, so
/// an error leaves the previous run's files intact and no new file behind.

#include <string>
#include <utility>
#include <vector>

namespace flexinv::io {

/// The output folder of one run. Invariant: until commit(), no final name in
/// the folder has been touched. Not copyable.
class OutputFolder {
 public:
  /// Creates `dir` (and missing parents) and checks that a file can be created
  /// in it; ScenarioError naming the folder otherwise (before any work is done).
  explicit OutputFolder(std::string dir);
  /// Removes the temporary files and, when commit() was not reached, the
  /// folders this object created (if they are empty).
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// The folder.
  const std::string& dir() const { return dir_; }
  /// The temporary path to write the file `name` to (renamed to dir/name by
  /// commit()). ScenarioError when `name` is not a plain file name or was asked before.
  std::string path(const std::string& name);
  /// Renames every file into place; ScenarioError naming the file if a rename fails.
  void commit();
  /// The final names written (after commit) or pending (before).
  std::vector<std::string> names() const;

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;  // (name, temporary path)
  std::vector<std::string> created_;  // folders created here, outermost first
  bool committed_ = false;
};

}  // namespace flexinv::io
