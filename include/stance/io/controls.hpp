#pragma once
/// OpenSim `ControlSet` XML files (CMC's `*_controls.xml`, hand-written control files): one
/// `ControlLinear` per actuator, its control values given at nodes in time.
///
/// How OpenSim's ControlLinear::getControlValue evaluates the nodes (t_0 < t_1 < … < t_n), which
/// `ControlLinear::value` reproduces:
/// - between nodes, `use_steps = false`: linear interpolation;
/// - between nodes, `use_steps = true`: piecewise constant, the value of the **later** node holds on
///   (t_i, t_{i+1}], so x(t) = x_{i+1} for t_i < t ≤ t_{i+1}, and x(t_i) = x_i exactly at a node;
/// - before the first node or after the last: with `extrapolate` and linear interpolation, the line
///   through the first two (last two) nodes is extended; otherwise (no `extrapolate`, or steps) the
///   first (last) node's value holds; one node gives its value at every time.
/// Controls are matched to actuators as OpenSim's ControlSetController does: the control named exactly
/// like the actuator, else the one named `<actuator>.excitation` (CMC's naming).
///
/// What is not used by stance but kept, not dropped: `is_model_control`, `filter_on` with `kp`, `kv`
/// (CMC's PD follower), `default_min`/`default_max` and the `min_nodes`/`max_nodes` bounds.

#include "stance/io/detail/xml.hpp"
#include "stance/io/file_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace stance::io {

struct ControlLinear {
  /// As written, e.g. "soleus_r.excitation" or "Torq1".
  std::string name;
  /// `name` without a trailing ".excitation": the actuator the control drives.
  std::string actuator;
  bool use_steps = false;
  bool extrapolate = true;
  bool is_model_control = true;
  bool filter_on = false;
  double kp = 100.0, kv = 20.0;
  double default_min = 0.02, default_max = 1.0;
  /// Node times (s, strictly increasing) and values of `<x_nodes>`.
  std::vector<double> t, x;
  /// `<min_nodes>` and `<max_nodes>` (bounds CMC used), times and values; often empty.
  std::vector<double> min_t, min_x, max_t, max_x;
  /// Where the `<ControlLinear>` element starts in the file.
  int line = 0;
  int column = 0;

  /// The control at `time` (s), as OpenSim evaluates it (see the top of this header).
  /// @throws std::invalid_argument for a time that is not finite, a control without nodes, or node
  ///         lists `t` and `x` of different sizes.
  double value(double time) const {
    if (!std::isfinite(time))
      throw std::invalid_argument("ControlLinear '" + name + "': time " + std::to_string(time) + " is not finite");
    if (t.empty()) throw std::invalid_argument("ControlLinear '" + name + "' has no nodes");
    if (t.size() != x.size())
      throw std::invalid_argument("ControlLinear '" + name + "': " + std::to_string(t.size()) + " node times but " +
                                  std::to_string(x.size()) + " values");
    const std::size_t n = t.size();
    const bool linear_ends = extrapolate && !use_steps && n >= 2;
    if (time == t.back()) return x.back();  // exact, where the extrapolating line could round
    if (time < t.front()) return linear_ends ? line_through(0, time) : x.front();
    if (time >= t.back()) return linear_ends ? line_through(n - 2, time) : x.back();
    // i: the last node at or before `time`; here 0 ≤ i ≤ n − 2.
    const std::size_t i =
        static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
    if (use_steps) return time == t[i] ? x[i] : x[i + 1];
    return line_through(i, time);
  }

 private:
  double line_through(std::size_t i, double time) const {
    const double dt = t[i + 1] - t[i];
    return x[i] + (x[i + 1] - x[i]) * (time - t[i]) / dt;
  }
};

struct ControlSet {
  std::string file;
  std::string name;
  /// In file order.
  std::vector<ControlLinear> controls;

  /// The control of `actuator`: the one named exactly so, else `<actuator>.excitation`; nullptr if none.
  const ControlLinear* try_find(const std::string& actuator) const {
    for (const ControlLinear& c : controls)
      if (c.name == actuator) return &c;
    const std::string excitation = actuator + ".excitation";
    for (const ControlLinear& c : controls)
      if (c.name == excitation) return &c;
    return nullptr;
  }

  /// As `try_find`.
  /// @throws FileError naming the file and the actuator when there is no such control.
  const ControlLinear& find(const std::string& actuator) const {
    if (const ControlLinear* c = try_find(actuator)) return *c;
    fail_at(FileLocation{file}, "no control for actuator '", actuator, "' (looked for '", actuator, "' and '",
            actuator, ".excitation' among ", controls.size(), " controls)");
  }
};

