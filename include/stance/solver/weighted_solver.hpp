#pragma once
/// Weighted constraint rows (DESIGN §5.4, `001_…`): rows carry weights w ∈ [0, 1] (0 = free, 1 = rigid),
/// and the constrained dynamics become, for each column (F, b), the weighted least-squares problem
///   min over [q̈; λ] of  w_E²‖M q̈ − F − Cᵀ W λ‖² + w_C²‖W (C q̈ − b)‖² + w_R²‖λ‖²,   W = diag(w),
/// with w_E ≫ w_C ≫ w_R (defaults 1000 : 100 : 1). The reaction along row i is w_i λ_i, and that is
/// what the solver returns as the multiplier of row i. It is well posed for any rows, redundant or
/// conflicting (several points of one rigid foot), and linear in (F, b) with a matrix that depends
/// only on the frame: one factorization serves every contributor, so superposition holds.
///
/// W scales each row wherever it appears, in the constraint residual and in the reaction Cᵀ W λ.
/// DESIGN §5.4 writes W in the residual only; then a weight-0 ("free") row would still carry a
/// reaction, regularized only by w_R, that helps the other rows — a force along a direction the
/// model declares free. With W in both places a weight-0 row is exactly an absent row (tested), and
/// a weight-1 row is the row of the hard solve.
///
/// Reduction to m × m algebra (derived here; it reuses the Cholesky kernels of the hard solver).
/// With the scaled rows Ĉ = W C and b̂ = W b, let Y = M⁻¹Ĉᵀ, S = Ĉ Y, G = YᵀY, r = b̂ − Yᵀ F. The
/// dynamics residual as a force, z = M q̈ − F − Ĉᵀλ, gives q̈ = M⁻¹(F + Ĉᵀλ + z), the constraint
/// residual u + Yᵀz with u = S λ − r, and the objective w_E²‖z‖² + w_C²‖u + Yᵀz‖² + w_R²‖λ‖². Its
/// minimum over z for fixed λ is at z = Y t, t = T u, T = −w_C² K⁻¹, K = w_E² I + w_C² G
/// (push-through identity), with value uᵀ Q u, Q = w_E² w_C² K⁻¹. Minimizing over λ then gives
///   (S Q S + w_R² I) λ = S Q r,
/// an m × m symmetric positive definite system, and q̈ = M⁻¹F + Yλ + M⁻¹Y t. Per frame the solver
/// forms P = (SQS + w_R² I)⁻¹ S Q, Ŷ = Y + M⁻¹Y T S and Ẑ = M⁻¹Y T; per column
///   λ = P r,   q̈ = M⁻¹F + Ŷ λ − Ẑ r,   reaction multipliers W λ.
/// Limits: with every w = 1 and full-rank rows, λ → S⁻¹ r (the hard solve) as w_R → 0; for w_R > 0 the
/// multipliers are shrunk by the Tikhonov term, to first order δλ = −w_R² (SQS)⁻¹ λ. The condition
/// number of SQS + w_R² I is at most 1 + ‖SQS‖/w_R², which bounds the rounding error.
///
/// Allocation: workspaces for n coordinates and at most `max_rows` rows are allocated by the
/// constructor; `factor` and the solves allocate nothing (blocked kernels of the hard solver).
/// Threads: the solves are `const`; one factored solver may serve several threads.

#include "stance/solver/constrained_solver.hpp"

namespace stance {

/// The three weights of the weighted least-squares problem (DESIGN §5.4).
struct LeastSquaresWeights {
  double equations = 1000.0;     ///< w_E, on the equations of motion M q̈ − F − Cᵀλ
  double constraints = 100.0;    ///< w_C, on the weighted rows W (C q̈ − b)
  double regularization = 1.0;   ///< w_R, on the multipliers λ

