#pragma once
/// Wrapping one straight segment over a cylinder, as OpenSim 4.5 and later do (WrapCylinder::wrapLine
/// and its spiral path; docs/muscles.md#wrapping gives the steps and what differs from older
/// versions). The cylinder's axis is z_W through Wo, its radius R and its length ℓ centred on Wo.
///
/// Scalar-generic: every decision (inside, crossing, quadrant sides, the candidate pair, the apex,
/// the slide, the cut at ±ℓ/2, the tangent adjustment) is taken on the values, and the geometry is
/// computed in S. For the autodiff scalar the result is therefore the derivative of the function
/// OpenSim computes with those decisions (and the number of adjustments) held: exact wherever they do
/// not change, which is everywhere but on the switching surfaces.

#include "stance/muscle/wrap_object.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

namespace stance::muscle {

namespace detail {

/// v ← v / ‖v‖ and ‖v‖, or v ← 0 and 0 for a zero vector (OpenSim's NormalizeOrZero / Mtx::Normalize).
template <class S> S normalize_or_zero(Vector3<S>& v) {
  using std::sqrt;
  const S n = sqrt(v.squaredNorm());
  if (scalar_value(n) > 0.0) {
    v /= n;
    return n;
  }
  v.setZero();
  return S(0);
}

/// The points of the lines P1P2 and P3P4 closest to each other (OpenSim's WrapMath::IntersectLines):
/// on12 = P1 + s (P2 − P1) and on34 = P3 + t (P4 − P3). Returns false, with NaN parameters and points,
/// when the lines are parallel (|d̂12 × d̂34|² ≤ 2e-13, OpenSim's ROUNDOFF_ERROR).
template <class S> bool closest_points_of_lines(const Vector3<S>& p1, const Vector3<S>& p2, const Vector3<S>& p3,
                                                const Vector3<S>& p4, Vector3<S>& on12, S& s, Vector3<S>& on34, S& t) {
  Vector3<S> d12 = p2 - p1, d34 = p4 - p3;
  const S n12 = normalize_or_zero(d12), n34 = normalize_or_zero(d34);
  const Vector3<S> c = d12.cross(d34);
  const S denom = c.squaredNorm();
  if (std::abs(scalar_value(denom)) <= 2e-13) {
    const S nan = S(std::numeric_limits<double>::quiet_NaN());
    s = t = nan;
    on12.setConstant(nan);
    on34.setConstant(nan);
    return false;
  }
  const Vector3<S> w = p3 - p1;
  // Rows (w, d12, c) and (w, d34, c): determinants a·(b × c) (Goldman 1990, intersection of two lines).
  const S t_unit = w.dot(d12.cross(c)) / denom;
  const S s_unit = w.dot(d34.cross(c)) / denom;
  on34 = p3 + t_unit * d34;
  on12 = p1 + s_unit * d12;
  s = s_unit / n12;
  t = t_unit / n34;
  return true;
}

/// The point r ← r + 1.5 (a − r) when the line from P to r and the spiral's first chord r→w differ in
/// their angle to z by more than 0.1°, a being the point of the vertical line through r closest to
/// the line Pw (OpenSim's _adjust_tangent_point). Returns whether r moved.
template <class S> bool adjust_tangent_point(const Vector3<S>& p, Vector3<S>& r, const Vector3<S>& w) {
  Vector3<S> pr = r - p, rw = w - r;
  normalize_or_zero(pr);
  normalize_or_zero(rw);
  const double alpha = std::acos(scalar_value(pr.z())), omega = std::acos(scalar_value(rw.z()));
  constexpr double kThreshold = 0.1 * 3.14159265358979323846 / 180.0;
  if (!(std::abs(alpha - omega) > kThreshold)) return false;
  const Vector3<S> pa(r.x(), r.y(), p.z()), wa(r.x(), r.y(), w.z());
  Vector3<S> on_pw, on_vertical;
  S s, t;
  closest_points_of_lines<S>(p, w, pa, wa, on_pw, s, on_vertical, t);
  r += S(1.5) * (on_vertical - r);
  return true;
}

/// r rotated about z by `angle` and moved `dz` along z.
template <class S> Vector3<S> turn_about_z(const Vector3<S>& r, const S& angle, const S& dz) {
  using std::cos;
  using std::sin;
  const S c = cos(angle), s = sin(angle);
  return Vector3<S>(c * r.x() - s * r.y(), s * r.x() + c * r.y(), r.z() + dz);
}

}  // namespace detail

/// Which OpenSim's cylinder wrap to reproduce. `OpenSim45`: OpenSim 4.5 and later (the default), as
/// described below. `OpenSim40`: the algorithm of OpenSim 4.0 (2018) and earlier, which produced the
/// MuscleAnalysis files bundled with the Rajagopal trial: the tangent points are always adjusted
/// (whatever the number of PathWraps), θ is the unsigned angle acos(u·v) (2π − θ on the long side)
/// and the spiral near r2 is taken from r1 as it was before the adjustment of that pass.
enum class CylinderAlgorithm { OpenSim45, OpenSim40 };

/// Wraps the segment from p1 to p2 (both in the wrap frame W, m) over the cylinder of `radius` and
/// `length` about z_W, restricted to `quadrant`. With `single_cord` (a path with one PathWrap, and
/// OpenSim's tools without visualization) the surface path is one helix between the tangent points as
/// found; otherwise r1 and r2 are moved along z until the line to each end point meets the 2 mm
/// spiral's first chord within 0.1° (at most 100 moves), as OpenSim does for paths with two or more
/// PathWraps. The surface length is √((Rθ)² + Δz²), θ = atan2((u × v)·z, u·v) between the radial
/// directions u, v of r1, r2 (2π − θ on the long side), Δz = (r2 − r1)·z. With
/// `CylinderAlgorithm::OpenSim40` the points are always moved, whatever `single_cord` says, and θ is
/// unsigned (see CylinderAlgorithm).
template <class S> SegmentWrap<S> wrap_cylinder(const Vector3<S>& p1, const Vector3<S>& p2, const S& radius, const S& length,
                                                const WrapQuadrant& quadrant, bool single_cord,
                                                CylinderAlgorithm algorithm = CylinderAlgorithm::OpenSim45) {
  using std::atan2;
  using std::sqrt;
  SegmentWrap<S> out;
  const S R = radius, R2 = radius * radius;
  const double r2v = scalar_value(R2);
  const auto axis_distance2 = [](const Vector3<S>& p) { return scalar_value(p.x() * p.x() + p.y() * p.y()); };
  if (axis_distance2(p1) < r2v || axis_distance2(p2) < r2v) {
    out.action = WrapAction::InsideRadius;
    return out;
  }

  // Closest points of the segment's line and the axis (its line, between the end caps' centres).
  const S half = length / S(2);
  Vector3<S> near12, near00;
  S t12, t00;
  detail::closest_points_of_lines<S>(p1, p2, Vector3<S>(S(0), S(0), -half), Vector3<S>(S(0), S(0), half), near12, t12, near00,
                                     t00);
  const bool crosses = scalar_value((near12 - near00).squaredNorm()) < r2v && scalar_value(t12) > 0.0 && scalar_value(t12) < 1.0;
  WrapAction action = WrapAction::Wrapped;
  const bool constrained = quadrant.constrained();
  if (!constrained) {
    if (!crosses) return out;
    action = WrapAction::MandatoryWrap;
  }

  // The two tangent candidates of each end point: in the plane z = p_z, the points of the circle whose
  // radius is perpendicular to the line to p.
  const auto candidates = [&](const Vector3<S>& p, Vector3<S>& foot, S& d, Vector3<S>& ra, Vector3<S>& rb) {
    foot = Vector3<S>(S(0), S(0), p.z());
    Vector3<S> v = p - foot;
    d = detail::normalize_or_zero(v);
    const S along = R * (R / d);
    const Vector3<S> base = foot + along * v;
    const S across = sqrt(R2 - along * along);
    const Vector3<S> u(-v.y(), v.x(), S(0));  // z × v
    ra = base + across * u;
    rb = base - across * u;
  };
  Vector3<S> p11, p22, r1a, r1b, r2a, r2b;
  S d1, d2;
  candidates(p1, p11, d1, r1a, r1b);
  candidates(p2, p22, d2, r2a, r2b);

  Vector3<S> r1, r2;
  bool far_side = false, long_wrap = false;
  if (constrained) {
    const int k = quadrant.axis, sg = quadrant.sign;
    if (wrap_sign(p1(k)) == sg || wrap_sign(p2(k)) == sg) {
      if (crosses) {
        action = WrapAction::MandatoryWrap;
      } else if (wrap_sign(p1(k)) != wrap_sign(p2(k)) && wrap_sign(near12(k)) != sg) {
        action = WrapAction::Wrapped;
      } else {
        return out;
      }
    }
    const auto angle = [](const Vector3<S>& a, const Vector3<S>& b) {
      return std::acos(scalar_value(a.dot(b)) / (scalar_value(a.norm()) * scalar_value(b.norm())));
    };
    const double alpha = angle(r1a - p11, r2b - p22), beta = angle(r1b - p11, r2a - p22);
    const bool a1 = wrap_sign(r1a(k)) == sg, b1 = wrap_sign(r1b(k)) == sg;
    const auto pick_ab = [&](bool far_if_alpha_larger) {  // r1a with r2b
      r1 = r1a;
      r2 = r2b;
      far_side = (alpha > beta) == far_if_alpha_larger;
    };
    const auto pick_ba = [&](bool far_if_alpha_larger) {  // r1b with r2a
      r1 = r1b;
      r2 = r2a;
      far_side = (alpha > beta) == far_if_alpha_larger;
    };
    if (a1 == b1 && (a1 || wrap_sign(r2a(k)) == sg)) {
      // Both r1 candidates on the same side: r2a's side decides (both off and neither r2 on: below).
      if (wrap_sign(r2a(k)) == sg)
        pick_ba(false);
      else
        pick_ab(true);
    } else if (a1 && !b1) {
      pick_ab(true);
    } else if (!a1 && b1) {
      pick_ba(false);
    } else if (wrap_sign(r2b(k)) == sg) {
      pick_ab(true);
    } else {
      // None of the four candidates is on the active side.
      if (alpha > beta) {
        r1 = r1a;
        r2 = r2b;
      } else {
        r1 = r1b;
        r2 = r2a;
      }
      far_side = true;
    }
    const Vector3<S> sum_path = (r1 - p1) + (r2 - p2), sum_radial = (r1 - p11) + (r2 - p22);
    long_wrap = scalar_value(sum_radial.dot(sum_path)) < 0.0;
  } else {
    Vector3<S> u1a = r1a - p11, u1b = r1b - p11, u2a = r2a - p22, u2b = r2b - p22;
    detail::normalize_or_zero(u1a);
    detail::normalize_or_zero(u1b);
    detail::normalize_or_zero(u2a);
    detail::normalize_or_zero(u2b);
    const double dot1 = scalar_value(u1a.dot(u2a)), dot2 = scalar_value(u1a.dot(u2b)), dot3 = scalar_value(u1b.dot(u2a)),
                 dot4 = scalar_value(u1b.dot(u2b));
    if (dot1 > dot2 && dot1 > dot3 && dot1 > dot4) {
      r1 = r1a;
      r2 = r2a;
    } else if (dot2 > dot3 && dot2 > dot4) {
      r1 = r1a;
      r2 = r2b;
    } else if (dot3 > dot4) {
      r1 = r1b;
      r2 = r2a;
    } else {
      r1 = r1b;
      r2 = r2b;
    }
  }

  // The apex: the point of the cylinder beside the segment's point that divides it as d1 : d2, on
  // the near side (the far one for a far-side wrap). r1 and r2 slide along z to the plane through
  // P1, P2 and the apex, each only if that brings it closer to the other end's axial position.
  const S ratio = d1 / (d1 + d2);
  const Vector3<S> mid = p1 + ratio * (p2 - p1);
  const Vector3<S> axis_point(S(0), S(0), mid.z());
  Vector3<S> l1 = p1 - axis_point, l2 = p2 - axis_point;
  detail::normalize_or_zero(l1);
  detail::normalize_or_zero(l2);
  Vector3<S> n = l1.cross(l2);
  detail::normalize_or_zero(n);
  Vector3<S> vert(-n.y(), n.x(), S(0));  // z × n; the other candidate is −vert
  detail::normalize_or_zero(vert);
  const Vector3<S> apex1 = axis_point + R * vert, apex2 = axis_point - R * vert;
  const bool first_nearer = scalar_value((mid - apex1).squaredNorm()) < scalar_value((mid - apex2).squaredNorm());
  const Vector3<S> apex = (first_nearer != far_side) ? apex1 : apex2;
  Vector3<S> a1 = p1 - apex, a2 = p2 - apex;
  detail::normalize_or_zero(a1);
  detail::normalize_or_zero(a2);
  Vector3<S> plane_n = a1.cross(a2);
  detail::normalize_or_zero(plane_n);
  const S plane_d = -p1.dot(plane_n);
  const auto slide = [&](Vector3<S>& r, const Vector3<S>& own_foot, const Vector3<S>& other_foot) {
    // The segment r ± 10 z against the plane (OpenSim's IntersectLineSegPlane, ε = 1e-5).
    const Vector3<S> lo = r - Vector3<S>(S(0), S(0), S(10));
    const S dot = S(20) * plane_n.z();
    if (std::abs(scalar_value(dot)) < 1e-5) return;
    const S t = (-plane_d - plane_n.dot(lo)) / dot;
    if (scalar_value(t) < -1e-5 || scalar_value(t) > 1.0 + 1e-5) return;
    const Vector3<S> hit = lo + Vector3<S>(S(0), S(0), S(20) * t);
    // The closest point to `hit` on the line through own_foot along other_foot (OpenSim passes the
    // other foot as the direction: ±z, or no direction when it is the origin).
    Vector3<S> dir = other_foot;
    const double dir_norm = scalar_value(dir.norm());
    Vector3<S> on_axis = own_foot;
    if (dir_norm > 0.0) {
      dir /= S(dir_norm);
      on_axis = own_foot + (hit - own_foot).dot(dir) * dir;
    }
    if (scalar_value((on_axis - other_foot).squaredNorm()) < scalar_value((own_foot - other_foot).squaredNorm())) r = hit;
  };
  slide(r1, p11, p22);
  slide(r2, p22, p11);

  const double halfv = scalar_value(half);
  const auto beyond = [halfv](const Vector3<S>& r) { return scalar_value(r.z()) < -halfv || scalar_value(r.z()) > halfv; };
  if (beyond(r1) && beyond(r2)) return out;

  // The spiral from r1 to r2.
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  const bool legacy = algorithm == CylinderAlgorithm::OpenSim40;
  if (legacy) single_cord = false;
  const double sense = long_wrap ? -1.0 : 1.0;
  S theta = S(0), dz = S(0), surface = S(0);
  for (int iterations = 0;; ++iterations) {
    dz = r2.z() - r1.z();
    const S ux = r1.x(), uy = r1.y(), vx = r2.x(), vy = r2.y();
    const S cross_z = ux * vy - uy * vx, dot = ux * vx + uy * vy;
    // The spiral turns from u to v about +z by `turn` (OpenSim 4.0: about the unit u × v, which is
    // ±z, by the unsigned angle; the same rotation).
    S turn;
    if (legacy) {
      theta = atan2(sqrt(cross_z * cross_z), dot);  // acos(u·v / (|u||v|)), with its derivative where it is finite
      if (long_wrap) theta = S(kTwoPi) - theta;
      turn = (scalar_value(cross_z) >= 0.0 ? S(sense) : S(-sense)) * theta;
    } else {
      theta = atan2(cross_z, dot);
      if (long_wrap) theta = S(kTwoPi) - theta;
      turn = S(sense) * theta;
    }
    surface = sqrt(R * theta * R * theta + dz * dz);
    if (single_cord) break;
    const int segments = static_cast<int>(scalar_value(surface) / 0.002);
    if (segments < 2 || iterations >= 100) break;
    const S t = S(1) / S(segments);
    const Vector3<S> r1_before = r1;
    const Vector3<S> w1 = detail::turn_about_z<S>(r1, t * turn, t * dz);
    const bool moved1 = detail::adjust_tangent_point<S>(p1, r1, w1);
    // OpenSim 4.5 takes the point near r2 from the spiral through the r1 just moved; 4.0 from the
    // spiral of this pass.
    const Vector3<S> w2 = detail::turn_about_z<S>(legacy ? r1_before : r1, (S(1) - t) * turn, (S(1) - t) * dz);
    const bool moved2 = detail::adjust_tangent_point<S>(p2, r2, w2);
    if (!moved1 && !moved2) break;
    out.adjustments = iterations + 1;
  }
  out.action = action;
  out.r1_W = r1;
  out.r2_W = r2;
  out.surface_length = surface;
  return out;
}

}  // namespace stance::muscle
