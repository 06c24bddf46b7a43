#pragma once
/// OpenSim storage files (`.sto`, `.mot`): a reader that accepts the three header styles found in the
/// wild, a writer of OpenSim's version=1 format, and the mapping from table columns to a model's
/// coordinates and muscle states (docs/design.md#files).
///
/// Header styles read (each ends with a line `endheader`; counts in it are checked, never trusted):
///  1. version=1 (Storage): a name line, then `version=1`, `nRows=`, `nColumns=` (time included),
///     `inDegrees=yes|no`, free text;
///  2. old SIMM motion files: `name <name>`, `datacolumns N`, `datarows N`, `range t0 t1`,
///     `otherdata`, `# comment` lines (sometimes after a version=1-like block, as in
///     subject02_running_arms_ik.mot);
///  3. DataTable (STOFileAdapter): `DataType=double`, `version=3`, `OpenSimVersion=...`.
/// Then one line of labels, the first of which is `time` (any case), then one row per line. Cells are
/// separated by any run of tabs or spaces; "\r\n" and trailing blanks are accepted; blank lines are
/// skipped.

#include "stance/io/file_error.hpp"
#include "stance/model/model.hpp"

#include "stance/io/detail/storage_parse.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace stance::io {

namespace detail {
/// Where a message about a table points: its file, or a placeholder for a table built in code.
inline FileLocation table_location(const std::string& file, const std::string& name) {
  if (!file.empty()) return FileLocation{file, 0, 0};
  return FileLocation{"<table '" + name + "' built in code>", 0, 0};
}
}  // namespace detail

/// A table of an OpenSim storage file: time column plus named data columns.
struct Table {
  std::string file;                       ///< path it was read from ("" if built in code)
  std::string name;                       ///< the header's name line, if any
  std::vector<std::string> labels;        ///< data column labels, WITHOUT "time"
  std::vector<double> time;               ///< s, strictly increasing
  Eigen::MatrixXd values;                 ///< time.size() rows × labels.size() columns
  std::optional<bool> in_degrees;         ///< the header's inDegrees, if present
  /// Every `key=value` line of the header (key and value trimmed), and the keyword lines of the old
  /// SIMM header (`datarows 901` is stored as key "datarows", value "901").
  std::map<std::string, std::string> header;
  std::vector<std::string> warnings;      ///< e.g. "header says nRows=901, file has 601 rows"
  int data_first_line = 0;                ///< file line number of the first data row (for messages)

  Eigen::Index rows() const { return static_cast<Eigen::Index>(time.size()); }

  /// Whether a data column has this label (case-sensitive). `time` is not a data column.
  bool has(const std::string& label) const {
    for (const std::string& l : labels)
      if (l == label) return true;
    return false;
  }

  /// Column index of `label` in `values` (case-sensitive).
  /// @throws FileError naming the file and listing up to 5 similar labels when there is no such column.
  Eigen::Index column(const std::string& label) const {
    for (std::size_t k = 0; k < labels.size(); ++k)
      if (labels[k] == label) return static_cast<Eigen::Index>(k);
    if (detail::iequals(label, "time"))
      fail_at(detail::table_location(file, name), "'", label, "' is the time column, which is Table::time, not a data column");
    const std::vector<std::string> similar = detail::similar_labels(labels, {label});
    fail_at(detail::table_location(file, name), "no column '", label, "' among the ", labels.size(), " data columns",
            similar.empty() ? std::string(" (none has a similar label)") : "; similar labels: " + detail::quoted_list(similar));
  }

  /// The values of column `label` (its units are the file's).
  /// @throws FileError as `column`.
  Eigen::VectorXd column_values(const std::string& label) const { return values.col(column(label)); }
};

struct ReadOptions {
  /// Repeated identical rows (same time, same values) are merged with a warning (default). Repeated
  /// times with different values are always an error.
  bool merge_repeated_rows = true;
};

namespace detail {

/// Keywords of the old SIMM motion header (a keyword, a blank, the rest of the line). Their lines are
/// stored in Table::header; other header lines without '=' are free text and skipped.
inline bool is_simm_keyword(std::string_view word) {
  return word == "name" || word == "datacolumns" || word == "datarows" || word == "range" || word == "otherdata" ||
         word == "wrap" || word == "event" || word == "enforce_loops" || word == "enforce_constraints" ||
         word == "calc_derivatives" || word == "units";
}

/// Parses a header count; nullopt when it is not a whole non-negative number that a long long holds
/// (converting a larger double, e.g. `nRows=1e300`, is undefined behaviour: UBSan saw it in fuzz_storage).
inline std::optional<long long> parse_count(const std::string& text) {
  constexpr double kTwoToThe63 = 9223372036854775808.0;
  double value = 0.0;
  if (parse_number(text, value) != NumberStatus::Ok || !std::isfinite(value) || value < 0 || value != std::floor(value) ||
      value >= kTwoToThe63)
    return std::nullopt;
  return static_cast<long long>(value);
}

/// Records a warning when a header count disagrees with the file (or is not a number).
inline void check_count(Table& table, const std::string& key, const char* separator, long long actual,
                        const char* what) {
  const auto it = table.header.find(key);
  if (it == table.header.end()) return;
  const std::optional<long long> said = parse_count(it->second);
  if (!said) {
    table.warnings.push_back(concat("header says ", key, separator, it->second, ", which is not a count; ignored"));
  } else if (*said != actual) {
    table.warnings.push_back(concat("header says ", key, separator, it->second, ", file has ", actual, " ", what));
  }
}

/// Identical rows for the merge rule: every value equal, or NaN in both.
inline bool same_values(const double* a, const double* b, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    if (a[k] == b[k]) continue;
    if (std::isnan(a[k]) && std::isnan(b[k])) continue;
    return false;
  }
  return true;
}

}  // namespace detail

