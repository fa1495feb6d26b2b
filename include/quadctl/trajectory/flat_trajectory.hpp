// Position (minimum snap) and yaw (minimum jerk by default, own waypoint times) sampled together
// as the flat output the controllers consume (Section 3.4: eta_d four times differentiable,
// psi_d twice).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <utility>
#include <vector>

#include "quadctl/core/error.hpp"
#include "quadctl/trajectory/flat_output.hpp"
#include "quadctl/trajectory/min_snap.hpp"
#include "quadctl/trajectory/polynomial.hpp"

namespace quadctl {

/// One yaw waypoint. The angle is unwrapped against the previous waypoint (see FlatTrajectory).
template <typename Scalar>
struct YawWaypoint {
  Scalar time = Scalar(0);                ///< [s], strictly increasing
  Scalar yaw = Scalar(0);                 ///< psi_d [rad]
  std::optional<Scalar> rate{};           ///< psi_d' [rad/s], fixed when given
  std::optional<Scalar> acceleration{};   ///< psi_d'' [rad/s^2], fixed when given (order >= 3)
};

/// How a FlatTrajectory is solved.
template <typename Scalar>
struct FlatTrajectoryOptions {
  int position_order = 4;  ///< minimised derivative of the position: 4 = snap (Section 4)
  int yaw_order = 3;       ///< minimised derivative of yaw: 3 = jerk (quintic pieces), or 2
  /// Section 4 of the paper: yaw rate and yaw acceleration zero at every yaw waypoint (unless a
  /// waypoint gives them). Needs yaw_order = 3: with order 2 the acceleration cannot be fixed.
  bool yaw_rest_at_waypoints = false;

  ValidationError check() const noexcept {
    if (position_order < kMinDerivativeOrder || position_order > kMaxDerivativeOrder) {
      return ValidationError::make("position_order", double(position_order), "2, 3 or 4");
    }
    if (yaw_order < kMinDerivativeOrder || yaw_order > kMaxDerivativeOrder) {
      return ValidationError::make("yaw_order", double(yaw_order), "2, 3 or 4");
    }
    if (yaw_rest_at_waypoints && yaw_order < 3) {
      return ValidationError::make("yaw_order", double(yaw_order),
                                   ">= 3 when yaw_rest_at_waypoints is set (the yaw acceleration "
                                   "is fixed)");
    }
    return {};
  }
};

/// Nearest equivalent angle: angle + 2 pi n closest to `reference` (ties go up).
template <typename Scalar>
Scalar unwrap_angle(Scalar angle, Scalar reference) noexcept {
  const Scalar two_pi = Scalar(2 * 3.14159265358979323846);
  const Scalar turns = std::floor((reference - angle) / two_pi + Scalar(0.5));
  return angle + turns * two_pi;
}

/// A position trajectory (3-D) and a yaw trajectory (1-D) with their own waypoint times, sampled
/// together as FlatOutput. Yaw waypoint i is replaced by the angle yaw_i + 2 pi n nearest to the
/// unwrapped yaw of waypoint i-1 (the first is kept as given), so yaw always turns the short way
/// between consecutive waypoints (at most pi) and the sampled yaw is continuous: it is not
/// wrapped to (-pi, pi]. To turn further, insert intermediate waypoints.
///
/// Outside a component's time span the component holds its end value with zero derivatives
/// (PiecewisePolynomial). sample() is const, noexcept, allocation-free and cache-free (two binary
/// searches), hence safe to call from several threads.
template <typename Scalar>
class FlatTrajectory {
 public:
  using Position = PiecewisePolynomial<Scalar, 3>;
  using Yaw = PiecewisePolynomial<Scalar, 1>;

  /// Empty trajectory: samples to the zero FlatOutput.
  FlatTrajectory() = default;
  /// From already built position and yaw polynomials (no coverage requirement).
  FlatTrajectory(Position position, Yaw yaw)
      : position_(std::move(position)), yaw_(std::move(yaw)) {}

