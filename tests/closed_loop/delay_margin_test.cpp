// Delay margin: the measured position and velocity are delayed by d (attitude measurements are
// not), Section 4 pick-up scenario, full model, sampled at 1 ms. "Survives d" = finite, the
// position error stays below 0.1 m over [2, 35] s, and the mass estimate never touches its
// projection bounds: beyond the margin the vertical mode does not diverge but settles into a
// limit cycle held by the projection (the estimate bangs between 0.5 and 2 kg with ~7 cm of
// error), which is not stable tracking. The largest surviving d is found by bisection on a 1 ms
// grid (survival is monotone in d over the range searched; docs/theory.md compares it with the
// linear hover analysis).
#include <gtest/gtest.h>

#include <iostream>

#include "support/closed_loop.hpp"

namespace quadctl_test {
namespace {

using Controller = quadctl::AdaptiveBacksteppingController<double>;
using Config = quadctl::AdaptiveBacksteppingConfig<double>;

constexpr double kTrackLimit = 0.1;  // [m]

Metrics run_with_delay(const Config& cfg, int delay_ms) {
  Scenario sc;
  static const PaperWaypointReference reference;
  sc.reference = [](double t) { return reference(t); };
  sc.delay = delay_ms * 1e-3;
  quadctl::RigidBodyParams<double> p;
  p.mass = 0.8;
  p.inertia *= 0.5;
  Controller c(cfg);
  c.reset(quadctl::CoefficientEstimates<double>::from_params(p), measure(pack(sc.initial), true),
          sc.reference(0.0));
  return run_sampled(sc, hooks_for(c));
}

bool survives(const Config& cfg, int delay_ms) {
  const Metrics m = run_with_delay(cfg, delay_ms);
  const double lo = cfg.mass_lower_factor * cfg.nominal.mass;
  const double hi = cfg.mass_upper_factor * cfg.nominal.mass;
  return m.finite && m.max_all <= kTrackLimit && m.est_min[0] > lo && m.est_max[0] < hi;
}

// Largest d in [0, hi] (ms) that survives, assuming survival is monotone; -1 if none.
int largest_surviving_delay(const Config& cfg, int hi) {
  if (!survives(cfg, 0)) return -1;
  if (survives(cfg, hi)) return hi;
  int lo = 0;  // survives
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    (survives(cfg, mid) ? lo : hi) = mid;
  }
  return lo;
}

TEST(DelayMargin, RobustPresetToleratesFortyMilliseconds) {
  const Config cfg = Config::robust();
  const Metrics at40 = run_with_delay(cfg, 40);
  std::cout << "[delay] robust preset at 40 ms: max |e| over [2,35] = " << at40.max_all * 1e3
            << " mm, rms[2,10) = " << at40.rms_pre * 1e3 << " mm\n";
  EXPECT_TRUE(survives(cfg, 40));
  const int margin = largest_surviving_delay(cfg, 128);
  std::cout << "[delay] robust preset: largest delay survived = " << margin << " ms\n";
  RecordProperty("robust_delay_margin_ms", margin);
  // Linear prediction 67.9 ms.
  EXPECT_GE(margin, 60);
}

TEST(DelayMargin, HighMarginPreset) {
  const int margin = largest_surviving_delay(Config::high_margin(), 128);
  std::cout << "[delay] high_margin preset: largest delay survived = " << margin << " ms\n";
  RecordProperty("high_margin_delay_margin_ms", margin);
  // Linear prediction 95.8 ms.
  EXPECT_GE(margin, 85);
}

TEST(DelayMargin, PaperSimulationPreset) {
  const int margin = largest_surviving_delay(Config::paper_simulation(), 64);
  std::cout << "[delay] paper_simulation preset: largest delay survived = " << margin << " ms\n";
  RecordProperty("paper_simulation_delay_margin_ms", margin);
  // The linear hover analysis (docs/hover_analysis.py) predicts 15.6 ms for the vertical mode.
  EXPECT_GE(margin, 10);
  EXPECT_LE(margin, 20);
}

TEST(DelayMargin, PaperExperimentPreset) {
  const int margin = largest_surviving_delay(Config::paper_experiment(), 64);
  std::cout << "[delay] paper_experiment preset: largest delay survived = " << margin << " ms\n";
  RecordProperty("paper_experiment_delay_margin_ms", margin);
  // Linear prediction 32.2 ms.
  EXPECT_GE(margin, 25);
  EXPECT_LE(margin, 40);
}

}  // namespace
}  // namespace quadctl_test
