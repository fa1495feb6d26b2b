// ==== Motor-speed controller (issue 5)
// ============================================================ Step time of
// AdaptiveMotorSpeedController (default = robust preset, rotor coefficients 30 % off the truth)
// beside the torque controller's step on the same inputs; target: within 1.3x. Self-contained
// block: own includes and names (motor_bench::).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>

#include "quadctl/control/adaptive_backstepping.hpp"
#include "quadctl/control/adaptive_motor_speed.hpp"

namespace motor_bench {

constexpr int kInputs = 64;

/// A fixed cycle of measured states and references along a slow circle with small errors.
template <typename Scalar>
struct Inputs {
  std::array<quadctl::State<Scalar>, kInputs> state{};
  std::array<quadctl::FlatOutput<Scalar>, kInputs> reference{};
  Inputs() {
    for (int k = 0; k < kInputs; ++k) {
      const double t = 0.05 * k, w = 0.5;
      quadctl::FlatOutput<Scalar>& r = reference[std::size_t(k)];
      r.position = quadctl::Vector3<Scalar>(Scalar(std::cos(w * t)), Scalar(std::sin(w * t)), 1);
      r.velocity =
          quadctl::Vector3<Scalar>(Scalar(-w * std::sin(w * t)), Scalar(w * std::cos(w * t)), 0);
      r.acceleration = -Scalar(w * w) * r.position;
      r.acceleration[2] = 0;
      r.yaw = Scalar(0.1 * t);
      r.yaw_rate = Scalar(0.1);
      quadctl::State<Scalar>& s = state[std::size_t(k)];
      s.position = r.position + quadctl::Vector3<Scalar>::Constant(Scalar(0.01 * std::sin(k)));
      s.velocity = r.velocity + quadctl::Vector3<Scalar>::Constant(Scalar(0.02 * std::cos(k)));
      s.euler = quadctl::Vector3<Scalar>(Scalar(0.02 * std::sin(3 * k)),
                                         Scalar(-0.03 * std::cos(2 * k)), r.yaw);
      s.euler_rate = quadctl::Vector3<Scalar>(Scalar(0.1 * std::cos(k)), Scalar(0.1 * std::sin(k)),
                                              Scalar(0.1));
    }
  }
};

template <typename Controller, typename Scalar>
void run_steps(benchmark::State& bench, Controller& controller) {
  static const Inputs<Scalar> inputs;
  int k = 0;
  for (auto _ : bench) {
    auto result = controller.step(inputs.state[std::size_t(k)], inputs.reference[std::size_t(k)],
                                  Scalar(1e-3));
    benchmark::DoNotOptimize(result);
    k = (k + 1) % kInputs;
  }
}

template <typename Scalar>
void BM_MotorSpeedStep(benchmark::State& bench) {
  quadctl::RotorParams<Scalar> nominal;
  nominal.thrust_coefficient *= Scalar(1.3);
  nominal.moment_coefficient *= Scalar(1.3);
  nominal.arm_length *= Scalar(1.3);
  quadctl::AdaptiveMotorSpeedController<Scalar> controller(
      quadctl::AdaptiveMotorSpeedConfig<Scalar>::robust(nominal));
  run_steps<decltype(controller), Scalar>(bench, controller);
}

/// The torque controller's default step on the same inputs (reference for the 1.3x target).
template <typename Scalar>
void BM_TorqueStepSameInputs(benchmark::State& bench) {
  quadctl::AdaptiveBacksteppingController<Scalar> controller;
  run_steps<decltype(controller), Scalar>(bench, controller);
}

BENCHMARK_TEMPLATE(BM_MotorSpeedStep, float);
BENCHMARK_TEMPLATE(BM_MotorSpeedStep, double);
BENCHMARK_TEMPLATE(BM_TorqueStepSameInputs, float);
BENCHMARK_TEMPLATE(BM_TorqueStepSameInputs, double);

}  // namespace motor_bench
// ==== end of motor-speed controller block
// =========================================================
