// Lyapunov function of Theorem 1, V = V2 + V4 + V6 + V8 (eqs (19), (29), (35), (39)), and the
// dissipation W it is designed to satisfy, V-dot = -W (docs/theory.md). For verification and logs:
// the parameter-error terms need the true coefficients, which only a simulator knows.
#pragma once

#include "quadctl/control/types.hpp"

namespace quadctl {

/// V's parts and W. Parameter terms of channels with gamma = 0 are left out (constant errors).
template <typename Scalar>
struct LyapunovTerms {
  Scalar v2 = Scalar(0);  ///< (19): |e1|^2/2 + |e2|^2/2 + c~_F^2 / (2 gamma_F c_F)
  Scalar v4 = Scalar(0);  ///< (29): e3^2/2 + e4^2/2 + rho~^2/(2 gamma_rho) + c~_x^2/(2 gamma_x c_x)
  Scalar v6 = Scalar(0);  ///< (35), pitch
  Scalar v8 = Scalar(0);  ///< (39), yaw
  Scalar w_position = Scalar(0);  ///< e1'k1 e1 + e2'k2 e2
  Scalar w_attitude = Scalar(0);  ///< sum k3 e3^2 + k4 e4^2 + ... + k8 e8^2

  Scalar total() const noexcept { return v2 + v4 + v6 + v8; }
  Scalar attitude() const noexcept { return v4 + v6 + v8; }
  /// W = sum k_i |e_i|^2: V-dot = -W along the design model with the laws of Theorem 1.
  Scalar dissipation() const noexcept { return w_position + w_attitude; }
};

/// V and W from the errors, the estimates and the true coefficients (for the torque-input form
/// CoefficientEstimates::from_params(true params)).
template <typename Scalar>
inline LyapunovTerms<Scalar> lyapunov_terms(const TrackingErrors<Scalar>& errors,
                                            const CoefficientEstimates<Scalar>& estimates,
                                            const CoefficientEstimates<Scalar>& truth,
                                            const BacksteppingGains<Scalar>& gains,
                                            const AdaptationGains<Scalar>& adaptation) noexcept {
  LyapunovTerms<Scalar> t;
  const Vector7<Scalar> hat = estimates.to_vector(), real = truth.to_vector();
  auto param_term = [&](int i) {
    const Scalar gamma = adaptation.channel[std::size_t(i)].rate;
    if (!(gamma > Scalar(0))) return Scalar(0);
    const Scalar tilde = real[i] - hat[i];
    // Gain coefficients are weighted by 1/c (eqs (19), (29)); couplings rho are not.
    const Scalar weight = i < 4 ? gamma * real[i] : gamma;
    return tilde * tilde / (Scalar(2) * weight);
  };
  t.v2 = Scalar(0.5) * (errors.e1.squaredNorm() + errors.e2.squaredNorm()) + param_term(0);
  Scalar* v[3] = {&t.v4, &t.v6, &t.v8};
  for (int i = 0; i < 3; ++i) {
    *v[i] = Scalar(0.5) * (errors.angle[i] * errors.angle[i] + errors.rate[i] * errors.rate[i]) +
            param_term(4 + i) + param_term(1 + i);
  }
  t.w_position = errors.e1.dot(gains.k1.cwiseProduct(errors.e1)) +
                 errors.e2.dot(gains.k2.cwiseProduct(errors.e2));
  t.w_attitude = errors.angle.dot(gains.angle.cwiseProduct(errors.angle)) +
                 errors.rate.dot(gains.rate.cwiseProduct(errors.rate));
  return t;
}

}  // namespace quadctl
