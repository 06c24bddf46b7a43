// The weighted least-squares solve of DESIGN §5.4: against a long-double QR solve of the stacked
// least-squares problem (a different formulation and algorithm), superposition, the hard-solve limit,
// weight-0 rows, redundant and conflicting rows, the λ-only path, and bad input.

#include "support/scalars.hpp"
#include "support/solver_problems.hpp"

#include <stance/solver/weighted_solver.hpp>

#include <Eigen/QR>
#include <catch2/catch.hpp>

using namespace stance;
using stance::testing::Problem;
using stance::testing::relative_error;
using stance::testing::Rng;

namespace {

using MatrixXld = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

/// The problem as the stacked overdetermined system A x ≈ r of DESIGN §5.4 with W in the rows and in
/// the reaction (see weighted_solver.hpp), x = [q̈; λ], solved column by column by column-pivoting
/// Householder QR in long double. Returns [q̈; W λ].
Eigen::MatrixXd stacked_reference(const Problem& P, const Eigen::VectorXd& w, const LeastSquaresWeights& lw) {
  const Eigen::Index n = P.n(), m = P.m();
  const MatrixXld W = w.cast<long double>().asDiagonal();
  const MatrixXld M = P.M.cast<long double>(), C = P.C.cast<long double>();
  const long double wE = lw.equations, wC = lw.constraints, wR = lw.regularization;
  MatrixXld A = MatrixXld::Zero(n + 2 * m, n + m), r = MatrixXld::Zero(n + 2 * m, P.k());
  A.topLeftCorner(n, n) = wE * M;
  A.block(0, n, n, m) = -wE * C.transpose() * W;
  A.block(n, 0, m, n) = wC * W * C;
  A.bottomRightCorner(m, m) = wR * MatrixXld::Identity(m, m);
  r.topRows(n) = wE * P.F.cast<long double>();
  r.middleRows(n, m) = wC * W * P.B.cast<long double>();
  MatrixXld x = Eigen::ColPivHouseholderQR<MatrixXld>(A).solve(r);
  x.bottomRows(m) = W * x.bottomRows(m);
  return x.cast<double>();
}

Eigen::VectorXd random_weights(Rng& rng, Eigen::Index m) {
  Eigen::VectorXd w(m);
  for (Eigen::Index i = 0; i < m; ++i) w(i) = 0.5 + 0.5 * rng.uniform();  // in [0, 1]
  if (m > 0) w(0) = 1.0;
  if (m > 2) w(2) = 0.0;
  return w;
}

template <class S> struct WeightedSolution {
  MatrixX<S> lambda, qdd;
};

template <class S>
WeightedSolution<S> solve_weighted(const Problem& P, const Eigen::VectorXd& w, const LeastSquaresWeights& lw = {}) {
  WeightedConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()), lw);
  solver.factor(P.M.cast<S>(), P.C.cast<S>(), w.cast<S>());
  WeightedSolution<S> out{MatrixX<S>(P.m(), P.k()), MatrixX<S>(P.n(), P.k())};
  const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
  solver.solve(F, B, out.lambda, out.qdd);
  return out;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("Weighted least squares equals a long-double QR solve of the stacked problem", "[weighted]",
                        stance::testing::Scalars) {
  using S = TestType;
  // The m × m system has condition number ≤ 1 + ‖SQS‖/w_R² ≈ w_C²‖S‖² ≲ 1e5 on these frames, so the
  // rounding error in double is ≲ 1e5 ε ≈ 2e-11 relative; the long-double reference (ε ≈ 1e-19) is
  // exact at that level. float: ten times its algebra tolerance, for the same κ.
  const double tol = std::is_same_v<S, float> ? 2e-2 : 1e-10;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Problem P = stance::testing::tree_problem(seed, 1 + static_cast<int>(seed % 3), 40);
    Rng rng(seed + 77);
    const Eigen::VectorXd w = random_weights(rng, P.m());
    const Eigen::MatrixXd ref = stacked_reference(P, w, LeastSquaresWeights());
    const WeightedSolution<S> got = solve_weighted<S>(P, w);
    CAPTURE(seed, P.n(), P.m());
    CHECK(relative_error(got.qdd, ref.topRows(P.n())) < tol);
    CHECK(relative_error(got.lambda, ref.bottomRows(P.m())) < tol);
  }
}

