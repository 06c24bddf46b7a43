#pragma once
/// The frames of a 4.x .osim file: <PhysicalOffsetFrame>s (of a joint's <frames> or of some
/// <components>) as the reader records them, resolved to a body and a pose in it, and the component
/// paths (`/bodyset/femur_r/knee_frame`, relative `../`) by which joint sockets name them.

#include "stance/spatial/transform.hpp"

#include <pugixml.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace stance::io::detail::osim {

constexpr std::size_t kNoJoint = static_cast<std::size_t>(-1);

/// A 4.x <PhysicalOffsetFrame> (of a joint's <frames>, or of some <components>): an offset from
/// another frame, resolved to its base body.
struct FrameRecord {
  std::string name, owner;
  std::size_t joint = kNoJoint;  ///< index of the owning joint; kNoJoint for a frame among <components>
  std::string where;             ///< for a frame among <components>: the set that holds it, for `skipped`
  pugi::xml_node node, socket_node;
  std::vector<std::string> bases;  ///< absolute paths of the frame itself, to resolve relative sockets
  Transform<double> X_parent;      ///< pose in its parent frame
  int state = 0;                   ///< 0: not resolved, 1: being resolved, 2: resolved
  std::string body;                ///< base body
  Transform<double> X_body;        ///< pose in the base body
};

/// A frame resolved to a body: the body's name and the frame's pose in it.
struct ResolvedFrame {
  std::string body;
  Transform<double> X_BF;
};

inline Transform<double> frame_from(const Eigen::Vector3d& location, const Eigen::Vector3d& orientation) {
  return Transform<double>(body_fixed_xyz_rotation<double>(orientation), location);
}

/// The absolute form of a component path, with "." and ".." resolved: relative paths are taken from
/// `base` (4.x socket paths are relative to the component that owns the socket).
inline std::string normalize_path(const std::string& base, const std::string& path) {
  std::vector<std::string> parts;
  auto push = [&parts](const std::string& s) {
    std::size_t begin = 0;
    while (begin <= s.size()) {
      std::size_t end = s.find('/', begin);
      if (end == std::string::npos) end = s.size();
      const std::string part = s.substr(begin, end - begin);
      if (part == "..") {
        if (!parts.empty()) parts.pop_back();
      } else if (!part.empty() && part != ".") {
        parts.push_back(part);
      }
      begin = end + 1;
    }
  };
  if (path.empty() || path[0] != '/') push(base);
  push(path);
  std::string out;
  for (const std::string& p : parts) out += "/" + p;
  return out.empty() ? "/" : out;
}

}  // namespace stance::io::detail::osim
