// Muscles computed by stance alone (trial/native_muscles.hpp): tendon forces from the muscle states
// against OpenSim's CMC output, the muscle columns of OpenSim's own IAA setup (superposition,
// OpenSim's contributor names and order), force tables applied along the model's paths, the tool's
// muscle outputs, and the errors for states that cannot give a force.

#include <stance/trial/native_muscles.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include "support/tool_runs.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

using namespace stance;
using Catch::Matchers::Contains;
using stance::testing::data_path;
using stance::testing::kIaaDir;
using stance::testing::run_stance_iaa;
using stance::testing::scratch_folder;

namespace {

const std::string kWalk2354 = data_path("walking_gait2354_subject01/");

/// The rows of `states` at the times of `forces` (every CMC force time is a states row).
std::vector<Eigen::Index> rows_at(const io::Table& states, const io::Table& forces) {
  std::vector<Eigen::Index> rows;
  for (double t : forces.time) {
    const auto it = std::find(states.time.begin(), states.time.end(), t);
    REQUIRE(it != states.time.end());
    rows.push_back(static_cast<Eigen::Index>(it - states.time.begin()));
  }
  return rows;
}

/// max over muscles and rows of |a − b| / max(1 N, |b|), with where it is.
struct Worst {
  double value = 0.0;
  std::string muscle;
  double time = 0.0;
};
Worst worst_relative(const trial::NativeMuscles& muscles, const io::Table& got, const io::Table& reference) {
  Worst w;
  for (std::size_t m = 0; m < muscles.size(); ++m) {
    const Eigen::Index c = reference.column(muscles.names()[m]);
    for (Eigen::Index i = 0; i < got.values.rows(); ++i) {
      const double ref = reference.values(i, c);
      const double e = std::abs(got.values(i, static_cast<Eigen::Index>(m)) - ref) / std::max(1.0, std::abs(ref));
      if (e > w.value) w = Worst{e, muscles.names()[m], got.time[static_cast<std::size_t>(i)]};
    }
  }
  return w;
}


}  // namespace

TEST_CASE("native tendon forces from the CMC states equal OpenSim's Actuation_force (gait2354, 54 muscles)") {
  const io::OsimModel osim = io::read_osim(kWalk2354 + "subject01_simbody_adjusted.osim");
  const io::Table states = io::read_storage(kWalk2354 + "subject01_walk1_states.sto");
  const io::Table forces = io::read_storage(kWalk2354 + "subject01_walk1_Actuation_force.sto");
  const trial::TrialKinematics kinematics = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles muscles(osim);
  REQUIRE(muscles.size() == 54);
  REQUIRE(muscles.unsupported().empty());
  muscles.use_states(states);
  const std::vector<Eigen::Index> rows = rows_at(states, forces);
  REQUIRE(rows.size() == 54);
  const trial::MuscleTables tables = trial::muscle_tables(muscles, kinematics, rows, {});
  const Worst w = worst_relative(muscles, tables.forces, forces);
  // The data's own consistency (data/walking_gait2354_subject01/PROVENANCE.md): an independent
  // computation of the muscles with fixed points only agreed to 4.2e-4 of max(1 N, |F|), differences
  // that behave like a 1.4e-7 m offset in path length, to which the tendon's toe region is that
  // sensitive. The conditional and moving points of the other 12 muscles must do as well.
  INFO("worst " << w.value << " for " << w.muscle << " at t = " << w.time);
  CHECK(w.value < 4.5e-4);
}

