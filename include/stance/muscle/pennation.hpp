#pragma once
/// The constant-height (fixed-width) parallelogram pennation model that OpenSim's Thelen 2003 and
/// Millard 2012 muscles share (docs/muscles.md#force-from-the-states): the fiber keeps the height
/// h = l_o sin φ_o as it changes length, so sin φ = h / l_M, and the pennation angle is capped at
/// φ_max. Lengths in m, angles in rad.

#include "stance/common.hpp"

#include <cmath>
#include <limits>

namespace stance::muscle {

/// SimTK's SignificantReal, ε^(7/8) ≈ 1.9e-14: OpenSim's threshold for "not zero" in the muscle models.
inline const double kSignificantReal = std::pow(std::numeric_limits<double>::epsilon(), 0.875);

/// OpenSim's default maximum pennation angle, acos(0.1) ≈ 84.26°.
inline const double kDefaultMaximumPennationAngle = std::acos(0.1);

class FixedWidthPennation {
 public:
  FixedWidthPennation() : FixedWidthPennation(0.1, 0.0, kDefaultMaximumPennationAngle) {}

  /// @throws std::invalid_argument unless l_o > 0, 0 ≤ φ_o < π/2 and 0 ≤ φ_max ≤ π/2 (all finite).
  FixedWidthPennation(double optimal_fiber_length, double pennation_angle_at_optimal, double maximum_pennation_angle)
      : optimal_fiber_length_(optimal_fiber_length),
        pennation_angle_at_optimal_(pennation_angle_at_optimal),
        maximum_pennation_angle_(maximum_pennation_angle) {
    const double half_pi = std::acos(-1.0) / 2;
    require(std::isfinite(optimal_fiber_length) && optimal_fiber_length > 0.0,
            "optimal_fiber_length must be a positive number, got ", optimal_fiber_length);
    require(
        std::isfinite(pennation_angle_at_optimal) && pennation_angle_at_optimal >= 0.0 && pennation_angle_at_optimal < half_pi,
        "pennation_angle_at_optimal must be in [0, pi/2) rad, got ", pennation_angle_at_optimal);
    require(std::isfinite(maximum_pennation_angle) && maximum_pennation_angle >= 0.0 && maximum_pennation_angle <= half_pi,
            "maximum_pennation_angle must be in [0, pi/2] rad, got ", maximum_pennation_angle);
    height_ = optimal_fiber_length * std::sin(pennation_angle_at_optimal);
    sin_max_ = std::sin(maximum_pennation_angle);
    cos_max_ = std::cos(maximum_pennation_angle);
    minimum_fiber_length_ = maximum_pennation_angle > kSignificantReal ? height_ / sin_max_ : 0.01 * optimal_fiber_length;
  }

  double optimal_fiber_length() const { return optimal_fiber_length_; }
  double pennation_angle_at_optimal() const { return pennation_angle_at_optimal_; }
  double maximum_pennation_angle() const { return maximum_pennation_angle_; }
  /// h = l_o sin φ_o (m).
  double height() const { return height_; }
  /// The shortest fiber the model allows, h / sin φ_max (0.01 l_o when φ_max is zero), m.
  double minimum_fiber_length() const { return minimum_fiber_length_; }

  /// max(l_min, l_M).
  template <class S> S clamp_fiber_length(const S& fiber_length) const {
    return scalar_value(fiber_length) < minimum_fiber_length_ ? S(minimum_fiber_length_) : fiber_length;
  }

  /// φ(l_M): 0 for φ_o ≤ ε; asin(h / l_M) while that is below φ_max and l_M > l_min; φ_max otherwise.
  template <class S> S pennation_angle(const S& fiber_length) const {
    using std::asin;
    if (pennation_angle_at_optimal_ <= std::numeric_limits<double>::epsilon()) return S(0);
    if (scalar_value(fiber_length) > minimum_fiber_length_) {
      const S sin_phi = S(height_) / fiber_length;
      if (scalar_value(sin_phi) < sin_max_) return asin(sin_phi);
    }
    return S(maximum_pennation_angle_);
  }

  /// cos φ(l_M), the same branches as `pennation_angle`, with cos asin(s) = √(1 − s²) (equal to
  /// rounding, and without the two transcendental calls).
  template <class S> S cos_pennation_angle(const S& fiber_length) const {
    using std::sqrt;
    if (pennation_angle_at_optimal_ <= std::numeric_limits<double>::epsilon()) return S(1);
    if (scalar_value(fiber_length) > minimum_fiber_length_) {
      const S sin_phi = S(height_) / fiber_length;
      if (scalar_value(sin_phi) < sin_max_) return sqrt(S(1) - sin_phi * sin_phi);
    }
    return S(cos_max_);
  }

  /// The fiber length of a rigid tendon of slack length l_s on a path of length L:
  /// √(h² + (L − l_s)²) when L − l_s ≥ l_min cos φ_max, else l_min.
  template <class S> S rigid_tendon_fiber_length(const S& path_length, double tendon_slack_length) const {
    using std::sqrt;
    const S along = path_length - S(tendon_slack_length);
    if (scalar_value(along) >= minimum_fiber_length_ * cos_max_) return sqrt(S(height_ * height_) + along * along);
    return S(minimum_fiber_length_);
  }

 private:
  double optimal_fiber_length_;
  double pennation_angle_at_optimal_;
  double maximum_pennation_angle_;
  double height_ = 0.0;
  double sin_max_ = 1.0;
  double cos_max_ = 0.0;
  double minimum_fiber_length_ = 0.0;
};

/// l_T = L − l_M cos φ (m), from cos φ.
template <class S> S tendon_length(const S& path_length, const S& fiber_length, const S& cos_pennation_angle) {
  return path_length - fiber_length * cos_pennation_angle;
}

}  // namespace stance::muscle
