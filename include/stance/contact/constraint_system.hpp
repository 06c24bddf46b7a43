#pragma once
/// The constraint system of a frame: every row the frame's solve enforces, the contacts' and the
/// model's own (couplers, locked and prescribed coordinates), and the solvers that factor and solve
/// them. Each foot has its own contact model, their rows are stacked in one solve,
/// the active set decided from the measured load and the "total" solve and then held for every
/// contributor (docs/design.md#activation), and each contact's reaction wrench at its CoP.
///
/// A contact is one of
///  - a composed model at the CoP (`Contact::at_cop<Rolling>(…)`: Rolling, Point, Weld, Ball, …, or a
///    user's own composition), all rows of weight 1, solved as hard constraints;
///  - a time-dependent model (`Contact::time_dependent(…, SinglePoint{})`, time_dependent.hpp): its
///    rows at each of its points, weighted by it frame by frame. SinglePoint is FootWeld's six rows at
///    the CoP with the weights of Dorn et al. 2012 Fig. 1; MultiPoint a Ball at the CoP and the
///    foot-normal row at several sole points, weighted by their distance from the CoP (or,
///    MultiPointRows::BallAtEachPoint, a weighted Ball at each point); a user's own is one more type.
/// Time-dependent models need the weighted least-squares solve (weights between 0 and 1, redundant
/// points); the system uses it whenever one of its contacts is time-dependent, or when asked.
///
/// Model rows (`ModelConstraints`, model/model_constraints.hpp): coordinate couplers, locked and
/// prescribed coordinates. A coupler is the holonomic constraint g(q) = q_dep − f(q_ind) = 0
/// differentiated twice along the motion,
///   g̈ = q̈_dep − f'(q_ind) q̈_ind − f''(q_ind) u_ind² = 0,
/// i.e. the row C q̈ = b with C = e_dep − f'(q_ind) e_ind and b = f''(q_ind) u_ind²; a locked coordinate
/// is the row e_iᵀ q̈ = 0, a prescribed one e_iᵀ q̈ = p̈(t). Their biases are kinematic demands, like the
/// contacts' velocity terms, so they belong to the "total" and "velocity" columns
/// (docs/design.md#model-constraints). They are always on with weight 1, appended after the active
/// contact rows (couplers, then locks, then prescribed), part of every solve and never of a contact's
/// reaction. The weighted solve holds them exactly, as equality rows (weighted_solver.hpp), as the hard
/// solve does.
///
/// Per frame: `prepare` (kinematics and candidate rows at the measured CoPs, after forward kinematics),
/// `settle` (activation and factorization), then any number of solves and reactions. All workspaces
/// are allocated by the constructor: a frame allocates nothing. One ConstraintSystem per thread.

#include "stance/contact/activation.hpp"
#include "stance/model/model_constraints.hpp"
#include "stance/contact/contact_model_rows.hpp"
#include "stance/contact/models.hpp"
#include "stance/contact/time_dependent.hpp"
#include "stance/solver/constrained_solver.hpp"
#include "stance/solver/dense_kernels.hpp"
#include "stance/solver/weighted_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace stance::contact {

/// One foot's contact model, where it acts and when its rows are on.
template <class S> struct Contact {
  std::string name;
  std::string body;  ///< the foot
  ContactModelRows<S> contact_model;  ///< its rows, at the CoP or at each of the weighting's points
  /// The time-dependent model's weights and points (time_dependent.hpp); empty for a composed model
  /// at the CoP, whose rows all have weight 1.
  std::shared_ptr<const RowWeighting> weighting;
  ActivationParameters activation;
  RowOptions options;

  /// A composed contact model (Rolling, Weld, … or a user's composition) at the CoP.
  template <class ContactModelT>
  static Contact at_cop(std::string name, std::string body, const ActivationParameters& activation = {},
                        const RowOptions& options = {}) {
    Contact c;
    c.name = std::move(name);
    c.body = std::move(body);
    c.contact_model = ContactModelRows<S>::template of<ContactModelT>();
    c.activation = activation;
    c.options = options;
    return c;
  }

  /// A time-dependent model (SinglePoint, MultiPoint or a user's own type, time_dependent.hpp): its
  /// `Rows` at each of its points, weighted by it.
  template <class TimeDependentModel>
  static Contact time_dependent(std::string name, std::string body, TimeDependentModel model,
                                const ActivationParameters& activation = {}) {
    Contact c = at_cop<typename TimeDependentModel::Rows>(std::move(name), std::move(body), activation);
    c.weighting = make_row_weighting(std::move(model));
    return c;
  }

  /// The time-dependent model of type W, or nullptr if the contact has another one or none.
  template <class W> const W* time_dependent_model() const { return row_weighting_as<W>(weighting); }

  int points() const { return weighting ? weighting->points() : 1; }
  int max_rows() const { return points() * contact_model.rows; }
  bool time_dependent() const { return weighting != nullptr; }
};

