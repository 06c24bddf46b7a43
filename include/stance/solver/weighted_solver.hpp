#pragma once
/// Weighted constraint rows (docs/design.md#weighted-rows, Dorn et al. 2012): soft rows carry weights w ∈
/// [0, 1] (0 = free, 1 = rigid); equality rows (coordinate couplers: holonomic constraints of the model,
/// not contact) hold exactly, as in the hard solve. For each column (F, b) the solver minimizes, over q̈,
/// the soft multipliers λ and the equality multipliers μ,
///   J = w_E² ‖M q̈ − F − Cᵀ W λ − Hᵀ μ‖²_{M⁻¹} + w_C² ‖W (C q̈ − b)‖²_{D⁻¹} + w_R² ‖λ‖²_D
///   subject to H q̈ = b_H,
/// with C (m × n) the soft rows, W = diag(w), H (h × n) the equality rows, ‖x‖²_A = xᵀ A x and
/// D = diag(d), d_i = c_i M⁻¹ c_iᵀ (c_i row i of C): each block is measured in its own physical scale.
/// The reaction along soft row i is w_i λ_i, and that is what the solver returns as its multiplier; the
/// equality rows' multipliers μ are internal forces of the model. The problem is well posed for any
/// soft rows, redundant or conflicting (several points of one rigid foot), and linear in (F, b) with
/// matrices that depend only on the frame: one factorization serves every contributor.
///
/// W scales each soft row wherever it appears, in the residual and in the reaction Cᵀ W λ
/// (docs/design.md#weighted-rows). With W in the residual only, a weight-0 "free" row would still carry
/// a reaction that helps the other rows; with W in both places a weight-0 row is exactly an absent row
/// (tested).
///
/// Scale-free metric. The old form w_E²‖z‖² + w_C²‖W(Cq̈ − b)‖² + w_R²‖λ‖² added N² (and N²m²),
/// m²/s⁴ (and rad²/s⁴) and N², so its answer depended on the model's units and size. A change of units
/// or of every mass is, with the time unit kept, q̈ → s T⁻¹ q̈, M → α T M T, F → α s T F, C → R C T,
/// b → s R b, b_H → s R_H b_H, λ → α s R⁻¹ λ, μ → α s R_H⁻¹ μ, with positive diagonal T (coordinates),
/// R, R_H (rows) and scalars s (length), α (mass); for m → cm, s = 100, T = 100 on rotational and 1
/// on translational coordinates, R = 1 on point rows and 1/100 on angular rows. Under it z ↦ α s T z,
/// so ‖z‖²_{M⁻¹} ↦ α s² ‖z‖²_{M⁻¹}; d_i ↦ R_i² d_i / α, so (w_i ρ_i)²/d_i and d_i λ_i² ↦ α s² times
/// themselves. J is multiplied by the constant α s², so its minimizer maps exactly as physics says
/// (reactions × α for masses × α, q̈ unchanged), and w_E : w_C : w_R are dimensionless. ‖·‖²_{M⁻¹} is
/// the metric of Gauss's principle (the hard solve minimizes it); d_i is the inverse effective mass
/// of row i, the acceleration a unit force along it causes.
///
/// Derivation (reduction to m × m algebra, reusing the hard solver). With M = L Lᵀ, the variables
/// a = Lᵀq̈, f = L⁻¹F, h̃ = H L⁻ᵀ, c̃ = N W C L⁻ᵀ, b̃ = N W b, λ̃ = D^{1/2} λ, N = D^{-1/2}, give
///   J = w_E² ‖a − f − c̃ᵀλ̃ − h̃ᵀμ‖² + w_C² ‖c̃ a − b̃‖² + w_R² ‖λ̃‖²,   h̃ a = b_H.
/// μ is free: minimizing over it removes the part of the residual in range(h̃ᵀ), leaving its projection
/// by Π = I − h̃ᵀ(h̃h̃ᵀ)⁺h̃ onto null(h̃). Split a = a_H + a_⊥ with a_H = h̃ᵀ(h̃h̃ᵀ)⁺b_H fixed by the
/// equality rows and a_⊥ = Π a free; then with c̃_⊥ = c̃ Π, f_⊥ = Π f,
///   J = w_E² ‖a_⊥ − f_⊥ − c̃_⊥ᵀλ̃‖² + w_C² ‖c̃_⊥ a_⊥ − (b̃ − c̃ a_H)‖² + w_R² ‖λ̃‖²,
/// the unconstrained problem with unit mass matrix in the subspace null(h̃). Back in q̈, L⁻ᵀ(a_H + f_⊥)
/// = q̈_H = M⁻¹(F + Hᵀμ₀), μ₀ = S_H⁺(b_H − H M⁻¹F), S_H = H M⁻¹Hᵀ: the hard solve of the equality rows
/// alone. L⁻ᵀc̃_⊥ᵀ = Y = (M⁻¹ − M⁻¹Hᵀ S_H⁺ H M⁻¹) Cᵀ W N, column i the acceleration of a
/// unit force along soft row i with the equality rows held: the hard solve of the equality rows with
/// forces Cᵀ W N and no bias. Then, with Ŝ = c̃_⊥c̃_⊥ᵀ = N W C Y (m × m, the Schur complement of the
/// equality rows in the scaled soft rows, diagonal ≤ w_i²) and the residual
///   r = b̃ − c̃ (a_H + f_⊥) = N W (b − C q̈_H) = N W b − Yᵀ F + Uᵀ b_H,   U = −S_H⁺ H M⁻¹ Cᵀ W N,
/// the reduced objective, in the residual z = a_⊥ − f_⊥ − c̃_⊥ᵀλ̃, is w_E²‖z‖² + w_C²‖u + c̃_⊥z‖² +
/// w_R²‖λ̃‖² with u = Ŝλ̃ − r. Its minimum over z for fixed λ̃ is at z = c̃_⊥ᵀ t, t = T u,
/// T = −w_C² K⁻¹, K = w_E² I + w_C² Ŝ (push-through identity), of value uᵀQu, Q = w_E² w_C² K⁻¹;
/// minimizing over λ̃ then gives the m × m symmetric positive definite system
///   (Ŝ Q Ŝ + w_R² I) λ̃ = Ŝ Q r,
/// and a_⊥ = f_⊥ + c̃_⊥ᵀ(λ̃ + t). Minimizing J over μ gives μ = S_H⁺(b_H − H M⁻¹(F + Cᵀ W λ)): the equality
/// rows' hard multipliers under the applied forces and the soft reactions, μ = μ₀ + U λ̃. Per frame the
/// solver forms P = (ŜQŜ + w_R² I)⁻¹ŜQ and G = Y ((I + TŜ) P − T); per column
///   r = N W b − YᵀF + Uᵀb_H,   λ̃ = P r,   q̈ = q̈_H + G r,   multipliers [W N λ̃; μ₀ + U λ̃].
/// The equality rows hold to rounding: H Y = 0 and H q̈_H = b_H, as in the hard solve (rank-revealing:
/// redundant equality rows are handled as there). The equations-of-motion residual
/// M q̈ − F − CᵀWλ − Hᵀμ = L c̃_⊥ᵀ t does no work on the equality rows (H M⁻¹ applied to it is 0).
/// A soft row with c_i = 0 has d_i = 0; it is taken as free (N_i W_i = 0): no reaction, no effect.
/// Limits: with every w = 1, no equality rows and full-rank rows, λ → S⁻¹(b − C M⁻¹F) (the hard solve)
/// as w_R → 0; for w_R > 0 the scaled multipliers are shrunk by the Tikhonov term, to first order
/// δλ̃ = −w_R² (ŜQŜ)⁻¹ λ̃. Ŝ is dimensionless with diagonal w_i² (no equality rows), so ‖Ŝ‖ ≤ m and
/// the condition number of ŜQŜ + w_R² I is at most 1 + w_C² m² / w_R², whatever the model's units.
///
/// Allocation: workspaces for n coordinates and at most `max_rows` rows (soft and equality) are
/// allocated by the constructor; `factor` and the solves allocate nothing (the hard solver's blocked
/// kernels). Threads: the solves are `const`; one factored solver may serve several threads.

