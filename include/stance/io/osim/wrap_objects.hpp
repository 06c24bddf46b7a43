#pragma once
/// The wrap objects of an OpenSim model file: every <WrapObjectSet><objects> of the ground and of the
/// bodies, in all the layouts OpenSim writes —
/// - Version 20302 (2.x) and 30000 (3.x): in each <Body> of the <BodySet> (the body that nests its
///   joint), ground being one of those bodies;
/// - 30516 (4.0-beta) and 40000 (4.x): in each <Body> of the <BodySet> and in <Ground>.
/// Each WrapCylinder, WrapSphere, WrapEllipsoid and WrapTorus becomes a `muscle::WrapObject` (pose
/// from <xyz_body_rotation> and <translation>, <active>, <quadrant>, the shape's sizes, with
/// OpenSim's defaults for what the file leaves out: rotation and translation 0, active, quadrant
/// "all", radius and length 1 m); any other element (WrapCylinderObst, …) is listed in `skipped`
/// and refused only when a path wraps over it (`resolve_path_wraps`).

#include "stance/io/detail/osim_xml.hpp"
#include "stance/io/file_error.hpp"
#include "stance/io/osim/report.hpp"
#include "stance/model/model.hpp"
#include "stance/muscle/path.hpp"
#include "stance/muscle/wrap_ellipsoid.hpp"
#include "stance/muscle/wrap_object.hpp"

#include <pugixml.hpp>

#include <map>
#include <string>
#include <vector>

namespace stance::io {

/// A model's wrap objects as read from its file.
struct OsimWrapObjects {
  std::string file;                                 ///< the file, for messages
  std::vector<muscle::WrapObject<double>> objects;  ///< ground's first, then the bodies' in file order
  /// Elements of a <WrapObjectSet> that are not one of the four shapes, with their lines.
  std::vector<SkippedElement> skipped;