TEST_CASE("a force table applied along the paths gives the states' muscle columns back") {
  const io::OsimModel osim = io::read_osim(kWalk2354 + "subject01_simbody_adjusted.osim");
  const io::Table states = io::read_storage(kWalk2354 + "subject01_walk1_states.sto");
  const trial::TrialKinematics kinematics = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles from_states(osim);
  from_states.use_states(states);
  const std::vector<Eigen::Index> rows{0, 100, 250, 521};
  trial::MuscleTables t = trial::muscle_tables(from_states, kinematics, rows, {});
  // The native forces as a table, then applied along the same paths: the same columns exactly.
  t.forces.file = "native forces";
  trial::NativeMuscles from_table(osim);
  from_table.use_force_table(t.forces);
  trial::NativeMuscles::Evaluator a(from_states), b(from_table);
  const Eigen::Index n = osim.model.nv(), m = static_cast<Eigen::Index>(from_states.size());
  Eigen::MatrixXd Fa(n, m), Fb(n, m);
  for (Eigen::Index r : rows) {
    const Eigen::VectorXd q = kinematics.q.row(r).transpose(), u = kinematics.u.row(r).transpose();
    a.evaluate(q, u, kinematics.time[static_cast<std::size_t>(r)], r);
    b.evaluate(q, u, kinematics.time[static_cast<std::size_t>(r)], r);
    a.columns(Fa);
    b.columns(Fb);
    CHECK((Fa - Fb).cwiseAbs().maxCoeff() <= 1e-12 * Fa.cwiseAbs().maxCoeff());
    // A muscle spans only its joints: the columns are sparse, as the engine's sparse path expects
    // (the root's entries are exactly zero: a muscle's forces on the whole body are internal).
    CHECK((Fa.array() != 0.0).count() < n * m / 4);
    CHECK(Fa.topRows(6).isZero(0.0));
  }
}

TEST_CASE("muscle states that cannot give a force are errors naming the file, line and column") {
  const io::OsimModel osim = io::read_osim(kWalk2354 + "subject01_simbody_adjusted.osim");
  io::Table states = io::read_storage(kWalk2354 + "subject01_walk1_states.sto");
  trial::NativeMuscles muscles(osim);
  SECTION("a missing fiber length") {
    const Eigen::Index c = io::find_muscle_state_column(states, "soleus_r", "fiber_length");
    states.labels[static_cast<std::size_t>(c)] = "soleus_r.fibre_length";
    CHECK_THROWS_WITH(muscles.use_states(states),
                      Contains("subject01_walk1_states.sto") && Contains("1 of the 54 muscle states") &&
                          Contains("'soleus_r.fiber_length'") && Contains("--muscle-defaults opensim"));
    muscles.use_states(states, trial::MuscleDefaults::OpenSim);
    REQUIRE(muscles.warnings().size() == 1);
    CHECK_THAT(muscles.warnings()[0], Contains("soleus_r") && Contains("0.1 m"));
  }
  SECTION("a fiber length that is not positive, or NaN") {
    const Eigen::Index c = io::find_muscle_state_column(states, "glut_max1_r", "fiber_length");
    states.values(7, c) = GENERATE(0.0, -0.01, std::numeric_limits<double>::quiet_NaN());
    const std::string line = ":" + std::to_string(states.data_first_line + 7) + ":";
    CHECK_THROWS_WITH(muscles.use_states(states), Contains("subject01_walk1_states.sto" + line) && Contains("glut_max1_r") &&
                                                      Contains("'glut_max1_r.fiber_length'") && Contains("t = "));
  }
  SECTION("a force table without a muscle") {
    io::Table forces = io::read_storage(kWalk2354 + "subject01_walk1_Actuation_force.sto");
    forces.labels[static_cast<std::size_t>(forces.column("tib_ant_l"))] = "tibialis_l";
    CHECK_THROWS_WITH(muscles.use_force_table(forces),
                      Contains("Actuation_force.sto") && Contains("1 of the 54 muscles") && Contains("'tib_ant_l'"));
  }
}

