// Heap-allocation guard for Eigen, usable in optimised (NDEBUG) builds.
//
// Include this header FIRST in a test translation unit, before any Eigen or quadctl header.
// It defines EIGEN_RUNTIME_NO_MALLOC and replaces eigen_assert with a counter, because the
// stock eigen_assert compiles to nothing under NDEBUG and the guard would then never fire.
// Eigen allocates through std::malloc, so a replaced operator new would not see it.
#pragma once

#ifdef EIGEN_CORE_H
#error "eigen_no_malloc.hpp must be included before any Eigen header"
#endif

#define EIGEN_RUNTIME_NO_MALLOC

namespace quadctl_test {
/// Number of failed eigen_assert checks (including "heap allocation is forbidden").
inline int& eigen_assert_failures() {
  static int failures = 0;
  return failures;
}
}  // namespace quadctl_test

#define eigen_assert(x)                                                   \
  do {                                                                    \
    if (!static_cast<bool>(x)) ++::quadctl_test::eigen_assert_failures(); \
  } while (false)

#include <Eigen/Core>

namespace quadctl_test {

/// Runs `body` with Eigen heap allocation forbidden; returns how many allocations (or other
/// eigen_assert failures) happened inside.
template <typename Body>
int eigen_allocations_during(const Body& body) {
  const int before = eigen_assert_failures();
  Eigen::internal::set_is_malloc_allowed(false);
  body();
  Eigen::internal::set_is_malloc_allowed(true);
  return eigen_assert_failures() - before;
}

}  // namespace quadctl_test
