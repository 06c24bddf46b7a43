#pragma once
/// Internals of the .osim reader: an XML document that remembers where each element came from
/// (pugixml reports byte offsets; this turns them into `file:line:column`), and the strict text
/// conversions (numbers, vectors, booleans) whose failures name the element, its owner and the line.

#include "stance/io/file_error.hpp"

#include <pugixml.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace stance::io::detail::osim {

/// `s` in single quotes, as messages quote names from a file.
inline std::string single_quoted(const std::string& s) { return "'" + s + "'"; }

/// A parsed XML file. Element positions come from pugixml's `offset_debug()`, which counts bytes in
/// the parse buffer; with in-place parsing of UTF-8 text every node keeps the offset it has in the
/// file (end-of-line and entity conversion only shorten the text node being converted), so a table
/// of line starts built from the raw bytes maps them to lines and columns.
class XmlFile {
 public:
  /// @throws FileError (no line) if the file cannot be read, or (with line:column) if it is not
  ///         well-formed XML.
  explicit XmlFile(std::string path) : path_(std::move(path)) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) fail_at(FileLocation{path_, 0, 0}, "cannot open file: ", std::strerror(errno));
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) fail_at(FileLocation{path_, 0, 0}, "cannot read file");
    parse(bytes);
  }
  /// The XML document `text`, read from memory; `path` names it in messages.
  /// @throws FileError (with line:column) if it is not well-formed XML.
  XmlFile(std::string path, std::string_view text) : path_(std::move(path)) { parse(text); }
  XmlFile(const XmlFile&) = delete;
  XmlFile& operator=(const XmlFile&) = delete;

  const std::string& path() const { return path_; }
  pugi::xml_node root() const { return doc_.document_element(); }

  /// Location of a byte offset of the file (line and column count from 1).
  FileLocation at_offset(std::ptrdiff_t offset) const {
    if (offset < 0) return FileLocation{path_, 0, 0};
    const auto off = static_cast<std::size_t>(offset);
    const auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), off);
    const auto line = static_cast<std::size_t>(it - line_starts_.begin());  // >= 1: line_starts_[0] = 0
    return FileLocation{path_, static_cast<int>(line), static_cast<int>(off - line_starts_[line - 1] + 1)};
  }

  /// Location of a node: for an element, the column of its '<'.
  FileLocation at(const pugi::xml_node& node) const {
    std::ptrdiff_t offset = node ? node.offset_debug() : -1;
    if (offset > 0 && node.type() == pugi::node_element) --offset;  // offset_debug points at the name
    return at_offset(offset);
  }

 private:
  void parse(std::string_view bytes) {
    line_starts_.push_back(0);
    for (std::size_t i = 0; i < bytes.size(); ++i)
      if (bytes[i] == '\n') line_starts_.push_back(i + 1);
    const pugi::xml_parse_result result =
        doc_.load_buffer(bytes.data(), bytes.size(), pugi::parse_default, pugi::encoding_utf8);
    if (!result) fail_at(at_offset(result.offset), "malformed XML: ", result.description());
  }

  std::string path_;
  std::vector<std::size_t> line_starts_;
  pugi::xml_document doc_;
};

inline std::string trim(const std::string& s) {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string token; in >> token;) out.push_back(token);
  return out;
}

/// The text of an element: its text and CDATA children, concatenated (comments are skipped).
inline std::string element_text(const pugi::xml_node& element) {
  std::string out;
  for (const pugi::xml_node& child : element.children())
    if (child.type() == pugi::node_pcdata || child.type() == pugi::node_cdata) out += child.value();
  return out;
}

/// The first child element named `name`, or a null node.
inline pugi::xml_node child(const pugi::xml_node& parent, const char* name) { return parent.child(name); }

/// The element children of `parent`, in file order.
inline std::vector<pugi::xml_node> child_elements(const pugi::xml_node& parent) {
  std::vector<pugi::xml_node> out;
  for (const pugi::xml_node& c : parent.children())
    if (c.type() == pugi::node_element) out.push_back(c);
  return out;
}

/// The `name` attribute of an element ("" if none).
inline std::string name_of(const pugi::xml_node& element) { return element.attribute("name").value(); }

/// Parses a whole token as a double, in the C locale whatever the global locale: an optional sign,
/// decimal or exponent notation, "inf"/"infinity"/"nan" (any case).
inline bool parse_double(const std::string& token, double& out) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end) return false;
  const std::from_chars_result r = std::from_chars(begin, end, out);
  return r.ec == std::errc() && r.ptr == end;
}

