#pragma once
/// Which rows of a contact are enforced in a frame, and why (Hamner et al. 2013 Eqs. (3)–(6),
/// docs/design.md#activation, docs/opensim-compatibility.md). The decision is made once per frame from
/// the measured load and the reaction of the "total" solve, then held for every contributor, which is
/// what makes contributions add up.

#include "stance/contact/composition.hpp"

#include <array>
#include <cmath>
#include <string>

namespace stance::contact {

/// Per-contact activation parameters. Defaults are the paper's (Hamner et al. 2013).
struct ActivationParameters {
  double force_threshold = 5.0;        ///< N
  double friction_coefficient = 0.65;  ///< μ, dimensionless
  double contact_radius = 0.01;        ///< r (m), scales the twist friction r μ F̂_Y

  /// @throws std::invalid_argument naming `contact` and the bad value.
  void check(const std::string& contact) const {
    require(std::isfinite(force_threshold) && force_threshold >= 0.0, "contact '", contact,
            "': force threshold must be finite and >= 0 N, got ", force_threshold);
    require(std::isfinite(friction_coefficient) && friction_coefficient > 0.0, "contact '", contact,
            "': friction coefficient must be > 0, got ", friction_coefficient);
    require(std::isfinite(contact_radius) && contact_radius >= 0.0, "contact '", contact,
            "': contact radius must be finite and >= 0 m, got ", contact_radius);
  }
};

enum class ActivationPolicy {
  Paper,      ///< Hamner et al. 2013: measured F̂_Y against the threshold and the friction caps; simulated F_X, F_Z, |M_Y|
  OpenSim,    ///< OpenSim's InducedAccelerations: |F̂| > threshold; simulated normal force; signed twist test
  AllRowsOn,  ///< every row on while the contact is loaded (OpenSim's compute_potentials_only)
};

/// Why a row is on or off in this frame.
enum class RowReason {
  InContact,           ///< on: the load exceeds the threshold (and, for rolling rows, the tests below pass)
  AllRowsOn,           ///< on: forced by the all-rows-on policy
  BelowThreshold,      ///< off: the measured load does not exceed the threshold
  NoNormalForce,       ///< off (OpenSim policy): the simulated normal force is not positive
  OutsideFrictionCone, ///< off: the tangential reaction exceeds μ times the normal force
  TwistExceeded,       ///< off: the vertical moment exceeds r μ times the normal force
  NoSlipOff,           ///< off: a twist row needs the no-slip rows, which are off
  ZeroWeight,          ///< off: a time-dependent model gives the row weight 0 at this CoP
};

inline const char* to_string(RowReason reason) {
  switch (reason) {
    case RowReason::InContact: return "in contact";
    case RowReason::AllRowsOn: return "all rows on";
    case RowReason::BelowThreshold: return "load below threshold";
    case RowReason::NoNormalForce: return "no normal force";
    case RowReason::OutsideFrictionCone: return "outside friction cone";
    case RowReason::TwistExceeded: return "twist friction exceeded";
    case RowReason::NoSlipOff: return "no-slip rows off";
    case RowReason::ZeroWeight: return "zero weight";
  }
  return "?";
}

inline bool is_on(RowReason reason) { return reason == RowReason::InContact || reason == RowReason::AllRowsOn; }

/// What the decision reads: the measured ground reaction on the foot (N, ground axes) and, after a
/// first solve, the simulated reaction of the "total" contributor at the CoP (N and N·m, ground axes).
struct ContactLoads {
  Eigen::Vector3d measured_force_G = Eigen::Vector3d::Zero();
  Eigen::Vector3d simulated_force_G = Eigen::Vector3d::Zero();
  Eigen::Vector3d simulated_moment_G = Eigen::Vector3d::Zero();
  bool has_simulated = false;  ///< false before the first solve: friction and twist rows start on
};

/// Whether the measured force on the foot (N, ground axes) passes the contact threshold: its vertical
/// component in the paper's policy (Hamner et al. 2013 Eq. (3)), its 3-D norm in OpenSim's
/// (docs/opensim-compatibility.md).
inline bool is_loaded(ActivationPolicy policy, const ActivationParameters& p, const Eigen::Vector3d& measured_force_G) {
  return policy == ActivationPolicy::OpenSim ? measured_force_G.norm() > p.force_threshold
                                             : measured_force_G.y() > p.force_threshold;
}

namespace detail {

inline RowReason decide_row(Activation rule, ActivationPolicy policy, const ActivationParameters& p, const ContactLoads& loads,
                            RowReason normal, RowReason no_slip) {
  const Eigen::Vector3d& F_hat = loads.measured_force_G;
  if (!is_loaded(policy, p, F_hat)) return RowReason::BelowThreshold;
  if (policy == ActivationPolicy::AllRowsOn) return RowReason::AllRowsOn;
  if (rule == Activation::Contact) return RowReason::InContact;
  if (!loads.has_simulated) return RowReason::InContact;
  const double tangential = std::hypot(loads.simulated_force_G.x(), loads.simulated_force_G.z());
  // The normal force that caps friction: measured in the paper (Eqs. (4)–(5)), simulated in OpenSim.
  const double N = policy == ActivationPolicy::OpenSim ? loads.simulated_force_G.y() : F_hat.y();
  switch (rule) {
    case Activation::Contact: return RowReason::InContact;
    case Activation::NormalForce:
      if (policy == ActivationPolicy::OpenSim && !(N > 0.0)) return RowReason::NoNormalForce;
      return RowReason::InContact;
    case Activation::FrictionCone:
      if (!is_on(normal)) return normal;
      if (policy == ActivationPolicy::OpenSim) return tangential <= p.friction_coefficient * N ? RowReason::InContact : RowReason::OutsideFrictionCone;
      return p.friction_coefficient * N > tangential ? RowReason::InContact : RowReason::OutsideFrictionCone;
    case Activation::TwistFriction: {
      if (!is_on(normal)) return normal;
      if (!is_on(no_slip)) return RowReason::NoSlipOff;
      const double cap = p.contact_radius * p.friction_coefficient * N;
      // OpenSim compares its ConstantAngle multiplier, the negative of the physical moment about +Y,
      // without an absolute value (docs/opensim-compatibility.md); the paper uses |M_Y| (Eq. (6)).
      if (policy == ActivationPolicy::OpenSim) return -loads.simulated_moment_G.y() <= cap ? RowReason::InContact : RowReason::TwistExceeded;
      return cap > std::abs(loads.simulated_moment_G.y()) ? RowReason::InContact : RowReason::TwistExceeded;
    }
  }
  return RowReason::BelowThreshold;
}

}  // namespace detail

/// The decision for `count` primitives with activation rules `rules`, written to `reasons`, in order.
/// Rolling's hierarchy (Hamner et al. 2013 Eqs. (3)–(6)): no-slip rows need the normal row, twist rows
/// need both.
inline void decide_rows(const Activation* rules, int count, ActivationPolicy policy, const ActivationParameters& parameters,
                        const ContactLoads& loads, RowReason* reasons) {
  // Decide in dependency order: normal rows first, then no-slip, then twist. A model without a
  // normal row (a user's) lets its friction rows depend on the load and the cone alone.
  RowReason normal = RowReason::InContact, no_slip = RowReason::InContact;
  for (Activation pass : {Activation::Contact, Activation::NormalForce, Activation::FrictionCone, Activation::TwistFriction}) {
    for (int i = 0; i < count; ++i) {
      if (rules[i] != pass) continue;
      const RowReason r = detail::decide_row(pass, policy, parameters, loads, normal, no_slip);
      reasons[i] = r;
      if (pass == Activation::NormalForce && !is_on(r)) normal = r;
      if (pass == Activation::FrictionCone && !is_on(r)) no_slip = r;
    }
  }
}

/// The decision for each primitive of `ContactModelT`, in declaration order.
template <class ContactModelT>
std::array<RowReason, ContactModelT::kPrimitives> decide_rows(ActivationPolicy policy, const ActivationParameters& parameters,
                                                             const ContactLoads& loads) {
  std::array<RowReason, ContactModelT::kPrimitives> out{};
  constexpr std::array<Activation, ContactModelT::kPrimitives> rules = ContactModelT::kActivations;
  decide_rows(rules.data(), ContactModelT::kPrimitives, policy, parameters, loads, out.data());
  return out;
}

}  // namespace stance::contact
