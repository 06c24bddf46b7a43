// A user's own time-dependent contact model (contact/time_dependent.hpp): one type, defined here in
// the test alone, placed on a foot with Contact::time_dependent and solved by the constraint system,
// checked against the weighted solver given the same rows and weights, and against the closed form
// of one soft row.

#include "support/scalars.hpp"

#include <stance/contact/constraint_system.hpp>
#include <stance/stance.hpp>

#include <catch2/catch.hpp>

#include <string>

using namespace stance;
using namespace stance::contact;
using stance::testing::relative_error;

namespace {

constexpr double kG = 9.80665;
constexpr double kHalfHeight = 0.1;

/// The user's model: a Ball at the CoP, every row of the same weight (0.5 by default).
struct ConstantWeightBall {
  using Rows = Ball;
  double w = 0.5;

  void check(const std::string& contact) const {
    require(w > 0.0 && w <= 1.0, "contact '", contact, "': ConstantWeightBall weight must be in (0, 1], got ", w);
  }
  int points() const { return 1; }
  ContactPoint point(int) const { return ContactPoint{}; }
  double weight(int, int, const RowWeightState&) const { return w; }
};

/// A free box of mass 3 kg, its mass centre at its frame origin, resting on its bottom face
/// (y = −kHalfHeight in the box frame).
Model<double> free_box() {
  ModelBuilder<double> builder("box");
  builder.add_body("box", "ground", Joint<double>::free("free", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   MassProperties<double>::from_moments(3.0, Eigen::Vector3d::Zero(), 0.2, 0.4, 0.3));
  return builder.build();
}

}  // namespace

TEST_CASE("A user's own time-dependent model is one type: its weights reach the weighted solve", "[time-dependent]") {
  const Model<double> model = free_box();
  Data<double> data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), u = Eigen::VectorXd::Zero(6);
  q(4) = kHalfHeight;

  SECTION("at rest, the CoP under the mass centre: the closed form of one soft row") {
    forward_kinematics(model, data, q, u);
    ConstraintSystem<double> system(model, {Contact<double>::time_dependent("foot", "box", ConstantWeightBall{})});
    REQUIRE(system.weighted());
    REQUIRE(system.contacts()[0].time_dependent_model<ConstantWeightBall>() != nullptr);
    REQUIRE(system.contacts()[0].time_dependent_model<SinglePoint>() == nullptr);
    ContactInput in;
    in.cop_G = Eigen::Vector3d::Zero();
    in.force_G = Eigen::Vector3d(0.0, 3.0 * kG, 0.0);
    system.prepare(data, {in});
    const Eigen::MatrixXd M = crba(model, data, q);
    const Eigen::VectorXd F = gravity_force(model, data, q);
    system.settle(M, F);
    REQUIRE(system.rows() == 3);
    CHECK(system.activation().contacts[0].weights == std::vector<double>{0.5, 0.5, 0.5});
    CHECK(system.row_weights().isApproxToConstant(0.5, 0.0));
    Eigen::MatrixXd lambda(3, 1), qdd(6, 1);
    system.solve(Eigen::MatrixXd(F), Eigen::MatrixXd(system.bias()), lambda, qdd);
    // The three rows at the CoP under the mass centre decouple (S diagonal: M is, and each row's
    // coefficients lie on other coordinates), and only the vertical one has a demand, +g against the
    // free fall. One soft row of weight w leaves unmet the fraction
    //   f = w_R² / (w⁴ Q + w_R²) · w_E² / K,  K = w_E² + w_C² w²,  Q = w_E² w_C² / K
    // (weighted_solver.hpp; test_constraint_system.cpp checks the same with MultiPoint): 1.5974e-3 at
    // w = 0.5, against 1.0e-4 at w = 1, so a weight that does not reach the solve fails this check.
    const LeastSquaresWeights ls;
    const double wE2 = ls.equations * ls.equations, wC2 = ls.constraints * ls.constraints,
                 wR2 = ls.regularization * ls.regularization, s = 0.25;
    const double K = wE2 + wC2 * s, Q = wE2 * wC2 / K;
    const double unmet = wR2 / (s * s * Q + wR2) * wE2 / K;
    REQUIRE(unmet == Approx(1.5974e-3).epsilon(1e-4));
    // Double algebra on 3 × 3 systems of entries near 1: 1e-9 of g.
    CHECK(qdd(4, 0) == Approx(-unmet * kG).epsilon(1e-9));
    CHECK(std::abs(qdd(3, 0)) < 1e-12);
    CHECK(std::abs(qdd(5, 0)) < 1e-12);
  }

  SECTION("moving, the CoP off the mass centre: the weighted solver given the same rows and weights") {
    q(0) = 0.1;
    q(2) = -0.05;
    u << 0.3, -0.2, 0.5, 0.4, 0.0, -0.3;
    forward_kinematics(model, data, q, u);
    ConstantWeightBall own;
    own.w = 0.3;
    ConstraintSystem<double> system(model, {Contact<double>::time_dependent("foot", "box", own)});
    ContactInput in;
    in.cop_G = Eigen::Vector3d(0.06, 0.0, -0.03);
    in.force_G = Eigen::Vector3d(5.0, 3.0 * kG, -2.0);
    system.prepare(data, {in});
    const Eigen::MatrixXd M = crba(model, data, q);
    Eigen::MatrixXd F(6, 2);
    F.col(0) = gravity_force(model, data, q) + velocity_force(model, data, q, u);
    F.col(1) << 1.0, -2.0, 0.5, 4.0, -3.0, 2.0;
    system.settle(M, F.col(0));
    REQUIRE(system.rows() == 3);
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, 2), lambda(3, 2), qdd(6, 2);
    B.col(0) = system.bias();
    system.solve(F, B, lambda, qdd);

    WeightedConstrainedSolver<double> solver(6, 3);
    const Eigen::MatrixXd C = system.active_rows();
    solver.factor(M, C, Eigen::Vector3d::Constant(0.3));
    Eigen::MatrixXd lambda_ref(3, 2), qdd_ref(6, 2);
    solver.solve(F, B, lambda_ref, qdd_ref);
    // The same algebra on the same inputs: equal to rounding (1e-12 relative); with the rows' weights
    // at 1 instead, λ differs by far more (checked below).
    CHECK(relative_error(lambda, lambda_ref) < 1e-12);
    CHECK(relative_error(qdd, qdd_ref) < 1e-12);
    WeightedConstrainedSolver<double> unweighted(6, 3);
    unweighted.factor(M, C, Eigen::Vector3d::Ones());
    unweighted.solve(F, B, lambda_ref, qdd_ref);
    CHECK(relative_error(lambda, lambda_ref) > 1e-3);
  }

  SECTION("its check runs when the contact is built into a system, naming the contact") {
    ConstantWeightBall bad;
    bad.w = 1.5;
    CHECK_THROWS_WITH(ConstraintSystem<double>(model, {Contact<double>::time_dependent("left", "box", bad)}),
                      Catch::Contains("contact 'left': ConstantWeightBall weight must be in (0, 1], got 1.5"));
  }
}
