#pragma once
/// Per-contact, per-frame kinematics that every constraint row of a contact reads: the Jacobian of the
/// foot's angular velocity and of the material point P's velocity, their J̇u terms, and the foot axes
/// frozen for the frame (docs/design.md#acceleration-rows). Computed once per contact; the rows only
/// project it.

#include "stance/algorithm/jacobian.hpp"

namespace stance {

template <class S> struct ContactKinematics {
  explicit ContactKinematics(int nv) : J(6, nv) {}

  int body = -1;                                   ///< the foot
  Vector3<S> p_BoP_B = Vector3<S>::Zero();         ///< the material point at the CoP, foot frame (m)
  Vector3<S> p_GoP_G = Vector3<S>::Zero();         ///< the same point in ground (m)
  Matrix3<S> R_GB = Matrix3<S>::Identity();        ///< foot axes in ground, frozen for the frame
  Eigen::Matrix<S, 6, Eigen::Dynamic> J;           ///< rows 0–2: w_GB_G = J u; rows 3–5: v_GP_G = J u
  Vector6<S> Jdotu = Vector6<S>::Zero();           ///< [α; a_P] when q̈ = 0 (rad/s², m/s²), ground
  Vector3<S> w_GB_G = Vector3<S>::Zero();          ///< foot angular velocity (rad/s)
  Vector3<S> v_GP_G = Vector3<S>::Zero();          ///< velocity of P (m/s)
};

/// Fills `k` for the point p_BoP_B of `body`. Call forward_kinematics(model, data, q, u) first.
/// @throws std::invalid_argument for an unknown body, a non-finite point or a mismatched `k`.
template <class S, class P>
void compute_contact_kinematics(const Model<S>& model, const Data<S>& data, int body, const Eigen::MatrixBase<P>& p_BoP_B,
                                ContactKinematics<S>& k) {
  model.check_body(body, "compute_contact_kinematics");
  require(body > 0, "compute_contact_kinematics: the contact body cannot be ground");
  require(k.J.cols() == model.nv(), "compute_contact_kinematics: kinematics sized for ", k.J.cols(), " dof, model has ",
          model.nv());
  for (int i = 0; i < 3; ++i)
    require(is_finite(p_BoP_B(i)), "compute_contact_kinematics: contact point on body '", model.body(body).name,
            "' is not finite");
  k.body = body;
  k.p_BoP_B = p_BoP_B;
  k.p_GoP_G = data.X_GB[body].apply(p_BoP_B);
  k.R_GB = data.X_GB[body].R;
  frame_jacobian(model, data, body, p_BoP_B, k.J);
  k.Jdotu = frame_jdotu(model, data, body, p_BoP_B);
  k.w_GB_G = data.X_GB[body].R * data.v[body].template head<3>();
  k.v_GP_G = point_velocity(model, data, body, p_BoP_B);
}

}  // namespace stance
