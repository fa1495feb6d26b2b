// Noise drift: 60 s of hover at (0, 0, 1) m with white noise on every measured quantity
// (1 mm, 0.01 m/s, 0.1 deg, 0.005 rad/s), no payload, estimates starting at the true values.
// With the default modifications every estimate must stay within 10 % of its start; the plain
// laws (paper_simulation(), gamma = 1, no leakage or dead-zone) are run for the record.
#include <gtest/gtest.h>

#include <iostream>
#include <string>

#include "support/closed_loop.hpp"

namespace quadctl_test {
namespace {

using Controller = quadctl::AdaptiveBacksteppingController<double>;
using Config = quadctl::AdaptiveBacksteppingConfig<double>;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

Metrics hover_with_noise(const Config& cfg) {
  Scenario sc;
  sc.reference = [](double) {
    FlatOutput<double> r;
    r.position[2] = 1.0;
    return r;
  };
  sc.duration = 60.0;
  sc.pickup_time = -1.0;
  sc.initial.position[2] = 1.0;
  sc.noise = Noise{1e-3, 0.01, 0.1 * kDeg, 0.005};
  sc.seed = 2024;
  Controller c(cfg);
  c.reset(quadctl::CoefficientEstimates<double>::from_params(sc.plant),
          measure(pack(sc.initial), true), sc.reference(0.0));
  return run_sampled(sc, hooks_for(c));
}

void print(const char* name, const Metrics& m) {
  static const char* names[7] = {"m", "Ix", "Iy", "Iz", "rho_phi", "rho_theta", "rho_psi"};
  std::cout << "[noise] " << name << ": largest excursion from start:";
  for (int i = 0; i < 7; ++i)
    std::cout << " " << names[i] << " " << m.walk(i) * 100 << " %";
  std::cout << "; rho absolute: " << (m.est_max - m.est_min).tail<3>().transpose()
            << "; position error max " << m.max_all * 1e3 << " mm\n";
}

TEST(NoiseDrift, DefaultModificationsKeepEstimatesWithinTenPercent) {
  const Metrics m = hover_with_noise(Config{});
  print("default (robust preset)", m);
  ASSERT_TRUE(m.finite);
  for (int i = 0; i < 4; ++i)
    EXPECT_LE(m.walk(i), 0.10) << i;
  // rho starts near 0 for the yaw axis: judge the couplings by absolute change.
  EXPECT_LE((m.est_max - m.est_min).tail<3>().maxCoeff(), 0.1);
}

TEST(NoiseDrift, PlainLawsWalkTheInertiaEstimates) {
  const Metrics m = hover_with_noise(Config::paper_simulation());
  print("plain laws (paper_simulation)", m);
  ASSERT_TRUE(m.finite);
  // The record: the inertia estimates walk far (to their bounds) under noise alone.
  EXPECT_GT(std::max({m.walk(1), m.walk(2), m.walk(3)}), 0.10);
}

TEST(NoiseDrift, InertiaAdaptationWithModifications) {
  // The robust preset with inertia and coupling adaptation switched on at small gains
  // (gamma_I 5e-3 ~ gamma_m I, gamma_rho 0.1), with leakage alone, and with leakage plus a
  // dead-zone on the rate errors e4, e6, e8 above their noise level (~0.05 rad/s RMS here:
  // k3 x 0.1 deg + rate noise + velocity noise through the command filter).
  for (double dead_zone : {0.0, 0.25}) {
    Config cfg;
    for (int i = 1; i < 7; ++i) {
      cfg.adaptation.channel[std::size_t(i)].rate = i < 4 ? 5e-3 : 0.1;
      cfg.adaptation.channel[std::size_t(i)].leakage = 0.2;
      cfg.adaptation.channel[std::size_t(i)].dead_zone = dead_zone;
    }
    const Metrics m = hover_with_noise(cfg);
    const std::string name = "robust + inertia adaptation (gamma_I 5e-3, sigma 0.2, dead-zone " +
                             std::to_string(dead_zone) + " rad/s)";
    print(name.c_str(), m);
    ASSERT_TRUE(m.finite);
    EXPECT_LE(m.walk(0), 0.10);
    if (dead_zone > 0) {
      for (int i = 1; i < 4; ++i)
        EXPECT_LE(m.walk(i), 0.10) << i;
    }
  }
}

}  // namespace
}  // namespace quadctl_test
