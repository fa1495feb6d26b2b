// Configuration checks: every problem is reported with its field path, value and expectation.
#include "quadctl/sim/config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "quadctl/sim/scenario.hpp"

namespace quadctl::sim {
namespace {

std::string field_of(const SimulationConfig& c) {
  return c.check().field;
}

TEST(SimulationConfig, DefaultsAndTheSection4ScenarioAreValid) {
  EXPECT_TRUE(SimulationConfig{}.check().ok()) << SimulationConfig{}.check().message();
  EXPECT_TRUE(paper_section4_scenario().check().ok());
  EXPECT_NO_THROW(paper_section4_scenario().validate());
}

TEST(SimulationConfig, NamesTheOffendingField) {
  SimulationConfig c;
  c.vehicle.body.mass = -1.0;
  EXPECT_EQ(field_of(c), "vehicle.body.mass");

  c = SimulationConfig{};
  c.vehicle.initial_state.euler[0] = 1.6;
  EXPECT_EQ(field_of(c), "vehicle.initial_state.euler.x");

  c = SimulationConfig{};
  PayloadEvent e;
  c.events = {e, e};
  c.events[1].trigger = PayloadEvent::Trigger::kWithinRadius;
  c.events[1].radius = 0.0;
  EXPECT_EQ(field_of(c), "events[1].radius");

  c = SimulationConfig{};
  c.events = {e};
  c.events[0].payload.mass = 0.0;
  EXPECT_EQ(field_of(c), "events[0].payload.mass");

  c = SimulationConfig{};
  c.sensors.imu.enabled = true;
  c.sensors.imu.rate_hz = 0.0;
  EXPECT_EQ(field_of(c), "sensors.imu.rate_hz");
  c.sensors.imu.enabled = false;  // a disabled channel is not checked
  EXPECT_TRUE(c.check().ok());

  c = SimulationConfig{};
  c.sensors.motion_capture.enabled = true;
  c.sensors.motion_capture.delay_s = -0.01;
  EXPECT_EQ(field_of(c), "sensors.motion_capture.delay_s");

  c = SimulationConfig{};
  c.settings.solver.relative_tolerance = 0.0;
  EXPECT_EQ(field_of(c), "settings.solver.relative_tolerance");

  c = SimulationConfig{};
  c.settings.control_rate_hz = std::nan("");
  EXPECT_EQ(field_of(c), "settings.control_rate_hz");

  c = SimulationConfig{};
  c.output.log_every = 0;
  EXPECT_EQ(field_of(c), "output.log_every");

  c = SimulationConfig{};
  c.wind.kind = WindConfig::Kind::kGust;
  c.wind.gust_duration_s = 0.0;
  EXPECT_EQ(field_of(c), "wind.gust_duration_s");

  c = paper_section4_scenario();
  c.reference.waypoints[3].time = c.reference.waypoints[2].time;
  EXPECT_EQ(field_of(c), "reference.waypoints[3].time");

  c = SimulationConfig{};
  c.controller.adaptive.mass_lower_factor = -1.0;
  EXPECT_EQ(field_of(c), "controller.adaptive.mass_lower_factor");

  c = SimulationConfig{};
  c.settings.mode = ControlMode::kContinuous;
  c.sensors.imu.enabled = true;
  EXPECT_EQ(field_of(c), "sensors");
}

TEST(SimulationConfig, ValidateThrowsWithFieldValueAndExpectation) {
  SimulationConfig c;
  c.settings.duration_s = -2.5;
  try {
    c.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("settings.duration_s"), std::string::npos) << what;
    EXPECT_NE(what.find("-2.5"), std::string::npos) << what;
    EXPECT_NE(what.find("> 0"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace quadctl::sim
