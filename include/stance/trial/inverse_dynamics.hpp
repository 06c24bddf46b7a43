#pragma once
/// Inverse dynamics of whole trials under measured ground reactions (docs/design.md#algorithms,
/// #induced-acceleration-analysis, #files): the joint moments that become the actuator contributors of
/// the induced acceleration analysis.
///
/// Per frame, τ = RNEA(q, u, u̇) − Σ_feet Jᵀ w_ext (`inverse_dynamics`, in
/// `detail/frame_inverse_dynamics.hpp`). The trial driver `run_inverse_dynamics` mirrors OpenSim's
/// InverseDynamicsTool (OpenSim/Tools/InverseDynamicsTool.cpp, 4.x; read, not copied):
/// 1. the coordinates file is read; rotational coordinates are converted from degrees to radians when
///    the file is in degrees (translations never are); a coordinate the file lacks is held at its
///    default value (OpenSim: a Constant), with a warning;
/// 2. if the low-pass cutoff is ≥ 0, the table is padded by n/2 rows, resampled if its steps are not
///    uniform, and filtered by OpenSim's 3rd-order Butterworth forward and backward
///    (`signal::opensim_filter_coordinates`);
/// 3. q, u = q̇ and u̇ = q̈ come from quintic interpolating splines of that table (OpenSim's
///    GCVSplineSet(5, …)), evaluated at the table's own rows inside the time range, chosen as
///    OpenSim's Storage::findIndex does (`signal::opensim_tool_frames`) — with a filter they can lie
///    in the padding, before the first or after the last row of the file;
/// 4. the ExternalLoads' forces act at their points (`GroundReactions`, OpenSim's interpolation by
///    default);
/// 5. constraints, locked coordinates and couplers are ignored, as OpenSim's InverseDynamicsSolver
///    ignores them (calcResidualForceIgnoringConstraints): every coordinate gets the generalized force
///    its prescribed acceleration needs. Locked coordinates are listed in the warnings.
/// OpenSim also subtracts the model's own forces that are not excluded (it excludes muscles in the
/// bundled setups); stance's models carry no forces, so none are subtracted.
/// When u and u̇ tables are available (CMC's Kinematics_u and _dudt files), the second driver uses
/// them as they are, at the rows of the coordinates table.
///
/// Needs pugixml (ExternalLoads): use it through the `stance::osim` target.

#include "stance/algorithm/inverse_dynamics.hpp"
#include "stance/trial/ground_reactions.hpp"
#include "stance/io/file_error.hpp"
#include "stance/io/storage.hpp"
#include "stance/model/data.hpp"
#include "stance/signal/butterworth.hpp"
#include "stance/signal/gcv_spline.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace stance::trial {

/// Seconds. The default extrapolation limit of the ground reactions in `run_inverse_dynamics`: OpenSim's
/// filtered frame times are accumulated sums of a step printed with 8 decimals (0.01666666 s for
/// 60 Hz), which drift from the true grid by up to 6.7e-9 s per step; the gait10dof18musc trial's
/// first frame is at −5e-7 s, before its GRF data starting at 0. 1e-5 s covers 1500 such steps, and is
/// far below one GRF sample (1/600 s), so a real gap between the files is still an error.
inline constexpr double kDefaultGrfExtrapolationLimit = 1e-5;

struct InverseDynamicsOptions {
  /// Seconds: OpenSim's <time_range>. Frames are chosen as `signal::opensim_tool_frames` does.
  double time_begin = -std::numeric_limits<double>::infinity();
  double time_end = std::numeric_limits<double>::infinity();
  /// Hz: OpenSim's <lowpass_cutoff_frequency_for_coordinates>; negative (default −1) means no filter.
  /// Ignored by the u/u̇-table driver (OpenSim filters only the coordinates file).
  double lowpass_cutoff_hz = -1.0;
  /// Units of the rotational columns of every kinematics table (`io::AngleUnits::Degrees` for files
  /// whose header is wrong; see the data's PROVENANCE files).
  io::AngleUnits angle_units = io::AngleUnits::FromHeader;
  /// Coordinates missing from a table are held at their default value (speeds and accelerations 0),
  /// with a warning, as OpenSim does; false makes it an error.
  bool allow_missing_coordinates = true;
  /// OpenSim's <external_loads_file>: an ExternalLoads XML, read with `GroundReactions::read`.
  /// "" (and no `ground_reactions`) means no external loads.
  std::string external_loads_file;
  /// Ground reactions already built; exclusive with `external_loads_file`.
  std::shared_ptr<const GroundReactions> ground_reactions;
  /// How `external_loads_file` is interpolated (not used with `ground_reactions`, which carries its own).
  GroundReactionOptions ground_reaction_options{GrfInterpolation::OpenSim, kDefaultGrfExtrapolationLimit};
};

