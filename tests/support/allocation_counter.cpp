#include "tests/support/allocation_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
std::atomic<bool> g_trap{false};  // OCPLAB_ALLOCATION_TRAP=1: stop at the first counted allocation (debugging)
[[maybe_unused]] void count() {  // unused in sanitizer builds
  if (!g_counting.load(std::memory_order_relaxed)) return;
  if (g_trap.load(std::memory_order_relaxed)) __builtin_trap();
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if !defined(OCPLAB_SANITIZE)
// Sanitizer builds replace nothing: AddressSanitizer's own operator new and malloc
// stay in place (they catch new/delete mismatches and leaks), and counting is off
// (allocation_counting_available() is false; the allocation tests skip).
// noinline: keeps GCC from pairing the inlined free() with operator new (-Wmismatched-new-delete).
[[gnu::noinline]] void* operator new(std::size_t size) {
  count();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t /*size*/) noexcept { std::free(p); }

// Eigen (and C code) allocate through malloc, not operator new: interpose the C
// allocator too (glibc exports its implementation as __libc_*).
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
#endif

namespace ocplab::testing {

bool allocation_counting_available() {
#if defined(OCPLAB_SANITIZE)
  return false;
#else
  return true;
#endif
}

AllocationScope::AllocationScope() {
  g_trap = std::getenv("OCPLAB_ALLOCATION_TRAP") != nullptr;  // before counting: getenv does not allocate
  g_allocations = 0;
  g_counting = true;
}
AllocationScope::~AllocationScope() { g_counting = false; }
long AllocationScope::count() const { return g_allocations.load(); }

}  // namespace ocplab::testing
