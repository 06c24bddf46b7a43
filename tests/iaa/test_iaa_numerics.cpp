// Numerical edge cases of the IAA engine never give silent wrong answers: redundant
// and conflicting rows solve to finite answers with their rank and conditioning reported; a singular
// or near-singular M is reported with the coordinate and the body; a loaded foot far from its CoP is
// flagged; a non-finite output throws naming the quantity and the contributor. On the reference gait
// model (examples/), the planar 10-dof model and the running IAA trial bundled in data/.

#include "support/allocation_counter.hpp"
#include "support/data_files.hpp"
#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <stance/samples/reference_gait_model.hpp>
#include <stance/trial/analyze.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace stance;
using contact::Contact;
using stance::testing::relative_error;

namespace {

const std::string kRunning = stance::testing::data_path("running_hamner2010_subject02_iaa/");

/// A point in the calcaneus frame of the reference model's foot (under the heel), in ground.
Eigen::Vector3d foot_point(const Model<double>& model, const Eigen::VectorXd& q, const char* body, const Eigen::Vector3d& p_B) {
  Data<double> data(model);
  forward_kinematics(model, data, q);
  return data.X_GB[static_cast<std::size_t>(model.body_index(body))].apply(p_B);
}

contact::ContactInput loaded_at(const Eigen::Vector3d& cop_G, double load = 700.0) {
  contact::ContactInput in;
  in.cop_G = cop_G;
  in.force_G = Eigen::Vector3d(0.05 * load, load, 0.01 * load);
  return in;
}

/// κ₂ of the kept part of S = C M⁻¹ Cᵀ, computed independently with Eigen: the ratio of its largest
/// eigenvalue to its smallest one above 1e-9 of the largest (the others are the redundant directions).
double schur_kappa(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C) {
  const Eigen::MatrixXd S = C * Eigen::LLT<Eigen::MatrixXd>(M).solve(C.transpose());
  const Eigen::VectorXd e = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues();
  double smallest = e.maxCoeff();
  for (Eigen::Index i = 0; i < e.size(); ++i)
    if (e(i) > 1e-9 * e.maxCoeff()) smallest = std::min(smallest, e(i));
  return e.maxCoeff() / smallest;
}

template <class S> void check_finite(const iaa::FrameResult<S>& r) {
  CHECK(r.qdd.allFinite());
  CHECK(r.com.allFinite());
  for (const auto& R : r.reactions) CHECK(R.allFinite());
  for (const auto& B : r.bodies) CHECK(B.allFinite());
}

/// The wrench [M; F] at `from` moved to `to` (both ground, m): M' = M + (from − to) × F.
Eigen::Matrix<double, 6, 1> moved(const Eigen::Matrix<double, 6, 1>& w, const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  Eigen::Matrix<double, 6, 1> out = w;
  out.head<3>() += (from - to).cross(w.tail<3>());
  return out;
}

/// The reference gait model's 8 locked coordinates move: the tests below are about the contact rows'
/// algebra alone (their counts, ranks and pivots), which the lock rows would only add to.
iaa::EngineOptions free_locks() {
  iaa::EngineOptions options;
  options.free_locked_coordinates = true;
  return options;
}

Eigen::MatrixXd actuator_forces(int n, int columns, std::uint64_t seed) {
  stance::testing::Rng rng(seed);
  Eigen::MatrixXd F(n, columns);
  for (int j = 0; j < columns; ++j) F.col(j) = rng.vector(n, 40.0);
  return F;
}

}  // namespace

