#pragma once
/// The kinematics of a trial: q and u of every row of an OpenSim table, read from a states table or
/// differentiated from a coordinates table, and the rows an OpenSim AnalyzeTool analyses.
///
/// As OpenSim's AnalyzeTool:
///  - frames are rows of the table: the rows from Storage::findIndex(t0) to findIndex(t1)
///    (`signal::opensim_tool_frames`), of which the first and the last are always analysed and the
///    others when `row % step_interval == 0`, row being the 0-based index in the table;
///  - q and u come from a states table by column name (`io::coordinates_from_table`); from a
///    coordinates table, u is the first derivative of natural cubic interpolating splines of q (after
///    an optional zero-phase low-pass, `signal::lowpass_filter`).
/// A time range outside the table is an error (`require_time_range`), never clamped.

#include "stance/io/storage.hpp"
#include "stance/signal/butterworth.hpp"
#include "stance/signal/cubic_spline_fit.hpp"

#include <Eigen/Core>

#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace stance::trial {

/// Where the generalized speeds came from.
enum class SpeedSource {
  StatesTable,       ///< read from the speed columns of a states table
  SplineDerivative,  ///< first derivative of natural cubic splines of the coordinates
};

/// q and u of every row of a table, SI units, in the model's coordinate order.
struct TrialKinematics {
  std::string file;          ///< the table's file ("" if built in code)
  std::vector<double> time;  ///< s, one per row
  Eigen::MatrixXd q, u;      ///< rows × nq (rad, m) and (rad/s, m/s)
  SpeedSource speeds = SpeedSource::StatesTable;
  /// Human-readable: how q and u were obtained (for the summary and the output headers).
  std::string description;
  std::vector<std::string> warnings;
};

/// q and u from a states table (`<coord>`/`<coord>_u` or 4.x `/value`/`/speed` labels).
/// @throws io::FileError naming the file for missing or non-finite coordinates or speeds, and for a
///         table without any speed column: positions only (an IK `.mot`, a `_Kinematics_q.sto`), whose
///         speeds must come from splines (`kinematics_from_coordinates`), never from its own columns.
inline TrialKinematics kinematics_from_states(const Model<double>& model, const io::Table& states,
                                              io::AngleUnits units = io::AngleUnits::FromHeader) {
  if (!io::has_speed_columns(model, states)) {
    const Coordinate<double>& c = model.coordinate(0);
    io::fail_at(io::detail::table_location(states.file, states.name), "a states table needs the speeds of the coordinates "
                "of model '", model.name(), "' (columns like '", c.name, "_u' or '/jointset/",
                model.joints()[static_cast<std::size_t>(c.joint)].name(), "/", c.name, "/speed'), and this one has "
                "none: it holds one quantity per coordinate, e.g. positions (an IK .mot or a _Kinematics_q.sto). Give "
                "positions as coordinates (stance-iaa --coordinates, or the setup's <coordinates_file>), whose speeds "
                "are spline derivatives");
  }
  TrialKinematics k;
  k.file = states.file;
  k.time = states.time;
  k.q = io::coordinates_from_table(model, states, io::StateKind::Value, units, false, &k.warnings);
  k.u = io::coordinates_from_table(model, states, io::StateKind::Speed, units, false, &k.warnings);
  k.speeds = SpeedSource::StatesTable;
  k.description = "q and u read from the states table " + states.file;
  return k;
}

/// q from a coordinates table (IK .mot or a Kinematics_q .sto), u from natural cubic interpolating
/// splines of q (their slopes at the rows), after a zero-phase low-pass of q at `lowpass_hz` when given
/// (OpenSim's filter, `signal::lowpass_filter`; it needs uniformly sampled rows).
/// @throws io::FileError naming the file for missing or non-finite coordinates, fewer than 2 rows,
///         or rows the filter cannot take (non-uniform times, a cut-off at or above Nyquist).
inline TrialKinematics kinematics_from_coordinates(const Model<double>& model, const io::Table& coordinates,
                                                   std::optional<double> lowpass_hz = std::nullopt,
                                                   io::AngleUnits units = io::AngleUnits::FromHeader) {
  TrialKinematics k;
  k.file = coordinates.file;
  k.time = coordinates.time;
  const io::FileLocation where = io::detail::table_location(coordinates.file, coordinates.name);
  k.q = io::coordinates_from_table(model, coordinates, io::StateKind::Value, units, false, &k.warnings);
  if (coordinates.rows() < 2) io::fail_at(where, "a coordinates table needs at least 2 rows to differentiate, it has ", coordinates.rows());
  const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(coordinates.time.data(), coordinates.rows());
  std::string filter = "no low-pass filter";
  if (lowpass_hz) {
    try {
      k.q = signal::lowpass_filter(t, k.q, *lowpass_hz);
    } catch (const std::invalid_argument& e) {
      io::fail_at(where, "cannot low-pass the coordinates at ", *lowpass_hz, " Hz: ", e.what());
    }
    filter = stance::detail::concat("zero-phase low-pass at ", *lowpass_hz, " Hz (OpenSim's Butterworth filter)");
  }
  const signal::CubicSplineFit spline(t, k.q, signal::CubicEnd::kNatural);
  k.u = spline.knot_slopes();
  k.speeds = SpeedSource::SplineDerivative;
  k.description = "q read from the coordinates table " + coordinates.file + ", " + filter +
                  "; u is the first derivative of natural cubic interpolating splines of q";
  return k;
}

