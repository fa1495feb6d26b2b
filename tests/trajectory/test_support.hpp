// Shared helpers for the trajectory tests: Gauss-Legendre quadrature, one-sided end derivatives
// straight from the coefficient blocks, the paper's Section 4 waypoints, random problems.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "quadctl/trajectory/min_snap.hpp"
#include "quadctl/trajectory/polynomial.hpp"

namespace quadctl {
namespace test {

constexpr double kPi = 3.14159265358979323846;

/// Nodes and weights of the n-point Gauss-Legendre rule on [0, 1] (Newton on P_n).
inline void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(n, 0.0);
  weights.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double derivative = 0.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0;
      double p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      derivative = n * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / derivative;
      x -= step;
      if (std::fabs(step) < 1e-16) break;
    }
    nodes[i] = 0.5 * (1.0 - x);
    weights[i] = 1.0 / ((1.0 - x * x) * derivative * derivative);  // = w / 2 on [0, 1]
  }
}

/// k-th time derivative of segment i at its left (side 0) or right (side 1) end, from the
/// coefficients alone: no search, so both one-sided limits at a breakpoint are exact.
template <typename Scalar, int D>
Eigen::Matrix<Scalar, D, 1> end_derivative(const PiecewisePolynomial<Scalar, D>& p,
                                           std::size_t i, int side, int k) {
  const auto& c = p.coefficients(i);
  const Scalar duration = p.times()[i + 1] - p.times()[i];
  Eigen::Matrix<Scalar, D, 1> value = Eigen::Matrix<Scalar, D, 1>::Zero();
  if (side == 0) {
    value = c.col(k) * Scalar(detail::falling_factorial(k, k));
  } else {
    for (int m = k; m < kPolynomialCoefficients; ++m) {
      value += c.col(m) * Scalar(detail::falling_factorial(m, k));
    }
  }
  return value / std::pow(duration, Scalar(k));
}

/// Paper Section 4 (design notes): position and velocity fixed at every waypoint.
inline std::vector<WaypointConstraint<double, 3>> paper_waypoints() {
  const double t[] = {0, 5, 10, 15, 25, 35};
  const double x[] = {0, 0, 0, 0, -2, -2};
  const double y[] = {0, 0, 1, 2, 2, 0};
  const double z[] = {0, 1, 1, 1, 1, 1};
  const double vx[] = {0, 0, 0, -0.1, -0.1, 0};
  const double vy[] = {0, 0, 0.1, 0.1, -0.1, 0};
  std::vector<WaypointConstraint<double, 3>> w(6);
  for (int i = 0; i < 6; ++i) {
    w[i].time = t[i];
    w[i].position = Eigen::Vector3d(x[i], y[i], z[i]);
    w[i].velocity = Eigen::Vector3d(vx[i], vy[i], 0.0);
  }
  return w;
}

/// Random waypoints in a 10 m box with durations in [min_duration, max_duration]; each
/// derivative j < order is given at a waypoint with probability `given_probability`.
template <int D>
std::vector<WaypointConstraint<double, D>> random_problem(std::mt19937& rng, int segments,
                                                          int order, double min_duration,
                                                          double max_duration,
                                                          double given_probability) {
  std::uniform_real_distribution<double> box(0.0, 10.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  std::uniform_real_distribution<double> duration(min_duration, max_duration);
  std::vector<WaypointConstraint<double, D>> w(segments + 1);
  double t = unit(rng);
  for (auto& waypoint : w) {
    waypoint.time = t;
    t += duration(rng);
    for (int c = 0; c < D; ++c) waypoint.position[c] = box(rng);
    using V = Eigen::Matrix<double, D, 1>;
    auto random_vector = [&] {
      V v;
      for (int c = 0; c < D; ++c) v[c] = unit(rng);
      return v;
    };
    if (order > 1 && coin(rng) < given_probability) waypoint.velocity = random_vector();
    if (order > 2 && coin(rng) < given_probability) waypoint.acceleration = random_vector();
    if (order > 3 && coin(rng) < given_probability) waypoint.jerk = random_vector();
  }
  return w;
}

/// The fixed value of derivative j at waypoint k of a problem (given, zero at the ends), or
/// nullptr when it is free.
template <typename Scalar, int D>
const Eigen::Matrix<Scalar, D, 1>* fixed_value(const std::vector<WaypointConstraint<Scalar, D>>& w,
                                               std::size_t k, int j,
                                               const Eigen::Matrix<Scalar, D, 1>& zero) {
  if (const auto* given = w[k].derivative(j)) return given;
  return (k == 0 || k + 1 == w.size()) ? &zero : nullptr;
}

}  // namespace test
}  // namespace quadctl
