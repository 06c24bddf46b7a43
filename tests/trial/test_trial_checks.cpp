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

#include "support/double_pendulum.hpp"
#include "support/tool_runs.hpp"

#include <catch2/catch.hpp>

#include <array>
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
  // Without actuators or muscles, 'total' holds only gravity and the velocity terms: its mass centre
  // is near free fall in stance, which the physical check and the reaction check catch (the first
  // failure in the fixed order), while the identities and the CoP still hold.
  CHECK_FALSE(checks.passed());
  REQUIRE(checks.first_failure() != nullptr);
  CHECK(checks.first_failure()->name == "com_vs_measured");
  const trial::TrialCheck& physical = checks.get("com_vs_measured");
  CHECK(physical.applicable);
  CHECK(physical.tolerance == 6.5);
  CHECK(physical.value > 10.0);  // ≈ g: the measured loads carry the body, the total has none of them
  CHECK(contains(physical.detail, "over 32 of 36 frames with a loaded contact"));
  CHECK(contains(physical.detail, "worst Y "));
  CHECK_FALSE(checks.get("reaction_vs_measured(left)").passed);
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
  CHECK(reaction.tolerance == 0.7);
  CHECK(reaction.unit == "BW");
  CHECK(contains(reaction.detail, "over 32 loaded frames"));
  const trial::TrialCheck& sign = checks.get("reaction_sign(left)");
  CHECK(sign.applicable);
  CHECK(sign.tolerance == 0.5);
  CHECK(contains(sign.detail, "of 32 loaded frames"));
  CHECK_FALSE(checks.get("reaction_sign(right)").applicable);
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
  trial::TrialResult good = r.run(loads);
  // The bare trial's total lacks every actuator and muscle (see above): give it the measured loads'
  // mass centre and reactions, so that every check passes and each section breaks one thing.
  const double mass = model.total_mass();
  for (trial::TrialFrame& f : good.frames) {
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
    for (std::size_t c = 0; c < f.inputs.size(); ++c) {
      force += f.inputs[c].force_G;
      if (f.activation.contacts[c].loaded) f.result.reactions[c].block<3, 1>(3, 0) = f.inputs[c].force_G;
    }
    if (f.activation.contacts[0].loaded || f.activation.contacts[1].loaded)
      f.result.com.col(0) = force / mass + model.gravity();
  }
  good.checks = trial::evaluate_checks(model, good);
  REQUIRE(good.checks.passed());
  CHECK(good.checks.get("com_vs_measured").value <= 1e-12);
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
    // The simulated force equal to the measured one: no wrong sign, no difference.
    const trial::TrialChecks same = trial::evaluate_checks(model, good);
    CHECK(same.get("reaction_vs_measured(left)").value == 0.0);
    CHECK(contains(same.get("reaction_vs_measured(left)").detail, "RMS 0 N"));
    CHECK(same.get("reaction_sign(left)").value == 0.0);
    trial::TrialResult opposite = good, scaled = good;
    double peak = 0.0, sum_sq = 0.0;
    int loaded = 0;
    for (std::size_t i = 0; i < good.frames.size(); ++i) {
      const Eigen::Vector3d& measured = good.frames[i].inputs[1].force_G;
      opposite.frames[i].result.reactions[1].block<3, 1>(3, 0) = -measured;
      scaled.frames[i].result.reactions[1].block<3, 1>(3, 0) = 0.1 * measured;
      if (!good.frames[i].activation.contacts[1].loaded) continue;
      peak = std::max(peak, measured.norm());
      sum_sq += measured.squaredNorm();
      ++loaded;
    }
    // Pulling instead of pushing in every loaded frame: a gross mismatch, of sign and of size.
    const trial::TrialChecks bad = trial::evaluate_checks(model, opposite);
    CHECK_FALSE(bad.get("reaction_sign(left)").passed);
    CHECK(bad.get("reaction_sign(left)").value == 1.0);
    CHECK(contains(bad.get("reaction_sign(left)").detail, "32 of 32 loaded frames with the wrong vertical sign"));
    CHECK_FALSE(bad.get("reaction_vs_measured(left)").passed);
    // The largest difference is twice the largest measured force: PROVENANCE's peak ≈ 1548 N ≈ 2.4 BW.
    std::ostringstream max;
    max << std::setprecision(4) << "max " << 2 * peak << " N";
    CHECK(contains(bad.get("reaction_vs_measured(left)").detail, max.str()));
    CHECK(bad.get("reaction_vs_measured(left)").worst_time == bad.get("reaction_sign(left)").worst_time);
    CHECK(peak == Approx(1548).margin(10));
    // A tenth of the measured force with the right sign: the sign test passes, the size test does not.
    // RMS |0.9 F| over the loaded frames, in body weights (the bare trial's 'total' did the same, 1.47 BW).
    const trial::TrialChecks small = trial::evaluate_checks(model, scaled);
    CHECK(small.get("reaction_sign(left)").passed);
    const trial::TrialCheck& size = small.get("reaction_vs_measured(left)");
    CHECK_FALSE(size.passed);
    CHECK(size.value == Approx(0.9 * std::sqrt(sum_sq / loaded) / (mass * model.gravity().norm())).epsilon(1e-12));
    CHECK(size.value > 0.7);
  }
  SECTION("the physical check: the total's mass centre against the measured loads") {
    // Every loaded frame 6.4 m/s² below the measured loads' acceleration passes, 6.6 fails (tolerance
    // 6.5, RMS); the worst frame and component are the one pushed furthest.
    trial::TrialResult low = good, lower = good;
    for (std::size_t i = 0; i < good.frames.size(); ++i) {
      low.frames[i].result.com(1, 0) -= 6.4;
      lower.frames[i].result.com(1, 0) -= 6.6;
    }
    lower.frames[18].result.com(2, 0) += 8.0;
    const trial::TrialCheck pass = trial::evaluate_checks(model, low).get("com_vs_measured");
    CHECK(pass.passed);
    CHECK(pass.value == Approx(6.4).epsilon(1e-9));
    const trial::TrialCheck fail = trial::evaluate_checks(model, lower).get("com_vs_measured");
    CHECK_FALSE(fail.passed);
    CHECK(fail.worst_time == good.frames[18].time);
    CHECK(contains(fail.detail, "worst Z 8 m/s^2 (total - measured)"));
    CHECK(contains(fail.detail, "RMS X 0, Y 6.6, Z 1.41"));  // 8 / √32 = 1.414
    // Frames without a loaded contact (flight) are not compared.
    trial::TrialResult flight = good;
    flight.frames[0].result.com(1, 0) += 100.0;
    REQUIRE_FALSE(flight.frames[0].activation.contacts[1].loaded);
    CHECK(trial::evaluate_checks(model, flight).get("com_vs_measured").value <= 1e-12);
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
  // The bare trial's total lacks the muscles and actuators: the physical check fails first.
  CHECK_THROWS_WITH(r.run(loads, options), Catch::Contains("trial check 'com_vs_measured' failed"));
  // Without the force checks (their tolerances infinite) the rest of the real trial passes.
  options.checks.com_measured_tolerance = std::numeric_limits<double>::infinity();
  options.checks.reaction_rms_tolerance = std::numeric_limits<double>::infinity();
  CHECK_NOTHROW(r.run(loads, options));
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
  // The CMC states without their muscle states: the running model's 92 muscles are not computed, so
  // its 'total' lacks them, and the physical check and the reaction check fail (reported, without
  // --strict); every other check passes.
  const auto line_of = [](const std::string& text, const std::string& start) {
    const std::size_t at = text.find(start);
    return at == std::string::npos ? std::string() : text.substr(at, text.find('\n', at) - at);
  };
  const auto without_muscle_states = [&dir](const std::string& file, const std::string& name) {
    const io::Table all = io::read_storage(file);
    io::Table kept = all;
    kept.labels.clear();
    std::vector<Eigen::Index> columns;
    for (std::size_t c = 0; c < all.labels.size(); ++c) {
      const std::string& l = all.labels[c];
      if (l.find(".activation") != std::string::npos || l.find(".fiber_length") != std::string::npos) continue;
      kept.labels.push_back(l);
      columns.push_back(static_cast<Eigen::Index>(c));
    }
    kept.values.resize(all.rows(), static_cast<Eigen::Index>(columns.size()));
    for (std::size_t k = 0; k < columns.size(); ++k) kept.values.col(static_cast<Eigen::Index>(k)) = all.values.col(columns[k]);
    const std::string path = (dir / name).string();
    io::write_storage(path, kept);
    return path;
  };
  const std::string kinematics_only = without_muscle_states(kStates, "running_states_without_muscles.sto");
  ToolRun r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kinematics_only, "--step-interval",
                              "1", "--out", dir.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  for (const char* line : {"check superposition_qdd: ", "check superposition_com: ", "check superposition_reactions: ",
                           "check com_two_way: ", "check gravity_in_flight: ", "check reaction_sign(left_foot_contact): ",
                           "check cop_on_foot(left_foot_contact): "})
    CHECK(contains(line_of(r.out, line), ", ok"));
  CHECK(contains(r.out, "sampling: kinematics 36 rows"));
  // PROVENANCE (measured with this setup): 14.3 m/s² RMS, Y 14.2; the foot carries 1.47 BW too little.
  const std::string physical = line_of(r.out, "check com_vs_measured: ");
  CHECK(contains(physical, "check com_vs_measured: 14.3 m/s^2, tolerance 6.5 m/s^2, FAILED"));
  CHECK(contains(physical, "RMS X 2.08, Y 14.2, Z 0.344 m/s^2 over 32 of 36 frames with a loaded contact"));
  CHECK(contains(line_of(r.out, "check reaction_vs_measured(left_foot_contact): "), "1.47 BW, tolerance 0.7 BW, FAILED"));
  CHECK(contains(r.out, "warning: 'total' lacks the forces of 92 muscles"));
  // The checks, the sampling and the measured column are in the output headers too.
  const std::string header = slurp((dir / "subject02_running_arms_InducedAccelerations_center_of_mass.sto").string());
  CHECK(contains(header, "check gravity_in_flight"));
  CHECK(contains(header, "check com_vs_measured: 14.3 m/s^2, tolerance 6.5 m/s^2, FAILED"));
  CHECK(contains(header, "sampling: kinematics 36 rows"));
  CHECK(contains(header, "time\ttotal_X\ttotal_Y\ttotal_Z\tmeasured_X\tmeasured_Y\tmeasured_Z\tFX_X"));
  // --strict refuses it, naming the check (files are not written then).
  r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kinematics_only, "--step-interval", "1",
                      "--out", (dir / "strict").string(), "--strict"});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "stance-iaa: trial check 'com_vs_measured' failed: "));
  CHECK(contains(r.out, "warning: 'total' lacks the forces of 92 muscles"));
  CHECK_FALSE(std::filesystem::exists(dir / "strict"));
  // With the muscle states, every muscle is computed and 'total' is complete: both checks pass, the
  // mass centre 2.65 m/s² RMS from the measured reaction's (the data's own dynamic inconsistency and
  // the rolling feet), the foot 0.27 BW.
  r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kStates, "--step-interval", "1",
                      "--out", (dir / "muscles").string(), "--strict"});
  CHECK(r.code == 0);
  CHECK(contains(line_of(r.out, "check com_vs_measured: "), "2.65 m/s^2, tolerance 6.5 m/s^2, ok"));
  CHECK(contains(line_of(r.out, "check reaction_vs_measured(left_foot_contact): "), "0.27 BW, tolerance 0.7 BW, ok"));
  CHECK_FALSE(contains(r.out, "'total' lacks"));
  // The gait2354 walking setup: without its muscle states, the vertical RMS error of a total that
  // lacks the muscles; with them (the setup's own states), the total follows the measured reaction.
  const std::string walking = data_path("walking_gait2354_subject01/");
  r = run_stance_iaa({"--setup", walking + "subject01_Setup_IAA.xml", "--states",
                      without_muscle_states(walking + "subject01_walk1_states.sto", "walking_states_without_muscles.sto"),
                      "--out", (dir / "walking").string()});
  CHECK(r.code == 0);
  CHECK(contains(line_of(r.out, "check com_vs_measured: "), "8.78 m/s^2, tolerance 6.5 m/s^2, FAILED"));
  CHECK(contains(line_of(r.out, "check com_vs_measured: "), "RMS X 0.439, Y 8.75, Z 0.518 m/s^2 over 42 of 42 frames"));
  CHECK(contains(line_of(r.out, "check reaction_vs_measured(right_foot_contact): "), "0.889 BW, tolerance 0.7 BW, FAILED"));
  r = run_stance_iaa({"--setup", walking + "subject01_Setup_IAA.xml", "--out", (dir / "walking_muscles").string(), "--strict"});
  CHECK(r.code == 0);
  CHECK(contains(line_of(r.out, "check com_vs_measured: "), "0.14 m/s^2, tolerance 6.5 m/s^2, ok"));
  CHECK(contains(line_of(r.out, "check reaction_vs_measured(right_foot_contact): "), "0.0172 BW, tolerance 0.7 BW, ok"));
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

