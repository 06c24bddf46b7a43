// The sanity checks of every trial run (trial::TrialChecks) and robust trial input: checks on the
// bundled running trial, each check failing when the quantity it watches is broken,
// strict mode in the library and in both commands, ground reaction gaps, sampling rates finer and
// coarser than the kinematics, and time ranges outside the data.
//
// Both commands run in-process (tools/programs.hpp) so that their summaries and exit codes are
// checked without a subprocess.

#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/muscles.hpp>
#include <stance/trial/outputs.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/io/actuators.hpp>
#include <stance/io/analyze_setup.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include "support/tool_runs.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

using namespace stance;
using stance::testing::contains;
using stance::testing::data_path;
using stance::testing::kIaaDir;
using stance::testing::run_stance_compare;
using stance::testing::run_stance_iaa;
using stance::testing::scratch_folder;
using stance::testing::ToolRun;

namespace {

const std::string kV4 = data_path("running_hamner2010_subject02_v4/");
const std::string kModel = kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim";
const std::string kStates = kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto";
const std::string kLoads = kIaaDir + "subject02_grf_HiFreq.xml";
const std::string kGrf = kIaaDir + "subject02_grf_HiFreq.mot";
const std::string kArmsIk = kIaaDir + "subject02_running_arms_ik.mot";

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
}

/// The running set's ExternalLoads with the data of the two plates exchanged (the right foot gets the
/// left plate's columns and the reverse), its datafile absolute: a classic mislabelled trial.
std::string swapped_loads(const std::filesystem::path& dir) {
  std::string xml = slurp(kLoads);
  replace_all(xml, "<force_identifier>ground_force_v", "<force_identifier>RIGHT_v");
  replace_all(xml, "<point_identifier>ground_force_p", "<point_identifier>RIGHT_p");
  replace_all(xml, "<torque_identifier>ground_torque_", "<torque_identifier>RIGHT_t");
  replace_all(xml, "<force_identifier>1_ground_force_v", "<force_identifier>ground_force_v");
  replace_all(xml, "<point_identifier>1_ground_force_p", "<point_identifier>ground_force_p");
  replace_all(xml, "<torque_identifier>1_ground_torque_", "<torque_identifier>ground_torque_");
  replace_all(xml, "<force_identifier>RIGHT_v", "<force_identifier>1_ground_force_v");
  replace_all(xml, "<point_identifier>RIGHT_p", "<point_identifier>1_ground_force_p");
  replace_all(xml, "<torque_identifier>RIGHT_t", "<torque_identifier>1_ground_torque_");
  replace_all(xml, "<datafile>subject02_grf_HiFreq.mot", "<datafile>" + kGrf);
  const std::string path = (dir / "swapped_grf.xml").string();
  std::ofstream(path) << xml;
  return path;
}

struct Running {
  io::OsimModel osim = io::read_osim(kModel);
  trial::TrialKinematics kin = trial::kinematics_from_states(osim.model, io::read_storage(kStates));
  std::vector<contact::Contact<double>> contacts = {
      contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", contact::ActivationParameters{15.0, 0.65, 0.01}),
      contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", contact::ActivationParameters{15.0, 0.65, 0.01})};

  trial::TrialResult run(const trial::GroundReactions& loads, trial::TrialOptions options = {}) const {
    return trial::analyze_trial(osim.model, kin, trial::select_frames(kin.time, 0.74, 1.02, 1), contacts, &loads, nullptr, options);
  }
};

}  // namespace

