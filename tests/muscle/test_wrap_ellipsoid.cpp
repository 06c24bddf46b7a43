// Wrapping over an ellipsoid (muscle/wrap_ellipsoid.hpp, its dispatch in muscle/path_wrapping.hpp and
// the reader, io/osim/wrap_objects.hpp): against WrapSphere and WrapCylinder where the shapes agree,
// against independent closed forms in a plane of symmetry, against a brute-force shortest path,
// L(q) by autodiff and central differences, g(q) against −∂L/∂q, and the reader's errors
// (docs/muscles.md#ellipsoids).

#include "support/data_files.hpp"
#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/osim/wrap_objects.hpp>
#include <stance/muscle/path_wrapping.hpp>
#include <stance/muscle/wrap_ellipsoid.hpp>
#include <stance/muscle/wrap_sphere.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

using namespace stance;
using muscle::EllipsoidMethod;
using muscle::WrapAction;
using muscle::WrapQuadrant;

namespace {

constexpr double kPi = 3.14159265358979323846;
const EllipsoidMethod kMethods[] = {EllipsoidMethod::Hybrid, EllipsoidMethod::Midpoint, EllipsoidMethod::Axial};

template <class S> Vector3<S> vec(const Eigen::Vector3d& v) { return Vector3<S>(S(v.x()), S(v.y()), S(v.z())); }
template <class S> Eigen::Vector3d val(const Vector3<S>& v) {
  return Eigen::Vector3d(scalar_value(v.x()), scalar_value(v.y()), scalar_value(v.z()));
}

/// The number of chords OpenSim's surface polyline takes between r1 and r2 (m): ⌊|r1 − r2| / 1 mm⌋,
/// at most 499; 0 for a chord under 1 mm.
int chords(const Eigen::Vector3d& r1, const Eigen::Vector3d& r2) {
  const double c = (r1 - r2).norm();
  return c < 0.001 ? 0 : std::min(499, static_cast<int>(c / 0.001));
}

/// Tolerances per scalar: the constructions are closed-form but for one Newton step from a double
/// root (exact to rounding in double and autodiff, a few hundred flops); float keeps about 2e-5.
template <class S> double tolerance() { return std::is_same_v<S, float> ? 2e-5 : 1e-12; }

}  // namespace

TEMPLATE_LIST_TEST_CASE("An ellipsoid with equal semi-axes wraps as WrapSphere does, in 1 mm chords", "[muscle][wrap][ellipsoid]",
                        stance::testing::Scalars) {
  using S = TestType;
  // The sphere's tangent points lie in the plane through P1, P2 and the centre, where the ellipsoid's
  // c1 is too (every method's closest points are radial), so the tangent points are the sphere's
  // and the surface path is the great circle, which OpenSim measures by N equal-angle chords from
  // the centre: 2RN sin(θ/2N), θ the sphere's arc angle and N = ⌊|r1 − r2| / 1 mm⌋. Both are exact
  // constructions (tolerance()): a plane tilted by a wrong c1 or a wrong tangent point shows at once.
  const double R = 0.03, tol = tolerance<S>();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  int checked = 0;
  for (const Eigen::Matrix3d& Q : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), turn}) {
    const Vector3<S> p1 = vec<S>(Q * Eigen::Vector3d(0.1, 0.01, 0.0)), p2 = vec<S>(Q * Eigen::Vector3d(-0.07, 0.02, 0.0));
    const muscle::SegmentWrap<S> sphere = muscle::wrap_sphere<S>(p1, p2, S(R), WrapQuadrant{});
    REQUIRE(sphere.wraps());
    const double theta = scalar_value(sphere.surface_length) / R;
    const int N = chords(val(sphere.r1_W), val(sphere.r2_W));
    REQUIRE(N >= 2);
    const double polyline = 2 * R * N * std::sin(theta / (2 * N));
    for (const EllipsoidMethod method : kMethods) {
      const muscle::SegmentWrap<S> w = muscle::wrap_ellipsoid<S>(p1, p2, Eigen::Vector3d(R, R, R), WrapQuadrant{}, method);
      INFO("method " << static_cast<int>(method));
      CHECK(w.action == WrapAction::MandatoryWrap);  // OpenSim's ellipsoid reports no other wrap
      CHECK((val(w.r1_W) - val(sphere.r1_W)).norm() <= tol * R);
      CHECK((val(w.r2_W) - val(sphere.r2_W)).norm() <= tol * R);
      CHECK(std::abs(scalar_value(w.surface_length) - polyline) <= tol * polyline);
      // The chords fall short of the arc by about Rθ (θ/N)² / 24.
      CHECK(std::abs(scalar_value(sphere.surface_length) - polyline) <= 1.01 * R * theta * std::pow(theta / N, 2) / 24);
      ++checked;
    }
  }
  CHECK(checked == 6);
  // Outside, beside, short of, and an end point inside.
  const Eigen::Vector3d axes(0.03, 0.04, 0.05);
  const auto action = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return muscle::wrap_ellipsoid<S>(vec<S>(a), vec<S>(b), axes, WrapQuadrant{}).action;
  };
  CHECK(action(Eigen::Vector3d(0.1, 0.045, 0), Eigen::Vector3d(-0.1, 0.045, 0)) == WrapAction::NoWrap);
  CHECK(action(Eigen::Vector3d(0.1, 0.035, 0), Eigen::Vector3d(-0.1, 0.035, 0)) == WrapAction::MandatoryWrap);
  CHECK(action(Eigen::Vector3d(0.2, 0.01, 0), Eigen::Vector3d(0.1, 0.01, 0)) == WrapAction::NoWrap);
  CHECK(action(Eigen::Vector3d(0.0, 0.0, 0.049), Eigen::Vector3d(0.1, 0.01, 0)) == WrapAction::InsideRadius);
  CHECK(action(Eigen::Vector3d(0.1, 0.01, 0.02), Eigen::Vector3d(0.2, 0.02, 0.04)) == WrapAction::NoWrap);  // one direction
}

