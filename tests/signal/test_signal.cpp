// Signal processing for trials: interpolating cubic splines, Woltring's GCV smoothing splines and
// OpenSim's zero-phase Butterworth filtering, against closed forms, an independent dense solve, and
// the real OpenSim trials in data/ (row counts, time ranges and ID frame times taken from the files
// and their PROVENANCE.md).

#include <stance/signal/butterworth.hpp>
#include <stance/signal/cubic_spline_fit.hpp>
#include <stance/signal/gcv_spline.hpp>

#include <Eigen/Dense>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace stance::signal;

using stance::testing::data_path;
using stance::testing::kPi;

namespace {

/// A vector of the given values. (Eigen's comma initializer followed by .finished() and a copy makes
/// GCC 12 at -O1 warn about uninitialized storage, a false positive.)
Eigen::VectorXd vector_of(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v(i++) = x;
  return v;
}

/// Catch matcher for "the exception message contains every one of these parts".
template <class Fn> void check_throws_containing(Fn&& fn, std::vector<std::string> parts) {
  try {
    fn();
    FAIL("no exception thrown");
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    for (const auto& part : parts) {
      INFO("message: " << message);
      CHECK(message.find(part) != std::string::npos);
    }
  }
}

/// A tiny reader for OpenSim .mot/.sto tables (version=1 header, then labels, then numbers), kept
/// local so this test does not depend on the io layer.
struct TimeSeries {
  std::vector<std::string> labels;  // including "time"
  Eigen::VectorXd t;
  Eigen::MatrixXd y;  // columns after time

  Eigen::Index column(const std::string& name) const {
    for (std::size_t i = 1; i < labels.size(); ++i) {
      if (labels[i] == name) return static_cast<Eigen::Index>(i) - 1;
    }
    throw std::runtime_error("no column " + name);
  }
};

TimeSeries read_time_series(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  while (std::getline(in, line) && line.rfind("endheader", 0) != 0) {
  }
  TimeSeries table;
  std::getline(in, line);
  std::istringstream header(line);
  for (std::string word; header >> word;) table.labels.push_back(word);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<double> row;
    for (double v; ss >> v;) row.push_back(v);
    if (row.empty()) continue;
    if (row.size() != table.labels.size()) throw std::runtime_error("ragged row in " + path);
    rows.push_back(row);
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  const auto k = static_cast<Eigen::Index>(table.labels.size()) - 1;
  table.t.resize(n);
  table.y.resize(n, k);
  for (Eigen::Index i = 0; i < n; ++i) {
    table.t(i) = rows[static_cast<std::size_t>(i)][0];
    for (Eigen::Index j = 0; j < k; ++j)
      table.y(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j + 1)];
  }
  return table;
}

double rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

/// Amplitude and phase of the component at frequency f (Hz) of samples y(t), by least squares on
/// a cos + b sin + c: returns {a, b}.
std::pair<double, double> fit_sinusoid(const Eigen::VectorXd& t, const Eigen::VectorXd& y, double f) {
  Eigen::MatrixXd basis(t.size(), 3);
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    basis(i, 0) = std::cos(2.0 * kPi * f * t(i));
    basis(i, 1) = std::sin(2.0 * kPi * f * t(i));
    basis(i, 2) = 1.0;
  }
  const Eigen::Vector3d c = basis.colPivHouseholderQr().solve(y);
  return {c(0), c(1)};
}

/// Independent reference for the penalized problem min Σ w (y − f)² + p ∫ (f^(m))², n small: the
/// natural spline written as f(t) = Σ c_i |t − x_i|^(2m−1) + Σ_{k<m} d_k t^k with Σ c_i x_i^k = 0, for
/// which ∫ (f^(m))² = γ cᵀ K c, K_ij = |x_i − x_j|^(2m−1), γ = (−1)^m 2 (2m−1)! (integrate by parts m
/// times: f^(2m) = 2 (2m−1)! Σ c_i δ(t − x_i)). Stationarity gives the dense system
/// (K + p γ W⁻¹) c + T d = y, Tᵀ c = 0. Nothing here is shared with the banded code.
struct DenseSmoothingSpline {
  Eigen::VectorXd x;
  int m;
  Eigen::VectorXd c, d;
  double residual_dof = 0.0;  // tr(I − A)

  DenseSmoothingSpline(const Eigen::VectorXd& knots, const Eigen::VectorXd& y, const Eigen::VectorXd& w,
                       int half_order, double p)
      : x(knots), m(half_order) {
    const Eigen::Index n = x.size();
    double gamma = 2.0;
    for (int i = 2; i <= 2 * m - 1; ++i) gamma *= i;
    if (m % 2 == 1) gamma = -gamma;
    Eigen::MatrixXd system = Eigen::MatrixXd::Zero(n + m, n + m);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) system(i, j) = std::pow(std::abs(x(i) - x(j)), 2 * m - 1);
      system(i, i) += p * gamma / w(i);
      for (int k = 0; k < m; ++k) {
        system(i, n + k) = std::pow(x(i), k);
        system(n + k, i) = std::pow(x(i), k);
      }
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(system);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
    rhs.head(n) = y;
    const Eigen::VectorXd sol = lu.solve(rhs);
    c = sol.head(n);
    d = sol.tail(m);
    // Influence matrix: ŷ = y − p γ W⁻¹ c(y), so tr(I − A) = p γ Σ_i C_ii / w_i with C = ∂c/∂y.
    Eigen::MatrixXd identity_rhs = Eigen::MatrixXd::Zero(n + m, n);
    identity_rhs.topRows(n).setIdentity();
    const Eigen::MatrixXd dc = lu.solve(identity_rhs).topRows(n);
    for (Eigen::Index i = 0; i < n; ++i) residual_dof += p * gamma * dc(i, i) / w(i);
  }

  double operator()(double t, int derivative) const {
    const int q = 2 * m - 1;
    double sum = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      if (derivative > q) break;
      const double u = t - x(i);
      double coef = 1.0;
      for (int k = 0; k < derivative; ++k) coef *= q - k;
      const double sign = (u < 0.0 && derivative % 2 == 1) ? -1.0 : 1.0;
      sum += c(i) * coef * std::pow(std::abs(u), q - derivative) * sign;
    }
    for (int k = derivative; k < m; ++k) {
      double coef = 1.0;
      for (int j = 0; j < derivative; ++j) coef *= k - j;
      sum += d(k) * coef * std::pow(t, k - derivative);
    }
    return sum;
  }
};