/// The measured ground reaction on one foot in a frame (ground frame, SI units).
struct ContactInput {
  Eigen::Vector3d cop_G = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< m
  Eigen::Vector3d force_G = Eigen::Vector3d::Zero();                                             ///< N
};

enum class SolveMethod {
  Automatic,             ///< weighted least squares if any contact is time-dependent, else hard
  Hard,                  ///< C q̈ = b exactly (rank-revealing for redundant rows)
  WeightedLeastSquares,  ///< docs/design.md#weighted-rows
};

struct ConstraintSystemOptions {
  ActivationPolicy policy = ActivationPolicy::Paper;
  /// 1: decide once from the first "total" solve (Hamner et al. 2013, OpenSim). More: re-solve with the
  /// rows still on and switch off those that now fail their test, until no row changes, at most this
  /// many decisions (rows once off stay off, so this ends within the number of rows).
  int max_passes = 1;
  SolveMethod method = SolveMethod::Automatic;
  LeastSquaresWeights least_squares;
};

/// One contact's state in a frame.
struct ContactReport {
  bool loaded = false;                      ///< the measured load passes the threshold
  Eigen::Vector3d p_BoCoP_B = Eigen::Vector3d::Zero();  ///< the CoP on the foot (m, foot frame)
  std::vector<RowReason> reasons;           ///< per point and primitive (point-major)
  std::vector<double> weights;              ///< per point and primitive, in [0, 1]
  Eigen::Vector3d simulated_force_G = Eigen::Vector3d::Zero();   ///< total solve's reaction (N)
  Eigen::Vector3d simulated_moment_G = Eigen::Vector3d::Zero();  ///< about the CoP (N·m)
};

/// What `settle` did.
struct FrameActivation {
  std::vector<ContactReport> contacts;
  int passes = 0;          ///< activation decisions made from a solve
  bool converged = false;  ///< the last decision repeated the one before (or none depended on a solve)
  int rows = 0;            ///< active rows m
  int rank = 0;            ///< numerical rank of the active rows (hard solve; m for weighted)
  double schur_condition = 1.0;  ///< hard solve: pivot ratio of S (see ConstrainedSolver)
  bool weighted = false;   ///< the frame is solved by weighted least squares
};

