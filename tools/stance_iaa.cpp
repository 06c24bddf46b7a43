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
#include <stance/trial/trial.hpp>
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
  --muscles a,b,...       muscle columns (default: every muscle, of the model or of the moment-arm files).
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

/// The trial's inputs from the command line: each flag is the TrialInputs field of its name.
inline trial::TrialInputs trial_inputs(const CommandLine& a) {
  trial::TrialInputs in;
  const auto text = [&a](const char* flag) { return a.has(flag) ? a.get(flag) : std::string(); };
  const auto number = [&a](const char* flag) -> std::optional<double> {
    if (!a.has(flag)) return std::nullopt;
    return parse_number(a, flag, 0.0);
  };
  in.setup = text("--setup");
  in.model = text("--model");
  in.states = text("--states");
  in.coordinates = text("--coordinates");
  in.q = text("--q");
  in.u = text("--u");
  in.udot = text("--udot");
  in.loads = text("--loads");
  in.actuators = a.list("--actuators");
  in.controls = text("--controls");
  in.contributors = parse_choice(a, "--contributors", {"actuators", "joint-moments"}, "actuators") == "actuators"
                        ? trial::Contributors::Actuators
                        : trial::Contributors::JointMoments;
  in.forces = text("--forces");
  in.moment_arms_dir = text("--moment-arms-dir");
  if (a.has("--muscles")) in.muscles = split_list(a.get("--muscles"));
  for (const std::string& g : a.list("--group")) {
    auto [name, members] = parse_named_list("--group", g);
    in.groups.push_back(trial::MuscleGroup{std::move(name), std::move(members)});
  }
  in.muscle_forces = text("--muscle-forces");
  in.muscle_defaults_opensim = !parse_choice(a, "--muscle-defaults", {"opensim"}, "").empty();
  in.write_muscle_forces = a.has("--write-muscle-forces");
  in.write_muscle_lengths = a.has("--write-muscle-lengths");
  in.write_moment_arms = a.has("--write-moment-arms");
  in.write_inverse_dynamics = a.has("--write-inverse-dynamics");
  in.t0 = number("--t0");
  in.t1 = number("--t1");
  const std::string grf = parse_choice(a, "--grf", {"linear", "cubic", "opensim"}, "opensim");
  in.grf = grf == "linear"  ? trial::GrfInterpolation::Linear
           : grf == "cubic" ? trial::GrfInterpolation::NaturalCubic
                            : trial::GrfInterpolation::OpenSim;
  in.lowpass = number("--lowpass");
  in.contact = parse_choice(a, "--contact", contact_model_names(), "");
  in.threshold = number("--threshold");
  in.mu = number("--mu");
  in.radius = number("--radius");
  if (a.has("--policy"))
    in.policy = parse_choice(a, "--policy", {"paper", "opensim"}, "") == "opensim" ? trial::Policy::OpenSim : trial::Policy::Paper;
  in.all_rows_on = a.on("--all-rows-on");
  in.free_locked_coordinates = a.on("--free-locked-coordinates");
  in.strict = a.on("--strict");
  in.max_passes = parse_positive_int(a, "--max-passes", 1);
  in.threads = parse_positive_int(a, "--threads", 1);
  if (a.has("--step-interval")) in.step_interval = parse_positive_int(a, "--step-interval", 1);
  if (a.has("--bodies")) in.bodies = split_list(a.get("--bodies"));
  if (a.has("--report-coordinates")) {
    const std::string& v = a.get("--report-coordinates");
    in.report_coordinates = iequal(v, "none") ? std::vector<std::string>{} : split_list(v);
  }
  return in;
}

/// One run of stance-iaa: the trial (trial/trial.hpp), its analysis and output files, the summary.
struct IaaRun {
  const CommandLine& a;
  std::ostream& out;
  std::chrono::steady_clock::time_point clock_start = std::chrono::steady_clock::now();
  std::optional<trial::Trial> trial;
  std::vector<std::string> notes;
  trial::OutputFormat output_format = trial::OutputFormat::Stance;
  int output_precision = 8;  ///< decimal places of --format opensim
  trial::TrialResult result;
  std::vector<std::string> files;

  IaaRun(const CommandLine& command_line, std::ostream& output) : a(command_line), out(output) {}

  int run() {
    trial.emplace(trial_inputs(a));  // a TrialInputError is a bad command line (run_command)
    notes = trial->notes;
    read_output_options();
    analyze_and_write();
    print_summary();
    return 0;
  }

