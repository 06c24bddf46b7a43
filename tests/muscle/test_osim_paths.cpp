// Reading muscle paths from .osim files (io/osim/paths.hpp): the bundled models' inventories, the
// 2.x and 4.x Hamner files against each other, the old spellings and every bad-input error.

#include "support/data_files.hpp"

#include <stance/io/osim.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

using namespace stance;
using stance::io::OsimModel;
using stance::io::OsimMuscle;
using stance::muscle::PathPointKind;
using stance::testing::contains;
using stance::testing::data_path;

namespace {

const std::string kHamner2x =
    data_path("running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim");
const std::string kHamnerV4 = data_path("running_hamner2010_subject02_v4/subject02_RRA_Adjusted.osim");
const std::string kGait2354 = data_path("walking_gait2354_subject01/subject01_simbody_adjusted.osim");
const std::string kGait10dof = data_path("walking_gait10dof18musc_subject01/subject01.osim");
const std::string kRajagopal = data_path("running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim");

struct Counts {
  int fixed = 0, conditional = 0, moving = 0, wraps = 0;
};

Counts count_points(const OsimModel& m) {
  Counts c;
  for (const OsimMuscle& mu : m.muscles) {
    for (const muscle::PathPoint& p : mu.path.points) {
      c.fixed += p.kind == PathPointKind::Fixed;
      c.conditional += p.kind == PathPointKind::Conditional;
      c.moving += p.kind == PathPointKind::Moving;
    }
    c.wraps += static_cast<int>(mu.path.wraps.size());
  }
  return c;
}

/// A 4.x model: ground, a thigh on a slider (hip_x) and a shank on a pin (knee), and one muscle
/// whose path is `{points}` and wraps `{wraps}`.
std::string v4_muscle_model(const std::string& points, const std::string& wraps = "",
                            const std::string& muscle_extra = "") {
  return R"(<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
<Model name="leg">
<Ground name="ground"/>
<BodySet><objects>
<Body name="thigh"><mass>3</mass><mass_center>0 -0.2 0</mass_center><inertia>0.05 0.01 0.05 0 0 0</inertia></Body>
<Body name="shank"><mass>2</mass><mass_center>0 -0.25 0</mass_center><inertia>0.04 0.01 0.04 0 0 0</inertia></Body>
</objects></BodySet>
<JointSet><objects>
<SliderJoint name="hip"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/thigh</socket_child_frame>
  <coordinates><Coordinate name="hip_x"/></coordinates></SliderJoint>
<PinJoint name="knee"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><socket_child_frame>/bodyset/shank</socket_child_frame>
  <coordinates><Coordinate name="knee_angle"><range>-2 0.2</range></Coordinate></coordinates></PinJoint>
</objects></JointSet>
<ForceSet><objects>
<CoordinateActuator name="reserve"><coordinate>knee_angle</coordinate></CoordinateActuator>
<Thelen2003Muscle name="vas">
)" + muscle_extra + R"(
<GeometryPath name="path"><PathPointSet><objects>
)" + points + R"(
</objects></PathPointSet><PathWrapSet><objects>)" +
         wraps + R"(</objects></PathWrapSet></GeometryPath>
</Thelen2003Muscle>
</objects></ForceSet>
</Model>
</OpenSimDocument>
)";
}

const std::string kP1 =
    "<PathPoint name=\"P1\"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>0.01 -0.1 0</location></PathPoint>";
const std::string kP2 =
    "<PathPoint name=\"P2\"><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0.03 -0.05 0</location></PathPoint>";

/// The FileError of reading `text`, its line and message; fails the test if nothing is thrown.
std::pair<int, std::string> error_of(const std::string& text) {
  try {
    stance::io::read_osim_text(text, "leg.osim");
  } catch (const stance::io::FileError& e) {
    return {e.where().line, e.what()};
  }
  FAIL("no FileError");
  return {0, ""};
}

}  // namespace

