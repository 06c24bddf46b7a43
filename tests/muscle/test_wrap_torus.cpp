// Wrapping over a torus (muscle/wrap_torus.hpp, its dispatch in muscle/path_wrapping.hpp and the
// reader, io/osim/wrap_objects.hpp): a path through the hole over the tube's inner side against the
// pulley's closed form, L(q) and g(q) against autodiff and central differences through the wrap's
// start, the search for the circle point, and the reader (docs/muscles.md#tori).

#include "support/data_files.hpp"
#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/io/osim.hpp>
#include <stance/muscle/path_wrapping.hpp>
#include <stance/muscle/wrap_torus.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace stance;
using muscle::WrapAction;
using muscle::WrapQuadrant;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The torus of the tests: centre circle of radius 0.3 m, tube 0.03 m, placed in ground so that the
/// tube's centre is at the origin with the tube along z_G there: W's origin at (−0.3, 0, 0) and
/// R_GW = Rx(90°), so y_W = z_G and the torus's axis z_W = −y_G passes through (−0.3, 0, 0). The
/// side of the tube facing that axis, which OpenSim wraps on, is −x_G.
constexpr double kTube = 0.03, kRing = 0.3;
Transform<double> torus_pose() {
  return Transform<double>(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                           Eigen::Vector3d(-kRing, 0, 0));
}

muscle::PathPoint point_on(int body, const Eigen::Vector3d& p) {
  muscle::PathPoint pp;
  pp.body = body;
  pp.p_BoP_B = p;
  return pp;
}

/// Ground and an arm on a pin about z through the origin.
template <class S> Model<S> pulley_model() {
  ModelBuilder<S> builder("pulley");
  builder.add_body("arm", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>::from_moments(S(1), Vector3<S>::Zero(), S(0.1), S(0.1), S(0.1)));
  return builder.build();
}

/// The path from (−b, 0, 0) on ground to (−b, 0, z2) on the arm over the torus on ground.
template <class S> struct RingPulley {
  Model<S> model = pulley_model<S>();
  Data<S> data{model};
  muscle::GeometryPath path;
  std::vector<muscle::WrapObject<double>> objects;
  muscle::PathWorkspace<S> ws;
  muscle::WrapWorkspace<S> wrap_ws;

  static muscle::GeometryPath make_path(double b, double z2) {
    muscle::GeometryPath p;
    p.points = {point_on(0, Eigen::Vector3d(-b, 0, 0)), point_on(1, Eigen::Vector3d(-b, 0, z2))};
    muscle::PathWrap pw;
    pw.wrap_object = 0;
    pw.wrap_object_name = "ring";
    pw.first_point = 0;
    pw.last_point = 1;
    p.wraps = {pw};
    return p;
  }
  static muscle::WrapObject<double> ring() {
    muscle::WrapObject<double> o;
    o.name = "ring";
    o.kind = muscle::WrapKind::Torus;
    o.body_index = 0;
    o.radius = kTube;
    o.outer_radius = kRing;
    o.X_BW = torus_pose();
    return o;
  }
  explicit RingPulley(double b = 0.1, double z2 = 0.0)
      : path(make_path(b, z2)), objects{ring()}, ws(model, path), wrap_ws(path) {}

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

template <class S> VectorX<S> at(double theta) { return VectorX<S>::Constant(1, S(theta)); }

}  // namespace

