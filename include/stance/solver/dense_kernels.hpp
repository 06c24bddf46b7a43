#pragma once
/// Dense kernels of the constrained solves, namespace `stance::dense`: products that accumulate into
/// their output, triangular solves with a lower-triangular factor from either side, a blocked Cholesky
/// factorization, a symmetric-pivoted (rank-revealing) Cholesky factorization, and the size and
/// finiteness checks of their callers.
///
/// Common contract:
///  - every operand is stored column-major with contiguous columns (a matrix, a block of one, a map or
///    an Eigen::Ref); `add_product` also takes the transpose of such an operand (`Y.transpose()`);
///  - outputs are written in place and never resized: their sizes must be right on entry (the
///    products and solves do not check them; check_size is for their callers);
///  - no kernel allocates: every Eigen product and triangular solve they issue runs on tiles of at
///    most kTile × kTile, which Eigen packs on the stack whatever the operands' sizes;
///  - an output must not overlap an input unless its contract says so;
///  - S is float, double or an autodiff scalar (stance/autodiff/autodiff.hpp); pivot tests compare
///    values (scalar_value), derivatives follow the values' operations.

#include "stance/common.hpp"
#include "stance/solver/dispatch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace stance::dense {

/// Edge of the square tiles of every blocked kernel below. Each Eigen product and triangular solve that
/// the kernels issue then has all three dimensions ≤ 32, which is below the size (48) at which Eigen
/// starts its cache-blocking heuristic: it packs the operands into stack buffers of at most 32 × 32
/// scalars (16 KiB for a dual number), far below EIGEN_STACK_ALLOCATION_LIMIT, and never touches the
/// heap, whatever n, m and k are. 32-wide tiles still run Eigen's register-blocked GEBP kernel.
inline constexpr Eigen::Index kTile = 32;

/// The width of the tile that starts at `start` in a dimension of size `end`: min(kTile, end − start).
inline Eigen::Index tile_size(Eigen::Index start, Eigen::Index end) { return std::min(kTile, end - start); }

/// Machine epsilon of the value type of S (double for stance's dual numbers).
template <class S> constexpr double value_epsilon() {
  if constexpr (std::is_arithmetic_v<S>) {
    return static_cast<double>(std::numeric_limits<S>::epsilon());
  } else {
    return value_epsilon<std::decay_t<decltype(std::declval<const S&>().value())>>();
  }
}

