// Closed-form references with the same FlatOutput as FlatTrajectory: hover/setpoint, a circle
// with a smooth climb (the paper's Section 5 circle experiment), and a rest-to-rest straight line.
// Every sample() is const, noexcept and allocation-free; a non-finite t is treated as t = 0.
#pragma once

#include <cmath>

#include "quadctl/core/error.hpp"
#include "quadctl/core/types.hpp"
#include "quadctl/trajectory/flat_output.hpp"

namespace quadctl {

namespace detail {

/// Rest-to-rest blend s(sigma) = 126 s^5 - 420 s^6 + 540 s^7 - 315 s^8 + 70 s^9 on [0, 1]:
/// s(0) = 0, s(1) = 1 and derivatives 1..4 zero at both ends (C4 when held outside), so the snap
/// of a reference built from it is continuous. Returns s and its first four derivatives in
/// sigma, clamped (value 0 or 1, derivatives 0) outside [0, 1].
template <typename Scalar>
Eigen::Matrix<Scalar, 5, 1> smooth_step9(Scalar sigma) noexcept {
  Eigen::Matrix<Scalar, 5, 1> out = Eigen::Matrix<Scalar, 5, 1>::Zero();
  if (!(sigma > Scalar(0))) return out;  // also NaN
  if (!(sigma < Scalar(1))) {
    out[0] = Scalar(1);
    return out;
  }
  static constexpr double kCoefficients[10] = {0, 0, 0, 0, 0, 126, -420, 540, -315, 70};
  for (int k = 0; k < 5; ++k) {
    Scalar value = Scalar(0);
    for (int m = 9; m >= k; --m) {  // Horner on the k-th derivative's coefficients
      double factor = kCoefficients[m];
      for (int i = 0; i < k; ++i) factor *= double(m - i);
      value = value * sigma + Scalar(factor);
    }
    out[k] = value;
  }
  return out;
}

template <typename Scalar>
Scalar finite_time(Scalar t) noexcept {
  return std::isfinite(t) ? t : Scalar(0);
}

}  // namespace detail

/// Constant setpoint: position and yaw held, every derivative zero.
template <typename Scalar>
struct HoverReference {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< [m]
  Scalar yaw = Scalar(0);                              ///< [rad]

  ValidationError check() const noexcept {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(position[c])) {
        return ValidationError::make("position", double(position[c]), "a finite value");
      }
    }
    return check_finite("yaw", double(yaw));
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const { throw_if_invalid(check()); }
#endif

  FlatOutput<Scalar> sample(Scalar /*t*/) const noexcept {
    FlatOutput<Scalar> out;
    out.position = position;
    out.yaw = yaw;
    return out;
  }
};

/// Circle in the horizontal plane with a smooth climb:
///   x = cx + r cos(w t + p), y = cy + r sin(w t + p),
///   z = z0 + (z1 - z0) s((t - t_c) / T_c) with the C4 blend s of detail::smooth_step9.
/// Defaults: the paper's Section 5 circle, x = cos(0.2 t), y = sin(0.2 t), climbing to 0.7 m (the
/// paper gives no climb duration; 5 s is our choice). Yaw is constant.
template <typename Scalar>
struct CircleReference {
  Scalar center_x = Scalar(0);         ///< cx [m]
  Scalar center_y = Scalar(0);         ///< cy [m]
  Scalar radius = Scalar(1);           ///< r [m], >= 0
  Scalar angular_rate = Scalar(0.2);   ///< w [rad/s]; negative turns clockwise
  Scalar phase = Scalar(0);            ///< p [rad]
  Scalar start_altitude = Scalar(0);   ///< z0 [m], before the climb
  Scalar altitude = Scalar(0.7);       ///< z1 [m], after the climb
  Scalar climb_start = Scalar(0);      ///< t_c [s]
  Scalar climb_duration = Scalar(5);   ///< T_c [s], > 0
  Scalar yaw = Scalar(0);              ///< [rad]

