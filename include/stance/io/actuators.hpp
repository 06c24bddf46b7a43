#pragma once
/// The actuators of an OpenSim `<ForceSet>`: CoordinateActuator, PointActuator and TorqueActuator,
/// read from a CMC/RRA actuator file (`<ForceSet>` or OpenSim 1.x `<ActuatorSet>` at the top) or from
/// the `<ForceSet>` of an `.osim` model. Only parsing happens here; the engine maps actuators to
/// generalized forces.
///
/// File order is kept: it is OpenSim's actuator order, hence the order of IAA contributors. Every other
/// force kind (muscles, springs, ligaments…) is listed in `ActuatorSet::skipped` with its element
/// kind, never dropped silently.
///
/// As OpenSim reads these objects:
/// - a property an object leaves out takes the value of the `<defaults>` object of its kind (of the
///   document's top object), else the class default: optimal_force 1, min/max_control ∓∞;
///   PointActuator point (0,0,0), point_is_global false, direction (1,0,0), force_is_global false;
///   TorqueActuator axis (0,0,1), torque_is_global true;
/// - the force (torque) is control × optimal_force along the unit vector of `direction` (`axis`);
///   a PointActuator pushes `body` at `point` (body frame unless point_is_global), along `direction`
///   (body frame unless force_is_global); a TorqueActuator applies +torque to bodyA and −torque to
///   bodyB, about `axis` (ground frame if torque_is_global, else bodyA's frame);
/// - 1.x kinds are renamed: GeneralizedForce → CoordinateActuator, Force → PointActuator,
///   Torque → TorqueActuator; in documents older than version 10905 (a 1.x file has no
///   `<OpenSimDocument>`), a PointActuator takes body_B, point_B and −direction_A with
///   force_is_global true (unless written), and a TorqueActuator takes bodyA = body_B, bodyB = body_A,
///   axis = −direction_A. Elements OpenSim then ignores (body_A, point_A, min_force, max_force) are
///   reported in `ActuatorSet::warnings`.
/// - disabled actuators (`isDisabled` true, 4.x `appliesForce` false) are kept, flagged.

#include "stance/io/detail/xml.hpp"
#include "stance/io/file_error.hpp"
#include "stance/model/model.hpp"

#include <Eigen/Core>

#include <initializer_list>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace stance::io {

enum class ActuatorKind { Coordinate, Point, Torque };

inline const char* to_string(ActuatorKind kind) {
  switch (kind) {
    case ActuatorKind::Coordinate: return "CoordinateActuator";
    case ActuatorKind::Point: return "PointActuator";
    case ActuatorKind::Torque: return "TorqueActuator";
  }
  return "?";
}

/// One actuator. Fields of the other kinds keep their defaults.
struct ActuatorSpec {
  ActuatorKind kind = ActuatorKind::Coordinate;
  /// The element as written (e.g. "GeneralizedForce" for a 1.x CoordinateActuator).
  std::string element;
  std::string name;
  /// False when disabled (`isDisabled` true, or 4.x `appliesForce` false).
  bool applies_force = true;
  /// N for Coordinate on a translational coordinate and for Point; N·m for rotations and Torque.
  double optimal_force = 1.0;
  double min_control = -std::numeric_limits<double>::infinity();
  double max_control = std::numeric_limits<double>::infinity();

  /// CoordinateActuator: the coordinate's name.
  std::string coordinate;

  /// PointActuator: the body pushed (a body name; 4.x paths are reduced to the name).
  std::string body;
  /// PointActuator: point of application (m), in `body`'s frame unless `point_is_global` (ground).
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  bool point_is_global = false;
  /// PointActuator: force direction as written (OpenSim uses its unit vector), in `body`'s frame unless
  /// `force_is_global` (ground).
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  bool force_is_global = false;

  /// TorqueActuator: +torque on `body_a`, −torque on `body_b` (body names).
  std::string body_a, body_b;
  /// TorqueActuator: axis as written (OpenSim uses its unit vector), in ground if `torque_is_global`,
  /// else in `body_a`'s frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  bool torque_is_global = true;

