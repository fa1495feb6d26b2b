// Full Newton-Euler model of eq (7) with z-x-y Euler attitude, optionally with first-order motors.
#pragma once

#include "quadctl/model/euler_zxy.hpp"
#include "quadctl/model/params.hpp"
#include "quadctl/model/state.hpp"

namespace quadctl {

/// State of the full rigid-body model: body rates instead of Euler rates.
template <typename Scalar>
struct RigidBodyState {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();   ///< eta [m], world
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();   ///< eta_dot [m/s], world
  Vector3<Scalar> euler = Vector3<Scalar>::Zero();      ///< (phi, theta, psi) [rad], z-x-y
  Vector3<Scalar> body_rate = Vector3<Scalar>::Zero();  ///< Omega_B = (p, q, r) [rad/s], body

  bool all_finite() const noexcept {
    return position.allFinite() && velocity.allFinite() && euler.allFinite() &&
           body_rate.allFinite();
  }
};

/// Time derivative of RigidBodyState, field by field.
template <typename Scalar>
struct RigidBodyDerivative {
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();           ///< d position / dt
  Vector3<Scalar> acceleration = Vector3<Scalar>::Zero();       ///< d velocity / dt
  Vector3<Scalar> euler_rate = Vector3<Scalar>::Zero();         ///< d euler / dt = T^-1 Omega
  Vector3<Scalar> body_acceleration = Vector3<Scalar>::Zero();  ///< d Omega_B / dt
  bool euler_singular = false;  ///< |cos(phi)| fell below the guard of eq (4)'s inverse
};

/// Disturbances acting on the rigid body besides the rotor wrench (wind, contact).
template <typename Scalar>
struct ExternalWrench {
  Vector3<Scalar> force = Vector3<Scalar>::Zero();   ///< world frame [N]
  Vector3<Scalar> torque = Vector3<Scalar>::Zero();  ///< body frame [N m]
};

/// Eq (7): m eta_ddot = F R a3 - m g a3 (+ external force), J Omega_dot = tau - Omega x J Omega
/// (+ external torque), Theta_dot = T(phi, theta)^-1 Omega_B (eq (4) inverted).
template <typename Scalar>
inline RigidBodyDerivative<Scalar> rigid_body_dynamics(
    const RigidBodyState<Scalar>& state, const Wrench<Scalar>& wrench,
    const RigidBodyParams<Scalar>& params,
    const ExternalWrench<Scalar>& external = ExternalWrench<Scalar>{}) noexcept {
  RigidBodyDerivative<Scalar> derivative;
  derivative.velocity = state.velocity;
  derivative.acceleration =
      (wrench.thrust / params.mass) * thrust_direction(state.euler) + external.force / params.mass;
  derivative.acceleration[2] -= params.gravity;
  derivative.euler_rate =
      euler_rate_from_body_rate(state.euler, state.body_rate, derivative.euler_singular);
  const Vector3<Scalar> angular_momentum = params.inertia.cwiseProduct(state.body_rate);
  derivative.body_acceleration =
      (wrench.torque + external.torque - state.body_rate.cross(angular_momentum))
          .cwiseQuotient(params.inertia);
  return derivative;
}

/// First-order motor dynamics: d(omega_i)/dt = (omega_cmd_i - omega_i) / time_constant, with the
/// command clipped to [min_speed, max_speed]. With time_constant == 0 the motors are ideal and the
/// derivative is zero (the simulator then uses the clipped command directly).
template <typename Scalar>
inline Vector4<Scalar> motor_speed_derivative(const Vector4<Scalar>& motor_speed,
                                              const Vector4<Scalar>& commanded_speed,
                                              const RotorParams<Scalar>& rotor) noexcept {
  if (!(rotor.time_constant > Scalar(0))) return Vector4<Scalar>::Zero();
  Vector4<Scalar> target;
  for (int i = 0; i < 4; ++i) {
    target[i] = clamp_finite(commanded_speed[i], rotor.min_speed, rotor.max_speed);
  }
  return (target - motor_speed) / rotor.time_constant;
}

/// Rotational kinetic energy 0.5 Omega' J Omega, conserved by the torque-free rigid body.
template <typename Scalar>
inline Scalar rotational_energy(const Vector3<Scalar>& body_rate,
                                const Vector3<Scalar>& inertia) noexcept {
  return Scalar(0.5) * body_rate.dot(inertia.cwiseProduct(body_rate));
}

/// Convert the design-model state (Euler rates) to the rigid-body state (body rates), eq (4).
template <typename Scalar>
inline RigidBodyState<Scalar> to_rigid_body_state(const State<Scalar>& state) noexcept {
  RigidBodyState<Scalar> out;
  out.position = state.position;
  out.velocity = state.velocity;
  out.euler = state.euler;
  out.body_rate = body_rate_from_euler_rate(state.euler, state.euler_rate);
  return out;
}

/// Convert the rigid-body state to the measured state a controller takes (Euler rates).
template <typename Scalar>
inline State<Scalar> to_state(const RigidBodyState<Scalar>& state) noexcept {
  State<Scalar> out;
  out.position = state.position;
  out.velocity = state.velocity;
  out.euler = state.euler;
  out.euler_rate = euler_rate_from_body_rate(state.euler, state.body_rate);
  return out;
}

}  // namespace quadctl
