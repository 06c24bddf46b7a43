#pragma once
/// Wrapping one straight segment over a torus, as OpenSim's WrapTorus::wrapLine does it
/// (docs/muscles.md#tori): the torus about z_W centred at Wo, the centre circle of its tube of
/// radius R_o (`outer_radius`) in z = 0, the tube's radius r (`inner_radius`). OpenSim finds a point
/// of the centre circle near the segment, puts there a cylinder of radius r along the circle's
/// tangent, 10 km long and constrained to the side facing the torus's axis (quadrant +x of the
/// cylinder's frame), and wraps the segment over that cylinder (wrap_cylinder.hpp). The path is a
/// wrap through the hole over the inner side of the tube.
///
/// Scalar-generic as wrap_cylinder.hpp: the search for the point of the circle iterates on double
/// and ends with one Newton step in S, which gives the autodiff scalar the root's derivative; the
/// rest is the cylinder's.

#include "stance/muscle/wrap_cylinder.hpp"
#include "stance/muscle/wrap_object.hpp"

#include <cmath>

namespace stance::muscle {

namespace detail {

/// OpenSim's residual for the point P + u n̂ of a line (n̂ unit) near the torus's centre circle of
/// radius R: c2 + 2u − 4R (c4 u + c3) / √(c4 u² + 2 c3 u + c5), with c2 = 2 P·n̂, c3 = P_xy·n̂_xy,
/// c4 = |n̂_xy|², c5 = |P_xy|². It is d/du of (ρ − 2R)² + z², ρ the point's distance from the axis:
/// OpenSim's factor 2 makes the root the point of the line nearest the circle of radius 2R, whose
/// azimuth it then takes (the points of a line in a plane through the axis all have one azimuth).
template <class S> struct CircleResidual {
  S c2, c3, c4, c5, R;
  S value(const S& u) const {
    using std::sqrt;
    return c2 + S(2) * u - S(4) * R * (c4 * u + c3) / sqrt(c4 * u * u + S(2) * c3 * u + c5);
  }
  S slope(const S& u) const {
    using std::sqrt;
    const S s2 = c4 * u * u + S(2) * c3 * u + c5;
    return S(2) - S(4) * R * (c4 * c5 - c3 * c3) / (s2 * sqrt(s2));
  }
};

/// The point of the line from `from` toward `to` that OpenSim's search finds from `from` (a root of
/// CircleResidual reached from u = 0): damped Newton on double (a step is halved until |residual|
/// decreases; at most 100 steps, until the step is below 1e-13 m), then one Newton step in S.
/// OpenSim uses MINPACK's lmdif to ftol = xtol = 1e-4 from the same start; both find the root
/// downhill from u = 0 where it is unique. Returns false where the residual is undefined (the line
/// meets the axis).
template <class S> bool circle_search(const Vector3<S>& from, const Vector3<S>& to, const S& R, Vector3<S>& point) {
  Vector3<S> n = to - from;
  normalize_or_zero(n);
  CircleResidual<S> f{S(2) * from.dot(n), from.x() * n.x() + from.y() * n.y(), n.x() * n.x() + n.y() * n.y(),
                      from.x() * from.x() + from.y() * from.y(), R};
  const CircleResidual<double> fd{scalar_value(f.c2), scalar_value(f.c3), scalar_value(f.c4), scalar_value(f.c5),
                                  scalar_value(R)};
  const auto defined = [&](double u) { return fd.c4 * u * u + 2.0 * fd.c3 * u + fd.c5 > 0.0; };
  double u = 0.0;
  if (!defined(u)) return false;
  double r = fd.value(u);
  for (int i = 0; i < 100; ++i) {
    const double slope = fd.slope(u);
    if (!(std::abs(slope) > 0.0)) break;
    double step = -r / slope;
    double next = u + step, rn = defined(next) ? fd.value(next) : r;
    for (int k = 0; k < 60 && !(std::abs(rn) < std::abs(r)); ++k) {
      step /= 2;
      next = u + step;
      rn = defined(next) ? fd.value(next) : r;
    }
    if (!(std::abs(rn) < std::abs(r))) break;
    u = next;
    r = rn;
    if (std::abs(step) < 1e-13) break;
  }
  const S us = S(u) - f.value(S(u)) / f.slope(S(u));
  point = from + us * n;
  return true;
}

}  // namespace detail

/// Wraps the segment from p1 to p2 (in the wrap frame W, m) over the torus of tube radius `inner`
/// and centre-circle radius `outer` about z_W, restricted to `quadrant`; `single_cord` and
/// `algorithm` are passed to wrap_cylinder. OpenSim's steps:
/// 1. From each end point, the point a of the segment's line found by circle_search (OpenSim's
///    residual, see detail::CircleResidual); of the two, the one whose distance from the centre
///    circle, √(|a|² + R_o² − 2 R_o ρ_a), is smaller — with a quadrant, the one whose coordinate is on
///    the active side (the smaller if both are; `NoWrap` if neither is).
/// 2. c, the point of the centre circle at a's azimuth, and the cylinder frame C at c: x_C toward the
///    axis (−ĉ), y_C = −z_W, z_C = x_C × y_C along the circle.
/// 3. wrap_cylinder of the segment in C (radius `inner`, length 10 km, quadrant +x); the tangent
///    points mapped back to W.
/// OpenSim reports every segment that reaches step 3 as `wrapped`, keeping the previous evaluation's
/// tangent points when the cylinder did not wrap; stance reports `Wrapped` when the cylinder wraps
/// and the cylinder's `NoWrap` or `InsideRadius` otherwise (docs/muscles.md#tori).
template <class S> SegmentWrap<S> wrap_torus(const Vector3<S>& p1, const Vector3<S>& p2, const S& inner, const S& outer,
                                             const WrapQuadrant& quadrant, bool single_cord,
                                             CylinderAlgorithm algorithm = CylinderAlgorithm::OpenSim45) {
  using std::sqrt;
  SegmentWrap<S> out;
  Vector3<S> a1, a2;
  if (!detail::circle_search<S>(p1, p2, outer, a1) || !detail::circle_search<S>(p2, p1, outer, a2)) return out;
  const auto distance = [&](const Vector3<S>& a) {
    const double rho = std::sqrt(scalar_value(a.x() * a.x() + a.y() * a.y())), Ro = scalar_value(outer);
    return std::sqrt(scalar_value(a.squaredNorm()) + Ro * Ro - 2.0 * Ro * rho);
  };
  const bool first_nearer = distance(a1) < distance(a2);
  bool use_first = first_nearer;
  if (quadrant.constrained()) {
    const bool on1 = wrap_sign(a1(quadrant.axis)) == quadrant.sign, on2 = wrap_sign(a2(quadrant.axis)) == quadrant.sign;
    if (!on1 && !on2) return out;
    use_first = on1 && on2 ? first_nearer : on1;
  }
  const Vector3<S>& a = use_first ? a1 : a2;
  const S rho = sqrt(a.x() * a.x() + a.y() * a.y());
  if (!(scalar_value(rho) > 0.0)) return out;
  // x_C = −ĉ (c = R_o (a_x, a_y, 0) / ρ), y_C = −z, z_C = x_C × y_C = (−ĉ_y, ĉ_x, 0).
  const Vector3<S> xc(-a.x() / rho, -a.y() / rho, S(0)), yc(S(0), S(0), S(-1)), zc = xc.cross(yc);
  // p_C = R_CW p_W + (R_o, 0, 0): the rows of R_CW are the cylinder's axes in W, and c maps to 0.
  const auto to_cylinder = [&](const Vector3<S>& p) { return Vector3<S>(xc.dot(p) + outer, yc.dot(p), zc.dot(p)); };
  const auto to_torus = [&](const Vector3<S>& p) { return Vector3<S>((p.x() - outer) * xc + p.y() * yc + p.z() * zc); };
  const SegmentWrap<S> cyl =
      wrap_cylinder<S>(to_cylinder(p1), to_cylinder(p2), inner, S(10000.0), WrapQuadrant{0, +1}, single_cord, algorithm);
  if (!cyl.wraps()) {
    out.action = cyl.action;
    return out;
  }
  out = cyl;
  out.action = WrapAction::Wrapped;
  out.r1_W = to_torus(cyl.r1_W);
  out.r2_W = to_torus(cyl.r2_W);
  return out;
}

}  // namespace stance::muscle
