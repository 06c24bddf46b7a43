#pragma once
/// What reading an .osim file gives: the model, its coordinate couplers and default speeds, and the
/// report of what the reader skipped, warned about or changed (`OsimReport`).

#include "stance/model/model_constraints.hpp"
#include "stance/model/coordinate_function.hpp"
#include "stance/model/model.hpp"
#include "stance/muscle/path.hpp"
#include "stance/muscle/wrap_object.hpp"
#include "stance/io/osim/muscles.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace stance::io {

/// What the reader did not turn into model content: one entry per skipped element.
struct SkippedElement {
  std::string kind;   ///< XML element name, e.g. "Thelen2003Muscle", "Marker", "WrapEllipsoid"
  std::string name;   ///< its name attribute ("" if none)
  std::string where;  ///< path of the containing set, e.g. "ForceSet", "BodySet/tibia_r/WrapObjectSet"
  int line = 0;       ///< file line of the element
};

/// What the reader does with a body inertia whose principal moments a ≤ b ≤ c break the triangle
/// inequality (a + b < c), such as the toes of the Rajagopal 2016 model (0.000121, 0.000242,
/// 0.00121 kg·m²). No rigid body has such an inertia. OpenSim does not check: Simbody's check (of the
/// diagonal) runs in Debug builds only, so OpenSim as released simulates with the file's values
/// (tests/trial/test_inverse_dynamics.cpp finds OpenSim's gait2392 inverse dynamics computed with such toes).
/// stance's model builder refuses them, so the reader cannot do the same and offers these choices.
enum class NonphysicalInertia {
  /// The default: the inertia nearest to the file's (Frobenius norm) that meets the inequality, about
  /// the same principal axes: principal moments a + d, b + d, c − d with d = (c − a − b)/3. Of the
  /// three, the one closest to the values OpenSim computes with.
  Nearest,
  /// What OpenSim's Body does when Simbody refuses an inertia (a Debug build): a sphere, every
  /// moment |(Ixx, Iyy, Izz)|/√3 of the file's diagonal, no products.
  Sphere,
  /// A FileError at the body, naming it and the file's values.
  Reject,
};

struct OsimOptions {
  NonphysicalInertia nonphysical_inertia = NonphysicalInertia::Nearest;
};

/// An inertia the reader changed (see `NonphysicalInertia`). Both are about the mass centre in body
/// axes (kg·m²), in OpenSim's order Ixx Iyy Izz Ixy Ixz Iyz.
struct InertiaChange {
  std::string body;
  int line = 0;  ///< of the <Body>
  NonphysicalInertia policy = NonphysicalInertia::Nearest;
  std::array<double, 6> file{};  ///< the file's values
  std::array<double, 6> used{};  ///< the values in the model
};

struct OsimReport {
  int version = 0;  ///< the <OpenSimDocument Version=...>
  std::vector<SkippedElement> skipped;
  /// ForceSet elements read for their path only (`OsimModel::muscles`), in ForceSet order; their
  /// other properties (muscle parameters) are not read by this reader.
  std::vector<SkippedElement> paths_read;
  /// e.g. clamped coordinates (stance does not clamp), prescribed ones, FreeJoints added for bodies no
  /// joint connects, changed inertias (each also in `inertia_changes`)
  std::vector<std::string> warnings;
  std::vector<InertiaChange> inertia_changes;
  /// Human-readable: the version, the counts of skipped elements by set and kind, the warnings.
  std::string summary() const;
};

/// A ForceSet element with a <GeometryPath>: a muscle or another path actuator, with its path
/// (io/osim/paths.hpp, docs/muscles.md#reading).
struct OsimMuscle {
  std::string name;
  std::string kind;  ///< the element name, e.g. "Thelen2003Muscle", "Millard2012EquilibriumMuscle"
  int line = 0;      ///< file line of the element
  bool applies_force = true;  ///< <appliesForce>, or the negation of <isDisabled> in older files
  muscle::GeometryPath path;  ///< indices into `OsimModel::model`
  /// The force model and default states (io/osim/muscles.hpp); empty for a kind stance has no model
  /// of (a PathActuator, another muscle class).
  std::optional<OsimMuscleForce> force;
};

struct OsimModel {
  Model<double> model;
  /// Every ForceSet element that has a path, in ForceSet order (io/osim/paths.hpp).
  std::vector<OsimMuscle> muscles;
  /// The wrap objects of ground and the bodies (io/osim/wrap_objects.hpp), body indices into `model`;
  /// the muscles' PathWrap::wrap_object index this vector.
  std::vector<muscle::WrapObject<double>> wrap_objects;
  std::vector<CoordinateCoupler> couplers;
  /// Coordinates with <prescribed>true</prescribed> (2.x: a <prescribed_function> with content) and not
  /// locked, each with its function of time: rows q̈ = p̈(t) of the IAA (iaa::EngineOptions::prescribed).
  std::vector<PrescribedCoordinate> prescribed;
  /// <default_speed_value> of each coordinate, in q order (rad/s or m/s; 0 when the file has none).
  /// Here rather than in the model, whose `Coordinate` has no default speed.
  Eigen::VectorXd default_speed;
  OsimReport report;
};

inline std::string OsimReport::summary() const {
  std::ostringstream out;
  out << "OpenSim model, document version " << version << "\n";
  // Counts by set and kind, in order of first appearance; per-body sets are grouped over bodies.
  std::vector<std::pair<std::string, std::size_t>> groups;
  for (const SkippedElement& s : skipped) {
    std::string where = s.where;
    if (where.rfind("BodySet/", 0) == 0) {
      const std::size_t slash = where.find('/', 8);
      where = "BodySet/*" + (slash == std::string::npos ? std::string() : where.substr(slash));
    }
    const std::string key = s.kind + " in " + where;
    auto it = std::find_if(groups.begin(), groups.end(), [&key](const auto& g) { return g.first == key; });
    if (it == groups.end()) {
      groups.emplace_back(key, 1);
    } else {
      ++it->second;
    }
  }
  if (!paths_read.empty()) {
    std::vector<std::pair<std::string, std::size_t>> kinds;
    for (const SkippedElement& s : paths_read) {
      auto it = std::find_if(kinds.begin(), kinds.end(), [&s](const auto& k) { return k.first == s.kind; });
      if (it == kinds.end()) {
        kinds.emplace_back(s.kind, 1);
      } else {
        ++it->second;
      }
    }
    out << paths_read.size() << " path(s) read from the ForceSet (paths only, not the force parameters):\n";
    for (const auto& k : kinds) out << "  " << k.second << " " << k.first << "\n";
  }
  out << skipped.size() << " element(s) not read as model content";
  out << (groups.empty() ? "\n" : ":\n");
  for (const auto& g : groups) out << "  " << g.second << " " << g.first << "\n";
  out << warnings.size() << " warning(s)" << (warnings.empty() ? "\n" : ":\n");
  for (const std::string& w : warnings) out << "  " << w << "\n";
  return out.str();
}

}  // namespace stance::io
