// The coordinate tree and the tree-sparse M = Lᵀ L factorization (solver/tree_cholesky.hpp) against
// dense references: the product Lᵀ L, the sparsity of L, M⁻¹X from Eigen's dense Cholesky through the
// solver's dense triangular kernels and through the packed solves, and the Schur complement of rows.

#include "support/random_model.hpp"
#include "support/scalars.hpp"
#include "support/solver_problems.hpp"

#include <stance/samples/reference_gait_model.hpp>
#include <stance/solver/constrained_solver.hpp>
#include <stance/solver/dense_kernels.hpp>
#include <stance/solver/tree_cholesky.hpp>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <limits>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// Whether j lies on the path from coordinate i up to the root (i itself included).
bool on_path(const CoordinateTree& tree, int i, int j) {
  for (int k = i; k >= 0; k = tree.parent(k))
    if (k == j) return true;
  return false;
}

/// L with M = Lᵀ L from the packed factor, as a dense lower triangle (zeros elsewhere).
template <class S> MatrixX<S> dense_factor(const TreeFactor<S>& factor) {
  MatrixX<S> L = MatrixX<S>::Zero(factor.size(), factor.size());
  factor.copy_to(L);
  return L;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("Tree-sparse Cholesky: Lᵀ L = M with M's sparsity, and M⁻¹X equals the dense solve", "[solver][tree]",
                        stance::testing::Scalars) {
  using S = TestType;
  for (std::uint64_t seed = 300; seed < 316; ++seed) {
    const Model<S> model = stance::testing::random_tree(seed, std::is_same_v<S, float> ? 15 : 40).template cast<S>();
    Data<S> data(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    INFO("seed " << seed << ", " << n << " dof");
    const VectorX<S> q = rng.vector(n).cast<S>();
    const MatrixX<S> M = crba(model, data, q);
    const CoordinateTree tree(model);
    REQUIRE(tree.size() == n);
    TreeFactor<S> factor(tree);
    // Only M's tree entries are read: the others may hold anything.
    MatrixX<S> M_read = M;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (!on_path(tree, i, j) && !on_path(tree, j, i)) M_read(i, j) = S(std::numeric_limits<double>::quiet_NaN());
    factor.factor(M_read, "test");
    const MatrixX<S> L = dense_factor(factor);
    const double tol = stance::testing::algebra_tolerance<S>();
    // No fill-in: M's zeros (coordinates on different branches) are L's zeros, exactly.
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        if (j > i) CHECK(scalar_value(L(i, j)) == 0.0);  // lower triangular
        if (j < i && !on_path(tree, i, j)) {
          CHECK(scalar_value(L(i, j)) == 0.0);
          CHECK(scalar_value(M(i, j)) == 0.0);
        }
      }
    CHECK(relative_error(MatrixX<S>(L.transpose() * L), M) < tol);

// Against Eigen's dense Cholesky in double on the same M (the scalar's rounding of M included).
    Eigen::MatrixXd Md(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) Md(i, j) = scalar_value(M(i, j));
    const Eigen::MatrixXd B = stance::testing::random_matrix(rng, n, 7, 10.0);
    const Eigen::MatrixXd expected = Md.llt().solve(B);
    // M⁻¹ = L⁻¹ L⁻ᵀ with the solver's dense kernels, which read L's zeros too.
    MatrixX<S> X = B.cast<S>();
    dense::lower_transpose_solve<S>(L, X);
    dense::lower_solve<S>(L, X);
    // Relative to the solution's scale, times κ(M) for the solve's sensitivity.
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Md).singularValues();
    const double kappa = sv(0) / sv(sv.size() - 1);
    double worst = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 7; ++j) worst = std::max(worst, std::abs(scalar_value(X(i, j)) - expected(i, j)));
    CHECK(worst <= tol * std::max(1.0, kappa / 1e3) * std::max(1.0, expected.cwiseAbs().maxCoeff()));
    // The packed solves against the dense kernels on the same L: the same substitutions, with
    // 1/L(k, k) multiplied instead of divided and L's zeros skipped, so rounding only.
    MatrixX<S> P = B.cast<S>();
    factor.transpose_solve(P);
    MatrixX<S> D = B.cast<S>();
    dense::lower_transpose_solve<S>(L, D);
    CHECK(relative_error(P, D) < tol);
    factor.solve(P);
    CHECK(relative_error(P, X) < tol * std::max(1.0, kappa / 1e3));
    // M⁻¹ itself, by the row-wise substitutions of `inverse`: the dense kernels' L⁻¹ L⁻ᵀ on the
    // identity (the same sums, in another order, so rounding times κ(M)), exactly symmetric.
    MatrixX<S> Minv(n, n), Minv_dense = MatrixX<S>::Identity(n, n);
    factor.inverse(Minv);
    dense::lower_transpose_solve<S>(L, Minv_dense);
    dense::lower_solve<S>(L, Minv_dense);
    CHECK(relative_error(Minv, Minv_dense) < tol * std::max(1.0, kappa / 1e3));
    CHECK((values(Minv).array() == values(MatrixX<S>(Minv.transpose())).array()).all());
    CHECK(relative_error(MatrixX<S>(Minv * M), MatrixX<S>(MatrixX<S>::Identity(n, n))) < tol * std::max(1.0, kappa / 1e3));
    MatrixX<S> Minv_bad(n, n + 1);
    CHECK_THROWS_WITH(factor.inverse(Minv_bad), Catch::Contains("TreeFactor::inverse: X is"));
    // Sparse right-hand sides (a muscle's R·f: a few rows, here the last coordinates), whose zero
    // rows the transposed solve skips: the same result as the dense kernels.
    MatrixX<S> Z = MatrixX<S>::Zero(n, 6);
    for (int j = 0; j < 6; ++j) Z(n - 1 - (j % 3), j) = S(1.0 + j);
    MatrixX<S> Zd = Z;
    factor.transpose_solve(Z);
    dense::lower_transpose_solve<S>(L, Zd);
    CHECK(relative_error(Z, Zd) < tol);
    // Right-hand solves on 5 rows: X L⁻¹ and X L⁻ᵀ against the dense right-hand kernels.
    const Eigen::MatrixXd G = stance::testing::random_matrix(rng, 5, n, 3.0);
    MatrixX<S> R = G.cast<S>(), Rd = G.cast<S>();
    factor.right_solve(R);
    dense::right_lower_solve<S>(L, Rd);
    CHECK(relative_error(R, Rd) < tol);
    MatrixX<S> T = G.cast<S>(), Td = G.cast<S>();
    factor.right_transpose_solve(T);
    dense::right_lower_transpose_solve<S>(L, Td);
    CHECK(relative_error(T, Td) < tol);

    // Schur complement of random rows: WᵀW with W = L⁻ᵀ Cᵀ equals C M⁻¹ Cᵀ.
    const Eigen::MatrixXd C = stance::testing::random_matrix(rng, 4, n, 1.0);
    MatrixX<S> W = C.transpose().cast<S>();
    dense::lower_transpose_solve<S>(L, W);
    const Eigen::MatrixXd schur = C * Md.llt().solve(C.transpose());
    MatrixX<S> WtW = W.transpose() * W;
    double schur_error = 0.0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) schur_error = std::max(schur_error, std::abs(scalar_value(WtW(i, j)) - schur(i, j)));
    CHECK(schur_error <= tol * std::max(1.0, kappa / 1e3) * std::max(1.0, schur.cwiseAbs().maxCoeff()));
  }
}

