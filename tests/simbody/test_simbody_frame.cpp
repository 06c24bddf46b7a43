// Whole-frame cross-check of iaa::Engine against Simbody 3.7 on the bundled running trial
// (data/running_hamner2010_subject02_iaa, tests/support/running_cmc_trial.hpp): at real frames of the
// CMC states, with the measured CoPs and the trial's 29 actuators, every contributor's q̈, whole-body
// mass-centre acceleration and contact reaction from one engine call against one Simbody solve per
// contributor:
//   total:     measured u, gravity on, the sum of the actuators' generalized forces;
//   actuator:  u = 0, gravity off, its generalized forces (the trial's ActuatorForces) as mobility forces;
//   gravity:   u = 0, gravity on;
//   velocity:  measured u, gravity off, no forces.
// The model is rebuilt in Simbody (tests/support/simbody_tree.hpp: its CustomJoints, spline knees
// included, as FunctionBased mobilizers whose velocity terms are exact for this model), each loaded foot
// held at its CoP by the Simbody constraints of its contact model (tests/support/simbody_contact.hpp:
// Rolling, Point, Weld), and, in the runs "with locks", each locked coordinate by a ConstantSpeed
// constraint (u̇ = 0). The engine keeps every row of a loaded contact on (ActivationPolicy::AllRowsOn)
// so that both sides solve the same rows. FunctionBased mobilizers have q̇ = u (checked: N = I), as
// stance's Custom joints, so Simbody's u̇ is q̈.
// The Weld is compared with stance's paper rows (α = 0; Simbody's answer is then the engine's plus
// the constrained response to Simbody's ω'ω' terms in the total and velocity columns) and with
// RowOptions::simbody_orientation_rows (Simbody's own equations: equal in every column).
// Simbody's reaction is read from its constraint body forces (support's simbody_reaction: Simbody's
// constraint forces are the negative of the physical reaction).
//
// This translation unit must be compiled without NDEBUG (see tests/CMakeLists.txt).

#include "support/running_cmc_trial.hpp"
#include "support/scalars.hpp"
#include "support/simbody_contact.hpp"
#include "support/simbody_tree.hpp"

#include <stance/algorithm/center_of_mass.hpp>
#include <stance/algorithm/crba.hpp>
#include <stance/algorithm/kinematics.hpp>
#include <stance/contact/contact_kinematics.hpp>
#include <stance/contact/models.hpp>
#include <stance/iaa/engine.hpp>
#include <stance/solver/constrained_solver.hpp>
#include <stance/trial/setup.hpp>

#include <Simbody.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <catch2/catch.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace {

using stance::Model;
using stance::testing::relative_error;
using stance::testing::RunningCmcTrial;
using stance::testing::SimbodyContact;
using stance::testing::SimbodyTree;
using stance::testing::to_eigen;

// Entrywise |a − b| / max(1, |a|, |b|) ≤ 1e-9, the tolerance of tests/simbody/test_simbody_contact.cpp for the
// same reason: both sides solve the same KKT system M q̈ − Cᵀλ = F, C q̈ = b with backward-stable
// factorizations from inputs that agree to ~1e-13 (tests/simbody/test_simbody.cpp), so the forward error is
// about ε·cond(M)·cond(S) relative to the solution's scale at worst (printed: cond(M) ≤ 1.2e5;
// cond(M)·cond(S) ≤ 4.1e8 without locks, 1.0e10 for the Weld with locks, where the locked subtalar and
// mtp joints of the welded foot leave its ankle nearly redundant with the weld). Observed: q̈ ≤ 7.8e-12
// without locks and ≤ 1.9e-11 with them (Weld), the mass-centre acceleration and the reactions
// ≤ 7.2e-12 (Weld with locks): the bound is far from attained, as on the random trees of
// tests/simbody/test_simbody_contact.cpp. A wrong row, lock, sign, reaction point or contributor shows up at
// 1e-5..1 instead (measured by breaking each on purpose).
constexpr double kTolerance = 1e-9;

/// Row indices of the 36 CMC frames compared: 1 is flight (t = 0.74575 s, no foot loaded), the others
/// lie in left stance (≈ 0.752–1.010 s, PROVENANCE): just after heel strike, mid-stance, push-off and
/// just before toe-off.
const std::vector<Eigen::Index> kFrames = {1, 3, 14, 24, 32};

const RunningCmcTrial& running_trial() {
  static const RunningCmcTrial trial;
  return trial;
}

/// Which contributor a column is, for the per-quantity worst errors.
std::string contributor_class(const std::string& name) {
  if (name == "total" || name == "gravity" || name == "velocity") return name;
  return "actuators";
}

