#pragma once
/// A muscle's geometry path as OpenSim models it (docs/muscles.md): the path points of its
/// <PathPointSet> in file order (fixed, conditional and moving points) and the wrap records of its
/// <PathWrapSet>. The types are plain immutable `double` records of a model; the evaluation that
/// turns them into active points, length, lengthening speed and generalized force, for any scalar,
/// is in muscle/path_kinematics.hpp.

#include "stance/common.hpp"
#include "stance/model/coordinate_function.hpp"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace stance::muscle {

enum class PathPointKind {
  Fixed,        ///< OpenSim's PathPoint: always active, fixed in its body
  Conditional,  ///< ConditionalPathPoint: fixed in its body, active while a coordinate is in a range
  Moving,       ///< MovingPathPoint: always active, its location in its body a function of one coordinate
};

/// One point of a path. Indices refer to the `Model` the path was read with (bodies: 0 = ground).
struct PathPoint {
  std::string name;
  PathPointKind kind = PathPointKind::Fixed;
  int body = 0;  ///< model body index, ground included
  /// Fixed and Conditional: the location in the body frame, p_BoP_B (m). Unused for Moving points
  /// (OpenSim ignores a <location> inside a MovingPathPoint).
  Eigen::Vector3d p_BoP_B = Eigen::Vector3d::Zero();
  /// Conditional: the coordinate whose raw value decides activity (−1: none connected, the point is
  /// never active). Moving: the one coordinate of the x, y and z functions (−1: none connected, the
  /// functions are evaluated at 0 and the point exerts no coordinate term).
  int coordinate = -1;
  /// Conditional: active iff range_min − 1e-5 ≤ q_c ≤ range_max + 1e-5 (rad or m, inclusive).
  double range_min = 0.0;
  double range_max = 0.0;
  /// Moving: x, y, z of the location in the body frame (m) as functions of the coordinate; a
  /// component the file does not give is Constant 0.
  std::array<CoordinateFunction<double>, 3> location{CoordinateFunction<double>::constant(0.0),
                                                     CoordinateFunction<double>::constant(0.0),
                                                     CoordinateFunction<double>::constant(0.0)};
};

/// The tolerance of a conditional point's range test (rad or m), OpenSim's fixed value.
inline constexpr double kConditionalRangeTolerance = 1e-5;

/// One <PathWrap>: the path may wrap over a wrap object between two of its points. Filled by the
/// reader with the object's name; resolving the name (`wrap_object`) and wrapping belong to the wrap
/// layer, which inserts its two tangent points into the active points (path_kinematics.hpp).
struct PathWrap {
  std::string wrap_object_name;  ///< the <wrap_object> as the file names it
  int wrap_object = -1;          ///< index into the model's wrap objects, −1 until resolved
  /// The range of PathPointSet indices (0-based, inclusive, over all points active or not) within
  /// which the path may wrap: OpenSim's 1-based <range>, −1 at either end meaning the first or last
  /// point, converted.
  int first_point = 0;
  int last_point = 0;
  std::string method;  ///< <method> ("hybrid", "midpoint", "axial"; ellipsoids only)
  int line = 0;        ///< file line of the <PathWrap>, for messages
};

/// A muscle's (or any path actuator's) path.
struct GeometryPath {
  std::vector<PathPoint> points;  ///< <PathPointSet> order
  std::vector<PathWrap> wraps;    ///< <PathWrapSet> order
};

}  // namespace stance::muscle