  /// --format and --output-precision (their defaults: the setup's).
  void read_output_options() {
    const bool setup = trial->setup.has_value();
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
      output_precision = trial->setup->output_precision;
    }
  }

  /// The analysis of every frame, and its output files.
  void analyze_and_write() {
    const trial::Trial& t = *trial;
    const Model<double>& model = t.model();
    trial::TrialOptions with_progress = t.options;
    with_progress.progress = terminal_progress("stance-iaa");
    result = t.analyze(with_progress);
    if (a.on("--strict") && !result.checks.passed()) {
      for (const trial::TrialCheck& c : result.checks.checks) out << trial::format_check(c) << "\n";
      // The summary is not printed: the input's warnings may be why the check failed.
      for (const std::string& w : t.kinematics.warnings) out << "warning: " << w << "\n";
      for (const std::string& w : t.input_warnings) out << "warning: " << w << "\n";
      if (!t.missing_from_total.empty()) out << "warning: " << t.missing_from_total_warning() << "\n";
    }
    t.require_strict(result);

    trial::OutputOptions output = t.output_options(result);
    const io::InducedAccelerationsSettings* iaa = t.iaa_settings();
    if (a.has("--out")) output.directory = a.get("--out");
    if (a.has("--name")) output.name = a.get("--name");
    output.in_degrees = parse_choice(a, "--in-degrees", {"yes", "no"}, output.in_degrees ? "yes" : "no") == "yes";
    output.constraint_reactions =
        !t.contacts.empty() &&
        parse_choice(a, "--reactions", {"yes", "no"}, iaa ? (iaa->report_constraint_reactions ? "yes" : "no") : "yes") == "yes";
    output.format = output_format;
    output.output_precision = output_precision;
    output.opensim_degrees_for_translations = a.on("--opensim-degrees-for-translations");
    const std::string precision = output.format == trial::OutputFormat::OpenSim
                                      ? " (" + std::to_string(output.output_precision) + " decimal places)"
                                      : std::string(" (numbers read back exactly)");
    notes.push_back(std::string("output format: ") + trial::to_string(output.format) + precision +
                    (output.opensim_degrees_for_translations ? "; translations in m/s^2 times 180/pi with in_degrees, as OpenSim"
                                                             : ""));
    files = trial::write_iaa_outputs(result, model, output);
    if (t.id && a.has("--write-inverse-dynamics")) {
      io::write_storage(a.get("--write-inverse-dynamics"), t.id->to_table());
      files.push_back(a.get("--write-inverse-dynamics"));
    }
    write_muscle_tables(output.name);
    if (a.has("--write-states")) {
      io::write_storage(a.get("--write-states"), states_table(model, t.kinematics));
      files.push_back(a.get("--write-states"));
    }
  }

  /// --write-muscle-forces, --write-muscle-lengths and --write-moment-arms at the analysed frames.
  /// `name`: the output files' prefix (--name, the setup's, else "stance").
  void write_muscle_tables(const std::string& name) {
    const bool forces = a.has("--write-muscle-forces"), lengths = a.has("--write-muscle-lengths"),
               arms = a.has("--write-moment-arms");
    if (!forces && !lengths && !arms) return;
    const trial::Trial& t = *trial;
    const Model<double>& model = t.model();
    std::vector<std::string> all;
    if (arms)
      for (const Coordinate<double>& c : model.coordinates()) all.push_back(c.name);
    const trial::MuscleTables tables = trial::muscle_tables(*t.native, t.kinematics, t.rows, all);
    if (forces) {
      io::write_storage(a.get("--write-muscle-forces"), tables.forces);
      files.push_back(a.get("--write-muscle-forces"));
    }
    if (lengths) {
      io::write_storage(a.get("--write-muscle-lengths"), tables.lengths);
      files.push_back(a.get("--write-muscle-lengths"));
    }
    if (arms) {
      const std::filesystem::path dir = a.get("--write-moment-arms");
      std::error_code ec;
      std::filesystem::create_directories(dir, ec);
      if (ec) io::fail_at(io::FileLocation{dir.string(), 0, 0}, "cannot create the moment-arm directory: ", ec.message());
      for (const auto& [coordinate, table] : tables.moment_arms) {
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
    const trial::Trial& t = *trial;
    const Model<double>& model = t.model();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    out << std::setprecision(6);
    out << "stance-iaa: model '" << model.name() << "' (" << model.nq() << " coordinates, " << model.num_bodies() - 1 << " bodies)\n";
    out << "frames: " << result.frames.size() << " (" << result.frames.front().time << " to " << result.frames.back().time
        << " s, step interval " << t.step << ")\n";
    out << "kinematics: " << t.kinematics.description << "\n";
    out << "speeds: "
        << (t.id ? (t.id->kinematics_source == trial::KinematicsSource::Tables ? "from the --u table, as the inverse dynamics"
                                                                         : "quintic interpolating spline derivative, as the inverse dynamics")
            : result.speeds == trial::SpeedSource::StatesTable ? "from the states table"
                                                             : "natural cubic spline derivative")
        << "\n";
    out << "ground reactions: " << result.ground_reactions << (t.loads ? " of " + t.loads->data_file() : std::string()) << "\n";
    out << "sampling: " << result.sampling << "\n";
    const char* policy_name = t.options.engine.contacts.policy == contact::ActivationPolicy::OpenSim ? "opensim"
                              : t.options.engine.contacts.policy == contact::ActivationPolicy::AllRowsOn ? "all rows on" : "paper";
    out << "activation policy: " << policy_name << ", threshold " << t.threshold << " N\n";
    out << "angular contact rows: "
        << (t.row_options().simbody_orientation_rows ? "Simbody's Weld orientation equations (opensim)"
                                                                      : "frozen-axis rows (paper)")
        << "\n";
    out << "contributors: " << result.contributors.size() << " (total, " << result.contributors.size() - 3 << " "
        << (t.inputs().contributors == trial::Contributors::Actuators ? "actuators" : "joint moments") << ", gravity, velocity)\n";
    if (!t.moments_source.empty()) out << "joint moments: " << t.moments_source << "\n";
    for (std::size_t c = 0; c < t.contacts.size(); ++c) {
      const trial::ContactTiming timing = trial::contact_timing(result, c);
      out << "contact '" << t.contacts[c].name << "' on " << t.contacts[c].body << ": loaded in " << timing.loaded_frames << " of "
          << result.frames.size() << " frames";
      for (const auto& [b, e] : timing.intervals) out << " [" << b << ", " << e << "] s";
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
    for (const std::string& n : t.controls_report) out << "note: " << n << "\n";
    for (const std::string& n : t.kinematics.warnings) out << "warning: " << n << "\n";
    for (const std::string& n : t.input_warnings) out << "warning: " << n << "\n";
    if (!t.missing_from_total.empty()) out << "warning: " << t.missing_from_total_warning() << "\n";
    for (const std::string& n : t.not_computed) out << "not computed: " << n << "\n";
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

