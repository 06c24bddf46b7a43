#pragma once
/// OpenSim's Millard2012EquilibriumMuscle (Millard, Uchida, Seth & Delp 2013): its four curves, built
/// as quintic Bézier corners from the curve properties of a model file (smooth_segmented_function.hpp),
/// the adjustments OpenSim makes when it finalizes the properties, and the tendon force it applies,
/// from the states (docs/muscles.md#force-from-the-states):
///
/// - elastic tendon: F_T = F_o f_SE(l_T / l_s), l_T = L − l_M cos φ(l_M), l_M = max(l_min, fiber-length
///   state); only lengths enter;
/// - rigid tendon (ignore_tendon_compliance): l_M from the path, l_M = max(l_min, √(h² + (L − l_s)²))
///   (l_min,pennation when L − l_s < l_min,pennation cos φ_max), v_M = L̇ cos φ (0 when the tendon would be
///   shorter than its slack length by more than SignificantReal, or in float by more than its
///   rounding: a buckled tendon), ṽ = v_M / (l_o v_max),
///   F_T = max(0, F_o (a f_L(l̃) f_V(ṽ) + f_PE(l̃) + β ṽ)) cos φ with a clamped to [a_min, 1], and
///   F_T = 0 when the fiber is clamped (at l_min after the clamp, and not lengthening; a fiber the
///   path would make shorter than l_min leaves the tendon buckled, so its v_M is 0).
///
/// Finalize adjustments: β < 0.001 counts as 0 (undamped). An undamped elastic muscle raises the
/// active force-length minimum to at least 0.1 and each at-v_max slope of the force-velocity curve to
/// at least half its near-v_max slope; a damped or rigid-tendon muscle sets that minimum and both
/// at-v_max slopes to 0 and clamps a_min to [0, 1]. The shortest fiber is
/// l_min = max(SignificantReal, x₀ l_o, l_min,pennation), x₀ = min_norm_active_fiber_length.

#include "stance/common.hpp"
#include "stance/muscle/muscle_properties.hpp"
#include "stance/muscle/pennation.hpp"
#include "stance/muscle/smooth_segmented_function.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace stance::muscle {

/// <ActiveForceLengthCurve>, with OpenSim's defaults (its curviness is fixed at 1).
struct ActiveForceLengthParameters {
  double min_norm_active_fiber_length = 0.4441;  ///< x₀, l_o units
  double transition_norm_fiber_length = 0.73;    ///< x₁: steep to shallow ascending limb
  double max_norm_active_fiber_length = 1.8123;  ///< x₃: end of the descending limb
  double shallow_ascending_slope = 0.8616;
  double minimum_value = 0.1;  ///< y_low (see the finalize adjustments)
};

/// <ForceVelocityCurve>, with OpenSim's defaults. Slopes in F_o per (l_o v_max / s).
struct ForceVelocityParameters {
  double concentric_slope_at_vmax = 0.0;
  double concentric_slope_near_vmax = 0.25;
  double isometric_slope = 5.0;
  double eccentric_slope_at_vmax = 0.0;
  double eccentric_slope_near_vmax = 0.15;
  double max_eccentric_velocity_force_multiplier = 1.4;
  double concentric_curviness = 0.6;
  double eccentric_curviness = 0.9;
};

/// <FiberForceLengthCurve> (passive), with OpenSim's defaults. The optional properties are given all
/// three or none; when none is, k_low = 0.2, k_iso = 2/(e₁ − e₀) and curviness 0.75 are used.
struct FiberForceLengthParameters {
  double strain_at_zero_force = 0.0;      ///< e₀
  double strain_at_one_norm_force = 0.7;  ///< e₁
  std::optional<double> stiffness_at_low_force;
  std::optional<double> stiffness_at_one_norm_force;
  std::optional<double> curviness;
};

/// <TendonForceLengthCurve>, with OpenSim's defaults. The optional properties are given all three or
/// none; when none is, k = 1.375/e, f_toe = 2/3 and curviness 0.5 are used.
struct TendonForceLengthParameters {
  double strain_at_one_norm_force = 0.049;  ///< e
  std::optional<double> stiffness_at_one_norm_force;
  std::optional<double> norm_force_at_toe_end;
  std::optional<double> curviness;
};

