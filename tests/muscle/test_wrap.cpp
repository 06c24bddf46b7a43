// Muscle wrapping (muscle/wrap_cylinder.hpp, muscle/path_wrapping.hpp, io/osim/wrap_objects.hpp):
// closed forms of a segment over a cylinder, tangency, quadrants, L(q) and g(q) against central
// differences and autodiff through wrap transitions, the reader's layouts and errors
// (docs/muscles.md#wrapping).

#include "support/data_files.hpp"
#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/osim/wrap_objects.hpp>
#include <stance/io/storage.hpp>
#include <stance/muscle/path_wrapping.hpp>
#include <stance/muscle/wrap_sphere.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <tuple>
#include <vector>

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
  const muscle::SegmentWrap<S> w =
      muscle::wrap_cylinder<S>(vec<S>(p1.x(), p1.y(), 0), vec<S>(p2.x(), p2.y(), 0), S(R), S(0.2), muscle::WrapQuadrant{}, true);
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
  const Eigen::Vector2d a1(0.1, 0.01), a2(-0.07, 0.02);    // the line crosses the cylinder near +y
  const Eigen::Vector2d b1(0.1, 0.2), b2(-0.1, 0.2);       // the line clears it on the +y side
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

namespace {

muscle::PathPoint point_on(int body, const Eigen::Vector3d& p) {
  muscle::PathPoint pp;
  pp.body = body;
  pp.p_BoP_B = p;
  return pp;
}

muscle::WrapObject<double> cylinder_on(int body, double radius, double length, const Transform<double>& X_BW,
                                       muscle::WrapQuadrant quadrant = {}) {
  muscle::WrapObject<double> o;
  o.name = "cyl" + std::to_string(body);
  o.body_index = body;
  o.radius = radius;
  o.length = length;
  o.X_BW = X_BW;
  o.quadrant = quadrant;
  return o;
}

muscle::PathWrap wrap_over(int object, int first, int last) {
  muscle::PathWrap pw;
  pw.wrap_object = object;
  pw.wrap_object_name = "cyl";
  pw.first_point = first;
  pw.last_point = last;
  return pw;
}

/// Ground and an arm on a pin about z through the origin.
template <class S> Model<S> pulley_model() {
  ModelBuilder<S> builder("pulley");
  builder.add_body("arm", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>::from_moments(S(1), Vector3<S>::Zero(), S(0.1), S(0.1), S(0.1)));
  return builder.build();
}

/// A two-pin leg: thigh on a hip pin about z at the origin, shank on a knee pin about z 0.4 m below.
template <class S> Model<S> leg_model() {
  ModelBuilder<S> builder("leg");
  builder.add_body("thigh", "ground", Joint<S>::pin("hip", "hip"),
                   MassProperties<S>::from_moments(S(8), Vector3<S>(S(0), S(-0.2), S(0)), S(0.1), S(0.03), S(0.1)));
  builder.add_body("shank", "thigh", Joint<S>::pin("knee", "knee"),
                   MassProperties<S>::from_moments(S(3), Vector3<S>(S(0), S(-0.2), S(0)), S(0.05), S(0.01), S(0.05)),
                   Transform<S>::translation(Vector3<S>(S(0), S(-0.4), S(0))));
  return builder.build();
}

/// L(q) and g(q) (the unit-tension generalized force) of a wrapped path.
template <class S> struct WrappedPath {
  Model<S> model;
  Data<S> data;
  muscle::GeometryPath path;
  std::vector<muscle::WrapObject<double>> objects;
  muscle::PathWorkspace<S> ws;
  muscle::WrapWorkspace<S> wrap_ws;

  WrappedPath(Model<S> m, muscle::GeometryPath p, std::vector<muscle::WrapObject<double>> o)
      : model(std::move(m)), data(model), path(std::move(p)), objects(std::move(o)), ws(model, path), wrap_ws(path) {}

  S length(const VectorX<S>& q) {
    forward_kinematics(model, data, q);
    return muscle::compute_path(model, data, path, objects, q, ws, wrap_ws);
  }
  VectorX<S> force(const VectorX<S>& q) {
    length(q);
    VectorX<S> g = VectorX<S>::Zero(model.nv());
    muscle::add_generalized_force(model, data, ws, S(1), g);
    return g;
  }
};

}  // namespace

TEMPLATE_LIST_TEST_CASE("A path over a pulley: L and the moment arm in closed form on and off the cylinder", "[muscle][wrap]",
                        stance::testing::Scalars) {
  using S = TestType;
  // P1 on ground at (b, 0, 0), P2 on the arm at (b, 0, 0), a cylinder of radius R about the pin
  // axis on ground. The chord passes b cos(θ/2) from the axis; it wraps for θ > θ0 = 2 acos(R/b),
  // and then L = 2 √(b² − R²) + R (θ − θ0) and the moment arm is −R; before, L = 2 b sin(θ/2) and
  // the moment arm −b cos(θ/2). Both are continuous at θ0 (the wrap starts tangentially).
  const double b = 0.1, R = 0.03, tol = std::is_same_v<S, float> ? 2e-6 : 1e-12;
  muscle::GeometryPath path;
  path.points = {point_on(0, Eigen::Vector3d(b, 0, 0)), point_on(1, Eigen::Vector3d(b, 0, 0))};
  path.wraps = {wrap_over(0, 0, 1)};
  WrappedPath<S> p(pulley_model<S>(), path, {cylinder_on(0, R, 0.2, Transform<double>())});
  const double theta0 = 2 * std::acos(R / b);
  for (const double theta : {0.5, 2.0, theta0 - 1e-3, theta0 + 1e-3, 2.8, 3.1}) {
    VectorX<S> q(1);
    q(0) = S(theta);
    const bool wraps = theta > theta0;
    const double L = wraps ? 2 * std::sqrt(b * b - R * R) + R * (theta - theta0) : 2 * b * std::sin(theta / 2);
    const double r = wraps ? -R : -b * std::cos(theta / 2);
    INFO("theta " << theta);
    CHECK(std::abs(scalar_value(p.length(q)) - L) <= tol);
    CHECK(p.ws.num_active == (wraps ? 4 : 2));
    CHECK(p.wrap_ws.chosen[0].action == (wraps ? muscle::WrapAction::MandatoryWrap : muscle::WrapAction::NoWrap));
    CHECK(std::abs(scalar_value(p.force(q)(0)) - r) <= tol);
  }
}