/// Where u and u̇ came from.
enum class KinematicsSource {
  Splines,  ///< differentiated quintic interpolating splines of the coordinates (OpenSim's ID tool)
  Tables,   ///< given u and u̇ tables
};

struct InverseDynamicsResult {
  std::vector<double> times;            ///< s, one per frame
  std::vector<std::string> coordinates;  ///< the model's coordinate names, in q order
  /// OpenSim's column labels: `<coord>_moment` for rotational, `<coord>_force` for translational
  /// coordinates, in q order.
  std::vector<std::string> labels;
  /// frames × nq generalized forces, N·m (rotational) or N (translational).
  Eigen::MatrixXd generalized_forces;
  /// frames × nq kinematics the forces were computed from, SI (rad, m; per s; per s²).
  Eigen::MatrixXd q, u, udot;
  KinematicsSource kinematics_source = KinematicsSource::Splines;
  /// Human-readable: how q, u, u̇ were obtained (filter, padding, resampling, splines or tables).
  std::string kinematics;
  /// Hz; negative when the coordinates were not filtered.
  double lowpass_cutoff_hz = -1.0;
  /// How the ground reactions were interpolated; empty when there were none.
  std::optional<GrfInterpolation> grf_interpolation;
  /// Human-readable: the ExternalLoads and data files and the interpolation, or "none".
  std::string ground_reactions;
  /// Frames whose time lies outside the coordinates file's first and last row (in OpenSim's padding).
  int frames_outside_coordinates = 0;
  /// Missing coordinates, locked coordinates, GRF continued past its data, table warnings, ...
  std::vector<std::string> warnings;

  Eigen::Index num_frames() const { return static_cast<Eigen::Index>(times.size()); }

  /// The column of a coordinate, by coordinate name or by label (`hip_flexion_r` or
  /// `hip_flexion_r_moment`).
  /// @throws std::invalid_argument naming it when there is no such coordinate.
  Eigen::Index column(const std::string& name) const {
    for (std::size_t i = 0; i < coordinates.size(); ++i)
      if (coordinates[i] == name || labels[i] == name) return static_cast<Eigen::Index>(i);
    throw std::invalid_argument("InverseDynamicsResult: no coordinate or label '" + name + "'");
  }

  /// The generalized forces as an OpenSim storage table ("Inverse Dynamics Generalized Forces",
  /// inDegrees=no, OpenSim's labels), ready for `io::write_storage`.
  io::Table to_table() const {
    io::Table table;
    table.name = "Inverse Dynamics Generalized Forces";
    table.labels = labels;
    table.time = times;
    table.values = generalized_forces;
    table.in_degrees = false;
    return table;
  }
};

