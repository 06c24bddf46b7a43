// Muscle wrapping (muscle/wrap_cylinder.hpp, muscle/path_wrapping.hpp, io/osim/wrap_objects.hpp):
// closed forms of a segment over a cylinder, tangency, quadrants, L(q) and g(q) against central
// differences and autodiff through wrap transitions, the reader's layouts and errors
// (docs/muscles.md#wrapping).

#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/io/osim/wrap_objects.hpp>
#include <stance/muscle/path_wrapping.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

using namespace stance;
using stance::testing::relative_error;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The planar wrap of P1 → P2 (in a plane z = const) around the circle of radius R about z, turning
/// counterclockwise (sense +1) or clockwise (−1) from P1: the two tangent lengths and the arc angle.
struct PlanarWrap {
  double tangent1, tangent2, theta;
  double length(double R) const { return tangent1 + tangent2 + R * theta; }
};
PlanarWrap planar_wrap(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, double R, int sense) {
  const double d1 = p1.norm(), d2 = p2.norm();
  const double phi1 = std::atan2(p1.y(), p1.x()), phi2 = std::atan2(p2.y(), p2.x());
  double gap = sense > 0 ? phi2 - phi1 : phi1 - phi2;
  while (gap < 0) gap += 2 * kPi;
  return PlanarWrap{std::sqrt(d1 * d1 - R * R), std::sqrt(d2 * d2 - R * R), gap - std::acos(R / d1) - std::acos(R / d2)};
}

template <class S> Vector3<S> vec(double x, double y, double z) { return Vector3<S>(S(x), S(y), S(z)); }

/// |(r − foot)·(p − r)| / (R ‖p − r‖) and |‖r − foot‖ − R|: the line from p meets the cylinder
/// tangentially at r, and r is on it.
template <class S> void check_tangent(const Vector3<S>& p, const Vector3<S>& r, double R, double tol) {
  const Eigen::Vector3d pd(scalar_value(p.x()), scalar_value(p.y()), scalar_value(p.z()));
  const Eigen::Vector3d rd(scalar_value(r.x()), scalar_value(r.y()), scalar_value(r.z()));
  const Eigen::Vector3d radial(rd.x(), rd.y(), 0.0);
  CHECK(std::abs(radial.norm() - R) <= tol * R);
  CHECK(std::abs(radial.dot(pd - rd)) <= tol * R * (pd - rd).norm());
}

/// Tolerances per scalar: the closed forms agree to rounding (a few dozen flops) in double and
/// autodiff; float keeps about 1e-6 of the 0.1 m lengths.
template <class S> double wrap_tolerance() { return std::is_same_v<S, float> ? 2e-5 : 1e-12; }

}  // namespace

TEMPLATE_LIST_TEST_CASE("A segment clearing a cylinder does not wrap; one through it must", "[muscle][wrap]",
                        stance::testing::Scalars) {
  using S = TestType;
  const S R = S(0.03), len = S(0.2);
  const muscle::WrapQuadrant all;
  // The line y = 0.05 passes 0.05 m from the axis: clear.
  CHECK(muscle::wrap_cylinder<S>(vec<S>(0.1, 0.05, 0), vec<S>(-0.1, 0.05, 0), R, len, all, true).action ==
        muscle::WrapAction::NoWrap);
  // y = 0.01: through the cylinder, mandatory.
  CHECK(muscle::wrap_cylinder<S>(vec<S>(0.1, 0.01, 0), vec<S>(-0.1, 0.01, 0), R, len, all, true).action ==
        muscle::WrapAction::MandatoryWrap);
  // The segment stops short of the cylinder although its line passes through it (t12 outside (0, 1)).
  CHECK(muscle::wrap_cylinder<S>(vec<S>(0.2, 0.01, 0), vec<S>(0.1, 0.01, 0), R, len, all, true).action ==
        muscle::WrapAction::NoWrap);
  // An end point inside the radius.
  CHECK(muscle::wrap_cylinder<S>(vec<S>(0.02, 0.0, 0.5), vec<S>(-0.1, 0.01, 0), R, len, all, true).action ==
        muscle::WrapAction::InsideRadius);
}

