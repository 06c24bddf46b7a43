#pragma once
/// Functions that map one coordinate to the value of one axis of a Custom joint (OpenSim's TransformAxis
/// functions, docs/design.md#model-and-joints): Constant, Linear, Polynomial, SimmSpline, natural cubic
/// spline, each optionally scaled (OpenSim's MultiplierFunction). Every function returns its value and
/// its first and second derivatives, which the joint needs for S(q) and Ṡu.

#include "stance/common.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace stance {

enum class FunctionKind {
  Constant,            ///< f(x) = c
  Linear,              ///< f(x) = slope·x + intercept
  Polynomial,          ///< coefficients highest power first (OpenSim's PolynomialFunction)
  SimmSpline,          ///< OpenSim's SimmSpline (= "NaturalCubicSpline" of OpenSim 2.x files)
  NaturalCubicSpline,  ///< textbook natural cubic spline: zero second derivative at both ends
};

template <class S> struct FunctionValue {
  S value, first, second;  ///< f(x), f'(x), f''(x)
};

template <class S> class CoordinateFunction {
 public:
  CoordinateFunction() = default;

  static CoordinateFunction constant(const S& c) { return CoordinateFunction(FunctionKind::Constant, {c}); }
  static CoordinateFunction identity() { return linear(S(1), S(0)); }
  static CoordinateFunction linear(const S& slope, const S& intercept) {
    return CoordinateFunction(FunctionKind::Linear, {slope, intercept});
  }
  /// `coefficients` highest power first: {a, b, c} is a·x² + b·x + c.
  static CoordinateFunction polynomial(std::vector<S> coefficients) {
    require(!coefficients.empty(), "polynomial function: no coefficients");
    return CoordinateFunction(FunctionKind::Polynomial, std::move(coefficients));
  }
  /// OpenSim's SimmSpline: the cubic spline of Forsythe, Malcolm & Moler (Computer Methods for
  /// Mathematical Computations, 1977, §4.4) whose end third derivatives equal those of the cubics
  /// through the first and the last four knots; with three knots the parabola through them, with two
  /// the line. Linear extrapolation with the end slopes outside the knots, as OpenSim does.
  /// @throws std::invalid_argument if x and y differ in length, have fewer than two knots, are not
  ///         finite, or x is not strictly increasing.
  static CoordinateFunction simm_spline(std::vector<S> x, std::vector<S> y) {
    return spline(FunctionKind::SimmSpline, std::move(x), std::move(y));
  }
  /// Natural cubic spline (zero second derivative at the end knots), linear extrapolation outside.
  static CoordinateFunction natural_cubic_spline(std::vector<S> x, std::vector<S> y) {
    return spline(FunctionKind::NaturalCubicSpline, std::move(x), std::move(y));
  }
  /// OpenSim's MultiplierFunction: scale × inner.
  static CoordinateFunction multiplier(const S& scale, CoordinateFunction inner) {
    inner.scale_ = inner.scale_ * scale;
    inner.note_identity();
    return inner;
  }

  FunctionKind kind() const { return kind_; }
  const S& scale() const { return scale_; }
  const std::vector<S>& coefficients() const { return coefficients_; }
  const std::vector<S>& knots_x() const { return x_; }
  const std::vector<S>& knots_y() const { return y_; }
  /// True when f does not depend on its argument.
  bool is_constant() const { return kind_ == FunctionKind::Constant; }

  /// True for f(x) = x, the function of every axis of the standard joints.
  bool is_identity() const { return identity_; }

  FunctionValue<S> evaluate(const S& x) const {
    if (identity_) return {x, S(1), S(0)};  // the common case, without the switch and the scaling
    FunctionValue<S> out = evaluate_unscaled(x);
    out.value *= scale_;
    out.first *= scale_;
    out.second *= scale_;
    return out;
  }
  S operator()(const S& x) const { return evaluate(x).value; }

  template <class S2> CoordinateFunction<S2> cast() const {
    CoordinateFunction<S2> out;
    out.kind_ = kind_;
    out.scale_ = scalar_cast<S2>(scale_);
    out.coefficients_ = cast_all<S2>(coefficients_);
    out.x_ = cast_all<S2>(x_);
    out.y_ = cast_all<S2>(y_);
    out.b_ = cast_all<S2>(b_);
    out.c_ = cast_all<S2>(c_);
    out.d_ = cast_all<S2>(d_);
    out.note_identity();
    return out;
  }

 private:
  template <class> friend class CoordinateFunction;

  CoordinateFunction(FunctionKind kind, std::vector<S> coefficients)
      : kind_(kind), coefficients_(std::move(coefficients)) {
    for (const S& c : coefficients_) require(is_finite(c), "coordinate function: coefficient is not finite");
    note_identity();
  }

  void note_identity() {
    // Exactly 1·x + 0 and unscaled, so that the shortcut returns the same bits as the general path.
    identity_ = kind_ == FunctionKind::Linear && is_exactly(coefficients_[0], 1.0) && is_exactly(coefficients_[1], 0.0) &&
                is_exactly(scale_, 1.0);
  }

  template <class S2> static std::vector<S2> cast_all(const std::vector<S>& v) {
    std::vector<S2> out;
    out.reserve(v.size());
    for (const S& s : v) out.push_back(scalar_cast<S2>(s));
    return out;
  }

  static CoordinateFunction spline(FunctionKind kind, std::vector<S> x, std::vector<S> y) {
    const char* name = kind == FunctionKind::SimmSpline ? "SimmSpline" : "natural cubic spline";
    require(x.size() == y.size(), name, ": ", x.size(), " x values but ", y.size(), " y values");
    require(x.size() >= 2, name, ": needs at least 2 knots, got ", x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      require(is_finite(x[i]) && is_finite(y[i]), name, ": knot ", i, " is not finite");
      // The message reads x[i − 1]: test i > 0 first, as require evaluates its arguments eagerly.
      if (i > 0)
        require(scalar_value(x[i]) > scalar_value(x[i - 1]), name, ": knots are not strictly increasing (x[", i - 1,
                "] = ", scalar_value(x[i - 1]), ", x[", i, "] = ", scalar_value(x[i]), ")");
    }
    CoordinateFunction f;
    f.kind_ = kind;
    f.x_ = std::move(x);
    f.y_ = std::move(y);
    f.fit_spline();
    return f;
  }

  /// Solves the tridiagonal system for the knot second derivatives m_i and stores each interval as
  /// y_i + b_i·dx + c_i·dx² + d_i·dx³. Interior rows enforce C² continuity:
  /// h_{i-1} m_{i-1} + 2(h_{i-1} + h_i) m_i + h_i m_{i+1} = 6(δ_i − δ_{i-1}).
  void fit_spline() {
    const std::size_t n = x_.size();
    std::vector<S> h(n - 1), delta(n - 1);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      h[i] = x_[i + 1] - x_[i];
      delta[i] = (y_[i + 1] - y_[i]) / h[i];
    }
    std::vector<S> lower(n, S(0)), diag(n, S(1)), upper(n, S(0)), rhs(n, S(0));
    for (std::size_t i = 1; i + 1 < n; ++i) {
      lower[i] = h[i - 1];
      diag[i] = S(2) * (h[i - 1] + h[i]);
      upper[i] = h[i];
      rhs[i] = S(6) * (delta[i] - delta[i - 1]);
    }
    if (kind_ == FunctionKind::SimmSpline && n >= 3) {
      // End rows: (m_1 − m_0)/h_0 = s'''(x_0) and (m_{n-1} − m_{n-2})/h_{n-2} = s'''(x_{n-1}), the
      // third derivatives of the cubics through the end knots (6 × third divided difference), or zero
      // with three knots.
      diag[0] = -h[0];
      upper[0] = h[0];
      lower[n - 1] = h[n - 2];
      diag[n - 1] = -h[n - 2];
      if (n > 3) {
        rhs[0] = S(6) * h[0] * h[0] * third_divided_difference(0);
        rhs[n - 1] = -S(6) * h[n - 2] * h[n - 2] * third_divided_difference(n - 4);
      }
    }  // else natural: m_0 = m_{n-1} = 0 (diag 1, rhs 0); two knots give the line either way.
    for (std::size_t i = 1; i < n; ++i) {  // Thomas algorithm; the system is diagonally dominant
      const S factor = lower[i] / diag[i - 1];
      diag[i] -= factor * upper[i - 1];
      rhs[i] -= factor * rhs[i - 1];
    }
    std::vector<S> m(n);
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t k = n - 1; k-- > 0;) m[k] = (rhs[k] - upper[k] * m[k + 1]) / diag[k];

    b_.assign(n, S(0));
    c_.assign(n, S(0));
    d_.assign(n, S(0));
    for (std::size_t i = 0; i + 1 < n; ++i) {
      b_[i] = delta[i] - h[i] * (S(2) * m[i] + m[i + 1]) / S(6);
      c_[i] = m[i] / S(2);
      d_[i] = (m[i + 1] - m[i]) / (S(6) * h[i]);
    }
    b_[n - 1] = delta[n - 2] + h[n - 2] * (m[n - 2] + S(2) * m[n - 1]) / S(6);  // end slope
  }

  /// f[x_k, …, x_{k+3}].
  S third_divided_difference(std::size_t k) const {
    auto dd1 = [&](std::size_t i) { return (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]); };
    auto dd2 = [&](std::size_t i) { return (dd1(i + 1) - dd1(i)) / (x_[i + 2] - x_[i]); };
    return (dd2(k + 1) - dd2(k)) / (x_[k + 3] - x_[k]);
  }

  FunctionValue<S> evaluate_unscaled(const S& x) const {
    switch (kind_) {
      case FunctionKind::Constant: return {coefficients_[0], S(0), S(0)};
      case FunctionKind::Linear: return {coefficients_[0] * x + coefficients_[1], coefficients_[0], S(0)};
      case FunctionKind::Polynomial: {
        S f(0), df(0), ddf(0);  // Horner for the polynomial and its two derivatives
        for (const S& a : coefficients_) {
          ddf = ddf * x + S(2) * df;
          df = df * x + f;
          f = f * x + a;
        }
        return {f, df, ddf};
      }
      case FunctionKind::SimmSpline:
      case FunctionKind::NaturalCubicSpline: return evaluate_spline(x);
    }
    return {S(0), S(0), S(0)};
  }

  FunctionValue<S> evaluate_spline(const S& x) const {
    const double xv = scalar_value(x);
    const std::size_t n = x_.size();
    if (xv < scalar_value(x_[0])) return {y_[0] + (x - x_[0]) * b_[0], b_[0], S(0)};
    if (xv > scalar_value(x_[n - 1])) return {y_[n - 1] + (x - x_[n - 1]) * b_[n - 1], b_[n - 1], S(0)};
    const auto it = std::upper_bound(x_.begin(), x_.end(), xv,
                                     [](double v, const S& knot) { return v < scalar_value(knot); });
    std::size_t k = static_cast<std::size_t>(it - x_.begin());
    k = std::min(k == 0 ? std::size_t(0) : k - 1, n - 2);
    const S dx = x - x_[k];
    return {y_[k] + dx * (b_[k] + dx * (c_[k] + dx * d_[k])), b_[k] + dx * (S(2) * c_[k] + S(3) * dx * d_[k]),
            S(2) * c_[k] + S(6) * dx * d_[k]};
  }

  FunctionKind kind_ = FunctionKind::Constant;
  S scale_ = S(1);
  std::vector<S> coefficients_{S(0)};
  std::vector<S> x_, y_, b_, c_, d_;
  bool identity_ = false;
};

}  // namespace stance