namespace {

/// The pulley with its end points at heights z1 (ground) and z2 (arm) along the axis.
WrappedPath<double> offset_pulley(double z1, double z2, double length = 0.2) {
  muscle::GeometryPath path;
  path.points = {point_on(0, Eigen::Vector3d(0.1, 0, z1)), point_on(1, Eigen::Vector3d(0.1, 0, z2))};
  path.wraps = {wrap_over(0, 0, 1)};
  return WrappedPath<double>(pulley_model<double>(), path, {cylinder_on(0, 0.03, length, Transform<double>())});
}

/// The largest |L(θ + h) − L(θ − h)| / (2h) and |−(L(θ + h) − L(θ − h)) / (2h) − g(θ)| over θ in
/// [from, to) by `step`.
struct Sweep {
  double slope = 0, fd_error = 0;
};
Sweep sweep(WrappedPath<double>& p, double from, double to, double step, double h) {
  Sweep out;
  for (double theta = from; theta < to; theta += step) {
    Eigen::VectorXd q(1), qp(1), qm(1);
    q << theta;
    qp << theta + h;
    qm << theta - h;
    const double Lp = p.length(qp), Lm = p.length(qm);
    const double g = p.force(q)(0);
    out.slope = std::max(out.slope, std::abs(Lp - Lm) / (2 * h));
    out.fd_error = std::max(out.fd_error, std::abs(-(Lp - Lm) / (2 * h) - g));
  }
  return out;
}

}  // namespace

TEST_CASE("L(q) and g(q) against central differences through the wrap's start", "[muscle][wrap]") {
  // The pulley with axial offsets (z1 = −0.01, z2 = 0.02 m) swept through the wrap's start θ0 with
  // h = 1e-6: L is continuous there (the wrap starts tangentially, r1 and r2 slide to the same
  // height) and ∂L/∂θ stays below b = 0.1 m/rad; a jump of 1 mm would show as a slope of 500.
  const double theta0 = 2 * std::acos(0.3), h = 1e-6;
  WrappedPath<double> p = offset_pulley(-0.01, 0.02);
  const Sweep s = sweep(p, theta0 - 0.02, theta0 + 0.02, 0.0007, h);
  CHECK(s.slope < 0.1);
  // g, the point-pair force at the tangent points, equals −∂L/∂q: central differences with h = 1e-6
  // carry O(h²) truncation and about ε L / h = 2e-11 of rounding (measured worst 8.1e-11).
  CHECK(s.fd_error < 1e-9);
  CHECK(p.wrap_ws.chosen[0].action == muscle::WrapAction::MandatoryWrap);
}

TEST_CASE("Where OpenSim's wrapped length is not continuous", "[muscle][wrap]") {
  const double theta0 = 2 * std::acos(0.3), h = 1e-6;
  // 1. OpenSim tests a slide of r2 by projecting on the line through r2's axis foot along the vector
  //    to r1's foot *from the frame's origin*; with P1 exactly at z = 0 of the cylinder frame that
  //    vector is zero and r2 never slides: at the wrap's start r1 and r2 are 1 cm apart along the
  //    axis and L jumps by that much.
  {
    WrappedPath<double> p = offset_pulley(0.0, 0.02);
    Eigen::VectorXd before(1), after(1);
    before << theta0 - h;
    after << theta0 + h;
    const double jump = p.length(after) - p.length(before);
    CHECK((jump > 9e-3 && jump < 1e-2));  // measured 9.48e-3 m
  }
  // 2. The end caps: a wrap whose r1 and r2 are both beyond ±ℓ/2 is dropped, and the path becomes
  //    the straight line through the (infinite) cylinder at once.
  {
    WrappedPath<double> p = offset_pulley(0.15, 0.15, 0.2);
    Eigen::VectorXd q(1);
    q << 3.0;
    const double L = p.length(q);
    CHECK(p.wrap_ws.chosen[0].action == muscle::WrapAction::NoWrap);
    CHECK(std::abs(L - 2 * 0.1 * std::sin(1.5)) < 1e-12);
  }
}

namespace {

/// The leg with a cylinder at the knee, on the thigh, its axis tilted from the knee's (body-fixed
/// X-Y-Z 0.1, 0.15, 0 rad), and a three-point path from ground over the front of the knee to the
/// shank: it wraps when the knee flexes (knee < about −0.3 rad).
WrappedPath<double> knee_path(int num_wraps = 1) {
  muscle::GeometryPath path;
  path.points = {point_on(0, Eigen::Vector3d(0.03, 0.1, 0.01)), point_on(1, Eigen::Vector3d(0.04, -0.2, 0.005)),
                 point_on(2, Eigen::Vector3d(0.035, -0.1, -0.01))};
  std::vector<muscle::WrapObject<double>> objects{cylinder_on(
      1, 0.025, 0.1,
      Transform<double>(body_fixed_xyz_rotation<double>(Eigen::Vector3d(0.1, 0.15, 0)), Eigen::Vector3d(0, -0.4, 0)))};
  path.wraps = {wrap_over(0, 0, 2)};
  if (num_wraps == 2) {
    // A second cylinder on the shank, below the knee, that the last segment wraps over too.
    objects.push_back(cylinder_on(2, 0.02, 0.1, Transform<double>(Matrix3<double>::Identity(), Eigen::Vector3d(0.01, -0.06, 0))));
    path.wraps.push_back(wrap_over(1, 0, 2));
  }
  return WrappedPath<double>(leg_model<double>(), path, objects);
}

}  // namespace

