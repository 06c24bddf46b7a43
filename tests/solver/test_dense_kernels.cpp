// The dense kernels of solver/dense_kernels.hpp against plain Eigen products and solves in every
// scalar (values, and for the autodiff scalar the derivatives too), and dispatch_fixed.
//
// Tolerances come from the standard rounding-error bounds (Higham 2002): an inner product of length
// p in precision ε is off by at most γ_p Σ|a_i||b_i| with γ_p = pε/(1 − pε) (§3.1); a triangular
// solve and a Cholesky factorization are backward stable with the same γ_n constants (Thms 8.5,
// 10.3). The kernels and Eigen's reference reorder the same sums, so each side carries such an error
// and their difference at most twice it; ε is the value type's (dense::value_epsilon), and the
// derivatives of a dual number follow the same operations, so the same bounds hold for them.

#include "support/scalars.hpp"
#include "support/solver_problems.hpp"

#include <stance/solver/dense_kernels.hpp>
#include <stance/solver/dispatch.hpp>

#include <catch2/catch.hpp>

#include <array>
#include <limits>
#include <vector>

using namespace stance;
using stance::testing::relative_error;
using stance::testing::Rng;
using stance::testing::random_matrix;
using stance::testing::random_spd;

// Helpers and test cases in a namespace of their own: the file shares a unity source with the other
// solver tests.
namespace dense_kernels_test {

/// A matrix of S with the values of X and, for the autodiff scalar, the derivatives dX.
template <class S> MatrixX<S> with_derivatives(const Eigen::MatrixXd& X, const Eigen::MatrixXd& dX) {
  MatrixX<S> out(X.rows(), X.cols());
  for (Eigen::Index j = 0; j < X.cols(); ++j)
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      if constexpr (std::is_arithmetic_v<S>) {
        out(i, j) = static_cast<S>(X(i, j));
      } else {
        out(i, j) = seeded(X(i, j), dX(i, j));
      }
    }
  return out;
}

/// A random matrix of S: values and derivatives uniform in [−scale, scale].
template <class S> MatrixX<S> random_scalars(Rng& rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  const Eigen::MatrixXd X = random_matrix(rng, rows, cols, scale);
  const Eigen::MatrixXd dX = random_matrix(rng, rows, cols, scale);
  return with_derivatives<S>(X, dX);
}

/// relative_error of the derivatives (0 for float and double).
template <class S, class A, class B> double derivative_error(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  if constexpr (std::is_arithmetic_v<S>) {
    return 0.0;
  } else {
    Eigen::MatrixXd da(a.rows(), a.cols()), db(b.rows(), b.cols());
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      for (Eigen::Index i = 0; i < a.rows(); ++i) {
        da(i, j) = a(i, j).derivatives()(0);
        db(i, j) = b(i, j).derivatives()(0);
      }
    return relative_error(da, db);
  }
}

template <class S> double epsilon() { return dense::value_epsilon<S>(); }

/// Products of entries in [−1, 1] with depth p, onto an X of such entries: each entry's error is at
/// most γ_(p+1) (p + 1) per side (the sum of p + 1 terms of size ≤ 1), normalized by max(1, |x|) ≥ 1.
/// Derivatives: d(AB) = dA B + A dB has twice the terms, so 4 times the bound.
template <class S> double product_tolerance(Eigen::Index p) {
  const double q = static_cast<double>(p + 1);
  return 2.0 * 1.01 * q * q * epsilon<S>();
}

