#pragma once
/// Recursive Newton-Euler inverse dynamics (RBDA Table 5.1) and the split of the bias force into
/// gravity G(q) and velocity terms V(q, u), with the signs of docs/design.md#conventions: M q̈ = τ + G + V.

#include "stance/algorithm/kinematics.hpp"

namespace stance {
namespace detail {

/// τ = M q̈ − G − V when `with_gravity`, else τ = M q̈ − V. Gravity enters as the ground accelerating
/// at −g (RBDA §5.3).
template <class S, class Q, class U, class A>
const VectorX<S>& rnea_pass(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q,
                            const Eigen::MatrixBase<U>& u, const Eigen::MatrixBase<A>& qdd, bool with_gravity) {
  data.v[0].setZero();
  data.a[0].setZero();
  if (with_gravity) data.a[0].template tail<3>() = -model.gravity();
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const int n = joint.dof();
    const auto u_joint = u.segment(joint.q_index(), n);
    update_joint(model, data, i, q, u_joint);
    const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
    const Motion<S> v_J = subspace_times(data.S_J[i], n, u_joint);
    compose_body_pose(model, data, i);
    data.v[i] = data.X_PB[i].inverse_act_motion(data.v[parent]) + v_J;
    data.a[i] = data.X_PB[i].inverse_act_motion(data.a[parent]) + subspace_times(data.S_J[i], n, qdd.segment(joint.q_index(), n)) +
                data.c_J[i] + cross_motion(data.v[i], v_J);
    const Inertia<S>& I = model.body(i).inertia;
    data.f[i] = I * data.a[i] + cross_force(data.v[i], I * data.v[i]);
  }
  for (int i = model.num_bodies() - 1; i > 0; --i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    for (int k = 0; k < joint.dof(); ++k) data.tau(joint.q_index() + k) = data.S_J[i].col(k).dot(data.f[i]);
    const int parent = model.body(i).parent;
    if (parent > 0) data.f[parent] += data.X_PB[i].act_force(data.f[i]);
  }
  return data.tau;
}

}  // namespace detail

/// Inverse dynamics: the generalized forces τ = M(q) q̈ − G(q) − V(q, u) that produce q̈ at (q, u),
/// written to data.tau. Units: N·m for rotational, N for translational coordinates.
/// @throws std::invalid_argument if q, u or q̈ has the wrong size or a non-finite entry.
template <class S, class Q, class U, class A>
const VectorX<S>& rnea(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<U>& u,
                       const Eigen::MatrixBase<A>& qdd) {
  model.check_coordinates(q, "rnea", "q");
  model.check_coordinates(u, "rnea", "u");
  model.check_coordinates(qdd, "rnea", "qdd");
  return detail::rnea_pass(model, data, q, u, qdd, true);
}

/// The generalized gravity force G(q) (data.G).
template <class S, class Q> const VectorX<S>& gravity_force(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q) {
  model.check_coordinates(q, "gravity_force", "q");
  const auto zero = VectorX<S>::Zero(model.nv());  // an expression: nothing is allocated
  data.G = -detail::rnea_pass(model, data, q, zero, zero, true);
  return data.G;
}

/// The generalized velocity force V(q, u) = −(Coriolis, centrifugal and gyroscopic terms) (data.V).
template <class S, class Q, class U>
const VectorX<S>& velocity_force(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q,
                                 const Eigen::MatrixBase<U>& u) {
  model.check_coordinates(q, "velocity_force", "q");
  model.check_coordinates(u, "velocity_force", "u");
  data.V = -detail::rnea_pass(model, data, q, u, VectorX<S>::Zero(model.nv()), false);
  return data.V;
}

}  // namespace stance
