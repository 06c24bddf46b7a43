#pragma once
// What the tests of the readers and of inverse dynamics share (test_io_*, test_signal,
// test_inverse_dynamics, and through tool_runs.hpp the trials' tests): the bundled data/ folder, a
// file's text, where a text's line starts, a part of a text or of a warning. The files are compiled as one unity source (tests/CMakeLists.txt), so
// what they share is defined once, here.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstddef>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace stance::testing {

constexpr double kPi = 3.14159265358979323846;

/// The repository's data/ folder (STANCE_DATA_DIR, set by tests/CMakeLists.txt).
inline const std::string kData = STANCE_DATA_DIR;

/// data/<relative>.
inline std::string data_path(const std::string& relative) { return kData + "/" + relative; }

/// The whole file, bytes as they are; fails the test if it cannot be opened.
inline std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The 1-based line of `text` on which `needle` first occurs; fails the test if it does not.
inline int line_of(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  REQUIRE(at != std::string::npos);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

/// Whether `text` contains `part`.
inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// Whether one of the warnings contains `part`.
inline bool has_warning(const std::vector<std::string>& warnings, const std::string& part) {
  return std::any_of(warnings.begin(), warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

}  // namespace stance::testing