/// The properties of a Millard2012EquilibriumMuscle, with OpenSim's defaults, as the file gives them
/// (the finalize adjustments are made by Millard2012Muscle).
struct Millard2012Parameters : MuscleProperties {
  double fiber_damping = 0.1;                                      ///< β, F_o per (l_o v_max / s)
  bool ignore_tendon_compliance = false;                           ///< rigid tendon
  bool ignore_activation_dynamics = false;
  double activation_time_constant = 0.01;    ///< s
  double deactivation_time_constant = 0.04;  ///< s
  double minimum_activation = 0.01;          ///< a_min
  ActiveForceLengthParameters active_force_length;
  ForceVelocityParameters force_velocity;
  FiberForceLengthParameters fiber_force_length;
  TendonForceLengthParameters tendon_force_length;
};

namespace detail {

/// The machine epsilon of a scalar's value type (float for float, double otherwise).
template <class S> constexpr double epsilon_of() {
  if constexpr (std::is_same_v<S, float>) return std::numeric_limits<float>::epsilon();
  return std::numeric_limits<double>::epsilon();
}

inline bool all_or_none(const std::optional<double>& a, const std::optional<double>& b, const std::optional<double>& c) {
  return (a.has_value() == b.has_value()) && (b.has_value() == c.has_value());
}

}  // namespace detail

/// The tendon force-length curve f_SE(l_T / l_s): corners (1, 0, 0) → (x_c, y_c, s_m) → (x_toe, f_toe, k)
/// with x_iso = 1 + e, x_toe = (f_toe − 1)/k + x_iso, x_foot = 1 + (x_toe − 1)/10, y_m = f_toe/2,
/// x_m = (y_m − 1)/k + x_iso, s_m = y_m/(x_m − x_foot), x_c = x_foot + (x_m − x_foot)/2,
/// y_c = s_m (x_c − x_foot). @throws std::invalid_argument for some but not all optional properties.
inline SmoothSegmentedFunction tendon_force_length_curve(const TendonForceLengthParameters& p,
                                                         const std::string& name = "TendonForceLengthCurve") {
  require(detail::all_or_none(p.stiffness_at_one_norm_force, p.norm_force_at_toe_end, p.curviness), name,
          ": stiffness_at_one_norm_force, norm_force_at_toe_end and curviness must be given all three or none");
  const double e = p.strain_at_one_norm_force;
  require(std::isfinite(e) && e > 0.0, name, ": strain_at_one_norm_force must be a positive number, got ", e);
  const double k = p.stiffness_at_one_norm_force.value_or(1.375 / e);
  const double f_toe = p.norm_force_at_toe_end.value_or(2.0 / 3.0);
  const double curviness = p.curviness.value_or(0.5);
  require(std::isfinite(k) && k > 1.0 / e, name, ": stiffness_at_one_norm_force must exceed 1/strain_at_one_norm_force (",
          1.0 / e, "), got ", k);
  require(std::isfinite(f_toe) && f_toe > 0.0 && f_toe < 1.0, name, ": norm_force_at_toe_end must be in (0, 1), got ", f_toe);
  const double x_iso = 1.0 + e;
  const double x_toe = (f_toe - 1.0) / k + x_iso;
  const double x_foot = 1.0 + (x_toe - 1.0) / 10.0;
  const double y_m = f_toe / 2.0;
  const double x_m = (y_m - 1.0) / k + x_iso;
  const double s_m = y_m / (x_m - x_foot);
  const double x_c = x_foot + (x_m - x_foot) / 2.0;
  const double y_c = s_m * (x_c - x_foot);
  return SmoothSegmentedFunction({{1.0, 0.0, 0.0}, {x_c, y_c, s_m}, {x_toe, f_toe, k}}, {curviness, curviness}, name);
}