namespace {

/// The wrap of P1 → P2 (z = 0) over the ellipse (x/a)² + (y/b)² = 1 in its own plane, the short way,
/// built independently of wrap_ellipsoid: the tangent points at the parameters φ ± acos(1/ρ) of
/// x = a cos t, y = b sin t (ρ, φ the polar coordinates of (x/a, y/b)), those nearer the chord's
/// side; OpenSim's polyline: N + 1 points on rays from the centre at equal polar angles, the short
/// way or (`long_way`) the long way round; and the exact arc (the short way) by the midpoint rule on
/// 200000 panels.
struct EllipseWrap {
  Eigen::Vector3d r1, r2;
  double polyline = 0, arc = 0;
};
EllipseWrap ellipse_wrap(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, double a, double b, int side,
                         bool long_way = false) {
  const auto tangent = [&](const Eigen::Vector2d& p, int sign) {
    const double A = p.x() / a, B = p.y() / b;
    return std::atan2(B, A) + sign * std::acos(1.0 / std::hypot(A, B));
  };
  // Walking from P1 counterclockwise (side +1) the path leaves at φ1 + acos and returns at φ2 − acos.
  const double t1 = tangent(p1, side), t2 = tangent(p2, -side);
  EllipseWrap out;
  out.r1 = Eigen::Vector3d(a * std::cos(t1), b * std::sin(t1), 0);
  out.r2 = Eigen::Vector3d(a * std::cos(t2), b * std::sin(t2), 0);
  const int N = chords(out.r1, out.r2);
  const double g1 = std::atan2(out.r1.y(), out.r1.x());
  double gap = std::atan2(out.r2.y(), out.r2.x()) - g1;
  while (gap > kPi) gap -= 2 * kPi;
  while (gap < -kPi) gap += 2 * kPi;
  if (long_way) gap -= (gap > 0 ? 2 : -2) * kPi;
  Eigen::Vector3d previous = out.r1;
  for (int i = 1; i <= N; ++i) {
    const double g = g1 + gap * i / N;
    const double rho = 1.0 / std::sqrt(std::pow(std::cos(g) / a, 2) + std::pow(std::sin(g) / b, 2));
    const Eigen::Vector3d s = i == N ? out.r2 : Eigen::Vector3d(rho * std::cos(g), rho * std::sin(g), 0);
    out.polyline += (s - previous).norm();
    previous = s;
  }
  double dt = t2 - t1;
  while (dt > kPi) dt -= 2 * kPi;
  while (dt < -kPi) dt += 2 * kPi;
  const int panels = 200000;
  for (int i = 0; i < panels; ++i) {
    const double t = t1 + dt * (i + 0.5) / panels;
    out.arc += std::hypot(a * std::sin(t), b * std::cos(t));
  }
  out.arc *= std::abs(dt) / panels;
  return out;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("In a plane of symmetry: the tangents and polyline of the ellipse in closed form",
                        "[muscle][wrap][ellipsoid]", stance::testing::Scalars) {
  using S = TestType;
  // P1 and P2 in z = 0 of the ellipsoid (0.03, 0.04, 0.05): every method's c1 is in that plane (the
  // closest points of points with z = 0 are the section's), so the wrap is the ellipse's. The
  // reference (ellipse_wrap) shares no code with wrap_ellipsoid: tangency from the parametric form,
  // the rays' points from the polar equation. Exact constructions (tolerance()).
  const double a = 0.03, b = 0.04, tol = tolerance<S>();
  const Eigen::Vector3d axes(a, b, 0.05);
  struct Case {
    Eigen::Vector2d p1, p2;
    int side;
  };
  // Over the top (chord above the centre) and under the bottom, one chord nearly along x.
  for (const Case& c : {Case{{0.1, 0.01}, {-0.07, 0.02}, +1}, Case{{0.08, -0.03}, {-0.06, 0.01}, -1}}) {
    const EllipseWrap expected = ellipse_wrap(c.p1, c.p2, a, b, c.side);
    const Vector3<S> p1 = vec<S>(Eigen::Vector3d(c.p1.x(), c.p1.y(), 0)), p2 = vec<S>(Eigen::Vector3d(c.p2.x(), c.p2.y(), 0));
    for (const EllipsoidMethod method : kMethods) {
      const muscle::SegmentWrap<S> w = muscle::wrap_ellipsoid<S>(p1, p2, axes, WrapQuadrant{}, method);
      INFO("method " << static_cast<int>(method) << " side " << c.side);
      REQUIRE(w.action == WrapAction::MandatoryWrap);
      CHECK((val(w.r1_W) - expected.r1).norm() <= tol * a);
      CHECK((val(w.r2_W) - expected.r2).norm() <= tol * a);
      CHECK(std::abs(scalar_value(w.surface_length) - expected.polyline) <= tol * expected.polyline);
      // The polyline falls short of the arc by about arc (hκ)² / 24, h ≈ 1 mm and κ ≤ b/a² = 44 /m:
      // under 1e-4 of it.
      CHECK(expected.arc - expected.polyline > 0.0);
      CHECK(expected.arc - expected.polyline < 1e-4 * expected.arc);
    }
  }
}

namespace {

/// BFGS with central-difference gradients (step 1e-7) and a backtracking (Armijo) line search.
Eigen::VectorXd minimize(const std::function<double(const Eigen::VectorXd&)>& f, Eigen::VectorXd x, int iterations) {
  const Eigen::Index n = x.size();
  const auto gradient = [&](const Eigen::VectorXd& y) {
    Eigen::VectorXd g(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::VectorXd up = y, down = y;
      up(i) += 1e-7;
      down(i) -= 1e-7;
      g(i) = (f(up) - f(down)) / 2e-7;
    }
    return g;
  };
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd H = 1e-3 * I;
  Eigen::VectorXd g = gradient(x);
  double fx = f(x);
  for (int it = 0; it < iterations; ++it) {
    Eigen::VectorXd d = -H * g;
    if (g.dot(d) >= 0) {
      H = 1e-3 * I;
      d = -H * g;
    }
    double t = 1, fn = fx;
    Eigen::VectorXd xn = x;
    for (int k = 0; k < 60; ++k) {
      xn = x + t * d;
      fn = f(xn);
      if (fn <= fx + 1e-4 * t * g.dot(d)) break;
      t /= 2;
    }
    if (!(fn < fx)) break;
    const Eigen::VectorXd gn = gradient(xn), s = xn - x, y = gn - g;
    const double sy = s.dot(y);
    if (sy > 1e-30) H = (I - s * y.transpose() / sy) * H * (I - y * s.transpose() / sy) + s * s.transpose() / sy;
    x = xn;
    g = gn;
    fx = fn;
  }
  return x;
}

/// The shortest path from P1 to P2 outside the ellipsoid, by brute force: P1, a curve on the surface,
/// P2, the curve x(u) = A R (sin θ cos φ, sin θ sin φ, cos θ) for u in [0, 1], θ and φ linear between
/// the end parameters plus K = 4 sine modes each (12 unknowns), its length summed over `samples`
/// chords, minimized by BFGS from the given end points. Any such curve is a path that stays on or
/// outside the surface, so the minimum bounds the geodesic path from above, and the smooth
/// geodesic is resolved by few modes (spectral convergence).
double shortest_outside(const Eigen::Vector3d& axes, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                        const Eigen::Vector3d& r1, const Eigen::Vector3d& r2) {
  constexpr int K = 4;
  // The parametrization's pole away from the path: along the normal of P1, P2 and the centre.
  const Eigen::Vector3d pole = (p1.cwiseQuotient(axes)).cross(p2.cwiseQuotient(axes)).normalized();
  Eigen::Matrix3d R;
  R.col(0) = pole.unitOrthogonal();
  R.col(1) = pole.cross(R.col(0));
  R.col(2) = pole;
  const auto point = [&](double th, double ph) {
    return Eigen::Vector3d(axes.asDiagonal() *
                           (R * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th))));
  };
  const auto angles = [&](const Eigen::Vector3d& x, double& th, double& ph) {
    const Eigen::Vector3d u = (R.transpose() * x.cwiseQuotient(axes)).normalized();
    th = std::acos(u.z());
    ph = std::atan2(u.y(), u.x());
  };
  int samples = 1000;
  const auto length = [&](const Eigen::VectorXd& c) {
    double L = 0;
    Eigen::Vector3d previous = p1;
    for (int i = 0; i <= samples; ++i) {
      const double u = static_cast<double>(i) / samples;
      double th = c(0) + (c(2) - c(0)) * u, ph = c(1) + (c(3) - c(1)) * u;
      for (int k = 1; k <= K; ++k) {
        th += c(3 + k) * std::sin(k * kPi * u);
        ph += c(3 + K + k) * std::sin(k * kPi * u);
      }
      const Eigen::Vector3d x = point(th, ph);
      L += (x - previous).norm();
      previous = x;
    }
    return L + (p2 - previous).norm();
  };
  Eigen::VectorXd c = Eigen::VectorXd::Zero(4 + 2 * K);
  angles(r1, c(0), c(1));
  angles(r2, c(2), c(3));
  if (c(3) - c(1) > kPi) c(3) -= 2 * kPi;
  if (c(1) - c(3) > kPi) c(3) += 2 * kPi;
  c = minimize(length, c, 300);
  samples = 16000;  // the chords' shortfall, about L (h κ)² / 24, below 1e-10 m
  return length(c);
}

}  // namespace

