#pragma once
/// Natural smoothing splines of odd degree 2m−1 with Woltring's smoothing criteria (H.J. Woltring,
/// "A Fortran package for generalized, cross-validatory spline smoothing and differentiation",
/// Adv. Eng. Softw. 8:104–113, 1986: GCVSPL), written from the mathematics with banded algebra.
///
/// ## What is computed
/// Given knots t_1 < … < t_n, samples y_i and weights w_i > 0, the spline s minimizes
///     C(p) = Σ_i w_i (y_i − s(t_i))² + p ∫ (s^(m)(t))² dt,
/// which is GCVSPL's criterion with the same p (its data term is not divided by n). The minimizer is
/// the natural spline of degree 2m−1 with knots at the t_i; outside [t_1, t_n] it is a polynomial of
/// degree m−1. p = 0 interpolates; p → ∞ gives the weighted least-squares polynomial of degree m−1.
/// For uniform spacing T and ωT ≪ 1 it acts as the zero-phase filter 1/(1 + pT ω^{2m}) (Woltring's
/// GCVSPL memo; OpenSim's Signal::SmoothSpline converts a cutoff into p with it).
///
/// ## How (not GCVSPL's basis; the same spline)
/// The m-th divided differences of any f are B-spline moments of f^(m) (Peano kernel, Curry &
/// Schoenberg): [t_i … t_{i+m}] f = (1/m!) ∫ M_i f^(m), M_i the order-m B-spline on t_i … t_{i+m}
/// normalized to unit integral. For the natural spline f^(m) = Σ α_i M_i (i = 1 … n−m), so with
/// G = ∫ M_i M_j (Gram matrix, half-bandwidth m−1) and D the (n−m) × n divided-difference matrix,
/// ∫ (s^(m))² = (m!)² sᵀ Dᵀ G⁻¹ D s. The normal equations reduce (Reinsch's trick, generalized from
/// the cubic case) to one banded symmetric positive definite system of size n−m, half-bandwidth m:
///     (G + p (m!)² D W⁻¹ Dᵀ) α = m! D y,        s = y − p m! W⁻¹ Dᵀ α.
/// It is well conditioned down to p = 0, where it becomes the interpolation system G α = m! D y.
/// Cost O(n m²) per p: a banded LDLᵀ factorization, and tr(I − A(p)) = p (m!)² tr[(G + p(m!)²DW⁻¹Dᵀ)⁻¹
/// D W⁻¹ Dᵀ] from the central band of the inverse (Hutchinson & de Hoog 1985; Takahashi's recursion).
/// The pieces between knots are rebuilt exactly from α and s (see `GcvSpline::build_pieces`).
///
/// ## Criteria (Woltring's modes)
/// - kGivenParameter (MD = 1): p given.
/// - kGeneralizedCrossValidation (MD = 2): minimize V(p) = (RSS/n) / (tr(I − A)/n)², RSS = Σ w r².
/// - kErrorVariance (MD = 3): with a known error variance σ², minimize the estimated true mean squared
///   error R(p) = RSS/n − σ² (2 tr(I − A)/n − 1). σ² = 0 interpolates.
/// The search is GCVSPL's: start from the p that balances the two terms of the system, halve while
/// the criterion falls, double while it falls, then golden-section search until the bracket is
/// within 1e-6 relative, and take its middle; p is kept within [1e-15, 1e15] times the start value.
///
/// ## What OpenSim does with it (read from the OpenSim 4.x and Simbody 3.7 sources)
/// - `GCVSpline(degree, n, t, y, name, errorVariance = 0.0)` (OpenSim/Common/GCVSpline.cpp) fits with
///   `SimTK::SplineFitter::fitFromErrorVariance` (MD = 3) when errorVariance ≥ 0, with `fitFromGCV`
///   (MD = 2) when it is negative (SimTKmath/Geometry/include/simmath/internal/SplineFitter.h). The
///   default 0.0 makes GCVSPL halve p until p·el < 1e-15 (gcvspl.cpp, SPLC): an interpolating spline.
///   `GcvSplineOptions::interpolating` gives the same spline with p = 0 exactly (the difference is
///   ~1e-15 relative).
/// - `ExternalForce` (OpenSim/Simulation/Model/ExternalForce.cpp) interpolates every force, point and
///   torque column with `GCVSpline(3, …)` — the default error variance, so a natural cubic
///   interpolating spline — when the data source has 4 or more rows, with `PiecewiseLinearFunction`
///   for 2 or 3 rows and a `Constant` for 1 row: `opensim_external_force_spline` below.
/// - `InverseDynamicsTool` (OpenSim/Tools/InverseDynamicsTool.cpp) differentiates the (optionally
///   filtered, see butterworth.hpp) coordinates with `GCVSplineSet(5, storage)`: quintic interpolating
///   splines (degree 5, error variance 0), evaluated with first and second derivatives.
/// - Evaluation outside the knots (SPLDER) continues the natural spline as a polynomial of degree
///   m−1; here that needs `OutOfRange::kExtrapolate`.
/// - OpenSim's GCVSpline clamps the half order into 1–4 (degrees 1, 3, 5, 7) with a warning, where
///   any other degree is an error here; both need n ≥ 2m samples.

