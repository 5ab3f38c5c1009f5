// Reading scenario files: every malformed input is a ScenarioError naming the
// file (and the key where there is one), never a crash, a raw library message
// or a silently kept value.
#include <catch2/catch.hpp>

#include <flexinv/io/csv.hpp>
#include <flexinv/io/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

using namespace flexinv;
using Catch::Contains;

namespace {
std::string scratch(const std::string& name, const std::string& text) {
  auto dir = std::filesystem::temp_directory_path() / "flexinv_test_io_json";
  std::filesystem::create_directories(dir);
  const auto path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}
}  // namespace

TEST_CASE("duplicate keys are an error naming the key path (nlohmann keeps the last)") {
  const auto p = scratch("dup.json", R"({"a": 1, "s": {"g": 2, "x": [1, {"k": 1, "k": 2}]}, "b": 3})");
  REQUIRE_THROWS_AS(io::read_json(p), ScenarioError);
  REQUIRE_THROWS_WITH(io::read_json(p), Contains("s.x[1].k") && Contains("twice") && Contains(p));
  const auto top = scratch("dup_top.json", R"({"search": {}, "y1": 1, "search": {}})");
  REQUIRE_THROWS_WITH(io::read_json(top), Contains("'search'") && Contains("twice"));
  // the same key in two different objects is fine
  const auto ok = scratch("nodup.json", R"({"a": {"k": 1}, "b": {"k": 2}, "c": [{"k": 1}, {"k": 2}]})");
  const auto j = io::read_json(ok);
  REQUIRE(j["b"]["k"] == 2);
  REQUIRE(j["c"][1]["k"] == 2);
}

TEST_CASE("deep nesting is refused before parsing (200,000 levels used to overflow the stack)") {
  const std::string deep = "{\"plant\": " + std::string(200000, '[') + std::string(200000, ']') + "}";
  const auto p = scratch("deep.json", deep);
  REQUIRE_THROWS_WITH(io::read_json(p), Contains("nest deeper than 32") && Contains(p));
  // brackets inside strings and comments do not count
  const auto s = scratch("strings.json", "{\"a\": \"" + std::string(100, '[') + "\", /* [[[[ */ \"b\": 1 // {{{{\n}");
  REQUIRE(io::read_json(s)["b"] == 1);
  // exactly at the limit is accepted
  const std::string at = std::string(31, '[') + "{}" + std::string(31, ']');
  REQUIRE_NOTHROW(io::parse_json(at, "mem"));
  REQUIRE_THROWS_AS(io::parse_json("[" + at + "]", "mem"), ScenarioError);
}

TEST_CASE("the depth scan and the parser agree on where a comment ends (CR), and NUL is refused") {
  // Hardening finding (#26): a // comment ended by CR or NUL hid the brackets after
  // it from the depth scan (the parser ends the comment there, the scan ran to LF);
  // 200,000 levels then ended in std::bad_alloc or the OOM killer.
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  for (const char* end : {"\r", "\r\n"}) {
    CAPTURE(std::string(end) == "\r" ? "CR" : "CRLF");
    const std::string text = std::string("{\"a\": 1 // comment") + end + "\"units\": " + deep + "}";
    REQUIRE_THROWS_WITH(io::parse_json(text, "mem"), Contains("nest deeper than 32"));
    // 40 levels under a free-form key are refused as well, not read past
    const std::string forty = std::string("{\"a\": 1 // c") + end + "\"units\": " + std::string(40, '[') +
                              std::string(40, ']') + "}";
    REQUIRE_THROWS_WITH(io::parse_json(forty, "mem"), Contains("nest deeper than 32"));
    // and a CR-ended comment is a comment to both: the key after it is read
    const auto j = io::parse_json(std::string("{\"a\": 1, // c") + end + "\"b\": [[2]]}", "mem");
    REQUIRE(j["b"][0][0] == 2);
  }
  // a NUL byte, anywhere (after a // comment, or between keys), is an error naming its place,
  // never the end of the document (an unknown key after it used to be ignored)
  const std::string nul_comment = std::string("{\"a\": 1 // c") + '\0' + "\"units\": " + deep + "}";
  REQUIRE_THROWS_WITH(io::parse_json(nul_comment, "mem"), Contains("NUL byte") && Contains("line 1, column 13"));
  const std::string nul_between = std::string("{\"a\": 1}") + '\0' + "{\"typo\": 2}";
  REQUIRE_THROWS_WITH(io::parse_json(nul_between, "mem"), Contains("NUL byte"));
  const auto p = scratch("nul.json", nul_between);
  REQUIRE_THROWS_WITH(io::read_json(p), Contains(p) && Contains("NUL byte"));
  // "\u0000" inside a string would cut a file name short ("flexarm.json\u0000x" loaded flexarm.json)
  REQUIRE_THROWS_WITH(io::parse_json(R"({"arm": {"model": "flexarm.json\u0000x"}})", "mem"),
                      Contains("arm.model") && Contains("NUL"));
}

