#pragma once
/// OpenSim's Thelen2003Muscle (the class of OpenSim 3.0 and later, which every file version reads a
/// <Thelen2003Muscle> as; Thelen 2003, Millard et al. 2013): the tendon force it applies, from the
/// path length and the fiber-length state (docs/muscles.md#force-from-the-states):
///
///   F_T = F_o f_SE(ε),  ε = (L − l_M cos φ(l_M)) / l_s − 1,  l_M = max(l_min, fiber-length state),
///
/// with Thelen's exponential-then-linear tendon curve f_SE. Activation, the fiber curves and the
/// speeds do not enter: F_T equals the fiber's force along the tendon only when the fiber is at
/// equilibrium, which the states of a CMC run are to the integrator's tolerance, not exactly.

#include "stance/common.hpp"
#include "stance/muscle/muscle_properties.hpp"
#include "stance/muscle/pennation.hpp"

#include <cmath>

namespace stance::muscle {

/// The properties of a Thelen2003Muscle, with OpenSim's defaults. Only F_o, l_o, l_s, φ_o, φ_max and
/// e₀ᵀ enter the tendon force; the rest are kept so that a model read from a file is complete.
struct Thelen2003Parameters : MuscleProperties {
  double fmax_tendon_strain = 0.04;                                ///< e₀ᵀ: tendon strain at F_o
  double fmax_muscle_strain = 0.6;                                 ///< e₀ᴹ: passive fiber strain at F_o
  double kshape_active = 0.45;                                     ///< γ of the active force-length Gaussian
  double kshape_passive = 5.0;                                     ///< k_PE of the passive force-length exponential
  double af = 0.25;                                                ///< force-velocity shape factor
  double flen = 1.4;                                               ///< maximum eccentric force, F_o units
  double fv_linear_extrap_threshold = 0.95;
  double activation_time_constant = 0.015;    ///< s
  double deactivation_time_constant = 0.050;  ///< s
  double minimum_activation = 0.01;
};

/// Thelen's tendon force-length curve f_SE(ε) for the strain e₀ at F_o: zero for ε ≤ 0, then
/// F_toe (e^{3ε/ε_toe} − 1)/(e³ − 1) up to ε_toe = 99 e₀ e³/(166 e³ − 67), then linear,
/// k_lin (ε − ε_toe) + F_toe with F_toe = 0.33 and k_lin = 0.67/(e₀ − ε_toe), so that f_SE(e₀) = 1.
class ThelenTendonCurve {
 public:
  explicit ThelenTendonCurve(double fmax_tendon_strain = 0.04) : e0_(fmax_tendon_strain) {
    require(std::isfinite(fmax_tendon_strain) && fmax_tendon_strain > 0.0, "FmaxTendonStrain must be a positive number, got ",
            fmax_tendon_strain);
    const double e3 = std::exp(3.0);
    strain_toe_ = 99.0 * e0_ * e3 / (166.0 * e3 - 67.0);
    k_lin_ = 0.67 / (e0_ - strain_toe_);
  }

  double strain_at_one_norm_force() const { return e0_; }
  double strain_toe() const { return strain_toe_; }
  double linear_stiffness() const { return k_lin_; }

  template <class S> S operator()(const S& strain) const {
    using std::exp;
    const double e = scalar_value(strain);
    if (e > strain_toe_) return S(k_lin_) * (strain - S(strain_toe_)) + S(kToeForce);
    if (e > 0.0) return S(kToeForce / (std::exp(3.0) - 1.0)) * (exp(S(3.0 / strain_toe_) * strain) - S(1));
    return S(0);
  }

 private:
  static constexpr double kToeForce = 0.33;
  double e0_;
  double strain_toe_ = 0.0;
  double k_lin_ = 0.0;
};

class Thelen2003Muscle {
 public:
  /// @throws std::invalid_argument unless F_o, l_o and l_s are positive and the pennation angles and
  ///         e₀ᵀ valid (the message names the property).
  explicit Thelen2003Muscle(const Thelen2003Parameters& parameters = {})
      : parameters_(parameters),
        pennation_(checked(parameters).optimal_fiber_length, parameters.pennation_angle_at_optimal,
                   parameters.maximum_pennation_angle),
        tendon_(parameters.fmax_tendon_strain) {}

  const Thelen2003Parameters& parameters() const { return parameters_; }
  const FixedWidthPennation& pennation() const { return pennation_; }
  const ThelenTendonCurve& tendon_curve() const { return tendon_; }

  /// F_T (N) for the path length L (m) and the fiber-length state (m); see the file comment.
  template <class S> S tendon_force(const S& path_length, const S& fiber_length_state) const {
    const S fiber_length = pennation_.clamp_fiber_length(fiber_length_state);
    const S cos_phi = pennation_.cos_pennation_angle(fiber_length);
    const S strain = tendon_length(path_length, fiber_length, cos_phi) / S(parameters_.tendon_slack_length) - S(1);
    return S(parameters_.max_isometric_force) * tendon_(strain);
  }

 private:
  static const Thelen2003Parameters& checked(const Thelen2003Parameters& p) {
    check_muscle_properties(p);
    return p;
  }

  Thelen2003Parameters parameters_;
  FixedWidthPennation pennation_;
  ThelenTendonCurve tendon_;
};

}  // namespace stance::muscle
