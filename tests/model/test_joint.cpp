// Joint motion subspaces S(q) and biases Ṡu against autodiff derivatives of the joint transform,
// for every joint kind, Custom with splines and polynomials included.

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <catch2/catch.hpp>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// A model with one body hanging from ground by `joint`, so that data.X_PB[1] is the joint's
/// parent-to-body transform X_PF·X_FM(q)·X_MB.
Model<double> single_joint_model(const Joint<double>& joint, const MassProperties<double>& mass,
                                 const Transform<double>& X_PF, const Transform<double>& X_BM) {
  ModelBuilder<double> builder("single_joint");
  builder.add_body("body", "ground", joint, mass, X_PF, X_BM);
  return builder.build();
}

/// The same with random mass properties and joint frames.
Model<double> single_joint_model(const Joint<double>& joint, stance::testing::Rng& rng) {
  // One draw per statement: the order of evaluating arguments is unspecified.
  const MassProperties<double> mass = stance::testing::random_mass(rng);
  const Transform<double> X_PF = rng.transform(), X_BM = rng.transform();
  return single_joint_model(joint, mass, X_PF, X_BM);
}

/// (ω, v) in body axes of the body whose pose in its parent is X(t), from the derivatives of X:
/// [ω]× = Rᵀ Ṙ, v = Rᵀ ṗ.
Eigen::Matrix<double, 6, 1> body_velocity_from_derivative(const Transform<AutoDiff1>& X) {
  const Eigen::Matrix3d R = values(X.R), Rdot = derivatives(X.R);
  const Eigen::Matrix3d W = R.transpose() * Rdot;
  Eigen::Matrix<double, 6, 1> v;
  v << W(2, 1), W(0, 2), W(1, 0), R.transpose() * derivatives(X.p);
  return v;
}

}  // namespace

TEST_CASE("joint S(q) and Su-dot equal autodiff derivatives of the joint transform", "[joint][autodiff]") {
  for (JointKind kind : stance::testing::all_joint_kinds()) {
    for (std::uint64_t seed = 0; seed < 25; ++seed) {
      stance::testing::Rng rng(seed * 31 + static_cast<std::uint64_t>(kind));
      const Model<double> model = single_joint_model(stance::testing::random_joint(rng, kind, "j"), rng);
      const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
      Data<double> data(model);
      Data<AutoDiff1> data_ad(model_ad);
      const int n = model.nv();
      const Eigen::VectorXd q = rng.vector(n, 2.0), u = rng.vector(n, 2.0);
      forward_kinematics(model, data, q, u);
      INFO(to_string(kind) << " joint, seed " << seed);

      // Column k of S is the body velocity produced by q̇ = e_k.
      for (int k = 0; k < n; ++k) {
        forward_kinematics(model_ad, data_ad, seeded(q, Eigen::VectorXd::Unit(n, k)));
        const Eigen::Matrix<double, 6, 1> expected = body_velocity_from_derivative(data_ad.X_PB[1]);
        // Tolerance: the derivative of a product of a few rotations is exact up to rounding, ~1e-15.
        CHECK(relative_error(data.S_J[1].col(k), expected) < 1e-12);
      }
      // Ṡu = d/dt (S(q(t)) u) along q̇ = u with u held fixed.
      if (n > 0) {
        forward_kinematics(model_ad, data_ad, seeded(q, u));
        const VectorX<AutoDiff1> u_ad = u.cast<AutoDiff1>();
        const Eigen::Matrix<double, 6, 1> expected = derivatives(data_ad.S_J[1].leftCols(n) * u_ad);
        CHECK(relative_error(data.c_J[1], expected) < 1e-12);
        // A joint classed bias-free (joint_motion then skips the bias) must have Ṡu = 0 by autodiff.
        if (model.joints()[1].bias_is_zero()) CHECK(expected.norm() == 0.0);
      }
    }
  }
}

