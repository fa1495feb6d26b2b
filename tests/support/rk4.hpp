// Fixed-step classical Runge-Kutta (RK4) for tests: an independent, simple integrator so that
// conservation laws and closed-loop behaviour can be checked without the simulator.
#pragma once

#include <Eigen/Core>

namespace quadctl_test {

/// One RK4 step of dx/dt = f(t, x) from (t, x) over h. `State` is any type with `+` and
/// scalar `*` (an Eigen vector, or a double); `f` returns a `State`.
template <typename Scalar, typename State, typename Rhs>
State rk4_step(const Rhs& f, Scalar t, const State& x, Scalar h) {
  const Scalar half = h / Scalar(2);
  const State k1 = f(t, x);
  const State k2 = f(t + half, State(x + half * k1));
  const State k3 = f(t + half, State(x + half * k2));
  const State k4 = f(t + h, State(x + h * k3));
  return State(x + (h / Scalar(6)) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4));
}

/// `steps` RK4 steps of size h from (t0, x0); `observe(t, x)` is called after every step
/// (and once at t0) so a test can track an invariant along the way.
template <typename Scalar, typename State, typename Rhs, typename Observer>
State rk4_integrate(const Rhs& f, Scalar t0, const State& x0, Scalar h, int steps,
                    const Observer& observe) {
  State x = x0;
  Scalar t = t0;
  observe(t, x);
  for (int i = 0; i < steps; ++i) {
    x = rk4_step(f, t, x, h);
    t = t0 + Scalar(i + 1) * h;
    observe(t, x);
  }
  return x;
}

template <typename Scalar, typename State, typename Rhs>
State rk4_integrate(const Rhs& f, Scalar t0, const State& x0, Scalar h, int steps) {
  return rk4_integrate(f, t0, x0, h, steps, [](Scalar, const State&) {});
}

}  // namespace quadctl_test
