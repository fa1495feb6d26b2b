// z-x-y Euler angles: rotation matrix eq (3) and the Euler-rate map T of eq (4).
#pragma once

#include <cmath>
#include <type_traits>

#include "quadctl/core/types.hpp"

namespace quadctl {

/// Guard of eq (4)'s inverse: det T = cos(phi); below this |cos(phi)| it is clamped (and flagged).
template <typename Scalar>
struct EulerGuard {
  static constexpr Scalar kMinCosRoll = Scalar(1e-6);
};

/// R = Rz(psi) Rx(phi) Ry(theta), eq (3), with euler = (phi, theta, psi). Body-to-world.
template <typename Scalar>
inline Matrix3<Scalar> rotation_zxy(const Vector3<Scalar>& euler) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cphi = cos(euler[0]), sphi = sin(euler[0]);
  const Scalar cth = cos(euler[1]), sth = sin(euler[1]);
  const Scalar cpsi = cos(euler[2]), spsi = sin(euler[2]);
  Matrix3<Scalar> r;
  r << cth * cpsi - sphi * sth * spsi, -cphi * spsi, sth * cpsi + sphi * cth * spsi,  //
      cth * spsi + sphi * sth * cpsi, cphi * cpsi, sth * spsi - sphi * cth * cpsi,    //
      -cphi * sth, sphi, cphi * cth;
  return r;
}

/// sin and cos of one angle.
template <typename Scalar>
struct SinCos {
  Scalar sin = Scalar(0);
  Scalar cos = Scalar(1);
};

/// sin(x) and cos(x) inline, for the controllers' per-step path. double: Cody-Waite reduction
/// r = x - n pi/2 (pi/2 split into 33 + 33 + 53 bits, so n * part is exact for |n| < 2^20) and
/// the Taylor polynomials of sin and cos on |r| <= pi/4 to degree 15 and 16 (truncation
/// < 1e-17), in Estrin form: within 2.5 ulp of the exact values (tested; 2.2 measured, at
/// |x| ~ 1e5 where r carries the rounding of the reduction), and several of them overlap where
/// libm calls run one after another. |x| > 1e5 and non-finite x go to std::sin/std::cos. float:
/// std::sin/std::cos (the float library calls are already cheap).
template <typename Scalar>
inline SinCos<Scalar> sin_cos(Scalar x) noexcept {
  if constexpr (std::is_same_v<Scalar, double>) {
    if (!(std::abs(x) <= 1e5)) return {std::sin(x), std::cos(x)};
    // n = round(x 2/pi) by the 1.5 * 2^52 trick (default rounding mode; no SSE4.1 needed).
    const double n = (x * 0x1.45f306dc9c883p-1 + 0x1.8p52) - 0x1.8p52;
    const double r =
        ((x - n * 0x1.921fb54400000p+0) - n * 0x1.0b4611a600000p-34) - n * 0x1.3198a2e037073p-69;
    const double z = r * r, z2 = z * z, z4 = z2 * z2;
    const double ps =
        (-1.0 / 6 + z * (1.0 / 120)) + z2 * (-1.0 / 5040 + z * (1.0 / 362880)) +
        z4 * ((-1.0 / 39916800 + z * (1.0 / 6227020800)) + z2 * (-1.0 / 1307674368000));
    const double pc =
        (1.0 / 24 + z * (-1.0 / 720)) + z2 * (1.0 / 40320 + z * (-1.0 / 3628800)) +
        z4 * ((1.0 / 479001600 + z * (-1.0 / 87178291200)) + z2 * (1.0 / 20922789888000));
    const double s = r + (r * z) * ps;
    const double c = (1.0 - 0.5 * z) + z2 * pc;
    const long quadrant = static_cast<long>(n);  // x = r + quadrant pi/2
    const double s1 = (quadrant & 1) != 0 ? c : s;
    const double c1 = (quadrant & 1) != 0 ? s : c;
    return {(quadrant & 2) != 0 ? -s1 : s1, ((quadrant + 1) & 2) != 0 ? -c1 : c1};
  } else {
    return {std::sin(x), std::cos(x)};
  }
}

