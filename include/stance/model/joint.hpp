#pragma once
/// Joints. Every joint kind is an OpenSim SpatialTransform (docs/design.md#model-and-joints): three
/// rotations applied in sequence, each about an axis of the frame already rotated by the previous ones,
/// then three translations along the parent-side (F) axes; each axis value is a function of at most one
/// of the joint's coordinates. Weld, Pin, Slider, Ball, Universal, Planar and Free are the special cases
/// that OpenSim and Simbody define; Custom takes any transform. u = q̇ for every kind.

#include "stance/model/coordinate_function.hpp"
#include "stance/spatial/inertia.hpp"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace stance {

enum class JointKind { Weld, Pin, Slider, Ball, Universal, Planar, Free, Custom };

inline const char* to_string(JointKind kind) {
  switch (kind) {
    case JointKind::Weld: return "Weld";
    case JointKind::Pin: return "Pin";
    case JointKind::Slider: return "Slider";
    case JointKind::Ball: return "Ball";
    case JointKind::Universal: return "Universal";
    case JointKind::Planar: return "Planar";
    case JointKind::Free: return "Free";
    case JointKind::Custom: return "Custom";
  }
  return "?";
}

enum class CoordinateKind { Rotational, Translational };

/// A generalized coordinate. Units: rad for rotational, m for translational coordinates.
template <class S> struct Coordinate {
  std::string name;
  CoordinateKind kind = CoordinateKind::Rotational;
  S range_min = S(-std::numeric_limits<double>::infinity());
  S range_max = S(std::numeric_limits<double>::infinity());
  S default_value = S(0);
  bool locked = false;
  int joint = -1;  ///< index of the joint (= of its child body) that owns it; set by the builder
};

/// One axis of a SpatialTransform. `coordinate` is the index among the joint's own coordinates, or −1
/// when the function is evaluated at 0 (a constant rotation or offset).
template <class S> struct TransformAxis {
  Vector3<S> axis = Vector3<S>::UnitX();
  int coordinate = -1;
  CoordinateFunction<S> function = CoordinateFunction<S>::constant(S(0));
};

/// axes[0..2]: rotations (rad), axes[3..5]: translations (m).
template <class S> struct SpatialTransform {
  std::array<TransformAxis<S>, 6> axes;

  SpatialTransform() {
    for (int i = 0; i < 6; ++i) axes[i].axis = Vector3<S>::Unit(i % 3);
  }
};

