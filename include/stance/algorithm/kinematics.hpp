#pragma once
/// Forward kinematics: body poses, spatial velocities and the accelerations they have when q̈ = 0
/// (RBDA §3.3; gravity excluded), with each joint's motion subspace and bias stored in `Data`.

#include "stance/model/data.hpp"

#include <cstring>
#include <type_traits>

namespace stance {
namespace detail {

/// Whether two scalars are the same bits (value and, for dual numbers, derivatives): the joint cache
/// reuses a result only for exactly the inputs that produced it.
template <class S> bool same_bits(const S& a, const S& b) {
  if constexpr (std::is_arithmetic_v<S>) {
    return std::memcmp(&a, &b, sizeof(S)) == 0;
  } else {
    if (!same_bits(a.value(), b.value()) || a.derivatives().size() != b.derivatives().size()) return false;
    for (Eigen::Index i = 0; i < a.derivatives().size(); ++i)
      if (!same_bits(a.derivatives()(i), b.derivatives()(i))) return false;
    return true;
  }
}

/// S x for the first `n` columns of a motion subspace and a joint vector x (n ≤ 6), as a sum of
/// fixed-size columns: cheaper than Eigen's dynamic-size product for these sizes.
template <class S, class X> Motion<S> subspace_times(const Matrix6<S>& S_J, int n, const X& x) {
  Motion<S> out = Motion<S>::Zero();
  for (int k = 0; k < n; ++k) out += S_J.col(k) * S(x(k));
  return out;
}

/// X_PB = X_PF X_FM X_MB, S and c in body axes, for a joint whose F is rotated in the parent or whose
/// M is not the body frame. X_BM is constant, so the bias maps like S.
template <class S, class Q, class U>
void update_framed_joint(const Joint<S>& joint, const Eigen::MatrixBase<Q>& q_joint, const Eigen::MatrixBase<U>& u_joint,
                         Transform<S>& X_PB, Matrix6<S>& S_J, Motion<S>& c_J) {
  const int n = joint.dof();
  JointMotion<S> jm;
  joint_motion(joint, q_joint, u_joint, jm);
  // X_PM = X_PF X_FM in place, as a translation when F is unrotated (the same bits: the identity
  // product is exact); then X_PB = X_PM X_MB unless M is the body frame.
  if (joint.parent_frame_is_unrotated()) {
    X_PB.R = jm.X_FM.R;
    X_PB.p = joint.X_PF().p + jm.X_FM.p;
  } else {
    joint.X_PF().compose_into(jm.X_FM, X_PB);
  }
  if (joint.child_frame_is_body_frame()) {
    S_J.leftCols(n) = jm.S_M.leftCols(n);
    c_J = jm.c_M;
  } else {
    const Transform<S> X_PM = X_PB;
    X_PM.compose_into(joint.X_MB(), X_PB);
    const Transform<S>& X_BM = joint.X_BM();
    for (int k = 0; k < n; ++k) S_J.col(k) = X_BM.act_motion(jm.S_M.col(k));
    c_J = X_BM.act_motion(jm.c_M);
  }
}

/// Joint i's transform, S and c in body i's axes.
/// Served from the joint cache of `data` when q (and u, or u = 0) repeat the joint's last evaluation.
template <class S, class Q, class U>
void update_joint(const Model<S>& model, Data<S>& data, int i, const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<U>& u_joint) {
  const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
  const int n = joint.dof();
  const int first = joint.q_index();
  if (data.joint_cache_model != model.identity()) {
    data.clear_joint_cache();
    data.joint_cache_model = model.identity();
  }
  const std::size_t slot = static_cast<std::size_t>(i);
  if (data.joint_cached[slot]) {
    bool same_q = true, zero_u = true, same_u = true;
    for (int k = 0; k < n; ++k) {
      same_q = same_q && same_bits(S(q(first + k)), data.joint_q(first + k));
      zero_u = zero_u && same_bits(S(u_joint(k)), S(0));
      same_u = same_u && same_bits(S(u_joint(k)), data.joint_u(first + k));
    }
    if (same_q && (zero_u || same_u)) {
      if (zero_u) {
        data.c_J[i].setZero();
      } else {
        data.c_J[i] = data.joint_c[slot];
      }
      return;
    }
  }
  Transform<S>& X_PB = data.X_PB[i];
  if (joint.parent_frame_is_unrotated() && joint.child_frame_is_body_frame()) {
    // X_PB = X_FM shifted by X_PF's translation, S and c as they come: the joint writes them in place.
    joint_motion(joint, q.segment(first, n), u_joint, X_PB, data.S_J[i], data.c_J[i]);
    X_PB.p += joint.X_PF().p;
  } else {
    update_framed_joint(joint, q.segment(first, n), u_joint, X_PB, data.S_J[i], data.c_J[i]);
  }
  for (int k = 0; k < n; ++k) {
    data.joint_q(first + k) = S(q(first + k));
    data.joint_u(first + k) = S(u_joint(k));
  }
  data.joint_c[slot] = data.c_J[i];
  data.joint_cached[slot] = 1;
}

/// data.X_GB[i] = X_G,parent X_PB[i], with the cheaper product when the joint's rotation in the parent
/// is elementary (Joint::elementary_axis_in_parent).
template <class S> void compose_body_pose(const Model<S>& model, Data<S>& data, int i) {
  const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
  const int k = model.joints()[static_cast<std::size_t>(i)].elementary_axis_in_parent();
  if (k >= 0) {
    data.X_GB[parent].compose_elementary_into(data.X_PB[i], k, data.X_GB[i]);
  } else {
    data.X_GB[parent].compose_into(data.X_PB[i], data.X_GB[i]);
  }
}

}  // namespace detail

/// Poses only: data.X_PB, data.X_GB and the motion subspaces data.S_J at q (u taken as zero).
template <class S, class Q> void forward_kinematics(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q) {
  model.check_coordinates(q, "forward_kinematics", "q");
  const Vector6<S> zero_speeds = Vector6<S>::Zero();
  for (int i = 1; i < model.num_bodies(); ++i) {
    detail::update_joint(model, data, i, q, zero_speeds);
    detail::compose_body_pose(model, data, i);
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
    const auto u_joint = u.segment(joint.q_index(), joint.dof());
    detail::update_joint(model, data, i, q, u_joint);
    const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
    const Motion<S> v_J = detail::subspace_times(data.S_J[i], joint.dof(), u_joint);
    detail::compose_body_pose(model, data, i);
    // By 3-vector halves, as the products by R produce them: 6-wide sums read the pair (2, 3) across
    // the halves' separate stores, which misses store forwarding.
    const Transform<S>& X = data.X_PB[i];
    const Vector3<S> w_J = v_J.template head<3>(), v_J_linear = v_J.template tail<3>();
    const Vector3<S> w = X.R.transpose() * data.v[parent].template head<3>() + w_J;
    const Vector3<S> v = X.R.transpose() * (data.v[parent].template tail<3>() - cross(X.p, data.v[parent].template head<3>())) + v_J_linear;
    const Motion<S>& a_parent = data.a_bias[parent];
    const Motion<S>& c = data.c_J[i];
    data.a_bias[i].template head<3>() = X.R.transpose() * a_parent.template head<3>() + c.template head<3>() + cross(w, w_J);
    data.a_bias[i].template tail<3>() = X.R.transpose() * (a_parent.template tail<3>() - cross(X.p, a_parent.template head<3>())) +
                                        c.template tail<3>() + cross(w, v_J_linear) + cross(v, w_J);
    data.v[i].template head<3>() = w;
    data.v[i].template tail<3>() = v;
  }
}

}  // namespace stance
