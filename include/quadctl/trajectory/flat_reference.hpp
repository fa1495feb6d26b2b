// Roll/pitch references from a desired specific-force vector and the yaw reference, eqs (61)-(62),
// with their first and second time derivatives computed exactly from the force's derivatives
// (docs/theory.md, "Flatness references").
//
// With b = f/|f| the desired thrust direction, eq (3)'s third column R a3 = b gives
//   sin(theta_d)            = b_x cos(psi_d) + b_y sin(psi_d)      =: a      (62)
//   sin(phi_d) cos(theta_d) = b_x sin(psi_d) - b_y cos(psi_d)      =: c      (61)
// (eqs (61)-(62) use F = |f|). Differentiating these two identities twice gives the rates.
#pragma once

#include <cmath>

#include "quadctl/core/status.hpp"
#include "quadctl/core/types.hpp"
#include "quadctl/model/euler_zxy.hpp"
#include "quadctl/trajectory/flat_output.hpp"

namespace quadctl {

/// Guards of the flatness map.
template <typename Scalar>
struct FlatReferenceGuard {
  /// Below this specific force [m/s^2] the direction is undefined (free fall): the previous
  /// direction cannot be known here, so the vertical is used and kAsinClamped is raised.
  static constexpr Scalar kMinForce = Scalar(1e-3);
  /// |sin| arguments are clamped to 1 - kAsinMargin so that cos(theta_d), cos(phi_d) > 0.
  static constexpr Scalar kAsinMargin = Scalar(1e-6);
};

/// Roll and pitch references (phi_d, theta_d) with derivatives.
template <typename Scalar>
struct RollPitchReference {
  Scalar roll = Scalar(0), pitch = Scalar(0);
  Scalar roll_rate = Scalar(0), pitch_rate = Scalar(0);
  Scalar roll_acceleration = Scalar(0), pitch_acceleration = Scalar(0);
  StepReport report;  ///< kAsinClamped when an argument was clamped (or |f| too small)
};

/// The rotated components A(v) = v_x cos(psi) + v_y sin(psi), C(v) = v_x sin(psi) - v_y cos(psi).
namespace detail {
template <typename Scalar>
struct YawFrame {
  Scalar cos_yaw, sin_yaw;
  static YawFrame of(Scalar yaw) noexcept {
    const SinCos<Scalar> t = sin_cos(yaw);  // model/euler_zxy.hpp
    return {t.cos, t.sin};
  }
  Scalar along(const Vector3<Scalar>& v) const noexcept { return v[0] * cos_yaw + v[1] * sin_yaw; }
  Scalar across(const Vector3<Scalar>& v) const noexcept { return v[0] * sin_yaw - v[1] * cos_yaw; }
};

template <typename Scalar>
inline Scalar clamp_sine(Scalar value, StepReport& report) noexcept {
  const Scalar limit = Scalar(1) - FlatReferenceGuard<Scalar>::kAsinMargin;
  if (!(value <= limit && value >= -limit)) {
    report.raise(StatusFlag::kAsinClamped);
    return clamp_finite(value, -limit, limit);
  }
  return value;
}
}  // namespace detail

/// Angles only, eqs (61)-(62) (the command-filtered path needs no derivatives).
template <typename Scalar>
inline RollPitchReference<Scalar> roll_pitch_from_force(const Vector3<Scalar>& force,
                                                        Scalar yaw) noexcept {
  using std::asin;
  using std::sqrt;
  RollPitchReference<Scalar> out;
  const Scalar norm = force.norm();
  if (!(norm >= FlatReferenceGuard<Scalar>::kMinForce)) {
    out.report.raise(StatusFlag::kAsinClamped);
    return out;
  }
  const detail::YawFrame<Scalar> frame = detail::YawFrame<Scalar>::of(yaw);
  // With A = A(f), C = C(f): a = A/|f| and c/cos(theta) = C / sqrt(|f|^2 - A^2) (since
  // cos(theta) = sqrt(1 - a^2)): two independent sqrt-divide chains instead of one serial chain
  // through b = f/|f|. A clamped a falls back to the unit-vector form.
  const Scalar along = frame.along(force), across = frame.across(force);
  const Scalar a_raw = along / norm;
  const Scalar a = detail::clamp_sine(a_raw, out.report);
  const Scalar q = a == a_raw ? across / sqrt(force.squaredNorm() - along * along)
                              : (across / norm) / sqrt(Scalar(1) - a * a);
  out.pitch = asin(a);
  out.roll = asin(detail::clamp_sine(q, out.report));
  return out;
}

/// Angles and their first and second derivatives from f, f', f'' and (psi, psi', psi'').
template <typename Scalar>
inline RollPitchReference<Scalar> roll_pitch_from_force(const Vector3<Scalar>& force,
                                                        const Vector3<Scalar>& force_rate,
                                                        const Vector3<Scalar>& force_acceleration,
                                                        Scalar yaw, Scalar yaw_rate,
                                                        Scalar yaw_acceleration) noexcept {
  using std::asin;
  using std::sqrt;
  RollPitchReference<Scalar> out;
  const Scalar n = force.norm();
  if (!(n >= FlatReferenceGuard<Scalar>::kMinForce)) {
    out.report.raise(StatusFlag::kAsinClamped);
    return out;
  }
  const detail::YawFrame<Scalar> frame = detail::YawFrame<Scalar>::of(yaw);
  // Unit vector b = f/n and its derivatives: f = n b, f' = n' b + n b', f'' = n'' b + 2 n' b' + n
  // b''.
  const Vector3<Scalar> b = force / n;
  const Scalar n_dot = b.dot(force_rate);
  const Vector3<Scalar> b_dot = (force_rate - n_dot * b) / n;
  const Scalar n_ddot = b_dot.dot(force_rate) + b.dot(force_acceleration);
  const Vector3<Scalar> b_ddot = (force_acceleration - Scalar(2) * n_dot * b_dot - n_ddot * b) / n;

  // a = A(b), c = C(b); d/dt A(v) = A(v') - psi' C(v), d/dt C(v) = C(v') + psi' A(v).
  const Scalar w = yaw_rate, w_dot = yaw_acceleration;
  const Scalar a_raw = frame.along(b), c = frame.across(b);
  const Scalar a_dot = frame.along(b_dot) - w * c;
  const Scalar c_dot = frame.across(b_dot) + w * a_raw;
  const Scalar a_ddot =
      frame.along(b_ddot) - Scalar(2) * w * frame.across(b_dot) - w_dot * c - w * w * a_raw;
  const Scalar c_ddot =
      frame.across(b_ddot) + Scalar(2) * w * frame.along(b_dot) + w_dot * a_raw - w * w * c;

  // (62): sin(theta) = a -> theta' cos(theta) = a', theta'' cos - theta'^2 sin = a''.
  const Scalar a = detail::clamp_sine(a_raw, out.report);
  const Scalar ct = sqrt(Scalar(1) - a * a), st = a;
  out.pitch = asin(a);
  out.pitch_rate = a_dot / ct;
  out.pitch_acceleration = (a_ddot + out.pitch_rate * out.pitch_rate * st) / ct;

  // (61): sin(phi) cos(theta) = c. Differentiating:
  //   phi' cphi ctheta - sphi stheta theta' = c'
  //   phi'' cphi ctheta - (phi'^2 + theta'^2) sphi ctheta - 2 phi' theta' cphi stheta
  //     - sphi stheta theta'' = c''.
  const Scalar q = detail::clamp_sine(c / ct, out.report);
  const Scalar sp = q, cp = sqrt(Scalar(1) - q * q);
  out.roll = asin(q);
  const Scalar td = out.pitch_rate, tdd = out.pitch_acceleration;
  out.roll_rate = (c_dot + sp * st * td) / (cp * ct);
  const Scalar pd = out.roll_rate;
  out.roll_acceleration =
      (c_ddot + (pd * pd + td * td) * sp * ct + Scalar(2) * pd * td * cp * st + sp * st * tdd) /
      (cp * ct);
  return out;
}

/// The trajectory's feed-forward specific force etaddot_d + g a3 (eqs (8)-(10) at zero error)
/// and its derivatives (jerk, snap): the reference of Section 3.4.
template <typename Scalar>
inline RollPitchReference<Scalar> roll_pitch_from_flat_output(const FlatOutput<Scalar>& reference,
                                                              Scalar gravity) noexcept {
  Vector3<Scalar> force = reference.acceleration;
  force[2] += gravity;
  return roll_pitch_from_force(force, reference.jerk, reference.snap, reference.yaw,
                               reference.yaw_rate, reference.yaw_acceleration);
}

}  // namespace quadctl
