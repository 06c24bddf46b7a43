// The per-frame constrained solver (docs/design.md#constrained-solve): all columns at once against single
// columns and a dense KKT solve, superposition, the λ-only path, redundant rows, m = 0, the helper maps,
// bad input, and derivatives through the solve with autodiff.

#include "support/random_model.hpp"
#include "support/scalars.hpp"
#include "support/solver_problems.hpp"

#include <stance/solver/constrained_solver.hpp>
#include <stance/solver/sparse_columns.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <algorithm>
#include <limits>

using namespace stance;
using stance::testing::relative_error;
using stance::testing::Rng;
using stance::testing::Problem;
using stance::testing::random_problem;
using stance::testing::tree_problem;
using stance::testing::random_matrix;
using stance::testing::random_spd;

namespace {

/// The problem restricted to a maximal set of linearly independent rows of C, picked greedily in order.
Problem independent_rows(const Problem& P) {
  Problem R = P;
  R.C.resize(0, P.n());
  R.B.resize(0, P.k());
  for (Eigen::Index i = 0; i < P.m(); ++i) {
    Eigen::MatrixXd C(R.C.rows() + 1, P.n()), B(R.B.rows() + 1, P.k());
    C << R.C, P.C.row(i);
    B << R.B, P.B.row(i);
    if (Eigen::FullPivLU<Eigen::MatrixXd>(C).rank() == C.rows()) {
      R.C = C;
      R.B = B;
    }
  }
  return R;
}

/// The dense KKT system [[M, −Cᵀ], [C, 0]] [q̈; λ] = [F; B], by full-pivot LU in double.
struct Reference {
  Eigen::MatrixXd qdd, lambda;
  double condition;
};
Reference dense_kkt(const Problem& P) {
  const Eigen::Index n = P.n(), m = P.m();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m), rhs(n + m, P.k());
  K.topLeftCorner(n, n) = P.M;
  K.topRightCorner(n, m) = -P.C.transpose();
  K.bottomLeftCorner(m, n) = P.C;
  rhs << P.F, P.B;
  const Eigen::MatrixXd x = Eigen::FullPivLU<Eigen::MatrixXd>(K).solve(rhs);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner>(K).singularValues();
  return {x.topRows(n), x.bottomRows(m), sv(0) / sv(sv.size() - 1)};
}

/// The Moore–Penrose pseudo-inverse of a symmetric positive semi-definite matrix (double, by SVD),
/// dropping singular values below `tol` times the largest.
Eigen::MatrixXd pinv(const Eigen::MatrixXd& A, double tol = 1e-10) {
  Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::VectorXd inv = svd.singularValues();
  for (Eigen::Index i = 0; i < inv.size(); ++i) inv(i) = inv(i) > tol * inv(0) ? 1.0 / inv(i) : 0.0;
  return svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
}

template <class S> struct Solution {
  MatrixX<S> lambda, qdd;
};

/// Factors and solves P in scalar S, all columns at once.
template <class S> Solution<S> solve_all(ConstrainedSolver<S>& solver, const Problem& P) {
  solver.factor(P.M.cast<S>(), P.C.cast<S>());
  Solution<S> out{MatrixX<S>(P.m(), P.k()), MatrixX<S>(P.n(), P.k())};
  const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
  solver.solve(F, B, out.lambda, out.qdd);
  return out;
}

/// Tolerance for comparing the solver in S with double-precision references on an n-coordinate
/// problem of condition number κ: the larger of `algebra_tolerance` (1e-10 in double, 2e-3 in float)
/// times max(1, κ/1e3) and n ε κ. Both sides are backward-stable solves, whose relative forward errors
/// are bounded by c(n) ε κ with c(n) of order n (Higham, Accuracy and Stability, §7.1, §10.1): n ε κ is
/// that bound with c(n) = n. In double it is far below the first term (29 · 2.2e-16 · 2217 = 1.4e-11
/// against 2.2e-10), and the errors measured there are far below both (≤ 1e-12 with κ(KKT) up to 2e6,
/// because κ of the KKT matrix, whose blocks have different units, overstates the sensitivity). In
/// float the bound is reached: a 29-coordinate tree problem with κ = 2217 has error 5.2e-3, above
/// 2e-3 · κ/1e3 = 4.4e-3 and below n ε κ = 7.7e-3.
template <class S> double solve_tolerance(double condition, Eigen::Index n) {
  const double epsilon = stance::dense::value_epsilon<S>();
  return std::max(stance::testing::algebra_tolerance<S>() * std::max(1.0, condition / 1e3),
                  static_cast<double>(n) * epsilon * condition);
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("All columns at once equal single-column solves and the dense KKT solve", "[solver]",
                        stance::testing::Scalars) {
  using S = TestType;
  std::vector<Problem> problems;
  // Sizes across the 32-wide tiles of the kernels: n, m and k below, at and above one and two tiles.
  const std::vector<std::array<Eigen::Index, 3>> sizes{{1, 1, 1}, {6, 3, 5}, {20, 7, 32}, {33, 12, 33}, {70, 40, 100}};
  for (std::size_t i = 0; i < sizes.size(); ++i)
    problems.push_back(random_problem(10 + i, sizes[i][0], sizes[i][1], sizes[i][2]));
  for (int points = 1; points <= 4; ++points)
    problems.push_back(tree_problem(200 + static_cast<std::uint64_t>(points), points, 40));

  for (const Problem& P : problems) {
    const Reference ref = dense_kkt(P);
    INFO("n = " << P.n() << ", m = " << P.m() << ", k = " << P.k() << ", cond(KKT) = " << ref.condition);
    ConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()) + 2);
    const Solution<S> all = solve_all(solver, P);
    CHECK(solver.rows() == P.m());
    CHECK(solver.rank() == P.m());
    CHECK(solver.schur_condition() >= 1.0);

    // Against KKT: both solves are backward stable, so they agree to about ε κ(KKT).
    const double tol = solve_tolerance<S>(ref.condition, P.n());
    CHECK(relative_error(all.qdd, ref.qdd) < tol);
    CHECK(relative_error(all.lambda, ref.lambda) < tol);

    // Column by column with the same factorization: Eigen switches to matrix-vector kernels for one
    // column, so only the summation order differs, at rounding level.
    for (Eigen::Index j = 0; j < P.k(); ++j) {
      MatrixX<S> lambda_j(P.m(), 1), qdd_j(P.n(), 1);
      const MatrixX<S> F_j = P.F.col(j).cast<S>(), B_j = P.B.col(j).cast<S>();
      solver.solve(F_j, B_j, lambda_j, qdd_j);
      CHECK(relative_error(qdd_j, all.qdd.col(j)) < tol);
      CHECK(relative_error(lambda_j, all.lambda.col(j)) < tol);
    }

    // The solution satisfies both equations of the problem.
    const MatrixX<S> M = P.M.cast<S>(), C = P.C.cast<S>(), F = P.F.cast<S>(), B = P.B.cast<S>();
    CHECK(relative_error(MatrixX<S>(M * all.qdd), MatrixX<S>(F + C.transpose() * all.lambda)) < tol);
    CHECK(relative_error(MatrixX<S>(C * all.qdd), B) < tol);
  }
}

