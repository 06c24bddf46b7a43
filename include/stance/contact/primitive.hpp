#pragma once
/// What a constraint primitive is (docs/design.md#primitives): a type with
///  - `kRows`, `kName`, `kReactions` (the reaction components its rows carry), `kActivation`;
///  - `velocity(k, R_GB_frozen)`: the constrained velocities g(q, u) (kRows values) that the rows hold
///    at zero, with the foot axes of the frame given as R_GB_frozen — the constraint's definition;
///  - `rows(k, options, C, b)`: its acceleration rows C q̈ = b with C = ∂g/∂u and b = −ġ at q̈ = 0;
///  - `wrench_directions(k)`: 6 × kRows, the wrench [moment; force] at P (ground axes) that a unit
///    multiplier of each row applies to the foot, so that C = Wᵀ [J_ω; J_P] and the reaction at P is
///    W λ (docs/design.md#acceleration-rows).
/// `verify_contact_rows` checks the second against autodiff of the first. Most primitives are one row
/// along one axis; `AxisRow` implements those, and a new primitive is a few lines deriving from it.

#include "stance/contact/contact_kinematics.hpp"

#include <string_view>

namespace stance::contact {

/// Reaction components a row set can carry, as bits: force and moment about P along ground axes
/// (bits 0–5) or along the foot's frozen axes (bits 6–11).
enum Reaction : unsigned {
  kFx = 1u << 0, kFy = 1u << 1, kFz = 1u << 2, kMx = 1u << 3, kMy = 1u << 4, kMz = 1u << 5,
  kFootFx = 1u << 6, kFootFy = 1u << 7, kFootFz = 1u << 8, kFootMx = 1u << 9, kFootMy = 1u << 10, kFootMz = 1u << 11,
};

/// When a row is enforced (Hamner et al. 2013 Eqs. (3)–(6), docs/design.md#activation).
enum class Activation {
  Contact,        ///< while the measured vertical force exceeds the threshold
  NormalForce,    ///< NonPenetrate: the same test; the root of the rolling hierarchy
  FrictionCone,   ///< NoSlip: normal on and μ F̂_Y > |simulated tangential force|
  TwistFriction,  ///< NoTwist: no-slip on and r μ F̂_Y > |simulated vertical moment|
};

/// Options the rows of every primitive may read.
struct RowOptions {
  /// NoTwistY: add −ω_X ω_Z to the bias (OpenSim's ConstantAngle, docs/opensim-compatibility.md) when true; the
  /// plain nonholonomic row α_Y = 0 when false.
  bool opensim_twist_bias = true;
  /// Every angular AxisRow (HoldRot*, FootRot*): when true, the holonomic orientation equation of
  /// Simbody's Weld (OpenSim's WeldConstraint) for the row's axis, whose bias adds −(ω·a)(ω·b); when
  /// false (the papers), the frozen-axis row n · α = 0. Both have the same C and wrench direction; only
  /// the bias differs, and it is zero while the foot does not rotate (docs/contact-models.md#weld-frozen-axes-paper-vs-simbodys-weld-opensim).
  bool simbody_orientation_rows = false;
};

/// Base of every primitive; `operator+` composes types derived from it.
struct Primitive {};

template <class T> inline constexpr bool is_primitive_v = std::is_base_of_v<Primitive, T>;

/// The axes a row's direction is taken from.
enum class RowAxes {
  Ground,  ///< a ground axis
  Foot,    ///< an axis of the foot, frozen for the frame
};

/// What a row holds along its direction.
enum class RowKind {
  Linear,   ///< the velocity of the contact point P
  Angular,  ///< the foot's angular velocity
};

/// One row along unit axis `kAxis` (0 = X, 1 = Y, 2 = Z) of ground or of the frozen foot axes:
/// linear `nᵀ J_P q̈ = −nᵀ J̇u_P`, or angular `nᵀ J_ω q̈ = −nᵀ J̇u_ω` (docs/design.md#acceleration-rows).
///
/// With `RowOptions::simbody_orientation_rows` an angular row is instead one of the three orientation
/// equations of Simbody's Weld between a frame F fixed in ground and a frame of the foot that coincide
/// at this instant, F's axes being the row's axes (ground's, or the frozen foot axes): the foot-fixed
/// axis b that lies along F's axis k+1 stays perpendicular to F's axis a = k+2 (indices mod 3; the pairs
/// (y, x) about z, (z, y) about x, (x, z) about y). Its velocity is ω · (b × a), with b × a = n at this
/// instant, so C is unchanged; differentiating again (a fixed in ground, b turning with the foot) gives
/// n · α = −(ω · a)(ω · b), i.e. the bias −n · J̇u_ω − (ω · a)(ω · b) (docs/contact-models.md#weld-frozen-axes-paper-vs-simbodys-weld-opensim).
template <RowAxes kAxes, RowKind kKind, int kAxis> struct AxisRow : Primitive {
  static_assert(kAxis >= 0 && kAxis < 3, "axis must be 0, 1 or 2");
  static constexpr bool kFootAxes = kAxes == RowAxes::Foot;
  static constexpr bool kAngular = kKind == RowKind::Angular;
  static constexpr int kRows = 1;
  static constexpr unsigned kReactions = 1u << (kAxis + (kAngular ? 3 : 0) + (kFootAxes ? 6 : 0));

  /// Axis `axis` of the row's axes (F) in ground: a ground axis, or a foot axis frozen at R_GB_frozen.
  template <class S> static Vector3<S> frame_axis_G(const Matrix3<S>& R_GB_frozen, int axis) {
    if constexpr (kFootAxes) {
      return R_GB_frozen.col(axis);
    } else {
      return Vector3<S>::Unit(axis);
    }
  }

  /// The row's direction in ground: a ground axis, or a foot axis frozen at R_GB_frozen.
  template <class S> static Vector3<S> direction_G(const Matrix3<S>& R_GB_frozen) { return frame_axis_G(R_GB_frozen, kAxis); }

  /// n · ω (angular) or n · v_P (linear); with `simbody_orientation_rows`, an angular row's
  /// ω · (b × a), b the foot-fixed axis that lies along F's axis k+1 in the frozen frame, a F's axis k+2.
  template <class S> static Eigen::Matrix<S, 1, 1> velocity(const ContactKinematics<S>& k, const Matrix3<S>& R_GB_frozen,
                                                            const RowOptions& options = RowOptions()) {
    if constexpr (kAngular) {
      if (options.simbody_orientation_rows) {
        const Vector3<S> a = frame_axis_G(R_GB_frozen, (kAxis + 2) % 3);
        const Vector3<S> b = k.R_GB * (R_GB_frozen.transpose() * frame_axis_G(R_GB_frozen, (kAxis + 1) % 3));
        return Eigen::Matrix<S, 1, 1>(cross(b, a).dot(k.w_GB_G));
      }
    }
    const Vector3<S> n = direction_G(R_GB_frozen);
    return Eigen::Matrix<S, 1, 1>(n.dot(kAngular ? k.w_GB_G : k.v_GP_G));
  }

  template <class S> static Eigen::Matrix<S, 6, 1> wrench_directions(const ContactKinematics<S>& k) {
    Eigen::Matrix<S, 6, 1> w = Eigen::Matrix<S, 6, 1>::Zero();
    w.template segment<3>(kAngular ? 0 : 3) = direction_G(k.R_GB);
    return w;
  }

  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& options, const Eigen::MatrixBase<DC>& C_out,
                   const Eigen::MatrixBase<DB>& b_out) {
    DC& C = const_cast<DC&>(C_out.derived());
    DB& b = const_cast<DB&>(b_out.derived());
    const Vector3<S> n = direction_G(k.R_GB);
    constexpr int first = kAngular ? 0 : 3;
    C.row(0).noalias() = n.transpose() * k.J.template middleRows<3>(first);  // no row temporary on the heap
    b(0) = -n.dot(k.Jdotu.template segment<3>(first));
    if constexpr (kAngular) {
      if (options.simbody_orientation_rows)  // a and b coincide with F's axes k+2 and k+1 at this instant
        b(0) -= k.w_GB_G.dot(frame_axis_G(k.R_GB, (kAxis + 2) % 3)) * k.w_GB_G.dot(frame_axis_G(k.R_GB, (kAxis + 1) % 3));
    }
  }
};

}  // namespace stance::contact
