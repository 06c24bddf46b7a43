#pragma once
/// The per-frame checks of iaa::Engine (engine.hpp), namespace `stance::iaa::checks`: the mass matrix's
/// Cholesky pivots against τ_M (naming the coordinate and the body its joint moves), the superposition
/// residual total − Σ others of an output, the search for the first non-finite output (naming the
/// quantity, the contributor and the row, coordinate, contact or body), and the helpers of the two-way
/// mass-centre residual. Every message starts with "iaa::Engine::analyze", the call that runs them.

#include "stance/contact/constraint_system.hpp"
#include "stance/model/model.hpp"
#include "stance/solver/constrained_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace stance::iaa::checks {

/// "coordinate 'c' (joint 'j' of body 'b')" for the messages.
template <class S> std::string describe_coordinate(const Model<S>& model, int i) {
  const Coordinate<S>& c = model.coordinate(i);
  return stance::detail::concat("coordinate '", c.name, "' (joint '", model.joints()[static_cast<std::size_t>(c.joint)].name(),
                                "' of body '", model.body(c.joint).name, "')");
}

/// Finite entries of M's lower triangle (n × n, n = model.nv()), then a Cholesky factorization of M
/// into the lower triangle of L (n × n) whose every pivot must exceed τ_M · max diag(M), τ_M =
/// `tolerance` (EngineOptions::mass_pivot_tolerance). Unblocked loops: n is a few tens, the cost
/// (n³/3) is small against the solves of every contributor, and they allocate nothing in any scalar
/// type.
/// @returns the smallest pivot over max diag(M) (1 for n = 0).
/// @throws std::invalid_argument naming the coordinates of a non-finite entry, or the coordinate of the
///         first pivot at or below the floor (or NaN), or when no diagonal entry is positive.
template <class S> double check_mass_matrix(const Model<S>& model, const MatrixX<S>& M, double tolerance, MatrixX<S>& L) {
  using std::sqrt;
  const int n = model.nv();
  for (int j = 0; j < n; ++j)
    for (int i = j; i < n; ++i)
      if (!is_finite(M(i, j)))
        require(false, "iaa::Engine::analyze: M is not finite at (", describe_coordinate(model, i), ", ",
                describe_coordinate(model, j), "): M = ", scalar_value(M(i, j)),
                "; the kinematics at this q overflowed (a coordinate of extreme value?)");
  double largest = 0.0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, scalar_value(M(i, i)));
  require(n == 0 || largest > 0.0, "iaa::Engine::analyze: M is singular: no diagonal entry is positive (largest ",
          largest, "): the model '", model.name(), "' has no mass or inertia on any coordinate");
  const double floor = tolerance * largest;
  double smallest = largest;
  for (int c = 0; c < n; ++c) {
    S d = M(c, c);
    for (int p = 0; p < c; ++p) d -= L(c, p) * L(c, p);
    const double pivot = scalar_value(d);
    // `!(pivot > floor)` also rejects NaN. The message is built only on failure: the hot path
    // allocates nothing.
    if (!(pivot > floor))
      require(false, "iaa::Engine::analyze: M is singular at ", describe_coordinate(model, c), ": its Cholesky pivot ", pivot,
              " is not above ", tolerance, " x the largest diagonal entry of M (", largest,
              "); the bodies this joint moves have (almost) no mass or inertia along it");
    smallest = std::min(smallest, pivot);
    const S root = sqrt(d);
    L(c, c) = root;
    for (int i = c + 1; i < n; ++i) {
      S x = M(i, c);
      for (int p = 0; p < c; ++p) x -= L(i, p) * L(c, p);
      L(i, c) = x / root;
    }
  }
  return n > 0 ? smallest / largest : 1.0;
}