TEMPLATE_LIST_TEST_CASE("Superposition: the solve of summed columns is the sum of the columns' solves", "[solver]",
                        stance::testing::Scalars) {
  using S = TestType;
  for (int points = 1; points <= 4; ++points) {
    const Problem P = tree_problem(300 + static_cast<std::uint64_t>(points), points, 50);
    ConstrainedSolver<S> solver(static_cast<int>(P.n()), 12);
    const Solution<S> all = solve_all(solver, P);
    const MatrixX<S> F_sum = P.F.rowwise().sum().cast<S>(), B_sum = P.B.rowwise().sum().cast<S>();
    MatrixX<S> lambda_sum(P.m(), 1), qdd_sum(P.n(), 1);
    solver.solve(F_sum, B_sum, lambda_sum, qdd_sum);
    // Every step is linear, so the two differ only by rounding, whose scale is that of the terms summed:
    // Σ_j ‖column j‖∞. Measured ~1e-16 of it in double, ~5e-8 in float; bounds 1e-13 (≈ 500 ε) and
    // 1e-5 (≈ 100 ε).
    const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-13;
    const double scale_qdd = scalar_value(all.qdd.cwiseAbs().colwise().maxCoeff().sum());
    const double scale_lambda = scalar_value(all.lambda.cwiseAbs().colwise().maxCoeff().sum());
    INFO("points " << points << ", n = " << P.n() << ", scales " << scale_qdd << ", " << scale_lambda);
    CHECK(scalar_value((all.qdd.rowwise().sum() - qdd_sum).cwiseAbs().maxCoeff()) < tol * scale_qdd);
    CHECK(scalar_value((all.lambda.rowwise().sum() - lambda_sum).cwiseAbs().maxCoeff()) < tol * scale_lambda);
  }
}

TEMPLATE_LIST_TEST_CASE("The multipliers-only path gives the multipliers of the full solve", "[solver]",
                        stance::testing::Scalars) {
  using S = TestType;
  for (const Problem& P : {tree_problem(400, 2, 70), tree_problem(401, 4, 5), random_problem(402, 50, 35, 40)}) {
    ConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()));
    const Solution<S> all = solve_all(solver, P);
    MatrixX<S> lambda(P.m(), P.k());
    const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
    solver.solve_multipliers(F, B, lambda);
    // Bitwise: both paths run the same operations on equal data (the full solve on a copy of F).
    CHECK((values(lambda).array() == values(all.lambda).array()).all());
    // In place: λ may overwrite B, q̈ may overwrite F.
    MatrixX<S> B_then_lambda = B, F_then_qdd = F;
    solver.solve(F_then_qdd, B_then_lambda, B_then_lambda, F_then_qdd);
    CHECK((values(B_then_lambda).array() == values(all.lambda).array()).all());
    CHECK((values(F_then_qdd).array() == values(all.qdd).array()).all());
  }
}

TEMPLATE_LIST_TEST_CASE("Redundant rows: unique q̈, minimum-norm λ, the rank reported", "[solver]",
                        stance::testing::Scalars) {
  using S = TestType;
  const double tol = stance::testing::algebra_tolerance<S>();

  SECTION("a duplicated row carries half the multiplier in each copy") {
    const Problem P = random_problem(500, 20, 6, 9);
    Problem D = P;
    D.C.conservativeResize(7, Eigen::NoChange);
    D.C.row(6) = P.C.row(2);
    D.B.conservativeResize(7, Eigen::NoChange);
    D.B.row(6) = P.B.row(2);
    ConstrainedSolver<S> solver(20, 7), reduced_solver(20, 6);
    const Solution<S> dup = solve_all(solver, D), red = solve_all(reduced_solver, P);
    CHECK(solver.rows() == 7);
    CHECK(solver.rank() == 6);
    CHECK(relative_error(dup.qdd, red.qdd) < tol);
    Eigen::MatrixXd expected = values(red.lambda);
    expected.row(2) *= 0.5;
    expected.conservativeResize(7, Eigen::NoChange);
    expected.row(6) = expected.row(2);
    CHECK(relative_error(dup.lambda, expected) < tol);
  }

  SECTION("a combination of rows, with consistent and inconsistent biases") {
    Problem P = random_problem(501, 15, 5, 6);
    Rng rng(502);
    P.C.row(4) = 0.7 * P.C.row(0) - 1.3 * P.C.row(3);
    P.B.row(4) = 0.7 * P.B.row(0) - 1.3 * P.B.row(3);
    Problem R = P;
    R.C.conservativeResize(4, Eigen::NoChange);
    R.B.conservativeResize(4, Eigen::NoChange);
    ConstrainedSolver<S> solver(15, 5), reduced_solver(15, 4);
    const Solution<S> sol = solve_all(solver, P), red = solve_all(reduced_solver, R);
    CHECK(solver.rank() == 4);
    CHECK(relative_error(sol.qdd, red.qdd) < tol);
    const Eigen::MatrixXd Schur = P.C * P.M.llt().solve(P.C.transpose());
    const Eigen::MatrixXd rhs = P.B - P.C * P.M.llt().solve(P.F);
    CHECK(relative_error(sol.lambda, pinv(Schur) * rhs) < tol);
    // Inconsistent biases on the redundant row: λ is still S⁺(B − C M⁻¹F), the least-squares
    // compromise of minimum norm.
    P.B.row(4) += random_matrix(rng, 1, P.k());
    const Solution<S> ls = solve_all(solver, P);
    CHECK(solver.rank() == 4);
    CHECK(relative_error(ls.lambda, pinv(Schur) * (P.B - P.C * P.M.llt().solve(P.F))) < tol);
  }

  SECTION("three points of a free body: 9 rows of rank 6 fix its 6 accelerations") {
    // The free body carries a small chain so that n = 12 ≥ m = 9 (more rows than dof are rejected).
    Rng rng(503);
    ModelBuilder<double> builder("free_body_and_chain");
    // One draw per statement, so that the problem does not depend on the compiler's order of
    // evaluating arguments.
    const MassProperties<double> block_mass = stance::testing::random_mass(rng);
    const Transform<double> block_frame = rng.transform();
    builder.add_body("block", "ground", Joint<double>::free("root", {"rx", "ry", "rz", "tx", "ty", "tz"}), block_mass,
                     block_frame);
    const JointKind kinds[3] = {JointKind::Ball, JointKind::Universal, JointKind::Pin};
    for (int b = 1; b <= 3; ++b) {
      const std::string j = std::to_string(b);
      const Joint<double> joint = stance::testing::random_joint(rng, kinds[b - 1], "j" + j);
      const MassProperties<double> mass = stance::testing::random_mass(rng);
      const Transform<double> X_PF = rng.transform(), X_BM = rng.transform();
      builder.add_body("b" + j, b == 1 ? "block" : "b" + std::to_string(b - 1), joint, mass, X_PF, X_BM);
    }
    const Model<double> model = builder.build();
    REQUIRE(model.nv() == 12);
    Data<double> data(model);
    Problem P;
    P.M = crba(model, data, rng.vector(12, 1.5));
    P.C.resize(9, 12);
    Eigen::MatrixXd J(3, 12);
    for (int point = 0; point < 3; ++point) {
      point_jacobian(model, data, 1, rng.vector(0.2), J);
      P.C.middleRows(3 * point, 3) = J;
    }
    P.F = random_matrix(rng, 12, 4, 30.0);
    // Biases of a rigid acceleration field of the block: consistent rows, and the block's q̈ is q̈0's
    // whatever F is.
    const Eigen::MatrixXd qdd0 = random_matrix(rng, 12, 4, 2.0);
    P.B = P.C * qdd0;
    // Reference: independent rows only (two points give 5: the rotation about the line through them
    // is free; the third point adds the sixth).
    const Problem R = independent_rows(P);
    REQUIRE(R.m() == 6);
    ConstrainedSolver<S> solver(12, 9);
    const Solution<S> sol = solve_all(solver, P);
    CHECK(solver.rows() == 9);
    CHECK(solver.rank() == 6);
    // Against the exact solution of the independent rows (double KKT): comparing with a float solve of
    // them would add that solve's own rounding.
    const Reference ref = dense_kkt(R);
    const double t = solve_tolerance<S>(ref.condition, P.n());
    CHECK(relative_error(sol.qdd.topRows(6), qdd0.topRows(6)) < t);
    CHECK(relative_error(sol.qdd, ref.qdd) < t);
    const Eigen::MatrixXd Schur = P.C * P.M.llt().solve(P.C.transpose());
    CHECK(relative_error(sol.lambda, pinv(Schur) * (P.B - P.C * P.M.llt().solve(P.F))) < t);
  }

  SECTION("two points of one body at 3 rows each and a third point: 9 rows of rank ≤ 6 in a tree") {
    for (std::uint64_t seed = 510; seed < 520; ++seed) {
      const Model<double> model = stance::testing::random_tree(seed, 30);
      Data<double> data(model);
      Rng rng(seed);
      const int n = model.nv();
      Problem P;
      P.M = crba(model, data, rng.vector(n, 1.5));
      const int body = model.num_bodies() - 1;
      P.C.resize(9, n);
      Eigen::MatrixXd J(3, n);
      for (int point = 0; point < 3; ++point) {
        point_jacobian(model, data, body, rng.vector(0.2), J);
        P.C.middleRows(3 * point, 3) = J;
      }
      P.F = random_matrix(rng, n, 5, 30.0);
      P.B = P.C * random_matrix(rng, n, 5, 2.0);  // in the range of C: consistent
      const Problem R = independent_rows(P);
      const Eigen::Index rank = R.C.rows();
      INFO("seed " << seed << ", n = " << n << ", rank " << rank);
      if (n < 9) continue;
      ConstrainedSolver<S> solver(n, 9);
      const Solution<S> sol = solve_all(solver, P);
      CHECK(solver.rank() == rank);
      const Reference ref = dense_kkt(R);
      const double t = solve_tolerance<S>(ref.condition, P.n());
      CHECK(relative_error(sol.qdd, ref.qdd) < t);
      // The generalized reaction Cᵀλ is unique; λ itself is the minimum-norm one.
      CHECK(relative_error(values(sol.lambda).transpose() * P.C, ref.lambda.transpose() * R.C) < t);
      const Eigen::MatrixXd Schur = P.C * P.M.llt().solve(P.C.transpose());
      CHECK(relative_error(sol.lambda, pinv(Schur, 1e-9) * (P.B - P.C * P.M.llt().solve(P.F))) < t);
    }
  }
}

