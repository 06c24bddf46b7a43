#pragma once
/// Text primitives of the `.sto`/`.mot` reader and writer (`stance/io/storage.hpp`): splitting a file
/// into numbered lines and whitespace-separated cells with their character columns, locale-independent
/// number parsing and printing, and the "did you mean" search over column labels.

// First, so that file_error.hpp's `detail::concat` binds to stance::detail before this file opens
// stance::io::detail.
#include "stance/io/file_error.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace stance::io::detail {

// `detail::concat` written inside stance::io finds this namespace first; make it mean the common one.
using ::stance::detail::concat;

/// One line of a file, without its terminator. `number` counts from 1.
struct TextLine {
  std::string_view text;
  int number = 0;
};

/// Splits `text` at "\n", "\r\n" and lone "\r" (old Mac files), so that Windows files read like Unix
/// ones and every line number matches what an editor shows. A final terminator does not start an
/// extra (empty) line.
inline std::vector<TextLine> split_lines(std::string_view text) {
  std::vector<TextLine> lines;
  std::size_t start = 0;
  int number = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c != '\n' && c != '\r') continue;
    lines.push_back({text.substr(start, i - start), number++});
    if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    start = i + 1;
  }
  if (start < text.size()) lines.push_back({text.substr(start), number});
  return lines;
}

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r'; }

inline std::string_view trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && is_blank(s[b])) ++b;
  while (e > b && is_blank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

/// A whitespace-separated cell of a line; `column` is the 1-based character column of its first
/// character (a tab counts as one character, as in compiler messages).
struct Cell {
  std::string_view text;
  int column = 0;
};

/// Splits `line` at every run of blanks (tabs or spaces: OpenSim writes tabs, other tools pad with
/// spaces). `cells` is cleared first and reused, so that a row loop does not allocate.
inline void split_cells(std::string_view line, std::vector<Cell>& cells) {
  cells.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i == line.size()) break;
    const std::size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    cells.push_back({line.substr(start, i - start), static_cast<int>(start) + 1});
  }
}

inline char to_lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (to_lower(a[i]) != to_lower(b[i])) return false;
  return true;
}

inline bool icontains(std::string_view haystack, std::string_view needle) {
  if (needle.empty() || needle.size() > haystack.size()) return needle.empty();
  for (std::size_t i = 0; i + needle.size() <= haystack.size(); ++i)
    if (iequals(haystack.substr(i, needle.size()), needle)) return true;
  return false;
}

inline bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

enum class NumberStatus { Ok, NotANumber, OutOfRange };

/// MSVC's C runtime prints non-finite values as `1.#INF`, `-1.#IND`, `1.#QNAN` or `1.#SNAN`, possibly
/// followed by digits (`-1.#IND00`); such files exist (OpenSim on Windows wrote them), so they are
/// read as ±infinity or NaN.
inline bool parse_msvc_special(std::string_view s, double& value) {
  const std::size_t hash = s.find(".#");
  if (hash == std::string_view::npos) return false;
  std::size_t i = 0;
  const bool negative = !s.empty() && s[0] == '-';
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) i = 1;
  if (i == hash) return false;
  for (; i < hash; ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  std::string_view word = s.substr(hash + 2);
  while (!word.empty() && word.back() >= '0' && word.back() <= '9') word.remove_suffix(1);
  if (word == "INF") {
    value = negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return true;
  }
  if (word == "IND" || word == "QNAN" || word == "SNAN") {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  return false;
}

/// Parses a whole cell as a double, independently of the C locale (a German locale would otherwise
/// read "0.5" as 0). Accepts what OpenSim and common tools write: decimal and exponent forms, a
/// leading '+', `nan`/`NaN`/`inf`/`infinity` in any case, and MSVC's `1.#INF`-style specials.
inline NumberStatus parse_number(std::string_view s, double& value) {
  if (s.empty()) return NumberStatus::NotANumber;
  std::string_view body = s;
  if (body[0] == '+') {
    body.remove_prefix(1);
    if (body.empty() || body[0] == '-' || body[0] == '+') return NumberStatus::NotANumber;
  }
  const char* first = body.data();
  const char* last = body.data() + body.size();
  const std::from_chars_result r = std::from_chars(first, last, value, std::chars_format::general);
  if (r.ec == std::errc() && r.ptr == last) return NumberStatus::Ok;
  if (r.ec == std::errc::result_out_of_range && r.ptr == last) return NumberStatus::OutOfRange;
  return parse_msvc_special(s, value) ? NumberStatus::Ok : NumberStatus::NotANumber;
}

/// The shortest decimal text that reads back to exactly `value` (at most max_digits10 = 17
/// significant digits), independent of the locale. NaN is written `NaN` (its sign and payload are not
/// kept), infinities `inf` / `-inf`.
inline std::string format_number(double value) {
  if (std::isnan(value)) return "NaN";
  char buffer[64];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, r.ptr);
}

/// A time (s) for messages: 10 significant digits, enough to tell apart the times of a table
/// printed with 8 decimals (1.59999928 and 1.6), without the round-off digits of a sum (1.4310001).
inline std::string format_time(double t) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", t);
  return buffer;
}

/// Levenshtein distance, ignoring case (labels differ by case more often than by intent).
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitute = diagonal + (to_lower(a[i - 1]) == to_lower(b[j - 1]) ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitute});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// Up to `max_count` labels that look like one of `queries`: those that contain a query or are
/// contained in one (ignoring case) come first, then those within a few edits, nearest first.
inline std::vector<std::string> similar_labels(const std::vector<std::string>& labels,
                                               const std::vector<std::string>& queries, std::size_t max_count = 5) {
  constexpr std::size_t kNearMissRank = 1u << 20;
  std::vector<std::pair<std::size_t, std::size_t>> scored;  // (score, label index)
  for (std::size_t k = 0; k < labels.size(); ++k) {
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const std::string& q : queries) {
      const bool contains = icontains(labels[k], q) || (labels[k].size() >= 3 && icontains(q, labels[k]));
      const std::size_t d = edit_distance(labels[k], q);
      const std::size_t limit = std::max<std::size_t>(2, q.size() / 3);
      // Containment ranks ahead of any near miss; within each group, fewer edits rank first.
      if (contains) best = std::min(best, d);
      else if (d <= limit) best = std::min(best, d + kNearMissRank);
    }
    if (best != std::numeric_limits<std::size_t>::max()) scored.emplace_back(best, k);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && out.size() < max_count; ++i) out.push_back(labels[scored[i].second]);
  return out;
}

inline std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i];
  }
  return out;
}

/// "'a', 'b', 'c'" for messages.
inline std::string quoted_list(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += ", ";
    out += "'" + items[i] + "'";
  }
  return out;
}

}  // namespace stance::io::detail