TEST_CASE("Against a brute-force shortest path: OpenSim's planar path and its excess", "[muscle][wrap][ellipsoid]") {
  // OpenSim's path lies in one plane through P1 and P2; the shortest path outside the ellipsoid
  // (the geodesic with its two tangents) does not, except in a plane of symmetry. OpenSim's length
  // (tangents + polyline) can therefore exceed the shortest one by the plane's error, and fall
  // below it by no more than the polyline's shortfall (about arc (hκ)²/24 ≈ 1.2e-6 m here, h ≈ 1 mm,
  // κ ≤ 44 /m).
  const Eigen::Vector3d axes(0.03, 0.04, 0.05);
  const double shortfall = 2e-6;
  const auto total = [&](const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, EllipsoidMethod m, double* arc = nullptr) {
    const muscle::SegmentWrap<double> w = muscle::wrap_ellipsoid<double>(p1, p2, axes, WrapQuadrant{}, m);
    REQUIRE(w.action == WrapAction::MandatoryWrap);
    if (arc) *arc = w.surface_length;
    return (w.r1_W - p1).norm() + w.surface_length + (p2 - w.r2_W).norm();
  };
  const auto reference = [&](const Eigen::Vector3d& p1, const Eigen::Vector3d& p2) {
    const muscle::SegmentWrap<double> w = muscle::wrap_ellipsoid<double>(p1, p2, axes, WrapQuadrant{});
    return shortest_outside(axes, p1, p2, w.r1_W, w.r2_W);
  };
  SECTION("in the plane z = 0 the two agree to the polyline's shortfall") {
    const Eigen::Vector3d p1(0.1, 0.01, 0), p2(-0.07, 0.02, 0);
    const double shortest = reference(p1, p2);
    for (const EllipsoidMethod m : kMethods) {
      const double excess = total(p1, p2, m) - shortest;  // measured −1.18e-6 m for each method
      CHECK(excess < 0.0);
      CHECK(excess > -shortfall);
    }
  }
  SECTION("turned out of the planes of symmetry: a small excess, which depends on the method") {
    const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    const Eigen::Vector3d p1 = Q * Eigen::Vector3d(0.1, 0.01, 0), p2 = Q * Eigen::Vector3d(-0.07, 0.02, 0);
    const double shortest = reference(p1, p2);
    // Measured excesses (m): hybrid 6.70e-5, midpoint 4.50e-5, axial 1.372e-4 (0.4 %, 0.3 % and
    // 0.9 % of the arc); the bounds are 1.5 times those, a wrong side or tangent point moves the
    // length by millimetres.
    const double bound[] = {1.0e-4, 6.8e-5, 2.1e-4};
    for (int i = 0; i < 3; ++i) {
      const double excess = total(p1, p2, kMethods[i]) - shortest;
      INFO("method " << i << " excess " << excess);
      CHECK(excess > -shortfall);
      CHECK(excess < bound[i]);
      CHECK(excess > bound[i] / 3);  // the excess is OpenSim's plane, not noise
    }
  }
  SECTION("a segment close to the centre: the plane's error reaches millimetres") {
    const Eigen::Vector3d p1(0.09, 0.02, 0.03), p2(-0.06, -0.01, -0.04);
    const double shortest = reference(p1, p2);
    double arc = 0;
    const double excess = total(p1, p2, EllipsoidMethod::Hybrid, &arc) - shortest;
    INFO("excess " << excess << " arc " << arc);
    // Measured 1.148e-3 m, 5.4 % of the 21.4 mm arc (docs/muscles.md#ellipsoids).
    CHECK(excess > 1.0e-3);
    CHECK(excess < 1.3e-3);
  }
}

