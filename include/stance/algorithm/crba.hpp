#pragma once
/// Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

#include "stance/algorithm/kinematics.hpp"

namespace stance {

namespace detail {

/// Body i's blocks of M from its composite inertia data.Ic[i] (complete: its subtree already summed):
/// the diagonal block S_iᵀ Ic_i S_i and, carried up the chain of ancestors, the blocks S_jᵀ (ʲX_i Ic_i
/// S_i) of every ancestor joint j (RBDA Table 6.2). Both triangles are written.
template <class S> void crba_body_blocks(const Model<S>& model, Data<S>& data, int i) {
  const Joint<S>& joint_i = model.joints()[static_cast<std::size_t>(i)];
  const int ni = joint_i.dof();
  const int qi = joint_i.q_index();
  if (ni == 0) return;
  // The products are written as fixed-size 6-vector dot products: the joint sizes are only known at
  // run time, and Eigen's dynamic-size kernels cost more in dispatch than these few flops.
  Matrix6<S> F;
  for (int k = 0; k < ni; ++k) F.col(k) = data.Ic[i] * data.S_J[i].col(k);
  // Upper triangle mirrored, so that M is symmetric to the last bit.
  for (int r = 0; r < ni; ++r)
    for (int c = r; c < ni; ++c) data.M(qi + r, qi + c) = data.M(qi + c, qi + r) = data.S_J[i].col(r).dot(F.col(c));
  int j = i;
  while (model.body(j).parent > 0) {
    for (int k = 0; k < ni; ++k) F.col(k) = data.X_PB[j].act_force(F.col(k));
    j = model.body(j).parent;
    const Joint<S>& joint_j = model.joints()[static_cast<std::size_t>(j)];
    const int nj = joint_j.dof();
    const int qj = joint_j.q_index();
    for (int r = 0; r < nj; ++r)
      for (int c = 0; c < ni; ++c) data.M(qj + r, qi + c) = data.M(qi + c, qj + r) = data.S_J[j].col(r).dot(F.col(c));
  }
}

}  // namespace detail

/// The symmetric positive-definite mass matrix M(q) (data.M, both triangles filled), in kg, kg·m and
/// kg·m² for translation-translation, mixed and rotation-rotation entries.
/// @throws std::invalid_argument if q has the wrong size or a non-finite entry.
template <class S, class Q> const MatrixX<S>& crba(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q) {
  forward_kinematics(model, data, q);
  for (int i = 0; i < model.num_bodies(); ++i) data.Ic[i] = model.body(i).inertia;
  // Bodies are numbered parents first, so in reverse order every subtree is complete when reached.
  for (int i = model.num_bodies() - 1; i > 0; --i) {
    const int parent = model.body(i).parent;
    if (parent > 0) data.Ic[parent] += data.Ic[i].expressed_in_parent(data.X_PB[i]);
    detail::crba_body_blocks(model, data, i);
  }
  return data.M;
}

}  // namespace stance
