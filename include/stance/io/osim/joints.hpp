#pragma once
/// The joints of an .osim file: the records the reader collects for each joint and its coordinates,
/// and the stance `Joint` each becomes: CustomJoint (OpenSim's SpatialTransform: rotation1..3 about
/// axes applied in sequence, then translation1..3), and the special cases as OpenSim defines them:
/// PinJoint (rotation about the joint frame's Z), SliderJoint (translation along X), UniversalJoint
/// (X then Y), BallJoint and GimbalJoint (body-fixed X-Y-Z), PlanarJoint (rz, tx, ty), FreeJoint
/// (rx ry rz tx ty tz), WeldJoint.

#include "stance/io/osim/functions.hpp"
#include "stance/model/joint.hpp"
#include "stance/spatial/transform.hpp"

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::io::detail::osim {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct CoordinateRecord {
  std::string name;
  pugi::xml_node node;
  double default_value = 0.0;
  double default_speed = 0.0;  ///< <default_speed_value> (rad/s or m/s)
  double range_min = -kInf, range_max = kInf;
  bool locked = false, clamped = false, prescribed = false;
  pugi::xml_node prescribed_function;  ///< the function element inside <prescribed_function>, if any
  std::string motion_type;  ///< lower case; "" when the file has none (4.x)
};

struct JointRecord {
  std::string name;
  std::string kind;  ///< the element name, e.g. "CustomJoint"
  pugi::xml_node node;
  std::string parent, child;   ///< body names; ground is "ground"
  pugi::xml_node parent_node;  ///< the element that names the parent, for messages
  Transform<double> X_PF, X_BM;
  std::vector<CoordinateRecord> coordinates;
};

/// 0..5 for OpenSim's TransformAxis names rotation1..3, translation1..3; -1 for any other name.
inline int axis_index(const std::string& name) {
  static const char* const kNames[6] = {"rotation1",    "rotation2",    "rotation3",
                                        "translation1", "translation2", "translation3"};
  for (int i = 0; i < 6; ++i)
    if (name == kNames[i]) return i;
  return -1;
}

/// The <SpatialTransform> of a CustomJoint: each TransformAxis's axis, coordinate (index within the
/// joint, -1 for none) and function.
inline SpatialTransform<double> read_spatial_transform(const TextReader& text, const JointRecord& j) {
  const std::string owner = "joint " + single_quoted(j.name);
  const pugi::xml_node st_el = text.required(j.node, "SpatialTransform", owner);
  SpatialTransform<double> st;
  std::array<int, 6> seen_line{};
  int position = 0;
  for (const pugi::xml_node& ax_el : st_el.children("TransformAxis")) {
    const std::string axis_name = name_of(ax_el);
    const int i = axis_name.empty() ? position : axis_index(axis_name);
    ++position;
    if (i < 0 || i > 5)
      fail_at(text.at(ax_el), owner, ": <TransformAxis name=", single_quoted(axis_name),
              "> is not one of rotation1..3, translation1..3");
    const std::string axis_owner = owner + ", axis " + (axis_name.empty() ? "#" + std::to_string(i + 1) : axis_name);
    if (seen_line[static_cast<std::size_t>(i)] != 0)
      fail_at(text.at(ax_el), axis_owner, ": repeated (first at line ", seen_line[static_cast<std::size_t>(i)], ")");
    seen_line[static_cast<std::size_t>(i)] = text.at(ax_el).line;
    TransformAxis<double>& ax = st.axes[static_cast<std::size_t>(i)];
    // OpenSim's TransformAxis defaults: axis X, function Constant 0.
    ax.axis = text.vec3_or(ax_el, "axis", axis_owner, Eigen::Vector3d::UnitX());
    if (!(ax.axis.norm() > 1e-12)) fail_at(text.at(text.property(ax_el, "axis")), axis_owner, ": <axis> is zero");
    const std::vector<std::string> coords = split_ws(element_text(text.property(ax_el, "coordinates")));
    if (coords.size() > 1)
      fail_at(text.at(text.property(ax_el, "coordinates")), axis_owner, ": depends on ", coords.size(),
              " coordinates; stance supports functions of one coordinate");
    ax.coordinate = -1;
    if (coords.size() == 1) {
      for (std::size_t k = 0; k < j.coordinates.size(); ++k)
        if (j.coordinates[k].name == coords[0]) ax.coordinate = static_cast<int>(k);
      if (ax.coordinate < 0)
        fail_at(text.at(text.property(ax_el, "coordinates")), axis_owner, ": coordinate ", single_quoted(coords[0]),
                " is not a coordinate of the joint");
    }
    const pugi::xml_node f = function_element(text, ax_el, "function", {"coordinates", "axis"}, axis_owner);
    if (f) {
      ax.function = read_function(text, f, axis_owner);
    } else if (ax.coordinate >= 0) {  // OpenSim refuses this too
      fail_at(text.at(ax_el), axis_owner, ": has coordinate ", single_quoted(coords[0]), " but no function");
    } else {
      ax.function = CoordinateFunction<double>::constant(0.0);
    }
  }
  return st;
}

/// The stance joint of a joint record: CustomJoint, and the joint kinds OpenSim defines as its special
/// cases. What stance models differently from OpenSim is appended to `warnings`.
inline Joint<double> make_joint(const TextReader& text, const JointRecord& j, std::vector<std::string>& warnings) {
  std::vector<std::string> names;
  for (const CoordinateRecord& c : j.coordinates) names.push_back(c.name);
  const std::string owner = "joint " + single_quoted(j.name);
  auto need = [&](std::size_t n) {
    if (names.size() != n)
      fail_at(text.at(j.node), owner, ": a ", j.kind, " has ", n, " coordinate(s), the file gives ", names.size());
  };
  auto first = [&names](std::size_t n) {
    std::array<std::string, 6> a;
    for (std::size_t i = 0; i < n; ++i) a[i] = names[i];
    return a;
  };
  try {
    if (j.kind == "CustomJoint") return Joint<double>::custom(j.name, read_spatial_transform(text, j), names);
    if (j.kind == "WeldJoint") {
      need(0);
      return Joint<double>::weld(j.name);
    }
    if (j.kind == "PinJoint") {
      need(1);
      return Joint<double>::pin(j.name, names[0]);
    }
    if (j.kind == "SliderJoint") {
      need(1);
      return Joint<double>::slider(j.name, names[0]);
    }
    if (j.kind == "UniversalJoint") {
      need(2);
      const auto a = first(2);
      return Joint<double>::universal(j.name, {a[0], a[1]});
    }
    if (j.kind == "BallJoint" || j.kind == "GimbalJoint" || j.kind == "PlanarJoint") {
      need(3);
      const auto a = first(3);
      if (j.kind == "PlanarJoint") return Joint<double>::planar(j.name, {a[0], a[1], a[2]});
      if (j.kind == "BallJoint")
        warnings.push_back(stance::detail::concat("joint ", single_quoted(j.name),
             " (BallJoint): stance uses body-fixed X-Y-Z angles with u = q̇; "
             "OpenSim's ball mobilizer has angular velocity as its speeds"));
      return Joint<double>::ball(j.name, {a[0], a[1], a[2]});
    }
    if (j.kind == "FreeJoint") {
      need(6);
      warnings.push_back(stance::detail::concat("joint ", single_quoted(j.name),
           " (FreeJoint): stance uses body-fixed X-Y-Z angles with u = q̇; "
           "OpenSim's free mobilizer has angular velocity as its rotational speeds"));
      return Joint<double>::free(j.name, first(6));
    }
  } catch (const std::invalid_argument& e) {
    fail_at(text.at(j.node), owner, ": ", e.what());
  }
  fail_at(text.at(j.node), owner, ": joint kind ", single_quoted(j.kind),
          " is not supported (CustomJoint, PinJoint, SliderJoint, WeldJoint, UniversalJoint, BallJoint, "
          "GimbalJoint, PlanarJoint, FreeJoint are)");
}

}  // namespace stance::io::detail::osim
