#pragma once
/// The coordinate tree of a model and the tree-sparse factorization of its joint-space mass matrix,
/// M = Lᵀ L (RBDA §6.5, Table 6.3), that `ConstrainedSolver` uses when it knows the tree.
///
/// M_ij ≠ 0 only when coordinates i and j lie on one path to the root (the motion of coordinate j
/// moves the bodies of coordinate i or the other way round). Number the coordinates parents first, and
/// let λ(i) be the coordinate just above i: the previous coordinate of its joint, or the last one of
/// the nearest ancestor joint that has coordinates (−1 at the root). Then M's nonzeros below the
/// diagonal in row i are exactly the columns λ(i), λ(λ(i)), …, and the factorization M = Lᵀ L with L
/// lower triangular, computed from the last coordinate up, fills in nothing: L has M's sparsity. Its
/// cost is Σᵢ dᵢ(dᵢ + 1)/2 multiply-adds (dᵢ = the depth of coordinate i, 1 at the root) instead of
/// the n³/6 of a dense Cholesky. For the 37-coordinate running model (a 6-dof pelvis; lumbar,
/// shoulders, elbows, forearms and wrists to depth 16; legs to depth 13) that is 2265 against 8442.
///
/// Note the order: M = Lᵀ L, not L Lᵀ. So M⁻¹ = L⁻¹ L⁻ᵀ, and for rows C the Schur complement
/// C M⁻¹ Cᵀ = WᵀW with W = L⁻ᵀ Cᵀ. `TreeFactor` holds L in packed rows and solves with it too, touching
/// only its nonzeros (RBDA §6.5).

#include "stance/model/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

namespace stance {

/// The coordinate tree λ (see the file comment) with, for each coordinate, the list of its ancestors
/// nearest first (the path that the factorization walks). Copyable; allocates only when constructed.
class CoordinateTree {
 public:
  /// The empty tree (no coordinates).
  CoordinateTree() : start_(1, 0) {}

  /// From λ: parent[i] is the coordinate just above i, −1 at the root.
  /// @throws std::invalid_argument naming i if parent[i] is not in [−1, i) (coordinates must be
  ///         numbered parents first).
  explicit CoordinateTree(std::vector<int> parent) : parent_(std::move(parent)) {
    const int n = size();
    for (int i = 0; i < n; ++i)
      require(parent_[std::size_t(i)] >= -1 && parent_[std::size_t(i)] < i, "CoordinateTree: parent of coordinate ", i,
              " is ", parent_[std::size_t(i)], ", expected a value in [-1, ", i, ")");
    start_.assign(std::size_t(n) + 1, 0);
    for (int i = 0; i < n; ++i) {
      const int p = parent_[std::size_t(i)];
      // i's ancestors: its parent, then the parent's ancestors.
      const int above = p < 0 ? 0 : 1 + (start_[std::size_t(p) + 1] - start_[std::size_t(p)]);
      start_[std::size_t(i) + 1] = start_[std::size_t(i)] + above;
    }
    path_.resize(std::size_t(start_[std::size_t(n)]));
    for (int i = 0; i < n; ++i) {
      int at = start_[std::size_t(i)];
      for (int j = parent_[std::size_t(i)]; j >= 0; j = parent_[std::size_t(j)]) path_[std::size_t(at++)] = j;
    }
  }

  /// The coordinate tree of `model` (its joints' coordinates in the model's order, which numbers
  /// parents first); the model itself is not kept.
  template <class S> explicit CoordinateTree(const Model<S>& model) : CoordinateTree(parents_of(model)) {}

  /// n, the number of coordinates.
  int size() const { return static_cast<int>(parent_.size()); }
  /// λ(i): the coordinate just above coordinate i, −1 at the root.
  int parent(int i) const { return parent_[std::size_t(i)]; }
  /// λ for every coordinate.
  const std::vector<int>& parents() const { return parent_; }
  /// The ancestors of coordinate i, nearest first: λ(i), λ(λ(i)), … (depth(i) − 1 of them).
  const int* ancestors(int i) const { return path_.data() + start_[std::size_t(i)]; }
  /// dᵢ: the number of coordinates on the path from i to the root, i included.
  int depth(int i) const { return 1 + start_[std::size_t(i) + 1] - start_[std::size_t(i)]; }
  /// Σᵢ dᵢ(dᵢ + 1)/2: the multiply-adds (and square roots) of the tree factorization.
  double factor_cost() const {
    double cost = 0.0;
    for (int i = 0; i < size(); ++i) cost += 0.5 * depth(i) * (depth(i) + 1.0);
    return cost;
  }