TEMPLATE_LIST_TEST_CASE("A path across a cylinder's axis: two tangents and the arc R·θ exactly", "[muscle][wrap]",
                        stance::testing::Scalars) {
  using S = TestType;
  const double R = 0.03, tol = wrap_tolerance<S>();
  const Eigen::Vector2d p1(0.1, 0.01), p2(-0.07, 0.02);
  const muscle::SegmentWrap<S> w = muscle::wrap_cylinder<S>(vec<S>(p1.x(), p1.y(), 0), vec<S>(p2.x(), p2.y(), 0), S(R),
                                                            S(0.2), muscle::WrapQuadrant{}, true);
  REQUIRE(w.action == muscle::WrapAction::MandatoryWrap);
  const PlanarWrap expected = planar_wrap(p1, p2, R, +1);  // over the top (+y), the side the line passes
  CHECK(std::abs(scalar_value(w.surface_length) - R * expected.theta) <= tol * R);
  const Vector3<S> P1 = vec<S>(p1.x(), p1.y(), 0), P2 = vec<S>(p2.x(), p2.y(), 0);
  const double total = scalar_value((w.r1_W - P1).norm() + w.surface_length + (P2 - w.r2_W).norm());
  CHECK(std::abs(total - expected.length(R)) <= tol * expected.length(R));
  CHECK(std::abs(scalar_value(w.r1_W.z())) <= tol);
  check_tangent<S>(P1, w.r1_W, R, tol);
  check_tangent<S>(P2, w.r2_W, R, tol);
}

TEMPLATE_LIST_TEST_CASE("With an axial offset the surface path is the helix √((Rθ)² + Δz²)", "[muscle][wrap]",
                        stance::testing::Scalars) {
  using S = TestType;
  const double R = 0.03, tol = wrap_tolerance<S>();
  const Eigen::Vector2d p1(0.1, 0.01), p2(-0.07, 0.02);
  const Vector3<S> P1 = vec<S>(p1.x(), p1.y(), 0.03), P2 = vec<S>(p2.x(), p2.y(), -0.02);
  const muscle::SegmentWrap<S> w = muscle::wrap_cylinder<S>(P1, P2, S(R), S(0.2), muscle::WrapQuadrant{}, true);
  REQUIRE(w.action == muscle::WrapAction::MandatoryWrap);
  const PlanarWrap planar = planar_wrap(p1, p2, R, +1);
  const double dz = scalar_value(w.r2_W.z() - w.r1_W.z());
  CHECK(dz < 0.0);  // the tangent points slid toward their end points' heights
  CHECK(std::abs(scalar_value(w.surface_length) - std::hypot(R * planar.theta, dz)) <= tol * R);
  check_tangent<S>(P1, w.r1_W, R, tol);
  check_tangent<S>(P2, w.r2_W, R, tol);
  // OpenSim's path (straight, helix, straight) is a path over the cylinder, so it is no shorter than
  // the geodesic, the straight line of the unrolled cylinder: √((t1 + Rθ + t2)² + (z2 − z1)²).
  const double total = scalar_value((w.r1_W - P1).norm() + w.surface_length + (P2 - w.r2_W).norm());
  const double geodesic = std::hypot(planar.length(R), -0.05);
  CHECK(total >= geodesic * (1 - tol));
  CHECK(total - geodesic < 1e-3 * geodesic);  // and close to it (measured 3.6e-6 relative, double)
}

