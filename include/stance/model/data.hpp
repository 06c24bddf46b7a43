#pragma once
/// `Data<S>`: every workspace the algorithms need for one model, allocated once at construction so
/// that no algorithm allocates. One `Data` per thread; the `Model` is shared read-only.

#include "stance/model/model.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace stance {

template <class S> struct Data {
  explicit Data(const Model<S>& model)
      : X_PB(nb(model)), X_GB(nb(model)), S_J(nb(model), Matrix6<S>::Zero()), S_G(MatrixX6<S>::Zero(model.nv(), 6)), c_J(nb(model), Motion<S>::Zero()),
        v(nb(model), Motion<S>::Zero()), a_bias(nb(model), Motion<S>::Zero()), a(nb(model), Motion<S>::Zero()),
        f(nb(model), Force<S>::Zero()), Ic(nb(model)), IA(nb(model), Matrix6<S>::Zero()), pA(nb(model), Force<S>::Zero()),
        U(nb(model), Matrix6<S>::Zero()), D_inv(nb(model), Matrix6<S>::Zero()), u_A(nb(model), Vector6<S>::Zero()),
        subtree_mass(nb(model), S(0)), subtree_first_moment_G(nb(model), Vector3<S>::Zero()),
        M(MatrixX<S>::Zero(model.nv(), model.nv())), tau(VectorX<S>::Zero(model.nv())),
        qdd(VectorX<S>::Zero(model.nv())), G(VectorX<S>::Zero(model.nv())), V(VectorX<S>::Zero(model.nv())),
        joint_q(VectorX<S>::Zero(model.nq())), joint_u(VectorX<S>::Zero(model.nv())), joint_c(nb(model), Motion<S>::Zero()),
        joint_cached(nb(model), 0) {}

  // Kinematics (forward_kinematics), body-fixed quantities in body axes about the body origin.
  std::vector<Transform<S>> X_PB;   ///< pose of body i in its parent
  std::vector<Transform<S>> X_GB;   ///< pose of body i in ground
  std::vector<Matrix6<S>> S_J;      ///< joint motion subspace of joint i in body i (first dof columns)
  /// The same in ground axes about the ground origin, one row per coordinate: row q is the motion
  /// axis of coordinate q (CRBA). Rows, so that each component of consecutive coordinates is contiguous.
  MatrixX6<S> S_G;
  std::vector<Motion<S>> c_J;       ///< joint bias Ṡu of joint i in body i
  std::vector<Motion<S>> v;         ///< spatial velocity of body i in ground, in body axes
  std::vector<Motion<S>> a_bias;    ///< spatial acceleration of body i when q̈ = 0 (no gravity)
  std::vector<Motion<S>> a;         ///< spatial acceleration workspace (RNEA, ABA)
  std::vector<Force<S>> f;          ///< spatial force workspace (RNEA)
  std::vector<Inertia<S>> Ic;       ///< composite inertia of body i's subtree, ground axes about Go (CRBA)
  std::vector<Matrix6<S>> IA;       ///< articulated inertias (ABA)
  std::vector<Force<S>> pA;         ///< articulated bias forces (ABA)
  std::vector<Matrix6<S>> U;        ///< IA·S (ABA)
  std::vector<Matrix6<S>> D_inv;    ///< (Sᵀ IA S)⁻¹ (ABA)
  std::vector<Vector6<S>> u_A;      ///< τ − Sᵀ pA (ABA)
  std::vector<S> subtree_mass;                   ///< mass of the subtree rooted at body i (kg)
  std::vector<Vector3<S>> subtree_first_moment_G;  ///< Σ m p_cm over that subtree, ground (kg·m)

  MatrixX<S> M;     ///< joint-space mass matrix (CRBA)
  VectorX<S> tau;   ///< generalized forces (RNEA)
  VectorX<S> qdd;   ///< generalized accelerations (ABA)
  VectorX<S> G;     ///< generalized gravity force G(q)
  VectorX<S> V;     ///< generalized velocity force V(q, u) = −(Coriolis, centrifugal, gyroscopic)

  // The joint cache of forward kinematics (detail::update_joint). The joint functions (trigonometry,
  // splines) are the dearest part of every pass, and one frame of an analysis runs several passes at
  // the same q: forward_kinematics(q, u), then crba(q), gravity_force(q) and velocity_force(q, u), each
  // of which starts with its own pass. A joint whose coordinates equal (bitwise) those of its last
  // evaluation keeps X_PB and S_J, and its bias c_J is 0 for zero speeds or the stored one for the
  // same speeds. Only update_joint writes X_PB, S_J, c_J and these members.
  std::uint64_t joint_cache_model = 0;       ///< Model::identity of the model the cache was filled for
  VectorX<S> joint_q;                        ///< coordinates of each joint's last evaluation
  VectorX<S> joint_u;                        ///< speeds of each joint's last evaluation
  std::vector<Motion<S>> joint_c;            ///< the bias c_J of that evaluation
  std::vector<unsigned char> joint_cached;   ///< whether joint i has been evaluated

  /// Forgets the joint cache (the next pass evaluates every joint).
  void clear_joint_cache() { std::fill(joint_cached.begin(), joint_cached.end(), 0); }

 private:
  static std::size_t nb(const Model<S>& model) { return static_cast<std::size_t>(model.num_bodies()); }
};

}  // namespace stance