namespace {

muscle::PathPoint point_on(int body, const Eigen::Vector3d& p) {
  muscle::PathPoint pp;
  pp.body = body;
  pp.p_BoP_B = p;
  return pp;
}

muscle::WrapObject<double> ellipsoid_on(int body, const Eigen::Vector3d& axes, WrapQuadrant quadrant = {}) {
  muscle::WrapObject<double> o;
  o.name = "egg";
  o.kind = muscle::WrapKind::Ellipsoid;
  o.body_index = body;
  o.dimensions = axes;
  o.quadrant = quadrant;
  return o;
}

/// Ground and an arm on a pin about z through the origin.
template <class S> Model<S> pulley_model() {
  ModelBuilder<S> builder("pulley");
  builder.add_body("arm", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>::from_moments(S(1), Vector3<S>::Zero(), S(0.1), S(0.1), S(0.1)));
  return builder.build();
}

/// L(q) and g(q) of a path from (0.1, 0, 0) on ground to (0.1, 0, z2) on the arm over an ellipsoid
/// at the origin on ground, with the PathWrap's `method`.
template <class S> struct EggPulley {
  Model<S> model = pulley_model<S>();
  Data<S> data{model};
  muscle::GeometryPath path;
  std::vector<muscle::WrapObject<double>> objects;
  muscle::PathWorkspace<S> ws;
  muscle::WrapWorkspace<S> wrap_ws;

  static muscle::GeometryPath make_path(double z2, const std::string& method) {
    muscle::GeometryPath p;
    p.points = {point_on(0, Eigen::Vector3d(0.1, 0, 0)), point_on(1, Eigen::Vector3d(0.1, 0, z2))};
    muscle::PathWrap pw;
    pw.wrap_object = 0;
    pw.wrap_object_name = "egg";
    pw.first_point = 0;
    pw.last_point = 1;
    pw.method = method;
    p.wraps = {pw};
    return p;
  }
  EggPulley(const Eigen::Vector3d& axes, double z2, const std::string& method = "hybrid")
      : path(make_path(z2, method)), objects{ellipsoid_on(0, axes)}, ws(model, path), wrap_ws(path) {}

  S length(const VectorX<S>& q) {
    forward_kinematics(model, data, q);
    return muscle::compute_path(model, data, path, objects, q, ws, wrap_ws);
  }
  VectorX<S> force(const VectorX<S>& q) {
    length(q);
    VectorX<S> g = VectorX<S>::Zero(model.nv());
    muscle::add_generalized_force(model, data, ws, S(1), g);
    return g;
  }
  /// The polyline's chord count of the last evaluation (−1 if it did not wrap).
  int chords_now() const {
    const muscle::SegmentWrap<S>& w = wrap_ws.chosen[0];
    return w.wraps() ? chords(val(w.r1_W), val(w.r2_W)) : -1;
  }
};

Eigen::VectorXd at(double theta) { return Eigen::VectorXd::Constant(1, theta); }

}  // namespace