#include "stance/signal/cubic_spline_fit.hpp"

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace stance::signal {

/// How the smoothing parameter p is chosen (Woltring's MD = 1, 2, 3).
enum class SmoothingCriterion {
  kGivenParameter,              ///< p = `GcvSplineOptions::value` (≥ 0; 0 interpolates)
  kGeneralizedCrossValidation,  ///< p minimizes the GCV function
  kErrorVariance,               ///< p minimizes the predicted mean squared error for σ² = `value`
};

struct GcvSplineOptions {
  /// Odd spline degree 2m−1: 1 (linear), 3 (cubic), 5 (quintic) or 7 (heptic).
  int degree = 3;
  SmoothingCriterion criterion = SmoothingCriterion::kGeneralizedCrossValidation;
  /// p for kGivenParameter (units of t^(2m−1) when the weights are dimensionless); σ² (units of y²)
  /// for kErrorVariance; unused for GCV.
  double value = 0.0;
  /// Relative weights w_i > 0, one per sample; empty means all 1.
  Eigen::VectorXd weights;
  OutOfRange out_of_range = OutOfRange::kThrow;

  /// Interpolating natural spline (p = 0): what OpenSim's GCVSpline gives with its default error
  /// variance 0.
  static GcvSplineOptions interpolating(int degree) {
    GcvSplineOptions o;
    o.degree = degree;
    o.criterion = SmoothingCriterion::kGivenParameter;
    o.value = 0.0;
    return o;
  }
  static GcvSplineOptions given_parameter(int degree, double p) {
    GcvSplineOptions o = interpolating(degree);
    o.value = p;
    return o;
  }
  static GcvSplineOptions gcv(int degree) {
    GcvSplineOptions o;
    o.degree = degree;
    o.criterion = SmoothingCriterion::kGeneralizedCrossValidation;
    return o;
  }
  static GcvSplineOptions error_variance(int degree, double variance) {
    GcvSplineOptions o;
    o.degree = degree;
    o.criterion = SmoothingCriterion::kErrorVariance;
    o.value = variance;
    return o;
  }
};

/// GCVSPL's diagnostics of the fit (its WK(1) … WK(6)), over all columns together.
struct GcvFitStatistics {
  double smoothing_parameter = 0.0;    ///< p used (WK(4))
  double gcv = 0.0;                    ///< (RSS/nk) / (tr(I−A)/n)², NaN when p = 0 (WK(1))
  double mean_squared_residual = 0.0;  ///< RSS/(nk) (WK(2))
  double residual_dof = 0.0;           ///< tr(I − A), the residual's degrees of freedom (WK(3))
  /// Estimated mean squared error of the spline against the noise-free signal (WK(5)): for
  /// kErrorVariance RSS/(nk) − σ²(2 tr(I−A)/n − 1), otherwise error_variance − RSS/(nk) (NaN when
  /// p = 0).
  double true_mse = 0.0;
  double error_variance = 0.0;    ///< estimated σ² = (RSS/(nk)) / (tr(I−A)/n), NaN when p = 0 (WK(6))
  int criterion_evaluations = 0;  ///< fits tried by the search (0 for a given p)
  bool at_lower_bound = false;    ///< the search stopped at the smallest p it allows
  bool at_upper_bound = false;    ///< the search stopped at the largest p it allows
};

namespace detail {

/// A symmetric banded matrix of order N and half-bandwidth b, stored by its lower band:
/// band(i, k) = A(i, i − k), k = 0 … b. `factor()` overwrites it with L (unit lower, same band) and
/// D of A = L D Lᵀ.
class BandedLdlt {
 public:
  BandedLdlt(Eigen::Index n, Eigen::Index b) : band_(Eigen::MatrixXd::Zero(n, b + 1)), b_(b) {}

  Eigen::Index size() const { return band_.rows(); }
  Eigen::Index bandwidth() const { return b_; }
  double& at(Eigen::Index i, Eigen::Index k) { return band_(i, k); }
  double at(Eigen::Index i, Eigen::Index k) const { return band_(i, k); }

  /// LDLᵀ without pivoting (A is positive definite by construction). O(N b²).
  /// @throws std::runtime_error if a pivot is not positive (A not numerically positive definite).
  void factor() {
    const Eigen::Index n = size();
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index first = std::max<Eigen::Index>(0, i - b_);
      for (Eigen::Index j = first; j < i; ++j) {
        double sum = band_(i, i - j);
        for (Eigen::Index k = first; k < j; ++k) sum -= band_(i, i - k) * band_(k, 0) * band_(j, j - k);
        band_(i, i - j) = sum / band_(j, 0);
      }
      double d = band_(i, 0);
      for (Eigen::Index k = first; k < i; ++k) d -= band_(i, i - k) * band_(i, i - k) * band_(k, 0);
      if (!(d > 0.0)) {
        throw std::runtime_error(stance::detail::concat("banded LDLᵀ: pivot ", i, " is ", d,
                                                        "; the smoothing system is not positive definite"));
      }
      band_(i, 0) = d;
    }
  }

  /// Solves A X = B in place (after `factor()`), all columns at once.
  void solve_in_place(Eigen::MatrixXd& x) const {
    const Eigen::Index n = size();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 1; k <= std::min(b_, i); ++k) x.row(i) -= band_(i, k) * x.row(i - k);
    }
    for (Eigen::Index i = 0; i < n; ++i) x.row(i) /= band_(i, 0);
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      for (Eigen::Index k = 1; k <= std::min(b_, n - 1 - i); ++k) {
        x.row(i) -= band_(i + k, k) * x.row(i + k);
      }
    }
  }

  /// The central band of A⁻¹ (after `factor()`): out(i, k) = (A⁻¹)(i, i + k), k = 0 … b. From
  /// Lᵀ A⁻¹ = D⁻¹ L⁻¹, whose upper triangle is diag(D⁻¹): (A⁻¹)_ij = δ_ij/d_i − Σ_{q>i} L_qi (A⁻¹)_qj
  /// for j ≥ i, run from the last row up; every term needed lies inside the band. O(N b²).
  Eigen::MatrixXd inverse_band() const {
    const Eigen::Index n = size();
    Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(n, b_ + 1);
    auto sigma = [&inv](Eigen::Index r, Eigen::Index c) { return r <= c ? inv(r, c - r) : inv(c, r - c); };
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      const Eigen::Index reach = std::min(b_, n - 1 - i);
      for (Eigen::Index k = reach; k >= 0; --k) {
        double acc = k == 0 ? 1.0 / band_(i, 0) : 0.0;
        for (Eigen::Index r = 1; r <= reach; ++r) acc -= band_(i + r, r) * sigma(i + r, i + k);
        inv(i, k) = acc;
      }
    }
    return inv;
  }

 private:
  Eigen::MatrixXd band_;
  Eigen::Index b_;
};

