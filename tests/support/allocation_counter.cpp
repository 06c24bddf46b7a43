// The replacements behind allocation_counter.hpp: every global operator new and delete and, on glibc,
// the C allocator, each counted once and forwarded to glibc's own allocator (__libc_malloc and its
// family, which glibc exports for allocators that interpose malloc). Linked once per executable.

#include "support/allocation_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <new>

// A sanitizer that owns the allocator (ASan, TSan, MSan, LSan) intercepts malloc and operator new
// itself: defining them here as well would clash with its runtime, so nothing is replaced.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define STANCE_ALLOCATION_COUNTER_OFF 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer) || \
    __has_feature(leak_sanitizer) || __has_feature(hwaddress_sanitizer)
#define STANCE_ALLOCATION_COUNTER_OFF 1
#endif
#endif

#if !defined(STANCE_ALLOCATION_COUNTER_OFF) && defined(__GLIBC__)
#define STANCE_ALLOCATION_COUNTER_C 1
#include <malloc.h>
extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t count, std::size_t size) noexcept;
void* __libc_realloc(void* p, std::size_t size) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
void* __libc_valloc(std::size_t size) noexcept;
void* __libc_pvalloc(std::size_t size) noexcept;
void __libc_free(void* p) noexcept;
}
#endif

namespace stance::testing::allocation_counter {
namespace {
// Constant-initialized: the allocator is called before any dynamic initialization runs.
std::atomic<long> g_allocations{0};
std::atomic<long> g_bytes{0};
std::atomic<long> g_frees{0};
std::atomic<int> g_measuring{0};
}  // namespace

namespace detail {
Count mark(bool begin) {
  if (!begin) g_measuring.fetch_sub(1);
  const Count now{g_allocations.load(), g_bytes.load(), g_frees.load()};
  if (begin) g_measuring.fetch_add(1);
  return now;
}

__attribute__((noinline)) void measured_allocation(std::size_t bytes) {
  // Kept as a call (a breakpoint's place) even though it does nothing.
  asm volatile("" : : "r"(bytes) : "memory");
}
}  // namespace detail

#ifdef STANCE_ALLOCATION_COUNTER_OFF
bool active() { return false; }
bool counts_c_allocator() { return false; }
#else
bool active() { return true; }
#ifdef STANCE_ALLOCATION_COUNTER_C
bool counts_c_allocator() { return true; }
#else
bool counts_c_allocator() { return false; }
#endif

namespace {
void counted(std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(static_cast<long>(bytes), std::memory_order_relaxed);
  if (g_measuring.load(std::memory_order_relaxed) > 0) detail::measured_allocation(bytes);
}
void released(void* p) {
  if (p) g_frees.fetch_add(1, std::memory_order_relaxed);
}

#ifdef STANCE_ALLOCATION_COUNTER_C
void* raw_malloc(std::size_t size) { return __libc_malloc(size); }
void* raw_aligned(std::size_t alignment, std::size_t size) { return __libc_memalign(alignment, size); }
void raw_free(void* p) { __libc_free(p); }
#else
void* raw_malloc(std::size_t size) { return std::malloc(size); }
void* raw_aligned(std::size_t alignment, std::size_t size) {
  // std::aligned_alloc wants a size that is a multiple of the alignment.
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}
void raw_free(void* p) { std::free(p); }
#endif

/// operator new's loop: the new-handler, or std::bad_alloc.
void* new_block(std::size_t size, std::size_t alignment) {
  if (size == 0) size = 1;
  for (;;) {
    void* p = alignment <= alignof(std::max_align_t) ? raw_malloc(size) : raw_aligned(alignment, size);
    if (p) {
      counted(size);
      return p;
    }
    std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}
void* new_block_nothrow(std::size_t size, std::size_t alignment) noexcept {
  try {
    return new_block(size, alignment);
  } catch (...) {
    return nullptr;
  }
}
void delete_block(void* p) noexcept {
  released(p);
  raw_free(p);
}
}  // namespace
#endif
}  // namespace stance::testing::allocation_counter

#ifndef STANCE_ALLOCATION_COUNTER_OFF
namespace counter = stance::testing::allocation_counter;

void* operator new(std::size_t size) { return counter::new_block(size, 0); }
void* operator new[](std::size_t size) { return counter::new_block(size, 0); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return counter::new_block_nothrow(size, 0); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return counter::new_block_nothrow(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) { return counter::new_block(size, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return counter::new_block(size, static_cast<std::size_t>(a)); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counter::new_block_nothrow(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counter::new_block_nothrow(size, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { counter::delete_block(p); }
void operator delete[](void* p) noexcept { counter::delete_block(p); }
void operator delete(void* p, std::size_t) noexcept { counter::delete_block(p); }
void operator delete[](void* p, std::size_t) noexcept { counter::delete_block(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counter::delete_block(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counter::delete_block(p); }
void operator delete(void* p, std::align_val_t) noexcept { counter::delete_block(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counter::delete_block(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counter::delete_block(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counter::delete_block(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counter::delete_block(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counter::delete_block(p); }
#endif

#ifdef STANCE_ALLOCATION_COUNTER_C
// The C allocator, interposed: the executable's definitions take precedence over libc's for every
// caller in the process (libstdc++, Eigen's aligned_malloc, glibc itself).
namespace {
void* counted_or_null(void* p, std::size_t bytes) {
  if (p) counter::counted(bytes);
  return p;
}
bool valid_alignment(std::size_t alignment) {
  return alignment != 0 && (alignment & (alignment - 1)) == 0 && alignment % sizeof(void*) == 0;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept { return counted_or_null(__libc_malloc(size), size); }
void* calloc(std::size_t count, std::size_t size) noexcept { return counted_or_null(__libc_calloc(count, size), count * size); }
void* realloc(void* p, std::size_t size) noexcept {
  void* q = __libc_realloc(p, size);
  // A realloc to a nonzero size is a new block (possibly the same address); to size 0 a free.
  if (q || size == 0) counter::released(p);
  return counted_or_null(q, size);
}
void* reallocarray(void* p, std::size_t count, std::size_t size) noexcept {
  if (size != 0 && count > SIZE_MAX / size) {
    errno = ENOMEM;
    return nullptr;
  }
  return realloc(p, count * size);
}
void free(void* p) noexcept {
  counter::released(p);
  __libc_free(p);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  return counted_or_null(__libc_memalign(alignment, size), size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  return counted_or_null(__libc_memalign(alignment, size), size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (!valid_alignment(alignment)) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = counted_or_null(p, size);
  return 0;
}
void* valloc(std::size_t size) noexcept { return counted_or_null(__libc_valloc(size), size); }
void* pvalloc(std::size_t size) noexcept { return counted_or_null(__libc_pvalloc(size), size); }
}
#endif
