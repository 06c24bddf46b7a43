#pragma once
// The stance tree rebuilt in Simbody 3.7 (native or FunctionBased mobilizers), shared by the Simbody
// cross-checks and the Simbody baseline of the benchmarks (benchmarks/bench_simbody.cpp), so it does not
// depend on Catch. Include only from translation units compiled without NDEBUG (see tests/CMakeLists.txt).

#include "support/random_model.hpp"

#include <Simbody.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::testing {

using stance::CoordinateFunction;
using stance::Joint;
using stance::JointKind;
using stance::Model;

inline SimTK::Vec3 to_simtk(const Eigen::Vector3d& v) { return SimTK::Vec3(v(0), v(1), v(2)); }

inline SimTK::Mat33 to_simtk(const Eigen::Matrix3d& m) {
  return SimTK::Mat33(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
}

/// stance rotations are orthonormal to rounding, so Simbody may trust them (no re-orthogonalization).
inline SimTK::Rotation to_simtk_rotation(const Eigen::Matrix3d& R) { return SimTK::Rotation(to_simtk(R), true); }

inline SimTK::Transform to_simtk(const stance::Transform<double>& X) {
  return SimTK::Transform(to_simtk_rotation(X.R), to_simtk(X.p));
}

inline Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

inline Eigen::Matrix3d to_eigen(const SimTK::Rotation& R) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = R.asMat33()(i, j);
  return m;
}

/// A broken assumption of the conversion: thrown, so that a test reports it as a failure.
inline void simbody_require(bool ok, const char* what) {
  if (!ok) throw std::logic_error(std::string("SimbodyTree: ") + what);
}

/// A rotation whose column `column` is the unit vector `a` (the other two complete a right-handed
/// orthonormal basis), so that Simbody's fixed mobilizer axis (z for Pin, x for Slider) of frames
/// rotated by it points along stance's axis.
inline Eigen::Matrix3d rotation_taking_axis_to(int column, const Eigen::Vector3d& a) {
  const Eigen::Vector3d e = a.normalized();
  const Eigen::Vector3d helper = std::abs(e.x()) < 0.6 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b = e.cross(helper).normalized();
  const Eigen::Vector3d c = e.cross(b);
  Eigen::Matrix3d R;
  // Columns (column, column+1, column+2 mod 3) = (e, b, c) form a right-handed basis.
  R.col(column) = e;
  R.col((column + 1) % 3) = b;
  R.col((column + 2) % 3) = c;
  return R;
}

/// One axis function of a FunctionBased mobilizer: stance's CoordinateFunction of the joint
/// coordinate the axis follows or, for an axis without a coordinate, the constant f(0) that stance
/// uses. The constant still takes one (ignored) argument: Simbody 3.7's FunctionBased evaluates an
/// argument-free rotation for X_FM but takes its angle as 0 when it builds the velocity map H, so the
/// body velocities would not be the derivative of its own poses (stance's are: they match central
/// differences). A function of a coordinate with zero derivatives is handled correctly.
class AxisFunction final : public SimTK::Function {
 public:
  AxisFunction(CoordinateFunction<double> f, bool constant)
      : f_(constant ? CoordinateFunction<double>::constant(f.evaluate(0.0).value) : std::move(f)) {}

  SimTK::Real calcValue(const SimTK::Vector& x) const override { return f_.evaluate(x[0]).value; }
  SimTK::Real calcDerivative(const SimTK::Array_<int>& components, const SimTK::Vector& x) const override {
    const stance::FunctionValue<double> v = f_.evaluate(x[0]);
    switch (components.size()) {
      case 0: return v.value;
      case 1: return v.first;
      case 2: return v.second;
      default: throw std::logic_error("AxisFunction: derivative order above 2 requested");
    }
  }
  int getArgumentSize() const override { return 1; }
  int getMaxDerivativeOrder() const override { return 2; }
  SimTK::Function* clone() const override { return new AxisFunction(*this); }

 private:
  CoordinateFunction<double> f_;
};