TEST_CASE("Checks on the running trial: the identities hold to rounding, the measured loads are on their feet", "[iaa][checks]") {
  const Running r;
  const trial::GroundReactions loads = trial::GroundReactions::read(kLoads, r.osim.model);
  const trial::TrialResult result = r.run(loads);
  REQUIRE(result.frames.size() == 36);  // PROVENANCE: the 36 times of OpenSim's IAA test
  const trial::TrialChecks& checks = result.checks;
  INFO([&] {
    std::string all;
    for (const trial::TrialCheck& c : checks.checks) all += trial::format_check(c) + "\n";
    return all;
  }());
  CHECK(checks.passed());
  CHECK(checks.first_failure() == nullptr);
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const double g = r.osim.model.gravity().norm();
  for (const char* name : {"superposition_qdd", "superposition_com", "superposition_reactions", "com_two_way", "gravity_in_flight"}) {
    const trial::TrialCheck& c = checks.get(name);
    CAPTURE(name);
    CHECK(c.applicable);
    CHECK(c.passed);
    CHECK(c.value <= c.tolerance);
    // The tolerances scale with the problem: 1e6 ε times at least |g| (or the body weight for forces).
    CHECK(c.tolerance >= 1e6 * kEps * g * (std::string(name) == "superposition_reactions" ? r.osim.model.total_mass() : 1.0) * (1 - 1e-12));
    CHECK(c.tolerance < 1e-5);
  }
  // The engine's own maxima are what the residual checks report.
  CHECK(checks.get("superposition_com").value == result.max_superposition_com);
  CHECK(checks.get("com_two_way").value == result.max_com_two_way);
  // Gravity alone: exactly g, up to rounding of |g|.
  CHECK(checks.get("gravity_in_flight").tolerance == Approx(1e6 * kEps * g));
  // PROVENANCE: left stance ≈ 0.752–1.010 s, so 4 of the 36 frames are in flight (0.74, 0.74575,
  // 1.016109375, 1.02) with the paper's policy, which keeps the rows of a loaded foot on.
  CHECK(contains(checks.get("gravity_in_flight").detail, "4 of 36 frames"));
  // No right stance in 0.74–1.02 s (PROVENANCE): its per-contact checks do not apply.
  CHECK_FALSE(checks.get("reaction_vs_measured(right)").applicable);
  CHECK_FALSE(checks.get("cop_on_foot(right)").applicable);
  const trial::TrialCheck& cop = checks.get("cop_on_foot(left)");
  CHECK(cop.applicable);
  CHECK(cop.tolerance == 0.3);
  CHECK(cop.value < 0.3);
  CHECK(contains(cop.detail, "0 of 32 loaded frames"));
  const trial::TrialCheck& reaction = checks.get("reaction_vs_measured(left)");
  CHECK(reaction.applicable);
  CHECK(reaction.tolerance == 0.5);
  CHECK(contains(reaction.detail, "of 32 loaded frames"));
  CHECK(contains(reaction.detail, "BW"));
  // The sampling line: 36 CMC rows over 0.74–1.02 s, 439 GRF rows at 600 Hz over 0.70–1.43 s (PROVENANCE).
  CHECK(contains(result.sampling, "kinematics 36 rows over [0.74, 1.02] s"));
  CHECK(contains(result.sampling, "ground reactions 439 rows over [0.7, 1.43] s (mean 600 Hz)"));
  CHECK(loads.mean_rate() == Approx(600.0).epsilon(1e-3));
  CHECK(loads.rows() == 439);
}

TEST_CASE("The CoP distance is the horizontal distance to the nearest body origin of the foot", "[iaa][checks]") {
  const Running r;
  const Model<double>& model = r.osim.model;
  const trial::GroundReactions loads = trial::GroundReactions::read(kLoads, model);
  const trial::TrialResult result = r.run(loads);
  const int calcn = model.body_index("calcn_l"), toes = model.body_index("toes_l");
  Data<double> data(model);
  int loaded = 0;
  for (const trial::TrialFrame& f : result.frames) {
    CAPTURE(f.time);
    REQUIRE(f.cop_distance.size() == 2);
    CHECK(std::isnan(f.cop_distance[0]));  // the right foot is never loaded here
    if (!f.activation.contacts[1].loaded) {
      CHECK(std::isnan(f.cop_distance[1]));
      continue;
    }
    ++loaded;
    forward_kinematics(model, data, Eigen::VectorXd(r.kin.q.row(f.row).transpose()));
    // Y is up in these models (gravity −9.80665 Y): horizontal is the X–Z plane.
    const auto horizontal = [&](int body) {
      const Eigen::Vector3d d = f.inputs[1].cop_G - data.X_GB[static_cast<std::size_t>(body)].p;
      return std::hypot(d.x(), d.z());
    };
    CHECK(f.cop_distance[1] == Approx(std::min(horizontal(calcn), horizontal(toes))).epsilon(1e-12));
  }
  CHECK(loaded == 32);
}

