// Counts every call to the global operator new (scalar and array) made on each thread, to show
// that a piece of code allocates nothing. Include it in exactly one translation unit of a test
// executable: it replaces the global allocation functions. malloc itself is not counted (the
// core never calls it; a test that cares can check with a malloc hook).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

namespace lqdg_test {
inline thread_local long t_allocations = 0;
/// operator new calls on the calling thread so far.
inline long thread_allocations() { return t_allocations; }
}  // namespace lqdg_test

// The replacement pairs operator new with malloc and operator delete with free on purpose.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  ++lqdg_test::t_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++lqdg_test::t_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