/// Reads the text of an OpenSim `.sto`/`.mot` file held in memory (see the top of this header for the
/// accepted formats); `read_storage` reads a file through it. `path` is what messages and
/// `Table::file` call the text (usually the path it came from); its extension also decides the angle
/// units of a header without inDegrees (`angles_in_degrees`). A leading UTF-8 byte order mark is
/// skipped.
///
/// Cells `nan`, `inf` (any case) and MSVC's `1.#IND`/`1.#INF` are read as NaN/±∞ (gaps in GRF files
/// exist) and counted in a warning; the time column must be finite. Disagreements between the header
/// (nRows/nColumns, datarows/datacolumns, range) and the file are warnings: the file's own rows win.
///
/// @throws FileError (message `file:line:column: what`) for: an empty text (no line); no `endheader`
///   (at the last line); no label line; a first label other than `time`; duplicate labels (both
///   columns named); a row with fewer or more cells than labels; a non-numeric or out-of-range cell
///   (column = the cell's first character); time not strictly increasing (both lines and times named);
///   a repeated time with different values, or with identical values when
///   `options.merge_repeated_rows` is false; no data rows; `inDegrees` other than yes/no (true/false
///   and 1/0 are accepted too); `DataType` other than double.
inline Table read_storage_text(std::string_view text, const std::string& path, const ReadOptions& options = {}) {
  using detail::trim;
  const FileLocation whole_file{path, 0, 0};
  std::string_view body(text);
  if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);  // UTF-8 byte order mark of Windows editors
  const std::vector<detail::TextLine> lines = detail::split_lines(body);
  if (lines.empty()) fail_at(whole_file, "the file is empty");
  const int last_line = lines.back().number;

  Table table;
  table.file = path;

  // Header.
  std::map<std::string, int> key_line;  // header key -> its line, for messages
  std::size_t i = 0;
  bool found_end = false;
  bool first_content = true;
  std::string first_line_text;  // a first line that reads as a SIMM keyword line, and its number
  int first_keyword_line = 0;
  for (; i < lines.size(); ++i) {
    const std::string_view t = trim(lines[i].text);
    if (t == "endheader") {
      found_end = true;
      ++i;
      break;
    }
    if (t.empty()) continue;
    const bool is_first = first_content;
    first_content = false;
    if (t[0] == '#') continue;
    const std::size_t eq = t.find('=');
    if (eq != std::string_view::npos) {
      const std::string key(trim(t.substr(0, eq)));
      const std::string value(trim(t.substr(eq + 1)));
      if (key.empty()) continue;  // free text that happens to contain '='
      const auto [it, inserted] = table.header.emplace(key, value);
      if (!inserted && it->second != value) {
        table.warnings.push_back(detail::concat("header key '", key, "' appears twice (line ", key_line[key], ": '",
                                                it->second, "', line ", lines[i].number, ": '", value,
                                                "'); the later value is kept"));
        it->second = value;
      }
      key_line[key] = lines[i].number;
      continue;
    }
    std::size_t word_end = 0;
    while (word_end < t.size() && !detail::is_blank(t[word_end])) ++word_end;
    const std::string_view word = t.substr(0, word_end);
    if (detail::is_simm_keyword(word)) {
      const std::string rest(trim(t.substr(word_end)));
      table.header[std::string(word)] = rest;
      key_line[std::string(word)] = lines[i].number;
      if (word == "name" && table.name.empty()) table.name = rest;
      if (is_first) {
        first_line_text = std::string(t);
        first_keyword_line = lines[i].number;
      }
      continue;
    }
    if (is_first) table.name = std::string(t);
    // Other lines without '=' are free-text description ("Units are S.I. units ...").
  }
  if (!found_end)
    fail_at(FileLocation{path, last_line, 0}, "no 'endheader' line: an OpenSim storage header must end with a line 'endheader'");
  // In a versioned file the first line is the name, whatever it says: a name "name trial 3" is not
  // the SIMM keyword.
  if (first_keyword_line > 0 && table.header.count("version") > 0) {
    const std::string word = first_line_text.substr(0, first_line_text.find_first_of(" \t"));
    if (key_line[word] == first_keyword_line) table.header.erase(word);
    table.name = first_line_text;
  }

  if (const auto it = table.header.find("inDegrees"); it != table.header.end()) {
    const std::string& v = it->second;
    if (detail::iequals(v, "yes") || detail::iequals(v, "true") || v == "1") {
      table.in_degrees = true;
    } else if (detail::iequals(v, "no") || detail::iequals(v, "false") || v == "0") {
      table.in_degrees = false;
    } else {
      fail_at(FileLocation{path, key_line["inDegrees"], 0}, "inDegrees=", v, ": expected yes or no");
    }
  }
  if (const auto it = table.header.find("DataType"); it != table.header.end() && it->second != "double")
    fail_at(FileLocation{path, key_line["DataType"], 0}, "DataType=", it->second,
            " is not supported: only tables of double (one number per cell) are read");

  // Labels.
  while (i < lines.size() && trim(lines[i].text).empty()) ++i;
  if (i == lines.size()) fail_at(FileLocation{path, last_line, 0}, "no column labels after 'endheader'");
  const detail::TextLine& label_line = lines[i++];
  std::vector<detail::Cell> cells;
  detail::split_cells(label_line.text, cells);
  if (!detail::iequals(cells[0].text, "time"))
    fail_at(FileLocation{path, label_line.number, cells[0].column}, "the first column label is '", cells[0].text,
            "', expected 'time'");
  std::unordered_map<std::string_view, std::size_t> seen;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const std::string_view label = cells[k].text;
    if (detail::iequals(label, "time"))
      fail_at(FileLocation{path, label_line.number, cells[k].column}, "duplicate column label '", label, "' (column ",
              k + 1, "): column 1 is already the time");
    const auto [it, inserted] = seen.emplace(label, k);
    if (!inserted)
      fail_at(FileLocation{path, label_line.number, cells[k].column}, "duplicate column label '", label, "': columns ",
              it->second + 1, " (character ", cells[it->second].column, ") and ", k + 1, " (character ",
              cells[k].column, ")");
    table.labels.emplace_back(label);
  }
  const std::vector<std::string>& labels = table.labels;
  const std::size_t n_cells = labels.size() + 1;

  // Rows.
  std::vector<double> flat;   // row-major values of the kept rows
  std::vector<double> row(labels.size());
  int file_rows = 0;          // data lines in the file, merged ones included
  int previous_line = 0;
  std::string previous_time_text;
  std::vector<std::string> merged;
  std::size_t merged_count = 0;
  std::size_t nan_count = 0, inf_count = 0;
  std::string first_nan, first_inf;
  for (; i < lines.size(); ++i) {
    const detail::TextLine& line = lines[i];
    detail::split_cells(line.text, cells);
    if (cells.empty()) continue;
    ++file_rows;
    if (cells.size() < n_cells) {
      const detail::Cell& last = cells.back();
      fail_at(FileLocation{path, line.number, last.column + static_cast<int>(last.text.size())}, "row has ",
              cells.size(), " cells but there are ", n_cells, " column labels (time and ", labels.size(),
              "): no value for '", labels[cells.size() - 1], "'",
              cells.size() + 1 < n_cells ? " and the columns after it" : "");
    }
    if (cells.size() > n_cells)
      fail_at(FileLocation{path, line.number, cells[n_cells].column}, "row has ", cells.size(),
              " cells but there are only ", n_cells, " column labels (time and ", labels.size(),
              "): extra cell '", cells[n_cells].text, "'");
    for (std::size_t k = 0; k < n_cells; ++k) {
      double value = 0.0;
      const detail::NumberStatus status = detail::parse_number(cells[k].text, value);
      if (status != detail::NumberStatus::Ok)
        fail_at(FileLocation{path, line.number, cells[k].column}, "cell '", cells[k].text, "' of column '",
                k == 0 ? std::string("time") : labels[k - 1],
                status == detail::NumberStatus::OutOfRange ? "' is out of the range of double" : "' is not a number");
      if (k == 0) {
        if (!std::isfinite(value))
          fail_at(FileLocation{path, line.number, cells[0].column}, "time '", cells[0].text, "' is not finite");
        table.time.push_back(value);
      } else {
        row[k - 1] = value;
      }
    }
    const std::size_t n = table.time.size();
    if (n >= 2) {
      const double t = table.time[n - 1];
      const double t_prev = table.time[n - 2];
      if (t < t_prev)
        fail_at(FileLocation{path, line.number, cells[0].column}, "time ", cells[0].text, " is before time ",
                previous_time_text, " of line ", previous_line, ": times must increase strictly");
      if (t == t_prev) {
        const double* previous_row = flat.data() + flat.size() - labels.size();
        const bool same = detail::same_values(previous_row, row.data(), labels.size());
        if (!same) {
          std::size_t k = 0;
          while (k < labels.size() && (previous_row[k] == row[k] || (std::isnan(previous_row[k]) && std::isnan(row[k]))))
            ++k;
          fail_at(FileLocation{path, line.number, cells[k + 1].column}, "time ", cells[0].text, " repeats the time of line ",
                  previous_line, " with different values (column '", labels[k], "': ",
                  detail::format_number(previous_row[k]), " then ", cells[k + 1].text, ")");
        }
        if (!options.merge_repeated_rows)
          fail_at(FileLocation{path, line.number, cells[0].column}, "time ", cells[0].text, " repeats the time of line ",
                  previous_line, " (identical values; ReadOptions::merge_repeated_rows merges such rows)");
        table.time.pop_back();
        if (merged.size() < 5)
          merged.push_back(detail::concat("time ", cells[0].text, " at line ", line.number, " (same as line ", previous_line, ")"));
        ++merged_count;
        continue;  // the kept row stays the reference for a further repeat
      }
    }
    for (std::size_t k = 0; k < labels.size(); ++k) {
      if (std::isnan(row[k])) {
        if (nan_count++ == 0) first_nan = detail::concat("line ", line.number, ", column '", labels[k], "'");
      } else if (std::isinf(row[k])) {
        if (inf_count++ == 0) first_inf = detail::concat("line ", line.number, ", column '", labels[k], "'");
      }
    }
    if (table.time.size() == 1) table.data_first_line = line.number;
    flat.insert(flat.end(), row.begin(), row.end());
    previous_line = line.number;
    previous_time_text = std::string(cells[0].text);
  }
  if (table.time.empty()) fail_at(FileLocation{path, label_line.number, 0}, "no data rows after the column labels");

  const Eigen::Index n_rows = table.rows();
  const Eigen::Index n_cols = static_cast<Eigen::Index>(labels.size());
  table.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      flat.data(), n_rows, n_cols);

  if (merged_count > 0)
    table.warnings.push_back(detail::concat("merged ", merged_count,
                                            " repeated row(s) with the same time and values as the row before: ",
                                            detail::join(merged, "; "), merged_count > merged.size() ? "; ..." : ""));
  if (nan_count > 0)
    table.warnings.push_back(detail::concat(nan_count, " cell(s) are NaN (first at ", first_nan, ")"));
  if (inf_count > 0)
    table.warnings.push_back(detail::concat(inf_count, " cell(s) are infinite (first at ", first_inf, ")"));
  detail::check_count(table, "nRows", "=", file_rows, "rows");
  detail::check_count(table, "datarows", " ", file_rows, "rows");
  detail::check_count(table, "nColumns", "=", static_cast<long long>(n_cells), "columns (time included)");
  detail::check_count(table, "datacolumns", " ", static_cast<long long>(n_cells), "columns (time included)");
  if (const auto it = table.header.find("range"); it != table.header.end()) {
    std::vector<detail::Cell> range_cells;
    detail::split_cells(it->second, range_cells);
    double t0 = 0.0, t1 = 0.0;
    const bool ok = range_cells.size() == 2 && detail::parse_number(range_cells[0].text, t0) == detail::NumberStatus::Ok &&
                    detail::parse_number(range_cells[1].text, t1) == detail::NumberStatus::Ok;
    // SIMM prints the range with 6 decimals ("%f"): agreement is judged at that precision.
    const auto close = [](double a, double b) { return std::abs(a - b) <= 5e-7 + 1e-9 * std::abs(b); };
    if (!ok) {
      table.warnings.push_back(detail::concat("header says range ", it->second, ", which is not two times; ignored"));
    } else if (!close(t0, table.time.front()) || !close(t1, table.time.back())) {
      table.warnings.push_back(detail::concat("header says range ", it->second, ", file has times ",
                                              detail::format_number(table.time.front()), " to ",
                                              detail::format_number(table.time.back())));
    }
  }
  return table;
}