template <class S> class Joint {
 public:
  /// Joints in OpenSim's conventions; `coordinates` name the joint's generalized coordinates in order.
  static Joint weld(std::string name) { return Joint(std::move(name), JointKind::Weld, SpatialTransform<S>(), {}); }
  /// Rotation about `axis` (unit vector in the joint frames; OpenSim's PinJoint uses Z).
  static Joint pin(std::string name, std::string coordinate, const Vector3<S>& axis = Vector3<S>::UnitZ()) {
    SpatialTransform<S> st;
    st.axes[0] = identity_axis(axis, 0);
    return Joint(std::move(name), JointKind::Pin, st, {std::move(coordinate)});
  }
  /// Translation along `axis` (OpenSim's SliderJoint uses X).
  static Joint slider(std::string name, std::string coordinate, const Vector3<S>& axis = Vector3<S>::UnitX()) {
    SpatialTransform<S> st;
    st.axes[3] = identity_axis(axis, 0);
    return Joint(std::move(name), JointKind::Slider, st, {std::move(coordinate)});
  }
  /// Three body-fixed rotations about X, then Y, then Z.
  static Joint ball(std::string name, std::array<std::string, 3> coordinates) {
    SpatialTransform<S> st;
    for (int i = 0; i < 3; ++i) st.axes[i] = identity_axis(Vector3<S>::Unit(i), i);
    return Joint(std::move(name), JointKind::Ball, st, {coordinates.begin(), coordinates.end()});
  }
  /// Body-fixed rotations about X, then Y.
  static Joint universal(std::string name, std::array<std::string, 2> coordinates) {
    SpatialTransform<S> st;
    for (int i = 0; i < 2; ++i) st.axes[i] = identity_axis(Vector3<S>::Unit(i), i);
    return Joint(std::move(name), JointKind::Universal, st, {coordinates.begin(), coordinates.end()});
  }
  /// Rotation about Z, then translations along the parent-side X and Y: coordinates (θ, x, y).
  static Joint planar(std::string name, std::array<std::string, 3> coordinates) {
    SpatialTransform<S> st;
    st.axes[0] = identity_axis(Vector3<S>::UnitZ(), 0);
    st.axes[3] = identity_axis(Vector3<S>::UnitX(), 1);
    st.axes[4] = identity_axis(Vector3<S>::UnitY(), 2);
    return Joint(std::move(name), JointKind::Planar, st, {coordinates.begin(), coordinates.end()});
  }
  /// Body-fixed X-Y-Z rotations, then translations along the parent-side X, Y, Z.
  static Joint free(std::string name, std::array<std::string, 6> coordinates) {
    SpatialTransform<S> st;
    for (int i = 0; i < 3; ++i) st.axes[i] = identity_axis(Vector3<S>::Unit(i), i);
    for (int i = 0; i < 3; ++i) st.axes[3 + i] = identity_axis(Vector3<S>::Unit(i), 3 + i);
    return Joint(std::move(name), JointKind::Free, st, {coordinates.begin(), coordinates.end()});
  }
  /// OpenSim's CustomJoint. Axis coordinate indices refer to `coordinates`.
  static Joint custom(std::string name, SpatialTransform<S> transform, std::vector<std::string> coordinates) {
    return Joint(std::move(name), JointKind::Custom, std::move(transform), std::move(coordinates));
  }

  const std::string& name() const { return name_; }
  JointKind kind() const { return kind_; }
  int dof() const { return static_cast<int>(coordinate_names_.size()); }
  const std::vector<std::string>& coordinate_names() const { return coordinate_names_; }
  const SpatialTransform<S>& transform() const { return transform_; }
  /// Index of the joint's first coordinate in q (its coordinates are contiguous); set by the builder.
  int q_index() const { return q_index_; }
  /// Pose of the parent-side joint frame F in the parent body frame P.
  const Transform<S>& X_PF() const { return X_PF_; }
  /// Pose of the child-side joint frame M in the child body frame B.
  const Transform<S>& X_BM() const { return X_BM_; }
  const Transform<S>& X_MB() const { return X_MB_; }
  /// True when the child-side frame is the body frame (common in OpenSim 2.x/3.x models), so that
  /// kinematics can skip a transform product.
  bool child_frame_is_body_frame() const { return child_frame_is_body_frame_; }
  /// True when F's axes are the parent body's (OpenSim models mostly give the parent frame a location
  /// only), so that X_PF X_FM is a translation of X_FM rather than a transform product.
  bool parent_frame_is_unrotated() const { return parent_frame_is_unrotated_; }

  /// Whether coordinate `k` of this joint drives a rotation axis.
  bool drives_rotation(int k) const {
    for (int i = 0; i < 3; ++i)
      if (transform_.axes[i].coordinate == k && !transform_.axes[i].function.is_constant()) return true;
    return false;
  }

  template <class S2> Joint<S2> cast() const {
    SpatialTransform<S2> st;
    for (int i = 0; i < 6; ++i) {
      for (int r = 0; r < 3; ++r) st.axes[i].axis(r) = scalar_cast<S2>(transform_.axes[i].axis(r));
      st.axes[i].coordinate = transform_.axes[i].coordinate;
      st.axes[i].function = transform_.axes[i].function.template cast<S2>();
    }
    Joint<S2> out(name_, kind_, st, coordinate_names_);
    out.q_index_ = q_index_;
    out.X_PF_ = X_PF_.template cast<S2>();
    out.X_BM_ = X_BM_.template cast<S2>();
    out.X_MB_ = X_MB_.template cast<S2>();
    out.child_frame_is_body_frame_ = child_frame_is_body_frame_;
    out.parent_frame_is_unrotated_ = parent_frame_is_unrotated_;
    return out;
  }

 private:
  template <class> friend class Joint;
  template <class> friend class ModelBuilder;

  Joint(std::string name, JointKind kind, SpatialTransform<S> transform, std::vector<std::string> coordinates)
      : name_(std::move(name)), kind_(kind), transform_(std::move(transform)), coordinate_names_(std::move(coordinates)) {
    require(coordinate_names_.size() <= 6, "joint '", name_, "': at most 6 coordinates, got ", coordinate_names_.size());
    for (int i = 0; i < 6; ++i) {
      TransformAxis<S>& ax = transform_.axes[i];
      require(ax.coordinate >= -1 && ax.coordinate < dof(), "joint '", name_, "': axis ", i, " refers to coordinate ",
              ax.coordinate, " but the joint has ", dof());
      const S norm = ax.axis.norm();
      require(is_finite(norm) && scalar_value(norm) > 1e-12, "joint '", name_, "': axis ", i, " is zero or not finite");
      ax.axis /= norm;
      if (ax.coordinate < 0) ax.coordinate = -1;
    }
    plan_axes();
  }

  static TransformAxis<S> identity_axis(const Vector3<S>& axis, int coordinate) {
    TransformAxis<S> ax;
    ax.axis = axis;
    ax.coordinate = coordinate;
    ax.function = CoordinateFunction<S>::identity();
    return ax;
  }

  std::string name_;
  JointKind kind_ = JointKind::Weld;
  SpatialTransform<S> transform_;
  std::vector<std::string> coordinate_names_;
  int q_index_ = 0;
  Transform<S> X_PF_, X_BM_, X_MB_;
  bool child_frame_is_body_frame_ = true;
  bool parent_frame_is_unrotated_ = true;

 public:
  /// How joint_motion treats each rotation axis; precomputed so that the per-frame kernel touches only
  /// the axes that move (OpenSim joints list all six axes, most of them constant zero).
  enum class RotationMode : unsigned char { Skip, Constant, Driven };
  RotationMode rotation_mode(int i) const { return rotation_mode_[static_cast<std::size_t>(i)]; }
  const Matrix3<S>& constant_rotation(int i) const { return constant_rotation_[static_cast<std::size_t>(i)]; }
  /// Sum of the constant translations (m, F axes).
  const Vector3<S>& constant_translation() const { return constant_translation_; }
  /// Indices (3..5) of the translation axes driven by a coordinate, `num_driven_translations()` of them.
  int driven_translation(int j) const { return driven_translations_[static_cast<std::size_t>(j)]; }
  int num_driven_translations() const { return num_driven_translations_; }
  /// True when Ṡu = 0 at every state, so that joint_motion skips the bias: at most one driven
  /// rotation and no driven translation, or translations only, every driven function linear. Then the
  /// angular bias has neither f'' terms nor the cross terms of a rotation carried by an earlier one,
  /// and the linear bias neither f'' terms nor ω × v. Most OpenSim joints (pins, 1-dof CustomJoints
  /// with f(q) = q) are of this kind.
  bool bias_is_zero() const { return bias_is_zero_; }
  /// The rotation axis (0..2) when the joint only turns about that one axis, by a linear function of
  /// a coordinate, with no constant rotation and no driven translation (pins; OpenSim's 1-dof
  /// CustomJoints such as the ankle, subtalar and elbow), else −1. Then X_FM = (R(a, f(q)), p) with
  /// a constant p, S = [a f'; 0] and Ṡu = 0, which joint_motion forms directly.
  int turning_axis() const { return turning_axis_; }
  /// For such a joint whose axis is ±x, ±y or ±z of F, that axis index (0..2), else −1; its rotation
  /// matrix is then an elementary rotation (set_elementary_rotation) with the sine's sign `turning_sign()`.
  int elementary_axis() const { return elementary_axis_; }
  /// ±1, the axis's component along that coordinate axis (valid when elementary_axis() ≥ 0).
  const S& turning_sign() const {
    return transform_.axes[static_cast<std::size_t>(turning_axis_)].axis(elementary_axis_);
  }
  /// The elementary axis when, besides, F is unrotated in the parent and M is the body frame, so that
  /// the body's rotation in its parent is the elementary rotation itself (a revolute humanoid's pins):
  /// forward kinematics then composes the pose with 12 products instead of 27. Else −1.
  int elementary_axis_in_parent() const {
    return parent_frame_is_unrotated_ && child_frame_is_body_frame_ ? elementary_axis_ : -1;
  }

 private:
  void plan_axes() {
    constant_translation_.setZero();
    num_driven_translations_ = 0;
    int driven_rotations = 0;
    bool driven_functions_are_linear = true;
    for (int i = 0; i < 6; ++i) {
      const TransformAxis<S>& ax = transform_.axes[static_cast<std::size_t>(i)];
      const S value = ax.function(S(0));
      if (ax.coordinate >= 0) driven_functions_are_linear = driven_functions_are_linear && ax.function.kind() == FunctionKind::Linear;
      if (i < 3) {
        RotationMode& mode = rotation_mode_[static_cast<std::size_t>(i)];
        if (ax.coordinate >= 0) ++driven_rotations;
        mode = ax.coordinate >= 0 ? RotationMode::Driven : scalar_value(value) != 0.0 ? RotationMode::Constant : RotationMode::Skip;
        if (mode == RotationMode::Constant) constant_rotation_[static_cast<std::size_t>(i)] = axis_angle_rotation<S>(ax.axis, value);
      } else if (ax.coordinate >= 0) {
        driven_translations_[static_cast<std::size_t>(num_driven_translations_++)] = i;
      } else {
        constant_translation_ += ax.axis * value;
      }
    }
    bias_is_zero_ = driven_functions_are_linear && (driven_rotations == 0 || (driven_rotations == 1 && num_driven_translations_ == 0));
    plan_turning_axis(driven_rotations, driven_functions_are_linear);
  }

  void plan_turning_axis(int driven_rotations, bool driven_functions_are_linear) {
    turning_axis_ = elementary_axis_ = -1;
    if (driven_rotations != 1 || num_driven_translations_ != 0 || !driven_functions_are_linear) return;
    for (int i = 0; i < 3; ++i) {
      const RotationMode mode = rotation_mode_[static_cast<std::size_t>(i)];
      if (mode == RotationMode::Constant) return;
      if (mode == RotationMode::Driven) turning_axis_ = i;
    }
    // The axis is unit (the constructor normalized it), so ±e_k has exact zeros and an exact ±1.
    const Vector3<S>& a = transform_.axes[static_cast<std::size_t>(turning_axis_)].axis;
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      if (!is_exactly(a(k1), 0.0) || !is_exactly(a(k2), 0.0)) continue;
      if (!is_exactly(a(k), 1.0) && !is_exactly(a(k), -1.0)) continue;
      elementary_axis_ = k;
    }
  }

  std::array<RotationMode, 3> rotation_mode_{};
  std::array<Matrix3<S>, 3> constant_rotation_{};
  Vector3<S> constant_translation_ = Vector3<S>::Zero();
  std::array<int, 3> driven_translations_{};
  int num_driven_translations_ = 0;
  bool bias_is_zero_ = false;
  int turning_axis_ = -1;
  int elementary_axis_ = -1;
};

