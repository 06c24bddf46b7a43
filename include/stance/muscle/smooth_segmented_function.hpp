#pragma once
/// Smooth segmented functions: a chain of quintic Bézier "corners" as OpenSim builds its
/// Millard 2012 muscle curves (Millard, Uchida, Seth & Delp 2013; docs/muscles.md#force-from-the-states).
///
/// A corner joins (x₀, y₀) with slope s₀ to (x₁, y₁) with slope s₁. Its six control points are
/// P₀ = (x₀, y₀), P₁ = P₂ = P₀ + c(X − P₀), P₃ = P₄ = P₅ + c(X − P₅), P₅ = (x₁, y₁), where X is the
/// intersection of the two tangent lines (x at the midpoint of x₀, x₁ when the slopes agree to
/// √ε; y then on the tangent line through the end point) and c = 0.1 + 0.8·curviness. The three
/// points must form a "C": the chord P₀P₅ longer than either leg P₀X, XP₅; anything else would be an
/// S-shaped, possibly non-monotonic segment and is refused.
///
/// Evaluation at x picks the segment whose [x₀, x₁) holds x (the right end of the last one is
/// inclusive), solves x(u) = x for the Bézier parameter u ∈ [0, 1] (x(u) is monotonic for a C-shaped
/// corner, so a safeguarded Newton iteration on a bracket always converges, to rounding), and returns
/// y(u) and dy/dx = y′(u)/x′(u). Outside [x_min, x_max] the function continues as the line with the end
/// value and end slope. u is solved on the plain value of x, in double for every scalar, and enters
/// the scalar as u + (x − value(x))/x′(u): every scalar evaluates at the same u, and the derivative an
/// autodiff x carries reaches y as dy/dx = y′(u)/x′(u). Evaluation neither allocates nor throws.

#include "stance/common.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace stance::muscle {

/// One knot of a segmented curve: a point and the slope the curve has there.
struct CurveKnot {
  double x = 0.0;
  double y = 0.0;
  double dydx = 0.0;
};

/// The value and first derivative of a curve at one argument.
template <class S> struct CurveValue {
  S value;
  S derivative;
};

class SmoothSegmentedFunction {
 public:
  /// At most this many segments (OpenSim's active force-length curve has five).
  static constexpr int kMaxSegments = 5;

  /// The zero function on [0, 1] (a placeholder until a curve is assigned).
  SmoothSegmentedFunction() : SmoothSegmentedFunction({{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, {0.5}, "zero") {}

  /// The curve through `knots` (2 to kMaxSegments + 1, x strictly increasing), one corner between each
  /// consecutive pair with the matching entry of `curviness` (OpenSim's unscaled curviness, in [0, 1]).
  /// `name` names the curve in messages.
  /// @throws std::invalid_argument for a wrong count, a non-finite number, x not increasing, a
  ///         curviness outside [0, 1], or a corner that is not C-shaped (naming the curve and the knots).
  SmoothSegmentedFunction(const std::vector<CurveKnot>& knots, const std::vector<double>& curviness, std::string name)
      : name_(std::move(name)) {
    const std::size_t n = knots.size();
    require(n >= 2 && n <= static_cast<std::size_t>(kMaxSegments) + 1, name_, ": a segmented curve needs 2 to ", kMaxSegments + 1,
            " knots, got ", n);
    require(curviness.size() == n - 1, name_, ": ", n - 1, " curviness values needed, got ", curviness.size());
    segments_ = static_cast<int>(n - 1);
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const CurveKnot& a = knots[k];
      const CurveKnot& b = knots[k + 1];
      require(std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.dydx) && std::isfinite(b.x) && std::isfinite(b.y) &&
                  std::isfinite(b.dydx) && std::isfinite(curviness[k]),
              name_, ": corner ", k, " has a number that is not finite");
      require(b.x > a.x, name_, ": knot x values must increase, corner ", k, " goes from x = ", a.x, " to ", b.x);
      require(curviness[k] >= 0.0 && curviness[k] <= 1.0, name_, ": curviness must be in [0, 1], corner ", k, " has ",
              curviness[k]);
      corner(a, b, 0.1 + 0.8 * curviness[k], static_cast<int>(k));
    }
    // The end values and slopes of the linear continuation are the Bézier's own at u = 0 and u = 1, so
    // that the whole function is C¹.
    x_min_ = x_[0][0];
    y_min_ = y_[0][0];
    slope_min_ = (y_[0][1] - y_[0][0]) / (x_[0][1] - x_[0][0]);
    const int last = segments_ - 1;
    x_max_ = x_[last][5];
    y_max_ = y_[last][5];
    slope_max_ = (y_[last][5] - y_[last][4]) / (x_[last][5] - x_[last][4]);
  }

  const std::string& name() const { return name_; }
  int segments() const { return segments_; }
  /// The x range the Bézier segments cover; outside it the function is linear.
  double x_min() const { return x_min_; }
  double x_max() const { return x_max_; }
  /// The control points of segment k (0 ≤ k < segments()), x and y.
  const std::array<double, 6>& control_x(int k) const { return x_[static_cast<std::size_t>(k)]; }
  const std::array<double, 6>& control_y(int k) const { return y_[static_cast<std::size_t>(k)]; }

