// Scalar types and tolerances shared by the model tests.
#pragma once

#include <gtest/gtest.h>

#include <type_traits>

namespace quadctl_test {

using Scalars = ::testing::Types<float, double>;

/// Tolerance for identities that hold to round-off: float-sized for float, tighter for double.
template <typename Scalar>
constexpr Scalar round_off() {
  return std::is_same<Scalar, float>::value ? Scalar(2e-5) : Scalar(1e-11);
}

/// Tolerance for comparisons against a double-precision reference (finite differences etc.).
template <typename Scalar>
constexpr double reference_tol() {
  return std::is_same<Scalar, float>::value ? 2e-5 : 1e-8;
}

class ScalarName {
 public:
  template <typename T>
  static std::string GetName(int) {
    return std::is_same<T, float>::value ? "float" : "double";
  }
};

}  // namespace quadctl_test
