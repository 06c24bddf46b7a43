// Spatial algebra against its matrix definitions (RBDA §2).

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <catch2/catch.hpp>

#include <limits>

using namespace stance;
using stance::testing::relative_error;

namespace {
Eigen::Matrix<double, 6, 6> motion_cross_matrix(const Eigen::Matrix<double, 6, 1>& v) {
  Eigen::Matrix<double, 6, 6> X = Eigen::Matrix<double, 6, 6>::Zero();
  X.topLeftCorner<3, 3>() = skew(v.head<3>());
  X.bottomRightCorner<3, 3>() = skew(v.head<3>());
  X.bottomLeftCorner<3, 3>() = skew(v.tail<3>());
  return X;
}
}  // namespace

TEST_CASE("transforms: composition, inverse and the action on motions and forces", "[spatial]") {
  stance::testing::Rng rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Transform<double> X_AB = rng.transform(), X_BC = rng.transform();
    const Eigen::Vector3d p = rng.vector();
    CHECK(relative_error((X_AB * X_BC).apply(p), X_AB.apply(X_BC.apply(p))) < 1e-15);
    CHECK(relative_error((X_AB * X_AB.inverse()).R, Eigen::Matrix3d::Identity()) < 1e-15);
    CHECK(relative_error(X_AB.inverse().apply(X_AB.apply(p)), p) < 1e-14);

    const Eigen::Matrix<double, 6, 1> m = rng.vector(6), f = rng.vector(6);
    const Eigen::Matrix<double, 6, 6> X_BA = X_AB.inverse_motion_matrix();
    CHECK(relative_error(X_BA * m, X_AB.inverse_act_motion(m)) < 1e-14);
    CHECK(relative_error(X_AB.act_motion(X_AB.inverse_act_motion(m)), m) < 1e-14);
    // Forces transform by the inverse transpose: ᴬX_B* = (ᴮX_A)ᵀ.
    CHECK(relative_error(X_BA.transpose() * f, X_AB.act_force(f)) < 1e-14);
    CHECK(relative_error(X_AB.inverse_act_force(X_AB.act_force(f)), f) < 1e-14);
    // Power is frame-invariant.
    CHECK(X_AB.act_motion(m).dot(X_AB.act_force(f)) == Approx(m.dot(f)).epsilon(1e-13));
  }
}

TEST_CASE("cross products match their 6x6 matrices; the force product is minus the motion product's transpose", "[spatial]") {
  stance::testing::Rng rng(2);
  const Eigen::Matrix<double, 6, 1> v = rng.vector(6), m = rng.vector(6);
  CHECK(relative_error(cross_motion(v, m), motion_cross_matrix(v) * m) < 1e-15);
  CHECK(relative_error(cross_force(v, m), -motion_cross_matrix(v).transpose() * m) < 1e-15);
}

TEST_CASE("spatial inertia: matrix form, momentum and change of frame", "[spatial]") {
  stance::testing::Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const MassProperties<double> mp = stance::testing::random_mass(rng);
    const Inertia<double> I = Inertia<double>::from_mass_centre(mp.mass, mp.p_BoBcm_B, mp.I_Bcm_B);
    const Eigen::Matrix<double, 6, 1> v = rng.vector(6);
    CHECK(relative_error(I * v, I.matrix() * v) < 1e-14);
    // Kinetic energy ½vᵀIv equals ½m|v_cm|² + ½ωᵀI_cm ω.
    const Eigen::Vector3d w = v.head<3>(), v_cm = v.tail<3>() + w.cross(mp.p_BoBcm_B);
    CHECK(0.5 * v.dot(I * v) == Approx(0.5 * mp.mass * v_cm.squaredNorm() + 0.5 * w.dot(mp.I_Bcm_B * w)).epsilon(1e-13));
    // In parent axes: I_A = (ᴮX_A)ᵀ I_B ᴮX_A.
    const Transform<double> X_AB = rng.transform();
    const Eigen::Matrix<double, 6, 6> X = X_AB.inverse_motion_matrix();
    CHECK(relative_error(I.expressed_in_parent(X_AB).matrix(), X.transpose() * I.matrix() * X) < 1e-13);
    // Formed as one triangle and mirrored: symmetric to the bit, as composite inertias must stay.
    const Eigen::Matrix3d I_A = I.expressed_in_parent(X_AB).I_o;
    CHECK(I_A == I_A.transpose());
    // Any symmetric 6×6 (an articulated inertia is not a rigid-body inertia) transforms the same way.
    Eigen::Matrix<double, 6, 6> Ia = Eigen::Matrix<double, 6, 6>::Random();
    Ia = (Ia * Ia.transpose()).eval();
    CHECK(relative_error(X_AB.inertia_to_parent(Ia), X.transpose() * Ia * X) < 1e-13);
  }
}

TEMPLATE_TEST_CASE("all_finite finds a NaN or an infinity anywhere, in any layout", "[common]", float, double) {
  using S = TestType;
  using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const S bad[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()};
  // Sizes around the 8 lanes of detail::finite_values and its remainder, whole matrices, blocks of
  // a larger matrix (columns not adjacent), a Ref, rows (strided) and expressions.
  for (int rows : {1, 3, 7, 8, 9, 17, 37}) {
    const int cols = 5;
    Matrix X = Matrix::Constant(rows, cols, S(1.5));
    X(0, 0) = std::numeric_limits<S>::max();  // finite extremes stay finite
    X(rows - 1, cols - 1) = -std::numeric_limits<S>::denorm_min();
    CHECK(stance::all_finite(X));
    CHECK(stance::all_finite(X.block(0, 1, rows, 3)));
    CHECK(stance::all_finite(Eigen::Ref<const Matrix>(X)));
    CHECK(stance::all_finite(X * S(0.5)));
    for (const S b : bad)
      for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) {
          Matrix Y = X;
          Y(i, j) = b;
          CAPTURE(rows, i, j);
          CHECK_FALSE(stance::all_finite(Y));
          CHECK_FALSE(stance::all_finite(Y.col(j)));
          CHECK_FALSE(stance::all_finite(Y.row(i)));
          CHECK(stance::all_finite(Y.col((j + 1) % cols)));  // another column
          CHECK(stance::all_finite(Y.middleCols(0, j)));  // the columns before j
          if (i > 0) CHECK(stance::all_finite(Y.block(0, j, i, cols - j)));  // the rows above i
          CHECK_FALSE(stance::all_finite(Y.block(i, 0, rows - i, j + 1)));
          CHECK_FALSE(stance::all_finite(Eigen::Ref<const Matrix>(Y.block(0, 0, rows, j + 1))));
          CHECK_FALSE(stance::all_finite(Y * S(0.5)));
        }
  }
}
