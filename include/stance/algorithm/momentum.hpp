#pragma once
/// Linear momentum and angular momentum about a point, for the whole body or any group of bodies (the
/// papers compare arms and legs about the vertical axis through the mass centre: Hamner et al. 2010,
/// Hamner and Delp 2013 Fig. 6). Call forward_kinematics(model, data, q, u) first.

#include "stance/algorithm/center_of_mass.hpp"

#include <vector>

namespace stance {

template <class S> struct Momentum {
  Vector3<S> linear = Vector3<S>::Zero();   ///< L = Σ m v_cm (kg·m/s), ground axes
  Vector3<S> angular = Vector3<S>::Zero();  ///< H_Q = Σ (I_cm ω + m (p_cm − p_Q) × v_cm) (kg·m²/s)
};

namespace detail {
template <class S> void add_body_momentum(const Model<S>& model, const Data<S>& data, int i, const Vector3<S>& p_GoQ_G,
                                          Momentum<S>& out) {
  const Body<S>& b = model.body(i);
  const Matrix3<S>& R = data.X_GB[i].R;
  const Vector3<S> w_G = R * data.v[i].template head<3>();
  const Vector3<S> v_cm = point_velocity(model, data, i, b.p_BoBcm_B);
  const Vector3<S> p_cm = data.X_GB[i].apply(b.p_BoBcm_B);
  out.linear += b.mass * v_cm;
  out.angular += R * (b.I_Bcm_B * (R.transpose() * w_G)) + b.mass * cross((p_cm - p_GoQ_G), v_cm);
}
}  // namespace detail

/// Momentum of the bodies listed in `bodies` (indices), angular part about the ground point Q.
/// @throws std::invalid_argument for an index that is not a body.
template <class S, class P>
Momentum<S> momentum(const Model<S>& model, const Data<S>& data, const std::vector<int>& bodies, const Eigen::MatrixBase<P>& p_GoQ_G) {
  Momentum<S> out;
  const Vector3<S> p_Q = p_GoQ_G;
  for (int i : bodies) {
    model.check_body(i, "momentum");
    detail::add_body_momentum(model, data, i, p_Q, out);
  }
  return out;
}

/// Momentum of the whole body, angular part about the whole-body mass centre (centroidal momentum).
template <class S> Momentum<S> centroidal_momentum(const Model<S>& model, const Data<S>& data) {
  Momentum<S> out;
  const Vector3<S> p_GoCm_G = center_of_mass(model, data);
  for (int i = 1; i < model.num_bodies(); ++i) detail::add_body_momentum(model, data, i, p_GoCm_G, out);
  return out;
}

}  // namespace stance
