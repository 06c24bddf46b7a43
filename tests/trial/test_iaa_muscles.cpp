// Coordinate couplers as always-on constraint rows of the IAA solve (closed form on a coupled double
// pendulum, the bias against finite differences of the constraint, the Rajagopal patella couplers)
// and muscle contributors from MuscleAnalysis moment arms × muscle forces (against OpenSim's own
// per-muscle moments, and through a whole right stance of the Rajagopal running trial).
//
// The command runs in-process (tools/programs.hpp), as in test_iaa_trial.cpp.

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

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace stance;
using stance::testing::data_path;
using stance::testing::double_pendulum;
using stance::testing::kGravity;
using stance::testing::PendulumTerms;
using stance::testing::scratch_folder;

namespace {

const std::string kRun = data_path("running_rajagopal2016_subject01/");

void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

/// A small MuscleAnalysis-style table.
std::string sto(const std::string& name, const std::string& labels, const std::string& rows) {
  return name + "\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\n" + labels + "\n" + rows;
}

}  // namespace

TEST_CASE("Coupler q2 = f(q1) on a double pendulum: every contributor's q̈ in closed form", "[iaa][coupler]") {
  const Model<double> model = double_pendulum();
  // f(x) = a x² + b x + c: f' and f'' vary with q1, so the row and its bias both matter.
  const double ca = 0.8, cb = -1.5, cc = 0.2;
  iaa::EngineOptions options;
  options.couplers = {CoordinateCoupler{"c", "q2", "q1", CoordinateFunction<double>::polynomial({ca, cb, cc})}};
  iaa::Engine<double> engine(model, {}, {"Torq1", "Torq2"}, options);
  REQUIRE(engine.constraints().coupler_names() == std::vector<std::string>{"c"});

  const double q1 = 0.4, u1 = 1.3;
  const double f1 = 2 * ca * q1 + cb, f2 = 2 * ca;  // f', f''
  const double q2 = ca * q1 * q1 + cb * q1 + cc, u2 = f1 * u1;  // on the constraint
  const Eigen::Vector2d q(q1, q2), u(u1, u2);
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(2, 2);
  tau(0, 0) = 0.75;
  tau(1, 1) = 0.5;
  const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, tau);

  // Lagrange's equations of the pendulum (test_iaa_engine.cpp), then the constrained motion
  // q̈ = N a + d with N = (1, f'), d = (0, f'' u1²) for the columns with the measured u and d = 0 for
  // the others, and a from Nᵀ(M q̈ − F) = 0 (the coupler's force Cᵀλ does no work along N).
  const double l = 0.5, c = std::cos(q2), s = std::sin(q2);
  Eigen::Matrix2d M;
  M << (3 + 2 * c) * l * l, (1 + c) * l * l, (1 + c) * l * l, l * l;
  const Eigen::Vector2d V(l * l * s * (2 * u1 * u2 + u2 * u2), -l * l * s * u1 * u1);
  const Eigen::Vector2d G(-kGravity * l * (2 * std::sin(q1) + std::sin(q1 + q2)), -kGravity * l * std::sin(q1 + q2));
  const Eigen::Vector2d N(1.0, f1);
  auto expected = [&](const Eigen::Vector2d& F, bool with_bias) {
    const Eigen::Vector2d d(0.0, with_bias ? f2 * u1 * u1 : 0.0);
    const double a = N.dot(F - M * d) / N.dot(M * N);
    return Eigen::Vector2d(N * a + d);
  };
  CHECK((r.qdd.col(0) - expected(Eigen::Vector2d(0.75, 0.5) + G + V, true)).norm() < 1e-12);
  CHECK((r.qdd.col(1) - expected(Eigen::Vector2d(0.75, 0), false)).norm() < 1e-12);
  CHECK((r.qdd.col(2) - expected(Eigen::Vector2d(0, 0.5), false)).norm() < 1e-12);
  CHECK((r.qdd.col(3) - expected(G, false)).norm() < 1e-12);
  CHECK((r.qdd.col(4) - expected(V, true)).norm() < 1e-12);
  CHECK(r.superposition_qdd < 1e-12);
  CHECK(r.reactions.empty());

  // The bias by finite differences of g(q) = q2 − f(q1) along q(h) = q + u h + ½ q̈ h²: with the right
  // q̈, g(h) = O(h³); a wrong sign of the bias would leave g(h) ≈ f'' u1² h².
  auto g = [&](double h) {
    const Eigen::Vector2d qh = q + u * h + 0.5 * r.qdd.col(0) * h * h;
    return qh(1) - (ca * qh(0) * qh(0) + cb * qh(0) + cc);
  };
  for (double h : {1e-3, 5e-4}) {
    CAPTURE(h);
    CHECK(std::abs(g(h)) / (h * h) < 1e-2 * f2 * u1 * u1);
  }
  CHECK(std::abs(g(1e-3) / g(5e-4)) == Approx(8.0).epsilon(0.02));  // third order
}

