#pragma once
/// Jacobians of body-fixed points and frames, and their J̇u terms, in ground (docs/design.md#conventions
/// notation): v_GP_G = J_P u and a_GP_G = J_P q̈ + Jdotu_P. Call forward_kinematics(model, data, q, u)
/// first.

#include "stance/algorithm/kinematics.hpp"

namespace stance {
namespace detail {

/// Visits every joint on the path from `body` to ground with (joint index, its S columns in ground).
template <class S, class Visit> void for_each_ancestor_column(const Model<S>& model, const Data<S>& data, int body, Visit&& visit) {
  for (int j = body; j > 0; j = model.body(j).parent) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(j)];
    for (int k = 0; k < joint.dof(); ++k) visit(joint.q_index() + k, data.X_GB[j].act_motion(data.S_J[j].col(k)));
  }
}

template <class D> D& writable(const Eigen::MatrixBase<D>& m) { return const_cast<D&>(m.derived()); }

}  // namespace detail

/// J_P (3 × nv): the velocity in ground of the point P fixed in `body` at p_BoP_B (m, body axes).
/// Entries of columns of joints not between the body and ground are zero.
/// @throws std::invalid_argument for an unknown body index or a J of the wrong size.
template <class S, class P, class D>
void point_jacobian(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoP_B,
                    const Eigen::MatrixBase<D>& J_out) {
  model.check_body(body, "point_jacobian");
  D& J = detail::writable(J_out);
  require(J.rows() == 3 && J.cols() == model.nv(), "point_jacobian: J is ", J.rows(), " x ", J.cols(), ", expected 3 x ",
          model.nv());
  J.setZero();
  const Vector3<S> p_GoP_G = data.X_GB[body].apply(p_BoP_B);
  detail::for_each_ancestor_column(model, data, body, [&](int col, const Motion<S>& s_G) {
    J.template block<3, 1>(0, col) = s_G.template tail<3>() + cross(s_G.template head<3>(), p_GoP_G);
  });
}

/// J_F (6 × nv): rows 0–2 the angular velocity w_GB_G, rows 3–5 the velocity of the frame origin
/// p_BoFo_B, both in ground.
template <class S, class P, class D>
void frame_jacobian(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoFo_B,
                    const Eigen::MatrixBase<D>& J_out) {
  model.check_body(body, "frame_jacobian");
  D& J = detail::writable(J_out);
  require(J.rows() == 6 && J.cols() == model.nv(), "frame_jacobian: J is ", J.rows(), " x ", J.cols(), ", expected 6 x ",
          model.nv());
  J.setZero();
  const Vector3<S> p_GoF_G = data.X_GB[body].apply(p_BoFo_B);
  detail::for_each_ancestor_column(model, data, body, [&](int col, const Motion<S>& s_G) {
    J.template block<3, 1>(0, col) = s_G.template head<3>();
    J.template block<3, 1>(3, col) = s_G.template tail<3>() + cross(s_G.template head<3>(), p_GoF_G);
  });
}

/// Velocity v_GP_G (m/s) of the point P fixed in `body` at p_BoP_B.
template <class S, class P>
Vector3<S> point_velocity(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoP_B) {
  model.check_body(body, "point_velocity");
  const Motion<S>& v = data.v[body];
  return data.X_GB[body].R * (v.template tail<3>() + cross(v.template head<3>(), p_BoP_B));
}

/// Jdotu_P (m/s²): the acceleration in ground of the point P fixed in `body` when q̈ = 0:
/// a_P = a_o + α × r + ω × (v_o + ω × r), from the spatial q̈ = 0 acceleration (RBDA Eq. 2.47).
template <class S, class P>
Vector3<S> point_jdotu(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoP_B) {
  model.check_body(body, "point_jdotu");
  const Motion<S>& v = data.v[body];
  const Motion<S>& a = data.a_bias[body];
  const Vector3<S> w = v.template head<3>();
  const Vector3<S> v_P = v.template tail<3>() + cross(w, p_BoP_B);
  return data.X_GB[body].R * (a.template tail<3>() + cross(a.template head<3>(), p_BoP_B) + cross(w, v_P));
}

/// Jdotu_F (6): the angular acceleration (rad/s²) and the origin's acceleration (m/s²) of a frame
/// fixed in `body` at p_BoFo_B when q̈ = 0, in ground.
template <class S, class P>
Vector6<S> frame_jdotu(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoFo_B) {
  Vector6<S> out;
  out.template head<3>() = data.X_GB[body].R * data.a_bias[body].template head<3>();
  out.template tail<3>() = point_jdotu(model, data, body, p_BoFo_B);
  return out;
}

}  // namespace stance
