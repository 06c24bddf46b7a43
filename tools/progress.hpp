#pragma once
/// The progress line of the command-line programs: "\r<program>: frame k/n" on stderr, only when
/// stderr is a terminal, so that logs and pipes stay clean.

#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <functional>

namespace stance::tool {

/// A `trial::TrialOptions::progress` callback for `program`; empty when stderr is not a terminal.
inline std::function<void(std::size_t done, std::size_t total)> terminal_progress(const char* program) {
  if (isatty(fileno(stderr)) != 1) return {};
  return [program](std::size_t done, std::size_t total) {
    std::fprintf(stderr, "\r%s: frame %zu/%zu", program, done, total);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

}  // namespace stance::tool