namespace {

/// OpenSim's double pendulum (tests/support/double_pendulum.hpp) hung from a 2 kg base that moves
/// freely (a Free joint to ground), so that the model's root translates and the measured load on the
/// base is every external force but gravity.
Model<double> floating_pendulum() {
  ModelBuilder<double> builder("floating_pendulum");
  builder.add_body("base", "ground", Joint<double>::free("base_free", {"b_rx", "b_ry", "b_rz", "b_tx", "b_ty", "b_tz"}),
                   MassProperties<double>::from_moments(2.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1));
  const MassProperties<double> point(1.0, Eigen::Vector3d(0, -0.5, 0), Eigen::Matrix3d::Zero());
  builder.add_body("link1", "base", Joint<double>::pin("pin1", "q1"), point);
  builder.add_body("link2", "link1", Joint<double>::pin("pin2", "q2"), point,
                   Transform<double>(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.5, 0)));
  return builder.build();
}

/// The force the ground must apply to the base at its origin to hold it still while the pendulum
/// swings with torques τ at (q, u), from the pendulum's Lagrange equations and the point masses'
/// accelerations in closed form: Σ m_i a_i − m_total g (N, ground axes).
Eigen::Vector3d holding_force(const Eigen::Vector2d& q, const Eigen::Vector2d& u, const Eigen::Vector2d& tau) {
  constexpr double l = 0.5, g = 9.80665, m_total = 4.0;
  const stance::testing::PendulumTerms terms(q, u);
  const Eigen::Vector2d qdd = terms.M.ldlt().solve(tau + terms.V + terms.G);
  const double a = q(0), b = q(0) + q(1), wa = u(0), wb = u(0) + u(1), aa = qdd(0), ab = qdd(0) + qdd(1);
  // p1 = l (sin a, −cos a), p2 = p1 + l (sin b, −cos b), both 1 kg.
  const Eigen::Vector3d a1(l * (aa * std::cos(a) - wa * wa * std::sin(a)), l * (aa * std::sin(a) + wa * wa * std::cos(a)), 0.0);
  const Eigen::Vector3d a2 = a1 + Eigen::Vector3d(l * (ab * std::cos(b) - wb * wb * std::sin(b)),
                                                  l * (ab * std::sin(b) + wb * wb * std::cos(b)), 0.0);
  return a1 + a2 + Eigen::Vector3d(0.0, m_total * g, 0.0);
}