TEMPLATE_LIST_TEST_CASE("Weighted solve: superposition and the λ-only path", "[weighted]", stance::testing::Scalars) {
  using S = TestType;
  const double tol = stance::testing::algebra_tolerance<S>();
  const Problem P = stance::testing::tree_problem(11, 3, 37);
  Rng rng(5);
  const Eigen::VectorXd w = random_weights(rng, P.m());
  WeightedConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()));
  solver.factor(P.M.cast<S>(), P.C.cast<S>(), w.cast<S>());
  const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
  MatrixX<S> lambda(P.m(), P.k()), qdd(P.n(), P.k()), lambda_only(P.m(), P.k());
  solver.solve(F, B, lambda, qdd);
  solver.solve_multipliers(F, B, lambda_only);
  CHECK(relative_error(lambda_only, lambda) == 0.0);  // the same operations in the same order

  MatrixX<S> F_sum = F.rowwise().sum(), B_sum = B.rowwise().sum();
  MatrixX<S> lambda_sum(P.m(), 1), qdd_sum(P.n(), 1);
  solver.solve(F_sum, B_sum, lambda_sum, qdd_sum);
  const MatrixX<S> lambda_total = lambda.rowwise().sum(), qdd_total = qdd.rowwise().sum();
  CHECK(relative_error(lambda_sum, lambda_total) < tol);
  CHECK(relative_error(qdd_sum, qdd_total) < tol);
}

TEST_CASE("All weights 1 and a small w_R give the hard solve, shrunk by the stated Tikhonov term", "[weighted]") {
  for (std::uint64_t seed = 21; seed <= 24; ++seed) {
    const Problem P = stance::testing::tree_problem(seed, 2, 10);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(P.m());
    ConstrainedSolver<double> hard(static_cast<int>(P.n()), static_cast<int>(P.m()));
    hard.factor(P.M, P.C);
    Eigen::MatrixXd lambda_hard(P.m(), P.k()), qdd_hard(P.n(), P.k());
    hard.solve(P.F, P.B, lambda_hard, qdd_hard);

    // δλ = −w_R² (SQS)⁻¹ λ to first order, with Q ≈ w_C² I when w_E ≫ w_C‖Y‖: the bound below uses
    // ‖(SQS)⁻¹‖ ≤ 1/(w_C² σ_min(S)²) with a factor 2 for the higher orders and the Q ≈ w_C² I step.
    const Eigen::MatrixXd Y = P.M.llt().solve(P.C.transpose());
    const Eigen::MatrixXd S_mat = P.C * Y;
    const double sigma_min = Eigen::JacobiSVD<Eigen::MatrixXd>(S_mat).singularValues().minCoeff();
    for (double w_R : {1e-3, 1.0}) {
      LeastSquaresWeights lw;
      lw.regularization = w_R;
      const WeightedSolution<double> soft = solve_weighted<double>(P, ones, lw);
      const double shrink = w_R * w_R / (lw.constraints * lw.constraints * sigma_min * sigma_min);
      CAPTURE(seed, w_R, shrink);
      // q̈ = M⁻¹(F + Cᵀλ) moves with λ: δq̈ = Y δλ, bounded by ‖Y‖₂ times the bound on δλ.
      const double Y_norm = Eigen::JacobiSVD<Eigen::MatrixXd>(Y).singularValues()(0);
      for (Eigen::Index j = 0; j < P.k(); ++j) {
        const double scale = lambda_hard.col(j).norm();
        CHECK((soft.lambda.col(j) - lambda_hard.col(j)).norm() <= 2.0 * shrink * scale + 1e-10 * scale);
        CHECK((soft.qdd.col(j) - qdd_hard.col(j)).norm() <=
              Y_norm * 2.0 * shrink * scale + 1e-10 * qdd_hard.col(j).norm());
      }
    }
  }
}