TEST_CASE("Each check fails when the quantity it watches is broken, naming the worst frame", "[iaa][checks]") {
  const Running r;
  const Model<double>& model = r.osim.model;
  const trial::GroundReactions loads = trial::GroundReactions::read(kLoads, model);
  const trial::TrialResult good = r.run(loads);
  REQUIRE(good.checks.passed());
  const double t5 = good.frames[5].time;

  SECTION("superposition") {
    trial::TrialResult bad = good;
    bad.frames[5].result.superposition_com = 1e-6;  // far below anything visible in a plot
    const trial::TrialChecks c = trial::evaluate_checks(model, bad);
    CHECK_FALSE(c.get("superposition_com").passed);
    CHECK(c.get("superposition_com").worst_time == t5);
    CHECK(c.get("superposition_qdd").passed);
    REQUIRE(c.first_failure() != nullptr);
    CHECK(c.first_failure()->name == "superposition_com");
    try {
      trial::require_checks(c);
      FAIL("require_checks did not throw");
    } catch (const std::runtime_error& e) {
      CHECK(contains(e.what(), "'superposition_com'"));
      CHECK(contains(e.what(), stance::detail::concat("t = ", t5, " s")));
      CHECK(contains(e.what(), "1e-06"));
    }
  }
  SECTION("two-way mass centre") {
    trial::TrialResult bad = good;
    bad.frames[7].result.com_two_way = 1e-6;
    const trial::TrialChecks c = trial::evaluate_checks(model, bad);
    CHECK_FALSE(c.get("com_two_way").passed);
    CHECK(c.get("com_two_way").worst_time == good.frames[7].time);
  }
  SECTION("gravity in flight") {
    // Frame 0 (t = 0.74 s) is in flight: its gravity column must be g.
    REQUIRE_FALSE(good.frames[0].activation.contacts[1].loaded);
    trial::TrialResult bad = good;
    const Eigen::Index j = static_cast<Eigen::Index>(std::find(good.contributors.begin(), good.contributors.end(), "gravity") -
                                                     good.contributors.begin());
    bad.frames[0].result.com(1, j) += 1e-6;
    const trial::TrialChecks c = trial::evaluate_checks(model, bad);
    CHECK_FALSE(c.get("gravity_in_flight").passed);
    CHECK(c.get("gravity_in_flight").worst_time == good.frames[0].time);
    CHECK(c.get("gravity_in_flight").value == Approx(1e-6).epsilon(1e-6));
    // In stance the gravity column is not g (the contact pushes), and is not checked.
    trial::TrialResult stance_only = good;
    stance_only.frames[18].result.com(1, j) += 1.0;
    CHECK(trial::evaluate_checks(model, stance_only).get("gravity_in_flight").passed);
  }
  SECTION("reaction against the measured force") {
    // The simulated force set to the measured one: no wrong sign, no difference.
    trial::TrialResult same = good, opposite = good;
    double peak = 0.0;
    for (std::size_t i = 0; i < good.frames.size(); ++i) {
      const Eigen::Vector3d& measured = good.frames[i].inputs[1].force_G;
      same.frames[i].result.reactions[1].block<3, 1>(3, 0) = measured;
      opposite.frames[i].result.reactions[1].block<3, 1>(3, 0) = -measured;
      if (good.frames[i].activation.contacts[1].loaded) peak = std::max(peak, measured.norm());
    }
    const trial::TrialCheck ok = trial::evaluate_checks(model, same).get("reaction_vs_measured(left)");
    CHECK(ok.passed);
    CHECK(ok.value == 0.0);
    CHECK(contains(ok.detail, "RMS 0 N"));
    // Pulling instead of pushing in every loaded frame: a gross mismatch.
    const trial::TrialCheck bad = trial::evaluate_checks(model, opposite).get("reaction_vs_measured(left)");
    CHECK_FALSE(bad.passed);
    CHECK(bad.value == 1.0);
    CHECK(contains(bad.detail, "32 of 32 loaded frames with the wrong vertical sign"));
    // The largest difference is twice the largest measured force: PROVENANCE's peak ≈ 1548 N ≈ 2.4 BW.
    std::ostringstream max;
    max << std::setprecision(4) << "max " << 2 * peak << " N";
    CHECK(contains(bad.detail, max.str()));
    CHECK(peak == Approx(1548).margin(10));
  }
  SECTION("CoP on the foot") {
    trial::TrialResult bad = good;
    bad.frames[18].cop_distance[1] = 0.31;
    const trial::TrialCheck c = trial::evaluate_checks(model, bad).get("cop_on_foot(left)");
    CHECK_FALSE(c.passed);
    CHECK(c.value == 0.31);
    CHECK(c.worst_time == good.frames[18].time);
    CHECK(contains(c.detail, "1 of 32 loaded frames beyond 0.3 m"));
  }
}