  /// Non-throwing build: validates (the yaw waypoints are reported as `yaw_waypoints[i].field`),
  /// requires the yaw times to cover the position time span, unwraps yaw, solves both problems.
  static ValidationError build(const std::vector<WaypointConstraint<Scalar, 3>>& position,
                               const std::vector<YawWaypoint<Scalar>>& yaw,
                               const FlatTrajectoryOptions<Scalar>& options,
                               FlatTrajectory& out) {
    if (auto e = options.check()) return e.within("options");
    Position position_polynomial;
    if (auto e = solve_minimum_derivative(position, options.position_order,
                                          position_polynomial)) {
      return e;
    }
    std::vector<WaypointConstraint<Scalar, 1>> yaw_constraints(yaw.size());
    Scalar previous = Scalar(0);
    for (std::size_t i = 0; i < yaw.size(); ++i) {
      auto& c = yaw_constraints[i];
      c.time = yaw[i].time;
      const Scalar angle = yaw[i].yaw;
      c.position[0] = (i == 0 || !std::isfinite(angle)) ? angle : unwrap_angle(angle, previous);
      previous = c.position[0];
      if (yaw[i].rate) {
        c.velocity = Eigen::Matrix<Scalar, 1, 1>(*yaw[i].rate);
      } else if (options.yaw_rest_at_waypoints) {
        c.velocity = Eigen::Matrix<Scalar, 1, 1>::Zero();
      }
      if (yaw[i].acceleration) {
        c.acceleration = Eigen::Matrix<Scalar, 1, 1>(*yaw[i].acceleration);
      } else if (options.yaw_rest_at_waypoints) {
        c.acceleration = Eigen::Matrix<Scalar, 1, 1>::Zero();
      }
    }
    Yaw yaw_polynomial;
    if (auto e = check_waypoints(yaw_constraints, options.yaw_order)) {
      return rename_yaw_error(e);
    }
    const Scalar start = position.front().time;
    const Scalar end = position.back().time;
    if (!(yaw.front().time <= start)) {
      return ValidationError::make("time", double(yaw.front().time),
                                   "a time <= the first position waypoint's time (yaw must "
                                   "cover the position time span)")
          .within("yaw_waypoints", 0);
    }
    if (!(yaw.back().time >= end)) {
      return ValidationError::make("time", double(yaw.back().time),
                                   "a time >= the last position waypoint's time (yaw must cover "
                                   "the position time span)")
          .within("yaw_waypoints", static_cast<int>(yaw.size() - 1));
    }
    if (auto e = solve_minimum_derivative(yaw_constraints, options.yaw_order, yaw_polynomial)) {
      return rename_yaw_error(e);
    }
    out = FlatTrajectory(std::move(position_polynomial), std::move(yaw_polynomial));
    return {};
  }

#if QUADCTL_HAS_EXCEPTIONS
  /// Throwing form of build().
  static FlatTrajectory from_waypoints(const std::vector<WaypointConstraint<Scalar, 3>>& position,
                                       const std::vector<YawWaypoint<Scalar>>& yaw,
                                       const FlatTrajectoryOptions<Scalar>& options = {}) {
    FlatTrajectory result;
    throw_if_invalid(build(position, yaw, options, result));
    return result;
  }
#endif

  /// Position with derivatives 1..4 and yaw with derivatives 1..2 at time t.
  FlatOutput<Scalar> sample(Scalar t) const noexcept {
    FlatOutput<Scalar> out;
    const auto p = position_.sample(t);
    out.position = p.col(0);
    out.velocity = p.col(1);
    out.acceleration = p.col(2);
    out.jerk = p.col(3);
    out.snap = p.col(4);
    const auto y = yaw_.sample(t);
    out.yaw = y(0, 0);
    out.yaw_rate = y(0, 1);
    out.yaw_acceleration = y(0, 2);
    return out;
  }

  const Position& position() const noexcept { return position_; }
  const Yaw& yaw() const noexcept { return yaw_; }
  /// Time span of the position trajectory.
  Scalar start_time() const noexcept { return position_.start_time(); }
  Scalar end_time() const noexcept { return position_.end_time(); }

 private:
  static ValidationError rename_yaw_error(const ValidationError& e) noexcept {
    // check_waypoints names "waypoints[i].position[0]" etc.; say "yaw_waypoints[i].yaw".
    int index = -1;
    char name[ValidationError::kFieldCapacity] = {};
    if (std::sscanf(e.field, "waypoints[%d].%40[a-z]", &index, name) == 2) {
      const char* renamed = name;
      if (std::strcmp(name, "position") == 0) renamed = "yaw";
      if (std::strcmp(name, "velocity") == 0) renamed = "rate";
      return ValidationError::make(renamed, e.value, e.expected).within("yaw_waypoints", index);
    }
    if (std::strncmp(e.field, "waypoints.", 10) == 0) {
      return ValidationError::make(e.field + 10, e.value, e.expected).within("yaw_waypoints");
    }
    ValidationError copy = e;
    return copy.within("yaw");
  }

  Position position_;
  Yaw yaw_;
};

using FlatTrajectoryd = FlatTrajectory<double>;
using FlatTrajectoryf = FlatTrajectory<float>;

}  // namespace quadctl
