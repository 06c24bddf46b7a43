#pragma once
/// The results of `analyze_trial` as OpenSim-compatible storage files (version=1, read back by
/// OpenSim and by `io::read_storage`), named and laid out as OpenSim's InducedAccelerations names
/// them (docs/opensim-compatibility.md#outputs), with `<name>` the tool's name, in one of two formats
/// (`OutputFormat`): OpenSim's, for scripts written for OpenSim's files, or stance's.
///
/// Both formats:
///  - `<name>_InducedAccelerations_center_of_mass.sto`: per contributor `<c>_X <c>_Y <c>_Z`, the
///    whole-body mass-centre acceleration (m/s², ground);
///  - `<name>_InducedAccelerations_<coordinate>.sto`: `time total <actuators…> gravity velocity`, the
///    coordinate's acceleration. With `in_degrees`, rotational coordinates are in deg/s²;
///    translations stay in m/s² unless `opensim_degrees_for_translations` (OpenSim multiplies them by
///    180/π too); the file's inDegrees says what its numbers are;
///  - `<name>_InducedAccelerations_<body>.sto`: per contributor `<c>_X <c>_Y <c>_Z <c>_Ox <c>_Oy <c>_Oz`,
///    the linear acceleration of the body's mass centre (m/s²) and the body's angular acceleration,
///    ground axes: rad/s² in stance's format; in OpenSim's, deg/s² with `in_degrees`, as OpenSim.
///
/// The constraint reactions (`constraint_reactions`):
///  - stance's format: `<name>_InducedAccelerations_induced_constraint_reactions.sto`, per
///    contributor and contact `<c>_<contact>_Fx Fy Fz Mx My Mz`: the reaction wrench ON THE FOOT at
///    the contact's measured CoP (N and N·m, ground axes);
///  - OpenSim's format: that file with OpenSim's columns, per contributor and contact the two sides
///    of the constraint in the constraint's body order (`foot_side_first`), each
///    `<c>_<contact>_<frame>_Fx Fy Fz Mx My Mz`, `<frame>` the ground body's or the foot body's name,
///    in ground axes, with OpenSim's signs (it reports Simbody's constraint body forces, which are
///    opposite in sign to the forces the constraint applies; docs/opensim-compatibility.md#outputs):
///      ground side: force +F, moment M + p_CoP × F (about the ground origin);
///      foot side:   force −F, moment −(M + (p_CoP − p_Fo) × F) (about the foot body's origin Fo),
///    with [M; F] the reaction on the foot at the CoP p_CoP (N·m, N) and p_Fo the foot origin at the
///    frame's pose (`TrialFrame::foot_origin_G`). The ground side's force is the reaction on the foot
///    (the simulated ground reaction force). stance's wrench at the CoP is then written as well, as
///    `<name>_stance_contact_wrench_at_cop.sto` with stance's columns above.
///
/// The `measured` columns, right after `total`'s (what the measured ground reactions imply, to set
/// beside the total; docs/opensim-compatibility.md#outputs):
///  - mass centre: `measured_X Y Z` = (Σ measured ground reaction forces)/m + g (m/s², ground), the
///    acceleration the measured loads give the mass centre, written only when the model's root
///    translates freely and there are contacts (otherwise a joint to ground carries an unmeasured
///    force, and a header note says why the column is absent);
///  - reactions, both formats: `measured_<contact>_…` = the measured load as the reaction wrench on the
///    foot at the measured CoP, [T; F] (the free torque and the force), and in OpenSim's format its two
///    sides computed from it as the reactions' are; in every frame, loaded or not.
///
/// Numbers: stance's format writes the shortest form that reads back exactly; OpenSim's writes
/// `output_precision` decimal places, as OpenSim's AnalyzeTool (io::StorageWriteOptions).
/// In every file, a frame's columns are the contributors of that frame; rows are the analysed frames.
///
/// Needs pugixml only through the headers it includes: use it through the `stance::osim` target.

#include "stance/trial/analyze.hpp"
#include "stance/io/file_error.hpp"
#include "stance/io/storage.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace stance::trial {

/// Which program's files `write_iaa_outputs` writes (see the top of this header).
enum class OutputFormat {
  Stance,  ///< stance's: reactions at the CoP, body α in rad/s², numbers that read back exactly
  OpenSim  ///< OpenSim's: reactions per constraint side about body origins, body α in deg/s² with in_degrees, output_precision
};

inline const char* to_string(OutputFormat f) { return f == OutputFormat::OpenSim ? "opensim" : "stance"; }

