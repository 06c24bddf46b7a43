#pragma once
/// Muscle paths of an .osim file: the <GeometryPath> of every ForceSet element that has one (muscles
/// and other path actuators), as `muscle::GeometryPath` (docs/muscles.md#reading). The layouts:
/// - 2.x/3.x/4.x: <GeometryPath> → <PathPointSet><objects> and <PathWrapSet><objects>; ≤ 20301 files
///   may put <MusclePointSet>/<MuscleWrapSet> directly under the muscle instead;
/// - point kinds PathPoint, ConditionalPathPoint, MovingPathPoint and their old names MusclePoint,
///   MuscleViaPoint, MovingMusclePoint;
/// - a point's body: <body>name</body> (2.x/3.x), <socket_parent_frame_connectee_name> (30516) or
///   <socket_parent_frame> (4.x), a component path of which the last element names the body
///   (`../../../femur_r`, `/bodyset/femur_r`, `/ground`);
/// - a conditional point's coordinate: <coordinate> (<coordinates> in ≤ 20001 files),
///   <socket_coordinate_connectee_name> or <socket_coordinate> (the last path element), and <range>;
/// - a moving point's <x_location>/<y_location>/<z_location> (<XAttachment>… in old files) hold one
///   function each (io/osim/functions.hpp), with <x_coordinate>… or their socket spellings; its
///   <location>, which some files carry, is ignored, as OpenSim ignores it;
/// - <PathWrap> (old name MuscleWrap): <wrap_object>, <method>, <range> (1-based, −1 for the ends),
///   kept by name for the wrap layer to resolve.
/// The disabled flag: <appliesForce> (≥ 30509) or <isDisabled>.

#include "stance/io/detail/osim_xml.hpp"
#include "stance/io/osim/functions.hpp"
#include "stance/io/osim/report.hpp"
#include "stance/model/model.hpp"
#include "stance/muscle/path.hpp"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace stance::io::detail::osim {

/// The <PathPointSet> (or ≤ 20301 <MusclePointSet>) and <PathWrapSet> (<MuscleWrapSet>) of a ForceSet
/// element, null when it has none.
struct PathSets {
  pugi::xml_node points;
  pugi::xml_node wraps;
};

inline PathSets path_sets(const pugi::xml_node& force) {
  if (const pugi::xml_node gp = child(force, "GeometryPath"))
    return {child(gp, "PathPointSet"), child(gp, "PathWrapSet")};
  return {child(force, "MusclePointSet"), child(force, "MuscleWrapSet")};
}

/// Whether a ForceSet element carries a path (a muscle or another path actuator).
inline bool has_geometry_path(const pugi::xml_node& force) {
  return child(force, "GeometryPath") || child(force, "MusclePointSet");
}

/// The last element of a component path ("../../../femur_r" → "femur_r"), trimmed.
inline std::string last_path_element(const std::string& path) {
  const std::string t = trim(path);
  const std::size_t slash = t.find_last_of('/');
  return slash == std::string::npos ? t : t.substr(slash + 1);
}

/// The first of `names` that `el` has as a child, null if none.
inline pugi::xml_node first_child_of(const pugi::xml_node& el, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (const pugi::xml_node c = child(el, n)) return c;
  return pugi::xml_node();
}

class PathReader {
 public:
  PathReader(const TextReader& text, const Model<double>& model, std::string ground_name)
      : text_(text), model_(model), ground_name_(std::move(ground_name)) {}

