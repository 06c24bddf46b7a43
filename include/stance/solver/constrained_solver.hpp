#pragma once
/// Constrained dynamics for many right-hand sides (docs/design.md#constrained-solve): factor once per frame,
/// then solve every contributor column at once.
///
/// Problem, with the signs of docs/design.md#conventions:
///   M q̈ = F + Cᵀλ,   C q̈ = B,
/// M (n × n) symmetric positive definite, C (m × n) the active constraint rows (m may be 0, rows may be
/// redundant), F (n × k) generalized-force columns, B (m × k) bias columns. With the Schur complement
/// S = C M⁻¹ Cᵀ (m × m, symmetric positive semi-definite):
///   λ = S⁺ (B − C M⁻¹ F),   q̈ = M⁻¹ (F + Cᵀλ).
///
/// Per frame, `factor` computes the Cholesky factor M = L Lᵀ, W = L⁻¹Cᵀ, S = WᵀW, Y = M⁻¹Cᵀ = L⁻ᵀW and a
/// symmetric-pivoted Cholesky factor of S that reveals its numerical rank. Per right-hand-side matrix,
/// λ needs only Y (C M⁻¹ F = Yᵀ F, one m × n × k product) and the factor of S; q̈ adds two triangular
/// solves with L and one n × m × k product.
///
/// Given the model's coordinate tree, the solver may factor M = Lᵀ L instead, in the tree-sparse order
/// of solver/tree_cholesky.hpp (about a quarter of the dense work for a gait model); then W = L⁻ᵀCᵀ,
/// Y = L⁻¹W and M⁻¹X = L⁻¹(L⁻ᵀX), the triangular solves on L's packed tree rows (`TreeFactor`, which
/// touch its nonzeros only), and everything downstream of M's factor (S, its pivoted factor, λ, q̈)
/// is computed as before.

#include "stance/common.hpp"
#include "stance/solver/dense_kernels.hpp"
#include "stance/solver/dispatch.hpp"
#include "stance/solver/tree_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace stance {