/// The active force-length curve f_L(l̃) for the minimum value y_low in use: five corners
/// (x₀, y_low, 0) → (x₀₁, y₁/2, s₀₁) → (x₁ₛ, (y₁ + 1)/2, s) → (1, 1, 0) → (x₂₃, 1/2, s₂₃) → (x₃, y_low, 0)
/// with x_s = 0.95, y₁ = 1 − s (x_s − x₁), s₀₁ = 1.25 y₁/(x₁ − x₀), x₀₁ = (x₀ + x₁)/2, x₁ₛ = (x₁ + x_s)/2,
/// x₂₃ = 1.05 + (x₃ − 1.05)/2, s₂₃ = −1/(x₃ − 1.1); curviness 1.
inline SmoothSegmentedFunction active_force_length_curve(const ActiveForceLengthParameters& p, double minimum_value,
                                                         const std::string& name = "ActiveForceLengthCurve") {
  const double x0 = p.min_norm_active_fiber_length, x1 = p.transition_norm_fiber_length;
  const double x3 = p.max_norm_active_fiber_length, s = p.shallow_ascending_slope;
  require(x0 > 0.0 && x0 < x1 && x1 < 0.95 && x3 > 1.1, name,
          ": needs 0 < min_norm_active_fiber_length < transition_norm_fiber_length < 0.95 and "
          "max_norm_active_fiber_length > 1.1, got ",
          x0, ", ", x1, ", ", x3);
  require(s >= 0.0 && s < 1.0 / (0.95 - x1), name, ": shallow_ascending_slope must be in [0, ", 1.0 / (0.95 - x1), "), got ", s);
  require(minimum_value >= 0.0 && minimum_value < 1.0, name, ": minimum_value must be in [0, 1), got ", minimum_value);
  const double xs = 0.95;
  const double y1 = 1.0 - s * (xs - x1);
  const double s01 = 1.25 * y1 / (x1 - x0);
  const double x01 = (x0 + x1) / 2.0, y01 = y1 / 2.0;
  const double x1s = (x1 + xs) / 2.0, y1s = (y1 + 1.0) / 2.0;
  const double x23 = 1.05 + (x3 - 1.05) / 2.0, s23 = -1.0 / (x3 - 1.1);
  return SmoothSegmentedFunction(
      {{x0, minimum_value, 0.0}, {x01, y01, s01}, {x1s, y1s, s}, {1.0, 1.0, 0.0}, {x23, 0.5, s23}, {x3, minimum_value, 0.0}},
      {1.0, 1.0, 1.0, 1.0, 1.0}, name);
}

/// The passive fiber force-length curve f_PE(l̃): corners (1 + e₀, 0, 0) → (x_low, y_low, k_low) →
/// (1 + e₁, 1, k_iso) with δ = min(0.1/k_iso, 0.1 (e₁ − e₀)), x_low = 1 + e₀ + δ, y_low = k_low δ/2.
/// @throws std::invalid_argument for some but not all optional properties.
inline SmoothSegmentedFunction fiber_force_length_curve(const FiberForceLengthParameters& p,
                                                        const std::string& name = "FiberForceLengthCurve") {
  require(detail::all_or_none(p.stiffness_at_low_force, p.stiffness_at_one_norm_force, p.curviness), name,
          ": stiffness_at_low_force, stiffness_at_one_norm_force and curviness must be given all three or none");
  const double e0 = p.strain_at_zero_force, e1 = p.strain_at_one_norm_force;
  require(std::isfinite(e0) && std::isfinite(e1) && e1 > e0, name,
          ": strain_at_one_norm_force must exceed strain_at_zero_force, got ", e1, " and ", e0);
  const double k_iso = p.stiffness_at_one_norm_force.value_or(2.0 / (e1 - e0));
  const double k_low = p.stiffness_at_low_force.value_or(0.2);
  const double curviness = p.curviness.value_or(0.75);
  require(k_iso > 1.0 / (e1 - e0) && k_low > 0.0 && k_low < 1.0 / (e1 - e0), name,
          ": needs 0 < stiffness_at_low_force < 1/(e1 - e0) < stiffness_at_one_norm_force, got ", k_low, " and ", k_iso);
  const double delta = std::min(0.1 / k_iso, 0.1 * (e1 - e0));
  const double x_low = 1.0 + e0 + delta;
  const double y_low = k_low * delta / 2.0;
  return SmoothSegmentedFunction({{1.0 + e0, 0.0, 0.0}, {x_low, y_low, k_low}, {1.0 + e1, 1.0, k_iso}}, {curviness, curviness},
                                 name);
}

