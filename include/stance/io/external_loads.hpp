#pragma once
/// OpenSim `ExternalLoads` XML files: which columns of a force data file (usually a `.mot` of ground
/// reactions) act on which body, and in which frames they are expressed.
///
/// Every variant in the bundled data is read: 4.x (`appliesForce`), 2.x/3.x (`isDisabled`, values
/// padded with spaces, `<defaults>` before or after `<objects>`), with or without
/// `external_loads_model_kinematics_file` / `lowpass_cutoff_frequency_for_load_kinematics`.
///
/// How OpenSim (ExternalForce, Storage::getColumnIndicesForIdentifier) finds the data of a force: an
/// identifier is a column-label **prefix**, and exactly three columns must start with it
/// (`ground_force_v` → `ground_force_vx`, `ground_force_vy`, `ground_force_vz`). OpenSim takes the
/// three in file order; `resolve_columns` orders them by their x/y/z suffix when the suffixes are
/// exactly x, y and z (so a file with the columns in another order is still read right), and in file
/// order otherwise, as OpenSim does. The torque is expressed in the force's frame; without a point the
/// force acts at the body origin. A point without a force, or neither force nor torque, is an error.
///
/// stance applies forces, points and torques expressed in ground. A force or point expressed in a body
/// is read, and flagged (`force_in_ground`, `point_in_ground` false), so that the engine can reject it
/// with a clear message rather than apply it in the wrong frame. `check_bodies` rejects an
/// expressed-in frame that is neither ground nor a model body, where OpenSim warns and assumes ground.
/// Units are the data file's (OpenSim: N, m, N·m); they are not checked here.

#include "stance/io/detail/xml.hpp"
#include "stance/io/file_error.hpp"
#include "stance/io/storage.hpp"
#include "stance/model/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace stance::io {

/// One `<ExternalForce>`.
struct ExternalForceSpec {
  std::string name;
  /// Body names are stored as names: a 4.x component path (`/bodyset/calcn_r`) is reduced to the name.
  std::string applied_to_body;
  /// Frame of the force and of the torque: "ground" or a body name (OpenSim's default "ground").
  std::string force_expressed_in_body = "ground";
  /// Frame of the point of application: "ground" or a body name (default "ground").
  std::string point_expressed_in_body = "ground";
  /// Column-label prefixes; empty when the force has no such component (e.g. no torque).
  std::string force_identifier, point_identifier, torque_identifier;
  /// As written; OpenSim replaces it by the ExternalLoads' `datafile`.
  std::string data_source_name;
  /// 4.x `appliesForce`, or the negation of 2.x/3.x `isDisabled` (default true).
  bool applies_force = true;
  /// False when the force and torque are expressed in a body frame: stance's engine rejects that.
  bool force_in_ground = true;
  /// False when the point is expressed in a body frame: stance's engine rejects that.
  bool point_in_ground = true;
  /// The ExternalLoads file and where the `<ExternalForce>` element starts in it.
  std::string file;
  int line = 0;
  int column = 0;

  bool has_force() const { return !force_identifier.empty(); }
  bool has_point() const { return !point_identifier.empty(); }
  bool has_torque() const { return !torque_identifier.empty(); }
};

struct ExternalLoads {
  /// The ExternalLoads XML file as given to `read_external_loads`.
  std::string file;
  std::string name;
  /// The force data file, resolved relative to the XML file's folder ("" if none was given).
  std::string datafile;
  /// Kinematics used by OpenSim to move points expressed in bodies to ground; resolved, "" if none.
  std::string model_kinematics_file;
  /// Low-pass cut-off (Hz) for those kinematics; empty when absent or ≤ 0 (OpenSim: no filtering).
  std::optional<double> lowpass_cutoff_frequency_for_load_kinematics;
  std::vector<ExternalForceSpec> forces;
  /// The `OpenSimDocument` version of the file.
  int version = 0;
};

/// Column indices (into `Table::labels` / `Table::values` columns, time excluded) of one force's data,
/// −1 for a component the force does not have.
struct ExternalForceColumns {
  std::array<Eigen::Index, 3> force{{-1, -1, -1}};   ///< x, y, z
  std::array<Eigen::Index, 3> point{{-1, -1, -1}};   ///< x, y, z
  std::array<Eigen::Index, 3> torque{{-1, -1, -1}};  ///< x, y, z

  bool has_force() const { return force[0] >= 0; }
  bool has_point() const { return point[0] >= 0; }
  bool has_torque() const { return torque[0] >= 0; }
};