TEST_CASE("stance-iaa on OpenSim's running setup computes all 92 muscle columns from the CMC states") {
  const std::filesystem::path out = scratch_folder("native_muscles_iaa");
  const testing::ToolRun run = run_stance_iaa(
      {"--setup", kIaaDir + "subject02_Setup_IAA_02_232.xml", "--states", kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto",
       "--step-interval", "1", "--out", out.string(), "--strict", "--write-muscle-forces", (out / "forces.sto").string(),
       "--write-muscle-lengths", (out / "lengths.sto").string(), "--write-moment-arms", (out / "arms").string()});
  INFO(run.out << run.err);
  REQUIRE(run.code == 0);
  CHECK_THAT(run.out, Contains("contributors: 124 (total, 121 actuators, gravity, velocity)") &&
                          Contains("92 muscle contributors computed natively"));
  CHECK_THAT(run.out, !Contains("not computed: 92") && !Contains("'total' lacks"));
  // OpenSim's contributor order: total, the 92 muscles in ForceSet order, the 29 CMC actuators,
  // gravity, velocity; three columns each (X, Y, Z), and stance's `measured` after total.
  const io::Table com = io::read_storage((out / "subject02_running_arms_InducedAccelerations_center_of_mass.sto").string());
  REQUIRE(com.labels.size() == 3 * 125);
  CHECK(com.labels[0] == "total_X");
  CHECK(com.labels[3] == "measured_X");
  CHECK(com.labels[3 * 2] == "glut_med1_r_X");
  CHECK(com.labels[3 * 93] == "extobl_l_X");
  CHECK(com.labels[3 * 94] == "FX_X");
  CHECK(com.labels[3 * 124] == "velocity_X");
  // Superposition in the file: total = Σ contributors, to the written digits (8 decimals, OpenSim's format).
  for (Eigen::Index r = 0; r < com.rows(); ++r)
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      double sum = 0.0;
      for (Eigen::Index k = 2; k < 125; ++k) sum += com.values(r, 3 * k + axis);
      CHECK(std::abs(com.values(r, axis) - sum) < 124 * 1e-8);
    }
  // Muscle outputs: forces and lengths at each of the 36 frames, moment arms of the spanned coordinates.
  const io::Table forces = io::read_storage((out / "forces.sto").string());
  const io::Table lengths = io::read_storage((out / "lengths.sto").string());
  CHECK(forces.rows() == 36);
  CHECK(forces.labels.size() == 92);
  CHECK((lengths.values.array() > 0.05).all());
  CHECK((lengths.values.array() < 0.7).all());
  const io::Table knee = io::read_storage((out / "arms" / "subject02_running_arms_MomentArm_knee_angle_r.sto").string());
  // The vasti extend the knee (OpenSim's knee angle is negative in flexion): a positive moment arm.
  CHECK((knee.column_values("vas_lat_r").array() > 0.01).all());
  CHECK((knee.column_values("glut_med1_l").array() == 0.0).all());
  // The pelvis is the root: a muscle's forces on it are internal, so no file for its coordinates.
  CHECK(std::filesystem::exists(out / "arms" / "subject02_running_arms_MomentArm_mtp_angle_r.sto"));
  CHECK(!std::filesystem::exists(out / "arms" / "subject02_running_arms_MomentArm_pelvis_tilt.sto"));
}

TEST_CASE("stance-iaa refuses muscle options it cannot honour") {
  const std::filesystem::path out = scratch_folder("native_muscles_usage");
  const std::string setup = kIaaDir + "subject02_Setup_IAA_02_232.xml";
  const std::string states = kIaaDir + "subject02_running_CMC_states_at_IAA_times.sto";
  SECTION("forces without a tension source") {
    const testing::ToolRun run = run_stance_iaa({"--model", kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim",
                                                 "--coordinates", kIaaDir + "subject02_running_arms_ik.mot", "--t0", "0.8",
                                                 "--t1", "0.81", "--out", out.string(), "--write-muscle-forces",
                                                 (out / "f.sto").string()});
    CHECK(run.code == 2);
    CHECK_THAT(run.err, Contains("--write-muscle-forces needs the muscle tensions"));
  }
  SECTION("lengths and moment arms need only the coordinates") {
    const testing::ToolRun run = run_stance_iaa({"--model", kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim",
                                                 "--coordinates", kIaaDir + "subject02_running_arms_ik.mot", "--t0", "0.8",
                                                 "--t1", "0.81", "--out", out.string(), "--write-muscle-lengths",
                                                 (out / "l.sto").string()});
    INFO(run.out << run.err);
    CHECK(run.code == 0);
    CHECK_THAT(run.out, Contains("not computed: 92 muscle contributors"));
    CHECK(io::read_storage((out / "l.sto").string()).labels.size() == 92);
  }
  SECTION("--muscle-defaults without a states table") {
    const testing::ToolRun run = run_stance_iaa({"--model", kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim",
                                                 "--coordinates", kIaaDir + "subject02_running_arms_ik.mot", "--t0", "0.8",
                                                 "--t1", "0.81", "--out", out.string(), "--muscle-defaults", "opensim"});
    CHECK(run.code == 2);
    CHECK_THAT(run.err, Contains("--muscle-defaults opensim fills in the muscle states of a states table"));
  }
  (void)setup;
  (void)states;
}

