#pragma once
/// One trial of an induced acceleration analysis, built from OpenSim files as `stance-iaa` builds it:
/// an AnalyzeTool setup (as OpenSim's `analyze -S setup.xml` with an InducedAccelerations analysis)
/// and/or explicit files and options (`TrialInputs`), turned into the model, the measured ground
/// reactions, the kinematics, the contributors (actuators with their controls, the model's muscles
/// along their paths, or joint moments), one contact per measured load, the frames and the engine's
/// options. Both command-line tools and the Python module build their trials here, so a setup means
/// the same thing wherever it is read.
///
///   TrialInputs in;  in.setup = "subject01_Setup_IAA.xml";
///   const Trial trial(in);
///   const TrialResult result = trial.analyze();
///
/// What the trial could not compute, or used although it is probably wrong, is listed
/// (`not_computed`, `input_warnings`, `missing_from_total`) for the caller to report; `strict`
/// turns each into an error. Needs pugixml (through the readers): use it through `stance::osim`.

#include "stance/contact/registry.hpp"
#include "stance/io/actuators.hpp"
#include "stance/io/analyze_setup.hpp"
#include "stance/io/controls.hpp"
#include "stance/io/osim.hpp"
#include "stance/io/storage.hpp"
#include "stance/trial/actuator_forces.hpp"
#include "stance/trial/analyze.hpp"
#include "stance/trial/ground_reactions.hpp"
#include "stance/trial/inverse_dynamics.hpp"
#include "stance/trial/kinematics.hpp"
#include "stance/trial/muscles.hpp"
#include "stance/trial/native_muscles.hpp"
#include "stance/trial/outputs.hpp"
#include "stance/trial/setup.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace stance::trial {

/// A bad combination of trial inputs (both states and coordinates, an option of another mode, an
/// empty file name): the command line's usage error, Python's ValueError.
struct TrialInputError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// How messages name an input: `--step-interval` (the command line) or `step_interval` (Python).
enum class InputSpelling { CommandLine, Python };

/// What the contributors are: the model's actuators and muscles, or the joint moments of an inverse
/// dynamics (given by `forces`, or computed from the kinematics and the loads).
enum class Contributors { Actuators, JointMoments };

/// The contact rows and activation rules: the papers' (frozen-axis angular rows, the papers'
/// activation) or OpenSim's (Simbody's Weld orientation equations, OpenSim's activation).
enum class Policy { Paper, OpenSim };