/// The rows an OpenSim AnalyzeTool analyses for [t0, t1] (s) with `step_interval` (see the top).
/// @throws std::invalid_argument for an empty time list, t0 > t1 or step_interval < 1.
inline std::vector<Eigen::Index> select_frames(const std::vector<double>& time, double t0, double t1, int step_interval) {
  require(step_interval >= 1, "select_frames: step interval must be >= 1, got ", step_interval);
  require(!time.empty(), "select_frames: the table has no rows");
  const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(time.data(), static_cast<Eigen::Index>(time.size()));
  const auto [first, last] = signal::opensim_tool_frames(t, t0, t1);
  std::vector<Eigen::Index> rows;
  for (Eigen::Index r = first; r <= last; ++r)
    if (r == first || r == last || r % step_interval == 0) rows.push_back(r);
  return rows;
}

/// Seconds. How far a requested start or end time may lie outside the table's times and still count
/// as inside: above the rounding of times printed with 6–8 digits in setups and tables, far below any
/// sampling interval of gait data (0.1 ms at 10 kHz).
inline constexpr double kTimeRangeTolerance = 1e-6;

/// Checks that [t0, t1] (s) lies inside the times of `source` (a file name, for the message), within
/// `kTimeRangeTolerance`; infinite bounds mean "from the first row" and "to the last row".
/// @throws std::invalid_argument naming the source, the requested and the available range, for
///         t0 > t1, a NaN bound, an empty table, or a bound outside the table's times.
inline void require_time_range(const std::vector<double>& time, double t0, double t1, const std::string& source) {
  const std::string what = source.empty() ? std::string("the kinematics table") : source;
  require(!time.empty(), "time range: ", what, " has no rows");
  require(!std::isnan(t0) && !std::isnan(t1), "time range: [", t0, ", ", t1, "] s is not a range");
  require(t0 <= t1, "time range: t0 = ", t0, " s is after t1 = ", t1, " s");
  const double first = time.front(), last = time.back();
  const bool start_ok = std::isinf(t0) ? t0 < 0 : t0 >= first - kTimeRangeTolerance && t0 <= last + kTimeRangeTolerance;
  const bool end_ok = std::isinf(t1) ? t1 > 0 : t1 >= first - kTimeRangeTolerance && t1 <= last + kTimeRangeTolerance;
  require(start_ok && end_ok, "time range: the requested [", t0, ", ", t1, "] s is not inside the ", time.size(),
          " rows of ", what, ", which cover [", first, ", ", last, "] s; stance does not extrapolate kinematics");
}

/// Radians or metres. A locked coordinate whose kinematics leave its locked value by more than this is
/// reported (`locked_coordinate_warnings`): far above the round-off of printed tables (8 decimals of a
/// degree are 1.7e-10 rad), far below any joint motion that matters to a gait analysis (0.006°, 0.1 mm).
inline constexpr double kLockedCoordinateTolerance = 1e-4;

/// The locked coordinates (`Coordinate::locked`) that the kinematics move between t0 and t1 (s): for
/// each, how far q leaves the locked value (the coordinate's default value) and how fast u moves it,
/// at their largest, when either exceeds `kLockedCoordinateTolerance`. The IAA holds such a coordinate
/// at q̈ = 0 (iaa::EngineOptions::free_locked_coordinates) from the measured q and u, so kinematics that
/// move it contradict the model: the warning says by how much.
inline std::vector<std::string> locked_coordinate_warnings(const Model<double>& model, const TrialKinematics& k, double t0,
                                                           double t1) {
  std::vector<std::string> out;
  for (int i = 0; i < model.nv(); ++i) {
    const Coordinate<double>& c = model.coordinate(i);
    if (!c.locked) continue;
    double q_off = 0.0, u_max = 0.0, q_time = 0.0, u_time = 0.0;
    for (std::size_t r = 0; r < k.time.size(); ++r) {
      if (k.time[r] < t0 - kTimeRangeTolerance || k.time[r] > t1 + kTimeRangeTolerance) continue;
      const Eigen::Index row = static_cast<Eigen::Index>(r);
      const double dq = std::abs(k.q(row, i) - c.default_value), du = std::abs(k.u(row, i));
      if (dq > q_off) q_off = dq, q_time = k.time[r];
      if (du > u_max) u_max = du, u_time = k.time[r];
    }
    if (q_off <= kLockedCoordinateTolerance && u_max <= kLockedCoordinateTolerance) continue;
    const bool rotational = c.kind == CoordinateKind::Rotational;
    std::ostringstream w;
    w << "coordinate '" << c.name << "' is locked at " << c.default_value << (rotational ? " rad" : " m")
      << ", but the kinematics put it up to " << q_off << (rotational ? " rad" : " m") << " away (t = " << q_time
      << " s) and move it at up to " << u_max << (rotational ? " rad/s" : " m/s") << " (t = " << u_time
      << " s); the IAA holds it at q̈ = 0 from these q and u";
    out.push_back(w.str());
  }
  return out;
}

}  // namespace stance::trial
