#pragma once
/// Reader of OpenSim model files (.osim): bodies, joints, coordinates, coordinate functions, gravity
/// and coordinate couplers, from the four XML layouts found in practice (docs/design.md#files):
/// - Version 20302 (OpenSim 2.x) and 30000 (3.x): each <Body> of the <BodySet> nests its joint
///   (<Joint><CustomJoint|PinJoint|...>) with <parent_body>, <location_in_parent>,
///   <orientation_in_parent>, <location>, <orientation> and a <CoordinateSet>; the ground body has an
///   empty <Joint/>.
/// - Version 30516 (4.0 pre-release) and 40000 (4.x): a separate <Ground>, and a <JointSet> whose joints
///   name a parent and a child frame (<socket_parent_frame>, or <socket_parent_frame_connectee_name> in
///   30516) by its component path: a body, ground, or a <PhysicalOffsetFrame>, either of the joint's
///   <frames> or in the <components> of a body, of ground, of the model or of another offset frame
///   (`/bodyset/femur_r/knee_frame`, `/some_frame`), offset frames chained on offset frames included.
///   A path that names nothing the reader knows as a frame is refused, naming the path and its line.
///
/// Mapping to stance (the one `include/stance/samples/reference_gait_model.hpp` states): the pose of the parent-side
/// joint frame in the parent body → X_PF, of the child-side frame in the child body → X_BM, orientations
/// are body-fixed X-Y-Z angles (rad); TransformAxis rotation1..3 / translation1..3 → axes[0..5], each
/// with the index of its coordinate within the joint (−1 when <coordinates> is empty). Functions:
/// Constant, LinearFunction (slope intercept), PolynomialFunction (highest power first, as OpenSim's
/// documentation states), SimmSpline and NaturalCubicSpline (both → `simm_spline`: OpenSim's class
/// named NaturalCubicSpline fits the same end conditions as SimmSpline, not a natural spline),
/// MultiplierFunction (scale × inner). Joint kinds: CustomJoint, and the special cases as OpenSim
/// defines them: PinJoint (rotation about the joint frame's Z), SliderJoint (translation along X),
/// UniversalJoint (X then Y), BallJoint and GimbalJoint (body-fixed X-Y-Z), PlanarJoint (rz, tx, ty),
/// FreeJoint (rx ry rz tx ty tz), WeldJoint.
///
/// The coordinates come in q in the file's joint order, each joint's in its own order; a file that
/// lists a child before its parent is put in parent-first order (the order that differs least from
/// the file's). Each coordinate's <default_speed_value> (the one spelling of OpenSim 2.x, 3.x and 4.x)
/// is kept in `OsimModel::default_speed`, since stance's `Coordinate` has no default speed.
///
/// The path of every ForceSet element that has a <GeometryPath> (muscles and other path actuators) is
/// read into `OsimModel::muscles` (io/osim/paths.hpp) and listed in `OsimReport::paths_read`; their
/// force parameters are not read here. The wrap objects of ground and the bodies are read into
/// `OsimModel::wrap_objects` (io/osim/wrap_objects.hpp) and the muscles' PathWraps resolved to them;
/// a PathWrap over an unknown object, or over one of a kind stance cannot wrap over, is an error.
/// Everything else the reader does not turn into model content
/// (forces without a path, markers, other wrap object kinds, contact geometry, controllers, probes, constraints
/// other than couplers, offset frames no joint uses) is listed in `OsimReport::skipped`; what it models differently from OpenSim (clamped or
/// prescribed coordinates, motion types, ...) is said in `OsimReport::warnings`. Two changes to the
/// model are made, each with a warning:
/// - A 4.x body that is the child of no joint is connected to ground by a FreeJoint
///   `free_<body>` with coordinates `free_<body>_coord_0..5`, as OpenSim 4 does (its multibody graph
///   makes such a body a base body; Model adds the FreeJoint of that name).
/// - An inertia whose principal moments break the triangle inequality (OpenSim uses such an inertia
///   as it is; stance's model builder refuses it) is handled as `OsimOptions::nonphysical_inertia`
///   says, each change listed in `OsimReport::inertia_changes`.
///
/// Its parts: io/osim/report.hpp (what reading returns), io/osim/frames.hpp (offset frames and
/// component paths), io/osim/functions.hpp (coordinate functions), io/osim/joints.hpp (joint records
/// and kinds); this header holds the reader that walks the document.

#include "stance/io/detail/osim_xml.hpp"
#include "stance/io/osim/frames.hpp"
#include "stance/io/osim/functions.hpp"
#include "stance/io/osim/joints.hpp"
#include "stance/io/osim/paths.hpp"
#include "stance/io/osim/report.hpp"
#include "stance/io/osim/wrap_objects.hpp"
#include "stance/model/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace stance::io {

/// Reads an OpenSim model file (Version 20302, 30000, 30516 or 40000 layouts; see the header comment).
/// Units are the file's: m, kg, kg·m², rad.
/// @throws FileError (message `file:line:column: what`) when the file cannot be read, is not
///         well-formed XML, lacks a required element (naming the body or joint), names an unknown or
///         duplicate body, joint, frame or coordinate, has a cycle of joints or (2.x/3.x) a body
///         without a joint, has a 4.x massless body that no joint connects, a joint socket whose path
///         names no body, ground or offset frame (naming the path), a <Body> or joint among
///         <components>, holds text that is not a number where one is needed, uses a joint kind or
///         function kind stance does not support (naming it, the joint and the axis), gives a spline
///         whose x and y differ in length, an inertia that breaks the triangle inequality under
///         `NonphysicalInertia::Reject`, a wrap object read_wrap_objects refuses (bad quadrant,
///         non-positive size, duplicate name), or a PathWrap that resolve_path_wraps refuses.
inline OsimModel read_osim(const std::string& path, const OsimOptions& options = OsimOptions());

/// Reads the text of an OpenSim model file held in memory; `read_osim` reads a file through it.
/// `path` is what messages call the text.
/// @throws FileError as `read_osim`, except for the file's own opening and reading.
inline OsimModel read_osim_text(std::string_view text, const std::string& path,
                                const OsimOptions& options = OsimOptions());