/// The force-velocity curve f_V(ṽ) for the at-v_max slopes in use: corners (−1, 0, s_C) →
/// (−0.9, 0.05 (s_nC + s_C), s_nC) → (0, 1, s_iso) → (0.9, fmaxE − 0.05 (s_nE + s_E), s_nE) →
/// (1, fmaxE, s_E), the concentric curviness on the first two, the eccentric on the last two.
inline SmoothSegmentedFunction force_velocity_curve(const ForceVelocityParameters& p, double concentric_slope_at_vmax,
                                                    double eccentric_slope_at_vmax,
                                                    const std::string& name = "ForceVelocityCurve") {
  const double s_c = concentric_slope_at_vmax, s_nc = p.concentric_slope_near_vmax, s_iso = p.isometric_slope;
  const double s_e = eccentric_slope_at_vmax, s_ne = p.eccentric_slope_near_vmax;
  const double fmax_e = p.max_eccentric_velocity_force_multiplier;
  require(fmax_e > 1.0, name, ": max_eccentric_velocity_force_multiplier must exceed 1, got ", fmax_e);
  const double cc = p.concentric_curviness, ce = p.eccentric_curviness;
  return SmoothSegmentedFunction({{-1.0, 0.0, s_c},
                                  {-0.9, 0.05 * (s_nc + s_c), s_nc},
                                  {0.0, 1.0, s_iso},
                                  {0.9, fmax_e - 0.05 * (s_ne + s_e), s_ne},
                                  {1.0, fmax_e, s_e}},
                                 {cc, cc, ce, ce}, name);
}

class Millard2012Muscle {
 public:
  /// @throws std::invalid_argument unless F_o, l_o, l_s are positive, the angles valid and every curve
  ///         well formed (C-shaped corners; optional curve properties all or none); the message names
  ///         the property or the curve.
  explicit Millard2012Muscle(const Millard2012Parameters& parameters = {})
      : parameters_(checked(parameters)),
        pennation_(parameters.optimal_fiber_length, parameters.pennation_angle_at_optimal, parameters.maximum_pennation_angle) {
    const Millard2012Parameters& p = parameters_;
    damping_ = p.fiber_damping < 0.001 ? 0.0 : p.fiber_damping;
    double minimum_value = p.active_force_length.minimum_value;
    double s_c = p.force_velocity.concentric_slope_at_vmax;
    double s_e = p.force_velocity.eccentric_slope_at_vmax;
    minimum_activation_ = p.minimum_activation;
    if (damping_ == 0.0 && !p.ignore_tendon_compliance) {
      minimum_value = std::max(minimum_value, 0.1);
      s_c = std::max(s_c, 0.5 * p.force_velocity.concentric_slope_near_vmax);
      s_e = std::max(s_e, 0.5 * p.force_velocity.eccentric_slope_near_vmax);
    } else {
      minimum_value = 0.0;
      s_c = 0.0;
      s_e = 0.0;
      minimum_activation_ = std::clamp(minimum_activation_, 0.0, 1.0);
    }
    active_ = stance::muscle::active_force_length_curve(p.active_force_length, minimum_value);
    velocity_ = stance::muscle::force_velocity_curve(p.force_velocity, s_c, s_e);
    passive_ = stance::muscle::fiber_force_length_curve(p.fiber_force_length);
    tendon_ = stance::muscle::tendon_force_length_curve(p.tendon_force_length);
    minimum_fiber_length_ =
        std::max({kSignificantReal, p.active_force_length.min_norm_active_fiber_length * p.optimal_fiber_length,
                  pennation_.minimum_fiber_length()});
  }

  const Millard2012Parameters& parameters() const { return parameters_; }
  const FixedWidthPennation& pennation() const { return pennation_; }
  bool rigid_tendon() const { return parameters_.ignore_tendon_compliance; }
  /// β after the finalize adjustment (0 below 0.001).
  double fiber_damping() const { return damping_; }
  /// a_min after the finalize adjustment.
  double minimum_activation() const { return minimum_activation_; }
  /// l_min (m), see the file comment.
  double minimum_fiber_length() const { return minimum_fiber_length_; }
  const SmoothSegmentedFunction& active_force_length_curve() const { return active_; }
  const SmoothSegmentedFunction& fiber_force_length_curve() const { return passive_; }
  const SmoothSegmentedFunction& tendon_force_length_curve() const { return tendon_; }
  const SmoothSegmentedFunction& force_velocity_curve() const { return velocity_; }

