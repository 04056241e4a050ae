#include "alloc_counter.hpp"

#include <malloc.h>

#include <cstdlib>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
// Thread-local: counts only the calling thread (tests measure one thread).
thread_local std::size_t g_count = 0;
thread_local long long g_live = 0;

void* counted(void* p) {
  ++g_count;
  if (p) g_live += static_cast<long long>(malloc_usable_size(p));
  return p;
}
}  // namespace

namespace liftmpc::test {
std::size_t thread_allocations() { return g_count; }
long long thread_live_bytes() { return g_live; }
}  // namespace liftmpc::test

extern "C" {
void* malloc(std::size_t n) { return counted(__libc_malloc(n)); }
void* calloc(std::size_t a, std::size_t b) { return counted(__libc_calloc(a, b)); }
void* realloc(void* p, std::size_t n) {
  const long long old = p ? static_cast<long long>(malloc_usable_size(p)) : 0;
  void* q = __libc_realloc(p, n);
  if (q || n == 0) g_live -= old;  // on failure the old block stays
  return counted(q);
}
void* aligned_alloc(std::size_t al, std::size_t n) { return counted(__libc_memalign(al, n)); }
void* memalign(std::size_t al, std::size_t n) { return counted(__libc_memalign(al, n)); }
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  void* p = counted(__libc_memalign(al, n));
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) {
  if (p) g_live -= static_cast<long long>(malloc_usable_size(p));
  __libc_free(p);
}
}