TEMPLATE_LIST_TEST_CASE("A quadrant forces the side of the wrap", "[muscle][wrap]", stance::testing::Scalars) {
  using S = TestType;
  const double R = 0.03, tol = wrap_tolerance<S>();
  const muscle::WrapQuadrant plus_y{1, +1}, minus_y{1, -1}, plus_x{0, +1};
  const Eigen::Vector2d a1(0.1, 0.01), a2(-0.07, 0.02);  // the line crosses the cylinder near +y
  const Eigen::Vector2d b1(0.1, 0.2), b2(-0.1, 0.2);     // the line clears it on the +y side
  const Eigen::Vector2d c1(0.02, 0.04), c2(-0.025, 0.04);  // close above it: round underneath is > π
  const auto wrap = [&](const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const muscle::WrapQuadrant& q) {
    return muscle::wrap_cylinder<S>(vec<S>(p1.x(), p1.y(), 0), vec<S>(p2.x(), p2.y(), 0), S(R), S(0.2), q, true);
  };
  // +y: the crossing wraps over the top as unconstrained; the clear line stays straight.
  const muscle::SegmentWrap<S> top = wrap(a1, a2, plus_y);
  CHECK(top.action == muscle::WrapAction::MandatoryWrap);
  CHECK(std::abs(scalar_value(top.surface_length) - R * planar_wrap(a1, a2, R, +1).theta) <= tol * R);
  CHECK(wrap(b1, b2, plus_y).action == muscle::WrapAction::NoWrap);
  // −y with both end points on the +y side: the path must go round underneath, the long way, even
  // where the straight line clears the cylinder; for c the arc exceeds π (OpenSim's long wrap).
  CHECK(planar_wrap(c1, c2, R, -1).theta > kPi);
  for (const auto& [p1, p2] : {std::pair(a1, a2), std::pair(b1, b2), std::pair(c1, c2)}) {
    const muscle::SegmentWrap<S> under = wrap(p1, p2, minus_y);
    CHECK(under.action == muscle::WrapAction::Wrapped);
    CHECK(std::abs(scalar_value(under.surface_length) - R * planar_wrap(p1, p2, R, -1).theta) <= tol * R);
    check_tangent<S>(vec<S>(p1.x(), p1.y(), 0), under.r1_W, R, tol);
    check_tangent<S>(vec<S>(p2.x(), p2.y(), 0), under.r2_W, R, tol);
  }
  // +x: P1 on the active side, P2 not, the line clear and its point nearest the axis at x = 0,
  // which counts as the active side (DSIGN(0) = +1): no wrap.
  CHECK(wrap(b1, b2, plus_x).action == muscle::WrapAction::NoWrap);
  // Unconstrained, the clear line does not wrap.
  CHECK(wrap(b1, b2, muscle::WrapQuadrant{}).action == muscle::WrapAction::NoWrap);
}

TEST_CASE("Quadrant names as OpenSim spells them", "[muscle][wrap]") {
  muscle::WrapQuadrant q;
  CHECK((muscle::WrapQuadrant::parse("-x", q) && q.axis == 0 && q.sign == -1));
  CHECK((muscle::WrapQuadrant::parse("+Y", q) && q.axis == 1 && q.sign == 1));
  CHECK((muscle::WrapQuadrant::parse("z", q) && q.axis == 2 && q.sign == 1));
  CHECK((muscle::WrapQuadrant::parse("all", q) && q.sign == 0));
  CHECK((muscle::WrapQuadrant::parse("Unassigned", q) && q.sign == 0));
  CHECK_FALSE(muscle::WrapQuadrant::parse("xy", q));
  CHECK_FALSE(muscle::WrapQuadrant::parse("+w", q));
  CHECK_FALSE(muscle::WrapQuadrant::parse("", q));
}

TEST_CASE("The multi-wrap branch moves the tangent points toward the geodesic", "[muscle][wrap]") {
  // Two or more PathWraps: r1 and r2 are moved until the lines meet the spiral within 0.1°. The
  // result is closer to the geodesic than the single cord (measured: 6.4e-8 against 3.9e-6 relative).
  const double R = 0.03;
  const Eigen::Vector3d P1(0.1, 0.01, 0.03), P2(-0.07, 0.02, -0.02);
  const auto single = muscle::wrap_cylinder<double>(P1, P2, R, 0.2, muscle::WrapQuadrant{}, true);
  const auto adjusted = muscle::wrap_cylinder<double>(P1, P2, R, 0.2, muscle::WrapQuadrant{}, false);
  CHECK(single.adjustments == 0);
  CHECK(adjusted.adjustments > 0);
  const auto total = [&](const muscle::SegmentWrap<double>& w) {
    return (w.r1_W - P1).norm() + w.surface_length + (P2 - w.r2_W).norm();
  };
  const PlanarWrap planar = planar_wrap(P1.head<2>(), P2.head<2>(), R, +1);
  const double geodesic = std::hypot(planar.length(R), 0.05);
  CHECK(total(adjusted) - geodesic < 1e-6 * geodesic);
  CHECK(total(adjusted) - geodesic < (total(single) - geodesic) / 10);
  check_tangent<double>(P1, adjusted.r1_W, R, 1e-12);
  check_tangent<double>(P2, adjusted.r2_W, R, 1e-12);
}