  /// F_T (N), elastic tendon: from the path length L (m) and the fiber-length state (m).
  template <class S> S elastic_tendon_force(const S& path_length, const S& fiber_length_state) const {
    const S fiber_length = clamp_fiber_length(fiber_length_state);
    const S l_t = tendon_length(path_length, fiber_length, pennation_.cos_pennation_angle(fiber_length));
    return S(parameters_.max_isometric_force) * tendon_.value(S(l_t / S(parameters_.tendon_slack_length)));
  }

  /// F_T (N), rigid tendon: from the path length L (m), its lengthening speed L̇ (m/s) and the
  /// activation state (clamped to [a_min, 1]).
  template <class S> S rigid_tendon_force(const S& path_length, const S& lengthening_speed, const S& activation) const {
    const Millard2012Parameters& p = parameters_;
    const S fiber_length = clamp_fiber_length(pennation_.rigid_tendon_fiber_length(path_length, p.tendon_slack_length));
    const S cos_phi = pennation_.cos_pennation_angle(fiber_length);
    const S l_t = tendon_length(path_length, fiber_length, cos_phi);
    S fiber_speed = lengthening_speed * cos_phi;
    // Buckled: shorter than l_s by more than OpenSim's SignificantReal, or, in float, than the rounding
    // of L − l_M cos φ (which is l_s exactly whenever the path is long enough).
    const double rounding = 64.0 * detail::epsilon_of<S>() * std::abs(scalar_value(path_length));
    if (scalar_value(l_t) < p.tendon_slack_length - std::max(kSignificantReal, rounding)) fiber_speed = S(0);
    const S norm_speed = fiber_speed / S(p.optimal_fiber_length * p.max_contraction_velocity);
    const double v = scalar_value(norm_speed);
    // The clamped fiber (OpenSim tests the clamped length: at l_min and not lengthening) pulls nothing.
    if (scalar_value(fiber_length) <= minimum_fiber_length_ && v <= 0.0) return S(0);
    const double a_value = scalar_value(activation);
    const S a = a_value < minimum_activation_ ? S(minimum_activation_) : (a_value > 1.0 ? S(1) : activation);
    const S norm_length = fiber_length / S(p.optimal_fiber_length);
    const S fiber_force = S(p.max_isometric_force) * (a * active_.value(norm_length) * velocity_.value(norm_speed) +
                                                      passive_.value(norm_length) + S(damping_) * norm_speed);
    if (!(scalar_value(fiber_force) > 0.0)) return S(0);
    return fiber_force * cos_phi;
  }

 private:
  /// max(l_min, l_M), l_min this model's (see the file comment), not the pennation model's.
  template <class S> S clamp_fiber_length(const S& fiber_length) const {
    return scalar_value(fiber_length) < minimum_fiber_length_ ? S(minimum_fiber_length_) : fiber_length;
  }

  static const Millard2012Parameters& checked(const Millard2012Parameters& p) {
    check_muscle_properties(p);
    require(std::isfinite(p.max_contraction_velocity) && p.max_contraction_velocity > 0.0,
            "max_contraction_velocity must be a positive number, got ", p.max_contraction_velocity);
    require(std::isfinite(p.fiber_damping) && p.fiber_damping >= 0.0, "fiber_damping must be a number >= 0, got ",
            p.fiber_damping);
    return p;
  }

  Millard2012Parameters parameters_;
  FixedWidthPennation pennation_;
  double damping_ = 0.0;
  double minimum_activation_ = 0.0;
  double minimum_fiber_length_ = 0.0;
  SmoothSegmentedFunction active_;
  SmoothSegmentedFunction velocity_;
  SmoothSegmentedFunction passive_;
  SmoothSegmentedFunction tendon_;
};

}  // namespace stance::muscle
