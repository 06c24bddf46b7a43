// The IAA engine's `total` contributor against a reference that shares none of its code path: one
// dense KKT solve in plain Eigen, [M Cᵀ; C 0] [q̈; −λ] = [τ + G + V; b], with M from CRBA, τ + G + V
// as the actuators' sum minus RNEA at q̈ = 0 (which is −(G + V)), and Rolling's four rows built here
// from frame Jacobians and J̇u in ground axes (DESIGN "Acceleration rows"), not from the contact
// classes. The engine instead forms `total` as the sum of its other columns and solves it with its own
// Cholesky/Schur-complement solver, so superposition cannot tell whether that sum is right; this can.
// The mass centre is taken here as Σ mᵢ aᵢ / m from each body's point Jacobian, not from
// center_of_mass_jacobian. On frames of the bundled running trial (its model, CMC states and
// actuators under their controls, the measured GRF) and on random trees.

#include "support/data_files.hpp"
#include "support/running_cmc_trial.hpp"
#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <stance/trial/analyze.hpp>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <cstdio>
#include <string>
#include <vector>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// A foot held by Rolling at the measured CoP (ground, m).
struct RollingFoot {
  int body = 0;
  Eigen::Vector3d cop_G = Eigen::Vector3d::Zero();
};

/// How the reference may be broken on purpose, to show that the comparison can fail.
enum class Break { None, DropLargestActuator, FlipVelocityAndGravity, PlainTwistBias, FreeLocks };

struct Reference {
  Eigen::VectorXd qdd;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  std::vector<Vector6<double>> reactions;  ///< per foot, [M; F] at its CoP (ground)
  double kkt_condition = 0.0;              ///< σ_max / σ_min of the KKT matrix
};

/// Rolling's four rows per foot (NonPenetrate, NoSlipX, NoSlipZ, NoTwistY with OpenSim's twist bias,
/// the default RowOptions) from frame Jacobians in ground; `data` holds forward_kinematics(q, u).
void rolling_rows(const Model<double>& model, const Data<double>& data, const Eigen::VectorXd& u,
                  const std::vector<RollingFoot>& feet, Eigen::MatrixXd& C, Eigen::VectorXd& b, bool opensim_twist_bias = true) {
  const int n = model.nv();
  C.resize(4 * static_cast<Eigen::Index>(feet.size()), n);
  b.resize(C.rows());
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  for (std::size_t c = 0; c < feet.size(); ++c) {
    const Transform<double>& X_GB = data.X_GB[static_cast<std::size_t>(feet[c].body)];
    const Eigen::Vector3d p_BoP_B = X_GB.R.transpose() * (feet[c].cop_G - X_GB.p);
    frame_jacobian(model, data, feet[c].body, p_BoP_B, J);
    const Vector6<double> Jdotu = frame_jdotu(model, data, feet[c].body, p_BoP_B);
    const Eigen::Vector3d w_GB_G = J.topRows<3>() * u;
    const Eigen::Index r = 4 * static_cast<Eigen::Index>(c);
    // a_P · Y, a_P · X, a_P · Z = 0; α · Y = −ω_X ω_Z.
    C.row(r) = J.row(4);
    b(r) = -Jdotu(4);
    C.row(r + 1) = J.row(3);
    b(r + 1) = -Jdotu(3);
    C.row(r + 2) = J.row(5);
    b(r + 2) = -Jdotu(5);
    C.row(r + 3) = J.row(1);
    b(r + 3) = -Jdotu(1) - (opensim_twist_bias ? w_GB_G.x() * w_GB_G.z() : 0.0);
  }
}

/// σ_max / σ_min of Rolling's rows at one foot.
double rolling_condition(const Model<double>& model, const Eigen::VectorXd& q, const Eigen::VectorXd& u, const RollingFoot& foot) {
  Data<double> data(model);
  forward_kinematics(model, data, q, u);
  Eigen::MatrixXd C;
  Eigen::VectorXd b;
  rolling_rows(model, data, u, {foot}, C, b);
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(C).singularValues();
  return s(0) / s(s.size() - 1);
}