TEST_CASE("osim paths: the bundled models' point and wrap inventories", "[muscle][io]") {
  // Counts from the fact sheet of the Hamner model and from grep over the files (PathPoint,
  // ConditionalPathPoint, MovingPathPoint elements inside ForceSet).
  struct Expected {
    std::string path;
    int muscles, fixed, conditional, moving, wraps;
  };
  const std::vector<Expected> expected{
      {kHamner2x, 92, 288, 26, 8, 0}, {kHamnerV4, 92, 288, 26, 8, 0}, {kGait2354, 54, -1, 12, 4, 0},
      {kGait10dof, 18, -1, 8, 4, 0},  {kRajagopal, 80, 288, 0, 0, 46},
  };
  for (const Expected& e : expected) {
    INFO(e.path);
    const OsimModel m = stance::io::read_osim(e.path);
    CHECK(static_cast<int>(m.muscles.size()) == e.muscles);
    CHECK(static_cast<int>(m.report.paths_read.size()) == e.muscles);
    const Counts c = count_points(m);
    if (e.fixed >= 0) CHECK(c.fixed == e.fixed);
    CHECK(c.conditional == e.conditional);
    CHECK(c.moving == e.moving);
    CHECK(c.wraps == e.wraps);
    for (const OsimMuscle& mu : m.muscles) {
      CHECK(mu.applies_force);
      CHECK(mu.path.points.size() >= 2);
      CHECK(mu.line > 0);
      // Muscles are read, so no longer listed as skipped; every moving point has its coordinate.
      for (const auto& s : m.report.skipped) CHECK(!(s.where == "ForceSet" && s.name == mu.name));
      for (const muscle::PathPoint& p : mu.path.points)
        if (p.kind != PathPointKind::Fixed) CHECK(p.coordinate >= 0);
    }
  }
  const OsimModel hamner = stance::io::read_osim(kHamner2x);
  CHECK(hamner.muscles.front().name == "glut_med1_r");
  CHECK(hamner.muscles.front().kind == "Thelen2003Muscle");
  CHECK(contains(hamner.report.summary(), "92 path(s) read from the ForceSet"));
  CHECK(contains(hamner.report.summary(), "92 Thelen2003Muscle"));
  // Rajagopal: iliacus and psoas wrap over points 2..3 (1-based), the others over the whole path.
  const OsimModel raj = stance::io::read_osim(kRajagopal);
  for (const OsimMuscle& mu : raj.muscles)
    for (const muscle::PathWrap& w : mu.path.wraps) {
      INFO(mu.name << " wraps " << w.wrap_object_name);
      // Resolved by the wrap layer's reader (io/osim/wrap_objects.hpp) to the object of that name.
      REQUIRE(w.wrap_object >= 0);
      CHECK(raj.wrap_objects[static_cast<std::size_t>(w.wrap_object)].name == w.wrap_object_name);
      CHECK(w.method == "hybrid");
      CHECK(w.line > 0);
      if (mu.name.rfind("iliacus", 0) == 0 || mu.name.rfind("psoas", 0) == 0) {
        CHECK(w.first_point == 1);
        CHECK(w.last_point == 2);
      } else {
        CHECK(w.first_point == 0);
        CHECK(w.last_point == static_cast<int>(mu.path.points.size()) - 1);
      }
    }
}

