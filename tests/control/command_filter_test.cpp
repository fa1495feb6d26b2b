#include "quadctl/control/command_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "support/rk4.hpp"

namespace quadctl {
namespace {

using Filter = CommandFilter<double>;

// Analytic unit-step response from rest via the characteristic roots (complex arithmetic, so the
// same formula covers every damping): x1 = 1 - (r2 e^{r1 t} - r1 e^{r2 t}) / (r2 - r1).
Eigen::Vector2d analytic_step(double wn, double zeta, double t) {
  using C = std::complex<double>;
  const C disc = std::sqrt(C(zeta * zeta - 1.0, 0.0));
  const C r1 = wn * (-zeta + disc), r2 = wn * (-zeta - disc);
  if (std::abs(r1 - r2) < 1e-9) {  // critical: x1 = 1 - (1 + wn t) e^{-wn t}
    return {1.0 - (1.0 + wn * t) * std::exp(-wn * t), wn * wn * t * std::exp(-wn * t)};
  }
  const C x1 = 1.0 - (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r2 - r1);
  const C x2 = -(r2 * r1 * std::exp(r1 * t) - r1 * r2 * std::exp(r2 * t)) / (r2 - r1);
  return {x1.real(), x2.real()};
}

class CommandFilterDamping : public ::testing::TestWithParam<double> {};

TEST_P(CommandFilterDamping, ExactDiscretisationMatchesAnalyticStepResponse) {
  const double zeta = GetParam();
  Filter f(CommandFilterSettings<double>{40.0, zeta});
  Eigen::Vector2d x(0.0, 0.0);
  const double dt = 2e-3;
  double worst = 0;
  for (int k = 1; k <= 250; ++k) {
    x = f.step(x, 1.0, dt);
    const Eigen::Vector2d a = analytic_step(40.0, zeta, k * dt);
    worst = std::max(worst, std::abs(x[0] - a[0]) + std::abs(x[1] - a[1]) / 40.0);
  }
  std::cout << "[command_filter] zeta=" << zeta << " max deviation from analytic: " << worst
            << "\n";
  EXPECT_LT(worst, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(UnderCriticalOver, CommandFilterDamping,
                         ::testing::Values(0.3, 0.9, 1.0, 1.00002, 1.6));

TEST(CommandFilter, TransitionIsASemigroupAndContinuousDerivativeIsConsistent) {
  Filter f;
  const auto a = f.transition(1e-3), b = f.transition(2.5e-3), ab = f.transition(3.5e-3);
  EXPECT_LT((a * b - ab).norm(), 1e-14);
  // A varying (held per step) input: the exact step equals a fine RK4 solution of the ODE.
  Eigen::Vector2d x(0.1, -0.3), y = x;
  const double dt = 5e-3;
  for (int k = 0; k < 100; ++k) {
    const double u = std::sin(0.3 * k);
    x = f.step(x, u, dt);
    auto rhs = [&](double, const Eigen::Vector2d& s) { return f.derivative(s, u); };
    y = quadctl_test::rk4_integrate(rhs, 0.0, y, dt / 50, 50);
  }
  EXPECT_LT((x - y).norm(), 1e-9);
}

TEST(CommandFilter, OutputAccelerationIsTheStateDerivative) {
  Filter f(CommandFilterSettings<double>{25.0, 0.7});
  const Eigen::Vector2d x(0.2, 1.5);
  const auto out = f.output(x, -0.4);
  EXPECT_DOUBLE_EQ(out.value, 0.2);
  EXPECT_DOUBLE_EQ(out.rate, 1.5);
  EXPECT_NEAR(out.acceleration, 625.0 * (-0.4 - 0.2) - 2 * 0.7 * 25.0 * 1.5, 1e-12);
  EXPECT_DOUBLE_EQ(f.derivative(x, -0.4)[1], out.acceleration);
}

TEST(CommandFilter, FloatMatchesDouble) {
  CommandFilter<float> ff;
  Filter fd;
  Eigen::Vector2f xf(0, 0);
  Eigen::Vector2d xd(0, 0);
  for (int k = 0; k < 500; ++k) {
    xf = ff.step(xf, 0.3F, 1e-3F);
    xd = fd.step(xd, 0.3, 1e-3);
  }
  EXPECT_NEAR(xf[0], xd[0], 1e-5);
  EXPECT_NEAR(xf[1], xd[1], 1e-4);
}

}  // namespace
}  // namespace quadctl
