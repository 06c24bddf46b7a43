#pragma once
/// Shared pugixml helpers (namespace `stance::io::detail::xml`) for the readers of OpenSim XML files (ExternalLoads, ControlSet, ForceSet,
/// AnalyzeTool setups): loading a file so that every node can be located as `file:line:column`, and
/// reading numbers, vectors, booleans and name lists from child elements, each failure a
/// `stance::io::FileError` that names the file, the line, the element and the offending text.
///
/// OpenSim conventions handled here, once for every reader:
/// - values are often padded with spaces (`<t>   0.73 </t>`), so text is trimmed;
/// - infinities are written `inf`, `Inf`, `infinity` or `-infinity`, in any case;
/// - the `<defaults>` element of the document's top object gives, per object kind, the values of the
///   properties an object of that kind leaves out (OpenSim registers those default objects while it
///   reads the file); only the current kind names are looked up, as in OpenSim;
/// - file names are relative to the folder of the XML file that names them, and `Unassigned` means
///   "no file".

#include "stance/io/file_error.hpp"

#include <Eigen/Core>
#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace stance::io::detail::xml {

/// OpenSim treats a document without an `<OpenSimDocument Version=…>` wrapper as this (1.x) version.
inline constexpr int kLegacyDocumentVersion = 10500;

inline std::string trim(std::string_view s) {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Splits on white space.
inline std::vector<std::string> words(std::string_view s) {
  std::vector<std::string> out;
  std::istringstream in{std::string(s)};
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// Parses one number as OpenSim writes them (locale-independent): a plain decimal, an optional leading
/// '+', or an infinity in any spelling. NaN and anything with trailing characters are rejected.
inline std::optional<double> to_double(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty() || token.front() == '+') return std::nullopt;
  double value = 0.0;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  // Out-of-range literals (1e999, 1e-999) are rejected rather than guessed at.
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || end != last || std::isnan(value)) return std::nullopt;
  return value;
}

/// Selects the `XmlFile` constructor that parses bytes held in memory.
struct FromText {};

/// An XML file loaded with pugixml, with the line starts kept so that any node can be located.
class XmlFile {
 public:
  /// @throws FileError (no line) when the file cannot be read, or at the line:column pugixml reports
  ///         for malformed XML.
  explicit XmlFile(std::string path) : path_(std::move(path)) {
    std::error_code ec;
    if (std::filesystem::is_directory(path_, ec)) fail_at(FileLocation{path_}, "is a directory, not an XML file");
    std::ifstream in(path_, std::ios::binary);
    if (!in) fail_at(FileLocation{path_}, "cannot open the file");
    buffer_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) fail_at(FileLocation{path_}, "cannot read the file");
    parse();
  }
  /// The XML document `text`, read from memory; `path` names it in messages and is the folder that
  /// relative file names in it are relative to.
  /// @throws FileError at the line:column pugixml reports for malformed XML.
  XmlFile(FromText, std::string path, std::string text) : path_(std::move(path)), buffer_(std::move(text)) { parse(); }
  XmlFile(const XmlFile&) = delete;
  XmlFile& operator=(const XmlFile&) = delete;

  const std::string& path() const { return path_; }
  /// The folder that relative file names in this file are relative to.
  std::filesystem::path folder() const { return std::filesystem::path(path_).parent_path(); }
  /// The `Version` of `<OpenSimDocument>`, or `kLegacyDocumentVersion` without the wrapper.
  int version() const { return version_; }
  /// The top object: the first element inside `<OpenSimDocument>`, or the root element.
  pugi::xml_node data_root() const { return data_root_; }

  /// Where `node` starts (the '<' of an element), or the file alone when pugixml cannot tell.
  FileLocation where(const pugi::xml_node& node) const {
    const std::ptrdiff_t offset = node.offset_debug();
    if (offset < 0) return FileLocation{path_};
    std::size_t o = static_cast<std::size_t>(offset);
    // pugixml points at an element's name; step back to its '<'.
    if (node.type() == pugi::node_element && o > 0 && o <= buffer_.size() && buffer_[o - 1] == '<') --o;
    return at_offset(static_cast<std::ptrdiff_t>(o));
  }

 private:
  /// Parses `buffer_`, finds the version and the top object.
  void parse() {
    line_starts_.push_back(0);
    for (std::size_t i = 0; i < buffer_.size(); ++i)
      if (buffer_[i] == '\n') line_starts_.push_back(i + 1);
    const pugi::xml_parse_result result =
        document_.load_buffer(buffer_.data(), buffer_.size(), pugi::parse_default, pugi::encoding_auto);
    if (!result) fail_at(at_offset(result.offset), "malformed XML: ", result.description());
    const pugi::xml_node root = document_.document_element();
    if (std::string_view(root.name()) == "OpenSimDocument") {
      const pugi::xml_attribute version = root.attribute("Version");
      const std::optional<double> v = to_double(trim(version.value()));
      if (!version || !v || *v != std::floor(*v) || *v <= 0 || *v > 1e9)
        fail_at(where(root), "<OpenSimDocument> has no valid Version attribute (\"", version.value(), "\")");
      version_ = static_cast<int>(*v);
      data_root_ = root.first_child();
      while (data_root_ && data_root_.type() != pugi::node_element) data_root_ = data_root_.next_sibling();
      if (!data_root_) fail_at(where(root), "<OpenSimDocument> contains no object");
    } else {
      version_ = kLegacyDocumentVersion;
      data_root_ = root;
    }
  }

  FileLocation at_offset(std::ptrdiff_t offset) const {
    if (offset < 0) return FileLocation{path_};
    const std::size_t o = std::min(static_cast<std::size_t>(offset), buffer_.size());
    const auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), o);
    const std::size_t line = static_cast<std::size_t>(std::distance(line_starts_.begin(), it));
    const std::size_t column = o - line_starts_[line - 1] + 1;
    return FileLocation{path_, static_cast<int>(line), static_cast<int>(column)};
  }

  std::string path_;
  std::string buffer_;
  std::vector<std::size_t> line_starts_;
  pugi::xml_document document_;
  pugi::xml_node data_root_;
  int version_ = kLegacyDocumentVersion;
};

