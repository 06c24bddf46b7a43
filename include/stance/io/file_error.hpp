#pragma once
/// The one exception every stance reader throws for a bad input file. Its message starts with the
/// location in the compiler's `file:line:column:` form, so that editors and terminals can jump to it;
/// the parts are also available separately for programs that want to report them their own way.

#include "stance/common.hpp"

#include <stdexcept>
#include <string>

namespace stance::io {

/// A position in an input file. `line` and `column` count from 1; 0 means "not known" (for example a
/// file that cannot be opened has neither), and is left out of the message.
struct FileLocation {
  std::string file;
  int line = 0;
  int column = 0;
};

inline std::string to_string(const FileLocation& where) {
  std::string out = where.file;
  if (where.line > 0) out += ":" + std::to_string(where.line);
  if (where.line > 0 && where.column > 0) out += ":" + std::to_string(where.column);
  return out;
}

class FileError : public std::runtime_error {
 public:
  FileError(FileLocation where, const std::string& what)
      : std::runtime_error(to_string(where) + ": " + what), where_(std::move(where)), detail_(what) {}

  const FileLocation& where() const { return where_; }
  /// The message without the location.
  const std::string& detail() const { return detail_; }

 private:
  FileLocation where_;
  std::string detail_;
};

/// Throws a `FileError` at `where` whose message is the concatenation of `parts`.
template <class... Parts> [[noreturn]] void fail_at(const FileLocation& where, const Parts&... parts) {
  throw FileError(where, stance::detail::concat(parts...));
}

}  // namespace stance::io
