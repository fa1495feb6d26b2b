#include "quadctl/core/types.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace quadctl {
namespace {

TEST(ClampFinite, MapsNanToLowerBoundAndClampsBothSides) {
  EXPECT_EQ(clamp_finite(std::numeric_limits<double>::quiet_NaN(), -1.0, 1.0), -1.0);
  EXPECT_EQ(clamp_finite(2.0, -1.0, 1.0), 1.0);
  EXPECT_EQ(clamp_finite(-3.0, -1.0, 1.0), -1.0);
  EXPECT_EQ(clamp_finite(0.25, -1.0, 1.0), 0.25);
  EXPECT_EQ(clamp_finite(std::numeric_limits<float>::infinity(), 0.0F, 5.0F), 5.0F);
}

TEST(AllFinite, DetectsNanAndInfInFixedSizeVectors) {
  Vector3d v(1.0, 2.0, 3.0);
  EXPECT_TRUE(all_finite(v));
  v[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(all_finite(v));
  Vector4f w = Vector4f::Zero();
  w[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(all_finite(w));
}

TEST(UnitZ, IsTheThirdBasisVector) {
  EXPECT_EQ(unit_z<double>(), Vector3d(0, 0, 1));
  EXPECT_EQ(unit_z<float>().norm(), 1.0F);
}

}  // namespace
}  // namespace quadctl