/// Gauss–Legendre rule with `points` nodes on [0, 1] (exact for degree 2·points − 1).
struct GaussRule {
  std::array<double, 4> node{}, weight{};
};

inline GaussRule gauss_rule(int points) {
  GaussRule g;
  auto set = [&g](int q, double xi, double w) {
    g.node[q] = 0.5 * (1.0 + xi);
    g.weight[q] = 0.5 * w;
  };
  switch (points) {
    case 1: set(0, 0.0, 2.0); break;
    case 2: {
      const double a = 1.0 / std::sqrt(3.0);
      set(0, -a, 1.0);
      set(1, a, 1.0);
      break;
    }
    case 3: {
      const double a = std::sqrt(0.6);
      set(0, -a, 5.0 / 9.0);
      set(1, 0.0, 8.0 / 9.0);
      set(2, a, 5.0 / 9.0);
      break;
    }
    default: {
      const double r = 2.0 / 7.0 * std::sqrt(6.0 / 5.0);
      const double inner = std::sqrt(3.0 / 7.0 - r), outer = std::sqrt(3.0 / 7.0 + r);
      const double w_inner = (18.0 + std::sqrt(30.0)) / 36.0, w_outer = (18.0 - std::sqrt(30.0)) / 36.0;
      set(0, -outer, w_outer);
      set(1, -inner, w_inner);
      set(2, inner, w_inner);
      set(3, outer, w_outer);
      break;
    }
  }
  return g;
}

/// The B-spline of order `order` on knots x[i] … x[i+order], normalized to unit integral (Curry–
/// Schoenberg M_i), at `tau` inside the knot interval [x[l], x[l+1]], i ≤ l < i + order. Cox–de Boor
/// recursion on the local knots.
inline double unit_integral_bspline(const Eigen::VectorXd& x, Eigen::Index i, int order, Eigen::Index l,
                                    double tau) {
  std::array<double, 5> n{};  // n[j] = N_{i+j, r}(tau), r = current order
  for (int j = 0; j < order; ++j) n[j] = (i + j == l) ? 1.0 : 0.0;
  for (int r = 2; r <= order; ++r) {
    for (int j = 0; j + r <= order; ++j) {
      const Eigen::Index a = i + j;
      double v = 0.0;
      if (n[j] != 0.0) v += (tau - x(a)) / (x(a + r - 1) - x(a)) * n[j];
      if (n[j + 1] != 0.0) v += (x(a + r) - tau) / (x(a + r) - x(a + 1)) * n[j + 1];
      n[j] = v;
    }
  }
  return n[0] * order / (x(i + order) - x(i));
}