TEST_CASE("L(q) by autodiff and central differences, g against −∂L/∂q, through the wrap's start", "[muscle][wrap][ellipsoid]") {
  // The pulley over the ellipsoid (0.03, 0.04, 0.05). The chord from (0.1, 0, 0) to the arm's point
  // first touches the section z = 0 at the θ0 where it is tangent to it, found here by bisection on
  // the action. Central differences with h = 1e-6 (O(h²) truncation, ε L / h = 2e-11
  // rounding), taken only where the polyline keeps its chord count on both sides (a new chord
  // shortens the arc by up to ~5e-7 m, a jump a difference would see).
  const double h = 1e-6;
  EggPulley<double> p(Eigen::Vector3d(0.03, 0.04, 0.05), 0.0);
  double lo = 0.5, hi = 3.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    p.length(at(mid));
    (p.wrap_ws.chosen[0].wraps() ? hi : lo) = mid;
  }
  const double theta0 = hi;
  // L is continuous at the start (the wrap starts tangentially, with a zero arc).
  CHECK(std::abs(p.length(at(theta0 + 1e-9)) - p.length(at(theta0 - 1e-9))) < 1e-9);
  for (const std::string method : {"hybrid", "midpoint", "axial"}) {
    INFO("method " << method);
    for (const double z2 : {0.0, 0.02}) {
      INFO("z2 " << z2);
      EggPulley<double> d(Eigen::Vector3d(0.03, 0.04, 0.05), z2, method);
      EggPulley<AutoDiff1> ad(Eigen::Vector3d(0.03, 0.04, 0.05), z2, method);
      int compared = 0;
      double worst_ad = 0, worst_g = 0;
      for (double theta = theta0 - 0.02; theta < 3.1; theta += 0.0137) {
        const double Lp = d.length(at(theta + h));
        const int np = d.chords_now();
        const double Lm = d.length(at(theta - h));
        const int nm = d.chords_now();
        const double g = d.force(at(theta))(0);
        const int n0 = d.chords_now();
        if (np != n0 || nm != n0) continue;
        const double fd = (Lp - Lm) / (2 * h);
        const double dL = ad.length(seeded(at(theta), Eigen::VectorXd::Ones(1))).derivatives()(0);
        INFO("theta " << theta << " chords " << n0);
        worst_ad = std::max(worst_ad, std::abs(dL - fd));
        worst_g = std::max(worst_g, std::abs(g + dL));
        ++compared;
      }
      CHECK(compared >= 50);
      // The autodiff derivative is the derivative of OpenSim's L with its decisions held: against
      // central differences to 1e-9 (measured 3.7e-11); the midpoint method off the plane of
      // symmetry turns its plane fast as θ nears π, where the truncation h² L‴/6 grows (measured
      // 1.6e-8).
      const bool fast_plane = method == "midpoint" && z2 != 0.0;
      CHECK(worst_ad < (fast_plane ? 5e-8 : 1e-9));
      if (z2 == 0.0) {
        // In the plane of symmetry the path is the section's and the tangent points are stationary
        // but for the polyline's shortfall, whose derivative is about 3 × its relative size
        // ((hκ)²/24 ≈ 9e-5) times ∂arc/∂θ ≈ 0.03 m: g = −∂L/∂q to 3e-5 m (measured 2.1e-5 m).
        CHECK(worst_g < 3e-5);
      } else {
        // Off that plane OpenSim's plane is not stationary for the length, and g (the force it
        // applies) is not −∂L/∂q: measured 1.9e-4 m (hybrid, axial) and 3.4e-2 m (midpoint, near
        // θ = π), against a moment arm of about 0.03 m.
        CHECK(worst_g > 1e-4);
        CHECK(worst_g < (fast_plane ? 5e-2 : 3e-4));
      }
    }
  }
}