namespace detail {

/// Rt ← Rt R(a, θ)ᵀ in place, given Rt_a = Rt a. Row r of the product is (R(a, θ) r)ᵀ, which by
/// Rodrigues' formula is c r + s (a × r) + (1 − c)(a · r) a, and a · r is entry r of Rt a: no rotation
/// matrix is formed and no temporary is copied.
template <class S> void turn_rows(Matrix3<S>& Rt, const Vector3<S>& a, const Vector3<S>& Rt_a, const S& angle) {
  using std::cos;
  using std::sin;
  const S c = cos(angle), s = sin(angle), t = S(1) - c;
  for (int r = 0; r < 3; ++r) {
    const S x = Rt(r, 0), y = Rt(r, 1), z = Rt(r, 2), w = t * Rt_a(r);
    Rt(r, 0) = c * x + s * (a(1) * z - a(2) * y) + w * a(0);
    Rt(r, 1) = c * y + s * (a(2) * x - a(0) * z) + w * a(1);
    Rt(r, 2) = c * z + s * (a(0) * y - a(1) * x) + w * a(2);
  }
}

}  // namespace detail

/// The joint's transform X_FM, its motion subspace S_M (6 × dof, in M's axes about Mo) and bias
/// c_M = Ṡ_M u (the apparent derivative in M, RBDA §4.4) at coordinates q and speeds u = q̇.
template <class S> struct JointMotion {
  Transform<S> X_FM;
  Matrix6<S> S_M;  ///< only the first dof columns are set
  Motion<S> c_M;
};

