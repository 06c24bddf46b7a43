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
/// C M⁻¹ Cᵀ = WᵀW with W = L⁻ᵀ Cᵀ. The solves with L stay dense (solver/constrained_solver.hpp's blocked
/// kernels read L's zeros too): only the factorization is sparse.

#include "stance/model/model.hpp"

#include <cmath>
#include <cstddef>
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

namespace detail {

/// The tree factorization A = Lᵀ L in place (see the file comment): on entry the diagonal of A and
/// the entries A(i, j), j an ancestor of i, hold M's; they are overwritten with L's. No other entry is
/// read or written: the caller keeps A's other entries of the lower triangle zero, and L is then the
/// whole lower triangle of A. From the last coordinate up, the pivot of coordinate k is what is left
/// of M(k, k) after the elimination of the coordinates below k (L(k, k)²): a different pivot sequence
/// from a dense L Lᵀ (coordinates from the first), but equally positive exactly when M is positive
/// definite. `where` begins the error message.
/// @throws std::invalid_argument naming the coordinate if a pivot is not positive (or NaN); A is then
///         partly overwritten.
template <class D>
void tree_cholesky_in_place(const CoordinateTree& tree, const Eigen::MatrixBase<D>& A_out, const char* where) {
  using std::sqrt;
  using Scalar = typename D::Scalar;
  D& A = const_cast<D&>(A_out.derived());
  for (int k = tree.size() - 1; k >= 0; --k) {
    const Scalar d = A.coeff(k, k);
    // `!(d > 0)` also rejects NaN.
    require(scalar_value(d) > 0.0, where, ": M is not positive definite (tree Cholesky pivot of coordinate ", k, " is ",
            scalar_value(d), ")");
    const Scalar root = sqrt(d);
    A.coeffRef(k, k) = root;
    const int* path = tree.ancestors(k);
    const int above = tree.depth(k) - 1;
    for (int p = 0; p < above; ++p) A.coeffRef(k, path[p]) /= root;
    // The entries of the ancestors' rows on their own paths, which are path[p..] for path[p].
    for (int p = 0; p < above; ++p) {
      const int i = path[p];
      const Scalar s = A.coeff(k, i);
      for (int q = p; q < above; ++q) A.coeffRef(i, path[q]) -= s * A.coeff(k, path[q]);
    }
  }
}

}  // namespace detail
}  // namespace stance
