#pragma once
/// OpenSim AnalyzeTool setup files that run an InducedAccelerations analysis (e.g.
/// `subject02_Setup_IAA_02_232.xml`, `double_pendulum_Setup_IAA.xml`): the tool's files and times, the
/// controls, and the analysis' settings with its ConstraintSet (the contacts that replace the
/// ExternalForces, paired with them by order).
///
/// Defaults are OpenSim's when an element is missing (AbstractTool, AnalyzeTool, Analysis,
/// InducedAccelerations, RollingOnSurfaceConstraint): replace_force_set false, results_directory
/// "./", output_precision 8, initial_time 0, final_time 1, no low-pass filter; analysis on,
/// start_time −∞, end_time +∞, step_interval 1, in_degrees true, coordinate_names none,
/// body_names "center_of_mass", force_threshold 6 N, compute_potentials_only false,
/// report_constraint_reactions false; rolling constraint surface_normal (0,1,0), surface_height 0,
/// friction_coefficient 0.5, contact_radius 0.01 m.
///
/// Every file name is resolved relative to the setup's folder (as OpenSim does by changing into it);
/// `Unassigned` or an empty element means "no file" (an empty string). Files are not opened here.
/// Both the 2.x/3.x spellings (`rolling_body`, `body_1`, `isDisabled`) and the 4.x ones
/// (`socket_rolling_body`, `socket_body_1`, `socket_frame1` with offset `<frames>`, `isEnforced`) are
/// read; body paths are reduced to body names.