Eigen::VectorXd uneven_knots(int n, double t0, double t1, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(0.6, 1.4);
  Eigen::VectorXd steps(n - 1);
  for (int i = 0; i < n - 1; ++i) steps(i) = jitter(rng);
  steps *= (t1 - t0) / steps.sum();
  Eigen::VectorXd t(n);
  t(0) = t0;
  for (int i = 1; i < n; ++i) t(i) = t(i - 1) + steps(i - 1);
  t(n - 1) = t1;
  return t;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Interpolating cubic splines
// ------------------------------------------------------------------------------------------------

TEST_CASE("not-a-knot cubic spline reproduces any cubic on uneven knots", "[signal][cubic]") {
  auto f = [](double t) { return 0.7 * t * t * t - 1.3 * t * t + 0.4 * t + 2.0; };
  auto f1 = [](double t) { return 2.1 * t * t - 2.6 * t + 0.4; };
  auto f2 = [](double t) { return 4.2 * t - 2.6; };
  for (int n : {4, 5, 9, 17}) {
    const Eigen::VectorXd t = uneven_knots(n, -1.0, 2.0, 7u + static_cast<unsigned>(n));
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y(i) = f(t(i));
    const CubicSplineFit s(t, y, CubicEnd::kNotAKnot);
    // Tolerance: exact in exact arithmetic; a few roundings of values O(10) in a tridiagonal solve.
    for (double tau = -1.0; tau <= 2.0; tau += 0.0625) {
      CHECK(s.value(tau) == Approx(f(tau)).margin(1e-12));
      CHECK(s.value(tau, 0, 1) == Approx(f1(tau)).margin(1e-11));
      CHECK(s.value(tau, 0, 2) == Approx(f2(tau)).margin(1e-10));
      CHECK(s.value(tau, 0, 3) == Approx(4.2).margin(1e-9));
    }
  }
  // Three knots: the parabola through them; two: the line.
  const Eigen::VectorXd t3 = vector_of({0.0, 0.3, 1.0});
  const Eigen::VectorXd y3 =
      vector_of({1.0, 1.0 + 0.3 - 0.09, 1.0 + 1.0 - 1.0});  // 1 + t − t²
  const CubicSplineFit p3(t3, y3, CubicEnd::kNotAKnot);
  for (double tau : {0.0, 0.1, 0.55, 1.0}) {
    CHECK(p3.value(tau) == Approx(1.0 + tau - tau * tau).margin(1e-14));
    CHECK(p3.value(tau, 0, 1) == Approx(1.0 - 2.0 * tau).margin(1e-13));
    CHECK(p3.value(tau, 0, 2) == Approx(-2.0).margin(1e-12));
  }
  const CubicSplineFit p2(vector_of({1.0, 3.0}),
                          vector_of({2.0, 6.0}));
  CHECK(p2.value(2.5) == Approx(5.0).margin(1e-14));
  CHECK(p2.value(2.5, 0, 1) == Approx(2.0).margin(1e-14));
  CHECK(p2.value(2.5, 0, 2) == 0.0);
}

TEST_CASE("natural cubic spline: lines exactly, and a natural spline given in closed form",
          "[signal][cubic]") {
  // A cubic with zero second derivative at both ends has f'' ≡ 0: a line, reproduced exactly.
  const Eigen::VectorXd t = uneven_knots(11, 0.0, 1.0, 3u);
  const Eigen::VectorXd line = (3.0 * t.array() - 0.5).matrix();
  const CubicSplineFit s_line(t, line);
  for (double tau = 0.0; tau <= 1.0; tau += 0.05) {
    CHECK(s_line.value(tau) == Approx(3.0 * tau - 0.5).margin(1e-13));
    CHECK(s_line.value(tau, 0, 1) == Approx(3.0).margin(1e-12));
    CHECK(s_line.value(tau, 0, 2) == Approx(0.0).margin(1e-10));
  }
  // g(t) = Σ c_i |t − x_i|³ + a + b t with Σ c_i = Σ c_i x_i = 0 is a natural cubic spline on the x_i
  // (cubic between knots, C², linear outside). Its samples must give back g and its derivatives.
  const Eigen::VectorXd x = t;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) c(i) = std::sin(3.0 * static_cast<double>(i));
  // Project c onto {Σ c = 0, Σ c x = 0}.
  Eigen::MatrixXd constraint(2, x.size());
  constraint.row(0).setOnes();
  constraint.row(1) = x.transpose();
  c -= constraint.transpose() * (constraint * constraint.transpose()).ldlt().solve(constraint * c);
  auto g = [&](double tau, int derivative) {
    double sum = derivative == 0 ? 0.4 - 0.8 * tau : (derivative == 1 ? -0.8 : 0.0);
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double u = tau - x(i), a = std::abs(u), sgn = u < 0.0 ? -1.0 : 1.0;
      sum += c(i) * (derivative == 0   ? a * a * a
                     : derivative == 1 ? 3.0 * a * u
                                       : 6.0 * a * (derivative == 2 ? 1.0 : sgn));
    }
    return sum;
  };
  Eigen::VectorXd y(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) y(i) = g(x(i), 0);
  const CubicSplineFit s(x, y, CubicEnd::kNatural, OutOfRange::kExtrapolate);
  // Tolerance: exact in exact arithmetic; values are O(1).
  for (double tau = -0.25; tau <= 1.25; tau += 0.01) {
    CHECK(s.value(tau) == Approx(g(tau, 0)).margin(1e-12));
    CHECK(s.value(tau, 0, 1) == Approx(g(tau, 1)).margin(1e-11));
    CHECK(s.value(tau, 0, 2) == Approx(g(tau, 2)).margin(1e-9));
  }
}

