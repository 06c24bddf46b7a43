#pragma once
/// The steps that turn OpenSim files into the inputs of a trial analysis, shared by the command-line
/// tools (and by any program that scripts a trial): the measured ground reactions, the kinematics
/// and joint moments of an inverse dynamics, the frames to analyse, and one contact per measured load.
///
/// A trial then reads as a page of steps:
///   const io::OsimModel osim = io::read_osim(model_file);
///   const auto loads = read_ground_reactions(loads_file, osim.model);
///   InverseDynamicsOptions id_options;  id_options.ground_reactions = loads;
///   const InverseDynamicsResult id = inverse_dynamics_of_files(osim.model, {coordinates_file}, id_options);
///   const TrialResult result = analyze_trial(osim.model, kinematics_of(id, coordinates_file),
///       every_nth_frame(id.num_frames(), 1), contacts_for_loads(*loads, contact::contact_model("rolling"), {}),
///       loads.get(), nullptr, options);
///
/// Needs pugixml (through the readers it uses): use it through the `stance::osim` target.

#include "stance/contact/registry.hpp"
#include "stance/io/storage.hpp"
#include "stance/trial/ground_reactions.hpp"
#include "stance/trial/inverse_dynamics.hpp"
#include "stance/trial/kinematics.hpp"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace stance::trial {

/// The measured ground reactions of an ExternalLoads file on `model`, shared by the inverse dynamics
/// and the analysis that both use them.
/// @throws io::FileError as `GroundReactions::read`.
inline std::shared_ptr<const GroundReactions> read_ground_reactions(const std::string& loads_file, const Model<double>& model,
                                                                    const GroundReactionOptions& options = {}) {
  return std::make_shared<const GroundReactions>(GroundReactions::read(loads_file, model, options));
}

/// The kinematics files of an inverse dynamics: a coordinates table (an IK .mot; q is differentiated
/// by quintic splines after an optional low-pass, as OpenSim's InverseDynamicsTool does), or q, u
/// and u̇ tables at the same times, used as given (CMC's Kinematics_q/_u/_dudt).
struct InverseDynamicsFiles {
  std::string coordinates;  ///< the coordinates table; "" when the three tables are given
  std::string q, u, udot;   ///< the tables, all three or none
  /// The file the kinematics are named after in summaries: the coordinates table, else the q table.
  const std::string& kinematics_file() const { return coordinates.empty() ? q : coordinates; }
};

/// Inverse dynamics of the files' kinematics at the frames in [options.time_begin, options.time_end],
/// which must lie inside the coordinates' (or the q table's) times.
/// @throws std::invalid_argument for both kinds of files or neither, or tables without all three;
///         the readers' exceptions, `require_time_range`'s and `run_inverse_dynamics`'s.
inline InverseDynamicsResult inverse_dynamics_of_files(const Model<double>& model, const InverseDynamicsFiles& files,
                                                       const InverseDynamicsOptions& options) {
  const bool tables = !files.q.empty() || !files.u.empty() || !files.udot.empty();
  require(tables != !files.coordinates.empty(), "inverse_dynamics_of_files: give a coordinates table or q, u and u̇ tables, ",
          tables ? "not both" : "none was given");
  if (!tables) {
    const io::Table coordinates = io::read_storage(files.coordinates);
    require_time_range(coordinates.time, options.time_begin, options.time_end, coordinates.file);
    return run_inverse_dynamics(model, coordinates, options);
  }
  require(!files.q.empty() && !files.u.empty() && !files.udot.empty(),
          "inverse_dynamics_of_files: the q, u and u̇ tables go together; missing: ", files.q.empty() ? "q " : "",
          files.u.empty() ? "u " : "", files.udot.empty() ? "u̇" : "");
  const io::Table q = io::read_storage(files.q);
  require_time_range(q.time, options.time_begin, options.time_end, q.file);
  return run_inverse_dynamics(model, q, io::read_storage(files.u), io::read_storage(files.udot), options);
}

/// The q and u of an inverse-dynamics solution as the kinematics of an analysis that runs on them, so
/// that the joint moments and the kinematics are one solution. `file` names them in summaries.
inline TrialKinematics kinematics_of(const InverseDynamicsResult& id, std::string file) {
  TrialKinematics k;
  k.file = std::move(file);
  k.time = id.times;
  k.q = id.q;
  k.u = id.u;
  k.speeds = id.kinematics_source == KinematicsSource::Tables ? SpeedSource::StatesTable : SpeedSource::SplineDerivative;
  k.description = "q and u of the inverse dynamics: " + id.kinematics;
  k.warnings = id.warnings;
  return k;
}

/// Rows 0 .. frames − 1 taken every `step`-th, the last always (an inverse dynamics already chose the
/// frames of the time range, as OpenSim's tools do).
/// @throws std::invalid_argument for step < 1.
inline std::vector<Eigen::Index> every_nth_frame(Eigen::Index frames, int step) {
  require(step >= 1, "every_nth_frame: step must be >= 1, got ", step);
  std::vector<Eigen::Index> rows;
  for (Eigen::Index r = 0; r < frames; ++r)
    if (r % step == 0 || r + 1 == frames) rows.push_back(r);
  return rows;
}

/// How `contacts_for_loads` names its contacts in outputs.
enum class ContactNames {
  LoadName,  ///< the ExternalForce's name (OpenSim's IAA without a ConstraintSet)
  BodyName,  ///< the foot body's name (one contact per foot)
};

/// One contact of model `entry` per measured load, in the loads' order (the i-th load loads the i-th
/// contact), on the body the load acts on, with row options `rows` (default: the papers' rows).
inline std::vector<contact::Contact<double>> contacts_for_loads(const GroundReactions& loads,
                                                                const contact::ContactModelEntry<double>& entry,
                                                                const contact::ActivationParameters& activation,
                                                                ContactNames names = ContactNames::BodyName,
                                                                const contact::RowOptions& rows = {}) {
  std::vector<contact::Contact<double>> contacts;
  for (const GroundReactionSource& s : loads.sources()) {
    contacts.push_back(entry.make(names == ContactNames::LoadName ? s.name : s.body_name, s.body_name, activation));
    contacts.back().options = rows;
  }
  return contacts;
}

}  // namespace stance::trial