  /// @throws std::invalid_argument unless all three are finite and positive.
  void check() const {
    require(std::isfinite(equations) && equations > 0.0, "LeastSquaresWeights: w_E must be finite and > 0, got ", equations);
    require(std::isfinite(constraints) && constraints > 0.0, "LeastSquaresWeights: w_C must be finite and > 0, got ",
            constraints);
    require(std::isfinite(regularization) && regularization > 0.0,
            "LeastSquaresWeights: w_R must be finite and > 0, got ", regularization);
  }
};

template <class S> class WeightedConstrainedSolver {
 public:
  using Scalar = S;
  /// Most rows one frame may have (two feet of five three-row points need 30), so that the solves
  /// can keep a column of λ on the stack.
  static constexpr int kMaxRows = 64;

  /// @throws std::invalid_argument for negative sizes or invalid weights.
  WeightedConstrainedSolver(int n, int max_rows, const LeastSquaresWeights& weights = LeastSquaresWeights())
      : n_(n), max_rows_(max_rows), weights_(weights) {
    require(n >= 0, "WeightedConstrainedSolver: n is ", n, ", expected n >= 0");
    require(max_rows >= 0 && max_rows <= kMaxRows, "WeightedConstrainedSolver: max_rows is ", max_rows,
            ", expected a value in [0, ", kMaxRows, "]");
    weights.check();
    L_.setZero(n, n);
    Y_.setZero(n, max_rows);
    Yhat_.setZero(n, max_rows);
    Zhat_.setZero(n, max_rows);
    S_.setZero(max_rows, max_rows);
    K_.setZero(max_rows, max_rows);
    A_.setZero(max_rows, max_rows);
    P_.setZero(max_rows, max_rows);
    T_.setZero(max_rows, max_rows);
    w_.setZero(max_rows);
  }

  int dof() const { return n_; }
  int max_rows() const { return max_rows_; }
  int rows() const { return m_; }
  bool factored() const { return factored_; }
  const LeastSquaresWeights& weights() const { return weights_; }

  /// Factors the frame: M (n × n, lower triangle read), the rows C (m × n) and their weights w (m, each
  /// in [0, 1]). m may exceed n (redundant points).
  /// @throws std::invalid_argument for wrong sizes, m > max_rows, non-finite entries, a weight outside
  ///         [0, 1] (the message names the row) or an M that is not positive definite.
  template <class DM, class DC, class DW>
  void factor(const Eigen::MatrixBase<DM>& M, const Eigen::MatrixBase<DC>& C, const Eigen::MatrixBase<DW>& w) {
    static constexpr const char* where = "WeightedConstrainedSolver::factor";
    factored_ = false;
    detail::check_size(M, n_, n_, where, "M", "n x n");
    require(C.cols() == n_, where, ": C is ", C.rows(), " x ", C.cols(), ", expected m x n with n = ", n_);
    require(C.rows() <= max_rows_, where, ": C has ", C.rows(), " rows, more than max_rows = ", max_rows_);
    require(w.size() == C.rows(), where, ": ", w.size(), " weights for ", C.rows(), " rows");
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const double wi = scalar_value(w(i));
      require(wi >= 0.0 && wi <= 1.0, where, ": weight of row ", i, " is ", wi, ", expected a value in [0, 1]");
    }
    detail::check_finite_matrix(M, where, "M");
    detail::check_finite_matrix(C, where, "C");
    const int m = static_cast<int>(C.rows());
    const S wE2 = S(weights_.equations * weights_.equations);
    const S wC2 = S(weights_.constraints * weights_.constraints);
    const S wR2 = S(weights_.regularization * weights_.regularization);

    for (int i = 0; i < m; ++i) w_(i) = S(w(i));

    L_ = M.template cast<S>();
    detail::cholesky_in_place(L_, where);
    auto Y = Y_.leftCols(m);
    Y = C.transpose().template cast<S>();
    for (int i = 0; i < m; ++i) Y.col(i) *= w_(i);  // Ĉᵀ = Cᵀ W
    detail::lower_solve(L_, Y);
    auto S_m = S_.topLeftCorner(m, m);
    S_m.setZero();
    detail::add_product<false>(S_m, Y.transpose(), Y);  // S = Ĉ M⁻¹ Ĉᵀ = VᵀV with V = L⁻¹Ĉᵀ
    symmetrize(S_m);
    detail::lower_transpose_solve(L_, Y);  // Y = M⁻¹Ĉᵀ

    // K = w_E² I + w_C² G, G = YᵀY, and its Cholesky factor in place.
    auto K = K_.topLeftCorner(m, m);
    K.setZero();
    detail::add_product<false>(K, Y.transpose(), Y);
    K *= wC2;
    K.diagonal().array() += wE2;
    symmetrize(K);
    detail::cholesky_in_place(K, where);

    // T = −w_C² K⁻¹ (so Q = −w_E² T).
    auto T = T_.topLeftCorner(m, m);
    T.setIdentity();
    T *= -wC2;
    detail::lower_solve(K, T);
    detail::lower_transpose_solve(K, T);
    symmetrize(T);

    // A = S Q S + w_R² I = −w_E² S T S + w_R² I, then P = A⁻¹ S Q = −w_E² A⁻¹ S T.
    auto P = P_.topLeftCorner(m, m);
    P.setZero();
    detail::add_product<false>(P, S_m, T);  // S T
    auto A = A_.topLeftCorner(m, m);
    A.setZero();
    detail::add_product<false>(A, P, S_m);  // S T S
    A *= -wE2;
    A.diagonal().array() += wR2;
    symmetrize(A);
    detail::cholesky_in_place(A, where);
    P *= -wE2;
    detail::lower_solve(A, P);
    detail::lower_transpose_solve(A, P);

    // Ẑ = M⁻¹ Y T and Ŷ = Y + Ẑ S.
    auto Zhat = Zhat_.leftCols(m);
    Zhat.setZero();
    detail::add_product<false>(Zhat, Y, T);
    detail::lower_solve(L_, Zhat);
    detail::lower_transpose_solve(L_, Zhat);
    auto Yhat = Yhat_.leftCols(m);
    Yhat = Y;
    detail::add_product<false>(Yhat, Zhat, S_m);

    m_ = m;
    factored_ = true;
  }