TEST_CASE("cubic splines converge as h^4 on sin(t)", "[signal][cubic]") {
  // sin'' vanishes at 0 and π, so the natural end conditions are exact there and both end kinds
  // keep the O(h⁴) interpolation error: halving h divides the maximum error by 16 asymptotically
  // (the derivative's by 8). Meshes of 41+ knots are in the asymptotic range for both end kinds
  // (coarser not-a-knot meshes are still dominated by the end intervals), so ±10 % bounds hold.
  for (CubicEnd end : {CubicEnd::kNatural, CubicEnd::kNotAKnot}) {
    auto max_error = [end](int n, int derivative) {
      const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, kPi);
      const CubicSplineFit s(t, t.array().sin().matrix(), end);
      double e = 0.0;
      for (double tau = 0.0; tau <= kPi; tau += kPi / 1000.0) {
        const double exact = derivative == 0 ? std::sin(tau) : std::cos(tau);
        e = std::max(e, std::abs(s.value(tau, 0, derivative) - exact));
      }
      return e;
    };
    const double e1 = max_error(41, 0), e2 = max_error(81, 0), e3 = max_error(161, 0);
    CHECK(e1 / e2 == Approx(16.0).epsilon(0.1));
    CHECK(e2 / e3 == Approx(16.0).epsilon(0.1));
    CHECK(max_error(81, 1) / max_error(161, 1) == Approx(8.0).epsilon(0.1));
  }
}

TEST_CASE("one factorization for many columns gives each column's own spline", "[signal][cubic]") {
  const Eigen::VectorXd t = uneven_knots(30, 0.0, 2.0, 11u);
  Eigen::MatrixXd y(30, 3);
  y.col(0) = t.array().sin();
  y.col(1) = (t.array() * t.array()).exp();
  y.col(2) = t.array().cos() * 5.0;
  for (CubicEnd end : {CubicEnd::kNatural, CubicEnd::kNotAKnot}) {
    const CubicSplineFit all(t, y, end);
    CHECK(all.num_columns() == 3);
    for (Eigen::Index j = 0; j < 3; ++j) {
      const CubicSplineFit one(t, Eigen::MatrixXd(y.col(j)), end);
      for (double tau = 0.0; tau <= 2.0; tau += 0.01) {
        for (int d = 0; d <= 2; ++d) CHECK(all.value(tau, j, d) == one.value(tau, 0, d));
      }
    }
    const Eigen::VectorXd times = vector_of({0.5, 1.5});
    const Eigen::MatrixXd table = all.evaluate(times, 1);
    CHECK(table.rows() == 2);
    CHECK(table(1, 2) == all.value(1.5, 2, 1));
  }
}

TEST_CASE("cubic spline: out-of-range evaluation and bad input are explicit errors",
          "[signal][cubic][errors]") {
  const Eigen::VectorXd t = vector_of({0.0, 0.1, 0.2, 0.3});
  const Eigen::VectorXd y = vector_of({1.0, 2.0, 0.0, 1.0});
  const CubicSplineFit s(t, y);
  check_throws_containing([&] { (void)s.value(0.31); },
                          {"CubicSplineFit", "0.31", "outside the knots", "[0, 0.3]"});
  check_throws_containing([&] { (void)s.value(-0.5); }, {"-0.5"});
  // Rounding of the end knot is accepted: up to 1e-4 of the end interval (1e-5 s here), no further.
  CHECK_NOTHROW(s.value(0.3 + 5e-6));
  CHECK_THROWS_AS(s.value(0.3 + 2e-5), std::invalid_argument);
  const CubicSplineFit e(t, y, CubicEnd::kNatural, OutOfRange::kExtrapolate);
  CHECK(e.value(0.5) == Approx(e.value(0.3) + 0.2 * e.value(0.3, 0, 1)).margin(1e-14));
  CHECK(e.value(0.5, 0, 2) == 0.0);
  CHECK(e.value(-0.2, 0, 1) == Approx(e.value(0.0, 0, 1)).margin(1e-14));

  const Eigen::VectorXd unsorted = vector_of({0.0, 0.1, 0.1, 0.3});
  check_throws_containing([&] { CubicSplineFit(unsorted, y); },
                          {"not strictly increasing at index 2", "t[1] = 0.1"});
  Eigen::VectorXd bad = y;
  bad(3) = std::nan("");
  check_throws_containing([&] { CubicSplineFit(t, bad); }, {"y(3, 0) is not finite"});
  check_throws_containing([&] { CubicSplineFit(t.head(1), y.head(1)); }, {"t has 1 samples, at least 2"});
  check_throws_containing([&] { CubicSplineFit(t, y.head(3)); }, {"y has 3 rows, t has 4"});
  check_throws_containing([&] { (void)s.value(0.1, 0, -1); }, {"derivative order -1"});
  check_throws_containing([&] { (void)s.value(0.1, 1, 0); }, {"column 1 out of range"});
  check_throws_containing([&] { (void)s.value(std::nan("")); }, {"not finite"});
}

// ------------------------------------------------------------------------------------------------
// GCV smoothing splines
// ------------------------------------------------------------------------------------------------