TEMPLATE_LIST_TEST_CASE("A path through a torus's hole over the tube: the pulley's closed form", "[muscle][wrap][torus]",
                        stance::testing::Scalars) {
  using S = TestType;
  // P1 = (−b, 0, 0) on ground and P2 = (−b, 0, 0) on the arm turned by θ: the chord passes the tube's
  // centre at b cos(θ/2) on the −x side, the side facing the torus's axis (through the hole). In the
  // plane z_G = 0, a plane through the torus's axis, the tube's section is the circle of radius r,
  // and the local cylinder's is the same circle: for θ > θ0 = 2 acos(r/b), L = 2√(b² − r²) + r (θ −
  // θ0) and the moment arm is −r; before, L = 2 b sin(θ/2) and the moment arm −b cos(θ/2). Exact
  // constructions (float: about 2e-6 of the 0.2 m lengths).
  const double b = 0.1, r = kTube, tol = std::is_same_v<S, float> ? 2e-6 : 1e-12;
  RingPulley<S> p(b);
  const double theta0 = 2 * std::acos(r / b);
  int wrapped = 0;
  for (const double theta : {0.5, 2.0, theta0 - 1e-3, theta0 + 1e-3, 2.7, 2.8}) {
    const bool wraps = theta > theta0;
    const double L = wraps ? 2 * std::sqrt(b * b - r * r) + r * (theta - theta0) : 2 * b * std::sin(theta / 2);
    const double arm = wraps ? -r : -b * std::cos(theta / 2);
    INFO("theta " << theta);
    CHECK(std::abs(scalar_value(p.length(at<S>(theta))) - L) <= tol);
    CHECK(p.ws.num_active == (wraps ? 4 : 2));
    CHECK(p.wrap_ws.chosen[0].action == (wraps ? WrapAction::Wrapped : WrapAction::NoWrap));
    CHECK(std::abs(scalar_value(p.force(at<S>(theta))(0)) - arm) <= tol);
    if (wraps) {
      // The tangent points are on the tube (distance r from the centre circle), on its inner side.
      const Eigen::Vector3d r1(scalar_value(p.ws.active[1].p_GoP_G.x()), scalar_value(p.ws.active[1].p_GoP_G.y()),
                               scalar_value(p.ws.active[1].p_GoP_G.z()));
      CHECK(std::abs(r1.norm() - r) <= tol);
      CHECK(r1.x() < 0.0);
      ++wrapped;
    }
  }
  CHECK(wrapped == 3);
}

TEST_CASE("Torus: L(q) and g(q) by autodiff and central differences through the wrap's start", "[muscle][wrap][torus]") {
  // The pulley with P2 lifted 0.02 m along the tube (z2): the local cylinder's helix. Swept through
  // θ0 with h = 1e-6: L is continuous (the wrap starts tangentially), the autodiff derivative equals
  // central differences (O(h²) truncation, ε L / h = 2e-11 rounding) to 1e-9 (measured 7.8e-11), and
  // g = −∂L/∂q to 1e-12 in the plane (z2 = 0, where the tangent points are stationary; measured
  // 1e-17). Off the plane the single cord is not the geodesic (wrap_cylinder.hpp) and the circle
  // point moves with θ: measured 3.8e-6 m, bounded by 1e-5.
  const double theta0 = 2 * std::acos(kTube / 0.1), h = 1e-6;
  for (const double z2 : {0.0, 0.02}) {
    INFO("z2 " << z2);
    RingPulley<double> d(0.1, z2);
    RingPulley<AutoDiff1> ad(0.1, z2);
    double slope = 0;
    int wrapped = 0;
    for (double theta = theta0 - 0.02; theta < theta0 + 0.25; theta += 0.0071) {
      const double Lp = d.length(at<double>(theta + h)), Lm = d.length(at<double>(theta - h));
      const double g = d.force(at<double>(theta))(0);
      wrapped += d.wrap_ws.chosen[0].wraps();
      const double fd = (Lp - Lm) / (2 * h);
      const double dL = ad.length(seeded(at<double>(theta), Eigen::VectorXd::Ones(1))).derivatives()(0);
      INFO("theta " << theta);
      slope = std::max(slope, std::abs(fd));
      CHECK(std::abs(dL - fd) < 1e-9);
      if (z2 == 0.0)
        CHECK(std::abs(g + dL) < 1e-12);
      else
        CHECK(std::abs(g + dL) < 1e-5);
    }
    CHECK(slope < 0.1);  // measured 0.031 (b = 0.1 m bounds it); a 1 mm jump would be a slope of 500
    CHECK(wrapped > 30);
  }
}