TEST_CASE("A weight-0 row is exactly an absent row: no reaction, no effect on q̈", "[weighted]") {
  const Problem P = stance::testing::tree_problem(31, 3, 8);
  Rng rng(9);
  Eigen::VectorXd w = random_weights(rng, P.m());
  w(4) = 0.0;
  const WeightedSolution<double> with_free_row = solve_weighted<double>(P, w);
  CHECK(with_free_row.lambda.row(4).cwiseAbs().maxCoeff() == 0.0);

  Problem reduced = P;
  Eigen::VectorXd w_reduced(P.m() - 1);
  reduced.C.resize(P.m() - 1, P.n());
  reduced.B.resize(P.m() - 1, P.k());
  for (Eigen::Index i = 0, j = 0; i < P.m(); ++i) {
    if (i == 4) continue;
    reduced.C.row(j) = P.C.row(i);
    reduced.B.row(j) = P.B.row(i);
    w_reduced(j++) = w(i);
  }
  const WeightedSolution<double> without = solve_weighted<double>(reduced, w_reduced);
  CHECK(relative_error(with_free_row.qdd, without.qdd) < 1e-12);
}

TEST_CASE("Redundant and conflicting rows give a unique, finite answer, independent of row order", "[weighted]") {
  // Every row twice, the copies with contradictory biases: m = 2 × 9 rows, a conflict no q̈ satisfies.
  const Problem base = stance::testing::tree_problem(41, 3, 6);
  Problem P = base;
  P.C.resize(2 * base.m(), base.n());
  P.B.resize(2 * base.m(), base.k());
  P.C << base.C, base.C;
  P.B << base.B, base.B + Eigen::MatrixXd::Constant(base.m(), base.k(), 0.5);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(P.m());
  const WeightedSolution<double> a = solve_weighted<double>(P, w);
  CHECK(a.qdd.allFinite());
  CHECK(a.lambda.allFinite());
  CHECK(relative_error(a.qdd, stacked_reference(P, w, {}).topRows(P.n())) < 2e-9);

  Problem swapped = P;  // the copies first: the same answer, with λ permuted
  swapped.C << base.C, base.C;
  swapped.B << base.B + Eigen::MatrixXd::Constant(base.m(), base.k(), 0.5), base.B;
  const WeightedSolution<double> b = solve_weighted<double>(swapped, w);
  // Duplicated rows make S singular, so only w_R bounds κ(SQS + w_R² I) ≲ w_C²‖S‖²/w_R² ≈ 1e7 here:
  // rounding ≲ 1e7 ε ≈ 2e-9 in the worst case.
  CHECK(relative_error(a.qdd, b.qdd) < 2e-9);
  CHECK(relative_error(a.lambda.topRows(base.m()), b.lambda.bottomRows(base.m())) < 2e-9);
}

TEST_CASE("Weighted solver bad input names the problem", "[weighted]") {
  const Problem P = stance::testing::tree_problem(51, 1, 2);
  WeightedConstrainedSolver<double> solver(static_cast<int>(P.n()), 3);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(3);
  w(1) = 1.5;
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w), Catch::Contains("weight of row 1 is 1.5"));
  w(1) = -0.1;
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w), Catch::Contains("weight of row 1 is -0.1"));
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, Eigen::VectorXd::Ones(2)), Catch::Contains("2 weights for 3 rows"));
  Eigen::MatrixXd lambda(3, 2);
  CHECK_THROWS_WITH(solver.solve_multipliers(P.F, P.B, lambda), Catch::Contains("factor() has not succeeded"));
  LeastSquaresWeights bad;
  bad.regularization = 0.0;
  CHECK_THROWS_WITH(WeightedConstrainedSolver<double>(4, 2, bad), Catch::Contains("w_R must be finite and > 0"));
  CHECK_THROWS_WITH(WeightedConstrainedSolver<double>(4, 65), Catch::Contains("max_rows is 65"));
}
