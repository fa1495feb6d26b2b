// State and input types of the vehicle models.
#pragma once

#include "quadctl/core/types.hpp"

namespace quadctl {

/// State of the design model (8)-(13), and the state a controller measures. World frame.
/// Also used for its own time derivative: (velocity, acceleration, euler_rate, euler_acceleration)
/// stored in (position, velocity, euler, euler_rate).
template <typename Scalar>
struct State {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();    ///< eta = (x, y, z) [m]
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();    ///< eta_dot [m/s]
  Vector3<Scalar> euler = Vector3<Scalar>::Zero();       ///< Theta = (phi, theta, psi) [rad], z-x-y
  Vector3<Scalar> euler_rate = Vector3<Scalar>::Zero();  ///< Theta_dot [rad/s]

  bool all_finite() const noexcept {
    return position.allFinite() && velocity.allFinite() && euler.allFinite() &&
           euler_rate.allFinite();
  }
};

/// Collective thrust F [N] along the body z axis and body torques tau [N m], eq (6).
template <typename Scalar>
struct Wrench {
  Scalar thrust = Scalar(0);
  Vector3<Scalar> torque = Vector3<Scalar>::Zero();

  bool all_finite() const noexcept { return std::isfinite(thrust) && torque.allFinite(); }
};

using Stated = State<double>;
using Statef = State<float>;
using Wrenchd = Wrench<double>;
using Wrenchf = Wrench<float>;

}  // namespace quadctl