  ValidationError check() const noexcept {
    if (auto e = check_finite("center_x", double(center_x))) return e;
    if (auto e = check_finite("center_y", double(center_y))) return e;
    if (auto e = check_non_negative("radius", double(radius))) return e;
    if (auto e = check_finite("angular_rate", double(angular_rate))) return e;
    if (auto e = check_finite("phase", double(phase))) return e;
    if (auto e = check_finite("start_altitude", double(start_altitude))) return e;
    if (auto e = check_finite("altitude", double(altitude))) return e;
    if (auto e = check_finite("climb_start", double(climb_start))) return e;
    if (auto e = check_positive("climb_duration", double(climb_duration))) return e;
    return check_finite("yaw", double(yaw));
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const { throw_if_invalid(check()); }
#endif

  FlatOutput<Scalar> sample(Scalar t) const noexcept {
    t = detail::finite_time(t);
    FlatOutput<Scalar> out;
    const Scalar angle = angular_rate * t + phase;
    const Scalar c = radius * std::cos(angle);
    const Scalar s = radius * std::sin(angle);
    const Scalar w = angular_rate;
    const Scalar w2 = w * w;
    // Successive derivatives of (c, s) rotate by 90 degrees and scale by w.
    out.position.x() = center_x + c;
    out.position.y() = center_y + s;
    out.velocity.x() = -w * s;
    out.velocity.y() = w * c;
    out.acceleration.x() = -w2 * c;
    out.acceleration.y() = -w2 * s;
    out.jerk.x() = w2 * w * s;
    out.jerk.y() = -w2 * w * c;
    out.snap.x() = w2 * w2 * c;
    out.snap.y() = w2 * w2 * s;
    const Scalar inverse_duration = Scalar(1) / climb_duration;
    const auto blend = detail::smooth_step9((t - climb_start) * inverse_duration);
    const Scalar rise = altitude - start_altitude;
    Scalar scale = Scalar(1);
    out.position.z() = start_altitude + rise * blend[0];
    scale *= inverse_duration;
    out.velocity.z() = rise * blend[1] * scale;
    scale *= inverse_duration;
    out.acceleration.z() = rise * blend[2] * scale;
    scale *= inverse_duration;
    out.jerk.z() = rise * blend[3] * scale;
    scale *= inverse_duration;
    out.snap.z() = rise * blend[4] * scale;
    out.yaw = yaw;
    return out;
  }
};

/// Straight line from `start` to `end`, rest to rest: p = start + (end - start) s((t - t0) / T)
/// with the C4 blend of detail::smooth_step9; holds `start` before t0 and `end` after t0 + T.
template <typename Scalar>
struct LineReference {
  Vector3<Scalar> start = Vector3<Scalar>::Zero();  ///< [m]
  Vector3<Scalar> end = Vector3<Scalar>::Zero();    ///< [m]
  Scalar start_time = Scalar(0);                    ///< t0 [s]
  Scalar duration = Scalar(1);                      ///< T [s], > 0
  Scalar yaw = Scalar(0);                           ///< [rad]

  ValidationError check() const noexcept {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(start[c])) {
        return ValidationError::make("start", double(start[c]), "a finite value");
      }
      if (!std::isfinite(end[c])) {
        return ValidationError::make("end", double(end[c]), "a finite value");
      }
    }
    if (auto e = check_finite("start_time", double(start_time))) return e;
    if (auto e = check_positive("duration", double(duration))) return e;
    return check_finite("yaw", double(yaw));
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const { throw_if_invalid(check()); }
#endif

  FlatOutput<Scalar> sample(Scalar t) const noexcept {
    t = detail::finite_time(t);
    FlatOutput<Scalar> out;
    const Scalar inverse_duration = Scalar(1) / duration;
    const auto blend = detail::smooth_step9((t - start_time) * inverse_duration);
    const Vector3<Scalar> delta = end - start;
    out.position = start + delta * blend[0];
    Scalar scale = inverse_duration;
    out.velocity = delta * (blend[1] * scale);
    scale *= inverse_duration;
    out.acceleration = delta * (blend[2] * scale);
    scale *= inverse_duration;
    out.jerk = delta * (blend[3] * scale);
    scale *= inverse_duration;
    out.snap = delta * (blend[4] * scale);
    out.yaw = yaw;
    return out;
  }
};

using HoverReferenced = HoverReference<double>;
using CircleReferenced = CircleReference<double>;
using LineReferenced = LineReference<double>;
using HoverReferencef = HoverReference<float>;
using CircleReferencef = CircleReference<float>;
using LineReferencef = LineReference<float>;

}  // namespace quadctl