/// The check of `check_mass_matrix` on the hard solver's own Cholesky factor of M (pivot c is
/// L(c, c)², ConstrainedSolver::mass_factor_diagonal): when a pivot is too small, `check_mass_matrix`
/// refactors M into L to name the coordinate.
/// @returns the smallest pivot over max diag(M) (1 for n = 0).
/// @throws std::invalid_argument as check_mass_matrix.
template <class S>
double check_mass_pivots(const Model<S>& model, const MatrixX<S>& M, const ConstrainedSolver<S>& solver, double tolerance,
                         MatrixX<S>& L) {
  const int n = model.nv();
  double largest = 0.0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, scalar_value(M(i, i)));
  double smallest = largest;
  for (int c = 0; c < n; ++c) {
    const double root = scalar_value(solver.mass_factor_diagonal(c));
    smallest = std::min(smallest, root * root);
  }
  if (!(smallest > tolerance * largest)) check_mass_matrix(model, M, tolerance, L);
  return n > 0 ? smallest / largest : 1.0;
}

/// Rows first … first + R − 1 of the superposition residual of X: each row's sum over the columns
/// j = 1 … k − 1 in P partial sums (over j − 1 mod P; the columns past the last multiple of P go to
/// the first), every index a compile-time constant so that all P · R sums stay in registers. Why: sums
/// kept in memory chained every column on store forwarding, and one sum per row waits on each add
/// before the next. `worst` takes the largest |total − Σ others| (a NaN too), `finite` whether all
/// were finite.
template <int R, class D>
void block_residual(const Eigen::MatrixBase<D>& X, Eigen::Index first, int k, double& worst, bool& finite) {
  using S = typename D::Scalar;
  constexpr int P = R >= 8 ? 2 : 4;  // P · R doubles in at most 8 vector registers
  S partial[P][R];
  for (int p = 0; p < P; ++p)
    for (int i = 0; i < R; ++i) partial[p][i] = S(0);
  int j = 1;
  for (; j + P <= k; j += P)
    for (int p = 0; p < P; ++p) {
      const S* column = X.derived().col(j + p).data() + first;
      for (int i = 0; i < R; ++i) partial[p][i] += column[i];
    }
  for (; j < k; ++j) {
    const S* column = X.derived().col(j).data() + first;
    for (int i = 0; i < R; ++i) partial[0][i] += column[i];
  }
  for (int i = 0; i < R; ++i) {
    S others = partial[0][i];
    for (int p = 1; p < P; ++p) others += partial[p][i];
    const double d = std::abs(scalar_value(X(first + i, 0) - others));
    finite = finite && std::isfinite(d);
    if (!(d <= worst)) worst = d;  // a NaN residual is reported, not skipped
  }
}

/// max over the rows of |X(i, 0) − Σ_{j=1}^{k−1} X(i, j)|: column 0 of X is the total of the k − 1
/// others (contributors' outputs, X with contiguous columns). By blocks of 8, 4, 2 and 1 rows, each
/// summed over the columns in registers (block_residual). `finite` becomes false if a residual is not
/// finite, which is exactly when a row holds a non-finite entry (∞ and NaN survive every sum).
template <class D> double superposition_residual(const Eigen::MatrixBase<D>& X, int k, bool& finite) {
  double worst = 0.0;
  Eigen::Index first = 0;
  for (; first + 8 <= X.rows(); first += 8) block_residual<8>(X, first, k, worst, finite);
  if (first + 4 <= X.rows()) block_residual<4>(X, first, k, worst, finite), first += 4;
  if (first + 2 <= X.rows()) block_residual<2>(X, first, k, worst, finite), first += 2;
  if (first < X.rows()) block_residual<1>(X, first, k, worst, finite);
  return worst;
}

