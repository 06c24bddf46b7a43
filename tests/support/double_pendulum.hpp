#pragma once
// OpenSim's double pendulum (PROVENANCE of data/running_hamner2010_subject02_iaa): two 1 kg point
// masses at the ends of two 0.5 m links, pin joints about Z, hanging along −Y at q = 0; and its
// Lagrange equations in closed form, the independent reference of the engine's pendulum tests.

#include <stance/model/model.hpp>

#include <Eigen/Core>

#include <cmath>
#include <optional>

namespace stance::testing {

/// With `locked_q2`, q2 is locked (Coordinate::locked) at that default value.
inline Model<double> double_pendulum(std::optional<double> locked_q2 = std::nullopt) {
  ModelBuilder<double> builder("double_pendulum");
  const MassProperties<double> point(1.0, Eigen::Vector3d(0, -0.5, 0), Eigen::Matrix3d::Zero());
  builder.add_body("link1", "ground", Joint<double>::pin("pin1", "q1"), point);
  builder.add_body("link2", "link1", Joint<double>::pin("pin2", "q2"), point,
                   Transform<double>(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.5, 0)));
  if (locked_q2) {
    builder.coordinate("q2").locked = true;
    builder.coordinate("q2").default_value = *locked_q2;
  }
  return builder.build();
}

/// M q̈ = τ + V + G of the pendulum, from its Lagrangian (l = 0.5 m, m = 1 kg, g = 9.80665 m/s²).
struct PendulumTerms {
  Eigen::Matrix2d M;
  Eigen::Vector2d V, G;
  PendulumTerms(const Eigen::Vector2d& q, const Eigen::Vector2d& u) {
    constexpr double l = 0.5, g = 9.80665;
    const double c = std::cos(q(1)), s = std::sin(q(1));
    M << (3 + 2 * c) * l * l, (1 + c) * l * l, (1 + c) * l * l, l * l;
    V << l * l * s * (2 * u(0) * u(1) + u(1) * u(1)), -l * l * s * u(0) * u(0);
    G << -g * l * (2 * std::sin(q(0)) + std::sin(q(0) + q(1))), -g * l * std::sin(q(0) + q(1));
  }
};

}  // namespace stance::testing
