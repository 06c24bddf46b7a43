#pragma once
/// Spatial inertia of a rigid body about a frame's origin (RBDA §2.13), stored as mass m, first
/// moment h = m c and rotational inertia about the origin I_o, so that composite inertias add
/// component-wise and transform without dividing by the mass.

#include "stance/spatial/transform.hpp"

namespace stance {

template <class S> struct Inertia {
  S mass = S(0);
  Vector3<S> h = Vector3<S>::Zero();       ///< first moment m·c (kg·m), in the frame's axes
  Matrix3<S> I_o = Matrix3<S>::Zero();     ///< rotational inertia about the origin (kg·m²)

  /// From mass (kg), mass centre p_BoBcm_B (m) and inertia about the mass centre in B's axes (kg·m²).
  static Inertia from_mass_centre(const S& m, const Vector3<S>& p_BoBcm_B, const Matrix3<S>& I_Bcm_B) {
    Inertia out;
    out.mass = m;
    out.h = m * p_BoBcm_B;
    const Matrix3<S> C = skew(p_BoBcm_B);
    out.I_o = I_Bcm_B - m * (C * C);
    return out;
  }

  Inertia& operator+=(const Inertia& other) {
    mass += other.mass;
    h += other.h;
    I_o += other.I_o;
    return *this;
  }

  /// Momentum f = I v of a body moving with spatial velocity v (same frame).
  template <class D> STANCE_INLINE Force<S> operator*(const Eigen::MatrixBase<D>& v) const {
    Force<S> f;
    const Vector3<S> w = v.template head<3>();
    const Vector3<S> lin = v.template tail<3>();
    f.template tail<3>() = mass * lin - cross(h, w);
    f.template head<3>() = I_o * w + cross(h, lin);
    return f;
  }

  /// The same inertia expressed in A's frame, given this frame's pose X_AB in A (RBDA Eq. 2.66 with
  /// the first moment): with h' = R h and p = p_AoBo, I_Ao = R I_o Rᵀ − [h']×[p]× − [p]×[h']× − m [p]×².
  /// By [a]×[b]× = b aᵀ − (a·b) 1 the shift is a symmetric rank-2 term, −(p gᵀ + g pᵀ) + 2 (g·p) 1
  /// with g = h' + m p / 2: a few dozen flops instead of three 3×3 products.
  Inertia expressed_in_parent(const Transform<S>& X_AB) const {
    Inertia out;
    out.mass = mass;
    const Vector3<S>& p = X_AB.p;
    const Vector3<S> Rh = X_AB.R * h;
    out.h = Rh + mass * p;
    const Vector3<S> g = Rh + (mass / S(2)) * p;
    const Matrix3<S> shift = p * g.transpose();
    out.I_o = X_AB.R * I_o * X_AB.R.transpose() - shift - shift.transpose();
    out.I_o.diagonal().array() += S(2) * g.dot(p);
    return out;
  }

  Matrix6<S> matrix() const {
    Matrix6<S> M;
    const Matrix3<S> H = skew(h);
    M.template topLeftCorner<3, 3>() = I_o;
    M.template topRightCorner<3, 3>() = H;
    M.template bottomLeftCorner<3, 3>() = -H;
    M.template bottomRightCorner<3, 3>() = mass * Matrix3<S>::Identity();
    return M;
  }

  template <class S2> Inertia<S2> cast() const {
    Inertia<S2> out;
    out.mass = scalar_cast<S2>(mass);
    for (int i = 0; i < 3; ++i) {
      out.h(i) = scalar_cast<S2>(h(i));
      for (int j = 0; j < 3; ++j) out.I_o(i, j) = scalar_cast<S2>(I_o(i, j));
    }
    return out;
  }
};

}  // namespace stance
