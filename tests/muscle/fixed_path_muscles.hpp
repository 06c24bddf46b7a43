#pragma once
// The fixture of the tendon-force data tests (test_tendon_force_gait2354.cpp,
// test_tendon_force_rajagopal.cpp): the muscles of an .osim file whose path is a chain of plain
// PathPoints, read from the XML directly (not through the path layer), so that the tests' path
// length, the chords between the points in ground, is a reference independent of
// muscle/path_kinematics.hpp.

#include "support/data_files.hpp"

#include <stance/io/osim.hpp>
#include <stance/io/osim/muscles.hpp>
#include <stance/model/data.hpp>
#include <stance/model/model.hpp>

#include <catch2/catch.hpp>

#include <optional>
#include <string>
#include <vector>

namespace stance::testing {

struct FixedPathMuscle {
  std::string name;
  muscle::MuscleModel model;
  std::vector<int> bodies;
  std::vector<Eigen::Vector3d> points;  ///< p_BoP_B, m
};

struct FixedPathMuscles {
  std::vector<FixedPathMuscle> muscles;  ///< ForceSet order
  int with_force_model = 0;              ///< muscle elements stance has a force model for
  int wrapping = 0;                      ///< of those, left out because their path wraps
  int other_points = 0;                  ///< left out because a point is not a plain PathPoint
};

/// The muscles of `model_path` (read as Version `version`) whose path has only PathPoints and no
/// wrap; each point's body from its socket element `socket` ("socket_parent_frame" in 4.x files,
/// "socket_parent_frame_connectee_name" in 4.0-beta ones), whose last path element names the body.
inline FixedPathMuscles read_fixed_path_muscles(const Model<double>& model, const std::string& model_path, int version,
                                                const char* socket) {
  namespace xml = stance::io::detail::osim;
  const xml::XmlFile file(model_path);
  xml::TextReader text(file);
  const pugi::xml_node model_el = xml::child(file.root(), "Model");
  FixedPathMuscles out;
  for (const pugi::xml_node& e : xml::child_elements(xml::child(xml::child(model_el, "ForceSet"), "objects"))) {
    const std::string name = xml::name_of(e);
    const std::optional<io::OsimMuscleForce> force = xml::read_muscle_model(text, e, version, "muscle '" + name + "'");
    if (!force) continue;
    ++out.with_force_model;
    const pugi::xml_node path = xml::child(e, "GeometryPath");
    if (!xml::child_elements(xml::child(xml::child(path, "PathWrapSet"), "objects")).empty()) {
      ++out.wrapping;
      continue;
    }
    FixedPathMuscle m{name, force->model, {}, {}};
    bool fixed = true;
    for (const pugi::xml_node& p : xml::child_elements(xml::child(xml::child(path, "PathPointSet"), "objects"))) {
      fixed = std::string(p.name()) == "PathPoint";
      if (!fixed) break;
      const std::string frame = xml::trim(xml::element_text(xml::child(p, socket)));
      m.bodies.push_back(model.body_index(frame.substr(frame.find_last_of('/') + 1)));
      m.points.push_back(text.vec3(xml::child(p, "location"), name));
    }
    if (fixed) {
      REQUIRE(m.points.size() >= 2);
      out.muscles.push_back(std::move(m));
    } else {
      ++out.other_points;
    }
  }
  return out;
}

/// The path length of `m` in the kinematics of `data` (m): the sum of the chords between its points.
template <class S> S chord_length(const Data<S>& data, const FixedPathMuscle& m) {
  const auto at = [&](std::size_t k) {
    return data.X_GB[static_cast<std::size_t>(m.bodies[k])].apply(m.points[k].template cast<S>()).eval();
  };
  S length = (at(1) - at(0)).norm();
  for (std::size_t k = 1; k + 1 < m.points.size(); ++k) length += (at(k + 1) - at(k)).norm();
  return length;
}

}  // namespace stance::testing
