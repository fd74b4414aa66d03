// `ocplab qp` end to end, called in process (run_qp); the exit code 1 of a solver
// failure also through the binary (path injected by CMake as OCPLAB_CLI).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/qp_json.hpp"
#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

namespace {

using ocplab::testing::CommandCall;
using ocplab::testing::IsBadInput;

CommandCall replay(const std::string& file, const std::string& solver = "structured", bool json = false,
               const std::string& out = "") {
  ocplab::apps::QpArgs a;
  a.file = file;
  a.solver = solver;
  a.json = json;
  a.out = out;
  return ocplab::testing::call(ocplab::apps::run_qp, a);
}

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/" + name; }

/// Three stages of a discretized double integrator (near-identity A), PD costs
/// with a cross term, |u| <= 0.5: from x0 = (1, 0) the first input saturates.
ocplab::qp::OcpQp small_qp() {
  using ocplab::qp::OcpQp;
  using ocplab::qp::OcpQpDims;
  constexpr int kHorizon = 3;
  OcpQp qp(OcpQpDims::uniform(kHorizon, 2, 1));
  qp.x0 << 1.0, 0.0;
  for (int k = 0; k <= kHorizon; ++k) {
    const auto s = static_cast<std::size_t>(k);
    qp.Q[s] << 10.0, 0.5, 0.5, 1.0;
    qp.q[s] << 0.1, -0.2;
    if (k < kHorizon) {
      qp.A[s] << 1.0, 0.1, 0.0, 1.0;
      qp.B[s] << 0.005, 0.1;
      qp.b[s] << 0.001, -0.002;
      qp.R[s] << 0.1;
      qp.S[s] << 0.05, 0.0;
      qp.r[s] << 0.01;
      qp.lbu[s] << -0.5;
      qp.ubu[s] << 0.5;
    }
  }
  qp.Q.back() *= 5.0;  // terminal weight
  return qp;
}

std::string write_small_qp(const std::string& name) {
  const std::string path = temp_path(name);
  ocplab::qp::write_qp_json_file(small_qp(), path);
  return path;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in);
}

TEST(CliQp, BothSolversAgreeOnTheSmallQp) {
  const std::string path = write_small_qp("qp_small.json");
  nlohmann::json results[2];
  const char* solvers[2] = {"structured", "condensed"};
  for (int i = 0; i < 2; ++i) {
    const CommandCall r = replay(path, solvers[i], true);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(r.err, "");
    results[i] = nlohmann::json::parse(r.out);
    const auto& j = results[i];
    for (const char* key : {"solver", "status", "message", "iterations", "objective", "kkt", "u0", "solve_time_s"})
      EXPECT_TRUE(j.contains(key)) << key;
    for (const char* key : {"stationarity", "equality", "inequality", "complementarity"})
      EXPECT_TRUE(j["kkt"].contains(key)) << key;
    EXPECT_EQ(j["solver"], solvers[i]);
    EXPECT_EQ(j["status"], "success") << j.dump();
    EXPECT_GT(j["iterations"].get<int>(), 0);
    EXPECT_LE(j["kkt"]["equality"].get<double>(), 1e-8);
    EXPECT_LE(j["kkt"]["inequality"].get<double>(), 1e-8);
    ASSERT_EQ(j["u0"].size(), 1u);
    // The input bound is active at the first stage.
    EXPECT_NEAR(j["u0"][0].get<double>(), -0.5, 1e-7) << j.dump();
  }
  EXPECT_NEAR(results[0]["objective"].get<double>(), results[1]["objective"].get<double>(), 1e-9);
  EXPECT_NEAR(results[0]["u0"][0].get<double>(), results[1]["u0"][0].get<double>(), 1e-7);
}

