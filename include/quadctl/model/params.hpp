// Physical parameters of the vehicle. The true values belong to the simulator; a controller owns
// only estimates (see control/), so these structs describe a plant or a nominal model.
#pragma once

#include <cmath>

#include "quadctl/core/error.hpp"
#include "quadctl/core/types.hpp"

namespace quadctl {

/// Mass, principal inertia and gravity. Defaults: the paper's Section 4 vehicle (DJI F450).
template <typename Scalar>
struct RigidBodyParams {
  Scalar mass = Scalar(1.0);  ///< m [kg]
  Vector3<Scalar> inertia =
      Vector3<Scalar>(Scalar(3.2e-3), Scalar(3.2e-3), Scalar(5e-3));  ///< (Ix, Iy, Iz) [kg m^2]
  Scalar gravity = Scalar(9.8);                                       ///< g [m/s^2], Section 4

  /// Non-throwing validation: empty when every field is finite and > 0.
  ValidationError check() const noexcept {
    if (auto e = check_positive("mass", double(mass))) return e;
    if (auto e = check_positive("inertia.x", double(inertia[0]))) return e;
    if (auto e = check_positive("inertia.y", double(inertia[1]))) return e;
    if (auto e = check_positive("inertia.z", double(inertia[2]))) return e;
    if (auto e = check_positive("gravity", double(gravity))) return e;
    return {};
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const {
    throw_if_invalid(check());
  }
#endif

  /// rho_phi = (Iy - Iz)/Ix, rho_theta = (Iz - Ix)/Iy, rho_psi = (Ix - Iy)/Iz (Sec. 3.2,
  /// corrected).
  Vector3<Scalar> rho() const noexcept {
    return Vector3<Scalar>((inertia[1] - inertia[2]) / inertia[0],
                           (inertia[2] - inertia[0]) / inertia[1],
                           (inertia[0] - inertia[1]) / inertia[2]);
  }
};

/// Rotor and geometry coefficients of eq (14). Speeds in rpm as in the paper.
template <typename Scalar>
struct RotorParams {
  Scalar thrust_coefficient = Scalar(1.23e-7);  ///< kF [N/rpm^2], Section 4
  Scalar moment_coefficient = Scalar(1.5e-8);   ///< kM [N m/rpm^2], Section 4
  Scalar arm_length = Scalar(0.5);              ///< d [m], Section 4 (as printed)
  Scalar min_speed = Scalar(0.0);               ///< [rpm]
  /// [rpm]; 2.5 x the 1 kg hover thrust per motor gives sqrt(2.5) * 4463 rpm.
  Scalar max_speed = Scalar(7057.0);
  Scalar time_constant = Scalar(0.0);  ///< first-order motor lag [s]; 0 = ideal motors

  ValidationError check() const noexcept {
    if (auto e = check_positive("thrust_coefficient", double(thrust_coefficient))) return e;
    if (auto e = check_positive("moment_coefficient", double(moment_coefficient))) return e;
    if (auto e = check_positive("arm_length", double(arm_length))) return e;
    if (auto e = check_non_negative("min_speed", double(min_speed))) return e;
    if (auto e = check_positive("max_speed", double(max_speed))) return e;
    if (!(max_speed > min_speed)) {
      return ValidationError::make("max_speed", double(max_speed), "a value > min_speed");
    }
    if (auto e = check_non_negative("time_constant", double(time_constant))) return e;
    return {};
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const {
    throw_if_invalid(check());
  }
#endif

  Scalar max_thrust_per_motor() const noexcept {
    return thrust_coefficient * max_speed * max_speed;
  }
  Scalar min_thrust_per_motor() const noexcept {
    return thrust_coefficient * min_speed * min_speed;
  }
};

/// A rigid object attached at the centre of mass (eq (7): m = mq + mo, J = Jq + Jo).
template <typename Scalar>
struct Payload {
  Scalar mass = Scalar(0.2);                          ///< mo [kg]; Section 4 picks up 0.2 kg
  Vector3<Scalar> inertia = Vector3<Scalar>::Zero();  ///< diagonal of Jo [kg m^2]

  ValidationError check() const noexcept {
    if (auto e = check_positive("mass", double(mass))) return e;
    if (auto e = check_non_negative("inertia.x", double(inertia[0]))) return e;
    if (auto e = check_non_negative("inertia.y", double(inertia[1]))) return e;
    if (auto e = check_non_negative("inertia.z", double(inertia[2]))) return e;
    return {};
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const {
    throw_if_invalid(check());
  }
#endif
};

/// Parameters with a payload attached, eq (7).
template <typename Scalar>
inline RigidBodyParams<Scalar> with_payload(RigidBodyParams<Scalar> body,
                                            const Payload<Scalar>& payload) noexcept {
  body.mass += payload.mass;
  body.inertia += payload.inertia;
  return body;
}

using RigidBodyParamsd = RigidBodyParams<double>;
using RigidBodyParamsf = RigidBodyParams<float>;
using RotorParamsd = RotorParams<double>;
using RotorParamsf = RotorParams<float>;

}  // namespace quadctl
