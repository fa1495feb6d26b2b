// Minimum-derivative (minimum-snap for position, minimum-jerk/-acceleration for yaw) piecewise
// polynomials through waypoints, solved in O(N) time and memory by a block-tridiagonal Cholesky
// (block Thomas) factorisation of the reduced problem over the free end derivatives. The
// formulation, the scaling and the proofs are in docs/trajectory.md, eqs (T1)-(T9).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <limits>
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
  Scalar time = Scalar(0);               ///< [s], strictly increasing along the list
  Vector position = Vector::Zero();      ///< [m] (or [rad] for yaw)
  std::optional<Vector> velocity{};      ///< first derivative, fixed when given
  std::optional<Vector> acceleration{};  ///< second derivative, fixed when given
  std::optional<Vector> jerk{};          ///< third derivative, fixed when given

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

/// In-place Cholesky factor (lower triangle) of a small SPD matrix; the inverse pivots are kept
/// for the solves. Fails where a pivot is <= 0, as Eigen::LLT does (a NaN pivot passes and is
/// caught by the finiteness check of the solution).
template <typename Scalar, int K>
struct SmallCholesky {
  Eigen::Matrix<Scalar, K, K> l;
  Scalar inverse_pivot[K];

  bool factor(const Eigen::Matrix<Scalar, K, K>& a) noexcept {
    for (int j = 0; j < K; ++j) {
      Scalar pivot = a(j, j);
      for (int p = 0; p < j; ++p)
        pivot -= l(j, p) * l(j, p);
      if (pivot <= Scalar(0)) return false;
      const Scalar root = std::sqrt(pivot);
      l(j, j) = root;
      inverse_pivot[j] = Scalar(1) / root;
      for (int i = j + 1; i < K; ++i) {
        Scalar v = a(i, j);
        for (int p = 0; p < j; ++p)
          v -= l(i, p) * l(j, p);
        l(i, j) = v * inverse_pivot[j];
      }
    }
    return true;
  }
  /// b := A^-1 b (forward then backward substitution, row by row).
  template <int C>
  void solve(Eigen::Matrix<Scalar, K, C>& b) const noexcept {
    for (int i = 0; i < K; ++i) {
      for (int p = 0; p < i; ++p)
        b.row(i) -= l(i, p) * b.row(p);
      b.row(i) *= inverse_pivot[i];
    }
    for (int i = K - 1; i >= 0; --i) {
      for (int p = i + 1; p < K; ++p)
        b.row(i) -= l(p, i) * b.row(p);
      b.row(i) *= inverse_pivot[i];
    }
  }
};