TEST_CASE("osim paths: the 2.x and 4.x Hamner files give the same paths", "[muscle][io]") {
  const OsimModel a = stance::io::read_osim(kHamner2x), b = stance::io::read_osim(kHamnerV4);
  REQUIRE(a.muscles.size() == b.muscles.size());
  // The two files scale some bodies differently: each fixed location of the 2.x file is s_body times
  // that of the 4.x file, s_body from the body's first point with a location of ≥ 1 cm.
  std::map<std::string, double> scale;
  double worst_location = 0.0, worst_moving = 0.0, worst_range = 0.0;
  int scaled = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t i = 0; i < a.muscles.size(); ++i) {
      const OsimMuscle &ma = a.muscles[i], &mb = b.muscles[i];
      INFO(ma.name);
      if (pass == 0) CHECK(ma.name == mb.name);
      REQUIRE(ma.path.points.size() == mb.path.points.size());
      for (std::size_t k = 0; k < ma.path.points.size(); ++k) {
        const muscle::PathPoint &pa = ma.path.points[k], &pb = mb.path.points[k];
        const std::string body = a.model.body(pa.body).name;
        if (pass == 0) {
          CHECK(pa.name == pb.name);
          CHECK(pa.kind == pb.kind);
          CHECK(body == b.model.body(pb.body).name);
          if (pa.coordinate >= 0 || pb.coordinate >= 0)
            CHECK(a.model.coordinate(pa.coordinate).name == b.model.coordinate(pb.coordinate).name);
          if (pa.kind != PathPointKind::Moving && pb.p_BoP_B.norm() >= 0.01 && !scale.count(body))
            scale[body] = pa.p_BoP_B.norm() / pb.p_BoP_B.norm();
          continue;
        }
        if (pa.kind == PathPointKind::Moving) {
          for (std::size_t c = 0; c < 3; ++c) {
            CHECK(pa.location[c].scale() == 1.0);
            scaled += pb.location[c].scale() != 1.0;
            for (const double q : {-1.8, -1.2, -0.6, -0.1, 0.1})
              worst_moving = std::max(worst_moving, std::abs(pa.location[c](q) - pb.location[c](q)));
          }
        } else {
          worst_location = std::max(worst_location, (pa.p_BoP_B - scale.at(body) * pb.p_BoP_B).cwiseAbs().maxCoeff());
        }
        if (pa.kind == PathPointKind::Conditional)
          worst_range =
              std::max({worst_range, std::abs(pa.range_min - pb.range_min), std::abs(pa.range_max - pb.range_max)});
      }
    }
  std::string rescaled;
  for (const auto& [body, s] : scale)
    if (std::abs(s - 1.0) > 1e-4) rescaled += body + " ";
  // Feet (0.9133) and torso (0.9623) are scaled differently in the two files; every other body alike.
  CHECK(rescaled == "calcn_l calcn_r toes_l toes_r torso ");
  CHECK(scale.at("calcn_r") == Approx(0.913272).epsilon(1e-5));
  // The 4.x file prints 6 significant digits (5e-7 relative: 1e-7 m of a 0.2 m location, rounding
  // that the scale ratio carries over), the 2.x file 8 decimals. The moving points' splines are
  // MultiplierFunction-scaled in the 4.x file; its knees' three knots within 3.5e-4 rad of each other
  // amplify the print rounding of their values (5e-8 m over 1.7e-4 rad) to ~1e-5 m between knots.
  INFO("worst location " << worst_location << " m, moving " << worst_moving << " m, range " << worst_range);
  CHECK(worst_location < 1e-6);
  CHECK(worst_moving < 2e-5);
  CHECK(worst_range < 1e-5);
  CHECK(scaled == 24);  // x, y, z of the 8 moving points
}

