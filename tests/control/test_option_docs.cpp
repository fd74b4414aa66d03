// docs/options.md is generated from the option tables: this test regenerates it in
// memory and compares.  OCPLAB_WRITE_DOCS=1 writes the file instead (then commit it).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "backends/altro/altro_solver.hpp"
#include "backends/ipopt/ipopt_ocp_solver.hpp"
#include "backends/nlopt/slsqp.hpp"
#include "backends/rti/rti_sqp.hpp"
#include "problems/scenario.hpp"

#ifndef OCPLAB_TEST_SOURCE_DIR
#error "OCPLAB_TEST_SOURCE_DIR must be defined by the build"
#endif

namespace ocplab::control {
namespace {

std::string generated() {
  std::string md =
      "# Options\n\n"
      "Generated from the option tables (`core/option_table.hpp`) by the test\n"
      "`OptionDocs.MatchTheTables`; do not edit by hand. After changing a table, run\n"
      "`OCPLAB_WRITE_DOCS=1 build/tests/test_control --gtest_filter=OptionDocs.*` and commit the file.\n"
      "The same table parses the option, checks it (errors name `<section>.<key>`), lists the known\n"
      "keys in the \"unknown option\" error, writes the canonical value and feeds the plan cache's key.\n"
      "The prose of each section is in docs/scenarios.md.\n\n"
      "## Scenario sections\n\n";
  const auto section = [&](const std::string& title, const std::string& table) {
    md += "### " + title + "\n\n" + table + "\n";
  };
  section("`horizon`", problems::horizon_table().markdown());
  section("`horizon.free_time`", problems::free_time_table().markdown());
  section("`controller` (and `bounds`, a bounds map)", problems::controller_table().markdown());
  section("`controller.soft.obstacles`, `controller.soft.state_bounds`, `planner.soft.obstacles`, "
          "`planner.soft.state_bounds` (`{}`: the defaults)",
          problems::soft_setting_table().markdown());
  section("`controller.pid` (scheme pid: the cascaded PID)", problems::pid_table().markdown());
  section("`controller.geometric` (scheme geometric: Lee's SE(3) controller)", problems::geometric_table().markdown());
  section("`controller.lqr` (scheme lqr: the discrete LQR about hover)", problems::lqr_table().markdown());
  section("`planner` (and `options`, the backend's options below; `soft`, as `controller.soft`)", problems::planner_table().markdown());
  section("`simulation` (and `waypoints`, `then`)", problems::simulation_table().markdown());
  section("`simulation.noise`", problems::noise_table().markdown());
  section("`simulation.sensor` (defaults of `model: ideal`; `odometry` presets other values, docs/scenarios.md)",
          problems::sensor_table().markdown());
  section("`simulation.plant`", problems::plant_table().markdown());
  section("`simulation.grasp`", problems::grasp_table().markdown());
  md += "## Backend options (`planner.options`, `--option`)\n\n";
  section("`rti`", backends::rti::rti_option_table().markdown());
  section("`altro`", backends::altro::altro_option_table().markdown());
  section("`ipopt` (any other key goes to Ipopt verbatim)", backends::ipopt_option_table().markdown());
  section("`nlopt-slsqp`", backends::nlopt::slsqp_option_table().markdown());
  return md;
}

TEST(OptionDocs, MatchTheTables) {
  const std::string path = std::string(OCPLAB_TEST_SOURCE_DIR) + "/docs/options.md";
  const std::string want = generated();
  if (const char* write = std::getenv("OCPLAB_WRITE_DOCS"); write != nullptr && std::string(write) == "1") {
    std::ofstream(path) << want;
  }
  std::ifstream in(path);
  std::stringstream have;
  have << in.rdbuf();
  EXPECT_EQ(have.str(), want) << path << " is stale: regenerate it (see its header)";
}

}  // namespace
}  // namespace ocplab::control