struct ContactModelCase {
  const char* registry_name;  ///< contact::contact_model name
  SimbodyContact kind;
  int rows;
  /// RowOptions::simbody_orientation_rows: stance's angular rows are Simbody's orientation equations.
  bool simbody_rows = false;
};

/// The engine's options for the comparison: every row of a loaded contact on, the hard solve.
stance::iaa::EngineOptions engine_options(bool locks) {
  stance::iaa::EngineOptions options;
  options.contacts.policy = stance::contact::ActivationPolicy::AllRowsOn;
  options.contacts.method = stance::contact::SolveMethod::Hard;
  options.free_locked_coordinates = !locks;
  return options;
}

void cross_check_frames(const ContactModelCase& model_case, bool locks) {
  const RunningCmcTrial& trial = running_trial();
  const Model<double>& model = trial.model;
  const int n = model.nv();
  const double g = model.gravity().norm();
  std::vector<int> locked;
  for (int c = 0; c < n; ++c)
    if (model.coordinate(c).locked) locked.push_back(c);
  REQUIRE(locked.size() == 8);  // subtalar, mtp, wrist_flex, wrist_dev, both sides (PROVENANCE)

  std::vector<stance::contact::Contact<double>> contacts =
      stance::trial::contacts_for_loads(trial.loads, stance::contact::contact_model(model_case.registry_name), trial.activation);
  for (auto& c : contacts) c.options.simbody_orientation_rows = model_case.simbody_rows;
  REQUIRE(contacts.size() == 2);
  std::vector<int> feet;
  for (const auto& c : contacts) feet.push_back(model.body_index(c.body));
  const std::vector<std::string> actuator_names = trial.actuators.names();
  const int a = static_cast<int>(actuator_names.size());
  REQUIRE(a == 29);

  stance::iaa::Engine<double> engine(model, contacts, actuator_names, engine_options(locks));
  const std::vector<std::string>& names = engine.contributors();
  const int k = engine.columns();
  stance::Data<double> data(model);
  stance::testing::WorstErrors worst;
  int loaded_frames = 0, flight_frames = 0;
  const std::string title = std::string(model_case.registry_name) +
                            (model_case.simbody_rows ? " (Simbody's orientation rows)" : "") +
                            (locks ? ", with locks" : ", without locks");

  for (Eigen::Index r : kFrames) {
    const double t = trial.kinematics.time[static_cast<std::size_t>(r)];
    const Eigen::VectorXd q = trial.kinematics.q.row(r).transpose();
    const Eigen::VectorXd u = trial.kinematics.u.row(r).transpose();
    INFO(title << ", frame row " << r << " (t = " << t << " s)");
    std::vector<stance::contact::ContactInput> inputs(contacts.size());
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      REQUIRE(trial.loads.sources()[c].body_name == contacts[c].body);
      const stance::ExternalWrench<double> w = trial.loads.wrench(c, t);
      inputs[c].cop_G = w.p_GoP_G;
      inputs[c].force_G = w.force_G;
    }
    Eigen::MatrixXd F_act;
    stance::forward_kinematics(model, data, q);
    trial.actuators.forces(data, t, F_act);
    REQUIRE(F_act.rows() == n);
    REQUIRE(F_act.cols() == a);

    const stance::iaa::FrameResult<double>& result = engine.analyze(q, u, inputs, F_act);
    REQUIRE(result.qdd.cols() == k);

    // stance's kinematics at (q, u), for the constraint geometry and the Weld's ω'ω' bias.
    const Eigen::MatrixXd M = stance::crba(model, data, q);
    stance::forward_kinematics(model, data, q, u);
    Eigen::MatrixXd J_com(3, n);
    stance::center_of_mass_jacobian(model, data, J_com);

    // The Simbody constraints: each loaded foot at its CoP, then the locks.
    std::vector<SimbodyTree::ConstraintAdder> adders;
    std::vector<int> first_constraint(contacts.size(), -1);
    std::vector<Eigen::Vector3d> p_BoP_B(contacts.size());
    std::vector<stance::ContactKinematics<double>> kinematics(contacts.size(), stance::ContactKinematics<double>(n));
    int constraints = 0, contact_rows = 0;
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      const bool loaded = inputs[c].force_G.y() > trial.activation.force_threshold;
      REQUIRE(engine.constraints().activation().contacts[c].loaded == loaded);
      if (!loaded) continue;
      const stance::Transform<double>& X_GB = data.X_GB[static_cast<std::size_t>(feet[c])];
      p_BoP_B[c] = X_GB.R.transpose() * (inputs[c].cop_G - X_GB.p);
      stance::compute_contact_kinematics(model, data, feet[c], p_BoP_B[c], kinematics[c]);
      adders.push_back(stance::testing::contact_constraints(model_case.kind, feet[c], p_BoP_B[c], inputs[c].cop_G, X_GB.R));
      first_constraint[c] = constraints;
      constraints += stance::testing::simbody_constraint_count(model_case.kind);
      contact_rows += model_case.rows;
    }
    const bool flight = contact_rows == 0;
    ++(flight ? flight_frames : loaded_frames);
    if (locks) adders.push_back(stance::testing::hold_coordinates(model, true, locked));
    const int rows = contact_rows + (locks ? static_cast<int>(locked.size()) : 0);
    CHECK(result.rows == rows);
    CHECK(result.rank == rows);

    SimbodyTree sim(model, true, stance::testing::all_of(adders));
    REQUIRE(sim.exact_velocity_terms());
    SimTK::SimbodyMatterSubsystem& matter = sim.matter();

    // q̇ = u for every mobilizer (N = I), so u̇ is q̈.
    sim.set_state(q, u);
    sim.system().realize(sim.state(), SimTK::Stage::Position);
    {
      SimTK::Vector qdot;
      matter.multiplyByN(sim.state(), false, sim.state().getU(), qdot);
      const SimTK::Vector& u_simbody = sim.state().getU();
      for (int i = 0; i < qdot.size(); ++i) REQUIRE(qdot[i] == u_simbody[i]);
    }

    // stance's rows at this frame: each loaded contact's (its model's own rows at its CoP), then the
    // locks' unit rows q̈_i = 0; and the ω'ω' terms by which Simbody's orientation equations (Weld)
    // differ from stance's α = 0 rows (support's simbody_angle_bias), zero for the other rows.
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(rows, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(rows), shift = Eigen::VectorXd::Zero(rows);
    std::vector<int> first_row(contacts.size(), -1);
    {
      int row = 0;
      for (std::size_t c = 0; c < contacts.size(); ++c) {
        if (first_constraint[c] < 0) continue;
        first_row[c] = row;
        contacts[c].contact_model.write_rows(kinematics[c], contacts[c].options, C.middleRows(row, model_case.rows),
                                     b.segment(row, model_case.rows));
        if (!model_case.simbody_rows)  // else stance's own bias holds Simbody's ω'ω' terms
          shift.segment(row, model_case.rows) =
              stance::testing::simbody_angle_bias(model_case.kind, model_case.rows, kinematics[c].w_GB_G, kinematics[c].R_GB);
        row += model_case.rows;
      }
      if (locks)
        for (int c : locked) C(row++, c) = 1.0;
    }
    // The forward-error scale of the KKT solve (see kTolerance), printed.
    const Eigen::VectorXd eig_M = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
    double cond = eig_M.maxCoeff() / eig_M.minCoeff();
    worst.record("(not an error: largest cond(M))", cond);
    if (rows > 0) {
      const Eigen::MatrixXd S = C * M.llt().solve(C.transpose());
      const Eigen::VectorXd eig_S = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues();
      cond *= eig_S.maxCoeff() / eig_S.minCoeff();
    }
    worst.record("(not an error: largest cond(M) cond(S))", cond);

    // Simbody's Weld: in the columns with the measured u (total, velocity) its answer is the engine's
    // plus the constrained response to the ω'ω' terms alone, the solve of M Δq̈ − Cᵀ Δλ = 0,
    // C Δq̈ = Δb with stance's rows C; exactly the engine's in the others (u = 0: no ω').
    Eigen::VectorXd weld_qdd = Eigen::VectorXd::Zero(n), weld_lambda = Eigen::VectorXd::Zero(rows);
    const bool weld_bias = stance::testing::holonomic_angles(model_case.kind) && !model_case.simbody_rows && !flight;
    if (weld_bias) {
      stance::ConstrainedSolver<double> solver(n, rows);
      solver.factor(M, C);
      REQUIRE(solver.rank() == rows);
      Eigen::MatrixXd dqdd(n, 1), dlambda(rows, 1);
      solver.solve(Eigen::MatrixXd::Zero(n, 1), shift, dlambda, dqdd);
      weld_qdd = dqdd.col(0);
      weld_lambda = dlambda.col(0);
      worst.record("(not an error: largest |Simbody's Weld w'w' response in qdd|)", weld_qdd.cwiseAbs().maxCoeff());
    }

    const Eigen::VectorXd tau_total = F_act.rowwise().sum();
    for (int j = 0; j < k; ++j) {
      const std::string& name = names[static_cast<std::size_t>(j)];
      const std::string what = contributor_class(name);
      INFO("contributor " << name);
      const bool moving = name == "total" || name == "velocity";
      const bool gravity = name == "total" || name == "gravity";
      Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
      if (name == "total") tau = tau_total;
      if (j >= 1 && j <= a) tau = F_act.col(j - 1);

      sim.set_state(q, moving ? u : Eigen::VectorXd::Zero(n));
      sim.gravity().setMagnitude(sim.state(), gravity ? g : 0.0);
      const Eigen::VectorXd udot = sim.constrained_dynamics(tau);
      const Eigen::Vector3d com = to_eigen(matter.calcSystemMassCenterAccelerationInGround(sim.state()));

      Eigen::VectorXd qdd = result.qdd.col(j);
      Eigen::Vector3d com_stance = result.com.col(j);
      if (weld_bias && moving) {
        qdd += weld_qdd;
        com_stance += J_com * weld_qdd;
      }
      auto check = [&](const std::string& quantity, const Eigen::MatrixXd& stance_value, const Eigen::MatrixXd& simbody_value) {
        const double e = relative_error(stance_value, simbody_value);
        worst.record(quantity + " [" + what + (flight ? ", flight" : "") + "]", e);
        INFO(quantity << ": relative error " << e << "\nstance:\n"
                      << stance_value.transpose() << "\nSimbody:\n"
                      << simbody_value.transpose());
        CHECK(e <= kTolerance);
      };
      check("qdd", qdd, udot);
      // Simbody's u̇ meets stance's rows, their bias (and Simbody's ω'ω' terms) in the moving columns.
      if (rows > 0)
        check("stance rows C qdd = b at Simbody's udot", C * udot,
              moving ? Eigen::VectorXd(b + shift) : Eigen::VectorXd::Zero(rows));
      check("mass-centre acceleration", com_stance, com);
      if (locks) {  // the ConstantSpeed constraints hold the mobilities of the locked coordinates
        Eigen::VectorXd held(static_cast<Eigen::Index>(locked.size()));
        for (std::size_t i = 0; i < locked.size(); ++i) held(static_cast<Eigen::Index>(i)) = udot(locked[i]);
        check("Simbody's udot of the locked coordinates (= 0)", held, Eigen::VectorXd::Zero(held.size()));
      }
      for (std::size_t c = 0; c < contacts.size(); ++c) {
        stance::Vector6<double> w_stance = result.reactions[c].col(j);
        if (first_constraint[c] < 0) {
          CHECK(w_stance.isZero(0.0));  // no rows, no reaction
          continue;
        }
        if (weld_bias && moving) {  // Weld rows HoldX..Z (force), HoldRotX..Z (moment), ground axes, at the CoP
          w_stance.head<3>() += weld_lambda.segment<3>(first_row[c] + 3);
          w_stance.tail<3>() += weld_lambda.segment<3>(first_row[c]);
        }
        const stance::Vector6<double> w_simbody =
            stance::testing::simbody_reaction(sim, feet[c], data.X_GB[static_cast<std::size_t>(feet[c])].p, inputs[c].cop_G,
                                              first_constraint[c], stance::testing::simbody_constraint_count(model_case.kind));
        check("reaction at the CoP (moment, force)", w_stance, w_simbody);
      }
    }
  }
  worst.print(title.c_str());
  std::printf("  %d loaded frames, %d flight frames, %d contributors each\n", loaded_frames, flight_frames, k);
  CHECK(loaded_frames >= 4);
  CHECK(flight_frames >= 1);
}

