// flexinv-compare's scenario schema (compare/schema.hpp): the shipped scenarios
// pass; a representative set of bad inputs (unknown key with a suggestion,
// wrong type, a boolean for a count, non-finite and tiny numbers, out-of-range
// counts, work limits between keys, sections of the wrong kind, duplicate keys,
// deep nesting) is refused by read_scenario with a message naming the file,
// the key, the value and the allowed range; a key left out reads as the
// default the table documents; docs/scenario_schema.md holds the table.
#include <catch2/catch.hpp>

#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/compare/schema.hpp"
#include "support/files.hpp"

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <unistd.h>

using namespace flexinv;
using namespace flexinv::compare;
using io::Json;
namespace fs = std::filesystem;

namespace {
const std::string kSource = FLEXINV_SOURCE_DIR;

using flexinv::testing::slurp;

Json shipped(const std::string& kind) { return io::read_json(kSource + "/scenarios/compare-" + kind + ".json"); }

/// A file of this process holding `text` (ctest runs the cases in parallel).
std::string write(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / ("flexinv_test_compare_schema-" + std::to_string(::getpid()));
  fs::create_directories(d);
  std::ofstream(d / name, std::ios::binary) << text;
  return (d / name).string();
}

/// read_scenario of `text` must throw a ScenarioError containing the file name and every fragment.
void refused(const std::string& name, const std::string& text, const std::vector<std::string>& fragments) {
  const std::string file = write(name, text);
  CAPTURE(name);
  try {
    (void)read_scenario(file);
    FAIL("accepted: " << name);
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(what.find(file) != std::string::npos);
    for (const auto& f : fragments) {
      CAPTURE(f);
      CHECK(what.find(f) != std::string::npos);
    }
  }
  fs::remove(file);
}

void refused(const std::string& kind, const std::function<void(Json&)>& edit, const std::vector<std::string>& fragments) {
  Json j = shipped(kind);
  edit(j);
  refused(kind + "-edited.json", j.dump(1), fragments);
}

const io::Key& row(const std::string& path) {
  const io::Key* k = scenario_schema().find(path);
  INFO(path);
  REQUIRE(k != nullptr);
  return *k;
}
}  // namespace

TEST_CASE("the shipped comparison scenarios pass the schema") {
  for (const char* kind : {"piazzi-visioli", "jetto", "flexarm"}) {
    CAPTURE(kind);
    CHECK_NOTHROW(check_scenario(shipped(kind), kind));
    CHECK_NOTHROW(read_scenario(kSource + "/scenarios/compare-" + std::string(kind) + ".json"));
  }
}

