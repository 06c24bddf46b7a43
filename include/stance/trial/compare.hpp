#pragma once
/// The contact-model comparison of Hamner et al. 2013 (Tables 1–2, Fig. 5) and Dorn et al. 2012 (Fig. 6)
/// on one trial, as data: the inverse dynamics' generalized forces grouped by joint are the
/// contributors; every contact model replaces the measured ground reaction by its rows at the measured
/// CoP; its simulated total reaction is compared with the measured one (trial/metrics.hpp) over stance
/// and late stance. With muscle forces a second analysis per model, on the same active rows, splits
/// the joint moments into muscle columns and "joint_moments_minus_muscles" (the same total).
///
/// The steps of a comparison (what stance-compare runs):
///   const io::OsimModel osim = io::read_osim(model_file);
///   const auto loads = read_ground_reactions(loads_file, osim.model);
///   InverseDynamicsOptions id_options;  id_options.ground_reactions = loads;
///   const InverseDynamicsResult id = inverse_dynamics_of_files(osim.model, {coordinates_file}, id_options);
///   const ContactModelComparison c = compare_contact_models(osim, kinematics_of(id, coordinates_file),
///       every_nth_frame(id.num_frames(), 1), loads, id.generalized_forces, ComparisonOptions{});
///
/// Double only, as the rest of trial/; needs pugixml (the muscle readers): the `stance::osim` target.

#include "stance/contact/registry.hpp"
#include "stance/io/osim.hpp"
#include "stance/io/storage.hpp"
#include "stance/trial/analyze.hpp"
#include "stance/trial/ground_reactions.hpp"
#include "stance/trial/kinematics.hpp"
#include "stance/trial/metrics.hpp"
#include "stance/trial/muscles.hpp"
#include "stance/trial/native_muscles.hpp"
#include "stance/trial/setup.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::trial {

/// Generalized-force columns that each sum chosen coordinates of the inverse dynamics.
struct CoordinateGroups {
  std::vector<std::string> names;
  std::vector<std::vector<int>> coordinates;  ///< per group, coordinate indices
};

/// One group per joint with coordinates, named after the joint; the root joint (the one on ground
/// carrying translations) split into its translations ("residual_forces") and rotations
/// ("residual_moments"): the residual actuators of the inverse dynamics, their own contributors.
inline CoordinateGroups joint_groups(const Model<double>& model) {
  CoordinateGroups g;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const Joint<double>& joint = model.joints()[static_cast<std::size_t>(b)];
    if (joint.dof() == 0) continue;
    std::vector<int> translations, rotations;
    for (int i = 0; i < joint.dof(); ++i)
      (model.coordinate(joint.q_index() + i).kind == CoordinateKind::Translational ? translations : rotations)
          .push_back(joint.q_index() + i);
    if (model.body(b).parent == 0 && !translations.empty()) {
      g.names.push_back("residual_forces");
      g.coordinates.push_back(translations);
      if (!rotations.empty()) {
        g.names.push_back("residual_moments");
        g.coordinates.push_back(rotations);
      }
    } else {
      g.names.push_back(joint.name());
      std::vector<int> all = translations;
      all.insert(all.end(), rotations.begin(), rotations.end());
      g.coordinates.push_back(all);
    }
  }
  return g;
}

/// The name of the group holding `coordinate`, or "" if none does (or the model has no such coordinate).
inline std::string group_of(const Model<double>& model, const CoordinateGroups& groups, const std::string& coordinate) {
  int index = -1;
  try {
    index = model.coordinate_index(coordinate);
  } catch (const std::invalid_argument&) {
    return "";
  }
  for (std::size_t k = 0; k < groups.names.size(); ++k)
    if (std::find(groups.coordinates[k].begin(), groups.coordinates[k].end(), index) != groups.coordinates[k].end())
      return groups.names[k];
  return "";
}

/// Where the muscle columns of a comparison come from.
struct ComparisonMuscleInputs {
  /// Muscle forces by muscle name (a Static Optimization _force.sto, a CMC _Actuation_force.sto, a
  /// MuscleAnalysis _TendonForce.sto); "" for no muscle columns.
  std::string forces_file;
  /// MuscleAnalysis *_MomentArm_<coordinate>.sto files (trial/muscles.hpp); "" applies each force
  /// along the model's own path (trial/native_muscles.hpp), every coordinate it spans.
  std::string moment_arms_dir;
  MuscleSelection selection;  ///< muscles summed into named groups
};

/// The choices of a comparison; the defaults are stance-compare's.
struct ComparisonOptions {
  std::vector<std::string> models;  ///< contact models by registry name (contact/registry.hpp); empty: all, in its order
  double force_threshold = contact::ActivationParameters{}.force_threshold;  ///< N, every contact
  /// Paper or OpenSim (docs/contact-models.md): row activation, and the angular rows (OpenSim:
  /// Simbody's Weld orientation equations; Paper: frozen-axis rows).
  contact::ActivationPolicy policy = contact::ActivationPolicy::Paper;
  LeastSquaresWeights least_squares{};   ///< of the weighted models (SinglePoint, MultiPoint)
  int threads = 1;                       ///< results do not depend on it
  bool free_locked_coordinates = false;  ///< false: each locked coordinate is a row q̈ = 0 of every contributor
  ComparisonMuscleInputs muscles;
};

