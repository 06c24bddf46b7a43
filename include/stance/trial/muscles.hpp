#pragma once
/// Muscle contributors of an induced acceleration analysis from an OpenSim MuscleAnalysis: the
/// generalized force of a muscle m is F_m(t) = Σ_c R_{m,c}(t) e_c f_m(t), with R_{m,c} its moment
/// arm about coordinate c (`*_MomentArm_<coordinate>.sto`, m for rotations, m/m for translations)
/// and f_m its force (N) from an actuation-force table (`*_Actuation_force.sto`, muscle columns) or a
/// tendon-force table (`*_TendonForce.sto`). OpenSim's moment arm is −∂(path length)/∂q, so R·f is
/// the muscle's generalized force on the coordinate.
///
/// Only the coordinates with a moment-arm file receive muscle forces; the others get none from any
/// muscle (`coordinates()` says which have them). Tables are read at the frame time by linear
/// interpolation between rows; a time outside a table is an error naming the file.
///
/// Columns: each chosen muscle, then each group (the sum of its muscles), then, when the choice does
/// not cover every muscle of the moment-arm files, "other_muscles" with the rest, so that "total"
/// still holds every muscle. A muscle may be in one column only.
///
/// Needs pugixml only through the readers of trial.hpp; this header itself reads .sto files only.

#include "stance/trial/analyze.hpp"
#include "stance/io/storage.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace stance::trial {

/// A column made of several muscles, e.g. vasti = vasmed_r, vasint_r, vaslat_r.
struct MuscleGroup {
  std::string name;
  std::vector<std::string> muscles;
};

/// Which muscle columns to form. Both empty: one column per muscle of the moment-arm files.
struct MuscleSelection {
  std::vector<std::string> muscles;  ///< one column each
  std::vector<MuscleGroup> groups;   ///< one column each, after the muscles
};

/// The columns a selection makes of the muscles `all`: each chosen muscle, each group, then, when the
/// choice does not cover every muscle, "other_muscles" with the rest; with an empty selection one
/// column per muscle. `members[j]` are the indices into `all` of column j's muscles.
struct MuscleColumns {
  std::vector<std::string> names;
  std::vector<std::vector<std::size_t>> members;
};

/// @param unknown called as unknown(muscle, column) for a muscle not in `all`; it must throw.
/// @throws std::invalid_argument for a muscle in two columns, an empty group or a column name used twice.
template <class Unknown>
MuscleColumns muscle_columns(const std::vector<std::string>& all, const MuscleSelection& selection, Unknown&& unknown) {
  MuscleColumns out;
  std::vector<int> column_of(all.size(), -1);
  auto muscle_index = [&](const std::string& muscle, const std::string& column) -> std::size_t {
    const auto it = std::find(all.begin(), all.end(), muscle);
    if (it == all.end()) unknown(muscle, column);
    require(it != all.end(), "muscle contributors: no muscle '", muscle, "' (column '", column, "')");
    const std::size_t m = static_cast<std::size_t>(it - all.begin());
    require(column_of[m] < 0, "muscle contributors: muscle '", muscle, "' is in column '",
            column_of[m] < 0 ? std::string() : out.names[static_cast<std::size_t>(column_of[m])], "' and in column '", column,
            "'; a muscle may be in one column only");
    return m;
  };
  auto add_column = [&](const std::string& name, const std::vector<std::string>& muscles) {
    require(!name.empty(), "muscle contributors: a column has no name");
    require(std::find(out.names.begin(), out.names.end(), name) == out.names.end(), "muscle contributors: column '", name,
            "' is given twice");
    require(!muscles.empty(), "muscle contributors: group '", name, "' has no muscles");
    std::vector<std::size_t> members;
    for (const std::string& m : muscles) {
      members.push_back(muscle_index(m, name));
      column_of[members.back()] = static_cast<int>(out.names.size());
    }
    out.names.push_back(name);
    out.members.push_back(std::move(members));
  };
  if (selection.muscles.empty() && selection.groups.empty()) {
    for (const std::string& m : all) add_column(m, {m});
  } else {
    for (const std::string& m : selection.muscles) add_column(m, {m});
    for (const MuscleGroup& g : selection.groups) add_column(g.name, g.muscles);
    std::vector<std::string> rest;
    for (std::size_t m = 0; m < all.size(); ++m)
      if (column_of[m] < 0) rest.push_back(all[m]);
    if (!rest.empty()) add_column("other_muscles", rest);
  }
  return out;
}