TEST_CASE("parse errors carry no nlohmann exception ids") {
  for (const std::string text : {"{\"a\": x}", "{\"a\": 1e400}", "{\"a\": ", "[1, 2"}) {
    CAPTURE(text);
    try {
      io::parse_json(text, "mem");
      FAIL("accepted");
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      CAPTURE(what);
      REQUIRE(what.find("json.exception") == std::string::npos);
      REQUIRE(what.find("mem") == 0);
    }
  }
}

TEST_CASE("file-level problems name the file") {
  REQUIRE_THROWS_WITH(io::read_json("/nonexistent/x.json"), Contains("no such file") && Contains("/nonexistent/x.json"));
  const auto dir = std::filesystem::temp_directory_path().string();
  REQUIRE_THROWS_WITH(io::read_json(dir), Contains("folder"));
  const auto big = scratch("big.json", "{\"a\": \"" + std::string(2000, 'x') + "\"}");
  REQUIRE_THROWS_WITH(io::read_json(big, io::ReadLimits{1000, 32}), Contains("bytes") && Contains("limit"));
  const auto trunc = scratch("trunc.json", R"({"a": [1, 2)");
  REQUIRE_THROWS_WITH(io::read_json(trunc), Contains(trunc) && Contains("not valid JSON"));
  const auto huge = scratch("huge.json", R"({"eps0": 1e400})");
  REQUIRE_THROWS_WITH(io::read_json(huge), Contains(huge) && Contains("range of double"));
  const auto empty = scratch("empty.json", "");
  REQUIRE_THROWS_AS(io::read_json(empty), ScenarioError);
}

TEST_CASE("typed reads are strict: no bool or fraction becomes an integer") {
  const auto j = io::parse_json(R"({"i": 3, "f": 2.7, "b": true, "big": 9223372036854775808,
                                   "neg": -5, "x": 1e6, "s": "a", "v": [1, true]})", "mem");
  REQUIRE(io::get<int>(j, "i", "mem") == 3);
  REQUIRE_THROWS_WITH(io::get<int>(j, "f", "mem"), Contains("'f'") && Contains("integer"));
  REQUIRE_THROWS_AS(io::get<int>(j, "b", "mem"), ScenarioError);
  REQUIRE_THROWS_AS(io::get<int>(j, "big", "mem"), ScenarioError);
  REQUIRE_THROWS_AS(io::get<int>(j, "x", "mem"), ScenarioError);  // 1e6 is a float in JSON
  REQUIRE_THROWS_AS(io::get<unsigned>(j, "neg", "mem"), ScenarioError);
  REQUIRE(io::get<long>(j, "neg", "mem") == -5);
  REQUIRE_THROWS_AS(io::get<double>(j, "b", "mem"), ScenarioError);
  REQUIRE(io::get<double>(j, "i", "mem") == 3.0);
  REQUIRE_THROWS_AS(io::get<bool>(j, "i", "mem"), ScenarioError);
  REQUIRE(io::get<bool>(j, "b", "mem"));
  REQUIRE_THROWS_WITH(io::get_vector(j, "v", "mem"), Contains("v[1]"));
  REQUIRE_THROWS_AS(io::get<std::string>(j, "i", "mem"), ScenarioError);
}

TEST_CASE("a failed write is reported, never a silent truncated file") {
  if (!std::filesystem::exists("/dev/full")) return;  // Linux only
  REQUIRE_THROWS_WITH(io::write_json("/dev/full", io::Json{{"a", std::string(100000, 'x')}}), Contains("failed"));
  VectorXd t = VectorXd::LinSpaced(10000, 0.0, 1.0);
  REQUIRE_THROWS_WITH(io::write_csv("/dev/full", {"t"}, {t}), Contains("failed"));
  // invalid UTF-8 cannot be serialized: an error, not a 0-byte file
  const auto dir = std::filesystem::temp_directory_path() / "flexinv_test_io_json";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "a_file") << "x";  // a parent that is a file: the folder cannot be made (even as root)
  REQUIRE_THROWS_AS(io::write_json((dir / "a_file" / "b" / "summary.json").string(), io::Json::object()), ScenarioError);
  const auto bad = (dir / "bad_utf8.json").string();
  std::filesystem::remove(bad);
  REQUIRE_THROWS_AS(io::write_json(bad, io::Json{{"a", std::string("\xff\xfe")}}), ScenarioError);
  REQUIRE(!std::filesystem::exists(bad));
}