TEMPLATE_LIST_TEST_CASE("S_r⁺ by the register kernels (up to 8 independent rows) and by the tiled solves is the SVD "
                        "pseudo-inverse",
                        "[solver]", stance::testing::Scalars) {
  // Up to 8 rows with none redundant the solver substitutes column by column in registers; with a
  // redundant row, or more rows, it takes the tiled solves. Every entry point, against the SVD in
  // double; the redundant variant has an inconsistent bias (minimum-norm least-squares λ).
  using S = TestType;
  for (const int m : {1, 2, 4, 8, 9, 12}) {
    for (const bool redundant : {false, true}) {
      if (redundant && m < 3) continue;
      const int n = 30;
      Problem P = random_problem(910 + static_cast<std::uint64_t>(m), n, m, 9);
      if (redundant) {
        P.C.row(m - 1) = 0.6 * P.C.row(0) - 1.1 * P.C.row(1);
        P.B.row(m - 1) = 0.6 * P.B.row(0) - 1.1 * P.B.row(1) + 0.3 * Eigen::RowVectorXd::Ones(P.k());
      }
      const int rank = redundant ? m - 1 : m;
      const Eigen::MatrixXd Schur = P.C * P.M.llt().solve(P.C.transpose());
      const Eigen::MatrixXd rhs = P.B - P.C * P.M.llt().solve(P.F);
      const Eigen::MatrixXd expected = pinv(Schur) * rhs;
      const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Schur).singularValues();
      const double tol = solve_tolerance<S>(sv(0) / sv(rank - 1), n);
      INFO(m << " rows, rank " << rank << ", condition of the kept part " << sv(0) / sv(rank - 1));

      ConstrainedSolver<S> solver(n, m);
      const Solution<S> sol = solve_all(solver, P);
      CHECK(solver.rank() == rank);
      CHECK(relative_error(sol.lambda, expected) < tol);
      if (!redundant) CHECK(relative_error(sol.qdd, dense_kkt(P).qdd) < tol);
      MatrixX<S> lambda(m, P.k());
      solver.solve_multipliers(P.F.cast<S>(), P.B.cast<S>(), lambda);
      CHECK(relative_error(lambda, expected) < tol);
      MatrixX<S> X = rhs.cast<S>();
      solver.apply_schur_pseudo_inverse(X);
      CHECK(relative_error(X, expected) < tol);
    }
  }
}

TEMPLATE_LIST_TEST_CASE("No constraint rows: q̈ = M⁻¹F", "[solver]", stance::testing::Scalars) {
  using S = TestType;
  const Problem P = tree_problem(600, 1, 20);
  Problem U = P;
  U.C.resize(0, P.n());
  U.B.resize(0, P.k());
  ConstrainedSolver<S> solver(static_cast<int>(P.n()), 0);
  const Solution<S> sol = solve_all(solver, U);
  CHECK(solver.rows() == 0);
  CHECK(solver.rank() == 0);
  CHECK(solver.schur_condition() == 1.0);
  CHECK(sol.lambda.rows() == 0);
  const Eigen::MatrixXd expected = P.M.llt().solve(P.F);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner>(P.M).singularValues();
  CHECK(relative_error(sol.qdd, expected) < solve_tolerance<S>(sv(0) / sv(sv.size() - 1), P.n()));
}

