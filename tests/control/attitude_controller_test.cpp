// Closed-loop tests of the inner attitude/rate controller on the full rigid-body model (eq (7)).
// clang-format off
#include "support/eigen_no_malloc.hpp"  // before any Eigen header: counts allocations under NDEBUG
// clang-format on
#include "quadctl/control/attitude_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "quadctl/model/rigid_body_dynamics.hpp"

namespace quadctl {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Classical RK4 step of eq (7) with the wrench held (zero-order hold over the control period).
template <typename Scalar>
RigidBodyState<Scalar> rk4_step(const RigidBodyState<Scalar>& x, const Wrench<Scalar>& wrench,
                                const RigidBodyParams<Scalar>& params,
                                const ExternalWrench<Scalar>& external, Scalar h) {
  auto add = [](const RigidBodyState<Scalar>& s, const RigidBodyDerivative<Scalar>& d,
                Scalar step) {
    RigidBodyState<Scalar> out = s;
    out.position += step * d.velocity;
    out.velocity += step * d.acceleration;
    out.euler += step * d.euler_rate;
    out.body_rate += step * d.body_acceleration;
    return out;
  };
  const auto k1 = rigid_body_dynamics(x, wrench, params, external);
  const auto k2 = rigid_body_dynamics(add(x, k1, h / Scalar(2)), wrench, params, external);
  const auto k3 = rigid_body_dynamics(add(x, k2, h / Scalar(2)), wrench, params, external);
  const auto k4 = rigid_body_dynamics(add(x, k3, h), wrench, params, external);
  RigidBodyState<Scalar> out = x;
  const Scalar w = h / Scalar(6);
  out.position += w * (k1.velocity + Scalar(2) * (k2.velocity + k3.velocity) + k4.velocity);
  out.velocity +=
      w * (k1.acceleration + Scalar(2) * (k2.acceleration + k3.acceleration) + k4.acceleration);
  out.euler += w * (k1.euler_rate + Scalar(2) * (k2.euler_rate + k3.euler_rate) + k4.euler_rate);
  out.body_rate +=
      w * (k1.body_acceleration + Scalar(2) * (k2.body_acceleration + k3.body_acceleration) +
           k4.body_acceleration);
  return out;
}

// Closed loop at 1 kHz: controller on the measured attitude and gyro, plant by RK4. The plant's
// inertia is 30 % above the controller's nominal value (an attached object, eq (7)).
template <typename Scalar>
struct Loop {
  AttitudeController<Scalar> controller;
  RigidBodyParams<Scalar> plant;
  RigidBodyState<Scalar> state;
  ExternalWrench<Scalar> external;
  Scalar dt = Scalar(1e-3);
  Scalar time = Scalar(0);
  AttitudeControlResult<Scalar> last;