class MuscleForces {
 public:
  /// Reads the muscle forces and every `*_MomentArm_<coordinate>.sto` of `moment_arms_dir` whose
  /// coordinate is one of the model's.
  /// @throws io::FileError naming the file for an unreadable table, a directory without moment-arm
  ///         files, a moment-arm file for a coordinate the model lacks, two files for one coordinate,
  ///         a chosen muscle missing from a table, or a non-finite entry; std::invalid_argument for a
  ///         muscle in two columns, an empty group or a column name used twice.
  MuscleForces(const Model<double>& model, const std::string& forces_file, const std::string& moment_arms_dir,
               const MuscleSelection& selection = {})
      : n_(model.nv()) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(moment_arms_dir, ec))
      io::fail_at(io::FileLocation{moment_arms_dir, 0, 0}, "the moment-arm directory does not exist or is not a directory");
    std::map<int, std::string> by_coordinate;  // model order
    const std::string key = "_MomentArm_";
    for (const fs::directory_entry& entry : fs::directory_iterator(moment_arms_dir, ec)) {
      const std::string file = entry.path().filename().string();
      if (entry.path().extension() != ".sto") continue;
      const std::size_t at = file.rfind(key);
      if (at == std::string::npos) continue;
      const std::string coordinate = file.substr(at + key.size(), file.size() - at - key.size() - 4);
      const std::string path = entry.path().string();
      int index = -1;
      try {
        index = model.coordinate_index(coordinate);
      } catch (const std::invalid_argument&) {
        io::fail_at(io::FileLocation{path, 0, 0}, "moment arms of coordinate '", coordinate, "', which the model '",
                    model.name(), "' does not have");
      }
      const auto [it, inserted] = by_coordinate.emplace(index, path);
      if (!inserted)
        io::fail_at(io::FileLocation{path, 0, 0}, "a second moment-arm file for coordinate '", coordinate, "' (the first is ",
                    it->second, ")");
    }
    if (by_coordinate.empty())
      io::fail_at(io::FileLocation{moment_arms_dir, 0, 0}, "no moment-arm file *", key, "<coordinate>.sto in the directory");
    for (const auto& [index, path] : by_coordinate) {
      coordinate_index_.push_back(index);
      coordinates_.push_back(model.coordinate(index).name);
      moment_arms_.push_back(io::read_storage(path));
      files_.push_back(path);
    }
    forces_ = io::read_storage(forces_file);

    // The muscles: the moment-arm files' columns, in the first file's order.
    const std::vector<std::string>& all = moment_arms_.front().labels;
    MuscleColumns columns = muscle_columns(all, selection, [&](const std::string& muscle, const std::string& column) {
      io::fail_at(io::detail::table_location(files_.front(), moment_arms_.front().name), "no muscle '", muscle, "' (column '",
                  column, "') among its ", all.size(), " columns");
    });
    names_ = std::move(columns.names);
    members_ = std::move(columns.members);

    // Columns of every muscle in every table, found once.
    muscles_ = all;
    force_column_.resize(all.size());
    arm_column_.assign(moment_arms_.size(), std::vector<Eigen::Index>(all.size(), -1));
    for (std::size_t m = 0; m < all.size(); ++m) {
      if (!forces_.has(all[m]))
        io::fail_at(io::detail::table_location(forces_.file, forces_.name), "no force column for muscle '", all[m],
                    "' (it has moment arms in ", files_.front(), ")");
      force_column_[m] = forces_.column(all[m]);
      for (std::size_t c = 0; c < moment_arms_.size(); ++c) {
        if (!moment_arms_[c].has(all[m]))
          io::fail_at(io::detail::table_location(files_[c], moment_arms_[c].name), "no moment-arm column for muscle '", all[m],
                      "' (it is in ", files_.front(), ")");
        arm_column_[c][m] = moment_arms_[c].column(all[m]);
      }
    }
    check_finite(forces_);
    for (const io::Table& t : moment_arms_) check_finite(t);
  }

  /// Column names: the chosen muscles, the groups, then "other_muscles" if any muscle is left.
  const std::vector<std::string>& names() const { return names_; }
  /// The muscles of column j.
  std::vector<std::string> muscles_of(std::size_t j) const {
    std::vector<std::string> out;
    for (std::size_t m : members_.at(j)) out.push_back(muscles_[m]);
    return out;
  }
  /// Coordinates that had a moment-arm file (model order), and those files.
  const std::vector<std::string>& coordinates() const { return coordinates_; }
  const std::vector<std::string>& moment_arm_files() const { return files_; }
  const std::string& forces_file() const { return forces_.file; }

  /// Moment arm (m or m/m) of a muscle about the c-th coordinate of `coordinates()` at time t (s).
  /// @throws io::FileError naming the file when t is outside it; std::invalid_argument for an unknown muscle.
  double moment_arm(const std::string& muscle, std::size_t c, double t) const {
    const std::size_t m = find_muscle(muscle);
    return io::interpolate(moment_arms_.at(c), io::interpolation_at(moment_arms_[c], t, "moment-arm"), arm_column_[c][m]);
  }
  /// Force (N) of a muscle at time t (s).
  double force(const std::string& muscle, double t) const {
    const std::size_t m = find_muscle(muscle);
    return io::interpolate(forces_, io::interpolation_at(forces_, t, "muscle-force"), force_column_[m]);
  }

  /// The generalized forces (n × names().size(), N·m or N) of every column at time t (s), into F.
  /// @throws io::FileError naming the file when t is outside a table; std::invalid_argument for a
  ///         wrongly sized F.
  void forces(double t, Eigen::Ref<Eigen::MatrixXd> F) const {
    require(F.rows() == n_ && F.cols() == static_cast<Eigen::Index>(names_.size()), "MuscleForces::forces: F is ",
            F.rows(), " x ", F.cols(), ", expected ", n_, " x ", names_.size());
    F.setZero();
    const auto at_force = io::interpolation_at(forces_, t, "muscle-force");
    for (std::size_t c = 0; c < moment_arms_.size(); ++c) {
      const auto at_arm = io::interpolation_at(moment_arms_[c], t, "moment-arm");
      const Eigen::Index row = coordinate_index_[c];
      for (std::size_t j = 0; j < members_.size(); ++j)
        for (std::size_t m : members_[j])
          F(row, static_cast<Eigen::Index>(j)) +=
              io::interpolate(moment_arms_[c], at_arm, arm_column_[c][m]) * io::interpolate(forces_, at_force, force_column_[m]);
    }
  }

  /// The columns for `TrialOptions::extra`; this object must outlive the trial analysis.
  ExtraColumns extra() const {
    ExtraColumns e;
    e.names = names_;
    e.forces = [this](double t, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) { forces(t, F); };
    return e;
  }

  /// Human-readable: the files, the coordinates with moment arms and the columns.
  std::string description() const {
    std::string coords, columns;
    for (const std::string& c : coordinates_) coords += (coords.empty() ? "" : ", ") + c;
    for (std::size_t j = 0; j < names_.size(); ++j) {
      columns += (columns.empty() ? "" : "; ") + names_[j];
      if (members_[j].size() > 1 || muscles_[members_[j][0]] != names_[j]) {
        columns += " =";
        for (std::size_t m : members_[j]) columns += " " + muscles_[m];
      }
    }
    return stance::detail::concat("muscle generalized forces = moment arm x force, forces from ", forces_.file,
                                  ", moment arms of ", coordinates_.size(), " coordinates (", coords,
                                  ") from their MuscleAnalysis files; the other coordinates receive no muscle force; columns: ",
                                  columns);
  }

 private:
  std::size_t find_muscle(const std::string& muscle) const {
    const auto it = std::find(muscles_.begin(), muscles_.end(), muscle);
    require(it != muscles_.end(), "MuscleForces: no muscle '", muscle, "'");
    return static_cast<std::size_t>(it - muscles_.begin());
  }

  void check_finite(const io::Table& table) const {
    for (std::size_t m = 0; m < muscles_.size(); ++m) {
      const Eigen::Index col = &table == &forces_ ? force_column_[m] : table.column(muscles_[m]);
      for (Eigen::Index r = 0; r < table.rows(); ++r)
        if (!std::isfinite(table.values(r, col)))
          io::fail_at(io::detail::table_location(table.file, table.name), "muscle '", muscles_[m], "' at t = ",
                      table.time[static_cast<std::size_t>(r)], " s is not finite");
    }
  }

  int n_ = 0;
  io::Table forces_;
  std::vector<io::Table> moment_arms_;
  std::vector<std::string> files_, coordinates_, muscles_, names_;
  std::vector<int> coordinate_index_;
  std::vector<Eigen::Index> force_column_;
  std::vector<std::vector<Eigen::Index>> arm_column_;  ///< [coordinate file][muscle]
  std::vector<std::vector<std::size_t>> members_;      ///< muscles of each column
};

}  // namespace stance::trial