namespace detail::xml {

/// Reads the `<ControlLinearNode>`s of a node list into (t, x), checking the times increase.
inline void read_control_nodes(const XmlFile& file, const pugi::xml_node& list, std::vector<double>& t,
                               std::vector<double>& x) {
  for (const pugi::xml_node& node : element_children(list)) {
    if (std::string_view(node.name()) != "ControlLinearNode")
      fail_at(file.where(node), "unexpected <", node.name(), "> in <", list.name(), "> of ",
              describe(list.parent()), ": expected <ControlLinearNode>");
    const pugi::xml_node te = unique_child(file, node, "t");
    const pugi::xml_node ve = unique_child(file, node, "value");
    if (!te) fail_at(file.where(node), "<ControlLinearNode> of ", describe(list.parent()), " has no <t>");
    if (!ve) fail_at(file.where(node), "<ControlLinearNode> of ", describe(list.parent()), " has no <value>");
    const double time = parse_finite(file, te);
    const double value = parse_finite(file, ve);
    if (!t.empty() && !(time > t.back()))
      fail_at(file.where(te), "<", list.name(), "> of ", describe(list.parent()), ": node time ", time,
              " s is not after the previous node's ", t.back(), " s (times must increase strictly)");
    t.push_back(time);
    x.push_back(value);
  }
}

inline ControlLinear read_control_linear(const XmlFile& file, const Defaults& defaults,
                                         const pugi::xml_node& e) {
  ControlLinear c;
  const FileLocation at = file.where(e);
  c.line = at.line;
  c.column = at.column;
  c.name = name_of(e);
  if (c.name.empty()) fail_at(at, "<ControlLinear> without a name");
  const std::string suffix = ".excitation";
  c.actuator = c.name;
  if (c.actuator.size() > suffix.size() &&
      c.actuator.compare(c.actuator.size() - suffix.size(), suffix.size(), suffix) == 0)
    c.actuator.erase(c.actuator.size() - suffix.size());
  c.use_steps = read_bool(file, defaults, e, "use_steps", c.use_steps);
  c.extrapolate = read_bool(file, defaults, e, "extrapolate", c.extrapolate);
  c.is_model_control = read_bool(file, defaults, e, "is_model_control", c.is_model_control);
  c.filter_on = read_bool(file, defaults, e, "filter_on", c.filter_on);
  c.kp = read_finite(file, defaults, e, "kp", c.kp);
  c.kv = read_finite(file, defaults, e, "kv", c.kv);
  c.default_min = read_double(file, defaults, e, "default_min", c.default_min);
  c.default_max = read_double(file, defaults, e, "default_max", c.default_max);
  // OpenSim 1.x called the node list <nodes>.
  pugi::xml_node nodes = unique_child(file, e, "x_nodes");
  if (!nodes) nodes = unique_child(file, e, "nodes");
  read_control_nodes(file, nodes, c.t, c.x);
  read_control_nodes(file, unique_child(file, e, "min_nodes"), c.min_t, c.min_x);
  read_control_nodes(file, unique_child(file, e, "max_nodes"), c.max_t, c.max_x);
  if (c.t.empty())
    fail_at(at, describe(e), " has no <x_nodes>: its value would be undefined (NaN in OpenSim)");
  return c;
}

}  // namespace detail::xml

/// Reads a ControlSet XML file (with or without the `<OpenSimDocument>` wrapper).
/// @throws FileError at file:line:column for unreadable or malformed XML, a top object that is not a
///         `<ControlSet>`, a control kind other than `<ControlLinear>`, a control without a name or
///         without nodes, a node without `<t>` or `<value>`, a non-numeric or non-finite time or value,
///         node times that do not increase strictly, a repeated element, and two controls of one name.
inline ControlSet read_controls(const std::string& path);

/// Reads the text of a ControlSet XML file held in memory; `read_controls` reads a file through it.
/// `path` is what messages and `ControlSet::file` call the text.
/// @throws FileError as `read_controls`, except for the file's own opening and reading.
inline ControlSet read_controls_text(std::string_view text, const std::string& path);

namespace detail::xml {

inline ControlSet read_controls(const XmlFile& file) {
  const std::string& path = file.path();
  const pugi::xml_node root = file.data_root();
  if (std::string_view(root.name()) != "ControlSet")
    fail_at(file.where(root), "expected a <ControlSet> document, found <", root.name(), ">");
  const detail::xml::Defaults defaults(file);
  ControlSet out;
  out.file = path;
  out.name = detail::xml::name_of(root);
  for (const pugi::xml_node& e : detail::xml::element_children(detail::xml::unique_child(file, root, "objects"))) {
    if (std::string_view(e.name()) != "ControlLinear")
      fail_at(file.where(e), "unsupported control ", detail::xml::describe(e), ": only <ControlLinear> is supported");
    ControlLinear c = detail::xml::read_control_linear(file, defaults, e);
    for (const ControlLinear& other : out.controls)
      if (other.name == c.name)
        fail_at(file.where(e), "a second control named '", c.name, "' (the first is at line ", other.line, ")");
    out.controls.push_back(std::move(c));
  }
  return out;
}

}  // namespace detail::xml

inline ControlSet read_controls(const std::string& path) {
  return detail::xml::read_controls(detail::xml::XmlFile(path));
}

inline ControlSet read_controls_text(std::string_view text, const std::string& path) {
  return detail::xml::read_controls(detail::xml::XmlFile(detail::xml::FromText{}, path, std::string(text)));
}

}  // namespace stance::io