#include "stance/solver/constrained_solver.hpp"
#include "stance/solver/dense_kernels.hpp"

namespace stance {

/// The three weights of the weighted least-squares problem (docs/design.md#weighted-rows), dimensionless:
/// each block of the objective is measured in its own physical scale (the metric of M⁻¹ for the equations of
/// motion, each row's inverse effective mass d_i for its residual and its multiplier; see
/// weighted_solver.hpp), so only their ratios matter and the answer does not depend on the model's units or
/// masses. Meaning, for a soft row of weight w alone (Ŝ ≈ w²) and w_E ≫ w_C: the part of the row's demanded
/// acceleration it leaves unmet is w_R² / (w_R² + w_C² w⁴), and the equations of motion are violated by ≈ w
/// w_C² / w_E² times that unmet part. Defaults 1000 : 100 : 1: a weight-1 row is met to 1e-4 of its demand
/// and the equations of motion hold to ≈ 1e-6 of it, a weight-0.1 row is half met, so the weights of Dorn et
/// al. 2012 span rigid to free; κ(ŜQŜ + w_R² I) ≤ 1 + 1e4 m² keeps the rounding error at ≲ 1e-9 relative for
/// the 30 rows of two five-point feet in double.
struct LeastSquaresWeights {
  double equations = 1000.0;     ///< w_E, on the equations of motion M q̈ − F − Cᵀ W λ − Hᵀ μ (metric M⁻¹)
  double constraints = 100.0;    ///< w_C, on the weighted rows W (C q̈ − b) (metric D⁻¹)
  double regularization = 1.0;   ///< w_R, on the multipliers λ (metric D)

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