namespace detail {

/// OpenSim's label of a coordinate's generalized force.
inline std::string generalized_force_label(const Coordinate<double>& c) {
  return c.name + (c.kind == CoordinateKind::Rotational ? "_moment" : "_force");
}

inline std::string table_name_for_messages(const io::Table& table) {
  return table.file.empty() ? "<table '" + table.name + "' built in code>" : table.file;
}

/// The ground reactions the options ask for (null for none).
inline std::shared_ptr<const GroundReactions> ground_reactions_of(const Model<double>& model,
                                                                  const InverseDynamicsOptions& options) {
  require(!(options.ground_reactions && !options.external_loads_file.empty()),
          "run_inverse_dynamics: give either external_loads_file ('", options.external_loads_file,
          "') or ground_reactions, not both");
  if (options.ground_reactions) return options.ground_reactions;
  if (options.external_loads_file.empty()) return nullptr;
  return std::make_shared<const GroundReactions>(
      GroundReactions::read(options.external_loads_file, model, options.ground_reaction_options));
}

inline void check_time_range(const InverseDynamicsOptions& options) {
  require(!std::isnan(options.time_begin) && !std::isnan(options.time_end) && options.time_begin <= options.time_end,
          "run_inverse_dynamics: time range [", options.time_begin, ", ", options.time_end, "] s is empty or not a number");
}

/// The frames OpenSim's tool reports among `times`, after checking that the time range overlaps them.
/// An unbounded end of the range stands for the table's own first or last row: `times` may extend
/// beyond them into the padding added before filtering, where no ground reaction is measured.
inline std::pair<Eigen::Index, Eigen::Index> tool_frames(const Eigen::VectorXd& times, const InverseDynamicsOptions& options,
                                                         const io::Table& table) {
  const double first = times(0), last = times(times.size() - 1);
  require(options.time_begin <= last && options.time_end >= first, "run_inverse_dynamics: the time range [",
          options.time_begin, ", ", options.time_end, "] s does not overlap the times [", first, ", ", last, "] s of ",
          table_name_for_messages(table));
  const double begin = std::isinf(options.time_begin) && !table.time.empty() ? table.time.front() : options.time_begin;
  const double end = std::isinf(options.time_end) && !table.time.empty() ? table.time.back() : options.time_end;
  return signal::opensim_tool_frames(times, begin, end);
}

/// Runs the frames: τ = inverse_dynamics(q, u, u̇, GRF(t)) for every row of result.q/u/udot, and the
/// bookkeeping shared by both drivers.
inline void run_frames(const Model<double>& model, const io::Table& coordinates,
                       const std::shared_ptr<const GroundReactions>& grf, InverseDynamicsResult& result) {
  const Eigen::Index n = result.num_frames();
  const double first = coordinates.time.front(), last = coordinates.time.back();
  for (const double t : result.times)
    if (t < first || t > last) ++result.frames_outside_coordinates;
  if (result.frames_outside_coordinates > 0)
    result.warnings.push_back(stance::detail::concat(
        result.frames_outside_coordinates, " frame(s) lie outside the rows of ", table_name_for_messages(coordinates),
        " ([", first, ", ", last, "] s), in the padding added before filtering (as in OpenSim)"));
  for (int i = 0; i < model.nq(); ++i)
    if (model.coordinate(i).locked)
      result.warnings.push_back("coordinate '" + model.coordinate(i).name +
                                "' is locked in the model; the lock is ignored (as by OpenSim's inverse dynamics): its "
                                "generalized force is what its prescribed motion needs");

  if (grf) {
    result.grf_interpolation = grf->interpolation();
    result.ground_reactions = stance::detail::concat(grf->size(), " ExternalForce(s) of ", grf->loads_file(), ", data ",
                                                     grf->data_file(), ", ", to_string(grf->interpolation()));
    if (!grf->disabled().empty())
      result.warnings.push_back("disabled ExternalForce(s) not applied: " + io::detail::quoted_list(grf->disabled()));
    int outside = 0;
    double worst = 0.0;
    for (const double t : result.times) {
      const double gap = std::max(grf->first_time() - t, t - grf->last_time());
      if (gap > 0.0 && grf->covers(t)) {
        ++outside;
        worst = std::max(worst, gap);
      }
    }
    if (outside > 0)
      result.warnings.push_back(stance::detail::concat(
          outside, " frame(s) lie up to ", worst, " s outside the ground reaction data [", grf->first_time(), ", ",
          grf->last_time(), "] s of ", grf->data_file(), "; there the interpolant is continued, as OpenSim does"));
  } else {
    result.ground_reactions = "none";
  }

  Data<double> data(model);
  std::vector<ExternalWrench<double>> wrenches;
  result.generalized_forces.resize(n, model.nq());
  for (Eigen::Index f = 0; f < n; ++f) {
    if (grf) {
      try {
        grf->evaluate(result.times[static_cast<std::size_t>(f)], wrenches);
      } catch (const io::FileError& e) {  // a frame outside the GRF data: say which kinematics asked for it
        throw io::FileError(e.where(), e.detail() + "; frame " + std::to_string(f + 1) + " of the kinematics from " +
                                           table_name_for_messages(coordinates));
      }
    }
    result.generalized_forces.row(f) =
        inverse_dynamics(model, data, result.q.row(f).transpose(), result.u.row(f).transpose(),
                         result.udot.row(f).transpose(), wrenches)
            .transpose();
  }
}

inline InverseDynamicsResult start_result(const Model<double>& model) {
  InverseDynamicsResult result;
  for (int i = 0; i < model.nq(); ++i) {
    result.coordinates.push_back(model.coordinate(i).name);
    result.labels.push_back(generalized_force_label(model.coordinate(i)));
  }
  return result;
}

inline void append_table_warnings(const io::Table& table, std::vector<std::string>& warnings) {
  for (const std::string& w : table.warnings) warnings.push_back(table_name_for_messages(table) + ": " + w);
}

}  // namespace detail

