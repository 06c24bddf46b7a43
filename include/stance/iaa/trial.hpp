#pragma once
/// Induced acceleration analysis of a whole trial (DESIGN §7–8): the frames of a states or
/// coordinates table, the measured ground reaction of each foot at the frame times, the actuators'
/// generalized forces, one `iaa::Engine` per thread, results in frame order.
///
/// As OpenSim's AnalyzeTool + InducedAccelerations (OPENSIM_IAA.md):
///  - frames are rows of the table: the rows from Storage::findIndex(t0) to findIndex(t1)
///    (`signal::opensim_tool_frames`), of which the first and the last are always analysed and the
///    others when `row % step_interval == 0`, row being the 0-based index in the table;
///  - q and u come from a states table by column name (`io::coordinates_from_table`); from a
///    coordinates table, u is the first derivative of natural cubic interpolating splines of q (after
///    an optional zero-phase low-pass, `signal::lowpass_filter`);
///  - the i-th ground reaction source is the measured load of the i-th contact, which decides whether
///    the contact is enforced (the engine's activation, `contact::ContactSet`).
///
/// Frames are independent: each thread owns its Engine and Data, takes the next frame not yet taken
/// and writes only that frame's slot, so the results are bitwise identical for any number of threads
/// and any order in which the frames are taken.
///
/// Every run ends with physical sanity checks (`TrialChecks`, `evaluate_checks`): the superposition
/// and two-way mass-centre residuals, the gravity contribution in flight against the model's gravity,
/// the simulated reaction of each contact against its measured force, and the measured CoP against
/// the foot's position. `TrialOptions::strict_checks` turns a failed check into an exception.
///
/// Trial input that is not used silently (ISSUE 7 item 6):
///  - a time range outside the kinematics table is an error (`require_time_range`), never clamped;
///  - frames outside the ground reaction data are an error naming both ranges (never extrapolated
///    beyond `GroundReactionOptions::extrapolation_limit`);
///  - NaN or infinite ground reaction values in a used column are rejected when the GroundReactions
///    are built (see ground_reactions.hpp for why a gap anywhere, not only inside the analysed range);
///  - ground reactions at any sampling rate, finer or coarser than the kinematics, are interpolated
///    at the frame times; `TrialResult::sampling` states both rates.
///
/// Needs pugixml (through the readers it uses): use it through the `stance::osim` target.

#include "stance/iaa/actuator_forces.hpp"
#include "stance/iaa/engine.hpp"
#include "stance/iaa/ground_reactions.hpp"
#include "stance/io/osim.hpp"
#include "stance/io/storage.hpp"
#include "stance/signal/butterworth.hpp"
#include "stance/signal/cubic_spline_fit.hpp"

