// The QP dump: bit-exact round trips and a ValidationError naming the field for
// every kind of bad file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "backends/qp/qp_json.hpp"
#include "core/validation.hpp"
#include "tests/support/qp_samples.hpp"

namespace ocplab::qp {
namespace {

using nlohmann::json;

std::size_t at(int k) { return static_cast<std::size_t>(k); }

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}

void expect_bit_identical(const OcpQp& a, const OcpQp& b) {
  ASSERT_EQ(a.dims, b.dims);
  EXPECT_TRUE(same_bits(a.x0, b.x0));
  for (int k = 0; k <= a.horizon(); ++k) {
    const std::size_t s = at(k);
    SCOPED_TRACE(k);
    if (k < a.horizon()) {
      EXPECT_TRUE(same_bits(a.A[s], b.A[s]));
      EXPECT_TRUE(same_bits(a.B[s], b.B[s]));
      EXPECT_TRUE(same_bits(a.b[s], b.b[s]));
    }
    for (auto m : {&OcpQp::Q, &OcpQp::S, &OcpQp::R, &OcpQp::C, &OcpQp::D}) EXPECT_TRUE(same_bits((a.*m)[s], (b.*m)[s]));
    for (auto v : {&OcpQp::q, &OcpQp::r, &OcpQp::lbx, &OcpQp::ubx, &OcpQp::lbu, &OcpQp::ubu, &OcpQp::lg, &OcpQp::ug})
      EXPECT_TRUE(same_bits((a.*v)[s], (b.*v)[s]));
  }
}

/// A random QP with awkward numbers: infinities, -0, subnormals, extremes.
OcpQp awkward_qp() {
  testing::RandomQpOptions opt;
  opt.two_sided = false;
  opt.equality_fraction = 0.3;
  OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(4, 3, 2, 2, 1), 7, opt);
  qp.Q[1](0, 1) = -0.0;
  qp.Q[2](2, 0) = 4.9406564584124654e-324;  // smallest subnormal
  qp.S[0](1, 2) = std::numeric_limits<double>::max();
  qp.R[3](0, 0) = 1.0 / 3.0;
  qp.q[4][1] = -std::numeric_limits<double>::min();
  qp.b[0][2] = 0.1 + 0.2;
  qp.lbu[2][0] = -kInf;
  qp.ubx[4][1] = kInf;
  return qp;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("ocplab_qp_json_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(QpJson, RoundTripIsBitExactIncludingInfinities) {
  const OcpQp qp = awkward_qp();
  // In memory.
  expect_bit_identical(qp, qp_from_json(qp_to_json(qp)));
  // Through text.
  std::stringstream text;
  write_qp_json(qp, text);
  const json parsed = json::parse(text.str());
  EXPECT_EQ(parsed["format"], "ocplab-ocp-qp");
  EXPECT_EQ(parsed["version"], 1);
  EXPECT_EQ(parsed["horizon"], 4);
  EXPECT_EQ(parsed["stages"][1]["lbu"].size(), 2u);
  EXPECT_FALSE(parsed["stages"][4].contains("A"));
  EXPECT_NE(text.str().find("\"-inf\""), std::string::npos);
  EXPECT_NE(text.str().find("\"inf\""), std::string::npos);
  expect_bit_identical(qp, qp_from_json(parsed));
  // Through a file.
  const std::string path = temp_path("roundtrip.json");
  write_qp_json_file(qp, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  expect_bit_identical(qp, read_qp_json(path));
  // Writing the read QP gives the same text.
  std::stringstream again;
  write_qp_json(read_qp_json(path), again);
  EXPECT_EQ(text.str(), again.str());
  std::filesystem::remove(path);
}

TEST(QpJson, MatricesAreRowMajorAndEmptyBlocksAreEmptyArrays) {
  OcpQp qp(OcpQpDims::uniform(1, 2, 1));
  qp.A[0] << 1.0, 2.0, 3.0, 4.0;
  const json j = qp_to_json(qp);
  EXPECT_EQ(j["stages"][0]["A"], json::parse("[[1.0, 2.0], [3.0, 4.0]]"));
  EXPECT_EQ(j["stages"][0]["C"], json::array());
  EXPECT_EQ(j["stages"][1]["S"], json::array());
  EXPECT_EQ(j["stages"][1]["nu"], 0);
}

TEST(QpJson, FileWriteIsAtomicAndReportsFailure) {
  const OcpQp qp = awkward_qp();
  EXPECT_THROW(write_qp_json_file(qp, "/nonexistent_dir_ocplab/qp.json"), std::runtime_error);
  const std::string path = temp_path("overwrite.json");
  {
    std::ofstream old(path);
    old << "old";
  }
  write_qp_json_file(qp, path);
  expect_bit_identical(qp, read_qp_json(path));
  std::filesystem::remove(path);
}

void expect_rejected(const std::function<void(json&)>& mutate, const std::string& field, const std::string& message) {
  json j = qp_to_json(awkward_qp());
  mutate(j);
  try {
    (void)qp_from_json(j);
    ADD_FAILURE() << "accepted; expected an error at " << field;
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(QpJson, BadDocumentsNameTheField) {
  // Header.
  expect_rejected([](json& j) { j["format"] = "acados-qp"; }, "format", "ocplab-ocp-qp");
  expect_rejected([](json& j) { j.erase("format"); }, "format", "missing");
  expect_rejected([](json& j) { j["version"] = 2; }, "version", "unsupported version 2");
  expect_rejected([](json& j) { j["version"] = "1"; }, "version", "expected an integer");
  expect_rejected([](json& j) { j["horizon"] = 0; }, "horizon", "must be >= 1");
  expect_rejected([](json& j) { j["horizon"] = 5; }, "stages", "expected horizon + 1 = 6 stages, got 5");
  expect_rejected([](json& j) { j["stages"] = json::object(); }, "stages", "expected an array");
  expect_rejected([](json& j) { j["extra"] = 1; }, "extra", "unknown key");
  expect_rejected([](json& j) { j[""] = 1; }, "\"\"", "unknown key");  // found by fuzz_qp_json
  expect_rejected([](json& j) { j["x0"].push_back(1.0); }, "x0", "expected 3 entries, got 4");
  // Stage dimensions.
  expect_rejected([](json& j) { j["stages"][2]["k"] = 3; }, "stages[2].k", "expected 2, got 3");
  expect_rejected([](json& j) { j["stages"][1]["nx"] = -1; }, "stages[1].nx", "must be >= 0");
  expect_rejected([](json& j) { j["stages"][4]["nu"] = 1; }, "stages[4].nu", "last stage has no input");
  expect_rejected([](json& j) { j["stages"][3].erase("ng"); }, "stages[3].ng", "missing");
  expect_rejected([](json& j) { j["stages"][3]["Z"] = 0; }, "stages[3].Z", "unknown key");
  // Shapes.
  expect_rejected([](json& j) { j["stages"][3]["B"][1].erase(1); }, "stages[3].B", "rows of different lengths");
  expect_rejected(
      [](json& j) {
        for (auto& row : j["stages"][3]["B"]) row.erase(1);
      },
      "stages[3].B", "expected 3 x 2, got 3 x 1");
  expect_rejected([](json& j) { j["stages"][0]["A"].erase(0); }, "stages[0].A", "expected 3 x 3, got 2 x 3");
  expect_rejected([](json& j) { j["stages"][1]["Q"] = 1.0; }, "stages[1].Q", "expected 3 x 3");
  expect_rejected([](json& j) { j["stages"][1]["Q"][0] = 1.0; }, "stages[1].Q[0]", "expected a row");
  expect_rejected([](json& j) { j["stages"][2]["lg"].erase(0); }, "stages[2].lg", "expected 2 entries, got 1");
  expect_rejected([](json& j) { j["stages"][2].erase("D"); }, "stages[2].D", "missing");
  expect_rejected([](json& j) { j["stages"][4]["A"] = json::array(); }, "stages[4].A", "not allowed at the last stage");
  // Entries.
  expect_rejected([](json& j) { j["stages"][1]["Q"][2][0] = "abc"; }, "stages[1].Q[2][0]", "expected a number");
  expect_rejected([](json& j) { j["stages"][1]["R"][1][1] = true; }, "stages[1].R[1][1]", "expected a number, got boolean");
  expect_rejected([](json& j) { j["stages"][1]["q"][0] = nullptr; }, "stages[1].q[0]", "expected a number, got null");
  expect_rejected([](json& j) { j["stages"][0]["B"][0][0] = "inf"; }, "stages[0].B[0][0]", "must be finite");
  expect_rejected([](json& j) { j["stages"][2]["b"][1] = std::nan(""); }, "stages[2].b[1]", "NaN");
  expect_rejected([](json& j) { j["stages"][2]["ubu"][1] = "nan"; }, "stages[2].ubu[1]", "NaN");
  expect_rejected([](json& j) { j["x0"][0] = "-inf"; }, "x0[0]", "must be finite");
  // Bounds.
  expect_rejected(
      [](json& j) {
        j["stages"][1]["lbu"][0] = 2.0;
        j["stages"][1]["ubu"][0] = 1.0;
      },
      "stages[1].lbu[0]", "exceeds stages[1].ubu[0]");
  expect_rejected([](json& j) { j["stages"][2]["lbx"][0] = "inf"; }, "stages[2].lbx[0]", "cannot be +inf");
  expect_rejected([](json& j) { j["stages"][2]["ug"][1] = "-inf"; }, "stages[2].ug[1]", "cannot be -inf");
}

TEST(QpJson, NanDumpsButDoesNotLoad) {
  OcpQp qp = awkward_qp();
  qp.Q[2](1, 1) = std::numeric_limits<double>::quiet_NaN();
  std::stringstream text;
  write_qp_json(qp, text);
  try {
    (void)qp_from_json(json::parse(text.str()));
    ADD_FAILURE() << "accepted NaN";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "stages[2].Q[1][1]");
  }
}

/// The ValidationError read_qp_json_string throws for `text` ("" when it accepts it).
core::ValidationError string_error(const std::string& text) {
  try {
    (void)read_qp_json_string(text, "text.json");
  } catch (const core::ValidationError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted " << text.substr(0, 200);
  return core::ValidationError("", "accepted");
}

TEST(QpJson, ReadsFromAStringAsFromAFile) {
  const OcpQp qp = awkward_qp();
  std::stringstream text;
  write_qp_json(qp, text);
  expect_bit_identical(qp, read_qp_json_string(text.str(), "text.json"));
  const core::ValidationError e = string_error("[1, 2");
  EXPECT_EQ(e.field(), "text.json");
  EXPECT_NE(std::string(e.what()).find("JSON syntax error"), std::string::npos) << e.what();
}

// Regression (fuzz_qp_json): a number literal beyond a double's range fails
// nlohmann's parse with json::out_of_range (406), which leaked past the
// parse_error handler; it is a ValidationError naming the document now.
TEST(QpJson, NumberLiteralsOutOfRangeAreValidationErrors) {
  std::stringstream text;
  write_qp_json(awkward_qp(), text);
  std::string doc = text.str();
  const std::string x0 = "\"x0\":[";
  const auto at_x0 = doc.find(x0);
  ASSERT_NE(at_x0, std::string::npos);
  doc.insert(at_x0 + x0.size(), "1e999,");
  const core::ValidationError e = string_error(doc);
  EXPECT_EQ(e.field(), "text.json");
  EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  EXPECT_EQ(string_error("-1e400").field(), "text.json");
}

// Regression: the reader sized the whole QP from the declared dimensions before
// reading a block (OcpQp(dims)), so a stage claiming nx: 1000000000 asked for a
// 1e9 x 1e9 matrix and threw std::bad_alloc.  The blocks are now checked against
// the document first: the error names the first block that does not match.
TEST(QpJson, DeclaredDimensionsTheBlocksDoNotHaveAreValidationErrors) {
  expect_rejected([](json& j) { j["stages"][1]["nx"] = 1000000000; }, "stages[0].A",
                  "expected 1000000000 x 3, got 3 x 3");
  expect_rejected([](json& j) { j["stages"][4]["ng"] = 1000000000; }, "stages[4].C",
                  "expected 1000000000 x 3, got 2 x 3");
  expect_rejected([](json& j) { j["stages"][2]["nu"] = 1000000000; }, "stages[2].B",
                  "expected 3 x 1000000000, got 3 x 2");
}

TEST(QpJson, UnreadableFilesNameThePath) {
  const std::string missing = temp_path("missing.json");
  try {
    (void)read_qp_json(missing);
    ADD_FAILURE() << "read a missing file";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), missing);
  }
  const std::string broken = temp_path("broken.json");
  {
    std::ofstream out(broken);
    out << "{\"format\": \"ocplab-ocp-qp\", \"version\": 1,";
  }
  try {
    (void)read_qp_json(broken);
    ADD_FAILURE() << "read a truncated file";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), broken);
    EXPECT_NE(std::string(e.what()).find("JSON syntax error"), std::string::npos);
  }
  std::filesystem::remove(broken);
  // A valid document that is not an object.
  try {
    (void)qp_from_json(json::array());
    ADD_FAILURE() << "accepted an array";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "qp");
  }
}

}  // namespace
}  // namespace ocplab::qp
