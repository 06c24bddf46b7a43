#pragma once
/// Wrapping of a whole path, as OpenSim's GeometryPath::applyWrapObjects does it
/// (docs/muscles.md#wrapping), plugged into the seam of muscle/path_kinematics.hpp: after the active
/// points are selected, each PathWrap tries every segment between the first and last active points
/// of its range; the first segment whose straight line passes through the object (mandatoryWrap)
/// wins, else the wrapped segment that lengthens the path least; its tangent points W1 = r1 and
/// W2 = r2 are inserted as points fixed in the wrap object's body, W1 carrying the surface length to
/// W2. A path with two or more PathWraps repeats this up to 8 passes, until its length changes by
/// less than 0.0005 m, and after the first pass swaps the first two wraps if the first did not wrap
/// and the second found a point inside its object.
///
/// The force then follows from path_kinematics.hpp's point-pair rule: W1 and W2 are on one body, so
/// the pair exerts nothing on each other, and the segments into and out of the wrap pull on the wrap
/// body at the tangent points. For an exact geodesic that is −∂L/∂q (the tangent points are
/// stationary); for OpenSim's tangent points it is what OpenSim applies.

#include "stance/muscle/path_kinematics.hpp"
#include "stance/muscle/wrap_cylinder.hpp"
#include "stance/muscle/wrap_ellipsoid.hpp"
#include "stance/muscle/wrap_object.hpp"
#include "stance/muscle/wrap_sphere.hpp"
#include "stance/muscle/wrap_torus.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::muscle {

/// The state of one path's wrapping, allocated once per path: the order the wraps are applied in,
/// each one's last result and the wrap it chose.
template <class S> struct WrapWorkspace {
  explicit WrapWorkspace(const GeometryPath& path)
      : order(path.wraps.size()), result(path.wraps.size()), chosen(path.wraps.size()), segment(path.wraps.size()) {}

  bool fits(const GeometryPath& path) const { return order.size() == path.wraps.size(); }

  std::vector<int> order;  ///< order[i]: the PathWrap applied i-th in the last pass
  /// result[i]: the action of the i-th applied wrap's last segment tried (OpenSim's `result`, which
  /// decides the swap), NoWrap for an inactive object.
  std::vector<WrapAction> result;
  /// chosen[w]: PathWrap w's wrap in its object's frame (action NoWrap if it did not wrap), and the
  /// PathPointSet index of the point that starts the wrapped segment (−1 for a wrap point, or none).
  std::vector<SegmentWrap<S>> chosen;
  std::vector<int> segment;
  int passes = 0;  ///< passes made by the last apply_path_wraps
};

namespace detail {

/// Removes PathWrap w's two points from the current path, if they are in it.
template <class S> void remove_wrap_points(PathWorkspace<S>& ws, int w) {
  for (int j = 0; j < ws.num_active; ++j) {
    if (ws.active[static_cast<std::size_t>(j)].wrap != w) continue;
    for (int k = j; k + 2 < ws.num_active; ++k)
      ws.active[static_cast<std::size_t>(k)] = ws.active[static_cast<std::size_t>(k + 2)];
    ws.num_active -= 2;
    return;
  }
}

/// L of the current path (chords, and surface lengths between the points of one wrap), as a double.
template <class S> double current_length(const PathWorkspace<S>& ws) {
  double length = 0.0;
  for (int i = 0; i + 1 < ws.num_active; ++i) {
    const ActivePoint<S>& a = ws.active[static_cast<std::size_t>(i)];
    const double arc = scalar_value(a.arc_length_to_next);
    length += arc >= 0.0 ? arc : scalar_value((ws.active[static_cast<std::size_t>(i + 1)].p_GoP_G - a.p_GoP_G).norm());
  }
  return length;
}

/// The position in the current path of PathPointSet point `point`, or −1 if it is not active.
template <class S> int position_of(const PathWorkspace<S>& ws, int point) {
  for (int j = 0; j < ws.num_active; ++j)
    if (ws.active[static_cast<std::size_t>(j)].point == point) return j;
  return -1;
}

}  // namespace detail

