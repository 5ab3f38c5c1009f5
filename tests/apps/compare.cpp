// flexinv-compare as a process on the shipped comparison scenarios (sweeps
// shortened): the output contract of summary.json for every method, and the
// limits checked again from the CSVs the app wrote — the peaks recomputed from
// the sampled command / plant-input columns, not read from the summary.
// Skipped (with a warning) when the app is not built next to the tests.
#include <catch2/catch.hpp>

#include "support/files.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {
const std::string kSource = FLEXINV_SOURCE_DIR;

fs::path app() { return fs::canonical("/proc/self/exe").parent_path().parent_path() / "apps" / "flexinv-compare"; }

fs::path scratch() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("flexinv_test_apps_compare-" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

using flexinv::testing::slurp;

/// Columns of a CSV by header name (the " [unit]" suffix kept in the key).
std::map<std::string, std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream f(p);
  std::string line, cell;
  std::getline(f, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) names.push_back(cell);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    for (std::size_t i = 0; std::getline(ss, cell, ','); ++i) cols[names.at(i)].push_back(std::strtod(cell.c_str(), nullptr));
  }
  return cols;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

/// Runs the app on a shipped scenario with `runs` sweep runs; returns the output folder.
fs::path run_app(const std::string& file, long runs) {
  Json s = Json::parse(slurp(kSource + "/scenarios/" + file));
  s["sweep"]["runs"] = runs;
  s["robustness"]["frequency_scale"]["points"] = 101;
  const fs::path in = scratch() / file, out = scratch() / ("out-" + file);
  std::ofstream(in) << s.dump(1);
  const std::string cmd = app().string() + " " + in.string() + " --out " + out.string() + " > " +
                          (scratch() / "stdout").string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return out;
}

/// The fields every app's summary.json carries (docs/output.md).
void check_provenance(const Json& j) {
  CHECK(j["app"] == "flexinv-compare");
  CHECK(j["flexinv_version"].get<std::string>().rfind("0.", 0) == 0);
  CHECK(j["schema"] == "1");
}

void check_contract(const Json& j, const std::vector<std::string>& methods) {
  check_provenance(j);
  for (const char* k : {"zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv"}) {
    CAPTURE(k);
    for (const char* f : {"times_s", "amplitudes", "insensitivity"}) CHECK(j["shapers"][k].contains(f));
  }
  REQUIRE(j["methods"].size() == methods.size());
  for (const auto& m : methods) {
    CAPTURE(m);
    const Json& e = j["methods"][m];
    for (const char* f : {"settle_time_s", "move_start_s", "residual_vibration", "peak_velocity", "peak_acceleration",
                          "peak_input", "limits_respected"})
      CHECK(e.contains(f));
    CHECK(e["robustness"]["frequency_scale"].size() >= 101);
    CHECK(e["robustness"]["residual_vibration"].size() == e["robustness"]["frequency_scale"].size());
    CHECK(e["robustness"].contains("insensitivity"));
    for (const char* f : {"settle_time_s", "residual_vibration"})
      for (const char* p : {"p50", "p95", "max"}) CHECK(j["sweep"][m][f].contains(p));
  }
  CHECK(j["sweep"].contains("runs"));
  CHECK(j["sweep"].contains("seed"));
}
/// A skip (with a warning) when the apps are not part of the build; a failure when
/// they are (FLEXINV_BUILD_APPS) and flexinv-compare is missing.
void missing_app() {
#ifdef FLEXINV_APPS_BUILT
  FAIL("the apps are part of this build (FLEXINV_BUILD_APPS) but " << app() << " is missing");
#endif
  WARN("flexinv-compare not built next to the tests: skipped");
}
}  // namespace

