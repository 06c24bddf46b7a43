// Trial analysis and the stance-iaa command, on the bundled OpenSim IAA test inputs
// (data/running_hamner2010_subject02_iaa): the double pendulum against its closed form, the running
// trial's invariants, thread-count independence, actuator columns against finite differences of the
// kinematics, OpenSim's frame selection, and the command's messages for bad input.
//
// The command runs in-process (tools/programs.hpp): every check runs the same code as the binary.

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

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace stance;
using stance::testing::kIaaDir;
using stance::testing::kGravity;
using stance::testing::run_stance_iaa;
using stance::testing::scratch_folder;
using stance::testing::ToolRun;

namespace {

/// The double pendulum of the IAA set at row i of its states: two 1 kg point masses on 0.5 m links
/// (PROVENANCE), q1 absolute, q2 relative. Lagrange's equations: M = l² [[3 + 2c, 1 + c], [1 + c, 1]],
/// c = cos q2; V = l² s (2 u1 u2 + u2², −u1²), s = sin q2; G = −g l (2 sin q1 + sin(q1 + q2), sin(q1 + q2)).
struct Pendulum {
  Eigen::Matrix2d M;
  Eigen::Vector2d G, V;
  Eigen::Vector2d qdd(const Eigen::Vector2d& tau) const { return M.ldlt().solve(tau); }
};

Pendulum pendulum_at(const io::Table& states, Eigen::Index i) {
  const double l = 0.5;
  const double a = states.values(i, states.column("q1")), b = states.values(i, states.column("q2"));
  const double u1 = states.values(i, states.column("q1_u")), u2 = states.values(i, states.column("q2_u"));
  const double c = std::cos(b), s = std::sin(b);
  Pendulum p;
  p.M << (3 + 2 * c) * l * l, (1 + c) * l * l, (1 + c) * l * l, l * l;
  p.V = Eigen::Vector2d(l * l * s * (2 * u1 * u2 + u2 * u2), -l * l * s * u1 * u1);
  p.G = Eigen::Vector2d(-kGravity * l * (2 * std::sin(a) + std::sin(a + b)), -kGravity * l * std::sin(a + b));
  return p;
}

}  // namespace

TEST_CASE("stance-iaa on the double pendulum reproduces the closed-form contributions", "[iaa][tool]") {
  const std::filesystem::path out = scratch_folder("iaa_trial_pendulum");
  // Stance's format: numbers that read back exactly (a setup's default, OpenSim's, has 8 decimals).
  const ToolRun r =
      run_stance_iaa({"--setup", kIaaDir + "double_pendulum_Setup_IAA.xml", "--format", "stance", "--out", out.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);

  const io::Table states = io::read_storage(kIaaDir + "double_pendulum_states.sto");
  const io::Table q1 = io::read_storage((out / "double_pendulum_InducedAccelerations_q1.sto").string());
  const io::Table q2 = io::read_storage((out / "double_pendulum_InducedAccelerations_q2.sto").string());
  // The setup analyses every row (step_interval 1, 0–2 s covers the file); in_degrees is false.
  REQUIRE(q1.rows() == states.rows());
  REQUIRE(q2.rows() == states.rows());
  CHECK(q1.labels == std::vector<std::string>{"total", "Torq1", "Torq2", "gravity", "velocity"});
  CHECK_FALSE(io::angles_in_degrees(q1));

  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    CAPTURE(states.time[std::size_t(i)]);
    REQUIRE(q1.time[std::size_t(i)] == Approx(states.time[std::size_t(i)]).margin(1e-12));
    // Torq1 = 0.75 N·m on q1, Torq2 = 0.5 N·m on q2 (pendulum_controls.xml, optimal_force 1).
    const Pendulum p = pendulum_at(states, i);
    const std::vector<std::pair<std::string, Eigen::Vector2d>> expected = {
        {"Torq1", p.qdd(Eigen::Vector2d(0.75, 0.0))},
        {"Torq2", p.qdd(Eigen::Vector2d(0.0, 0.5))},
        {"gravity", p.qdd(p.G)},
        {"velocity", p.qdd(p.V)},
        {"total", p.qdd(Eigen::Vector2d(0.75, 0.5) + p.G + p.V)}};
    for (const auto& [name, qdd] : expected) {
      CAPTURE(name);
      // 1e-9: the files hold 17 significant digits; M⁻¹ here is 2 × 2 and well conditioned.
      CHECK(std::abs(q1.values(i, q1.column(name)) - qdd(0)) < 1e-9 * (1 + std::abs(qdd(0))));
      CHECK(std::abs(q2.values(i, q2.column(name)) - qdd(1)) < 1e-9 * (1 + std::abs(qdd(1))));
    }
  }
}

