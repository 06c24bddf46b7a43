#pragma once
/// Induced acceleration analysis of one frame (docs/design.md#induced-acceleration-analysis): the measured
/// ground reaction replaced by kinematic contact rows at the measured CoPs, and M q̈ = F_k + Cᵀλ_k, C q̈ =
/// b_k solved for every contributor k at once with one factorization.
///
/// Contributors, in OpenSim's output order: `total` (every force, measured u), each actuator column
/// (u = 0: its generalized force alone), `gravity` (G(q), u = 0) and `velocity` (V(q, u) and the rows'
/// bias b(q, u), gravity off). The active rows are decided once, from "total", and held for all, which
/// is what makes the contributions add up: total = Σ actuators + gravity + velocity. The model's own
/// rows (couplers, locked and prescribed coordinates; EngineOptions) are on in every contributor, and
/// their kinematic demands go to `total` and `velocity` (docs/design.md#model-constraints).
///
/// Outputs per contributor: q̈ (optional), the whole-body mass-centre acceleration, chosen bodies'
/// mass-centre linear and angular accelerations, and each contact's reaction wrench at its CoP.
/// Invariants computed every frame:
///  - superposition: max |total − Σ others| over q̈, the mass-centre acceleration and the reactions;
///  - the mass-centre acceleration two ways: J_com q̈ + J̇u_com (J̇u for the total and velocity
///    columns) against (F_ext + Σ contact forces)/m, where F_ext is the resultant external force of the
///    column read from the generalized forces of the root's translations (for a model whose root joint
///    translates along fixed ground directions, those equal the external forces along them: Lagrange's
///    equation of a rigid translation of the whole model, whose kinetic energy does not depend on it).
///    Not applicable (NaN) for models without such a root (a fixed base carries unknown reactions).
///
/// Numerical safeguards, every frame (nothing here is silent):
///  - M is checked on its Cholesky factor, before any contributor is solved: a non-finite entry, or a
///    Cholesky pivot ≤ τ_M · max diag(M)
///    (a zero-mass or nearly massless chain below a joint, a massless body on a free joint), throws
///    std::invalid_argument naming the coordinate and the body its joint moves (`mass_pivot_tolerance`);
///  - the active rows' count, numerical rank and conditioning are reported (`FrameResult::rows`, `rank`,
///    `schur_condition`), for the hard and the weighted solve alike;
///  - each loaded contact whose measured CoP is far from its foot is flagged (`FrameResult::contacts`,
///    `EngineOptions::max_cop_distance`): a flag, not an error;
///  - after the solve, any non-finite output (λ, q̈, reactions, mass-centre or body accelerations)
///    throws std::invalid_argument naming the quantity, the contributor and the row, coordinate,
///    contact or body.
/// The checks themselves are in iaa/checks.hpp.

#include "stance/algorithm/center_of_mass.hpp"
#include "stance/algorithm/dynamics_terms.hpp"
#include "stance/algorithm/jacobian.hpp"
#include "stance/algorithm/kinematics.hpp"
#include "stance/contact/constraint_system.hpp"
#include "stance/iaa/checks.hpp"
#include "stance/solver/dense_kernels.hpp"
#include "stance/solver/sparse_columns.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace stance::iaa {

