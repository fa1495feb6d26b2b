// Putting a quadctl controller into your own fixed-rate flight loop.
//
// Each tick: read the measured state, sample the reference, call step(), send the command, look
// at the status. Shown for both controllers:
//   1. AdaptiveBacksteppingController: sends thrust [N] and body torques [N m] (e.g. to a flight
//      controller that mixes them itself);
//   2. AdaptiveMotorSpeedController: sends the four motor speeds [rpm] and learns the thrust and
//      moment coefficients and the arm length along with mass and inertia (Section 3.3).
// The step functions are noexcept and never allocate, so they can run in an interrupt or a
// real-time thread; float is what a Cortex-M4F would use. The "vehicle" below is a stand-in
// (the paper's design model, Euler-integrated) so that the program runs anywhere: replace
// read_state() and the send calls with your drivers.
#include <cmath>
#include <cstdio>

#include "quadctl/quadctl.hpp"

using Scalar = float;
using namespace quadctl;

namespace {

// --- stand-in vehicle: true parameters the controllers do not know ----------------------------
struct Vehicle {
  RigidBodyParams<Scalar> body;  // set below: heavier than the controllers' nominal 1 kg
  RotorParams<Scalar> rotor;     // true kF, kM, d
  State<Scalar> state;

  State<Scalar> read_state() const { return state; }  // your state estimator goes here
  void apply(const Wrench<Scalar>& wrench, Scalar dt) {
    const State<Scalar> rate = reduced_dynamics(state, wrench, body);
    state.position += dt * rate.position;
    state.velocity += dt * rate.velocity;
    state.euler += dt * rate.euler;
    state.euler_rate += dt * rate.euler_rate;
  }
  void send_wrench(const Wrench<Scalar>& w, Scalar dt) { apply(w, dt); }
  void send_motor_speeds(const Vector4<Scalar>& rpm, Scalar dt) {
    apply(wrench_from_squared_speeds(Vector4<Scalar>(rpm.cwiseProduct(rpm)), rotor), dt);  // (14)
  }
};

Vehicle make_vehicle() {
  Vehicle v;
  v.body.mass = Scalar(1.15);
  v.body.inertia *= Scalar(1.2);
  v.rotor.thrust_coefficient *= Scalar(0.85);  // weaker propellers than the spec sheet says
  v.rotor.moment_coefficient *= Scalar(0.9);
  return v;
}

// --- reference: climb from 0 to 1 m in 3 s (cosine profile), then hover, yaw to 0.3 rad -------
FlatOutput<Scalar> reference_at(Scalar t) {
  const Scalar pi = Scalar(3.14159265), duration = Scalar(3), w = pi / duration;
  FlatOutput<Scalar> r;
  const Scalar s = std::min(t, duration);
  const bool moving = t < duration;
  r.position[2] = Scalar(0.5) * (Scalar(1) - std::cos(w * s));
  r.velocity[2] = moving ? Scalar(0.5) * w * std::sin(w * s) : Scalar(0);
  r.acceleration[2] = moving ? Scalar(0.5) * w * w * std::cos(w * s) : Scalar(0);
  r.jerk[2] = moving ? -Scalar(0.5) * w * w * w * std::sin(w * s) : Scalar(0);
  r.snap[2] = moving ? -Scalar(0.5) * w * w * w * w * std::cos(w * s) : Scalar(0);
  r.yaw = Scalar(0.3) * r.position[2];
  r.yaw_rate = Scalar(0.3) * r.velocity[2];
  r.yaw_acceleration = Scalar(0.3) * r.acceleration[2];
  return r;
}

void print_status(const StepReport& report) {
  std::printf(" status=%s", to_string(report.status));
  for (unsigned bit = 0; bit < 16; ++bit) {
    const auto flag = static_cast<StatusFlag>(1U << bit);
    if (report.has(flag)) std::printf(" +%s", to_string(flag));
  }
  std::printf("\n");
}

constexpr Scalar kRate = 500;  // Hz
constexpr Scalar kDt = Scalar(1) / kRate;
constexpr int kTicks = 6 * 500;  // 6 s

}  // namespace

int main() {
  // 1. Torque input. Setup may throw InvalidArgument (or use config.check() without exceptions).
  {
    AdaptiveBacksteppingController<Scalar> controller(AdaptiveBacksteppingConfig<Scalar>::robust());
    Vehicle vehicle = make_vehicle();
    controller.reset(controller.estimates(), vehicle.read_state(), reference_at(0));
    std::printf("torque-input controller (true mass %.2f kg)\n", double(vehicle.body.mass));
    for (int tick = 0; tick <= kTicks; ++tick) {
      const Scalar t = Scalar(tick) * kDt;
      const State<Scalar> measured = vehicle.read_state();
      const FlatOutput<Scalar> reference = reference_at(t);
      const auto result = controller.step(measured, reference, kDt);  // noexcept, no allocation
      vehicle.send_wrench(result.command, kDt);
      if (tick % 1000 == 0) {
        std::printf("  t=%.0f s  |e1|=%.4f m  thrust=%.3f N  mass estimate=%.3f kg", double(t),
                    double(result.diagnostics.errors.e1.norm()), double(result.command.thrust),
                    double(controller.mass_estimate()));
        print_status(result.report);
      }
    }
  }

  // 2. Motor-speed input: the nominal rotor is the spec sheet; the true one differs.
  {
    const RotorParams<Scalar> spec_sheet;  // kF, kM, d and the speed limits of the ESCs
    AdaptiveMotorSpeedController<Scalar> controller(
        AdaptiveMotorSpeedConfig<Scalar>::robust(spec_sheet));
    Vehicle vehicle = make_vehicle();
    controller.reset(motor_speed_coefficients(RigidBodyParams<Scalar>{}, spec_sheet),
                     vehicle.read_state(), reference_at(0));
    std::printf("motor-speed controller (true m/kF = %.3g, m_F * kF_true should reach %.2f kg)\n",
                double(vehicle.body.mass / vehicle.rotor.thrust_coefficient),
                double(vehicle.body.mass));
    for (int tick = 0; tick <= kTicks; ++tick) {
      const Scalar t = Scalar(tick) * kDt;
      const auto result = controller.step(vehicle.read_state(), reference_at(t), kDt);
      vehicle.send_motor_speeds(result.command.speeds, kDt);
      if (tick % 1000 == 0) {
        const auto estimate = controller.coefficient_estimates();  // m_F = m/kF, I/(d kF), ...
        std::printf(
            "  t=%.0f s  |e1|=%.4f m  rpm=[%.0f %.0f %.0f %.0f]  m_F=%.4g (x kF_true = %.3f kg)",
            double(t), double(result.diagnostics.errors.e1.norm()),
            double(result.command.speeds[0]), double(result.command.speeds[1]),
            double(result.command.speeds[2]), double(result.command.speeds[3]),
            double(estimate.thrust), double(estimate.thrust * vehicle.rotor.thrust_coefficient));
        print_status(result.report);
      }
    }
  }
  return 0;
}
