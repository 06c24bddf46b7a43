#pragma once
/// Rigid transforms. `Transform<S> X_AB` is the pose of frame B in frame A: `R` holds B's axes
/// expressed in A (p_A = R p_B + p) and `p = p_AoBo_A`. It acts on spatial vectors expressed in B to
/// give them in A (RBDA's ᴬX_B for motions, ᴬX_B* for forces).

#include "stance/spatial/motion.hpp"

namespace stance {

template <class S> struct Transform {
  Matrix3<S> R = Matrix3<S>::Identity();
  Vector3<S> p = Vector3<S>::Zero();

  Transform() = default;
  Transform(const Matrix3<S>& rotation, const Vector3<S>& translation) : R(rotation), p(translation) {}

  static Transform identity() { return Transform(); }
  bool is_identity() const { return R == Matrix3<S>::Identity() && p == Vector3<S>::Zero(); }
  static Transform translation(const Vector3<S>& p_AoBo_A) { return Transform(Matrix3<S>::Identity(), p_AoBo_A); }
  static Transform rotation(const Matrix3<S>& R_AB) { return Transform(R_AB, Vector3<S>::Zero()); }

  /// X_AB * X_BC = X_AC.
  Transform operator*(const Transform& X_BC) const { return Transform(R * X_BC.R, R * X_BC.p + p); }
  /// out = this * X_BC, written in place (out must be neither operand): no temporary transform.
  void compose_into(const Transform& X_BC, Transform& out) const {
    out.R.noalias() = R * X_BC.R;
    out.p.noalias() = R * X_BC.p;
    out.p += p;
  }
  /// The same when X_BC's rotation is elementary about axis k (set_elementary_rotation): column k of R
  /// is kept and the other two turn in their plane, 12 products instead of 27, the same values. With
  /// k a template argument (run-time column indices measured 10 % slower on the humanoid's FK).
  void compose_elementary_into(const Transform& X_BC, int k, Transform& out) const {
    switch (k) {
      case 0: compose_elementary_into<0>(X_BC, out); break;
      case 1: compose_elementary_into<1>(X_BC, out); break;
      default: compose_elementary_into<2>(X_BC, out); break;
    }
  }
  template <int k> STANCE_INLINE void compose_elementary_into(const Transform& X_BC, Transform& out) const {
    constexpr int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    const S c = X_BC.R(k1, k1), s = X_BC.R(k2, k1);
    out.R.col(k) = R.col(k);
    out.R.col(k1) = c * R.col(k1) + s * R.col(k2);
    out.R.col(k2) = c * R.col(k2) - s * R.col(k1);
    out.p.noalias() = R * X_BC.p;
    out.p += p;
  }
  Transform inverse() const {
    Transform out;
    out.R = R.transpose();
    out.p = -(out.R * p);
    return out;
  }

  /// p_AoQ_A from p_BoQ_B.
  template <class D> Vector3<S> apply(const Eigen::MatrixBase<D>& p_BoQ_B) const { return R * p_BoQ_B + p; }

  /// A motion expressed in B (about Bo) re-expressed in A (about Ao).
  template <class D> STANCE_INLINE Motion<S> act_motion(const Eigen::MatrixBase<D>& m_B) const {
    Motion<S> m_A;
    m_A.template head<3>() = R * m_B.template head<3>();
    m_A.template tail<3>() = R * m_B.template tail<3>() + cross(p, m_A.template head<3>());
    return m_A;
  }
  /// A motion expressed in A re-expressed in B (inverse of act_motion).
  template <class D> STANCE_INLINE Motion<S> inverse_act_motion(const Eigen::MatrixBase<D>& m_A) const {
    Motion<S> m_B;
    m_B.template head<3>() = R.transpose() * m_A.template head<3>();
    m_B.template tail<3>() = R.transpose() * (m_A.template tail<3>() - cross(p, m_A.template head<3>()));
    return m_B;
  }
  /// A force expressed in B (moment about Bo) re-expressed in A (moment about Ao).
  template <class D> STANCE_INLINE Force<S> act_force(const Eigen::MatrixBase<D>& f_B) const {
    Force<S> f_A;
    f_A.template tail<3>() = R * f_B.template tail<3>();
    f_A.template head<3>() = R * f_B.template head<3>() + cross(p, f_A.template tail<3>());
    return f_A;
  }
  template <class D> STANCE_INLINE Force<S> inverse_act_force(const Eigen::MatrixBase<D>& f_A) const {
    Force<S> f_B;
    f_B.template tail<3>() = R.transpose() * f_A.template tail<3>();
    f_B.template head<3>() = R.transpose() * (f_A.template head<3>() - cross(p, f_A.template tail<3>()));
    return f_B;
  }

  /// The 6×6 matrix of inverse_act_motion (ᴮX_A): the textbook form that the block-wise operations
  /// above are tested against.
  Matrix6<S> inverse_motion_matrix() const {
    Matrix6<S> X;
    const Matrix3<S> Rt = R.transpose();
    X.template topLeftCorner<3, 3>() = Rt;
    X.template topRightCorner<3, 3>().setZero();
    X.template bottomLeftCorner<3, 3>() = -Rt * skew(p);
    X.template bottomRightCorner<3, 3>() = Rt;
    return X;
  }

  /// ᴮX_Aᵀ I_B ᴮX_A for a symmetric 6×6 force-from-motion matrix I_B in B (e.g. an articulated
  /// inertia, RBDA Eq. 7.40), by blocks: rotate, then shift the reference point from Bo to Ao. With
  /// I = [A B; Bᵀ C] in A's axes and P = [p]×: [A − BP − (BP)ᵀ − PCP, B + PC; ·, C].
  Matrix6<S> inertia_to_parent(const Matrix6<S>& I_B) const {
    const Matrix3<S> A = R * I_B.template topLeftCorner<3, 3>() * R.transpose();
    const Matrix3<S> B = R * I_B.template topRightCorner<3, 3>() * R.transpose();
    const Matrix3<S> C = R * I_B.template bottomRightCorner<3, 3>() * R.transpose();
    const Matrix3<S> P = skew(p);
    const Matrix3<S> BP = B * P;
    const Matrix3<S> PC = P * C;
    Matrix6<S> out;
    out.template topLeftCorner<3, 3>() = A - BP - BP.transpose() - PC * P;
    out.template topRightCorner<3, 3>() = B + PC;
    out.template bottomLeftCorner<3, 3>() = (B + PC).transpose();
    out.template bottomRightCorner<3, 3>() = C;
    return out;
  }

  template <class S2> Transform<S2> cast() const {
    Transform<S2> out;
    for (int i = 0; i < 3; ++i) {
      out.p(i) = scalar_cast<S2>(p(i));
      for (int j = 0; j < 3; ++j) out.R(i, j) = scalar_cast<S2>(R(i, j));
    }
    return out;
  }
};

/// R ← the rotation about the unit vector `axis` with cosine c and sine s of its angle:
/// R = c I + s [a]× + (1 − c) a aᵀ (Rodrigues' formula). In place, as set_elementary_rotation.
template <class S> STANCE_INLINE void set_axis_angle_rotation(Matrix3<S>& R, const Vector3<S>& axis, const S& c, const S& s) {
  const S t = S(1) - c;
  const Vector3<S> ta = t * axis, sa = s * axis;
  R << ta(0) * axis(0) + c, ta(0) * axis(1) - sa(2), ta(0) * axis(2) + sa(1),  //
      ta(1) * axis(0) + sa(2), ta(1) * axis(1) + c, ta(1) * axis(2) - sa(0),   //
      ta(2) * axis(0) - sa(1), ta(2) * axis(1) + sa(0), ta(2) * axis(2) + c;
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues' formula).
template <class S> Matrix3<S> axis_angle_rotation(const Vector3<S>& axis, const S& angle) {
  using std::cos;
  using std::sin;
  Matrix3<S> R;
  set_axis_angle_rotation<S>(R, axis, cos(angle), sin(angle));
  return R;
}

/// R ← the rotation about coordinate axis k (0 = x, 1 = y, 2 = z) with cosine c and sine s:
/// Rodrigues' formula for a = e_k, whose other entries are exact zeros and ones. Written in place:
/// a returned matrix, stored by scalars and copied by pairs, would stall on store forwarding. The
/// axis is a template argument below, as run-time indices of the entries measured slower.
template <int k, class S> STANCE_INLINE void set_elementary_rotation(Matrix3<S>& R, const S& c, const S& s) {
  constexpr int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
  R(k, k) = S(1);
  R(k, k1) = R(k, k2) = R(k1, k) = R(k2, k) = S(0);
  R(k1, k1) = c;
  R(k2, k2) = c;
  R(k2, k1) = s;
  R(k1, k2) = -s;
}
template <class S> STANCE_INLINE void set_elementary_rotation(Matrix3<S>& R, int k, const S& c, const S& s) {
  switch (k) {
    case 0: set_elementary_rotation<0>(R, c, s); break;
    case 1: set_elementary_rotation<1>(R, c, s); break;
    default: set_elementary_rotation<2>(R, c, s); break;
  }
}

/// Body-fixed X-Y-Z rotation sequence (rad), as OpenSim writes joint frame orientations.
template <class S> Matrix3<S> body_fixed_xyz_rotation(const Vector3<S>& angles) {
  return axis_angle_rotation<S>(Vector3<S>::UnitX(), angles(0)) *
         axis_angle_rotation<S>(Vector3<S>::UnitY(), angles(1)) *
         axis_angle_rotation<S>(Vector3<S>::UnitZ(), angles(2));
}

}  // namespace stance