TEST_CASE("the muscles' lengthening speeds are OpenSim's, from the moment-arm identity") {
  // Evaluator takes L̇ = −g·u; OpenSim sums the points' relative velocities along the path
  // (muscle::lengthening_speed). The two agree to rounding at every row, moving points included.
  for (const std::string& dir : {kWalk2354, kIaaDir}) {
    const bool walk = dir == kWalk2354;
    const io::OsimModel osim = io::read_osim(dir + (walk ? "subject01_simbody_adjusted.osim" : "subject02_running_RRA_cycle02_sim02_07_v232.osim"));
    const io::Table states = io::read_storage(dir + (walk ? "subject01_walk1_states.sto" : "subject02_running_CMC_states_at_IAA_times.sto"));
    const trial::TrialKinematics k = trial::kinematics_from_states(osim.model, states);
    trial::NativeMuscles muscles(osim);
    trial::NativeMuscles::Evaluator evaluator(muscles);
    Data<double> data(osim.model);
    muscle::PathWorkspace<double> ws(osim.model, 16);
    double worst = 0.0;
    for (Eigen::Index r = 0; r < k.q.rows(); r += 7) {
      const Eigen::VectorXd q = k.q.row(r).transpose(), u = k.u.row(r).transpose();
      evaluator.evaluate(q, u, k.time[static_cast<std::size_t>(r)], r);
      forward_kinematics(osim.model, data, q, u);
      for (std::size_t m = 0; m < muscles.size(); ++m) {
        muscle::WrapWorkspace<double> wrap(osim.muscles[m].path);
        muscle::compute_path(osim.model, data, osim.muscles[m].path, osim.wrap_objects, q, ws, wrap);
        const double direct = muscle::lengthening_speed(osim.model, data, ws, u);
        worst = std::max(worst, std::abs(direct - evaluator.lengthening_speeds()(static_cast<Eigen::Index>(m))));
      }
    }
    // m/s; speeds reach ~1 m/s, so this is rounding of sums of a few dozen terms.
    CHECK(worst < 1e-13);
  }
}