struct FloatingPendulumRun {
  Model<double> model = floating_pendulum();
  trial::TrialKinematics kin;
  io::Table grf;
  io::ExternalLoads loads;

  /// Six frames of swinging pendulum states; the measured load is the holding force under both
  /// torques (0.75 and 0.5 N·m, as OpenSim's pendulum setup), at the base's origin.
  FloatingPendulumRun() {
    const std::vector<std::array<double, 4>> states = {{-0.78, -1.05, 0.0, 0.0},  {-0.62, -0.89, 1.35, 2.21},
                                                       {-0.49, -0.14, 0.10, 7.60}, {-0.22, 0.66, 3.88, 0.54},
                                                       {0.31, 0.42, 1.20, -3.10},  {0.55, -0.20, -0.80, -5.00}};
    kin.description = "floating pendulum, built in code";
    kin.q = Eigen::MatrixXd::Zero(6, model.nq());
    kin.u = Eigen::MatrixXd::Zero(6, model.nq());
    grf.labels = {"f_vx", "f_vy", "f_vz", "f_px", "f_py", "f_pz"};
    grf.values = Eigen::MatrixXd::Zero(6, 6);
    const int q1 = model.coordinate_index("q1"), q2 = model.coordinate_index("q2");
    for (std::size_t i = 0; i < states.size(); ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      kin.time.push_back(0.01 * static_cast<double>(i));
      grf.time.push_back(kin.time.back());
      kin.q(r, q1) = states[i][0];
      kin.q(r, q2) = states[i][1];
      kin.u(r, q1) = states[i][2];
      kin.u(r, q2) = states[i][3];
      grf.values.row(r).head<3>() = holding_force(Eigen::Vector2d(states[i][0], states[i][1]),
                                                  Eigen::Vector2d(states[i][2], states[i][3]), Eigen::Vector2d(0.75, 0.5))
                                        .transpose();
    }
    io::ExternalForceSpec base;
    base.name = "holding_force";
    base.applied_to_body = "base";
    base.force_identifier = "f_v";
    base.point_identifier = "f_p";
    loads.file = "<floating pendulum loads built in code>";
    loads.forces = {base};
  }