  explicit Loop(const AttitudeControllerParams<Scalar>& params = {}) : controller(params) {
    plant.inertia = Scalar(1.3) * params.nominal_inertia;
  }
  void step(const AttitudeSetpoint<Scalar>& sp) {
    AttitudeMeasurement<Scalar> m;
    m.euler = state.euler;
    m.body_rate = state.body_rate;
    last = controller.step(m, sp, dt);
    state = rk4_step(state, last.command, plant, external, dt);
    time += dt;
  }
};

template <typename Scalar>
AttitudeSetpoint<Scalar> hover_setpoint(const Vector3<Scalar>& euler) {
  AttitudeSetpoint<Scalar> sp;
  sp.thrust = Scalar(9.8);
  sp.euler = euler;
  return sp;
}

// Attitude error angle between two z-x-y attitudes [rad].
template <typename Scalar>
double angle_between(const Vector3<Scalar>& a, const Vector3<Scalar>& b) {
  const Vector3d ad = a.template cast<double>(), bd = b.template cast<double>();
  const Matrix3d r = rotation_zxy(ad).transpose() * rotation_zxy(bd);
  return Eigen::AngleAxisd(r).angle();
}

template <typename Scalar>
void check_step_response(double tolerance) {
  Loop<Scalar> loop;
  const Vector3<Scalar> target(Scalar(0.2), Scalar(-0.15), Scalar(0.3));
  const AttitudeSetpoint<Scalar> sp = hover_setpoint(target);
  const double initial = angle_between(loop.state.euler, target);
  double settle_time = -1, peak_after = 0;
  for (int k = 0; k < 5000; ++k) {
    loop.step(sp);
    const double error = angle_between(loop.state.euler, target);
    if (settle_time < 0 && error < 0.02 * initial) settle_time = double(loop.time);
    if (settle_time >= 0) peak_after = std::max(peak_after, error);
    ASSERT_TRUE(loop.last.command.all_finite());
  }
  std::printf(
      "  step of %.3f rad: 2 %% settling %.3f s, largest error after %.4f rad, final %.2e\n",
      initial, settle_time, peak_after, angle_between(loop.state.euler, target));
  EXPECT_GT(settle_time, 0.1);            // a physical response, not a jump
  EXPECT_LT(settle_time, 1.6);            // yaw is the slow axis: its P gain is 2.8 1/s
  EXPECT_LT(peak_after, 0.05 * initial);  // stays settled
  EXPECT_LT(angle_between(loop.state.euler, target), tolerance);
}

TEST(AttitudeController, StepResponseSettlesDouble) {
  check_step_response<double>(1e-5);
}
TEST(AttitudeController, StepResponseSettlesFloat) {
  check_step_response<float>(2e-5);
}

TEST(AttitudeController, TiltIsCorrectedBeforeYaw) {
  Loop<double> loop;
  const Vector3d target(0.3, 0.0, 1.5);  // large yaw and tilt errors at once
  double tilt_time = -1, yaw_time = -1;
  for (int k = 0; k < 3000; ++k) {
    loop.step(hover_setpoint(target));
    const Vector3d z = rotation_zxy(loop.state.euler).col(2), z_d = rotation_zxy(target).col(2);
    const double tilt = std::acos(std::min(1.0, z.dot(z_d)));
    const double yaw = std::abs(loop.state.euler[2] - target[2]);
    if (tilt_time < 0 && tilt < 0.1 * 0.3) tilt_time = loop.time;
    if (yaw_time < 0 && yaw < 0.1 * 1.5) yaw_time = loop.time;
  }
  std::printf("  tilt error below 10 %% after %.3f s, yaw after %.3f s\n", tilt_time, yaw_time);
  ASSERT_GT(tilt_time, 0.0);
  ASSERT_GT(yaw_time, 0.0);
  EXPECT_LT(tilt_time, 0.6 * yaw_time);
}

TEST(AttitudeController, TracksASetpointSequence) {
  Loop<double> loop;
  // Smooth references with their Euler-rate feed-forward, then a sequence of held steps.
  double sum = 0;
  int n = 0;
  double worst = 0;
  for (int k = 0; k < 6000; ++k) {
    const double t = loop.time;
    AttitudeSetpoint<double> sp = hover_setpoint(Vector3d::Zero().eval());
    sp.euler = Vector3d(0.15 * std::sin(2.0 * t), 0.1 * std::sin(1.5 * t + 0.5), 0.5 * t);
    sp.euler_rate = Vector3d(0.3 * std::cos(2.0 * t), 0.15 * std::cos(1.5 * t + 0.5), 0.5);
    loop.step(sp);
    if (loop.time > 1.0) {
      const double e = angle_between(loop.state.euler, sp.euler);
      sum += e * e;
      ++n;
      worst = std::max(worst, e);
    }
  }
  const double rms = std::sqrt(sum / n);
  std::printf("  sinusoidal roll/pitch and 0.5 rad/s yaw: RMS error %.4f rad, max %.4f rad\n", rms,
              worst);
  EXPECT_LT(rms, 0.01);
  EXPECT_LT(worst, 0.02);
}

TEST(AttitudeController, SettlesOnEachSetpointOfASequence) {
  Loop<double> loop;
  const Vector3d sequence[4] = {
      {0.1, 0.0, 0.0}, {0.0, 0.1, 0.5}, {-0.1, -0.1, 0.0}, {0.0, 0.0, -0.5}};
  for (const Vector3d& target : sequence) {
    for (int k = 0; k < 3000; ++k)
      loop.step(hover_setpoint(target));
    const double error = angle_between(loop.state.euler, target);
    std::printf("  set-point (%.1f, %.1f, %.1f) rad: error after 3 s %.2e rad\n", target[0],
                target[1], target[2], error);
    EXPECT_LT(error, 5e-4);
  }
}

TEST(AttitudeController, RejectsATorqueDisturbance) {
  Loop<double> loop;
  const Vector3d target(0.05, -0.05, 0.2);
  for (int k = 0; k < 4000; ++k)
    loop.step(hover_setpoint(target));
  ASSERT_LT(angle_between(loop.state.euler, target), 1e-4);
  loop.external.torque = Vector3d(0.02, -0.02, 0.005);  // [N m], about 5 rad/s^2
  double worst = 0;
  for (int k = 0; k < 4000; ++k) {
    loop.step(hover_setpoint(target));
    worst = std::max(worst, angle_between(loop.state.euler, target));
  }
  const double final_error = angle_between(loop.state.euler, target);
  std::printf("  0.02 N m disturbance: largest error %.4f rad, after 4 s %.2e rad\n", worst,
              final_error);
  EXPECT_LT(worst, 0.05);
  EXPECT_LT(final_error, 1e-4);  // the integrator takes the disturbance over
  // The integral term balances it: J_nom I = -tau_ext (steady state).
  const Vector3d balanced =
      loop.controller.params().nominal_inertia.cwiseProduct(loop.last.integral);
  EXPECT_LT((balanced + loop.external.torque).norm(), 1e-4);
}

TEST(AttitudeController, IntegratorDoesNotWindUpInSaturation) {
  // A disturbance above the roll torque limit for 0.3 s, then removed. While the torque is
  // saturated against the error the integrator must hold; afterwards the loop recovers.
  AttitudeControllerParamsd params;
  params.max_torque = Vector3d(0.05, 0.05, 0.05);
  Loop<double> loop(params);
  for (int k = 0; k < 500; ++k)
    loop.step(hover_setpoint(Vector3d::Zero().eval()));
  loop.external.torque = Vector3d(0.08, 0.0, 0.0);
  int saturated_steps = 0;
  double previous = loop.last.integral[0];
  for (int k = 0; k < 300; ++k) {
    loop.step(hover_setpoint(Vector3d::Zero().eval()));
    if (loop.last.torque_saturated) {
      ++saturated_steps;
      EXPECT_EQ(loop.last.command.torque[0], -params.max_torque[0]);
      EXPECT_GE(loop.last.integral[0], previous);  // never further into the saturation
      EXPECT_EQ(loop.last.report.status, StepStatus::kLimited);
    }
    previous = loop.last.integral[0];
    EXPECT_LE(std::abs(loop.last.integral[0]), params.integrator_limit[0]);
  }
  const double pushed = loop.state.euler[0];
  loop.external.torque.setZero();
  double overshoot = 0;
  for (int k = 0; k < 3000; ++k) {
    loop.step(hover_setpoint(Vector3d::Zero().eval()));
    overshoot = std::max(overshoot, -loop.state.euler[0]);
  }
  std::printf("  saturated for %d of 300 steps, pushed to %.3f rad, recovery overshoot %.4f rad\n",
              saturated_steps, pushed, overshoot);
  EXPECT_GT(saturated_steps, 250);
  EXPECT_GT(pushed, 0.1);
  EXPECT_LT(overshoot, 0.1 * pushed);
  EXPECT_LT(std::abs(loop.state.euler[0]), 1e-4);
}

TEST(AttitudeController, DerivativeActsOnTheMeasurementOnly) {
  AttitudeControllerd controller;
  AttitudeMeasurement<double> m;
  const AttitudeSetpoint<double> level = hover_setpoint(Vector3d::Zero().eval());
  for (int k = 0; k < 10; ++k)
    controller.step(m, level, 1e-3);
  // Step in the set-point with the measurement unchanged: torque = J (k_p e + I), no D kick.
  const AttitudeSetpoint<double> tilted = hover_setpoint(Vector3d(0.05, 0.0, 0.0).eval());
  const auto result = controller.step(m, tilted, 1e-3);
  const auto& p = controller.params();
  const Vector3d error = result.rate_setpoint;  // measured rate is zero
  // The integral used is the one before this step's increment.
  const Vector3d integral_before = result.integral - p.rate_i.cwiseProduct(error) * 1e-3;
  const Vector3d expected =
      p.nominal_inertia.cwiseProduct(p.rate_p.cwiseProduct(error) + integral_before);
  EXPECT_LT((result.command.torque - expected).norm(), 1e-12);
  EXPECT_NEAR(result.rate_setpoint[0], p.attitude_gain[0] * 0.05, 1e-3);  // 2 sin(a/2) ~ a
  // A change in the measured rate does give a D contribution (opposing it).
  AttitudeControllerd a, b;
  AttitudeMeasurement<double> spinning;
  for (int k = 0; k < 5; ++k) {
    a.step(m, level, 1e-3);
    b.step(m, level, 1e-3);
  }
  spinning.body_rate = Vector3d(0.1, 0.0, 0.0);
  AttitudeControllerParamsd no_d;
  no_d.rate_d.setZero();
  AttitudeControllerd c(no_d);
  for (int k = 0; k < 5; ++k)
    c.step(m, level, 1e-3);
  const double with_d = a.step(spinning, level, 1e-3).command.torque[0];
  const double without_d = c.step(spinning, level, 1e-3).command.torque[0];
  EXPECT_LT(with_d, without_d);  // both negative; D adds damping
}

TEST(AttitudeController, BadInputGivesTheSafeCommand) {
  AttitudeControllerd controller;
  AttitudeMeasurement<double> m;
  AttitudeSetpoint<double> sp = hover_setpoint(Vector3d(0.1, 0.0, 0.0).eval());
  const auto good = controller.step(m, sp, 1e-3);
  ASSERT_EQ(good.report.status, StepStatus::kOk);
  const Vector3d integral = good.integral;

  AttitudeMeasurement<double> bad = m;
  bad.body_rate[1] = std::numeric_limits<double>::quiet_NaN();
  auto r = controller.step(bad, sp, 1e-3);
  EXPECT_EQ(r.report.status, StepStatus::kInvalidInput);
  EXPECT_TRUE(r.report.has(StatusFlag::kNonFiniteInput));
  EXPECT_EQ(r.command.torque, Vector3d::Zero());
  EXPECT_EQ(r.command.thrust, good.command.thrust);  // last valid thrust held
  EXPECT_EQ(r.integral, integral);                   // integrator frozen

  AttitudeSetpoint<double> bad_sp = sp;
  bad_sp.thrust = std::numeric_limits<double>::infinity();
  r = controller.step(m, bad_sp, 1e-3);
  EXPECT_TRUE(r.report.has(StatusFlag::kNonFiniteInput));
  EXPECT_EQ(r.command.thrust, good.command.thrust);
  for (double dt : {0.0, -1e-3, 1.0, std::numeric_limits<double>::quiet_NaN()}) {
    r = controller.step(m, sp, dt);
    EXPECT_TRUE(r.report.has(StatusFlag::kInvalidTimeStep));
    EXPECT_EQ(r.command.torque, Vector3d::Zero());
    EXPECT_TRUE(r.command.all_finite());
  }
  // Before any valid step the held thrust is min_thrust.
  AttitudeControllerd fresh;
  EXPECT_EQ(fresh.step(bad, sp, 1e-3).command.thrust, fresh.params().min_thrust);
  // Thrust outside the limits is clamped and flagged.
  sp.thrust = 100.0;
  r = controller.step(m, sp, 1e-3);
  EXPECT_TRUE(r.report.has(StatusFlag::kThrustClamped));
  EXPECT_EQ(r.command.thrust, controller.params().max_thrust);
  // Normal operation resumes with the frozen integrator.
  sp.thrust = 9.8;
  EXPECT_EQ(controller.step(m, sp, 1e-3).report.status, StepStatus::kOk);
}

TEST(AttitudeController, UpsideDownSetpointStaysFinite) {
  // The shortest-arc construction at exactly opposite thrust axes (a half turn).
  AttitudeControllerd controller;
  AttitudeMeasurement<double> m;
  const AttitudeSetpoint<double> sp = hover_setpoint(Vector3d(kPi, 0.0, 0.0).eval());
  bool limited = false;
  const Vector3d rate = controller.rate_setpoint(m.euler, sp, nullptr, &limited);
  EXPECT_TRUE(rate.allFinite());
  EXPECT_TRUE(limited);
  EXPECT_TRUE(controller.step(m, sp, 1e-3).command.all_finite());
}

TEST(AttitudeController, ParametersAreValidatedWithTheFieldNamed) {
  AttitudeControllerParamsd params;
  EXPECT_TRUE(params.check().ok());
  params.rate_p[2] = -1.0;
  EXPECT_STREQ(params.check().field, "rate_p.z");
  params = AttitudeControllerParamsd{};
  params.max_thrust = params.min_thrust;
  EXPECT_STREQ(params.check().field, "max_thrust");
  params = AttitudeControllerParamsd{};
  params.nominal_inertia[0] = 0.0;
  try {
    AttitudeControllerd controller(params);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("nominal_inertia.x"), std::string::npos);
  }
}

template <typename Scalar>
void run_without_allocation() {
  Loop<Scalar> loop;
  const AttitudeSetpoint<Scalar> sp =
      hover_setpoint(Vector3<Scalar>(Scalar(0.1), Scalar(0.1), Scalar(0.2)));
  AttitudeMeasurement<Scalar> bad;
  bad.euler[0] = std::numeric_limits<Scalar>::quiet_NaN();
  const int allocations = quadctl_test::eigen_allocations_during([&] {
    for (int k = 0; k < 500; ++k)
      loop.step(sp);
    loop.controller.step(bad, sp, Scalar(1e-3));
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(loop.state.all_finite());
}

TEST(AttitudeController, StepsDoNotAllocate) {
  run_without_allocation<double>();
  run_without_allocation<float>();
}

}  // namespace
}  // namespace quadctl