TEST_CASE("GCV spline with p = 0 interpolates; the cubic one is the natural cubic spline", "[signal][gcv]") {
  const Eigen::VectorXd t = uneven_knots(40, 0.0, 2.0, 5u);
  const Eigen::VectorXd y = ((3.0 * t.array()).sin() + t.array() * t.array()).matrix();
  const GcvSpline g3(t, y, GcvSplineOptions::interpolating(3));
  const CubicSplineFit natural(t, y);
  CHECK(g3.smoothing_parameter() == 0.0);
  // Two algorithms for the same spline (banded B-spline moments vs tridiagonal slopes): agreement to
  // rounding amplified by the 3rd divided differences (h ≈ 0.05: ~1e-13 / h³ in the worst place).
  for (double tau = 0.0; tau <= 2.0; tau += 0.003) {
    CHECK(g3.value(tau) == Approx(natural.value(tau)).margin(1e-11));
    CHECK(g3.value(tau, 0, 1) == Approx(natural.value(tau, 0, 1)).margin(1e-9));
    CHECK(g3.value(tau, 0, 2) == Approx(natural.value(tau, 0, 2)).margin(1e-7));
  }
  for (int degree : {1, 3, 5, 7}) {
    const GcvSpline g(t, y, GcvSplineOptions::interpolating(degree));
    for (Eigen::Index i = 0; i < t.size(); ++i) CHECK(g.value(t(i)) == Approx(y(i)).margin(1e-11));
    CHECK((g.smoothed_values() - y).norm() == 0.0);
    // A known error variance of 0 is OpenSim's default and also interpolates.
    const GcvSpline v(t, y, GcvSplineOptions::error_variance(degree, 0.0));
    CHECK(v.smoothing_parameter() == 0.0);
    // A tiny p is a tiny perturbation of the interpolant.
    const GcvSpline tiny(t, y, GcvSplineOptions::given_parameter(degree, 1e-18));
    CHECK((tiny.smoothed_values() - y).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("GCV spline reproduces polynomials of degree < m for any p", "[signal][gcv]") {
  const Eigen::VectorXd t = uneven_knots(25, 0.0, 2.0, 9u);
  for (int degree : {3, 5, 7}) {
    const int m = (degree + 1) / 2;
    auto poly = [m](double tau, int derivative) {
      // degree m−1: 1 − 0.5 t (+ 0.75 t²) (+ 0.2 t³)
      const double c[4] = {1.0, -0.5, 0.75, 0.2};
      double sum = 0.0;
      for (int k = derivative; k < m; ++k) {
        double f = 1.0;
        for (int j = 0; j < derivative; ++j) f *= k - j;
        sum += c[k] * f * std::pow(tau, k - derivative);
      }
      return sum;
    };
    Eigen::VectorXd y(t.size());
    for (Eigen::Index i = 0; i < t.size(); ++i) y(i) = poly(t(i), 0);
    for (double p : {0.0, 1e-9, 1e-4, 1.0, 1e4, 1e9}) {
      const GcvSpline g(t, y, GcvSplineOptions::given_parameter(degree, p));
      // Tolerance: the penalty vanishes on these polynomials, so the fit is exact up to rounding
      // amplified by the m-th divided differences.
      for (double tau = 0.0; tau <= 2.0; tau += 0.05) {
        CHECK(g.value(tau) == Approx(poly(tau, 0)).margin(1e-9));
        CHECK(g.value(tau, 0, 1) == Approx(poly(tau, 1)).margin(1e-7));
      }
    }
    const GcvSpline gcv(t, y, GcvSplineOptions::gcv(degree));
    CHECK(gcv.value(1.234) == Approx(poly(1.234, 0)).margin(1e-9));
  }
}

TEST_CASE("GCV spline equals a dense solve of the same penalized problem", "[signal][gcv]") {
  const int n = 14;
  const Eigen::VectorXd t = uneven_knots(n, 0.2, 1.7, 21u);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), positive(0.5, 2.0);
  Eigen::VectorXd y(n), w(n);
  for (int i = 0; i < n; ++i) {
    y(i) = std::cos(4.0 * t(i)) + 0.2 * unit(rng);
    w(i) = positive(rng);
  }
  for (int degree : {1, 3, 5, 7}) {
    const int m = (degree + 1) / 2;
    for (double p : {1e-7, 1e-4, 1e-2, 1.0}) {
      GcvSplineOptions options = GcvSplineOptions::given_parameter(degree, p);
      options.weights = w;
      options.out_of_range = OutOfRange::kExtrapolate;
      const GcvSpline g(t, y, options);
      const DenseSmoothingSpline ref(t, y, w, m, p);
      INFO("degree " << degree << " p " << p);
      // Tolerance: the dense kernel system is ill-conditioned (|t|^(2m−1) kernel, cond ~1e10 for
      // m = 4), so agreement is checked to 1e-6 relative to the data's scale (O(1)).
      for (double tau = 0.0; tau <= 1.9; tau += 0.01) {  // includes the continuation beyond the knots
        CHECK(g.value(tau) == Approx(ref(tau, 0)).margin(1e-6));
        if (m >= 2) CHECK(g.value(tau, 0, 1) == Approx(ref(tau, 1)).margin(1e-5));
        if (m >= 3) CHECK(g.value(tau, 0, 2) == Approx(ref(tau, 2)).margin(1e-4));
      }
      CHECK(g.statistics().residual_dof == Approx(ref.residual_dof).epsilon(1e-6));
      // GCV statistics follow from the residuals and the trace.
      double rss = 0.0;
      for (int i = 0; i < n; ++i) rss += w(i) * std::pow(y(i) - ref(t(i), 0), 2);
      CHECK(g.statistics().mean_squared_residual == Approx(rss / n).epsilon(1e-5));
      const double trn = ref.residual_dof / n;
      CHECK(g.statistics().gcv == Approx(rss / n / (trn * trn)).epsilon(1e-5));
    }
  }
}

TEST_CASE("GCV choice of p reduces the error against the truth on noisy samples", "[signal][gcv]") {
  const int n = 301;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 3.0);
  auto truth = [](double tau) {
    return std::sin(2.0 * kPi * 0.8 * tau) + 0.5 * std::cos(2.0 * kPi * 0.3 * tau);
  };
  auto truth1 = [](double tau) {
    return 2.0 * kPi * 0.8 * std::cos(2.0 * kPi * 0.8 * tau) -
           0.5 * 2.0 * kPi * 0.3 * std::sin(2.0 * kPi * 0.3 * tau);
  };
  std::mt19937 rng(12345);
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::VectorXd y(n), exact(n);
  for (int i = 0; i < n; ++i) {
    exact(i) = truth(t(i));
    y(i) = exact(i) + noise(rng);
  }
  const double raw_error = rms(y - exact);
  for (int degree : {3, 5}) {
    const GcvSpline g(t, y, GcvSplineOptions::gcv(degree));
    const double fit_error = rms(g.smoothed_values() - exact);
    INFO("degree " << degree << " raw " << raw_error << " fit " << fit_error << " p "
                   << g.smoothing_parameter());
    // A smoothing spline with a well-chosen p removes most white noise from a smooth signal.
    CHECK(fit_error < 0.5 * raw_error);
    CHECK_FALSE(g.statistics().at_lower_bound);
    CHECK_FALSE(g.statistics().at_upper_bound);
    CHECK(g.statistics().criterion_evaluations > 5);
    // The chosen p is a local minimum of the GCV function (golden section stops within 1e-6).
    auto gcv_at = [&](double p) {
      return GcvSpline(t, y, GcvSplineOptions::given_parameter(degree, p)).statistics().gcv;
    };
    const double p = g.smoothing_parameter();
    CHECK(g.statistics().gcv <= gcv_at(1.5 * p));
    CHECK(g.statistics().gcv <= gcv_at(p / 1.5));
    CHECK(g.statistics().gcv == Approx(gcv_at(p)).epsilon(1e-12));
    // GCV estimates the noise variance (0.05² = 0.0025) to within its sampling error (~10 % here).
    CHECK(g.statistics().error_variance == Approx(0.0025).epsilon(0.25));
    // The derivative is far better than differencing the raw samples.
    double e_spline = 0.0, e_diff = 0.0;
    for (int i = 10; i < n - 10; ++i) {
      e_spline = std::max(e_spline, std::abs(g.value(t(i), 0, 1) - truth1(t(i))));
      e_diff = std::max(e_diff, std::abs((y(i + 1) - y(i - 1)) / (t(i + 1) - t(i - 1)) - truth1(t(i))));
    }
    CHECK(e_spline < 0.2 * e_diff);
    // A known error variance (the true one) gives a fit as good.
    const GcvSpline v(t, y, GcvSplineOptions::error_variance(degree, 0.0025));
    CHECK(rms(v.smoothed_values() - exact) < 0.5 * raw_error);
  }
}

TEST_CASE("a smoothing spline with given p is the filter 1/(1 + p T w^(2m)) of Woltring's memo",
          "[signal][gcv]") {
  // Uniform samples T apart, a sinusoid far from the ends: the cubic smoothing spline's gain is exactly
  // 1/(1 + p λ(ω)) with the penalty's symbol λ = 12 (1 − cos ωT)² / (T³ (2 + cos ωT)) (second divided
  // differences over the Gram matrix of hat functions), which tends to p T ω⁴ for ωT → 0 — the
  // relation OpenSim's Signal::SmoothSpline relies on to turn a cutoff into p.
  const double dt = 1e-3, f = 5.0, omega = 2.0 * kPi * f;
  const int n = 4001;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, dt * (n - 1));
  const Eigen::VectorXd y = (omega * t.array()).cos().matrix();
  const double p = 1.0 / (dt * std::pow(omega, 4));  // gain 1/2 by the asymptotic formula
  const GcvSpline g(t, y, GcvSplineOptions::given_parameter(3, p));
  const Eigen::Index a = 1000,
                     len = 2001;  // far from both ends (the smoother's memory is ~1/ω0 = 32 samples)
  const auto [c, s] = fit_sinusoid(t.segment(a, len), g.smoothed_values().col(0).segment(a, len), f);
  const double wt = omega * dt;
  const double lambda = 12.0 * std::pow(1.0 - std::cos(wt), 2) / (std::pow(dt, 3) * (2.0 + std::cos(wt)));
  CHECK(c == Approx(1.0 / (1.0 + p * lambda)).epsilon(1e-9));
  CHECK(std::abs(s) < 1e-9);                   // zero phase
  CHECK(c == Approx(0.5).epsilon((wt * wt)));  // Woltring's continuous form, to O((ωT)²)
}