  /// The analysis with the torques `torques` (a subset of Torq1 = 0.75, Torq2 = 0.5 N·m) as columns.
  trial::TrialResult run(const std::vector<std::string>& torques, const trial::TrialCheckOptions& checks = {}) const {
    trial::GroundReactionOptions linear;
    linear.interpolation = trial::GrfInterpolation::Linear;  // exact at the samples, which are the frame times
    const trial::GroundReactions measured(loads, grf, model, linear);
    const std::vector<contact::Contact<double>> contacts = {
        contact::Contact<double>::at_cop<contact::Weld>("base_contact", "base", contact::ActivationParameters{1.0, 0.65, 0.01})};
    trial::TrialOptions options;
    options.checks = checks;
    options.extra.names = torques;
    const int q1 = model.coordinate_index("q1"), q2 = model.coordinate_index("q2");
    options.extra.forces = [torques, q1, q2](double, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) {
      for (std::size_t k = 0; k < torques.size(); ++k) {
        const Eigen::Index j = static_cast<Eigen::Index>(k);
        if (torques[k] == "Torq1") F(q1, j) = 0.75;
        if (torques[k] == "Torq2") F(q2, j) = 0.5;
      }
    };
    return trial::analyze_trial(model, kin, trial::select_frames(kin.time, 0.0, 0.05, 1), contacts, &measured, nullptr, options);
  }
};

}  // namespace