TEST_CASE("strict_checks makes analyze_trial throw the failed check's name, time and value", "[iaa][checks]") {
  const Running r;
  const trial::GroundReactions loads = trial::GroundReactions::read(kLoads, r.osim.model);
  trial::TrialOptions options;
  options.strict_checks = true;
  CHECK_NOTHROW(r.run(loads, options));  // the real trial passes
  // A CoP is never exactly at a body origin: a zero limit fails in every loaded frame.
  options.checks.cop_distance_limit = 0.0;
  try {
    r.run(loads, options);
    FAIL("analyze_trial did not throw");
  } catch (const std::runtime_error& e) {
    CHECK(contains(e.what(), "trial check 'cop_on_foot(left)' failed"));
    CHECK(contains(e.what(), " at t = "));
    CHECK(contains(e.what(), "32 of 32 loaded frames beyond 0 m"));
  }
}

TEST_CASE("Mislabelled plates: the CoP check fails, and --strict makes both commands exit 1", "[iaa][checks][tool]") {
  const std::filesystem::path dir = scratch_folder("trial_checks_swapped");
  const std::string swapped = swapped_loads(dir);
  const Running r;
  const trial::GroundReactions loads = trial::GroundReactions::read(swapped, r.osim.model);
  const trial::TrialResult result = r.run(loads);
  // The left plate's stance now loads the right foot, which is swinging: far from that CoP.
  const trial::TrialCheck& cop = result.checks.get("cop_on_foot(right)");
  CAPTURE(trial::format_check(cop));
  CHECK(cop.applicable);
  CHECK_FALSE(cop.passed);
  CHECK(cop.value > 0.3);
  CHECK_FALSE(result.checks.passed());

  const auto line_of = [](const std::string& text, const std::string& start) {
    const std::size_t at = text.find(start);
    return at == std::string::npos ? std::string() : text.substr(at, text.find('\n', at) - at);
  };
  const std::vector<std::string> args = {"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kStates, "--loads",
                                         swapped, "--step-interval", "1"};
  std::vector<std::string> plain_args = args, strict_args = args;
  plain_args.insert(plain_args.end(), {"--out", (dir / "plain").string()});
  strict_args.insert(strict_args.end(), {"--out", (dir / "strict").string(), "--strict"});
  const ToolRun plain = run_stance_iaa(plain_args);
  CHECK(plain.code == 0);  // reported, not an error
  CHECK(contains(line_of(plain.out, "check cop_on_foot(right_foot_contact): "), "FAILED"));
  CHECK(contains(plain.out, "checks: FAILED (--strict makes this an error)"));
  CHECK(std::filesystem::exists(dir / "plain" / "subject02_running_arms_InducedAccelerations_center_of_mass.sto"));
  const ToolRun s = run_stance_iaa(strict_args);
  CHECK(s.code == 1);
  CHECK(contains(s.err, "stance-iaa: trial check '"));
  CHECK(contains(s.err, "' failed: "));
  CHECK(contains(s.err, " at t = "));
  CHECK(contains(line_of(s.out, "check cop_on_foot(right_foot_contact): "), "FAILED"));
  CHECK_FALSE(std::filesystem::exists(dir / "strict" / "subject02_running_arms_InducedAccelerations_center_of_mass.sto"));

  const std::vector<std::string> cargs = {"--model", kModel, "--loads", swapped, "--coordinates", kArmsIk,
                                          "--lowpass", "15", "--t0", "0.72", "--t1", "1.42", "--models", "rolling"};
  ToolRun c = run_stance_compare(cargs);
  CHECK(c.code == 0);
  CHECK(contains(c.out, "## checks"));
  CHECK(contains(line_of(c.out, "rolling: check cop_on_foot(calcn_r): "), "FAILED"));
  std::vector<std::string> cstrict = cargs;
  cstrict.push_back("--strict");
  c = run_stance_compare(cstrict);
  CHECK(c.code == 1);
  CHECK(contains(c.err, "stance-compare: contact model rolling: trial check '"));
}