TEST(CliQp, DefaultOutputIsOneHumanLine) {
  const CommandCall r = replay(write_small_qp("qp_text.json"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << r.out;
  for (const char* part : {"structured: success", "iterations", "objective", "stationarity", "equality", "inequality",
                           "complementarity", "u0 [-0.5"}) {
    EXPECT_NE(r.out.find(part), std::string::npos) << part << " in " << r.out;
  }
}

TEST(CliQp, OutWritesTheFullSolution) {
  const std::string path = write_small_qp("qp_out.json");
  const std::string out = temp_path("qp_solution.json");
  std::remove(out.c_str());
  const CommandCall r = replay(path, "condensed", false, out);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.rfind("condensed: success", 0), 0u) << r.out;
  const auto j = read_json(out);
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["horizon"], 3);
  ASSERT_EQ(j["x"].size(), 4u);
  for (const auto& x : j["x"]) EXPECT_EQ(x.size(), 2u);
  ASSERT_EQ(j["u"].size(), 4u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(j["u"][static_cast<std::size_t>(k)].size(), 1u);
  EXPECT_EQ(j["u"][3].size(), 0u);
  ASSERT_EQ(j["pi"].size(), 3u);
  for (const auto& p : j["pi"]) EXPECT_EQ(p.size(), 2u);
  for (const char* key : {"lam_lbx", "lam_ubx", "lam_lbu", "lam_ubu", "lam_lg", "lam_ug"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j[key].size(), 4u) << key;
  }
  // x_0 is the given initial state; the active lower bound has a positive multiplier.
  EXPECT_DOUBLE_EQ(j["x"][0][0].get<double>(), 1.0);
  EXPECT_GT(j["lam_lbu"][0][0].get<double>(), 1e-6);
  EXPECT_FALSE(std::ifstream(out + ".tmp").good());
}

TEST(CliQp, MissingFileIsABadInputError) {
  const std::string path = temp_path("qp_does_not_exist.json");
  const CommandCall r = replay(path);
  EXPECT_TRUE(IsBadInput(r, path));
  EXPECT_NE(r.err.find(path + ": cannot open the file"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST(CliQp, MalformedFileNamesTheField) {
  auto j = ocplab::qp::qp_to_json(small_qp());
  j["stages"][1]["B"] = nlohmann::json::array({nlohmann::json::array({0.0, 1.0}), nlohmann::json::array({0.0, 1.0})});
  const std::string path = temp_path("qp_malformed.json");
  std::ofstream(path) << j.dump();
  for (const char* solver : {"structured", "condensed"}) {
    const CommandCall r = replay(path, solver, true);
    EXPECT_TRUE(IsBadInput(r, path + ": stages[1].B"));
    EXPECT_NE(r.err.find("stages[1].B: expected 2 x 1, got 2 x 2"), std::string::npos) << r.err;
  }
  const std::string syntax = temp_path("qp_syntax.json");
  std::ofstream(syntax) << "{\"format\": ";
  const CommandCall r = replay(syntax);
  EXPECT_TRUE(IsBadInput(r, syntax));
  EXPECT_NE(r.err.find(syntax + ": JSON syntax error"), std::string::npos) << r.err;
}

TEST(CliQp, UnknownSolverIsABadInputError) {
  const CommandCall r = replay(write_small_qp("qp_solver.json"), "dense");
  EXPECT_TRUE(IsBadInput(r, "--solver"));
  EXPECT_NE(r.err.find("--solver: unknown solver 'dense'"), std::string::npos) << r.err;
}

TEST(CliQp, CondensedRejectsNonUniformStages) {
  using ocplab::qp::OcpQpDims;
  OcpQpDims dims;
  dims.nx = {2, 3, 2};
  dims.nu = {1, 1, 0};
  dims.ng = {0, 0, 0};
  ocplab::qp::OcpQp qp(dims);
  qp.x0 << 1.0, 0.0;
  qp.A[0] << 1.0, 0.0, 0.0, 1.0, 0.5, 0.5;
  qp.B[0] << 0.0, 1.0, 0.0;
  qp.A[1] << 1.0, 0.0, 0.0, 0.0, 1.0, 1.0;
  qp.B[1] << 0.0, 1.0;
  for (std::size_t k = 0; k < 3; ++k) {
    qp.Q[k].setIdentity();
    if (k < 2) qp.R[k].setIdentity();
  }
  const std::string path = temp_path("qp_nonuniform.json");
  ocplab::qp::write_qp_json_file(qp, path);
  const CommandCall ok = replay(path, "structured", true);
  ASSERT_EQ(ok.exit_code, 0) << ok.out << ok.err;
  EXPECT_EQ(nlohmann::json::parse(ok.out)["status"], "success");
  const CommandCall r = replay(path, "condensed");
  EXPECT_TRUE(IsBadInput(r, path + ": stages[1].nx"));
  EXPECT_NE(r.err.find("stages[1].nx: the condensed solver needs the same nx at every stage"), std::string::npos)
      << r.err;
}

TEST(CliQp, SolverFailureExitsOneAndStillPrintsTheResult) {
  // x_1 pinned far beyond what |u_0| <= 0.5 can reach: infeasible.
  auto qp = small_qp();
  qp.lbx[1] << 5.0, 5.0;
  qp.ubx[1] << 5.0, 5.0;
  const std::string path = temp_path("qp_infeasible.json");
  ocplab::qp::write_qp_json_file(qp, path);
  const CommandCall r = replay(path, "structured", true);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NE(j["status"], "success");
  EXPECT_TRUE(j.contains("kkt"));
  // The binary exits with the same code and prints the same result (all but the solve time).
  const ocplab::testing::CliRun bin = ocplab::testing::run_cli("qp " + path + " --json", "", false);
  EXPECT_EQ(bin.exit_code, 1) << bin.output;
  auto jb = nlohmann::json::parse(bin.output);
  auto ji = j;
  jb.erase("solve_time_s");
  ji.erase("solve_time_s");
  EXPECT_EQ(jb, ji);
}

}  // namespace