TEST_CASE("The physical check: a complete total meets the measured loads exactly, an incomplete one does not", "[iaa][checks]") {
  const FloatingPendulumRun p;
  const trial::TrialResult complete = p.run({"Torq1", "Torq2"});
  REQUIRE(complete.frames.size() == 6);
  REQUIRE(complete.two_way_applicable);
  INFO(trial::format_check(complete.checks.get("com_vs_measured")));
  // The engine's weld holds the base, and its total mass-centre acceleration is the measured load's
  // (Σ F)/m + g. Both sides are sums of terms below 50 m/s² computed by different routes (the
  // engine's constrained solve, the Lagrange equations in closed form): they agree to rounding,
  // ~1e-14; 1e-9 leaves 1e5 for the condition of the 8-coordinate M, and a dropped torque moves the
  // mass centre by ~0.1 m/s² (below).
  const trial::TrialCheck& physical = complete.checks.get("com_vs_measured");
  CHECK(physical.applicable);
  CHECK(physical.passed);
  CHECK(physical.value <= 1e-9);
  CHECK(contains(physical.detail, "over 6 of 6 frames with a loaded contact"));
  const trial::TrialCheck& reaction = complete.checks.get("reaction_vs_measured(base_contact)");
  CHECK(reaction.passed);
  CHECK(reaction.value <= 1e-9);  // BW (39.2 N): the weld's force is the holding force itself
  CHECK(complete.checks.passed());

  // Torq2 missing from the analysis while the measured loads were made with it: the total's mass
  // centre is off by what Torq2 does to it. The default tolerance (6.5 m/s², for real data) does not
  // resolve a 0.5 N·m torque on a 4 kg system; a tolerance at this exact data's 1e-9 does.
  const trial::TrialResult incomplete = p.run({"Torq1"});
  const trial::TrialCheck& off = incomplete.checks.get("com_vs_measured");
  CHECK(off.passed);
  CHECK(off.value > 1e-2);
  trial::TrialCheckOptions exact;
  exact.com_measured_tolerance = 1e-9;
  exact.reaction_rms_tolerance = 1e-9;
  const trial::TrialResult strict = p.run({"Torq1"}, exact);
  CHECK_FALSE(strict.checks.get("com_vs_measured").passed);
  CHECK_FALSE(strict.checks.get("reaction_vs_measured(base_contact)").passed);
  CHECK(p.run({"Torq1", "Torq2"}, exact).checks.passed());

  // The measured column of the mass-centre file is (Σ F)/m + g, beside 'total'.
  const std::filesystem::path dir = scratch_folder("trial_checks_floating_pendulum");
  trial::OutputOptions o;
  o.directory = dir.string();
  o.name = "pendulum";
  o.constraint_reactions = true;
  trial::write_iaa_outputs(complete, p.model, o);
  const io::Table com = io::read_storage((dir / "pendulum_InducedAccelerations_center_of_mass.sto").string());
  REQUIRE(com.labels.size() == 3 * (complete.contributors.size() + 1));
  CHECK(com.labels[3] == "measured_X");
  CHECK(com.labels[5] == "measured_Z");
  for (Eigen::Index row = 0; row < 6; ++row) {
    const Eigen::Vector3d F = p.grf.values.row(row).head<3>().transpose();
    const Eigen::Vector3d expected = F / 4.0 + p.model.gravity();
    for (int a = 0; a < 3; ++a) {
      CAPTURE(row, a);
      CHECK(com.values(row, 3 + a) == Approx(expected(a)).margin(1e-13));
      CHECK(com.values(row, a) == Approx(expected(a)).margin(1e-9));  // total_X…: the same, to the check's 1e-9
    }
  }
  // The reactions' measured columns: the measured force at the CoP beside total's.
  const io::Table reactions = io::read_storage((dir / "pendulum_InducedAccelerations_induced_constraint_reactions.sto").string());
  REQUIRE(reactions.labels.size() == 6 * (complete.contributors.size() + 1));
  CHECK(reactions.labels[6] == "measured_base_contact_Fx");
  for (Eigen::Index row = 0; row < 6; ++row) {
    CHECK(reactions.values(row, reactions.column("measured_base_contact_Fy")) == p.grf.values(row, 1));
    CHECK(reactions.values(row, reactions.column("measured_base_contact_Mz")) == 0.0);  // no torque columns
    CHECK(reactions.values(row, reactions.column("total_base_contact_Fy")) == Approx(p.grf.values(row, 1)).margin(1e-9));
  }
}