TEMPLATE_LIST_TEST_CASE("Helper maps: Y = M⁻¹Cᵀ, M⁻¹X, G M⁻¹ and outputs G q̈ without q̈", "[solver]",
                        stance::testing::Scalars) {
  using S = TestType;
  const Problem P = tree_problem(700, 3, 45);
  const Eigen::Index n = P.n(), m = P.m(), k = P.k();
  ConstrainedSolver<S> solver(static_cast<int>(n), static_cast<int>(m));
  const Solution<S> sol = solve_all(solver, P);
  const double tol = solve_tolerance<S>(dense_kkt(P).condition, n);
  const Eigen::LLT<Eigen::MatrixXd> llt(P.M);
  CHECK(relative_error(solver.minv_ct(), llt.solve(P.C.transpose())) < tol);
  const Eigen::MatrixXd L = values(MatrixX<S>(solver.mass_factor()));
  CHECK(relative_error(L * L.transpose(), P.M) < tol);

  MatrixX<S> X = P.F.cast<S>();
  solver.apply_mass_inverse(X);
  CHECK(relative_error(X, llt.solve(P.F)) < tol);
  MatrixX<S> Minv(n, n);
  solver.mass_inverse(Minv);
  CHECK(relative_error(Minv, Eigen::MatrixXd(llt.solve(Eigen::MatrixXd::Identity(n, n)))) < tol);

  // A mass-centre-like output, 3 rows, by the λ path's maps: λ = −W F + S_r⁺ B, z = A F + A_λ S_r⁺ B,
  // every column with its own bias here.
  Rng rng(701);
  const MatrixX<S> G = random_matrix(rng, 3, n).cast<S>();
  MatrixX<S> maps(m + 3, n), A_lambda(3, m);
  maps.topRows(m).setConstant(S(std::numeric_limits<double>::quiet_NaN()));  // not read
  maps.bottomRows(3) = G;
  solver.form_output_maps(P.C.cast<S>(), maps, A_lambda);
  const Eigen::MatrixXd GMinv = llt.solve(values(G).transpose()).transpose();
  CHECK(relative_error(A_lambda, Eigen::MatrixXd(GMinv * P.C.transpose())) < tol);
  MatrixX<S> lambda = maps.topRows(m) * P.F.cast<S>(), z = maps.bottomRows(3) * P.F.cast<S>();
  for (Eigen::Index j = 0; j < k; ++j) {
    VectorX<S> beta(m), zeta(3);
    solver.bias_response(P.B.col(j).cast<S>(), A_lambda, beta, zeta);
    lambda.col(j) += beta;
    z.col(j) += zeta;
  }
  CHECK(relative_error(lambda, sol.lambda) < tol);
  CHECK(relative_error(z, MatrixX<S>(G * sol.qdd)) < tol);
  CHECK(z.cols() == k);
  // q̈ from those multipliers: M⁻¹F, then + M⁻¹Cᵀλ.
  MatrixX<S> qdd = P.F.cast<S>();
  solver.apply_mass_inverse(qdd);
  solver.recover_accelerations(qdd, lambda);
  CHECK(relative_error(qdd, sol.qdd) < tol);
  // K⁻¹Cᵀ of M = K Kᵀ: its Gram matrix is C M⁻¹ Cᵀ.
  MatrixX<S> V = P.C.transpose().cast<S>();
  solver.solve_mass_factor(V);
  CHECK(relative_error(MatrixX<S>(V.transpose() * V), Eigen::MatrixXd(P.C * llt.solve(P.C.transpose()))) < tol);

  // More rows than one tile of the right-hand solves (40 > 32), in place (G and G M⁻¹ one matrix).
  MatrixX<S> G40 = random_matrix(rng, 40, n).cast<S>();
  const Eigen::MatrixXd expected = llt.solve(values(G40).transpose()).transpose();
  solver.right_apply_mass_inverse(G40, G40);
  CHECK(relative_error(G40, expected) < tol);
}

TEMPLATE_LIST_TEST_CASE("The tree factor M = LᵀL gives the dense factor's λ, q̈, maps and rank; a chain stays dense",
                        "[solver][tree]", stance::testing::Scalars) {
  using S = TestType;
  int tree_factored = 0;
  for (std::uint64_t seed = 820; seed < 830; ++seed) {
    // tree_problem's model: the same seed gives the same random tree.
    const Model<double> model = stance::testing::random_tree(seed, 30);
    const CoordinateTree tree(model);
    Problem P = tree_problem(seed, 1 + static_cast<int>(seed % 3), 20);
    // A duplicated row: rank r = m − 1, so the redundant-row path is compared too.
    P.C.conservativeResize(P.m() + 1, Eigen::NoChange);
    P.C.row(P.m() - 1) = P.C.row(0);
    P.B.conservativeResize(P.B.rows() + 1, Eigen::NoChange);
    P.B.row(P.B.rows() - 1) = P.B.row(0);
    const Eigen::Index n = P.n(), m = P.m();
    INFO("seed " << seed << ", n = " << n << ", m = " << m << ", tree cost " << tree.factor_cost() << ", n³/6 = "
                 << double(n) * double(n) * double(n) / 6.0);
    ConstrainedSolver<S> sparse(tree, static_cast<int>(m)), dense(static_cast<int>(n), static_cast<int>(m));
    CHECK(sparse.dof() == n);
    CHECK_FALSE(dense.tree_factor());
    // The documented rule decides.
    CHECK(sparse.tree_factor() ==
          (tree.factor_cost() * ConstrainedSolver<S>::kTreeFactorMargin <= double(n) * double(n) * double(n) / 6.0));
    if (!sparse.tree_factor()) continue;
    ++tree_factored;
    const Solution<S> a = solve_all(sparse, P), b = solve_all(dense, P);
    // Two backward-stable factorizations of M differ by about ε κ(M) relative to the solution's norm:
    // 1e-12 in double up to κ(M) = 1e3, then proportionally (these random trees reach κ(M) = 4e5;
    // measured ≤ 4e-12 there); in float and for dual numbers the file's tolerance with κ(M).
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner>(P.M).singularValues();
    const double kappa = sv(0) / sv(n - 1);
    const double tol = std::is_same_v<S, double> ? 1e-12 * std::max(1.0, kappa / 1e3) : solve_tolerance<S>(kappa, n);
    INFO("κ(M) = " << kappa);
    const auto differ = [](const auto& x, const auto& y) {
      return (values(x) - values(y)).norm() / std::max(1.0, values(y).norm());
    };
    CHECK(sparse.rank() == m - 1);
    CHECK(sparse.rank() == dense.rank());
    CHECK(differ(a.lambda, b.lambda) < tol);
    CHECK(differ(a.qdd, b.qdd) < tol);
    CHECK(differ(sparse.minv_ct(), dense.minv_ct()) < tol);
    // M = LᵀL, and L is zero off the tree's paths, where M is (no fill-in).
    const MatrixX<S> L = sparse.mass_factor();
    const MatrixX<S> M = P.M.cast<S>();
    CHECK(relative_error(MatrixX<S>(L.transpose() * L), M) < stance::testing::algebra_tolerance<S>());
    for (int i = 0; i < n; ++i) {
      const int* path = tree.ancestors(i);
      for (int j = 0; j < i; ++j)
        if (std::find(path, path + tree.depth(i) - 1, j) == path + tree.depth(i) - 1) {
          CHECK(P.M(i, j) == 0.0);
          CHECK(scalar_value(L(i, j)) == 0.0);
        }
    }

    MatrixX<S> X = P.F.cast<S>(), Xd = X;
    sparse.apply_mass_inverse(X);
    dense.apply_mass_inverse(Xd);
    CHECK(differ(X, Xd) < tol);
    // M⁻¹ itself, and M⁻¹F as its product with F: the engine's q̈ with sparse columns.
    MatrixX<S> Minv(n, n), Minvd(n, n);
    sparse.mass_inverse(Minv);
    dense.mass_inverse(Minvd);
    CHECK(differ(Minv, Minvd) < tol);
    CHECK(differ(MatrixX<S>(Minv * P.F.cast<S>()), X) < tol);
    Rng rng(seed);
    const MatrixX<S> G = random_matrix(rng, 3, n).cast<S>();
    MatrixX<S> maps(m + 3, n), A_lambda(3, m), maps_d(m + 3, n), A_lambda_d(3, m);
    maps.bottomRows(3) = G;
    maps_d.bottomRows(3) = G;
    sparse.form_output_maps(P.C.cast<S>(), maps, A_lambda);
    dense.form_output_maps(P.C.cast<S>(), maps_d, A_lambda_d);
    CHECK(differ(maps, maps_d) < tol);
    CHECK(differ(A_lambda, A_lambda_d) < tol);
    // factor_rows alone on the kept M factor (ConstraintSystem::settle's re-factor).
    sparse.factor_rows(P.C.topRows(m - 1).cast<S>());
    dense.factor_rows(P.C.topRows(m - 1).cast<S>());
    CHECK(sparse.rank() == m - 1);
    CHECK(differ(sparse.minv_ct(), dense.minv_ct()) < tol);
  }
  CHECK(tree_factored >= 5);

  // A chain does the dense factor's multiply-adds: the blocked dense factor is kept, whatever n.
  for (int n : {30, 200}) {
    std::vector<int> parent(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) parent[static_cast<std::size_t>(i)] = i - 1;
    CHECK_FALSE(ConstrainedSolver<S>(CoordinateTree(parent), 3).tree_factor());
  }
}