TEST_CASE("g(q) against −∂L/∂q by autodiff and central differences on a two-joint path", "[muscle][wrap]") {
  WrappedPath<double> p = knee_path();
  WrappedPath<AutoDiff1> ad(leg_model<AutoDiff1>(), p.path, p.objects);
  double worst_ad_fd = 0, worst_straight = 0, worst_wrapped = 0;
  int wrapped = 0;
  for (const double hip : {-0.3, 0.2, 0.6})
    for (const double knee : {-1.6, -1.1, -0.7, -0.5, -0.4, 0.0}) {
      Eigen::VectorXd q(2);
      q << hip, knee;
      const Eigen::VectorXd g = p.force(q);
      const bool wraps = p.wrap_ws.chosen[0].wraps();
      wrapped += wraps ? 1 : 0;
      for (int k = 0; k < 2; ++k) {
        const double dL = ad.length(seeded(q, Eigen::VectorXd::Unit(2, k))).derivatives()(0);
        const double h = 1e-6;
        const Eigen::VectorXd e = h * Eigen::VectorXd::Unit(2, k);
        const double fd = (p.length(q + e) - p.length(q - e)) / (2 * h);
        worst_ad_fd = std::max(worst_ad_fd, std::abs(dL - fd));
        (wraps ? worst_wrapped : worst_straight) = std::max(wraps ? worst_wrapped : worst_straight, std::abs(g(k) + dL));
      }
    }
  CHECK(wrapped >= 6);
  // Autodiff differentiates the wrap OpenSim computes: it matches central differences (h = 1e-6:
  // truncation O(h²), rounding ε L / h ≈ 1e-10; measured 1.1e-10).
  CHECK(worst_ad_fd < 1e-9);
  // Without a wrap g = −∂L/∂q to rounding.
  CHECK(worst_straight < 1e-12);
  // Over the tilted cylinder they differ: OpenSim's tangent points (the apex-plane slide) are not
  // the geodesic's, so L is not stationary in them (∂L/∂z_r1 ≈ 1e-4 in the helix case above) and
  // −∂L/∂q carries their motion, which the point-pair force (OpenSim's, and stance's) does not.
  // Measured 3.8e-6 m against knee moment arms of 0.025 m.
  CHECK(worst_wrapped < 1e-5);
}

TEST_CASE("g equals −∂L/∂q by autodiff where the single cord is the geodesic", "[muscle][wrap]") {
  // The pulley with both end points at one height: the wrap is planar, OpenSim's tangent points are
  // the geodesic's, and the point-pair force is −∂L/∂q to rounding (double and autodiff). With
  // the heights apart (a helix) the single cord is not the geodesic and the two differ a little
  // (measured up to 2.9e-7 m against a moment arm of 0.03 m).
  for (const auto& [z1, z2, tol] : {std::tuple(0.01, 0.01, 1e-12), std::tuple(-0.01, 0.02, 1e-6)}) {
    WrappedPath<double> p = offset_pulley(z1, z2);
    WrappedPath<AutoDiff1> ad(pulley_model<AutoDiff1>(), p.path, p.objects);
    // Wrapped for θ0 < θ < 2π − θ0, θ0 = 2 acos(R/b) = 2.53; past π over the other side.
    for (const double theta : {2.6, 2.9, 3.1, 3.3, 3.6}) {
      Eigen::VectorXd q(1);
      q << theta;
      const double g = p.force(q)(0);
      REQUIRE(p.wrap_ws.chosen[0].wraps());
      const double dL = ad.length(seeded(q, Eigen::VectorXd::Ones(1))).derivatives()(0);
      INFO("z1 " << z1 << " z2 " << z2 << " theta " << theta);
      CHECK(std::abs(g + dL) < tol);
      if (z1 == z2) CHECK(std::abs(g - (theta < kPi ? -0.03 : 0.03)) < 1e-12);  // the pulley's moment arm, ∓R
    }
  }
}