namespace detail::xml {

inline ExternalForceSpec read_external_force(const XmlFile& file, const Defaults& defaults,
                                             const pugi::xml_node& e) {
  ExternalForceSpec f;
  const FileLocation at = file.where(e);
  f.file = file.path();
  f.line = at.line;
  f.column = at.column;
  f.name = name_of(e);
  // 4.x may write component paths (/bodyset/calcn_r); the body's name is kept.
  f.applied_to_body = body_name(read_string(file, defaults, e, "applied_to_body"));
  f.force_expressed_in_body = body_name(read_string(file, defaults, e, "force_expressed_in_body", "ground"));
  f.point_expressed_in_body = body_name(read_string(file, defaults, e, "point_expressed_in_body", "ground"));
  f.force_identifier = read_string(file, defaults, e, "force_identifier");
  f.point_identifier = read_string(file, defaults, e, "point_identifier");
  f.torque_identifier = read_string(file, defaults, e, "torque_identifier");
  f.data_source_name = read_string(file, defaults, e, "data_source_name");
  const pugi::xml_node applies = defaults.property(file, e, "appliesForce");
  const pugi::xml_node disabled = defaults.property(file, e, "isDisabled");
  if (applies)
    f.applies_force = parse_bool(file, applies);
  else if (disabled)
    f.applies_force = !parse_bool(file, disabled);

  const std::string who = describe(e);
  if (f.applied_to_body.empty()) fail_at(at, who, " has no <applied_to_body>");
  if (f.force_expressed_in_body.empty()) fail_at(at, who, " has an empty <force_expressed_in_body>");
  if (f.has_point() && f.point_expressed_in_body.empty()) fail_at(at, who, " has an empty <point_expressed_in_body>");
  if (!f.has_force() && !f.has_torque())
    fail_at(at, who, " has neither a <force_identifier> nor a <torque_identifier>");
  if (f.has_point() && !f.has_force())
    fail_at(at, who, " has a <point_identifier> ('", f.point_identifier, "') but no <force_identifier>");
  f.force_in_ground = f.force_expressed_in_body == "ground";
  f.point_in_ground = !f.has_point() || f.point_expressed_in_body == "ground";
  return f;
}

/// The three columns of `table` for one identifier, x, y, z (see the file comment), or −1 × 3 when
/// the identifier is empty.
inline std::array<Eigen::Index, 3> identifier_columns(const ExternalForceSpec& spec, const char* what,
                                                      const std::string& identifier, const Table& table) {
  std::array<Eigen::Index, 3> out{{-1, -1, -1}};
  if (identifier.empty()) return out;
  std::vector<Eigen::Index> found;
  for (std::size_t i = 0; i < table.labels.size(); ++i)
    if (table.labels[i].compare(0, identifier.size(), identifier) == 0) found.push_back(static_cast<Eigen::Index>(i));
  const FileLocation at{spec.file, spec.line, spec.column};
  if (found.size() != 3) {
    std::string list;
    for (const Eigen::Index i : found) list += (list.empty() ? "'" : ", '") + table.labels[static_cast<std::size_t>(i)] + "'";
    if (found.empty())
      fail_at(at, "ExternalForce '", spec.name, "': ", what, " identifier '", identifier, "' needs the columns '",
              identifier, "x', '", identifier, "y', '", identifier, "z' of ", table.file,
              ", but no column label starts with '", identifier, "'");
    fail_at(at, "ExternalForce '", spec.name, "': ", what, " identifier '", identifier,
            "' must be the prefix of exactly 3 column labels of ", table.file, ", but ", found.size(), " start with it (",
            list, ")");
  }
  std::array<int, 3> axis_of{{-1, -1, -1}};
  bool by_suffix = true;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string suffix = lower(table.labels[static_cast<std::size_t>(found[k])].substr(identifier.size()));
    const int axis = suffix == "x" ? 0 : suffix == "y" ? 1 : suffix == "z" ? 2 : -1;
    if (axis < 0 || std::find(axis_of.begin(), axis_of.end(), axis) != axis_of.end()) by_suffix = false;
    axis_of[k] = axis;
  }
  for (std::size_t k = 0; k < 3; ++k) out[by_suffix ? static_cast<std::size_t>(axis_of[k]) : k] = found[k];
  return out;
}

/// The index of body `name` (a name or an OpenSim 4.x path) in `model`, or −1.
inline int find_body(const Model<double>& model, const std::string& name) {
  const std::string n = body_name(name);
  for (int i = 0; i < model.num_bodies(); ++i)
    if (model.body(i).name == n) return i;
  return -1;
}

}  // namespace detail::xml

/// Reads an ExternalLoads XML file (an `<ExternalLoads>` at the top of the document).
/// @throws FileError naming file:line:column for unreadable or malformed XML, a document without
///         `<ExternalLoads>`, an object that is not an `<ExternalForce>`, an ExternalForce without a
///         body, with neither force nor torque, or with a point but no force, a repeated element, a
///         non-numeric cut-off frequency, and ExternalForces without a `<datafile>`.
inline ExternalLoads read_external_loads(const std::string& path);