TEST_CASE("The tree factor refuses a non-finite or indefinite M, naming the coordinate", "[solver][tree]") {
  using Catch::Contains;
  const Problem P = tree_problem(821, 1, 2);
  const CoordinateTree tree(stance::testing::random_tree(821, 30));
  ConstrainedSolver<double> solver(tree, 3);
  REQUIRE(solver.tree_factor());
  const int last = static_cast<int>(P.n()) - 1;
  Eigen::MatrixXd M = P.M;
  M(last, last) = -1.0;
  CHECK_THROWS_WITH(solver.factor(M, P.C), Contains("ConstrainedSolver::factor: M is not positive definite") &&
                                               Contains("pivot of coordinate " + std::to_string(last) + " is -1"));
  CHECK_FALSE(solver.factored());
  // Non-finite entries are refused first, off the tree's paths too (a path entry would also fail a pivot).
  M = P.M;
  M(last, last) = -1.0;
  M(0, last) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(solver.factor(M, P.C), Contains("M(0, " + std::to_string(last) + ") is not finite"));
  // A good factor after a failed one.
  solver.factor(P.M, P.C);
  CHECK(solver.factored());
}

TEST_CASE("A non-finite entry of F or B stays in its own column", "[solver]") {
  Problem P = tree_problem(800, 2, 40);
  P.F(3, 7) = std::numeric_limits<double>::quiet_NaN();
  P.B(1, 35) = std::numeric_limits<double>::infinity();
  ConstrainedSolver<double> solver(static_cast<int>(P.n()), 6);
  const Solution<double> sol = solve_all(solver, P);
  for (Eigen::Index j = 0; j < P.k(); ++j) {
    const bool bad = j == 7 || j == 35;
    CHECK(sol.lambda.col(j).allFinite() == !bad);
    CHECK(sol.qdd.col(j).allFinite() == !bad);
  }
}

TEST_CASE("Bad input throws with messages that name the problem", "[solver]") {
  using Catch::Contains;
  const Problem P = random_problem(900, 8, 3, 4);
  Eigen::MatrixXd lambda(3, 4), qdd(8, 4);

  CHECK_THROWS_AS(ConstrainedSolver<double>(-1, 0), std::invalid_argument);
  CHECK_THROWS_WITH(ConstrainedSolver<double>(-1, 0), Contains("n is -1"));
  CHECK_THROWS_WITH(ConstrainedSolver<double>(4, -2), Contains("max_rows is -2"));
  CHECK_THROWS_WITH(ConstrainedSolver<double>(4, 2, 1.5), Contains("rank_tolerance is 1.5"));

  ConstrainedSolver<double> solver(8, 4);
  CHECK_FALSE(solver.factored());
  CHECK_THROWS_WITH(solver.solve(P.F, P.B, lambda, qdd), Contains("factor() has not succeeded"));
  CHECK_THROWS_WITH(solver.solve_multipliers(P.F, P.B, lambda), Contains("factor() has not succeeded"));

  CHECK_THROWS_WITH(solver.factor(Eigen::MatrixXd::Identity(7, 8), P.C), Contains("M is 7 x 8, expected n x n = 8 x 8"));
  CHECK_THROWS_WITH(solver.factor(P.M, Eigen::MatrixXd::Zero(3, 7)), Contains("C is 3 x 7, expected m x n with n = 8"));
  CHECK_THROWS_WITH(solver.factor(P.M, Eigen::MatrixXd::Ones(5, 8)), Contains("C has 5 rows, more than max_rows = 4"));
  ConstrainedSolver<double> wide(3, 5);
  CHECK_THROWS_WITH(wide.factor(Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Ones(4, 3)),
                    Contains("C has 4 rows, more than the n = 3 degrees of freedom"));
  Eigen::MatrixXd M_nan = P.M, C_inf = P.C;
  M_nan(2, 5) = std::numeric_limits<double>::quiet_NaN();
  C_inf(1, 6) = -std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(solver.factor(M_nan, P.C), Contains("M(2, 5) is not finite"));
  CHECK_THROWS_WITH(solver.factor(P.M, C_inf), Contains("C(1, 6) is not finite (-inf)"));
  Eigen::MatrixXd M_indefinite = P.M;
  M_indefinite(4, 4) = -1.0;
  CHECK_THROWS_AS(solver.factor(M_indefinite, P.C), std::invalid_argument);
  CHECK_THROWS_WITH(solver.factor(M_indefinite, P.C),
                    Contains("M is not positive definite (Cholesky pivot of coordinate 4"));

  // A failed factorization leaves the solver unfactored; a good one makes it usable.
  CHECK_FALSE(solver.factored());
  solver.factor(P.M, P.C);
  CHECK(solver.factored());
  CHECK_THROWS_WITH(solver.factor(M_indefinite, P.C), Contains("not positive definite"));
  CHECK_THROWS_WITH(solver.solve(P.F, P.B, lambda, qdd), Contains("factor() has not succeeded"));
  solver.factor(P.M, P.C);

  CHECK_THROWS_WITH(solver.solve(P.F.topRows(7), P.B, lambda, qdd), Contains("F is 7 x 4, expected n x k with n = 8"));
  CHECK_THROWS_WITH(solver.solve(P.F, P.B.leftCols(3), lambda, qdd), Contains("B is 3 x 3, expected m x k"));
  CHECK_THROWS_WITH(solver.solve(P.F, P.B.topRows(2), lambda, qdd), Contains("B is 2 x 4, expected m x k"));
  Eigen::MatrixXd lambda_bad(3, 5), qdd_bad(7, 4);
  CHECK_THROWS_WITH(solver.solve(P.F, P.B, lambda_bad, qdd), Contains("lambda_out is 3 x 5, expected m x k = 3 x 4"));
  CHECK_THROWS_WITH(solver.solve(P.F, P.B, lambda, qdd_bad), Contains("qdd_out is 7 x 4, expected n x k = 8 x 4"));
  CHECK_THROWS_WITH(solver.solve_multipliers(P.F, P.B, lambda_bad), Contains("lambda_out is 3 x 5"));
  Eigen::MatrixXd X_bad(7, 2), G_bad(2, 7), GMinv(2, 8);
  CHECK_THROWS_WITH(solver.apply_mass_inverse(X_bad), Contains("X has 7 rows, expected n = 8"));
  Eigen::MatrixXd Minv_bad(8, 7);
  CHECK_THROWS_WITH(solver.mass_inverse(Minv_bad), Contains("Minv_out is 8 x 7, expected n x n = 8 x 8"));
  CHECK_THROWS_WITH(solver.right_apply_mass_inverse(G_bad, GMinv), Contains("G is 2 x 7, expected p x n with n = 8"));
  Eigen::MatrixXd maps(5, 8), A_lambda(2, 3), A_lambda_bad(2, 4);
  CHECK_THROWS_WITH(solver.form_output_maps(P.C, maps, A_lambda_bad),
                    Contains("A_lambda_out is 2 x 4, expected p x m = 2 x 3"));
  CHECK_THROWS_WITH(solver.form_output_maps(P.C.topRows(2), maps, A_lambda), Contains("C is 2 x 8, expected m x n = 3 x 8"));
  CHECK_THROWS_WITH(solver.form_output_maps(P.C, maps.leftCols(7), A_lambda), Contains("maps is 5 x 7, expected (m + p) x n"));
  Eigen::VectorXd beta(3), zeta(2), zeta_bad(3);
  CHECK_THROWS_WITH(solver.bias_response(P.B.col(0), A_lambda, beta, zeta_bad), Contains("zeta_out is 3 x 1, expected p x 1 = 2 x 1"));
  CHECK_THROWS_WITH(solver.bias_response(P.B.col(0).head(2), A_lambda, beta, zeta), Contains("b is 2 x 1, expected m x 1 = 3 x 1"));
  Eigen::MatrixXd qdd_short(7, 4);
  CHECK_THROWS_WITH(solver.recover_accelerations(qdd_short, lambda), Contains("qdd has 7 rows, expected n = 8"));
  CHECK_THROWS_WITH(solver.solve_mass_factor(X_bad), Contains("X has 7 rows, expected n = 8"));
  CHECK_NOTHROW(solver.solve(P.F, P.B, lambda, qdd));
}