TEST_CASE("osim paths: old spellings and flags", "[muscle][io]") {
  SECTION("4.x sockets, a conditional and a moving point, appliesForce") {
    // The PathWrap's object must exist (io/osim/wrap_objects.hpp): a cylinder on the thigh.
    const auto with_cylinder = [](std::string text) {
      const std::string body = "<Body name=\"thigh\">";
      const std::size_t at = text.find(body);
      REQUIRE(at != std::string::npos);
      return text.insert(at + body.size(),
                         "<WrapObjectSet><objects><WrapCylinder name=\"cyl\"><radius>0.05</radius><length>0.2</length>"
                         "</WrapCylinder></objects></WrapObjectSet>");
    };
    const OsimModel m = stance::io::read_osim_text(
        with_cylinder(v4_muscle_model(kP1 +
                            "<ConditionalPathPoint name=\"C\"><socket_parent_frame>/bodyset/thigh</socket_parent_frame>"
                            "<location>0 -0.3 0</location><socket_coordinate>/jointset/knee/knee_angle</socket_coordinate>"
                            "<range>-2 -1</range></ConditionalPathPoint>"
                            "<MovingPathPoint name=\"M\"><socket_parent_frame>/bodyset/shank</socket_parent_frame>"
                            "<location>9 9 9</location>"
                            "<socket_x_coordinate>/jointset/knee/knee_angle</socket_x_coordinate>"
                            "<x_location><MultiplierFunction><function><SimmSpline><x>-2 0 1</x><y>0.01 0.02 0.04</y>"
                            "</SimmSpline></function><scale>2</scale></MultiplierFunction></x_location></MovingPathPoint>",
                        "<PathWrap name=\"w\"><wrap_object>cyl</wrap_object><method>hybrid</method><range>1 2</range></PathWrap>",
                        "<appliesForce>false</appliesForce>")),
        "leg.osim");
    REQUIRE(m.muscles.size() == 1);
    const OsimMuscle& mu = m.muscles[0];
    CHECK(mu.name == "vas");
    CHECK(!mu.applies_force);
    REQUIRE(mu.path.points.size() == 3);
    CHECK(mu.path.points[1].kind == PathPointKind::Conditional);
    CHECK(mu.path.points[1].coordinate == m.model.coordinate_index("knee_angle"));
    CHECK(mu.path.points[1].range_min == -2.0);
    const muscle::PathPoint& mp = mu.path.points[2];
    CHECK(mp.kind == PathPointKind::Moving);
    CHECK(mp.body == m.model.body_index("shank"));
    CHECK(mp.p_BoP_B == Eigen::Vector3d::Zero());  // the <location> of a moving point is ignored
    CHECK(mp.location[0](0.0) == 2 * 0.02);
    CHECK(mp.location[1].is_constant());
    CHECK(mp.location[1](0.5) == 0.0);  // a missing function is Constant 0
    REQUIRE(mu.path.wraps.size() == 1);
    CHECK(mu.path.wraps[0].wrap_object_name == "cyl");
    CHECK(mu.path.wraps[0].first_point == 0);
    CHECK(mu.path.wraps[0].last_point == 1);
    // The actuator without a path stays skipped; the muscle is not.
    CHECK(std::count_if(m.report.skipped.begin(), m.report.skipped.end(),
                        [](const auto& s) { return s.where == "ForceSet"; }) == 1);
  }
  SECTION("2.x: <body>, <coordinate>, old point names, <MusclePointSet> under the muscle, isDisabled") {
    const std::string text = R"(<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="20301">
<Model name="old">
<BodySet><objects>
<Body name="ground"><mass>0</mass><Joint/></Body>
<Body name="arm"><mass>1</mass><inertia_xx>0.01</inertia_xx><inertia_yy>0.01</inertia_yy><inertia_zz>0.01</inertia_zz>
  <WrapObjectSet><objects><WrapCylinder name="cyl"><radius>0.05</radius><length>0.2</length></WrapCylinder></objects></WrapObjectSet>
  <Joint><PinJoint name="pin"><parent_body>ground</parent_body>
    <CoordinateSet><objects><Coordinate name="q"><range>-1 1</range></Coordinate></objects></CoordinateSet></PinJoint></Joint></Body>
</objects></BodySet>
<ForceSet><objects>
<Schutte1993Muscle name="m1"><isDisabled>true</isDisabled>
  <MusclePointSet><objects>
    <MusclePoint name="a"><attachment>0 0.1 0</attachment><body>ground</body></MusclePoint>
    <MuscleViaPoint name="b"><location>0 0.2 0</location><body>arm</body><range>-1 0</range><coordinates>q</coordinates></MuscleViaPoint>
    <MovingMusclePoint name="c"><body>arm</body><XAttachment><Constant><value>0.3</value></Constant></XAttachment>
      <x_coordinate>q</x_coordinate></MovingMusclePoint>
  </objects></MusclePointSet>
  <MuscleWrapSet><objects><MuscleWrap name=""><wrap_object>cyl</wrap_object></MuscleWrap></objects></MuscleWrapSet>
</Schutte1993Muscle>
</objects></ForceSet>
</Model>
</OpenSimDocument>
)";
    const OsimModel m = stance::io::read_osim_text(text, "old.osim");
    REQUIRE(m.muscles.size() == 1);
    const OsimMuscle& mu = m.muscles[0];
    CHECK(mu.kind == "Schutte1993Muscle");
    CHECK(!mu.applies_force);
    REQUIRE(mu.path.points.size() == 3);
    CHECK(mu.path.points[0].kind == PathPointKind::Fixed);
    CHECK(mu.path.points[0].body == 0);
    CHECK(mu.path.points[0].p_BoP_B == Eigen::Vector3d(0, 0.1, 0));
    CHECK(mu.path.points[1].kind == PathPointKind::Conditional);
    CHECK(mu.path.points[1].coordinate == 0);
    CHECK(mu.path.points[2].kind == PathPointKind::Moving);
    CHECK(mu.path.points[2].location[0](0.0) == 0.3);
    REQUIRE(mu.path.wraps.size() == 1);
    CHECK(mu.path.wraps[0].wrap_object_name == "cyl");
    CHECK(mu.path.wraps[0].wrap_object == 0);
    CHECK(mu.path.wraps[0].last_point == 2);
  }
}