TEST_CASE("stance-iaa --contributors joint-moments on the double pendulum: each moment's closed form", "[iaa][tool]") {
  // Joint moments that vary linearly in time (so that the tool's linear interpolation is exact),
  // written as an inverse-dynamics storage: τ1 = 0.75 + 0.3 t, τ2 = 0.5 − 0.2 t (N·m).
  const std::filesystem::path out = scratch_folder("iaa_trial_pendulum_moments");
  const std::string moments = (out / "moments.sto").string();
  {
    std::ofstream f(moments);
    f << "Inverse Dynamics Generalized Forces\nversion=1\nnRows=3\nnColumns=3\ninDegrees=no\nendheader\n"
      << "time\tq1_moment\tq2_moment\n0\t0.75\t0.5\n1\t1.05\t0.3\n2\t1.35\t0.1\n";
  }
  const ToolRun r = run_stance_iaa({"--model", kIaaDir + "double_pendulum.osim", "--states", kIaaDir + "double_pendulum_states.sto",
                                    "--contributors", "joint-moments", "--forces", moments, "--report-coordinates", "all",
                                    "--in-degrees", "no", "--out", out.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("joint moments") != std::string::npos);
  const io::Table states = io::read_storage(kIaaDir + "double_pendulum_states.sto");
  const io::Table q1 = io::read_storage((out / "stance_InducedAccelerations_q1.sto").string());
  const io::Table q2 = io::read_storage((out / "stance_InducedAccelerations_q2.sto").string());
  REQUIRE(q1.rows() == states.rows());
  CHECK(q1.labels == std::vector<std::string>{"total", "q1_moment", "q2_moment", "gravity", "velocity"});
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    const double t = states.time[std::size_t(i)];
    CAPTURE(t);
    const Pendulum p = pendulum_at(states, i);
    const Eigen::Vector2d tau(0.75 + 0.3 * t, 0.5 - 0.2 * t);
    const std::vector<std::pair<std::string, Eigen::Vector2d>> expected = {
        {"q1_moment", p.qdd(Eigen::Vector2d(tau(0), 0.0))},
        {"q2_moment", p.qdd(Eigen::Vector2d(0.0, tau(1)))},
        {"gravity", p.qdd(p.G)},
        {"velocity", p.qdd(p.V)},
        {"total", p.qdd(tau + p.G + p.V)}};
    for (const auto& [name, qdd] : expected) {
      CAPTURE(name);
      CHECK(std::abs(q1.values(i, q1.column(name)) - qdd(0)) < 1e-9 * (1 + std::abs(qdd(0))));
      CHECK(std::abs(q2.values(i, q2.column(name)) - qdd(1)) < 1e-9 * (1 + std::abs(qdd(1))));
    }
  }
}