TEST_CASE("Derivatives propagate through the factorization and the solves", "[solver][autodiff]") {
  using AD = AutoDiff1;
  for (int redundant = 0; redundant <= 1; ++redundant) {
    const Problem P = tree_problem(1000 + static_cast<std::uint64_t>(redundant), 3, 6);
    const Eigen::Index n = P.n(), m = P.m(), k = P.k();
    Rng rng(1100);
    // Directions: a symmetric dM (M stays symmetric positive definite for small t), dC, dF, dB.
    const Eigen::MatrixXd A = random_matrix(rng, n, n);
    const Eigen::MatrixXd dM = A + A.transpose(), dC = random_matrix(rng, m, n), dF = random_matrix(rng, n, k, 30.0),
                          dB = random_matrix(rng, m, k, 3.0);

    // Analytic: K x = r ⇒ K ẋ = ṙ − K̇ x, with K = [[M, −Cᵀ], [C, 0]].
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m), dK = K, r(n + m, k), dr(n + m, k);
    K << P.M, -P.C.transpose(), P.C, Eigen::MatrixXd::Zero(m, m);
    dK << dM, -dC.transpose(), dC, Eigen::MatrixXd::Zero(m, m);
    r << P.F, P.B;
    dr << dF, dB;
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
    const Eigen::MatrixXd x = lu.solve(r), dx = lu.solve(dr - dK * x);

    auto seeded_matrix = [](const Eigen::MatrixXd& X, const Eigen::MatrixXd& dX) {
      MatrixX<AD> out(X.rows(), X.cols());
      for (Eigen::Index j = 0; j < X.cols(); ++j)
        for (Eigen::Index i = 0; i < X.rows(); ++i) out(i, j) = seeded(X(i, j), dX(i, j));
      return out;
    };
    MatrixX<AD> C_ad = seeded_matrix(P.C, dC), B_ad = seeded_matrix(P.B, dB);
    if (redundant == 1) {
      // Row 1 duplicated, with its derivative: the rank stays m along the direction, and the duplicate
      // takes half of row 1's multiplier and of its derivative.
      C_ad.conservativeResize(m + 1, Eigen::NoChange);
      C_ad.row(m) = C_ad.row(1);
      B_ad.conservativeResize(m + 1, Eigen::NoChange);
      B_ad.row(m) = B_ad.row(1);
    }
    const Eigen::Index rows = C_ad.rows();
    ConstrainedSolver<AD> solver(static_cast<int>(n), static_cast<int>(rows));
    solver.factor(seeded_matrix(P.M, dM), C_ad);
    CHECK(solver.rank() == m);
    MatrixX<AD> lambda(rows, k), qdd(n, k);
    solver.solve(seeded_matrix(P.F, dF), B_ad, lambda, qdd);

    Eigen::MatrixXd lambda_expected = x.bottomRows(m), dlambda_expected = dx.bottomRows(m);
    if (redundant == 1) {
      for (Eigen::MatrixXd* Z : {&lambda_expected, &dlambda_expected}) {
        Z->row(1) *= 0.5;
        Z->conservativeResize(m + 1, Eigen::NoChange);
        Z->row(m) = Z->row(1);
      }
    }
    const double cond = dense_kkt(P).condition;
    INFO("redundant " << redundant << ", cond(KKT) = " << cond);
    // Derivatives are solves with the same matrices: the same ε κ bound, with one more factor κ from
    // the product K̇ x, so 1e-9.
    const double tol = 1e-9 * std::max(1.0, cond / 1e3);
    CHECK(relative_error(values(qdd), x.topRows(n)) < tol);
    CHECK(relative_error(values(lambda), lambda_expected) < tol);
    CHECK(relative_error(derivatives(qdd), dx.topRows(n)) < tol);
    CHECK(relative_error(derivatives(lambda), dlambda_expected) < tol);
  }
}