/// How messages name an element: `<ControlLinear> 'soleus_r.excitation'`; an element without a name
/// is followed by its parents up to the first named one (`<ControlLinearNode> in <x_nodes> in
/// <ControlLinear> 'a'`).
inline std::string describe(const pugi::xml_node& element) {
  std::string out = std::string("<") + element.name() + ">";
  const std::string name = trim(element.attribute("name").value());
  if (!name.empty()) return out + " '" + name + "'";
  const pugi::xml_node parent = element.parent();
  if (parent && parent.type() == pugi::node_element) out += " in " + describe(parent);
  return out;
}

inline std::string name_of(const pugi::xml_node& object) { return trim(object.attribute("name").value()); }

/// The trimmed text of an element (its character data and CDATA, comments skipped).
inline std::string text_of(const pugi::xml_node& element) {
  std::string out;
  for (const pugi::xml_node& c : element.children())
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) out += c.value();
  return trim(out);
}

/// The child element `name` of `parent`, or a null node.
/// @throws FileError at the second occurrence when the element is repeated: OpenSim would read one of
///         them, and silently ignoring the other is not acceptable.
inline pugi::xml_node unique_child(const XmlFile& file, const pugi::xml_node& parent, const char* name) {
  const pugi::xml_node first = parent.child(name);
  if (!first) return first;
  const pugi::xml_node second = first.next_sibling(name);
  if (second) fail_at(file.where(second), "<", name, "> appears twice in ", describe(parent));
  return first;
}

/// The element children of `parent`, in file order.
inline std::vector<pugi::xml_node> element_children(const pugi::xml_node& parent) {
  std::vector<pugi::xml_node> out;
  for (const pugi::xml_node& c : parent.children())
    if (c.type() == pugi::node_element) out.push_back(c);
  return out;
}

/// @throws FileError naming the element, its object and the text when it is not one number.
inline double parse_double(const XmlFile& file, const pugi::xml_node& element) {
  const std::string text = text_of(element);
  const std::optional<double> v = to_double(text);
  if (!v)
    fail_at(file.where(element), "<", element.name(), "> of ", describe(element.parent()), ": '", text,
            "' is not a number");
  return *v;
}

/// Like `parse_double`, and also rejects infinities.
inline double parse_finite(const XmlFile& file, const pugi::xml_node& element) {
  const double v = parse_double(file, element);
  if (!std::isfinite(v))
    fail_at(file.where(element), "<", element.name(), "> of ", describe(element.parent()), ": '", text_of(element),
            "' is not finite");
  return v;
}

/// @throws FileError unless the text is a whole number in [min, max].
inline int parse_int(const XmlFile& file, const pugi::xml_node& element, int min = std::numeric_limits<int>::min(),
                     int max = std::numeric_limits<int>::max()) {
  const std::string text = text_of(element);
  const std::optional<double> v = to_double(text);
  if (!v || !std::isfinite(*v) || *v != std::floor(*v) || *v < min || *v > max)
    fail_at(file.where(element), "<", element.name(), "> of ", describe(element.parent()), ": '", text,
            "' is not a whole number in [", min, ", ", max, "]");
  return static_cast<int>(*v);
}