/// The total contributor by one dense KKT solve. `tau` holds the actuators' generalized forces, one
/// column each.
Reference reference_total(const Model<double>& model, const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                          const Eigen::MatrixXd& tau, const std::vector<RollingFoot>& feet, Break broken = Break::None) {
  const int n = model.nv();
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, q);
  // RNEA at q̈ = 0 is the bias force −(G + V) (M q̈ = τ + G + V, DESIGN "Equation of motion").
  const Eigen::VectorXd bias = rnea(model, data, q, u, Eigen::VectorXd::Zero(n));
  Eigen::VectorXd f = tau.rowwise().sum();
  if (broken == Break::DropLargestActuator) {
    Eigen::Index largest = 0;
    tau.colwise().norm().maxCoeff(&largest);
    f -= tau.col(largest);
  }
  f += broken == Break::FlipVelocityAndGravity ? bias : (-bias).eval();

  forward_kinematics(model, data, q, u);
  Eigen::MatrixXd contact_C;
  Eigen::VectorXd contact_b;
  rolling_rows(model, data, u, feet, contact_C, contact_b, broken != Break::PlainTwistBias);
  // Each locked coordinate (Coordinate::locked) is the row e_iᵀ q̈ = 0 (docs/design.md#model-constraints).
  std::vector<int> locked;
  if (broken != Break::FreeLocks)
    for (int i = 0; i < n; ++i)
      if (model.coordinate(i).locked) locked.push_back(i);
  const int m = static_cast<int>(contact_C.rows() + static_cast<Eigen::Index>(locked.size()));
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(m);
  C.topRows(contact_C.rows()) = contact_C;
  b.head(contact_b.size()) = contact_b;
  for (std::size_t i = 0; i < locked.size(); ++i) C(contact_C.rows() + static_cast<Eigen::Index>(i), locked[i]) = 1.0;

  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = M;
  K.topRightCorner(n, m) = C.transpose();
  K.bottomLeftCorner(m, n) = C;
  Eigen::VectorXd rhs(n + m);
  rhs << f, b;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  REQUIRE(lu.isInvertible());
  const Eigen::VectorXd x = lu.solve(rhs);
  // The solve's own residual, relative to the right-hand side: a check of the reference itself.
  CHECK((K * x - rhs).norm() <= 1e-12 * std::max(1.0, rhs.norm()));

  Reference out;
  out.qdd = x.head(n);
  const Eigen::VectorXd lambda = -x.tail(m);  // M q̈ = f + Cᵀλ
  const Eigen::VectorXd sK = Eigen::JacobiSVD<Eigen::MatrixXd>(K).singularValues();
  out.kkt_condition = sK(0) / sK(sK.size() - 1);
  for (std::size_t c = 0; c < feet.size(); ++c) {
    const Eigen::Index r = 4 * static_cast<Eigen::Index>(c);
    Vector6<double> w = Vector6<double>::Zero();  // [M; F]: Fy, Fx, Fz, My from the rows above
    w(1) = lambda(r + 3);
    w(3) = lambda(r + 1);
    w(4) = lambda(r);
    w(5) = lambda(r + 2);
    out.reactions.push_back(w);
  }
  // The mass centre's acceleration as Σ mᵢ (J_cmᵢ q̈ + J̇u_cmᵢ) / m, body by body.
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, n);
  double mass = 0.0;
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Body<double>& body = model.body(i);
    point_jacobian(model, data, i, body.p_BoBcm_B, Jp);
    out.com += body.mass * (Jp * out.qdd + point_jdotu(model, data, i, body.p_BoBcm_B));
    mass += body.mass;
  }
  out.com /= mass;
  return out;
}

/// The largest relative error (support/scalars.hpp) of the engine's total column against `ref`.
struct Errors {
  double qdd = 0.0, com = 0.0, reaction = 0.0;
  double worst() const { return std::max({qdd, com, reaction}); }
};

Errors total_errors(const iaa::FrameResult<double>& r, const Reference& ref, const std::vector<int>& foot_contact) {
  Errors e;
  e.qdd = relative_error(r.qdd.col(0), ref.qdd);
  e.com = relative_error(r.com.col(0), ref.com);
  for (std::size_t c = 0; c < foot_contact.size(); ++c)
    e.reaction = std::max(e.reaction, relative_error(r.reactions[static_cast<std::size_t>(foot_contact[c])].col(0), ref.reactions[c]));
  return e;
}

// Tolerance of the comparison. Two backward-stable solves in double of the same KKT system (the
// engine: Cholesky of M and a pivoted Cholesky of S = C M⁻¹ Cᵀ; here: full-pivot LU of the whole
// (n + m)² matrix) from inputs that agree to rounding (M, the rows and the force sums are formed by
// different code: CRBA against the engine's one-sweep M, G, V; RNEA's bias against the split G + V;
// frame Jacobians against ContactKinematics). The forward error is then ~ε·κ(K) relative to the
// solution's scale; |q̈| and |λ| reach 1e2..1e3 (light toes, kN reactions), hence a relative measure
// (entrywise, against max(1, |x|)). Observed ≤ 1.0e-12 on the running frames (κ(K) ≤ 1.2e5) and
// ≤ 1.8e-12 on the random trees (κ(K) ≤ 2.4e4), both printed below. A wrong sign of the bias, a
// missing actuator or a wrong row shows up at 1e-3..1: the companion checks below require > 1e-4 and
// observe ≥ 0.5 (the largest actuator left out), 1 (G + V of the wrong sign) and, on the running
// frames in stance, ≥ 8e-3 (NoTwistY without its −ω_X ω_Z bias term).
constexpr double kTolerance = 1e-9;
constexpr double kBroken = 1e-4;

}  // namespace

