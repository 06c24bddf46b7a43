#pragma once
/// Wrapping one straight segment over an ellipsoid, as OpenSim's WrapEllipsoid::wrapLine does it
/// (docs/muscles.md#ellipsoids): the ellipsoid (x/a)² + (y/b)² + (z/c)² = 1 centred at Wo with its
/// semi-axes along x_W, y_W, z_W. The path lies in one plane through P1 and P2, chosen through a
/// point c1 of the surface near the chord (the `method`); the tangent points are where the lines
/// from P1 and P2 touch the plane's section of the ellipsoid, and the surface path is that
/// section's arc, measured as OpenSim measures it (a polyline of about 1 mm chords).
///
/// Scalar-generic as wrap_sphere.hpp: decisions on values, geometry in S. The closest-point
/// searches iterate on double (Eberly 1994's Newton iteration, as OpenSim) and then take one Newton
/// step in S from the converged root, which gives the autodiff scalar the derivative of the root
/// (implicit function theorem); the tangent points are in closed form (the polar construction).

#include "stance/muscle/wrap_cylinder.hpp"
#include "stance/muscle/wrap_object.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>

namespace stance::muscle {

/// OpenSim's PathWrap `method`, which only ellipsoids use: how the plane of the wrap is chosen.
/// `Hybrid` (the default) blends the axial and the fan constructions by how parallel the segment is
/// to an axis; `Axial` takes the section by the coordinate plane most perpendicular to the segment;
/// `Midpoint` takes the surface point closest to the midpoint of the chord inside the ellipsoid.
enum class EllipsoidMethod { Hybrid, Midpoint, Axial };

/// The method as OpenSim spells it: hybrid, midpoint or axial (lower case, capitalized or upper
/// case), and "" or "Unassigned" for the default (hybrid); false for any other text.
inline bool parse_ellipsoid_method(const std::string& text, EllipsoidMethod& out) {
  if (text.empty() || text == "Unassigned" || text == "hybrid" || text == "Hybrid" || text == "HYBRID") {
    out = EllipsoidMethod::Hybrid;
  } else if (text == "midpoint" || text == "Midpoint" || text == "MIDPOINT") {
    out = EllipsoidMethod::Midpoint;
  } else if (text == "axial" || text == "Axial" || text == "AXIAL") {
    out = EllipsoidMethod::Axial;
  } else {
    return false;
  }
  return true;
}

namespace detail {

/// OpenSim's EQUAL_WITHIN_ERROR(0, x): |x| ≤ 2e-13.
inline bool near_zero(double x) { return std::abs(x) <= 2e-13; }

/// The point (x, y) of the ellipse (x/a)² + (y/b)² = 1 closest to (u, v) (Eberly 1994; OpenSim's
/// closestPointToEllipse, with its closed forms for points within 2e-13 of an axis). The root t of
/// the quartic is found on double (Newton, at most 64 steps, until |f| < 1e-9) and refined by one
/// Newton step in S.
template <class S> void closest_on_ellipse(double a, double b, const S& u, const S& v, S& x, S& y) {
  using std::abs;
  using std::sqrt;
  const double a2 = a * a, b2 = b * b, uv = scalar_value(u), vv = scalar_value(v);
  const bool near_x = near_zero(uv), near_y = near_zero(vv);
  if (near_x && near_y) {
    if (a < b) {
      x = S(uv < 0.0 ? -a : a);
      y = v;
    } else {
      x = u;
      y = S(vv < 0.0 ? -b : b);
    }
    return;
  }
  if (near_x) {
    if (a >= b || std::abs(vv) >= b - a2 / b) {
      x = u;
      y = S(vv >= 0.0 ? b : -b);
    } else {
      y = S(b2) * v / S(b2 - a2);
      const S ydb = y / S(b);
      x = S(a) * sqrt(abs(S(1) - ydb * ydb));
    }
    return;
  }
  if (near_y) {
    if (b >= a || std::abs(uv) >= a - b2 / a) {
      x = S(uv >= 0.0 ? a : -a);
      y = v;
    } else {
      x = S(a2) * u / S(a2 - b2);
      const S xda = x / S(a);
      y = S(b) * sqrt(abs(S(1) - xda * xda));
    }
    return;
  }
  const double a2u2 = a2 * uv * uv, b2v2 = b2 * vv * vv;
  double t = (uv / a) * (uv / a) + (vv / b) * (vv / b) < 1.0 ? 0.0 : std::max(a, b) * std::sqrt(uv * uv + vv * vv);
  for (int i = 0; i < 64; ++i) {
    const double P = t + a2, Q = t + b2;
    const double f = P * P * Q * Q - a2u2 * Q * Q - b2v2 * P * P;
    if (std::abs(f) < 1e-9) break;
    t -= f / (2.0 * (P * Q * (P + Q) - a2u2 * Q - b2v2 * P));
  }
  const S P = S(t + a2), Q = S(t + b2);
  const S A2U2 = S(a2) * u * u, B2V2 = S(b2) * v * v;
  const S f = P * P * Q * Q - A2U2 * Q * Q - B2V2 * P * P;
  const S fp = S(2) * (P * Q * (P + Q) - A2U2 * Q - B2V2 * P);
  const S ts = S(t) - f / fp;
  x = S(a2) * u / (ts + S(a2));
  y = S(b2) * v / (ts + S(b2));
}

/// The point of the ellipsoid with semi-axes `axes` closest to p (Eberly 1994; OpenSim's
/// findClosestPoint). `plane_axis` 0, 1 or 2 reduces the problem to the section x_k = p_k (the
/// ellipse of the other two axes); −1 does so for the coordinate plane p is within 2e-13 of (the
/// narrowest section if several), and otherwise solves the sextic for t on double (Newton from
/// OpenSim's initial guess, at most 64 steps, until |f| < 1e-9), refined by one Newton step in S.
/// Where OpenSim's iteration does not converge in 64 steps it returns no point; stance returns the
/// last iterate's.
template <class S> Vector3<S> closest_on_ellipsoid(const Eigen::Vector3d& axes, const Vector3<S>& p, int plane_axis = -1) {
  const double a = axes(0), b = axes(1), c = axes(2);
  if (plane_axis < 0) {
    double narrowest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (!near_zero(scalar_value(p(i)))) continue;
      const double sum = axes.sum() - axes(i);
      if (sum < narrowest) {
        plane_axis = i;
        narrowest = sum;
      }
    }
  }
  Vector3<S> out = p;
  if (plane_axis == 0) {
    closest_on_ellipse<S>(b, c, p(1), p(2), out(1), out(2));
    return out;
  }
  if (plane_axis == 1) {
    closest_on_ellipse<S>(c, a, p(2), p(0), out(2), out(0));
    return out;
  }
  if (plane_axis == 2) {
    closest_on_ellipse<S>(a, b, p(0), p(1), out(0), out(1));
    return out;
  }
  const double u = scalar_value(p(0)), v = scalar_value(p(1)), w = scalar_value(p(2));
  const double a2 = a * a, b2 = b * b, c2 = c * c;
  const double a2u2 = a2 * u * u, b2v2 = b2 * v * v, c2w2 = c2 * w * w;
  double t =
      (u / a) * (u / a) + (v / b) * (v / b) + (w / c) * (w / c) < 1.0 ? 0.0 : axes.maxCoeff() * std::sqrt(u * u + v * v + w * w);
  for (int i = 0; i < 64; ++i) {
    const double P = t + a2, Q = t + b2, R = t + c2;
    const double f = P * P * Q * Q * R * R - a2u2 * Q * Q * R * R - b2v2 * P * P * R * R - c2w2 * P * P * Q * Q;
    if (std::abs(f) < 1e-9) break;
    const double fp =
        2.0 * (P * Q * R * (Q * R + P * R + P * Q) - a2u2 * Q * R * (Q + R) - b2v2 * P * R * (P + R) - c2w2 * P * Q * (P + Q));
    t -= f / fp;
  }
  const S P = S(t + a2), Q = S(t + b2), R = S(t + c2);
  const S A = S(a2) * p(0) * p(0), B = S(b2) * p(1) * p(1), C = S(c2) * p(2) * p(2);
  const S f = P * P * Q * Q * R * R - A * Q * Q * R * R - B * P * P * R * R - C * P * P * Q * Q;
  const S fp = S(2) * (P * Q * R * (Q * R + P * R + P * Q) - A * Q * R * (Q + R) - B * P * R * (P + R) - C * P * Q * (P + Q));
  const S ts = S(t) - f / fp;
  out(0) = S(a2) * p(0) / (ts + S(a2));
  out(1) = S(b2) * p(1) / (ts + S(b2));
  out(2) = S(c2) * p(2) / (ts + S(c2));
  return out;
}

/// The two points r of the ellipsoid x·A x = 1 (A = diag(1/axes²)) in the plane n·x = d whose
/// tangent to the plane's section passes through p (a point of the plane outside the ellipsoid):
/// the section's points on the polar plane x·A p = 1 of p, in closed form. Returns false when the
/// polar plane is parallel to the plane or misses the section (no tangent).
template <class S> bool section_tangent_points(const Eigen::Vector3d& axes, const Vector3<S>& n, const S& d, const Vector3<S>& p,
                                               Vector3<S>& ra, Vector3<S>& rb) {
  using std::sqrt;
  const Vector3<S> inv(S(1.0 / (axes(0) * axes(0))), S(1.0 / (axes(1) * axes(1))), S(1.0 / (axes(2) * axes(2))));
  const Vector3<S> Ap = inv.cwiseProduct(p);
  // x0 = α n + β Ap on both planes: n·x0 = d, Ap·x0 = 1.
  const S nn = n.dot(n), na = n.dot(Ap), aa = Ap.dot(Ap);
  const S det = nn * aa - na * na;
  if (!(scalar_value(det) > 1e-24 * scalar_value(nn * aa))) return false;
  const S alpha = (d * aa - na) / det, beta = (nn - d * na) / det;
  const Vector3<S> x0 = alpha * n + beta * Ap;
  const Vector3<S> dir = n.cross(Ap);
  // (x0 + s dir)·A (x0 + s dir) = 1.
  const Vector3<S> Ad = inv.cwiseProduct(dir);
  const S qa = dir.dot(Ad), qb = S(2) * x0.dot(Ad), qc = x0.dot(inv.cwiseProduct(x0)) - S(1);
  const S disc = qb * qb - S(4) * qa * qc;
  if (!(scalar_value(disc) >= 0.0)) return false;
  const S root = sqrt(disc);
  ra = x0 + ((-qb + root) / (S(2) * qa)) * dir;
  rb = x0 + ((-qb - root) / (S(2) * qa)) * dir;
  return true;
}

/// OpenSim's CalcDistanceOnEllipsoid (in the scaled frame): the section of the ellipsoid by the
/// plane n·x = −n4 from r1 to r2, sampled by rays from the point a0 where the plane meets the
/// coordinate axis most normal to it, at N + 1 points equally spaced in the rays' angle (the short
/// way, or the long way for a far-side wrap); N = ⌊|r1 − r2| / 1 mm⌋ capped at 499, from the
/// unscaled chord. Returns the polyline's length (scaled) and the second and next-to-last points
/// (w1, w2; r2 and r1 when N < 2, and the chord when it is shorter than 1 mm). `N_out` is N (0 for
/// the chord).
template <class S> S ellipsoid_surface_polyline(const Eigen::Vector3d& axes, const Vector3<S>& r1, const Vector3<S>& r2,
                                                const Vector3<S>& n, const S& n4, bool far_side, double factor, Vector3<S>& w1,
                                                Vector3<S>& w2, int& N_out) {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  constexpr double kSegment = 0.001, kTwoPi = 2.0 * 3.14159265358979323846;
  const double chord = scalar_value((r1 - r2).norm()) / factor;
  N_out = 0;
  w1 = r2;
  w2 = r1;
  if (chord < kSegment) return sqrt((r1 - r2).squaredNorm());
  int N = static_cast<int>(chord / kSegment);
  if (N > 499) N = 499;
  N_out = N;
  int imax = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(scalar_value(n(i))) > std::abs(scalar_value(n(imax)))) imax = i;
  Vector3<S> a0 = Vector3<S>::Zero();
  a0(imax) = -n4 / n(imax);
  Vector3<S> ar1 = r1 - a0, ar2 = r2 - a0;
  normalize_or_zero(ar1);
  normalize_or_zero(ar2);
  Vector3<S> vz = ar1.cross(ar2);
  // acos(ar1·ar2) through atan2: the same angle, with a finite derivative at 0 and π.
  const S phi0 = atan2(sqrt(vz.squaredNorm()), ar1.dot(ar2));
  normalize_or_zero(vz);
  const Vector3<S> vy = vz.cross(ar1);
  const S dphi = far_side ? S(-(S(kTwoPi) - phi0) / S(N)) : S(phi0 / S(N));
  const Vector3<S> inv(S(1.0 / axes(0)), S(1.0 / axes(1)), S(1.0 / axes(2)));
  const Vector3<S> f2 = a0.cwiseProduct(inv);
  const S cc = f2.dot(f2) - S(1);
  S length = S(0);
  Vector3<S> previous = r1;
  for (int i = 1; i < N; ++i) {
    const S phi = S(i) * dphi;
    const Vector3<S> ray = cos(phi) * ar1 + sin(phi) * vy;
    const Vector3<S> f1 = ray.cwiseProduct(inv);
    const S aa = f1.dot(f1), bb = S(2) * f1.dot(f2);
    const S reach = (-bb + sqrt(bb * bb - S(4) * aa * cc)) / (S(2) * aa);
    const Vector3<S> s = a0 + reach * ray;
    if (i == 1) w1 = s;
    if (i == N - 1) w2 = s;
    length += sqrt((s - previous).squaredNorm());
    previous = s;
  }
  length += sqrt((r2 - previous).squaredNorm());
  return length;
}

}  // namespace detail