/// Reads an OpenSim `.sto`/`.mot` file: its bytes through `read_storage_text`, with `path` in every
/// message.
/// @throws FileError for a file that is missing, a directory or unreadable (no line), and everything
///   `read_storage_text` throws for.
inline Table read_storage(const std::string& path, const ReadOptions& options = {}) {
  namespace fs = std::filesystem;
  const FileLocation whole_file{path, 0, 0};
  std::error_code ec;
  const fs::file_type type = fs::status(path, ec).type();
  if (type == fs::file_type::not_found) fail_at(whole_file, "no such file");
  if (type == fs::file_type::directory) fail_at(whole_file, "is a directory, not a storage file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_at(whole_file, "cannot be opened for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) fail_at(whole_file, "read error");
  return read_storage_text(buffer.str(), path, options);
}

/// Whether the rotational columns of `table` are in degrees according to its header: `in_degrees`
/// when the header has `inDegrees`; otherwise OpenSim's own rule (Storage): a file without a
/// `version=` line whose name ends in `.mot` is an old SIMM motion, in degrees (e.g.
/// subject02_running_arms_ik.mot); anything else (CMC states .sto files, tables built in code) is in
/// radians.
inline bool angles_in_degrees(const Table& table) {
  if (table.in_degrees) return *table.in_degrees;
  if (table.header.count("version") > 0) return false;
  std::string lower = table.file;
  for (char& c : lower) c = detail::to_lower(c);
  return detail::ends_with(lower, ".mot");
}

