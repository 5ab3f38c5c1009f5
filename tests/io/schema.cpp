// Declarative scenario schemas: each rule (type, range, unknown key, missing
// key, wrong kind of section) produces one error naming the file, the JSON
// path, the value and what is allowed; defaults come from the table.
#include <catch2/catch.hpp>

#include <flexinv/io/schema.hpp>

#include <string>

using namespace flexinv;
using Catch::Contains;
using io::Key;
using T = io::KeyType;

namespace {
const io::Schema& demo() {
  static const io::Schema s = [] {
    io::Schema s{"demo", "1", {}};
    s.add(Key("y1", T::number, "tip motion").req().in(-10, 10).with_unit("m"));
    s.add(Key("order", T::integer, "order").in(1, 12).def(2));
    s.add(Key("flag", T::boolean, "a switch").def(false));
    s.add(Key("search", T::object, "search settings"));
    s.add(Key("search.tau_tolerance", T::number, "bracket width").in(1e-9, 1).def(1e-6).with_unit("s"));
    s.add(Key("search.growth", T::number, "growth").above(1, 100).def(2.0));
    s.add(Key("zeros", T::complex_array, "zeros").in(-1e6, 1e6).items(0, 4));
    s.add(Key("v", T::object_array, "variants").items(0, 3));
    s.add(Key("v[].name", T::string, "name").req().one_of({"alpha", "beta"}));
    s.add(Key("A", T::matrix, "matrix").in(-1, 1).items(1, 3));
    s.add(Key("notes", T::any, "free"));
    return s;
  }();
  return s;
}
void check(const std::string& text) { io::Scenario(io::parse_json(text, "f.json"), "f.json", demo()); }
}  // namespace

TEST_CASE("a valid file reads its values and the table's defaults") {
  const io::Scenario sc(io::parse_json(R"({"y1": 0.5, "search": {"growth": 3}, "zeros": [1, [2, -3]],
                                            "v": [{"name": "beta"}], "A": [[0.5, 0], [0, 1]], "notes": {"x": [1]}})",
                                       "f.json"),
                        "f.json", demo());
  CHECK(sc.number("y1") == 0.5);
  CHECK(sc.integer("order") == 2);  // default
  CHECK(!sc.boolean("flag"));
  CHECK(sc.number("search.tau_tolerance") == 1e-6);
  CHECK(sc.number("search.growth") == 3);
  CHECK(sc.complex_vector("zeros")[1] == std::complex<double>(2, -3));
  CHECK(sc.string("v[0].name") == "beta");
  CHECK(sc.matrix("A")(1, 1) == 1);
  CHECK(sc.has("search.growth"));
  CHECK(!sc.has("search.tau_tolerance"));
}

TEST_CASE("wrong types: a boolean is not a number, a fraction not an integer") {
  CHECK_THROWS_WITH(check(R"({"y1": true})"), Contains("f.json") && Contains("y1 = true") && Contains("boolean is not a number"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "order": 2.7})"), Contains("order = 2.7") && Contains("an integer in [1, 12]"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "order": 3.0})"), Contains("without a fraction"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "order": 9223372036854775808})"), Contains("out of range"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "flag": 1})"), Contains("flag = 1") && Contains("true or false"));
  CHECK_THROWS_WITH(check(R"({"y1": "1"})"), Contains("y1 = \"1\""));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "zeros": [[1, 2, 3]]})"), Contains("zeros[0]"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "A": [[0, 0], [0]]})"), Contains("A[1]") && Contains("row has 1"));
  CHECK_THROWS_WITH(check(R"([1, 2])"), Contains("must be a JSON object"));
  CHECK_THROWS_WITH(check(R"(null)"), Contains("f.json") && Contains("JSON object"));
}

TEST_CASE("ranges: open and closed ends, tiny and huge values, array lengths") {
  CHECK_THROWS_WITH(check(R"({"y1": 1e308})"), Contains("y1 = 1e+308") && Contains("[-10, 10]") && Contains("(m)"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": {"tau_tolerance": 1e-300}})"),
                    Contains("search.tau_tolerance = 1e-300") && Contains("[1e-09, 1]") && Contains("(s)"));
  CHECK_THROWS_AS(check(R"({"y1": 1, "search": {"tau_tolerance": 5e-324}})"), ScenarioError);
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": {"growth": 1}})"), Contains("(1, 100]"));  // open end
  CHECK_NOTHROW(check(R"({"y1": 1, "search": {"growth": 100}})"));                            // closed end
  CHECK_NOTHROW(check(R"({"y1": -0.0})"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "zeros": [1, 2, 3, 4, 5]})"), Contains("5 entries; allowed 0 to 4"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "zeros": [[1, 1e7]]})"), Contains("zeros[0][1]"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "v": [{"name": "gamma"}]})"), Contains("v[0].name") && Contains("\"alpha\""));
}

