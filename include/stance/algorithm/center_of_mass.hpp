#pragma once
/// Whole-body mass centre: position, velocity, Jacobian and J̇u (docs/design.md#algorithms), in ground.
/// Call forward_kinematics(model, data, q, u) first.

#include "stance/algorithm/jacobian.hpp"

namespace stance {

/// p_GoCm_G (m).
template <class S> Vector3<S> center_of_mass(const Model<S>& model, const Data<S>& data) {
  Vector3<S> sum = Vector3<S>::Zero();
  for (int i = 1; i < model.num_bodies(); ++i) sum += model.body(i).mass * data.X_GB[i].apply(model.body(i).p_BoBcm_B);
  return sum / model.total_mass();
}

/// v_GCm_G (m/s).
template <class S> Vector3<S> center_of_mass_velocity(const Model<S>& model, const Data<S>& data) {
  Vector3<S> sum = Vector3<S>::Zero();
  for (int i = 1; i < model.num_bodies(); ++i) sum += model.body(i).mass * point_velocity(model, data, i, model.body(i).p_BoBcm_B);
  return sum / model.total_mass();
}

/// J_Cm (3 × nv). Column of joint k: (m_sub v_k + ω_k × Σ_sub m p_cm) / m, with (ω_k, v_k) its S
/// column in ground and the sums over the subtree below joint k: O(n) instead of one point Jacobian
/// per body.
template <class S, class D>
void center_of_mass_jacobian(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<D>& J_out) {
  D& J = detail::writable(J_out);
  require(J.rows() == 3 && J.cols() == model.nv(), "center_of_mass_jacobian: J is ", J.rows(), " x ", J.cols(),
          ", expected 3 x ", model.nv());
  for (int i = 0; i < model.num_bodies(); ++i) {
    data.subtree_mass[i] = model.body(i).mass;
    data.subtree_first_moment_G[i] = model.body(i).mass * data.X_GB[i].apply(model.body(i).p_BoBcm_B);
  }
  for (int i = model.num_bodies() - 1; i > 0; --i) {
    const int parent = model.body(i).parent;
    data.subtree_mass[parent] += data.subtree_mass[i];
    data.subtree_first_moment_G[parent] += data.subtree_first_moment_G[i];
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    for (int k = 0; k < joint.dof(); ++k) {
      const Motion<S> s_G = data.X_GB[i].act_motion(data.S_J[i].col(k));
      J.template block<3, 1>(0, joint.q_index() + k) = (data.subtree_mass[i] * s_G.template tail<3>() +
                                    cross(s_G.template head<3>(), data.subtree_first_moment_G[i])) /
                                   model.total_mass();
    }
  }
}

/// Jdotu_Cm (m/s²): the mass centre's acceleration when q̈ = 0.
template <class S> Vector3<S> center_of_mass_jdotu(const Model<S>& model, const Data<S>& data) {
  Vector3<S> sum = Vector3<S>::Zero();
  for (int i = 1; i < model.num_bodies(); ++i) sum += model.body(i).mass * point_jdotu(model, data, i, model.body(i).p_BoBcm_B);
  return sum / model.total_mass();
}

}  // namespace stance