/// How `write_storage` prints numbers.
struct StorageWriteOptions {
  /// Negative (default): the shortest decimal form that reads back exactly. N ≥ 0: OpenSim's
  /// fixed-point form for a tool's `output_precision` N (its number format `%<N+8>.<N>lf`, OpenSim's
  /// default N = 8): N decimal places, right-aligned in a field of N + 8 characters, time included.
  int fixed_decimals = -1;
};

namespace detail {
/// `value` in fixed-point form with `decimals` decimal places, right-aligned in a field of
/// `decimals + 8` characters (OpenSim's storage number format), independent of the locale; NaN is
/// `NaN`, infinities `inf` / `-inf`.
inline std::string format_fixed(double value, int decimals) {
  if (std::isnan(value)) return "NaN";
  char buffer[400];  // |value| < 1.8e308: at most 309 integer digits, a sign, a point and ≤ 30 decimals
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  std::string text(buffer, r.ptr);
  const std::size_t width = static_cast<std::size_t>(decimals) + 8;
  if (text.size() < width) text.insert(0, width - text.size(), ' ');
  return text;
}
}  // namespace detail

/// Writes OpenSim's version=1 format (name line, version=1, nRows, nColumns (time included), inDegrees,
/// endheader, tab-separated labels then rows), every value with enough digits to read back exactly
/// (the shortest exact decimal form, at most max_digits10 significant digits; NaN as `NaN`), or in
/// OpenSim's fixed-point form (`StorageWriteOptions::fixed_decimals`).
/// The name line is `table.name`, or the file's stem when the name is empty; inDegrees is
/// `angles_in_degrees(table)`, so a table read from a header without inDegrees keeps its meaning.
/// Other header keys are not written.
/// @throws std::invalid_argument for a table that is not writable as such a file (sizes that do not
///   match, no rows, empty/duplicate labels or labels with blanks, a label `time`, times not finite
///   or not strictly increasing, a name with a line break or '='), fixed_decimals above 30, or times
///   that would print the same at fixed_decimals decimal places (the file would not read back).
/// @throws FileError if the file cannot be opened or written.
inline void write_storage(const std::string& path, const Table& table, const StorageWriteOptions& options = {}) {
  const std::string where = "write_storage('" + path + "')";
  require(static_cast<Eigen::Index>(table.time.size()) == table.values.rows() &&
              static_cast<Eigen::Index>(table.labels.size()) == table.values.cols(),
          where, ": values are ", table.values.rows(), " x ", table.values.cols(), " but there are ", table.time.size(),
          " times and ", table.labels.size(), " labels");
  require(!table.time.empty(), where, ": the table has no rows");
  std::unordered_map<std::string_view, std::size_t> seen;
  for (std::size_t k = 0; k < table.labels.size(); ++k) {
    const std::string& label = table.labels[k];
    require(!label.empty(), where, ": label ", k, " is empty");
    for (char c : label) require(!detail::is_blank(c) && c != '\n', where, ": label '", label, "' contains a blank or line break");
    require(!detail::iequals(label, "time"), where, ": label ", k, " is '", label, "'; the time column is Table::time");
    const auto [it, inserted] = seen.emplace(label, k);
    require(inserted, where, ": label '", label, "' appears twice (columns ", it->second, " and ", k, ")");
  }
  for (std::size_t r = 0; r < table.time.size(); ++r) {
    require(std::isfinite(table.time[r]), where, ": time[", r, "] is not finite");
    require(r == 0 || table.time[r] > table.time[r - 1], where, ": time[", r, "] = ", detail::format_number(table.time[r]),
            " does not increase strictly from ", detail::format_number(r ? table.time[r - 1] : 0.0));
  }
  std::string name = table.name.empty() ? std::filesystem::path(path).stem().string() : table.name;
  if (detail::trim(name).empty()) name = "table";
  require(name.find_first_of("\r\n=") == std::string::npos && detail::trim(name) != "endheader" && detail::trim(name)[0] != '#',
          where, ": the name '", name, "' would not read back as a name line");

  const int decimals = options.fixed_decimals;
  require(decimals <= 30, where, ": fixed_decimals is ", decimals, "; at most 30 decimal places are written");
  const auto number = [decimals](double value) {
    return decimals < 0 ? detail::format_number(value) : detail::format_fixed(value, decimals);
  };
  if (decimals >= 0) {
    for (std::size_t r = 1; r < table.time.size(); ++r) {
      const std::string before = detail::format_fixed(table.time[r - 1], decimals),
                        now = detail::format_fixed(table.time[r], decimals);
      double t_before = 0.0, t_now = 0.0;
      detail::parse_number(detail::trim(before), t_before);
      detail::parse_number(detail::trim(now), t_now);
      require(t_now > t_before, where, ": at ", decimals, " decimal places the times ", detail::format_number(table.time[r - 1]),
              " and ", detail::format_number(table.time[r]), " s (rows ", r - 1, " and ", r, ") print as ", detail::trim(before),
              " and ", detail::trim(now), ", which would not read back as increasing times: write more decimal places");
    }
  }

  std::string out;
  out.reserve(static_cast<std::size_t>(table.values.size()) * (decimals < 0 ? 12 : static_cast<std::size_t>(decimals) + 9) + 256);
  out += name + "\nversion=1\nnRows=" + std::to_string(table.time.size()) +
         "\nnColumns=" + std::to_string(table.labels.size() + 1) +
         "\ninDegrees=" + (angles_in_degrees(table) ? "yes" : "no") + "\nendheader\ntime";
  for (const std::string& label : table.labels) out += "\t" + label;
  out += "\n";
  for (std::size_t r = 0; r < table.time.size(); ++r) {
    out += number(table.time[r]);
    for (Eigen::Index c = 0; c < table.values.cols(); ++c) {
      out += '\t';
      out += number(table.values(static_cast<Eigen::Index>(r), c));
    }
    out += '\n';
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) fail_at(FileLocation{path, 0, 0}, "cannot be opened for writing");
  file.write(out.data(), static_cast<std::streamsize>(out.size()));
  file.close();
  if (!file) fail_at(FileLocation{path, 0, 0}, "write failed");
}

