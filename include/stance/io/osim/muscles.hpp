#pragma once
/// The force model of a muscle element of an .osim file: <Thelen2003Muscle> and
/// <Millard2012EquilibriumMuscle>, in every file version (docs/muscles.md#force-from-the-states).
///
/// - Both: max_isometric_force, optimal_fiber_length, tendon_slack_length (each must be positive),
///   pennation_angle_at_optimal (spelled `pennation_angle` in files before Version 20302, as OpenSim
///   renames it), maximum_pennation_angle, max_contraction_velocity, the time constants,
///   minimum_activation, and default_activation / default_fiber_length: the values OpenSim gives a
///   state whose column a states file lacks, 0.05 and 0.1 m unless the element says otherwise (the
///   0.1 m is the optimal fiber length OpenSim's constructor sees before the file's is read, not the
///   muscle's own). Absent properties take OpenSim's defaults (muscle/thelen2003.hpp,
///   muscle/millard2012.hpp), or the model's <defaults> object of the same kind when it has one.
/// - Thelen2003Muscle is read as OpenSim's current class: FmaxTendonStrain, FmaxMuscleStrain,
///   KshapeActive, KshapePassive, Af, Flen, fv_linear_extrap_threshold. The 2.x elements the current
///   class does not have (Vmax, Vmax0, damping) are ignored without a word, as OpenSim ignores them;
///   ignore_tendon_compliance or ignore_activation_dynamics set true is refused, as OpenSim refuses it.
/// - Millard2012EquilibriumMuscle: fiber_damping, ignore_tendon_compliance, ignore_activation_dynamics,
///   and its curve objects <ActiveForceLengthCurve>, <ForceVelocityCurve>, <FiberForceLengthCurve>,
///   <TendonForceLengthCurve> with their properties; the optional properties of the last two are given
///   all or none (an empty element counts as absent).
///
/// Errors are `FileError`s at the offending element that name the muscle: a property that is not a
/// number, a non-positive length or force, optional curve properties given in part, a curve corner
/// that is not C-shaped.

#include "stance/io/detail/osim_xml.hpp"
#include "stance/muscle/muscle_model.hpp"

#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

