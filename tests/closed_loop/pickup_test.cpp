// Section 4 pick-up scenario: 0.2 kg picked up at t = 10 s, unknown to the controller; initial
// mass estimate 0.8 kg, inertia estimates 0.5 x true; full rigid-body model; rotors saturate at
// [0, 2.5 x hover] per motor.
#include <gtest/gtest.h>

#include <iostream>

#include "support/closed_loop.hpp"

namespace quadctl_test {
namespace {

using Controller = quadctl::AdaptiveBacksteppingController<double>;
using Config = quadctl::AdaptiveBacksteppingConfig<double>;

quadctl::CoefficientEstimates<double> scenario_initial_estimates() {
  quadctl::RigidBodyParams<double> p;
  p.mass = 0.8;
  p.inertia *= 0.5;
  return quadctl::CoefficientEstimates<double>::from_params(p);
}

Scenario paper_scenario() {
  Scenario sc;
  static const PaperWaypointReference reference;
  sc.reference = [](double t) { return reference(t); };
  return sc;
}

void print(const char* name, const Metrics& m) {
  std::cout << "[pickup] " << name << ": rms[2,10)=" << m.rms_pre * 1e3
            << " mm, max[10,35]=" << m.max_post * 1e3 << " mm, mass settle=" << m.mass_settle
            << " s, final mass=" << m.est_end[0]
            << " kg, max motor thrust=" << m.max_thrust_per_motor
            << " N, saturated=" << m.saturated_fraction * 100
            << " %, est min/max I_x=" << m.est_min[1] << "/" << m.est_max[1]
            << ", finite=" << m.finite << ", inside=" << m.estimates_inside << "\n";
}

Metrics run_preset(const Config& cfg, bool continuous) {
  Scenario sc = paper_scenario();
  Controller c(cfg);
  const State<double> meas0 = measure(pack(sc.initial), true);
  c.reset(scenario_initial_estimates(), meas0, sc.reference(0.0));
  if (continuous) return run_continuous(sc, c, c.state());
  return run_sampled(sc, hooks_for(c));
}

TEST(PickupScenario, PaperSimulationPresetSampled) {
  const Metrics m = run_preset(Config::paper_simulation(), false);
  print("paper_simulation sampled 1ms", m);
  RecordProperty("rms_pre_mm", std::to_string(m.rms_pre * 1e3));
  EXPECT_TRUE(m.finite);
  EXPECT_LE(m.rms_pre, 1e-3);
  EXPECT_LE(m.max_post, 0.02);
  EXPECT_LE(m.mass_settle, 2.0);
}

TEST(PickupScenario, RobustPresetSampled) {
  const Metrics m = run_preset(Config::robust(), false);
  print("robust sampled 1ms", m);
  EXPECT_TRUE(m.finite);
  EXPECT_LE(m.rms_pre, 1e-3);
  EXPECT_LE(m.max_post, 0.03);
  EXPECT_LE(m.mass_settle, 1.0);
}

TEST(PickupScenario, HighMarginPresetSampled) {
  const Metrics m = run_preset(Config::high_margin(), false);
  print("high_margin sampled 1ms", m);
  EXPECT_TRUE(m.finite);
  EXPECT_LE(m.rms_pre, 1e-3);
  EXPECT_LE(m.max_post, 0.03);
  EXPECT_LE(m.mass_settle, 1.0);
}

TEST(PickupScenario, PaperSimulationPresetContinuous) {
  const Metrics m = run_preset(Config::paper_simulation(), true);
  print("paper_simulation continuous", m);
  EXPECT_TRUE(m.finite);
  EXPECT_LE(m.rms_pre, 1e-3);
  EXPECT_LE(m.max_post, 0.02);
  EXPECT_LE(m.mass_settle, 2.0);
}

TEST(PickupScenario, RobustPresetContinuous) {
  const Metrics m = run_preset(Config::robust(), true);
  print("robust continuous", m);
  EXPECT_TRUE(m.finite);
  EXPECT_LE(m.rms_pre, 1e-3);
  EXPECT_LE(m.max_post, 0.03);
  EXPECT_LE(m.mass_settle, 1.0);
}

TEST(PickupScenario, BaselineDropsAndDoesNotRecover) {
  Scenario sc = paper_scenario();
  quadctl::BaselineController<double> b;
  const Metrics m = run_sampled(sc, hooks_for_baseline(b));
  std::cout << "[pickup] baseline: rms[2,10)=" << m.rms_pre * 1e3
            << " mm, max[10,35]=" << m.max_post * 1e3
            << " mm, mean z error [30,35]=" << m.z_error_end << " m\n";
  EXPECT_TRUE(m.finite);
  EXPECT_NEAR(-m.z_error_end, 0.178, 0.01);
}

}  // namespace
}  // namespace quadctl_test