#include "stance/io/detail/xml.hpp"
#include "stance/io/file_error.hpp"

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace stance::io {

enum class IaaConstraintKind { RollingOnSurface, Point, Weld, Other };

inline const char* to_string(IaaConstraintKind kind) {
  switch (kind) {
    case IaaConstraintKind::RollingOnSurface: return "RollingOnSurfaceConstraint";
    case IaaConstraintKind::Point: return "PointConstraint";
    case IaaConstraintKind::Weld: return "WeldConstraint";
    case IaaConstraintKind::Other: return "other constraint";
  }
  return "?";
}

/// One constraint of the InducedAccelerations' ConstraintSet.
struct IaaConstraintSpec {
  IaaConstraintKind kind = IaaConstraintKind::Other;
  /// The element as written ("RollingOnSurfaceConstraint", …); for `Other`, the unsupported kind.
  std::string element;
  std::string name;
  /// `isDisabled` (2.x/3.x), or the negation of 4.x `isEnforced`. OpenSim's IAA setups disable them:
  /// the analysis switches them on per frame.
  bool is_disabled = false;

  /// RollingOnSurface: the rolling body (the foot) and the surface body (usually ground).
  std::string rolling_body, surface_body;
  /// RollingOnSurface: the surface's normal and height, in the surface body's frame (m).
  Eigen::Vector3d surface_normal = Eigen::Vector3d::UnitY();
  double surface_height = 0.0;
  double friction_coefficient = 0.5;
  /// m
  double contact_radius = 0.01;

  /// Point and Weld: the two bodies, and the constraint's frame on each (location m, orientation
  /// body-fixed X-Y-Z rotations in rad), in that body's frame.
  std::string body_1, body_2;
  Eigen::Vector3d location_body_1 = Eigen::Vector3d::Zero(), location_body_2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d orientation_body_1 = Eigen::Vector3d::Zero(), orientation_body_2 = Eigen::Vector3d::Zero();

  int line = 0;
  int column = 0;
};

struct InducedAccelerationsSettings {
  std::string name;
  bool on = true;
  /// s; ±∞ when unbounded.
  double start_time = -std::numeric_limits<double>::infinity();
  double end_time = std::numeric_limits<double>::infinity();
  /// Every step_interval-th state row is analysed (≥ 1).
  int step_interval = 1;
  bool in_degrees = true;
  /// As written; a first entry "All" (any case) means every coordinate.
  std::vector<std::string> coordinate_names;
  /// As written; "center_of_mass" is the whole-body mass centre, "All" every body.
  std::vector<std::string> body_names{"center_of_mass"};
  /// In file order: the i-th replaces the i-th ExternalForce of the ExternalLoads.
  std::vector<IaaConstraintSpec> constraints;
  /// N
  double force_threshold = 6.0;
  bool compute_potentials_only = false;
  bool report_constraint_reactions = false;
  int line = 0;
  int column = 0;
};

/// A controller of the tool's ControllerSet.
struct ControllerSpec {
  std::string kind;  ///< e.g. "ControlSetController"
  std::string name;
  bool enabled = true;
  /// Resolved; "" if none.
  std::string controls_file;
  /// As written; empty or "ALL" means every actuator.
  std::vector<std::string> actuator_list;
  int line = 0;
};

/// Another analysis of the AnalysisSet (stance runs only InducedAccelerations).
struct AnalysisRef {
  std::string kind;
  std::string name;
  int line = 0;
};

struct AnalyzeSetup {
  std::string file;
  /// The tool's name: OpenSim's output files are `<name>_InducedAccelerations_*.sto`.
  std::string name;
  int version = 0;
  std::string model_file;
  bool replace_force_set = false;
  /// Resolved, in order.
  std::vector<std::string> force_set_files;
  std::string results_directory;
  int output_precision = 8;
  /// s
  double initial_time = 0.0;
  double final_time = 1.0;
  std::string states_file, coordinates_file, speeds_file, external_loads_file;
  /// The controls file of the (first enabled) ControlSetController, or of a tool-level 1.x
  /// `<controls_file>`; "" if none.
  std::string controls_file;
  /// Hz; empty when absent or negative (OpenSim: no filtering).
  std::optional<double> lowpass_cutoff_frequency_for_coordinates;
  bool solve_for_equilibrium_for_auxiliary_states = false;
  std::optional<InducedAccelerationsSettings> induced_accelerations;
  std::vector<AnalysisRef> other_analyses;
  std::vector<ControllerSpec> controllers;
  /// Elements of the tool that are not read (integrator settings and the like), in file order.
  std::vector<std::string> ignored;
};

namespace detail::xml {

inline std::string rolling_body_of(const XmlFile& file, const Defaults& d, const pugi::xml_node& e,
                                   const char* old_name, const char* socket_name) {
  std::string s = read_string(file, d, e, socket_name);
  if (s.empty()) s = read_string(file, d, e, old_name);
  return body_name(s);
}

/// A 4.x constraint frame: a body, or an offset frame declared in the constraint's `<frames>`.
inline void constraint_frame(const XmlFile& file, const pugi::xml_node& constraint, const std::string& path,
                             std::string& body, Eigen::Vector3d& location, Eigen::Vector3d& orientation) {
  std::string leaf = path;
  const std::size_t slash = leaf.find_last_of('/');
  if (slash != std::string::npos) leaf.erase(0, slash + 1);
  for (const pugi::xml_node& f : element_children(unique_child(file, constraint, "frames"))) {
    if (name_of(f) != leaf) continue;
    const pugi::xml_node parent = unique_child(file, f, "socket_parent");
    if (!parent) fail_at(file.where(f), describe(f), " of ", describe(constraint), " has no <socket_parent>");
    body = body_name(text_of(parent));
    if (const pugi::xml_node t = unique_child(file, f, "translation")) location = parse_vec3(file, t);
    if (const pugi::xml_node o = unique_child(file, f, "orientation")) orientation = parse_vec3(file, o);
    return;
  }
  body = body_name(path);
}

inline IaaConstraintSpec read_iaa_constraint(const XmlFile& file, const Defaults& d,
                                             const pugi::xml_node& e) {
  IaaConstraintSpec c;
  c.element = e.name();
  c.name = name_of(e);
  const FileLocation at = file.where(e);
  c.line = at.line;
  c.column = at.column;
  if (const pugi::xml_node enforced = d.property(file, e, "isEnforced"))
    c.is_disabled = !parse_bool(file, enforced);
  else
    c.is_disabled = read_bool(file, d, e, "isDisabled", false);

  const std::string who = describe(e);
  if (c.element == "RollingOnSurfaceConstraint") {
    c.kind = IaaConstraintKind::RollingOnSurface;
    c.rolling_body = rolling_body_of(file, d, e, "rolling_body", "socket_rolling_body");
    c.surface_body = rolling_body_of(file, d, e, "surface_body", "socket_surface_body");
    c.surface_normal = read_vec3(file, d, e, "surface_normal", c.surface_normal);
    c.surface_height = read_finite(file, d, e, "surface_height", c.surface_height);
    c.friction_coefficient = read_finite(file, d, e, "friction_coefficient", c.friction_coefficient);
    c.contact_radius = read_finite(file, d, e, "contact_radius", c.contact_radius);
    if (c.rolling_body.empty()) fail_at(at, who, " has no rolling body");
    if (c.surface_body.empty()) fail_at(at, who, " has no surface body");
    if (c.surface_normal.norm() == 0.0) fail_at(at, who, ": <surface_normal> is the zero vector");
    if (c.friction_coefficient < 0.0) fail_at(at, who, ": negative friction_coefficient ", c.friction_coefficient);
    if (c.contact_radius < 0.0) fail_at(at, who, ": negative contact_radius ", c.contact_radius, " m");
  } else if (c.element == "PointConstraint" || c.element == "WeldConstraint") {
    const bool weld = c.element == "WeldConstraint";
    c.kind = weld ? IaaConstraintKind::Weld : IaaConstraintKind::Point;
    c.location_body_1 = read_vec3(file, d, e, "location_body_1", c.location_body_1);
    c.location_body_2 = read_vec3(file, d, e, "location_body_2", c.location_body_2);
    if (weld) {
      c.orientation_body_1 = read_vec3(file, d, e, "orientation_body_1", c.orientation_body_1);
      c.orientation_body_2 = read_vec3(file, d, e, "orientation_body_2", c.orientation_body_2);
    }
    c.body_1 = body_name(read_string(file, d, e, "body_1"));
    c.body_2 = body_name(read_string(file, d, e, "body_2"));
    for (int k = 1; k <= 2; ++k) {
      std::string& body = k == 1 ? c.body_1 : c.body_2;
      if (!body.empty()) continue;
      const std::string socket = weld ? (k == 1 ? "socket_frame1" : "socket_frame2")
                                      : (k == 1 ? "socket_body_1" : "socket_body_2");
      const std::string path = read_string(file, d, e, socket.c_str());
      if (!path.empty())
        constraint_frame(file, e, path, body, k == 1 ? c.location_body_1 : c.location_body_2,
                         k == 1 ? c.orientation_body_1 : c.orientation_body_2);
    }
    if (c.body_1.empty() || c.body_2.empty()) fail_at(at, who, " does not name both of its bodies");
  } else {
    c.kind = IaaConstraintKind::Other;
  }
  return c;
}

inline InducedAccelerationsSettings read_iaa_settings(const XmlFile& file, const Defaults& d,
                                                      const pugi::xml_node& e) {
  InducedAccelerationsSettings s;
  s.name = name_of(e);
  const FileLocation at = file.where(e);
  s.line = at.line;
  s.column = at.column;
  s.on = read_bool(file, d, e, "on", s.on);
  s.start_time = read_double(file, d, e, "start_time", s.start_time);
  s.end_time = read_double(file, d, e, "end_time", s.end_time);
  if (const pugi::xml_node si = d.property(file, e, "step_interval")) s.step_interval = parse_int(file, si, 1);
  s.in_degrees = read_bool(file, d, e, "in_degrees", s.in_degrees);
  if (const pugi::xml_node c = d.property(file, e, "coordinate_names")) s.coordinate_names = words(text_of(c));
  if (const pugi::xml_node b = d.property(file, e, "body_names")) s.body_names = words(text_of(b));
  s.force_threshold = read_finite(file, d, e, "force_threshold", s.force_threshold);
  s.compute_potentials_only = read_bool(file, d, e, "compute_potentials_only", s.compute_potentials_only);
  s.report_constraint_reactions =
      read_bool(file, d, e, "report_constraint_reactions", s.report_constraint_reactions);
  if (s.start_time > s.end_time)
    fail_at(at, describe(e), ": start_time ", s.start_time, " s is after end_time ", s.end_time, " s");
  const pugi::xml_node set = unique_child(file, e, "ConstraintSet");
  for (const pugi::xml_node& c : element_children(unique_child(file, set, "objects")))
    s.constraints.push_back(read_iaa_constraint(file, d, c));
  return s;
}

}  // namespace detail::xml

/// Reads an AnalyzeTool setup file.
/// @throws FileError at file:line:column for unreadable or malformed XML, a top object that is not an
///         `<AnalyzeTool>`, a non-numeric or non-finite time, initial_time > final_time, start_time >
///         end_time, step_interval < 1, a rolling constraint without bodies or with a zero normal or
///         negative μ or radius, a Point/Weld constraint without both bodies, two InducedAccelerations
///         analyses, the 2.x tool-level external loads (`external_loads_body1`), and repeated elements.
inline AnalyzeSetup read_analyze_setup(const std::string& path);

/// Reads the text of an AnalyzeTool setup held in memory; `read_analyze_setup` reads a file through
/// it. `path` is what messages and `AnalyzeSetup::file` call the text, and its folder is the setup's
/// folder: the one relative file names in the text are resolved against, as for a file at `path`.
/// @throws FileError as `read_analyze_setup`, except for the file's own opening and reading.
inline AnalyzeSetup read_analyze_setup_text(std::string_view text, const std::string& path);

namespace detail::xml {

inline AnalyzeSetup read_analyze_setup(const XmlFile& file) {
  namespace x = detail::xml;
  const std::string& path = file.path();
  const pugi::xml_node root = file.data_root();
  if (std::string_view(root.name()) != "AnalyzeTool")
    fail_at(file.where(root), "expected an <AnalyzeTool> document, found <", root.name(), ">");
  const x::Defaults d(file);

  AnalyzeSetup s;
  s.file = path;
  s.name = x::name_of(root);
  s.version = file.version();
  const auto file_of = [&](const char* element) { return x::resolve_path(file, x::read_string(file, d, root, element)); };
  s.model_file = file_of("model_file");
  s.replace_force_set = x::read_bool(file, d, root, "replace_force_set", s.replace_force_set);
  if (const pugi::xml_node e = d.property(file, root, "force_set_files"))
    for (const std::string& w : x::words(x::text_of(e))) s.force_set_files.push_back(x::resolve_path(file, w));
  s.results_directory = x::resolve_path(file, x::read_string(file, d, root, "results_directory", "./"));
  if (const pugi::xml_node e = d.property(file, root, "output_precision")) s.output_precision = x::parse_int(file, e, 1, 30);
  s.initial_time = x::read_finite(file, d, root, "initial_time", s.initial_time);
  s.final_time = x::read_finite(file, d, root, "final_time", s.final_time);
  if (s.initial_time > s.final_time)
    fail_at(file.where(root), "<AnalyzeTool> '", s.name, "': initial_time ", s.initial_time, " s is after final_time ",
            s.final_time, " s");
  s.states_file = file_of("states_file");
  s.coordinates_file = file_of("coordinates_file");
  s.speeds_file = file_of("speeds_file");
  s.external_loads_file = file_of("external_loads_file");
  if (const pugi::xml_node e = d.property(file, root, "lowpass_cutoff_frequency_for_coordinates")) {
    const double f = x::parse_double(file, e);
    if (f >= 0.0) s.lowpass_cutoff_frequency_for_coordinates = f;
  }
  s.solve_for_equilibrium_for_auxiliary_states = x::read_bool(file, d, root, "solve_for_equilibrium_for_auxiliary_states",
                                                              s.solve_for_equilibrium_for_auxiliary_states);
  for (const char* legacy : {"external_loads_body1", "external_loads_body2"})
    if (const pugi::xml_node e = x::unique_child(file, root, legacy); e && !x::text_of(e).empty())
      fail_at(file.where(e), "<", legacy, ">: the 2.x tool-level external loads are not supported; describe them in an "
              "ExternalLoads file named by <external_loads_file>");

  for (const pugi::xml_node& a : x::element_children(x::unique_child(file, x::unique_child(file, root, "AnalysisSet"), "objects"))) {
    if (std::string_view(a.name()) == "InducedAccelerations") {
      if (s.induced_accelerations)
        fail_at(file.where(a), "a second <InducedAccelerations> analysis (the first is at line ",
                s.induced_accelerations->line, "); stance runs one");
      s.induced_accelerations = detail::xml::read_iaa_settings(file, d, a);
    } else {
      s.other_analyses.push_back(AnalysisRef{a.name(), x::name_of(a), file.where(a).line});
    }
  }
  for (const pugi::xml_node& c : x::element_children(x::unique_child(file, x::unique_child(file, root, "ControllerSet"), "objects"))) {
    ControllerSpec spec;
    spec.kind = c.name();
    spec.name = x::name_of(c);
    spec.line = file.where(c).line;
    spec.enabled = x::read_bool(file, d, c, "enable_controller", true);
    if (const pugi::xml_node e = x::unique_child(file, c, "isDisabled")) spec.enabled = spec.enabled && !x::parse_bool(file, e);
    spec.controls_file = x::resolve_path(file, x::read_string(file, d, c, "controls_file"));
    if (const pugi::xml_node e = x::unique_child(file, c, "actuator_list")) spec.actuator_list = x::words(x::text_of(e));
    if (s.controls_file.empty() && spec.enabled && spec.kind == "ControlSetController") s.controls_file = spec.controls_file;
    s.controllers.push_back(std::move(spec));
  }
  // 1.x/2.0 setups named the controls in the tool itself.
  if (s.controls_file.empty()) s.controls_file = file_of("controls_file");

  static const std::set<std::string> read = {
      "defaults", "model_file", "replace_force_set", "force_set_files", "results_directory", "output_precision",
      "initial_time", "final_time", "states_file", "coordinates_file", "speeds_file", "external_loads_file",
      "lowpass_cutoff_frequency_for_coordinates", "solve_for_equilibrium_for_auxiliary_states", "AnalysisSet",
      "ControllerSet", "controls_file", "external_loads_body1", "external_loads_body2"};
  for (const pugi::xml_node& c : x::element_children(root))
    if (read.count(c.name()) == 0) s.ignored.push_back(c.name());
  return s;
}

}  // namespace detail::xml

inline AnalyzeSetup read_analyze_setup(const std::string& path) {
  return detail::xml::read_analyze_setup(detail::xml::XmlFile(path));
}

inline AnalyzeSetup read_analyze_setup_text(std::string_view text, const std::string& path) {
  return detail::xml::read_analyze_setup(detail::xml::XmlFile(detail::xml::FromText{}, path, std::string(text)));
}

}  // namespace stance::io