  /// Workspaces for n coordinates and at most `max_rows` rows, soft and equality together.
  /// @throws std::invalid_argument for negative sizes or invalid weights.
  WeightedConstrainedSolver(int n, int max_rows, const LeastSquaresWeights& weights = LeastSquaresWeights())
      : n_(n), max_rows_(max_rows), weights_(weights), equality_(std::max(n, 0), std::max(max_rows, 0)) {
    require(n >= 0, "WeightedConstrainedSolver: n is ", n, ", expected n >= 0");
    require(max_rows >= 0 && max_rows <= kMaxRows, "WeightedConstrainedSolver: max_rows is ", max_rows,
            ", expected a value in [0, ", kMaxRows, "]");
    weights.check();
    Ct_.setZero(n, max_rows);
    Y_.setZero(n, max_rows);
    G_.setZero(n, max_rows);
    U_.setZero(max_rows, max_rows);
    S_.setZero(max_rows, max_rows);
    K_.setZero(max_rows, max_rows);
    A_.setZero(max_rows, max_rows);
    P_.setZero(max_rows, max_rows);
    T_.setZero(max_rows, max_rows);
    w_.setZero(max_rows);
    nw_.setZero(max_rows);
    rank_V_.setZero(n, max_rows);
    rank_S_.setZero(max_rows, max_rows);
    rank_swaps_.assign(static_cast<std::size_t>(max_rows), 0);
  }

  int dof() const { return n_; }
  int max_rows() const { return max_rows_; }
  /// m, all rows of the last factorization (soft and equality).
  int rows() const { return m_; }
  /// h, the equality rows of the last factorization (the last h of the m rows).
  int equality_rows() const { return h_; }
  bool factored() const { return factored_; }
  const LeastSquaresWeights& weights() const { return weights_; }
  /// The hard solver of the equality rows alone (its mass factor is the frame's).
  const ConstrainedSolver<S>& equality_solver() const { return equality_; }
  /// r ≤ m, the numerical rank of the last factorization's weighted rows: of Ŝ_w = W C M⁻¹ Cᵀ W over
  /// all m rows (each row scaled by its weight, the equality rows by 1, so a weight-0 row is an absent
  /// row), by the hard solver's test (ConstrainedSolver's rank tolerance on the symmetric-pivoted
  /// Cholesky factor). The weighted solve itself is regularized and well posed at any rank: r says how
  /// many independent directions the rows constrain (e.g. 6 for points of one rigid foot).
  int rank() const { return rank_; }
  /// Ratio of the largest to the smallest kept pivot of Ŝ_w's pivoted Cholesky factor (see `rank`):
  /// an estimate, never above it, of the condition number of its kept part; 1 when r = 0.
  double schur_condition() const { return schur_condition_; }

