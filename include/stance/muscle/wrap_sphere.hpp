#pragma once
/// Wrapping one straight segment over a sphere, as OpenSim's WrapSphere::wrapLine does it
/// (docs/muscles.md#spheres): the sphere of radius R centred at Wo, the path a great-circle arc
/// between two tangent points in the plane through P1, P2 and the centre. Scalar-generic as
/// wrap_cylinder.hpp: decisions on values, geometry in S.

#include "stance/muscle/wrap_cylinder.hpp"
#include "stance/muscle/wrap_object.hpp"

#include <Eigen/Geometry>

#include <cmath>

namespace stance::muscle {

/// Wraps the segment from p1 to p2 (in the wrap frame W, m) over the sphere of `radius` at Wo,
/// restricted to `quadrant`:
/// - `InsideRadius` if an end point is inside the sphere; `NoWrap` unless the segment pierces the
///   sphere (both intersections of its line strictly between P1 and P2);
/// - the tangent points are the two candidates from each end point in the plane through P1, P2 and
///   the centre whose radial directions are closest; with a quadrant, OpenSim's side rules (which
///   can make the segment `MandatoryWrap`, keep it `Wrapped`, or refuse it);
/// - the surface length is R·acos(r̂1·r̂2), and R (2π − acos(r̂1·r̂2)) for a far-side wrap, where
///   OpenSim stores the negative of that (docs/muscles.md#spheres).
/// A segment whose line passes within 1e-5 (in direction) of the centre has no plane: OpenSim then
/// reuses the previous frame's tangent points, which stance does not keep; it returns `NoWrap` with
/// `adjustments` = −1 to say so.
template <class S>
SegmentWrap<S> wrap_sphere(const Vector3<S>& p1, const Vector3<S>& p2, const S& radius, const WrapQuadrant& quadrant) {
  using std::acos;
  using std::asin;
  using std::cos;
  using std::sqrt;
  SegmentWrap<S> out;
  const S R = radius;
  const double rv = scalar_value(R);
  if (scalar_value(p1.norm()) < rv || scalar_value(p2.norm()) < rv) {
    out.action = WrapAction::InsideRadius;
    return out;
  }
  // The line P2 + l (P1 − P2) against the sphere: a l² + b l + c = 0.
  const Vector3<S> d = p1 - p2;
  const S a = d.dot(d), b = S(2) * p2.dot(d), c = p2.dot(p2) - R * R;
  const S disc = b * b - S(4) * a * c;
  if (scalar_value(disc) < 0.0) return out;
  const double l1 = scalar_value((-b + sqrt(disc)) / (S(2) * a)), l2 = scalar_value((-b - sqrt(disc)) / (S(2) * a));
  if (!(0.0 < l1 && l1 < 1.0) || !(0.0 < l2 && l2 < 1.0) || l1 < l2) return out;

  Vector3<S> dir = d;  // P2 → P1
  detail::normalize_or_zero(dir);
  Vector3<S> n2 = p2;
  detail::normalize_or_zero(n2);
  Vector3<S> n = dir.cross(n2);
  if (scalar_value(n.norm()) < 1e-5) {
    out.adjustments = -1;
    return out;
  }
  detail::normalize_or_zero(n);
  // The tangent candidates of an end point P at distance ρ: in the plane, at angle ±asin(R/ρ) from
  // the direction to the centre, √(ρ² − R²) from P.
  const auto candidates = [&](const Vector3<S>& p, Vector3<S>& ra, Vector3<S>& rb) {
    Vector3<S> y = -p;
    detail::normalize_or_zero(y);
    const Vector3<S> z = n.cross(y);
    const S rho = sqrt(p.squaredNorm());
    const S alpha = asin(R / rho);
    const S reach = rho * cos(alpha);
    const S ca = cos(alpha), sa = R / rho;
    ra = p + reach * (ca * y - sa * z);
    rb = p + reach * (ca * y + sa * z);
  };
  Vector3<S> r1a, r1b, r2a, r2b;
  candidates(p1, r1a, r1b);
  candidates(p2, r2a, r2b);
  Vector3<S> u1a = r1a, u1b = r1b, u2a = r2a, u2b = r2b;
  detail::normalize_or_zero(u1a);
  detail::normalize_or_zero(u1b);
  detail::normalize_or_zero(u2a);
  detail::normalize_or_zero(u2b);
  const double j1 = scalar_value(u1a.dot(u2a)), j2 = scalar_value(u1a.dot(u2b)), j3 = scalar_value(u1b.dot(u2a)),
               j4 = scalar_value(u1b.dot(u2b));
  Vector3<S> r1, r2, o1, o2;  // the chosen pair and the other candidates
  if (j1 > j2 && j1 > j3 && j1 > j4) {
    r1 = r1a, r2 = r2a, o1 = r1b, o2 = r2b;
  } else if (j2 > j3 && j2 > j4) {
    r1 = r1a, r2 = r2b, o1 = r1b, o2 = r2a;
  } else if (j3 > j4) {
    r1 = r1b, r2 = r2a, o1 = r1a, o2 = r2b;
  } else {
    r1 = r1b, r2 = r2b, o1 = r1a, o2 = r2a;
  }

  WrapAction action = WrapAction::Wrapped;
  bool far_side = false;
  if (quadrant.constrained()) {
    const int k = quadrant.axis, sg = quadrant.sign;
    if (wrap_sign(p1(k)) == sg || wrap_sign(p2(k)) == sg) {
      // The point of the line nearest the centre, and its distance from P1 toward P2 (m: OpenSim
      // compares it with (0, 1) as if it were a fraction of the segment).
      const S t = -p1.dot(dir);
      const Vector3<S> nearest = p1 + t * dir;
      const double along = -scalar_value(t);
      if (scalar_value(nearest.squaredNorm()) < rv * rv && along > 0.0 && along < 1.0) {
        action = WrapAction::MandatoryWrap;
      } else if (wrap_sign(p1(k)) != wrap_sign(p2(k)) && wrap_sign(nearest(k)) != sg) {
        action = WrapAction::Wrapped;
      } else {
        return out;
      }
    }
    if (wrap_sign(p1(k)) != sg || wrap_sign(p2(k)) != sg) {
      Vector3<S> toward = -p1 - p2;
      detail::normalize_or_zero(toward);
      if (scalar_value(u1a.dot(toward)) > scalar_value(u1b.dot(toward))) {
        r1 = r1a, o1 = r1b;
      } else {
        r1 = r1b, o1 = r1a;
      }
      if (scalar_value(u2a.dot(toward)) > scalar_value(u2b.dot(toward))) {
        r2 = r2a, o2 = r2b;
      } else {
        r2 = r2b, o2 = r2a;
      }
      Vector3<S> sum = (r1 - p1) + (r2 - p2);
      detail::normalize_or_zero(sum);
      if (scalar_value(sum(k)) * sg < 0.0) {
        r1 = o1;
        r2 = o2;
      }
      const Vector3<S> sum_path = (r1 - p1) + (r2 - p2), sum_radial = r1 + r2;
      far_side = scalar_value(sum_radial.dot(sum_path)) < 0.0;
    }
  }
  Vector3<S> n1 = r1, nn2 = r2;
  detail::normalize_or_zero(n1);
  detail::normalize_or_zero(nn2);
  // acos(n1·n2) through atan2 (the same angle, with a finite derivative at 0 and π).
  using std::atan2;
  S angle = atan2(sqrt(n1.cross(nn2).squaredNorm()), n1.dot(nn2));
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  if (far_side) angle = S(kTwoPi) - angle;
  out.action = action;
  out.r1_W = r1;
  out.r2_W = r2;
  out.surface_length = R * angle;
  return out;
}

}  // namespace stance::muscle