/// The input `name` ("step-interval") as `spelling` writes it: "--step-interval" or "step_interval"
/// (Python's keyword; the repeatable "group" is "groups").
inline std::string spelled_option(InputSpelling spelling, std::string_view name) {
  if (spelling == InputSpelling::CommandLine) return "--" + std::string(name);
  std::string s(name == "group" ? "groups" : name);
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

/// The contact rows of `policy` (docs/contact-models.md#weld-frozen-axes-paper-vs-simbodys-weld-opensim):
/// under OpenSim every angular row (Weld's HoldRot*, the foot-axis models' FootRot*) is an orientation
/// equation of Simbody's Weld, as OpenSim's WeldConstraint; under Paper the frozen-axis rows of
/// Hamner et al. 2013 and Dorn et al. 2012. Which rows are on (e.g. all rows on) does not change them.
inline contact::RowOptions row_options_for(Policy policy) {
  contact::RowOptions options;
  options.simbody_orientation_rows = policy == Policy::OpenSim;
  return options;
}

/// The summary's line on the model's locked coordinates: held (rows q̈ = 0 of every contributor) or
/// freed (the input free-locked-coordinates, spelled as `spelling`).
inline std::string locked_coordinates_note(const Model<double>& model, bool freed,
                                           InputSpelling spelling = InputSpelling::CommandLine) {
  const std::vector<std::string> locked = locked_coordinates(model);
  if (locked.empty()) return "the model locks no coordinate";
  std::string list;
  for (const std::string& name : locked) list += (list.empty() ? "" : ", ") + name;
  return freed ? std::to_string(locked.size()) + " locked coordinates move freely (" +
                     spelled_option(spelling, "free-locked-coordinates") + "): " + list
               : std::to_string(locked.size()) + " locked coordinates held at q̈ = 0 in every contributor: " + list;
}

/// Checks that an input file exists before a reader gets it, so that the message says which input
/// or setup element (`what`) named it.
/// @throws TrialInputError for an empty path, io::FileError for a path that is not a regular file.
inline void require_input_file(const std::string& path, const std::string& what) {
  if (path.empty()) throw TrialInputError(what + ": no file given");
  if (!std::filesystem::is_regular_file(path))
    io::fail_at(io::FileLocation{path, 0, 0}, what, " does not exist or is not a file");
}

/// The inputs of a trial. Empty strings and unset optionals are "not given": the setup's value is
/// used where the setup has one, else the default said at each field.
struct TrialInputs {
  std::string setup;  ///< an AnalyzeTool setup with an <InducedAccelerations> analysis
  std::string model;  ///< the .osim model (default: the setup's <model_file>)
  /// The kinematics: a states table (q and u, and muscle states if any), or a coordinates table (IK
  /// .mot; u by spline derivative). Default: the setup's <states_file>, else its <coordinates_file>.
  std::string states, coordinates;
  /// The kinematics of an inverse dynamics as q, u and u̇ tables (joint moments computed, no `forces`).
  std::string q, u, udot;
  /// The rotational units of an inverse dynamics' kinematics tables (default: from their headers),
  /// for tables whose header is wrong (CMC's Kinematics_q/_u/_dudt say inDegrees=no in degrees).
  io::AngleUnits kinematics_angle_units = io::AngleUnits::FromHeader;
  std::string loads;  ///< ExternalLoads XML (default: the setup's <external_loads_file>)
  /// Actuator (force set) files added to the model's own actuators (default: the setup's force set
  /// files, which replace the model's own when the setup says so).
  std::vector<std::string> actuators;
  std::string controls;  ///< controls file (default: the setup's, or its ControlSetController's)
  Contributors contributors = Contributors::Actuators;
  /// Joint moments (an inverse dynamics storage) under JointMoments; a MuscleAnalysis's muscle
  /// forces under Actuators, with `moment_arms_dir` (the MuscleAnalysis's moment-arm files).
  std::string forces, moment_arms_dir;
  /// Muscles of their own column, and groups of one column each (the rest in one column
  /// 'other_muscles'): of the MuscleAnalysis's forces, the force table's or the states' muscles.
  std::optional<std::vector<std::string>> muscles;
  std::vector<MuscleGroup> groups;
  /// Muscle forces (Static Optimization's or CMC's force storage), applied along the model's paths.
  std::string muscle_forces;
  /// Fill in missing muscle states with OpenSim's defaults (else a missing state is an error).
  bool muscle_defaults_opensim = false;
  /// Outputs the caller writes that need the muscles (their paths; their tensions for forces), or
  /// the inverse dynamics: checked here so that an impossible request fails before any analysis.
  bool write_muscle_forces = false, write_muscle_lengths = false, write_moment_arms = false;
  bool write_inverse_dynamics = false;
  std::optional<double> t0, t1;  ///< the time range (default: the setup's, else the whole table)
  GrfInterpolation grf = GrfInterpolation::OpenSim;
  /// Seconds a frame may lie outside the ground reaction data (GroundReactionOptions; default 0).
  double grf_extrapolation_limit = 0.0;
  /// Low-pass cutoff of the coordinates, Hz (default: the setup's; ≤ 0 means none for a coordinates
  /// table; must be > 0 for an inverse dynamics).
  std::optional<double> lowpass;
  std::string contact;  ///< contact model of every load (default: the setup's constraints, else rolling)
  std::optional<double> threshold, mu, radius;  ///< activation (default: the setup's, else 5 N and the model's)
  std::optional<Policy> policy;                 ///< default: OpenSim with a setup, else Paper
  bool all_rows_on = false, free_locked_coordinates = false;
  bool strict = false;  ///< every input warning and missing force is an error
  int max_passes = 1, threads = 1;
  std::optional<int> step_interval;  ///< default: the setup's, else 1
  std::optional<std::vector<std::string>> bodies;              ///< bodies to report ("all"); default: the setup's
  std::optional<std::vector<std::string>> report_coordinates;  ///< coordinates to report ("all"); default: the setup's
  InputSpelling spelling = InputSpelling::CommandLine;
};

/// A trial built from `TrialInputs`: read-only once constructed (it holds pointers into itself, so
/// it is neither copied nor moved).
class Trial {
 public:
  /// Reads every file and builds the trial, in the order a setup is read: setup and model, actuators
  /// and controls, ground reactions, time range, kinematics, contacts, contributors, options.
  /// @throws TrialInputError for inputs that do not go together, io::FileError for a file that does
  ///         not exist or does not read, std::runtime_error under `strict` for a probably wrong input.
  explicit Trial(TrialInputs inputs) : in_(std::move(inputs)) {
    read_setup_and_model();
    read_actuators();
    read_ground_reactions();
    read_time_range();
    read_kinematics();
    make_contacts();
    make_contributors();
    read_options();
  }
  Trial(const Trial&) = delete;
  Trial& operator=(const Trial&) = delete;

  /// The analysis of every frame (`analyze_trial`); `require_strict` then applies `strict`.
  TrialResult analyze() const { return analyze(options); }
  /// The same with other engine or run options (e.g. without q̈, or with a progress line).
  TrialResult analyze(const TrialOptions& with) const {
    return analyze_trial(model(), kinematics, rows, contacts, loads.get(), actuators ? &*actuators : nullptr, with);
  }

  /// Under `strict`: a failed sanity check of `result`, then a force missing from 'total', is an error.
  /// @throws std::runtime_error naming the check (`check_failure_message`) or the missing forces.
  void require_strict(const TrialResult& result) const {
    if (!in_.strict) return;
    require_checks(result.checks);
    if (!missing_from_total.empty())
      throw std::runtime_error(option("strict") + ": " + missing_from_total_warning() +
                               " (give the missing forces as contributors, e.g. muscles with " + option("forces") + " and " +
                               option("moment-arms-dir") + ")");
  }

  /// The output files as the setup asks for them (its results directory, name, in_degrees,
  /// report_constraint_reactions, output precision and OpenSim's format), else stance's defaults;
  /// the coordinates to report, OpenSim's order of each constraint's two sides, and header notes on
  /// how `result` was obtained (kinematics, ground reactions, sampling, checks, warnings).
  OutputOptions output_options(const TrialResult& result) const {
    OutputOptions o;
    const io::InducedAccelerationsSettings* iaa = iaa_settings();
    if (setup) {
      o.directory = setup->results_directory;
      if (!setup->name.empty()) o.name = setup->name;
      o.format = OutputFormat::OpenSim;
      o.output_precision = setup->output_precision;
    }
    o.coordinates = coordinates;
    if (iaa) o.in_degrees = iaa->in_degrees;
    o.constraint_reactions = !contacts.empty() && (!iaa || iaa->report_constraint_reactions);
    // OpenSim orders a constraint's two sides by its bodies: a Point or Weld whose body_1 is the foot
    // puts the foot side first (a rolling constraint's surface, ground, comes first).
    if (iaa && iaa->constraints.size() == contacts.size())
      for (const io::IaaConstraintSpec& c : iaa->constraints)
        o.foot_side_first.push_back((c.kind == io::IaaConstraintKind::Point || c.kind == io::IaaConstraintKind::Weld) &&
                                    c.body_1 != "ground");
    // Header notes are free text: a '=' (possible in a path) would read as a header key.
    const auto note = [](std::string text) {
      std::replace(text.begin(), text.end(), '=', ':');
      return text;
    };
    o.notes.push_back(note("kinematics: " + kinematics.description));
    o.notes.push_back(note(std::string("ground reactions: ") + result.ground_reactions));
    o.notes.push_back(note("sampling: " + result.sampling));
    for (const TrialCheck& c : result.checks.checks) o.notes.push_back(note(format_check(c)));
    for (const std::string& n : controls_report) o.notes.push_back(note("controls: " + n));
    for (const std::string& w : input_warnings) o.notes.push_back(note("warning: " + w));
    if (!missing_from_total.empty()) o.notes.push_back(note("warning: " + missing_from_total_warning()));
    return o;
  }

  const TrialInputs& inputs() const { return in_; }
  const Model<double>& model() const { return osim->model; }
  /// The setup's InducedAccelerations analysis (nullptr without a setup).
  const io::InducedAccelerationsSettings* iaa_settings() const {
    return setup && setup->induced_accelerations ? &*setup->induced_accelerations : nullptr;
  }
  /// The policy in use (the input's, else OpenSim with a setup, else Paper).
  Policy policy() const { return in_.policy ? *in_.policy : setup ? Policy::OpenSim : Policy::Paper; }
  contact::RowOptions row_options() const { return row_options_for(policy()); }
  /// The input `name` ("step-interval") as the caller spells it: "--step-interval" or "step_interval".
  std::string option(std::string_view name) const { return spelled_option(in_.spelling, name); }

  /// The summary's warning for `missing_from_total`.
  std::string missing_from_total_warning() const {
    std::string list;
    for (const std::string& m : missing_from_total) list += (list.empty() ? "" : ", ") + m;
    return "'total' lacks the forces of " + list +
           ": it is not the measured motion's total, and the contact rows decided from it may differ";
  }

  // ---- what was built (read-only) ----------------------------------------------------------------
  std::optional<io::AnalyzeSetup> setup;
  std::string model_file;
  std::optional<io::OsimModel> osim;
  std::vector<io::ActuatorSpec> specs;  ///< every actuator, the model's and the force set files'
  std::string actuator_source;
  std::size_t muscles = 0;  ///< muscles of the model that are no contributor (and not listed otherwise)
  std::vector<std::string> other_forces;
  std::optional<io::ControlSet> controls;
  /// How the controls were chosen when the setup's controller is off (summary notes and headers).
  std::vector<std::string> controls_report;
  /// Set when every actuator contributes 0 because the setup's controller is off (Paper policy).
  std::string disabled_controller;
  std::string loads_file;
  std::shared_ptr<const GroundReactions> loads;
  double t0 = 0.0, t1 = 0.0;
  bool tables = false, by_inverse_dynamics = false;
  std::string states_file, coordinates_file;
  TrialKinematics kinematics;
  std::optional<InverseDynamicsResult> id;
  double threshold = 0.0;
  std::vector<contact::Contact<double>> contacts;
  std::optional<ActuatorForces> actuators;
  std::optional<MuscleForces> muscle_forces;   ///< muscles from a MuscleAnalysis's forces and moment arms
  std::optional<io::Table> states;             ///< the states table, when the kinematics come from one
  std::optional<io::Table> muscle_force_table;  ///< `muscle_forces`
  std::optional<NativeMuscles> native;          ///< the model's muscles, when stance computes them
  std::string moments_source;                   ///< where the joint moments came from, for the summary
  TrialOptions options;
  int step = 1;
  std::vector<std::string> coordinates;  ///< to report
  std::vector<Eigen::Index> rows;        ///< the frames to analyse
  /// Notes for the summary; what is not computed; inputs that are probably wrong but were used as
  /// given (`strict` makes each an error); forces of the model that act in the measured motion but
  /// that no contributor computes ('total' lacks them, and so does the active set decided from it).
  std::vector<std::string> notes, not_computed, input_warnings, missing_from_total;

 private:
  TrialInputs in_;

  TrialInputError error(const std::string& what) const { return TrialInputError(what); }
  bool given(const std::string& s) const { return !s.empty(); }

  void require_file(const std::string& path, const std::string& what) const { require_input_file(path, what); }

  /// The AnalyzeTool setup, if any, and the model.
  void read_setup_and_model() {
    if (given(in_.setup)) {
      require_file(in_.setup, option("setup"));
      setup = io::read_analyze_setup(in_.setup);
    }
    if (setup && !iaa_settings())
      io::fail_at(io::FileLocation{setup->file, 0, 0}, "the AnalyzeTool has no <InducedAccelerations> analysis");
    if (given(in_.states) && given(in_.coordinates))
      throw error("give " + option("states") + " or " + option("coordinates") + ", not both");
    model_file = given(in_.model) ? in_.model : setup ? setup->model_file : "";
    if (model_file.empty()) throw error("no model: give " + option("model") + " or a " + option("setup") + " with <model_file>");
    require_file(model_file, given(in_.model) ? option("model") : "the setup's <model_file>");
    osim = io::read_osim(model_file);
  }

  /// The actuators: the model's own (unless the setup replaces the force set), then the force set
  /// files; the controls.
  void read_actuators() {
    std::vector<std::string> actuator_files = in_.actuators;
    const bool replace = setup && setup->replace_force_set && in_.actuators.empty();
    if (setup && in_.actuators.empty()) actuator_files = setup->force_set_files;
    actuator_source = model_file;
    if (!replace) {
      const io::ActuatorSet own = io::read_actuators(model_file);
      specs = own.actuators;
      for (const io::SkippedForce& s : own.skipped) {
        if (s.kind.find("Muscle") != std::string::npos) ++muscles;
        else other_forces.push_back(s.kind + " '" + s.name + "'");
      }
    }
    for (const std::string& f : actuator_files) {
      require_file(f, "actuator set file");
      const io::ActuatorSet set = io::read_actuators(f);
      io::check_against_model(set, model());
      specs.insert(specs.end(), set.actuators.begin(), set.actuators.end());
      for (const io::SkippedForce& s : set.skipped) other_forces.push_back(s.kind + " '" + s.name + "' (" + f + ")");
      actuator_source += ", " + f;
    }

    const bool by_actuators = in_.contributors == Contributors::Actuators;
    std::string controls_file = given(in_.controls) ? in_.controls : setup ? setup->controls_file : "";
    if (controls_file.empty() && setup && by_actuators) controls_of_disabled_controller(controls_file);
    if (!controls_file.empty() && by_actuators) {
      require_file(controls_file, "controls file");
      controls = io::read_controls(controls_file);
    }
  }

  /// A setup whose ControlSetController is off (`enable_controller` false, or 3.x `isDisabled`), with a
  /// controls file. OpenSim 4.x's ControlSetController enables itself when its controls file loads,
  /// whatever the setup says (its 4.x flag is `enabled`; `enable_controller` is the 2.x name, not read),
  /// and the AnalyzeTool enables every controller in each frame: the controls drive the actuators.
  /// The OpenSim policy does the same and notes it; the Paper policy honours the flag, so every
  /// actuator contributes 0, a warning (and with `strict` an error at the controller's line).
  void controls_of_disabled_controller(std::string& controls_file) {
    const std::string policy_opensim = option("policy") + " opensim", policy_paper = option("policy") + " paper";
    for (const io::ControllerSpec& c : setup->controllers) {
      if (c.enabled || c.kind != "ControlSetController" || c.controls_file.empty()) continue;
      const std::string where = stance::detail::concat("the setup's ControlSetController '", c.name, "' (", setup->file,
                                                       ":", c.line, ") is disabled (enable_controller false)");
      if (policy() == Policy::OpenSim) {
        controls_file = c.controls_file;
        controls_report.push_back(where + ": OpenSim 4.x enables a ControlSetController whose controls file loads, so its "
                                  "controls " + c.controls_file + " drive the actuators, as under " + policy_opensim +
                                  " (" + policy_paper + " honours the flag: every actuator contributes 0)");
      } else {
        disabled_controller = where + ", and " + policy_paper + " honours that: every actuator contributes 0 and 'total' has "
                              "none of their forces (" + policy_opensim + " applies its controls " + c.controls_file +
                              " as OpenSim 4.x does; " + option("controls") + " gives them explicitly)";
        if (in_.strict) io::fail_at(io::FileLocation{setup->file, c.line, 0}, option("strict"), ": ", disabled_controller);
      }
      return;
    }
  }

  /// Controls evaluated outside their nodes' time range at the analysed frames: OpenSim's ControlLinear
  /// extends the line through the two end nodes (`extrapolate`, without `use_steps`) or holds the end
  /// node's value (io/controls.hpp), and so does stance; said in the summary and the headers, and an
  /// error with `strict` (naming the controls file and the first such control).
  void report_controls_outside_their_nodes() {
    if (!actuators || !controls || rows.empty()) return;
    const double first = kinematics.time[static_cast<std::size_t>(rows.front())];
    const double last = kinematics.time[static_cast<std::size_t>(rows.back())];
    int extended = 0, held = 0;
    const io::ControlLinear* example = nullptr;
    for (const ResolvedActuator& r : actuators->actuators()) {
      const io::ControlLinear* c = r.control;
      if (!c || (first >= c->t.front() && last <= c->t.back())) continue;
      if (!example) example = c;
      ++(c->extrapolate && !c->use_steps && c->t.size() >= 2 ? extended : held);
    }
    if (!example) return;
    std::ostringstream w;
    w << std::setprecision(10) << extended + held << " of " << actuators->size() << " actuators' controls (" << controls->file
      << ") do not cover the frames " << first << " to " << last << " s (the first, '" << example->name << "' at line "
      << example->line << ", has nodes over [" << example->t.front() << ", " << example->t.back() << "] s): " << extended
      << " extended along the line through their two end nodes (extrapolate true), " << held
      << " held at their end node's value (use_steps, or extrapolate false), as OpenSim's ControlLinear evaluates them";
    if (in_.strict) io::fail_at(io::FileLocation{controls->file, example->line, example->column}, option("strict"), ": ", w.str());
    input_warnings.push_back(w.str());
  }

  /// The measured ground reactions (before the kinematics: the inverse dynamics needs them).
  void read_ground_reactions() {
    loads_file = given(in_.loads) ? in_.loads : setup ? setup->external_loads_file : "";
    GroundReactionOptions grf_options;
    grf_options.interpolation = in_.grf;
    grf_options.extrapolation_limit = in_.grf_extrapolation_limit;
    if (!loads_file.empty()) {
      require_file(loads_file, given(in_.loads) ? option("loads") : "the setup's <external_loads_file>");
      loads = trial::read_ground_reactions(loads_file, model(), grf_options);
    }
  }

  /// The time range, and whether the joint moments come from inverse dynamics.
  void read_time_range() {
    const io::InducedAccelerationsSettings* iaa = iaa_settings();
    t0 = in_.t0 ? *in_.t0 : setup ? setup->initial_time : -std::numeric_limits<double>::infinity();
    t1 = in_.t1 ? *in_.t1 : setup ? setup->final_time : std::numeric_limits<double>::infinity();
    if (iaa && !in_.t0) t0 = std::max(t0, iaa->start_time);
    if (iaa && !in_.t1) t1 = std::min(t1, iaa->end_time);
    if (t0 > t1) throw error(stance::detail::concat("time range: t0 = ", t0, " s is after t1 = ", t1, " s"));
    // Joint moments without `forces` come from inverse dynamics, whose q and u the analysis then runs
    // on: the moments and the kinematics are one solution, as in stance-compare.
    tables = given(in_.q) || given(in_.u) || given(in_.udot);
    const bool joint_moments = in_.contributors == Contributors::JointMoments;
    by_inverse_dynamics = joint_moments && !given(in_.forces);
    const std::string q_u_udot = option("q") + ", " + option("u") + ", " + option("udot");
    if (!by_inverse_dynamics && (tables || in_.write_inverse_dynamics))
      throw error(joint_moments ? option("forces") + " gives the joint moments: " + q_u_udot + " and " +
                                      option("write-inverse-dynamics") + " are for computing them by inverse dynamics, without " +
                                      option("forces")
                                : q_u_udot + " and " + option("write-inverse-dynamics") + " are for " + option("contributors") +
                                      " joint-moments (inverse dynamics)");
  }

  /// The files of the inverse dynamics: the coordinates table, or all three q, u, u̇ tables.
  InverseDynamicsFiles inverse_dynamics_tables() const {
    InverseDynamicsFiles files;
    for (const auto& [file, name] : {std::pair{&in_.q, "q"}, std::pair{&in_.u, "u"}, std::pair{&in_.udot, "udot"}}) {
      if (file->empty())
        throw error(option("q") + ", " + option("u") + " and " + option("udot") + " go together: " + option(name) + " is missing");
      require_file(*file, option(name));
    }
    if (in_.lowpass)
      throw error(option("lowpass") + " applies to " + option("coordinates") + " (the q, u, u̇ tables are used as given)");
    files.q = in_.q;
    files.u = in_.u;
    files.udot = in_.udot;
    return files;
  }

  /// q and u: from a states table, differentiated from a coordinates table, or the inverse dynamics'.
  void read_kinematics() {
    const Model<double>& model = this->model();
    if (given(in_.states)) states_file = in_.states;
    else if (given(in_.coordinates)) coordinates_file = in_.coordinates;
    else if (setup && !setup->states_file.empty()) states_file = setup->states_file;
    else if (setup) coordinates_file = setup->coordinates_file;
    const std::string joint_moments = option("contributors") + " joint-moments without " + option("forces");
    if (by_inverse_dynamics) {
      // Inverse dynamics needs u̇: a coordinates table (differentiated) or q, u, u̇ tables, never states.
      if (given(in_.states))
        throw error(joint_moments + " computes the moments by inverse dynamics: give " + option("coordinates") + " or " +
                    option("q") + ", " + option("u") + " and " + option("udot") + ", not " + option("states") +
                    " (or give the moments with " + option("forces") + ")");
      if (tables && given(in_.coordinates))
        throw error("give either " + option("coordinates") + " or all of " + option("q") + ", " + option("u") + " and " +
                    option("udot") + ", not both");
      states_file.clear();
      if (tables) coordinates_file.clear();
      else if (coordinates_file.empty() && setup) coordinates_file = setup->coordinates_file;  // a setup may name both files
      if (!tables && coordinates_file.empty())
        throw error(joint_moments + " computes the moments by inverse dynamics: give " + option("coordinates") +
                    " <IK .mot> or " + option("q") + ", " + option("u") + " and " + option("udot") + " (or give the moments with " +
                    option("forces") + ")");
    } else if (states_file.empty() && coordinates_file.empty()) {
      throw error("no kinematics: give " + option("states") + " or " + option("coordinates") +
                  " (or a setup with <states_file>/<coordinates_file>)");
    }
    const std::string coordinates_what = given(in_.coordinates) ? option("coordinates") : "the setup's <coordinates_file>";
    if (by_inverse_dynamics) {
      InverseDynamicsOptions id_options;
      id_options.time_begin = t0;
      id_options.time_end = t1;
      id_options.ground_reactions = loads;
      id_options.angle_units = in_.kinematics_angle_units;
      InverseDynamicsFiles id_files;
      if (tables) {
        id_files = inverse_dynamics_tables();
      } else {
        require_file(coordinates_file, coordinates_what);
        id_files.coordinates = coordinates_file;
        if (setup && setup->lowpass_cutoff_frequency_for_coordinates && *setup->lowpass_cutoff_frequency_for_coordinates > 0.0)
          id_options.lowpass_cutoff_hz = *setup->lowpass_cutoff_frequency_for_coordinates;
        if (in_.lowpass) {
          id_options.lowpass_cutoff_hz = *in_.lowpass;
          if (!(id_options.lowpass_cutoff_hz > 0.0)) throw error(lowpass_must_be_positive());
        }
      }
      id = inverse_dynamics_of_files(model, id_files, id_options);
      kinematics = kinematics_of(*id, id_files.kinematics_file());
    } else if (!states_file.empty()) {
      require_file(states_file, given(in_.states) ? option("states") : "the setup's <states_file>");
      states = io::read_storage(states_file);
      kinematics = kinematics_from_states(model, *states);
      if (in_.lowpass)
        throw error(option("lowpass") + " applies to " + option("coordinates") + " only (states are used as given)");
      if (setup && !setup->speeds_file.empty())
        input_warnings.push_back("the setup's <speeds_file> " + setup->speeds_file +
                                 " is ignored: the speeds come from the states table (as in OpenSim)");
    } else {
      require_file(coordinates_file, coordinates_what);
      std::optional<double> cutoff;
      if (setup) cutoff = setup->lowpass_cutoff_frequency_for_coordinates;
      if (in_.lowpass) cutoff = *in_.lowpass;
      if (cutoff && !(*cutoff > 0.0)) cutoff.reset();
      kinematics = kinematics_from_coordinates(model, io::read_storage(coordinates_file), cutoff);
      // OpenSim's AnalyzeTool: a <speeds_file> beside a coordinates file gives u, as it is (not filtered).
      if (setup && !setup->speeds_file.empty()) read_speeds_file(setup->speeds_file);
    }
    if (!in_.free_locked_coordinates)
      for (std::string& w : locked_coordinate_warnings(model, kinematics, t0, t1)) kinematics.warnings.push_back(std::move(w));
  }

  std::string lowpass_must_be_positive() const {
    return in_.spelling == InputSpelling::CommandLine ? "flag --lowpass: must be > 0 Hz" : "lowpass: must be > 0 Hz";
  }

  /// u from the setup's <speeds_file>, row by row with the coordinates' rows (same times).
  void read_speeds_file(const std::string& file) {
    require_file(file, "the setup's <speeds_file>");
    const io::Table speeds = io::read_storage(file);
    const std::vector<double>& t = kinematics.time;
    bool same = speeds.time.size() == t.size();
    const double slack = io::time_tolerance(t);
    for (std::size_t r = 0; same && r < t.size(); ++r) same = std::abs(speeds.time[r] - t[r]) <= slack;
    if (!same)
      io::fail_at(io::FileLocation{file, 0, 0}, "the setup's <speeds_file> has ", speeds.time.size(), " rows over [",
                  speeds.time.empty() ? 0.0 : speeds.time.front(), ", ", speeds.time.empty() ? 0.0 : speeds.time.back(),
                  "] s, and the coordinates used (", kinematics.file, ") ", t.size(), " rows over [", t.front(), ", ",
                  t.back(), "] s: stance reads the speeds row by row, so they must have the same times");
    kinematics.u = io::coordinates_from_table(model(), speeds, io::StateKind::Speed, io::AngleUnits::FromHeader, false,
                                              &kinematics.warnings);
    kinematics.speeds = SpeedSource::StatesTable;
    kinematics.description += "; u replaced by the speeds table " + file + " (the setup's <speeds_file>, as OpenSim)";
  }

  /// A contact of model `kind` (a name of `contact::contact_models()`).
  contact::Contact<double> make_contact(const std::string& kind, const std::string& name, const std::string& body,
                                        const contact::ActivationParameters& p) const {
    const contact::ContactModelEntry<double>* entry = nullptr;
    try {
      entry = &contact::contact_model(kind);
    } catch (const std::invalid_argument& e) {  // the registry's message: the kind and the known ones
      throw error(e.what());
    }
    contact::Contact<double> c = entry->make(name, body, p);
    c.options = row_options();
    return c;
  }

  /// One contact per measured load: the setup's ConstraintSet paired by order, or `contact` on each
  /// load's body.
  void make_contacts() {
    const io::InducedAccelerationsSettings* iaa = iaa_settings();
    threshold = in_.threshold ? *in_.threshold : iaa ? iaa->force_threshold : 5.0;
    if (threshold < 0.0)
      throw error(in_.spelling == InputSpelling::CommandLine ? "flag --threshold: must be >= 0 N" : "threshold: must be >= 0 N");
    if (given(in_.contact)) {  // an unknown name fails before any other check of the contacts
      try {
        contact::contact_model(in_.contact);
      } catch (const std::invalid_argument& e) {
        throw error(e.what());
      }
    }
    if (loads) {
      const std::size_t ns = loads->size();
      if (iaa && iaa->constraints.size() != ns)
        io::fail_at(io::FileLocation{setup->file, iaa->line, iaa->column}, "the ConstraintSet has ", iaa->constraints.size(),
                    " constraints but the ExternalLoads ", loads_file, " applies ", ns,
                    " forces; OpenSim pairs the i-th force with the i-th constraint");
      for (std::size_t i = 0; i < ns; ++i) {
        const GroundReactionSource& src = loads->sources()[i];
        contact::ActivationParameters p;
        p.force_threshold = threshold;
        std::string kind = given(in_.contact) ? in_.contact : "rolling";
        std::string name = src.name, body = src.body_name;
        if (iaa) {
          const io::IaaConstraintSpec& c = iaa->constraints[i];
          name = c.name;
          p.friction_coefficient = c.friction_coefficient;
          p.contact_radius = c.contact_radius;
          if (c.kind == io::IaaConstraintKind::RollingOnSurface) {
            body = c.rolling_body;
            if (!given(in_.contact)) kind = "rolling";
          } else if (c.kind == io::IaaConstraintKind::Point || c.kind == io::IaaConstraintKind::Weld) {
            body = c.body_1 == "ground" ? c.body_2 : c.body_1;
            if (!given(in_.contact)) kind = c.kind == io::IaaConstraintKind::Point ? "point" : "weld";
          } else {
            io::fail_at(io::FileLocation{setup->file, c.line, c.column}, "constraint <", c.element, "> '", c.name,
                        "' is not supported (RollingOnSurfaceConstraint, PointConstraint, WeldConstraint are)");
          }
          if (body != src.body_name) {
            // The i-th constraint replaces the i-th force: a different body means a swapped order, and
            // the contact's rows would be enforced at a CoP measured under the other foot.
            const std::string what = "constraint '" + name + "' is on " + body + " while its paired ExternalForce '" +
                                     src.name + "' is applied to " + src.body_name +
                                     " (OpenSim pairs them by order, and so does stance: list the constraints in the "
                                     "order of the ExternalLoads' forces)";
            if (in_.strict) io::fail_at(io::FileLocation{setup->file, c.line, c.column}, what);
            input_warnings.push_back(what);
          }
        }
        if (in_.mu) p.friction_coefficient = *in_.mu;
        if (in_.radius) p.contact_radius = *in_.radius;
        contacts.push_back(make_contact(kind, name, body, p));
      }
    } else if (iaa && !iaa->constraints.empty()) {
      io::fail_at(io::FileLocation{setup->file, iaa->line, iaa->column},
                  "the ConstraintSet has constraints but the setup names no <external_loads_file> (and no ", option("loads"), ")");
    }
  }

  /// The contributors' generalized forces: actuators with their controls, muscles from files, or
  /// joint moments; and what is not computed.
  void make_contributors() {
    const Model<double>& model = this->model();
    options.engine.couplers = osim->couplers;
    for (const CoordinateCoupler& c : options.engine.couplers)
      notes.push_back("coupler '" + c.name + "': " + c.dependent + " = f(" + c.independent +
                      ") is a constraint row of every contributor (its force is internal, in no reaction)");
    options.engine.prescribed = osim->prescribed;
    for (const PrescribedCoordinate& p : options.engine.prescribed)
      notes.push_back("coordinate '" + p.coordinate + "' is prescribed by a function of time: a row q̈ = p̈(t) of every "
                      "contributor, its demand in the velocity column");
    options.engine.free_locked_coordinates = in_.free_locked_coordinates;
    notes.push_back(locked_coordinates_note(model, in_.free_locked_coordinates, in_.spelling));
    const bool selection_given = in_.muscles.has_value() || !in_.groups.empty();
    if (in_.contributors == Contributors::Actuators) {
      if (given(in_.moment_arms_dir) != given(in_.forces))
        throw error("muscle contributors need both " + option("forces") + " <muscle forces .sto> and " +
                    option("moment-arms-dir") + " <dir>");
      if (given(in_.forces)) {
        require_file(in_.forces, option("forces"));
        muscle_forces.emplace(model, in_.forces, in_.moment_arms_dir, muscle_selection());
        options.extra = muscle_forces->extra();
        notes.push_back(muscle_forces->description());
        std::string without;
        for (const Coordinate<double>& c : model.coordinates())
          if (std::find(muscle_forces->coordinates().begin(), muscle_forces->coordinates().end(), c.name) ==
              muscle_forces->coordinates().end())
            without += (without.empty() ? "" : ", ") + c.name;
        if (!without.empty()) {
          not_computed.push_back("muscle forces on coordinates without a moment-arm file (" + without +
                                 "): none, in every muscle column and in 'total'");
          missing_from_total.push_back("the muscle forces on " + without);
        }
      }
      if (!muscle_forces) make_native_muscles();
      if (selection_given && !muscle_forces && !(native && native->source() != TensionSource::None))
        throw error(option("muscles") + " and " + option("group") + " select muscle contributors, and there are none: give " +
                    option("forces") + " and " + option("moment-arms-dir") + ", " + option("muscle-forces") +
                    ", or a states table with muscle states");
      actuators.emplace(model, specs, actuator_source, controls ? &*controls : nullptr);
      if (!actuators->missing_controls().empty() && controls) {
        std::string list;
        for (const std::string& m : actuators->missing_controls()) list += (list.empty() ? "" : ", ") + m;
        notes.push_back("no control in " + controls->file + " for: " + list + " (force 0, as OpenSim)");
      }
      if (!controls && actuators->size() > 0) {
        const std::string what = !disabled_controller.empty()
                                     ? disabled_controller
                                     : std::to_string(actuators->size()) + " actuators and no controls file (" +
                                           option("controls") + " or the setup's ControlSetController): every actuator "
                                           "contributes 0 and 'total' has none of their forces";
        if (in_.strict && disabled_controller.empty()) throw std::runtime_error(option("strict") + ": " + what);
        input_warnings.push_back(what);
      }
    } else {
      if (given(in_.moment_arms_dir) || selection_given)
        throw error(option("moment-arms-dir") + ", " + option("muscles") + " and " + option("group") +
                    " are for muscle contributors, not " + option("contributors") + " joint-moments");
      if (given(in_.muscle_forces) || in_.muscle_defaults_opensim)
        throw error(option("muscle-forces") + " and " + option("muscle-defaults") + " are for muscle contributors, not " +
                    option("contributors") + " joint-moments");
      if (in_.write_muscle_lengths || in_.write_moment_arms) native.emplace(*osim);
    }
    if (in_.write_muscle_forces && !(native && native->source() != TensionSource::None))
      throw error(option("write-muscle-forces") + " needs the muscle tensions: muscle states in the states table, " +
                  option("muscle-forces") + ", or " + option("muscle-defaults") + " opensim");
    if ((in_.write_muscle_lengths || in_.write_moment_arms) && !native)
      throw error(option("write-muscle-lengths") + " and " + option("write-moment-arms") + " need the model's muscles, and model '" +
                  model.name() + "' has none stance computes" +
                  (muscle_forces ? " here (" + option("forces") + " with " + option("moment-arms-dir") + " gives them)" : ""));
    if (id) {
      // Column i is coordinate i, labelled as OpenSim's ID storage (the columns `forces` reads back).
      options.extra.names = id->labels;
      const Eigen::MatrixXd* tau = &id->generalized_forces;
      options.extra.forces = [tau](double, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
        for (Eigen::Index i = 0; i < tau->cols(); ++i) F(i, i) = (*tau)(row, i);
      };
      moments_source = "inverse dynamics of " + kinematics.file + ", " +
                       (id->kinematics_source == KinematicsSource::Tables ? std::string("q, u, u̇ tables as given")
                        : id->lowpass_cutoff_hz > 0.0 ? stance::detail::concat("low-pass ", id->lowpass_cutoff_hz, " Hz")
                                                      : std::string("no low-pass filter")) +
                       (loads ? ", under the ground reactions above (" : ", with no external loads (") + std::to_string(id->labels.size()) +
                       " generalized forces); the analysis runs on its q, u and frames";
    } else if (in_.contributors == Contributors::JointMoments) {
      require_file(in_.forces, option("forces"));
      joint_moments_ = read_joint_moments(in_.forces);
      options.extra.names = joint_moments_->names;
      const JointMoments* jm = &*joint_moments_;
      options.extra.forces = [jm](double t, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) {
        const auto at = io::interpolation_at(jm->table, t, "joint-moments");
        for (std::size_t k = 0; k < jm->names.size(); ++k)
          F(jm->coordinate[k], static_cast<Eigen::Index>(k)) = io::interpolate(jm->table, at, jm->column[k]);
      };
      moments_source = in_.forces + ", interpolated linearly at the frame times";
    }
    if (muscles > 0 && in_.contributors == Contributors::JointMoments)
      notes.push_back(std::to_string(muscles) + " muscles of the model are no contributors of their own: the joint moments carry their net effect");
    else if (muscles > 0 && !muscle_forces && !(native && native->source() != TensionSource::None)) {
      not_computed.push_back(std::to_string(muscles) +
                             " muscle contributors: muscle forces come from the muscle states (activation, fiber length), "
                             "and the kinematics have none (" + (states ? "the states table has no muscle state columns" : std::string("no states table")) +
                             "); give a states table with them (CMC's _states.sto), the forces with " + option("muscle-forces") +
                             ", or OpenSim's default states with " + option("muscle-defaults") +
                             " opensim. Their forces are also absent from 'total'");
      missing_from_total.push_back(std::to_string(muscles) + " muscles");
    }
    for (const std::string& f : other_forces) {
      not_computed.push_back("force " + f + ": not an actuator stance models; not counted in any contributor");
      // Joint moments from inverse dynamics carry every force of the measured motion.
      if (in_.contributors == Contributors::Actuators) missing_from_total.push_back("force " + f);
    }
    if (actuators)
      for (const std::string& d : actuators->disabled()) not_computed.push_back("actuator '" + d + "': disabled in its file");
  }

  /// The muscles of their own column and the groups (`muscles`, `groups`); every muscle when neither.
  MuscleSelection muscle_selection() const {
    MuscleSelection selection;
    if (in_.muscles) selection.muscles = *in_.muscles;
    selection.groups = in_.groups;
    return selection;
  }

  /// Joint moments of an inverse dynamics table as generalized-force columns, interpolated linearly.
  struct JointMoments {
    io::Table table;
    std::vector<int> coordinate;  ///< per used column
    std::vector<Eigen::Index> column;
    std::vector<std::string> names;
  };
  std::optional<JointMoments> joint_moments_;

  JointMoments read_joint_moments(const std::string& path) const {
    JointMoments j;
    j.table = io::read_storage(path);
    for (int i = 0; i < model().nq(); ++i) {
      const std::string& c = model().coordinate(i).name;
      for (const char* suffix : {"_moment", "_force"})
        if (j.table.has(c + suffix)) {
          j.coordinate.push_back(i);
          j.column.push_back(j.table.column(c + suffix));
          j.names.push_back(c + suffix);
          break;
        }
    }
    if (j.names.empty())
      io::fail_at(io::FileLocation{path, 0, 0}, "no column <coordinate>_moment or <coordinate>_force for any coordinate of model '",
                  model().name(), "'");
    return j;
  }

  /// The model's muscles as stance computes them, their tensions from `muscle_forces`, from 1 N
  /// (compute_potentials_only), or from the muscle states of the states table (with OpenSim's default
  /// for a missing state column under `muscle_defaults_opensim`); none when the kinematics have no
  /// muscle states (reported as not computed).
  void make_native_muscles() {
    const bool opensim_defaults = in_.muscle_defaults_opensim;
    const io::InducedAccelerationsSettings* iaa = iaa_settings();
    if (osim->muscles.empty()) {
      if (given(in_.muscle_forces) || opensim_defaults)
        throw error(option("muscle-forces") + " and " + option("muscle-defaults") + ": model '" + model().name() +
                    "' has no muscles");
      return;
    }
    native.emplace(*osim);
    if (given(in_.muscle_forces)) {
      if (opensim_defaults)
        throw error(option("muscle-defaults") + " is for muscle states; " + option("muscle-forces") +
                    " gives the forces themselves");
      require_file(in_.muscle_forces, option("muscle-forces"));
      muscle_force_table = io::read_storage(in_.muscle_forces);
      native->use_force_table(*muscle_force_table);
    } else if (iaa && iaa->compute_potentials_only) {
      native->use_unit_tension();
    } else if (states && (opensim_defaults || native->has_muscle_states(*states))) {
      native->use_states(*states, opensim_defaults ? MuscleDefaults::OpenSim : MuscleDefaults::Refuse);
      if (!native->warnings().empty())
        notes.push_back(std::to_string(native->warnings().size()) + " muscle state(s) missing from " + states->file +
                        " take OpenSim's default value (" + option("muscle-defaults") + " opensim), e.g. " +
                        native->warnings().front());
    } else if (opensim_defaults) {
      throw error(option("muscle-defaults") + " opensim fills in the muscle states of a states table (" + option("states") +
                  " or the setup's <states_file>); these kinematics come from " + kinematics.file);
    }
    for (const std::string& u : native->unsupported()) {
      not_computed.push_back("muscle " + u + ": stance has no model of its force (Thelen2003Muscle and "
                             "Millard2012EquilibriumMuscle are modelled); not counted in any contributor");
      missing_from_total.push_back("muscle " + u);
    }
    if (native->source() == TensionSource::None) return;
    options.extra = native->extra(kinematics, muscle_selection());
    notes.push_back(std::to_string(native->size()) + " muscle contributors computed natively (paths and force models of " +
                    model_file + "): " + native->description());
    if (native->has_velocity_column())
      notes.push_back(std::string("column ") + kRigidTendonVelocityColumn +
                      ": the fiber-velocity part of the rigid-tendon muscles' forces, which OpenSim puts in 'total' only");
    muscles = 0;  // counted: every muscle of the model is a contributor or listed as not computed
  }

  /// Activation policy, threads, frames, and the bodies and coordinates to report.
  void read_options() {
    const Model<double>& model = this->model();
    const io::InducedAccelerationsSettings* iaa = iaa_settings();
    options.engine.contacts.policy = in_.all_rows_on              ? contact::ActivationPolicy::AllRowsOn
                                     : policy() == Policy::OpenSim ? contact::ActivationPolicy::OpenSim
                                                                   : contact::ActivationPolicy::Paper;
    if (iaa && iaa->compute_potentials_only && !in_.all_rows_on && !in_.policy) {
      options.engine.contacts.policy = contact::ActivationPolicy::AllRowsOn;
      notes.push_back(std::string("compute_potentials_only: every contact row is on while loaded (as OpenSim)") +
                      (native ? "; each muscle applies 1 N (its potential), the other actuators their controls" : ""));
    }
    if (in_.max_passes < 1) throw error(option("max-passes") + ": must be >= 1");
    if (in_.threads < 1) throw error(option("threads") + ": must be >= 1");
    options.engine.contacts.max_passes = in_.max_passes;
    options.threads = in_.threads;
    step = in_.step_interval ? *in_.step_interval : iaa ? iaa->step_interval : 1;
    if (step < 1) throw error(option("step-interval") + ": must be >= 1");

    std::vector<std::string> body_names;
    if (in_.bodies) body_names = *in_.bodies;
    else if (iaa) body_names = iaa->body_names;
    std::vector<std::string> out_bodies;
    for (const std::string& b : body_names) {
      if (io::detail::iequals(b, "all")) {
        for (int i = 1; i < model.num_bodies(); ++i) out_bodies.push_back(model.body(i).name);
      } else if (b != "center_of_mass") {
        if (std::none_of(model.bodies().begin(), model.bodies().end(), [&](const Body<double>& x) { return x.name == b; }))
          throw error("body '" + b + "' (to report) is not a body of model '" + model.name() + "'");
        out_bodies.push_back(b);
      }
    }
    options.engine.bodies = out_bodies;

    std::vector<std::string> coordinate_names;
    if (in_.report_coordinates) coordinate_names = *in_.report_coordinates;
    else if (iaa) coordinate_names = iaa->coordinate_names;
    for (const std::string& c : coordinate_names) {
      if (io::detail::iequals(c, "all")) {
        coordinates.clear();
        for (const Coordinate<double>& x : model.coordinates()) coordinates.push_back(x.name);
        break;
      }
      if (std::none_of(model.coordinates().begin(), model.coordinates().end(), [&](const Coordinate<double>& x) { return x.name == c; }))
        throw error("coordinate '" + c + "' (to report) is not a coordinate of model '" + model.name() + "'");
      coordinates.push_back(c);
    }

    if (id) {
      // The inverse dynamics already chose the frames in [t0, t1], as OpenSim's tool (and stance-compare) does.
      rows = every_nth_frame(id->num_frames(), step);
    } else {
      require_time_range(kinematics.time, t0, t1, kinematics.file);
      rows = select_frames(kinematics.time, t0, t1, step);
    }
    report_controls_outside_their_nodes();
  }
};

}  // namespace stance::trial