inline double factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

}  // namespace detail

/// A natural smoothing (or interpolating) spline of degree 2m−1 through one or more columns sampled
/// at shared knots. Several columns share one p, chosen over all of them together (GCVSPL with
/// K > 1 columns); OpenSim fits every column on its own, which `fit_gcv_columns` does. Immutable after
/// construction; evaluation is thread-safe.
class GcvSpline {
 public:
  /// @param t  knots, strictly increasing and finite, at least 2m.
  /// @param y  samples, one row per knot, one column per signal, all finite.
  /// @throws std::invalid_argument naming the argument, index and value: a degree that is not 1, 3, 5
  ///         or 7; fewer than 2m samples; t not finite or not strictly increasing; a row count that
  ///         differs from t; a non-finite sample; a weight that is not finite and positive or a
  ///         weight vector of the wrong size; a negative p or σ².
  /// @throws std::runtime_error if the smoothing system is numerically not positive definite (not
  ///         expected for distinct knots).
  GcvSpline(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, GcvSplineOptions options = {})
      : t_(t), y_(y), options_(std::move(options)) {
    const int degree = options_.degree;
    require(degree >= 1 && degree <= 7 && degree % 2 == 1, "GcvSpline: degree ", degree,
            " is not one of 1, 3, 5, 7");
    m_ = (degree + 1) / 2;
    detail::check_knots(t_, 2 * m_, "GcvSpline");
    detail::check_samples(y_, t_.size(), "GcvSpline");
    const Eigen::Index n = t_.size();
    if (options_.weights.size() == 0) {
      w_ = Eigen::VectorXd::Ones(n);
    } else {
      require(options_.weights.size() == n, "GcvSpline: weights has ", options_.weights.size(),
              " entries, t has ", n, " samples");
      w_ = options_.weights;
      for (Eigen::Index i = 0; i < n; ++i) {
        require(std::isfinite(w_(i)) && w_(i) > 0.0, "GcvSpline: weights[", i, "] = ", w_(i),
                " is not finite and positive");
      }
    }
    const double value = options_.value;
    if (options_.criterion != SmoothingCriterion::kGeneralizedCrossValidation) {
      require(std::isfinite(value) && value >= 0.0, "GcvSpline: ",
              options_.criterion == SmoothingCriterion::kGivenParameter ? "smoothing parameter p"
                                                                        : "error variance",
              " = ", value, " must be finite and non-negative");
    }
    assemble();
    const double p = choose_parameter();
    const Fit fit = solve(p, true);
    alpha_ = fit.alpha;
    s_ = y_ - fit.residual;
    stats_.smoothing_parameter = p;
    fill_statistics(fit, stats_);
    build_pieces();
  }

  int degree() const { return 2 * m_ - 1; }
  int half_order() const { return m_; }
  Eigen::Index num_knots() const { return t_.size(); }
  Eigen::Index num_columns() const { return y_.cols(); }
  const Eigen::VectorXd& knots() const { return t_; }
  const Eigen::MatrixXd& samples() const { return y_; }
  /// The spline's values at the knots (= the samples when p = 0).
  const Eigen::MatrixXd& smoothed_values() const { return s_; }
  double smoothing_parameter() const { return stats_.smoothing_parameter; }
  const GcvFitStatistics& statistics() const { return stats_; }
  const GcvSplineOptions& options() const { return options_; }

  /// The `derivative`-th derivative (0 = value) of column `column` at `tau`; orders ≥ 2m are 0.
  /// @throws std::invalid_argument for a negative order, a column out of range, a non-finite `tau`,
  ///         or `tau` outside the knots under `OutOfRange::kThrow`.
  double value(double tau, Eigen::Index column = 0, int derivative = 0) const {
    require(column >= 0 && column < y_.cols(), "GcvSpline: column ", column, " out of range [0, ", y_.cols(),
            ")");
    return evaluate_one(tau, column, derivative);
  }

  /// Every column at `tau`, as a row.
  Eigen::RowVectorXd evaluate(double tau, int derivative = 0) const {
    Eigen::RowVectorXd out(y_.cols());
    for (Eigen::Index j = 0; j < y_.cols(); ++j) out(j) = evaluate_one(tau, j, derivative);
    return out;
  }

  /// Every column at every time of `times`: one row per time.
  Eigen::MatrixXd evaluate(const Eigen::VectorXd& times, int derivative = 0) const {
    Eigen::MatrixXd out(times.size(), y_.cols());
    for (Eigen::Index r = 0; r < times.size(); ++r) out.row(r) = evaluate(times(r), derivative);
    return out;
  }