TEST_CASE("Torus: the circle point, the quadrant, a segment beside the tube", "[muscle][wrap][torus]") {
  // A segment in the plane through the axis at azimuth 0.6 rad, crossing the tube there: the circle
  // point is at that azimuth, and the wrap is the planar one of the tube's section (tangents +
  // arc, the pulley's closed form in that plane).
  const double az = 0.6, Ro = kRing, r = kTube;
  const Eigen::Vector3d e(std::cos(az), std::sin(az), 0), z(0, 0, 1);
  // In the section: the tube's centre at Ro e; P1 and P2 on the hole's side above and below.
  const Eigen::Vector3d p1 = (Ro - 0.05) * e + 0.06 * z, p2 = (Ro - 0.05) * e - 0.06 * z;
  const muscle::SegmentWrap<double> w = muscle::wrap_torus<double>(p1, p2, r, Ro, WrapQuadrant{}, true);
  // The chord x = Ro − 0.05 passes 0.05 m from the tube's centre: outside the tube, no wrap.
  CHECK(w.action == WrapAction::NoWrap);
  const Eigen::Vector3d q1 = (Ro - 0.02) * e + 0.06 * z, q2 = (Ro - 0.02) * e - 0.06 * z;
  const muscle::SegmentWrap<double> v = muscle::wrap_torus<double>(q1, q2, r, Ro, WrapQuadrant{}, true);
  REQUIRE(v.action == WrapAction::Wrapped);
  // Closed form in the section (u along e from the tube's centre, w along z): P at (−0.02, ±0.06),
  // tangent length √(d² − r²), and the arc between the tangent points round the inner side u < 0.
  const double d = std::hypot(0.02, 0.06);
  const double alpha = std::atan2(0.06, 0.02);  // the angle of P from the −u direction
  const double theta = 2 * (alpha - std::acos(r / d));
  const double expected = 2 * std::sqrt(d * d - r * r) + r * theta;
  const double total = (v.r1_W - q1).norm() + v.surface_length + (q2 - v.r2_W).norm();
  CHECK(std::abs(total - expected) < 1e-12);
  for (const Eigen::Vector3d& t : {v.r1_W, v.r2_W}) {
    const Eigen::Vector3d in_section = t - Ro * e;
    CHECK(std::abs(in_section.norm() - r) < 1e-12);       // on the tube
    CHECK(std::abs(in_section.dot(e.cross(z))) < 1e-12);  // in the section's plane
    CHECK(in_section.dot(e) < 0.0);                       // on the side facing the axis
  }
  // A quadrant that excludes both searched points (−y, the segment at y > 0) stops the wrap.
  CHECK(muscle::wrap_torus<double>(q1, q2, r, Ro, WrapQuadrant{1, -1}, true).action == WrapAction::NoWrap);
  CHECK(muscle::wrap_torus<double>(q1, q2, r, Ro, WrapQuadrant{1, +1}, true).action == WrapAction::Wrapped);
}

