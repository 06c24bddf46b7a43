// The IAA engine on one frame: closed forms (a double pendulum's contributions; gravity alone in
// flight gives g), the invariants (superposition, the mass centre two ways), and the λ-only path
// against the q̈ path.

#include "support/double_pendulum.hpp"
#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <stance/samples/reference_gait_model.hpp>
#include <stance/iaa/engine.hpp>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <catch2/catch.hpp>

#include <limits>
#include <vector>

using namespace stance;
using stance::testing::double_pendulum;
using stance::testing::relative_error;

namespace {

constexpr double kG = 9.80665;

/// Both feet of the reference model on the ground at a point under each calcaneus.
std::vector<contact::ContactInput> stance_inputs(const Model<double>& model, const Eigen::VectorXd& q, double load) {
  Data<double> data(model);
  forward_kinematics(model, data, q);
  std::vector<contact::ContactInput> in(2);
  const char* feet[2] = {"calcn_r", "calcn_l"};
  for (int i = 0; i < 2; ++i) {
    in[std::size_t(i)].cop_G = data.X_GB[model.body_index(feet[i])].apply(Eigen::Vector3d(0.1, -0.02, 0.0));
    in[std::size_t(i)].force_G = Eigen::Vector3d(0.05 * load, load, 0.01 * load);
  }
  return in;
}

}  // namespace

TEST_CASE("Double pendulum: each contributor's q̈ is M⁻¹ times its force, in closed form", "[iaa]") {
  const Model<double> model = double_pendulum();
  iaa::EngineOptions options;
  options.bodies = {"link1", "link2"};
  iaa::Engine<double> engine(model, {}, {"Torq1", "Torq2"}, options);
  CHECK(engine.contributors() == std::vector<std::string>{"total", "Torq1", "Torq2", "gravity", "velocity"});
  CHECK_FALSE(engine.has_two_way_check());  // fixed base

  const double q1 = 0.4, q2 = -0.7, u1 = 1.3, u2 = -0.6;
  Eigen::Vector2d q(q1, q2), u(u1, u2);
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(2, 2);
  tau(0, 0) = 0.75;  // Torq1 on q1, Torq2 on q2 (the data set's constant torques)
  tau(1, 1) = 0.5;
  const iaa::FrameResult<double>& r = engine.analyze(q, u, {}, tau);

  // Lagrange's equations of two point masses m = 1 on links l = 0.5 (absolute angle of link 2: q1 + q2):
  // M = [[3 + 2c, 1 + c], [1 + c, 1]] l², c = cos q2; velocity terms l² s (2 u1 u2 + u2², −u1²), s = sin q2;
  // gravity −g l (2 sin q1 + sin(q1 + q2), sin(q1 + q2)).
  const double l = 0.5, c = std::cos(q2), s = std::sin(q2);
  Eigen::Matrix2d M;
  M << (3 + 2 * c) * l * l, (1 + c) * l * l, (1 + c) * l * l, l * l;
  const Eigen::Vector2d V(l * l * s * (2 * u1 * u2 + u2 * u2), -l * l * s * u1 * u1);
  const Eigen::Vector2d G(-kG * l * (2 * std::sin(q1) + std::sin(q1 + q2)), -kG * l * std::sin(q1 + q2));
  const Eigen::LDLT<Eigen::Matrix2d> solve(M);
  CHECK(relative_error(r.qdd.col(1), solve.solve(Eigen::Vector2d(0.75, 0))) < 1e-12);
  CHECK(relative_error(r.qdd.col(2), solve.solve(Eigen::Vector2d(0, 0.5))) < 1e-12);
  CHECK(relative_error(r.qdd.col(3), solve.solve(G)) < 1e-12);
  CHECK(relative_error(r.qdd.col(4), solve.solve(V)) < 1e-12);
  CHECK(relative_error(r.qdd.col(0), solve.solve(Eigen::Vector2d(0.75, 0.5) + G + V)) < 1e-12);
  CHECK(r.superposition_qdd < 1e-14);
  CHECK(std::isnan(r.com_two_way));

  // The tip mass's acceleration under gravity alone from rest: the second body's output, by the chain
  // rule on its position l (sin q1 + sin(q1 + q2), −cos q1 − cos(q1 + q2)) with u = 0.
  const Eigen::Vector2d qdd_g = solve.solve(G);
  const Eigen::Vector2d a_tip(l * (std::cos(q1) * qdd_g(0) + std::cos(q1 + q2) * (qdd_g(0) + qdd_g(1))),
                              l * (std::sin(q1) * qdd_g(0) + std::sin(q1 + q2) * (qdd_g(0) + qdd_g(1))));
  CHECK(relative_error(r.bodies[1].block(3, 3, 2, 1), a_tip) < 1e-12);
  CHECK(std::abs(r.bodies[1](5, 3)) < 1e-15);  // planar
  CHECK(std::abs(r.bodies[1](2, 3) - (qdd_g(0) + qdd_g(1))) < 1e-12);  // α_Z of link 2
}

