// `ocplab attitude-errors`: the Appendix A table, checked against the closed forms of
// the errors and of their costs' derivatives (so the figures drawn from it are right).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <vector>

#include "tests/apps/command_call.hpp"

namespace ocplab::apps {
namespace {

using testing::call;

std::vector<std::map<std::string, double>> read_table(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> header;
  std::stringstream h(line);
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  std::vector<std::map<std::string, double>> rows;
  while (std::getline(f, line)) {
    std::stringstream s(line);
    std::map<std::string, double> row;
    std::size_t i = 0;
    for (std::string c; std::getline(s, c, ',') && i < header.size(); ++i) row[header[i]] = std::stod(c);
    rows.push_back(row);
  }
  return rows;
}

// (Tolerances 1e-10: the CSV keeps 12 significant digits.)
TEST(AttitudeErrorsCommand, WritesTheErrorsTheirCostsAndGradientsOverTheSweep) {
  AttitudeErrorsArgs args;
  args.out = (std::filesystem::path(::testing::TempDir()) / "attitude_errors").string();
  args.step_deg = 5.0;
  const testing::CommandCall c = call(run_attitude_errors, args);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto rows = read_table(args.out + "/attitude_errors.csv");
  ASSERT_EQ(rows.size(), 73u);  // 0, 5, ..., 360
  for (const auto& r : rows) {
    const double deg = r.at("angle_deg");
    const double a = deg * std::numbers::pi / 180.0;
    const double s = std::abs(std::sin(a / 2)), c2 = std::abs(std::cos(a / 2));
    const double shortest = deg <= 180.0 ? a : 2.0 * std::numbers::pi - a;
    SCOPED_TRACE(deg);
    EXPECT_NEAR(r.at("dtheta_norm"), s, 1e-10);  // bounded by 1
    EXPECT_NEAR(r.at("psi_cost"), 2.0 - 2.0 * c2, 1e-10);
    EXPECT_NEAR(r.at("psi"), 2.0 - 2.0 * c2, 1e-7);  // the matrix form
    EXPECT_NEAR(r.at("e_R_norm"), s, 1e-10);
    EXPECT_NEAR(r.at("log_norm"), shortest, 1e-9);
    // d cost / d angle from the AD Jacobians against the closed forms (away from the kink at 180).
    if (std::abs(deg - 180.0) > 1.0) {
      const double sign = deg < 180.0 ? 1.0 : -1.0;
      EXPECT_NEAR(r.at("dtheta_dcost"), 0.5 * std::sin(a), 1e-10);
      EXPECT_NEAR(r.at("e_R_dcost"), 0.5 * std::sin(a), 1e-10);
      EXPECT_NEAR(r.at("psi_dcost"), sign * s, 1e-10);
      EXPECT_NEAR(r.at("log_dcost"), sign * 2.0 * shortest, 1e-9);
    }
  }
}

TEST(AttitudeErrorsCommand, ReportDrawsAppendixAsFigures) {
  AttitudeErrorsArgs args;
  args.out = (std::filesystem::path(::testing::TempDir()) / "attitude_errors_report").string();
  args.step_deg = 10.0;
  ASSERT_EQ(call(run_attitude_errors, args).exit_code, 0);
  ReportArgs r;
  r.dir = args.out;
  const testing::CommandCall c = call(run_report, r);
  ASSERT_EQ(c.exit_code, 0) << c.out << c.err;
  for (const char* stem : {"attitude_error_vectors", "attitude_error_magnitudes", "attitude_error_gradients"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(args.out + "/report/" + stem + ".png")) << stem;
  }
}

TEST(AttitudeErrorsCommand, RejectsABadStepNamingTheOption) {
  AttitudeErrorsArgs args;
  args.out = (std::filesystem::path(::testing::TempDir()) / "attitude_errors_bad").string();
  for (const double step : {0.0, -1.0, 91.0, std::nan("")}) {
    args.step_deg = step;
    EXPECT_TRUE(testing::IsBadInput(call(run_attitude_errors, args), "--step")) << step;
  }
  EXPECT_FALSE(std::filesystem::exists(args.out));
}

}  // namespace
}  // namespace ocplab::apps
