// All-or-nothing output: nothing under a final name until commit(); an
// abandoned run leaves the previous files intact and no new file or folder.
#include <catch2/catch.hpp>

#include "support/files.hpp"

#include <flexinv/io/json.hpp>
#include <flexinv/io/output.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

using namespace flexinv;
namespace fs = std::filesystem;

namespace {
fs::path fresh(const std::string& name) {
  const auto d = fs::temp_directory_path() / "flexinv_test_io_output" / name;
  fs::remove_all(d);
  return d;
}
using flexinv::testing::slurp;
std::size_t entries(const fs::path& d) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator{}));
}
}  // namespace

TEST_CASE("commit renames every file into place, nothing is visible before") {
  const auto d = fresh("commit");
  {
    io::OutputFolder out(d.string());
    io::write_json(out.path("summary.json"), io::Json{{"run", 2}});
    std::ofstream(out.path("a.csv")) << "t\n1\n";
    REQUIRE(!fs::exists(d / "summary.json"));
    REQUIRE(!fs::exists(d / "a.csv"));
    out.commit();
  }
  REQUIRE(io::read_json((d / "summary.json").string())["run"] == 2);
  REQUIRE(slurp(d / "a.csv") == "t\n1\n");
  REQUIRE(entries(d) == 2);  // no temporary left
}

TEST_CASE("an abandoned run leaves the previous run's files intact and nothing new") {
  const auto d = fresh("abandon");
  fs::create_directories(d);
  std::ofstream(d / "summary.json") << "{\"run\": 1}\n";
  std::ofstream(d / "ilc.csv") << "old\n";
  try {
    io::OutputFolder out(d.string());
    io::write_json(out.path("summary.json"), io::Json{{"run", 2}});
    std::ofstream(out.path("regulation.csv")) << "new\n";
    throw std::runtime_error("a later method failed");
  } catch (const std::runtime_error&) {
  }
  REQUIRE(slurp(d / "summary.json") == "{\"run\": 1}\n");
  REQUIRE(slurp(d / "ilc.csv") == "old\n");
  REQUIRE(!fs::exists(d / "regulation.csv"));
  REQUIRE(entries(d) == 2);
}

TEST_CASE("folders created by an abandoned run are removed again, bad folders fail up front") {
  const auto root = fresh("created");
  { io::OutputFolder out((root / "a" / "b").string()); }
  REQUIRE(!fs::exists(root));
  fs::create_directories(root);
  std::ofstream(root / "file") << "x";
  REQUIRE_THROWS_AS(io::OutputFolder((root / "file").string()), ScenarioError);          // a file, not a folder
  REQUIRE_THROWS_AS(io::OutputFolder((root / "file" / "sub").string()), ScenarioError);  // parent is a file
  REQUIRE_THROWS_AS(io::OutputFolder(""), ScenarioError);
  io::OutputFolder out((root / "ok").string());
  REQUIRE_THROWS_AS(out.path("../escape.csv"), ScenarioError);
  out.path("x.csv");
  REQUIRE_THROWS_AS(out.path("x.csv"), ScenarioError);  // written twice
}

TEST_CASE("a failed commit leaves the folder exactly as it was (a folder in the way of one output)") {
  // Hardening finding (#26): with one output name taken by a folder, the commit
  // renamed file by file and stopped there, after summary.json had been replaced.
  const auto d = fresh("in_the_way");
  fs::create_directories(d / "tip.csv");
  std::ofstream(d / "tip.csv" / "inside") << "keep\n";
  std::ofstream(d / "summary.json") << "{\"run\": 1}\n";
  std::ofstream(d / "other.csv") << "old\n";
  {
    io::OutputFolder out(d.string());
    io::write_json(out.path("summary.json"), io::Json{{"run", 2}});
    std::ofstream(out.path("other.csv")) << "new\n";
    std::ofstream(out.path("tip.csv")) << "new\n";
    REQUIRE_THROWS_WITH(out.commit(), Catch::Matchers::Contains("tip.csv") && Catch::Matchers::Contains("folder"));
  }
  REQUIRE(slurp(d / "summary.json") == "{\"run\": 1}\n");
  REQUIRE(slurp(d / "other.csv") == "old\n");
  REQUIRE(slurp(d / "tip.csv" / "inside") == "keep\n");
  REQUIRE(entries(d) == 3);  // no temporary or backup left
}

TEST_CASE("a rename that fails half way is undone: the previous files come back") {
  // The last output's temporary is removed before commit, so its rename fails after
  // the earlier files were moved in; the commit must put the previous ones back.
  const auto d = fresh("half_way");
  fs::create_directories(d);
  std::ofstream(d / "summary.json") << "{\"run\": 1}\n";
  std::ofstream(d / "a.csv") << "old\n";
  {
    io::OutputFolder out(d.string());
    io::write_json(out.path("summary.json"), io::Json{{"run", 2}});
    std::ofstream(out.path("a.csv")) << "new\n";
    const auto last = out.path("b.csv");
    std::ofstream(last) << "new\n";
    fs::remove(last);
    REQUIRE_THROWS_WITH(out.commit(), Catch::Matchers::Contains("b.csv") && Catch::Matchers::Contains("unchanged"));
  }
  REQUIRE(slurp(d / "summary.json") == "{\"run\": 1}\n");
  REQUIRE(slurp(d / "a.csv") == "old\n");
  REQUIRE(!fs::exists(d / "b.csv"));
  REQUIRE(entries(d) == 2);
}
