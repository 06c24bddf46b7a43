// Point, frame and mass-centre Jacobians and their J̇u terms against autodiff of the positions.

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <catch2/catch.hpp>

using namespace stance;
using stance::testing::relative_error;

TEST_CASE("Jacobians equal autodiff derivatives of positions; Jdotu the derivative of J·u", "[jacobian][autodiff]") {
  for (std::uint64_t seed = 100; seed < 116; ++seed) {
    const Model<double> model = stance::testing::random_tree(seed, 40);
    const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
    Data<double> data(model);
    Data<AutoDiff1> data_ad(model_ad);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const Eigen::VectorXd q = rng.vector(n, 1.5), u = rng.vector(n, 1.5);
    forward_kinematics(model, data, q, u);
    INFO("tree seed " << seed << ", " << n << " dof");

    Eigen::MatrixXd J(3, n), J6(6, n), Jcom(3, n);
    center_of_mass_jacobian(model, data, Jcom);
    for (int body = 1; body < model.num_bodies(); ++body) {
      const Eigen::Vector3d p_BoP_B = rng.vector(0.3);
      point_jacobian(model, data, body, p_BoP_B, J);
      frame_jacobian(model, data, body, p_BoP_B, J6);
      // Column by column: seed q̇ = e_k and differentiate the point's position and the frame's rotation.
      for (int k = 0; k < n; ++k) {
        forward_kinematics(model_ad, data_ad, seeded(q, Eigen::VectorXd::Unit(n, k)));
        const Vector3<AutoDiff1> p = data_ad.X_GB[body].apply(p_BoP_B.cast<AutoDiff1>());
        // Tolerance: AD is exact up to rounding of a few dozen transform products.
        CHECK(relative_error(J.col(k), derivatives(p)) < 1e-12);
        const Eigen::Matrix3d W = derivatives(data_ad.X_GB[body].R) * values(data_ad.X_GB[body].R).transpose();
        CHECK(relative_error(J6.col(k).head<3>(), Eigen::Vector3d(W(2, 1), W(0, 2), W(1, 0))) < 1e-12);
        CHECK(relative_error(J6.col(k).tail<3>(), J.col(k)) < 1e-15);
      }
      // Jdotu = d/dt (J(q) u) along q̇ = u, u held fixed.
      forward_kinematics(model_ad, data_ad, seeded(q, u));
      Eigen::Matrix<AutoDiff1, 3, Eigen::Dynamic> J_ad(3, n);
      Eigen::Matrix<AutoDiff1, 6, Eigen::Dynamic> J6_ad(6, n);
      point_jacobian(model_ad, data_ad, body, p_BoP_B.cast<AutoDiff1>(), J_ad);
      frame_jacobian(model_ad, data_ad, body, p_BoP_B.cast<AutoDiff1>(), J6_ad);
      const VectorX<AutoDiff1> u_ad = u.cast<AutoDiff1>();
      // Tolerance 1e-10: J̇u sums products of O(n) velocity terms of size up to ~10.
      CHECK(relative_error(point_jdotu(model, data, body, p_BoP_B), derivatives(J_ad * u_ad)) < 1e-10);
      CHECK(relative_error(frame_jdotu(model, data, body, p_BoP_B), derivatives(J6_ad * u_ad)) < 1e-10);
      CHECK(relative_error(point_velocity(model, data, body, p_BoP_B), J * u) < 1e-12);
    }

    // Mass centre: J_com columns are derivatives of p_com; J̇u_com the derivative of J_com u.
    for (int k = 0; k < n; ++k) {
      forward_kinematics(model_ad, data_ad, seeded(q, Eigen::VectorXd::Unit(n, k)));
      CHECK(relative_error(Jcom.col(k), derivatives(center_of_mass(model_ad, data_ad))) < 1e-12);
    }
    forward_kinematics(model_ad, data_ad, seeded(q, u));
    Eigen::Matrix<AutoDiff1, 3, Eigen::Dynamic> Jcom_ad(3, n);
    center_of_mass_jacobian(model_ad, data_ad, Jcom_ad);
    CHECK(relative_error(center_of_mass_jdotu(model, data), derivatives(Jcom_ad * u.cast<AutoDiff1>())) < 1e-10);
    CHECK(relative_error(center_of_mass_velocity(model, data), Jcom * u) < 1e-12);
  }
}

TEMPLATE_LIST_TEST_CASE("Jacobians in every scalar agree with double", "[jacobian][scalar]", stance::testing::Scalars) {
  using S = TestType;
  const Model<double> model = stance::testing::random_tree(7, 30);
  const Model<S> model_s = model.cast<S>();
  Data<double> data(model);
  Data<S> data_s(model_s);
  stance::testing::Rng rng(7);
  const Eigen::VectorXd q = rng.vector(model.nv()), u = rng.vector(model.nv());
  forward_kinematics(model, data, q, u);
  forward_kinematics(model_s, data_s, q.cast<S>().eval(), u.cast<S>().eval());
  const int body = model.num_bodies() - 1;
  Eigen::MatrixXd J(3, model.nv());
  MatrixX<S> J_s(3, model.nv());
  point_jacobian(model, data, body, Eigen::Vector3d(0.1, 0.2, 0.3), J);
  point_jacobian(model_s, data_s, body, Vector3<S>(S(0.1), S(0.2), S(0.3)), J_s);
  CHECK(relative_error(J, J_s) < stance::testing::algebra_tolerance<S>());
  CHECK(relative_error(center_of_mass_jdotu(model, data), center_of_mass_jdotu(model_s, data_s)) <
        stance::testing::algebra_tolerance<S>());
}