/// Evaluates the SpatialTransform X_FM = (R₀ R₁ R₂, p), where R_i turns by f_i(q) about axis a_i of the
/// frame already turned by R₀⋯R_{i−1}, and p = Σ t_j f_j(q) along the F-side axes t_j.
///
/// Everything is formed in M's axes, where the kernel needs the fewest products. Axis i, seen from M,
/// is s_i = (R_{i+1} ⋯ R₂)ᵀ a_i (R_i leaves its own axis fixed), so that one backward sweep over the
/// axes gives every s_i and Rᵀ together, with no product at all for a single rotation. Then
///   ω_M = Σ s_i ḟ_i,   v_M = Rᵀ Σ t_j ḟ_j,   with ḟ = f'(q) u;
///   Ṡu: angular Σ s_i f_i'' u² + Σ_i ω_{<i} × s_i ḟ_i (ω_{<i} = Σ_{j<i} s_j ḟ_j: each axis is carried
///   by the rotations before it), linear Rᵀ Σ t_j f_j'' u² − ω_M × v_M (dv_M/dt = Rᵀ p̈ − ω_M × v_M).
/// The bias is skipped when u = 0, as in the position-only kinematics, and for joints whose bias is
/// identically zero (Joint::bias_is_zero); a joint that turns about one axis (Joint::turning_axis)
/// skips the sweep. Writes X_FM, the first dof columns of S_M and c_M (the body's own X_PB, S_J and c_J
/// when its frames allow: no copy through a temporary).
template <class S, class Q, class U>
void joint_motion(const Joint<S>& joint, const Eigen::MatrixBase<Q>& q_joint, const Eigen::MatrixBase<U>& u_joint,
                  Transform<S>& X_FM, Matrix6<S>& S_M, Motion<S>& c_M) {
  using Mode = typename Joint<S>::RotationMode;
  const auto& axes = joint.transform().axes;
  const int n = joint.dof();
  S_M.leftCols(n).setZero();

  if (joint.turning_axis() >= 0) {
    // One axis a, turned by f(q) = slope q + intercept: the general sweep below reduces to this
    // (s = a, Rᵀ = R(a, f)ᵀ, p = the constant translation, Ṡu = 0).
    const TransformAxis<S>& ax = axes[static_cast<std::size_t>(joint.turning_axis())];
    const FunctionValue<S> f = ax.function.evaluate(q_joint(ax.coordinate));
    S_M.template block<3, 1>(0, ax.coordinate) = ax.axis * f.first;
    using std::cos;
    using std::sin;
    const S cosine = cos(f.value), sine = sin(f.value);
    if (joint.elementary_axis() >= 0) {
      set_elementary_rotation(X_FM.R, joint.elementary_axis(), cosine, S(joint.turning_sign() * sine));
    } else {
      set_axis_angle_rotation<S>(X_FM.R, ax.axis, cosine, sine);
    }
    X_FM.p = joint.constant_translation();
    c_M.setZero();
    return;
  }

  std::array<FunctionValue<S>, 3> f;
  std::array<Vector3<S>, 3> s;
  Matrix3<S> Rt;  // (R_i ⋯ R₂)ᵀ during the sweep, Rᵀ after it
  bool rotated = false;
  for (int i = 2; i >= 0; --i) {
    const Mode mode = joint.rotation_mode(i);
    if (mode == Mode::Skip) continue;
    const TransformAxis<S>& ax = axes[static_cast<std::size_t>(i)];
    if (mode == Mode::Constant) {
      if (rotated) {
        const Matrix3<S> turned = Rt * joint.constant_rotation(i).transpose();
        Rt = turned;
      } else {
        Rt = joint.constant_rotation(i).transpose();
      }
    } else {
      const std::size_t a = static_cast<std::size_t>(i);
      f[a] = ax.function.evaluate(q_joint(ax.coordinate));
      s[a] = rotated ? Vector3<S>(Rt * ax.axis) : ax.axis;
      S_M.template block<3, 1>(0, ax.coordinate) += s[a] * f[a].first;
      if (rotated) {
        detail::turn_rows(Rt, ax.axis, s[a], f[a].value);
      } else {
        Rt = axis_angle_rotation<S>(ax.axis, f[a].value).transpose();
      }
    }
    rotated = true;
  }

  Vector3<S> p_F = joint.constant_translation(), p_dd_bias_F = Vector3<S>::Zero();
  for (int j = 0; j < joint.num_driven_translations(); ++j) {
    const TransformAxis<S>& ax = axes[static_cast<std::size_t>(joint.driven_translation(j))];
    const int k = ax.coordinate;
    const FunctionValue<S> ft = ax.function.evaluate(q_joint(k));
    p_F += ax.axis * ft.value;
    S_M.template block<3, 1>(3, k) += (rotated ? Vector3<S>(Rt * ax.axis) : ax.axis) * ft.first;
    p_dd_bias_F += ax.axis * (ft.second * u_joint(k) * u_joint(k));
  }
  if (rotated) {
    X_FM.R = Rt.transpose();
  } else {
    X_FM.R.setIdentity();
  }
  X_FM.p = p_F;

  bool moving = false;
  for (int k = 0; k < n; ++k) moving = moving || u_joint(k) != S(0);
  if (!moving || joint.bias_is_zero()) {
    c_M.setZero();
    return;
  }
  Vector3<S> w_M = Vector3<S>::Zero(), alpha_bias_M = Vector3<S>::Zero();
  for (int i = 0; i < 3; ++i) {
    if (joint.rotation_mode(i) != Mode::Driven) continue;
    const std::size_t a = static_cast<std::size_t>(i);
    const S u_k = u_joint(axes[a].coordinate);
    const S rate = f[a].first * u_k;
    alpha_bias_M += s[a] * (f[a].second * u_k * u_k) + cross(w_M, s[a]) * rate;
    w_M += s[a] * rate;
  }
  Vector3<S> v_M = Vector3<S>::Zero();
  for (int k = 0; k < n; ++k) v_M += S_M.template block<3, 1>(3, k) * S(u_joint(k));
  c_M.template head<3>() = alpha_bias_M;
  c_M.template tail<3>() = (rotated ? Vector3<S>(Rt * p_dd_bias_F) : p_dd_bias_F) - cross(w_M, v_M);
}

/// The same into a JointMotion.
template <class S, class Q, class U>
void joint_motion(const Joint<S>& joint, const Eigen::MatrixBase<Q>& q_joint, const Eigen::MatrixBase<U>& u_joint,
                  JointMotion<S>& out) {
  joint_motion(joint, q_joint, u_joint, out.X_FM, out.S_M, out.c_M);
}

}  // namespace stance