TEMPLATE_LIST_TEST_CASE("add_product and subtract_product equal Eigen's products, for every transposition and tiled sizes",
                        "[dense]", stance::testing::Scalars) {
  using S = TestType;
  Rng rng(11);
  // (rows, depth, cols): one tile; several tiles of X with an unsplit depth (37 < 48); a split depth.
  const std::array<std::array<Eigen::Index, 3>, 4> shapes{{{3, 4, 5}, {40, 37, 70}, {33, 50, 9}, {1, 0, 2}}};
  for (const auto& shape : shapes) {
    const Eigen::Index r = shape[0], p = shape[1], k = shape[2];
    CAPTURE(r, p, k);
    const MatrixX<S> A = random_scalars<S>(rng, r, p), B = random_scalars<S>(rng, p, k);
    const MatrixX<S> At = A.transpose(), Bt = B.transpose();
    const MatrixX<S> X0 = random_scalars<S>(rng, r, k);
    const MatrixX<S> sum = X0 + A * B, difference = X0 - A * B;
    const double tol = product_tolerance<S>(p);
    MatrixX<S> X = X0;
    dense::add_product(X, A, B);
    CHECK(relative_error(X, sum) < tol);
    CHECK(derivative_error<S>(X, sum) < 4.0 * tol);
    X = X0;
    dense::add_product(X, At.transpose(), B);
    CHECK(relative_error(X, sum) < tol);
    X = X0;
    dense::add_product(X, A, Bt.transpose());
    CHECK(relative_error(X, sum) < tol);
    X = X0;
    dense::add_product(X, At.transpose(), Bt.transpose());
    CHECK(relative_error(X, sum) < tol);
    CHECK(derivative_error<S>(X, sum) < 4.0 * tol);
    X = X0;
    dense::subtract_product(X, A, B);
    CHECK(relative_error(X, difference) < tol);
    CHECK(derivative_error<S>(X, difference) < 4.0 * tol);
    X = X0;
    dense::subtract_product(X, At.transpose(), Bt.transpose());
    CHECK(relative_error(X, difference) < tol);
    // Into a block of a larger matrix, whose other entries stay as they were.
    MatrixX<S> big = MatrixX<S>::Zero(r + 3, k + 2);
    big.block(2, 1, r, k) = X0;
    dense::add_product(big.block(2, 1, r, k), A, B);
    CHECK(relative_error(MatrixX<S>(big.block(2, 1, r, k)), sum) < tol);
    CHECK(relative_error(big.topRows(2), Eigen::MatrixXd::Zero(2, k + 2)) == 0.0);
  }
}

TEMPLATE_LIST_TEST_CASE("add_narrow_product equals Eigen's product, at depths 0 to kNarrowDepth and beyond", "[dense]",
                        stance::testing::Scalars) {
  // Depths 1 … kNarrowFixedDepth are compiled with the depth fixed, then run-time depths up to
  // kNarrowDepth, then the general product.
  using S = TestType;
  Rng rng(930);
  for (int p = 0; p <= static_cast<int>(dense::kNarrowDepth) + 3; ++p) {
    CAPTURE(p);
    const MatrixX<S> A = random_scalars<S>(rng, 9, p), B = random_scalars<S>(rng, p, 11);
    const MatrixX<S> X0 = random_scalars<S>(rng, 9, 11);
    MatrixX<S> X = X0;
    dense::add_narrow_product<S>(X, A, B);
    const MatrixX<S> expected = X0 + A * B;
    CHECK(relative_error(X, expected) < product_tolerance<S>(p));
    CHECK(derivative_error<S>(X, expected) < 4.0 * product_tolerance<S>(p));
  }
}