TEST_CASE("Rajagopal: native tendon forces of all 80 muscles against OpenSim's MuscleAnalysis") {
  // data/running_rajagopal2016_subject01 (2018, OpenSim 4.0-beta): 46 elastic and 34 rigid-tendon
  // Millard muscles, 42 of them wrapping over cylinders, patella couplers. The CMC states give q, u and
  // the muscle states; MuscleAnalysis' TendonForce is OpenSim's tendon force at the same rows.
  const std::string dir = data_path("running_rajagopal2016_subject01/");
  const io::OsimModel osim = io::read_osim(dir + "subject01_RRA_Adjusted.osim");
  const io::Table states = io::read_storage(dir + "cmc_states.sto");
  const io::Table reference = io::read_storage(dir + "cmc_MuscleAnalysis_TendonForce.sto");
  const trial::TrialKinematics kinematics = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles muscles(osim);
  REQUIRE(muscles.size() == 80);
  muscles.use_states(states);
  REQUIRE(muscles.has_velocity_column());
  const std::vector<Eigen::Index> rows = rows_at(states, reference);
  for (const muscle::CylinderAlgorithm algorithm : {muscle::CylinderAlgorithm::OpenSim40, muscle::CylinderAlgorithm::OpenSim45}) {
    muscles.set_wrap_algorithm(algorithm);
    const trial::MuscleTables t = trial::muscle_tables(muscles, kinematics, rows, {});
    // Per class: elastic without wrap, rigid without wrap, one wrap, two wraps; |Δ| / max(1 N, |F|).
    double worst[4] = {0.0, 0.0, 0.0, 0.0};
    std::string where[4];
    for (std::size_t m = 0; m < muscles.size(); ++m) {
      const io::OsimMuscle& om = osim.muscles[m];
      const int c = om.path.wraps.size() > 1 ? 3 : !om.path.wraps.empty() ? 2 : muscle::needs_activation(om.force->model) ? 1 : 0;
      const Eigen::Index col = reference.column(om.name);
      for (Eigen::Index i = 0; i < t.forces.values.rows(); ++i) {
        const double ref = reference.values(i, col);
        const double e = std::abs(t.forces.values(i, static_cast<Eigen::Index>(m)) - ref) / std::max(1.0, std::abs(ref));
        if (e > worst[c]) {
          worst[c] = e;
          where[c] = om.name + " at t = " + std::to_string(t.forces.time[static_cast<std::size_t>(i)]);
        }
      }
    }
    INFO((algorithm == muscle::CylinderAlgorithm::OpenSim40 ? "OpenSim 4.0 wrap" : "OpenSim 4.5 wrap")
         << ": elastic " << worst[0] << " (" << where[0] << "), rigid " << worst[1] << " (" << where[1] << "), wrapping "
         << worst[2] << " (" << where[2] << "), two wraps " << worst[3] << " (" << where[3] << ")");
    // Measured: elastic 2.9e-5 (glmin3_r): the elastic tendon's toe region turns the states' 8
    // printed digits of fiber length into that much force (tests/muscle/test_tendon_force_rajagopal.cpp
    // bounds it term by term); rigid 1.2e-7. One wrap: 1.0e-4 with OpenSim 4.0's cylinder algorithm,
    // the one that wrote these files; 0.29 with 4.5's, the algorithm change itself (docs/muscles.md).
    // Two wraps (gasmed, gaslat): 3.3, the moment-arm residual of 1.1e-4 m that the wrapping tests
    // report and do not explain, amplified by a stiff tendon: a known gap, bounded so that it cannot grow.
    CHECK(worst[0] < 5e-5);
    CHECK(worst[1] < 1e-6);
    if (algorithm == muscle::CylinderAlgorithm::OpenSim40) CHECK(worst[2] < 2e-4);
    else CHECK(worst[2] < 0.5);
    CHECK(worst[3] < 4.0);
  }
}

TEST_CASE("Rajagopal: rigid tendons' velocity part is its own column and superposition holds") {
  const std::string dir = data_path("running_rajagopal2016_subject01/");
  const std::filesystem::path out = scratch_folder("native_muscles_rajagopal");
  const testing::ToolRun run = run_stance_iaa({"--model", dir + "subject01_RRA_Adjusted.osim", "--states", dir + "cmc_states.sto",
                                               "--loads", dir + "externalLoads_run.xml", "--t0", "0.9", "--t1", "1.0",
                                               "--step-interval", "5", "--format", "stance", "--out", out.string()});
  INFO(run.out << run.err);
  REQUIRE(run.code == 0);
  CHECK_THAT(run.out, Contains("80 muscle contributors computed natively") && Contains("column rigid_tendon_velocity"));
  const io::Table com = io::read_storage((out / "stance_InducedAccelerations_center_of_mass.sto").string());
  const Eigen::Index v = com.column("rigid_tendon_velocity_Y");
  CHECK(com.values.col(v).cwiseAbs().maxCoeff() > 1e-3);  // the rigid tendons' fiber velocity matters
  CHECK_THAT(run.out, Contains("check superposition_com: ") && !Contains("superposition_com: FAILED"));
}