  /// Where the element starts in the file.
  int line = 0;
  int column = 0;
};

/// A force of the set that is not one of the three actuator kinds.
struct SkippedForce {
  std::string name;
  /// The element, e.g. "Thelen2003Muscle".
  std::string kind;
  int line = 0;
  int column = 0;
};

struct ActuatorSet {
  std::string file;
  /// The name of the `<ForceSet>` (or `<ActuatorSet>`).
  std::string name;
  /// In file order (OpenSim's order).
  std::vector<ActuatorSpec> actuators;
  std::vector<SkippedForce> skipped;
  /// Content read but not used, e.g. the 1.x elements OpenSim ignores (see the top of this header).
  std::vector<std::string> warnings;

  /// @throws FileError naming the file and the actuator when there is none of that name.
  const ActuatorSpec& find(const std::string& actuator) const {
    for (const ActuatorSpec& a : actuators)
      if (a.name == actuator) return a;
    fail_at(FileLocation{file}, "no actuator named '", actuator, "' among the ", actuators.size(), " actuators");
  }
};

namespace detail::xml {

/// OpenSim's XMLDocument version in which 1.x Force/Torque properties were renamed.
inline constexpr int kActuatorRenameVersion = 10905;

/// Reads the properties of one actuator object, tracking which child elements were used.
class ActuatorReader {
 public:
  ActuatorReader(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                 std::string kind)
      : file_(file), defaults_(defaults), object_(object), kind_(std::move(kind)) {}

  /// The object's element for the first of `names` it has (1.x names first, the current name last),
  /// else the `<defaults>` object's element for the current name, else null.
  pugi::xml_node get(std::initializer_list<const char*> names) {
    for (const char* n : names) {
      const pugi::xml_node own = unique_child(file_, object_, n);
      if (own) {
        used_.insert(n);
        return own;
      }
    }
    return defaults_.of_kind(file_, kind_, *(names.end() - 1));
  }
  double number(std::initializer_list<const char*> names, double fallback) {
    const pugi::xml_node e = get(names);
    return e ? parse_double(file_, e) : fallback;
  }
  double finite(std::initializer_list<const char*> names, double fallback) {
    const pugi::xml_node e = get(names);
    return e ? parse_finite(file_, e) : fallback;
  }
  bool flag(std::initializer_list<const char*> names, bool fallback) {
    const pugi::xml_node e = get(names);
    return e ? parse_bool(file_, e) : fallback;
  }
  Eigen::Vector3d vec3(std::initializer_list<const char*> names, const Eigen::Vector3d& fallback) {
    const pugi::xml_node e = get(names);
    return e ? parse_vec3(file_, e) : fallback;
  }
  std::string text(std::initializer_list<const char*> names) {
    const pugi::xml_node e = get(names);
    return e ? text_of(e) : std::string();
  }
  /// Child elements that were not read, in file order.
  std::vector<std::string> unused() const {
    std::vector<std::string> out;
    for (const pugi::xml_node& c : element_children(object_))
      if (used_.count(c.name()) == 0) out.push_back(c.name());
    return out;
  }