/// Reads the text of an ExternalLoads XML file held in memory; `read_external_loads` reads a file
/// through it. `path` is what messages and `ExternalLoads::file` call the text, and the folder of
/// `path` is where the `<datafile>` and the kinematics file are looked for.
/// @throws FileError as `read_external_loads`, except for the file's own opening and reading.
inline ExternalLoads read_external_loads_text(std::string_view text, const std::string& path);

namespace detail::xml {

inline ExternalLoads read_external_loads(const XmlFile& file) {
  const std::string& path = file.path();
  const pugi::xml_node root = file.data_root();
  if (std::string_view(root.name()) != "ExternalLoads")
    fail_at(file.where(root), "expected an <ExternalLoads> document, found <", root.name(), ">");
  const detail::xml::Defaults defaults(file);

  ExternalLoads out;
  out.file = path;
  out.version = file.version();
  out.name = detail::xml::name_of(root);
  if (const pugi::xml_node e = detail::xml::unique_child(file, root, "datafile"))
    out.datafile = detail::xml::resolve_path(file, detail::xml::text_of(e));
  if (const pugi::xml_node e = detail::xml::unique_child(file, root, "external_loads_model_kinematics_file"))
    out.model_kinematics_file = detail::xml::resolve_path(file, detail::xml::text_of(e));
  if (const pugi::xml_node e = detail::xml::unique_child(file, root, "lowpass_cutoff_frequency_for_load_kinematics")) {
    const double f = detail::xml::parse_double(file, e);
    if (std::isfinite(f) && f > 0.0) out.lowpass_cutoff_frequency_for_load_kinematics = f;
  }
  for (const pugi::xml_node& e : detail::xml::element_children(detail::xml::unique_child(file, root, "objects"))) {
    if (std::string_view(e.name()) != "ExternalForce")
      fail_at(file.where(e), "unsupported object ", detail::xml::describe(e),
              " in <ExternalLoads>: only <ExternalForce> is supported");
    out.forces.push_back(detail::xml::read_external_force(file, defaults, e));
  }
  if (!out.forces.empty() && out.datafile.empty())
    fail_at(file.where(root), "<ExternalLoads> '", out.name, "' has ExternalForces but no <datafile> for their data");
  return out;
}

}  // namespace detail::xml

inline ExternalLoads read_external_loads(const std::string& path) {
  return detail::xml::read_external_loads(detail::xml::XmlFile(path));
}

inline ExternalLoads read_external_loads_text(std::string_view text, const std::string& path) {
  return detail::xml::read_external_loads(detail::xml::XmlFile(detail::xml::FromText{}, path, std::string(text)));
}

/// The columns of `table` (the loads' data file, read with `read_storage`) holding one force's data.
/// @throws FileError at the ExternalForce's line in the XML file, naming the table's file and the
///         identifier, when an identifier is not the prefix of exactly three column labels.
inline ExternalForceColumns resolve_columns(const ExternalForceSpec& spec, const Table& table) {
  ExternalForceColumns c;
  c.force = detail::xml::identifier_columns(spec, "force", spec.force_identifier, table);
  c.point = detail::xml::identifier_columns(spec, "point", spec.point_identifier, table);
  c.torque = detail::xml::identifier_columns(spec, "torque", spec.torque_identifier, table);
  return c;
}

/// Checks that every body and frame an ExternalLoads names exists in `model` ("ground" is always
/// there).
/// @throws FileError at the ExternalForce's line naming the unknown body or frame.
inline void check_bodies(const ExternalLoads& loads, const Model<double>& model) {
  for (const ExternalForceSpec& f : loads.forces) {
    const FileLocation at{f.file, f.line, f.column};
    if (detail::xml::find_body(model, f.applied_to_body) < 0)
      fail_at(at, "ExternalForce '", f.name, "': <applied_to_body> '", f.applied_to_body, "' is not a body of model '",
              model.name(), "'");
    if (!f.force_in_ground && detail::xml::find_body(model, f.force_expressed_in_body) < 0)
      fail_at(at, "ExternalForce '", f.name, "': <force_expressed_in_body> '", f.force_expressed_in_body,
              "' is neither ground nor a body of model '", model.name(), "'");
    if (!f.point_in_ground && detail::xml::find_body(model, f.point_expressed_in_body) < 0)
      fail_at(at, "ExternalForce '", f.name, "': <point_expressed_in_body> '", f.point_expressed_in_body,
              "' is neither ground nor a body of model '", model.name(), "'");
  }
}

}  // namespace stance::io
