#pragma once
/// Induced acceleration analysis of one frame (DESIGN §7): the measured ground reaction replaced by
/// kinematic contact rows at the measured CoPs, and M q̈ = F_k + Cᵀλ_k, C q̈ = b_k solved for every
/// contributor k at once with one factorization.
///
/// Contributors, in OpenSim's output order: `total` (every force, measured u), each actuator column
/// (u = 0: its generalized force alone), `gravity` (G(q), u = 0) and `velocity` (V(q, u) and the rows'
/// bias b(q, u), gravity off). The active rows are decided once, from "total", and held for all, which
/// is what makes the contributions add up: total = Σ actuators + gravity + velocity.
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

#include "stance/algorithm/center_of_mass.hpp"
#include "stance/algorithm/dynamics_terms.hpp"
#include "stance/algorithm/jacobian.hpp"
#include "stance/algorithm/kinematics.hpp"
#include "stance/contact/contact_set.hpp"

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace stance::iaa {

struct EngineOptions {
  contact::ContactSetOptions contacts;
  /// q̈ of every contributor. Without it the hard solve gives the mass-centre and body outputs from
  /// the multipliers alone (DESIGN §6); the weighted solve always forms q̈.
  bool compute_qdd = true;
  /// Bodies whose mass-centre accelerations are reported.
  std::vector<std::string> bodies;
  /// Coordinate couplers: holonomic rows always on in every contributor (contact/coupler.hpp); their
  /// multipliers are internal forces, in no contact's reaction.
  std::vector<contact::CoordinateCoupling> couplers;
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
};

template <class S> class Engine {
 public:
  /// `actuators` names the generalized-force columns passed to `analyze`, in order.
  /// @throws std::invalid_argument for an unknown body or bad contact parameters.
  Engine(const Model<S>& model, std::vector<contact::Contact<S>> contacts, std::vector<std::string> actuators,
         const EngineOptions& options = {})
      : model_(model), data_(model), contacts_(model, std::move(contacts), options.contacts, options.couplers), options_(options),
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
    B_.setZero(contacts_.max_rows(), k);
    lambda_.setZero(contacts_.max_rows(), k);
    J_com_.setZero(3, n);
    A_com_.setZero(3, n);
    A_com_lambda_.setZero(3, contacts_.max_rows());
    J_body_.assign(bodies_.size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, n));
    Jdotu_body_.assign(bodies_.size(), Vector6<S>::Zero());
    result_.qdd.setZero(n, k);
    result_.com.setZero(3, k);
    result_.bodies.assign(bodies_.size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, k));
    result_.reactions.assign(contacts_.contacts().size(), Eigen::Matrix<S, 6, Eigen::Dynamic>::Zero(6, k));
    find_root_translations();
  }

  /// Contributor names: total, the actuators, gravity, velocity.
  const std::vector<std::string>& contributors() const { return names_; }
  int columns() const { return static_cast<int>(names_.size()); }
  const contact::ContactSet<S>& contacts() const { return contacts_; }
  /// Whether the two-way mass-centre check applies to this model (see the file comment).
  bool has_two_way_check() const { return root_ok_; }

  /// Analyses one frame. `F_actuators` (n × number of actuators) holds the actuators' generalized
  /// forces at this frame, `inputs` the measured reaction of each contact.
  /// @throws std::invalid_argument for wrong sizes or non-finite input, naming the coordinate/contact.
  template <class DQ, class DU, class DA>
  const FrameResult<S>& analyze(const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DU>& u,
                                const std::vector<contact::ContactInput>& inputs, const Eigen::MatrixBase<DA>& F_actuators) {
    const int n = model_.nv(), k = columns(), a = static_cast<int>(actuators_);
    model_.check_coordinates(q, "iaa::Engine::analyze", "q");
    model_.check_coordinates(u, "iaa::Engine::analyze", "u");
    require(F_actuators.rows() == n && F_actuators.cols() == a, "iaa::Engine::analyze: actuator forces are ",
            F_actuators.rows(), " x ", F_actuators.cols(), ", expected ", n, " x ", a);
    for (Eigen::Index j = 0; j < F_actuators.cols(); ++j)
      for (Eigen::Index i = 0; i < n; ++i)
        require(is_finite(F_actuators(i, j)), "iaa::Engine::analyze: force of actuator '", names_[std::size_t(j + 1)],
                "' on coordinate '", model_.coordinate(static_cast<int>(i)).name, "' is not finite");

    // Kinematics of (q, u), M, G and V in one forward pass and one backward sweep; nothing below
    // overwrites the kinematics.
    mass_matrix_and_bias_forces(model_, data_, q, u);
    contacts_.prepare(data_, inputs, q, u);
    center_of_mass_jacobian(model_, data_, J_com_);
    const Vector3<S> com_jdotu = center_of_mass_jdotu(model_, data_);
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      const int body = bodies_[b];
      const Vector3<S>& p_cm = model_.body(body).p_BoBcm_B;
      frame_jacobian(model_, data_, body, p_cm, J_body_[b]);
      Jdotu_body_[b] = frame_jdotu(model_, data_, body, p_cm);
    }
    const MatrixX<S>& M = data_.M;
    auto total = F_.col(0);
    F_.middleCols(1, a) = F_actuators;
    F_.col(k - 2) = data_.G;
    F_.col(k - 1) = data_.V;
    total = F_.rightCols(k - 1).rowwise().sum();

    contacts_.settle(M, total);
    const int m = contacts_.rows();
    auto B = B_.topRows(m);
    B.setZero();
    B.col(0) = contacts_.bias();
    B.col(k - 1) = contacts_.bias();
    auto lambda = lambda_.topRows(m);

    const bool form_qdd = options_.compute_qdd || contacts_.weighted();
    if (form_qdd) {
      contacts_.solve(F_, B, lambda, result_.qdd);
      result_.com.noalias() = J_com_ * result_.qdd;
      for (std::size_t b = 0; b < bodies_.size(); ++b) result_.bodies[b].noalias() = J_body_[b] * result_.qdd;
    } else {
      contacts_.solve_multipliers(F_, B, lambda);
      // z = G q̈ = (G M⁻¹) F + (G M⁻¹ Cᵀ) λ for every output G (DESIGN §6).
      const ConstrainedSolver<S>& solver = contacts_.hard_solver();
      auto A_lambda = A_com_lambda_.leftCols(m);
      solver.output_maps(J_com_, A_com_, A_lambda);
      result_.com.noalias() = A_com_ * F_;
      result_.com.noalias() += A_lambda * lambda;
      for (std::size_t b = 0; b < bodies_.size(); ++b) {
        // Through the mass centre's maps by rows: three rows at a time keep the workspaces 3 × n.
        for (int half = 0; half < 2; ++half) {
          solver.output_maps(J_body_[b].middleRows(3 * half, 3), A_com_, A_lambda);
          result_.bodies[b].middleRows(3 * half, 3).noalias() = A_com_ * F_;
          result_.bodies[b].middleRows(3 * half, 3).noalias() += A_lambda * lambda;
        }
      }
    }
    // The velocity-dependent acceleration terms belong to the columns with the measured u.
    for (int j : {0, k - 1}) {
      result_.com.col(j) += com_jdotu;
      for (std::size_t b = 0; b < bodies_.size(); ++b) result_.bodies[b].col(j) += Jdotu_body_[b];
    }
    for (std::size_t c = 0; c < result_.reactions.size(); ++c) contacts_.reaction(static_cast<int>(c), lambda, result_.reactions[c]);

    check_invariants(form_qdd);
    return result_;
  }

  const FrameResult<S>& result() const { return result_; }

 private:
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
  }

  void check_invariants(bool with_qdd) {
    const int k = columns();
    auto residual = [k](const auto& X) {
      double worst = 0.0;
      for (Eigen::Index i = 0; i < X.rows(); ++i) {
        S others = S(0);
        for (int j = 1; j < k; ++j) others += X(i, j);
        worst = std::max(worst, std::abs(scalar_value(X(i, 0) - others)));
      }
      return worst;
    };
    result_.superposition_qdd = with_qdd ? residual(result_.qdd) : 0.0;
    result_.superposition_com = residual(result_.com);
    result_.superposition_reaction = 0.0;
    for (const auto& R : result_.reactions) result_.superposition_reaction = std::max(result_.superposition_reaction, residual(R));

    if (!root_ok_) {
      result_.com_two_way = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    const double mass = scalar_value(model_.total_mass());
    double worst = 0.0;
    for (int j = 0; j < k; ++j) {
      Eigen::Vector3d root_force;
      for (int i = 0; i < 3; ++i) {
        const int c = root_coordinates_[i];
        // The velocity terms V are inertial, not external: drop them from "total" and "velocity".
        double f = scalar_value(F_(c, j));
        if (j == 0 || j == k - 1) f -= scalar_value(F_(c, k - 1));
        root_force(i) = f;
      }
      Eigen::Vector3d force = root_inverse_ * root_force;
      for (const auto& R : result_.reactions)
        for (int i = 0; i < 3; ++i) force(i) += scalar_value(R(3 + i, j));
      for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(scalar_value(result_.com(i, j)) - force(i) / mass));
    }
    result_.com_two_way = worst;
  }

  const Model<S>& model_;
  Data<S> data_;
  contact::ContactSet<S> contacts_;
  EngineOptions options_;
  std::size_t actuators_ = 0;
  std::vector<std::string> names_;
  std::vector<int> bodies_;
  MatrixX<S> F_, B_, lambda_;
  Eigen::Matrix<S, 3, Eigen::Dynamic> J_com_, A_com_, A_com_lambda_;
  std::vector<Eigen::Matrix<S, 6, Eigen::Dynamic>> J_body_;
  std::vector<Vector6<S>> Jdotu_body_;
  FrameResult<S> result_;
  bool root_ok_ = false;
  Eigen::Matrix3d root_directions_ = Eigen::Matrix3d::Zero(), root_inverse_ = Eigen::Matrix3d::Zero();
  int root_coordinates_[3] = {-1, -1, -1};
};

}  // namespace stance::iaa