TEMPLATE_LIST_TEST_CASE("SparseColumns: the products over the nonzero entries equal the dense products", "[solver][sparse]",
                        stance::testing::Scalars) {
  using S = TestType;
  Rng rng(41);
  const int n = 37, k = 20, p = 7;
  // Columns of every kind: empty, one entry, a few (a muscle's R·f), dense, an entry at the first
  // and at the last row.
  MatrixX<S> F = MatrixX<S>::Zero(n, k);
  for (int j = 1; j < k; ++j) {
    const int count = j % 5 == 0 ? n : 1 + j % 6;
    for (int e = 0; e < count; ++e) F(count == n ? e : (7 * j + 11 * e) % n, j) = S(rng.uniform(-50.0, 50.0));
  }
  F(0, 3) = S(2.5);
  F(n - 1, 4) = S(-1.5);
  const MatrixX<S> A = random_matrix(rng, p, n).unaryExpr([](double x) { return S(x); });
  SparseColumns<S> columns(n, k);
  for (int j = 0; j < k; ++j) CHECK(columns.set_column(j, F.col(j)));
  int expected_nonzeros = 0;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < n; ++i) expected_nonzeros += scalar_value(F(i, j)) != 0.0 ? 1 : 0;
  CHECK(columns.nonzeros() == expected_nonzeros);
  CHECK(columns.count(0) == 0);
  MatrixX<S> Z = MatrixX<S>::Constant(p, k, S(1)), expected = Z;
  expected.noalias() += A * F;
  columns.multiply_add(Z, A);
  // The same products summed in another order: rounding only (entries ~1e2 × sums of 37 terms).
  CHECK(relative_error(Z, expected) < stance::testing::algebra_tolerance<S>());
  VectorX<S> sum = VectorX<S>::Zero(n);
  columns.add_column_sum(sum, 2, k - 2);
  CHECK(relative_error(sum, VectorX<S>(F.rightCols(k - 2).rowwise().sum())) < stance::testing::algebra_tolerance<S>());
  // 20 rows (an engine with output bodies): the same products.
  const MatrixX<S> A20 = random_matrix(rng, 20, n).unaryExpr([](double x) { return S(x); });
  MatrixX<S> Z20 = MatrixX<S>::Zero(20, k);
  columns.multiply_add(Z20, A20);
  CHECK(relative_error(Z20, MatrixX<S>(A20 * F)) < stance::testing::algebra_tolerance<S>());
  // Fewer columns of Z than stored: only those.
  MatrixX<S> Z3 = MatrixX<S>::Zero(p, 3);
  columns.multiply_add(Z3, A);
  CHECK(relative_error(Z3, MatrixX<S>(A * F.leftCols(3))) < stance::testing::algebra_tolerance<S>());
  // multiply (Z = A X) at every row count, in registers (p ≤ kRegisterRows) and beyond: the dense
  // product up to rounding, and multiply_add's bits onto a zero Z, whatever Z held before.
  for (int rows = 1; rows <= SparseColumns<S>::kRegisterRows + 2; ++rows) {
    INFO("p = " << rows);
    const MatrixX<S> Ap = random_matrix(rng, rows, n).unaryExpr([](double x) { return S(x); });
    MatrixX<S> product = MatrixX<S>::Constant(rows, k, S(7)), accumulated = MatrixX<S>::Zero(rows, k);
    columns.multiply(product, Ap);
    columns.multiply_add(accumulated, Ap);
    CHECK(relative_error(product, MatrixX<S>(Ap * F)) < stance::testing::algebra_tolerance<S>());
    CHECK((product.array() == accumulated.array()).all());
    MatrixX<S> first = MatrixX<S>::Constant(rows, 4, S(7));
    columns.multiply(first, Ap);
    CHECK((first.array() == accumulated.leftCols(4).array()).all());
  }
  CHECK_THROWS_WITH(columns.multiply(Z3, A20), Catch::Contains("SparseColumns::multiply: Z is 7 x 3 and A 20 x 37"));

  // clear() empties every column; a non-finite entry is stored and reported.
  columns.clear();
  CHECK(columns.nonzeros() == 0);
  VectorX<S> bad = F.col(1);
  bad(5) = S(std::numeric_limits<double>::infinity());
  CHECK_FALSE(columns.set_column(1, bad));
  CHECK(columns.count(1) == static_cast<int>((bad.array() != S(0)).count()));
  // A column keeps its rows while its nonzeros stay in them (stored zeros included), and finds them
  // anew when an entry outside turns nonzero, a NaN included.
  VectorX<S> x = VectorX<S>::Zero(n);
  x(3) = S(1);
  x(9) = S(2);
  x(20) = S(3);
  REQUIRE(columns.set_column(2, x));
  CHECK(columns.count(2) == 3);
  x(9) = S(0);
  x(20) = S(-4);
  REQUIRE(columns.set_column(2, x));
  CHECK(columns.count(2) == 3);
  CHECK(scalar_value(columns.values(2)[1]) == 0.0);
  CHECK(scalar_value(columns.values(2)[2]) == -4.0);
  MatrixX<S> z = MatrixX<S>::Zero(p, 3), z_expected = MatrixX<S>::Zero(p, 3);
  z_expected.col(2) = A * x;
  columns.clear();
  REQUIRE(columns.set_column(2, x));  // after clear: x's own two nonzeros
  CHECK(columns.count(2) == 2);
  x(30) = S(5);
  REQUIRE(columns.set_column(2, x));
  CHECK(columns.count(2) == 3);
  CHECK(columns.row_indices(2)[2] == 30);
  z_expected.col(2) = A * x;
  columns.multiply_add(z, A);
  CHECK(relative_error(z, z_expected) < stance::testing::algebra_tolerance<S>());
  x(31) = S(std::numeric_limits<double>::quiet_NaN());
  CHECK_FALSE(columns.set_column(2, x));
  x(31) = S(0);
  x(3) = S(std::numeric_limits<double>::quiet_NaN());  // inside the pattern
  CHECK_FALSE(columns.set_column(2, x));
  CHECK_THROWS_WITH(columns.set_column(0, VectorX<S>::Zero(n + 1)), Catch::Contains("expected 37"));
  CHECK_THROWS_WITH(columns.set_column(k, F.col(0)), Catch::Contains("column 20 is not in [0, 20)"));
}

TEMPLATE_LIST_TEST_CASE("SparseColumns::set_columns stores what set_column stores, column by column", "[solver][sparse]",
                        stance::testing::Scalars) {
  using S = TestType;
  Rng rng(43);
  const int n = 37, k = 12, first = 2;
  // Frames as an engine sees them: patterns found (frame 0), values moving inside them, some to
  // zero (frame 1), an entry outside a pattern turning nonzero (2), a NaN inside a pattern (3), an
  // infinity outside one (4), then values inside the patterns again (5). Column 4 is dense.
  MatrixX<S> F = MatrixX<S>::Zero(n, k);
  for (int j = 0; j < k; ++j) {
    const int count = j == 4 ? n : 1 + j % 6;
    for (int e = 0; e < count; ++e) F(count == n ? e : (5 * j + 13 * e) % n, j) = S(rng.uniform(-50.0, 50.0));
  }
  std::vector<MatrixX<S>> frames(6, F);
  frames[1] = F * S(0.5);
  frames[1]((5 * 7) % n, 7) = S(0);  // inside column 7's pattern
  frames[2] = frames[1];
  frames[2](36, 9) = S(3);
  frames[3] = frames[2] * S(2);
  frames[3]((5 * 3) % n, 3) = S(std::numeric_limits<double>::quiet_NaN());
  frames[4] = frames[2];
  frames[4](35, 1) = S(std::numeric_limits<double>::infinity());
  frames[5] = frames[4];
  frames[5](35, 1) = S(0);
  frames[5] *= S(-1);
  auto same = [](const S& a, const S& b) {
    const double x = scalar_value(a), y = scalar_value(b);
    return x == y || (std::isnan(x) && std::isnan(y));
  };
  // Contiguous columns (the batched test) and a block of a taller matrix (column by column).
  for (bool contiguous : {true, false}) {
    CAPTURE(contiguous);
    SparseColumns<S> one_by_one(n, first + k), batched(n, first + k);
    MatrixX<S> tall = MatrixX<S>::Zero(n + 3, k);
    for (std::size_t f = 0; f < frames.size(); ++f) {
      CAPTURE(f);
      bool expected = true;
      for (int j = 0; j < k; ++j) expected = one_by_one.set_column(first + j, frames[f].col(j)) && expected;
      tall.topRows(n) = frames[f];
      const bool got = contiguous ? batched.set_columns(first, frames[f]) : batched.set_columns(first, tall.topRows(n));
      CHECK(got == expected);
      CHECK(got == (f != 3 && f != 4));
      for (int j = first; j < first + k; ++j) {
        REQUIRE(batched.count(j) == one_by_one.count(j));
        for (int e = 0; e < batched.count(j); ++e) {
          CHECK(batched.row_indices(j)[e] == one_by_one.row_indices(j)[e]);
          CHECK(same(batched.values(j)[e], one_by_one.values(j)[e]));
        }
      }
      // The stored entries are the frame's columns: the product with the identity gives them back.
      const MatrixX<S> I = MatrixX<S>::Identity(n, n);
      MatrixX<S> back = MatrixX<S>::Zero(n, first + k);
      batched.multiply_add(back, I);
      if (got) CHECK((back.rightCols(k).array() == frames[f].array()).all());
    }
  }
  SparseColumns<S> columns(n, first + k);
  CHECK_THROWS_WITH(columns.set_columns(0, MatrixX<S>::Zero(n + 1, 2)), Catch::Contains("have 38 entries, expected 37"));
  CHECK_THROWS_WITH(columns.set_columns(first + 1, F), Catch::Contains("columns [3, 15) are not in [0, 14)"));
}

