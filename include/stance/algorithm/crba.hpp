#pragma once
/// Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

#include "stance/algorithm/kinematics.hpp"

namespace stance {

namespace detail {

/// Body i's joint motion subspace and body inertia in ground axes about the ground origin, the one
/// frame that the mass-matrix sweep works in (data.S_G[i], data.Ic[i] before summing the subtree).
template <class S> void crba_ground_terms(const Model<S>& model, Data<S>& data, int i) {
  const int n = model.joints()[static_cast<std::size_t>(i)].dof();
  for (int k = 0; k < n; ++k) data.S_G[i].col(k) = data.X_GB[i].act_motion(data.S_J[i].col(k));
  data.Ic[i] = model.body(i).inertia.expressed_in_parent(data.X_GB[i]);
}

/// Body i's blocks of M from its composite inertia data.Ic[i] (complete: its subtree already summed):
/// M(j, i) = S_jᵀ Ic_i S_i for joint i and every ancestor joint j (RBDA Table 6.2). With S and Ic in
/// ground axes (crba_ground_terms), F = Ic_i S_i is the same force for every ancestor, so the walk up
/// the chain is dot products only, where body axes would move F across every joint on the way (a
/// force transform per column per ancestor). Both triangles are written.
template <class S> void crba_body_blocks(const Model<S>& model, Data<S>& data, int i) {
  const Joint<S>& joint_i = model.joints()[static_cast<std::size_t>(i)];
  const int ni = joint_i.dof();
  const int qi = joint_i.q_index();
  if (ni == 0) return;
  // The products are written as fixed-size 6-vector dot products: the joint sizes are only known at
  // run time, and Eigen's dynamic-size kernels cost more in dispatch than these few flops.
  Matrix6<S> F;
  for (int k = 0; k < ni; ++k) F.col(k) = data.Ic[i] * data.S_G[i].col(k);
  // Upper triangle mirrored, so that M is symmetric to the last bit.
  for (int r = 0; r < ni; ++r)
    for (int c = r; c < ni; ++c) data.M(qi + r, qi + c) = data.M(qi + c, qi + r) = data.S_G[i].col(r).dot(F.col(c));
  for (int j = model.body(i).parent; j > 0; j = model.body(j).parent) {
    const Joint<S>& joint_j = model.joints()[static_cast<std::size_t>(j)];
    const int nj = joint_j.dof();
    const int qj = joint_j.q_index();
    for (int r = 0; r < nj; ++r)
      for (int c = 0; c < ni; ++c) data.M(qj + r, qi + c) = data.M(qi + c, qj + r) = data.S_G[j].col(r).dot(F.col(c));
  }
}

}  // namespace detail

/// The symmetric positive-definite mass matrix M(q) (data.M, both triangles filled), in kg, kg·m and
/// kg·m² for translation-translation, mixed and rotation-rotation entries. Leaves the kinematics of
/// `forward_kinematics(q)` in data, and data.S_G, data.Ic in ground axes.
/// @throws std::invalid_argument if q has the wrong size or a non-finite entry.
template <class S, class Q> const MatrixX<S>& crba(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q) {
  forward_kinematics(model, data, q);
  for (int i = 1; i < model.num_bodies(); ++i) detail::crba_ground_terms(model, data, i);
  // Bodies are numbered parents first, so in reverse order every subtree is complete when reached.
  for (int i = model.num_bodies() - 1; i > 0; --i) {
    const int parent = model.body(i).parent;
    if (parent > 0) data.Ic[parent] += data.Ic[i];
    detail::crba_body_blocks(model, data, i);
  }
  return data.M;
}

}  // namespace stance
