#pragma once
// A process-wide count of heap allocations, for the tests that check that a hot path allocates
// nothing. tests/support/allocation_counter.cpp, linked once into each executable that includes this
// header (tests/CMakeLists.txt), replaces every global operator new and operator delete (plain,
// sized, aligned, nothrow, arrays) and, on glibc, interposes the C allocator (malloc, calloc, realloc,
// reallocarray, free, aligned_alloc, posix_memalign, memalign, valloc, pvalloc), forwarding to glibc's
// own __libc_* entry points. Eigen's dynamic matrices come from std::malloc (its aligned_malloc), so
// counting operator new alone would miss them.
//
// Under AddressSanitizer, ThreadSanitizer, MemorySanitizer or LeakSanitizer the sanitizer owns the
// allocator: the .cpp then replaces nothing and active() is false. A count of 0 means nothing then: a
// test checks active() first, and says that it checked nothing.
//
// To see where a counted allocation comes from, run the test under gdb with a breakpoint on
// stance::testing::allocation_counter::detail::measured_allocation (called for each allocation
// inside measure()), and print the backtrace.

#include <cstddef>

namespace stance::testing::allocation_counter {

/// Whether the replacements are linked in and count (false under a sanitizer that owns the allocator).
bool active();

/// Whether the C allocator (malloc and its family) is counted, besides operator new (glibc only).
bool counts_c_allocator();

/// What a measured call did on the heap.
struct Count {
  long allocations = 0;  ///< blocks obtained: every operator new, malloc, calloc, aligned form, and realloc to a nonzero size
  long bytes = 0;        ///< bytes requested by those allocations
  long frees = 0;        ///< non-null blocks released: operator delete, free, and realloc of a block to a new one
};

namespace detail {
/// Begins (true) or ends (false) a measured region; returns the counts since the process began.
Count mark(bool begin);
/// Called for each allocation inside a measured region; a place for a debugger's breakpoint.
void measured_allocation(std::size_t bytes);
}  // namespace detail

/// The allocations and frees made while `f()` runs (by any thread of the process).
template <class F> Count measure(F&& f) {
  const Count before = detail::mark(true);
  f();
  const Count after = detail::mark(false);
  return Count{after.allocations - before.allocations, after.bytes - before.bytes, after.frees - before.frees};
}

/// The allocations made while `f()` runs.
template <class F> long count(F&& f) { return measure(static_cast<F&&>(f)).allocations; }

}  // namespace stance::testing::allocation_counter