TEMPLATE_LIST_TEST_CASE("SparseColumns::set_entries stores a known pattern, and a dense column set later is tested against it",
                        "[solver][sparse]", stance::testing::Scalars) {
  using S = TestType;
  const int n = 10;
  const MatrixX<S> I = MatrixX<S>::Identity(n, n);
  auto dense = [&](const SparseColumns<S>& c, int cols) {
    MatrixX<S> back = MatrixX<S>::Zero(n, cols);
    c.multiply_add(back, I);
    return back;
  };
  SparseColumns<S> columns(n, 3);
  // A pattern with an explicit zero (a moment arm that is zero at this pose).
  const int rows[3] = {2, 5, 7};
  const S values[3] = {S(1.5), S(0), S(-3)};
  CHECK(columns.set_entries(1, 3, rows, values));
  REQUIRE(columns.count(1) == 3);
  for (int e = 0; e < 3; ++e) {
    CHECK(columns.row_indices(1)[e] == rows[e]);
    CHECK(scalar_value(columns.values(1)[e]) == scalar_value(values[e]));
  }
  VectorX<S> expected = VectorX<S>::Zero(n);
  expected(2) = S(1.5);
  expected(7) = S(-3);
  CHECK((dense(columns, 3).col(1).array() == expected.array()).all());
  CHECK(columns.count(0) == 0);

  // A dense column inside the stored rows keeps them; one outside is found anew.
  VectorX<S> x = VectorX<S>::Zero(n);
  x(5) = S(4);
  CHECK(columns.set_column(1, x));
  CHECK(columns.count(1) == 3);
  CHECK((dense(columns, 3).col(1).array() == x.array()).all());
  // The mask of a column set by entries is rebuilt for those entries: row 4 was inside the pattern
  // that set_column had stored before set_entries replaced it, and must count as outside now, or
  // the new entry at row 4 would be dropped.
  x.setZero();
  x(4) = S(2);
  x(8) = S(1);
  CHECK(columns.set_column(1, x));
  const int two[1] = {9};
  const S nine[1] = {S(9)};
  CHECK(columns.set_entries(1, 1, two, nine));
  VectorX<S> y = VectorX<S>::Zero(n);
  y(4) = S(7);
  CHECK(columns.set_column(1, y));
  CHECK(columns.count(1) == 1);
  CHECK((dense(columns, 3).col(1).array() == y.array()).all());
  // The same through the batched set_columns.
  CHECK(columns.set_entries(0, 1, two, nine));
  MatrixX<S> Y = MatrixX<S>::Zero(n, 3);
  Y(4, 0) = S(-1);
  Y(3, 2) = S(6);
  CHECK(columns.set_columns(0, Y));
  CHECK((dense(columns, 3).array() == Y.array()).all());

  // A non-finite value is stored and reported.
  const S bad[1] = {S(std::numeric_limits<double>::quiet_NaN())};
  CHECK_FALSE(columns.set_entries(2, 1, two, bad));
  CHECK(columns.count(2) == 1);
  // Copies of another set's columns: the same entries.
  SparseColumns<S> source(n, 2), copy(n, 4);
  const int source_rows[2] = {0, 9};
  const S source_values[2] = {S(2), S(-5)};
  source.set_entries(0, 2, source_rows, source_values);
  source.set_entries(1, 1, two, nine);
  CHECK(copy.set_columns(1, source));
  CHECK((dense(copy, 4).middleCols(1, 2).array() == dense(source, 2).array()).all());
  CHECK(copy.count(0) == 0);
  CHECK(copy.count(3) == 0);
  source.set_entries(1, 1, two, bad);
  CHECK_FALSE(copy.set_columns(1, source));

  const int unsorted[2] = {5, 5}, negative[1] = {-1}, beyond[1] = {10};
  CHECK_THROWS_WITH(columns.set_entries(1, 2, unsorted, values), Catch::Contains("column 1, entry 1: row 5") &&
                                                                      Catch::Contains("rows must increase"));
  CHECK_THROWS_WITH(columns.set_entries(1, 1, negative, values), Catch::Contains("column 1, entry 0: row -1 is not in [0, 10)"));
  CHECK_THROWS_WITH(columns.set_entries(1, 1, beyond, values), Catch::Contains("row 10 is not in [0, 10)"));
  CHECK_THROWS_WITH(columns.set_entries(1, 11, rows, values), Catch::Contains("column 1 has 11 entries, expected 0"));
  CHECK_THROWS_WITH(columns.set_entries(3, 1, two, nine), Catch::Contains("column 3 is not in [0, 3)"));
  CHECK_THROWS_WITH(copy.set_columns(3, source), Catch::Contains("columns [3, 5) are not in [0, 4)"));
  CHECK_THROWS_WITH(copy.set_columns(0, SparseColumns<S>(n + 1, 1)), Catch::Contains("have 11 entries, expected 10"));
}

TEST_CASE("SparseColumns keeps an autodiff entry whose value is zero but whose derivative is not", "[solver][sparse]") {
  using AD = stance::AutoDiff1;
  const int n = 4;
  VectorX<AD> x = VectorX<AD>::Zero(n);
  x(1) = AD(0.0, Eigen::Matrix<double, 1, 1>(3.0));  // 0 in value, d/dp = 3
  x(2) = AD(2.0, Eigen::Matrix<double, 1, 1>(0.0));
  SparseColumns<AD> columns(n, 1);
  REQUIRE(columns.set_column(0, x));
  CHECK(columns.count(0) == 2);
  MatrixX<AD> A(2, n), Z = MatrixX<AD>::Zero(2, 1);
  for (int i = 0; i < n; ++i) {
    A(0, i) = AD(1.0 + i, Eigen::Matrix<double, 1, 1>(0.0));
    A(1, i) = AD(-2.0 * i, Eigen::Matrix<double, 1, 1>(1.0));
  }
  columns.multiply_add(Z, A);
  const MatrixX<AD> expected = A * x;
  for (int r = 0; r < 2; ++r) {
    CHECK(Z(r, 0).value() == Approx(expected(r, 0).value()).epsilon(1e-15));
    CHECK(Z(r, 0).derivatives()(0) == Approx(expected(r, 0).derivatives()(0)).epsilon(1e-15));
  }
  CHECK(Z(0, 0).derivatives()(0) == Approx(2.0 * 3.0));  // A(0, 1) · dx₁ = 2 · 3
}