TEMPLATE_LIST_TEST_CASE("An ellipsoid long along z wraps a path across it as the cylinder does", "[muscle][wrap][ellipsoid]",
                        stance::testing::Scalars) {
  using S = TestType;
  // Semi-axes (R, R, 1 m): its section z = 0 is the cylinder's circle, so a path in that plane gets
  // the cylinder's tangent points and its arc Rθ in OpenSim's 1 mm chords, 2RN sin(θ/2N) (exact
  // constructions, tolerance()). With an axial offset the two differ: the cylinder's helix against
  // the ellipsoid's tilted section (measured below); they agree only in the plane.
  const double R = 0.03, tol = tolerance<S>();
  const Vector3<S> p1 = vec<S>(Eigen::Vector3d(0.1, 0.01, 0)), p2 = vec<S>(Eigen::Vector3d(-0.07, 0.02, 0));
  const muscle::SegmentWrap<S> cyl = muscle::wrap_cylinder<S>(p1, p2, S(R), S(2.0), WrapQuadrant{}, true);
  REQUIRE(cyl.wraps());
  const double theta = scalar_value(cyl.surface_length) / R;
  const int N = chords(val(cyl.r1_W), val(cyl.r2_W));
  for (const EllipsoidMethod method : kMethods) {
    const muscle::SegmentWrap<S> w = muscle::wrap_ellipsoid<S>(p1, p2, Eigen::Vector3d(R, R, 1.0), WrapQuadrant{}, method);
    INFO("method " << static_cast<int>(method));
    REQUIRE(w.action == WrapAction::MandatoryWrap);
    CHECK((val(w.r1_W) - val(cyl.r1_W)).norm() <= tol * R);
    CHECK((val(w.r2_W) - val(cyl.r2_W)).norm() <= tol * R);
    CHECK(std::abs(scalar_value(w.surface_length) - 2 * R * N * std::sin(theta / (2 * N))) <= tol * R * theta);
  }
  if constexpr (std::is_same_v<S, double>) {
    const Eigen::Vector3d q1(0.1, 0.01, -0.01), q2(-0.07, 0.02, 0.02);
    const muscle::SegmentWrap<double> c = muscle::wrap_cylinder<double>(q1, q2, R, 2.0, WrapQuadrant{}, true);
    const muscle::SegmentWrap<double> e = muscle::wrap_ellipsoid<double>(q1, q2, Eigen::Vector3d(R, R, 1.0), WrapQuadrant{});
    const double lc = (c.r1_W - q1).norm() + c.surface_length + (q2 - c.r2_W).norm();
    const double le = (e.r1_W - q1).norm() + e.surface_length + (q2 - e.r2_W).norm();
    INFO("cylinder " << lc << " ellipsoid " << le);
    CHECK(std::abs(le - lc) > 1e-7);
    CHECK(std::abs(le - lc) < 1e-4);
  }
}