// ---------------------------------------------------------------------------------------------------
// Coordinates and muscle states.

/// q or u (also used for u̇ files: their labels are the coordinate names, see find_coordinate_columns).
enum class StateKind { Value, Speed };

/// How rotational units are decided: from the header (default: `angles_in_degrees(table)`, i.e.
/// inDegrees when present, else degrees only for an unversioned `.mot`, as OpenSim decides), or
/// forced, for files whose header is missing or wrong (the CMC Kinematics_q/u/dudt files of
/// data/walking_gait2392_subject01 say inDegrees=no but hold degrees).
enum class AngleUnits { FromHeader, Degrees, Radians };

struct CoordinateColumns {
  std::vector<Eigen::Index> column;  ///< per model coordinate, its column in Table::values; −1 = absent
};

namespace detail {

/// Splits a component-path label `prefix/name/leaf` ("/jointset/hip_r/hip_flexion_r/value",
/// "hip_r/hip_flexion_r/speed", "/forceset/soleus_r/activation", "soleus_r/activation"). The prefix
/// may be empty. False for labels without '/'.
inline bool split_path_label(std::string_view label, std::string_view& name, std::string_view& leaf) {
  const std::size_t last = label.rfind('/');
  if (last == std::string_view::npos || last == 0) return false;
  leaf = label.substr(last + 1);
  const std::string_view rest = label.substr(0, last);
  const std::size_t before = rest.rfind('/');
  name = before == std::string_view::npos ? rest : rest.substr(before + 1);
  return !leaf.empty() && !name.empty();
}

inline const char* kind_name(StateKind kind) { return kind == StateKind::Value ? "value" : "speed"; }

inline std::vector<std::string> candidate_labels(const std::string& coordinate, const std::string& joint, StateKind kind) {
  if (kind == StateKind::Value)
    return {coordinate, "/jointset/" + joint + "/" + coordinate + "/value", joint + "/" + coordinate + "/value"};
  return {coordinate + "_u", "/jointset/" + joint + "/" + coordinate + "/speed", joint + "/" + coordinate + "/speed"};
}

}  // namespace detail