struct EngineOptions {
  contact::ConstraintSystemOptions contacts;
  /// q̈ of every contributor. The hard solve gives the multipliers and the mass-centre and body outputs
  /// without q̈ either way (docs/design.md#constrained-solve); this adds q̈ = M⁻¹F + Yλ. The weighted
  /// solve always forms q̈ and takes the outputs from it.
  bool compute_qdd = true;
  /// Bodies whose mass-centre accelerations are reported.
  std::vector<std::string> bodies;
  /// Coordinate couplers: holonomic rows always on in every contributor (model/model_constraints.hpp); their
  /// multipliers are internal forces, in no contact's reaction.
  std::vector<CoordinateCoupler> couplers;
  /// The model's locked coordinates (`Coordinate::locked`) are rows q̈_i = 0 of every contributor, as in
  /// OpenSim's IAA: a locked joint does not move (docs/design.md#model-constraints). True frees them,
  /// so that they move under every force like any other coordinate.
  bool free_locked_coordinates = false;
  /// Coordinates prescribed as functions of time: rows q̈_i = p̈(t) of every contributor, whose demand
  /// p̈(t) belongs to the "velocity" contributor (and "total"), as the other rows' kinematic biases do;
  /// `analyze` then needs the frame's time.
  std::vector<PrescribedCoordinate> prescribed;
  /// A loaded contact whose measured CoP is farther than this from the origin of its foot body (m) is
  /// flagged (`ContactCheck::far`). Why 0.40 m: OpenSim feet put the calcaneus origin at the heel,
  /// about 3 cm above the sole, and the toes are a child body, so a CoP under a loaded foot, toes
  /// included, lies within about a foot length of that origin. Measured on the bundled running trial
  /// (running_hamner2010_subject02_iaa, 15 N threshold): at most 0.307 m, at toe-off (17 N, CoP under
  /// the toes); 0.40 m leaves ~30% for larger feet and CoP noise at light loads, while a swing foot is
  /// farther (0.44–0.94 m for that trial's unloaded right foot). A CoP beyond it means the foot is in
  /// the air (or the GRF is assigned to the wrong foot) while the load says stance: the contact rows
  /// are then enforced at a point away from the foot.
  double max_cop_distance = 0.40;
  /// Relative tolerance τ_M of the mass matrix check: a Cholesky pivot of M ≤ τ_M · max diag(M)
  /// throws. Unset: ε^(3/4) of the scalar's value type (1.8e-12 in double and for dual numbers,
  /// 6.5e-6 in float), as the constrained solver's rank tolerance. Why: a pivot of M carries an
  /// absolute rounding error of about ε · max diag(M), so below ε^(3/4) · max its relative error
  /// exceeds ε^(1/4) (1e-4 in double) and the acceleration of that coordinate, which scales with the
  /// pivot's inverse, is both huge and inaccurate; an exactly massless chain leaves a pivot of
  /// rounding size (or exactly 0). Real bodies sit far above it in double: the smallest pivot ratio
  /// of the bundled models at their default pose is 4.0e-6 (Rajagopal's knee_angle_l_beta) to
  /// 1.7e-4 (the planar gait10dof model); gait2392-family models 8.8e-6–9.0e-6 (mtp_angle_l). In
  /// float that is close to ε^(3/4): models with a lighter coordinate are rejected there, rightly,
  /// since float keeps only a few digits of such a pivot.
  std::optional<double> mass_pivot_tolerance;
};

/// Where a loaded contact's measured CoP lies relative to its foot, in one frame.
struct ContactCheck {
  bool loaded = false;  ///< the contact's measured load passes its threshold (its rows are candidates)
  /// Distance from the origin of the contact body to the measured CoP (m); NaN when not loaded.
  double cop_distance = std::numeric_limits<double>::quiet_NaN();
  /// Loaded and cop_distance > EngineOptions::max_cop_distance: the foot is in the air while the
  /// measured load says stance. A flag, not an error: the frame is still solved.
  bool far = false;
};

/// The contributions of one frame; column j of every matrix is contributor j of `Engine::contributors()`.
template <class S> struct FrameResult {
  MatrixX<S> qdd;                                      ///< n × k (rad/s², m/s²), if computed
  Eigen::Matrix<S, 3, Eigen::Dynamic> com;             ///< 3 × k, whole-body mass centre (m/s², ground)
  std::vector<Eigen::Matrix<S, 6, Eigen::Dynamic>> bodies;     ///< per output body: [α; a_cm] (ground)
  std::vector<Eigen::Matrix<S, 6, Eigen::Dynamic>> reactions;  ///< per contact: [M; F] at its CoP (N·m, N, ground)
  double superposition_qdd = 0.0;       ///< max |q̈_total − Σ q̈_others| (0 if q̈ not computed)
  double superposition_com = 0.0;       ///< m/s²
  double superposition_reaction = 0.0;  ///< N or N·m
  double com_two_way = 0.0;             ///< max over columns, m/s² (NaN when not applicable)
  /// Active rows m (contacts' and the model rows') shared by every contributor.
  int rows = 0;
  /// Numerical rank r ≤ m of the active rows: of S = C M⁻¹ Cᵀ for the hard solve (rows beyond it are
  /// redundant and dropped, see ConstrainedSolver), of the weighted rows Ŝ = W C M⁻¹ Cᵀ W for the
  /// weighted solve (a weight-0 row is an absent row), both with the hard solver's rank tolerance. The
  /// weighted solve itself is regularized and well posed for any rank: there r says how many
  /// independent directions the m rows constrain (e.g. 6 for points of one rigid foot).
  int rank = 0;
  /// Ratio of the largest to the smallest kept pivot of the symmetric-pivoted Cholesky factor of S
  /// (hard) or Ŝ (weighted): an estimate, never above it, of the condition number of the kept part
  /// of S; 1 when r = 0.
  double schur_condition = 1.0;
  bool weighted = false;  ///< the frame is solved by weighted least squares
  /// Smallest Cholesky pivot of M over its largest diagonal entry (dimensionless; the check of
  /// EngineOptions::mass_pivot_tolerance passed, so it is above τ_M).
  double mass_pivot_ratio = 1.0;
  /// Per contact, in order: the measured CoP against the foot.
  std::vector<ContactCheck> contacts;
};