TEST_CASE("Both commands print the checks and document --strict", "[iaa][checks][tool]") {
  const std::filesystem::path dir = scratch_folder("trial_checks_summary");
  // Without --strict: the running model's muscles are not computed, which --strict refuses
  // (test_stance_iaa_tool.sh); every check passes.
  ToolRun r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kStates, "--step-interval", "1",
                              "--out", dir.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  for (const char* line : {"check superposition_qdd: ", "check superposition_com: ", "check superposition_reactions: ",
                           "check com_two_way: ", "check gravity_in_flight: ", "check reaction_vs_measured(left_foot_contact): ",
                           "check cop_on_foot(left_foot_contact): ", "sampling: kinematics 36 rows"})
    CHECK(contains(r.out, line));
  CHECK_FALSE(contains(r.out, "FAILED"));
  // The checks and the sampling are in the output headers too.
  const std::string header = slurp((dir / "subject02_running_arms_InducedAccelerations_center_of_mass.sto").string());
  CHECK(contains(header, "check gravity_in_flight"));
  CHECK(contains(header, "sampling: kinematics 36 rows"));
  CHECK(contains(run_stance_iaa({"--help"}).out, "--strict"));
  CHECK(contains(run_stance_compare({"--help"}).out, "--strict"));

  // Weighted least squares (SinglePoint) satisfies the equations of motion in the least-squares
  // sense only: its frames have their own two-way check, and the hard frames keep theirs.
  r = run_stance_compare({"--model", kModel, "--loads", kLoads, "--coordinates", kArmsIk, "--lowpass", "15",
                          "--t0", "0.72", "--t1", "1.42", "--models", "rolling,singlepoint", "--strict"});
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  CHECK(contains(r.out, "singlepoint: check com_two_way_weighted: "));
  CHECK(contains(r.out, "rolling: check gravity_in_flight: "));
  CHECK(contains(r.out, "sampling: kinematics"));
  CHECK(contains(r.out, "(mean 600 Hz)"));
}

TEST_CASE("Ground reaction gaps: NaN in a used column is an error naming the file, the column and the time", "[iaa][robust]") {
  const std::filesystem::path dir = scratch_folder("trial_checks_gaps");
  const Model<double> model = io::read_osim(kModel).model;
  const io::ExternalLoads loads = io::read_external_loads(kLoads);
  io::Table grf = io::read_storage(kGrf);
  // Row 120 (time 0.9 s by the file's 600 Hz from 0.70 s), left plate's vertical force, mid-stance.
  const Eigen::Index row = 120;
  const std::string time = stance::detail::concat(grf.time[std::size_t(row)]);
  io::Table gap = grf;
  gap.values(row, gap.column("1_ground_force_vy")) = std::numeric_limits<double>::quiet_NaN();
  try {
    trial::GroundReactions(loads, gap, model);
    FAIL("a NaN in a used column was accepted");
  } catch (const io::FileError& e) {
    CHECK(contains(e.what(), "subject02_grf_HiFreq.mot"));
    CHECK(contains(e.what(), "'1_ground_force_vy'"));
    CHECK(contains(e.what(), "at time " + time));
  }
  // The same gap through the file: the reader accepts "NaN" cells (with a warning), the loads do not.
  std::string text = slurp(kGrf);
  std::istringstream in(text);
  std::ostringstream patched;
  std::string line;
  int data_row = -1;
  bool in_data = false;
  while (std::getline(in, line)) {
    if (in_data && ++data_row == 200) {
      // Cell 4 after the time (ground_force_px of the right plate) of data row 200 becomes NaN.
      std::istringstream cells(line);
      std::string cell, out;
      for (int k = 0; cells >> cell; ++k) out += (k ? "\t" : "") + (k == 4 ? std::string("NaN") : cell);
      line = out;
    }
    if (line.rfind("time", 0) == 0) in_data = true;
    patched << line << "\n";
  }
  const std::string mot = (dir / "gap_grf.mot").string();
  std::ofstream(mot) << patched.str();
  std::string xml = slurp(kLoads);
  replace_all(xml, "<datafile>subject02_grf_HiFreq.mot", "<datafile>gap_grf.mot");
  std::ofstream(dir / "gap_grf.xml") << xml;
  try {
    trial::GroundReactions::read((dir / "gap_grf.xml").string(), model);
    FAIL("a NaN cell in a used column was accepted");
  } catch (const io::FileError& e) {
    CHECK(contains(e.what(), "gap_grf.mot"));
    CHECK(contains(e.what(), "'ground_force_px'"));
    CHECK(contains(e.what(), "at time " + stance::detail::concat(grf.time[200])));
  }
  // The command says so too, with exit code 1.
  const ToolRun r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kStates, "--loads",
                                    (dir / "gap_grf.xml").string(), "--out", dir.string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "gap_grf.mot"));
  CHECK(contains(r.err, "'ground_force_px'"));

  // A NaN in a column no applied force uses is harmless: a third plate's columns.
  io::Table extra = grf;
  extra.labels.push_back("2_ground_force_vy");
  extra.values.conservativeResize(Eigen::NoChange, extra.values.cols() + 1);
  extra.values.col(extra.values.cols() - 1).setConstant(std::numeric_limits<double>::quiet_NaN());
  const trial::GroundReactions ok(loads, extra, model);
  CHECK(ok.wrench(1, 0.9).force_G.allFinite());

  // An empty cell is a short row: the reader names its line.
  std::string empty_cell = slurp(kGrf);
  const std::size_t at = empty_cell.find("\n0.7017\t");
  REQUIRE(at != std::string::npos);
  const std::size_t end = empty_cell.find('\n', at + 1);
  empty_cell.replace(at, end - at, "\n0.7017\t0\t0");
  const std::string short_mot = (dir / "short_row.mot").string();
  std::ofstream(short_mot) << empty_cell;
  try {
    io::read_storage(short_mot);
    FAIL("a short row was accepted");
  } catch (const io::FileError& e) {
    CHECK(contains(e.what(), "short_row.mot:9:"));  // header 6 lines, labels line 7, first row 8
  }
}