 private:
  struct Fit {
    Eigen::MatrixXd alpha;     // (n−m) × k: s^(m) = Σ α_i M_i
    Eigen::MatrixXd residual;  // y − s, n × k
    double rss = 0.0;          // Σ_j Σ_i w_i r_ij²
    double trace = 0.0;        // tr(I − A(p))
  };

  /// Builds G (Gram matrix of the M_i, by m-point Gauss–Legendre quadrature per knot interval, exact
  /// for their degree-(2m−2) products), the divided-difference rows D, and D W⁻¹ Dᵀ.
  void assemble() {
    const Eigen::Index n = t_.size();
    const Eigen::Index rows = n - m_;
    rule_ = detail::gauss_rule(m_);
    gram_ = detail::BandedLdlt(rows, m_ - 1);
    // basis_(l, q*m + r) = M_{l−m+1+r} at Gauss node q of interval l (0 where that index is not a
    // basis function).
    basis_ = Eigen::MatrixXd::Zero(n - 1, m_ * m_);
    for (Eigen::Index l = 0; l + 1 < n; ++l) {
      const double h = t_(l + 1) - t_(l);
      for (int q = 0; q < m_; ++q) {
        const double tau = t_(l) + rule_.node[q] * h;
        for (int r = 0; r < m_; ++r) {
          const Eigen::Index i = l - m_ + 1 + r;
          if (i < 0 || i >= rows) continue;
          basis_(l, q * m_ + r) = detail::unit_integral_bspline(t_, i, m_, l, tau);
        }
        for (int r = 0; r < m_; ++r) {
          const Eigen::Index i = l - m_ + 1 + r;
          if (i < 0 || i >= rows) continue;
          for (int c = 0; c <= r; ++c) {
            const Eigen::Index j = l - m_ + 1 + c;
            if (j < 0) continue;
            gram_.at(i, i - j) += rule_.weight[q] * h * basis_(l, q * m_ + r) * basis_(l, q * m_ + c);
          }
        }
      }
    }
    divided_ = Eigen::MatrixXd::Zero(rows, m_ + 1);
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (int a = 0; a <= m_; ++a) {
        double c = 1.0;
        for (int b = 0; b <= m_; ++b) {
          if (b != a) c /= t_(i + a) - t_(i + b);
        }
        divided_(i, a) = c;
      }
    }
    dwd_ = Eigen::MatrixXd::Zero(rows, m_ + 1);  // dwd_(i, k) = (D W⁻¹ Dᵀ)(i, i − k)
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (Eigen::Index k = 0; k <= std::min<Eigen::Index>(m_, i); ++k) {
        const Eigen::Index j = i - k;  // rows i and j overlap on samples i … j + m
        double sum = 0.0;
        for (Eigen::Index c = i; c <= j + m_; ++c) sum += divided_(i, c - i) * divided_(j, c - j) / w_(c);
        dwd_(i, k) = sum;
      }
    }
    mfact_ = detail::factorial(m_);
  }

  /// D Y (rows n−m, columns k).
  Eigen::MatrixXd apply_divided(const Eigen::MatrixXd& y) const {
    const Eigen::Index rows = t_.size() - m_;
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(rows, y.cols());
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (int a = 0; a <= m_; ++a) out.row(i) += divided_(i, a) * y.row(i + a);
    }
    return out;
  }

  Fit solve(double p, bool need_trace) const {
    const Eigen::Index n = t_.size();
    const Eigen::Index rows = n - m_;
    detail::BandedLdlt a(rows, m_);
    const double scale = p * mfact_ * mfact_;
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (Eigen::Index k = 0; k <= std::min<Eigen::Index>(m_, i); ++k) {
        a.at(i, k) = (k < m_ ? gram_.at(i, k) : 0.0) + scale * dwd_(i, k);
      }
    }
    a.factor();
    Fit fit;
    fit.alpha = mfact_ * apply_divided(y_);
    a.solve_in_place(fit.alpha);
    // r = y − s = p m! W⁻¹ Dᵀ α, formed directly so that small residuals keep their precision.
    fit.residual = Eigen::MatrixXd::Zero(n, y_.cols());
    if (p > 0.0) {
      for (Eigen::Index i = 0; i < rows; ++i) {
        for (int c = 0; c <= m_; ++c) fit.residual.row(i + c) += divided_(i, c) * fit.alpha.row(i);
      }
      for (Eigen::Index i = 0; i < n; ++i) fit.residual.row(i) *= p * mfact_ / w_(i);
    }
    for (Eigen::Index i = 0; i < n; ++i) fit.rss += w_(i) * fit.residual.row(i).squaredNorm();
    if (need_trace && p > 0.0) {
      const Eigen::MatrixXd inv = a.inverse_band();
      double tr = 0.0;
      for (Eigen::Index i = 0; i < rows; ++i) {
        tr += inv(i, 0) * dwd_(i, 0);
        for (Eigen::Index k = 1; k <= std::min<Eigen::Index>(m_, rows - 1 - i); ++k) {
          tr += 2.0 * inv(i, k) * dwd_(i + k, k);
        }
      }
      fit.trace = scale * tr;
    }
    return fit;
  }

  void fill_statistics(const Fit& fit, GcvFitStatistics& st) const {
    const double n = static_cast<double>(t_.size());
    const double nk = n * static_cast<double>(y_.cols());
    const double nan = std::numeric_limits<double>::quiet_NaN();
    st.mean_squared_residual = fit.rss / nk;
    st.residual_dof = fit.trace;
    const double trn = fit.trace / n;
    st.gcv = trn > 0.0 ? st.mean_squared_residual / (trn * trn) : nan;
    st.error_variance = trn > 0.0 ? st.mean_squared_residual / trn : nan;
    if (options_.criterion == SmoothingCriterion::kErrorVariance) {
      st.true_mse = st.mean_squared_residual - options_.value * (2.0 * trn - 1.0);
    } else {
      st.true_mse = trn > 0.0 ? st.error_variance - st.mean_squared_residual : nan;
    }
  }

  double criterion(double p) const {
    const Fit fit = solve(p, true);
    GcvFitStatistics st;
    fill_statistics(fit, st);
    if (options_.criterion == SmoothingCriterion::kGeneralizedCrossValidation) {
      return std::isnan(st.gcv) ? std::numeric_limits<double>::infinity() : st.gcv;
    }
    return st.true_mse;
  }

  /// GCVSPL's search (see the header comment). The start p0 = tr G / ((m!)² tr D W⁻¹ Dᵀ) balances the
  /// two terms of the system, as Woltring's 1/EL does for his basis.
  double choose_parameter() {
    if (options_.criterion == SmoothingCriterion::kGivenParameter) return options_.value;
    // σ² = 0: R(p) = RSS/n grows with p, so the minimum is p = 0 (GCVSPL gets there by halving p
    // down to its lower bound).
    if (options_.criterion == SmoothingCriterion::kErrorVariance && options_.value == 0.0) return 0.0;

    double tr_gram = 0.0, tr_dwd = 0.0;
    for (Eigen::Index i = 0; i < gram_.size(); ++i) {
      tr_gram += gram_.at(i, 0);
      tr_dwd += dwd_(i, 0);
    }
    const double p0 = tr_gram / (mfact_ * mfact_ * tr_dwd);
    const double p_min = 1e-15 * p0, p_max = 1e15 * p0;
    int evaluations = 0;
    auto f = [&](double p) {
      ++evaluations;
      return criterion(p);
    };
    auto finish = [&](double p) {
      stats_.criterion_evaluations = evaluations;
      return p;
    };

    double r1 = p0, r2 = 2.0 * p0;
    double f2 = f(r2);
    for (;;) {  // halve while the criterion does not rise
      const double f1 = f(r1);
      if (f1 > f2) break;
      if (r1 <= p_min) {
        stats_.at_lower_bound = true;
        return finish(p_min);
      }
      r2 = r1;
      f2 = f1;
      r1 *= 0.5;
    }
    double r3 = 2.0 * r2;
    double f3 = f(r3);
    while (f3 <= f2) {  // double while it does not rise; r1 stays the left end of the bracket
      if (r3 >= p_max) {
        stats_.at_upper_bound = true;
        return finish(p_max);
      }
      r2 = r3;
      f2 = f3;
      r3 *= 2.0;
      f3 = f(r3);
    }
    // Golden-section search on [r1, r3].
    constexpr double kGolden = 1.618033988749895;
    double lo = r1, hi = r3;
    double step = (hi - lo) / kGolden;
    double x4 = lo + step, x3 = hi - step;
    double g3 = f(x3), g4 = f(x4);
    for (;;) {
      if (g3 <= g4) {
        hi = x4;
        const double err = (hi - lo) / (hi + lo);
        if (err <= 1e-6) break;
        x4 = x3;
        g4 = g3;
        step /= kGolden;
        x3 = hi - step;
        g3 = f(x3);
      } else {
        lo = x3;
        const double err = (hi - lo) / (hi + lo);
        if (err <= 1e-6) break;
        x3 = x4;
        g3 = g4;
        step /= kGolden;
        x4 = lo + step;
        g4 = f(x4);
      }
    }
    return finish(0.5 * (lo + hi));
  }

  /// Rebuilds the polynomial pieces. On interval l (u = (t − t_l)/h_l ∈ [0, 1]) the spline is
  /// g(u) = Q(u) + h^m Σ_k a_k k!/(k+m)! u^{k+m}: the second part is the m-fold integral from t_l of
  /// s^(m) = Σ_k a_k u^k (known from α), and Q (degree m−1) is fixed by the spline's values at the m
  /// knots nearest the interval, less that same integral (Taylor's formula with integral remainder,
  /// valid on both sides of t_l; the integrals over neighbouring intervals are exact m-point Gauss
  /// sums). Everything is local, so rounding does not accumulate along the record.
  void build_pieces() {
    const Eigen::Index n = t_.size();
    const Eigen::Index k = y_.cols();
    const int order = 2 * m_;
    // s^(m) at the Gauss nodes of every interval: fm(l, q) per column.
    std::vector<Eigen::MatrixXd> fm(static_cast<std::size_t>(k), Eigen::MatrixXd::Zero(n - 1, m_));
    const Eigen::Index rows = n - m_;
    for (Eigen::Index l = 0; l + 1 < n; ++l) {
      for (int q = 0; q < m_; ++q) {
        for (int r = 0; r < m_; ++r) {
          const Eigen::Index i = l - m_ + 1 + r;
          if (i < 0 || i >= rows) continue;
          const double b = basis_(l, q * m_ + r);
          for (Eigen::Index j = 0; j < k; ++j) fm[static_cast<std::size_t>(j)](l, q) += alpha_(i, j) * b;
        }
      }
    }
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
    using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;
    Small gauss_vandermonde(m_, m_);
    for (int q = 0; q < m_; ++q) {
      for (int c = 0; c < m_; ++c) gauss_vandermonde(q, c) = std::pow(rule_.node[q], c);
    }
    const Eigen::PartialPivLU<Small> gauss_lu(gauss_vandermonde);
    const double inv_m1_fact = 1.0 / detail::factorial(m_ - 1);

    coefficients_.assign(static_cast<std::size_t>(k), Eigen::MatrixXd::Zero(n - 1, order));
    for (Eigen::Index l = 0; l + 1 < n; ++l) {
      const double h = t_(l + 1) - t_(l);
      const Eigen::Index j0 = std::clamp<Eigen::Index>(l - (m_ - 2) / 2, 0, n - m_);
      Small window(m_, m_);
      for (int a = 0; a < m_; ++a) {
        const double u = (t_(j0 + a) - t_(l)) / h;
        for (int c = 0; c < m_; ++c) window(a, c) = std::pow(u, c);
      }
      const Eigen::PartialPivLU<Small> window_lu(window);
      for (Eigen::Index col = 0; col < k; ++col) {
        const Eigen::MatrixXd& f = fm[static_cast<std::size_t>(col)];
        SmallVec values(m_);
        for (int q = 0; q < m_; ++q) values(q) = f(l, q);
        const SmallVec a = gauss_lu.solve(values);  // s^(m)(t_l + u h) = Σ a_c u^c
        SmallVec rhs(m_);
        for (int w = 0; w < m_; ++w) {
          const Eigen::Index j = j0 + w;
          // I_l(t_j) = ∫_{t_l}^{t_j} (t_j − σ)^{m−1}/(m−1)! s^(m)(σ) dσ.
          double integral = 0.0;
          const Eigen::Index from = std::min(j, l), to = std::max(j, l);
          for (Eigen::Index r = from; r < to; ++r) {
            const double hr = t_(r + 1) - t_(r);
            for (int q = 0; q < m_; ++q) {
              const double sigma = t_(r) + rule_.node[q] * hr;
              integral += rule_.weight[q] * hr * std::pow(t_(j) - sigma, m_ - 1) * f(r, q);
            }
          }
          integral *= inv_m1_fact * (j < l ? -1.0 : 1.0);
          rhs(w) = s_(j, col) - integral;
        }
        const SmallVec qc = window_lu.solve(rhs);
        Eigen::MatrixXd& out = coefficients_[static_cast<std::size_t>(col)];
        const double hm = std::pow(h, m_);
        for (int c = 0; c < m_; ++c) {
          out(l, c) = qc(c);
          out(l, m_ + c) = hm * a(c) * detail::factorial(c) / detail::factorial(c + m_);
        }
      }
    }
    // Right continuation: the Taylor polynomial of degree m−1 at t_{n−1} (u = 1 of the last piece),
    // in powers of v = (t − t_{n−1})/h_{n−2}.
    right_.assign(static_cast<std::size_t>(k), Eigen::VectorXd::Zero(m_));
    for (Eigen::Index col = 0; col < k; ++col) {
      const Eigen::MatrixXd& c = coefficients_[static_cast<std::size_t>(col)];
      for (int d = 0; d < m_; ++d) {
        double sum = 0.0;  // g^(d)(1)/d!
        for (int e = d; e < order; ++e) sum += c(n - 2, e) * binomial(e, d);
        right_[static_cast<std::size_t>(col)](d) = sum;
      }
    }
  }

  static double binomial(int a, int b) {
    return detail::factorial(a) / (detail::factorial(b) * detail::factorial(a - b));
  }

  /// d-th derivative with respect to u of Σ_e c_e u^e, e < count.
  static double polynomial_derivative(const double* c, Eigen::Index stride, int count, double u, int d) {
    double sum = 0.0;
    for (int e = count - 1; e >= d; --e) {
      sum = sum * u + c[e * stride] * detail::factorial(e) / detail::factorial(e - d);
    }
    return sum;
  }

  double evaluate_one(double tau, Eigen::Index col, int derivative) const {
    detail::check_derivative(derivative, "GcvSpline");
    require(std::isfinite(tau), "GcvSpline: evaluation time is not finite (", tau, ")");
    const int order = 2 * m_;
    if (derivative >= order) return 0.0;
    const Eigen::Index n = t_.size();
    const Eigen::Index l = detail::locate(t_, tau);
    const Eigen::MatrixXd& c = coefficients_[static_cast<std::size_t>(col)];
    if (l < 0 || l == n - 1) {
      if (options_.out_of_range == OutOfRange::kThrow) detail::throw_out_of_range("GcvSpline", tau, t_);
      if (derivative >= m_) return 0.0;
      if (l < 0) {  // the first piece truncated to degree m−1 is its Taylor polynomial at t_0
        const double h = t_(1) - t_(0);
        return polynomial_derivative(&c(0, 0), c.rows(), m_, (tau - t_(0)) / h, derivative) /
               std::pow(h, derivative);
      }
      const double h = t_(n - 1) - t_(n - 2);
      const Eigen::VectorXd& e = right_[static_cast<std::size_t>(col)];
      return polynomial_derivative(e.data(), 1, m_, (tau - t_(n - 1)) / h, derivative) /
             std::pow(h, derivative);
    }
    const double h = t_(l + 1) - t_(l);
    return polynomial_derivative(&c(l, 0), c.rows(), order, (tau - t_(l)) / h, derivative) /
           std::pow(h, derivative);
  }

  Eigen::VectorXd t_;
  Eigen::MatrixXd y_;
  GcvSplineOptions options_;
  int m_ = 2;
  Eigen::VectorXd w_;
  detail::GaussRule rule_;
  detail::BandedLdlt gram_{0, 0};
  Eigen::MatrixXd basis_, divided_, dwd_;
  double mfact_ = 1.0;
  Eigen::MatrixXd alpha_, s_;
  GcvFitStatistics stats_;
  std::vector<Eigen::MatrixXd> coefficients_;  // per column: (n−1) × 2m, powers of u per interval
  std::vector<Eigen::VectorXd> right_;         // per column: right continuation, powers of v
};