TEST_CASE("bad comparison inputs name the file, the key, the value and the allowed range") {
  // unknown keys, with the key probably meant
  refused("piazzi-visioli", [](Json& j) { j["shaping"]["tolerence"] = 0.1; },
          {"unknown key 'shaping.tolerence'", "did you mean 'shaping.tolerance'?"});
  refused("flexarm", [](Json& j) { j["arm"]["inversion"]["ilc"]["gainp"] = 0.5; },
          {"unknown key 'arm.inversion.ilc.gainp'", "did you mean 'arm.inversion.ilc.gain_p'?"});
  refused("jetto", [](Json& j) { j["sweep_"] = j["sweep"]; j.erase("sweep"); },
          {"unknown key 'sweep_'", "did you mean 'sweep'?"});
  // wrong types: a string, a boolean for a count, a fraction for an integer
  refused("piazzi-visioli", [](Json& j) { j["sweep"]["runs"] = "32"; },
          {"sweep.runs = \"32\"", "expected an integer in [0, 100000]"});
  refused("jetto", [](Json& j) { j["pseudo_inversion"]["control_points"] = true; },
          {"pseudo_inversion.control_points = true", "a boolean is not a number", "[4, 1000]"});
  refused("flexarm", [](Json& j) { j["arm"]["inversion"]["regulation"]["degree"] = 24.5; },
          {"arm.inversion.regulation.degree = 24.5", "expected an integer in [2, 200]"});
  refused("flexarm", [](Json& j) { j["arm"]["inversion"]["methods"] = {"fft", "newton"}; },
          {"arm.inversion.methods[1] = \"newton\"", "not an allowed value", "\"fft\", \"ilc\", \"regulation\""});
  // non-finite and tiny numbers (JSON has no NaN; 1e400 overflows the parser)
  refused("nan.json", "{\"y1\": NaN}", {"syntax error"});
  {
    std::string t = shipped("piazzi-visioli").dump(1);
    t.replace(t.find("\"settle_band\": 0.02"), 19, "\"settle_band\": 1e400");
    refused("inf.json", t, {"outside the range of double"});
  }
  refused("piazzi-visioli", [](Json& j) { j["limits"]["theta_ddot_max"] = 5e-324; },
          {"limits.theta_ddot_max = 5e-324", "out of range", "[1e-06, 1e+06] (rad/s^2)"});
  refused("piazzi-visioli", [](Json& j) { j["settle_band"] = -0.0; }, {"settle_band = -0.0", "(0, 1)"});
  // counts out of range
  refused("flexarm", [](Json& j) { j["arm"]["inversion"]["fft"]["samples"] = 16777216; },
          {"arm.inversion.fft.samples = 16777216", "out of range", "[16, 4194304]"});  // the library's range
  refused("piazzi-visioli", [](Json& j) { j["robustness"]["frequency_scale"]["points"] = 2147483647; },
          {"robustness.frequency_scale.points = 2147483647", "[3, 1001]"});
  refused("flexarm", [](Json& j) { j["arm"]["inversion"]["ilc"]["samples"] = 2049; },
          {"arm.inversion.ilc.samples = 2049", "must be even"});
  // work limits between keys
  refused("jetto", [](Json& j) { j["pseudo_inversion"]["sample_step"] = 1e-4; },
          {"pseudo_inversion.sample_step = 0.0001", "transient_time / sample_step = 150000", "at most 20000"});
  refused("jetto", [](Json& j) { j["pseudo_inversion"]["sample_step"] = 0.001; j["pseudo_inversion"]["control_points"] = 1000; },
          {"pseudo_inversion.control_points = 1000", "at most 5e6"});
  refused("flexarm", [](Json& j) { j["arm"]["simulation"]["output_step"] = 1e-4; j["arm"]["simulation"]["tail"] = 600; },
          {"arm.simulation.output_step = 0.0001", "(T + 2 delta + tail) / output_step", "at most 1e5"});
  refused("flexarm", [](Json& j) { j["sweep"]["runs"] = 5000; }, {"sweep.runs = 5000", "at most 2000"});
  refused("piazzi-visioli", [](Json& j) { j["exact_inversion"]["hermite_step"] = 1e-5; },
          {"exact_inversion.hermite_step = 1e-05", "at most 1e7"});
  refused("piazzi-visioli", [](Json& j) { j["exact_inversion"]["search"]["tau_initial"] = 5e4; },
          {"exact_inversion.search.tau_initial = 50000", "<= exact_inversion.search.tau_cap"});
  refused("piazzi-visioli", [](Json& j) { j["exact_inversion"]["search"]["tau_tolerance"] = 0.0; },
          {"exact_inversion.search.tau_tolerance = 0", "> 0 (s)"});  // the library's range (MinTimeSettings::fields)
  refused("jetto", [](Json& j) { j["closed_loop"]["controller"]["poles"][0][0] = 5e-324; },  // was std::bad_alloc
          {"closed_loop.controller.poles[0] = [5e-324,0]", "open left half-plane"});
  refused("jetto", [](Json& j) { j["closed_loop"]["controller"]["poles"][5][0] = -1e-5; },
          {"closed_loop.peak_step = 0.001", "at most 1e7"});
  // a repeated placed pole: the loop's defective eigenvalue came out as -1 +/- 8e-6i, a "mode" whose
  // ZV shaper lasted 389157 s (the run did not end in 75 s)
  refused("jetto", [](Json& j) { j["closed_loop"]["controller"]["poles"][0] = Json::array({-1, 0}); },
          {"closed_loop.controller.poles[6] = [-1,0]", "repeats poles[0]", "distinct"});
  refused("jetto", [](Json& j) { j["closed_loop"]["controller"]["poles"][4] = Json::array({-3.445, 3.456 * (1 + 1e-7)}); },
          {"closed_loop.controller.poles[4]", "repeats poles[3]"});
  refused("jetto", [](Json& j) { j["closed_loop"]["max_duration"] = 0.01; },
          {"closed_loop.max_duration = 0.01", "must be > closed_loop.min_duration (0.01)"});
  refused("jetto", [](Json& j) { j["closed_loop"]["max_duration"] = 9999; j["closed_loop"]["peak_step"] = 1e-5; },
          {"closed_loop.peak_step = 1e-05", "max_duration 9999", "at most 1e7"});
  // the plant's zeros removed: relative degree 2 needs a transition order >= 4 (was a library message
  // "transition order l = 2 too low" that named no key)
  refused("piazzi-visioli", [](Json& j) { j["plant"]["zeros"] = Json::array(); },
          {"exact_inversion.order = 2", "relative degree 2", "order >= 4", "exact_inversion.enabled = false"});
  refused("piazzi-visioli", [](Json& j) { j["shaping"]["tolerance"] = 5e-324; },  // was "ei_shaper: internal: ..."
          {"shaping.tolerance = 5e-324", "[1e-06, 0.5)"});
  refused("piazzi-visioli", [](Json& j) { j["y1"] = 2147483647; }, {"y1 = 2147483647", "[-1000, 1000] (m)"});  // was std::bad_alloc
  refused("piazzi-visioli", [](Json& j) { j["sweep"]["runs"] = 2147483647; }, {"sweep.runs = 2147483647"});  // ran for hours
  // sections of the wrong kind
  refused("piazzi-visioli", [](Json& j) { j["sweep"] = 1; }, {"sweep = 1", "expected an object"});
  refused("piazzi-visioli", [](Json& j) { j["shaping"] = Json::array(); }, {"shaping = []", "expected an object"});
  refused("jetto", [](Json& j) { j["closed_loop"]["controller"] = 5; }, {"closed_loop.controller = 5", "expected an object"});
  refused("flexarm", [](Json& j) { j["arm"] = "abc"; }, {"arm = \"abc\"", "expected an object"});
  refused("flexarm", [](Json& j) { j["sweep"]["damping_scale"] = "uniform"; },
          {"sweep.damping_scale = \"uniform\"", "a number or an object"});
  refused("piazzi-visioli", [](Json& j) { j["shaping"]["modes"] = Json::array({Json{{"omega", 3.2}}}); },
          {"key 'shaping.modes[0].zeta' is missing"});
  // a key given twice, nesting too deep, another app's file, a folder
  {
    std::string t = shipped("piazzi-visioli").dump(1);
    t.replace(t.find("\"y1\": 0.1"), 9, "\"y1\": 0.1, \"y1\": 0.2");
    refused("duplicate.json", t, {"'y1' is given twice"});
  }
  {
    std::string t = shipped("jetto").dump(1);
    const std::string deep = std::string(100000, '[') + std::string(100000, ']');
    t.replace(t.find("\"settle_band\": 0.02"), 19, "\"settle_band\": " + deep);
    refused("deep.json", t, {"deeper"});
  }
  refused("other-app.json", slurp(kSource + "/scenarios/piazzi-visioli.json"),
          {"app = \"flexinv-optimal-inversion\"", "another app"});
  refused("top-null.json", "null", {"must be a JSON object"});
  // relations the models check (after the schema)
  refused("piazzi-visioli", [](Json& j) { j["limits"]["theta_max"] = 0.05; }, {"theta_max", "0.05", "theta_f"});
  refused("flexarm", [](Json& j) { j["plant"] = Json::object(); }, {"'plant' does not apply with arm"});
}