 private:
  template <class S> static std::vector<int> parents_of(const Model<S>& model) {
    std::vector<int> parent(std::size_t(model.nv()), -1);
    // The last coordinate of each body's joint, or of its nearest ancestor with coordinates.
    std::vector<int> last_of_body(std::size_t(model.num_bodies()), -1);
    for (int b = 1; b < model.num_bodies(); ++b) {
      const Joint<S>& joint = model.joints()[std::size_t(b)];
      int above = last_of_body[std::size_t(model.body(b).parent)];
      for (int k = 0; k < joint.dof(); ++k) {
        const int i = joint.q_index() + k;
        parent[std::size_t(i)] = above;
        above = i;
      }
      last_of_body[std::size_t(b)] = above;
    }
    return parent;
  }

  std::vector<int> parent_;
  std::vector<int> start_;  ///< the ancestors of i are path_[start_[i], start_[i + 1])
  std::vector<int> path_;
};

/// The tree factor L of M = Lᵀ L (see the file comment), stored by rows along the tree: row k holds
/// L(k, a) for the ancestors a of k in increasing order, then L(k, k).
/// Why this layout: the ancestors of k form one chain to the root, numbered parents first, so the
/// ancestors of k's q-th ancestor are k's first q, in the same order: row a's entries are a prefix of
/// row k's. Every update of the factorization is then a contiguous axpy. And a path mostly climbs
/// consecutive coordinates (a joint's own, then its parent joint's), so it splits into a few runs of
/// consecutive coordinates (at most 3 on a gait model: the limb, the trunk, the pelvis), which the
/// loops walk without an index lookup per entry. Only L's Σ dᵢ nonzeros are touched, against the
/// dense triangle's n²/2 with its zeros. (The factorization on a dense column-major matrix walked its
/// rows, strided, at 2 GFLOP/s; the packed one runs at the dense kernel's speed per multiply-add.)
///
/// Allocation: the constructor allocates; `factor` and the solves allocate nothing.
template <class S> class TreeFactor {
 public:
  TreeFactor() = default;
  explicit TreeFactor(const CoordinateTree& tree) : tree_(tree) {
    const int n = tree.size();
    row_.assign(std::size_t(n) + 1, 0);
    run_.assign(std::size_t(n) + 1, 0);
    for (int k = 0; k < n; ++k) {
      row_[std::size_t(k) + 1] = row_[std::size_t(k)] + tree.depth(k);
      // The ancestors in increasing order, split where they stop being consecutive.
      const int above = tree.depth(k) - 1;
      const int* path = tree.ancestors(k);  // nearest first, i.e. decreasing
      for (int e = 0; e < above; ++e) {
        const int c = path[above - 1 - e];
        if (e == 0 || c != runs_.back().coordinate + runs_.back().length) {
          runs_.push_back({c, e, 1});
        } else {
          ++runs_.back().length;
        }
      }
      run_[std::size_t(k) + 1] = static_cast<int>(runs_.size());
    }
    subtree_end_.resize(std::size_t(n));
    for (int k = 0; k < n; ++k) subtree_end_[std::size_t(k)] = k + 1;
    for (int k = n - 1; k >= 0; --k) {  // children after parents: each k is final before its parent reads it
      const int p = tree.parent(k);
      if (p >= 0) subtree_end_[std::size_t(p)] = std::max(subtree_end_[std::size_t(p)], subtree_end_[std::size_t(k)]);
    }
    L_.resize(std::size_t(row_[std::size_t(n)]));
    inverse_diagonal_.resize(std::size_t(n));
  }

  const CoordinateTree& tree() const { return tree_; }
  int size() const { return tree_.size(); }

  /// Factors M = Lᵀ L (only M's diagonal and its entries M(i, a), a an ancestor of i, are read, i.e.
  /// part of its lower triangle). From the last coordinate up, the pivot of coordinate k is what is
  /// left of M(k, k) after the elimination of the coordinates below k (L(k, k)²): a different pivot
  /// sequence from a dense L Lᵀ, but equally positive exactly when M is positive definite. `where`
  /// begins the error message.
  /// @throws std::invalid_argument naming the coordinate if a pivot is not positive (or NaN); the
  ///         factor is then invalid.
  void factor(const ConstMatrixRef<S>& M, const char* where) {
    using std::sqrt;
    const int n = size();
    require(M.rows() == n && M.cols() == n, where, ": M is ", M.rows(), " x ", M.cols(), ", expected ", n, " x ", n);
    for (int k = 0; k < n; ++k) {
      S* r = row(k);
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t) r[run.entry + t] = M(k, run.coordinate + t);
      r[tree_.depth(k) - 1] = M(k, k);
    }
    for (int k = n - 1; k >= 0; --k) {
      S* r = row(k);
      const int above = tree_.depth(k) - 1;
      const S d = r[above];
      // `!(d > 0)` also rejects NaN.
      require(scalar_value(d) > 0.0, where, ": M is not positive definite (tree Cholesky pivot of coordinate ", k, " is ",
              scalar_value(d), ")");
      // Row a of the q-th ancestor loses L(k, a) L(k, ·) over k's first q ancestors and its diagonal,
      // = r_q r_e / d with r still unscaled. So the updates, through which the next pivot waits for
      // this one (a joint's coordinates and a limb's joints form chains), wait only for 1/d; the
      // square root and its reciprocal, which scale the row for storage, are off that chain (they
      // were a sixth of the factor, in latency).
      const S inverse_d = S(1) / d;
      int q = 0;
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t, ++q) {
          S* a = row(run.coordinate + t);
          const S s = r[q] * inverse_d;
          subtract_scaled(a, r, s, q + 1);
        }
      const S root = sqrt(d);
      const S inverse = S(1) / root;
      r[above] = root;
      inverse_diagonal_[std::size_t(k)] = inverse;
      // One division per coordinate, not one per entry: the divisions were a quarter of the factor.
      for (int e = 0; e < above; ++e) r[e] *= inverse;
    }
  }

  /// L(k, k), and the row's entries: L(k, a) for the ancestors a of k in increasing order, then
  /// L(k, k) (tree().depth(k) entries).
  const S& diagonal(int k) const { return L_[std::size_t(row_[std::size_t(k) + 1]) - 1]; }
  const S* row_entries(int k) const { return L_.data() + row_[std::size_t(k)]; }

  /// Writes L's nonzeros into the lower triangle of the n × n matrix L_out; its other entries are
  /// left as they are (zero them once: the tree's positions are the same every time).
  void copy_to(MatrixRef<S> L_out) const {
    for (int k = 0; k < size(); ++k) {
      const S* r = row_entries(k);
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t) L_out(k, run.coordinate + t) = r[run.entry + t];
      L_out(k, k) = diagonal(k);
    }
  }

  /// M⁻¹ = L⁻¹ L⁻ᵀ (n × n, both triangles, exactly symmetric) into X.
  /// Why not the solves on the identity's columns: those work down one column at a time, each
  /// update a scalar multiply-add (4 columns side by side, strided), and the second solve fills
  /// every coordinate. Here both substitutions run on rows, over the identity's columns at once:
  /// V = L⁻ᵀ, then M⁻¹ = L⁻¹ V, each update L(k, a) times a contiguous stretch of a row. Row k of V
  /// is nonzero only at k and its descendants (columns k … subtree_end(k) − 1), and of M⁻¹ = L⁻¹V
  /// only the part right of the diagonal is formed (the rest is its mirror). Rows of X's
  /// transpose are its columns, contiguous: the rows are formed there, and since M⁻¹ is
  /// symmetric, X's lower triangle is M⁻¹'s, mirrored into the upper one at the end.
  /// @throws std::invalid_argument if X is not n × n.
  void inverse(MatrixRef<S> X) const {
    const int n = size();
    require(X.rows() == n && X.cols() == n, "TreeFactor::inverse: X is ", X.rows(), " x ", X.cols(), ", expected ", n, " x ",
            n);
    X.setIdentity();
    // V = L⁻ᵀ, from the last row up: row k is final once its descendants have been removed from it;
    // then it is removed from its ancestors' rows. Row a of the transpose from column j on is
    // &X(j, a).
    for (int k = n - 1; k >= 0; --k) {
      S* v = &X(k, k);
      const int length = subtree_end_[std::size_t(k)] - k;
      const S inverse = inverse_diagonal_[std::size_t(k)];
      for (int j = 0; j < length; ++j) v[j] *= inverse;
      const S* r = row_entries(k);
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t) {
          const S l = r[run.entry + t];
          S* v_a = &X(k, run.coordinate + t);
          subtract_scaled(v_a, v, l, length);
        }
    }
    // M⁻¹ = L⁻¹ V, from the first row down, from the diagonal on: row k needs its ancestors' rows
    // (a < k) from column k on, which they have. kChunk columns at a time are summed over all the
    // ancestors in registers and stored once: axpys into the row would wait, ancestor after
    // ancestor, on the previous one's stores.
    for (int k = 0; k < n; ++k) {
      const int length = n - k;
      const S* r = row_entries(k);
      const S inverse = inverse_diagonal_[std::size_t(k)];
      int j = 0;
      for (; j + kChunk <= length; j += kChunk) substitute_chunk<kChunk>(X, k, k + j, r, inverse);
      for (; j < length; ++j) substitute_chunk<1>(X, k, k + j, r, inverse);
    }
    for (int k = 0; k < n; ++k)
      for (int j = k + 1; j < n; ++j) X(k, j) = X(j, k);
  }

  /// X ← L⁻ᵀ X (X n × c): Lᵀ is upper triangular with L(k, a) above the diagonal in column k, so from
  /// the last coordinate up, x_k is final once its descendants are eliminated, then removed from its
  /// ancestors' entries.
  void transpose_solve(MatrixRef<S> X) const {
    for_vector_blocks(X.data(), X.cols(), X.outerStride(), 1, [&](auto block, S* const* x, Eigen::Index stride) {
      transpose_solve_block<decltype(block)::value>(x, stride);
    });
  }

  /// X ← L⁻¹ X (X n × c): forward substitution, row k of L against its ancestors' solved entries.
  void solve(MatrixRef<S> X) const {
    for_vector_blocks(X.data(), X.cols(), X.outerStride(), 1, [&](auto block, S* const* x, Eigen::Index stride) {
      solve_block<decltype(block)::value>(x, stride);
    });
  }

  /// X ← X L⁻¹ (X p × n): (X L⁻¹)ᵀ = L⁻ᵀ Xᵀ, transpose_solve on X's rows.
  void right_solve(MatrixRef<S> X) const {
    for_vector_blocks(X.data(), X.rows(), 1, X.outerStride(), [&](auto block, S* const* x, Eigen::Index stride) {
      transpose_solve_block<decltype(block)::value>(x, stride);
    });
  }

  /// X ← X L⁻ᵀ (X p × n): (X L⁻ᵀ)ᵀ = L⁻¹ Xᵀ, solve on X's rows.
  void right_transpose_solve(MatrixRef<S> X) const {
    for_vector_blocks(X.data(), X.rows(), 1, X.outerStride(), [&](auto block, S* const* x, Eigen::Index stride) {
      solve_block<decltype(block)::value>(x, stride);
    });
  }

 private:
  /// The solves run on kBlock vectors at once (columns of X, or rows for the right-hand solves), each
  /// given by its first entry and the stride between its coordinates: kBlock independent chains of
  /// multiply-adds where one vector alone would wait on the latency of each (a forward substitution's
  /// dot products are serial sums).
  static constexpr int kBlock = 4;

  /// Calls kernel(std::integral_constant<int, B>, pointers, stride) for the `count` vectors starting
  /// at `data` and `vector_step` apart, kBlock at a time and then the rest in one call.
  template <class Kernel>
  static void for_vector_blocks(S* data, Eigen::Index count, Eigen::Index vector_step, Eigen::Index stride, Kernel kernel) {
    S* x[kBlock];
    Eigen::Index v = 0;
    for (; v + kBlock <= count; v += kBlock) {
      for (int b = 0; b < kBlock; ++b) x[b] = data + (v + b) * vector_step;
      kernel(std::integral_constant<int, kBlock>(), x, stride);
    }
    const Eigen::Index rest = count - v;
    for (int b = 0; b < rest; ++b) x[b] = data + (v + b) * vector_step;
    static_assert(kBlock == 4, "the rest below takes 1 to 3 vectors");
    if (rest == 3) kernel(std::integral_constant<int, 3>(), x, stride);
    if (rest == 2) kernel(std::integral_constant<int, 2>(), x, stride);
    if (rest == 1) kernel(std::integral_constant<int, 1>(), x, stride);
  }

  /// x_b ← L⁻ᵀ x_b for B vectors (entry c of vector b at x[b][c · stride]).
  template <int B> void transpose_solve_block(S* const* x, Eigen::Index stride) const {
    for (int k = size() - 1; k >= 0; --k) {
      const S* r = row_entries(k);
      const S inverse = inverse_diagonal_[std::size_t(k)];
      S xk[B];
      bool zero = true;
      for (int b = 0; b < B; ++b) {
        xk[b] = x[b][k * stride] * inverse;
        x[b][k * stride] = xk[b];
        zero = zero && is_exactly(xk[b], 0.0);
      }
      // Nothing to remove from the ancestors: a sparse right-hand side (a muscle's R·f) stays zero
      // below the coordinates it acts on, so most of its rows are skipped.
      if (zero) continue;
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t) {
          const S l = r[run.entry + t];
          const Eigen::Index c = (run.coordinate + t) * stride;
          for (int b = 0; b < B; ++b) x[b][c] -= l * xk[b];
        }
    }
  }

  /// x_b ← L⁻¹ x_b for B vectors.
  template <int B> void solve_block(S* const* x, Eigen::Index stride) const {
    for (int k = 0; k < size(); ++k) {
      const S* r = row_entries(k);
      S sum[B];
      for (int b = 0; b < B; ++b) sum[b] = x[b][k * stride];
      for (const Run& run : runs(k))
        for (int t = 0; t < run.length; ++t) {
          const S l = r[run.entry + t];
          const Eigen::Index c = (run.coordinate + t) * stride;
          for (int b = 0; b < B; ++b) sum[b] -= l * x[b][c];
        }
      const S inverse = inverse_diagonal_[std::size_t(k)];
      for (int b = 0; b < B; ++b) x[b][k * stride] = sum[b] * inverse;
    }
  }

  /// a[0 … count) −= s · r[0 … count) for two rows of L (or of inverse()'s X) that do not overlap.
  /// `__restrict` lets the compiler vectorize without a run-time overlap test, which the short
  /// rows (a few entries each) would pay on every call.
  static void subtract_scaled(S* __restrict a, const S* __restrict r, const S& s, int count) {
    for (int e = 0; e < count; ++e) a[e] -= s * r[e];
  }

  /// inverse(): columns per register sum of its second substitution.
  static constexpr int kChunk = 8;

  /// inverse()'s second substitution on the entries j … j + W − 1 of row k (of X's transpose):
  /// x ← (x − Σₐ L(k, a) x_a) / L(k, k) over k's ancestors a, in registers.
  template <int W> void substitute_chunk(MatrixRef<S> X, int k, int j, const S* r, const S& inverse) const {
    S sum[W];
    S* x = &X(j, k);
    for (int b = 0; b < W; ++b) sum[b] = x[b];
    for (const Run& run : runs(k))
      for (int t = 0; t < run.length; ++t) {
        const S l = r[run.entry + t];
        const S* x_a = &X(j, run.coordinate + t);
        for (int b = 0; b < W; ++b) sum[b] -= l * x_a[b];
      }
    for (int b = 0; b < W; ++b) x[b] = sum[b] * inverse;
  }

  /// Ancestors coordinate … coordinate + length − 1 of a row, at entries entry … entry + length − 1.
  struct Run {
    int coordinate, entry, length;
  };
  struct Runs {
    const Run *first, *last;
    const Run* begin() const { return first; }
    const Run* end() const { return last; }
  };
  Runs runs(int k) const {
    return {runs_.data() + run_[std::size_t(k)], runs_.data() + run_[std::size_t(k) + 1]};
  }
  S* row(int k) { return L_.data() + row_[std::size_t(k)]; }

  CoordinateTree tree_;
  std::vector<int> row_;   ///< row k of L is L_[row_[k], row_[k + 1])
  std::vector<int> run_;   ///< row k's runs are runs_[run_[k], run_[k + 1])
  std::vector<Run> runs_;
  std::vector<S> L_;
  std::vector<S> inverse_diagonal_;  ///< 1 / L(k, k), for the solves
  /// One past the last descendant of k (k + 1 for a leaf): k's descendants lie in [k, subtree_end_[k]),
  /// with other coordinates too when the numbering does not keep subtrees together.
  std::vector<int> subtree_end_;
};

}  // namespace stance
