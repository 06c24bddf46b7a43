// Muscle paths (muscle/path_kinematics.hpp): closed forms, g = −∂L/∂q by autodiff on every bundled
// model, the moment-arm identity L̇ = −g·u, and OpenSim's moment arms (docs/muscles.md).

#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/muscle/path_kinematics.hpp>

#include <catch2/catch.hpp>

#include <cmath>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// Ground and one body on a pin about z through the ground origin.
template <class S> Model<S> pin_model() {
  ModelBuilder<S> builder("pin");
  builder.add_body("arm", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>::from_moments(S(1), Vector3<S>::Zero(), S(0.1), S(0.1), S(0.1)));
  return builder.build();
}

muscle::PathPoint fixed_point(const std::string& name, int body, const Eigen::Vector3d& p) {
  muscle::PathPoint pp;
  pp.name = name;
  pp.body = body;
  pp.p_BoP_B = p;
  return pp;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("A two-point path over a pin: L and the moment arm in closed form", "[muscle][path]",
                        stance::testing::Scalars) {
  using S = TestType;
  const Model<S> model = pin_model<S>();
  Data<S> data(model);
  // A on ground at (0, h, z1), B on the arm at (b, 0, z2): L² = b² + h² − 2bh sin θ + (z1 − z2)²,
  // so −∂L/∂θ = bh cos θ / L, the perpendicular distance of the pin axis from the line (signed).
  const double h = 0.3, b = 0.4, z1 = 0.05, z2 = -0.02;
  muscle::GeometryPath path;
  path.points = {fixed_point("A", 0, Eigen::Vector3d(0, h, z1)), fixed_point("B", 1, Eigen::Vector3d(b, 0, z2))};
  muscle::PathWorkspace<S> ws(model, path);
  for (const double theta : {-1.2, -0.3, 0.0, 0.7, 1.5}) {
    VectorX<S> q(1), u(1), tau = VectorX<S>::Zero(1);
    q(0) = S(theta);
    u(0) = S(0.9);
    forward_kinematics(model, data, q, u);
    const S L = muscle::compute_path(model, data, path, q, ws);
    const double L_exact = std::sqrt(b * b + h * h - 2 * b * h * std::sin(theta) + (z1 - z2) * (z1 - z2));
    const double r_exact = b * h * std::cos(theta) / L_exact;
    muscle::add_generalized_force(model, data, ws, S(1), tau);
    INFO("theta " << theta);
    // Tolerance: a handful of operations on O(1) numbers, algebra_tolerance of the scalar.
    CHECK(std::abs(scalar_value(L) - L_exact) < stance::testing::algebra_tolerance<S>());
    CHECK(std::abs(scalar_value(tau(0)) - r_exact) < stance::testing::algebra_tolerance<S>());
    // L̇ = ∂L/∂θ θ̇ = −r θ̇.
    CHECK(std::abs(scalar_value(muscle::lengthening_speed(model, data, ws, u)) + r_exact * 0.9) <
          stance::testing::algebra_tolerance<S>());
  }
}
