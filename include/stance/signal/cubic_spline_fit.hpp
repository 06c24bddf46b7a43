#pragma once
/// Interpolating cubic splines through sampled columns of a table (docs/design.md#files: the natural
/// cubic spline that differentiates IK coordinates twice). One factorization of the tridiagonal slope
/// system serves every column of an `Eigen::MatrixXd`, so a 23-coordinate IK table costs one O(n)
/// factorization and 23 O(n) substitutions.
///
/// The file is named "fit" because it builds the spline from samples (t_i, y_i); the spline itself
/// interpolates them exactly. Smoothing splines (Woltring's GCVSPL, which OpenSim uses) are in
/// `gcv_spline.hpp`; with zero smoothing and degree 3 they give the same natural cubic spline as this
/// class, by a different algorithm — the tests use that as a cross-check.
///
/// This header also holds the input checks and the out-of-range policy shared by the other signal
/// headers (`gcv_spline.hpp`, `butterworth.hpp`).
///
/// Units: t is whatever the samples are indexed by (seconds for trials); derivative k has the units of
/// y per unit of t to the k-th power. Data are plain `double` (file inputs), not Scalar-templated.

#include "stance/common.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace stance::signal {

/// What a spline does when asked for a time outside its first and last knot.
enum class OutOfRange {
  /// Throw `std::invalid_argument` naming the time and the knot range (the default: a trial analysed
  /// outside the span of its data is almost always a mistake). Times within 1e-4 of the end
  /// interval's length of an end knot are accepted as rounding of that knot (files print times with
  /// 6–8 decimals) and evaluated with the end interval's polynomial.
  kThrow,
  /// Continue the spline past its ends. `CubicSplineFit`: a straight line with the end value and end
  /// slope (for natural end conditions this is the natural spline's own continuation, so value, slope
  /// and second derivative stay continuous; for not-a-knot the second derivative jumps to 0).
  /// `GcvSpline`: the natural spline's continuation, a polynomial of degree m−1 (as Woltring's SPLDER,
  /// and therefore OpenSim's GCVSpline, evaluates it).
  kExtrapolate,
};

/// End conditions of an interpolating cubic spline.
enum class CubicEnd {
  /// Zero second derivative at both end knots (docs/design.md#files). Reproduces exactly any cubic whose second
  /// derivative vanishes at both ends — in practice, straight lines.
  kNatural,
  /// Third derivative continuous at the second and at the second-to-last knot (de Boor, A Practical
  /// Guide to Splines, 2001, ch. IV): the first two and the last two intervals are each one cubic, so
  /// any cubic is reproduced exactly. With three knots the spline is the parabola through them, with
  /// two the line.
  kNotAKnot,
};

namespace detail {

/// Relative tolerance, in units of the end interval's length, within which a time just outside the
/// knots is taken as rounding of the end knot (see `OutOfRange::kThrow`).
inline constexpr double kEndKnotTolerance = 1e-4;

/// Checks that `t` is finite and strictly increasing and has at least `minimum` samples. The message
/// names `where`, the offending index and both values.
inline void check_knots(const Eigen::VectorXd& t, Eigen::Index minimum, const char* where) {
  require(t.size() >= minimum, where, ": t has ", t.size(), " samples, at least ", minimum, " are needed");
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    require(std::isfinite(t(i)), where, ": t[", i, "] is not finite (", t(i), ")");
    if (i > 0) {
      require(t(i) > t(i - 1), where, ": t is not strictly increasing at index ", i, " (t[", i - 1,
              "] = ", t(i - 1), ", t[", i, "] = ", t(i), ")");
    }
  }
}

/// Checks that `y` has one row per knot and only finite entries; the message names `where`, the
/// row and the column of the first bad entry.
inline void check_samples(const Eigen::MatrixXd& y, Eigen::Index rows, const char* where) {
  require(y.rows() == rows, where, ": y has ", y.rows(), " rows, t has ", rows, " samples");
  require(y.cols() >= 1, where, ": y has no columns");
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    for (Eigen::Index i = 0; i < y.rows(); ++i) {
      require(std::isfinite(y(i, j)), where, ": y(", i, ", ", j, ") is not finite (", y(i, j), ") at t[", i,
              "]");
    }
  }
}

