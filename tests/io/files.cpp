#include <catch2/catch.hpp>

#include <flexinv/io.hpp>

#include <filesystem>
#include <fstream>

using namespace flexinv;

namespace {
std::string scratch(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / "flexinv_test_io";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}
}  // namespace

TEST_CASE("CSV round trip keeps every digit") {
  VectorXd t = VectorXd::LinSpaced(11, 0.0, 1.0);
  VectorXd y = t.array().sin() / 3.0;
  const auto path = scratch("rt.csv");
  io::write_csv(path, {"t", "y"}, {t, y});
  std::vector<std::string> header;
  auto cols = io::read_csv(path, &header);
  REQUIRE(header == std::vector<std::string>{"t", "y"});
  REQUIRE(cols.size() == 2);
  REQUIRE((cols[1] - y).cwiseAbs().maxCoeff() == 0.0);
  REQUIRE_THROWS_AS(io::write_csv(path, {"t", "y"}, {t, y.head(3)}), DimensionError);
}

TEST_CASE("scenario keys: missing and mistyped keys are named") {
  const auto path = scratch("s.json");
  std::ofstream(path) << R"({"y1": 0.1, "zeros": [9.31, [-1, 2]], "name": "x"})";
  auto j = io::read_json(path);
  REQUIRE(io::get<double>(j, "y1", path) == 0.1);
  REQUIRE(io::get_or<int>(j, "l", 2, path) == 2);
  auto z = io::get_complex_vector(j, "zeros", path);
  REQUIRE(z[1] == std::complex<double>(-1, 2));
  REQUIRE_THROWS_WITH(io::get<double>(j, "tau", path), Catch::Contains("'tau' is missing"));
  REQUIRE_THROWS_AS(io::get<double>(j, "name", path), ScenarioError);
  REQUIRE_THROWS_AS(io::read_json(scratch("absent.json")), ScenarioError);
}
