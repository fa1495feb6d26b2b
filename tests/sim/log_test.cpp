// CSV columns and writer; JSON and table summaries.
#include "quadctl/sim/log.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "quadctl/sim/simulator.hpp"
#include "sim/test_controllers.hpp"

namespace quadctl::sim {
namespace {

TEST(LogColumns, CoverEveryFieldOnceWithUnits) {
  const auto& columns = log_columns();
  EXPECT_EQ(columns.size() * sizeof(double), sizeof(LogRow));  // every field is a column
  std::set<std::string> names;
  std::set<std::ptrdiff_t> offsets;
  LogRow row;
  for (const LogColumn& c : columns) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    const std::ptrdiff_t offset =
        reinterpret_cast<const char*>(&(row.*(c.field))) - reinterpret_cast<const char*>(&row);
    EXPECT_TRUE(offsets.insert(offset).second) << c.name;
    EXPECT_GT(std::string(c.unit).size(), 0U) << c.name;
    EXPECT_GT(std::string(c.description).size(), 5U) << c.name;
  }
  EXPECT_EQ(std::string(columns.front().name), "time");
}

TEST(CsvWriter, HeaderAndRowsRoundTrip) {
  LogRow row;
  const auto& columns = log_columns();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    row.*(columns[i].field) = columns[i].integer ? double(i) : 1.0 / 3.0 + double(i) * 1e-3;
  }
  std::ostringstream out;
  CsvWriter writer(out);
  writer.write_header();
  writer.write_row(row);
  std::istringstream in(out.str());
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  std::string expected_header;
  for (const LogColumn& c : columns)
    expected_header += (expected_header.empty() ? "" : ",") + std::string(c.name);
  EXPECT_EQ(header, expected_header);
  std::istringstream cells(line);
  std::string cell;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    ASSERT_TRUE(std::getline(cells, cell, ',')) << i;
    const double value = std::strtod(cell.c_str(), nullptr);
    const double original = row.*(columns[i].field);
    if (columns[i].integer) {
      EXPECT_EQ(cell.find('.'), std::string::npos) << cell;
      EXPECT_EQ(value, original);
    } else {
      EXPECT_NEAR(value, original, 1e-11 * std::abs(original)) << columns[i].name;  // 12 digits
    }
  }
}

TEST(CsvWriter, WritesFilesAndNamesAnUnwritablePath) {
  const std::string path = ::testing::TempDir() + "quadctl_sim_log_test.csv";
  write_csv_file(path, std::vector<LogRow>(3));
  std::ifstream file(path);
  int lines = 0;
  for (std::string l; std::getline(file, l);)
    ++lines;
  EXPECT_EQ(lines, 4);
  std::remove(path.c_str());
  try {
    write_csv_file("/nonexistent-dir/x.csv", {});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.csv"), std::string::npos);
  }
}

TEST(Summary, PhasesSaturationAndJson) {
  SimulationConfig c;
  c.settings.duration_s = 1.0;
  PayloadEvent attach;
  attach.time = 0.5;
  attach.label = "grab \"box\"";
  c.events.push_back(attach);
  // 30 N asked, 24.5 N possible: saturated throughout; the constant 1 kg "estimate" is right
  // before the pick-up (settled at once) and 17 % off after it (never settles).
  Simulator sim(c, std::make_unique<testing::ConstantWrenchController>(30.0),
                std::make_shared<testing::ConstantReference>());
  const RunResult r = sim.run(true);
  ASSERT_EQ(r.phases.size(), 2U);
  EXPECT_EQ(r.phases[0].samples, 250);
  EXPECT_EQ(r.phases[1].samples, 251);
  EXPECT_NEAR(r.phases[0].time_saturated, 0.5, 1e-12);
  const RotorParamsd& rotor = c.vehicle.rotor;
  EXPECT_NEAR(r.phases[0].peak_thrust, 4 * rotor.max_thrust_per_motor(), 1e-9);
  EXPECT_EQ(r.phases[0].mass_settle_time, 0.0);
  EXPECT_LT(r.phases[1].mass_settle_time, 0.0);
  double sum = 0.0, worst = 0.0;
  for (const LogRow& row : r.log) {
    if (row.time >= 0.5) continue;
    const double e2 = row.x * row.x + row.y * row.y + row.z * row.z;
    sum += e2;
    worst = std::max(worst, std::sqrt(e2));
  }
  EXPECT_NEAR(r.phases[0].rms_position_error, std::sqrt(sum / 250.0), 1e-12);
  EXPECT_EQ(r.phases[0].max_position_error, worst);

  std::ostringstream json;
  write_summary_json(json, r);
  const std::string text = json.str();
  EXPECT_NE(text.find("\"label\": \"grab \\\"box\\\"\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"mass_settle_time\": null"), std::string::npos) << text;
  EXPECT_NE(text.find("\"mass_settle_time\": 0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"steps_per_tick\""), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '{'), std::count(text.begin(), text.end(), '}'));
  std::ostringstream table;
  write_summary_table(table, r);
  EXPECT_NE(table.str().find("CVODE:"), std::string::npos);
}

}  // namespace
}  // namespace quadctl::sim
