// The test suite's own comparison helpers: a check built on them must be able to fail.
#include "support/scalars.hpp"

#include <catch2/catch.hpp>

#include <limits>

using stance::testing::relative_error;

TEST_CASE("relative_error is infinite for a non-finite entry or a size mismatch", "[support]") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Eigen::Vector2d a(5.0, 1.0), b(5.0, 1.0);
  CHECK(relative_error(a, b) == 0.0);
  b(0) = 5.0 * (1.0 + 1e-12);
  CHECK(relative_error(a, b) == Approx(1e-12).epsilon(1e-3));
  b(0) = 1e-12;  // below 1 in magnitude: an absolute error
  CHECK(relative_error(a, b) == Approx(5.0 / 5.0).epsilon(1e-9));
  for (double bad : {nan, inf, -inf}) {
    Eigen::Vector2d x(bad, 1.0);
    CHECK(relative_error(x, a) == inf);
    CHECK(relative_error(a, x) == inf);
    CHECK_FALSE(relative_error(x, a) < 1e-10);  // a NaN output fails a tolerance check
  }
  CHECK(relative_error(Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero()) == inf);
}
