// trajectory/flat_reference.hpp (owned by the controller work, tested here).
#include "quadctl/trajectory/flat_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "quadctl/model/euler_zxy.hpp"

namespace quadctl {
namespace {

// A smooth force history with all components moving, and a moving yaw.
struct ForceHistory {
  Vector3d f(double t) const {
    return {1.5 * std::sin(0.9 * t) + 0.3, -2.0 * std::cos(1.3 * t), 9.8 + 1.2 * std::sin(2.1 * t)};
  }
  Vector3d df(double t) const {
    return {1.35 * std::cos(0.9 * t), 2.6 * std::sin(1.3 * t), 2.52 * std::cos(2.1 * t)};
  }
  Vector3d ddf(double t) const {
    return {-1.215 * std::sin(0.9 * t), 3.38 * std::cos(1.3 * t), -5.292 * std::sin(2.1 * t)};
  }
  double yaw(double t) const { return 0.7 * std::sin(0.5 * t); }
  double dyaw(double t) const { return 0.35 * std::cos(0.5 * t); }
  double ddyaw(double t) const { return -0.175 * std::sin(0.5 * t); }
};

// Independent angles: build the desired rotation from b3 = f/|f| and the heading (second body
// axis in the vertical plane of psi + 90 deg) and invert eq (3) with the model's routine.
Eigen::Vector2d independent_angles(const Vector3d& f, double yaw) {
  const Vector3d b3 = f.normalized();
  const Vector3d normal(std::cos(yaw), std::sin(yaw), 0);
  const Vector3d b2 = b3.cross(normal).normalized();
  Matrix3d r;
  r.col(0) = b2.cross(b3);
  r.col(1) = b2;
  r.col(2) = b3;
  const Vector3d e = euler_zxy_from_rotation(r);
  return {e[0], e[1]};
}

TEST(FlatReference, AnglesReproduceTheForceDirection) {
  const ForceHistory h;
  for (double t = 0; t < 10; t += 0.37) {
    const auto rp = roll_pitch_from_force(h.f(t), h.yaw(t));
    EXPECT_TRUE(rp.report.ok());
    const Vector3d axis = thrust_direction(Vector3d(rp.roll, rp.pitch, h.yaw(t)));
    EXPECT_LT((axis - h.f(t).normalized()).norm(), 1e-14);
    const Eigen::Vector2d ind = independent_angles(h.f(t), h.yaw(t));
    EXPECT_NEAR(rp.roll, ind[0], 1e-13);
    EXPECT_NEAR(rp.pitch, ind[1], 1e-13);
  }
}

TEST(FlatReference, DerivativesMatchFiniteDifferencesOfIndependentAngles) {
  const ForceHistory h;
  const double step = 1e-3;
  double worst_rate = 0, worst_acc = 0;
  for (double t = 0.5; t < 10; t += 0.41) {
    const auto rp =
        roll_pitch_from_force(h.f(t), h.df(t), h.ddf(t), h.yaw(t), h.dyaw(t), h.ddyaw(t));
    // 5-point stencils (error O(step^4)) of the independently computed angles.
    Eigen::Vector2d a[5];
    for (int i = 0; i < 5; ++i) {
      const double s = t + (i - 2) * step;
      a[i] = independent_angles(h.f(s), h.yaw(s));
    }
    const Eigen::Vector2d d1 = (a[0] - 8 * a[1] + 8 * a[3] - a[4]) / (12 * step);
    const Eigen::Vector2d d2 =
        (-a[0] + 16 * a[1] - 30 * a[2] + 16 * a[3] - a[4]) / (12 * step * step);
    worst_rate = std::max(
        worst_rate, (d1 - Eigen::Vector2d(rp.roll_rate, rp.pitch_rate)).cwiseAbs().maxCoeff());
    worst_acc = std::max(
        worst_acc,
        (d2 - Eigen::Vector2d(rp.roll_acceleration, rp.pitch_acceleration)).cwiseAbs().maxCoeff());
  }
  std::cout << "[flat_reference] max |analytic - finite difference|: rate " << worst_rate
            << " rad/s, acceleration " << worst_acc << " rad/s^2\n";
  EXPECT_LT(worst_rate, 1e-9);
  EXPECT_LT(worst_acc, 1e-6);
}

TEST(FlatReference, FlatOutputUsesJerkAndSnap) {
  // Circle of radius 1 at 0.8 rad/s: feed-forward force etaddot_d + g a3.
  FlatOutput<double> r;
  const double w = 0.8, t = 1.3;
  r.acceleration = {-w * w * std::cos(w * t), -w * w * std::sin(w * t), 0};
  r.jerk = {w * w * w * std::sin(w * t), -w * w * w * std::cos(w * t), 0};
  r.snap = {std::pow(w, 4) * std::cos(w * t), std::pow(w, 4) * std::sin(w * t), 0};
  r.yaw = 0.2;
  const auto a = roll_pitch_from_flat_output(r, 9.8);
  const auto b = roll_pitch_from_force(Vector3d(r.acceleration + Vector3d(0, 0, 9.8)), r.jerk,
                                       r.snap, 0.2, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(a.roll_rate, b.roll_rate);
  EXPECT_DOUBLE_EQ(a.pitch_acceleration, b.pitch_acceleration);
  EXPECT_GT(std::abs(a.roll_rate), 1e-3);
}

TEST(FlatReference, DegenerateForcesAreClampedAndFlagged) {
  // Horizontal force: pitch argument 1 -> clamped, finite.
  auto rp = roll_pitch_from_force(Vector3d(5.0, 0.0, 0.0), Vector3d(1, 2, 3), Vector3d(1, 1, 1),
                                  0.0, 0.0, 0.0);
  EXPECT_TRUE(rp.report.has(StatusFlag::kAsinClamped));
  EXPECT_TRUE(std::isfinite(rp.pitch) && std::isfinite(rp.roll_rate) &&
              std::isfinite(rp.pitch_acceleration) && std::isfinite(rp.roll_acceleration));
  EXPECT_NEAR(rp.pitch, std::asin(1.0 - 1e-6), 1e-9);
  // Free fall: no direction.
  rp = roll_pitch_from_force(Vector3d(0, 0, 1e-9), 0.3);
  EXPECT_TRUE(rp.report.has(StatusFlag::kAsinClamped));
  EXPECT_EQ(rp.roll, 0.0);
  // NaN force: finite output, flagged.
  rp = roll_pitch_from_force(Vector3d(std::nan(""), 0, 9.8), 0.0);
  EXPECT_TRUE(rp.report.has(StatusFlag::kAsinClamped));
  EXPECT_TRUE(std::isfinite(rp.roll) && std::isfinite(rp.pitch));
}

TEST(FlatReference, FloatAgreesWithDouble) {
  const ForceHistory h;
  const double t = 2.2;
  const auto d = roll_pitch_from_force(h.f(t), h.df(t), h.ddf(t), h.yaw(t), h.dyaw(t), h.ddyaw(t));
  const auto f = roll_pitch_from_force<float>(h.f(t).cast<float>(), h.df(t).cast<float>(),
                                              h.ddf(t).cast<float>(), float(h.yaw(t)),
                                              float(h.dyaw(t)), float(h.ddyaw(t)));
  EXPECT_NEAR(f.roll, d.roll, 1e-5);
  EXPECT_NEAR(f.pitch_rate, d.pitch_rate, 1e-4);
  EXPECT_NEAR(f.roll_acceleration, d.roll_acceleration, 1e-3);
}

}  // namespace
}  // namespace quadctl
