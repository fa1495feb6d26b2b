// Per-call cost of the model layer: both dynamics right-hand sides, the eq (14) mixer and its
// inverse, and the saturating allocation, in float and double.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "quadctl/model.hpp"

namespace {

using quadctl::Vector3;

// A fixed pool of inputs (fixed seed) cycled through, so the compiler cannot fold the call.
template <typename Scalar>
struct Inputs {
  static constexpr int kCount = 256;
  std::vector<quadctl::State<Scalar>> states;
  std::vector<quadctl::RigidBodyState<Scalar>> rigid_states;
  std::vector<quadctl::Wrench<Scalar>> wrenches;
  std::vector<quadctl::Vector4<Scalar>> squared_speeds;

  Inputs() {
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < kCount; ++i) {
      quadctl::State<Scalar> s;
      s.velocity = Vector3<double>(u(rng), u(rng), u(rng)).cast<Scalar>();
      s.euler = Vector3<double>(0.5 * u(rng), 0.5 * u(rng), 3 * u(rng)).cast<Scalar>();
      s.euler_rate = Vector3<double>(u(rng), u(rng), u(rng)).cast<Scalar>();
      states.push_back(s);
      rigid_states.push_back(quadctl::to_rigid_body_state(s));
      quadctl::Wrench<Scalar> w;
      // Mostly feasible, some saturating (thrust up to ~1.3x the maximum, large torques).
      w.thrust = Scalar(12.0 + 10.0 * u(rng));
      w.torque = Vector3<double>(0.8 * u(rng), 0.8 * u(rng), 0.05 * u(rng)).cast<Scalar>();
      wrenches.push_back(w);
      quadctl::Vector4<Scalar> sq;
      for (int k = 0; k < 4; ++k)
        sq[k] = Scalar(2e7 * (1.0 + 0.5 * u(rng)));
      squared_speeds.push_back(sq);
    }
  }
};

template <typename Scalar>
void reduced_derivative(benchmark::State& bench) {
  const Inputs<Scalar> in;
  const quadctl::RigidBodyParams<Scalar> params;
  int i = 0;
  for (auto _ : bench) {
    auto d = quadctl::reduced_dynamics(in.states[i], in.wrenches[i], params);
    benchmark::DoNotOptimize(d);
    i = (i + 1) % Inputs<Scalar>::kCount;
  }
}

template <typename Scalar>
void rigid_body_derivative(benchmark::State& bench) {
  const Inputs<Scalar> in;
  const quadctl::RigidBodyParams<Scalar> params;
  int i = 0;
  for (auto _ : bench) {
    auto d = quadctl::rigid_body_dynamics(in.rigid_states[i], in.wrenches[i], params);
    benchmark::DoNotOptimize(d);
    i = (i + 1) % Inputs<Scalar>::kCount;
  }
}

template <typename Scalar>
void mixer_forward(benchmark::State& bench) {
  const Inputs<Scalar> in;
  const quadctl::RotorParams<Scalar> rotor;
  int i = 0;
  for (auto _ : bench) {
    auto w = quadctl::wrench_from_squared_speeds(in.squared_speeds[i], rotor);
    benchmark::DoNotOptimize(w);
    i = (i + 1) % Inputs<Scalar>::kCount;
  }
}

template <typename Scalar>
void mixer_inverse(benchmark::State& bench) {
  const Inputs<Scalar> in;
  const quadctl::RotorParams<Scalar> rotor;
  int i = 0;
  for (auto _ : bench) {
    auto sq = quadctl::squared_speeds_from_wrench(in.wrenches[i], rotor);
    benchmark::DoNotOptimize(sq);
    i = (i + 1) % Inputs<Scalar>::kCount;
  }
}

// `torque_gain` scales the requested torques: 1 = mostly feasible requests, 4 = mostly saturated.
template <typename Scalar>
void saturating_allocation(benchmark::State& bench) {
  Inputs<Scalar> in;
  for (auto& w : in.wrenches)
    w.torque *= Scalar(bench.range(0));
  const quadctl::RotorParams<Scalar> rotor;
  int i = 0;
  int saturated = 0;
  for (auto _ : bench) {
    auto a = quadctl::allocate_saturated(in.wrenches[i], rotor);
    saturated += a.saturated ? 1 : 0;
    benchmark::DoNotOptimize(a);
    i = (i + 1) % Inputs<Scalar>::kCount;
  }
  bench.counters["saturated_fraction"] =
      benchmark::Counter(double(saturated) / double(bench.iterations()));
}

BENCHMARK_TEMPLATE(reduced_derivative, float);
BENCHMARK_TEMPLATE(reduced_derivative, double);
BENCHMARK_TEMPLATE(rigid_body_derivative, float);
BENCHMARK_TEMPLATE(rigid_body_derivative, double);
BENCHMARK_TEMPLATE(mixer_forward, float);
BENCHMARK_TEMPLATE(mixer_forward, double);
BENCHMARK_TEMPLATE(mixer_inverse, float);
BENCHMARK_TEMPLATE(mixer_inverse, double);
BENCHMARK_TEMPLATE(saturating_allocation, float)->ArgName("torque_gain")->Arg(1)->Arg(4);
BENCHMARK_TEMPLATE(saturating_allocation, double)->ArgName("torque_gain")->Arg(1)->Arg(4);

}  // namespace
