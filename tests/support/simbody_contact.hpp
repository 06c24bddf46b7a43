#pragma once
// Simbody constraints equivalent to stance's contact models at a point P of a foot, the reaction they
// put on the foot, their multipliers and the ω'ω' biases of their orientation equations; and Simbody
// constraints that hold coordinates still (u̇ = 0). Shared by the Simbody cross-checks of the contact
// rows (tests/simbody/test_simbody_contact.cpp) and of the IAA engine on a trial (tests/simbody/test_simbody_frame.cpp).
// Catch-free, like simbody_tree.hpp: a broken assumption throws (simbody_require).
//
//   Rolling ≡ PointInPlane (ground Y) + NoSlip1D along ground X and Z + ConstantAngle between ground X
//             and the foot axis lying along ground Z at this instant (stance's NoTwistY with the default
//             OpenSim bias −ω_X ω_Z);
//   Point   ≡ Ball;
//   Weld    ≡ Weld between a frame on Ground with ground axes at P and the foot frame that coincides
//             with it now (whose orientation equations add ω'ω' terms to stance's α = 0 rows when the
//             foot rotates: simbody_angle_bias);
// and the foot-axis models of Dorn et al. 2012 (rows along the foot's axes frozen at this instant):
//   Ball      ≡ Ball;
//   Universal ≡ Ball + ConstantAngle between the frozen foot x' (fixed in Ground) and the foot's z,
//               which holds the rotation about y';
//   Hinge     ≡ Ball + ConstantAngle(z' in Ground, foot y') about x' + the Universal's about y';
//   FootWeld  ≡ Weld between a frame on Ground with the frozen foot axes at P and the foot frame.
// The ConstantAngles use the Weld's pairs (Constraint_Weld.h: the foot's x, y, z perpendicular to the
// ground frame's y, z, x), so Universal and Hinge are rows of FootWeld's Simbody Weld.
// Simbody's constraint geometry is that of the configuration it is built at (P's current position, the
// foot's current orientation), and constraints must exist before realizeTopology: a system is built per
// state.
//
// Include only from translation units compiled without NDEBUG (see tests/CMakeLists.txt).

#include "support/simbody_tree.hpp"

#include <Simbody.h>

#include <vector>