#include <Eigen/Core>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <iomanip>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace stance::iaa {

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
/// @throws io::FileError naming the file for missing or non-finite coordinates or speeds.
inline TrialKinematics kinematics_from_states(const Model<double>& model, const io::Table& states,
                                              io::AngleUnits units = io::AngleUnits::FromHeader) {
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

/// The model's CoordinateCouplerConstraints as IAA rows (`EngineOptions::couplers`). A coupler of
/// several independent coordinates is a function of the first, as in OpenSim (the reader warns).
inline std::vector<contact::CoordinateCoupling> couplings(const std::vector<io::CoordinateCoupler>& couplers) {
  std::vector<contact::CoordinateCoupling> out;
  for (const io::CoordinateCoupler& c : couplers)
    out.push_back(contact::CoordinateCoupling{c.name, c.dependent, c.independent.at(0), c.function});
  return out;
}

/// Extra generalized-force columns (e.g. muscles: moment arms × forces), placed before the actuators
/// (OpenSim's order: muscles, then the other actuators).
struct ExtraColumns {
  std::vector<std::string> names;
  /// Writes the n × names.size() generalized forces at time t (s) of row `row` into F (already sized).
  std::function<void(double t, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F)> forces;
};

/// Tolerances of the sanity checks (`evaluate_checks`; each check's documentation says its scale).
struct TrialCheckOptions {
  /// The residual checks (superposition, two-way mass centre, gravity in flight) pass when the
  /// residual is at most `rounding_factor` × ε × scale, ε = 2.2e-16 the double's epsilon and scale the
  /// size of what is added up or compared. These identities hold exactly in exact arithmetic, so only
  /// rounding is allowed: ε × scale is one unit in the last place of the largest term, and the factor
  /// (default 1e6, i.e. a relative 2.2e-10) covers the condition of M and of the contact rows
  /// (≈ 1e4–1e6 for gait models with light bodies) times the number of terms summed. A wrong
  /// contribution, a missing column or a dropped force is of the size of a term, 1e9 times more.
  double rounding_factor = 1e6;
  /// Frames solved by weighted least squares (SinglePoint, MultiPoint) satisfy the equations of
  /// motion only in the least-squares sense, so their mass centre computed two ways agrees to the
  /// solve's equation residual, not to rounding: `com_two_way_weighted` allows this relative error
  /// (× the same scale as `com_two_way`). The bundled running trial with the default weights
  /// 1000:100:1 shows ≈ 1e-6 (SinglePoint 3e-6 m/s², MultiPoint 2e-5 m/s² on a scale of ≈ 20 m/s²).
  double weighted_relative_tolerance = 1e-4;
  /// m. A loaded contact whose measured CoP is horizontally (perpendicular to gravity) farther than
  /// this from the origin of every body of its foot (the contact's body and the bodies below it, e.g.
  /// calcn and toes) fails `cop_on_foot`: the load is on the wrong foot, or the plates and the motion
  /// capture are not in one frame. A foot is ≈ 0.25 m long and its bodies' origins sit at the heel and
  /// the toe joint, so a CoP on the sole is within ≈ 0.15 m of one of them. Just above the force
  /// threshold (heel strike, toe-off) a plate's CoP wanders: 0.275 m at 15 N at the toe-off of the
  /// bundled Rajagopal running trial, the largest on the demo's three trials.
  double cop_distance_limit = 0.3;
  /// The simulated reaction need not match the measured one (a kinematic constraint is not a force
  /// model), so `reaction_vs_measured` only fails for a gross mismatch: the simulated vertical force
  /// (along −gravity) of the "total" contributor has not the sign of the measured one in more than
  /// this fraction of the contact's loaded frames (e.g. a foot that pulls the body down in stance).
  double wrong_sign_fraction = 0.5;
};

/// One sanity check of a trial run: its worst measured value against its tolerance.
struct TrialCheck {
  std::string name;   ///< e.g. "superposition_com", "cop_on_foot(left)"
  std::string what;   ///< what is compared, one line
  std::string unit;   ///< of value and tolerance
  bool applicable = true;
  std::string reason;  ///< why not applicable
  double value = std::numeric_limits<double>::quiet_NaN();      ///< worst over the frames
  double tolerance = std::numeric_limits<double>::quiet_NaN();  ///< pass: value <= tolerance
  bool passed = true;  ///< true when not applicable
  double worst_time = std::numeric_limits<double>::quiet_NaN();  ///< s, frame of `value`
  std::string detail;  ///< further numbers (RMS, body weights, counts)
};

/// The checks of one run, in a fixed order (see `evaluate_checks`).
struct TrialChecks {
  std::vector<TrialCheck> checks;
  bool passed() const {
    return std::all_of(checks.begin(), checks.end(), [](const TrialCheck& c) { return c.passed; });
  }
  /// The first failed check, or nullptr.
  const TrialCheck* first_failure() const {
    for (const TrialCheck& c : checks)
      if (!c.passed) return &c;
    return nullptr;
  }
  /// The check named `name`. @throws std::invalid_argument when there is none.
  const TrialCheck& get(const std::string& name) const {
    for (const TrialCheck& c : checks)
      if (c.name == name) return c;
    require(false, "TrialChecks: no check named '", name, "'");
    return checks.front();
  }
};

/// One line for summaries and headers: name, value, tolerance, ok/FAILED, then the details.
inline std::string format_check(const TrialCheck& c) {
  std::ostringstream s;
  s << "check " << c.name << ": ";
  if (!c.applicable) {
    s << "not applicable (" << c.reason << ")";
    return s.str();
  }
  s << std::setprecision(3) << c.value << " " << c.unit << ", tolerance " << c.tolerance << " " << c.unit << ", "
    << (c.passed ? "ok" : "FAILED");
  if (!std::isnan(c.worst_time)) s << std::setprecision(6) << " (worst at t = " << c.worst_time << " s)";
  if (!c.detail.empty()) s << "; " << c.detail;
  return s.str();
}

/// The message of a failed check: its name, its worst frame's time, value and tolerance.
inline std::string check_failure_message(const TrialCheck& c) {
  std::ostringstream s;
  s << std::setprecision(6) << "trial check '" << c.name << "' failed: " << c.value << " " << c.unit << " exceeds the tolerance "
    << c.tolerance << " " << c.unit;
  if (!std::isnan(c.worst_time)) s << " at t = " << c.worst_time << " s";
  s << " (" << c.what << ")";
  if (!c.detail.empty()) s << "; " << c.detail;
  return s.str();
}

/// @throws std::runtime_error with `check_failure_message` of the first failed check, if any.
inline void require_checks(const TrialChecks& checks) {
  if (const TrialCheck* failed = checks.first_failure()) throw std::runtime_error(check_failure_message(*failed));
}

struct TrialOptions {
  EngineOptions engine;
  /// Worker threads (≥ 1); results do not depend on it.
  int threads = 1;
  /// A progress line on stderr, only when stderr is a terminal.
  bool progress = true;
  ExtraColumns extra;
  TrialCheckOptions checks;
  /// Throw (std::runtime_error, `check_failure_message`) when a sanity check fails, for batch pipelines.
  bool strict_checks = false;
};

/// One analysed frame.
struct TrialFrame {
  Eigen::Index row = 0;  ///< row of the kinematics table
  double time = 0.0;     ///< s
  std::vector<contact::ContactInput> inputs;  ///< measured load per contact at `time`
  Eigen::VectorXd actuator_magnitudes;        ///< control × optimal force (N or N·m), per actuator
  FrameResult<double> result;
  contact::FrameActivation activation;
  /// Per contact: horizontal distance (m, perpendicular to gravity) from the measured CoP to the
  /// nearest origin of the foot's bodies (`TrialCheckOptions::cop_distance_limit`); NaN when the
  /// contact is not loaded.
  std::vector<double> cop_distance;
};

struct TrialResult {
  std::vector<std::string> contributors;  ///< total, extra columns, actuators, gravity, velocity
  std::vector<std::string> coordinates;   ///< the model's, in q order
  std::vector<std::string> contacts;      ///< contact names, in order
  std::vector<std::string> bodies;        ///< output bodies (EngineOptions::bodies)
  std::vector<TrialFrame> frames;         ///< in row order
  SpeedSource speeds = SpeedSource::StatesTable;
  std::string kinematics;                 ///< TrialKinematics::description
  std::string ground_reactions;           ///< how the loads were interpolated ("none" without contacts)
  double max_superposition_qdd = 0.0;     ///< rad/s² or m/s²
  double max_superposition_com = 0.0;     ///< m/s²
  double max_superposition_reaction = 0.0;  ///< N or N·m
  double max_com_two_way = std::numeric_limits<double>::quiet_NaN();  ///< m/s²; NaN when not applicable
  bool two_way_applicable = false;
  bool qdd_computed = true;               ///< EngineOptions::compute_qdd
  /// The sampling of the kinematics and of the ground reactions (rows, time span, mean rate), e.g.
  /// 100 Hz kinematics with 600 Hz ground reactions interpolated at the frame times.
  std::string sampling;
  TrialChecks checks;                     ///< `evaluate_checks` of this run
  int threads = 1;
  double seconds = 0.0;  ///< wall time of the frame loop
};

/// When a contact was loaded: the frames whose measured load passed its threshold.
struct ContactTiming {
  int loaded_frames = 0;
  double first_loaded = std::numeric_limits<double>::quiet_NaN();  ///< s
  double last_loaded = std::numeric_limits<double>::quiet_NaN();   ///< s
  /// Contiguous loaded intervals [start, end] in frame times (s).
  std::vector<std::pair<double, double>> intervals;
};

inline ContactTiming contact_timing(const TrialResult& result, std::size_t contact) {
  require(contact < result.contacts.size(), "contact_timing: contact ", contact, " out of range");
  ContactTiming t;
  bool open = false;
  for (const TrialFrame& f : result.frames) {
    const bool loaded = f.activation.contacts.at(contact).loaded;
    if (loaded) {
      ++t.loaded_frames;
      if (std::isnan(t.first_loaded)) t.first_loaded = f.time;
      t.last_loaded = f.time;
      if (!open) t.intervals.emplace_back(f.time, f.time);
      t.intervals.back().second = f.time;
    }
    open = loaded;
  }
  return t;
}

namespace detail {

/// Mean sampling rate (Hz) of strictly increasing times: (rows − 1) / span; NaN for fewer than 2.
inline double mean_rate(const std::vector<double>& time) {
  if (time.size() < 2 || !(time.back() > time.front())) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(time.size() - 1) / (time.back() - time.front());
}

/// The unit vector opposite to the model's gravity (ground Y without gravity).
inline Eigen::Vector3d up_direction(const Model<double>& model) {
  const double g = model.gravity().norm();
  return g > 0.0 ? Eigen::Vector3d(-model.gravity() / g) : Eigen::Vector3d::UnitY();
}

/// The foot of a contact: its body and every body below it in the tree (e.g. calcn and toes).
inline std::vector<int> foot_bodies(const Model<double>& model, int foot) {
  std::vector<int> out{foot};
  for (int b = foot + 1; b < model.num_bodies(); ++b)
    for (int a = model.body(b).parent; a > 0; a = model.body(a).parent)
      if (a == foot) {
        out.push_back(b);
        break;
      }
  return out;
}

/// Largest Σ_j |X(i, j)| over the rows i of X: the size of what a superposition residual adds up.
template <class M> double row_magnitude(const M& X) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) worst = std::max(worst, X.row(i).cwiseAbs().sum());
  return worst;
}