TEST_CASE("In flight, gravity alone accelerates the mass centre by g and nothing else contributes", "[iaa]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  iaa::Engine<double> engine(model,
                             {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                              contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l")},
                             {"hip_flexion_r"});
  REQUIRE(engine.has_two_way_check());
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.nv(), 0.4);
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(model.nv(), 1);
  tau(model.coordinate_index("hip_flexion_r"), 0) = 80.0;
  const iaa::FrameResult<double>& r = engine.analyze(q, u, stance_inputs(model, q, 0.0), tau);
  // No contact row: only the model's 8 locked coordinates, whose forces are internal.
  CHECK(engine.constraints().model_rows() == 8);
  CHECK(engine.constraints().rows() == engine.constraints().model_rows());
  // Columns: total, hip_flexion_r, gravity, velocity.
  CHECK(relative_error(r.com.col(2), Eigen::Vector3d(0, -kG, 0)) < 1e-12);
  // A joint moment moves no mass centre without contact; the velocity terms neither (free flight:
  // ṗ = m g only).
  CHECK(r.com.col(1).norm() < 1e-12);
  CHECK(r.com.col(3).norm() < 1e-11);
  CHECK(r.com_two_way < 1e-11);
}

TEST_CASE("Stance on both feet: superposition and the two-way mass centre hold; the λ-only path agrees", "[iaa]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  stance::testing::Rng rng(8);
  const Eigen::VectorXd u = rng.vector(model.nv(), 1.0);
  const int actuators = 12;
  Eigen::MatrixXd tau(model.nv(), actuators);
  for (int j = 0; j < actuators; ++j) tau.col(j) = rng.vector(model.nv(), 40.0);
  std::vector<std::string> names;
  for (int j = 0; j < actuators; ++j) names.push_back("a" + std::to_string(j));
  const std::vector<contact::ContactInput> inputs = stance_inputs(model, q, 700.0);

  for (contact::ActivationPolicy policy : {contact::ActivationPolicy::AllRowsOn, contact::ActivationPolicy::Paper}) {
    iaa::EngineOptions with_qdd, lambda_only;
    with_qdd.contacts.policy = lambda_only.contacts.policy = policy;
    with_qdd.bodies = lambda_only.bodies = {"pelvis", "torso", "calcn_l"};
    lambda_only.compute_qdd = false;
    auto contacts = [] {
      return std::vector<contact::Contact<double>>{contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                   contact::Contact<double>::at_cop<contact::Weld>("left", "calcn_l")};
    };
    iaa::Engine<double> full(model, contacts(), names, with_qdd), fast(model, contacts(), names, lambda_only);
    const iaa::FrameResult<double> a = full.analyze(q, u, inputs, tau);
    const iaa::FrameResult<double>& b = fast.analyze(q, u, inputs, tau);
    CAPTURE(static_cast<int>(policy), full.constraints().rows());
    CHECK(full.constraints().rows() >= 7);
    // Sums of 15 columns of accelerations up to ~1e3 m/s² (light distal bodies): rounding ≲ 1e-12.
    CHECK(a.superposition_qdd < 1e-9);
    CHECK(a.superposition_com < 1e-10);
    CHECK(a.superposition_reaction < 1e-8);
    CHECK(a.com_two_way < 1e-10);
    CHECK(b.com_two_way < 1e-10);
    CHECK(relative_error(a.com, b.com) < 1e-10);
    for (std::size_t i = 0; i < a.bodies.size(); ++i) CHECK(relative_error(a.bodies[i], b.bodies[i]) < 1e-9);
    // The λ path forms C M⁻¹ F in one product with the output rows (Engine::solve_outputs_from_multipliers),
    // the full path inside the solver: the same multipliers up to rounding.
    for (std::size_t c = 0; c < a.reactions.size(); ++c) CHECK(relative_error(a.reactions[c], b.reactions[c]) < 1e-10);
    // The welded foot does not rotate in any column (its α rows hold, bias included).
    CHECK(a.bodies[2].topRows(3).cwiseAbs().maxCoeff() < 1e-9);
    // Both engines take the multipliers and the outputs from the λ path; q̈ is then M⁻¹F + Yλ
    // (Engine::form_accelerations). Against what q̈ must satisfy, formed here apart from the engine:
    // the active rows, C q̈ = b in the columns with the measured speeds (total, velocity) and 0 in the
    // others, and the mass-centre output, J_com q̈ (+ J̇u in those two columns).
    const Eigen::Index k = a.qdd.cols();
    Eigen::MatrixXd bias = Eigen::MatrixXd::Zero(full.constraints().rows(), k);
    bias.col(0) = bias.col(k - 1) = full.constraints().bias();
    CHECK(relative_error((full.constraints().active_rows() * a.qdd).eval(), bias) < 1e-10);
    Data<double> data(model);
    forward_kinematics(model, data, q, u);
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, model.nv());
    center_of_mass_jacobian(model, data, J);
    Eigen::MatrixXd com = J * a.qdd;
    const Eigen::Vector3d jdotu = center_of_mass_jdotu(model, data);
    com.col(0) += jdotu;
    com.col(k - 1) += jdotu;
    CHECK(relative_error(com, a.com) < 1e-10);
  }
}