namespace detail {

/// The caller's output expression (a matrix or a block), written through a const reference as Eigen
/// recommends for functions that take `MatrixBase` outputs.
template <class D> D& output(const Eigen::MatrixBase<D>& x) { return const_cast<D&>(x.derived()); }

/// The depth below which Eigen's products use no cache blocking (see kTile): a product whose depth is
/// below it runs as one call, so that e.g. depth 37 (a gait model's n) is not split into 32 + 5, two
/// packings of both operands for one product.
inline constexpr Eigen::Index kUnsplitDepth = 48;

/// A factor of a product: column-major storage (a matrix, block or map of S with contiguous columns)
/// and whether the product uses its transpose. A row-major operand with contiguous rows, such as the
/// transpose of a block, is the transpose of the column-major view of its own storage, so both kinds
/// reach the one compiled kernel without a copy.
template <class S> struct Operand {
  Eigen::Map<const MatrixX<S>, 0, Eigen::OuterStride<>> stored;
  bool transposed;
};

/// The Operand of a direct-access expression X with unit inner stride.
template <class D> Operand<typename D::Scalar> operand(const Eigen::MatrixBase<D>& X) {
  using Scalar = typename D::Scalar;
  static_assert(bool(D::Flags & Eigen::DirectAccessBit) && int(D::InnerStrideAtCompileTime) == 1,
                "stance::dense kernels: an operand must be a matrix or a block with contiguous rows or columns");
  using Stored = Eigen::Map<const MatrixX<Scalar>, 0, Eigen::OuterStride<>>;
  const Eigen::Index stride = std::max<Eigen::Index>(X.outerStride(), 1);
  if constexpr (bool(D::IsRowMajor)) {
    return {Stored(X.derived().data(), X.cols(), X.rows(), Eigen::OuterStride<>(stride)), true};
  } else {
    return {Stored(X.derived().data(), X.rows(), X.cols(), Eigen::OuterStride<>(stride)), false};
  }
}

/// X ± A B on one tile triple (kTransposeA/B: the stored factor's transpose), as one Eigen product.
template <bool kSubtract, bool kTransposeA, bool kTransposeB, class S>
void multiply_add_tiles(MatrixRef<S> X, const Operand<S>& A, const Operand<S>& B) {
  const Eigen::Index rows = X.rows(), cols = X.cols();
  const Eigen::Index depth = kTransposeA ? A.stored.rows() : A.stored.cols();
  const Eigen::Index depth_tile = depth < kUnsplitDepth ? depth : kTile;
  for (Eigen::Index j = 0; j < cols; j += kTile) {
    const Eigen::Index nj = tile_size(j, cols);
    for (Eigen::Index i = 0; i < rows; i += kTile) {
      const Eigen::Index ni = tile_size(i, rows);
      for (Eigen::Index p = 0; p < depth; p += depth_tile) {
        const Eigen::Index np = std::min(depth_tile, depth - p);
        auto x = X.block(i, j, ni, nj);
        const auto a = [&] {
          if constexpr (kTransposeA) {
            return A.stored.block(p, i, np, ni).transpose();
          } else {
            return A.stored.block(i, p, ni, np);
          }
        }();
        const auto b = [&] {
          if constexpr (kTransposeB) {
            return B.stored.block(j, p, nj, np).transpose();
          } else {
            return B.stored.block(p, j, np, nj);
          }
        }();
        if constexpr (kSubtract) {
          x.noalias() -= a * b;
        } else {
          x.noalias() += a * b;
        }
      }
    }
  }
}

/// X += A B (kSubtract: X −= A B) for the operands' four transposition cases, tiled in all three
/// dimensions (the depth only from kUnsplitDepth on).
template <bool kSubtract, class S> void multiply_add(MatrixRef<S> X, const Operand<S>& A, const Operand<S>& B) {
  if (A.transposed) {
    if (B.transposed) {
      multiply_add_tiles<kSubtract, true, true>(X, A, B);
    } else {
      multiply_add_tiles<kSubtract, true, false>(X, A, B);
    }
  } else if (B.transposed) {
    multiply_add_tiles<kSubtract, false, true>(X, A, B);
  } else {
    multiply_add_tiles<kSubtract, false, false>(X, A, B);
  }
}

/// The kernel of add_narrow_product on raw column-major storage: P > 0 fixes the depth p, P =
/// Eigen::Dynamic reads it from p_runtime.
template <int P, class S>
void add_narrow_columns(int p_runtime, Eigen::Index rows, Eigen::Index cols, S* X, Eigen::Index ldx, const S* A,
                        Eigen::Index lda, const S* B, Eigen::Index ldb) {
  const int p = P > 0 ? P : p_runtime;
  for (Eigen::Index j = 0; j < cols; ++j) {
    S* out = X + j * ldx;
    const S* b = B + j * ldb;
    if constexpr (P > 0) {
      // One pass over the column, the p terms of each entry summed in registers.
      S factor[P];
      for (int l = 0; l < P; ++l) factor[l] = b[l];
      for (Eigen::Index i = 0; i < rows; ++i) {
        S sum = out[i];
        for (int l = 0; l < P; ++l) sum += A[i + l * lda] * factor[l];
        out[i] = sum;
      }
    } else {
      for (int l = 0; l < p; ++l) {
        const S factor = b[l];
        const S* column = A + l * lda;
        for (Eigen::Index i = 0; i < rows; ++i) out[i] += column[i] * factor;
      }
    }
  }
}

/// Tile (i, j) of the n × k operand Z of a triangular solve, for Z = X (kTransposed false) or Z = Xᵀ
/// (kTransposed true: X is k × n and its tiles are taken transposed).
template <bool kTransposed, class S>
auto solve_tile(MatrixRef<S>& X, Eigen::Index i, Eigen::Index j, Eigen::Index ni, Eigen::Index nj) {
  if constexpr (kTransposed) {
    return X.block(j, i, nj, ni).transpose();
  } else {
    return X.block(i, j, ni, nj);
  }
}

/// Z ← L⁻¹ Z for L lower triangular (its strict upper triangle is not read) and Z = X or Z = Xᵀ (see
/// solve_tile): blocked forward substitution, one tile row of Z at a time.
template <bool kTransposed, class S> void lower_solve_tiles(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  const Eigen::Index n = L.rows(), cols = kTransposed ? X.rows() : X.cols();
  for (Eigen::Index j = 0; j < cols; j += kTile) {
    const Eigen::Index nj = tile_size(j, cols);
    for (Eigen::Index i = 0; i < n; i += kTile) {
      const Eigen::Index ni = tile_size(i, n);
      auto Z_ij = solve_tile<kTransposed, S>(X, i, j, ni, nj);
      for (Eigen::Index p = 0; p < i; p += kTile)
        Z_ij.noalias() -= L.block(i, p, ni, kTile) * solve_tile<kTransposed, S>(X, p, j, kTile, nj);
      L.block(i, i, ni, ni).template triangularView<Eigen::Lower>().solveInPlace(Z_ij);
    }
  }
}

/// Z ← L⁻ᵀ Z for L lower triangular and Z = X or Xᵀ: blocked back substitution with the transposed
/// tiles of L.
template <bool kTransposed, class S> void lower_transpose_solve_tiles(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  const Eigen::Index n = L.rows(), cols = kTransposed ? X.rows() : X.cols();
  if (n == 0) return;
  const Eigen::Index last = ((n - 1) / kTile) * kTile;
  for (Eigen::Index j = 0; j < cols; j += kTile) {
    const Eigen::Index nj = tile_size(j, cols);
    for (Eigen::Index i = last; i >= 0; i -= kTile) {
      const Eigen::Index ni = tile_size(i, n);
      auto Z_ij = solve_tile<kTransposed, S>(X, i, j, ni, nj);
      for (Eigen::Index p = i + ni; p < n; p += kTile) {
        const Eigen::Index np = tile_size(p, n);
        Z_ij.noalias() -= L.block(p, i, np, ni).transpose() * solve_tile<kTransposed, S>(X, p, j, np, nj);
      }
      L.block(i, i, ni, ni).transpose().template triangularView<Eigen::Upper>().solveInPlace(Z_ij);
    }
  }
}

/// Unblocked Cholesky of one diagonal tile, lower triangle in place (the upper one is neither read nor
/// written). `offset` is the tile's first row in the whole matrix, for the error message.
/// Left-looking by columns: column c is updated by axpys with the columns before it,
/// A(c:, c) −= A(c, p) A(c:, p), which run down contiguous memory in column-major storage, then
/// scaled by its pivot. Plain loops: at these sizes Eigen's dynamic-size kernels cost more in dispatch
/// than in arithmetic.
template <class S> void cholesky_tile(MatrixRef<S> A, Eigen::Index offset, const char* where) {
  using std::sqrt;
  const Eigen::Index b = A.rows();
  for (Eigen::Index c = 0; c < b; ++c) {
    for (Eigen::Index p = 0; p < c; ++p) {
      const S s = A.coeff(c, p);
      for (Eigen::Index i = c; i < b; ++i) A.coeffRef(i, c) -= A.coeff(i, p) * s;
    }
    const S d = A.coeff(c, c);
    // `!(d > 0)` also rejects NaN.
    require(scalar_value(d) > 0.0, where, ": M is not positive definite (Cholesky pivot of coordinate ", offset + c,
            " is ", scalar_value(d), ")");
    const S root = sqrt(d);
    A.coeffRef(c, c) = root;
    for (Eigen::Index i = c + 1; i < b; ++i) A.coeffRef(i, c) /= root;
  }
}

}  // namespace detail