TEST_CASE("Two Welds on one foot: 12 rows of rank 6, the one-Weld answer, finite", "[iaa][numerics]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Eigen::VectorXd q = samples::reference_gait_pose();
  stance::testing::Rng rng(11);
  const Eigen::VectorXd u = rng.vector(model.nv(), 1.0);
  const Eigen::MatrixXd F = actuator_forces(model.nv(), 3, 12);
  const Eigen::Vector3d heel = foot_point(model, q, "calcn_r", Eigen::Vector3d(0.05, -0.03, 0.0));
  const Eigen::Vector3d ball = foot_point(model, q, "calcn_r", Eigen::Vector3d(0.17, -0.03, 0.01));

  iaa::Engine<double> one(model, {Contact<double>::at_cop<contact::Weld>("heel", "calcn_r")}, {"a", "b", "c"}, free_locks());
  const iaa::FrameResult<double> single = one.analyze(q, u, {loaded_at(heel)}, F);
  REQUIRE(single.rows == 6);
  CHECK(single.rank == 6);
  CHECK_FALSE(single.weighted);
  // The pivot ratio never exceeds κ₂ of S: the largest pivot is S's largest diagonal entry (≤ λ_max)
  // and every kept pivot is a diagonal entry of a Schur complement of S (≥ λ_min).
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, q);
  const double kappa = schur_kappa(M, one.constraints().active_rows());
  CHECK(single.schur_condition >= 1.0);
  CHECK(single.schur_condition <= kappa * (1 + 1e-9));

  auto two_welds = [&] {
    return std::vector<Contact<double>>{Contact<double>::at_cop<contact::Weld>("heel", "calcn_r"),
                                        Contact<double>::at_cop<contact::Weld>("ball", "calcn_r")};
  };
  SECTION("at two CoPs: a rigid foot is fixed by either Weld, the second adds no direction") {
    iaa::Engine<double> two(model, two_welds(), {"a", "b", "c"}, free_locks());
    // Both Welds hold the spatial acceleration of calcn_r at zero: the rows of one are those of the
    // other moved by the rigid offset between the CoPs, so the 12 rows span 6 directions.
    {
      // While the foot turns (u ≠ 0) their biases conflict: α = 0 and a zero acceleration at two
      // points would need a zero centripetal ω × (ω × r) between them. Least squares: finite.
      const iaa::FrameResult<double>& r = two.analyze(q, u, {loaded_at(heel), loaded_at(ball)}, F);
      CHECK(r.rows == 12);
      CHECK(r.rank == 6);
      check_finite(r);
      CHECK(r.superposition_qdd < 1e-9);
      CHECK(r.superposition_reaction < 1e-8);
      CHECK(r.com_two_way < 1e-9);
    }
    // At rest the rows are consistent: the unique q̈ of the problem without the redundant rows, and
    // the two reactions together are the single Weld's reaction, whatever their split.
    const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.nv());
    const iaa::FrameResult<double> alone = one.analyze(q, rest, {loaded_at(heel)}, F);
    const iaa::FrameResult<double>& r = two.analyze(q, rest, {loaded_at(heel), loaded_at(ball)}, F);
    CHECK(r.rank == 6);
    CHECK(relative_error(r.qdd, alone.qdd) < 1e-9);
    CHECK(relative_error(r.com, alone.com) < 1e-9);
    for (int j = 0; j < two.columns(); ++j) {
      const Eigen::Matrix<double, 6, 1> sum = r.reactions[0].col(j) + moved(r.reactions[1].col(j), ball, heel);
      CHECK(relative_error(sum, alone.reactions[0].col(j)) < 1e-8);
    }
    CHECK(r.superposition_qdd < 1e-9);
  }
  SECTION("at one CoP: exactly duplicated rows keep the one-Weld pivots, and halve the reaction") {
    iaa::Engine<double> two(model, two_welds(), {"a", "b", "c"}, free_locks());
    const iaa::FrameResult<double>& r = two.analyze(q, u, {loaded_at(heel), loaded_at(heel)}, F);
    CHECK(r.rows == 12);
    CHECK(r.rank == 6);
    // S = [S1 S1; S1 S1]: after each pivot its copy's diagonal is eliminated to rounding, so the kept
    // pivots are those of S1 alone, and so is their ratio.
    CHECK(std::abs(r.schur_condition - single.schur_condition) <= 1e-6 * single.schur_condition);
    check_finite(r);
    CHECK(relative_error(r.qdd, single.qdd) < 1e-9);
    // Least-norm multipliers of duplicated rows: half the reaction in each copy.
    CHECK(relative_error(r.reactions[0], 0.5 * single.reactions[0]) < 1e-8);
    CHECK(relative_error(r.reactions[1], 0.5 * single.reactions[0]) < 1e-8);
  }
}