TEST_CASE("Torus: the cylinder sits at the azimuth of the line's point nearest the circle of radius 2R_o",
          "[muscle][wrap][torus]") {
  // A skew segment, steep in z, through the tube near azimuth 0: OpenSim's residual (twice the derivative of the
  // distance to the centre circle in its last term) makes the search find the point of the line
  // nearest the circle of radius 2R_o. The reference finds that point by a dense scan of (ρ − 2R_o)²
  // + z² along the line refined by bisection, places the cylinder there by hand and wraps over
  // it; the tangent points agree to the searches' convergence (1e-12 m). The same with the circle
  // of radius R_o puts the cylinder elsewhere: millimetres apart, so the test sees the factor.
  const double Ro = kRing, r = kTube;
  const Eigen::Vector3d q1(0.28, 0.02, 0.06), q2(0.275, -0.02, -0.06);
  const muscle::SegmentWrap<double> w = muscle::wrap_torus<double>(q1, q2, r, Ro, WrapQuadrant{}, true);
  REQUIRE(w.action == WrapAction::Wrapped);
  const auto by_hand = [&](double circle) {
    const Eigen::Vector3d d = (q2 - q1).normalized();
    const auto f = [&](double u) {
      const Eigen::Vector3d x = q1 + u * d;
      return std::pow(std::hypot(x.x(), x.y()) - circle, 2) + x.z() * x.z();
    };
    const double length = (q2 - q1).norm();
    double best = 0;
    for (int i = 0; i <= 20000; ++i) {
      const double u = -length + 3 * length * i / 20000.0;
      if (f(u) < f(best)) best = u;
    }
    // Refined by bisection on the derivative 2 (ρ − 2R) ρ′ + 2 z z′ across the scan's minimum.
    const auto slope = [&](double u) {
      const Eigen::Vector3d x = q1 + u * d;
      const double rho = std::hypot(x.x(), x.y());
      return 2 * (rho - circle) * (x.x() * d.x() + x.y() * d.y()) / rho + 2 * x.z() * d.z();
    };
    double lo = best - 3 * length / 20000.0, hi = best + 3 * length / 20000.0;
    REQUIRE(slope(lo) < 0.0);
    REQUIRE(slope(hi) > 0.0);
    for (int i = 0; i < 200; ++i) (slope(0.5 * (lo + hi)) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
    const Eigen::Vector3d a = q1 + 0.5 * (lo + hi) * d;
    const Eigen::Vector3d c_hat = Eigen::Vector3d(a.x(), a.y(), 0).normalized();
    // The cylinder's frame: x toward the axis, y = −z_W, z along the circle; origin on the circle.
    Eigen::Matrix3d R_CW;
    R_CW.row(0) = -c_hat.transpose();
    R_CW.row(1) = Eigen::Vector3d(0, 0, -1).transpose();
    R_CW.row(2) = (-c_hat).cross(Eigen::Vector3d(0, 0, -1)).transpose();
    const Eigen::Vector3d origin = Ro * c_hat;
    const muscle::SegmentWrap<double> c =
        muscle::wrap_cylinder<double>(R_CW * (q1 - origin), R_CW * (q2 - origin), r, 10000.0, WrapQuadrant{0, +1}, true);
    REQUIRE(c.wraps());
    return std::pair(Eigen::Vector3d(R_CW.transpose() * c.r1_W + origin), Eigen::Vector3d(R_CW.transpose() * c.r2_W + origin));
  };
  const auto [r1, r2] = by_hand(2 * Ro);
  CHECK((w.r1_W - r1).norm() < 1e-12);
  CHECK((w.r2_W - r2).norm() < 1e-12);
  const auto [s1, s2] = by_hand(Ro);
  CHECK((w.r1_W - s1).norm() > 1e-4);
}

namespace {

std::string v4_model(const std::string& thigh_objects, const std::string& wraps) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
<Model name="m">
<Ground name="ground"/>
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

TEST_CASE("osim: a path over a WrapTorus is read; bad sizes are a FileError at the element", "[muscle][wrap][torus][io]") {
  const std::string wrap = "<PathWrap name=\"w\"><wrap_object>ring</wrap_object><range>-1 -1</range></PathWrap>";
  const std::string text =
      v4_model("<WrapTorus name=\"ring\"><inner_radius>0.02</inner_radius><outer_radius>0.2</outer_radius></WrapTorus>", wrap);
  const io::OsimModel m = io::read_osim_text(text, "ring.osim");
  REQUIRE(m.wrap_objects.size() == 1);
  CHECK(m.wrap_objects[0].kind == muscle::WrapKind::Torus);
  CHECK(m.wrap_objects[0].radius == 0.02);
  CHECK(m.wrap_objects[0].outer_radius == 0.2);
  REQUIRE(m.muscles.size() == 1);
  CHECK(m.muscles[0].path.wraps[0].wrap_object == 0);

  const auto read = [](const std::string& t) { return [t] { io::read_osim_text(t, "bad.osim"); }; };
  struct Case {
    std::string what, text, needle, message;
  };
  const std::vector<Case> cases = {
      {"zero tube", v4_model("<WrapTorus name=\"t\"><inner_radius>0</inner_radius></WrapTorus>", ""), "<inner_radius>",
       "WrapTorus 't' on body 'thigh': <inner_radius> is 0, must be positive"},
      {"negative ring", v4_model("<WrapTorus name=\"t\"><outer_radius>-0.2</outer_radius></WrapTorus>", ""), "<outer_radius>",
       "<outer_radius> is -0.2, must be positive"},
      {"ring inside the tube",
       v4_model("<WrapTorus name=\"t\"><inner_radius>0.05</inner_radius><outer_radius>0.04</outer_radius></WrapTorus>", ""),
       "<outer_radius>", "WrapTorus 't' on body 'thigh': <outer_radius> 0.04 must exceed <inner_radius> 0.05"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string message = file_error(read(c.text), "bad.osim", stance::testing::line_of(c.text, c.needle));
    CHECK(stance::testing::contains(message, c.message));
  }
}
