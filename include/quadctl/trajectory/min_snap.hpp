// Minimum-derivative (minimum-snap for position, minimum-jerk/-acceleration for yaw) piecewise
// polynomials through waypoints, solved in O(N) time and memory by a block-tridiagonal Cholesky
// (block Thomas) factorisation of the reduced problem over the free end derivatives. The
// formulation, the scaling and the proofs are in docs/trajectory.md, eqs (T1)-(T9).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "quadctl/core/error.hpp"
#include "quadctl/core/types.hpp"
#include "quadctl/trajectory/polynomial.hpp"

namespace quadctl {

/// One waypoint of a minimum-derivative problem: the position is always fixed; a velocity,
/// acceleration or jerk that is given is fixed too (it must be of an order below the minimised
/// order). Derivatives that are not given are optimised at interior waypoints and are zero at the
/// first and the last waypoint (rest to rest).
template <typename Scalar, int D>
struct WaypointConstraint {
  using Vector = Eigen::Matrix<Scalar, D, 1>;
  Scalar time = Scalar(0);                    ///< [s], strictly increasing along the list
  Vector position = Vector::Zero();           ///< [m] (or [rad] for yaw)
  std::optional<Vector> velocity{};           ///< first derivative, fixed when given
  std::optional<Vector> acceleration{};       ///< second derivative, fixed when given
  std::optional<Vector> jerk{};               ///< third derivative, fixed when given

  /// The fixed j-th derivative (j = 1..3), or nullptr when it is not given.
  const Vector* derivative(int j) const noexcept {
    const std::optional<Vector>* field = j == 1 ? &velocity : j == 2 ? &acceleration : &jerk;
    return (j >= 1 && j <= 3 && field->has_value()) ? &**field : nullptr;
  }
};

using WaypointConstraint3d = WaypointConstraint<double, 3>;
using WaypointConstraint3f = WaypointConstraint<float, 3>;

/// Orders `minimum_derivative_trajectory` accepts: 2 (acceleration, cubic pieces), 3 (jerk,
/// quintic), 4 (snap, degree 7).
constexpr int kMinDerivativeOrder = 2;

namespace detail {

inline const char* derivative_name(int j) noexcept {
  return j == 1 ? "velocity" : j == 2 ? "acceleration" : "jerk";
}

template <typename Derived>
ValidationError check_finite_vector(const char* name, const Eigen::MatrixBase<Derived>& v,
                                    int waypoint) noexcept {
  for (int c = 0; c < v.size(); ++c) {
    if (!std::isfinite(v[c])) {
      char field[ValidationError::kFieldCapacity];
      std::snprintf(field, sizeof(field), "%s[%d]", name, c);
      return ValidationError::make(field, double(v[c]), "a finite value")
          .within("waypoints", waypoint);
    }
  }
  return {};
}

}  // namespace detail

/// Non-throwing validation of a minimum-derivative problem. Returns an empty error when the
/// problem is well posed, otherwise names `waypoints[i].field`, the value and the expectation:
/// at least two waypoints, order in [2, 4], finite times strictly increasing (with finite
/// durations and inverse durations), finite positions and given derivatives, and no fixed
/// derivative of order >= `order`.
template <typename Scalar, int D>
ValidationError check_waypoints(const std::vector<WaypointConstraint<Scalar, D>>& waypoints,
                                int order) noexcept {
  if (order < kMinDerivativeOrder || order > kMaxDerivativeOrder) {
    return ValidationError::make("order", double(order),
                                 "2 (min. acceleration), 3 (min. jerk) or 4 (min. snap)");
  }
  if (waypoints.size() < 2) {
    return ValidationError::make("waypoints.size", double(waypoints.size()),
                                 "at least 2 waypoints");
  }
  static const char* const kTooHigh[4] = {
      "", "",
      "no acceleration when order = 2 (only derivatives below the minimised order can be fixed)",
      "no jerk when order <= 3 (only derivatives below the minimised order can be fixed)"};
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const int index = static_cast<int>(i);
    const auto& w = waypoints[i];
    if (!std::isfinite(w.time)) {
      return ValidationError::make("time", double(w.time), "a finite value")
          .within("waypoints", index);
    }
    if (i > 0) {
      const Scalar duration = w.time - waypoints[i - 1].time;
      if (!(duration > Scalar(0))) {
        return ValidationError::make("time", double(w.time),
                                     "a time > the previous waypoint's time (strictly increasing)")
            .within("waypoints", index);
      }
      if (!std::isfinite(duration) || !std::isfinite(Scalar(1) / duration)) {
        return ValidationError::make("time", double(w.time),
                                     "a duration from the previous waypoint that is finite and "
                                     "has a finite inverse")
            .within("waypoints", index);
      }
    }
    if (auto e = detail::check_finite_vector("position", w.position, index)) return e;
    for (int j = 1; j <= 3; ++j) {
      const auto* value = w.derivative(j);
      if (value == nullptr) continue;
      if (j >= order) {
        return ValidationError::make(detail::derivative_name(j), double(order), kTooHigh[j])
            .within("waypoints", index);
      }
      if (auto e = detail::check_finite_vector(detail::derivative_name(j), *value, index)) {
        return e;
      }
    }
  }
  return {};
}