  /// The ForceSet element `force` (which has_geometry_path) as an OsimMuscle.
  /// @throws FileError at the offending element, naming the muscle: fewer than two points, an
  ///         unknown point kind, a point on an unknown body, a conditional or moving coordinate the
  ///         model lacks, a moving point whose x, y and z use different coordinates, a malformed
  ///         location, range or function, a PathWrap without a wrap object or with a bad range.
  OsimMuscle read(const pugi::xml_node& force) const {
    OsimMuscle out;
    out.name = name_of(force);
    out.kind = force.name();
    out.line = text_.at(force).line;
    const std::string owner = "muscle " + single_quoted(out.name) + " (" + out.kind + ")";
    // 30509 and later say <appliesForce>, earlier files <isDisabled>.
    if (const pugi::xml_node af = text_.property(force, "appliesForce")) {
      out.applies_force = text_.boolean(af, owner);
    } else {
      out.applies_force = !text_.boolean_or(force, "isDisabled", owner, false);
    }
    const PathSets sets = path_sets(force);
    for (const pugi::xml_node& p : child_elements(child(sets.points, "objects")))
      out.path.points.push_back(read_point(p, owner));
    if (out.path.points.size() < 2)
      fail_at(text_.at(sets.points ? sets.points : force), owner, ": its path has ", out.path.points.size(),
              " point(s), a path needs at least 2");
    for (const pugi::xml_node& w : child_elements(child(sets.wraps, "objects")))
      out.path.wraps.push_back(read_wrap(w, owner, static_cast<int>(out.path.points.size())));
    return out;
  }

 private:
  int body_of(const pugi::xml_node& point, const std::string& who) const {
    const pugi::xml_node el =
        first_child_of(point, {"body", "socket_parent_frame", "socket_parent_frame_connectee_name"});
    if (!el) fail_at(text_.at(point), who, ": no <body> or <socket_parent_frame>");
    const std::string name = last_path_element(element_text(el));
    if (name == ground_name_ || name == "ground") return 0;
    for (int i = 1; i < model_.num_bodies(); ++i)
      if (model_.body(i).name == name) return i;
    fail_at(text_.at(el), who, ": unknown body ", single_quoted(name));
  }

  /// The coordinate named (by name or component path) in the first of `names` present: its index,
  /// −1 when absent or empty. `present` tells whether an element was there.
  int coordinate_of(const pugi::xml_node& point, std::initializer_list<const char*> names, const std::string& who,
                    std::string* name_out = nullptr) const {
    const pugi::xml_node el = first_child_of(point, names);
    const std::string name = el ? last_path_element(element_text(el)) : std::string();
    if (name_out) *name_out = name;
    if (name.empty()) return -1;
    if (!model_.has_coordinate(name)) fail_at(text_.at(el), who, ": unknown coordinate ", single_quoted(name));
    return model_.coordinate_index(name);
  }

  muscle::PathPoint read_point(const pugi::xml_node& p, const std::string& owner) const {
    muscle::PathPoint out;
    out.name = name_of(p);
    const std::string kind = p.name();
    const std::string who = owner + ", path point " + single_quoted(out.name);
    if (kind == "PathPoint" || kind == "MusclePoint") {
      out.kind = muscle::PathPointKind::Fixed;
    } else if (kind == "ConditionalPathPoint" || kind == "MuscleViaPoint") {
      out.kind = muscle::PathPointKind::Conditional;
    } else if (kind == "MovingPathPoint" || kind == "MovingMusclePoint") {
      out.kind = muscle::PathPointKind::Moving;
    } else {
      fail_at(text_.at(p), who, ": path point kind <", kind,
              "> is not supported (PathPoint, ConditionalPathPoint, MovingPathPoint and their old names are)");
    }
    out.body = body_of(p, who);
    if (out.kind != muscle::PathPointKind::Moving) {
      const pugi::xml_node loc = first_child_of(p, {"location", "attachment"});
      if (!loc) fail_at(text_.at(p), who, ": missing <location>");
      out.p_BoP_B = text_.vec3(loc, who);
    }
    if (out.kind == muscle::PathPointKind::Conditional) {
      out.coordinate =
          coordinate_of(p, {"coordinate", "coordinates", "socket_coordinate", "socket_coordinate_connectee_name"}, who);
      const std::vector<double> range = text_.numbers(text_.required(p, "range", who), who, std::size_t(2));
      out.range_min = range[0];
      out.range_max = range[1];
    }
    if (out.kind == muscle::PathPointKind::Moving) read_moving(p, who, out);
    return out;
  }

