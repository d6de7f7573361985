// Interposes the C allocator and C++'s global operator new for the programs that link it. The
// real allocator is glibc's, reached through its __libc_* entry points; the counters are
// initial-exec thread-locals, so counting itself never allocates.

#include "homeward/control_rt/alloc_counter.hpp"

#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
__attribute__((tls_model("initial-exec"))) thread_local bool t_counting = false;
__attribute__((tls_model("initial-exec"))) thread_local uint64_t t_count = 0;

inline void count() {
  if (t_counting) {
    ++t_count;
  }
}
}  // namespace

namespace homeward::control::alloc_counter {
void begin() {
  t_count = 0;
  t_counting = true;
}
uint64_t end() {
  t_counting = false;
  return t_count;
}
#ifdef HOMEWARD_NO_ALLOC_INTERPOSE
bool active() { return false; }
#else
bool active() { return true; }
#endif
}  // namespace homeward::control::alloc_counter

// A sanitizer build brings its own allocator (ThreadSanitizer intercepts malloc itself):
// nothing is interposed there, and active() says so.
#ifndef HOMEWARD_NO_ALLOC_INTERPOSE
extern "C" {
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  count();
  *out = __libc_memalign(alignment, n);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
}

void* operator new(std::size_t n) {
  count();
  void* p = __libc_malloc(n);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  count();
  return __libc_malloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  count();
  return __libc_malloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  count();
  void* p = __libc_memalign(static_cast<std::size_t>(a), n);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  return p;
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
#endif  // HOMEWARD_NO_ALLOC_INTERPOSE
