// Coordinate functions: values and derivatives against closed forms and autodiff, spline properties.

#include "support/scalars.hpp"

#include <stance/model/coordinate_function.hpp>

#include <catch2/catch.hpp>

using namespace stance;

namespace {

/// f' and f'' of any function against autodiff (f' from value, f'' from the first derivative).
void check_derivatives_by_autodiff(const CoordinateFunction<double>& f, double x) {
  const CoordinateFunction<AutoDiff1> f_ad = f.cast<AutoDiff1>();
  const FunctionValue<AutoDiff1> v = f_ad.evaluate(seeded(x, 1.0));
  const FunctionValue<double> d = f.evaluate(x);
  // Tolerance: AD of a cubic or polynomial is exact up to a few roundings.
  CHECK(v.value.derivatives()(0) == Approx(d.first).epsilon(1e-13).margin(1e-13));
  CHECK(v.first.derivatives()(0) == Approx(d.second).epsilon(1e-13).margin(1e-13));
  CHECK(v.value.value() == d.value);
}

}  // namespace

TEST_CASE("constant, linear, polynomial and multiplier functions", "[function]") {
  const auto c = CoordinateFunction<double>::constant(0.25);
  CHECK(c(3.0) == 0.25);
  CHECK(c.evaluate(3.0).first == 0.0);
  const auto l = CoordinateFunction<double>::linear(2.0, -1.0);
  CHECK(l(3.0) == 5.0);
  CHECK(l.evaluate(3.0).first == 2.0);
  // 2x³ − x + 4, highest power first.
  const auto p = CoordinateFunction<double>::polynomial({2.0, 0.0, -1.0, 4.0});
  for (double x : {-1.5, 0.0, 0.3, 2.0}) {
    const FunctionValue<double> v = p.evaluate(x);
    CHECK(v.value == Approx(2 * x * x * x - x + 4).epsilon(1e-15));
    CHECK(v.first == Approx(6 * x * x - 1).epsilon(1e-15));
    CHECK(v.second == Approx(12 * x).epsilon(1e-15).margin(1e-15));
    check_derivatives_by_autodiff(p, x);
  }
  const auto m = CoordinateFunction<double>::multiplier(3.0, p);
  CHECK(m(2.0) == Approx(3.0 * p(2.0)).epsilon(1e-15));
  CHECK(m.evaluate(2.0).second == Approx(3.0 * p.evaluate(2.0).second).epsilon(1e-15));
}

TEST_CASE("only f(x) = x takes the identity shortcut, with the values of the general path", "[function]") {
  CHECK(CoordinateFunction<double>::identity().is_identity());
  CHECK(CoordinateFunction<double>::linear(1.0, 0.0).is_identity());
  CHECK_FALSE(CoordinateFunction<double>::linear(1.0, 1e-300).is_identity());
  CHECK_FALSE(CoordinateFunction<double>::linear(1.0 + 1e-16 * 4, 0.0).is_identity());
  CHECK_FALSE(CoordinateFunction<double>::multiplier(2.0, CoordinateFunction<double>::identity()).is_identity());
  CHECK_FALSE(CoordinateFunction<double>::polynomial({1.0, 0.0}).is_identity());  // same f, not the Linear kind
  // 0.5 · (2x): the scaled path, not the shortcut, although its values are those of x.
  const auto halved = CoordinateFunction<double>::multiplier(0.5, CoordinateFunction<double>::linear(2.0, 0.0));
  CHECK_FALSE(halved.is_identity());
  // A slope that carries a sensitivity is not the constant 1: the shortcut would drop its derivative.
  AutoDiff1 slope(1.0, Eigen::Matrix<double, 1, 1>(1.0));
  const auto sensitive = CoordinateFunction<AutoDiff1>::linear(slope, AutoDiff1(0.0));
  CHECK_FALSE(sensitive.is_identity());
  CHECK(sensitive.evaluate(AutoDiff1(3.0)).value.derivatives()(0) == 3.0);  // d(slope·x)/d slope = x
  CHECK(sensitive.cast<double>().is_identity());  // the cast drops the derivative
  for (double x : {-2.5, -0.0, 0.0, 1e-300, 0.7, 3.0}) {
    const FunctionValue<double> v = CoordinateFunction<double>::identity().evaluate(x);
    CHECK(v.value == x);
    CHECK(v.first == 1.0);
    CHECK(v.second == 0.0);
    CHECK(halved.evaluate(x).value == x);
  }
}

TEST_CASE("SimmSpline reproduces a cubic exactly and interpolates its knots", "[function][spline]") {
  // The Forsythe-Malcolm-Moler end conditions match the third derivative of the cubics through the
  // end knots, so any cubic is reproduced exactly on unevenly spaced knots.
  auto cubic = [](double x) { return 0.3 * x * x * x - 0.5 * x * x + 2.0 * x - 1.0; };
  const std::vector<double> x{-1.0, -0.4, 0.1, 0.9, 1.3, 2.2};
  std::vector<double> y;
  for (double xi : x) y.push_back(cubic(xi));
  const auto s = CoordinateFunction<double>::simm_spline(x, y);
  for (double t = -1.0; t <= 2.2; t += 0.05) {
    const FunctionValue<double> v = s.evaluate(t);
    CHECK(v.value == Approx(cubic(t)).epsilon(1e-12).margin(1e-12));
    CHECK(v.first == Approx(0.9 * t * t - t + 2.0).epsilon(1e-11).margin(1e-11));
    CHECK(v.second == Approx(1.8 * t - 1.0).epsilon(1e-10).margin(1e-10));
    check_derivatives_by_autodiff(s, t);
  }
  for (std::size_t i = 0; i < x.size(); ++i) CHECK(s(x[i]) == Approx(y[i]).epsilon(1e-15).margin(1e-15));
}