const ContactModelCase kRolling{"rolling", SimbodyContact::Rolling, 4};
const ContactModelCase kPoint{"point", SimbodyContact::Point, 3};
const ContactModelCase kWeld{"weld", SimbodyContact::Weld, 6};
const ContactModelCase kWeldSimbodyRows{"weld", SimbodyContact::Weld, 6, true};

}  // namespace

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Rolling, no locks", "[simbody][iaa][trial]") {
  cross_check_frames(kRolling, false);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Point, no locks", "[simbody][iaa][trial]") {
  cross_check_frames(kPoint, false);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Weld, no locks", "[simbody][iaa][trial]") {
  cross_check_frames(kWeld, false);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Rolling, with locks", "[simbody][iaa][trial]") {
  cross_check_frames(kRolling, true);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Point, with locks", "[simbody][iaa][trial]") {
  cross_check_frames(kPoint, true);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Weld, with locks", "[simbody][iaa][trial]") {
  cross_check_frames(kWeld, true);
}

TEST_CASE("iaa::Engine on the running trial agrees with Simbody per contributor: Weld with Simbody's rows, exactly",
          "[simbody][iaa][trial]") {
  cross_check_frames(kWeldSimbodyRows, false);
  cross_check_frames(kWeldSimbodyRows, true);
}
