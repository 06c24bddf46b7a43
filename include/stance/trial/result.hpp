#pragma once
/// What a trial analysis returns: every analysed frame's contributions and activation, the run's
/// largest invariant residuals, and the outcome of its sanity checks (`TrialCheck`, evaluated by
/// `evaluate_checks` in trial/checks.hpp).

#include "stance/iaa/engine.hpp"
#include "stance/trial/kinematics.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace stance::trial {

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

/// One analysed frame.
struct TrialFrame {
  Eigen::Index row = 0;  ///< row of the kinematics table
  double time = 0.0;     ///< s
  std::vector<contact::ContactInput> inputs;  ///< measured load per contact at `time`
  /// Per contact: the measured free torque at `time` (N·m, ground axes), the moment of the measured
  /// load about its CoP `inputs[c].cop_G` (the ExternalForce's torque columns; zero without them).
  std::vector<Eigen::Vector3d> measured_torque_G;
  Eigen::VectorXd actuator_magnitudes;        ///< control × optimal force (N or N·m), per actuator
  iaa::FrameResult<double> result;
  contact::FrameActivation activation;
  /// Per contact: horizontal distance (m, perpendicular to gravity) from the measured CoP to the
  /// nearest origin of the foot's bodies (`TrialCheckOptions::cop_distance_limit`); NaN when the
  /// contact is not loaded.
  std::vector<double> cop_distance;
  /// Per contact: the origin of its foot body (`TrialResult::contact_bodies`) in ground at this
  /// frame's q (m), the point OpenSim's constraint reactions take the foot side's moment about
  /// (trial/outputs.hpp). The reactions' own moment point is the CoP, `inputs[c].cop_G`.
  std::vector<Eigen::Vector3d> foot_origin_G;
};

struct TrialResult {
  std::vector<std::string> contributors;  ///< total, extra columns, actuators, gravity, velocity
  std::vector<std::string> coordinates;   ///< the model's, in q order
  std::vector<std::string> contacts;      ///< contact names, in order
  std::vector<std::string> contact_bodies;  ///< per contact, its foot body (Contact::body)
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

}  // namespace stance::trial
