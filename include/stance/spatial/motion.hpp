#pragma once
/// Spatial motion and force vectors in Featherstone's notation (RBDA §2): 6-vectors with the angular
/// part first, `m = [ω; v]`, `f = [n; f]`, both expressed in some frame's axes about its origin.

#include "stance/common.hpp"

namespace stance {

template <class S> using Motion = Vector6<S>;
template <class S> using Force = Vector6<S>;

/// The skew matrix [a]× with [a]× b = a × b.
template <class D> Matrix3<typename D::Scalar> skew(const Eigen::MatrixBase<D>& a) {
  using S = typename D::Scalar;
  Matrix3<S> m;
  m << S(0), -a(2), a(1), a(2), S(0), -a(0), -a(1), a(0), S(0);
  return m;
}

/// a × b for 3-vectors. Written out rather than Eigen's `cross`, whose SIMD path for float loads four
/// lanes from three-element blocks (and makes GCC 12 warn about it).
template <class D1, class D2> STANCE_INLINE Vector3<typename D1::Scalar> cross(const Eigen::MatrixBase<D1>& a, const Eigen::MatrixBase<D2>& b) {
  return Vector3<typename D1::Scalar>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

/// Motion cross product `v ×ₘ m` (RBDA Eq. 2.31): the rate of change of m moving with velocity v.
template <class D1, class D2>
STANCE_INLINE Motion<typename D1::Scalar> cross_motion(const Eigen::MatrixBase<D1>& v, const Eigen::MatrixBase<D2>& m) {
  using S = typename D1::Scalar;
  const Vector3<S> w = v.template head<3>();
  Motion<S> out;
  out.template head<3>() = cross(w, m.template head<3>());
  out.template tail<3>() = cross(w, m.template tail<3>()) + cross(v.template tail<3>(), m.template head<3>());
  return out;
}

/// Force cross product `v ×* f` (RBDA Eq. 2.32) = −(v ×ₘ)ᵀ f.
template <class D1, class D2>
STANCE_INLINE Force<typename D1::Scalar> cross_force(const Eigen::MatrixBase<D1>& v, const Eigen::MatrixBase<D2>& f) {
  using S = typename D1::Scalar;
  const Vector3<S> w = v.template head<3>();
  Force<S> out;
  out.template head<3>() = cross(w, f.template head<3>()) + cross(v.template tail<3>(), f.template tail<3>());
  out.template tail<3>() = cross(w, f.template tail<3>());
  return out;
}

}  // namespace stance