TEST_CASE("Running trial: the total contributor equals one dense KKT solve built apart from the engine", "[iaa][reference]") {
  const testing::RunningCmcTrial trial_files;
  const Model<double>& model = trial_files.model;
  const trial::TrialKinematics& kin = trial_files.kinematics;
  const trial::GroundReactions& loads = trial_files.loads;
  const trial::ActuatorForces& actuators = trial_files.actuators;
  REQUIRE(actuators.size() == 29);
  const std::vector<contact::Contact<double>>& contacts = trial_files.contacts;
  // Every row of a loaded foot on: the reference needs to know the active set, not reproduce the
  // friction tests (which only choose rows).
  iaa::EngineOptions options;
  options.contacts.policy = contact::ActivationPolicy::AllRowsOn;
  iaa::Engine<double> engine(model, contacts, actuators.names(), options);
  const int feet_bodies[2] = {model.body_index("calcn_r"), model.body_index("calcn_l")};

  Errors worst;
  double weakest_drop = 1.0, weakest_flip = 1.0, weakest_twist = 1.0, weakest_free_locks = 1.0;
  double worst_kappa = 0.0;
  int stance_frames = 0;
  // PROVENANCE: subtalar, mtp, wrist_flex and wrist_dev on both sides; held by default (EngineOptions).
  constexpr int kLockedCoordinates = 8;
  REQUIRE(static_cast<int>(locked_coordinates(model).size()) == kLockedCoordinates);
  Data<double> data(model);
  for (Eigen::Index row = 0; row < static_cast<Eigen::Index>(kin.time.size()); row += 3) {
    const double t = kin.time[static_cast<std::size_t>(row)];
    const Eigen::VectorXd q = kin.q.row(row).transpose(), u = kin.u.row(row).transpose();
    std::vector<contact::ContactInput> inputs;
    for (std::size_t c = 0; c < 2; ++c) {
      const auto w = loads.wrench(c, t);
      contact::ContactInput in;
      in.cop_G = w.p_GoP_G;
      in.force_G = w.force_G;
      inputs.push_back(in);
    }
    forward_kinematics(model, data, q);
    Eigen::MatrixXd tau;
    actuators.forces(data, t, tau);
    const iaa::FrameResult<double>& r = engine.analyze(q, u, inputs, tau);
    std::vector<RollingFoot> feet;
    std::vector<int> foot_contact;
    for (int c = 0; c < 2; ++c)
      if (r.contacts[static_cast<std::size_t>(c)].loaded) {
        feet.push_back({feet_bodies[c], inputs[static_cast<std::size_t>(c)].cop_G});
        foot_contact.push_back(c);
      }
    INFO("t = " << t << " s (row " << row << "), " << feet.size() << " loaded feet");
    REQUIRE(r.rows == 4 * static_cast<int>(feet.size()) + kLockedCoordinates);
    stance_frames += feet.empty() ? 0 : 1;

    const Reference ref = reference_total(model, q, u, tau, feet);
    worst_kappa = std::max(worst_kappa, ref.kkt_condition);
    const Errors e = total_errors(r, ref, foot_contact);
    INFO("q̈ " << e.qdd << ", mass centre " << e.com << ", reaction " << e.reaction << ", κ(KKT) " << ref.kkt_condition);
    CHECK(e.worst() <= kTolerance);
    worst.qdd = std::max(worst.qdd, e.qdd);
    worst.com = std::max(worst.com, e.com);
    worst.reaction = std::max(worst.reaction, e.reaction);

    // Companions: the same comparison against a reference without the first actuator (the largest
    // column) or with G + V of the wrong sign must fail, by far.
    const Errors drop = total_errors(r, reference_total(model, q, u, tau, feet, Break::DropLargestActuator), foot_contact);
    const Errors flip = total_errors(r, reference_total(model, q, u, tau, feet, Break::FlipVelocityAndGravity), foot_contact);
    CHECK(drop.worst() > kBroken);
    CHECK(flip.worst() > kBroken);
    weakest_drop = std::min(weakest_drop, drop.worst());
    weakest_flip = std::min(weakest_flip, flip.worst());
    // And the locks are rows: a reference whose locked coordinates move must fail in every frame.
    const Errors free_locks = total_errors(r, reference_total(model, q, u, tau, feet, Break::FreeLocks), foot_contact);
    CHECK(free_locks.worst() > kBroken);
    weakest_free_locks = std::min(weakest_free_locks, free_locks.worst());
    // The row bias is resolved too: NoTwistY without OpenSim's −ω_X ω_Z term (the plain α_Y = 0 of
    // RowOptions::opensim_twist_bias = false) must fail in every stance frame.
    if (!feet.empty()) {
      const Errors twist = total_errors(r, reference_total(model, q, u, tau, feet, Break::PlainTwistBias), foot_contact);
      CHECK(twist.worst() > kBroken);
      weakest_twist = std::min(weakest_twist, twist.worst());
    }
  }
  CHECK(stance_frames >= 4);
  std::printf("Running trial, total vs dense KKT: worst relative error q̈ %.2e, mass centre %.2e, reaction %.2e "
              "(κ(KKT) ≤ %.1e, %d stance frames); broken references: dropped largest actuator ≥ %.2e, flipped G + V ≥ %.2e, plain twist bias ≥ %.2e, "
              "free locks ≥ %.2e\n",
              worst.qdd, worst.com, worst.reaction, worst_kappa, stance_frames, weakest_drop, weakest_flip, weakest_twist,
              weakest_free_locks);
}

