// MocapStateEstimator: the tick order (predict, then fuse what arrived, then state), arrival-time
// stamps with the believed delay, the start-up fallback, the input switch, pending-storage
// overflow, bad samples through the seam, the parameter mapping from SensorConfig, and no heap
// allocation on the per-tick path. The closed loop is in tests/closed_loop/estimator_in_loop_test.
// clang-format off
#include "support/eigen_no_malloc.hpp"  // before any Eigen header: counts allocations under NDEBUG
// clang-format on
#include "quadctl/sim/mocap_state_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <vector>

// GCC cannot see that the replaced operator new below is malloc-based.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
long g_allocations = 0;
}  // namespace

// Counting global operator new: the per-tick path must not allocate through new either.
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace quadctl::sim {
namespace {

constexpr double kTick = 2e-3;  // 500 Hz control

/// A deterministic "truth": a smooth trajectory with its acceleration.
Vector3d truth_position(double t) {
  return Vector3d(0.3 * std::sin(2.0 * t), 0.2 * std::cos(1.5 * t), 1.0 + 0.1 * std::sin(t));
}
Vector3d truth_acceleration(double t) {
  return Vector3d(-1.2 * std::sin(2.0 * t), -0.45 * std::cos(1.5 * t), -0.1 * std::sin(t));
}

MocapEstimatorParamsd params_with_delay(double delay) {
  MocapEstimatorParamsd p;
  p.delay = delay;
  p.imu_delay = 1e-3;
  return p;
}

/// Drives a wrapper exactly as the simulator does and a bare filter in the documented order;
/// both must agree bit for bit.
TEST(MocapStateEstimator, TickOrderIsPredictThenFuseThenStateThenCommand) {
  const double believed = 9e-3;
  MocapStateEstimator wrapped(params_with_delay(believed), true);
  MocapStateEstimator::Filter bare(params_with_delay(believed));
  Stated initial;
  initial.position = truth_position(0.0);
  wrapped.reset(0.0, initial);
  Vector3d u_prev = Vector3d::Zero();
  for (int k = 0; k <= 500; ++k) {
    const double t = k * kTick;
    // Motion capture at 100 Hz with a true delay of 8.33 ms: arrives in (t - tick, t].
    std::vector<MocapMeasurement<double>> mocap;
    for (int j = 0; j < 200; ++j) {
      const double arrival = j * 0.01 + 8.33e-3;
      if (arrival <= t && arrival > t - kTick) {
        MocapMeasurement<double> m;
        m.time = arrival;
        m.position = truth_position(j * 0.01);
        mocap.push_back(m);
        wrapped.on_motion_capture(j * 0.01, arrival, m.position);
      }
    }
    ImuMeasurement<double> imu;
    imu.time = t;
    imu.euler = Vector3d(0.01 * std::sin(t), -0.02, 0.1 * t);
    imu.body_rate = Vector3d(0.01 * std::cos(t), 0.0, 0.1);
    if (k > 0) wrapped.on_imu(t - 1e-3, t, imu.euler, imu.body_rate);

    Measurement measured;  // sensor level: whatever the channels hold, velocity zero
    measured.state.position = Vector3d(7, 7, 7);
    wrapped.estimate(t, measured);

    bare.predict(t, u_prev);
    if (k > 0) bare.update_imu(imu);
    for (const auto& m : mocap)
      bare.update_position(m);
    const Stated expected = bare.state();
    if (bare.initialised()) {
      ASSERT_EQ(measured.state.position, expected.position) << t;
      ASSERT_EQ(measured.state.velocity, expected.velocity) << t;
    } else {
      // Before the first sample: sensor-level position, the initial velocity.
      ASSERT_EQ(measured.state.position, Vector3d(7, 7, 7)) << t;
      ASSERT_EQ(measured.state.velocity, initial.velocity) << t;
    }
    if (k > 0) {
      ASSERT_EQ(measured.state.euler, expected.euler) << t;
      ASSERT_EQ(measured.state.euler_rate, expected.euler_rate) << t;
    }
    u_prev = truth_acceleration(t);
    wrapped.on_command(t, u_prev);
  }
  ASSERT_TRUE(bare.initialised());
  // 8.33 ms true delay: the first sample (captured at 0) is fused at the tick after 8.33 ms.
  EXPECT_EQ(wrapped.filter().diagnostics().fused, bare.diagnostics().fused);
  EXPECT_NEAR(wrapped.filter().diagnostics().delayed_time, 0.99 + 8.33e-3 - believed, 1e-12);
  EstimatorCounters c;
  ASSERT_TRUE(wrapped.counters(c));
  EXPECT_EQ(c.fused, 100);
  EXPECT_EQ(c.rejected(), 0);
  EXPECT_EQ(c.imu_accepted, 500);
  EXPECT_EQ(c.dropped, 0);
  // The estimate tracks the truth (input-driven, delay nearly right): within a few mm.
  EXPECT_LT((wrapped.filter().state().position - truth_position(1.0)).norm(), 3e-3);
}

TEST(MocapStateEstimator, WithoutTheCommandedAccelerationTheInputIsZero) {
  MocapStateEstimator wrapped(MocapEstimatorParamsd::without_input(), false);
  MocapStateEstimator::Filter bare(MocapEstimatorParamsd::without_input());
  wrapped.reset(0.0, Stated{});
  for (int k = 0; k <= 100; ++k) {
    const double t = k * kTick;
    const bool sample = k % 5 == 4;  // a sample arriving exactly at this tick
    const double capture = t - MocapEstimatorParamsd{}.delay;
    if (sample) wrapped.on_motion_capture(capture, t, truth_position(capture));
    Measurement measured;
    wrapped.estimate(t, measured);
    bare.predict(t, Vector3d::Zero());
    if (sample) {
      MocapMeasurement<double> m;
      m.time = t;
      m.position = truth_position(capture);
      bare.update_position(m);
    }
    if (bare.initialised()) {
      ASSERT_EQ(measured.state.position, bare.state().position);
      ASSERT_EQ(measured.state.velocity, bare.state().velocity);
    }
    wrapped.on_command(t, Vector3d(5.0, -5.0, 3.0));  // ignored
  }
  EXPECT_TRUE(bare.initialised());
}

TEST(MocapStateEstimator, PendingOverflowDropsTheOldestAndCountsIt) {
  MocapStateEstimator wrapped(MocapEstimatorParamsd{}, true);
  wrapped.reset(0.0, Stated{});
  Measurement measured;
  wrapped.estimate(0.0, measured);
  const int extra = 6;
  const int n = int(MocapStateEstimator::kPendingCapacity) + extra;
  for (int i = 0; i < n; ++i) {
    const double t = 1e-4 * (i + 1);
    wrapped.on_imu(t, t, Vector3d(0.001 * i, 0, 0), Vector3d::Zero());
  }
  wrapped.estimate(0.01, measured);
  EstimatorCounters c;
  ASSERT_TRUE(wrapped.counters(c));
  EXPECT_EQ(c.dropped, extra);
  EXPECT_EQ(wrapped.dropped(), extra);
  EXPECT_EQ(c.imu_accepted, long(MocapStateEstimator::kPendingCapacity));
  // The newest sample survived (zero rate: its roll is not changed by the extrapolation).
  EXPECT_DOUBLE_EQ(measured.state.euler[0], 0.001 * (n - 1));
  // reset() clears counters and pending samples.
  wrapped.reset(0.0, Stated{});
  ASSERT_TRUE(wrapped.counters(c));
  EXPECT_EQ(c.dropped, 0);
  EXPECT_EQ(c.imu_accepted, 0);
}

TEST(MocapStateEstimator, BadSamplesThroughTheSeamAreCountedAndChangeNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MocapStateEstimator dirty(MocapEstimatorParamsd{}, true);
  MocapStateEstimator clean(MocapEstimatorParamsd{}, true);
  dirty.reset(0.0, Stated{});
  clean.reset(0.0, Stated{});
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * kTick;
    if (k % 5 == 0 && k > 0) {
      const Vector3d p = truth_position(t - 8.33e-3);
      dirty.on_motion_capture(t - 8.33e-3, t, p);
      clean.on_motion_capture(t - 8.33e-3, t, p);
      if (k == 500) dirty.on_motion_capture(t, t, p);  // repeated stamp
      // After the regular sample of the tick, stamped a little later (still not in the future).
      if (k == 600) dirty.on_motion_capture(t, t + 5e-5, Vector3d(nan, 0, 0));
      if (k == 700) dirty.on_motion_capture(t, t + 5e-5, truth_position(t) + Vector3d(1, 0, 0));
    }
    Measurement a, b;
    dirty.estimate(t, a);
    clean.estimate(t, b);
    ASSERT_EQ(a.state.position, b.state.position) << t;
    ASSERT_EQ(a.state.velocity, b.state.velocity) << t;
    dirty.on_command(t, truth_acceleration(t));
    clean.on_command(t, truth_acceleration(t));
  }
  EstimatorCounters c;
  ASSERT_TRUE(dirty.counters(c));
  EXPECT_EQ(c.rejected_stamp, 1);       // the repeated stamp
  EXPECT_EQ(c.rejected_non_finite, 1);  // the NaN
  EXPECT_EQ(c.rejected_gate, 1);        // the 1 m jump
  EXPECT_EQ(c.fused, 200);
}

TEST(MocapStateEstimator, ParametersComeFromTheSensorConfiguration) {
  SensorConfig s;
  s.motion_capture.enabled = true;
  s.motion_capture.delay_s = 0.02;
  s.motion_capture.position_noise_m = 0.0;  // noise-free channel: the filter uses the floor
  s.imu.enabled = true;
  s.imu.delay_s = 0.003;
  s.velocity = VelocitySource::kEstimator;
  MocapEstimatorParamsd p = mocap_estimator_params(s);
  EXPECT_DOUBLE_EQ(p.delay, 0.02);
  EXPECT_TRUE(p.compensate_delay);
  EXPECT_DOUBLE_EQ(p.position_noise_std[0], EstimatorConfig::kMinPositionNoise);
  EXPECT_EQ(p.acceleration_noise_density, MocapEstimatorParamsd{}.acceleration_noise_density);
  EXPECT_EQ(p.disturbance_noise_density, MocapEstimatorParamsd{}.disturbance_noise_density);
  EXPECT_DOUBLE_EQ(p.imu_delay, 0.003);
  EXPECT_DOUBLE_EQ(p.initial_velocity_std, EstimatorConfig{}.initial_velocity_std);
  s.estimator.delay_s = 0.015;
  s.estimator.position_noise_m = 2e-3;
  s.estimator.use_commanded_acceleration = false;
  s.estimator.acceleration_noise_density = 0.2;
  s.imu.enabled = false;
  p = mocap_estimator_params(s);
  EXPECT_DOUBLE_EQ(p.delay, 0.015);
  EXPECT_DOUBLE_EQ(p.position_noise_std[2], 2e-3);
  EXPECT_DOUBLE_EQ(p.acceleration_noise_density[1], 0.2);
  EXPECT_EQ(p.disturbance_noise_density,
            MocapEstimatorParamsd::without_input().disturbance_noise_density);
  EXPECT_DOUBLE_EQ(p.imu_delay, 0.0);
  // Invalid settings are refused when the estimator is built, naming the field.
  s.estimator.gate_sigma = -1.0;
  try {
    MocapStateEstimator bad(s);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.gate_sigma"), std::string::npos) << e.what();
  }
}

TEST(MocapStateEstimator, PerTickPathDoesNotAllocate) {
  MocapStateEstimator wrapped(MocapEstimatorParamsd{}, true);
  wrapped.reset(0.0, Stated{});
  const long before = g_allocations;
  const int eigen = quadctl_test::eigen_allocations_during([&] {
    for (int k = 0; k <= 2000; ++k) {
      const double t = k * kTick;
      if (k % 5 == 0) wrapped.on_motion_capture(t - 8.33e-3, t, truth_position(t));
      wrapped.on_imu(t - 1e-3, t, Vector3d(0.01, 0.02, 0.03), Vector3d(0.1, 0.0, 0.0));
      Measurement m;
      wrapped.estimate(t, m);
      wrapped.on_command(t, truth_acceleration(t));
    }
  });
  EXPECT_EQ(eigen, 0);
  EXPECT_EQ(g_allocations - before, 0);
}

}  // namespace
}  // namespace quadctl::sim
