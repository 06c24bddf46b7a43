#pragma once
/// Generalized forces of OpenSim's path-free actuators (CoordinateActuator, PointActuator,
/// TorqueActuator) at a frame's state: the IAA contributor columns of
/// docs/design.md#induced-acceleration-analysis.
///
/// For an actuator pushing with magnitude f (N or N·m):
///  - CoordinateActuator on coordinate i: f e_i;
///  - PointActuator on body B at point P along the unit direction d: J_Pᵀ (f d_G), J_P the point
///    Jacobian of P (3 × n, ground); P is body-fixed, or given in ground and re-expressed in B at the
///    current pose (as OpenSim's PointActuator does each time it applies its force); d is in ground or
///    in B's axes;
///  - TorqueActuator on bodies A (+torque) and B (−torque) about the unit axis a: (J_ωA − J_ωB)ᵀ (f a_G),
///    J_ω the angular-velocity Jacobian (3 × n, ground; zero for ground); a is in ground or in A's axes.
/// OpenSim's AnalyzeTool sets f = control(t) × optimal_force, the control read from the setup's
/// ControlSet (`io::ControlLinear::value`, the control named like the actuator or `<name>.excitation`).
/// OpenSim does not clamp these controls to [min_control, max_control] when it applies them, and
/// neither does this file.
///
/// Only these actuators are turned into columns here; forces that are not actuators (ligaments, springs,
/// limit forces) are not added into any column: they would be contributors of their own
/// (docs/design.md#induced-acceleration-analysis). Muscles are not actuators of this kind: their columns
/// come from muscle forces × moment arms, elsewhere.
///
/// Needs pugixml (the actuator and control readers): use it through the `stance::osim` target.

#include "stance/algorithm/jacobian.hpp"
#include "stance/algorithm/kinematics.hpp"
#include "stance/io/actuators.hpp"
#include "stance/io/controls.hpp"
#include "stance/io/file_error.hpp"
#include "stance/model/data.hpp"
#include "stance/model/model.hpp"

#include <Eigen/Core>

#include <cmath>
#include <string>
#include <vector>

namespace stance::trial {

/// One actuator resolved against a model: indices instead of names, unit vectors, its control.
struct ResolvedActuator {
  std::string name;
  io::ActuatorKind kind = io::ActuatorKind::Coordinate;
  double optimal_force = 1.0;  ///< N or N·m per unit control
  int coordinate = -1;         ///< Coordinate: index in q
  int body = -1;               ///< Point: the pushed body; Torque: bodyA
  int body_b = 0;              ///< Torque: bodyB (0 = ground)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< Point: m, body frame or ground (point_is_global)
  bool point_is_global = false;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< unit; Point: direction, Torque: axis
  bool direction_is_global = false;  ///< Point: force_is_global; Torque: torque_is_global
  /// The control that drives it (nullptr: none, see `ActuatorForces`).
  const io::ControlLinear* control = nullptr;
};

/// The generalized-force columns of a list of actuators. Immutable after construction; the column
/// functions are const and take the caller's `Data`, so one object serves every thread.
class ActuatorForces {
 public:
  /// @param model     the model the actuators act on.
  /// @param specs     the actuators, in OpenSim's order (the contributor order). Disabled ones
  ///                  (`applies_force` false) are left out and listed in `disabled()`.
  /// @param file      the file the specs were read from (for messages).
  /// @param controls  the ControlSet that drives them, or nullptr (then `forces` needs a control for
  ///                  none and every magnitude is 0; see `missing_controls`). Must outlive this object.
  /// @throws io::FileError at the actuator's line (file `file`) for a coordinate or body not in the model,
  ///         a zero direction or axis, or a non-finite optimal force.
  ActuatorForces(const Model<double>& model, const std::vector<io::ActuatorSpec>& specs, const std::string& file,
                 const io::ControlSet* controls)
      : model_(model) {
    for (const io::ActuatorSpec& s : specs) {
      const io::FileLocation at{file, s.line, s.column};
      const std::string who = stance::detail::concat(io::to_string(s.kind), " '", s.name, "'");
      if (!s.applies_force) {
        disabled_.push_back(s.name);
        continue;
      }
      if (!std::isfinite(s.optimal_force)) io::fail_at(at, who, ": optimal_force ", s.optimal_force, " is not finite");
      ResolvedActuator a;
      a.name = s.name;
      a.kind = s.kind;
      a.optimal_force = s.optimal_force;
      switch (s.kind) {
        case io::ActuatorKind::Coordinate:
          a.coordinate = find(model.coordinates(), s.coordinate);
          if (a.coordinate < 0)
            io::fail_at(at, who, ": coordinate '", s.coordinate, "' is not a coordinate of model '", model.name(), "'");
          break;
        case io::ActuatorKind::Point:
          a.body = find(model.bodies(), s.body);
          if (a.body < 0) io::fail_at(at, who, ": body '", s.body, "' is not a body of model '", model.name(), "'");
          if (a.body == 0) io::fail_at(at, who, " pushes ground, which does not move");
          a.point = s.point;
          a.point_is_global = s.point_is_global;
          a.direction = unit(at, who, "direction", s.direction);
          a.direction_is_global = s.force_is_global;
          break;
        case io::ActuatorKind::Torque:
          a.body = find(model.bodies(), s.body_a);
          if (a.body < 0) io::fail_at(at, who, ": bodyA '", s.body_a, "' is not a body of model '", model.name(), "'");
          a.body_b = s.body_b.empty() ? 0 : find(model.bodies(), s.body_b);
          if (a.body_b < 0) io::fail_at(at, who, ": bodyB '", s.body_b, "' is not a body of model '", model.name(), "'");
          a.direction = unit(at, who, "axis", s.axis);
          a.direction_is_global = s.torque_is_global;
          break;
      }
      if (controls) a.control = controls->try_find(s.name);
      if (!a.control) missing_controls_.push_back(s.name);
      actuators_.push_back(std::move(a));
    }
  }