template <class S> class Engine {
 public:
  /// `actuators` names the generalized-force columns passed to `analyze`, in order.
  /// @throws std::invalid_argument for an unknown body or bad contact parameters.
  Engine(const Model<S>& model, std::vector<contact::Contact<S>> contacts, std::vector<std::string> actuators,
         const EngineOptions& options = {})
      : model_(model), data_(model), constraints_(model, std::move(contacts), options.contacts, model_constraints(model, options)), options_(options),
        actuators_(actuators.size()) {
    const int n = model.nv();
    names_.push_back("total");
    for (std::string& a : actuators) {
      require(a != "total" && a != "gravity" && a != "velocity", "iaa::Engine: an actuator may not be named '", a, "'");
      names_.push_back(std::move(a));
    }
    names_.push_back("gravity");
    names_.push_back("velocity");
    const int k = columns();
    for (const std::string& body : options.bodies) {
      int index = -1;
      try {
        index = model.body_index(body);
      } catch (const std::invalid_argument&) {
        require(false, "iaa::Engine: output body '", body, "' is not in the model '", model.name(), "'");
      }
      require(index > 0, "iaa::Engine: ground has no mass-centre acceleration");
      bodies_.push_back(index);
    }
    F_.setZero(n, k);
    columns_ = SparseColumns<S>(n, k);
    if (constraints_.weighted()) {
      B_.setZero(constraints_.max_rows(), k);
      lambda_.setZero(constraints_.max_rows(), k);
    }
    bias_multipliers_.setZero(constraints_.max_rows());
    J_com_.setZero(3, n);
    const int outputs = 3 + 6 * static_cast<int>(bodies_.size());
    output_maps_.setZero(constraints_.max_rows() + outputs, n);
    projections_.setZero(constraints_.max_rows() + outputs, k);
    output_lambda_maps_.setZero(outputs, constraints_.max_rows());
    bias_outputs_.setZero(outputs);
    J_body_.assign(bodies_.size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, n));
    Jdotu_body_.assign(bodies_.size(), Vector6<S>::Zero());
    result_.qdd.setZero(n, k);
    result_.com.setZero(3, k);
    result_.bodies.assign(bodies_.size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, k));
    result_.reactions.assign(constraints_.contacts().size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, k));
    result_.contacts.assign(constraints_.contacts().size(), ContactCheck{});
    require(std::isfinite(options.max_cop_distance) && options.max_cop_distance > 0.0,
            "iaa::Engine: max_cop_distance must be finite and > 0, got ", options.max_cop_distance);
    mass_tolerance_ = options.mass_pivot_tolerance.value_or(ConstrainedSolver<S>::default_rank_tolerance());
    require(mass_tolerance_ >= 0.0 && mass_tolerance_ < 1.0, "iaa::Engine: mass_pivot_tolerance is ", mass_tolerance_,
            ", expected a value in [0, 1)");
    L_mass_.setZero(n, n);
    mass_inverse_.setZero(n, n);
    find_root_translations();
  }

  /// Contributor names: total, the actuators, gravity, velocity.
  const std::vector<std::string>& contributors() const { return names_; }
  int columns() const { return static_cast<int>(names_.size()); }
  const contact::ConstraintSystem<S>& constraints() const { return constraints_; }
  /// Whether the two-way mass-centre check applies to this model (see the file comment).
  bool has_two_way_check() const { return root_ok_; }

  /// Analyses one frame. `F_actuators` (n × number of actuators) holds the actuators' generalized
  /// forces at this frame, `inputs` the measured reaction of each contact. Pass q and u as contiguous
  /// vectors (a vector or a segment) and F_actuators as a matrix or a block: anything else, e.g. a
  /// row of a matrix, is copied by Eigen into a temporary, which allocates (see ConstMatrixRef).
  /// @throws std::invalid_argument for wrong sizes or non-finite input, naming the coordinate/contact;
  ///         for a non-finite or (near-)singular M, naming the coordinate and the body its joint moves;
  ///         for any non-finite output, naming the quantity, the contributor and the row, coordinate,
  ///         contact or body (see the file comment).
  /// `time` (s) is read only for prescribed coordinates (EngineOptions::prescribed), which need it.
  const FrameResult<S>& analyze(const ConstVectorRef<S>& q, const ConstVectorRef<S>& u,
                                const std::vector<contact::ContactInput>& inputs, const ConstMatrixRef<S>& F_actuators,
                                double time = std::numeric_limits<double>::quiet_NaN()) {
    const int n = model_.nv(), a = static_cast<int>(actuators_);
    check_state(q, u);
    require(F_actuators.rows() == n && F_actuators.cols() == a, "iaa::Engine::analyze: actuator forces are ",
            F_actuators.rows(), " x ", F_actuators.cols(), ", expected ", n, " x ", a);
    // The hard solve multiplies only the nonzero entries of sparse columns (SparseColumns), with q̈
    // or without: they are gathered here, in the pass over F that checks it is finite.
    const bool weighted = constraints_.weighted();
    if (!(weighted ? all_finite(F_actuators) : gather_actuator_columns(F_actuators)))
      for (Eigen::Index j = 0; j < F_actuators.cols(); ++j)
        for (Eigen::Index i = 0; i < n; ++i)
          require(is_finite(F_actuators(i, j)), "iaa::Engine::analyze: force of actuator '", names_[std::size_t(j + 1)],
                  "' on coordinate '", model_.coordinate(static_cast<int>(i)).name, "' is not finite");
    choose_products();
    if (dense_actuators_) F_.middleCols(1, a) = F_actuators;
    return solve_frame(q, u, inputs, time);
  }

  /// The same analysis with the actuators' generalized forces given by their nonzero entries: n rows,
  /// one column per actuator (SparseColumns::set_entries, e.g. a muscle's R·f on the coordinates it
  /// spans). Nothing outside the stored entries is read, so the frame skips the pass over the dense
  /// n × (number of actuators) matrix that `analyze` with a matrix makes to find them (on the running
  /// trial, 37 × 121 entries for 363 nonzeros). The results are the same as from the dense matrix
  /// with those entries.
  /// @throws std::invalid_argument as the other `analyze`.
  const FrameResult<S>& analyze(const ConstVectorRef<S>& q, const ConstVectorRef<S>& u,
                                const std::vector<contact::ContactInput>& inputs, const SparseColumns<S>& F_actuators,
                                double time = std::numeric_limits<double>::quiet_NaN()) {
    const int n = model_.nv(), a = static_cast<int>(actuators_);
    check_state(q, u);
    require(F_actuators.rows() == n && F_actuators.max_cols() == a, "iaa::Engine::analyze: actuator forces are ",
            F_actuators.rows(), " x ", F_actuators.max_cols(), " sparse columns, expected ", n, " x ", a);
    if (!columns_.set_columns(1, F_actuators))
      for (int j = 0; j < a; ++j)
        for (int e = 0; e < F_actuators.count(j); ++e)
          require(is_finite(F_actuators.values(j)[e]), "iaa::Engine::analyze: force of actuator '", names_[std::size_t(j + 1)],
                  "' on coordinate '", model_.coordinate(F_actuators.row_indices(j)[e]).name, "' is not finite");
    count_actuator_entries();
    choose_products();
    if (dense_actuators_) {
      auto F = F_.middleCols(1, a);
      F.setZero();
      for (int j = 0; j < a; ++j)
        for (int e = 0; e < F_actuators.count(j); ++e) F(F_actuators.row_indices(j)[e], j) = F_actuators.values(j)[e];
    }
    return solve_frame(q, u, inputs, time);
  }

  const FrameResult<S>& result() const { return result_; }
  /// τ_M of the mass matrix check (EngineOptions::mass_pivot_tolerance or its default).
  double mass_pivot_tolerance() const { return mass_tolerance_; }

 private:
  /// The model rows the options ask for: the couplers, the model's locked coordinates unless freed, and
  /// the prescribed coordinates.
  static ModelConstraints model_constraints(const Model<S>& model, const EngineOptions& options) {
    return ModelConstraints(options.couplers,
                            options.free_locked_coordinates ? std::vector<std::string>{} : locked_coordinates(model),
                            options.prescribed);
  }

  /// Whether frames form q̈: when asked, and always for the weighted solve (EngineOptions::compute_qdd).
  bool forms_qdd() const { return options_.compute_qdd || constraints_.weighted(); }

  void check_state(const ConstVectorRef<S>& q, const ConstVectorRef<S>& u) const {
    model_.check_coordinates(q, "iaa::Engine::analyze", "q");
    model_.check_coordinates(u, "iaa::Engine::analyze", "u");
  }

  /// Which products this frame runs, from the actuators' stored entries (actuator_entries_): the λ
  /// path over columns_'s nonzeros or the dense product, q̈ by M⁻¹ or by solves; and so whether F_
  /// needs the actuator columns whole (dense_actuators_): the dense product, the weighted solve and
  /// q̈ by solves do, the sparse product and q̈ by M⁻¹ (form_accelerations) read columns_ alone.
  void choose_products() {
    const int n = model_.nv(), k = columns(), a = static_cast<int>(actuators_);
    sparse_product_ = !constraints_.weighted() && actuator_entries_ <= kSparseDensity * n * a;
    qdd_by_inverse_ = forms_qdd() && sparse_product_ && k >= n;
    dense_actuators_ = !sparse_product_ || (forms_qdd() && !qdd_by_inverse_);
  }

  /// The frame after its actuator columns are in place (columns_ for the hard solve, and F_'s columns
  /// 1 … a when dense_actuators_).
  const FrameResult<S>& solve_frame(const ConstVectorRef<S>& q, const ConstVectorRef<S>& u,
                                    const std::vector<contact::ContactInput>& inputs, double time) {
    const int k = columns(), a = static_cast<int>(actuators_);
    const bool weighted = constraints_.weighted();
    const bool form_qdd = forms_qdd();

    // Kinematics of (q, u), M, G and V in one forward pass and one backward sweep; nothing below
    // overwrites the kinematics.
    mass_matrix_and_bias_forces(model_, data_, q, u);
    constraints_.prepare(data_, inputs, q, u, time);
    center_of_mass_jacobian(model_, data_, J_com_);
    const Vector3<S> com_jdotu = center_of_mass_jdotu(model_, data_);
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      const int body = bodies_[b];
      const Vector3<S>& p_cm = model_.body(body).p_BoBcm_B;
      frame_jacobian(model_, data_, body, p_cm, J_body_[b]);
      Jdotu_body_[b] = frame_jdotu(model_, data_, body, p_cm);
    }
    check_contact_geometry();
    const MatrixX<S>& M = data_.M;
    // The hard solve factors M itself, so its pivots are checked on that factor
    // (checks::check_mass_pivots) and M is factored here only to name the culprit when the solver
    // refuses it: one Cholesky per frame, not two. The weighted solve's factor is internal to it: M is checked up front.
    const bool hard = !constraints_.weighted();
    if (!hard) result_.mass_pivot_ratio = checks::check_mass_matrix(model_, M, mass_tolerance_, L_mass_);
    auto total = F_.col(0);
    F_.col(k - 2) = data_.G;
    F_.col(k - 1) = data_.V;
    if (!sparse_product_) {
      total = F_.rightCols(k - 1).rowwise().sum();
    } else {
      // The same sum, column by column in order; F_ keeps only the total, gravity and velocity columns.
      total.setZero();
      columns_.add_column_sum(total, 1, a);
      total += F_.col(k - 2);
      total += F_.col(k - 1);
      columns_.set_column(0, total);
      columns_.set_column(k - 2, F_.col(k - 2));
      columns_.set_column(k - 1, F_.col(k - 1));
    }

    try {
      constraints_.settle(M, total);
    } catch (const std::invalid_argument&) {
      // Throws naming the coordinate if M is what the solver refused.
      if (hard) result_.mass_pivot_ratio = checks::check_mass_matrix(model_, M, mass_tolerance_, L_mass_);
      throw;
    }
    if (hard)
      result_.mass_pivot_ratio = checks::check_mass_pivots(model_, M, constraints_.hard_solver(), mass_tolerance_, L_mass_);
    const int m = constraints_.rows();
    report_rank();
    // The multipliers: the weighted solver's own, or the first m rows of the hard path's projections.
    auto lambda = (weighted ? lambda_ : projections_).topRows(m);
    if (weighted) {
      // B_ is zero from construction on, but for columns 0 and k − 1, which every frame overwrites
      // (and rows from m on are not read), so it needs no zeroing pass.
      auto B = B_.topRows(m);
      B.col(0) = constraints_.bias();
      B.col(k - 1) = constraints_.bias();
      constraints_.solve(F_, B, lambda, result_.qdd);
      result_.com.noalias() = J_com_ * result_.qdd;
      for (std::size_t b = 0; b < bodies_.size(); ++b) result_.bodies[b].noalias() = J_body_[b] * result_.qdd;
    } else {
      solve_outputs_from_multipliers();
      if (form_qdd) form_accelerations(lambda);
    }
    // The velocity-dependent acceleration terms belong to the columns with the measured u.
    for (int j : {0, k - 1}) {
      result_.com.col(j) += com_jdotu;
      for (std::size_t b = 0; b < bodies_.size(); ++b) result_.bodies[b].col(j) += Jdotu_body_[b];
    }
    for (std::size_t c = 0; c < result_.reactions.size(); ++c) constraints_.reaction(static_cast<int>(c), lambda, result_.reactions[c]);

    check_invariants(form_qdd, lambda);
    return result_;
  }

  /// The hard solve's multipliers and outputs, without q̈ (docs/design.md#constrained-solve;
  /// form_accelerations adds q̈ when asked). Every output is z = G q̈ = (G M⁻¹) F + (G M⁻¹ Cᵀ) λ and λ =
  /// S_r⁺ (B − C M⁻¹ F), where B is the rows' bias b in the total and velocity columns and zero
  /// elsewhere. Both are linear in F, so the maps are formed once on the n coordinates instead of being
  /// applied to the k columns:
  ///   W = S_r⁺ C M⁻¹ (m × n),  A_λ = G M⁻¹ Cᵀ (p × m),  A = G M⁻¹ − A_λ W (p × n),
  /// and then [λ; z] = [−W; A] F for every column at once, plus [β; A_λ β] with β = S_r⁺ b in the two
  /// columns with the bias. The running trial has n = 37 coordinates and k = 125 contributors, so S_r⁺
  /// and A_λ act on 37 columns rather than 125, and the one product over F's nonzero entries
  /// (columns_, gathered in analyze: 474 of 4625 in the running trial) yields λ and every output. The
  /// solver forms the maps (ConstrainedSolver::form_output_maps) and [β; A_λ β] (bias_response).
  /// The multipliers are the first m rows of the result, `projections_`.
  void solve_outputs_from_multipliers() {
    const int m = constraints_.rows(), outputs = 3 + 6 * static_cast<int>(bodies_.size()), k = columns();
    auto maps = output_maps_.topRows(m + outputs);
    auto G = maps.bottomRows(outputs);
    G.topRows(3) = J_com_;
    for (std::size_t b = 0; b < bodies_.size(); ++b) G.middleRows(3 + 6 * static_cast<int>(b), 6) = J_body_[b];
    auto A_lambda = output_lambda_maps_.leftCols(m);
    constraints_.form_output_maps(maps, A_lambda);  // [−W; A] and A_λ
    auto Z = projections_.topRows(m + outputs);
    if (sparse_product_) {
      columns_.multiply(Z, maps);
    } else {
      Z.setZero();
      dense::add_product(Z, maps, F_);
    }
    auto beta = bias_multipliers_.head(m);
    auto zeta = bias_outputs_.head(outputs);
    constraints_.bias_response(A_lambda, beta, zeta);
    for (int j : {0, k - 1}) {
      Z.col(j).head(m) += beta;
      Z.col(j).tail(outputs) += zeta;
    }
    auto z = Z.bottomRows(outputs);
    result_.com = z.topRows(3);
    for (std::size_t b = 0; b < bodies_.size(); ++b) result_.bodies[b] = z.middleRows(3 + 6 * static_cast<int>(b), 6);
  }

  /// q̈ = M⁻¹F + Yλ (Y = M⁻¹Cᵀ) of every column, from the λ of solve_outputs_from_multipliers: the
  /// hard solver's own q̈ (ConstrainedSolver::solve) would form λ again from the dense Yᵀ F, and the
  /// outputs from J q̈, two dense products that the λ path has already replaced by its sparse one.
  /// The same algebra, so q̈ and the outputs agree to rounding (tests/iaa/test_iaa_engine.cpp).
  /// With sparse columns that outnumber the coordinates (qdd_by_inverse_), M⁻¹F is M⁻¹ (formed
  /// once, as n columns) times F's nonzeros, one contiguous axpy of M⁻¹'s column per nonzero. Two
  /// triangular solves per column walk the tree in short dependent updates instead, and the second
  /// fills every coordinate, which costs more on the running trial's 125 columns (BM_RunningQddSolve,
  /// BENCHMARKS.md). With fewer columns than coordinates the solves of the columns cost less than
  /// forming M⁻¹, and are kept.
  void form_accelerations(const ConstMatrixRef<S>& lambda) {
    const ConstrainedSolver<S>& solver = constraints_.hard_solver();
    if (qdd_by_inverse_) {
      solver.mass_inverse(mass_inverse_);
      columns_.multiply(result_.qdd, mass_inverse_);
    } else {
      result_.qdd = F_;
      solver.apply_mass_inverse(result_.qdd);
    }
    solver.recover_accelerations(result_.qdd, lambda);
  }

  /// The CoP of each loaded contact against its foot (after constraints_.prepare).
  void check_contact_geometry() {
    for (std::size_t c = 0; c < result_.contacts.size(); ++c) {
      const contact::ContactReport& report = constraints_.activation().contacts[c];
      ContactCheck& check = result_.contacts[c];
      check.loaded = report.loaded;
      check.cop_distance = report.loaded ? report.p_BoCoP_B.norm() : std::numeric_limits<double>::quiet_NaN();
      // `!(d <= max)` also flags a NaN distance of a loaded foot (the constraint system rejects it first).
      check.far = report.loaded && !(check.cop_distance <= options_.max_cop_distance);
    }
  }

  /// Rows, rank and conditioning of the frame's active rows (after constraints_.settle), from the solver
  /// that solves the frame (ConstraintSystem::rank).
  void report_rank() {
    const contact::FrameActivation& a = constraints_.activation();
    result_.rows = a.rows;
    result_.weighted = a.weighted;
    result_.rank = constraints_.rank();
    result_.schur_condition = constraints_.schur_condition();
  }

  /// Finds coordinates that translate the whole model along fixed ground directions: translation
  /// axes with linear functions of the single joint hanging from ground (all mass beyond it).
  void find_root_translations() {
    root_ok_ = false;
    int root = -1;
    for (int b = 1; b < model_.num_bodies(); ++b)
      if (model_.body(b).parent == 0) {
        if (root != -1) return;  // several subtrees on ground: no single rigid translation
        root = b;
      }
    if (root < 0) return;
    const Joint<S>& joint = model_.joints()[static_cast<std::size_t>(root)];
    const auto& axes = joint.transform().axes;
    int found = 0;
    for (int t = 3; t < 6 && found < 3; ++t) {
      const TransformAxis<S>& axis = axes[static_cast<std::size_t>(t)];
      if (axis.coordinate < 0 || axis.function.kind() != FunctionKind::Linear) continue;
      bool drives_rotation = false;
      for (int r = 0; r < 3; ++r) drives_rotation = drives_rotation || axes[static_cast<std::size_t>(r)].coordinate == axis.coordinate;
      if (drives_rotation) continue;
      const Vector3<S> d = joint.X_PF().R * axis.axis * axis.function.evaluate(S(0)).first;
      for (int i = 0; i < 3; ++i) root_directions_(i, found) = scalar_value(d(i));
      root_coordinates_[found++] = joint.q_index() + axis.coordinate;
    }
    if (found < 3) return;
    Eigen::FullPivLU<Eigen::Matrix3d> lu(root_directions_.transpose());
    if (!lu.isInvertible()) return;
    root_inverse_ = lu.inverse();  // F_ext = (Dᵀ)⁻¹ [F at the root translations]
    root_ok_ = true;
    root_slot_.assign(static_cast<std::size_t>(model_.nv()), -1);
    for (int i = 0; i < 3; ++i) root_slot_[static_cast<std::size_t>(root_coordinates_[i])] = static_cast<signed char>(i);
    root_forces_.setZero(3, columns());
    two_way_.setZero(3, columns());
  }

  /// The actuator columns into columns_ (1 … a): their nonzero entries, in the rows each column
  /// stored in earlier frames when it still fits them (SparseColumns::set_columns), and their count
  /// in actuator_entries_.
  /// @returns whether every entry is finite.
  bool gather_actuator_columns(const ConstMatrixRef<S>& F_actuators) {
    const bool finite = columns_.set_columns(1, F_actuators);
    count_actuator_entries();
    return finite;
  }

  void count_actuator_entries() {
    actuator_entries_ = 0;
    for (std::size_t j = 0; j < actuators_; ++j) actuator_entries_ += columns_.count(static_cast<int>(j) + 1);
  }

  /// The generalized forces of every column at the root's translations (root_forces_, 3 × k, in
  /// check_invariants' doubles): from F_ when it holds the actuator columns, else from columns_'s
  /// stored entries in one pass over them, each entry's row looked up in root_slot_ (a search of each
  /// column for each root coordinate would mispredict its exit once per column).
  void gather_root_forces() {
    const int k = columns(), a = static_cast<int>(actuators_);
    for (int j = 0; j < k; ++j) {
      if (!dense_actuators_ && j >= 1 && j <= a) continue;
      for (int i = 0; i < 3; ++i) root_forces_(i, j) = scalar_value(F_(root_coordinates_[i], j));
    }
    if (dense_actuators_) return;
    root_forces_.middleCols(1, a).setZero();
    for (int j = 1; j <= a; ++j) {
      const int* rows = columns_.row_indices(j);
      const S* values = columns_.values(j);
      for (int e = 0, count = columns_.count(j); e < count; ++e) {
        const int slot = root_slot_[static_cast<std::size_t>(rows[e])];
        if (slot >= 0) root_forces_(slot, j) = scalar_value(values[e]);
      }
    }
  }

  /// The superposition residuals and the two-way mass-centre check (FrameResult), and the outputs'
  /// finiteness: an output row holds a non-finite entry exactly when its residual, total − Σ others,
  /// is not finite (∞ and NaN survive every sum: ∞ + x = ∞, ∞ − ∞ = NaN), so the sums that the
  /// residuals need test every entry too, and only a non-finite residual runs the search for the
  /// entry to name (checks::throw_first_non_finite_output). λ and the bodies' outputs have sums for this alone.
  template <class DL> void check_invariants(bool with_qdd, const Eigen::MatrixBase<DL>& lambda) {
    const int k = columns();
    bool finite = true;
    auto residual = [k, &finite](const auto& X) { return checks::superposition_residual(X, k, finite); };
    result_.superposition_qdd = with_qdd ? residual(result_.qdd) : 0.0;
    result_.superposition_com = residual(result_.com);
    result_.superposition_reaction = 0.0;
    for (const auto& R : result_.reactions) {
      const double worst = residual(R);
      if (!(worst <= result_.superposition_reaction)) result_.superposition_reaction = worst;
    }
    residual(lambda);
    for (const auto& X : result_.bodies) residual(X);
    if (!finite) checks::throw_first_non_finite_output(model_, constraints_, names_, bodies_, result_, lambda, with_qdd);

    if (!root_ok_) {
      result_.com_two_way = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    // One division, not one per column (they were a fifth of this check).
    const double inverse_mass = 1.0 / scalar_value(model_.total_mass());
    gather_root_forces();
    // The velocity terms V are inertial, not external: drop them from "total" and "velocity".
    const Eigen::Vector3d inertial = root_forces_.col(k - 1);
    root_forces_.col(0) -= inertial;
    root_forces_.col(k - 1).setZero();
    // Every column's external force at once: the root's part, then each contact's reaction force
    // (one product and whole-matrix sums; per column, the 3 × 3 product was a call of its own).
    two_way_.noalias() = root_inverse_.lazyProduct(root_forces_);
    for (const auto& R : result_.reactions) two_way_ += checks::values_of(R.template bottomRows<3>());
    two_way_ = checks::values_of(result_.com) - two_way_ * inverse_mass;  // the residuals, m/s²
    result_.com_two_way = checks::largest_magnitude(two_way_.data(), two_way_.size());
  }

  const Model<S>& model_;
  Data<S> data_;
  contact::ConstraintSystem<S> constraints_;
  EngineOptions options_;
  std::size_t actuators_ = 0;
  std::vector<std::string> names_;
  std::vector<int> bodies_;
  /// The λ path multiplies F's nonzero entries alone (columns_) when at most this fraction of the
  /// actuator columns' entries is nonzero. Why a quarter: per entry the blocked dense product is
  /// faster, and columns of random dense forces (the scaling benchmarks) ran slower through columns_;
  /// the running trial's actuator columns are 8 % nonzero, and there the sparse product is faster
  /// (BENCHMARKS.md).
  static constexpr double kSparseDensity = 0.25;
  /// F = [total, actuators, gravity, velocity] (n × k); with the sparse product only its total,
  /// gravity and velocity columns are written, and columns_ holds the nonzero entries of all k.
  MatrixX<S> F_;
  /// The weighted solve's right-hand sides B (max rows × k: the rows' bias in the total and velocity
  /// columns) and multipliers; empty for the hard solve, which takes the bias as one vector.
  MatrixX<S> B_, lambda_;
  SparseColumns<S> columns_;
  bool sparse_product_ = false;  ///< this frame's λ path multiplies columns_ (else F_)
  bool qdd_by_inverse_ = false;  ///< this frame's q̈ is M⁻¹ times columns_ (else solves of F_'s columns)
  bool dense_actuators_ = true;  ///< this frame's F_ holds the actuator columns (choose_products)
  int actuator_entries_ = 0;     ///< entries stored in columns_ for the actuator columns
  Eigen::Matrix<S, 3, Eigen::Dynamic> J_com_;
  /// The λ path's workspaces (solve_outputs_from_multipliers): the stacked maps [−W; A] ((max rows +
  /// 3 + 6 · bodies) × n), their product with F ([λ; outputs], × k), the output rows' A_λ = G M⁻¹ Cᵀ
  /// ((3 + 6 · bodies) × max rows), and the bias's β = S_r⁺ b and A_λ β.
  MatrixX<S> output_maps_, projections_, output_lambda_maps_;
  VectorX<S> bias_multipliers_, bias_outputs_;
  std::vector<Eigen::Matrix<S, 6, Eigen::Dynamic>> J_body_;
  std::vector<Vector6<S>> Jdotu_body_;
  FrameResult<S> result_;
  MatrixX<S> L_mass_;          ///< Cholesky factor of M (checks::check_mass_matrix), n × n
  MatrixX<S> mass_inverse_;    ///< M⁻¹ for q̈ with sparse columns (form_accelerations), n × n
  double mass_tolerance_ = 0.0;
  bool root_ok_ = false;
  Eigen::Matrix3d root_directions_ = Eigen::Matrix3d::Zero(), root_inverse_ = Eigen::Matrix3d::Zero();
  int root_coordinates_[3] = {-1, -1, -1};
  std::vector<signed char> root_slot_;  ///< per coordinate: its index in root_coordinates_, or −1
  Eigen::Matrix<double, 3, Eigen::Dynamic> root_forces_;  ///< gather_root_forces, 3 × k
  /// check_invariants, 3 × k: each column's external force (N), then its two-way residual (m/s²).
  Eigen::Matrix<double, 3, Eigen::Dynamic> two_way_;
};

}  // namespace stance::iaa