/// What one contact model gave on the trial.
struct ContactModelRun {
  std::string contact_model;  ///< its name in the registry (contact/registry.hpp)
  TrialResult joints;  ///< contributors: total, the joint groups, gravity, velocity
  /// With muscle inputs; contributors: total, the muscle columns, joint_moments_minus_muscles, gravity, velocity.
  std::optional<TrialResult> muscles;
  std::vector<ReactionComparison> comparisons;  ///< per contact, of `joints` (both analyses have the same total)
  ReactionErrors whole, late;                   ///< stance 0–100 % and 80–100 %
  double seconds = 0.0;                         ///< wall time of this model's analyses (s)
};

/// The source of a comparison's muscle columns.
enum class ComparisonMuscleSource { None, ModelPaths, MomentArmFiles };

/// A comparison's result: one run per contact model, in the order of ComparisonOptions::models.
struct ContactModelComparison {
  CoordinateGroups groups;  ///< the joint-group contributors
  std::vector<ContactModelRun> runs;
  ComparisonMuscleSource muscle_source = ComparisonMuscleSource::None;
  std::size_t muscle_count = 0;                     ///< muscles of the model (ModelPaths)
  std::string muscle_description;                   ///< where the forces (and moment arms) were read
  std::vector<std::string> moment_arm_coordinates;  ///< MomentArmFiles: the coordinates with moment arms
  /// The muscle columns the tables show: every muscle column but "other_muscles" and the rigid
  /// tendons' velocity column.
  std::vector<std::string> muscle_columns;
  /// Per contact, the contributors the tables show: the joint groups of ankle_angle_<side> and
  /// knee_angle_<side> (side from the contact's name: _r or _l), then gravity.
  std::vector<std::vector<std::string>> shown_contributors;
};

/// "r" or "l" for a body named ..._r or ..._l, else "".
inline std::string side_of(const std::string& body) {
  if (body.size() >= 2 && body.compare(body.size() - 2, 2, "_r") == 0) return "r";
  if (body.size() >= 2 && body.compare(body.size() - 2, 2, "_l") == 0) return "l";
  return "";
}