/// Throws for the first non-finite output of a frame (`result`, an iaa::FrameResult, and the
/// multipliers λ of its active rows), contributors in order (the actuators, gravity and velocity
/// before total, which is their sum: the message then names the source), and per contributor λ, q̈
/// (when `with_qdd`), the reactions, the mass centre and the bodies. `names` are the contributors,
/// `bodies` the model's indices of the output bodies. Called when the superposition sums found a
/// non-finite output; returns without throwing if none is (the sums overflowed).
/// @throws std::invalid_argument naming the quantity, the contributor and the row, coordinate, contact
///         or body.
template <class S, class Result, class DL>
void throw_first_non_finite_output(const Model<S>& model, const contact::ConstraintSystem<S>& constraints,
                                   const std::vector<std::string>& names, const std::vector<int>& bodies,
                                   const Result& result, const Eigen::MatrixBase<DL>& lambda, bool with_qdd) {
  const int k = static_cast<int>(names.size());
  static const char* const kAxis[3] = {"x", "y", "z"};
  for (int step = 0; step < k; ++step) {
    const int j = (step + 1) % k;
    auto fail = [&](const auto& value, const auto&... what) {
      require(false, "iaa::Engine::analyze: contributor '", names[static_cast<std::size_t>(j)], "': ", what..., " is not finite (",
              scalar_value(value), ")");
    };
    for (Eigen::Index r = 0; r < lambda.rows(); ++r)
      if (!is_finite(lambda(r, j))) {
        const int owner = constraints.row_contact(static_cast<int>(r));
        if (owner >= 0)
          fail(lambda(r, j), "the multiplier λ of active row ", r, " (contact '", constraints.contacts()[static_cast<std::size_t>(owner)].name, "')");
        else
          fail(lambda(r, j), "the multiplier λ of active row ", r, " (",
               constraints.model_row_name(static_cast<int>(r - lambda.rows()) + constraints.model_rows()), ")");
      }
    if (with_qdd)
      for (int i = 0; i < model.nv(); ++i)
        if (!is_finite(result.qdd(i, j))) fail(result.qdd(i, j), "q̈ of coordinate '", model.coordinate(i).name, "'");
    for (std::size_t c = 0; c < result.reactions.size(); ++c)
      for (int i = 0; i < 6; ++i)
        if (!is_finite(result.reactions[c](i, j)))
          fail(result.reactions[c](i, j), "the reaction ", i < 3 ? "moment" : "force", " ", kAxis[i % 3], " of contact '",
               constraints.contacts()[c].name, "'");
    for (int i = 0; i < 3; ++i)
      if (!is_finite(result.com(i, j))) fail(result.com(i, j), "the whole-body mass-centre acceleration ", kAxis[i]);
    for (std::size_t b = 0; b < bodies.size(); ++b)
      for (int i = 0; i < 6; ++i)
        if (!is_finite(result.bodies[b](i, j)))
          fail(result.bodies[b](i, j), i < 3 ? "the angular" : "the mass-centre linear", " acceleration ", kAxis[i % 3],
               " of body '", model.body(bodies[b]).name, "'");
  }
}

/// max |x_i| over n doubles, NaN if one is NaN, in 8 independent lanes: a single running maximum
/// waits on every comparison before the next.
inline double largest_magnitude(const double* x, Eigen::Index n) {
  constexpr int kLanes = 8;
  double lane[kLanes] = {};
  bool nan = false;
  Eigen::Index i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (int l = 0; l < kLanes; ++l) {
      const double a = std::abs(x[i + l]);
      lane[l] = a > lane[l] ? a : lane[l];
      nan = nan | (a != a);
    }
  for (; i < n; ++i) {
    const double a = std::abs(x[i]);
    lane[0] = a > lane[0] ? a : lane[0];
    nan = nan | (a != a);
  }
  double largest = 0.0;
  for (double a : lane) largest = a > largest ? a : largest;
  return nan ? std::numeric_limits<double>::quiet_NaN() : largest;
}

/// The values of a matrix of S as doubles, an expression (the identity for double itself).
template <class D> auto values_of(const Eigen::MatrixBase<D>& X) {
  return X.unaryExpr([](const typename D::Scalar& x) { return scalar_value(x); });
}

}  // namespace stance::iaa::checks