namespace detail {

/// x^(-n - 1/2) for x > 0, integer n >= 0, without std::pow.
template <typename Scalar>
Scalar inverse_half_power(Scalar x, int n) noexcept {
  Scalar p = std::sqrt(x);
  for (int i = 0; i < n; ++i) p *= x;
  return Scalar(1) / p;
}

/// The solver for one order R (block size R - 1), see docs/trajectory.md "Reduced problem".
template <typename Scalar, int D, int R>
ValidationError solve_minimum_derivative(
    const std::vector<WaypointConstraint<Scalar, D>>& waypoints,
    PiecewisePolynomial<Scalar, D>& out) {
  constexpr int kBlock = R - 1;  // unknown derivatives 1..R-1 per waypoint
  constexpr int kLocal = 2 * R;  // end data of one segment
  using Block = Eigen::Matrix<Scalar, kBlock, kBlock>;
  using Rhs = Eigen::Matrix<Scalar, kBlock, D>;
  using Local = Eigen::Matrix<Scalar, kLocal, kLocal>;
  using LocalVector = Eigen::Matrix<Scalar, kLocal, 1>;
  using LocalData = Eigen::Matrix<Scalar, kLocal, D>;
  using Vector = Eigen::Matrix<Scalar, D, 1>;

  const auto& hessian = HermiteTables<Scalar, R>::get().cost;
  const std::size_t waypoint_count = waypoints.size();
  const std::size_t last = waypoint_count - 1;

  // Per-waypoint scale h_k = shortest adjacent duration (eq (T6)).
  std::vector<Scalar> scale(waypoint_count);
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    const Scalar before = k > 0 ? waypoints[k].time - waypoints[k - 1].time : Scalar(0);
    const Scalar after = k < last ? waypoints[k + 1].time - waypoints[k].time : Scalar(0);
    scale[k] = k == 0 ? after : k == last ? before : std::min(before, after);
  }
  // Fixed value of derivative j at waypoint k (given, or zero at the two ends); nullptr if free.
  const Vector zero = Vector::Zero();
  auto fixed_value = [&](std::size_t k, int j) -> const Vector* {
    const Vector* given = waypoints[k].derivative(j);
    if (given != nullptr) return given;
    return (k == 0 || k == last) ? &zero : nullptr;
  };

  std::vector<Block> diagonal(waypoint_count, Block::Zero());
  std::vector<Block> upper(waypoint_count, Block::Zero());  // couples k with k + 1
  std::vector<Rhs> rhs(waypoint_count, Rhs::Zero());