TEST_CASE("Rajagopal's 42 wrapping muscles against OpenSim's MuscleAnalysis moment arms", "[muscle][wrap][opensim]") {
  // The bundled MuscleAnalysis files come from OpenSim 4.0-beta (2018), whose cylinder wrap always
  // adjusted the tangent points (0.1°) and took θ unsigned; stance follows 4.5 (the single cord for
  // a path with one PathWrap) and offers 4.0's (docs/muscles.md#against-opensim). The moment arm is
  // OpenSim's: c_kᵀ g with the coupling vector of the patella couplers.
  const std::string dir = stance::testing::data_path("running_rajagopal2016_subject01/");
  const io::OsimModel file = io::read_osim(dir + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = file.model;
  Data<double> data(model);
  std::vector<const io::OsimMuscle*> wrapping;
  for (const io::OsimMuscle& m : file.muscles)
    if (!m.path.wraps.empty()) wrapping.push_back(&m);
  REQUIRE(wrapping.size() == 42);
  const std::vector<muscle::CouplerIndices> couplers = muscle::resolve_couplers(model, file.couplers);
  const io::Table states = io::read_storage(dir + "cmc_states.sto");
  std::vector<Eigen::Index> q_column(static_cast<std::size_t>(model.nq()), -1);
  for (std::size_t k = 0; k < states.labels.size(); ++k) {
    const std::string& label = states.labels[k];
    const std::size_t end = label.rfind("/value");
    if (end == std::string::npos || end + 6 != label.size()) continue;
    const std::size_t begin = label.rfind('/', end - 1);
    const std::string name = label.substr(begin + 1, end - begin - 1);
    if (model.has_coordinate(name))
      q_column[static_cast<std::size_t>(model.coordinate_index(name))] = static_cast<Eigen::Index>(k);
  }
  for (int i = 0; i < model.nq(); ++i) REQUIRE(q_column[static_cast<std::size_t>(i)] >= 0);
  const char* coordinates[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
  std::vector<io::Table> tables;
  for (const char* c : coordinates) tables.push_back(io::read_storage(dir + "cmc_MuscleAnalysis_MomentArm_" + c + ".sto"));
  struct Worst {
    double diff = 0, reference = 0, time = 0;
    std::string coordinate;
  };
  // [0]: OpenSim 4.5's algorithm (stance's default); [1]: 4.0's, which made the files.
  std::vector<Worst> worst[2] = {std::vector<Worst>(wrapping.size()), std::vector<Worst>(wrapping.size())};
  std::vector<muscle::PathWorkspace<double>> ws;
  std::vector<muscle::WrapWorkspace<double>> wrap_ws;
  for (const io::OsimMuscle* m : wrapping) {
    ws.emplace_back(model, m->path);
    wrap_ws.emplace_back(m->path);
  }
  Eigen::VectorXd q(model.nq()), g(model.nv()), c_work(model.nq());
  int compared = 0;
  for (const io::Table& t : tables) REQUIRE(t.time == states.time);
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(states.time.size()); ++r) {
    for (int i = 0; i < model.nq(); ++i) q(i) = states.values(r, q_column[static_cast<std::size_t>(i)]);
    forward_kinematics(model, data, q);
    for (std::size_t m = 0; m < wrapping.size(); ++m)
      for (int v = 0; v < 2; ++v) {
        muscle::compute_path(model, data, wrapping[m]->path, file.wrap_objects, q, ws[m], wrap_ws[m],
                             v == 0 ? muscle::CylinderAlgorithm::OpenSim45 : muscle::CylinderAlgorithm::OpenSim40);
        g.setZero();
        muscle::add_generalized_force(model, data, ws[m], 1.0, g);
        for (int c = 0; c < 3; ++c) {
          const io::Table& t = tables[static_cast<std::size_t>(c)];
          const double reference = t.values(r, t.column(wrapping[m]->name));
          const double arm = muscle::moment_arm(couplers, q, g, model.coordinate_index(coordinates[c]), c_work);
          const double d = std::abs(arm - reference);
          Worst& w = worst[v][m];
          if (d > w.diff) w = Worst{d, reference, states.time[static_cast<std::size_t>(r)], coordinates[c]};
          compared += v == 0;
        }
      }
  }
  double overall[2] = {0, 0};
  std::cout << "wrapping moment arms vs OpenSim 4.0-beta MuscleAnalysis, Rajagopal, " << states.time.size()
            << " rows; worst |stance - OpenSim| per muscle (m), with 4.5's algorithm | with 4.0's:\n";
  for (std::size_t m = 0; m < wrapping.size(); ++m) {
    const Worst& a = worst[0][m];
    const Worst& b = worst[1][m];
    if (a.diff > 0 || b.diff > 0)
      std::cout << "  " << wrapping[m]->name << " (" << wrapping[m]->path.wraps.size() << " wrap(s)) " << a.diff << " ("
                << a.coordinate << ", OpenSim " << a.reference << ", t " << a.time << ") | " << b.diff << " (" << b.coordinate
                << ", t " << b.time << ")\n";
    for (int v = 0; v < 2; ++v) overall[v] = std::max(overall[v], worst[v][m].diff);
  }
  CHECK(compared == 3 * 42 * static_cast<int>(states.time.size()));
  // 4.5's algorithm against the 2018 files: the single cord instead of adjusted tangent points,
  // measured worst 4.1e-4 m (addmagIsch_r, hip).
  CHECK(overall[0] < 5e-4);
  // 4.0's algorithm: every one-wrap muscle to the files' rounding (8 decimals, 5e-9 m; measured
  // 5.2e-9 m). The two-wrap gastrocnemii keep an unexplained residual (measured 8.9e-6 and
  // 1.1e-4 m, docs/muscles.md#against-opensim).
  for (std::size_t m = 0; m < wrapping.size(); ++m) {
    INFO(wrapping[m]->name);
    CHECK(worst[1][m].diff < (wrapping[m]->path.wraps.size() == 1 ? 1e-8 : 2e-4));
  }
}

namespace {

/// A 4.x model text: ground, a thigh on a pin, a muscle from ground to the thigh whose PathWrapSet is
/// `wraps`; `ground_objects` and `thigh_objects` go into the WrapObjectSets.
std::string v4_wrap_model(const std::string& ground_objects, const std::string& thigh_objects, const std::string& wraps) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
<Model name="m">
<Ground name="ground"><WrapObjectSet><objects>)" +
         ground_objects + R"(</objects></WrapObjectSet></Ground>
<BodySet><objects>
<Body name="thigh"><mass>3</mass><mass_center>0 -0.2 0</mass_center><inertia>0.05 0.01 0.05 0 0 0</inertia>
<WrapObjectSet><objects>)" +
         thigh_objects + R"(</objects></WrapObjectSet></Body>