 private:
  const XmlFile& file_;
  const Defaults& defaults_;
  pugi::xml_node object_;
  std::string kind_;
  std::set<std::string> used_;
};

inline ActuatorSpec read_actuator(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& e,
                                  ActuatorKind kind, std::vector<std::string>& warnings) {
  ActuatorSpec a;
  a.kind = kind;
  a.element = e.name();
  a.name = name_of(e);
  const FileLocation at = file.where(e);
  a.line = at.line;
  a.column = at.column;
  if (a.name.empty()) fail_at(at, "<", e.name(), "> without a name");
  const bool legacy = file.version() < kActuatorRenameVersion;
  ActuatorReader r(file, defaults, e, to_string(kind));

  if (const pugi::xml_node applies = r.get({"appliesForce"}))
    a.applies_force = parse_bool(file, applies);
  else if (const pugi::xml_node disabled = r.get({"isDisabled"}))
    a.applies_force = !parse_bool(file, disabled);
  a.optimal_force = r.finite({"optimal_force"}, a.optimal_force);
  a.min_control = r.number({"min_control"}, a.min_control);
  a.max_control = r.number({"max_control"}, a.max_control);
  if (a.min_control > a.max_control)
    fail_at(at, describe(e), ": min_control ", a.min_control, " > max_control ", a.max_control);

  switch (kind) {
    case ActuatorKind::Coordinate:
      a.coordinate = r.text({"coordinate"});
      if (a.coordinate.empty()) fail_at(at, describe(e), " has no <coordinate>");
      break;
    case ActuatorKind::Point:
      if (legacy) {
        // OpenSim renames body_B → body, point_B → point, direction_A → direction, makes
        // force_is_global true unless the element says otherwise, and negates the direction read (the
        // 1.x Force pushed body A along direction_A and body B the opposite way).
        a.body = body_name(r.text({"body_B", "body"}));
        a.point = r.vec3({"point_B", "point"}, a.point);
        a.direction = -r.vec3({"direction_A", "direction"}, a.direction);
        a.point_is_global = r.flag({"point_is_global"}, a.point_is_global);
        a.force_is_global = r.flag({"force_is_global"}, true);
      } else {
        a.body = body_name(r.text({"body"}));
        a.point = r.vec3({"point"}, a.point);
        a.point_is_global = r.flag({"point_is_global"}, a.point_is_global);
        a.direction = r.vec3({"direction"}, a.direction);
        a.force_is_global = r.flag({"force_is_global"}, a.force_is_global);
      }
      if (a.body.empty()) fail_at(at, describe(e), " has no <body>");
      if (a.direction.norm() == 0.0) fail_at(at, describe(e), ": <direction> is the zero vector");
      break;
    case ActuatorKind::Torque:
      if (legacy) {
        a.body_a = body_name(r.text({"body_B", "bodyA"}));
        a.body_b = body_name(r.text({"body_A", "bodyB"}));
        a.axis = -r.vec3({"direction_A", "axis"}, a.axis);
      } else {
        a.body_a = body_name(r.text({"bodyA"}));
        a.body_b = body_name(r.text({"bodyB"}));
        a.axis = r.vec3({"axis"}, a.axis);
      }
      a.torque_is_global = r.flag({"torque_is_global"}, a.torque_is_global);
      if (a.body_a.empty()) fail_at(at, describe(e), " has no <bodyA>");
      if (a.axis.norm() == 0.0) fail_at(at, describe(e), ": <axis> is the zero vector");
      break;
  }
  const std::vector<std::string> unused = r.unused();
  if (!unused.empty()) {
    std::string list;
    for (const std::string& u : unused) list += (list.empty() ? "<" : ", <") + u + ">";
    warnings.push_back(stance::detail::concat(to_string(at), ": ", describe(e), ": ", list, " not used (not properties of ",
                              to_string(kind), "; OpenSim ignores them too)"));
  }
  return a;
}

/// The actuator kind of an element name, including the 1.x names OpenSim renames; false otherwise.
inline bool actuator_kind(const std::string& element, ActuatorKind& kind) {
  if (element == "CoordinateActuator" || element == "GeneralizedForce") {
    kind = ActuatorKind::Coordinate;
  } else if (element == "PointActuator" || element == "Force") {
    kind = ActuatorKind::Point;
  } else if (element == "TorqueActuator" || element == "Torque") {
    kind = ActuatorKind::Torque;
  } else {
    return false;
  }
  return true;
}

inline bool has_coordinate(const Model<double>& model, const std::string& name) {
  for (const Coordinate<double>& c : model.coordinates())
    if (c.name == name) return true;
  return false;
}

inline bool has_body(const Model<double>& model, const std::string& name) {
  for (const Body<double>& b : model.bodies())
    if (b.name == name) return true;
  return false;
}

}  // namespace detail::xml