TEST_CASE("pins, sliders and 1-dof CustomJoints with f(q) = q are classed bias-free, others not", "[joint]") {
  CHECK(Joint<double>::pin("p", "q", Eigen::Vector3d(0.3, -0.2, 0.9)).bias_is_zero());
  CHECK(Joint<double>::slider("s", "q").bias_is_zero());
  CHECK(Joint<double>::weld("w").bias_is_zero());
  CHECK_FALSE(Joint<double>::universal("u", {"a", "b"}).bias_is_zero());
  CHECK_FALSE(Joint<double>::ball("b", {"a", "b", "c"}).bias_is_zero());
  CHECK_FALSE(Joint<double>::planar("p", {"a", "b", "c"}).bias_is_zero());
  // A knee: one rotation with f(q) = q and translations along splines of q.
  SpatialTransform<double> knee;
  knee.axes[0].coordinate = 0;
  knee.axes[0].function = CoordinateFunction<double>::identity();
  knee.axes[3].coordinate = 0;
  knee.axes[3].function = CoordinateFunction<double>::natural_cubic_spline({-2.0, 0.0, 1.0, 2.0}, {0.0, 0.01, 0.0, 0.02});
  CHECK_FALSE(Joint<double>::custom("knee", knee, {"q"}).bias_is_zero());
  knee.axes[3].function = CoordinateFunction<double>::linear(0.01, 0.0);
  CHECK_FALSE(Joint<double>::custom("knee", knee, {"q"}).bias_is_zero());  // ω × v
  knee.axes[3].coordinate = -1;
  CHECK(Joint<double>::custom("ankle", knee, {"q"}).bias_is_zero());
}

TEST_CASE("joint kinds have OpenSim's coordinate counts and kinds", "[joint]") {
  CHECK(Joint<double>::weld("w").dof() == 0);
  CHECK(Joint<double>::pin("p", "a").dof() == 1);
  CHECK(Joint<double>::slider("s", "a").dof() == 1);
  CHECK(Joint<double>::ball("b", {"a", "b", "c"}).dof() == 3);
  CHECK(Joint<double>::universal("u", {"a", "b"}).dof() == 2);
  CHECK(Joint<double>::planar("p", {"a", "b", "c"}).dof() == 3);
  CHECK(Joint<double>::free("f", {"a", "b", "c", "d", "e", "f"}).dof() == 6);

  ModelBuilder<double> builder;
  builder.add_body("b", "ground", Joint<double>::planar("p", {"rz", "tx", "ty"}), MassProperties<double>::from_moments(1, Eigen::Vector3d::Zero(), 1, 1, 1));
  const Model<double> model = builder.build();
  CHECK(model.coordinate(0).kind == CoordinateKind::Rotational);
  CHECK(model.coordinate(1).kind == CoordinateKind::Translational);
  CHECK(model.coordinate(2).kind == CoordinateKind::Translational);
}

TEST_CASE("a pin joint rotates about its axis by q", "[joint]") {
  // Closed form: X_FM = (rotation about the axis by q, 0).
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const Joint<double> pin = Joint<double>::pin("p", "q", axis);
  JointMotion<double> jm;
  joint_motion(pin, Eigen::Matrix<double, 1, 1>(0.7), Eigen::Matrix<double, 1, 1>(1.3), jm);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(0.7, axis).toRotationMatrix();
  CHECK((jm.X_FM.R - expected).norm() < 1e-15);
  CHECK(jm.X_FM.p.norm() == 0.0);
  CHECK((jm.S_M.col(0).head<3>() - axis).norm() < 1e-15);  // the axis is fixed in M as well
  CHECK(jm.c_M.norm() < 1e-15);
}