/// Inverse dynamics of a trial from its coordinates, as OpenSim's InverseDynamicsTool computes it (see
/// the top of this header): optional low-pass filter, quintic-spline derivatives, OpenSim's frames,
/// ground reactions from the options.
/// @param coordinates  a coordinates table (IK `.mot`, or a states/Kinematics_q file), labels as
///                     `io::find_coordinate_columns` accepts them.
/// @throws io::FileError naming the file for: a coordinate missing (unless allowed), ambiguous or not
///         finite (`io::coordinates_from_table`); fewer than 6 rows (quintic splines need them); the
///         ExternalLoads or its data (`GroundReactions`); a frame outside the ground reaction data
///         (beyond the extrapolation limit), naming the data file, its time range and the frame.
/// @throws std::invalid_argument for an empty time range or one that does not overlap the table, a
///         cutoff of 0 or at or above the Nyquist frequency of the table's smallest step (naming the
///         table), both `external_loads_file` and `ground_reactions`.
inline InverseDynamicsResult run_inverse_dynamics(const Model<double>& model, const io::Table& coordinates,
                                                  const InverseDynamicsOptions& options = {}) {
  detail::check_time_range(options);
  const std::string file = detail::table_name_for_messages(coordinates);
  require(!std::isnan(options.lowpass_cutoff_hz) && options.lowpass_cutoff_hz != 0.0,
          "run_inverse_dynamics: lowpass cutoff ", options.lowpass_cutoff_hz,
          " Hz: give a positive cutoff, or a negative one for no filter");
  InverseDynamicsResult result = detail::start_result(model);
  detail::append_table_warnings(coordinates, result.warnings);
  const Eigen::MatrixXd q_all = io::coordinates_from_table(model, coordinates, io::StateKind::Value, options.angle_units,
                                                           options.allow_missing_coordinates, &result.warnings);
  const io::CoordinateColumns columns = io::find_coordinate_columns(model, coordinates, io::StateKind::Value);
  std::vector<Eigen::Index> present;
  for (int i = 0; i < model.nq(); ++i)
    if (columns.column[static_cast<std::size_t>(i)] >= 0) present.push_back(i);
  if (present.empty())
    io::fail_at(io::FileLocation{file, 0, 0}, "no column of the table is a coordinate of model '", model.name(), "'");
  if (coordinates.rows() < 6)
    io::fail_at(io::FileLocation{file, 0, 0}, "the coordinates have ", coordinates.rows(),
                " row(s); the quintic splines that differentiate them need at least 6");
  Eigen::MatrixXd samples(coordinates.rows(), static_cast<Eigen::Index>(present.size()));
  for (std::size_t j = 0; j < present.size(); ++j) samples.col(static_cast<Eigen::Index>(j)) = q_all.col(present[j]);
  const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(coordinates.time.data(), coordinates.rows());

  // Steps 2–3 of the header comment.
  Eigen::VectorXd knots = t;
  std::string how;
  try {
    if (options.lowpass_cutoff_hz > 0.0) {
      signal::OpenSimFilteredTable filtered = signal::opensim_filter_coordinates(t, samples, options.lowpass_cutoff_hz);
      knots = std::move(filtered.times);
      samples = std::move(filtered.values);
      result.lowpass_cutoff_hz = options.lowpass_cutoff_hz;
      std::ostringstream text;
      text << std::setprecision(10) << "OpenSim's " << options.lowpass_cutoff_hz << " Hz low-pass (padded by "
           << filtered.pad << " rows at each end" << (filtered.resampled ? ", resampled every " : ", step ") << filtered.dt
           << " s, 3rd-order Butterworth forward and backward), then ";
      how = text.str();
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("run_inverse_dynamics: filtering the coordinates of " + file + ": " + e.what());
  }
  const signal::GcvSpline spline(knots, samples, signal::GcvSplineOptions::interpolating(5));
  result.kinematics = how + "quintic interpolating splines (OpenSim's GCVSplineSet(5)) of the coordinates of " + file;
  result.kinematics_source = KinematicsSource::Splines;

  const auto [first, last] = detail::tool_frames(knots, options, coordinates);
  const Eigen::Index n = last - first + 1;
  const Eigen::VectorXd frame_times = knots.segment(first, n);
  result.times.assign(frame_times.data(), frame_times.data() + n);
  result.q.resize(n, model.nq());
  result.u.setZero(n, model.nq());
  result.udot.setZero(n, model.nq());
  for (int i = 0; i < model.nq(); ++i) result.q.col(i).setConstant(model.coordinate(i).default_value);
  const std::array<Eigen::MatrixXd, 3> derivatives{
      {spline.evaluate(frame_times, 0), spline.evaluate(frame_times, 1), spline.evaluate(frame_times, 2)}};
  for (std::size_t j = 0; j < present.size(); ++j) {
    const Eigen::Index c = static_cast<Eigen::Index>(j);
    result.q.col(present[j]) = derivatives[0].col(c);
    result.u.col(present[j]) = derivatives[1].col(c);
    result.udot.col(present[j]) = derivatives[2].col(c);
  }
  detail::run_frames(model, coordinates, detail::ground_reactions_of(model, options), result);
  return result;
}

/// Inverse dynamics from given q, u and u̇ tables (e.g. CMC's Kinematics_q, _u and _dudt files), at
/// the rows of `coordinates` that the time range selects (`signal::opensim_tool_frames`). No filter,
/// no splines: `options.lowpass_cutoff_hz` is not used. u and u̇ columns are found as
/// `io::find_coordinate_columns` finds speeds (`<coord>_u`, `.../speed`, or bare coordinate names in a
/// table of one quantity per coordinate); `options.angle_units` applies to all three tables.
/// @throws io::FileError naming the file for: a table whose rows or times differ from the
///         coordinates' (by more than 1e-8 s, below the last digit of 8-decimal times); a coordinate
///         missing (unless allowed), ambiguous or not finite; the ground reactions, as
///         `run_inverse_dynamics(model, coordinates, options)`.
/// @throws std::invalid_argument for an empty or non-overlapping time range.
inline InverseDynamicsResult run_inverse_dynamics(const Model<double>& model, const io::Table& coordinates,
                                                  const io::Table& speeds, const io::Table& accelerations,
                                                  const InverseDynamicsOptions& options = {}) {
  detail::check_time_range(options);
  constexpr double kTimeTolerance = 1e-8;
  for (const io::Table* table : {&speeds, &accelerations}) {
    const std::string file = detail::table_name_for_messages(*table);
    if (table->rows() != coordinates.rows())
      io::fail_at(io::FileLocation{file, 0, 0}, "has ", table->rows(), " rows, but the coordinates ",
                  detail::table_name_for_messages(coordinates), " have ", coordinates.rows(),
                  "; u and u̇ must be given at the coordinates' times");
    for (Eigen::Index r = 0; r < coordinates.rows(); ++r) {
      const double tq = coordinates.time[static_cast<std::size_t>(r)], tt = table->time[static_cast<std::size_t>(r)];
      if (!(std::abs(tq - tt) <= kTimeTolerance))
        io::fail_at(io::FileLocation{file, 0, 0}, "row ", r + 1, " is at time ", tt, " s, but row ", r + 1, " of ",
                    detail::table_name_for_messages(coordinates), " is at ", tq, " s");
    }
  }
  InverseDynamicsResult result = detail::start_result(model);
  for (const io::Table* table : {&coordinates, &speeds, &accelerations}) detail::append_table_warnings(*table, result.warnings);
  const Eigen::MatrixXd q = io::coordinates_from_table(model, coordinates, io::StateKind::Value, options.angle_units,
                                                       options.allow_missing_coordinates, &result.warnings);
  const Eigen::MatrixXd u = io::coordinates_from_table(model, speeds, io::StateKind::Speed, options.angle_units,
                                                       options.allow_missing_coordinates, &result.warnings);
  const Eigen::MatrixXd udot = io::coordinates_from_table(model, accelerations, io::StateKind::Speed, options.angle_units,
                                                          options.allow_missing_coordinates, &result.warnings);
  const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(coordinates.time.data(), coordinates.rows());
  const auto [first, last] = detail::tool_frames(t, options, coordinates);
  const Eigen::Index n = last - first + 1;
  result.times.assign(coordinates.time.begin() + first, coordinates.time.begin() + first + n);
  result.q = q.middleRows(first, n);
  result.u = u.middleRows(first, n);
  result.udot = udot.middleRows(first, n);
  result.kinematics_source = KinematicsSource::Tables;
  result.kinematics = "q from " + detail::table_name_for_messages(coordinates) + ", u from " +
                      detail::table_name_for_messages(speeds) + ", u̇ from " +
                      detail::table_name_for_messages(accelerations) + " (as given: no filter, no splines)";
  detail::run_frames(model, coordinates, detail::ground_reactions_of(model, options), result);
  return result;
}

}  // namespace stance::trial
