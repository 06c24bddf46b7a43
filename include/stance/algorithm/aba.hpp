#pragma once
/// Articulated-body algorithm for forward dynamics (RBDA Table 7.1), joints of any dof.

#include "stance/algorithm/kinematics.hpp"

namespace stance {

/// Forward dynamics: q̈ solving M(q) q̈ = τ + G(q) + V(q, u), written to data.qdd.
/// @throws std::invalid_argument if q, u or τ has the wrong size or a non-finite entry.
template <class S, class Q, class U, class T>
const VectorX<S>& aba(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<U>& u,
                      const Eigen::MatrixBase<T>& tau) {
  model.check_coordinates(tau, "aba", "tau");
  forward_kinematics(model, data, q, u);
  const int nb = model.num_bodies();
  // Pass 1: velocity-product accelerations c_i = c_J + v_i ×ₘ v_J (kept in data.a) and bias forces.
  for (int i = 1; i < nb; ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const Motion<S> v_J = data.S_J[i].leftCols(joint.dof()) * u.segment(joint.q_index(), joint.dof());
    data.a[i] = data.c_J[i] + cross_motion(data.v[i], v_J);
    const Inertia<S>& I = model.body(i).inertia;
    data.IA[i] = I.matrix();
    data.pA[i] = cross_force(data.v[i], I * data.v[i]);
  }
  // Pass 2: articulated inertias, leaf to root.
  for (int i = nb - 1; i > 0; --i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const int n = joint.dof();
    const int parent = model.body(i).parent;
    Matrix6<S> Ia = data.IA[i];
    Force<S> pa = data.pA[i];
    if (n > 0) {
      data.U[i].leftCols(n) = data.IA[i] * data.S_J[i].leftCols(n);
      const MatrixNN<S> D = data.S_J[i].leftCols(n).transpose() * data.U[i].leftCols(n);
      if (n == 1) {
        data.D_inv[i](0, 0) = S(1) / D(0, 0);
      } else {
        data.D_inv[i].topLeftCorner(n, n) = D.inverse();
      }
      // noalias: the product would otherwise go through a heap temporary.
      data.u_A[i].head(n).noalias() = -data.S_J[i].leftCols(n).transpose() * data.pA[i];
      data.u_A[i].head(n) += tau.segment(joint.q_index(), n);
      const auto Dinv = data.D_inv[i].topLeftCorner(n, n);
      Ia -= data.U[i].leftCols(n) * Dinv * data.U[i].leftCols(n).transpose();
      pa += Ia * data.a[i] + data.U[i].leftCols(n) * (Dinv * data.u_A[i].head(n));
    } else {
      pa += Ia * data.a[i];
    }
    if (parent > 0) {
      data.IA[parent] += data.X_PB[i].inertia_to_parent(Ia);
      data.pA[parent] += data.X_PB[i].act_force(pa);
    }
  }
  // Pass 3: accelerations, root to leaf; the ground accelerates at −g (RBDA §5.3).
  data.a[0].setZero();
  data.a[0].template tail<3>() = -model.gravity();
  for (int i = 1; i < nb; ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const int n = joint.dof();
    const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
    Motion<S> a = data.X_PB[i].inverse_act_motion(data.a[parent]) + data.a[i];
    if (n > 0) {
      const VectorN<S> qdd_i = data.D_inv[i].topLeftCorner(n, n) * (data.u_A[i].head(n) - data.U[i].leftCols(n).transpose() * a);
      data.qdd.segment(joint.q_index(), n) = qdd_i;
      a += data.S_J[i].leftCols(n) * qdd_i;
    }
    data.a[i] = a;
  }
  return data.qdd;
}

}  // namespace stance