/// The solver for one order R (block size R - 1), see docs/trajectory.md "Reduced problem" and
/// "Implementation". One forward pass assembles segment k, completes the diagonal block of
/// waypoint k and eliminates it (eqs (T5)-(T9)); only C'_k and y_k are stored per waypoint. The
/// backward pass gives the solution; `out` is written (reusing its storage) only once every
/// check has passed, so on error it is unchanged.
template <typename Scalar, int D, int R>
ValidationError solve_minimum_derivative(
    const std::vector<WaypointConstraint<Scalar, D>>& waypoints,
    PiecewisePolynomial<Scalar, D>& out) {
  constexpr int kBlock = R - 1;  // unknown derivatives 1..R-1 per waypoint
  constexpr int kLocal = 2 * R;  // end data of one segment
  using Block = Eigen::Matrix<Scalar, kBlock, kBlock>;
  using Rhs = Eigen::Matrix<Scalar, kBlock, D>;
  using LocalData = Eigen::Matrix<Scalar, kLocal, D>;
  using Vector = Eigen::Matrix<Scalar, D, 1>;

  const HermiteTables<Scalar, R>& tables = HermiteTables<Scalar, R>::get();
  const std::size_t waypoint_count = waypoints.size();
  const std::size_t last = waypoint_count - 1;

  // What the passes need of one waypoint: which unknowns are free, their fixed values, and the
  // scale factors of eq (T6) with h = the shorter adjacent duration: unknown u_j = p^(j) / w_j,
  // w_j = h^(R - 1/2 - j).
  struct WaypointData {
    Scalar w[kBlock];
    const Vector* value[kBlock];  // nullptr where free
  };
  const Vector zero = Vector::Zero();
  auto waypoint_data = [&](std::size_t k) {
    WaypointData data;
    const Scalar before = k > 0 ? waypoints[k].time - waypoints[k - 1].time : Scalar(0);
    const Scalar after = k < last ? waypoints[k + 1].time - waypoints[k].time : Scalar(0);
    const Scalar h = k == 0 ? after : k == last ? before : std::min(before, after);
    Scalar w = std::sqrt(h);  // h^(1/2), then h^(R-1/2-j) for j = R-1 down to 1
    for (int j = kBlock; j >= 1; --j) {
      data.w[j - 1] = w;
      w *= h;
    }
    for (int j = 1; j < R; ++j) {
      const Vector* given = waypoints[k].derivative(j);
      data.value[j - 1] = given != nullptr ? given : (k == 0 || k == last) ? &zero : nullptr;
    }
    return data;
  };

  struct Node {
    Block coupling;  // C'_k = D_k^-1 B_k (eq (T9))
    Rhs rhs;         // y_k, after the backward pass the scaled solution u_k
  };
  std::vector<Node> nodes(waypoint_count);

  // Running diagonal block and right-hand side of the current waypoint (eq (T9)).
  Block diagonal = Block::Zero();
  Rhs rhs = Rhs::Zero();
  WaypointData left = waypoint_data(0);
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    Block next_diagonal = Block::Zero();
    Rhs next_rhs = Rhs::Zero();
    Block upper = Block::Zero();
    WaypointData right;
    if (k < last) {
      // Segment k's scaled local Hessian F H F (eq (T7)): F = T^(1/2-R) on the positions and
      // (T/h)^(j+1/2-R) = T^(j+1/2-R) w_j on derivative j; rows and columns of fixed entries are
      // dropped (masked F). Fixed entries move to the right-hand side as F H F d_fixed, where
      // F d_fixed = T^(j+1/2-R) p^(j) needs no scale at all.
      right = waypoint_data(k + 1);
      const Scalar duration = waypoints[k + 1].time - waypoints[k].time;
      const Scalar inverse_duration = Scalar(1) / duration;
      Scalar t_power[R];  // T^(j+1/2-R), j = 0..R-1
      t_power[R - 1] = std::sqrt(inverse_duration);
      for (int j = R - 1; j > 0; --j)
        t_power[j - 1] = t_power[j] * inverse_duration;
      Scalar free_factor[kLocal];  // masked F: zero on fixed entries
      LocalData fixed;             // F d on fixed entries, zero on free ones
      free_factor[0] = free_factor[R] = Scalar(0);
      fixed.row(0) = t_power[0] * waypoints[k].position.transpose();
      fixed.row(R) = t_power[0] * waypoints[k + 1].position.transpose();
      for (int j = 1; j < R; ++j) {
        const WaypointData* side[2] = {&left, &right};
        for (int s = 0; s < 2; ++s) {
          const int row = s * R + j;
          const Vector* value = side[s]->value[j - 1];
          if (value == nullptr) {
            free_factor[row] = t_power[j] * side[s]->w[j - 1];
            fixed.row(row).setZero();
          } else {
            free_factor[row] = Scalar(0);
            fixed.row(row) = t_power[j] * value->transpose();
          }
        }
      }
      const auto& h = tables.cost;
      for (int a = 0; a < kBlock; ++a) {
        const Scalar fa = free_factor[1 + a], fb = free_factor[R + 1 + a];
        for (int b = 0; b < kBlock; ++b) {
          diagonal(a, b) += fa * h(1 + a, 1 + b) * free_factor[1 + b];
          next_diagonal(a, b) = fb * h(R + 1 + a, R + 1 + b) * free_factor[R + 1 + b];
          upper(a, b) = fa * h(1 + a, R + 1 + b) * free_factor[R + 1 + b];
        }
        rhs.row(a) -= fa * (h.row(1 + a) * fixed);
        next_rhs.row(a) = -fb * (h.row(R + 1 + a) * fixed);
      }
    }
    // Fixed unknowns of waypoint k: identity rows with the scaled value on the right (eq (T8)).
    for (int j = 1; j < R; ++j) {
      const Vector* value = left.value[j - 1];
      if (value == nullptr) continue;
      diagonal(j - 1, j - 1) = Scalar(1);
      rhs.row(j - 1) = value->transpose() / left.w[j - 1];
    }
    // Block Thomas = block Cholesky of the SPD block-tridiagonal system (eq (T9)).
    SmallCholesky<Scalar, kBlock> llt;
    if (!llt.factor(diagonal)) {
      return ValidationError::make("time", double(waypoints[k].time),
                                   "segment durations for which the reduced Hessian stays "
                                   "numerically positive definite")
          .within("waypoints", static_cast<int>(k));
    }
    llt.solve(rhs);
    Node& node = nodes[k];
    node.rhs = rhs;
    if (k < last) {
      const Block coupling = upper;  // B_k
      llt.solve(upper);              // C'_k = D_k^-1 B_k
      node.coupling = upper;
      next_diagonal.noalias() -= coupling.transpose() * upper;
      next_rhs.noalias() -= coupling.transpose() * rhs;
      left = right;
    }
    diagonal = next_diagonal;
    rhs = next_rhs;
  }
  for (std::size_t k = last; k-- > 0;)
    nodes[k].rhs.noalias() -= nodes[k].coupling * nodes[k + 1].rhs;

  // Unscale (eq (T6)) into the end derivatives, overwriting C'_k (no longer needed): column j of
  // `derivative` is p^(j)(t_k). Each segment's normalised end data T^j p^(j) must stay below
  // kMaxEndData so that the Hermite blocks (row sums of the tables <= tables.max_row_sum) are
  // finite: then nothing after this loop can fail and `out` may be written in place.
  const Scalar max_end_data = std::numeric_limits<Scalar>::max() / (Scalar(4) * tables.max_row_sum);
  for (std::size_t k = 0; k < waypoint_count; ++k) {
    const WaypointData data = waypoint_data(k);
    Rhs& d = nodes[k].rhs;  // row j - 1 := p^(j)(t_k)'
    for (int j = 1; j < R; ++j) {
      const Vector* value = data.value[j - 1];
      if (value != nullptr) {
        d.row(j - 1) = value->transpose();
      } else {
        d.row(j - 1) *= data.w[j - 1];
      }
    }
    const Scalar before = k > 0 ? waypoints[k].time - waypoints[k - 1].time : Scalar(0);
    const Scalar after = k < last ? waypoints[k + 1].time - waypoints[k].time : Scalar(0);
    const Scalar longest = std::max(before, after);
    Scalar power = longest;
    bool bounded = waypoints[k].position.cwiseAbs().maxCoeff() <= max_end_data;
    for (int j = 1; j < R; ++j) {
      bounded = bounded && d.row(j - 1).cwiseAbs().maxCoeff() * power <= max_end_data;
      power *= longest;
    }
    if (!bounded) {  // also NaN
      return ValidationError::make("time", double(waypoints[k].time),
                                   "a problem whose solution is finite (check the scale of the "
                                   "durations and positions)")
          .within("waypoints", static_cast<int>(k));
    }
  }

  // Output (eq (T4)), in place: nothing can fail from here on.
  using Storage = PolynomialStorage<Scalar, D>;
  Storage::resize(out, last);
  std::vector<Scalar>& times = Storage::times(out);
  std::vector<Scalar>& inverse_durations = Storage::inverse_durations(out);
  auto& start_blocks = Storage::start(out);
  auto& end_blocks = Storage::end(out);
  for (std::size_t k = 0; k < waypoint_count; ++k)
    times[k] = waypoints[k].time;
  Eigen::Matrix<Scalar, kLocal, D> end_data;
  for (std::size_t i = 0; i < last; ++i) {
    const Scalar duration = times[i + 1] - times[i];
    inverse_durations[i] = Scalar(1) / duration;
    end_data.row(0) = waypoints[i].position.transpose();
    end_data.row(R) = waypoints[i + 1].position.transpose();
    Scalar power = duration;
    for (int j = 1; j < R; ++j) {  // normalised end data T^j p^(j)
      end_data.row(j) = power * nodes[i].rhs.row(j - 1);
      end_data.row(R + j) = power * nodes[i + 1].rhs.row(j - 1);
      power *= duration;
    }
    hermite_blocks<Scalar, D, R>(tables, end_data, start_blocks[i], end_blocks[i]);
  }
  Storage::finish(out);
  return {};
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
  void validate() const {
    throw_if_invalid(check());
  }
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