TEST_CASE("a parent frame without rotation composes X_PF X_FM X_MB like a rotated one", "[joint]") {
  // update_joint forms X_PF X_FM as a translation of X_FM when F is unrotated: against the transform
  // product written out, for random joints of every kind.
  for (JointKind kind : stance::testing::all_joint_kinds()) {
    stance::testing::Rng rng(901 + static_cast<std::uint64_t>(kind));
    const Joint<double> joint = stance::testing::random_joint(rng, kind, "j");
    const MassProperties<double> mass = stance::testing::random_mass(rng);
    const Transform<double> X_PF = Transform<double>::translation(rng.vector(0.5)), X_BM = rng.transform();
    const Model<double> model = single_joint_model(joint, mass, X_PF, X_BM);
    REQUIRE(model.joints()[1].parent_frame_is_unrotated());
    Data<double> data(model);
    const Eigen::VectorXd q = rng.vector(model.nv(), 2.0);
    forward_kinematics(model, data, q);
    JointMotion<double> jm;
    joint_motion(model.joints()[1], q, Eigen::VectorXd::Zero(model.nv()), jm);
    const Transform<double> expected = X_PF * jm.X_FM * X_BM.inverse();
    INFO(to_string(kind) << " joint");
    CHECK((data.X_PB[1].R - expected.R).norm() < 1e-15);
    CHECK((data.X_PB[1].p - expected.p).norm() < 1e-15);
  }
}

namespace {

/// A 1-dof CustomJoint that turns about `axis` (in rotation slot `slot`) by `function` and is offset by
/// constant translations; with `general` it also carries a translation axis driven by its coordinate
/// through a constant function, which moves nothing but sends it through joint_motion's general sweep.
Joint<double> turning_custom_joint(const Eigen::Vector3d& axis, int slot, const CoordinateFunction<double>& function,
                                   bool general) {
  SpatialTransform<double> st;
  st.axes[static_cast<std::size_t>(slot)].axis = axis;
  st.axes[static_cast<std::size_t>(slot)].coordinate = 0;
  st.axes[static_cast<std::size_t>(slot)].function = function;
  st.axes[3].function = CoordinateFunction<double>::constant(0.12);
  st.axes[4].function = CoordinateFunction<double>::constant(-0.31);
  st.axes[5].function = CoordinateFunction<double>::constant(0.05);
  if (general) st.axes[5].coordinate = 0;
  return Joint<double>::custom(general ? "general" : "turning", st, {"q"});
}

}  // namespace

