// The flat output every reference produces: position with derivatives up to snap, yaw with two
// derivatives (Section 3.4: eta_d four times differentiable, psi_d twice).
#pragma once

#include "quadctl/core/types.hpp"

namespace quadctl {

template <typename Scalar>
struct FlatOutput {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();      ///< eta_d [m]
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();      ///< eta_d' [m/s]
  Vector3<Scalar> acceleration = Vector3<Scalar>::Zero();  ///< eta_d'' [m/s^2]
  Vector3<Scalar> jerk = Vector3<Scalar>::Zero();          ///< eta_d''' [m/s^3]
  Vector3<Scalar> snap = Vector3<Scalar>::Zero();          ///< eta_d'''' [m/s^4]
  Scalar yaw = Scalar(0);                                  ///< psi_d [rad]
  Scalar yaw_rate = Scalar(0);                             ///< psi_d' [rad/s]
  Scalar yaw_acceleration = Scalar(0);                     ///< psi_d'' [rad/s^2]

  bool all_finite() const noexcept {
    return position.allFinite() && velocity.allFinite() && acceleration.allFinite() &&
           jerk.allFinite() && snap.allFinite() && std::isfinite(yaw) && std::isfinite(yaw_rate) &&
           std::isfinite(yaw_acceleration);
  }
};

using FlatOutputd = FlatOutput<double>;
using FlatOutputf = FlatOutput<float>;

}  // namespace quadctl