  /// y(x) and dy/dx.
  template <class S> CurveValue<S> evaluate(const S& x) const {
    const double xv = scalar_value(x);
    if (!(xv >= x_min_)) {
      if (xv != xv) return {x, x};  // NaN in, NaN out
      return {S(y_min_) + S(slope_min_) * (x - S(x_min_)), S(slope_min_)};
    }
    if (xv > x_max_) return {S(y_max_) + S(slope_max_) * (x - S(x_max_)), S(slope_max_)};
    int k = 0;
    while (k + 1 < segments_ && xv >= x_[static_cast<std::size_t>(k)][5]) ++k;
    const std::array<double, 6>& px = x_[static_cast<std::size_t>(k)];
    const std::array<double, 6>& py = y_[static_cast<std::size_t>(k)];
    const Root root = solve_u(px, xv);
    // One more Newton step, then u in S: the value u₁, and for autodiff the derivative dx/x′(u₁) of the
    // root with respect to x, so that dy/dx by the chain rule is y′(u₁)/x′(u₁), as below.
    const double u1 = root.slope > 0.0 ? root.u - (root.x_at_u - xv) / root.slope : root.u;
    const double dx_du = bezier_derivative<double>(px, u1);
    const S u_s = dx_du > 0.0 ? S(u1) + (x - S(xv)) / S(dx_du) : S(u1);
    return {bezier<S>(py, u_s), bezier_derivative<S>(py, u_s) / bezier_derivative<S>(px, u_s)};
  }

  template <class S> S value(const S& x) const { return evaluate(x).value; }
  template <class S> S derivative(const S& x) const { return evaluate(x).derivative; }

 private:
  /// The control points of the corner from `a` to `b` with scaled curviness c (see the file comment).
  void corner(const CurveKnot& a, const CurveKnot& b, double c, int k) {
    const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    double xc = 0.5 * (a.x + b.x);
    if (std::abs(a.dydx - b.dydx) > root_eps) xc = (b.y - a.y - b.x * b.dydx + a.x * a.dydx) / (a.dydx - b.dydx);
    const double yc = (xc - b.x) * b.dydx + b.y;
    const double leg_a = (xc - a.x) * (xc - a.x) + (yc - a.y) * (yc - a.y);
    const double leg_b = (xc - b.x) * (xc - b.x) + (yc - b.y) * (yc - b.y);
    const double chord = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    require(chord > leg_a && chord > leg_b, name_, ": the corner from (", a.x, ", ", a.y, ", slope ", a.dydx, ") to (", b.x, ", ",
            b.y, ", slope ", b.dydx, ") is not C-shaped (its tangents meet at (", xc, ", ", yc,
            "), farther from an end than the ends are from each other)");
    const double xa = a.x + c * (xc - a.x), ya = a.y + c * (yc - a.y);
    const double xb = b.x + c * (xc - b.x), yb = b.y + c * (yc - b.y);
    x_[static_cast<std::size_t>(k)] = {a.x, xa, xa, xb, xb, b.x};
    y_[static_cast<std::size_t>(k)] = {a.y, ya, ya, yb, yb, b.y};
  }

  /// Σᵢ C(5,i)(1 − u)^{5−i} uⁱ pᵢ.
  template <class S> static S bezier(const std::array<double, 6>& p, const S& u) {
    const S v = S(1) - u;
    const S u2 = u * u, v2 = v * v;
    return v2 * v2 * v * S(p[0]) + S(5) * v2 * v2 * u * S(p[1]) + S(10) * v2 * v * u2 * S(p[2]) + S(10) * v2 * u2 * u * S(p[3]) +
           S(5) * v * u2 * u2 * S(p[4]) + u2 * u2 * u * S(p[5]);
  }

  /// d/du of `bezier`: 5 Σᵢ C(4,i)(1 − u)^{4−i} uⁱ (pᵢ₊₁ − pᵢ).
  template <class S> static S bezier_derivative(const std::array<double, 6>& p, const S& u) {
    const S v = S(1) - u;
    const S u2 = u * u, v2 = v * v;
    return S(5) * (v2 * v2 * S(p[1] - p[0]) + S(4) * v2 * v * u * S(p[2] - p[1]) + S(6) * v2 * u2 * S(p[3] - p[2]) +
                   S(4) * v * u2 * u * S(p[4] - p[3]) + u2 * u2 * S(p[5] - p[4]));
  }

  /// A root of x(u) = x, with x(u) and x′(u) there (what one more Newton step needs).
  struct Root {
    double u;
    double x_at_u;
    double slope;
  };

  /// The u ∈ [0, 1] with x(u) = x, for x in [p₀, p₅]: Newton's method kept inside a bracket that
  /// bisection shrinks whenever a Newton step would leave it, so it converges for any monotonic x(u).
  static Root solve_u(const std::array<double, 6>& p, double x) {
    double lo = 0.0, hi = 1.0;
    double u = std::clamp((x - p[0]) / (p[5] - p[0]), 0.0, 1.0);
    const double tolerance = 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x));
    for (int iteration = 0;; ++iteration) {
      const double x_at_u = bezier<double>(p, u);
      const double df = bezier_derivative<double>(p, u);
      const double f = x_at_u - x;
      if (std::abs(f) <= tolerance || iteration == 200) return {u, x_at_u, df};
      if (f < 0.0)
        lo = u;
      else
        hi = u;
      double next = df > 0.0 ? u - f / df : -1.0;
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (next == u || hi - lo <= std::numeric_limits<double>::epsilon()) return {u, x_at_u, df};
      u = next;
    }
  }

  std::string name_;
  int segments_ = 0;
  std::array<std::array<double, 6>, kMaxSegments> x_{};
  std::array<std::array<double, 6>, kMaxSegments> y_{};
  double x_min_ = 0.0, y_min_ = 0.0, slope_min_ = 0.0;
  double x_max_ = 0.0, y_max_ = 0.0, slope_max_ = 0.0;
};

}  // namespace stance::muscle