template <class S> class ConstraintSystem {
 public:
  /// `constraints` are the model rows (couplers, locked and prescribed coordinates), always on. The hard
  /// solver is given the model's coordinate tree, so it factors M along the tree when that is cheaper
  /// (see ConstrainedSolver::tree_factor); the weighted solver keeps its dense factor of M.
  /// @throws std::invalid_argument naming the contact for an unknown body, ground as the foot,
  ///         invalid activation or model parameters, duplicated names, or max_passes < 1; naming the
  ///         coordinate for an unknown one, a coordinate coupled to itself, or one held twice (locked
  ///         and prescribed, locked or prescribed twice, or locked/prescribed while a coupler drives it).
  ConstraintSystem(const Model<S>& model, std::vector<Contact<S>> contacts, const ConstraintSystemOptions& options = {},
             const ModelConstraints& constraints = {})
      : model_(model), contacts_(std::move(contacts)), options_(options),
        hard_(CoordinateTree(model), count_rows(contacts_) + constraints.rows()),
        weighted_(model.nv(), std::min(count_rows(contacts_) + constraints.rows(), 64), options.least_squares) {
    require(options.max_passes >= 1, "ConstraintSystem: max_passes must be >= 1, got ", options.max_passes);
    const int n = model.nv();
    read_model_constraints(constraints);
    bool any_time_dependent = false;
    for (std::size_t c = 0; c < contacts_.size(); ++c) {
      const Contact<S>& contact = contacts_[c];
      require(!contact.name.empty(), "ConstraintSystem: contact ", c, " has no name");
      for (std::size_t d = 0; d < c; ++d)
        require(contacts_[d].name != contact.name, "ConstraintSystem: two contacts are named '", contact.name, "'");
      require(contact.contact_model.write_rows != nullptr, "contact '", contact.name, "': no contact model");
      int body = -1;
      try {
        body = model.body_index(contact.body);
      } catch (const std::invalid_argument&) {
        require(false, "contact '", contact.name, "': the model '", model.name(), "' has no body '", contact.body, "'");
      }
      require(body > 0, "contact '", contact.name, "': the foot cannot be ground");
      contact.activation.check(contact.name);
      if (contact.weighting) {
        contact.weighting->check(contact.name);
        require(contact.points() >= 1, "contact '", contact.name, "': its time-dependent model has ", contact.points(),
                " points, expected at least one");
      }
      any_time_dependent = any_time_dependent || contact.time_dependent();
      bodies_.push_back(body);
      first_kinematics_.push_back(static_cast<int>(kinematics_.size()));
      first_candidate_.push_back(max_rows_);
      for (int p = 0; p < contact.points(); ++p) kinematics_.emplace_back(n);
      max_rows_ += contact.max_rows();
      ContactReport report;
      const std::size_t slots = static_cast<std::size_t>(contact.points() * contact.contact_model.primitives());
      report.reasons.assign(slots, RowReason::BelowThreshold);
      report.weights.assign(slots, 0.0);
      activation_.contacts.push_back(report);
      previous_.push_back(report.reasons);
      measured_force_G_.push_back(Eigen::Vector3d::Zero());
    }
    contact_rows_ = max_rows_;
    max_rows_ += constraints.rows();
    weighted_mode_ = options.method == SolveMethod::WeightedLeastSquares ||
                     (options.method == SolveMethod::Automatic && any_time_dependent);
    require(!weighted_mode_ || max_rows_ <= WeightedConstrainedSolver<S>::kMaxRows, "ConstraintSystem: ", max_rows_,
            " candidate rows, more than the weighted solver's ", WeightedConstrainedSolver<S>::kMaxRows);
    candidate_C_.setZero(max_rows_, n);
    candidate_b_.setZero(max_rows_);
    candidate_D_.setZero(6, max_rows_);
    candidate_w_.setZero(max_rows_);
    candidate_w_.tail(max_rows_ - contact_rows_).setOnes();
    C_.setZero(max_rows_, n);
    b_.setZero(max_rows_);
    w_.setZero(max_rows_);
    active_.assign(static_cast<std::size_t>(max_rows_), 0);
    lambda_total_.setZero(max_rows_, 1);
    F_total_.setZero(n, 1);
    B_total_.setZero(max_rows_, 1);
    // The locked and prescribed coordinates' rows are e_iᵀ: constant, written once.
    const int first_held = contact_rows_ + static_cast<int>(coupler_names_.size());
    for (std::size_t i = 0; i < held_.size(); ++i) candidate_C_(first_held + static_cast<int>(i), held_[i]) = S(1);
  }

  const std::vector<Contact<S>>& contacts() const { return contacts_; }
  /// Candidate rows: the contacts' and the model rows.
  int max_rows() const { return max_rows_; }
  /// The couplers' names; their rows are the first model rows.
  const std::vector<std::string>& coupler_names() const { return coupler_names_; }
  /// The locked coordinates held (q̈ = 0), then the prescribed ones (q̈ = p̈(t)), by name: their rows
  /// follow the couplers', in this order.
  const std::vector<std::string>& locked_coordinates() const { return locked_names_; }
  const std::vector<std::string>& prescribed_coordinates() const { return prescribed_names_; }
  /// Model rows: couplers, locked and prescribed coordinates; they are the last `model_rows()` active rows.
  int model_rows() const { return max_rows_ - contact_rows_; }
  /// What model row i (0 ≤ i < model_rows()) holds, for messages: "coupler 'c'", "locked coordinate
  /// 'q'" or "prescribed coordinate 'q'".
  std::string model_row_name(int i) const {
    const int couplers = static_cast<int>(coupler_names_.size()), locks = static_cast<int>(locked_names_.size());
    require(i >= 0 && i < model_rows(), "ConstraintSystem::model_row_name: ", i, " is not one of the ", model_rows(), " model rows");
    if (i < couplers) return "coupler '" + coupler_names_[static_cast<std::size_t>(i)] + "'";
    if (i < couplers + locks) return "locked coordinate '" + locked_names_[static_cast<std::size_t>(i - couplers)] + "'";
    return "prescribed coordinate '" + prescribed_names_[static_cast<std::size_t>(i - couplers - locks)] + "'";
  }
  bool weighted() const { return weighted_mode_; }
  const FrameActivation& activation() const { return activation_; }
  /// Kinematics of point p of contact c in this frame (p = 0 for the at-CoP models).
  const ContactKinematics<S>& kinematics(int c, int p = 0) const {
    return kinematics_[static_cast<std::size_t>(first_kinematics_.at(static_cast<std::size_t>(c)) + p)];
  }

  /// Kinematics and candidate rows at the measured CoPs. Call right after forward_kinematics(model,
  /// data, q, u): the rows read the poses, velocities and bias accelerations in `data`, which RNEA-based
  /// algorithms (gravity_force, velocity_force, rnea) overwrite.
  /// The couplers' rows need q and u, the prescribed coordinates' the time: `prepare(data, inputs, q, u, t)`.
  /// @throws std::invalid_argument naming the contact for a wrong number of inputs, a non-finite
  ///         force, or a non-finite CoP on a loaded foot; when the set has couplers or prescribed coordinates.
  void prepare(const Data<S>& data, const std::vector<ContactInput>& inputs) {
    require(coupler_names_.empty() && prescribed_names_.empty(), "ConstraintSystem::prepare: the set has ",
            coupler_names_.size(), " couplers and ", prescribed_names_.size(),
            " prescribed coordinates, whose rows need q, u and the time: call prepare(data, inputs, q, u, time)");
    prepare_contacts(data, inputs);
  }

  /// As `prepare(data, inputs)`, and the model rows at (q, u) (rad, m; rad/s, m/s) and time t (s): the same
  /// q and u as the forward kinematics of `data`. t is read only when the set has prescribed coordinates.
  /// @throws std::invalid_argument as `prepare(data, inputs)`, for wrong sizes of q or u, or for a
  ///         non-finite t when a coordinate is prescribed.
  template <class DQ, class DU>
  void prepare(const Data<S>& data, const std::vector<ContactInput>& inputs, const Eigen::MatrixBase<DQ>& q,
               const Eigen::MatrixBase<DU>& u, double time = std::numeric_limits<double>::quiet_NaN()) {
    require(q.size() == model_.nq() && u.size() == model_.nv(), "ConstraintSystem::prepare: q and u have sizes ", q.size(),
            " and ", u.size(), ", expected ", model_.nq());
    for (std::size_t i = 0; i < coupler_names_.size(); ++i) {
      const int row = contact_rows_ + static_cast<int>(i);
      const int dep = coupler_dependent_[i], ind = coupler_independent_[i];
      const FunctionValue<S> f = coupler_function_[i].evaluate(S(q(ind)));
      candidate_C_.row(row).setZero();
      candidate_C_(row, dep) = S(1);
      candidate_C_(row, ind) = -f.first;
      const S u_ind = S(u(ind));
      candidate_b_(row) = f.second * u_ind * u_ind;
    }
    if (!prescribed_names_.empty()) {
      require(std::isfinite(time), "ConstraintSystem::prepare: coordinate '", prescribed_names_[0],
              "' is prescribed by a function of time, and the time is ", time);
      const int first = max_rows_ - static_cast<int>(prescribed_names_.size());
      for (std::size_t i = 0; i < prescribed_names_.size(); ++i)
        candidate_b_(first + static_cast<int>(i)) = prescribed_function_[i].evaluate(S(time)).second;
    }
    prepare_contacts(data, inputs);
  }

 private:
  void prepare_contacts(const Data<S>& data, const std::vector<ContactInput>& inputs) {
    require(inputs.size() == contacts_.size(), "ConstraintSystem::prepare: ", inputs.size(), " inputs for ", contacts_.size(),
            " contacts");
    for (std::size_t c = 0; c < contacts_.size(); ++c) {
      const Contact<S>& contact = contacts_[c];
      const ContactInput& in = inputs[c];
      require(in.force_G.allFinite(), "contact '", contact.name, "': measured force (", in.force_G.transpose(),
              ") is not finite");
      ContactReport& report = activation_.contacts[c];
      measured_force_G_[c] = in.force_G;
      report.loaded = is_loaded(options_.policy, contact.activation, in.force_G);
      if (!report.loaded) {
        std::fill(report.weights.begin(), report.weights.end(), 0.0);
        report.p_BoCoP_B.setConstant(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      require(in.cop_G.allFinite(), "contact '", contact.name, "': the foot is loaded (", in.force_G.transpose(),
              " N) but its CoP (", in.cop_G.transpose(), ") is not finite");
      const int body = bodies_[c];
      const Transform<S>& X_GB = data.X_GB[static_cast<std::size_t>(body)];
      const Vector3<S> cop_G = in.cop_G.template cast<S>();
      const Vector3<S> p_BoCoP_B = X_GB.R.transpose() * (cop_G - X_GB.p);
      for (int i = 0; i < 3; ++i) report.p_BoCoP_B(i) = scalar_value(p_BoCoP_B(i));

      RowWeightState weight_state;
      weight_state.p_BoCoP_B = report.p_BoCoP_B;
      weight_state.least_squares = options_.least_squares;
      const int primitives = contact.contact_model.primitives();
      int row = first_candidate_[c];
      for (int p = 0; p < contact.points(); ++p) {
        ContactKinematics<S>& k = kinematics_[static_cast<std::size_t>(first_kinematics_[c] + p)];
        // Point p of a time-dependent model: at the CoP, as the at-CoP models, or at its given point,
        // at the CoP's height in the foot frame if it is in the sole plane (ContactPoint).
        Vector3<S> p_BoP_B = p_BoCoP_B;
        if (contact.weighting) {
          const ContactPoint point = contact.weighting->point(p);
          if (point.place != ContactPoint::Place::AtCoP) {
            p_BoP_B = point.p_BoP_B.template cast<S>();
            if (point.place == ContactPoint::Place::InSolePlane) p_BoP_B.y() = p_BoCoP_B.y();
          }
        }
        compute_contact_kinematics(model_, data, body, p_BoP_B, k);
        contact.contact_model.write_rows(k, contact.options, candidate_C_.middleRows(row, contact.contact_model.rows),
                                 candidate_b_.segment(row, contact.contact_model.rows));
        // Unit wrenches at the point, moved to the CoP: a force n at P adds (p_P − p_CoP) × n.
        auto D = candidate_D_.middleCols(row, contact.contact_model.rows);
        contact.contact_model.write_wrench_directions(k, D);
        const Vector3<S> r = k.p_GoP_G - cop_G;
        for (int j = 0; j < contact.contact_model.rows; ++j) {
          const Vector3<S> force = D.col(j).template tail<3>();
          D.col(j).template head<3>() += cross(r, force);
        }
        for (int i = 0; i < primitives; ++i) {
          const double weight = contact.weighting ? contact.weighting->weight(p, i, weight_state) : 1.0;
          report.weights[static_cast<std::size_t>(p * primitives + i)] = weight;
          candidate_w_.segment(row + contact.contact_model.primitive_first_row[static_cast<std::size_t>(i)],
                               contact.contact_model.primitive_rows[static_cast<std::size_t>(i)])
              .setConstant(weight);
        }
        row += contact.contact_model.rows;
      }
    }
  }


 public:
  /// Decides the active rows from the measured loads and the "total" column (generalized forces
  /// F_total, n; the rows' bias is the total's: measured u), and factors the frame's solve with them.
  /// `M` is the frame's mass matrix. Call after `prepare`. Returns the decision, which every
  /// contributor then shares.
  /// @throws std::invalid_argument for wrong sizes, non-finite input, or more active hard rows than
  ///         degrees of freedom (naming the contacts and their rows).
  const FrameActivation& settle(const ConstMatrixRef<S>& M, const ConstVectorRef<S>& F_total) {
    require(F_total.size() == model_.nv(), "ConstraintSystem::settle: F_total has size ", F_total.size(), ", expected ",
            model_.nv());
    F_total_.col(0) = F_total;
    decide(false);
    activation_.passes = 0;
    activation_.converged = true;
    const bool depends_on_solve = options_.policy != ActivationPolicy::AllRowsOn && has_solve_dependent_rows();
    assemble();
    factor(M);
    if (depends_on_solve) {
      activation_.converged = false;
      for (int pass = 1; pass <= options_.max_passes; ++pass) {
        simulate_total();
        for (std::size_t c = 0; c < contacts_.size(); ++c) previous_[c] = activation_.contacts[c].reasons;
        decide(true);
        // A row switched off stays off: with it off the simulated reaction no longer loads it, and
        // the test would switch it back on, so a non-monotone iteration could cycle for ever. The
        // active set then only shrinks, and the iteration ends within the number of rows.
        for (std::size_t c = 0; c < contacts_.size(); ++c)
          for (std::size_t i = 0; i < previous_[c].size(); ++i)
            if (!is_on(previous_[c][i])) activation_.contacts[c].reasons[i] = previous_[c][i];
        activation_.passes = pass;
        bool same = true;
        for (std::size_t c = 0; c < contacts_.size(); ++c) same = same && previous_[c] == activation_.contacts[c].reasons;
        if (same) {
          activation_.converged = true;
          break;
        }
        assemble();
        factor(M, /*mass_factored=*/true);
      }
    }
    return activation_;
  }

  /// m, the active rows after `settle`.
  int rows() const { return m_; }
  /// The active rows C (m × n), their bias b (m, the "total" bias: measured u) and weights (m).
  auto active_rows() const { return C_.topRows(m_); }
  auto bias() const { return b_.head(m_); }
  auto row_weights() const { return w_.head(m_); }
  /// The contact (index into `contacts()`) that active row r belongs to, or −1 for a model row.
  /// @throws std::invalid_argument if r is not an active row.
  int row_contact(int r) const {
    require(r >= 0 && r < m_, "ConstraintSystem::row_contact: row ", r, " is not one of the ", m_, " active rows");
    const int candidate = active_[static_cast<std::size_t>(r)];
    for (std::size_t c = 0; c < contacts_.size(); ++c)
      if (candidate >= first_candidate_[c] && candidate < first_candidate_[c] + contacts_[c].max_rows()) return static_cast<int>(c);
    return -1;
  }

  /// λ (m × k) of every column: generalized forces F (n × k) and biases B (m × k).
  void solve_multipliers(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda) const {
    if (weighted_mode_)
      weighted_.solve_multipliers(F, B, lambda);
    else
      hard_.solve_multipliers(F, B, lambda);
  }
  /// λ (m × k) and q̈ (n × k) of every column.
  void solve(const ConstMatrixRef<S>& F, const ConstMatrixRef<S>& B, MatrixRef<S> lambda, MatrixRef<S> qdd) const {
    if (weighted_mode_)
      weighted_.solve(F, B, lambda, qdd);
    else
      hard_.solve(F, B, lambda, qdd);
  }
  /// The numerical rank of the frame's solve after `settle`: the hard solver's of S = C M⁻¹ Cᵀ, or
  /// the weighted solver's of Ŝ_w = W C M⁻¹ Cᵀ W (ConstrainedSolver::rank,
  /// WeightedConstrainedSolver::rank). (`activation().rank` is m for the weighted solve.)
  int rank() const { return weighted_mode_ ? weighted_.rank() : hard_.rank(); }
  /// The pivot ratio that goes with `rank()`.
  double schur_condition() const { return weighted_mode_ ? weighted_.schur_condition() : hard_.schur_condition(); }

  /// The hard solve's maps of outputs z = G q̈ with the active rows (ConstrainedSolver::form_output_maps:
  /// `maps` (m + p) × n holds G in its last p rows on entry, [−W; A] on return; A_lambda_out p × m).
  /// @throws std::invalid_argument for the weighted solve, or as ConstrainedSolver::form_output_maps.
  void form_output_maps(MatrixRef<S> maps, MatrixRef<S> A_lambda_out) const {
    require(!weighted_mode_, "ConstraintSystem::form_output_maps: the set uses the weighted least-squares solve");
    hard_.form_output_maps(active_rows(), maps, A_lambda_out);
  }
  /// β = S_r⁺ b (m × 1) and ζ = A_λ β (p × 1) of the active rows' bias b, for the A_λ of
  /// `form_output_maps` (ConstrainedSolver::bias_response).
  /// @throws std::invalid_argument for the weighted solve, or as ConstrainedSolver::bias_response.
  void bias_response(const ConstMatrixRef<S>& A_lambda, MatrixRef<S> beta_out, MatrixRef<S> zeta_out) const {
    require(!weighted_mode_, "ConstraintSystem::bias_response: the set uses the weighted least-squares solve");
    hard_.bias_response(bias(), A_lambda, beta_out, zeta_out);
  }

  /// The hard solver, factored with the active rows after `settle` in the hard solve: its factor of
  /// M serves M⁻¹ (apply_mass_inverse, mass_inverse), q̈ from λ (recover_accelerations) and the
  /// pivots of M (mass_factor_diagonal).
  const ConstrainedSolver<S>& hard_solver() const { return hard_; }
  const WeightedConstrainedSolver<S>& weighted_solver() const { return weighted_; }

  /// The reaction wrench of contact c on its foot at its CoP, ground axes, [M; F] (N·m, N), for every
  /// column of the multipliers λ (m × k), into `wrench` (6 × k). Zero for a contact with no active row.
  void reaction(int c, const ConstMatrixRef<S>& lambda, Eigen::Ref<Eigen::Matrix<S, 6, Eigen::Dynamic>> wrench) const {
    require(c >= 0 && c < static_cast<int>(contacts_.size()), "ConstraintSystem::reaction: contact index ", c, " out of range");
    require(lambda.rows() == m_ && wrench.rows() == 6 && wrench.cols() == lambda.cols(), "ConstraintSystem::reaction: λ is ",
            lambda.rows(), " x ", lambda.cols(), " and the output ", wrench.rows(), " x ", wrench.cols(),
            ", expected m x k and 6 x k with m = ", m_);
    const int first = first_candidate_[static_cast<std::size_t>(c)];
    const int last = first + contacts_[static_cast<std::size_t>(c)].max_rows();
    // The contact's active rows are consecutive (assemble lists them contact by contact).
    auto owns = [&](int r) {
      const int candidate = active_[static_cast<std::size_t>(r)];
      return candidate >= first && candidate < last;
    };
    int begin = 0;
    while (begin < m_ && !owns(begin)) ++begin;
    int end = begin;
    while (end < m_ && owns(end)) ++end;
    // The rows' unit wrenches are consecutive candidates when every row of the contact is active (or
    // a leading run of them): then wrench = D λ is one narrow product, each column summed in registers.
    bool consecutive = true;
    for (int r = begin; r < end; ++r) consecutive = consecutive && active_[static_cast<std::size_t>(r)] == active_[static_cast<std::size_t>(begin)] + (r - begin);
    if (consecutive) {
      wrench.setZero();
      if (end > begin)
        dense::add_narrow_product<S>(wrench, candidate_D_.middleCols(active_[static_cast<std::size_t>(begin)], end - begin),
                                     lambda.middleRows(begin, end - begin));
      return;
    }
    // Column by column, each wrench summed in registers over the rows and stored once (row by row,
    // every row re-read and re-stored all k wrenches).
    for (Eigen::Index j = 0; j < lambda.cols(); ++j) {
      Vector6<S> w = Vector6<S>::Zero();
      for (int r = begin; r < end; ++r) w += candidate_D_.col(active_[static_cast<std::size_t>(r)]) * lambda(r, j);
      wrench.col(j) = w;
    }
  }

 private:
  int coordinate_named(const std::string& name, const std::string& who) const {
    require(model_.has_coordinate(name), who, ": the model '", model_.name(), "' has no coordinate '", name, "'");
    return model_.coordinate_index(name);
  }

  /// The model rows' coordinates, checked: each coordinate is driven by at most one of them (a coupler's
  /// dependent, a lock, a prescription), since two would hold it twice, redundantly or in conflict.
  void read_model_constraints(const ModelConstraints& constraints) {
    std::vector<std::string> driver(static_cast<std::size_t>(model_.nv()));
    auto claim = [&](int coordinate, const std::string& who) {
      std::string& owner = driver[static_cast<std::size_t>(coordinate)];
      require(owner.empty(), "coordinate '", model_.coordinate(coordinate).name, "' is held twice: by ", owner, " and by ", who);
      owner = who;
    };
    for (const CoordinateCoupler& coupler : constraints.couplers) {
      const std::string who = "coupler '" + coupler.name + "'";
      const int dependent = coordinate_named(coupler.dependent, who);
      const int independent = coordinate_named(coupler.independent, who);
      require(dependent != independent, who, ": coordinate '", coupler.dependent, "' is coupled to itself");
      claim(dependent, who);
      coupler_names_.push_back(coupler.name);
      coupler_dependent_.push_back(dependent);
      coupler_independent_.push_back(independent);
      coupler_function_.push_back(coupler.function.template cast<S>());
    }
    for (const std::string& name : constraints.locked) {
      const int i = coordinate_named(name, "locked coordinate '" + name + "'");
      claim(i, "its lock");
      locked_names_.push_back(name);
      held_.push_back(i);
    }
    for (const PrescribedCoordinate& p : constraints.prescribed) {
      const int i = coordinate_named(p.coordinate, "prescribed coordinate '" + p.coordinate + "'");
      claim(i, "its prescribed function of time");
      prescribed_names_.push_back(p.coordinate);
      prescribed_function_.push_back(p.function.template cast<S>());
      held_.push_back(i);
    }
  }

  static int count_rows(const std::vector<Contact<S>>& contacts) {
    int rows = 0;
    for (const Contact<S>& c : contacts) rows += c.max_rows();
    return rows;
  }

  bool has_solve_dependent_rows() const {
    for (const Contact<S>& contact : contacts_)
      for (Activation a : contact.contact_model.activations)
        if (a == Activation::FrictionCone || a == Activation::TwistFriction ||
            (a == Activation::NormalForce && options_.policy == ActivationPolicy::OpenSim))
          return true;
    return false;
  }

  /// Reasons for every primitive of every contact, from the measured load and (when `simulated`) the
  /// reactions of the last total solve.
  void decide(bool simulated) {
    for (std::size_t c = 0; c < contacts_.size(); ++c) {
      const Contact<S>& contact = contacts_[c];
      ContactReport& report = activation_.contacts[c];
      ContactLoads loads;
      loads.measured_force_G = measured_force_G_[c];
      loads.has_simulated = simulated;
      loads.simulated_force_G = report.simulated_force_G;
      loads.simulated_moment_G = report.simulated_moment_G;
      const int primitives = contact.contact_model.primitives();
      for (int p = 0; p < contact.points(); ++p) {
        RowReason* reasons = report.reasons.data() + p * primitives;
        decide_rows(contact.contact_model.activations.data(), primitives, options_.policy, contact.activation, loads, reasons);
        for (int i = 0; i < primitives; ++i)
          if (is_on(reasons[i]) && !(report.weights[static_cast<std::size_t>(p * primitives + i)] > 0.0))
            reasons[i] = RowReason::ZeroWeight;
      }
    }
  }

  /// Copies the rows that are on into C_, b_, w_.
  void assemble() {
    int m = 0;
    for (std::size_t c = 0; c < contacts_.size(); ++c) {
      const Contact<S>& contact = contacts_[c];
      const ContactReport& report = activation_.contacts[c];
      if (!report.loaded) continue;
      const int primitives = contact.contact_model.primitives();
      for (int p = 0; p < contact.points(); ++p)
        for (int i = 0; i < primitives; ++i) {
          if (!is_on(report.reasons[static_cast<std::size_t>(p * primitives + i)])) continue;
          const int first = first_candidate_[c] + p * contact.contact_model.rows +
                            contact.contact_model.primitive_first_row[static_cast<std::size_t>(i)];
          for (int r = 0; r < contact.contact_model.primitive_rows[static_cast<std::size_t>(i)]; ++r) {
            C_.row(m) = candidate_C_.row(first + r);
            b_(m) = candidate_b_(first + r);
            w_(m) = candidate_w_(first + r);
            active_[static_cast<std::size_t>(m)] = first + r;
            ++m;
          }
        }
    }
    // The model rows: always on, after the contacts', never part of a reaction.
    for (int r = contact_rows_; r < max_rows_; ++r) {
      C_.row(m) = candidate_C_.row(r);
      b_(m) = candidate_b_(r);
      w_(m) = candidate_w_(r);
      active_[static_cast<std::size_t>(m)] = r;
      ++m;
    }
    m_ = m;
    activation_.rows = m;
  }

  /// Factors the frame's solve with the assembled rows. `mass_factored`: the hard solver already holds
  /// this M's factor from an earlier pass of the same frame, and only the rows' part is redone.
  void factor(const ConstMatrixRef<S>& M, bool mass_factored = false) {
    activation_.weighted = weighted_mode_;
    if (weighted_mode_) {
      // The model rows (the last ones) are holonomic model constraints: held exactly, not weighted.
      weighted_.factor(M, C_.topRows(m_), w_.head(m_), max_rows_ - contact_rows_);
      activation_.rank = m_;
      activation_.schur_condition = 1.0;
      return;
    }
    if (m_ > model_.nv()) {
      std::string who;
      for (std::size_t c = 0; c < contacts_.size(); ++c)
        if (activation_.contacts[c].loaded) who += (who.empty() ? "'" : ", '") + contacts_[c].name + "'";
      require(false, "ConstraintSystem: contacts ", who, " have ", m_, " active rows, more than the model's ", model_.nv(),
              " degrees of freedom; use the weighted least-squares solve for redundant contact points");
    }
    if (!mass_factored) hard_.factor_mass(M);
    hard_.factor_rows(C_.topRows(m_));
    activation_.rank = hard_.rank();
    activation_.schur_condition = hard_.schur_condition();
  }

  /// The total column's reactions, stored in the reports for the next decision.
  void simulate_total() {
    auto B = B_total_.topRows(m_);
    B.col(0) = b_.head(m_);
    auto lambda = lambda_total_.topRows(m_);
    solve_multipliers(F_total_, B, lambda);
    Eigen::Matrix<S, 6, 1> wrench = Eigen::Matrix<S, 6, 1>::Zero();
    for (std::size_t c = 0; c < contacts_.size(); ++c) {
      reaction(static_cast<int>(c), lambda, wrench);
      ContactReport& report = activation_.contacts[c];
      for (int i = 0; i < 3; ++i) {
        report.simulated_moment_G(i) = scalar_value(wrench(i));
        report.simulated_force_G(i) = scalar_value(wrench(3 + i));
      }
    }
  }

  const Model<S>& model_;
  std::vector<Contact<S>> contacts_;
  ConstraintSystemOptions options_;
  ConstrainedSolver<S> hard_;
  WeightedConstrainedSolver<S> weighted_;
  bool weighted_mode_ = false;
  int max_rows_ = 0;
  int contact_rows_ = 0;  ///< candidate rows of the contacts; the model rows follow
  int m_ = 0;
  std::vector<std::string> coupler_names_;
  std::vector<int> coupler_dependent_, coupler_independent_;
  std::vector<CoordinateFunction<S>> coupler_function_;
  std::vector<std::string> locked_names_, prescribed_names_;
  std::vector<int> held_;  ///< coordinate of each lock, then of each prescription (their rows' e_i)
  std::vector<CoordinateFunction<S>> prescribed_function_;
  std::vector<int> bodies_, first_kinematics_, first_candidate_;
  std::vector<ContactKinematics<S>> kinematics_;
  MatrixX<S> candidate_C_;
  VectorX<S> candidate_b_;
  Eigen::Matrix<S, 6, Eigen::Dynamic> candidate_D_;  ///< unit wrench at the CoP of each candidate row
  VectorX<S> candidate_w_;
  MatrixX<S> C_;
  VectorX<S> b_, w_;
  std::vector<int> active_;  ///< candidate row of each active row
  MatrixX<S> lambda_total_, F_total_, B_total_;
  FrameActivation activation_;
  std::vector<std::vector<RowReason>> previous_;
  std::vector<Eigen::Vector3d> measured_force_G_;
};

}  // namespace stance::contact
