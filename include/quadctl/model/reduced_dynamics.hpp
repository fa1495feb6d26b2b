// The paper's design model, eqs (8)-(13): small-angle Euler dynamics with Omega_B ~ Theta_dot.
#pragma once

#include "quadctl/model/euler_zxy.hpp"
#include "quadctl/model/params.hpp"
#include "quadctl/model/state.hpp"

namespace quadctl {

/// Time derivative of the design model, eqs (8)-(13). The result reuses State's fields:
/// position <- velocity, velocity <- acceleration, euler <- euler_rate, euler_rate <- euler accel.
template <typename Scalar>
inline State<Scalar> reduced_dynamics(const State<Scalar>& state, const Wrench<Scalar>& wrench,
                                      const RigidBodyParams<Scalar>& params) noexcept {
  State<Scalar> derivative;
  derivative.position = state.velocity;
  // (8)-(10): eta_ddot = (F/m) R a3 - g a3.
  derivative.velocity = (wrench.thrust / params.mass) * thrust_direction(state.euler);
  derivative.velocity[2] -= params.gravity;
  derivative.euler = state.euler_rate;
  // (11)-(13) with the corrected rho's: Theta_ddot_i = rho_i * (product of the other rates)
  // + tau_i / I_i.
  const Vector3<Scalar>& rate = state.euler_rate;
  const Vector3<Scalar> rho = params.rho();
  derivative.euler_rate = Vector3<Scalar>(rho[0] * rate[1] * rate[2], rho[1] * rate[0] * rate[2],
                                          rho[2] * rate[0] * rate[1]) +
                          wrench.torque.cwiseQuotient(params.inertia);
  return derivative;
}

}  // namespace quadctl