namespace stance::testing {

enum class SimbodyContact { Rolling, Point, Weld, Ball, Universal, Hinge, FootWeld };

/// Whether the model's angular rows are Simbody orientation equations (with ω'ω' biases).
inline bool holonomic_angles(SimbodyContact kind) {
  return kind == SimbodyContact::Weld || kind == SimbodyContact::Universal || kind == SimbodyContact::Hinge ||
         kind == SimbodyContact::FootWeld;
}

/// The number of Simbody constraints add_contact_constraints adds for `kind`.
inline int simbody_constraint_count(SimbodyContact kind) {
  switch (kind) {
    case SimbodyContact::Rolling: return 4;
    case SimbodyContact::Universal: return 2;
    case SimbodyContact::Hinge: return 3;
    default: return 1;
  }
}

/// Adds the Simbody constraints equivalent to the stance contact model `kind` between Ground and the
/// mobilized body `foot` at P (p_BoP_B on the foot), built at the configuration (p_GoP_G, R_GB) of P and
/// the foot.
inline void add_contact_constraints(SimTK::SimbodyMatterSubsystem& matter, SimbodyContact kind, SimTK::MobilizedBodyIndex foot,
                                    const Eigen::Vector3d& p_BoP_B, const Eigen::Vector3d& p_GoP_G, const Eigen::Matrix3d& R_GB) {
  SimTK::MobilizedBody& ground = matter.updGround();
  SimTK::MobilizedBody& body = matter.updMobilizedBody(foot);
  switch (kind) {
    case SimbodyContact::Rolling: {
      // Non-penetration: P stays in the ground plane y = current y of P (plane normal ground Y).
      SimTK::Constraint::PointInPlane(ground, SimTK::UnitVec3(0, 1, 0), p_GoP_G.y(), body, to_simtk(p_BoP_B));
      // No slip: the foot's material point at the contact point (fixed in the case body, Ground, at
      // P's current position) keeps zero velocity along ground X and Z relative to Ground.
      SimTK::Constraint::NoSlip1D(ground, to_simtk(p_GoP_G), SimTK::UnitVec3(1, 0, 0), ground, body);
      SimTK::Constraint::NoSlip1D(ground, to_simtk(p_GoP_G), SimTK::UnitVec3(0, 0, 1), ground, body);
      // No twist: ground X stays at 90° to the foot axis that lies along ground Z now (R_GBᵀ Z in the
      // foot frame). Its bias is OpenSim's: α · Y + ω_X ω_Z = 0.
      const Eigen::Vector3d b_B = R_GB.transpose() * Eigen::Vector3d::UnitZ();
      SimTK::Constraint::ConstantAngle(ground, SimTK::UnitVec3(1, 0, 0), body, SimTK::UnitVec3(to_simtk(b_B)));
      break;
    }
    case SimbodyContact::Point:
    case SimbodyContact::Ball:
      SimTK::Constraint::Ball(ground, to_simtk(p_GoP_G), body, to_simtk(p_BoP_B));
      break;
    case SimbodyContact::Universal:
    case SimbodyContact::Hinge: {
      SimTK::Constraint::Ball(ground, to_simtk(p_GoP_G), body, to_simtk(p_BoP_B));
      // ConstantAngle(a in Ground, b on the foot) holds the rotation about b × a: y × z = x' and
      // z × x = y', with a the frozen foot axis (R_GB's column) and b the foot's own axis.
      if (kind == SimbodyContact::Hinge)
        SimTK::Constraint::ConstantAngle(ground, SimTK::UnitVec3(to_simtk(Eigen::Vector3d(R_GB.col(2)))), body,
                                         SimTK::UnitVec3(0, 1, 0));
      SimTK::Constraint::ConstantAngle(ground, SimTK::UnitVec3(to_simtk(Eigen::Vector3d(R_GB.col(0)))), body,
                                       SimTK::UnitVec3(0, 0, 1));
      break;
    }
    case SimbodyContact::Weld:
      // Frames coincident at P with ground's axes: stance's HoldRot* rows are about ground X, Y, Z.
      SimTK::Constraint::Weld(ground, SimTK::Transform(to_simtk_rotation(Eigen::Matrix3d::Identity()), to_simtk(p_GoP_G)),
                              body, SimTK::Transform(SimTK::Rotation(~to_simtk_rotation(R_GB)), to_simtk(p_BoP_B)));
      break;
    case SimbodyContact::FootWeld:
      // Frames coincident at P with the foot's current orientation: FootRot* are about its axes.
      SimTK::Constraint::Weld(ground, SimTK::Transform(to_simtk_rotation(R_GB), to_simtk(p_GoP_G)), body,
                              SimTK::Transform(to_simtk_rotation(Eigen::Matrix3d::Identity()), to_simtk(p_BoP_B)));
      break;
  }
}

/// add_contact_constraints on the stance body `foot`, as a SimbodyTree::ConstraintAdder.
inline SimbodyTree::ConstraintAdder contact_constraints(SimbodyContact kind, int foot, const Eigen::Vector3d& p_BoP_B,
                                                        const Eigen::Vector3d& p_GoP_G, const Eigen::Matrix3d& R_GB) {
  return [=](SimTK::SimbodyMatterSubsystem& matter, const std::vector<SimTK::MobilizedBodyIndex>& mobod) {
    add_contact_constraints(matter, kind, mobod[static_cast<std::size_t>(foot)], p_BoP_B, p_GoP_G, R_GB);
  };
}

/// The index of stance coordinate k of `joint` among its Simbody mobilizer's mobilities, as
/// SimbodyTree lays the mobilizer out (native mobilizers keep stance's order; FunctionBased ones take
/// function_based_layout's).
inline int mobilizer_coordinate(const Joint<double>& joint, bool native, int k) {
  if (native && joint.kind() != JointKind::Custom) return k;
  return function_based_layout(joint).local[static_cast<std::size_t>(k)];
}

/// Constraints u̇_c = 0 (Constraint::ConstantSpeed with speed 0, which enforces u = 0 at the velocity
/// level and so u̇ = 0 at the acceleration level, whatever the state's u) for each stance coordinate
/// c in `coordinates`, on a SimbodyTree built with the same `native`. They act on mobilities only: no
/// body forces (simbody_reaction leaves them out by constraint index anyway).
inline SimbodyTree::ConstraintAdder hold_coordinates(const Model<double>& model, bool native,
                                                     const std::vector<int>& coordinates) {
  std::vector<std::pair<int, int>> held;  // (stance body, mobility index in its mobilizer)
  for (int c : coordinates) {
    const int body = model.coordinate(c).joint;
    const Joint<double>& joint = model.joints()[static_cast<std::size_t>(body)];
    held.emplace_back(body, mobilizer_coordinate(joint, native, c - joint.q_index()));
  }
  return [held](SimTK::SimbodyMatterSubsystem& matter, const std::vector<SimTK::MobilizedBodyIndex>& mobod) {
    for (const auto& [body, which] : held)
      SimTK::Constraint::ConstantSpeed(matter.updMobilizedBody(mobod[static_cast<std::size_t>(body)]),
                                       SimTK::MobilizerUIndex(which), 0.0);
  };
}

/// The adders in order, as one.
inline SimbodyTree::ConstraintAdder all_of(std::vector<SimbodyTree::ConstraintAdder> adders) {
  return [adders](SimTK::SimbodyMatterSubsystem& matter, const std::vector<SimTK::MobilizedBodyIndex>& mobod) {
    for (const SimbodyTree::ConstraintAdder& add : adders)
      if (add) add(matter, mobod);
  };
}

/// The physical reaction on the foot as (moment about P, force), ground axes, from the constraint body
/// forces of Simbody's constraints first, …, first + count − 1 (the state realized to Acceleration;
/// count < 0: through the last). Simbody reports constraint forces with the sign opposite to applied
/// forces (Constraint::getConstrainedBodyForcesAsVector: constraints sit on the left-hand side of its
/// equations of motion), as torque and force at the body origin in Ground. None of these constraints
/// may act on mobilities directly.
inline stance::Vector6<double> simbody_reaction(SimbodyTree& sim, int foot, const Eigen::Vector3d& p_GoBo_G,
                                                const Eigen::Vector3d& p_GoP_G, int first = 0, int count = -1) {
  const SimTK::SimbodyMatterSubsystem& matter = sim.matter();
  const SimTK::MobilizedBodyIndex foot_index = sim.mobilized_body(foot);
  const int end = count < 0 ? matter.getNumConstraints() : first + count;
  simbody_require(first >= 0 && end <= matter.getNumConstraints(), "simbody_reaction: constraint range");
  Eigen::Vector3d torque_Bo = Eigen::Vector3d::Zero(), force = Eigen::Vector3d::Zero();
  for (SimTK::ConstraintIndex c(first); c < end; ++c) {
    const SimTK::Constraint& constraint = matter.getConstraint(c);
    const SimTK::Vector_<SimTK::SpatialVec> forces = constraint.getConstrainedBodyForcesAsVector(sim.state());
    simbody_require(forces.size() == constraint.getNumConstrainedBodies(), "one body force per constrained body");
    for (SimTK::ConstrainedBodyIndex i(0); i < constraint.getNumConstrainedBodies(); ++i) {
      if (constraint.getMobilizedBodyFromConstrainedBody(i).getMobilizedBodyIndex() != foot_index) continue;
      torque_Bo -= to_eigen(forces[i][0]);
      force -= to_eigen(forces[i][1]);
    }
    const SimTK::Vector mobility = constraint.getConstrainedMobilityForcesAsVector(sim.state());
    for (int j = 0; j < mobility.size(); ++j) simbody_require(mobility[j] == 0.0, "a contact constraint with mobility forces");
  }
  stance::Vector6<double> w;
  w << torque_Bo + (p_GoBo_G - p_GoP_G).cross(force), force;
  return w;
}

/// Simbody's multipliers of all constraints, in order, sign-flipped (Simbody's multipliers are the
/// negative of the physical reaction: constraints sit on the left-hand side of its equations).
inline Eigen::VectorXd simbody_multipliers(SimbodyTree& sim) {
  const SimTK::SimbodyMatterSubsystem& matter = sim.matter();
  std::vector<double> all;
  for (SimTK::ConstraintIndex c(0); c < matter.getNumConstraints(); ++c) {
    const SimTK::Vector m = matter.getConstraint(c).getMultipliersAsVector(sim.state());
    for (int j = 0; j < m.size(); ++j) all.push_back(-m[j]);
  }
  return Eigen::Map<Eigen::VectorXd>(all.data(), static_cast<Eigen::Index>(all.size()));
}

/// Simbody's orientation-equation biases −ω'_y ω'_z, −ω'_z ω'_x, −ω'_x ω'_y about the axes x', y', z'
/// of the Weld's frame on Ground (ω' the foot's angular velocity in those axes: ground's for Weld, the
/// frozen foot's for the foot-axis models), per stance row of `kind` (0 for the other rows): what
/// Simbody's rows add to stance's paper rows α·e' = 0. Simbody's Weld holds the orientation by three
/// holonomic equations, perpendicularity of body 2's (the foot's) x, y, z axes to body 1's (the Ground
/// frame's) y, z, x axes (Constraint_Weld.h); differentiated twice (a fixed in Ground, b on the foot:
/// (a·b)¨ = α·(b × a) + a·(ω × (ω × b))) they give α'_z = −ω'_x ω'_y, α'_x = −ω'_y ω'_z and
/// α'_y = −ω'_z ω'_x. ConstantAngle is one such equation.
inline Eigen::VectorXd simbody_angle_bias(SimbodyContact kind, int rows, const Eigen::Vector3d& w_GB_G,
                                          const Eigen::Matrix3d& R_GB) {
  const Eigen::Vector3d w = kind == SimbodyContact::Weld ? w_GB_G : Eigen::Vector3d(R_GB.transpose() * w_GB_G);
  const Eigen::Vector3d s(-w(1) * w(2), -w(2) * w(0), -w(0) * w(1));
  Eigen::VectorXd shift = Eigen::VectorXd::Zero(rows);
  switch (kind) {
    case SimbodyContact::Weld:  // HoldRotX..Z: ground axes
      shift.tail<3>() = s;
      break;
    case SimbodyContact::Universal:
      shift(3) = s(1);
      break;
    case SimbodyContact::Hinge:
      shift.segment<2>(3) = s.head<2>();
      break;
    case SimbodyContact::FootWeld:
      shift.tail<3>() = s;
      break;
    default:
      break;
  }
  return shift;
}

}  // namespace stance::testing