TEST_CASE("flexinv-compare on compare-jetto: the contract, and |u| <= 4 N m recomputed from responses.csv") {
  if (!fs::exists(app())) {
    missing_app();
    return;
  }
  const fs::path out = run_app("compare-jetto.json", 40);
  const Json j = Json::parse(slurp(out / "summary.json"));
  const std::vector<std::string> methods{"unshaped", "zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv", "pseudo_inversion"};
  check_contract(j, methods);
  CHECK_FALSE(j["methods"].contains("exact_inversion"));  // zeros ±56.5i
  const double bound = j["closed_loop"]["input_bound"].get<double>();
  REQUIRE(bound == 4.0);
  const auto cols = read_csv(out / "responses.csv");
  REQUIRE(cols.count("t [s]") == 1);
  for (const auto& m : methods) {
    CAPTURE(m);
    const auto it = cols.find("input_" + m + " [N m]");
    REQUIRE(it != cols.end());
    const double peak = max_abs(it->second);  // on the CSV's grid: at most the true peak
    CHECK(peak <= bound * (1 + 1e-6));
    CHECK(peak <= j["methods"][m]["peak_input"].get<double>() * (1 + 1e-9));
    CHECK(j["methods"][m]["limits_respected"].get<bool>());
    // the tip reaches the move on the CSV grid
    const auto& y = cols.at("y_true_" + m + " [m]");
    CHECK(std::abs(y.back() - j["y1"].get<double>()) <= j["settle_band"].get<double>() * std::abs(j["y1"].get<double>()));
  }
  // the pseudo-inversion uses the bound (the grid's peak within 1 % of it); the others do not need it
  CHECK(max_abs(cols.at("input_pseudo_inversion [N m]")) >= 0.99 * bound);
}

TEST_CASE("flexinv-compare on compare-piazzi-visioli: the contract, and the hub limits recomputed from responses.csv") {
  if (!fs::exists(app())) {
    missing_app();
    return;
  }
  const fs::path out = run_app("compare-piazzi-visioli.json", 40);
  const Json j = Json::parse(slurp(out / "summary.json"));
  const std::vector<std::string> methods{"unshaped", "zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv", "exact_inversion"};
  check_contract(j, methods);
  const auto cols = read_csv(out / "responses.csv");
  const double vmax = j["limits"]["theta_dot_max"].get<double>(), th_lo = j["limits"]["theta_min"].get<double>(),
               th_hi = j["limits"]["theta_max"].get<double>();
  for (const auto& m : methods) {
    CAPTURE(m);
    const auto& u = cols.at("u_" + m + " [rad]");
    const auto& v = cols.at("u_dot_" + m + " [rad/s]");
    CHECK(*std::min_element(u.begin(), u.end()) >= th_lo);
    CHECK(*std::max_element(u.begin(), u.end()) <= th_hi);
    CHECK(max_abs(v) <= vmax * (1 + 1e-6));
    CHECK(max_abs(v) <= j["methods"][m]["peak_velocity"].get<double>() * (1 + 1e-6));
  }
}

namespace {
/// Runs the app on a copy of compare-flexarm.json edited by `edit`; returns the output folder.
fs::path run_flexarm(const std::string& tag, const std::function<void(Json&)>& edit, const std::string& args = "") {
  Json s = Json::parse(slurp(kSource + "/scenarios/compare-flexarm.json"));
  edit(s);
  const fs::path in = scratch() / ("flexarm-" + tag + ".json"), out = scratch() / ("out-flexarm-" + tag);
  std::ofstream(in) << s.dump(1);
  const std::string cmd = app().string() + " " + in.string() + " --out " + out.string() + " " + args + " > " +
                          (scratch() / "stdout").string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return out;
}
}  // namespace