TEST_CASE("osim paths: bad input is a FileError at the element naming the muscle", "[muscle][io]") {
  struct Case {
    std::string what, text, needle, message;
  };
  const std::string bad_body =
      "<PathPoint name=\"P2\"><socket_parent_frame>/bodyset/foot</socket_parent_frame><location>0 0 0</location></PathPoint>";
  const std::string bad_location =
      "<PathPoint name=\"P2\"><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0 x 0</location></PathPoint>";
  const std::string short_location =
      "<PathPoint name=\"P2\"><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0 0</location></PathPoint>";
  const std::string bad_conditional =
      "<ConditionalPathPoint name=\"C\"><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0 0 0</location>"
      "<socket_coordinate>/jointset/ankle/ankle_angle</socket_coordinate><range>-1 1</range></ConditionalPathPoint>";
  const std::string bad_moving =
      "<MovingPathPoint name=\"M\"><socket_parent_frame>/bodyset/shank</socket_parent_frame>"
      "<socket_x_coordinate>/jointset/knee/knee_angle</socket_x_coordinate>"
      "<socket_y_coordinate>/jointset/hip/hip_x</socket_y_coordinate>"
      "<x_location><Constant><value>1</value></Constant></x_location></MovingPathPoint>";
  const std::string unknown_moving =
      "<MovingPathPoint name=\"M\"><socket_parent_frame>/bodyset/shank</socket_parent_frame>"
      "<socket_x_coordinate>/jointset/knee/knee_flex</socket_x_coordinate></MovingPathPoint>";
  const std::vector<Case> cases{
      {"one point", v4_muscle_model(kP1), "<PathPointSet>", "its path has 1 point(s), a path needs at least 2"},
      {"unknown body", v4_muscle_model(kP1 + bad_body), "<socket_parent_frame>/bodyset/foot", "path point 'P2': unknown body 'foot'"},
      {"malformed location", v4_muscle_model(kP1 + bad_location), "<location>0 x 0", "which is not a number"},
      {"short location", v4_muscle_model(kP1 + short_location), "<location>0 0<", "<location> needs 3 numbers, found 2"},
      {"unknown conditional coordinate", v4_muscle_model(kP1 + kP2 + bad_conditional), "<socket_coordinate>",
       "path point 'C': unknown coordinate 'ankle_angle'"},
      {"unknown moving coordinate", v4_muscle_model(kP1 + unknown_moving), "<socket_x_coordinate>",
       "path point 'M': unknown coordinate 'knee_flex'"},
      {"moving point on two coordinates", v4_muscle_model(kP1 + bad_moving), "<MovingPathPoint",
       "its x, y and z use different coordinates ('knee_angle' and 'hip_x')"},
      {"bad wrap range", v4_muscle_model(kP1 + kP2, "<PathWrap name=\"w\"><wrap_object>c</wrap_object><range>1 3</range></PathWrap>"),
       "<range>1 3", "path wrap 'w': <range> 1 3 is not two point numbers in 1..2 or -1"},
      {"wrap without object", v4_muscle_model(kP1 + kP2, "<PathWrap name=\"w\"></PathWrap>"), "<PathWrap name=\"w\">",
       "missing <wrap_object>"},
      {"unknown point kind", v4_muscle_model(kP1 + kP2 + "<ViaPoint name=\"v\"/>"), "<ViaPoint", "path point kind <ViaPoint>"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const auto [line, message] = error_of(c.text);
    INFO(message);
    CHECK(line == stance::testing::line_of(c.text, c.needle));
    CHECK(contains(message, "muscle 'vas' (Thelen2003Muscle)"));
    CHECK(contains(message, c.message));
  }
}
