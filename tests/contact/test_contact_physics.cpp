// Contact rows and the constrained solver together against physics with known answers: a box at
// rest on four contacts, a disc starting to roll, a foot welded to the ground = a fixed-base tree.

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <stance/contact/models.hpp>
#include <stance/solver/constrained_solver.hpp>

#include <catch2/catch.hpp>

using namespace stance;
using namespace stance::contact;
using stance::testing::relative_error;

namespace {

/// Solves M q̈ = τ + G + V + Cᵀλ, C q̈ = b for one right-hand side.
struct Solution {
  Eigen::VectorXd qdd, lambda;
};
Solution constrained_solve(const Model<double>& model, Data<double>& data, const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                           const Eigen::VectorXd& tau, const Eigen::MatrixXd& C, const Eigen::VectorXd& b) {
  const Eigen::MatrixXd M = crba(model, data, q);
  const Eigen::MatrixXd F = tau + gravity_force(model, data, q) + velocity_force(model, data, q, u);
  ConstrainedSolver<double> solver(model.nv(), static_cast<int>(C.rows()));
  solver.factor(M, C);
  Solution s{Eigen::VectorXd(model.nv()), Eigen::VectorXd(C.rows())};
  Eigen::MatrixXd qdd(model.nv(), 1), lambda(C.rows(), 1);
  solver.solve(F, Eigen::MatrixXd(b), lambda, qdd);
  s.qdd = qdd.col(0);
  s.lambda = lambda.col(0);
  return s;
}

template <class ContactModelT>
void append_rows(const Model<double>& model, const Data<double>& data, int body, const Eigen::Vector3d& p_BoP_B,
                 Eigen::MatrixXd& C, Eigen::VectorXd& b, ContactKinematics<double>& k) {
  compute_contact_kinematics(model, data, body, p_BoP_B, k);
  const Eigen::Index m = C.rows();
  C.conservativeResize(m + ContactModelT::kRows, model.nv());
  b.conservativeResize(m + ContactModelT::kRows);
  ContactModelT::rows(k, RowOptions(), C.middleRows(m, ContactModelT::kRows), b.segment(m, ContactModelT::kRows));
}

}  // namespace

TEST_CASE("a box at rest on four non-penetration contacts carries its weight", "[contact][physics]") {
  const double mass = 12.0, half_x = 0.3, half_y = 0.1, half_z = 0.2;
  for (const Eigen::Vector3d& com : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, 0.02, -0.05)}) {
    ModelBuilder<double> builder("box");
    builder.add_body("box", "ground", Joint<double>::free("free", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                     MassProperties<double>::from_moments(mass, com, 0.2, 0.4, 0.3));
    const Model<double> model = builder.build();
    Data<double> data(model);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6), u = Eigen::VectorXd::Zero(6);
    q(4) = half_y;  // bottom face on the ground
    forward_kinematics(model, data, q, u);
    Eigen::MatrixXd C(0, 6);
    Eigen::VectorXd b(0);
    ContactKinematics<double> k(6);
    for (double sx : {-1.0, 1.0})
      for (double sz : {-1.0, 1.0}) append_rows<decltype(NonPenetrate{} + HoldX{})>(model, data, 1, Eigen::Vector3d(sx * half_x, -half_y, sz * half_z), C, b, k);
    // 8 rows on 6 dof would be rejected; keep the four vertical rows and one corner's fore-aft row.
    Eigen::MatrixXd C4(5, 6);
    Eigen::VectorXd b4(5);
    C4 << C.row(0), C.row(2), C.row(4), C.row(6), C.row(1);
    b4 << b(0), b(2), b(4), b(6), b(1);
    const Solution s = constrained_solve(model, data, q, u, Eigen::VectorXd::Zero(6), C4, b4);
    // Static equilibrium: the box does not move and the vertical reactions sum to m·g (N).
    CHECK(s.qdd.cwiseAbs().maxCoeff() < 1e-12);
    CHECK(s.lambda.head<4>().sum() == Approx(mass * 9.80665).epsilon(1e-13));
    CHECK(std::abs(s.lambda(4)) < 1e-12);
    // Equilibrium of moments: the vertical reactions have no moment about the mass centre.
    double moment_x = 0, moment_z = 0;
    int i = 0;
    for (double sx : {-1.0, 1.0})
      for (double sz : {-1.0, 1.0}) {
        moment_x += s.lambda(i) * (sz * half_z - com.z());
        moment_z += s.lambda(i) * (sx * half_x - com.x());
        ++i;
      }
    CHECK(std::abs(moment_x) < 1e-11);
    CHECK(std::abs(moment_z) < 1e-11);
  }
}

