#include "quadctl/control/types.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "quadctl/control.hpp"

namespace quadctl {
namespace {

TEST(ControllerState, PacksAndUnpacksEveryField) {
  ControllerState<double> s;
  s.estimates.thrust = 1.25;
  s.estimates.torque = Vector3d(1e-3, 2e-3, 3e-3);
  s.estimates.coupling = Vector3d(-0.1, 0.2, -0.3);
  s.filter = Vector4d(0.01, -0.02, 0.03, -0.04);
  const auto v = s.to_vector();
  static_assert(ControllerState<double>::kStateSize == 11, "7 estimates + 4 filter states");
  ASSERT_EQ(v.size(), 11);
  EXPECT_DOUBLE_EQ(v[0], 1.25);
  EXPECT_DOUBLE_EQ(v[3], 3e-3);
  EXPECT_DOUBLE_EQ(v[6], -0.3);
  EXPECT_DOUBLE_EQ(v[10], -0.04);
  const auto back = ControllerState<double>::from_vector(v);
  EXPECT_EQ(back.to_vector(), v);
  EXPECT_EQ(back.estimates.torque, s.estimates.torque);
  EXPECT_EQ(back.filter, s.filter);
}

TEST(CoefficientEstimates, FromParamsUsesCorrectedRho) {
  RigidBodyParams<double> p;
  p.inertia = Vector3d(3e-3, 4e-3, 6e-3);
  const auto c = CoefficientEstimates<double>::from_params(p);
  EXPECT_DOUBLE_EQ(c.thrust, p.mass);
  EXPECT_DOUBLE_EQ(c.coupling[0], (4e-3 - 6e-3) / 3e-3);
  EXPECT_DOUBLE_EQ(c.coupling[1], (6e-3 - 3e-3) / 4e-3);
  EXPECT_DOUBLE_EQ(c.coupling[2], (3e-3 - 4e-3) / 6e-3);
}

TEST(CoefficientEstimates, IndexFollowsCoefficientOrderAndMatchesToVector) {
  CoefficientEstimates<double> c;
  c.thrust = 1.5;
  c.torque = Vector3d(2.0, 3.0, 4.0);
  c.coupling = Vector3d(-0.5, 0.25, -0.125);
  const Vector7<double> v = c.to_vector();
  for (int i = 0; i < kCoefficientCount; ++i)
    EXPECT_EQ(c[i], v[i]) << i;
  EXPECT_EQ(c[static_cast<int>(Coefficient::kTorqueZ)], 4.0);
  EXPECT_EQ(c[static_cast<int>(Coefficient::kCouplingX)], -0.5);
  c[0] = 7.0;
  c[3] = 8.0;
  c[6] = 9.0;
  EXPECT_EQ(c.thrust, 7.0);
  EXPECT_EQ(c.torque[2], 8.0);
  EXPECT_EQ(c.coupling[2], 9.0);
}

TEST(BacksteppingGains, DefaultsAreSectionFourAndValidationNamesTheField) {
  BacksteppingGains<double> g;
  EXPECT_DOUBLE_EQ(g.k1[1], 6.37);
  EXPECT_DOUBLE_EQ(g.k2[2], 2.00);
  EXPECT_DOUBLE_EQ(g.angle[2], 6.0);
  EXPECT_DOUBLE_EQ(g.rate[0], 10.0);
  EXPECT_TRUE(g.check().ok());
  g.rate[1] = -1.0;
  const auto e = g.check();
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.message(), "field `k6`: expected a finite value > 0, got -1");
}

TEST(AdaptationGains, CheckNamesChannel) {
  AdaptationGains<double> a;
  a.set_rates(1.5, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(a[Coefficient::kThrust].rate, 1.5);
  EXPECT_DOUBLE_EQ(a[Coefficient::kTorqueZ].rate, 1.0);
  EXPECT_TRUE(a.check().ok());
  a[Coefficient::kCouplingY].leakage = -0.5;
  EXPECT_EQ(a.check().message(),
            "field `coupling_y.leakage`: expected a finite value >= 0, got -0.5");
}

TEST(CoefficientBounds, RejectsInvertedBounds) {
  CoefficientBounds<float> b;
  EXPECT_TRUE(b.check().ok());
  b.upper[2] = -2.0F;
  EXPECT_FALSE(b.check().ok());
}

TEST(ThrustLimits, NameTheFieldAndTheExpectation) {
  EXPECT_TRUE(check_thrust_limits(0.0, 24.5, 9.8).ok());
  EXPECT_EQ(check_thrust_limits(-1.0, 24.5, 9.8).message(),
            "field `min_thrust`: expected a finite value >= 0, got -1");
  EXPECT_EQ(check_thrust_limits(5.0, 5.0, 9.8).message(),
            "field `max_thrust`: expected a finite value > min_thrust, got 5");
  EXPECT_FALSE(check_thrust_limits(0.0, std::numeric_limits<double>::infinity(), 9.8).ok());
  EXPECT_EQ(check_thrust_limits(0.0, 9.0, 9.8).message(),
            "field `max_thrust`: expected at least the nominal weight nominal.mass * "
            "nominal.gravity, got 9");
}

}  // namespace
}  // namespace quadctl