  // Assembly, one segment at a time (eqs (T5)-(T7)).
  for (std::size_t i = 0; i < last; ++i) {
    const Scalar duration = waypoints[i + 1].time - waypoints[i].time;
    LocalVector factor;
    factor[0] = factor[R] = inverse_half_power(duration, R - 1);  // T^(1/2-R) on positions
    const Scalar ratio_a = duration / scale[i];                   // >= 1
    const Scalar ratio_b = duration / scale[i + 1];               // >= 1
    Scalar fa = inverse_half_power(ratio_a, R - 1);
    Scalar fb = inverse_half_power(ratio_b, R - 1);
    for (int j = 1; j < R; ++j) {  // rho^(j+1/2-R) on scaled derivatives
      fa *= ratio_a;
      fb *= ratio_b;
      factor[j] = fa;
      factor[R + j] = fb;
    }
    Local g = factor.asDiagonal() * hessian * factor.asDiagonal();

    LocalData fixed = LocalData::Zero();
    LocalVector free_mask = LocalVector::Zero();
    fixed.row(0) = waypoints[i].position.transpose();
    fixed.row(R) = waypoints[i + 1].position.transpose();
    for (int j = 1; j < R; ++j) {
      for (int side = 0; side < 2; ++side) {
        const std::size_t k = i + static_cast<std::size_t>(side);
        const Vector* value = fixed_value(k, j);
        const int row = side * R + j;
        if (value == nullptr) {
          free_mask[row] = Scalar(1);
        } else {  // scaled unknown u = p^(j) h^(j+1/2-R) (eq (T6))
          Scalar s = inverse_half_power(scale[k], R - 1);
          for (int p = 0; p < j; ++p) s *= scale[k];
          fixed.row(row) = s * value->transpose();
        }
      }
    }
    const LocalData moved = g * fixed;  // fixed entries move to the right-hand side
    g = free_mask.asDiagonal() * g * free_mask.asDiagonal();
    for (int j = 1; j < R; ++j) {
      rhs[i].row(j - 1) -= free_mask[j] * moved.row(j);
      rhs[i + 1].row(j - 1) -= free_mask[R + j] * moved.row(R + j);
    }
    diagonal[i] += g.template block<kBlock, kBlock>(1, 1);
    diagonal[i + 1] += g.template block<kBlock, kBlock>(R + 1, R + 1);
    upper[i] = g.template block<kBlock, kBlock>(1, R + 1);
  }
  // Fixed unknowns: identity rows with their (scaled) value on the right (eq (T8)).
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    for (int j = 1; j < R; ++j) {
      const Vector* value = fixed_value(k, j);
      if (value == nullptr) continue;
      Scalar s = inverse_half_power(scale[k], R - 1);
      for (int p = 0; p < j; ++p) s *= scale[k];
      diagonal[k](j - 1, j - 1) = Scalar(1);
      rhs[k].row(j - 1) = s * value->transpose();
    }
  }

  // Block Thomas = block Cholesky of the SPD block-tridiagonal system (eq (T9)).
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    const Eigen::LLT<Block> llt(diagonal[k]);
    if (llt.info() != Eigen::Success) {
      return ValidationError::make("time", double(waypoints[k].time),
                                   "segment durations for which the reduced Hessian stays "
                                   "numerically positive definite")
          .within("waypoints", static_cast<int>(k));
    }
    rhs[k] = llt.solve(rhs[k]);
    if (k < last) {
      const Block coupling = upper[k];
      upper[k] = llt.solve(coupling);  // C'_k = D_k^-1 B_k
      diagonal[k + 1].noalias() -= coupling.transpose() * upper[k];
      rhs[k + 1].noalias() -= coupling.transpose() * rhs[k];
    }
  }
  for (std::size_t k = last; k-- > 0;) rhs[k].noalias() -= upper[k] * rhs[k + 1];

  // Unscale and build the Hermite segments (eq (T4)).
  std::vector<Scalar> times(waypoint_count);
  std::vector<Eigen::Matrix<Scalar, D, kMaxDerivativeOrder>> derivatives(waypoint_count);
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    times[k] = waypoints[k].time;
    auto& d = derivatives[k];
    d.setZero();
    d.col(0) = waypoints[k].position;
    Scalar s = inverse_half_power(scale[k], R - 1);
    for (int j = 1; j < R; ++j) {
      s *= scale[k];
      const Vector* value = fixed_value(k, j);
      d.col(j) = value != nullptr ? *value : Vector(rhs[k].row(j - 1).transpose() / s);
    }
    if (!d.allFinite()) {
      return ValidationError::make("time", double(waypoints[k].time),
                                   "a problem whose solution is finite (check the scale of the "
                                   "durations and positions)")
          .within("waypoints", static_cast<int>(k));
    }
  }
  return piecewise_hermite<Scalar, D>(times, derivatives, R, out);
}

}  // namespace detail

/// Non-throwing form of minimum_derivative_trajectory(): validates (check_waypoints), solves and
/// writes the result into `out`. On error `out` is unchanged and the error says what is wrong.
template <typename Scalar, int D>
ValidationError solve_minimum_derivative(
    const std::vector<WaypointConstraint<Scalar, D>>& waypoints, int order,
    PiecewisePolynomial<Scalar, D>& out) {
  if (auto e = check_waypoints(waypoints, order)) return e;
  switch (order) {
    case 2:
      return detail::solve_minimum_derivative<Scalar, D, 2>(waypoints, out);
    case 3:
      return detail::solve_minimum_derivative<Scalar, D, 3>(waypoints, out);
    default:
      return detail::solve_minimum_derivative<Scalar, D, 4>(waypoints, out);
  }
}