TEST_CASE("a disc at rest starts to roll without slip as the closed form says", "[contact][physics]") {
  // Torque τ about the axle: θ̈ = τ / (I + m R²), friction F_x = −m R θ̈, normal force m g.
  const double m = 2.0, R = 0.3, I = 0.5 * m * R * R, tau = 1.7, g = 9.80665;
  ModelBuilder<double> builder("disc");
  builder.add_body("disc", "ground", Joint<double>::planar("planar", {"theta", "x", "y"}),
                   MassProperties<double>::from_moments(m, Eigen::Vector3d::Zero(), I, I, I));
  const Model<double> model = builder.build();
  Data<double> data(model);
  for (double theta : {0.0, 0.8, -2.1}) {
    Eigen::VectorXd q(3), u = Eigen::VectorXd::Zero(3), torque(3);
    q << theta, 0.4, R;
    torque << tau, 0, 0;
    forward_kinematics(model, data, q, u);
    // The material point at the bottom of the disc now.
    const Eigen::Vector3d p_BoP_B = data.X_GB[1].R.transpose() * Eigen::Vector3d(0, -R, 0);
    Eigen::MatrixXd C(0, 3);
    Eigen::VectorXd b(0);
    ContactKinematics<double> k(3);
    append_rows<decltype(NonPenetrate{} + NoSlipX{})>(model, data, 1, p_BoP_B, C, b, k);
    const Solution s = constrained_solve(model, data, q, u, torque, C, b);
    const double theta_dd = tau / (I + m * R * R);
    CHECK(s.qdd(0) == Approx(theta_dd).epsilon(1e-13));
    CHECK(s.qdd(1) == Approx(-R * theta_dd).epsilon(1e-13));
    CHECK(std::abs(s.qdd(2)) < 1e-13);
    CHECK(s.lambda(0) == Approx(m * g).epsilon(1e-13));
    CHECK(s.lambda(1) == Approx(-m * R * theta_dd).epsilon(1e-13));
    // The reaction wrench at P: force (F_x, F_y, 0), no moment.
    Eigen::Matrix<double, 6, 1> wrench;
    decltype(NonPenetrate{} + NoSlipX{})::reaction(k, s.lambda, wrench);
    CHECK(relative_error(wrench.tail<3>(), Eigen::Vector3d(s.lambda(1), s.lambda(0), 0)) < 1e-15);
    CHECK(wrench.head<3>().norm() == 0.0);
  }
}

TEST_CASE("a foot welded to the ground turns the model into a fixed-base tree", "[contact][physics]") {
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    // The same random limbs hang from a free "foot" and from a foot welded where the free one is.
    stance::testing::Rng rng(seed);
    const Transform<double> X_G_foot = rng.transform(0.5);
    const MassProperties<double> foot_mass = stance::testing::random_mass(rng);
    auto build = [&](bool free_root) {
      stance::testing::Rng limbs(seed + 100);
      ModelBuilder<double> builder(free_root ? "free_foot" : "fixed_foot");
      if (free_root) {
        builder.add_body("foot", "ground", Joint<double>::free("foot", {"rx", "ry", "rz", "tx", "ty", "tz"}), foot_mass);
      } else {
        builder.add_body("foot", "ground", Joint<double>::weld("foot"), foot_mass, X_G_foot);
      }
      std::vector<std::string> names{"foot"};
      for (int i = 0; i < 6; ++i) {
        const JointKind kind = stance::testing::all_joint_kinds()[static_cast<std::size_t>(1 + i % 7)];
        const std::string name = "b" + std::to_string(i);
        builder.add_body(name, names[static_cast<std::size_t>(limbs.integer(0, static_cast<int>(names.size()) - 1))],
                         stance::testing::random_joint(limbs, kind, "j" + std::to_string(i)), stance::testing::random_mass(limbs),
                         limbs.transform(), limbs.transform());
        names.push_back(name);
      }
      return builder.build();
    };
    const Model<double> free_model = build(true), fixed_model = build(false);
    REQUIRE(free_model.nv() == fixed_model.nv() + 6);
    const int n = fixed_model.nv();
    // Free-root coordinates that reproduce X_G_foot: body-fixed XYZ angles and the position.
    const Eigen::Matrix3d& R = X_G_foot.R;
    const double ry = std::asin(R(0, 2)), rx = std::atan2(-R(1, 2), R(2, 2)), rz = std::atan2(-R(0, 1), R(0, 0));
    Eigen::VectorXd q(free_model.nv()), u = Eigen::VectorXd::Zero(free_model.nv()), tau = Eigen::VectorXd::Zero(free_model.nv());
    const Eigen::VectorXd q_rest = rng.vector(n), u_rest = rng.vector(n), tau_rest = rng.vector(n, 5.0);
    q << rx, ry, rz, X_G_foot.p, q_rest;
    u.tail(n) = u_rest;  // the welded foot is at rest
    tau.tail(n) = tau_rest;
    Data<double> free_data(free_model), fixed_data(fixed_model);
    forward_kinematics(free_model, free_data, q, u);
    REQUIRE(relative_error(free_data.X_GB[1].R, R) < 1e-14);
    Eigen::MatrixXd C(0, free_model.nv());
    Eigen::VectorXd b(0);
    ContactKinematics<double> k(free_model.nv());
    append_rows<Weld>(free_model, free_data, 1, rng.vector(0.1), C, b, k);
    const Solution s = constrained_solve(free_model, free_data, q, u, tau, C, b);
    const Eigen::VectorXd expected = aba(fixed_model, fixed_data, q_rest, u_rest, tau_rest);
    INFO("seed " << seed);
    // Tolerance: two different factorizations of well-conditioned 6 + n systems.
    CHECK(s.qdd.head<6>().cwiseAbs().maxCoeff() < 1e-11);
    CHECK(relative_error(s.qdd.tail(n), expected) < 1e-10);
  }
}