/// X += A B, for X (r × k, column-major) and A (r × p), B (p × k) each a column-major operand or the
/// transpose of one (e.g. `Y.transpose()`). Tiled in all three dimensions, the depth p only from 48 on
/// (below it one Eigen product per tile of X). X must not overlap A or B.
template <class DX, class DA, class DB>
void add_product(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B) {
  using S = typename DX::Scalar;
  detail::multiply_add<false, S>(MatrixRef<S>(detail::output(X)), detail::operand(A), detail::operand(B));
}

/// X −= A B, as add_product.
template <class DX, class DA, class DB>
void subtract_product(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B) {
  using S = typename DX::Scalar;
  detail::multiply_add<true, S>(MatrixRef<S>(detail::output(X)), detail::operand(A), detail::operand(B));
}

/// Depths up to this take add_narrow_product's own loops instead of a general product.
inline constexpr Eigen::Index kNarrowDepth = 16;
/// Depths up to this are compiled with the depth fixed (add_narrow_product).
inline constexpr int kNarrowFixedDepth = 6;

/// X += A B for A (r × p) with few columns, B (p × k), X (r × k): each column of X a sum of A's
/// columns, on raw storage (e.g. the outputs' maps times the multipliers of k contributors). Eigen's
/// general product packs both operands before it starts, which at p = 4 and k = 125 costs more than
/// the multiply-adds. Depths up to kNarrowFixedDepth are compiled with p fixed and each entry's p
/// terms summed in registers; beyond kNarrowDepth it is add_product, so that callers need not choose.
/// X must not overlap A or B.
template <class S> void add_narrow_product(MatrixRef<S> X, const ConstMatrixRef<S>& A, const ConstMatrixRef<S>& B) {
  if (A.cols() > kNarrowDepth) return add_product(X, A, B);
  const int p = static_cast<int>(A.cols());
  const Eigen::Index rows = X.rows(), k = X.cols(), ldx = X.outerStride(), lda = A.outerStride(), ldb = B.outerStride();
  S* x = X.data();
  const S* a = A.data();
  const S* b = B.data();
  dispatch_fixed<kNarrowFixedDepth>(p, [&](auto depth) {
    constexpr int P = decltype(depth)::value;
    if constexpr (P != 0) detail::add_narrow_columns<P>(p, rows, k, x, ldx, a, lda, b, ldb);
  });
}