TEST_CASE("A coupled pendulum with a spline coupler: C q̈ = b in every contributor, both solves", "[iaa][coupler]") {
  const Model<double> model = double_pendulum();
  const CoordinateFunction<double> f =
      CoordinateFunction<double>::simm_spline({-1.0, -0.3, 0.2, 0.9, 1.5}, {0.3, -0.1, 0.25, 0.4, -0.2});
  for (contact::SolveMethod method : {contact::SolveMethod::Hard, contact::SolveMethod::WeightedLeastSquares}) {
    iaa::EngineOptions options;
    options.contacts.method = method;
    options.couplers = {CoordinateCoupler{"spline", "q2", "q1", f}};
    iaa::Engine<double> engine(model, {}, {}, options);
    const double q1 = 0.35, u1 = -2.1;
    const FunctionValue<double> fv = f.evaluate(q1);
    const Eigen::Vector2d q(q1, fv.value), u(u1, fv.first * u1);
    const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, Eigen::MatrixXd::Zero(2, 0));
    CAPTURE(static_cast<int>(method));
    // The weighted solve keeps a weight-1 row as a penalty of weight w_C = 100
    // (docs/design.md#weighted-rows), not exactly: its residual is small, not round-off.
    const double tolerance = method == contact::SolveMethod::Hard ? 1e-10 : 1e-5;
    for (int j = 0; j < engine.columns(); ++j) {
      const double b = (j == 0 || j == engine.columns() - 1) ? fv.second * u1 * u1 : 0.0;
      CHECK(std::abs(r.qdd(1, j) - fv.first * r.qdd(0, j) - b) < tolerance);
    }
    CHECK(r.superposition_qdd < 1e-12);
  }
}

TEST_CASE("Coupler rows: bad couplers and a prepare without q and u are named", "[iaa][coupler]") {
  const Model<double> model = double_pendulum();
  const auto f = CoordinateFunction<double>::identity();
  try {
    contact::ConstraintSystem<double> set(model, {}, {}, {CoordinateCoupler{"bad", "q3", "q1", f}});
    FAIL("accepted an unknown coordinate");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::Contains("coupler 'bad'") && Catch::Contains("'q3'"));
  }
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, {CoordinateCoupler{"self", "q1", "q1", f}})),
                    Catch::Contains("coupled to itself"));
  contact::ConstraintSystem<double> set(model, {}, {}, {CoordinateCoupler{"ok", "q2", "q1", f}});
  CHECK(set.max_rows() == 1);
  Data<double> data(model);
  CHECK_THROWS_WITH(set.prepare(data, {}), Catch::Contains("prepare(data, inputs, q, u, time)"));
}