TEST_CASE("a joint that turns about one axis takes joint_motion's short path, with the general sweep's results",
          "[joint]") {
  struct Case {
    Eigen::Vector3d axis;
    int elementary;  // expected Joint::elementary_axis
    double sign;
  };
  const std::vector<Case> cases{{Eigen::Vector3d::UnitX(), 0, 1.0},   {Eigen::Vector3d::UnitY(), 1, 1.0},
                                {Eigen::Vector3d::UnitZ(), 2, 1.0},   {-Eigen::Vector3d::UnitX(), 0, -1.0},
                                {-Eigen::Vector3d::UnitY(), 1, -1.0}, {-Eigen::Vector3d::UnitZ(), 2, -1.0},
                                {Eigen::Vector3d(0.3, -0.5, 0.8).normalized(), -1, 1.0}};
  const std::vector<CoordinateFunction<double>> functions{CoordinateFunction<double>::identity(),
                                                          CoordinateFunction<double>::linear(1.3, -0.2)};
  stance::testing::Rng rng(77);
  for (const Case& c : cases) {
    for (const CoordinateFunction<double>& function : functions) {
      for (int slot = 0; slot < 3; ++slot) {
        const Joint<double> turning = turning_custom_joint(c.axis, slot, function, false);
        const Joint<double> general = turning_custom_joint(c.axis, slot, function, true);
        INFO("axis " << c.axis.transpose() << ", slot " << slot << ", slope " << function.evaluate(0.0).first);
        REQUIRE(turning.turning_axis() == slot);
        CHECK(turning.elementary_axis() == c.elementary);
        if (c.elementary >= 0) CHECK(turning.turning_sign() == c.sign);
        REQUIRE(general.turning_axis() == -1);
        for (int k = 0; k < 5; ++k) {
          const Eigen::Matrix<double, 1, 1> q(rng.uniform(-3.0, 3.0)), u(rng.uniform(-3.0, 3.0));
          JointMotion<double> fast, sweep;
          joint_motion(turning, q, u, fast);
          joint_motion(general, q, u, sweep);
          // The two differ only in rounding: Rodrigues' diagonal (1 − c) + c against the exact 1 of an
          // elementary rotation, one rounding of ~1e-16 on entries of size ≤ 1.
          CHECK(relative_error(fast.X_FM.R, sweep.X_FM.R) < 4e-16);
          CHECK(fast.X_FM.p == sweep.X_FM.p);
          CHECK(fast.S_M.col(0) == sweep.S_M.col(0));
          CHECK(fast.c_M.norm() == 0.0);
          CHECK(sweep.c_M.norm() == 0.0);
        }
      }
    }
  }
  // A pin is the same joint: about Y it is elementary, about an oblique axis not, and a constant
  // rotation or a second rotation rules the short path out.
  CHECK(Joint<double>::pin("p", "q", Eigen::Vector3d::UnitY()).elementary_axis() == 1);
  CHECK(Joint<double>::pin("p", "q", Eigen::Vector3d(0, 1, 1e-9)).elementary_axis() == -1);
  CHECK(Joint<double>::pin("p", "q", Eigen::Vector3d(0, 1, 1e-9)).turning_axis() == 0);
  CHECK(Joint<double>::universal("u", {"a", "b"}).turning_axis() == -1);
  SpatialTransform<double> tilted = turning_custom_joint(Eigen::Vector3d::UnitZ(), 2, functions[0], false).transform();
  tilted.axes[0].function = CoordinateFunction<double>::constant(0.2);
  CHECK(Joint<double>::custom("tilted", tilted, {"q"}).turning_axis() == -1);
}

TEST_CASE("forward kinematics composes a pin's elementary rotation like the full transform product", "[joint][kinematics]") {
  // A chain of pins about ±x, ±y, ±z, each on a translated parent frame (so that X_PB's rotation is
  // elementary: compose_elementary_into) or on a rotated one (the full product).
  stance::testing::Rng rng(5);
  ModelBuilder<double> builder("pins");
  std::string parent = "ground";
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d axis = (i % 2 ? -1.0 : 1.0) * Eigen::Vector3d::Unit(i % 3);
    const MassProperties<double> mass = stance::testing::random_mass(rng);
    const Transform<double> X_PF = i % 4 == 3 ? rng.transform() : Transform<double>::translation(rng.vector(0.4));
    const std::string name = "b" + std::to_string(i);
    builder.add_body(name, parent, Joint<double>::pin("j" + std::to_string(i), "q" + std::to_string(i), axis), mass, X_PF);
    parent = name;
  }
  const Model<double> model = builder.build();
  int elementary = 0;
  for (int i = 1; i < model.num_bodies(); ++i) elementary += model.joints()[static_cast<std::size_t>(i)].elementary_axis_in_parent() >= 0;
  CHECK(elementary == 9);
  Data<double> data(model);
  for (int state = 0; state < 5; ++state) {
    const Eigen::VectorXd q = rng.vector(model.nv(), 3.0);
    forward_kinematics(model, data, q);
    for (int i = 1; i < model.num_bodies(); ++i) {
      const Transform<double> expected = data.X_GB[static_cast<std::size_t>(model.body(i).parent)] * data.X_PB[static_cast<std::size_t>(i)];
      INFO("body " << i << ", state " << state);
      // The same sums, less the products by exact zeros: equal up to the order of two roundings.
      CHECK(relative_error(data.X_GB[static_cast<std::size_t>(i)].R, expected.R) < 4e-16);
      CHECK(relative_error(data.X_GB[static_cast<std::size_t>(i)].p, expected.p) < 4e-16);
    }
  }
}