TEST_CASE("GCV spline: bad arguments and out-of-range evaluation", "[signal][gcv][errors]") {
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(8, 0.0, 0.7);
  const Eigen::VectorXd y = t.array().sin().matrix();
  check_throws_containing([&] { GcvSpline(t, y, GcvSplineOptions::gcv(4)); }, {"degree 4"});
  check_throws_containing([&] { GcvSpline(t, y, GcvSplineOptions::gcv(9)); }, {"degree 9"});
  check_throws_containing([&] { GcvSpline(t.head(5), y.head(5), GcvSplineOptions::gcv(5)); },
                          {"t has 5 samples, at least 6"});
  check_throws_containing([&] { GcvSpline(t, y, GcvSplineOptions::given_parameter(3, -1.0)); },
                          {"smoothing parameter p = -1"});
  check_throws_containing([&] { GcvSpline(t, y, GcvSplineOptions::error_variance(3, -2.0)); },
                          {"error variance = -2"});
  GcvSplineOptions weighted = GcvSplineOptions::gcv(3);
  weighted.weights = Eigen::VectorXd::Ones(8);
  weighted.weights(5) = 0.0;
  check_throws_containing([&] { GcvSpline(t, y, weighted); }, {"weights[5] = 0"});
  weighted.weights = Eigen::VectorXd::Ones(7);
  check_throws_containing([&] { GcvSpline(t, y, weighted); }, {"weights has 7 entries"});
  Eigen::VectorXd backwards = t;
  std::swap(backwards(3), backwards(4));
  check_throws_containing([&] { GcvSpline(backwards, y); }, {"not strictly increasing at index 4"});
  Eigen::VectorXd inf = y;
  inf(6) = std::numeric_limits<double>::infinity();
  check_throws_containing([&] { GcvSpline(t, inf); }, {"y(6, 0) is not finite"});

  const GcvSpline g(t, y, GcvSplineOptions::interpolating(5));
  check_throws_containing([&] { (void)g.value(0.8); }, {"GcvSpline", "outside the knots"});
  check_throws_containing([&] { (void)g.value(0.2, 0, -2); }, {"derivative order -2"});
  CHECK(g.value(0.3, 0, 6) == 0.0);  // orders ≥ 2m vanish
  // The natural continuation is the Taylor polynomial of degree m−1 at the end knot.
  GcvSplineOptions extend = GcvSplineOptions::interpolating(5);
  extend.out_of_range = OutOfRange::kExtrapolate;
  const GcvSpline e(t, y, extend);
  const double t1 = 0.7, v = e.value(t1), d1 = e.value(t1, 0, 1), d2 = e.value(t1, 0, 2);
  CHECK(e.value(0.9) == Approx(v + 0.2 * d1 + 0.5 * 0.04 * d2).margin(1e-12));
  CHECK(e.value(0.9, 0, 2) == Approx(d2).margin(1e-10));
  CHECK(e.value(0.9, 0, 3) == 0.0);
  // The pieces join C^(2m−2) at the knots: compare both sides of an interior knot.
  for (int d = 0; d <= 4; ++d) {
    CHECK(g.value(0.3 - 1e-9, 0, d) ==
          Approx(g.value(0.3 + 1e-9, 0, d)).margin(1e-6 * (1 + std::abs(g.value(0.3, 0, d)))));
  }
}