/// Wraps the segment from p1 to p2 (in the wrap frame W, m) over the ellipsoid of semi-axes `axes`
/// at Wo, restricted to `quadrant`, the plane chosen by `method`; OpenSim's steps, in coordinates
/// scaled by 3 / (a + b + c) as OpenSim scales them (its tolerances below are in those units):
/// - `InsideRadius` if an end point is inside ((p/a)² + … − 1 < −1e-4); `NoWrap` if P1 and P2 are
///   in the same direction from the centre (1 − p̂1·p̂2 < 1e-4) or unless the segment pierces the
///   ellipsoid (both intersections of its line strictly between P1 and P2);
/// - otherwise the segment is `MandatoryWrap` (OpenSim's ellipsoid reports no other wrap) and:
///   1. c1, a surface point beside the chord r1r2 inside the ellipsoid (the two intersections):
///      *axial*, the point of the section by the coordinate plane x_k = 0 most perpendicular to the
///      segment closest to where the chord crosses it; *midpoint*, the surface point closest to the
///      chord's midpoint; *hybrid*, the axial point when |d̂_k| > 0.9, the fan's (the direction of
///      the sum of the unit vectors from 298 points of the chord to their closest surface points,
///      from the midpoint, projected) when |d̂_k| ≤ 0.7073, and a blend in between, the axial one
///      faded out where the chord crosses x_k = 0 within 0.3 of its ends or beyond;
///   2. with a quadrant, a c1 on the wrong side is mirrored to the active side (and, where the fan
///      took part, moved toward the plane by the fan's weight and projected back);
///   3. the plane through P1, P2 and c1; the tangent points r1, r2 from P1, P2 to its section, on
///      c1's side of the line P1P2 (OpenSim iterates from c1 toward them; an end point on the
///      surface, within 1e-4, is its own tangent point; with *axial* and a chord crossing x_k = 0
///      outside the ellipsoid OpenSim starts from the intersections, and stance takes the tangent
///      point nearest each);
///   4. the surface length, the section's arc measured as ellipsoid_surface_polyline does; with a
///      quadrant, a path whose first or last surface chord turns back toward its end point goes
///      round the far side instead.
/// The tangent points are exact where OpenSim stops its iteration at a residual of 1e-4 (scaled
/// units), and the closest points converge further than OpenSim's |f| < 1e-9; the length is
/// otherwise OpenSim's.
template <class S> SegmentWrap<S> wrap_ellipsoid(const Vector3<S>& p1_W, const Vector3<S>& p2_W, const Eigen::Vector3d& axes_m,
                                                 const WrapQuadrant& quadrant, EllipsoidMethod method = EllipsoidMethod::Hybrid) {
  using std::abs;
  using std::sqrt;
  constexpr double kBlendMin = 0.7073, kBlendMax = 0.9, kBoundaryBlend = 0.3;
  constexpr int kFanSamples = 300;
  SegmentWrap<S> out;
  const double factor = 3.0 / axes_m.sum();
  const Eigen::Vector3d a = axes_m * factor;
  const Vector3<S> p1 = p1_W * S(factor), p2 = p2_W * S(factor);
  const auto level = [&](const Vector3<S>& p) {
    double e = -1.0;
    for (int i = 0; i < 3; ++i) e += (scalar_value(p(i)) / a(i)) * (scalar_value(p(i)) / a(i));
    return e;
  };
  const double p1e = level(p1), p2e = level(p2);
  if (p1e < -0.0001 || p2e < -0.0001) {
    out.action = WrapAction::InsideRadius;
    return out;
  }
  const Vector3<S> d = p1 - p2;  // P2 → P1
  {
    Vector3<S> u1 = p1, u2 = p2;
    detail::normalize_or_zero(u1);
    detail::normalize_or_zero(u2);
    if (std::abs(scalar_value(u1.dot(u2)) - 1.0) < 0.0001) return out;
  }
  // The line P2 + l (P1 − P2) against the ellipsoid.
  const Vector3<S> inv(S(1.0 / a(0)), S(1.0 / a(1)), S(1.0 / a(2)));
  const Vector3<S> f1 = d.cwiseProduct(inv), f2 = p2.cwiseProduct(inv);
  const S qa = f1.dot(f1), qb = S(2) * f1.dot(f2), qc = f2.dot(f2) - S(1);
  const S disc = qb * qb - S(4) * qa * qc;
  if (scalar_value(disc) < 0.0) return out;
  const S l1 = (-qb + sqrt(disc)) / (S(2) * qa), l2 = (-qb - sqrt(disc)) / (S(2) * qa);
  const double l1v = scalar_value(l1), l2v = scalar_value(l2);
  if (!(0.0 < l1v && l1v < 1.0) || !(0.0 < l2v && l2v < 1.0)) return out;
  const Vector3<S> x1 = p2 + l1 * d, x2 = p2 + l2 * d;  // the chord's ends, x1 nearer P1
  const Vector3<S> chord = x2 - x1;

  // 1. c1.
  Vector3<S> dir = d;
  detail::normalize_or_zero(dir);
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(scalar_value(dir(i))) > std::abs(scalar_value(dir(k)))) k = i;
  S mu = abs(dir(k));
  const S tk = -x1(k) / chord(k);  // where the chord crosses x_k = 0
  const double tkv = scalar_value(tk);
  Vector3<S> c1 = Vector3<S>::Zero();
  double fan_weight = -std::numeric_limits<double>::infinity();  // OpenSim's "not set"
  if (method == EllipsoidMethod::Midpoint) {
    c1 = detail::closest_on_ellipsoid<S>(a, Vector3<S>(x1 + S(0.5) * chord));
  } else {
    if (method == EllipsoidMethod::Hybrid && scalar_value(mu) > kBlendMin) {
      S s = S(1);
      if (tkv < 0.0 || tkv > 1.0)
        s = S(0);
      else if (tkv < kBoundaryBlend)
        s = tk / S(kBoundaryBlend);
      else if (tkv > 1.0 - kBoundaryBlend)
        s = (S(1) - tk) / S(kBoundaryBlend);
      if (scalar_value(s) < 1.0) mu = S(kBlendMin) + s * (mu - S(kBlendMin));
    }
    if (method == EllipsoidMethod::Axial || scalar_value(mu) > kBlendMin)
      c1 = detail::closest_on_ellipsoid<S>(a, Vector3<S>(x1 + tk * chord), k);
    if (method == EllipsoidMethod::Hybrid && scalar_value(mu) < kBlendMax) {
      Vector3<S> sum = Vector3<S>::Zero();
      for (int i = 1; i < kFanSamples - 1; ++i) {
        const Vector3<S> sv = x1 + S(static_cast<double>(i) / kFanSamples) * chord;
        Vector3<S> blade = detail::closest_on_ellipsoid<S>(a, sv) - sv;
        detail::normalize_or_zero(blade);
        sum += blade;
      }
      detail::normalize_or_zero(sum);
      const Vector3<S> fan_point = x1 + S(0.5) * chord + sum;
      if (scalar_value(mu) <= kBlendMin) {
        c1 = detail::closest_on_ellipsoid<S>(a, fan_point);
        fan_weight = 1.0;
      } else {
        const S w = (mu - S(kBlendMin)) / S(kBlendMax - kBlendMin);
        const Vector3<S> fan_c1 = detail::closest_on_ellipsoid<S>(a, fan_point);
        c1 = detail::closest_on_ellipsoid<S>(a, Vector3<S>(w * c1 + (S(1) - w) * fan_c1));
        fan_weight = 1.0 - scalar_value(w);
      }
    }
  }
  // The tangent search's start: c1, or with `axial` and the crossing outside the chord the chord's ends.
  const bool from_c1 = method != EllipsoidMethod::Axial || (tkv > 0.0 && tkv < 1.0);

  // 2. The quadrant.
  Vector3<S> start = c1;
  const bool mirrored = quadrant.constrained() && wrap_sign(c1(quadrant.axis)) != quadrant.sign;
  if (mirrored) {
    const int q = quadrant.axis;
    c1(q) = -c1(q);
    start = c1;
    // OpenSim sets the weight when the fan did not, by a test that is never true (−∞ − (−∞) is NaN):
    // the weight stays unset, and a mirrored axial c1 is kept as it is.
    if (fan_weight > 1.0) fan_weight = 1.0;
    if (fan_weight > 0.0) {
      c1(q) = c1(q) - S(fan_weight) * c1(q);
      c1 = detail::closest_on_ellipsoid<S>(a, Vector3<S>(c1));
    }
  }
  const bool use_start = from_c1 || mirrored;  // OpenSim restarts from the mirrored c1

  // 3. The plane and the tangent points.
  Vector3<S> n = d.cross(p1 - c1);
  detail::normalize_or_zero(n);
  const S n4 = -n.dot(c1);
  const auto tangent = [&](const Vector3<S>& p, double pe, const Vector3<S>& from_point) {
    if (std::abs(pe) < 0.0001) return p;
    Vector3<S> ra, rb;
    if (!detail::section_tangent_points<S>(a, n, S(-n4), p, ra, rb)) return from_point;
    if (use_start) {
      // The candidate on the start point's side of the line P1P2 in the plane.
      const double side = scalar_value((from_point - p1).cross(d).dot(n));
      const double side_a = scalar_value((ra - p1).cross(d).dot(n));
      return (side_a > 0.0) == (side > 0.0) ? ra : rb;
    }
    return scalar_value((ra - from_point).squaredNorm()) <= scalar_value((rb - from_point).squaredNorm()) ? ra : rb;
  };
  const Vector3<S> r1 = tangent(p1, p1e, use_start ? start : x1);
  const Vector3<S> r2 = tangent(p2, p2e, use_start ? start : x2);

  // 4. The surface length.
  bool far_side = false;
  Vector3<S> w1, w2;
  int N = 0;
  S length = detail::ellipsoid_surface_polyline<S>(a, r1, r2, n, n4, far_side, factor, w1, w2, N);
  if (quadrant.constrained() && N >= 2) {
    Vector3<S> r1p1 = p1 - r1, r1w1 = w1 - r1, r2p2 = p2 - r2, r2w2 = w2 - r2;
    detail::normalize_or_zero(r1p1);
    detail::normalize_or_zero(r1w1);
    detail::normalize_or_zero(r2p2);
    detail::normalize_or_zero(r2w2);
    if (scalar_value(r1p1.dot(r1w1)) > 0.0 || scalar_value(r2p2.dot(r2w2)) > 0.0) {
      far_side = true;
      length = detail::ellipsoid_surface_polyline<S>(a, r1, r2, n, n4, far_side, factor, w1, w2, N);
    }
  }
  out.action = WrapAction::MandatoryWrap;
  out.r1_W = r1 / S(factor);
  out.r2_W = r2 / S(factor);
  out.surface_length = length / S(factor);
  return out;
}

}  // namespace stance::muscle