TEST_CASE("The λ path multiplies only the columns' nonzeros, whose rows may change from frame to frame", "[iaa][sparse]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  stance::testing::Rng rng(19);
  const Eigen::VectorXd u = rng.vector(model.nv(), 1.0);
  // Without extra columns k = 9 < n, and q̈ solves F's columns; with 34 single-coordinate columns
  // (reserve-like) k = 43 ≥ n, and q̈ is M⁻¹ times the nonzeros (Engine::form_accelerations).
  const int extra = GENERATE(0, 34);
  CAPTURE(extra);
  const int n = model.nv(), actuators = 6 + extra;
  std::vector<std::string> names;
  for (int j = 0; j < actuators; ++j) names.push_back("a" + std::to_string(j));
  const std::vector<contact::ContactInput> inputs = stance_inputs(model, q, 700.0);
  iaa::EngineOptions with_qdd, lambda_only;
  with_qdd.bodies = lambda_only.bodies = {"pelvis", "toes_r"};
  lambda_only.compute_qdd = false;
  auto contacts = [] {
    return std::vector<contact::Contact<double>>{contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                 contact::Contact<double>::at_cop<contact::Point>("left", "calcn_l")};
  };
  iaa::Engine<double> full(model, contacts(), names, with_qdd), fast(model, contacts(), names, lambda_only);
  // The same engines fed the columns' entries (Engine::analyze with SparseColumns).
  iaa::Engine<double> full_entries(model, contacts(), names, with_qdd), fast_entries(model, contacts(), names, lambda_only);
  SparseColumns<double> entries(n, actuators);
  // Frame by frame, column j's nonzeros: a muscle-like few rows, then more rows (outside the first
  // ones), then fewer (inside), then none, then all; column 0 stays dense, column 5 empty.
  const std::vector<std::vector<int>> patterns[4] = {
      {{}, {7, 8}, {9}, {13, 14, 15}, {20}, {}},
      {{}, {7, 8, 30}, {2, 9}, {13}, {20, 21, 22}, {}},
      {{}, {8}, {}, {13, 14, 15, 16}, {21}, {}},
      {{}, {}, {9}, {0, 1, 2, 3, 4, 5}, {20}, {}}};
  for (int frame = 0; frame < 4; ++frame) {
    Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(n, actuators);
    tau.col(0) = rng.vector(n, 30.0);
    for (int j = 1; j < 6; ++j)
      for (int i : patterns[frame][static_cast<std::size_t>(j)]) tau(i, j) = rng.uniform(-80.0, 80.0);
    if (frame == 3) tau.col(4) = rng.vector(n, 5.0);
    for (int j = 6; j < actuators; ++j) tau((3 * j + frame) % n, j) = rng.uniform(-50.0, 50.0);
    const iaa::FrameResult<double> a = full.analyze(q, u, inputs, tau);
    const iaa::FrameResult<double>& b = fast.analyze(q, u, inputs, tau);
    CAPTURE(frame, fast.constraints().rows());
    // Entries given as the caller knows them: column 0 whole, the others at the frame's pattern rows
    // with, in frame 1, an explicit zero among them. The dense engines store the same entries (some
    // of them zeros kept from an earlier pattern), summed in the same order: the same values.
    for (int j = 0; j < actuators; ++j) {
      std::vector<int> rows;
      for (int i = 0; i < n; ++i)
        if (tau(i, j) != 0.0 || (frame == 1 && j == 2 && i == 5)) rows.push_back(i);
      std::vector<double> values;
      for (int i : rows) values.push_back(tau(i, j));
      entries.set_entries(j, static_cast<int>(rows.size()), rows.data(), values.data());
    }
    const iaa::FrameResult<double>& a_entries = full_entries.analyze(q, u, inputs, entries);
    CHECK((a_entries.qdd.array() == a.qdd.array()).all());
    CHECK((a_entries.com.array() == a.com.array()).all());
    CHECK(a_entries.com_two_way == a.com_two_way);
    const iaa::FrameResult<double>& b_entries = fast_entries.analyze(q, u, inputs, entries);
    CHECK((b_entries.com.array() == b.com.array()).all());
    for (std::size_t i = 0; i < b.bodies.size(); ++i) CHECK((b_entries.bodies[i].array() == b.bodies[i].array()).all());
    for (std::size_t c = 0; c < b.reactions.size(); ++c) CHECK((b_entries.reactions[c].array() == b.reactions[c].array()).all());
    CHECK(b_entries.superposition_com == b.superposition_com);
    CHECK(b_entries.com_two_way == b.com_two_way);
    REQUIRE(fast.constraints().rows() >= 4);
    // The same solve, products summed in other orders: rounding only (as in the test above).
    CHECK(relative_error(a.com, b.com) < 1e-10);
    for (std::size_t i = 0; i < a.bodies.size(); ++i) CHECK(relative_error(a.bodies[i], b.bodies[i]) < 1e-9);
    for (std::size_t c = 0; c < a.reactions.size(); ++c) CHECK(relative_error(a.reactions[c], b.reactions[c]) < 1e-10);
    CHECK(b.superposition_com < 1e-10);
    CHECK(b.superposition_reaction < 1e-8);
    CHECK(b.com_two_way < 1e-10);
    // The empty column contributes nothing at all.
    CHECK(b.com.col(6).norm() == 0.0);
    // q̈ with sparse columns (M⁻¹ times their nonzeros, Engine::form_accelerations) against what it
    // must satisfy, formed here apart from the engine: C q̈ = b (b in the total and velocity
    // columns, 0 in the others) and M q̈ − F in the range of Cᵀ (forces of the rows alone), for
    // F = [total, τ, G, V] (G, V as docs/design.md#induced-acceleration-analysis defines the contributors).
    const Eigen::Index k = a.qdd.cols();
    Data<double> data(model);
    mass_matrix_and_bias_forces(model, data, q, u);
    Eigen::MatrixXd F(n, k);
    F.middleCols(1, actuators) = tau;
    F.col(k - 2) = data.G;
    F.col(k - 1) = data.V;
    F.col(0) = F.rightCols(k - 1).rowwise().sum();
    const Eigen::MatrixXd C = full.constraints().active_rows();
    Eigen::MatrixXd bias = Eigen::MatrixXd::Zero(C.rows(), k);
    bias.col(0) = bias.col(k - 1) = full.constraints().bias();
    CHECK(relative_error((C * a.qdd).eval(), bias) < 1e-10);
    const Eigen::MatrixXd residual = data.M * a.qdd - F;
    const Eigen::MatrixXd row_forces = C.transpose() * C.transpose().colPivHouseholderQr().solve(residual);
    CHECK((residual - row_forces).norm() < 1e-10 * F.norm());
    CHECK(a.superposition_qdd < 1e-9);
  }
  // A NaN where a column stored nothing before is still found and named.
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(n, actuators);
  tau(33, 5) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(fast.analyze(q, u, inputs, tau), Catch::Contains("force of actuator 'a5'") &&
                                                         Catch::Contains("'" + model.coordinate(33).name + "'"));
  // And among the entries.
  const int row = 33;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  entries.set_entries(5, 1, &row, &nan);
  CHECK_THROWS_WITH(fast_entries.analyze(q, u, inputs, entries), Catch::Contains("force of actuator 'a5'") &&
                                                                     Catch::Contains("'" + model.coordinate(33).name + "'"));
  CHECK_THROWS_WITH(fast_entries.analyze(q, u, inputs, SparseColumns<double>(n, actuators + 1)),
                    Catch::Contains("actuator forces are " + std::to_string(n) + " x " + std::to_string(actuators + 1) +
                                    " sparse columns, expected " + std::to_string(n) + " x " + std::to_string(actuators)));
}

TEST_CASE("Engine bad input names the problem", "[iaa]") {
  const Model<double> model = double_pendulum();
  iaa::EngineOptions options;
  options.bodies = {"link3"};
  CHECK_THROWS_WITH(iaa::Engine<double>(model, {}, {"T"}, options), Catch::Contains("output body 'link3'"));
  CHECK_THROWS_WITH(iaa::Engine<double>(model, {}, {"gravity"}), Catch::Contains("may not be named 'gravity'"));
  iaa::Engine<double> engine(model, {}, {"T"});
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(2, 2);
  CHECK_THROWS_WITH(engine.analyze(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), {}, tau),
                    Catch::Contains("actuator forces are 2 x 2, expected 2 x 1"));
  Eigen::MatrixXd one = Eigen::MatrixXd::Zero(2, 1);
  one(1, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(engine.analyze(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), {}, one),
                    Catch::Contains("actuator 'T' on coordinate 'q2' is not finite"));
  CHECK_THROWS_WITH(engine.analyze(Eigen::Vector2d(0, std::nan("")), Eigen::Vector2d(0, 0), {}, one.setZero()),
                    Catch::Contains("q2"));
}