/// Rf = R a3 from the sines and cosines of (phi, theta, psi), eqs (8)-(10), for callers that
/// already hold them.
template <typename Scalar>
inline Vector3<Scalar> thrust_direction(const SinCos<Scalar>& phi, const SinCos<Scalar>& theta,
                                        const SinCos<Scalar>& psi) noexcept {
  return Vector3<Scalar>(theta.sin * psi.cos + phi.sin * theta.cos * psi.sin,
                         theta.sin * psi.sin - phi.sin * theta.cos * psi.cos, phi.cos * theta.cos);
}

/// Third column of R, R a3 = Rf (the thrust direction in the world frame), eqs (8)-(10).
template <typename Scalar>
inline Vector3<Scalar> thrust_direction(const Vector3<Scalar>& euler) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cphi = cos(euler[0]), sphi = sin(euler[0]);
  const Scalar cth = cos(euler[1]), sth = sin(euler[1]);
  const Scalar cpsi = cos(euler[2]), spsi = sin(euler[2]);
  return Vector3<Scalar>(sth * cpsi + sphi * cth * spsi, sth * spsi - sphi * cth * cpsi,
                         cphi * cth);
}

/// T(phi, theta) of eq (4): Omega_B = T * Theta_dot.
template <typename Scalar>
inline Matrix3<Scalar> euler_rate_matrix(const Vector3<Scalar>& euler) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cphi = cos(euler[0]), sphi = sin(euler[0]);
  const Scalar cth = cos(euler[1]), sth = sin(euler[1]);
  Matrix3<Scalar> t;
  t << cth, Scalar(0), -cphi * sth,  //
      Scalar(0), Scalar(1), sphi,    //
      sth, Scalar(0), cphi * cth;
  return t;
}

/// Omega_B = T(phi, theta) Theta_dot, eq (4).
template <typename Scalar>
inline Vector3<Scalar> body_rate_from_euler_rate(const Vector3<Scalar>& euler,
                                                 const Vector3<Scalar>& euler_rate) noexcept {
  return euler_rate_matrix(euler) * euler_rate;
}

/// Theta_dot = T^-1 Omega_B, the inverse of eq (4) in closed form:
///   phi_dot = c(theta) p + s(theta) r,  psi_dot = (-s(theta) p + c(theta) r) / c(phi),
///   theta_dot = q - s(phi) psi_dot.
/// det T = cos(phi): where |cos(phi)| < EulerGuard::kMinCosRoll it is clamped to that magnitude
/// (keeping its sign) and `singular` is set, so the result stays finite.
template <typename Scalar>
inline Vector3<Scalar> euler_rate_from_body_rate(const Vector3<Scalar>& euler,
                                                 const Vector3<Scalar>& body_rate,
                                                 bool& singular) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cphi_raw = cos(euler[0]), sphi = sin(euler[0]);
  const Scalar cth = cos(euler[1]), sth = sin(euler[1]);
  const Scalar guard = EulerGuard<Scalar>::kMinCosRoll;
  singular = !(std::abs(cphi_raw) >= guard);
  const Scalar cphi = singular ? (cphi_raw < Scalar(0) ? -guard : guard) : cphi_raw;
  const Scalar p = body_rate[0], q = body_rate[1], r = body_rate[2];
  const Scalar psi_dot = (-sth * p + cth * r) / cphi;
  return Vector3<Scalar>(cth * p + sth * r, q - sphi * psi_dot, psi_dot);
}

template <typename Scalar>
inline Vector3<Scalar> euler_rate_from_body_rate(const Vector3<Scalar>& euler,
                                                 const Vector3<Scalar>& body_rate) noexcept {
  bool singular = false;
  return euler_rate_from_body_rate(euler, body_rate, singular);
}

/// Inverse of eq (3): (phi, theta, psi) from a rotation matrix, phi in [-pi/2, pi/2].
/// From the third row (-c(phi)s(theta), s(phi), c(phi)c(theta)) and second column
/// (-c(phi)s(psi), c(phi)c(psi)).
template <typename Scalar>
inline Vector3<Scalar> euler_zxy_from_rotation(const Matrix3<Scalar>& r) noexcept {
  using std::asin;
  using std::atan2;
  const Scalar s_phi = clamp_finite(r(2, 1), Scalar(-1), Scalar(1));
  return Vector3<Scalar>(asin(s_phi), atan2(-r(2, 0), r(2, 2)), atan2(-r(0, 1), r(1, 1)));
}

}  // namespace quadctl
