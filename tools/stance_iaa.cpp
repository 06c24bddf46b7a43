// stance-iaa: induced acceleration analysis of a trial from OpenSim files, driven by an AnalyzeTool
// setup (as OpenSim's `analyze -S setup.xml` with an InducedAccelerations analysis) or by flags alone.
// Writes OpenSim-compatible storages (stance/trial/outputs.hpp) and prints a summary on stdout.
//
// Exit codes: 0 success; 1 a file or the analysis failed (the message names the file, line and
// column where one exists); 2 a bad command line (unknown flag, missing or bad value).

#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/muscles.hpp>
#include <stance/trial/native_muscles.hpp>
#include <stance/trial/outputs.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/trial/setup.hpp>
#include <stance/io/actuators.hpp>
#include <stance/io/analyze_setup.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include "command_line.hpp"
#include "programs.hpp"
#include "progress.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::tool {
namespace {

inline const char* kUsage = R"(stance-iaa: induced acceleration analysis (stance)

Usage:
  stance-iaa --setup <AnalyzeTool setup XML> [overrides]
  stance-iaa --model <.osim> (--states <.sto> | --coordinates <.mot/.sto>) [--loads <ExternalLoads XML>] [options]
  stance-iaa --model <.osim> --contributors joint-moments (--coordinates <IK .mot> [--lowpass HZ] |
             --q <.sto> --u <.sto> --udot <.sto>) [--loads <ExternalLoads XML>] [options]

Inputs
  --setup FILE            OpenSim AnalyzeTool setup with an InducedAccelerations analysis: model, force set
                          files, states/coordinates, external loads, controls, times, step interval,
                          coordinates and bodies to report, and the ConstraintSet (the i-th constraint
                          replaces the i-th ExternalForce, as OpenSim pairs them). Flags below override it.
  --model FILE            .osim model (its CoordinateActuator/PointActuator/TorqueActuator are contributors).
  --actuators FILE        actuator set XML appended to the model's (repeatable; a setup's force_set_files).
  --controls FILE         ControlSet XML: actuator force = control(t) x optimal_force (default: the setup's
                          ControlSetController's; one with enable_controller false is used under --policy
                          opensim, as OpenSim 4.x does, and ignored under --policy paper). Outside its nodes
                          a control is extrapolated or held as OpenSim's ControlLinear does, with a warning.
  --states FILE           states table: q and u by column name.
  --coordinates FILE      coordinates table: q by column name, u by natural cubic spline derivative.
  --lowpass HZ            low-pass the coordinates (only with --coordinates); default: the setup's, else none.
  --loads FILE            ExternalLoads XML (its data file is read from it).
  --grf linear|cubic|opensim
                          interpolation of the ground reactions (default opensim: OpenSim's ExternalForce).
Contacts (without a setup: one contact per ExternalForce, on its body)
  --contact KIND          @CONTACT_MODELS@
                          (default: the setup's constraint kinds, else rolling; --list-models describes them).
  --threshold N           force threshold in N (default: the setup's force_threshold, else 5).
  --mu VALUE              friction coefficient (default: the setup's per constraint, else 0.65).
  --radius M              contact radius in m (default: the setup's per constraint, else 0.01).
  --policy paper|opensim  activation rules: the paper's (measured vertical load) or OpenSim's (default:
                          opensim with --setup, to reproduce OpenSim's analysis; paper with flags alone).
                          It also sets the angular rows of weld and the foot-axis models: opensim holds
                          the rotation by Simbody's Weld orientation equations (OpenSim's WeldConstraint,
                          whose bias adds a velocity term while the foot turns), paper by frozen-axis
                          rows α · n = 0; gravity and actuator contributions are the same under both.
  --all-rows-on           every row on while loaded (OpenSim's compute_potentials_only); the rows
                          themselves still follow --policy.
  --max-passes N          re-decide the active set up to N times (default 1, as OpenSim and the paper).
  --free-locked-coordinates
                          let the model's locked coordinates move; by default each is a row q̈ = 0 of every
                          contributor, as in OpenSim's IAA (inverse dynamics ignores locks either way).
Contributors
  --contributors actuators|joint-moments
                          actuators (default): the model's actuators with their controls;
                          joint-moments: one column per coordinate, <coordinate>_moment (rotational) or
                          <coordinate>_force (translational): from --forces (an inverse dynamics .sto,
                          interpolated linearly), else computed by inverse dynamics as stance-compare does:
                          from --coordinates (optional --lowpass; q, u, u̇ of quintic splines, as OpenSim's
                          InverseDynamicsTool) or from --q/--u/--udot tables, under the --loads; the
                          analysis then runs on the inverse dynamics' own q and u and frames.
  --forces FILE           joint moments (with --contributors joint-moments), or muscle forces.
  --q/--u/--udot FILE     q, u, u̇ tables at the same times (CMC's Kinematics_q/_u/_dudt) for the inverse
                          dynamics of --contributors joint-moments without --forces.
  --write-inverse-dynamics FILE
                          write the computed joint moments as an OpenSim ID storage (usable as --forces).
  --moment-arms-dir DIR   MuscleAnalysis moment arm files *_MomentArm_<coordinate>.sto: with --forces
                          (*_Actuation_force.sto or *_TendonForce.sto), muscle contributors = moment
                          arms x forces, on the coordinates that have a moment-arm file.
  --muscle-forces FILE    muscle forces (N) by muscle name, e.g. a Static Optimization _force.sto or a CMC
                          _Actuation_force.sto: each applied along the model's own path (for kinematics
                          without muscle states, e.g. IK + Static Optimization).
  --muscle-defaults opensim
                          a muscle state missing from the states table takes OpenSim's default (activation
                          0.05, fiber length 0.1 m unless the model says otherwise), as OpenSim's
                          AnalyzeTool does; without it a missing state column is an error.
  --muscles a,b,...       muscle columns (default: every muscle of the moment-arm files).
  --group NAME=a,b,...    a column summing muscles (repeatable). With --muscles or --group, the
                          muscles left over form one column "other_muscles".
Frames and outputs
  --t0 S, --t1 S          time range (default: the setup's initial/final time, else the whole table).
  --step-interval N       every N-th row (first and last always), as OpenSim (default 1 or the setup's).
  --threads N             worker threads (default 1); results are identical for any N.
  --out DIR               output directory (default: the setup's results_directory, else ".").
  --name NAME             output file prefix (default: the setup's tool name, else "stance").
  --report-coordinates all|none|a,b,...
                          coordinates to write files for (default: the setup's coordinate_names, else none).
  --bodies a,b,...        bodies to write files for (default: the setup's body_names without
                          center_of_mass, else none); "all" for every body.
  --in-degrees yes|no     rotational coordinate accelerations in deg/s^2 (default: the setup's, else yes).
  --reactions yes|no      write the induced constraint reactions (default: the setup's, else yes).
  --format opensim|stance output files (default: opensim with --setup, else stance). Both: the coordinate,
                          body and center_of_mass files with OpenSim's names and columns. opensim: as
                          OpenSim writes them, for scripts written for its files: body angular
                          accelerations in deg/s^2 with in_degrees, numbers with --output-precision
                          decimal places, and induced_constraint_reactions with OpenSim's columns
                          <c>_<constraint>_<frame>_Fx..Mz, the ground side (+F, moment about the ground
                          origin) and the foot side (-F, moment about the foot's origin), in ground
                          axes; stance's wrench at the CoP is written too, as
                          <name>_stance_contact_wrench_at_cop.sto. stance: body angular accelerations
                          in rad/s^2, numbers that read back exactly, and induced_constraint_reactions
                          holding the wrench on the foot at the CoP, <c>_<contact>_Fx..Mz.
  --output-precision N    decimal places with --format opensim (default: the setup's output_precision, else 8).
  --opensim-degrees-for-translations
                          with in_degrees, multiply translational coordinates' accelerations by 180/pi
                          too, as OpenSim does (default: they stay in m/s^2).
  --write-muscle-forces FILE
                          write each muscle's tendon force (N) at every analysed frame (as OpenSim's
                          Actuation_force storage).
  --write-muscle-lengths FILE
                          write each muscle's path length (m) at every analysed frame (as OpenSim's
                          MuscleAnalysis Length storage).
  --write-moment-arms DIR write <name>_MomentArm_<coordinate>.sto (m) for every coordinate a muscle spans,
                          at every analysed frame (as OpenSim's MuscleAnalysis; couplers followed).
  --write-states FILE     write the q and u the analysis ran on (radians, <coordinate> and <coordinate>_u
                          columns, every kinematics row) as a states storage, readable by --states.
Checks
  --strict                exit with code 1 and the failed check's message (name, worst frame's time,
                          value, tolerance) when a sanity check fails, when 'total' lacks forces that no
                          contributor computes (muscles without --forces), when an ExternalForce is
                          paired with a constraint on another body, when every actuator contributes 0 for
                          want of controls, or when controls are evaluated outside their nodes' time range;
                          no output files are written then.
  --list-models           the contact models, one per line: name, hard|weighted, description.
  --help                  this text.

Sanity checks, one summary line each (name, worst value, tolerance, ok/FAILED): superposition of the
contributions (q̈, mass centre, reactions) and the mass centre computed two ways, to rounding (2.2e-10
times the size of the terms); the gravity contribution in flight equals g, to 2.2e-10 |g|; the physical
check com_vs_measured: in frames with a loaded contact, the RMS of |mass-centre acceleration of 'total'
- ((sum of measured ground reactions)/mass + g)| is at most 6.5 m/s^2 (complete totals of real data
miss by up to 5.2, totals without their muscles by 9 to 14); per contact, the RMS of |F_simulated -
F_measured| of 'total' is at most 0.7 body weights, the simulated vertical reaction has the measured sign
in at least half of the loaded frames, and the measured CoP is within 0.3 m (horizontally) of a body of
its foot. Without --strict a failed check is reported and the run still succeeds. The mass-centre and
reaction files have a 'measured' column beside 'total': what the measured ground reactions imply.

Trial data: --t0/--t1 (or the setup's times) outside the kinematics table, frames outside the ground
reaction data, and NaN or infinite values in the ground reaction columns in use are errors (nothing is
extrapolated or filled); ground reactions at any rate are interpolated at the frame times, and the
summary's "sampling" line states both rates.

Muscle contributors: each muscle of the model applies its tendon force along its own path (path
points, conditional and moving points as OpenSim's), computed from the muscle states of the states
table (Thelen2003Muscle, Millard2012EquilibriumMuscle) whenever it has them, or from --muscle-forces;
as OpenSim, a muscle's own column has u = 0 and 'total' the measured u (they differ only for
rigid-tendon Millard muscles, whose difference is the column rigid_tendon_velocity). Forces and moment
arms of a MuscleAnalysis (--forces with --moment-arms-dir) are still accepted instead. Coordinate couplers of the model are constraint
rows of every contributor, as are its locked coordinates (q̈ = 0; see --free-locked-coordinates) and
its prescribed coordinates (q̈ = p̈(t), whose demand goes to the velocity column). Every other contributor is computed, and the summary lists what was not.
)";

inline const FlagSpec kFlags = {
    {"--setup", "--model", "--controls", "--states", "--coordinates", "--lowpass", "--loads", "--grf", "--contact",
     "--threshold", "--mu", "--radius", "--policy", "--max-passes", "--contributors", "--forces", "--moment-arms-dir", "--t0",
     "--t1", "--step-interval", "--threads", "--out", "--name", "--report-coordinates", "--bodies", "--in-degrees",
     "--reactions", "--muscles", "--q", "--u", "--udot", "--write-inverse-dynamics", "--write-states", "--format",
     "--output-precision", "--muscle-forces", "--muscle-defaults", "--write-muscle-forces", "--write-muscle-lengths",
     "--write-moment-arms"},
    {"--actuators", "--group"},
    {"--all-rows-on", "--strict", "--list-models", "--free-locked-coordinates", "--opensim-degrees-for-translations"}};

/// Joint moments of an inverse dynamics table as generalized-force columns, interpolated linearly.
struct JointMoments {
  io::Table table;
  std::vector<int> coordinate;     ///< per used column
  std::vector<Eigen::Index> column;
  std::vector<std::string> names;
};

inline JointMoments read_joint_moments(const std::string& path, const Model<double>& model) {
  JointMoments j;
  j.table = io::read_storage(path);
  for (int i = 0; i < model.nq(); ++i) {
    const std::string& c = model.coordinate(i).name;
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
                model.name(), "'");
  return j;
}

/// The q and u of `kinematics` as an OpenSim states storage: columns `<coordinate>` (rad or m) and
/// `<coordinate>_u` (rad/s or m/s) in the model's order, inDegrees=no, every row; read back by
/// `trial::kinematics_from_states` exactly (numbers are written to round-trip).
inline io::Table states_table(const Model<double>& model, const trial::TrialKinematics& kinematics) {
  io::Table table;
  table.name = "stance-iaa states";
  for (const Coordinate<double>& c : model.coordinates()) table.labels.push_back(c.name);
  for (const Coordinate<double>& c : model.coordinates()) table.labels.push_back(c.name + "_u");
  table.time = kinematics.time;
  table.values.resize(kinematics.q.rows(), kinematics.q.cols() + kinematics.u.cols());
  table.values << kinematics.q, kinematics.u;
  table.in_degrees = false;
  return table;
}

/// One run of stance-iaa: each step reads what the steps before it set (see `run`).
struct IaaRun {
  const CommandLine& a;
  std::ostream& out;
  std::chrono::steady_clock::time_point clock_start = std::chrono::steady_clock::now();
  std::vector<std::string> not_computed, notes;
  /// Inputs that are probably wrong but were used as given (--strict makes each an error).
  std::vector<std::string> input_warnings;
  /// Forces of the model that act in the measured motion but that no contributor computes: 'total'
  /// lacks them, and so does the active set decided from it (--strict makes this an error).
  std::vector<std::string> missing_from_total;

  std::string missing_from_total_warning() const {
    std::string list;
    for (const std::string& m : missing_from_total) list += (list.empty() ? "" : ", ") + m;
    return "'total' lacks the forces of " + list +
           ": it is not the measured motion's total, and the contact rows decided from it may differ";
  }

  std::optional<io::AnalyzeSetup> setup;
  const io::InducedAccelerationsSettings* iaa_settings = nullptr;
  std::string model_file;
  std::optional<io::OsimModel> osim;
  std::vector<io::ActuatorSpec> specs;
  std::string actuator_source;
  std::size_t muscles = 0;
  std::vector<std::string> other_forces;
  std::string contributors;
  std::optional<io::ControlSet> controls;
  /// How the controls were chosen when the setup's controller is off (summary notes and headers).
  std::vector<std::string> controls_report;
  /// Set when every actuator contributes 0 because the setup's controller is off (--policy paper).
  std::string disabled_controller;
  std::string loads_file;
  std::shared_ptr<const trial::GroundReactions> loads;
  double t0 = 0.0, t1 = 0.0;
  bool tables = false, by_inverse_dynamics = false;
  std::string states_file, coordinates_file;
  trial::TrialKinematics kinematics;
  std::optional<trial::InverseDynamicsResult> id;
  double threshold = 0.0;
  std::vector<contact::Contact<double>> contacts;
  std::optional<trial::ActuatorForces> actuators;
  std::optional<JointMoments> moments;
  std::optional<trial::MuscleForces> muscle_forces;
  std::optional<io::Table> states;              ///< the states table, when the kinematics come from one
  std::optional<io::Table> muscle_force_table;  ///< --muscle-forces
  std::optional<trial::NativeMuscles> native;   ///< the model's muscles, when stance computes them
  std::string moments_source;  ///< where the joint moments came from, for the summary
  trial::TrialOptions options;
  int step = 1;
  bool center_of_mass = true;
  std::vector<std::string> coordinates;  ///< to report
  trial::OutputFormat output_format = trial::OutputFormat::Stance;
  int output_precision = 8;  ///< decimal places of --format opensim
  std::vector<Eigen::Index> rows;
  trial::TrialResult result;
  std::vector<std::string> files;

  IaaRun(const CommandLine& command_line, std::ostream& output) : a(command_line), out(output) {}

  int run() {
    read_setup_and_model();
    read_actuators();
    read_ground_reactions();
    read_time_range();
    read_kinematics();
    make_contacts();
    make_contributors();
    read_options();
    analyze_and_write();
    print_summary();
    return 0;
  }

  /// The AnalyzeTool setup, if any, and the model.
  void read_setup_and_model() {
    if (a.has("--setup")) {
      require_file(a.get("--setup"), "--setup");
      setup = io::read_analyze_setup(a.get("--setup"));
    }
    iaa_settings = setup && setup->induced_accelerations ? &*setup->induced_accelerations : nullptr;
    if (setup && !iaa_settings)
      io::fail_at(io::FileLocation{setup->file, 0, 0}, "the AnalyzeTool has no <InducedAccelerations> analysis");
    if (a.has("--states") && a.has("--coordinates")) throw UsageError("give --states or --coordinates, not both");

    model_file = a.has("--model") ? a.get("--model") : setup ? setup->model_file : "";
    if (model_file.empty()) throw UsageError("no model: give --model or a --setup with <model_file>");
    require_file(model_file, a.has("--model") ? "--model" : "the setup's <model_file>");
    osim = io::read_osim(model_file);
  }

  /// The actuators: the model's own (unless the setup replaces the force set), then the force set
  /// files; the controls.
  void read_actuators() {
    const Model<double>& model = osim->model;
    std::vector<std::string> actuator_files = a.list("--actuators");
    const bool replace = setup && setup->replace_force_set && a.list("--actuators").empty();
    if (setup && a.list("--actuators").empty()) actuator_files = setup->force_set_files;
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
      io::check_against_model(set, model);
      specs.insert(specs.end(), set.actuators.begin(), set.actuators.end());
      for (const io::SkippedForce& s : set.skipped) other_forces.push_back(s.kind + " '" + s.name + "' (" + f + ")");
      actuator_source += ", " + f;
    }

    contributors = parse_choice(a, "--contributors", {"actuators", "joint-moments"}, "actuators");
    std::string controls_file = a.has("--controls") ? a.get("--controls") : setup ? setup->controls_file : "";
    if (controls_file.empty() && setup && contributors == "actuators") controls_of_disabled_controller(controls_file);
    if (!controls_file.empty() && contributors == "actuators") {
      require_file(controls_file, "controls file");
      controls = io::read_controls(controls_file);
    }
  }

  /// A setup whose ControlSetController is off (`enable_controller` false, or 3.x `isDisabled`), with a
  /// controls file. OpenSim 4.x's ControlSetController enables itself when its controls file loads,
  /// whatever the setup says (its 4.x flag is `enabled`; `enable_controller` is the 2.x name, not read),
  /// and the AnalyzeTool enables every controller in each frame: the controls drive the actuators.
  /// `--policy opensim` does the same and notes it; `--policy paper` honours the flag, so every actuator
  /// contributes 0, a warning (and with --strict an error at the controller's line).
  void controls_of_disabled_controller(std::string& controls_file) {
    for (const io::ControllerSpec& c : setup->controllers) {
      if (c.enabled || c.kind != "ControlSetController" || c.controls_file.empty()) continue;
      const std::string where = stance::detail::concat("the setup's ControlSetController '", c.name, "' (", setup->file,
                                                       ":", c.line, ") is disabled (enable_controller false)");
      if (policy() == "opensim") {
        controls_file = c.controls_file;
        controls_report.push_back(where + ": OpenSim 4.x enables a ControlSetController whose controls file loads, so its "
                                  "controls " + c.controls_file + " drive the actuators, as under --policy opensim "
                                  "(--policy paper honours the flag: every actuator contributes 0)");
      } else {
        disabled_controller = where + ", and --policy paper honours that: every actuator contributes 0 and 'total' has none "
                              "of their forces (--policy opensim applies its controls " + c.controls_file +
                              " as OpenSim 4.x does; --controls gives them explicitly)";
        if (a.on("--strict")) io::fail_at(io::FileLocation{setup->file, c.line, 0}, "--strict: ", disabled_controller);
      }
      return;
    }
  }

  /// Controls evaluated outside their nodes' time range at the analysed frames: OpenSim's ControlLinear
  /// extends the line through the two end nodes (`extrapolate`, without `use_steps`) or holds the end
  /// node's value (io/controls.hpp), and so does stance; said in the summary and the headers, and an
  /// error with --strict (naming the controls file and the first such control).
  void report_controls_outside_their_nodes() {
    if (!actuators || !controls || rows.empty()) return;
    const double first = kinematics.time[static_cast<std::size_t>(rows.front())];
    const double last = kinematics.time[static_cast<std::size_t>(rows.back())];
    int extended = 0, held = 0;
    const io::ControlLinear* example = nullptr;
    for (const trial::ResolvedActuator& r : actuators->actuators()) {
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
    if (a.on("--strict")) io::fail_at(io::FileLocation{controls->file, example->line, example->column}, "--strict: ", w.str());
    input_warnings.push_back(w.str());
  }

  /// The measured ground reactions (before the kinematics: the inverse dynamics needs them).
  void read_ground_reactions() {
    const Model<double>& model = osim->model;
    loads_file = a.has("--loads") ? a.get("--loads") : setup ? setup->external_loads_file : "";
    trial::GroundReactionOptions grf_options;
    const std::string grf = parse_choice(a, "--grf", {"linear", "cubic", "opensim"}, "opensim");
    grf_options.interpolation = grf == "linear" ? trial::GrfInterpolation::Linear
                                : grf == "cubic" ? trial::GrfInterpolation::NaturalCubic
                                                 : trial::GrfInterpolation::OpenSim;
    if (!loads_file.empty()) {
      require_file(loads_file, a.has("--loads") ? "--loads" : "the setup's <external_loads_file>");
      loads = trial::read_ground_reactions(loads_file, model, grf_options);
    }
  }

  /// The time range, and whether the joint moments come from inverse dynamics.
  void read_time_range() {
    t0 = parse_number(a, "--t0", setup ? setup->initial_time : -std::numeric_limits<double>::infinity());
    t1 = parse_number(a, "--t1", setup ? setup->final_time : std::numeric_limits<double>::infinity());
    if (iaa_settings && !a.has("--t0")) t0 = std::max(t0, iaa_settings->start_time);
    if (iaa_settings && !a.has("--t1")) t1 = std::min(t1, iaa_settings->end_time);
    if (t0 > t1) throw UsageError(stance::detail::concat("time range: t0 = ", t0, " s is after t1 = ", t1, " s"));
    // Joint moments without --forces come from inverse dynamics, whose q and u the analysis then runs
    // on: the moments and the kinematics are one solution, as in stance-compare.
    tables = a.has("--q") || a.has("--u") || a.has("--udot");
    by_inverse_dynamics = contributors == "joint-moments" && !a.has("--forces");
    if (!by_inverse_dynamics && (tables || a.has("--write-inverse-dynamics")))
      throw UsageError(contributors == "joint-moments"
                           ? "--forces gives the joint moments: --q, --u, --udot and --write-inverse-dynamics are for computing them by "
                             "inverse dynamics, without --forces"
                           : "--q, --u, --udot and --write-inverse-dynamics are for --contributors joint-moments (inverse dynamics)");
  }

  /// q and u: from a states table, differentiated from a coordinates table, or the inverse dynamics'.
  void read_kinematics() {
    const Model<double>& model = osim->model;
    if (a.has("--states")) states_file = a.get("--states");
    else if (a.has("--coordinates")) coordinates_file = a.get("--coordinates");
    else if (setup && !setup->states_file.empty()) states_file = setup->states_file;
    else if (setup) coordinates_file = setup->coordinates_file;
    if (by_inverse_dynamics) {
      // Inverse dynamics needs u̇: a coordinates table (differentiated) or q, u, u̇ tables, never states.
      if (a.has("--states"))
        throw UsageError("--contributors joint-moments without --forces computes the moments by inverse dynamics: give --coordinates or "
                         "--q, --u and --udot, not --states (or give the moments with --forces)");
      if (tables && a.has("--coordinates")) throw UsageError("give either --coordinates or all of --q, --u and --udot, not both");
      states_file.clear();
      if (tables) coordinates_file.clear();
      else if (coordinates_file.empty() && setup) coordinates_file = setup->coordinates_file;  // a setup may name both files
      if (!tables && coordinates_file.empty())
        throw UsageError("--contributors joint-moments without --forces computes the moments by inverse dynamics: give --coordinates "
                         "<IK .mot> or --q, --u and --udot (or give the moments with --forces)");
    } else if (states_file.empty() && coordinates_file.empty()) {
      throw UsageError("no kinematics: give --states or --coordinates (or a setup with <states_file>/<coordinates_file>)");
    }
    if (by_inverse_dynamics) {
      trial::InverseDynamicsOptions id_options;
      id_options.time_begin = t0;
      id_options.time_end = t1;
      id_options.ground_reactions = loads;
      trial::InverseDynamicsFiles id_files;
      if (tables) {
        id_files = inverse_dynamics_files(a);
      } else {
        require_file(coordinates_file, a.has("--coordinates") ? "--coordinates" : "the setup's <coordinates_file>");
        id_files.coordinates = coordinates_file;
        if (setup && setup->lowpass_cutoff_frequency_for_coordinates && *setup->lowpass_cutoff_frequency_for_coordinates > 0.0)
          id_options.lowpass_cutoff_hz = *setup->lowpass_cutoff_frequency_for_coordinates;
        if (a.has("--lowpass")) {
          id_options.lowpass_cutoff_hz = parse_number(a, "--lowpass", -1.0);
          if (!(id_options.lowpass_cutoff_hz > 0.0)) throw UsageError("flag --lowpass: must be > 0 Hz");
        }
      }
      id = trial::inverse_dynamics_of_files(model, id_files, id_options);
      kinematics = trial::kinematics_of(*id, id_files.kinematics_file());
    } else if (!states_file.empty()) {
      require_file(states_file, a.has("--states") ? "--states" : "the setup's <states_file>");
      states = io::read_storage(states_file);
      kinematics = trial::kinematics_from_states(model, *states);
      if (a.has("--lowpass")) throw UsageError("--lowpass applies to --coordinates only (states are used as given)");
      if (setup && !setup->speeds_file.empty())
        input_warnings.push_back("the setup's <speeds_file> " + setup->speeds_file +
                                 " is ignored: the speeds come from the states table (as in OpenSim)");
    } else {
      require_file(coordinates_file, a.has("--coordinates") ? "--coordinates" : "the setup's <coordinates_file>");
      std::optional<double> cutoff;
      if (setup) cutoff = setup->lowpass_cutoff_frequency_for_coordinates;
      if (a.has("--lowpass")) cutoff = parse_number(a, "--lowpass", 0.0);
      if (cutoff && !(*cutoff > 0.0)) cutoff.reset();
      kinematics = trial::kinematics_from_coordinates(model, io::read_storage(coordinates_file), cutoff);
      // OpenSim's AnalyzeTool: a <speeds_file> beside a coordinates file gives u, as it is (not filtered).
      if (setup && !setup->speeds_file.empty()) read_speeds_file(setup->speeds_file);
    }
    if (!a.on("--free-locked-coordinates"))
      for (std::string& w : trial::locked_coordinate_warnings(model, kinematics, t0, t1)) kinematics.warnings.push_back(std::move(w));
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
    kinematics.u = io::coordinates_from_table(osim->model, speeds, io::StateKind::Speed, io::AngleUnits::FromHeader, false,
                                              &kinematics.warnings);
    kinematics.speeds = trial::SpeedSource::StatesTable;
    kinematics.description += "; u replaced by the speeds table " + file + " (the setup's <speeds_file>, as OpenSim)";
  }

  /// One contact per measured load: the setup's ConstraintSet paired by order, or --contact on each
  /// load's body.
  void make_contacts() {
    const std::string kind_flag = parse_choice(a, "--contact", contact_model_names(), "");
    threshold = parse_number(a, "--threshold", iaa_settings ? iaa_settings->force_threshold : 5.0);
    if (threshold < 0.0) throw UsageError("flag --threshold: must be >= 0 N");
    if (loads) {
      const std::size_t ns = loads->size();
      if (iaa_settings && iaa_settings->constraints.size() != ns)
        io::fail_at(io::FileLocation{setup->file, iaa_settings->line, iaa_settings->column}, "the ConstraintSet has ",
                    iaa_settings->constraints.size(), " constraints but the ExternalLoads ", loads_file, " applies ", ns,
                    " forces; OpenSim pairs the i-th force with the i-th constraint");
      for (std::size_t i = 0; i < ns; ++i) {
        const trial::GroundReactionSource& src = loads->sources()[i];
        contact::ActivationParameters p;
        p.force_threshold = threshold;
        std::string kind = kind_flag.empty() ? "rolling" : kind_flag;
        std::string name = src.name, body = src.body_name;
        if (iaa_settings) {
          const io::IaaConstraintSpec& c = iaa_settings->constraints[i];
          name = c.name;
          p.friction_coefficient = c.friction_coefficient;
          p.contact_radius = c.contact_radius;
          if (c.kind == io::IaaConstraintKind::RollingOnSurface) {
            body = c.rolling_body;
            if (kind_flag.empty()) kind = "rolling";
          } else if (c.kind == io::IaaConstraintKind::Point || c.kind == io::IaaConstraintKind::Weld) {
            body = c.body_1 == "ground" ? c.body_2 : c.body_1;
            if (kind_flag.empty()) kind = c.kind == io::IaaConstraintKind::Point ? "point" : "weld";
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
            if (a.on("--strict")) io::fail_at(io::FileLocation{setup->file, c.line, c.column}, what);
            input_warnings.push_back(what);
          }
        }
        p.friction_coefficient = parse_number(a, "--mu", p.friction_coefficient);
        p.contact_radius = parse_number(a, "--radius", p.contact_radius);
        contacts.push_back(make_contact(kind, name, body, p, row_options_for_policy(policy())));
      }
    } else if (iaa_settings && !iaa_settings->constraints.empty()) {
      io::fail_at(io::FileLocation{setup->file, iaa_settings->line, iaa_settings->column},
                  "the ConstraintSet has constraints but the setup names no <external_loads_file> (and no --loads)");
    }
  }

  /// The contributors' generalized forces: actuators with their controls, muscles from files, or
  /// joint moments; and what is not computed.
  void make_contributors() {
    const Model<double>& model = osim->model;
    options.engine.couplers = osim->couplers;
    for (const CoordinateCoupler& c : options.engine.couplers)
      notes.push_back("coupler '" + c.name + "': " + c.dependent + " = f(" + c.independent +
                      ") is a constraint row of every contributor (its force is internal, in no reaction)");
    options.engine.prescribed = osim->prescribed;
    for (const PrescribedCoordinate& p : options.engine.prescribed)
      notes.push_back("coordinate '" + p.coordinate + "' is prescribed by a function of time: a row q̈ = p̈(t) of every "
                      "contributor, its demand in the velocity column");
    options.engine.free_locked_coordinates = a.on("--free-locked-coordinates");
    notes.push_back(locked_coordinates_note(model, options.engine.free_locked_coordinates));
    if (contributors == "actuators") {
      if (a.has("--moment-arms-dir") != a.has("--forces"))
        throw UsageError("muscle contributors need both --forces <muscle forces .sto> and --moment-arms-dir <dir>");
      if ((a.has("--muscles") || !a.list("--group").empty()) && !a.has("--forces"))
        throw UsageError("--muscles and --group need --forces and --moment-arms-dir");
      if (a.has("--forces")) {
        require_file(a.get("--forces"), "--forces");
        trial::MuscleSelection selection;
        if (a.has("--muscles")) selection.muscles = split_list(a.get("--muscles"));
        for (const std::string& g : a.list("--group")) {
          auto [name, members] = parse_named_list("--group", g);
          selection.groups.push_back(trial::MuscleGroup{std::move(name), std::move(members)});
        }
        muscle_forces.emplace(model, a.get("--forces"), a.get("--moment-arms-dir"), selection);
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
      actuators.emplace(model, specs, actuator_source, controls ? &*controls : nullptr);
      if (!actuators->missing_controls().empty() && controls) {
        std::string list;
        for (const std::string& m : actuators->missing_controls()) list += (list.empty() ? "" : ", ") + m;
        notes.push_back("no control in " + controls->file + " for: " + list + " (force 0, as OpenSim)");
      }
      if (!controls && actuators->size() > 0) {
        const std::string what = !disabled_controller.empty()
                                     ? disabled_controller
                                     : std::to_string(actuators->size()) + " actuators and no controls file (--controls or the "
                                       "setup's ControlSetController): every actuator contributes 0 and 'total' has none of "
                                       "their forces";
        if (a.on("--strict") && disabled_controller.empty()) throw std::runtime_error("--strict: " + what);
        input_warnings.push_back(what);
      }
    } else {
      if (a.has("--moment-arms-dir") || a.has("--muscles") || !a.list("--group").empty())
        throw UsageError("--moment-arms-dir, --muscles and --group are for muscle contributors, not --contributors joint-moments");
      if (a.has("--muscle-forces") || a.has("--muscle-defaults"))
        throw UsageError("--muscle-forces and --muscle-defaults are for muscle contributors, not --contributors joint-moments");
      if (a.has("--write-muscle-lengths") || a.has("--write-moment-arms")) native.emplace(*osim);
    }
    if (a.has("--write-muscle-forces") && !(native && native->source() != trial::TensionSource::None))
      throw UsageError("--write-muscle-forces needs the muscle tensions: muscle states in the states table, --muscle-forces, "
                       "or --muscle-defaults opensim");
    if ((a.has("--write-muscle-lengths") || a.has("--write-moment-arms")) && !native)
      throw UsageError("--write-muscle-lengths and --write-moment-arms need the model's muscles, and model '" + model.name() +
                       "' has none stance computes" + (muscle_forces ? " here (--forces with --moment-arms-dir gives them)" : ""));
    if (id) {
      // Column i is coordinate i, labelled as OpenSim's ID storage (the columns --forces reads back).
      options.extra.names = id->labels;
      const Eigen::MatrixXd* tau = &id->generalized_forces;
      options.extra.forces = [tau](double, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
        for (Eigen::Index i = 0; i < tau->cols(); ++i) F(i, i) = (*tau)(row, i);
      };
      moments_source = "inverse dynamics of " + kinematics.file + ", " +
                       (id->kinematics_source == trial::KinematicsSource::Tables ? std::string("q, u, u̇ tables as given")
                        : id->lowpass_cutoff_hz > 0.0 ? stance::detail::concat("low-pass ", id->lowpass_cutoff_hz, " Hz")
                                                      : std::string("no low-pass filter")) +
                       (loads ? ", under the ground reactions above (" : ", with no external loads (") + std::to_string(id->labels.size()) +
                       " generalized forces); the analysis runs on its q, u and frames";
    } else if (contributors == "joint-moments") {
      require_file(a.get("--forces"), "--forces");
      moments = read_joint_moments(a.get("--forces"), model);
      options.extra.names = moments->names;
      const JointMoments* jm = &*moments;
      options.extra.forces = [jm](double t, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) {
        const auto at = io::interpolation_at(jm->table, t, "joint-moments");
        for (std::size_t k = 0; k < jm->names.size(); ++k)
          F(jm->coordinate[k], static_cast<Eigen::Index>(k)) = io::interpolate(jm->table, at, jm->column[k]);
      };
      moments_source = a.get("--forces") + ", interpolated linearly at the frame times";
    }
    if (muscles > 0 && contributors == "joint-moments")
      notes.push_back(std::to_string(muscles) + " muscles of the model are no contributors of their own: the joint moments carry their net effect");
    else if (muscles > 0 && !muscle_forces && !(native && native->source() != trial::TensionSource::None)) {
      not_computed.push_back(std::to_string(muscles) +
                             " muscle contributors: muscle forces come from the muscle states (activation, fiber length), "
                             "and the kinematics have none (" + (states ? "the states table has no muscle state columns" : std::string("no states table")) +
                             "); give a states table with them (CMC's _states.sto), the forces with --muscle-forces, or "
                             "OpenSim's default states with --muscle-defaults opensim. Their forces are also absent from 'total'");
      missing_from_total.push_back(std::to_string(muscles) + " muscles");
    }
    for (const std::string& f : other_forces) {
      not_computed.push_back("force " + f + ": not an actuator stance models; not counted in any contributor");
      // Joint moments from inverse dynamics carry every force of the measured motion.
      if (contributors == "actuators") missing_from_total.push_back("force " + f);
    }
    if (actuators)
      for (const std::string& d : actuators->disabled()) not_computed.push_back("actuator '" + d + "': disabled in its file");
  }

  /// The model's muscles as stance computes them, their tensions from --muscle-forces, from 1 N
  /// (compute_potentials_only), or from the muscle states of the states table (with OpenSim's default
  /// for a missing state column under --muscle-defaults opensim); none when the kinematics have no
  /// muscle states (the caller reports them as not computed).
  void make_native_muscles() {
    const Model<double>& model = osim->model;
    const bool opensim_defaults = !parse_choice(a, "--muscle-defaults", {"opensim"}, "").empty();
    if (osim->muscles.empty()) {
      if (a.has("--muscle-forces") || opensim_defaults)
        throw UsageError("--muscle-forces and --muscle-defaults: model '" + model.name() + "' has no muscles");
      return;
    }
    native.emplace(*osim);
    if (a.has("--muscle-forces")) {
      if (opensim_defaults) throw UsageError("--muscle-defaults is for muscle states; --muscle-forces gives the forces themselves");
      require_file(a.get("--muscle-forces"), "--muscle-forces");
      muscle_force_table = io::read_storage(a.get("--muscle-forces"));
      native->use_force_table(*muscle_force_table);
    } else if (iaa_settings && iaa_settings->compute_potentials_only) {
      native->use_unit_tension();
    } else if (states && (opensim_defaults || native->has_muscle_states(*states))) {
      native->use_states(*states, opensim_defaults ? trial::MuscleDefaults::OpenSim : trial::MuscleDefaults::Refuse);
      if (!native->warnings().empty())
        notes.push_back(std::to_string(native->warnings().size()) + " muscle state(s) missing from " + states->file +
                        " take OpenSim's default value (--muscle-defaults opensim), e.g. " + native->warnings().front());
    } else if (opensim_defaults) {
      throw UsageError("--muscle-defaults opensim fills in the muscle states of a states table (--states or the setup's "
                       "<states_file>); these kinematics come from " + kinematics.file);
    }
    for (const std::string& u : native->unsupported()) {
      not_computed.push_back("muscle " + u + ": stance has no model of its force (Thelen2003Muscle and "
                             "Millard2012EquilibriumMuscle are modelled); not counted in any contributor");
      missing_from_total.push_back("muscle " + u);
    }
    if (native->source() == trial::TensionSource::None) return;
    options.extra = native->extra(kinematics);
    notes.push_back(std::to_string(native->size()) + " muscle contributors computed natively (paths and force models of " +
                    model_file + "): " + native->description());
    if (native->has_velocity_column())
      notes.push_back(std::string("column ") + trial::kRigidTendonVelocityColumn +
                      ": the fiber-velocity part of the rigid-tendon muscles' forces, which OpenSim puts in 'total' only");
    muscles = 0;  // counted: every muscle of the model is a contributor or listed as not computed
  }

  /// `--policy`: paper or opensim (default opensim with a setup). It sets the activation rules (unless
  /// all rows are on) and the contacts' angular rows (row_options_for_policy).
  std::string policy() const { return parse_choice(a, "--policy", {"paper", "opensim"}, setup ? "opensim" : "paper"); }

  /// Activation policy, threads, frames, and the bodies and coordinates to report.
  void read_options() {
    const Model<double>& model = osim->model;
    options.engine.contacts.policy = a.on("--all-rows-on") ? contact::ActivationPolicy::AllRowsOn
                                     : policy() == "opensim" ? contact::ActivationPolicy::OpenSim
                                                             : contact::ActivationPolicy::Paper;
    if (iaa_settings && iaa_settings->compute_potentials_only && !a.on("--all-rows-on") && !a.has("--policy")) {
      options.engine.contacts.policy = contact::ActivationPolicy::AllRowsOn;
      notes.push_back(std::string("compute_potentials_only: every contact row is on while loaded (as OpenSim)") +
                      (native ? "; each muscle applies 1 N (its potential), the other actuators their controls" : ""));
    }
    output_format = parse_choice(a, "--format", {"opensim", "stance"}, setup ? "opensim" : "stance") == "opensim"
                        ? trial::OutputFormat::OpenSim
                        : trial::OutputFormat::Stance;
    if (a.has("--output-precision")) {
      if (output_format != trial::OutputFormat::OpenSim)
        throw UsageError(
            "--output-precision applies to --format opensim (stance's format writes numbers that read back exactly)");
      const std::string& v = a.get("--output-precision");
      const double p = number_of("--output-precision", v);
      if (p != std::floor(p) || p < 0 || p > 30)
        throw UsageError("flag --output-precision: '" + v + "' is not a whole number from 0 to 30");
      output_precision = static_cast<int>(p);
    } else if (setup) {
      output_precision = setup->output_precision;
    }
    options.engine.contacts.max_passes = parse_positive_int(a, "--max-passes", 1);
    options.threads = parse_positive_int(a, "--threads", 1);
    options.progress = terminal_progress("stance-iaa");
    step = parse_positive_int(a, "--step-interval", iaa_settings ? iaa_settings->step_interval : 1);

    std::vector<std::string> body_names;
    if (a.has("--bodies")) {
      body_names = split_list(a.get("--bodies"));
    } else if (iaa_settings) {
      body_names = iaa_settings->body_names;
    }
    std::vector<std::string> out_bodies;
    for (const std::string& b : body_names) {
      if (iequal(b, "all")) {
        for (int i = 1; i < model.num_bodies(); ++i) out_bodies.push_back(model.body(i).name);
      } else if (b != "center_of_mass") {
        if (std::none_of(model.bodies().begin(), model.bodies().end(), [&](const Body<double>& x) { return x.name == b; }))
          throw UsageError("body '" + b + "' (to report) is not a body of model '" + model.name() + "'");
        out_bodies.push_back(b);
      }
    }
    options.engine.bodies = out_bodies;

    std::vector<std::string> coordinate_names;
    if (a.has("--report-coordinates")) {
      const std::string& v = a.get("--report-coordinates");
      coordinate_names = iequal(v, "none") ? std::vector<std::string>{} : split_list(v);
    } else if (iaa_settings) {
      coordinate_names = iaa_settings->coordinate_names;
    }
    for (const std::string& c : coordinate_names) {
      if (iequal(c, "all")) {
        coordinates.clear();
        for (const Coordinate<double>& x : model.coordinates()) coordinates.push_back(x.name);
        break;
      }
      if (std::none_of(model.coordinates().begin(), model.coordinates().end(), [&](const Coordinate<double>& x) { return x.name == c; }))
        throw UsageError("coordinate '" + c + "' (to report) is not a coordinate of model '" + model.name() + "'");
      coordinates.push_back(c);
    }

    if (id) {
      // The inverse dynamics already chose the frames in [t0, t1], as OpenSim's tool (and stance-compare) does.
      rows = trial::every_nth_frame(id->num_frames(), step);
    } else {
      trial::require_time_range(kinematics.time, t0, t1, kinematics.file);
      rows = trial::select_frames(kinematics.time, t0, t1, step);
    }
    report_controls_outside_their_nodes();
  }

  /// The analysis of every frame, and its output files.
  void analyze_and_write() {
    const Model<double>& model = osim->model;
    result =
        trial::analyze_trial(model, kinematics, rows, contacts, loads.get(), actuators ? &*actuators : nullptr, options);
    if (a.on("--strict") && !result.checks.passed()) {
      for (const trial::TrialCheck& c : result.checks.checks) out << trial::format_check(c) << "\n";
      // The summary is not printed: the input's warnings may be why the check failed.
      for (const std::string& w : kinematics.warnings) out << "warning: " << w << "\n";
      for (const std::string& w : input_warnings) out << "warning: " << w << "\n";
      if (!missing_from_total.empty()) out << "warning: " << missing_from_total_warning() << "\n";
      trial::require_checks(result.checks);
    }
    if (a.on("--strict") && !missing_from_total.empty())
      throw std::runtime_error("--strict: " + missing_from_total_warning() +
                               " (give the missing forces as contributors, e.g. muscles with --forces and --moment-arms-dir)");

    trial::OutputOptions output;
    output.directory = a.has("--out") ? a.get("--out") : setup ? setup->results_directory : ".";
    output.name = a.has("--name") ? a.get("--name") : setup && !setup->name.empty() ? setup->name : "stance";
    output.coordinates = coordinates;
    output.in_degrees = parse_choice(a, "--in-degrees", {"yes", "no"}, iaa_settings ? (iaa_settings->in_degrees ? "yes" : "no") : "yes") == "yes";
    output.center_of_mass = center_of_mass;
    output.constraint_reactions =
        !contacts.empty() && parse_choice(a, "--reactions", {"yes", "no"}, iaa_settings ? (iaa_settings->report_constraint_reactions ? "yes" : "no") : "yes") == "yes";
    output.format = output_format;
    output.output_precision = output_precision;
    output.opensim_degrees_for_translations = a.on("--opensim-degrees-for-translations");
    // OpenSim orders a constraint's two sides by its bodies: a Point or Weld whose body_1 is the foot
    // puts the foot side first (a rolling constraint's surface, ground, comes first).
    if (iaa_settings && iaa_settings->constraints.size() == contacts.size())
      for (const io::IaaConstraintSpec& c : iaa_settings->constraints)
        output.foot_side_first.push_back((c.kind == io::IaaConstraintKind::Point || c.kind == io::IaaConstraintKind::Weld) &&
                                         c.body_1 != "ground");
    // Header notes are free text: a '=' (possible in a path) would read as a header key.
    const auto note = [](std::string text) {
      std::replace(text.begin(), text.end(), '=', ':');
      return text;
    };
    output.notes.push_back(note("kinematics: " + kinematics.description));
    output.notes.push_back(note(std::string("ground reactions: ") + result.ground_reactions));
    output.notes.push_back(note("sampling: " + result.sampling));
    for (const trial::TrialCheck& c : result.checks.checks) output.notes.push_back(note(trial::format_check(c)));
    for (const std::string& n : controls_report) output.notes.push_back(note("controls: " + n));
    for (const std::string& w : input_warnings) output.notes.push_back(note("warning: " + w));
    if (!missing_from_total.empty()) output.notes.push_back(note("warning: " + missing_from_total_warning()));
    const std::string precision = output.format == trial::OutputFormat::OpenSim
                                      ? " (" + std::to_string(output.output_precision) + " decimal places)"
                                      : std::string(" (numbers read back exactly)");
    notes.push_back(std::string("output format: ") + trial::to_string(output.format) + precision +
                    (output.opensim_degrees_for_translations ? "; translations in m/s^2 times 180/pi with in_degrees, as OpenSim"
                                                             : ""));
    files = trial::write_iaa_outputs(result, model, output);
    if (id && a.has("--write-inverse-dynamics")) {
      io::write_storage(a.get("--write-inverse-dynamics"), id->to_table());
      files.push_back(a.get("--write-inverse-dynamics"));
    }
    write_muscle_tables(output.name);
    if (a.has("--write-states")) {
      io::write_storage(a.get("--write-states"), states_table(model, kinematics));
      files.push_back(a.get("--write-states"));
    }
  }

  /// --write-muscle-forces, --write-muscle-lengths and --write-moment-arms at the analysed frames.
  /// `name`: the output files' prefix (--name, the setup's, else "stance").
  void write_muscle_tables(const std::string& name) {
    const bool forces = a.has("--write-muscle-forces"), lengths = a.has("--write-muscle-lengths"),
               arms = a.has("--write-moment-arms");
    if (!forces && !lengths && !arms) return;
    const Model<double>& model = osim->model;
    std::vector<std::string> all;
    if (arms)
      for (const Coordinate<double>& c : model.coordinates()) all.push_back(c.name);
    const trial::MuscleTables t = trial::muscle_tables(*native, kinematics, rows, all);
    if (forces) {
      io::write_storage(a.get("--write-muscle-forces"), t.forces);
      files.push_back(a.get("--write-muscle-forces"));
    }
    if (lengths) {
      io::write_storage(a.get("--write-muscle-lengths"), t.lengths);
      files.push_back(a.get("--write-muscle-lengths"));
    }
    if (arms) {
      const std::filesystem::path dir = a.get("--write-moment-arms");
      std::error_code ec;
      std::filesystem::create_directories(dir, ec);
      if (ec) io::fail_at(io::FileLocation{dir.string(), 0, 0}, "cannot create the moment-arm directory: ", ec.message());
      for (const auto& [coordinate, table] : t.moment_arms) {
        // A coordinate no muscle spans (the root's: a muscle's forces on the whole body are internal)
        // has moment arms of round-off size only, far below any anatomical one (1e-9 m).
        if (table.values.size() == 0 || table.values.cwiseAbs().maxCoeff() < 1e-9) continue;
        const std::string file = (dir / (name + "_MomentArm_" + coordinate + ".sto")).string();
        io::write_storage(file, table);
        files.push_back(file);
      }
    }
  }

  /// The summary on stdout.
  void print_summary() {
    const Model<double>& model = osim->model;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    out << std::setprecision(6);
    out << "stance-iaa: model '" << model.name() << "' (" << model.nq() << " coordinates, " << model.num_bodies() - 1 << " bodies)\n";
    out << "frames: " << result.frames.size() << " (" << result.frames.front().time << " to " << result.frames.back().time
        << " s, step interval " << step << ")\n";
    out << "kinematics: " << kinematics.description << "\n";
    out << "speeds: "
        << (id ? (id->kinematics_source == trial::KinematicsSource::Tables ? "from the --u table, as the inverse dynamics"
                                                                         : "quintic interpolating spline derivative, as the inverse dynamics")
            : result.speeds == trial::SpeedSource::StatesTable ? "from the states table"
                                                             : "natural cubic spline derivative")
        << "\n";
    out << "ground reactions: " << result.ground_reactions << (loads ? " of " + loads->data_file() : std::string()) << "\n";
    out << "sampling: " << result.sampling << "\n";
    const char* policy_name = options.engine.contacts.policy == contact::ActivationPolicy::OpenSim ? "opensim"
                              : options.engine.contacts.policy == contact::ActivationPolicy::AllRowsOn ? "all rows on" : "paper";
    out << "activation policy: " << policy_name << ", threshold " << threshold << " N\n";
    out << "angular contact rows: "
        << (row_options_for_policy(policy()).simbody_orientation_rows ? "Simbody's Weld orientation equations (opensim)"
                                                                      : "frozen-axis rows (paper)")
        << "\n";
    out << "contributors: " << result.contributors.size() << " (total, " << result.contributors.size() - 3 << " "
        << (contributors == "actuators" ? "actuators" : "joint moments") << ", gravity, velocity)\n";
    if (!moments_source.empty()) out << "joint moments: " << moments_source << "\n";
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      const trial::ContactTiming t = trial::contact_timing(result, c);
      out << "contact '" << contacts[c].name << "' on " << contacts[c].body << ": loaded in " << t.loaded_frames << " of "
          << result.frames.size() << " frames";
      for (const auto& [b, e] : t.intervals) out << " [" << b << ", " << e << "] s";
      out << "\n";
    }
    out << std::setprecision(3) << std::scientific;
    out << "max superposition residual: q̈ " << result.max_superposition_qdd << ", mass centre " << result.max_superposition_com
        << " m/s^2, reactions " << result.max_superposition_reaction << " N or N m\n";
    if (result.two_way_applicable)
      out << "max mass-centre two-way residual: " << result.max_com_two_way << " m/s^2\n";
    else
      out << "mass-centre two-way check: not applicable (the model's root does not translate freely)\n";
    out << std::defaultfloat << std::setprecision(4);
    for (const trial::TrialCheck& c : result.checks.checks) out << trial::format_check(c) << "\n";
    if (!result.checks.passed()) out << "checks: FAILED (--strict makes this an error)\n";
    out << "time: " << seconds << " s (" << result.seconds << " s in " << result.threads << " thread(s) for the frames)\n";
    for (const std::string& n : notes) out << "note: " << n << "\n";
    for (const std::string& n : controls_report) out << "note: " << n << "\n";
    for (const std::string& n : kinematics.warnings) out << "warning: " << n << "\n";
    for (const std::string& n : input_warnings) out << "warning: " << n << "\n";
    if (!missing_from_total.empty()) out << "warning: " << missing_from_total_warning() << "\n";
    for (const std::string& n : not_computed) out << "not computed: " << n << "\n";
    for (const std::string& f : files) out << "wrote " << f << "\n";
  }
};

}  // namespace

int stance_iaa(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  return run_command("stance-iaa", err, [&]() -> int {
    const CommandLine a = CommandLine::parse(args, kFlags);
    if (const std::optional<int> answered = answer_help(a, args.empty(), kUsage, "|", out)) return *answered;
    return IaaRun(a, out).run();
  });
}

}  // namespace stance::tool