  void read_moving(const pugi::xml_node& p, const std::string& who, muscle::PathPoint& out) const {
    static const std::array<const char*, 3> kLocation{"x_location", "y_location", "z_location"};
    static const std::array<const char*, 3> kAttachment{"XAttachment", "YAttachment", "ZAttachment"};
    static const std::array<std::array<const char*, 3>, 3> kCoordinate{{
        {"x_coordinate", "socket_x_coordinate", "socket_x_coordinate_connectee_name"},
        {"y_coordinate", "socket_y_coordinate", "socket_y_coordinate_connectee_name"},
        {"z_coordinate", "socket_z_coordinate", "socket_z_coordinate_connectee_name"},
    }};
    std::array<std::string, 3> names;
    std::array<int, 3> index{-1, -1, -1};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::string axis = std::string(1, static_cast<char>('x' + k));
      const pugi::xml_node holder = first_child_of(p, {kLocation[k], kAttachment[k]});
      if (holder) {
        const std::vector<pugi::xml_node> fs = child_elements(holder);
        if (fs.size() != 1)
          fail_at(text_.at(holder), who, ": <", holder.name(), "> needs one function, has ", fs.size());
        out.location[k] = read_function(text_, fs[0], who + " " + axis);
      }
      index[k] = coordinate_of(p, {kCoordinate[k][0], kCoordinate[k][1], kCoordinate[k][2]}, who, &names[k]);
    }
    // OpenSim attributes the point's coordinate term to one coordinate, and so refuses others.
    int chosen = -1;
    for (std::size_t k = 0; k < 3; ++k) {
      if (index[k] < 0) continue;
      if (chosen < 0) chosen = static_cast<int>(k);
      if (index[k] != index[static_cast<std::size_t>(chosen)])
        fail_at(text_.at(p), who, ": its x, y and z use different coordinates (",
                single_quoted(names[static_cast<std::size_t>(chosen)]), " and ", single_quoted(names[k]),
                "); a moving point needs one coordinate");
    }
    if (chosen >= 0)
      for (std::size_t k = 0; k < 3; ++k)
        if (index[k] < 0 && !out.location[k].is_constant())
          fail_at(text_.at(p), who, ": its ", std::string(1, static_cast<char>('x' + k)),
                  " function has no coordinate, the others use ", single_quoted(names[static_cast<std::size_t>(chosen)]),
                  "; a moving point needs one coordinate");
    out.coordinate = chosen < 0 ? -1 : index[static_cast<std::size_t>(chosen)];
  }

  muscle::PathWrap read_wrap(const pugi::xml_node& w, const std::string& owner, int num_points) const {
    const std::string kind = w.name();
    const std::string who = owner + ", path wrap " + single_quoted(name_of(w));
    if (kind != "PathWrap" && kind != "MuscleWrap")
      fail_at(text_.at(w), who, ": <", kind, "> in the PathWrapSet is not a PathWrap");
    muscle::PathWrap out;
    out.wrap_object_name = text_.required_text(w, "wrap_object", who);
    out.method = trim(element_text(child(w, "method")));
    out.line = text_.at(w).line;
    int first = -1, last = -1;
    if (const pugi::xml_node r = child(w, "range")) {
      const std::vector<double> range = text_.numbers(r, who, std::size_t(2));
      for (double v : range)
        if (v != std::floor(v) || (v < 1.0 && v != -1.0) || v > num_points)
          fail_at(text_.at(r), who, ": <range> ", trim(element_text(r)), " is not two point numbers in 1..", num_points,
                  " or -1");
      first = static_cast<int>(range[0]);
      last = static_cast<int>(range[1]);
    }
    out.first_point = first < 0 ? 0 : first - 1;
    out.last_point = last < 0 ? num_points - 1 : last - 1;
    if (out.first_point > out.last_point)
      fail_at(text_.at(child(w, "range")), who, ": <range> begins after it ends");
    return out;
  }

  const TextReader& text_;
  const Model<double>& model_;
  std::string ground_name_;
};

}  // namespace stance::io::detail::osim