TEMPLATE_LIST_TEST_CASE("A quadrant mirrors c1 to its side: the path goes round the other way", "[muscle][wrap][ellipsoid]",
                        stance::testing::Scalars) {
  using S = TestType;
  // The plane-of-symmetry case over the top: with quadrant +y it stays on top, with −y c1 is mirrored
  // below and the path is the ellipse's clockwise wrap (ellipse_wrap, side −1), for every method.
  const double a = 0.03, b = 0.04, tol = tolerance<S>();
  const Eigen::Vector2d q1(0.1, 0.01), q2(-0.07, 0.02);
  const Vector3<S> p1 = vec<S>(Eigen::Vector3d(q1.x(), q1.y(), 0)), p2 = vec<S>(Eigen::Vector3d(q2.x(), q2.y(), 0));
  for (const EllipsoidMethod method : kMethods) {
    for (const int sign : {+1, -1}) {
      INFO("method " << static_cast<int>(method) << " quadrant sign " << sign);
      const EllipseWrap expected = ellipse_wrap(q1, q2, a, b, sign);
      const muscle::SegmentWrap<S> w =
          muscle::wrap_ellipsoid<S>(p1, p2, Eigen::Vector3d(a, b, 0.05), WrapQuadrant{1, sign}, method);
      REQUIRE(w.action == WrapAction::MandatoryWrap);
      CHECK((val(w.r1_W) - expected.r1).norm() <= tol * a);
      CHECK((val(w.r2_W) - expected.r2).norm() <= tol * a);
      CHECK(std::abs(scalar_value(w.surface_length) - expected.polyline) <= tol * expected.polyline);
    }
    // End points low on either side, close to the surface, the chord just above the bottom: with
    // quadrant +y the tangent points on the upper side of the chord are below the x axis, the short
    // arc between them would run under the ellipse, its first chord turning back toward P1, so
    // OpenSim goes round the far side (over the top, the long way, 125.9 mm against 3.7 mm).
    const Eigen::Vector2d f1(0.025, -0.038), f2(-0.025, -0.038);
    const EllipseWrap over = ellipse_wrap(f1, f2, a, b, +1, true);
    const muscle::SegmentWrap<S> w =
        muscle::wrap_ellipsoid<S>(vec<S>(Eigen::Vector3d(f1.x(), f1.y(), 0)), vec<S>(Eigen::Vector3d(f2.x(), f2.y(), 0)),
                                  Eigen::Vector3d(a, b, 0.05), WrapQuadrant{1, +1}, method);
    INFO("method " << static_cast<int>(method) << " far side");
    REQUIRE(w.action == WrapAction::MandatoryWrap);
    CHECK((val(w.r1_W) - over.r1).norm() <= tol * a);
    CHECK((val(w.r2_W) - over.r2).norm() <= tol * a);
    CHECK(std::abs(scalar_value(w.surface_length) - over.polyline) <= tol * over.polyline);
    CHECK(over.polyline > 0.1);
  }
}

namespace {

/// A 4.x model text: ground, a thigh on a pin, a muscle from ground to the thigh whose PathWrapSet is
/// `wraps`; `thigh_objects` go into the thigh's WrapObjectSet.
std::string v4_model(const std::string& thigh_objects, const std::string& wraps) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
<Model name="m">
<Ground name="ground"/>
<BodySet><objects>
<Body name="thigh"><mass>3</mass><mass_center>0 -0.2 0</mass_center><inertia>0.05 0.01 0.05 0 0 0</inertia>
<WrapObjectSet><objects>)" +
         thigh_objects + R"(</objects></WrapObjectSet></Body>
</objects></BodySet>
<JointSet><objects>
<PinJoint name="hip"><socket_parent_frame>ground_offset</socket_parent_frame><socket_child_frame>thigh_offset</socket_child_frame>
<coordinates><Coordinate name="hip_flexion"><range>-2 2</range></Coordinate></coordinates>
<frames><PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent></PhysicalOffsetFrame>
<PhysicalOffsetFrame name="thigh_offset"><socket_parent>/bodyset/thigh</socket_parent></PhysicalOffsetFrame></frames>
</PinJoint>
</objects></JointSet>
<ForceSet><objects>
<Thelen2003Muscle name="vas"><GeometryPath name="path"><PathPointSet><objects>
<PathPoint name="P1"><socket_parent_frame>/ground</socket_parent_frame><location>0.1 -0.1 0</location></PathPoint>
<PathPoint name="P2"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>-0.1 -0.12 0</location></PathPoint>
</objects></PathPointSet><PathWrapSet><objects>)" +
         wraps + R"(</objects></PathWrapSet></GeometryPath></Thelen2003Muscle>