#if QUADCTL_HAS_EXCEPTIONS
/// The piecewise polynomial of degree 2*order-1 through `waypoints` that minimises
/// integral |d^order p / dt^order|^2 dt, with derivatives 0..order-1 continuous at interior
/// waypoints, given derivatives fixed, the others free at interior waypoints and zero at the two
/// ends (docs/trajectory.md). order = 4 is minimum snap. Each axis is optimal independently (one
/// factorisation serves all D axes). O(N) time and memory. Throws InvalidArgument on bad input.
template <typename Scalar, int D>
PiecewisePolynomial<Scalar, D> minimum_derivative_trajectory(
    const std::vector<WaypointConstraint<Scalar, D>>& waypoints, int order = 4) {
  PiecewisePolynomial<Scalar, D> result;
  throw_if_invalid(solve_minimum_derivative(waypoints, order, result));
  return result;
}
#endif

/// Nominal speed and acceleration for time allocation (allocate_times()).
template <typename Scalar>
struct TimeAllocation {
  Scalar speed = Scalar(1);               ///< nominal cruise speed [m/s]
  Scalar acceleration = Scalar(1);        ///< nominal acceleration and deceleration [m/s^2]
  Scalar minimum_duration = Scalar(0.1);  ///< floor for short or zero-length segments [s]

  ValidationError check() const noexcept {
    if (auto e = check_positive("speed", double(speed))) return e;
    if (auto e = check_positive("acceleration", double(acceleration))) return e;
    if (auto e = check_positive("minimum_duration", double(minimum_duration))) return e;
    return {};
  }
#if QUADCTL_HAS_EXCEPTIONS
  void validate() const { throw_if_invalid(check()); }
#endif

  /// Rest-to-rest trapezoidal (or, when too short to reach the speed, triangular) profile time
  /// over `distance`: d/v + v/a if d >= v^2/a, else 2 sqrt(d/a); at least minimum_duration.
  Scalar duration(Scalar distance) const noexcept {
    const Scalar cruise_distance = speed * speed / acceleration;
    const Scalar t = distance >= cruise_distance ? distance / speed + speed / acceleration
                                                 : Scalar(2) * std::sqrt(distance / acceleration);
    return std::max(t, minimum_duration);
  }
};

/// Non-throwing time allocation: waypoint times starting at `start_time`, each segment lasting
/// TimeAllocation::duration(|p_{i+1} - p_i|). Writes N + 1 times into `times`.
template <typename Scalar, int D>
ValidationError allocate_times(const std::vector<Eigen::Matrix<Scalar, D, 1>>& positions,
                               const TimeAllocation<Scalar>& options, Scalar start_time,
                               std::vector<Scalar>& times) {
  if (auto e = options.check()) return e.within("options");
  if (positions.size() < 2) {
    return ValidationError::make("positions.size", double(positions.size()),
                                 "at least 2 positions");
  }
  if (!std::isfinite(start_time)) {
    return ValidationError::make("start_time", double(start_time), "a finite value");
  }
  for (std::size_t i = 0; i < positions.size(); ++i) {
    for (int c = 0; c < D; ++c) {
      if (!std::isfinite(positions[i][c])) {
        char field[ValidationError::kFieldCapacity];
        std::snprintf(field, sizeof(field), "positions[%d][%d]", static_cast<int>(i), c);
        return ValidationError::make(field, double(positions[i][c]), "a finite value");
      }
    }
  }
  std::vector<Scalar> result(positions.size());
  result[0] = start_time;
  for (std::size_t i = 1; i < positions.size(); ++i) {
    result[i] = result[i - 1] + options.duration((positions[i] - positions[i - 1]).norm());
  }
  times = std::move(result);
  return {};
}

#if QUADCTL_HAS_EXCEPTIONS
/// Throwing form of allocate_times().
template <typename Scalar, int D>
std::vector<Scalar> allocate_times(const std::vector<Eigen::Matrix<Scalar, D, 1>>& positions,
                                   const TimeAllocation<Scalar>& options,
                                   Scalar start_time = Scalar(0)) {
  std::vector<Scalar> times;
  throw_if_invalid(allocate_times(positions, options, start_time, times));
  return times;
}
#endif

}  // namespace quadctl