/// X ← L⁻¹ X for L lower triangular (n × n; its strict upper triangle is not read) and X n × k:
/// blocked forward substitution. L must not overlap X.
template <class S> void lower_solve(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  detail::lower_solve_tiles<false, S>(L, X);
}

/// X ← L⁻ᵀ X for L lower triangular (strict upper triangle not read) and X n × k: blocked back
/// substitution. L must not overlap X.
template <class S> void lower_transpose_solve(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  detail::lower_transpose_solve_tiles<false, S>(L, X);
}

/// X ← X L⁻ᵀ for L lower triangular (strict upper triangle not read) and X p × n: Xᵀ ← L⁻¹ Xᵀ, the
/// forward substitution on X's transposed tiles (X stays column-major). L must not overlap X.
template <class S> void right_lower_transpose_solve(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  detail::lower_solve_tiles<true, S>(L, X);
}

/// X ← X L⁻¹ for L lower triangular (strict upper triangle not read) and X p × n: Xᵀ ← L⁻ᵀ Xᵀ, the
/// back substitution on X's transposed tiles. L must not overlap X.
template <class S> void right_lower_solve(const ConstMatrixRef<S>& L, MatrixRef<S> X) {
  detail::lower_transpose_solve_tiles<true, S>(L, X);
}

/// Cholesky factorization A = L Lᵀ of the symmetric positive definite n × n matrix A, in place: only
/// A's lower triangle is read, L overwrites it. Up to 2 · kTile rows the unblocked left-looking kernel
/// runs on the whole matrix and the strict upper triangle is left as it was; beyond, the blocked
/// left-looking factorization may overwrite it with scratch values: read L through its lower triangle
/// only. `where` starts the error message.
/// @throws std::invalid_argument naming the coordinate (row) whose pivot is not positive (or NaN); A
///         is then partly overwritten.
template <class S> void cholesky_in_place(MatrixRef<S> A, const char* where) {
  const Eigen::Index n = A.rows();
  // Up to two tiles (a gait model's 30–60 coordinates) the unblocked kernel on the whole matrix is
  // faster than the tiled products; it needs no workspace either.
  if (n <= 2 * kTile) {
    detail::cholesky_tile<S>(A, 0, where);
    return;
  }
  for (Eigen::Index j = 0; j < n; j += kTile) {
    const Eigen::Index nj = tile_size(j, n);
    for (Eigen::Index p = 0; p < j; p += kTile)
      A.block(j, j, nj, nj).noalias() -= A.block(j, p, nj, kTile) * A.block(j, p, nj, kTile).transpose();
    detail::cholesky_tile<S>(A.block(j, j, nj, nj), j, where);
    for (Eigen::Index i = j + nj; i < n; i += kTile) {
      const Eigen::Index ni = tile_size(i, n);
      for (Eigen::Index p = 0; p < j; p += kTile)
        A.block(i, j, ni, nj).noalias() -= A.block(i, p, ni, kTile) * A.block(j, p, nj, kTile).transpose();
      // L_ij = A_ij L_jj⁻ᵀ
      A.block(j, j, nj, nj).transpose().template triangularView<Eigen::Upper>().template solveInPlace<Eigen::OnTheRight>(
          A.block(i, j, ni, nj));
    }
  }
}

/// What pivoted_cholesky_in_place found.
struct PivotedCholesky {
  int rank = 0;            ///< r, the number of pivots kept
  double condition = 1.0;  ///< largest over smallest kept pivot (1 when r = 0)
};

