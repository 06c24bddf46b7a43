// stance-compare: the papers' contact-model comparison on one trial (Hamner et al. 2013 Tables 1–2 and Figs.
// 4–5, Dorn et al. 2012 Fig. 6). Inverse dynamics under the measured ground reaction gives the joint moments;
// then, for every contact model, the induced acceleration analysis replaces the measured reaction by the
// model's rows at the measured CoP, and the tables compare the simulated total reaction with the measured one
// and list what the ankle and knee moments (and chosen muscles) contribute to the mass-centre acceleration in
// stance. Tables go to stdout, the per-frame series to CSV files.
//
// Exit codes: 0 success; 1 a file or the analysis failed (the message names the file, line and
// column where one exists); 2 a bad command line.

#include <stance/algorithm/center_of_mass.hpp>
#include <stance/algorithm/kinematics.hpp>
#include <stance/algorithm/momentum.hpp>
#include <stance/trial/compare.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/setup.hpp>
#include <stance/trial/trial.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include "command_line.hpp"
#include "programs.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace stance::tool {
namespace {

inline const char* kCompareUsage = R"(stance-compare: contact models compared on one trial (stance)

Usage:
  stance-compare --model <.osim> --loads <ExternalLoads XML>
                 (--coordinates <IK .mot> [--lowpass HZ] | --q <.sto> --u <.sto> --udot <.sto>) [options]

Inputs
  --model FILE          OpenSim model (.osim, any version stance reads).
  --loads FILE          ExternalLoads XML: the measured ground reaction of each foot (force, CoP, free
                        moment). The i-th ExternalForce is the measured load of the i-th contact.
  --coordinates FILE    coordinates (IK .mot): q, u, u̇ as OpenSim's InverseDynamicsTool gets them
                        (optional low-pass, quintic interpolating splines).
  --lowpass HZ          low-pass cut-off for --coordinates (OpenSim's Butterworth filter); default none.
  --q/--u/--udot FILE   q, u, u̇ tables at the same times (CMC's Kinematics_q/_u/_dudt): used as given.
  --in-degrees yes|no   rotational columns of the kinematics are in degrees (yes) or radians (no),
                        whatever their header says (for files with a wrong inDegrees; default: header).
  --muscle-forces FILE  muscle forces by muscle name (a Static Optimization _force.sto, a CMC
                        _Actuation_force.sto or a MuscleAnalysis _TendonForce.sto): each applied
                        along the model's own path (every coordinate it spans, wrapping included).
  --moment-arms-dir DIR with --muscle-forces: MuscleAnalysis *_MomentArm_<coordinate>.sto files instead
                        of the model's paths (muscle columns R·f on those coordinates only).
  --group NAME=m1,m2    a muscle contributor summing these muscles (repeatable; needs --muscle-forces).

Analysis
  --name NAME           trial name (table titles, CSV file names); default "trial".
  --t0, --t1 S          time range (s); frames are the kinematics rows inside it.
  --step-interval N     every N-th row (default 1).
  --models LIST         comma-separated contact models (default all; --list-models describes them):
                        @CONTACT_MODELS@.
  --policy paper|opensim  row activation (default paper: Hamner et al. 2013's friction caps on measured F̂_Y)
                        and angular rows: opensim holds the weld and foot-axis models' rotations by
                        Simbody's Weld orientation equations (as OpenSim's WeldConstraint: a velocity
                        term while the foot turns), paper by frozen-axis rows α · n = 0.
  --threshold N         force threshold (N) of every contact (default 5).
  --grf opensim|cubic|linear  GRF interpolation at the frame times (default opensim: GCV splines).
  --least-squares WE:WC:WR  weights of the weighted least squares of SinglePoint and MultiPoint
                        (equations of motion : constraint rows : multipliers; default 1000:100:1).
                        Dimensionless ratios: each term is measured in its own physical scale,
                        so the result does not depend on the model's units or masses; couplers
                        are held exactly whatever the weights.
  --momentum-group NAME=b1,b2  bodies whose angular momentum about the vertical axis through the
                        whole-body mass centre is written per frame (repeatable; Hamner et al. 2010 Fig. 6).
  --free-locked-coordinates  let the model's locked coordinates move; by default each is a row q̈ = 0
                        of every contributor, as in OpenSim's IAA (inverse dynamics ignores locks).
  --threads N           worker threads (results do not depend on it; default 1).
  --out DIR             where the CSV files go (default: none written).
  --strict              exit with code 1 and the failed check's message (contact model, check name,
                        worst frame's time, value, tolerance) when a sanity check fails; no CSV files then.
  --list-models         the contact models, one per line: name, hard|weighted, description.

Contributors: inverse-dynamics generalized forces grouped by joint (the joint's name; the root joint's
translations as "residual_forces", its rotations as "residual_moments"), gravity, velocity. With muscle
forces, a second analysis with the same active rows splits the joint moments into the muscle columns
and "joint_moments_minus_muscles", so that both analyses add up to the same total.

Tables: RMS difference between the simulated total reaction and the measured reaction about the CoP
(forces in body weights, moments in N·m/kg), the RMS of the simulated reaction itself, the NRMSE per
force component (RMS difference / peak measured), the same RMS differences in late stance (80–100 %),
mean contributions to the mass-centre acceleration in each foot's stance, and the invariants.

Checks: every analysis ends with sanity checks, one line each in the "checks" section (contact model,
name, worst value, tolerance, ok/FAILED): superposition and the two-way mass centre to rounding
(2.2e-10 times the size of the terms), the gravity contribution in flight equals g (2.2e-10 |g|), the
physical check com_vs_measured (RMS over loaded frames of |mass-centre acceleration of 'total' -
((sum of measured ground reactions)/mass + g)| at most 6.5 m/s^2), per contact the RMS of |F_simulated
- F_measured| at most 0.7 body weights and the simulated vertical reaction with the measured sign in at
least half of the loaded frames, and the measured CoP within 0.3 m (horizontally) of a body of its
foot. Without --strict a failed check is reported only.
Trial data: --t0/--t1 outside the kinematics, frames outside the ground reaction data and NaN values
in the ground reaction columns in use are errors; the "sampling" line states both rates.
)";

inline const FlagSpec kCompareFlags = {
    {"--name", "--model", "--loads", "--coordinates", "--lowpass", "--q", "--u", "--udot", "--t0", "--t1", "--step-interval",
     "--models", "--policy", "--threshold", "--grf", "--muscle-forces", "--moment-arms-dir", "--threads", "--out", "--in-degrees", "--least-squares"},
    {"--group", "--momentum-group"},
    {"--strict", "--list-models", "--free-locked-coordinates"}};

/// Writes `<name>_reactions.csv` (simulated and measured reaction and the CoP in the foot's frame per
/// loaded frame and model),
/// `<name>_contributions.csv` (mass-centre acceleration of every contributor per loaded frame and
/// model), `<name>_metrics.csv` (the tables' numbers) and, with momentum groups,
/// `<name>_angular_momentum.csv` (each group's angular momentum about the vertical axis through the
/// whole-body mass centre, kg·m²/s, per frame). Numbers with 17 significant digits.
inline void write_csv_files(const std::string& directory, const std::string& name, const Model<double>& model,
                            const trial::TrialKinematics& kinematics, const std::vector<Eigen::Index>& rows,
                            const std::vector<trial::ContactModelRun>& runs, const std::vector<std::string>& momentum_groups, std::ostream& log) {
  namespace fs = std::filesystem;
  fs::create_directories(directory);
  const auto open = [&](const std::string& suffix) {
    const std::string path = (fs::path(directory) / (name + suffix)).string();
    std::ofstream f(path);
    if (!f) io::fail_at(io::FileLocation{path, 0, 0}, "cannot be written");
    f << std::setprecision(17);
    log << "wrote " << path << "\n";
    return f;
  };
  const char* components[6] = {"Fx", "Fy", "Fz", "Mx", "My", "Mz"};
  {
    std::ofstream f = open("_reactions.csv");
    f << "model,contact,time,percent";
    for (const char* c : components) f << ",simulated_" << c;
    for (const char* c : components) f << ",measured_" << c;
    f << ",cop_foot_x,cop_foot_y,cop_foot_z\n";
    for (const trial::ContactModelRun& r : runs)
      for (const trial::ReactionComparison& c : r.comparisons)
        for (Eigen::Index i = 0; i < c.simulated.rows(); ++i) {
          f << r.contact_model << "," << c.contact << "," << c.time[std::size_t(i)] << "," << c.percent[std::size_t(i)];
          for (int k = 0; k < 6; ++k) f << "," << c.simulated(i, k);
          for (int k = 0; k < 6; ++k) f << "," << c.measured(i, k);
          for (int k = 0; k < 3; ++k) f << "," << c.cop_B(i, k);
          f << "\n";
        }
  }
  {
    std::ofstream f = open("_contributions.csv");
    f << "model,contact,time,percent,contributor,ax,ay,az\n";
    for (const trial::ContactModelRun& r : runs)
      for (const trial::ReactionComparison& c : r.comparisons)
        for (const bool muscle_run : {false, true}) {
          if (muscle_run && !r.muscles) continue;
          const trial::TrialResult* result = muscle_run ? &*r.muscles : &r.joints;
          for (std::size_t i = 0; i < c.frames.size(); ++i) {
            const trial::TrialFrame& frame = result->frames[c.frames[i]];
            for (std::size_t j = 0; j < result->contributors.size(); ++j) {
              if (muscle_run && (j == 0 || j + 2 >= result->contributors.size())) continue;  // listed once
              const auto a = frame.result.com.col(static_cast<Eigen::Index>(j));
              f << r.contact_model << "," << c.contact << "," << c.time[i] << "," << c.percent[i] << "," << result->contributors[j] << ","
                << a.x() << "," << a.y() << "," << a.z() << "\n";
            }
          }
        }
  }
  {
    std::ofstream f = open("_metrics.csv");
    f << "model,window";
    for (const char* c : components) f << ",rms_difference_" << c;
    for (const char* c : components) f << ",rms_simulated_" << c;
    for (const char* c : components) f << ",rms_measured_" << c;
    for (const char* c : components) f << ",nrmse_" << c;
    f << ",nrmse_total_force,frames,body_weight_N,mass_kg\n";
    const double mass = model.total_mass(), weight = mass * model.gravity().norm();
    for (const trial::ContactModelRun& r : runs)
      for (const auto& [window, e] : {std::pair<const char*, const trial::ReactionErrors*>{"stance", &r.whole}, {"late_stance", &r.late}}) {
        f << r.contact_model << "," << window;
        for (const auto* v : {&e->rms_difference, &e->rms_simulated, &e->rms_measured, &e->nrmse})
          for (int k = 0; k < 6; ++k) f << "," << (*v)(k);
        f << "," << e->total_force_nrmse << "," << e->frames << "," << weight << "," << mass << "\n";
      }
  }
  if (!momentum_groups.empty()) {
    std::vector<std::string> names;
    std::vector<std::vector<int>> bodies;
    for (const std::string& g : momentum_groups) {
      auto [group, members] = parse_named_list("--momentum-group", g);
      names.push_back(group);
      bodies.emplace_back();
      for (const std::string& b : members) {
        try {
          bodies.back().push_back(model.body_index(b));
        } catch (const std::invalid_argument&) {
          throw UsageError("--momentum-group " + group + ": '" + b + "' is not a body of model '" + model.name() + "'");
        }
      }
    }
    std::ofstream f = open("_angular_momentum.csv");
    f << "time";
    for (const std::string& n : names) f << "," << n << "_Hy";
    f << ",whole_body_Hy\n";
    Data<double> data(model);
    for (Eigen::Index row : rows) {
      forward_kinematics(model, data, kinematics.q.row(row).transpose(), kinematics.u.row(row).transpose());
      const Vector3<double> p_com = center_of_mass(model, data);
      f << kinematics.time[static_cast<std::size_t>(row)];
      for (const std::vector<int>& b : bodies) f << "," << momentum(model, data, b, p_com).angular.y();
      f << "," << centroidal_momentum(model, data).angular.y() << "\n";
    }
  }
}

/// The comparison's choices from the command line (trial/compare.hpp ComparisonOptions).
/// @throws UsageError for a bad flag, io::FileError for a missing muscle forces file.
inline trial::ComparisonOptions comparison_options(const CommandLine& a, const io::OsimModel& osim) {
  trial::ComparisonOptions options;
  if (a.has("--moment-arms-dir") && !a.has("--muscle-forces"))
    throw UsageError("--moment-arms-dir gives the moment arms of --muscle-forces: give the forces too");
  if (!a.list("--group").empty() && !a.has("--muscle-forces")) throw UsageError("--group needs --muscle-forces");
  if (a.has("--muscle-forces")) {
    require_file(a.get("--muscle-forces"), "--muscle-forces");
    options.muscles.forces_file = a.get("--muscle-forces");
    options.muscles.moment_arms_dir = a.has("--moment-arms-dir") ? a.get("--moment-arms-dir") : "";
    for (const std::string& g : a.list("--group")) {
      auto [group, members] = parse_named_list("--group", g);
      options.muscles.selection.groups.push_back(trial::MuscleGroup{std::move(group), std::move(members)});
    }
    if (!a.has("--moment-arms-dir") && osim.muscles.empty())
      throw UsageError("--muscle-forces: model '" + osim.model.name() + "' has no muscles");
  }
  if (a.has("--models")) {
    options.models = split_list(a.get("--models"));
    for (const std::string& k : options.models) one_of("--models", k, contact_model_names());
  }
  options.force_threshold = parse_number(a, "--threshold", options.force_threshold);
  if (options.force_threshold < 0.0) throw UsageError("--threshold must be >= 0 N");
  options.threads = parse_positive_int(a, "--threads", 1);
  options.free_locked_coordinates = a.on("--free-locked-coordinates");
  const bool opensim = parse_choice(a, "--policy", {"paper", "opensim"}, "paper") == "opensim";
  options.policy = opensim ? contact::ActivationPolicy::OpenSim : contact::ActivationPolicy::Paper;
  if (a.has("--least-squares")) {
    const std::string& text = a.get("--least-squares");
    std::vector<double> w;
    std::istringstream in(text);
    std::string part;
    while (std::getline(in, part, ':')) w.push_back(number_of("--least-squares", part));
    if (w.size() != 3 || !(w[0] > 0.0 && w[1] > 0.0 && w[2] > 0.0))
      throw UsageError("flag --least-squares: '" + text + "' is not three positive numbers WE:WC:WR");
    options.least_squares = LeastSquaresWeights{w[0], w[1], w[2]};
  }
  return options;
}

/// stance-compare's summary and tables on `out` (the command's stdout): the trial and its inputs, the
/// reaction errors, the mean contributions per foot in stance, the invariants and the checks.
/// @throws std::runtime_error with the first failed check's message when `strict`.
inline void print_tables(std::ostream& out, const std::string& name, const Model<double>& model,
                         const trial::InverseDynamicsResult& id, const trial::TrialKinematics& kinematics,
                         const trial::ComparisonOptions& options, const trial::ContactModelComparison& comparison, bool strict) {
  const double mass = model.total_mass(), weight = mass * model.gravity().norm();
  const std::string policy = options.policy == contact::ActivationPolicy::OpenSim ? "opensim" : "paper";
  const std::vector<trial::ContactModelRun>& runs = comparison.runs;
  const trial::CoordinateGroups& groups = comparison.groups;
  const trial::TrialResult& first = runs.front().joints;
  const auto scaled = [&](const Eigen::Matrix<double, 6, 1>& v) {
    Eigen::Matrix<double, 6, 1> s = v;
    s.head<3>() /= weight;
    s.tail<3>() /= mass;
    return s;
  };
  const auto row = [&out](const std::string& label, const auto& values, int precision, int width = 11) {
    out << std::left << std::setw(12) << label << std::right << std::fixed << std::setprecision(precision);
    for (Eigen::Index i = 0; i < values.size(); ++i) out << std::setw(width) << values(i);
    out << "\n" << std::defaultfloat;
  };
  out << "=== " << name << ": model '" << model.name() << "' (" << model.nq() << " coordinates, " << std::setprecision(5) << mass
      << " kg), " << first.frames.size() << " frames, " << first.frames.front().time << " to " << first.frames.back().time
      << " s\n";
  out << "kinematics: " << id.kinematics << "\n";
  out << "ground reactions: " << id.ground_reactions << "\n";
  out << "sampling: " << first.sampling << "\n";
  const LeastSquaresWeights& ls = options.least_squares;
  out << "activation: policy " << policy << ", threshold " << options.force_threshold << " N; weighted least squares "
      << ls.equations << ":" << ls.constraints << ":" << ls.regularization << " (SinglePoint, MultiPoint)\n";
  out << "locked coordinates: " << locked_coordinates_note(model, options.free_locked_coordinates) << "\n";
  if (!options.free_locked_coordinates)
    for (const std::string& w : trial::locked_coordinate_warnings(model, kinematics, -std::numeric_limits<double>::infinity(),
                                                                  std::numeric_limits<double>::infinity()))
      out << "warning: " << w << "\n";
  out << "angular contact rows: "
      << (row_options_for_policy(policy).simbody_orientation_rows ? "Simbody's Weld orientation equations (opensim)"
                                                                  : "frozen-axis rows (paper)")
      << "\n";
  out << "contributors: " << first.contributors.size() << " (total, joint groups:";
  for (const std::string& g : groups.names) out << " " << g;
  out << "; gravity, velocity)\n";
  for (std::size_t c = 0; c < first.contacts.size(); ++c) {
    const trial::ContactTiming t = trial::contact_timing(first, c);
    out << "stance of " << first.contacts[c] << ": " << t.loaded_frames << " frames";
    for (const auto& [b, e] : t.intervals) out << " [" << b << ", " << e << "] s";
    out << "\n";
  }
  if (comparison.muscle_source == trial::ComparisonMuscleSource::ModelPaths)
    out << "muscles: " << comparison.muscle_count << " muscles of the model along their own paths; "
        << comparison.muscle_description << "\n";
  if (comparison.muscle_source == trial::ComparisonMuscleSource::MomentArmFiles) {
    out << "muscles: " << comparison.muscle_description << "\n";
    out << "note: moment arms exist only for";
    for (const std::string& c : comparison.moment_arm_coordinates) out << " " << c;
    out << "; the muscle columns have no force on any other coordinate\n";
  }
  const std::string forces_moments = "        Fx(BW)     Fy(BW)     Fz(BW)  Mx(Nm/kg)  My(Nm/kg)  Mz(Nm/kg)\n";
  out << "\n## rms_difference: RMS(simulated total reaction - measured) about the CoP, stance of every foot (Hamner et al. 2013 Table 2)\nmodel   " << forces_moments;
  for (const trial::ContactModelRun& r : runs) row(r.contact_model, scaled(r.whole.rms_difference), 3);
  out << "\n## rms_simulated: RMS of the simulated reaction itself (what the model can produce)\nmodel   " << forces_moments;
  for (const trial::ContactModelRun& r : runs) row(r.contact_model, scaled(r.whole.rms_simulated), 3);
  if (!runs.empty()) row("measured", scaled(runs.front().whole.rms_measured), 3);
  out << "\n## nrmse: RMS difference / peak |measured| per force component, and their vector sum (Dorn et al. 2012 Fig. 6)\n"
      << "model            Fx         Fy         Fz      total\n";
  for (const trial::ContactModelRun& r : runs) {
    Eigen::Vector4d v;
    v << r.whole.nrmse.head<3>(), r.whole.total_force_nrmse;
    row(r.contact_model, v, 3);
  }
  out << "\n## late_stance: RMS difference in 80-100 % of stance (toe-off)\nmodel   " << forces_moments;
  for (const trial::ContactModelRun& r : runs) row(r.contact_model, scaled(r.late.rms_difference), 3);
  if (!runs.empty()) row("measured", scaled(runs.front().late.rms_measured), 3);

  for (std::size_t c = 0; c < first.contacts.size(); ++c) {
    if (trial::contact_timing(first, c).loaded_frames == 0) continue;
    const std::vector<std::string>& shown = comparison.shown_contributors[c];
    const std::vector<std::string>& muscle_columns = comparison.muscle_columns;
    out << "\n## contributions_" << first.contacts[c] << ": mean mass-centre acceleration in the stance of " << first.contacts[c]
        << " (m/s^2; X fore-aft, Y vertical; Hamner et al. 2013 Fig. 5)\nmodel       ";
    std::size_t longest = 0;
    for (const std::string& s : shown) longest = std::max(longest, s.size());
    for (const std::string& s : muscle_columns) longest = std::max(longest, s.size());
    const int width = static_cast<int>(std::max<std::size_t>(11, longest + 4));
    for (const std::string& s : shown) out << std::setw(width) << (s + ".X") << std::setw(width) << (s + ".Y");
    for (const std::string& s : muscle_columns) out << std::setw(width) << (s + ".X") << std::setw(width) << (s + ".Y");
    out << "\n";
    for (const trial::ContactModelRun& r : runs) {
      Eigen::VectorXd v(2 * static_cast<Eigen::Index>(shown.size() + muscle_columns.size()));
      Eigen::Index k = 0;
      for (const std::string& s : shown) {
        const Eigen::Vector3d m = trial::mean_com_contribution(r.joints, c, s);
        v(k++) = m.x();
        v(k++) = m.y();
      }
      for (const std::string& s : muscle_columns) {
        const Eigen::Vector3d m = trial::mean_com_contribution(*r.muscles, c, s);
        v(k++) = m.x();
        v(k++) = m.y();
      }
      row(r.contact_model, v, 3, width);
    }
  }

  out << "\n## invariants: max over frames and contributors\n"
      << "model       superposition_com(m/s^2)  superposition_reaction(N)  two_way_com(m/s^2)  seconds\n";
  for (const trial::ContactModelRun& r : runs) {
    double sc = r.joints.max_superposition_com, sr = r.joints.max_superposition_reaction, tw = r.joints.max_com_two_way;
    if (r.muscles) {
      sc = std::max(sc, r.muscles->max_superposition_com);
      sr = std::max(sr, r.muscles->max_superposition_reaction);
      tw = std::max(tw, r.muscles->max_com_two_way);
    }
    out << std::left << std::setw(12) << r.contact_model << std::right << std::scientific << std::setprecision(2) << std::setw(24) << sc
        << std::setw(27) << sr << std::setw(20) << tw << std::defaultfloat << std::fixed << std::setprecision(3) << std::setw(9)
        << r.seconds << std::defaultfloat << "\n";
  }

  out << "\n## checks: sanity checks of every analysis (name, worst value, tolerance, verdict)\n";
  const trial::TrialCheck* failed = nullptr;
  std::string failed_run;
  for (const trial::ContactModelRun& r : runs)
    for (const bool muscle_run : {false, true}) {
      if (muscle_run && !r.muscles) continue;
      const std::string label = r.contact_model + (muscle_run ? " (muscles)" : "");
      for (const trial::TrialCheck& c : (muscle_run ? *r.muscles : r.joints).checks.checks) {
        out << label << ": " << trial::format_check(c) << "\n";
        if (!c.passed && !failed) {
          failed = &c;
          failed_run = label;
        }
      }
    }
  if (failed) {
    out << "checks: FAILED (--strict makes this an error)\n";
    if (strict) throw std::runtime_error("contact model " + failed_run + ": " + trial::check_failure_message(*failed));
  }
}

}  // namespace

int stance_compare(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  return run_command("stance-compare", err, [&]() -> int {
    const CommandLine a = CommandLine::parse(args, kCompareFlags);
    if (const std::optional<int> answered = answer_help(a, args.empty(), kCompareUsage, ", ", out)) return *answered;
    const auto clock_start = std::chrono::steady_clock::now();
    const std::string name = a.has("--name") ? a.get("--name") : "trial";
    // ---- the trial (trial/trial.hpp): model, loads, the inverse dynamics' q, u, u̇ and moments ----
    if (!a.has("--model")) throw UsageError("no model: give --model <.osim>");
    if (!a.has("--loads")) throw UsageError("no measured ground reaction: give --loads <ExternalLoads XML>");
    require_file(a.get("--model"), "--model");  // before the kinematics files, as the trial reads them
    require_file(a.get("--loads"), "--loads");
    trial::TrialInputs in;
    in.model = a.get("--model");
    in.loads = a.get("--loads");
    in.contributors = trial::Contributors::JointMoments;  // no --forces: computed by inverse dynamics
    const std::string grf = parse_choice(a, "--grf", {"opensim", "cubic", "linear"}, "opensim");
    in.grf = grf == "linear"  ? trial::GrfInterpolation::Linear
             : grf == "cubic" ? trial::GrfInterpolation::NaturalCubic
                              : trial::GrfInterpolation::OpenSim;
    in.grf_extrapolation_limit = trial::kDefaultGrfExtrapolationLimit;  // the inverse dynamics' filtered times
    if (a.has("--t0")) in.t0 = parse_number(a, "--t0", 0.0);
    if (a.has("--t1")) in.t1 = parse_number(a, "--t1", 0.0);
    if (in.t0.value_or(-std::numeric_limits<double>::infinity()) > in.t1.value_or(std::numeric_limits<double>::infinity()))
      throw UsageError("--t0 is after --t1");
    if (a.has("--in-degrees"))
      in.kinematics_angle_units =
          parse_choice(a, "--in-degrees", {"yes", "no"}, "") == "yes" ? io::AngleUnits::Degrees : io::AngleUnits::Radians;
    const bool tables = a.has("--q") || a.has("--u") || a.has("--udot");
    if (tables == a.has("--coordinates")) throw UsageError("give either --coordinates or all of --q, --u and --udot");
    if (a.has("--lowpass")) {
      in.lowpass = parse_number(a, "--lowpass", -1.0);
      if (!tables && !(*in.lowpass > 0.0)) throw UsageError("--lowpass must be > 0 Hz");
    }
    // The trial checks that the files exist, that --q, --u and --udot go together and that --lowpass
    // is not given with them.
    const auto text = [&a](const char* flag) { return a.has(flag) ? a.get(flag) : std::string(); };
    in.coordinates = text("--coordinates");
    in.q = text("--q");
    in.u = text("--u");
    in.udot = text("--udot");
    in.step_interval = parse_positive_int(a, "--step-interval", 1);
    in.free_locked_coordinates = a.on("--free-locked-coordinates");
    const trial::Trial trial(in);
    const io::OsimModel& osim = *trial.osim;
    const Model<double>& model = trial.model();
    const trial::InverseDynamicsResult& id = *trial.id;
    const std::vector<Eigen::Index>& rows = trial.rows;
    const trial::TrialKinematics& kinematics = trial.kinematics;
    const std::shared_ptr<const trial::GroundReactions>& loads = trial.loads;

    // ---- the comparison: every contact model, with the muscle columns if given ------------------
    const trial::ComparisonOptions options = comparison_options(a, osim);
    const trial::ContactModelComparison comparison =
        trial::compare_contact_models(osim, kinematics, rows, loads, id.generalized_forces, options);
    const std::vector<trial::ContactModelRun>& runs = comparison.runs;

    // ---- tables --------------------------------------------------------------------------------
    print_tables(out, name, model, id, kinematics, options, comparison, a.on("--strict"));

    // ---- CSV files -----------------------------------------------------------------------------
    if (a.has("--out")) write_csv_files(a.get("--out"), name, model, kinematics, rows, runs, a.list("--momentum-group"), out);
    for (const std::string& w : id.warnings) out << "warning: " << w << "\n";
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    double analysis = 0.0;
    for (const trial::ContactModelRun& r : runs) analysis += r.seconds;
    out << std::fixed << std::setprecision(3) << "time: " << seconds << " s in all, " << analysis << " s for the " << runs.size()
        << " contact models (" << options.threads << " thread(s))\n"
        << std::defaultfloat;
    return 0;
  });
}

}  // namespace stance::tool

