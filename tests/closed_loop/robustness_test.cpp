// Robustness of the default controller, sampled at 1 ms on the full model, Section 4 scenario:
// large initial position and attitude errors; and eq (40)'s singularity guard in action.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "support/closed_loop.hpp"

namespace quadctl_test {
namespace {

using Controller = quadctl::AdaptiveBacksteppingController<double>;
using Config = quadctl::AdaptiveBacksteppingConfig<double>;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

quadctl::CoefficientEstimates<double> initial_estimates() {
  quadctl::RigidBodyParams<double> p;
  p.mass = 0.8;
  p.inertia *= 0.5;
  return quadctl::CoefficientEstimates<double>::from_params(p);
}

Metrics run(const Config& cfg, const RigidBodyState<double>& start, double duration = 35.0) {
  Scenario sc;
  static const PaperWaypointReference reference;
  sc.reference = [](double t) { return reference(t); };
  sc.initial = start;
  sc.duration = duration;
  Controller c(cfg);
  c.reset(initial_estimates(), measure(pack(start), true), sc.reference(0.0));
  return run_sampled(sc, hooks_for(c));
}

void print(const char* name, const Metrics& m) {
  std::cout << "[robustness] " << name << ": max |e| over [5,35] = " << m.max_tail * 1e3
            << " mm, final = " << m.final_error * 1e3
            << " mm, max after pick-up = " << m.max_post * 1e3 << " mm, mass range ["
            << m.est_min[0] << ", " << m.est_max[0]
            << "] kg, estimates inside bounds = " << m.estimates_inside << ", saturated "
            << m.saturated_fraction * 100 << " % of steps\n";
}

TEST(Robustness, DefaultRecoversFromHorizontalOffset) {
  RigidBodyState<double> start;
  start.position = Vector3d(0.28 / std::sqrt(2.0), 0.28 / std::sqrt(2.0), 0.0);
  const Metrics m = run(Config{}, start);
  print("default, 0.28 m offset", m);
  EXPECT_TRUE(m.finite);
  EXPECT_TRUE(m.estimates_inside);
  EXPECT_LE(m.max_tail, 0.03);
  EXPECT_LE(m.final_error, 5e-3);
}

TEST(Robustness, DefaultRecoversFromAttitudeError) {
  RigidBodyState<double> start;
  start.euler = Vector3d(5 * kDeg, -5 * kDeg, 10 * kDeg);
  const Metrics m = run(Config{}, start);
  print("default, (5,-5,10) deg", m);
  EXPECT_TRUE(m.finite);
  EXPECT_TRUE(m.estimates_inside);
  EXPECT_LE(m.max_tail, 0.03);
  EXPECT_LE(m.final_error, 5e-3);
}

TEST(Robustness, PaperSimulationPresetWithAllAdaptationStaysBounded) {
  RigidBodyState<double> start;
  start.position = Vector3d(0.28 / std::sqrt(2.0), 0.28 / std::sqrt(2.0), 0.0);
  start.euler = Vector3d(5 * kDeg, -5 * kDeg, 10 * kDeg);
  const Metrics m = run(Config::paper_simulation(), start);
  print("paper_simulation, both errors", m);
  EXPECT_TRUE(m.finite);
  EXPECT_TRUE(m.estimates_inside);
  std::cout << "[robustness] paper_simulation inertia estimate ranges: Ix [" << m.est_min[1] << ", "
            << m.est_max[1] << "], Iy [" << m.est_min[2] << ", " << m.est_max[2] << "], Iz ["
            << m.est_min[3] << ", " << m.est_max[3] << "]\n";
}

TEST(Robustness, PaperEq40GuardsItsSingularityAndStaysFinite) {
  Config cfg;
  cfg.thrust_law = quadctl::ThrustLaw::kPaperEq40;
  cfg.attitude_reference = quadctl::AttitudeReference::kFeedForward;
  RigidBodyState<double> start;
  start.position = Vector3d(0.28 / std::sqrt(2.0), 0.28 / std::sqrt(2.0), 0.0);
  const Metrics m = run(cfg, start, 15.0);
  std::cout << "[robustness] eq40 + feed-forward, 0.28 m offset: guard active in " << m.guard_steps
            << " of 15001 steps, max |e| over [5,15] = " << m.max_tail
            << " m, finite = " << m.finite << ", thrust clamped: "
            << ((m.flags & static_cast<std::uint32_t>(quadctl::StatusFlag::kThrustClamped)) != 0)
            << "\n";
  EXPECT_TRUE(m.finite);
  EXPECT_GT(m.guard_steps, 0);
  EXPECT_TRUE((m.flags & static_cast<std::uint32_t>(quadctl::StatusFlag::kThrustLawGuard)) != 0);
}

}  // namespace
}  // namespace quadctl_test