/// Three finite numbers separated by white space.
inline Eigen::Vector3d parse_vec3(const XmlFile& file, const pugi::xml_node& element) {
  const std::string text = text_of(element);
  const std::vector<std::string> w = words(text);
  Eigen::Vector3d out;
  bool ok = w.size() == 3;
  for (std::size_t i = 0; ok && i < 3; ++i) {
    const std::optional<double> v = to_double(w[i]);
    ok = v && std::isfinite(*v);
    if (ok) out(static_cast<Eigen::Index>(i)) = *v;
  }
  if (!ok)
    fail_at(file.where(element), "<", element.name(), "> of ", describe(element.parent()), ": '", text,
            "' is not three finite numbers");
  return out;
}

/// `true`/`false` (any case), as OpenSim writes them; `1`/`0` are accepted too.
inline bool parse_bool(const XmlFile& file, const pugi::xml_node& element) {
  const std::string text = lower(text_of(element));
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  fail_at(file.where(element), "<", element.name(), "> of ", describe(element.parent()), ": '", text_of(element),
          "' is not true or false");
}

/// A file name as OpenSim stores it: empty or `Unassigned` means none (returned empty); otherwise
/// the name relative to the folder of `file`, made absolute-or-relative exactly as `file`'s path is.
inline std::string resolve_path(const XmlFile& file, const std::string& value) {
  if (value.empty() || value == "Unassigned") return std::string();
  const std::filesystem::path p(value);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (file.folder() / p).lexically_normal().string();
}

/// A body or frame name as written by any OpenSim version, reduced to the body's name: 4.x writes
/// component paths (`/bodyset/calcn_r`, `../bodyset/calcn_r`, `/ground`), older versions bare names.
inline std::string body_name(const std::string& written) {
  std::string s = trim(written);
  for (bool again = true; again;) {
    again = false;
    for (const char* prefix : {"../", "./", "/"}) {
      const std::size_t n = std::char_traits<char>::length(prefix);
      if (s.compare(0, n, prefix) == 0) {
        s.erase(0, n);
        again = true;
      }
    }
  }
  if (s.compare(0, 8, "bodyset/") == 0) s.erase(0, 8);
  return s;
}

/// The `<defaults>` objects of a document's top object, by kind (element name), as OpenSim uses them:
/// a property an object leaves out takes the value of the default object of its kind, if that has
/// one, and the class default otherwise.
class Defaults {
 public:
  explicit Defaults(const XmlFile& file) {
    const pugi::xml_node defaults = unique_child(file, file.data_root(), "defaults");
    for (const pugi::xml_node& d : element_children(defaults))
      by_kind_.emplace(d.name(), d);  // the first of a kind wins, as in OpenSim
  }
  /// The element `property` of `object`, or of the default object of `object`'s kind, or null.
  pugi::xml_node property(const XmlFile& file, const pugi::xml_node& object, const char* property) const {
    const pugi::xml_node own = unique_child(file, object, property);
    if (own) return own;
    return of_kind(file, object.name(), property);
  }
  /// The element `property` of the default object of `kind`, or null.
  pugi::xml_node of_kind(const XmlFile& file, const std::string& kind, const char* property) const {
    const auto it = by_kind_.find(kind);
    if (it == by_kind_.end()) return pugi::xml_node();
    return unique_child(file, it->second, property);
  }

 private:
  std::map<std::string, pugi::xml_node> by_kind_;
};

/// Readers of an optional property with a class default, through `Defaults`.
inline double read_double(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                          const char* property, double fallback) {
  const pugi::xml_node e = defaults.property(file, object, property);
  return e ? parse_double(file, e) : fallback;
}
inline double read_finite(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                          const char* property, double fallback) {
  const pugi::xml_node e = defaults.property(file, object, property);
  return e ? parse_finite(file, e) : fallback;
}
inline bool read_bool(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                      const char* property, bool fallback) {
  const pugi::xml_node e = defaults.property(file, object, property);
  return e ? parse_bool(file, e) : fallback;
}
inline Eigen::Vector3d read_vec3(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                                 const char* property, const Eigen::Vector3d& fallback) {
  const pugi::xml_node e = defaults.property(file, object, property);
  return e ? parse_vec3(file, e) : fallback;
}
inline std::string read_string(const XmlFile& file, const Defaults& defaults, const pugi::xml_node& object,
                               const char* property, const std::string& fallback = std::string()) {
  const pugi::xml_node e = defaults.property(file, object, property);
  return e ? text_of(e) : fallback;
}

}  // namespace stance::io::detail::xml