/// Whether `table` labels a speed of at least one coordinate of `model` as a speed (`<coord>_u`, or
/// a path label ending in `/<coord>/speed`): what tells a states table (positions and speeds) from a
/// table of one quantity per coordinate (an IK `.mot`, a `_Kinematics_q.sto`), whose bare labels
/// `find_coordinate_columns` would otherwise take as speeds.
inline bool has_speed_columns(const Model<double>& model, const Table& table) {
  for (const std::string& label : table.labels) {
    std::string_view name, leaf;
    if (detail::split_path_label(label, name, leaf)) {
      if (leaf == "speed" && model.has_coordinate(std::string(name))) return true;
    } else if (label.size() > 2 && label.compare(label.size() - 2, 2, "_u") == 0 &&
               model.has_coordinate(label.substr(0, label.size() - 2))) {
      return true;
    }
  }
  return false;
}

/// Finds, for every coordinate of `model`, its column in `table`, accepting the label styles of
/// docs/design.md#files: `<coord>` (values) / `<coord>_u` (speeds) from 2.x/3.x,
/// `/jointset/<joint>/<coord>/value|speed` from 4.x, and `<joint>/<coord>/value|speed` (4.0-beta, see
/// data/running_rajagopal2016_subject01/cmc_states.sto).
///
/// Path labels match on the coordinate segment and the leaf only: the joint segment may differ from the
/// model's joint name (coordinate names are unique in a model, and the same coordinate hangs from
/// `walker_knee_r` in one model and `knee_r` in another). Labels are case-sensitive.
/// For `StateKind::Speed`, when no coordinate of the model has a speed-style column (`_u` or `/speed`)
/// the table holds one quantity per coordinate (OpenSim's *_Kinematics_u.sto and *_dudt.sto files),
/// and bare `<coord>` labels are taken; in a table that has speed-style columns, bare labels are
/// values and are never taken as speeds.
/// @throws FileError naming the file when two columns match the same coordinate.
inline CoordinateColumns find_coordinate_columns(const Model<double>& model, const Table& table, StateKind kind) {
  std::unordered_map<std::string_view, Eigen::Index> by_label;
  std::unordered_map<std::string_view, std::vector<Eigen::Index>> by_path;  // coordinate segment -> columns
  const std::string_view wanted_leaf = detail::kind_name(kind);
  for (std::size_t k = 0; k < table.labels.size(); ++k) {
    const std::string& label = table.labels[k];
    by_label.emplace(label, static_cast<Eigen::Index>(k));
    std::string_view name, leaf;
    if (detail::split_path_label(label, name, leaf) && leaf == wanted_leaf) by_path[name].push_back(static_cast<Eigen::Index>(k));
  }
  const auto collect = [&](const std::string& coordinate, bool bare_speed) {
    std::vector<Eigen::Index> found;
    const std::string bare = (kind == StateKind::Value || bare_speed) ? coordinate : coordinate + "_u";
    if (const auto it = by_label.find(bare); it != by_label.end()) found.push_back(it->second);
    if (!bare_speed)
      if (const auto it = by_path.find(coordinate); it != by_path.end()) found.insert(found.end(), it->second.begin(), it->second.end());
    return found;
  };
  const auto pick = [&](const std::string& coordinate, const std::vector<Eigen::Index>& found) -> Eigen::Index {
    if (found.empty()) return -1;
    if (found.size() > 1) {
      std::vector<std::string> names;
      for (Eigen::Index c : found) names.push_back(table.labels[static_cast<std::size_t>(c)]);
      fail_at(detail::table_location(table.file, table.name), "coordinate '", coordinate, "' (", detail::kind_name(kind),
              ") matches ", found.size(), " columns: ", detail::quoted_list(names));
    }
    return found[0];
  };

  CoordinateColumns out;
  out.column.assign(static_cast<std::size_t>(model.nq()), -1);
  const bool bare_speeds = kind == StateKind::Speed && !has_speed_columns(model, table);
  for (int i = 0; i < model.nq(); ++i) {
    const std::string& name = model.coordinate(i).name;
    out.column[static_cast<std::size_t>(i)] = pick(name, collect(name, bare_speeds));
  }
  return out;
}

