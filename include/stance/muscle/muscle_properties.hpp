#pragma once
/// The properties every OpenSim muscle model stance reads shares (OpenSim's Muscle base class), with
/// OpenSim's defaults: Thelen2003Parameters and Millard2012Parameters derive from them
/// (docs/muscles.md#force-from-the-states).

#include "stance/common.hpp"
#include "stance/muscle/pennation.hpp"

#include <cmath>

namespace stance::muscle {

struct MuscleProperties {
  double max_isometric_force = 1000.0;                             ///< F_o, N
  double optimal_fiber_length = 0.1;                               ///< l_o, m
  double tendon_slack_length = 0.2;                                ///< l_s, m
  double pennation_angle_at_optimal = 0.0;                         ///< φ_o, rad
  double maximum_pennation_angle = kDefaultMaximumPennationAngle;  ///< φ_max, rad
  double max_contraction_velocity = 10.0;                          ///< v_max, l_o/s
};

/// @throws std::invalid_argument unless F_o and l_s are positive numbers (the message names the
///         property; l_o and the angles are checked by FixedWidthPennation).
inline void check_muscle_properties(const MuscleProperties& p) {
  require(std::isfinite(p.max_isometric_force) && p.max_isometric_force > 0.0,
          "max_isometric_force must be a positive number, got ", p.max_isometric_force);
  require(std::isfinite(p.tendon_slack_length) && p.tendon_slack_length > 0.0,
          "tendon_slack_length must be a positive number, got ", p.tendon_slack_length);
}

}  // namespace stance::muscle