  const std::vector<ResolvedActuator>& actuators() const { return actuators_; }
  std::size_t size() const { return actuators_.size(); }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const ResolvedActuator& a : actuators_) out.push_back(a.name);
    return out;
  }
  /// Actuators left out because they are disabled in their file.
  const std::vector<std::string>& disabled() const { return disabled_; }
  /// Actuators without a control in the ControlSet: their magnitude is 0 at every time (OpenSim's
  /// ControlSetController leaves an actuator it has no control for at control 0).
  const std::vector<std::string>& missing_controls() const { return missing_controls_; }

  /// control(t) × optimal_force of every actuator (N or N·m), 0 for those without a control.
  /// @throws std::invalid_argument for a non-finite t.
  Eigen::VectorXd magnitudes(double t) const {
    require(std::isfinite(t), "ActuatorForces::magnitudes: time ", t, " is not finite");
    Eigen::VectorXd f = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(actuators_.size()));
    for (std::size_t j = 0; j < actuators_.size(); ++j)
      if (actuators_[j].control) f(static_cast<Eigen::Index>(j)) = actuators_[j].control->value(t) * actuators_[j].optimal_force;
    return f;
  }

  /// The generalized force (n, N or N·m per coordinate) of actuator j pushing with magnitude `force`.
  /// `data` must hold the poses of the frame (`forward_kinematics(model, data, q)` or with u).
  /// @throws std::invalid_argument for j out of range or a wrong output size.
  template <class D>
  void column(const Data<double>& data, std::size_t j, double force, const Eigen::MatrixBase<D>& out_const) const {
    require(j < actuators_.size(), "ActuatorForces::column: actuator ", j, " out of range (", actuators_.size(), ")");
    D& out = const_cast<D&>(out_const.derived());
    require(out.rows() == model_.nv() && out.cols() == 1, "ActuatorForces::column: output is ", out.rows(), " x ",
            out.cols(), ", expected ", model_.nv(), " x 1");
    const ResolvedActuator& a = actuators_[j];
    out.setZero();
    switch (a.kind) {
      case io::ActuatorKind::Coordinate:
        out(a.coordinate) = force;
        return;
      case io::ActuatorKind::Point: {
        const Transform<double>& X_GB = data.X_GB[static_cast<std::size_t>(a.body)];
        const Eigen::Vector3d p_BoP_B = a.point_is_global ? Eigen::Vector3d(X_GB.R.transpose() * (a.point - X_GB.p)) : a.point;
        const Eigen::Vector3d d_G = a.direction_is_global ? a.direction : Eigen::Vector3d(X_GB.R * a.direction);
        Eigen::MatrixXd J(3, model_.nv());
        point_jacobian(model_, data, a.body, p_BoP_B, J);
        out = J.transpose() * (force * d_G);
        return;
      }
      case io::ActuatorKind::Torque: {
        const Transform<double>& X_GA = data.X_GB[static_cast<std::size_t>(a.body)];
        const Eigen::Vector3d axis_G = a.direction_is_global ? a.direction : Eigen::Vector3d(X_GA.R * a.direction);
        Eigen::MatrixXd J(6, model_.nv());
        frame_jacobian(model_, data, a.body, Eigen::Vector3d::Zero(), J);
        out = J.topRows(3).transpose() * (force * axis_G);
        if (a.body_b > 0) {
          frame_jacobian(model_, data, a.body_b, Eigen::Vector3d::Zero(), J);
          out -= J.topRows(3).transpose() * (force * axis_G);
        }
        return;
      }
    }
  }

  /// Every actuator's generalized force at time t for its applied magnitude (`magnitudes(t)`):
  /// n × size(), written to `out` (resized). `data` as for `column`.
  void forces(const Data<double>& data, double t, Eigen::MatrixXd& out) const {
    const Eigen::VectorXd f = magnitudes(t);
    out.resize(model_.nv(), static_cast<Eigen::Index>(actuators_.size()));
    for (std::size_t j = 0; j < actuators_.size(); ++j) column(data, j, f(static_cast<Eigen::Index>(j)), out.col(static_cast<Eigen::Index>(j)));
  }

  /// As `forces`, for a unit magnitude (1 N or 1 N·m): the actuators' potentials.
  void unit_forces(const Data<double>& data, Eigen::MatrixXd& out) const {
    out.resize(model_.nv(), static_cast<Eigen::Index>(actuators_.size()));
    for (std::size_t j = 0; j < actuators_.size(); ++j) column(data, j, 1.0, out.col(static_cast<Eigen::Index>(j)));
  }

 private:
  template <class List> static int find(const List& list, const std::string& name) {
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].name == name) return static_cast<int>(i);
    return -1;
  }

  static Eigen::Vector3d unit(const io::FileLocation& at, const std::string& who, const char* what, const Eigen::Vector3d& v) {
    const double norm = v.norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) io::fail_at(at, who, ": ", what, " (", v.transpose(), ") has no direction");
    return v / norm;
  }

  const Model<double>& model_;
  std::vector<ResolvedActuator> actuators_;
  std::vector<std::string> disabled_, missing_controls_;
};

}  // namespace stance::trial