TEST_CASE("Ground reactions coarser than the kinematics: 60 Hz GRF with CMC kinematics at ~400 Hz", "[iaa][robust]") {
  // PROVENANCE (v4): GRF resampled at 60 Hz, 601 rows over 0–10 s; CMC kinematics 348 rows over
  // 0.73–1.589 s (non-uniform), degrees.
  const Model<double> model = io::read_osim(kV4 + "subject02_RRA_Adjusted.osim").model;
  const trial::GroundReactions loads = trial::GroundReactions::read(kV4 + "External_Loads.xml", model);
  CHECK(loads.rows() == 601);
  CHECK(loads.mean_rate() == Approx(60.0));
  const trial::TrialKinematics kin = trial::kinematics_from_coordinates(model, io::read_storage(kV4 + "subject02_Kinematics_q.sto"));
  REQUIRE(kin.time.size() == 348);
  const std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                          contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l")};
  trial::TrialOptions options;
  const std::vector<Eigen::Index> rows = trial::select_frames(kin.time, 0.73, 1.589, 4);
  const trial::TrialResult result = trial::analyze_trial(model, kin, rows, contacts, &loads, nullptr, options);
  CHECK(result.frames.size() == rows.size());
  CHECK(contains(result.sampling, "kinematics 348 rows over [0.73, 1.589] s"));
  CHECK(contains(result.sampling, "ground reactions 601 rows over [0, 10] s (mean 60 Hz)"));
  for (const char* name : {"superposition_qdd", "superposition_com", "superposition_reactions", "com_two_way", "gravity_in_flight"}) {
    CAPTURE(name, trial::format_check(result.checks.get(name)));
    CHECK(result.checks.get(name).passed);
  }
  // Between two 60 Hz samples the load is interpolated, not held: 1/3 of the way from one to the next
  // it is neither of them (the left vertical force changes fast in stance).
  const double t = loads.first_time() + 55.0 / 60.0 + 1.0 / 180.0;
  const double a = loads.wrench(1, t - 1.0 / 180.0).force_G.y(), b = loads.wrench(1, t + 2.0 / 180.0).force_G.y();
  const double mid = loads.wrench(1, t).force_G.y();
  CHECK(mid != a);
  CHECK(mid != b);
}