TEST_CASE("Locked q2 on a double pendulum: q̈2 = 0 in every contributor, q̈1 = F1 / M11 in closed form", "[iaa][lock]") {
  // With q̈2 = 0 the first of Lagrange's equations alone gives q̈1 = F1 / M11; the lock's multiplier
  // absorbs the second, so a torque on the locked pin accelerates nothing. u2 = 0.7 ≠ 0 keeps the
  // velocity terms of the lock-free equation in play (the row q̈2 = 0 holds whatever u is).
  const Model<double> model = double_pendulum(0.6);
  const Eigen::Vector2d q(0.4, 0.6), u(1.3, 0.7);
  const PendulumTerms t(q, u);
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(2, 2);
  tau(0, 0) = 0.75;
  tau(1, 1) = 0.5;
  const std::vector<Eigen::Vector2d> forces = {Eigen::Vector2d(0.75, 0.5) + t.G + t.V, Eigen::Vector2d(0.75, 0.0),
                                               Eigen::Vector2d(0.0, 0.5), t.G, t.V};
  for (contact::SolveMethod method : {contact::SolveMethod::Hard, contact::SolveMethod::WeightedLeastSquares}) {
    CAPTURE(static_cast<int>(method));
    iaa::EngineOptions options;
    options.contacts.method = method;
    iaa::Engine<double> engine(model, {}, {"Torq1", "Torq2"}, options);
    REQUIRE(engine.constraints().locked_coordinates() == std::vector<std::string>{"q2"});
    REQUIRE(engine.constraints().model_row_name(0) == "locked coordinate 'q2'");
    const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, tau);
    CHECK(r.rows == 1);
    for (int j = 0; j < engine.columns(); ++j) {
      CAPTURE(j);
      const Eigen::Vector2d& F = forces[static_cast<std::size_t>(j)];
      // Both solves hold the model rows exactly (the weighted one as equality rows): round-off only.
      CHECK(std::abs(r.qdd(0, j) - F(0) / t.M(0, 0)) < 1e-12);
      CHECK(std::abs(r.qdd(1, j)) < 1e-12);
    }
    CHECK(r.superposition_qdd < 1e-12);
  }
  // Freed, the same model moves as the free pendulum: q̈ = M⁻¹ F.
  iaa::EngineOptions freed;
  freed.free_locked_coordinates = true;
  iaa::Engine<double> engine(model, {}, {"Torq1", "Torq2"}, freed);
  CHECK(engine.constraints().locked_coordinates().empty());
  const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, tau);
  CHECK(r.rows == 0);
  for (int j = 0; j < engine.columns(); ++j)
    CHECK((r.qdd.col(j) - t.M.inverse() * forces[static_cast<std::size_t>(j)]).norm() < 1e-12);
}

TEST_CASE("Prescribed q2(t) on a double pendulum: its demand p̈(t) is the velocity column's, in closed form", "[iaa][prescribed]") {
  // q2 = p(t) = a t³ + b t² + c t + d, so p̈(t) = 6 a t + 2 b varies with the frame's time.
  const double a = 0.4, b = -0.9, c = 0.3, d = 0.2, time = 0.8;
  const Model<double> model = double_pendulum();
  iaa::EngineOptions options;
  options.prescribed = {PrescribedCoordinate{"q2", CoordinateFunction<double>::polynomial({a, b, c, d})}};
  iaa::Engine<double> engine(model, {}, {"Torq1", "Torq2"}, options);
  REQUIRE(engine.constraints().prescribed_coordinates() == std::vector<std::string>{"q2"});
  const double p = ((a * time + b) * time + c) * time + d, p_dot = (3 * a * time + 2 * b) * time + c, p_ddot = 6 * a * time + 2 * b;
  const Eigen::Vector2d q(0.4, p), u(1.3, p_dot);
  const PendulumTerms t(q, u);
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(2, 2);
  tau(0, 0) = 0.75;
  tau(1, 1) = 0.5;
  const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, tau, time);
  // q̈2 = the column's demand (p̈ in total and velocity, 0 elsewhere), q̈1 = (F1 − M12 q̈2) / M11.
  const std::vector<Eigen::Vector2d> forces = {Eigen::Vector2d(0.75, 0.5) + t.G + t.V, Eigen::Vector2d(0.75, 0.0),
                                               Eigen::Vector2d(0.0, 0.5), t.G, t.V};
  const std::vector<double> demand = {p_ddot, 0.0, 0.0, 0.0, p_ddot};
  for (int j = 0; j < engine.columns(); ++j) {
    CAPTURE(j);
    const double qdd2 = demand[static_cast<std::size_t>(j)];
    CHECK(std::abs(r.qdd(1, j) - qdd2) < 1e-12);
    CHECK(std::abs(r.qdd(0, j) - (forces[static_cast<std::size_t>(j)](0) - t.M(0, 1) * qdd2) / t.M(0, 0)) < 1e-12);
  }
  CHECK(r.superposition_qdd < 1e-12);
  // Without the frame's time the row has no demand: refused, naming the coordinate.
  CHECK_THROWS_WITH(engine.analyze(q, u, {}, tau), Catch::Contains("coordinate 'q2' is prescribed") && Catch::Contains("time"));
}