TEST_CASE("MultiPoint with all five points active: 15 rows of rank 6, hard and weighted", "[iaa][numerics]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Eigen::VectorXd q = samples::reference_gait_pose();
  contact::MultiPoint five = contact::MultiPoint::gait2392(false);
  five.zero_weight_radius = 1.0;  // every point keeps a positive weight: all five are active
  five.rows = contact::MultiPointRows::BallAtEachPoint;  // a Ball at each point, at the points as given
  five.points_at_cop_height = false;
  const Eigen::Vector3d cop = foot_point(model, q, "calcn_r", Eigen::Vector3d(0.12, -0.03, 0.0));
  const Eigen::MatrixXd F = actuator_forces(model.nv(), 2, 21);

  // Why rank 6: each Ball row is a component of a point's acceleration a_P = a_O + α × r_P (+ bias),
  // linear in the foot's spatial acceleration (α, a_O): 15 rows of one rigid body span at most its 6
  // directions, and three non-collinear points (the gait2392 points are not collinear) reach all 6.
  for (contact::SolveMethod method : {contact::SolveMethod::Hard, contact::SolveMethod::WeightedLeastSquares}) {
    CAPTURE(static_cast<int>(method));
    iaa::EngineOptions options = free_locks();
    options.contacts.method = method;
    iaa::Engine<double> engine(model, {Contact<double>::time_dependent("right", "calcn_r", five)}, {"a", "b"}, options);
    stance::testing::Rng rng(5);
    const Eigen::VectorXd u = rng.vector(model.nv(), 1.0);
    // With u ≠ 0 the five points' rows conflict (no rigid motion has a zero acceleration at five
    // points while it rotates): least squares, still finite.
    const iaa::FrameResult<double> moving = engine.analyze(q, u, {loaded_at(cop)}, F);
    CHECK(moving.rows == 15);
    CHECK(moving.rank == 6);
    CHECK(moving.weighted == (method == contact::SolveMethod::WeightedLeastSquares));
    CHECK(moving.schur_condition >= 1.0);
    CHECK(std::isfinite(moving.schur_condition));
    check_finite(moving);
    CHECK(moving.superposition_qdd < 1e-9);
    CHECK(moving.superposition_reaction < 1e-8);
  }

  // At rest the five points fix the foot exactly as a Weld does: the same q̈ in the hard solve, and
  // the kept pivots' ratio below κ₂ of the kept part of S.
  iaa::EngineOptions hard = free_locks();
  hard.contacts.method = contact::SolveMethod::Hard;
  iaa::Engine<double> multi(model, {Contact<double>::time_dependent("right", "calcn_r", five)}, {"a", "b"}, hard);
  iaa::Engine<double> weld(model, {Contact<double>::at_cop<contact::Weld>("right", "calcn_r")}, {"a", "b"}, free_locks());
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.nv());
  const iaa::FrameResult<double> a = multi.analyze(q, rest, {loaded_at(cop)}, F);
  const iaa::FrameResult<double>& b = weld.analyze(q, rest, {loaded_at(cop)}, F);
  CHECK(a.rank == 6);
  CHECK(relative_error(a.qdd, b.qdd) < 1e-9);
  CHECK(relative_error(a.reactions[0], b.reactions[0]) < 1e-8);
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, q);
  CHECK(a.schur_condition <= schur_kappa(M, multi.constraints().active_rows()) * (1 + 1e-9));
}

TEST_CASE("Both feet welded on the planar 10-dof model: 12 rows of rank 6", "[iaa][numerics]") {
  const io::OsimModel osim = io::read_osim(stance::testing::data_path("walking_gait10dof18musc_subject01/gait10dof18musc.osim"));
  const Model<double>& model = osim.model;
  REQUIRE(model.nv() == 10);  // pelvis tilt, tx, ty; hip, knee, ankle per leg; lumbar
  const io::Table ik = io::read_storage(stance::testing::data_path("walking_gait10dof18musc_subject01/subject01_walk_IK.mot"));
  const Eigen::MatrixXd qs = io::coordinates_from_table(model, ik, io::StateKind::Value, io::AngleUnits::FromHeader, false, nullptr);
  const Eigen::VectorXd q = qs.row(qs.rows() / 2).transpose();
  stance::testing::Rng rng(3);
  const Eigen::VectorXd u = rng.vector(model.nv(), 1.0);
  const Eigen::MatrixXd F = actuator_forces(model.nv(), 2, 31);
  auto welds = [] {
    return std::vector<Contact<double>>{Contact<double>::at_cop<contact::Weld>("right", "calcn_r"),
                                        Contact<double>::at_cop<contact::Weld>("left", "calcn_l")};
  };
  const std::vector<contact::ContactInput> in = {
      loaded_at(foot_point(model, q, "calcn_r", Eigen::Vector3d(0.1, -0.03, 0.0))),
      loaded_at(foot_point(model, q, "calcn_l", Eigen::Vector3d(0.1, -0.03, 0.0)))};
  // The hard solve takes at most n rows and says so; the weighted solve takes any number.
  iaa::Engine<double> hard(model, welds(), {"a", "b"});
  CHECK_THROWS_WITH(hard.analyze(q, u, in, F), Catch::Contains("12 active rows, more than the model's 10 degrees of freedom"));
  iaa::EngineOptions weighted;
  weighted.contacts.method = contact::SolveMethod::WeightedLeastSquares;
  iaa::Engine<double> engine(model, welds(), {"a", "b"}, weighted);
  const iaa::FrameResult<double>& r = engine.analyze(q, u, in, F);
  CHECK(r.weighted);
  // Why: 12 rows on a loop of 9 degrees of freedom (pelvis 3, each leg 3) over-constrain the pelvis
  // chain. Every joint of the model turns about ground Z or translates in XY, so each foot's rows
  // along Z and about X and Y vanish identically; the in-plane 3 + 3 are independent (each leg's hip,
  // knee and ankle move its foot in all three planar directions).
  CHECK(r.rows == 12);
  CHECK(r.rank == 6);
  CHECK(r.schur_condition >= 1.0);
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, q);
  CHECK(r.schur_condition <= schur_kappa(M, engine.constraints().active_rows()) * (1 + 1e-9));
  check_finite(r);
  CHECK(r.superposition_qdd < 1e-9);
  CHECK(r.superposition_reaction < 1e-8);
  // Finite with loaded feet and the model's own mass properties.
  CHECK(r.mass_pivot_ratio > 1e-5);
}