/// One spline per column, each with its own p — what OpenSim's GCVSplineSet does for a Storage.
/// @throws as `GcvSpline`.
inline std::vector<GcvSpline> fit_gcv_columns(const Eigen::VectorXd& t, const Eigen::MatrixXd& y,
                                              const GcvSplineOptions& options = {}) {
  std::vector<GcvSpline> out;
  out.reserve(static_cast<std::size_t>(y.cols()));
  for (Eigen::Index j = 0; j < y.cols(); ++j) out.emplace_back(t, Eigen::MatrixXd(y.col(j)), options);
  return out;
}

/// The interpolant OpenSim's ExternalForce builds for force, point and torque columns: a natural
/// cubic interpolating spline (GCVSpline of degree 3 with error variance 0) for 4 or more samples,
/// piecewise linear interpolation for 2 or 3 samples. All columns share the knots and p = 0, so one
/// multi-column spline reproduces OpenSim's per-column splines.
/// Known differences: a single-sample source (OpenSim: a Constant) is rejected; with
/// `OutOfRange::kExtrapolate` the 2–3 sample case continues as a constant (the natural spline of
/// degree 1), where OpenSim's PiecewiseLinearFunction continues the end segments.
/// @throws std::invalid_argument for fewer than 2 samples and as `GcvSpline`.
inline GcvSpline opensim_external_force_spline(const Eigen::VectorXd& t, const Eigen::MatrixXd& y,
                                               OutOfRange out_of_range = OutOfRange::kThrow) {
  require(t.size() >= 2, "opensim_external_force_spline: ", t.size(),
          " sample(s); at least 2 are needed (OpenSim would hold a single sample constant)");
  GcvSplineOptions options = GcvSplineOptions::interpolating(t.size() >= 4 ? 3 : 1);
  options.out_of_range = out_of_range;
  return GcvSpline(t, y, options);
}

}  // namespace stance::signal