  /// Factors the frame: M (n × n, lower triangle read), the rows C (m × n) and their weights w (m, each
  /// in [0, 1]). The last `equality_rows` rows of C are equality constraints, held exactly (weight 1
  /// each: coordinate couplers); the others are soft. The soft rows may exceed n (redundant points);
  /// the equality rows may not (as in the hard solve).
  /// @throws std::invalid_argument for wrong sizes, m > max_rows, equality_rows outside [0, m] or > n,
  ///         non-finite entries, a weight outside [0, 1] or an equality row's weight other than 1 (the
  ///         message names the row) or an M that is not positive definite.
  void factor(const ConstMatrixRef<S>& M, const ConstMatrixRef<S>& C, const ConstVectorRef<S>& w, int equality_rows = 0) {
    static constexpr const char* where = "WeightedConstrainedSolver::factor";
    factored_ = false;
    dense::check_size(M, n_, n_, where, "M", "n x n");
    require(C.cols() == n_, where, ": C is ", C.rows(), " x ", C.cols(), ", expected m x n with n = ", n_);
    require(C.rows() <= max_rows_, where, ": C has ", C.rows(), " rows, more than max_rows = ", max_rows_);
    require(w.size() == C.rows(), where, ": ", w.size(), " weights for ", C.rows(), " rows");
    require(equality_rows >= 0 && equality_rows <= C.rows(), where, ": ", equality_rows, " equality rows of ", C.rows(),
            " rows");
    const int m = static_cast<int>(C.rows());
    const int ms = m - equality_rows;
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const double wi = scalar_value(w(i));
      require(wi >= 0.0 && wi <= 1.0, where, ": weight of row ", i, " is ", wi, ", expected a value in [0, 1]");
      require(i < ms || wi == 1.0, where, ": weight of row ", i, " is ", wi, ", but it is an equality row (weight 1)");
    }
    dense::check_finite_matrix<S>(M, where, "M");
    dense::check_finite_matrix<S>(C, where, "C");
    const S wE2 = S(weights_.equations * weights_.equations);
    const S wC2 = S(weights_.constraints * weights_.constraints);
    const S wR2 = S(weights_.regularization * weights_.regularization);

    // The equality rows' hard solve: M = L Lᵀ, M⁻¹Hᵀ and the rank-revealing factor of S_H.
    equality_.factor(M, C.bottomRows(equality_rows));
    for (int i = 0; i < m; ++i) w_(i) = w(i);
    factor_weighted_rows(C);

    // d_i = c_i M⁻¹ c_iᵀ, the rows' own scales, and the scaled weights N W (0 for a zero row).
    auto Ct = Ct_.leftCols(ms);
    Ct = C.topRows(ms).transpose();
    equality_.apply_mass_inverse(Ct);
    for (int i = 0; i < ms; ++i) {
      S d = S(0);
      for (int j = 0; j < n_; ++j) d += C(i, j) * Ct(j, i);
      using std::sqrt;
      nw_(i) = scalar_value(d) > 0.0 ? S(w_(i) / sqrt(d)) : S(0);
    }
    // Cᵀ W N, then Y (accelerations of unit scaled soft forces with the equality rows held) and
    // U = −S_H⁺ H M⁻¹ Cᵀ W N, as the hard solve of the equality rows with no bias.
    for (int i = 0; i < ms; ++i) Ct.col(i) = C.row(i).transpose() * nw_(i);
    auto Y = Y_.leftCols(ms);
    auto U = U_.topLeftCorner(equality_rows, ms);
    U.setZero();
    equality_.solve(Ct, U, U, Y);

    // Ŝ = N W C Y, symmetric positive semi-definite (the mirrored lower triangle).
    auto S_m = S_.topLeftCorner(ms, ms);
    S_m.setZero();
    dense::add_product(S_m, Ct.transpose(), Y);
    symmetrize(S_m);

    // K = w_E² I + w_C² Ŝ and its Cholesky factor in place; T = −w_C² K⁻¹ (so Q = −w_E² T).
    auto K = K_.topLeftCorner(ms, ms);
    K = S_m;
    K *= wC2;
    K.diagonal().array() += wE2;
    dense::cholesky_in_place<S>(K, where);
    auto T = T_.topLeftCorner(ms, ms);
    T.setIdentity();
    T *= -wC2;
    dense::lower_solve<S>(K, T);
    dense::lower_transpose_solve<S>(K, T);
    symmetrize(T);