struct OutputOptions {
  std::string directory = ".";  ///< created if missing
  std::string name = "stance";  ///< file prefix: `<name>_InducedAccelerations_…`
  /// Coordinates to write one file each for (names of model coordinates); empty: none.
  std::vector<std::string> coordinates;
  bool in_degrees = true;                 ///< rotational coordinates in deg/s² (and, OpenSim format, body α)
  bool center_of_mass = true;             ///< write the whole-body mass-centre file
  bool constraint_reactions = false;      ///< write the reactions file (needs contacts)
  OutputFormat format = OutputFormat::Stance;
  /// OpenSim format: decimal places of every number, time included (the AnalyzeTool's
  /// `output_precision`, 0–30; OpenSim's default 8). Stance format: unused (numbers read back exactly).
  int output_precision = 8;
  /// With `in_degrees`, also multiply translational coordinates' accelerations by 180/π, as OpenSim
  /// does (their files then say inDegrees=yes and hold "m/s² × 180/π"). Off by default: stance
  /// converts angles only (docs/opensim-compatibility.md#degrees). Either format.
  bool opensim_degrees_for_translations = false;
  /// OpenSim format: per contact, whether its constraint lists the foot before ground (a
  /// PointConstraint or WeldConstraint whose body_1 is the foot), which puts the foot side's columns
  /// first, as OpenSim orders them by the constraint's bodies. Empty: ground first for every contact
  /// (a RollingOnSurfaceConstraint's surface body comes first).
  std::vector<bool> foot_side_first;
  /// Free-text lines added to every file's header (e.g. how u was obtained). No '=' allowed in them.
  std::vector<std::string> notes;
};

namespace detail {

inline constexpr double kPi = 3.14159265358979323846;

inline std::string output_path(const OutputOptions& o, const std::string& what) {
  return (std::filesystem::path(o.directory) / (o.name + "_InducedAccelerations_" + what + ".sto")).string();
}

/// Writes `table` with `io::write_storage`, then inserts `comments` as free-text header lines after
/// the name line (OpenSim and `io::read_storage` skip such lines).
inline void write_with_comments(const std::string& path, const io::Table& table, const std::vector<std::string>& comments,
                                const io::StorageWriteOptions& format = {}) {
  io::write_storage(path, table, format);
  if (comments.empty()) return;
  std::ifstream in(path);
  std::stringstream all;
  all << in.rdbuf();
  in.close();
  const std::string text = all.str();
  const std::size_t eol = text.find('\n');
  std::string out = text.substr(0, eol + 1);
  for (const std::string& c : comments) {
    require(c.find('=') == std::string::npos && c.find('\n') == std::string::npos,
            "write_iaa_outputs: a header note may not hold '=' or a line break: ", c);
    out += c + "\n";
  }
  out += text.substr(eol + 1);
  std::ofstream file(path, std::ios::trunc);
  file << out;
  if (!file) io::fail_at(io::FileLocation{path, 0, 0}, "cannot write the file");
}

inline io::Table frame_table(const TrialResult& r, const std::string& name) {
  io::Table t;
  t.name = name;
  for (const TrialFrame& f : r.frames) t.time.push_back(f.time);
  return t;
}

/// The column groups of a file, in order: each contributor (its index in `TrialResult::contributors`),
/// with the `measured` group (index kMeasured) right after `total` when `measured` is set.
inline constexpr Eigen::Index kMeasured = -1;
inline std::vector<Eigen::Index> column_groups(const TrialResult& r, bool measured) {
  std::vector<Eigen::Index> out;
  for (std::size_t j = 0; j < r.contributors.size(); ++j) {
    out.push_back(static_cast<Eigen::Index>(j));
    if (measured && r.contributors[j] == "total") out.push_back(kMeasured);
  }
  if (measured && std::find(r.contributors.begin(), r.contributors.end(), "total") == r.contributors.end())
    out.insert(out.begin(), kMeasured);
  return out;
}

inline std::string group_name(const TrialResult& r, Eigen::Index j) {
  return j == kMeasured ? std::string("measured") : r.contributors[static_cast<std::size_t>(j)];
}

/// Whether the mass-centre file has a `measured` column: the measured loads determine the mass
/// centre's acceleration only when they are all the external forces, i.e. when the model's root
/// translates freely (no joint to ground carries an unmeasured force) and there are measured loads.
inline bool com_has_measured(const TrialResult& r) { return r.two_way_applicable && !r.contacts.empty(); }

/// The wrench on the foot at the CoP, [M; F] (N·m, N, ground axes), of contact c in group j of a
/// frame: contributor j's reaction, or for `measured` the measured force and free torque.
inline Vector6<double> reaction_at_cop(const TrialFrame& frame, std::size_t c, Eigen::Index j) {
  Vector6<double> W;
  if (j == kMeasured) {
    W << (c < frame.measured_torque_G.size() ? frame.measured_torque_G[c] : Eigen::Vector3d::Zero()), frame.inputs.at(c).force_G;
  } else {
    W = frame.result.reactions.at(c).col(j);
  }
  return W;
}

/// stance's reactions table: per column group (contributors, `measured` after `total`) and contact,
/// the wrench on the foot at the CoP, `<c>_<contact>_Fx Fy Fz Mx My Mz`.
inline io::Table wrench_at_cop_table(const TrialResult& r, const std::string& name) {
  io::Table t = frame_table(r, name);
  t.in_degrees = false;
  const std::vector<Eigen::Index> groups = column_groups(r, true);
  const std::size_t nc = r.contacts.size();
  for (Eigen::Index j : groups)
    for (const std::string& contact : r.contacts)
      for (const char* part : {"_Fx", "_Fy", "_Fz", "_Mx", "_My", "_Mz"}) t.labels.push_back(group_name(r, j) + "_" + contact + part);
  t.values.resize(static_cast<Eigen::Index>(r.frames.size()), static_cast<Eigen::Index>(6 * nc * groups.size()));
  for (Eigen::Index i = 0; i < t.values.rows(); ++i) {
    const TrialFrame& frame = r.frames[static_cast<std::size_t>(i)];
    Eigen::Index base = 0;
    for (Eigen::Index j : groups)
      for (std::size_t c = 0; c < nc; ++c, base += 6) {
        const Vector6<double> W = reaction_at_cop(frame, c, j);  // [M; F]
        t.values.row(i).segment<3>(base) = W.tail<3>().transpose();
        t.values.row(i).segment<3>(base + 3) = W.head<3>().transpose();
      }
  }
  return t;
}

/// OpenSim's two sides of contact c's reaction in column group j of a frame (`reaction_at_cop`), [F; M]
/// each (see the top of this header): `ground` about the ground origin, `foot` about the foot origin. A contact with no
/// reaction (not loaded, so its CoP may be NaN) has two zero sides.
inline void opensim_reaction_sides(const TrialFrame& frame, std::size_t c, Eigen::Index j, Vector6<double>& ground,
                                   Vector6<double>& foot) {
  const Vector6<double> W = reaction_at_cop(frame, c, j);  // [M; F] on the foot at the CoP
  const Eigen::Vector3d M = W.head<3>(), F = W.tail<3>();
  ground.setZero();
  foot.setZero();
  if (M.isZero(0.0) && F.isZero(0.0)) return;
  const Eigen::Vector3d& cop = frame.inputs.at(c).cop_G;
  const Eigen::Vector3d& origin = frame.foot_origin_G.at(c);
  require(cop.allFinite() && origin.allFinite(), "write_iaa_outputs: frame at t = ", frame.time, " s has a reaction on contact ",
          c, " but no finite CoP or foot origin");
  ground << F, M + cop.cross(F);
  foot << -F, -(M + (cop - origin).cross(F));
}

}  // namespace detail