/// Where `tau` falls among the knots `t`: the index i of the interval [t_i, t_{i+1}] that holds it,
/// −1 left of the knots, n−1 right of them (n = t.size() ≥ 2). Times within `kEndKnotTolerance`
/// of an end knot belong to the end interval.
inline Eigen::Index locate(const Eigen::VectorXd& t, double tau) {
  const Eigen::Index n = t.size();
  const double left_slack = kEndKnotTolerance * (t(1) - t(0));
  const double right_slack = kEndKnotTolerance * (t(n - 1) - t(n - 2));
  if (tau < t(0) - left_slack) return -1;
  if (tau > t(n - 1) + right_slack) return n - 1;
  const double* begin = t.data();
  const double* hit = std::upper_bound(begin, begin + n, tau);
  const Eigen::Index i = static_cast<Eigen::Index>(hit - begin) - 1;
  return std::clamp<Eigen::Index>(i, 0, n - 2);
}

/// The error for a time outside the knots under `OutOfRange::kThrow`.
[[noreturn]] inline void throw_out_of_range(const char* where, double tau, const Eigen::VectorXd& t) {
  throw std::invalid_argument(stance::detail::concat(
      where, ": t = ", tau, " is outside the knots [", t(0), ", ", t(t.size() - 1),
      "] (OutOfRange::kThrow; ask for OutOfRange::kExtrapolate to continue the spline)"));
}

inline void check_derivative(int derivative, const char* where) {
  require(derivative >= 0, where, ": derivative order ", derivative, " is negative");
}

}  // namespace detail

/// Interpolating cubic spline through the columns of a table sampled at strictly increasing knots.
/// Each column is its own spline on the shared knots; the slope system (tridiagonal, one row per knot)
/// is factored once for all columns. Immutable after construction; evaluation is thread-safe.
class CubicSplineFit {
 public:
  /// @param t    knots, strictly increasing and finite, at least 2.
  /// @param y    samples, one row per knot, one column per signal, all finite.
  /// @param end  end conditions (natural by default, docs/design.md#files).
  /// @param out_of_range  what evaluation outside [t_0, t_{n−1}] does.
  /// @throws std::invalid_argument naming the argument, index and value: fewer than 2 knots, a knot
  ///         that is not finite or not greater than the previous one, a row count that differs from
  ///         the knot count, a non-finite sample.
  CubicSplineFit(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, CubicEnd end = CubicEnd::kNatural,
                 OutOfRange out_of_range = OutOfRange::kThrow)
      : t_(t), y_(y), end_(end), out_of_range_(out_of_range) {
    detail::check_knots(t_, 2, "CubicSplineFit");
    detail::check_samples(y_, t_.size(), "CubicSplineFit");
    compute_slopes();
    compute_coefficients();
  }

  Eigen::Index num_knots() const { return t_.size(); }
  Eigen::Index num_columns() const { return y_.cols(); }
  const Eigen::VectorXd& knots() const { return t_; }
  const Eigen::MatrixXd& samples() const { return y_; }
  /// First derivative at every knot (one row per knot, one column per signal).
  const Eigen::MatrixXd& knot_slopes() const { return slope_; }
  CubicEnd end_conditions() const { return end_; }
  OutOfRange out_of_range() const { return out_of_range_; }

  /// The `derivative`-th derivative of column `column` at `tau` (0 = value; orders above 3 are 0).
  /// @throws std::invalid_argument for a negative order, a column out of range, a non-finite `tau`,
  ///         or `tau` outside the knots under `OutOfRange::kThrow`.
  double value(double tau, Eigen::Index column = 0, int derivative = 0) const {
    require(column >= 0 && column < y_.cols(), "CubicSplineFit: column ", column, " out of range [0, ",
            y_.cols(), ")");
    return evaluate_one(tau, column, derivative);
  }