TEST_CASE("Random trees: the total contributor equals one dense KKT solve built apart from the engine", "[iaa][reference]") {
  Errors worst;
  double worst_kappa = 0.0, weakest_drop = 1.0, weakest_flip = 1.0;
  int trees = 0;
  for (std::uint64_t seed = 1; trees < 12 && seed < 200; ++seed) {
    const Model<double> model = stance::testing::random_tree(seed, 30);
    const int n = model.nv();
    if (n < 6) continue;
    stance::testing::Rng rng(700u + seed);
    const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n);
    const int k = 5;
    Eigen::MatrixXd tau(n, k);
    for (int j = 0; j < k; ++j) tau.col(j) = rng.vector(n, 10.0);
    // A foot whose four Rolling rows are well conditioned, with a CoP near it.
    Data<double> data(model);
    forward_kinematics(model, data, q, u);
    int foot = -1;
    Eigen::Vector3d cop = Eigen::Vector3d::Zero();
    for (int attempt = 0; attempt < 20 && foot < 0; ++attempt) {
      const int candidate = rng.integer(1, model.num_bodies() - 1);
      const Eigen::Vector3d point = data.X_GB[static_cast<std::size_t>(candidate)].apply(rng.vector(0.3));
      if (rolling_condition(model, q, u, {candidate, point}) < 1e2) {
        foot = candidate;
        cop = point;
      }
    }
    if (foot < 0) continue;
    ++trees;
    INFO("tree seed " << seed << " (" << n << " dof), foot body " << foot);
    std::vector<std::string> names;
    for (int j = 0; j < k; ++j) names.push_back("a" + std::to_string(j));
    iaa::EngineOptions options;
    options.contacts.policy = contact::ActivationPolicy::AllRowsOn;
    iaa::Engine<double> engine(model, {contact::Contact<double>::at_cop<contact::Rolling>("foot", model.body(foot).name)}, names,
                               options);
    contact::ContactInput in;
    in.cop_G = cop;
    in.force_G = Eigen::Vector3d(20.0, 500.0, -10.0);
    const iaa::FrameResult<double>& r = engine.analyze(q, u, {in}, tau);
    REQUIRE(r.rows == 4);
    const Reference ref = reference_total(model, q, u, tau, {{foot, cop}});
    worst_kappa = std::max(worst_kappa, ref.kkt_condition);
    const Errors e = total_errors(r, ref, {0});
    INFO("q̈ " << e.qdd << ", mass centre " << e.com << ", reaction " << e.reaction << ", κ(KKT) " << ref.kkt_condition);
    CHECK(e.worst() <= kTolerance);
    worst.qdd = std::max(worst.qdd, e.qdd);
    worst.com = std::max(worst.com, e.com);
    worst.reaction = std::max(worst.reaction, e.reaction);
    const double drop = total_errors(r, reference_total(model, q, u, tau, {{foot, cop}}, Break::DropLargestActuator), {0}).worst();
    const double flip = total_errors(r, reference_total(model, q, u, tau, {{foot, cop}}, Break::FlipVelocityAndGravity), {0}).worst();
    CHECK(drop > kBroken);
    CHECK(flip > kBroken);
    weakest_drop = std::min(weakest_drop, drop);
    weakest_flip = std::min(weakest_flip, flip);
  }
  CHECK(trees >= 10);
  std::printf("Random trees, total vs dense KKT: worst relative error q̈ %.2e, mass centre %.2e, reaction %.2e "
              "(κ(KKT) ≤ %.1e, %d trees); broken references: dropped column ≥ %.2e, flipped G + V ≥ %.2e\n",
              worst.qdd, worst.com, worst.reaction, worst_kappa, trees, weakest_drop, weakest_flip);
}