TEST_CASE("Tree-sparse Cholesky on the reference gait model: the coordinate tree follows the bodies", "[solver][tree]") {
  const Model<double> model = stance::samples::make_reference_gait_model();
  const CoordinateTree tree(model);
  REQUIRE(tree.size() == model.nv());
  // The root's six coordinates form a chain from −1; every other coordinate hangs below them.
  CHECK(tree.parent(0) == -1);
  for (int i = 1; i < 6; ++i) CHECK(tree.parent(i) == i - 1);
  long path_products = 0;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const Joint<double>& joint = model.joints()[static_cast<std::size_t>(b)];
    // The depth from the bodies: the coordinates of every ancestor joint, then this joint's up to k.
    int above = 0;
    for (int a = model.body(b).parent; a > 0; a = model.body(a).parent) above += model.joints()[static_cast<std::size_t>(a)].dof();
    for (int k = 0; k < joint.dof(); ++k) {
      const int i = joint.q_index() + k;
      int depth = 0;
      for (int c = i; c >= 0; c = tree.parent(c)) {
        CHECK(tree.parent(c) < c);  // parents first
        if (c != i) CHECK(tree.ancestors(i)[depth - 1] == c);  // the stored path, nearest first
        ++depth;
      }
      CHECK(depth == above + k + 1);
      CHECK(tree.depth(i) == depth);
      path_products += depth * (depth + 1) / 2;
    }
  }
  // The factor's multiply-adds (Σ d(d + 1)/2 over coordinates) against a dense Cholesky's n³/6.
  const double n = model.nv();
  INFO("tree factor " << path_products << " against dense " << n * n * n / 6.0);
  CHECK(tree.factor_cost() == static_cast<double>(path_products));
  CHECK(static_cast<double>(path_products) < n * n * n / 6.0 / 2.0);
}

TEST_CASE("Tree-sparse Cholesky refuses a matrix that is not positive definite, naming the coordinate", "[solver][tree]") {
  const Model<double> model = stance::testing::random_tree(5, 20);
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, Eigen::VectorXd::Zero(model.nv()));
  const CoordinateTree tree(model);
  const int last = model.nv() - 1;
  TreeFactor<double> factor(tree);
  auto tree_factor = [&factor](const Eigen::MatrixXd& A) { factor.factor(A, "test"); };
  // The elimination runs from the last coordinate up: the last pivot is M's own diagonal entry.
  Eigen::MatrixXd bad = M;
  bad(last, last) = -1.0;
  CHECK_THROWS_WITH(tree_factor(bad), Catch::Contains("test: M is not positive definite") &&
                                                Catch::Contains("pivot of coordinate " + std::to_string(last) + " is -1"));
  bad = M;
  bad(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(tree_factor(bad), Catch::Contains("pivot of coordinate 0 is nan"));
}

TEST_CASE("Coordinate tree: parents must come first", "[solver][tree]") {
  CHECK(CoordinateTree().size() == 0);
  CHECK(CoordinateTree().factor_cost() == 0.0);
  const CoordinateTree chain({-1, 0, 1});
  CHECK(chain.depth(2) == 3);
  CHECK(chain.factor_cost() == 1.0 + 3.0 + 6.0);
  const CoordinateTree fork({-1, 0, 0, 2});
  CHECK(fork.depth(1) == 2);
  CHECK(fork.depth(3) == 3);
  CHECK(fork.ancestors(3)[0] == 2);
  CHECK(fork.ancestors(3)[1] == 0);
  CHECK_THROWS_WITH(CoordinateTree({-1, 1}), Catch::Contains("parent of coordinate 1 is 1, expected a value in [-1, 1)"));
  CHECK_THROWS_WITH(CoordinateTree({-2}), Catch::Contains("parent of coordinate 0 is -2"));
}