/// Seconds. How far a time may lie outside the first or last of the strictly increasing `time` and
/// still be read there: 1e-3 of the table's mean step, at least 1e-6 s. Times printed with 6–8 digits
/// in setups and tables differ by up to ~1e-6 s from the ones they stand for (a file ending at
/// 1.59999928 s for a trial that ends at 1.6 s), far less than a thousandth of any sampling step of gait
/// data (1 ms at 1 kHz); reading there changes a value by under 1e-3 of its change over one step.
inline double time_tolerance(const std::vector<double>& time) {
  constexpr double kFloor = 1e-6;
  if (time.size() < 2) return kFloor;
  const double mean_step = (time.back() - time.front()) / static_cast<double>(time.size() - 1);
  return std::max(kFloor, 1e-3 * mean_step);
}

/// Row pair and weight of linear interpolation at t (s) in `table`: the value of column c is
/// (1 − s) · values(r, c) + s · values(r + 1, c), as `interpolate` computes it. A t within
/// `time_tolerance` of the first or last time reads that row. `what` names the table in messages.
/// @throws FileError naming the file when the table has no rows or t is outside its times.
inline std::pair<Eigen::Index, double> interpolation_at(const Table& table, double t, const char* what) {
  const std::vector<double>& time = table.time;
  const FileLocation where = detail::table_location(table.file, table.name);
  if (time.empty()) fail_at(where, what, " table has no rows");
  // Times printed with 6–8 digits differ from the ones they stand for: allow their rounding.
  const double slack = time_tolerance(time);
  if (!(t >= time.front() - slack && t <= time.back() + slack))
    fail_at(where, "time ", detail::format_time(t), " s is outside the ", what, " table's range [",
            detail::format_time(time.front()), ", ", detail::format_time(time.back()), "] s");
  if (time.size() == 1) return {0, 0.0};
  std::size_t i = static_cast<std::size_t>(std::upper_bound(time.begin(), time.end(), t) - time.begin());
  i = std::min(std::max<std::size_t>(i, 1), time.size() - 1);
  const double s = std::clamp((t - time[i - 1]) / (time[i] - time[i - 1]), 0.0, 1.0);
  return {static_cast<Eigen::Index>(i - 1), s};
}

/// Column `column` of `table` at the point `interpolation_at` found.
inline double interpolate(const Table& table, const std::pair<Eigen::Index, double>& at, Eigen::Index column) {
  const double v0 = table.values(at.first, column);
  if (at.second == 0.0) return v0;
  return (1.0 - at.second) * v0 + at.second * table.values(at.first + 1, column);
}