    // A = Ŝ Q Ŝ + w_R² I = −w_E² Ŝ T Ŝ + w_R² I, then P = A⁻¹ Ŝ Q = −w_E² A⁻¹ Ŝ T.
    auto P = P_.topLeftCorner(ms, ms);
    P.setZero();
    dense::add_product(P, S_m, T);  // Ŝ T
    auto A = A_.topLeftCorner(ms, ms);
    A.setZero();
    dense::add_product(A, P, S_m);  // Ŝ T Ŝ
    A *= -wE2;
    A.diagonal().array() += wR2;
    symmetrize(A);
    dense::cholesky_in_place<S>(A, where);
    P *= -wE2;
    dense::lower_solve<S>(A, P);
    dense::lower_transpose_solve<S>(A, P);

    // E = (I + T Ŝ) P − T in K's storage (its factor is no longer needed), then G = Y E.
    auto E = K;
    E = P - T;
    auto TS = A;  // A's factor is no longer needed either
    TS.setZero();
    dense::add_product(TS, T, S_m);
    dense::add_product(E, TS, P);
    auto G = G_.leftCols(ms);
    G.setZero();
    dense::add_product(G, Y, E);

    m_ = m;
    h_ = equality_rows;
    factored_ = true;
  }

  /// The multipliers (m × k) of every column of F (n × k) and B (m × k), without forming q̈: the soft
  /// rows' reactions W λ, then the equality rows' μ.
  void solve_multipliers(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda) const {
    static constexpr const char* where = "WeightedConstrainedSolver::solve_multipliers";
    check_rhs(F, B, where);
    dense::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    const int ms = m_ - h_;
    for (Eigen::Index c = 0; c < F.cols(); c += dense::kTile) {
      const Eigen::Index width = dense::tile_size(c, F.cols());
      const auto Fc = F.middleCols(c, width);
      const auto Bc = B.middleCols(c, width);
      auto Lam = lambda.middleCols(c, width);
      auto Soft = Lam.topRows(ms);
      auto Mu = Lam.bottomRows(h_);
      residual(Fc, Bc, Soft);
      equality_.solve_multipliers(Fc, Bc.bottomRows(h_), Mu);
      finish(Soft, Mu);
    }
  }

  /// The multipliers (m × k, as `solve_multipliers`) and q̈ (n × k) of every column. `qdd_out` may be
  /// the same matrix as F.
  void solve(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda, MatrixRef<S> qdd) const {
    static constexpr const char* where = "WeightedConstrainedSolver::solve";
    check_rhs(F, B, where);
    dense::check_size(lambda, m_, F.cols(), where, "lambda_out", "m x k");
    dense::check_size(qdd, n_, F.cols(), where, "qdd_out", "n x k");
    const int ms = m_ - h_;
    const auto G = G_.leftCols(ms);
    for (Eigen::Index c = 0; c < F.cols(); c += dense::kTile) {
      const Eigen::Index width = dense::tile_size(c, F.cols());
      const auto Fc = F.middleCols(c, width);
      const auto Bc = B.middleCols(c, width);
      auto Q = qdd.middleCols(c, width);
      auto Lam = lambda.middleCols(c, width);
      auto Soft = Lam.topRows(ms);
      auto Mu = Lam.bottomRows(h_);
      residual(Fc, Bc, Soft);  // r, before Q (which may be F) is overwritten
      equality_.solve(Fc, Bc.bottomRows(h_), Mu, Q);  // q̈_H and μ₀
      dense::add_product(Q, G, Soft);          // + G r
      finish(Soft, Mu);
    }
  }

 private:
  static void symmetrize(MatrixRef<S> X) {
    for (Eigen::Index j = 0; j < X.cols(); ++j)
      for (Eigen::Index i = 0; i < j; ++i) X(i, j) = X(j, i);
  }