/// Reads the actuators of a `<ForceSet>` (or 1.x `<ActuatorSet>`) file, or of the `<ForceSet>` of a
/// `<Model>` (an `.osim` file; a model without a ForceSet gives an empty set).
/// @throws FileError at file:line:column for unreadable or malformed XML, a top object that is none of
///         those, an actuator without a name, coordinate, body or bodyA, a non-numeric value, a vector
///         that is not three finite numbers or is zero, min_control > max_control, a repeated element,
///         and two forces of one name.
inline ActuatorSet read_actuators(const std::string& path);

/// Reads the text of an actuator file or model held in memory; `read_actuators` reads a file through
/// it. `path` is what messages and `ActuatorSet::file` call the text.
/// @throws FileError as `read_actuators`, except for the file's own opening and reading.
inline ActuatorSet read_actuators_text(std::string_view text, const std::string& path);

namespace detail::xml {

inline ActuatorSet read_actuators(const XmlFile& file) {
  const std::string& path = file.path();
  const pugi::xml_node root = file.data_root();
  const std::string_view root_kind = root.name();
  pugi::xml_node set;
  if (root_kind == "ForceSet" || root_kind == "ActuatorSet") {
    set = root;
  } else if (root_kind == "Model") {
    set = detail::xml::unique_child(file, root, "ForceSet");
  } else {
    fail_at(file.where(root), "expected a <ForceSet>, <ActuatorSet> or <Model> document, found <", root.name(), ">");
  }
  const detail::xml::Defaults defaults(file);
  ActuatorSet out;
  out.file = path;
  out.name = set ? detail::xml::name_of(set) : std::string();
  std::vector<std::pair<std::string, int>> seen;  // name, line
  for (const pugi::xml_node& e : detail::xml::element_children(detail::xml::unique_child(file, set, "objects"))) {
    const std::string name = detail::xml::name_of(e);
    for (const auto& [other, line] : seen)
      if (!name.empty() && other == name)
        fail_at(file.where(e), "a second force named '", name, "' (the first is at line ", line, ")");
    ActuatorKind kind{};
    if (detail::xml::actuator_kind(e.name(), kind)) {
      out.actuators.push_back(detail::xml::read_actuator(file, defaults, e, kind, out.warnings));
    } else {
      const FileLocation at = file.where(e);
      out.skipped.push_back(SkippedForce{name, e.name(), at.line, at.column});
    }
    seen.emplace_back(name, file.where(e).line);
  }
  return out;
}

}  // namespace detail::xml

inline ActuatorSet read_actuators(const std::string& path) {
  return detail::xml::read_actuators(detail::xml::XmlFile(path));
}

inline ActuatorSet read_actuators_text(std::string_view text, const std::string& path) {
  return detail::xml::read_actuators(detail::xml::XmlFile(detail::xml::FromText{}, path, std::string(text)));
}

/// Checks every coordinate and body the actuators name against `model`.
/// @throws FileError at the actuator's line naming the unknown coordinate or body (an empty bodyB
///         too: OpenSim 4 requires both bodies of a TorqueActuator).
inline void check_against_model(const ActuatorSet& set, const Model<double>& model) {
  for (const ActuatorSpec& a : set.actuators) {
    const FileLocation at{set.file, a.line, a.column};
    const std::string who = stance::detail::concat(to_string(a.kind), " '", a.name, "'");
    switch (a.kind) {
      case ActuatorKind::Coordinate:
        if (!detail::xml::has_coordinate(model, a.coordinate))
          fail_at(at, who, ": coordinate '", a.coordinate, "' is not a coordinate of model '", model.name(), "'");
        break;
      case ActuatorKind::Point:
        if (!detail::xml::has_body(model, a.body))
          fail_at(at, who, ": body '", a.body, "' is not a body of model '", model.name(), "'");
        break;
      case ActuatorKind::Torque:
        if (!detail::xml::has_body(model, a.body_a))
          fail_at(at, who, ": bodyA '", a.body_a, "' is not a body of model '", model.name(), "'");
        if (!detail::xml::has_body(model, a.body_b))
          fail_at(at, who, ": bodyB '", a.body_b, "' is not a body of model '", model.name(), "'");
        break;
    }
  }
}

}  // namespace stance::io