/// Solver of the constrained equations of motion for one frame (one M, one set of active rows C) and
/// any number of right-hand sides, all columns at once with blocked (level-3) kernels.
///
/// Redundant rows. S = C M⁻¹ Cᵀ is singular when the rows of C are linearly dependent (a duplicated
/// row; three points of one rigid body giving 9 rows for 6 degrees of freedom). `factor` computes a
/// symmetric-pivoted Cholesky factorization Pᵀ S P ≈ R Rᵀ, R = [R11; R21] (m × r, R11 r × r lower
/// triangular) and stops at the numerical rank r: the first step whose largest remaining diagonal entry
/// (pivot) is ≤ τ · (largest diagonal entry of S), with the relative rank tolerance τ =
/// `rank_tolerance()`, by default ε^(3/4) of the value type: 1.8e-12 in double and for dual numbers,
/// 6.5e-6 in float. Why: an exactly dependent row leaves a pivot of rounding size, a few ε times the
/// largest (measured: ≤ 3ε for 9 rows of three points of one body), while genuine pivots of realistic
/// rows reach 1e-4 (three points 0.2 m apart on one body constrain its rotation weakly); ε^(3/4) lies
/// between the two on a log scale with room on both sides in float too, and a kept pivot bounds the
/// amplification of rounding in λ by 1/τ. The remaining (m − r) × (m − r) block, whose entries are
/// all below τ times the largest pivot, is dropped.
/// The multipliers are then the minimum-norm least-squares solution λ = S_r⁺ (B − C M⁻¹ F) of the
/// truncated S_r = P R Rᵀ Pᵀ, its Moore–Penrose pseudo-inverse, written through E = [I; Ntᵀ] with
/// Nt = R11⁻ᵀ R21ᵀ (so that R = E R11):
///   S_r⁺ = P E (EᵀE)⁻¹ R11⁻ᵀ R11⁻¹ (EᵀE)⁻¹ Eᵀ Pᵀ,   (EᵀE)⁻¹ = I − Nt (I + NtᵀNt)⁻¹ Ntᵀ (Woodbury).
/// Only R11 carries the conditioning of S; E and I + NtᵀNt ≥ I are well conditioned in practice
/// (symmetric pivoting keeps the entries of Nt modest), so the accuracy is that of a full-rank solve
/// with S, not that of normal equations. Consequences:
///  - redundant but consistent rows (B in the range of C) give the unique q̈ of the problem with the
///    redundant rows removed, and the λ of least norm among all that produce it (a duplicated row
///    carries half the reaction in each copy; the split does not depend on the pivot order);
///  - inconsistent redundant rows (no q̈ satisfies them all) give, rather than an error, the λ of least
///    norm among those minimizing the Euclidean residual ‖S_r λ − (B − C M⁻¹F)‖;
///  - with full row rank (r = m), E = I and λ = S⁻¹(B − C M⁻¹ F) exactly.
///
/// Allocation: every workspace is allocated by the constructor (n × n, n × max_rows and three
/// max_rows × max_rows matrices); `factor` and the solves allocate nothing for any m ≤ max_rows and any
/// number of columns k: the solves work in place in the caller's outputs, and every Eigen kernel runs
/// on tiles of at most 32 × 32 (see `dense::kTile`). Pass F and B as matrices or blocks: a
/// general expression would be evaluated by Eigen into a temporary.
///
/// Threads: the solves are `const` and write only to their outputs, so one factored solver may serve
/// several threads at once; `factor` must not run concurrently with anything else on the same object.
///
/// Units: SI throughout (docs/design.md#conventions). A row of C gives a point's acceleration (m/s²) or
/// an angular acceleration (rad/s²) along its direction, B is in the same unit, and λ is the matching
/// force (N) or moment (N·m); q̈ is in m/s² or rad/s² per coordinate.
///
/// M's factor. Constructed with n alone, the solver factors M = L Lᵀ densely (blocked, left-looking).
/// Constructed with the coordinate tree, it factors M = Lᵀ L along the tree (tree_cholesky.hpp) when
/// that saves enough work (see `kTreeFactorMargin`; `tree_factor()` says which); it then reads only
/// M's diagonal and its entries M(i, j) with j an ancestor of i, so M must be the mass matrix of that
/// tree (crba's zeros elsewhere). Either way M's lower triangle is all that is read.
template <class S> class ConstrainedSolver {
 public:
  using Scalar = S;

  /// The tree factor is chosen when its multiply-adds, CoordinateTree::factor_cost() = Σ dᵢ(dᵢ + 1)/2,
  /// times this margin are at most the dense factor's n³/6: a tree multiply-add (short axpys along
  /// the paths) costs more than a dense one (blocked products). Measured on chains, where both kernels
  /// do the same multiply-adds (BM_FactorChain in benchmarks/bench_iaa.cpp; -O3, one core): the packed
  /// tree kernel takes 1.06× the dense time at n = 37, 1.04–1.06× at n = 64 and 1.86× at n = 200,
  /// where the dense factor is blocked. So 2 keeps the dense factor wherever the tree would not be
  /// faster, and the 37-coordinate gait models (reference and running: 8442 / 2265 = 3.7) factor
  /// along their tree. (The tree's solves, touching L's nonzeros only, gain besides: for the running
  /// model's M, M⁻¹ on 4 columns takes a third of the dense kernels' time, on 125 columns 0.6×.)
  static constexpr double kTreeFactorMargin = 2.0;

  /// The default relative rank tolerance for S: ε^(3/4) of its value type (see the class comment).
  static double default_rank_tolerance() { return std::pow(dense::value_epsilon<S>(), 0.75); }

  /// Allocates every workspace for `n` coordinates and at most `max_rows` constraint rows; M is
  /// factored densely (M = L Lᵀ).
  /// @throws std::invalid_argument if n or max_rows is negative, or if rank_tolerance is not in [0, 1).
  ConstrainedSolver(int n, int max_rows, double rank_tolerance = default_rank_tolerance())
      : n_(n), max_rows_(max_rows), rank_tolerance_(rank_tolerance) {
    allocate();
  }

  /// As the (n, max_rows) constructor for the n = tree.size() coordinates of `tree` (e.g.
  /// `CoordinateTree(model)`), and M is factored along the tree (M = Lᵀ L) when Σ dᵢ(dᵢ + 1)/2 ·
  /// kTreeFactorMargin ≤ n³/6 (a gait model), densely otherwise (a long chain).
  /// @throws std::invalid_argument as the (n, max_rows) constructor.
  ConstrainedSolver(const CoordinateTree& tree, int max_rows, double rank_tolerance = default_rank_tolerance())
      : ConstrainedSolver(tree.size(), max_rows, rank_tolerance) {
    const double n = tree.size();
    if (n > 0 && tree.factor_cost() * kTreeFactorMargin <= n * n * n / 6.0) {
      tree_ = TreeFactor<S>(tree);
      tree_factor_ = true;
      L_.resize(0, 0);  // the dense factor's storage, unused along the tree
    }
  }

  int dof() const { return n_; }
  int max_rows() const { return max_rows_; }
  double rank_tolerance() const { return rank_tolerance_; }
  /// Whether M is factored along the coordinate tree (M = Lᵀ L) rather than densely (M = L Lᵀ).
  bool tree_factor() const { return tree_factor_; }
  /// Whether the last `factor` call succeeded (solves require it).
  bool factored() const { return factored_; }
  /// m, the number of constraint rows of the last factorization.
  int rows() const { return m_; }
  /// r, the numerical rank of S (see the class comment); r = m when no row is redundant.
  int rank() const { return r_; }
  /// Ratio of the largest to the smallest kept pivot of the pivoted Cholesky factorization of S: a
  /// cheap estimate of the condition number of the kept part of S (1 when r = 0).
  double schur_condition() const { return schur_condition_; }

  /// Factors M (Cholesky; only its lower triangle is read, as by Eigen's LLT) and the Schur complement
  /// S = C M⁻¹ Cᵀ of the rows C (m × n). Call once per frame, before the solves: `factor_mass` then
  /// `factor_rows`.
  /// @throws std::invalid_argument for wrong sizes, m > max_rows, m > n, non-finite entries in M or C,
  ///         or an M that is not positive definite; the solver is then left unfactored.
  void factor(const ConstMatrixRef<S>& M, const ConstMatrixRef<S>& C) {
    factor_mass(M);
    factor_rows(C);
  }

  /// The first half of `factor`: the Cholesky factor of M alone. An active set that changes within a
  /// frame (contact::ConstraintSystem::settle) then re-factors only the rows' part, `factor_rows`, whose cost
  /// is O(m n²) instead of the n³/6 of M's dense factor.
  /// @throws std::invalid_argument as `factor` does for M (the message names `ConstrainedSolver::factor`
  ///         and, for a non-positive pivot, the coordinate); the solver is then left unfactored.
  void factor_mass(const ConstMatrixRef<S>& M) {
    static constexpr const char* where = "ConstrainedSolver::factor";
    factored_ = false;
    mass_factored_ = false;
    dense::check_size(M, n_, n_, where, "M", "n x n");
    dense::check_finite_matrix<S>(M, where, "M");
    if (tree_factor_) {
      tree_.factor(M, where);
    } else {
      L_ = M;
      dense::cholesky_in_place<S>(L_, where);
    }
    mass_factored_ = true;
  }

  /// The second half of `factor`: the rows C (m × n) with the M of the last `factor_mass`.
  /// @throws std::invalid_argument as `factor` does for C, or if M is not factored; the solver is then
  ///         left unfactored (M's factor is kept).
  void factor_rows(const ConstMatrixRef<S>& C) {
    static constexpr const char* where = "ConstrainedSolver::factor";
    factored_ = false;
    require(mass_factored_, where, ": M is not factored (factor_mass() has not succeeded)");
    require(C.cols() == n_, where, ": C is ", C.rows(), " x ", C.cols(), ", expected m x n with n = ", n_);
    require(C.rows() <= max_rows_, where, ": C has ", C.rows(), " rows, more than max_rows = ", max_rows_);
    require(C.rows() <= n_, where, ": C has ", C.rows(), " rows, more than the n = ", n_, " degrees of freedom");
    dense::check_finite_matrix<S>(C, where, "C");
    const int m = static_cast<int>(C.rows());

    // W = K⁻¹Cᵀ (M = K Kᵀ) in Y's storage, S = WᵀW (exactly symmetric: the upper triangle mirrors the
    // lower), then Y = K⁻ᵀW = M⁻¹Cᵀ in place.
    auto Y = Y_.leftCols(m);
    Y = C.transpose();
    solve_half(Y);
    auto A = R_.topLeftCorner(m, m);
    A.setZero();
    dense::add_product(A, Y.transpose(), Y);
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < j; ++i) A(i, j) = A(j, i);
    solve_other_half(Y);

    factor_schur(m);
    m_ = m;
    factored_ = true;
  }

  /// The multipliers λ = S_r⁺ (B − C M⁻¹ F) (m × k) of every column of F (n × k) and B (m × k), without
  /// forming q̈. `lambda_out` must be m × k; it may be the same matrix as B.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong. Non-finite entries
  ///         of F or B are not checked: they stay in their own columns.
  void solve_multipliers(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda) const {
    static constexpr const char* where = "ConstrainedSolver::solve_multipliers";
    check_rhs(F, B, where);
    dense::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    const Eigen::Index k = F.cols();
    for (Eigen::Index c = 0; c < k; c += dense::kTile) {
      const Eigen::Index w = dense::tile_size(c, k);
      multipliers_in_place(F.middleCols(c, w), B.middleCols(c, w), lambda.middleCols(c, w));
    }
  }

  /// The multipliers λ (m × k) and the accelerations q̈ = M⁻¹(F + Cᵀλ) (n × k) of every column.
  /// `qdd_out` may be the same matrix as F and `lambda_out` the same as B.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong.
  void solve(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda, MatrixRef<S> qdd) const {
    static constexpr const char* where = "ConstrainedSolver::solve";
    check_rhs(F, B, where);
    dense::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    dense::check_size(qdd, n_, F.cols(), where, "qdd_out", "n x k");
    const Eigen::Index k = F.cols();
    const auto Y = minv_ct();
    for (Eigen::Index c = 0; c < k; c += dense::kTile) {
      const Eigen::Index w = dense::tile_size(c, k);
      auto Q = qdd.middleCols(c, w);
      auto Lam = lambda.middleCols(c, w);
      Q = F.middleCols(c, w);
      // The same operations as solve_multipliers, on a copy of F: λ is identical in both paths.
      multipliers_in_place(Q, B.middleCols(c, w), Lam);
      solve_half(Q);
      solve_other_half(Q);
      dense::add_product(Q, Y, Lam);
    }
  }

  /// Y = M⁻¹Cᵀ (n × m): column i is the acceleration produced by a unit multiplier on row i. With it,
  /// q̈ = M⁻¹F + Yλ and C M⁻¹ F = YᵀF.
  Eigen::Block<const MatrixX<S>> minv_ct() const { return Eigen::Block<const MatrixX<S>>(Y_, 0, 0, n_, m_); }

  /// The Cholesky factor L of M (lower triangular n × n; only valid after `factor`): M = L Lᵀ, or
  /// M = Lᵀ L when `tree_factor()`. Either way L(c, c)² is the pivot of coordinate c and all pivots are
  /// positive exactly when M is positive definite, a small one flagging a nearly singular M; in the
  /// tree order pivot c is that of the reverse elimination (from the last coordinate up), so the
  /// values differ from a dense factor's.
  /// A dense copy, for inspection (it allocates): the tree factor is kept only in its packed rows,
  /// and the solver's own check needs only the diagonal (mass_factor_diagonal).
  MatrixX<S> mass_factor() const {
    if (!tree_factor_) return L_.template triangularView<Eigen::Lower>();
    MatrixX<S> L = MatrixX<S>::Zero(n_, n_);
    tree_.copy_to(L);
    return L;
  }
  /// L(c, c) of mass_factor(), without the copy.
  const S& mass_factor_diagonal(int c) const { return tree_factor_ ? tree_.diagonal(c) : L_(c, c); }

  /// X ← M⁻¹ X in place for X with n rows and any number of columns.
  /// @throws std::invalid_argument if the solver is not factored or X has the wrong number of rows.
  void apply_mass_inverse(MatrixRef<S> X) const {
    static constexpr const char* where = "ConstrainedSolver::apply_mass_inverse";
    check_factored(where);
    require(X.rows() == n_, where, ": X has ", X.rows(), " rows, expected n = ", n_);
    for (Eigen::Index c = 0; c < X.cols(); c += dense::kTile) {
      const Eigen::Index w = dense::tile_size(c, X.cols());
      solve_half(X.middleCols(c, w));
      solve_other_half(X.middleCols(c, w));
    }
  }

  /// M⁻¹ itself (n × n, both triangles) into `Minv_out`: TreeFactor::inverse with the tree factor,
  /// else M⁻¹ applied to the identity's columns by the blocked dense solves. For many
  /// sparse right-hand sides F, M⁻¹F is then one product over F's nonzeros (SparseColumns) in
  /// contiguous axpys, where `apply_mass_inverse` would run two triangular solves per column, each a
  /// chain of short dependent updates (iaa::Engine's q̈: 125 columns, 474 nonzeros of 4625).
  /// @throws std::invalid_argument if the solver is not factored or Minv_out is not n × n.
  void mass_inverse(MatrixRef<S> Minv_out) const {
    static constexpr const char* where = "ConstrainedSolver::mass_inverse";
    check_factored(where);
    dense::check_size(Minv_out, n_, n_, where, "Minv_out", "n x n");
    if (tree_factor_) {
      tree_.inverse(Minv_out);
    } else {
      Minv_out.setIdentity();
      apply_mass_inverse(Minv_out);
    }
  }

  /// G M⁻¹ (p × n) for a small matrix G (p × n), e.g. the rows of an output such as a mass-centre
  /// Jacobian. `GMinv_out` may be the same matrix as G.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong.
  void right_apply_mass_inverse(const ConstMatrixRef<S>& G, MatrixRef<S> GMinv_out) const {
    static constexpr const char* where = "ConstrainedSolver::right_apply_mass_inverse";
    check_factored(where);
    require(G.cols() == n_, where, ": G is ", G.rows(), " x ", G.cols(), ", expected p x n with n = ", n_);
    dense::check_size(GMinv_out, G.rows(), n_, where, "GMinv_out", "p x n");
    GMinv_out = G;
    // G M⁻¹ = G K⁻ᵀ K⁻¹ for M = K Kᵀ (see solve_half): the two right-hand solves in that order.
    if (tree_factor_) {
      tree_.right_solve(GMinv_out);
      tree_.right_transpose_solve(GMinv_out);
    } else {
      dense::right_lower_transpose_solve<S>(L_, GMinv_out);
      dense::right_lower_solve<S>(L_, GMinv_out);
    }
  }

  /// X ← S_r⁺ X in place (X m × k): the multipliers λ = S_r⁺ (B − C M⁻¹ F) of right-hand sides whose
  /// projection B − C M⁻¹ F the caller has formed itself, e.g. as B − Yᵀ F with `minv_ct()` in one
  /// product with other output rows (iaa::Engine). The same operations as `solve_multipliers` after
  /// its product.
  /// @throws std::invalid_argument if the solver is not factored or X does not have m rows.
  void apply_schur_pseudo_inverse(MatrixRef<S> X) const {
    static constexpr const char* where = "ConstrainedSolver::apply_schur_pseudo_inverse";
    check_factored(where);
    require(X.rows() == m_, where, ": X has ", X.rows(), " rows, expected m = ", m_);
    if (r_ == 0) {  // also m = 0; S_r = 0 and S_r⁺ = 0
      X.setZero();
      return;
    }
    if (apply_full_rank_inverse(X)) return;
    for (Eigen::Index c = 0; c < X.cols(); c += dense::kTile)
      pseudo_inverse_in_place(X.middleCols(c, dense::tile_size(c, X.cols())));
  }

  /// The maps of the outputs z = G q̈ (G p × n) of the constrained solution, with which λ and z of
  /// every column (F, B) are one product with F and no q̈ is formed:
  ///   λ = −W F + S_r⁺ B,   z = A F + A_λ S_r⁺ B,
  ///   W = S_r⁺ C M⁻¹ (m × n),   A_λ = G M⁻¹ Cᵀ (p × m),   A = G M⁻¹ − A_λ W (p × n),
  /// from λ = S_r⁺ (B − C M⁻¹ F) and z = G M⁻¹ (F + Cᵀλ). `maps` is (m + p) × n: on entry its last p
  /// rows hold G (its first m rows are not read), on return its first m rows hold −W and its last p
  /// rows A, so that [λ; z] = maps · F + [S_r⁺ B; A_λ S_r⁺ B] for all columns at once (the second term
  /// from `bias_response`). S_r⁺ is applied by substitution (apply_schur_pseudo_inverse), never formed.
  /// C is the m × n rows of the last factorization (the solver does not keep them), A_lambda_out p × m.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong.
  void form_output_maps(const ConstMatrixRef<S>& C, MatrixRef<S> maps, MatrixRef<S> A_lambda_out) const {
    static constexpr const char* where = "ConstrainedSolver::form_output_maps";
    check_factored(where);
    dense::check_size(C, m_, n_, where, "C", "m x n");
    require(maps.rows() >= m_ && maps.cols() == n_, where, ": maps is ", maps.rows(), " x ", maps.cols(),
            ", expected (m + p) x n with m = ", m_, ", n = ", n_);
    const Eigen::Index p = maps.rows() - m_;
    dense::check_size(A_lambda_out, p, m_, where, "A_lambda_out", "p x m");
    auto W = maps.topRows(m_);
    W = minv_ct().transpose();
    apply_schur_pseudo_inverse(W);
    auto A = maps.bottomRows(p);
    right_apply_mass_inverse(A, A);
    A_lambda_out.setZero();
    dense::add_product(A_lambda_out, A, C.transpose());
    // A − A_λ W, then −W: the product with F then gives λ itself.
    W = -W;
    dense::add_narrow_product<S>(A, A_lambda_out, W);
  }

  /// The part of `form_output_maps`' λ and z that the rows' bias b (m) adds to a column: β = S_r⁺ b
  /// (m) and ζ = A_λ β (p), for the A_λ (p × m) of form_output_maps. `beta_out` (m × 1) may be b's
  /// storage; `zeta_out` is p × 1.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong.
  void bias_response(const ConstVectorRef<S>& b, const ConstMatrixRef<S>& A_lambda, MatrixRef<S> beta_out,
                     MatrixRef<S> zeta_out) const {
    static constexpr const char* where = "ConstrainedSolver::bias_response";
    check_factored(where);
    dense::check_size(b.rows(), b.cols(), m_, 1, where, "b", "m x 1");
    require(A_lambda.cols() == m_, where, ": A_lambda is ", A_lambda.rows(), " x ", A_lambda.cols(),
            ", expected p x m with m = ", m_);
    dense::check_size(beta_out, m_, 1, where, "beta_out", "m x 1");
    dense::check_size(zeta_out, A_lambda.rows(), 1, where, "zeta_out", "p x 1");
    beta_out = b;
    apply_schur_pseudo_inverse(beta_out);
    zeta_out.setZero();
    dense::add_narrow_product<S>(zeta_out, A_lambda, beta_out);
  }

  /// q̈ ← q̈ + Y λ = q̈ + M⁻¹Cᵀλ for `qdd` (n × k) and the multipliers λ (m × k): with M⁻¹F in `qdd` on
  /// entry, the accelerations q̈ = M⁻¹(F + Cᵀλ) of multipliers found without them (e.g. by the maps of
  /// form_output_maps). `qdd` must not overlap λ.
  /// @throws std::invalid_argument if the solver is not factored or a size is wrong.
  void recover_accelerations(MatrixRef<S> qdd, const ConstMatrixRef<S>& lambda) const {
    static constexpr const char* where = "ConstrainedSolver::recover_accelerations";
    check_factored(where);
    dense::check_size(lambda, m_, qdd.cols(), where, "lambda", "m x k (k = columns of qdd)");
    require(qdd.rows() == n_, where, ": qdd has ", qdd.rows(), " rows, expected n = ", n_);
    dense::add_narrow_product<S>(qdd, minv_ct(), lambda);
  }

  /// X ← K⁻¹ X (X n × k) for M's factor M = K Kᵀ: K = L with the dense factor, K = Lᵀ with the tree
  /// factor. Then (K⁻¹X)ᵀ(K⁻¹X) = Xᵀ M⁻¹ X for any X, e.g. a Schur complement C M⁻¹ Cᵀ from X = Cᵀ.
  /// Needs only `factor_mass`.
  /// @throws std::invalid_argument if M is not factored or X does not have n rows.
  void solve_mass_factor(MatrixRef<S> X) const {
    static constexpr const char* where = "ConstrainedSolver::solve_mass_factor";
    require(mass_factored_, where, ": M is not factored (factor_mass() has not succeeded)");
    require(X.rows() == n_, where, ": X has ", X.rows(), " rows, expected n = ", n_);
    solve_half(X);
  }

 private:
  void allocate() {
    require(n_ >= 0, "ConstrainedSolver: n is ", n_, ", expected n >= 0");
    require(max_rows_ >= 0, "ConstrainedSolver: max_rows is ", max_rows_, ", expected max_rows >= 0");
    require(rank_tolerance_ >= 0.0 && rank_tolerance_ < 1.0, "ConstrainedSolver: rank_tolerance is ", rank_tolerance_,
            ", expected a value in [0, 1)");
    L_.setZero(n_, n_);
    Y_.setZero(n_, max_rows_);
    R_.setZero(max_rows_, max_rows_);
    Nt_.setZero(max_rows_, max_rows_);
    H_.setZero(max_rows_, max_rows_);
    order_.assign(static_cast<std::size_t>(max_rows_), 0);
    inverse_pivot_.assign(static_cast<std::size_t>(max_rows_), S(0));
    swaps_.assign(static_cast<std::size_t>(max_rows_), 0);
  }

  /// X ← K⁻¹X for M = K Kᵀ: K = L (dense factor) or K = Lᵀ (tree factor). Then M⁻¹X = K⁻ᵀ(K⁻¹X) and
  /// C M⁻¹ Cᵀ = WᵀW with W = K⁻¹Cᵀ.
  void solve_half(MatrixRef<S> X) const {
    if (tree_factor_) {
      tree_.transpose_solve(X);
    } else {
      dense::lower_solve<S>(L_, X);
    }
  }

  /// X ← K⁻ᵀX (see solve_half).
  void solve_other_half(MatrixRef<S> X) const {
    if (tree_factor_) {
      tree_.solve(X);
    } else {
      dense::lower_transpose_solve<S>(L_, X);
    }
  }

  void check_factored(const char* where) const {
    require(factored_, where, ": factor() has not succeeded since construction (or its last call threw)");
  }

  void check_rhs(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, const char* where) const {
    check_factored(where);
    require(F.rows() == n_, where, ": F is ", F.rows(), " x ", F.cols(), ", expected n x k with n = ", n_);
    dense::check_size(B, m_, F.cols(), where, "B", "m x k (k = columns of F)");
  }

  /// Symmetric-pivoted Cholesky of the m × m matrix S in R_ (full storage), stopping at the numerical
  /// rank; then Nt = R11⁻ᵀR21ᵀ and the Cholesky factor of H = I + NtᵀNt (see the class comment).
  void factor_schur(int m) {
    auto A = R_.topLeftCorner(m, m);
    const dense::PivotedCholesky pivoted = dense::pivoted_cholesky_in_place(A, rank_tolerance_, swaps_);
    const int r = pivoted.rank;
    r_ = r;
    schur_condition_ = pivoted.condition;
    for (int i = 0; i < m; ++i) order_[std::size_t(i)] = i;
    for (int j = 0; j < r; ++j) std::swap(order_[std::size_t(j)], order_[std::size_t(swaps_[std::size_t(j)])]);
    for (int i = 0; i < r; ++i) inverse_pivot_[std::size_t(i)] = S(1) / A(i, i);
    const int d = m - r;
    if (r > 0 && d > 0) {
      auto Nt = Nt_.topLeftCorner(r, d);
      Nt = A.block(r, 0, d, r).transpose();
      dense::lower_transpose_solve<S>(A.topLeftCorner(r, r), Nt);
      auto H = H_.topLeftCorner(d, d);
      H.setIdentity();
      dense::add_product(H, Nt.transpose(), Nt);
      // H ≥ I: cannot fail.
      dense::cholesky_in_place<S>(H, "ConstrainedSolver::factor (redundant rows)");
    }
  }

  /// X ← (EᵀE)⁻¹ X for the top r rows X1 of a permuted block, using the bottom d rows X2 as scratch.
  void apply_inverse_gram(MatrixRef<S> X1, MatrixRef<S> X2) const {
    const auto Nt = Nt_.topLeftCorner(r_, m_ - r_);
    const auto LH = H_.topLeftCorner(m_ - r_, m_ - r_);
    X2.setZero();
    dense::add_product(X2, Nt.transpose(), X1);
    dense::lower_solve<S>(LH, X2);
    dense::lower_transpose_solve<S>(LH, X2);
    dense::subtract_product(X1, Nt, X2);
  }

  /// Lam ← S_r⁺ (B − Yᵀ F) for one block of at most kSolverTile columns, in place in Lam.
  void multipliers_in_place(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> Lam) const {
    if (r_ == 0) {  // also m = 0; S_r = 0 and S_r⁺ = 0
      Lam.setZero();
      return;
    }
    Lam = B;
    dense::subtract_product(Lam, minv_ct().transpose(), F);
    if (!apply_full_rank_inverse(Lam)) pseudo_inverse_in_place(Lam);
  }

  /// X ← S⁻¹ X when no row is redundant (r = m) and m ≤ kRegisterRows, column by column with the
  /// column in registers: the pivoting's permutation, the forward and the back substitution with
  /// S's factor (Π S Πᵀ = L Lᵀ), by the reciprocals of its diagonal, then the permutation undone.
  /// Eigen's triangular solves pack L and X first, which at m = 4 and k = 125 costs more than the
  /// multiply-adds. Substitution and not a formed S⁺: with S⁺ as a matrix the residual S λ − x grows by
  /// κ(S), and q̈ = M⁻¹(F + Cᵀλ) with it (tried: in float, q̈ on the redundant-row tests was off by 1.3
  /// against a bound of 0.5). Returns false, leaving X as it is, when the case does not apply.
  bool apply_full_rank_inverse(MatrixRef<S> X) const {
    if (r_ != m_ || m_ == 0 || m_ > kRegisterRows) return false;
    dispatch_fixed<kRegisterRows>(m_, [&](auto rows) {
      constexpr int P = decltype(rows)::value;
      if constexpr (P > 0) full_rank_inverse_columns<P>(X);  // 1 ≤ m ≤ kRegisterRows here
    });
    return true;
  }

  template <int P> void full_rank_inverse_columns(MatrixRef<S> X) const {
    // The factor, the reciprocals and the order as locals: the compiler then knows that the stores
    // into X change none of them, and keeps them in registers across the columns.
    S L[P][P] = {}, inverse[P] = {};
    int order[P];
    for (int i = 0; i < P; ++i) {
      order[i] = order_[std::size_t(i)];
      inverse[i] = inverse_pivot_[std::size_t(i)];
      for (int l = 0; l < i; ++l) L[i][l] = R_(i, l);
    }
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      S* column = X.data() + j * X.outerStride();
      S x[P];
      for (int i = 0; i < P; ++i) x[i] = column[order[i]];
      for (int i = 0; i < P; ++i) {
        S sum = x[i];
        for (int l = 0; l < i; ++l) sum -= L[i][l] * x[l];
        x[i] = sum * inverse[i];
      }
      for (int i = P - 1; i >= 0; --i) {
        S sum = x[i];
        for (int l = i + 1; l < P; ++l) sum -= L[l][i] * x[l];
        x[i] = sum * inverse[i];
      }
      for (int i = 0; i < P; ++i) column[order[i]] = x[i];
    }
  }

  /// X ← S_r⁺ X for one block of at most kSolverTile columns (r > 0).
  void pseudo_inverse_in_place(MatrixRef<S> Lam) const {
    // Pᵀ: the row swaps of the pivoting, in order.
    for (int j = 0; j < r_; ++j) {
      const int p = swaps_[static_cast<std::size_t>(j)];
      if (p != j) Lam.row(j).swap(Lam.row(p));
    }
    const int d = m_ - r_;
    auto X1 = Lam.topRows(r_);
    auto X2 = Lam.bottomRows(d);
    const auto R11 = R_.topLeftCorner(r_, r_);
    if (d > 0) {
      const auto Nt = Nt_.topLeftCorner(r_, d);
      dense::add_product(X1, Nt, X2);  // Eᵀ x̂ = x̂1 + Nt x̂2
      apply_inverse_gram(X1, X2);
    }
    dense::lower_solve<S>(R11, X1);
    dense::lower_transpose_solve<S>(R11, X1);
    if (d > 0) {
      const auto Nt = Nt_.topLeftCorner(r_, d);
      apply_inverse_gram(X1, X2);
      X2.setZero();
      dense::add_product(X2, Nt.transpose(), X1);  // E u = [u; Ntᵀu]
    }
    // P: the swaps undone in reverse order.
    for (int j = r_ - 1; j >= 0; --j) {
      const int p = swaps_[static_cast<std::size_t>(j)];
      if (p != j) Lam.row(j).swap(Lam.row(p));
    }
  }

  /// Orders up to this take apply_full_rank_inverse.
  static constexpr int kRegisterRows = 8;

  int n_ = 0;
  int max_rows_ = 0;
  double rank_tolerance_ = 0.0;
  bool tree_factor_ = false;   ///< M = Lᵀ L along tree_ (else M = L Lᵀ, dense)
  TreeFactor<S> tree_;         ///< M's factor in the tree's packed rows when tree_factor_, else empty
  bool factored_ = false;
  bool mass_factored_ = false;  ///< L_ holds the Cholesky factor of the last factor_mass
  int m_ = 0;
  int r_ = 0;
  double schur_condition_ = 1.0;
  MatrixX<S> L_;   ///< dense Cholesky factor of M (lower triangle), n × n; 0 × 0 with the tree factor
  MatrixX<S> Y_;   ///< M⁻¹Cᵀ in the first m columns, n × max_rows
  MatrixX<S> R_;   ///< S, then its pivoted Cholesky factor (lower trapezoid m × r), max_rows²
  MatrixX<S> Nt_;  ///< R11⁻ᵀR21ᵀ, r × (m − r)
  MatrixX<S> H_;   ///< Cholesky factor of I + NtᵀNt, (m − r)²
  std::vector<int> order_;        ///< row i of the pivoted S is row order_[i] of S (the swaps composed)
  std::vector<S> inverse_pivot_;  ///< 1 / L(i, i) of the pivoted factor, i < r
  std::vector<int> swaps_;  ///< pivot j was swapped with row swaps_[j], j < r
};

}  // namespace stance
