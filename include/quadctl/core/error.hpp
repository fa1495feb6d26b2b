// Error types. Setup code reports problems as a ValidationError (non-throwing form, usable with
// -fno-exceptions) and the throwing form wraps it into quadctl::InvalidArgument.
#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace quadctl {

/// What is wrong with one input field. Empty (`ok()`) when nothing is wrong. Fixed-size storage so
/// that the non-throwing validation path does not allocate.
struct ValidationError {
  static constexpr int kFieldCapacity = 96;
  char field[kFieldCapacity] = {};  ///< e.g. "mass" or "waypoints[3].time"
  double value = 0.0;               ///< the offending value
  const char* expected = "";        ///< e.g. "a finite value > 0"

  bool ok() const noexcept { return field[0] == '\0'; }
  explicit operator bool() const noexcept { return !ok(); }

  /// "field `mass`: expected a finite value > 0, got -1"
  std::string message() const {
    char number[64];
    std::snprintf(number, sizeof(number), "%.17g", value);
    return std::string("field `") + field + "`: expected " + expected + ", got " + number;
  }

  static ValidationError make(const char* field_name, double bad_value,
                              const char* expectation) noexcept {
    ValidationError error;
    std::snprintf(error.field, sizeof(error.field), "%s", field_name);
    error.value = bad_value;
    error.expected = expectation;
    return error;
  }

  /// Prefix the field with a container path: "waypoints[3]" + "time" -> "waypoints[3].time".
  ValidationError& within(const char* container, int index = -1) noexcept {
    char joined[kFieldCapacity];
    // Over-long paths are truncated to the fixed capacity (by design); using the return value
    // also keeps GCC's -Wformat-truncation quiet about that intended truncation.
    const int written =
        index >= 0 ? std::snprintf(joined, sizeof(joined), "%s[%d].%s", container, index, field)
                   : std::snprintf(joined, sizeof(joined), "%s.%s", container, field);
    if (written < 0) return *this;  // encoding error: keep the field as it was
    std::snprintf(field, sizeof(field), "%s", joined);
    return *this;
  }
};

/// Checks a value is finite and strictly positive; returns an empty error when it is.
inline ValidationError check_positive(const char* field, double value) noexcept {
  if (!std::isfinite(value) || !(value > 0.0)) {
    return ValidationError::make(field, value, "a finite value > 0");
  }
  return {};
}

/// Checks a value is finite and >= 0.
inline ValidationError check_non_negative(const char* field, double value) noexcept {
  if (!std::isfinite(value) || !(value >= 0.0)) {
    return ValidationError::make(field, value, "a finite value >= 0");
  }
  return {};
}

/// Checks a value is finite.
inline ValidationError check_finite(const char* field, double value) noexcept {
  if (!std::isfinite(value)) return ValidationError::make(field, value, "a finite value");
  return {};
}

/// Invalid setup input: a message naming the field, the value and what was expected.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
  explicit InvalidArgument(const ValidationError& error) : std::invalid_argument(error.message()) {}
};

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#define QUADCTL_HAS_EXCEPTIONS 1
/// Throwing form of a validation: throws InvalidArgument when `error` is set.
inline void throw_if_invalid(const ValidationError& error) {
  if (error) throw InvalidArgument(error);
}
#else
#define QUADCTL_HAS_EXCEPTIONS 0
#endif

}  // namespace quadctl