TEST_CASE("Time ranges outside the data are errors naming the requested and the available ranges", "[iaa][robust]") {
  const std::vector<double> t = {0.74, 0.8, 0.9, 1.02};
  CHECK_NOTHROW(trial::require_time_range(t, 0.74, 1.02, "x.sto"));
  CHECK_NOTHROW(trial::require_time_range(t, 0.74 - 1e-7, 1.02 + 1e-7, "x.sto"));  // within kTimeRangeTolerance
  CHECK_NOTHROW(trial::require_time_range(t, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), "x.sto"));
  for (const auto& [t0, t1] : {std::pair<double, double>{0.5, 1.0}, {0.8, 1.1}, {1.5, 2.0}, {0.0, 0.5}}) {
    CAPTURE(t0, t1);
    try {
      trial::require_time_range(t, t0, t1, "x.sto");
      FAIL("accepted");
    } catch (const std::invalid_argument& e) {
      CHECK(contains(e.what(), "x.sto"));
      CHECK(contains(e.what(), stance::detail::concat("[", t0, ", ", t1, "] s")));
      CHECK(contains(e.what(), "[0.74, 1.02] s"));
    }
  }
  CHECK_THROWS_AS(trial::require_time_range(t, 1.0, 0.9, "x.sto"), std::invalid_argument);
  CHECK_THROWS_AS(trial::require_time_range(t, std::nan(""), 0.9, "x.sto"), std::invalid_argument);

  // The command: --t0 before the states' first row (0.74 s, PROVENANCE) is exit code 1, not a clamp.
  const std::filesystem::path dir = scratch_folder("trial_checks_ranges");
  ToolRun r = run_stance_iaa(
      {"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kStates, "--t0", "0.5", "--out", dir.string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "subject02_running_CMC_states_at_IAA_times.sto"));
  CHECK(contains(r.err, "[0.5, 1.02] s"));
  CHECK(contains(r.err, "[0.74, 1.02] s"));
  r = run_stance_compare({"--model", kModel, "--loads", kLoads, "--coordinates", kArmsIk, "--t0", "0.72",
                          "--t1", "12", "--models", "rolling"});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "subject02_running_arms_ik.mot"));
  CHECK(contains(r.err, "[0, 9.983] s"));  // PROVENANCE: IK 0–9.983 s

  // Frames outside the ground reaction data (0.70–1.43 s): the IK table covers 0–9.983 s.
  const Model<double> model = io::read_osim(kModel).model;
  const trial::GroundReactions loads = trial::GroundReactions::read(kLoads, model);
  const trial::TrialKinematics kin = trial::kinematics_from_coordinates(model, io::read_storage(kArmsIk));
  const std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                          contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l")};
  trial::TrialOptions options;
  try {
    trial::analyze_trial(model, kin, trial::select_frames(kin.time, 0.5, 1.0, 1), contacts, &loads, nullptr, options);
    FAIL("frames outside the ground reaction data were accepted");
  } catch (const io::FileError& e) {
    CHECK(contains(e.what(), "subject02_grf_HiFreq.mot"));
    CHECK(contains(e.what(), "[0.7, 1.43] s"));
    CHECK(contains(e.what(), "subject02_running_arms_ik.mot"));
    CHECK(contains(e.what(), "the first at t = 0.5 s"));
  }
  r = run_stance_iaa({"--model", kModel, "--coordinates", kArmsIk, "--loads", kLoads, "--t0", "0.5", "--t1",
                      "1.0", "--out", dir.string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "outside the ground reaction data's time range [0.7, 1.43] s"));
}

TEST_CASE("A positions-only table given as states is refused, pointing at the coordinates input", "[iaa][trial][input]") {
  // OpenSim's _Kinematics_q.sto and an IK .mot label one quantity per coordinate by its bare name, the
  // way a _Kinematics_u.sto labels speeds: read as states, their positions would become speeds.
  const io::OsimModel v4 = io::read_osim(data_path("running_hamner2010_subject02_v4/subject02_RRA_Adjusted.osim"));
  const std::string q_file = data_path("running_hamner2010_subject02_v4/subject02_Kinematics_q.sto");
  const io::Table q = io::read_storage(q_file);
  CHECK_FALSE(io::has_speed_columns(v4.model, q));
  CHECK_THROWS_WITH(trial::kinematics_from_states(v4.model, q),
                    Catch::Contains("subject02_Kinematics_q.sto") && Catch::Contains("needs the speeds") &&
                        Catch::Contains("'pelvis_tilt_u'") && Catch::Contains("--coordinates"));
  const io::OsimModel v2 = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  CHECK_THROWS_WITH(trial::kinematics_from_states(v2.model, io::read_storage(kIaaDir + "subject02_running_arms_ik.mot")),
                    Catch::Contains("subject02_running_arms_ik.mot") && Catch::Contains("needs the speeds"));
  // A real states table passes; so do its coordinates read as coordinates.
  const io::Table states = io::read_storage(kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto");
  CHECK(io::has_speed_columns(v2.model, states));
  CHECK(trial::kinematics_from_states(v2.model, states).u.rows() == 36);
  CHECK(trial::kinematics_from_coordinates(v4.model, q).u.rows() == static_cast<Eigen::Index>(q.time.size()));
}
