// Parameter projection for bounded adaptive laws (docs/theory.md, "Projection").
//
// For a box Omega = [lo, hi] per parameter, Proj(c_hat, y) modifies the raw rate y so that the
// estimate cannot leave Omega, while (c_hat - c)(Proj(c_hat, y) - y) <= 0 for the true value c
// (inside the bounds for the hard operator, inside [lo + layer, hi - layer] for the smooth one).
// With the paper's c~ = c - c_hat that is c~ (Proj - y) >= 0, which keeps the Lyapunov argument
// of Theorem 1 valid: the parameter term -(c~/gamma) Proj(...) of V-dot differs from the
// unprojected one by a non-positive amount.
#pragma once

#include <algorithm>

#include "quadctl/core/types.hpp"

namespace quadctl {

/// Hard projection: the rate component pushing outward at (or beyond) a bound is removed.
template <typename Scalar>
inline Scalar project_hard(Scalar estimate, Scalar rate, Scalar lo, Scalar hi) noexcept {
  if (estimate >= hi && rate > Scalar(0)) return Scalar(0);
  if (estimate <= lo && rate < Scalar(0)) return Scalar(0);
  return rate;
}

/// Smooth projection with a boundary layer of width `layer` inside the bounds: an outward rate is
/// scaled by (distance to the bound) / layer, reaching zero on the bound. The projected rate is
/// continuous in the estimate (Lipschitz), which keeps ODE solvers happy. layer <= 0 degrades to
/// the hard operator. The inequality holds for true values in [lo + layer, hi - layer].
template <typename Scalar>
inline Scalar project_smooth(Scalar estimate, Scalar rate, Scalar lo, Scalar hi,
                             Scalar layer) noexcept {
  if (!(layer > Scalar(0))) return project_hard(estimate, rate, lo, hi);
  if (rate > Scalar(0)) {
    const Scalar room = (hi - estimate) / layer;
    if (room < Scalar(1)) return rate * std::max(room, Scalar(0));
  } else if (rate < Scalar(0)) {
    const Scalar room = (estimate - lo) / layer;
    if (room < Scalar(1)) return rate * std::max(room, Scalar(0));
  }
  return rate;
}

/// Box projection of a vector of estimates, with per-component bounds.
template <typename Scalar, int N>
struct BoxProjection {
  using Vector = Eigen::Matrix<Scalar, N, 1>;
  Vector lower = Vector::Constant(-Scalar(1));
  Vector upper = Vector::Constant(Scalar(1));
  /// Boundary-layer width as a fraction of (upper - lower); 0 = hard projection.
  Scalar layer_fraction = Scalar(0);

  /// Projected continuous-time rate Proj(estimate, rate).
  Vector rate(const Vector& estimate, const Vector& raw_rate) const noexcept {
    Vector out;
    for (int i = 0; i < N; ++i) {
      const Scalar layer = layer_fraction * (upper[i] - lower[i]);
      out[i] = project_smooth(estimate[i], raw_rate[i], lower[i], upper[i], layer);
    }
    return out;
  }

  /// Discrete step: explicit Euler on the projected rate, then clamped into the bounds (the
  /// projected rate alone can overshoot a bound within one step).
  Vector step(const Vector& estimate, const Vector& raw_rate, Scalar dt) const noexcept {
    Vector next = estimate + dt * rate(estimate, raw_rate);
    return clamp(next);
  }

  /// Clamp into [lower, upper]; NaN maps to the lower bound.
  Vector clamp(const Vector& v) const noexcept {
    Vector out;
    for (int i = 0; i < N; ++i)
      out[i] = clamp_finite(v[i], lower[i], upper[i]);
    return out;
  }

  /// True when a component sits on (or within `tol` of) a bound.
  bool at_bound(const Vector& v, Scalar tol = Scalar(0)) const noexcept {
    for (int i = 0; i < N; ++i) {
      if (v[i] <= lower[i] + tol || v[i] >= upper[i] - tol) return true;
    }
    return false;
  }
};

}  // namespace quadctl