/// A stance SpatialTransform laid out for Simbody's FunctionBased mobilizer, which computes X_FM and
/// H = ∂V_FM/∂u correctly for any layout but whose velocity-product term Ḣu (CacheInfo::buildHdot in
/// Simbody's MobilizedBodyImpl.h) takes the angular velocity before rotation axis 1 to be that of the
/// mobilizer's first coordinate alone, and before axis 2 that of all coordinates but the third. This
/// holds, exactly, when
///   (a) rotation axis 0 follows no coordinate but the first one,
///   (b) the first coordinate does not drive rotation axis 2, and
///   (c) with three or more coordinates, the third drives neither rotation axis 0 nor axis 1;
/// otherwise Simbody's Coriolis terms are wrong (by up to O(1) relative in V; stance's agree with
/// central differences). The layout is ours to choose, within the same kinematics:
///   * the mobilizer's coordinate order is any permutation of the joint's (mapped back in q and u);
///   * constant rotations before the first and after the last driven rotation fold into the inboard
///     frame F (re-expressing the translation axes, which are F axes) and the outboard frame M:
///     X_FM = (R_pre, 0) · (R_seq, R_preᵀ p) · (R_post, 0);
///   * the remaining rotation sequence may then start at any of the three rotation slots, the slots
///     left over being zero rotations.
/// `exact` says whether some layout meets (a)–(c); about one random Custom joint in ten has none (e.g.
/// one coordinate driving both the first and the last of three rotations).
struct FunctionBasedLayout {
  stance::Transform<double> X_FFs;  ///< folded leading rotations: pose of Simbody's F in stance's F
  stance::Transform<double> X_MMs;  ///< folded trailing rotations: pose of Simbody's M in stance's M
  std::array<stance::TransformAxis<double>, 6> axes;  ///< coordinate = index among the mobilizer's
  std::vector<int> local;  ///< mobilizer coordinate index of each of the joint's coordinates
  bool exact = false;
};

inline bool hdot_exact(const std::array<int, 3>& rotation_coordinate, int dof) {
  const std::array<int, 3>& r = rotation_coordinate;
  return (r[0] == -1 || r[0] == 0) && r[2] != 0 && (dof <= 2 || (r[0] != 2 && r[1] != 2));
}