</objects></BodySet>
<JointSet><objects>
<PinJoint name="hip"><socket_parent_frame>ground_offset</socket_parent_frame><socket_child_frame>thigh_offset</socket_child_frame>
<coordinates><Coordinate name="hip_flexion"><range>-2 2</range></Coordinate></coordinates>
<frames><PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent></PhysicalOffsetFrame>
<PhysicalOffsetFrame name="thigh_offset"><socket_parent>/bodyset/thigh</socket_parent></PhysicalOffsetFrame></frames>
</PinJoint>
</objects></JointSet>
<ForceSet><objects>
<Thelen2003Muscle name="vas"><GeometryPath name="path"><PathPointSet><objects>
<PathPoint name="P1"><socket_parent_frame>/ground</socket_parent_frame><location>0.1 0 0</location></PathPoint>
<PathPoint name="P2"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>0.1 -0.3 0</location></PathPoint>
</objects></PathPointSet><PathWrapSet><objects>)" +
         wraps + R"(</objects></PathWrapSet></GeometryPath></Thelen2003Muscle>
</objects></ForceSet>
</Model>
</OpenSimDocument>
)";
}

const std::string kCylinder =
    "<WrapCylinder name=\"knee_cyl\"><xyz_body_rotation>0.1 0.2 0.3</xyz_body_rotation><translation>0 -0.4 0.01"
    "</translation><quadrant>-y</quadrant><active>false</active><radius>0.04</radius><length>0.12</length></WrapCylinder>";

std::string path_wrap(const std::string& object) {
  return "<PathWrap name=\"w\"><wrap_object>" + object + "</wrap_object><method>hybrid</method><range>-1 -1</range></PathWrap>";
}

/// The message of the FileError `read` throws, which must name `file` and `line`; "" if none is thrown.
template <class F> std::string file_error(F read, const std::string& file, int line) {
  try {
    read();
  } catch (const io::FileError& e) {
    CHECK(e.where().file == file);
    CHECK(e.where().line == line);
    return e.what();
  }
  FAIL("no FileError");
  return "";
}

}  // namespace

TEST_CASE("osim wrap objects: the 4.x and 4.0-beta layouts, ground's too, every property", "[muscle][wrap][io]") {
  const std::string text =
      v4_wrap_model("<WrapSphere name=\"ball\"><radius>0.03</radius></WrapSphere><WrapCylinderObst name=\"obst\"/>", kCylinder,
                    path_wrap("knee_cyl"));
  const io::OsimModel m = io::read_osim_text(text, "wrap.osim");
  REQUIRE(m.wrap_objects.size() == 2);
  const muscle::WrapObject<double>& ball = m.wrap_objects[0];
  CHECK(ball.name == "ball");
  CHECK(ball.kind == muscle::WrapKind::Sphere);
  CHECK(ball.body_index == 0);
  CHECK(ball.radius == 0.03);
  CHECK(ball.active);
  CHECK(!ball.quadrant.constrained());
  const muscle::WrapObject<double>& c = m.wrap_objects[1];
  CHECK(c.kind == muscle::WrapKind::Cylinder);
  CHECK(c.body_index == m.model.body_index("thigh"));
  CHECK(c.line == stance::testing::line_of(text, "<WrapCylinder name=\"knee_cyl\""));
  CHECK(c.radius == 0.04);
  CHECK(c.length == 0.12);
  CHECK(!c.active);
  CHECK((c.quadrant.axis == 1 && c.quadrant.sign == -1));
  CHECK((c.X_BW.p - Eigen::Vector3d(0, -0.4, 0.01)).norm() == 0.0);
  // Body-fixed X-Y-Z: R = Rx(0.1) Ry(0.2) Rz(0.3).
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  CHECK((c.X_BW.R - R).norm() < 1e-15);
  REQUIRE(m.muscles.size() == 1);
  CHECK(m.muscles[0].path.wraps[0].wrap_object == 1);
  // The unknown kind is listed as skipped, with its set; the shapes are not.
  int obst = 0, shapes = 0;
  for (const io::SkippedElement& s : m.report.skipped) {
    obst += s.kind == "WrapCylinderObst" && s.where == "Ground/WrapObjectSet";
    shapes += s.kind == "WrapSphere" || s.kind == "WrapCylinder";
  }
  CHECK(obst == 1);
  CHECK(shapes == 0);
  // Defaults: a cylinder with nothing but a name is active, unconstrained, 1 m by 1 m, at the origin.
  const io::OsimModel d = io::read_osim_text(v4_wrap_model("", "<WrapCylinder name=\"plain\"/>", ""), "d.osim");
  REQUIRE(d.wrap_objects.size() == 1);
  CHECK((d.wrap_objects[0].active && d.wrap_objects[0].radius == 1.0 && d.wrap_objects[0].length == 1.0));
  CHECK(d.wrap_objects[0].X_BW.is_identity());
}

TEST_CASE("osim wrap objects: the bundled 3.x and 4.0-beta Rajagopal files", "[muscle][wrap][io]") {
  // The 3.x file (Version 30000) keeps them in each nested <Body>, ground one of them; the 4.0-beta
  // file (30516) in each <Body> and in <Ground>. Both have 40 cylinders, the same ones.
  const io::OsimWrapObjects a =
      io::read_wrap_objects(stance::testing::data_path("running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim"));
  const io::OsimWrapObjects b =
      io::read_wrap_objects(stance::testing::data_path("osim_format_samples/v30000_rajagopal/subject01_RRA_Adjusted.osim"));
  REQUIRE(a.objects.size() == 40);
  REQUIRE(b.objects.size() == 40);
  CHECK(a.skipped.empty());
  int quadrants = 0;
  for (const muscle::WrapObject<double>& o : a.objects) {
    CHECK(o.kind == muscle::WrapKind::Cylinder);
    const int j = b.index_of(o.name);
    REQUIRE(j >= 0);
    CHECK(b.objects[static_cast<std::size_t>(j)].body == o.body);
    quadrants += o.quadrant.constrained();
  }
  CHECK(a.objects[static_cast<std::size_t>(a.index_of("Gmax1_at_pelvis_r"))].quadrant.axis == 0);
  CHECK(a.objects[static_cast<std::size_t>(a.index_of("Gmax1_at_pelvis_r"))].quadrant.sign == -1);
  CHECK(quadrants > 0);
}