inline bool any_contact_row_on(const contact::FrameActivation& activation) {
  for (const contact::ContactReport& c : activation.contacts)
    for (contact::RowReason r : c.reasons)
      if (contact::is_on(r)) return true;
  return false;
}

}  // namespace detail

/// How the kinematics and the ground reactions are sampled, for summaries and output headers.
inline std::string sampling_description(const TrialKinematics& kinematics, const GroundReactions* loads) {
  std::ostringstream s;
  s << std::setprecision(6) << "kinematics " << kinematics.time.size() << " rows";
  if (!kinematics.time.empty()) s << " over [" << kinematics.time.front() << ", " << kinematics.time.back() << "] s";
  s << std::setprecision(4) << " (mean " << detail::mean_rate(kinematics.time) << " Hz)";
  if (loads) {
    s << std::setprecision(6) << "; ground reactions " << loads->rows() << " rows over [" << loads->first_time() << ", "
      << loads->last_time() << "] s" << std::setprecision(4) << " (mean " << loads->mean_rate() << " Hz), "
      << to_string(loads->interpolation()) << " at the frame times";
  } else {
    s << "; no ground reactions";
  }
  return s.str();
}

/// The sanity checks of a run, from its frames (`TrialResult::checks`), in this order:
///  - `superposition_qdd`, `superposition_com`, `superposition_reactions`: max |total − Σ others|
///    (the engine's per-frame residuals) against `rounding_factor` ε × scale, scale = the largest
///    Σ_j |x_j| over the frames and components (the magnitude of the terms added up); q̈ only when it
///    was computed, reactions only with contacts;
///  - `com_two_way`: the mass-centre acceleration J q̈ + J̇u against the external forces / mass, scale =
///    max(|g|, the largest component of any contributor's mass-centre acceleration); only for models
///    whose root translates freely (`Engine::has_two_way_check`); frames solved by weighted least
///    squares are checked apart, as `com_two_way_weighted` (only when there are such frames), against
///    `weighted_relative_tolerance` × scale;
///  - `gravity_in_flight`: in the frames where no contact row is on, |a_com(gravity) − g|, scale |g|
///    (exact: gravity is the only external force of that contributor, and internal constraints such as
///    couplers do not move the mass centre); same models as the two-way check, and only with such frames;
///  - per contact `reaction_vs_measured(<contact>)`: over the frames where the contact is loaded, the
///    fraction whose simulated vertical force has not the measured one's sign, against
///    `wrong_sign_fraction` (its worst frame: the wrong one with the largest measured vertical load);
///    the details give RMS and max |F_simulated − F_measured| in N and body weights;
///  - per contact `cop_on_foot(<contact>)`: the largest `TrialFrame::cop_distance` of its loaded frames
///    against `cop_distance_limit`, with the count of frames beyond it.
inline TrialChecks evaluate_checks(const Model<double>& model, const TrialResult& result, const TrialCheckOptions& options = {}) {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double g = model.gravity().norm();
  const double weight = model.total_mass() * g;
  const double accel_scale = g > 0.0 ? g : 1.0;  // m/s²
  const Eigen::Vector3d up = detail::up_direction(model);
  TrialChecks out;
  auto make = [](std::string name, std::string what, std::string unit) {
    TrialCheck c;
    c.name = std::move(name);
    c.what = std::move(what);
    c.unit = std::move(unit);
    return c;
  };
  auto not_applicable = [](TrialCheck& c, std::string reason) {
    c.applicable = false;
    c.reason = std::move(reason);
    c.passed = true;
  };
  auto finish = [](TrialCheck& c) { c.passed = !std::isnan(c.value) && c.value <= c.tolerance; };
  if (result.frames.empty()) {
    TrialCheck c = make("frames", "the run analysed frames", "frames");
    not_applicable(c, "no frames");
    out.checks.push_back(c);
    return out;
  }

  // Superposition residuals: the engine's per-frame maxima, scaled by the terms' magnitude.
  struct Residual {
    const char* name;
    const char* what;
    const char* unit;
    std::function<double(const FrameResult<double>&)> value, scale;
  };
  const std::vector<Residual> residuals = {
      {"superposition_qdd", "q̈ of 'total' minus the sum of the other contributors", "rad/s^2 or m/s^2",
       [](const FrameResult<double>& r) { return r.superposition_qdd; },
       [](const FrameResult<double>& r) { return detail::row_magnitude(r.qdd); }},
      {"superposition_com", "mass-centre acceleration of 'total' minus the sum of the other contributors", "m/s^2",
       [](const FrameResult<double>& r) { return r.superposition_com; },
       [](const FrameResult<double>& r) { return detail::row_magnitude(r.com); }},
      {"superposition_reactions", "contact reactions of 'total' minus the sum of the other contributors", "N or N m",
       [](const FrameResult<double>& r) { return r.superposition_reaction; },
       [](const FrameResult<double>& r) {
         double m = 0.0;
         for (const auto& R : r.reactions) m = std::max(m, detail::row_magnitude(R));
         return m;
       }},
  };
  for (const Residual& res : residuals) {
    TrialCheck c = make(res.name, res.what, res.unit);
    const std::string name = res.name;
    if (name == "superposition_qdd" && !result.qdd_computed) {
      not_applicable(c, "q̈ not computed: EngineOptions::compute_qdd is off");
    } else if (name == "superposition_reactions" && result.contacts.empty()) {
      not_applicable(c, "no contacts");
    } else {
      double scale = name == "superposition_reactions" ? std::max(weight, 1.0) : accel_scale;
      c.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        scale = std::max(scale, res.scale(f.result));
        const double v = res.value(f.result);
        if (!(v <= c.value)) {
          c.value = v;
          c.worst_time = f.time;
        }
      }
      c.tolerance = options.rounding_factor * kEps * scale;
      finish(c);
    }
    out.checks.push_back(c);
  }

  // The mass centre two ways: frames of the hard solve to rounding, weighted least squares to its residual.
  {
    TrialCheck c = make("com_two_way", "mass-centre acceleration J q̈ + J̇u minus (external forces)/mass, every contributor", "m/s^2");
    TrialCheck w = make("com_two_way_weighted", "as com_two_way, in the frames solved by weighted least squares", "m/s^2");
    int hard = 0, weighted = 0;
    if (!result.two_way_applicable) {
      not_applicable(c, "the model's root does not translate freely");
    } else {
      double scale = accel_scale;
      c.value = w.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        scale = std::max(scale, f.result.com.cwiseAbs().maxCoeff());
        TrialCheck& target = f.activation.weighted ? w : c;
        ++(f.activation.weighted ? weighted : hard);
        if (!(f.result.com_two_way <= target.value)) {
          target.value = f.result.com_two_way;
          target.worst_time = f.time;
        }
      }
      if (hard == 0) {
        c.value = nan;
        not_applicable(c, "every frame is solved by weighted least squares");
      } else {
        c.tolerance = options.rounding_factor * kEps * scale;
        finish(c);
      }
      w.tolerance = options.weighted_relative_tolerance * scale;
      w.detail = stance::detail::concat(weighted, " of ", result.frames.size(), " frames solved by weighted least squares");
      finish(w);
    }
    out.checks.push_back(c);
    if (weighted > 0) out.checks.push_back(w);
  }

  // Gravity alone in flight: the mass centre falls at g.
  {
    TrialCheck c = make("gravity_in_flight", "|mass-centre acceleration of 'gravity' - g| in frames without an active contact row", "m/s^2");
    const auto gravity = std::find(result.contributors.begin(), result.contributors.end(), "gravity");
    if (!result.two_way_applicable) {
      not_applicable(c, "the model's root does not translate freely");
    } else if (gravity == result.contributors.end()) {
      not_applicable(c, "no gravity contributor");
    } else {
      const Eigen::Index j = static_cast<Eigen::Index>(gravity - result.contributors.begin());
      int flight = 0;
      c.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        if (detail::any_contact_row_on(f.activation)) continue;
        ++flight;
        const double v = (f.result.com.col(j) - model.gravity()).norm();
        if (!(v <= c.value)) {
          c.value = v;
          c.worst_time = f.time;
        }
      }
      if (flight == 0) {
        c.value = nan;
        c.worst_time = nan;
        not_applicable(c, "every frame has an active contact row");
      } else {
        c.tolerance = options.rounding_factor * kEps * accel_scale;
        c.detail = stance::detail::concat(flight, " of ", result.frames.size(), " frames without an active contact row");
        finish(c);
      }
    }
    out.checks.push_back(c);
  }

  // Per contact: the simulated reaction against the measured force, and the CoP against the foot.
  for (std::size_t k = 0; k < result.contacts.size(); ++k) {
    const std::string contact = "(" + result.contacts[k] + ")";
    TrialCheck reaction = make("reaction_vs_measured" + contact,
                               "fraction of loaded frames whose simulated vertical force of 'total' has not the measured sign",
                               "of loaded frames");
    TrialCheck cop = make("cop_on_foot" + contact, "horizontal distance from the measured CoP to the nearest body origin of the foot", "m");
    int loaded = 0, wrong = 0, far = 0;
    double sum_sq = 0.0, worst_difference = 0.0, worst_difference_time = nan, worst_wrong_load = 0.0;
    cop.value = 0.0;
    for (const TrialFrame& f : result.frames) {
      if (!f.activation.contacts.at(k).loaded) continue;
      ++loaded;
      const Eigen::Vector3d simulated = f.result.reactions.at(k).block<3, 1>(3, 0);
      const Eigen::Vector3d& measured = f.inputs.at(k).force_G;
      const double s = simulated.dot(up), m = measured.dot(up);
      if (!((s > 0.0 && m > 0.0) || (s < 0.0 && m < 0.0))) {
        // The worst wrong frame: where the measured vertical load is largest.
        if (wrong++ == 0 || std::abs(m) > worst_wrong_load) {
          worst_wrong_load = std::abs(m);
          reaction.worst_time = f.time;
        }
      }
      const double d = (simulated - measured).norm();
      sum_sq += d * d;
      if (!(d <= worst_difference)) {
        worst_difference = d;
        worst_difference_time = f.time;
      }
      const double distance = k < f.cop_distance.size() ? f.cop_distance[k] : nan;
      if (!(distance <= options.cop_distance_limit)) ++far;
      if (!(distance <= cop.value)) {
        cop.value = distance;
        cop.worst_time = f.time;
      }
    }
    if (loaded == 0) {
      not_applicable(reaction, "the contact is never loaded");
      not_applicable(cop, "the contact is never loaded");
      reaction.value = cop.value = nan;
    } else {
      reaction.value = static_cast<double>(wrong) / loaded;
      reaction.tolerance = options.wrong_sign_fraction;
      const double rms = std::sqrt(sum_sq / loaded);
      std::ostringstream d;
      d << std::setprecision(4) << wrong << " of " << loaded << " loaded frames with the wrong vertical sign"
        << (wrong > 0 ? " (the time shown: the largest measured vertical load among them)" : "") << "; |F_simulated - F_measured| RMS " << rms << " N ("
        << rms / weight << " BW), max " << worst_difference << " N (" << worst_difference / weight << " BW) at t = "
        << std::setprecision(6) << worst_difference_time << " s";
      reaction.detail = d.str();
      finish(reaction);
      cop.tolerance = options.cop_distance_limit;
      cop.detail = stance::detail::concat(far, " of ", loaded, " loaded frames beyond ", options.cop_distance_limit, " m");
      finish(cop);
    }
    out.checks.push_back(reaction);
    out.checks.push_back(cop);
  }
  return out;
}