TEST_CASE("compute_potentials_only: every muscle pulls with 1 N along its path") {
  const io::OsimModel osim = io::read_osim(kWalk2354 + "subject01_simbody_adjusted.osim");
  const io::Table states = io::read_storage(kWalk2354 + "subject01_walk1_states.sto");
  const trial::TrialKinematics k = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles muscles(osim);
  muscles.use_unit_tension();
  CHECK(muscles.source() == trial::TensionSource::Unit);
  trial::NativeMuscles::Evaluator evaluator(muscles);
  const Eigen::VectorXd q = k.q.row(200).transpose(), u = k.u.row(200).transpose();
  evaluator.evaluate(q, u, k.time[200], 200);
  CHECK((evaluator.tensions().array() == 1.0).all());
  Eigen::MatrixXd F(osim.model.nv(), static_cast<Eigen::Index>(muscles.size()));
  evaluator.columns(F);
  CHECK(F == evaluator.unit_forces());
  // g is minus the gradient of the path length: a central difference of L along coordinate
  // knee_angle_r checks the column of a knee muscle (vas_int_r, with its moving insertion).
  const int knee = osim.model.coordinate_index("knee_angle_r");
  const std::size_t vas = static_cast<std::size_t>(std::find(muscles.names().begin(), muscles.names().end(), "vas_int_r") -
                                                   muscles.names().begin());
  REQUIRE(vas < muscles.size());
  const double h = 1e-6;
  Eigen::VectorXd qp = q, qm = q;
  qp(knee) += h;
  qm(knee) -= h;
  evaluator.evaluate(qp, u, k.time[200], 200);
  const double Lp = evaluator.lengths()(static_cast<Eigen::Index>(vas));
  evaluator.evaluate(qm, u, k.time[200], 200);
  const double Lm = evaluator.lengths()(static_cast<Eigen::Index>(vas));
  CHECK(F(knee, static_cast<Eigen::Index>(vas)) == Approx(-(Lp - Lm) / (2 * h)).epsilon(1e-6));
}

TEST_CASE("The evaluator's g on each path's support equals the full sweep bit for bit", "[muscle][native]") {
  // The evaluator clears and sweeps only where a muscle's g can be nonzero (muscle::PathSupport);
  // the reference is the sweep over every body into a zeroed column, at random speeds and at
  // configurations spread over every coordinate's range (conditional points on and off, Rajagopal's
  // wraps engaged and not). Exact equality: the same sums in the same order.
  const std::vector<std::string> files = {
      data_path("running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim"),
      data_path("walking_gait2354_subject01/subject01_simbody_adjusted.osim"),
      data_path("running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim")};
  for (const std::string& file : files) {
    INFO(file);
    const io::OsimModel osim = io::read_osim(file);
    const Model<double>& model = osim.model;
    trial::NativeMuscles muscles(osim);
    REQUIRE(muscles.size() == osim.muscles.size());
    trial::NativeMuscles::Evaluator evaluator(muscles);
    Data<double> data(model);
    muscle::PathWorkspace<double> ws(model, 64);
    std::vector<muscle::WrapWorkspace<double>> wraps;  // kept across frames, as the evaluator's
    for (const io::OsimMuscle& m : osim.muscles) wraps.emplace_back(m.path);
    std::uint64_t state = 26;
    auto uniform = [&state](double lo, double hi) {  // splitmix64
      state += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = state;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      z ^= z >> 31;
      return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
    };
    Eigen::Index compared = 0;
    for (int trial = 0; trial < 8; ++trial) {
      Eigen::VectorXd q(model.nq()), u(model.nv());
      for (int i = 0; i < model.nq(); ++i) {
        const Coordinate<double>& c = model.coordinate(i);
        q(i) = uniform(std::isfinite(c.range_min) ? c.range_min : -1.0, std::isfinite(c.range_max) ? c.range_max : 1.0);
      }
      for (int i = 0; i < model.nv(); ++i) u(i) = uniform(-2.0, 2.0);
      evaluator.evaluate(q, u, 0.0, 0);
      forward_kinematics(model, data, q);
      for (std::size_t m = 0; m < osim.muscles.size(); ++m) {
        const Eigen::Index k = static_cast<Eigen::Index>(m);
        const double L = muscle::compute_path(model, data, osim.muscles[m].path, osim.wrap_objects, q, ws, wraps[m]);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nv());
        muscle::add_generalized_force(model, data, ws, 1.0, g);
        CHECK(evaluator.lengths()(k) == L);
        CHECK(evaluator.unit_forces().col(k) == g);
        CHECK(evaluator.lengthening_speeds()(k) == -g.dot(u));
        compared += (g.array() != 0.0).count();
      }
    }
    CHECK(compared > 0);
  }
}
