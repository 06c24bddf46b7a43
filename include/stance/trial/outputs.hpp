#pragma once
/// The results of `analyze_trial` as OpenSim-compatible storage files (version=1, read back by
/// OpenSim and by `io::read_storage`), named and laid out as OpenSim's InducedAccelerations names
/// them (docs/opensim-compatibility.md), with `<name>` the tool's name:
///  - `<name>_InducedAccelerations_center_of_mass.sto`: per contributor `<c>_X <c>_Y <c>_Z`, the
///    whole-body mass-centre acceleration (m/s², ground);
///  - `<name>_InducedAccelerations_<coordinate>.sto`: `time total <actuators…> gravity velocity`, the
///    coordinate's acceleration. With `in_degrees`, rotational coordinates are in deg/s²; translations
///    stay in m/s² (OpenSim also multiplies translations by 180/π; stance does not, and the file's
///    inDegrees says what its numbers are);
///  - `<name>_InducedAccelerations_<body>.sto`: per contributor `<c>_X <c>_Y <c>_Z <c>_Ox <c>_Oy <c>_Oz`,
///    the linear acceleration of the body's mass centre (m/s²) and the body's angular acceleration
///    (rad/s², never converted), ground axes;
///  - `<name>_InducedAccelerations_induced_constraint_reactions.sto`: per contributor and contact
///    `<c>_<contact>_Fx Fy Fz Mx My Mz`: the reaction wrench ON THE FOOT at the contact's CoP (N and
///    N·m, ground axes). OpenSim reports, per constraint, the ground side and the foot side with moments
///    about each body's origin; its ground-side force columns equal these forces, and its moments
///    differ by the moment arm from the origin to the CoP. A comment line in the file header says so.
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

struct OutputOptions {
  std::string directory = ".";  ///< created if missing
  std::string name = "stance";  ///< file prefix: `<name>_InducedAccelerations_…`
  /// Coordinates to write one file each for (names of model coordinates); empty: none.
  std::vector<std::string> coordinates;
  bool in_degrees = true;                 ///< rotational coordinates in deg/s²
  bool center_of_mass = true;             ///< write the whole-body mass-centre file
  bool constraint_reactions = false;      ///< write the reactions file (needs contacts)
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
inline void write_with_comments(const std::string& path, const io::Table& table, const std::vector<std::string>& comments) {
  io::write_storage(path, table);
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

}  // namespace detail

/// Writes the files described at the top of this header; returns their paths, in the order written.
/// @throws std::invalid_argument for a coordinate that is not in the result, reactions asked without
///         contacts, or a note with '='; io::FileError when the directory or a file cannot be written.
inline std::vector<std::string> write_iaa_outputs(const TrialResult& r, const Model<double>& model, const OutputOptions& o) {
  require(!r.frames.empty(), "write_iaa_outputs: no frames to write");
  std::error_code ec;
  std::filesystem::create_directories(o.directory, ec);
  if (ec) io::fail_at(io::FileLocation{o.directory, 0, 0}, "cannot create the output directory: ", ec.message());
  std::vector<std::string> comments = o.notes;
  comments.push_back("stance induced acceleration analysis; contributors " + std::to_string(r.contributors.size()) +
                     ", ground frame (Y up), SI units unless inDegrees says otherwise");
  const Eigen::Index rows = static_cast<Eigen::Index>(r.frames.size());
  const Eigen::Index k = static_cast<Eigen::Index>(r.contributors.size());
  std::vector<std::string> written;

  if (o.center_of_mass) {
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_center_of_mass");
    t.in_degrees = false;
    for (const std::string& c : r.contributors)
      for (const char* axis : {"_X", "_Y", "_Z"}) t.labels.push_back(c + axis);
    t.values.resize(rows, 3 * k);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < k; ++j)
        for (int a = 0; a < 3; ++a) t.values(i, 3 * j + a) = r.frames[static_cast<std::size_t>(i)].result.com(a, j);
    written.push_back(detail::output_path(o, "center_of_mass"));
    detail::write_with_comments(written.back(), t, comments);
  }

