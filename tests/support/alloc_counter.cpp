#include "alloc_counter.hpp"

#include <cstdlib>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
// Thread-local: counts only the calling thread (tests measure one thread).
thread_local std::size_t g_count = 0;
}  // namespace

namespace liftmpc::test {
std::size_t thread_allocations() { return g_count; }
}  // namespace liftmpc::test

extern "C" {
void* malloc(std::size_t n) {
  ++g_count;
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  ++g_count;
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  ++g_count;
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  ++g_count;
  return __libc_memalign(al, n);
}
void* memalign(std::size_t al, std::size_t n) {
  ++g_count;
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  ++g_count;
  void* p = __libc_memalign(al, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