/// rows × nq matrix in the model's coordinate order, SI units (rad, m), rotational coordinates only
/// converted from degrees (speeds and their derivatives alike: deg/s → rad/s, deg/s² → rad/s²).
/// Missing coordinates: an error listing them (all of them in one message) unless `allow_missing`, in
/// which case the coordinate's default value (Value) or 0 (Speed) is used and a warning naming them is
/// appended to `warnings` (if not null).
/// With `AngleUnits::FromHeader` and a header that means radians, a value file whose rotational
/// coordinates exceed 2π in magnitude gets a warning (the header is probably wrong; pass
/// AngleUnits::Degrees).
/// @throws FileError naming the file for missing coordinates (unless allowed), ambiguous columns, or a
///   non-finite value of a mapped coordinate (naming the coordinate, column and time).
inline Eigen::MatrixXd coordinates_from_table(const Model<double>& model, const Table& table, StateKind kind,
                                              AngleUnits units = AngleUnits::FromHeader, bool allow_missing = false,
                                              std::vector<std::string>* warnings = nullptr) {
  const CoordinateColumns columns = find_coordinate_columns(model, table, kind);
  const FileLocation where = detail::table_location(table.file, table.name);
  std::vector<std::string> missing;
  for (int i = 0; i < model.nq(); ++i)
    if (columns.column[static_cast<std::size_t>(i)] < 0) missing.push_back(model.coordinate(i).name);
  if (!missing.empty() && !allow_missing) {
    const Coordinate<double>& c = model.coordinate(model.coordinate_index(missing.front()));
    const std::vector<std::string> tried =
        detail::candidate_labels(c.name, model.joints()[static_cast<std::size_t>(c.joint)].name(), kind);
    fail_at(where, "no ", detail::kind_name(kind), " column for ", missing.size(), " of the ", model.nq(),
            " coordinates of model '", model.name(), "': ", detail::quoted_list(missing), " (labels accepted for '",
            c.name, "': ", detail::quoted_list(tried), ", any joint segment)");
  }
  if (!missing.empty() && warnings)
    warnings->push_back(detail::concat(where.file, ": no ", detail::kind_name(kind),
                                       " column for ", missing.size(), " coordinate(s), ",
                                       kind == StateKind::Value ? "default values" : "zeros", " used: ",
                                       detail::quoted_list(missing)));

  const bool degrees = units == AngleUnits::Degrees || (units == AngleUnits::FromHeader && angles_in_degrees(table));
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kRadiansPerDegree = kPi / 180.0;
  Eigen::MatrixXd q(table.rows(), model.nq());
  std::vector<std::string> suspicious;
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate<double>& c = model.coordinate(i);
    const Eigen::Index col = columns.column[static_cast<std::size_t>(i)];
    if (col < 0) {
      q.col(i).setConstant(kind == StateKind::Value ? c.default_value : 0.0);
      continue;
    }
    const bool rotational = c.kind == CoordinateKind::Rotational;
    for (Eigen::Index r = 0; r < table.rows(); ++r) {
      const double v = table.values(r, col);
      if (!std::isfinite(v))
        fail_at(where, "coordinate '", c.name, "' (column '", table.labels[static_cast<std::size_t>(col)], "') is ", v,
                " at time ", detail::format_number(table.time[static_cast<std::size_t>(r)]), " (row ", r + 1, ")");
      q(r, i) = rotational && degrees ? v * kRadiansPerDegree : v;
    }
    if (rotational && kind == StateKind::Value && units == AngleUnits::FromHeader && !degrees) {
      const double peak = q.col(i).cwiseAbs().maxCoeff();
      if (peak > 2.0 * kPi)
        suspicious.push_back(detail::concat(c.name, " (", peak, ")"));
    }
  }
  if (!suspicious.empty() && warnings)
    warnings->push_back(detail::concat(where.file, ": the header means radians, but ", suspicious.size(),
                                       " rotational coordinate(s) exceed 2*pi: ", detail::join(suspicious, ", "),
                                       " rad; if the file is in degrees, write inDegrees=yes in its header"));
  return q;
}

/// Every column of `table` labelled as state `state` of muscle `muscle` (the labels of
/// `find_muscle_state_column`), in table order; empty when there is none.
inline std::vector<Eigen::Index> muscle_state_columns(const Table& table, const std::string& muscle, const std::string& state) {
  const std::string dotted = muscle + "." + state;
  std::vector<Eigen::Index> found;
  for (std::size_t k = 0; k < table.labels.size(); ++k) {
    const std::string& label = table.labels[k];
    std::string_view name, leaf;
    if (label == dotted || (detail::split_path_label(label, name, leaf) && name == muscle && leaf == state))
      found.push_back(static_cast<Eigen::Index>(k));
  }
  return found;
}

/// Column of a muscle state: `<m>.<state>` (2.x/3.x, e.g. `soleus_r.activation`), or a component path
/// ending in `/<m>/<state>` (4.x `/forceset/<m>/activation`, 4.0-beta `<m>/activation`). Case-sensitive.
/// @throws FileError naming the file when there is no such column (listing up to 5 similar labels) or
///   when several columns match.
inline Eigen::Index find_muscle_state_column(const Table& table, const std::string& muscle, const std::string& state) {
  const FileLocation where = detail::table_location(table.file, table.name);
  const std::string dotted = muscle + "." + state;
  const std::vector<Eigen::Index> found = muscle_state_columns(table, muscle, state);
  if (found.size() == 1) return found[0];
  if (found.empty()) {
    const std::vector<std::string> similar =
        detail::similar_labels(table.labels, {dotted, "/forceset/" + muscle + "/" + state, muscle + "/" + state, muscle});
    fail_at(where, "no column for state '", state, "' of muscle '", muscle, "' (labels accepted: '", dotted,
            "', '/forceset/", muscle, "/", state, "', '", muscle, "/", state, "')",
            similar.empty() ? std::string("; no similar label") : "; similar labels: " + detail::quoted_list(similar));
  }
  std::vector<std::string> names;
  for (Eigen::Index c : found) names.push_back(table.labels[static_cast<std::size_t>(c)]);
  fail_at(where, "state '", state, "' of muscle '", muscle, "' matches ", found.size(), " columns: ", detail::quoted_list(names));
}

}  // namespace stance::io