  /// rank_ and schur_condition_ from Ŝ_w = VᵀV, V = K⁻¹(W C)ᵀ with M = K Kᵀ the equality solver's
  /// factor of M (after equality_.factor, with the weights in w_).
  void factor_weighted_rows(const ConstMatrixRef<S>& C) {
    const int m = static_cast<int>(C.rows());
    auto V = rank_V_.leftCols(m);
    V = C.transpose();
    for (int i = 0; i < m; ++i) V.col(i) *= w_(i);
    equality_.solve_mass_factor(V);
    auto A = rank_S_.topLeftCorner(m, m);
    A.setZero();
    dense::add_product(A, V.transpose(), V);
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < j; ++i) A(i, j) = A(j, i);
    const dense::PivotedCholesky pivoted = dense::pivoted_cholesky_in_place(A, equality_.rank_tolerance(), rank_swaps_);
    rank_ = pivoted.rank;
    schur_condition_ = pivoted.condition;
  }

  void check_rhs(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, const char* where) const {
    require(factored_, where, ": factor() has not succeeded since construction (or its last call threw)");
    require(F.rows() == n_, where, ": F is ", F.rows(), " x ", F.cols(), ", expected n x k with n = ", n_);
    dense::check_size(B, m_, F.cols(), where, "B", "m x k (k = columns of F)");
  }

  /// R ← N W B_soft − Yᵀ F + Uᵀ B_equality for one tile of columns.
  void residual(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> R) const {
    const int ms = m_ - h_;
    R = nw_.head(ms).asDiagonal() * B.topRows(ms);
    dense::subtract_product(R, Y_.leftCols(ms).transpose(), F);
    dense::add_product(R, U_.topLeftCorner(h_, ms).transpose(), B.bottomRows(h_));
  }

  /// From r and μ₀: λ̃ = P r, μ = μ₀ + U λ̃, and the reactions W N λ̃.
  void finish(MatrixRef<S> Soft, MatrixRef<S> Mu) const {
    const int ms = m_ - h_;
    apply_P(Soft);
    dense::add_product(Mu, U_.topLeftCorner(h_, ms), Soft);
    Soft = nw_.head(ms).asDiagonal() * Soft;
  }

  /// X ← P X, column by column through a copy on the stack (m ≤ kMaxRows).
  void apply_P(MatrixRef<S> X) const {
    const int ms = m_ - h_;
    Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxRows, 1> x(ms);
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      x = X.col(j);
      auto column = X.col(j);
      column.setZero();
      dense::add_product(column, P_.topLeftCorner(ms, ms), x);
    }
  }

  int n_ = 0;
  int max_rows_ = 0;
  LeastSquaresWeights weights_;
  ConstrainedSolver<S> equality_;  ///< the equality rows' hard solve; holds M's factor
  bool factored_ = false;
  int m_ = 0;
  int h_ = 0;
  MatrixX<S> Ct_;  ///< Cᵀ W N (soft rows)
  MatrixX<S> Y_;   ///< (M⁻¹ − M⁻¹Hᵀ S_H⁺ H M⁻¹) Cᵀ W N
  MatrixX<S> G_;   ///< Y ((I + T Ŝ) P − T)
  MatrixX<S> U_;   ///< −S_H⁺ H M⁻¹ Cᵀ W N (h × soft rows)
  MatrixX<S> S_;   ///< Ŝ = N W C Y
  MatrixX<S> K_;   ///< Cholesky factor of w_E² I + w_C² Ŝ, then (I + T Ŝ) P − T
  MatrixX<S> A_;   ///< Cholesky factor of Ŝ Q Ŝ + w_R² I, then T Ŝ
  MatrixX<S> P_;   ///< (Ŝ Q Ŝ + w_R² I)⁻¹ Ŝ Q
  MatrixX<S> T_;   ///< −w_C² K⁻¹
  VectorX<S> w_;   ///< the rows' weights
  VectorX<S> nw_;  ///< N W: w_i / √d_i of the soft rows
  int rank_ = 0;
  double schur_condition_ = 1.0;
  MatrixX<S> rank_V_;            ///< K⁻¹(W C)ᵀ, n × max_rows (factor_weighted_rows)
  MatrixX<S> rank_S_;            ///< Ŝ_w, then its pivoted Cholesky factor, max_rows²
  std::vector<int> rank_swaps_;  ///< the pivoting's swaps of Ŝ_w
};

}  // namespace stance
