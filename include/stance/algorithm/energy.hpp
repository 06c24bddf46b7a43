#pragma once
/// Kinetic and gravitational potential energy. Call forward_kinematics(model, data, q, u) first.

#include "stance/algorithm/center_of_mass.hpp"

namespace stance {

/// T = ½ Σ v_iᵀ I_i v_i (J).
template <class S> S kinetic_energy(const Model<S>& model, const Data<S>& data) {
  S sum(0);
  for (int i = 1; i < model.num_bodies(); ++i) sum += data.v[i].dot(model.body(i).inertia * data.v[i]);
  return sum / S(2);
}

/// U = −m g · p_GoCm_G (J), zero with the mass centre at the ground origin.
template <class S> S potential_energy(const Model<S>& model, const Data<S>& data) {
  return -model.total_mass() * model.gravity().dot(center_of_mass(model, data));
}

}  // namespace stance
