// References for controller tests that do not depend on the trajectory generator:
//  - PaperWaypointReference: the Section 4 waypoints (paper-notes) joined by degree-9 pieces
//    that match position and velocity at every waypoint with acceleration, jerk and snap zero
//    there (C4, so four times differentiable as Section 3.4 asks; not the minimum-snap optimum).
//    Yaw: quintic pieces with zero first and second derivative at each yaw waypoint.
//  - circle(): x = r cos(w t), y = r sin(w t), z = h, closed form.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "quadctl/trajectory/flat_output.hpp"

namespace quadctl_test {

/// Piecewise polynomial in normalised time s = (t - t0)/T on each piece.
class PiecewiseHermite {
 public:
  /// Degree-(2*order-1) pieces matching derivatives 0..order-1 at the knots (given: value and
  /// first derivative; higher ones zero).
  PiecewiseHermite(std::vector<double> times, std::vector<double> values, std::vector<double> rates,
                   int order)
      : times_(std::move(times)), order_(order) {
    const int n = 2 * order;
    for (std::size_t i = 0; i + 1 < times_.size(); ++i) {
      const double duration = times_[i + 1] - times_[i];
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
      for (int end = 0; end < 2; ++end) {
        const double s = end;
        for (int d = 0; d < order; ++d) {
          const int row = end * order + d;
          for (int p = d; p < n; ++p)
            a(row, p) = falling(p, d) * std::pow(s, p - d);
        }
        const std::size_t k = i + static_cast<std::size_t>(end);
        b(end * order) = values[k];
        if (order > 1) b(end * order + 1) = rates[k] * duration;  // d/ds = T d/dt
      }
      coefficients_.push_back(a.fullPivLu().solve(b));
    }
  }

  /// Derivative `d` (0..4) at time t (clamped to the knot range).
  double eval(double t, int d) const {
    std::size_t i = 0;
    while (i + 2 < times_.size() && t >= times_[i + 1])
      ++i;
    const double duration = times_[i + 1] - times_[i];
    double s = (t - times_[i]) / duration;
    if (s < 0) s = 0;
    if (s > 1) s = 1;
    const Eigen::VectorXd& c = coefficients_[i];
    double sum = 0;
    for (int p = d; p < c.size(); ++p)
      sum += c[p] * falling(p, d) * std::pow(s, p - d);
    return sum / std::pow(duration, d);
  }

 private:
  static double falling(int p, int d) {
    double f = 1;
    for (int j = 0; j < d; ++j)
      f *= p - j;
    return f;
  }
  std::vector<double> times_;
  int order_;
  std::vector<Eigen::VectorXd> coefficients_;
};

/// Section 4 scenario reference (paper-notes: "The paper's numbers").
class PaperWaypointReference {
 public:
  PaperWaypointReference()
      : x_({0, 5, 10, 15, 25, 35}, {0, 0, 0, 0, -2, -2}, {0, 0, 0, -0.1, -0.1, 0}, 5),
        y_({0, 5, 10, 15, 25, 35}, {0, 0, 1, 2, 2, 0}, {0, 0, 0.1, 0.1, -0.1, 0}, 5),
        z_({0, 5, 10, 15, 25, 35}, {0, 1, 1, 1, 1, 1}, {0, 0, 0, 0, 0, 0}, 5),
        yaw_({0, 5, 10, 15, 20, 25, 30, 35}, {0, 0, kPi / 9, 0, kPi / 9, 0, kPi / 9, 0},
             {0, 0, 0, 0, 0, 0, 0, 0}, 3) {}

  quadctl::FlatOutput<double> operator()(double t) const {
    quadctl::FlatOutput<double> r;
    const PiecewiseHermite* axes[3] = {&x_, &y_, &z_};
    for (int i = 0; i < 3; ++i) {
      r.position[i] = axes[i]->eval(t, 0);
      r.velocity[i] = axes[i]->eval(t, 1);
      r.acceleration[i] = axes[i]->eval(t, 2);
      r.jerk[i] = axes[i]->eval(t, 3);
      r.snap[i] = axes[i]->eval(t, 4);
    }
    r.yaw = yaw_.eval(t, 0);
    r.yaw_rate = yaw_.eval(t, 1);
    r.yaw_acceleration = yaw_.eval(t, 2);
    return r;
  }

 private:
  static constexpr double kPi = 3.14159265358979323846;
  PiecewiseHermite x_, y_, z_, yaw_;
};

/// Horizontal circle of radius r at angular rate w and height h, yaw = yaw_rate * t.
inline quadctl::FlatOutput<double> circle(double t, double r = 1.0, double w = 0.5, double h = 1.0,
                                          double yaw_rate = 0.1) {
  quadctl::FlatOutput<double> o;
  const double c = std::cos(w * t), s = std::sin(w * t);
  o.position = {r * c, r * s, h};
  o.velocity = {-r * w * s, r * w * c, 0};
  o.acceleration = {-r * w * w * c, -r * w * w * s, 0};
  o.jerk = {r * w * w * w * s, -r * w * w * w * c, 0};
  o.snap = {r * w * w * w * w * c, r * w * w * w * w * s, 0};
  o.yaw = yaw_rate * t;
  o.yaw_rate = yaw_rate;
  o.yaw_acceleration = 0;
  return o;
}

}  // namespace quadctl_test