  /// The `derivative`-th derivative of every column at `tau`, as a row.
  Eigen::RowVectorXd evaluate(double tau, int derivative = 0) const {
    Eigen::RowVectorXd out(y_.cols());
    for (Eigen::Index j = 0; j < y_.cols(); ++j) out(j) = evaluate_one(tau, j, derivative);
    return out;
  }

  /// The `derivative`-th derivative of every column at every time of `times`: one row per time.
  Eigen::MatrixXd evaluate(const Eigen::VectorXd& times, int derivative = 0) const {
    Eigen::MatrixXd out(times.size(), y_.cols());
    for (Eigen::Index r = 0; r < times.size(); ++r) out.row(r) = evaluate(times(r), derivative);
    return out;
  }

 private:
  /// Slopes s_i from continuity of the second derivative at the interior knots (de Boor's
  /// formulation), h_i s_{i−1} + 2(h_{i−1} + h_i) s_i + h_{i−1} s_{i+1} = 3(h_i δ_{i−1} + h_{i−1} δ_i),
  /// with δ_i = (y_{i+1} − y_i)/h_i, closed by the end rows. Gaussian elimination without pivoting
  /// (Thomas): the interior rows are diagonally dominant; the not-a-knot first row is not, but the
  /// first elimination step turns the second row's pivot into h_0 + h_1, and from the third row on the
  /// multipliers stay below 1/2, so the not-a-knot last pivot stays above h_{n−3}/3 (n ≥ 5; with n = 4
  /// it is h_1²/(2h_1 + h_2)). No pivoting is needed unless neighbouring intervals differ by orders of
  /// magnitude, which sampled data do not.
  void compute_slopes() {
    const Eigen::Index n = t_.size();
    const Eigen::Index k = y_.cols();
    slope_.resize(n, k);
    const Eigen::VectorXd h = t_.tail(n - 1) - t_.head(n - 1);
    Eigen::MatrixXd delta(n - 1, k);
    for (Eigen::Index i = 0; i + 1 < n; ++i) delta.row(i) = (y_.row(i + 1) - y_.row(i)) / h(i);

    if (n == 2) {  // a line, whatever the end conditions
      slope_.row(0) = delta.row(0);
      slope_.row(1) = delta.row(0);
      return;
    }
    if (n == 3 && end_ == CubicEnd::kNotAKnot) {
      // Both not-a-knot conditions concern the one interior knot: the parabola through the 3 points.
      const double h0 = h(0), h1 = h(1);
      const Eigen::RowVectorXd curvature = (delta.row(1) - delta.row(0)) / (h0 + h1);  // = f''/2
      slope_.row(0) = delta.row(0) - curvature * h0;
      slope_.row(1) = delta.row(0) + curvature * h0;
      slope_.row(2) = delta.row(1) + curvature * h1;
      return;
    }

    // Tridiagonal rows: lower(i) s_{i−1} + diag(i) s_i + upper(i) s_{i+1} = rhs(i).
    Eigen::VectorXd lower = Eigen::VectorXd::Zero(n), diag(n), upper = Eigen::VectorXd::Zero(n);
    Eigen::MatrixXd rhs(n, k);
    for (Eigen::Index i = 1; i + 1 < n; ++i) {
      lower(i) = h(i);
      diag(i) = 2.0 * (h(i - 1) + h(i));
      upper(i) = h(i - 1);
      rhs.row(i) = 3.0 * (h(i) * delta.row(i - 1) + h(i - 1) * delta.row(i));
    }
    if (end_ == CubicEnd::kNatural || n == 3) {
      // s'' = 0 at t_0: 2 s_0 + s_1 = 3 δ_0; at t_{n−1}: s_{n−2} + 2 s_{n−1} = 3 δ_{n−2}.
      diag(0) = 2.0;
      upper(0) = 1.0;
      rhs.row(0) = 3.0 * delta.row(0);
      lower(n - 1) = 1.0;
      diag(n - 1) = 2.0;
      rhs.row(n - 1) = 3.0 * delta.row(n - 2);
    } else {
      // Jump of s''' at t_1 = 0, written in slopes: h_1 s_0 + (h_0 + h_1) s_1 =
      //   ((h_0 + 2(h_0 + h_1)) h_1 δ_0 + h_0² δ_1) / (h_0 + h_1); mirrored at the other end.
      const double h0 = h(0), h1 = h(1);
      diag(0) = h1;
      upper(0) = h0 + h1;
      rhs.row(0) = ((h0 + 2.0 * (h0 + h1)) * h1 * delta.row(0) + h0 * h0 * delta.row(1)) / (h0 + h1);
      const double ha = h(n - 2), hb = h(n - 3);  // last and second-to-last intervals
      diag(n - 1) = hb;
      lower(n - 1) = ha + hb;
      rhs.row(n - 1) =
          ((ha + 2.0 * (ha + hb)) * hb * delta.row(n - 2) + ha * ha * delta.row(n - 3)) / (ha + hb);
    }

    // Forward elimination (pivots shared by all columns), then back substitution.
    Eigen::VectorXd pivot(n);
    pivot(0) = diag(0);
    for (Eigen::Index i = 1; i < n; ++i) {
      const double factor = lower(i) / pivot(i - 1);
      pivot(i) = diag(i) - factor * upper(i - 1);
      rhs.row(i) -= factor * rhs.row(i - 1);
    }
    slope_.row(n - 1) = rhs.row(n - 1) / pivot(n - 1);
    for (Eigen::Index i = n - 2; i >= 0; --i) {
      slope_.row(i) = (rhs.row(i) - upper(i) * slope_.row(i + 1)) / pivot(i);
    }
  }

