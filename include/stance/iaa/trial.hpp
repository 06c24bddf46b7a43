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
/// Frames are independent: each thread owns its Engine and Data and writes only its frames' slots, so
/// the results are bitwise identical for any number of threads.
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
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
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

struct TrialOptions {
  EngineOptions engine;
  /// Worker threads (≥ 1); results do not depend on it.
  int threads = 1;
  /// A progress line on stderr, only when stderr is a terminal.
  bool progress = true;
  ExtraColumns extra;
};

/// One analysed frame.
struct TrialFrame {
  Eigen::Index row = 0;  ///< row of the kinematics table
  double time = 0.0;     ///< s
  std::vector<contact::ContactInput> inputs;  ///< measured load per contact at `time`
  Eigen::VectorXd actuator_magnitudes;        ///< control × optimal force (N or N·m), per actuator
  FrameResult<double> result;
  contact::FrameActivation activation;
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

/// Analyses the frames `rows` of `kinematics`.
/// @param contacts   the foot contacts; contact i is loaded by source i of `loads`.
/// @param loads      the measured ground reactions (nullptr only when there are no contacts). Each
///                   source needs a point (the CoP).
/// @param actuators  the actuators' columns (nullptr: none).
/// @throws std::invalid_argument for a row out of range, sources that do not pair with the contacts,
///         a source without a point, or threads < 1; the engine's and the readers' exceptions (the
///         first failing frame's, naming its time) propagate.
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
  // Constructed once here for the names and the checks of the options (unknown bodies, contacts).
  {
    const Engine<double> probe(model, contacts, column_names, options.engine);
    out.contributors = probe.contributors();
    out.two_way_applicable = probe.has_two_way_check();
  }

  const std::size_t frames = rows.size();
  const int threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.threads), std::max<std::size_t>(frames, 1)));
  std::vector<std::exception_ptr> errors(frames);
  std::atomic<std::size_t> done{0};
  std::mutex print;
  const bool show = options.progress && isatty(fileno(stderr)) == 1;

  auto work = [&](int worker) {
    Engine<double> engine(model, contacts, column_names, options.engine);
    Data<double> data(model);
    Eigen::MatrixXd F(model.nv(), n_extra + n_act);
    Eigen::MatrixXd F_act;
    std::vector<contact::ContactInput> inputs(nc);
    for (std::size_t i = static_cast<std::size_t>(worker); i < frames; i += static_cast<std::size_t>(threads)) {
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
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w) pool.emplace_back(work, w);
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
  return out;
}

}  // namespace stance::iaa