namespace detail::osim {


struct BodyRecord {
  std::string name;
  pugi::xml_node node;
  MassProperties<double> mass;
};

/// A number with the digits that give it back exactly (17 significant), for values quoted from a file.
inline std::string number_text(double x) {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  out << x;
  return out.str();
}

/// The six numbers of an inertia in OpenSim's order Ixx Iyy Izz Ixy Ixz Iyz.
inline std::array<double, 6> inertia_six(const Eigen::Matrix3d& I) {
  return {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
}

inline std::string six_text(const std::array<double, 6>& v) {
  std::string out;
  for (double x : v) out += (out.empty() ? "" : " ") + number_text(x);
  return out;
}

inline const char* policy_name(NonphysicalInertia p) {
  switch (p) {
    case NonphysicalInertia::Nearest: return "nearest";
    case NonphysicalInertia::Sphere: return "sphere";
    case NonphysicalInertia::Reject: return "reject";
  }
  return "?";
}

class Reader {
 public:
  Reader(const XmlFile& file, int version, const OsimOptions& options) : text_(file), options_(options) {
    report_.version = version;
  }

  OsimModel read(const pugi::xml_node& model_el) {
    model_el_ = model_el;
    text_.use_defaults(child(model_el, "defaults"));
    model_name_ = name_of(model_el).empty() ? std::string("model") : name_of(model_el);
    const pugi::xml_node body_set = text_.required(model_el, "BodySet", "model " + single_quoted(model_name_));
    if (child(model_el, "JointSet")) {
      read_ground_4x(child(model_el, "Ground"));
      read_bodies(body_set, false);
      reject_body_called_ground();
      read_component_frames(child(model_el, "components"), {std::string()}, "components", 0);
      read_joint_set(child(model_el, "JointSet"));
      add_free_joints();
      list_unused_frames();
    } else {
      read_bodies(body_set, true);
      reject_body_called_ground();
      for (const pugi::xml_node& c : child_elements(child(model_el, "components"))) {
        reject_tree_component(c, "components");
        skip(c, "components");
      }
    }
    check_units();
    OsimModel out;
    out.model = build();
    out.default_speed = Eigen::VectorXd::Zero(out.model.nq());
    std::string moving;
    int n_moving = 0;
    for (int i = 0; i < out.model.nq(); ++i) {
      const std::string& name = out.model.coordinate(i).name;
      out.default_speed(i) = default_speeds_.at(name);
      if (out.default_speed(i) != 0.0) {
        moving += (moving.empty() ? "" : ", ") + name + " " + number_text(out.default_speed(i));
        ++n_moving;
      }
    }
    if (n_moving > 0)
      warn(n_moving, " coordinate(s) have a nonzero <default_speed_value> (", moving,
           "); stance's model keeps no default speed: they are in OsimModel::default_speed");
    out.couplers = read_constraints(child(model_el, "ConstraintSet"), out.model);
    out.muscles = read_paths(child(model_el, "ForceSet"), out.model);
    read_wraps(model_el, out);
    out.prescribed = std::move(prescribed_);
    list_other_model_elements();
    if (!clamped_.empty()) {
      std::string names;
      for (const std::string& n : clamped_) names += (names.empty() ? "" : ", ") + n;
      warn(clamped_.size(), " coordinate(s) are clamped to their range in the file; stance does not clamp: ", names);
    }
    out.report = std::move(report_);
    return out;
  }

 private:
  template <class... Parts> void warn(const Parts&... parts) {
    report_.warnings.push_back(stance::detail::concat(parts...));
  }

  void skip(const pugi::xml_node& element, const std::string& where) {
    report_.skipped.push_back(SkippedElement{element.name(), name_of(element), where, text_.at(element).line});
  }

  /// The wrap objects (io/osim/wrap_objects.hpp): elements of a kind stance does not read are listed
  /// as skipped; each muscle's PathWraps are resolved to them.
  void read_wraps(const pugi::xml_node& model_el, OsimModel& out) {
    OsimWrapObjects wraps = read_wrap_objects(text_, model_el);
    for (const SkippedElement& s : wraps.skipped) report_.skipped.push_back(s);
    for (muscle::WrapObject<double>& o : wraps.objects)
      if (o.body == ground_name_) o.body = "ground";  // stance's name for ground
    resolve_wrap_bodies(wraps, out.model);
    for (OsimMuscle& m : out.muscles) resolve_path_wraps(wraps, m.name, m.path);
    out.wrap_objects = std::move(wraps.objects);
  }


  // ---- bodies -------------------------------------------------------------------------------------

  /// Mass properties; <mass> is required except for the ground body of a 2.x/3.x file.
  MassProperties<double> read_mass(const pugi::xml_node& body_el, const std::string& owner, bool ground) const {
    const double mass = ground ? text_.scalar_or(body_el, "mass", owner, 0.0)
                               : text_.scalar(text_.required(body_el, "mass", owner), owner);
    const Eigen::Vector3d com = text_.vec3_or(body_el, "mass_center", owner);
    std::array<double, 6> I{};  // Ixx Iyy Izz Ixy Ixz Iyz, about the mass centre
    if (const pugi::xml_node inertia = text_.property(body_el, "inertia")) {
      const std::vector<double> v = text_.numbers(inertia, owner, std::size_t(6));
      for (std::size_t i = 0; i < 6; ++i) I[i] = v[i];
    } else {
      const char* names[6] = {"inertia_xx", "inertia_yy", "inertia_zz", "inertia_xy", "inertia_xz", "inertia_yz"};
      for (std::size_t i = 0; i < 6; ++i) I[i] = text_.scalar_or(body_el, names[i], owner, 0.0);
    }
    return MassProperties<double>::from_moments(mass, com, I[0], I[1], I[2], I[3], I[4], I[5]);
  }

  /// Principal moments that break the triangle inequality (a + b < c) belong to no rigid body, and
  /// the model builder refuses them, but OpenSim does not check, and published models have them (the
  /// toes of the Rajagopal 2016 model: 0.000121, 0.000242, 0.00121 kg·m²). Such an inertia is handled
  /// as `options_.nonphysical_inertia` says (see `NonphysicalInertia`), and the change is reported. The
  /// tolerance is the builder's; inertias the builder refuses for other reasons are left to it.
  void apply_inertia_policy(MassProperties<double>& m, const std::string& body, const pugi::xml_node& node) {
    const Eigen::Matrix3d I = 0.5 * (m.I_Bcm_B + m.I_Bcm_B.transpose());
    const double tol = 1e-12 * std::max(1.0, I.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    const Eigen::Vector3d file = eig.eigenvalues();                      // ascending
    if (file.minCoeff() < -tol || file(0) + file(1) >= file(2) - tol) return;  // fine, or refused by the builder
    InertiaChange change;
    change.body = body;
    change.line = text_.at(node).line;
    change.policy = options_.nonphysical_inertia;
    change.file = inertia_six(m.I_Bcm_B);
    const std::string principal =
        number_text(file(0)) + ", " + number_text(file(1)) + ", " + number_text(file(2));
    if (change.policy == NonphysicalInertia::Reject)
      fail_at(text_.at(node), "body ", single_quoted(body), ": inertia (Ixx Iyy Izz Ixy Ixz Iyz) ", six_text(change.file),
              " kg·m² has principal moments ", principal,
              ", which break the triangle inequality; OpenSim uses them as they are, stance's model builder refuses "
              "them (the reader's NonphysicalInertia::Nearest or ::Sphere substitutes a physical inertia)");
    if (change.policy == NonphysicalInertia::Sphere) {
      const double moment = Eigen::Vector3d(I(0, 0), I(1, 1), I(2, 2)).norm() / std::sqrt(3.0);
      m.I_Bcm_B = moment * Eigen::Matrix3d::Identity();
    } else {
      const double d = (file(2) - file(0) - file(1)) / 3.0;
      const Eigen::Vector3d e = file + Eigen::Vector3d(d, d, -d);
      m.I_Bcm_B = eig.eigenvectors() * e.asDiagonal() * eig.eigenvectors().transpose();
      m.I_Bcm_B = 0.5 * (m.I_Bcm_B + m.I_Bcm_B.transpose()).eval();
    }
    change.used = inertia_six(m.I_Bcm_B);
    warn("body ", single_quoted(body), " (line ", change.line, "): inertia (Ixx Iyy Izz Ixy Ixz Iyz) ",
         six_text(change.file), " kg·m² in the file has principal moments ", principal,
         ", which break the triangle inequality (no rigid body has them; OpenSim uses them as they are, stance's "
         "model builder refuses them); policy ",
         policy_name(change.policy), ": stance uses ", six_text(change.used), " kg·m²");
    report_.inertia_changes.push_back(change);
  }

  void register_body_name(const std::string& name, const pugi::xml_node& node) {
    if (name.empty()) fail_at(text_.at(node), "a <", node.name(), "> has no name");
    const auto it = body_lines_.find(name);
    if (it != body_lines_.end())
      fail_at(text_.at(node), "duplicate body name ", single_quoted(name), " (first at line ", it->second, ")");
    body_lines_[name] = text_.at(node).line;
  }

  /// stance's model calls ground "ground": a body of that name beside a ground called otherwise would
  /// be taken for ground by every joint that names it (in a 2.x/3.x file it made joint_order loop
  /// without end, allocating until memory ran out).
  void reject_body_called_ground() const {
    for (const BodyRecord& b : bodies_)
      if (b.name == "ground")
        fail_at(text_.at(b.node), "body 'ground' is not the ground of this model (ground is ",
                single_quoted(ground_name_), "), and stance calls ground 'ground': the body needs another name");
  }

  void read_ground_4x(const pugi::xml_node& ground) {
    ground_name_ = ground && !name_of(ground).empty() ? name_of(ground) : std::string("ground");
    if (ground) {
      register_body_name(ground_name_, ground);
      std::vector<std::string> paths{"/ground"};
      if (ground_name_ != "ground") paths.push_back("/" + ground_name_);
      read_component_frames(child(ground, "components"), paths, "Ground/components", 0);
    } else {
      body_lines_[ground_name_] = 0;
    }
  }

  /// Reads the bodies; with `nested_joints` (2.x/3.x) also each body's joint, and finds ground as the
  /// one body without a joint.
  void read_bodies(const pugi::xml_node& body_set, bool nested_joints) {
    std::vector<pugi::xml_node> jointless;
    for (const pugi::xml_node& body_el : child(body_set, "objects").children("Body")) {
      const std::string name = name_of(body_el);
      register_body_name(name, body_el);
      const std::string owner = "body " + single_quoted(name);
      const std::string where = "BodySet/" + name;
      if (nested_joints) {
        for (const pugi::xml_node& c : child_elements(child(body_el, "components"))) skip(c, where + "/components");
      } else {  // 4.x paths; the 30516 pre-release left the set out
        read_component_frames(child(body_el, "components"), {"/bodyset/" + name, "/" + name}, where + "/components", 0);
      }
      const std::vector<pugi::xml_node> joint_els = child_elements(child(body_el, "Joint"));
      BodyRecord body{name, body_el, read_mass(body_el, owner, nested_joints && joint_els.empty())};
      apply_inertia_policy(body.mass, name, body_el);
      if (nested_joints) {
        if (joint_els.size() > 1)
          fail_at(text_.at(joint_els[1]), owner, ": <Joint> holds ", joint_els.size(), " joints, expected one");
        if (joint_els.empty()) {
          jointless.push_back(body_el);
          bodies_.push_back(std::move(body));
          continue;
        }
        joints_.push_back(read_nested_joint(joint_els[0], name));
      }
      bodies_.push_back(std::move(body));
    }
    if (!nested_joints) return;
    // Ground is the body without a joint; OpenSim 2.x/3.x files call it "ground".
    if (jointless.empty()) fail_at(text_.at(body_set), "no ground body: every <Body> has a joint");
    std::size_t ground = 0;
    for (std::size_t i = 0; i < jointless.size(); ++i)
      if (name_of(jointless[i]) == "ground") ground = i;
    for (std::size_t i = 0; i < jointless.size(); ++i)
      if (i != ground)
        fail_at(text_.at(jointless[i]), "body ", single_quoted(name_of(jointless[i])),
                " has no joint; only the ground body may have none (ground is ", single_quoted(name_of(jointless[ground])),
                ")");
    ground_name_ = name_of(jointless[ground]);
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      if (bodies_[i].name != ground_name_) continue;
      if (bodies_[i].mass.mass != 0.0)
        warn("ground body ", single_quoted(ground_name_), " has mass ", bodies_[i].mass.mass,
             " kg in the file; ground has none");
      bodies_.erase(bodies_.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
    if (ground_name_ != "ground") warn("ground body ", single_quoted(ground_name_), " is called 'ground' in the model");
    // Parents could only be checked once every body was known.
    for (JointRecord& j : joints_) {
      if (j.parent == ground_name_) {
        j.parent = "ground";
      } else if (!body_lines_.count(j.parent)) {
        fail_at(text_.at(j.parent_node), "joint ", single_quoted(j.name), ": unknown parent body ", single_quoted(j.parent));
      }
    }
  }

  // ---- coordinates --------------------------------------------------------------------------------

  CoordinateRecord read_coordinate(const pugi::xml_node& el, const std::string& joint) const {
    CoordinateRecord c;
    c.name = name_of(el);
    c.node = el;
    if (c.name.empty()) fail_at(text_.at(el), "joint ", single_quoted(joint), ": a <Coordinate> has no name");
    const std::string owner = "coordinate " + single_quoted(c.name) + " of joint " + single_quoted(joint);
    c.default_value = text_.scalar_or(el, "default_value", owner, 0.0);
    c.default_speed = text_.scalar_or(el, "default_speed_value", owner, 0.0);
    if (const pugi::xml_node range = text_.property(el, "range")) {
      const std::vector<double> r = text_.numbers(range, owner, std::size_t(2), true);
      if (r[0] > r[1]) fail_at(text_.at(range), owner, ": <range> ", r[0], " ", r[1], " is empty (min > max)");
      c.range_min = r[0];
      c.range_max = r[1];
    }
    c.locked = text_.boolean_or(el, "locked", owner, false);
    c.clamped = text_.boolean_or(el, "clamped", owner, false);
    // 2.x files have no <prescribed> flag: a prescribed_function with content is what prescribes.
    const std::vector<pugi::xml_node> functions = child_elements(text_.property(el, "prescribed_function"));
    if (functions.size() > 1)
      fail_at(text_.at(functions[1]), owner, ": <prescribed_function> holds ", functions.size(), " functions, expected one");
    const pugi::xml_node prescribed = text_.property(el, "prescribed");
    c.prescribed = prescribed ? text_.boolean(prescribed, owner) : !functions.empty();
    if (c.prescribed && functions.empty())
      fail_at(text_.at(prescribed), owner, ": <prescribed> is true but <prescribed_function> holds no function of time");
    if (!functions.empty()) c.prescribed_function = functions[0];
    c.motion_type = lower(trim(element_text(text_.property(el, "motion_type"))));
    return c;
  }

  /// 4.x <coordinates>, or 2.x/3.x <CoordinateSet><objects>.
  std::vector<CoordinateRecord> read_coordinates(const pugi::xml_node& joint_el, const std::string& joint) {
    pugi::xml_node list = child(joint_el, "coordinates");
    if (!list) list = child(child(joint_el, "CoordinateSet"), "objects");
    std::vector<CoordinateRecord> out;
    for (const pugi::xml_node& el : list.children("Coordinate")) {
      CoordinateRecord c = read_coordinate(el, joint);
      const auto it = coordinate_lines_.find(c.name);
      if (it != coordinate_lines_.end())
        fail_at(text_.at(el), "joint ", single_quoted(joint), ": duplicate coordinate name ", single_quoted(c.name),
                " (first at line ", it->second, ")");
      coordinate_lines_[c.name] = text_.at(el).line;
      out.push_back(std::move(c));
    }
    return out;
  }

  // ---- joints -------------------------------------------------------------------------------------

  void register_joint_name(const std::string& name, const pugi::xml_node& el) {
    if (name.empty()) fail_at(text_.at(el), "a <", el.name(), "> has no name");
    const auto it = joint_lines_.find(name);
    if (it != joint_lines_.end())
      fail_at(text_.at(el), "duplicate joint name ", single_quoted(name), " (first at line ", it->second, ")");
    joint_lines_[name] = text_.at(el).line;
  }

  JointRecord read_nested_joint(const pugi::xml_node& el, const std::string& child_body) {
    JointRecord j;
    j.name = name_of(el);
    j.kind = el.name();
    j.node = el;
    register_joint_name(j.name, el);
    const std::string owner = "joint " + single_quoted(j.name);
    j.parent_node = text_.required(el, "parent_body", owner);
    j.parent = text_.required_text(el, "parent_body", owner);
    j.child = child_body;
    if (text_.boolean_or(el, "reverse", owner, false))
      fail_at(text_.at(text_.property(el, "reverse")), owner,
              ": <reverse> is true; stance builds every joint from parent to child and does not read reversed joints");
    j.X_PF =
        frame_from(text_.vec3_or(el, "location_in_parent", owner), text_.vec3_or(el, "orientation_in_parent", owner));
    j.X_BM = frame_from(text_.vec3_or(el, "location", owner), text_.vec3_or(el, "orientation", owner));
    j.coordinates = read_coordinates(el, j.name);
    return j;
  }

  /// The connectee path of a 4.x socket, in either spelling (40000 or the 30516 pre-release).
  pugi::xml_node socket(const pugi::xml_node& el, const char* name) const {
    const std::string s(name);
    for (const std::string& n : {"socket_" + s, "socket_" + s + "_connectee_name", s})
      if (const pugi::xml_node e = child(el, n.c_str())) return e;
    return pugi::xml_node();
  }

  /// Absolute paths a 4.x component of joint `joint` may have: OpenSim 4.0 puts joints under
  /// /jointset; the 30516 pre-release resolved its relative paths from the model without the set.
  std::vector<std::string> joint_bases(const std::string& joint) const {
    if (report_.version >= 40000) return {"/jointset/" + joint, "/" + joint};
    return {"/" + joint, "/jointset/" + joint};
  }

  /// A <PhysicalOffsetFrame>'s own content: its parent socket and its pose in the parent frame.
  FrameRecord read_offset_frame(const pugi::xml_node& f, const std::string& owner) const {
    FrameRecord fr;
    fr.name = name_of(f);
    fr.owner = owner;
    fr.node = f;
    fr.socket_node = socket(f, "parent");
    if (!fr.socket_node) fail_at(text_.at(f), fr.owner, ": missing <socket_parent>");
    fr.X_parent = frame_from(text_.vec3_or(f, "translation", fr.owner), text_.vec3_or(f, "orientation", fr.owner));
    return fr;
  }

  /// Registers a frame under its paths (`fr.bases`). A path that two frames claim is refused when it is
  /// the primary path (bases[0]) of both; a clash with an alias (the 30516 spellings) makes the path
  /// ambiguous, refused only if a socket names it.
  void add_frame(FrameRecord fr) {
    const std::size_t index = frames_.size();
    for (std::size_t k = 0; k < fr.bases.size(); ++k) {
      const auto [it, inserted] = frame_paths_.emplace(fr.bases[k], index);
      if (inserted || it->second == index) continue;
      const FrameRecord& other = frames_[it->second];
      if (k == 0 && other.bases[0] == fr.bases[0])
        fail_at(text_.at(fr.node), fr.owner, ": a second frame at the path ", single_quoted(fr.bases[0]), " (first at line ",
                text_.at(other.node).line, ")");
      ambiguous_paths_.insert(fr.bases[k]);
    }
    frames_.push_back(std::move(fr));
  }

  /// stance reads bodies from the <BodySet> and joints from the <JointSet> only: one among some
  /// <components> would change the tree, so it is refused rather than skipped.
  void reject_tree_component(const pugi::xml_node& c, const std::string& where) const {
    const std::string kind = c.name();
    const bool joint = kind.size() >= 5 && kind.compare(kind.size() - 5, 5, "Joint") == 0;
    if (kind == "Body" || joint)
      fail_at(text_.at(c), "<", kind, " name=", single_quoted(name_of(c)), "> in ", where, ": stance reads ",
              joint ? "joints from the <JointSet>" : "bodies from the <BodySet>",
              " only, and the model would not be the file's without it");
  }

  /// Reads the <PhysicalOffsetFrame>s among the children of `components` (of a body, of ground, of
  /// the model, or of another frame), each at the paths `owner_paths` + "/" + its name (the first
  /// path is the 4.x one), and the frames among their own <components>. Other components are listed
  /// as skipped (and remembered, to name them if a socket points at one).
  void read_component_frames(const pugi::xml_node& components, const std::vector<std::string>& owner_paths,
                             const std::string& where, int depth) {
    if (!components) return;
    if (depth > 32) fail_at(text_.at(components), where, ": <components> nested more than 32 deep");
    for (const pugi::xml_node& c : child_elements(components)) {
      const std::string kind = c.name(), name = name_of(c);
      reject_tree_component(c, where);
      if (kind != "PhysicalOffsetFrame") {
        skip(c, where);
        for (const std::string& base : owner_paths) component_kinds_.emplace(base + "/" + name, kind);
        continue;
      }
      if (name.empty()) fail_at(text_.at(c), "a <PhysicalOffsetFrame> in ", where, " has no name");
      std::vector<std::string> paths;
      for (const std::string& base : owner_paths) paths.push_back(base + "/" + name);
      FrameRecord fr = read_offset_frame(c, "frame " + single_quoted(paths[0]));
      fr.where = where;
      fr.bases = paths;
      add_frame(std::move(fr));
      read_component_frames(child(c, "components"), paths, where + "/" + name + "/components", depth + 1);
    }
  }

  void read_joint_set(const pugi::xml_node& joint_set) {
    for (const std::string& base : {std::string("/"), std::string("/bodyset/")}) {
      for (const BodyRecord& b : bodies_) body_paths_[base + b.name] = b.name;
      body_paths_[base + ground_name_] = "ground";
    }
    body_paths_["/ground"] = "ground";
    std::vector<std::pair<pugi::xml_node, pugi::xml_node>> sockets;  // (parent, child) per joint
    for (const pugi::xml_node& el : child_elements(child(joint_set, "objects"))) {
      JointRecord j;
      j.name = name_of(el);
      j.kind = el.name();
      j.node = el;
      register_joint_name(j.name, el);
      const std::string owner = "joint " + single_quoted(j.name);
      const std::size_t index = joints_.size();
      std::map<std::string, std::size_t> local;
      for (const pugi::xml_node& f : child_elements(child(el, "frames"))) {
        if (std::string(f.name()) != "PhysicalOffsetFrame")
          fail_at(text_.at(f), owner, ": frame kind ", single_quoted(f.name()),
                  " is not supported (only PhysicalOffsetFrame)");
        const std::string name = name_of(f);
        if (name.empty()) fail_at(text_.at(f), owner, ": a <PhysicalOffsetFrame> has no name");
        if (local.count(name)) fail_at(text_.at(f), owner, ": duplicate frame name ", single_quoted(name));
        FrameRecord fr = read_offset_frame(f, "frame " + single_quoted(name) + " of joint " + single_quoted(j.name));
        fr.joint = index;
        for (const std::string& b : joint_bases(j.name)) fr.bases.push_back(b + "/" + name);
        const std::vector<std::string> paths = fr.bases;
        local[name] = frames_.size();
        add_frame(std::move(fr));
        read_component_frames(child(f, "components"), paths, "JointSet/" + j.name + "/" + name + "/components", 0);
      }
      local_frames_.push_back(local);
      const pugi::xml_node parent = socket(el, "parent_frame"), child_frame = socket(el, "child_frame");
      if (!parent) fail_at(text_.at(el), owner, ": missing <socket_parent_frame>");
      if (!child_frame) fail_at(text_.at(el), owner, ": missing <socket_child_frame>");
      sockets.emplace_back(parent, child_frame);
      j.parent_node = parent;
      j.coordinates = read_coordinates(el, j.name);
      joints_.push_back(std::move(j));
    }
    // Frames may name frames of other joints, so they are resolved once every joint is read.
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      JointRecord& j = joints_[i];
      const std::string owner = "joint " + single_quoted(j.name);
      const ResolvedFrame p = resolve(sockets[i].first, joint_bases(j.name), i, owner, "parent frame", 0);
      const ResolvedFrame c = resolve(sockets[i].second, joint_bases(j.name), i, owner, "child frame", 0);
      if (c.body == "ground")
        fail_at(text_.at(sockets[i].second), owner,
                ": the child frame is on ground; stance builds every joint from parent to child and does not read "
                "reversed joints");
      j.parent = p.body;
      j.child = c.body;
      j.X_PF = p.X_BF;
      j.X_BM = c.X_BF;
    }
  }

  /// Resolves the frame named by the text of `socket_el` to a body: by its path (absolute, or relative
  /// to one of `bases`); a bare name that is no such path (as 3.x-era connectee names are) is also
  /// looked up among the frames of joint `joint` (kNoJoint: none), the bodies and ground. A path with
  /// a '/' is never guessed at by its last name: it must name a frame.
  ResolvedFrame resolve(const pugi::xml_node& socket_el, const std::vector<std::string>& bases, std::size_t joint,
                        const std::string& owner, const char* what, int depth) {
    const std::string path = trim(element_text(socket_el));
    if (path.empty()) fail_at(text_.at(socket_el), owner, ": the ", what, " <", socket_el.name(), "> is empty");
    std::string tried;
    for (const std::string& base : bases) {
      const std::string p = normalize_path(base, path);
      if (ambiguous_paths_.count(p))
        fail_at(text_.at(socket_el), owner, ": the ", what, " ", single_quoted(path), " (", p,
                ") names two offset frames of the file");
      if (const auto f = frame_paths_.find(p); f != frame_paths_.end()) return resolve_frame(f->second, depth);
      if (const auto b = body_paths_.find(p); b != body_paths_.end()) return {b->second, Transform<double>()};
      tried += (tried.empty() ? "" : " or ") + p;
    }
    if (path.find('/') == std::string::npos) {
      if (joint != kNoJoint) {
        const std::map<std::string, std::size_t>& local = local_frames_[joint];
        if (const auto f = local.find(path); f != local.end()) return resolve_frame(f->second, depth);
      }
      if (path == ground_name_) return {"ground", Transform<double>()};
      for (const BodyRecord& b : bodies_)
        if (b.name == path) return {b.name, Transform<double>()};
    }
    for (const std::string& base : bases)
      if (const auto k = component_kinds_.find(normalize_path(base, path)); k != component_kinds_.end())
        fail_at(text_.at(socket_el), owner, ": the ", what, " ", single_quoted(path), " is a <", k->second,
                ">, not a frame stance reads (a body, ground or a PhysicalOffsetFrame)");
    fail_at(text_.at(socket_el), owner, ": the ", what, " ", single_quoted(path), " (", tried,
            ") is neither a body, ground, nor an offset frame of the file (of a joint's <frames> or of <components>)");
  }

  ResolvedFrame resolve_frame(std::size_t index, int depth) {
    FrameRecord& f = frames_[index];
    if (f.state == 2) return {f.body, f.X_body};
    if (f.state == 1 || depth > 64)
      fail_at(text_.at(f.socket_node), f.owner, ": its chain of parent frames returns to itself");
    f.state = 1;
    const ResolvedFrame parent = resolve(f.socket_node, f.bases, f.joint, f.owner, "parent frame", depth + 1);
    FrameRecord& g = frames_[index];
    g.body = parent.body;
    g.X_body = parent.X_BF * g.X_parent;
    g.state = 2;
    return {g.body, g.X_body};
  }

  /// Offset frames among <components> that no joint uses are not model content: listed as skipped.
  void list_unused_frames() {
    for (const FrameRecord& f : frames_)
      if (f.joint == kNoJoint && f.state != 2) skip(f.node, f.where);
  }

  /// A 4.x body that is the child of no joint: OpenSim 4 connects it to ground. (Simbody's multibody
  /// graph maker makes it a base body, mobilized by a free joint from ground, and OpenSim's Model adds a
  /// FreeJoint named "free_<body>" between ground and the body, frames at their origins, for it; its
  /// coordinates are named by Joint as "<joint>_coord_<k>".) A massless such body is refused, as
  /// Simbody refuses a massless free body.
  void add_free_joints() {
    std::set<std::string> children;
    for (const JointRecord& j : joints_) children.insert(j.child);
    for (const BodyRecord& b : bodies_) {
      if (children.count(b.name)) continue;
      const int line = text_.at(b.node).line;
      if (b.mass.mass == 0.0)
        fail_at(text_.at(b.node), "body ", single_quoted(b.name),
                " has no joint connecting it to the model, and no mass; OpenSim would connect it to ground by a "
                "FreeJoint, which a massless body cannot have (Simbody refuses it too)");
      JointRecord j;
      j.name = "free_" + b.name;
      j.kind = "FreeJoint";
      j.node = b.node;
      j.parent_node = b.node;
      j.parent = "ground";
      j.child = b.name;
      if (const auto it = joint_lines_.find(j.name); it != joint_lines_.end())
        fail_at(text_.at(b.node), "body ", single_quoted(b.name),
                " has no joint; OpenSim would connect it to ground by a FreeJoint ", single_quoted(j.name),
                ", but the file has a joint of that name (line ", it->second, ")");
      joint_lines_[j.name] = line;
      for (int k = 0; k < 6; ++k) {
        CoordinateRecord c;
        c.name = j.name + "_coord_" + std::to_string(k);
        c.node = b.node;
        if (const auto it = coordinate_lines_.find(c.name); it != coordinate_lines_.end())
          fail_at(text_.at(b.node), "body ", single_quoted(b.name), " has no joint; OpenSim would connect it to ground by a "
                  "FreeJoint with coordinate ", single_quoted(c.name), ", but the file has a coordinate of that name (line ",
                  it->second, ")");
        coordinate_lines_[c.name] = line;
        j.coordinates.push_back(std::move(c));
      }
      warn("body ", single_quoted(b.name), " (line ", line,
           ") is the child of no joint: as OpenSim 4 does, stance connects it to ground by FreeJoint ",
           single_quoted(j.name), " (coordinates ", j.name, "_coord_0..5: rotations about X, Y, Z, then translations "
           "along X, Y, Z; all 0 puts the body frame on ground's)");
      joints_.push_back(std::move(j));
    }
  }

  // ---- the tree -----------------------------------------------------------------------------------

  /// Parent-first order of the joints, the smallest such order in file position (so the file's own
  /// order whenever it already is parent-first).
  std::vector<std::size_t> joint_order() const {
    std::map<std::string, std::size_t> joint_of_child;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      const JointRecord& j = joints_[i];
      const auto [it, inserted] = joint_of_child.emplace(j.child, i);
      if (!inserted)
        fail_at(text_.at(j.node), "joint ", single_quoted(j.name), ": body ", single_quoted(j.child),
                " is already the child of joint ", single_quoted(joints_[it->second].name),
                "; closed loops of joints are not supported");
    }
    for (const BodyRecord& b : bodies_)
      if (!joint_of_child.count(b.name))
        fail_at(text_.at(b.node), "body ", single_quoted(b.name), " has no joint connecting it to the model");
    std::map<std::string, std::vector<std::size_t>> children;
    for (std::size_t i = 0; i < joints_.size(); ++i) children[joints_[i].parent].push_back(i);
    std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<std::size_t>> ready;
    for (std::size_t i : children["ground"]) ready.push(i);
    std::vector<std::size_t> order;
    std::vector<bool> added(joints_.size(), false);
    while (!ready.empty()) {
      const std::size_t i = ready.top();
      ready.pop();
      // Only a joint whose child is called "ground" would come back, and read() refuses those; the
      // check keeps this loop finite whatever the input.
      if (added[i])
        fail_at(text_.at(joints_[i].node), "joint ", single_quoted(joints_[i].name), " is reached twice from ground");
      order.push_back(i);
      added[i] = true;
      for (std::size_t k : children[joints_[i].child]) ready.push(k);
    }
    for (std::size_t i = 0; i < joints_.size(); ++i)
      if (!added[i])
        fail_at(text_.at(joints_[i].node), "joint ", single_quoted(joints_[i].name), " (parent ", single_quoted(joints_[i].parent),
                ", child ", single_quoted(joints_[i].child), ") is in a cycle of joints that does not reach ground");
    return order;
  }

  Model<double> build() {
    ModelBuilder<double> builder(model_name_);
    const Eigen::Vector3d g =
        text_.vec3_or(model_el_, "gravity", "model " + single_quoted(model_name_), Eigen::Vector3d(0.0, -9.80665, 0.0));
    builder.set_gravity(g);
    std::map<std::string, const BodyRecord*> body_by_name;
    for (const BodyRecord& b : bodies_) body_by_name[b.name] = &b;
    for (const std::size_t i : joint_order()) {
      const JointRecord& j = joints_[i];
      Joint<double> joint = make_joint(text_, j, report_.warnings);
      const BodyRecord& body = *body_by_name.at(j.child);
      try {
        builder.add_body(body.name, j.parent, joint, body.mass, j.X_PF, j.X_BM);
      } catch (const std::invalid_argument& e) {
        fail_at(text_.at(j.node), "joint ", single_quoted(j.name), " of body ", single_quoted(body.name), ": ", e.what());
      }
      for (std::size_t k = 0; k < j.coordinates.size(); ++k) set_coordinate(builder, joint, j, k);
    }
    try {
      return builder.build();
    } catch (const std::invalid_argument& e) {
      fail_at(text_.at(model_el_), "model ", single_quoted(model_name_), ": ", e.what());
    }
  }

  void set_coordinate(ModelBuilder<double>& builder, const Joint<double>& joint, const JointRecord& j, std::size_t k) {
    const CoordinateRecord& rec = j.coordinates[k];
    Coordinate<double>& c = builder.coordinate(rec.name);
    c.range_min = rec.range_min;
    c.range_max = rec.range_max;
    c.default_value = rec.default_value;
    c.locked = rec.locked;
    default_speeds_[rec.name] = rec.default_speed;
    const std::string who =
        "coordinate " + single_quoted(rec.name) + " (line " + std::to_string(text_.at(rec.node).line) + ")";
    if (rec.clamped) clamped_.push_back(rec.name);
    if (rec.prescribed && rec.locked)
      warn(who, " is both locked and prescribed: stance holds it locked and does not use its prescribed function");
    else if (rec.prescribed)
      prescribed_.push_back(PrescribedCoordinate{rec.name, read_function(text_, rec.prescribed_function, who)});
    bool drives = false;
    for (const TransformAxis<double>& ax : joint.transform().axes)
      drives = drives || (ax.coordinate == static_cast<int>(k) && !ax.function.is_constant());
    if (!drives) warn(who, " of joint ", single_quoted(j.name), " drives no axis of its joint");
    const bool rotational = c.kind == CoordinateKind::Rotational;
    if (rec.motion_type == "rotational" || rec.motion_type == "translational") {
      if (rotational != (rec.motion_type == "rotational"))
        warn(who, ": the file says motion_type ", rec.motion_type, " but it drives ",
             rotational ? "a rotation" : "translations only", "; stance treats it as ",
             rotational ? "rotational" : "translational");
    } else if (!rec.motion_type.empty() && rec.motion_type != "coupled") {
      warn(who, ": unknown motion_type ", single_quoted(rec.motion_type), " ignored");
    }
  }

  // ---- constraints and the rest ------------------------------------------------------------------

  std::vector<CoordinateCoupler> read_constraints(const pugi::xml_node& set, const Model<double>& model) {
    std::vector<CoordinateCoupler> out;
    std::set<std::string> coordinate_names;
    for (const Coordinate<double>& c : model.coordinates()) coordinate_names.insert(c.name);
    for (const pugi::xml_node& el : child_elements(child(set, "objects"))) {
      const std::string kind = el.name(), name = name_of(el);
      const std::string owner = "constraint " + single_quoted(name);
      const int line = text_.at(el).line;
      if (kind != "CoordinateCouplerConstraint") {
        skip(el, "ConstraintSet");
        warn(owner, " (", kind, ", line ", line, ") is not modelled by stance");
        continue;
      }
      // 3.x says <isDisabled>, 4.x <isEnforced>.
      const bool enforced =
          !text_.boolean_or(el, "isDisabled", owner, false) && text_.boolean_or(el, "isEnforced", owner, true);
      if (!enforced) {
        skip(el, "ConstraintSet");
        warn(owner, " (line ", line, ") is disabled in the file and not read");
        continue;
      }
      CoordinateCoupler coupler;
      coupler.name = name;
      const pugi::xml_node dep_el = text_.required(el, "dependent_coordinate_name", owner);
      coupler.dependent = text_.required_text(el, "dependent_coordinate_name", owner);
      const pugi::xml_node ind_el = text_.required(el, "independent_coordinate_names", owner);
      const std::vector<std::string> independent = split_ws(element_text(ind_el));
      if (independent.empty()) fail_at(text_.at(ind_el), owner, ": <independent_coordinate_names> is empty");
      if (!coordinate_names.count(coupler.dependent))
        fail_at(text_.at(dep_el), owner, ": unknown dependent coordinate ", single_quoted(coupler.dependent));
      for (const std::string& c : independent) {
        if (!coordinate_names.count(c))
          fail_at(text_.at(ind_el), owner, ": unknown independent coordinate ", single_quoted(c));
        if (c == coupler.dependent)
          fail_at(text_.at(ind_el), owner, ": coordinate ", single_quoted(c), " is both dependent and independent");
      }
      if (independent.size() > 1)
        warn(owner, " has ", independent.size(), " independent coordinates; its function is of the first, ",
             single_quoted(independent[0]), ", as in OpenSim");
      coupler.independent = independent[0];
      const pugi::xml_node wrapper = text_.required(el, "coupled_coordinates_function", owner);
      const std::vector<pugi::xml_node> fs = child_elements(wrapper);
      if (fs.size() != 1)
        fail_at(text_.at(wrapper), owner, ": <coupled_coordinates_function> needs one function, has ", fs.size());
      const double scale = text_.scalar_or(el, "scale_factor", owner, 1.0);
      // OpenSim's coupler: dependent = scale_factor × f(independent).
      const CoordinateFunction<double> f = read_function(text_, fs[0], owner);
      coupler.function = scale == 1.0 ? f : CoordinateFunction<double>::multiplier(scale, f);
      out.push_back(std::move(coupler));
    }
    return out;
  }

  /// The path of every ForceSet element that has one (io/osim/paths.hpp), remembered so that
  /// list_other_model_elements does not list it as skipped.
  std::vector<OsimMuscle> read_paths(const pugi::xml_node& set, const Model<double>& model) {
    std::vector<OsimMuscle> out;
    const PathReader reader(text_, model, ground_name_);
    for (const pugi::xml_node& el : child_elements(child(set, "objects"))) {
      if (!has_geometry_path(el)) continue;
      out.push_back(reader.read(el));
      out.back().force = read_muscle_model(text_, el, report_.version, "muscle " + single_quoted(out.back().name));
      paths_read_.insert(el);
      report_.paths_read.push_back(SkippedElement{el.name(), name_of(el), "ForceSet", text_.at(el).line});
    }
    return out;
  }

  void check_units() {
    const std::string length = lower(trim(element_text(child(model_el_, "length_units"))));
    const std::string force = lower(trim(element_text(child(model_el_, "force_units"))));
    if (!length.empty() && length != "meters" && length != "meter" && length != "m")
      warn("<length_units> is ", single_quoted(length), "; stance reads every length as metres");
    if (!force.empty() && force != "n" && force != "newtons" && force != "newton")
      warn("<force_units> is ", single_quoted(force), "; stance reads every force as newtons");
  }

  /// Lists the components of every other set of the model (ForceSet, MarkerSet, ...) and says which
  /// other elements were not read.
  void list_other_model_elements() {
    static const std::set<std::string> kRead{"BodySet",      "JointSet",     "ConstraintSet", "Ground",
                                             "gravity",      "credits",      "publications",  "length_units",
                                             "force_units",  "components"};
    for (const pugi::xml_node& e : child_elements(model_el_)) {
      const std::string name = e.name();
      if (kRead.count(name)) continue;
      if (name == "defaults") {
        for (const pugi::xml_node& d : child_elements(e)) skip(d, "defaults");
      } else if (child(e, "objects")) {
        for (const pugi::xml_node& o : child_elements(child(e, "objects")))
          if (!paths_read_.count(o)) skip(o, name);
      } else if (!child_elements(e).empty() || !trim(element_text(e)).empty()) {
        warn("<", name, "> (line ", text_.at(e).line, ") of the model is not read");
      }
    }
  }

  TextReader text_;
  OsimOptions options_;
  OsimReport report_;
  pugi::xml_node model_el_;
  std::string model_name_;
  std::string ground_name_ = "ground";
  std::vector<BodyRecord> bodies_;  ///< without ground
  std::vector<JointRecord> joints_;
  std::vector<FrameRecord> frames_;
  std::vector<std::map<std::string, std::size_t>> local_frames_;  ///< per joint: frame name → frames_ index
  std::map<std::string, std::string> body_paths_;                 ///< component path → body name
  std::map<std::string, std::size_t> frame_paths_;                ///< component path → frames_ index
  std::set<std::string> ambiguous_paths_;                         ///< paths two frames claim
  std::map<std::string, std::string> component_kinds_;            ///< path → kind of a skipped component
  std::map<std::string, double> default_speeds_;                  ///< coordinate name → default speed
  std::map<std::string, int> body_lines_, joint_lines_, coordinate_lines_;
  std::vector<std::string> clamped_;
  std::vector<PrescribedCoordinate> prescribed_;
  std::set<pugi::xml_node> paths_read_;  ///< ForceSet elements read by read_paths
};

}  // namespace detail::osim


namespace detail::osim {

inline OsimModel read_osim(const XmlFile& file, const OsimOptions& options) {
  const std::string& path = file.path();
  const pugi::xml_node root = file.root();
  if (!root) fail_at(FileLocation{path, 1, 1}, "no XML element in the file");
  if (std::string(root.name()) != "OpenSimDocument")
    fail_at(file.at(root), "the root element is <", root.name(), ">, expected <OpenSimDocument>");
  const pugi::xml_attribute version_attr = root.attribute("Version");
  if (!version_attr) fail_at(file.at(root), "<OpenSimDocument> has no Version attribute");
  double version = 0.0;
  const std::string version_text = detail::osim::trim(version_attr.value());
  if (!detail::osim::parse_double(version_text, version) || !(version > 0.0 && version < 1e9) ||
      version != static_cast<double>(static_cast<int>(version)))
    fail_at(file.at(root), "<OpenSimDocument> Version ", detail::osim::single_quoted(version_text),
            " is not a positive integer");
  const pugi::xml_node model_el = root.child("Model");
  if (!model_el) fail_at(file.at(root), "<OpenSimDocument> has no <Model>");
  detail::osim::Reader reader(file, static_cast<int>(version), options);
  return reader.read(model_el);
}

}  // namespace detail::osim

inline OsimModel read_osim(const std::string& path, const OsimOptions& options) {
  return detail::osim::read_osim(detail::osim::XmlFile(path), options);
}

inline OsimModel read_osim_text(std::string_view text, const std::string& path, const OsimOptions& options) {
  return detail::osim::read_osim(detail::osim::XmlFile(path, text), options);
}

}  // namespace stance::io
