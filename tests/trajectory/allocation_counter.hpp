// Counting global operator new for the trajectory tests' "does not allocate" checks: counts every
// heap allocation, Eigen's or not. Replacement operator new/delete cannot be inline, so include
// this header in exactly one translation unit of a test executable (each trajectory test is one),
// after defining EIGEN_RUNTIME_NO_MALLOC and before anything includes Eigen.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdlib>
#include <new>

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "define EIGEN_RUNTIME_NO_MALLOC before including allocation_counter.hpp"
#endif

namespace quadctl {
namespace test {

inline std::atomic<long> g_allocations{0};

/// Heap allocations made while running `body`, with Eigen's own allocation forbidden meanwhile
/// (an Eigen allocation asserts in debug builds).
template <typename Body>
long allocations_during(Body&& body) {
  const long before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  body();
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocations.load() - before;
}

}  // namespace test
}  // namespace quadctl

// GCC cannot see that the replaced operator new below is malloc-based.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  ++quadctl::test::g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