  /// The reaction multipliers W λ (m × k) of every column of F (n × k) and B (m × k), without forming q̈.
  template <class DF, class DB, class DL>
  void solve_multipliers(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DB>& B,
                         const Eigen::MatrixBase<DL>& lambda_out) const {
    static constexpr const char* where = "WeightedConstrainedSolver::solve_multipliers";
    check_rhs(F, B, where);
    DL& lambda = detail::solver_output(lambda_out);
    detail::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    for (Eigen::Index c = 0; c < F.cols(); c += detail::kSolverTile) {
      const Eigen::Index width = detail::tile_size(c, F.cols());
      auto Lam = lambda.middleCols(c, width);
      multipliers(F.middleCols(c, width), B.middleCols(c, width), Lam);
    }
  }

  /// The reaction multipliers W λ (m × k) and q̈ (n × k) of every column. `qdd_out` may be the same
  /// matrix as F.
  template <class DF, class DB, class DL, class DQ>
  void solve(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DB>& B, const Eigen::MatrixBase<DL>& lambda_out,
             const Eigen::MatrixBase<DQ>& qdd_out) const {
    static constexpr const char* where = "WeightedConstrainedSolver::solve";
    check_rhs(F, B, where);
    DL& lambda = detail::solver_output(lambda_out);
    DQ& qdd = detail::solver_output(qdd_out);
    detail::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    detail::check_size(qdd, n_, F.cols(), where, "qdd_out", "n x k");
    const auto Yhat = Yhat_.leftCols(m_);
    const auto Zhat = Zhat_.leftCols(m_);
    for (Eigen::Index c = 0; c < F.cols(); c += detail::kSolverTile) {
      const Eigen::Index width = detail::tile_size(c, F.cols());
      auto Q = qdd.middleCols(c, width);
      auto Lam = lambda.middleCols(c, width);
      Q = F.middleCols(c, width);
      // r = B − YᵀF is needed twice; λ's storage holds it until λ = P r overwrites it.
      residual(Q, B.middleCols(c, width), Lam);
      detail::lower_solve(L_, Q);
      detail::lower_transpose_solve(L_, Q);  // M⁻¹F
      detail::add_product<true>(Q, Zhat, Lam);  // − Ẑ r
      apply_P(Lam);
      detail::add_product<false>(Q, Yhat, Lam);  // + Ŷ λ
      Lam = w_.head(m_).asDiagonal() * Lam;   // reactions W λ
    }
  }

 private:
  template <class D> static void symmetrize(D& X) {
    for (Eigen::Index j = 0; j < X.cols(); ++j)
      for (Eigen::Index i = 0; i < j; ++i) X(i, j) = X(j, i);
  }

  template <class DF, class DB>
  void check_rhs(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DB>& B, const char* where) const {
    require(factored_, where, ": factor() has not succeeded since construction (or its last call threw)");
    static_assert(std::is_same_v<typename DF::Scalar, S> && std::is_same_v<typename DB::Scalar, S>,
                  "WeightedConstrainedSolver: every argument must have the solver's scalar");
    require(F.rows() == n_, where, ": F is ", F.rows(), " x ", F.cols(), ", expected n x k with n = ", n_);
    detail::check_size(B, m_, F.cols(), where, "B", "m x k (k = columns of F)");
  }

  /// R ← W B − Yᵀ F for one tile of columns.
  template <class DF, class DB, class DR>
  void residual(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DB>& B, const Eigen::MatrixBase<DR>& R_out) const {
    DR& R = detail::solver_output(R_out);
    R = w_.head(m_).asDiagonal() * B;
    detail::add_product<true>(R, Y_.leftCols(m_).transpose(), F);
  }

  /// X ← P X, column by column through a copy on the stack (m ≤ kMaxRows).
  template <class DX> void apply_P(DX& X) const {
    Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxRows, 1> x(m_);
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      x = X.col(j);
      auto column = X.col(j);
      column.setZero();
      detail::add_product<false>(column, P_.topLeftCorner(m_, m_), x);
    }
  }

  template <class DF, class DB, class DL>
  void multipliers(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DB>& B, DL& Lam) const {
    residual(F, B, Lam);
    apply_P(Lam);
    Lam = w_.head(m_).asDiagonal() * Lam;
  }

  int n_ = 0;
  int max_rows_ = 0;
  LeastSquaresWeights weights_;
  bool factored_ = false;
  int m_ = 0;
  MatrixX<S> L_;     ///< Cholesky factor of M
  MatrixX<S> Y_;     ///< M⁻¹ Cᵀ W
  MatrixX<S> Yhat_;  ///< Y + M⁻¹ Y T S
  MatrixX<S> Zhat_;  ///< M⁻¹ Y T
  MatrixX<S> S_;     ///< W C M⁻¹ Cᵀ W
  MatrixX<S> K_;     ///< Cholesky factor of w_E² I + w_C² G
  MatrixX<S> A_;     ///< Cholesky factor of S Q S + w_R² I
  MatrixX<S> P_;     ///< (S Q S + w_R² I)⁻¹ S Q
  MatrixX<S> T_;     ///< −w_C² K⁻¹
  VectorX<S> w_;     ///< the rows' weights
};

}  // namespace stance