TEST_CASE("osim wrap objects: bad input is a FileError at the element", "[muscle][wrap][io]") {
  const auto read = [](const std::string& text) { return [text] { io::read_osim_text(text, "bad.osim"); }; };
  struct Case {
    std::string what, text, needle, message;
  };
  const std::vector<Case> cases = {
      {"zero radius", v4_wrap_model("", "<WrapCylinder name=\"c\"><radius>0</radius></WrapCylinder>", ""), "<radius>0",
       "WrapCylinder 'c' on body 'thigh': <radius> is 0, must be positive"},
      {"negative length", v4_wrap_model("", "<WrapCylinder name=\"c\"><length>-0.1</length></WrapCylinder>", ""), "<length>-0.1",
       "<length> is -0.1, must be positive"},
      {"bad quadrant", v4_wrap_model("", "<WrapCylinder name=\"c\"><quadrant>+q</quadrant></WrapCylinder>", ""), "<quadrant>+q",
       "<quadrant> is '+q'"},
      {"duplicate", v4_wrap_model("<WrapCylinder name=\"c\"/>", "<WrapCylinder name=\"c\"/>", ""),
       "<WrapCylinder name=\"c\"/></objects></WrapObjectSet></Body>", "duplicate wrap object name 'c'"},
      {"unknown object", v4_wrap_model("", kCylinder, path_wrap("nothing")), "<PathWrap name=\"w\">",
       "muscle 'vas': PathWrap names wrap object 'nothing', which no body of the model has"},
      {"unsupported kind used", v4_wrap_model("<WrapCylinderObst name=\"obst\"/>", "", path_wrap("obst")), "<WrapCylinderObst",
       "muscle 'vas' wraps over WrapCylinderObst 'obst'"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string message = file_error(read(c.text), "bad.osim", stance::testing::line_of(c.text, c.needle));
    CHECK(stance::testing::contains(message, c.message));
  }
}

namespace {

/// A path of fixed points on ground over cylinders on ground (no joint moves; selection only).
WrappedPath<double> ground_path(const std::vector<Eigen::Vector3d>& points, std::vector<muscle::WrapObject<double>> objects,
                                std::vector<muscle::PathWrap> wraps) {
  muscle::GeometryPath path;
  for (const Eigen::Vector3d& p : points) path.points.push_back(point_on(0, p));
  path.wraps = std::move(wraps);
  return WrappedPath<double>(pulley_model<double>(), path, std::move(objects));
}

/// |P1 r1| + arc + |r2 P2| − |P1 P2| of wrapping P1P2 over a cylinder at the origin (OpenSim's
/// calcPathLengthChange), or infinity if it does not wrap.
double length_change(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const muscle::WrapObject<double>& o,
                     muscle::WrapAction* action = nullptr) {
  const muscle::SegmentWrap<double> w = muscle::wrap_cylinder<double>(p1, p2, o.radius, o.length, o.quadrant, true);
  if (action) *action = w.action;
  if (!w.wraps()) return std::numeric_limits<double>::infinity();
  return (w.r1_W - p1).norm() + w.surface_length + (p2 - w.r2_W).norm() - (p2 - p1).norm();
}

}  // namespace

TEST_CASE("A path wraps the segment that lengthens it least, unless one must wrap", "[muscle][wrap]") {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  SECTION("every segment may wrap (quadrant −y, all points above): the least increase wins") {
    const muscle::WrapObject<double> o = cylinder_on(0, 0.03, 0.2, Transform<double>(), muscle::WrapQuadrant{1, -1});
    const std::vector<Eigen::Vector3d> pts = {Eigen::Vector3d(0.15, 0.2, 0), Eigen::Vector3d(0.02, 0.25, 0),
                                              Eigen::Vector3d(-0.05, 0.04, 0), Eigen::Vector3d(-0.2, 0.3, 0)};
    double change[3];
    for (int j = 0; j < 3; ++j) {
      muscle::WrapAction a;
      change[j] = length_change(pts[static_cast<std::size_t>(j)], pts[static_cast<std::size_t>(j + 1)], o, &a);
      CHECK(a == muscle::WrapAction::Wrapped);
    }
    const int best = static_cast<int>(std::min_element(change, change + 3) - change);
    REQUIRE(best != 0);  // so that "the first wrapped segment wins" would fail
    WrappedPath<double> p = ground_path(pts, {o}, {wrap_over(0, 0, 3)});
    const double L = p.length(q);
    CHECK(p.wrap_ws.segment[0] == best);
    double straight = 0;
    for (int j = 0; j < 3; ++j) straight += (pts[static_cast<std::size_t>(j + 1)] - pts[static_cast<std::size_t>(j)]).norm();
    CHECK(std::abs(L - (straight + change[best])) < 1e-12);
    // The range (1-based 1..2, here 0-based 0..1) leaves only the first segment.
    WrappedPath<double> first_only = ground_path(pts, {o}, {wrap_over(0, 0, 1)});
    first_only.length(q);
    CHECK(first_only.wrap_ws.segment[0] == 0);
  }
  SECTION("two segments through the cylinder: the first is mandatory even if the other lengthens less") {
    const muscle::WrapObject<double> o = cylinder_on(0, 0.03, 0.2, Transform<double>());
    const std::vector<Eigen::Vector3d> pts = {Eigen::Vector3d(0.1, 0.0, 0), Eigen::Vector3d(-0.1, 0.0, 0.01),
                                              Eigen::Vector3d(0.1, -0.025, 0)};
    muscle::WrapAction a0, a1;
    const double c0 = length_change(pts[0], pts[1], o, &a0), c1 = length_change(pts[1], pts[2], o, &a1);
    REQUIRE(a0 == muscle::WrapAction::MandatoryWrap);
    REQUIRE(a1 == muscle::WrapAction::MandatoryWrap);
    REQUIRE(c1 < c0);
    WrappedPath<double> p = ground_path(pts, {o}, {wrap_over(0, 0, 2)});
    p.length(q);
    CHECK(p.wrap_ws.segment[0] == 0);
    CHECK(p.wrap_ws.chosen[0].action == muscle::WrapAction::MandatoryWrap);
  }
  SECTION("an inactive object wraps nothing") {
    muscle::WrapObject<double> o = cylinder_on(0, 0.03, 0.2, Transform<double>());
    o.active = false;
    WrappedPath<double> p = ground_path({Eigen::Vector3d(0.1, 0.0, 0), Eigen::Vector3d(-0.1, 0.0, 0)}, {o}, {wrap_over(0, 0, 1)});
    CHECK(std::abs(p.length(q) - 0.2) < 1e-15);
    CHECK(p.ws.num_active == 2);
  }
}

TEST_CASE("Two PathWraps: passes until the length settles, and the swap rule", "[muscle][wrap]") {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  SECTION("a path over two cylinders side by side wraps both, in passes of the tangent-adjusted branch") {
    const muscle::WrapObject<double> a = cylinder_on(0, 0.03, 0.2, Transform<double>::translation(Eigen::Vector3d(0.05, 0, 0)));
    const muscle::WrapObject<double> b = cylinder_on(0, 0.03, 0.2, Transform<double>::translation(Eigen::Vector3d(-0.05, 0, 0)));
    WrappedPath<double> p = ground_path({Eigen::Vector3d(0.2, 0.0, 0.01), Eigen::Vector3d(-0.2, 0.0, -0.01)}, {a, b},
                                        {wrap_over(0, 0, 1), wrap_over(1, 0, 1)});
    const double L = p.length(q);
    REQUIRE(p.ws.num_active == 6);
    CHECK(p.wrap_ws.chosen[0].wraps());
    CHECK(p.wrap_ws.chosen[1].wraps());
    CHECK(p.wrap_ws.passes >= 2);
    CHECK(p.wrap_ws.passes <= 8);
    // Nearly planar (1 cm in z over 0.4 m): close to the planar closed form over both tops, d = 0.15
    // from each end point to its cylinder's axis: two tangents √(d² − R²), two arcs R θ from the
    // tangent point to the top, θ = π/2 − acos(R/d), and the common tangent of the tops, 0.1 m.
    const double d = 0.15, R = 0.03;
    const double theta = kPi / 2 - std::acos(R / d);
    const double planar = 2 * std::sqrt(d * d - R * R) + 2 * R * theta + 0.1;
    CHECK(std::abs(L - planar) < 5e-4);
  }
  SECTION("first wrap noWrap and second insideRadius on the first pass: the order is swapped") {
    // B contains the path's second point (within its radius of its axis): insideRadius on the only
    // segment; A is clear of the segment: noWrap.
    const muscle::WrapObject<double> a = cylinder_on(0, 0.01, 0.2, Transform<double>::translation(Eigen::Vector3d(0, 0.5, 0)));
    const muscle::WrapObject<double> b = cylinder_on(0, 0.05, 0.2, Transform<double>::translation(Eigen::Vector3d(-0.1, 0, 0)));
    WrappedPath<double> p = ground_path({Eigen::Vector3d(0.2, 0.0, 0), Eigen::Vector3d(-0.1, 0.02, 0)}, {a, b},
                                        {wrap_over(0, 0, 1), wrap_over(1, 0, 1)});
    p.length(q);
    CHECK(p.wrap_ws.order[0] == 1);
    CHECK(p.wrap_ws.order[1] == 0);
    // Swapped, the first applied (B) is insideRadius and the second (A) noWrap: no second swap.
    CHECK(p.wrap_ws.result[0] == muscle::WrapAction::InsideRadius);
    CHECK(p.wrap_ws.result[1] == muscle::WrapAction::NoWrap);
  }
}

TEST_CASE("A long wrap walked backwards: OpenSim 4.5's signed angle, reproduced", "[muscle][wrap]") {
  // Quadrant −y forces P1 → P2 round underneath, an arc of 3.544 rad (> π: OpenSim's long wrap).
  // OpenSim 4.5 takes θ = 2π − θs with θs the *signed* angle from r1 to r2; walked the other way θs
  // is negative and θ becomes 2π + |θs| = 9.022 rad. OpenSim 4.0 (unsigned θ) gives 3.544 both ways.
  // stance follows 4.5 by default, this included (docs/muscles.md#wrapping).
  const double R = 0.03;
  const Eigen::Vector3d a(0.02, 0.04, 0), b(-0.025, 0.04, 0);
  const muscle::WrapQuadrant minus_y{1, -1};
  const double expected = planar_wrap(a.head<2>(), b.head<2>(), R, -1).theta;
  const auto theta = [&](const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, muscle::CylinderAlgorithm alg) {
    return muscle::wrap_cylinder<double>(p1, p2, R, 0.2, minus_y, true, alg).surface_length / R;
  };
  CHECK(std::abs(theta(a, b, muscle::CylinderAlgorithm::OpenSim45) - expected) < 1e-12);
  CHECK(std::abs(theta(b, a, muscle::CylinderAlgorithm::OpenSim45) - (4 * kPi - expected)) < 1e-12);
  CHECK(std::abs(theta(a, b, muscle::CylinderAlgorithm::OpenSim40) - expected) < 1e-12);
  CHECK(std::abs(theta(b, a, muscle::CylinderAlgorithm::OpenSim40) - expected) < 1e-12);
}

TEMPLATE_LIST_TEST_CASE("A segment through a sphere: two tangents and the great-circle arc", "[muscle][wrap]",
                        stance::testing::Scalars) {
  using S = TestType;
  const double R = 0.03, tol = wrap_tolerance<S>();
  const Eigen::Vector2d a1(0.1, 0.01), a2(-0.07, 0.02);
  // In the plane z = 0 through the centre the wrap is the cylinder's planar one; turned by any
  // rotation about the centre it has the same length and stays tangent.
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  for (const Eigen::Matrix3d& Q : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), turn}) {
    const Eigen::Vector3d q1 = Q * Eigen::Vector3d(a1.x(), a1.y(), 0), q2 = Q * Eigen::Vector3d(a2.x(), a2.y(), 0);
    const Vector3<S> P1 = vec<S>(q1.x(), q1.y(), q1.z()), P2 = vec<S>(q2.x(), q2.y(), q2.z());
    const muscle::SegmentWrap<S> w = muscle::wrap_sphere<S>(P1, P2, S(R), muscle::WrapQuadrant{});
    REQUIRE(w.action == muscle::WrapAction::Wrapped);  // OpenSim's sphere calls a piercing segment "wrapped"
    const PlanarWrap expected = planar_wrap(a1, a2, R, +1);
    CHECK(std::abs(scalar_value(w.surface_length) - R * expected.theta) <= tol * R);
    const double total = scalar_value((w.r1_W - P1).norm() + w.surface_length + (P2 - w.r2_W).norm());
    CHECK(std::abs(total - expected.length(R)) <= tol * expected.length(R));
    for (const auto& [p, r] : {std::pair(P1, w.r1_W), std::pair(P2, w.r2_W)}) {
      CHECK(std::abs(scalar_value(r.norm()) - R) <= tol * R);
      CHECK(std::abs(scalar_value(r.dot(p - r))) <= tol * R * scalar_value((p - r).norm()));
    }
  }
  // A segment that passes beside the sphere, one that stops short of it, and an end point inside.
  const muscle::WrapQuadrant all;
  CHECK(muscle::wrap_sphere<S>(vec<S>(0.1, 0.05, 0), vec<S>(-0.1, 0.05, 0), S(R), all).action == muscle::WrapAction::NoWrap);
  CHECK(muscle::wrap_sphere<S>(vec<S>(0.2, 0.01, 0), vec<S>(0.1, 0.01, 0), S(R), all).action == muscle::WrapAction::NoWrap);
  CHECK(muscle::wrap_sphere<S>(vec<S>(0.01, 0.0, 0.0), vec<S>(-0.1, 0.01, 0), S(R), all).action ==
        muscle::WrapAction::InsideRadius);
  // Quadrant −y with both end points above: round underneath (the clockwise closed form).
  const muscle::SegmentWrap<S> under =
      muscle::wrap_sphere<S>(vec<S>(a1.x(), a1.y(), 0), vec<S>(a2.x(), a2.y(), 0), S(R), muscle::WrapQuadrant{1, -1});
  CHECK(under.action == muscle::WrapAction::Wrapped);
  CHECK(std::abs(scalar_value(under.surface_length) - R * planar_wrap(a1, a2, R, -1).theta) <= tol * R);
}

