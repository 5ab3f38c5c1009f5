// The app binaries on good and bad scenarios (spawned as processes): exit
// statuses, --version/--check, and all-or-nothing output — an error, including
// a failed write, leaves the previous run's files intact and no new file.
// Skipped (with a warning) when the apps are not part of the build; a failure
// when they are (FLEXINV_BUILD_APPS) but a binary is missing.
#include <catch2/catch.hpp>

#include "support/files.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {
const std::string kSource = FLEXINV_SOURCE_DIR;

using flexinv::testing::slurp;

fs::path app(const std::string& name) {
  return fs::canonical("/proc/self/exe").parent_path().parent_path() / "apps" / name;
}

bool have_apps() {
  for (const char* a : {"flexinv-optimal-inversion", "flexinv-bspline-pseudoinversion", "flexinv-manipulator-inversion"})
    if (!fs::exists(app(a))) {
#ifdef FLEXINV_APPS_BUILT
      FAIL("the apps are part of this build (FLEXINV_BUILD_APPS) but " << app(a) << " is missing");
#endif
      WARN("apps not built next to the tests (" << app(a) << "): skipped");
      return false;
    }
  return true;
}

struct Outcome {
  int status = 0;  // exit status, or 128 + signal
  std::string out, err;
};

/// This process's scratch folder: ctest runs the test cases as parallel
/// processes, so each gets its own (a shared one let one case read another's
/// stderr).
fs::path scratch() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("flexinv_test_apps_run-" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

/// Runs `args` (args[0] an app name) with an optional file-size limit (bytes;
/// SIGXFSZ ignored so a write fails with EFBIG instead of killing the app).
Outcome run(std::vector<std::string> args, long file_size_limit = -1, int timeout_s = 120) {
  const fs::path dir = scratch();
  fs::create_directories(dir);
  const std::string o = (dir / "stdout").string(), e = (dir / "stderr").string();
  args[0] = app(args[0]).string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fo = ::open(o.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), fe = ::open(e.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    if (file_size_limit >= 0) {
      std::signal(SIGXFSZ, SIG_IGN);
      const rlimit r{static_cast<rlim_t>(file_size_limit), static_cast<rlim_t>(file_size_limit)};
      ::setrlimit(RLIMIT_FSIZE, &r);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int st = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  while (::waitpid(pid, &st, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > end) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      FAIL("timed out after " << timeout_s << " s: " << args[0]);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Outcome r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

/// A folder holding a "previous run": its file names and contents.
std::map<std::string, std::string> snapshot(const fs::path& d) {
  std::map<std::string, std::string> m;
  for (const auto& f : fs::directory_iterator(d)) m[f.path().filename().string()] = slurp(f.path());
  return m;
}

fs::path previous_run(const std::string& name) {
  const fs::path d = scratch() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "summary.json") << "{\"previous\": true}\n";
  std::ofstream(d / "trajectory.csv") << "t\n0\n";
  std::ofstream(d / "ilc.csv") << "t\n0\n";
  return d;
}

fs::path scenario(const std::string& name, const Json& s) {
  const fs::path d = scratch() / "scenarios";
  fs::create_directories(d);
  fs::copy_file(kSource + "/scenarios/flexarm.json", d / "flexarm.json", fs::copy_options::overwrite_existing);
  std::ofstream(d / name) << s.dump(1);
  return d / name;
}

Json shipped(const std::string& file) { return Json::parse(slurp(kSource + "/scenarios/" + file)); }
}  // namespace

TEST_CASE("the --version and --check options, usage errors exit 2, not CLI11's 106") {
  if (!have_apps()) return;
  for (const char* a : {"flexinv-optimal-inversion", "flexinv-bspline-pseudoinversion", "flexinv-manipulator-inversion"}) {
    CAPTURE(a);
    const Outcome v = run({a, "--version"});
    CHECK(v.status == 0);
    CHECK(v.out.find(std::string(a) + " 0.") == 0);
    CHECK(v.out.find("scenario schema 1") != std::string::npos);
    CHECK(run({a}).status == 2);
    CHECK(run({a, "--bogus", "x.json"}).status == 2);
    CHECK(run({a, "--schema"}).out.find("| key | type | range |") == 0);
  }
  const Outcome ok = run({"flexinv-manipulator-inversion", "--check", kSource + "/scenarios/deluca-panzieri-ulivi.json"});
  CHECK(ok.status == 0);
  Json s = shipped("piazzi-visioli.json");
  s["search"]["growth"] = 1.000000000000001;
  const Outcome bad = run({"flexinv-optimal-inversion", "--check", scenario("growth.json", s).string()});
  CHECK(bad.status == 1);
  CHECK(bad.err.find("growth.json: search.growth = 1.000000000000001") != std::string::npos);
}

TEST_CASE("a run writes every file, replaces the previous ones and leaves no temporary") {
  if (!have_apps()) return;
  const fs::path d = previous_run("success");
  const Outcome r = run({"flexinv-optimal-inversion", kSource + "/scenarios/piazzi-visioli.json", "--out", d.string()});
  REQUIRE(r.status == 0);
  const Json sum = Json::parse(slurp(d / "summary.json"));
  CHECK(sum["flexinv_version"].get<std::string>().rfind("0.", 0) == 0);
  CHECK(sum["schema"] == "1");
  CHECK(slurp(d / "trajectory.csv").rfind("t [s],theta [rad],", 0) == 0);
  for (const auto& f : fs::directory_iterator(d)) CHECK(f.path().filename().string()[0] != '.');  // no temporaries
}

TEST_CASE("an error before or during the work leaves the previous run's files and nothing new") {
  if (!have_apps()) return;
  // refused by the reader: later methods' settings are checked before any method runs
  {
    const fs::path d = previous_run("reader_error");
    const auto before = snapshot(d);
    Json s = shipped("deluca-panzieri-ulivi.json");
    s["methods"]["ilc"]["samples"] = 0;
    const Outcome r = run({"flexinv-manipulator-inversion", scenario("ilc0.json", s).string(), "--out", d.string()});
    CHECK(r.status == 1);
    CHECK(r.err.find("methods.ilc.samples = 0") != std::string::npos);
    CHECK(snapshot(d) == before);
  }
  // refused by the library after the search started (no feasible tau below tau_cap)
  {
    const fs::path d = previous_run("library_error");
    const auto before = snapshot(d);
    Json s = shipped("piazzi-visioli.json");
    s["limits"]["theta_dot_max"] = 1e-6;
    s["search"]["tau_cap"] = 10.0;
    const Outcome r = run({"flexinv-optimal-inversion", scenario("infeasible.json", s).string(), "--out", d.string()});
    CHECK(r.status == 1);
    CHECK(snapshot(d) == before);
  }
  // a folder that would be created is not left behind; a file in the way fails before computing
  {
    const fs::path root = scratch() / "new_folder";
    fs::remove_all(root);
    Json s = shipped("piazzi-visioli.json");
    s["order"] = 99;
    CHECK(run({"flexinv-optimal-inversion", scenario("order99.json", s).string(), "--out", (root / "a").string()}).status == 1);
    CHECK(!fs::exists(root / "a"));
    fs::create_directories(root);
    std::ofstream(root / "file") << "x";
    const Outcome r = run({"flexinv-optimal-inversion", kSource + "/scenarios/piazzi-visioli.json", "--out", (root / "file" / "sub").string()});
    CHECK(r.status == 1);
    CHECK(r.err.find("output folder") != std::string::npos);
  }
}

TEST_CASE("a failed write (file-size limit) is an error that leaves the previous files intact") {
  if (!have_apps()) return;
  const fs::path d = previous_run("write_failure");
  const auto before = snapshot(d);
  // summary.json fits in 64 kB, trajectory.csv (4001 rows) does not
  const Outcome r = run({"flexinv-optimal-inversion", kSource + "/scenarios/piazzi-visioli.json", "--out", d.string()}, 65536);
  CHECK(r.status == 1);
  CHECK(r.err.find("failed") != std::string::npos);
  CHECK(snapshot(d) == before);
}

TEST_CASE("inputs that crashed or hung the apps now end in one error line") {
  if (!have_apps()) return;
  Json s = shipped("deluca-panzieri-ulivi.json");
  s["methods"] = "@@";
  std::string text = s.dump();
  text.replace(text.find("\"@@\""), 4, std::string(200000, '[') + std::string(200000, ']'));
  const fs::path p = scratch() / "deep.json";
  std::ofstream(p) << text;
  const Outcome r = run({"flexinv-manipulator-inversion", p.string(), "--out", previous_run("deep").string()}, -1, 60);
  CHECK(r.status == 1);
  CHECK(r.err.find("nest deeper") != std::string::npos);
  Json b = shipped("jetto-orsini-romagnoli.json");
  b["setpoints"]["times"] = {0, 1e9};
  const Outcome big = run({"flexinv-bspline-pseudoinversion", scenario("setpoints.json", b).string(), "--out",
                           previous_run("big").string()}, -1, 60);
  CHECK(big.status == 1);
  CHECK(big.err.find("setpoints.times") != std::string::npos);
}

// flexinv-compare: the same command line and the same all-or-nothing output
namespace {
bool have_compare() {
  if (fs::exists(app("flexinv-compare"))) return true;
#ifdef FLEXINV_APPS_BUILT
  FAIL("the apps are part of this build (FLEXINV_BUILD_APPS) but " << app("flexinv-compare") << " is missing");
#endif
  WARN("flexinv-compare not built next to the tests: skipped");
  return false;
}

/// A shipped comparison scenario with a short sweep and coarse robustness grids (about 1 s).
Json quick_compare(const std::string& file) {
  Json s = shipped(file);
  s["sweep"]["runs"] = 4;
  s["robustness"]["frequency_scale"]["points"] = 11;
  s["robustness"]["damping_scale"]["points"] = 5;
  return s;
}
}  // namespace

TEST_CASE("flexinv-compare: --version, --schema, --check, and usage errors exit 2") {
  if (!have_compare()) return;
  const Outcome v = run({"flexinv-compare", "--version"});
  CHECK(v.status == 0);
  CHECK(v.out.find("flexinv-compare 0.") == 0);
  CHECK(v.out.find("scenario schema 1") != std::string::npos);
  CHECK(run({"flexinv-compare"}).status == 2);
  CHECK(run({"flexinv-compare", "--bogus", "x.json"}).status == 2);
  CHECK(run({"flexinv-compare", "x.json", "--shard", "0/2", "--merge", "a"}).status == 2);
  const Outcome sc = run({"flexinv-compare", "--schema"});
  CHECK(sc.status == 0);
  CHECK(sc.out.find("| key | type | range |") == 0);
  CHECK(sc.out.find("| `arm.inversion.fft.samples` | integer | [16, 4194304] |") != std::string::npos);  // FftSettings::fields()
  for (const char* f : {"compare-piazzi-visioli.json", "compare-jetto.json", "compare-flexarm.json"}) {
    CAPTURE(f);
    const Outcome ok = run({"flexinv-compare", "--check", kSource + "/scenarios/" + f});
    CHECK(ok.status == 0);
    CHECK(ok.out.find("valid") != std::string::npos);
  }
  Json s = shipped("compare-jetto.json");
  s["closed_loop"]["input_bund"] = 4;
  const Outcome bad = run({"flexinv-compare", "--check", scenario("input_bund.json", s).string()});
  CHECK(bad.status == 1);
  CHECK(bad.err.find("flexinv-compare: error: ") == 0);
  CHECK(bad.err.find("input_bund.json: unknown key 'closed_loop.input_bund' (did you mean 'closed_loop.input_bound'?)") !=
        std::string::npos);
}

TEST_CASE("flexinv-compare: a run replaces the previous files, an error leaves them and nothing new") {
  if (!have_compare()) return;
  // success: every file in place, no temporary left
  {
    const fs::path d = previous_run("compare_success");
    const Outcome r = run({"flexinv-compare", scenario("pv.json", quick_compare("compare-piazzi-visioli.json")).string(),
                           "--out", d.string()});
    REQUIRE(r.status == 0);
    CHECK(fs::exists(d / "trajectory.csv"));  // an old file of another name stays
    for (const char* f : {"summary.json", "responses.csv", "robustness_frequency.csv", "robustness_damping.csv", "sweep_runs.csv"})
      CHECK(fs::exists(d / f));
    CHECK(Json::parse(slurp(d / "summary.json")).contains("methods"));
    for (const auto& f : fs::directory_iterator(d)) CHECK(f.path().filename().string()[0] != '.');
  }
  // refused by the reader (each scenario kind), before any work
  for (const auto& [file, edit] : std::vector<std::pair<std::string, std::function<void(Json&)>>>{
           {"compare-piazzi-visioli.json", [](Json& j) { j["sweep"]["runs"] = 1e6; }},
           {"compare-jetto.json", [](Json& j) { j["pseudo_inversion"]["sample_step"] = 1e-6; }},
           {"compare-flexarm.json", [](Json& j) { j["arm"]["inversion"]["ilc"]["samples"] = 0; }}}) {
    CAPTURE(file);
    const fs::path d = previous_run("compare_reader_error");
    const auto before = snapshot(d);
    Json s = quick_compare(file);
    edit(s);
    const Outcome r = run({"flexinv-compare", scenario("bad-" + file, s).string(), "--out", d.string()});
    CHECK(r.status == 1);
    CHECK(r.err.find("bad-" + file) != std::string::npos);
    CHECK(snapshot(d) == before);
  }
  // a failed write after the work (file-size limit): the previous files intact, no temporary
  {
    const fs::path d = previous_run("compare_write_failure");
    const auto before = snapshot(d);
    const Outcome r = run({"flexinv-compare", scenario("pv.json", quick_compare("compare-piazzi-visioli.json")).string(),
                           "--out", d.string()}, 65536);
    CHECK(r.status == 1);
    CHECK(r.err.find("failed") != std::string::npos);
    CHECK(snapshot(d) == before);
  }
  // an output folder that cannot be created fails before the work and leaves no folder
  {
    const fs::path root = scratch() / "compare_new_folder";
    fs::remove_all(root);
    fs::create_directories(root);
    std::ofstream(root / "file") << "x";
    const Outcome r = run({"flexinv-compare", kSource + "/scenarios/compare-flexarm.json", "--out", (root / "file" / "sub").string()});
    CHECK(r.status == 1);
    CHECK(r.err.find("output folder") != std::string::npos);
    CHECK(r.out.empty());  // nothing computed (a run prints its table)
    Json s = quick_compare("compare-piazzi-visioli.json");
    s["settle_band"] = 2;
    CHECK(run({"flexinv-compare", scenario("band2.json", s).string(), "--out", (root / "a" / "b").string()}).status == 1);
    CHECK(!fs::exists(root / "a"));
  }
}