/// The comparison of the contact models `options.models` on the trial's `rows` of `kinematics`, with the
/// measured `loads` (the i-th load is the i-th contact, named after its body) and the inverse dynamics'
/// generalized forces `tau` (kinematics rows × nv; the joint groups sum them) — the same q and u as the
/// analysis (trial/setup.hpp kinematics_of). Each run's comparisons are of its joint analysis.
/// @throws std::invalid_argument for an unknown contact model, a policy other than Paper or OpenSim,
///         tau of the wrong shape, muscle options without forces or a model without muscles (ModelPaths);
///         io::FileError from the muscle readers; analyze_trial's exceptions.
inline ContactModelComparison compare_contact_models(const io::OsimModel& osim, const TrialKinematics& kinematics,
                                                     const std::vector<Eigen::Index>& rows,
                                                     const std::shared_ptr<const GroundReactions>& loads,
                                                     const Eigen::MatrixXd& tau, const ComparisonOptions& options) {
  const Model<double>& model = osim.model;
  require(loads != nullptr, "compare_contact_models: no measured ground reactions");
  require(options.policy == contact::ActivationPolicy::Paper || options.policy == contact::ActivationPolicy::OpenSim,
          "compare_contact_models: the policy must be Paper or OpenSim");
  require(tau.rows() == kinematics.q.rows() && tau.cols() == model.nv(), "compare_contact_models: tau is ", tau.rows(), " x ",
          tau.cols(), ", expected ", kinematics.q.rows(), " x ", model.nv(), " (kinematics rows x coordinates)");
  require(options.force_threshold >= 0.0, "compare_contact_models: the force threshold must be >= 0 N, got ",
          options.force_threshold);
  const ComparisonMuscleInputs& mi = options.muscles;
  require(mi.forces_file.empty() ? mi.moment_arms_dir.empty() && mi.selection.groups.empty() : true,
          "compare_contact_models: moment arms and muscle groups need a muscle forces file");
  std::vector<std::string> kinds = options.models;
  if (kinds.empty())
    for (const contact::ContactModelEntry<double>& m : contact::contact_models()) kinds.emplace_back(m.name);
  for (const std::string& k : kinds) (void)contact::contact_model(k);  // an unknown name fails before any analysis

  ContactModelComparison out;
  out.groups = joint_groups(model);
  const CoordinateGroups& groups = out.groups;
  const auto group_forces = [&groups, &tau](double, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
    for (std::size_t k = 0; k < groups.names.size(); ++k)
      for (int i : groups.coordinates[k]) F(i, static_cast<Eigen::Index>(k)) = tau(row, i);
  };

  // Muscle columns: forces along the model's paths, or moment-arm files x forces.
  std::optional<MuscleForces> muscles;
  std::optional<NativeMuscles> native;
  io::Table native_forces;
  ExtraColumns native_columns;
  if (!mi.forces_file.empty()) {
    if (!mi.moment_arms_dir.empty()) {
      muscles.emplace(model, mi.forces_file, mi.moment_arms_dir, mi.selection);
      out.muscle_source = ComparisonMuscleSource::MomentArmFiles;
      out.muscle_description = muscles->description();
      out.moment_arm_coordinates = muscles->coordinates();
      for (const std::string& m : muscles->names())
        if (m != "other_muscles") out.muscle_columns.push_back(m);
    } else {
      require(!osim.muscles.empty(), "compare_contact_models: model '", model.name(), "' has no muscles");
      native.emplace(osim);
      native_forces = io::read_storage(mi.forces_file);
      native->use_force_table(native_forces);
      native_columns = native->extra(kinematics, mi.selection);
      out.muscle_source = ComparisonMuscleSource::ModelPaths;
      out.muscle_count = native->size();
      out.muscle_description = native->description();
      for (const std::string& m : native_columns.names)
        if (m != "other_muscles" && m != kRigidTendonVelocityColumn) out.muscle_columns.push_back(m);
    }
  }

  contact::ActivationParameters activation;
  activation.force_threshold = options.force_threshold;
  contact::RowOptions row_options;
  row_options.simbody_orientation_rows = options.policy == contact::ActivationPolicy::OpenSim;
  TrialOptions trial_options;
  trial_options.threads = options.threads;
  trial_options.engine.compute_qdd = false;
  trial_options.engine.couplers = osim.couplers;
  trial_options.engine.free_locked_coordinates = options.free_locked_coordinates;
  trial_options.engine.contacts.policy = options.policy;
  trial_options.engine.contacts.least_squares = options.least_squares;

  for (const std::string& kind : kinds) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<contact::Contact<double>> contacts =
        contacts_for_loads(*loads, contact::contact_model(kind), activation, ContactNames::BodyName, row_options);
    ContactModelRun run;
    run.contact_model = kind;
    TrialOptions joint_options = trial_options;
    joint_options.extra.names = groups.names;
    joint_options.extra.forces = group_forces;
    run.joints = analyze_trial(model, kinematics, rows, contacts, loads.get(), nullptr, joint_options);
    if (native) {
      // The joint moments split into muscle columns and the rest: the same total, hence the same rows.
      TrialOptions muscle_options = trial_options;
      const Eigen::Index nm = static_cast<Eigen::Index>(native_columns.names.size());
      muscle_options.extra.names = native_columns.names;
      muscle_options.extra.names.push_back("joint_moments_minus_muscles");
      const ExtraColumns* base = &native_columns;
      muscle_options.extra.make_forces = [base, nm, &tau]() -> ExtraColumns::Forces {
        ExtraColumns::Forces f = base->make_forces();
        return [f, nm, &tau](double t, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
          f(t, row, F.leftCols(nm));
          F.col(nm) = tau.row(row).transpose() - F.leftCols(nm).rowwise().sum();
        };
      };
      run.muscles = analyze_trial(model, kinematics, rows, contacts, loads.get(), nullptr, muscle_options);
    }
    if (muscles) {
      // The joint moments split into muscle columns and the rest: the same total, hence the same rows.
      TrialOptions muscle_options = trial_options;
      const MuscleForces* mf = &*muscles;
      const Eigen::Index nm = static_cast<Eigen::Index>(mf->names().size());
      muscle_options.extra.names = mf->names();
      muscle_options.extra.names.push_back("joint_moments_minus_muscles");
      muscle_options.extra.forces = [mf, nm, &tau](double t, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
        mf->forces(t, F.leftCols(nm));
        F.col(nm) = tau.row(row).transpose() - F.leftCols(nm).rowwise().sum();
      };
      run.muscles = analyze_trial(model, kinematics, rows, contacts, loads.get(), nullptr, muscle_options);
    }
    for (std::size_t c = 0; c < contacts.size(); ++c) run.comparisons.push_back(compare_reactions(run.joints, c, *loads));
    run.whole = reaction_errors(run.comparisons);
    run.late = reaction_errors(run.comparisons, 80.0, 100.0);
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.runs.push_back(std::move(run));
  }

  if (!out.runs.empty())
    for (const std::string& contact : out.runs.front().joints.contacts) {
      std::vector<std::string> shown;
      for (const char* coordinate : {"ankle_angle_", "knee_angle_"}) {
        const std::string g = group_of(model, groups, coordinate + side_of(contact));
        if (!g.empty()) shown.push_back(g);
      }
      shown.push_back("gravity");
      out.shown_contributors.push_back(std::move(shown));
    }
  return out;
}

}  // namespace stance::trial