TEST_CASE("A path over a sphere on a pulley: L, and g against autodiff", "[muscle][wrap]") {
  // The pulley of the cylinder tests with a sphere instead: in the plane of the motion the sphere
  // acts as the cylinder (L and the moment arm −R once wrapped); out of that plane the point-pair g
  // equals −∂L/∂q (the sphere's tangent points are the geodesic's: its great circle is).
  muscle::GeometryPath path;
  path.points = {point_on(0, Eigen::Vector3d(0.1, 0, 0)), point_on(1, Eigen::Vector3d(0.1, 0, 0.02))};
  path.wraps = {wrap_over(0, 0, 1)};
  muscle::WrapObject<double> ball = cylinder_on(0, 0.03, 0.0, Transform<double>());
  ball.kind = muscle::WrapKind::Sphere;
  WrappedPath<double> p(pulley_model<double>(), path, {ball});
  WrappedPath<AutoDiff1> ad(pulley_model<AutoDiff1>(), path, {ball});
  int wrapped = 0;
  for (const double theta : {1.0, 2.6, 2.9, 3.1}) {
    Eigen::VectorXd q(1);
    q << theta;
    const double g = p.force(q)(0);
    wrapped += p.wrap_ws.chosen[0].wraps();
    const double dL = ad.length(seeded(q, Eigen::VectorXd::Ones(1))).derivatives()(0);
    INFO("theta " << theta);
    CHECK(std::abs(g + dL) < 1e-12);
  }
  CHECK(wrapped == 3);
}

TEST_CASE("L̇ of a wrapped path is −g·u, the wrap points moving with the wrap body", "[muscle][wrap]") {
  // OpenSim's lengthening speed treats W1 and W2 as fixed in the wrap body (the arc between them
  // adds nothing), so L̇ = Σ (v_next − v_this)·e = −g·u whatever the tangent points (rounding).
  WrappedPath<double> p = knee_path();
  const Eigen::Vector2d u(0.7, -1.9);
  int wrapped = 0;
  for (const double knee : {-0.7, -0.5, -0.4, 0.0}) {
    Eigen::VectorXd q(2);
    q << 0.2, knee;
    const Eigen::VectorXd g = p.force(q);
    wrapped += p.wrap_ws.chosen[0].wraps();
    forward_kinematics(p.model, p.data, q, Eigen::VectorXd(u));
    const double Ldot = muscle::lengthening_speed(p.model, p.data, p.ws, u);
    INFO("knee " << knee);
    CHECK(std::abs(Ldot + g.dot(u)) < 1e-14);
  }
  CHECK(wrapped >= 2);
}