/// Symmetric-pivoted Cholesky factorization Pᵀ A P ≈ R Rᵀ of the m × m symmetric positive
/// semi-definite A, in place, stopped at the numerical rank (Cholesky with complete pivoting, Higham
/// 2002, ch. 10; outer-product form). Step j takes the largest remaining diagonal entry as its pivot (the first one
/// on ties), swaps its row and column with j's and records the swap in `swaps[j]`; it stops before
/// the first pivot that is not positive or not above `tolerance` × the first (largest) one. Both
/// triangles are read and updated, so that each pivot search and swap sees the whole symmetric
/// trailing block: A must hold both. On return, with r the rank, columns 0 … r − 1 hold R = [R11; R21]
/// on and below the diagonal (R11 r × r lower triangular), the trailing (m − r) × (m − r) block holds
/// the dropped Schur complement, and the entries above the diagonal of the first r rows are not part of
/// the result. `condition`, the ratio of the largest to the smallest kept pivot, is a cheap estimate
/// (never above it) of the condition number of the kept part of A.
/// @throws std::invalid_argument if A is not square or `swaps` has fewer than m entries.
template <class D>
PivotedCholesky pivoted_cholesky_in_place(const Eigen::MatrixBase<D>& A_inout, double tolerance, std::vector<int>& swaps) {
  using std::sqrt;
  using S = typename D::Scalar;
  D& A = detail::output(A_inout);
  require(A.rows() == A.cols(), "dense::pivoted_cholesky_in_place: A is ", A.rows(), " x ", A.cols(), ", expected square");
  const int m = static_cast<int>(A.rows());
  require(swaps.size() >= static_cast<std::size_t>(m), "dense::pivoted_cholesky_in_place: swaps has ", swaps.size(),
          " entries, expected at least m = ", m);
  double largest = 0.0, smallest = 0.0;
  int r = 0;
  for (int j = 0; j < m; ++j) {
    int p = j;
    double best = scalar_value(A(j, j));
    for (int i = j + 1; i < m; ++i) {
      const double d = scalar_value(A(i, i));
      if (d > best) {
        best = d;
        p = i;
      }
    }
    if (j == 0) largest = best;
    if (!(best > 0.0) || !(best > tolerance * largest)) break;
    smallest = best;
    swaps[static_cast<std::size_t>(j)] = p;
    if (p != j) {
      A.row(j).swap(A.row(p));
      A.col(j).swap(A.col(p));
    }
    const S pivot = sqrt(A(j, j));
    A(j, j) = pivot;
    const int rest = m - j - 1;
    if (rest > 0) {
      A.col(j).tail(rest) /= pivot;
      // Right-looking update of the trailing block, both triangles, so that the next pivot search
      // and the symmetric swaps see a full symmetric matrix.
      for (int c = j + 1; c < m; ++c) A.col(c).tail(rest) -= A(c, j) * A.col(j).tail(rest);
    }
    r = j + 1;
  }
  return {r, r > 0 ? largest / smallest : 1.0};
}

/// @throws std::invalid_argument naming `where`, `what` and the first non-finite entry (row, column)
///         of X, columns in order.
template <class S> void check_finite_matrix(const ConstMatrixRef<S>& X, const char* where, const char* what) {
  // The vectorized test first; the entry-by-entry loop only finds the entry to name.
  if constexpr (std::is_arithmetic_v<S>) {
    if (all_finite(X)) return;
  }
  for (Eigen::Index j = 0; j < X.cols(); ++j)
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      require(is_finite(X(i, j)), where, ": ", what, "(", i, ", ", j, ") is not finite (", scalar_value(X(i, j)), ")");
}

/// @throws std::invalid_argument "<where>: <what> is <rows_got> x <cols_got>, expected <expected> =
///         <rows> x <cols>" unless the sizes agree.
inline void check_size(Eigen::Index rows_got, Eigen::Index cols_got, Eigen::Index rows, Eigen::Index cols, const char* where,
                       const char* what, const char* expected) {
  require(rows_got == rows && cols_got == cols, where, ": ", what, " is ", rows_got, " x ", cols_got, ", expected ",
          expected, " = ", rows, " x ", cols);
}

/// check_size on the sizes of X.
template <class D> void check_size(const Eigen::MatrixBase<D>& X, Eigen::Index rows, Eigen::Index cols, const char* where,
                                   const char* what, const char* expected) {
  check_size(X.rows(), X.cols(), rows, cols, where, what, expected);
}

}  // namespace stance::dense