namespace {

/// OpenSim's pendulum setup with its files named by absolute path, `edit` applied to its text, and
/// the controls file `controls` (kIaaDir's pendulum_controls.xml by default); returns its path.
std::string pendulum_setup(const std::filesystem::path& dir, const std::string& name,
                           const std::vector<std::pair<std::string, std::string>>& edits,
                           const std::string& controls = kIaaDir + "pendulum_controls.xml") {
  std::string xml = slurp(kIaaDir + "double_pendulum_Setup_IAA.xml");
  replace_all(xml, "<model_file> double_pendulum.osim", "<model_file> " + kIaaDir + "double_pendulum.osim");
  replace_all(xml, "<states_file> double_pendulum_states.sto", "<states_file> " + kIaaDir + "double_pendulum_states.sto");
  replace_all(xml, "<controls_file> pendulum_controls.xml", "<controls_file> " + controls);
  for (const auto& [from, to] : edits) {
    REQUIRE(xml.find(from) != std::string::npos);
    replace_all(xml, from, to);
  }
  const std::string path = (dir / (name + ".xml")).string();
  std::ofstream(path) << xml;
  return path;
}

/// The pendulum's q̈ from a torque τ on coordinate `i` alone at a states row, in closed form: M⁻¹ e_i τ.
Eigen::Vector2d pendulum_qdd(const io::Table& states, Eigen::Index row, int i, double tau) {
  const Eigen::Vector2d q(states.values(row, states.column("q1")), states.values(row, states.column("q2")));
  const Eigen::Vector2d u(states.values(row, states.column("q1_u")), states.values(row, states.column("q2_u")));
  return stance::testing::PendulumTerms(q, u).M.ldlt().solve(Eigen::Vector2d::Unit(i) * tau);
}

}  // namespace

