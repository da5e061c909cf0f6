#pragma once
// A global operator new that counts allocations, for the allocation tests. Include it in
// exactly one translation unit of a test binary (it replaces operator new for the whole
// program, which is why each allocation test is a binary of its own).
#include <atomic>
#include <cstdlib>
#include <new>

namespace aos::testing_support {
inline std::atomic<long> g_allocations{0};
}  // namespace aos::testing_support

// Our operator new is malloc, so free is the matching release (GCC 12 cannot always see
// that through inlined standard containers and warns).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  ++aos::testing_support::g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