// ------------------------------------------------------------------------------------------------
// Butterworth low-pass (OpenSim's Signal::LowpassIIR)
// ------------------------------------------------------------------------------------------------

TEST_CASE("forward-backward Butterworth: steady-state gain is the squared Butterworth magnitude",
          "[signal][butterworth]") {
  // Steady state of the two passes on a sinusoid: |H|² = 1/(1 + (tan(πf/fs)/tan(πfc/fs))⁶) (3rd-order
  // Butterworth through the pre-warped bilinear transform), phase 0. The start-up transients decay as
  // the filter's slowest pole, |z| < 0.85 for fc/fs ≥ 0.06, so 400 samples in they are below
  // 0.85⁴⁰⁰ ≈ 1e-28: only rounding (~1e-13) is left in the fitted amplitude.
  const double fs = 100.0, fc = 6.0;
  const int n = 2000;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / fs);
  for (double f : {0.5, 2.0, 5.0, 6.0, 8.0, 15.0, 30.0}) {
    const Eigen::VectorXd y = (2.0 * kPi * f * t.array()).cos().matrix();
    const Eigen::MatrixXd out = lowpass_filter(t, y, fc, Padding::kNone);
    const Eigen::Index a = 400, len = n - 800;
    const auto [c, s] = fit_sinusoid(t.segment(a, len), out.col(0).segment(a, len), f);
    const double r = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
    INFO("f = " << f);
    CHECK(c == Approx(1.0 / (1.0 + std::pow(r, 6))).margin(1e-10));
    CHECK(std::abs(s) < 1e-10);
  }
  // −6 dB exactly at the cutoff: OpenSim does not correct fc for the second pass.
  const Eigen::VectorXd at_fc = (2.0 * kPi * fc * t.array()).sin().matrix();
  const auto [c6, s6] = fit_sinusoid(
      t.segment(400, 1200), lowpass_filter(t, at_fc, fc, Padding::kNone).col(0).segment(400, 1200), fc);
  CHECK(std::hypot(c6, s6) == Approx(0.5).margin(1e-10));
}

TEST_CASE("Butterworth: unit DC gain, ramps kept by the padding, zero phase", "[signal][butterworth]") {
  const double fs = 60.0, fc = 6.0;
  const int n = 211;  // the length of the gait2392 IK file
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.5, 0.5 + (n - 1) / fs);
  // DC: the start-up copies the input, and the filter's DC gain is 1 (Σ numerator = 1 + Σ denominator).
  const Eigen::VectorXd constant = Eigen::VectorXd::Constant(n, 3.25);
  for (Padding padding : {Padding::kNone, Padding::kOddReflectionHalf}) {
    CHECK((lowpass_filter(t, constant, fc, padding) - constant).cwiseAbs().maxCoeff() < 1e-12);
  }
  // A ramp: its point reflection is the same ramp, so with the padding the start-up transients
  // (decaying as 0.62^k for fc/fs = 0.1) are 105 samples away and the ramp comes out unchanged; without
  // it the ends are visibly wrong.
  const Eigen::VectorXd ramp = (2.0 * t.array() - 1.0).matrix();
  CHECK((lowpass_filter(t, ramp, fc) - ramp).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((lowpass_filter(t, ramp, fc, Padding::kNone) - ramp).cwiseAbs().maxCoeff() > 1e-3);
  // Zero phase: a symmetric pulse stays symmetric about its centre (the transients of the two passes
  // differ only where the pulse is ~0, e^(−(100/10)²/2) below its peak, and have decayed there).
  const int c = 200;
  Eigen::VectorXd pulse(2 * c + 1);
  for (int i = 0; i <= 2 * c; ++i) pulse(i) = std::exp(-0.5 * std::pow((i - c) / 6.0, 2));
  const Eigen::MatrixXd out = lowpass_filter_at_rate(pulse, fs, fc, Padding::kNone);
  double asymmetry = 0.0;
  for (int k = 1; k <= c; ++k) asymmetry = std::max(asymmetry, std::abs(out(c + k, 0) - out(c - k, 0)));
  CHECK(asymmetry < 1e-12);
  Eigen::Index peak = 0;
  out.col(0).maxCoeff(&peak);
  CHECK(peak == c);
  CHECK(out(c, 0) < 1.0);  // and it is smoothed
}