namespace {

MassProperties<double> mass(double m, double inertia) {
  return MassProperties<double>(m, Eigen::Vector3d(0, -0.25, 0), Eigen::Matrix3d::Identity() * inertia);
}

/// Ground → thigh (1 kg) → shank → foot, pins about Z; the shank and the foot with the given masses.
Model<double> chain(double shank_mass, double shank_inertia) {
  ModelBuilder<double> builder("chain");
  const Transform<double> below(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.5, 0));
  builder.add_body("thigh", "ground", Joint<double>::pin("hip", "hip_flexion"), mass(1.0, 0.02));
  builder.add_body("shank", "thigh", Joint<double>::pin("knee", "knee_angle"), mass(shank_mass, shank_inertia), below);
  builder.add_body("foot", "shank", Joint<double>::pin("ankle", "ankle_angle"), mass(shank_mass, shank_inertia), below);
  return builder.build();
}

}  // namespace

TEST_CASE("A singular or near-singular M is reported with the coordinate and the body", "[iaa][numerics]") {
  const Eigen::MatrixXd none = Eigen::MatrixXd::Zero(3, 0);
  const Eigen::Vector3d q(0.3, -0.4, 0.2), u(0.5, 0.1, -0.2);
  SECTION("a zero-mass chain below the knee") {
    const Model<double> model = chain(0.0, 0.0);
    iaa::Engine<double> engine(model, {}, {});
    // M's rows of knee_angle and ankle_angle are zero: the first zero pivot is the knee's.
    CHECK_THROWS_AS(engine.analyze(q, u, {}, none), std::invalid_argument);
    CHECK_THROWS_WITH(engine.analyze(q, u, {}, none),
                      Catch::Contains("M is singular at coordinate 'knee_angle' (joint 'knee' of body 'shank')"));
  }
  SECTION("a nearly massless chain (1e-14 kg) is reported, not solved to huge accelerations") {
    const Model<double> model = chain(1e-14, 0.0);
    iaa::Engine<double> engine(model, {}, {});
    // The knee's pivot is about m r² = 1e-14 · 0.0625 kg·m², ~1e-16 of the hip's diagonal: below ε^(3/4).
    CHECK_THROWS_WITH(engine.analyze(q, u, {}, none), Catch::Contains("coordinate 'knee_angle' (joint 'knee' of body 'shank')"));
  }
  SECTION("a light but real chain (1 g) passes, with its pivot ratio reported") {
    const Model<double> model = chain(1e-3, 1e-7);
    iaa::Engine<double> engine(model, {}, {});
    const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, none);
    CHECK(r.qdd.allFinite());
    // About (1e-3 · 0.0625 + 1e-7) / (hip's diagonal ≈ 1 · 0.0625 + 0.02 + masses below): ~1e-4–1e-3.
    CHECK(r.mass_pivot_ratio > 1e-5);
    CHECK(r.mass_pivot_ratio < 1e-2);
  }
  SECTION("a massless body on a free joint") {
    ModelBuilder<double> builder("floating");
    builder.add_body("base", "ground", Joint<double>::pin("pin", "swing"), mass(2.0, 0.05));
    builder.add_body("marker", "base", Joint<double>::free("float", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                     MassProperties<double>(0.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()));
    const Model<double> model = builder.build();
    iaa::Engine<double> engine(model, {}, {});
    const Eigen::VectorXd q7 = Eigen::VectorXd::Constant(7, 0.1), u7 = Eigen::VectorXd::Zero(7);
    CHECK_THROWS_WITH(engine.analyze(q7, u7, {}, Eigen::MatrixXd::Zero(7, 0)),
                      Catch::Contains("M is singular at coordinate 'rx' (joint 'float' of body 'marker')"));
  }
  SECTION("a model whose default pose overflows M") {
    // A bead on a turning rod, 1e300 m out: the rod's inertia about its pin, m x², overflows.
    ModelBuilder<double> builder("far");
    builder.add_body("rod", "ground", Joint<double>::pin("hinge", "theta"), mass(1.0, 0.01));
    builder.add_body("bead", "rod", Joint<double>::slider("rail", "x"), mass(1.0, 0.01));
    builder.coordinate("x").default_value = 1e300;
    const Model<double> model = builder.build();
    iaa::Engine<double> engine(model, {}, {});
    CHECK_THROWS_WITH(engine.analyze(model.default_q(), Eigen::Vector2d::Zero(), {}, Eigen::MatrixXd::Zero(2, 0)),
                      Catch::Contains("M is not finite at (coordinate 'theta' (joint 'hinge' of body 'rod')"));
  }
  SECTION("the tolerance is an option, checked") {
    const Model<double> model = chain(1e-3, 1e-7);
    iaa::EngineOptions strict;
    strict.mass_pivot_tolerance = 0.5;  // nothing light passes
    iaa::Engine<double> engine(model, {}, {}, strict);
    CHECK(engine.mass_pivot_tolerance() == 0.5);
    CHECK_THROWS_WITH(engine.analyze(q, u, {}, none), Catch::Contains("coordinate 'knee_angle'"));
    strict.mass_pivot_tolerance = 1.0;
    CHECK_THROWS_WITH(iaa::Engine<double>(model, {}, {}, strict), Catch::Contains("mass_pivot_tolerance is 1"));
    iaa::Engine<double> plain(model, {}, {});
    CHECK(plain.mass_pivot_tolerance() == Approx(std::pow(2.220446049250313e-16, 0.75)));
  }
}

