#pragma once
/// Articulated-body algorithm for forward dynamics (RBDA Table 7.1), joints of any dof.

#include "stance/algorithm/kinematics.hpp"

namespace stance {
namespace detail {

/// Calls f(std::integral_constant<int, N>{}, n) for a joint of n dof, with N = n for the sizes of
/// OpenSim's joints (1: pins and one-coordinate custom joints, 3: balls, 6: free) when S is a built-in
/// type, so that the per-joint steps below run on fixed-size blocks: Eigen unrolls them, where its
/// dynamic-size 6 × n kernels cost more in dispatch than the few flops they do. Other sizes, and
/// autodiff scalars (which gain little from unrolling), take N = Eigen::Dynamic: each fixed size
/// costs compile time in every file that runs the ABA. Welds (n = 0) have no joint step.
template <class S, class F> void with_joint_size(int n, F&& f) {
  if (n == 0) return;
  if constexpr (std::is_arithmetic_v<S>) {
    switch (n) {
      case 1: return f(std::integral_constant<int, 1>{}, n);
      case 3: return f(std::integral_constant<int, 3>{}, n);
      case 6: return f(std::integral_constant<int, 6>{}, n);
      default: return f(std::integral_constant<int, Eigen::Dynamic>{}, n);
    }
  } else {
    f(std::integral_constant<int, Eigen::Dynamic>{}, n);
  }
}

/// The storage bound of a joint-sized dimension N (N ≤ 6 or Dynamic): blocks of it never allocate.
template <int N> constexpr int kMaxJointSize = N == Eigen::Dynamic ? 6 : N;

/// An N × N joint-sized matrix.
template <class S, int N> using JointMatrix = Eigen::Matrix<S, N, N, 0, kMaxJointSize<N>, kMaxJointSize<N>>;

/// D⁻¹ of the small symmetric positive-definite D = Sᵀ Iᴬ S (n ≤ 6) by Cholesky: D = L Lᵀ, W = L⁻¹,
/// D⁻¹ = Wᵀ W. Plain loops: unrolled for a fixed n, and much cheaper to compile than Eigen's
/// `inverse()` (an LU, instantiated per size, for dynamic sizes and n ≥ 5).
template <class S, int N, class Out> void spd_inverse(const JointMatrix<S, N>& D, int n, Out&& D_inv) {
  using std::sqrt;
  JointMatrix<S, N> L(n, n), W(n, n);
  for (int j = 0; j < n; ++j) {
    S pivot = D(j, j);
    for (int k = 0; k < j; ++k) pivot -= L(j, k) * L(j, k);
    L(j, j) = sqrt(pivot);
    for (int i = j + 1; i < n; ++i) {
      S sum = D(i, j);
      for (int k = 0; k < j; ++k) sum -= L(i, k) * L(j, k);
      L(i, j) = sum / L(j, j);
    }
  }
  for (int j = 0; j < n; ++j) {
    W(j, j) = S(1) / L(j, j);
    for (int i = j + 1; i < n; ++i) {
      S sum(0);
      for (int k = j; k < i; ++k) sum -= L(i, k) * W(k, j);
      W(i, j) = sum / L(i, i);
    }
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) {
      S sum(0);
      for (int k = i; k < n; ++k) sum += W(k, i) * W(k, j);
      D_inv(i, j) = D_inv(j, i) = sum;
    }
}

/// ABA pass 2 at joint i of n = N dof (RBDA Table 7.1): U = Iᴬ S, D = Sᵀ U, u = τ − Sᵀ pᴬ, and the
/// articulated inertia and bias that body i passes to its parent, Iᵃ = Iᴬ − U D⁻¹ Uᵀ and
/// pᵃ = pᴬ + Iᵃ c + U D⁻¹ u.
template <int N, class S, class T>
void aba_articulate(Data<S>& data, int i, int n, const Eigen::MatrixBase<T>& tau_joint, Matrix6<S>& Ia, Force<S>& pa) {
  const auto S_i = data.S_J[i].template leftCols<N>(n);
  auto U = data.U[i].template leftCols<N>(n);
  auto D_inv = data.D_inv[i].template topLeftCorner<N, N>(n, n);
  auto u_A = data.u_A[i].template head<N>(n);
  U.noalias() = data.IA[i] * S_i;
  const JointMatrix<S, N> D = S_i.transpose() * U;
  if (N == 1 || n == 1) {  // n == 1 with N == Dynamic: a 1-dof joint of an autodiff scalar
    D_inv(0, 0) = S(1) / D(0, 0);
  } else {
    spd_inverse<S, N>(D, n, D_inv);
  }
  u_A = tau_joint;
  u_A.noalias() -= S_i.transpose() * data.pA[i];  // no temporary for a joint of dynamic size
  const Eigen::Matrix<S, 6, N, 0, 6, kMaxJointSize<N>> U_D_inv = U * D_inv;
  Ia.noalias() -= U_D_inv * U.transpose();
  pa += Ia * data.a[i] + U_D_inv * u_A;
}

/// ABA pass 3 at joint i of n = N dof: q̈_i = D⁻¹ (u − Uᵀ a') and a_i = a' + S q̈_i, with a' the
/// parent's acceleration carried into body i plus c_i.
template <int N, class S> void aba_accelerate(Data<S>& data, int i, int n, int q_index, Motion<S>& a) {
  const Eigen::Matrix<S, N, 1, 0, kMaxJointSize<N>, 1> qdd_i =
      data.D_inv[i].template topLeftCorner<N, N>(n, n) *
      (data.u_A[i].template head<N>(n) - data.U[i].template leftCols<N>(n).transpose() * a);
  data.qdd.template segment<N>(q_index, n) = qdd_i;
  a += data.S_J[i].template leftCols<N>(n) * qdd_i;
}

}  // namespace detail

/// Forward dynamics: q̈ solving M(q) q̈ = τ + G(q) + V(q, u), written to data.qdd.
/// @throws std::invalid_argument if q, u or τ has the wrong size or a non-finite entry.
template <class S, class Q, class U, class T>
const VectorX<S>& aba(const Model<S>& model, Data<S>& data, const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<U>& u,
                      const Eigen::MatrixBase<T>& tau) {
  model.check_coordinates(tau, "aba", "tau");
  forward_kinematics(model, data, q, u);
  const int nb = model.num_bodies();
  // Pass 1: velocity-product accelerations c_i = c_J + v_i ×ₘ v_J (kept in data.a) and bias forces.
  for (int i = 1; i < nb; ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const Motion<S> v_J = detail::subspace_times(data.S_J[i], joint.dof(), u.segment(joint.q_index(), joint.dof()));
    data.a[i] = data.c_J[i] + cross_motion(data.v[i], v_J);
    const Inertia<S>& I = model.body(i).inertia;
    data.IA[i] = I.matrix();
    data.pA[i] = cross_force(data.v[i], I * data.v[i]);
  }
  // Pass 2: articulated inertias, leaf to root.
  for (int i = nb - 1; i > 0; --i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const int parent = model.body(i).parent;
    Matrix6<S> Ia = data.IA[i];
    Force<S> pa = data.pA[i];
    if (joint.dof() == 0) pa += Ia * data.a[i];
    detail::with_joint_size<S>(joint.dof(), [&](auto size, int n) {
      constexpr int N = decltype(size)::value;
      detail::aba_articulate<N>(data, i, n, tau.template segment<N>(joint.q_index(), n), Ia, pa);
    });
    if (parent > 0) {
      data.IA[parent] += data.X_PB[i].inertia_to_parent(Ia);
      data.pA[parent] += data.X_PB[i].act_force(pa);
    }
  }
  // Pass 3: accelerations, root to leaf; the ground accelerates at −g (RBDA §5.3).
  data.a[0].setZero();
  data.a[0].template tail<3>() = -model.gravity();
  for (int i = 1; i < nb; ++i) {
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
    const std::size_t parent = static_cast<std::size_t>(model.body(i).parent);
    Motion<S> a = data.X_PB[i].inverse_act_motion(data.a[parent]) + data.a[i];
    detail::with_joint_size<S>(joint.dof(), [&](auto size, int n) {
      detail::aba_accelerate<decltype(size)::value>(data, i, n, joint.q_index(), a);
    });
    data.a[i] = a;
  }
  return data.qdd;
}

}  // namespace stance
