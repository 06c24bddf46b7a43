#pragma once
/// Induced acceleration analysis of a whole trial: the frames of a states or coordinates table
/// (trial/kinematics.hpp), the measured ground reaction of each foot at the frame times, the
/// actuators' generalized forces, one `iaa::Engine` per thread, results in frame order.
///
/// As OpenSim's AnalyzeTool + InducedAccelerations (docs/opensim-compatibility.md): the i-th ground
/// reaction source is the measured load of the i-th contact, which decides whether the contact is
/// enforced (the engine's activation, `contact::ConstraintSystem`).
///
/// Frames are independent: each thread owns its Engine and Data, takes the next frame not yet taken
/// and writes only that frame's slot, so the results are bitwise identical for any number of threads
/// and any order in which the frames are taken.
///
/// Every run ends with the sanity checks of trial/checks.hpp; `TrialOptions::strict_checks` turns a
/// failed check into an exception.
///
/// Trial input is never used silently:
///  - frames outside the ground reaction data are an error naming both ranges (never extrapolated
///    beyond `GroundReactionOptions::extrapolation_limit`);
///  - NaN or infinite ground reaction values in a used column are rejected when the GroundReactions
///    are built (see ground_reactions.hpp for why a gap anywhere, not only inside the analysed range);
///  - ground reactions at any sampling rate, finer or coarser than the kinematics, are interpolated
///    at the frame times; `TrialResult::sampling` states both rates.
///
/// Needs pugixml (through the readers it uses): use it through the `stance::osim` target.

#include "stance/io/osim.hpp"
#include "stance/trial/actuator_forces.hpp"
#include "stance/trial/checks.hpp"
#include "stance/trial/ground_reactions.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <iomanip>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace stance::trial {

/// Extra generalized-force columns (e.g. muscles: moment arms × forces), placed before the actuators
/// (OpenSim's order: muscles, then the other actuators).
struct ExtraColumns {
  /// Writes the n × names.size() generalized forces at time t (s) of kinematics row `row` into F
  /// (already sized, zero on entry).
  using Forces = std::function<void(double t, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F)>;
  std::vector<std::string> names;
  /// Shared by every worker thread, so it must not write to shared state.
  Forces forces;
  /// When set (instead of `forces`), each worker thread calls it once for a function of its own, which
  /// may then keep a workspace (e.g. muscle paths need kinematics). It must not throw.
  std::function<Forces()> make_forces;
};


struct TrialOptions {
  iaa::EngineOptions engine;
  /// Worker threads (≥ 1); results do not depend on it.
  int threads = 1;
  /// Called after each frame with the number of frames done (1, 2, … in order) and the number to
  /// do, from the worker that finished it, never by two workers at once (e.g. a progress line;
  /// empty: nothing).
  std::function<void(std::size_t done, std::size_t total)> progress;
  ExtraColumns extra;
  TrialCheckOptions checks;
  /// Throw (std::runtime_error, `check_failure_message`) when a sanity check fails, for batch pipelines.
  bool strict_checks = false;
};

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
  require(n_extra == 0 || static_cast<bool>(options.extra.forces) || static_cast<bool>(options.extra.make_forces),
          "analyze_trial: extra columns without a force function");

  TrialResult out;
  out.frames.resize(rows.size());
  out.threads = options.threads;
  out.speeds = kinematics.speeds;
  out.kinematics = kinematics.description;
  out.ground_reactions = loads && nc > 0 ? std::string(to_string(loads->interpolation())) : std::string("none");
  for (const Coordinate<double>& c : model.coordinates()) out.coordinates.push_back(c.name);
  for (const contact::Contact<double>& c : contacts) {
    out.contacts.push_back(c.name);
    out.contact_bodies.push_back(c.body);
  }
  out.bodies = options.engine.bodies;
  out.qdd_computed = options.engine.compute_qdd;
  out.sampling = sampling_description(kinematics, nc > 0 ? loads : nullptr);
  // Constructed once here for the names and the checks of the options (unknown bodies, contacts).
  {
    const iaa::Engine<double> probe(model, contacts, column_names, options.engine);
    out.contributors = probe.contributors();
    out.two_way_applicable = probe.has_two_way_check();
  }
  std::vector<std::vector<int>> feet;  // the probe checked that the bodies exist
  std::vector<int> foot_body;
  for (const contact::Contact<double>& c : contacts) {
    foot_body.push_back(model.body_index(c.body));
    feet.push_back(detail::foot_bodies(model, foot_body.back()));
  }
  // Sized here, so that the frame loop only writes into them.
  for (TrialFrame& f : out.frames)
    f.foot_origin_G.assign(nc, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  const Eigen::Vector3d up = detail::up_direction(model);

  const std::size_t frames = rows.size();
  const int threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.threads), std::max<std::size_t>(frames, 1)));
  std::vector<std::exception_ptr> errors(frames);
  std::size_t done = 0;  // frames finished, under `progress`
  // The next frame goes to whichever worker is free: frames differ in cost (one or two loaded feet,
  // a second activation pass), so a fixed split would leave a worker idle at the end.
  std::atomic<std::size_t> next{0};
  std::mutex progress;

  auto work = [&]() {
    iaa::Engine<double> engine(model, contacts, column_names, options.engine);
    Data<double> data(model);
    Eigen::MatrixXd F(model.nv(), n_extra + n_act);
    Eigen::MatrixXd F_act;
    const ExtraColumns::Forces extra_forces =
        options.extra.make_forces ? options.extra.make_forces() : options.extra.forces;
    std::vector<contact::ContactInput> inputs(nc);
    std::vector<Eigen::Vector3d> torques(nc);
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
          torques[c] = w.torque_G;
        }
        frame.inputs = inputs;
        frame.measured_torque_G = torques;
        F.setZero();
        if (n_extra > 0) extra_forces(frame.time, r, F.leftCols(n_extra));
        if (actuators) {
          forward_kinematics(model, data, q);
          actuators->forces(data, frame.time, F_act);
          F.rightCols(n_act) = F_act;
          frame.actuator_magnitudes = actuators->magnitudes(frame.time);
        }
        frame.result = engine.analyze(q, u, inputs, F, frame.time);
        frame.activation = engine.constraints().activation();
        frame.cop_distance.assign(nc, std::numeric_limits<double>::quiet_NaN());
        if (nc > 0) forward_kinematics(model, data, q);
        for (std::size_t c = 0; c < nc; ++c) frame.foot_origin_G[c] = data.X_GB[static_cast<std::size_t>(foot_body[c])].p;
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
      if (options.progress) {  // counted under the lock, so that the counts reach it in order
        const std::lock_guard<std::mutex> lock(progress);
        options.progress(++done, frames);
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


}  // namespace stance::trial