TEST_CASE("Butterworth: padding, uniformity and cutoff checks", "[signal][butterworth][errors]") {
  // Point reflection about the end samples, OpenSim's Signal::Pad.
  const Eigen::VectorXd x = vector_of({1.0, 2.0, 4.0, 8.0});
  const Eigen::MatrixXd padded = pad_odd_reflection(x, 2);
  const Eigen::VectorXd expected =
      vector_of({-2.0, 0.0, 1.0, 2.0, 4.0, 8.0, 12.0, 14.0});
  CHECK((padded.col(0) - expected).norm() == 0.0);
  // A pad longer than the signal is built by repeated reflections (Signal::Pad(int, Array&)).
  const Eigen::MatrixXd long_pad = pad_odd_reflection(x, 5);
  CHECK(long_pad.rows() == 14);
  CHECK(long_pad.middleRows(5, 4) == Eigen::MatrixXd(x));
  CHECK(long_pad(4, 0) == 0.0);  // first reflection next to the data
  CHECK(long_pad(9, 0) == 12.0);

  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(50, 0.0, 49.0 / 60.0);
  const Eigen::VectorXd y = t.array().sin().matrix();
  t(17) += 0.004;  // a frame 4 ms late: 24 % of the step
  check_throws_containing([&] { (void)lowpass_filter(t, y, 6.0); }, {"not uniform at t[17]", "mean step"});
  const Eigen::VectorXd uniform = Eigen::VectorXd::LinSpaced(50, 0.0, 49.0 / 60.0);
  check_throws_containing([&] { (void)lowpass_filter(uniform, y, 30.0); }, {"cutoff 30 Hz", "Nyquist"});
  check_throws_containing([&] { (void)lowpass_filter(uniform, y, 0.0); }, {"cutoff 0 Hz"});
  check_throws_containing([&] { (void)lowpass_filter(uniform, y, std::nan("")); }, {"cutoff nan Hz"});
  check_throws_containing([&] { (void)lowpass_filter_at_rate(y, -60.0, 6.0); }, {"sample rate -60 Hz"});
  check_throws_containing([&] { (void)opensim_lowpass_iir(y.head(3), 1.0 / 60.0, 6.0); },
                          {"3 samples, at least 4"});
  Eigen::VectorXd bad = y;
  bad(20) = std::nan("");
  check_throws_containing([&] { (void)lowpass_filter(uniform, bad, 6.0); }, {"y(20, 0) is not finite"});
  check_throws_containing([&] { (void)pad_odd_reflection(x, -1); }, {"pad = -1"});
  // Printed times (8 decimals, 600 Hz) are uniform within the tolerance.
  Eigen::VectorXd printed(601);
  for (int i = 0; i <= 600; ++i) printed(i) = std::round(i / 600.0 * 1e8) / 1e8;
  CHECK(uniform_step(printed) == Approx(1.0 / 600.0).epsilon(1e-9));
}

// ------------------------------------------------------------------------------------------------
// Real trials
// ------------------------------------------------------------------------------------------------

TEST_CASE("InverseDynamicsTool's filtering reproduces OpenSim's ID frame times",
          "[signal][butterworth][data]") {
  // OpenSim reports ID at the rows of the padded, resampled, filtered storage: both bundled ID outputs
  // must list exactly those times (8 printed decimals: 1e-8 tolerance).
  struct Case {
    std::string ik, id;
    double begin, end;
    Eigen::Index rows;
  };
  // gait2392: PROVENANCE — IK 60 Hz 0.5–4.0 s (211 rows), ID 0.4–1.6 s at 60 Hz, 6 Hz low-pass.
  // gait10dof18musc: walk_Setup_ID.xml — time_range 0 2.5, cutoff 6 Hz; IK 151 rows.
  const std::vector<Case> cases{{"walking_gait2392_subject01/subject01_walk1_ik.mot",
                                 "walking_gait2392_subject01/InverseDynamicsOutput.sto", 0.4, 1.6, 211},
                                {"walking_gait10dof18musc_subject01/subject01_walk_IK.mot",
                                 "walking_gait10dof18musc_subject01/subject01_walk_ID.sto", 0.0, 2.5, 151}};
  for (const Case& c : cases) {
    INFO(c.ik);
    const TimeSeries ik = read_time_series(data_path(c.ik));
    const TimeSeries id = read_time_series(data_path(c.id));
    REQUIRE(ik.t.size() == c.rows);
    const OpenSimFilteredTable f = opensim_filter_coordinates(ik.t, ik.y, 6.0);
    CHECK(f.pad == c.rows / 2);
    CHECK(f.resampled);  // 8-decimal times are not uniform to machine precision
    CHECK(f.dt == Approx(0.01666666).margin(1e-10));
    const auto [first, last] = opensim_tool_frames(f.times, c.begin, c.end);
    REQUIRE(last - first + 1 == id.t.size());
    for (Eigen::Index i = 0; i < id.t.size(); ++i) CHECK(f.times(first + i) == Approx(id.t(i)).margin(1e-8));
    // The filter changed the coordinates, but only by what a 6 Hz low-pass removes from gait.
    const GcvSpline q(f.times, f.values, GcvSplineOptions::interpolating(5));
    const Eigen::Index knee = ik.column("knee_angle_r");
    for (Eigen::Index r = 0; r < ik.t.size(); r += 10) {
      CHECK(std::abs(q.value(ik.t(r), knee) - ik.y(r, knee)) < 3.0);  // degrees
    }
  }
}