  /// The index of the object called `name` in `objects`, or −1.
  int index_of(const std::string& name) const {
    for (std::size_t i = 0; i < objects.size(); ++i)
      if (objects[i].name == name) return static_cast<int>(i);
    return -1;
  }
};

namespace detail::osim {

/// Reads one wrap object element of kind `kind` on body `body`.
inline muscle::WrapObject<double> read_wrap_object(const TextReader& text, const pugi::xml_node& e, muscle::WrapKind kind,
                                                   const std::string& body) {
  muscle::WrapObject<double> o;
  o.name = e.attribute("name").value();
  o.kind = kind;
  o.body = body;
  o.line = text.at(e).line;
  const std::string owner =
      std::string(muscle::wrap_kind_name(kind)) + " " + single_quoted(o.name) + " on body " + single_quoted(body);
  if (o.name.empty()) fail_at(text.at(e), muscle::wrap_kind_name(kind), " on body ", single_quoted(body), " has no name");
  o.X_BW = Transform<double>(body_fixed_xyz_rotation<double>(text.vec3_or(e, "xyz_body_rotation", owner)),
                             text.vec3_or(e, "translation", owner));
  o.active = text.boolean_or(e, "active", owner, true);
  if (const pugi::xml_node q = text.property(e, "quadrant")) {
    const std::string name = trim(element_text(q));
    if (!muscle::WrapQuadrant::parse(name, o.quadrant))
      fail_at(text.at(q), owner, ": <quadrant> is '", name, "', expected all, x, +x, -x, y, +y, -y, z, +z or -z");
  }
  const auto positive = [&](const char* name, double fallback) {
    const pugi::xml_node p = text.property(e, name);
    const double v = p ? text.scalar(p, owner) : fallback;
    if (!(v > 0.0)) fail_at(text.at(p ? p : e), owner, ": <", name, "> is ", v, ", must be positive");
    return v;
  };
  switch (kind) {
    case muscle::WrapKind::Cylinder:
      o.radius = positive("radius", 1.0);
      o.length = positive("length", 1.0);
      break;
    case muscle::WrapKind::Sphere: o.radius = positive("radius", 1.0); break;
    case muscle::WrapKind::Torus:
      o.radius = positive("inner_radius", 0.01);
      o.outer_radius = positive("outer_radius", 0.05);
      if (!(o.outer_radius > o.radius)) {
        const pugi::xml_node p = text.property(e, "outer_radius");
        fail_at(text.at(p ? p : e), owner, ": <outer_radius> ", o.outer_radius, " must exceed <inner_radius> ", o.radius);
      }
      break;
    case muscle::WrapKind::Ellipsoid: {
      const pugi::xml_node d = text.property(e, "dimensions");
      o.dimensions = d ? text.vec3(d, owner) : Eigen::Vector3d(-1.0, -1.0, -1.0);
      if (!(o.dimensions.minCoeff() > 0.0)) fail_at(text.at(d ? d : e), owner, ": <dimensions> must be three positive semi-axes");
      break;
    }
  }
  return o;
}

/// Appends the objects of one <WrapObjectSet> on `body`.
inline void read_wrap_object_set(const TextReader& text, const pugi::xml_node& set, const std::string& body,
                                 const std::string& where, OsimWrapObjects& out, std::map<std::string, int>& lines) {
  for (const pugi::xml_node& e : child_elements(child(set, "objects"))) {
    const std::string kind = e.name();
    muscle::WrapKind k;
    if (kind == "WrapCylinder") {
      k = muscle::WrapKind::Cylinder;
    } else if (kind == "WrapSphere") {
      k = muscle::WrapKind::Sphere;
    } else if (kind == "WrapEllipsoid") {
      k = muscle::WrapKind::Ellipsoid;
    } else if (kind == "WrapTorus") {
      k = muscle::WrapKind::Torus;
    } else {
      out.skipped.push_back(SkippedElement{kind, e.attribute("name").value(), where, text.at(e).line});
      continue;
    }
    muscle::WrapObject<double> o = read_wrap_object(text, e, k, body);
    const auto [it, fresh] = lines.emplace(o.name, o.line);
    if (!fresh)
      fail_at(text.at(e), "duplicate wrap object name ", single_quoted(o.name), " (first at line ", it->second,
              "): a PathWrap could not tell them apart");
    out.objects.push_back(std::move(o));
  }
}

/// Every wrap object of the model element `model_el` (see the header comment for the layouts).
inline OsimWrapObjects read_wrap_objects(const TextReader& text, const pugi::xml_node& model_el) {
  OsimWrapObjects out;
  out.file = text.file().path();
  std::map<std::string, int> lines;
  if (const pugi::xml_node ground = child(model_el, "Ground"))
    read_wrap_object_set(text, child(ground, "WrapObjectSet"), "ground", "Ground/WrapObjectSet", out, lines);
  for (const pugi::xml_node& body : child(child(model_el, "BodySet"), "objects").children("Body")) {
    const std::string name = body.attribute("name").value();
    read_wrap_object_set(text, child(body, "WrapObjectSet"), name, "BodySet/" + name + "/WrapObjectSet", out, lines);
  }
  return out;
}

}  // namespace detail::osim

/// The wrap objects of the OpenSim model file at `path`.
/// @throws FileError (file:line:column) for a file that cannot be read or is not XML, an object
///         without a name, two objects of one name, a <quadrant> that is not one of OpenSim's, a
///         radius, length, torus radius or ellipsoid semi-axis that is not positive, a torus whose
///         outer radius does not exceed its inner one, or text that is not a number where one is
///         needed.
inline OsimWrapObjects read_wrap_objects(const std::string& path) {
  const detail::osim::XmlFile file(path);
  detail::osim::TextReader text(file);
  const pugi::xml_node model_el = detail::osim::child(file.root(), "Model");
  if (!model_el) fail_at(file.at(file.root()), "no <Model> element");
  text.use_defaults(detail::osim::child(model_el, "defaults"));
  return detail::osim::read_wrap_objects(text, model_el);
}

/// Sets each object's body index from its body's name in `model` (the name stance's reader gives it:
/// the file's, and "ground" for ground).
/// @throws FileError at the object's line when the model has no such body.
template <class S> void resolve_wrap_bodies(OsimWrapObjects& set, const Model<S>& model) {
  for (muscle::WrapObject<double>& o : set.objects) {
    int index = -1;
    for (int b = 0; b < model.num_bodies(); ++b)
      if (model.body(b).name == o.body) index = b;
    if (index < 0)
      fail_at(FileLocation{set.file, o.line, 0}, muscle::wrap_kind_name(o.kind), " ", detail::osim::single_quoted(o.name),
              ": the model has no body ", detail::osim::single_quoted(o.body));
    o.body_index = index;
  }
}

/// Resolves the wrap object of each PathWrap of `muscle`'s path (PathWrap::wrap_object).
/// @throws FileError at the PathWrap's line naming the muscle and the object when no wrap object has
///         that name or when a PathWrap over an ellipsoid has a <method> other than OpenSim's
///         (hybrid, midpoint, axial; muscle/wrap_ellipsoid.hpp), and at the object's line when it is
///         of a kind stance cannot wrap over (listed in `skipped`).
inline void resolve_path_wraps(const OsimWrapObjects& set, const std::string& muscle, muscle::GeometryPath& path) {
  using detail::osim::single_quoted;
  for (muscle::PathWrap& pw : path.wraps) {
    const int index = set.index_of(pw.wrap_object_name);
    if (index < 0) {
      for (const SkippedElement& s : set.skipped)
        if (s.name == pw.wrap_object_name)
          fail_at(FileLocation{set.file, s.line, 0}, "muscle ", single_quoted(muscle), " wraps over ", s.kind, " ",
                  single_quoted(s.name), " (PathWrap at line ", pw.line, "), a kind stance does not support");
      fail_at(FileLocation{set.file, pw.line, 0}, "muscle ", single_quoted(muscle), ": PathWrap names wrap object ",
              single_quoted(pw.wrap_object_name), ", which no body of the model has");
    }
    const muscle::WrapObject<double>& o = set.objects[static_cast<std::size_t>(index)];
    muscle::EllipsoidMethod method;
    if (o.kind == muscle::WrapKind::Ellipsoid && !muscle::parse_ellipsoid_method(pw.method, method))
      fail_at(FileLocation{set.file, pw.line, 0}, "muscle ", single_quoted(muscle), ": PathWrap over WrapEllipsoid ",
              single_quoted(o.name), " has <method> ", single_quoted(pw.method), ", expected hybrid, midpoint or axial");
    pw.wrap_object = index;
  }
}

}  // namespace stance::io
