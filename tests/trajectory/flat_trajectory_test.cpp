#define EIGEN_RUNTIME_NO_MALLOC
#include "quadctl/trajectory/flat_trajectory.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "trajectory/allocation_counter.hpp"
#include "trajectory/test_support.hpp"

namespace quadctl {
namespace {

using test::end_derivative;
using test::kPi;
using test::paper_waypoints;

/// Paper Section 4 yaw: [0, 0, pi/9, 0, pi/9, 0, pi/9, 0] at t = 0, 5, ..., 35.
std::vector<YawWaypoint<double>> paper_yaw() {
  const double values[] = {0, 0, kPi / 9, 0, kPi / 9, 0, kPi / 9, 0};
  std::vector<YawWaypoint<double>> yaw(8);
  for (int i = 0; i < 8; ++i) {
    yaw[i].time = 5.0 * i;
    yaw[i].yaw = values[i];
  }
  return yaw;
}

FlatTrajectoryOptions<double> paper_options() {
  FlatTrajectoryOptions<double> options;
  options.yaw_rest_at_waypoints = true;
  return options;
}

TEST(FlatTrajectory, PaperSectionFourPositionAndYaw) {
  const auto position = paper_waypoints();
  const auto yaw = paper_yaw();
  const auto trajectory = FlatTrajectory<double>::from_waypoints(position, yaw, paper_options());
  const auto reference = minimum_derivative_trajectory(position, 4);
  EXPECT_DOUBLE_EQ(trajectory.start_time(), 0.0);
  EXPECT_DOUBLE_EQ(trajectory.end_time(), 35.0);
  // Yaw: value at each waypoint, zero rate and acceleration (Section 4), C2 everywhere.
  for (std::size_t i = 0; i < yaw.size(); ++i) {
    const auto out = trajectory.sample(yaw[i].time);
    EXPECT_NEAR(out.yaw, yaw[i].yaw, 1e-14);
    EXPECT_NEAR(out.yaw_rate, 0.0, 1e-15);
    EXPECT_NEAR(out.yaw_acceleration, 0.0, 1e-15);
  }
  const auto& yaw_polynomial = trajectory.yaw();
  for (std::size_t k = 1; k < yaw.size() - 1; ++k) {
    for (int j = 0; j <= 2; ++j) {
      EXPECT_NEAR(end_derivative(yaw_polynomial, k - 1, 1, j)[0],
                  end_derivative(yaw_polynomial, k, 0, j)[0], 1e-14);
    }
  }
  // Fine grid: position columns equal the position polynomial, everything finite, yaw between
  // its neighbouring waypoint values (rest-to-rest quintic blends are monotone).
  for (int step = 0; step <= 35000; ++step) {
    const double t = 1e-3 * step;
    const auto out = trajectory.sample(t);
    ASSERT_TRUE(out.all_finite());
    const auto p = reference.sample(t);
    EXPECT_EQ(out.position, p.col(0));
    EXPECT_EQ(out.snap, p.col(4));
    const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(t / 5.0), 6);
    const double lo = std::min(yaw[i].yaw, yaw[i + 1].yaw);
    const double hi = std::max(yaw[i].yaw, yaw[i + 1].yaw);
    EXPECT_GE(out.yaw, lo - 1e-14);
    EXPECT_LE(out.yaw, hi + 1e-14);
  }
  // A rest-to-rest quintic from 0 to pi/9 over 5 s peaks at 15/8 * (pi/9) / 5 rad/s mid-way.
  EXPECT_NEAR(trajectory.sample(7.5).yaw_rate, 15.0 / 8.0 * (kPi / 9.0) / 5.0, 1e-13);
}

TEST(FlatTrajectory, YawUnwrapsToTheNearestEquivalentAngle) {
  std::vector<WaypointConstraint<double, 3>> position(2);
  position[1].time = 4.0;
  position[1].position = Eigen::Vector3d(1.0, 0.0, 0.0);
  std::vector<YawWaypoint<double>> yaw(5);
  const double values[] = {3.0, -3.0, 2.0 * kPi + 3.1, -7.0 * kPi, 0.5};
  for (int i = 0; i < 5; ++i) {
    yaw[i].time = i;
    yaw[i].yaw = values[i];
  }
  const auto trajectory = FlatTrajectory<double>::from_waypoints(position, yaw);
  // 3 -> -3 is a 0.28 rad turn through pi, not 6 rad back; then 2 pi + 3.1 -> 3.1 + 2 pi n
  // nearest to 2 pi - 3; -7 pi -> pi + 2 pi n nearest; 0.5 -> nearest.
  const double expected[] = {3.0, 2.0 * kPi - 3.0, 3.1, kPi, 0.5};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(trajectory.sample(i).yaw, expected[i], 1e-12) << i;
  }
  for (int i = 1; i < 5; ++i)
    EXPECT_LE(std::fabs(expected[i] - expected[i - 1]), kPi);
  EXPECT_NEAR(unwrap_angle(0.1, 100.0), 0.1 + 16.0 * 2.0 * kPi, 1e-12);
  EXPECT_NEAR(unwrap_angle(-kPi + 0.01, kPi), kPi + 0.01, 1e-12);
}

