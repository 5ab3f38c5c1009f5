// The apps' scenario readers (apps/*_scenario.hpp): the shipped scenarios are
// valid, every reproducer of issue #14 (tests/apps/reproducers.json) is refused
// up front with an error naming the file and the key, and docs/scenario_schema.md
// holds each app's schema table verbatim (generated from the same table).
#include <catch2/catch.hpp>

#include "../../apps/bspline_pseudoinversion_scenario.hpp"
#include "../../apps/manipulator_inversion_scenario.hpp"
#include "../../apps/optimal_inversion_scenario.hpp"
#include "support/files.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

using namespace flexinv;
using io::Json;
namespace fs = std::filesystem;

namespace {
const std::string kSource = FLEXINV_SOURCE_DIR;

using flexinv::testing::slurp;

std::string base_file(const std::string& app) {
  if (app == "optimal") return kSource + "/scenarios/piazzi-visioli.json";
  if (app == "bspline") return kSource + "/scenarios/jetto-orsini-romagnoli.json";
  return kSource + "/scenarios/deluca-panzieri-ulivi.json";
}

void read(const std::string& app, const std::string& file) {
  if (app == "optimal") (void)apps::optimal_inversion::read(file);
  else if (app == "bspline") (void)apps::bspline_pseudoinversion::read(file);
  else (void)apps::manipulator_inversion::read(file);
}

/// The text of the shipped scenario of `c["app"]` changed as `c` says.
std::string mutated(const Json& c) {
  Json s = Json::parse(slurp(base_file(c["app"])));
  const std::string op = c["op"];
  if (op == "file") return c["text"];
  const Json::json_pointer ptr(c["pointer"].get<std::string>());
  const std::string key = ptr.back();
  if (op == "set") {
    s[ptr] = c["value"];
  } else if (op == "remove") {
    s[ptr.parent_pointer()].erase(key);
  } else if (op == "rename") {
    Json& parent = s[ptr.parent_pointer()];
    parent[c["to"].get<std::string>()] = parent[key];
    parent.erase(key);
  } else if (op == "raw" || op == "duplicate") {
    std::string raw;
    if (op == "raw") {
      s[ptr] = "@@RAW@@";
      raw = c["text"];
      if (raw.rfind("DEEP:", 0) == 0) {
        const auto n = std::stoul(raw.substr(5));
        raw = std::string(n, '[') + std::string(n, ']');
      }
    } else {
      s[ptr.parent_pointer()]["@@DUP@@"] = s[ptr];
      raw = "\"" + key + "\"";
    }
    std::string text = s.dump(1);
    const std::string mark = op == "raw" ? "\"@@RAW@@\"" : "\"@@DUP@@\"";
    text.replace(text.find(mark), mark.size(), raw);
    return text;
  }
  return s.dump(1);
}

std::string scratch_dir() {
  // one folder per process: ctest runs the cases in parallel
  const auto d = fs::temp_directory_path() / ("flexinv_test_apps_scenarios-" + std::to_string(::getpid()));
  fs::create_directories(d);
  // the manipulator scenario names its model file next to it
  fs::copy_file(kSource + "/scenarios/flexarm.json", d / "flexarm.json", fs::copy_options::overwrite_existing);
  return d.string();
}
}  // namespace

TEST_CASE("the shipped scenarios are valid") {
  CHECK_NOTHROW(apps::optimal_inversion::read(base_file("optimal")));
  CHECK_NOTHROW(apps::bspline_pseudoinversion::read(base_file("bspline")));
  CHECK_NOTHROW(apps::manipulator_inversion::read(base_file("manipulator")));
  const auto s = apps::optimal_inversion::read(base_file("optimal"));
  CHECK(s.search.tau_tolerance == 1e-6);
  CHECK(s.variants.size() == 2);
  const auto m = apps::manipulator_inversion::read(base_file("manipulator"));
  CHECK(m.fft->samples == 2048);
  CHECK(m.model["J1"] == 0.447);  // from the model file
}

TEST_CASE("every reproducer of issue #14 is refused up front, naming the file and the key") {
  const Json all = Json::parse(slurp(kSource + "/tests/apps/reproducers.json"));
  const std::string dir = scratch_dir();
  int n = 0;
  for (const Json& c : all["cases"]) {
    const std::string file = dir + "/case" + std::to_string(n++) + ".json";
    std::ofstream(file, std::ios::binary) << mutated(c);
    const std::string expect = c["expect"];
    CAPTURE(c.dump(), file);
    try {
      read(c["app"], file);
      FAIL("accepted: " << c["issue"].get<std::string>());
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      CHECK(what.find(expect) != std::string::npos);
      CHECK(what.find(file) != std::string::npos);
      UNSCOPED_INFO(what);
    }
    fs::remove(file);
  }
  CHECK(n >= 40);
}

TEST_CASE("a scenario for another app, a folder, a model file that breaks its schema") {
  const std::string dir = scratch_dir();
  CHECK_THROWS_WITH(apps::optimal_inversion::read(base_file("bspline")),
                    Catch::Contains("app = \"flexinv-bspline-pseudoinversion\""));
  CHECK_THROWS_WITH(apps::optimal_inversion::read(dir), Catch::Contains("folder"));
  // a model file with a typo is checked against the model schema
  Json model = Json::parse(slurp(kSource + "/scenarios/flexarm.json"));
  model["J11"] = model["J1"];
  model.erase("J1");
  std::ofstream(dir + "/bad_model.json") << model.dump();
  Json s = Json::parse(slurp(base_file("manipulator")));
  s["model"] = "bad_model.json";
  std::ofstream(dir + "/uses_bad_model.json") << s.dump();
  CHECK_THROWS_WITH(apps::manipulator_inversion::read(dir + "/uses_bad_model.json"),
                    Catch::Contains("bad_model.json") && Catch::Contains("did you mean 'J1'"));
}

TEST_CASE("docs/scenario_schema.md holds each app's schema table verbatim") {
  const std::string doc = slurp(kSource + "/docs/scenario_schema.md");
  for (const io::Schema* s : {&apps::optimal_inversion::schema(), &apps::bspline_pseudoinversion::schema(),
                              &apps::manipulator_inversion::schema()}) {
    CAPTURE(s->app);
    CHECK(doc.find(io::schema_markdown(*s)) != std::string::npos);
  }
}

TEST_CASE("table defaults are the library's settings defaults") {
  const auto& o = apps::optimal_inversion::schema();
  const inversion::MinTimeSettings<double> ms;
  CHECK(o.find("search.tau_tolerance")->default_value.get<double>() == ms.tau_tolerance);
  CHECK(o.find("search.scan_points")->default_value.get<int>() == ms.scan_points);
  const auto& m = apps::manipulator_inversion::schema();
  CHECK(m.find("methods.fft.samples")->default_value.get<int>() == inversion::FftSettings{}.samples);
  CHECK(m.find("methods.ilc.gain_p")->default_value.get<double>() == inversion::IlcSettings{}.gain_p);
  // every integer row has a range inside int (the reader returns int)
  for (const io::Schema* s : {&o, &apps::bspline_pseudoinversion::schema(), &m})
    for (const auto& k : s->keys)
      if (k.type == io::KeyType::integer || k.type == io::KeyType::integer_array) {
        CAPTURE(k.path);
        CHECK(k.min >= -2147483648.0);
        CHECK(k.max <= 2147483647.0);
      }
}