  /// Per interval, f(t_i + d) = y_i + s_i d + c2 d² + c3 d³ (cubic Hermite form).
  void compute_coefficients() {
    const Eigen::Index n = t_.size();
    c2_.resize(n - 1, y_.cols());
    c3_.resize(n - 1, y_.cols());
    for (Eigen::Index i = 0; i + 1 < n; ++i) {
      const double h = t_(i + 1) - t_(i);
      const Eigen::RowVectorXd delta = (y_.row(i + 1) - y_.row(i)) / h;
      c2_.row(i) = (3.0 * delta - 2.0 * slope_.row(i) - slope_.row(i + 1)) / h;
      c3_.row(i) = (slope_.row(i) + slope_.row(i + 1) - 2.0 * delta) / (h * h);
    }
  }

  double evaluate_one(double tau, Eigen::Index j, int derivative) const {
    detail::check_derivative(derivative, "CubicSplineFit");
    require(std::isfinite(tau), "CubicSplineFit: evaluation time is not finite (", tau, ")");
    const Eigen::Index n = t_.size();
    const Eigen::Index i = detail::locate(t_, tau);
    if (i < 0 || i == n - 1) {
      if (out_of_range_ == OutOfRange::kThrow) detail::throw_out_of_range("CubicSplineFit", tau, t_);
      const Eigen::Index e = i < 0 ? 0 : n - 1;
      if (derivative == 0) return y_(e, j) + slope_(e, j) * (tau - t_(e));
      return derivative == 1 ? slope_(e, j) : 0.0;
    }
    const double d = tau - t_(i);
    const double c1 = slope_(i, j), c2 = c2_(i, j), c3 = c3_(i, j);
    switch (derivative) {
      case 0: return y_(i, j) + d * (c1 + d * (c2 + d * c3));
      case 1: return c1 + d * (2.0 * c2 + 3.0 * d * c3);
      case 2: return 2.0 * c2 + 6.0 * d * c3;
      case 3: return 6.0 * c3;
      default: return 0.0;
    }
  }

  Eigen::VectorXd t_;
  Eigen::MatrixXd y_;
  CubicEnd end_;
  OutOfRange out_of_range_;
  Eigen::MatrixXd slope_, c2_, c3_;
};

}  // namespace stance::signal
