// Records and their checks: every refusal names the file, the column and the row.
#include "flexinv/ident.hpp"
#include "support/ident_plants.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

using namespace flexinv;
using Catch::Matchers::Contains;

namespace {

ident::Record good(Eigen::Index N = 400) {
  flexinv::testing::Rng rng(5);
  ident::Record r;
  r.times = VectorXd::LinSpaced(N, 0.0, 0.01 * double(N - 1));
  r.inputs = flexinv::testing::random_steps(1, N, 3, rng);
  r.outputs = r.inputs * 0.5;
  r.source = "run1.csv";
  r.time_name = "t [s]";
  r.input_names = {"u"};
  r.output_names = {"y"};
  return r;
}

}  // namespace

TEST_CASE("validate_record accepts a good record") { REQUIRE_NOTHROW(ident::validate_record(good())); }

TEST_CASE("validate_record: non-increasing and non-uniform time name the row") {
  auto r = good();
  r.times(17) = r.times(16);
  REQUIRE_THROWS_WITH(ident::validate_record(r),
                      Contains("run1.csv") && Contains("'t [s]'") && Contains("row 18") && Contains("increase"));
  r = good();
  r.times(30) += 0.004;
  REQUIRE_THROWS_AS(ident::validate_record(r), ident::DataError);
  REQUIRE_THROWS_WITH(ident::validate_record(r), Contains("row 31") && Contains("uniform"));
}

TEST_CASE("validate_record: NaN names the column and row") {
  auto r = good();
  r.outputs(0, 99) = std::nan("");
  REQUIRE_THROWS_WITH(ident::validate_record(r), Contains("column 'y'") && Contains("row 100"));
  r = good();
  r.inputs(0, 3) = INFINITY;
  REQUIRE_THROWS_WITH(ident::validate_record(r), Contains("column 'u'") && Contains("row 4"));
}

TEST_CASE("validate_record: a constant input does not excite") {
  auto r = good();
  r.inputs.setConstant(2.0);
  REQUIRE_THROWS_WITH(ident::validate_record(r), Contains("input column 'u'") && Contains("constant"));
}

TEST_CASE("require_order_supported: too few samples, horizon, persistent excitation") {
  auto r = good(60);
  REQUIRE_THROWS_WITH(ident::require_order_supported(r, 4, 20), Contains("too few") && Contains("60 rows"));
  REQUIRE_THROWS_WITH(ident::require_order_supported(good(), 8, 4), Contains("horizon"));
  // A single sinusoid excites one frequency: its Hankel matrix has rank 2.
  auto s = good();
  for (Eigen::Index k = 0; k < s.samples(); ++k) s.inputs(0, k) = std::sin(3.0 * s.times(k));
  REQUIRE_THROWS_WITH(ident::require_order_supported(s, 4, 6),
                      Contains("not persistently exciting") && Contains("rank 2"));
  REQUIRE_NOTHROW(ident::require_order_supported(good(), 4, 6));
  // subspace_identify refuses it too, with the same reason.
  ident::SubspaceSettings st;
  st.order = 4;
  st.horizon = 6;
  REQUIRE_THROWS_WITH(ident::subspace_identify(s, st), Contains("not persistently exciting"));
}

TEST_CASE("read_record: columns by name, missing and non-numeric cells named") {
  const auto dir = std::filesystem::temp_directory_path() / "flexinv_test_ident_record";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "run1.csv").string();
  {
    std::ofstream f(path);
    f << "t [s],u,y,other\n";
    for (int k = 0; k < 50; ++k) f << 0.01 * k << "," << ((k / 3) % 2 ? 1.0 : -1.0) << "," << 0.1 * k << ",x\n";
  }
  const auto r = ident::read_record(path, "t [s]", {"u"}, {"y"});
  CHECK(r.samples() == 50);
  CHECK(r.outputs(0, 10) == Approx(1.0));
  CHECK(r.step() == Approx(0.01));
  REQUIRE_THROWS_WITH(ident::read_record(path, "t [s]", {"v"}, {"y"}),
                      Contains("run1.csv") && Contains("no column 'v'"));
  REQUIRE_THROWS_WITH(ident::read_record(path, "t [s]", {"u"}, {"other"}),
                      Contains("column 'other'") && Contains("row 1") && Contains("not a number"));
  {
    std::ofstream f(path);
    f << "t,u,y\n0,1,0\n0.01,-1\n";
  }
  REQUIRE_THROWS_WITH(ident::read_record(path, "t", {"u"}, {"y"}), Contains("row 2") && Contains("2 cells"));
}

TEST_CASE("nrmse_fit_percent is MATLAB's compare fit") {
  MatrixXd y(1, 4), s(1, 4);
  y << 1, 2, 3, 4;
  s = y;
  CHECK(ident::nrmse_fit_percent(y, s)(0) == Approx(100));
  s.setConstant(2.5);  // the mean: fit 0
  CHECK(ident::nrmse_fit_percent(y, s)(0) == Approx(0).margin(1e-12));
}