/// Analyses the frames `rows` of `kinematics`.
/// @param contacts   the foot contacts; contact i is loaded by source i of `loads`.
/// @param loads      the measured ground reactions (nullptr only when there are no contacts). Each
///                   source needs a point (the CoP).
/// @param actuators  the actuators' columns (nullptr: none).
/// The result's `checks` are `evaluate_checks(model, result, options.checks)`.
/// @throws std::invalid_argument for a row out of range, sources that do not pair with the contacts,
///         a source without a point, or threads < 1; the engine's and the readers' exceptions (the
///         first failing frame's, naming its time) propagate.
/// @throws io::FileError naming the ground reaction data file, the frames' time span and the data's,
///         when a frame time is outside the data (beyond `GroundReactionOptions::extrapolation_limit`).
/// @throws std::runtime_error (`check_failure_message`) when `options.strict_checks` and a check fails.
inline TrialResult analyze_trial(const Model<double>& model, const TrialKinematics& kinematics,
                                 const std::vector<Eigen::Index>& rows, const std::vector<contact::Contact<double>>& contacts,
                                 const GroundReactions* loads, const ActuatorForces* actuators,
                                 const TrialOptions& options = {}) {
  require(options.threads >= 1, "analyze_trial: threads must be >= 1, got ", options.threads);
  const std::size_t nc = contacts.size();
  if (nc > 0) {
    require(loads != nullptr, "analyze_trial: ", nc, " contacts but no ground reactions");
    require(loads->size() == nc, "analyze_trial: the ground reactions (", loads->loads_file(), ") have ", loads->size(),
            " applied forces for ", nc, " contacts; the i-th force loads the i-th contact");
    for (std::size_t c = 0; c < nc; ++c)
      require(loads->sources()[c].has_point(), "analyze_trial: ExternalForce '", loads->sources()[c].name,
              "' has no point identifier: the contact '", contacts[c].name, "' needs the CoP");
  }
  const Eigen::Index nrows = static_cast<Eigen::Index>(kinematics.time.size());
  require(kinematics.q.rows() == nrows && kinematics.u.rows() == nrows && kinematics.q.cols() == model.nq() &&
              kinematics.u.cols() == model.nq(),
          "analyze_trial: kinematics are ", kinematics.q.rows(), " x ", kinematics.q.cols(), " and ", kinematics.u.rows(),
          " x ", kinematics.u.cols(), " for ", nrows, " times and ", model.nq(), " coordinates");
  for (Eigen::Index r : rows) require(r >= 0 && r < nrows, "analyze_trial: row ", r, " out of range (", nrows, " rows)");
  if (nc > 0 && !rows.empty()) {
    // Before any frame: one message with both spans rather than the first failing frame's.
    std::size_t outside = 0;
    double first_outside = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Eigen::Index r : rows) {
      const double t = kinematics.time[static_cast<std::size_t>(r)];
      lo = std::min(lo, t);
      hi = std::max(hi, t);
      if (!loads->covers(t) && outside++ == 0) first_outside = t;
    }
    if (outside > 0)
      io::fail_at(io::FileLocation{loads->data_file(), 0, 0}, outside, " of the ", rows.size(), " frames to analyse (",
                  lo, " to ", hi, " s, ", kinematics.file.empty() ? std::string("kinematics") : kinematics.file,
                  ") are outside the ground reaction data's time range [", loads->first_time(), ", ", loads->last_time(),
                  "] s, the first at t = ", first_outside, " s (extrapolation limit ", loads->options().extrapolation_limit,
                  " s; ExternalLoads ", loads->loads_file(), "): stance does not extrapolate measured loads");
  }

  std::vector<std::string> column_names = options.extra.names;
  if (actuators)
    for (const std::string& a : actuators->names()) column_names.push_back(a);
  const Eigen::Index n_extra = static_cast<Eigen::Index>(options.extra.names.size());
  const Eigen::Index n_act = actuators ? static_cast<Eigen::Index>(actuators->size()) : 0;
  require(n_extra == 0 || static_cast<bool>(options.extra.forces), "analyze_trial: extra columns without a force function");

  TrialResult out;
  out.frames.resize(rows.size());
  out.threads = options.threads;
  out.speeds = kinematics.speeds;
  out.kinematics = kinematics.description;
  out.ground_reactions = loads && nc > 0 ? std::string(to_string(loads->interpolation())) : std::string("none");
  for (const Coordinate<double>& c : model.coordinates()) out.coordinates.push_back(c.name);
  for (const contact::Contact<double>& c : contacts) out.contacts.push_back(c.name);
  out.bodies = options.engine.bodies;
  out.qdd_computed = options.engine.compute_qdd;
  out.sampling = sampling_description(kinematics, nc > 0 ? loads : nullptr);
  // Constructed once here for the names and the checks of the options (unknown bodies, contacts).
  {
    const Engine<double> probe(model, contacts, column_names, options.engine);
    out.contributors = probe.contributors();
    out.two_way_applicable = probe.has_two_way_check();
  }
  std::vector<std::vector<int>> feet;  // the probe checked that the bodies exist
  for (const contact::Contact<double>& c : contacts) feet.push_back(detail::foot_bodies(model, model.body_index(c.body)));
  const Eigen::Vector3d up = detail::up_direction(model);

  const std::size_t frames = rows.size();
  const int threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.threads), std::max<std::size_t>(frames, 1)));
  std::vector<std::exception_ptr> errors(frames);
  std::atomic<std::size_t> done{0};
  // The next frame goes to whichever worker is free: frames differ in cost (one or two loaded feet,
  // a second activation pass), so a fixed split would leave a worker idle at the end.
  std::atomic<std::size_t> next{0};
  std::mutex print;
  const bool show = options.progress && isatty(fileno(stderr)) == 1;

  auto work = [&]() {
    Engine<double> engine(model, contacts, column_names, options.engine);
    Data<double> data(model);
    Eigen::MatrixXd F(model.nv(), n_extra + n_act);
    Eigen::MatrixXd F_act;
    std::vector<contact::ContactInput> inputs(nc);
    for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < frames;) {
      TrialFrame& frame = out.frames[i];
      try {
        const Eigen::Index r = rows[i];
        frame.row = r;
        frame.time = kinematics.time[static_cast<std::size_t>(r)];
        const Eigen::VectorXd q = kinematics.q.row(r).transpose();
        const Eigen::VectorXd u = kinematics.u.row(r).transpose();
        for (std::size_t c = 0; c < nc; ++c) {
          const ExternalWrench<double> w = loads->wrench(c, frame.time);
          inputs[c].cop_G = w.p_GoP_G;
          inputs[c].force_G = w.force_G;
        }
        frame.inputs = inputs;
        F.setZero();
        if (n_extra > 0) options.extra.forces(frame.time, r, F.leftCols(n_extra));
        if (actuators) {
          forward_kinematics(model, data, q);
          actuators->forces(data, frame.time, F_act);
          F.rightCols(n_act) = F_act;
          frame.actuator_magnitudes = actuators->magnitudes(frame.time);
        }
        frame.result = engine.analyze(q, u, inputs, F);
        frame.activation = engine.contacts().activation();
        frame.cop_distance.assign(nc, std::numeric_limits<double>::quiet_NaN());
        if (nc > 0) forward_kinematics(model, data, q);
        for (std::size_t c = 0; c < nc; ++c) {
          if (!frame.activation.contacts.at(c).loaded) continue;
          double nearest = std::numeric_limits<double>::infinity();
          for (int b : feet[c]) {
            const Eigen::Vector3d d = inputs[c].cop_G - data.X_GB[static_cast<std::size_t>(b)].p;
            nearest = std::min(nearest, (d - d.dot(up) * up).norm());
          }
          frame.cop_distance[c] = nearest;
        }
      } catch (...) {
        errors[i] = std::current_exception();
      }
      const std::size_t k = ++done;
      if (show) {
        const std::lock_guard<std::mutex> lock(print);
        std::fprintf(stderr, "\rstance-iaa: frame %zu/%zu", k, frames);
        if (k == frames) std::fprintf(stderr, "\n");
        std::fflush(stderr);
      }
    }
  };

  const auto start = std::chrono::steady_clock::now();
  if (threads <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  for (std::size_t i = 0; i < frames; ++i) {
    if (!errors[i]) continue;
    try {
      std::rethrow_exception(errors[i]);
    } catch (const io::FileError&) {
      throw;
    } catch (const std::exception& e) {
      throw std::invalid_argument(stance::detail::concat("frame at t = ", kinematics.time[static_cast<std::size_t>(rows[i])],
                                                         " s (row ", rows[i], "): ", e.what()));
    }
  }
  if (out.two_way_applicable) out.max_com_two_way = 0.0;
  for (const TrialFrame& f : out.frames) {
    out.max_superposition_qdd = std::max(out.max_superposition_qdd, f.result.superposition_qdd);
    out.max_superposition_com = std::max(out.max_superposition_com, f.result.superposition_com);
    out.max_superposition_reaction = std::max(out.max_superposition_reaction, f.result.superposition_reaction);
    if (out.two_way_applicable) out.max_com_two_way = std::max(out.max_com_two_way, f.result.com_two_way);
  }
  out.checks = evaluate_checks(model, out, options.checks);
  if (options.strict_checks) require_checks(out.checks);
  return out;
}

}  // namespace stance::iaa