/// Converts the text of elements, throwing a `FileError` at the element that names its owner (e.g.
/// "body 'pelvis'"), the element and the offending text. Properties are looked up as OpenSim does
/// with a document's <defaults>: a property an object leaves out is taken from the default object of
/// its kind (element name), if there is one.
class TextReader {
 public:
  explicit TextReader(const XmlFile& file) : file_(file) {}

  /// Registers the default objects (the children of <defaults>); the first of a kind counts.
  void use_defaults(const pugi::xml_node& defaults) {
    for (const pugi::xml_node& d : child_elements(defaults)) defaults_.emplace(d.name(), d);
  }

  /// The child `name` of `object`, else of the default object of `object`'s kind, else null.
  pugi::xml_node property(const pugi::xml_node& object, const char* name) const {
    if (const pugi::xml_node own = child(object, name)) return own;
    const auto it = defaults_.find(object.name());
    return it == defaults_.end() ? pugi::xml_node() : child(it->second, name);
  }

  const XmlFile& file() const { return file_; }
  FileLocation at(const pugi::xml_node& node) const { return file_.at(node); }

  /// All whitespace-separated numbers of an element. NaN is rejected; ±infinity only when allowed.
  std::vector<double> numbers(const pugi::xml_node& element, const std::string& owner,
                              bool allow_infinite = false) const {
    std::vector<double> out;
    for (const std::string& token : split_ws(element_text(element))) {
      double value = 0.0;
      if (!parse_double(token, value))
        fail_at(at(element), owner, ": <", element.name(), "> has '", token, "', which is not a number");
      if (std::isnan(value) || (!allow_infinite && std::isinf(value)))
        fail_at(at(element), owner, ": <", element.name(), "> has '", token, "', which is not a finite number");
      out.push_back(value);
    }
    return out;
  }

  /// Exactly `count` numbers.
  std::vector<double> numbers(const pugi::xml_node& element, const std::string& owner, std::size_t count,
                              bool allow_infinite = false) const {
    std::vector<double> out = numbers(element, owner, allow_infinite);
    if (out.size() != count)
      fail_at(at(element), owner, ": <", element.name(), "> needs ", count, count == 1 ? " number" : " numbers",
              ", found ", out.size());
    return out;
  }

  double scalar(const pugi::xml_node& element, const std::string& owner) const {
    return numbers(element, owner, std::size_t(1))[0];
  }

  /// The property `name` of `parent` as one number, or `fallback` when it is absent.
  double scalar_or(const pugi::xml_node& parent, const char* name, const std::string& owner, double fallback) const {
    const pugi::xml_node e = property(parent, name);
    return e ? scalar(e, owner) : fallback;
  }

  Eigen::Vector3d vec3(const pugi::xml_node& element, const std::string& owner) const {
    const std::vector<double> v = numbers(element, owner, std::size_t(3));
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }

  /// The property `name` of `parent` as three numbers, or `fallback` when it is absent.
  Eigen::Vector3d vec3_or(const pugi::xml_node& parent, const char* name, const std::string& owner,
                          const Eigen::Vector3d& fallback = Eigen::Vector3d::Zero()) const {
    const pugi::xml_node e = property(parent, name);
    return e ? vec3(e, owner) : fallback;
  }

  /// "true"/"false" (any case, surrounding blanks allowed), as OpenSim writes them; also 1/0.
  bool boolean(const pugi::xml_node& element, const std::string& owner) const {
    const std::string text = lower(trim(element_text(element)));
    if (text == "true" || text == "1") return true;
    if (text == "false" || text == "0") return false;
    fail_at(at(element), owner, ": <", element.name(), "> has '", trim(element_text(element)),
            "', expected true or false");
  }

  bool boolean_or(const pugi::xml_node& parent, const char* name, const std::string& owner, bool fallback) const {
    const pugi::xml_node e = property(parent, name);
    return e ? boolean(e, owner) : fallback;
  }

  /// The trimmed text of the required property `name` of `parent`.
  /// @throws FileError at `parent` when the child is missing or empty.
  std::string required_text(const pugi::xml_node& parent, const char* name, const std::string& owner) const {
    const pugi::xml_node e = required(parent, name, owner);
    const std::string text = trim(element_text(e));
    if (text.empty()) fail_at(at(e), owner, ": <", name, "> is empty");
    return text;
  }

  /// The required property `name` of `parent`. @throws FileError at `parent` when it is missing.
  pugi::xml_node required(const pugi::xml_node& parent, const char* name, const std::string& owner) const {
    const pugi::xml_node e = property(parent, name);
    if (!e) fail_at(at(parent), owner, ": missing <", name, ">");
    return e;
  }

 private:
  const XmlFile& file_;
  std::map<std::string, pugi::xml_node> defaults_;
};

}  // namespace stance::io::detail::osim