TEST_CASE("stance-iaa on the running set: 36 frames, gravity is g in flight, invariants hold", "[iaa][tool]") {
  const std::filesystem::path out = scratch_folder("iaa_trial_running");
  const ToolRun r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states",
                                    kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto", "--step-interval", "1", "--policy",
                                    "opensim", "--out", out.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("frames: 36") != std::string::npos);
  CHECK(r.out.find("92 muscle contributors computed natively") != std::string::npos);  // from the CMC states

  const io::Table com = io::read_storage((out / "subject02_running_arms_InducedAccelerations_center_of_mass.sto").string());
  REQUIRE(com.rows() == 36);  // PROVENANCE: the 36 times the setup analyses
  CHECK(com.time.front() == Approx(0.74));
  CHECK(com.time.back() == Approx(1.02));
  // PROVENANCE: left stance ≈ 0.752–1.010 s, right stance from ≈ 1.103 s; outside that, flight.
  int flight = 0;
  for (Eigen::Index i = 0; i < com.rows(); ++i) {
    const double t = com.time[std::size_t(i)];
    if (t > 0.750 && t < 1.012) continue;
    ++flight;
    CAPTURE(t);
    CHECK(std::abs(com.values(i, com.column("gravity_X"))) < 1e-9);
    CHECK(std::abs(com.values(i, com.column("gravity_Y")) + kGravity) < 1e-9);
    CHECK(std::abs(com.values(i, com.column("gravity_Z"))) < 1e-9);
  }
  CHECK(flight == 4);  // 0.74, 0.74575, 1.016109375, 1.02

  // A setup writes OpenSim's format: the reactions per constraint side (ground, then the rolling
  // foot), with output_precision 8 decimals; stance's wrench at the CoP beside them.
  const io::Table reactions =
      io::read_storage((out / "subject02_running_arms_InducedAccelerations_induced_constraint_reactions.sto").string());
  const io::Table at_cop = io::read_storage((out / "subject02_running_arms_stance_contact_wrench_at_cop.sto").string());
  CHECK(reactions.rows() == 36);
  REQUIRE(reactions.labels.size() >= 24);
  CHECK(reactions.labels[0] == "total_right_foot_contact_ground_Fx");
  CHECK(reactions.labels[6] == "total_right_foot_contact_calcn_r_Fx");
  CHECK(reactions.labels[12] == "total_left_foot_contact_ground_Fx");
  CHECK(reactions.labels[23] == "total_left_foot_contact_calcn_l_Mz");
  CHECK(reactions.labels.size() == 2 * at_cop.labels.size());
  CHECK(reactions.has("gravity_right_foot_contact_calcn_r_Mz"));
  CHECK(at_cop.has("total_left_foot_contact_Fy"));
  // In left stance the simulated total vertical reaction on the left foot pushes up: OpenSim's ground
  // side holds it (+GRF), the foot side its opposite.
  const Eigen::Index mid = 18;
  const double fy = reactions.values(mid, reactions.column("total_left_foot_contact_ground_Fy"));
  CHECK(fy > 0.0);
  CHECK(reactions.values(mid, reactions.column("total_left_foot_contact_calcn_l_Fy")) == -fy);
  // 5e-9: half a unit of the 8th decimal place in the reactions file; the CoP file is exact.
  CHECK(std::abs(fy - at_cop.values(mid, at_cop.column("total_left_foot_contact_Fy"))) <= 5e-9);
}