namespace {

struct RunningFrame {
  io::OsimModel osim;
  Eigen::VectorXd q, u;
  std::vector<contact::ContactInput> inputs;
  double time = 0.0;
};

/// Row `row` of the running IAA trial's CMC states, with the measured loads of both feet at its time.
RunningFrame running_frame(Eigen::Index row) {
  RunningFrame f{io::read_osim(kRunning + "subject02_running_RRA_cycle02_sim02_07_v232.osim"), {}, {}, {}, 0.0};
  const trial::TrialKinematics kin =
      trial::kinematics_from_states(f.osim.model, io::read_storage(kRunning + "subject02_running_CMC_states_at_IAA_times.sto"));
  const trial::GroundReactions loads = trial::GroundReactions::read(kRunning + "subject02_grf_HiFreq.xml", f.osim.model);
  f.time = kin.time[static_cast<std::size_t>(row)];
  f.q = kin.q.row(row).transpose();
  f.u = kin.u.row(row).transpose();
  for (std::size_t c = 0; c < 2; ++c) {
    const auto w = loads.wrench(c, f.time);
    contact::ContactInput in;
    in.cop_G = w.p_GoP_G;
    in.force_G = w.force_G;
    f.inputs.push_back(in);
  }
  return f;
}

std::vector<Contact<double>> running_contacts() {
  const contact::ActivationParameters p{15.0, 0.65, 0.01};  // the IAA setup's threshold, μ and radius
  return {Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
          Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
}

}  // namespace

TEST_CASE("A loaded foot far from its CoP is flagged, not rejected", "[iaa][numerics][trial]") {
  // Row 12 of the states, t = 0.8455 s: mid left stance (PROVENANCE: left stance ≈ 0.752–1.010 s,
  // no right stance), about 1.45 kN on the left foot.
  RunningFrame f = running_frame(12);
  const Model<double>& model = f.osim.model;
  REQUIRE(f.time == Approx(0.8455));
  iaa::EngineOptions options;
  options.contacts.policy = contact::ActivationPolicy::OpenSim;
  iaa::Engine<double> engine(model, running_contacts(), {}, options);
  const Eigen::MatrixXd none = Eigen::MatrixXd::Zero(model.nv(), 0);

  // The left CoP in the calcaneus frame, computed here from the kinematics.
  Data<double> data(model);
  forward_kinematics(model, data, f.q);
  const Transform<double>& X = data.X_GB[static_cast<std::size_t>(model.body_index("calcn_l"))];
  const double distance = (X.R.transpose() * (f.inputs[1].cop_G - X.p)).norm();
  REQUIRE(f.inputs[1].force_G.y() > 1000.0);
  {
    const iaa::FrameResult<double>& r = engine.analyze(f.q, f.u, f.inputs, none);
    REQUIRE(r.contacts.size() == 2);
    CHECK_FALSE(r.contacts[0].loaded);  // the right foot is in swing: not loaded, not checked
    CHECK(std::isnan(r.contacts[0].cop_distance));
    CHECK_FALSE(r.contacts[0].far);
    CHECK(r.contacts[1].loaded);
    CHECK(r.contacts[1].cop_distance == Approx(distance).epsilon(1e-12));
    CHECK(r.contacts[1].cop_distance < 0.25);  // under the foot, heel to toes
    CHECK_FALSE(r.contacts[1].far);
  }
  // The same frame with the left CoP moved 0.5 m forward: by the triangle inequality it is at least
  // 0.5 − distance > 0.40 m from the calcaneus origin, so the flag must be on; the frame still solves.
  f.inputs[1].cop_G.x() += 0.5;
  const iaa::FrameResult<double>& r = engine.analyze(f.q, f.u, f.inputs, none);
  CHECK(r.contacts[1].loaded);
  CHECK(r.contacts[1].cop_distance >= 0.5 - distance - 1e-12);
  CHECK(r.contacts[1].far);
  CHECK_FALSE(r.contacts[0].far);
  check_finite(r);
  // A threshold of the user's: the same distance passes with a 1 m limit.
  iaa::EngineOptions loose = options;
  loose.max_cop_distance = 1.0;
  iaa::Engine<double> relaxed(model, running_contacts(), {}, loose);
  CHECK_FALSE(relaxed.analyze(f.q, f.u, f.inputs, none).contacts[1].far);
  loose.max_cop_distance = std::nan("");
  CHECK_THROWS_WITH(iaa::Engine<double>(model, running_contacts(), {}, loose), Catch::Contains("max_cop_distance"));
}

TEST_CASE("A non-finite output from finite input throws naming the quantity and the contributor", "[iaa][numerics]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Eigen::VectorXd q = samples::reference_gait_pose();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.nv(), 0.2);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(model.nv(), 2);
  F(model.coordinate_index("hip_flexion_r"), 0) = 30.0;
  // 1e308 N·m on the toes, whose Cholesky pivot is ~6e-4 kg·m²: M⁻¹F overflows to ±inf, then NaN
  // (with the toes free: their lock's multiplier would take the moment).
  F(model.coordinate_index("mtp_angle_r"), 1) = 1e308;
  const Eigen::Vector3d heel = foot_point(model, q, "calcn_l", Eigen::Vector3d(0.05, -0.03, 0.0));
  SECTION("in flight: q̈ of the huge actuator's column") {
    iaa::Engine<double> engine(model, {}, {"hip", "huge"}, free_locks());
    CHECK_THROWS_AS(engine.analyze(q, u, {}, F), std::invalid_argument);
    CHECK_THROWS_WITH(engine.analyze(q, u, {}, F), Catch::Contains("contributor 'huge': q̈ of coordinate '") &&
                                                       Catch::Contains("is not finite"));
  }
  SECTION("in stance: the huge column is named, not total, not a finite column") {
    iaa::Engine<double> engine(model, {Contact<double>::at_cop<contact::Weld>("left", "calcn_l")}, {"hip", "huge"}, free_locks());
    CHECK_THROWS_WITH(engine.analyze(q, u, {loaded_at(heel)}, F),
                      Catch::Contains("contributor 'huge'") && Catch::Contains("is not finite"));
    // The same engine without the huge column is finite again.
    F(model.coordinate_index("mtp_angle_r"), 1) = 1.0;
    check_finite(engine.analyze(q, u, {loaded_at(heel)}, F));
  }
  SECTION("λ-only path: the mass-centre or body output is checked too") {
    iaa::EngineOptions fast = free_locks();
    fast.compute_qdd = false;
    fast.bodies = {"toes_r"};
    iaa::Engine<double> engine(model, {}, {"hip", "huge"}, fast);
    CHECK_THROWS_WITH(engine.analyze(q, u, {}, F), Catch::Contains("contributor 'huge'") &&
                                                       (Catch::Contains("mass-centre") || Catch::Contains("body 'toes_r'")));
  }
}

TEST_CASE("A non-finite output in a trial names the frame time, the contributor and the quantity", "[iaa][numerics][trial]") {
  const io::OsimModel osim = io::read_osim(kRunning + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::TrialKinematics kin =
      trial::kinematics_from_states(model, io::read_storage(kRunning + "subject02_running_CMC_states_at_IAA_times.sto"));
  const trial::GroundReactions loads = trial::GroundReactions::read(kRunning + "subject02_grf_HiFreq.xml", model);
  trial::TrialOptions options;
  options.engine.contacts.policy = contact::ActivationPolicy::OpenSim;
  const int toes = model.coordinate_index("mtp_angle_l");
  options.extra.names = {"huge"};
  options.extra.forces = [toes](double, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) { F(toes, 0) = 1e308; };
  const std::vector<Eigen::Index> rows = {12};
  try {
    trial::analyze_trial(model, kin, rows, running_contacts(), &loads, nullptr, options);
    FAIL("expected the overflow to be reported");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("frame at t = 0.8455 s (row 12)"));
    CHECK_THAT(e.what(), Catch::Contains("contributor 'huge'"));
    CHECK_THAT(e.what(), Catch::Contains("is not finite"));
  }
  // Without the overflow the frame reports its rows, rank and flags.
  options.extra.forces = [toes](double, Eigen::Index, Eigen::Ref<Eigen::MatrixXd> F) { F(toes, 0) = 1.0; };
  const trial::TrialResult ok = trial::analyze_trial(model, kin, rows, running_contacts(), &loads, nullptr, options);
  REQUIRE(ok.frames.size() == 1);
  const iaa::FrameResult<double>& r = ok.frames[0].result;
  CHECK(r.rows == ok.frames[0].activation.rows);
  CHECK(r.rank == r.rows);  // Rolling rows of one foot: independent
  CHECK(r.rows > 0);
  CHECK_FALSE(r.contacts[1].far);
}

TEMPLATE_LIST_TEST_CASE("The checks compile and hold in every scalar: two Welds, rank 6", "[iaa][numerics]",
                        stance::testing::Scalars) {
  using S = TestType;
  const Model<S> model = samples::make_reference_gait_model().template cast<S>();
  const Model<double> reference = samples::make_reference_gait_model();
  const Eigen::VectorXd q = samples::reference_gait_pose();
  const VectorX<S> qs = q.cast<double>().unaryExpr([](double x) { return S(x); });
  const VectorX<S> us = VectorX<S>::Constant(model.nv(), S(0.3));
  const Eigen::Vector3d heel = foot_point(reference, q, "calcn_r", Eigen::Vector3d(0.05, -0.03, 0.0));
  const Eigen::Vector3d ball = foot_point(reference, q, "calcn_r", Eigen::Vector3d(0.17, -0.03, 0.01));
  iaa::Engine<S> engine(model, {Contact<S>::template at_cop<contact::Weld>("heel", "calcn_r"),
                                Contact<S>::template at_cop<contact::Weld>("ball", "calcn_r")},
                        {"a"});
  MatrixX<S> F = MatrixX<S>::Zero(model.nv(), 1);
  F(model.coordinate_index("knee_angle_r"), 0) = S(20);
  const iaa::FrameResult<S>& r = engine.analyze(qs, us, {loaded_at(heel), loaded_at(ball)}, F);
  // The two Welds' 12 rows of rank 6, and the model's 8 locked coordinates, held by default: 8 more
  // rows, independent of the Welds' (each moves one joint that no Weld row reaches alone).
  constexpr int kLocks = 8;
  REQUIRE(static_cast<int>(engine.constraints().locked_coordinates().size()) == kLocks);
  CHECK(r.rows == 12 + kLocks);
  CHECK(r.rank == 6 + kLocks);
  // Held to rounding relative to the column's scale (the rows are solved, not substituted).
  double scale = 1.0;
  for (Eigen::Index i = 0; i < r.qdd.rows(); ++i) scale = std::max(scale, std::abs(static_cast<double>(scalar_value(r.qdd(i, 0)))));
  for (const std::string& name : engine.constraints().locked_coordinates())
    CHECK(std::abs(static_cast<double>(scalar_value(r.qdd(model.coordinate_index(name), 0)))) < stance::testing::algebra_tolerance<S>() * scale);
  CHECK(r.mass_pivot_ratio > engine.mass_pivot_tolerance());
  CHECK(r.contacts[0].cop_distance < 0.1);
  CHECK_FALSE(r.contacts[1].far);
  // The λ path (no q̈; Engine::solve_outputs_from_multipliers) gives the same outputs in every scalar.
  iaa::EngineOptions lambda_only;
  lambda_only.compute_qdd = false;
  lambda_only.bodies = {"pelvis"};
  iaa::Engine<S> fast(model, {Contact<S>::template at_cop<contact::Weld>("heel", "calcn_r"),
                              Contact<S>::template at_cop<contact::Weld>("ball", "calcn_r")},
                      {"a"}, lambda_only);
  const iaa::FrameResult<S>& f = fast.analyze(qs, us, {loaded_at(heel), loaded_at(ball)}, F);
  CHECK(f.rank == 6 + kLocks);
  const double tolerance = stance::testing::algebra_tolerance<S>();
  CHECK(relative_error(f.com, r.com) < tolerance);
  for (std::size_t c = 0; c < r.reactions.size(); ++c) CHECK(relative_error(f.reactions[c], r.reactions[c]) < tolerance);
  // The actuator given by its one entry: the same entries as the dense column, the same outputs.
  const Eigen::Matrix<S, 3, Eigen::Dynamic> com = f.com;
  SparseColumns<S> entries(model.nv(), 1);
  const int knee = model.coordinate_index("knee_angle_r");
  const S force = S(20);
  entries.set_entries(0, 1, &knee, &force);
  iaa::Engine<S> by_entries(model, {Contact<S>::template at_cop<contact::Weld>("heel", "calcn_r"),
                                    Contact<S>::template at_cop<contact::Weld>("ball", "calcn_r")},
                            {"a"}, lambda_only);
  const iaa::FrameResult<S>& e = by_entries.analyze(qs, us, {loaded_at(heel), loaded_at(ball)}, entries);
  CHECK(relative_error(e.com, com) <= tolerance);
  CHECK(e.superposition_com < tolerance);
  MatrixX<S> huge = F;
  huge(model.coordinate_index("mtp_angle_r"), 0) = S(std::numeric_limits<float>::max());
  huge(model.coordinate_index("mtp_angle_l"), 0) = S(std::numeric_limits<float>::max());
  if constexpr (std::is_same_v<S, float>) {
    CHECK_THROWS_WITH(engine.analyze(qs, us, {loaded_at(heel), loaded_at(ball)}, huge), Catch::Contains("contributor 'a'"));
  }
}

TEST_CASE("The engine's checks allocate nothing in a frame, hard and weighted", "[iaa][numerics][allocation]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Eigen::VectorXd q = samples::reference_gait_pose();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.nv(), 0.3);
  const Eigen::MatrixXd F = actuator_forces(model.nv(), 40, 41);
  std::vector<std::string> names;
  for (int j = 0; j < 40; ++j) names.push_back("a" + std::to_string(j));
  const std::vector<contact::ContactInput> in = {
      loaded_at(foot_point(model, q, "calcn_r", Eigen::Vector3d(0.1, -0.03, 0.0))),
      loaded_at(foot_point(model, q, "calcn_l", Eigen::Vector3d(0.1, -0.03, 0.0)))};
  iaa::EngineOptions weighted;
  weighted.bodies = {"pelvis", "toes_l"};
  iaa::Engine<double> hard(model, {Contact<double>::at_cop<contact::Weld>("right", "calcn_r"),
                                   Contact<double>::at_cop<contact::Rolling>("left", "calcn_l")},
                           names, weighted);
  iaa::Engine<double> multi(model, {Contact<double>::time_dependent("right", "calcn_r", contact::SinglePoint{}),
                                    Contact<double>::time_dependent("left", "calcn_l", contact::MultiPoint::gait2392(true))},
                            names, weighted);
  for (iaa::Engine<double>* engine : {&hard, &multi}) {
    engine->analyze(q, u, in, F);  // warm-up
    const iaa::FrameResult<double>* result = nullptr;
    namespace counter = stance::testing::allocation_counter;
    const counter::Count during = counter::measure([&] { result = &engine->analyze(q, u, in, F); });
    const iaa::FrameResult<double>& r = *result;
    CAPTURE(r.weighted, r.rows, r.rank, during.allocations, during.bytes, during.frees);
    if (counter::active()) {
      CHECK(during.allocations == 0);
      CHECK(during.bytes == 0);
      CHECK(during.frees == 0);
    } else {
      WARN("allocation counting is off (a sanitizer owns the allocator): the count is not checked");
    }
    CHECK(r.rank > 0);
    CHECK(r.rank <= r.rows);
  }
}
