#pragma once
/// Inverse dynamics of one frame under external wrenches (measured ground reactions), Eigen only:
/// `ExternalWrench`, `add_external_generalized_force` (τ += Jᵀ w) and `inverse_dynamics`
/// (τ = RNEA − Σ Jᵀ w). Kept apart from `stance/trial/inverse_dynamics.hpp`, whose trial driver reads
/// OpenSim files (pugixml), so that code built on `stance::stance` alone can use the per-frame part.

#include "stance/algorithm/jacobian.hpp"
#include "stance/algorithm/rnea.hpp"

#include <vector>

namespace stance {

/// A force applied at a point of a body, plus a free torque, as OpenSim's ExternalForce applies it:
/// everything in ground axes at the current instant.
template <class S> struct ExternalWrench {
  int body = -1;                                  ///< index of the body the wrench acts on (> 0)
  Vector3<S> force_G = Vector3<S>::Zero();        ///< N, ground axes
  /// m: the point of application (e.g. the CoP) in ground at this instant. The force acts on the
  /// material point of `body` that is there now.
  Vector3<S> p_GoP_G = Vector3<S>::Zero();
  Vector3<S> torque_G = Vector3<S>::Zero();       ///< N·m, a free torque (about any point), ground axes
  /// The force acts at the body's origin (an ExternalForce without a point); p_GoP_G is ignored.
  bool at_body_origin = false;
};

namespace detail {

template <class S> void check_wrench(const Model<S>& model, const ExternalWrench<S>& w, std::size_t k, const char* where) {
  require(w.body > 0 && w.body < model.num_bodies(), where, ": external wrench ", k, " acts on body index ", w.body,
          ", which is not a moving body of model '", model.name(), "' (1 .. ", model.num_bodies() - 1, ")");
  for (int i = 0; i < 3; ++i) {
    require(is_finite(w.force_G(i)) && is_finite(w.torque_G(i)) && (w.at_body_origin || is_finite(w.p_GoP_G(i))), where,
            ": external wrench ", k, " on body '", model.body(w.body).name, "' has a non-finite force, point or torque");
  }
}

/// tau += sign · Jᵀ w; the wrench is checked by the caller.
template <class S, class D>
void accumulate_wrench(const Model<S>& model, const Data<S>& data, const ExternalWrench<S>& w, const S& sign, D& tau) {
  const Vector3<S> p_GoP_G = w.at_body_origin ? Vector3<S>(data.X_GB[static_cast<std::size_t>(w.body)].p) : w.p_GoP_G;
  // The wrench as a spatial force in ground about the ground origin.
  const Vector3<S> n_Go_G = w.torque_G + cross(p_GoP_G, w.force_G);
  stance::detail::for_each_ancestor_column(model, data, w.body, [&](int col, const Motion<S>& s_G) {
    tau(col) += sign * (s_G.template head<3>().dot(n_Go_G) + s_G.template tail<3>().dot(w.force_G));
  });
}

}  // namespace detail

/// Adds the generalized force of `wrench` to `tau`: τ += J_Fᵀ [torque; force], with J_F the frame
/// Jacobian of `body` at the material point P under p_GoP_G (rotation rows ← torque, translation rows
/// ← force). Computed without forming J: for every joint column s (a spatial motion in ground about
/// the ground origin), τ_k += s_ωᵀ (T + p × F) + s_vᵀ F, which is the same sum. Units: N·m for
/// rotational, N for translational coordinates.
/// Needs the poses and motion subspaces of `data` at the current q (forward_kinematics, or rnea).
/// @throws std::invalid_argument for a body index that is not a moving body, a non-finite entry, or a
///         tau of the wrong size.
template <class S, class D>
void add_external_generalized_force(const Model<S>& model, const Data<S>& data, const ExternalWrench<S>& wrench,
                                    const Eigen::MatrixBase<D>& tau_out) {
  D& tau = stance::detail::writable(tau_out);
  require(tau.size() == model.nv(), "add_external_generalized_force: tau has size ", tau.size(), ", expected ", model.nv());
  detail::check_wrench(model, wrench, 0, "add_external_generalized_force");
  detail::accumulate_wrench(model, data, wrench, S(1), tau);
}

/// Inverse dynamics with external wrenches: the generalized forces τ (data.tau; N·m for rotational,
/// N for translational coordinates) that produce q̈ at (q, u) while the wrenches act,
///     τ = M q̈ − G − V − Σ_k J_kᵀ w_k,
/// i.e. M q̈ = τ + G + V + Σ Jᵀ w (docs/design.md#conventions signs), with J_k the frame Jacobian of the
/// wrench's body at its point of application. This is what OpenSim's InverseDynamicsSolver computes
/// (calcResidualForceIgnoringConstraints): constraints, locks and couplers are ignored.
/// @throws std::invalid_argument if q, u or q̈ has the wrong size or a non-finite entry, or a wrench
///         acts on ground or on an unknown body or has a non-finite entry (naming the wrench).
template <class S, class Q, class U, class A>
const VectorX<S>& inverse_dynamics(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q,
                                   const Eigen::MatrixBase<U>& u, const Eigen::MatrixBase<A>& qdd,
                                   const std::vector<ExternalWrench<S>>& wrenches) {
  for (std::size_t k = 0; k < wrenches.size(); ++k) detail::check_wrench(model, wrenches[k], k, "inverse_dynamics");
  rnea(model, data, q, u, qdd);  // also leaves the poses and motion subspaces at q in data
  for (const ExternalWrench<S>& w : wrenches) detail::accumulate_wrench(model, data, w, S(-1), data.tau);
  return data.tau;
}

}  // namespace stance
