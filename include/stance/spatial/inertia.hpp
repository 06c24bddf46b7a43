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
  /// with g = h' + m p / 2: a few dozen flops instead of three 3×3 products. Only the upper triangle
  /// of R I_o Rᵀ is formed and mirrored, so the result is symmetric to the last bit.
  /// Written into `out` (not this inertia): a returned Inertia, stored by scalars and copied by
  /// pairs, stalls on store forwarding.
  STANCE_INLINE void express_in_parent(const Transform<S>& X_AB, Inertia& out) const {
    out.mass = mass;
    const Matrix3<S>& R = X_AB.R;
    const Vector3<S>& p = X_AB.p;
    const Vector3<S> Rh = R * h;
    out.h = Rh + mass * p;
    const Vector3<S> g = Rh + (mass / S(2)) * p;
    const S twice_gp = S(2) * g.dot(p);
    const Matrix3<S> RI = R * I_o;
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c) {
        S entry = RI(r, 0) * R(c, 0) + RI(r, 1) * R(c, 1) + RI(r, 2) * R(c, 2) - (p(r) * g(c) + g(r) * p(c));
        if (r == c) entry += twice_gp;
        out.I_o(r, c) = entry;
        out.I_o(c, r) = entry;
      }
    }
  }
  Inertia expressed_in_parent(const Transform<S>& X_AB) const {
    Inertia out;
    express_in_parent(X_AB, out);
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
