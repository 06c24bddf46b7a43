#pragma once
/// One type for every muscle force model stance evaluates, and one entry point for the tendon force
/// a muscle applies along its path, from the path length, its lengthening speed and the muscle's
/// states (docs/muscles.md#force-from-the-states). Which states a model reads:
///
/// | model | activation | fiber length | L̇ |
/// |---|---|---|---|
/// | Thelen2003Muscle | no | yes | no |
/// | Millard2012EquilibriumMuscle, elastic tendon | no | yes | no |
/// | Millard2012EquilibriumMuscle, rigid tendon | yes | no (from L) | yes |
///
/// A Millard muscle with ignore_activation_dynamics has no activation state: OpenSim uses its control
/// (excitation) instead, which is then what `activation` must hold.
///
/// Parameters are plain doubles, fixed when the model is built; evaluation is generic in the scalar
/// (double, float, autodiff) and allocates nothing.

#include "stance/common.hpp"
#include "stance/muscle/millard2012.hpp"
#include "stance/muscle/thelen2003.hpp"

#include <variant>

namespace stance::muscle {

using MuscleModel = std::variant<Thelen2003Muscle, Millard2012Muscle>;

/// Whether the model reads the activation state (only a rigid-tendon Millard muscle does).
inline bool needs_activation(const MuscleModel& model) {
  const auto* millard = std::get_if<Millard2012Muscle>(&model);
  return millard != nullptr && millard->rigid_tendon();
}

/// Whether the model reads the fiber-length state (every model but a rigid-tendon Millard muscle).
inline bool needs_fiber_length(const MuscleModel& model) { return !needs_activation(model); }

/// The OpenSim class name of the model ("Thelen2003Muscle", "Millard2012EquilibriumMuscle").
inline const char* class_name(const MuscleModel& model) {
  return std::holds_alternative<Thelen2003Muscle>(model) ? "Thelen2003Muscle" : "Millard2012EquilibriumMuscle";
}

/// The tendon force F_T (N, a tension along the path) for the path length L (m), its lengthening
/// speed L̇ (m/s), the activation state and the fiber-length state (m). Inputs a model does not read
/// (see the table above) are ignored and may hold anything.
/// @throws std::invalid_argument when an input the model reads is not finite, or the fiber length is
///         not positive.
template <class S> S tendon_force(const MuscleModel& model, const S& path_length, const S& lengthening_speed, const S& activation,
                                  const S& fiber_length) {
  require(is_finite(path_length), "tendon_force: the path length is not finite (", scalar_value(path_length), ")");
  if (const auto* thelen = std::get_if<Thelen2003Muscle>(&model)) {
    require(is_finite(fiber_length) && scalar_value(fiber_length) > 0.0,
            "tendon_force: the fiber length must be a positive number, got ", scalar_value(fiber_length));
    return thelen->tendon_force(path_length, fiber_length);
  }
  const Millard2012Muscle& millard = std::get<Millard2012Muscle>(model);
  if (millard.rigid_tendon()) {
    require(is_finite(lengthening_speed), "tendon_force: the lengthening speed is not finite (", scalar_value(lengthening_speed),
            ")");
    require(is_finite(activation), "tendon_force: the activation is not finite (", scalar_value(activation), ")");
    return millard.rigid_tendon_force(path_length, lengthening_speed, activation);
  }
  require(is_finite(fiber_length) && scalar_value(fiber_length) > 0.0,
          "tendon_force: the fiber length must be a positive number, got ", scalar_value(fiber_length));
  return millard.elastic_tendon_force(path_length, fiber_length);
}

}  // namespace stance::muscle
