#pragma once
/// The three dynamics terms of a frame, M(q), G(q) and V(q, u) (docs/design.md#conventions: M q̈ = τ + G
/// + V), from one forward pass and one backward sweep over the tree. Computing them one by one (crba,
/// gravity_force, velocity_force) walks the tree forwards three times and backwards three times; an
/// analysis frame needs all three at the same (q, u), and its outputs need the kinematics of (q, u)
/// besides.

#include "stance/algorithm/crba.hpp"

namespace stance {

/// Forward kinematics at (q, u) — data.X_PB, X_GB, v, a_bias exactly as `forward_kinematics(q, u)`
/// leaves them — then, in one backward sweep,
///  - M (data.M) from composite inertias, as `crba` (RBDA Table 6.2);
///  - G (data.G): gravity acts on the subtree of body i as on one rigid body of inertia Ic_i in a
///    uniform field, whose spatial acceleration [0; g] is the same motion vector about every point, so
///    G_i = S_iᵀ Ic_i [0; g] (ground axes, as the composites are), the RNEA with ground accelerating at
///    −g and q̈ = u = 0 collapsed onto the composites;
///  - V (data.V) = −Sᵀ f with f_i = I_i a_bias,i + v_i ×* I_i v_i summed over the subtree: the RNEA
///    with q̈ = 0 and no gravity (RBDA Table 5.1), whose forward half is forward kinematics' a_bias.
/// Results equal those of crba, gravity_force and velocity_force up to rounding (tests/algorithm/test_dynamics.cpp).
/// Overwrites data.S_G, data.Ic (ground axes, as crba) and data.f (body axes).
/// @throws std::invalid_argument if q or u has the wrong size or a non-finite entry.
template <class S, class Q, class U>
void mass_matrix_and_bias_forces(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q,
                                 const Eigen::MatrixBase<U>& u) {
  forward_kinematics(model, data, q, u);
  const int bodies = model.num_bodies();
  for (int i = 1; i < bodies; ++i) {
    detail::crba_ground_terms(model, data, i);
    const Inertia<S>& I = model.body(i).inertia;
    data.f[i] = I * data.a_bias[i] + cross_force(data.v[i], I * data.v[i]);
  }
  // Gravity's spatial acceleration in ground axes, [0; g], the same motion vector about every point.
  Motion<S> a_g;
  a_g.template head<3>().setZero();
  a_g.template tail<3>() = model.gravity();
  // Bodies are numbered parents first, so in reverse order every subtree is complete when reached.
  for (int i = bodies - 1; i > 0; --i) {
    const int parent = model.body(i).parent;
    if (parent > 0) {
      data.Ic[parent] += data.Ic[i];
      data.f[parent] += data.X_PB[i].act_force(data.f[i]);
    }
    detail::crba_body_columns(model, data, i);
    const Force<S> f_g = data.Ic[i] * a_g;
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    for (int k = 0; k < joint.dof(); ++k) {
      data.G(joint.q_index() + k) = f_g.dot(data.S_G.row(joint.q_index() + k).transpose());
      data.V(joint.q_index() + k) = -data.S_J[i].col(k).dot(data.f[i]);
    }
  }
}

}  // namespace stance
