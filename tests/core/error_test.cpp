#include "quadctl/core/error.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace quadctl {
namespace {

TEST(ValidationError, MessageNamesFieldExpectationAndValue) {
  const auto error = check_positive("mass", -1.5);
  ASSERT_TRUE(error);
  EXPECT_EQ(error.message(), "field `mass`: expected a finite value > 0, got -1.5");
}

TEST(ValidationError, ChecksRejectNanZeroAndNegative) {
  EXPECT_TRUE(check_positive("x", 0.0));
  EXPECT_TRUE(check_positive("x", std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(check_non_negative("x", -1e-300));
  EXPECT_FALSE(check_non_negative("x", 0.0));
  EXPECT_TRUE(check_finite("x", std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(check_positive("x", 1e-300));
}

TEST(ValidationError, WithinPrefixesContainerAndIndex) {
  auto error = check_positive("time", -2.0);
  error.within("waypoints", 3);
  EXPECT_STREQ(error.field, "waypoints[3].time");
  error.within("reference");
  EXPECT_STREQ(error.field, "reference.waypoints[3].time");
}

TEST(InvalidArgument, DerivesFromStdInvalidArgumentAndThrowsOnlyWhenSet) {
  EXPECT_NO_THROW(throw_if_invalid(ValidationError{}));
  try {
    throw_if_invalid(check_positive("gravity", 0.0));
    FAIL() << "expected InvalidArgument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gravity"), std::string::npos);
  }
}

}  // namespace
}  // namespace quadctl