/// Writes the files described at the top of this header; returns their paths, in the order written.
/// @throws std::invalid_argument for a coordinate that is not in the result, reactions asked without
///         contacts, a note with '=', an output_precision outside 0–30 or one at which two frame
///         times print the same, foot_side_first not of one entry per contact; io::FileError when
///         the directory or a file cannot be written.
inline std::vector<std::string> write_iaa_outputs(const TrialResult& r, const Model<double>& model, const OutputOptions& o) {
  require(!r.frames.empty(), "write_iaa_outputs: no frames to write");
  const bool opensim = o.format == OutputFormat::OpenSim;
  require(!opensim || (o.output_precision >= 0 && o.output_precision <= 30), "write_iaa_outputs: output_precision is ",
          o.output_precision, "; OpenSim's format writes 0 to 30 decimal places");
  require(o.foot_side_first.empty() || o.foot_side_first.size() == r.contacts.size(), "write_iaa_outputs: foot_side_first has ",
          o.foot_side_first.size(), " entries for ", r.contacts.size(), " contacts");
  io::StorageWriteOptions numbers;
  if (opensim) numbers.fixed_decimals = o.output_precision;
  std::error_code ec;
  std::filesystem::create_directories(o.directory, ec);
  if (ec) io::fail_at(io::FileLocation{o.directory, 0, 0}, "cannot create the output directory: ", ec.message());
  std::vector<std::string> comments = o.notes;
  comments.push_back("stance induced acceleration analysis; contributors " + std::to_string(r.contributors.size()) +
                     ", ground frame (Y up), SI units unless inDegrees says otherwise; " + to_string(o.format) + " format" +
                     (opensim ? ", " + std::to_string(o.output_precision) + " decimal places" : std::string()));
  const Eigen::Index rows = static_cast<Eigen::Index>(r.frames.size());
  const Eigen::Index k = static_cast<Eigen::Index>(r.contributors.size());
  const double to_degrees = 180.0 / detail::kPi;
  std::vector<std::string> written;

  if (o.center_of_mass) {
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_center_of_mass");
    t.in_degrees = false;
    const bool measured = detail::com_has_measured(r);
    const std::vector<Eigen::Index> groups = detail::column_groups(r, measured);
    for (Eigen::Index j : groups)
      for (const char* axis : {"_X", "_Y", "_Z"}) t.labels.push_back(detail::group_name(r, j) + axis);
    t.values.resize(rows, static_cast<Eigen::Index>(3 * groups.size()));
    const double mass = model.total_mass();
    for (Eigen::Index i = 0; i < rows; ++i) {
      const TrialFrame& frame = r.frames[static_cast<std::size_t>(i)];
      for (std::size_t g = 0; g < groups.size(); ++g)
        t.values.row(i).segment<3>(static_cast<Eigen::Index>(3 * g)) =
            (groups[g] == detail::kMeasured ? detail::measured_com_acceleration(model, mass, frame)
                                            : Eigen::Vector3d(frame.result.com.col(groups[g])))
                .transpose();
    }
    std::vector<std::string> notes = comments;
    notes.push_back(measured ? "measured_X Y Z: what the measured ground reactions imply, (sum of the measured forces)/mass + g "
                               "(m/s^2), beside total; compare them (check com_vs_measured)"
                             : std::string("no measured column: ") +
                                   (r.contacts.empty() ? "no measured ground reactions"
                                                       : "the model's root does not translate freely, so its joint to ground "
                                                         "carries a force no file measures"));
    written.push_back(detail::output_path(o, "center_of_mass"));
    detail::write_with_comments(written.back(), t, notes, numbers);
  }

  for (const std::string& name : o.coordinates) {
    int index = -1;
    for (std::size_t i = 0; i < r.coordinates.size(); ++i)
      if (r.coordinates[i] == name) index = static_cast<int>(i);
    require(index >= 0, "write_iaa_outputs: '", name, "' is not a coordinate of model '", model.name(), "'");
    const bool rotational = model.coordinate(index).kind == CoordinateKind::Rotational;
    const bool degrees = o.in_degrees && (rotational || o.opensim_degrees_for_translations);
    const double scale = degrees ? to_degrees : 1.0;
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_" + name);
    t.in_degrees = degrees;
    t.labels = r.contributors;
    t.values.resize(rows, k);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const iaa::FrameResult<double>& f = r.frames[static_cast<std::size_t>(i)].result;
      require(f.qdd.rows() == model.nv(), "write_iaa_outputs: the frames hold no q̈ (EngineOptions::compute_qdd was off)");
      for (Eigen::Index j = 0; j < k; ++j) t.values(i, j) = scale * f.qdd(index, j);
    }
    std::vector<std::string> notes = comments;
    notes.push_back(rotational ? (o.in_degrees ? "rotational coordinate, deg/s^2" : "rotational coordinate, rad/s^2")
                    : degrees  ? "translational coordinate, m/s^2 times 180/pi (OpenSim's in_degrees on translations)"
                               : "translational coordinate, m/s^2 (never converted to degrees)");
    written.push_back(detail::output_path(o, name));
    detail::write_with_comments(written.back(), t, notes, numbers);
  }

  const bool body_degrees = opensim && o.in_degrees;
  for (std::size_t b = 0; b < r.bodies.size(); ++b) {
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_" + r.bodies[b]);
    t.in_degrees = body_degrees;
    for (const std::string& c : r.contributors)
      for (const char* axis : {"_X", "_Y", "_Z", "_Ox", "_Oy", "_Oz"}) t.labels.push_back(c + axis);
    t.values.resize(rows, 6 * k);
    const double scale = body_degrees ? to_degrees : 1.0;
    for (Eigen::Index i = 0; i < rows; ++i) {
      const auto& A = r.frames[static_cast<std::size_t>(i)].result.bodies.at(b);  // [α; a_cm]
      for (Eigen::Index j = 0; j < k; ++j)
        for (int a = 0; a < 3; ++a) {
          t.values(i, 6 * j + a) = A(3 + a, j);
          t.values(i, 6 * j + 3 + a) = scale * A(a, j);
        }
    }
    std::vector<std::string> notes = comments;
    notes.push_back(std::string("mass-centre linear acceleration m/s^2 (X Y Z) and angular acceleration ") +
                    (body_degrees ? "deg/s^2" : "rad/s^2") + " (Ox Oy Oz)");
    written.push_back(detail::output_path(o, r.bodies[b]));
    detail::write_with_comments(written.back(), t, notes, numbers);
  }

  if (o.constraint_reactions) {
    require(!r.contacts.empty(), "write_iaa_outputs: constraint reactions asked for, but the trial has no contacts");
    const std::string reactions_name = o.name + "_InducedAccelerations_induced_constraint_reactions";
    const std::string cop_note = "the reaction wrench ON THE FOOT at the contact's measured CoP (N and N m, ground axes)";
    const std::string measured_note =
        "measured_<contact>_...: beside total, the measured ground reaction as the same wrench (the measured force and "
        "free torque at the measured CoP), in every frame, loaded or not";
    if (!opensim) {
      std::vector<std::string> notes = comments;
      notes.push_back("stance reports " + cop_note + ".");
      notes.push_back(measured_note + ".");
      notes.push_back(
          "OpenSim reports the ground side and the foot side about each body's origin: its ground-side forces "
          "equal these forces, its moments differ by (CoP - origin) x F (--format opensim writes its columns).");
      written.push_back(detail::output_path(o, "induced_constraint_reactions"));
      detail::write_with_comments(written.back(), detail::wrench_at_cop_table(r, reactions_name), notes, numbers);
    } else {
      require(r.contact_bodies.size() == r.contacts.size(), "write_iaa_outputs: the result names no foot body per contact");
      io::Table t = detail::frame_table(r, reactions_name);
      t.in_degrees = false;
      const std::size_t nc = r.contacts.size();
      const std::string& ground = model.body(0).name;
      const auto foot_first = [&](std::size_t c) { return !o.foot_side_first.empty() && o.foot_side_first[c]; };
      const std::vector<Eigen::Index> groups = detail::column_groups(r, true);
      for (Eigen::Index j : groups)
        for (std::size_t c = 0; c < nc; ++c)
          for (int side = 0; side < 2; ++side) {
            const bool foot = (side == 0) == foot_first(c);
            for (const char* part : {"_Fx", "_Fy", "_Fz", "_Mx", "_My", "_Mz"})
              t.labels.push_back(detail::group_name(r, j) + "_" + r.contacts[c] + "_" + (foot ? r.contact_bodies[c] : ground) + part);
          }
      t.values.resize(rows, static_cast<Eigen::Index>(12 * nc * groups.size()));
      Vector6<double> ground_side, foot_side;
      for (Eigen::Index i = 0; i < rows; ++i) {
        const TrialFrame& frame = r.frames[static_cast<std::size_t>(i)];
        Eigen::Index column = 0;
        for (Eigen::Index j : groups)
          for (std::size_t c = 0; c < nc; ++c) {
            detail::opensim_reaction_sides(frame, c, j, ground_side, foot_side);
            t.values.row(i).segment<6>(column) = (foot_first(c) ? foot_side : ground_side).transpose();
            t.values.row(i).segment<6>(column + 6) = (foot_first(c) ? ground_side : foot_side).transpose();
            column += 12;
          }
      }
      std::vector<std::string> notes = comments;
      notes.push_back(
          "OpenSim's columns: per contributor and constraint, its two sides <frame>_Fx Fy Fz Mx My Mz in the constraint's "
          "body order, ground axes, with OpenSim's signs (Simbody's constraint body forces).");
      notes.push_back(
          "ground side: +F and M + p_CoP x F about the ground origin; foot side: -F and -(M + (p_CoP - p_origin) x F) "
          "about the foot body's origin, with [M; F] " +
          cop_note + ".");
      notes.push_back(measured_note + ", as its two sides.");
      notes.push_back("stance's wrench at the CoP itself: " + o.name + "_stance_contact_wrench_at_cop.sto");
      written.push_back(detail::output_path(o, "induced_constraint_reactions"));
      detail::write_with_comments(written.back(), t, notes, numbers);

      std::vector<std::string> cop_notes = comments;
      cop_notes.push_back("stance's columns: per contributor and contact, " + cop_note + ".");
      cop_notes.push_back(measured_note + ".");
      written.push_back((std::filesystem::path(o.directory) / (o.name + "_stance_contact_wrench_at_cop.sto")).string());
      detail::write_with_comments(written.back(), detail::wrench_at_cop_table(r, o.name + "_stance_contact_wrench_at_cop"),
                                  cop_notes, numbers);
    }
  }
  return written;
}

}  // namespace stance::trial