TEST_CASE("Model rows: a coordinate held twice, or unknown, is named", "[iaa][lock]") {
  const Model<double> model = double_pendulum();
  const auto f = CoordinateFunction<double>::identity();
  const CoordinateCoupler coupler{"c", "q2", "q1", f};
  const PrescribedCoordinate prescribed{"q2", CoordinateFunction<double>::constant(0.1)};
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, ModelConstraints({coupler}, {"q2"}))),
                    Catch::Contains("coordinate 'q2' is held twice: by coupler 'c' and by its lock"));
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, ModelConstraints({}, {"q2"}, {prescribed}))),
                    Catch::Contains("coordinate 'q2' is held twice: by its lock and by its prescribed function of time"));
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, ModelConstraints({}, {"q2", "q2"}))),
                    Catch::Contains("coordinate 'q2' is held twice"));
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, ModelConstraints({}, {"knee"}))),
                    Catch::Contains("locked coordinate 'knee': the model 'double_pendulum' has no coordinate 'knee'"));
  CHECK_THROWS_WITH((contact::ConstraintSystem<double>(model, {}, {}, ModelConstraints({}, {}, {PrescribedCoordinate{"hip", f}}))),
                    Catch::Contains("prescribed coordinate 'hip'"));
  // A lock on the coupler's independent coordinate is consistent (the dependent one follows it).
  contact::ConstraintSystem<double> set(model, {}, {}, ModelConstraints({coupler}, {"q1"}));
  CHECK(set.max_rows() == 2);
  CHECK(set.model_row_name(0) == "coupler 'c'");
  CHECK(set.model_row_name(1) == "locked coordinate 'q1'");
}

TEST_CASE("Locked coordinates that the kinematics move are reported with the size", "[iaa][lock]") {
  const Model<double> model = double_pendulum(0.6);
  trial::TrialKinematics k;
  k.time = {0.0, 0.1, 0.2};
  k.q.setZero(3, 2);
  k.u.setZero(3, 2);
  k.q.col(1).setConstant(0.6);
  CHECK(trial::locked_coordinate_warnings(model, k, 0.0, 0.2).empty());
  k.q(1, 1) = 0.6 + 5e-5;  // within kLockedCoordinateTolerance
  CHECK(trial::locked_coordinate_warnings(model, k, 0.0, 0.2).empty());
  k.q(2, 1) = 0.9;
  k.u(1, 1) = -2.0;
  const std::vector<std::string> w = trial::locked_coordinate_warnings(model, k, 0.0, 0.2);
  REQUIRE(w.size() == 1);
  CHECK_THAT(w[0], Catch::Contains("coordinate 'q2' is locked at 0.6 rad") && Catch::Contains("up to 0.3 rad away (t = 0.2 s)") &&
                       Catch::Contains("up to 2 rad/s (t = 0.1 s)"));
  // Outside [t0, t1] nothing counts.
  CHECK(trial::locked_coordinate_warnings(model, k, 0.0, 0.05).empty());
}