TEST(FlatTrajectory, YawMayStartEarlierAndEndLaterThanPosition) {
  const auto position = paper_waypoints();
  std::vector<YawWaypoint<double>> yaw(3);
  yaw[0].time = -1.0;
  yaw[1].time = 20.0;
  yaw[1].yaw = 1.0;
  yaw[1].rate = 0.05;
  yaw[2].time = 40.0;
  const auto trajectory = FlatTrajectory<double>::from_waypoints(position, yaw);
  EXPECT_NEAR(trajectory.sample(20.0).yaw, 1.0, 1e-14);
  EXPECT_NEAR(trajectory.sample(20.0).yaw_rate, 0.05, 1e-14);
  // After the position ends the position holds, yaw keeps moving until t = 40.
  const auto late = trajectory.sample(37.0);
  EXPECT_EQ(late.velocity, Eigen::Vector3d::Zero());
  EXPECT_NE(late.yaw_rate, 0.0);
}

TEST(FlatTrajectory, OutsideTheSpanHoldsWithZeroDerivatives) {
  const auto trajectory =
      FlatTrajectory<double>::from_waypoints(paper_waypoints(), paper_yaw(), paper_options());
  const auto before = trajectory.sample(-3.0);
  EXPECT_EQ(before.position, Eigen::Vector3d::Zero());
  EXPECT_EQ(before.snap, Eigen::Vector3d::Zero());
  const auto after = trajectory.sample(1e6);
  EXPECT_NEAR((after.position - Eigen::Vector3d(-2.0, 0.0, 1.0)).norm(), 0.0, 1e-13);
  EXPECT_EQ(after.velocity, Eigen::Vector3d::Zero());
  EXPECT_EQ(after.jerk, Eigen::Vector3d::Zero());
  EXPECT_NEAR(after.yaw, 0.0, 1e-14);
  EXPECT_EQ(after.yaw_rate, 0.0);
  const auto nan = trajectory.sample(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(nan.all_finite());
  EXPECT_EQ(nan.position, before.position);
  const FlatTrajectory<double> empty;
  EXPECT_TRUE(empty.sample(1.0).all_finite());
  EXPECT_EQ(empty.sample(1.0).position, Eigen::Vector3d::Zero());
}

TEST(FlatTrajectory, SampleDoesNotAllocate) {
  const auto trajectory =
      FlatTrajectory<double>::from_waypoints(paper_waypoints(), paper_yaw(), paper_options());
  double sum = 0.0;
  EXPECT_EQ(test::allocations_during([&] {
              for (int i = -10; i < 400; ++i) {
                const auto out = trajectory.sample(0.1 * i);
                sum += out.position.sum() + out.snap.sum() + out.yaw_acceleration;
              }
            }),
            0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(FlatTrajectory, FloatInstantiation) {
  const auto wd = paper_waypoints();
  std::vector<WaypointConstraint<float, 3>> wf(wd.size());
  for (std::size_t i = 0; i < wd.size(); ++i) {
    wf[i].time = static_cast<float>(wd[i].time);
    wf[i].position = wd[i].position.cast<float>();
    wf[i].velocity = wd[i].velocity->cast<float>();
  }
  std::vector<YawWaypoint<float>> yf;
  for (const auto& y : paper_yaw()) {
    YawWaypoint<float> w;
    w.time = static_cast<float>(y.time);
    w.yaw = static_cast<float>(y.yaw);
    yf.push_back(w);
  }
  FlatTrajectoryOptions<float> options;
  options.yaw_rest_at_waypoints = true;
  const auto tf = FlatTrajectory<float>::from_waypoints(wf, yf, options);
  const auto td = FlatTrajectory<double>::from_waypoints(wd, paper_yaw(), paper_options());
  for (double t = 0.0; t <= 35.0; t += 0.1) {
    const auto a = td.sample(t);
    const auto b = tf.sample(static_cast<float>(t));
    EXPECT_LT((b.position.cast<double>() - a.position).norm(), 1e-5);
    EXPECT_LT((b.acceleration.cast<double>() - a.acceleration).norm(), 1e-5);
    EXPECT_NEAR(b.yaw, a.yaw, 1e-5);
    EXPECT_NEAR(b.yaw_acceleration, a.yaw_acceleration, 1e-5);
  }
}

void expect_error(const std::vector<WaypointConstraint<double, 3>>& position,
                  const std::vector<YawWaypoint<double>>& yaw,
                  const FlatTrajectoryOptions<double>& options, const char* field,
                  const char* expectation_part) {
  FlatTrajectory<double> out;
  const auto error = FlatTrajectory<double>::build(position, yaw, options, out);
  ASSERT_TRUE(error) << field;
  EXPECT_STREQ(error.field, field);
  EXPECT_NE(std::string(error.expected).find(expectation_part), std::string::npos)
      << error.message();
  EXPECT_TRUE(out.position().empty());
  EXPECT_THROW((void)FlatTrajectory<double>::from_waypoints(position, yaw, options),
               InvalidArgument);
}

TEST(FlatTrajectory, RejectsBadInputNamingTheYawWaypoint) {
  const auto position = paper_waypoints();
  const auto options = paper_options();
  auto yaw = paper_yaw();
  yaw[0].time = 0.5;  // starts after the position
  expect_error(position, yaw, options, "yaw_waypoints[0].time", "cover the position time span");
  yaw = paper_yaw();
  yaw.back().time = 34.0;  // ends before
  expect_error(position, yaw, options, "yaw_waypoints[7].time", "cover the position time span");
  yaw = paper_yaw();
  yaw[3].yaw = std::numeric_limits<double>::quiet_NaN();
  expect_error(position, yaw, options, "yaw_waypoints[3].yaw", "finite");
  yaw = paper_yaw();
  yaw[2].time = 5.0;
  expect_error(position, yaw, options, "yaw_waypoints[2].time", "strictly increasing");
  yaw = paper_yaw();
  yaw[4].rate = std::numeric_limits<double>::infinity();
  expect_error(position, yaw, options, "yaw_waypoints[4].rate", "finite");
  expect_error(position, {paper_yaw()[0]}, options, "yaw_waypoints.size", "at least 2");
  auto order2 = options;
  order2.yaw_order = 2;
  expect_error(position, paper_yaw(), order2, "options.yaw_order", "yaw_rest_at_waypoints");
  order2.yaw_rest_at_waypoints = false;
  yaw = paper_yaw();
  yaw[1].acceleration = 0.0;
  expect_error(position, yaw, order2, "yaw_waypoints[1].acceleration", "below the minimised order");
  auto bad_position = position;
  bad_position[2].position[1] = std::numeric_limits<double>::infinity();
  expect_error(bad_position, paper_yaw(), options, "waypoints[2].position[1]", "finite");
  auto order5 = options;
  order5.position_order = 5;
  expect_error(position, paper_yaw(), order5, "options.position_order", "2, 3 or 4");
}

}  // namespace
}  // namespace quadctl