TEST_CASE("a key left out reads as the default the schema documents") {
  Json j = shipped("piazzi-visioli");
  j.erase("settle_band");
  j["exact_inversion"].erase("search");
  j["exact_inversion"].erase("hermite_step");
  j["shaping"].erase("grid");
  j["shaping"].erase("tolerance");
  j["robustness"].erase("damping_scale");
  j.erase("measure");
  const CompareScenario s = parse_scenario(j, "defaults.json");
  CHECK(s.settle_band == row("settle_band").default_value.get<double>());
  CHECK(s.inversion.search.tau_initial == row("exact_inversion.search.tau_initial").default_value.get<double>());
  CHECK(s.inversion.search.growth == row("exact_inversion.search.growth").default_value.get<double>());
  CHECK(s.inversion.search.tau_tolerance == row("exact_inversion.search.tau_tolerance").default_value.get<double>());
  CHECK(s.inversion.search.tau_cap == row("exact_inversion.search.tau_cap").default_value.get<double>());
  CHECK(s.inversion.search.scan_points == row("exact_inversion.search.scan_points").default_value.get<int>());
  CHECK(s.inversion.hermite_step == row("exact_inversion.hermite_step").default_value.get<double>());
  CHECK(s.shaped.grid == row("shaping.grid").default_value.get<int>());
  CHECK(s.shaping.ei.tolerance == row("shaping.tolerance").default_value.get<double>());
  CHECK(s.robustness.damping_points == row("robustness.damping_scale.points").default_value.get<int>());
  CHECK(s.robustness.damping_min == row("robustness.damping_scale.min").default_value.get<double>());
  CHECK(s.robustness.damping_max == row("robustness.damping_scale.max").default_value.get<double>());
  CHECK(s.measure.horizon == row("measure.horizon").default_value.get<double>());
  CHECK(s.measure.max_step == row("measure.max_step").default_value.get<double>());

  Json a = shipped("flexarm");
  a["arm"].erase("inversion");
  a["arm"].erase("simulation");
  a["arm"]["path"].erase("transition_order");
  const CompareScenario r = parse_scenario(a, "defaults-arm.json");
  const ArmSpec& arm = r.arm;
  CHECK(arm.T == row("arm.inversion.T").default_value.get<double>());
  CHECK(arm.T_tolerance == row("arm.inversion.T_tolerance").default_value.get<double>());
  CHECK(arm.delta == row("arm.inversion.delta").default_value.get<double>());
  CHECK(arm.minimum_time == row("arm.inversion.minimum_time").default_value.get<bool>());
  CHECK(arm.inversion_methods == row("arm.inversion.methods").default_value.get<std::vector<std::string>>());
  CHECK(arm.fft.samples == row("arm.inversion.fft.samples").default_value.get<int>());
  CHECK(arm.fft.tolerance == row("arm.inversion.fft.tolerance").default_value.get<double>());
  CHECK(arm.fft.max_iterations == row("arm.inversion.fft.max_iterations").default_value.get<int>());
  CHECK(arm.ilc.samples == row("arm.inversion.ilc.samples").default_value.get<int>());
  CHECK(arm.ilc.tolerance == row("arm.inversion.ilc.tolerance").default_value.get<double>());
  CHECK(arm.ilc.gain_p == row("arm.inversion.ilc.gain_p").default_value.get<double>());
  CHECK(arm.regulation.degree == row("arm.inversion.regulation.degree").default_value.get<int>());
  CHECK(arm.regulation.tolerance == row("arm.inversion.regulation.tolerance").default_value.get<double>());
  CHECK(arm.cvode.rtol == row("arm.simulation.rtol").default_value.get<double>());
  CHECK(arm.cvode.atol == row("arm.simulation.atol").default_value.get<double>());
  CHECK(arm.output_step == row("arm.simulation.output_step").default_value.get<double>());
  CHECK(arm.tail == row("arm.simulation.tail").default_value.get<double>());
  CHECK(arm.robustness_rtol == row("arm.simulation.robustness_rtol").default_value.get<double>());
  CHECK(arm.transition_order == row("arm.path.transition_order").default_value.get<int>());

  Json c = shipped("jetto");
  c["closed_loop"].erase("peak_step");
  c["closed_loop"].erase("min_duration");
  c["closed_loop"].erase("max_duration");
  c["pseudo_inversion"].erase("degree");
  const CompareScenario q = parse_scenario(c, "defaults-loop.json");
  CHECK(q.closed_loop.peak_step == row("closed_loop.peak_step").default_value.get<double>());
  CHECK(q.closed_loop.min_duration == row("closed_loop.min_duration").default_value.get<double>());
  CHECK(q.closed_loop.max_duration == row("closed_loop.max_duration").default_value.get<double>());
  CHECK(InputBound{}.max_duration == q.closed_loop.max_duration);  // the library's default is the schema's
  CHECK(q.closed_loop.peak_tail == row("closed_loop.peak_tail").default_value.get<double>());
  CHECK(q.pseudo.settings.degree == row("pseudo_inversion.degree").default_value.get<int>());
  CHECK(q.pseudo.tighten_rounds == row("pseudo_inversion.tighten_rounds").default_value.get<int>());
}

TEST_CASE("docs/scenario_schema.md holds flexinv-compare's schema table verbatim") {
  const std::string doc = slurp(kSource + "/docs/scenario_schema.md");
  CHECK(doc.find(io::schema_markdown(scenario_schema())) != std::string::npos);
  // every integer row has a range inside int (the readers return int) except the seed
  for (const auto& k : scenario_schema().keys)
    if (k.type == io::KeyType::integer && k.path != "sweep.seed") {
      CAPTURE(k.path);
      CHECK(k.min >= -2147483648.0);
      CHECK(k.max <= 2147483647.0);
    }
}