inline FunctionBasedLayout function_based_layout(const Joint<double>& joint) {
  const auto& in = joint.transform().axes;
  const int dof = joint.dof();
  auto rotation = [&](int i) {
    return stance::axis_angle_rotation<double>(in[static_cast<std::size_t>(i)].axis,
                                               in[static_cast<std::size_t>(i)].function.evaluate(0.0).value);
  };
  Eigen::Matrix3d R_pre = Eigen::Matrix3d::Identity(), R_post = Eigen::Matrix3d::Identity();
  int lead = 0, trail = 2;
  for (; lead < 3 && in[static_cast<std::size_t>(lead)].coordinate < 0; ++lead) R_pre = R_pre * rotation(lead);
  for (; trail >= lead && in[static_cast<std::size_t>(trail)].coordinate < 0; --trail) R_post = rotation(trail) * R_post;
  const int length = trail - lead + 1;  // rotations kept in the mobilizer, lead..trail

  FunctionBasedLayout out;
  out.X_FFs = stance::Transform<double>::rotation(R_pre);
  out.X_MMs.R = R_post.transpose();
  std::vector<int> perm(static_cast<std::size_t>(dof));
  int offset = 0;
  bool found = false;
  for (int o = 0; o + length <= 3 && !found; ++o) {
    for (int k = 0; k < dof; ++k) perm[static_cast<std::size_t>(k)] = k;
    do {
      std::array<int, 3> r{-1, -1, -1};
      for (int t = 0; t < length; ++t) {
        const int c = in[static_cast<std::size_t>(lead + t)].coordinate;
        r[static_cast<std::size_t>(o + t)] = c < 0 ? -1 : perm[static_cast<std::size_t>(c)];
      }
      if (hdot_exact(r, dof)) {
        found = true;
        offset = o;
        break;
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
  }
  if (!found)
    for (int k = 0; k < dof; ++k) perm[static_cast<std::size_t>(k)] = k;
  out.exact = found;
  out.local = perm;

  auto local_axis = [&](const stance::TransformAxis<double>& ax) {
    stance::TransformAxis<double> copy = ax;
    if (ax.coordinate >= 0) copy.coordinate = perm[static_cast<std::size_t>(ax.coordinate)];
    return copy;
  };
  for (std::size_t i = 0; i < 3; ++i) {  // zero rotations, directions completed below
    out.axes[i].coordinate = -1;
    out.axes[i].function = CoordinateFunction<double>::constant(0.0);
  }
  for (int t = 0; t < length; ++t)
    out.axes[static_cast<std::size_t>(offset + t)] = local_axis(in[static_cast<std::size_t>(lead + t)]);
  for (std::size_t i = 3; i < 6; ++i) {
    out.axes[i] = local_axis(in[i]);
    out.axes[i].axis = R_pre.transpose() * in[i].axis;
  }
  // Simbody requires each triple of axes to be independent, but unused axes keep stance's defaults
  // (Planar's rotations are Z, Y, Z) or were just zeroed. An axis without a coordinate and with value 0
  // does nothing, so complete the used axes of its triple to an orthonormal basis.
  for (std::size_t first : {std::size_t(0), std::size_t(3)}) {
    std::vector<std::size_t> used, unused;
    for (std::size_t i = first; i < first + 3; ++i) {
      const stance::TransformAxis<double>& ax = out.axes[i];
      (ax.coordinate < 0 && ax.function.evaluate(0.0).value == 0.0 ? unused : used).push_back(i);
    }
    if (unused.empty()) continue;
    if (used.empty()) {
      for (std::size_t i = 0; i < 3; ++i) out.axes[first + i].axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(i));
    } else if (used.size() == 1) {
      const Eigen::Matrix3d R = rotation_taking_axis_to(0, out.axes[used[0]].axis);
      out.axes[unused[0]].axis = R.col(1);
      out.axes[unused[1]].axis = R.col(2);
    } else {
      out.axes[unused[0]].axis = out.axes[used[0]].axis.cross(out.axes[used[1]].axis).normalized();
    }
  }
  return out;
}

/// The stance tree rebuilt in Simbody, with the map between the two coordinate orders.
class SimbodyTree {
 public:
  /// `native`: Weld, Pin, Slider, Gimbal (Ball), Universal, Planar and Bushing (Free) mobilizers,
  /// FunctionBased for Custom. Otherwise FunctionBased for every joint with coordinates.
  /// `add_constraints`, when given, is called with the matter subsystem and the Simbody index of
  /// every stance body (ground first) after the bodies are added and before realizeTopology.
  using ConstraintAdder = std::function<void(SimTK::SimbodyMatterSubsystem&, const std::vector<SimTK::MobilizedBodyIndex>&)>;
  SimbodyTree(const Model<double>& model, bool native, const ConstraintAdder& add_constraints = ConstraintAdder())
      : matter_(system_), forces_(system_) {
    gravity_ = SimTK::Force::Gravity(forces_, matter_, to_simtk(model.gravity()));
    discrete_ = SimTK::Force::DiscreteForces(forces_, matter_);
    mobod_.push_back(SimTK::GroundIndex);
    local_.resize(static_cast<std::size_t>(model.num_bodies()));
    for (int i = 1; i < model.num_bodies(); ++i) mobod_.push_back(add_body(model, i, native));
    if (add_constraints) add_constraints(matter_, mobod_);
    system_.realizeTopology();
    state_ = system_.getDefaultState();
    system_.realizeModel(state_);
    simbody_require(state_.getNQ() == model.nq(), "state_.getNQ() == model.nq()");
    simbody_require(state_.getNU() == model.nv(), "state_.getNU() == model.nv()");
    q_of_.assign(static_cast<std::size_t>(model.nq()), -1);
    u_of_.assign(static_cast<std::size_t>(model.nv()), -1);
    for (int i = 1; i < model.num_bodies(); ++i) {
      const Joint<double>& joint = model.joints()[static_cast<std::size_t>(i)];
      const SimTK::MobilizedBody& mobod = matter_.getMobilizedBody(mobod_[static_cast<std::size_t>(i)]);
      simbody_require(mobod.getNumQ(state_) == joint.dof(), "mobod.getNumQ(state_) == joint.dof()");
      simbody_require(mobod.getNumU(state_) == joint.dof(), "mobod.getNumU(state_) == joint.dof()");
      for (int k = 0; k < joint.dof(); ++k) {
        const std::vector<int>& local = local_[static_cast<std::size_t>(i)];
        const int m = local.empty() ? k : local[static_cast<std::size_t>(k)];
        q_of_[static_cast<std::size_t>(joint.q_index() + k)] = int(mobod.getFirstQIndex(state_)) + m;
        u_of_[static_cast<std::size_t>(joint.q_index() + k)] = int(mobod.getFirstUIndex(state_)) + m;
      }
    }
  }
  SimbodyTree(const SimbodyTree&) = delete;
  SimbodyTree& operator=(const SimbodyTree&) = delete;

  /// Whether Simbody's velocity-product terms are exact for every mobilizer (see FunctionBasedLayout).
  bool exact_velocity_terms() const { return inexact_joints_ == 0; }

  /// Sets q and u (stance order), clears the applied mobility forces.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& u) {
    for (Eigen::Index c = 0; c < q.size(); ++c) state_.updQ()[q_of_[static_cast<std::size_t>(c)]] = q(c);
    for (Eigen::Index c = 0; c < u.size(); ++c) state_.updU()[u_of_[static_cast<std::size_t>(c)]] = u(c);
    discrete_.clearAllMobilityForces(state_);
  }

  /// Stance-ordered copies of Simbody mobility-space quantities.
  Eigen::VectorXd from_u_vector(const SimTK::Vector& v) const {
    Eigen::VectorXd out(static_cast<Eigen::Index>(u_of_.size()));
    for (std::size_t c = 0; c < u_of_.size(); ++c) out(static_cast<Eigen::Index>(c)) = v[u_of_[c]];
    return out;
  }
  SimTK::Vector to_u_vector(const Eigen::VectorXd& v) const {
    SimTK::Vector out(static_cast<int>(u_of_.size()), 0.0);
    for (std::size_t c = 0; c < u_of_.size(); ++c) out[u_of_[c]] = v(static_cast<Eigen::Index>(c));
    return out;
  }
  /// Columns are mobilities: reorders columns (and rows when `square`).
  Eigen::MatrixXd from_u_matrix(const SimTK::Matrix& m, bool square) const {
    const Eigen::Index n = static_cast<Eigen::Index>(u_of_.size());
    Eigen::MatrixXd out(square ? n : m.nrow(), n);
    for (Eigen::Index r = 0; r < out.rows(); ++r)
      for (Eigen::Index c = 0; c < n; ++c)
        out(r, c) = m(square ? u_of_[static_cast<std::size_t>(r)] : int(r), u_of_[static_cast<std::size_t>(c)]);
    return out;
  }

  /// M(q).
  Eigen::MatrixXd mass_matrix() {
    system_.realize(state_, SimTK::Stage::Position);
    SimTK::Matrix M;
    matter_.calcM(state_, M);
    return from_u_matrix(M, true);
  }

  /// G(q) = Jᵀ (gravity body forces), J the system Jacobian.
  Eigen::VectorXd gravity_force() {
    system_.realize(state_, SimTK::Stage::Position);
    SimTK::Vector G;
    matter_.multiplyBySystemJacobianTranspose(state_, gravity_.getBodyForces(state_), G);
    return from_u_vector(G);
  }

  /// V(q, u) = −(residual force at udot = 0 with no applied forces) = −(Coriolis, gyroscopic terms).
  Eigen::VectorXd velocity_force() {
    system_.realize(state_, SimTK::Stage::Velocity);
    SimTK::Vector residual;
    matter_.calcResidualForceIgnoringConstraints(state_, SimTK::Vector(), SimTK::Vector_<SimTK::SpatialVec>(),
                                                 SimTK::Vector(), residual);
    return -from_u_vector(residual);
  }

  /// udot with τ applied as mobility forces and gravity on.
  Eigen::VectorXd forward_dynamics(const Eigen::VectorXd& tau) {
    discrete_.setAllMobilityForces(state_, to_u_vector(tau));
    system_.realize(state_, SimTK::Stage::Acceleration);
    const Eigen::VectorXd udot = from_u_vector(state_.getUDot());
    discrete_.clearAllMobilityForces(state_);
    return udot;
  }

  /// udot with τ applied as mobility forces and gravity on, honouring any constraints; unlike
  /// forward_dynamics the forces stay applied (until set_state) and the state stays realized to
  /// Acceleration, so that constraint multipliers and forces can be read from state().
  Eigen::VectorXd constrained_dynamics(const Eigen::VectorXd& tau) {
    discrete_.setAllMobilityForces(state_, to_u_vector(tau));
    system_.realize(state_, SimTK::Stage::Acceleration);
    return from_u_vector(state_.getUDot());
  }

  /// The 3 × n station Jacobian in ground.
  Eigen::MatrixXd station_jacobian(int body, const Eigen::Vector3d& p_BoP_B) {
    system_.realize(state_, SimTK::Stage::Position);
    SimTK::Matrix JS;
    matter_.calcStationJacobian(state_, mobod_[static_cast<std::size_t>(body)], to_simtk(p_BoP_B), JS);
    return from_u_matrix(JS, false);
  }

  /// J̇u of the station, in ground.
  Eigen::Vector3d station_bias(int body, const Eigen::Vector3d& p_BoP_B) {
    system_.realize(state_, SimTK::Stage::Velocity);
    return to_eigen(matter_.calcBiasForStationJacobian(state_, mobod_[static_cast<std::size_t>(body)], to_simtk(p_BoP_B)));
  }

  /// Pose X_GB, and spatial velocity (ω, v_Bo) in ground.
  stance::Transform<double> body_pose(int body) {
    system_.realize(state_, SimTK::Stage::Position);
    const SimTK::Transform& X = matter_.getMobilizedBody(mobod_[static_cast<std::size_t>(body)]).getBodyTransform(state_);
    return stance::Transform<double>(to_eigen(X.R()), to_eigen(X.p()));
  }
  stance::Vector6<double> body_velocity(int body) {
    system_.realize(state_, SimTK::Stage::Velocity);
    const SimTK::SpatialVec& V = matter_.getMobilizedBody(mobod_[static_cast<std::size_t>(body)]).getBodyVelocity(state_);
    stance::Vector6<double> out;
    out << to_eigen(V[0]), to_eigen(V[1]);
    return out;
  }

  /// The Simbody objects, for checks beyond the helpers above.
  SimTK::SimbodyMatterSubsystem& matter() { return matter_; }
  SimTK::MultibodySystem& system() { return system_; }
  SimTK::State& state() { return state_; }
  /// The gravity force element (its magnitude can be set per state, e.g. to switch gravity off).
  const SimTK::Force::Gravity& gravity() const { return gravity_; }
  SimTK::MobilizedBodyIndex mobilized_body(int body) const { return mobod_[static_cast<std::size_t>(body)]; }

  /// Mobilizers used, by name, for the coverage check.
  const std::map<std::string, int>& mobilizer_counts() const { return counts_; }

 private:
  SimTK::MobilizedBodyIndex add_body(const Model<double>& model, int i, bool native) {
    const stance::Body<double>& b = model.body(i);
    const Joint<double>& joint = model.joints()[static_cast<std::size_t>(i)];
    // Simbody wants the inertia about the body origin; shift the central inertia.
    const SimTK::Inertia I_Bo = SimTK::Inertia(to_simtk(b.I_Bcm_B)).shiftFromMassCenter(to_simtk(b.p_BoBcm_B), b.mass);
    const SimTK::Body::Rigid body(SimTK::MassProperties(b.mass, to_simtk(b.p_BoBcm_B), I_Bo));
    SimTK::MobilizedBody& parent = matter_.updMobilizedBody(mobod_[static_cast<std::size_t>(b.parent)]);
    const SimTK::Transform X_PF = to_simtk(joint.X_PF()), X_BM = to_simtk(joint.X_BM());
    const auto& axes = joint.transform().axes;

    if (joint.kind() == JointKind::Weld) {
      ++counts_["Weld"];
      return SimTK::MobilizedBody::Weld(parent, X_PF, body, X_BM).getMobilizedBodyIndex();
    }
    if (native) {
      switch (joint.kind()) {
        case JointKind::Pin: {
          // Rotate both F and M by R (R z = axis): R_FM = R Rz(q) Rᵀ = rotation by q about the axis.
          const SimTK::Transform R(to_simtk_rotation(rotation_taking_axis_to(2, axes[0].axis)), SimTK::Vec3(0));
          ++counts_["Pin"];
          return SimTK::MobilizedBody::Pin(parent, X_PF * R, body, X_BM * R).getMobilizedBodyIndex();
        }
        case JointKind::Slider: {  // the same with x: p_FM = R (q, 0, 0) = q · axis
          const SimTK::Transform R(to_simtk_rotation(rotation_taking_axis_to(0, axes[3].axis)), SimTK::Vec3(0));
          ++counts_["Slider"];
          return SimTK::MobilizedBody::Slider(parent, X_PF * R, body, X_BM * R).getMobilizedBodyIndex();
        }
        case JointKind::Ball:  // body-fixed X-Y-Z with u = q̇ (Simbody's Ball has u = ω_FM)
          ++counts_["Gimbal"];
          return SimTK::MobilizedBody::Gimbal(parent, X_PF, body, X_BM).getMobilizedBodyIndex();
        case JointKind::Universal:  // X, then the new Y, u = q̇
          ++counts_["Universal"];
          return SimTK::MobilizedBody::Universal(parent, X_PF, body, X_BM).getMobilizedBodyIndex();
        case JointKind::Planar:  // q = (θ about Z, x and y along F's axes), u = q̇
          ++counts_["Planar"];
          return SimTK::MobilizedBody::Planar(parent, X_PF, body, X_BM).getMobilizedBodyIndex();
        case JointKind::Free:  // body-fixed X-Y-Z, then p_FM in F, u = q̇ (Simbody's Free has u = ω_FM)
          ++counts_["Bushing"];
          return SimTK::MobilizedBody::Bushing(parent, X_PF, body, X_BM).getMobilizedBodyIndex();
        default: break;  // Custom
      }
    }
    // FunctionBased: three rotations, each about an axis of the frame rotated by the previous ones,
    // then translations along F axes, each axis a function of one of the mobilizer's coordinates.
    const FunctionBasedLayout layout = function_based_layout(joint);
    if (!layout.exact) ++inexact_joints_;
    local_[static_cast<std::size_t>(i)] = layout.local;
    std::vector<const SimTK::Function*> functions;  // owned by the mobilizer
    std::vector<std::vector<int>> coordinates;
    std::vector<SimTK::Vec3> directions;
    for (const stance::TransformAxis<double>& ax : layout.axes) {
      const bool constant = ax.coordinate < 0;
      functions.push_back(new AxisFunction(ax.function, constant));
      coordinates.push_back({constant ? 0 : ax.coordinate});
      directions.push_back(to_simtk(ax.axis));
    }
    ++counts_["FunctionBased"];
    return SimTK::MobilizedBody::FunctionBased(parent, X_PF * to_simtk(layout.X_FFs), body, X_BM * to_simtk(layout.X_MMs),
                                               joint.dof(), functions, coordinates, directions)
        .getMobilizedBodyIndex();
  }

  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  SimTK::Force::DiscreteForces discrete_;
  std::vector<SimTK::MobilizedBodyIndex> mobod_;  ///< by stance body index
  std::vector<std::vector<int>> local_;           ///< FunctionBased coordinate order, by stance body
  std::vector<int> q_of_, u_of_;                  ///< Simbody q / u slot of each stance coordinate
  std::map<std::string, int> counts_;
  int inexact_joints_ = 0;
  SimTK::State state_;
};

/// Worst relative error per compared quantity, over everything a test case compared (printed so
/// that a run shows the margin to each tolerance, not only pass or fail).
struct WorstErrors {
  std::map<std::string, double> error;
  void record(const std::string& what, double e) { error[what] = std::max(error[what], e); }
  void print(const char* title) const {
    std::printf("%s: worst relative error per quantity\n", title);
    for (const auto& [what, e] : error) std::printf("  %-52s %.3e\n", what.c_str(), e);
  }
};

}  // namespace stance::testing