TEMPLATE_LIST_TEST_CASE("The four triangular solves agree with Eigen's, from order 1 to several tiles", "[dense]",
                        stance::testing::Scalars) {
  using S = TestType;
  Rng rng(57);
  for (int n : {1, 2, 7, 8, 9, 32, 33, 65}) {
    CAPTURE(n);
    // Unit-size diagonal, off-diagonal entries ≤ 0.5/n: L = D (I + N) with ‖N‖∞ ≤ 0.5, so ‖L⁻¹‖∞ ≤ 2
    // and κ∞(L) ≤ 3. Forward errors are then at most κ times the backward errors γ_n (each side), and
    // the solutions' entries stay of size ≤ 2: 2 · 3 · 2 · n ε, rounded up to 16 n ε. Derivatives
    // dZ = L⁻¹(dX − dL Z) have twice the terms and entries up to twice as large: 4 times that.
    const double tol = 16.0 * n * epsilon<S>();
    Eigen::MatrixXd L = random_matrix(rng, n, n, 0.5 / n).triangularView<Eigen::StrictlyLower>();
    L.diagonal().array() = 1.0 + random_matrix(rng, n, 1, 0.5).array().abs();
    const Eigen::MatrixXd dL = random_matrix(rng, n, n, 0.5 / n).triangularView<Eigen::Lower>();
    const MatrixX<S> Ls = with_derivatives<S>(L, dL);
    MatrixX<S> L_nan = Ls;  // the strict upper triangle is never read
    L_nan.template triangularView<Eigen::StrictlyUpper>().setConstant(S(std::numeric_limits<double>::quiet_NaN()));
    const MatrixX<S> X = random_scalars<S>(rng, n, 37), Xr = random_scalars<S>(rng, 5, n);

    const auto lower = Ls.template triangularView<Eigen::Lower>();
    const MatrixX<S> forward = lower.solve(X);
    const MatrixX<S> backward = lower.transpose().solve(X);
    // X L⁻ᵀ = (L⁻¹ Xᵀ)ᵀ and X L⁻¹ = (L⁻ᵀ Xᵀ)ᵀ.
    const MatrixX<S> right_transpose = MatrixX<S>(lower.solve(MatrixX<S>(Xr.transpose()))).transpose();
    const MatrixX<S> right = MatrixX<S>(lower.transpose().solve(MatrixX<S>(Xr.transpose()))).transpose();

    // Each kernel on a copy of its input, against Eigen's solution.
    const auto check = [&](const char* kernel, void (*solve)(const ConstMatrixRef<S>&, MatrixRef<S>), const MatrixX<S>& input,
                           const MatrixX<S>& expected) {
      INFO(kernel);
      MatrixX<S> Z = input;
      solve(L_nan, Z);
      CHECK(relative_error(Z, expected) < tol);
      CHECK(derivative_error<S>(Z, expected) < 4.0 * tol);
    };
    check("lower_solve", &dense::lower_solve<S>, X, forward);
    check("lower_transpose_solve", &dense::lower_transpose_solve<S>, X, backward);
    check("right_lower_transpose_solve", &dense::right_lower_transpose_solve<S>, Xr, right_transpose);
    check("right_lower_solve", &dense::right_lower_solve<S>, Xr, right);
  }
}

TEMPLATE_LIST_TEST_CASE("cholesky_in_place: L Lᵀ = A unblocked and blocked, reading the lower triangle only", "[dense]",
                        stance::testing::Scalars) {
  using S = TestType;
  Rng rng(71);
  for (int n : {1, 5, 64, 65, 100}) {  // ≤ 2 · kTile unblocked, beyond blocked
    CAPTURE(n);
    const Eigen::MatrixXd A = random_spd(rng, n);
    const Eigen::MatrixXd dA0 = random_matrix(rng, n, n);
    const Eigen::MatrixXd dA = dA0 + dA0.transpose();
    const MatrixX<S> As = with_derivatives<S>(A, dA);
    MatrixX<S> L = As;
    L.template triangularView<Eigen::StrictlyUpper>().setConstant(S(std::numeric_limits<double>::quiet_NaN()));
    dense::cholesky_in_place<S>(L, "test");
    const MatrixX<S> lower = L.template triangularView<Eigen::Lower>();
    // Backward error γ_(n+1) max diag(A) per entry (Thm 10.3 with |Lᵀ|·|L| ≤ max diag(A) entrywise
    // for a positive definite A), and as much again for the product L Lᵀ formed here; relative_error
    // divides by max(1, |a|), so the bound is taken relative to max diag(A) ≥ 1.
    const double scale = A.diagonal().maxCoeff();
    const double tol = 2.0 * 1.01 * (n + 1) * epsilon<S>() * scale;
    const MatrixX<S> LLt = lower * lower.transpose();
    CHECK(relative_error(LLt, As) < tol);
    CHECK(derivative_error<S>(LLt, As) < tol * 4.0);  // dA's entries are ≤ 2, not ≤ 1
    // The same factor as Eigen's (the Cholesky factor is unique; κ(A) ≲ 5 bounds its forward error).
    const Eigen::MatrixXd L_eigen = A.llt().matrixL();
    CHECK(relative_error(lower, L_eigen) < 5.0 * tol);
  }
}