  for (const std::string& name : o.coordinates) {
    int index = -1;
    for (std::size_t i = 0; i < r.coordinates.size(); ++i)
      if (r.coordinates[i] == name) index = static_cast<int>(i);
    require(index >= 0, "write_iaa_outputs: '", name, "' is not a coordinate of model '", model.name(), "'");
    const bool rotational = model.coordinate(index).kind == CoordinateKind::Rotational;
    const double scale = rotational && o.in_degrees ? 180.0 / detail::kPi : 1.0;
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_" + name);
    t.in_degrees = rotational && o.in_degrees;
    t.labels = r.contributors;
    t.values.resize(rows, k);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const iaa::FrameResult<double>& f = r.frames[static_cast<std::size_t>(i)].result;
      require(f.qdd.rows() == model.nv(), "write_iaa_outputs: the frames hold no q̈ (EngineOptions::compute_qdd was off)");
      for (Eigen::Index j = 0; j < k; ++j) t.values(i, j) = scale * f.qdd(index, j);
    }
    std::vector<std::string> notes = comments;
    notes.push_back(rotational ? (o.in_degrees ? "rotational coordinate, deg/s^2" : "rotational coordinate, rad/s^2")
                               : "translational coordinate, m/s^2 (never converted to degrees)");
    written.push_back(detail::output_path(o, name));
    detail::write_with_comments(written.back(), t, notes);
  }

  for (std::size_t b = 0; b < r.bodies.size(); ++b) {
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_" + r.bodies[b]);
    t.in_degrees = false;
    for (const std::string& c : r.contributors)
      for (const char* axis : {"_X", "_Y", "_Z", "_Ox", "_Oy", "_Oz"}) t.labels.push_back(c + axis);
    t.values.resize(rows, 6 * k);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const auto& A = r.frames[static_cast<std::size_t>(i)].result.bodies.at(b);  // [α; a_cm]
      for (Eigen::Index j = 0; j < k; ++j)
        for (int a = 0; a < 3; ++a) {
          t.values(i, 6 * j + a) = A(3 + a, j);
          t.values(i, 6 * j + 3 + a) = A(a, j);
        }
    }
    std::vector<std::string> notes = comments;
    notes.push_back("mass-centre linear acceleration m/s^2 (X Y Z) and angular acceleration rad/s^2 (Ox Oy Oz)");
    written.push_back(detail::output_path(o, r.bodies[b]));
    detail::write_with_comments(written.back(), t, notes);
  }

  if (o.constraint_reactions) {
    require(!r.contacts.empty(), "write_iaa_outputs: constraint reactions asked for, but the trial has no contacts");
    io::Table t = detail::frame_table(r, o.name + "_InducedAccelerations_induced_constraint_reactions");
    t.in_degrees = false;
    const Eigen::Index nc = static_cast<Eigen::Index>(r.contacts.size());
    for (const std::string& c : r.contributors)
      for (const std::string& contact : r.contacts)
        for (const char* part : {"_Fx", "_Fy", "_Fz", "_Mx", "_My", "_Mz"}) t.labels.push_back(c + "_" + contact + part);
    t.values.resize(rows, 6 * nc * k);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const iaa::FrameResult<double>& f = r.frames[static_cast<std::size_t>(i)].result;
      for (Eigen::Index j = 0; j < k; ++j)
        for (Eigen::Index c = 0; c < nc; ++c) {
          const auto& W = f.reactions[static_cast<std::size_t>(c)];  // [M; F]
          const Eigen::Index base = 6 * (j * nc + c);
          for (int a = 0; a < 3; ++a) {
            t.values(i, base + a) = W(3 + a, j);
            t.values(i, base + 3 + a) = W(a, j);
          }
        }
    }
    std::vector<std::string> notes = comments;
    notes.push_back("stance reports the reaction wrench ON THE FOOT at the contact's measured CoP (N and N m, ground axes).");
    notes.push_back("OpenSim reports the ground side and the foot side about each body's origin: its ground-side forces "
                    "equal these forces, its moments differ by (CoP - origin) x F.");
    written.push_back(detail::output_path(o, "induced_constraint_reactions"));
    detail::write_with_comments(written.back(), t, notes);
  }
  return written;
}

}  // namespace stance::trial