TEST_CASE("enable_controller false: OpenSim's controls under --policy opensim, zero actuators warned under paper", "[iaa][trial][input]") {
  // OpenSim 4.x's ControlSetController enables itself when its controls file loads (2.x's
  // enable_controller is not read) and the AnalyzeTool enables every controller each frame: the
  // controls drive the actuators. --policy paper honours the flag, which leaves every actuator at 0.
  const std::filesystem::path dir = scratch_folder("trial_checks_controller_off");
  const std::string setup = pendulum_setup(dir, "off", {{"<enable_controller> true", "<enable_controller> false"}});
  const io::Table states = io::read_storage(kIaaDir + "double_pendulum_states.sto");
  ToolRun r = run_stance_iaa({"--setup", setup, "--format", "stance", "--out", (dir / "opensim").string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK(contains(r.out, "note: the setup's ControlSetController '' (" + setup + ":69) is disabled (enable_controller false): "
                        "OpenSim 4.x enables a ControlSetController whose controls file loads"));
  CHECK_FALSE(contains(r.out, "warning:"));
  io::Table q1 = io::read_storage((dir / "opensim" / "double_pendulum_InducedAccelerations_q1.sto").string());
  const std::string header = slurp((dir / "opensim" / "double_pendulum_InducedAccelerations_q1.sto").string());
  CHECK(contains(header, "controls: the setup's ControlSetController ''"));
  // Torq1's column is the closed form M⁻¹ e1 × 0.75 N·m at every frame (the states' q, u, in rad).
  // M's condition is ~20 and the numbers read back exactly: rounding only, 1e-12.
  for (Eigen::Index row : {Eigen::Index(0), Eigen::Index(20), q1.rows() - 1}) {
    CAPTURE(row);
    CHECK(q1.values(row, q1.column("Torq1")) == Approx(pendulum_qdd(states, row, 0, 0.75)(0)).epsilon(1e-12));
  }

  r = run_stance_iaa({"--setup", setup, "--format", "stance", "--policy", "paper", "--out", (dir / "paper").string()});
  REQUIRE(r.code == 0);
  const std::string warning = "warning: the setup's ControlSetController '' (" + setup +
                              ":69) is disabled (enable_controller false), and --policy paper honours that: every actuator "
                              "contributes 0";
  CHECK(contains(r.out, warning));
  q1 = io::read_storage((dir / "paper" / "double_pendulum_InducedAccelerations_q1.sto").string());
  CHECK(q1.values.col(q1.column("Torq1")).cwiseAbs().maxCoeff() == 0.0);
  CHECK(q1.values.col(q1.column("Torq2")).cwiseAbs().maxCoeff() == 0.0);
  CHECK(contains(slurp((dir / "paper" / "double_pendulum_InducedAccelerations_q1.sto").string()),
                 "warning: the setup's ControlSetController ''"));
  // --strict: an error at the controller's line, before any file.
  r = run_stance_iaa({"--setup", setup, "--policy", "paper", "--strict", "--out", (dir / "strict").string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "stance-iaa: " + setup + ":69: --strict: the setup's ControlSetController"));
  CHECK_FALSE(std::filesystem::exists(dir / "strict"));
  // No controls at all (the controller removed): the same fallback, warned, refused by --strict.
  const std::string none = pendulum_setup(dir, "none", {{"<controls_file> " + kIaaDir + "pendulum_controls.xml", "<controls_file>"}});
  r = run_stance_iaa({"--setup", none, "--out", (dir / "none").string()});
  CHECK(r.code == 0);
  CHECK(contains(r.out, "warning: 2 actuators and no controls file (--controls or the setup's ControlSetController): every "
                        "actuator contributes 0"));
  r = run_stance_iaa({"--setup", none, "--strict", "--out", (dir / "none_strict").string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "--strict: 2 actuators and no controls file"));
}

TEST_CASE("Controls that end before the analysed frames: extended or held as ControlLinear does, and said so", "[iaa][trial][input]") {
  // Torq1 rises from 0.75 at 0 s to 1 at 1 s (extrapolate true: the line goes on, 0.75 + 0.25 t);
  // Torq2 falls from 0.5 to 0.25 with use_steps (held at 0.25 after its last node). The pendulum's
  // frames run to 2 s.
  const std::filesystem::path dir = scratch_folder("trial_checks_short_controls");
  std::string controls = slurp(kIaaDir + "pendulum_controls.xml");
  const std::size_t torq2 = controls.find("<ControlLinear name=\"Torq2\">");
  REQUIRE(torq2 != std::string::npos);
  std::string first = controls.substr(0, torq2), second = controls.substr(torq2);
  replace_all(first, "<t>       2.00000000 </t>\n\t\t\t\t\t\t<value>       0.75000000 </value>",
              "<t>       1.00000000 </t>\n\t\t\t\t\t\t<value>       1.00000000 </value>");
  replace_all(second, "<extrapolate> true </extrapolate>", "<extrapolate> true </extrapolate>\n\t\t\t\t<use_steps> true </use_steps>");
  replace_all(second, "<t>       2.00000000 </t>\n\t\t\t\t\t\t<value>       0.50000000 </value>",
              "<t>       1.00000000 </t>\n\t\t\t\t\t\t<value>       0.25000000 </value>");
  const std::string short_controls = (dir / "short_controls.xml").string();
  std::ofstream(short_controls) << first + second;
  const io::ControlSet read = io::read_controls(short_controls);
  REQUIRE(read.controls.at(0).t.back() == 1.0);
  REQUIRE(read.controls.at(1).use_steps);
  REQUIRE(read.controls.at(1).t.back() == 1.0);

  const std::string setup = pendulum_setup(dir, "short", {}, short_controls);
  const io::Table states = io::read_storage(kIaaDir + "double_pendulum_states.sto");
  ToolRun r = run_stance_iaa({"--setup", setup, "--format", "stance", "--out", dir.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const double t_last = states.time.back();
  CHECK(contains(r.out, "warning: 2 of 2 actuators' controls (" + short_controls + ") do not cover the frames 0 to " +
                        stance::detail::concat(t_last) + " s (the first, 'Torq1' at line 5, has nodes over [0, 1] s): 1 "
                        "extended along the line through their two end nodes (extrapolate true), 1 held at their end "
                        "node's value (use_steps, or extrapolate false), as OpenSim's ControlLinear evaluates them"));
  const io::Table q1 = io::read_storage((dir / "double_pendulum_InducedAccelerations_q1.sto").string());
  const io::Table q2 = io::read_storage((dir / "double_pendulum_InducedAccelerations_q2.sto").string());
  CHECK(contains(slurp((dir / "double_pendulum_InducedAccelerations_q1.sto").string()), "do not cover the frames"));
  // The last frame, against the closed form with the controls OpenSim's rules give there (1e-12 as
  // above); holding Torq1 at 1 instead would be off by 0.25 (t_last − 1) ≈ 25 %.
  const Eigen::Index last = q1.rows() - 1;
  REQUIRE(q1.time.back() == t_last);
  CHECK(q1.values(last, q1.column("Torq1")) == Approx(pendulum_qdd(states, last, 0, 0.75 + 0.25 * t_last)(0)).epsilon(1e-12));
  CHECK(q2.values(last, q2.column("Torq2")) == Approx(pendulum_qdd(states, last, 1, 0.25)(1)).epsilon(1e-12));
  // --strict refuses it at the first such control's line.
  r = run_stance_iaa({"--setup", setup, "--strict", "--out", (dir / "strict").string()});
  CHECK(r.code == 1);
  CHECK(contains(r.err, "stance-iaa: " + short_controls + ":5:"));
  CHECK(contains(r.err, "--strict: 2 of 2 actuators' controls"));
}