TEST_CASE("cholesky_in_place names the coordinate whose pivot is not positive", "[dense]") {
  using Catch::Contains;
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 3);
  A(2, 2) = -1.0;
  CHECK_THROWS_WITH(dense::cholesky_in_place<double>(A, "here"),
                    Contains("here: M is not positive definite (Cholesky pivot of coordinate 2 is -1)"));
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(70, 70);  // blocked: the offset of the tile counts
  B(66, 66) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(dense::cholesky_in_place<double>(B, "there"), Contains("Cholesky pivot of coordinate 66 is"));
}

TEMPLATE_LIST_TEST_CASE("pivoted_cholesky_in_place: P' A P = R R' to the rank, which it reveals", "[dense]",
                        stance::testing::Scalars) {
  using S = TestType;
  const double tau = std::pow(epsilon<S>(), 0.75);
  Rng rng(83);
  // The swaps as a permutation of the rows: row i of P' A P is row order[i] of A.
  auto permuted = [](const MatrixX<S>& A, const std::vector<int>& swaps, int r) {
    std::vector<int> order(static_cast<std::size_t>(A.rows()));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    for (int j = 0; j < r; ++j) std::swap(order[std::size_t(j)], order[std::size_t(swaps[std::size_t(j)])]);
    MatrixX<S> PAP(A.rows(), A.cols());
    for (Eigen::Index j = 0; j < A.cols(); ++j)
      for (Eigen::Index i = 0; i < A.rows(); ++i) PAP(i, j) = A(order[std::size_t(i)], order[std::size_t(j)]);
    return PAP;
  };

  SECTION("full rank") {
    const int m = 7;
    const Eigen::MatrixXd A = random_spd(rng, m);
    const Eigen::MatrixXd dA0 = random_matrix(rng, m, m);
    const MatrixX<S> As = with_derivatives<S>(A, dA0 + dA0.transpose());
    MatrixX<S> R = As;
    std::vector<int> swaps(m, -1);
    const dense::PivotedCholesky result = dense::pivoted_cholesky_in_place(R, tau, swaps);
    CHECK(result.rank == m);
    const MatrixX<S> lower = R.template triangularView<Eigen::Lower>();
    const MatrixX<S> RRt = lower * lower.transpose(), PAP = permuted(As, swaps, m);
    // As cholesky_in_place (Thm 10.3), relative to max diag(A) ≤ 2m (random_spd).
    const double tol = 2.0 * 1.01 * (m + 1) * epsilon<S>() * A.diagonal().maxCoeff();
    CHECK(relative_error(RRt, PAP) < tol);
    CHECK(derivative_error<S>(RRt, PAP) < 4.0 * tol);
    // The pivots are the largest remaining diagonal entries: non-increasing, the first is max diag(A).
    for (int j = 1; j < m; ++j) CHECK(scalar_value(lower(j, j)) <= scalar_value(lower(j - 1, j - 1)) * (1 + 4 * epsilon<S>()));
    CHECK(scalar_value(lower(0, 0) * lower(0, 0)) == Approx(A.diagonal().maxCoeff()).epsilon(4 * epsilon<S>()));
    const double ratio = scalar_value(lower(0, 0) * lower(0, 0)) / scalar_value(lower(m - 1, m - 1) * lower(m - 1, m - 1));
    CHECK(result.condition == Approx(ratio).epsilon(8 * epsilon<S>()));
  }

  SECTION("rank 4 of 7, and no rows") {
    const int m = 7, r = 4;
    const Eigen::MatrixXd B = random_matrix(rng, m, r);
    const Eigen::MatrixXd A = B * B.transpose();
    const MatrixX<S> As = A.cast<S>();
    MatrixX<S> R = As;
    std::vector<int> swaps(m, -1);
    const dense::PivotedCholesky result = dense::pivoted_cholesky_in_place(R, tau, swaps);
    CHECK(result.rank == r);
    CHECK(result.condition >= 1.0);
    // P' A P − R Rᵀ is the dropped block, whose entries are ≤ τ · max diag(A) (positive
    // semi-definite: |a_ij| ≤ √(a_ii a_jj)), plus rounding as in the full-rank case.
    const MatrixX<S> lower = MatrixX<S>(R.leftCols(r)).template triangularView<Eigen::Lower>();
    const double largest = A.diagonal().maxCoeff();
    CHECK(relative_error(MatrixX<S>(lower * lower.transpose()), permuted(As, swaps, r)) <
          (tau + 2.0 * 1.01 * (m + 1) * epsilon<S>()) * std::max(1.0, largest));

    MatrixX<S> empty(0, 0);
    std::vector<int> none;
    const dense::PivotedCholesky zero = dense::pivoted_cholesky_in_place(empty, tau, none);
    CHECK(zero.rank == 0);
    CHECK(zero.condition == 1.0);
  }
}

