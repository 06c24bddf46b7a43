#pragma once
/// Forward kinematics: body poses, spatial velocities and the accelerations they have when q̈ = 0
/// (RBDA §3.3; gravity excluded), with each joint's motion subspace and bias stored in `Data`.

#include "stance/model/data.hpp"

namespace stance {
namespace detail {

/// Joint i's transform, S and c in body i's axes. X_BM is constant, so the bias maps like S.
template <class S, class Q>
void update_joint(const Model<S>& model, Data<S>& data, int i, const Eigen::MatrixBase<Q>& q, const VectorN<S>& u_joint) {
  const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
  const int n = joint.dof();
  JointMotion<S> jm;
  joint_motion(joint, q.segment(joint.q_index(), n), u_joint, jm);
  if (joint.child_frame_is_body_frame()) {
    data.X_PB[i] = joint.X_PF() * jm.X_FM;
    data.S_J[i].leftCols(n) = jm.S_M.leftCols(n);
    data.c_J[i] = jm.c_M;
  } else {
    data.X_PB[i] = joint.X_PF() * jm.X_FM * joint.X_MB();
    const Transform<S>& X_BM = joint.X_BM();
    for (int k = 0; k < n; ++k) data.S_J[i].col(k) = X_BM.act_motion(jm.S_M.col(k));
    data.c_J[i] = X_BM.act_motion(jm.c_M);
  }
}

}  // namespace detail

/// Poses only: data.X_PB, data.X_GB and the motion subspaces data.S_J at q (u taken as zero).
template <class S, class Q> void forward_kinematics(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q) {
  model.check_coordinates(q, "forward_kinematics", "q");
  for (int i = 1; i < model.num_bodies(); ++i) {
    const VectorN<S> u_joint = VectorN<S>::Zero(model.joints()[static_cast<std::size_t>(i)].dof());
    detail::update_joint(model, data, i, q, u_joint);
    data.X_GB[i] = data.X_GB[static_cast<std::size_t>(model.body(i).parent)] * data.X_PB[i];
    data.v[i].setZero();
    data.a_bias[i].setZero();
  }
}

/// Poses, velocities v_i and q̈ = 0 accelerations a_bias_i (all in body axes) at (q, u):
/// v_i = ⁱX_λ v_λ + S_i u_i, a_i = ⁱX_λ a_λ + c_i + v_i ×ₘ S_i u_i (RBDA Eq. 3.32–3.33).
template <class S, class Q, class U>
void forward_kinematics(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q,
                        const Eigen::MatrixBase<U>& u) {
  model.check_coordinates(q, "forward_kinematics", "q");
  model.check_coordinates(u, "forward_kinematics", "u");
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const VectorN<S> u_joint = u.segment(joint.q_index(), joint.dof());
    detail::update_joint(model, data, i, q, u_joint);
    const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
    const Motion<S> v_J = data.S_J[i].leftCols(joint.dof()) * u_joint;
    data.X_GB[i] = data.X_GB[parent] * data.X_PB[i];
    data.v[i] = data.X_PB[i].inverse_act_motion(data.v[parent]) + v_J;
    data.a_bias[i] = data.X_PB[i].inverse_act_motion(data.a_bias[parent]) + data.c_J[i] + cross_motion(data.v[i], v_J);
  }
}

}  // namespace stance
