// The constraint system: feet of different models in one solve, activation held across contributors and
// optionally iterated, the time-dependent models' weights, reactions at the CoP, and bad input.

#include "support/scalars.hpp"

#include <stance/samples/reference_gait_model.hpp>
#include <stance/contact/constraint_system.hpp>
#include <stance/stance.hpp>

#include <catch2/catch.hpp>

using namespace stance;
using namespace stance::contact;
using stance::testing::relative_error;

namespace {

constexpr double kG = 9.80665;

/// A free box of mass m whose mass centre is at its frame origin, resting with its bottom face
/// (y = −half_height in the box frame) on the ground.
Model<double> free_box(double mass) {
  ModelBuilder<double> builder("box");
  builder.add_body("box", "ground", Joint<double>::free("free", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   MassProperties<double>::from_moments(mass, Eigen::Vector3d::Zero(), 0.2, 0.4, 0.3));
  return builder.build();
}

constexpr double kHalfHeight = 0.1;

/// Generalized forces of the total column: gravity + velocity + τ.
template <class S>
VectorX<S> total_force(const Model<S>& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& u, const VectorX<S>& tau) {
  VectorX<S> F = tau;
  F += gravity_force(model, data, q);
  F += velocity_force(model, data, q, u);
  return F;
}

template <class S> struct BoxFrame {
  Model<S> model = free_box(3.0).cast<S>();
  Data<S> data{model};
  VectorX<S> q = VectorX<S>::Zero(6), u = VectorX<S>::Zero(6);
  BoxFrame() {
    q(4) = S(kHalfHeight);
    forward_kinematics(model, data, q, u);
  }
};

ContactInput under_box(double force_y, double force_x = 0.0) {
  ContactInput in;
  in.cop_G = Eigen::Vector3d(0.0, 0.0, 0.0);
  in.force_G = Eigen::Vector3d(force_x, force_y, 0.0);
  return in;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("A box pushed sideways: the friction cone switches the no-slip rows off, and iterating settles",
                        "[constraint-system]", stance::testing::Scalars) {
  using S = TestType;
  const double tol = stance::testing::algebra_tolerance<S>();
  BoxFrame<S> box;
  const double m = 3.0, weight = m * kG;
  // A horizontal push of 2 μ m g at the mass centre: the no-slip rows would need a friction force of
  // about that size, outside the cone μ F̂_Y with the measured F̂_Y = m g.
  VectorX<S> tau = VectorX<S>::Zero(6);
  tau(3) = S(2.0 * 0.65 * weight);
  const VectorX<S> F = total_force(box.model, box.data, box.q, box.u, tau);
  const MatrixX<S> M = crba(box.model, box.data, box.q);

  for (int passes : {1, 4}) {
    ConstraintSystemOptions options;
    options.max_passes = passes;
    ConstraintSystem<S> set(box.model, {Contact<S>::template at_cop<Rolling>("foot", "box")}, options);
    set.prepare(box.data, {under_box(weight)});
    const FrameActivation& result = set.settle(M, F);
    const std::vector<RowReason>& reasons = result.contacts[0].reasons;  // NonPenetrate, NoSlipX, NoSlipZ, NoTwistY
    CHECK(reasons[0] == RowReason::InContact);
    CHECK(reasons[1] == RowReason::OutsideFrictionCone);
    CHECK(reasons[2] == RowReason::OutsideFrictionCone);
    CHECK(reasons[3] == RowReason::NoSlipOff);
    CHECK(result.rows == 1);
    // One decision from the all-on solve; iterating re-solves once more and sees the same set.
    CHECK(result.passes == (passes == 1 ? 1 : 2));
    CHECK(result.converged == (passes != 1));

    // With only the normal row, the box slides: closed form a_x = push/m, a_y = 0, normal force m g.
    MatrixX<S> lambda(1, 1), qdd(6, 1), Fm = F, B(1, 1);
    B(0, 0) = set.bias()(0);
    set.solve(Fm, B, lambda, qdd);
    CHECK(std::abs(scalar_value(qdd(3, 0)) - 2.0 * 0.65 * kG) < tol * kG);
    CHECK(std::abs(scalar_value(qdd(4, 0))) < tol * kG);
    Eigen::Matrix<S, 6, 1> wrench = Eigen::Matrix<S, 6, 1>::Zero();
    set.reaction(0, lambda, wrench);
    CHECK(std::abs(scalar_value(wrench(4)) - weight) < tol * weight);
  }
}

TEMPLATE_LIST_TEST_CASE("A MultiPoint box at rest carries its weight at the CoP, with redundant points", "[constraint-system]",
                        stance::testing::Scalars) {
  using S = TestType;
  BoxFrame<S> box;
  const double weight = 3.0 * kG;
  MultiPoint points;
  for (double x : {-0.2, 0.2})
    for (double z : {-0.15, 0.15}) points.points_B.emplace_back(x, -kHalfHeight, z);
  points.points_B.emplace_back(0.0, -kHalfHeight, 0.0);
  points.full_weight_radius = 1.0;  // all five points fully on: 15 rows on a 6-dof body
  points.zero_weight_radius = 2.0;
  points.rows = MultiPointRows::BallAtEachPoint;
  ConstraintSystem<S> set(box.model, {Contact<S>::time_dependent("foot", "box", points)});
  CHECK(set.weighted());
  set.prepare(box.data, {under_box(weight)});
  const VectorX<S> F = total_force<S>(box.model, box.data, box.q, box.u, VectorX<S>::Zero(6));
  const FrameActivation& result = set.settle(crba(box.model, box.data, box.q), F);
  CHECK(result.rows == 15);
  CHECK(result.passes == 0);  // Ball rows depend on the measured load only
  MatrixX<S> lambda(15, 1), qdd(6, 1), Fm = F, B = set.bias();
  set.solve(Fm, B, lambda, qdd);
  CHECK(lambda.allFinite());
  Eigen::Matrix<S, 6, 1> wrench = Eigen::Matrix<S, 6, 1>::Zero();
  set.reaction(0, lambda, wrench);
  // The regularization shrinks the reaction by about (w_R/w_C)²/σ² relative (weighted_solver.hpp); for
  // this light box S = C M⁻¹ Cᵀ has σ ≈ 1/m, so the shrink is ≈ 1e-4 m² ≈ 1e-3: the weight is carried
  // to 1e-2 relative and q̈ is of that order times g.
  CHECK(std::abs(scalar_value(wrench(4)) - weight) < 1e-2 * weight);
  CHECK(std::abs(scalar_value(wrench(1))) < 1e-6 * weight);  // no twist about Y at the centred CoP
  for (int i = 0; i < 6; ++i) CHECK(std::abs(scalar_value(qdd(i, 0))) < 1e-2 * kG);
}

TEST_CASE("Two feet with different models in one solve equal the rows stacked by hand", "[constraint-system]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  Data<double> data(model);
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(model.nv());
  for (int i = 0; i < model.nv(); ++i) u(i) = 0.3 * std::sin(1.0 + i);
  forward_kinematics(model, data, q, u);
  const int right = model.body_index("calcn_r"), left = model.body_index("calcn_l");
  const Eigen::Vector3d p_right_B(0.12, -0.02, 0.01), p_left_B(0.05, -0.02, -0.01);
  std::vector<ContactInput> inputs(2);
  inputs[0].cop_G = data.X_GB[right].apply(p_right_B);
  inputs[0].force_G = Eigen::Vector3d(50.0, 900.0, 10.0);
  inputs[1].cop_G = data.X_GB[left].apply(p_left_B);
  inputs[1].force_G = Eigen::Vector3d(-30.0, 400.0, 0.0);

  ConstraintSystemOptions options;
  options.policy = ActivationPolicy::AllRowsOn;
  ConstraintSystem<double> set(model, {Contact<double>::at_cop<Rolling>("right", "calcn_r"), Contact<double>::at_cop<Weld>("left", "calcn_l")},
                         options);
  set.prepare(data, inputs);
  const Eigen::MatrixXd M = crba(model, data, q);
  const Eigen::VectorXd F = total_force<double>(model, data, q, u, Eigen::VectorXd::Zero(model.nv()));
  const FrameActivation& result = set.settle(M, F);
  REQUIRE(result.rows == 10);
  CHECK(result.rank == 10);

  // By hand: each model's rows at its CoP material point, stacked right then left. crba and the force
  // terms above overwrite the kinematics in `data`: rows need the forward kinematics of (q, u).
  forward_kinematics(model, data, q, u);
  ContactKinematics<double> k(model.nv());
  Eigen::MatrixXd C(10, model.nv());
  Eigen::VectorXd b(10);
  compute_contact_kinematics(model, data, right, p_right_B, k);
  Rolling::rows(k, RowOptions(), C.topRows(4), b.head(4));
  const Eigen::Matrix<double, 6, 4> W_right = Rolling::wrench_directions(k);
  compute_contact_kinematics(model, data, left, p_left_B, k);
  Weld::rows(k, RowOptions(), C.bottomRows(6), b.tail(6));
  CHECK(relative_error(set.active_rows(), C) < 1e-12);  // the CoP round trip through the foot frame
  CHECK(relative_error(set.bias(), b) < 1e-12);

  ConstrainedSolver<double> solver(model.nv(), 10);
  solver.factor(M, C);
  Eigen::MatrixXd lambda_ref(10, 1), qdd_ref(model.nv(), 1), lambda(10, 1), qdd(model.nv(), 1);
  solver.solve(Eigen::MatrixXd(F), Eigen::MatrixXd(b), lambda_ref, qdd_ref);
  set.solve(Eigen::MatrixXd(F), Eigen::MatrixXd(set.bias()), lambda, qdd);
  CHECK(relative_error(qdd, qdd_ref) < 1e-10);
  Eigen::Matrix<double, 6, 1> wrench = Eigen::Matrix<double, 6, 1>::Zero();
  set.reaction(0, lambda, wrench);
  CHECK(relative_error(wrench, W_right * lambda_ref.topRows(4)) < 1e-10);
  set.reaction(1, lambda, wrench);
  // Weld's rows are HoldX, HoldY, HoldZ, then HoldRotX, HoldRotY, HoldRotZ: λ = [F; M] in ground axes.
  Eigen::Matrix<double, 6, 1> weld_wrench;
  weld_wrench << lambda_ref.bottomRows(3), lambda_ref.block(4, 0, 3, 1);
  CHECK(relative_error(wrench, weld_wrench) < 1e-10);
}

namespace {

/// The largest |C q̈ − b| of the active rows after the frame's total solve, and the largest |b|.
template <class S> std::pair<double, double> row_residual(const ConstraintSystem<S>& set, const VectorX<S>& F, int n) {
  MatrixX<S> lambda(set.rows(), 1), qdd(n, 1), Fm = F, B = set.bias();
  set.solve(Fm, B, lambda, qdd);
  const VectorX<S> rho = set.active_rows() * qdd.col(0) - set.bias();
  double residual = 0.0, demand = 0.0;
  for (int r = 0; r < set.rows(); ++r) {
    residual = std::max(residual, std::abs(scalar_value(rho(r))));
    demand = std::max(demand, std::abs(scalar_value(set.bias()(r))));
  }
  return {residual, demand};
}

}  // namespace

TEST_CASE("MultiPoint on a turning foot: Balls at several points contradict, normal rows at the points do not",
          "[constraint-system]") {
  // A box rolling about its X axis and pitching about Z (ω in the sole plane, none about the normal Y),
  // with five points on its bottom face, all of weight 1. Two material points P, Q of a rigid body
  // turning at ω cannot both have zero acceleration: a_Q − a_P = α × r + ω × (ω × r), r = Q − P, and
  // the centripetal part has the component −|ω × r|²/|r| along r, which no α can cancel (α × r ⟂ r).
  // So Balls at several points contradict by about |ω|² |r| (here 3.6² × 0.2 ≈ 2.6 m/s²). The normal
  // rows e_Y · a_Q = 0 at points of the sole plane (r ⟂ e_Y) with a Ball at the CoP ask for
  // (α × r)_Y = −(ω × (ω × r))_Y = −ω_Y (ω · r) = 0: two components of α, which any rigid motion meets.
  BoxFrame<double> box;
  box.u(0) = 3.0;  // rx
  box.u(2) = 2.0;  // rz
  box.u(3) = 0.5;  // tx
  MultiPoint points;
  for (double x : {-0.2, 0.2})
    for (double z : {-0.15, 0.15}) points.points_B.emplace_back(x, -kHalfHeight, z);
  points.points_B.emplace_back(0.1, -kHalfHeight, 0.05);
  points.full_weight_radius = 1.0;  // every point has weight 1
  points.zero_weight_radius = 2.0;
  const Eigen::VectorXd F = total_force<double>(box.model, box.data, box.q, box.u, Eigen::VectorXd::Zero(6));
  const Eigen::MatrixXd M = crba(box.model, box.data, box.q);
  std::pair<double, double> ball, normal;
  for (MultiPointRows rows : {MultiPointRows::BallAtEachPoint, MultiPointRows::NormalAtPointsBallAtCoP}) {
    points.rows = rows;
    ConstraintSystem<double> set(box.model, {Contact<double>::time_dependent("foot", "box", points)});
    forward_kinematics(box.model, box.data, box.q, box.u);  // the rows read it; total_force's RNEA overwrote it
    set.prepare(box.data, {under_box(3.0 * kG)});
    set.settle(M, F);
    CHECK(set.rows() == (rows == MultiPointRows::BallAtEachPoint ? 15 : 3 + 5));
    (rows == MultiPointRows::BallAtEachPoint ? ball : normal) = row_residual(set, F, 6);
  }
  CAPTURE(ball.first, ball.second, normal.first, normal.second);
  // Contradicting rows: the least-squares compromise misses them by a good part of the centripetal
  // term; consistent rows are met to the regularization, 1e-4 of the demand per weight-1 row
  // (weighted_solver.hpp), so 1e-3 of the largest demand leaves a margin of ten.
  CHECK(ball.first > 0.1 * 3.6 * 3.6 * 0.2);
  CHECK(normal.first < 1e-3 * normal.second);
  CHECK(normal.second > 1.0);  // the demand is not trivially zero
}

TEST_CASE("A solver weight of 0.5 meets 99.84 % of the demand (closed form); a MultiPoint weight of 0.5 meets half",
          "[constraint-system]") {
  // One MultiPoint point under the box's mass centre (BallAtEachPoint: its three rows decouple, S is
  // diagonal), the CoP at distance d from it and the falloff 0 … 2d, so its weight is exactly 0.5 at
  // d (raised cosine at mid-ramp). At rest under gravity the free motion falls at g: the vertical row
  // demands +g relative to it. For one soft row alone (Ŝ = w²), weighted_solver.hpp's solution gives
  // the unmet fraction of that demand in closed form,
  //   f = w_R² / (w⁴ Q + w_R²) · w_E² / K,  K = w_E² + w_C² w²,  Q = w_E² w_C² / K,
  // i.e. ≈ w_R² / (w_R² + w_C² w⁴): with the defaults 1000 : 100 : 1, f = 1.60e-3 at w = 0.5, 1.0e-4 at
  // w = 1 and 0.50 at w = 0.1 — weights act through w⁴, so a row is nearly rigid down to w ≈ 0.3.
  BoxFrame<double> box;
  const Eigen::VectorXd F = total_force<double>(box.model, box.data, box.q, box.u, Eigen::VectorXd::Zero(6));
  const Eigen::MatrixXd M = crba(box.model, box.data, box.q);
  const LeastSquaresWeights ls;
  for (double w : {1.0, 0.5, 0.1}) {
    CAPTURE(w);
    const double d = 0.05;
    MultiPoint one;
    one.points_B = {Eigen::Vector3d(0.0, -kHalfHeight, 0.0)};
    one.rows = MultiPointRows::BallAtEachPoint;
    one.weight_is_met_fraction = false;  // w is the solver weight here
    one.full_weight_radius = 0.0;
    // weight 1 − ½(1 − cos(π d / b)) = w for b = π d / acos(2 w − 1); w = 1: any b > d with the point
    // inside the full radius instead.
    if (w == 1.0) {
      one.full_weight_radius = 2 * d;
      one.zero_weight_radius = 3 * d;
    } else {
      one.zero_weight_radius = 3.14159265358979323846 * d / std::acos(2 * w - 1);
    }
    REQUIRE(one.weight(0, Eigen::Vector3d(d, -kHalfHeight, 0.0)) == Approx(w).epsilon(1e-14));
    ConstraintSystem<double> set(box.model, {Contact<double>::time_dependent("foot", "box", one)});
    ContactInput in = under_box(3.0 * kG);
    in.cop_G = Eigen::Vector3d(d, 0.0, 0.0);
    set.prepare(box.data, {in});
    set.settle(M, F);
    REQUIRE(set.rows() == 3);
    Eigen::MatrixXd lambda(3, 1), qdd(6, 1), B = set.bias();
    set.solve(Eigen::MatrixXd(F), B, lambda, qdd);
    const double wE2 = ls.equations * ls.equations, wC2 = ls.constraints * ls.constraints,
                 wR2 = ls.regularization * ls.regularization, s = w * w;
    const double K = wE2 + wC2 * s, Q = wE2 * wC2 / K;
    const double unmet = wR2 / (s * s * Q + wR2) * wE2 / K;
    // The box falls at f g (the vertical row is ty's acceleration); double algebra on 3 × 3 systems.
    CHECK(qdd(4, 0) == Approx(-unmet * kG).epsilon(1e-9));
    CHECK(std::abs(qdd(3, 0)) < 1e-12);
    if (w == 0.5) CHECK(unmet == Approx(1.5974e-3).epsilon(1e-4));

    // MultiPoint's default reads the distance weight as the fraction met: a sole point's coefficient
    // w is given the solver weight row_weight_for_met_fraction(w) (0.1 for 0.5), so the row is met to
    // w of its demand, up to the w_E ≫ w_C approximation, (w_C/w_E)² = 1e-2 of the unmet part at most;
    // w = 1 keeps solver weight 1 and its own unmet 1e-4 (w_R/w_C)², hence the 2e-4 floor.
    one.weight_is_met_fraction = true;
    ConstraintSystem<double> met(box.model, {Contact<double>::time_dependent("foot", "box", one)});
    met.prepare(box.data, {in});
    met.settle(M, F);
    REQUIRE(met.rows() == 3);
    met.solve(Eigen::MatrixXd(F), Eigen::MatrixXd(met.bias()), lambda, qdd);
    CHECK(std::abs(-qdd(4, 0) / kG - (1.0 - w)) <= 1e-2 * (1.0 - w) + 2e-4);
  }
}

TEST_CASE("SinglePoint and MultiPoint weights follow the CoP continuously", "[constraint-system]") {
  const SinglePoint single;
  // Hinge at heel strike, weld at mid-stance, ball towards toe-off (Dorn et al. 2012 Fig. 1).
  CHECK(single.rotation_weights(0.0) == Eigen::Vector3d(1, 1, 0));
  CHECK(single.rotation_weights(0.105) == Eigen::Vector3d(1, 1, 1));
  CHECK(single.rotation_weights(0.25) == Eigen::Vector3d(0, 0, 0));
  const MultiPoint multi = MultiPoint::gait2392(false);
  REQUIRE(multi.points_B.size() == 5);
  CHECK(MultiPoint::gait2392(true).points_B[0].z() == -multi.points_B[0].z());
  CHECK(multi.weight(0, multi.points_B[0] + Eigen::Vector3d(0.015, 0.3, 0.0)) == 1.0);  // Y (off the sole plane) ignored
  CHECK(multi.weight(0, multi.points_B[0] + Eigen::Vector3d(0.0, 0.0, 0.1)) == 0.0);
  CHECK(multi.weight(0, multi.points_B[0] + Eigen::Vector3d(0.06, 0.0, 0.0)) == Approx(0.5).epsilon(1e-12));

  // C¹: over a fine sweep of the CoP, each step's change is bounded by the largest slope π/(2 × width)
  // times the step, and the slope itself changes by O(step) (no kink).
  const double h = 1e-5;
  double largest_jump = 0.0;
  for (double x = -0.05; x < 0.3; x += h) {
    const Eigen::Vector3d w0 = single.rotation_weights(x), w1 = single.rotation_weights(x + h),
                          w2 = single.rotation_weights(x + 2 * h);
    CHECK((w1 - w0).cwiseAbs().maxCoeff() <= 3.1416 / (2 * single.ramp_width) * h * 1.0001);
    largest_jump = std::max(largest_jump, ((w2 - w1) - (w1 - w0)).cwiseAbs().maxCoeff());
    const Eigen::Vector3d d(x, 0, 0);
    const double m0 = multi.weight(2, d), m1 = multi.weight(2, d + Eigen::Vector3d(h, 0, 0));
    CHECK(std::abs(m1 - m0) <= 3.1416 / (2 * 0.08) * h * 1.0001);
  }
  // Second differences of a C¹ piecewise-C² function are O(h²) (with π²/(2w²) h² at most).
  CHECK(largest_jump < 3.2 * 3.2 / (2 * 0.02 * 0.02) * h * h * 1.01);
}

TEST_CASE("The weighted solve of a SinglePoint foot changes continuously as the CoP moves", "[constraint-system]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  Data<double> data(model);
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(model.nv());
  forward_kinematics(model, data, q, u);
  const Eigen::MatrixXd M = crba(model, data, q);
  const Eigen::VectorXd F = total_force<double>(model, data, q, u, Eigen::VectorXd::Zero(model.nv()));
  ConstraintSystem<double> set(model, {Contact<double>::time_dependent("right", "calcn_r", contact::SinglePoint{})});
  const int foot = model.body_index("calcn_r");
  auto solve_at = [&](double x) {
    std::vector<ContactInput> in(1);
    in[0].cop_G = data.X_GB[foot].apply(Eigen::Vector3d(x, -0.02, 0.0));
    in[0].force_G = Eigen::Vector3d(0, 700, 0);
    set.prepare(data, in);
    set.settle(M, F);
    Eigen::MatrixXd lambda(set.rows(), 1), qdd(model.nv(), 1);
    set.solve(Eigen::MatrixXd(F), Eigen::MatrixXd(set.bias()), lambda, qdd);
    return Eigen::VectorXd(qdd.col(0));
  };
  // Across the weld → ball ramp q̈ changes (the weights matter), and continuously: at the CoP where a
  // 0.1 mm step changes q̈ most, a ten times smaller step changes it about ten times less (a jump
  // would not shrink). The change is steep near weight 0, where the rows let go.
  const Eigen::VectorXd start = solve_at(0.139), end = solve_at(0.161);
  CHECK((end - start).norm() > 1e-3);
  double largest_step = 0.0, steepest = 0.0;
  Eigen::VectorXd previous = start;
  for (double x = 0.1391; x <= 0.161; x += 1e-4) {
    const Eigen::VectorXd now = solve_at(x);
    if ((now - previous).norm() > largest_step) {
      largest_step = (now - previous).norm();
      steepest = x - 1e-4;
    }
    previous = now;
  }
  const double small_step = (solve_at(steepest + 1e-5) - solve_at(steepest)).norm();
  CAPTURE(steepest, largest_step, small_step);
  CHECK(small_step < 0.2 * largest_step);
  // At the heel the ball rows are on and the rotational Z row is off: its reason says why.
  solve_at(0.0);
  CHECK(set.activation().contacts[0].reasons[5] == RowReason::ZeroWeight);
  CHECK(set.activation().rows == 5);
}

TEST_CASE("Constraint systems reject bad input, naming the contact and the value", "[constraint-system]") {
  const Model<double> model = free_box(3.0);
  Data<double> data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  forward_kinematics(model, data, q, q);
  using C = Contact<double>;
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::at_cop<Rolling>("right", "calcn_r")}),
                    Catch::Contains("contact 'right'") && Catch::Contains("no body 'calcn_r'"));
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::at_cop<Rolling>("right", "ground")}), Catch::Contains("cannot be ground"));
  ActivationParameters bad;
  bad.friction_coefficient = 0.0;
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::at_cop<Rolling>("right", "box", bad)}),
                    Catch::Contains("contact 'right'") && Catch::Contains("friction coefficient must be > 0, got 0"));
  bad = ActivationParameters();
  bad.contact_radius = -0.01;
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::at_cop<Rolling>("right", "box", bad)}),
                    Catch::Contains("contact radius must be finite and >= 0 m, got -0.01"));
  SinglePoint overlap;
  overlap.weld_to_ball = 0.065;
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::time_dependent("right", "box", overlap)}),
                    Catch::Contains("contact 'right': SinglePoint ramps overlap"));
  MultiPoint radii = MultiPoint::gait2392(false);
  radii.zero_weight_radius = 0.01;
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::time_dependent("left", "box", radii)}),
                    Catch::Contains("contact 'left': MultiPoint radii"));
  CHECK_THROWS_WITH(ConstraintSystem<double>(model, {C::at_cop<Point>("a", "box"), C::at_cop<Weld>("a", "box")}),
                    Catch::Contains("two contacts are named 'a'"));

  ConstraintSystem<double> set(model, {C::at_cop<Rolling>("right", "box")});
  ContactInput in;
  in.force_G = Eigen::Vector3d(0, 500, 0);  // loaded, CoP left NaN
  CHECK_THROWS_WITH(set.prepare(data, {in}), Catch::Contains("contact 'right': the foot is loaded") &&
                                                 Catch::Contains("CoP (nan nan nan) is not finite"));
  in.force_G(0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(set.prepare(data, {in}), Catch::Contains("contact 'right': measured force"));
  CHECK_THROWS_WITH(set.prepare(data, {in, in}), Catch::Contains("2 inputs for 1 contacts"));

  // Two welds on a 6-dof body: 12 hard rows > 6 dof.
  ConstraintSystemOptions options;
  options.method = SolveMethod::Hard;
  ConstraintSystem<double> welds(model, {C::at_cop<Weld>("heel", "box"), C::at_cop<Weld>("toe", "box")}, options);
  std::vector<ContactInput> two(2);
  for (ContactInput& i : two) {
    i.cop_G = Eigen::Vector3d::Zero();
    i.force_G = Eigen::Vector3d(0, 100, 0);
  }
  welds.prepare(data, two);
  CHECK_THROWS_WITH(welds.settle(crba(model, data, q), Eigen::VectorXd::Zero(6)),
                    Catch::Contains("contacts 'heel', 'toe' have 12 active rows, more than the model's 6 degrees of freedom"));
}