/// The wrap object of each PathWrap of `path`, checked: resolved (PathWrap::wrap_object in range), a
/// cylinder, a sphere, an ellipsoid (its PathWrap with a `method` OpenSim knows) or a torus, and on
/// a body of `model`.
/// @throws std::invalid_argument naming the wrap object otherwise.
template <class S>
void check_path_wraps(const Model<S>& model, const GeometryPath& path, const std::vector<WrapObject<double>>& objects) {
  for (const PathWrap& pw : path.wraps) {
    require(pw.wrap_object >= 0 && static_cast<std::size_t>(pw.wrap_object) < objects.size(), "path wrap over '",
            pw.wrap_object_name, "': the wrap object is not resolved (index ", pw.wrap_object, " of ", objects.size(), ")");
    const WrapObject<double>& o = objects[static_cast<std::size_t>(pw.wrap_object)];
    EllipsoidMethod method;
    require(o.kind != WrapKind::Ellipsoid || parse_ellipsoid_method(pw.method, method), "path wrap over '", o.name, "': method '",
            pw.method, "' is not hybrid, midpoint or axial");
    require(o.body_index >= 0 && o.body_index < model.num_bodies(), "path wrap over '", o.name, "': body index ", o.body_index,
            " is not a body of the model");
  }
}

/// Wraps the current path in `ws` (after select_active_points) over the PathWraps of `path`, OpenSim's
/// applyWrapObjects (see the header comment). `objects` are the model's wrap objects, which the
/// PathWraps index; data holds the kinematics the active points were placed with; `algorithm` the
/// OpenSim version whose cylinder wrap to follow (wrap_cylinder.hpp; a torus wraps over a cylinder).
/// @throws std::invalid_argument if a wrap object is unresolved or not on a body, an ellipsoid's
///         method is not OpenSim's, or the workspaces do not fit the path.
template <class S> void apply_path_wraps(const Model<S>& model, const Data<S>& data, const GeometryPath& path,
                                         const std::vector<WrapObject<double>>& objects, PathWorkspace<S>& ws,
                                         WrapWorkspace<S>& wrap_ws, CylinderAlgorithm algorithm = CylinderAlgorithm::OpenSim45) {
  const int n = static_cast<int>(path.wraps.size());
  wrap_ws.passes = 0;
  if (n == 0) return;
  require(wrap_ws.fits(path), "apply_path_wraps: the wrap workspace holds ", wrap_ws.order.size(), " wraps, the path has ", n);
  check_path_wraps(model, path, objects);
  for (int i = 0; i < n; ++i) {
    wrap_ws.order[static_cast<std::size_t>(i)] = i;
    wrap_ws.chosen[static_cast<std::size_t>(i)] = SegmentWrap<S>();
    wrap_ws.segment[static_cast<std::size_t>(i)] = -1;
  }
  const bool single = n == 1;
  const int max_passes = single ? 1 : 8;
  double last_length = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < max_passes; ++pass) {
    wrap_ws.passes = pass + 1;
    for (int i = 0; i < n; ++i) {
      const int w = wrap_ws.order[static_cast<std::size_t>(i)];
      WrapAction& result = wrap_ws.result[static_cast<std::size_t>(i)];
      result = WrapAction::NoWrap;
      const PathWrap& pw = path.wraps[static_cast<std::size_t>(w)];
      const WrapObject<double>& object = objects[static_cast<std::size_t>(pw.wrap_object)];
      detail::remove_wrap_points(ws, w);
      SegmentWrap<S>& chosen = wrap_ws.chosen[static_cast<std::size_t>(w)];
      chosen = SegmentWrap<S>();
      wrap_ws.segment[static_cast<std::size_t>(w)] = -1;
      if (!object.active) continue;

      // The first and last active points of the range; none: OpenSim stops wrapping the path here.
      int first = -1, last = -1;
      for (int j = pw.first_point; j <= pw.last_point && first < 0; ++j) first = detail::position_of(ws, j);
      if (first < 0) return;
      for (int j = pw.last_point; j >= pw.first_point && last < 0; --j) last = detail::position_of(ws, j);
      if (last < 0) return;

      const Transform<S> X_BW = object.X_BW.template cast<S>();
      const Transform<S>& X_GB = data.X_GB[static_cast<std::size_t>(object.body_index)];
      const Transform<S> X_GW = X_GB * X_BW;
      const Transform<S> X_WG = X_GW.inverse();
      const S radius = S(object.radius), length = S(object.length);
      EllipsoidMethod method = EllipsoidMethod::Hybrid;
      if (object.kind == WrapKind::Ellipsoid) parse_ellipsoid_method(pw.method, method);  // checked above
      double least_change = std::numeric_limits<double>::infinity();
      int best_at = -1;
      for (int j = first; j < last; ++j) {
        const ActivePoint<S>& a = ws.active[static_cast<std::size_t>(j)];
        const ActivePoint<S>& b = ws.active[static_cast<std::size_t>(j + 1)];
        if (a.wrap >= 0 && b.wrap >= 0 &&
            path.wraps[static_cast<std::size_t>(a.wrap)].wrap_object == path.wraps[static_cast<std::size_t>(b.wrap)].wrap_object)
          continue;
        const Vector3<S> p1_W = X_WG.apply(a.p_GoP_G), p2_W = X_WG.apply(b.p_GoP_G);
        const SegmentWrap<S> trial =
            object.kind == WrapKind::Sphere      ? wrap_sphere<S>(p1_W, p2_W, radius, object.quadrant)
            : object.kind == WrapKind::Ellipsoid ? wrap_ellipsoid<S>(p1_W, p2_W, object.dimensions, object.quadrant, method)
            : object.kind == WrapKind::Torus
                ? wrap_torus<S>(p1_W, p2_W, radius, S(object.outer_radius), object.quadrant, single, algorithm)
                : wrap_cylinder<S>(p1_W, p2_W, radius, length, object.quadrant, single, algorithm);
        result = trial.action;
        if (trial.action == WrapAction::MandatoryWrap) {
          chosen = trial;
          best_at = j;
          break;
        }
        if (trial.action == WrapAction::Wrapped) {
          const double change = scalar_value((X_GW.apply(trial.r1_W) - a.p_GoP_G).norm()) + scalar_value(trial.surface_length) +
                                scalar_value((b.p_GoP_G - X_GW.apply(trial.r2_W)).norm()) -
                                scalar_value((b.p_GoP_G - a.p_GoP_G).norm());
          if (change < least_change) {
            least_change = change;
            chosen = trial;
            best_at = j;
          }
        }
      }
      if (best_at < 0) continue;
      wrap_ws.segment[static_cast<std::size_t>(w)] = ws.active[static_cast<std::size_t>(best_at)].point;
      ActivePoint<S> w1;
      w1.point = -1;
      w1.wrap = w;
      w1.body = object.body_index;
      w1.coordinate = -1;
      w1.dp_dq_B.setZero();
      w1.p_BoP_B = X_BW.apply(chosen.r1_W);
      w1.p_GoP_G = X_GB.apply(w1.p_BoP_B);
      w1.arc_length_to_next = chosen.surface_length;
      ActivePoint<S> w2 = w1;
      w2.p_BoP_B = X_BW.apply(chosen.r2_W);
      w2.p_GoP_G = X_GB.apply(w2.p_BoP_B);
      w2.arc_length_to_next = S(-1);
      ws.insert(best_at + 1, w1);
      ws.insert(best_at + 2, w2);
    }
    const double length = detail::current_length(ws);
    if (std::abs(length - last_length) < 0.0005) break;
    last_length = length;
    if (pass == 0 && n > 1 && wrap_ws.result[0] == WrapAction::NoWrap && wrap_ws.result[1] == WrapAction::InsideRadius) {
      wrap_ws.order[0] = 1;
      wrap_ws.order[1] = 0;
      detail::remove_wrap_points(ws, 0);
    }
  }
}

/// The current path at q with wrapping and its length L (m): select_active_points, apply_path_wraps,
/// measure_segments. Call forward_kinematics(model, data, q) first.
/// @throws std::invalid_argument as apply_path_wraps and measure_segments.
template <class S, class Q> S compute_path(const Model<S>& model, const Data<S>& data, const GeometryPath& path,
                                           const std::vector<WrapObject<double>>& objects, const Eigen::MatrixBase<Q>& q,
                                           PathWorkspace<S>& ws, WrapWorkspace<S>& wrap_ws,
                                           CylinderAlgorithm algorithm = CylinderAlgorithm::OpenSim45) {
  select_active_points(model, data, path, q, ws);
  apply_path_wraps(model, data, path, objects, ws, wrap_ws, algorithm);
  return measure_segments(ws);
}

}  // namespace stance::muscle
