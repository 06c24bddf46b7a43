#pragma once
/// Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

#include "stance/algorithm/kinematics.hpp"

#include <algorithm>

namespace stance {

namespace detail {

/// Body i's joint motion subspace and body inertia in ground axes about the ground origin, the one
/// frame that the mass-matrix sweep works in (the rows of data.S_G for joint i's coordinates, and
/// data.Ic[i] before summing the subtree).
template <class S> void crba_ground_terms(const Model<S>& model, Data<S>& data, int i) {
  const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
  for (int k = 0; k < joint.dof(); ++k)
    data.S_G.row(joint.q_index() + k) = data.X_GB[i].act_motion(data.S_J[i].col(k)).transpose();
  model.body(i).inertia.express_in_parent(data.X_GB[i], data.Ic[i]);
}

/// Body i's columns of M from its composite inertia data.Ic[i] (complete: its subtree already
/// summed): M(a, q) = S_aᵀ Ic_i S_q for q a coordinate of joint i and a = q or a coordinate above it
/// (RBDA Table 6.2). With S and Ic in ground axes (crba_ground_terms), f = Ic_i S_q is the same force
/// for every ancestor, so the walk up the tree is one product per entry, with no force transform
/// across the joints on the way. The entries M(a, q) of one path run are consecutive in column q and
/// S_G holds each coordinate's axis as a row, so a run is six contiguous multiply-adds per entry that
/// vectorize over the run, instead of a six-term dot product (a horizontal sum) per entry. The lower
/// triangle is the upper one mirrored, so M is symmetric to the last bit.
template <class S> void crba_body_columns(const Model<S>& model, Data<S>& data, int i) {
  const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
  const int n = joint.dof();
  if (n == 0) return;
  const CoordinateRuns runs = model.path_runs(i);
  const S* s = data.S_G.data();
  const Eigen::Index stride = data.S_G.rows();
  for (int c = 0; c < n; ++c) {
    const int q = joint.q_index() + c;
    const Force<S> f = data.Ic[i] * data.S_G.row(q).transpose();
    S* column = &data.M(0, q);
    for (const CoordinateRun& run : runs) {
      // Joint i's own coordinates end the last run: column q stops at the diagonal.
      const int last = std::min(run.first + run.count, q + 1);
      for (int a = run.first; a < last; ++a)
        column[a] = s[a] * f(0) + s[a + stride] * f(1) + s[a + 2 * stride] * f(2) + s[a + 3 * stride] * f(3) +
                    s[a + 4 * stride] * f(4) + s[a + 5 * stride] * f(5);
      for (int a = run.first; a < last; ++a) data.M(q, a) = column[a];
    }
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
    detail::crba_body_columns(model, data, i);
  }
  return data.M;
}

}  // namespace stance