TEST_CASE("unknown keys name the closest known key, missing keys and wrong sections are named") {
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": {"tau_tolerance_": 1e-6}})"),
                    Contains("unknown key 'search.tau_tolerance_'") && Contains("did you mean 'search.tau_tolerance'"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "serch": {}})"), Contains("did you mean 'search'"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "completely_different": 1})"),
                    Contains("unknown key 'completely_different'") && !Contains("did you mean"));
  CHECK_THROWS_WITH(check(R"({"order": 2})"), Contains("key 'y1' is missing") && Contains("[-10, 10]"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "v": [{}]})"), Contains("'v[0].name' is missing"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": 1})"), Contains("search = 1") && Contains("an object"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": []})"), Contains("search = []"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "search": "abc"})"), Contains("an object"));
  CHECK_THROWS_WITH(check(R"({"y1": 1, "v": [1]})"), Contains("v[0] = 1"));
}

TEST_CASE("edit distance and the closest candidate") {
  CHECK(io::edit_distance("kitten", "sitting") == 3);
  CHECK(io::edit_distance("", "abc") == 3);
  CHECK(io::edit_distance("abc", "abc") == 0);
  CHECK(io::closest("true_plant_", {"true_plant", "plant", "true_plant_variants"}) == "true_plant");
  CHECK(io::closest("zzzzzz", {"plant", "order"}).empty());
}

TEST_CASE("the Markdown table has one row per key with range, default and unit") {
  const std::string md = io::schema_markdown(demo());
  CHECK(md.find("| `search.tau_tolerance` | number | [1e-09, 1] | `1e-06` | s | bracket width |") != std::string::npos);
  CHECK(md.find("| `y1` | number | [-10, 10] | required | m | tip motion |") != std::string::npos);
  CHECK(md.find("| `v[].name` | string | `\"alpha\"`, `\"beta\"` | required |") != std::string::npos);
  std::size_t rows = 0;
  for (char c : md) rows += c == '\n';
  CHECK(rows == demo().keys.size() + 2);
}

TEST_CASE("string arrays, a number or an object, a string or an array of objects") {
  io::Schema s{"mixed", "1", {}};
  s.add(Key("names", T::string_array, "names").one_of({"zv", "zvd"}).items(0, 3));
  s.add(Key("scale", T::number_or_object, "scale").above(0, 10));
  s.add(Key("scale.distribution", T::string, "kind").req().one_of({"uniform"}));
  s.add(Key("scale.min", T::number, "lower end").above(0, 10));
  s.add(Key("modes", T::string_or_object_array, "modes").one_of({"design_plant"}).items(1, 2));
  s.add(Key("modes[].omega", T::number, "omega").req().above(0, 100));
  auto ok = [&](const std::string& text) { CHECK_NOTHROW(io::validate(io::parse_json(text, "m.json"), s, "m.json")); };
  auto bad = [&](const std::string& text, const std::string& fragment) {
    CAPTURE(text);
    CHECK_THROWS_WITH(io::validate(io::parse_json(text, "m.json"), s, "m.json"), Contains("m.json") && Contains(fragment));
  };
  ok(R"({"names": ["zv", "zvd"], "scale": 2, "modes": "design_plant"})");
  ok(R"({"names": [], "scale": {"distribution": "uniform", "min": 0.5}, "modes": [{"omega": 3}]})");
  bad(R"({"names": ["zv", "zx"]})", "names[1] = \"zx\": not an allowed value (did you mean \"zv\"?)");
  bad(R"({"names": "zv"})", "names = \"zv\": expected an array of strings");
  bad(R"({"names": ["zv", "zv", "zvd", "zv"]})", "4 entries; allowed 0 to 3");
  bad(R"({"names": [1]})", "names[0] = 1");
  bad(R"({"scale": 0})", "scale = 0: out of range: expected a number or an object in (0, 10]");
  bad(R"({"scale": true})", "a boolean is not a number");
  bad(R"({"scale": "2"})", "scale = \"2\"");
  bad(R"({"scale": {"min": 1}})", "key 'scale.distribution' is missing");
  bad(R"({"scale": {"distribution": "uniform", "mn": 1}})", "unknown key 'scale.mn' (did you mean 'scale.min'?)");
  bad(R"({"modes": "design_arm"})", "modes = \"design_arm\": not an allowed value");
  bad(R"({"modes": []})", "0 entries; allowed 1 to 2");
  bad(R"({"modes": [{"omega": -1}]})", "modes[0].omega = -1: out of range");
  bad(R"({"modes": [3]})", "each entry must be an object");
  bad(R"({"modes": {"omega": 3}})", "expected a string or an array of objects");
  const std::string md = io::schema_markdown(s);
  CHECK(md.find("| `names` | array of strings | `\"zv\"`, `\"zvd\"`; 0–3 entries |") != std::string::npos);
  CHECK(md.find("| `scale` | number or object | (0, 10] |") != std::string::npos);
  CHECK(md.find("| `modes` | string or array of objects | `\"design_plant\"`; 1–2 entries |") != std::string::npos);
}