</objects></ForceSet>
</Model>
</OpenSimDocument>
)";
}

const std::string kEgg =
    "<WrapEllipsoid name=\"egg\"><translation>0 -0.1 0</translation><dimensions>0.03 0.04 0.05</dimensions></WrapEllipsoid>";

std::string path_wrap(const std::string& object, const std::string& method) {
  return "<PathWrap name=\"w\"><wrap_object>" + object + "</wrap_object><method>" + method +
         "</method><range>-1 -1</range></PathWrap>";
}

/// The message of the FileError `read` throws, which must name `file` and `line`; "" if none is thrown.
template <class F> std::string file_error(F read, const std::string& file, int line) {
  try {
    read();
  } catch (const io::FileError& e) {
    CHECK(e.where().file == file);
    CHECK(e.where().line == line);
    return e.what();
  }
  FAIL("no FileError");
  return "";
}

}  // namespace

TEST_CASE("osim: a path over a WrapEllipsoid is read and wraps; bad input is a FileError at its line",
          "[muscle][wrap][ellipsoid][io]") {
  const std::string text = v4_model(kEgg, path_wrap("egg", "midpoint"));
  const io::OsimModel m = io::read_osim_text(text, "egg.osim");
  REQUIRE(m.wrap_objects.size() == 1);
  const muscle::WrapObject<double>& egg = m.wrap_objects[0];
  CHECK(egg.kind == muscle::WrapKind::Ellipsoid);
  CHECK((egg.dimensions - Eigen::Vector3d(0.03, 0.04, 0.05)).norm() == 0.0);
  REQUIRE(m.muscles.size() == 1);
  const muscle::GeometryPath& path = m.muscles[0].path;
  CHECK(path.wraps[0].wrap_object == 0);
  CHECK(path.wraps[0].method == "midpoint");
  // At q = 0 the segment from (0.1, −0.1, 0) to (−0.1, −0.12, 0) passes through the thigh's ellipsoid
  // centred at (0, −0.1, 0): the path wraps it, as wrap_ellipsoid does with the points in its frame.
  Data<double> data(m.model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(m.model.nq());
  forward_kinematics(m.model, data, q);
  muscle::PathWorkspace<double> ws(m.model, path);
  muscle::WrapWorkspace<double> wrap_ws(path);
  const double L = muscle::compute_path(m.model, data, path, m.wrap_objects, q, ws, wrap_ws);
  const Eigen::Vector3d p1(0.1, 0, 0), p2(-0.1, -0.02, 0);
  const muscle::SegmentWrap<double> w =
      muscle::wrap_ellipsoid<double>(p1, p2, egg.dimensions, WrapQuadrant{}, EllipsoidMethod::Midpoint);
  REQUIRE(w.action == WrapAction::MandatoryWrap);
  CHECK(ws.num_active == 4);
  CHECK(std::abs(L - ((w.r1_W - p1).norm() + w.surface_length + (p2 - w.r2_W).norm())) < 1e-15);

  const auto read = [](const std::string& t) { return [t] { io::read_osim_text(t, "bad.osim"); }; };
  struct Case {
    std::string what, text, needle, message;
  };
  const std::vector<Case> cases = {
      {"a zero semi-axis", v4_model("<WrapEllipsoid name=\"e\"><dimensions>0.03 0 0.05</dimensions></WrapEllipsoid>", ""),
       "<dimensions>", "WrapEllipsoid 'e' on body 'thigh': <dimensions> must be three positive semi-axes"},
      {"no dimensions", v4_model("<WrapEllipsoid name=\"e\"/>", ""), "<WrapEllipsoid", "<dimensions> must be three positive"},
      {"unknown method", v4_model(kEgg, path_wrap("egg", "shortest")), "<PathWrap name=\"w\">",
       "muscle 'vas': PathWrap over WrapEllipsoid 'egg' has <method> 'shortest', expected hybrid, midpoint or axial"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string message = file_error(read(c.text), "bad.osim", stance::testing::line_of(c.text, c.needle));
    CHECK(stance::testing::contains(message, c.message));
  }
  // The same checks on a path built in code.
  muscle::GeometryPath bad = path;
  bad.wraps[0].method = "shortest";
  CHECK_THROWS_WITH(muscle::compute_path(m.model, data, bad, m.wrap_objects, q, ws, wrap_ws),
                    Catch::Contains("method 'shortest' is not hybrid, midpoint or axial"));
}
