#pragma once
/// The shipped primitives (docs/design.md#primitives). Ground-axis rows of Hamner et al. 2013 (rolling,
/// point, weld) and foot-axis rows of Dorn et al. 2012 (ball, universal, hinge, weld in foot axes).

#include "stance/contact/primitive.hpp"

#include <tuple>

namespace stance::contact {

// Rolling on the ground (Hamner et al. 2013 Eqs. (1)–(2), (3)–(6)).
/// a_P · Y = 0 while the measured vertical force exceeds the threshold.
struct NonPenetrate : AxisRow<RowAxes::Ground, RowKind::Linear, 1> {
  static constexpr std::string_view kName = "NonPenetrate";
  static constexpr Activation kActivation = Activation::NormalForce;
};
/// a_P · X = 0 inside the friction cone.
struct NoSlipX : AxisRow<RowAxes::Ground, RowKind::Linear, 0> {
  static constexpr std::string_view kName = "NoSlipX";
  static constexpr Activation kActivation = Activation::FrictionCone;
};
/// a_P · Z = 0 inside the friction cone.
struct NoSlipZ : AxisRow<RowAxes::Ground, RowKind::Linear, 2> {
  static constexpr std::string_view kName = "NoSlipZ";
  static constexpr Activation kActivation = Activation::FrictionCone;
};
/// No rotation of the foot about the vertical while the twist friction holds. With
/// `RowOptions::opensim_twist_bias` (default) the row is OpenSim's ConstantAngle between ground X and
/// the foot axis lying along ground Z at this instant, whose bias adds −ω_X ω_Z (its direction turns
/// with the foot); otherwise the plain nonholonomic α_Y = 0. It has its own option, not
/// `simbody_orientation_rows`, because the two policies' rolling rows differ here whatever the
/// Weld does (Hamner et al. 2013 state α_Y = 0; OpenSim's RollingOnSurfaceConstraint is this
/// ConstantAngle). Its pair (ground X, foot axis along Z) is the one Simbody's Weld uses about Y in
/// ground axes, so with both options HoldRotY's row is this row, bias and sign included.
struct NoTwistY : Primitive {
  static constexpr std::string_view kName = "NoTwistY";
  static constexpr int kRows = 1;
  static constexpr unsigned kReactions = kMy;
  static constexpr Activation kActivation = Activation::TwistFriction;

  /// OpenSim: ω · (b × X) with b the foot-fixed axis that lies along ground Z in the frozen frame;
  /// plain: ω · Y. Both equal ω_Y at the frame's instant; only their rates differ.
  template <class S> static Eigen::Matrix<S, 1, 1> velocity(const ContactKinematics<S>& k, const Matrix3<S>& R_GB_frozen,
                                                            const RowOptions& options = RowOptions()) {
    if (!options.opensim_twist_bias) return Eigen::Matrix<S, 1, 1>(k.w_GB_G(1));
    const Vector3<S> b = k.R_GB * (R_GB_frozen.transpose() * Vector3<S>::UnitZ());
    return Eigen::Matrix<S, 1, 1>(cross(b, Vector3<S>::UnitX()).dot(k.w_GB_G));
  }

  /// A moment about ground Y: at this instant the ConstantAngle row's direction b × X is Y as well.
  template <class S> static Eigen::Matrix<S, 6, 1> wrench_directions(const ContactKinematics<S>& k) {
    return AxisRow<RowAxes::Ground, RowKind::Angular, 1>::wrench_directions(k);
  }

  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& options, const Eigen::MatrixBase<DC>& C_out,
                   const Eigen::MatrixBase<DB>& b_out) {
    RowOptions frozen_axis = options;  // the bias is this row's own, below, under every policy
    frozen_axis.simbody_orientation_rows = false;
    AxisRow<RowAxes::Ground, RowKind::Angular, 1>::rows(k, frozen_axis, C_out, b_out);
    if (options.opensim_twist_bias) {
      DB& b = const_cast<DB&>(b_out.derived());
      b(0) -= k.w_GB_G(0) * k.w_GB_G(2);
    }
  }
};

// Point and weld in ground axes (Hamner et al. 2013).
struct HoldX : AxisRow<RowAxes::Ground, RowKind::Linear, 0> {
  static constexpr std::string_view kName = "HoldX";
  static constexpr Activation kActivation = Activation::Contact;
};
struct HoldY : AxisRow<RowAxes::Ground, RowKind::Linear, 1> {
  static constexpr std::string_view kName = "HoldY";
  static constexpr Activation kActivation = Activation::Contact;
};
struct HoldZ : AxisRow<RowAxes::Ground, RowKind::Linear, 2> {
  static constexpr std::string_view kName = "HoldZ";
  static constexpr Activation kActivation = Activation::Contact;
};
struct HoldRotX : AxisRow<RowAxes::Ground, RowKind::Angular, 0> {
  static constexpr std::string_view kName = "HoldRotX";
  static constexpr Activation kActivation = Activation::Contact;
};
struct HoldRotY : AxisRow<RowAxes::Ground, RowKind::Angular, 1> {
  static constexpr std::string_view kName = "HoldRotY";
  static constexpr Activation kActivation = Activation::Contact;
};
struct HoldRotZ : AxisRow<RowAxes::Ground, RowKind::Angular, 2> {
  static constexpr std::string_view kName = "HoldRotZ";
  static constexpr Activation kActivation = Activation::Contact;
};

// Foot-axis rows (Dorn et al. 2012): directions are the foot's axes at this instant, frozen for the frame.
struct FootLinX : AxisRow<RowAxes::Foot, RowKind::Linear, 0> {
  static constexpr std::string_view kName = "FootLinX";
  static constexpr Activation kActivation = Activation::Contact;
};
struct FootLinY : AxisRow<RowAxes::Foot, RowKind::Linear, 1> {
  static constexpr std::string_view kName = "FootLinY";
  static constexpr Activation kActivation = Activation::Contact;
};
struct FootLinZ : AxisRow<RowAxes::Foot, RowKind::Linear, 2> {
  static constexpr std::string_view kName = "FootLinZ";
  static constexpr Activation kActivation = Activation::Contact;
};
struct FootRotX : AxisRow<RowAxes::Foot, RowKind::Angular, 0> {
  static constexpr std::string_view kName = "FootRotX";
  static constexpr Activation kActivation = Activation::Contact;
};
struct FootRotY : AxisRow<RowAxes::Foot, RowKind::Angular, 1> {
  static constexpr std::string_view kName = "FootRotY";
  static constexpr Activation kActivation = Activation::Contact;
};
struct FootRotZ : AxisRow<RowAxes::Foot, RowKind::Angular, 2> {
  static constexpr std::string_view kName = "FootRotZ";
  static constexpr Activation kActivation = Activation::Contact;
};

/// Every shipped primitive, for generic tests.
using AllPrimitives = std::tuple<NonPenetrate, NoSlipX, NoSlipZ, NoTwistY, HoldX, HoldY, HoldZ, HoldRotX, HoldRotY,
                                 HoldRotZ, FootLinX, FootLinY, FootLinZ, FootRotX, FootRotY, FootRotZ>;

}  // namespace stance::contact
