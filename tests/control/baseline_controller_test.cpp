#include "quadctl/control/baseline_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "quadctl/trajectory/flat_reference.hpp"

namespace quadctl {
namespace {

TEST(BaselineController, HoverOnReferenceGivesWeightAndZeroTorque) {
  BaselineController<double> c;
  State<double> s;
  FlatOutput<double> ref;
  const auto r = c.compute(s, ref);
  EXPECT_TRUE(r.report.ok());
  EXPECT_NEAR(r.command.thrust, 1.0 * 9.8, 1e-12);
  EXPECT_NEAR(r.command.torque.norm(), 0.0, 1e-15);
}

TEST(BaselineController, AltitudeErrorIsPdWithFeedForward) {
  BaselineController<double> c;
  State<double> s;
  s.position[2] = -0.1;
  s.velocity[2] = 0.05;
  FlatOutput<double> ref;
  ref.acceleration[2] = 0.3;
  const auto r = c.compute(s, ref);
  // (65): F = -kp e - kv edot + m g + m zddot_d, level attitude -> thrust = F_z.
  EXPECT_NEAR(r.command.thrust, 11.0 * 0.1 - 7.0 * 0.05 + 9.8 + 0.3, 1e-12);
}

TEST(BaselineController, DefaultGainsEqualTheoremOneStiffness) {
  const auto g =
      BaselineGains<double>::equivalent_to(BacksteppingGains<double>{}, RigidBodyParams<double>{});
  const BaselineGains<double> d;
  EXPECT_NEAR((g.kp - d.kp).norm(), 0.0, 1e-12);
  EXPECT_NEAR((g.kv - d.kv).norm(), 0.0, 1e-12);
  EXPECT_NEAR((g.kr - d.kr).norm(), 0.0, 1e-12);
  EXPECT_NEAR((g.kw - d.kw).norm(), 0.0, 1e-12);
  // The payload claim of Figure 5: 0.2 kg * g / kp_z.
  EXPECT_NEAR(0.2 * 9.8 / d.kp[2], 0.178, 5e-4);
}

TEST(BaselineController, RollErrorGivesSineRestoringTorque) {
  BaselineController<double> c;
  State<double> s;
  s.euler[0] = 0.2;
  FlatOutput<double> ref;
  const auto r = c.compute(s, ref);
  // R = Rx(phi), Rd = I: e_R = vee(R - R')/2 = (sin phi, 0, 0).
  EXPECT_NEAR(r.rotation_error[0], std::sin(0.2), 1e-12);
  EXPECT_NEAR(r.rotation_error.tail<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.command.torque[0], -0.8032 * std::sin(0.2), 1e-12);
  // Thrust is F_des projected on the tilted body axis.
  EXPECT_NEAR(r.command.thrust, 9.8 * std::cos(0.2), 1e-12);
}

TEST(BaselineController, YawErrorAndDesiredFrameMatchZxyFlatness) {
  BaselineController<double> c;
  FlatOutput<double> ref;
  ref.yaw = 0.4;
  ref.acceleration = Vector3d(1.0, -0.7, 0.5);
  State<double> s;
  // Independent: the z-x-y angles of F_des/m by eqs (61)-(62) give the desired rotation.
  const Vector3d force = ref.acceleration + Vector3d(0, 0, 9.8);
  const auto rp = roll_pitch_from_force(force, ref.yaw);
  s.euler = Vector3d(rp.roll, rp.pitch, ref.yaw);
  const auto r = c.compute(s, ref);
  EXPECT_NEAR(r.rotation_error.norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.command.thrust, force.norm(), 1e-12);
  // Level vehicle at yaw 0: pure yaw error -sin(psi_d).
  State<double> level;
  FlatOutput<double> yaw_only;
  yaw_only.yaw = 0.4;
  EXPECT_NEAR(c.compute(level, yaw_only).rotation_error[2], -std::sin(0.4), 1e-12);
}

TEST(BaselineController, GyroscopicTermIsCompensated) {
  BaselineController<double> c;
  State<double> s;
  s.euler_rate = Vector3d(0.5, -0.3, 0.0);
  FlatOutput<double> ref;
  const auto r = c.compute(s, ref);
  const Vector3d w = s.euler_rate;  // T = I at zero angles
  const Vector3d gyro = w.cross(Vector3d(3.2e-3, 3.2e-3, 5e-3).cwiseProduct(w));
  EXPECT_NEAR((r.command.torque - (-c.config().gains.kw.cwiseProduct(w) + gyro)).norm(), 0.0,
              1e-12);
}

TEST(BaselineController, BadInputGivesHoverAndStatus) {
  BaselineController<float> c;
  State<float> s;
  FlatOutput<float> ref;
  s.velocity[1] = std::numeric_limits<float>::quiet_NaN();
  auto r = c.compute(s, ref);
  EXPECT_EQ(r.report.status, StepStatus::kInvalidInput);
  EXPECT_TRUE(r.report.has(StatusFlag::kNonFiniteInput));
  EXPECT_NEAR(r.command.thrust, 9.8F, 1e-5F);
  EXPECT_EQ(r.command.torque.norm(), 0.0F);
  s.velocity[1] = 0.0F;
  ref.position[0] = 1e30F;
  EXPECT_EQ(c.compute(s, ref).report.status, StepStatus::kInvalidInput);
  ref.position[0] = 0.0F;
  r = c.step(s, ref, 0.0F);
  EXPECT_TRUE(r.report.has(StatusFlag::kInvalidTimeStep));
  EXPECT_TRUE(c.step(s, ref, -1e-3F).report.has(StatusFlag::kInvalidTimeStep));
  EXPECT_TRUE(c.step(s, ref, 1e-3F).report.ok());
}

TEST(BaselineController, ThrustIsClampedAndTiltFlagged) {
  BaselineController<double> c;
  State<double> s;
  s.position[2] = -10.0;  // 110 N demanded
  FlatOutput<double> ref;
  auto r = c.compute(s, ref);
  EXPECT_DOUBLE_EQ(r.command.thrust, 24.5);
  EXPECT_TRUE(r.report.has(StatusFlag::kThrustClamped));
  State<double> tilted;
  tilted.euler[1] = 1.2;
  EXPECT_TRUE(c.compute(tilted, ref).report.has(StatusFlag::kTiltLimit));
}

TEST(BaselineConfig, ValidateNamesField) {
  BaselineConfig<double> cfg;
  cfg.gains.kv[2] = 0.0;
  EXPECT_THROW(
      {
        try {
          BaselineController<double> c(cfg);
        } catch (const InvalidArgument& e) {
          EXPECT_STREQ(e.what(), "field `gains.kv`: expected a finite value > 0, got 0");
          throw;
        }
      },
      InvalidArgument);
}

}  // namespace
}  // namespace quadctl
