#include <catch2/catch.hpp>

#include <flexinv/error.hpp>

#include <cmath>
#include <string>

using namespace flexinv;

TEST_CASE("require_* name the argument and the value") {
  try {
    detail::require_positive("theta_ddot_max", -2.0);
    FAIL("no throw");
  } catch (const InvalidArgument& e) {
    REQUIRE(std::string(e.what()) == "theta_ddot_max must be > 0 (got -2)");
  }
  REQUIRE_THROWS_AS(detail::require_finite("x", std::nan("")), InvalidArgument);
  REQUIRE_THROWS_AS(detail::require_size("b", 3, 4), DimensionError);
  REQUIRE_NOTHROW(detail::require_positive("h", 0.7));
}

TEST_CASE("every flexinv error is caught as flexinv::Error and std::exception") {
  REQUIRE_THROWS_AS(throw NotApplicable("x"), Error);
  REQUIRE_THROWS_AS(throw SolverError("x"), std::runtime_error);
  REQUIRE_THROWS_AS(throw DimensionError("x"), InvalidArgument);
}