TEST_CASE("analyze_trial on the running set: residuals, and bitwise identical with 1 and 2 threads", "[iaa][trial]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::TrialKinematics kin =
      trial::kinematics_from_states(model, io::read_storage(kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto"));
  REQUIRE(kin.time.size() == 36);
  const trial::GroundReactions loads = trial::GroundReactions::read(kIaaDir + "subject02_grf_HiFreq.xml", model);
  const io::ActuatorSet set = io::read_actuators(kIaaDir + "gait2392_CMC_Actuators_232.xml");
  const io::ControlSet controls = io::read_controls(kIaaDir + "subject02_running_CMC_controls.xml");
  const trial::ActuatorForces actuators(model, set.actuators, set.file, &controls);
  CHECK(actuators.size() == 29);  // 6 residuals + 13 reserves + 10 arm actuators in the file
  CHECK(actuators.missing_controls().empty());
  contact::ActivationParameters p{15.0, 0.65, 0.01};  // the setup's threshold, μ and radius
  const std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
                                                          contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
  const std::vector<Eigen::Index> rows = trial::select_frames(kin.time, 0.74, 1.02, 1);
  REQUIRE(rows.size() == 36);

  trial::TrialOptions one;
  one.engine.contacts.policy = contact::ActivationPolicy::OpenSim;
  one.engine.bodies = {"pelvis", "calcn_l"};
  trial::TrialOptions two = one;
  two.threads = 2;
  const trial::TrialResult a = trial::analyze_trial(model, kin, rows, contacts, &loads, &actuators, one);
  const trial::TrialResult b = trial::analyze_trial(model, kin, rows, contacts, &loads, &actuators, two);
  REQUIRE(a.frames.size() == 36);
  REQUIRE(b.frames.size() == 36);
  CHECK(a.contributors.size() == 32);
  CHECK(a.max_superposition_qdd < 1e-9);
  CHECK(a.max_superposition_com < 1e-9);
  CHECK(a.max_superposition_reaction < 1e-9);
  REQUIRE(a.two_way_applicable);
  CHECK(a.max_com_two_way < 1e-9);
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    CAPTURE(a.frames[i].time);
    CHECK(a.frames[i].time == b.frames[i].time);
    CHECK(a.frames[i].result.qdd == b.frames[i].result.qdd);  // exact: same operations, same order
    CHECK(a.frames[i].result.com == b.frames[i].result.com);
    for (std::size_t c = 0; c < 2; ++c) CHECK(a.frames[i].result.reactions[c] == b.frames[i].result.reactions[c]);
    for (std::size_t k = 0; k < 2; ++k) CHECK(a.frames[i].result.bodies[k] == b.frames[i].result.bodies[k]);
  }
  // Contact timing from the measured load (PROVENANCE: left stance ≈ 0.752–1.010 s, no right stance).
  const trial::ContactTiming left = trial::contact_timing(a, 1), right = trial::contact_timing(a, 0);
  CHECK(right.loaded_frames == 0);
  REQUIRE(left.intervals.size() == 1);
  CHECK(left.first_loaded > 0.752 - 0.01);
  CHECK(left.last_loaded < 1.010 + 0.01);
}

TEST_CASE("Actuator columns equal the virtual work of their force, by finite differences", "[iaa][actuators]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const io::ActuatorSet set = io::read_actuators(kIaaDir + "gait2392_CMC_Actuators_232.xml");
  const io::ControlSet controls = io::read_controls(kIaaDir + "subject02_running_CMC_controls.xml");
  const trial::ActuatorForces actuators(model, set.actuators, set.file, &controls);
  const io::Table states = io::read_storage(kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto");
  const Eigen::VectorXd q = io::coordinates_from_table(model, states, io::StateKind::Value).row(10).transpose();

  Data<double> data(model);
  forward_kinematics(model, data, q);
  Eigen::MatrixXd F;
  actuators.unit_forces(data, F);
  REQUIRE(F.cols() == 29);
  const int pelvis = model.body_index("pelvis");
  const Eigen::Vector3d point(-0.06998123, 0, 0);  // FX/FY/FZ's <point> on the pelvis, body frame
  const double h = 1e-6;
  Eigen::VectorXd work_fx(model.nv()), work_mx(model.nv());
  for (int i = 0; i < model.nv(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp(i) += h;
    qm(i) -= h;
    Data<double> dp(model), dm(model);
    forward_kinematics(model, dp, qp);
    forward_kinematics(model, dm, qm);
    // FX: 1 N along ground X at the point: its generalized force is ∂(X · p_P)/∂q_i.
    work_fx(i) = (dp.X_GB[pelvis].apply(point).x() - dm.X_GB[pelvis].apply(point).x()) / (2 * h);
    // MX: 1 N·m about ground X on the pelvis against ground: X · ω_i, ω_i = vee(∂R/∂q_i Rᵀ).
    const Eigen::Matrix3d W = (dp.X_GB[pelvis].R - dm.X_GB[pelvis].R) / (2 * h) * data.X_GB[pelvis].R.transpose();
    work_mx(i) = 0.5 * (W(2, 1) - W(1, 2));
  }
  // Central differences with h = 1e-6 on O(1) kinematics: truncation ~1e-12, rounding ~1e-10.
  CHECK((F.col(0) - work_fx).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((F.col(3) - work_mx).cwiseAbs().maxCoeff() < 1e-7);
  // A CoordinateActuator is the unit vector of its coordinate.
  const int hip = model.coordinate_index("hip_flexion_r");
  CHECK(F.col(6) == Eigen::VectorXd::Unit(model.nv(), hip));
  // Magnitudes: control × optimal_force (FX: optimal_force 100 in gait2392_CMC_Actuators_232.xml).
  const double t = 0.85;
  CHECK(actuators.magnitudes(t)(0) == Approx(controls.find("FX").value(t) * 100.0).epsilon(1e-14));
}

TEST_CASE("Frame selection follows OpenSim: first and last rows always, others on the step", "[iaa][trial]") {
  std::vector<double> t;
  for (int i = 0; i < 10; ++i) t.push_back(0.1 * i);
  // findIndex(0.15) = row 1 (the last row at or before it), findIndex(0.85) = row 8.
  CHECK(trial::select_frames(t, 0.15, 0.85, 3) == std::vector<Eigen::Index>{1, 3, 6, 8});
  CHECK(trial::select_frames(t, -1.0, 5.0, 4) == std::vector<Eigen::Index>{0, 4, 8, 9});
  CHECK(trial::select_frames(t, 0.0, 0.9, 1).size() == 10);
  CHECK_THROWS_AS(trial::select_frames(t, 0.0, 0.9, 0), std::invalid_argument);
}

TEST_CASE("Speeds from a coordinates table are spline derivatives", "[iaa][trial]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "double_pendulum.osim");
  io::Table table;
  table.labels = {"q1", "q2"};
  table.in_degrees = false;
  const int n = 201;
  table.values.resize(n, 2);
  for (int i = 0; i < n; ++i) {
    const double time = 0.01 * i;
    table.time.push_back(time);
    table.values(i, 0) = std::sin(time);
    table.values(i, 1) = 0.5 * time;
  }
  const trial::TrialKinematics k = trial::kinematics_from_coordinates(osim.model, table);
  CHECK(k.speeds == trial::SpeedSource::SplineDerivative);
  CHECK(k.description.find("spline") != std::string::npos);
  // Away from the ends: the natural end conditions (zero curvature where sin has none) put an error
  // at the end knots that decays by ≈ 2 − √3 per knot; 20 knots in it is below 1e-12.
  for (int i = 20; i < n - 20; ++i) {
    CHECK(std::abs(k.u(i, 0) - std::cos(0.01 * i)) < 1e-6);  // interior slope error O(h⁴) ≈ 1e-9
    CHECK(std::abs(k.u(i, 1) - 0.5) < 1e-12);                // a line is reproduced exactly
  }
}

TEST_CASE("stance-iaa rejects bad flags with exit code 2 and names them", "[iaa][tool]") {
  struct Case {
    std::vector<std::string> args;
    std::string mentions;
  };
  const std::string setup = kIaaDir + "double_pendulum_Setup_IAA.xml";
  const std::vector<Case> cases = {
      {{"--bogus"}, "--bogus"},
      {{"--setup"}, "--setup needs a value"},
      {{"--setup", setup, "--threads", "0"}, "--threads"},
      {{"--setup", setup, "--threads", "two"}, "'two'"},
      {{"--setup", setup, "--policy", "sometimes"}, "'sometimes'"},
      {{"--setup", setup, "--contact", "glue"}, "'glue'"},
      {{"--setup", setup, "--t0", "abc"}, "--t0"},
      {{"--setup", setup, "--t0", "1.5", "--t1", "0.5"}, "t0"},
      {{"--setup", setup, "--report-coordinates", "knee"}, "'knee'"},
      {{"--setup", setup, "--states", "a.sto", "--coordinates", "b.mot"}, "not both"},
      {{"--setup", setup, "--forces", "f.sto"}, "--moment-arms-dir"},
      {{"--model", kIaaDir + "double_pendulum.osim"}, "no kinematics"},
  };
  for (const Case& c : cases) {
    const ToolRun r = run_stance_iaa(c.args);
    CAPTURE(c.args, r.err);
    CHECK(r.code == 2);
    CHECK(r.err.find(c.mentions) != std::string::npos);
  }
  const ToolRun help = run_stance_iaa({"--help"});
  CHECK(help.code == 0);
  for (const char* flag : {"--setup", "--states", "--coordinates", "--step-interval", "--out", "--policy", "--all-rows-on",
                           "--threads", "--model", "--loads", "--contact", "--threshold", "--mu", "--radius", "--contributors",
                           "--forces", "--moment-arms-dir", "--t0", "--t1"})
    CHECK(help.out.find(flag) != std::string::npos);
}

TEST_CASE("stance-iaa names missing and malformed files", "[iaa][tool]") {
  const std::filesystem::path dir = scratch_folder("iaa_trial_bad_files");
  // A setup whose states file is not bundled (the 13 MB CMC states, PROVENANCE): the message names it.
  ToolRun r = run_stance_iaa({"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--out", dir.string()});
  CHECK(r.code == 1);
  CHECK(r.err.find("subject02_running_CMC_states.sto") != std::string::npos);

  r = run_stance_iaa({"--setup", (dir / "missing_setup.xml").string()});
  CHECK(r.code == 1);
  CHECK(r.err.find("missing_setup.xml") != std::string::npos);

  // A malformed step interval, at line 5 of a small setup.
  const std::filesystem::path bad = dir / "bad_setup.xml";
  std::ofstream(bad) << "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"20302\">\n<AnalyzeTool name=\"x\">\n"
                        "<AnalysisSet><objects><InducedAccelerations name=\"IA\">\n<step_interval> abc </step_interval>\n"
                        "</InducedAccelerations></objects></AnalysisSet>\n</AnalyzeTool>\n</OpenSimDocument>\n";
  r = run_stance_iaa({"--setup", bad.string()});
  CHECK(r.code == 1);
  CHECK(r.err.find("bad_setup.xml:5") != std::string::npos);

  // A states file with a malformed row (line 7): named with its line.
  const std::filesystem::path states = dir / "bad_states.sto";
  std::ofstream(states) << "bad\nversion=1\nnRows=2\nnColumns=5\nendheader\ntime\tq1\tq2\tq1_u\tq2_u\n0\t0\t0\t0\n";
  r = run_stance_iaa({"--setup", kIaaDir + "double_pendulum_Setup_IAA.xml", "--states", states.string(), "--out", dir.string()});
  CHECK(r.code == 1);
  CHECK(r.err.find("bad_states.sto:7") != std::string::npos);
}