namespace stance::io {

/// A muscle's force model as a file gives it, and the state values OpenSim assumes for state columns
/// a states file lacks.
struct OsimMuscleForce {
  muscle::MuscleModel model;
  double default_activation = 0.05;
  double default_fiber_length = 0.1;  ///< m
};

namespace detail::osim {

/// The optional property `name` of `parent`: empty when absent or written as an empty element.
inline std::optional<double> optional_scalar(const TextReader& text, const pugi::xml_node& parent, const char* name,
                                             const std::string& owner) {
  const pugi::xml_node e = text.property(parent, name);
  if (!e || trim(element_text(e)).empty()) return std::nullopt;
  return text.scalar(e, owner);
}

/// The property `name` of `parent`, which must be positive; `fallback` when absent.
inline double positive_scalar(const TextReader& text, const pugi::xml_node& parent, const char* name, const std::string& owner,
                              double fallback) {
  const pugi::xml_node e = text.property(parent, name);
  if (!e) return fallback;
  const double value = text.scalar(e, owner);
  if (!(value > 0.0)) fail_at(text.at(e), owner, ": <", name, "> must be positive, got ", value);
  return value;
}

/// The Muscle properties both kinds share (muscle::MuscleProperties); absent ones keep p's values.
inline void read_muscle_properties(const TextReader& text, const pugi::xml_node& el, int version, const std::string& owner,
                                   muscle::MuscleProperties& p) {
  p.max_isometric_force = positive_scalar(text, el, "max_isometric_force", owner, p.max_isometric_force);
  p.optimal_fiber_length = positive_scalar(text, el, "optimal_fiber_length", owner, p.optimal_fiber_length);
  p.tendon_slack_length = positive_scalar(text, el, "tendon_slack_length", owner, p.tendon_slack_length);
  const char* pennation = "pennation_angle_at_optimal";
  if (version < 20302 && !text.property(el, pennation) && text.property(el, "pennation_angle")) pennation = "pennation_angle";
  p.pennation_angle_at_optimal = text.scalar_or(el, pennation, owner, p.pennation_angle_at_optimal);
  p.maximum_pennation_angle = text.scalar_or(el, "maximum_pennation_angle", owner, p.maximum_pennation_angle);
  p.max_contraction_velocity = text.scalar_or(el, "max_contraction_velocity", owner, p.max_contraction_velocity);
}

/// The reading shared by both kinds: the Muscle properties, then the activation dynamics' (whose
/// defaults differ by kind) and the default states; `P` is Thelen2003Parameters or
/// Millard2012Parameters.
template <class P> void read_muscle_common(const TextReader& text, const pugi::xml_node& el, int version,
                                           const std::string& owner, P& p, OsimMuscleForce& out) {
  read_muscle_properties(text, el, version, owner, p);
  p.activation_time_constant = text.scalar_or(el, "activation_time_constant", owner, p.activation_time_constant);
  p.deactivation_time_constant = text.scalar_or(el, "deactivation_time_constant", owner, p.deactivation_time_constant);
  p.minimum_activation = text.scalar_or(el, "minimum_activation", owner, p.minimum_activation);
  out.default_activation = text.scalar_or(el, "default_activation", owner, 0.05);
  out.default_fiber_length = positive_scalar(text, el, "default_fiber_length", owner, 0.1);
}

/// Builds the model, turning a parameter the model refuses into a FileError at `el` (or at the curve
/// element the message names, when there is one).
template <class Build>
muscle::MuscleModel build_muscle(const TextReader& text, const pugi::xml_node& el, const std::string& owner, Build&& build) {
  try {
    return build();
  } catch (const std::invalid_argument& e) {
    pugi::xml_node where = el;
    for (const char* curve :
         {"ActiveForceLengthCurve", "ForceVelocityCurve", "FiberForceLengthCurve", "TendonForceLengthCurve"}) {
      if (std::strncmp(e.what(), curve, std::strlen(curve)) == 0 && text.property(el, curve)) where = text.property(el, curve);
    }
    fail_at(text.at(where), owner, ": ", e.what());
  }
}

inline OsimMuscleForce read_thelen2003(const TextReader& text, const pugi::xml_node& el, int version, const std::string& owner) {
  OsimMuscleForce out{muscle::Thelen2003Muscle(), 0.05, 0.1};
  muscle::Thelen2003Parameters p;
  read_muscle_common(text, el, version, owner, p, out);
  for (const char* flag : {"ignore_tendon_compliance", "ignore_activation_dynamics"})
    if (text.boolean_or(el, flag, owner, false))
      fail_at(text.at(text.property(el, flag)), owner, ": <", flag,
              "> is true, which OpenSim's Thelen2003Muscle does not implement");
  p.fmax_tendon_strain = positive_scalar(text, el, "FmaxTendonStrain", owner, p.fmax_tendon_strain);
  p.fmax_muscle_strain = text.scalar_or(el, "FmaxMuscleStrain", owner, p.fmax_muscle_strain);
  p.kshape_active = text.scalar_or(el, "KshapeActive", owner, p.kshape_active);
  p.kshape_passive = text.scalar_or(el, "KshapePassive", owner, p.kshape_passive);
  p.af = text.scalar_or(el, "Af", owner, p.af);
  p.flen = text.scalar_or(el, "Flen", owner, p.flen);
  p.fv_linear_extrap_threshold = text.scalar_or(el, "fv_linear_extrap_threshold", owner, p.fv_linear_extrap_threshold);
  out.model = build_muscle(text, el, owner, [&] { return muscle::MuscleModel(muscle::Thelen2003Muscle(p)); });
  return out;
}

inline OsimMuscleForce read_millard2012(const TextReader& text, const pugi::xml_node& el, int version, const std::string& owner) {
  OsimMuscleForce out{muscle::Thelen2003Muscle(), 0.05, 0.1};
  muscle::Millard2012Parameters p;
  read_muscle_common(text, el, version, owner, p, out);
  p.fiber_damping = text.scalar_or(el, "fiber_damping", owner, p.fiber_damping);
  p.ignore_tendon_compliance = text.boolean_or(el, "ignore_tendon_compliance", owner, false);
  p.ignore_activation_dynamics = text.boolean_or(el, "ignore_activation_dynamics", owner, false);
  // A curve object's properties; an absent object is a curve with every default.
  const pugi::xml_node none;
  const auto curve = [&](const char* kind) {
    const pugi::xml_node c = text.property(el, kind);
    return c ? c : none;
  };
  const auto value = [&](const pugi::xml_node& c, const char* name, double fallback) {
    return c ? text.scalar_or(c, name, owner, fallback) : fallback;
  };
  const auto optional = [&](const pugi::xml_node& c, const char* name) {
    return c ? optional_scalar(text, c, name, owner) : std::optional<double>();
  };
  {
    const pugi::xml_node c = curve("ActiveForceLengthCurve");
    muscle::ActiveForceLengthParameters& a = p.active_force_length;
    a.min_norm_active_fiber_length = value(c, "min_norm_active_fiber_length", a.min_norm_active_fiber_length);
    a.transition_norm_fiber_length = value(c, "transition_norm_fiber_length", a.transition_norm_fiber_length);
    a.max_norm_active_fiber_length = value(c, "max_norm_active_fiber_length", a.max_norm_active_fiber_length);
    a.shallow_ascending_slope = value(c, "shallow_ascending_slope", a.shallow_ascending_slope);
    a.minimum_value = value(c, "minimum_value", a.minimum_value);
  }
  {
    const pugi::xml_node c = curve("ForceVelocityCurve");
    muscle::ForceVelocityParameters& v = p.force_velocity;
    v.concentric_slope_at_vmax = value(c, "concentric_slope_at_vmax", v.concentric_slope_at_vmax);
    v.concentric_slope_near_vmax = value(c, "concentric_slope_near_vmax", v.concentric_slope_near_vmax);
    v.isometric_slope = value(c, "isometric_slope", v.isometric_slope);
    v.eccentric_slope_at_vmax = value(c, "eccentric_slope_at_vmax", v.eccentric_slope_at_vmax);
    v.eccentric_slope_near_vmax = value(c, "eccentric_slope_near_vmax", v.eccentric_slope_near_vmax);
    v.max_eccentric_velocity_force_multiplier =
        value(c, "max_eccentric_velocity_force_multiplier", v.max_eccentric_velocity_force_multiplier);
    v.concentric_curviness = value(c, "concentric_curviness", v.concentric_curviness);
    v.eccentric_curviness = value(c, "eccentric_curviness", v.eccentric_curviness);
  }
  {
    const pugi::xml_node c = curve("FiberForceLengthCurve");
    muscle::FiberForceLengthParameters& f = p.fiber_force_length;
    f.strain_at_zero_force = value(c, "strain_at_zero_force", f.strain_at_zero_force);
    f.strain_at_one_norm_force = value(c, "strain_at_one_norm_force", f.strain_at_one_norm_force);
    f.stiffness_at_low_force = optional(c, "stiffness_at_low_force");
    f.stiffness_at_one_norm_force = optional(c, "stiffness_at_one_norm_force");
    f.curviness = optional(c, "curviness");
    if (!muscle::detail::all_or_none(f.stiffness_at_low_force, f.stiffness_at_one_norm_force, f.curviness))
      fail_at(text.at(c), owner,
              ": <FiberForceLengthCurve> gives some but not all of stiffness_at_low_force, "
              "stiffness_at_one_norm_force and curviness; OpenSim needs all three or none");
  }
  {
    const pugi::xml_node c = curve("TendonForceLengthCurve");
    muscle::TendonForceLengthParameters& t = p.tendon_force_length;
    t.strain_at_one_norm_force = value(c, "strain_at_one_norm_force", t.strain_at_one_norm_force);
    t.stiffness_at_one_norm_force = optional(c, "stiffness_at_one_norm_force");
    t.norm_force_at_toe_end = optional(c, "norm_force_at_toe_end");
    t.curviness = optional(c, "curviness");
    if (!muscle::detail::all_or_none(t.stiffness_at_one_norm_force, t.norm_force_at_toe_end, t.curviness))
      fail_at(text.at(c), owner,
              ": <TendonForceLengthCurve> gives some but not all of stiffness_at_one_norm_force, "
              "norm_force_at_toe_end and curviness; OpenSim needs all three or none");
  }
  out.model = build_muscle(text, el, owner, [&] { return muscle::MuscleModel(muscle::Millard2012Muscle(p)); });
  return out;
}

/// The force model of the muscle element `element` of a file of Version `version`; `owner` names the
/// muscle in messages (e.g. "muscle 'soleus_r'"). Empty for any other element kind (the caller reports
/// it as unsupported). @throws FileError as the file comment says.
inline std::optional<OsimMuscleForce> read_muscle_model(const TextReader& text, const pugi::xml_node& element, int version,
                                                        const std::string& owner) {
  const std::string kind = element.name();
  if (kind == "Thelen2003Muscle") return read_thelen2003(text, element, version, owner);
  if (kind == "Millard2012EquilibriumMuscle") return read_millard2012(text, element, version, owner);
  return std::nullopt;
}

}  // namespace detail::osim
}  // namespace stance::io