TEST_CASE("flexinv-compare on compare-flexarm: the contract, and the torque bound recomputed from responses.csv") {
  if (!fs::exists(app())) {
    missing_app();
    return;
  }
  const fs::path out = run_flexarm("contract", [](Json& s) {
    s["robustness"]["frequency_scale"]["points"] = 5;
    s["robustness"]["damping_scale"]["points"] = 3;
    s["sweep"]["runs"] = 3;
  });
  const Json j = Json::parse(slurp(out / "summary.json"));
  const std::vector<std::string> methods{"unshaped", "zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv", "fft", "ilc", "regulation"};
  check_provenance(j);
  for (const char* k : {"zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv"})
    for (const char* f : {"times_s", "amplitudes", "insensitivity"}) CHECK(j["shapers"][k].contains(f));
  REQUIRE(j["methods"].size() == methods.size());
  const auto cols = read_csv(out / "responses.csv");
  const auto& t = cols.at("t [s]");
  for (const auto& m : methods) {
    CAPTURE(m);
    const Json& e = j["methods"][m];
    for (const char* f : {"settle_time_s", "move_start_s", "residual_vibration", "peak_velocity", "peak_acceleration",
                          "peak_input", "limits_respected"})
      CHECK(e.contains(f));
    CHECK(e["robustness"]["residual_vibration"].size() == 5);
    CHECK(e["robustness"].contains("insensitivity"));
    for (const char* f : {"settle_time_s", "residual_vibration"})
      for (const char* p : {"p50", "p95", "max"}) CHECK(j["sweep"][m][f].contains(p));
    CHECK(e["limits_respected"].get<bool>());
    for (int i = 0; i < 2; ++i) {
      const std::string s = std::to_string(i + 1);
      const double bound = j["limits"]["torque"][i].get<double>();
      const double peak = max_abs(cols.at("tau" + s + "_" + m + " [N m]"));  // on the CSV grid
      CHECK(peak <= bound * (1 + 1e-6));
      // peak_input is sampled every output_step (2 ms) on the measurement's own grid: another 2 ms
      // grid sees the same peak to max|tau''| h^2 / 8 (~5e-5 N m here)
      CHECK(peak <= e["peak_input"][i].get<double>() * (1 + 1e-4));
      CHECK(peak >= e["peak_input"][i].get<double>() * (1 - 1e-4));
      // the joint reference's velocity, by differences of the CSV's theta_d column
      const auto& th = cols.at("theta" + s + "_d_" + m + " [rad]");
      // (a step of at most reference_jump_rad, regulation's discharge, is not a velocity: left out)
      const double vlim = j["limits"]["velocity"][i].get<double>(), jump = e["reference_jump_rad"].get<double>();
      double vmax = 0;
      for (std::size_t k = 1; k < th.size(); ++k) {
        const double dth = std::abs(th[k] - th[k - 1]), dt = t[k] - t[k - 1];
        if (jump > 1e-9 && dth > vlim * dt * (1 + 1e-3)) {
          CHECK(dth <= jump + vlim * dt);
          continue;
        }
        vmax = std::max(vmax, dth / dt);
      }
      CHECK(vmax <= vlim * (1 + 1e-3));
      // the tip reaches its target within the band by the end of the run
      const auto& y = cols.at("y" + s + "_true_" + m + " [rad]");
      const double y1 = j["arm"]["end"][i].get<double>(), y0 = j["arm"]["start"][i].get<double>();
      CHECK(std::abs(y.back() - y1) <= j["settle_band"].get<double>() * std::abs(y1 - y0));
    }
  }
  // the inversion's residual is orders below every shaper's
  double best_shaper = 1;
  for (const char* k : {"zv", "zvd", "zvdd", "ei", "ei2", "ei3", "mzv"})
    best_shaper = std::min(best_shaper, j["methods"][k]["residual_vibration"].get<double>());
  CHECK(j["methods"]["fft"]["residual_vibration"].get<double>() < 1e-3 * best_shaper);
}

TEST_CASE("flexinv-compare on compare-flexarm: --shard 0/2 and 1/2 merged give the single run's percentiles") {
  if (!fs::exists(app())) {
    missing_app();
    return;
  }
  auto small = [](Json& s) {
    s["shaping"]["shapers"] = {"zvd"};
    s["arm"]["inversion"]["methods"] = {"regulation"};
    s["robustness"]["frequency_scale"]["points"] = 3;
    s["robustness"]["damping_scale"]["points"] = 3;
    s["sweep"]["runs"] = 6;
  };
  const fs::path one = run_flexarm("one", small);
  const fs::path a = run_flexarm("s0", small, "--shard 0/2"), b = run_flexarm("s1", small, "--shard 1/2");
  const fs::path m = run_flexarm("merged", small, "--merge " + a.string() + " " + b.string());
  const Json j1 = Json::parse(slurp(one / "summary.json")), jm = Json::parse(slurp(m / "summary.json"));
  for (const char* meth : {"unshaped", "zvd", "regulation"})
    for (const char* f : {"settle_time_s", "residual_vibration"})
      for (const char* p : {"p50", "p95", "max"}) {
        CAPTURE(meth, f, p);
        CHECK(jm["sweep"][meth][f][p] == j1["sweep"][meth][f][p]);
      }
  CHECK(slurp(one / "sweep_runs.csv") == slurp(m / "sweep_runs.csv"));
}
