#pragma once
/// Tree-sparse factorization of the joint-space mass matrix, M = Lᵀ L (RBDA §6.5, Table 6.3).
///
/// M_ij ≠ 0 only when coordinates i and j lie on one path to the root (the motion of coordinate j
/// moves the bodies of coordinate i or the other way round). Number the coordinates parents first, and
/// let λ(i) be the coordinate just above i: the previous coordinate of its joint, or the last one of
/// the nearest ancestor joint that has coordinates (−1 at the root). Then M's nonzeros below the
/// diagonal in row i are exactly the columns λ(i), λ(λ(i)), …, and the factorization M = Lᵀ L with L
/// lower triangular, computed from the last coordinate up, fills in nothing: L has M's sparsity. Its
/// cost is Σᵢ dᵢ² / 2 multiply-adds (dᵢ = the depth of coordinate i) instead of the n³/6 of a dense
/// Cholesky, and every solve with L costs Σᵢ dᵢ instead of n²/2. For the 37-coordinate running model
/// (a 6-dof pelvis; lumbar, shoulders, elbows, forearms and wrists to depth 16; legs to depth 13) that
/// is Σ dᵢ(dᵢ + 1)/2 = 2265 against n³/6 = 8442 for the factor (3.7×) and 367 against 684 per solve
/// with L (1.9×).
///
/// Note the order: M = Lᵀ L, not L Lᵀ. So M⁻¹ = L⁻¹ L⁻ᵀ, and for rows C the Schur complement
/// C M⁻¹ Cᵀ = WᵀW with W = L⁻ᵀ Cᵀ.
///
/// Allocation: the constructor allocates the n × n factor; `factor` and the solves allocate nothing.

#include "stance/model/model.hpp"

#include <cmath>
#include <vector>

namespace stance {

template <class S> class TreeCholesky {
 public:
  /// The coordinate tree of `model` (λ above); the model itself is not kept.
  explicit TreeCholesky(const Model<S>& model) : n_(model.nv()), lambda_(static_cast<std::size_t>(model.nv()), -1) {
    std::vector<int> last_of_body(static_cast<std::size_t>(model.num_bodies()), -1);
    for (int b = 1; b < model.num_bodies(); ++b) {
      const Joint<S>& joint = model.joints()[static_cast<std::size_t>(b)];
      int above = last_of_body[static_cast<std::size_t>(model.body(b).parent)];
      for (int k = 0; k < joint.dof(); ++k) {
        const int i = joint.q_index() + k;
        lambda_[static_cast<std::size_t>(i)] = above;
        above = i;
      }
      last_of_body[static_cast<std::size_t>(b)] = above;
    }
    L_.setZero(n_, n_);
  }

  int size() const { return n_; }
  /// λ(i): the coordinate just above coordinate i in the tree, −1 at the root.
  int parent(int i) const { return lambda_[static_cast<std::size_t>(i)]; }

  /// Factors M (only the entries M_ij with j on the path above i, and the diagonal, are read).
  /// @throws std::invalid_argument naming the coordinate index if a pivot is not positive (M is not
  ///         positive definite) or M has the wrong size; the factor is then unusable.
  template <class DM> void factor(const Eigen::MatrixBase<DM>& M) {
    using std::sqrt;
    require(M.rows() == n_ && M.cols() == n_, "TreeCholesky::factor: M is ", M.rows(), " x ", M.cols(), ", expected ",
            n_, " x ", n_);
    factored_ = false;
    for (int i = 0; i < n_; ++i) {
      L_(i, i) = M(i, i);
      for (int j = parent(i); j >= 0; j = parent(j)) L_(i, j) = M(i, j);
    }
    for (int k = n_ - 1; k >= 0; --k) {
      // `!(pivot > 0)` also rejects NaN.
      require(scalar_value(L_(k, k)) > 0.0, "TreeCholesky::factor: M is not positive definite (pivot of coordinate ", k,
              " is ", scalar_value(L_(k, k)), ")");
      const S root = sqrt(L_(k, k));
      L_(k, k) = root;
      for (int i = parent(k); i >= 0; i = parent(i)) L_(k, i) /= root;
      for (int i = parent(k); i >= 0; i = parent(i))
        for (int j = i; j >= 0; j = parent(j)) L_(i, j) -= L_(k, i) * L_(k, j);
    }
    factored_ = true;
  }

  bool factored() const { return factored_; }
  /// L (lower triangular, M = Lᵀ L); entries off the tree paths are zero.
  const MatrixX<S>& factor_matrix() const { return L_; }

  /// X ← L⁻ᵀ X (n × k): the back substitution of Lᵀ Y = X, from the last coordinate up.
  template <class DX> void solve_transpose_in_place(const Eigen::MatrixBase<DX>& X_out) const {
    DX& X = const_cast<DX&>(X_out.derived());
    check(X.rows(), "solve_transpose_in_place");
    for (int i = n_ - 1; i >= 0; --i) {
      X.row(i) /= L_(i, i);
      for (int j = parent(i); j >= 0; j = parent(j)) X.row(j) -= L_(i, j) * X.row(i);
    }
  }

  /// X ← L⁻¹ X (n × k): the forward substitution of L Y = X, from the root down.
  template <class DX> void solve_in_place_lower(const Eigen::MatrixBase<DX>& X_out) const {
    DX& X = const_cast<DX&>(X_out.derived());
    check(X.rows(), "solve_in_place_lower");
    for (int i = 0; i < n_; ++i) {
      for (int j = parent(i); j >= 0; j = parent(j)) X.row(i) -= L_(i, j) * X.row(j);
      X.row(i) /= L_(i, i);
    }
  }

  /// X ← M⁻¹ X = L⁻¹ L⁻ᵀ X (n × k).
  template <class DX> void solve_in_place(const Eigen::MatrixBase<DX>& X) const {
    solve_transpose_in_place(X);
    solve_in_place_lower(X);
  }

 private:
  void check(Eigen::Index rows, const char* what) const {
    require(factored_, "TreeCholesky::", what, ": factor() has not succeeded");
    require(rows == n_, "TreeCholesky::", what, ": X has ", rows, " rows, expected ", n_);
  }

  int n_ = 0;
  std::vector<int> lambda_;
  MatrixX<S> L_;
  bool factored_ = false;
};

}  // namespace stance