TEST_CASE("IK coordinate speeds against CMC's speeds (gait2392 walk)", "[signal][cubic][gcv][data]") {
  const TimeSeries ik = read_time_series(data_path("walking_gait2392_subject01/subject01_walk1_ik.mot"));
  const TimeSeries u = read_time_series(data_path("walking_gait2392_subject01/subject01_walk1_Kinematics_u.sto"));
  // PROVENANCE: IK 60 Hz, 0.5–4.0 s, 211 rows, 23 coordinates; CMC kinematics from 0.53 s.
  REQUIRE(ik.t.size() == 211);
  CHECK(ik.t(0) == 0.5);
  CHECK(ik.t(210) == 4.0);
  REQUIRE(ik.y.cols() == 23);
  REQUIRE(u.t(0) == Approx(0.53));
  const CubicSplineFit raw(ik.t, ik.y);  // docs/design.md#files: natural cubic spline of the IK angles
  const OpenSimFilteredTable f = opensim_filter_coordinates(ik.t, ik.y, 6.0);
  const GcvSpline filtered(f.times, f.values, GcvSplineOptions::interpolating(5));
  // CMC's speeds come from a forward simulation tracking RRA-adjusted kinematics (6 Hz filtered),
  // not from differentiating these IK angles, so only a loose agreement is expected: for the large
  // sagittal joint motions the speed curves must match to 20 % (raw spline) and 10 % (filtered, closer
  // to CMC's smooth input) of their RMS. A wrong time base, unit or derivative order fails by far more.
  for (const std::string name : {"hip_flexion_r", "knee_angle_r", "hip_flexion_l", "knee_angle_l"}) {
    const Eigen::Index ci = ik.column(name), cu = u.column(name);
    Eigen::VectorXd e_raw(u.t.size()), e_filtered(u.t.size());
    for (Eigen::Index r = 0; r < u.t.size(); ++r) {
      e_raw(r) = raw.value(u.t(r), ci, 1) - u.y(r, cu);
      e_filtered(r) = filtered.value(u.t(r), ci, 1) - u.y(r, cu);
    }
    const double scale = rms(u.y.col(cu));
    INFO(name << ": RMS(u) " << scale << " deg/s, raw " << rms(e_raw) << ", filtered " << rms(e_filtered));
    CHECK(rms(e_raw) < 0.2 * scale);
    CHECK(rms(e_filtered) < 0.1 * scale);
    CHECK(rms(e_filtered) < rms(e_raw));
  }
}

TEST_CASE("GRF columns: OpenSim's ExternalForce interpolant and GCV smoothing at 1 kHz",
          "[signal][gcv][data]") {
  // gait2392 PROVENANCE: GRF 600 Hz, 0–2.5 s, 1501 rows; peak vGRF ~810 N.
  const TimeSeries grf = read_time_series(data_path("walking_gait2392_subject01/subject01_walk1_grf.mot"));
  REQUIRE(grf.t.size() == 1501);
  CHECK(grf.t(0) == 0.0);
  CHECK(grf.t(1500) == 2.5);
  const Eigen::Index vy = grf.column("ground_force_vy");
  CHECK(grf.y.col(vy).maxCoeff() == Approx(810.0).epsilon(0.02));
  const GcvSpline external = opensim_external_force_spline(grf.t, grf.y);
  CHECK(external.degree() == 3);
  const CubicSplineFit natural(grf.t, grf.y);
  for (Eigen::Index r = 0; r < grf.t.size(); r += 37)
    CHECK(external.value(grf.t(r), vy) == Approx(grf.y(r, vy)).margin(1e-9));
  // At 60 Hz frame times the OpenSim interpolant is the natural cubic spline (two algorithms).
  for (double tau = 0.0; tau <= 2.5; tau += 1.0 / 60.0) {
    CHECK(external.value(tau, vy) == Approx(natural.value(tau, vy)).margin(1e-8));
    CHECK(external.value(tau, vy, 1) == Approx(natural.value(tau, vy, 1)).margin(1e-4));
  }
  // 2 or 3 samples: piecewise linear, as ExternalForce.
  const GcvSpline three = opensim_external_force_spline(grf.t.head(3), grf.y.topRows(3));
  CHECK(three.degree() == 1);
  CHECK(three.value(0.5 * (grf.t(1) + grf.t(2)), vy) ==
        Approx(0.5 * (grf.y(1, vy) + grf.y(2, vy))).margin(1e-12));
  check_throws_containing([&] { (void)opensim_external_force_spline(grf.t.head(1), grf.y.topRows(1)); },
                          {"1 sample(s)"});

  // Rajagopal running PROVENANCE: 1 kHz, 0.23–5.32 s, 5091 rows, peak vGRF ~1977 N. GCV on a 5091-
  // sample column needs the banded solution (a dense one would be 5091² per trial p).
  const TimeSeries run = read_time_series(data_path("running_rajagopal2016_subject01/subject01_grf.mot"));
  REQUIRE(run.t.size() == 5091);
  CHECK(run.t(0) == Approx(0.23));
  CHECK(run.t(5090) == Approx(5.32));
  const Eigen::Index rvy = run.column("R_ground_force_vy");
  CHECK(run.y.col(rvy).maxCoeff() == Approx(1977.0).epsilon(0.02));
  const GcvSpline smooth(run.t, Eigen::MatrixXd(run.y.col(rvy)), GcvSplineOptions::gcv(3));
  const GcvFitStatistics& st = smooth.statistics();
  CHECK_FALSE(st.at_lower_bound);
  CHECK_FALSE(st.at_upper_bound);
  CHECK(st.residual_dof > 0.0);
  CHECK(st.residual_dof < 5091.0);
  // The residual is small against the signal (the force plate data are already clean) but not zero.
  CHECK(std::sqrt(st.mean_squared_residual) > 1e-3);
  CHECK(std::sqrt(st.mean_squared_residual) < 5.0);  // N, against a 1977 N peak
}