TEST_CASE("Rajagopal at a CMC stance frame: the patella couplers hold in every contributor", "[iaa][coupler]") {
  const io::OsimModel osim = io::read_osim(kRun + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = osim.model;
  REQUIRE(osim.couplers.size() == 2);
  const trial::TrialKinematics kin = trial::kinematics_from_states(model, io::read_storage(kRun + "cmc_states.sto"));
  const trial::GroundReactions loads = trial::GroundReactions::read(kRun + "externalLoads_run.xml", model);
  const contact::ActivationParameters p{10.0, 0.65, 0.01};
  const std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
                                                          contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
  iaa::EngineOptions options;
  options.couplers = osim.couplers;
  iaa::Engine<double> engine(model, contacts, {}, options);
  const Eigen::Index row = 200;  // t ≈ 0.984 s, mid right stance (PROVENANCE: 0.868–1.106 s)
  const double t = kin.time[std::size_t(row)];
  std::vector<contact::ContactInput> inputs(2);
  for (std::size_t c = 0; c < 2; ++c) {
    const ExternalWrench<double> w = loads.wrench(c, t);
    inputs[c].cop_G = w.p_GoP_G;
    inputs[c].force_G = w.force_G;
  }
  const Eigen::VectorXd q = kin.q.row(row).transpose(), u = kin.u.row(row).transpose();
  const iaa::FrameResult<double>& r = engine.analyze(q, u, inputs, Eigen::MatrixXd::Zero(model.nv(), 0));
  REQUIRE(engine.constraints().activation().contacts[0].loaded);
  REQUIRE_FALSE(engine.constraints().activation().contacts[1].loaded);
  for (const CoordinateCoupler& c : options.couplers) {
    const int dep = model.coordinate_index(c.dependent), ind = model.coordinate_index(c.independent);
    const FunctionValue<double> f = c.function.evaluate(q(ind));
    for (int j = 0; j < engine.columns(); ++j) {
      CAPTURE(c.name, engine.contributors()[std::size_t(j)]);
      const bool measured_u = j == 0 || j == engine.columns() - 1;
      const double expected = f.first * r.qdd(ind, j) + (measured_u ? f.second * u(ind) * u(ind) : 0.0);
      CHECK(std::abs(r.qdd(dep, j) - expected) < 1e-9 * (1.0 + std::abs(r.qdd(ind, j))));
    }
  }
  CHECK(r.superposition_qdd < 1e-9);
  // The couplers' forces are internal: the mass centre from the contact reactions and the external
  // forces alone matches J q̈ + J̇u, which it would not if a coupler's force were counted as a reaction.
  REQUIRE(engine.has_two_way_check());
  CHECK(r.com_two_way < 1e-9);
}

TEST_CASE("Muscle generalized forces reproduce OpenSim's per-muscle knee moments", "[iaa][muscles]") {
  const io::OsimModel osim = io::read_osim(kRun + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = osim.model;
  const trial::MuscleForces muscles(model, kRun + "cmc_MuscleAnalysis_TendonForce.sto", kRun);
  // PROVENANCE: only hip_flexion_r, knee_angle_r and ankle_angle_r have moment arms; 80 muscles.
  CHECK(muscles.coordinates() == std::vector<std::string>{"hip_flexion_r", "knee_angle_r", "ankle_angle_r"});
  REQUIRE(muscles.names().size() == 80);
  const io::Table moments = io::read_storage(kRun + "cmc_MuscleAnalysis_Moment_knee_angle_r.sto");
  const io::Table arms = io::read_storage(kRun + "cmc_MuscleAnalysis_MomentArm_knee_angle_r.sto");
  const io::Table force = io::read_storage(kRun + "cmc_MuscleAnalysis_TendonForce.sto");
  REQUIRE(moments.rows() == 456);
  const int knee = model.coordinate_index("knee_angle_r");
  Eigen::MatrixXd F(model.nv(), 80);
  double worst = 0.0;
  for (Eigen::Index r = 0; r < moments.rows(); r += 5) {
    const double t = moments.time[std::size_t(r)];
    muscles.forces(t, F);
    for (std::size_t j = 0; j < 80; ++j) {
      const std::string& m = muscles.names()[j];
      // The three printed values carry half a unit of their 8th decimal each.
      const double bound = 0.5e-8 * (1.0 + std::abs(arms.values(r, arms.column(m))) + std::abs(force.values(r, force.column(m))));
      const double error = std::abs(F(knee, Eigen::Index(j)) - moments.values(r, moments.column(m)));
      CHECK(error <= bound);
      worst = std::max(worst, error);
      // Coordinates without moment-arm files receive nothing.
      CHECK(F(model.coordinate_index("hip_adduction_r"), Eigen::Index(j)) == 0.0);
    }
  }
  CHECK(worst > 0.0);  // the comparison reads real, rounded numbers
  // Between rows: linear interpolation of each table.
  const double t0 = arms.time[10], t1 = arms.time[11], tm = 0.5 * (t0 + t1);
  const io::Table ankle = io::read_storage(kRun + "cmc_MuscleAnalysis_MomentArm_ankle_angle_r.sto");
  const Eigen::Index sol = ankle.column("soleus_r");
  CHECK(muscles.moment_arm("soleus_r", 2, tm) == Approx(0.5 * (ankle.values(10, sol) + ankle.values(11, sol))));
  CHECK(muscles.force("soleus_r", tm) ==
        Approx(0.5 * (force.values(10, force.column("soleus_r")) + force.values(11, force.column("soleus_r")))));
}

TEST_CASE("Muscle groups: columns, the rest in other_muscles, and the Actuation_force table", "[iaa][muscles]") {
  const Model<double> model = io::read_osim(kRun + "subject01_RRA_Adjusted.osim").model;
  trial::MuscleSelection sel;
  sel.muscles = {"soleus_r"};
  sel.groups = {{"vasti", {"vasmed_r", "vasint_r", "vaslat_r"}}, {"gastrocnemius", {"gasmed_r", "gaslat_r"}}};
  const trial::MuscleForces grouped(model, kRun + "cmc_Actuation_force.sto", kRun, sel);
  CHECK(grouped.names() == std::vector<std::string>{"soleus_r", "vasti", "gastrocnemius", "other_muscles"});
  CHECK(grouped.muscles_of(3).size() == 80 - 6);
  const trial::MuscleForces each(model, kRun + "cmc_Actuation_force.sto", kRun);
  const double t = 1.0;  // between rows of the 47-row Actuation_force table
  Eigen::MatrixXd Fg(model.nv(), 4), Fe(model.nv(), 80);
  grouped.forces(t, Fg);
  each.forces(t, Fe);
  CHECK((Fg.rowwise().sum() - Fe.rowwise().sum()).norm() < 1e-9 * Fe.norm());
  const int ankle = model.coordinate_index("ankle_angle_r");
  CHECK(Fg(ankle, 0) < -10.0);  // soleus plantarflexes in stance: negative ankle_angle_r moment
  CHECK(grouped.description().find("hip_flexion_r, knee_angle_r, ankle_angle_r") != std::string::npos);

  // A time outside the 0.87–1.13 s tables names the file.
  try {
    grouped.forces(1.2, Fg);
    FAIL("accepted a time outside the tables");
  } catch (const io::FileError& e) {
    CHECK_THAT(e.what(), Catch::Contains("cmc_Actuation_force.sto") && Catch::Contains("1.2"));
  }
  trial::MuscleSelection twice;
  twice.muscles = {"soleus_r"};
  twice.groups = {{"plantarflexors", {"soleus_r", "gasmed_r"}}};
  CHECK_THROWS_WITH(trial::MuscleForces(model, kRun + "cmc_Actuation_force.sto", kRun, twice),
                    Catch::Contains("'soleus_r'") && Catch::Contains("one column only"));
  trial::MuscleSelection unknown;
  unknown.muscles = {"biceps_r"};
  CHECK_THROWS_WITH(trial::MuscleForces(model, kRun + "cmc_Actuation_force.sto", kRun, unknown),
                    Catch::Contains("MomentArm_hip_flexion_r.sto") && Catch::Contains("'biceps_r'"));
}

TEST_CASE("Muscle inputs: bad directories and tables are named", "[iaa][muscles]") {
  const Model<double> model = double_pendulum();
  const std::filesystem::path dir = scratch_folder("iaa_muscles_bad");
  const std::string forces = (dir / "f_TendonForce.sto").string();
  write(forces, sto("TendonForce", "time\tm1\tm2", "0.0\t10\t20\n1.0\t30\t40\n"));
  CHECK_THROWS_WITH(trial::MuscleForces(model, forces, (dir / "none").string()), Catch::Contains("none"));
  CHECK_THROWS_WITH(trial::MuscleForces(model, forces, dir.string()), Catch::Contains("no moment-arm file"));
  write(dir / "a_MomentArm_q7.sto", sto("MomentArm_q7", "time\tm1\tm2", "0.0\t0.1\t0.2\n1.0\t0.1\t0.2\n"));
  CHECK_THROWS_WITH(trial::MuscleForces(model, forces, dir.string()), Catch::Contains("a_MomentArm_q7.sto") && Catch::Contains("'q7'"));
  std::filesystem::remove(dir / "a_MomentArm_q7.sto");
  write(dir / "a_MomentArm_q1.sto", sto("MomentArm_q1", "time\tm1\tm2", "0.0\t0.1\t0.2\n1.0\t0.3\t0.2\n"));
  write(dir / "b_MomentArm_q1.sto", sto("MomentArm_q1", "time\tm1\tm2", "0.0\t0.1\t0.2\n1.0\t0.3\t0.2\n"));
  CHECK_THROWS_WITH(trial::MuscleForces(model, forces, dir.string()), Catch::Contains("second moment-arm file"));
  std::filesystem::remove(dir / "b_MomentArm_q1.sto");
  const std::string short_forces = (dir / "short_TendonForce.sto").string();
  write(short_forces, sto("TendonForce", "time\tm1", "0.0\t10\n1.0\t30\n"));
  CHECK_THROWS_WITH(trial::MuscleForces(model, short_forces, dir.string()),
                    Catch::Contains("short_TendonForce.sto") && Catch::Contains("'m2'"));

  // The closed form of the small tables: q1's generalized force R(t) f(t), q2 none.
  const trial::MuscleForces ok(model, forces, dir.string());
  Eigen::MatrixXd F(2, 2);
  ok.forces(0.5, F);
  CHECK(F(0, 0) == Approx(0.2 * 20.0));
  CHECK(F(0, 1) == Approx(0.2 * 30.0));
  CHECK(F.row(1).isZero());
  CHECK_THROWS_WITH(ok.forces(1.5, F), Catch::Contains("a_MomentArm_q1.sto") || Catch::Contains("f_TendonForce.sto"));
}

TEST_CASE("Rajagopal running, right stance: soleus, vasti and gastrocnemius contributions", "[iaa][muscles][trial]") {
  const io::OsimModel osim = io::read_osim(kRun + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = osim.model;
  const trial::TrialKinematics kin = trial::kinematics_from_states(model, io::read_storage(kRun + "cmc_states.sto"));
  REQUIRE(kin.time.size() == 456);
  const trial::GroundReactions loads = trial::GroundReactions::read(kRun + "externalLoads_run.xml", model);
  // 20 N: the vertical force of subject01_grf.mot crosses it at 0.868 and 1.106 s, PROVENANCE's times.
  const contact::ActivationParameters p{20.0, 0.65, 0.01};
  const std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
                                                          contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
  trial::MuscleSelection sel;
  sel.groups = {{"soleus", {"soleus_r"}},
                {"vasti", {"vasmed_r", "vasint_r", "vaslat_r"}},
                {"gastrocnemius", {"gasmed_r", "gaslat_r"}}};
  const trial::MuscleForces muscles(model, kRun + "cmc_MuscleAnalysis_TendonForce.sto", kRun, sel);
  trial::TrialOptions options;
  options.engine.couplers = osim.couplers;
  options.extra = muscles.extra();
  options.threads = 2;
  const std::vector<Eigen::Index> rows = trial::select_frames(kin.time, 0.87, 1.13, 1);
  const trial::TrialResult r = trial::analyze_trial(model, kin, rows, contacts, &loads, nullptr, options);
  REQUIRE(r.contributors ==
          std::vector<std::string>{"total", "soleus", "vasti", "gastrocnemius", "other_muscles", "gravity", "velocity"});
  CHECK(r.max_superposition_qdd < 1e-9);
  CHECK(r.max_superposition_com < 1e-9);
  CHECK(r.max_superposition_reaction < 1e-9);
  CHECK(r.max_com_two_way < 1e-9);

  const trial::ContactTiming right = trial::contact_timing(r, 0);
  // PROVENANCE: right stance 0.868–1.106 s. The states begin at 0.87 s, in that stance; it ends within
  // one frame (≈ 0.57 ms) of 1.106 s.
  REQUIRE(right.intervals.size() == 1);
  CHECK(right.first_loaded == Approx(0.87));
  const double frame = (kin.time.back() - kin.time.front()) / double(kin.time.size() - 1);
  CHECK(std::abs(right.last_loaded - 1.106) <= frame);
  bool soleus_forward = false;
  for (const trial::TrialFrame& f : r.frames) {
    CAPTURE(f.time);
    for (int j = 1; j <= 3; ++j) CHECK(f.result.com.col(j).allFinite());
    if (f.activation.contacts[0].loaded && f.time > 1.0 && f.time < 1.08) soleus_forward = soleus_forward || f.result.com(1, 1) > 0.0;
  }
  CHECK(soleus_forward);  // late stance: the soleus supports (lifts) the mass centre
}

TEST_CASE("stance-iaa with --forces and --moment-arms-dir: groups, the coordinates with moment arms", "[iaa][muscles][tool]") {
  const std::filesystem::path out = scratch_folder("iaa_muscles_tool");
  std::ostringstream o, e;
  const int code = tool::stance_iaa({"--model", kRun + "subject01_RRA_Adjusted.osim", "--states", kRun + "cmc_states.sto", "--loads",
                              kRun + "externalLoads_run.xml", "--forces", kRun + "cmc_MuscleAnalysis_TendonForce.sto",
                              "--moment-arms-dir", kRun, "--group", "soleus=soleus_r", "--group",
                              "vasti=vasmed_r,vasint_r,vaslat_r", "--group", "gastrocnemius=gasmed_r,gaslat_r", "--t0",
                              "0.95", "--t1", "0.96", "--out", out.string(), "--name", "run"},
                             o, e);
  INFO(o.str() << e.str());
  REQUIRE(code == 0);
  CHECK_THAT(o.str(), Catch::Contains("hip_flexion_r, knee_angle_r, ankle_angle_r"));
  CHECK_THAT(o.str(), Catch::Contains("patellofemoral_knee_angle_r_con"));
  std::ostringstream o2, e2;
  CHECK(tool::stance_iaa({"--model", kRun + "subject01_RRA_Adjusted.osim", "--states", kRun + "cmc_states.sto", "--forces",
                   kRun + "cmc_MuscleAnalysis_TendonForce.sto"},
                  o2, e2) == 2);
  CHECK_THAT(e2.str(), Catch::Contains("--moment-arms-dir"));
}