TEST_CASE("pivoted_cholesky_in_place, check_size and check_finite_matrix throw with messages that name the problem",
          "[dense]") {
  using Catch::Contains;
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 3), wide(2, 3);
  std::vector<int> swaps(2);
  CHECK_THROWS_WITH(dense::pivoted_cholesky_in_place(wide, 0.0, swaps), Contains("A is 2 x 3, expected square"));
  CHECK_THROWS_WITH(dense::pivoted_cholesky_in_place(A, 0.0, swaps), Contains("swaps has 2 entries, expected at least m = 3"));
  CHECK_THROWS_WITH(dense::check_size(wide, 3, 3, "f", "X", "n x n"), Contains("f: X is 2 x 3, expected n x n = 3 x 3"));
  CHECK_NOTHROW(dense::check_size(wide, 2, 3, "f", "X", "p x n"));
  A(1, 2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(dense::check_finite_matrix<double>(A, "g", "M"), Contains("g: M(1, 2) is not finite (inf)"));
  Eigen::Matrix<AutoDiff1, Eigen::Dynamic, Eigen::Dynamic> D = Eigen::MatrixXd::Identity(2, 2).cast<AutoDiff1>();
  CHECK_NOTHROW(dense::check_finite_matrix<AutoDiff1>(D, "g", "M"));
  D(1, 0) = AutoDiff1(std::numeric_limits<double>::quiet_NaN());
  CHECK_THROWS_WITH(dense::check_finite_matrix<AutoDiff1>(D, "g", "M"), Contains("M(1, 0) is not finite"));
}

TEST_CASE("value_epsilon and tile_size", "[dense]") {
  CHECK(dense::value_epsilon<double>() == std::numeric_limits<double>::epsilon());
  CHECK(dense::value_epsilon<float>() == static_cast<double>(std::numeric_limits<float>::epsilon()));
  CHECK(dense::value_epsilon<AutoDiff1>() == std::numeric_limits<double>::epsilon());
  CHECK(dense::tile_size(0, 70) == dense::kTile);
  CHECK(dense::tile_size(64, 70) == 6);
}

TEST_CASE("dispatch_fixed gives compile-time sizes 0 … Max and the dynamic path beyond", "[dense]") {
  // The size is a constant expression inside f: it sizes a std::array.
  auto size_of = [](auto N) {
    constexpr int n = decltype(N)::value;
    std::array<int, (n == Eigen::Dynamic ? 1 : n + 2)> storage{};
    return n == Eigen::Dynamic ? -100 - static_cast<int>(storage.size()) : static_cast<int>(storage.size()) - 2;
  };
  CHECK(dispatch_fixed<6>(0, size_of) == 0);
  CHECK(dispatch_fixed<6>(3, size_of) == 3);
  CHECK(dispatch_fixed<6>(6, size_of) == 6);
  CHECK(dispatch_fixed<6>(7, size_of) == -101);
  CHECK(dispatch_fixed<6>(-1, size_of) == -101);
  CHECK(dispatch_fixed<6>(Eigen::Index(6), size_of) == 6);
  CHECK(dispatch_fixed<0>(0, size_of) == 0);
  CHECK(dispatch_fixed<0>(1, size_of) == -101);
  // A void f, called exactly once.
  int calls = 0, seen = 0;
  dispatch_fixed<8>(8, [&](auto N) {
    ++calls;
    seen = decltype(N)::value;
  });
  CHECK(calls == 1);
  CHECK(seen == 8);
  dispatch_fixed<8>(9, [&](auto N) {
    ++calls;
    seen = decltype(N)::value;
  });
  CHECK(calls == 2);
  CHECK(seen == Eigen::Dynamic);
}

}  // namespace dense_kernels_test
