#pragma once
/// Wrap objects of a muscle path (OpenSim's WrapObject): a shape fixed in a body, the result of
/// wrapping one straight segment over it, and the quadrant that restricts the side a path may wrap
/// on. The shapes' algorithms are in wrap_cylinder.hpp (and the headers beside it); how a path
/// chooses its wrapped segment and inserts the tangent points is muscle/path_wrapping.hpp. The
/// conventions are those of docs/muscles.md#wrapping.

#include "stance/common.hpp"
#include "stance/spatial/transform.hpp"

#include <string>

namespace stance::muscle {

/// The shapes OpenSim wraps over, each with its algorithm: wrap_cylinder.hpp, wrap_sphere.hpp,
/// wrap_ellipsoid.hpp and wrap_torus.hpp.
enum class WrapKind { Cylinder, Sphere, Ellipsoid, Torus };

inline const char* wrap_kind_name(WrapKind kind) {
  switch (kind) {
    case WrapKind::Cylinder: return "WrapCylinder";
    case WrapKind::Sphere: return "WrapSphere";
    case WrapKind::Ellipsoid: return "WrapEllipsoid";
    case WrapKind::Torus: return "WrapTorus";
  }
  return "?";
}

/// The outcome of wrapping one segment P1P2 over an object, in OpenSim's order and meaning
/// (WrapObject::WrapAction): `NoWrap`, the segment clears the object or the quadrant forbids it;
/// `InsideRadius`, an end point is inside the object; `Wrapped`, a wrap is possible (a path keeps
/// the wrapped segment that lengthens it least); `MandatoryWrap`, the straight segment passes
/// through the object (a path takes the first such segment).
enum class WrapAction { NoWrap = 0, InsideRadius = 1, Wrapped = 2, MandatoryWrap = 3 };

inline const char* wrap_action_name(WrapAction action) {
  switch (action) {
    case WrapAction::NoWrap: return "noWrap";
    case WrapAction::InsideRadius: return "insideRadius";
    case WrapAction::Wrapped: return "wrapped";
    case WrapAction::MandatoryWrap: return "mandatoryWrap";
  }
  return "?";
}

/// OpenSim's `quadrant` property: the wrap frame's axis (0 = x, 1 = y, 2 = z) and the sign of the
/// side a path must wrap on; sign 0 is "all" (unconstrained). The sign of a coordinate c is +1 for
/// c ≥ 0 and −1 otherwise, 0 included on the + side (OpenSim's DSIGN).
struct WrapQuadrant {
  int axis = 0;
  int sign = 0;

  bool constrained() const { return sign != 0; }
  /// The quadrant named as OpenSim spells it ("x", "+x", "-X", …, "all"); false for another text.
  static bool parse(const std::string& text, WrapQuadrant& out) {
    if (text == "all" || text == "ALL" || text == "All" || text == "Unassigned") {
      out = WrapQuadrant{};
      return true;
    }
    std::string t = text;
    int sign = 1;
    if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
      sign = t[0] == '-' ? -1 : 1;
      t = t.substr(1);
    }
    if (t.size() != 1) return false;
    const char c = t[0];
    const int axis = (c == 'x' || c == 'X') ? 0 : (c == 'y' || c == 'Y') ? 1 : (c == 'z' || c == 'Z') ? 2 : -1;
    if (axis < 0) return false;
    out = WrapQuadrant{axis, sign};
    return true;
  }
};

/// OpenSim's DSIGN: +1 for x ≥ 0, −1 otherwise (a NaN counts as negative, as in OpenSim).
template <class S> int wrap_sign(const S& x) { return scalar_value(x) >= 0.0 ? 1 : -1; }

/// A wrap object fixed in a body. The wrap frame W has its pose X_BW in the body B from OpenSim's
/// `xyz_body_rotation` (body-fixed X-Y-Z, rad) and `translation` (m); each shape is centred at Wo
/// (the cylinder's and torus's axis is z_W). Lengths in m.
template <class S> struct WrapObject {
  std::string name;
  WrapKind kind = WrapKind::Cylinder;
  std::string body;     ///< the body's name, as the file gives it
  int body_index = -1;  ///< the body's index in the model (Model::body_index); -1 until resolved
  Transform<S> X_BW;
  bool active = true;  ///< OpenSim's `active`: an inactive object wraps nothing
  WrapQuadrant quadrant;
  S radius = S(0);                             ///< cylinder, sphere; torus: the tube's (inner) radius
  S length = S(0);                             ///< cylinder: axial length, centred on Wo
  S outer_radius = S(0);                       ///< torus: the radius of the tube's centre circle
  Vector3<S> dimensions = Vector3<S>::Zero();  ///< ellipsoid: semi-axes along x_W, y_W, z_W
  int line = 0;                                ///< line of the object's element in its file (0 if built in code)

  template <class S2> WrapObject<S2> cast() const {
    WrapObject<S2> out;
    out.name = name;
    out.kind = kind;
    out.body = body;
    out.body_index = body_index;
    out.X_BW = X_BW.template cast<S2>();
    out.active = active;
    out.quadrant = quadrant;
    out.radius = scalar_cast<S2>(radius);
    out.length = scalar_cast<S2>(length);
    out.outer_radius = scalar_cast<S2>(outer_radius);
    for (int i = 0; i < 3; ++i) out.dimensions(i) = scalar_cast<S2>(dimensions(i));
    out.line = line;
    return out;
  }
};

/// The wrap of one segment P1P2 over one object, in the wrap frame W: the action, and when it is
/// `Wrapped` or `MandatoryWrap` the tangent points r1 (where the path leaves the line from P1) and
/// r2 (where it rejoins the line to P2) and the length of the path on the surface between them.
template <class S> struct SegmentWrap {
  WrapAction action = WrapAction::NoWrap;
  Vector3<S> r1_W = Vector3<S>::Zero();
  Vector3<S> r2_W = Vector3<S>::Zero();
  S surface_length = S(0);
  int adjustments = 0;  ///< tangent-point adjustments made (the multi-wrap branch; 0 for a single cord)

  bool wraps() const { return action == WrapAction::Wrapped || action == WrapAction::MandatoryWrap; }
};

}  // namespace stance::muscle
