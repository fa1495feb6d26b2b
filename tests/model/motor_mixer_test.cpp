// Tests of model/motor_mixer.hpp: eq (14), its inverse, and the saturation priority of
// clang-format off
#include "support/eigen_no_malloc.hpp"  // must come before any Eigen header
// clang-format on
// allocate_saturated() as properties over random wrenches.
#include "quadctl/model/motor_mixer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "model/scalar_types.hpp"

namespace quadctl {
namespace {

using quadctl_test::round_off;

template <typename Scalar>
class MotorMixerTest : public ::testing::Test {};
TYPED_TEST_SUITE(MotorMixerTest, quadctl_test::Scalars, quadctl_test::ScalarName);

TYPED_TEST(MotorMixerTest, ForwardIsTheMatrixOfEquation14) {
  using S = TypeParam;
  const RotorParams<S> rotor;
  const double kf = rotor.thrust_coefficient, km = rotor.moment_coefficient, d = rotor.arm_length;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> speed(0.0, 7000.0);
  for (int i = 0; i < 200; ++i) {
    Vector4d w2;
    for (int k = 0; k < 4; ++k)
      w2[k] = std::pow(speed(rng), 2);
    const Wrench<S> got = wrench_from_squared_speeds(Vector4<S>(w2.template cast<S>()), rotor);
    // Written from eq (14) row by row: F = kF sum, tau_x = d kF (w2^2 - w4^2),
    // tau_y = d kF (w3^2 - w1^2), tau_z = kM (-w1^2 + w2^2 - w3^2 + w4^2).
    const double f = kf * w2.sum(), tx = d * kf * (w2[1] - w2[3]), ty = d * kf * (w2[2] - w2[0]),
                 tz = km * (-w2[0] + w2[1] - w2[2] + w2[3]);
    const double scale = kf * 4 * 4.9e7;
    EXPECT_NEAR(got.thrust, f, 1e-6 * scale);
    EXPECT_NEAR(got.torque[0], tx, 1e-6 * scale);
    EXPECT_NEAR(got.torque[1], ty, 1e-6 * scale);
    EXPECT_NEAR(got.torque[2], tz, 1e-6 * scale);
    const Vector4<S> via_matrix = mixer_matrix(rotor) * Vector4<S>(w2.template cast<S>());
    EXPECT_NEAR(via_matrix[0], got.thrust, S(1e-5) * S(scale));
    EXPECT_LE((via_matrix.template tail<3>() - got.torque).cwiseAbs().maxCoeff(),
              S(1e-5) * S(scale));
  }
  // Signs: speeding up rotor 2 rolls positive, rotor 3 pitches positive, rotors 2 and 4 yaw
  // positive (the matrix of (14); the text above (14) has the yaw signs reversed).
  const Vector4<S> base = Vector4<S>::Constant(S(2e7));
  const Wrench<S> w0 = wrench_from_squared_speeds(base, rotor);
  auto bumped = [&](int k) {
    Vector4<S> u = base;
    u[k] += S(1e6);
    return wrench_from_squared_speeds(u, rotor);
  };
  EXPECT_GT(bumped(1).torque[0], w0.torque[0]);
  EXPECT_GT(bumped(2).torque[1], w0.torque[1]);
  EXPECT_GT(bumped(1).torque[2], w0.torque[2]);
  EXPECT_GT(bumped(3).torque[2], w0.torque[2]);
  EXPECT_LT(bumped(0).torque[2], w0.torque[2]);
  EXPECT_LT(bumped(2).torque[2], w0.torque[2]);
}

TYPED_TEST(MotorMixerTest, InverseRoundTrips) {
  using S = TypeParam;
  RotorParams<S> rotor;
  rotor.arm_length = S(0.225);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // The closed-form inverse is the inverse of the matrix.
  const Eigen::Matrix4d m = mixer_matrix(rotor).template cast<double>();
  for (int i = 0; i < 300; ++i) {
    Wrench<S> w;
    w.thrust = S(10 + 8 * u(rng));
    w.torque = Vector3d(0.5 * u(rng), 0.5 * u(rng), 0.05 * u(rng)).template cast<S>();
    const Vector4<S> sq = squared_speeds_from_wrench(w, rotor);
    const Wrench<S> back = wrench_from_squared_speeds(sq, rotor);
    EXPECT_NEAR(back.thrust, w.thrust, S(10) * round_off<S>() * S(20));
    EXPECT_LE((back.torque - w.torque).cwiseAbs().maxCoeff(), S(10) * round_off<S>() * S(20));
    Vector4d wrench_vector(double(w.thrust), double(w.torque[0]), double(w.torque[1]),
                           double(w.torque[2]));
    const Vector4d reference = m.inverse() * wrench_vector;
    EXPECT_LE((sq.template cast<double>() - reference).cwiseAbs().maxCoeff(),
              1e-5 * reference.cwiseAbs().maxCoeff());
    // Squared speeds -> wrench -> squared speeds.
    Vector4<S> speeds2;
    for (int k = 0; k < 4; ++k)
      speeds2[k] = S(std::pow(3000 + 3000 * u(rng), 2));
    const Vector4<S> again =
        squared_speeds_from_wrench(wrench_from_squared_speeds(speeds2, rotor), rotor);
    EXPECT_LE((again - speeds2).cwiseAbs().maxCoeff(), S(50) * round_off<S>() * S(4.9e7));
  }
}

// Property check of allocate_saturated over random requests, for a rotor with a non-zero idle
// speed (both bounds active). Every result must respect the limits; feasible requests are met
// exactly; infeasible ones give up yaw first, then move thrust, and scale roll/pitch last.
template <typename S>
void check_allocation_properties(std::uint32_t seed, const RotorParams<S>& rotor,
                                 double torque_factor) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double lo = double(rotor.min_speed) * double(rotor.min_speed);
  const double hi = double(rotor.max_speed) * double(rotor.max_speed);
  const double f_max = 4 * double(rotor.thrust_coefficient) * hi;
  const double tol_f = (std::is_same<S, float>::value ? 2e-5 : 1e-10) * f_max;
  const double tol_t = tol_f * double(rotor.arm_length);
  const double tol_u = (std::is_same<S, float>::value ? 1e-5 : 1e-10) * hi;
  // Torque scale relative to the largest roll/pitch torque the speed range can hold.
  const double torque_scale =
      torque_factor * (hi - lo) * double(rotor.arm_length) * double(rotor.thrust_coefficient);
  int counts[4] = {0, 0, 0, 0};  // exact, yaw reduced, thrust moved, roll/pitch scaled
  for (int i = 0; i < 4000; ++i) {
    Wrench<S> request;
    request.thrust = S(f_max * (0.55 + 0.6 * u(rng)));
    request.torque =
        Vector3d(torque_scale * u(rng), torque_scale * u(rng), 0.2 * torque_scale * u(rng))
            .template cast<S>();
    const Allocation<S> a = allocate_saturated(request, rotor);
    const Vector4d sq = a.squared_speeds.template cast<double>();
    // Always within limits, and consistent.
    ASSERT_GE(sq.minCoeff(), lo - tol_u);
    ASSERT_LE(sq.maxCoeff(), hi + tol_u);
    ASSERT_GE(double(a.speeds.minCoeff()), double(rotor.min_speed) * (1 - 1e-6));
    ASSERT_LE(double(a.speeds.maxCoeff()), double(rotor.max_speed) * (1 + 1e-6));
    ASSERT_TRUE(a.achieved.all_finite());
    const Wrench<S> eq14 = wrench_from_squared_speeds(a.squared_speeds, rotor);
    ASSERT_EQ(a.achieved.thrust, eq14.thrust);
    const Vector4d ideal = squared_speeds_from_wrench(request, rotor).template cast<double>();
    const bool feasible = ideal.minCoeff() >= lo + tol_u && ideal.maxCoeff() <= hi - tol_u;
    const double df = double(a.achieved.thrust) - double(request.thrust);
    const Vector3d dt = (a.achieved.torque - request.torque).template cast<double>();
    EXPECT_GE(a.yaw_scale, S(0));
    EXPECT_LE(a.yaw_scale, S(1));
    // Yaw is never reversed.
    EXPECT_GE(double(a.achieved.torque[2]) * double(request.torque[2]),
              -tol_t * std::abs(double(request.torque[2])));
    if (feasible) {
      ++counts[0];
      EXPECT_FALSE(a.saturated);
      EXPECT_LE(std::abs(df), tol_f);
      EXPECT_LE(dt.cwiseAbs().maxCoeff(), tol_t);
      continue;
    }
    if (ideal.minCoeff() < lo - tol_u || ideal.maxCoeff() > hi + tol_u) {
      EXPECT_TRUE(a.saturated);
    }
    if (!a.saturated) continue;  // within the round-off band of the limits
    EXPECT_TRUE(a.report().has(StatusFlag::kMotorSaturated));
    // Roll/pitch spread: the spread (max - min) of the roll/pitch part of the squared speeds.
    const double bx = double(request.torque[0]) /
                      (2 * double(rotor.arm_length) * double(rotor.thrust_coefficient));
    const double by = double(request.torque[1]) /
                      (2 * double(rotor.arm_length) * double(rotor.thrust_coefficient));
    const double spread = 2 * std::max(std::abs(bx), std::abs(by));
    if (spread <= (hi - lo) * (1 - 1e-6)) {
      // Roll/pitch torque is kept exactly whenever it fits the speed range.
      EXPECT_FALSE(a.roll_pitch_reduced);
      EXPECT_LE(std::abs(dt[0]), tol_t);
      EXPECT_LE(std::abs(dt[1]), tol_t);
      if (!a.thrust_changed) {
        ++counts[1];
        // Yaw gave way alone: thrust exact, yaw reduced to the largest fraction that fits, so
        // some rotor sits on a bound.
        EXPECT_TRUE(a.yaw_reduced);
        EXPECT_LE(std::abs(df), tol_f);
        EXPECT_LT(a.yaw_scale, S(1));
        EXPECT_NEAR(double(a.achieved.torque[2]), double(a.yaw_scale) * double(request.torque[2]),
                    tol_t);
        const bool on_bound = sq.minCoeff() <= lo + 2 * tol_u || sq.maxCoeff() >= hi - 2 * tol_u;
        EXPECT_TRUE(on_bound) << sq.transpose();
      } else {
        ++counts[2];
        // Thrust moved by the least amount: a larger move is never needed, so with yaw removed
        // some rotor sits exactly on the bound the thrust was pushed off.
        const Vector4d zero_yaw_ideal =
            ideal - Vector4d(-1, 1, -1, 1) *
                        (double(request.torque[2]) / (4 * double(rotor.moment_coefficient)));
        const double collective_needed_lo = lo - (zero_yaw_ideal.minCoeff() - ideal.mean());
        const double collective_needed_hi = hi - (zero_yaw_ideal.maxCoeff() - ideal.mean());
        const double collective =
            double(a.achieved.thrust) / (4 * double(rotor.thrust_coefficient));
        const double expected =
            std::min(std::max(ideal.mean(), collective_needed_lo), collective_needed_hi);
        EXPECT_NEAR(collective, expected, 2 * tol_u);
        EXPECT_TRUE(a.report().has(StatusFlag::kThrustClamped));
      }
    } else {
      ++counts[3];
      // Roll/pitch alone does not fit: scaled with its direction kept, yaw dropped.
      EXPECT_TRUE(a.roll_pitch_reduced);
      EXPECT_TRUE(a.report().has(StatusFlag::kRollPitchReduced));
      EXPECT_LT(a.roll_pitch_scale, S(1));
      const Vector3d got = a.achieved.torque.template cast<double>();
      const double cross = got[0] * double(request.torque[1]) - got[1] * double(request.torque[0]);
      EXPECT_LE(std::abs(cross),
                1e-4 * std::hypot(double(request.torque[0]), double(request.torque[1])) *
                        std::hypot(got[0], got[1]) +
                    tol_t * tol_t);
      EXPECT_GE(got[0] * double(request.torque[0]) + got[1] * double(request.torque[1]), 0.0);
      EXPECT_NEAR(std::hypot(got[0], got[1]),
                  double(a.roll_pitch_scale) *
                      std::hypot(double(request.torque[0]), double(request.torque[1])),
                  tol_t);
      EXPECT_LE(std::abs(got[2]), tol_t);
    }
  }
  // Each branch of the rule was exercised.
  for (int k = 0; k < 4; ++k)
    EXPECT_GT(counts[k], 50) << "branch " << k;
  std::printf("seed %u: exact %d, yaw reduced %d, thrust moved %d, roll/pitch scaled %d\n", seed,
              counts[0], counts[1], counts[2], counts[3]);
}

TYPED_TEST(MotorMixerTest, SaturationPriorityOverRandomWrenches) {
  using S = TypeParam;
  RotorParams<S> rotor;
  rotor.arm_length = S(0.225);
  rotor.min_speed = S(1200);
  check_allocation_properties<S>(1234, rotor, 1.5);
  rotor.min_speed = S(0);  // the paper's rotor: no idle speed
  rotor.arm_length = S(0.5);
  check_allocation_properties<S>(4321, rotor, 1.5);
}

TYPED_TEST(MotorMixerTest, HoverAllocationIsExact) {
  using S = TypeParam;
  const RotorParams<S> rotor;
  Wrench<S> hover;
  hover.thrust = S(9.8);
  const Allocation<S> a = allocate_saturated(hover, rotor);
  EXPECT_FALSE(a.saturated);
  EXPECT_TRUE(a.report().ok());
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(a.speeds[k], S(4463.2), S(0.5));
}

TYPED_TEST(MotorMixerTest, NonFiniteRequestGivesIdleSpeedsAndFlags) {
  using S = TypeParam;
  RotorParams<S> rotor;
  rotor.min_speed = S(1000);
  Wrench<S> bad;
  bad.thrust = S(5);
  bad.torque[1] = std::numeric_limits<S>::quiet_NaN();
  const Allocation<S> a = allocate_saturated(bad, rotor);
  EXPECT_TRUE(a.saturated);
  EXPECT_LE((a.speeds - Vector4<S>::Constant(S(1000))).cwiseAbs().maxCoeff(), S(1e-3));
  EXPECT_TRUE(a.achieved.all_finite());
  EXPECT_TRUE(a.report().has(StatusFlag::kMotorSaturated));
}

TYPED_TEST(MotorMixerTest, NoHeapAllocation) {
  using S = TypeParam;
  const RotorParams<S> rotor;
  Wrench<S> w;
  w.thrust = S(30);
  w.torque = Vector3<S>(S(1), S(-1), S(0.1));
  Allocation<S> a;
  Wrench<S> back;
  Vector4<S> sq;
  Matrix4<S> m;
  const int allocations = quadctl_test::eigen_allocations_during([&] {
    m = mixer_matrix(rotor);
    sq = squared_speeds_from_wrench(w, rotor);
    back = wrench_from_squared_speeds(sq, rotor);
    a = allocate_saturated(w, rotor);
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(a.saturated);
  EXPECT_TRUE(m.allFinite() && back.all_finite());
}

}  // namespace
}  // namespace quadctl