TEST_CASE("SimmSpline with three knots is the parabola through them, with two the line", "[function][spline]") {
  const auto s3 = CoordinateFunction<double>::simm_spline({0.0, 1.0, 3.0}, {1.0, 0.0, 4.0});
  // Parabola through (0,1), (1,0), (3,4): y = x² − 2x + 1.
  for (double t : {0.0, 0.5, 1.7, 3.0}) CHECK(s3(t) == Approx(t * t - 2 * t + 1).epsilon(1e-14).margin(1e-14));
  const auto s2 = CoordinateFunction<double>::simm_spline({0.0, 2.0}, {1.0, 2.0});
  CHECK(s2(1.0) == Approx(1.5).epsilon(1e-15));
  CHECK(s2.evaluate(1.0).second == 0.0);
}

TEST_CASE("natural cubic spline: zero end curvature, C2 at knots, linear extrapolation", "[function][spline]") {
  const std::vector<double> x{0.0, 0.5, 1.1, 2.0, 2.4};
  const std::vector<double> y{0.0, 0.3, -0.2, 0.5, 0.1};
  for (const auto& s : {CoordinateFunction<double>::natural_cubic_spline(x, y), CoordinateFunction<double>::simm_spline(x, y)}) {
    for (std::size_t i = 0; i < x.size(); ++i) CHECK(s(x[i]) == Approx(y[i]).epsilon(1e-14).margin(1e-14));
    for (std::size_t i = 1; i + 1 < x.size(); ++i) {  // continuity of f, f', f'' across interior knots
      const double e = 1e-9;
      const FunctionValue<double> left = s.evaluate(x[i] - e), right = s.evaluate(x[i] + e);
      CHECK(left.first == Approx(right.first).margin(1e-7));
      CHECK(left.second == Approx(right.second).margin(1e-6));
    }
    // Outside the knots: the end value plus the end slope times the distance.
    const FunctionValue<double> end = s.evaluate(2.4);
    CHECK(s(3.0) == Approx(end.value + 0.6 * end.first).epsilon(1e-14));
    CHECK(s.evaluate(3.0).second == 0.0);
    CHECK(s(-1.0) == Approx(y[0] - 1.0 * s.evaluate(0.0).first).epsilon(1e-14));
    for (double t : {0.2, 0.7, 1.5, 2.3}) check_derivatives_by_autodiff(s, t);
  }
  const auto natural = CoordinateFunction<double>::natural_cubic_spline(x, y);
  CHECK(natural.evaluate(0.0).second == Approx(0.0).margin(1e-14));
  CHECK(natural.evaluate(2.4 - 1e-12).second == Approx(0.0).margin(1e-9));
}

TEST_CASE("bad spline input is rejected with a message that names the problem", "[function][errors]") {
  CHECK_THROWS_WITH(CoordinateFunction<double>::simm_spline({0.0, 2.0, 1.0}, {0, 1, 2}),
                    Catch::Contains("not strictly increasing") && Catch::Contains("x[2] = 1"));
  CHECK_THROWS_WITH(CoordinateFunction<double>::natural_cubic_spline({0.0, 1.0, 1.0}, {0, 1, 2}), Catch::Contains("not strictly increasing"));
  CHECK_THROWS_WITH(CoordinateFunction<double>::simm_spline({0.0, 1.0}, {0, 1, 2}), Catch::Contains("2 x values but 3 y values"));
  CHECK_THROWS_WITH(CoordinateFunction<double>::simm_spline({0.0}, {0}), Catch::Contains("at least 2 knots"));
  CHECK_THROWS_WITH(CoordinateFunction<double>::simm_spline({0.0, std::nan("")}, {0, 1}), Catch::Contains("not finite"));
  CHECK_THROWS_AS(CoordinateFunction<double>::polynomial({}), std::invalid_argument);
}

TEMPLATE_LIST_TEST_CASE("coordinate functions in every scalar agree with double", "[function][scalar]", stance::testing::Scalars) {
  using S = TestType;
  const auto s = CoordinateFunction<double>::simm_spline({-1.0, 0.0, 0.7, 1.5, 2.0}, {0.1, -0.2, 0.3, 0.0, 0.4});
  const auto s_cast = s.cast<S>();
  for (double t : {-2.0, -0.5, 0.3, 1.1, 1.9, 2.5}) {
    const FunctionValue<S> v = s_cast.evaluate(S(t));
    const FunctionValue<double> d = s.evaluate(t);
    CHECK(scalar_value(v.value) == Approx(d.value).epsilon(stance::testing::algebra_tolerance<S>()).margin(1e-6));
    CHECK(scalar_value(v.first) == Approx(d.first).epsilon(stance::testing::algebra_tolerance<S>()).margin(1e-5));
  }
}
